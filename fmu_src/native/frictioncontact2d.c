/* FrictionContact2D, native: the model hooks of glue.c around the contact kernels.
 *
 * Semantics: those of fmu_src/frictioncontact2d.py (docs/fmu.md).  The
 * physics (stiffness preparation, the segment update of the library's
 * segment_iso / segment_aniso, energy, slipping, slip position, the initial
 * force returned onto the slip limit, state consistency) comes from the
 * Numba kernels in contact/_law_step_kernels.py (fc2d_kernels.h); this file
 * only stores values, checks what is finite, logs and returns status codes.
 * Error codes of the kernels (setup, a step that cannot be represented, an
 * inconsistent restored state) share one numbering, FC2D_SETUP_VARIABLES /
 * FC2D_SETUP_MESSAGES (contact._law_step_kernels.SETUP_ERRORS).
 *
 * Generated and passed by build.py: fc2d_vars.h (variable table from the
 * slave's VARIABLES, VR_* value references, NL_INPUT, the GUID) and
 * fc2d_kernels.h (entry points, buffer sizes).
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "glue.h"
#include "fc2d_vars.h"
#include "fc2d_kernels.h"

#define STATE_LEN 18     /* state format version 2 (version 1: 16 values, f0 = 0) */

typedef struct {
    double aux[FC2D_AUX_LEN];  /* derived contact data (fc2d_setup) */
    double st[FC2D_ST_LEN];    /* committed u_x, u_y, f_x, f_y, energy, slipping, F */
    double out[FC2D_OUT_LEN];  /* outputs at the current inputs, then the state a commit takes */
    int initialized;
    int valid;                 /* out is up to date */
    int code;                  /* fc2d_eval's error code for out (0: out holds a state to commit) */
} Contact;

static const char *const SETUP_MSG[] = FC2D_SETUP_MESSAGES;      /* by error code, from build.py */
static const char *const SETUP_VAR[] = FC2D_SETUP_VARIABLES;

/* what each value of the state vector is (get_state), for messages */
static const char *const STATE_NAMES[STATE_LEN] = {
    "committed u_x", "committed u_y", "committed f_x", "committed f_y", "dissipated_energy", "slipping",
    "slip limit", "u_x", "u_y", "normal_load", "k_xx", "k_xy", "k_yy", "mu", "initialized", "time", "f0_x", "f0_y"};

static Contact *M(const Instance *inst) { return (Contact *)inst->model; }

static void params(const Instance *inst, double *par) {
    par[0] = inst->v[VR_k_xx];
    par[1] = inst->v[VR_k_xy];
    par[2] = inst->v[VR_k_yy];
    par[3] = inst->v[VR_mu];
    par[4] = inst->v[VR_normal_load];
}

static void inputs(const Instance *inst, double *u) {
    u[0] = inst->v[VR_u_x];
    u[1] = inst->v[VR_u_y];
    u[2] = inst->v[VR_normal_load];
}

static void reset(Instance *inst) { memset(inst->model, 0, sizeof(Contact)); }

static void changed(Instance *inst, int vr) {
    (void)vr;
    M(inst)->valid = 0;
}

/* first input that is not finite (or a negative normal load input), or -1 */
static int bad_input(const Instance *inst) {
    if (!isfinite(inst->v[VR_u_x])) return VR_u_x;
    if (!isfinite(inst->v[VR_u_y])) return VR_u_y;
    if (NL_INPUT && !(isfinite(inst->v[VR_normal_load]) && inst->v[VR_normal_load] >= 0.0)) return VR_normal_load;
    return -1;
}

static void nan_outputs(double *out) {
    int i;
    for (i = 0; i < 6; i++) out[i] = NAN;
    out[2] = 0.0;
}

/* outputs in initialization mode: the state fmi2ExitInitializationMode would commit */
static void initial_outputs(Instance *inst, Contact *m) {
    double par[5], aux[FC2D_AUX_LEN], u[3];
    double f0x = inst->v[VR_f0_x], f0y = inst->v[VR_f0_y];
    params(inst, par);
    inputs(inst, u);
    if (fc2d_setup(par, aux) != 0) {
        if (f0x != 0.0 || f0y != 0.0) {
            nan_outputs(m->out);
            return;
        }
        memset(aux, 0, sizeof aux);      /* relaxed: needs no valid parameter */
    }
    if (fc2d_initial(aux, u, f0x, f0y, m->out) != 0) nan_outputs(m->out);
}

static void outputs(Instance *inst) {
    Contact *m = M(inst);
    double u[3];
    if (!m->valid) {
        m->code = 0;
        if (!m->initialized) {
            initial_outputs(inst, m);
        } else if (bad_input(inst) >= 0) {
            nan_outputs(m->out);
        } else {
            inputs(inst, u);
            m->code = fc2d_eval(m->aux, m->st, u, m->out);
        }
        m->valid = 1;
    }
    inst->v[VR_f_x] = m->out[0];
    inst->v[VR_f_y] = m->out[1];
    inst->v[VR_slipping] = m->out[2];
    inst->v[VR_dissipated_energy] = m->out[3];
    inst->v[VR_w_x] = m->out[4];
    inst->v[VR_w_y] = m->out[5];
}

static void commit(Contact *m, const double *u) {
    m->st[0] = u[0];
    m->st[1] = u[1];
    memcpy(m->st + 2, m->out + 6, 5 * sizeof(double));
}

static fmi2Status exit_init(Instance *inst) {
    Contact *m = M(inst);
    double par[5], u[3], out[FC2D_OUT_LEN];
    char b1[40], b2[40], b3[40], b4[40], b5[40];
    int code, bad;
    params(inst, par);
    code = fc2d_setup(par, m->aux);
    if (code != 0) {
        glue_log(inst, fmi2Error, "fmi2ExitInitializationMode: invalid parameter: `%s` %s, got k_xx=%s, k_xy=%s, "
                 "k_yy=%s, mu=%s, normal_load=%s", SETUP_VAR[code], SETUP_MSG[code], glue_num(par[0], b1, 40),
                 glue_num(par[1], b2, 40), glue_num(par[2], b3, 40), glue_num(par[3], b4, 40),
                 glue_num(par[4], b5, 40));
        return fmi2Error;
    }
    bad = bad_input(inst);
    if (bad >= 0) {
        glue_log(inst, fmi2Error, "fmi2ExitInitializationMode: invalid parameter: `%s` must be finite%s, got %s",
                 VARS[bad].name, bad == VR_normal_load ? " and >= 0" : "", glue_num(inst->v[bad], b1, 40));
        return fmi2Error;
    }
    inputs(inst, u);
    code = fc2d_initial(m->aux, u, inst->v[VR_f0_x], inst->v[VR_f0_y], out);
    if (code == 1 || code == 2) {
        int vr = code == 1 ? VR_f0_x : VR_f0_y;
        glue_log(inst, fmi2Error, "fmi2ExitInitializationMode: invalid parameter: `%s` must be finite, got %s",
                 VARS[vr].name, glue_num(inst->v[vr], b1, 40));
        return fmi2Error;
    }
    if (code == 12) {
        glue_log(inst, fmi2Error, "fmi2ExitInitializationMode: invalid parameter: `u_x`, `u_y` (%s, %s): the "
                 "slip position u - k^-1 f overflows the float range", glue_num(u[0], b1, 40), glue_num(u[1], b2, 40));
        return fmi2Error;
    }
    if (code != 0) {
        glue_log(inst, fmi2Error, "fmi2ExitInitializationMode: invalid parameter: `f0_x`, `f0_y`: the initial "
                 "force (%s, %s) N is too large to be returned onto the slip limit mu*normal_load = %s N",
                 glue_num(inst->v[VR_f0_x], b1, 40), glue_num(inst->v[VR_f0_y], b2, 40),
                 glue_num(par[3] * u[2], b3, 40));
        return fmi2Error;
    }
    memcpy(m->out, out, sizeof out);
    commit(m, u);
    m->initialized = 1;
    m->valid = 0;
    return fmi2OK;
}

static fmi2Status do_step(Instance *inst, double t, double h) {
    Contact *m = M(inst);
    double u[3];
    char b[40];
    int bad = bad_input(inst), i;
    if (bad >= 0) {
        glue_log(inst, fmi2Error, "fmi2DoStep rejected: input `%s` must be finite%s, got %s; the state is unchanged",
                 VARS[bad].name, bad == VR_normal_load ? " and >= 0" : "", glue_num(inst->v[bad], b, sizeof b));
        return fmi2Error;
    }
    outputs(inst);
    if (m->code != 0) {
        char b1[40], b2[40], b3[40], b4[40], b5[40];
        glue_log(inst, fmi2Error, "fmi2DoStep rejected: `%s` %s (u_x=%s, u_y=%s, committed u=(%s, %s), "
                 "normal_load=%s); the state is unchanged", SETUP_VAR[m->code], SETUP_MSG[m->code],
                 glue_num(inst->v[VR_u_x], b1, 40), glue_num(inst->v[VR_u_y], b2, 40), glue_num(m->st[0], b3, 40),
                 glue_num(m->st[1], b4, 40), glue_num(inst->v[VR_normal_load], b5, 40));
        return fmi2Error;
    }
    for (i = 0; i < 6; i++) {
        if (!isfinite(m->out[i])) {
            glue_log(inst, fmi2Error, "fmi2DoStep rejected: the outputs would be non-finite (`%s` = %s); the "
                     "state is unchanged", i == 0 ? "f_x" : i == 1 ? "f_y" : i == 3 ? "dissipated_energy"
                     : i == 4 ? "w_x" : "w_y", glue_num(m->out[i], b, sizeof b));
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
    memcpy(s, m->st, 7 * sizeof(double));
    s[7] = v[VR_u_x];
    s[8] = v[VR_u_y];
    s[9] = v[VR_normal_load];
    s[10] = v[VR_k_xx];
    s[11] = v[VR_k_xy];
    s[12] = v[VR_k_yy];
    s[13] = v[VR_mu];
    s[14] = m->initialized ? 1.0 : 0.0;
    s[15] = inst->time;
    s[16] = v[VR_f0_x];
    s[17] = v[VR_f0_y];
}

static int set_state(Instance *inst, const double *s) {
    Contact *m = M(inst);
    double *v = inst->v, par[5];
    memcpy(m->st, s, 7 * sizeof(double));
    v[VR_u_x] = s[7];
    v[VR_u_y] = s[8];
    v[VR_normal_load] = s[9];
    v[VR_k_xx] = s[10];
    v[VR_k_xy] = s[11];
    v[VR_k_yy] = s[12];
    v[VR_mu] = s[13];
    m->initialized = s[14] != 0.0;
    inst->time = s[15];
    v[VR_f0_x] = s[16];
    v[VR_f0_y] = s[17];
    if (m->initialized) {
        params(inst, par);
        fc2d_setup(par, m->aux);     /* valid: checked by check_state */
    }
    m->valid = 0;
    return m->initialized;
}

static int check_state(int version, const double *vals, int n, double *s, char *msg, size_t len) {
    double par[5], aux[FC2D_AUX_LEN];
    int i, want = version == 1 ? 16 : 18, code;
    if (version != 1 && version != 2) {
        snprintf(msg, len, "FMU state format version %d is not supported (supported: [1, 2])", version);
        return 1;
    }
    if (n != want) {
        snprintf(msg, len, "FMU state version %d must hold %d values, got %d", version, want, n);
        return 1;
    }
    memcpy(s, vals, (size_t)n * sizeof(double));
    if (version == 1) s[16] = s[17] = 0.0;     /* builds without f0 started relaxed */
    for (i = 0; i < STATE_LEN; i++) {
        if (!isfinite(s[i])) {                 /* the current inputs too (issue 13) */
            snprintf(msg, len, "FMU state holds a non-finite value: %s", STATE_NAMES[i]);
            return 1;
        }
    }
    if ((s[5] != 0.0 && s[5] != 1.0) || (s[14] != 0.0 && s[14] != 1.0)) {
        snprintf(msg, len, "FMU state flags must be 0 or 1");
        return 1;
    }
    if (s[14] == 1.0) {
        par[0] = s[10]; par[1] = s[11]; par[2] = s[12]; par[3] = s[13]; par[4] = s[9];
        code = fc2d_setup(par, aux);
        if (code != 0) {
            snprintf(msg, len, "FMU state holds an invalid parameter: `%s` %s", SETUP_VAR[code], SETUP_MSG[code]);
            return 1;
        }
        code = fc2d_state_check(aux, s, s[9], NL_INPUT ? 0.0 : 1.0);
        if (code != 0) {
            snprintf(msg, len, "FMU state is inconsistent: `%s` %s (force (%.17g, %.17g) N, slip limit %.17g N, "
                     "mu=%.17g, normal_load=%.17g, energy %.17g J)", SETUP_VAR[code], SETUP_MSG[code], s[2], s[3],
                     s[6], s[13], s[9], s[4]);
            return 1;
        }
    }
    return 0;
}

const ModelInfo MODEL = {
    MODEL_IDENTIFIER, MODEL_GUID, "FC2D", 2, STATE_LEN, NVARS, VARS, sizeof(Contact),
    reset, changed, outputs, exit_init, do_step, get_state, set_state, check_state,
};
