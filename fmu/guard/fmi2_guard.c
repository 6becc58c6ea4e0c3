/* fmi2_guard.c: the linux64 FMI 2.0 binary of the Python FMUs (FlexArmHorizontal, FlexArm3D).

   A thin layer in front of pythonfmu 0.7's export library, which the build ships beside it as
   binaries/linux64/<model>_pythonfmu.so (fmu/guard/__init__.py puts it there). Every fmi2 call is forwarded;
   the guard mends what that library does wrong in a host (measured in OMSimulator, PyFMI, the FMU Compliance
   Checker and a plain C host; docs in fmu/README.md, "Hosts"):

   - statuses: pythonfmu can return only fmi2OK, fmi2Discard (from fmi2DoStep) or fmi2Fatal. The slaves
     (fmu/slave.py, fmu/slave3d.py) log a refused value with status fmi2Error in the call that receives or
     first reveals it; the guard returns fmi2Error from that call, as the native FMUs do. An error logged with
     category logStatusDiscard announces a discarded step to come (a bad input is stored, the step after it
     is discarded) and leaves the call's status as it is, again as in the native FMUs;
   - messages: pythonfmu forwards nothing unless loggingOn (fatal errors included). The guard asks it for every
     message and passes warnings, discards, errors and fatal errors to the host's logger always, as the native
     FMUs do, and fmi2OK messages when logging is on (with fmi2SetDebugLogging's categories, only those). A '%' in a message is escaped (pythonfmu passes the
     text as the logger's format);
   - fmi2Fatal: pythonfmu releases the Python objects of an instance whose Python code raised, and releases
     them again in fmi2FreeInstance (a crash). After fmi2Fatal the guard never calls the inner instance
     again (fmi2FreeInstance frees only the guard's part) and answers further calls with fmi2Error;
   - exit: pythonfmu's exit-time destructor of its interpreter handle runs after the static destructor that
     already freed it (a use-after-free, an abort in C hosts). The guard loads the library once for the
     process (RTLD_NODELETE, and the guard itself is linked with -z nodelete) and registers, after that load,
     an exit handler that releases the handle while it is still valid (finalizePythonInterpreter), so the two
     destructors later find it empty;
   - libpython: a C host that has not loaded libpython (pythonfmu's library does not link it) would fail
     with an undefined symbol, and an interpreter started from a C host looks for its installation along
     PATH; the guard then loads the build's libpython (resources/python.txt) with RTLD_GLOBAL first, sets
     PYTHONHOME and PYTHONPATH to the build's installation and packages where the host has not set them, and
     says so in the log (a warning);
   - instantiation: a NULL or malformed resource location, a missing library or a failed Python start give a
     message and NULL, never an exception across the C interface.

   Nothing here changes a value: every result is the inner library's. The Python side of the statuses is in
   fmu/slave.py (FlexArmHorizontalBase.log calls); fmu/guard/__init__.py builds and installs this file. */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

#ifndef GUARD_INNER_SUFFIX
#define GUARD_INNER_SUFFIX "_pythonfmu.so"
#endif

/* ------------------------------------------------------------------ the inner library, loaded once */

typedef struct {
    fmi2GetTypesPlatformTYPE *getTypesPlatform;
    fmi2GetVersionTYPE *getVersion;
    fmi2SetDebugLoggingTYPE *setDebugLogging;
    fmi2InstantiateTYPE *instantiate;
    fmi2FreeInstanceTYPE *freeInstance;
    fmi2SetupExperimentTYPE *setupExperiment;
    fmi2EnterInitializationModeTYPE *enterInitializationMode;
    fmi2ExitInitializationModeTYPE *exitInitializationMode;
    fmi2TerminateTYPE *terminate;
    fmi2ResetTYPE *reset;
    fmi2GetRealTYPE *getReal;
    fmi2GetIntegerTYPE *getInteger;
    fmi2GetBooleanTYPE *getBoolean;
    fmi2GetStringTYPE *getString;
    fmi2SetRealTYPE *setReal;
    fmi2SetIntegerTYPE *setInteger;
    fmi2SetBooleanTYPE *setBoolean;
    fmi2SetStringTYPE *setString;
    fmi2GetFMUstateTYPE *getFMUstate;
    fmi2SetFMUstateTYPE *setFMUstate;
    fmi2FreeFMUstateTYPE *freeFMUstate;
    fmi2SerializedFMUstateSizeTYPE *serializedFMUstateSize;
    fmi2SerializeFMUstateTYPE *serializeFMUstate;
    fmi2DeSerializeFMUstateTYPE *deSerializeFMUstate;
    fmi2GetDirectionalDerivativeTYPE *getDirectionalDerivative;
    fmi2SetRealInputDerivativesTYPE *setRealInputDerivatives;
    fmi2GetRealOutputDerivativesTYPE *getRealOutputDerivatives;
    fmi2DoStepTYPE *doStep;
    fmi2CancelStepTYPE *cancelStep;
    fmi2GetStatusTYPE *getStatus;
    fmi2GetRealStatusTYPE *getRealStatus;
    fmi2GetIntegerStatusTYPE *getIntegerStatus;
    fmi2GetBooleanStatusTYPE *getBooleanStatus;
    fmi2GetStringStatusTYPE *getStringStatus;
    void (*finalize)(void); /* pythonfmu's finalizePythonInterpreter */
} Inner;

static Inner inner;
static int inner_loaded = 0;
static char load_error[2048];
static char load_note[2048];
static pthread_mutex_t load_lock = PTHREAD_MUTEX_INITIALIZER;

static void release_interpreter_at_exit(void)
{
    if (inner.finalize) inner.finalize();
    inner.finalize = NULL;
}

/* The folder of this library (dladdr of one of its functions), with a trailing '/'. */
static int own_folder(char *out, size_t n)
{
    Dl_info info;
    const char *slash;
    size_t len;
    if (!dladdr((void *)&own_folder, &info) || !info.dli_fname) return 1;
    slash = strrchr(info.dli_fname, '/');
    if (!slash) return 1;
    len = (size_t)(slash - info.dli_fname) + 1;
    if (len >= n) return 1;
    memcpy(out, info.dli_fname, len);
    out[len] = '\0';
    return 0;
}

/* The file name of this library without ".so" (the model identifier). */
static int own_stem(char *out, size_t n)
{
    Dl_info info;
    const char *base, *dot;
    size_t len;
    if (!dladdr((void *)&own_stem, &info) || !info.dli_fname) return 1;
    base = strrchr(info.dli_fname, '/');
    base = base ? base + 1 : info.dli_fname;
    dot = strrchr(base, '.');
    len = dot ? (size_t)(dot - base) : strlen(base);
    if (len >= n) return 1;
    memcpy(out, base, len);
    out[len] = '\0';
    return 0;
}

/* "file:///a/b" or "file:/a/b" (with %20 for spaces) -> "/a/b"; 1 if it is not a local file URI. */
static int uri_to_path(const char *uri, char *out, size_t n)
{
    const char *p;
    size_t k = 0;
    if (!uri) return 1;
    if (strncmp(uri, "file://", 7) == 0) p = uri + 7;
    else if (strncmp(uri, "file:", 5) == 0) p = uri + 5;
    else return 1;
    if (strncmp(p, "localhost/", 10) == 0) p += 9;
    if (*p != '/') return 1;
    for (; *p && k + 1 < n; p++) {
        if (p[0] == '%' && p[1] && p[2]) {
            char hex[3] = {p[1], p[2], 0};
            out[k++] = (char)strtol(hex, NULL, 16);
            p += 2;
        } else {
            out[k++] = *p;
        }
    }
    if (*p) return 1;
    out[k] = '\0';
    return 0;
}

/* One "key=value" line of resources/python.txt (the build's interpreter): 1 if found. */
static int runtime_entry(const char *resources, const char *key, char *out, size_t n)
{
    char file[4096], line[8192];
    size_t klen = strlen(key), len;
    FILE *f;
    int found = 0;
    if (!resources || snprintf(file, sizeof(file), "%s/python.txt", resources) >= (int)sizeof(file)) return 0;
    f = fopen(file, "r");
    if (!f) return 0;
    while (!found && fgets(line, sizeof(line), f)) {
        len = strlen(line);
        while (len && (line[len - 1] == '\n' || line[len - 1] == '\r')) line[--len] = '\0';
        if (strncmp(line, key, klen) == 0 && line[klen] == '=' && len - klen - 1 < n && len > klen + 1) {
            memcpy(out, line + klen + 1, len - klen);
            found = 1;
        }
    }
    fclose(f);
    return found;
}

/* A process with no libpython (a C host): load the build's (resources/python.txt, "libpython=") with RTLD_GLOBAL,
   which pythonfmu's library needs, and point the interpreter at the build's installation and packages
   (PYTHONHOME, PYTHONPATH: "home=", "path=") where the host has not set them. A host that has loaded a libpython
   (LD_PRELOAD, or a Python host) keeps its own interpreter and environment. */
static void ensure_libpython(const char *resources)
{
    char lib[4096], home[4096], path[8192];
    if (dlsym(RTLD_DEFAULT, "Py_IsInitialized")) return;
    if (!runtime_entry(resources, "libpython", lib, sizeof(lib))) return;
    if (!dlopen(lib, RTLD_NOW | RTLD_GLOBAL | RTLD_NODELETE)) {
        snprintf(load_note, sizeof(load_note), "this process has no libpython and %.1500s could not be loaded: %.400s", lib,
                 dlerror());
        return;
    }
    if (!getenv("PYTHONHOME") && runtime_entry(resources, "home", home, sizeof(home))) setenv("PYTHONHOME", home, 0);
    if (!getenv("PYTHONPATH") && runtime_entry(resources, "path", path, sizeof(path))) setenv("PYTHONPATH", path, 0);
    snprintf(load_note, sizeof(load_note),
             "this process had no libpython: the FMU loaded %.1500s (the interpreter it was built with; PYTHONHOME "
             "and PYTHONPATH from resources/python.txt where unset); preload another one (LD_PRELOAD) to choose it",
             lib);
}

#define SYM(field, name)                                                                   \
    do {                                                                                   \
        *(void **)(&inner.field) = dlsym(h, name);                                         \
        if (!inner.field) {                                                                \
            snprintf(load_error, sizeof(load_error), "%.1800s has no symbol %s", path, name);\
            return 1;                                                                      \
        }                                                                                  \
    } while (0)

static int load_inner_locked(const char *resources)
{
    char folder[4096], stem[512], path[4700];
    void *h;
    if (inner_loaded) return 0;
    if (own_folder(folder, sizeof(folder)) || own_stem(stem, sizeof(stem))) {
        snprintf(load_error, sizeof(load_error), "the FMU's binary cannot tell its own file name (dladdr)");
        return 1;
    }
    snprintf(path, sizeof(path), "%s%s%s", folder, stem, GUARD_INNER_SUFFIX);
    ensure_libpython(resources);
    h = dlopen(path, RTLD_NOW | RTLD_LOCAL | RTLD_NODELETE);
    if (!h) {
        snprintf(load_error, sizeof(load_error), "pythonfmu's library could not be loaded: %.900s%s%.900s", dlerror(),
                 load_note[0] ? "; " : "", load_note);
        return 1;
    }
    SYM(getTypesPlatform, "fmi2GetTypesPlatform");
    SYM(getVersion, "fmi2GetVersion");
    SYM(setDebugLogging, "fmi2SetDebugLogging");
    SYM(instantiate, "fmi2Instantiate");
    SYM(freeInstance, "fmi2FreeInstance");
    SYM(setupExperiment, "fmi2SetupExperiment");
    SYM(enterInitializationMode, "fmi2EnterInitializationMode");
    SYM(exitInitializationMode, "fmi2ExitInitializationMode");
    SYM(terminate, "fmi2Terminate");
    SYM(reset, "fmi2Reset");
    SYM(getReal, "fmi2GetReal");
    SYM(getInteger, "fmi2GetInteger");
    SYM(getBoolean, "fmi2GetBoolean");
    SYM(getString, "fmi2GetString");
    SYM(setReal, "fmi2SetReal");
    SYM(setInteger, "fmi2SetInteger");
    SYM(setBoolean, "fmi2SetBoolean");
    SYM(setString, "fmi2SetString");
    SYM(getFMUstate, "fmi2GetFMUstate");
    SYM(setFMUstate, "fmi2SetFMUstate");
    SYM(freeFMUstate, "fmi2FreeFMUstate");
    SYM(serializedFMUstateSize, "fmi2SerializedFMUstateSize");
    SYM(serializeFMUstate, "fmi2SerializeFMUstate");
    SYM(deSerializeFMUstate, "fmi2DeSerializeFMUstate");
    SYM(getDirectionalDerivative, "fmi2GetDirectionalDerivative");
    SYM(setRealInputDerivatives, "fmi2SetRealInputDerivatives");
    SYM(getRealOutputDerivatives, "fmi2GetRealOutputDerivatives");
    SYM(doStep, "fmi2DoStep");
    SYM(cancelStep, "fmi2CancelStep");
    SYM(getStatus, "fmi2GetStatus");
    SYM(getRealStatus, "fmi2GetRealStatus");
    SYM(getIntegerStatus, "fmi2GetIntegerStatus");
    SYM(getBooleanStatus, "fmi2GetBooleanStatus");
    SYM(getStringStatus, "fmi2GetStringStatus");
    *(void **)(&inner.finalize) = dlsym(h, "finalizePythonInterpreter"); /* optional: another pythonfmu */
    /* registered after the load, so it runs before the inner library's own exit-time destructors */
    if (inner.finalize) atexit(release_interpreter_at_exit);
    inner_loaded = 1;
    return 0;
}

static int load_inner(const char *resources)
{
    int r;
    pthread_mutex_lock(&load_lock);
    r = load_inner_locked(resources);
    pthread_mutex_unlock(&load_lock);
    return r;
}

/* ------------------------------------------------------------------ instances */

#define MAX_CATEGORIES 16

typedef struct {
    fmi2Component inner;
    fmi2CallbackFunctions host;  /* the host's callbacks */
    fmi2CallbackFunctions mine;  /* given to the inner library: our logger, this instance as environment */
    char *name;
    int logging_on;
    int ncat;
    char *categories[MAX_CATEGORIES];
    int worst; /* the worst status the inner library logged during the current call */
    int dead;  /* the inner instance returned fmi2Fatal: it is never called again */
} Guard;

/* As in the native FMUs: every message but an fmi2OK one whatever loggingOn says; fmi2OK ones with logging on
   (and, with fmi2SetDebugLogging's categories, only those). */
static int wanted(const Guard *g, fmi2Status status, fmi2String category)
{
    int k;
    if (status != fmi2OK) return 1;
    if (!g->logging_on) return 0;
    if (g->ncat == 0) return 1;
    for (k = 0; k < g->ncat; k++)
        if (category && strcmp(category, g->categories[k]) == 0) return 1;
    return 0;
}

static const char *status_category(fmi2Status s)
{
    switch (s) {
    case fmi2Warning: return "logStatusWarning";
    case fmi2Discard: return "logStatusDiscard";
    case fmi2Error: return "logStatusError";
    case fmi2Fatal: return "logStatusFatal";
    default: return "logAll";
    }
}

/* The host's logger takes a format: a text without '%' is its own format (right for hosts that format and for
   those that print the format as it is); in one with '%' each '%' is doubled. */
static void host_log(const Guard *g, fmi2Status status, const char *category, const char *text)
{
    const char *cat = category ? category : status_category(status);
    const char *name = g->name ? g->name : "";
    if (!g->host.logger) {
        if (status >= fmi2Error) fprintf(stderr, "[%s] %s\n", name, text);
        return;
    }
    if (!strchr(text, '%')) {
        g->host.logger(g->host.componentEnvironment, name, status, cat, text);
    } else {
        size_t n = strlen(text), k, j = 0;
        char *esc = (char *)malloc(2 * n + 1);
        if (!esc) {
            g->host.logger(g->host.componentEnvironment, name, status, cat, "%s", text);
            return;
        }
        for (k = 0; k < n; k++) {
            esc[j++] = text[k];
            if (text[k] == '%') esc[j++] = '%';
        }
        esc[j] = '\0';
        g->host.logger(g->host.componentEnvironment, name, status, cat, esc);
        free(esc);
    }
}

/* The logger the inner library calls: its messages are plain text (pythonfmu passes them with no arguments). */
static void guard_logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                         fmi2String message, ...)
{
    Guard *g = (Guard *)env;
    (void)name;
    if (!g) return;
    /* an error announced for a later step (category logStatusDiscard: a bad input stored, a model to be built at
       the first step with valid inputs) does not fail this call, as in the native FMUs */
    if ((int)status > g->worst && !(status == fmi2Error && category && strcmp(category, "logStatusDiscard") == 0))
        g->worst = (int)status;
    if (wanted(g, status, category)) host_log(g, status, category && category[0] ? category : NULL,
                                              message ? message : "");
}

/* The status of a forwarded call: fmi2Error where the inner library said less but logged an error. */
static fmi2Status settle(Guard *g, fmi2Status s)
{
    if (s == fmi2Fatal) {
        g->dead = 1;
        return fmi2Fatal;
    }
    if (g->worst >= fmi2Error && (s == fmi2OK || s == fmi2Warning || s == fmi2Discard)) return fmi2Error;
    return s;
}

static void free_guard(Guard *g)
{
    int k;
    if (!g) return;
    for (k = 0; k < g->ncat; k++) free(g->categories[k]);
    free(g->name);
    free(g);
}

#define CALL(fn_expr)                                                                                        \
    do {                                                                                                     \
        Guard *g = (Guard *)c;                                                                               \
        if (!g) return fmi2Error;                                                                            \
        if (g->dead) {                                                                                       \
            host_log(g, fmi2Error, "logStatusError",                                                         \
                     "the instance was lost after an earlier fatal error: only fmi2FreeInstance is allowed"); \
            return fmi2Error;                                                                                \
        }                                                                                                    \
        g->worst = fmi2OK;                                                                                   \
        return settle(g, fn_expr);                                                                           \
    } while (0)

/* ------------------------------------------------------------------ FMI 2.0 */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }

const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn)
{
    char resources[4096];
    int have_resources;
    Guard *g = (Guard *)calloc(1, sizeof(Guard));
    if (!g) return NULL;
    if (functions) g->host = *functions;
    g->name = strdup(instanceName ? instanceName : "");
    g->logging_on = loggingOn ? 1 : 0;
    g->mine = g->host;
    g->mine.logger = guard_logger;
    g->mine.componentEnvironment = g;
    if (!fmuResourceLocation) {
        host_log(g, fmi2Error, "logStatusError", "fmi2Instantiate: fmuResourceLocation is NULL: it must be the "
                 "file URI of the FMU's resources folder");
        free_guard(g);
        return NULL;
    }
    have_resources = uri_to_path(fmuResourceLocation, resources, sizeof(resources)) == 0;
    if (load_inner(have_resources ? resources : NULL)) {
        host_log(g, fmi2Fatal, "logStatusFatal", load_error);
        free_guard(g);
        return NULL;
    }
    if (load_note[0]) host_log(g, fmi2Warning, "logStatusWarning", load_note);
    g->worst = fmi2OK;
    /* every message is asked for; guard_logger decides what the host sees */
    g->inner = inner.instantiate(instanceName, fmuType, fmuGUID, fmuResourceLocation, &g->mine, visible, fmi2True);
    if (!g->inner) {
        if (g->worst < fmi2Error)
            host_log(g, fmi2Fatal, "logStatusFatal", "fmi2Instantiate failed in pythonfmu's library (no message)");
        free_guard(g);
        return NULL;
    }
    return (fmi2Component)g;
}

void fmi2FreeInstance(fmi2Component c)
{
    Guard *g = (Guard *)c;
    if (!g) return;
    if (!g->dead && g->inner) inner.freeInstance(g->inner);
    /* after fmi2Fatal the inner instance is left as it is: pythonfmu already released its Python objects */
    free_guard(g);
}

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[])
{
    Guard *g = (Guard *)c;
    size_t k;
    int j;
    if (!g) return fmi2Error;
    g->logging_on = loggingOn ? 1 : 0;
    for (j = 0; j < g->ncat; j++) free(g->categories[j]);
    g->ncat = 0;
    if (nCategories > MAX_CATEGORIES || (nCategories && !categories)) {
        host_log(g, fmi2Error, "logStatusError", "fmi2SetDebugLogging: nCategories must be 0..16 with a category "
                 "array (this FMU's categories: logStatusWarning, logStatusDiscard, logStatusError, "
                 "logStatusFatal, logAll)");
        return fmi2Error;
    }
    for (k = 0; k < nCategories; k++)
        if (categories[k]) g->categories[g->ncat++] = strdup(categories[k]);
    return fmi2OK; /* the inner library keeps logging everything to the guard */
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    CALL(inner.setupExperiment(g->inner, toleranceDefined, tolerance, startTime, stopTimeDefined, stopTime));
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) { CALL(inner.enterInitializationMode(g->inner)); }

fmi2Status fmi2ExitInitializationMode(fmi2Component c) { CALL(inner.exitInitializationMode(g->inner)); }

fmi2Status fmi2Terminate(fmi2Component c) { CALL(inner.terminate(g->inner)); }

fmi2Status fmi2Reset(fmi2Component c) { CALL(inner.reset(g->inner)); }

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[])
{
    CALL(inner.getReal(g->inner, vr, nvr, value));
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[])
{
    CALL(inner.getInteger(g->inner, vr, nvr, value));
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[])
{
    CALL(inner.getBoolean(g->inner, vr, nvr, value));
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[])
{
    CALL(inner.getString(g->inner, vr, nvr, value));
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[])
{
    CALL(inner.setReal(g->inner, vr, nvr, value));
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[])
{
    CALL(inner.setInteger(g->inner, vr, nvr, value));
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[])
{
    CALL(inner.setBoolean(g->inner, vr, nvr, value));
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[])
{
    CALL(inner.setString(g->inner, vr, nvr, value));
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *state) { CALL(inner.getFMUstate(g->inner, state)); }

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state) { CALL(inner.setFMUstate(g->inner, state)); }

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *state) { CALL(inner.freeFMUstate(g->inner, state)); }

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state, size_t *size)
{
    CALL(inner.serializedFMUstateSize(g->inner, state, size));
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state, fmi2Byte bytes[], size_t size)
{
    CALL(inner.serializeFMUstate(g->inner, state, bytes, size));
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte bytes[], size_t size, fmi2FMUstate *state)
{
    CALL(inner.deSerializeFMUstate(g->inner, bytes, size, state));
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
                                        const fmi2ValueReference vKnown_ref[], size_t nKnown,
                                        const fmi2Real dvKnown[], fmi2Real dvUnknown[])
{
    CALL(inner.getDirectionalDerivative(g->inner, vUnknown_ref, nUnknown, vKnown_ref, nKnown, dvKnown, dvUnknown));
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[])
{
    CALL(inner.setRealInputDerivatives(g->inner, vr, nvr, order, value));
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[])
{
    CALL(inner.getRealOutputDerivatives(g->inner, vr, nvr, order, value));
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    CALL(inner.doStep(g->inner, currentCommunicationPoint, communicationStepSize, noSetFMUStatePriorToCurrentPoint));
}

fmi2Status fmi2CancelStep(fmi2Component c) { CALL(inner.cancelStep(g->inner)); }

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value)
{
    CALL(inner.getStatus(g->inner, s, value));
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value)
{
    CALL(inner.getRealStatus(g->inner, s, value));
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value)
{
    CALL(inner.getIntegerStatus(g->inner, s, value));
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value)
{
    CALL(inner.getBooleanStatus(g->inner, s, value));
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value)
{
    CALL(inner.getStringStatus(g->inner, s, value));
}
