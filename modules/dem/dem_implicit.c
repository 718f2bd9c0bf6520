/* dem_implicit.c — the generalized-alpha step of dem_implicit.h. */
#define _GNU_SOURCE /* clock_gettime; dladdr */
#include "dem_implicit.h"

#include "dem_fsolve.h"

#include <cholmod.h>
#include <dlfcn.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

/* Dot products of PCG are summed over this many fixed chunks and then in
 * chunk order: the same bits on any number of threads. */
#define DOT_CHUNKS 64

struct dem_implicit {
    dem_implicit_opts o;
    size_t nb, ndof, nbonds;
    double am, af, beta, gamma;
    /* block pattern of J, both triangles and the diagonal: row b holds
     * blocks roff[b] .. roff[b+1] - 1, columns bcol[] increasing; dslot[b]
     * is the diagonal's; refslot[q] the block of kernel reference bref[q]
     * (bond, side) in its body's row: the other body's column. */
    uint32_t *roff, *bcol, *dslot, *refslot;
    double *blk; /* 9 per block, row-major (x, y, theta) */
    size_t nblk;
    /* scheme state */
    double *a[3];   /* a_n */
    int acc_valid;
    int breakable; /* some bond type has a finite strength */
    /* start of the step */
    double *q0[3], *v0[3], *f0[3];
    double *dq, *res, *dlt; /* [ndof], interleaved (x, y, theta) per body */
    double *dqs[3];         /* [nb] dq by component, for the bond pass (loop_place) */
    double *us0;            /* shear displacements at n */
    double *px0, *py0;      /* particle positions at n (with the step's shapes): the shear's midpoint */
    double *binv;           /* 9 per body: inverse diagonal blocks (PCG) */
    double *pr, *pz, *pp, *pq; /* PCG vectors */
    double dots[DOT_CHUNKS];
    /* Anderson acceleration of the quasi-Newton iteration: the last
     * anderson_m differences of iterates and of corrections */
    double *aDX, *aDF, *axp, *afp;
    int a_n, a_head;
    /* CHOLMOD */
    cholmod_common cc;
    int cc_started;
    cholmod_sparse *A;
    cholmod_factor *L;
    cholmod_dense *B, *X, *Y, *E;
    dem_fsolve *fs; /* DEM_SOLVE_CHOLMOD: the factor in single precision */
    long factor_index; /* step index of the factor, -1: none */
    double factor_h;
    dem_implicit_stats st;
    char why[256];
};

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void say(char *buf, size_t len, const char *fmt, ...)
{
    if (!buf || !len)
        return;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf, len, fmt, ap);
    va_end(ap);
}

dem_implicit_opts dem_implicit_defaults(void)
{
    return (dem_implicit_opts){.rho_inf = 1.0,
                               .solver = DEM_SOLVE_CHOLMOD,
                               .tol_um = 1e-6,
                               .lever_um = 50.0,
                               .max_iter = 30,
                               .refactor_every = 100,
                               .pcg_rtol = 1e-8,
                               .pcg_max_iter = 2000,
                               .anderson_m = 4};
}

void dem_implicit_free(dem_implicit *I)
{
    if (!I)
        return;
    dem_fsolve_free(I->fs);
    if (I->cc_started) {
        cholmod_free_factor(&I->L, &I->cc);
        cholmod_free_sparse(&I->A, &I->cc);
        cholmod_free_dense(&I->B, &I->cc);
        cholmod_free_dense(&I->X, &I->cc);
        cholmod_free_dense(&I->Y, &I->cc);
        cholmod_free_dense(&I->E, &I->cc);
        cholmod_finish(&I->cc);
    }
    free(I->roff);
    free(I->bcol);
    free(I->dslot);
    free(I->refslot);
    free(I->blk);
    for (int c = 0; c < 3; c++) {
        free(I->a[c]);
        free(I->q0[c]);
        free(I->v0[c]);
        free(I->f0[c]);
    }
    free(I->dq);
    for (int c = 0; c < 3; c++)
        free(I->dqs[c]);
    free(I->res);
    free(I->dlt);
    free(I->us0);
    free(I->px0);
    free(I->py0);
    free(I->binv);
    free(I->pr);
    free(I->pz);
    free(I->pp);
    free(I->pq);
    free(I->aDX);
    free(I->aDF);
    free(I->axp);
    free(I->afp);
    free(I);
}

static int cmp_u32(const void *a, const void *b)
{
    uint32_t x = *(const uint32_t *)a, y = *(const uint32_t *)b;
    return (x > y) - (x < y);
}

static uint32_t other_body(const dem_system *s, uint32_t ref)
{
    uint32_t k = ref >> 1;
    return (ref & 1u) ? s->pbody[s->bi[k]] : s->pbody[s->bj[k]];
}

/* The block pattern: each body's row lists itself and every body it
 * shares a bond with, increasing. */
static int build_pattern(dem_implicit *I, const dem_system *s)
{
    size_t nb = s->n_bodies;
    I->roff = malloc((nb + 1) * sizeof *I->roff);
    I->dslot = malloc((nb ? nb : 1) * sizeof *I->dslot);
    I->refslot = malloc((s->boff[nb] ? s->boff[nb] : 1) * sizeof *I->refslot);
    uint32_t *tmp = malloc(((size_t)s->boff[nb] + nb + 1) * sizeof *tmp);
    if (!I->roff || !I->dslot || !I->refslot || !tmp) {
        free(tmp);
        return CARDEM_ENOMEM;
    }
    size_t w = 0;
    for (size_t b = 0; b < nb; b++) {
        size_t r0 = w;
        tmp[w++] = (uint32_t)b;
        for (uint32_t q = s->boff[b]; q < s->boff[b + 1]; q++)
            tmp[w++] = other_body(s, s->bref[q]);
        qsort(tmp + r0, w - r0, sizeof *tmp, cmp_u32);
        size_t u = r0;
        for (size_t e = r0; e < w; e++)
            if (e == r0 || tmp[e] != tmp[u - 1])
                tmp[u++] = tmp[e];
        w = u;
        I->roff[b] = (uint32_t)r0;
    }
    I->roff[nb] = (uint32_t)w;
    I->nblk = w;
    I->bcol = malloc((w ? w : 1) * sizeof *I->bcol);
    I->blk = calloc(9 * (w ? w : 1), sizeof *I->blk);
    if (!I->bcol || !I->blk) {
        free(tmp);
        return CARDEM_ENOMEM;
    }
    memcpy(I->bcol, tmp, w * sizeof *tmp);
    free(tmp);
    for (size_t b = 0; b < nb; b++) {
        uint32_t lo = I->roff[b], hi = I->roff[b + 1];
        for (uint32_t e = lo; e < hi; e++)
            if (I->bcol[e] == b)
                I->dslot[b] = e;
        for (uint32_t q = s->boff[b]; q < s->boff[b + 1]; q++) {
            uint32_t o = other_body(s, s->bref[q]), a = lo, z = hi;
            while (a < z) { /* lower bound of o in the row */
                uint32_t mid = a + (z - a) / 2;
                if (I->bcol[mid] < o)
                    a = mid + 1;
                else
                    z = mid;
            }
            I->refslot[q] = a;
        }
    }
    return CARDEM_OK;
}

/* The lower triangle of J in CHOLMOD's compressed columns: column 3B + c
 * holds the rows 3B + c .. 3B + 2 of the diagonal block, then the 3 rows
 * of every body A > B of row B (J symmetric: J(A,B) = J(B,A)^T). */
static int build_cholmod(dem_implicit *I, char *err, size_t errlen)
{
    size_t nb = I->nb, n = I->ndof, nnz = 0;
    for (size_t b = 0; b < nb; b++) {
        size_t upper = I->roff[b + 1] - I->dslot[b] - 1;
        nnz += 6 + 9 * upper;
    }
    if (n > (size_t)INT32_MAX || nnz > (size_t)INT32_MAX) {
        say(err, errlen, "%zu unknowns, %zu matrix entries: too many for CHOLMOD's int interface", n, nnz);
        return CARDEM_EINVAL;
    }
    cholmod_start(&I->cc);
    I->cc_started = 1;
    I->cc.print = 0;
    I->cc.supernodal = CHOLMOD_SUPERNODAL;
    I->A = cholmod_allocate_sparse(n, n, nnz, 1, 1, -1, CHOLMOD_REAL, &I->cc);
    I->B = cholmod_zeros(n, 1, CHOLMOD_REAL, &I->cc);
    if (!I->A || !I->B) {
        say(err, errlen, "out of memory for the %zu x %zu matrix (%zu entries)", n, n, nnz);
        return CARDEM_ENOMEM;
    }
    int *Ap = I->A->p, *Ai = I->A->i;
    size_t w = 0;
    for (size_t b = 0; b < nb; b++) {
        uint32_t d = I->dslot[b], hi = I->roff[b + 1];
        for (int c = 0; c < 3; c++) {
            Ap[3 * b + (size_t)c] = (int)w;
            for (int r = c; r < 3; r++)
                Ai[w++] = (int)(3 * b + (size_t)r);
            for (uint32_t e = d + 1; e < hi; e++)
                for (int r = 0; r < 3; r++)
                    Ai[w++] = (int)(3 * (size_t)I->bcol[e] + (size_t)r);
        }
    }
    Ap[n] = (int)w;
    return CARDEM_OK;
}

static void fill_cholmod(dem_implicit *I)
{
    double *Ax = I->A->x;
    size_t w = 0;
    for (size_t b = 0; b < I->nb; b++) {
        uint32_t d = I->dslot[b], hi = I->roff[b + 1];
        for (int c = 0; c < 3; c++) {
            for (int r = c; r < 3; r++)
                Ax[w++] = I->blk[9 * (size_t)d + 3 * (size_t)r + (size_t)c];
            for (uint32_t e = d + 1; e < hi; e++)
                for (int r = 0; r < 3; r++)
                    Ax[w++] = I->blk[9 * (size_t)e + 3 * (size_t)c + (size_t)r]; /* J(A,B)[r][c] = J(B,A)[c][r] */
        }
    }
}

int dem_implicit_create(const dem_system *s, const dem_implicit_opts *o, dem_implicit **out, char *err,
                        size_t errlen)
{
    *out = NULL;
    if (!s->finalized) {
        say(err, errlen, "the DEM system is not finalized");
        return CARDEM_EINVAL;
    }
    if (!(o->rho_inf >= 0.0 && o->rho_inf <= 1.0) || !(o->tol_um > 0.0) || !(o->lever_um > 0.0) ||
        o->max_iter < 1 || o->refactor_every < 1 || !(o->pcg_rtol > 0.0 && o->pcg_rtol < 1.0) ||
        o->pcg_max_iter < 1 || o->anderson_m < 0 || o->anderson_m > 16 || !(o->drag_per_ms >= 0.0) || (o->solver != DEM_SOLVE_CHOLMOD && o->solver != DEM_SOLVE_PCG && o->solver != DEM_SOLVE_CHOLMOD_DOUBLE)) {
        say(err, errlen,
            "bad implicit options: rho_inf %g (0..1), tol_um %g (> 0), lever_um %g (> 0), max_iter %d (>= 1), "
            "refactor_every %ld (>= 1), pcg_rtol %g (0..1), pcg_max_iter %d (>= 1), anderson_m %d (0..16), "
            "drag_per_ms %g (>= 0)",
            o->rho_inf, o->tol_um, o->lever_um, o->max_iter, o->refactor_every, o->pcg_rtol, o->pcg_max_iter,
            o->anderson_m, o->drag_per_ms);
        return CARDEM_EINVAL;
    }
    dem_implicit *I = calloc(1, sizeof *I);
    if (!I) {
        say(err, errlen, "out of memory");
        return CARDEM_ENOMEM;
    }
    I->o = *o;
    I->nb = s->n_bodies;
    I->ndof = 3 * s->n_bodies;
    I->nbonds = s->n_bonds;
    double rho = o->rho_inf;
    I->am = (2.0 * rho - 1.0) / (rho + 1.0);
    I->af = rho / (rho + 1.0);
    I->gamma = 0.5 - I->am + I->af;
    I->beta = 0.25 * (1.0 - I->am + I->af) * (1.0 - I->am + I->af);
    I->factor_index = -1;
    for (size_t p = 0; p < s->n_props; p++)
        if (isfinite(s->props[p].tensile_strength) || isfinite(s->props[p].shear_strength))
            I->breakable = 1;
    size_t nb = I->nb ? I->nb : 1, nd = 3 * nb;
    int bad = 0;
    for (int c = 0; c < 3; c++) {
        bad |= !(I->a[c] = calloc(nb, sizeof(double)));
        bad |= !(I->q0[c] = malloc(nb * sizeof(double)));
        bad |= !(I->v0[c] = malloc(nb * sizeof(double)));
        bad |= !(I->f0[c] = malloc(nb * sizeof(double)));
    }
    bad |= !(I->dq = calloc(nd, sizeof(double)));
    for (int c = 0; c < 3; c++)
        bad |= !(I->dqs[c] = calloc(nb, sizeof(double)));
    bad |= !(I->res = calloc(nd, sizeof(double)));
    bad |= !(I->dlt = calloc(nd, sizeof(double)));
    bad |= !(I->us0 = malloc((s->n_bonds ? s->n_bonds : 1) * sizeof(double)));
    bad |= !(I->px0 = malloc((s->n_particles ? s->n_particles : 1) * sizeof(double)));
    bad |= !(I->py0 = malloc((s->n_particles ? s->n_particles : 1) * sizeof(double)));
    bad |= !(I->pr = calloc(nd, sizeof(double))); /* the right-hand side of every solver */
    if (o->solver == DEM_SOLVE_PCG) {
        bad |= !(I->binv = calloc(9 * nb, sizeof(double)));
        bad |= !(I->pz = calloc(nd, sizeof(double)));
        bad |= !(I->pp = calloc(nd, sizeof(double)));
        bad |= !(I->pq = calloc(nd, sizeof(double)));
    }
    if (o->anderson_m > 0) {
        bad |= !(I->aDX = malloc((size_t)o->anderson_m * nd * sizeof(double)));
        bad |= !(I->aDF = malloc((size_t)o->anderson_m * nd * sizeof(double)));
        bad |= !(I->axp = malloc(nd * sizeof(double)));
        bad |= !(I->afp = malloc(nd * sizeof(double)));
    }
    if (bad || build_pattern(I, s)) {
        dem_implicit_free(I);
        say(err, errlen, "out of memory for the implicit step of %zu bodies", s->n_bodies);
        return CARDEM_ENOMEM;
    }
    if (o->solver != DEM_SOLVE_PCG) {
        int rc = build_cholmod(I, err, errlen);
        if (rc) {
            dem_implicit_free(I);
            return rc;
        }
    }
    *out = I;
    return CARDEM_OK;
}

void dem_implicit_reset(dem_implicit *I, const dem_system *s)
{
    for (size_t b = 0; b < I->nb; b++) {
        I->a[0][b] = s->fx[b] * s->inv_mx[b];
        I->a[1][b] = s->fy[b] * s->inv_my[b];
        I->a[2][b] = s->torque[b] * s->inv_I[b];
    }
    I->acc_valid = 1;
}

double *dem_implicit_acc(dem_implicit *I, int component)
{
    return component >= 0 && component < 3 ? I->a[component] : NULL;
}

void dem_implicit_set_acc_valid(dem_implicit *I)
{
    I->acc_valid = 1;
}

const dem_implicit_stats *dem_implicit_get_stats(const dem_implicit *I)
{
    return &I->st;
}

const char *dem_implicit_why(const dem_implicit *I)
{
    return I->why;
}

/* ---------------------------------------------------------------- */
/* Loops                                                              */
/* ---------------------------------------------------------------- */

typedef struct {
    dem_implicit *I;
    dem_system *s;
    double h;
    atomic_size_t broke;
    const double *x; /* matvec / precondition input */
    double *y;       /* output */
} ctx_t;

#define run(par, n, fn, C) dem_run((par), (n), (fn), (C))

static int dof_fixed(const dem_system *s, size_t b, int c)
{
    static const unsigned flag[3] = {DEM_FIX_X, DEM_FIX_Y, DEM_FIX_ROT};
    return (s->fixed[b] & flag[c]) != 0 || (c == 2 && !(s->inv_I[b] > 0.0));
}

static double body_mass(const dem_system *s, size_t b, int c)
{
    return c == 2 ? s->inertia[b] : s->mass[b];
}

/* Save the start of the step. */
static void loop_save(void *arg, size_t b0, size_t b1)
{
    ctx_t *C = arg;
    dem_implicit *I = C->I;
    dem_system *s = C->s;
    for (size_t b = b0; b < b1; b++) {
        I->q0[0][b] = s->x[b];
        I->q0[1][b] = s->y[b];
        I->q0[2][b] = s->theta[b];
        I->v0[0][b] = s->vx[b];
        I->v0[1][b] = s->vy[b];
        I->v0[2][b] = s->omega[b];
        I->f0[0][b] = s->fx[b];
        I->f0[1][b] = s->fy[b];
        I->f0[2][b] = s->torque[b];
        for (uint32_t p = s->pstart[b]; p < s->pstart[b + 1]; p++) {
            I->px0[p] = s->px[p];
            I->py0[p] = s->py[p];
        }
    }
}

static void loop_save_bonds(void *arg, size_t k0, size_t k1)
{
    ctx_t *C = arg;
    memcpy(C->I->us0 + k0, C->s->us + k0, (k1 - k0) * sizeof(double));
}

/* Restore the start of the step (failure, or a retry with a new factor),
 * particles included. */
static void loop_restore(void *arg, size_t b0, size_t b1)
{
    ctx_t *C = arg;
    dem_implicit *I = C->I;
    dem_system *s = C->s;
    for (size_t b = b0; b < b1; b++) {
        s->x[b] = I->q0[0][b];
        s->y[b] = I->q0[1][b];
        s->theta[b] = I->q0[2][b];
        s->vx[b] = I->v0[0][b];
        s->vy[b] = I->v0[1][b];
        s->omega[b] = I->v0[2][b];
        s->fx[b] = I->f0[0][b];
        s->fy[b] = I->f0[1][b];
        s->torque[b] = I->f0[2][b];
        for (uint32_t p = s->pstart[b]; p < s->pstart[b + 1]; p++) {
            s->px[p] = I->px0[p];
            s->py[p] = I->py0[p];
        }
    }
}

/* Predictor: a_{n+1} = a_n, i.e. dq = h v_n + h^2/2 a_n; fixed dofs move
 * with their velocity. */
static void loop_predict(void *arg, size_t b0, size_t b1)
{
    ctx_t *C = arg;
    dem_implicit *I = C->I;
    double h = C->h;
    for (size_t b = b0; b < b1; b++)
        for (int c = 0; c < 3; c++)
            I->dq[3 * b + (size_t)c] = dof_fixed(C->s, b, c) ? h * I->v0[c][b]
                                                               : h * I->v0[c][b] + 0.5 * h * h * I->a[c][b];
}

/* Newmark's acceleration at n+1 from the step's displacement. */
static inline double acc_new(const dem_implicit *I, double h, double dq, double v0, double a0)
{
    return (dq - h * v0 - h * h * (0.5 - I->beta) * a0) / (I->beta * h * h);
}

/* Positions and velocities of the iterate; particles placed. */
static void loop_place(void *arg, size_t b0, size_t b1)
{
    ctx_t *C = arg;
    dem_implicit *I = C->I;
    dem_system *s = C->s;
    double h = C->h;
    double *q[3] = {s->x, s->y, s->theta}, *v[3] = {s->vx, s->vy, s->omega};
    for (size_t b = b0; b < b1; b++) {
        for (int c = 0; c < 3; c++) {
            double dq = I->dq[3 * b + (size_t)c];
            I->dqs[c][b] = dq; /* the bond pass's copy by component */
            q[c][b] = I->q0[c][b] + dq;
            if (dof_fixed(s, b, c)) {
                v[c][b] = I->v0[c][b];
            } else {
                double a1 = acc_new(I, h, dq, I->v0[c][b], I->a[c][b]);
                v[c][b] = I->v0[c][b] + h * ((1.0 - I->gamma) * I->a[c][b] + I->gamma * a1);
            }
        }
    }
    dem_place_bodies(s, b0, b1);
}

/* Bond forces of the iterate: springs at q_{n+1}, shear from the step's
 * contact displacement, dashpots at v_{n+1}; each body computes the bonds
 * it owns (dem_bond_pass) and leaves the other body's share in the bond's
 * record. */
static void loop_bonds(void *arg, size_t b0, size_t b1)
{
    ctx_t *C = arg;
    dem_pass_opts o = {.dq = {C->I->dqs[0], C->I->dqs[1], C->I->dqs[2]},
                       .us0 = C->I->us0,
                       .px0 = C->I->px0,
                       .py0 = C->I->py0,
                       .fused = 1};
    dem_bond_pass(C->s, b0, b1, &o);
}

/* Each body adds the bonds whose j it holds, in bond order (F_{n+1}), and
 * forms its residual. */
static void loop_residual(void *arg, size_t b0, size_t b1)
{
    ctx_t *C = arg;
    dem_implicit *I = C->I;
    dem_system *s = C->s;
    double h = C->h;
    for (size_t b = b0; b < b1; b++) {
        if (!dem_gathered_in_pass(s, b))
            dem_gather_body(s, b);
        if (I->o.drag_per_ms > 0.0) { /* -c M v_{n+1}, kept in fx so that F_n of the next step has it */
            double c = I->o.drag_per_ms;
            if (!dof_fixed(s, b, 0))
                s->fx[b] -= c * s->mass[b] * s->vx[b];
            if (!dof_fixed(s, b, 1))
                s->fy[b] -= c * s->mass[b] * s->vy[b];
            if (!dof_fixed(s, b, 2))
                s->torque[b] -= c * s->inertia[b] * s->omega[b];
        }
        double F[3] = {s->fx[b], s->fy[b], s->torque[b]};
        for (int c = 0; c < 3; c++) {
            size_t e = 3 * b + (size_t)c;
            if (dof_fixed(s, b, c)) {
                I->res[e] = 0.0;
                continue;
            }
            double a1 = acc_new(I, h, I->dq[e], I->v0[c][b], I->a[c][b]);
            I->res[e] = body_mass(s, b, c) * ((1.0 - I->am) * a1 + I->am * I->a[c][b]) - (1.0 - I->af) * F[c] -
                        I->af * I->f0[c][b];
        }
    }
}

/* J's rows of each body: mass, then each bond's stiffness and damping
 * w_n b_n b_n^T + w_s b_t b_t^T split into the body's own block and the
 * block of the other body. Fixed dofs: identity rows and columns. */
static void loop_assemble(void *arg, size_t b0, size_t b1)
{
    ctx_t *C = arg;
    dem_implicit *I = C->I;
    dem_system *s = C->s;
    double h = C->h, cM = (1.0 - I->am) / (I->beta * h * h), cK = 1.0 - I->af;
    double cC = (1.0 - I->af) * I->gamma / (I->beta * h);
    for (size_t b = b0; b < b1; b++) {
        uint32_t lo = I->roff[b], hi = I->roff[b + 1];
        memset(I->blk + 9 * (size_t)lo, 0, 9 * (size_t)(hi - lo) * sizeof(double));
        double *D = I->blk + 9 * (size_t)I->dslot[b];
        for (int c = 0; c < 3; c++)
            D[4 * c] = cM * body_mass(s, b, c) + cC * I->o.drag_per_ms * body_mass(s, b, c);
        for (uint32_t q = s->boff[b]; q < s->boff[b + 1]; q++) {
            uint32_t r = s->bref[q], k = r >> 1;
            if (s->bstate[k] != DEM_BOND_INTACT)
                continue;
            const dem_bond_props *P = &s->props[s->btype[k]];
            uint32_t A = s->pbody[s->bi[k]], B = s->pbody[s->bj[k]];
            dem_bond_geom G;
            dem_bond_geometry(s, k, &G);
            double im = s->inv_mc[A] + s->inv_mc[B], mc = im > 0.0 ? 1.0 / im : 0.0;
            double wn = cK * P->kn + cC * 2.0 * P->beta_n * sqrt(mc * P->kn);
            double ws = cK * P->ks + cC * 2.0 * P->beta_s * sqrt(mc * P->ks);
            /* b vectors: A part (-n, -(rA x n)), B part (n, rB x n); shear with t */
            double rat = G.rax * G.ty - G.ray * G.tx, rbt = G.rbx * G.ty - G.rby * G.tx;
            double nA[3] = {-G.nx, -G.ny, -G.ran}, nB[3] = {G.nx, G.ny, G.rbn};
            double tA[3] = {-G.tx, -G.ty, -rat}, tB[3] = {G.tx, G.ty, rbt};
            const double *sn = (r & 1u) ? nB : nA, *on = (r & 1u) ? nA : nB;
            const double *st = (r & 1u) ? tB : tA, *ot = (r & 1u) ? tA : tB;
            double *O = I->blk + 9 * (size_t)I->refslot[q];
            for (int i = 0; i < 3; i++)
                for (int j = 0; j < 3; j++) {
                    D[3 * i + j] += wn * sn[i] * sn[j] + ws * st[i] * st[j];
                    O[3 * i + j] += wn * sn[i] * on[j] + ws * st[i] * ot[j];
                }
        }
        /* fixed dofs of this row and of the columns' bodies */
        for (uint32_t e = lo; e < hi; e++) {
            double *Bk = I->blk + 9 * (size_t)e;
            uint32_t o = I->bcol[e];
            for (int i = 0; i < 3; i++)
                for (int j = 0; j < 3; j++)
                    if (dof_fixed(s, b, i) || dof_fixed(s, o, j))
                        Bk[3 * i + j] = (e == I->dslot[b] && i == j) ? 1.0 : 0.0;
        }
    }
}

/* y = J x over the full block rows. */
static void loop_matvec(void *arg, size_t b0, size_t b1)
{
    ctx_t *C = arg;
    dem_implicit *I = C->I;
    for (size_t b = b0; b < b1; b++) {
        double y0 = 0.0, y1 = 0.0, y2 = 0.0;
        for (uint32_t e = I->roff[b]; e < I->roff[b + 1]; e++) {
            const double *Bk = I->blk + 9 * (size_t)e, *x = C->x + 3 * (size_t)I->bcol[e];
            y0 += Bk[0] * x[0] + Bk[1] * x[1] + Bk[2] * x[2];
            y1 += Bk[3] * x[0] + Bk[4] * x[1] + Bk[5] * x[2];
            y2 += Bk[6] * x[0] + Bk[7] * x[1] + Bk[8] * x[2];
        }
        C->y[3 * b] = y0;
        C->y[3 * b + 1] = y1;
        C->y[3 * b + 2] = y2;
    }
}

/* Inverse diagonal blocks (block Jacobi). */
static void loop_binv(void *arg, size_t b0, size_t b1)
{
    ctx_t *C = arg;
    dem_implicit *I = C->I;
    for (size_t b = b0; b < b1; b++) {
        const double *m = I->blk + 9 * (size_t)I->dslot[b];
        double *v = I->binv + 9 * b;
        double c00 = m[4] * m[8] - m[5] * m[7], c01 = m[5] * m[6] - m[3] * m[8], c02 = m[3] * m[7] - m[4] * m[6];
        double det = m[0] * c00 + m[1] * c01 + m[2] * c02, id = 1.0 / det;
        v[0] = c00 * id;
        v[1] = (m[2] * m[7] - m[1] * m[8]) * id;
        v[2] = (m[1] * m[5] - m[2] * m[4]) * id;
        v[3] = c01 * id;
        v[4] = (m[0] * m[8] - m[2] * m[6]) * id;
        v[5] = (m[2] * m[3] - m[0] * m[5]) * id;
        v[6] = c02 * id;
        v[7] = (m[1] * m[6] - m[0] * m[7]) * id;
        v[8] = (m[0] * m[4] - m[1] * m[3]) * id;
    }
}

static void loop_precond(void *arg, size_t b0, size_t b1)
{
    ctx_t *C = arg;
    dem_implicit *I = C->I;
    for (size_t b = b0; b < b1; b++) {
        const double *v = I->binv + 9 * b, *x = C->x + 3 * b;
        double *y = C->y + 3 * b;
        y[0] = v[0] * x[0] + v[1] * x[1] + v[2] * x[2];
        y[1] = v[3] * x[0] + v[4] * x[1] + v[5] * x[2];
        y[2] = v[6] * x[0] + v[7] * x[1] + v[8] * x[2];
    }
}

/* Dot products over fixed chunks of bodies (chunk c covers bodies
 * [c n / 64, (c+1) n / 64)), the rotation component weighted by w:
 * w = 1 for plain sums (PCG), lever_um^2 for lengths (Anderson). */
typedef struct {
    dem_implicit *I;
    const double *a, *b;
    size_t n;
    double w;
} dot_ctx;

static void loop_dot(void *arg, size_t c0, size_t c1)
{
    dot_ctx *D = arg;
    for (size_t c = c0; c < c1; c++) {
        size_t lo = c * D->n / DOT_CHUNKS, hi = (c + 1) * D->n / DOT_CHUNKS;
        double sum = 0.0;
        for (size_t b = lo; b < hi; b++)
            sum += D->a[3 * b] * D->b[3 * b] + D->a[3 * b + 1] * D->b[3 * b + 1] + D->w * D->a[3 * b + 2] * D->b[3 * b + 2];
        D->I->dots[c] = sum;
    }
}

static double wdot(dem_implicit *I, const dem_par *par, const double *a, const double *b, double w)
{
    dot_ctx D = {I, a, b, I->nb, w};
    dem_run_tasks(par, DOT_CHUNKS, loop_dot, &D);
    double sum = 0.0;
    for (int c = 0; c < DOT_CHUNKS; c++)
        sum += I->dots[c];
    return sum;
}

static double dot(dem_implicit *I, const dem_par *par, const double *a, const double *b)
{
    return wdot(I, par, a, b, 1.0);
}

/* ---------------------------------------------------------------- */
/* Linear solves                                                      */
/* ---------------------------------------------------------------- */

static void assemble(dem_implicit *I, dem_system *s, double h, const dem_par *par)
{
    double t0 = now_s();
    ctx_t C = {.I = I, .s = s, .h = h};
    run(par, I->nb, loop_assemble, &C);
    I->st.t_assemble_s += now_s() - t0;
}

static int factorize(dem_implicit *I, dem_system *s, double h, long index, const dem_par *par)
{
    assemble(I, s, h, par);
    double t0 = now_s();
    fill_cholmod(I);
    if (!I->L) {
        I->L = cholmod_analyze(I->A, &I->cc);
        I->st.t_analyze_s += now_s() - t0;
        t0 = now_s();
        if (!I->L) {
            say(I->why, sizeof I->why, "CHOLMOD could not order the %zu x %zu matrix (status %d)", I->ndof,
                I->ndof, I->cc.status);
            return CARDEM_ENUMERIC;
        }
    }
    int ok = cholmod_factorize(I->A, I->L, &I->cc);
    I->st.t_factor_s += now_s() - t0;
    if (!ok || I->cc.status != CHOLMOD_OK) {
        say(I->why, sizeof I->why,
            "CHOLMOD factorization failed at step %ld (status %d; the matrix is not positive definite from column "
            "%zu)",
            index, I->cc.status, (size_t)I->L->minor);
        return CARDEM_ENUMERIC;
    }
    if (I->o.solver == DEM_SOLVE_CHOLMOD) {
        int rc = dem_fsolve_update(&I->fs, I->L, par);
        if (rc) {
            say(I->why, sizeof I->why, "out of memory for the single-precision factor (%.3g entries)", I->cc.lnz);
            return rc;
        }
        dem_fsolve_use_simd(I->fs, !I->o.no_simd);
    }
    I->factor_index = index;
    I->factor_h = h;
    I->st.factorizations++;
    I->st.nnz_factor = I->cc.lnz;
    return CARDEM_OK;
}

static void loop_negate_res(void *arg, size_t b0, size_t b1)
{
    dem_implicit *I = arg;
    for (size_t e = 3 * b0; e < 3 * b1; e++)
        I->pr[e] = -I->res[e];
}

/* dlt = -J^-1 res */
static int solve(dem_implicit *I, dem_system *s, double h, long index, const dem_par *par)
{
    double t0 = now_s();
    if (I->o.solver == DEM_SOLVE_CHOLMOD) {
        run(par, I->nb, loop_negate_res, I);
        dem_fsolve_solve(I->fs, I->pr, I->dlt, par);
        I->st.t_solve_s += now_s() - t0;
        return CARDEM_OK;
    }
    if (I->o.solver == DEM_SOLVE_CHOLMOD_DOUBLE) {
        double *bx = I->B->x;
        for (size_t e = 0; e < I->ndof; e++)
            bx[e] = -I->res[e];
        if (!cholmod_solve2(CHOLMOD_A, I->L, I->B, NULL, &I->X, NULL, &I->Y, &I->E, &I->cc)) {
            say(I->why, sizeof I->why, "CHOLMOD solve failed at step %ld (status %d)", index, I->cc.status);
            return CARDEM_ENUMERIC;
        }
        memcpy(I->dlt, I->X->x, I->ndof * sizeof(double));
        I->st.t_solve_s += now_s() - t0;
        return CARDEM_OK;
    }
    /* PCG on J with block Jacobi, from zero */
    size_t n = I->ndof;
    ctx_t C = {.I = I, .s = s, .h = h};
    for (size_t e = 0; e < n; e++) {
        I->pr[e] = -I->res[e];
        I->dlt[e] = 0.0;
    }
    double bnorm = sqrt(dot(I, par, I->pr, I->pr));
    if (!(bnorm > 0.0)) {
        I->st.t_solve_s += now_s() - t0;
        return CARDEM_OK;
    }
    C.x = I->pr;
    C.y = I->pz;
    run(par, I->nb, loop_precond, &C);
    memcpy(I->pp, I->pz, n * sizeof(double));
    double rz = dot(I, par, I->pr, I->pz), rnorm = bnorm;
    int it = 0;
    while (rnorm > I->o.pcg_rtol * bnorm) {
        if (it >= I->o.pcg_max_iter) {
            say(I->why, sizeof I->why,
                "PCG did not reach the relative residual %g in %d iterations at step %ld (reached %.3g)",
                I->o.pcg_rtol, it, index, rnorm / bnorm);
            I->st.pcg_total += it;
            I->st.t_solve_s += now_s() - t0;
            return CARDEM_ENUMERIC;
        }
        C.x = I->pp;
        C.y = I->pq;
        run(par, I->nb, loop_matvec, &C);
        double pq = dot(I, par, I->pp, I->pq), alpha = rz / pq;
        for (size_t e = 0; e < n; e++) {
            I->dlt[e] += alpha * I->pp[e];
            I->pr[e] -= alpha * I->pq[e];
        }
        C.x = I->pr;
        C.y = I->pz;
        run(par, I->nb, loop_precond, &C);
        double rz1 = dot(I, par, I->pr, I->pz), bet = rz1 / rz;
        rz = rz1;
        for (size_t e = 0; e < n; e++)
            I->pp[e] = I->pz[e] + bet * I->pp[e];
        rnorm = sqrt(dot(I, par, I->pr, I->pr));
        it++;
    }
    I->st.pcg_total += it;
    I->st.t_solve_s += now_s() - t0;
    return CARDEM_OK;
}

/* ---------------------------------------------------------------- */
/* The step                                                           */
/* ---------------------------------------------------------------- */

/* Place the iterate, bond forces, residual. */
static void evaluate(dem_implicit *I, dem_system *s, double h, const dem_par *par)
{
    double t0 = now_s();
    ctx_t C = {.I = I, .s = s, .h = h};
    run(par, I->nb, loop_place, &C);
    run(par, I->nb, loop_bonds, &C);
    run(par, I->nb, loop_residual, &C);
    I->st.t_residual_s += now_s() - t0;
}

/* Strengths at the converged state: a spring tension above the tensile
 * strength or a shear spring force above the shear strength breaks the
 * bond (as in the explicit kernel). */
static void loop_break(void *arg, size_t k0, size_t k1)
{
    ctx_t *C = arg;
    dem_system *s = C->s;
    for (size_t k = k0; k < k1; k++) {
        if (s->bstate[k] != DEM_BOND_INTACT)
            continue;
        const dem_bond_props *P = &s->props[s->btype[k]];
        dem_bond_geom G;
        dem_bond_geometry(s, k, &G);
        double fn = -P->kn * (G.g - s->g0[k]), fs = -P->ks * s->us[k];
        if (-fn > P->tensile_strength || fabs(fs) > P->shear_strength) {
            s->bstate[k] = DEM_BOND_BROKEN;
            atomic_fetch_add_explicit(&C->broke, 1, memory_order_relaxed);
        }
    }
}

/* Largest |v| over the unknowns, the rotation component times wtheta (a
 * correction: lever_um, in um; a residual: 1 / lever_um, in pN); with
 * add, also x += v. Over DOT_CHUNKS fixed chunks of bodies, in parallel
 * (a maximum: the same bits for any split). */
typedef struct {
    dem_implicit *I;
    const double *v;
    double *add, w;
} max_ctx;

static void loop_max(void *arg, size_t c0, size_t c1)
{
    max_ctx *M = arg;
    size_t nb = M->I->nb;
    const double *v = M->v;
    for (size_t c = c0; c < c1; c++) {
        size_t lo = c * nb / DOT_CHUNKS, hi = (c + 1) * nb / DOT_CHUNKS;
        double m = 0.0;
        for (size_t b = lo; b < hi; b++)
            m = fmax(m, fmax(fabs(v[3 * b]), fmax(fabs(v[3 * b + 1]), fabs(v[3 * b + 2]) * M->w)));
        if (M->add)
            for (size_t e = 3 * lo; e < 3 * hi; e++)
                M->add[e] += v[e];
        M->I->dots[c] = m;
    }
}

static double maxnorm_add(dem_implicit *I, const dem_par *par, const double *v, double wtheta, double *add)
{
    max_ctx M = {I, v, add, wtheta};
    dem_run_tasks(par, DOT_CHUNKS, loop_max, &M);
    double m = 0.0;
    for (int c = 0; c < DOT_CHUNKS; c++)
        m = fmax(m, I->dots[c]);
    return m;
}

static double maxnorm(dem_implicit *I, const dem_par *par, const double *v, double wtheta)
{
    return maxnorm_add(I, par, v, wtheta, NULL);
}

/* Anderson acceleration (Walker & Ni 2011, SIAM J Numer Anal 49:1715,
 * "Anderson acceleration for fixed-point iterations", type II with depth
 * m) of the fixed-point map x -> x + f(x), f = -J^-1 R the quasi-Newton
 * correction: with the last m differences dX, dF of iterates and
 * corrections, gamma = argmin |f - dF gamma| (weighted norm, normal
 * equations) and x+ = x + f - (dX + dF) gamma. On entry I->dq = x and
 * I->dlt = f; on return I->dlt is the step to take. */
typedef struct {
    dem_implicit *I;
    double *dx, *df; /* the history slot to fill (NULL: none) */
    double g[16];
    int k;
} and_ctx;

/* the newest differences into the history, the iterate and correction kept */
static void loop_and_history(void *arg, size_t b0, size_t b1)
{
    and_ctx *A = arg;
    dem_implicit *I = A->I;
    for (size_t e = 3 * b0; e < 3 * b1; e++) {
        if (A->dx) {
            A->dx[e] = I->dq[e] - I->axp[e];
            A->df[e] = I->dlt[e] - I->afp[e];
        }
        I->axp[e] = I->dq[e];
        I->afp[e] = I->dlt[e];
    }
}

/* dlt -= sum_i g_i (dX_i + dF_i), in the order of i */
static void loop_and_update(void *arg, size_t b0, size_t b1)
{
    and_ctx *A = arg;
    dem_implicit *I = A->I;
    size_t n = I->ndof;
    for (size_t e = 3 * b0; e < 3 * b1; e++) {
        double d = I->dlt[e];
        for (int i = 0; i < A->k; i++)
            d -= A->g[i] * (I->aDX[(size_t)i * n + e] + I->aDF[(size_t)i * n + e]);
        I->dlt[e] = d;
    }
}

static void anderson(dem_implicit *I, const dem_par *par, int it)
{
    int m = I->o.anderson_m;
    size_t n = I->ndof;
    if (m <= 0)
        return;
    and_ctx A = {I, NULL, NULL, {0}, 0};
    if (it == 0) {
        I->a_n = I->a_head = 0;
    } else {
        A.dx = I->aDX + (size_t)I->a_head * n;
        A.df = I->aDF + (size_t)I->a_head * n;
        I->a_head = (I->a_head + 1) % m;
        if (I->a_n < m)
            I->a_n++;
    }
    run(par, I->nb, loop_and_history, &A);
    int k = I->a_n;
    if (k == 0)
        return;
    double G[16 * 16], b[16], g[16];
    for (int i = 0; i < k; i++) {
        const double *fi = I->aDF + (size_t)i * n;
        b[i] = wdot(I, par, fi, I->dlt, I->o.lever_um * I->o.lever_um);
        for (int j = 0; j <= i; j++)
            G[i * k + j] = G[j * k + i] = wdot(I, par, fi, I->aDF + (size_t)j * n, I->o.lever_um * I->o.lever_um);
    }
    /* Cholesky of G (regularized by 1e-12 of its largest diagonal) */
    double dmax = 0.0;
    for (int i = 0; i < k; i++)
        dmax = fmax(dmax, G[i * k + i]);
    if (!(dmax > 0.0))
        return;
    for (int i = 0; i < k; i++)
        G[i * k + i] += 1e-12 * dmax;
    for (int j = 0; j < k; j++) {
        double d = G[j * k + j];
        for (int p = 0; p < j; p++)
            d -= G[j * k + p] * G[j * k + p];
        if (!(d > 0.0)) {
            I->a_n = 0; /* degenerate history: start it again, take the plain correction */
            return;
        }
        G[j * k + j] = sqrt(d);
        for (int i = j + 1; i < k; i++) {
            double v = G[i * k + j];
            for (int p = 0; p < j; p++)
                v -= G[i * k + p] * G[j * k + p];
            G[i * k + j] = v / G[j * k + j];
        }
    }
    for (int i = 0; i < k; i++) {
        double v = b[i];
        for (int p = 0; p < i; p++)
            v -= G[i * k + p] * g[p];
        g[i] = v / G[i * k + i];
    }
    for (int i = k - 1; i >= 0; i--) {
        double v = g[i];
        for (int p = i + 1; p < k; p++)
            v -= G[p * k + i] * g[p];
        g[i] = v / G[i * k + i];
    }
    A.k = k;
    memcpy(A.g, g, (size_t)k * sizeof *g);
    run(par, I->nb, loop_and_update, &A);
}

/* Newton iterations from the predictor; CARDEM_OK when converged. */
static int newton(dem_implicit *I, dem_system *s, double h, long index, const dem_par *par, int *iters)
{
    ctx_t C = {.I = I, .s = s, .h = h};
    run(par, I->nb, loop_predict, &C);
    for (int it = 0;; it++) {
        evaluate(I, s, h, par);
        if (I->o.solver == DEM_SOLVE_PCG && it == 0) { /* the matrix of the predictor, for the step */
            assemble(I, s, h, par);
            run(par, I->nb, loop_binv, &C);
        }
        I->st.residual_pN = maxnorm(I, par, I->res, 1.0 / I->o.lever_um);
        if (it > 0 && I->st.correction_um <= I->o.tol_um) {
            *iters = it;
            return CARDEM_OK;
        }
        if (!isfinite(I->st.residual_pN)) {
            say(I->why, sizeof I->why, "step %ld: the residual is not finite after %d Newton corrections", index,
                it);
            *iters = it;
            return CARDEM_ENUMERIC;
        }
        if (it >= I->o.max_iter) {
            say(I->why, sizeof I->why,
                "step %ld: Newton did not converge in %d corrections (last correction %.3g um > tol_um %g, largest "
                "residual %.3g pN)",
                index, it, I->st.correction_um, I->o.tol_um, I->st.residual_pN);
            *iters = it;
            return CARDEM_ENUMERIC;
        }
        int rc = solve(I, s, h, index, par);
        if (rc) {
            *iters = it;
            return rc;
        }
        anderson(I, par, it);
        I->st.correction_um = maxnorm_add(I, par, I->dlt, I->o.lever_um, I->dq); /* and dq += dlt */
    }
}

long dem_implicit_step(dem_implicit *I, dem_system *s, double h, long index, const dem_par *par)
{
    if (!(h > 0.0) || s->n_bodies != I->nb || s->n_bonds != I->nbonds) {
        say(I->why, sizeof I->why, "bad step %g ms or a system changed since the integrator was made", h);
        return CARDEM_EINVAL;
    }
    if (!I->acc_valid)
        dem_implicit_reset(I, s);
    ctx_t C = {.I = I, .s = s, .h = h};
    run(par, I->nb, loop_save, &C);
    run(par, I->nbonds, loop_save_bonds, &C);
    if (I->o.solver != DEM_SOLVE_PCG &&
        (I->factor_index < 0 || index % I->o.refactor_every == 0 || I->factor_h != h)) {
        int rc = factorize(I, s, h, index, par);
        if (rc)
            return rc;
    }
    long broke_total = 0;
    for (int attempt = 0;; attempt++) {
        int iters = 0, rc = newton(I, s, h, index, par, &iters);
        if (rc == CARDEM_ENUMERIC && I->o.solver != DEM_SOLVE_PCG && I->factor_index != index) {
            /* a stale factor: once more with the matrix of the start of the step */
            run(par, I->nb, loop_restore, &C);
            rc = factorize(I, s, h, index, par);
            if (!rc)
                rc = newton(I, s, h, index, par, &iters);
        }
        I->st.newton_total += iters;
        I->st.newton_last = iters;
        if (iters > I->st.newton_max)
            I->st.newton_max = iters;
        if (rc) {
            run(par, I->nb, loop_restore, &C);
            memcpy(s->us, I->us0, I->nbonds * sizeof(double));
            return rc; /* CARDEM_* statuses are negative */
        }
        if (!I->breakable)
            break;
        atomic_init(&C.broke, 0);
        run(par, I->nbonds, loop_break, &C);
        size_t broke = atomic_load(&C.broke);
        if (!broke)
            break;
        broke_total += (long)broke;
        s->n_broken += broke;
        I->st.rebreaks++;
        if (attempt > 100) {
            say(I->why, sizeof I->why, "step %ld: bonds kept breaking after 100 solves", index);
            return CARDEM_ENUMERIC;
        }
    }
    /* accept: a_{n+1} */
    for (size_t b = 0; b < I->nb; b++)
        for (int c = 0; c < 3; c++)
            I->a[c][b] = dof_fixed(s, b, c) ? 0.0 : acc_new(I, h, I->dq[3 * b + (size_t)c], I->v0[c][b], I->a[c][b]);
    I->st.steps++;
    s->time += h;
    s->steps++;
    return broke_total;
}

/* CHOLMOD's factor spends its time in the BLAS (dgemm, dsyrk, dtrsm) of
 * whatever library Debian's alternatives give libblas.so.3: the file it
 * resolves to, and OpenBLAS's own description when it is OpenBLAS. */
const char *dem_implicit_blas(char *buf, size_t n)
{
    snprintf(buf, n, "unknown (libblas.so.3 not loaded)");
    void *h = dlopen("libblas.so.3", RTLD_LAZY | RTLD_NOLOAD);
    if (!h)
        return buf;
    void *f = dlsym(h, "dgemm_");
    Dl_info info;
    char path[PATH_MAX];
    if (f && dladdr(f, &info) && info.dli_fname) {
        const char *p = realpath(info.dli_fname, path) ? path : info.dli_fname;
        char *(*config)(void) = (char *(*)(void))dlsym(h, "openblas_get_config");
        int (*threads)(void) = (int (*)(void))dlsym(h, "openblas_get_num_threads");
        if (config && threads)
            snprintf(buf, n, "%s (%s, %d threads)", p, config(), threads());
        else
            snprintf(buf, n, "%s", p);
    }
    dlclose(h);
    return buf;
}
