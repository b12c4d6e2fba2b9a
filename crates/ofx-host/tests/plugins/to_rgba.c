/* Test plugin: RGB in, RGBA out (alpha = 1). Its Source clip accepts RGB only and its Output
 * clip RGBA only, so the host must give each clip the components it declares. */
#include "test_plugin.h"

static const char *const depths[] = {"OfxBitDepthFloat"};

static OfxStatus render(Handle effect, Handle in_args) {
    OfxTime time;
    View src, dst;
    props->getDouble(in_args, "OfxPropTime", 0, &time);
    if (fetch(effect, "Source", time, &src) != ST_OK) return ST_FAILED;
    if (fetch(effect, "Output", time, &dst) != ST_OK || src.channels != 3 || dst.channels != 4) {
        messages->message(effect, "OfxMessageError", NULL, "expected RGB in and RGBA out, got %d and %d channels",
                          src.channels, dst.channels);
        return ST_FAILED;
    }
    for (int y = dst.bounds.y1; y < dst.bounds.y2; ++y)
        for (int x = dst.bounds.x1; x < dst.bounds.x2; ++x)
            for (int c = 0; c < 4; ++c) store(&dst, x, y, c, c < 3 ? sample(&src, x, y, c) : 1.0f);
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
        describe_common(effect, "To RGBA", depths, 1, contexts, 1);
        return ST_OK;
    }
    if (is(action, "OfxImageEffectActionDescribeInContext")) {
        Handle p;
        effects->clipDefine(effect, "Source", &p);
        props->setString(p, "OfxImageEffectPropSupportedComponents", 0, "OfxImageComponentRGB");
        effects->clipDefine(effect, "Output", &p);
        props->setString(p, "OfxImageEffectPropSupportedComponents", 0, "OfxImageComponentRGBA");
        return ST_OK;
    }
    if (is(action, "OfxImageEffectActionRender")) return render(effect, in_args);
    return ST_REPLY_DEFAULT;
}

EXPORT_PLUGIN("org.interaxial.test.toRgba")
