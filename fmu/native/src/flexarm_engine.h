/* The FMU's modal engine in C: lazily solved configuration grid, state transport, exact steps (port of fmu/engine.py). */
#ifndef FLEXARM_ENGINE_H
#define FLEXARM_ENGINE_H

#include "flexarm_modal.h"

#ifdef __cplusplus
extern "C" {
#endif

#define FA_MAX_NODES 4096
#define FA_GRID_BUDGET (64.0 * 1024 * 1024) /* bytes of cached nodes and cells per instance */
#define FA_AMBIGUOUS_OVERLAP 0.5
#define FA_MAX_MESSAGES 32
/* The engine's outputs and inputs: the modal model's (modal.response.OUTPUT_NAMES, INPUT_NAMES) */
#define FA_ENGINE_N_OUTPUTS FA_N_OUTPUTS
#define FA_ENGINE_N_INPUTS FA_N_INPUTS
#define FA_ENGINE_MAX_OUTPUTS 32 /* outputs of any model on the grid (the 3-D engine has 15) */
#define FA_ALPHA1 2 /* index of alpha1 among the inputs */
/* A node's packed vector [omega | B (n x 5) | C (7 x n) | D (7 x 5) | eta(L2)] (fmu.engine._Layout) */
#define FA_VEC_B(n) (n)
#define FA_VEC_C(n) ((n) + FA_N_INPUTS * (n))
#define FA_VEC_D(n) ((n) + (FA_N_INPUTS + FA_N_OUTPUTS) * (n))
#define FA_VEC_ETA(n) ((n) + (FA_N_INPUTS + FA_N_OUTPUTS) * (n) + FA_N_INPUTS * FA_N_OUTPUTS)
#define FA_VEC_SIZE(n) (FA_VEC_ETA(n) + (n))

/* Everything the mode tables depend on (fmu.engine.ModelSpec). */
typedef struct {
    fa_params p;
    int pinned, root_twist, torsion, n_modes, static_correction;
    double K1;
    fa_gauges g;
} fa_spec;

typedef struct fa_node fa_node;
typedef struct fa_cell fa_cell;

/* What the grid needs of a model (fmu.engine.ModelSpec.solve_node / make_layout): the node solve, the modes' cross
   inner products, the sign multiplier of the packed vector. The packed vector starts, for every model, with
   [omega (n) | B (n x ni) | C (no x n) | D (no x ni) | eta (n)]; a model may append more (vsize). */
typedef struct {
    /* modes and the packed vector vec [vsize] at (theta2, theta3); 0, or -1 with err set */
    int (*solve)(void *ctx, double theta2, double theta3, void **modes, double *vec, char *err);
    void (*free_modes)(void *modes);
    /* P[i * n + j] = <a_i, b_j> with a's weights; 0, or -1 out of memory */
    int (*inner)(const void *a, const void *b, double *P);
    /* multiply vec by the sign multiplier of the mode signs sigma [n] (B rows, C columns, eta, the rest) */
    void (*sign)(void *ctx, double *vec, const double *sigma);
} fa_model_ops;

/* A model on the grid: its operations and context (owned by the caller, alive as long as the engine) and sizes. */
typedef struct {
    const fa_model_ops *ops;
    void *ctx;
    int n, ni, no, vsize;
} fa_model;

/* Mode tables of one spec on a grid anchored at origin (fmu.engine.ModeGrid). */
typedef struct {
    fa_spec spec; /* the horizontal subsystem's (its joint sets the theta2 limits, Jc_sin2 the transport) */
    fa_model model;
    double origin[2], step, lim2[2], lim3[2];
    int n, vsize, ni, no;
    fa_node **nodes;
    fa_cell **cells;
    int nnodes, ncells, solves;
    /* warnings queued once each, drained by the FMU */
    char *messages[FA_MAX_MESSAGES];
    int nmessages;
    unsigned long warned[256];
    int nwarned;
    char err[FA_ERRLEN];
} fa_grid;

/* Modal state and stepping (fmu.engine.ModalEngine). */
typedef struct {
    fa_grid *grid;
    int n, ni, no; /* modes, inputs, outputs */
    double zeta, origin[2], grid_step;
    double *x;   /* [2n]: q, q' */
    double y[FA_ENGINE_MAX_OUTPUTS];
    double t2, t3, s[2];
    int ci, cj;
    double *vec; /* [vsize]: omega | B | C | D | eta (| the model's extra blocks) */
    double *omega, *B, *C, *D, *eta;
    int positive, have_M;
    double dt;
    double *coef; /* [6n]: p00 p01 p10 p11 g0 g1 */
    double *work; /* scratch */
} fa_engine;

int fa_spec_equal(const fa_spec *a, const fa_spec *b);
void fa_theta2_limits(int pinned, double *lo, double *hi);

/* A new engine at (theta2, theta3), the grid's origin; NULL with err set on failure. */
fa_engine *fa_engine_new(const fa_spec *spec, double theta2, double theta3, double zeta, double grid_step, char *err);
/* The same for another model (spec: the horizontal subsystem's, for the theta2 limits and Jc_sin2). */
fa_engine *fa_engine_new_model(const fa_spec *spec, const fa_model *model, double theta2, double theta3, double zeta,
                               double grid_step, char *err);
void fa_engine_free(fa_engine *e);
/* A new engine for spec (same n_modes; e.g. another K1: other modes) anchored at e's configuration, e's modal state
   carried by the Eq. (37) projection onto the new modes (fmu.engine.ModalEngine.retuned); NULL with err set. */
fa_engine *fa_engine_retune(fa_engine *e, const fa_spec *spec, char *err);
int fa_engine_set_configuration(fa_engine *e, double theta2, double theta3, char *err);
/* Advance exactly over dt with the inputs u [ni] held (fmu.engine.ModalEngine.advance); with has_ft the
   outputs' feedthrough uses the joint-1 acceleration alpha1_ft instead of u[FA_ALPHA1]. */
const double *fa_engine_advance(fa_engine *e, double dt, const double *u, int has_ft, double alpha1_ft);
/* A jump of the joint-1 reference rate `elapsed` seconds ago (ModalEngine.impulse). */
void fa_engine_impulse(fa_engine *e, double delta_omega1, double elapsed);
void fa_engine_outputs(const fa_engine *e, const double *u, double *y);
/* Rate of the elastic joint rotation, C[theta1_elastic] q' (ModalEngine.joint_rate). */
double fa_engine_joint_rate(const fa_engine *e);
/* Tip velocity c q' and acceleration c q'' (c = C[tip_deflection], q'' = B u - 2 zeta w q' - w^2 q with the inputs u
   [FA_N_INPUTS] of the step) (ModalEngine.tip_rates). */
void fa_engine_tip_rates(const fa_engine *e, const double *u, double *velocity, double *acceleration);
double fa_engine_energy(const fa_engine *e);
/* Restore x, y, t2, t3, cell and dt (has_dt = 0: none). */
int fa_engine_set_state(fa_engine *e, const double *x, const double *y, double t2, double t3, int ci, int cj,
                        int has_dt, double dt, char *err);
/* Pop the oldest queued warning (caller frees), NULL when none. */
char *fa_grid_pop_message(fa_grid *g);

/* The joint-1 reference motion (fmu.engine.Joint1Motion) and what it gives for one step (StepLoads). */
typedef struct {
    double theta, rate, h, t2, t3, theta_end, rate_end;
} fa_motion;
#define FA_MOTION_STATE 7 /* doubles of an fa_motion, in get_state's order */

typedef struct {
    double impulse, elapsed, alpha1, alpha1_feedthrough, coriolis2, coriolis3;
} fa_step_loads;

void fa_motion_init(fa_motion *m, double theta1, double theta2, double theta3);
/* From the samples of theta1 (and theta2, theta3) at the start of the step [t, t + dt]. */
void fa_motion_samples(fa_motion *m, double theta1, double theta2, double theta3, double dt, fa_step_loads *ld);
/* From theta1 with its rate (and acceleration) at t given by the host (input derivatives, or omega1/alpha1). */
void fa_motion_derivatives(fa_motion *m, double theta1, double theta2, double theta3, double dt, double rate,
                           double alpha, fa_step_loads *ld);

#ifdef __cplusplus
}
#endif
#endif
