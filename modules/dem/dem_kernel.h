/* dem_kernel.h — a 2-D bonded-particle DEM kernel: rigid bodies (single
 * discs or clumps of discs) joined by linear contact bonds, integrated by
 * velocity Verlet. A small static library (cardem_dem_kernel) linked into
 * the `dem` mechanics module and into tests/dem; it knows nothing of the
 * core except the cardem_tissue view it can be built from.
 *
 * Units (SI-consistent, chosen so that a cell's numbers are O(1..100)):
 *     length um, time ms, mass ng (1e-12 kg)
 *  => force    ng um / ms^2 = pN (1e-12 N)
 *     stiffness pN/um       = 1e-6 N/m (1 N/m = 1e6 pN/um)
 *     energy   pN um        = aJ (1e-18 J)
 *     areal density ng/um^2 (2-D: rho times the out-of-plane thickness)
 *     moment of inertia ng um^2, torque pN um, angular velocity rad/ms.
 * A cell (20100 um^3 at 1.06 g/cm^3 = 1.06e-3 ng/um^3) weighs 21.3 ng; the
 * module's time step (ms) is passed in as it is. Every formula below is
 * unit-free, so any consistent system works (the tests use plain numbers).
 *
 * Model (PFC 5 linear contact bond, Itasca `linearcbond`; see
 * docs/models/dem.md): a bond joins particle i of body A to particle j of
 * body B (A != B). With d = p_j - p_i, n = d/|d|, t = (-n_y, n_x), surface
 * gap g = |d| - R_i - R_j and contact point x_c = p_i + (R_i + g/2) n
 * (the middle of the overlap or gap):
 *     normal   F_n = -kn (g - g0) - c_n (v_rel . n)      (on j, along n)
 *     shear    u_s += (v_rel . t) h,  F_s = -ks u_s - c_s (v_rel . t)
 *     v_rel = v_B + w_B x (x_c - X_B) - v_A - w_A x (x_c - X_A),
 *     c = 2 beta sqrt(m_c k), m_c = m_A m_B / (m_A + m_B),
 * force F = F_n n + F_s t on j at x_c, -F on i at x_c (torques from the
 * lever arms x_c - X). g0 is the bond's rest gap. The spring parts are
 * compared with the strengths: a tension kn (g - g0) above the tensile
 * strength, or |ks u_s| above the shear strength, breaks the bond, which
 * from that step on carries no force and is reported once by
 * dem_take_broken. A bond does not resist relative rotation. m_c counts a
 * body with both translations fixed as infinitely heavy.
 *
 * Integration (velocity Verlet, PFC's leapfrog with half-step velocities):
 *     v += h/2 F/m, w += h/2 T/I;  X += h v, theta += h w;
 *     bond forces from the new positions and the half-step velocities;
 *     v += h/2 F/m, w += h/2 T/I.
 * A fixed degree of freedom keeps its velocity (zero unless set: a
 * prescribed velocity) and still drifts by it.
 *
 * Determinism: each bond is computed by one body, its owner (the body of
 * particle i), which sums its owned bonds in increasing bond order and
 * writes the other body's share to the bond's own record; each body then
 * adds the records of the bonds whose j it holds, in increasing bond order,
 * from a CSR list. Results are the same bits for any split of the parallel
 * loops and any thread count. */
#ifndef CARDEM_DEM_KERNEL_H
#define CARDEM_DEM_KERNEL_H

#include <stddef.h>
#include <stdint.h>

#include <cardem/module.h>

#ifdef __cplusplus
extern "C" {
#endif

/** Body of a parallel loop over [begin, end) (same type as cardem_range_fn). */
typedef void (*dem_range_fn)(void *arg, size_t begin, size_t end);
/** A parallel-for in the host's style (host->parallel_for fits as it is). */
typedef int (*dem_parallel_for_fn)(void *pctx, size_t n, dem_range_fn fn, void *arg);

/** How dem_step runs its loops; NULL or fn == NULL: serially. */
typedef struct {
    dem_parallel_for_fn fn;
    void *ctx;
} dem_par;

/** Degrees of freedom a body can have fixed (velocity prescribed). */
enum { DEM_FIX_X = 1, DEM_FIX_Y = 2, DEM_FIX_ROT = 4, DEM_FIX_ALL = 7 };

/** Bond states. */
enum { DEM_BOND_INTACT = 0, DEM_BOND_BROKEN = 1 };

/** Properties of a linear contact bond. */
typedef struct {
    double kn;               /**< normal stiffness, force per length (pN/um) */
    double ks;               /**< shear stiffness (pN/um) */
    double beta_n;           /**< normal critical damping ratio (1) */
    double beta_s;           /**< shear critical damping ratio (1) */
    double tensile_strength; /**< force (pN); <= 0 or INFINITY: unbreakable */
    double shear_strength;   /**< force (pN); <= 0 or INFINITY: unbreakable */
} dem_bond_props;

/** The system, structure of arrays. Read freely; write only velocities,
 *  external loads and (before dem_finalize or followed by
 *  dem_refresh_forces) positions. */
typedef struct dem_system {
    /* bodies */
    size_t n_bodies, cap_bodies;
    double *x, *y, *theta;      /**< centre of mass (um), angle (rad) */
    double *vx, *vy, *omega;    /**< um/ms, rad/ms */
    double *fx, *fy, *torque;   /**< force and torque of the last evaluation */
    double *ext_fx, *ext_fy, *ext_torque; /**< external loads, added each step */
    double *mass, *inertia;     /**< ng, ng um^2 */
    double *inv_mx, *inv_my, *inv_I; /**< inverse mass per direction, inverse inertia; 0 where fixed */
    double *inv_mc;             /**< 1/m for the damping's m_c; 0 when both translations are fixed */
    uint8_t *fixed;             /**< DEM_FIX_* flags */
    uint32_t *pstart;           /**< [n_bodies + 1] particles of body b: pstart[b] .. pstart[b+1] */
    /* particles */
    size_t n_particles, cap_particles;
    double *lx, *ly;            /**< offset from the body centre at theta = 0 (um) */
    double *px, *py;            /**< world position (um) */
    double *radius;             /**< um */
    uint32_t *pbody;            /**< body of each particle */
    /* bonds */
    size_t n_bonds, cap_bonds;
    uint32_t *bi, *bj;          /**< particles of bond b */
    uint16_t *btype;            /**< index into props */
    uint8_t *bstate;            /**< DEM_BOND_* */
    uint8_t *breported;         /**< broken and already reported */
    double *g0;                 /**< rest surface gap (um) */
    double *us;                 /**< accumulated shear displacement (um) */
    /* per-bond force records, written (and valid) only by evaluations while `records` is set: */
    double *bfn, *bfs;          /**< last normal and shear force on j (pN, + along n, t) */
    double *bfx, *bfy;          /**< last force on j (pN) */
    double *bta, *btb;          /**< last torque on body A, on body B (pN um) */
    dem_bond_props *props;      /**< bond types */
    size_t n_props, cap_props;
    /* body -> bonds (CSR, built by dem_finalize) */
    uint32_t *boff;             /**< [n_bodies + 1] */
    uint32_t *bref;             /**< 2 b + side (0: body of i, 1: body of j), increasing */
    /* The bond pass (built by dem_finalize): body b computes the bonds it
     * owns - those whose particle i is on b - in increasing order, keeps
     * its own share in ofx/ofy/otq and leaves the share of the body of j
     * in rec; dem_gather_body adds the bonds whose j is on b. */
    uint32_t *own_off;          /**< [n_bodies + 1] owned bonds of body b: own_off[b] .. own_off[b+1] ... */
    uint32_t *own_k;            /**< ... of this list; NULL when the bonds come sorted by the body of i
                                     (a tissue): then the list is the bond range itself */
    uint32_t *oth_off, *oth_k;  /**< [n_bodies + 1], [n_bonds]: bonds whose j is on body b, increasing */
    double *rec;                /**< [3 n_bonds] last force on j (x, y) and torque on the body of j */
    double *ofx, *ofy, *otq;    /**< external load plus the owned bonds' share, per body */
    int records;                /**< nonzero: the bond pass also writes bfn, bfs, bfx, bfy, bta, btb
                                     (off by default; the step does not need them) */
    int no_simd;                /**< nonzero: the bond pass in scalar code only (same bits) */
    /* The explicit step's fused pass (dem_finalize sets it up when every
     * bond's owner has a lower index than j's body and bonds are sorted by
     * owner, as a tissue's are): each body is gathered and kicked right
     * after its own bonds, from a per-thread ring of the last records, when
     * all its incoming bonds' owners are in the same pass range; the others
     * in the gather loop, from rec. Same bits either way. */
    uint32_t *minown;           /**< [n_bodies] lowest owner of a bond whose j is on b (n_bodies: none) */
    uint8_t *gdone;             /**< [n_bodies] gathered in the last fused pass */
    size_t maxlag;              /**< largest body of j minus body of i over the bonds */
    size_t ring_mask;           /**< ring size - 1 (a power of 2); 0: not fused (may be set to 0) */
    uint32_t ppb;               /**< particles per body when all bodies have the same number (then
                                     body = particle / ppb); 0 otherwise */
    int finalized;
    size_t n_broken;            /**< broken bonds so far */
    size_t n_reported;          /**< of which reported by dem_take_broken */
    double time;                /**< advanced by dem_step (ms) */
    uint64_t steps;             /**< dem_step calls */
} dem_system;

/** Critical-time-step estimate, PFC style: per body and free degree of
 *  freedom, translation sqrt(m / sum (kn + ks)), rotation
 *  sqrt(I / sum (kn (r x n)^2 + ks (r . n)^2)) with r the lever arm to the
 *  contact point, each times sqrt(1 + beta^2) - beta for the largest
 *  damping ratio beta of the body's bonds (the damped leapfrog's limit
 *  (2/omega)(sqrt(1 + beta^2) - beta) relative to the undamped 2/omega);
 *  the minimum over bodies. For equal masses it lies about sqrt 2 below
 *  the true limit (two bodies: sqrt(m/k) against sqrt(2 m/k)). */
typedef struct {
    double dt;            /**< min(dt_translation, dt_rotation) (ms); INFINITY if nothing constrains */
    double dt_translation;
    double dt_rotation;
    size_t body_translation; /**< body giving dt_translation */
    size_t body_rotation;
} dem_dt_estimate;

/* ---------------------------------------------------------------- */
/* Geometry of a clump: equal discs with centres on a line            */
/* ---------------------------------------------------------------- */

/** Area of the lens common to two discs of radius r with centres s apart
 *  (0 when s >= 2r): 2 r^2 acos(s/2r) - (s/2) sqrt(4 r^2 - s^2). */
double dem_lens_area(double r, double s);
/** Area of the union of n discs of radius r, centres on a line spaced s:
 *  n pi r^2 - (n - 1) lens(r, s), exact for every s >= 0 — a disc's
 *  intersection with its second neighbour lies inside the disc between
 *  them (distance to a point of a segment is at most that to its ends), so
 *  inclusion-exclusion stops at neighbouring pairs. */
double dem_union_area_line(unsigned n, double r, double s);
/** Exact area, centroid and polar moment of area about the centroid
 *  (int |x - c|^2 dA) of the union of n discs of radius r whose centres
 *  lie on the y axis at y = u[0] < u[1] < ... (any spacing, overlapping or
 *  not). Each point belongs to the disc of the nearest centre, so the union
 *  is cut at the bisectors into disc slices with closed-form moments. */
void dem_union_line_moments(unsigned n, const double *u, double r, double *area, double *centroid,
                            double *polar);
/** Radius r such that n discs spanning L end to end (spacing
 *  s = (L - 2r)/(n - 1)) have union area `area`; Newton safeguarded by
 *  bisection on (0, L/2]. CARDEM_OK, or CARDEM_EINVAL when no such r
 *  exists (area >= pi L^2/4, the single disc of diameter L, or n < 2 or
 *  non-positive input) or when the discs would not overlap (s > 2r). */
int dem_radius_for_area(unsigned n, double L, double area, double *r);
/** The same from the first guess r0 (e.g. the radius at the cell's last
 *  length: a few Newton steps instead of about ten from the bracket's
 *  middle); *iters (may be NULL) gets the area evaluations taken. */
int dem_radius_for_area_from(unsigned n, double L, double area, double r0, double *r, int *iters);

/* ---------------------------------------------------------------- */
/* Building a system                                                  */
/* ---------------------------------------------------------------- */

/** A new empty system; NULL when out of memory. */
dem_system *dem_create(void);
/** Free (NULL is fine). */
void dem_free(dem_system *s);

/** Add a bond type; returns its index or -1 (bad values, no memory). */
int dem_add_props(dem_system *s, const dem_bond_props *p);

/** Add a rigid body at (x, y) with mass and moment of inertia about its
 *  centre, made of n particles at local offsets (lxy[2k], lxy[2k+1]) with
 *  radii. Returns the body index or -1. */
long dem_add_body(dem_system *s, double x, double y, double mass, double inertia, unsigned n,
                  const double *lxy, const double *radii);
/** A single disc of areal density rho: mass rho pi R^2, I = m R^2/2. */
long dem_add_disc(dem_system *s, double x, double y, double radius, double rho);
/** A clump of n equal discs of radius r whose centres (world, before
 *  rotation) lie on the segment from (x0, y0) to (x1, y1), evenly spaced:
 *  centre of mass at the middle, mass rho times the exact union area,
 *  inertia rho times its polar moment. */
long dem_add_line_clump(dem_system *s, double x0, double y0, double x1, double y1, unsigned n,
                        double radius, double rho);
/** Fix degrees of freedom (DEM_FIX_*) of body b: their velocities are kept. */
void dem_fix(dem_system *s, size_t body, unsigned flags);

/** Bond particles i and j (of different bodies) with bond type `type`,
 *  rest gap = their surface gap now. Returns the bond index or -1. */
long dem_add_bond(dem_system *s, size_t i, size_t j, unsigned type);

/** Rest gaps of tissue bonds. */
typedef enum {
    DEM_REST_AT_SETUP = 0, /**< the gap at setup: the layout is stress-free */
    DEM_REST_TOUCHING = 1  /**< zero: bonds pull particles into contact (PFC's linear model) */
} dem_rest_rule;

/** A system of the tissue's clumps (body c = cell c, particle
 *  c * particles_per_cell + p, the layout of cardem_tissue) and its bonds
 *  (bond b = the tissue's bond b, type 0 = props). Clump mass and inertia
 *  from rho and the exact union. Not finalized. CARDEM_EINVAL for a tissue
 *  without clumps. */
int dem_from_tissue(const cardem_tissue *t, double rho, const dem_bond_props *props, dem_rest_rule rest,
                    dem_system **out);

/** Build the body -> bond lists and evaluate the forces at the start
 *  (no shear increment). Call once, after the last add. */
int dem_finalize(dem_system *s);
/** Recompute the forces of the current state (after moving bodies by
 *  hand); shear displacements are kept. */
void dem_refresh_forces(dem_system *s, const dem_par *par);

/* ---------------------------------------------------------------- */
/* Running                                                            */
/* ---------------------------------------------------------------- */

/* Pieces shared by the explicit and the implicit step (dem_implicit.c). */

/** Run fn over [0, n) with par (serially when par or par->fn is NULL). */
void dem_run(const dem_par *par, size_t n, dem_range_fn fn, void *arg);
/** Run fn over ntasks coarse tasks [0, ntasks), each on one thread. The
 *  host runs short loops on the calling thread (module.h: parallel_for),
 *  so each task is spread over DEM_TASK_ITEMS items of the loop it is
 *  given and run by the chunk that holds the task's first item. */
void dem_run_tasks(const dem_par *par, size_t ntasks, dem_range_fn fn, void *arg);
enum { DEM_TASK_ITEMS = 4096 };
/** Place body b's particles from its pose (x, y, theta) and their offsets. */
void dem_place_body(dem_system *s, size_t b);
/** dem_place_body for bodies [b0, b1), 8 angles at a time (the same bits). */
void dem_place_bodies(dem_system *s, size_t b0, size_t b1);
/** fx, fy, torque of body b: its share from the last bond pass (external
 *  load, then the bonds it owns in increasing order) plus the records of
 *  the bonds whose j is on b, in increasing order (the same bits on any
 *  split). */
void dem_gather_body(dem_system *s, size_t b);
/** Nonzero when the last fused bond pass summed body b's incoming records
 *  itself (dem_pass_opts.fused), so dem_gather_body must not run for it. */
static inline int dem_gathered_in_pass(const dem_system *s, size_t b)
{
    return s->ring_mask && s->gdone[b];
}

/** How the bond pass advances the shear spring. */
typedef struct {
    double h;          /**< explicit: u_s += (v_rel . t) h (0: evaluate only) */
    const double *dq[3]; /**< implicit, when dq[0] is non-NULL: u_s = us0 + du . t, du the contact's
                              rigid displacement from the step's body displacements dq[x, y, theta][body]
                              (by component, so that the vector pass loads body A's from a window) */
    const double *us0; /**< implicit: shear displacements at the start of the step */
    const double *px0, *py0; /**< implicit, when non-NULL: particle positions at the start of the step; the
                                  shear increment then takes the contact's tangent and lever arms at the
                                  middle of the step (second order; the end's are first order: a drift of
                                  5 % at 1 ms steps on M_strip, docs/performance.md). */
    int may_break;     /**< compare with the strengths and break (explicit) */
    int fused;         /**< sum each body's incoming records in the pass where all their owners are in
                            its range (from a ring in L2: fx, fy, torque set, s->gdone[b] = 1); the
                            others (gdone 0) are left to dem_gather_body. Needs dem_finalize's ring. */
} dem_pass_opts;

/** The bond pass over bodies [b0, b1): each computes the bonds it owns
 *  (geometry at the current positions, springs, dashpots at the current
 *  velocities, shear as `o` says), its own share into ofx/ofy/otq and the
 *  share of the body of j into rec (and bfn..btb while s->records). A
 *  broken bond carries nothing. Returns the bonds broken. Bodies may be
 *  split among threads in any way: each bond is written by its owner. */
size_t dem_bond_pass(dem_system *s, size_t b0, size_t b1, const dem_pass_opts *o);
/** Bonds per vector of the bond pass: 8 (AVX-512, chosen at run time) with
 *  one bond type, bonds sorted by owner, records off and no_simd unset;
 *  else 1. Either way the same bits. */
int dem_pass_vector_width(const dem_system *s);

/** Geometry of bond k at the particles' current positions: unit normal n
 *  (from particle i to j; (1, 0) when they coincide), tangent t = (-n_y,
 *  n_x), surface gap g, lever arms r_A, r_B from the bodies' centres to the
 *  contact point x_c = p_i + (R_i + g/2) n, and r x n of each (the contact
 *  lies on the line of centres, so r x n is also the particle's l x n). */
typedef struct {
    double nx, ny, tx, ty, g;
    double rax, ray, rbx, rby;
    double ran, rbn; /* r_A x n, r_B x n */
} dem_bond_geom;

static inline void dem_bond_geometry(const dem_system *s, size_t k, dem_bond_geom *G)
{
    uint32_t i = s->bi[k], j = s->bj[k], A = s->pbody[i], B = s->pbody[j];
    double dx = s->px[j] - s->px[i], dy = s->py[j] - s->py[i], d = __builtin_sqrt(dx * dx + dy * dy);
    double nx = 1.0, ny = 0.0;
    if (d > 0.0) { /* one division: n = (dx, dy) * (1 / d), as the bond pass */
        double inv = 1.0 / d;
        nx = dx * inv;
        ny = dy * inv;
    }
    G->nx = nx;
    G->ny = ny;
    G->tx = -ny;
    G->ty = nx;
    G->g = d - s->radius[i] - s->radius[j];
    double li = s->radius[i] + 0.5 * G->g, cx = s->px[i] + li * nx, cy = s->py[i] + li * ny;
    G->rax = cx - s->x[A];
    G->ray = cy - s->y[A];
    G->rbx = cx - s->x[B];
    G->rby = cy - s->y[B];
    G->ran = G->rax * ny - G->ray * nx;
    G->rbn = G->rbx * ny - G->rby * nx;
}

/** One velocity-Verlet step of h (ms). Returns the number of bonds that
 *  broke during it. */
size_t dem_step(dem_system *s, double h, const dem_par *par);
/** Body damping beside the bonds' dashpots (docs/models/dem.md, "Damping
 *  models"). */
typedef enum {
    DEM_DAMP_NONE = 0,  /**< nothing (the dashpots, if any, do the damping) */
    DEM_DAMP_LOCAL = 1, /**< Cundall's local non-viscous damping: D = -alpha |F| sign(v) per free
                             degree of freedom (PFC's `damp`; Yade's NewtonIntegrator `damping`) */
    DEM_DAMP_DRAG = 2   /**< mass-proportional background drag: D = -c m v (and -c I omega), c a rate */
} dem_damp_model;

/** Apply the body damping to the step dem_step(s, h) has just taken. Per
 *  free degree of freedom, with F the step's end force (s->fx, fy, torque)
 *  and v the velocities: local, D = -coef |F| sign(v) with the
 *  half-step velocity v_{n+1/2} (Yade's NewtonIntegrator cundallDamp1st;
 *  coef = alpha, dimensionless, 0 <= alpha < 1); drag, D = -coef m
 *  v_{n+1/2} (coef = c in 1/ms); the dashpots see the same velocity. D is added
 *  to s->fx, fy, torque, so the next step's first half kick takes it, and
 *  the velocities get its second half kick h/2 D/m now: the leapfrog sees
 *  F + D over the whole step. Leapfrog limits (derived and measured in
 *  tests/dem): local (2/omega)/sqrt(1 + alpha) (the fastest mode's force
 *  always opposes its velocity, so the damping adds alpha to the
 *  stiffness); drag (2/omega)(sqrt(1 + z^2) - z), z = c/(2 omega), as a
 *  dashpot of that ratio. Per body, so the same bits on any split. */
void dem_damp(dem_system *s, double h, dem_damp_model model, double coef, const dem_par *par);

/** Critical step estimate of the current configuration. */
dem_dt_estimate dem_critical_step(const dem_system *s);
/** Kinetic energy sum m v^2/2 + I w^2/2 (aJ). */
double dem_kinetic_energy(const dem_system *s);
/** Spring energy of intact bonds, sum kn (g - g0)^2/2 + ks u_s^2/2 (aJ). */
double dem_potential_energy(const dem_system *s);
/** Bond virial W_ab = sum over intact bonds of F_a d_b (F on j, d = p_j -
 *  p_i), W[0..3] = xx, xy, yx, yy (pN um); the mean stress of a region of
 *  area A is -W/A (tension positive). */
void dem_bond_virial(const dem_system *s, double W[4]);
/** Indices of bonds broken and not yet reported (up to cap, increasing);
 *  returns how many were written and marks them reported. */
size_t dem_take_broken(dem_system *s, uint32_t *out, size_t cap);
/** Set the shape of body b (all its particles): new local offsets and one
 *  radius for all; mass kept, inertia set to `inertia`. Rest gaps and shear
 *  displacements of its bonds are kept. */
void dem_set_shape(dem_system *s, size_t body, const double *lxy, double radius, double inertia);

#ifdef __cplusplus
}
#endif

#endif
