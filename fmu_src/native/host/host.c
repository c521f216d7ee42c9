/* A minimal FMI 2.0 co-simulation host in C (tests and benchmarks of the native FMUs).
 *
 * No Python, no XML parser: the FMUs are given as extracted folders with
 * their model identifier and GUID (read from modelDescription.xml by the
 * caller).  Value references are those of the frictionfmu FMUs (the test
 * checks them against the modelDescription.xml).
 *
 *   host cosim  CDIR CID CGUID ODIR OID OGUID NORMAL_LOAD FREQ STEPS_PER_PERIOD PERIODS
 *       Jacobi coupling as oscillator.cosimulate(coupling="jacobi") and libcosim: both
 *       FMUs step with the outputs of the previous communication point.  Prints the
 *       last period, one line per step: t x y v_x v_y f_x f_y energy (%.17g).
 *   host cycles DIR ID GUID N
 *       N times instantiate, set up, initialize, step 10 times, serialize and restore
 *       the state, terminate, free (valgrind: no leak, no invalid access).
 *   host bench-contact DIR ID GUID NSTEPS
 *       ns per step of the contact FMU: 2x fmi2SetReal (u_x, u_y), fmi2DoStep,
 *       2x fmi2GetReal (f_x, f_y) on an ellipse.
 *   host bench-init DIR ID GUID N
 *       us per fmi2Instantiate + fmi2SetupExperiment + initialization + fmi2FreeInstance.
 *   host bench-pair CDIR CID CGUID ODIR OID OGUID NSTEPS
 *       us per coupled Jacobi step of the pair.
 *   host drive DIR ID GUID NSTEPS IN_VRS OUT_VRS
 *       any of the FMUs alone, default parameters, steps of 1/520 s: the inputs IN_VRS
 *       (comma-separated value references) are 0.3 cos(2 pi 1.3 t + k) for the k-th;
 *       prints one line per step: t and the outputs OUT_VRS (%.17g).
 *
 * The same source builds for Windows (LoadLibrary for dlopen, binaries/win64/ID.dll;
 * python -m ziglang cc -target x86_64-windows-gnu ... and Wine: docs/native.md).
 *
 * A pythonfmu FMU needs its interpreter: pass --preload LIBPYTHON first (dlopen
 * with RTLD_GLOBAL before the FMU) and set PYTHONHOME / PYTHONPATH.
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "fmi2Functions.h"

#ifdef _WIN32
#include <windows.h>
#define PLATFORM "win64"
#define SUFFIX ".dll"
#define RTLD_NOW 0
#define RTLD_LOCAL 0
#define RTLD_GLOBAL 0
static void *dlopen(const char *path, int flags) { (void)flags; return (void *)LoadLibraryA(path); }
static void *dlsym(void *lib, const char *name) { return (void *)GetProcAddress((HMODULE)lib, name); }
static int dlclose(void *lib) { return !FreeLibrary((HMODULE)lib); }
static const char *dlerror(void) { return "LoadLibrary failed"; }
#else
#include <dlfcn.h>
#define PLATFORM "linux64"
#define SUFFIX ".so"
#endif

typedef struct {
    void *lib;
    fmi2Component c;
    fmi2InstantiateTYPE *instantiate;
    fmi2FreeInstanceTYPE *freeInstance;
    fmi2SetupExperimentTYPE *setupExperiment;
    fmi2EnterInitializationModeTYPE *enterInit;
    fmi2ExitInitializationModeTYPE *exitInit;
    fmi2TerminateTYPE *terminate;
    fmi2SetRealTYPE *setReal;
    fmi2GetRealTYPE *getReal;
    fmi2SetIntegerTYPE *setInteger;
    fmi2DoStepTYPE *doStep;
    fmi2GetFMUstateTYPE *getState;
    fmi2SetFMUstateTYPE *setState;
    fmi2FreeFMUstateTYPE *freeState;
    fmi2SerializedFMUstateSizeTYPE *stateSize;
    fmi2SerializeFMUstateTYPE *serialize;
    fmi2DeSerializeFMUstateTYPE *deserialize;
    char uri[4096];
    char guid[128];
} FMU;

static int errors = 0;

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...) {
    (void)env;
    if (status >= fmi2Warning) {
        errors++;
        fprintf(stderr, "[%s] %s (status %d): %s\n", name, category, (int)status, message);
    }
}

static fmi2CallbackFunctions CALLBACKS = {logger, calloc, free, NULL, NULL};

static void die(const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    vfprintf(stderr, fmt, ap);
    va_end(ap);
    fputc('\n', stderr);
    exit(2);
}

static void *sym(void *lib, const char *name) {
    void *p = dlsym(lib, name);
    if (p == NULL) die("missing symbol %s", name);
    return p;
}

static void load(FMU *f, const char *dir, const char *id, const char *guid) {
    char path[4096];
    snprintf(path, sizeof path, "%s/binaries/" PLATFORM "/%s" SUFFIX, dir, id);
    f->lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (f->lib == NULL) die("dlopen %s: %s", path, dlerror());
    f->instantiate = (fmi2InstantiateTYPE *)sym(f->lib, "fmi2Instantiate");
    f->freeInstance = (fmi2FreeInstanceTYPE *)sym(f->lib, "fmi2FreeInstance");
    f->setupExperiment = (fmi2SetupExperimentTYPE *)sym(f->lib, "fmi2SetupExperiment");
    f->enterInit = (fmi2EnterInitializationModeTYPE *)sym(f->lib, "fmi2EnterInitializationMode");
    f->exitInit = (fmi2ExitInitializationModeTYPE *)sym(f->lib, "fmi2ExitInitializationMode");
    f->terminate = (fmi2TerminateTYPE *)sym(f->lib, "fmi2Terminate");
    f->setReal = (fmi2SetRealTYPE *)sym(f->lib, "fmi2SetReal");
    f->getReal = (fmi2GetRealTYPE *)sym(f->lib, "fmi2GetReal");
    f->setInteger = (fmi2SetIntegerTYPE *)sym(f->lib, "fmi2SetInteger");
    f->doStep = (fmi2DoStepTYPE *)sym(f->lib, "fmi2DoStep");
    f->getState = (fmi2GetFMUstateTYPE *)sym(f->lib, "fmi2GetFMUstate");
    f->setState = (fmi2SetFMUstateTYPE *)sym(f->lib, "fmi2SetFMUstate");
    f->freeState = (fmi2FreeFMUstateTYPE *)sym(f->lib, "fmi2FreeFMUstate");
    f->stateSize = (fmi2SerializedFMUstateSizeTYPE *)sym(f->lib, "fmi2SerializedFMUstateSize");
    f->serialize = (fmi2SerializeFMUstateTYPE *)sym(f->lib, "fmi2SerializeFMUstate");
    f->deserialize = (fmi2DeSerializeFMUstateTYPE *)sym(f->lib, "fmi2DeSerializeFMUstate");
    snprintf(f->uri, sizeof f->uri, "file://%s/resources", dir);
    snprintf(f->guid, sizeof f->guid, "%s", guid);
}

#define CHECK(call) do { fmi2Status s_ = (call); if (s_ != fmi2OK) die("%s failed: status %d", #call, (int)s_); } while (0)

static void instantiate(FMU *f, const char *name) {
    f->c = f->instantiate(name, fmi2CoSimulation, f->guid, f->uri, &CALLBACKS, fmi2False, fmi2False);
    if (f->c == NULL) die("fmi2Instantiate(%s) returned NULL", name);
}

static double now(void) {
#ifdef _WIN32
    LARGE_INTEGER count, rate;
    QueryPerformanceCounter(&count);
    QueryPerformanceFrequency(&rate);
    return (double)count.QuadPart / (double)rate.QuadPart;
#else
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
#endif
}

/* value references of the frictionfmu FMUs (checked by the tests against modelDescription.xml) */
enum { C_UX = 0, C_UY = 1, C_FX = 2, C_FY = 3, C_E = 5, C_KXX = 8, C_KXY = 9, C_KYY = 10, C_MU = 11, C_N = 12 };
enum { O_FX = 0, O_FY = 1, O_X = 2, O_Y = 3, O_VX = 4, O_VY = 5, O_FREQ = 20, O_HOLD = 25 };

static void init_pair(FMU *con, FMU *osc, double n, double freq, double *motion, double *fb) {
    const fmi2ValueReference cvr[] = {C_KXX, C_KXY, C_KYY, C_MU, C_N};
    const double cval[] = {20.0, 0.0, 20.0, 0.5, n};
    const fmi2ValueReference ofreq = O_FREQ, ohold = O_HOLD;
    const fmi2ValueReference mvr[] = {O_X, O_Y, O_VX, O_VY}, uvr[] = {C_UX, C_UY}, fvr[] = {C_FX, C_FY, C_E};
    const fmi2Integer hold = 1;
    CHECK(osc->setupExperiment(osc->c, fmi2False, 0.0, 0.0, fmi2False, 0.0));
    CHECK(con->setupExperiment(con->c, fmi2False, 0.0, 0.0, fmi2False, 0.0));
    CHECK(osc->enterInit(osc->c));
    CHECK(con->enterInit(con->c));
    CHECK(osc->setReal(osc->c, &ofreq, 1, &freq));     /* the other oscillator defaults are Table 1 */
    CHECK(osc->setInteger(osc->c, &ohold, 1, &hold));
    CHECK(con->setReal(con->c, cvr, 5, cval));
    CHECK(osc->exitInit(osc->c));
    CHECK(osc->getReal(osc->c, mvr, 4, motion));
    CHECK(con->setReal(con->c, uvr, 2, motion));
    CHECK(con->exitInit(con->c));
    CHECK(con->getReal(con->c, fvr, 3, fb));
}

/* one Jacobi step from t: the oscillator gets the force fin of the previous point */
static void jacobi_step(FMU *con, FMU *osc, double t, double h, double *fin, double *motion, double *fb) {
    const fmi2ValueReference mvr[] = {O_X, O_Y, O_VX, O_VY}, uvr[] = {C_UX, C_UY}, fvr[] = {C_FX, C_FY, C_E};
    const fmi2ValueReference ovr[] = {O_FX, O_FY};
    double f[3];
    CHECK(osc->setReal(osc->c, ovr, 2, fin));
    CHECK(osc->doStep(osc->c, t, h, fmi2True));
    CHECK(con->doStep(con->c, t, h, fmi2True));
    CHECK(con->getReal(con->c, fvr, 3, f));
    fin[0] = f[0];
    fin[1] = f[1];
    CHECK(osc->getReal(osc->c, mvr, 4, motion));
    CHECK(con->setReal(con->c, uvr, 2, motion));
    CHECK(con->getReal(con->c, fvr, 3, fb));
}

static int cmd_cosim(char **a) {
    FMU con, osc;
    double n = atof(a[6]), freq = atof(a[7]), motion[4], fb[3], fin[2], h;
    long nper = atol(a[8]), periods = atol(a[9]), step, total;
    load(&con, a[0], a[1], a[2]);
    load(&osc, a[3], a[4], a[5]);
    instantiate(&osc, "oscillator");
    instantiate(&con, "contact");
    h = 1.0 / (freq * (double)nper);
    total = nper * periods;
    init_pair(&con, &osc, n, freq, motion, fb);
    fin[0] = fb[0];
    fin[1] = fb[1];
    for (step = 0; step < total; step++) {
        double t = (double)step * h;
        if (step >= total - nper)
            printf("%.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g\n", t, motion[0], motion[1], motion[2],
                   motion[3], -fb[0], -fb[1], fb[2]);
        jacobi_step(&con, &osc, t, h, fin, motion, fb);
    }
    CHECK(con.terminate(con.c));
    CHECK(osc.terminate(osc.c));
    con.freeInstance(con.c);
    osc.freeInstance(osc.c);
    dlclose(con.lib);
    dlclose(osc.lib);
    return errors ? 1 : 0;
}

static int cmd_cycles(char **a) {
    FMU f;
    long i, k, n = atol(a[3]);
    const fmi2ValueReference in[] = {0, 1}, out[] = {2, 3};
    double u[2], y[2];
    load(&f, a[0], a[1], a[2]);
    for (i = 0; i < n; i++) {
        fmi2FMUstate s = NULL, s2 = NULL;
        size_t size;
        fmi2Byte *bytes;
        instantiate(&f, "cycle");
        CHECK(f.setupExperiment(f.c, fmi2False, 0.0, 0.0, fmi2False, 0.0));
        CHECK(f.enterInit(f.c));
        CHECK(f.exitInit(f.c));
        for (k = 0; k < 10; k++) {
            u[0] = 0.1 * sin(0.3 * (double)k);
            u[1] = 0.05 * cos(0.3 * (double)k);
            CHECK(f.setReal(f.c, in, 2, u));
            CHECK(f.doStep(f.c, 0.01 * (double)k, 0.01, fmi2True));
            CHECK(f.getReal(f.c, out, 2, y));
        }
        CHECK(f.getState(f.c, &s));
        CHECK(f.stateSize(f.c, s, &size));
        bytes = (fmi2Byte *)malloc(size);
        CHECK(f.serialize(f.c, s, bytes, size));
        CHECK(f.deserialize(f.c, bytes, size, &s2));
        CHECK(f.setState(f.c, s2));
        free(bytes);
        CHECK(f.freeState(f.c, &s));
        CHECK(f.freeState(f.c, &s2));
        CHECK(f.terminate(f.c));
        f.freeInstance(f.c);
    }
    dlclose(f.lib);
    printf("%ld cycles\n", n);
    return errors ? 1 : 0;
}

static int cmd_bench_contact(char **a) {
    FMU f;
    long i, n = atol(a[3]);
    const fmi2ValueReference vux = C_UX, vuy = C_UY, vfx = C_FX, vfy = C_FY;
    double h = 1.0 / 520.0, ux, uy, fx = 0.0, fy = 0.0, acc = 0.0, t0, t1, *path;
    load(&f, a[0], a[1], a[2]);
    instantiate(&f, "bench");
    CHECK(f.setupExperiment(f.c, fmi2False, 0.0, 0.0, fmi2False, 0.0));
    CHECK(f.enterInit(f.c));
    CHECK(f.exitInit(f.c));
    path = (double *)malloc(2 * (size_t)n * sizeof(double));
    for (i = 0; i < n; i++) {   /* stick-slip ellipse, 400 samples per cycle */
        path[2 * i] = 0.3 * cos(6.283185307179586 * (double)i / 400.0);
        path[2 * i + 1] = 0.1 * sin(6.283185307179586 * (double)i / 400.0);
    }
    t0 = now();
    for (i = 0; i < n; i++) {
        ux = path[2 * i];
        uy = path[2 * i + 1];
        f.setReal(f.c, &vux, 1, &ux);
        f.setReal(f.c, &vuy, 1, &uy);
        f.doStep(f.c, (double)i * h, h, fmi2True);
        f.getReal(f.c, &vfx, 1, &fx);
        f.getReal(f.c, &vfy, 1, &fy);
        acc += fx + fy;
    }
    t1 = now();
    printf("%.6g ns/step (checksum %.17g)\n", 1e9 * (t1 - t0) / (double)n, acc);
    free(path);
    CHECK(f.terminate(f.c));
    f.freeInstance(f.c);
    return errors ? 1 : 0;
}

static int cmd_bench_init(char **a) {
    FMU f;
    long i, n = atol(a[3]);
    double t0, t1;
    load(&f, a[0], a[1], a[2]);
    t0 = now();
    for (i = 0; i < n; i++) {
        instantiate(&f, "bench");
        CHECK(f.setupExperiment(f.c, fmi2False, 0.0, 0.0, fmi2False, 0.0));
        CHECK(f.enterInit(f.c));
        CHECK(f.exitInit(f.c));
        f.freeInstance(f.c);
    }
    t1 = now();
    printf("%.6g us/instantiate+initialize+free\n", 1e6 * (t1 - t0) / (double)n);
    return errors ? 1 : 0;
}

static int cmd_bench_pair(char **a) {
    FMU con, osc;
    double motion[4], fb[3], fin[2], h = 1.0 / (1.3 * 400.0), t0, t1;
    long step, n = atol(a[6]);
    load(&con, a[0], a[1], a[2]);
    load(&osc, a[3], a[4], a[5]);
    instantiate(&osc, "oscillator");
    instantiate(&con, "contact");
    init_pair(&con, &osc, 5.0, 1.3, motion, fb);
    fin[0] = fb[0];
    fin[1] = fb[1];
    t0 = now();
    for (step = 0; step < n; step++) jacobi_step(&con, &osc, (double)step * h, h, fin, motion, fb);
    t1 = now();
    printf("%.6g us/coupled step (x = %.17g)\n", 1e6 * (t1 - t0) / (double)n, motion[0]);
    con.freeInstance(con.c);
    osc.freeInstance(osc.c);
    return errors ? 1 : 0;
}

/* comma-separated value references into vr (at most max); returns how many */
static size_t vr_list(const char *text, fmi2ValueReference *vr, size_t max) {
    size_t n = 0;
    char *end;
    while (*text != '\0') {
        if (n == max) die("more than %u value references in %s", (unsigned)max, text);
        vr[n++] = (fmi2ValueReference)strtoul(text, &end, 10);
        if (end == text || (*end != ',' && *end != '\0')) die("bad value reference list: %s", text);
        text = *end == ',' ? end + 1 : end;
    }
    return n;
}

static int cmd_drive(char **a) {
    FMU f;
    fmi2ValueReference in[16], out[16];
    double u[16], y[16], h = 1.0 / 520.0;
    long i, n = atol(a[3]);
    size_t k, nin = vr_list(a[4], in, 16), nout = vr_list(a[5], out, 16);
    load(&f, a[0], a[1], a[2]);
    instantiate(&f, "drive");
    CHECK(f.setupExperiment(f.c, fmi2False, 0.0, 0.0, fmi2False, 0.0));
    CHECK(f.enterInit(f.c));
    CHECK(f.exitInit(f.c));
    for (i = 0; i < n; i++) {
        double t = (double)i * h;
        for (k = 0; k < nin; k++) u[k] = 0.3 * cos(6.283185307179586 * 1.3 * t + (double)k);
        CHECK(f.setReal(f.c, in, nin, u));
        CHECK(f.doStep(f.c, t, h, fmi2True));
        CHECK(f.getReal(f.c, out, nout, y));
        printf("%.17g", t + h);
        for (k = 0; k < nout; k++) printf(" %.17g", y[k]);
        printf("\n");
    }
    CHECK(f.terminate(f.c));
    f.freeInstance(f.c);
    dlclose(f.lib);
    return errors ? 1 : 0;
}

int main(int argc, char **argv) {
    int first = 1;
    if (argc > 3 && strcmp(argv[1], "--preload") == 0) {
        if (dlopen(argv[2], RTLD_NOW | RTLD_GLOBAL) == NULL) die("dlopen %s: %s", argv[2], dlerror());
        first = 3;
    }
    if (argc - first >= 11 && strcmp(argv[first], "cosim") == 0) return cmd_cosim(argv + first + 1);
    if (argc - first >= 5 && strcmp(argv[first], "cycles") == 0) return cmd_cycles(argv + first + 1);
    if (argc - first >= 5 && strcmp(argv[first], "bench-contact") == 0) return cmd_bench_contact(argv + first + 1);
    if (argc - first >= 5 && strcmp(argv[first], "bench-init") == 0) return cmd_bench_init(argv + first + 1);
    if (argc - first >= 8 && strcmp(argv[first], "bench-pair") == 0) return cmd_bench_pair(argv + first + 1);
    if (argc - first >= 7 && strcmp(argv[first], "drive") == 0) return cmd_drive(argv + first + 1);
    fprintf(stderr, "usage: host [--preload LIBPYTHON] cosim|cycles|bench-contact|bench-init|bench-pair|drive ...\n");
    return 2;
}
