/* Test plugin: an identity. isIdentity names the clip chosen by its `pass` parameter (Source,
 * the optional Matte clip, which may be left unconnected, or Source one frame earlier, as a
 * time offset does); render always fails, so any output comes from the host passing the named
 * clip through. */
#include "test_plugin.h"

static const char *const depths[] = {"OfxBitDepthFloat"};

static OfxStatus is_identity(Handle effect, Handle in_args, Handle out_args) {
    Handle set, pass;
    int chosen = 0;
    effects->getParamSet(effect, &set);
    params->paramGetHandle(set, "pass", &pass, NULL);
    params->paramGetValue(pass, &chosen);
    props->setString(out_args, "OfxPropName", 0, chosen == 1 ? "Matte" : "Source");
    if (chosen == 2) {
        double time = 0.0;
        props->getDouble(in_args, "OfxPropTime", 0, &time);
        props->setDouble(out_args, "OfxPropTime", 0, time - 1.0);
    }
    return ST_OK;
}

static OfxStatus main_entry(const char *action, const void *handle, Handle in_args, Handle out_args) {
    Handle effect = (Handle)handle;
    if (is(action, "OfxActionLoad") || is(action, "OfxActionUnload")) return ST_OK;
    if (is(action, "OfxActionDescribe")) {
        static const char *const contexts[] = {"OfxImageEffectContextGeneral"};
        describe_common(effect, "Identity", depths, 1, contexts, 1);
        return ST_OK;
    }
    if (is(action, "OfxImageEffectActionDescribeInContext")) {
        Handle set, p;
        define_clip(effect, "Source", 0);
        define_clip(effect, "Matte", 1);
        define_clip(effect, "Output", 0);
        effects->getParamSet(effect, &set);
        params->paramDefine(set, "OfxParamTypeChoice", "pass", &p);
        props->setString(p, "OfxParamPropChoiceOption", 0, "Source");
        props->setString(p, "OfxParamPropChoiceOption", 1, "Matte");
        props->setString(p, "OfxParamPropChoiceOption", 2, "Previous");
        return ST_OK;
    }
    if (is(action, "OfxImageEffectActionIsIdentity")) return is_identity(effect, in_args, out_args);
    if (is(action, "OfxImageEffectActionRender")) return ST_FAILED;
    return ST_REPLY_DEFAULT;
}

EXPORT_PLUGIN("org.interaxial.test.identity")
