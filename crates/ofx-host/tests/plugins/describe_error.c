/* Test plugin: posts an error message and fails its describe action. */
#include "test_plugin.h"

static OfxStatus main_entry(const char *action, const void *handle, Handle in_args, Handle out_args) {
    (void)in_args, (void)out_args;
    if (is(action, "OfxActionLoad") || is(action, "OfxActionUnload")) return ST_OK;
    if (is(action, "OfxActionDescribe")) {
        messages->message((void *)handle, "OfxMessageError", NULL, "licence %s not found", "TEST-42");
        return ST_FAILED;
    }
    return ST_REPLY_DEFAULT;
}

EXPORT_PLUGIN("org.interaxial.test.describeError")
