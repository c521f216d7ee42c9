/* The modal oscillators, native: the model hooks of glue.c around the modal kernels.
 *
 * One glue for ModalOscillator2DOF and ModalOscillator3D (as the Reference-FMUs'
 * cosimulation.c serves each model.c): a model is a configuration, the header
 * model.h that build.py generates (the variable table and the VR_* of the
 * pythonfmu slave's VARIABLES, the parameter rules PARAM_RULES of its
 * _check_params, the kernel parameter order KERNEL_PAR_VRS, the state's
 * parameter order STATE_PAR_VRS, the inputs F_VRS, the outputs OUT_VRS, the
 * initial conditions Z0_VRS, the GUID and the state tag) with its kernel header
 * (<tag>_kernels.h: K_NDIR directions, buffer sizes, the entry points k_maps,
 * k_step, k_motion).
 *
 * Semantics: those of fmu_src/modaloscillator2dof.py, modaloscillator3d.py
 * (docs/fmu.md).  The exact one-step maps (Van Loan's block matrix exponential),
 * the step with its input hold and the contact point motion come from the Numba
 * kernels of oscillator/model/_discretize_kernels.py (fmu_src/native/kernels.py);
 * this file keeps the maps of the last few step sizes, checks parameters against
 * the rules, logs and returns status codes.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "glue.h"
#include "model.h"

#define NCACHE 4
#define NDIR K_NDIR
#define NOUT (2 * NDIR)        /* the motion: positions, then velocities */

typedef struct { int vr; int rule; } Rule;
enum { R_FINITE = 0, R_POSITIVE = 1, R_NONNEG = 2, R_BINARY = 3 };

static const Rule RULES[] = PARAM_RULES;
static const int KPAR[K_NPAR] = KERNEL_PAR_VRS;
static const int SPAR[] = STATE_PAR_VRS;
static const int FIN[NDIR] = F_VRS;
static const int OUT[NOUT] = OUT_VRS;
static const int Z0[4] = Z0_VRS;
#define NSPAR ((int)(sizeof SPAR / sizeof SPAR[0]))
/* state format version 1: z (4), time, previous input (NDIR) and step, has_previous, initialized,
 * inputs (NDIR), parameters (the slave's _get_fmu_state) */
#define S_PREV 5
#define S_HAS (S_PREV + NDIR + 1)
#define S_INIT (S_HAS + 1)
#define S_IN (S_INIT + 1)
#define S_PAR (S_IN + NDIR)
#define STATE_LEN (S_PAR + NSPAR)

typedef struct {
    double par[K_NPAR];           /* kernel parameters (fixed at initialization) */
    double z[4];                  /* q_1, q_2, q_dot_1, q_dot_2 */
    double prev[NDIR + 2];        /* f of the last committed step, its h, has_previous */
    double out[NOUT];             /* the motion */
    int initialized;
    int ncache, next;
    double cache_h[NCACHE];
    double big[NCACHE][K_BIG_LEN];
    double work[K_WORK_LEN];
} Oscillator;

static Oscillator *M(const Instance *inst) { return (Oscillator *)inst->model; }

static void reset(Instance *inst) {
    Oscillator *m = M(inst);
    memset(m, 0, sizeof *m);
    m->prev[NDIR] = 1.0;
}

static void changed(Instance *inst, int vr) {
    (void)inst;
    (void)vr;
}

static void kernel_params(const double *v, double *par) {
    int i;
    for (i = 0; i < K_NPAR; i++) par[i] = v[KPAR[i]];
}

static void initial_z(const double *v, double *z) {
    int i;
    for (i = 0; i < 4; i++) z[i] = v[Z0[i]];
}

static void outputs(Instance *inst) {
    Oscillator *m = M(inst);
    double par[K_NPAR], z[4], out[NOUT];
    const double *o = m->out;
    int i;
    if (!m->initialized) {
        kernel_params(inst->v, par);
        initial_z(inst->v, z);
        k_motion(par, z, out, m->work);
        o = out;
    }
    for (i = 0; i < NOUT; i++) inst->v[OUT[i]] = o[i];
}

/* 0, or -1 - index of the first rule a parameter in v breaks (message in msg) */
static int check_params(const double *v, char *msg, size_t len) {
    size_t i;
    char b[40];
    for (i = 0; i < sizeof RULES / sizeof RULES[0]; i++) {
        double x = v[RULES[i].vr];
        const char *name = VARS[RULES[i].vr].name;
        const char *why = NULL;
        switch (RULES[i].rule) {
        case R_FINITE: if (!isfinite(x)) why = "must be finite"; break;
        case R_POSITIVE: if (!isfinite(x)) why = "must be finite"; else if (!(x > 0.0)) why = "must be > 0"; break;
        case R_NONNEG: if (!isfinite(x)) why = "must be finite"; else if (!(x >= 0.0)) why = "must be >= 0"; break;
        default: if (x != 0.0 && x != 1.0) why = "must be 0 or 1"; break;
        }
        if (why != NULL) {
            snprintf(msg, len, "`%s` %s, got %s", name, why, glue_num(x, b, sizeof b));
            return -1 - (int)i;
        }
    }
    return 0;
}

static fmi2Status exit_init(Instance *inst) {
    Oscillator *m = M(inst);
    char msg[256];
    if (check_params(inst->v, msg, sizeof msg) != 0) {
        glue_log(inst, fmi2Error, "fmi2ExitInitializationMode: invalid parameter: %s", msg);
        return fmi2Error;
    }
    kernel_params(inst->v, m->par);
    initial_z(inst->v, m->z);
    memset(m->prev, 0, sizeof m->prev);
    m->prev[NDIR] = 1.0;
    m->ncache = m->next = 0;
    k_motion(m->par, m->z, m->out, m->work);
    m->initialized = 1;
    return fmi2OK;
}

static const double *maps(Oscillator *m, double h) {
    int i;
    for (i = 0; i < m->ncache; i++)
        if (m->cache_h[i] == h) return m->big[i];
    i = m->next;
    m->next = (m->next + 1) % NCACHE;
    if (m->ncache < NCACHE) m->ncache++;
    m->cache_h[i] = h;
    k_maps(m->par, h, m->big[i], m->work);
    return m->big[i];
}

static fmi2Status do_step(Instance *inst, double t, double h) {
    Oscillator *m = M(inst);
    double out[K_OUT_LEN], f[NDIR];
    const double *v = inst->v;
    char b[40];
    int i;
    for (i = 0; i < NDIR; i++) {
        f[i] = v[FIN[i]];
        if (!isfinite(f[i])) {
            glue_log(inst, fmi2Error, "fmi2DoStep rejected: input `%s` must be finite, got %s; the state is "
                     "unchanged", VARS[FIN[i]].name, glue_num(f[i], b, sizeof b));
            return fmi2Error;
        }
    }
    k_step(m->par, maps(m, h), m->z, t, f, m->prev, (int)v[VR_input_hold], out, m->work);
    for (i = 0; i < 4 + NOUT; i++) {
        if (!isfinite(out[i])) {
            glue_log(inst, fmi2Error, "fmi2DoStep rejected: the motion would become non-finite; the state is "
                     "unchanged");
            return fmi2Error;
        }
    }
    memcpy(m->z, out, 4 * sizeof(double));
    memcpy(m->out, out + 4, NOUT * sizeof(double));
    memcpy(m->prev, f, NDIR * sizeof(double));
    m->prev[NDIR] = h;
    m->prev[NDIR + 1] = 1.0;
    inst->time = t + h;
    return fmi2OK;
}

/* ----------------------------------------------------------------- state */
static void get_state(const Instance *inst, double *s) {
    const Oscillator *m = M(inst);
    int i;
    memcpy(s, m->z, 4 * sizeof(double));
    s[4] = inst->time;
    for (i = 0; i <= NDIR; i++) s[S_PREV + i] = m->prev[NDIR + 1] != 0.0 ? m->prev[i] : i == NDIR ? 1.0 : 0.0;
    s[S_HAS] = m->prev[NDIR + 1];
    s[S_INIT] = m->initialized ? 1.0 : 0.0;
    for (i = 0; i < NDIR; i++) s[S_IN + i] = inst->v[FIN[i]];
    for (i = 0; i < NSPAR; i++) s[S_PAR + i] = inst->v[SPAR[i]];
}

static int set_state(Instance *inst, const double *s) {
    Oscillator *m = M(inst);
    double par[K_NPAR];
    int i;
    for (i = 0; i < NSPAR; i++) inst->v[SPAR[i]] = s[S_PAR + i];
    for (i = 0; i < NDIR; i++) inst->v[FIN[i]] = s[S_IN + i];
    memcpy(m->z, s, 4 * sizeof(double));
    inst->time = s[4];
    memcpy(m->prev, s + S_PREV, (NDIR + 2) * sizeof(double));
    m->initialized = s[S_INIT] != 0.0;
    if (m->initialized) {
        kernel_params(inst->v, par);
        if (memcmp(par, m->par, sizeof par) != 0) {
            memcpy(m->par, par, sizeof par);
            m->ncache = m->next = 0;
        }
        k_motion(m->par, m->z, m->out, m->work);
    }
    return m->initialized;
}

static int check_state(int version, const double *vals, int n, double *s, char *msg, size_t len) {
    double v[NVARS];
    char why[256];
    int i;
    if (version != 1) {
        snprintf(msg, len, "FMU state format version %d is not supported (supported: [1])", version);
        return 1;
    }
    if (n != STATE_LEN) {
        snprintf(msg, len, "FMU state version 1 must hold %d values, got %d", STATE_LEN, n);
        return 1;
    }
    for (i = 0; i < n; i++) {
        if (!isfinite(vals[i])) {
            snprintf(msg, len, "FMU state holds a non-finite value");
            return 1;
        }
    }
    if ((vals[S_HAS] != 0.0 && vals[S_HAS] != 1.0) || (vals[S_INIT] != 0.0 && vals[S_INIT] != 1.0)
            || !(vals[S_HAS - 1] > 0.0)) {
        snprintf(msg, len, "FMU state flags must be 0 or 1 and the step > 0");
        return 1;
    }
    memset(v, 0, sizeof v);
    for (i = 0; i < NSPAR; i++) v[SPAR[i]] = vals[S_PAR + i];
    if (v[VR_input_hold] != floor(v[VR_input_hold])) {
        snprintf(msg, len, "FMU state: `input_hold` must be an integer");
        return 1;
    }
    if (check_params(v, why, sizeof why) != 0) {
        snprintf(msg, len, "FMU state holds an invalid parameter: %s", why);
        return 1;
    }
    memcpy(s, vals, (size_t)n * sizeof(double));
    return 0;
}

const ModelInfo MODEL = {
    MODEL_IDENTIFIER, MODEL_GUID, STATE_TAG, 1, STATE_LEN, NVARS, VARS, sizeof(Oscillator),
    reset, changed, outputs, exit_init, do_step, get_state, set_state, check_state,
};
