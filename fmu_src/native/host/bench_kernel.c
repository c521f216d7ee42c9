/* The contact kernel called directly from C, no FMI in between (benchmarks/bench_native.py).
 *
 *   bench_kernel NSTEPS      prints ns per step
 *
 * Linked with the linux64 kernel object of the contact (fc2d-*.o): per step
 * one fc2d_eval (the outputs for the new input) and the commit (copying the
 * state it returns), on the ellipse of host.c's bench-contact.
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "fc2d_kernels.h"

static double now(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

int main(int argc, char **argv) {
    long i, n = argc > 1 ? atol(argv[1]) : 1000000;
    double par[5] = {20.0, 0.0, 20.0, 0.5, 5.0}, aux[FC2D_AUX_LEN], st[FC2D_ST_LEN], out[FC2D_OUT_LEN];
    double u[3] = {0.3, 0.0, 5.0}, acc = 0.0, t0, t1, *path;
    if (fc2d_setup(par, aux) != 0 || fc2d_initial(aux, u, 0.0, 0.0, out) != 0) return 1;
    st[0] = u[0];
    st[1] = u[1];
    memcpy(st + 2, out + 6, 5 * sizeof(double));
    path = (double *)malloc(2 * (size_t)n * sizeof(double));
    for (i = 0; i < n; i++) {
        path[2 * i] = 0.3 * cos(6.283185307179586 * (double)i / 400.0);
        path[2 * i + 1] = 0.1 * sin(6.283185307179586 * (double)i / 400.0);
    }
    t0 = now();
    for (i = 0; i < n; i++) {
        u[0] = path[2 * i];
        u[1] = path[2 * i + 1];
        fc2d_eval(aux, st, u, out);
        st[0] = u[0];
        st[1] = u[1];
        memcpy(st + 2, out + 6, 5 * sizeof(double));
        acc += out[0] + out[1];
    }
    t1 = now();
    printf("%.6g ns/step (checksum %.17g)\n", 1e9 * (t1 - t0) / (double)n, acc);
    free(path);
    return 0;
}
