/*
 * The few OpenFX declarations the test plugins need, written for these tests (layout as in the
 * OpenFX C API: each suite is a struct of function pointers in header order), plus helpers every
 * test plugin shares: fetching the suites in setHost and the plugin table.
 */
#ifndef INTERAXIAL_TEST_PLUGIN_H
#define INTERAXIAL_TEST_PLUGIN_H

#include <stddef.h>
#include <string.h>

typedef int OfxStatus;
typedef double OfxTime;
typedef void *Handle; /* every OFX handle is an opaque pointer */

#define HELPER static __attribute__((unused))

#define ST_OK 0
#define ST_FAILED 1
#define ST_ERR_UNKNOWN 3
#define ST_ERR_BAD_HANDLE 9
#define ST_ERR_BAD_INDEX 10
#define ST_ERR_VALUE 11
#define ST_REPLY_DEFAULT 14

typedef struct { int x1, y1, x2, y2; } RectI;
typedef struct { double x1, y1, x2, y2; } RectD;

typedef struct Host {
    Handle host;
    const void *(*fetchSuite)(Handle host, const char *name, int version);
} Host;

typedef struct Plugin {
    const char *pluginApi;
    int apiVersion;
    const char *pluginIdentifier;
    unsigned int pluginVersionMajor, pluginVersionMinor;
    void (*setHost)(Host *host);
    OfxStatus (*mainEntry)(const char *action, const void *handle, Handle inArgs, Handle outArgs);
} Plugin;

typedef struct PropertySuite {
    OfxStatus (*setPointer)(Handle, const char *, int, void *);
    OfxStatus (*setString)(Handle, const char *, int, const char *);
    OfxStatus (*setDouble)(Handle, const char *, int, double);
    OfxStatus (*setInt)(Handle, const char *, int, int);
    OfxStatus (*setPointerN)(Handle, const char *, int, void *const *);
    OfxStatus (*setStringN)(Handle, const char *, int, const char *const *);
    OfxStatus (*setDoubleN)(Handle, const char *, int, const double *);
    OfxStatus (*setIntN)(Handle, const char *, int, const int *);
    OfxStatus (*getPointer)(Handle, const char *, int, void **);
    OfxStatus (*getString)(Handle, const char *, int, char **);
    OfxStatus (*getDouble)(Handle, const char *, int, double *);
    OfxStatus (*getInt)(Handle, const char *, int, int *);
    OfxStatus (*getPointerN)(Handle, const char *, int, void **);
    OfxStatus (*getStringN)(Handle, const char *, int, char **);
    OfxStatus (*getDoubleN)(Handle, const char *, int, double *);
    OfxStatus (*getIntN)(Handle, const char *, int, int *);
    OfxStatus (*reset)(Handle, const char *);
    OfxStatus (*getDimension)(Handle, const char *, int *);
} PropertySuite;

typedef struct ImageEffectSuite {
    OfxStatus (*getPropertySet)(Handle effect, Handle *props);
    OfxStatus (*getParamSet)(Handle effect, Handle *params);
    OfxStatus (*clipDefine)(Handle effect, const char *name, Handle *props);
    OfxStatus (*clipGetHandle)(Handle effect, const char *name, Handle *clip, Handle *props);
    OfxStatus (*clipGetPropertySet)(Handle clip, Handle *props);
    OfxStatus (*clipGetImage)(Handle clip, OfxTime time, const RectD *region, Handle *image);
    OfxStatus (*clipReleaseImage)(Handle image);
    OfxStatus (*clipGetRegionOfDefinition)(Handle clip, OfxTime time, RectD *rod);
    int (*abort)(Handle effect);
    OfxStatus (*imageMemoryAlloc)(Handle effect, size_t bytes, Handle *memory);
    OfxStatus (*imageMemoryFree)(Handle memory);
    OfxStatus (*imageMemoryLock)(Handle memory, void **data);
    OfxStatus (*imageMemoryUnlock)(Handle memory);
} ImageEffectSuite;

typedef struct ParameterSuite {
    OfxStatus (*paramDefine)(Handle set, const char *type, const char *name, Handle *props);
    OfxStatus (*paramGetHandle)(Handle set, const char *name, Handle *param, Handle *props);
    OfxStatus (*paramSetGetPropertySet)(Handle set, Handle *props);
    OfxStatus (*paramGetPropertySet)(Handle param, Handle *props);
    OfxStatus (*paramGetValue)(Handle param, ...);
    OfxStatus (*paramGetValueAtTime)(Handle param, OfxTime time, ...);
    OfxStatus (*paramGetDerivative)(Handle param, OfxTime time, ...);
    OfxStatus (*paramGetIntegral)(Handle param, OfxTime time1, OfxTime time2, ...);
    OfxStatus (*paramSetValue)(Handle param, ...);
    OfxStatus (*paramSetValueAtTime)(Handle param, OfxTime time, ...);
    void *keyframe_and_edit_entries[8];
} ParameterSuite;

typedef struct MessageSuiteV2 {
    OfxStatus (*message)(void *handle, const char *type, const char *id, const char *format, ...);
    OfxStatus (*setPersistentMessage)(void *handle, const char *type, const char *id, const char *format, ...);
    OfxStatus (*clearPersistentMessage)(void *handle);
} MessageSuiteV2;

typedef struct PlaneSuiteV2 {
    OfxStatus (*clipGetImagePlane)(Handle clip, OfxTime time, int view, const char *plane, const RectD *region,
                                   Handle *image);
    OfxStatus (*clipGetRegionOfDefinition)(Handle clip, OfxTime time, int view, RectD *rod);
    OfxStatus (*getViewName)(Handle effect, int view, const char **name);
    OfxStatus (*getViewCount)(Handle effect, int *count);
} PlaneSuiteV2;

typedef struct VegasStereoSuite {
    OfxStatus (*clipGetStereoscopicImage)(Handle clip, OfxTime time, int view, const RectD *region, Handle *image);
} VegasStereoSuite;

typedef struct ParametricSuite {
    OfxStatus (*getValue)(Handle param, int curve, OfxTime time, double position, double *value);
    OfxStatus (*getNControlPoints)(Handle param, int curve, double time, int *count);
    OfxStatus (*getNthControlPoint)(Handle param, int curve, double time, int nth, double *key, double *value);
    OfxStatus (*setNthControlPoint)(Handle param, int curve, double time, int nth, double key, double value,
                                    _Bool add_key);
    OfxStatus (*addControlPoint)(Handle param, int curve, double time, double key, double value, _Bool add_key);
    OfxStatus (*deleteControlPoint)(Handle param, int curve, int nth);
    OfxStatus (*deleteAllControlPoints)(Handle param, int curve);
} ParametricSuite;

static Host *host;
static const PropertySuite *props;
static const ImageEffectSuite *effects;
static const ParameterSuite *params;
static const MessageSuiteV2 *messages;
static const PlaneSuiteV2 *planes;
static const VegasStereoSuite *vegas;
static const ParametricSuite *parametric;

HELPER void set_host(Host *h) {
    host = h;
    props = h->fetchSuite(h->host, "OfxPropertySuite", 1);
    effects = h->fetchSuite(h->host, "OfxImageEffectSuite", 1);
    params = h->fetchSuite(h->host, "OfxParameterSuite", 1);
    messages = h->fetchSuite(h->host, "OfxMessageSuite", 2);
    planes = h->fetchSuite(h->host, "uk.co.thefoundry.FnOfxImageEffectPlaneSuite", 2);
    vegas = h->fetchSuite(h->host, "OfxVegasStereoscopicImageEffectSuite", 1);
    parametric = h->fetchSuite(h->host, "OfxParametricParameterSuite", 1);
}

HELPER int is(const char *a, const char *b) { return strcmp(a, b) == 0; }

/* Describes the common image-effect properties: label, contexts, depths. */
HELPER void describe_common(Handle effect, const char *label, const char *const *depths, int depth_count,
                            const char *const *contexts, int context_count) {
    Handle p;
    effects->getPropertySet(effect, &p);
    props->setString(p, "OfxPropLabel", 0, label);
    props->setStringN(p, "OfxImageEffectPropSupportedContexts", context_count, contexts);
    props->setStringN(p, "OfxImageEffectPropSupportedPixelDepths", depth_count, depths);
}

/* Defines a clip accepting RGBA and RGB. */
HELPER Handle define_clip(Handle effect, const char *name, int optional) {
    Handle p;
    static const char *const components[] = {"OfxImageComponentRGBA", "OfxImageComponentRGB"};
    effects->clipDefine(effect, name, &p);
    props->setStringN(p, "OfxImageEffectPropSupportedComponents", 2, components);
    props->setInt(p, "OfxImageClipPropOptional", 0, optional);
    return p;
}

/* The image of a clip at a time, with its layout. Returns ST_OK or the failing status. */
typedef struct View {
    Handle image;
    char *data;
    RectI bounds;
    int row_bytes;
    int channels;
    int byte_depth; /* 1 = byte, 4 = float (the only depths the test plugins declare) */
} View;

HELPER OfxStatus describe_image(Handle image, View *v) {
    char *depth, *components;
    void *data;
    v->image = image;
    if (props->getPointer(image, "OfxImagePropData", 0, &data) != ST_OK) return ST_FAILED;
    v->data = data;
    props->getIntN(image, "OfxImagePropBounds", 4, &v->bounds.x1);
    props->getInt(image, "OfxImagePropRowBytes", 0, &v->row_bytes);
    props->getString(image, "OfxImageEffectPropPixelDepth", 0, &depth);
    props->getString(image, "OfxImageEffectPropComponents", 0, &components);
    v->channels = is(components, "OfxImageComponentRGBA") ? 4 : is(components, "OfxImageComponentRGB") ? 3 : 1;
    v->byte_depth = is(depth, "OfxBitDepthFloat") ? 4 : is(depth, "OfxBitDepthByte") ? 1 : 0;
    return v->byte_depth ? ST_OK : ST_FAILED;
}

HELPER OfxStatus fetch(Handle effect, const char *clip_name, OfxTime time, View *v) {
    Handle clip, image;
    if (effects->clipGetHandle(effect, clip_name, &clip, NULL) != ST_OK) return ST_FAILED;
    if (effects->clipGetImage(clip, time, NULL, &image) != ST_OK) return ST_FAILED;
    return describe_image(image, v);
}

/* Sample c of pixel (x, y) as a float in 0..1 (byte) or as stored (float). */
HELPER float sample(const View *v, int x, int y, int c) {
    const char *row = v->data + (ptrdiff_t)(y - v->bounds.y1) * v->row_bytes;
    int index = (x - v->bounds.x1) * v->channels + c;
    if (v->byte_depth == 4) return ((const float *)row)[index];
    return ((const unsigned char *)row)[index] / 255.0f;
}

HELPER void store(const View *v, int x, int y, int c, float value) {
    char *row = v->data + (ptrdiff_t)(y - v->bounds.y1) * v->row_bytes;
    int index = (x - v->bounds.x1) * v->channels + c;
    if (v->byte_depth == 4) {
        ((float *)row)[index] = value;
    } else {
        float clamped = value < 0 ? 0 : value > 1 ? 1 : value;
        ((unsigned char *)row)[index] = (unsigned char)(clamped * 255.0f + 0.5f);
    }
}

/* Copies every pixel of dst's bounds from the same pixel of src. */
HELPER void copy_pixels(const View *src, const View *dst) {
    for (int y = dst->bounds.y1; y < dst->bounds.y2; ++y)
        for (int x = dst->bounds.x1; x < dst->bounds.x2; ++x)
            for (int c = 0; c < dst->channels; ++c) store(dst, x, y, c, sample(src, x, y, c));
}

/* Exports the plugin table: one plugin, version PLUGIN_MAJOR.0 (1.0 unless defined). */
#ifndef PLUGIN_MAJOR
#define PLUGIN_MAJOR 1
#endif
#define EXPORT_PLUGIN(identifier)                                                                  \
    static Plugin plugin_struct = {"OfxImageEffectPluginAPI", 1, identifier, PLUGIN_MAJOR, 0, set_host, main_entry}; \
    __attribute__((visibility("default"))) int OfxGetNumberOfPlugins(void) { return 1; }           \
    __attribute__((visibility("default"))) Plugin *OfxGetPlugin(int nth) { return nth == 0 ? &plugin_struct : NULL; }

#endif
