/* Test plugin: a Filter that is not view-aware and mixes the two views of Source through the
 * Vegas stereoscopic suite, as stereo mixers do: out = (1 - mix) * left + mix * right, in
 * every view it renders. Without the suite, or in a host without views, it fails. */
#include "test_plugin.h"

static const char *const depths[] = {"OfxBitDepthFloat"};

static OfxStatus stereo_view(Handle effect, OfxTime time, int view, View *v) {
    Handle source, image;
    effects->clipGetHandle(effect, "Source", &source, NULL);
    if (vegas->clipGetStereoscopicImage(source, time, view, NULL, &image) != ST_OK) return ST_FAILED;
    return describe_image(image, v);
}

static OfxStatus render(Handle effect, Handle in_args) {
    OfxTime time;
    int views = 0;
    double mix;
    Handle set, mix_param;
    View left, right, dst;
    if (vegas == NULL) return ST_FAILED;
    props->getDouble(in_args, "OfxPropTime", 0, &time);
    if (props->getInt(in_args, "OfxImageEffectPropViewsToRender", 0, &views) != ST_OK || views != 2) {
        messages->message(effect, "OfxMessageError", NULL, "needs a stereo input");
        return ST_FAILED;
    }
    effects->getParamSet(effect, &set);
    params->paramGetHandle(set, "mix", &mix_param, NULL);
    params->paramGetValue(mix_param, &mix);
    if (stereo_view(effect, time, 0, &left) != ST_OK || stereo_view(effect, time, 1, &right) != ST_OK) return ST_FAILED;
    if (fetch(effect, "Output", time, &dst) != ST_OK) return ST_FAILED;
    for (int y = dst.bounds.y1; y < dst.bounds.y2; ++y)
        for (int x = dst.bounds.x1; x < dst.bounds.x2; ++x)
            for (int c = 0; c < dst.channels; ++c)
                store(&dst, x, y, c,
                      (float)((1 - mix) * sample(&left, x, y, c) + mix * sample(&right, x, y, c)));
    effects->clipReleaseImage(left.image);
    effects->clipReleaseImage(right.image);
    effects->clipReleaseImage(dst.image);
    return ST_OK;
}

static OfxStatus main_entry(const char *action, const void *handle, Handle in_args, Handle out_args) {
    (void)out_args;
    Handle effect = (Handle)handle;
    if (is(action, "OfxActionLoad") || is(action, "OfxActionUnload")) return ST_OK;
    if (is(action, "OfxActionDescribe")) {
        static const char *const contexts[] = {"OfxImageEffectContextFilter"};
        describe_common(effect, "Mix views", depths, 1, contexts, 1);
        return ST_OK;
    }
    if (is(action, "OfxImageEffectActionDescribeInContext")) {
        Handle set, p;
        define_clip(effect, "Source", 0);
        define_clip(effect, "Output", 0);
        effects->getParamSet(effect, &set);
        params->paramDefine(set, "OfxParamTypeDouble", "mix", &p);
        props->setDouble(p, "OfxParamPropDefault", 0, 0.5);
        props->setDouble(p, "OfxParamPropMin", 0, 0.0);
        props->setDouble(p, "OfxParamPropMax", 0, 1.0);
        return ST_OK;
    }
    if (is(action, "OfxImageEffectActionRender")) return render(effect, in_args);
    return ST_REPLY_DEFAULT;
}

EXPORT_PLUGIN("org.interaxial.test.mixer")
