/* Test plugin: changes the output's size through its region of definition. By default it
 * doubles the width (the output repeats Source side by side, as a left|right packer would);
 * built with -DCROP it keeps the middle half of the columns, starting at x = width / 4, so the
 * output's region does not start at the origin. It asks for Source's whole region of
 * definition as its region of interest. */
#include "test_plugin.h"

#ifdef CROP
#define IDENTIFIER "org.interaxial.test.crop"
#else
#define IDENTIFIER "org.interaxial.test.widen"
#endif

static const char *const depths[] = {"OfxBitDepthFloat"};

static OfxStatus source_rod(Handle effect, OfxTime time, RectD *rod) {
    Handle source;
    if (effects->clipGetHandle(effect, "Source", &source, NULL) != ST_OK) return ST_FAILED;
    return effects->clipGetRegionOfDefinition(source, time, rod);
}

static OfxStatus region_of_definition(Handle effect, Handle in_args, Handle out_args) {
    OfxTime time;
    RectD rod;
    props->getDouble(in_args, "OfxPropTime", 0, &time);
    if (source_rod(effect, time, &rod) != ST_OK) return ST_FAILED;
    double width = rod.x2 - rod.x1;
#ifdef CROP
    rod.x1 += width / 4;
    rod.x2 = rod.x1 + width / 2;
#else
    rod.x2 = rod.x1 + 2 * width;
#endif
    props->setDoubleN(out_args, "OfxImageEffectPropRegionOfDefinition", 4, &rod.x1);
    return ST_OK;
}

static OfxStatus regions_of_interest(Handle effect, Handle in_args, Handle out_args) {
    OfxTime time;
    RectD rod;
    props->getDouble(in_args, "OfxPropTime", 0, &time);
    if (source_rod(effect, time, &rod) != ST_OK) return ST_FAILED;
    props->setDoubleN(out_args, "OfxImageClipPropRoI_Source", 4, &rod.x1);
    return ST_OK;
}

static OfxStatus render(Handle effect, Handle in_args) {
    OfxTime time;
    RectI window;
    View src, dst;
    props->getDouble(in_args, "OfxPropTime", 0, &time);
    props->getIntN(in_args, "OfxImageEffectPropRenderWindow", 4, &window.x1);
    if (fetch(effect, "Source", time, &src) != ST_OK) return ST_FAILED;
    if (fetch(effect, "Output", time, &dst) != ST_OK) return ST_FAILED;
    int width = src.bounds.x2 - src.bounds.x1;
    if (window.x1 < dst.bounds.x1 || window.x2 > dst.bounds.x2) return ST_FAILED;
    for (int y = window.y1; y < window.y2; ++y)
        for (int x = window.x1; x < window.x2; ++x)
            for (int c = 0; c < dst.channels; ++c)
                store(&dst, x, y, c, sample(&src, src.bounds.x1 + (x - src.bounds.x1) % width, y, c));
    effects->clipReleaseImage(src.image);
    effects->clipReleaseImage(dst.image);
    return ST_OK;
}

static OfxStatus main_entry(const char *action, const void *handle, Handle in_args, Handle out_args) {
    Handle effect = (Handle)handle;
    if (is(action, "OfxActionLoad") || is(action, "OfxActionUnload")) return ST_OK;
    if (is(action, "OfxActionDescribe")) {
        static const char *const contexts[] = {"OfxImageEffectContextFilter"};
        describe_common(effect, "Regions", depths, 1, contexts, 1);
        return ST_OK;
    }
    if (is(action, "OfxImageEffectActionDescribeInContext")) {
        define_clip(effect, "Source", 0);
        define_clip(effect, "Output", 0);
        return ST_OK;
    }
    if (is(action, "OfxImageEffectActionGetRegionOfDefinition")) return region_of_definition(effect, in_args, out_args);
    if (is(action, "OfxImageEffectActionGetRegionsOfInterest")) return regions_of_interest(effect, in_args, out_args);
    if (is(action, "OfxImageEffectActionRender")) return render(effect, in_args);
    return ST_REPLY_DEFAULT;
}

EXPORT_PLUGIN(IDENTIFIER)
