/* Test plugin: view-aware (Nuke extension) Filter that outputs, for every view it renders, the
 * view chosen by its `view` parameter, fetched through the plane suite v2. Like several stereo
 * plugins, it refuses to render unless the Vegas stereoscopic suite is present too. */
#include "test_plugin.h"

static const char *const depths[] = {"OfxBitDepthFloat"};

static OfxStatus render(Handle effect, Handle in_args) {
    OfxTime time;
    int rendered_view, wanted, count;
    Handle set, view_param, source, image;
    View src, dst;
    const char *view_name;
    if (planes == NULL || vegas == NULL) return ST_FAILED;
    props->getDouble(in_args, "OfxPropTime", 0, &time);
    if (props->getInt(in_args, "uk.co.thefoundry.OfxImageEffectPropView", 0, &rendered_view) != ST_OK) return ST_FAILED;
    effects->getParamSet(effect, &set);
    params->paramGetHandle(set, "view", &view_param, NULL);
    params->paramGetValue(view_param, &wanted);
    if (planes->getViewCount(effect, &count) != ST_OK || wanted >= count) return ST_FAILED;
    if (planes->getViewName(effect, wanted, &view_name) != ST_OK) return ST_FAILED;
    messages->message(effect, "OfxMessageLog", NULL, "view %d of %d is %s", wanted, count, view_name);
    effects->clipGetHandle(effect, "Source", &source, NULL);
    if (planes->clipGetImagePlane(source, time, wanted, "uk.co.thefoundry.OfxImagePlaneColour", NULL, &image) != ST_OK)
        return ST_FAILED;
    describe_image(image, &src);
    if (fetch(effect, "Output", time, &dst) != ST_OK) return ST_FAILED;
    copy_pixels(&src, &dst);
    effects->clipReleaseImage(src.image);
    effects->clipReleaseImage(dst.image);
    return ST_OK;
}

static OfxStatus main_entry(const char *action, const void *handle, Handle in_args, Handle out_args) {
    (void)out_args;
    Handle effect = (Handle)handle;
    if (is(action, "OfxActionLoad") || is(action, "OfxActionUnload")) return ST_OK;
    if (is(action, "OfxActionDescribe")) {
        static const char *const contexts[] = {"OfxImageEffectContextFilter"};
        Handle p;
        describe_common(effect, "One view", depths, 1, contexts, 1);
        effects->getPropertySet(effect, &p);
        props->setInt(p, "uk.co.thefoundry.OfxImageEffectPropViewAware", 0, 1);
        return ST_OK;
    }
    if (is(action, "OfxImageEffectActionDescribeInContext")) {
        Handle set, p;
        define_clip(effect, "Source", 0);
        define_clip(effect, "Output", 0);
        effects->getParamSet(effect, &set);
        params->paramDefine(set, "OfxParamTypeChoice", "view", &p);
        props->setString(p, "OfxParamPropChoiceOption", 0, "Left");
        props->setString(p, "OfxParamPropChoiceOption", 1, "Right");
        return ST_OK;
    }
    if (is(action, "OfxImageEffectActionRender")) return render(effect, in_args);
    return ST_REPLY_DEFAULT;
}

EXPORT_PLUGIN("org.interaxial.test.views")
