/* Generic FMI 2.0 co-simulation glue of the native frictionfmu FMUs (see glue.h).
 *
 * Glue only: instance data, variable table access, call-sequence checks,
 * FMU state copies and their byte format, logging, status codes.  No
 * formula of a model is written here or in the model files; the physics is
 * in the Numba kernels the model files call.
 *
 * Status codes: fmi2Error for a call in the wrong state, an unknown value
 * reference, a variable of another type or causality, invalid parameters,
 * inputs, step sizes or communication points, and rejected state bytes: always with a logged
 * message, always with the instance unchanged and usable.  fmi2Fatal only
 * when memory cannot be allocated (the instance is then unusable).
 */
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "glue.h"

#define ANY_STATE (S_INSTANTIATED | S_INIT_MODE | S_STEP_COMPLETE | S_STEP_FAILED | S_TERMINATED | S_ERROR)
#define M_GET (S_INIT_MODE | S_STEP_COMPLETE | S_STEP_FAILED | S_TERMINATED | S_ERROR)
#define M_SET (S_INSTANTIATED | S_INIT_MODE | S_STEP_COMPLETE)
#define M_STATUS (S_STEP_COMPLETE | S_STEP_FAILED | S_TERMINATED)

/* fmi2DoStep accepts a communication point t_c with |t_c - time| <= TIME_RTOL * max(|time|, h)
 * (the rule of fmu_src/fmi_common.py's TIME_RTOL, step_refusal; docs/fmu.md) */
#define TIME_RTOL 1e-9

#define STATE_MAGIC 0x46464d55u  /* "FFMU" */
#define HEADER_SIZE 16
#define CRC_SIZE 4

typedef struct {
    uint32_t magic;
    int fmi_state;        /* the FMI state the copy was taken in (0: deserialized) */
    int n;
    double vals[MAX_STATE_LEN];
} StateCopy;

/* ------------------------------------------------------------------ logging */
const char *glue_num(double x, char *buf, size_t len) {
    if (isnan(x)) snprintf(buf, len, "nan");
    else if (isinf(x)) snprintf(buf, len, x > 0 ? "inf" : "-inf");
    else snprintf(buf, len, "%.17g", x);
    return buf;
}

void glue_log(const Instance *inst, fmi2Status status, const char *fmt, ...) {
    char msg[1024], safe[2048];
    const char *category;
    va_list ap;
    size_t i, j;
    if (inst == NULL || inst->cb.logger == NULL) return;
    if (status == fmi2OK && !inst->logging) return;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    /* the logger takes a format string: keep '%' literal */
    for (i = 0, j = 0; msg[i] && j + 2 < sizeof safe; i++) {
        safe[j++] = msg[i];
        if (msg[i] == '%') safe[j++] = '%';
    }
    safe[j] = '\0';
    switch (status) {
    case fmi2Warning: category = "logStatusWarning"; break;
    case fmi2Discard: category = "logStatusDiscard"; break;
    case fmi2Error: category = "logStatusError"; break;
    case fmi2Fatal: category = "logStatusFatal"; break;
    default: category = "logAll"; break;
    }
    inst->cb.logger(inst->cb.componentEnvironment, inst->name, status, category, safe);
}

static int bad_state(Instance *inst, const char *fn, int mask) {
    if (inst == NULL) return 1;
    if (inst->state & mask) return 0;
    if (inst->state == S_FATAL)
        glue_log(inst, fmi2Error, "%s: the instance is unusable after a fatal error", fn);
    else
        glue_log(inst, fmi2Error, "%s: illegal call sequence (not allowed in the current state)", fn);
    return 1;
}

static int null_arg(Instance *inst, const char *fn, const void *p, const char *what) {
    if (p != NULL) return 0;
    glue_log(inst, fmi2Error, "%s: `%s` must not be NULL", fn, what);
    return 1;
}

/* a call of `nvr` values of what the FMU does not have or provide (allowed in the FMI states `mask`):
 * fmi2OK for no values, else fmi2Error with the message "<fn>: <subject><why>" */
static fmi2Status refuse_values(Instance *inst, const char *fn, int mask, size_t nvr, const char *subject,
                                const char *why) {
    if (bad_state(inst, fn, mask)) return fmi2Error;
    if (nvr == 0) return fmi2OK;
    glue_log(inst, fmi2Error, "%s: %s%s", fn, subject, why);
    return fmi2Error;
}

/* ---------------------------------------------------------------- common */
FMI2_Export const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
FMI2_Export const char *fmi2GetVersion(void) { return fmi2Version; }

static const char *const CATEGORIES[] = {"logStatusWarning", "logStatusDiscard", "logStatusError",
                                         "logStatusFatal", "logAll"};

FMI2_Export fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn,
                                           size_t nCategories, const fmi2String categories[]) {
    Instance *inst = (Instance *)c;
    size_t i, k;
    if (bad_state(inst, "fmi2SetDebugLogging", ANY_STATE)) return fmi2Error;
    if (nCategories > 0 && null_arg(inst, "fmi2SetDebugLogging", categories, "categories")) return fmi2Error;
    for (i = 0; i < nCategories; i++) {
        int known = 0;
        for (k = 0; k < sizeof CATEGORIES / sizeof CATEGORIES[0]; k++)
            if (categories[i] != NULL && strcmp(categories[i], CATEGORIES[k]) == 0) known = 1;
        if (!known) {
            glue_log(inst, fmi2Error, "fmi2SetDebugLogging: unknown log category \"%s\"",
                     categories[i] ? categories[i] : "(null)");
            return fmi2Error;
        }
    }
    inst->logging = loggingOn ? 1 : 0;
    return fmi2OK;
}

static void load_start_values(Instance *inst) {
    int i;
    for (i = 0; i < MODEL.nvars; i++) inst->v[i] = MODEL.vars[i].start;
    inst->time = 0.0;
    MODEL.reset(inst);
}

FMI2_Export fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                                          fmi2String fmuResourceLocation,
                                          const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                                          fmi2Boolean loggingOn) {
    Instance tmp, *inst;
    (void)fmuResourceLocation;
    (void)visible;
    memset(&tmp, 0, sizeof tmp);
    tmp.name = (char *)(instanceName ? instanceName : "?");
    if (functions != NULL) tmp.cb = *functions;
    if (instanceName == NULL) {
        glue_log(&tmp, fmi2Error, "fmi2Instantiate: `instanceName` must not be NULL");
        return NULL;
    }
    if (fmuType != fmi2CoSimulation) {
        glue_log(&tmp, fmi2Error, "fmi2Instantiate: %s is a co-simulation FMU only (fmuType %d)",
                 MODEL.identifier, (int)fmuType);
        return NULL;
    }
    if (fmuGUID == NULL || strcmp(fmuGUID, MODEL.guid) != 0) {
        glue_log(&tmp, fmi2Error, "fmi2Instantiate: wrong GUID %s (expected %s): the modelDescription.xml "
                 "does not belong to this binary", fmuGUID ? fmuGUID : "(null)", MODEL.guid);
        return NULL;
    }
    inst = (Instance *)calloc(1, sizeof(Instance));
    if (inst == NULL) goto nomem;
    inst->cb = tmp.cb;
    inst->info = &MODEL;
    inst->name = (char *)malloc(strlen(instanceName) + 1);
    inst->v = (double *)calloc((size_t)MODEL.nvars, sizeof(double));
    inst->model = calloc(1, MODEL.model_size);
    if (inst->name == NULL || inst->v == NULL || inst->model == NULL) {
        free(inst->name);
        free(inst->v);
        free(inst->model);
        free(inst);
        goto nomem;
    }
    strcpy(inst->name, instanceName);
    inst->logging = loggingOn ? 1 : 0;
    inst->state = S_INSTANTIATED;
    load_start_values(inst);
    return inst;
nomem:
    glue_log(&tmp, fmi2Fatal, "fmi2Instantiate: out of memory");
    return NULL;
}

FMI2_Export void fmi2FreeInstance(fmi2Component c) {
    Instance *inst = (Instance *)c;
    if (inst == NULL) return;
    free(inst->model);
    free(inst->v);
    free(inst->name);
    free(inst);
}

FMI2_Export fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                                           fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    Instance *inst = (Instance *)c;
    char b[40];
    (void)toleranceDefined;
    (void)tolerance;
    (void)stopTimeDefined;
    (void)stopTime;
    if (bad_state(inst, "fmi2SetupExperiment", S_INSTANTIATED)) return fmi2Error;
    if (!isfinite(startTime)) {
        glue_log(inst, fmi2Error, "fmi2SetupExperiment: `startTime` must be finite, got %s",
                 glue_num(startTime, b, sizeof b));
        return fmi2Error;
    }
    inst->time = startTime;
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    Instance *inst = (Instance *)c;
    if (bad_state(inst, "fmi2EnterInitializationMode", S_INSTANTIATED)) return fmi2Error;
    inst->state = S_INIT_MODE;
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    Instance *inst = (Instance *)c;
    fmi2Status st;
    if (bad_state(inst, "fmi2ExitInitializationMode", S_INIT_MODE)) return fmi2Error;
    st = MODEL.exit_init(inst);
    if (st == fmi2OK) inst->state = S_STEP_COMPLETE;
    return st;
}

FMI2_Export fmi2Status fmi2Terminate(fmi2Component c) {
    Instance *inst = (Instance *)c;
    if (bad_state(inst, "fmi2Terminate", S_STEP_COMPLETE | S_STEP_FAILED)) return fmi2Error;
    inst->state = S_TERMINATED;
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2Reset(fmi2Component c) {
    Instance *inst = (Instance *)c;
    if (bad_state(inst, "fmi2Reset", ANY_STATE)) return fmi2Error;
    load_start_values(inst);
    inst->state = S_INSTANTIATED;
    return fmi2OK;
}

/* ------------------------------------------------------------ variables */
static int check_vrs(Instance *inst, const char *fn, const fmi2ValueReference vr[], size_t nvr,
                     const void *values, VarType type) {
    size_t i;
    static const char *const TYPES[] = {"Real", "Integer", "Boolean"};
    if (nvr == 0) return 0;
    if (null_arg(inst, fn, vr, "vr") || null_arg(inst, fn, values, "value")) return 1;
    for (i = 0; i < nvr; i++) {
        if (vr[i] >= (fmi2ValueReference)MODEL.nvars) {
            glue_log(inst, fmi2Error, "%s: unknown value reference %u", fn, (unsigned)vr[i]);
            return 1;
        }
        if (MODEL.vars[vr[i]].type != type) {
            glue_log(inst, fmi2Error, "%s: variable `%s` (value reference %u) is of type %s, not %s", fn,
                     MODEL.vars[vr[i]].name, (unsigned)vr[i], TYPES[MODEL.vars[vr[i]].type], TYPES[type]);
            return 1;
        }
    }
    return 0;
}

static int needs_outputs(const fmi2ValueReference vr[], size_t nvr) {
    size_t i;
    for (i = 0; i < nvr; i++)
        if (MODEL.vars[vr[i]].causality == C_OUTPUT) return 1;
    return 0;
}

/* 0 if all values may be set now (nothing is set otherwise) */
static int check_settable(Instance *inst, const char *fn, const fmi2ValueReference vr[], size_t nvr,
                          const double *vals) {
    size_t i;
    char b[40];
    for (i = 0; i < nvr; i++) {
        const VarInfo *var = &MODEL.vars[vr[i]];
        if (var->causality == C_OUTPUT) {
            glue_log(inst, fmi2Error, "%s: `%s` is an output and cannot be set", fn, var->name);
            return 1;
        }
        if (var->causality == C_PARAMETER && !(inst->state & (S_INSTANTIATED | S_INIT_MODE))) {
            glue_log(inst, fmi2Error, "%s: `%s` is a fixed parameter and cannot be set after "
                     "initialization (got %s)", fn, var->name, glue_num(vals[i], b, sizeof b));
            return 1;
        }
    }
    return 0;
}

static fmi2Status set_values(Instance *inst, const char *fn, const fmi2ValueReference vr[], size_t nvr,
                             const double *vals) {
    size_t i;
    if (check_settable(inst, fn, vr, nvr, vals)) return fmi2Error;
    for (i = 0; i < nvr; i++) {
        inst->v[vr[i]] = vals[i];
        MODEL.changed(inst, (int)vr[i]);
    }
    return fmi2OK;
}

/* the checks of an fmi2Get<type> call, then the outputs brought up to date if asked for: 0 when
 * `value` may be filled from inst->v, else 1 (logged) */
static int get_values(Instance *inst, const char *fn, const fmi2ValueReference vr[], size_t nvr, const void *value,
                      VarType type) {
    if (bad_state(inst, fn, M_GET) || check_vrs(inst, fn, vr, nvr, value, type)) return 1;
    if (needs_outputs(vr, nvr)) MODEL.outputs(inst);
    return 0;
}

/* fmi2Get<T> of the FMI type T (C type CT, table type VT): the checks, then each value of inst->v
 * converted by CONVERT (after Reference-FMUs' GET_VARIABLES(T) of fmi2Functions.c) */
#define GET_VARIABLES(T, CT, VT, CONVERT)                                                                \
    FMI2_Export fmi2Status fmi2Get##T(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,        \
                                      CT value[]) {                                                      \
        Instance *inst = (Instance *)c;                                                                  \
        size_t i;                                                                                        \
        if (get_values(inst, "fmi2Get" #T, vr, nvr, value, VT)) return fmi2Error;                        \
        for (i = 0; i < nvr; i++) value[i] = CONVERT(inst->v[vr[i]]);                                    \
        return fmi2OK;                                                                                   \
    }
#define AS_REAL(x) (x)
#define AS_INTEGER(x) ((fmi2Integer)(x))
#define AS_BOOLEAN(x) ((x) != 0.0 ? fmi2True : fmi2False)

GET_VARIABLES(Real, fmi2Real, T_REAL, AS_REAL)
GET_VARIABLES(Integer, fmi2Integer, T_INTEGER, AS_INTEGER)
GET_VARIABLES(Boolean, fmi2Boolean, T_BOOLEAN, AS_BOOLEAN)

FMI2_Export fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                     fmi2String value[]) {
    (void)vr;
    (void)value;
    return refuse_values((Instance *)c, "fmi2GetString", M_GET, nvr, MODEL.identifier, " has no String variables");
}

FMI2_Export fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                   const fmi2Real value[]) {
    Instance *inst = (Instance *)c;
    if (bad_state(inst, "fmi2SetReal", M_SET) || check_vrs(inst, "fmi2SetReal", vr, nvr, value, T_REAL))
        return fmi2Error;
    return set_values(inst, "fmi2SetReal", vr, nvr, value);
}

static fmi2Status set_ints(Instance *inst, const char *fn, const fmi2ValueReference vr[], size_t nvr,
                           const int *value, VarType type) {
    double vals[64];
    size_t i, done = 0;
    if (bad_state(inst, fn, M_SET) || check_vrs(inst, fn, vr, nvr, value, type)) return fmi2Error;
    while (done < nvr) {        /* in chunks, so that no allocation is needed */
        size_t n = nvr - done < 64 ? nvr - done : 64;
        for (i = 0; i < n; i++) vals[i] = type == T_BOOLEAN ? (value[done + i] ? 1.0 : 0.0) : (double)value[done + i];
        if (check_settable(inst, fn, vr + done, n, vals)) return fmi2Error;
        done += n;
    }
    for (done = 0; done < nvr; done++) {
        inst->v[vr[done]] = type == T_BOOLEAN ? (value[done] ? 1.0 : 0.0) : (double)value[done];
        MODEL.changed(inst, (int)vr[done]);
    }
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                      const fmi2Integer value[]) {
    return set_ints((Instance *)c, "fmi2SetInteger", vr, nvr, value, T_INTEGER);
}

FMI2_Export fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                      const fmi2Boolean value[]) {
    return set_ints((Instance *)c, "fmi2SetBoolean", vr, nvr, value, T_BOOLEAN);
}

FMI2_Export fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                     const fmi2String value[]) {
    (void)vr;
    (void)value;
    return refuse_values((Instance *)c, "fmi2SetString", M_SET, nvr, MODEL.identifier, " has no String variables");
}

/* ------------------------------------------------------------- FMU state */
/* the checks an FMU-state function begins with (any FMI state; its argument `arg` not NULL): 1 (logged)
 * if the call is refused */
static int refuse_state_call(Instance *inst, const char *fn, const void *arg, const char *what) {
    return bad_state(inst, fn, ANY_STATE) || null_arg(inst, fn, arg, what);
}

static StateCopy *as_copy(Instance *inst, const char *fn, fmi2FMUstate s) {
    StateCopy *copy = (StateCopy *)s;
    if (copy == NULL || copy->magic != STATE_MAGIC || copy->n != MODEL.state_len) {
        glue_log(inst, fmi2Error, "%s: not an FMU state of %s", fn, MODEL.identifier);
        return NULL;
    }
    return copy;
}

/* the copy `given` to overwrite (checked), or a new one if it is NULL; NULL (logged) if neither */
static StateCopy *state_copy(Instance *inst, const char *fn, fmi2FMUstate given) {
    StateCopy *copy;
    if (given != NULL) return as_copy(inst, fn, given);
    copy = (StateCopy *)calloc(1, sizeof(StateCopy));
    if (copy == NULL) {
        glue_log(inst, fmi2Error, "%s: out of memory", fn);
        return NULL;
    }
    copy->magic = STATE_MAGIC;
    copy->n = MODEL.state_len;
    return copy;
}

FMI2_Export fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    Instance *inst = (Instance *)c;
    StateCopy *copy;
    if (refuse_state_call(inst, "fmi2GetFMUstate", FMUstate, "FMUstate")) return fmi2Error;
    copy = state_copy(inst, "fmi2GetFMUstate", *FMUstate);
    if (copy == NULL) return fmi2Error;
    MODEL.get_state(inst, copy->vals);
    copy->fmi_state = inst->state;
    *FMUstate = copy;
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate) {
    Instance *inst = (Instance *)c;
    StateCopy *copy;
    int init;
    if (bad_state(inst, "fmi2SetFMUstate", ANY_STATE)) return fmi2Error;
    copy = as_copy(inst, "fmi2SetFMUstate", FMUstate);
    if (copy == NULL) return fmi2Error;
    init = MODEL.set_state(inst, copy->vals);
    /* the FMI state the copy was taken in; for a deserialized state (or one taken after a
     * failed step, termination or an error): step complete if initialized, else the current
     * state if not yet initialized, else instantiated */
    if (copy->fmi_state & (S_INSTANTIATED | S_INIT_MODE | S_STEP_COMPLETE))
        inst->state = copy->fmi_state;
    else if (init)
        inst->state = S_STEP_COMPLETE;
    else if (!(inst->state & (S_INSTANTIATED | S_INIT_MODE)))
        inst->state = S_INSTANTIATED;
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    Instance *inst = (Instance *)c;
    StateCopy *copy;
    if (refuse_state_call(inst, "fmi2FreeFMUstate", FMUstate, "FMUstate")) return fmi2Error;
    if (*FMUstate == NULL) return fmi2OK;
    copy = as_copy(inst, "fmi2FreeFMUstate", *FMUstate);
    if (copy == NULL) return fmi2Error;
    copy->magic = 0;
    free(copy);
    *FMUstate = NULL;
    return fmi2OK;
}

static uint32_t crc32_of(const unsigned char *p, size_t n) {
    uint32_t crc = 0xFFFFFFFFu;
    size_t i;
    int k;
    for (i = 0; i < n; i++) {
        crc ^= p[i];
        for (k = 0; k < 8; k++) crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
    }
    return crc ^ 0xFFFFFFFFu;
}

static void put_u16(unsigned char *p, unsigned v) { p[0] = (unsigned char)(v & 0xFF); p[1] = (unsigned char)(v >> 8); }
static unsigned get_u16(const unsigned char *p) { return (unsigned)p[0] | ((unsigned)p[1] << 8); }
static uint32_t get_u32(const unsigned char *p) {
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}

static void put_f64(unsigned char *p, double x) {    /* IEEE-754 little-endian */
    uint64_t u;
    int k;
    memcpy(&u, &x, 8);
    for (k = 0; k < 8; k++) p[k] = (unsigned char)(u >> (8 * k));
}

static double get_f64(const unsigned char *p) {
    uint64_t u = 0;
    double x;
    int k;
    for (k = 0; k < 8; k++) u |= (uint64_t)p[k] << (8 * k);
    memcpy(&x, &u, 8);
    return x;
}

static size_t serialized_size(void) { return HEADER_SIZE + 8 * (size_t)MODEL.state_len + CRC_SIZE; }

FMI2_Export fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size) {
    Instance *inst = (Instance *)c;
    if (refuse_state_call(inst, "fmi2SerializedFMUstateSize", size, "size") ||
        as_copy(inst, "fmi2SerializedFMUstateSize", FMUstate) == NULL)
        return fmi2Error;
    *size = serialized_size();
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[],
                                             size_t size) {
    Instance *inst = (Instance *)c;
    StateCopy *copy;
    unsigned char *p = (unsigned char *)serializedState;
    size_t need = serialized_size(), i;
    uint32_t crc;
    if (refuse_state_call(inst, "fmi2SerializeFMUstate", serializedState, "serializedState")) return fmi2Error;
    copy = as_copy(inst, "fmi2SerializeFMUstate", FMUstate);
    if (copy == NULL) return fmi2Error;
    if (size < need) {
        glue_log(inst, fmi2Error, "fmi2SerializeFMUstate: `size` %lu is too small, %lu bytes needed",
                 (unsigned long)size, (unsigned long)need);
        return fmi2Error;
    }
    memcpy(p, "FFMU", 4);
    memset(p + 4, 0, 8);
    memcpy(p + 4, MODEL.tag, strlen(MODEL.tag));
    put_u16(p + 12, (unsigned)MODEL.state_version);
    put_u16(p + 14, (unsigned)MODEL.state_len);
    for (i = 0; i < (size_t)MODEL.state_len; i++) put_f64(p + HEADER_SIZE + 8 * i, copy->vals[i]);
    crc = crc32_of(p, need - CRC_SIZE);
    for (i = 0; i < 4; i++) p[need - CRC_SIZE + i] = (unsigned char)(crc >> (8 * i));
    return fmi2OK;
}

/* parse the bytes into out (current format); 0 or a message in msg */
static int decode_state(const unsigned char *p, size_t size, double *out, char *msg, size_t len) {
    double vals[MAX_STATE_LEN];
    char tag[9];
    unsigned version, n;
    size_t need, i;
    if (size < HEADER_SIZE + CRC_SIZE) {
        snprintf(msg, len, "FMU state is truncated: %lu bytes, at least %d expected", (unsigned long)size,
                 HEADER_SIZE + CRC_SIZE);
        return 1;
    }
    if (memcmp(p, "FFMU", 4) != 0) {
        snprintf(msg, len, "FMU state has a wrong magic number (expected FFMU)");
        return 1;
    }
    memset(tag, 0, sizeof tag);
    memcpy(tag, p + 4, 8);
    if (strncmp((const char *)p + 4, MODEL.tag, 8) != 0 || strlen(tag) != strlen(MODEL.tag)) {
        for (i = 0; i < 8; i++)
            if (tag[i] && (tag[i] < 32 || tag[i] > 126)) tag[i] = '?';
        snprintf(msg, len, "FMU state belongs to model '%s', not '%s'", tag, MODEL.tag);
        return 1;
    }
    version = get_u16(p + 12);
    n = get_u16(p + 14);
    if (n > MAX_STATE_LEN) {
        snprintf(msg, len, "FMU state version %u holds %u values, too many", version, n);
        return 1;
    }
    need = HEADER_SIZE + 8 * (size_t)n + CRC_SIZE;
    if (size != need) {
        snprintf(msg, len, "FMU state is %s: %lu bytes, %lu expected", size < need ? "truncated" : "too long",
                 (unsigned long)size, (unsigned long)need);
        return 1;
    }
    if (crc32_of(p, need - CRC_SIZE) != get_u32(p + need - CRC_SIZE)) {
        snprintf(msg, len, "FMU state is corrupt: checksum mismatch");
        return 1;
    }
    for (i = 0; i < n; i++) vals[i] = get_f64(p + HEADER_SIZE + 8 * i);
    return MODEL.check_state((int)version, vals, (int)n, out, msg, len);
}

FMI2_Export fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size,
                                               fmi2FMUstate *FMUstate) {
    Instance *inst = (Instance *)c;
    double vals[MAX_STATE_LEN];
    char msg[512];
    StateCopy *copy;
    if (refuse_state_call(inst, "fmi2DeSerializeFMUstate", FMUstate, "FMUstate") ||
        null_arg(inst, "fmi2DeSerializeFMUstate", serializedState, "serializedState"))
        return fmi2Error;
    if (decode_state((const unsigned char *)serializedState, size, vals, msg, sizeof msg)) {
        glue_log(inst, fmi2Error, "fmi2DeSerializeFMUstate rejected the bytes: %s", msg);
        return fmi2Error;
    }
    copy = state_copy(inst, "fmi2DeSerializeFMUstate", *FMUstate);
    if (copy == NULL) return fmi2Error;
    memcpy(copy->vals, vals, sizeof(double) * (size_t)MODEL.state_len);
    copy->fmi_state = 0;
    *FMUstate = copy;
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[],
                                                    size_t nUnknown, const fmi2ValueReference vKnown_ref[],
                                                    size_t nKnown, const fmi2Real dvKnown[], fmi2Real dvUnknown[]) {
    Instance *inst = (Instance *)c;
    (void)vUnknown_ref; (void)nUnknown; (void)vKnown_ref; (void)nKnown; (void)dvKnown; (void)dvUnknown;
    if (bad_state(inst, "fmi2GetDirectionalDerivative", M_GET)) return fmi2Error;
    glue_log(inst, fmi2Error, "fmi2GetDirectionalDerivative: not provided (providesDirectionalDerivative=false)");
    return fmi2Error;
}

/* -------------------------------------------------------- co-simulation */
FMI2_Export fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                                   const fmi2Integer order[], const fmi2Real value[]) {
    (void)vr; (void)order; (void)value;
    return refuse_values((Instance *)c, "fmi2SetRealInputDerivatives", M_SET, nvr, "not supported",
                         " (canInterpolateInputs=false)");
}

FMI2_Export fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                                    const fmi2Integer order[], fmi2Real value[]) {
    (void)vr; (void)order; (void)value;
    return refuse_values((Instance *)c, "fmi2GetRealOutputDerivatives", M_GET, nvr, "not supported",
                         " (maxOutputDerivativeOrder=0)");
}

FMI2_Export fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                                  fmi2Real communicationStepSize, fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    Instance *inst = (Instance *)c;
    char b[40], b2[40], b3[40];
    double tol;
    (void)noSetFMUStatePriorToCurrentPoint;
    if (bad_state(inst, "fmi2DoStep", S_STEP_COMPLETE)) return fmi2Error;
    if (!(isfinite(communicationStepSize) && communicationStepSize > 0.0)) {
        glue_log(inst, fmi2Error, "fmi2DoStep rejected: `communicationStepSize` must be > 0 and finite, got %s; "
                 "the state is unchanged", glue_num(communicationStepSize, b, sizeof b));
        return fmi2Error;
    }
    if (!isfinite(currentCommunicationPoint)) {
        glue_log(inst, fmi2Error, "fmi2DoStep rejected: `currentCommunicationPoint` must be finite, got %s; "
                 "the state is unchanged", glue_num(currentCommunicationPoint, b, sizeof b));
        return fmi2Error;
    }
    if (!isfinite(currentCommunicationPoint + communicationStepSize)) {
        glue_log(inst, fmi2Error, "fmi2DoStep rejected: the end of the step `currentCommunicationPoint + "
                 "communicationStepSize` must be finite, got %s + %s; the state is unchanged",
                 glue_num(currentCommunicationPoint, b, sizeof b), glue_num(communicationStepSize, b2, sizeof b2));
        return fmi2Error;
    }
    tol = TIME_RTOL * fmax(fabs(inst->time), communicationStepSize);
    if (!(fabs(currentCommunicationPoint - inst->time) <= tol)) {
        glue_log(inst, fmi2Error, "fmi2DoStep rejected: `currentCommunicationPoint` must be the FMU time %s "
                 "(within %s), got %s; the state is unchanged", glue_num(inst->time, b, sizeof b),
                 glue_num(tol, b2, sizeof b2), glue_num(currentCommunicationPoint, b3, sizeof b3));
        return fmi2Error;
    }
    return MODEL.do_step(inst, currentCommunicationPoint, communicationStepSize);
}

FMI2_Export fmi2Status fmi2CancelStep(fmi2Component c) {
    Instance *inst = (Instance *)c;
    if (bad_state(inst, "fmi2CancelStep", S_STEP_COMPLETE)) return fmi2Error;
    glue_log(inst, fmi2Error, "fmi2CancelStep: no step is in progress (fmi2DoStep never returns fmi2Pending)");
    return fmi2Error;
}

/* the checks of an fmi2Get*Status call: 0 if `s` is `kind`, the one status kind the call
 * provides (-1: none), else 1 with a logged message */
static int status_query(Instance *inst, const char *fn, const fmi2StatusKind s, const void *value, int kind) {
    if (bad_state(inst, fn, M_STATUS) || null_arg(inst, fn, value, "value")) return 1;
    if ((int)s != kind) {
        glue_log(inst, fmi2Error, "%s: status kind %d is not available", fn, (int)s);
        return 1;
    }
    return 0;
}

FMI2_Export fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    if (status_query((Instance *)c, "fmi2GetStatus", s, value, fmi2DoStepStatus)) return fmi2Error;
    *value = fmi2OK;
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    Instance *inst = (Instance *)c;
    if (status_query(inst, "fmi2GetRealStatus", s, value, fmi2LastSuccessfulTime)) return fmi2Error;
    *value = inst->time;
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    status_query((Instance *)c, "fmi2GetIntegerStatus", s, value, -1);
    return fmi2Error;
}

FMI2_Export fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    if (status_query((Instance *)c, "fmi2GetBooleanStatus", s, value, fmi2Terminated)) return fmi2Error;
    *value = fmi2False;
    return fmi2OK;
}

FMI2_Export fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    status_query((Instance *)c, "fmi2GetStringStatus", s, value, -1);
    return fmi2Error;
}
