/* Test plugin: defines one parameter of every type and, when rendering, writes their values
 * (read through the variadic parameter suite) into the bottom row of its RGBA float output, one
 * value per pixel in R. Changing `gain` sets `count` to round(gain * 4) through paramSetValue. */
#include "test_plugin.h"

static const char *const depths[] = {"OfxBitDepthFloat"};

static Handle define_param(Handle effect, const char *type, const char *name) {
    Handle set, p;
    effects->getParamSet(effect, &set);
    params->paramDefine(set, type, name, &p);
    return p;
}

static void describe_params(Handle effect) {
    Handle p;
    p = define_param(effect, "OfxParamTypeInteger", "count");
    props->setInt(p, "OfxParamPropDefault", 0, 3);
    props->setInt(p, "OfxParamPropMin", 0, 0);
    props->setInt(p, "OfxParamPropMax", 0, 10);
    p = define_param(effect, "OfxParamTypeDouble", "gain");
    props->setDouble(p, "OfxParamPropDefault", 0, 0.5);
    props->setDouble(p, "OfxParamPropMin", 0, 0.0);
    props->setDouble(p, "OfxParamPropMax", 0, 2.0);
    props->setString(p, "OfxParamPropHint", 0, "Multiplies everything");
    p = define_param(effect, "OfxParamTypeBoolean", "flip");
    props->setInt(p, "OfxParamPropDefault", 0, 1);
    p = define_param(effect, "OfxParamTypeChoice", "mode");
    props->setString(p, "OfxParamPropChoiceOption", 0, "first");
    props->setString(p, "OfxParamPropChoiceOption", 1, "second");
    props->setString(p, "OfxParamPropChoiceOption", 2, "third");
    props->setInt(p, "OfxParamPropDefault", 0, 2);
    props->setString(p, "OfxParamPropHint", 0, "How to count.\nfirst: once\nsecond: twice");
    p = define_param(effect, "OfxParamTypeDouble2D", "offset");
    double offset[] = {1.5, -2.5};
    props->setDoubleN(p, "OfxParamPropDefault", 2, offset);
    p = define_param(effect, "OfxParamTypeInteger2D", "size");
    int size[] = {4, 5};
    props->setIntN(p, "OfxParamPropDefault", 2, size);
    p = define_param(effect, "OfxParamTypeDouble3D", "xyz");
    double xyz[] = {0.125, 0.25, 0.375};
    props->setDoubleN(p, "OfxParamPropDefault", 3, xyz);
    p = define_param(effect, "OfxParamTypeInteger3D", "ijk");
    int ijk[] = {7, 8, 9};
    props->setIntN(p, "OfxParamPropDefault", 3, ijk);
    p = define_param(effect, "OfxParamTypeRGB", "tint");
    double tint[] = {0.25, 0.5, 0.75};
    props->setDoubleN(p, "OfxParamPropDefault", 3, tint);
    p = define_param(effect, "OfxParamTypeRGBA", "colour");
    double colour[] = {0.1, 0.2, 0.3, 0.4};
    props->setDoubleN(p, "OfxParamPropDefault", 4, colour);
    p = define_param(effect, "OfxParamTypeString", "label");
    props->setString(p, "OfxParamPropDefault", 0, "hello");
    define_param(effect, "OfxParamTypeGroup", "advanced");
    define_param(effect, "OfxParamTypePushButton", "reset");
}

static Handle param(Handle effect, const char *name) {
    Handle set, p;
    effects->getParamSet(effect, &set);
    if (params->paramGetHandle(set, name, &p, NULL) != ST_OK) return NULL;
    return p;
}

static OfxStatus render(Handle effect, Handle in_args) {
    OfxTime time;
    View dst;
    float values[40];
    int n = 0;
    props->getDouble(in_args, "OfxPropTime", 0, &time);
    int count, flip, mode, size[2], ijk[3];
    double gain, offset[2], xyz[3], tint[3], colour[4], slope, area;
    char *label;
    OfxStatus s = ST_OK;
    s |= params->paramGetValue(param(effect, "count"), &count);
    s |= params->paramGetValueAtTime(param(effect, "gain"), time, &gain);
    s |= params->paramGetValue(param(effect, "flip"), &flip);
    s |= params->paramGetValue(param(effect, "mode"), &mode);
    s |= params->paramGetValueAtTime(param(effect, "offset"), time, &offset[0], &offset[1]);
    s |= params->paramGetValue(param(effect, "size"), &size[0], &size[1]);
    s |= params->paramGetValue(param(effect, "xyz"), &xyz[0], &xyz[1], &xyz[2]);
    s |= params->paramGetValueAtTime(param(effect, "ijk"), time, &ijk[0], &ijk[1], &ijk[2]);
    s |= params->paramGetValue(param(effect, "tint"), &tint[0], &tint[1], &tint[2]);
    s |= params->paramGetValue(param(effect, "colour"), &colour[0], &colour[1], &colour[2], &colour[3]);
    s |= params->paramGetValue(param(effect, "label"), &label);
    s |= params->paramGetDerivative(param(effect, "gain"), time, &slope);
    s |= params->paramGetIntegral(param(effect, "gain"), 0.0, 2.0, &area);
    if (s != ST_OK) {
        messages->message(effect, "OfxMessageError", NULL, "a parameter read failed");
        return ST_FAILED;
    }
    values[n++] = count;
    values[n++] = gain;
    values[n++] = flip;
    values[n++] = mode;
    values[n++] = offset[0];
    values[n++] = offset[1];
    values[n++] = size[0];
    values[n++] = size[1];
    for (int i = 0; i < 3; ++i) values[n++] = xyz[i];
    for (int i = 0; i < 3; ++i) values[n++] = ijk[i];
    for (int i = 0; i < 3; ++i) values[n++] = tint[i];
    for (int i = 0; i < 4; ++i) values[n++] = colour[i];
    values[n++] = strlen(label);
    values[n++] = label[0];
    values[n++] = slope;
    values[n++] = area;
    /* A group has no value: the host must refuse, not crash. */
    double nothing;
    values[n++] = params->paramGetValue(param(effect, "advanced"), &nothing) == ST_OK ? 1 : 0;
    messages->message(effect, "OfxMessageLog", NULL, "rendered %d values, label=%s", n, label);
    if (fetch(effect, "Output", time, &dst) != ST_OK) return ST_FAILED;
    for (int y = dst.bounds.y1; y < dst.bounds.y2; ++y)
        for (int x = dst.bounds.x1; x < dst.bounds.x2; ++x)
            for (int c = 0; c < dst.channels; ++c)
                store(&dst, x, y, c, (y == 0 && c == 0 && x < n) ? values[x] : 0.0f);
    effects->clipReleaseImage(dst.image);
    return ST_OK;
}

static OfxStatus instance_changed(Handle effect, Handle in_args) {
    char *name;
    double gain;
    props->getString(in_args, "OfxPropName", 0, &name);
    if (!is(name, "gain")) return ST_REPLY_DEFAULT;
    params->paramGetValue(param(effect, "gain"), &gain);
    return params->paramSetValue(param(effect, "count"), (int)(gain * 4 + 0.5));
}

static OfxStatus main_entry(const char *action, const void *handle, Handle in_args, Handle out_args) {
    (void)out_args;
    Handle effect = (Handle)handle;
    if (is(action, "OfxActionLoad") || is(action, "OfxActionUnload")) return ST_OK;
    if (is(action, "OfxActionDescribe")) {
        static const char *const contexts[] = {"OfxImageEffectContextGeneral"};
        describe_common(effect, "Every parameter", depths, 1, contexts, 1);
        return ST_OK;
    }
    if (is(action, "OfxImageEffectActionDescribeInContext")) {
        define_clip(effect, "Source", 0);
        define_clip(effect, "Output", 0);
        describe_params(effect);
        return ST_OK;
    }
    if (is(action, "OfxActionInstanceChanged")) return instance_changed(effect, in_args);
    if (is(action, "OfxImageEffectActionRender")) return render(effect, in_args);
    return ST_REPLY_DEFAULT;
}

EXPORT_PLUGIN("org.interaxial.test.params")
