/* Exact in-plane (vertical) system modes of the two-link arm in C: a port of modal/vertical.py (gravity off). */
#ifndef FLEXARM_VERTICAL_H
#define FLEXARM_VERTICAL_H

#include "flexarm_modal.h"

#ifdef __cplusplus
extern "C" {
#endif

#define FV_SIZE 12     /* unknowns of H: 4 + 4 bending, 2 + 2 axial coefficients */
#define FV_MAX_DOFS 8  /* joint dofs of the planar frame: R0, Xc, Yc, Rc, R3, Ut, Wt, Rt */
#define FV_N_PARAMS 23 /* modal.ArmParameters.field_names(vertical=True) */
/* inputs (modal.vertical.VERTICAL_INPUT_NAMES): tau2, tau3, tip_force_axial, tip_force_normal */
#define FV_N_INPUTS 4
/* outputs (VERTICAL_OUTPUT_NAMES): tip_axial, tip_normal, theta2_elastic, theta3_elastic, strain_link2,
   strain_link3, shoulder_torque, elbow_torque */
#define FV_N_OUTPUTS 8
#define FV_MAX_HINGE_STIFFNESS 1e12 /* modal.joints.MAX_HINGE_STIFFNESS */
/* the fields of fv_field_value */
#define FV_W2 0
#define FV_U2 1
#define FV_W3 2
#define FV_U3 3

/* Parameters: the 15 horizontal ones (modal.ArmParameters' order), then the vertical ones. EI2v and EI3v are the
   resolved in-plane rigidities (ArmParameters.in_plane_rigidities(): None there means EI2, EI3). */
typedef struct {
    fa_params h;
    double EI2v, EI3v, EA2, EA3, Icv, Itipv, J2, J3;
} fv_params;

/* One configuration (modal.vertical.VerticalFrequencyEquation): parameters, elbow angle, joints 2 and 3. */
typedef struct {
    fv_params p;
    double theta3, K2, K3;
    int spring2, spring3; /* 1: SpringHinge(K), 0: Clamped() */
    /* derived */
    double c, s, EI2, EI3;
    int nd, n_rigid;
    /* joint dofs -> member end values: link-2 bending (w, w' at 0 and L), link-2 axial (u at 0, L), link 3 */
    double T2b[4][FV_MAX_DOFS], T2a[2][FV_MAX_DOFS], T3b[4][FV_MAX_DOFS], T3a[2][FV_MAX_DOFS];
    double lmass[FV_MAX_DOFS * FV_MAX_DOFS], lstiff[FV_MAX_DOFS * FV_MAX_DOFS];
    double a2, a3, k2, k3; /* lambda = a2 sqrt(w), mu = a3 sqrt(w), k_i = k_i w */
} fv_config;

/* Polynomial particular solutions of a loaded field (ascending coefficients): w2, w3 (x^0..x^5), u2, u3 (x^0..x^3). */
#define FV_POLYW 6
#define FV_POLYU 4
#define FV_NPOLY (2 * FV_POLYW + 2 * FV_POLYU)

/* A load on the in-plane subsystem (modal.vertical_loads.VerticalLoad, its fields in order): distributed forces
   along n_i (p) and e_i (a), value at the root and slope [N/m, N/m^2]; the elbow body's force (F_e2, F_n2) and
   couple; couples on link 3's root (rotor J3) and on the shoulder hub (J2); the tip body's force (F_axial, F_normal)
   and couple; the joint torques. */
typedef struct {
    double p2[2], p3[2], a2[2], a3[2], elbow_force[2], elbow_moment, rotor3_moment, hub2_moment, tip_force[2],
        tip_moment, tau2, tau3;
} fv_load;
#define FV_LOAD_SIZE 18 /* doubles in an fv_load */
/* The unit loads of modal.vertical_loads.inplane_unit_loads, in UNIT_LOAD_NAMES order: rotation2, rotation3,
   centripetal2, centripetal3, uniform_e2, uniform_n2, centrifugal_ee, centrifugal_en, centrifugal_nn. */
#define FV_N_UNIT_LOADS 9

/* n in-plane fields of one configuration (modes, or static solutions). */
typedef struct {
    fv_config cfg;
    int n;
    double *omega;                /* [n] circular frequencies [rad/s] */
    double *lam, *mu, *kx2, *kx3; /* [n] wavenumbers at each field's basis frequency (a cluster's mean) */
    double *coef;                 /* [n * FV_SIZE] */
    unsigned char *ser2, *ser3;   /* [n] series bending basis on links 2, 3 */
    double *poly;                 /* [n * FV_NPOLY] or NULL: particular solutions added to w2, w3, u2, u3 */
} fv_fields;

/* Samples for the inner products: values at nq Gauss-Legendre nodes and the end values. */
typedef struct {
    int n, nq;
    double *w2, *w2xx, *w3, *w3xx, *u2, *u2x, *u3, *u3x; /* [n * nq] */
    double *points; /* [8 * n]: w3(L3), u3(L3), w2(L2), u2(L2), w2'(L2), w3'(L3), w2'(0), w3'(0) */
} fv_samples;

/* Validate and set up; 0, or -1 with a message naming the variable, its value and the accepted range. */
int fv_check_params(const fv_params *p, char *err);
int fv_config_init(fv_config *cfg, const fv_params *p, double theta3, int spring2, double K2, int spring3, double K3,
                   char *err);

/* The frequency equation. */
void fv_wavenumbers(const fv_config *cfg, double omega, double *lam, double *mu, double *k2, double *k3);
void fv_series_masks(const fv_config *cfg, double omega, int *s2, int *s3);
/* H (FV_SIZE x FV_SIZE, row-major); equilibrate: rows, then columns by their largest magnitude; col (optional,
   [FV_SIZE]) receives the column scales (1 where not equilibrated). */
void fv_h_matrix(const fv_config *cfg, double omega, int s2, int s3, int equilibrate, double *H, double *col);
double fv_det_h(const fv_config *cfg, double omega, int s2, int s3);
int fv_dynamic_stiffness(const fv_config *cfg, double omega, double *K); /* nd x nd; -1 on a member pole */
int fv_count(const fv_config *cfg, double omega);
double fv_frequency_scale(const fv_config *cfg);
/* Right-hand side of the unequilibrated H v = rhs for the point loads u = (tau2, tau3, F_axial, F_normal). */
void fv_load_vector(const fv_config *cfg, const double *u, double *rhs);

/* Fields. */
fv_fields *fv_fields_new(const fv_config *cfg, int n);
void fv_fields_free(fv_fields *f);
int fv_solve_modes(const fv_config *cfg, int n_modes, fv_fields **out, char *err);
/* Exact fields at circular frequency omega (0: statics) under nl point loads u [nl x FV_N_INPUTS]. */
int fv_forced_fields(const fv_config *cfg, double omega, const double *u, int nl, fv_fields **out, char *err);
/* Exact fields (homogeneous link solutions plus polynomial particular solutions) under nl general loads at omega
   (0: statics, every spring hinge with K > 0; else not a natural frequency): modal.vertical_loads.
   vertical_forced_fields. */
int fv_loaded_fields(const fv_config *cfg, double omega, const fv_load *loads, int nl, fv_fields **out, char *err);
void fv_unit_loads(const fv_config *cfg, fv_load *loads); /* [FV_N_UNIT_LOADS] */
/* Virtual work of a load on each field (modal.vertical_loads.vertical_generalized_force); Q [f->n]; -1 out of
   memory. */
int fv_generalized_force(const fv_fields *f, const fv_load *ld, double *Q);
/* derivative `deriv` (0..4) of field `which` (FV_W2, FV_U2, FV_W3, FV_U3) of field k at x (clipped to the link). */
double fv_field_value(const fv_fields *f, int k, int which, double x, int deriv);
int fv_n_quad(const fv_fields *f);
int fv_samples_compute(const fv_fields *f, int nq, fv_samples *s);
void fv_samples_free(fv_samples *s);
/* M[i * b->n + j] = <a_i, b_j>, K = [a_i, b_j] with a's configuration weights (docs/model.md 10.4). */
int fv_inner_product(const fv_fields *a, const fv_fields *b, double *M);
int fv_stiffness_product(const fv_fields *a, const fv_fields *b, double *K);

/* Outputs per unit coordinate, C [FV_N_OUTPUTS x f->n] (VerticalFieldSet.outputs). */
void fv_output_matrix(const fv_fields *f, const fa_gauges *g, double *C);
/* The modal model (VerticalModalModel): B [n x FV_N_INPUTS], C [FV_N_OUTPUTS x n], D [FV_N_OUTPUTS x FV_N_INPUTS];
   D = 0 without the static correction or with a free hinge. */
int fv_modal_model(const fv_fields *modes, const fa_gauges *g, int static_correction, double *B, double *C, double *D,
                   char *err);

/* ------------------------------------------------------------------ flat API (ctypes, embedding) */

#define FLEXARM_VERTICAL_API_VERSION 1

/* A configuration: the 23 parameters (EI2v, EI3v resolved), theta3 [rad], joints (spring: 1, K [N m/rad]),
   the number of modes. */
typedef struct {
    double params[FV_N_PARAMS];
    double theta3, K2, K3;
    int spring2, spring3, n_modes;
} fv_api_config;

FA_API int flexarm_vertical_api_version(void);
FA_API int flexarm_vertical_count(const fv_api_config *a, int m, const double *omega, int *J, char *err);
FA_API int flexarm_vertical_det_h(const fv_api_config *a, int m, const double *omega, double *det, char *err);
/* omega [n], B [n x 4], C [8 x n], D [8 x 4]; gauges [6] as fa_gauges (x2, r2, x3, r3, x2_shear, r2_shear). */
FA_API int flexarm_vertical_solve(const fv_api_config *a, const double *gauges, int static_correction, double *omega,
                                  double *B, double *C, double *D, char *err);
/* out [n x np]: derivative deriv (0..4) of field which (0 w2, 1 u2, 2 w3, 3 u3) of each mode at the points x. */
FA_API int flexarm_vertical_fields(const fv_api_config *a, int which, int deriv, int np, const double *x, double *out,
                                   char *err);
FA_API int flexarm_vertical_products(const fv_api_config *a, double *M, double *K, char *err);
/* M = <b_i, a_j>, K = [b_i, a_j] [b.n x a.n], with b's weights: the state-transfer projection from a to b. */
FA_API int flexarm_vertical_cross_products(const fv_api_config *a, const fv_api_config *b, double *M, double *K,
                                           char *err);
/* y [8 x nl]: outputs of the exact static deflection under each row of u [nl x 4] (tau2, tau3, F_axial, F_normal). */
FA_API int flexarm_vertical_static_outputs(const fv_api_config *a, const double *gauges, int nl, const double *u,
                                           double *y, char *err);

/* loads [FV_N_UNIT_LOADS x FV_LOAD_SIZE]: inplane_unit_loads (the joints are checked, the loads do not depend on
   them). */
FA_API int flexarm_vertical_unit_loads(const fv_api_config *a, double *loads, char *err);
/* y [8 x nl]: the outputs of the exact solution at omega (0: statics) under each of nl loads [nl x FV_LOAD_SIZE]. */
FA_API int flexarm_vertical_load_outputs(const fv_api_config *a, const double *gauges, double omega, int nl,
                                         const double *loads, double *y, char *err);
/* out [nl x np]: derivative deriv (0..4) of field which (0 w2, 1 u2, 2 w3, 3 u3) of those solutions at x. */
FA_API int flexarm_vertical_load_fields(const fv_api_config *a, double omega, int nl, const double *loads, int which,
                                        int deriv, int np, const double *x, double *out, char *err);
/* Q [n_modes]: the virtual work of a load [FV_LOAD_SIZE] on each mode. */
FA_API int flexarm_vertical_generalized_force(const fv_api_config *a, const double *load, double *Q, char *err);

#ifdef __cplusplus
}
#endif
#endif
