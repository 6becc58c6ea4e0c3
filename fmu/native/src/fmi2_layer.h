/* The FMI 2.0 co-simulation plumbing that both native FMUs share (fmi2_flexarm.c: FlexArmHorizontalNative,
   fmi2_flexarm3d.c: FlexArm3DNative): the instance's common part, logging, the setters' checks, get/set by value
   reference, Initialization Mode's preview, the step's slow path, the status functions and the FMU state
   (snapshot, (de)serialization). Included once, near the top of the model's translation unit (not a separate
   translation unit), after the generated flexarm_model.h and the model's definitions:

   - macros: STATE_MAGIC (the FMU state's tag), N_IN and IN_VR[N_IN] (the inputs, checked before a step),
     FA2_FIRST_OUTPUT (the first output's value reference; outputs run to FA_VR_LAST_OUTPUT), FA2_N_Y (the engine
     outputs an FMU state keeps), FA2_SPEC (the model's spec type), FA2_SNAPSHOT_TAIL (the FMU state's fields after
     the engine's, with envelope_warned and tuned among them), FA2_INSTANCE_FIELDS (the instance's model part),
     FA2_MODEL(c) (the model, NULL before it is built), FA2_ENGINE(c) (its fa_engine), FA2_PINNED(spec),
     FA2_VR_JOINT1 and FA2_PINNED_JOINT (joint 1's parameter and its name in theta2's message);
   - the hooks declared below ("the model's hooks"), defined by the model after this header.

   fmi3_layer.h then builds the FMI 3.0 variant on the same functions. C99, libm only. */
#ifndef FMI2_LAYER_H
#define FMI2_LAYER_H

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define BIG 1e300 /* inputs beyond this magnitude are refused */
#define MAX_PENDING 16

typedef struct {
    double v[FA_N_VARS];
    int initialized;
    int has_error;
    char error[FA_ERRLEN];
    int npending;
    char pending[MAX_PENDING][FA_ERRLEN];
    double time;
    int terminated;
    int has_engine;
    double origin[2];
    int n;
    double x[2 * FA_MAX_MODES];
    double y[FA2_N_Y];
    double t2, t3;
    int ci, cj, has_dt;
    double dt;
    FA2_SNAPSHOT_TAIL
} fa_snapshot;

typedef struct {
    unsigned magic;
    char guid[64];
    fa_snapshot s;
} fa_state_blob;

typedef struct {
    fmi2CallbackFunctions cb;
    char *name;
    int logging_on;
    /* the part of the instance that an FMU state captures */
    double v[FA_N_VARS];
    int initialized, has_error, npending;
    char error[FA_ERRLEN];
    char pending[MAX_PENDING][FA_ERRLEN];
    double time;
    int terminated; /* the last step was discarded: fmi2Terminated (a host such as fmpy then stops) */
    int envelope_warned;
    int tuned;       /* a tunable parameter changed after initialization: applied at the next step */
    int has_preview; /* the initialization-mode outputs were computed from preview_key */
    double preview_key[FA_N_VARS];
    /* derived */
    FA2_SPEC spec;
    double zeta, grid_step;
    int motion_mode; /* 0: joint-angle samples, 1: the rate and acceleration inputs */
    double envelope_limit;
    double lim2[2];
    FA2_INSTANCE_FIELDS
} Instance;

/* ------------------------------------------------------------------ the model's hooks */

/* Reset the model part of the instance (the common part is reset by set_defaults). */
static void model_defaults(Instance *c);
/* Free the model (FA2_MODEL(c) NULL afterwards). */
static void free_model(Instance *c);
/* Validate the parameters into a spec; 0, or -1 with the message. */
static int build_spec(Instance *c, FA2_SPEC *spec, double *zeta, double *step, int *motion, char *err);
/* A message if parameter vr = x is outside its static range: returns 1 then. */
static int static_problem(const Instance *c, int vr, double x, char *out);
static int is_tunable(int vr);
/* A tunable parameter's value that passed static_problem but is refused during a run: 1 then (rejected). */
static int tune_problem(Instance *c, int vr, double value, const char *shown);
/* Build the model at the current inputs and write the initial outputs; 1, or 0 (logged). */
static int start_engine(Instance *c);
/* A tuned run's new modes (after the new damping ratio is applied); 1, or 0 if the step is discarded (logged). */
static int retune_model(Instance *c);
/* The FMU state's model fields (FA2_SNAPSHOT_TAIL but envelope_warned and tuned): taken, restored. */
static void snapshot_take_tail(const Instance *c, fa_snapshot *s);
static void snapshot_restore_tail(Instance *c, const fa_snapshot *s);
/* The model of an initialized instance rebuilt (re-validated) from an FMU state; 0, or -1 with the message. */
static int snapshot_restore_model(Instance *c, const fa_snapshot *s, char *err);

/* ------------------------------------------------------------------ logging and messages */

static void logmsg(Instance *c, fmi2Status status, const char *fmt, ...)
{
    char buf[2 * FA_ERRLEN];
    const char *cat;
    va_list ap;
    if (!c || !c->cb.logger) return;
    if (status == fmi2OK && !c->logging_on) return;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof(buf), fmt, ap);
    va_end(ap);
    switch (status) {
    case fmi2Warning: cat = "logStatusWarning"; break;
    case fmi2Discard: cat = "logStatusDiscard"; break;
    case fmi2Error: cat = "logStatusError"; break;
    case fmi2Fatal: cat = "logStatusFatal"; break;
    default: cat = "logAll";
    }
    c->cb.logger(c->cb.componentEnvironment, c->name, status, cat, "%s", buf);
}

static const char *unit_suffix(int vr, char *out)
{
    const char *u = FA_VARIABLES[vr].unit;
    if (u && u[0] && strcmp(u, "1") != 0) sprintf(out, " %s", u);
    else out[0] = 0;
    return out;
}

static void range_msg(int vr, double value, double lo, double hi, const char *extra, char *out)
{
    char r[40], u[40];
    fa_repr(value, r);
    unit_suffix(vr, u);
    snprintf(out, FA_ERRLEN, "%s = %s%s is out of range: it must lie in [%.6g, %.6g]%s%s", FA_VARIABLES[vr].name, r,
             u, lo, hi, u, extra);
}

/* ------------------------------------------------------------------ instance set-up */

static void set_defaults(Instance *c)
{
    int k;
    for (k = 0; k < FA_N_VARS; k++) c->v[k] = FA_VARIABLES[k].start;
    c->initialized = c->has_error = c->npending = 0;
    c->error[0] = 0;
    c->time = 0.0;
    c->terminated = 0;
    c->envelope_warned = 0;
    c->tuned = 0;
    c->has_preview = 0;
    c->motion_mode = 0;
    c->envelope_limit = 0.0;
    c->lim2[0] = 0.0;
    c->lim2[1] = M_PI;
    model_defaults(c);
}

static void reject(Instance *c, const char *msg)
{
    if (c->npending < MAX_PENDING) {
        snprintf(c->pending[c->npending], FA_ERRLEN, "%s", msg);
    }
    c->npending++;
    if (c->npending > MAX_PENDING) c->npending = MAX_PENDING;
    logmsg(c, fmi2Error, "%s", msg);
}

static int param_i(const Instance *c, int vr) { return (int)c->v[vr]; }

/* An arm parameter's value (modal.ArmParameters' fields): finite, > 0 if positive, >= its minimum if check_min;
   1 with the message if not, else 0. */
static int arm_field_problem(int vr, double x, int positive, int check_min, char *out)
{
    char r[40], u[40];
    const char *name = FA_VARIABLES[vr].name;
    fa_repr(x, r);
    unit_suffix(vr, u);
    if (!isfinite(x)) {
        snprintf(out, FA_ERRLEN, "%s = %s%s is not allowed: it must be a finite number", name, r, u);
        return 1;
    }
    if (positive && !(x > 0.0)) {
        snprintf(out, FA_ERRLEN, "%s = %s%s is not allowed: it must be > 0", name, r, u);
        return 1;
    }
    if (check_min && FA_VARIABLES[vr].has_min && x < FA_VARIABLES[vr].min) {
        snprintf(out, FA_ERRLEN, "%s = %s%s is not allowed: it must be >= %g", name, r, u, FA_VARIABLES[vr].min);
        return 1;
    }
    return 0;
}

/* The parameters that both models check alike (K1, damping_ratio, the gauges, config_grid_step): 0 if accepted,
   1 (with the message) if refused, -1 if vr is none of them. */
static int common_static_problem(const Instance *c, int vr, double x, char *out)
{
    char r[40];
    if (vr == FA_VR_K1) {
        if (isfinite(x) && x >= 0.0) return 0;
        fa_repr(x, r);
        snprintf(out, FA_ERRLEN,
                 "K1 = %s N.m/rad is not allowed: it must be finite and >= 0 (a negative stiffness has no equilibrium)",
                 r);
        return 1;
    }
    if (vr == FA_VR_damping_ratio) {
        if (0.0 <= x && x <= FA_MAX_DAMPING_RATIO) return 0;
        range_msg(vr, x, 0.0, FA_MAX_DAMPING_RATIO, "", out);
        return 1;
    }
    if (vr == FA_VR_gauge_x2 || vr == FA_VR_gauge_x3 || vr == FA_VR_gauge_x2_shear) { /* <= L: checked at exit */
        int l3 = vr == FA_VR_gauge_x3;
        if (isfinite(x) && x >= 0.0) return 0;
        range_msg(vr, x, 0.0, c->v[l3 ? FA_VR_L3 : FA_VR_L2], l3 ? " (0..L3)" : " (0..L2)", out);
        return 1;
    }
    if (vr == FA_VR_gauge_r2 || vr == FA_VR_gauge_r3 || vr == FA_VR_gauge_r2_shear) {
        if (isfinite(x) && x >= 0.0) return 0;
        fa_repr(x, r);
        snprintf(out, FA_ERRLEN, "%s = %s m is not allowed: it must be finite and >= 0", FA_VARIABLES[vr].name, r);
        return 1;
    }
    if (vr == FA_VR_config_grid_step) {
        if (FA_VARIABLES[vr].min <= x && x <= FA_VARIABLES[vr].max) return 0;
        range_msg(vr, x, FA_VARIABLES[vr].min, FA_VARIABLES[vr].max, "", out);
        return 1;
    }
    return -1;
}

/* The gauges against the links' lengths L2, L3 into g (build_spec); 0, or -1 with the message. */
static int gauges_spec(const Instance *c, double L2, double L3, fa_gauges *g, char *err)
{
    static const int gx[3] = {FA_VR_gauge_x2, FA_VR_gauge_x3, FA_VR_gauge_x2_shear};
    static const char *ln[3] = {" (0..L2)", " (0..L3)", " (0..L2)"};
    static const int gr[3] = {FA_VR_gauge_r2, FA_VR_gauge_r3, FA_VR_gauge_r2_shear};
    double L[3];
    int k;
    L[0] = L2;
    L[1] = L3;
    L[2] = L2;
    for (k = 0; k < 3; k++) {
        double x = c->v[gx[k]];
        if (!(0.0 <= x && x <= L[k])) {
            range_msg(gx[k], x, 0.0, L[k], ln[k], err);
            return -1;
        }
    }
    for (k = 0; k < 3; k++) {
        double x = c->v[gr[k]];
        if (!(isfinite(x) && x >= 0.0)) {
            char r[40];
            fa_repr(x, r);
            snprintf(err, FA_ERRLEN, "%s = %s m is not allowed: it must be finite and >= 0", FA_VARIABLES[gr[k]].name,
                     r);
            return -1;
        }
    }
    g->x2 = c->v[FA_VR_gauge_x2];
    g->r2 = c->v[FA_VR_gauge_r2];
    g->x3 = c->v[FA_VR_gauge_x3];
    g->r3 = c->v[FA_VR_gauge_r3];
    g->x2_shear = c->v[FA_VR_gauge_x2_shear];
    g->r2_shear = c->v[FA_VR_gauge_r2_shear];
    return 0;
}

/* A message if input vr's current value is not accepted (slave._input_problem); returns 1 then. */
static int input_problem(const Instance *c, int vr, char *out)
{
    double x = c->v[vr];
    const char *name = FA_VARIABLES[vr].name;
    char r[40], u[40];
    if (!isfinite(x)) {
        fa_repr(x, r);
        snprintf(out, FA_ERRLEN, "%s = %s%s is not allowed: it must be a finite number", name, r, unit_suffix(vr, u));
        return 1;
    }
    if (!(-BIG <= x && x <= BIG)) {
        range_msg(vr, x, -BIG, BIG, "", out);
        return 1;
    }
    if (vr == FA_VR_theta3 && !(-M_PI <= x && x <= M_PI)) {
        range_msg(vr, x, -M_PI, M_PI, "", out);
        return 1;
    }
    if (vr == FA_VR_theta2) {
        if (!(0.0 <= x && x <= M_PI)) {
            range_msg(vr, x, 0.0, M_PI, "", out);
            return 1;
        }
        if (param_i(c, FA2_VR_JOINT1) == 1 && sin(x) < FA_SIN_THETA2_MIN) {
            double lo, hi;
            fa_theta2_limits(1, &lo, &hi);
            fa_repr(x, r);
            snprintf(out, FA_ERRLEN,
                     "theta2 = %s rad is not allowed with the " FA2_PINNED_JOINT ": sin(theta2) = %.3g "
                     "must be >= %g, i.e. theta2 in [%.6g, %.6g] rad (the joint moment is EI2 sin(theta2) y2''(0))",
                     r, sin(x), FA_SIN_THETA2_MIN, lo, hi);
            return 1;
        }
    }
    return 0;
}

static int input_limits_ok(const Instance *c, int vr, double x)
{
    switch (vr) {
    case FA_VR_theta2: return c->lim2[0] <= x && x <= c->lim2[1];
    case FA_VR_theta3: return -M_PI <= x && x <= M_PI;
    default: return -1e300 <= x && x <= 1e300;
    }
}

static int is_input(int vr)
{
    return FA_VARIABLES[vr].causality == FA_C_INPUT;
}

/* The solver's warnings (grid nodes), logged. */
static void drain(Instance *c)
{
    char *m;
    if (!FA2_MODEL(c)) return;
    while ((m = fa_grid_pop_message(FA2_ENGINE(c)->grid)) != NULL) {
        logmsg(c, fmi2Warning, "%s", m);
        free(m);
    }
}

/* Outputs of an instance without a model: 0.0 (never NaN; no step runs without a model). */
static void no_outputs(Instance *c)
{
    int k;
    for (k = FA2_FIRST_OUTPUT; k <= FA_VR_LAST_OUTPUT; k++) c->v[k] = 0.0;
}

static void check_input_now(Instance *c, int vr)
{
    char msg[FA_ERRLEN];
    if (input_problem(c, vr, msg))
        logmsg(c, fmi2Error, "%s (the next step will be discarded unless it is corrected)", msg);
}

static int bad_vr(Instance *c, fmi2ValueReference vr, int expected)
{
    static const char *tn[3] = {"Real", "Integer", "Boolean"};
    if (vr >= FA_N_VARS) {
        logmsg(c, fmi2Error, "value reference %u does not exist (0..%d)", (unsigned)vr, FA_N_VARS - 1);
        return 1;
    }
    if (FA_VARIABLES[vr].type != expected) {
        logmsg(c, fmi2Error, "value reference %u (%s) is a %s, not a %s", (unsigned)vr, FA_VARIABLES[vr].name,
               tn[FA_VARIABLES[vr].type], tn[expected]);
        return 1;
    }
    return 0;
}

/* Store a value (or refuse it): 0 if accepted, 1 if refused (the caller returns fmi2Error). */
static int set_value(Instance *c, int vr, double value, const char *shown)
{
    char msg[FA_ERRLEN], prob[FA_ERRLEN];
    int caus = FA_VARIABLES[vr].causality;
    if (caus == FA_C_INPUT) {
        c->v[vr] = value;
        check_input_now(c, vr);
        return 0;
    } else if (caus == FA_C_PARAMETER) {
        if (c->initialized && !is_tunable(vr)) {
            snprintf(msg, sizeof(msg),
                     "%s is a fixed parameter: it can only be set before fmi2ExitInitializationMode (value %s ignored; "
                     "reset the instance to change it)",
                     FA_VARIABLES[vr].name, shown);
            reject(c, msg);
            return 1;
        }
        if (static_problem(c, vr, value, prob)) {
            if (c->initialized) { /* a tunable parameter: the model keeps its value, the next step discards once */
                char kept[40];
                fa_repr(c->v[vr], kept);
                snprintf(msg, sizeof(msg), "%.400s (value refused: the model keeps %s = %s)", prob,
                         FA_VARIABLES[vr].name, kept);
                reject(c, msg);
            } else if (!c->has_error) {
                c->has_error = 1;
                snprintf(c->error, FA_ERRLEN, "bad parameter: %.480s", prob);
                logmsg(c, fmi2Error, "%s (value refused: the instance cannot run until it is reset)", c->error);
            } else {
                logmsg(c, fmi2Error, "bad parameter: %s (value refused)", prob);
            }
            return 1;
        }
        if (c->initialized && tune_problem(c, vr, value, shown)) return 1;
        c->v[vr] = value;
        if (c->initialized) c->tuned = 1;
        return 0;
    }
    snprintf(msg, sizeof(msg), "%s is an %s: it cannot be set (value %s ignored)", FA_VARIABLES[vr].name,
             caus == FA_C_OUTPUT ? "output" : "local", shown);
    reject(c, msg);
    return 1;
}

/* ------------------------------------------------------------------ FMI: inquiry, instantiation */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }

const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component comp, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[])
{
    Instance *c = (Instance *)comp;
    (void)nCategories;
    (void)categories;
    if (!c) return fmi2Error;
    c->logging_on = loggingOn ? 1 : 0;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn)
{
    Instance *c;
    const char *name = instanceName ? instanceName : "";
    (void)fmuResourceLocation;
    (void)visible;
    if (!functions) return NULL;
    if (fmuType != fmi2CoSimulation) {
        if (functions->logger)
            functions->logger(functions->componentEnvironment, name, fmi2Error, "logStatusError",
                              "fmuType = %d is not supported: %s is a co-simulation FMU only", (int)fmuType,
                              FA_MODEL_IDENTIFIER);
        return NULL;
    }
    if (!fmuGUID || strcmp(fmuGUID, FA_GUID) != 0) {
        if (functions->logger)
            functions->logger(functions->componentEnvironment, name, fmi2Error, "logStatusError",
                              "fmuGUID = %s does not match this binary's %s: the model description and the binary "
                              "are from different builds",
                              fmuGUID ? fmuGUID : "(null)", FA_GUID);
        return NULL;
    }
    c = (Instance *)calloc(1, sizeof(Instance));
    if (!c) return NULL;
    c->name = (char *)malloc(strlen(name) + 1);
    if (!c->name) {
        free(c);
        return NULL;
    }
    strcpy(c->name, name);
    c->cb = *functions;
    c->logging_on = loggingOn ? 1 : 0;
    set_defaults(c);
    return c;
}

void fmi2FreeInstance(fmi2Component comp)
{
    Instance *c = (Instance *)comp;
    if (!c) return;
    free_model(c);
    free(c->name);
    free(c);
}

fmi2Status fmi2SetupExperiment(fmi2Component comp, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    Instance *c = (Instance *)comp;
    (void)toleranceDefined;
    (void)tolerance;
    (void)stopTimeDefined;
    (void)stopTime;
    if (!c) return fmi2Error;
    c->time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component comp) { return comp ? fmi2OK : fmi2Error; }

/* Validate the parameters and inputs, build the model and write the initial outputs (slave._prepare); 1 if the
   parameters are refused. In Initialization Mode (not initialized) nothing is logged: fmi2ExitInitializationMode
   reports it. */
static int prepare(Instance *c)
{
    char err[FA_ERRLEN], msg[FA_ERRLEN];
    int k, problems = 0;
    free_model(c);
    if (c->has_error) {
        if (c->initialized) logmsg(c, fmi2Error, "%s (every step will be discarded; reset the instance)", c->error);
        no_outputs(c);
        return 1;
    }
    if (build_spec(c, &c->spec, &c->zeta, &c->grid_step, &c->motion_mode, err)) {
        no_outputs(c);
        if (!c->initialized) return 1;
        c->has_error = 1;
        snprintf(c->error, FA_ERRLEN, "bad parameter: %.480s", err);
        logmsg(c, fmi2Error, "%s (every step will be discarded; reset the instance)", c->error);
        return 1;
    }
    fa_theta2_limits(FA2_PINNED(c->spec), &c->lim2[0], &c->lim2[1]);
    for (k = 0; k < N_IN; k++)
        if (input_problem(c, IN_VR[k], msg)) {
            if (c->initialized) logmsg(c, fmi2Error, "%s (the model is built at the first step with valid inputs)", msg);
            problems = 1;
        }
    if (problems) no_outputs(c);
    else start_engine(c);
    return 0;
}

static void values_key(const Instance *c, double *key)
{
    int k;
    for (k = 0; k < FA_N_VARS; k++) key[k] = (k >= FA2_FIRST_OUTPUT && k <= FA_VR_LAST_OUTPUT) ? 0.0 : c->v[k];
}

static int same_key(const Instance *c)
{
    double key[FA_N_VARS];
    values_key(c, key);
    return c->has_preview && memcmp(key, c->preview_key, sizeof(key)) == 0;
}

/* Initialization Mode: the initial outputs from the current values (once per change; slave._preview). */
static void preview(Instance *c)
{
    if (same_key(c)) return;
    values_key(c, c->preview_key);
    c->has_preview = 1;
    prepare(c);
}

fmi2Status fmi2ExitInitializationMode(fmi2Component comp)
{
    Instance *c = (Instance *)comp;
    if (!c) return fmi2Error;
    if (!c->has_error && FA2_MODEL(c) && same_key(c)) { /* the model of the initialization-mode outputs */
        c->initialized = 1;
        c->has_preview = 0;
        return fmi2OK;
    }
    c->initialized = 1;
    c->has_preview = 0;
    return prepare(c) ? fmi2Error : fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component comp) { return comp ? fmi2OK : fmi2Error; }

fmi2Status fmi2Reset(fmi2Component comp)
{
    Instance *c = (Instance *)comp;
    if (!c) return fmi2Error;
    set_defaults(c);
    return fmi2OK;
}

/* ------------------------------------------------------------------ FMI: get and set */

fmi2Status fmi2GetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[])
{
    Instance *c = (Instance *)comp;
    fmi2Status status = fmi2OK;
    size_t k;
    if (!c) return fmi2Error;
    for (k = 0; k < nvr; k++) {
        if (vr[k] < FA_N_VARS && FA_VARIABLES[vr[k]].type == FA_T_REAL) {
            if (!c->initialized && (int)vr[k] >= FA2_FIRST_OUTPUT && (int)vr[k] <= FA_VR_LAST_OUTPUT) preview(c);
            if ((int)vr[k] == FA_VR_energy) value[k] = FA2_MODEL(c) ? fa_engine_energy(FA2_ENGINE(c)) : 0.0;
            else value[k] = c->v[vr[k]];
        } else {
            bad_vr(c, vr[k], FA_T_REAL);
            value[k] = NAN;
            status = fmi2Error;
        }
    }
    return status;
}

fmi2Status fmi2GetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[])
{
    Instance *c = (Instance *)comp;
    size_t k;
    if (!c) return fmi2Error;
    for (k = 0; k < nvr; k++) value[k] = bad_vr(c, vr[k], FA_T_INTEGER) ? 0 : (fmi2Integer)c->v[vr[k]];
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[])
{
    Instance *c = (Instance *)comp;
    size_t k;
    if (!c) return fmi2Error;
    for (k = 0; k < nvr; k++) value[k] = bad_vr(c, vr[k], FA_T_BOOLEAN) ? fmi2False : (c->v[vr[k]] != 0.0);
    return fmi2OK;
}

fmi2Status fmi2GetString(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, fmi2String value[])
{
    Instance *c = (Instance *)comp;
    size_t k;
    if (!c) return fmi2Error;
    for (k = 0; k < nvr; k++) {
        logmsg(c, fmi2Error, "value reference %u is not a String (this FMU has none)", (unsigned)vr[k]);
        value[k] = "";
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[])
{
    Instance *c = (Instance *)comp;
    fmi2Status status = fmi2OK;
    size_t k;
    if (!c) return fmi2Error;
    for (k = 0; k < nvr; k++) {
        fmi2ValueReference r = vr[k];
        if (r < FA_N_VARS && is_input((int)r) && FA_VARIABLES[r].type == FA_T_REAL) {
            c->v[r] = value[k];
            if (!input_limits_ok(c, (int)r, value[k])) check_input_now(c, (int)r);
        } else if (!bad_vr(c, r, FA_T_REAL)) {
            char shown[40];
            fa_repr(value[k], shown);
            if (set_value(c, (int)r, value[k], shown)) status = fmi2Error;
        } else {
            status = fmi2Error;
        }
    }
    return status;
}

fmi2Status fmi2SetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[])
{
    Instance *c = (Instance *)comp;
    fmi2Status status = fmi2OK;
    size_t k;
    if (!c) return fmi2Error;
    for (k = 0; k < nvr; k++)
        if (!bad_vr(c, vr[k], FA_T_INTEGER)) {
            char shown[40];
            sprintf(shown, "%d", (int)value[k]);
            if (set_value(c, (int)vr[k], (double)value[k], shown)) status = fmi2Error;
        } else {
            status = fmi2Error;
        }
    return status;
}

fmi2Status fmi2SetBoolean(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[])
{
    Instance *c = (Instance *)comp;
    fmi2Status status = fmi2OK;
    size_t k;
    if (!c) return fmi2Error;
    for (k = 0; k < nvr; k++)
        if (bad_vr(c, vr[k], FA_T_BOOLEAN) || set_value(c, (int)vr[k], value[k] ? 1.0 : 0.0, value[k] ? "True" : "False"))
            status = fmi2Error;
    return status;
}

fmi2Status fmi2SetString(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[])
{
    Instance *c = (Instance *)comp;
    size_t k;
    (void)value;
    if (!c) return fmi2Error;
    for (k = 0; k < nvr; k++)
        logmsg(c, fmi2Error, "value reference %u is not a String (this FMU has none)", (unsigned)vr[k]);
    return fmi2OK;
}

/* ------------------------------------------------------------------ FMI: stepping (fmi2DoStep is the model's) */

/* Slow path of the step (slave._step_allowed): log why the step is discarded, or build a missing model. */
static int step_allowed(Instance *c, double step)
{
    char msg[FA_ERRLEN];
    int k, problems = 0;
    if (c->npending) {
        for (k = 0; k < c->npending; k++) logmsg(c, fmi2Discard, "step discarded: %s", c->pending[k]);
        c->npending = 0;
        return 0;
    }
    if (c->has_error) {
        logmsg(c, fmi2Discard, "step discarded: %s", c->error);
        return 0;
    }
    if (!c->initialized) {
        logmsg(c, fmi2Discard, "step discarded: fmi2DoStep before fmi2ExitInitializationMode");
        return 0;
    }
    for (k = 0; k < N_IN; k++)
        if (input_problem(c, IN_VR[k], msg)) {
            logmsg(c, fmi2Discard, "step discarded: %s", msg);
            problems = 1;
        }
    if (!(isfinite(step) && step > 0.0)) {
        char r[40];
        fa_repr(step, r);
        logmsg(c, fmi2Discard, "step discarded: communication step size = %s s is not allowed: it must be finite and > 0",
               r);
        problems = 1;
    }
    if (problems) return 0;
    if (!FA2_MODEL(c)) return start_engine(c);
    if (c->tuned) { /* damping_ratio changed: same modes, new step coefficients, the modal state carried */
        c->tuned = 0;
        c->zeta = c->v[FA_VR_damping_ratio];
        FA2_ENGINE(c)->zeta = c->zeta;
        FA2_ENGINE(c)->have_M = 0;
        return retune_model(c);
    }
    return 1;
}

fmi2Status fmi2CancelStep(fmi2Component comp)
{
    logmsg((Instance *)comp, fmi2Error, "fmi2CancelStep: steps are never asynchronous in this FMU");
    return fmi2Error;
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[])
{
    (void)vr;
    (void)nvr;
    (void)order;
    (void)value;
    logmsg((Instance *)comp, fmi2Error, "fmi2GetRealOutputDerivatives is not supported (maxOutputDerivativeOrder = 0)");
    return fmi2Error;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component comp, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
                                        const fmi2ValueReference vKnown_ref[], size_t nKnown,
                                        const fmi2Real dvKnown[], fmi2Real dvUnknown[])
{
    (void)vUnknown_ref;
    (void)nUnknown;
    (void)vKnown_ref;
    (void)nKnown;
    (void)dvKnown;
    (void)dvUnknown;
    logmsg((Instance *)comp, fmi2Error, "fmi2GetDirectionalDerivative is not supported "
                                        "(providesDirectionalDerivative = false)");
    return fmi2Error;
}

fmi2Status fmi2GetStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Status *value)
{
    (void)s;
    (void)value;
    logmsg((Instance *)comp, fmi2Error, "fmi2GetStatus: steps are never asynchronous in this FMU");
    return fmi2Error;
}

fmi2Status fmi2GetRealStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Real *value)
{
    Instance *c = (Instance *)comp;
    if (c && s == fmi2LastSuccessfulTime) {
        *value = c->time;
        return fmi2OK;
    }
    logmsg(c, fmi2Error, "fmi2GetRealStatus: only fmi2LastSuccessfulTime is available");
    return fmi2Error;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Integer *value)
{
    (void)s;
    (void)value;
    logmsg((Instance *)comp, fmi2Error, "fmi2GetIntegerStatus: no integer status is available");
    return fmi2Error;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Boolean *value)
{
    Instance *c = (Instance *)comp;
    if (c && s == fmi2Terminated) {
        *value = c->terminated ? fmi2True : fmi2False;
        return fmi2OK;
    }
    logmsg(c, fmi2Error, "fmi2GetBooleanStatus: only fmi2Terminated is available");
    return fmi2Error;
}

fmi2Status fmi2GetStringStatus(fmi2Component comp, const fmi2StatusKind s, fmi2String *value)
{
    (void)s;
    (void)value;
    logmsg((Instance *)comp, fmi2Error, "fmi2GetStringStatus: no string status is available");
    return fmi2Error;
}

/* ------------------------------------------------------------------ FMI: FMU state */

static void snapshot_take(const Instance *c, fa_snapshot *s)
{
    memset(s, 0, sizeof(*s));
    memcpy(s->v, c->v, sizeof(s->v));
    s->initialized = c->initialized;
    s->has_error = c->has_error;
    memcpy(s->error, c->error, sizeof(s->error));
    s->npending = c->npending;
    memcpy(s->pending, c->pending, sizeof(s->pending));
    s->time = c->time;
    s->terminated = c->terminated;
    if (FA2_MODEL(c)) {
        const fa_engine *e = FA2_ENGINE(c);
        s->has_engine = 1;
        s->origin[0] = e->origin[0];
        s->origin[1] = e->origin[1];
        s->n = e->n;
        memcpy(s->x, e->x, sizeof(double) * 2 * e->n);
        memcpy(s->y, e->y, sizeof(s->y));
        s->t2 = e->t2;
        s->t3 = e->t3;
        s->ci = e->ci;
        s->cj = e->cj;
        s->has_dt = e->have_M;
        s->dt = e->have_M ? e->dt : 0.0;
    }
    snapshot_take_tail(c, s);
    s->envelope_warned = c->envelope_warned;
    s->tuned = c->tuned;
}

/* slave._restore: values and flags, then the model (re-validated) and the engine state. */
static void snapshot_restore(Instance *c, const fa_snapshot *s)
{
    char err[FA_ERRLEN];
    memcpy(c->v, s->v, sizeof(c->v));
    c->initialized = s->initialized;
    c->has_error = s->has_error;
    memcpy(c->error, s->error, sizeof(c->error));
    c->npending = s->npending;
    memcpy(c->pending, s->pending, sizeof(c->pending));
    c->time = s->time;
    c->terminated = s->terminated;
    c->envelope_warned = s->envelope_warned;
    snapshot_restore_tail(c, s);
    c->tuned = 0; /* the restored damping_ratio is applied below */
    c->has_preview = 0;
    if (!c->initialized || c->has_error) {
        free_model(c);
        return;
    }
    if (snapshot_restore_model(c, s, err)) {
        c->has_error = 1;
        snprintf(c->error, FA_ERRLEN, "the FMU state could not be restored: %.440s", err);
        logmsg(c, fmi2Error, "%s", c->error);
    }
}

fmi2Status fmi2GetFMUstate(fmi2Component comp, fmi2FMUstate *FMUstate)
{
    Instance *c = (Instance *)comp;
    fa_state_blob *b;
    if (!c || !FMUstate) return fmi2Error;
    b = (fa_state_blob *)*FMUstate;
    if (!b) {
        b = (fa_state_blob *)calloc(1, sizeof(fa_state_blob));
        if (!b) {
            logmsg(c, fmi2Error, "out of memory for an FMU state");
            return fmi2Error;
        }
    }
    b->magic = STATE_MAGIC;
    snprintf(b->guid, sizeof(b->guid), "%s", FA_GUID);
    snapshot_take(c, &b->s);
    *FMUstate = b;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component comp, fmi2FMUstate FMUstate)
{
    Instance *c = (Instance *)comp;
    const fa_state_blob *b = (const fa_state_blob *)FMUstate;
    if (!c) return fmi2Error;
    if (!b || b->magic != STATE_MAGIC || strcmp(b->guid, FA_GUID) != 0) {
        logmsg(c, fmi2Error, "FMUstate is not a state of this FMU (%s)", FA_GUID);
        return fmi2Error;
    }
    snapshot_restore(c, &b->s);
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component comp, fmi2FMUstate *FMUstate)
{
    (void)comp;
    if (FMUstate) {
        free(*FMUstate);
        *FMUstate = NULL;
    }
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component comp, fmi2FMUstate FMUstate, size_t *size)
{
    (void)comp;
    (void)FMUstate;
    *size = sizeof(fa_state_blob);
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component comp, fmi2FMUstate FMUstate, fmi2Byte serializedState[], size_t size)
{
    Instance *c = (Instance *)comp;
    if (!FMUstate || size < sizeof(fa_state_blob)) {
        logmsg(c, fmi2Error, "size = %lu is too small for a serialized FMU state (%lu bytes)", (unsigned long)size,
               (unsigned long)sizeof(fa_state_blob));
        return fmi2Error;
    }
    memcpy(serializedState, FMUstate, sizeof(fa_state_blob));
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component comp, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate *FMUstate)
{
    Instance *c = (Instance *)comp;
    fa_state_blob *b;
    if (size != sizeof(fa_state_blob) || ((const fa_state_blob *)(const void *)serializedState)->magic != STATE_MAGIC
        || strncmp(((const fa_state_blob *)(const void *)serializedState)->guid, FA_GUID, 64) != 0) {
        logmsg(c, fmi2Error, "the serialized FMU state (%lu bytes) is not a state of this FMU build (%s)",
               (unsigned long)size, FA_GUID);
        return fmi2Error;
    }
    b = (fa_state_blob *)*FMUstate;
    if (!b) b = (fa_state_blob *)calloc(1, sizeof(fa_state_blob));
    if (!b) return fmi2Error;
    memcpy(b, serializedState, sizeof(fa_state_blob));
    *FMUstate = b;
    return fmi2OK;
}

#endif
