/*
 * A minimal FMI 2.0 co-simulation host without a Python interpreter of its own.
 *
 *   host LIBPYTHON FMU_BINARY GUID RESOURCE_URI PATH_FILE
 *
 * 1. dlopen(LIBPYTHON, RTLD_NOW | RTLD_GLOBAL): a pythonfmu FMU does not embed
 *    Python; its binary and the extension modules it imports (numpy, numba)
 *    need the libpython symbols in the global namespace.  The FMU starts the
 *    interpreter itself (Py_Initialize in its own thread).
 * 2. dlopen(FMU_BINARY) (binaries/linux64/FrictionContact2D.so), instantiate,
 *    initialize at the first displacement of PATH_FILE, then for every next
 *    line "u_x u_y f_x f_y" set the inputs, read the outputs (direct
 *    feedthrough) and compare with the expected force (relative 1e-12),
 *    then doStep.
 * 3. fmi2Terminate, fmi2FreeInstance, return 0 from main: the process must
 *    then exit cleanly (the test checks the exit status).
 *
 * Prints "OK <n> steps, max relative error <e>" on success.
 */
#include <dlfcn.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef void *fmi2Component;
typedef unsigned int fmi2ValueReference;
typedef int fmi2Status;
typedef struct {
    void (*logger)(void *, const char *, fmi2Status, const char *, const char *, ...);
    void *(*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void *);
    void *stepFinished;
    void *componentEnvironment;
} fmi2CallbackFunctions;

static void logger(void *env, const char *instance, fmi2Status status, const char *category,
                   const char *message, ...) {
    va_list ap;
    (void)env;
    (void)category;
    va_start(ap, message);
    fprintf(stderr, "[%s %d] ", instance, status);
    vfprintf(stderr, message, ap);
    fputc('\n', stderr);
    va_end(ap);
}

#define LOAD(name)                                                                 \
    name##_t name = (name##_t)dlsym(fmu, #name);                                   \
    if (!name) {                                                                   \
        fprintf(stderr, "host: missing %s\n", #name);                              \
        return 3;                                                                  \
    }

typedef fmi2Component (*fmi2Instantiate_t)(const char *, int, const char *, const char *,
                                           const fmi2CallbackFunctions *, int, int);
typedef fmi2Status (*fmi2SetupExperiment_t)(fmi2Component, int, double, double, int, double);
typedef fmi2Status (*fmi2EnterInitializationMode_t)(fmi2Component);
typedef fmi2Status (*fmi2ExitInitializationMode_t)(fmi2Component);
typedef fmi2Status (*fmi2SetReal_t)(fmi2Component, const fmi2ValueReference *, size_t, const double *);
typedef fmi2Status (*fmi2GetReal_t)(fmi2Component, const fmi2ValueReference *, size_t, double *);
typedef fmi2Status (*fmi2DoStep_t)(fmi2Component, double, double, int);
typedef fmi2Status (*fmi2Terminate_t)(fmi2Component);
typedef void (*fmi2FreeInstance_t)(fmi2Component);

int main(int argc, char **argv) {
    if (argc != 6) {
        fprintf(stderr, "usage: %s LIBPYTHON FMU_BINARY GUID RESOURCE_URI PATH_FILE\n", argv[0]);
        return 2;
    }
    void *py = dlopen(argv[1], RTLD_NOW | RTLD_GLOBAL);
    if (!py) {
        fprintf(stderr, "host: %s\n", dlerror());
        return 3;
    }
    void *fmu = dlopen(argv[2], RTLD_NOW | RTLD_LOCAL);
    if (!fmu) {
        fprintf(stderr, "host: %s\n", dlerror());
        return 3;
    }
    LOAD(fmi2Instantiate)
    LOAD(fmi2SetupExperiment)
    LOAD(fmi2EnterInitializationMode)
    LOAD(fmi2ExitInitializationMode)
    LOAD(fmi2SetReal)
    LOAD(fmi2GetReal)
    LOAD(fmi2DoStep)
    LOAD(fmi2Terminate)
    LOAD(fmi2FreeInstance)

    FILE *in = fopen(argv[5], "r");
    if (!in) {
        perror("host: path file");
        return 3;
    }
    double u[2], fe[2];
    if (fscanf(in, "%lf %lf %lf %lf", &u[0], &u[1], &fe[0], &fe[1]) != 4) {
        fprintf(stderr, "host: empty path file\n");
        return 3;
    }
    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    fmi2Component c = fmi2Instantiate("chost", 1 /* fmi2CoSimulation */, argv[3], argv[4], &cb, 0, 0);
    if (!c) {
        fprintf(stderr, "host: fmi2Instantiate failed\n");
        return 4;
    }
    /* value references of FrictionContact2D: u_x 0, u_y 1, f_x 2, f_y 3 */
    const fmi2ValueReference vu[2] = {0, 1}, vf[2] = {2, 3};
    if (fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0) || fmi2EnterInitializationMode(c) ||
        fmi2SetReal(c, vu, 2, u) || fmi2ExitInitializationMode(c)) {
        fprintf(stderr, "host: initialization failed\n");
        return 4;
    }
    double t = 0.0, h = 0.01, maxerr = 0.0, f[2];
    int n = 0;
    while (fscanf(in, "%lf %lf %lf %lf", &u[0], &u[1], &fe[0], &fe[1]) == 4) {
        if (fmi2SetReal(c, vu, 2, u) || fmi2GetReal(c, vf, 2, f)) {
            fprintf(stderr, "host: set/get failed at step %d\n", n);
            return 5;
        }
        double scale = fmax(fabs(fe[0]), fabs(fe[1]));
        for (int i = 0; i < 2; i++) {
            double e = fabs(f[i] - fe[i]) / (scale > 0 ? scale : 1.0);
            if (!(e <= maxerr)) maxerr = e;   /* NaN-safe */
        }
        if (fmi2DoStep(c, t, h, 1)) {
            fprintf(stderr, "host: doStep failed at step %d\n", n);
            return 5;
        }
        t += h;
        n++;
    }
    fclose(in);
    fmi2Terminate(c);
    fmi2FreeInstance(c);
    if (!(maxerr <= 1e-12)) {
        printf("FAIL %d steps, max relative error %.3e\n", n, maxerr);
        return 6;
    }
    printf("OK %d steps, max relative error %.3e\n", n, maxerr);
    fflush(stdout);
    return 0;
}
