/* dem — the mechanics stage of the electro-mechanical cases: the tissue
 * moves as the 2-D bonded-particle DEM of dem_kernel.h (Brocklehurst et
 * al. 2017 section 2.2.1; docs/models/dem.md, "The dem module").
 *
 * Each cell of the layout is a clump of 9 discs (host->tissue()); the
 * bonds of the bonding rule join them (linear contact bonds, rest gap =
 * the layout's gap, so the laid-out tissue is force-free). Every step the
 * myofilament's sarcomere length sets each cell's length
 *     L = L0 * SL / SL_ref_um
 * at constant area (dem_radius_for_area, dem_set_shape), the DEM advances
 * by `substeps` velocity-Verlet steps, and the module writes the cell
 * centres, the cell's engineering strain (what the sac reads), the
 * paper's fibre strain and the number of bonded neighbours. The bottom
 * row is fixed in y, free in x. Bonds may break (tensile and shear
 * strengths); the neighbour graph is then rebuilt from the intact bonds
 * and republished with a new version, and gap_junction follows.
 *
 * Stiffness: kn from a target Young's modulus along the fibre, through
 * the affine estimate of the assembly's modulus over its own bonds (see
 * dem_affine_sums), ks = ks_over_kn kn. Mass: the real cell's (density
 * times the cylinder pi (w/2)^2 L0) on the 2-D clump, i.e. an areal
 * density rho * t with the effective thickness t = V_cell / A_union. */
#include <cardem/module.h>

#include "dem_implicit.h"
#include "dem_kernel.h"

#include <math.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

enum {
    P_DENSITY,
    P_E_KPA,
    P_KS_OVER_KN,
    P_KN,
    P_BETA_N,
    P_BETA_S,
    P_DAMPING,
    P_LOCAL_ALPHA,
    P_DRAG,
    P_TENSILE,
    P_SHEAR,
    P_SL_REF,
    P_SL_REST,
    P_STRAIN,
    P_SUBSTEPS,
    P_EVERY,
    P_MASS_SCALE,
    P_EQ_MS,
    P_EQ_KE,
    P_EQ_F,
    P_LOAD_TOP,
    P_MAX_SQUEEZE,
    P_STABILITY,
    P_SCHEME,
    P_RHO_INF,
    P_SOLVER,
    P_NEWTON_TOL,
    P_NEWTON_MAX,
    P_REFACTOR,
    P_PCG_RTOL,
    P_ANDERSON,
    P_COUNT
};

enum { STRAIN_CELL = 0, STRAIN_FIBRE = 1 };
enum { SCHEME_EXPLICIT = 0, SCHEME_IMPLICIT = 1 };
enum { DAMP_DASHPOT = 0, DAMP_LOCAL = 1, DAMP_DRAG = 2, DAMP_NONE = 3 };

static const cardem_param_decl params[P_COUNT] = {
    [P_DENSITY] = {"density", CARDEM_PARAM_REAL, 1.06, "g/cm^3", 0.1, 10.0,
                   "tissue density; a clump weighs density x pi (w/2)^2 L0 (21.3 ng for 100 x 16 um)", NULL},
    [P_E_KPA] = {"E_kPa", CARDEM_PARAM_REAL, 20.0, "kPa", 1e-3, 1e4,
                 "target Young's modulus of the assembly along the fibre (myocardium 10-100 kPa; "
                 "passive rat myocardium 18 kPa, Berry et al. 2006)",
                 NULL},
    [P_KS_OVER_KN] = {"ks_over_kn", CARDEM_PARAM_REAL, 0.5, "1", 0.0, 10.0,
                      "shear over normal bond stiffness", NULL},
    [P_KN] = {"kn_pN_per_um", CARDEM_PARAM_REAL, 0.0, "pN/um", 0.0, 1e9,
              "normal bond stiffness; 0: derived from E_kPa (docs/models/dem.md)", NULL},
    [P_BETA_N] = {"beta_n", CARDEM_PARAM_REAL, 0.3, "1", 0.0, 10.0,
                  "damping dashpot: normal critical damping ratio of a bond's dashpot (the tissue damps ~beta "
                  "sqrt(bonds))",
                  NULL},
    [P_BETA_S] = {"beta_s", CARDEM_PARAM_REAL, 0.3, "1", 0.0, 10.0,
                  "damping dashpot: shear critical damping ratio of a bond's dashpot", NULL},
    [P_DAMPING] = {"damping", CARDEM_PARAM_CHOICE, 0.0, "1", 0.0, 3.0,
                   "dashpot: the bonds' dashpots of ratios beta_n, beta_s (the study, section 2.2); local: "
                   "Cundall's local non-viscous damping -local_alpha |F| sign(v) per degree of freedom (PFC), no "
                   "dashpots; drag: a background drag -m drag_per_ms v, no dashpots; none: undamped "
                   "(docs/models/dem.md, \"Damping models\")",
                   "dashpot|local|drag|none"},
    [P_LOCAL_ALPHA] = {"local_alpha", CARDEM_PARAM_REAL, 0.7, "1", 0.0, 0.99,
                       "damping local: the coefficient alpha (PFC's default 0.7); amplitude times "
                       "sqrt((1 - alpha)/(1 + alpha)) every half period of any mode; critical step / sqrt(1 + alpha)",
                       NULL},
    [P_DRAG] = {"drag_per_ms", CARDEM_PARAM_REAL, 0.1, "1/ms", 0.0, 1e3,
                "damping drag: the drag rate c (force -c m v, torque -c I omega); a mode of angular frequency w "
                "is damped with ratio c / 2w (0.1: ratio 0.29 for the 37 ms mode of the full tissue)",
                NULL},
    [P_TENSILE] = {"tensile_strength_pN", CARDEM_PARAM_REAL, 0.0, "pN", 0.0, 1e12,
                   "bond breaks when its spring tension exceeds this force; 0: unbreakable", NULL},
    [P_SHEAR] = {"shear_strength_pN", CARDEM_PARAM_REAL, 0.0, "pN", 0.0, 1e12,
                 "bond breaks when its shear spring force exceeds this; 0: unbreakable", NULL},
    [P_SL_REF] = {"SL_ref_um", CARDEM_PARAM_REAL, 1.9, "um", 0.5, 5.0,
                  "sarcomere length at which a cell has the layout's length L0 (rice2008 SL_cell_rest 1.9)",
                  NULL},
    [P_SL_REST] = {"SL_rest_um", CARDEM_PARAM_REAL, 1.9, "um", 0.5, 5.0,
                   "resting sarcomere length, the zero of `strain` (as cell_strain; Rice et al. 2008 SL0 1.9)",
                   NULL},
    [P_STRAIN] = {"strain_source", CARDEM_PARAM_CHOICE, 0.0, "1", 0.0, 1.0,
                  "what `strain` is: the cell's own L / L_rest - 1, or the fibre's stretch over L_rest",
                  "cell|fibre"},
    [P_SUBSTEPS] = {"substeps", CARDEM_PARAM_INT, 1.0, "1", 1.0, 10000.0,
                    "DEM steps per mechanics step (DEM step = dt_ms / substeps)", NULL},
    [P_EVERY] = {"every_steps", CARDEM_PARAM_INT, 1.0, "1", 1.0, 100000.0,
                 "run the mechanics on every k-th electrical step, advancing k dt_ms at once (multi-rate; "
                 "positions and fibre strain hold between, the cell's own strain follows SL every step; "
                 "docs/performance.md measures the error)",
                 NULL},
    [P_MASS_SCALE] = {"mass_scale", CARDEM_PARAM_REAL, 1.0, "1", 1.0, 1e12,
                      "multiply every clump's mass and inertia (mass scaling: the critical step grows as its "
                      "square root; docs/performance.md measures the error)",
                      NULL},
    [P_EQ_MS] = {"equilibrate_ms", CARDEM_PARAM_REAL, 0.0, "ms", 0.0, 1e6,
                 "before t = 0, run the DEM at the initial lengths for at most this long, until at rest", NULL},
    [P_EQ_KE] = {"equilibrate_ke_aJ", CARDEM_PARAM_REAL, 1e-6, "aJ", 0.0, 1e6,
                 "at rest: kinetic energy per cell below this ...", NULL},
    [P_EQ_F] = {"equilibrate_force_pN", CARDEM_PARAM_REAL, 1e-2, "pN", 0.0, 1e6,
                "... and the largest unbalanced force on a cell below this", NULL},
    [P_LOAD_TOP] = {"load_top_kPa", CARDEM_PARAM_REAL, 0.0, "kPa", -1e4, 1e4,
                    "constant traction pulling the top cell of every fibre upward (stretch protocol)", NULL},
    [P_MAX_SQUEEZE] = {"max_setup_squeeze_r", CARDEM_PARAM_REAL, 0.25, "1", 0.0, 100.0,
                        "refuse to start when the initial cell shapes press any bond's particles this many "
                        "radii closer than the layout (SL(0) far from SL_ref_um: longer cells, or shorter and fatter)",
                        NULL},
    [P_STABILITY] = {"stability", CARDEM_PARAM_CHOICE, 0.0, "1", 0.0, 1.0,
                     "a DEM step above the critical step: refuse, or warn and run (for measuring the limit)",
                     "refuse|warn"},
    [P_SCHEME] = {"scheme", CARDEM_PARAM_CHOICE, 0.0, "1", 0.0, 1.0,
                  "explicit: velocity Verlet, step below the critical step (the reference); implicit: "
                  "generalized-alpha with Newton iterations, step set by accuracy (docs/models/dem.md)",
                  "explicit|implicit"},
    [P_RHO_INF] = {"rho_inf", CARDEM_PARAM_REAL, 1.0, "1", 0.0, 1.0,
                   "implicit: spectral radius at an infinite step (1: Newmark average acceleration, no numerical "
                   "damping; lower damps the modes the step does not resolve)",
                   NULL},
    [P_SOLVER] = {"solver", CARDEM_PARAM_CHOICE, 0.0, "1", 0.0, 2.0,
                  "implicit: linear solves with a CHOLMOD Cholesky factor kept for refactor_every steps, solved in "
                  "single precision on two subtrees at once (cholmod) or by CHOLMOD in double (cholmod_double), or "
                  "by block-Jacobi conjugate gradients (pcg)",
                  "cholmod|pcg|cholmod_double"},
    [P_NEWTON_TOL] = {"newton_tol_um", CARDEM_PARAM_REAL, 1e-3, "um", 1e-14, 1.0,
                      "implicit: a step has converged when the largest Newton correction (rotations times L0/2) is "
                      "below this (1e-3: on the 300 x 100 tissue at a 1 ms step positions within 1.6e-3 um and "
                      "fibre strain within 2.3e-7 of 1e-6's, with 2.35 instead of 3.47 corrections per step)",
                      NULL},
    [P_NEWTON_MAX] = {"newton_max_iter", CARDEM_PARAM_INT, 30.0, "1", 1.0, 1000.0,
                      "implicit: Newton corrections per step before the run stops with an error", NULL},
    [P_REFACTOR] = {"refactor_every", CARDEM_PARAM_INT, 100.0, "1", 1.0, 1e9,
                    "implicit, cholmod: a new factor every this many mechanics steps (counted from t = 0, so a run "
                    "restored at such a step repeats the same bits)",
                    NULL},
    [P_PCG_RTOL] = {"pcg_rtol", CARDEM_PARAM_REAL, 1e-8, "1", 1e-15, 0.1,
                    "implicit, pcg: relative residual of each linear solve", NULL},
    [P_ANDERSON] = {"anderson_m", CARDEM_PARAM_INT, 4.0, "1", 0.0, 16.0,
                    "implicit: Anderson acceleration of the Newton iteration over this many past iterates (0: "
                    "plain quasi-Newton)",
                    NULL},
};

static const cardem_field_decl fields[] = {
    {"SL", "um", CARDEM_FIELD_READ, "sarcomere length: sets the cell length L0 SL / SL_ref_um"},
    {"x", "um", CARDEM_FIELD_WRITE, "cell centre x (moving)"},
    {"y", "um", CARDEM_FIELD_WRITE, "cell centre y (moving)"},
    {"strain", "1", CARDEM_FIELD_WRITE,
     "engineering strain the sac reads: L / L_rest - 1 (strain_source cell) or the fibre's"},
    {"fibre_strain", "1", CARDEM_FIELD_WRITE,
     "distance to the next cell up the fibre over the layout's distance, minus 1 (top cell: the pair below)"},
    {"degree", "1", CARDEM_FIELD_WRITE, "cells joined to this one by at least one intact bond"},
};

typedef struct {
    const cardem_host *host;
    void *hctx;
    const cardem_tissue *t;
    size_t n, nx, ny, nb;
    unsigned np;
    dem_system *s;
    dem_implicit *imp;    /* scheme implicit */
    long refactor_every; /* implicit: mechanics steps per scheduled factorization */
    int scheme;
    int damping;          /* DAMP_* */
    dem_damp_model damp_model; /* the body damping dem_damp applies after each explicit step */
    double damp_coef;     /* local_alpha or drag_per_ms */
    dem_par par;
    double h;             /* DEM step (ms) */
    int substeps;
    long every;           /* mechanics on steps with index % every == 0 */
    double dt_e;          /* electrical step (ms) */
    double mass_scale;
    double L0, A0, rho2d; /* um, um^2, ng/um^2 */
    double thickness;     /* um */
    double L_rest;        /* um */
    double L_min, L_max;  /* solvable lengths (open interval) */
    double sl_to_L;       /* SL_ref (um); L = L0 * (SL / SL_ref) */
    int strain_src;
    double eq_ms, eq_ke, eq_f;
    double max_squeeze;   /* um */
    /* state published besides the kernel's arrays */
    double *L_cur;        /* [n] length the clump has */
    double *r_cur;        /* [n] its disc radius (r0 at the layout, else r(L)) */
    double *d_ref;        /* [n] reference distance to the next cell up the fibre (the pair below for the top) */
    double *broken_d;     /* [nb] 0/1 */
    /* graph */
    uint32_t *g_off, *g_nb;
    cardem_graph graph;
    /* fields */
    const double *SL;
    /* the fields written: x, y (cell centres, um), strain (what the sac
     * reads), fibre_strain, degree */
    double *x_out_um, *y_out_um, *sac_strain, *fibre_strain, *degree;
    /* per-step scratch */
    atomic_size_t bad;    /* 1 + first failing cell seen (any), 0: none */
    uint8_t *flag;        /* [n] 1: this cell failed */
} dem_inst;

/* ---------------------------------------------------------------- */
/* Geometry and derived parameters                                    */
/* ---------------------------------------------------------------- */

/* Local offsets of the n particles of a clump of length L and radius r,
 * centres on the local y axis spanning L end to end, and the clump's
 * polar moment of area about its centre. */
static double clump_shape(unsigned np, double L, double r, double *lxy)
{
    double u[256], sp = (L - 2.0 * r) / (double)(np - 1), A, c, J;
    for (unsigned p = 0; p < np; p++) {
        u[p] = ((double)p - 0.5 * (double)(np - 1)) * sp;
        lxy[2 * p] = 0.0;
        lxy[2 * p + 1] = u[p];
    }
    dem_union_line_moments(np, u, r, &A, &c, &J);
    return J;
}

/* Affine sums of the layout's bonds: under a uniform stretch eps along
 * the fibre (y) the rigid cells move by eps y_c, a bond's contact opens by
 * eps dy_c along the fibre (dy_c: difference of its cells' centres), and
 * its energy is eps^2 dy_c^2 (kn n_y^2 + ks n_x^2) / 2. Hence
 *     E_affine = (kn S_n + ks S_s) / V,  S_n = sum dy_c^2 n_y^2,
 *     S_s = sum dy_c^2 n_x^2,  V = cells_x w cells_y L0 t.              */
static void dem_affine_sums(const cardem_tissue *t, double *Sn, double *Ss)
{
    double half = 0.5 * (double)(t->particles_per_cell - 1);
    *Sn = *Ss = 0.0;
    for (size_t b = 0; b < t->n_bonds; b++) {
        uint32_t A = t->bond_cell[2 * b], B = t->bond_cell[2 * b + 1];
        double yi = t->y_um[A] + ((double)t->bond_particle[2 * b] - half) * t->particle_spacing_um;
        double yj = t->y_um[B] + ((double)t->bond_particle[2 * b + 1] - half) * t->particle_spacing_um;
        double dx = t->x_um[B] - t->x_um[A], dy = yj - yi, d = hypot(dx, dy);
        double nx = d > 0 ? dx / d : 0.0, ny = d > 0 ? dy / d : 1.0, dyc = t->y_um[B] - t->y_um[A];
        *Sn += dyc * dyc * ny * ny;
        *Ss += dyc * dyc * nx * nx;
    }
}

/* Critical step of the damped bonded network. The kernel's estimate
 * (dem_critical_step) damps with the largest bond ratio beta; but a body
 * held by N bonds, each with a dashpot of ratio beta, is damped N times
 * over, with a ratio of about beta sqrt(N) in its fastest mode — and the
 * leapfrog's limit falls with that ratio. Per body and free degree of
 * freedom (translation; rotation alike with I, lever arms), the fastest
 * mode with every neighbour moving the other way (Gershgorin's bound):
 *     omega^2 = 2 sum k / m,   zeta = sum c / (m omega),
 *     h_c = (2 / omega) (sqrt(1 + zeta^2) - zeta),
 * with c = 2 beta sqrt(m_c k) of each spring. Undamped this is the exact
 * limit of a body between two fixed walls; with zeta it is the kernel's
 * two-body damped limit. The body damping models (dem_damp, no dashpots):
 * drag c adds c / 2w to zeta; local damping alpha divides h_c by
 * sqrt(1 + alpha) (docs/models/dem.md, "Damping models"). */
typedef struct {
    double dt;
    size_t body;
    int rotation;
} dem_step_limit;

static dem_step_limit damped_critical_step(const dem_system *s, int damping, double alpha, double drag)
{
    dem_step_limit L = {.dt = INFINITY};
    size_t nb = s->n_bodies;
    double *acc = calloc(4 * nb + 1, sizeof *acc); /* sum k, sum c, sum k_rot, sum c_rot */
    if (!acc)
        return L;
    for (size_t k = 0; k < s->n_bonds; k++) {
        if (s->bstate[k] != DEM_BOND_INTACT)
            continue;
        const dem_bond_props *P = &s->props[s->btype[k]];
        uint32_t i = s->bi[k], j = s->bj[k], A = s->pbody[i], B = s->pbody[j];
        double im = s->inv_mc[A] + s->inv_mc[B], mc = im > 0.0 ? 1.0 / im : 0.0;
        double cn = 2.0 * P->beta_n * sqrt(mc * P->kn), cs = 2.0 * P->beta_s * sqrt(mc * P->ks);
        double dx = s->px[j] - s->px[i], dy = s->py[j] - s->py[i], d = hypot(dx, dy);
        double nx = d > 0.0 ? dx / d : 1.0, ny = d > 0.0 ? dy / d : 0.0;
        double li = s->radius[i] + 0.5 * (d - s->radius[i] - s->radius[j]);
        double cx = s->px[i] + li * nx, cy = s->py[i] + li * ny;
        uint32_t bodies[2] = {A, B};
        for (int side = 0; side < 2; side++) {
            uint32_t b = bodies[side];
            double rx = cx - s->x[b], ry = cy - s->y[b];
            double cr = rx * ny - ry * nx, dt = rx * nx + ry * ny;
            acc[4 * b] += P->kn + P->ks;
            acc[4 * b + 1] += cn + cs;
            acc[4 * b + 2] += P->kn * cr * cr + P->ks * dt * dt;
            acc[4 * b + 3] += cn * cr * cr + cs * dt * dt;
        }
    }
    for (size_t b = 0; b < nb; b++) {
        for (int rot = 0; rot < 2; rot++) {
            double inert = rot ? s->inertia[b] : s->mass[b], K = acc[4 * b + 2 * rot], C = acc[4 * b + 2 * rot + 1];
            int free_dof = rot ? !(s->fixed[b] & DEM_FIX_ROT)
                               : (s->fixed[b] & (DEM_FIX_X | DEM_FIX_Y)) != (DEM_FIX_X | DEM_FIX_Y);
            if (!free_dof || !(K > 0.0) || !(inert > 0.0))
                continue;
            double w = sqrt(2.0 * K / inert), z = C / (inert * w);
            if (damping == DAMP_DRAG) /* a rate c per unit mass: ratio c / 2w in every mode */
                z += drag / (2.0 * w);
            double dt = (2.0 / w) * (sqrt(1.0 + z * z) - z);
            if (damping == DAMP_LOCAL) /* the fastest mode's stiffness is k (1 + alpha) */
                dt /= sqrt(1.0 + alpha);
            if (dt < L.dt) {
                L.dt = dt;
                L.body = b;
                L.rotation = rot;
            }
        }
    }
    free(acc);
    return L;
}

/* ---------------------------------------------------------------- */
/* Graph from the intact bonds                                        */
/* ---------------------------------------------------------------- */

static int cmp_u32(const void *a, const void *b)
{
    uint32_t x = *(const uint32_t *)a, y = *(const uint32_t *)b;
    return (x > y) - (x < y);
}

/* Rebuild the CSR graph of cells joined by >= 1 intact bond. */
static int rebuild_graph(dem_inst *m)
{
    size_t n = m->n, nb = m->nb;
    uint32_t *cnt = calloc(n + 1, sizeof *cnt);
    uint32_t *tmp = malloc((2 * nb + 1) * sizeof *tmp);
    if (!cnt || !tmp) {
        free(cnt);
        free(tmp);
        return CARDEM_ENOMEM;
    }
    const uint32_t *bc = m->t->bond_cell;
    for (size_t b = 0; b < nb; b++)
        if (m->s->bstate[b] == DEM_BOND_INTACT) {
            cnt[bc[2 * b] + 1]++;
            cnt[bc[2 * b + 1] + 1]++;
        }
    for (size_t c = 0; c < n; c++)
        cnt[c + 1] += cnt[c];
    uint32_t *fill = malloc((n + 1) * sizeof *fill);
    if (!fill) {
        free(cnt);
        free(tmp);
        return CARDEM_ENOMEM;
    }
    memcpy(fill, cnt, (n + 1) * sizeof *fill);
    for (size_t b = 0; b < nb; b++)
        if (m->s->bstate[b] == DEM_BOND_INTACT) {
            uint32_t A = bc[2 * b], B = bc[2 * b + 1];
            tmp[fill[A]++] = B;
            tmp[fill[B]++] = A;
        }
    free(fill);
    /* sort and deduplicate each row, compacting in place */
    size_t w = 0, maxdeg = 0;
    for (size_t c = 0; c < n; c++) {
        uint32_t b0 = cnt[c], b1 = cnt[c + 1];
        qsort(tmp + b0, b1 - b0, sizeof *tmp, cmp_u32);
        size_t row0 = w;
        for (uint32_t e = b0; e < b1; e++)
            if (e == b0 || tmp[e] != tmp[e - 1])
                tmp[w++] = tmp[e];
        m->g_off[c] = (uint32_t)row0;
        if (w - row0 > maxdeg)
            maxdeg = w - row0;
    }
    m->g_off[n] = (uint32_t)w;
    memcpy(m->g_nb, tmp, w * sizeof *tmp);
    free(tmp);
    free(cnt);
    m->graph.n_cells = n;
    m->graph.offsets = m->g_off;
    m->graph.neighbours = m->g_nb;
    m->graph.max_degree = maxdeg;
    m->graph.version++;
    return CARDEM_OK;
}

/* ---------------------------------------------------------------- */
/* Create / destroy                                                   */
/* ---------------------------------------------------------------- */

static void put_shape(dem_inst *m, size_t c, double L, double r);

static void dem_destroy(void *inst)
{
    dem_inst *m = inst;
    if (!m)
        return;
    if (m->imp) {
        const dem_implicit_stats *st = dem_implicit_get_stats(m->imp);
        if (st->steps > 0)
            m->host->log(m->hctx, CARDEM_LOG_DEBUG, /* shown by --verbose, also with --quiet */
                         "implicit: %ld steps, %ld Newton corrections (%.2f per step, at most %d), %ld "
                         "factorizations (%.3g entries), %ld PCG iterations; wall s: ordering %.3g, assemble %.3g, "
                         "factor %.3g, solve %.3g, residual %.3g",
                         st->steps, st->newton_total, (double)st->newton_total / (double)st->steps, st->newton_max,
                         st->factorizations, st->nnz_factor, st->pcg_total, st->t_analyze_s, st->t_assemble_s,
                         st->t_factor_s,
                         st->t_solve_s, st->t_residual_s);
        dem_implicit_free(m->imp);
    }
    dem_free(m->s);
    free(m->L_cur);
    free(m->r_cur);
    free(m->d_ref);
    free(m->broken_d);
    free(m->g_off);
    free(m->g_nb);
    free(m->flag);
    free(m);
}

static int dem_create_op(const cardem_module_ctx *ctx, void **out)
{
    const cardem_host *H = ctx->host;
    void *hc = ctx->hctx;
    const cardem_tissue *t = H->tissue(hc);
    const double *v = ctx->params;
    if (ctx->n_cells != ctx->n_cells_total)
        return H->error(hc, CARDEM_EINVAL,
                        "covers %zu of the %zu cells; the tissue's mechanics must cover all cells "
                        "(remove its population)",
                        ctx->n_cells, ctx->n_cells_total);
    if (!t || t->layout == CARDEM_LAYOUT_CELLS || t->particles_per_cell < 2 || t->particles_per_cell > 256)
        return H->error(hc, CARDEM_EINVAL,
                        "needs a tissue of clumps (tissue layout grid or fibres, particles_per_cell 2..256); "
                        "isolated cells take mechanics: cell_strain");
    dem_inst *m = calloc(1, sizeof *m);
    if (!m)
        return H->error(hc, CARDEM_ENOMEM, "out of memory");
    m->host = H;
    m->hctx = hc;
    m->t = t;
    m->n = t->n_cells;
    m->nx = t->cells_x;
    m->ny = t->cells_y;
    m->nb = t->n_bonds;
    m->np = t->particles_per_cell;
    m->substeps = (int)v[P_SUBSTEPS];
    m->every = (long)v[P_EVERY];
    m->dt_e = ctx->dt_ms;
    m->h = ctx->dt_ms * (double)m->every / (double)m->substeps;
    m->mass_scale = v[P_MASS_SCALE];
    m->L0 = t->cell_length_um;
    m->sl_to_L = v[P_SL_REF]; /* L = L0 (SL / SL_ref): exactly L0 at SL_ref */
    m->L_rest = m->L0 * (v[P_SL_REST] / v[P_SL_REF]); /* exactly L0 when equal */
    m->strain_src = (int)v[P_STRAIN];
    m->eq_ms = v[P_EQ_MS];
    m->eq_ke = v[P_EQ_KE];
    m->eq_f = v[P_EQ_F];
    double r0 = t->particle_radius_um;
    m->max_squeeze = v[P_MAX_SQUEEZE] * r0;
    m->A0 = dem_union_area_line(m->np, r0, t->particle_spacing_um);
    /* 3-D cell volume on the 2-D clump: effective thickness V / A */
    double V_cell = M_PI * 0.25 * t->cell_width_um * t->cell_width_um * m->L0;
    m->thickness = V_cell / m->A0;
    double rho3 = v[P_DENSITY] * 1e-3; /* g/cm^3 -> ng/um^3 */
    m->rho2d = rho3 * m->thickness * m->mass_scale; /* mass scaling: mass and inertia alike */
    /* solvable lengths: pi L^2 / 4 > A0, and the discs still overlap */
    m->L_min = sqrt(4.0 * m->A0 / M_PI);
    m->L_max = 2.0 * (double)m->np * sqrt(m->A0 / ((double)m->np * M_PI)); /* n pi r^2 = A0, L = 2 n r */

    m->damping = (int)v[P_DAMPING];
    if (m->damping != DAMP_DASHPOT && (v[P_BETA_N] != params[P_BETA_N].default_value ||
                                       v[P_BETA_S] != params[P_BETA_S].default_value)) {
        static const char *name[4] = {"dashpot", "local", "drag", "none"};
        int d = m->damping;
        dem_destroy(m);
        return H->error(hc, CARDEM_EINVAL,
                        "beta_n and beta_s are the bond dashpots' ratios, which damping %s turns off: remove them or "
                        "set damping dashpot",
                        name[d]);
    }
    m->damp_model = m->damping == DAMP_LOCAL  ? DEM_DAMP_LOCAL
                    : m->damping == DAMP_DRAG ? DEM_DAMP_DRAG
                                              : DEM_DAMP_NONE;
    m->damp_coef = m->damping == DAMP_LOCAL ? v[P_LOCAL_ALPHA] : m->damping == DAMP_DRAG ? v[P_DRAG] : 0.0;
    double beta_n = m->damping == DAMP_DASHPOT ? v[P_BETA_N] : 0.0;
    double beta_s = m->damping == DAMP_DASHPOT ? v[P_BETA_S] : 0.0;
    double kn = v[P_KN], ratio = v[P_KS_OVER_KN];
    double Sn = 0.0, Ss = 0.0;
    dem_affine_sums(t, &Sn, &Ss);
    if (!(kn > 0.0)) {
        double Vt = (double)m->nx * t->cell_width_um * (double)m->ny * m->L0 * m->thickness;
        double denom = Sn + ratio * Ss;
        if (!(denom > 0.0)) {
            size_t ny = m->ny;
            dem_destroy(m);
            return H->error(hc, CARDEM_EINVAL,
                            "the tissue has no bond that resists a stretch along the fibre (cells_y %zu); "
                            "give kn_pN_per_um",
                            ny);
        }
        kn = v[P_E_KPA] * 1e3 * Vt / denom; /* kPa -> pN/um^2 */
    }
    dem_bond_props props = {.kn = kn,
                            .ks = ratio * kn,
                            .beta_n = beta_n,
                            .beta_s = beta_s,
                            .tensile_strength = v[P_TENSILE],
                            .shear_strength = v[P_SHEAR]};
    int rc = dem_from_tissue(t, m->rho2d, &props, DEM_REST_AT_SETUP, &m->s);
    if (rc) {
        dem_destroy(m);
        return H->error(hc, rc, "cannot build the DEM from the tissue (%s)",
                        rc == CARDEM_ENOMEM ? "out of memory" : "bad tissue geometry");
    }
    m->L_cur = malloc(m->n * sizeof *m->L_cur);
    m->r_cur = malloc(m->n * sizeof *m->r_cur);
    if (!m->L_cur || !m->r_cur) {
        dem_destroy(m);
        return H->error(hc, CARDEM_ENOMEM, "out of memory");
    }
    /* Every clump in the canonical shape of (L0, r0) (the layout's up to
     * round-off), and the rest gaps taken again with the bond loop's own
     * expression: the laid-out tissue is exactly force-free, and any
     * shape is a function of (L, r) alone (restore). */
    for (size_t c = 0; c < m->n; c++)
        put_shape(m, c, m->L0, r0);
    for (size_t b = 0; b < m->nb; b++) {
        dem_system *s = m->s;
        uint32_t i = s->bi[b], j = s->bj[b];
        double dx = s->px[j] - s->px[i], dy = s->py[j] - s->py[i];
        s->g0[b] = sqrt(dx * dx + dy * dy) - s->radius[i] - s->radius[j];
    }
    for (size_t c = 0; c < m->nx && c < m->n; c++)
        dem_fix(m->s, c, DEM_FIX_Y); /* bottom row: fixed in y, free in x */
    double load = v[P_LOAD_TOP] * 1e3 * t->cell_width_um * m->thickness; /* pN per top cell */
    if (load != 0.0)
        for (size_t c = (m->ny - 1) * m->nx; c < m->n; c++)
            m->s->ext_fy[c] = load;
    if ((rc = dem_finalize(m->s))) {
        dem_destroy(m);
        return H->error(hc, rc, "out of memory");
    }
    m->scheme = (int)v[P_SCHEME];
    dem_step_limit e = damped_critical_step(m->s, m->damping, v[P_LOCAL_ALPHA], v[P_DRAG]);
    if (m->scheme == SCHEME_IMPLICIT && m->damping == DAMP_LOCAL) {
        dem_destroy(m);
        return H->error(hc, CARDEM_EINVAL,
                        "damping local (|F| sign(v)) is not smooth, and the implicit scheme's Newton iteration needs "
                        "a differentiable force: use damping dashpot or drag with scheme implicit, or scheme "
                        "explicit");
    }
    if (m->scheme == SCHEME_IMPLICIT && m->substeps != 1) {
        int sub = m->substeps;
        dem_destroy(m);
        return H->error(hc, CARDEM_EINVAL,
                        "scheme implicit takes one step per mechanics step (substeps %d given): set substeps 1 and "
                        "the step with every_steps (step = dt_ms x every_steps)",
                        sub);
    }
    if (m->scheme == SCHEME_IMPLICIT) {
        dem_implicit_opts io = dem_implicit_defaults();
        io.rho_inf = v[P_RHO_INF];
        io.solver = (int)v[P_SOLVER] == 1 ? DEM_SOLVE_PCG
                    : (int)v[P_SOLVER] == 2 ? DEM_SOLVE_CHOLMOD_DOUBLE
                                            : DEM_SOLVE_CHOLMOD;
        io.tol_um = v[P_NEWTON_TOL];
        io.lever_um = 0.5 * m->L0;
        io.max_iter = (int)v[P_NEWTON_MAX];
        io.refactor_every = m->refactor_every = (long)v[P_REFACTOR];
        io.pcg_rtol = v[P_PCG_RTOL];
        io.anderson_m = (int)v[P_ANDERSON];
        io.drag_per_ms = m->damping == DAMP_DRAG ? v[P_DRAG] : 0.0;
        char why[256] = "";
        if ((rc = dem_implicit_create(m->s, &io, &m->imp, why, sizeof why))) {
            dem_destroy(m);
            return H->error(hc, rc, "implicit mechanics: %s", why);
        }
        if (io.solver != DEM_SOLVE_PCG) {
            char blas[512];
            H->log(hc, CARDEM_LOG_INFO, "implicit: CHOLMOD factors with the BLAS %s",
                   dem_implicit_blas(blas, sizeof blas));
        }
    } else if (m->h > e.dt && v[P_STABILITY] != 0.0)
        H->log(hc, CARDEM_LOG_WARN, "DEM step %g ms exceeds the critical step estimate %.4g ms; running anyway "
               "(stability: warn)", m->h, e.dt);
    else if (m->h > e.dt) {
        int rot = e.rotation;
        size_t body = e.body;
        double dt = e.dt, mass = m->s->mass[body], h = m->h;
        long every = m->every;
        int substeps = m->substeps;
        dem_destroy(m);
        return H->error(hc, CARDEM_EUNSTABLE,
                        "DEM step %g ms (dt_ms %g x every_steps %ld / substeps %d) exceeds the critical step %.4g "
                        "ms (%s of cell %zu: kn %.4g pN/um, mass %.4g ng); lower time.dt_ms, every_steps or "
                        "E_kPa, or raise substeps or mass_scale",
                        h, ctx->dt_ms, every, substeps, dt, rot ? "rotation" : "translation", body, kn, mass);
    }
    m->d_ref = malloc(m->n * sizeof *m->d_ref);
    if (m->d_ref)
        for (size_t c = 0; c < m->n; c++) {
            size_t lo = c, hi = c + m->nx;
            if (m->ny < 2) {
                m->d_ref[c] = 1.0;
                continue;
            }
            if (c / m->nx + 1 == m->ny) {
                lo = c - m->nx;
                hi = c;
            }
            /* the DEM's own centres (the layout's up to round-off): 0 at rest, exactly */
            m->d_ref[c] = hypot(m->s->x[hi] - m->s->x[lo], m->s->y[hi] - m->s->y[lo]);
        }
    m->broken_d = calloc(m->nb ? m->nb : 1, sizeof *m->broken_d);
    m->g_off = calloc(m->n + 1, sizeof *m->g_off);
    m->g_nb = malloc((2 * m->nb + 1) * sizeof *m->g_nb);
    m->flag = calloc(m->n, 1);
    if (!m->d_ref || !m->broken_d || !m->g_off || !m->g_nb || !m->flag) {
        dem_destroy(m);
        return H->error(hc, CARDEM_ENOMEM, "out of memory");
    }
    m->graph.version = 0;
    if ((rc = rebuild_graph(m))) {
        dem_destroy(m);
        return H->error(hc, rc, "out of memory");
    }
    /* Small systems run serially: a parallel region per loop and substep
     * costs more than it saves below some 10^4 bonds (the bits are the
     * same either way: the kernel's loops do not depend on the split). */
    if (m->nb >= 16384) {
        m->par.fn = (dem_parallel_for_fn)H->parallel_for;
        m->par.ctx = hc;
    }
    char damp_text[128];
    if (m->damping == DAMP_DASHPOT)
        snprintf(damp_text, sizeof damp_text, "bond dashpots beta_n %g, beta_s %g", beta_n, beta_s);
    else if (m->damping == DAMP_LOCAL)
        snprintf(damp_text, sizeof damp_text, "local (Cundall) alpha %g, no dashpots", m->damp_coef);
    else if (m->damping == DAMP_DRAG)
        snprintf(damp_text, sizeof damp_text, "drag %g /ms, no dashpots", m->damp_coef);
    else
        snprintf(damp_text, sizeof damp_text, "none");
    H->log(hc, CARDEM_LOG_INFO,
           "DEM: %zu clumps, %zu bonds; kn %.4g pN/um, ks %.4g pN/um (E %g kPa along the fibre, affine), "
           "cell mass %.4g ng (run with x %g mass scaling; thickness %.4g um); damping %s; critical step %.4g ms "
           "(%s, cell %zu), %s DEM step %g ms, every %ld electrical step(s)",
           m->n, m->nb, kn, ratio * kn, v[P_E_KPA], m->s->mass[0] / m->mass_scale, m->mass_scale, m->thickness,
           damp_text, e.dt, e.rotation ? "rotation" : "translation", e.body,
           m->scheme == SCHEME_IMPLICIT ? "implicit" : "explicit", m->h, m->every);
    if ((rc = H->publish_graph(hc, &m->graph))) {
        dem_destroy(m);
        return rc;
    }
    *out = m;
    return CARDEM_OK;
}

/* ---------------------------------------------------------------- */
/* Shapes from SL, fields                                             */
/* ---------------------------------------------------------------- */

/* The clump of cell c at length L and radius r: a function of (L, r)
 * alone, so a restored run rebuilds the same bits. */
static void put_shape(dem_inst *m, size_t c, double L, double r)
{
    double lxy[512];
    double J = clump_shape(m->np, L, r, lxy);
    dem_set_shape(m->s, c, lxy, r, m->rho2d * J);
    m->L_cur[c] = L;
    m->r_cur[c] = r;
}

static int set_length(dem_inst *m, size_t c, double L)
{
    double r;
    if (dem_radius_for_area_from(m->np, L, m->A0, m->r_cur[c], &r, NULL) != CARDEM_OK)
        return CARDEM_EINVAL;
    put_shape(m, c, L, r);
    return CARDEM_OK;
}

static void shapes_range(void *arg, size_t b, size_t e)
{
    dem_inst *m = arg;
    for (size_t c = b; c < e; c++) {
        double L = m->L0 * (m->SL[c] / m->sl_to_L);
        if (L == m->L_cur[c])
            continue;
        if (!isfinite(L) || set_length(m, c, L)) {
            m->flag[c] = 1;
            atomic_store_explicit(&m->bad, 1, memory_order_relaxed);
        }
    }
}

static size_t first_flag(dem_inst *m)
{
    for (size_t c = 0; c < m->n; c++)
        if (m->flag[c])
            return c;
    return m->n;
}

static int apply_shapes(dem_inst *m, double t_ms)
{
    atomic_store(&m->bad, 0);
    int rc = m->host->parallel_for(m->hctx, m->n, shapes_range, m);
    if (rc)
        return rc;
    if (atomic_load(&m->bad)) {
        size_t c = first_flag(m);
        return m->host->error(m->hctx, CARDEM_EINVAL,
                              "cell %zu at t = %g ms: SL = %g um gives the cell length %g um, outside (%.4g, %.4g) "
                              "um where %u discs keep the cell's area %.5g um^2; check the myofilament's SL and "
                              "SL_ref_um",
                              c, t_ms, m->SL[c], m->L0 * (m->SL[c] / m->sl_to_L), m->L_min, m->L_max, m->np, m->A0);
    }
    return CARDEM_OK;
}

static void fields_range(void *arg, size_t b, size_t e)
{
    dem_inst *m = arg;
    const dem_system *s = m->s;
    for (size_t c = b; c < e; c++) {
        double x = s->x[c], y = s->y[c];
        m->x_out_um[c] = x;
        m->y_out_um[c] = y;
        if (!isfinite(x) || !isfinite(y) || !isfinite(s->theta[c])) {
            m->flag[c] = 1;
            atomic_store_explicit(&m->bad, 1, memory_order_relaxed);
        }
        double fs = 0.0;
        if (m->ny > 1) {
            size_t lo = c, hi = c + m->nx;
            if (c / m->nx + 1 == m->ny) {
                lo = c - m->nx;
                hi = c;
            }
            fs = hypot(s->x[hi] - s->x[lo], s->y[hi] - s->y[lo]) / m->d_ref[c] - 1.0;
        }
        m->fibre_strain[c] = fs;
        m->sac_strain[c] = m->strain_src == STRAIN_CELL ? m->L_cur[c] / m->L_rest - 1.0
                                                     : (1.0 + fs) * m->L0 / m->L_rest - 1.0;
        m->degree[c] = (double)(m->g_off[c + 1] - m->g_off[c]);
    }
}

static int write_fields(dem_inst *m, double t_ms)
{
    atomic_store(&m->bad, 0);
    int rc = m->host->parallel_for(m->hctx, m->n, fields_range, m);
    if (rc)
        return rc;
    if (atomic_load(&m->bad)) {
        size_t c = first_flag(m);
        return m->host->error(m->hctx, CARDEM_ENUMERIC,
                              "cell %zu at t = %g ms: position (%g, %g) um, angle %g rad is not finite; the DEM "
                              "blew up: lower time.dt_ms or raise substeps, or check SL",
                              c, t_ms, m->s->x[c], m->s->y[c], m->s->theta[c]);
    }
    return CARDEM_OK;
}

/* After bonds broke: flags, graph, log. */
static int bonds_broke(dem_inst *m, double t_ms)
{
    uint32_t buf[64];
    size_t got, total = 0, first = SIZE_MAX;
    while ((got = dem_take_broken(m->s, buf, 64)) > 0) {
        for (size_t k = 0; k < got; k++) {
            m->broken_d[buf[k]] = 1.0;
            if (buf[k] < first)
                first = buf[k];
        }
        total += got;
    }
    if (!total)
        return CARDEM_OK;
    int rc = rebuild_graph(m);
    if (rc)
        return m->host->error(m->hctx, rc, "out of memory rebuilding the neighbour graph");
    m->host->log(m->hctx, CARDEM_LOG_INFO,
                 "t = %g ms: %zu bond(s) broke (first: bond %zu, cells %u-%u; %zu broken in all); neighbour "
                 "graph republished, version %llu, max degree %zu",
                 t_ms, total, first, m->t->bond_cell[2 * first], m->t->bond_cell[2 * first + 1], m->s->n_broken,
                 (unsigned long long)m->graph.version, m->graph.max_degree);
    return CARDEM_OK;
}

/* Largest unbalanced force on a free degree of freedom of a cell (pN). */
static double max_unbalanced(const dem_system *s)
{
    double f = 0.0;
    for (size_t b = 0; b < s->n_bodies; b++) {
        double fx = s->inv_mx[b] > 0 ? fabs(s->fx[b]) : 0.0, fy = s->inv_my[b] > 0 ? fabs(s->fy[b]) : 0.0;
        f = fmax(f, fmax(fx, fy));
    }
    return f;
}

static int equilibrate(dem_inst *m)
{
    double KE = 0.0, F = max_unbalanced(m->s), T = 0.0;
    long steps = 0;
    if (F <= m->eq_f) {
        m->host->log(m->hctx, CARDEM_LOG_INFO,
                     "equilibration: at rest from the start (largest unbalanced force %.3g pN <= %g pN, "
                     "kinetic energy 0)",
                     F, m->eq_f);
        return CARDEM_OK;
    }
    while (T < m->eq_ms) {
        if (m->imp) {
            long got = dem_implicit_step(m->imp, m->s, m->h, steps, &m->par);
            if (got < 0)
                return m->host->error(m->hctx, (int)got, "equilibration, implicit step %ld: %s", steps,
                                      dem_implicit_why(m->imp));
        } else {
            dem_step(m->s, m->h, &m->par);
            dem_damp(m->s, m->h, m->damp_model, m->damp_coef, &m->par);
        }
        T += m->h;
        steps++;
        KE = dem_kinetic_energy(m->s) / (double)m->n;
        F = max_unbalanced(m->s);
        if (!isfinite(KE))
            break;
        if (KE < m->eq_ke && F < m->eq_f)
            break;
    }
    int rc = bonds_broke(m, 0.0);
    if (rc)
        return rc;
    m->s->time = 0.0;
    if (!isfinite(KE))
        return m->host->error(m->hctx, CARDEM_ENUMERIC,
                              "equilibration blew up after %ld steps (%g ms); lower time.dt_ms or raise substeps",
                              steps, T);
    int ok = KE < m->eq_ke && F < m->eq_f;
    m->host->log(m->hctx, ok ? CARDEM_LOG_INFO : CARDEM_LOG_WARN,
                 "equilibration %s after %.6g ms (%ld DEM steps): kinetic energy %.3g aJ per cell (criterion < "
                 "%g), largest unbalanced force %.3g pN (criterion < %g)%s",
                 ok ? "reached rest" : "stopped at equilibrate_ms", T, steps, KE, m->eq_ke, F, m->eq_f,
                 ok ? "" : "; raise equilibrate_ms");
    return CARDEM_OK;
}

/* The initial shapes against the layout: a cell longer than its slot
 * (SL(0) above SL_ref_um) pushes its end particles into the next cell's;
 * a shorter one keeps its area with fatter discs, which press into the
 * next fibre's. Either way the bonds there start compressed. A little is a
 * load the DEM resolves in its first steps (or in the equilibration); a
 * lot is a pipeline that lays the tissue out at the wrong SL. */
static int check_setup_squeeze(dem_inst *m)
{
    const dem_system *s = m->s;
    double worst = 0.0;
    size_t wb = 0;
    for (size_t b = 0; b < m->nb; b++) {
        uint32_t i = s->bi[b], j = s->bj[b];
        double g = hypot(s->px[j] - s->px[i], s->py[j] - s->py[i]) - s->radius[i] - s->radius[j];
        if (s->g0[b] - g > worst) {
            worst = s->g0[b] - g;
            wb = b;
        }
    }
    if (worst <= m->max_squeeze)
        return CARDEM_OK;
    uint32_t A = m->t->bond_cell[2 * wb], B = m->t->bond_cell[2 * wb + 1];
    return m->host->error(m->hctx, CARDEM_EINVAL,
                          "at t = 0 the cell shapes differ from the layout: bond %zu (cells %u-%u) is pressed %.4g "
                          "um closer than laid out (limit max_setup_squeeze_r %g r = %.4g um); cell %u has SL %g um: "
                          "length %.5g um, disc radius %.4g um, against %.5g um and %.4g um at SL_ref_um %g; set "
                          "SL_ref_um to the initial SL",
                          wb, A, B, worst, m->max_squeeze / m->t->particle_radius_um, m->max_squeeze, A, m->SL[A],
                          m->L_cur[A], m->r_cur[A], m->L0, m->t->particle_radius_um, m->sl_to_L);
}

static int dem_init(void *inst)
{
    dem_inst *m = inst;
    const cardem_host *H = m->host;
    m->SL = H->field_in(m->hctx, "SL");
    m->x_out_um = H->field_out(m->hctx, "x");
    m->y_out_um = H->field_out(m->hctx, "y");
    m->sac_strain = H->field_out(m->hctx, "strain");
    m->fibre_strain = H->field_out(m->hctx, "fibre_strain");
    m->degree = H->field_out(m->hctx, "degree");
    if (!m->SL || !m->x_out_um || !m->y_out_um || !m->sac_strain || !m->fibre_strain || !m->degree)
        return CARDEM_ELINK;
    int rc = apply_shapes(m, 0.0);
    if (rc)
        return rc;
    if ((rc = check_setup_squeeze(m)))
        return rc;
    if (m->eq_ms > 0.0) {
        dem_refresh_forces(m->s, &m->par);
        if ((rc = equilibrate(m)))
            return rc;
    }
    return write_fields(m, 0.0);
}

static void cell_strain_range(void *arg, size_t b, size_t e)
{
    dem_inst *m = arg;
    for (size_t c = b; c < e; c++)
        m->sac_strain[c] = m->L0 * (m->SL[c] / m->sl_to_L) / m->L_rest - 1.0;
}

static int dem_step_op(void *inst, double t_ms, double dt_ms)
{
    dem_inst *m = inst;
    /* Multi-rate: the step index from the time (stateless, so a restored
     * run keeps the phase). The mechanics runs on the electrical steps that
     * end on a multiple of every_steps dt and advances the DEM over the
     * every_steps dt that end there, to the cells' lengths of that end (the
     * myofilament ran before it in this step): an implicit step is driven
     * by the SL of its own end time, and the fields are current at each
     * mechanics step's end. They hold until the next one. */
    long end_index = llround((t_ms + dt_ms) / m->dt_e);
    if (m->every > 1 && end_index % m->every != 0) {
        /* The cell's own strain comes from its SL, not from the DEM: it
         * stays current on every step, so the SAC (strain_source cell) sees
         * the same as with every_steps 1. */
        if (m->strain_src == STRAIN_CELL)
            return m->host->parallel_for(m->hctx, m->n, cell_strain_range, m);
        return CARDEM_OK;
    }
    double t_end = t_ms + dt_ms;
    int rc = apply_shapes(m, t_end);
    if (rc)
        return rc;
    size_t broke = 0;
    if (m->imp) {
        long index = end_index / m->every - 1; /* mechanics steps since t = 0 */
        const dem_implicit_stats *st = dem_implicit_get_stats(m->imp);
        double ord0 = st->t_analyze_s, fac0 = st->t_factor_s + st->t_assemble_s;
        long nf0 = st->factorizations;
        long got = dem_implicit_step(m->imp, m->s, m->h, index, &m->par);
        if (got < 0)
            return m->host->error(m->hctx, (int)got,
                                  "implicit mechanics, step from %g to %g ms: %s; lower every_steps (a smaller "
                                  "step) or raise newton_max_iter",
                                  t_end - m->h, t_end, dem_implicit_why(m->imp));
        broke = (size_t)got;
        /* for the run-time prediction: the ordering happens once, the
         * scheduled factorizations every refactor_every mechanics steps
         * (a retry's factor stays in the per-step part) */
        if (m->host->abi_minor >= 3 && m->host->cost) {
            if (st->t_analyze_s > ord0 && (rc = m->host->cost(m->hctx, st->t_analyze_s - ord0, 0)))
                return rc;
            if (st->factorizations > nf0 && index % m->refactor_every == 0 &&
                (rc = m->host->cost(m->hctx, st->t_factor_s + st->t_assemble_s - fac0,
                                    m->refactor_every * m->every)))
                return rc;
        }
    } else {
        for (int k = 0; k < m->substeps; k++) {
            broke += dem_step(m->s, m->h, &m->par);
            dem_damp(m->s, m->h, m->damp_model, m->damp_coef, &m->par);
        }
    }
    if (broke && (rc = bonds_broke(m, t_end)))
        return rc;
    return write_fields(m, t_end);
}

/* The most arrays dem_states publishes: 11 per body, 3 accelerations of
 * the implicit scheme, 2 per bond. */
#define DEM_MAX_STATES 16

static size_t dem_states(void *inst, cardem_state_array *out)
{
    dem_inst *m = inst;
    dem_system *s = m->s;
    const struct {
        const char *name, *unit;
        double *data;
    } body[] = {
        {"x", "um", s->x},         {"y", "um", s->y},         {"theta", "rad", s->theta},
        {"vx", "um/ms", s->vx},    {"vy", "um/ms", s->vy},    {"omega", "rad/ms", s->omega},
        {"fx", "pN", s->fx},       {"fy", "pN", s->fy},       {"torque", "pN um", s->torque},
        {"L", "um", m->L_cur},     {"r", "um", m->r_cur},
    };
    size_t nbody = sizeof body / sizeof body[0], k = 0;
    _Static_assert(sizeof body / sizeof body[0] + 3 + 2 <= DEM_MAX_STATES, "dem_state_range's array is too short");
    for (size_t i = 0; i < nbody; i++, k++)
        if (out)
            out[k] = (cardem_state_array){body[i].name, body[i].unit, body[i].data, m->n, 1};
    if (m->imp) { /* the scheme's accelerations a_n */
        static const char *name[3] = {"ax", "ay", "alpha"}, *unit[3] = {"um/ms^2", "um/ms^2", "rad/ms^2"};
        for (int c = 0; c < 3; c++, k++)
            if (out)
                out[k] = (cardem_state_array){name[c], unit[c], dem_implicit_acc(m->imp, c), m->n, 1};
    }
    if (m->nb) {
        if (out) {
            out[k] = (cardem_state_array){"bond_us", "um", s->us, m->nb, 0};
            out[k + 1] = (cardem_state_array){"bond_broken", "1", m->broken_d, m->nb, 0};
        }
        k += 2;
    }
    return k;
}

/* Physical ranges (ABI 1.4), found by the names dem_states gives its
 * arrays: the clump length L and disc radius r are positive (a clump is
 * never turned inside out) and a bond is broken or not; poses, velocities,
 * forces are unbounded. */
static int dem_state_range(void *inst, size_t a, double *min_value, double *max_value)
{
    cardem_state_array arr[DEM_MAX_STATES];
    if (a >= dem_states(inst, arr))
        return 0;
    const char *name = arr[a].name;
    if (strcmp(name, "L") == 0 || strcmp(name, "r") == 0) {
        *min_value = 0.0;
        *max_value = INFINITY;
        return 1;
    }
    if (strcmp(name, "bond_broken") == 0) {
        *min_value = 0.0;
        *max_value = 1.0;
        return 1;
    }
    return 0;
}

/* After a restore: bond flags into the kernel, shapes from the lengths,
 * particles from the restored poses, the graph. */
static int dem_restored(void *inst)
{
    dem_inst *m = inst;
    dem_system *s = m->s;
    size_t nbroken = 0;
    for (size_t b = 0; b < m->nb; b++) {
        int br = m->broken_d[b] != 0.0;
        s->bstate[b] = br ? DEM_BOND_BROKEN : DEM_BOND_INTACT;
        s->breported[b] = (uint8_t)br;
        nbroken += (size_t)br;
    }
    s->n_broken = s->n_reported = nbroken;
    for (size_t c = 0; c < m->n; c++) {
        double L = m->L_cur[c], r = m->r_cur[c];
        if (!(L > 0.0) || !(r > 0.0) || !(L > 2.0 * r))
            return m->host->error(m->hctx, CARDEM_ESTATE,
                                  "restored clump of cell %zu has length %g um and radius %g um; not a clump", c, L,
                                  r);
        put_shape(m, c, L, r);
    }
    if (m->imp)
        dem_implicit_set_acc_valid(m->imp);
    int rc = rebuild_graph(m);
    if (rc)
        return rc;
    return write_fields(m, 0.0);
}

static const cardem_module_desc dem_desc = {
    .abi_major = CARDEM_ABI_MAJOR,
    .abi_minor = CARDEM_ABI_MINOR,
    .name = "dem",
    .version = "1.2.0",
    .stage = CARDEM_STAGE_MECHANICS,
    .summary = "2-D bonded-particle DEM: 9-disc clumps whose length follows SL at constant area, linear contact "
               "bonds, bottom row fixed in y; strain, fibre strain, neighbour graph",
    .reference = "Brocklehurst P, et al. (2017) section 2.2.1; Itasca PFC 5 linear contact bond; docs/models/dem.md",
    .params = params,
    .n_params = P_COUNT,
    .fields = fields,
    .n_fields = CARDEM_COUNT(fields),
    .ops = {.create = dem_create_op,
            .init = dem_init,
            .step = dem_step_op,
            .states = dem_states,
            .restored = dem_restored,
            .destroy = dem_destroy},
    .state_range = dem_state_range,
};

CARDEM_MODULE_DEFINE(dem_desc)
