/* Test plugin: multi-planar (Nuke extension), as openfx-misc's Premult is. It declares itself
 * multi-planar only when the host does; says in get-clip-components that it needs the colour
 * plane of Source (and, with its `disparity` parameter on, the left disparity plane) and makes
 * the colour plane of Output; refuses to render unless told to render the colour plane; and
 * premultiplies: Output = Source colour × alpha (+ the disparity plane's first channel in R),
 * every image fetched through the plane suite v2. It logs its Source clip's frame rate. */
#include "test_plugin.h"

#define COLOUR "uk.co.thefoundry.OfxImagePlaneColour"
#define DISPARITY "uk.co.thefoundry.OfxImagePlaneStereoDisparityLeft"

static const char *const depths[] = {"OfxBitDepthFloat"};

static int host_int(const char *name) {
    int value = 0;
    props->getInt(host->host, name, 0, &value);
    return value;
}

static int param_value(Handle effect, const char *name) {
    Handle set, param;
    int value = 0;
    effects->getParamSet(effect, &set);
    params->paramGetHandle(set, name, &param, NULL);
    params->paramGetValue(param, &value);
    return value;
}

static OfxStatus clip_components(Handle effect, Handle out_args) {
    const char *needed[] = {COLOUR, DISPARITY};
    props->setStringN(out_args, "uk.co.thefoundry.OfxNeededComp_Source", param_value(effect, "disparity") ? 2 : 1,
                      needed);
    props->setString(out_args, "uk.co.thefoundry.OfxNeededComp_Output", 0, COLOUR);
    props->setString(out_args, "uk.co.thefoundry.ImageEffectPropPassThroughClip", 0, "Source");
    return ST_OK;
}

static OfxStatus fetch_plane(Handle effect, const char *clip_name, const char *plane, OfxTime time, View *v) {
    Handle clip, image;
    if (effects->clipGetHandle(effect, clip_name, &clip, NULL) != ST_OK) return ST_FAILED;
    if (planes->clipGetImagePlane(clip, time, 0, plane, NULL, &image) != ST_OK) return ST_FAILED;
    return describe_image(image, v);
}

static OfxStatus render(Handle effect, Handle in_args) {
    char *plane = NULL;
    double time = 0.0;
    View src, dst, disparity;
    int with_disparity = param_value(effect, "disparity");
    if (props->getString(in_args, "OfxImageEffectPropRenderPlanes", 0, &plane) != ST_OK || !is(plane, COLOUR)) {
        messages->message(effect, "OfxMessageError", NULL, "not asked to render the colour plane");
        return ST_FAILED;
    }
    props->getDouble(in_args, "OfxPropTime", 0, &time);
    {
        Handle clip, clip_props;
        double rate = 0.0;
        effects->clipGetHandle(effect, "Source", &clip, &clip_props);
        props->getDouble(clip_props, "OfxImageEffectPropFrameRate", 0, &rate);
        messages->message(effect, "OfxMessageLog", NULL, "Source at %g frames per second", rate);
    }
    if (fetch_plane(effect, "Source", COLOUR, time, &src) != ST_OK) return ST_FAILED;
    if (fetch_plane(effect, "Output", COLOUR, time, &dst) != ST_OK) return ST_FAILED;
    if (with_disparity && fetch_plane(effect, "Source", DISPARITY, time, &disparity) != ST_OK) {
        messages->message(effect, "OfxMessageError", NULL, "no disparity plane");
        return ST_FAILED;
    }
    for (int y = dst.bounds.y1; y < dst.bounds.y2; ++y)
        for (int x = dst.bounds.x1; x < dst.bounds.x2; ++x) {
            float alpha = sample(&src, x, y, 3);
            for (int c = 0; c < 3; ++c) {
                float extra = with_disparity && c == 0 ? sample(&disparity, x, y, 0) : 0.0f;
                store(&dst, x, y, c, sample(&src, x, y, c) * alpha + extra);
            }
            store(&dst, x, y, 3, alpha);
        }
    {
        const View *fetched[] = {&src, &dst, &disparity};
        for (int i = 0; i < 2 + with_disparity; ++i) effects->clipReleaseImage(fetched[i]->image);
    }
    return ST_OK;
}

/* Describes the plugin, multi-planar, if the host is multi-planar and has the plane suite. */
static OfxStatus describe(Handle effect) {
    static const char *const contexts[] = {"OfxImageEffectContextFilter"};
    Handle p;
    if (!host_int("uk.co.thefoundry.OfxImageEffectPropMultiPlanar") || !planes) return ST_FAILED;
    describe_common(effect, "Planes", depths, 1, contexts, 1);
    effects->getPropertySet(effect, &p);
    return props->setInt(p, "uk.co.thefoundry.OfxImageEffectPropMultiPlanar", 0, 1);
}

static OfxStatus main_entry(const char *action, const void *handle, Handle in_args, Handle out_args) {
    Handle effect = (Handle)handle;
    if (is(action, "OfxActionDescribe")) return describe(effect);
    if (is(action, "OfxActionLoad") || is(action, "OfxActionUnload")) return ST_OK;
    if (is(action, "OfxImageEffectActionDescribeInContext")) {
        static const char *const rgba[] = {"OfxImageComponentRGBA"};
        Handle set, p;
        props->setStringN(define_clip(effect, "Source", 0), "OfxImageEffectPropSupportedComponents", 1, rgba);
        props->setStringN(define_clip(effect, "Output", 0), "OfxImageEffectPropSupportedComponents", 1, rgba);
        effects->getParamSet(effect, &set);
        params->paramDefine(set, "OfxParamTypeBoolean", "disparity", &p);
        return ST_OK;
    }
    if (is(action, "uk.co.thefoundry.OfxImageEffectActionGetClipComponents")) return clip_components(effect, out_args);
    if (is(action, "OfxImageEffectActionRender")) return render(effect, in_args);
    return ST_REPLY_DEFAULT;
}

EXPORT_PLUGIN("org.interaxial.test.planes")
