/* dem_kernel.c — the 2-D bonded-particle DEM kernel (see dem_kernel.h). */
#define _DEFAULT_SOURCE /* M_PI */
#include "dem_kernel.h"

#include <math.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>

/* ---------------------------------------------------------------- */
/* Geometry                                                           */
/* ---------------------------------------------------------------- */

double dem_lens_area(double r, double s)
{
    if (s >= 2.0 * r)
        return 0.0;
    if (s <= 0.0)
        return M_PI * r * r;
    return 2.0 * r * r * acos(s / (2.0 * r)) - 0.5 * s * sqrt(4.0 * r * r - s * s);
}

double dem_union_area_line(unsigned n, double r, double s)
{
    if (n == 0)
        return 0.0;
    return (double)n * M_PI * r * r - (double)(n - 1) * dem_lens_area(r, s);
}

static double clamp1(double v)
{
    return v > 1.0 ? 1.0 : (v < -1.0 ? -1.0 : v);
}

/* Antiderivatives over the slice u = y - y_c of a disc of radius r, whose
 * half-width is h(u) = sqrt(r^2 - u^2):
 *   FA: int 2h du           (area)
 *   F1: int 2h u du         (first moment in u)
 *   F2: int 2h u^2 du       (second moment in u)
 *   FX: int (2/3) h^3 du    (second moment in x: int_{-h}^{h} x^2 dx) */
static void slice_antiderivatives(double r, double u, double F[4])
{
    double q = r * r - u * u, h = q > 0.0 ? sqrt(q) : 0.0, as = asin(clamp1(u / r)), r4 = r * r * r * r;
    F[0] = u * h + r * r * as;
    F[1] = -(2.0 / 3.0) * q * h;
    F[2] = 0.25 * u * (2.0 * u * u - r * r) * h + 0.25 * r4 * as;
    F[3] = (u / 12.0) * (5.0 * r * r - 2.0 * u * u) * h + 0.25 * r4 * as;
}

void dem_union_line_moments(unsigned n, const double *u, double r, double *area, double *centroid, double *polar)
{
    double A = 0.0, M1 = 0.0, Jy = 0.0, Jx = 0.0;
    for (unsigned k = 0; k < n; k++) {
        double lo = k == 0 ? -INFINITY : 0.5 * (u[k - 1] + u[k]);
        double hi = k + 1 == n ? INFINITY : 0.5 * (u[k] + u[k + 1]);
        double a = fmax(lo - u[k], -r), b = fmin(hi - u[k], r);
        if (!(a < b))
            continue;
        double Fa[4], Fb[4];
        slice_antiderivatives(r, a, Fa);
        slice_antiderivatives(r, b, Fb);
        double sA = Fb[0] - Fa[0], s1 = Fb[1] - Fa[1], s2 = Fb[2] - Fa[2], sx = Fb[3] - Fa[3], yc = u[k];
        A += sA;
        M1 += s1 + yc * sA;
        Jy += s2 + 2.0 * yc * s1 + yc * yc * sA;
        Jx += sx;
    }
    double c = A > 0.0 ? M1 / A : 0.0;
    if (area)
        *area = A;
    if (centroid)
        *centroid = c;
    if (polar)
        *polar = Jx + Jy - A * c * c;
}

/* Union area of n discs spanning L, and its derivative in r. */
static double span_area(unsigned n, double L, double r, double *dA)
{
    double s = (L - 2.0 * r) / (double)(n - 1);
    double A = dem_union_area_line(n, r, s);
    if (dA) {
        /* d lens/dr = 4 r acos(s/2r), d lens/ds = -sqrt(4r^2 - s^2), ds/dr = -2/(n-1). */
        double dl = 0.0;
        if (s < 2.0 * r && s > 0.0)
            dl = 4.0 * r * acos(s / (2.0 * r)) + 2.0 * sqrt(4.0 * r * r - s * s) / (double)(n - 1);
        *dA = 2.0 * (double)n * M_PI * r - (double)(n - 1) * dl;
    }
    return A;
}

int dem_radius_for_area(unsigned n, double L, double area, double *r_out)
{
    return dem_radius_for_area_from(n, L, area, 0.25 * L, r_out, NULL);
}

int dem_radius_for_area_from(unsigned n, double L, double area, double r0, double *r_out, int *iters)
{
    if (n < 2 || !(L > 0.0) || !(area > 0.0) || !(area < 0.25 * M_PI * L * L))
        return CARDEM_EINVAL;
    /* A(r) rises from 0 (r -> 0) to pi L^2/4 (r = L/2): bracket and
     * Newton from r0 (the bracket's middle when r0 is outside it), falling
     * back to bisection whenever a step leaves the bracket. */
    double lo = 0.0, hi = 0.5 * L, r = r0 > lo && r0 < hi ? r0 : 0.5 * (lo + hi);
    int it = 0;
    for (; it < 200; it++) {
        double dA, f = span_area(n, L, r, &dA) - area;
        if (f > 0.0)
            hi = r;
        else
            lo = r;
        double next = dA > 0.0 ? r - f / dA : 0.5 * (lo + hi);
        if (!(next > lo && next < hi))
            next = 0.5 * (lo + hi);
        if (fabs(next - r) <= 1e-15 * L || hi - lo <= 1e-15 * L) {
            r = next;
            break;
        }
        r = next;
    }
    if (iters)
        *iters = it + 1;
    if ((L - 2.0 * r) / (double)(n - 1) > 2.0 * r)
        return CARDEM_EINVAL; /* the discs would fall apart */
    *r_out = r;
    return CARDEM_OK;
}

/* ---------------------------------------------------------------- */
/* Building                                                           */
/* ---------------------------------------------------------------- */

dem_system *dem_create(void)
{
    dem_system *s = calloc(1, sizeof *s);
    if (s) {
        s->pstart = calloc(1, sizeof *s->pstart);
        if (!s->pstart) {
            free(s);
            return NULL;
        }
    }
    return s;
}

void dem_free(dem_system *s)
{
    if (!s)
        return;
    double **d[] = {&s->x,      &s->y,      &s->theta,  &s->vx,     &s->vy,         &s->omega,  &s->fx,
                    &s->fy,     &s->torque, &s->ext_fx, &s->ext_fy, &s->ext_torque, &s->mass,   &s->inertia,
                    &s->inv_mx, &s->inv_my, &s->inv_I,  &s->inv_mc, &s->lx,         &s->ly,     &s->px,
                    &s->py,     &s->radius, &s->g0,     &s->us,     &s->bfn,        &s->bfs,    &s->bfx,
                    &s->bfy,    &s->bta,    &s->btb};
    for (size_t k = 0; k < sizeof d / sizeof d[0]; k++)
        free(*d[k]);
    free(s->fixed);
    free(s->pstart);
    free(s->pbody);
    free(s->bi);
    free(s->bj);
    free(s->btype);
    free(s->bstate);
    free(s->breported);
    free(s->props);
    free(s->boff);
    free(s->bref);
    free(s->own_off);
    free(s->own_k);
    free(s->oth_off);
    free(s->oth_k);
    free(s->rec);
    free(s->ofx);
    free(s->ofy);
    free(s->otq);
    free(s->minown);
    free(s->gdone);
    free(s);
}

static int grow(void **p, size_t elem, size_t cap)
{
    void *q = realloc(*p, elem * cap);
    if (!q)
        return -1;
    *p = q;
    return 0;
}

#define GROW(ptr, cap) grow((void **)&(ptr), sizeof *(ptr), (cap))

/* Capacity for `need` entries, doubling from `cap` (at least 64). */
static size_t next_cap(size_t cap, size_t need)
{
    cap = cap ? 2 * cap : 64;
    while (cap < need)
        cap *= 2;
    return cap;
}

static int reserve_bodies(dem_system *s, size_t need)
{
    if (need <= s->cap_bodies)
        return 0;
    size_t cap = next_cap(s->cap_bodies, need);
    if (GROW(s->x, cap) || GROW(s->y, cap) || GROW(s->theta, cap) || GROW(s->vx, cap) || GROW(s->vy, cap) ||
        GROW(s->omega, cap) || GROW(s->fx, cap) || GROW(s->fy, cap) || GROW(s->torque, cap) ||
        GROW(s->ext_fx, cap) || GROW(s->ext_fy, cap) || GROW(s->ext_torque, cap) || GROW(s->mass, cap) ||
        GROW(s->inertia, cap) || GROW(s->inv_mx, cap) || GROW(s->inv_my, cap) || GROW(s->inv_I, cap) ||
        GROW(s->inv_mc, cap) || GROW(s->fixed, cap))
        return -1;
    uint32_t *ps = realloc(s->pstart, (cap + 1) * sizeof *ps);
    if (!ps)
        return -1;
    s->pstart = ps;
    s->cap_bodies = cap;
    return 0;
}

static int reserve_particles(dem_system *s, size_t need)
{
    if (need <= s->cap_particles)
        return 0;
    size_t cap = next_cap(s->cap_particles, need);
    if (GROW(s->lx, cap) || GROW(s->ly, cap) || GROW(s->px, cap) || GROW(s->py, cap) || GROW(s->radius, cap) ||
        GROW(s->pbody, cap))
        return -1;
    s->cap_particles = cap;
    return 0;
}

static int reserve_bonds(dem_system *s, size_t need)
{
    if (need <= s->cap_bonds)
        return 0;
    size_t cap = next_cap(s->cap_bonds, need);
    if (GROW(s->bi, cap) || GROW(s->bj, cap) || GROW(s->btype, cap) || GROW(s->bstate, cap) ||
        GROW(s->breported, cap) || GROW(s->g0, cap) || GROW(s->us, cap) || GROW(s->bfn, cap) || GROW(s->bfs, cap) ||
        GROW(s->bfx, cap) || GROW(s->bfy, cap) || GROW(s->bta, cap) || GROW(s->btb, cap))
        return -1;
    s->cap_bonds = cap;
    return 0;
}

int dem_add_props(dem_system *s, const dem_bond_props *p)
{
    if (!(p->kn >= 0.0) || !(p->ks >= 0.0) || !(p->beta_n >= 0.0) || !(p->beta_s >= 0.0) || !isfinite(p->kn) ||
        !isfinite(p->ks) || !isfinite(p->beta_n) || !isfinite(p->beta_s) || isnan(p->tensile_strength) ||
        isnan(p->shear_strength) || s->n_props >= UINT16_MAX)
        return -1;
    if (s->n_props == s->cap_props) {
        size_t cap = s->cap_props ? 2 * s->cap_props : 4;
        if (GROW(s->props, cap))
            return -1;
        s->cap_props = cap;
    }
    dem_bond_props q = *p;
    if (!(q.tensile_strength > 0.0))
        q.tensile_strength = INFINITY;
    if (!(q.shear_strength > 0.0))
        q.shear_strength = INFINITY;
    s->props[s->n_props] = q;
    return (int)s->n_props++;
}

/* cos and sin of n <= 8 angles (cos_sin8 below): libmvec's 8-lane
 * functions where the CPU has AVX-512 (within 4 ulp, lane by lane: a body
 * gets the same bits alone or in any group), libm's elsewhere. */
static void cos_sin(const double *theta, size_t n, double *c, double *sn);

static void place_with(dem_system *s, size_t b, double c, double sn)
{
    uint32_t p0 = s->pstart[b], p1 = s->pstart[b + 1];
    if (p1 == p0 + 1 && s->lx[p0] == 0.0 && s->ly[p0] == 0.0) { /* x + c 0 - sn 0, the same bits */
        s->px[p0] = s->x[b];
        s->py[p0] = s->y[b];
        return;
    }
    for (uint32_t p = p0; p < p1; p++) {
        s->px[p] = s->x[b] + c * s->lx[p] - sn * s->ly[p];
        s->py[p] = s->y[b] + sn * s->lx[p] + c * s->ly[p];
    }
}

void dem_place_body(dem_system *s, size_t b)
{
    double c, sn;
    cos_sin(s->theta + b, 1, &c, &sn);
    place_with(s, b, c, sn);
}

void dem_place_bodies(dem_system *s, size_t b0, size_t b1)
{
    for (size_t b = b0; b < b1; b += 8) {
        size_t n = b1 - b < 8 ? b1 - b : 8;
        double c[8], sn[8];
        cos_sin(s->theta + b, n, c, sn);
        for (size_t l = 0; l < n; l++)
            place_with(s, b + l, c[l], sn[l]);
    }
}

static void set_inverses(dem_system *s, size_t b)
{
    unsigned f = s->fixed[b];
    double im = s->mass[b] > 0.0 ? 1.0 / s->mass[b] : 0.0;
    s->inv_mx[b] = (f & DEM_FIX_X) ? 0.0 : im;
    s->inv_my[b] = (f & DEM_FIX_Y) ? 0.0 : im;
    s->inv_I[b] = (f & DEM_FIX_ROT) || !(s->inertia[b] > 0.0) ? 0.0 : 1.0 / s->inertia[b];
    s->inv_mc[b] = ((f & DEM_FIX_X) && (f & DEM_FIX_Y)) ? 0.0 : im;
}

long dem_add_body(dem_system *s, double x, double y, double mass, double inertia, unsigned n, const double *lxy,
                  const double *radii)
{
    if (s->finalized || n == 0 || !(mass > 0.0) || !(inertia >= 0.0) || !isfinite(x) || !isfinite(y) ||
        s->n_particles + n > UINT32_MAX)
        return -1;
    for (unsigned k = 0; k < n; k++)
        if (!(radii[k] > 0.0) || !isfinite(lxy[2 * k]) || !isfinite(lxy[2 * k + 1]))
            return -1;
    size_t b = s->n_bodies, p0 = s->n_particles;
    if (reserve_bodies(s, b + 1) || reserve_particles(s, p0 + n))
        return -1;
    s->x[b] = x;
    s->y[b] = y;
    s->theta[b] = s->vx[b] = s->vy[b] = s->omega[b] = 0.0;
    s->fx[b] = s->fy[b] = s->torque[b] = 0.0;
    s->ext_fx[b] = s->ext_fy[b] = s->ext_torque[b] = 0.0;
    s->mass[b] = mass;
    s->inertia[b] = inertia;
    s->fixed[b] = 0;
    set_inverses(s, b);
    for (unsigned k = 0; k < n; k++) {
        s->lx[p0 + k] = lxy[2 * k];
        s->ly[p0 + k] = lxy[2 * k + 1];
        s->radius[p0 + k] = radii[k];
        s->pbody[p0 + k] = (uint32_t)b;
    }
    s->n_particles = p0 + n;
    s->pstart[b] = (uint32_t)p0;
    s->pstart[b + 1] = (uint32_t)(p0 + n);
    s->n_bodies = b + 1;
    dem_place_body(s, b);
    return (long)b;
}

long dem_add_disc(dem_system *s, double x, double y, double radius, double rho)
{
    double m = rho * M_PI * radius * radius, l[2] = {0.0, 0.0};
    return dem_add_body(s, x, y, m, 0.5 * m * radius * radius, 1, l, &radius);
}

long dem_add_line_clump(dem_system *s, double x0, double y0, double x1, double y1, unsigned n, double radius,
                        double rho)
{
    if (n == 0 || n > 4096 || !(radius > 0.0))
        return -1;
    double len = hypot(x1 - x0, y1 - y0);
    if (n > 1 && !(len > 0.0))
        return -1;
    double ex = n > 1 ? (x1 - x0) / len : 1.0, ey = n > 1 ? (y1 - y0) / len : 0.0;
    double u[4096], lxy[2 * 4096], radii[4096];
    for (unsigned k = 0; k < n; k++) {
        u[k] = n > 1 ? len * ((double)k / (double)(n - 1) - 0.5) : 0.0;
        lxy[2 * k] = u[k] * ex;
        lxy[2 * k + 1] = u[k] * ey;
        radii[k] = radius;
    }
    double A, c, J;
    dem_union_line_moments(n, u, radius, &A, &c, &J);
    return dem_add_body(s, 0.5 * (x0 + x1), 0.5 * (y0 + y1), rho * A, rho * J, n, lxy, radii);
}

void dem_fix(dem_system *s, size_t body, unsigned flags)
{
    s->fixed[body] |= (uint8_t)(flags & DEM_FIX_ALL);
    set_inverses(s, body);
}

static double surface_gap(const dem_system *s, size_t i, size_t j)
{
    /* the same expression as the bond loop, so a rest gap taken here gives
     * exactly zero force there */
    double dx = s->px[j] - s->px[i], dy = s->py[j] - s->py[i];
    return sqrt(dx * dx + dy * dy) - s->radius[i] - s->radius[j];
}

long dem_add_bond(dem_system *s, size_t i, size_t j, unsigned type)
{
    if (s->finalized || i >= s->n_particles || j >= s->n_particles || s->pbody[i] == s->pbody[j] ||
        type >= s->n_props || s->n_bonds >= UINT32_MAX / 2)
        return -1;
    size_t b = s->n_bonds;
    if (reserve_bonds(s, b + 1))
        return -1;
    s->bi[b] = (uint32_t)i;
    s->bj[b] = (uint32_t)j;
    s->btype[b] = (uint16_t)type;
    s->bstate[b] = DEM_BOND_INTACT;
    s->breported[b] = 0;
    s->g0[b] = surface_gap(s, i, j);
    s->us[b] = 0.0; /* bfn..btb stay untouched (not resident) unless s->records */
    s->n_bonds = b + 1;
    return (long)b;
}

int dem_from_tissue(const cardem_tissue *t, double rho, const dem_bond_props *props, dem_rest_rule rest,
                    dem_system **out)
{
    *out = NULL;
    unsigned np = t->particles_per_cell;
    if (np == 0 || t->n_cells == 0 || !(t->particle_radius_um > 0.0) || !(rho > 0.0))
        return CARDEM_EINVAL;
    dem_system *s = dem_create();
    if (!s)
        return CARDEM_ENOMEM;
    if (dem_add_props(s, props) != 0) {
        dem_free(s);
        return CARDEM_EINVAL;
    }
    double half = 0.5 * (double)(np - 1) * t->particle_spacing_um;
    if (reserve_bodies(s, t->n_cells) || reserve_particles(s, t->n_cells * np) || reserve_bonds(s, t->n_bonds)) {
        dem_free(s);
        return CARDEM_ENOMEM;
    }
    for (size_t c = 0; c < t->n_cells; c++) {
        long b = dem_add_line_clump(s, t->x_um[c], t->y_um[c] - half, t->x_um[c], t->y_um[c] + half, np,
                                    t->particle_radius_um, rho);
        if (b != (long)c) {
            dem_free(s);
            return CARDEM_EINVAL;
        }
    }
    for (size_t k = 0; k < t->n_bonds; k++) {
        size_t i = (size_t)t->bond_cell[2 * k] * np + t->bond_particle[2 * k];
        size_t j = (size_t)t->bond_cell[2 * k + 1] * np + t->bond_particle[2 * k + 1];
        if (dem_add_bond(s, i, j, 0) != (long)k) {
            dem_free(s);
            return CARDEM_EINVAL;
        }
        if (rest == DEM_REST_TOUCHING)
            s->g0[k] = 0.0;
    }
    *out = s;
    return CARDEM_OK;
}

/* ---------------------------------------------------------------- */
/* The three loops of a step                                          */
/* ---------------------------------------------------------------- */

typedef struct {
    dem_system *s;
    double h;           /* step of this loop (0: evaluate only) */
    atomic_size_t broke; /* bonds broken in this bond loop */
} loop_ctx;

/* First half kick and drift; particle positions follow their body. */
static void loop_kick_drift(void *arg, size_t b0, size_t b1)
{
    loop_ctx *L = arg;
    dem_system *s = L->s;
    double h = L->h, hh = 0.5 * h;
    for (size_t c0 = b0; c0 < b1; c0 += 64) { /* 64 bodies, then their particles while in cache */
        size_t c1 = c0 + 64 < b1 ? c0 + 64 : b1;
        for (size_t b = c0; b < c1; b++) {
            s->vx[b] += hh * s->fx[b] * s->inv_mx[b];
            s->vy[b] += hh * s->fy[b] * s->inv_my[b];
            s->omega[b] += hh * s->torque[b] * s->inv_I[b];
            s->x[b] += h * s->vx[b];
            s->y[b] += h * s->vy[b];
            s->theta[b] += h * s->omega[b];
        }
        dem_place_bodies(s, c0, c1);
    }
}

/* The bond pass (dem_bond_pass): body A computes the bonds it owns, in
 * increasing order, in blocks: first each bond of the block alone (its
 * force on j and torque on B into rec, its torque on A into a buffer),
 * then each body's sum over its bonds of the block in bond order. The
 * expressions are dem_bond_geometry's and the dashpot's c = 2 beta
 * sqrt(m_c k) as written there, so each bond's force has the same bits
 * however the bodies are split, and the sums the same order. The dashpot
 * coefficients are kept from the previous bond while its type and
 * 1/m_A + 1/m_B are the same (a tissue of equal cells: one sqrt pair per
 * pass, not two per bond); the same expression gives the same bits.
 * `implicit` is a constant at each call site, so each scheme gets its own
 * loop. With one bond type, bonds sorted by owner and no records, 8 bonds
 * at a time in AVX-512 vectors where the CPU has it (pass_block_avx512):
 * the same operations in the same order lane by lane (no FMA: ISO C's
 * -ffp-contract=off and plain mul/add intrinsics), so the same bits. */
enum { PASS_BLOCK = 256 };

typedef struct {
    dem_system *s;
    const dem_pass_opts *o;
    double *ta, *fjx, *fjy; /* [PASS_BLOCK] torque on the owner, force on j of each bond of the block */
    /* records: bond k at rb + 3 (k & rmask); fused: a ring of this thread,
     * and bonds whose j's body is gathered after the pass (defer) also in rec */
    double *rb;
    size_t rmask;
    int fused;
    uint32_t b0, b1; /* the pass's bodies (fused: j's body gathered in the pass when in [b0, b1) and
                        every owner of its incoming bonds >= b0) */
    int ctype;  /* dashpot coefficients of the last bond computed: type, 1/m_A + 1/m_B */
    double cim, ccn, ccs;
    size_t broke;
} pass_env;

/* Bond k (owned by body A): rec[3k..3k+2] and *ta; returns 1 if it broke. */
static inline __attribute__((always_inline)) int bond_one(pass_env *E, size_t k, size_t slot, int implicit)
{
    double *ta = E->ta + slot;
    E->fjx[slot] = E->fjy[slot] = 0.0;
    dem_system *s = E->s;
    double *R = E->rb + 3 * (k & E->rmask);
    if (E->fused) {
        uint32_t Bj = s->pbody[s->bj[k]];
        if (Bj >= E->b1 || s->minown[Bj] < E->b0)
            R = s->rec + 3 * k; /* gathered after the pass: the ring slot is never read */
    }
    if (s->bstate[k] != DEM_BOND_INTACT) {
        R[0] = R[1] = R[2] = *ta = 0.0;
        if (s->records)
            s->bfn[k] = s->bfs[k] = s->bfx[k] = s->bfy[k] = s->bta[k] = s->btb[k] = 0.0;
        return 0;
    }
    const uint32_t i = s->bi[k], j = s->bj[k], A = s->pbody[i], B = s->pbody[j];
    const dem_bond_props *P = &s->props[s->btype[k]];
    const double pix = s->px[i], piy = s->py[i], ri = s->radius[i];
    double dx = s->px[j] - pix, dy = s->py[j] - piy, d = __builtin_sqrt(dx * dx + dy * dy);
    double nx = 1.0, ny = 0.0;
    if (d > 0.0) {
        double inv = 1.0 / d;
        nx = dx * inv;
        ny = dy * inv;
    }
    const double tx = -ny, ty = nx, g = d - ri - s->radius[j];
    double li = ri + 0.5 * g, cx = pix + li * nx, cy = piy + li * ny;
    double rax = cx - s->x[A], ray = cy - s->y[A], rbx = cx - s->x[B], rby = cy - s->y[B];
    double vrx = (s->vx[B] - s->omega[B] * rby) - (s->vx[A] - s->omega[A] * ray);
    double vry = (s->vy[B] + s->omega[B] * rbx) - (s->vy[A] + s->omega[A] * rax);
    double vn = vrx * nx + vry * ny, vt = vrx * tx + vry * ty;
    double u;
    if (implicit) {
        const double *const *dq = E->o->dq;
        const double dA[3] = {dq[0][A], dq[1][A], dq[2][A]}, dB[3] = {dq[0][B], dq[1][B], dq[2][B]};
        double Rax = rax, Ray = ray, Rbx = rbx, Rby = rby, Tx = tx, Ty = ty;
        if (E->o->px0) {
            /* the contact at the start of the step (particles as they were,
             * centres X - dq), and the middle of the two: tangent and levers */
            const double *px0 = E->o->px0, *py0 = E->o->py0;
            double ex = px0[j] - px0[i], ey = py0[j] - py0[i], e = __builtin_sqrt(ex * ex + ey * ey);
            double n0x = 1.0, n0y = 0.0;
            if (e > 0.0) {
                double inv = 1.0 / e;
                n0x = ex * inv;
                n0y = ey * inv;
            }
            double l0 = ri + 0.5 * (e - ri - s->radius[j]);
            double c0x = px0[i] + l0 * n0x, c0y = py0[i] + l0 * n0y;
            double mx = tx - n0y, my = ty + n0x, mm = __builtin_sqrt(mx * mx + my * my);
            if (mm > 0.0) {
                double inv = 1.0 / mm;
                Tx = mx * inv;
                Ty = my * inv;
            }
            Rax = 0.5 * (rax + c0x - (s->x[A] - dA[0]));
            Ray = 0.5 * (ray + c0y - (s->y[A] - dA[1]));
            Rbx = 0.5 * (rbx + c0x - (s->x[B] - dB[0]));
            Rby = 0.5 * (rby + c0y - (s->y[B] - dB[1]));
        }
        double dux = (dB[0] - dB[2] * Rby) - (dA[0] - dA[2] * Ray);
        double duy = (dB[1] + dB[2] * Rbx) - (dA[1] + dA[2] * Rax);
        u = E->o->us0[k] + dux * Tx + duy * Ty;
    } else {
        u = s->us[k] + vt * E->o->h;
    }
    s->us[k] = u;
    double fn = -P->kn * (g - s->g0[k]), fs = -P->ks * u;
    if (E->o->may_break && (-fn > P->tensile_strength || fabs(fs) > P->shear_strength)) {
        s->bstate[k] = DEM_BOND_BROKEN;
        R[0] = R[1] = R[2] = *ta = 0.0;
        if (s->records)
            s->bfn[k] = s->bfs[k] = s->bfx[k] = s->bfy[k] = s->bta[k] = s->btb[k] = 0.0;
        return 1;
    }
    if (P->beta_n > 0.0 || P->beta_s > 0.0) {
        double im = s->inv_mc[A] + s->inv_mc[B];
        if (im > 0.0) {
            if ((int)s->btype[k] != E->ctype || im != E->cim) {
                double mc = 1.0 / im;
                E->ccn = 2.0 * P->beta_n * __builtin_sqrt(mc * P->kn);
                E->ccs = 2.0 * P->beta_s * __builtin_sqrt(mc * P->ks);
                E->ctype = s->btype[k];
                E->cim = im;
            }
            fn -= E->ccn * vn;
            fs -= E->ccs * vt;
        }
    }
    double Fjx = fn * nx + fs * tx, Fjy = fn * ny + fs * ty;
    double tb = rbx * Fjy - rby * Fjx;
    R[0] = E->fjx[slot] = Fjx;
    R[1] = E->fjy[slot] = Fjy;
    R[2] = tb;
    *ta = -(rax * Fjy - ray * Fjx);
    if (s->records) {
        s->bfn[k] = fn;
        s->bfs[k] = fs;
        s->bfx[k] = Fjx;
        s->bfy[k] = Fjy;
        s->bta[k] = *ta;
        s->btb[k] = tb;
    }
    return 0;
}

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#define DEM_AVX512 1
#define AVX512_FN __attribute__((target("avx512f"), always_inline)) static inline

/* base[idx] for 8 lanes: a gather, or - when every idx is within 8 of
 * lo = idx of lane 0 and base[lo .. lo+7] lies inside the array (n) - one
 * load and a permute (bonds sorted by owner: the 8 bonds' particles i and
 * bodies A lie close together). The same values either way. */
typedef struct {
    __m256i idx;
    __m512i perm;
    size_t lo;
    int win; /* 0: gather */
} win8;

AVX512_FN win8 win_make(__m256i idx, size_t n)
{
    win8 w = {.idx = idx, .win = 0};
    int lo = _mm256_cvtsi256_si32(idx);
    __m256i d = _mm256_sub_epi32(idx, _mm256_set1_epi32(lo));
    __m256i bad = _mm256_or_si256(_mm256_cmpgt_epi32(d, _mm256_set1_epi32(7)),
                                  _mm256_cmpgt_epi32(_mm256_setzero_si256(), d));
    if (_mm256_testz_si256(bad, bad) && (size_t)lo + 8 <= n) {
        w.perm = _mm512_cvtepi32_epi64(d);
        w.lo = (size_t)lo;
        w.win = 1;
    }
    return w;
}

/* base[idx] for 8 lanes by eight scalar loads: on this project's AMD EPYC
 * (Zen 4) 2.3-2.4 ns per vector against vgatherdpd's 6.4-10
 * (bench/gather_bench); the same values. */
AVX512_FN __m512d gather8(__m256i idx, const double *base)
{
    int t[8];
    _mm256_storeu_si256((__m256i *)t, idx);
    __m128d x0 = _mm_loadh_pd(_mm_load_sd(base + t[0]), base + t[1]);
    __m128d x1 = _mm_loadh_pd(_mm_load_sd(base + t[2]), base + t[3]);
    __m128d x2 = _mm_loadh_pd(_mm_load_sd(base + t[4]), base + t[5]);
    __m128d x3 = _mm_loadh_pd(_mm_load_sd(base + t[6]), base + t[7]);
    __m256d y0 = _mm256_insertf128_pd(_mm256_castpd128_pd256(x0), x1, 1);
    __m256d y1 = _mm256_insertf128_pd(_mm256_castpd128_pd256(x2), x3, 1);
    return _mm512_insertf64x4(_mm512_castpd256_pd512(y0), y1, 1);
}

AVX512_FN __m512d win_get(const win8 *w, const double *base)
{
    if (w->win)
        return _mm512_permutexvar_pd(w->perm, _mm512_loadu_pd(base + w->lo));
    return gather8(w->idx, base);
}

/* Bonds k .. k+7, one bond type (props[0]), owners from pbody[bi]. */
AVX512_FN void lanes8(pass_env *E, size_t k, size_t slot, int implicit)
{
    dem_system *s = E->s;
    const dem_bond_props *P = &s->props[0];
    const __m512d zero = _mm512_setzero_pd(), one = _mm512_set1_pd(1.0), half = _mm512_set1_pd(0.5);
    const __m512i sign = _mm512_set1_epi64((long long)0x8000000000000000ull);
#define NEG(v) _mm512_castsi512_pd(_mm512_xor_si512(_mm512_castpd_si512(v), sign))
    __m256i vi = _mm256_loadu_si256((const __m256i *)(s->bi + k));
    __m256i vj = _mm256_loadu_si256((const __m256i *)(s->bj + k));
    __mmask8 intact = _mm512_cmpeq_epi64_mask(_mm512_cvtepu8_epi64(_mm_loadl_epi64((const __m128i *)(s->bstate + k))),
                                              _mm512_setzero_si512());
    __m256i vA, vB;
    if (s->ppb) { /* body = particle / ppb, exact: (p + 1/2)/ppb is >= 1/(2 ppb) from an integer */
        __m512d inv = _mm512_set1_pd(1.0 / (double)s->ppb);
        vA = _mm512_cvttpd_epi32(_mm512_mul_pd(_mm512_add_pd(_mm512_cvtepi32_pd(vi), half), inv));
        vB = _mm512_cvttpd_epi32(_mm512_mul_pd(_mm512_add_pd(_mm512_cvtepi32_pd(vj), half), inv));
    } else {
        vA = _mm256_i32gather_epi32((const int *)s->pbody, vi, 4);
        vB = _mm256_i32gather_epi32((const int *)s->pbody, vj, 4);
    }
    win8 wi = win_make(vi, s->n_particles), wa = win_make(vA, s->n_bodies);
    __m512d pix = win_get(&wi, s->px), piy = win_get(&wi, s->py);
    __m512d ri = win_get(&wi, s->radius);
    __m512d dx = _mm512_sub_pd(gather8(vj, s->px), pix);
    __m512d dy = _mm512_sub_pd(gather8(vj, s->py), piy);
    __m512d d = _mm512_sqrt_pd(_mm512_add_pd(_mm512_mul_pd(dx, dx), _mm512_mul_pd(dy, dy)));
    __mmask8 dpos = _mm512_cmp_pd_mask(d, zero, _CMP_GT_OQ);
    __m512d invd = _mm512_maskz_div_pd(dpos, one, d); /* one division per normal, as bond_one */
    __m512d nx = _mm512_mask_mul_pd(one, dpos, dx, invd), ny = _mm512_maskz_mul_pd(dpos, dy, invd);
    __m512d tx = NEG(ny), ty = nx;
    __m512d rj = gather8(vj, s->radius);
    __m512d g = _mm512_sub_pd(_mm512_sub_pd(d, ri), rj);
    __m512d li = _mm512_add_pd(ri, _mm512_mul_pd(half, g));
    __m512d cx = _mm512_add_pd(pix, _mm512_mul_pd(li, nx)), cy = _mm512_add_pd(piy, _mm512_mul_pd(li, ny));
    __m512d xA = win_get(&wa, s->x), yA = win_get(&wa, s->y);
    __m512d xB = gather8(vB, s->x), yB = gather8(vB, s->y);
    __m512d rax = _mm512_sub_pd(cx, xA), ray = _mm512_sub_pd(cy, yA);
    __m512d rbx = _mm512_sub_pd(cx, xB), rby = _mm512_sub_pd(cy, yB);
    __m512d wA = win_get(&wa, s->omega), wB = gather8(vB, s->omega);
    __m512d vrx = _mm512_sub_pd(_mm512_sub_pd(gather8(vB, s->vx), _mm512_mul_pd(wB, rby)),
                                _mm512_sub_pd(win_get(&wa, s->vx), _mm512_mul_pd(wA, ray)));
    __m512d vry = _mm512_sub_pd(_mm512_add_pd(gather8(vB, s->vy), _mm512_mul_pd(wB, rbx)),
                                _mm512_add_pd(win_get(&wa, s->vy), _mm512_mul_pd(wA, rax)));
    __m512d vn = _mm512_add_pd(_mm512_mul_pd(vrx, nx), _mm512_mul_pd(vry, ny));
    __m512d vt = _mm512_add_pd(_mm512_mul_pd(vrx, tx), _mm512_mul_pd(vry, ty));
    __m512d u;
    if (implicit) {
        const double *const *dq = E->o->dq; /* by component: A's from its window */
        __m512d dA0 = win_get(&wa, dq[0]), dA1 = win_get(&wa, dq[1]), dA2 = win_get(&wa, dq[2]);
        __m512d dB0 = gather8(vB, dq[0]), dB1 = gather8(vB, dq[1]), dB2 = gather8(vB, dq[2]);
        __m512d Rax = rax, Ray = ray, Rbx = rbx, Rby = rby, Tx = tx, Ty = ty;
        if (E->o->px0) { /* the midpoint tangent and levers, as bond_one */
            const double *px0 = E->o->px0, *py0 = E->o->py0;
            __m512d p0x = win_get(&wi, px0), p0y = win_get(&wi, py0);
            __m512d ex = _mm512_sub_pd(gather8(vj, px0), p0x);
            __m512d ey = _mm512_sub_pd(gather8(vj, py0), p0y);
            __m512d e = _mm512_sqrt_pd(_mm512_add_pd(_mm512_mul_pd(ex, ex), _mm512_mul_pd(ey, ey)));
            __mmask8 epos = _mm512_cmp_pd_mask(e, zero, _CMP_GT_OQ);
            __m512d inve = _mm512_maskz_div_pd(epos, one, e);
            __m512d n0x = _mm512_mask_mul_pd(one, epos, ex, inve), n0y = _mm512_maskz_mul_pd(epos, ey, inve);
            __m512d l0 = _mm512_add_pd(ri, _mm512_mul_pd(half, _mm512_sub_pd(_mm512_sub_pd(e, ri), rj)));
            __m512d c0x = _mm512_add_pd(p0x, _mm512_mul_pd(l0, n0x)), c0y = _mm512_add_pd(p0y, _mm512_mul_pd(l0, n0y));
            __m512d mx = _mm512_sub_pd(tx, n0y), my = _mm512_add_pd(ty, n0x);
            __m512d mm = _mm512_sqrt_pd(_mm512_add_pd(_mm512_mul_pd(mx, mx), _mm512_mul_pd(my, my)));
            __mmask8 mpos = _mm512_cmp_pd_mask(mm, zero, _CMP_GT_OQ);
            __m512d invm = _mm512_maskz_div_pd(mpos, one, mm);
            Tx = _mm512_mask_mul_pd(tx, mpos, mx, invm);
            Ty = _mm512_mask_mul_pd(ty, mpos, my, invm);
            Rax = _mm512_mul_pd(half, _mm512_sub_pd(_mm512_add_pd(rax, c0x), _mm512_sub_pd(xA, dA0)));
            Ray = _mm512_mul_pd(half, _mm512_sub_pd(_mm512_add_pd(ray, c0y), _mm512_sub_pd(yA, dA1)));
            Rbx = _mm512_mul_pd(half, _mm512_sub_pd(_mm512_add_pd(rbx, c0x), _mm512_sub_pd(xB, dB0)));
            Rby = _mm512_mul_pd(half, _mm512_sub_pd(_mm512_add_pd(rby, c0y), _mm512_sub_pd(yB, dB1)));
        }
        __m512d dux = _mm512_sub_pd(_mm512_sub_pd(dB0, _mm512_mul_pd(dB2, Rby)), _mm512_sub_pd(dA0, _mm512_mul_pd(dA2, Ray)));
        __m512d duy = _mm512_sub_pd(_mm512_add_pd(dB1, _mm512_mul_pd(dB2, Rbx)), _mm512_add_pd(dA1, _mm512_mul_pd(dA2, Rax)));
        u = _mm512_add_pd(_mm512_add_pd(_mm512_loadu_pd(E->o->us0 + k), _mm512_mul_pd(dux, Tx)), _mm512_mul_pd(duy, Ty));
    } else {
        u = _mm512_add_pd(_mm512_loadu_pd(s->us + k), _mm512_mul_pd(vt, _mm512_set1_pd(E->o->h)));
    }
    _mm512_mask_storeu_pd(s->us + k, intact, u);
    __m512d fn = _mm512_mul_pd(_mm512_set1_pd(-P->kn), _mm512_sub_pd(g, _mm512_loadu_pd(s->g0 + k)));
    __m512d fs = _mm512_mul_pd(_mm512_set1_pd(-P->ks), u);
    __mmask8 live = intact;
    if (E->o->may_break) {
        __mmask8 brk = intact & (_mm512_cmp_pd_mask(NEG(fn), _mm512_set1_pd(P->tensile_strength), _CMP_GT_OQ) |
                                 _mm512_cmp_pd_mask(_mm512_abs_pd(fs), _mm512_set1_pd(P->shear_strength), _CMP_GT_OQ));
        if (brk) {
            for (int l = 0; l < 8; l++)
                if (brk & (1u << l)) {
                    s->bstate[k + (size_t)l] = DEM_BOND_BROKEN;
                    E->broke++;
                }
            live = (__mmask8)(intact & ~brk);
        }
    }
    if (P->beta_n > 0.0 || P->beta_s > 0.0) {
        __m512d im = _mm512_add_pd(win_get(&wa, s->inv_mc), gather8(vB, s->inv_mc));
        __mmask8 pos = _mm512_cmp_pd_mask(im, zero, _CMP_GT_OQ) & live;
        __m512d cn, cs;
        if (E->ctype == 0 && (pos & ~_mm512_cmp_pd_mask(im, _mm512_set1_pd(E->cim), _CMP_EQ_OQ)) == 0) {
            cn = _mm512_set1_pd(E->ccn);
            cs = _mm512_set1_pd(E->ccs);
        } else {
            __m512d mc = _mm512_div_pd(one, im);
            cn = _mm512_mul_pd(_mm512_set1_pd(2.0 * P->beta_n), _mm512_sqrt_pd(_mm512_mul_pd(mc, _mm512_set1_pd(P->kn))));
            cs = _mm512_mul_pd(_mm512_set1_pd(2.0 * P->beta_s), _mm512_sqrt_pd(_mm512_mul_pd(mc, _mm512_set1_pd(P->ks))));
            if (pos) {
                double imv[8], cnv[8], csv[8];
                _mm512_storeu_pd(imv, im);
                _mm512_storeu_pd(cnv, cn);
                _mm512_storeu_pd(csv, cs);
                int l = 31 - __builtin_clz((unsigned)pos);
                E->ctype = 0;
                E->cim = imv[l];
                E->ccn = cnv[l];
                E->ccs = csv[l];
            }
        }
        fn = _mm512_mask_sub_pd(fn, pos, fn, _mm512_mul_pd(cn, vn));
        fs = _mm512_mask_sub_pd(fs, pos, fs, _mm512_mul_pd(cs, vt));
    }
    __m512d Fjx = _mm512_maskz_mov_pd(live, _mm512_add_pd(_mm512_mul_pd(fn, nx), _mm512_mul_pd(fs, tx)));
    __m512d Fjy = _mm512_maskz_mov_pd(live, _mm512_add_pd(_mm512_mul_pd(fn, ny), _mm512_mul_pd(fs, ty)));
    __m512d tb = _mm512_maskz_mov_pd(live, _mm512_sub_pd(_mm512_mul_pd(rbx, Fjy), _mm512_mul_pd(rby, Fjx)));
    __m512d tA = _mm512_maskz_mov_pd(live, NEG(_mm512_sub_pd(_mm512_mul_pd(rax, Fjy), _mm512_mul_pd(ray, Fjx))));
    _mm512_storeu_pd(E->ta + slot, tA);
    _mm512_storeu_pd(E->fjx + slot, Fjx);
    _mm512_storeu_pd(E->fjy + slot, Fjy);
    /* rec[3k ..]: x0 y0 t0 x1 y1 t1 ... x7 y7 t7, three interleaving permutes */
    double *R = E->rb + 3 * (k & E->rmask), tmp[24];
    int wrap = (k & E->rmask) + 8 > E->rmask + 1;
    __mmask8 defer = 0;
    if (E->fused) {
        /* j's body gathered after the pass: beyond the range, or with an owner
         * below it (possible only within maxlag of its start: B > A >= A of lane 0) */
        __m256i d1 = _mm256_cmpgt_epi32(vB, _mm256_set1_epi32((int)E->b1 - 1));
        if ((size_t)(uint32_t)_mm256_cvtsi256_si32(vA) < (size_t)E->b0 + s->maxlag) {
            __m256i mo = _mm256_i32gather_epi32((const int *)s->minown, vB, 4);
            d1 = _mm256_or_si256(d1, _mm256_cmpgt_epi32(_mm256_set1_epi32((int)E->b0), mo));
        }
        defer = (__mmask8)_mm256_movemask_ps(_mm256_castsi256_ps(d1));
    }
    if (wrap || defer)
        R = tmp;
    const __m512i xy0 = _mm512_setr_epi64(0, 8, 0, 1, 9, 0, 2, 10), t0 = _mm512_setr_epi64(0, 0, 0, 0, 0, 1, 0, 0);
    const __m512i xy1 = _mm512_setr_epi64(0, 3, 11, 0, 4, 12, 0, 5), t1 = _mm512_setr_epi64(2, 0, 0, 3, 0, 0, 4, 0);
    const __m512i xy2 = _mm512_setr_epi64(13, 0, 6, 14, 0, 7, 15, 0), t2 = _mm512_setr_epi64(0, 5, 0, 0, 6, 0, 0, 7);
    _mm512_storeu_pd(R, _mm512_mask_permutexvar_pd(_mm512_permutex2var_pd(Fjx, xy0, Fjy), 0x24, t0, tb));
    _mm512_storeu_pd(R + 8, _mm512_mask_permutexvar_pd(_mm512_permutex2var_pd(Fjx, xy1, Fjy), 0x49, t1, tb));
    _mm512_storeu_pd(R + 16, _mm512_mask_permutexvar_pd(_mm512_permutex2var_pd(Fjx, xy2, Fjy), 0x92, t2, tb));
    if (R == tmp)
        for (int l = 0; l < 8; l++) {
            size_t kl = k + (size_t)l;
            double *D = (defer >> l) & 1 ? s->rec + 3 * kl : E->rb + 3 * (kl & E->rmask);
            D[0] = tmp[3 * l];
            D[1] = tmp[3 * l + 1];
            D[2] = tmp[3 * l + 2];
        }
#undef NEG
}

__attribute__((target("avx512f"), noinline)) static void block_avx512_explicit(pass_env *E, size_t k0, size_t k1)
{
    size_t k = k0;
    for (; k + 8 <= k1; k += 8)
        lanes8(E, k, k - k0, 0);
    for (; k < k1; k++)
        E->broke += (size_t)bond_one(E, k, k - k0, 0);
}

__attribute__((target("avx512f"), noinline)) static void block_avx512_implicit(pass_env *E, size_t k0, size_t k1)
{
    size_t k = k0;
    for (; k + 8 <= k1; k += 8)
        lanes8(E, k, k - k0, 1);
    for (; k < k1; k++)
        E->broke += (size_t)bond_one(E, k, k - k0, 1);
}

static int cpu_avx512(void)
{
    static int have = -1;
    if (have < 0) {
        __builtin_cpu_init();
        have = __builtin_cpu_supports("avx512f") ? 1 : 0;
    }
    return have;
}

__m512d _ZGVeN8v_cos(__m512d x); /* glibc's libmvec (-lmvec), as colman2013's exp and log */
__m512d _ZGVeN8v_sin(__m512d x);

__attribute__((target("avx512f"), noinline)) static void cos_sin8(const double *theta, size_t n, double *c,
                                                                   double *sn)
{
    __mmask8 m = (__mmask8)((1u << n) - 1u);
    __m512d t = _mm512_maskz_loadu_pd(m, theta);
    _mm512_mask_storeu_pd(c, m, _ZGVeN8v_cos(t));
    _mm512_mask_storeu_pd(sn, m, _ZGVeN8v_sin(t));
}
#endif

static void cos_sin(const double *theta, size_t n, double *c, double *sn)
{
#ifdef DEM_AVX512
    if (cpu_avx512()) {
        cos_sin8(theta, n, c, sn);
        return;
    }
#endif
    for (size_t l = 0; l < n; l++) {
        c[l] = cos(theta[l]);
        sn[l] = sin(theta[l]);
    }
}

/* Bonds of list positions [q0, q1) alone (k = own_k[q], or q itself). */
static inline __attribute__((always_inline)) void block_scalar(pass_env *E, size_t q0, size_t q1, int implicit)
{
    const uint32_t *own_k = E->s->own_k;
    for (size_t q = q0; q < q1; q++)
        E->broke += (size_t)bond_one(E, own_k ? own_k[q] : q, q - q0, implicit);
}

__attribute__((noinline)) static void block_scalar_explicit(pass_env *E, size_t q0, size_t q1)
{
    block_scalar(E, q0, q1, 0);
}

__attribute__((noinline)) static void block_scalar_implicit(pass_env *E, size_t q0, size_t q1)
{
    block_scalar(E, q0, q1, 1);
}

int dem_pass_vector_width(const dem_system *s)
{
#ifdef DEM_AVX512
    if (!s->no_simd && s->n_props == 1 && !s->own_k && !s->records && s->n_particles < ((size_t)1 << 31) &&
        3 * s->n_bodies < ((size_t)1 << 31) && cpu_avx512())
        return 8;
#else
    (void)s;
#endif
    return 1;
}

/* The ring of records of a fused pass, one per thread, kept between calls.
 * Each thread's ring is also listed in ring_all (a slot per thread, taken
 * once), so that unloading the module frees every thread's ring, not only
 * the unloading thread's. */
#define RING_THREADS 1024
/* initial-exec: the module's 24 bytes of TLS in the static block glibc keeps for dlopen()ed
 * objects, reached without a __tls_get_addr call (and no dynamic TLS for leak checkers to walk) */
#define DEM_TLS _Thread_local __attribute__((tls_model("initial-exec")))
static DEM_TLS double *ring_buf;
static DEM_TLS size_t ring_cap;
static DEM_TLS int ring_slot = -1;
static double *_Atomic ring_all[RING_THREADS];
static atomic_int ring_slots;

static double *ring_grow(size_t need)
{
    if (ring_slot < 0) {
        int k = atomic_fetch_add(&ring_slots, 1);
        if (k >= RING_THREADS)
            return NULL; /* no slot to free it by: the caller works without a ring */
        ring_slot = k;
    }
    double *r = realloc(ring_buf, need * sizeof *r);
    if (r) {
        ring_buf = r;
        ring_cap = need;
        atomic_store(&ring_all[ring_slot], r);
    }
    return r;
}

__attribute__((destructor)) static void ring_free_all(void)
{
    int n = atomic_load(&ring_slots);
    for (int k = 0; k < n && k < RING_THREADS; k++)
        free(atomic_exchange(&ring_all[k], NULL));
}

/* Body A's sum is complete: fused, gather the bonds whose j it holds from
 * the ring (when all their owners are in this pass) and kick, as
 * loop_gather_kick does; else leave it to loop_gather_kick. */
static inline void pass_flush(pass_env *E, size_t A, double Fx, double Fy, double T, double hh)
{
    dem_system *s = E->s;
    s->ofx[A] = Fx;
    s->ofy[A] = Fy;
    s->otq[A] = T;
    if (!E->fused)
        return;
    if (s->minown[A] < E->b0) {
        s->gdone[A] = 0;
        return;
    }
    for (uint32_t q = s->oth_off[A], qe = s->oth_off[A + 1]; q < qe; q++) {
        const double *R = E->rb + 3 * (s->oth_k[q] & E->rmask);
        Fx += R[0];
        Fy += R[1];
        T += R[2];
    }
    s->fx[A] = Fx;
    s->fy[A] = Fy;
    s->torque[A] = T;
    if (!E->o->dq[0]) { /* explicit: the second half kick */
        s->vx[A] += hh * s->fx[A] * s->inv_mx[A];
        s->vy[A] += hh * s->fy[A] * s->inv_my[A];
        s->omega[A] += hh * s->torque[A] * s->inv_I[A];
    }
    s->gdone[A] = 1;
}

/* fused: the explicit step's pass with the gather and second half kick of
 * h/2 of every body it can (s->ring_mask set by dem_finalize). */
static size_t pass_run(dem_system *s, size_t b0, size_t b1, const dem_pass_opts *o, int fused)
{
    if (b0 >= b1)
        return 0;
    double ta[PASS_BLOCK], fjx[PASS_BLOCK], fjy[PASS_BLOCK];
    pass_env E = {.s = s, .o = o, .ta = ta, .fjx = fjx, .fjy = fjy, .ctype = -1, .rb = s->rec,
                  .rmask = SIZE_MAX, .b0 = (uint32_t)b0, .b1 = (uint32_t)b1};
    if (fused) {
        size_t need = 3 * (s->ring_mask + 1);
        if (ring_cap < need)
            ring_grow(need);
        if (ring_cap >= need) {
            E.fused = 1;
            E.rb = ring_buf;
            E.rmask = s->ring_mask;
        }
        if (!E.fused) /* no memory for the ring: records in rec, gathered after the pass */
            memset(s->gdone + b0, 0, b1 - b0);
    }
    const double hh = 0.5 * o->h;
    int implicit = o->dq[0] != NULL, vec = dem_pass_vector_width(s) > 1;
    const uint32_t *own_off = s->own_off;
    size_t A = b0, qe = own_off[b1];
    double Fx = s->ext_fx[A], Fy = s->ext_fy[A], T = s->ext_torque[A];
    for (size_t q0 = own_off[b0]; q0 < qe; q0 += PASS_BLOCK) {
        size_t q1 = q0 + PASS_BLOCK < qe ? q0 + PASS_BLOCK : qe;
#ifdef DEM_AVX512
        if (vec)
            (implicit ? block_avx512_implicit : block_avx512_explicit)(&E, q0, q1);
        else
#endif
            (implicit ? block_scalar_implicit : block_scalar_explicit)(&E, q0, q1);
        /* each owner's sum over its bonds of the block, in bond order */
        for (size_t q = q0; q < q1; q++) {
            while (q >= own_off[A + 1]) {
                pass_flush(&E, A, Fx, Fy, T, hh);
                A++;
                Fx = s->ext_fx[A];
                Fy = s->ext_fy[A];
                T = s->ext_torque[A];
            }
            Fx -= fjx[q - q0];
            Fy -= fjy[q - q0];
            T += ta[q - q0];
        }
    }
    (void)vec;
    for (;;) {
        pass_flush(&E, A, Fx, Fy, T, hh);
        if (++A >= b1)
            break;
        Fx = s->ext_fx[A];
        Fy = s->ext_fy[A];
        T = s->ext_torque[A];
    }
    return E.broke;
}

size_t dem_bond_pass(dem_system *s, size_t b0, size_t b1, const dem_pass_opts *o)
{
    return pass_run(s, b0, b1, o, o->fused && s->ring_mask != 0);
}

static void loop_bonds(void *arg, size_t b0, size_t b1)
{
    loop_ctx *L = arg;
    dem_pass_opts o = {.h = L->h, .may_break = 1};
    size_t broke = pass_run(L->s, b0, b1, &o, L->s->ring_mask != 0);
    if (broke)
        atomic_fetch_add_explicit(&L->broke, broke, memory_order_relaxed);
}

void dem_gather_body(dem_system *s, size_t b)
{
    double Fx = s->ofx[b], Fy = s->ofy[b], T = s->otq[b];
    const double *restrict rec = s->rec;
    const uint32_t *restrict oth_k = s->oth_k;
    for (uint32_t q = s->oth_off[b], qe = s->oth_off[b + 1]; q < qe; q++) {
        const double *R = rec + 3 * (size_t)oth_k[q];
        Fx += R[0];
        Fy += R[1];
        T += R[2];
    }
    s->fx[b] = Fx;
    s->fy[b] = Fy;
    s->torque[b] = T;
}

/* Each body gathers its bonds in increasing bond order; second half kick. */
static void loop_gather_kick(void *arg, size_t b0, size_t b1)
{
    loop_ctx *L = arg;
    dem_system *s = L->s;
    double hh = 0.5 * L->h;
    for (size_t b = b0; b < b1; b++) {
        if (dem_gathered_in_pass(s, b))
            continue; /* gathered and kicked in the bond pass */
        dem_gather_body(s, b);
        s->vx[b] += hh * s->fx[b] * s->inv_mx[b];
        s->vy[b] += hh * s->fy[b] * s->inv_my[b];
        s->omega[b] += hh * s->torque[b] * s->inv_I[b];
    }
}

void dem_run(const dem_par *par, size_t n, dem_range_fn fn, void *arg)
{
    if (n == 0)
        return;
    if (par && par->fn)
        par->fn(par->ctx, n, fn, arg);
    else
        fn(arg, 0, n);
}

typedef struct {
    dem_range_fn fn;
    void *arg;
} tasks_ctx;

/* Task k is item k * DEM_TASK_ITEMS: the tasks whose item is in [b, e). */
static void loop_tasks(void *arg, size_t b, size_t e)
{
    const tasks_ctx *T = arg;
    size_t k0 = (b + DEM_TASK_ITEMS - 1) / DEM_TASK_ITEMS, k1 = (e + DEM_TASK_ITEMS - 1) / DEM_TASK_ITEMS;
    if (k0 < k1)
        T->fn(T->arg, k0, k1);
}

void dem_run_tasks(const dem_par *par, size_t ntasks, dem_range_fn fn, void *arg)
{
    tasks_ctx T = {fn, arg};
    dem_run(par, ntasks * DEM_TASK_ITEMS, loop_tasks, &T);
}

static size_t evaluate(dem_system *s, double h, const dem_par *par)
{
    loop_ctx L = {.s = s, .h = h};
    atomic_init(&L.broke, 0);
    dem_run(par, s->n_bodies, loop_kick_drift, &L);
    dem_run(par, s->n_bodies, loop_bonds, &L);
    dem_run(par, s->n_bodies, loop_gather_kick, &L);
    size_t broke = atomic_load(&L.broke);
    s->n_broken += broke;
    return broke;
}

int dem_finalize(dem_system *s)
{
    if (s->finalized)
        return CARDEM_EINVAL;
    size_t nb = s->n_bodies;
    s->boff = calloc(nb + 1, sizeof *s->boff);
    s->bref = malloc((2 * s->n_bonds + 1) * sizeof *s->bref);
    if (!s->boff || !s->bref)
        return CARDEM_ENOMEM;
    for (size_t k = 0; k < s->n_bonds; k++) {
        s->boff[s->pbody[s->bi[k]] + 1]++;
        s->boff[s->pbody[s->bj[k]] + 1]++;
    }
    for (size_t b = 0; b < nb; b++)
        s->boff[b + 1] += s->boff[b];
    uint32_t *fill = malloc((nb + 1) * sizeof *fill);
    if (!fill)
        return CARDEM_ENOMEM;
    memcpy(fill, s->boff, (nb + 1) * sizeof *fill);
    /* Bonds in increasing order, so each body's list is sorted. */
    for (size_t k = 0; k < s->n_bonds; k++) {
        s->bref[fill[s->pbody[s->bi[k]]]++] = (uint32_t)(2 * k);
        s->bref[fill[s->pbody[s->bj[k]]]++] = (uint32_t)(2 * k + 1);
    }
    free(fill);
    /* The bond pass: owned bonds (i on the body) and the others (j on it). */
    size_t nk = s->n_bonds;
    s->own_off = calloc(nb + 1, sizeof *s->own_off);
    s->oth_off = calloc(nb + 1, sizeof *s->oth_off);
    s->oth_k = malloc((nk ? nk : 1) * sizeof *s->oth_k);
    s->rec = calloc(nk ? 3 * nk : 1, sizeof *s->rec);
    s->ofx = calloc(nb ? nb : 1, sizeof *s->ofx);
    s->ofy = calloc(nb ? nb : 1, sizeof *s->ofy);
    s->otq = calloc(nb ? nb : 1, sizeof *s->otq);
    if (!s->own_off || !s->oth_off || !s->oth_k || !s->rec || !s->ofx || !s->ofy || !s->otq)
        return CARDEM_ENOMEM;
    int sorted = 1;
    for (size_t k = 0; k < nk; k++) {
        uint32_t A = s->pbody[s->bi[k]];
        s->own_off[A + 1]++;
        s->oth_off[s->pbody[s->bj[k]] + 1]++;
        if (k > 0 && A < s->pbody[s->bi[k - 1]])
            sorted = 0;
    }
    for (size_t b = 0; b < nb; b++) {
        s->own_off[b + 1] += s->own_off[b];
        s->oth_off[b + 1] += s->oth_off[b];
    }
    fill = malloc((nb + 1) * sizeof *fill);
    if (!fill)
        return CARDEM_ENOMEM;
    memcpy(fill, s->oth_off, (nb + 1) * sizeof *fill);
    for (size_t k = 0; k < nk; k++)
        s->oth_k[fill[s->pbody[s->bj[k]]]++] = (uint32_t)k;
    if (!sorted) {
        s->own_k = malloc((nk ? nk : 1) * sizeof *s->own_k);
        if (!s->own_k) {
            free(fill);
            return CARDEM_ENOMEM;
        }
        memcpy(fill, s->own_off, (nb + 1) * sizeof *fill);
        for (size_t k = 0; k < nk; k++)
            s->own_k[fill[s->pbody[s->bi[k]]]++] = (uint32_t)k;
    }
    free(fill);
    /* The fused explicit pass: each body's incoming bonds have owners of
     * lower index (a tissue: bond_cell first < second), so a sweep in body
     * order can gather a body right after its own bonds, from a ring of the
     * records of the last `ring` bonds (the largest distance in bond index
     * from a bond to the end of its j's own bonds, plus a block). */
    s->minown = malloc((nb ? nb : 1) * sizeof *s->minown);
    s->gdone = calloc(nb ? nb : 1, 1);
    if (!s->minown || !s->gdone)
        return CARDEM_ENOMEM;
    int fuse = sorted && nb < ((size_t)1 << 31);
    size_t span = 0;
    for (size_t b = 0; b < nb; b++)
        s->minown[b] = (uint32_t)nb; /* no incoming bond */
    for (size_t k = 0; k < nk; k++) {
        uint32_t A = s->pbody[s->bi[k]], B = s->pbody[s->bj[k]];
        if (A >= B)
            fuse = 0;
        if (A < s->minown[B])
            s->minown[B] = A;
        if (A < B && B - A > s->maxlag)
            s->maxlag = B - A;
        if (B < nb && s->own_off[B + 1] > k && s->own_off[B + 1] - k > span)
            span = s->own_off[B + 1] - k;
    }
    size_t ring = 8;
    while (ring < span + PASS_BLOCK)
        ring *= 2;
    s->ring_mask = fuse && ring <= ((size_t)1 << 17) ? ring - 1 : 0;
    /* every body of the same number of particles, in order: body = particle / ppb */
    s->ppb = nb ? s->pstart[1] - s->pstart[0] : 0;
    for (size_t b = 0; b < nb && s->ppb; b++)
        if (s->pstart[b] != b * s->ppb || s->pstart[b + 1] != (b + 1) * s->ppb)
            s->ppb = 0;
    s->finalized = 1;
    evaluate(s, 0.0, NULL);
    return CARDEM_OK;
}

void dem_refresh_forces(dem_system *s, const dem_par *par)
{
    evaluate(s, 0.0, par);
}

size_t dem_step(dem_system *s, double h, const dem_par *par)
{
    size_t broke = evaluate(s, h, par);
    s->time += h;
    s->steps++;
    return broke;
}

/* ---------------------------------------------------------------- */
/* Diagnostics                                                        */
/* ---------------------------------------------------------------- */

dem_dt_estimate dem_critical_step(const dem_system *s)
{
    dem_dt_estimate e = {.dt = INFINITY, .dt_translation = INFINITY, .dt_rotation = INFINITY};
    size_t nb = s->n_bodies;
    double *kt = calloc(nb ? 3 * nb : 1, sizeof *kt);
    if (!kt)
        return e;
    double *kr = kt + nb, *beta = kt + 2 * nb;
    for (size_t k = 0; k < s->n_bonds; k++) {
        if (s->bstate[k] != DEM_BOND_INTACT)
            continue;
        const dem_bond_props *P = &s->props[s->btype[k]];
        uint32_t i = s->bi[k], j = s->bj[k], A = s->pbody[i], B = s->pbody[j];
        double dx = s->px[j] - s->px[i], dy = s->py[j] - s->py[i], d = hypot(dx, dy);
        double nx = d > 0.0 ? dx / d : 1.0, ny = d > 0.0 ? dy / d : 0.0;
        double li = s->radius[i] + 0.5 * (d - s->radius[i] - s->radius[j]);
        double cx = s->px[i] + li * nx, cy = s->py[i] + li * ny;
        uint32_t bodies[2] = {A, B};
        for (int side = 0; side < 2; side++) {
            uint32_t b = bodies[side];
            double rx = cx - s->x[b], ry = cy - s->y[b];
            double cross = rx * ny - ry * nx, dot = rx * nx + ry * ny;
            kt[b] += P->kn + P->ks;
            kr[b] += P->kn * cross * cross + P->ks * dot * dot;
            beta[b] = fmax(beta[b], fmax(P->beta_n, P->beta_s));
        }
    }
    for (size_t b = 0; b < nb; b++) {
        double damp = sqrt(1.0 + beta[b] * beta[b]) - beta[b];
        int free_tr = (s->fixed[b] & (DEM_FIX_X | DEM_FIX_Y)) != (DEM_FIX_X | DEM_FIX_Y);
        if (free_tr && kt[b] > 0.0) {
            double dt = sqrt(s->mass[b] / kt[b]) * damp;
            if (dt < e.dt_translation) {
                e.dt_translation = dt;
                e.body_translation = b;
            }
        }
        if (!(s->fixed[b] & DEM_FIX_ROT) && s->inertia[b] > 0.0 && kr[b] > 0.0) {
            double dt = sqrt(s->inertia[b] / kr[b]) * damp;
            if (dt < e.dt_rotation) {
                e.dt_rotation = dt;
                e.body_rotation = b;
            }
        }
    }
    free(kt);
    e.dt = fmin(e.dt_translation, e.dt_rotation);
    return e;
}

double dem_kinetic_energy(const dem_system *s)
{
    double E = 0.0;
    for (size_t b = 0; b < s->n_bodies; b++)
        E += 0.5 * s->mass[b] * (s->vx[b] * s->vx[b] + s->vy[b] * s->vy[b]) +
             0.5 * s->inertia[b] * s->omega[b] * s->omega[b];
    return E;
}

double dem_potential_energy(const dem_system *s)
{
    double E = 0.0;
    for (size_t k = 0; k < s->n_bonds; k++) {
        if (s->bstate[k] != DEM_BOND_INTACT)
            continue;
        const dem_bond_props *P = &s->props[s->btype[k]];
        double dg = surface_gap(s, s->bi[k], s->bj[k]) - s->g0[k];
        E += 0.5 * P->kn * dg * dg + 0.5 * P->ks * s->us[k] * s->us[k];
    }
    return E;
}

void dem_bond_virial(const dem_system *s, double W[4])
{
    W[0] = W[1] = W[2] = W[3] = 0.0;
    if (!s->rec)
        return; /* not finalized: no forces yet */
    for (size_t k = 0; k < s->n_bonds; k++) {
        if (s->bstate[k] != DEM_BOND_INTACT)
            continue;
        double dx = s->px[s->bj[k]] - s->px[s->bi[k]], dy = s->py[s->bj[k]] - s->py[s->bi[k]];
        const double *R = s->rec + 3 * k;
        W[0] += R[0] * dx;
        W[1] += R[0] * dy;
        W[2] += R[1] * dx;
        W[3] += R[1] * dy;
    }
}

size_t dem_take_broken(dem_system *s, uint32_t *out, size_t cap)
{
    size_t n = 0;
    if (s->n_reported == s->n_broken)
        return 0;
    for (size_t k = 0; k < s->n_bonds && n < cap; k++)
        if (s->bstate[k] == DEM_BOND_BROKEN && !s->breported[k]) {
            s->breported[k] = 1;
            out[n++] = (uint32_t)k;
        }
    s->n_reported += n;
    return n;
}

void dem_set_shape(dem_system *s, size_t body, const double *lxy, double radius, double inertia)
{
    for (uint32_t p = s->pstart[body], k = 0; p < s->pstart[body + 1]; p++, k++) {
        s->lx[p] = lxy[2 * k];
        s->ly[p] = lxy[2 * k + 1];
        s->radius[p] = radius;
    }
    s->inertia[body] = inertia;
    set_inverses(s, body);
    dem_place_body(s, body);
}

/* ---------------------------------------------------------------- */
/* Body damping after the step (dem_damp)                             */
/* ---------------------------------------------------------------- */

typedef struct {
    dem_system *s;
    double hh, coef;
    dem_damp_model model;
} damp_ctx;

/* One degree of freedom: force *f (the step's end), velocity *v (on-step:
 * v_{n+1/2} + h/2 F/m), inverse mass im (0: fixed), mass m. Both models
 * take the half-step velocity v_{n+1/2}: local damping's sign from the
 * on-step estimate instead (Yade's cundallDamp2nd) leaves a band of
 * unstable steps between (2/omega)/sqrt(1 + alpha) and about 0.9 (2/omega)
 * with stable steps above it (a sign that flips with the 2-cycle's growth),
 * no limit one can check against. */
static inline void damp_dof(const damp_ctx *D, double *f, double *v, double im, double m)
{
    if (!(im > 0.0))
        return;
    double F = *f, d;
    double vh = *v - D->hh * F * im; /* v_{n+1/2}, as the dashpots see it */
    if (D->model == DEM_DAMP_LOCAL)
        d = -D->coef * fabs(F) * (double)((vh > 0.0) - (vh < 0.0));
    else
        d = -D->coef * m * vh;
    *v += D->hh * d * im;
    *f = F + d;
}

static void loop_damp(void *arg, size_t b0, size_t b1)
{
    const damp_ctx *D = arg;
    dem_system *s = D->s;
    for (size_t b = b0; b < b1; b++) {
        damp_dof(D, &s->fx[b], &s->vx[b], s->inv_mx[b], s->mass[b]);
        damp_dof(D, &s->fy[b], &s->vy[b], s->inv_my[b], s->mass[b]);
        damp_dof(D, &s->torque[b], &s->omega[b], s->inv_I[b], s->inertia[b]);
    }
}

void dem_damp(dem_system *s, double h, dem_damp_model model, double coef, const dem_par *par)
{
    if (model == DEM_DAMP_NONE || coef == 0.0)
        return;
    damp_ctx D = {.s = s, .hh = 0.5 * h, .coef = coef, .model = model};
    dem_run(par, s->n_bodies, loop_damp, &D);
}
