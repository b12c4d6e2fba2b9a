/* Test plugin: needs on-screen interacts. Its describe asks for the interact suite and a host
 * property no host defines, and returns kOfxStatErrMissingHostFeature when the suite is absent. */
#include "test_plugin.h"

static OfxStatus main_entry(const char *action, const void *handle, Handle in_args, Handle out_args) {
    (void)handle, (void)in_args, (void)out_args;
    if (is(action, "OfxActionLoad") || is(action, "OfxActionUnload")) return ST_OK;
    if (is(action, "OfxActionDescribe")) {
        int viewer = 0;
        props->getInt(host->host, "org.interaxial.test.HostPropViewer", 0, &viewer);
        if (!host->fetchSuite(host->host, "OfxInteractSuite", 1)) return 4; /* kOfxStatErrMissingHostFeature */
        return ST_OK;
    }
    return ST_REPLY_DEFAULT;
}

EXPORT_PLUGIN("org.interaxial.test.lacking")
