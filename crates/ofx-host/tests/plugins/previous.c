/* Test plugin: temporal clip access. Outputs the previous frame of Source (t - 1) times its
 * animated `gain` at t, read with paramGetValueAtTime; says through getFramesNeeded that it
 * needs frames t - 1 to t. */
#include "test_plugin.h"

static const char *const depths[] = {"OfxBitDepthFloat"};

static OfxStatus frames_needed(Handle in_args, Handle out_args) {
    OfxTime time;
    props->getDouble(in_args, "OfxPropTime", 0, &time);
    double range[] = {time - 1, time};
    props->setDoubleN(out_args, "OfxImageClipPropFrameRange_Source", 2, range);
    return ST_OK;
}

static OfxStatus render(Handle effect, Handle in_args) {
    OfxTime time;
    double gain;
    Handle set, gain_param;
    View src, dst;
    props->getDouble(in_args, "OfxPropTime", 0, &time);
    effects->getParamSet(effect, &set);
    params->paramGetHandle(set, "gain", &gain_param, NULL);
    params->paramGetValueAtTime(gain_param, time, &gain);
    if (fetch(effect, "Source", time - 1, &src) != ST_OK) return ST_FAILED;
    if (fetch(effect, "Output", time, &dst) != ST_OK) return ST_FAILED;
    for (int y = dst.bounds.y1; y < dst.bounds.y2; ++y)
        for (int x = dst.bounds.x1; x < dst.bounds.x2; ++x)
            for (int c = 0; c < dst.channels; ++c) store(&dst, x, y, c, (float)(gain * sample(&src, x, y, c)));
    effects->clipReleaseImage(src.image);
    effects->clipReleaseImage(dst.image);
    return ST_OK;
}

static OfxStatus main_entry(const char *action, const void *handle, Handle in_args, Handle out_args) {
    Handle effect = (Handle)handle;
    if (is(action, "OfxActionLoad") || is(action, "OfxActionUnload")) return ST_OK;
    if (is(action, "OfxActionDescribe")) {
        static const char *const contexts[] = {"OfxImageEffectContextFilter"};
        Handle p;
        describe_common(effect, "Previous frame", depths, 1, contexts, 1);
        effects->getPropertySet(effect, &p);
        props->setInt(p, "OfxImageEffectPropTemporalClipAccess", 0, 1);
        return ST_OK;
    }
    if (is(action, "OfxImageEffectActionDescribeInContext")) {
        Handle set, p;
        p = define_clip(effect, "Source", 0);
        props->setInt(p, "OfxImageEffectPropTemporalClipAccess", 0, 1);
        define_clip(effect, "Output", 0);
        effects->getParamSet(effect, &set);
        params->paramDefine(set, "OfxParamTypeDouble", "gain", &p);
        props->setDouble(p, "OfxParamPropDefault", 0, 1.0);
        props->setDouble(p, "OfxParamPropMin", 0, 0.0);
        props->setDouble(p, "OfxParamPropMax", 0, 4.0);
        return ST_OK;
    }
    if (is(action, "OfxImageEffectActionGetFramesNeeded")) return frames_needed(in_args, out_args);
    if (is(action, "OfxImageEffectActionRender")) return render(effect, in_args);
    return ST_REPLY_DEFAULT;
}

EXPORT_PLUGIN("org.interaxial.test.previous")
