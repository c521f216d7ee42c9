/* FrictionContact3D, native: its configuration of contact.c (the glue of both contacts).
 *
 * The kernels: contact/_law3d_step_kernels.py (fc3d_kernels.h).  State format
 * version 1: the kernel's st (7: u (3), f (2), energy, phase), u_x, u_y, u_z,
 * kt_xx, kt_xy, kt_yy, kn, mu, n0, initialized, time, f0_x, f0_y.
 */
#define ST_U 3                 /* u_x, u_y, u_z lead the committed state */
#define RELAXED_INITIAL 0
#define NONNEG_INPUT (-1)
#define PAR_VRS {VR_kt_xx, VR_kt_xy, VR_kt_yy, VR_kn, VR_mu, VR_n0}
#define U_VRS {VR_u_x, VR_u_y, VR_u_z}
#define OUT_VRS {VR_f_x, VR_f_y, VR_f_z, VR_normal_load, VR_in_contact, VR_slipping, VR_dissipated_energy, \
    VR_w_x, VR_w_y}
#define FINITE_OUTPUTS {0, 1, 6}           /* f_x, f_y, dissipated_energy */
#define CHECKED_INPUTS {VR_u_x, VR_u_y, VR_u_z}
#define STATE_VRS {VR_u_x, VR_u_y, VR_u_z, VR_kt_xx, VR_kt_xy, VR_kt_yy, VR_kn, VR_mu, VR_n0}
#define STATE_FORMATS {20}
#define STATE_FLAGS {S_INIT}
#define STATE_NAMES {"committed u_x", "committed u_y", "committed u_z", "committed f_x", "committed f_y", \
    "dissipated_energy", "phase", "u_x", "u_y", "u_z", "kt_xx", "kt_xy", "kt_yy", "kn", "mu", "n0", "initialized", \
    "time", "f0_x", "f0_y"}

/* the message of k_initial's codes other than 1, 2 (f0 not finite); the kernel left the slip limit
 * and |f0| in out[0], out[1] */
static void initial_message(const Instance *inst, int code, const double *u, const double *par, const double *out,
                            char *msg, size_t len) {
    char b1[40], b2[40], b3[40];
    (void)inst;
    (void)par;
    if (code == 13 || code == 15)      /* n(u_z) out of range, an overflowing slip position */
        snprintf(msg, len, "`%s` %s, got u_x=%s, u_y=%s, u_z=%s", SETUP_VAR[code], SETUP_MSG[code],
                 glue_num(u[0], b1, 40), glue_num(u[1], b2, 40), glue_num(u[2], b3, 40));
    else
        snprintf(msg, len, "`f0_x`, `f0_y`: the initial force must satisfy |f0| <= mu*n(u_z) = %s N, got |f0| = %s N",
                 glue_num(out[0], b1, 40), glue_num(out[1], b2, 40));
}

/* the inputs and state of a step k_eval refused */
static void step_context(const Instance *inst, const Contact *m, char *msg, size_t len) {
    char b1[40], b2[40], b3[40], b4[40], b5[40], b6[40];
    snprintf(msg, len, "u=(%s, %s, %s), committed u=(%s, %s, %s)", glue_num(inst->v[VR_u_x], b1, 40),
             glue_num(inst->v[VR_u_y], b2, 40), glue_num(inst->v[VR_u_z], b3, 40), glue_num(m->st[0], b4, 40),
             glue_num(m->st[1], b5, 40), glue_num(m->st[2], b6, 40));
}

/* the kernel's consistency check of a restored state s (parameters valid) */
static int state_consistency(const double *aux, const double *s) { return fc3d_state_check(aux, s); }

static void state_message(int code, const double *s, char *msg, size_t len) {
    (void)code;
    snprintf(msg, len, "force (%.17g, %.17g) N, committed u_z %.17g m, phase %.17g, mu=%.17g, energy %.17g J",
             s[3], s[4], s[2], s[6], s[K_ST_LEN + 7], s[5]);
}
