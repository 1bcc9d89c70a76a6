/*
 * fmi_host.c - a minimal, standalone FMI 2.0 Co-Simulation host for memory
 * and thread checks of the packaged FMUs (issue "Hardening the FMI
 * boundary", item "Memory and threads").
 *
 * It carries its own FMI 2.0 typedefs (no official headers), dlopen()s the
 * FMU's shared library and resolves every fmi2* function it calls with
 * dlsym, failing clearly if one is missing. Value references and GUIDs come
 * from modelDescription.xml, read by the caller (tests/test_memory.py,
 * scripts/memcheck.sh); nothing model-specific is hard-coded here.
 *
 * Usage: fmi_host [--local|--global] <command> ...
 *   --local (default) / --global: dlopen with RTLD_LOCAL / RTLD_GLOBAL.
 *
 *   cycles <so> <guid> <n> <out_vrs> [<in_vr>=<value>,...]
 *       n times: Instantiate, SetupExperiment, Enter/ExitInitializationMode,
 *       10 DoStep of 0.01 s (inputs set before each), GetReal(out_vrs);
 *       GetFMUstate, SerializedFMUstateSize, SerializeFMUstate,
 *       DeSerializeFMUstate, one more step, SetFMUstate (outputs must be
 *       restored bit for bit and the repeated step must reproduce itself),
 *       FreeFMUstate x2; a deliberately wrong DoStep (currentCommunicationPoint
 *       1 s ahead; fmi2Error and exactly one error message expected), Reset,
 *       the same run again (outputs must equal the first run bit for bit),
 *       Terminate, FreeInstance.
 *   threads <so> <guid> <nthreads> <nsteps> <out_vrs> <in_vr> <v1,...,vN>
 *       nthreads instances, instance i with input in_vr = v_i, run
 *       concurrently in pthreads (released together by a barrier), then the
 *       same runs one after another; every output after every step must be
 *       bit-identical (memcmp of the doubles).
 *   pair <plant_so> <plant_guid> <ctrl_so> <ctrl_guid> <nsteps> \
 *        <plant_vrs F_P,delta,u,z> <ctrl_vrs u,z,F_P,delta>
 *       loads both libraries into this process, checks that each handle
 *       resolves its own fmi2* functions (distinct pointers, dladdr naming the
 *       right file), reports what the process-wide scope (RTLD_DEFAULT)
 *       resolves, and runs the closed loop controller -> plant (Gauss-Seidel,
 *       controller first, 10 ms, stopTime = nsteps * 0.01), printing the
 *       final depth.
 *
 * Value-reference lists are comma-separated unsigned integers. Output is
 * "key=value" lines on stdout; diagnostics go to stderr. Exit status: 0 all
 * checks passed, 1 a check failed or a call returned an unexpected status,
 * 2 usage or loading error.
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <errno.h>
#include <limits.h>
#include <math.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- minimal FMI 2.0 types (fmi2TypesPlatform.h / fmi2FunctionTypes.h) --- */

typedef void *fmi2Component;
typedef void *fmi2ComponentEnvironment;
typedef void *fmi2FMUstate;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Integer;
typedef int fmi2Boolean;
typedef char fmi2Char;
typedef const fmi2Char *fmi2String;
typedef char fmi2Byte;

#define fmi2True 1
#define fmi2False 0

typedef enum {
    fmi2OK,
    fmi2Warning,
    fmi2Discard,
    fmi2Error,
    fmi2Fatal,
    fmi2Pending
} fmi2Status;

typedef enum { fmi2ModelExchange, fmi2CoSimulation } fmi2Type;

typedef void (*fmi2CallbackLogger)(fmi2ComponentEnvironment, fmi2String instanceName,
                                   fmi2Status, fmi2String category, fmi2String message, ...);
typedef void *(*fmi2CallbackAllocateMemory)(size_t nobj, size_t size);
typedef void (*fmi2CallbackFreeMemory)(void *obj);
typedef void (*fmi2StepFinished)(fmi2ComponentEnvironment, fmi2Status);

typedef struct {
    fmi2CallbackLogger logger;
    fmi2CallbackAllocateMemory allocateMemory;
    fmi2CallbackFreeMemory freeMemory;
    fmi2StepFinished stepFinished;
    fmi2ComponentEnvironment componentEnvironment;
} fmi2CallbackFunctions;

typedef const char *(*fmi2GetVersionTYPE)(void);
typedef const char *(*fmi2GetTypesPlatformTYPE)(void);
typedef fmi2Component (*fmi2InstantiateTYPE)(fmi2String, fmi2Type, fmi2String, fmi2String,
                                             const fmi2CallbackFunctions *, fmi2Boolean,
                                             fmi2Boolean);
typedef void (*fmi2FreeInstanceTYPE)(fmi2Component);
typedef fmi2Status (*fmi2SetupExperimentTYPE)(fmi2Component, fmi2Boolean, fmi2Real, fmi2Real,
                                              fmi2Boolean, fmi2Real);
typedef fmi2Status (*fmi2ComponentOnlyTYPE)(fmi2Component); /* Enter/Exit, Terminate, Reset */
typedef fmi2Status (*fmi2GetRealTYPE)(fmi2Component, const fmi2ValueReference[], size_t,
                                      fmi2Real[]);
typedef fmi2Status (*fmi2SetRealTYPE)(fmi2Component, const fmi2ValueReference[], size_t,
                                      const fmi2Real[]);
typedef fmi2Status (*fmi2DoStepTYPE)(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean);
typedef fmi2Status (*fmi2GetFMUstateTYPE)(fmi2Component, fmi2FMUstate *);
typedef fmi2Status (*fmi2SetFMUstateTYPE)(fmi2Component, fmi2FMUstate);
typedef fmi2Status (*fmi2FreeFMUstateTYPE)(fmi2Component, fmi2FMUstate *);
typedef fmi2Status (*fmi2SerializedFMUstateSizeTYPE)(fmi2Component, fmi2FMUstate, size_t *);
typedef fmi2Status (*fmi2SerializeFMUstateTYPE)(fmi2Component, fmi2FMUstate, fmi2Byte[],
                                                size_t);
typedef fmi2Status (*fmi2DeSerializeFMUstateTYPE)(fmi2Component, const fmi2Byte[], size_t,
                                                  fmi2FMUstate *);

/* ---- the loaded library ------------------------------------------------- */

typedef struct {
    const char *path;
    char *resource_uri; /* file://<unzipdir>/resources, or NULL */
    void *handle;
    fmi2GetVersionTYPE GetVersion;
    fmi2GetTypesPlatformTYPE GetTypesPlatform;
    fmi2InstantiateTYPE Instantiate;
    fmi2FreeInstanceTYPE FreeInstance;
    fmi2SetupExperimentTYPE SetupExperiment;
    fmi2ComponentOnlyTYPE EnterInitializationMode;
    fmi2ComponentOnlyTYPE ExitInitializationMode;
    fmi2ComponentOnlyTYPE Terminate;
    fmi2ComponentOnlyTYPE Reset;
    fmi2GetRealTYPE GetReal;
    fmi2SetRealTYPE SetReal;
    fmi2DoStepTYPE DoStep;
    fmi2GetFMUstateTYPE GetFMUstate;
    fmi2SetFMUstateTYPE SetFMUstate;
    fmi2FreeFMUstateTYPE FreeFMUstate;
    fmi2SerializedFMUstateSizeTYPE SerializedFMUstateSize;
    fmi2SerializeFMUstateTYPE SerializeFMUstate;
    fmi2DeSerializeFMUstateTYPE DeSerializeFMUstate;
    /* every pointer dlsym returned, in resolution order (for `pair`) */
    void *resolved[24];
    const char *resolved_names[24];
    size_t n_resolved;
} Fmu;

static int g_dlopen_scope = RTLD_LOCAL;

static const char *status_name(fmi2Status s)
{
    static const char *names[] = {"fmi2OK", "fmi2Warning", "fmi2Discard",
                                  "fmi2Error", "fmi2Fatal", "fmi2Pending"};
    return (unsigned)s < 6 ? names[s] : "fmi2Status(?)";
}

static void *resolve(Fmu *f, const char *name)
{
    dlerror();
    void *p = dlsym(f->handle, name);
    if (p == NULL) {
        const char *err = dlerror();
        fprintf(stderr, "fmi_host: %s: function %s not found: %s\n", f->path, name,
                err ? err : "(NULL symbol)");
        exit(2);
    }
    if (f->n_resolved < sizeof f->resolved / sizeof f->resolved[0]) {
        f->resolved_names[f->n_resolved] = name;
        f->resolved[f->n_resolved++] = p;
    }
    return p;
}

/* file://<dir>/resources for <dir>/binaries/<platform>/<id>.so */
static char *resource_uri_for(const char *so_path)
{
    char real[PATH_MAX];
    if (realpath(so_path, real) == NULL)
        return NULL;
    for (int i = 0; i < 3; i++) {
        char *slash = strrchr(real, '/');
        if (slash == NULL || slash == real)
            return NULL;
        *slash = '\0';
    }
    size_t n = strlen(real) + sizeof("file:///resources");
    char *uri = malloc(n);
    if (uri != NULL)
        snprintf(uri, n, "file://%s/resources", real);
    return uri;
}

#define RESOLVE(f, field, name) (*(void **)&(f)->field = resolve((f), (name)))

static void load_fmu(Fmu *f, const char *path)
{
    memset(f, 0, sizeof *f);
    f->path = path;
    f->handle = dlopen(path, RTLD_NOW | g_dlopen_scope);
    if (f->handle == NULL) {
        fprintf(stderr, "fmi_host: dlopen(%s) failed: %s\n", path, dlerror());
        exit(2);
    }
    RESOLVE(f, GetVersion, "fmi2GetVersion");
    RESOLVE(f, GetTypesPlatform, "fmi2GetTypesPlatform");
    RESOLVE(f, Instantiate, "fmi2Instantiate");
    RESOLVE(f, FreeInstance, "fmi2FreeInstance");
    RESOLVE(f, SetupExperiment, "fmi2SetupExperiment");
    RESOLVE(f, EnterInitializationMode, "fmi2EnterInitializationMode");
    RESOLVE(f, ExitInitializationMode, "fmi2ExitInitializationMode");
    RESOLVE(f, Terminate, "fmi2Terminate");
    RESOLVE(f, Reset, "fmi2Reset");
    RESOLVE(f, GetReal, "fmi2GetReal");
    RESOLVE(f, SetReal, "fmi2SetReal");
    RESOLVE(f, DoStep, "fmi2DoStep");
    RESOLVE(f, GetFMUstate, "fmi2GetFMUstate");
    RESOLVE(f, SetFMUstate, "fmi2SetFMUstate");
    RESOLVE(f, FreeFMUstate, "fmi2FreeFMUstate");
    RESOLVE(f, SerializedFMUstateSize, "fmi2SerializedFMUstateSize");
    RESOLVE(f, SerializeFMUstate, "fmi2SerializeFMUstate");
    RESOLVE(f, DeSerializeFMUstate, "fmi2DeSerializeFMUstate");
    if (strcmp(f->GetVersion(), "2.0") != 0) {
        fprintf(stderr, "fmi_host: %s: fmi2GetVersion() = '%s', expected '2.0'\n", path,
                f->GetVersion());
        exit(2);
    }
    if (strcmp(f->GetTypesPlatform(), "default") != 0) {
        fprintf(stderr, "fmi_host: %s: fmi2GetTypesPlatform() = '%s', expected 'default'\n",
                path, f->GetTypesPlatform());
        exit(2);
    }
    f->resource_uri = resource_uri_for(path);
}

static void unload_fmu(Fmu *f)
{
    if (dlclose(f->handle) != 0) {
        fprintf(stderr, "fmi_host: dlclose(%s) failed: %s\n", f->path, dlerror());
        exit(1);
    }
    free(f->resource_uri);
    f->handle = NULL;
}

/* ---- callbacks ---------------------------------------------------------- */

/* One per instance (componentEnvironment), so the logger needs no locks. */
typedef struct {
    const char *label;
    long messages;
    long warnings;
    long errors; /* status >= fmi2Error */
    int expect_error;
    char last[1024];
} Env;

static atomic_long g_messages;
static atomic_long g_host_allocations;
static atomic_long g_host_frees;

static void logger(fmi2ComponentEnvironment env, fmi2String instance_name, fmi2Status status,
                   fmi2String category, fmi2String message, ...)
{
    char text[4096];
    va_list ap;
    va_start(ap, message);
    vsnprintf(text, sizeof text, message ? message : "(NULL message)", ap);
    va_end(ap);
    Env *e = env;
    if (e == NULL) {
        fprintf(stderr, "fmi_host: logger called with componentEnvironment NULL: [%s] %s: %s\n",
                status_name(status), instance_name ? instance_name : "(NULL)", text);
        return;
    }
    e->messages++;
    atomic_fetch_add(&g_messages, 1);
    if (status == fmi2Warning)
        e->warnings++;
    if (status >= fmi2Error)
        e->errors++;
    int len = snprintf(e->last, sizeof e->last, "[%s] %s (%s): %s", status_name(status),
                       instance_name ? instance_name : "(NULL)", category ? category : "(NULL)",
                       text);
    if (len >= (int)sizeof e->last) /* truncated: mark it */
        memcpy(e->last + sizeof e->last - 4, "...", 4);
    if (status != fmi2OK && !(e->expect_error && status == fmi2Error))
        fprintf(stderr, "fmi_host: %s: %s\n", e->label, e->last);
}

static void *host_calloc(size_t nobj, size_t size)
{
    atomic_fetch_add(&g_host_allocations, 1);
    return calloc(nobj, size);
}

static void host_free(void *p)
{
    if (p != NULL)
        atomic_fetch_add(&g_host_frees, 1);
    free(p);
}

static fmi2CallbackFunctions callbacks_for(Env *env)
{
    fmi2CallbackFunctions cb = {logger, host_calloc, host_free, NULL, env};
    return cb;
}

/* ---- helpers ------------------------------------------------------------ */

__attribute__((noreturn)) static void fail(const char *what, const char *context, fmi2Status got, const Env *env)
{
    fprintf(stderr, "fmi_host: FAILED %s (%s): %s; last message: %s\n", what, context,
            status_name(got), env && env->last[0] ? env->last : "(none)");
    exit(1);
}

#define CHECK_OK(call, context, env)                                                          \
    do {                                                                                      \
        fmi2Status st_ = (call);                                                              \
        if (st_ != fmi2OK)                                                                    \
            fail(#call, (context), st_, (env));                                               \
    } while (0)

__attribute__((noreturn, format(printf, 1, 2))) static void die(const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    fputs("fmi_host: FAILED ", stderr);
    vfprintf(stderr, fmt, ap);
    fputc('\n', stderr);
    va_end(ap);
    exit(1);
}

__attribute__((noreturn)) static void usage(void)
{
    fputs("usage: fmi_host [--local|--global] cycles <so> <guid> <n> <out_vrs> "
          "[<in_vr>=<value>,...]\n"
          "       fmi_host [--local|--global] threads <so> <guid> <nthreads> <nsteps> "
          "<out_vrs> <in_vr> <v1,...,vN>\n"
          "       fmi_host [--local|--global] pair <plant_so> <plant_guid> <ctrl_so> "
          "<ctrl_guid> <nsteps> <plant F_P,delta,u,z> <ctrl u,z,F_P,delta>\n",
          stderr);
    exit(2);
}

static long parse_long(const char *s, long min, const char *what)
{
    char *end;
    errno = 0;
    long v = strtol(s, &end, 10);
    if (errno || *s == '\0' || *end != '\0' || v < min) {
        fprintf(stderr, "fmi_host: %s = '%s' is not an integer >= %ld\n", what, s, min);
        exit(2);
    }
    return v;
}

static double parse_double(const char *s, const char *what)
{
    char *end;
    errno = 0;
    double v = strtod(s, &end);
    if (errno || *s == '\0' || *end != '\0') {
        fprintf(stderr, "fmi_host: %s = '%s' is not a number\n", what, s);
        exit(2);
    }
    return v;
}

/* Split a comma-separated list: returns the count; *tokens (and the
 * *copy the tokens point into) are malloc'ed. */
static size_t split_list(const char *s, char ***tokens, char **copy)
{
    size_t cap = 1;
    for (const char *p = s; *p; p++)
        cap += *p == ',';
    char **toks = calloc(cap, sizeof *toks);
    *copy = strdup(s);
    if (toks == NULL || *copy == NULL)
        die("out of memory");
    size_t n = 0;
    for (char *tok = strtok(*copy, ","); tok; tok = strtok(NULL, ","))
        toks[n++] = tok;
    *tokens = toks;
    return n;
}

/* Comma-separated value references; returns the count, *out malloc'ed. */
static size_t parse_vrs(const char *s, fmi2ValueReference **out, const char *what)
{
    char **toks, *copy;
    size_t n = split_list(s, &toks, &copy);
    if (n == 0) {
        fprintf(stderr, "fmi_host: %s is empty\n", what);
        exit(2);
    }
    fmi2ValueReference *vrs = calloc(n, sizeof *vrs);
    if (vrs == NULL)
        die("out of memory");
    for (size_t k = 0; k < n; k++)
        vrs[k] = (fmi2ValueReference)parse_long(toks[k], 0, what);
    free(toks);
    free(copy);
    *out = vrs;
    return n;
}

/* Comma-separated doubles; returns the count, *out malloc'ed. */
static size_t parse_doubles(const char *s, double **out, const char *what)
{
    char **toks, *copy;
    size_t n = split_list(s, &toks, &copy);
    double *v = calloc(n ? n : 1, sizeof *v);
    if (v == NULL)
        die("out of memory");
    for (size_t k = 0; k < n; k++)
        v[k] = parse_double(toks[k], what);
    free(toks);
    free(copy);
    *out = v;
    return n;
}

/* "vr=value,vr=value" */
static size_t parse_assignments(const char *s, fmi2ValueReference **vrs_out, double **vals_out)
{
    size_t cap = 1;
    for (const char *p = s; *p; p++)
        cap += *p == ',';
    fmi2ValueReference *vrs = calloc(cap, sizeof *vrs);
    double *vals = calloc(cap, sizeof *vals);
    char *copy = strdup(s);
    if (vrs == NULL || vals == NULL || copy == NULL)
        die("out of memory");
    size_t n = 0;
    for (char *tok = strtok(copy, ","); tok; tok = strtok(NULL, ",")) {
        char *eq = strchr(tok, '=');
        if (eq == NULL) {
            fprintf(stderr, "fmi_host: input '%s' is not <vr>=<value>\n", tok);
            exit(2);
        }
        *eq = '\0';
        vrs[n] = (fmi2ValueReference)parse_long(tok, 0, "input value reference");
        vals[n] = parse_double(eq + 1, "input value");
        n++;
    }
    free(copy);
    *vrs_out = vrs;
    *vals_out = vals;
    return n;
}

static const double H = 0.01;

/* Bitwise comparison of n doubles; reports the first difference. */
static int same_bits(const double *a, const double *b, size_t n, const char *what,
                     const fmi2ValueReference *vrs)
{
    if (memcmp(a, b, n * sizeof *a) == 0)
        return 1;
    for (size_t i = 0; i < n; i++)
        if (memcmp(&a[i], &b[i], sizeof *a) != 0) {
            fprintf(stderr, "fmi_host: %s: output %zu (vr %u) differs: %a vs %a\n", what, i,
                    vrs ? vrs[i] : 0u, a[i], b[i]);
            break;
        }
    return 0;
}

/* ---- cycles ------------------------------------------------------------- */

typedef struct {
    const Fmu *f;
    const char *guid;
    const fmi2ValueReference *out_vrs;
    size_t n_out;
    const fmi2ValueReference *in_vrs;
    const double *in_vals;
    size_t n_in;
} CycleSpec;

/* SetupExperiment .. ExitInitializationMode, n steps from t = 0 with the
 * inputs set before each step; outputs into out. */
static void run_from_start(const CycleSpec *s, fmi2Component c, Env *env, int nsteps,
                           double *out, const char *ctx)
{
    const Fmu *f = s->f;
    CHECK_OK(f->SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0), ctx, env);
    if (s->n_in)
        CHECK_OK(f->SetReal(c, s->in_vrs, s->n_in, s->in_vals), ctx, env);
    CHECK_OK(f->EnterInitializationMode(c), ctx, env);
    CHECK_OK(f->ExitInitializationMode(c), ctx, env);
    for (int k = 0; k < nsteps; k++) {
        if (s->n_in)
            CHECK_OK(f->SetReal(c, s->in_vrs, s->n_in, s->in_vals), ctx, env);
        CHECK_OK(f->DoStep(c, k * H, H, fmi2True), ctx, env);
    }
    CHECK_OK(f->GetReal(c, s->out_vrs, s->n_out, out), ctx, env);
    for (size_t i = 0; i < s->n_out; i++)
        if (!isfinite(out[i]))
            die("%s: output vr %u = %g is not finite", ctx, s->out_vrs[i], out[i]);
}

static void one_cycle(const CycleSpec *s, long cycle, double *buf)
{
    enum { STEPS = 10 };
    const Fmu *f = s->f;
    size_t n = s->n_out;
    double *first = buf, *stepped = buf + n, *now = buf + 2 * n;
    char name[64], ctx[96];
    snprintf(name, sizeof name, "cycle#%ld", cycle);
    snprintf(ctx, sizeof ctx, "cycle %ld", cycle);

    Env env = {.label = name};
    fmi2CallbackFunctions cb = callbacks_for(&env);
    fmi2Component c =
        f->Instantiate(name, fmi2CoSimulation, s->guid, f->resource_uri, &cb, fmi2False, fmi2True);
    if (c == NULL)
        die("%s: fmi2Instantiate returned NULL; last message: %s", ctx, env.last);

    run_from_start(s, c, &env, STEPS, first, ctx);
    double t = STEPS * H;

    /* FMU state: get, serialise, de-serialise into a second handle. */
    fmi2FMUstate state = NULL, copy = NULL;
    size_t size = 0;
    CHECK_OK(f->GetFMUstate(c, &state), ctx, &env);
    if (state == NULL)
        die("%s: fmi2GetFMUstate returned fmi2OK and a NULL state", ctx);
    CHECK_OK(f->SerializedFMUstateSize(c, state, &size), ctx, &env);
    if (size == 0)
        die("%s: fmi2SerializedFMUstateSize = 0", ctx);
    fmi2Byte *blob = malloc(size);
    if (blob == NULL)
        die("out of memory");
    CHECK_OK(f->SerializeFMUstate(c, state, blob, size), ctx, &env);
    CHECK_OK(f->DeSerializeFMUstate(c, blob, size, &copy), ctx, &env);
    free(blob);
    if (copy == NULL || copy == state)
        die("%s: fmi2DeSerializeFMUstate gave %p (state %p)", ctx, copy, state);

    /* One step ahead, back to the de-serialised copy, the same step again. */
    if (s->n_in)
        CHECK_OK(f->SetReal(c, s->in_vrs, s->n_in, s->in_vals), ctx, &env);
    CHECK_OK(f->DoStep(c, t, H, fmi2False), ctx, &env);
    CHECK_OK(f->GetReal(c, s->out_vrs, n, stepped), ctx, &env);
    CHECK_OK(f->SetFMUstate(c, copy), ctx, &env);
    CHECK_OK(f->GetReal(c, s->out_vrs, n, now), ctx, &env);
    if (!same_bits(first, now, n, "outputs after fmi2SetFMUstate", s->out_vrs))
        die("%s: fmi2SetFMUstate did not restore the outputs bit for bit", ctx);
    if (s->n_in)
        CHECK_OK(f->SetReal(c, s->in_vrs, s->n_in, s->in_vals), ctx, &env);
    CHECK_OK(f->DoStep(c, t, H, fmi2False), ctx, &env);
    CHECK_OK(f->GetReal(c, s->out_vrs, n, now), ctx, &env);
    if (!same_bits(stepped, now, n, "step repeated after fmi2SetFMUstate", s->out_vrs))
        die("%s: the step repeated from the restored state differs", ctx);
    t += H;
    CHECK_OK(f->FreeFMUstate(c, &state), ctx, &env);
    CHECK_OK(f->FreeFMUstate(c, &copy), ctx, &env);
    if (state != NULL || copy != NULL)
        die("%s: fmi2FreeFMUstate did not set the handle to NULL", ctx);

    /* Error path: a step from the wrong communication point. */
    long errors_before = env.errors;
    env.expect_error = 1;
    fmi2Status st = f->DoStep(c, t + 1.0, H, fmi2True);
    env.expect_error = 0;
    if (st != fmi2Error)
        fail("fmi2DoStep from a wrong currentCommunicationPoint (expected fmi2Error)", ctx, st,
             &env);
    if (env.errors != errors_before + 1)
        die("%s: the refused step logged %ld error messages, expected 1", ctx,
            env.errors - errors_before);
    if (strstr(env.last, "currentCommunicationPoint") == NULL)
        die("%s: the refused step's message does not name currentCommunicationPoint: %s", ctx,
            env.last);
    CHECK_OK(f->Reset(c), ctx, &env);

    /* After Reset: the same run must give the same outputs. */
    run_from_start(s, c, &env, STEPS, now, ctx);
    if (!same_bits(first, now, n, "outputs of the run after fmi2Reset", s->out_vrs))
        die("%s: the run after fmi2Reset differs from the first run", ctx);

    CHECK_OK(f->Terminate(c), ctx, &env);
    f->FreeInstance(c);
    if (env.errors != 1 || env.warnings != 0)
        die("%s: %ld error and %ld warning messages, expected 1 and 0", ctx, env.errors,
            env.warnings);
}

static int cmd_cycles(int argc, char **argv)
{
    if (argc != 4 && argc != 5)
        usage();
    Fmu f;
    load_fmu(&f, argv[0]);
    CycleSpec s = {.f = &f, .guid = argv[1]};
    long n = parse_long(argv[2], 1, "n");
    fmi2ValueReference *out_vrs = NULL, *in_vrs = NULL;
    double *in_vals = NULL;
    s.n_out = parse_vrs(argv[3], &out_vrs, "output value reference");
    s.out_vrs = out_vrs;
    if (argc == 5) {
        s.n_in = parse_assignments(argv[4], &in_vrs, &in_vals);
        s.in_vrs = in_vrs;
        s.in_vals = in_vals;
    }
    double *buf = calloc(3 * s.n_out, sizeof *buf);
    if (buf == NULL)
        die("out of memory");
    for (long k = 0; k < n; k++)
        one_cycle(&s, k, buf);
    printf("cycles=%ld\n", n);
    printf("outputs=%zu\n", s.n_out);
    printf("messages_logged=%ld\n", (long)atomic_load(&g_messages));
    printf("host_allocate_calls=%ld\n", (long)atomic_load(&g_host_allocations));
    printf("host_free_calls=%ld\n", (long)atomic_load(&g_host_frees));
    printf("result=ok\n");
    free(buf);
    free(out_vrs);
    free(in_vrs);
    free(in_vals);
    unload_fmu(&f);
    return 0;
}

/* ---- threads ------------------------------------------------------------ */

typedef struct {
    const Fmu *f;
    const char *guid;
    const fmi2ValueReference *out_vrs;
    size_t n_out;
    fmi2ValueReference in_vr;
    double in_val;
    int nsteps;
    int index;
    const char *mode;
    pthread_barrier_t *barrier; /* NULL when sequential */
    double *trajectory;         /* nsteps x n_out */
} ThreadRun;

static void barrier_wait(pthread_barrier_t *b)
{
    if (b == NULL)
        return;
    int rc = pthread_barrier_wait(b);
    if (rc != 0 && rc != PTHREAD_BARRIER_SERIAL_THREAD)
        die("pthread_barrier_wait: %s", strerror(rc));
}

static void *thread_run(void *arg)
{
    ThreadRun *r = arg;
    const Fmu *f = r->f;
    char name[64], ctx[96];
    snprintf(name, sizeof name, "%s#%d", r->mode, r->index);
    snprintf(ctx, sizeof ctx, "%s run %d", r->mode, r->index);
    Env env = {.label = name};
    fmi2CallbackFunctions cb = callbacks_for(&env);

    barrier_wait(r->barrier); /* instantiate together */
    fmi2Component c =
        f->Instantiate(name, fmi2CoSimulation, r->guid, f->resource_uri, &cb, fmi2False, fmi2False);
    if (c == NULL)
        die("%s: fmi2Instantiate returned NULL; last message: %s", ctx, env.last);
    CHECK_OK(f->SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0), ctx, &env);
    CHECK_OK(f->SetReal(c, &r->in_vr, 1, &r->in_val), ctx, &env);
    CHECK_OK(f->EnterInitializationMode(c), ctx, &env);
    CHECK_OK(f->ExitInitializationMode(c), ctx, &env);
    barrier_wait(r->barrier); /* step together */
    for (int k = 0; k < r->nsteps; k++) {
        CHECK_OK(f->SetReal(c, &r->in_vr, 1, &r->in_val), ctx, &env);
        CHECK_OK(f->DoStep(c, k * H, H, fmi2True), ctx, &env);
        CHECK_OK(f->GetReal(c, r->out_vrs, r->n_out, r->trajectory + (size_t)k * r->n_out), ctx,
                 &env);
    }
    CHECK_OK(f->Terminate(c), ctx, &env);
    f->FreeInstance(c);
    if (env.errors || env.warnings)
        die("%s: %ld error and %ld warning messages", ctx, env.errors, env.warnings);
    return NULL;
}

static int cmd_threads(int argc, char **argv)
{
    if (argc != 7)
        usage();
    Fmu f;
    load_fmu(&f, argv[0]);
    const char *guid = argv[1];
    int nthreads = (int)parse_long(argv[2], 1, "nthreads");
    int nsteps = (int)parse_long(argv[3], 1, "nsteps");
    fmi2ValueReference *out_vrs = NULL;
    size_t n_out = parse_vrs(argv[4], &out_vrs, "output value reference");
    fmi2ValueReference in_vr = (fmi2ValueReference)parse_long(argv[5], 0, "input vr");
    double *values = NULL;
    size_t n_values = parse_doubles(argv[6], &values, "input value");
    if (n_values != (size_t)nthreads) {
        fprintf(stderr, "fmi_host: %zu input values given for %d threads\n", n_values, nthreads);
        exit(2);
    }
    size_t per_run = (size_t)nsteps * n_out;
    double *concurrent = calloc((size_t)nthreads * per_run, sizeof(double));
    double *sequential = calloc((size_t)nthreads * per_run, sizeof(double));
    ThreadRun *runs = calloc((size_t)nthreads, sizeof *runs);
    pthread_t *tids = calloc((size_t)nthreads, sizeof *tids);
    if (!concurrent || !sequential || !runs || !tids)
        die("out of memory");
    pthread_barrier_t barrier;
    int rc = pthread_barrier_init(&barrier, NULL, (unsigned)nthreads);
    if (rc != 0)
        die("pthread_barrier_init: %s", strerror(rc));

    for (int i = 0; i < nthreads; i++) {
        runs[i] = (ThreadRun){.f = &f,
                              .guid = guid,
                              .out_vrs = out_vrs,
                              .n_out = n_out,
                              .in_vr = in_vr,
                              .in_val = values[i],
                              .nsteps = nsteps,
                              .index = i,
                              .mode = "thread",
                              .barrier = &barrier,
                              .trajectory = concurrent + (size_t)i * per_run};
        rc = pthread_create(&tids[i], NULL, thread_run, &runs[i]);
        if (rc != 0)
            die("pthread_create: %s", strerror(rc));
    }
    for (int i = 0; i < nthreads; i++) {
        rc = pthread_join(tids[i], NULL);
        if (rc != 0)
            die("pthread_join: %s", strerror(rc));
    }
    pthread_barrier_destroy(&barrier);

    for (int i = 0; i < nthreads; i++) {
        ThreadRun r = runs[i];
        r.mode = "sequential";
        r.barrier = NULL;
        r.trajectory = sequential + (size_t)i * per_run;
        thread_run(&r);
    }

    int mismatches = 0;
    for (int i = 0; i < nthreads; i++) {
        const double *a = concurrent + (size_t)i * per_run, *b = sequential + (size_t)i * per_run;
        if (memcmp(a, b, per_run * sizeof(double)) != 0) {
            mismatches++;
            for (size_t j = 0; j < per_run; j++)
                if (memcmp(&a[j], &b[j], sizeof(double)) != 0) {
                    fprintf(stderr,
                            "fmi_host: run %d (input %.17g): step %zu, output vr %u: "
                            "concurrent %a, sequential %a\n",
                            i, values[i], j / n_out + 1, out_vrs[j % n_out], a[j], b[j]);
                    break;
                }
        }
    }
    /* Runs with distinct inputs should give distinct trajectories (the input
     * must reach the model, or the comparison proves little). */
    int distinct = 0;
    for (int i = 0; i < nthreads; i++) {
        int seen = 0;
        for (int j = 0; j < i && !seen; j++)
            seen = memcmp(sequential + (size_t)i * per_run, sequential + (size_t)j * per_run,
                          per_run * sizeof(double)) == 0;
        distinct += !seen;
    }
    printf("threads=%d\n", nthreads);
    printf("steps=%d\n", nsteps);
    printf("outputs=%zu\n", n_out);
    printf("compared_doubles=%zu\n", (size_t)nthreads * per_run);
    printf("mismatched_runs=%d\n", mismatches);
    printf("distinct_trajectories=%d\n", distinct);
    printf("result=%s\n", mismatches ? "MISMATCH" : "ok");
    free(concurrent);
    free(sequential);
    free(runs);
    free(tids);
    free(out_vrs);
    free(values);
    unload_fmu(&f);
    return mismatches ? 1 : 0;
}

/* ---- pair --------------------------------------------------------------- */

static const char *owner_of(void *p, const Fmu *a, const char *a_name, const Fmu *b,
                            const char *b_name)
{
    if (p == NULL)
        return "none";
    Dl_info info;
    if (dladdr(p, &info) == 0 || info.dli_fname == NULL)
        return "unknown";
    char real_p[PATH_MAX], real_a[PATH_MAX], real_b[PATH_MAX];
    if (realpath(info.dli_fname, real_p) == NULL)
        return "unknown";
    if (realpath(a->path, real_a) && strcmp(real_p, real_a) == 0)
        return a_name;
    if (realpath(b->path, real_b) && strcmp(real_p, real_b) == 0)
        return b_name;
    return "other";
}

static int cmd_pair(int argc, char **argv)
{
    if (argc != 7)
        usage();
    Fmu plant, ctrl;
    load_fmu(&plant, argv[0]);
    load_fmu(&ctrl, argv[2]);
    const char *plant_guid = argv[1], *ctrl_guid = argv[3];
    int nsteps = (int)parse_long(argv[4], 1, "nsteps");
    fmi2ValueReference *pv = NULL, *cv = NULL;
    if (parse_vrs(argv[5], &pv, "plant value reference") != 4 ||
        parse_vrs(argv[6], &cv, "controller value reference") != 4) {
        fputs("fmi_host: pair needs 4 plant VRs (F_P,delta,u,z) and 4 controller VRs "
              "(u,z,F_P,delta)\n",
              stderr);
        exit(2);
    }
    const fmi2ValueReference p_in[2] = {pv[0], pv[1]}, p_out[2] = {pv[2], pv[3]};
    const fmi2ValueReference c_in[2] = {cv[0], cv[1]}, c_out[2] = {cv[2], cv[3]};

    printf("scope=%s\n", g_dlopen_scope == RTLD_GLOBAL ? "RTLD_GLOBAL" : "RTLD_LOCAL");
    printf("handles_differ=%d\n", plant.handle != ctrl.handle);

    /* Each handle must resolve its own functions. */
    size_t nfun = plant.n_resolved;
    int all_differ = nfun == ctrl.n_resolved, all_own = 1;
    for (size_t i = 0; i < nfun && i < ctrl.n_resolved; i++) {
        const char *po = owner_of(plant.resolved[i], &plant, "plant", &ctrl, "controller");
        const char *co = owner_of(ctrl.resolved[i], &plant, "plant", &ctrl, "controller");
        all_differ &= plant.resolved[i] != ctrl.resolved[i];
        all_own &= strcmp(po, "plant") == 0 && strcmp(co, "controller") == 0;
        if (plant.resolved[i] == ctrl.resolved[i] || strcmp(po, "plant") || strcmp(co, "controller"))
            fprintf(stderr, "fmi_host: %s: plant handle -> %p (%s), controller handle -> %p (%s)\n",
                    plant.resolved_names[i], plant.resolved[i], po, ctrl.resolved[i], co);
    }
    void *p_step = *(void **)&plant.DoStep, *c_step = *(void **)&ctrl.DoStep;
    printf("plant_fmi2DoStep=%p owner=%s\n", p_step,
           owner_of(p_step, &plant, "plant", &ctrl, "controller"));
    printf("controller_fmi2DoStep=%p owner=%s\n", c_step,
           owner_of(c_step, &plant, "plant", &ctrl, "controller"));
    printf("dostep_pointers_differ=%d\n", p_step != c_step);
    printf("functions_checked=%zu\n", nfun);
    printf("all_pointers_differ=%d\n", all_differ);
    printf("all_resolved_in_own_library=%d\n", all_own);
    /* What a host that looks symbols up process-wide would get. */
    printf("default_scope_fmi2DoStep=%s\n",
           owner_of(dlsym(RTLD_DEFAULT, "fmi2DoStep"), &plant, "plant", &ctrl, "controller"));

    Env pe = {.label = "plant"}, ce = {.label = "controller"};
    fmi2CallbackFunctions pcb = callbacks_for(&pe), ccb = callbacks_for(&ce);
    fmi2Component p = plant.Instantiate("plant", fmi2CoSimulation, plant_guid, plant.resource_uri,
                                        &pcb, fmi2False, fmi2False);
    fmi2Component c = ctrl.Instantiate("controller", fmi2CoSimulation, ctrl_guid,
                                       ctrl.resource_uri, &ccb, fmi2False, fmi2False);
    if (p == NULL || c == NULL)
        die("pair: fmi2Instantiate returned NULL (plant %p, controller %p)", p, c);

    /* Like the project's fmpy master (python/auvsim/master.py), Gauss-Seidel
     * with the controller first: stopTime defined, connected values
     * propagated twice in Initialization Mode. */
    const double stop = nsteps * H;
    double meas[2], cmd[2];
    CHECK_OK(ctrl.SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2True, stop), "pair init", &ce);
    CHECK_OK(ctrl.EnterInitializationMode(c), "pair init", &ce);
    CHECK_OK(plant.SetupExperiment(p, fmi2False, 0.0, 0.0, fmi2True, stop), "pair init", &pe);
    CHECK_OK(plant.EnterInitializationMode(p), "pair init", &pe);
    for (int pass = 0; pass < 2; pass++) {
        if (pass > 0)
            CHECK_OK(ctrl.SetReal(c, c_in, 2, meas), "pair init", &ce);
        CHECK_OK(ctrl.GetReal(c, c_out, 2, cmd), "pair init", &ce);
        CHECK_OK(plant.SetReal(p, p_in, 2, cmd), "pair init", &pe);
        CHECK_OK(plant.GetReal(p, p_out, 2, meas), "pair init", &pe);
    }
    CHECK_OK(ctrl.ExitInitializationMode(c), "pair init", &ce);
    CHECK_OK(plant.ExitInitializationMode(p), "pair init", &pe);
    CHECK_OK(ctrl.GetReal(c, c_out, 2, cmd), "pair init", &ce);
    CHECK_OK(plant.GetReal(p, p_out, 2, meas), "pair init", &pe);
    for (int k = 0; k < nsteps; k++) {
        double t = k * H;
        CHECK_OK(ctrl.SetReal(c, c_in, 2, meas), "pair step", &ce);
        CHECK_OK(ctrl.DoStep(c, t, H, fmi2True), "pair step", &ce);
        CHECK_OK(ctrl.GetReal(c, c_out, 2, cmd), "pair step", &ce);
        CHECK_OK(plant.SetReal(p, p_in, 2, cmd), "pair step", &pe);
        CHECK_OK(plant.DoStep(p, t, H, fmi2True), "pair step", &pe);
        CHECK_OK(plant.GetReal(p, p_out, 2, meas), "pair step", &pe);
    }
    CHECK_OK(ctrl.Terminate(c), "pair end", &ce);
    CHECK_OK(plant.Terminate(p), "pair end", &pe);
    ctrl.FreeInstance(c);
    plant.FreeInstance(p);

    printf("steps=%d\n", nsteps);
    printf("final_time=%.17g\n", stop);
    printf("final_u=%.17g\n", meas[0]);
    printf("final_z=%.17g\n", meas[1]);
    printf("final_z_hex=%a\n", meas[1]);
    printf("final_F_P=%.17g\n", cmd[0]);
    printf("final_delta=%.17g\n", cmd[1]);
    printf("messages_plant=%ld errors_plant=%ld\n", pe.messages, pe.errors);
    printf("messages_controller=%ld errors_controller=%ld\n", ce.messages, ce.errors);
    int ok = p_step != c_step && all_differ && all_own && isfinite(meas[1]) && pe.errors == 0 &&
             ce.errors == 0 && pe.warnings == 0 && ce.warnings == 0;
    printf("result=%s\n", ok ? "ok" : "FAILED");
    free(pv);
    free(cv);
    unload_fmu(&ctrl);
    unload_fmu(&plant);
    return ok ? 0 : 1;
}

int main(int argc, char **argv)
{
    int i = 1;
    for (; i < argc && strncmp(argv[i], "--", 2) == 0; i++) {
        if (strcmp(argv[i], "--local") == 0)
            g_dlopen_scope = RTLD_LOCAL;
        else if (strcmp(argv[i], "--global") == 0)
            g_dlopen_scope = RTLD_GLOBAL;
        else
            usage();
    }
    if (i >= argc)
        usage();
    const char *cmd = argv[i];
    int rest = argc - i - 1;
    char **args = argv + i + 1;
    int rc;
    if (strcmp(cmd, "cycles") == 0)
        rc = cmd_cycles(rest, args);
    else if (strcmp(cmd, "threads") == 0)
        rc = cmd_threads(rest, args);
    else if (strcmp(cmd, "pair") == 0)
        rc = cmd_pair(rest, args);
    else
        usage();
    fflush(stdout);
    return rc;
}
