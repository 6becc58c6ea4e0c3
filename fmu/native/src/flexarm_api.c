/* Flat C entry points of the native solver, for tests (ctypes) and embedding: modes, counts, fields, products. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "flexarm_api.h"
#include "flexarm_engine.h"

static int make_config(const fa_api_config *a, fa_config *cfg, char *err)
{
    fa_params p;
    memcpy(&p, a->params, sizeof(p));
    return fa_config_init(cfg, &p, a->theta2, a->theta3, a->pinned, a->K1, a->root_twist, a->torsion, err);
}

FA_API int flexarm_api_version(void) { return FLEXARM_API_VERSION; }

FA_API int flexarm_count(const fa_api_config *a, int m, const double *omega, int *J, char *err)
{
    fa_config cfg;
    int i;
    if (make_config(a, &cfg, err)) return -1;
    for (i = 0; i < m; i++) J[i] = fa_count(&cfg, omega[i]);
    return 0;
}

FA_API int flexarm_det_h(const fa_api_config *a, int m, const double *omega, double *det, char *err)
{
    fa_config cfg;
    int i;
    if (make_config(a, &cfg, err)) return -1;
    for (i = 0; i < m; i++) {
        double lam, mu, kap;
        fa_wavenumbers(&cfg, omega[i], &lam, &mu, &kap);
        det[i] = fa_det_h(&cfg, omega[i], lam * cfg.p.L2 <= 2.5, mu * cfg.p.L3 <= 2.5);
    }
    return 0;
}

FA_API int flexarm_solve(const fa_api_config *a, const double *gauges, int static_correction, double *omega,
                         double *B, double *C, double *D, double *eta, char *err)
{
    fa_config cfg;
    fa_fields *m;
    fa_gauges g;
    int rc;
    if (make_config(a, &cfg, err)) return -1;
    memcpy(&g, gauges, sizeof(g));
    if (fa_check_gauges(&g, &cfg.p, err)) return -1;
    if (fa_solve_modes(&cfg, a->n_modes, &m, err)) return -1;
    memcpy(omega, m->omega, sizeof(double) * m->n);
    rc = fa_modal_model(m, &g, static_correction, B, C, D, eta, err);
    fa_fields_free(m);
    return rc;
}

FA_API int flexarm_fields(const fa_api_config *a, int which, int deriv, int np, const double *x, double *out,
                          char *err)
{
    fa_config cfg;
    fa_fields *m;
    int k, i;
    if (make_config(a, &cfg, err)) return -1;
    if (fa_solve_modes(&cfg, a->n_modes, &m, err)) return -1;
    for (k = 0; k < m->n; k++)
        for (i = 0; i < np; i++) out[k * np + i] = fa_field_value(m, k, which, x[i], deriv);
    fa_fields_free(m);
    return 0;
}

FA_API int flexarm_products(const fa_api_config *a, double *M, double *K, char *err)
{
    fa_config cfg;
    fa_fields *m;
    int rc;
    if (make_config(a, &cfg, err)) return -1;
    if (fa_solve_modes(&cfg, a->n_modes, &m, err)) return -1;
    rc = fa_inner_product(m, m, M) || fa_stiffness_product(m, m, K);
    fa_fields_free(m);
    return rc ? -1 : 0;
}

FA_API int flexarm_cross_product(const fa_api_config *a, const fa_api_config *b, double *P, char *err)
{
    fa_config ca, cb;
    fa_fields *ma, *mb;
    int rc;
    if (make_config(a, &ca, err) || make_config(b, &cb, err)) return -1;
    if (fa_solve_modes(&ca, a->n_modes, &ma, err)) return -1;
    if (fa_solve_modes(&cb, b->n_modes, &mb, err)) {
        fa_fields_free(ma);
        return -1;
    }
    rc = fa_inner_product(mb, ma, P); /* <b_i, a_j> with b's weights */
    fa_fields_free(ma);
    fa_fields_free(mb);
    return rc;
}

FA_API int flexarm_static_outputs(const fa_api_config *a, const double *gauges, double tau1, double tip_force,
                                  double *y, char *err)
{
    fa_config cfg;
    fa_fields *s;
    fa_gauges g;
    if (make_config(a, &cfg, err)) return -1;
    memcpy(&g, gauges, sizeof(g));
    if (fa_check_gauges(&g, &cfg.p, err)) return -1;
    if (fa_static_field(&cfg, tau1, tip_force, &s, err)) return -1;
    fa_output_matrix(s, &g, y);
    fa_fields_free(s);
    return 0;
}

/* y [FA_N_OUTPUTS x nl]: the outputs of the exact static solution under each load (one column per load). */
FA_API int flexarm_static_load_outputs(const fa_api_config *a, const double *gauges, int nl, const double *loads,
                                       double *y, char *err)
{
    fa_config cfg;
    fa_fields *s;
    fa_gauges g;
    fa_load *ld;
    int k;
    if (make_config(a, &cfg, err)) return -1;
    memcpy(&g, gauges, sizeof(g));
    if (fa_check_gauges(&g, &cfg.p, err)) return -1;
    ld = (fa_load *)malloc(sizeof(fa_load) * (nl > 0 ? nl : 1));
    if (!ld) return -1;
    for (k = 0; k < nl; k++) memcpy(&ld[k], loads + (size_t)k * FA_LOAD_SIZE, sizeof(fa_load));
    if (fa_static_fields(&cfg, ld, nl, &s, err)) {
        free(ld);
        return -1;
    }
    free(ld);
    fa_output_matrix(s, &g, y);
    fa_fields_free(s);
    return 0;
}

/* loads [FA_N_INPUTS x FA_LOAD_SIZE]: each input's unit load; rigid_field [5]: slope2, twist2, y3_root, slope3, tip. */
FA_API int flexarm_input_loads(const fa_api_config *a, double *loads, double *rigid_field, char *err)
{
    fa_config cfg;
    fa_load ld[FA_N_INPUTS];
    fa_rigid_field r;
    int k;
    if (make_config(a, &cfg, err)) return -1;
    fa_input_loads(&cfg, ld);
    for (k = 0; k < FA_N_INPUTS; k++) memcpy(loads + (size_t)k * FA_LOAD_SIZE, &ld[k], sizeof(fa_load));
    fa_rigid_rotation_field(&cfg, &r);
    rigid_field[0] = r.slope2;
    rigid_field[1] = r.twist2;
    rigid_field[2] = r.y3_root;
    rigid_field[3] = r.slope3;
    rigid_field[4] = r.tip;
    return 0;
}

/* Q [n_modes]: the virtual work of a load on each mode. */
FA_API int flexarm_generalized_force(const fa_api_config *a, const double *load, double *Q, char *err)
{
    fa_config cfg;
    fa_fields *m;
    fa_load ld;
    int rc;
    if (make_config(a, &cfg, err)) return -1;
    if (fa_solve_modes(&cfg, a->n_modes, &m, err)) return -1;
    memcpy(&ld, load, sizeof(ld));
    rc = fa_generalized_force(m, &ld, Q);
    if (rc) fa_format_error(err, "out of memory");
    fa_fields_free(m);
    return rc;
}

FA_API void flexarm_step_coefficients(int n, const double *omega, double zeta, double dt, double *out)
{
    fa_step_coefficients(n, omega, zeta, dt, out, out + n, out + 2 * n, out + 3 * n, out + 4 * n, out + 5 * n);
}

FA_API void flexarm_gauss_legendre(int n, double *t, double *w) { fa_gauss_legendre(n, t, w); }

/* ------------------------------------------------------------------ the engine (fmu/engine.py's ModalEngine) */

FA_API void *flexarm_engine_create(const fa_api_config *a, const double *gauges, int static_correction, double zeta,
                                   double grid_step, char *err)
{
    fa_config cfg;
    fa_spec spec;
    if (make_config(a, &cfg, err)) return NULL;
    memset(&spec, 0, sizeof(spec));
    spec.p = cfg.p;
    spec.pinned = cfg.pinned;
    spec.K1 = cfg.K1;
    spec.root_twist = cfg.root_twist;
    spec.torsion = cfg.torsion;
    spec.n_modes = a->n_modes;
    spec.static_correction = static_correction ? 1 : 0;
    memcpy(&spec.g, gauges, sizeof(spec.g));
    if (fa_check_gauges(&spec.g, &spec.p, err)) return NULL;
    return fa_engine_new(&spec, a->theta2, a->theta3, zeta, grid_step, err);
}

FA_API int flexarm_engine_move(void *e, double theta2, double theta3, char *err)
{
    return fa_engine_set_configuration((fa_engine *)e, theta2, theta3, err);
}

FA_API void flexarm_engine_step(void *e, double dt, const double *u, int has_ft, double alpha1_ft, double *y)
{
    const double *r = fa_engine_advance((fa_engine *)e, dt, u, has_ft, alpha1_ft);
    memcpy(y, r, sizeof(double) * FA_N_OUTPUTS);
}

FA_API void flexarm_engine_impulse(void *e, double delta_omega1, double elapsed)
{
    fa_engine_impulse((fa_engine *)e, delta_omega1, elapsed);
}

FA_API double flexarm_engine_joint_rate(void *e) { return fa_engine_joint_rate((const fa_engine *)e); }

FA_API void flexarm_engine_outputs(void *e, const double *u, double *y) { fa_engine_outputs((const fa_engine *)e, u, y); }

typedef char fa_motion_is_flat[sizeof(fa_motion) == FA_MOTION_STATE * sizeof(double) ? 1 : -1];
typedef char fa_step_loads_is_flat[sizeof(fa_step_loads) == 6 * sizeof(double) ? 1 : -1];

FA_API void flexarm_motion_init(double *state, double theta1, double theta2, double theta3)
{
    fa_motion m;
    fa_motion_init(&m, theta1, theta2, theta3);
    memcpy(state, &m, sizeof(m));
}

FA_API void flexarm_motion_step(double *state, int kind, double theta1, double theta2, double theta3, double dt,
                                double rate, double alpha, double *loads)
{
    fa_motion m;
    fa_step_loads ld;
    memcpy(&m, state, sizeof(m));
    if (kind == 0) fa_motion_samples(&m, theta1, theta2, theta3, dt, &ld);
    else fa_motion_derivatives(&m, theta1, theta2, theta3, dt, rate, alpha, &ld);
    memcpy(state, &m, sizeof(m));
    memcpy(loads, &ld, sizeof(ld));
}

/* x [2n], omega [n], cell index [2], energy, number of node solves, queued warnings (count). */
FA_API void flexarm_engine_info(void *ep, double *x, double *omega, int *cell, double *energy, int *solves,
                                int *nmessages)
{
    fa_engine *e = (fa_engine *)ep;
    memcpy(x, e->x, sizeof(double) * 2 * e->n);
    memcpy(omega, e->omega, sizeof(double) * e->n);
    cell[0] = e->ci;
    cell[1] = e->cj;
    *energy = fa_engine_energy(e);
    *solves = e->grid->solves;
    *nmessages = e->grid->nmessages;
}

FA_API void flexarm_engine_destroy(void *e) { fa_engine_free((fa_engine *)e); }
