/* Test plugin: an identity. isIdentity names the clip chosen by its `pass` parameter (Source,
 * or the optional Matte clip, which may be left unconnected); render always fails, so any
 * output comes from the host passing the named clip through. */
#include "test_plugin.h"

static const char *const depths[] = {"OfxBitDepthFloat"};

static OfxStatus is_identity(Handle effect, Handle out_args) {
    Handle set, pass;
    int chosen = 0;
    effects->getParamSet(effect, &set);
    params->paramGetHandle(set, "pass", &pass, NULL);
    params->paramGetValue(pass, &chosen);
    props->setString(out_args, "OfxPropName", 0, chosen == 0 ? "Source" : "Matte");
    return ST_OK;
}

static OfxStatus main_entry(const char *action, const void *handle, Handle in_args, Handle out_args) {
    (void)in_args;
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
        return ST_OK;
    }
    if (is(action, "OfxImageEffectActionIsIdentity")) return is_identity(effect, out_args);
    if (is(action, "OfxImageEffectActionRender")) return ST_FAILED;
    return ST_REPLY_DEFAULT;
}

EXPORT_PLUGIN("org.interaxial.test.identity")
