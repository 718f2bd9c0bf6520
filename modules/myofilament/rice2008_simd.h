/*
 * rice2008_simd.h — rice2008_step (rice2008_model.c) on several cells per
 * vector: 4 lanes with AVX2, 8 with AVX-512, exp, expm1 and pow from
 * glibc's libmvec (2.35 or later for expm1). rice2008_simd.c compiles the
 * vector code for those targets only inside its functions; nothing there
 * may run before rice2008_simd_lanes() said the CPU has the instructions.
 *
 * Every lane is computed from its own inputs only (the per-cell branches
 * of the scalar step are per-lane selects), so a cell's bits do not depend
 * on which cells share its vector or on the thread split. They differ from
 * rice2008_step's only by libmvec's exp, expm1 and pow in place of libm's
 * (at most 4 ulp each; the arithmetic is the scalar's, expression by
 * expression, without FMA); the measured difference is in
 * docs/performance.md ("rice2008 on 4 or 8 cells per vector"). The 4- and
 * 8-lane steps use different libmvec variants and may differ from each
 * other in the last bits.
 */
#ifndef CARDEM_RICE2008_SIMD_H
#define CARDEM_RICE2008_SIMD_H

#include "rice2008_model.h"

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/** 1 where rice2008_simd.c holds the vector steps (x86-64 Linux with
 *  GCC's target pragmas and glibc's libmvec); elsewhere
 *  rice2008_simd_lanes() is 0 and the module keeps the scalar step. */
#if defined(__x86_64__) && defined(__GNUC__) && defined(__linux__)
#define RICE2008_SIMD 1
#else
#define RICE2008_SIMD 0
#endif

/** Widest vector step: 8 lanes (AVX-512). */
#define RICE2008_SIMD_MAX_LANES 8

/** How far ahead (groups of lanes) the vector steps prefetch the states. */
#define RICE2008_PREFETCH_GROUPS 4

/** The population the vector steps read and write: states as structure
 *  of arrays (y[s][k], as the module stores them), and the fields of cell
 *  k at index cells[k]. */
typedef struct {
    double *y[RICE2008_N_STATES]; /**< states, advanced in place */
    double *released;             /**< isotonic release latch, 0 or 1 */
    double *J_state;              /**< troponin uptake of the step, mM/ms */
    const size_t *cells;          /**< field index of each cell */
    const double *Cai_mM;         /**< field Cai, mM (read) */
    double *F_active;             /**< field F_active, 1 (written) */
    double *SL_um;                /**< field SL, um (written) */
    double *L_cell_um;            /**< field cell_length_target, um (written) */
    double *J_trpn;               /**< field J_TRPN, mM/ms (written) */
    int *nonfinite;               /**< set to 1 when a lane's SL or F is not
                                       finite (never cleared here) */
} rice2008_simd_io;

/** Lanes of the widest vector step the CPU runs: 8 (AVX-512F and DQ), 4
 *  (AVX2 and FMA) or 0 (none, or RICE2008_SIMD is 0). */
int rice2008_simd_lanes(void);

#if RICE2008_SIMD
/**
 * What the module's scalar loop does for cells at .. at + 4 n_groups - 1
 * (at a multiple of 4 is not required): rice2008_step at dt_ms, with the
 * troponin uptake 1e-3 (TropTot after - before) / dt_ms (mM/ms) into
 * J_state and J_trpn, and F_active, SL and cell_length_target written.
 * AVX2; only when rice2008_simd_lanes() >= 4.
 */
void rice2008_simd_step4(const rice2008_params *p, const rice2008_simd_io *io, size_t at,
                         size_t n_groups, double dt_ms);

/** rice2008_simd_step4 on 8 cells per AVX-512 vector (cells at .. at +
 *  8 n_groups - 1); only when rice2008_simd_lanes() == 8. */
void rice2008_simd_step8(const rice2008_params *p, const rice2008_simd_io *io, size_t at,
                         size_t n_groups, double dt_ms);
#endif

#ifdef __cplusplus
}
#endif

#endif /* CARDEM_RICE2008_SIMD_H */
