/* FrictionContact2D, native: its configuration of contact.c (the glue of both contacts).
 *
 * The kernels: contact/_law_step_kernels.py (fc2d_kernels.h).  State format
 * version 2: the kernel's st (7), u_x, u_y, normal_load, k_xx, k_xy, k_yy, mu,
 * initialized, time, f0_x, f0_y (version 1: 16 values, without f0).  NL_INPUT:
 * the variant with normal_load an input (build.py).
 */
#define ST_U 2                 /* u_x, u_y lead the committed state */
#define RELAXED_INITIAL 1      /* initial outputs without f0 need no valid parameter */
#define NONNEG_INPUT (NL_INPUT ? VR_normal_load : -1)
#define PAR_VRS {VR_k_xx, VR_k_xy, VR_k_yy, VR_mu, VR_normal_load}
#define U_VRS {VR_u_x, VR_u_y, VR_normal_load}
#define OUT_VRS {VR_f_x, VR_f_y, VR_slipping, VR_dissipated_energy, VR_w_x, VR_w_y}
#define FINITE_OUTPUTS {0, 1, 3, 4, 5}
#if NL_INPUT
#define CHECKED_INPUTS {VR_u_x, VR_u_y, VR_normal_load}
#else
#define CHECKED_INPUTS {VR_u_x, VR_u_y}
#endif
#define STATE_VRS {VR_u_x, VR_u_y, VR_normal_load, VR_k_xx, VR_k_xy, VR_k_yy, VR_mu}
#define STATE_FORMATS {16, 18}
#define STATE_FLAGS {5, S_INIT}
#define STATE_NAMES {"committed u_x", "committed u_y", "committed f_x", "committed f_y", "dissipated_energy", \
    "slipping", "slip limit", "u_x", "u_y", "normal_load", "k_xx", "k_xy", "k_yy", "mu", "initialized", "time", \
    "f0_x", "f0_y"}

/* the message of k_initial's codes other than 1, 2 (f0 not finite) */
static void initial_message(const Instance *inst, int code, const double *u, const double *par, const double *out,
                            char *msg, size_t len) {
    char b1[40], b2[40], b3[40];
    (void)out;
    if (code == 12)
        snprintf(msg, len, "`u_x`, `u_y` (%s, %s): the slip position u - k^-1 f overflows the float range",
                 glue_num(u[0], b1, 40), glue_num(u[1], b2, 40));
    else
        snprintf(msg, len, "`f0_x`, `f0_y`: the initial force (%s, %s) N is too large to be returned onto the slip "
                 "limit mu*normal_load = %s N", glue_num(inst->v[VR_f0_x], b1, 40), glue_num(inst->v[VR_f0_y], b2, 40),
                 glue_num(par[3] * u[2], b3, 40));
}

/* the inputs and state of a step k_eval refused */
static void step_context(const Instance *inst, const Contact *m, char *msg, size_t len) {
    char b1[40], b2[40], b3[40], b4[40], b5[40];
    snprintf(msg, len, "u_x=%s, u_y=%s, committed u=(%s, %s), normal_load=%s", glue_num(inst->v[VR_u_x], b1, 40),
             glue_num(inst->v[VR_u_y], b2, 40), glue_num(m->st[0], b3, 40), glue_num(m->st[1], b4, 40),
             glue_num(inst->v[VR_normal_load], b5, 40));
}

/* the kernel's consistency check of a restored state s (parameters valid) */
static int state_consistency(const double *aux, const double *s) {
    return fc2d_state_check(aux, s, s[9], NL_INPUT ? 0.0 : 1.0);
}

static void state_message(int code, const double *s, char *msg, size_t len) {
    (void)code;
    snprintf(msg, len, "force (%.17g, %.17g) N, slip limit %.17g N, mu=%.17g, normal_load=%.17g, energy %.17g J",
             s[2], s[3], s[6], s[13], s[9], s[4]);
}
