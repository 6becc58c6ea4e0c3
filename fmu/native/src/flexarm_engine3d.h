/* The 3-D arm's engine in C: both planes on one mode grid, the coupled step, joint motion, outputs (fmu/engine3d.py). */
#ifndef FLEXARM_ENGINE3D_H
#define FLEXARM_ENGINE3D_H

#include "flexarm_engine.h"
#include "flexarm_vertical.h"

#ifdef __cplusplus
extern "C" {
#endif

/* inputs of the vertical model (modal.arm3d.VERTICAL_INPUTS): tau2, tau3, tip_force_axial, tip_force_normal,
   rotation2, rotation3, centripetal2, centripetal3, uniform_e2, uniform_n2, centrifugal_ee, centrifugal_en,
   centrifugal_nn */
#define FA3_NV_INPUTS 13
#define FA3_N_INPUTS (FA_N_INPUTS + FA3_NV_INPUTS)   /* 18: horizontal, then vertical */
#define FA3_N_OUTPUTS (FA_N_OUTPUTS + FV_N_OUTPUTS) /* 15 */
#define FA3_VIN FA_N_INPUTS                         /* VERTICAL_OFFSET_IN */
#define FA3_VOUT FA_N_OUTPUTS                       /* VERTICAL_OFFSET_OUT */
#define FA3_N_OUT3D 26                              /* fmu.engine3d.OUTPUTS_3D */
#define FA3_MAX_MODES 30                            /* per plane */

/* Everything the 3-D mode tables depend on (fmu.engine3d.Spec3D). h: the horizontal subsystem (its n_modes is
   n_horizontal, its gauges and static_correction serve both planes); vp: the in-plane parameters, EI2v/EI3v
   resolved; joints 2 and 3 (spring: 1, with K). */
typedef struct {
    fa_spec h;
    fv_params vp;
    int spring2, spring3, nv;
    double K2, K3;
} fa3_spec;

typedef struct fa3_ctx fa3_ctx;

/* Engine3D: the generic engine on the joint mode set (n = nh + nv) plus the coupling blocks of the current model. */
typedef struct {
    fa3_spec spec;
    fa_engine *e;
    fa3_ctx *ctx;
    int nh, nv, n;
    /* offsets in the node vector (fmu.engine3d._Layout3D): Gamma, G2, G3, H2, H3, V2, V3, C_h, C_v, Gamma2', Gamma3' */
    size_t off_gamma, off_g2, off_g3, off_h2, off_h3, off_v2, off_v3, off_ch, off_cv, off_f2, off_f3;
    double *work; /* the coupled step's F (n x 2n) and vectors, Q, the coefficient caches */
    /* Caches of what depends only on the current model (none of them is state: each is rebuilt from the model
       the same way when missed). rev changes whenever the model may have changed (configuration, state restore). */
    unsigned long rev;
    double *F, *Q;            /* F of the coupled step, Q = B u of the last step */
    int f_valid, q_valid;     /* F's key: rev, omega1, alpha1, w2, w3, a2, a3 */
    unsigned long f_rev, q_rev;
    double f_key[6];
    unsigned f_mask_h, f_mask_v; /* F's nonzero blocks per row plane: bit 0 .. 3 = columns q_h, q_v, q_h', q_v' */
    double *coef[2];             /* step coefficients (p00 p01 p10 p11 g0 g1, 6 n) at (rev, zeta, h), two slots */
    int coef_valid[2], coef_next;
    unsigned long coef_rev[2];
    double coef_zeta[2], coef_h[2];
} fa3_engine;

/* cos and sin of one angle, recomputed only when the angle changes (bitwise) */
typedef struct {
    double a, c, s;
    int valid;
} fa3_trig;

/* InPlaneMotion and its InPlaneLoads. */
typedef struct {
    double t2, t3, rate2, rate3, h;
} fa3_inplane;
typedef struct {
    double jump2, jump3, elapsed, alpha2, alpha3, alpha2_ft, alpha3_ft, omega2, omega3;
} fa3_inplane_loads;

/* Arm3DStepper. */
typedef struct {
    fa3_engine eng;
    fa_motion m1;
    fa3_inplane m23;
    double g;
    int joint_motion, second_order;
    double last_u[FA3_N_INPUTS], w1, rates23[2], refs[3], y[FA3_N_OUTPUTS];
    /* caches (not state): cos/sin of theta1 (input), theta1 (reference at the outputs' time), theta2, theta2 - theta3;
       the sag in the arm's plane (outward, up) per (model, theta2, theta3) */
    fa3_trig trig[4];
    int sag_valid;
    unsigned long sag_rev;
    double sag_t2, sag_t3, sag_plane[2];
} fa3_stepper;
/* doubles of the stepper's state besides the engine's x (fa3_stepper_get_state) */
#define FA3_STATE_EXTRA (FA_MOTION_STATE + 5 + FA3_N_INPUTS + 1 + 2 + 3 + FA3_N_OUTPUTS)

int fa3_spec_equal(const fa3_spec *a, const fa3_spec *b);
/* Set up the stepper (Arm3DStepper.__init__) at theta1, theta2, theta3 (the grid's origin); 0, or -1 with err. */
int fa3_stepper_init(fa3_stepper *s, const fa3_spec *spec, double theta1, double theta2, double theta3, double zeta,
                     double grid_step, double g, int joint_motion, int second_order, char *err);
void fa3_stepper_free(fa3_stepper *s);
/* One step (Arm3DStepper.step): in [15] = theta1, theta2, theta3, tau1, tau2, tau3, tip_force_x/y/z, omega1, alpha1,
   omega2, alpha2, omega3, alpha3; 0, or -1 with err (a configuration the solver cannot handle). */
int fa3_stepper_step(fa3_stepper *s, double dt, const double *in, char *err);
/* The OUTPUTS_3D at the current state, out [FA3_N_OUT3D] (s: its caches only are updated). */
void fa3_stepper_outputs(fa3_stepper *s, double *out);
/* Engine state (x, y, t2, t3, cell, dt) and the stepper's (FA3_STATE_EXTRA doubles). */
void fa3_stepper_get_extra(const fa3_stepper *s, double *extra);
void fa3_stepper_set_extra(fa3_stepper *s, const double *extra);
/* Frequencies of both planes [Hz], horizontal then vertical (n). */
void fa3_frequencies_hz(const fa3_engine *e, double *f);

/* Flat API (tests): a stepper from the 23 parameters, joints, counts and gauges. */
typedef struct {
    double params[FV_N_PARAMS]; /* EI2v, EI3v: 0 = equal to EI2, EI3 */
    double K1, K2, K3, gauges[6];
    int joint1, joint2, joint3, n_h, n_v, torsion, static_correction;
} fa3_api_config;

FA_API void *flexarm3d_create(const fa3_api_config *a, double theta1, double theta2, double theta3, double zeta,
                              double grid_step, double g, int joint_motion, int second_order, char *err);
FA_API int flexarm3d_step(void *s, double dt, const double *in, double *out, char *err);
FA_API void flexarm3d_outputs(void *s, double *out);
/* omega [n], the node vector of the current model [vsize] (NULL: skipped); returns vsize */
FA_API int flexarm3d_model(void *s, double *omega, double *vec);
FA_API void flexarm3d_state(void *s, double *x, double *energy, int *solves);
FA_API void flexarm3d_destroy(void *s);

#ifdef __cplusplus
}
#endif
#endif
