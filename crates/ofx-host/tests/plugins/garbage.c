/* Test plugin: misuses the API in every way a careless plugin might, checks the host answers
 * each misuse with the right status (describe fails with a message naming the first wrong
 * answer), then asks for a nonsense depth in its clip preferences. */
#include <stdio.h>

#include "test_plugin.h"

static const char *const depths[] = {"OfxBitDepthFloat"};
static char failure[256];

#define EXPECT(call, status)                                                                       \
    do {                                                                                           \
        int got = (call);                                                                          \
        if (got != (status) && failure[0] == 0) snprintf(failure, sizeof failure, "%s gave %d", #call, got); \
    } while (0)

static void misuse(Handle effect) {
    Handle p, clip, bogus = (Handle)(size_t)0xdeadbeef;
    int i;
    double d;
    char *s;
    effects->getPropertySet(effect, &p);
    EXPECT(props->getInt(host->host, "NoSuchProperty", 0, &i), ST_ERR_UNKNOWN);
    EXPECT(props->setInt(host->host, "OfxPropName", 0, 1), ST_ERR_VALUE);
    EXPECT(props->getDouble(host->host, "OfxImageEffectPropSupportsTiles", 0, &d), ST_ERR_VALUE);
    EXPECT(props->getString(host->host, "OfxImageEffectPropSupportedPixelDepths", 99, &s), ST_ERR_BAD_INDEX);
    EXPECT(props->getString(host->host, "OfxImageEffectPropSupportedPixelDepths", -1, &s), ST_ERR_BAD_INDEX);
    EXPECT(props->setInt(bogus, "OfxPropLabel", 0, 1), ST_ERR_BAD_HANDLE);
    EXPECT(props->setInt(NULL, "OfxPropLabel", 0, 1), ST_ERR_BAD_HANDLE);
    EXPECT(props->setString(p, NULL, 0, "x"), ST_ERR_VALUE);
    EXPECT(props->setString(p, "OfxPropLabel", 0, NULL), ST_ERR_VALUE);
    EXPECT(props->getInt(p, "OfxPropLabel", 0, NULL), ST_ERR_VALUE);
    EXPECT(props->setString(p, "com.example.PrivateProperty", 0, "mine"), ST_OK);
    EXPECT(props->getString(p, "com.example.PrivateProperty", 0, &s), ST_OK);
    EXPECT(effects->clipGetHandle(effect, "NoSuchClip", &clip, NULL), ST_ERR_UNKNOWN);
    EXPECT(effects->getPropertySet(bogus, &p), ST_ERR_BAD_HANDLE);
    EXPECT(effects->clipReleaseImage(bogus), ST_ERR_BAD_HANDLE);
    EXPECT(params->paramGetValue(bogus, &i), ST_ERR_BAD_HANDLE);
    EXPECT(host->fetchSuite(host->host, "NoSuchSuite", 1) == NULL ? ST_OK : ST_FAILED, ST_OK);
}

static OfxStatus main_entry(const char *action, const void *handle, Handle in_args, Handle out_args) {
    (void)in_args;
    Handle effect = (Handle)handle;
    if (is(action, "OfxActionLoad") || is(action, "OfxActionUnload")) return ST_OK;
    if (is(action, "OfxActionDescribe")) {
        static const char *const contexts[] = {"OfxImageEffectContextFilter"};
        describe_common(effect, "Garbage", depths, 1, contexts, 1);
        misuse(effect);
        if (failure[0]) {
            messages->message(effect, "OfxMessageError", NULL, "%s", failure);
            return ST_FAILED;
        }
        return ST_OK;
    }
    if (is(action, "OfxImageEffectActionDescribeInContext")) {
        define_clip(effect, "Source", 0);
        define_clip(effect, "Output", 0);
        return ST_OK;
    }
    if (is(action, "OfxImageEffectActionGetClipPreferences")) {
        props->setString(out_args, "OfxImageClipPropDepth_Output", 0, "OfxBitDepthBogus");
        return ST_OK;
    }
    return ST_REPLY_DEFAULT;
}

EXPORT_PLUGIN("org.interaxial.test.garbage")
