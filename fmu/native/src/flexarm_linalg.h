/* Internal helpers of flexarm_modal.c shared with the vertical solver (flexarm_vertical.c): validation, link bases,
   member stiffnesses, the inertia count, the root isolation/bisection/polishing, Rayleigh-Ritz. Not exported. */
#ifndef FLEXARM_LINALG_H
#define FLEXARM_LINALG_H

#include "flexarm_modal.h"

#ifdef __cplusplus
extern "C" {
#endif

#define FA_LDL_MAX 16 /* largest dynamic stiffness the inertia count takes (horizontal 6, vertical 8 dofs) */

/* Validation: 0, or -1 with "<name> = <value> ..." (Python's wording and repr) in err. */
int fa_check_positive(const char *name, double v, char *err);
int fa_check_nonnegative(const char *name, double v, char *err);
int fa_check_range(const char *name, double v, double lo, double hi, const char *unit, char *err);

/* Link bases (modal/basis.py): out[d][k], the d-th x-derivative (d < nd) of basis function k at x. */
void fa_bending_basis(double lam, double x, double L, int series, int nd, double out[][4]);
/* sin(k x)/k, cos(k x) and derivatives (torsion, and the vertical model's axial rods). */
void fa_torsion_basis(double kap, double x, int nd, double out[][2]);
/* End values at x = 0 and x = L: out[end][deriv][func]. */
void fa_bending_end(double lam, double L, int series, double out[2][4][4]);
void fa_torsion_end(double kap, double L, double out[2][2][2]);

/* Member stiffness K = F D^-1 (m x m, m = 2 or 4) from end displacements D and end forces F (rows: quantities,
   columns: functions; modal.frequency.bending_member / rod_member); -1 (K = NaN) if D is singular. */
int fa_member_stiffness(int m, const double *D, const double *F, double *K);
int fa_bending_member(double B[2][4][4], double EI, double *Km);
int fa_rod_member(double Tb[2][2][2], double EA, double *Km);
/* K (nd x nd) += T^T Km T, T: m rows of ldt doubles. */
void fa_add_transformed(int nd, int m, const double *T, int ldt, const double *Km, double *K);
/* Negative eigenvalues of a symmetric n x n matrix (n <= FA_LDL_MAX): LDL^T pivots of the Jacobi-scaled matrix,
   an eigen-solve where a pivot is too small to trust (modal.frequency.negative_eigenvalue_count). */
int fa_negative_eigenvalue_count(const double *K, int n);
/* Clamped-clamped natural frequencies of a bending member below b = lambda L. */
int fa_bending_count(double b);

/* A frequency equation as seen by the root machinery (modal.frequency.RootFinder). */
typedef struct {
    const void *ctx;
    int (*count)(const void *ctx, double omega);                    /* natural frequencies below omega */
    double (*det)(const void *ctx, double omega, int s2, int s3);   /* equilibrated det H, bases fixed */
    void (*series)(const void *ctx, double omega, int *s2, int *s3); /* basis choice at omega */
    int (*singular)(const void *ctx, double omega); /* 1 if sigma_min <= 1e-8 sigma_max of the equilibrated H */
    double w0;                                      /* a typical circular frequency [rad/s] */
} fa_root_problem;

int fa_root_isolate(const fa_root_problem *rp, const int *ks, int nk, double *lo, double *hi, int *mult, char *err);
int fa_root_bisect(const fa_root_problem *rp, double lo, double hi, int k, double *root, char *err);
int fa_root_polish(const fa_root_problem *rp, double lo, double hi, int k, double *root, char *err);

/* Rayleigh-Ritz in a cluster's span (see flexarm_modal.c); coefficients `stride` doubles per field. */
int fa_ritz_cluster(double *coef, int stride, int k, int m, const double *M, const double *K, int n);
int fa_cholesky(const double *A, int m, double *L);
void fa_lower_inverse(const double *L, int m, double *Li);

/* Polynomials in ascending coefficients (numpy.polynomial.polynomial's polyder and polyval). */
int fa_poly_der(double *c, int m, int deriv);
double fa_poly_val(const double *c, int m, double x);
/* Value at x of the deriv-th derivative of the m (<= FA_POLY2) coefficients c. */
double fa_poly_value(const double *c, int m, double x, int deriv);
/* Values and derivatives 0..nd-1 at x = 0 and x = L into out0[k * stride], outL[k * stride] (modal.loads.poly_end_values). */
void fa_poly_ends(const double *c, int m, double L, int nd, double *out0, double *outL, int stride);

#ifdef __cplusplus
}
#endif
#endif
