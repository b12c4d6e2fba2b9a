/* Test plugin: inverts the colour channels of Source (1 - x), keeps alpha. Filter and General
 * contexts. Built with -DBYTE_ONLY it declares only 8-bit support, to test depth negotiation. */
#include "test_plugin.h"

#ifdef BYTE_ONLY
#define IDENTIFIER "org.interaxial.test.invert8"
static const char *const depths[] = {"OfxBitDepthByte"};
#else
#define IDENTIFIER "org.interaxial.test.invert"
static const char *const depths[] = {"OfxBitDepthByte", "OfxBitDepthFloat"};
#endif

static OfxStatus render(Handle effect, Handle in_args) {
    OfxTime time;
    RectI window;
    View src, dst;
    props->getDouble(in_args, "OfxPropTime", 0, &time);
    props->getIntN(in_args, "OfxImageEffectPropRenderWindow", 4, &window.x1);
    if (fetch(effect, "Source", time, &src) != ST_OK) return ST_FAILED;
    if (fetch(effect, "Output", time, &dst) != ST_OK) {
        effects->clipReleaseImage(src.image);
        return ST_FAILED;
    }
    if (src.channels != dst.channels || src.byte_depth != dst.byte_depth) {
        messages->message(effect, "OfxMessageError", NULL, "Source and Output formats differ (%d vs %d channels)",
                          src.channels, dst.channels);
        effects->clipReleaseImage(src.image);
        effects->clipReleaseImage(dst.image);
        return ST_FAILED;
    }
    for (int y = window.y1; y < window.y2; ++y)
        for (int x = window.x1; x < window.x2; ++x)
            for (int c = 0; c < dst.channels; ++c) {
                float v = sample(&src, x, y, c);
                store(&dst, x, y, c, c == 3 ? v : 1.0f - v);
            }
    effects->clipReleaseImage(src.image);
    effects->clipReleaseImage(dst.image);
    return ST_OK;
}

static OfxStatus main_entry(const char *action, const void *handle, Handle in_args, Handle out_args) {
    (void)out_args;
    Handle effect = (Handle)handle;
    if (is(action, "OfxActionLoad") || is(action, "OfxActionUnload")) return ST_OK;
    if (is(action, "OfxActionDescribe")) {
        static const char *const contexts[] = {"OfxImageEffectContextFilter", "OfxImageEffectContextGeneral"};
        describe_common(effect, "Invert", depths, sizeof depths / sizeof *depths, contexts, 2);
        return ST_OK;
    }
    if (is(action, "OfxImageEffectActionDescribeInContext")) {
        define_clip(effect, "Source", 0);
        define_clip(effect, "Output", 0);
        return ST_OK;
    }
    if (is(action, "OfxImageEffectActionRender")) return render(effect, in_args);
    return ST_REPLY_DEFAULT;
}

EXPORT_PLUGIN(IDENTIFIER)
