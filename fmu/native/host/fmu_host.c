/* A plain C FMI 2.0 co-simulation host (no Python): loads an FMU binary, runs a scripted simulation, times steps.
   POSIX (dlopen) or Windows (LoadLibrary/GetProcAddress; cross-compiled with mingw-w64, run under wine). */
#ifdef _WIN32
#include <windows.h>
#else
#define _POSIX_C_SOURCE 200809L
#include <dlfcn.h>
#endif
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "fmi2Functions.h"

/*
 * Usage: fmu_host LIBRARY GUID RESOURCE_URI SCRIPT OUTPUT
 *
 * SCRIPT is a text file of commands, one per line:
 *   P r|i|b VR VALUE      start value of a variable, set in initialization mode
 *   I N VR...             value references of the N inputs set before each step
 *   O M VR...             value references of the M outputs written after initialization and each step
 *   INIT                  fmi2SetupExperiment(0) / EnterInitializationMode / start values / ExitInitializationMode
 *   S N DT                N steps of DT seconds; the next N lines hold the N input values of each step
 *   T N                   N steps; each of the next N lines holds the step size, then the N input values
 *   SAVE                  fmi2GetFMUstate + serialize (kept in memory)
 *   LOAD                  deserialize the saved bytes + fmi2SetFMUstate; time returns to the saved time
 *   BENCH N DT MODE       N steps with the current inputs held, timed; MODE 0: fmi2DoStep only,
 *                         1: set inputs + fmi2DoStep + get outputs; writes "bench NS_PER_STEP" to OUTPUT
 *   BENCHRAMP N DT K A B  N timed steps of set inputs + fmi2DoStep + get outputs, input K ramping from A to B
 *                         (reached at the last step); writes "bench NS_PER_STEP"
 *   BENCHTABLE N DT K     N timed steps like BENCHRAMP, input K taking the N values of the next N lines (read
 *                         before the timing; e.g. a theta1 slew given as samples); writes "bench NS_PER_STEP"
 *   RESET                 fmi2Reset
 * OUTPUT receives one line "t y1 .. yM" after INIT and after each step, "status K" for a step that did not
 * return fmi2OK, and, last, "libpython yes|no" (whether the process has a libpython mapped).
 */

typedef struct {
    fmi2InstantiateTYPE *instantiate;
    fmi2FreeInstanceTYPE *freeInstance;
    fmi2SetupExperimentTYPE *setupExperiment;
    fmi2EnterInitializationModeTYPE *enterInit;
    fmi2ExitInitializationModeTYPE *exitInit;
    fmi2TerminateTYPE *terminate;
    fmi2ResetTYPE *reset;
    fmi2SetRealTYPE *setReal;
    fmi2SetIntegerTYPE *setInteger;
    fmi2SetBooleanTYPE *setBoolean;
    fmi2GetRealTYPE *getReal;
    fmi2DoStepTYPE *doStep;
    fmi2GetFMUstateTYPE *getState;
    fmi2SetFMUstateTYPE *setState;
    fmi2FreeFMUstateTYPE *freeState;
    fmi2SerializedFMUstateSizeTYPE *stateSize;
    fmi2SerializeFMUstateTYPE *serialize;
    fmi2DeSerializeFMUstateTYPE *deserialize;
} api_t;

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...)
{
    va_list ap;
    (void)env;
    fprintf(stderr, "[%s] %d %s: ", name ? name : "", (int)status, category ? category : "");
    va_start(ap, message);
    vfprintf(stderr, message, ap);
    va_end(ap);
    fputc('\n', stderr);
}

static void *sym(void *lib, const char *name)
{
#ifdef _WIN32
    void *p = (void *)GetProcAddress((HMODULE)lib, name);
#else
    void *p = dlsym(lib, name);
#endif
    if (!p) {
        fprintf(stderr, "missing symbol %s\n", name);
        exit(3);
    }
    return p;
}

static double now_ns(void)
{
#ifdef _WIN32
    LARGE_INTEGER f, c;
    QueryPerformanceFrequency(&f);
    QueryPerformanceCounter(&c);
    return (double)c.QuadPart * 1e9 / (double)f.QuadPart;
#else
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec * 1e9 + ts.tv_nsec;
#endif
}

static int has_libpython(void)
{
#ifdef _WIN32
    static const char *names[] = {"python3.dll", "python311.dll", "python312.dll", "python313.dll", "python310.dll"};
    size_t k;
    for (k = 0; k < sizeof(names) / sizeof(names[0]); k++)
        if (GetModuleHandleA(names[k])) return 1;
    return 0;
#else
    FILE *f = fopen("/proc/self/maps", "r");
    char line[4096];
    int found = 0;
    if (!f) return 0;
    while (fgets(line, sizeof(line), f))
        if (strstr(line, "libpython")) found = 1;
    fclose(f);
    return found;
#endif
}

#define MAXV 256
#define MAXP 256

int main(int argc, char **argv)
{
    void *lib;
    api_t a;
    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    fmi2Component c;
    FILE *in, *out;
    char cmd[64];
    unsigned ivr[MAXV], ovr[MAXV];
    int ni = 0, no = 0, np = 0, k;
    struct {
        char kind;
        unsigned vr;
        double value;
    } start[MAXP];
    double t = 0.0, tsaved = 0.0, u[MAXV] = {0}, y[MAXV];
    fmi2Byte *saved = NULL;
    size_t nsaved = 0;
    if (argc != 6) {
        fprintf(stderr, "usage: %s LIBRARY GUID RESOURCE_URI SCRIPT OUTPUT\n", argv[0]);
        return 2;
    }
#ifdef _WIN32
    lib = (void *)LoadLibraryA(argv[1]);
    if (!lib) {
        fprintf(stderr, "LoadLibrary failed: error %lu\n", (unsigned long)GetLastError());
        return 3;
    }
#else
    lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!lib) {
        fprintf(stderr, "dlopen failed: %s\n", dlerror());
        return 3;
    }
#endif
    a.instantiate = (fmi2InstantiateTYPE *)sym(lib, "fmi2Instantiate");
    a.freeInstance = (fmi2FreeInstanceTYPE *)sym(lib, "fmi2FreeInstance");
    a.setupExperiment = (fmi2SetupExperimentTYPE *)sym(lib, "fmi2SetupExperiment");
    a.enterInit = (fmi2EnterInitializationModeTYPE *)sym(lib, "fmi2EnterInitializationMode");
    a.exitInit = (fmi2ExitInitializationModeTYPE *)sym(lib, "fmi2ExitInitializationMode");
    a.terminate = (fmi2TerminateTYPE *)sym(lib, "fmi2Terminate");
    a.reset = (fmi2ResetTYPE *)sym(lib, "fmi2Reset");
    a.setReal = (fmi2SetRealTYPE *)sym(lib, "fmi2SetReal");
    a.setInteger = (fmi2SetIntegerTYPE *)sym(lib, "fmi2SetInteger");
    a.setBoolean = (fmi2SetBooleanTYPE *)sym(lib, "fmi2SetBoolean");
    a.getReal = (fmi2GetRealTYPE *)sym(lib, "fmi2GetReal");
    a.doStep = (fmi2DoStepTYPE *)sym(lib, "fmi2DoStep");
    a.getState = (fmi2GetFMUstateTYPE *)sym(lib, "fmi2GetFMUstate");
    a.setState = (fmi2SetFMUstateTYPE *)sym(lib, "fmi2SetFMUstate");
    a.freeState = (fmi2FreeFMUstateTYPE *)sym(lib, "fmi2FreeFMUstate");
    a.stateSize = (fmi2SerializedFMUstateSizeTYPE *)sym(lib, "fmi2SerializedFMUstateSize");
    a.serialize = (fmi2SerializeFMUstateTYPE *)sym(lib, "fmi2SerializeFMUstate");
    a.deserialize = (fmi2DeSerializeFMUstateTYPE *)sym(lib, "fmi2DeSerializeFMUstate");
    c = a.instantiate("host", fmi2CoSimulation, argv[2], argv[3], &cb, fmi2False, fmi2False);
    if (!c) {
        fprintf(stderr, "fmi2Instantiate failed\n");
        return 4;
    }
    in = fopen(argv[4], "r");
    out = fopen(argv[5], "w");
    if (!in || !out) {
        fprintf(stderr, "cannot open the script or the output file\n");
        return 2;
    }
    while (fscanf(in, "%63s", cmd) == 1) {
        if (strcmp(cmd, "P") == 0) {
            char kind[4];
            if (np >= MAXP || fscanf(in, "%3s %u %lf", kind, &start[np].vr, &start[np].value) != 3) return 5;
            start[np++].kind = kind[0];
        } else if (strcmp(cmd, "I") == 0 || strcmp(cmd, "O") == 0) {
            int n;
            unsigned *v = cmd[0] == 'I' ? ivr : ovr;
            if (fscanf(in, "%d", &n) != 1 || n > MAXV) return 5;
            for (k = 0; k < n; k++)
                if (fscanf(in, "%u", &v[k]) != 1) return 5;
            if (cmd[0] == 'I') ni = n;
            else no = n;
        } else if (strcmp(cmd, "INIT") == 0) {
            int rc = 0;
            t = 0.0;
            rc |= a.setupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0);
            rc |= a.enterInit(c);
            for (k = 0; k < np; k++) {
                fmi2Real r = start[k].value;
                fmi2Integer i = (fmi2Integer)start[k].value;
                fmi2Boolean b = start[k].value != 0.0;
                if (start[k].kind == 'r') rc |= a.setReal(c, &start[k].vr, 1, &r);
                else if (start[k].kind == 'i') rc |= a.setInteger(c, &start[k].vr, 1, &i);
                else rc |= a.setBoolean(c, &start[k].vr, 1, &b);
            }
            rc |= a.exitInit(c);
            if (rc) fprintf(out, "status init %d\n", rc);
            a.getReal(c, ovr, no, y);
            fprintf(out, "%.17g", t);
            for (k = 0; k < no; k++) fprintf(out, " %.17g", y[k]);
            fputc('\n', out);
        } else if (strcmp(cmd, "S") == 0 || strcmp(cmd, "T") == 0) {
            int n, s, own = cmd[0] == 'T';
            double dt = 0.0;
            if (fscanf(in, "%d", &n) != 1 || (!own && fscanf(in, "%lf", &dt) != 1)) return 5;
            for (s = 0; s < n; s++) {
                fmi2Status st;
                if (own && fscanf(in, "%lf", &dt) != 1) return 5;
                for (k = 0; k < ni; k++)
                    if (fscanf(in, "%lf", &u[k]) != 1) return 5;
                if (ni) a.setReal(c, ivr, ni, u);
                st = a.doStep(c, t, dt, fmi2True);
                if (st != fmi2OK) fprintf(out, "status %d\n", (int)st);
                else t += dt;
                a.getReal(c, ovr, no, y);
                fprintf(out, "%.17g", t);
                for (k = 0; k < no; k++) fprintf(out, " %.17g", y[k]);
                fputc('\n', out);
            }
        } else if (strcmp(cmd, "SAVE") == 0) {
            fmi2FMUstate st = NULL;
            if (a.getState(c, &st) != fmi2OK || a.stateSize(c, st, &nsaved) != fmi2OK) return 6;
            free(saved);
            saved = (fmi2Byte *)malloc(nsaved);
            if (!saved || a.serialize(c, st, saved, nsaved) != fmi2OK) return 6;
            a.freeState(c, &st);
            tsaved = t;
        } else if (strcmp(cmd, "LOAD") == 0) {
            fmi2FMUstate st = NULL;
            if (!saved || a.deserialize(c, saved, nsaved, &st) != fmi2OK || a.setState(c, st) != fmi2OK) return 6;
            a.freeState(c, &st);
            t = tsaved;
        } else if (strcmp(cmd, "RESET") == 0) {
            if (a.reset(c) != fmi2OK) return 7;
        } else if (strcmp(cmd, "BENCH") == 0) {
            int n, mode, s;
            double dt, t0, t1;
            if (fscanf(in, "%d %lf %d", &n, &dt, &mode) != 3) return 5;
            t0 = now_ns();
            if (mode == 0) {
                for (s = 0; s < n; s++) {
                    a.doStep(c, t, dt, fmi2True);
                    t += dt;
                }
            } else {
                for (s = 0; s < n; s++) {
                    a.setReal(c, ivr, ni, u);
                    a.doStep(c, t, dt, fmi2True);
                    a.getReal(c, ovr, no, y);
                    t += dt;
                }
            }
            t1 = now_ns();
            fprintf(out, "bench %.6g\n", (t1 - t0) / n);
        } else if (strcmp(cmd, "BENCHRAMP") == 0) {
            int n, kk, s;
            double dt, ua, ub, t0, t1;
            if (fscanf(in, "%d %lf %d %lf %lf", &n, &dt, &kk, &ua, &ub) != 5 || kk < 0 || kk >= ni) return 5;
            t0 = now_ns();
            for (s = 0; s < n; s++) {
                u[kk] = ua + (ub - ua) * (s + 1) / n;
                a.setReal(c, ivr, ni, u);
                a.doStep(c, t, dt, fmi2True);
                a.getReal(c, ovr, no, y);
                t += dt;
            }
            t1 = now_ns();
            fprintf(out, "bench %.6g\n", (t1 - t0) / n);
        } else if (strcmp(cmd, "BENCHTABLE") == 0) {
            int n, kk, s;
            double dt, t0, t1, *tab;
            if (fscanf(in, "%d %lf %d", &n, &dt, &kk) != 3 || kk < 0 || kk >= ni || n <= 0) return 5;
            tab = (double *)malloc((size_t)n * sizeof(double));
            if (!tab) return 6;
            for (s = 0; s < n; s++)
                if (fscanf(in, "%lf", &tab[s]) != 1) {
                    free(tab);
                    return 5;
                }
            t0 = now_ns();
            for (s = 0; s < n; s++) {
                u[kk] = tab[s];
                a.setReal(c, ivr, ni, u);
                a.doStep(c, t, dt, fmi2True);
                a.getReal(c, ovr, no, y);
                t += dt;
            }
            t1 = now_ns();
            free(tab);
            fprintf(out, "bench %.6g\n", (t1 - t0) / n);
        } else {
            fprintf(stderr, "unknown command %s\n", cmd);
            return 5;
        }
    }
    fprintf(out, "libpython %s\n", has_libpython() ? "yes" : "no");
    a.terminate(c);
    a.freeInstance(c);
    free(saved);
    fclose(out);
    fclose(in);
#ifdef _WIN32
    FreeLibrary((HMODULE)lib);
#else
    dlclose(lib);
#endif
    return 0;
}
