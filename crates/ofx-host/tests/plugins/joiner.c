/* Test plugin: a view-aware General-context joiner. Its Left and Right clips are mono; in each
 * view it renders it copies the clip of that view (view 0: Left, view 1: Right) to the output,
 * so a stereo output takes its right view from Right. */
#include "test_plugin.h"

static const char *const depths[] = {"OfxBitDepthFloat"};

static OfxStatus render(Handle effect, Handle in_args) {
    OfxTime time;
    int view = 0;
    View src, dst;
    props->getDouble(in_args, "OfxPropTime", 0, &time);
    props->getInt(in_args, "uk.co.thefoundry.OfxImageEffectPropView", 0, &view);
    if (fetch(effect, view == 0 ? "Left" : "Right", time, &src) != ST_OK) return ST_FAILED;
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
        static const char *const contexts[] = {"OfxImageEffectContextGeneral"};
        Handle p;
        describe_common(effect, "Join views", depths, 1, contexts, 1);
        effects->getPropertySet(effect, &p);
        props->setInt(p, "uk.co.thefoundry.OfxImageEffectPropViewAware", 0, 1);
        return ST_OK;
    }
    if (is(action, "OfxImageEffectActionDescribeInContext")) {
        define_clip(effect, "Left", 0);
        define_clip(effect, "Right", 0);
        define_clip(effect, "Output", 0);
        return ST_OK;
    }
    if (is(action, "OfxImageEffectActionRender")) return render(effect, in_args);
    return ST_REPLY_DEFAULT;
}

EXPORT_PLUGIN("org.interaxial.test.joiner")
