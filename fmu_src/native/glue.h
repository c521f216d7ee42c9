/* Generic FMI 2.0 co-simulation glue of the native frictionfmu FMUs (no physics here).
 *
 * glue.c implements every fmi2* function of the co-simulation interface:
 * instance life cycle, the call-sequence checks of the FMI 2.0 state machine
 * (as in the Modelica Reference-FMUs), get/set by value reference through the
 * variable table, FMU state copies and their serialization (the byte format
 * of fmu_src/fmi_common.py), logging and status codes.  A model file
 * (frictioncontact2d.c, modaloscillator2dof.c) provides the hooks declared
 * below; the physics comes from the Numba kernels (kernels.h, generated).
 *
 * The build (fmu_src/native/build.py) generates <model>_vars.h with the
 * variable table read from the pythonfmu slave's VARIABLES list and passes
 * it with -DMODEL_VARS_H=... .
 */
#ifndef FRICTIONFMU_GLUE_H
#define FRICTIONFMU_GLUE_H

#include <stddef.h>
#include "fmi2Functions.h"

typedef enum { T_REAL = 0, T_INTEGER = 1, T_BOOLEAN = 2 } VarType;
typedef enum { C_PARAMETER = 0, C_INPUT = 1, C_OUTPUT = 2 } VarCausality;

typedef struct {
    const char *name;
    VarType type;
    VarCausality causality;
    double start;       /* start value (0 for outputs) */
} VarInfo;

/* FMI 2.0 co-simulation states (bit masks, as the Reference-FMUs) */
enum {
    S_INSTANTIATED = 1 << 0,
    S_INIT_MODE = 1 << 1,
    S_STEP_COMPLETE = 1 << 2,
    S_STEP_FAILED = 1 << 3,
    S_TERMINATED = 1 << 4,
    S_ERROR = 1 << 5,
    S_FATAL = 1 << 6
};

#define MAX_STATE_LEN 64

typedef struct Instance Instance;

/* model hooks (one model file per FMU) */
typedef struct {
    const char *identifier;   /* modelIdentifier */
    const char *guid;
    const char *tag;          /* state tag, <= 8 ASCII characters */
    int state_version;        /* written by fmi2SerializeFMUstate */
    int state_len;            /* values of the current version */
    int nvars;
    const VarInfo *vars;
    size_t model_size;        /* bytes of the model's private data */
    /* start values are in inst->v already; reset the model data */
    void (*reset)(Instance *inst);
    /* a variable was set (value already stored) */
    void (*changed)(Instance *inst, int vr);
    /* outputs for the current values into inst->v (direct feedthrough or cached) */
    void (*outputs)(Instance *inst);
    /* fmi2OK, or fmi2Error with a logged message and nothing changed */
    fmi2Status (*exit_init)(Instance *inst);
    /* a step [t, t + h]: h > 0, t and t + h finite, t the FMU time (checked by glue.c); on
     * fmi2OK the model has set inst->time = t + h */
    fmi2Status (*do_step)(Instance *inst, double t, double h);
    /* the state vector (state_len values) */
    void (*get_state)(const Instance *inst, double *vals);
    /* load a state vector already checked by check_state; 1 if it is initialized */
    int (*set_state)(Instance *inst, const double *vals);
    /* vals of format `version` (n values) as a current-version vector in out;
     * 0 if valid, else a message in msg (and nothing else happens) */
    int (*check_state)(int version, const double *vals, int n, double *out, char *msg, size_t len);
} ModelInfo;

struct Instance {
    char *name;
    fmi2CallbackFunctions cb;
    int logging;          /* debug logging on */
    int state;            /* S_* */
    double time;          /* the FMU time: the start time of fmi2SetupExperiment (0 before),
                           * then the end t + h of each committed step, or the time of a loaded
                           * FMU state; fmi2DoStep refuses a communication point away from it */
    double *v;            /* values of all variables, indexed by value reference */
    void *model;          /* model data (ModelInfo.model_size bytes) */
    const ModelInfo *info;
};

extern const ModelInfo MODEL;

/* log a message (printf format) with a status; error and warning messages are always
 * passed to the logger, others only with debug logging on */
void glue_log(const Instance *inst, fmi2Status status, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;

/* the repr-like text of a double for messages ("nan", "inf", 17 significant digits) */
const char *glue_num(double x, char *buf, size_t len);

#endif
