/*
 * crn1998_simd.h — the rl2 step with the rate table (crn1998_step_k with
 * scheme CRN1998_SCHEME_RL2 and a table built for the step's dt) for
 * CRN1998_LANES cells at once: AVX2 + FMA vectors of 4 doubles, exp and
 * log from glibc's libmvec. crn1998_simd.c is compiled for AVX2 and FMA;
 * nothing there may run before crn1998_simd_supported() said yes, which is
 * why that check lives in crn1998_model.c (compiled for the baseline).
 *
 * Every lane is computed from its own inputs only (no cross-lane decision:
 * a lane outside the table takes the direct formulas alone), so a cell's
 * bits do not depend on which cells share its vector. They differ from
 * crn1998_step_k's by FMA contraction and libmvec's exp/log (at most 4 ulp);
 * the measured difference is in docs/performance.md ("SIMD across cells").
 */
#ifndef CARDEM_CRN1998_SIMD_H
#define CARDEM_CRN1998_SIMD_H

#include "crn1998_model.h"

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/** 1 where crn1998_simd.c holds the vector step (x86-64 with GCC's
 *  target pragmas and glibc's libmvec); elsewhere crn1998_simd_supported()
 *  is 0 and the modules keep the scalar path. */
#if defined(__x86_64__) && defined(__GNUC__) && defined(__linux__)
#define CRN1998_SIMD 1
#else
#define CRN1998_SIMD 0
#endif

/** Cells per vector step. */
#define CRN1998_LANES 4

/** Layout of a rate-table node (crn1998_rate_table_build): x_inf of the
 *  CRN1998_TABLE_GATES gates in crn1998_table_gates order, then tau of
 *  each, then exp(-dt/tau) and exp(-dt/(2 tau)) of each, then the
 *  CRN1998_TABLE_FACTORS current factors (d_K1, d_Kr, exp(-VF/RT), d_NaK,
 *  exp(gamma VF/RT)). */
#define CRN1998_TABLE_GATES 12
#define CRN1998_TABLE_FACTORS 5
#define CRN1998_TABLE_NODE (4 * CRN1998_TABLE_GATES + CRN1998_TABLE_FACTORS)
#define CRN1998_TABLE_INF 0
#define CRN1998_TABLE_TAU CRN1998_TABLE_GATES
#define CRN1998_TABLE_DECAY_FULL (2 * CRN1998_TABLE_GATES)
#define CRN1998_TABLE_DECAY_HALF (3 * CRN1998_TABLE_GATES)
#define CRN1998_TABLE_FACTOR (4 * CRN1998_TABLE_GATES)

/** State index (crn1998_state) of the table's gate g. */
extern const int crn1998_table_gates[CRN1998_TABLE_GATES];

/** Nonzero when the CPU has AVX2 and FMA (crn1998_step4_rl2_table may
 *  run). */
int crn1998_simd_supported(void);

/** Nonzero when crn1998_step4_rl2_table computes what crn1998_step_k does
 *  for p, k and dt_ms: scheme rl2, a rate table with Rush-Larsen decays
 *  built for dt_ms (k->table_dt_ms == dt_ms). */
int crn1998_simd_applies(const crn1998_params *p, const crn1998_consts *k, double dt_ms);

/** What the table holds at V_mV, from the direct formulas (as
 *  crn1998_eval_k takes them outside the table): x_inf and the
 *  Rush-Larsen decay exp(-h_ms/tau) of the table's gates, and the current
 *  factors. */
void crn1998_table_direct(const crn1998_params *p, const crn1998_consts *k, double V_mV,
                          double h_ms, double inf[CRN1998_TABLE_GATES],
                          double decay[CRN1998_TABLE_GATES],
                          double factors[CRN1998_TABLE_FACTORS]);

/**
 * crn1998_step_k on CRN1998_LANES cells (crn1998_simd_applies must hold,
 * and crn1998_simd_supported): y[s][at + lane] is state s of a lane
 * (structure of arrays, as the modules store them), advanced in place;
 * the external currents in pA per lane; dV/dt at the start of the step
 * (mV/ms) into dVdt_mV_per_ms.
 */
void crn1998_step4_rl2_table(const crn1998_params *p, const crn1998_consts *k,
                             double *const y[CRN1998_N_STATES], size_t at, double dt_ms,
                             const double I_stim_pA[CRN1998_LANES],
                             const double I_gap_pA[CRN1998_LANES],
                             const double I_sac_pA[CRN1998_LANES],
                             double dVdt_mV_per_ms[CRN1998_LANES]);

#ifdef __cplusplus
}
#endif

#endif /* CARDEM_CRN1998_SIMD_H */
