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
/* The engine's outputs and inputs: the first ones of the modal model's (FA_N_OUTPUTS, FA_N_INPUTS) */
#define FA_ENGINE_N_OUTPUTS 6
#define FA_ENGINE_N_INPUTS 2

/* Everything the mode tables depend on (fmu.engine.ModelSpec). */
typedef struct {
    fa_params p;
    int pinned, root_twist, torsion, n_modes, static_correction;
    double K1;
    fa_gauges g;
} fa_spec;

typedef struct fa_node fa_node;
typedef struct fa_cell fa_cell;

/* Mode tables of one spec on a grid anchored at origin (fmu.engine.ModeGrid). */
typedef struct {
    fa_spec spec;
    double origin[2], step, lim2[2], lim3[2];
    int n, vsize;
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
    int n;
    double zeta, origin[2], grid_step;
    double *x;   /* [2n]: q, q' */
    double y[FA_ENGINE_N_OUTPUTS];
    double t2, t3, s[2];
    int ci, cj;
    double *vec; /* [vsize]: omega | B | C | D | eta */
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
void fa_engine_free(fa_engine *e);
int fa_engine_set_configuration(fa_engine *e, double theta2, double theta3, char *err);
const double *fa_engine_advance(fa_engine *e, double dt, double tau1, double tip_force);
void fa_engine_outputs(const fa_engine *e, double tau1, double tip_force, double *y);
double fa_engine_energy(const fa_engine *e);
/* Restore x, y, t2, t3, cell and dt (has_dt = 0: none). */
int fa_engine_set_state(fa_engine *e, const double *x, const double *y, double t2, double t3, int ci, int cj,
                        int has_dt, double dt, char *err);
/* Pop the oldest queued warning (caller frees), NULL when none. */
char *fa_grid_pop_message(fa_grid *g);

#ifdef __cplusplus
}
#endif
#endif
