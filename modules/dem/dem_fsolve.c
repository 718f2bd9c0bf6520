/* dem_fsolve.c — single-precision, two-group supernodal solves (dem_fsolve.h). */
#include "dem_fsolve.h"

#include <immintrin.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

struct dem_fsolve {
    size_t n, nsuper, xsize;
    const void *symbolic; /* the factor's integer arrays, to know when to rebuild */
    int *perm;            /* row k of L is row perm[k] of A */
    int *super, *pi, *px, *srow; /* CHOLMOD's supernodal arrays (copies) */
    float *Lx;
    /* schedule: label[s] 0 or 1, the group of supernode s, or 2, the top;
     * topidx[r] the place of row r in a group's buffer (-1: not a top row) */
    uint8_t *label;
    int *topidx;
    size_t ntop;
    double *y;       /* [n] permuted right-hand side / solution */
    double *buf[2];  /* [ntop] each group's updates to the top's rows */
    double *tmp[2];  /* [maxrows] per group */
    size_t maxrows;
    double par_fraction;
    int simd; /* 1: the AVX-512 supernode kernels */
};

void dem_fsolve_free(dem_fsolve *F)
{
    if (!F)
        return;
    free(F->perm);
    free(F->super);
    free(F->pi);
    free(F->px);
    free(F->srow);
    free(F->Lx);
    free(F->y);
    free(F->label);
    free(F->topidx);
    for (int g = 0; g < 2; g++) {
        free(F->buf[g]);
        free(F->tmp[g]);
    }
    free(F);
}

/* The schedule from the supernodal tree (parent of s: the supernode of its
 * first row below the diagonal block; CHOLMOD postorders the tree, so a
 * subtree of root f is the run [f - size + 1, f]). The frontier starts as
 * the roots; while its best cut into two runs of consecutive subtrees is
 * more than 10 % off balance, its largest subtree moves its root to the
 * top and its children to the frontier. */
static int schedule(dem_fsolve *F)
{
    size_t ns = F->nsuper;
    int *col2s = malloc(F->n * sizeof *col2s);
    long *parent = malloc((ns ? ns : 1) * sizeof *parent), *size = calloc(ns + 1, sizeof *size);
    long *next = malloc((ns + 1) * sizeof *next);
    double *work = calloc(ns + 1, sizeof *work); /* factor entries of each subtree */
    F->label = malloc((ns ? ns : 1) * sizeof *F->label);
    F->topidx = malloc((F->n ? F->n : 1) * sizeof *F->topidx);
    if (!col2s || !parent || !size || !next || !work || !F->label || !F->topidx) {
        free(col2s);
        free(parent);
        free(size);
        free(next);
        free(work);
        return CARDEM_ENOMEM;
    }
    for (size_t s = 0; s < ns; s++)
        for (int c = F->super[s]; c < F->super[s + 1]; c++)
            col2s[c] = (int)s;
    F->maxrows = 1;
    double total = 0.0;
    for (size_t s = 0; s < ns; s++) {
        int nc = F->super[s + 1] - F->super[s], nr = F->pi[s + 1] - F->pi[s];
        if ((size_t)nr > F->maxrows)
            F->maxrows = (size_t)nr;
        parent[s] = nr > nc ? col2s[F->srow[F->pi[s] + nc]] : -1;
        work[s] += (double)nr * (double)nc;
        size[s] += 1;
        total += (double)nr * (double)nc;
        if (parent[s] >= 0) {
            work[parent[s]] += work[s];
            size[parent[s]] += size[s];
        }
    }
    for (size_t s = 0; s < ns; s++)
        F->label[s] = 0;
    /* frontier: subtree roots in increasing order (a linked list) */
    long head = -1, tail = -1;
    for (size_t s = 0; s < ns; s++)
        if (parent[s] < 0) {
            next[s] = -1;
            if (tail >= 0)
                next[tail] = (long)s;
            else
                head = (long)s;
            tail = (long)s;
        }
    long cut = -1; /* last frontier root of group 0 */
    for (int round = 0; round < 256 && head >= 0; round++) {
        double sum = 0.0, fr = 0.0, best = INFINITY, big = -1.0;
        long bigf = -1;
        for (long f = head; f >= 0; f = next[f])
            fr += work[f];
        cut = -1;
        for (long f = head; f >= 0; f = next[f]) {
            sum += work[f];
            double off = fabs(sum - 0.5 * fr);
            if (off < best && next[f] >= 0) {
                best = off;
                cut = f;
            }
            if (work[f] > big) {
                big = work[f];
                bigf = f;
            }
        }
        if (cut >= 0 && best <= 0.05 * fr)
            break;
        /* expand the largest subtree: its root to the top, its children into its place */
        F->label[bigf] = 2;
        long prev = -1;
        for (long f = head; f >= 0 && f != bigf; f = next[f])
            prev = f;
        long after = next[bigf], first = -1, last = -1;
        for (long c = bigf - size[bigf] + 1; c < bigf; c++)
            if (parent[c] == bigf) {
                next[c] = -1;
                if (last >= 0)
                    next[last] = c;
                else
                    first = c;
                last = c;
            }
        if (first < 0) { /* a leaf: nothing to split further */
            if (prev >= 0)
                next[prev] = after;
            else
                head = after;
            cut = -1;
            continue;
        }
        next[last] = after;
        if (prev >= 0)
            next[prev] = first;
        else
            head = first;
        cut = -1;
    }
    /* labels: group 0 up to and including the subtree of `cut`, group 1 after */
    int g = 0; /* no useful cut (cut < 0): everything in group 0 */
    for (long f = head; f >= 0; f = next[f]) {
        for (long c = f - size[f] + 1; c <= f; c++)
            F->label[c] = (uint8_t)g;
        if (f == cut)
            g = 1;
    }
    /* check: a group's ancestors are in the group or in the top */
    int ok = 1;
    for (size_t s = 0; s < ns && ok; s++)
        if (F->label[s] < 2 && parent[s] >= 0 && F->label[parent[s]] != 2 && F->label[parent[s]] != F->label[s])
            ok = 0;
    size_t nt = 0;
    for (size_t r = 0; r < F->n; r++)
        F->topidx[r] = -1;
    for (size_t s = 0; s < ns; s++)
        if (ok ? F->label[s] == 2 : 0)
            for (int c = F->super[s]; c < F->super[s + 1]; c++)
                F->topidx[c] = (int)nt++;
    if (!ok) /* not a postorder after all: one serial group */
        for (size_t s = 0; s < ns; s++)
            F->label[s] = 0;
    F->ntop = nt;
    double in1 = 0.0, in0 = 0.0;
    for (size_t s = 0; s < ns; s++) {
        double w = (double)(F->pi[s + 1] - F->pi[s]) * (double)(F->super[s + 1] - F->super[s]);
        if (F->label[s] == 0)
            in0 += w;
        else if (F->label[s] == 1)
            in1 += w;
    }
    F->par_fraction = total > 0.0 && in1 > 0.0 ? 2.0 * fmin(in0, in1) / total : 0.0;
    free(col2s);
    free(parent);
    free(size);
    free(next);
    free(work);
    return CARDEM_OK;
}

typedef struct {
    dem_fsolve *F;
    const double *b;
    double *x;
} solve_ctx;

static void to_float(void *arg, size_t b, size_t e)
{
    void **a = arg;
    const double *src = a[0];
    float *dst = a[1];
    for (size_t k = b; k < e; k++)
        dst[k] = (float)src[k];
}

int dem_fsolve_update(dem_fsolve **io, const cholmod_factor *L, const dem_par *par)
{
    if (!L->is_super || !L->is_ll || L->xtype != CHOLMOD_REAL || L->itype != CHOLMOD_INT)
        return CARDEM_EINVAL;
    dem_fsolve *F = *io;
    if (F && (F->symbolic != L->s || F->n != L->n || F->nsuper != L->nsuper || F->xsize != L->xsize)) {
        dem_fsolve_free(F);
        F = *io = NULL;
    }
    if (!F) {
        F = calloc(1, sizeof *F);
        if (!F)
            return CARDEM_ENOMEM;
        F->n = L->n;
        F->nsuper = L->nsuper;
        F->xsize = L->xsize;
        F->symbolic = L->s;
        size_t ns = L->nsuper, ss = L->ssize;
        F->perm = malloc(F->n * sizeof *F->perm);
        F->super = malloc((ns + 1) * sizeof *F->super);
        F->pi = malloc((ns + 1) * sizeof *F->pi);
        F->px = malloc((ns + 1) * sizeof *F->px);
        F->srow = malloc((ss ? ss : 1) * sizeof *F->srow);
        F->Lx = malloc((F->xsize ? F->xsize : 1) * sizeof *F->Lx);
        F->y = malloc((F->n ? F->n : 1) * sizeof *F->y);
        if (!F->perm || !F->super || !F->pi || !F->px || !F->srow || !F->Lx || !F->y) {
            dem_fsolve_free(F);
            return CARDEM_ENOMEM;
        }
        memcpy(F->perm, L->Perm, F->n * sizeof *F->perm);
        memcpy(F->super, L->super, (ns + 1) * sizeof *F->super);
        memcpy(F->pi, L->pi, (ns + 1) * sizeof *F->pi);
        memcpy(F->px, L->px, (ns + 1) * sizeof *F->px);
        memcpy(F->srow, L->s, ss * sizeof *F->srow);
        if (schedule(F)) {
            dem_fsolve_free(F);
            return CARDEM_ENOMEM;
        }
        size_t nt = F->ntop;
        for (int g = 0; g < 2; g++) {
            F->buf[g] = malloc((nt ? nt : 1) * sizeof(double));
            F->tmp[g] = malloc(F->maxrows * sizeof(double));
            if (!F->buf[g] || !F->tmp[g]) {
                dem_fsolve_free(F);
                return CARDEM_ENOMEM;
            }
        }
        F->simd = __builtin_cpu_supports("avx512f") ? 1 : 0;
        *io = F;
    }
    void *arg[2] = {L->x, F->Lx};
    dem_run(par, F->xsize, to_float, arg);
    return CARDEM_OK;
}

double dem_fsolve_parallel_fraction(const dem_fsolve *F)
{
    return F->par_fraction;
}

int dem_fsolve_use_simd(dem_fsolve *F, int on)
{
    F->simd = on && __builtin_cpu_supports("avx512f") ? 1 : 0;
    return F->simd;
}

/* Adds the updates t[0..m) of a supernode's rows below its block into y
 * (rows of the group) or into top[] (rows of the top; top == NULL: into y). */
static void scatter_updates(const dem_fsolve *F, const int *rows, int m, const double *t, double *y, double *top)
{
    for (int i = 0; i < m; i++) {
        size_t r = (size_t)rows[i];
        if (top && F->topidx[r] >= 0)
            top[F->topidx[r]] += t[i];
        else
            y[r] -= t[i];
    }
}

/* Forward solve of supernode s: its block of y, then the updates of the
 * rows below (scatter_updates). Scalar code. */
static void forward_super_scalar(const dem_fsolve *F, size_t s, double *y, double *top, double *t)
{
    int k1 = F->super[s], nc = F->super[s + 1] - k1, nr = F->pi[s + 1] - F->pi[s];
    const float *Ls = F->Lx + F->px[s];
    const int *rows = F->srow + F->pi[s];
    double *x = y + k1;
    for (int c = 0; c < nc; c++) {
        const float *col = Ls + (size_t)c * (size_t)nr;
        double xc = x[c] / (double)col[c];
        x[c] = xc;
        for (int i = c + 1; i < nc; i++)
            x[i] -= (double)col[i] * xc;
    }
    int m = nr - nc;
    if (m <= 0)
        return;
    for (int i = 0; i < m; i++)
        t[i] = 0.0;
    for (int c = 0; c < nc; c++) {
        const float *col = Ls + (size_t)c * (size_t)nr + nc;
        double xc = x[c];
        for (int i = 0; i < m; i++)
            t[i] += (double)col[i] * xc;
    }
    scatter_updates(F, rows + nc, m, t, y, top);
}

/* Backward solve of supernode s (the rows below it are final). Scalar code. */
static void backward_super_scalar(const dem_fsolve *F, size_t s, double *y, double *t)
{
    int k1 = F->super[s], nc = F->super[s + 1] - k1, nr = F->pi[s + 1] - F->pi[s];
    const float *Ls = F->Lx + F->px[s];
    const int *rows = F->srow + F->pi[s];
    double *x = y + k1;
    int m = nr - nc;
    for (int i = 0; i < m; i++)
        t[i] = y[rows[nc + i]];
    for (int c = 0; c < nc; c++) {
        const float *col = Ls + (size_t)c * (size_t)nr + nc;
        /* four partial sums in a fixed order: the same bits on every build */
        double a0 = 0.0, a1 = 0.0, a2 = 0.0, a3 = 0.0;
        int i = 0;
        for (; i + 4 <= m; i += 4) {
            a0 += (double)col[i] * t[i];
            a1 += (double)col[i + 1] * t[i + 1];
            a2 += (double)col[i + 2] * t[i + 2];
            a3 += (double)col[i + 3] * t[i + 3];
        }
        for (; i < m; i++)
            a0 += (double)col[i] * t[i];
        x[c] -= (a0 + a1) + (a2 + a3);
    }
    for (int c = nc - 1; c >= 0; c--) {
        const float *col = Ls + (size_t)c * (size_t)nr;
        double v = x[c];
        for (int i = c + 1; i < nc; i++)
            v -= (double)col[i] * x[i];
        x[c] = v / (double)col[c];
    }
}

/* The same supernode solves in AVX-512 (chosen at run time, dem_fsolve_update):
 * the float factor read 8 entries at a time and widened to double, every
 * update a fused multiply-add. The updates of a row keep the scalar
 * kernel's order (column by column, four columns per pass over the rows so
 * that the partial results stay in registers); the dot products of the
 * backward solve sum in 8 lanes, then across them. So the bits differ from
 * the scalar kernels' in the last places, and do not depend on the number
 * of threads (the schedule is the factor's). */
#define FS_AVX512 __attribute__((target("avx512f")))

FS_AVX512 static inline __mmask8 fs_mask(int n)
{
    return (__mmask8)((1u << n) - 1u);
}

/* 8 (or the first n < 8) floats widened to doubles, the rest 0 */
FS_AVX512 static inline __m512d fs_ld(const float *p)
{
    return _mm512_cvtps_pd(_mm256_loadu_ps(p));
}

FS_AVX512 static inline __m512d fs_ldm(const float *p, int n)
{
    return _mm512_cvtps_pd(_mm512_castps512_ps256(_mm512_maskz_loadu_ps((__mmask16)((1u << n) - 1u), p)));
}

/* x[0..n) -= col[0..n) * a */
FS_AVX512 static inline void fs_axpy(double *x, const float *col, double a, int n)
{
    __m512d va = _mm512_set1_pd(a);
    int i = 0;
    for (; i + 8 <= n; i += 8)
        _mm512_storeu_pd(x + i, _mm512_fnmadd_pd(fs_ld(col + i), va, _mm512_loadu_pd(x + i)));
    if (i < n) {
        __mmask8 k = fs_mask(n - i);
        _mm512_mask_storeu_pd(x + i, k, _mm512_fnmadd_pd(fs_ldm(col + i, n - i), va, _mm512_maskz_loadu_pd(k, x + i)));
    }
}

/* sum of col[0..n) * v[0..n) */
FS_AVX512 static inline double fs_dot(const float *col, const double *v, int n)
{
    __m512d acc = _mm512_setzero_pd();
    int i = 0;
    for (; i + 8 <= n; i += 8)
        acc = _mm512_fmadd_pd(fs_ld(col + i), _mm512_loadu_pd(v + i), acc);
    if (i < n) {
        __mmask8 k = fs_mask(n - i);
        acc = _mm512_fmadd_pd(fs_ldm(col + i, n - i), _mm512_maskz_loadu_pd(k, v + i), acc);
    }
    return _mm512_reduce_add_pd(acc);
}

FS_AVX512 __attribute__((noinline)) static void forward_super_avx512(const dem_fsolve *F, size_t s, double *y,
                                                                     double *top, double *t)
{
    int k1 = F->super[s], nc = F->super[s + 1] - k1, nr = F->pi[s + 1] - F->pi[s];
    const float *Ls = F->Lx + F->px[s];
    const int *rows = F->srow + F->pi[s];
    double *x = y + k1;
    for (int c = 0; c < nc; c++) {
        const float *col = Ls + (size_t)c * (size_t)nr;
        double xc = x[c] / (double)col[c];
        x[c] = xc;
        fs_axpy(x + c + 1, col + c + 1, xc, nc - c - 1);
    }
    int m = nr - nc;
    if (m <= 0)
        return;
    for (int i = 0; i < m; i++)
        t[i] = 0.0;
    const float *B = Ls + nc; /* the rows below: column c at B + c nr */
    int c = 0;
    for (; c + 4 <= nc; c += 4) {
        const float *c0 = B + (size_t)c * (size_t)nr, *c1 = c0 + nr, *c2 = c1 + nr, *c3 = c2 + nr;
        __m512d x0 = _mm512_set1_pd(x[c]), x1 = _mm512_set1_pd(x[c + 1]), x2 = _mm512_set1_pd(x[c + 2]),
                x3 = _mm512_set1_pd(x[c + 3]);
        int i = 0;
        for (; i + 8 <= m; i += 8) {
            __m512d v = _mm512_loadu_pd(t + i);
            v = _mm512_fmadd_pd(fs_ld(c0 + i), x0, v);
            v = _mm512_fmadd_pd(fs_ld(c1 + i), x1, v);
            v = _mm512_fmadd_pd(fs_ld(c2 + i), x2, v);
            v = _mm512_fmadd_pd(fs_ld(c3 + i), x3, v);
            _mm512_storeu_pd(t + i, v);
        }
        if (i < m) {
            int r = m - i;
            __mmask8 k = fs_mask(r);
            __m512d v = _mm512_maskz_loadu_pd(k, t + i);
            v = _mm512_fmadd_pd(fs_ldm(c0 + i, r), x0, v);
            v = _mm512_fmadd_pd(fs_ldm(c1 + i, r), x1, v);
            v = _mm512_fmadd_pd(fs_ldm(c2 + i, r), x2, v);
            v = _mm512_fmadd_pd(fs_ldm(c3 + i, r), x3, v);
            _mm512_mask_storeu_pd(t + i, k, v);
        }
    }
    for (; c < nc; c++)
        fs_axpy(t, B + (size_t)c * (size_t)nr, -x[c], m); /* t += col x_c */
    scatter_updates(F, rows + nc, m, t, y, top);
}

FS_AVX512 __attribute__((noinline)) static void backward_super_avx512(const dem_fsolve *F, size_t s, double *y,
                                                                      double *t)
{
    int k1 = F->super[s], nc = F->super[s + 1] - k1, nr = F->pi[s + 1] - F->pi[s];
    const float *Ls = F->Lx + F->px[s];
    const int *rows = F->srow + F->pi[s];
    double *x = y + k1;
    int m = nr - nc;
    for (int i = 0; i < m; i++)
        t[i] = y[rows[nc + i]];
    if (m > 0) {
        const float *B = Ls + nc;
        int c = 0;
        for (; c + 4 <= nc; c += 4) {
            const float *c0 = B + (size_t)c * (size_t)nr, *c1 = c0 + nr, *c2 = c1 + nr, *c3 = c2 + nr;
            __m512d a0 = _mm512_setzero_pd(), a1 = a0, a2 = a0, a3 = a0;
            int i = 0;
            for (; i + 8 <= m; i += 8) {
                __m512d v = _mm512_loadu_pd(t + i);
                a0 = _mm512_fmadd_pd(fs_ld(c0 + i), v, a0);
                a1 = _mm512_fmadd_pd(fs_ld(c1 + i), v, a1);
                a2 = _mm512_fmadd_pd(fs_ld(c2 + i), v, a2);
                a3 = _mm512_fmadd_pd(fs_ld(c3 + i), v, a3);
            }
            if (i < m) {
                int r = m - i;
                __m512d v = _mm512_maskz_loadu_pd(fs_mask(r), t + i);
                a0 = _mm512_fmadd_pd(fs_ldm(c0 + i, r), v, a0);
                a1 = _mm512_fmadd_pd(fs_ldm(c1 + i, r), v, a1);
                a2 = _mm512_fmadd_pd(fs_ldm(c2 + i, r), v, a2);
                a3 = _mm512_fmadd_pd(fs_ldm(c3 + i, r), v, a3);
            }
            x[c] -= _mm512_reduce_add_pd(a0);
            x[c + 1] -= _mm512_reduce_add_pd(a1);
            x[c + 2] -= _mm512_reduce_add_pd(a2);
            x[c + 3] -= _mm512_reduce_add_pd(a3);
        }
        for (; c < nc; c++)
            x[c] -= fs_dot(B + (size_t)c * (size_t)nr, t, m);
    }
    for (int c = nc - 1; c >= 0; c--) {
        const float *col = Ls + (size_t)c * (size_t)nr;
        x[c] = (x[c] - fs_dot(col + c + 1, x + c + 1, nc - c - 1)) / (double)col[c];
    }
}

static void forward_super(const dem_fsolve *F, size_t s, double *y, double *top, double *t)
{
    if (F->simd)
        forward_super_avx512(F, s, y, top, t);
    else
        forward_super_scalar(F, s, y, top, t);
}

static void backward_super(const dem_fsolve *F, size_t s, double *y, double *t)
{
    if (F->simd)
        backward_super_avx512(F, s, y, t);
    else
        backward_super_scalar(F, s, y, t);
}

static void forward_groups(void *arg, size_t g0, size_t g1)
{
    solve_ctx *C = arg;
    dem_fsolve *F = C->F;
    for (size_t g = g0; g < g1; g++) {
        double *top = F->buf[g];
        memset(top, 0, F->ntop * sizeof(double));
        for (size_t s = 0; s < F->nsuper; s++)
            if (F->label[s] == g)
                forward_super(F, s, F->y, top, F->tmp[g]);
    }
}

static void backward_groups(void *arg, size_t g0, size_t g1)
{
    solve_ctx *C = arg;
    dem_fsolve *F = C->F;
    for (size_t g = g0; g < g1; g++)
        for (size_t s = F->nsuper; s-- > 0;)
            if (F->label[s] == g)
                backward_super(F, s, F->y, F->tmp[g]);
}

static void permute_in(void *arg, size_t b, size_t e)
{
    solve_ctx *C = arg;
    for (size_t k = b; k < e; k++)
        C->F->y[k] = C->b[C->F->perm[k]];
}

static void permute_out(void *arg, size_t b, size_t e)
{
    solve_ctx *C = arg;
    for (size_t k = b; k < e; k++)
        C->x[C->F->perm[k]] = C->F->y[k];
}

void dem_fsolve_solve(dem_fsolve *F, const double *b, double *x, const dem_par *par)
{
    solve_ctx C = {F, b, x};
    dem_run(par, F->n, permute_in, &C);
    dem_run_tasks(par, 2, forward_groups, &C);
    for (size_t s = 0; s < F->nsuper; s++)
        if (F->label[s] == 2)
            for (int r = F->super[s]; r < F->super[s + 1]; r++)
                F->y[r] -= F->buf[0][F->topidx[r]] + F->buf[1][F->topidx[r]];
    for (size_t s = 0; s < F->nsuper; s++)
        if (F->label[s] == 2)
            forward_super(F, s, F->y, NULL, F->tmp[0]);
    for (size_t s = F->nsuper; s-- > 0;)
        if (F->label[s] == 2)
            backward_super(F, s, F->y, F->tmp[0]);
    dem_run_tasks(par, 2, backward_groups, &C);
    dem_run(par, F->n, permute_out, &C);
}
