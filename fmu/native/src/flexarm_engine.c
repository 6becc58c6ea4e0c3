/* Configuration grid with sign-aligned bilinear mode tables, connection-based state transport and exact steps. */
#include "flexarm_engine.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

#define NBUCKETS 1024

struct fa_node {
    int i, j;
    void *modes;
    double *vec;
    fa_node *next;
};

struct fa_cell {
    int i, j;
    double x2[2], x3[2], w2, w3;
    int have_sigma[4], have_V[4], have_P[4], have_G3[2], have_S2[2];
    double *sigma[4];
    double *V[4];
    double *P[4]; /* edges (a, b): 0: (0, 1), 1: (2, 3), 2: (0, 2), 3: (1, 3) */
    double *G3[2], *S2[2];
    double *mem;
    fa_cell *next;
};

static const int EDGE_A[4] = {0, 2, 0, 1};
static const int EDGE_B[4] = {1, 3, 2, 3};

void fa_theta2_limits(int pinned, double *lo, double *hi)
{
    if (pinned) { /* rounded inwards, so that the solver accepts both ends (fmu.engine.theta2_limits) */
        *lo = asin(FA_SIN_THETA2_MIN);
        *hi = M_PI - *lo;
        while (sin(*lo) < FA_SIN_THETA2_MIN) *lo = nextafter(*lo, M_PI);
        while (sin(*hi) < FA_SIN_THETA2_MIN) *hi = nextafter(*hi, 0.0);
    } else {
        *lo = 0.0;
        *hi = M_PI;
    }
}

int fa_spec_equal(const fa_spec *a, const fa_spec *b)
{
    return memcmp(&a->p, &b->p, sizeof(a->p)) == 0 && a->pinned == b->pinned && a->root_twist == b->root_twist
           && a->torsion == b->torsion && a->n_modes == b->n_modes && a->static_correction == b->static_correction
           && a->K1 == b->K1 && memcmp(&a->g, &b->g, sizeof(a->g)) == 0;
}

static unsigned hash2(int i, int j) { return ((unsigned)i * 73856093u) ^ ((unsigned)j * 19349663u); }

/* ------------------------------------------------------------------ grid */

static void grid_warn(fa_grid *g, const char *msg)
{
    unsigned long h = 5381;
    const char *c;
    int k;
    for (c = msg; *c; c++) h = h * 33u + (unsigned char)*c;
    for (k = 0; k < g->nwarned; k++)
        if (g->warned[k] == h) return;
    if (g->nwarned < 256) g->warned[g->nwarned++] = h;
    if (g->nmessages < FA_MAX_MESSAGES) {
        size_t len = strlen(msg) + 1;
        char *m = (char *)malloc(len);
        if (m) {
            memcpy(m, msg, len);
            g->messages[g->nmessages++] = m;
        }
    }
}

char *fa_grid_pop_message(fa_grid *g)
{
    char *m;
    if (g->nmessages == 0) return NULL;
    m = g->messages[0];
    memmove(g->messages, g->messages + 1, sizeof(char *) * (g->nmessages - 1));
    g->nmessages--;
    return m;
}

static double coord2(const fa_grid *g, int i)
{
    if (i == 0) return g->origin[0];
    return fmin(fmax(g->origin[0] + i * g->step, g->lim2[0]), g->lim2[1]);
}

static double coord3(const fa_grid *g, int j)
{
    if (j == 0) return g->origin[1];
    return fmin(fmax(g->origin[1] + j * g->step, g->lim3[0]), g->lim3[1]);
}

static void free_cell(fa_cell *c)
{
    free(c->mem);
    free(c);
}

static void grid_clear(fa_grid *g)
{
    int b;
    for (b = 0; b < NBUCKETS; b++) {
        fa_node *nd = g->nodes[b];
        fa_cell *c = g->cells[b];
        while (nd) {
            fa_node *nx = nd->next;
            g->model.ops->free_modes(nd->modes);
            free(nd->vec);
            free(nd);
            nd = nx;
        }
        while (c) {
            fa_cell *nx = c->next;
            free_cell(c);
            c = nx;
        }
        g->nodes[b] = NULL;
        g->cells[b] = NULL;
    }
    g->nnodes = g->ncells = 0;
}

static fa_grid *grid_new(const fa_spec *spec, const fa_model *model, double t2, double t3, double step)
{
    fa_grid *g = (fa_grid *)calloc(1, sizeof(fa_grid));
    if (!g) return NULL;
    g->spec = *spec;
    g->model = *model;
    g->origin[0] = t2;
    g->origin[1] = t3;
    g->step = step;
    fa_theta2_limits(spec->pinned, &g->lim2[0], &g->lim2[1]);
    g->lim3[0] = -M_PI;
    g->lim3[1] = M_PI;
    g->n = model->n;
    g->vsize = model->vsize;
    g->ni = model->ni;
    g->no = model->no;
    g->nodes = (fa_node **)calloc(NBUCKETS, sizeof(fa_node *));
    g->cells = (fa_cell **)calloc(NBUCKETS, sizeof(fa_cell *));
    if (!g->nodes || !g->cells) {
        free(g->nodes);
        free(g->cells);
        free(g);
        return NULL;
    }
    return g;
}

static void grid_free(fa_grid *g)
{
    int k;
    if (!g) return;
    grid_clear(g);
    for (k = 0; k < g->nmessages; k++) free(g->messages[k]);
    free(g->nodes);
    free(g->cells);
    free(g);
}

/* Whether the caches exceed FA_MAX_NODES nodes or FA_GRID_BUDGET bytes (checked between configuration moves). */
static int grid_full(const fa_grid *g)
{
    double n = g->n, node = 8.0 * (n * (4 + FA_MAX_SIZE) + g->vsize) + 2 * n + 128;
    double cell = 8.0 * (4 * n + 4 * g->vsize + 8 * n * n) + 256;
    return g->nnodes > FA_MAX_NODES || g->nnodes * node + g->ncells * cell > FA_GRID_BUDGET;
}

static fa_node *grid_node(fa_grid *g, int i, int j)
{
    unsigned b = hash2(i, j) % NBUCKETS;
    fa_node *nd;
    for (nd = g->nodes[b]; nd; nd = nd->next)
        if (nd->i == i && nd->j == j) return nd;
    nd = (fa_node *)calloc(1, sizeof(fa_node));
    if (!nd) goto oom;
    nd->i = i;
    nd->j = j;
    nd->vec = (double *)calloc(g->vsize, sizeof(double));
    if (!nd->vec) goto oom;
    if (g->model.ops->solve(g->model.ctx, coord2(g, i), coord3(g, j), &nd->modes, nd->vec, g->err)) goto fail;
    g->solves++;
    nd->next = g->nodes[b];
    g->nodes[b] = nd;
    g->nnodes++;
    return nd;
oom:
    fa_format_error(g->err, "out of memory while solving the modes at a configuration node");
fail:
    if (nd) {
        if (nd->modes) g->model.ops->free_modes(nd->modes);
        free(nd->vec);
        free(nd);
    }
    return NULL;
}

/* The horizontal model (fmu.engine.ModelSpec): [omega | B (n x 5) | C (7 x n) | D (7 x 5) | eta(L2)]. */
static int horizontal_solve(void *ctx, double theta2, double theta3, void **modes, double *v, char *err)
{
    const fa_spec *s = (const fa_spec *)ctx;
    fa_config cfg;
    fa_fields *m = NULL;
    int n = s->n_modes;
    *modes = NULL;
    if (fa_config_init(&cfg, &s->p, theta2, theta3, s->pinned, s->K1, s->root_twist, s->torsion, err)) return -1;
    if (fa_solve_modes(&cfg, n, &m, err)) return -1;
    *modes = m;
    memcpy(v, m->omega, sizeof(double) * n);
    return fa_modal_model(m, &s->g, s->static_correction, v + FA_VEC_B(n), v + FA_VEC_C(n), v + FA_VEC_D(n),
                          v + FA_VEC_ETA(n), err);
}

static void horizontal_free(void *modes) { fa_fields_free((fa_fields *)modes); }

static int horizontal_inner(const void *a, const void *b, double *P)
{
    return fa_inner_product((const fa_fields *)a, (const fa_fields *)b, P);
}

static void horizontal_sign(void *ctx, double *v, const double *s)
{
    int n = ((const fa_spec *)ctx)->n_modes, q, r;
    for (q = 0; q < n; q++) {
        for (r = 0; r < FA_N_INPUTS; r++) v[FA_VEC_B(n) + FA_N_INPUTS * q + r] *= s[q];
        for (r = 0; r < FA_N_OUTPUTS; r++) v[FA_VEC_C(n) + r * n + q] *= s[q];
        v[FA_VEC_ETA(n) + q] *= s[q];
    }
}

static const fa_model_ops HORIZONTAL_OPS = {horizontal_solve, horizontal_free, horizontal_inner, horizontal_sign};

static fa_cell *grid_cell(fa_grid *g, int i, int j)
{
    unsigned b = hash2(i, j) % NBUCKETS;
    fa_cell *c;
    int n = g->n, k;
    size_t per;
    double *m;
    for (c = g->cells[b]; c; c = c->next)
        if (c->i == i && c->j == j) return c;
    c = (fa_cell *)calloc(1, sizeof(fa_cell));
    if (!c) goto oom;
    c->i = i;
    c->j = j;
    c->x2[0] = coord2(g, i);
    c->x2[1] = coord2(g, i + 1);
    c->x3[0] = coord3(g, j);
    c->x3[1] = coord3(g, j + 1);
    c->w2 = c->x2[1] - c->x2[0];
    c->w3 = c->x3[1] - c->x3[0];
    per = (size_t)4 * n + 4 * g->vsize + 8 * (size_t)n * n;
    c->mem = m = (double *)calloc(per, sizeof(double));
    if (!m) goto oom;
    for (k = 0; k < 4; k++) {
        c->sigma[k] = m;
        m += n;
    }
    for (k = 0; k < 4; k++) {
        c->V[k] = m;
        m += g->vsize;
    }
    for (k = 0; k < 4; k++) {
        c->P[k] = m;
        m += n * n;
    }
    for (k = 0; k < 2; k++) {
        c->G3[k] = m;
        m += n * n;
        c->S2[k] = m;
        m += n * n;
    }
    for (k = 0; k < n; k++) c->sigma[0][k] = 1.0;
    c->have_sigma[0] = 1;
    c->next = g->cells[b];
    g->cells[b] = c;
    g->ncells++;
    return c;
oom:
    if (c) free(c);
    fa_format_error(g->err, "out of memory in the configuration grid");
    return NULL;
}


static int cell_key(const fa_cell *c, int k, int *i, int *j)
{
    *i = c->i + (k >= 2);
    *j = c->j + (k % 2);
    return 0;
}

/* Edge e: <b_i, a_j> with b's weights, of the two nodes' raw modes. */
static const double *cell_edge(fa_grid *g, fa_cell *c, int e)
{
    if (!c->have_P[e]) {
        int ai, aj, bi, bj;
        fa_node *na, *nb;
        cell_key(c, EDGE_A[e], &ai, &aj);
        cell_key(c, EDGE_B[e], &bi, &bj);
        na = grid_node(g, ai, aj);
        if (!na) return NULL;
        nb = grid_node(g, bi, bj);
        if (!nb) return NULL;
        if (g->model.ops->inner(nb->modes, na->modes, c->P[e])) {
            fa_format_error(g->err, "out of memory in an edge inner product");
            return NULL;
        }
        c->have_P[e] = 1;
    }
    return c->P[e];
}

static const double *cell_sigma(fa_grid *g, fa_cell *c, int k);

static int edge_index(int a, int b)
{
    int e;
    for (e = 0; e < 4; e++)
        if (EDGE_A[e] == a && EDGE_B[e] == b) return e;
    return -1;
}

static void format_coords(const fa_grid *g, const fa_cell *c, int k, char *out)
{
    int i, j;
    char r2[40], r3[40];
    cell_key(c, k, &i, &j);
    fa_repr(round(coord2(g, i) * 1e6) / 1e6, r2);
    fa_repr(round(coord3(g, j) * 1e6) / 1e6, r3);
    sprintf(out, "(%s, %s)", r2, r3);
}

/* Signs of corner b's modes relative to corner 0, from the diagonal of edge (a, b). */
static int cell_align(fa_grid *g, fa_cell *c, int a, int b, double *out)
{
    int n = g->n, k;
    const double *P = cell_edge(g, c, edge_index(a, b));
    const double *sa;
    double mn = INFINITY;
    if (!P) return -1;
    sa = cell_sigma(g, c, a);
    if (!sa) return -1;
    for (k = 0; k < n; k++) {
        double d = P[k * n + k] * sa[k];
        if (fabs(d) < mn) mn = fabs(d);
        out[k] = d < 0.0 ? -1.0 : 1.0;
    }
    if (mn < FA_AMBIGUOUS_OVERLAP) {
        char msg[FA_ERRLEN], ca[100], cb[100];
        format_coords(g, c, a, ca);
        format_coords(g, c, b, cb);
        snprintf(msg, sizeof(msg),
                 "modes rotate fast between theta2, theta3 = %s and %s rad (smallest overlap %.3g): the interpolated "
                 "modes are inaccurate there; reduce config_grid_step",
                 ca, cb, mn);
        grid_warn(g, msg);
    }
    return 0;
}

static const double *cell_sigma(fa_grid *g, fa_cell *c, int k)
{
    int n = g->n;
    if (!c->have_sigma[k]) {
        if (k == 1) {
            if (cell_align(g, c, 0, 1, c->sigma[1])) return NULL;
        } else if (k == 2) {
            if (cell_align(g, c, 0, 2, c->sigma[2])) return NULL;
        } else {
            if (cell_align(g, c, 1, 3, c->sigma[3])) return NULL;
            if (c->have_sigma[2]) {
                double alt[FA_MAX_MODES];
                int q, same = 1;
                if (cell_align(g, c, 2, 3, alt)) return NULL;
                for (q = 0; q < n; q++)
                    if (alt[q] != c->sigma[3][q]) same = 0;
                if (!same) {
                    char msg[FA_ERRLEN];
                    snprintf(msg, sizeof(msg),
                             "mode signs are inconsistent around the configuration cell at theta2 = %.6g..%.6g rad, "
                             "theta3 = %.6g..%.6g rad: reduce config_grid_step",
                             c->x2[0], c->x2[1], c->x3[0], c->x3[1]);
                    grid_warn(g, msg);
                }
            }
        }
        c->have_sigma[k] = 1;
    }
    return c->sigma[k];
}

static const double *cell_corner(fa_grid *g, fa_cell *c, int k)
{
    if (!c->have_V[k]) {
        int i, j;
        fa_node *nd;
        double *v = c->V[k];
        cell_key(c, k, &i, &j);
        nd = grid_node(g, i, j);
        if (!nd) return NULL;
        memcpy(v, nd->vec, sizeof(double) * g->vsize);
        if (k != 0) {
            const double *s = cell_sigma(g, c, k);
            if (!s) return NULL;
            g->model.ops->sign(g->model.ctx, v, s);
        }
        c->have_V[k] = 1;
    }
    return c->V[k];
}

static int edge_connection(fa_grid *g, fa_cell *c, int a, int b, double length, double *S)
{
    int n = g->n, i, j;
    const double *P, *sa, *sb;
    if (length <= 0.0) {
        memset(S, 0, sizeof(double) * n * n);
        return 0;
    }
    P = cell_edge(g, c, edge_index(a, b));
    if (!P) return -1;
    sb = cell_sigma(g, c, b);
    if (!sb) return -1;
    sa = cell_sigma(g, c, a);
    if (!sa) return -1;
    for (i = 0; i < n; i++)
        for (j = 0; j < n; j++) {
            double pij = sb[i] * P[i * n + j] * sa[j], pji = sb[j] * P[j * n + i] * sa[i];
            S[i * n + j] = -(pij - pji) / (2.0 * length);
        }
    return 0;
}

static const double *cell_G3(fa_grid *g, fa_cell *c, int r)
{
    if (!c->have_G3[r]) {
        int a = r == 0 ? 0 : 2, b = r == 0 ? 1 : 3, n = g->n, i, j;
        double jc = g->spec.p.Jc_sin2;
        double *G = c->G3[r];
        if (edge_connection(g, c, a, b, c->w3, G)) return NULL;
        if (jc != 0.0 && c->w3 > 0.0) {
            const double *va = cell_corner(g, c, a), *vb;
            double eta[FA_MAX_MODES], f;
            if (!va) return NULL;
            vb = cell_corner(g, c, b);
            if (!vb) return NULL;
            int oe = n + (g->ni + g->no) * n + g->ni * g->no; /* eta in every model's vector */
            for (i = 0; i < n; i++) eta[i] = 0.5 * (va[oe + i] + vb[oe + i]);
            f = 0.5 * jc * sin(c->x3[0] + c->x3[1]);
            for (i = 0; i < n; i++)
                for (j = 0; j < n; j++) G[i * n + j] = G[i * n + j] - f * (eta[i] * eta[j]);
        }
        c->have_G3[r] = 1;
    }
    return c->G3[r];
}

static const double *cell_S2(fa_grid *g, fa_cell *c, int r)
{
    if (!c->have_S2[r]) {
        if (edge_connection(g, c, r == 0 ? 0 : 1, r == 0 ? 2 : 3, c->w2, c->S2[r])) return NULL;
        c->have_S2[r] = 1;
    }
    return c->S2[r];
}

static void cell_weights(const fa_cell *c, double t2, double t3, double *s)
{
    double s2 = c->w2 > 0.0 ? (t2 - c->x2[0]) / c->w2 : 0.0;
    double s3 = c->w3 > 0.0 ? (t3 - c->x3[0]) / c->w3 : 0.0;
    s[0] = fmin(fmax(s2, 0.0), 1.0);
    s[1] = fmin(fmax(s3, 0.0), 1.0);
}

static int cell_values(fa_grid *g, fa_cell *c, double s2, double s3, double *out)
{
    double w[4];
    int k, q, first = 1;
    w[0] = (1.0 - s2) * (1.0 - s3);
    w[1] = (1.0 - s2) * s3;
    w[2] = s2 * (1.0 - s3);
    w[3] = s2 * s3;
    for (k = 0; k < 4; k++) {
        const double *v;
        if (w[k] == 0.0) continue;
        v = cell_corner(g, c, k);
        if (!v) return -1;
        if (first)
            for (q = 0; q < g->vsize; q++) out[q] = w[k] * v[q];
        else
            for (q = 0; q < g->vsize; q++) out[q] = out[q] + w[k] * v[q];
        first = 0;
    }
    return 0;
}

/* X of the transfer T = I - X + X^2/2 for a move (d2, d3) centred at weights (s2, s3); returns 1 if X is set. */
static int cell_generator(fa_grid *g, fa_cell *c, double s2, double s3, double d2, double d3, double *X)
{
    int n = g->n, q, have = 0;
    if (d3 != 0.0) {
        const double *a, *b;
        if (s2 == 0.0) {
            if (!(a = cell_G3(g, c, 0))) return -1;
            for (q = 0; q < n * n; q++) X[q] = d3 * a[q];
        } else if (s2 == 1.0) {
            if (!(b = cell_G3(g, c, 1))) return -1;
            for (q = 0; q < n * n; q++) X[q] = d3 * b[q];
        } else {
            if (!(a = cell_G3(g, c, 0)) || !(b = cell_G3(g, c, 1))) return -1;
            for (q = 0; q < n * n; q++) X[q] = d3 * ((1.0 - s2) * a[q] + s2 * b[q]);
        }
        have = 1;
    }
    if (d2 != 0.0) {
        const double *a, *b;
        double t;
        if (s3 == 0.0) {
            if (!(a = cell_S2(g, c, 0))) return -1;
            for (q = 0; q < n * n; q++) {
                t = d2 * a[q];
                X[q] = have ? t + X[q] : t;
            }
        } else if (s3 == 1.0) {
            if (!(b = cell_S2(g, c, 1))) return -1;
            for (q = 0; q < n * n; q++) {
                t = d2 * b[q];
                X[q] = have ? t + X[q] : t;
            }
        } else {
            if (!(a = cell_S2(g, c, 0)) || !(b = cell_S2(g, c, 1))) return -1;
            for (q = 0; q < n * n; q++) {
                t = d2 * ((1.0 - s3) * a[q] + s3 * b[q]);
                X[q] = have ? t + X[q] : t;
            }
        }
        have = 1;
    }
    return have;
}

/* Apply T = I - X + X^2/2 to q and q' of x = [q, q']. */
static void transport(double *x, const double *X, int n)
{
    int r, i, j;
    for (r = 0; r < 2; r++) {
        double *y = x + r * n, xy[FA_MAX_MODES], xxy[FA_MAX_MODES];
        for (i = 0; i < n; i++) {
            double s = 0.0;
            for (j = 0; j < n; j++) s += y[j] * X[i * n + j];
            xy[i] = s;
        }
        for (i = 0; i < n; i++) {
            double s = 0.0;
            for (j = 0; j < n; j++) s += xy[j] * X[i * n + j];
            xxy[i] = s;
        }
        for (i = 0; i < n; i++) y[i] = y[i] - xy[i] + 0.5 * xxy[i];
    }
}

/* ------------------------------------------------------------------ engine */

static void engine_set_model(fa_engine *e, const double *vec)
{
    memcpy(e->vec, vec, sizeof(double) * e->grid->vsize);
    e->positive = e->omega[0] > 0.0;
    e->have_M = 0;
}

fa_engine *fa_engine_new(const fa_spec *spec, double theta2, double theta3, double zeta, double grid_step, char *err)
{
    fa_model model;
    model.ops = &HORIZONTAL_OPS;
    model.ctx = NULL; /* the grid's own copy of the spec (set in fa_engine_new_model) */
    model.n = spec->n_modes;
    model.ni = FA_N_INPUTS;
    model.no = FA_N_OUTPUTS;
    model.vsize = FA_VEC_SIZE(spec->n_modes);
    return fa_engine_new_model(spec, &model, theta2, theta3, zeta, grid_step, err);
}

fa_engine *fa_engine_new_model(const fa_spec *spec, const fa_model *model, double theta2, double theta3, double zeta,
                               double grid_step, char *err)
{
    fa_engine *e = (fa_engine *)calloc(1, sizeof(fa_engine));
    int n = model->n, vs = model->vsize, ni = model->ni, no = model->no;
    fa_cell *c;
    if (!e) goto oom;
    if (n < 1 || n > FA_MAX_MODES) {
        fa_format_error(err, "n_modes = %d is out of range: it must be an integer in [1, %d]", n, FA_MAX_MODES);
        free(e);
        return NULL;
    }
    if (ni > 32 || no > FA_ENGINE_MAX_OUTPUTS) {
        fa_format_error(err, "the model has %d inputs and %d outputs: at most 32 and %d", ni, no, FA_ENGINE_MAX_OUTPUTS);
        free(e);
        return NULL;
    }
    e->n = n;
    e->ni = ni;
    e->no = no;
    e->zeta = zeta;
    e->origin[0] = theta2;
    e->origin[1] = theta3;
    e->grid_step = grid_step;
    e->grid = grid_new(spec, model, theta2, theta3, grid_step);
    if (e->grid && model->ops == &HORIZONTAL_OPS) e->grid->model.ctx = &e->grid->spec;
    e->x = (double *)calloc((size_t)2 * n + vs + 6 * n + 2 * vs + (size_t)n * n, sizeof(double));
    if (!e->grid || !e->x) goto oom;
    e->vec = e->x + 2 * n;
    e->coef = e->vec + vs;
    e->work = e->coef + 6 * n;
    e->omega = e->vec;
    e->B = e->vec + n;
    e->C = e->B + ni * n;
    e->D = e->C + no * n;
    e->eta = e->D + no * ni;
    e->t2 = theta2;
    e->t3 = theta3;
    e->ci = e->cj = 0;
    c = grid_cell(e->grid, 0, 0);
    if (!c) goto fail;
    cell_weights(c, e->t2, e->t3, e->s);
    if (cell_values(e->grid, c, e->s[0], e->s[1], e->work)) goto fail;
    engine_set_model(e, e->work);
    {
        double u[32] = {0.0};
        fa_engine_outputs(e, u, e->y);
    }
    return e;
oom:
    fa_format_error(err, "out of memory");
    fa_engine_free(e);
    return NULL;
fail:
    fa_format_error(err, "%s", e->grid->err);
    fa_engine_free(e);
    return NULL;
}

fa_engine *fa_engine_retune(fa_engine *e, const fa_spec *spec, char *err)
{
    int n = e->n, corner, ki, kj, i, j;
    const fa_spec *os = &e->grid->spec;
    fa_cell *c;
    fa_node *nd, *nn;
    const double *sig;
    fa_config cfg;
    fa_fields *old = NULL;
    fa_engine *ne = NULL;
    double *P = NULL, *S = NULL;
    if (spec->n_modes != n) {
        fa_format_error(err, "n_modes = %d differs from the engine's %d", spec->n_modes, n);
        return NULL;
    }
    c = grid_cell(e->grid, e->ci, e->cj);
    if (!c) goto grid_fail;
    corner = (e->s[0] > 0.5 ? 2 : 0) + (e->s[1] > 0.5 ? 1 : 0);
    cell_key(c, corner, &ki, &kj);
    nd = grid_node(e->grid, ki, kj);
    if (!nd) goto grid_fail;
    sig = cell_sigma(e->grid, c, corner);
    if (!sig) goto grid_fail;
    if (fa_config_init(&cfg, &os->p, e->t2, e->t3, os->pinned, os->K1, os->root_twist, os->torsion, err)) return NULL;
    if (fa_solve_modes(&cfg, n, &old, err)) return NULL;
    P = (double *)malloc(sizeof(double) * (size_t)n * (size_t)(n + 1));
    if (!P) goto oom;
    S = P + (size_t)n * n;
    if (fa_inner_product(old, (const fa_fields *)nd->modes, P)) goto oom; /* <old_k, corner_j> */
    for (i = 0; i < n; i++) S[i] = P[i * n + i] * sig[i] < 0.0 ? -1.0 : 1.0;
    ne = fa_engine_new(spec, e->t2, e->t3, e->zeta, e->grid_step, err);
    if (!ne) goto done;
    nn = grid_node(ne->grid, 0, 0);
    if (!nn) {
        fa_format_error(err, "%s", ne->grid->err);
        fa_engine_free(ne);
        ne = NULL;
        goto done;
    }
    if (fa_inner_product((const fa_fields *)nn->modes, old, P)) goto oom; /* <new_j, old_i> */
    for (j = 0; j < n; j++) {
        double q = 0.0, v = 0.0;
        for (i = 0; i < n; i++) {
            q += P[j * n + i] * S[i] * e->x[i];
            v += P[j * n + i] * S[i] * e->x[n + i];
        }
        ne->x[j] = q;
        ne->x[n + j] = v;
    }
    memcpy(ne->y, e->y, sizeof(e->y));
    goto done;
grid_fail:
    fa_format_error(err, "%s", e->grid->err);
    return NULL;
oom:
    fa_format_error(err, "out of memory while projecting the modal state onto the new modes");
    fa_engine_free(ne);
    ne = NULL;
done:
    free(P);
    fa_fields_free(old);
    return ne;
}

void fa_engine_free(fa_engine *e)
{
    if (!e) return;
    grid_free(e->grid);
    free(e->x);
    free(e);
}

static int engine_walk(fa_engine *e, double t2n, double t3n, double *xw, char *err)
{
    fa_grid *g = e->grid;
    int i = e->ci, j = e->cj, n = e->n, it, q;
    double a2 = e->t2, a3 = e->t3;
    double *X = e->work + g->vsize;
    fa_cell *cell;
    for (it = 0; it < 1000000; it++) {
        double d2, d3, lam = 1.0, b2, b3, p2, p3;
        int exit2 = 0, exit3 = 0;
        cell = grid_cell(g, i, j);
        if (!cell) goto fail;
        d2 = t2n - a2;
        d3 = t3n - a3;
        if (d2 > 0.0 && t2n > cell->x2[1]) {
            lam = (cell->x2[1] - a2) / d2;
            exit2 = 1;
        } else if (d2 < 0.0 && t2n < cell->x2[0]) {
            lam = (cell->x2[0] - a2) / d2;
            exit2 = -1;
        }
        if (d3 > 0.0 && t3n > cell->x3[1]) {
            double l3 = (cell->x3[1] - a3) / d3;
            if (l3 < lam) {
                lam = l3;
                exit2 = 0;
                exit3 = 1;
            }
        } else if (d3 < 0.0 && t3n < cell->x3[0]) {
            double l3 = (cell->x3[0] - a3) / d3;
            if (l3 < lam) {
                lam = l3;
                exit2 = 0;
                exit3 = -1;
            }
        }
        lam = fmin(fmax(lam, 0.0), 1.0);
        if (!exit2 && !exit3) {
            b2 = t2n;
            b3 = t3n;
        } else {
            b2 = exit2 == 1 ? cell->x2[1] : (exit2 == -1 ? cell->x2[0] : a2 + lam * d2);
            b3 = exit3 == 1 ? cell->x3[1] : (exit3 == -1 ? cell->x3[0] : a3 + lam * d3);
        }
        p2 = b2 - a2;
        p3 = b3 - a3;
        if (p2 != 0.0 || p3 != 0.0) {
            double s[2];
            int h;
            cell_weights(cell, a2 + 0.5 * p2, a3 + 0.5 * p3, s);
            h = cell_generator(g, cell, s[0], s[1], p2, p3, X);
            if (h < 0) goto fail;
            if (h) transport(xw, X, n);
        }
        if (!exit2 && !exit3) break;
        {
            const double *sg;
            if (exit3 == 1) {
                sg = cell_sigma(g, cell, 1);
                j += 1;
            } else if (exit3 == -1) {
                fa_cell *nc;
                j -= 1;
                nc = grid_cell(g, i, j);
                if (!nc) goto fail;
                sg = cell_sigma(g, nc, 1);
            } else if (exit2 == 1) {
                sg = cell_sigma(g, cell, 2);
                i += 1;
            } else {
                fa_cell *nc;
                i -= 1;
                nc = grid_cell(g, i, j);
                if (!nc) goto fail;
                sg = cell_sigma(g, nc, 2);
            }
            if (!sg) goto fail;
            for (q = 0; q < n; q++) {
                xw[q] *= sg[q];
                xw[n + q] *= sg[q];
            }
        }
        a2 = b2;
        a3 = b3;
    }
    if (it >= 1000000) {
        fa_format_error(err, "configuration walk did not terminate");
        return -1;
    }
    cell = grid_cell(g, i, j);
    if (!cell) goto fail;
    {
        double s[2];
        cell_weights(cell, t2n, t3n, s);
        if (cell_values(g, cell, s[0], s[1], e->work)) goto fail;
        memcpy(e->x, xw, sizeof(double) * 2 * n);
        e->ci = i;
        e->cj = j;
        e->t2 = t2n;
        e->t3 = t3n;
        e->s[0] = s[0];
        e->s[1] = s[1];
        engine_set_model(e, e->work);
    }
    return 0;
fail:
    fa_format_error(err, "%s", g->err);
    return -1;
}

int fa_engine_set_configuration(fa_engine *e, double theta2, double theta3, char *err)
{
    fa_grid *g = e->grid;
    fa_cell *cell;
    int n = e->n;
    double xw[2 * FA_MAX_MODES];
    if (theta2 == e->t2 && theta3 == e->t3) return 0;
    if (grid_full(g)) grid_clear(g); /* recomputed identically when needed again */
    cell = grid_cell(g, e->ci, e->cj);
    if (!cell) goto fail;
    memcpy(xw, e->x, sizeof(double) * 2 * n);
    if (cell->x2[0] <= theta2 && theta2 <= cell->x2[1] && cell->x3[0] <= theta3 && theta3 <= cell->x3[1]) {
        /* common case: the move stays inside the current cell */
        double s_new[2];
        double *X = e->work + g->vsize;
        int h;
        cell_weights(cell, theta2, theta3, s_new);
        if (cell_values(g, cell, s_new[0], s_new[1], e->work)) goto fail;
        h = cell_generator(g, cell, 0.5 * (e->s[0] + s_new[0]), 0.5 * (e->s[1] + s_new[1]), theta2 - e->t2,
                           theta3 - e->t3, X);
        if (h < 0) goto fail;
        /* cell_values' result sits in work[0 .. vsize); X after it */
        if (h) transport(xw, X, n);
        memcpy(e->x, xw, sizeof(double) * 2 * n);
        e->t2 = theta2;
        e->t3 = theta3;
        e->s[0] = s_new[0];
        e->s[1] = s_new[1];
        engine_set_model(e, e->work);
        return 0;
    }
    return engine_walk(e, theta2, theta3, xw, err);
fail:
    fa_format_error(err, "%s", g->err);
    return -1;
}

static void engine_build_step(fa_engine *e, double dt)
{
    int n = e->n;
    double *c = e->coef;
    /* closed forms per mode, rigid modes included (fmu.engine._coefficients) */
    fa_step_coefficients(n, e->omega, e->zeta, dt, c, c + n, c + 2 * n, c + 3 * n, c + 4 * n, c + 5 * n);
    e->dt = dt;
    e->have_M = 1;
}

const double *fa_engine_advance(fa_engine *e, double dt, const double *u, int has_ft, double alpha1_ft)
{
    int n = e->n, k, r, c, ni = e->ni, no = e->no;
    double *q = e->x, *v = e->x + n;
    const double *p00, *p01, *p10, *p11, *g0, *g1, *B = e->B, *C = e->C, *D = e->D;
    if (!e->have_M || fabs(dt - e->dt) > 1e-9 * e->dt) engine_build_step(e, dt);
    p00 = e->coef;
    p01 = p00 + n;
    p10 = p01 + n;
    p11 = p10 + n;
    g0 = p11 + n;
    g1 = g0 + n;
    for (k = 0; k < n; k++) {
        const double *Bk = B + ni * k;
        double Q = Bk[0] * u[0], qn, vn;
        for (c = 1; c < ni; c++) Q += Bk[c] * u[c];
        qn = p00[k] * q[k] + p01[k] * v[k] + g0[k] * Q;
        vn = p10[k] * q[k] + p11[k] * v[k] + g1[k] * Q;
        q[k] = qn;
        v[k] = vn;
    }
    for (r = 0; r < no; r++) {
        const double *Cr = C + r * n, *Dr = D + ni * r;
        double s = Dr[0] * u[0];
        for (c = 1; c < ni; c++) s += Dr[c] * u[c];
        for (k = 0; k < n; k++) s += Cr[k] * q[k];
        e->y[r] = s;
    }
    if (has_ft && alpha1_ft != u[FA_ALPHA1]) /* the static correction of the alpha1 load at another acceleration */
        for (r = 0; r < no; r++) e->y[r] = e->y[r] + D[ni * r + FA_ALPHA1] * (alpha1_ft - u[FA_ALPHA1]);
    return e->y;
}

void fa_engine_impulse(fa_engine *e, double delta_omega1, double elapsed)
{
    int n = e->n, k;
    const double *p01, *p11;
    double tmp[6 * FA_MAX_MODES];
    if (delta_omega1 == 0.0) return;
    if (elapsed == 0.0) {
        for (k = 0; k < n; k++) e->x[n + k] += e->B[e->ni * k + FA_ALPHA1] * delta_omega1;
        return;
    }
    if (e->have_M && fabs(elapsed - e->dt) <= 1e-9 * e->dt) {
        p01 = e->coef + n;
        p11 = e->coef + 3 * n;
    } else { /* the free response over `elapsed` at the current modes */
        fa_step_coefficients(n, e->omega, e->zeta, elapsed, tmp, tmp + n, tmp + 2 * n, tmp + 3 * n, tmp + 4 * n,
                             tmp + 5 * n);
        p01 = tmp + n;
        p11 = tmp + 3 * n;
    }
    for (k = 0; k < n; k++) {
        double b = e->B[e->ni * k + FA_ALPHA1] * delta_omega1;
        e->x[k] += p01[k] * b;
        e->x[n + k] += p11[k] * b;
    }
}

void fa_engine_outputs(const fa_engine *e, const double *u, double *y)
{
    int n = e->n, r, k, c, ni = e->ni;
    for (r = 0; r < e->no; r++) {
        double s = 0.0, d;
        for (k = 0; k < n; k++) s += e->C[r * n + k] * e->x[k];
        d = e->D[ni * r] * u[0];
        for (c = 1; c < ni; c++) d += e->D[ni * r + c] * u[c];
        y[r] = s + d;
    }
}

double fa_engine_joint_rate(const fa_engine *e)
{
    int n = e->n, k;
    double s = 0.0;
    for (k = 0; k < n; k++) s += e->C[n + k] * e->x[n + k];
    return s;
}

void fa_engine_tip_rates(const fa_engine *e, const double *u, double *velocity, double *acceleration)
{
    int n = e->n, k, i;
    double vel = 0.0, acc = 0.0;
    for (k = 0; k < n; k++) {
        double q = e->x[k], v = e->x[n + k], w = e->omega[k], f = 0.0;
        for (i = 0; i < e->ni; i++) f += e->B[e->ni * k + i] * u[i];
        vel += e->C[k] * v;
        acc += e->C[k] * (f - (2.0 * e->zeta) * w * v - w * w * q);
    }
    *velocity = vel;
    *acceleration = acc;
}

double fa_engine_energy(const fa_engine *e)
{
    int n = e->n, k;
    double a = 0.0, b = 0.0;
    for (k = 0; k < n; k++) {
        double v = e->x[n + k], q = e->x[k];
        a += v * v;
        b += (e->omega[k] * e->omega[k] * q) * q;
    }
    return 0.5 * (a + b);
}

int fa_engine_set_state(fa_engine *e, const double *x, const double *y, double t2, double t3, int ci, int cj,
                        int has_dt, double dt, char *err)
{
    fa_cell *c;
    double s[2];
    if (grid_full(e->grid)) grid_clear(e->grid);
    c = grid_cell(e->grid, ci, cj);
    if (!c) goto fail;
    cell_weights(c, t2, t3, s);
    if (cell_values(e->grid, c, s[0], s[1], e->work)) goto fail;
    memcpy(e->x, x, sizeof(double) * 2 * e->n);
    memcpy(e->y, y, sizeof(double) * e->no);
    e->t2 = t2;
    e->t3 = t3;
    e->ci = ci;
    e->cj = cj;
    e->s[0] = s[0];
    e->s[1] = s[1];
    engine_set_model(e, e->work);
    if (has_dt) engine_build_step(e, dt);
    return 0;
fail:
    fa_format_error(err, "%s", e->grid->err);
    return -1;
}

/* ------------------------------------------------------------------ joint-1 motion (fmu.engine.Joint1Motion) */

void fa_motion_init(fa_motion *m, double theta1, double theta2, double theta3)
{
    m->theta = theta1; /* the reference angle at the start of the last step (its sample) */
    m->rate = 0.0;     /* the reference rate at the end of the last step */
    m->h = 0.0;        /* the last step's length (0: no step yet) */
    m->t2 = theta2;
    m->t3 = theta3;
    m->theta_end = theta1;
    m->rate_end = 0.0;
}

static void motion_config_rates(const fa_motion *m, double theta2, double theta3, double *r2, double *r3)
{
    if (m->h > 0.0) {
        *r2 = (theta2 - m->t2) / m->h;
        *r3 = (theta3 - m->t3) / m->h;
    } else {
        *r2 = *r3 = 0.0;
    }
}

static void motion_finish(fa_motion *m, double theta1, double theta2, double theta3, double dt, double rate_start,
                          double alpha)
{
    m->theta = theta1;
    m->h = dt;
    m->t2 = theta2;
    m->t3 = theta3;
    m->rate = rate_start + alpha * dt;
    m->theta_end = theta1 + (rate_start + 0.5 * alpha * dt) * dt;
    m->rate_end = m->rate;
}

void fa_motion_samples(fa_motion *m, double theta1, double theta2, double theta3, double dt, fa_step_loads *ld)
{
    double r2, r3, slope;
    motion_config_rates(m, theta2, theta3, &r2, &r3);
    if (m->h > 0.0) {
        double jump;
        slope = (theta1 - m->theta) / m->h;
        jump = slope - m->rate;
        ld->impulse = jump;
        ld->elapsed = m->h;
        ld->alpha1 = 0.0;
        ld->alpha1_feedthrough = jump / m->h;
    } else {
        slope = m->rate;
        ld->impulse = ld->elapsed = ld->alpha1 = ld->alpha1_feedthrough = 0.0;
    }
    ld->coriolis2 = slope * r2;
    ld->coriolis3 = slope * r3;
    motion_finish(m, theta1, theta2, theta3, dt, slope, 0.0);
}

void fa_motion_derivatives(fa_motion *m, double theta1, double theta2, double theta3, double dt, double rate,
                           double alpha, fa_step_loads *ld)
{
    double r2, r3, jump, w_mid;
    motion_config_rates(m, theta2, theta3, &r2, &r3);
    jump = rate - m->rate;
    motion_finish(m, theta1, theta2, theta3, dt, rate, alpha);
    w_mid = rate + 0.5 * alpha * dt;
    ld->impulse = jump;
    ld->elapsed = 0.0;
    ld->alpha1 = alpha;
    ld->alpha1_feedthrough = alpha;
    ld->coriolis2 = w_mid * r2;
    ld->coriolis3 = w_mid * r3;
}
