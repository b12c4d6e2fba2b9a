/*
 * The C-variadic entries of the OpenFX parameter and message suites.
 *
 * Stable Rust can call C-variadic functions but cannot define them, so these few entries are
 * written in C: each reads its `va_list` according to the parameter's type and calls the
 * non-variadic Rust callbacks installed by `interaxial_ofx_variadic_install`.
 *
 * Argument kinds (OpenFX parameter suite): integer, boolean and choice parameters take `int`
 * (or `int *` when reading); double, 2D, 3D and colour parameters take one `double` per
 * dimension (or `double *`); string parameters take `const char *` (or `const char **`).
 */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

typedef int OfxStatus;

#define STATUS_OK 0
#define STATUS_FAILED 1
#define STATUS_ERR_BAD_HANDLE 9
#define STATUS_ERR_MEMORY 8

/* Keep in step with `ParamShape` and `Callbacks` in src/variadic.rs. */
enum ValueKind { KIND_NONE = 0, KIND_INT = 1, KIND_DOUBLE = 2, KIND_STRING = 3 };
enum ReadMode { READ_VALUE = 0, READ_AT_TIME = 1, READ_DERIVATIVE = 2, READ_INTEGRAL = 3 };
#define MAX_DIMENSION 4

typedef struct ParamShape {
    int kind;
    int dimension;
} ParamShape;

typedef struct Callbacks {
    OfxStatus (*param_shape)(void *param, ParamShape *shape);
    OfxStatus (*param_get)(void *param, int mode, double time1, double time2, int *ints, double *doubles,
                           const char **string);
    OfxStatus (*param_set)(void *param, int has_time, double time, const int *ints, const double *doubles,
                           const char *string);
    OfxStatus (*message)(void *handle, const char *type, const char *id, const char *text, int persistent);
} Callbacks;

static const Callbacks *installed;

static OfxStatus shape_of(void *param, ParamShape *shape) {
    if (installed == NULL) return STATUS_FAILED;
    OfxStatus status = installed->param_shape(param, shape);
    if (status != STATUS_OK) return status;
    if (shape->dimension < 0 || shape->dimension > MAX_DIMENSION) return STATUS_FAILED;
    return STATUS_OK;
}

static OfxStatus read_into(void *param, int mode, double time1, double time2, va_list ap) {
    ParamShape shape;
    OfxStatus status = shape_of(param, &shape);
    if (status != STATUS_OK) return status;
    int ints[MAX_DIMENSION] = {0};
    double doubles[MAX_DIMENSION] = {0};
    const char *string = NULL;
    status = installed->param_get(param, mode, time1, time2, ints, doubles, &string);
    if (status != STATUS_OK) return status;
    for (int i = 0; i < shape.dimension; ++i) {
        switch (shape.kind) {
        case KIND_INT: {
            int *out = va_arg(ap, int *);
            if (out != NULL) *out = ints[i];
            break;
        }
        case KIND_DOUBLE: {
            double *out = va_arg(ap, double *);
            if (out != NULL) *out = doubles[i];
            break;
        }
        case KIND_STRING: {
            const char **out = va_arg(ap, const char **);
            if (out != NULL) *out = string;
            break;
        }
        default:
            return STATUS_FAILED;
        }
    }
    return STATUS_OK;
}

static OfxStatus write_from(void *param, int has_time, double time, va_list ap) {
    ParamShape shape;
    OfxStatus status = shape_of(param, &shape);
    if (status != STATUS_OK) return status;
    int ints[MAX_DIMENSION] = {0};
    double doubles[MAX_DIMENSION] = {0};
    const char *string = NULL;
    for (int i = 0; i < shape.dimension; ++i) {
        switch (shape.kind) {
        case KIND_INT: ints[i] = va_arg(ap, int); break;
        case KIND_DOUBLE: doubles[i] = va_arg(ap, double); break;
        case KIND_STRING: string = va_arg(ap, const char *); break;
        default: return STATUS_FAILED;
        }
    }
    return installed->param_set(param, has_time, time, ints, doubles, string);
}

static OfxStatus param_get_value(void *param, ...) {
    va_list ap;
    va_start(ap, param);
    OfxStatus status = read_into(param, READ_VALUE, 0.0, 0.0, ap);
    va_end(ap);
    return status;
}

static OfxStatus param_get_value_at_time(void *param, double time, ...) {
    va_list ap;
    va_start(ap, time);
    OfxStatus status = read_into(param, READ_AT_TIME, time, 0.0, ap);
    va_end(ap);
    return status;
}

static OfxStatus param_get_derivative(void *param, double time, ...) {
    va_list ap;
    va_start(ap, time);
    OfxStatus status = read_into(param, READ_DERIVATIVE, time, 0.0, ap);
    va_end(ap);
    return status;
}

static OfxStatus param_get_integral(void *param, double time1, double time2, ...) {
    va_list ap;
    va_start(ap, time2);
    OfxStatus status = read_into(param, READ_INTEGRAL, time1, time2, ap);
    va_end(ap);
    return status;
}

static OfxStatus param_set_value(void *param, ...) {
    va_list ap;
    va_start(ap, param);
    OfxStatus status = write_from(param, 0, 0.0, ap);
    va_end(ap);
    return status;
}

static OfxStatus param_set_value_at_time(void *param, double time, ...) {
    va_list ap;
    va_start(ap, time);
    OfxStatus status = write_from(param, 1, time, ap);
    va_end(ap);
    return status;
}

static OfxStatus format_and_send(void *handle, const char *type, const char *id, const char *format, int persistent,
                                 va_list ap) {
    if (installed == NULL) return STATUS_FAILED;
    if (format == NULL) return installed->message(handle, type, id, "", persistent);
    va_list measure;
    va_copy(measure, ap);
    int length = vsnprintf(NULL, 0, format, measure);
    va_end(measure);
    if (length < 0) return installed->message(handle, type, id, format, persistent);
    char *text = malloc((size_t)length + 1);
    if (text == NULL) return STATUS_ERR_MEMORY;
    vsnprintf(text, (size_t)length + 1, format, ap);
    OfxStatus status = installed->message(handle, type, id, text, persistent);
    free(text);
    return status;
}

static OfxStatus message(void *handle, const char *type, const char *id, const char *format, ...) {
    va_list ap;
    va_start(ap, format);
    OfxStatus status = format_and_send(handle, type, id, format, 0, ap);
    va_end(ap);
    return status;
}

static OfxStatus set_persistent_message(void *handle, const char *type, const char *id, const char *format, ...) {
    va_list ap;
    va_start(ap, format);
    OfxStatus status = format_and_send(handle, type, id, format, 1, ap);
    va_end(ap);
    return status;
}

/* Keep in step with `Entries` in src/variadic.rs. */
typedef struct Entries {
    OfxStatus (*param_get_value)(void *, ...);
    OfxStatus (*param_get_value_at_time)(void *, double, ...);
    OfxStatus (*param_get_derivative)(void *, double, ...);
    OfxStatus (*param_get_integral)(void *, double, double, ...);
    OfxStatus (*param_set_value)(void *, ...);
    OfxStatus (*param_set_value_at_time)(void *, double, ...);
    OfxStatus (*message)(void *, const char *, const char *, const char *, ...);
    OfxStatus (*set_persistent_message)(void *, const char *, const char *, const char *, ...);
} Entries;

/* Installs the Rust callbacks (a `'static` table) and returns the variadic entry points. */
void interaxial_ofx_variadic_install(const Callbacks *callbacks, Entries *entries) {
    installed = callbacks;
    entries->param_get_value = param_get_value;
    entries->param_get_value_at_time = param_get_value_at_time;
    entries->param_get_derivative = param_get_derivative;
    entries->param_get_integral = param_get_integral;
    entries->param_set_value = param_set_value;
    entries->param_set_value_at_time = param_set_value_at_time;
    entries->message = message;
    entries->set_persistent_message = set_persistent_message;
}
