/* Exact in-plane (vertical) modes of the arm in C: H(omega), the planar frame's Wittrick-Williams count, roots,
   shapes, inner products, output maps and statics (port of modal/vertical.py, gravity off). The bases, member
   stiffnesses, inertia count, root isolation/polishing and Rayleigh-Ritz are flexarm_modal.c's (flexarm_linalg.h). */
#include "flexarm_vertical.h"

#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "flexarm_linalg.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

#define EPS DBL_EPSILON
#define SERIES_LIMIT 2.5

/* an fv_params is FV_N_PARAMS consecutive doubles (the flat API copies it as such) */
typedef char fv_params_is_flat[sizeof(fv_params) == FV_N_PARAMS * sizeof(double) ? 1 : -1];
typedef char fv_load_is_flat[sizeof(fv_load) == FV_LOAD_SIZE * sizeof(double) ? 1 : -1];

/* ------------------------------------------------------------------ validation, configuration */

int fv_check_params(const fv_params *p, char *err)
{
    if (fa_check_params(&p->h, err)) return -1;
    if (fa_check_positive("EA2", p->EA2, err) || fa_check_positive("EA3", p->EA3, err)
        || fa_check_nonnegative("Icv", p->Icv, err) || fa_check_nonnegative("Itipv", p->Itipv, err)
        || fa_check_nonnegative("J2", p->J2, err) || fa_check_nonnegative("J3", p->J3, err)
        || fa_check_positive("EI2v", p->EI2v, err) || fa_check_positive("EI3v", p->EI3v, err))
        return -1;
    return 0;
}

static int check_joint(const char *flag, int spring, const char *kname, double K, char *err)
{
    if (spring != 0 && spring != 1) {
        fa_format_error(err, "%s = %d is not allowed: it must be 0 (Clamped) or 1 (SpringHinge)", flag, spring);
        return -1;
    }
    if (spring && (fa_check_nonnegative(kname, K, err)
                   || fa_check_range(kname, K, 0.0, FV_MAX_HINGE_STIFFNESS, "N m/rad", err)))
        return -1;
    return 0;
}

int fv_config_init(fv_config *cfg, const fv_params *p, double theta3, int spring2, double K2, int spring3, double K3,
                   char *err)
{
    int nd = 0, dR0 = -1, dXc, dYc, dRc, dR3 = -1, dUt, dWt, dRt, r3;
    memset(cfg, 0, sizeof(*cfg));
    if (fv_check_params(p, err)) return -1;
    if (check_joint("spring2", spring2, "K2", K2, err) || check_joint("spring3", spring3, "K3", K3, err)) return -1;
    if (fa_check_range("theta3", theta3, -M_PI, M_PI, "rad", err)) return -1;
    cfg->p = *p;
    cfg->theta3 = theta3;
    cfg->spring2 = spring2;
    cfg->spring3 = spring3;
    cfg->K2 = spring2 ? K2 : 0.0;
    cfg->K3 = spring3 ? K3 : 0.0;
    cfg->c = cos(theta3);
    cfg->s = sin(theta3);
    cfg->EI2 = p->EI2v;
    cfg->EI3 = p->EI3v;
    cfg->n_rigid = (spring2 && cfg->K2 == 0.0) + (spring3 && cfg->K3 == 0.0);
    /* joint dofs: [R0], Xc, Yc, Rc, [R3], Ut, Wt, Rt (elbow in link-2 axes, tip in link-3 axes) */
    if (spring2) dR0 = nd++;
    dXc = nd++;
    dYc = nd++;
    dRc = nd++;
    if (spring3) dR3 = nd++;
    dUt = nd++;
    dWt = nd++;
    dRt = nd++;
    cfg->nd = nd;
    r3 = spring3 ? dR3 : dRc;
    /* link 2: w(0) = 0, w'(0) = R0 (spring) or 0, w(L) = Yc, w'(L) = Rc; u(0) = 0, u(L) = Xc */
    if (spring2) cfg->T2b[1][dR0] = 1.0;
    cfg->T2b[2][dYc] = 1.0;
    cfg->T2b[3][dRc] = 1.0;
    cfg->T2a[1][dXc] = 1.0;
    /* link 3's root through theta3: w3(0) = -s Xc + c Yc, w3'(0) = R3 (spring) or Rc; u3(0) = c Xc + s Yc */
    cfg->T3b[0][dXc] = -cfg->s;
    cfg->T3b[0][dYc] = cfg->c;
    cfg->T3b[1][r3] = 1.0;
    cfg->T3b[2][dWt] = 1.0;
    cfg->T3b[3][dRt] = 1.0;
    cfg->T3a[0][dXc] = cfg->c;
    cfg->T3a[0][dYc] = cfg->s;
    cfg->T3a[1][dUt] = 1.0;
#define LM(i, j) cfg->lmass[(i) * nd + (j)]
#define LK(i, j) cfg->lstiff[(i) * nd + (j)]
    LM(dXc, dXc) += p->h.Mc;
    LM(dYc, dYc) += p->h.Mc;
    LM(dRc, dRc) += p->Icv + (spring3 ? 0.0 : p->J3);
    LM(dUt, dUt) += p->h.Mtip;
    LM(dWt, dWt) += p->h.Mtip;
    LM(dRt, dRt) += p->Itipv;
    if (spring2) {
        LM(dR0, dR0) += p->J2;
        LK(dR0, dR0) += cfg->K2;
    }
    if (spring3) {
        LM(dR3, dR3) += p->J3;
        LK(dRc, dRc) += cfg->K3;
        LK(dRc, dR3) += -cfg->K3;
        LK(dR3, dRc) += -cfg->K3;
        LK(dR3, dR3) += cfg->K3;
    }
#undef LM
#undef LK
    cfg->a2 = pow(p->h.rho2 / cfg->EI2, 0.25);
    cfg->a3 = pow(p->h.rho3 / cfg->EI3, 0.25);
    cfg->k2 = sqrt(p->h.rho2 / p->EA2);
    cfg->k3 = sqrt(p->h.rho3 / p->EA3);
    return 0;
}

/* ------------------------------------------------------------------ bases */

void fv_wavenumbers(const fv_config *cfg, double omega, double *lam, double *mu, double *k2, double *k3)
{
    double w = fabs(omega);
    *lam = cfg->a2 * sqrt(w);
    *mu = cfg->a3 * sqrt(w);
    *k2 = cfg->k2 * w;
    *k3 = cfg->k3 * w;
}

void fv_series_masks(const fv_config *cfg, double omega, int *s2, int *s3)
{
    double lam, mu, k2, k3;
    fv_wavenumbers(cfg, omega, &lam, &mu, &k2, &k3);
    *s2 = lam * cfg->p.h.L2 <= SERIES_LIMIT;
    *s3 = mu * cfg->p.h.L3 <= SERIES_LIMIT;
}

/* The axial basis sin(kx)/k, cos(kx) at both ends, out[end][deriv][func] (modal.vertical._rod_end_values: the
   series L (1 - (kL)^2/6) below kL = 1e-4). */
static void rod_end(double k, double L, double out[2][2][2])
{
    double kL = k * L, sn, cs;
    sn = kL < 1e-4 ? L * (1.0 - kL * kL / 6.0) : sin(kL) / k;
    cs = cos(kL);
    out[0][0][0] = 0.0;
    out[0][0][1] = 1.0;
    out[0][1][0] = 1.0;
    out[0][1][1] = 0.0;
    out[1][0][0] = sn;
    out[1][0][1] = cs;
    out[1][1][0] = cs;
    out[1][1][1] = -(k * k) * sn;
}

static void end_values(const fv_config *cfg, double omega, int s2, int s3, double B2[2][4][4], double B3[2][4][4],
                       double A2[2][2][2], double A3[2][2][2])
{
    double lam, mu, k2, k3;
    fv_wavenumbers(cfg, omega, &lam, &mu, &k2, &k3);
    fa_bending_end(lam, cfg->p.h.L2, s2, B2);
    fa_bending_end(mu, cfg->p.h.L3, s3, B3);
    rod_end(k2, cfg->p.h.L2, A2);
    rod_end(k3, cfg->p.h.L3, A3);
}

/* ------------------------------------------------------------------ H(omega) (VerticalFrequencyEquation._assemble) */

#define IA 0
#define IB 4
#define IU2 8
#define IU3 10

/* The 12 rows of H (docs/model.md 10.3) from basis end values, W = omega^2. */
static void assemble(const fv_config *cfg, double B2[2][4][4], double B3[2][4][4], double A2[2][2][2],
                     double A3[2][2][2], double W, double *H)
{
    const fv_params *p = &cfg->p;
    const double c = cfg->c, s = cfg->s, EI2 = cfg->EI2, EI3 = cfg->EI3, EA2 = p->EA2, EA3 = p->EA3;
    const double Mc = p->h.Mc, Mtip = p->h.Mtip;
    double(*P2)[4] = B2[0], (*Q2)[4] = B2[1], (*P3)[4] = B3[0], (*Q3)[4] = B3[1];
    double(*U2a)[2] = A2[0], (*U2b)[2] = A2[1], (*U3a)[2] = A3[0], (*U3b)[2] = A3[1];
    int k;
    memset(H, 0, sizeof(double) * FV_SIZE * FV_SIZE);
#define HR(row, col) H[(row) * FV_SIZE + (col)]
    for (k = 0; k < 4; k++) {
        /* shoulder: w2(0) = 0; the joint */
        HR(0, IA + k) = P2[0][k];
        HR(2, IA + k) = cfg->spring2 ? EI2 * P2[2][k] - (cfg->K2 - W * p->J2) * P2[1][k] /* = -tau2 */
                                     : P2[1][k];                                       /* w2'(0) = 0 */
        /* elbow kinematics: link 3's root displacement in link 3's axes */
        HR(3, IA + k) = -s * Q2[0][k]; /* u3(0) = c u2 + s w2 */
        HR(4, IB + k) = P3[0][k];      /* w3(0) = -s u2 + c w2 */
        HR(4, IA + k) = -c * Q2[0][k];
        /* elbow body Mc: force balance along e2 and n2 */
        HR(5, IB + k) = -s * EI3 * P3[3][k];
        HR(6, IA + k) = -EI2 * Q2[3][k] - W * Mc * Q2[0][k];
        HR(6, IB + k) = c * EI3 * P3[3][k];
        if (cfg->spring3) {
            /* elbow body: EI2 w2''(L2) - w^2 Icv w2'(L2) - K3 (w3'(0) - w2'(L2)) = -tau3 */
            HR(7, IA + k) = EI2 * Q2[2][k] - W * p->Icv * Q2[1][k] + cfg->K3 * Q2[1][k];
            HR(7, IB + k) = -cfg->K3 * P3[1][k];
            /* link-3 side, rotor J3: -EI3 w3''(0) - w^2 J3 w3'(0) + K3 (w3'(0) - w2'(L2)) = tau3 */
            HR(8, IB + k) = -EI3 * P3[2][k] - W * p->J3 * P3[1][k] + cfg->K3 * P3[1][k];
            HR(8, IA + k) = -cfg->K3 * Q2[1][k];
        } else {
            HR(7, IB + k) = P3[1][k]; /* w3'(0) = w2'(L2) */
            HR(7, IA + k) = -Q2[1][k];
            HR(8, IA + k) = EI2 * Q2[2][k] - W * (p->Icv + p->J3) * Q2[1][k]; /* moment on the locked elbow */
            HR(8, IB + k) = -EI3 * P3[2][k];
        }
        /* tip body */
        HR(10, IB + k) = EI3 * Q3[2][k] - W * p->Itipv * Q3[1][k];  /* = 0 */
        HR(11, IB + k) = EI3 * Q3[3][k] + W * Mtip * Q3[0][k];      /* = -F_normal */
    }
    for (k = 0; k < 2; k++) {
        HR(1, IU2 + k) = U2a[0][k]; /* u2(0) = 0 */
        HR(3, IU3 + k) = U3a[0][k];
        HR(3, IU2 + k) = -c * U2b[0][k];
        HR(4, IU2 + k) = s * U2b[0][k];
        HR(5, IU2 + k) = EA2 * U2b[1][k] - W * Mc * U2b[0][k];
        HR(5, IU3 + k) = -c * EA3 * U3a[1][k];
        HR(6, IU3 + k) = -s * EA3 * U3a[1][k];
        HR(9, IU3 + k) = EA3 * U3b[1][k] - W * Mtip * U3b[0][k]; /* = F_axial */
    }
#undef HR
}

/* Rows by their largest magnitude, then columns by theirs (a zero column: 1); col[j] the column scales. */
static void equilibrate(double *H, double *col)
{
    int i, j;
    for (i = 0; i < FV_SIZE; i++) {
        double m = 0.0;
        for (j = 0; j < FV_SIZE; j++) m = fmax(m, fabs(H[i * FV_SIZE + j]));
        if (m > 0.0)
            for (j = 0; j < FV_SIZE; j++) H[i * FV_SIZE + j] /= m;
    }
    for (j = 0; j < FV_SIZE; j++) {
        double m = 0.0;
        for (i = 0; i < FV_SIZE; i++) m = fmax(m, fabs(H[i * FV_SIZE + j]));
        if (m == 0.0) m = 1.0;
        col[j] = m;
        for (i = 0; i < FV_SIZE; i++) H[i * FV_SIZE + j] /= m;
    }
}

void fv_h_matrix(const fv_config *cfg, double omega, int s2, int s3, int equil, double *H, double *col)
{
    double B2[2][4][4], B3[2][4][4], A2[2][2][2], A3[2][2][2], cs[FV_SIZE];
    int j;
    end_values(cfg, omega, s2, s3, B2, B3, A2, A3);
    assemble(cfg, B2, B3, A2, A3, omega * omega, H);
    if (equil) {
        equilibrate(H, cs);
    } else {
        for (j = 0; j < FV_SIZE; j++) cs[j] = 1.0;
    }
    if (col) memcpy(col, cs, sizeof(cs));
}

double fv_det_h(const fv_config *cfg, double omega, int s2, int s3)
{
    double H[FV_SIZE * FV_SIZE], det;
    int piv[FV_SIZE], i, sg;
    fv_h_matrix(cfg, omega, s2, s3, 1, H, NULL);
    sg = fa_lu(H, FV_SIZE, piv);
    if (sg == 0) return 0.0;
    det = (double)sg;
    for (i = 0; i < FV_SIZE; i++) det *= H[i * FV_SIZE + i];
    return det;
}

void fv_load_vector(const fv_config *cfg, const double *u, double *rhs)
{
    memset(rhs, 0, sizeof(double) * FV_SIZE);
    if (cfg->spring2) rhs[2] = -u[0];
    if (cfg->spring3) {
        rhs[7] = -u[1];
        rhs[8] = u[1];
    }
    rhs[9] = u[2];
    rhs[11] = -u[3];
}

/* ------------------------------------------------------------------ Wittrick-Williams */

int fv_dynamic_stiffness(const fv_config *cfg, double omega, double *K)
{
    const fv_params *p = &cfg->p;
    double B2[2][4][4], B3[2][4][4], A2[2][2][2], A3[2][2][2], Km[16], W = omega * omega;
    int s2, s3, nd = cfg->nd, i, j, ok = 0;
    fv_series_masks(cfg, omega, &s2, &s3);
    end_values(cfg, omega, s2, s3, B2, B3, A2, A3);
    memset(K, 0, sizeof(double) * nd * nd);
    if (fa_bending_member(B2, cfg->EI2, Km)) ok = -1;
    fa_add_transformed(nd, 4, &cfg->T2b[0][0], FV_MAX_DOFS, Km, K);
    if (fa_bending_member(B3, cfg->EI3, Km)) ok = -1;
    fa_add_transformed(nd, 4, &cfg->T3b[0][0], FV_MAX_DOFS, Km, K);
    if (fa_rod_member(A2, p->EA2, Km)) ok = -1;
    fa_add_transformed(nd, 2, &cfg->T2a[0][0], FV_MAX_DOFS, Km, K);
    if (fa_rod_member(A3, p->EA3, Km)) ok = -1;
    fa_add_transformed(nd, 2, &cfg->T3a[0][0], FV_MAX_DOFS, Km, K);
    for (i = 0; i < nd * nd; i++) K[i] += cfg->lstiff[i] - W * cfg->lmass[i];
    for (i = 0; i < nd; i++)
        for (j = i + 1; j < nd; j++) {
            double a = 0.5 * (K[i * nd + j] + K[j * nd + i]);
            K[i * nd + j] = K[j * nd + i] = a;
        }
    for (i = 0; i < nd * nd; i++)
        if (!isfinite(K[i])) ok = -1;
    return ok;
}

int fv_count(const fv_config *cfg, double omega)
{
    const fa_params *h = &cfg->p.h;
    double lam, mu, k2, k3, K[FV_MAX_DOFS * FV_MAX_DOFS];
    int j0;
    fv_wavenumbers(cfg, omega, &lam, &mu, &k2, &k3);
    j0 = fa_bending_count(lam * h->L2) + fa_bending_count(mu * h->L3) + (int)floor(k2 * h->L2 / M_PI)
         + (int)floor(k3 * h->L3 / M_PI);
    if (fv_dynamic_stiffness(cfg, omega, K)) /* exactly on a member pole: step off it */
        fv_dynamic_stiffness(cfg, omega * (1.0 + 64 * EPS), K);
    return j0 + fa_negative_eigenvalue_count(K, cfg->nd);
}

double fv_frequency_scale(const fv_config *cfg)
{
    double a = 1.8751 / cfg->p.h.L2;
    return a * a * sqrt(cfg->EI2 / cfg->p.h.rho2);
}

/* ------------------------------------------------------------------ the root problem (RootFinder) */

static int rp_count(const void *ctx, double omega) { return fv_count((const fv_config *)ctx, omega); }

static double rp_det(const void *ctx, double omega, int s2, int s3)
{
    return fv_det_h((const fv_config *)ctx, omega, s2, s3);
}

static void rp_series(const void *ctx, double omega, int *s2, int *s3)
{
    fv_series_masks((const fv_config *)ctx, omega, s2, s3);
}

static int rp_singular(const void *ctx, double w)
{
    const fv_config *cfg = (const fv_config *)ctx;
    double H[FV_SIZE * FV_SIZE], sig[FV_SIZE], V[FV_SIZE * FV_SIZE];
    int s2, s3;
    fv_series_masks(cfg, w, &s2, &s3);
    fv_h_matrix(cfg, w, s2, s3, 1, H, NULL);
    fa_svd_jacobi(H, FV_SIZE, sig, V);
    return !(sig[FV_SIZE - 1] > 1e-8 * sig[0]);
}

static void root_problem(const fv_config *cfg, fa_root_problem *rp)
{
    rp->ctx = cfg;
    rp->count = rp_count;
    rp->det = rp_det;
    rp->series = rp_series;
    rp->singular = rp_singular;
    rp->w0 = fv_frequency_scale(cfg);
}

/* ------------------------------------------------------------------ fields (VerticalFieldSet) */

fv_fields *fv_fields_new(const fv_config *cfg, int n)
{
    fv_fields *f = (fv_fields *)calloc(1, sizeof(fv_fields));
    if (!f) return NULL;
    f->cfg = *cfg;
    f->n = n;
    f->omega = (double *)calloc((size_t)n * (5 + FV_SIZE) + 1, sizeof(double));
    f->ser2 = (unsigned char *)calloc((size_t)2 * n + 1, 1);
    if (!f->omega || !f->ser2) {
        fv_fields_free(f);
        return NULL;
    }
    f->lam = f->omega + n;
    f->mu = f->lam + n;
    f->kx2 = f->mu + n;
    f->kx3 = f->kx2 + n;
    f->coef = f->kx3 + n;
    f->ser3 = f->ser2 + n;
    return f;
}

void fv_fields_free(fv_fields *f)
{
    if (!f) return;
    free(f->omega);
    free(f->ser2);
    free(f->poly);
    free(f);
}

/* Field k solves the link equations at basis frequency wb (its wavenumbers and bases); its frequency is w. */
static void set_omega(fv_fields *f, int k, double w, double wb)
{
    int s2, s3;
    f->omega[k] = w;
    fv_wavenumbers(&f->cfg, wb, &f->lam[k], &f->mu[k], &f->kx2[k], &f->kx3[k]);
    fv_series_masks(&f->cfg, wb, &s2, &s3);
    f->ser2[k] = (unsigned char)s2;
    f->ser3[k] = (unsigned char)s3;
}

static double clip(double x, double lo, double hi) { return x < lo ? lo : (x > hi ? hi : x); }

/* Field k's particular polynomial of `which` and its size; NULL if none (or all zero). */
static const double *field_poly(const fv_fields *f, int k, int which, int *m)
{
    static const int off[4] = {0, 2 * FV_POLYW, FV_POLYW, 2 * FV_POLYW + FV_POLYU}; /* w2, u2, w3, u3 */
    const double *c;
    int i;
    if (!f->poly) return NULL;
    c = f->poly + (size_t)k * FV_NPOLY + off[which];
    *m = (which == FV_W2 || which == FV_W3) ? FV_POLYW : FV_POLYU;
    for (i = 0; i < *m; i++)
        if (c[i] != 0.0) return c;
    return NULL;
}

double fv_field_value(const fv_fields *f, int k, int which, double x, int deriv)
{
    const fa_params *h = &f->cfg.p.h;
    const double *c = f->coef + (size_t)k * FV_SIZE;
    double v = 0.0, L = (which == FV_W2 || which == FV_U2) ? h->L2 : h->L3;
    int j;
    if (which == FV_W2 || which == FV_W3) {
        double B[5][4];
        int w2 = which == FV_W2;
        fa_bending_basis(w2 ? f->lam[k] : f->mu[k], clip(x, 0.0, L), L, w2 ? f->ser2[k] : f->ser3[k], deriv + 1, B);
        for (j = 0; j < 4; j++) v += B[deriv][j] * c[(w2 ? IA : IB) + j];
    } else {
        double T[5][2];
        int u2 = which == FV_U2;
        fa_torsion_basis(u2 ? f->kx2[k] : f->kx3[k], clip(x, 0.0, L), deriv + 1, T);
        for (j = 0; j < 2; j++) v += T[deriv][j] * c[(u2 ? IU2 : IU3) + j];
    }
    if (f->poly) { /* a loaded field: plus its particular solution (VerticalLoadedFieldSet) */
        int m;
        const double *pc = field_poly(f, k, which, &m);
        if (pc) v += fa_poly_value(pc, m, x, deriv);
    }
    return v;
}

/* Gauss-Legendre order of these fields' products: 32 plus about 1.5 per radian of the largest k L. */
int fv_n_quad(const fv_fields *f)
{
    const fa_params *h = &f->cfg.p.h;
    double m[4] = {0.0, 0.0, 0.0, 0.0}, kl;
    int k;
    for (k = 0; k < f->n; k++) {
        m[0] = fmax(m[0], f->lam[k]);
        m[1] = fmax(m[1], f->mu[k]);
        m[2] = fmax(m[2], f->kx2[k]);
        m[3] = fmax(m[3], f->kx3[k]);
    }
    kl = fmax(fmax(m[0] * h->L2, m[1] * h->L3), fmax(m[2] * h->L2, m[3] * h->L3));
    return 32 + 4 * (((int)(1.5 * kl)) / 4);
}

int fv_samples_compute(const fv_fields *f, int nq, fv_samples *s)
{
    const fa_params *h = &f->cfg.p.h;
    int n = f->n, k, q, j;
    double *t = (double *)malloc(sizeof(double) * 2 * (nq > 0 ? nq : 1));
    memset(s, 0, sizeof(*s));
    if (!t) return -1;
    s->n = n;
    s->nq = nq;
    s->w2 = (double *)calloc((size_t)8 * n * nq + 8 * n + 1, sizeof(double));
    if (!s->w2) {
        free(t);
        return -1;
    }
    s->w2xx = s->w2 + n * nq;
    s->w3 = s->w2xx + n * nq;
    s->w3xx = s->w3 + n * nq;
    s->u2 = s->w3xx + n * nq;
    s->u2x = s->u2 + n * nq;
    s->u3 = s->u2x + n * nq;
    s->u3x = s->u3 + n * nq;
    s->points = s->u3x + n * nq;
    fa_gauss_legendre(nq, t, t + nq);
    for (k = 0; k < n; k++) {
        const double *c = f->coef + (size_t)k * FV_SIZE;
        for (q = 0; q < nq + 2; q++) { /* the nodes, then x = 0 and x = L */
            double u = q < nq ? 0.5 * (t[q] + 1.0) : 0.0;
            double x2 = q < nq ? u * h->L2 : (q == nq ? 0.0 : h->L2);
            double x3 = q < nq ? u * h->L3 : (q == nq ? 0.0 : h->L3);
            double B[3][4], T[2][2], w2[3] = {0, 0, 0}, w3[3] = {0, 0, 0}, u2[2] = {0, 0}, u3[2] = {0, 0};
            int d;
            fa_bending_basis(f->lam[k], x2, h->L2, f->ser2[k], 3, B);
            for (d = 0; d < 3; d++)
                for (j = 0; j < 4; j++) w2[d] += B[d][j] * c[IA + j];
            fa_bending_basis(f->mu[k], x3, h->L3, f->ser3[k], 3, B);
            for (d = 0; d < 3; d++)
                for (j = 0; j < 4; j++) w3[d] += B[d][j] * c[IB + j];
            fa_torsion_basis(f->kx2[k], x2, 2, T);
            for (d = 0; d < 2; d++)
                for (j = 0; j < 2; j++) u2[d] += T[d][j] * c[IU2 + j];
            fa_torsion_basis(f->kx3[k], x3, 2, T);
            for (d = 0; d < 2; d++)
                for (j = 0; j < 2; j++) u3[d] += T[d][j] * c[IU3 + j];
            if (f->poly) {
                const double *pc;
                int m;
                if ((pc = field_poly(f, k, FV_W2, &m)))
                    for (d = 0; d < 3; d++) w2[d] += fa_poly_value(pc, m, x2, d);
                if ((pc = field_poly(f, k, FV_W3, &m)))
                    for (d = 0; d < 3; d++) w3[d] += fa_poly_value(pc, m, x3, d);
                if ((pc = field_poly(f, k, FV_U2, &m)))
                    for (d = 0; d < 2; d++) u2[d] += fa_poly_value(pc, m, x2, d);
                if ((pc = field_poly(f, k, FV_U3, &m)))
                    for (d = 0; d < 2; d++) u3[d] += fa_poly_value(pc, m, x3, d);
            }
            if (q < nq) {
                s->w2[k * nq + q] = w2[0];
                s->w2xx[k * nq + q] = w2[2];
                s->w3[k * nq + q] = w3[0];
                s->w3xx[k * nq + q] = w3[2];
                s->u2[k * nq + q] = u2[0];
                s->u2x[k * nq + q] = u2[1];
                s->u3[k * nq + q] = u3[0];
                s->u3x[k * nq + q] = u3[1];
            } else if (q == nq) { /* x = 0 */
                s->points[6 * n + k] = w2[1];
                s->points[7 * n + k] = w3[1];
            } else { /* x = L */
                s->points[0 * n + k] = w3[0];
                s->points[1 * n + k] = u3[0];
                s->points[2 * n + k] = w2[0];
                s->points[3 * n + k] = u2[0];
                s->points[4 * n + k] = w2[1];
                s->points[5 * n + k] = w3[1];
            }
        }
    }
    free(t);
    return 0;
}

void fv_samples_free(fv_samples *s)
{
    free(s->w2);
    memset(s, 0, sizeof(*s));
}

static int products(const fv_fields *a, const fv_fields *b, double *M, int stiffness)
{
    const fv_config *cfg = &a->cfg;
    const fa_params *h = &cfg->p.h;
    const fv_params *p = &cfg->p;
    int nq = fv_n_quad(a), nqb = fv_n_quad(b), i, j, q, r;
    fv_samples sa, sb;
    double *t, *w, wt[8];
    if (nqb > nq) nq = nqb;
    t = (double *)malloc(sizeof(double) * 2 * nq);
    if (!t) return -1;
    w = t + nq;
    fa_gauss_legendre(nq, t, w);
    if (fv_samples_compute(a, nq, &sa)) {
        free(t);
        return -1;
    }
    if (fv_samples_compute(b, nq, &sb)) {
        fv_samples_free(&sa);
        free(t);
        return -1;
    }
    /* point weights on w3(L3), u3(L3), w2(L2), u2(L2), w2'(L2), w3'(L3), w2'(0), w3'(0); J3 always turns with link
       3's root (clamped elbow: w3'(0) = w2'(L2), the Icv + J3 of the locked elbow's moment row) */
    wt[0] = h->Mtip;
    wt[1] = h->Mtip;
    wt[2] = h->Mc;
    wt[3] = h->Mc;
    wt[4] = p->Icv;
    wt[5] = p->Itipv;
    wt[6] = cfg->spring2 ? p->J2 : 0.0;
    wt[7] = p->J3;
    for (i = 0; i < a->n; i++)
        for (j = 0; j < b->n; j++) {
            double sw2 = 0, su2 = 0, sw3 = 0, su3 = 0, m;
            const double *aw2 = stiffness ? sa.w2xx : sa.w2, *bw2 = stiffness ? sb.w2xx : sb.w2;
            const double *aw3 = stiffness ? sa.w3xx : sa.w3, *bw3 = stiffness ? sb.w3xx : sb.w3;
            const double *au2 = stiffness ? sa.u2x : sa.u2, *bu2 = stiffness ? sb.u2x : sb.u2;
            const double *au3 = stiffness ? sa.u3x : sa.u3, *bu3 = stiffness ? sb.u3x : sb.u3;
            for (q = 0; q < nq; q++) {
                sw2 += aw2[i * nq + q] * w[q] * bw2[j * nq + q];
                su2 += au2[i * nq + q] * w[q] * bu2[j * nq + q];
                sw3 += aw3[i * nq + q] * w[q] * bw3[j * nq + q];
                su3 += au3[i * nq + q] * w[q] * bu3[j * nq + q];
            }
            if (stiffness) {
                const double *pa = sa.points, *pb = sb.points;
                int na = a->n, nb = b->n;
                m = (0.5 * h->L2) * (cfg->EI2 * sw2 + p->EA2 * su2);
                m += (0.5 * h->L3) * (cfg->EI3 * sw3 + p->EA3 * su3);
                if (cfg->spring2) m += cfg->K2 * (pa[6 * na + i] * pb[6 * nb + j]);
                if (cfg->spring3)
                    m += cfg->K3 * ((pa[7 * na + i] - pa[4 * na + i]) * (pb[7 * nb + j] - pb[4 * nb + j]));
            } else {
                m = (0.5 * h->L2 * h->rho2) * (sw2 + su2);
                m += (0.5 * h->L3 * h->rho3) * (sw3 + su3);
                for (r = 0; r < 8; r++) m += sa.points[r * a->n + i] * wt[r] * sb.points[r * b->n + j];
            }
            M[i * b->n + j] = m;
        }
    fv_samples_free(&sa);
    fv_samples_free(&sb);
    free(t);
    return 0;
}

int fv_inner_product(const fv_fields *a, const fv_fields *b, double *M) { return products(a, b, M, 0); }

int fv_stiffness_product(const fv_fields *a, const fv_fields *b, double *K) { return products(a, b, K, 1); }

/* ------------------------------------------------------------------ modes (solve_vertical_modes, build_modeset) */

int fv_solve_modes(const fv_config *cfg, int n_modes, fv_fields **out, char *err)
{
    int n = n_modes, i, j, k, nk = 0, any_cluster = 0, ks[FA_MAX_MODES], mult[FA_MAX_MODES], gsize[FA_MAX_MODES];
    double lo[FA_MAX_MODES], hi[FA_MAX_MODES], omega[FA_MAX_MODES], basis[FA_MAX_MODES], factors[FA_MAX_MODES];
    double *M = NULL, *K = NULL;
    fv_fields *f = NULL;
    fv_samples smp;
    fa_root_problem rp;
    *out = NULL;
    if (n < 1 || n > FA_MAX_MODES) {
        fa_format_error(err, "n_modes = %d is out of range: it must be an integer in [1, %d]", n, FA_MAX_MODES);
        return -1;
    }
    if (cfg->n_rigid > n) {
        fa_format_error(err, "n_modes = %d is out of range: both hinges are free (K = 0), so the first %d modes are "
                             "rigid; ask for at least %d", n, cfg->n_rigid, cfg->n_rigid);
        return -1;
    }
    /* the roots (modal.modes.lowest_roots): the first n_rigid at exactly 0, coincident ones as repeated values */
    root_problem(cfg, &rp);
    for (k = 0; k < n; k++) omega[k] = 0.0;
    for (k = cfg->n_rigid + 1; k <= n; k++) ks[nk++] = k;
    if (nk > 0) {
        if (fa_root_isolate(&rp, ks, nk, lo, hi, mult, err)) return -1;
        for (i = 0; i < nk; i++) {
            if (mult[i] == 1) {
                if (fa_root_polish(&rp, lo[i], hi[i], ks[i], &omega[ks[i] - 1], err)) return -1;
            } else {
                omega[ks[i] - 1] = 0.5 * (lo[i] + hi[i]);
            }
        }
    }
    f = fv_fields_new(cfg, n);
    if (!f) goto oom;
    /* clusters: consecutive roots closer than FA_CLUSTER_RTOL (relative) solve the link equations at their mean */
    for (k = 0; k < n; k = j) {
        for (j = k + 1; j < n && !(omega[j] - omega[j - 1] > FA_CLUSTER_RTOL * omega[j]); j++) {
        }
        gsize[k] = j - k;
        basis[k] = omega[k];
        if (j - k > 1) {
            double mean = 0.0;
            any_cluster = 1;
            for (i = k; i < j; i++) mean += omega[i];
            mean /= (double)(j - k);
            for (i = k; i < j; i++) {
                gsize[i] = i == k ? j - k : 0;
                basis[i] = mean;
            }
        }
        for (i = k; i < j; i++) set_omega(f, i, omega[i], basis[i]);
    }
    /* null vectors of the equilibrated H, scaled back to coefficients; a cluster of m: its m smallest */
    for (k = 0; k < n; k += gsize[k]) {
        double H[FV_SIZE * FV_SIZE], sig[FV_SIZE], V[FV_SIZE * FV_SIZE], col[FV_SIZE];
        int m = gsize[k], r;
        fv_h_matrix(cfg, basis[k], f->ser2[k], f->ser3[k], 1, H, col);
        fa_svd_jacobi(H, FV_SIZE, sig, V);
        for (r = 0; r < m; r++) {
            double *c = f->coef + (size_t)(k + r) * FV_SIZE;
            for (j = 0; j < FV_SIZE; j++) c[j] = V[j * FV_SIZE + (FV_SIZE - 1 - r)] / col[j];
        }
    }
    M = (double *)malloc(sizeof(double) * n * n);
    if (!M || fv_inner_product(f, f, M)) goto oom;
    for (k = 0; k < n; k++) factors[k] = 1.0 / sqrt(M[k * n + k]);
    if (any_cluster) { /* Rayleigh-Ritz in each cluster's span, plain normalization of the single roots */
        K = (double *)malloc(sizeof(double) * n * n);
        if (!K || fv_stiffness_product(f, f, K)) goto oom;
        for (k = 0; k < n; k += gsize[k]) {
            int m = gsize[k], rc;
            if (m > 1) {
                rc = fa_ritz_cluster(f->coef, FV_SIZE, k, m, M, K, n);
                if (rc == -2) goto oom;
                if (rc) {
                    fa_format_error(err, "mode shapes failed near %.17g rad/s: the mass matrix of the %d nearly "
                                         "coincident roots there is not positive definite", basis[k], m);
                    goto fail;
                }
            } else {
                for (j = 0; j < FV_SIZE; j++) f->coef[(size_t)k * FV_SIZE + j] *= factors[k];
            }
        }
        for (k = 0; k < n; k++) factors[k] = 1.0;
    }
    /* sign (docs/model.md 10.4): w3(L3) positive, else u3(L3), else w2(L2), else w2'(0) */
    if (fv_samples_compute(f, 1, &smp)) goto oom;
    for (k = 0; k < n; k++) {
        static const int rows[4] = {0, 1, 2, 6};
        double ref[4], scale = 0.0;
        int r;
        for (r = 0; r < 4; r++) {
            ref[r] = smp.points[rows[r] * n + k] * factors[k];
            scale = fmax(scale, fabs(ref[r]));
        }
        for (r = 0; r < 4; r++)
            if (fabs(ref[r]) > 1e-6 * fmax(scale, 1e-300)) {
                factors[k] = copysign(factors[k], ref[r]);
                break;
            }
    }
    fv_samples_free(&smp);
    for (k = 0; k < n; k++)
        for (j = 0; j < FV_SIZE; j++) f->coef[(size_t)k * FV_SIZE + j] *= factors[k];
    free(M);
    free(K);
    *out = f;
    return 0;
oom:
    fa_format_error(err, "out of memory in the vertical mode solve");
fail:
    free(M);
    free(K);
    fv_fields_free(f);
    return -1;
}

/* ------------------------------------------------------------------ loaded fields (modal.vertical_loads) */

/* Polynomial particular solutions of the distributed loads at W = omega^2 (vertical_loads._particular): statics
   EI w'''' = a + b x gives (a x^4/24 + b x^5/120)/EI, EA u'' = -(a + b x) gives -(a x^2/2 + b x^3/6)/EA; at omega > 0
   both give -(a + b x)/(rho w^2). */
static void particular(const fv_config *cfg, double W, const fv_load *ld, double *poly)
{
    const fa_params *h = &cfg->p.h;
    double *w2 = poly, *w3 = poly + FV_POLYW, *u2 = poly + 2 * FV_POLYW, *u3 = u2 + FV_POLYU;
    memset(poly, 0, sizeof(double) * FV_NPOLY);
    if (W == 0.0) {
        w2[4] = ld->p2[0] / (24.0 * cfg->EI2);
        w2[5] = ld->p2[1] / (120.0 * cfg->EI2);
        w3[4] = ld->p3[0] / (24.0 * cfg->EI3);
        w3[5] = ld->p3[1] / (120.0 * cfg->EI3);
        u2[2] = -ld->a2[0] / (2.0 * cfg->p.EA2);
        u2[3] = -ld->a2[1] / (6.0 * cfg->p.EA2);
        u3[2] = -ld->a3[0] / (2.0 * cfg->p.EA3);
        u3[3] = -ld->a3[1] / (6.0 * cfg->p.EA3);
    } else {
        w2[0] = -ld->p2[0] / (h->rho2 * W);
        w2[1] = -ld->p2[1] / (h->rho2 * W);
        w3[0] = -ld->p3[0] / (h->rho3 * W);
        w3[1] = -ld->p3[1] / (h->rho3 * W);
        u2[0] = -ld->a2[0] / (h->rho2 * W);
        u2[1] = -ld->a2[1] / (h->rho2 * W);
        u3[0] = -ld->a3[0] / (h->rho3 * W);
        u3[1] = -ld->a3[1] / (h->rho3 * W);
    }
}

/* Right-hand side of the unequilibrated H v = rhs for the point loads (vertical_loads._point_rhs). */
static void point_rhs(const fv_config *cfg, const fv_load *ld, double *rhs)
{
    double u[FV_N_INPUTS];
    u[0] = ld->tau2;
    u[1] = ld->tau3;
    u[2] = ld->tip_force[0];
    u[3] = ld->tip_force[1];
    fv_load_vector(cfg, u, rhs);
    if (cfg->spring2) rhs[2] -= ld->hub2_moment; /* ... = -(tau2 + M_hub2) */
    rhs[5] += ld->elbow_force[0];
    rhs[6] += ld->elbow_force[1];
    if (cfg->spring3) {
        rhs[7] += ld->elbow_moment;  /* ... = M_e - tau3 */
        rhs[8] += ld->rotor3_moment; /* ... = tau3 + M_r3 */
    } else {
        rhs[8] += ld->elbow_moment + ld->rotor3_moment;
    }
    rhs[10] += ld->tip_moment;
}

#define SINGULAR_COND 1e13 /* vertical_loads._SINGULAR_COND */

int fv_loaded_fields(const fv_config *cfg, double omega, const fv_load *loads, int nl, fv_fields **out, char *err)
{
    static const char *names[FV_LOAD_SIZE] = {"p2[0]", "p2[1]", "p3[0]", "p3[1]", "a2[0]", "a2[1]", "a3[0]", "a3[1]",
                                              "elbow_force[0]", "elbow_force[1]", "elbow_moment", "rotor3_moment",
                                              "hub2_moment", "tip_force[0]", "tip_force[1]", "tip_moment", "tau2",
                                              "tau3"};
    double H[FV_SIZE * FV_SIZE], A[FV_SIZE * FV_SIZE], V[FV_SIZE * FV_SIZE], sig[FV_SIZE], r[FV_SIZE], col[FV_SIZE];
    double rhs[FV_SIZE], W = omega * omega;
    int piv[FV_SIZE], i, j, k, s2, s3;
    char rr[40];
    fv_fields *f;
    *out = NULL;
    fa_repr(omega, rr);
    if (!isfinite(omega)) {
        fa_format_error(err, "omega = %s is not allowed: it must be a finite number", rr);
        return -1;
    }
    if (omega < 0.0) {
        fa_format_error(err, "omega = %s rad/s is not allowed: it must be >= 0 (0 for statics)", rr);
        return -1;
    }
    for (k = 0; k < nl; k++) {
        const double *v = (const double *)&loads[k];
        for (j = 0; j < FV_LOAD_SIZE; j++)
            if (!isfinite(v[j])) {
                char rv[40];
                fa_repr(v[j], rv);
                fa_format_error(err, "%s = %s is not allowed: it must be a finite number", names[j], rv);
                return -1;
            }
    }
    if (omega == 0.0 && cfg->n_rigid) {
        int f2 = cfg->spring2 && cfg->K2 == 0.0, f3 = cfg->spring3 && cfg->K3 == 0.0;
        fa_format_error(err, "omega = 0.0 with K = 0.0 is not allowed: %s%s%s is a free hinge (a rigid mode), which "
                             "has no static equilibrium under load; use K > 0 or a forcing frequency omega > 0",
                        f2 ? "the shoulder" : "", f2 && f3 ? " and " : "", f3 ? "the elbow" : "");
        return -1;
    }
    fv_series_masks(cfg, omega, &s2, &s3);
    fv_h_matrix(cfg, omega, s2, s3, 0, H, NULL);
    /* rows, then columns equilibrated; v = solve(Hs / col, rhs / r) / col */
    for (i = 0; i < FV_SIZE; i++) {
        double m = 0.0;
        for (j = 0; j < FV_SIZE; j++) m = fmax(m, fabs(H[i * FV_SIZE + j]));
        r[i] = m;
        for (j = 0; j < FV_SIZE; j++) H[i * FV_SIZE + j] /= m;
    }
    for (j = 0; j < FV_SIZE; j++) {
        double m = 0.0;
        for (i = 0; i < FV_SIZE; i++) m = fmax(m, fabs(H[i * FV_SIZE + j]));
        col[j] = m == 0.0 ? 1.0 : m;
        for (i = 0; i < FV_SIZE; i++) H[i * FV_SIZE + j] /= col[j];
    }
    memcpy(A, H, sizeof(A));
    fa_svd_jacobi(A, FV_SIZE, sig, V);
    if (!(sig[FV_SIZE - 1] > 0.0) || sig[0] / sig[FV_SIZE - 1] > SINGULAR_COND || fa_lu(H, FV_SIZE, piv) == 0) {
        fa_format_error(err, "omega = %s rad/s is (numerically) a natural frequency of this configuration: the forced "
                             "response is unbounded there", rr);
        return -1;
    }
    f = fv_fields_new(cfg, nl);
    if (f) f->poly = (double *)calloc((size_t)nl * FV_NPOLY + 1, sizeof(double));
    if (!f || !f->poly) {
        fv_fields_free(f);
        fa_format_error(err, "out of memory");
        return -1;
    }
    for (k = 0; k < nl; k++) {
        double *poly = f->poly + (size_t)k * FV_NPOLY, B2[2][4][4], B3[2][4][4], A2[2][2][2], A3[2][2][2];
        double Hp[FV_SIZE * FV_SIZE];
        set_omega(f, k, omega, omega);
        particular(cfg, W, &loads[k], poly);
        /* the particular solutions' contribution to every row: the rows assembled from their end values in function
           slot 0 of each link's bases (every entry of H is linear in them) */
        memset(B2, 0, sizeof(B2));
        memset(B3, 0, sizeof(B3));
        memset(A2, 0, sizeof(A2));
        memset(A3, 0, sizeof(A3));
        fa_poly_ends(poly, FV_POLYW, cfg->p.h.L2, 4, &B2[0][0][0], &B2[1][0][0], 4);
        fa_poly_ends(poly + FV_POLYW, FV_POLYW, cfg->p.h.L3, 4, &B3[0][0][0], &B3[1][0][0], 4);
        fa_poly_ends(poly + 2 * FV_POLYW, FV_POLYU, cfg->p.h.L2, 2, &A2[0][0][0], &A2[1][0][0], 2);
        fa_poly_ends(poly + 2 * FV_POLYW + FV_POLYU, FV_POLYU, cfg->p.h.L3, 2, &A3[0][0][0], &A3[1][0][0], 2);
        assemble(cfg, B2, B3, A2, A3, W, Hp);
        point_rhs(cfg, &loads[k], rhs);
        for (i = 0; i < FV_SIZE; i++) {
            double part = Hp[i * FV_SIZE + IA] + Hp[i * FV_SIZE + IB] + Hp[i * FV_SIZE + IU2] + Hp[i * FV_SIZE + IU3];
            rhs[i] = (rhs[i] - part) / r[i];
        }
        fa_lu_solve(H, FV_SIZE, piv, rhs);
        for (j = 0; j < FV_SIZE; j++) f->coef[(size_t)k * FV_SIZE + j] = rhs[j] / col[j];
    }
    *out = f;
    return 0;
}

int fv_forced_fields(const fv_config *cfg, double omega, const double *u, int nl, fv_fields **out, char *err)
{
    static const char *names[FV_N_INPUTS] = {"tau2", "tau3", "tip_force_axial", "tip_force_normal"};
    fv_load *ld = (fv_load *)calloc(nl > 0 ? (size_t)nl : 1, sizeof(fv_load));
    int k, j, rc;
    *out = NULL;
    if (!ld) {
        fa_format_error(err, "out of memory");
        return -1;
    }
    for (k = 0; k < nl; k++) {
        const double *v = u + (size_t)k * FV_N_INPUTS;
        for (j = 0; j < FV_N_INPUTS; j++)
            if (!isfinite(v[j])) {
                char rr[40];
                fa_repr(v[j], rr);
                fa_format_error(err, "%s = %s is not allowed: it must be a finite number", names[j], rr);
                free(ld);
                return -1;
            }
        ld[k].tau2 = v[0];
        ld[k].tau3 = v[1];
        ld[k].tip_force[0] = v[2];
        ld[k].tip_force[1] = v[3];
    }
    rc = fv_loaded_fields(cfg, omega, ld, nl, out, err);
    free(ld);
    return rc;
}

void fv_unit_loads(const fv_config *cfg, fv_load *u)
{
    const fv_params *p = &cfg->p;
    const double c = cfg->c, s = cfg->s, L2 = p->h.L2, L3 = p->h.L3, r2 = p->h.rho2, r3 = p->h.rho3;
    const double Mc = p->h.Mc, Mt = p->h.Mtip;
    const double t0 = L2 * c + L3, t1 = -L2 * s; /* the tip's position from the shoulder in link-3 axes */
    fv_load *ld;
    memset(u, 0, sizeof(fv_load) * FV_N_UNIT_LOADS);
    ld = &u[0]; /* rotation2: -M (e_z x P2), couples -Icv, -J3, -J2, -Itipv */
    ld->p2[0] = -0.0;
    ld->p2[1] = -r2;
    ld->p3[0] = -r3 * L2 * c;
    ld->p3[1] = -r3;
    ld->a3[0] = -r3 * L2 * s;
    ld->a3[1] = -0.0;
    ld->elbow_force[0] = -0.0;
    ld->elbow_force[1] = -Mc * L2;
    ld->elbow_moment = -p->Icv;
    ld->rotor3_moment = -p->J3;
    ld->hub2_moment = -p->J2;
    ld->tip_force[0] = Mt * t1;
    ld->tip_force[1] = -Mt * t0;
    ld->tip_moment = -p->Itipv;
    ld = &u[1]; /* rotation3: -M (e_z x P3), couples -J3, -Itipv */
    ld->p3[0] = -0.0;
    ld->p3[1] = -r3;
    ld->rotor3_moment = -p->J3;
    ld->tip_force[0] = -0.0;
    ld->tip_force[1] = -Mt * L3;
    ld->tip_moment = -p->Itipv;
    ld = &u[2]; /* centripetal2: M P2 */
    ld->a2[1] = r2;
    ld->a3[0] = r3 * L2 * c;
    ld->a3[1] = r3;
    ld->p3[0] = -r3 * L2 * s;
    ld->elbow_force[0] = Mc * L2;
    ld->tip_force[0] = Mt * t0;
    ld->tip_force[1] = Mt * t1;
    ld = &u[3]; /* centripetal3: M P3 */
    ld->a3[1] = r3;
    ld->tip_force[0] = Mt * L3;
    ld = &u[4]; /* uniform_e2 */
    ld->a2[0] = r2;
    ld->a3[0] = r3 * c;
    ld->p3[0] = -r3 * s;
    ld->elbow_force[0] = Mc;
    ld->tip_force[0] = Mt * c;
    ld->tip_force[1] = -Mt * s;
    ld = &u[5]; /* uniform_n2 */
    ld->p2[0] = r2;
    ld->a3[0] = r3 * s;
    ld->p3[0] = r3 * c;
    ld->elbow_force[1] = Mc;
    ld->tip_force[0] = Mt * s;
    ld->tip_force[1] = Mt * c;
    ld = &u[6]; /* centrifugal_ee: M (P2.e2) e2 */
    ld->a2[1] = r2;
    ld->a3[0] = r3 * c * L2;
    ld->a3[1] = r3 * c * c;
    ld->p3[0] = -r3 * s * L2;
    ld->p3[1] = -r3 * s * c;
    ld->elbow_force[0] = Mc * L2;
    ld->tip_force[0] = Mt * (L2 + c * L3) * c;
    ld->tip_force[1] = -Mt * (L2 + c * L3) * s;
    ld = &u[7]; /* centrifugal_en: M [(P2.e2) n2 + (P2.n2) e2] */
    ld->p2[1] = r2;
    ld->a3[0] = r3 * s * L2;
    ld->a3[1] = 2.0 * r3 * s * c;
    ld->p3[0] = r3 * c * L2;
    ld->p3[1] = r3 * (c * c - s * s);
    ld->elbow_force[1] = Mc * L2;
    ld->tip_force[0] = Mt * (s * L2 + 2.0 * s * c * L3);
    ld->tip_force[1] = Mt * (c * L2 + (c * c - s * s) * L3);
    ld = &u[8]; /* centrifugal_nn: M (P2.n2) n2 */
    ld->a3[1] = r3 * s * s;
    ld->p3[1] = r3 * s * c;
    ld->tip_force[0] = Mt * s * s * L3;
    ld->tip_force[1] = Mt * s * c * L3;
}

int fv_generalized_force(const fv_fields *f, const fv_load *ld, double *Q)
{
    const fv_config *cfg = &f->cfg;
    const fa_params *h = &cfg->p.h;
    int nq = fv_n_quad(f), n = f->n, k, q;
    fv_samples smp;
    double *t = (double *)malloc(sizeof(double) * 2 * nq), *w;
    if (!t) return -1;
    w = t + nq;
    fa_gauss_legendre(nq, t, w);
    if (fv_samples_compute(f, nq, &smp)) {
        free(t);
        return -1;
    }
    for (k = 0; k < n; k++) {
        const double *pt = smp.points; /* w3(L3), u3(L3), w2(L2), u2(L2), w2'(L2), w3'(L3), w2'(0), w3'(0) */
        double sw2 = 0.0, su2 = 0.0, sw3 = 0.0, su3 = 0.0, v;
        for (q = 0; q < nq; q++) {
            double u = 0.5 * (t[q] + 1.0), x2 = u * h->L2, x3 = u * h->L3;
            sw2 += smp.w2[k * nq + q] * (w[q] * (ld->p2[0] + ld->p2[1] * x2));
            su2 += smp.u2[k * nq + q] * (w[q] * (ld->a2[0] + ld->a2[1] * x2));
            sw3 += smp.w3[k * nq + q] * (w[q] * (ld->p3[0] + ld->p3[1] * x3));
            su3 += smp.u3[k * nq + q] * (w[q] * (ld->a3[0] + ld->a3[1] * x3));
        }
        v = (0.5 * h->L2) * (sw2 + su2);
        v += (0.5 * h->L3) * (sw3 + su3);
        v += ld->elbow_force[0] * pt[3 * n + k] + ld->elbow_force[1] * pt[2 * n + k] + ld->elbow_moment * pt[4 * n + k];
        v += ld->rotor3_moment * pt[7 * n + k];
        v += ld->tip_force[0] * pt[1 * n + k] + ld->tip_force[1] * pt[0 * n + k] + ld->tip_moment * pt[5 * n + k];
        if (cfg->spring2) v += (ld->tau2 + ld->hub2_moment) * pt[6 * n + k];
        if (cfg->spring3) v += ld->tau3 * (pt[7 * n + k] - pt[4 * n + k]);
        Q[k] = v;
    }
    fv_samples_free(&smp);
    free(t);
    return 0;
}

/* ------------------------------------------------------------------ outputs, the modal model */

void fv_output_matrix(const fv_fields *f, const fa_gauges *g, double *C)
{
    const fv_config *cfg = &f->cfg;
    const fa_params *h = &cfg->p.h;
    int n = f->n, k;
    for (k = 0; k < n; k++) {
        C[0 * n + k] = fv_field_value(f, k, FV_U3, h->L3, 0);
        C[1 * n + k] = fv_field_value(f, k, FV_W3, h->L3, 0);
        C[2 * n + k] = fv_field_value(f, k, FV_W2, 0.0, 1);
        C[3 * n + k] = fv_field_value(f, k, FV_W3, 0.0, 1) - fv_field_value(f, k, FV_W2, h->L2, 1);
        C[4 * n + k] = fv_field_value(f, k, FV_U2, g->x2, 1) - g->r2 * fv_field_value(f, k, FV_W2, g->x2, 2);
        C[5 * n + k] = fv_field_value(f, k, FV_U3, g->x3, 1) - g->r3 * fv_field_value(f, k, FV_W3, g->x3, 2);
        C[6 * n + k] = cfg->EI2 * fv_field_value(f, k, FV_W2, 0.0, 2);
        C[7 * n + k] = cfg->EI3 * fv_field_value(f, k, FV_W3, 0.0, 2);
    }
}

int fv_modal_model(const fv_fields *modes, const fa_gauges *g, int static_correction, double *B, double *C, double *D,
                   char *err)
{
    const fv_config *cfg = &modes->cfg;
    int n = modes->n, k, r, col, rigid = 0;
    if (fa_check_gauges(g, &cfg->p.h, err)) return -1;
    fv_output_matrix(modes, g, C);
    for (k = 0; k < n; k++) {
        B[k * FV_N_INPUTS + 0] = cfg->spring2 ? C[2 * n + k] : 0.0; /* w2'(0) */
        B[k * FV_N_INPUTS + 1] = cfg->spring3 ? C[3 * n + k] : 0.0; /* w3'(0) - w2'(L2) */
        B[k * FV_N_INPUTS + 2] = C[0 * n + k];                      /* u3(L3) */
        B[k * FV_N_INPUTS + 3] = C[1 * n + k];                      /* w3(L3) */
        if (modes->omega[k] == 0.0) rigid = 1;
    }
    for (r = 0; r < FV_N_OUTPUTS * FV_N_INPUTS; r++) D[r] = 0.0;
    if (static_correction && !rigid) { /* D = G - C W^-2 B, G the exact static gain (one static solve per input) */
        static const double unit[FV_N_INPUTS * FV_N_INPUTS] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
        fv_fields *s;
        double G[FV_N_OUTPUTS * FV_N_INPUTS];
        if (fv_forced_fields(cfg, 0.0, unit, FV_N_INPUTS, &s, err)) return -1;
        fv_output_matrix(s, g, G);
        fv_fields_free(s);
        for (r = 0; r < FV_N_OUTPUTS; r++)
            for (col = 0; col < FV_N_INPUTS; col++) {
                double cb = 0.0;
                for (k = 0; k < n; k++)
                    cb += C[r * n + k] * (B[k * FV_N_INPUTS + col] / (modes->omega[k] * modes->omega[k]));
                D[r * FV_N_INPUTS + col] = G[r * FV_N_INPUTS + col] - cb;
            }
    }
    return 0;
}

/* ------------------------------------------------------------------ flat API */

static int make_config(const fv_api_config *a, fv_config *cfg, char *err)
{
    fv_params p;
    memcpy(&p, a->params, sizeof(p));
    return fv_config_init(cfg, &p, a->theta3, a->spring2, a->K2, a->spring3, a->K3, err);
}

static int solve(const fv_api_config *a, fv_config *cfg, fv_fields **m, char *err)
{
    if (make_config(a, cfg, err)) return -1;
    return fv_solve_modes(cfg, a->n_modes, m, err);
}

static int gauges_of(const double *v, const fv_config *cfg, fa_gauges *g, char *err)
{
    memcpy(g, v, sizeof(*g));
    return fa_check_gauges(g, &cfg->p.h, err);
}

FA_API int flexarm_vertical_api_version(void) { return FLEXARM_VERTICAL_API_VERSION; }

FA_API int flexarm_vertical_count(const fv_api_config *a, int m, const double *omega, int *J, char *err)
{
    fv_config cfg;
    int i;
    if (make_config(a, &cfg, err)) return -1;
    for (i = 0; i < m; i++) J[i] = fv_count(&cfg, omega[i]);
    return 0;
}

FA_API int flexarm_vertical_det_h(const fv_api_config *a, int m, const double *omega, double *det, char *err)
{
    fv_config cfg;
    int i, s2, s3;
    if (make_config(a, &cfg, err)) return -1;
    for (i = 0; i < m; i++) {
        fv_series_masks(&cfg, omega[i], &s2, &s3);
        det[i] = fv_det_h(&cfg, omega[i], s2, s3);
    }
    return 0;
}

FA_API int flexarm_vertical_solve(const fv_api_config *a, const double *gauges, int static_correction, double *omega,
                                  double *B, double *C, double *D, char *err)
{
    fv_config cfg;
    fv_fields *m;
    fa_gauges g;
    int rc;
    if (make_config(a, &cfg, err) || gauges_of(gauges, &cfg, &g, err)) return -1;
    if (fv_solve_modes(&cfg, a->n_modes, &m, err)) return -1;
    memcpy(omega, m->omega, sizeof(double) * m->n);
    rc = fv_modal_model(m, &g, static_correction, B, C, D, err);
    fv_fields_free(m);
    return rc;
}

static int check_points(const fv_config *cfg, int which, int deriv, int np, const double *x, char *err)
{
    double L;
    int i;
    if (which < 0 || which > 3) {
        fa_format_error(err, "which = %d is not allowed: it must be 0 (w2), 1 (u2), 2 (w3) or 3 (u3)", which);
        return -1;
    }
    if (deriv < 0 || deriv > 4) {
        fa_format_error(err, "derivative = %d is out of range: it must be an integer in [0, 4]", deriv);
        return -1;
    }
    L = which < 2 ? cfg->p.h.L2 : cfg->p.h.L3;
    for (i = 0; i < np; i++)
        if (!(isfinite(x[i]) && x[i] >= -1e-12 * L && x[i] <= L * (1 + 1e-12))) {
            char r[40];
            fa_repr(x[i], r);
            fa_format_error(err, "x%d = %s m is out of range: points must be finite and lie in [0, %g] m",
                            which < 2 ? 2 : 3, r, L);
            return -1;
        }
    return 0;
}

FA_API int flexarm_vertical_fields(const fv_api_config *a, int which, int deriv, int np, const double *x, double *out,
                                   char *err)
{
    fv_config cfg;
    fv_fields *m;
    int k, i;
    if (make_config(a, &cfg, err) || check_points(&cfg, which, deriv, np, x, err)) return -1;
    if (fv_solve_modes(&cfg, a->n_modes, &m, err)) return -1;
    for (k = 0; k < m->n; k++)
        for (i = 0; i < np; i++) out[k * np + i] = fv_field_value(m, k, which, x[i], deriv);
    fv_fields_free(m);
    return 0;
}

FA_API int flexarm_vertical_products(const fv_api_config *a, double *M, double *K, char *err)
{
    fv_config cfg;
    fv_fields *m;
    int rc;
    if (solve(a, &cfg, &m, err)) return -1;
    rc = fv_inner_product(m, m, M) || fv_stiffness_product(m, m, K);
    if (rc) fa_format_error(err, "out of memory");
    fv_fields_free(m);
    return rc ? -1 : 0;
}

FA_API int flexarm_vertical_cross_products(const fv_api_config *a, const fv_api_config *b, double *M, double *K,
                                           char *err)
{
    fv_config ca, cb;
    fv_fields *ma, *mb;
    int rc;
    if (solve(a, &ca, &ma, err)) return -1;
    if (solve(b, &cb, &mb, err)) {
        fv_fields_free(ma);
        return -1;
    }
    rc = fv_inner_product(mb, ma, M) || fv_stiffness_product(mb, ma, K); /* b's weights */
    if (rc) fa_format_error(err, "out of memory");
    fv_fields_free(ma);
    fv_fields_free(mb);
    return rc ? -1 : 0;
}

FA_API int flexarm_vertical_static_outputs(const fv_api_config *a, const double *gauges, int nl, const double *u,
                                           double *y, char *err)
{
    fv_config cfg;
    fv_fields *s;
    fa_gauges g;
    if (make_config(a, &cfg, err) || gauges_of(gauges, &cfg, &g, err)) return -1;
    if (cfg.n_rigid) {
        fa_format_error(err, "K = 0.0 is not allowed for a static deflection: a free hinge has no static equilibrium "
                             "under load (K must be > 0)");
        return -1;
    }
    if (fv_forced_fields(&cfg, 0.0, u, nl, &s, err)) return -1;
    fv_output_matrix(s, &g, y);
    fv_fields_free(s);
    return 0;
}

FA_API int flexarm_vertical_unit_loads(const fv_api_config *a, double *loads, char *err)
{
    fv_config cfg;
    fv_load u[FV_N_UNIT_LOADS];
    if (make_config(a, &cfg, err)) return -1;
    fv_unit_loads(&cfg, u);
    memcpy(loads, u, sizeof(u));
    return 0;
}

static fv_load *copy_loads(int nl, const double *loads, char *err)
{
    fv_load *ld = (fv_load *)malloc(sizeof(fv_load) * (nl > 0 ? (size_t)nl : 1));
    if (!ld) fa_format_error(err, "out of memory");
    else if (nl > 0) memcpy(ld, loads, sizeof(fv_load) * (size_t)nl);
    return ld;
}

FA_API int flexarm_vertical_load_outputs(const fv_api_config *a, const double *gauges, double omega, int nl,
                                         const double *loads, double *y, char *err)
{
    fv_config cfg;
    fv_fields *s;
    fa_gauges g;
    fv_load *ld;
    int rc;
    if (make_config(a, &cfg, err) || gauges_of(gauges, &cfg, &g, err)) return -1;
    if (!(ld = copy_loads(nl, loads, err))) return -1;
    rc = fv_loaded_fields(&cfg, omega, ld, nl, &s, err);
    free(ld);
    if (rc) return -1;
    fv_output_matrix(s, &g, y);
    fv_fields_free(s);
    return 0;
}

FA_API int flexarm_vertical_load_fields(const fv_api_config *a, double omega, int nl, const double *loads, int which,
                                        int deriv, int np, const double *x, double *out, char *err)
{
    fv_config cfg;
    fv_fields *s;
    fv_load *ld;
    int rc, k, i;
    if (make_config(a, &cfg, err) || check_points(&cfg, which, deriv, np, x, err)) return -1;
    if (!(ld = copy_loads(nl, loads, err))) return -1;
    rc = fv_loaded_fields(&cfg, omega, ld, nl, &s, err);
    free(ld);
    if (rc) return -1;
    for (k = 0; k < s->n; k++)
        for (i = 0; i < np; i++) out[k * np + i] = fv_field_value(s, k, which, x[i], deriv);
    fv_fields_free(s);
    return 0;
}

FA_API int flexarm_vertical_generalized_force(const fv_api_config *a, const double *load, double *Q, char *err)
{
    fv_config cfg;
    fv_fields *m;
    fv_load ld;
    int j, rc;
    memcpy(&ld, load, sizeof(ld));
    for (j = 0; j < FV_LOAD_SIZE; j++)
        if (!isfinite(load[j])) {
            char r[40];
            fa_repr(load[j], r);
            fa_format_error(err, "load[%d] = %s is not allowed: it must be a finite number", j, r);
            return -1;
        }
    if (solve(a, &cfg, &m, err)) return -1;
    rc = fv_generalized_force(m, &ld, Q);
    if (rc) fa_format_error(err, "out of memory");
    fv_fields_free(m);
    return rc ? -1 : 0;
}
