/* Test plugin: a colour lookup through a parametric parameter. `lookup` has three curves
 * (red, green, blue), each the identity (0,0)-(1,1) by default; the output's colour channel c
 * is curve c at the input's value, alpha kept. */
#include "test_plugin.h"

static const char *const depths[] = {"OfxBitDepthFloat"};

static OfxStatus render(Handle effect, Handle in_args) {
    OfxTime time;
    Handle set, lookup;
    View src, dst;
    if (parametric == NULL) return ST_FAILED;
    props->getDouble(in_args, "OfxPropTime", 0, &time);
    effects->getParamSet(effect, &set);
    params->paramGetHandle(set, "lookup", &lookup, NULL);
    if (fetch(effect, "Source", time, &src) != ST_OK) return ST_FAILED;
    if (fetch(effect, "Output", time, &dst) != ST_OK) return ST_FAILED;
    for (int y = dst.bounds.y1; y < dst.bounds.y2; ++y)
        for (int x = dst.bounds.x1; x < dst.bounds.x2; ++x)
            for (int c = 0; c < dst.channels; ++c) {
                double value = sample(&src, x, y, c);
                if (c < 3 && parametric->getValue(lookup, c, time, value, &value) != ST_OK) return ST_FAILED;
                store(&dst, x, y, c, (float)value);
            }
    effects->clipReleaseImage(src.image);
    effects->clipReleaseImage(dst.image);
    return ST_OK;
}

static OfxStatus describe_in_context(Handle effect) {
    Handle set, p, param;
    static const char *const labels[] = {"Red", "Green", "Blue"};
    define_clip(effect, "Source", 0);
    define_clip(effect, "Output", 0);
    effects->getParamSet(effect, &set);
    if (parametric == NULL) return ST_FAILED;
    params->paramDefine(set, "OfxParamTypeParametric", "lookup", &p);
    props->setInt(p, "OfxParamPropParametricDimension", 0, 3);
    props->setStringN(p, "OfxParamPropDimensionLabel", 3, labels);
    params->paramGetHandle(set, "lookup", &param, NULL);
    for (int curve = 0; curve < 3; ++curve) {
        if (parametric->addControlPoint(param, curve, 0, 0.0, 0.0, 0) != ST_OK) return ST_FAILED;
        if (parametric->addControlPoint(param, curve, 0, 1.0, 1.0, 0) != ST_OK) return ST_FAILED;
    }
    return ST_OK;
}

static OfxStatus main_entry(const char *action, const void *handle, Handle in_args, Handle out_args) {
    (void)out_args;
    Handle effect = (Handle)handle;
    if (is(action, "OfxActionLoad") || is(action, "OfxActionUnload")) return ST_OK;
    if (is(action, "OfxActionDescribe")) {
        static const char *const contexts[] = {"OfxImageEffectContextFilter"};
        describe_common(effect, "Curves", depths, 1, contexts, 1);
        return ST_OK;
    }
    if (is(action, "OfxImageEffectActionDescribeInContext")) return describe_in_context(effect);
    if (is(action, "OfxImageEffectActionRender")) return render(effect, in_args);
    return ST_REPLY_DEFAULT;
}

EXPORT_PLUGIN("org.interaxial.test.curves")
