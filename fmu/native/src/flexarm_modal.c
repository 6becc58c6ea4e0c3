/* Exact modes of the arm in C: bases, H(omega), Wittrick-Williams count, roots, shapes, maps (port of modal/). */
#include "flexarm_modal.h"
#include "flexarm_linalg.h"

#include <float.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

#define EPS DBL_EPSILON
#define SERIES_LIMIT 2.5
#define N_TERMS 8

void fa_format_error(char *err, const char *fmt, ...)
{
    va_list ap;
    if (!err) return;
    va_start(ap, fmt);
    vsnprintf(err, FA_ERRLEN, fmt, ap);
    va_end(ap);
}

/* Python's repr of a float: the shortest string that reads back to the same double ("5.0", "1e-05", "nan"). */
void fa_repr(double x, char *out)
{
    int p;
    if (isnan(x)) {
        strcpy(out, "nan");
        return;
    }
    if (isinf(x)) {
        strcpy(out, x > 0 ? "inf" : "-inf");
        return;
    }
    /* Python's repr: the shortest digits that round-trip, fixed notation for decimal exponents -4 .. 15 */
    for (p = 1; p <= 17; p++) {
        snprintf(out, 32, "%.*e", p - 1, x);
        if (strtod(out, NULL) == x) break;
    }
    if (p > 17) p = 17;
    {
        int e = atoi(strchr(out, 'e') + 1);
        if (e >= -4 && e < 16) {
            int dec = p - 1 - e;
            snprintf(out, 32, "%.*f", dec < 1 ? 1 : dec, x);
        } /* else: the shortest %e form is Python's (mantissa digits, exponent sign, two digits or more) */
    }
}

/* ------------------------------------------------------------------ validation */

int fa_check_positive(const char *name, double v, char *err)
{
    if (!(isfinite(v) && v > 0.0)) {
        char r[40];
        fa_repr(v, r);
        fa_format_error(err, "%s = %s is not allowed: it must be finite and > 0", name, r);
        return -1;
    }
    return 0;
}

int fa_check_nonnegative(const char *name, double v, char *err)
{
    if (!(isfinite(v) && v >= 0.0)) {
        char r[40];
        fa_repr(v, r);
        fa_format_error(err, "%s = %s is not allowed: it must be finite and >= 0", name, r);
        return -1;
    }
    return 0;
}

int fa_check_range(const char *name, double v, double lo, double hi, const char *unit, char *err)
{
    if (!(isfinite(v) && lo <= v && v <= hi)) {
        char r[40];
        fa_repr(v, r);
        fa_format_error(err, "%s = %s %s is out of range: it must lie in [%.6g, %.6g] %s", name, r, unit, lo, hi, unit);
        return -1;
    }
    return 0;
}

int fa_check_params(const fa_params *p, char *err)
{
    if (fa_check_positive("L2", p->L2, err) || fa_check_positive("L3", p->L3, err) || fa_check_positive("rho2", p->rho2, err)
        || fa_check_positive("rho3", p->rho3, err) || fa_check_positive("EI2", p->EI2, err)
        || fa_check_positive("EI3", p->EI3, err) || fa_check_positive("GJ2", p->GJ2, err))
        return -1;
    if (fa_check_nonnegative("Mc", p->Mc, err) || fa_check_nonnegative("Mtip", p->Mtip, err)
        || fa_check_nonnegative("Ic", p->Ic, err) || fa_check_nonnegative("Itip", p->Itip, err)
        || fa_check_nonnegative("J1", p->J1, err) || fa_check_nonnegative("b2", p->b2, err)
        || fa_check_nonnegative("Jc0", p->Jc0, err))
        return -1;
    if (!isfinite(p->Jc_sin2)) {
        char r[40];
        fa_repr(p->Jc_sin2, r);
        fa_format_error(err, "Jc_sin2 = %s is not allowed: it must be a finite number", r);
        return -1;
    }
    if (p->Jc0 + p->Jc_sin2 < 0.0) {
        char r[40], r0[40];
        fa_repr(p->Jc_sin2, r);
        fa_repr(p->Jc0, r0);
        fa_format_error(err,
                        "Jc_sin2 = %s is not allowed with Jc0 = %s: Jc0 + Jc_sin2 must be >= 0 so that "
                        "Jc(theta3) >= 0 at every elbow angle",
                        r, r0);
        return -1;
    }
    return 0;
}

int fa_check_gauges(const fa_gauges *g, const fa_params *p, char *err)
{
    if (fa_check_nonnegative("x2", g->x2, err) || fa_check_nonnegative("x3", g->x3, err)
        || fa_check_nonnegative("x2_shear", g->x2_shear, err) || fa_check_nonnegative("r2", g->r2, err)
        || fa_check_nonnegative("r3", g->r3, err) || fa_check_nonnegative("r2_shear", g->r2_shear, err))
        return -1;
    if (fa_check_range("x2", g->x2, 0.0, p->L2, "m", err) || fa_check_range("x3", g->x3, 0.0, p->L3, "m", err)
        || fa_check_range("x2_shear", g->x2_shear, 0.0, p->L2, "m", err))
        return -1;
    return 0;
}

int fa_config_init(fa_config *cfg, const fa_params *p, double theta2, double theta3, int pinned, double K1,
                   int root_twist, int torsion, char *err)
{
    int k, nd;
    int d_theta1 = -1, d_we, d_r2, d_t2 = -1, d_wt, d_rt;
    memset(cfg, 0, sizeof(*cfg));
    if (fa_check_params(p, err)) return -1;
    if (fa_check_range("theta2", theta2, 0.0, M_PI, "rad", err)) return -1;
    if (fa_check_range("theta3", theta3, -M_PI, M_PI, "rad", err)) return -1;
    if (pinned) {
        double s2 = sin(theta2);
        char r2[40];
        fa_repr(theta2, r2);
        if (fa_check_nonnegative("K1", K1, err)) return -1;
        if (s2 < FA_SIN_THETA2_MIN) {
            double lo = asin(FA_SIN_THETA2_MIN);
            fa_format_error(err,
                            "theta2 = %s rad is not allowed with the pinned-spring joint: sin(theta2) = %.3g must "
                            "be >= %g (theta2 in [%.6g, %.6g] rad), since the joint moment is EI2 sin(theta2) y2''(0)",
                            r2, s2, FA_SIN_THETA2_MIN, lo, M_PI - lo);
            return -1;
        }
        if (root_twist && !torsion) {
            fa_format_error(err, "root_twist = 1 needs torsion = 1: with torsion neglected T2 = 0 along link 2 and "
                                 "cannot take the root twist cot(theta2) y2'(0)");
            return -1;
        }
    }
    cfg->p = *p;
    cfg->theta2 = theta2;
    cfg->theta3 = theta3;
    cfg->pinned = pinned ? 1 : 0;
    cfg->root_twist = (pinned && root_twist) ? 1 : 0;
    cfg->torsion = torsion ? 1 : 0;
    cfg->K1 = pinned ? K1 : 0.0;
    cfg->c = cos(theta3);
    cfg->s = sin(theta3);
    cfg->s2 = sin(theta2);
    cfg->c2 = cos(theta2);
    cfg->Jc = p->Jc0 + p->Jc_sin2 * sin(theta3) * sin(theta3);
    cfg->ia = 0;
    cfg->ib = 4;
    k = 8;
    cfg->ic = -1;
    if (torsion) {
        cfg->ic = 8;
        k = 10;
    }
    cfg->it = -1;
    if (cfg->pinned) {
        cfg->it = k;
        k += 1;
    }
    cfg->size = k;
    cfg->row_tau1 = torsion ? 3 : 2;
    cfg->row_tip = k - 1;
    /* joint dofs: [theta1], w_e, r2, [t2], w_t, r_t */
    nd = 0;
    if (cfg->pinned) d_theta1 = nd++;
    d_we = nd++;
    d_r2 = nd++;
    if (torsion) d_t2 = nd++;
    d_wt = nd++;
    d_rt = nd++;
    cfg->nd = nd;
    /* link 2 bending ends: w(0) = 0, w'(0) = s2 theta1, w(L) = w_e, w'(L) = r2 */
    if (d_theta1 >= 0) cfg->T2b[1][d_theta1] = cfg->s2;
    cfg->T2b[2][d_we] = 1.0;
    cfg->T2b[3][d_r2] = 1.0;
    /* link 3: w(0) = w_e, w'(0) = c r2 - s t2, w(L) = w_t, w'(L) = r_t */
    cfg->T3b[0][d_we] = 1.0;
    cfg->T3b[1][d_r2] = cfg->c;
    if (d_t2 >= 0) cfg->T3b[1][d_t2] = -cfg->s;
    cfg->T3b[2][d_wt] = 1.0;
    cfg->T3b[3][d_rt] = 1.0;
    /* link 2 torsion: eta(0) = c2 theta1 (root twist) or 0, eta(L) = t2 */
    if (torsion) {
        if (cfg->root_twist) cfg->Tt[0][d_theta1] = cfg->c2;
        cfg->Tt[1][d_t2] = 1.0;
    }
    if (d_theta1 >= 0) {
        cfg->lmass[d_theta1] = p->J1;
        cfg->lstiff[d_theta1] = cfg->K1;
    }
    cfg->lmass[d_we] = p->Mc;
    cfg->lmass[d_r2] = p->Ic;
    if (d_t2 >= 0) cfg->lmass[d_t2] = cfg->Jc;
    cfg->lmass[d_wt] = p->Mtip;
    cfg->lmass[d_rt] = p->Itip;
    cfg->a2 = pow(p->rho2 / p->EI2, 0.25);
    cfg->a3 = pow(p->rho3 / p->EI3, 0.25);
    cfg->at = sqrt(p->b2 / p->GJ2);
    return 0;
}

/* ------------------------------------------------------------------ bases (modal/basis.py) */

/* COEF[k][j] = 1 / (4k + j)!, correctly rounded (as modal.basis._COEF) */
static const double COEF[N_TERMS][4] = {
    {1.0, 1.0, 0.5, 0.16666666666666666},
    {0.041666666666666664, 0.008333333333333333, 0.001388888888888889, 0.0001984126984126984},
    {2.48015873015873e-05, 2.7557319223985893e-06, 2.755731922398589e-07, 2.505210838544172e-08},
    {2.08767569878681e-09, 1.6059043836821613e-10, 1.1470745597729725e-11, 7.647163731819816e-13},
    {4.779477332387385e-14, 2.8114572543455206e-15, 1.5619206968586225e-16, 8.22063524662433e-18},
    {4.110317623312165e-19, 1.9572941063391263e-20, 8.896791392450574e-22, 3.8681701706306835e-23},
    {1.6117375710961184e-24, 6.446950284384474e-26, 2.4795962632247972e-27, 9.183689863795546e-29},
    {3.279889237069838e-30, 1.1309962886447718e-31, 3.7699876288159054e-33, 1.2161250415535181e-34}};

void fa_wavenumbers(const fa_config *cfg, double omega, double *lam, double *mu, double *kap)
{
    double w = fabs(omega);
    *lam = cfg->a2 * sqrt(w);
    *mu = cfg->a3 * sqrt(w);
    *kap = cfg->at * w;
}

static void series_masks(const fa_config *cfg, double omega, int *s2, int *s3)
{
    double lam, mu, kap;
    fa_wavenumbers(cfg, omega, &lam, &mu, &kap);
    *s2 = lam * cfg->p.L2 <= SERIES_LIMIT;
    *s3 = mu * cfg->p.L3 <= SERIES_LIMIT;
}

/* out[d][k]: d-th derivative (0..nd-1) of bending basis function k at x. */
void fa_bending_basis(double lam, double x, double L, int series, int nd, double out[][4])
{
    int d, j, k;
    if (series) {
        double l4 = lam * lam * lam * lam;
        double z4 = l4 * (x * x * x * x);
        double B[4], zk = 1.0, xj = 1.0;
        for (j = 0; j < 4; j++) B[j] = 0.0;
        for (k = 0; k < N_TERMS; k++) {
            for (j = 0; j < 4; j++) B[j] += zk * COEF[k][j];
            zk *= z4;
        }
        for (j = 0; j < 4; j++) {
            B[j] *= xj;
            xj *= x;
        }
        for (d = 0; d < nd; d++)
            for (j = 0; j < 4; j++) {
                double v = B[((j - d) % 4 + 4) % 4];
                out[d][j] = (j < d) ? l4 * v : v;
            }
    } else {
        double lx = lam * x, ld = 1.0;
        double e0 = exp(-lx), e1 = exp(-lam * (L - x));
        for (d = 0; d < nd; d++) {
            double ph = lx + 0.5 * M_PI * d;
            out[d][0] = ld * cos(ph);
            out[d][1] = ld * sin(ph);
            out[d][2] = ld * ((d % 2) ? -1.0 : 1.0) * e0;
            out[d][3] = ld * e1;
            ld *= lam;
        }
    }
}

/* out[d][k], d = 0, 1: torsion basis sin(kappa x)/kappa, cos(kappa x) and derivatives. */
void fa_torsion_basis(double kap, double x, int nd, double out[][2])
{
    double kx = kap * x;
    double e0 = (kx == 0.0) ? x : sin(kx) / kap;
    double e1 = cos(kx);
    double k2 = -(kap * kap);
    int d;
    for (d = 0; d < nd; d++) {
        double f = 1.0;
        int i;
        for (i = 0; i < d / 2; i++) f *= k2;
        if (d % 2 == 0) {
            out[d][0] = f * e0;
            out[d][1] = f * e1;
        } else {
            out[d][0] = f * e1;
            out[d][1] = f * k2 * e0;
        }
    }
}

/* End values at x = 0 and x = L: out[end][deriv][func]. */
void fa_bending_end(double lam, double L, int series, double out[2][4][4])
{
    if (series) {
        int d, j;
        memset(out[0], 0, sizeof(out[0]));
        for (d = 0; d < 4; d++) out[0][d][d] = 1.0;
        fa_bending_basis(lam, L, L, 1, 4, out[1]);
        (void)j;
    } else {
        fa_bending_basis(lam, 0.0, L, 0, 4, out[0]);
        fa_bending_basis(lam, L, L, 0, 4, out[1]);
    }
}

void fa_torsion_end(double kap, double L, double out[2][2][2])
{
    fa_torsion_basis(kap, 0.0, 2, out[0]);
    fa_torsion_basis(kap, L, 2, out[1]);
}

/* ------------------------------------------------------------------ H(omega) (modal/frequency.py _assemble) */

/* The rows of H (docs/model.md) from basis end values; `one` multiplies the constant entries (modal/frequency.py
   _assemble: one = 0 and the end values of a polynomial give a particular solution's contribution to each row). */
static void assemble(const fa_config *cfg, double B2[2][4][4], double B3[2][4][4], double Tb[2][2][2], double w2,
                     double one, double *H)
{
    const fa_params *p = &cfg->p;
    int n = cfg->size, r = 0, k;
    const int ia = cfg->ia, ib = cfg->ib, ic = cfg->ic, it = cfg->it;
    memset(H, 0, sizeof(double) * n * n);
#define HR(row, col) H[(row) * n + (col)]
    /* joint 1 */
    for (k = 0; k < 4; k++) HR(r, ia + k) = B2[0][0][k]; /* phi(0) = 0 */
    r++;
    for (k = 0; k < 4; k++) HR(r, ia + k) = B2[0][1][k]; /* phi'(0) = sin(theta2) theta1 */
    if (cfg->pinned) HR(r, it) = -cfg->s2 * one;
    r++;
    if (cfg->torsion) { /* eta(0) = cos(theta2) theta1 (root twist) or 0 */
        for (k = 0; k < 2; k++) HR(r, ic + k) = Tb[0][0][k];
        if (cfg->root_twist) HR(r, it) = -cfg->c2 * one;
        r++;
    }
    if (cfg->pinned) { /* sin EI2 phi''(0) + cos GJ2 eta'(0) = (K1 - w^2 J1) theta1 - tau1 */
        for (k = 0; k < 4; k++) HR(r, ia + k) = cfg->s2 * p->EI2 * B2[0][2][k];
        if (cfg->root_twist)
            for (k = 0; k < 2; k++) HR(r, ic + k) = cfg->c2 * p->GJ2 * Tb[0][1][k];
        HR(r, it) = -(cfg->K1 * one - w2 * p->J1 * one);
        r++;
    }
    /* elbow */
    for (k = 0; k < 4; k++) { /* (16) */
        HR(r, ia + k) = B2[1][0][k];
        HR(r, ib + k) = -B3[0][0][k];
    }
    r++;
    for (k = 0; k < 4; k++) { /* (17') */
        HR(r, ib + k) = B3[0][1][k];
        HR(r, ia + k) = -cfg->c * B2[1][1][k];
    }
    if (cfg->torsion)
        for (k = 0; k < 2; k++) HR(r, ic + k) = cfg->s * Tb[1][0][k];
    r++;
    for (k = 0; k < 4; k++) { /* (18') */
        HR(r, ia + k) = p->EI2 * B2[1][2][k] - w2 * p->Ic * B2[1][1][k];
        HR(r, ib + k) = -cfg->c * p->EI3 * B3[0][2][k];
    }
    r++;
    for (k = 0; k < 4; k++) { /* (19) */
        HR(r, ia + k) = p->EI2 * B2[1][3][k] + w2 * p->Mc * B2[1][0][k];
        HR(r, ib + k) = -p->EI3 * B3[0][3][k];
    }
    r++;
    if (cfg->torsion) { /* (20') */
        for (k = 0; k < 2; k++) HR(r, ic + k) = p->GJ2 * Tb[1][1][k] - w2 * cfg->Jc * Tb[1][0][k];
        for (k = 0; k < 4; k++) HR(r, ib + k) = cfg->s * p->EI3 * B3[0][2][k];
        r++;
    }
    /* tip */
    for (k = 0; k < 4; k++) HR(r, ib + k) = p->EI3 * B3[1][2][k] - w2 * p->Itip * B3[1][1][k];
    r++;
    for (k = 0; k < 4; k++) HR(r, ib + k) = p->EI3 * B3[1][3][k] + w2 * p->Mtip * B3[1][0][k]; /* = -F */
    r++;
#undef HR
}

void fa_h_matrix(const fa_config *cfg, double omega, int ser2, int ser3, int equilibrate, double *H)
{
    const fa_params *p = &cfg->p;
    int n = cfg->size;
    double lam, mu, kap, w2 = omega * omega;
    double B2[2][4][4], B3[2][4][4], Tb[2][2][2];
    fa_wavenumbers(cfg, omega, &lam, &mu, &kap);
    fa_bending_end(lam, p->L2, ser2, B2);
    fa_bending_end(mu, p->L3, ser3, B3);
    if (cfg->torsion) fa_torsion_end(kap, p->L2, Tb);
    assemble(cfg, B2, B3, Tb, w2, 1.0, H);
    if (equilibrate) {
        int i, j;
        for (i = 0; i < n; i++) {
            double m = 0.0;
            for (j = 0; j < n; j++)
                if (fabs(H[i * n + j]) > m) m = fabs(H[i * n + j]);
            if (m > 0.0)
                for (j = 0; j < n; j++) H[i * n + j] /= m;
        }
    }
}

double fa_det_h(const fa_config *cfg, double omega, int ser2, int ser3)
{
    double H[FA_MAX_SIZE * FA_MAX_SIZE];
    int piv[FA_MAX_SIZE], n = cfg->size, i, sg;
    double det;
    fa_h_matrix(cfg, omega, ser2, ser3, 1, H);
    sg = fa_lu(H, n, piv);
    if (sg == 0) return 0.0;
    det = (double)sg;
    for (i = 0; i < n; i++) det *= H[i * n + i];
    return det;
}

/* ------------------------------------------------------------------ Wittrick-Williams */

/* Member stiffness K = F D^-1 (4x4) from end displacements D and end forces F (rows: quantities, cols: functions). */
int fa_member_stiffness(int m, const double *D, const double *F, double *K)
{
    /* K D = F  ->  D^T K^T = F^T */
    double A[16], b[4];
    int piv[4], i, j;
    for (i = 0; i < m; i++)
        for (j = 0; j < m; j++) A[i * m + j] = D[j * m + i]; /* D^T */
    if (fa_lu(A, m, piv) == 0) {
        for (i = 0; i < m * m; i++) K[i] = NAN;
        return -1;
    }
    for (i = 0; i < m; i++) { /* row i of K: solve D^T x = F[i,:]^T */
        for (j = 0; j < m; j++) b[j] = F[i * m + j];
        fa_lu_solve(A, m, piv, b);
        for (j = 0; j < m; j++) K[i * m + j] = b[j];
    }
    return 0;
}

/* Exact dynamic stiffness of a bending member on (w(0), w'(0), w(L), w'(L)) from its basis end values B
   (modal.frequency.bending_member): end forces (EI w'''(0), -EI w''(0), -EI w'''(L), EI w''(L)) times the inverse
   of the end displacements. */
int fa_bending_member(double B[2][4][4], double EI, double *Km)
{
    double D[16], F[16];
    int j;
    for (j = 0; j < 4; j++) {
        D[0 * 4 + j] = B[0][0][j];
        D[1 * 4 + j] = B[0][1][j];
        D[2 * 4 + j] = B[1][0][j];
        D[3 * 4 + j] = B[1][1][j];
        F[0 * 4 + j] = EI * B[0][3][j];
        F[1 * 4 + j] = -EI * B[0][2][j];
        F[2 * 4 + j] = -EI * B[1][3][j];
        F[3 * 4 + j] = EI * B[1][2][j];
    }
    return fa_member_stiffness(4, D, F, Km);
}

/* Exact dynamic stiffness of a rod member (torsion or axial) on (u(0), u(L)) from the end values Tb of the basis
   sin(kx)/k, cos(kx) (modal.frequency.rod_member). */
int fa_rod_member(double Tb[2][2][2], double EA, double *Km)
{
    double D[4], F[4];
    int j;
    for (j = 0; j < 2; j++) {
        D[0 * 2 + j] = Tb[0][0][j];
        D[1 * 2 + j] = Tb[1][0][j];
        F[0 * 2 + j] = -EA * Tb[0][1][j];
        F[1 * 2 + j] = EA * Tb[1][1][j];
    }
    return fa_member_stiffness(2, D, F, Km);
}

/* K (nd x nd) += T^T Km T, T: m rows of `ldt` doubles (the first nd used). */
void fa_add_transformed(int nd, int m, const double *T, int ldt, const double *Km, double *K)
{
    /* K += T^T Km T, T: m x nd */
    int a, b, i, j;
    for (a = 0; a < nd; a++)
        for (b = 0; b < nd; b++) {
            double s = 0.0;
            for (i = 0; i < m; i++) {
                if (T[i * ldt + a] == 0.0) continue;
                for (j = 0; j < m; j++) s += T[i * ldt + a] * Km[i * m + j] * T[j * ldt + b];
            }
            K[a * nd + b] += s;
        }
}

int fa_dynamic_stiffness(const fa_config *cfg, double omega, double *K)
{
    const fa_params *p = &cfg->p;
    int ser2, ser3, nd = cfg->nd, i, j, ok = 0;
    double lam, mu, kap, B2[2][4][4], B3[2][4][4], Tb[2][2][2];
    double Km[16];
    fa_wavenumbers(cfg, omega, &lam, &mu, &kap);
    series_masks(cfg, omega, &ser2, &ser3);
    fa_bending_end(lam, p->L2, ser2, B2);
    fa_bending_end(mu, p->L3, ser3, B3);
    memset(K, 0, sizeof(double) * nd * nd);
    for (i = 0; i < 2; i++) {
        double(*B)[4][4] = i == 0 ? B2 : B3;
        double EI = i == 0 ? p->EI2 : p->EI3;
        if (fa_bending_member(B, EI, Km)) ok = -1;
        fa_add_transformed(nd, 4, i == 0 ? &cfg->T2b[0][0] : &cfg->T3b[0][0], FA_MAX_DOFS, Km, K);
    }
    if (cfg->torsion) {
        fa_torsion_end(kap, p->L2, Tb);
        if (fa_rod_member(Tb, p->GJ2, Km)) ok = -1;
        fa_add_transformed(nd, 2, &cfg->Tt[0][0], FA_MAX_DOFS, Km, K);
    }
    for (i = 0; i < nd; i++) K[i * nd + i] += cfg->lstiff[i] - omega * omega * cfg->lmass[i];
    for (i = 0; i < nd; i++)
        for (j = i + 1; j < nd; j++) {
            double a = 0.5 * (K[i * nd + j] + K[j * nd + i]);
            K[i * nd + j] = K[j * nd + i] = a;
        }
    for (i = 0; i < nd * nd; i++)
        if (!isfinite(K[i])) ok = -1;
    return ok;
}

int fa_negative_eigenvalue_count(const double *K, int n)
{
    double A[FA_LDL_MAX * FA_LDL_MAX], d[FA_LDL_MAX];
    int i, j, k, neg = 0, tiny = 0;
    for (i = 0; i < n; i++) {
        d[i] = sqrt(fabs(K[i * n + i]));
        if (d[i] == 0.0) d[i] = 1.0;
    }
    for (i = 0; i < n; i++)
        for (j = 0; j < n; j++) A[i * n + j] = K[i * n + j] / (d[i] * d[j]);
    for (k = 0; k < n; k++) {
        double piv = A[k * n + k];
        if (fabs(piv) < 1e-10) tiny = 1;
        if (piv < 0.0) neg++;
        if (piv == 0.0) piv = 1.0;
        for (i = k + 1; i < n; i++) {
            double col = A[i * n + k] / piv;
            for (j = k + 1; j < n; j++) A[i * n + j] -= col * A[k * n + j];
        }
    }
    if (tiny) {
        double B[FA_LDL_MAX * FA_LDL_MAX], ev[FA_LDL_MAX], V[FA_LDL_MAX * FA_LDL_MAX];
        memcpy(B, K, sizeof(double) * n * n);
        fa_eigh_jacobi(B, n, ev, V);
        neg = 0;
        for (i = 0; i < n; i++) neg += ev[i] < 0.0;
    }
    return neg;
}

int fa_bending_count(double b)
{
    double i = floor(b / M_PI);
    double x = 1.0 / cosh(fmin(b, 700.0)) - cos(b);
    double sg = (x > 0.0) - (x < 0.0);
    double par = fmod(i, 2.0) == 0.0 ? 1.0 : -1.0;
    return (int)(i - (1.0 - par * sg) / 2.0);
}

int fa_count(const fa_config *cfg, double omega)
{
    const fa_params *p = &cfg->p;
    double lam, mu, kap, K[FA_MAX_DOFS * FA_MAX_DOFS];
    int j0;
    fa_wavenumbers(cfg, omega, &lam, &mu, &kap);
    j0 = fa_bending_count(lam * p->L2) + fa_bending_count(mu * p->L3);
    if (cfg->torsion) j0 += (int)floor(kap * p->L2 / M_PI);
    if (fa_dynamic_stiffness(cfg, omega, K)) /* exactly on a member pole: step off it */
        fa_dynamic_stiffness(cfg, omega * (1.0 + 64 * EPS), K);
    return j0 + fa_negative_eigenvalue_count(K, cfg->nd);
}

static double frequency_scale(const fa_config *cfg)
{
    const fa_params *p = &cfg->p;
    double a = 1.8751 / p->L2;
    return a * a * sqrt(p->EI2 / p->rho2);
}

/* Growable arrays of points and counts for isolate. */
typedef struct {
    double *x;
    int *J;
    int n, cap;
} pts_t;

static int pts_reserve(pts_t *P, int cap)
{
    if (cap <= P->cap) return 0;
    {
        int c = P->cap ? P->cap : 128;
        double *nx;
        int *nJ;
        while (c < cap) c *= 2;
        nx = (double *)realloc(P->x, sizeof(double) * c);
        if (!nx) return -1;
        P->x = nx;
        nJ = (int *)realloc(P->J, sizeof(int) * c);
        if (!nJ) return -1;
        P->J = nJ;
        P->cap = c;
    }
    return 0;
}

/* The horizontal frequency equation as a root problem for the shared isolation, bisection and polishing. */
static int rp_count(const void *ctx, double omega) { return fa_count((const fa_config *)ctx, omega); }

static double rp_det(const void *ctx, double omega, int s2, int s3)
{
    return fa_det_h((const fa_config *)ctx, omega, s2, s3);
}

static void rp_series(const void *ctx, double omega, int *s2, int *s3)
{
    series_masks((const fa_config *)ctx, omega, s2, s3);
}

static int rp_singular(const void *ctx, double w)
{
    const fa_config *cfg = (const fa_config *)ctx;
    double H[FA_MAX_SIZE * FA_MAX_SIZE], sig[FA_MAX_SIZE], V[FA_MAX_SIZE * FA_MAX_SIZE];
    int s2, s3;
    series_masks(cfg, w, &s2, &s3);
    fa_h_matrix(cfg, w, s2, s3, 1, H);
    fa_svd_jacobi(H, cfg->size, sig, V);
    return !(sig[cfg->size - 1] > 1e-8 * sig[0]);
}

static void root_problem(const fa_config *cfg, fa_root_problem *rp)
{
    rp->ctx = cfg;
    rp->count = rp_count;
    rp->det = rp_det;
    rp->series = rp_series;
    rp->singular = rp_singular;
    rp->w0 = frequency_scale(cfg);
}

int fa_isolate(const fa_config *cfg, const int *ks, int nk, double *lo, double *hi, int *mult, char *err)
{
    fa_root_problem rp;
    root_problem(cfg, &rp);
    return fa_root_isolate(&rp, ks, nk, lo, hi, mult, err);
}

int fa_bisect(const fa_config *cfg, double lo, double hi, int k, double *root, char *err)
{
    fa_root_problem rp;
    root_problem(cfg, &rp);
    return fa_root_bisect(&rp, lo, hi, k, root, err);
}

int fa_polish(const fa_config *cfg, double lo, double hi, int k, double *root, char *err)
{
    fa_root_problem rp;
    root_problem(cfg, &rp);
    return fa_root_polish(&rp, lo, hi, k, root, err);
}

/* Brackets [lo, hi] with count(lo) < k <= count(hi) holding one root each (modal/frequency.py RootFinder.isolate);
   mult > 1 where several roots coincide to 8 ulp. */
int fa_root_isolate(const fa_root_problem *rp, const int *ks, int nk, double *lo, double *hi, int *mult, char *err)
{
    int kmax = 0, i, r, top, ng = 96;
    double w0 = rp->w0;
    pts_t G = {0}, P = {0};
    int *pos = NULL, *need = NULL;
    int rc = -1;
    for (i = 0; i < nk; i++)
        if (ks[i] > kmax) kmax = ks[i];
    if (pts_reserve(&G, ng)) goto oom;
    for (i = 0; i < ng; i++) {
        G.x[i] = w0 * pow(2.0, (i - 48) / 4.0);
        G.J[i] = rp->count(rp->ctx, G.x[i]);
    }
    G.n = ng;
    while (G.J[G.n - 1] < kmax) {
        double last = G.x[G.n - 1];
        if (G.n > 4096) {
            fa_format_error(err, "root isolation failed: fewer than %d natural frequencies below %.6g rad/s", kmax,
                            last);
            goto done;
        }
        if (pts_reserve(&G, G.n + 64)) goto oom;
        for (i = 1; i <= 64; i++) {
            G.x[G.n] = last * pow(2.0, i / 4.0);
            G.J[G.n] = rp->count(rp->ctx, G.x[G.n]);
            G.n++;
        }
    }
    for (top = 0; top < G.n && G.J[top] < kmax; top++) {
    }
    if (pts_reserve(&P, top + 2)) goto oom;
    P.x[0] = 0.0;
    P.J[0] = 0;
    for (i = 0; i <= top; i++) {
        P.x[i + 1] = G.x[i];
        P.J[i + 1] = G.J[i] > P.J[i] ? G.J[i] : P.J[i];
    }
    P.n = top + 2;
    pos = (int *)malloc(sizeof(int) * nk);
    need = (int *)malloc(sizeof(int) * nk);
    if (!pos || !need) goto oom;
    for (r = 0; r < 400; r++) {
        int any = 0, nnew = 0, q, m, kk;
        for (i = 0; i < nk; i++) {
            int a = 0, b = P.n; /* first index with J >= k (J is non-decreasing) */
            while (a < b) {
                int mid = (a + b) / 2;
                if (P.J[mid] < ks[i]) a = mid + 1;
                else b = mid;
            }
            pos[i] = a;
            lo[i] = P.x[a - 1];
            hi[i] = P.x[a];
            mult[i] = P.J[a] - P.J[a - 1];
            need[i] = mult[i] > 1 && (hi[i] - lo[i] > 8 * EPS * hi[i]);
            any |= need[i];
        }
        if (!any) break;
        /* subdivide each distinct interval that still holds several roots into 8 */
        {
            int nint = 0;
            for (i = 0; i < nk; i++) {
                int dup = 0;
                if (!need[i]) continue;
                for (q = 0; q < i; q++)
                    if (need[q] && pos[q] == pos[i]) dup = 1;
                if (!dup) nint++;
            }
            nnew = 7 * nint;
        }
        if (pts_reserve(&P, P.n + nnew)) goto oom;
        /* process intervals from the highest position down so that earlier indices stay valid */
        for (kk = P.n; kk >= 1; kk--) {
            int hit = 0;
            double x0, x1, step, nx[7];
            int nJ[7];
            for (i = 0; i < nk; i++)
                if (need[i] && pos[i] == kk) hit = 1;
            if (!hit) continue;
            x0 = P.x[kk - 1];
            x1 = P.x[kk];
            step = (x1 - x0) / 8.0;
            for (m = 0; m < 7; m++) {
                nx[m] = (m + 1) * step + x0;
                nJ[m] = rp->count(rp->ctx, nx[m]);
            }
            memmove(P.x + kk + 7, P.x + kk, sizeof(double) * (P.n - kk));
            memmove(P.J + kk + 7, P.J + kk, sizeof(int) * (P.n - kk));
            for (m = 0; m < 7; m++) {
                P.x[kk + m] = nx[m];
                P.J[kk + m] = nJ[m];
            }
            P.n += 7;
        }
        for (i = 1; i < P.n; i++)
            if (P.J[i] < P.J[i - 1]) P.J[i] = P.J[i - 1]; /* the count never decreases */
    }
    for (i = 0; i < nk; i++)
        if (mult[i] <= 1) mult[i] = 1;
    rc = 0;
    goto done;
oom:
    fa_format_error(err, "out of memory in root isolation");
done:
    free(G.x);
    free(G.J);
    free(P.x);
    free(P.J);
    free(pos);
    free(need);
    return rc;
}

static double sgn(double x) { return (double)((x > 0.0) - (x < 0.0)); }

/* Root k in [lo, hi] by bisection on the count, to a few ulp; checked on H (modal/frequency.py bisect). */
int fa_root_bisect(const fa_root_problem *rp, double lo, double hi, int k, double *root, char *err)
{
    double w;
    int it;
    for (it = 0; it < 200; it++) {
        double mid;
        if (!(hi - lo > 4 * EPS * hi)) break;
        mid = 0.5 * (lo + hi);
        if (rp->count(rp->ctx, mid) >= k) hi = mid;
        else lo = mid;
    }
    w = 0.5 * (lo + hi);
    if (!rp->singular(rp->ctx, w)) {
        fa_format_error(err,
                        "root isolation failed near %.17g rad/s: the Wittrick-Williams count changes there but H is "
                        "not singular; the parameters are numerically ill-conditioned (extreme stiffness or length "
                        "ratios)",
                        w);
        return -1;
    }
    *root = w;
    return 0;
}

/* Root in a bracket holding one root (Chandrupatla on det H). Where det H shows no sign change (two roots
   closer than its round-off), the bracket is narrowed by bisection on the count of root number k (k >= 1;
   k <= 0: an error instead). */
int fa_root_polish(const fa_root_problem *rp, double lo, double hi, int k, double *root, char *err)
{
    const double xtol = 1e-14;
    int s2, s3, it;
    double a, b, c, fa, fb, fc, t = 0.5;
    rp->series(rp->ctx, hi, &s2, &s3);
    if (lo < hi * 1e-12) lo = hi * 1e-12; /* det H vanishes at omega = 0: start just above */
    a = hi;
    b = lo;
    fa = rp->det(rp->ctx, a, s2, s3);
    fb = rp->det(rp->ctx, b, s2, s3);
    if (sgn(fa) * sgn(fb) > 0) {
        if (k >= 1) return fa_root_bisect(rp, lo, hi, k, root, err);
        fa_format_error(err,
                        "root polishing failed: det H does not change sign over the bracket (%.17g, %.17g) rad/s "
                        "that the Wittrick-Williams count isolated; the parameters are numerically ill-conditioned "
                        "(extreme stiffness or length ratios)",
                        lo, hi);
        return -1;
    }
    if (fa == 0.0 || fb == 0.0) {
        *root = fa == 0.0 ? a : b;
        return 0;
    }
    c = a;
    fc = fa;
    for (it = 0; it < 100; it++) {
        double xt = a + t * (b - a), ft = rp->det(rp->ctx, xt, s2, s3);
        double xm, fm, tol, tl, xi, ph, tq, lim;
        if (sgn(ft) == sgn(fa)) {
            c = a;
            fc = fa;
        } else {
            c = b;
            fc = fb;
            b = a;
            fb = fa;
        }
        a = xt;
        fa = ft;
        if (fabs(fa) < fabs(fb)) {
            xm = a;
            fm = fa;
        } else {
            xm = b;
            fm = fb;
        }
        tol = 2 * EPS * fabs(xm) + xtol * fabs(xm);
        tl = tol / fabs(b - a);
        if (tl > 0.5 || fm == 0.0) {
            *root = xm;
            return 0;
        }
        xi = (a - b) / (c - b);
        ph = (fa - fb) / (fc - fb);
        tq = fa / (fb - fa) * fc / (fb - fc) + (c - a) / (b - a) * fa / (fc - fa) * fb / (fc - fb);
        t = (ph * ph < xi && (1 - ph) * (1 - ph) < 1 - xi) ? tq : 0.5;
        if (isnan(t)) t = 0.5;
        lim = tl < 0.5 ? tl : 0.5;
        if (t < lim) t = lim;
        if (t > 1 - lim) t = 1 - lim;
    }
    *root = 0.5 * (a + b);
    return 0;
}

/* ------------------------------------------------------------------ fields (modal/modes.py) */

fa_fields *fa_fields_new(const fa_config *cfg, int n)
{
    fa_fields *f = (fa_fields *)calloc(1, sizeof(fa_fields));
    if (!f) return NULL;
    f->cfg = *cfg;
    f->n = n;
    f->omega = (double *)calloc((size_t)n * (4 + FA_MAX_SIZE) + 1, sizeof(double));
    f->ser2 = (unsigned char *)calloc((size_t)2 * n + 1, 1);
    if (!f->omega || !f->ser2) {
        fa_fields_free(f);
        return NULL;
    }
    f->lam = f->omega + n;
    f->mu = f->lam + n;
    f->kap = f->mu + n;
    f->coef = f->kap + n;
    f->ser3 = f->ser2 + n;
    return f;
}

void fa_fields_free(fa_fields *f)
{
    if (!f) return;
    free(f->omega);
    free(f->ser2);
    free(f->poly);
    free(f);
}

/* ------------------------------------------------------------------ polynomials (numpy.polynomial.polynomial) */

/* The `deriv`-th derivative of the m ascending coefficients c, in place (numpy's polyder; zero if deriv >= m). */
int fa_poly_der(double *c, int m, int deriv)
{
    int i, j;
    if (deriv <= 0) return m;
    if (deriv >= m) {
        c[0] = 0.0 * c[0];
        return 1;
    }
    for (i = 0; i < deriv; i++) {
        m -= 1;
        for (j = 1; j <= m; j++) c[j - 1] = j * c[j]; /* ascending: c[j] is still the old coefficient */
    }
    return m;
}

/* Horner, as numpy's polyval. */
double fa_poly_val(const double *c, int m, double x)
{
    double v = c[m - 1] + x * 0.0;
    int i;
    for (i = m - 2; i >= 0; i--) v = c[i] + v * x;
    return v;
}

/* Value at x of the `deriv`-th derivative of the m coefficients c. */
double fa_poly_value(const double *c, int m, double x, int deriv)
{
    double d[FA_POLY2];
    memcpy(d, c, sizeof(double) * m);
    m = fa_poly_der(d, m, deriv);
    return fa_poly_val(d, m, x);
}

static int poly_any(const double *c, int m)
{
    int i;
    for (i = 0; i < m; i++)
        if (c[i] != 0.0) return 1;
    return 0;
}

/* Field k's particular polynomial of y2 (which 0), y3 (1) or T2 (2) and its size; NULL if none. */
static const double *field_poly(const fa_fields *f, int k, int which, int *m)
{
    const double *c;
    if (!f->poly) return NULL;
    c = f->poly + (size_t)k * FA_NPOLY + (which == 0 ? 0 : (which == 1 ? FA_POLY2 : FA_POLY2 + FA_POLY3));
    *m = which == 2 ? FA_POLYT : FA_POLY2;
    return poly_any(c, *m) ? c : NULL;
}

static void fields_set_omega(fa_fields *f, int k, double w)
{
    int s2, s3;
    f->omega[k] = w;
    fa_wavenumbers(&f->cfg, w, &f->lam[k], &f->mu[k], &f->kap[k]);
    series_masks(&f->cfg, w, &s2, &s3);
    f->ser2[k] = (unsigned char)s2;
    f->ser3[k] = (unsigned char)s3;
}

static double clip(double x, double lo, double hi) { return x < lo ? lo : (x > hi ? hi : x); }

double fa_field_value(const fa_fields *f, int k, int which, double x, int deriv)
{
    const fa_config *cfg = &f->cfg;
    const double *c = f->coef + (size_t)k * FA_MAX_SIZE;
    double v = 0.0;
    int j;
    if (which == 0 || which == 1) {
        double B[5][4];
        double L = which == 0 ? cfg->p.L2 : cfg->p.L3;
        int off = which == 0 ? cfg->ia : cfg->ib;
        fa_bending_basis(which == 0 ? f->lam[k] : f->mu[k], clip(x, 0.0, L), L, which == 0 ? f->ser2[k] : f->ser3[k],
                      deriv + 1, B);
        for (j = 0; j < 4; j++) v += B[deriv][j] * c[off + j];
    } else {
        double T[3][2];
        if (!cfg->torsion) return 0.0;
        fa_torsion_basis(f->kap[k], clip(x, 0.0, cfg->p.L2), deriv + 1, T);
        for (j = 0; j < 2; j++) v += T[deriv][j] * c[cfg->ic + j];
    }
    if (f->poly) { /* exact forced fields: plus the particular solution (modal.loads.LoadedFieldSet) */
        int m;
        const double *pc = field_poly(f, k, which, &m);
        if (pc) v += fa_poly_value(pc, m, x, deriv);
    }
    return v;
}

double fa_theta1(const fa_fields *f, int k)
{
    return f->cfg.it < 0 ? 0.0 : f->coef[(size_t)k * FA_MAX_SIZE + f->cfg.it];
}

int fa_n_quad(const fa_fields *f)
{
    double ml = 0.0, mm = 0.0, lamL;
    int k;
    for (k = 0; k < f->n; k++) {
        if (f->lam[k] > ml) ml = f->lam[k];
        if (f->mu[k] > mm) mm = f->mu[k];
    }
    lamL = fmax(ml * f->cfg.p.L2, mm * f->cfg.p.L3);
    return 32 + 4 * (((int)(1.5 * lamL)) / 4);
}

static double legendre(int n, double x, double *dp)
{
    double p0 = 1.0, p1 = x;
    int j;
    for (j = 2; j <= n; j++) {
        double p2 = ((2.0 * j - 1.0) * x * p1 - (j - 1.0) * p0) / j;
        p0 = p1;
        p1 = p2;
    }
    *dp = n * (x * p1 - p0) / (x * x - 1.0);
    return p1;
}

/* Gauss-Legendre nodes (ascending) and weights on [-1, 1], Newton on the three-term recurrence. */
void fa_gauss_legendre(int n, double *t, double *w)
{
    int i, it;
    for (i = 0; i < (n + 1) / 2; i++) {
        double x = cos(M_PI * (i + 0.75) / (n + 0.5)), dp, p;
        for (it = 0; it < 100; it++) {
            double dx;
            p = legendre(n, x, &dp);
            dx = p / dp;
            x -= dx;
            if (fabs(dx) < 1e-15) break;
        }
        p = legendre(n, x, &dp);
        (void)p;
        t[n - 1 - i] = x;
        t[i] = -x;
        w[i] = w[n - 1 - i] = 2.0 / ((1.0 - x * x) * dp * dp);
    }
    if (n % 2 == 1) t[n / 2] = 0.0;
}

int fa_samples_compute(const fa_fields *f, int nq, fa_samples *s)
{
    const fa_config *cfg = &f->cfg;
    const fa_params *p = &cfg->p;
    int n = f->n, k, q, j;
    double *t = (double *)malloc(sizeof(double) * 2 * nq), *w;
    memset(s, 0, sizeof(*s));
    if (!t) return -1;
    w = t + nq;
    s->n = n;
    s->nq = nq;
    s->y2 = (double *)calloc((size_t)6 * n * nq + 6 * n + 1, sizeof(double));
    if (!s->y2) {
        free(t);
        return -1;
    }
    s->y2xx = s->y2 + n * nq;
    s->y3 = s->y2xx + n * nq;
    s->y3xx = s->y3 + n * nq;
    s->t2 = s->y3xx + n * nq;
    s->t2x = s->t2 + n * nq;
    s->points = s->t2x + n * nq;
    fa_gauss_legendre(nq, t, w);
    for (k = 0; k < n; k++) {
        const double *c = f->coef + (size_t)k * FA_MAX_SIZE;
        double B[3][4], T[2][2];
        for (q = 0; q <= nq; q++) {
            double u = q < nq ? 0.5 * (t[q] + 1.0) : 1.0;
            double x2 = q < nq ? u * p->L2 : p->L2, x3 = q < nq ? u * p->L3 : p->L3;
            double v0 = 0, v1 = 0, v2 = 0;
            fa_bending_basis(f->lam[k], x2, p->L2, f->ser2[k], 3, B);
            for (j = 0; j < 4; j++) {
                v0 += B[0][j] * c[cfg->ia + j];
                v1 += B[1][j] * c[cfg->ia + j];
                v2 += B[2][j] * c[cfg->ia + j];
            }
            if (f->poly) {
                int m;
                const double *pc = field_poly(f, k, 0, &m);
                if (pc) {
                    v0 += fa_poly_value(pc, m, x2, 0);
                    v1 += fa_poly_value(pc, m, x2, 1);
                    v2 += fa_poly_value(pc, m, x2, 2);
                }
            }
            if (q < nq) {
                s->y2[k * nq + q] = v0;
                s->y2xx[k * nq + q] = v2;
            } else {
                s->points[0 * n + k] = v0;
                s->points[1 * n + k] = v1;
            }
            v0 = v1 = v2 = 0;
            fa_bending_basis(f->mu[k], x3, p->L3, f->ser3[k], 3, B);
            for (j = 0; j < 4; j++) {
                v0 += B[0][j] * c[cfg->ib + j];
                v1 += B[1][j] * c[cfg->ib + j];
                v2 += B[2][j] * c[cfg->ib + j];
            }
            if (f->poly) {
                int m;
                const double *pc = field_poly(f, k, 1, &m);
                if (pc) {
                    v0 += fa_poly_value(pc, m, x3, 0);
                    v1 += fa_poly_value(pc, m, x3, 1);
                    v2 += fa_poly_value(pc, m, x3, 2);
                }
            }
            if (q < nq) {
                s->y3[k * nq + q] = v0;
                s->y3xx[k * nq + q] = v2;
            } else {
                s->points[2 * n + k] = v0;
                s->points[3 * n + k] = v1;
            }
            if (cfg->torsion) {
                fa_torsion_basis(f->kap[k], x2, 2, T);
                v0 = T[0][0] * c[cfg->ic] + T[0][1] * c[cfg->ic + 1];
                v1 = T[1][0] * c[cfg->ic] + T[1][1] * c[cfg->ic + 1];
                if (f->poly) {
                    int m;
                    const double *pc = field_poly(f, k, 2, &m);
                    if (pc) {
                        v0 += fa_poly_value(pc, m, x2, 0);
                        v1 += fa_poly_value(pc, m, x2, 1);
                    }
                }
                if (q < nq) {
                    s->t2[k * nq + q] = v0;
                    s->t2x[k * nq + q] = v1;
                } else {
                    s->points[4 * n + k] = v0;
                }
            }
        }
        s->points[5 * n + k] = fa_theta1(f, k);
    }
    /* keep the weights with the samples: store them after use by the caller via recompute */
    free(t);
    return 0;
}

void fa_samples_free(fa_samples *s)
{
    free(s->y2);
    memset(s, 0, sizeof(*s));
}

static int products(const fa_fields *a, const fa_fields *b, double *M, int stiffness)
{
    const fa_params *p = &a->cfg.p;
    int nq = fa_n_quad(a), nb = fa_n_quad(b), i, j, q;
    fa_samples sa, sb;
    double *t, *w, wt[6];
    if (nb > nq) nq = nb;
    t = (double *)malloc(sizeof(double) * 2 * nq);
    if (!t) return -1;
    w = t + nq;
    fa_gauss_legendre(nq, t, w);
    if (fa_samples_compute(a, nq, &sa)) {
        free(t);
        return -1;
    }
    if (fa_samples_compute(b, nq, &sb)) {
        fa_samples_free(&sa);
        free(t);
        return -1;
    }
    wt[0] = p->Mc;
    wt[1] = p->Ic;
    wt[2] = p->Mtip;
    wt[3] = p->Itip;
    wt[4] = a->cfg.Jc;
    wt[5] = a->cfg.pinned ? p->J1 : 0.0;
    for (i = 0; i < a->n; i++)
        for (j = 0; j < b->n; j++) {
            double s22 = 0, s33 = 0, stt = 0, m;
            const double *y2a = stiffness ? sa.y2xx : sa.y2, *y2b = stiffness ? sb.y2xx : sb.y2;
            const double *y3a = stiffness ? sa.y3xx : sa.y3, *y3b = stiffness ? sb.y3xx : sb.y3;
            const double *tta = stiffness ? sa.t2x : sa.t2, *ttb = stiffness ? sb.t2x : sb.t2;
            for (q = 0; q < nq; q++) {
                s22 += y2a[i * nq + q] * w[q] * y2b[j * nq + q];
                s33 += y3a[i * nq + q] * w[q] * y3b[j * nq + q];
                stt += tta[i * nq + q] * w[q] * ttb[j * nq + q];
            }
            if (stiffness) {
                m = (0.5 * p->L2 * p->EI2) * s22 + (0.5 * p->L3 * p->EI3) * s33;
                if (a->cfg.torsion && b->cfg.torsion) m += (0.5 * p->L2 * p->GJ2) * stt;
                m += a->cfg.K1 * sa.points[5 * a->n + i] * sb.points[5 * b->n + j];
            } else {
                int r;
                m = (0.5 * p->L2 * p->rho2) * s22 + (0.5 * p->L3 * p->rho3) * s33;
                if (a->cfg.torsion && b->cfg.torsion) m += (0.5 * p->L2 * p->b2) * stt;
                for (r = 0; r < 6; r++) m += sa.points[r * a->n + i] * wt[r] * sb.points[r * b->n + j];
            }
            M[i * b->n + j] = m;
        }
    fa_samples_free(&sa);
    fa_samples_free(&sb);
    free(t);
    return 0;
}

int fa_inner_product(const fa_fields *a, const fa_fields *b, double *M) { return products(a, b, M, 0); }

int fa_stiffness_product(const fa_fields *a, const fa_fields *b, double *K) { return products(a, b, K, 1); }

/* Cholesky factor L (lower, row-major) of a symmetric positive definite m x m matrix A; -1 if not definite. */
int fa_cholesky(const double *A, int m, double *L)
{
    int i, j, k;
    memset(L, 0, sizeof(double) * m * m);
    for (j = 0; j < m; j++) {
        double d = A[j * m + j];
        for (k = 0; k < j; k++) d -= L[j * m + k] * L[j * m + k];
        if (!(d > 0.0)) return -1;
        L[j * m + j] = sqrt(d);
        for (i = j + 1; i < m; i++) {
            double v = A[i * m + j];
            for (k = 0; k < j; k++) v -= L[i * m + k] * L[j * m + k];
            L[i * m + j] = v / L[j * m + j];
        }
    }
    return 0;
}

/* Inverse of a lower-triangular m x m matrix (row-major), by forward substitution on the unit vectors. */
void fa_lower_inverse(const double *L, int m, double *Li)
{
    int i, j, k;
    memset(Li, 0, sizeof(double) * m * m);
    for (j = 0; j < m; j++)
        for (i = j; i < m; i++) {
            double v = (i == j) ? 1.0 : 0.0;
            for (k = j; k < i; k++) v -= L[i * m + k] * Li[k * m + j];
            Li[i * m + j] = v / L[i * m + i];
        }
}

/* Rayleigh-Ritz in the span of the m fields k..k+m-1 of n fields (coefficients coef, `stride` per field), with
   their mass and strain-energy products M, K (n x n): K x = w^2 M x with M-orthonormal x; the fields' coefficients
   become (L^-T X)^T times the old ones, L the Cholesky factor of the cluster's mass block (modal/modes.py).
   Returns 0, -1 if that block is not positive definite, -2 out of memory. */
int fa_ritz_cluster(double *coef, int stride, int k, int m, const double *M, const double *K, int n)
{
    size_t mm = (size_t)m * m;
    double *w = (double *)calloc(7 * mm + m + (size_t)m * stride, sizeof(double));
    double *Mg, *Kg, *L, *Li, *A, *X, *T, *ev, *C0;
    int a, b, c, d, rc = 0;
    if (!w) return -2;
    Mg = w;
    Kg = Mg + mm;
    L = Kg + mm;
    Li = L + mm;
    A = Li + mm;
    X = A + mm;
    T = X + mm;
    ev = T + mm;
    C0 = ev + m;
    for (a = 0; a < m; a++)
        for (b = 0; b < m; b++) {
            Mg[a * m + b] = M[(k + a) * n + k + b];
            Kg[a * m + b] = K[(k + a) * n + k + b];
        }
    if (fa_cholesky(Mg, m, L)) {
        rc = -1;
        goto done;
    }
    fa_lower_inverse(L, m, Li);
    for (a = 0; a < m; a++) /* A = Li Kg Li^T */
        for (b = 0; b < m; b++) {
            double v = 0.0;
            for (c = 0; c < m; c++)
                for (d = 0; d < m; d++) v += Li[a * m + c] * Kg[c * m + d] * Li[b * m + d];
            A[a * m + b] = v;
        }
    for (a = 0; a < m; a++) /* symmetrize the round-off */
        for (b = 0; b < a; b++) A[a * m + b] = A[b * m + a] = 0.5 * (A[a * m + b] + A[b * m + a]);
    fa_eigh_jacobi(A, m, ev, X);
    for (b = 0; b < m; b++) /* T = Li^T X: T[b, a] = sum_c Li[c, b] X[c, a] */
        for (a = 0; a < m; a++) {
            double v = 0.0;
            for (c = 0; c < m; c++) v += Li[c * m + b] * X[c * m + a];
            T[b * m + a] = v;
        }
    memcpy(C0, coef + (size_t)k * stride, sizeof(double) * m * stride);
    for (a = 0; a < m; a++) /* new_a = sum_b T[b, a] old_b */
        for (c = 0; c < stride; c++) {
            double v = 0.0;
            for (b = 0; b < m; b++) v += T[b * m + a] * C0[b * stride + c];
            coef[(size_t)(k + a) * stride + c] = v;
        }
done:
    free(w);
    return rc;
}

int fa_solve_modes(const fa_config *cfg, int n_modes, fa_fields **out, char *err)
{
    int n = n_modes, size = cfg->size, i, j, k, nk;
    int rigid = cfg->pinned && cfg->K1 == 0.0;
    int ks[FA_MAX_MODES], mult[FA_MAX_MODES], gsize[FA_MAX_MODES];
    double lo[FA_MAX_MODES], hi[FA_MAX_MODES], basis[FA_MAX_MODES];
    double *M = NULL, *K = NULL, factors[FA_MAX_MODES];
    fa_fields *f = NULL;
    fa_samples smp;
    int any_cluster = 0;
    *out = NULL;
    if (n < 1 || n > FA_MAX_MODES) {
        fa_format_error(err, "n_modes = %d is out of range: it must be an integer in [1, %d]", n, FA_MAX_MODES);
        return -1;
    }
    f = fa_fields_new(cfg, n);
    if (!f) goto oom;
    nk = 0;
    for (k = rigid ? 2 : 1; k <= n; k++) ks[nk++] = k;
    fields_set_omega(f, 0, 0.0);
    if (nk > 0) { /* coincident roots (multiplicity > 1) come back as repeated values of omega */
        if (fa_isolate(cfg, ks, nk, lo, hi, mult, err)) goto fail;
        for (i = 0; i < nk; i++) {
            double w;
            if (mult[i] == 1) {
                if (fa_polish(cfg, lo[i], hi[i], ks[i], &w, err)) goto fail;
            } else {
                w = 0.5 * (lo[i] + hi[i]);
            }
            fields_set_omega(f, ks[i] - 1, w);
        }
    }
    /* clusters: consecutive roots closer than FA_CLUSTER_RTOL (relative); their fields solve the link equations at
       the cluster's mean frequency (the basis frequency), the reported frequencies stay the individual roots */
    for (k = 0; k < n; k++) basis[k] = f->omega[k];
    for (k = 0; k < n; k = j) {
        for (j = k + 1; j < n && !(f->omega[j] - f->omega[j - 1] > FA_CLUSTER_RTOL * f->omega[j]); j++) {
        }
        gsize[k] = j - k;
        for (i = k + 1; i < j; i++) gsize[i] = 0;
        if (j - k > 1) {
            double mean = 0.0;
            any_cluster = 1;
            for (i = k; i < j; i++) mean += f->omega[i];
            mean /= (double)(j - k);
            for (i = k; i < j; i++) {
                double w = f->omega[i];
                basis[i] = mean;
                fields_set_omega(f, i, mean); /* wavenumbers and bases at the mean */
                f->omega[i] = w;
            }
        }
    }
    /* null vectors of H at each basis frequency (SVD); a cluster of m takes the m smallest singular vectors */
    for (k = 0; k < n; k += gsize[k]) {
        double H[FA_MAX_SIZE * FA_MAX_SIZE], sig[FA_MAX_SIZE], V[FA_MAX_SIZE * FA_MAX_SIZE];
        int m = gsize[k], r;
        fa_h_matrix(cfg, basis[k], f->ser2[k], f->ser3[k], 1, H);
        fa_svd_jacobi(H, size, sig, V);
        for (r = 0; r < m; r++) {
            double *c = f->coef + (size_t)(k + r) * FA_MAX_SIZE;
            for (j = 0; j < size; j++) c[j] = V[j * size + (size - 1 - r)];
        }
    }
    M = (double *)malloc(sizeof(double) * n * n);
    if (!M) goto oom;
    if (fa_inner_product(f, f, M)) goto oom;
    for (k = 0; k < n; k++) factors[k] = 1.0 / sqrt(M[k * n + k]);
    if (any_cluster) { /* Rayleigh-Ritz in each cluster's span, plain normalization of the single roots */
        K = (double *)malloc(sizeof(double) * n * n);
        if (!K) goto oom;
        if (fa_stiffness_product(f, f, K)) goto oom;
        for (k = 0; k < n; k += gsize[k]) {
            int m = gsize[k], rc;
            if (m > 1) {
                rc = fa_ritz_cluster(f->coef, FA_MAX_SIZE, k, m, M, K, n);
                if (rc == -2) goto oom;
                if (rc) {
                    fa_format_error(err, "mode shapes failed near %.17g rad/s: the mass matrix of the %d nearly "
                                         "coincident roots there is not positive definite", basis[k], m);
                    goto fail;
                }
            } else {
                for (j = 0; j < FA_MAX_SIZE; j++) f->coef[(size_t)k * FA_MAX_SIZE + j] *= factors[k];
            }
        }
        for (k = 0; k < n; k++) factors[k] = 1.0;
    }
    /* deterministic sign: tip deflection positive (else elbow twist, else elbow deflection, else theta1) */
    if (fa_samples_compute(f, 1, &smp)) goto oom;
    for (k = 0; k < n; k++) {
        static const int rows[4] = {2, 4, 0, 5};
        double ref[4], scale = 0.0;
        int r;
        for (r = 0; r < 4; r++) {
            ref[r] = smp.points[rows[r] * n + k] * factors[k];
            if (fabs(ref[r]) > scale) scale = fabs(ref[r]);
        }
        for (r = 0; r < 4; r++)
            if (fabs(ref[r]) > 1e-6 * fmax(scale, 1e-300)) {
                factors[k] = copysign(factors[k], ref[r]);
                break;
            }
    }
    fa_samples_free(&smp);
    for (k = 0; k < n; k++)
        for (j = 0; j < FA_MAX_SIZE; j++) f->coef[(size_t)k * FA_MAX_SIZE + j] *= factors[k];
    free(M);
    free(K);
    *out = f;
    return 0;
oom:
    fa_format_error(err, "out of memory in solve_modes");
fail:
    free(M);
    free(K);
    fa_fields_free(f);
    return -1;
}

/* ------------------------------------------------------------------ loads (modal/loads.py) */

/* an fa_load is FA_LOAD_SIZE consecutive doubles (the flat API copies it as such) */
typedef char fa_load_is_flat[sizeof(fa_load) == FA_LOAD_SIZE * sizeof(double) ? 1 : -1];

void fa_rigid_rotation_field(const fa_config *cfg, fa_rigid_field *r)
{
    /* the exact rotation about the vertical axis for the clamped joint and the complete joint kinematics; the
       paper's pinned joint (T2(0) = 0) turns the arm about link 2's in-plane normal */
    int exact = !cfg->pinned || cfg->root_twist;
    double t0 = exact ? cfg->c2 : 0.0;
    r->slope2 = cfg->s2;
    r->twist2 = t0;
    r->slope3 = cfg->c * cfg->s2 - cfg->s * t0;
    r->y3_root = cfg->p.L2 * cfg->s2;
    r->tip = r->y3_root + r->slope3 * cfg->p.L3;
}

void fa_rigid_rotation_load(const fa_config *cfg, fa_load *ld)
{
    const fa_params *p = &cfg->p;
    fa_rigid_field r;
    fa_rigid_rotation_field(cfg, &r);
    ld->q2[0] = -0.0;
    ld->q2[1] = -p->rho2 * r.slope2;
    ld->q3[0] = -p->rho3 * r.y3_root;
    ld->q3[1] = -p->rho3 * r.slope3;
    ld->m2 = -p->b2 * r.twist2;
    ld->elbow_force = -p->Mc * r.y3_root;
    ld->elbow_moment = -p->Ic * r.slope2;
    ld->elbow_torque = -cfg->Jc * r.twist2;
    ld->tip_force = -p->Mtip * r.tip;
    ld->tip_moment = -p->Itip * r.slope3;
    ld->tau1 = cfg->pinned ? -p->J1 : 0.0;
}

void fa_coriolis_loads(const fa_config *cfg, fa_load *c2l, fa_load *c3l)
{
    const fa_params *p = &cfg->p;
    double s2 = cfg->s2, c2 = cfg->c2, ca3 = cos(cfg->theta2 - cfg->theta3), Jc = cfg->Jc;
    memset(c2l, 0, sizeof(*c2l));
    memset(c3l, 0, sizeof(*c3l));
    c2l->q2[1] = -2.0 * p->rho2 * c2;
    c2l->q3[0] = -2.0 * p->rho3 * p->L2 * c2;
    c2l->q3[1] = -2.0 * p->rho3 * ca3;
    c2l->m2 = p->b2 * s2;
    /* link 2's sections swing with theta2: a twisting couple b2 sin(theta2) and a bending couple b2 cos(theta2) per
       length; the uniform bending couple does the virtual work of a force of its size at the elbow (y2(0) = 0) */
    c2l->elbow_force = -2.0 * p->Mc * p->L2 * c2 + p->b2 * c2;
    c2l->elbow_moment = -(2.0 * p->Ic - Jc) * c2;
    c2l->elbow_torque = Jc * s2;
    c2l->tip_force = -2.0 * p->Mtip * (p->L2 * c2 + p->L3 * ca3);
    c2l->tip_moment = -2.0 * p->Itip * ca3;
    c3l->q3[1] = 2.0 * p->rho3 * ca3;
    c3l->tip_force = 2.0 * p->Mtip * p->L3 * ca3;
    c3l->tip_moment = 2.0 * p->Itip * ca3;
}

void fa_input_loads(const fa_config *cfg, fa_load *loads)
{
    memset(loads, 0, sizeof(fa_load) * FA_N_INPUTS);
    loads[0].tau1 = 1.0;
    loads[1].tip_force = 1.0;
    fa_rigid_rotation_load(cfg, &loads[2]);
    fa_coriolis_loads(cfg, &loads[3], &loads[4]);
}

/* Virtual work of ld on each field from its samples at the nq Gauss-Legendre nodes t (weights w). */
static void generalized_force_samples(const fa_fields *f, const fa_samples *s, const double *t, const double *w,
                                      const fa_load *ld, double *Q)
{
    const fa_params *p = &f->cfg.p;
    int n = f->n, nq = s->nq, k, q;
    for (k = 0; k < n; k++) Q[k] = 0.0;
    if (ld->q2[0] != 0.0 || ld->q2[1] != 0.0 || ld->elbow_force != 0.0 || ld->elbow_moment != 0.0) {
        for (k = 0; k < n; k++) {
            double sum = 0.0;
            for (q = 0; q < nq; q++) {
                double x2 = 0.5 * (t[q] + 1.0) * p->L2;
                sum += s->y2[k * nq + q] * (w[q] * (ld->q2[0] + ld->q2[1] * x2));
            }
            Q[k] += 0.5 * p->L2 * sum;
            Q[k] += ld->elbow_force * s->points[0 * n + k];
            if (ld->elbow_moment != 0.0) Q[k] += ld->elbow_moment * s->points[1 * n + k];
        }
    }
    if (ld->q3[0] != 0.0 || ld->q3[1] != 0.0 || ld->tip_force != 0.0 || ld->tip_moment != 0.0) {
        for (k = 0; k < n; k++) {
            double sum = 0.0;
            for (q = 0; q < nq; q++) {
                double x3 = 0.5 * (t[q] + 1.0) * p->L3;
                sum += s->y3[k * nq + q] * (w[q] * (ld->q3[0] + ld->q3[1] * x3));
            }
            Q[k] += 0.5 * p->L3 * sum;
            Q[k] += ld->tip_force * s->points[2 * n + k];
            if (ld->tip_moment != 0.0) Q[k] += ld->tip_moment * s->points[3 * n + k];
        }
    }
    if (f->cfg.torsion && (ld->m2 != 0.0 || ld->elbow_torque != 0.0)) {
        for (k = 0; k < n; k++) {
            double sum = 0.0;
            for (q = 0; q < nq; q++) sum += s->t2[k * nq + q] * w[q];
            Q[k] += 0.5 * p->L2 * ld->m2 * sum + ld->elbow_torque * s->points[4 * n + k];
        }
    }
    if (f->cfg.pinned)
        for (k = 0; k < n; k++) Q[k] += ld->tau1 * s->points[5 * n + k];
}

int fa_generalized_force(const fa_fields *f, const fa_load *ld, double *Q)
{
    int nq = fa_n_quad(f);
    fa_samples smp;
    double *t = (double *)malloc(sizeof(double) * 2 * nq);
    if (!t) return -1;
    fa_gauss_legendre(nq, t, t + nq);
    if (fa_samples_compute(f, nq, &smp)) {
        free(t);
        return -1;
    }
    generalized_force_samples(f, &smp, t, t + nq, ld, Q);
    fa_samples_free(&smp);
    free(t);
    return 0;
}

/* ------------------------------------------------------------------ exact static solutions (modal.loads.forced_fields) */

/* Right-hand side of the unequilibrated H v = rhs for the point loads (modal.loads._point_rhs). */
static void point_rhs(const fa_config *cfg, const fa_load *ld, double *rhs)
{
    int e = 2 + cfg->torsion + cfg->pinned, n = cfg->size; /* first elbow row: (16) */
    memset(rhs, 0, sizeof(double) * n);
    if (cfg->pinned) rhs[cfg->row_tau1] = -ld->tau1;
    rhs[e + 2] = ld->elbow_moment;                   /* (18'): the elbow's bending balance = M_e */
    rhs[e + 3] = -ld->elbow_force;                   /* (19): the elbow's shear balance = -F_e */
    if (cfg->torsion) rhs[e + 4] = ld->elbow_torque; /* (20'): the elbow's torque balance = T_e */
    rhs[n - 2] = ld->tip_moment;                     /* the tip's moment balance = M_t */
    rhs[n - 1] = -ld->tip_force;                     /* the tip's shear balance = -F_t */
}

/* Static polynomial particular solutions of the distributed loads (modal.loads._particular at omega = 0):
   EI y'''' = a + b x gives (a x^4/24 + b x^5/120)/EI, GJ T'' = -m gives -m x^2/(2 GJ). */
static void static_particular(const fa_config *cfg, const fa_load *ld, double *poly)
{
    const fa_params *p = &cfg->p;
    double *c2 = poly, *c3 = poly + FA_POLY2, *ct = poly + FA_POLY2 + FA_POLY3;
    memset(poly, 0, sizeof(double) * FA_NPOLY);
    c2[4] = ld->q2[0] / (24.0 * p->EI2);
    c2[5] = ld->q2[1] / (120.0 * p->EI2);
    c3[4] = ld->q3[0] / (24.0 * p->EI3);
    c3[5] = ld->q3[1] / (120.0 * p->EI3);
    if (cfg->torsion && ld->m2 != 0.0) ct[2] = -ld->m2 / (2.0 * p->GJ2);
}

/* Values and derivatives 0..nd-1 of the polynomial c (m coefficients) at x = 0 and x = L, into
   out0[k * stride] and outL[k * stride] (modal.loads.poly_end_values). */
void fa_poly_ends(const double *c, int m, double L, int nd, double *out0, double *outL, int stride)
{
    double d[FA_POLY2];
    int k;
    memcpy(d, c, sizeof(double) * m);
    for (k = 0; k < nd; k++) {
        out0[k * stride] = fa_poly_val(d, m, 0.0);
        outL[k * stride] = fa_poly_val(d, m, L);
        if (m > 1) m = fa_poly_der(d, m, 1);
        else d[0] = 0.0;
    }
}

int fa_static_fields(const fa_config *cfg, const fa_load *loads, int nl, fa_fields **out, char *err)
{
    static const char *names[FA_LOAD_SIZE] = {"q2[0]", "q2[1]", "q3[0]", "q3[1]", "m2", "elbow_force",
                                              "elbow_moment", "elbow_torque", "tip_force", "tip_moment", "tau1"};
    int n = cfg->size, i, j, k, piv[FA_MAX_SIZE];
    double H[FA_MAX_SIZE * FA_MAX_SIZE], A[FA_MAX_SIZE * FA_MAX_SIZE], Hp[FA_MAX_SIZE * FA_MAX_SIZE];
    double sig[FA_MAX_SIZE], V[FA_MAX_SIZE * FA_MAX_SIZE], scale[FA_MAX_SIZE], rhs[FA_MAX_SIZE];
    fa_fields *f;
    *out = NULL;
    if (cfg->pinned && cfg->K1 == 0.0) {
        fa_format_error(err, "K1 = 0.0 is not allowed for a static deflection: a free joint has no static "
                             "equilibrium under load (K1 must be > 0)");
        return -1;
    }
    for (k = 0; k < nl; k++) {
        double v[FA_LOAD_SIZE];
        memcpy(v, &loads[k], sizeof(v));
        for (j = 0; j < FA_LOAD_SIZE; j++)
            if (!isfinite(v[j])) {
                char r[40];
                fa_repr(v[j], r);
                fa_format_error(err, "%s = %s is not allowed: it must be a finite number", names[j], r);
                return -1;
            }
    }
    f = fa_fields_new(cfg, nl);
    if (f) f->poly = (double *)calloc((size_t)nl * FA_NPOLY + 1, sizeof(double));
    if (!f || !f->poly) {
        fa_fields_free(f);
        fa_format_error(err, "out of memory");
        return -1;
    }
    for (k = 0; k < nl; k++) fields_set_omega(f, k, 0.0);
    fa_h_matrix(cfg, 0.0, f->ser2[0], f->ser3[0], 0, H);
    for (i = 0; i < n; i++) {
        double m = 0.0;
        for (j = 0; j < n; j++) m = fmax(m, fabs(H[i * n + j]));
        scale[i] = m;
        for (j = 0; j < n; j++) H[i * n + j] /= m;
    }
    memcpy(A, H, sizeof(A));
    fa_svd_jacobi(A, n, sig, V);
    if (!(sig[n - 1] > 0.0) || sig[0] / sig[n - 1] > 1e13) {
        fa_format_error(err, "omega = 0.0 rad/s is (numerically) a natural frequency of this configuration: the "
                             "forced response is unbounded there");
        fa_fields_free(f);
        return -1;
    }
    fa_lu(H, n, piv);
    for (k = 0; k < nl; k++) {
        double *poly = f->poly + (size_t)k * FA_NPOLY;
        double B2[2][4][4], B3[2][4][4], Tb[2][2][2];
        static_particular(cfg, &loads[k], poly);
        /* the particular solution's contribution to every row: H assembled from its end values in function slot
           0 of each link (constant entries, which multiply theta1, switched off) */
        memset(B2, 0, sizeof(B2));
        memset(B3, 0, sizeof(B3));
        memset(Tb, 0, sizeof(Tb));
        fa_poly_ends(poly, FA_POLY2, cfg->p.L2, 4, &B2[0][0][0], &B2[1][0][0], 4);
        fa_poly_ends(poly + FA_POLY2, FA_POLY3, cfg->p.L3, 4, &B3[0][0][0], &B3[1][0][0], 4);
        if (cfg->torsion)
            fa_poly_ends(poly + FA_POLY2 + FA_POLY3, FA_POLYT, cfg->p.L2, 2, &Tb[0][0][0], &Tb[1][0][0], 2);
        assemble(cfg, B2, B3, Tb, 0.0, 0.0, Hp);
        point_rhs(cfg, &loads[k], rhs);
        for (i = 0; i < n; i++) {
            double part = Hp[i * n + cfg->ia] + Hp[i * n + cfg->ib];
            part = part + (cfg->torsion ? Hp[i * n + cfg->ic] : 0.0);
            rhs[i] = (rhs[i] - part) / scale[i];
        }
        fa_lu_solve(H, n, piv, rhs);
        for (j = 0; j < n; j++) f->coef[(size_t)k * FA_MAX_SIZE + j] = rhs[j];
    }
    *out = f;
    return 0;
}

int fa_static_field(const fa_config *cfg, double tau1, double tip_force, fa_fields **out, char *err)
{
    fa_load ld;
    memset(&ld, 0, sizeof(ld));
    ld.tau1 = tau1;
    ld.tip_force = tip_force;
    return fa_static_fields(cfg, &ld, 1, out, err);
}

void fa_output_matrix(const fa_fields *f, const fa_gauges *g, double *C)
{
    const fa_config *cfg = &f->cfg;
    int n = f->n, k;
    fa_rigid_field rf;
    fa_rigid_rotation_field(cfg, &rf);
    for (k = 0; k < n; k++) {
        double th1 = fa_theta1(f, k);
        C[0 * n + k] = fa_field_value(f, k, 1, cfg->p.L3, 0);
        C[1 * n + k] = th1;
        C[2 * n + k] = -g->r2 * fa_field_value(f, k, 0, g->x2, 2);
        C[3 * n + k] = -g->r3 * fa_field_value(f, k, 1, g->x3, 2);
        C[4 * n + k] = g->r2_shear * fa_field_value(f, k, 2, g->x2_shear, 1);
        C[5 * n + k] = cfg->s2 * cfg->p.EI2 * fa_field_value(f, k, 0, 0.0, 2)
                       + cfg->c2 * cfg->p.GJ2 * fa_field_value(f, k, 2, 0.0, 1);
        /* the tip deflection relative to the rigid arm at the actual joint angle */
        C[6 * n + k] = C[0 * n + k] - rf.tip * th1;
    }
}

int fa_modal_model(const fa_fields *modes, const fa_gauges *g, int static_correction, double *B, double *C,
                   double *D, double *eta, char *err)
{
    int n = modes->n, k, r, col, rigid = 0, nq;
    fa_load loads[FA_N_INPUTS];
    fa_samples smp;
    double *t, Q[FA_MAX_MODES];
    if (fa_check_gauges(g, &modes->cfg.p, err)) return -1;
    for (k = 0; k < n; k++) {
        B[k * FA_N_INPUTS + 0] = fa_theta1(modes, k);
        B[k * FA_N_INPUTS + 1] = fa_field_value(modes, k, 1, modes->cfg.p.L3, 0);
        if (eta) eta[k] = fa_field_value(modes, k, 2, modes->cfg.p.L2, 0);
        if (modes->omega[k] == 0.0) rigid = 1;
    }
    /* columns 2..: the virtual work of the rigid-rotation and Coriolis loads on each mode */
    fa_input_loads(&modes->cfg, loads);
    nq = fa_n_quad(modes);
    t = (double *)malloc(sizeof(double) * 2 * nq);
    if (!t || fa_samples_compute(modes, nq, &smp)) {
        free(t);
        fa_format_error(err, "out of memory in the modal model");
        return -1;
    }
    fa_gauss_legendre(nq, t, t + nq);
    for (col = 2; col < FA_N_INPUTS; col++) {
        generalized_force_samples(modes, &smp, t, t + nq, &loads[col], Q);
        for (k = 0; k < n; k++) B[k * FA_N_INPUTS + col] = Q[k];
    }
    fa_samples_free(&smp);
    free(t);
    fa_output_matrix(modes, g, C);
    for (r = 0; r < FA_N_OUTPUTS * FA_N_INPUTS; r++) D[r] = 0.0;
    if (static_correction && !rigid) { /* D = G - C W^-2 B, G the exact static gain */
        fa_fields *s;
        double G[FA_N_OUTPUTS * FA_N_INPUTS];
        if (fa_static_fields(&modes->cfg, loads, FA_N_INPUTS, &s, err)) return -1;
        fa_output_matrix(s, g, G);
        fa_fields_free(s);
        for (r = 0; r < FA_N_OUTPUTS; r++)
            for (col = 0; col < FA_N_INPUTS; col++) {
                double cb = 0.0;
                for (k = 0; k < n; k++)
                    cb += C[r * n + k] * (B[k * FA_N_INPUTS + col] / (modes->omega[k] * modes->omega[k]));
                D[r * FA_N_INPUTS + col] = G[r * FA_N_INPUTS + col] - cb;
            }
    }
    return 0;
}

/* ------------------------------------------------------------------ exact modal step */

/* One mode with w > 0 (fmu.engine._coefficients): closed forms for every damping, without overflow for large
   w dt and without cancellation in 1 - p00 for small w dt. */
static void step_mode(double w, double zeta, double dt, double *p00, double *p01, double *p10, double *p11, double *g0,
                      double *g1)
{
    double w2 = w * w, omp;
    if (zeta == 0.0) {
        double x = w * dt, c = cos(x), sn = sin(x), half = sin(0.5 * x), hw = half / w;
        *p00 = c;
        *p01 = sn / w;
        *p10 = -w * sn;
        *p11 = c;
        *g0 = 2.0 * (hw * hw); /* (1 - cos x) / w^2 */
        *g1 = *p01;
        return;
    }
    if (zeta < 1.0) {
        double sig = zeta * w, wd = w * sqrt(1.0 - zeta * zeta), x = wd * dt, e = exp(-sig * dt), c = cos(x);
        double half;
        *p01 = e * sin(x) / wd;
        half = sin(0.5 * x);
        omp = -expm1(-sig * dt) + 2.0 * e * half * half - sig * *p01;
        *p00 = 1.0 - omp;
        *p11 = e * c - sig * *p01;
    } else if (zeta == 1.0) {
        double e = exp(-w * dt);
        *p01 = e * dt;
        omp = -expm1(-w * dt) - w * *p01;
        *p00 = 1.0 - omp;
        *p11 = e - w * *p01;
    } else { /* overdamped: roots r1 = -w / k, r2 = -w k with k = zeta + sqrt(zeta^2 - 1) */
        double k = zeta + sqrt(zeta * zeta - 1.0), r1 = -w / k, r2 = -w * k;
        double e1 = exp(r1 * dt), e2 = exp(r2 * dt), d = r2 - r1;
        *p01 = (e1 - e2) / (-d);
        omp = (-r2 * expm1(r1 * dt) + r1 * expm1(r2 * dt)) / d;
        *p00 = 1.0 - omp;
        *p11 = (r2 * e2 - r1 * e1) / d;
    }
    *p10 = -w2 * *p01;
    *g0 = omp / w2;
    *g1 = *p01;
}

void fa_step_coefficients(int n, const double *w, double zeta, double dt, double *p00, double *p01, double *p10,
                          double *p11, double *g0, double *g1)
{
    int k;
    for (k = 0; k < n; k++) {
        if (w[k] == 0.0) { /* rigid mode: q'' = Q */
            p00[k] = 1.0;
            p01[k] = dt;
            p10[k] = 0.0;
            p11[k] = 1.0;
            g0[k] = 0.5 * dt * dt;
            g1[k] = dt;
        } else {
            step_mode(w[k], zeta, dt, &p00[k], &p01[k], &p10[k], &p11[k], &g0[k], &g1[k]);
        }
    }
}

/* ------------------------------------------------------------------ dense linear algebra */

int fa_lu(double *A, int n, int *piv)
{
    int i, j, k, sg = 1;
    for (k = 0; k < n; k++) {
        int p = k;
        double m = fabs(A[k * n + k]);
        for (i = k + 1; i < n; i++)
            if (fabs(A[i * n + k]) > m) {
                m = fabs(A[i * n + k]);
                p = i;
            }
        piv[k] = p;
        if (m == 0.0) return 0;
        if (p != k) {
            for (j = 0; j < n; j++) {
                double t = A[k * n + j];
                A[k * n + j] = A[p * n + j];
                A[p * n + j] = t;
            }
            sg = -sg;
        }
        for (i = k + 1; i < n; i++) {
            double l = A[i * n + k] / A[k * n + k];
            A[i * n + k] = l;
            for (j = k + 1; j < n; j++) A[i * n + j] -= l * A[k * n + j];
        }
    }
    return sg;
}

void fa_lu_solve(const double *LU, int n, const int *piv, double *b)
{
    int i, j;
    for (i = 0; i < n; i++) {
        int p = piv[i];
        if (p != i) {
            double t = b[i];
            b[i] = b[p];
            b[p] = t;
        }
    }
    for (i = 0; i < n; i++)
        for (j = 0; j < i; j++) b[i] -= LU[i * n + j] * b[j];
    for (i = n - 1; i >= 0; i--) {
        for (j = i + 1; j < n; j++) b[i] -= LU[i * n + j] * b[j];
        b[i] /= LU[i * n + i];
    }
}

/* One-sided (Hestenes) Jacobi SVD of a square matrix: A V = U Sigma. sigma descending, V[:, j] its vector. */
void fa_svd_jacobi(double *A, int n, double *sigma, double *V)
{
    int i, j, k, sweep;
    int order[64];
    double tmpV[64 * 64], tmps[64];
    for (i = 0; i < n; i++)
        for (j = 0; j < n; j++) V[i * n + j] = (i == j) ? 1.0 : 0.0;
    for (sweep = 0; sweep < 80; sweep++) {
        int rotated = 0;
        for (i = 0; i < n - 1; i++)
            for (j = i + 1; j < n; j++) {
                double alpha = 0, beta = 0, gamma = 0, zeta, t, c, s;
                for (k = 0; k < n; k++) {
                    double ai = A[k * n + i], aj = A[k * n + j];
                    alpha += ai * ai;
                    beta += aj * aj;
                    gamma += ai * aj;
                }
                if (gamma == 0.0 || fabs(gamma) <= EPS * sqrt(alpha * beta)) continue;
                rotated = 1;
                zeta = (beta - alpha) / (2.0 * gamma);
                t = (zeta >= 0 ? 1.0 : -1.0) / (fabs(zeta) + sqrt(1.0 + zeta * zeta));
                c = 1.0 / sqrt(1.0 + t * t);
                s = c * t;
                for (k = 0; k < n; k++) {
                    double ai = A[k * n + i], aj = A[k * n + j];
                    A[k * n + i] = c * ai - s * aj;
                    A[k * n + j] = s * ai + c * aj;
                    ai = V[k * n + i];
                    aj = V[k * n + j];
                    V[k * n + i] = c * ai - s * aj;
                    V[k * n + j] = s * ai + c * aj;
                }
            }
        if (!rotated) break;
    }
    for (j = 0; j < n; j++) {
        double s = 0;
        for (k = 0; k < n; k++) s += A[k * n + j] * A[k * n + j];
        tmps[j] = sqrt(s);
        order[j] = j;
    }
    for (i = 1; i < n; i++) { /* insertion sort, descending */
        int o = order[i];
        j = i - 1;
        while (j >= 0 && tmps[order[j]] < tmps[o]) {
            order[j + 1] = order[j];
            j--;
        }
        order[j + 1] = o;
    }
    memcpy(tmpV, V, sizeof(double) * n * n);
    for (j = 0; j < n; j++) {
        sigma[j] = tmps[order[j]];
        for (k = 0; k < n; k++) V[k * n + j] = tmpV[k * n + order[j]];
    }
}

/* Cyclic Jacobi eigen-solver of a symmetric matrix: evals ascending, V[:, j] the eigenvectors. */
void fa_eigh_jacobi(double *A, int n, double *evals, double *V)
{
    int i, j, k, sweep, order[64];
    double tmpV[64 * 64], ev[64];
    for (i = 0; i < n; i++)
        for (j = 0; j < n; j++) V[i * n + j] = (i == j) ? 1.0 : 0.0;
    for (sweep = 0; sweep < 100; sweep++) {
        double off = 0.0, diag = 0.0;
        for (i = 0; i < n; i++)
            for (j = 0; j < n; j++) {
                if (i != j) off += A[i * n + j] * A[i * n + j];
                else diag += A[i * n + j] * A[i * n + j];
            }
        if (off <= 1e-32 * diag || off == 0.0) break;
        for (i = 0; i < n - 1; i++)
            for (j = i + 1; j < n; j++) {
                double apq = A[i * n + j], theta, t, c, s;
                if (apq == 0.0) continue;
                theta = (A[j * n + j] - A[i * n + i]) / (2.0 * apq);
                t = (theta >= 0 ? 1.0 : -1.0) / (fabs(theta) + sqrt(theta * theta + 1.0));
                c = 1.0 / sqrt(t * t + 1.0);
                s = t * c;
                for (k = 0; k < n; k++) { /* A = J^T A J */
                    double aki = A[k * n + i], akj = A[k * n + j];
                    A[k * n + i] = c * aki - s * akj;
                    A[k * n + j] = s * aki + c * akj;
                }
                for (k = 0; k < n; k++) {
                    double aik = A[i * n + k], ajk = A[j * n + k];
                    A[i * n + k] = c * aik - s * ajk;
                    A[j * n + k] = s * aik + c * ajk;
                }
                for (k = 0; k < n; k++) {
                    double vki = V[k * n + i], vkj = V[k * n + j];
                    V[k * n + i] = c * vki - s * vkj;
                    V[k * n + j] = s * vki + c * vkj;
                }
            }
    }
    for (i = 0; i < n; i++) {
        ev[i] = A[i * n + i];
        order[i] = i;
    }
    for (i = 1; i < n; i++) {
        int o = order[i];
        j = i - 1;
        while (j >= 0 && ev[order[j]] > ev[o]) {
            order[j + 1] = order[j];
            j--;
        }
        order[j + 1] = o;
    }
    memcpy(tmpV, V, sizeof(double) * n * n);
    for (j = 0; j < n; j++) {
        evals[j] = ev[order[j]];
        for (k = 0; k < n; k++) V[k * n + j] = tmpV[k * n + order[j]];
    }
}
