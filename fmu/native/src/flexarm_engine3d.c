/* The 3-D arm on the generic mode grid: Spec3D's node solve, Engine3D's coupled step, InPlaneMotion, Arm3DStepper. */
#include "flexarm_engine3d.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

#define VCACHE 512 /* vertical nodes kept per theta3 (fmu.engine3d._vertical_node's lru_cache) */

/* The vertical model of one theta3: modes, VerticalLoadModel's B, C, D and inplane_gyroscopic's G2, G3. */
typedef struct {
    double theta3;
    fv_fields *modes;
    double *mem; /* omega [nv] | B [nv x 13] | C [8 x nv] | D [8 x 13] | G2 [nv x nv] | G3 [nv x nv] */
} vnode;

struct fa3_ctx {
    fa3_spec spec;
    vnode cache[VCACHE];
    int ncache;
};

/* A node's modes: both planes (block-diagonal cross products). */
typedef struct {
    fa_fields *h;
    fv_fields *v;
    int v_owned;
} pair_modes;

int fa3_spec_equal(const fa3_spec *a, const fa3_spec *b)
{
    return fa_spec_equal(&a->h, &b->h) && memcmp(&a->vp, &b->vp, sizeof(a->vp)) == 0 && a->spring2 == b->spring2
           && a->spring3 == b->spring3 && a->nv == b->nv && a->K2 == b->K2 && a->K3 == b->K3;
}

/* ------------------------------------------------------------------ the node solve (Spec3D.solve_node) */

static size_t vnode_size(int nv)
{
    return (size_t)nv * (1 + FA3_NV_INPUTS) + (size_t)FV_N_OUTPUTS * nv + FV_N_OUTPUTS * FA3_NV_INPUTS
           + 2 * (size_t)nv * nv;
}

/* VerticalLoadModel (modal.arm3d) and inplane_gyroscopic (modal.interplane) of modes m into mem. */
static int vertical_model(const fa3_spec *sp, fv_fields *m, double *mem, char *err)
{
    const fv_config *cfg = &m->cfg;
    const fa_params *p = &cfg->p.h;
    const fa_gauges *g = &sp->h.g;
    int nv = m->n, k, j, r, c, q, rigid = 0, nq;
    double *omega = mem, *B = omega + nv, *C = B + nv * FA3_NV_INPUTS, *D = C + FV_N_OUTPUTS * nv;
    double *G2 = D + FV_N_OUTPUTS * FA3_NV_INPUTS, *G3 = G2 + nv * nv;
    fv_load loads[FA3_NV_INPUTS];
    double Q[FA3_MAX_MODES];
    fv_samples s;
    double *t;
    memcpy(omega, m->omega, sizeof(double) * nv);
    memset(loads, 0, sizeof(loads));
    loads[0].tau2 = 1.0;
    loads[1].tau3 = 1.0;
    loads[2].tip_force[0] = 1.0;
    loads[3].tip_force[1] = 1.0;
    fv_unit_loads(cfg, loads + 4); /* rotation2 .. centrifugal_nn, VERTICAL_INPUTS[4:]'s order */
    for (c = 0; c < FA3_NV_INPUTS; c++) {
        if (fv_generalized_force(m, &loads[c], Q)) goto oom;
        for (k = 0; k < nv; k++) B[k * FA3_NV_INPUTS + c] = Q[k];
    }
    if (fa_check_gauges(g, p, err)) return -1;
    fv_output_matrix(m, g, C);
    for (k = 0; k < nv; k++)
        if (m->omega[k] == 0.0) rigid = 1;
    if (sp->h.static_correction && !rigid) { /* D = G - C W^-2 B, G one exact static solve per input */
        fv_fields *st;
        double G[FV_N_OUTPUTS * FA3_NV_INPUTS];
        if (fv_loaded_fields(cfg, 0.0, loads, FA3_NV_INPUTS, &st, err)) return -1;
        fv_output_matrix(st, g, G);
        fv_fields_free(st);
        for (r = 0; r < FV_N_OUTPUTS; r++)
            for (c = 0; c < FA3_NV_INPUTS; c++) {
                double cb = 0.0;
                for (k = 0; k < nv; k++)
                    cb += C[r * nv + k] * (B[k * FA3_NV_INPUTS + c] / (m->omega[k] * m->omega[k]));
                D[r * FA3_NV_INPUTS + c] = G[r * FA3_NV_INPUTS + c] - cb;
            }
    } else {
        memset(D, 0, sizeof(double) * FV_N_OUTPUTS * FA3_NV_INPUTS);
    }
    /* G2, G3: the skew parts of A2 = int rho2 w2 u2^T + Mc w2 u2^T (L2), A3 likewise on link 3 */
    nq = fv_n_quad(m);
    if (fv_samples_compute(m, nq, &s)) goto oom;
    t = (double *)malloc(sizeof(double) * 2 * nq);
    if (!t) {
        fv_samples_free(&s);
        goto oom;
    }
    fa_gauss_legendre(nq, t, t + nq);
    for (j = 0; j < nv; j++)
        for (k = 0; k < nv; k++) {
            double a2 = 0.0, a3 = 0.0;
            for (q = 0; q < nq; q++) {
                a2 += s.w2[j * nq + q] * t[nq + q] * s.u2[k * nq + q];
                a3 += s.w3[j * nq + q] * t[nq + q] * s.u3[k * nq + q];
            }
            G2[j * nv + k] = (0.5 * p->L2 * p->rho2) * a2 + p->Mc * (s.points[2 * nv + j] * s.points[3 * nv + k]);
            G3[j * nv + k] = (0.5 * p->L3 * p->rho3) * a3 + p->Mtip * (s.points[0 * nv + j] * s.points[1 * nv + k]);
        }
    for (j = 0; j < nv; j++)
        for (k = 0; k < j; k++) {
            double a = G2[j * nv + k], b = G2[k * nv + j];
            G2[j * nv + k] = a - b;
            G2[k * nv + j] = b - a;
            a = G3[j * nv + k];
            b = G3[k * nv + j];
            G3[j * nv + k] = a - b;
            G3[k * nv + j] = b - a;
        }
    for (j = 0; j < nv; j++) G2[j * nv + j] = G3[j * nv + j] = 0.0;
    free(t);
    fv_samples_free(&s);
    return 0;
oom:
    fa_format_error(err, "out of memory in the vertical model");
    return -1;
}

/* The vertical node of theta3, cached (the vertical modes depend on theta3 only). */
static int vertical_node(fa3_ctx *x, double theta3, fv_fields **modes, const double **mem, int *owned, double *own,
                         char *err)
{
    const fa3_spec *sp = &x->spec;
    fv_config cfg;
    fv_fields *m = NULL;
    int k;
    double *buf;
    for (k = 0; k < x->ncache; k++)
        if (x->cache[k].theta3 == theta3) {
            *modes = x->cache[k].modes;
            *mem = x->cache[k].mem;
            *owned = 0;
            return 0;
        }
    if (fv_config_init(&cfg, &sp->vp, theta3, sp->spring2, sp->K2, sp->spring3, sp->K3, err)) return -1;
    if (fv_solve_modes(&cfg, sp->nv, &m, err)) return -1;
    buf = x->ncache < VCACHE ? (double *)malloc(sizeof(double) * vnode_size(sp->nv)) : own;
    if (!buf) {
        fv_fields_free(m);
        fa_format_error(err, "out of memory in the vertical model");
        return -1;
    }
    if (vertical_model(sp, m, buf, err)) {
        if (buf != own) free(buf);
        fv_fields_free(m);
        return -1;
    }
    if (buf != own) {
        x->cache[x->ncache].theta3 = theta3;
        x->cache[x->ncache].modes = m;
        x->cache[x->ncache].mem = buf;
        x->ncache++;
        *owned = 0;
    } else {
        *owned = 1;
    }
    *modes = m;
    *mem = buf;
    return 0;
}

static void pair_free(void *modes)
{
    pair_modes *pm = (pair_modes *)modes;
    if (!pm) return;
    fa_fields_free(pm->h);
    if (pm->v_owned) fv_fields_free(pm->v);
    free(pm);
}

static int pair_inner(const void *a, const void *b, double *P)
{
    const pair_modes *x = (const pair_modes *)a, *y = (const pair_modes *)b;
    int nh = x->h->n, nv = x->v->n, n = nh + nv, i, j;
    double Ph[FA3_MAX_MODES * FA3_MAX_MODES], Pv[FA3_MAX_MODES * FA3_MAX_MODES];
    if (fa_inner_product(x->h, y->h, Ph) || fv_inner_product(x->v, y->v, Pv)) return -1;
    memset(P, 0, sizeof(double) * n * n);
    for (i = 0; i < nh; i++)
        for (j = 0; j < nh; j++) P[i * n + j] = Ph[i * nh + j];
    for (i = 0; i < nv; i++)
        for (j = 0; j < nv; j++) P[(nh + i) * n + nh + j] = Pv[i * nv + j];
    return 0;
}

/* Offsets of the blocks after eta (fmu.engine3d._Layout3D). */
static void layout(int nh, int nv, size_t *off)
{
    int n = nh + nv;
    size_t k = (size_t)n + (size_t)(FA3_N_INPUTS + FA3_N_OUTPUTS) * n + FA3_N_INPUTS * FA3_N_OUTPUTS + n;
    off[0] = k; /* Gamma */
    k += (size_t)nh * nv;
    off[1] = k; /* G2 */
    k += (size_t)nv * nv;
    off[2] = k; /* G3 */
    k += (size_t)nv * nv;
    off[3] = k; /* H2 */
    k += (size_t)nh * nh;
    off[4] = k; /* H3 */
    k += (size_t)nh * nh;
    off[5] = k; /* V2 */
    k += (size_t)nv * nv;
    off[6] = k; /* V3 */
    k += (size_t)nv * nv;
    off[7] = k; /* Ch */
    k += (size_t)nh * nh;
    off[8] = k; /* Cv */
    k += (size_t)nv * nv;
    off[9] = k; /* F2 */
    k += (size_t)nh * nv;
    off[10] = k; /* F3 */
    k += (size_t)nh * nv;
    off[11] = k; /* vector size */
}

static void pair_sign(void *ctx, double *v, const double *s)
{
    const fa3_spec *sp = &((fa3_ctx *)ctx)->spec;
    int nh = sp->h.n_modes, nv = sp->nv, n = nh + nv, q, r, i, j;
    size_t off[12];
    double *B = v + n, *C = B + FA3_N_INPUTS * n, *eta = C + FA3_N_OUTPUTS * n + FA3_N_INPUTS * FA3_N_OUTPUTS;
    const double *sh = s, *sv = s + nh;
    layout(nh, nv, off);
    for (q = 0; q < n; q++) {
        for (r = 0; r < FA3_N_INPUTS; r++) B[FA3_N_INPUTS * q + r] *= s[q];
        for (r = 0; r < FA3_N_OUTPUTS; r++) C[r * n + q] *= s[q];
        eta[q] *= s[q];
    }
    for (i = 0; i < nh; i++)
        for (j = 0; j < nv; j++) {
            double m = sh[i] * sv[j];
            v[off[0] + i * nv + j] *= m;
            v[off[9] + i * nv + j] *= m;
            v[off[10] + i * nv + j] *= m;
        }
    for (i = 0; i < nv; i++)
        for (j = 0; j < nv; j++) {
            double m = sv[i] * sv[j];
            v[off[1] + i * nv + j] *= m;
            v[off[2] + i * nv + j] *= m;
            v[off[5] + i * nv + j] *= m;
            v[off[6] + i * nv + j] *= m;
            v[off[8] + i * nv + j] *= m;
        }
    for (i = 0; i < nh; i++)
        for (j = 0; j < nh; j++) {
            double m = sh[i] * sh[j];
            v[off[3] + i * nh + j] *= m;
            v[off[4] + i * nh + j] *= m;
            v[off[7] + i * nh + j] *= m;
        }
}

/* Gamma (modal.interplane.interplane_coupling), the foreshortening matrices (modal.arm3d), the centrifugal stiffness
   (modal.interplane.centrifugal_stiffness) and the frame coupling (interplane_frame_coupling) of the pair, on the
   Gauss-Legendre nodes of both sets' order. */
static int coupling_blocks(const fa3_spec *sp, const fa_fields *h, const fv_fields *vf, double theta2, double *v,
                           const size_t *off)
{
    const fa_params *p = &sp->h.p;
    int nh = h->n, nv = vf->n, nq = fa_n_quad(h), j, k, q, which;
    double b3 = theta2 - h->cfg.theta3, r2e = sin(theta2), r2n = -cos(theta2), r3e = sin(b3), r3n = -cos(b3);
    double s2 = sin(theta2), sb = sin(b3);
    double *t = NULL, *w, *a = NULL, *N2, *N3, *o2, *o3, *f2, *f3;
    fa_samples hs;
    fv_samples vs;
    int rc = -1;
    if (fv_n_quad(vf) > nq) nq = fv_n_quad(vf);
    memset(&hs, 0, sizeof(hs));
    memset(&vs, 0, sizeof(vs));
    t = (double *)malloc(sizeof(double) * 6 * (size_t)nq);
    a = (double *)malloc(sizeof(double) * (size_t)(4 * FA3_MAX_MODES + 4 * FA3_MAX_MODES) * nq);
    if (!t || !a || fa_samples_compute(h, nq, &hs) || fv_samples_compute(vf, nq, &vs)) goto done;
    w = t + nq;
    N2 = w + nq;
    N3 = N2 + nq;
    o2 = a + (size_t)4 * FA3_MAX_MODES * nq; /* v . r and r . (e_z x v) on each link, per vertical field */
    o3 = o2 + (size_t)FA3_MAX_MODES * nq;
    f2 = o3 + (size_t)FA3_MAX_MODES * nq;
    f3 = f2 + (size_t)FA3_MAX_MODES * nq;
    fa_gauss_legendre(nq, t, w);
    for (k = 0; k < nv; k++)
        for (q = 0; q < nq; q++) {
            o2[k * nq + q] = r2e * vs.u2[k * nq + q] + r2n * vs.w2[k * nq + q];
            o3[k * nq + q] = r3e * vs.u3[k * nq + q] + r3n * vs.w3[k * nq + q];
            f2[k * nq + q] = r2n * vs.u2[k * nq + q] - r2e * vs.w2[k * nq + q];
            f3[k * nq + q] = r3n * vs.u3[k * nq + q] - r3e * vs.w3[k * nq + q];
        }
    for (j = 0; j < nh; j++)
        for (k = 0; k < nv; k++) {
            double c2 = 0.0, c3 = 0.0, d2 = 0.0, d3 = 0.0, G;
            for (q = 0; q < nq; q++) {
                c2 += hs.y2[j * nq + q] * w[q] * o2[k * nq + q];
                c3 += hs.y3[j * nq + q] * w[q] * o3[k * nq + q];
                d2 += hs.y2[j * nq + q] * w[q] * f2[k * nq + q];
                d3 += hs.y3[j * nq + q] * w[q] * f3[k * nq + q];
            }
            G = (0.5 * p->L2 * p->rho2) * c2 + (0.5 * p->L3 * p->rho3) * c3;
            G += p->Mc * (hs.points[0 * nh + j] * (r2e * vs.points[3 * nv + k] + r2n * vs.points[2 * nv + k]));
            G += p->Mtip * (hs.points[2 * nh + j] * (r3e * vs.points[1 * nv + k] + r3n * vs.points[0 * nv + k]));
            v[off[0] + j * nv + k] = G;
            v[off[9] + j * nv + k] = (0.5 * p->L2 * p->rho2) * d2
                                     + p->Mc * (hs.points[0 * nh + j]
                                                * (r2n * vs.points[3 * nv + k] - r2e * vs.points[2 * nv + k]));
            v[off[10] + j * nv + k] = (0.5 * p->L3 * p->rho3) * d3
                                      + p->Mtip * (hs.points[2 * nh + j]
                                                   * (r3n * vs.points[1 * nv + k] - r3e * vs.points[0 * nv + k]));
        }
    /* the slopes y2', y3', w2', w3' at x = (t + 1)/2 L; the tension N(x) of the rigid arm's centrifugal forces */
    {
        double Xtip = p->L2 * s2 + p->L3 * sb;
        double S3r = p->rho3 * (p->L2 * s2 * p->L3 + sb * (p->L3 * p->L3) / 2) + p->Mtip * Xtip;
        for (q = 0; q < nq; q++) {
            double u = 0.5 * (t[q] + 1.0), x2 = u * p->L2, x3 = u * p->L3;
            double S3 = p->rho3 * (p->L2 * s2 * (p->L3 - x3) + sb * (p->L3 * p->L3 - x3 * x3) / 2) + p->Mtip * Xtip;
            double S2 = p->rho2 * s2 * (p->L2 * p->L2 - x2 * x2) / 2 + p->Mc * p->L2 * s2 + S3r;
            N2[q] = s2 * S2;
            N3[q] = sb * S3;
            for (j = 0; j < nh; j++) {
                a[(0 * FA3_MAX_MODES + j) * nq + q] = fa_field_value(h, j, 0, x2, 1);
                a[(1 * FA3_MAX_MODES + j) * nq + q] = fa_field_value(h, j, 1, x3, 1);
            }
            for (j = 0; j < nv; j++) {
                a[(2 * FA3_MAX_MODES + j) * nq + q] = fv_field_value(vf, j, FV_W2, x2, 1);
                a[(3 * FA3_MAX_MODES + j) * nq + q] = fv_field_value(vf, j, FV_W3, x3, 1);
            }
        }
    }
    /* H2, H3, V2, V3: (L/2) sum_q f_j' w_q f_k' */
    for (which = 0; which < 4; which++) {
        int m = which < 2 ? nh : nv;
        double L = (which % 2 == 0) ? p->L2 : p->L3;
        const double *A = a + (size_t)which * FA3_MAX_MODES * nq;
        size_t o = off[3 + which];
        for (j = 0; j < m; j++)
            for (k = 0; k < m; k++) {
                double s = 0.0;
                for (q = 0; q < nq; q++) s += A[j * nq + q] * w[q] * A[k * nq + q];
                v[o + j * m + k] = (0.5 * L) * s;
            }
    }
    /* C_h, C_v: the centrifugal softening minus the tension's geometric stiffness, symmetrized */
    {
        double *Ch = v + off[7], *Cv = v + off[8];
        const double *y2d = a, *y3d = a + (size_t)FA3_MAX_MODES * nq, *w2d = a + (size_t)2 * FA3_MAX_MODES * nq;
        const double *w3d = a + (size_t)3 * FA3_MAX_MODES * nq;
        double oc[FA3_MAX_MODES], ot[FA3_MAX_MODES];
        for (j = 0; j < nh; j++)
            for (k = 0; k < nh; k++) {
                double m2 = 0.0, m3 = 0.0, n2 = 0.0, n3 = 0.0;
                for (q = 0; q < nq; q++) {
                    double w2q = 0.5 * p->L2 * w[q], w3q = 0.5 * p->L3 * w[q];
                    m2 += hs.y2[j * nq + q] * w2q * hs.y2[k * nq + q];
                    m3 += hs.y3[j * nq + q] * w3q * hs.y3[k * nq + q];
                    n2 += y2d[j * nq + q] * (w2q * N2[q]) * y2d[k * nq + q];
                    n3 += y3d[j * nq + q] * (w3q * N3[q]) * y3d[k * nq + q];
                }
                Ch[j * nh + k] = p->rho2 * m2 + p->rho3 * m3 + p->Mc * (hs.points[j] * hs.points[k])
                                 + p->Mtip * (hs.points[2 * nh + j] * hs.points[2 * nh + k]) - (n2 + n3);
            }
        for (k = 0; k < nv; k++) {
            oc[k] = r2e * vs.points[3 * nv + k] + r2n * vs.points[2 * nv + k];
            ot[k] = r3e * vs.points[1 * nv + k] + r3n * vs.points[0 * nv + k];
        }
        for (j = 0; j < nv; j++)
            for (k = 0; k < nv; k++) {
                double m2 = 0.0, m3 = 0.0, n2 = 0.0, n3 = 0.0;
                for (q = 0; q < nq; q++) {
                    double w2q = 0.5 * p->L2 * w[q], w3q = 0.5 * p->L3 * w[q];
                    m2 += o2[j * nq + q] * w2q * o2[k * nq + q];
                    m3 += o3[j * nq + q] * w3q * o3[k * nq + q];
                    n2 += w2d[j * nq + q] * (w2q * N2[q]) * w2d[k * nq + q];
                    n3 += w3d[j * nq + q] * (w3q * N3[q]) * w3d[k * nq + q];
                }
                Cv[j * nv + k] = p->rho2 * m2 + p->rho3 * m3 + p->Mc * (oc[j] * oc[k]) + p->Mtip * (ot[j] * ot[k])
                                 - (n2 + n3);
            }
        for (j = 0; j < nh; j++)
            for (k = 0; k < j; k++) {
                double m = 0.5 * (Ch[j * nh + k] + Ch[k * nh + j]);
                Ch[j * nh + k] = Ch[k * nh + j] = m;
            }
        for (j = 0; j < nv; j++)
            for (k = 0; k < j; k++) {
                double m = 0.5 * (Cv[j * nv + k] + Cv[k * nv + j]);
                Cv[j * nv + k] = Cv[k * nv + j] = m;
            }
    }
    rc = 0;
done:
    free(t);
    free(a);
    fa_samples_free(&hs);
    fv_samples_free(&vs);
    return rc;
}

static int pair_solve(void *ctx, double theta2, double theta3, void **modes, double *v, char *err)
{
    fa3_ctx *x = (fa3_ctx *)ctx;
    const fa3_spec *sp = &x->spec;
    const fa_spec *hs = &sp->h;
    int nh = hs->n_modes, nv = sp->nv, n = nh + nv, k, r, c;
    fa_config cfg;
    pair_modes *pm;
    const double *vm;
    double *own = NULL, hB[FA3_MAX_MODES * FA_N_INPUTS], hC[FA_N_OUTPUTS * FA3_MAX_MODES];
    double hD[FA_N_OUTPUTS * FA_N_INPUTS], heta[FA3_MAX_MODES];
    double *B = v + n, *C = B + FA3_N_INPUTS * n, *D = C + FA3_N_OUTPUTS * n, *eta = D + FA3_N_INPUTS * FA3_N_OUTPUTS;
    size_t off[12];
    *modes = NULL;
    layout(nh, nv, off);
    pm = (pair_modes *)calloc(1, sizeof(pair_modes));
    if (!pm) goto oom;
    if (fa_config_init(&cfg, &hs->p, theta2, theta3, hs->pinned, hs->K1, hs->root_twist, hs->torsion, err)) goto fail;
    if (fa_solve_modes(&cfg, nh, &pm->h, err)) goto fail;
    if (fa_modal_model(pm->h, &hs->g, hs->static_correction, hB, hC, hD, heta, err)) goto fail;
    if (x->ncache >= VCACHE) {
        own = (double *)malloc(sizeof(double) * vnode_size(nv));
        if (!own) goto oom;
    }
    if (vertical_node(x, theta3, &pm->v, &vm, &pm->v_owned, own, err)) goto fail;
    /* omega | B | C | D | eta, both planes' blocks on the diagonal */
    memcpy(v, pm->h->omega, sizeof(double) * nh);
    memcpy(v + nh, vm, sizeof(double) * nv);
    for (k = 0; k < nh; k++)
        for (c = 0; c < FA_N_INPUTS; c++) B[k * FA3_N_INPUTS + c] = hB[k * FA_N_INPUTS + c];
    for (k = 0; k < nv; k++)
        for (c = 0; c < FA3_NV_INPUTS; c++) B[(nh + k) * FA3_N_INPUTS + FA3_VIN + c] = vm[nv + k * FA3_NV_INPUTS + c];
    for (r = 0; r < FA_N_OUTPUTS; r++)
        for (k = 0; k < nh; k++) C[r * n + k] = hC[r * nh + k];
    for (r = 0; r < FV_N_OUTPUTS; r++)
        for (k = 0; k < nv; k++) C[(FA3_VOUT + r) * n + nh + k] = vm[nv + nv * FA3_NV_INPUTS + r * nv + k];
    for (r = 0; r < FA_N_OUTPUTS; r++)
        for (c = 0; c < FA_N_INPUTS; c++) D[r * FA3_N_INPUTS + c] = hD[r * FA_N_INPUTS + c];
    for (r = 0; r < FV_N_OUTPUTS; r++)
        for (c = 0; c < FA3_NV_INPUTS; c++)
            D[(FA3_VOUT + r) * FA3_N_INPUTS + FA3_VIN + c] =
                vm[nv + nv * FA3_NV_INPUTS + FV_N_OUTPUTS * nv + r * FA3_NV_INPUTS + c];
    for (k = 0; k < nh; k++) eta[k] = heta[k];
    {
        const double *G2 = vm + nv + nv * FA3_NV_INPUTS + FV_N_OUTPUTS * nv + FV_N_OUTPUTS * FA3_NV_INPUTS;
        memcpy(v + off[1], G2, sizeof(double) * nv * nv);
        memcpy(v + off[2], G2 + nv * nv, sizeof(double) * nv * nv);
    }
    if (coupling_blocks(sp, pm->h, pm->v, theta2, v, off)) goto oom;
    free(own); /* a vertical model outside the cache: its numbers are copied into v */
    *modes = pm;
    return 0;
oom:
    fa_format_error(err, "out of memory while solving the modes at a configuration node");
fail:
    free(own);
    pair_free(pm);
    return -1;
}

static const fa_model_ops PAIR_OPS = {pair_solve, pair_free, pair_inner, pair_sign};

/* ------------------------------------------------------------------ Engine3D */

static int engine3d_init(fa3_engine *E, const fa3_spec *spec, double theta2, double theta3, double zeta,
                         double grid_step, char *err)
{
    fa_model model;
    size_t off[12];
    int nh = spec->h.n_modes, nv = spec->nv, n = nh + nv;
    memset(E, 0, sizeof(*E));
    if (nh < 1 || nh > FA3_MAX_MODES || nv < 1 || nv > FA3_MAX_MODES) {
        fa_format_error(err, "n_horizontal = %d, n_vertical = %d: each must be an integer in [1, %d]", nh, nv,
                        FA3_MAX_MODES);
        return -1;
    }
    E->spec = *spec;
    E->nh = nh;
    E->nv = nv;
    E->n = n;
    E->ctx = (fa3_ctx *)calloc(1, sizeof(fa3_ctx));
    /* F (n x 2n) | x_mid, A, rhs (2n each) | Q (n) | two coefficient slots (6n each) */
    E->work = (double *)malloc(sizeof(double) * ((size_t)2 * n * n + 6 * (size_t)n + n + 12 * (size_t)n));
    if (!E->ctx || !E->work) {
        fa_format_error(err, "out of memory");
        return -1;
    }
    E->F = E->work;
    E->Q = E->F + (size_t)2 * n * n + 6 * (size_t)n;
    E->coef[0] = E->Q + n;
    E->coef[1] = E->coef[0] + 6 * (size_t)n;
    E->rev = 1;
    E->ctx->spec = *spec;
    layout(nh, nv, off);
    E->off_gamma = off[0];
    E->off_g2 = off[1];
    E->off_g3 = off[2];
    E->off_h2 = off[3];
    E->off_h3 = off[4];
    E->off_v2 = off[5];
    E->off_v3 = off[6];
    E->off_ch = off[7];
    E->off_cv = off[8];
    E->off_f2 = off[9];
    E->off_f3 = off[10];
    model.ops = &PAIR_OPS;
    model.ctx = E->ctx;
    model.n = n;
    model.ni = FA3_N_INPUTS;
    model.no = FA3_N_OUTPUTS;
    model.vsize = (int)off[11];
    {
        fa_spec hs = spec->h; /* the grid reads the horizontal joint (theta2 limits) and Jc_sin2 */
        E->e = fa_engine_new_model(&hs, &model, theta2, theta3, zeta, grid_step, err);
    }
    return E->e ? 0 : -1;
}

static void engine3d_free(fa3_engine *E)
{
    int k;
    fa_engine_free(E->e);
    if (E->ctx) {
        for (k = 0; k < E->ctx->ncache; k++) {
            fv_fields_free(E->ctx->cache[k].modes);
            free(E->ctx->cache[k].mem);
        }
        free(E->ctx);
    }
    free(E->work);
    memset(E, 0, sizeof(*E));
}

#define GAMMA(E) ((E)->e->vec + (E)->off_gamma)
#define G2M(E) ((E)->e->vec + (E)->off_g2)
#define G3M(E) ((E)->e->vec + (E)->off_g3)

/* acc[r] += sum_c M[r ld + c] z[c] over c = c0 .. c1 - 1 for rows r < nr, each row summed in c's order (the plain
   loop's rounding); four rows at a time, so that their addition chains overlap. */
static void rows_acc(const double *M, size_t ld, int nr, int c0, int c1, const double *z, double *acc)
{
    int r = 0, c;
    for (; r + 4 <= nr; r += 4) {
        const double *m0 = M + r * ld, *m1 = m0 + ld, *m2 = m1 + ld, *m3 = m2 + ld;
        double a0 = acc[r], a1 = acc[r + 1], a2 = acc[r + 2], a3 = acc[r + 3];
        for (c = c0; c < c1; c++) {
            double zc = z[c];
            a0 += m0[c] * zc;
            a1 += m1[c] * zc;
            a2 += m2[c] * zc;
            a3 += m3[c] * zc;
        }
        acc[r] = a0;
        acc[r + 1] = a1;
        acc[r + 2] = a2;
        acc[r + 3] = a3;
    }
    for (; r + 2 <= nr; r += 2) {
        const double *m0 = M + r * ld, *m1 = m0 + ld;
        double a0 = acc[r], a1 = acc[r + 1];
        for (c = c0; c < c1; c++) {
            a0 += m0[c] * z[c];
            a1 += m1[c] * z[c];
        }
        acc[r] = a0;
        acc[r + 1] = a1;
    }
    for (; r < nr; r++) {
        const double *m0 = M + r * ld;
        double a0 = acc[r];
        for (c = c0; c < c1; c++) a0 += m0[c] * z[c];
        acc[r] = a0;
    }
}

/* out = S z of the coupling's skew map: rows :nh = -Gamma z_v, rows nh: = Gamma^T z_h. */
static void skew_apply(const fa3_engine *E, const double *z, double *out)
{
    int nh = E->nh, nv = E->nv, i, j;
    const double *G = GAMMA(E);
    for (i = 0; i < nh; i++) out[i] = 0.0;
    rows_acc(G, (size_t)nv, nh, 0, nv, z + nh, out); /* sum_j -(G z) = -(sum_j G z): the same rounding */
    for (i = 0; i < nh; i++) out[i] = -out[i];
    for (j = 0; j < nv; j++) out[nh + j] = 0.0;
    for (i = 0; i < nh; i++) /* each out[nh + j] summed in i's order */
        for (j = 0; j < nv; j++) out[nh + j] += G[i * nv + j] * z[i];
}

/* The step coefficients (p00 p01 p10 p11 g0 g1) of the current model over h (fa_step_coefficients; Engine3D's
   _coef_key cache), kept in two slots keyed by (model, zeta, h): the coupled step's dt and an impulse's elapsed. */
static const double *coef_at(fa3_engine *E, double h)
{
    fa_engine *e = E->e;
    int n = e->n, k;
    double *c;
    for (k = 0; k < 2; k++)
        if (E->coef_valid[k] && E->coef_rev[k] == E->rev && E->coef_zeta[k] == e->zeta && E->coef_h[k] == h)
            return E->coef[k];
    k = E->coef_next;
    E->coef_next = 1 - k;
    c = E->coef[k];
    fa_step_coefficients(n, e->omega, e->zeta, h, c, c + n, c + 2 * n, c + 3 * n, c + 4 * n, c + 5 * n);
    E->coef_valid[k] = 1;
    E->coef_rev[k] = E->rev;
    E->coef_zeta[k] = e->zeta;
    E->coef_h[k] = h;
    return c;
}

static void propagate_velocity_jump(fa3_engine *E, const double *b, double elapsed)
{
    fa_engine *e = E->e;
    int n = e->n, k;
    const double *c;
    if (elapsed == 0.0) {
        for (k = 0; k < n; k++) e->x[n + k] += b[k];
        return;
    }
    c = coef_at(E, elapsed);
    for (k = 0; k < n; k++) {
        e->x[k] += c[n + k] * b[k];
        e->x[n + k] += c[3 * n + k] * b[k];
    }
}

static void engine3d_impulse(fa3_engine *E, double d, double elapsed)
{
    fa_engine *e = E->e;
    int n = e->n, k;
    double b[2 * FA3_MAX_MODES], s[2 * FA3_MAX_MODES];
    if (d == 0.0) return;
    skew_apply(E, e->x, s);
    for (k = 0; k < n; k++) b[k] = e->B[k * FA3_N_INPUTS + FA_ALPHA1] * d + d * s[k];
    propagate_velocity_jump(E, b, elapsed);
}

static void engine3d_inplane_impulse(fa3_engine *E, double dw2, double dw3, double elapsed)
{
    fa_engine *e = E->e;
    int n = e->n, nh = E->nh, nv = E->nv, k, j;
    double b[2 * FA3_MAX_MODES];
    const double *G2 = G2M(E), *G3 = G3M(E), *qv = e->x + nh;
    if (dw2 == 0.0 && dw3 == 0.0) return;
    for (k = 0; k < n; k++)
        b[k] = e->B[k * FA3_N_INPUTS + FA3_VIN + 4] * dw2 + e->B[k * FA3_N_INPUTS + FA3_VIN + 5] * dw3;
    for (k = 0; k < nv; k++) {
        double s = 0.0;
        for (j = 0; j < nv; j++) s += (dw2 * G2[k * nv + j] + (dw2 + dw3) * G3[k * nv + j]) * qv[j];
        b[nh + k] -= s;
    }
    propagate_velocity_jump(E, b, elapsed);
}

/* The inputs that are not zero in this step, per plane (their columns, ascending): the loads that gravity, joint
   motion or a tip force leave at 0 contribute exact zeros to B u and D u, and are skipped. */
typedef struct {
    int h[FA_N_INPUTS], v[FA3_NV_INPUTS], nh, nv;
} nz_inputs;

static void nonzero_inputs(const double *u, nz_inputs *z)
{
    int c;
    z->nh = z->nv = 0;
    for (c = 0; c < FA_N_INPUTS; c++)
        if (u[c] != 0.0) z->h[z->nh++] = c;
    for (c = FA3_VIN; c < FA3_N_INPUTS; c++)
        if (u[c] != 0.0) z->v[z->nv++] = c;
}

/* Q = B u on the planes' blocks (B: horizontal rows in the horizontal columns, vertical rows in the vertical ones). */
static void load_vector(const fa3_engine *E, const double *u, const nz_inputs *z, double *Q)
{
    const double *B = E->e->B;
    int nh = E->nh, n = E->n, k, a;
    for (k = 0; k < nh; k++) {
        const double *Bk = B + (size_t)FA3_N_INPUTS * k;
        double s = 0.0;
        for (a = 0; a < z->nh; a++) s += Bk[z->h[a]] * u[z->h[a]];
        Q[k] = s;
    }
    for (k = nh; k < n; k++) {
        const double *Bk = B + (size_t)FA3_N_INPUTS * k;
        double s = 0.0;
        for (a = 0; a < z->nv; a++) s += Bk[z->v[a]] * u[z->v[a]];
        Q[k] = s;
    }
}

/* y = C q + D u on the planes' blocks (C, D block diagonal), each row summed in fa_engine_advance's order (D u, then
   C q; after_step = 1) or fa_engine_outputs' (C q plus D u; 0). */
static void block_outputs(const fa3_engine *E, const double *u, const nz_inputs *z, int after_step, double *y)
{
    const fa_engine *e = E->e;
    const double *q = e->x;
    int nh = E->nh, n = E->n, r, a, plane;
    for (plane = 0; plane < 2; plane++) {
        int r0 = plane ? FA3_VOUT : 0, r1 = plane ? FA3_N_OUTPUTS : FA3_VOUT, k0 = plane ? nh : 0, k1 = plane ? n : nh;
        int ni = plane ? z->nv : z->nh;
        const int *idx = plane ? z->v : z->h;
        double d[FA3_N_OUTPUTS];
        for (r = r0; r < r1; r++) {
            const double *Dr = e->D + (size_t)FA3_N_INPUTS * r;
            double t = 0.0;
            for (a = 0; a < ni; a++) t += Dr[idx[a]] * u[idx[a]];
            d[r] = t;
            y[r] = after_step ? t : 0.0;
        }
        rows_acc(e->C + (size_t)r0 * n, (size_t)n, r1 - r0, k0, k1, q, y + r0);
        if (!after_step)
            for (r = r0; r < r1; r++) y[r] = y[r] + d[r];
    }
}

/* F's blocks: row plane h or v, column block q_h, q_v, q_h', q_v' (bit 0 .. 3) */
#define FB_QH 1u
#define FB_QV 2u
#define FB_VH 4u
#define FB_VV 8u

/* F = [alpha1 S + E_a, 2 omega1 S + E_w] (n x 2n), only its nonzero blocks written (each entry as the full matrix
   of fmu.engine3d's _advance_coupled computes it); cached per (model, omega1, alpha1, w2, w3, a2, a3). */
static void coupling_matrix(fa3_engine *E, double omega1, double alpha1, double w2, double w3, double a2, double a3)
{
    fa_engine *e = E->e;
    int n = e->n, nh = E->nh, nv = E->nv, m = 2 * n, i, j;
    double *F = E->F, key[6];
    const double *G = GAMMA(E), *G2 = G2M(E), *G3 = G3M(E), *Ch = e->vec + E->off_ch, *Cv = e->vec + E->off_cv;
    const double *F2 = e->vec + E->off_f2, *F3 = e->vec + E->off_f3;
    int spin = omega1 != 0.0, acc = alpha1 != 0.0, inplane = w2 != 0.0 || w3 != 0.0 || a2 != 0.0 || a3 != 0.0;
    double w1s = omega1 * omega1;
    unsigned mh = 0, mv = 0;
    key[0] = omega1;
    key[1] = alpha1;
    key[2] = w2;
    key[3] = w3;
    key[4] = a2;
    key[5] = a3;
    if (E->f_valid && E->f_rev == E->rev && memcmp(key, E->f_key, sizeof(key)) == 0) return;
    if (spin) { /* centrifugal softening and tension, +omega1^2 C q */
        for (i = 0; i < nh; i++)
            for (j = 0; j < nh; j++) F[i * m + j] = 0.0 + w1s * Ch[i * nh + j];
        mh |= FB_QH;
    }
    if (acc || (spin && inplane)) { /* -alpha1 Gamma q_v; the link frames' turn in the inter-plane Coriolis force */
        for (i = 0; i < nh; i++)
            for (j = 0; j < nv; j++) {
                double f = alpha1 * -G[i * nv + j];
                if (spin && inplane) f -= 2.0 * omega1 * (w2 * F2[i * nv + j] + (w2 + w3) * F3[i * nv + j]);
                F[i * m + nh + j] = f;
            }
        mh |= FB_QV;
    }
    if (spin) { /* -2 omega1 Gamma q_v' and 2 omega1 Gamma^T q_h' */
        for (i = 0; i < nh; i++)
            for (j = 0; j < nv; j++) {
                F[i * m + n + nh + j] = (2.0 * omega1) * -G[i * nv + j];
                F[(nh + j) * m + n + i] = (2.0 * omega1) * G[i * nv + j];
            }
        mh |= FB_VV;
        mv |= FB_VH;
    }
    if (acc) {
        for (i = 0; i < nh; i++)
            for (j = 0; j < nv; j++) F[(nh + j) * m + i] = alpha1 * G[i * nv + j];
        mv |= FB_QH;
    }
    if (spin || inplane) { /* the vertical plane's stiffness terms: centrifugal, in-plane Euler */
        for (i = 0; i < nv; i++)
            for (j = 0; j < nv; j++) {
                double f = 0.0;
                if (spin) f += w1s * Cv[i * nv + j];
                if (inplane) f -= a2 * G2[i * nv + j] + (a2 + a3) * G3[i * nv + j];
                F[(nh + i) * m + nh + j] = f;
            }
        mv |= FB_QV;
    }
    if (inplane) { /* in-plane Coriolis */
        for (i = 0; i < nv; i++)
            for (j = 0; j < nv; j++) {
                double f = 0.0;
                f -= 2.0 * (w2 * G2[i * nv + j] + (w2 + w3) * G3[i * nv + j]);
                F[(nh + i) * m + n + nh + j] = f;
            }
        mv |= FB_VV;
    }
    E->f_mask_h = mh;
    E->f_mask_v = mv;
    memcpy(E->f_key, key, sizeof(key));
    E->f_rev = E->rev;
    E->f_valid = 1;
}

/* out = scale * F z over F's nonzero blocks (the full row's order: columns q_h, q_v, q_h', q_v'). */
static void coupling_apply(const fa3_engine *E, const double *z, double scale, double *out)
{
    int n = E->n, nh = E->nh, m = 2 * n, k, plane;
    for (k = 0; k < n; k++) out[k] = 0.0;
    for (plane = 0; plane < 2; plane++) {
        int k0 = plane ? nh : 0, nr = plane ? n - nh : nh;
        unsigned mask = plane ? E->f_mask_v : E->f_mask_h;
        const double *Fk = E->F + (size_t)k0 * m;
        if (mask & FB_QH) rows_acc(Fk, (size_t)m, nr, 0, nh, z, out + k0);
        if (mask & FB_QV) rows_acc(Fk, (size_t)m, nr, nh, n, z, out + k0);
        if (mask & FB_VH) rows_acc(Fk, (size_t)m, nr, n, n + nh, z, out + k0);
        if (mask & FB_VV) rows_acc(Fk, (size_t)m, nr, n + nh, m, z, out + k0);
    }
    if (scale != 1.0)
        for (k = 0; k < n; k++) out[k] = scale * out[k];
}

/* Engine3D._advance_coupled: the trapezoid of the coupling forces around the exact modal step, its fixed point
   iterated as fmu.engine3d does (the explicit step and two corrections). */
static int engine3d_coupled(fa3_engine *E, double dt, const double *u, const nz_inputs *z, double omega1,
                            double alpha1, double w2, double w3, double a2, double a3)
{
    fa_engine *e = E->e;
    int n = e->n, m = 2 * n, i, j, k;
    double *xm = E->F + (size_t)n * m, *A = xm + m, *rhs = A + m, *Q = E->Q, f[2 * FA3_MAX_MODES];
    const double *c = coef_at(E, dt), *p00 = c, *p01 = c + n, *p10 = c + 2 * n, *p11 = c + 3 * n, *g0 = c + 4 * n;
    const double *g1 = c + 5 * n;
    coupling_matrix(E, omega1, alpha1, w2, w3, a2, a3);
    /* base = Phi x + Gam (B u); the trapezoid's fixed point x+ = base + Gam F (x + x+)/2, iterated from the explicit
       step (each iteration gains a factor ~ dt |F| / 2): f = F x, then twice f = F (x + x+) / 2 */
    load_vector(E, u, z, Q);
    E->q_valid = 1;
    E->q_rev = E->rev;
    for (k = 0; k < n; k++) {
        A[k] = p00[k] * e->x[k] + p01[k] * e->x[n + k] + g0[k] * Q[k];
        A[n + k] = p10[k] * e->x[k] + p11[k] * e->x[n + k] + g1[k] * Q[k];
    }
    coupling_apply(E, e->x, 1.0, f);
    for (k = 0; k < n; k++) {
        rhs[k] = A[k] + g0[k] * f[k];
        rhs[n + k] = A[n + k] + g1[k] * f[k];
    }
    for (i = 0; i < 2; i++) {
        for (j = 0; j < m; j++) xm[j] = e->x[j] + rhs[j];
        coupling_apply(E, xm, 0.5, f);
        for (k = 0; k < n; k++) {
            rhs[k] = A[k] + g0[k] * f[k];
            rhs[n + k] = A[n + k] + g1[k] * f[k];
        }
    }
    memcpy(e->x, rhs, sizeof(double) * m);
    block_outputs(E, u, z, 0, e->y);
    return 0;
}

/* fmu.engine.ModalEngine.advance (fa_engine_advance) on the planes' blocks: the exact step of each mode, the
   coefficients cached by the engine as fa_engine_advance caches them. */
static void engine3d_uncoupled(fa3_engine *E, double dt, const double *u, const nz_inputs *z)
{
    fa_engine *e = E->e;
    int n = e->n, k;
    double *q = e->x, *v = e->x + n, *Q = E->Q;
    const double *p00, *p01, *p10, *p11, *g0, *g1;
    if (!e->have_M || fabs(dt - e->dt) > 1e-9 * e->dt) { /* fa_engine's engine_build_step */
        double *c = e->coef;
        fa_step_coefficients(n, e->omega, e->zeta, dt, c, c + n, c + 2 * n, c + 3 * n, c + 4 * n, c + 5 * n);
        e->dt = dt;
        e->have_M = 1;
    }
    p00 = e->coef;
    p01 = p00 + n;
    p10 = p01 + n;
    p11 = p10 + n;
    g0 = p11 + n;
    g1 = g0 + n;
    load_vector(E, u, z, Q);
    E->q_valid = 1;
    E->q_rev = E->rev;
    for (k = 0; k < n; k++) {
        double qn = p00[k] * q[k] + p01[k] * v[k] + g0[k] * Q[k];
        double vn = p10[k] * q[k] + p11[k] * v[k] + g1[k] * Q[k];
        q[k] = qn;
        v[k] = vn;
    }
    block_outputs(E, u, z, 1, e->y);
}

/* Engine3D.advance */
static int engine3d_advance(fa3_engine *E, double dt, const double *u, const double *uf, double omega1,
                            double alpha1, double w2, double w3, double a2, double a3)
{
    fa_engine *e = E->e;
    nz_inputs z;
    int r, c;
    nonzero_inputs(u, &z);
    if (omega1 == 0.0 && alpha1 == 0.0 && w2 == 0.0 && w3 == 0.0 && a2 == 0.0 && a3 == 0.0) {
        engine3d_uncoupled(E, dt, u, &z);
    } else if (engine3d_coupled(E, dt, u, &z, omega1, alpha1, w2, w3, a2, a3)) {
        return -1;
    }
    if (uf) { /* y += D (uf - u): the columns where uf differs (the accelerations' feedthrough), on D's blocks */
        int dc[FA3_N_INPUTS], nd = 0, a;
        for (c = 0; c < FA3_N_INPUTS; c++)
            if (uf[c] != u[c]) dc[nd++] = c;
        for (r = 0; r < FA3_N_OUTPUTS; r++) {
            const double *Dr = e->D + (size_t)FA3_N_INPUTS * r;
            int h = r < FA3_VOUT;
            double s = 0.0;
            for (a = 0; a < nd; a++)
                if ((dc[a] < FA3_VIN) == h) s += Dr[dc[a]] * (uf[dc[a]] - u[dc[a]]);
            e->y[r] = e->y[r] + s;
        }
    }
    return 0;
}

void fa3_frequencies_hz(const fa3_engine *E, double *f)
{
    int k;
    for (k = 0; k < E->n; k++) f[k] = E->e->omega[k] / (2.0 * M_PI);
}

/* ------------------------------------------------------------------ InPlaneMotion */

static void inplane_init(fa3_inplane *m, double theta2, double theta3)
{
    m->t2 = theta2;
    m->t3 = theta3;
    m->rate2 = m->rate3 = 0.0;
    m->h = 0.0;
}

static void inplane_samples(fa3_inplane *m, double theta2, double theta3, double dt, fa3_inplane_loads *ld)
{
    double s2, s3;
    memset(ld, 0, sizeof(*ld));
    if (theta2 == m->t2 && theta3 == m->t3 && m->rate2 == 0.0 && m->rate3 == 0.0) {
        m->h = dt;
        return;
    }
    if (m->h > 0.0) {
        double j2, j3;
        s2 = (theta2 - m->t2) / m->h;
        s3 = (theta3 - m->t3) / m->h;
        j2 = s2 - m->rate2;
        j3 = s3 - m->rate3;
        ld->jump2 = j2;
        ld->jump3 = j3;
        ld->elapsed = m->h;
        ld->alpha2_ft = j2 / m->h;
        ld->alpha3_ft = j3 / m->h;
    } else {
        s2 = m->rate2;
        s3 = m->rate3;
    }
    ld->omega2 = s2;
    ld->omega3 = s3;
    m->t2 = theta2;
    m->t3 = theta3;
    m->rate2 = s2;
    m->rate3 = s3;
    m->h = dt;
}

static void inplane_rates(fa3_inplane *m, double theta2, double theta3, double dt, double omega2, double alpha2,
                          double omega3, double alpha3, fa3_inplane_loads *ld)
{
    ld->jump2 = omega2 - m->rate2;
    ld->jump3 = omega3 - m->rate3;
    m->t2 = theta2;
    m->t3 = theta3;
    m->h = dt;
    m->rate2 = omega2 + alpha2 * dt;
    m->rate3 = omega3 + alpha3 * dt;
    ld->elapsed = 0.0;
    ld->alpha2 = ld->alpha2_ft = alpha2;
    ld->alpha3 = ld->alpha3_ft = alpha3;
    ld->omega2 = omega2 + 0.5 * alpha2 * dt;
    ld->omega3 = omega3 + 0.5 * alpha3 * dt;
}

/* ------------------------------------------------------------------ Arm3DStepper */

/* cos and sin of a, from the cache slot t when a is the same angle (bitwise) as last time */
enum { TRIG_T1IN, TRIG_T1REF, TRIG_T2, TRIG_B3 };

static const fa3_trig *trig(fa3_trig *t, double a)
{
    if (!t->valid || memcmp(&t->a, &a, sizeof(a)) != 0) {
        t->a = a;
        t->c = cos(a);
        t->s = sin(a);
        t->valid = 1;
    }
    return t;
}

/* modal.arm3d.vertical_inputs into v [13]; s2, c2: sin and cos of theta2 */
static void vertical_inputs(double s2, double c2, double tau2, double tau3, double f_ax, double f_no, double alpha2,
                            double alpha3, double omega2, double omega3, double omega1, double g, double *v)
{
    double w2 = -omega2, w3 = omega3, w1s = omega1 * omega1;
    v[0] = -tau2;
    v[1] = tau3;
    v[2] = f_ax;
    v[3] = f_no;
    v[4] = -alpha2;
    v[5] = alpha3;
    v[6] = w2 * w2;
    v[7] = 2.0 * w2 * w3 + w3 * w3;
    v[8] = -g * c2;
    v[9] = -g * s2;
    v[10] = w1s * s2 * s2;
    v[11] = -w1s * s2 * c2;
    v[12] = w1s * c2 * c2;
}

/* Arm3DStepper._inputs: u [18] */
static void stepper_inputs(fa3_stepper *s, double tau1, double tau2, double tau3, const double *force,
                           double theta1, double theta2, double theta3, double omega1, double omega2, double omega3,
                           double alpha2, double alpha3, const double *h_loads, double *u)
{
    const fa3_trig *a1 = trig(&s->trig[TRIG_T1IN], theta1), *a2 = trig(&s->trig[TRIG_T2], theta2);
    const fa3_trig *ab = trig(&s->trig[TRIG_B3], theta2 - theta3);
    double c1 = a1->c, s1 = a1->s, fx = force[0], fy = force[1], fz = force[2];
    double f_h = -s1 * fx + c1 * fy, f_r = c1 * fx + s1 * fy, sb = ab->s, cb = ab->c;
    double f_ax = f_r * sb + fz * cb, f_no = -f_r * cb + fz * sb;
    u[0] = tau1;
    u[1] = f_h;
    u[2] = h_loads[0];
    u[3] = h_loads[1];
    u[4] = h_loads[2];
    vertical_inputs(a2->s, a2->c, tau2, tau3, f_ax, f_no, alpha2, alpha3, omega2, omega3, omega1, s->g,
                    u + FA3_VIN);
}

int fa3_stepper_init(fa3_stepper *s, const fa3_spec *spec, double theta1, double theta2, double theta3, double zeta,
                     double grid_step, double g, int joint_motion, int second_order, char *err)
{
    static const double zero3[3] = {0.0, 0.0, 0.0};
    fa_engine *e;
    int n, k;
    memset(s, 0, sizeof(*s));
    s->g = g;
    s->joint_motion = joint_motion;
    s->second_order = second_order ? 1 : 0;
    if (engine3d_init(&s->eng, spec, theta2, theta3, zeta, grid_step, err)) {
        engine3d_free(&s->eng);
        return -1;
    }
    e = s->eng.e;
    n = e->n;
    fa_motion_init(&s->m1, theta1, theta2, theta3);
    inplane_init(&s->m23, theta2, theta3);
    stepper_inputs(s, 0.0, 0.0, 0.0, zero3, theta1, theta2, theta3, 0.0, 0.0, 0.0, 0.0, 0.0, zero3, s->last_u);
    if (g != 0.0) { /* Engine3D.equilibrium */
        double Q[2 * FA3_MAX_MODES];
        for (k = 0; k < n; k++) {
            if (!(e->omega[k] > 0.0)) {
                fa_format_error(err, "a free joint (K = 0) has no static equilibrium under load");
                engine3d_free(&s->eng);
                return -1;
            }
        }
        for (k = 0; k < n; k++) {
            const double *Bk = e->B + (size_t)FA3_N_INPUTS * k;
            double q = Bk[0] * s->last_u[0];
            int c;
            for (c = 1; c < FA3_N_INPUTS; c++) q += Bk[c] * s->last_u[c];
            Q[k] = q;
        }
        for (k = 0; k < n; k++) {
            e->x[k] = Q[k] / (e->omega[k] * e->omega[k]);
            e->x[n + k] = 0.0;
        }
        fa_engine_outputs(e, s->last_u, e->y);
    }
    s->w1 = 0.0;
    s->rates23[0] = s->rates23[1] = 0.0;
    s->refs[0] = theta1;
    s->refs[1] = theta2;
    s->refs[2] = theta3;
    fa_engine_outputs(e, s->last_u, s->y);
    return 0;
}

void fa3_stepper_free(fa3_stepper *s) { engine3d_free(&s->eng); }

int fa3_stepper_step(fa3_stepper *s, double dt, const double *in, char *err)
{
    fa3_engine *E = &s->eng;
    fa_engine *e = E->e;
    fa_step_loads l1;
    fa3_inplane_loads l23;
    double t1 = in[0], t2 = in[1], t3 = in[2], u[FA3_N_INPUTS], uf[FA3_N_INPUTS], hl[3], w1;
    int same;
    if (s->joint_motion == 0) {
        fa_motion_samples(&s->m1, t1, t2, t3, dt, &l1);
        inplane_samples(&s->m23, t2, t3, dt, &l23);
    } else {
        fa_motion_derivatives(&s->m1, t1, t2, t3, dt, in[9], in[10], &l1);
        inplane_rates(&s->m23, t2, t3, dt, in[11], in[12], in[13], in[14], &l23);
    }
    /* rate jumps happened in the model of the last step: apply them before moving */
    if (l1.impulse != 0.0) engine3d_impulse(E, l1.impulse, l1.elapsed);
    if (l23.jump2 != 0.0 || l23.jump3 != 0.0) engine3d_inplane_impulse(E, -l23.jump2, l23.jump3, l23.elapsed);
    if (t2 != e->t2 || t3 != e->t3) {
        E->rev++; /* another model: the caches of the last one are stale (even if the move fails half way) */
        if (fa_engine_set_configuration(e, t2, t3, err)) return -1;
    }
    w1 = s->m1.rate;
    hl[0] = l1.alpha1;
    hl[1] = l1.coriolis2;
    hl[2] = l1.coriolis3;
    stepper_inputs(s, in[3], in[4], in[5], in + 6, t1, t2, t3, w1, l23.omega2, l23.omega3, l23.alpha2, l23.alpha3, hl,
                   u);
    memcpy(uf, u, sizeof(u));
    uf[2] = l1.alpha1_feedthrough;
    uf[FA3_VIN + 4] = -l23.alpha2_ft;
    uf[FA3_VIN + 5] = l23.alpha3_ft;
    same = uf[2] == u[2] && uf[FA3_VIN + 4] == u[FA3_VIN + 4] && uf[FA3_VIN + 5] == u[FA3_VIN + 5];
    if (engine3d_advance(E, dt, u, same ? NULL : uf, w1, l1.alpha1, -l23.omega2, l23.omega3, -l23.alpha2,
                         l23.alpha3)) {
        fa_format_error(err, "the coupled step failed");
        return -1;
    }
    memcpy(s->y, e->y, sizeof(s->y));
    s->rates23[0] = -l23.omega2;
    s->rates23[1] = l23.omega3;
    memcpy(s->last_u, u, sizeof(u));
    s->w1 = w1;
    s->refs[0] = s->m1.theta_end;
    s->refs[1] = t2 + s->m23.rate2 * dt;
    s->refs[2] = t3 + s->m23.rate3 * dt;
    return 0;
}

/* modal.arm3d.tip_in_plane; sb, cb: sin and cos of theta2 - theta3 */
static void tip_in_plane(double sb, double cb, double a, double nrm, double *out_r, double *up)
{
    *out_r = a * sb - nrm * cb;
    *up = a * cb + nrm * sb;
}

/* modal.arm3d.tip_in_base_frame; c1, s1: cos and sin of theta1 */
static void tip_in_base(double c1, double s1, double horizontal, double outward, double up, double *o)
{
    o[0] = outward * c1 - horizontal * s1;
    o[1] = outward * s1 + horizontal * c1;
    o[2] = up;
}

/* q^T M1 q and q^T M2 q (m x m), each as sum_j (sum_i q_i M_ij) q_j in that order */
static void quad_forms(const double *M1, const double *M2, const double *q, int m, double *f1, double *f2)
{
    int i, j;
    double r1[FA3_MAX_MODES], r2[FA3_MAX_MODES], s1 = 0.0, s2 = 0.0;
    for (j = 0; j < m; j++) r1[j] = r2[j] = 0.0;
    for (i = 0; i < m; i++) /* each r[j] summed in i's order */
        for (j = 0; j < m; j++) {
            r1[j] += q[i] * M1[i * m + j];
            r2[j] += q[i] * M2[i * m + j];
        }
    for (j = 0; j < m; j++) {
        s1 += r1[j] * q[j];
        s2 += r2[j] * q[j];
    }
    *f1 = s1;
    *f2 = s2;
}

/* Arm3DStepper._in_plane; a2, ab: the trig of theta2 and theta2 - theta3 */
static void in_plane(const fa3_stepper *s, const fa3_trig *a2, const fa3_trig *ab, const double *q, double ax,
                     double nrm, double *out_r, double *up)
{
    const fa3_engine *E = &s->eng;
    const fa_engine *e = E->e;
    tip_in_plane(ab->s, ab->c, ax, nrm, out_r, up);
    if (s->second_order) {
        int nh = E->nh, nv = E->nv;
        const double *qh = q, *qv = q + nh;
        double h2, h3, v2, v3, s2, s3;
        quad_forms(e->vec + E->off_h2, e->vec + E->off_h3, qh, nh, &h2, &h3);
        quad_forms(e->vec + E->off_v2, e->vec + E->off_v3, qv, nv, &v2, &v3);
        s2 = 0.5 * (h2 + v2);
        s3 = 0.5 * (h3 + v3);
        *out_r -= s2 * a2->s + s3 * ab->s;
        *up -= s2 * a2->c + s3 * ab->c;
    }
}

/* The static sag under the weights alone at the current configuration, in the arm's plane (outward, up): it
   changes only with the model (Arm3DStepper.outputs' _sag_key). */
static void sag_in_plane(fa3_stepper *s, const fa3_trig *a2, const fa3_trig *ab, double *plane)
{
    const fa3_engine *E = &s->eng;
    const fa_engine *e = E->e;
    const double *w = e->omega;
    double ug[FA3_N_INPUTS], qs[2 * FA3_MAX_MODES], ys[FA3_N_OUTPUTS], t2 = e->t2, t3 = e->t3;
    int n = E->n, o = FA3_VOUT, j, k;
    if (s->sag_valid && s->sag_rev == E->rev && s->sag_t2 == t2 && s->sag_t3 == t3) {
        plane[0] = s->sag_plane[0];
        plane[1] = s->sag_plane[1];
        return;
    }
    memset(ug, 0, sizeof(ug));
    ug[FA3_VIN + 8] = -s->g * a2->c;
    ug[FA3_VIN + 9] = -s->g * a2->s;
    for (k = 0; k < n; k++) {
        const double *Bk = e->B + (size_t)FA3_N_INPUTS * k;
        double f = 0.0;
        int c;
        for (c = 0; c < FA3_N_INPUTS; c++) f += Bk[c] * ug[c];
        qs[k] = f / (w[k] * w[k]);
    }
    for (j = 0; j < FA3_N_OUTPUTS; j++) {
        double t = 0.0;
        int c;
        for (k = 0; k < n; k++) t += e->C[j * n + k] * qs[k];
        for (c = 0; c < FA3_N_INPUTS; c++) t += e->D[j * FA3_N_INPUTS + c] * ug[c];
        ys[j] = t;
    }
    in_plane(s, a2, ab, qs, ys[o], ys[o + 1], &plane[0], &plane[1]);
    s->sag_plane[0] = plane[0];
    s->sag_plane[1] = plane[1];
    s->sag_t2 = t2;
    s->sag_t3 = t3;
    s->sag_rev = E->rev;
    s->sag_valid = 1;
}

void fa3_stepper_outputs(fa3_stepper *s, double *out)
{
    const fa3_engine *E = &s->eng;
    const fa_engine *e = E->e;
    const double *y = s->y, *q = e->x, *v = e->x + E->n, *w = e->omega;
    int n = E->n, nh = E->nh, nv = E->nv, k, j, o = FA3_VOUT;
    double t1 = s->refs[0], t2r = s->refs[1], t3r = s->refs[2], t2 = e->t2, t3 = e->t3;
    double horiz = y[0], out_r, up, acc[2 * FA3_MAX_MODES], sv[2 * FA3_MAX_MODES], vel3[3], acc3[3];
    double rv[3] = {0, 0, 0}, ra[3] = {0, 0, 0}, a_, b_, Qb[2 * FA3_MAX_MODES];
    const double *Q, *c0 = e->C, *cA = e->C + (size_t)o * n, *cN = e->C + (size_t)(o + 1) * n;
    const fa3_trig *a1 = trig(&s->trig[TRIG_T1REF], t1), *a2 = trig(&s->trig[TRIG_T2], t2);
    const fa3_trig *ab = trig(&s->trig[TRIG_B3], t2 - t3);
    in_plane(s, a2, ab, q, y[o], y[o + 1], &out_r, &up);
    tip_in_base(a1->c, a1->s, horiz, out_r, up, out);
    out[3] = horiz;
    out[4] = out_r;
    out[5] = up;
    /* elastic rates: C q' and C q'' with q'' from the modal equations (the coupling forces included); B u: the
       step's, when the model and the inputs are still those of the last step */
    if (E->q_valid && E->q_rev == E->rev) {
        Q = E->Q;
    } else {
        nz_inputs z;
        nonzero_inputs(s->last_u, &z);
        load_vector(E, s->last_u, &z, Qb);
        Q = Qb;
    }
    for (k = 0; k < n; k++) acc[k] = Q[k] - (2.0 * e->zeta) * w[k] * v[k] - w[k] * w[k] * q[k];
    if (s->w1 != 0.0) {
        const double *Ch = e->vec + E->off_ch, *Cv = e->vec + E->off_cv;
        double w1s = s->w1 * s->w1;
        skew_apply(E, v, sv);
        for (k = 0; k < n; k++) acc[k] = acc[k] + 2.0 * s->w1 * sv[k];
        for (k = 0; k < nh; k++) {
            double t = 0.0;
            for (j = 0; j < nh; j++) t += Ch[k * nh + j] * q[j];
            acc[k] += w1s * t;
        }
        for (k = 0; k < nv; k++) {
            double t = 0.0;
            for (j = 0; j < nv; j++) t += Cv[k * nv + j] * q[nh + j];
            acc[nh + k] += w1s * t;
        }
    }
    if (s->rates23[0] != 0.0 || s->rates23[1] != 0.0) {
        double w2 = s->rates23[0], w3 = s->rates23[1];
        const double *G2 = e->vec + E->off_g2, *G3 = e->vec + E->off_g3;
        for (k = 0; k < nv; k++) {
            double t = 0.0;
            for (j = 0; j < nv; j++) t += (w2 * G2[k * nv + j] + (w2 + w3) * G3[k * nv + j]) * v[nh + j];
            acc[nh + k] -= 2.0 * t;
        }
        if (s->w1 != 0.0) {
            const double *F2 = e->vec + E->off_f2, *F3 = e->vec + E->off_f3;
            for (k = 0; k < nh; k++) {
                double t = 0.0;
                for (j = 0; j < nv; j++) t += (w2 * F2[k * nv + j] + (w2 + w3) * F3[k * nv + j]) * q[nh + j];
                acc[k] -= 2.0 * s->w1 * t;
            }
        }
    }
    /* the tip's rows of C: tip_horizontal on the horizontal modes, tip_axial and tip_normal on the vertical ones */
    for (k = 0; k < nh; k++) {
        rv[0] += c0[k] * v[k];
        ra[0] += c0[k] * acc[k];
    }
    for (k = nh; k < n; k++) {
        rv[1] += cA[k] * v[k];
        ra[1] += cA[k] * acc[k];
        rv[2] += cN[k] * v[k];
        ra[2] += cN[k] * acc[k];
    }
    tip_in_plane(ab->s, ab->c, rv[1], rv[2], &a_, &b_);
    tip_in_base(a1->c, a1->s, rv[0], a_, b_, vel3);
    tip_in_plane(ab->s, ab->c, ra[1], ra[2], &a_, &b_);
    tip_in_base(a1->c, a1->s, ra[0], a_, b_, acc3);
    for (j = 0; j < 3; j++) {
        out[6 + j] = vel3[j];
        out[9 + j] = acc3[j];
    }
    out[12] = y[2];
    out[13] = y[3];
    out[14] = y[4];
    out[15] = y[o + 4];
    out[16] = y[o + 5];
    out[17] = y[5];
    out[18] = -y[o + 6];
    out[19] = y[o + 7];
    out[20] = t1 + y[1];
    out[21] = t2r - y[o + 2];
    out[22] = t3r + y[o + 3];
    if (s->g != 0.0) {
        double plane[2], sag[3];
        sag_in_plane(s, a2, ab, plane);
        tip_in_base(a1->c, a1->s, 0.0, plane[0], plane[1], sag);
        out[23] = sag[0];
        out[24] = sag[1];
        out[25] = sag[2];
    } else {
        out[23] = out[24] = out[25] = 0.0;
    }
}

void fa3_stepper_get_extra(const fa3_stepper *s, double *x)
{
    x[0] = s->m1.theta;
    x[1] = s->m1.rate;
    x[2] = s->m1.h;
    x[3] = s->m1.t2;
    x[4] = s->m1.t3;
    x[5] = s->m1.theta_end;
    x[6] = s->m1.rate_end;
    x += FA_MOTION_STATE;
    x[0] = s->m23.t2;
    x[1] = s->m23.t3;
    x[2] = s->m23.rate2;
    x[3] = s->m23.rate3;
    x[4] = s->m23.h;
    x += 5;
    memcpy(x, s->last_u, sizeof(s->last_u));
    x += FA3_N_INPUTS;
    x[0] = s->w1;
    x[1] = s->rates23[0];
    x[2] = s->rates23[1];
    x[3] = s->refs[0];
    x[4] = s->refs[1];
    x[5] = s->refs[2];
    memcpy(x + 6, s->y, sizeof(s->y));
}

void fa3_stepper_set_extra(fa3_stepper *s, const double *x)
{
    s->m1.theta = x[0];
    s->m1.rate = x[1];
    s->m1.h = x[2];
    s->m1.t2 = x[3];
    s->m1.t3 = x[4];
    s->m1.theta_end = x[5];
    s->m1.rate_end = x[6];
    x += FA_MOTION_STATE;
    s->m23.t2 = x[0];
    s->m23.t3 = x[1];
    s->m23.rate2 = x[2];
    s->m23.rate3 = x[3];
    s->m23.h = x[4];
    x += 5;
    memcpy(s->last_u, x, sizeof(s->last_u));
    x += FA3_N_INPUTS;
    s->w1 = x[0];
    s->rates23[0] = x[1];
    s->rates23[1] = x[2];
    s->refs[0] = x[3];
    s->refs[1] = x[4];
    s->refs[2] = x[5];
    memcpy(s->y, x + 6, sizeof(s->y));
    s->eng.rev++; /* the engine's state was restored (fa_engine_set_state): the model caches are stale */
    s->eng.q_valid = 0;
}

/* ------------------------------------------------------------------ flat API */

static int api_spec(const fa3_api_config *a, fa3_spec *sp, char *err)
{
    memset(sp, 0, sizeof(*sp));
    memcpy(&sp->h.p, a->params, sizeof(sp->h.p));
    sp->h.pinned = a->joint1 == 1;
    sp->h.K1 = a->joint1 == 1 ? a->K1 : 0.0;
    sp->h.root_twist = 0;
    sp->h.torsion = a->torsion != 0;
    sp->h.n_modes = a->n_h;
    sp->h.static_correction = a->static_correction != 0;
    memcpy(&sp->h.g, a->gauges, sizeof(sp->h.g));
    memcpy(&sp->vp, a->params, sizeof(sp->vp));
    if (sp->vp.EI2v == 0.0) sp->vp.EI2v = sp->vp.h.EI2;
    if (sp->vp.EI3v == 0.0) sp->vp.EI3v = sp->vp.h.EI3;
    sp->spring2 = a->joint2 == 1;
    sp->spring3 = a->joint3 == 1;
    sp->K2 = sp->spring2 ? a->K2 : 0.0;
    sp->K3 = sp->spring3 ? a->K3 : 0.0;
    sp->nv = a->n_v;
    if (fa_check_params(&sp->h.p, err) || fv_check_params(&sp->vp, err)) return -1;
    return 0;
}

void *flexarm3d_create(const fa3_api_config *a, double theta1, double theta2, double theta3, double zeta,
                       double grid_step, double g, int joint_motion, int second_order, char *err)
{
    fa3_spec sp;
    fa3_stepper *s;
    if (api_spec(a, &sp, err)) return NULL;
    s = (fa3_stepper *)calloc(1, sizeof(fa3_stepper));
    if (!s) {
        fa_format_error(err, "out of memory");
        return NULL;
    }
    if (fa3_stepper_init(s, &sp, theta1, theta2, theta3, zeta, grid_step, g, joint_motion, second_order, err)) {
        free(s);
        return NULL;
    }
    return s;
}

int flexarm3d_step(void *s, double dt, const double *in, double *out, char *err)
{
    if (fa3_stepper_step((fa3_stepper *)s, dt, in, err)) return -1;
    fa3_stepper_outputs((fa3_stepper *)s, out);
    return 0;
}

void flexarm3d_outputs(void *s, double *out) { fa3_stepper_outputs((fa3_stepper *)s, out); }

int flexarm3d_model(void *s, double *omega, double *vec)
{
    const fa_engine *e = ((fa3_stepper *)s)->eng.e;
    if (omega) memcpy(omega, e->omega, sizeof(double) * e->n);
    if (vec) memcpy(vec, e->vec, sizeof(double) * e->grid->vsize);
    return e->grid->vsize;
}

void flexarm3d_state(void *s, double *x, double *energy, int *solves)
{
    const fa_engine *e = ((fa3_stepper *)s)->eng.e;
    if (x) memcpy(x, e->x, sizeof(double) * 2 * e->n);
    if (energy) *energy = fa_engine_energy(e);
    if (solves) *solves = e->grid->solves;
}

void flexarm3d_destroy(void *s)
{
    if (!s) return;
    fa3_stepper_free((fa3_stepper *)s);
    free(s);
}
