/* Declarations of the flat C API of the native solver (flexarm_api.c), used by tests and embedders. */
#ifndef FLEXARM_API_H
#define FLEXARM_API_H

#include "flexarm_modal.h"

#ifdef __cplusplus
extern "C" {
#endif

#define FLEXARM_API_VERSION 3

/* A configuration: the 15 parameters in modal.ArmParameters' field order, angles [rad], joint, torsion, mode count. */
typedef struct {
    double params[FA_N_PARAMS];
    double theta2, theta3, K1;
    int pinned, root_twist, torsion, n_modes;
} fa_api_config;

FA_API int flexarm_api_version(void);
FA_API int flexarm_count(const fa_api_config *a, int m, const double *omega, int *J, char *err);
FA_API int flexarm_det_h(const fa_api_config *a, int m, const double *omega, double *det, char *err);
FA_API int flexarm_solve(const fa_api_config *a, const double *gauges, int static_correction, double *omega,
                         double *B, double *C, double *D, double *eta, char *err);
FA_API int flexarm_fields(const fa_api_config *a, int which, int deriv, int np, const double *x, double *out,
                          char *err);
FA_API int flexarm_products(const fa_api_config *a, double *M, double *K, char *err);
FA_API int flexarm_cross_product(const fa_api_config *a, const fa_api_config *b, double *P, char *err);
FA_API int flexarm_static_outputs(const fa_api_config *a, const double *gauges, double tau1, double tip_force,
                                  double *y, char *err);
/* Loads as FA_LOAD_SIZE doubles each (fa_load's order: q2[0], q2[1], q3[0], q3[1], m2, elbow_force, elbow_moment,
   elbow_torque, tip_force, tip_moment, tau1). */
FA_API int flexarm_static_load_outputs(const fa_api_config *a, const double *gauges, int nl, const double *loads,
                                       double *y, char *err);
FA_API int flexarm_input_loads(const fa_api_config *a, double *loads, double *rigid_field, char *err);
FA_API int flexarm_generalized_force(const fa_api_config *a, const double *load, double *Q, char *err);
FA_API void flexarm_step_coefficients(int n, const double *omega, double zeta, double dt, double *out);
FA_API void flexarm_gauss_legendre(int n, double *t, double *w);
FA_API void *flexarm_engine_create(const fa_api_config *a, const double *gauges, int static_correction, double zeta,
                                   double grid_step, char *err);
FA_API int flexarm_engine_move(void *e, double theta2, double theta3, char *err);
/* u [FA_N_INPUTS]; y [FA_N_OUTPUTS] */
FA_API void flexarm_engine_step(void *e, double dt, const double *u, int has_ft, double alpha1_ft, double *y);
FA_API void flexarm_engine_impulse(void *e, double delta_omega1, double elapsed);
FA_API double flexarm_engine_joint_rate(void *e);
FA_API void flexarm_engine_outputs(void *e, const double *u, double *y);
/* The joint-1 motion bookkeeping on a state of FA_MOTION_STATE doubles: kind 0 = samples, 1 = derivatives;
   loads [6]: impulse, elapsed, alpha1, alpha1_feedthrough, coriolis2, coriolis3. */
FA_API void flexarm_motion_init(double *state, double theta1, double theta2, double theta3);
FA_API void flexarm_motion_step(double *state, int kind, double theta1, double theta2, double theta3, double dt,
                                double rate, double alpha, double *loads);
FA_API void flexarm_engine_info(void *e, double *x, double *omega, int *cell, double *energy, int *solves,
                                int *nmessages);
FA_API void flexarm_engine_destroy(void *e);

#ifdef __cplusplus
}
#endif
#endif
