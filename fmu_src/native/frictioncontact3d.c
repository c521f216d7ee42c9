/* FrictionContact3D, native: the model hooks of glue.c around the 3D contact kernels.
 *
 * Semantics: those of fmu_src/frictioncontact3d.py (docs/fmu.md).  The
 * physics (stiffness preparation, the segment update of the library's
 * segment3d_iso / segment3d_aniso, energy, phase, normal load, slip position,
 * the initial force check, state consistency) comes from the Numba kernels in
 * contact/_law3d_step_kernels.py (fc3d_kernels.h); this file only stores
 * values, checks what is finite, logs and returns status codes.
 * Error codes of the kernels (setup, a step that cannot be represented, an
 * inconsistent restored state) share one numbering, FC3D_SETUP_VARIABLES /
 * FC3D_SETUP_MESSAGES (contact._law3d_step_kernels.SETUP_ERRORS).
 *
 * Generated and passed by build.py: fc3d_vars.h (variable table from the
 * slave's VARIABLES, VR_* value references, the GUID, the setup messages) and
 * fc3d_kernels.h (entry points, buffer sizes).
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "glue.h"
#include "fc3d_vars.h"
#include "fc3d_kernels.h"

/* state format version 1: st (7), inputs (3), parameters (6), initialized, time, f0_x, f0_y */
#define S_IN (FC3D_ST_LEN)
#define S_PAR (S_IN + 3)
#define S_INIT (S_PAR + FC3D_PAR_LEN)
#define STATE_LEN (S_INIT + 4)

typedef struct {
    double aux[FC3D_AUX_LEN];  /* derived contact data (fc3d_setup) */
    double st[FC3D_ST_LEN];    /* committed u (3), f (2), energy, phase */
    double out[FC3D_OUT_LEN];  /* outputs at the current inputs, then the state a commit takes */
    int initialized;
    int valid;                 /* out is up to date */
    int code;                  /* fc3d_eval's error code for out (0: out holds a state to commit) */
} Contact;

static const char *const SETUP_MSG[] = FC3D_SETUP_MESSAGES;      /* by error code, from build.py */
static const char *const SETUP_VAR[] = FC3D_SETUP_VARIABLES;
static const int PAR_VRS[FC3D_PAR_LEN] = {VR_kt_xx, VR_kt_xy, VR_kt_yy, VR_kn, VR_mu, VR_n0};
static const int OUT_VRS[9] = {VR_f_x, VR_f_y, VR_f_z, VR_normal_load, VR_in_contact, VR_slipping,
                               VR_dissipated_energy, VR_w_x, VR_w_y};

/* what each value of the state vector is (get_state), for messages */
static const char *const STATE_NAMES[STATE_LEN] = {
    "committed u_x", "committed u_y", "committed u_z", "committed f_x", "committed f_y", "dissipated_energy",
    "phase", "u_x", "u_y", "u_z", "kt_xx", "kt_xy", "kt_yy", "kn", "mu", "n0", "initialized", "time", "f0_x",
    "f0_y"};

static Contact *M(const Instance *inst) { return (Contact *)inst->model; }

static void params(const Instance *inst, double *par) {
    int i;
    for (i = 0; i < FC3D_PAR_LEN; i++) par[i] = inst->v[PAR_VRS[i]];
}

static void inputs(const Instance *inst, double *u) {
    u[0] = inst->v[VR_u_x];
    u[1] = inst->v[VR_u_y];
    u[2] = inst->v[VR_u_z];
}

static void reset(Instance *inst) { memset(inst->model, 0, sizeof(Contact)); }

static void changed(Instance *inst, int vr) {
    (void)vr;
    M(inst)->valid = 0;
}

/* first input that is not finite, or -1 */
static int bad_input(const Instance *inst) {
    if (!isfinite(inst->v[VR_u_x])) return VR_u_x;
    if (!isfinite(inst->v[VR_u_y])) return VR_u_y;
    if (!isfinite(inst->v[VR_u_z])) return VR_u_z;
    return -1;
}

static void nan_outputs(double *out) {
    int i;
    for (i = 0; i < 9; i++) out[i] = NAN;
    out[4] = out[5] = 0.0;
}

/* "`var` rule, got kt_xx=..., ..., n0=..." into msg */
static void setup_message(int code, const double *par, char *msg, size_t len) {
    char b[FC3D_PAR_LEN][40];
    int i;
    for (i = 0; i < FC3D_PAR_LEN; i++) glue_num(par[i], b[i], 40);
    snprintf(msg, len, "`%s` %s, got kt_xx=%s, kt_xy=%s, kt_yy=%s, kn=%s, mu=%s, n0=%s", SETUP_VAR[code],
             SETUP_MSG[code], b[0], b[1], b[2], b[3], b[4], b[5]);
}

/* outputs in initialization mode: the state fmi2ExitInitializationMode would commit (NaN if invalid) */
static void initial_outputs(Instance *inst, Contact *m) {
    double par[FC3D_PAR_LEN], aux[FC3D_AUX_LEN], u[3];
    params(inst, par);
    inputs(inst, u);
    if (bad_input(inst) >= 0 || fc3d_setup(par, aux) != 0
            || fc3d_initial(aux, u, inst->v[VR_f0_x], inst->v[VR_f0_y], m->out) != 0)
        nan_outputs(m->out);
}

static void outputs(Instance *inst) {
    Contact *m = M(inst);
    double u[3];
    int i;
    if (!m->valid) {
        m->code = 0;
        if (!m->initialized) {
            initial_outputs(inst, m);
        } else if (bad_input(inst) >= 0) {
            nan_outputs(m->out);
        } else {
            inputs(inst, u);
            m->code = fc3d_eval(m->aux, m->st, u, m->out);
        }
        m->valid = 1;
    }
    for (i = 0; i < 9; i++) inst->v[OUT_VRS[i]] = m->out[i];
}

static void commit(Contact *m, const double *u) {
    memcpy(m->st, u, 3 * sizeof(double));
    memcpy(m->st + 3, m->out + 9, 4 * sizeof(double));
}

static fmi2Status exit_init(Instance *inst) {
    Contact *m = M(inst);
    double par[FC3D_PAR_LEN], u[3], out[FC3D_OUT_LEN];
    char msg[512], b1[40], b2[40];
    int code, bad;
    params(inst, par);
    code = fc3d_setup(par, m->aux);
    if (code != 0) {
        setup_message(code, par, msg, sizeof msg);
        glue_log(inst, fmi2Error, "fmi2ExitInitializationMode: invalid parameter: %s", msg);
        return fmi2Error;
    }
    bad = bad_input(inst);
    if (bad >= 0) {
        glue_log(inst, fmi2Error, "fmi2ExitInitializationMode: invalid parameter: `%s` must be finite, got %s",
                 VARS[bad].name, glue_num(inst->v[bad], b1, 40));
        return fmi2Error;
    }
    inputs(inst, u);
    code = fc3d_initial(m->aux, u, inst->v[VR_f0_x], inst->v[VR_f0_y], out);
    if (code == 1 || code == 2) {
        int vr = code == 1 ? VR_f0_x : VR_f0_y;
        glue_log(inst, fmi2Error, "fmi2ExitInitializationMode: invalid parameter: `%s` must be finite, got %s",
                 VARS[vr].name, glue_num(inst->v[vr], b1, 40));
        return fmi2Error;
    }
    if (code == 13 || code == 15) {     /* n(u_z) out of range, an overflowing slip position */
        char b3[40];
        glue_log(inst, fmi2Error, "fmi2ExitInitializationMode: invalid parameter: `%s` %s, got u_x=%s, u_y=%s, "
                 "u_z=%s", SETUP_VAR[code], SETUP_MSG[code], glue_num(u[0], b1, 40), glue_num(u[1], b2, 40),
                 glue_num(u[2], b3, 40));
        return fmi2Error;
    }
    if (code != 0) {     /* the kernel left the slip limit and |f0| in out[0], out[1] */
        glue_log(inst, fmi2Error, "fmi2ExitInitializationMode: invalid parameter: `f0_x`, `f0_y`: the initial "
                 "force must satisfy |f0| <= mu*n(u_z) = %s N, got |f0| = %s N",
                 glue_num(out[0], b1, 40), glue_num(out[1], b2, 40));
        return fmi2Error;
    }
    memcpy(m->out, out, sizeof out);
    commit(m, u);
    m->initialized = 1;
    m->valid = 0;
    return fmi2OK;
}

static fmi2Status do_step(Instance *inst, double t, double h) {
    static const int CHECK[3] = {0, 1, 6};       /* f_x, f_y, dissipated_energy */
    Contact *m = M(inst);
    double u[3];
    char b[40];
    int bad = bad_input(inst), i;
    if (bad >= 0) {
        glue_log(inst, fmi2Error, "fmi2DoStep rejected: input `%s` must be finite, got %s; the state is unchanged",
                 VARS[bad].name, glue_num(inst->v[bad], b, sizeof b));
        return fmi2Error;
    }
    outputs(inst);
    if (m->code != 0) {
        char b1[40], b2[40], b3[40], b4[40], b5[40], b6[40];
        glue_log(inst, fmi2Error, "fmi2DoStep rejected: `%s` %s (u=(%s, %s, %s), committed u=(%s, %s, %s)); the "
                 "state is unchanged", SETUP_VAR[m->code], SETUP_MSG[m->code], glue_num(inst->v[VR_u_x], b1, 40),
                 glue_num(inst->v[VR_u_y], b2, 40), glue_num(inst->v[VR_u_z], b3, 40), glue_num(m->st[0], b4, 40),
                 glue_num(m->st[1], b5, 40), glue_num(m->st[2], b6, 40));
        return fmi2Error;
    }
    for (i = 0; i < 3; i++) {
        if (!isfinite(m->out[CHECK[i]])) {
            glue_log(inst, fmi2Error, "fmi2DoStep rejected: the outputs would be non-finite (`%s` = %s); the "
                     "state is unchanged", VARS[OUT_VRS[CHECK[i]]].name, glue_num(m->out[CHECK[i]], b, sizeof b));
            return fmi2Error;
        }
    }
    inputs(inst, u);
    commit(m, u);
    inst->time = t + h;
    return fmi2OK;
}

/* ----------------------------------------------------------------- state */
static void get_state(const Instance *inst, double *s) {
    const Contact *m = M(inst);
    const double *v = inst->v;
    int i;
    memcpy(s, m->st, FC3D_ST_LEN * sizeof(double));
    s[S_IN] = v[VR_u_x];
    s[S_IN + 1] = v[VR_u_y];
    s[S_IN + 2] = v[VR_u_z];
    for (i = 0; i < FC3D_PAR_LEN; i++) s[S_PAR + i] = v[PAR_VRS[i]];
    s[S_INIT] = m->initialized ? 1.0 : 0.0;
    s[S_INIT + 1] = inst->time;
    s[S_INIT + 2] = v[VR_f0_x];
    s[S_INIT + 3] = v[VR_f0_y];
}

static int set_state(Instance *inst, const double *s) {
    Contact *m = M(inst);
    double *v = inst->v, par[FC3D_PAR_LEN];
    int i;
    memcpy(m->st, s, FC3D_ST_LEN * sizeof(double));
    v[VR_u_x] = s[S_IN];
    v[VR_u_y] = s[S_IN + 1];
    v[VR_u_z] = s[S_IN + 2];
    for (i = 0; i < FC3D_PAR_LEN; i++) v[PAR_VRS[i]] = s[S_PAR + i];
    m->initialized = s[S_INIT] != 0.0;
    inst->time = s[S_INIT + 1];
    v[VR_f0_x] = s[S_INIT + 2];
    v[VR_f0_y] = s[S_INIT + 3];
    if (m->initialized) {
        params(inst, par);
        fc3d_setup(par, m->aux);     /* valid: checked by check_state */
    }
    m->valid = 0;
    return m->initialized;
}

static int check_state(int version, const double *vals, int n, double *s, char *msg, size_t len) {
    double aux[FC3D_AUX_LEN];
    char text[400];
    int i, code;
    if (version != 1) {
        snprintf(msg, len, "FMU state format version %d is not supported (supported: [1])", version);
        return 1;
    }
    if (n != STATE_LEN) {
        snprintf(msg, len, "FMU state version %d must hold %d values, got %d", version, STATE_LEN, n);
        return 1;
    }
    memcpy(s, vals, (size_t)n * sizeof(double));
    for (i = 0; i < STATE_LEN; i++) {
        if (!isfinite(s[i])) {                 /* the current inputs too (issue 13) */
            snprintf(msg, len, "FMU state holds a non-finite value: %s", STATE_NAMES[i]);
            return 1;
        }
    }
    if (s[S_INIT] != 0.0 && s[S_INIT] != 1.0) {
        snprintf(msg, len, "FMU state flags must be 0 or 1");
        return 1;
    }
    if (s[S_INIT] == 1.0) {
        code = fc3d_setup(s + S_PAR, aux);
        if (code != 0) {
            setup_message(code, s + S_PAR, text, sizeof text);
            snprintf(msg, len, "FMU state holds an invalid parameter: %s", text);
            return 1;
        }
        code = fc3d_state_check(aux, s);
        if (code != 0) {
            snprintf(msg, len, "FMU state is inconsistent: `%s` %s (force (%.17g, %.17g) N, committed u_z %.17g m, "
                     "phase %.17g, mu=%.17g, energy %.17g J)", SETUP_VAR[code], SETUP_MSG[code], s[3], s[4], s[2],
                     s[6], s[S_PAR + 4], s[5]);
            return 1;
        }
    }
    return 0;
}

const ModelInfo MODEL = {
    MODEL_IDENTIFIER, MODEL_GUID, "FC3D", 1, STATE_LEN, NVARS, VARS, sizeof(Contact),
    reset, changed, outputs, exit_init, do_step, get_state, set_state, check_state,
};
