/* Exact horizontal system modes of the two-link flexible arm in C: a port of the Python package modal/. */
#ifndef FLEXARM_MODAL_H
#define FLEXARM_MODAL_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Exported entry points of the test/embedding API (the FMI functions are exported by fmi2Functions.h). */
#if defined(_WIN32)
#define FA_API __declspec(dllexport)
#else
#define FA_API __attribute__((visibility("default")))
#endif

#define FA_MAX_SIZE 11  /* unknowns of H: 4 + 4 bending, 2 torsion, theta1 */
#define FA_MAX_DOFS 6   /* joint dofs of the dynamic stiffness: theta1, w_e, r2, t2, w_t, r_t */
/* outputs (modal.response.OUTPUT_NAMES): tip_deflection, theta1_elastic, strain_link2, strain_link3,
   shear_strain_link2, joint1_reaction_torque, tip_deflection_elastic */
#define FA_N_OUTPUTS 7
/* inputs (modal.response.INPUT_NAMES): tau1, tip_force, alpha1, coriolis2 = omega1 theta2', coriolis3 = omega1 theta3' */
#define FA_N_INPUTS 5
#define FA_POLY2 6 /* coefficients of the particular solutions: y2, y3 (x^0..x^5), T2 (x^0..x^2) */
#define FA_POLY3 6
#define FA_POLYT 3
#define FA_NPOLY (FA_POLY2 + FA_POLY3 + FA_POLYT)
#define FA_MAX_MODES 60
#define FA_N_PARAMS 15
#define FA_SIN_THETA2_MIN 1e-3
#define FA_MAX_DAMPING_RATIO 10.0
#define FA_ERRLEN 512
#define FA_CLUSTER_RTOL 1e-7 /* roots closer than this (relative) form a cluster whose shapes are found together */

/* Physical parameters, SI units, the order of modal.ArmParameters' fields. */
typedef struct {
    double L2, L3, rho2, rho3, Mc, Mtip, Ic, Itip, J1, EI2, EI3, GJ2, b2, Jc0, Jc_sin2;
} fa_params;

/* Strain-gauge positions [m from the link's root] and distances from the neutral axis [m] (modal.response.Gauges). */
typedef struct {
    double x2, r2, x3, r3, x2_shear, r2_shear;
} fa_gauges;

/* One configuration: parameters, angles, joint model, torsion, and the derived layout of H and K. */
typedef struct {
    fa_params p;
    double theta2, theta3, K1;
    int pinned, root_twist, torsion;
    /* derived */
    double c, s, s2, c2, Jc;
    int size, ia, ib, ic, it, row_tau1, row_tip;
    int nd;
    double T2b[4][FA_MAX_DOFS], T3b[4][FA_MAX_DOFS], Tt[2][FA_MAX_DOFS];
    double lmass[FA_MAX_DOFS], lstiff[FA_MAX_DOFS];
    double a2, a3, at;
} fa_config;

/* A set of n deflection fields (modes, or static solutions) of one configuration. */
typedef struct {
    fa_config cfg;
    int n;
    double *omega;        /* [n] circular frequencies [rad/s] */
    double *coef;         /* [n * FA_MAX_SIZE] basis coefficients */
    unsigned char *ser2;  /* [n] series basis on link 2 */
    unsigned char *ser3;  /* [n] series basis on link 3 */
    double *lam, *mu, *kap;
    /* [n * FA_NPOLY] or NULL: polynomial particular solutions added to y2, y3, T2 (ascending coefficients;
       modal.loads.LoadedFieldSet) */
    double *poly;
} fa_fields;

/* A load on the horizontal subsystem (modal.loads.Load): distributed forces q(x) = q[0] + q[1] x on links 2 and
   3 [N/m, N/m^2], a uniform distributed torque m2 on link 2, point loads on the elbow and tip bodies, the joint
   torque (pinned joint only). */
typedef struct {
    double q2[2], q3[2], m2, elbow_force, elbow_moment, elbow_torque, tip_force, tip_moment, tau1;
} fa_load;
#define FA_LOAD_SIZE 11 /* doubles in an fa_load, in the order above */

/* The displacement of a unit joint-1 rotation (modal.loads.RigidField): y2 = slope2 x2, T2 = twist2,
   y3 = y3_root + slope3 x3; tip = y3_root + slope3 L3. */
typedef struct {
    double slope2, twist2, y3_root, slope3, tip;
} fa_rigid_field;

/* Samples of fields for the inner products: values at nq Gauss-Legendre nodes, and end values. */
typedef struct {
    int n, nq;
    double *y2, *y2xx, *y3, *y3xx, *t2, *t2x; /* [n * nq] */
    double *points; /* [6 * n]: y2(L2), y2'(L2), y3(L3), y3'(L3), T2(L2), theta1 */
} fa_samples;

/* Validate and set up a configuration; returns 0, or -1 with a message naming the variable, value and range. */
int fa_config_init(fa_config *cfg, const fa_params *p, double theta2, double theta3, int pinned, double K1,
                   int root_twist, int torsion, char *err);
int fa_check_params(const fa_params *p, char *err);
int fa_check_gauges(const fa_gauges *g, const fa_params *p, char *err);

/* The frequency equation. */
void fa_wavenumbers(const fa_config *cfg, double omega, double *lam, double *mu, double *kap);
void fa_h_matrix(const fa_config *cfg, double omega, int ser2, int ser3, int equilibrate, double *H);
double fa_det_h(const fa_config *cfg, double omega, int ser2, int ser3);
int fa_dynamic_stiffness(const fa_config *cfg, double omega, double *K);
int fa_count(const fa_config *cfg, double omega);
int fa_isolate(const fa_config *cfg, const int *ks, int nk, double *lo, double *hi, int *mult, char *err);
/* k: the root's number, for count bisection where det H shows no sign change (<= 0: none). */
int fa_polish(const fa_config *cfg, double lo, double hi, int k, double *root, char *err);
int fa_bisect(const fa_config *cfg, double lo, double hi, int k, double *root, char *err);

/* Fields. */
fa_fields *fa_fields_new(const fa_config *cfg, int n);
void fa_fields_free(fa_fields *f);
int fa_solve_modes(const fa_config *cfg, int n_modes, fa_fields **out, char *err);
int fa_static_field(const fa_config *cfg, double tau1, double tip_force, fa_fields **out, char *err);
/* Exact static solutions (omega = 0) under each of nl loads, one field each (modal.loads.forced_fields). */
int fa_static_fields(const fa_config *cfg, const fa_load *loads, int nl, fa_fields **out, char *err);

/* Loads of the rigid-body motion (modal/loads.py). */
void fa_rigid_rotation_field(const fa_config *cfg, fa_rigid_field *r);
void fa_rigid_rotation_load(const fa_config *cfg, fa_load *ld);
void fa_coriolis_loads(const fa_config *cfg, fa_load *per_theta2, fa_load *per_theta3);
/* The unit load of each input, in FA_N_INPUTS order (modal.response.input_loads). */
void fa_input_loads(const fa_config *cfg, fa_load *loads);
/* Virtual work of a load on each field (modal.loads.generalized_force); Q [f->n]. Returns 0, -1 out of memory. */
int fa_generalized_force(const fa_fields *f, const fa_load *ld, double *Q);
/* derivative `deriv` of field `which` (0: y2, 1: y3, 2: T2) of field k at x. */
double fa_field_value(const fa_fields *f, int k, int which, double x, int deriv);
double fa_theta1(const fa_fields *f, int k);
int fa_n_quad(const fa_fields *f);
int fa_samples_compute(const fa_fields *f, int nq, fa_samples *s);
void fa_samples_free(fa_samples *s);
/* M[i * b->n + j] = <a_i, b_j> with a's configuration weights (Eq. (37)). */
int fa_inner_product(const fa_fields *a, const fa_fields *b, double *M);
int fa_stiffness_product(const fa_fields *a, const fa_fields *b, double *K);

/* The modal model of a mode set: B [n x FA_N_INPUTS], C [FA_N_OUTPUTS x n], D [FA_N_OUTPUTS x FA_N_INPUTS]
   (row-major), eta(L2) [n]. */
int fa_modal_model(const fa_fields *modes, const fa_gauges *g, int static_correction, double *B, double *C,
                   double *D, double *eta, char *err);
/* C [FA_N_OUTPUTS x f->n] */
void fa_output_matrix(const fa_fields *f, const fa_gauges *g, double *C);

/* Exact ZOH step per mode: q+ = p00 q + p01 dq + g0 Q, dq+ = p10 q + p11 dq + g1 Q (fmu.engine.step_coefficients). */
void fa_step_coefficients(int n, const double *omega, double zeta, double dt, double *p00, double *p01,
                          double *p10, double *p11, double *g0, double *g1);

/* Small dense linear algebra (row-major, n <= 64). */
int fa_lu(double *A, int n, int *piv); /* returns sign of the permutation, 0 if singular */
void fa_lu_solve(const double *LU, int n, const int *piv, double *b);
void fa_svd_jacobi(double *A, int n, double *sigma, double *V); /* A overwritten; sigma descending, V columns */
void fa_eigh_jacobi(double *A, int n, double *evals, double *V); /* ascending, V columns */
void fa_gauss_legendre(int n, double *t, double *w);

void fa_format_error(char *err, const char *fmt, ...);
void fa_repr(double x, char *out); /* out: >= 32 chars */

#ifdef __cplusplus
}
#endif
#endif
