/* dem_implicit.h — an implicit time step for the DEM kernel's bonded rigid
 * bodies (dem_kernel.h), whose step is set by accuracy, not by the bonds'
 * stiffness (docs/models/dem.md, "The implicit step").
 *
 * Scheme: generalized-alpha (Chung J, Hulbert GM (1993) J Appl Mech 60:371,
 * eqs 17, 25 and 26) on the bodies' coordinates q = (x, y, theta):
 *     M a_{n+1-am} + (1-af) F(q_{n+1}, v_{n+1}) ... written as the residual
 *     R = M [(1-am) a_{n+1} + am a_n] - (1-af) F_{n+1} - af F_n = 0,
 *     q_{n+1} = q_n + h v_n + h^2 [(1/2 - beta) a_n + beta a_{n+1}],
 *     v_{n+1} = v_n + h [(1 - gamma) a_n + gamma a_{n+1}],
 *     am = (2 rho - 1)/(rho + 1), af = rho/(rho + 1),
 *     gamma = 1/2 - am + af, beta = (1 - am + af)^2 / 4,
 * with rho = rho_inf the spectral radius at an infinite step (1: no
 * numerical damping; 0: the high modes are removed in one step). F is the
 * kernel's force: bond springs at q_{n+1}, dashpots at v_{n+1}, external
 * loads, and the background drag -c M v_{n+1} when drag_per_ms is set (local
 * damping, |F| sign(v), is not smooth and has no place in a Newton
 * iteration: the dem module refuses it). The shear spring takes the step's relative displacement of the
 * contact point, us_{n+1} = us_n + t . du_c, which is the explicit
 * kernel's v_{n+1/2} h (there h v_{n+1/2} is exactly the step's
 * displacement), so both schemes have one shear law.
 *
 * Newton: corrections J d = -R with J = (1-am)/(beta h^2) M +
 * (1-af) [K + gamma/(beta h) C], K and C the bonds' material stiffness
 * and damping (kn b_n b_n^T + ks b_t b_t^T, with b_n, b_t the normal and
 * tangential displacement of the contact per body coordinate; the
 * geometric part, of order F/d against kn, is left out, so the iteration
 * is a quasi-Newton one; adding the normal force's part did not lower the
 * iteration count on M_small, docs/models/dem.md), accelerated by
 * Anderson mixing of the last anderson_m iterates. The step has converged when the largest
 * correction (rotations times lever_um) is below tol_um; the force of the
 * last iterate is then evaluated, so state and forces agree. More than
 * max_iter corrections fail the step (CARDEM_ENUMERIC, the stats say why).
 *
 * Linear solves: SuiteSparse CHOLMOD's supernodal Cholesky of J, reused
 * for refactor_every steps (counted by the caller's step index, so a run
 * restored on such a step takes the same factor, bit for bit), or
 * conjugate gradients with the 3x3 block-Jacobi preconditioner on the
 * matrix of the step. Both give the same bits on any thread count.
 *
 * Fixed degrees of freedom (DEM_FIX_*) move with their velocity, as in
 * the explicit kernel. Bonds whose spring passes a strength at the
 * converged state break, and the step is solved again without them. */
#ifndef CARDEM_DEM_IMPLICIT_H
#define CARDEM_DEM_IMPLICIT_H

#include "dem_kernel.h"

#ifdef __cplusplus
extern "C" {
#endif

/** CHOLMOD's factor with the single-precision two-group solve of
 *  dem_fsolve.h; CHOLMOD's factor with its own solve (cholmod_solve2, double);
 *  block-Jacobi conjugate gradients. */
typedef enum { DEM_SOLVE_CHOLMOD = 0, DEM_SOLVE_PCG = 1, DEM_SOLVE_CHOLMOD_DOUBLE = 2 } dem_solver;

typedef struct {
    double rho_inf;      /**< spectral radius at an infinite step, [0, 1] */
    dem_solver solver;
    double tol_um;       /**< Newton tolerance on the largest correction (um) */
    double lever_um;     /**< length turning a rotation (rad) into um for tol_um */
    int max_iter;        /**< Newton corrections per step before it fails */
    long refactor_every; /**< CHOLMOD: a new factor on steps whose index is a multiple of this */
    double pcg_rtol;     /**< PCG: residual norm relative to the right-hand side's */
    int pcg_max_iter;    /**< PCG: iterations per solve before the step fails */
    int anderson_m;      /**< Anderson acceleration depth of the iteration (0: plain quasi-Newton) */
    int no_simd;         /**< nonzero: the single-precision solve in scalar code (dem_fsolve_use_simd) */
    double drag_per_ms;  /**< mass-proportional drag c (1/ms): F gets -c M v_{n+1}, J gets
                              (1-af) gamma/(beta h) c M (dem_damp's DEM_DAMP_DRAG); 0: none */
} dem_implicit_opts;

/** Counters; times are wall seconds summed over the run. */
typedef struct {
    long steps;            /**< implicit steps taken */
    long newton_total;     /**< corrections in all */
    int newton_last;       /**< corrections of the last step */
    int newton_max;        /**< most corrections of a step */
    double correction_um;  /**< largest correction of the last iterate (um) */
    double residual_pN;    /**< largest residual of the last iterate (pN; torques / lever_um) */
    long factorizations;   /**< CHOLMOD factorizations */
    long pcg_total;        /**< PCG iterations in all */
    long rebreaks;         /**< steps solved again after bonds broke */
    double nnz_factor;     /**< entries of the last factor */
    double t_analyze_s;    /**< CHOLMOD's ordering and symbolic factor (once) */
    double t_assemble_s, t_factor_s, t_solve_s, t_residual_s;
} dem_implicit_stats;

typedef struct dem_implicit dem_implicit;

/** Options of generalized-alpha with rho_inf 1 and CHOLMOD. */
dem_implicit_opts dem_implicit_defaults(void);

/** An integrator for the finalized system s (its bodies and bonds; the
 *  pattern of J is that of the bonds at this call, broken or not). Writes a
 *  one-line reason into err on failure: CARDEM_EINVAL (bad options),
 *  CARDEM_ENOMEM, CARDEM_ENUMERIC (CHOLMOD refused). */
int dem_implicit_create(const dem_system *s, const dem_implicit_opts *o, dem_implicit **out, char *err,
                        size_t errlen);
void dem_implicit_free(dem_implicit *I);

/** Accelerations a_n = M^-1 F_n from the system's forces (s->fx, fy,
 *  torque: call after dem_finalize or dem_refresh_forces), for a start
 *  from rest or from an explicit run. dem_implicit_step calls it itself
 *  on its first step. */
void dem_implicit_reset(dem_implicit *I, const dem_system *s);

/** The accelerations a_n (3 arrays of n_bodies: x, y, theta) — state of
 *  the scheme, to checkpoint beside the system's; writable (restore). */
double *dem_implicit_acc(dem_implicit *I, int component);
/** Mark the accelerations as set (after writing them on a restore). */
void dem_implicit_set_acc_valid(dem_implicit *I);

/** One step of h (ms) with step index `index` (refactor schedule).
 *  Returns the number of bonds that broke (>= 0), or a CARDEM_* status
 *  (negative): CARDEM_ENUMERIC when Newton or PCG did not converge (see
 *  stats and dem_implicit_why), CARDEM_ENOMEM, CARDEM_EINVAL. On failure
 *  the system is left at the start of the step. */
long dem_implicit_step(dem_implicit *I, dem_system *s, double h, long index, const dem_par *par);

const dem_implicit_stats *dem_implicit_get_stats(const dem_implicit *I);
/** Why the last step failed (one line). */
const char *dem_implicit_why(const dem_implicit *I);
/** The BLAS that CHOLMOD's factor runs on: the library file (and OpenBLAS's
 *  configuration and threads), written into buf; returns buf. */
const char *dem_implicit_blas(char *buf, size_t n);

#ifdef __cplusplus
}
#endif

#endif
