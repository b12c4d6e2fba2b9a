/* Test plugin: calls a function no library defines. Linked without -z defs, the .so builds;
 * with immediate binding (RTLD_NOW) the host must refuse it at scan time. */
#include "test_plugin.h"

extern void interaxial_test_function_that_does_not_exist(void);

static OfxStatus main_entry(const char *action, const void *handle, Handle in_args, Handle out_args) {
    (void)handle, (void)in_args, (void)out_args;
    if (is(action, "OfxImageEffectActionRender")) interaxial_test_function_that_does_not_exist();
    return ST_REPLY_DEFAULT;
}

EXPORT_PLUGIN("org.interaxial.test.missingSymbol")
