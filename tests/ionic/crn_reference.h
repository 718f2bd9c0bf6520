/*
 * crn_reference.h — the pacing protocol, biomarkers and GSL reference of
 * the CRN-family accuracy studies, shared by the reference test
 * (test_crn1998_reference.c), the scheme test (test_crn_schemes.c) and the
 * scheme study tool (crn_scheme_study.c), so that every number in
 * docs/performance.md and docs/models/ comes from the same code.
 *
 * Protocol: from a given state, `beats` beats of bcl_ms, a stimulus of
 * stim_pA for stim_ms at the start of each. Biomarkers of the last beat
 * per /work/shared/reference/analysis.md: activation at max dV/dt (RHS
 * value), V_rest at stimulus onset, APDx to V_peak - x (V_peak - V_rest)
 * by linear interpolation, peak Cai.
 */
#ifndef CARDEM_CRN_REFERENCE_H
#define CARDEM_CRN_REFERENCE_H

#include "crn1998_model.h"

#include <gsl/gsl_odeiv2.h>
#include <stddef.h>

/** Pacing protocol of one study. */
typedef struct {
    double bcl_ms;  /**< beat period */
    double stim_ms; /**< stimulus length (a multiple of every dt used) */
    double stim_pA; /**< stimulus amplitude, positive depolarises */
    int beats;      /**< beats from the initial state; the last is measured */
} crn_protocol;

/** The protocol of courtemanche1998.md and performance.md: 10 beats at
 *  1 Hz, 2 nA (20 pA/pF at 100 pF) for 2 ms (the paper's Fig. 14). */
#define CRN_PROTOCOL_1HZ ((crn_protocol){1000.0, 2.0, 2000.0, 10})

/** Biomarkers of one beat. */
typedef struct {
    double V_rest, V_max, dVdt_max, t_act, APD50, APD90, Cai_peak;
} crn_biomarkers;

/** Samples of one beat: time from beat start, V, dV/dt (RHS), Cai.
 *  Zero-initialise; grows as needed. */
typedef struct {
    double *t, *V, *dV, *Ca;
    size_t n, cap;
} crn_samples;

/** Append a sample; 0, or -1 when out of memory. */
int crn_samples_push(crn_samples *s, double t, double V, double dV, double Ca);
/** Free the arrays (s may be reused after crn_samples_free). */
void crn_samples_free(crn_samples *s);
/** Biomarkers of the samples of one beat (first sample = stimulus onset). */
crn_biomarkers crn_beat_biomarkers(const crn_samples *s);

/**
 * Pace with crn1998_step_k (p->scheme; constants derived once, as in the
 * modules) at dt_ms from y0: samples of the last
 * beat in last (every step, the state at the start of the step and the
 * step's returned dV/dt), V_max of every beat in vmax_beat (may be NULL,
 * else pr->beats entries), the thread CPU time of the stepping in
 * *cpu_s (may be NULL). Returns 0; -1 when a state became non-finite
 * (the run stops there), -2 when dt does not divide bcl and stim, -3 out
 * of memory.
 */
int crn_run_stepper(const crn1998_params *p, const double y0[CRN1998_N_STATES],
                    double dt_ms, const crn_protocol *pr, crn_samples *last,
                    double *vmax_beat, double *cpu_s);

/** crn_run_stepper with the vector step of `lanes` cells (4:
 *  crn1998_step4_rl2_table, the modules' `simd: avx2`; 8:
 *  crn1998_step8_rl2_table, `simd: avx512`): the cell in all lanes, lane 0
 *  sampled. p must ask for scheme rl2 with the rate table; -4 when the
 *  vector step does not apply (or the CPU lacks its instructions), else as
 *  crn_run_stepper. */
int crn_run_stepper_simd(const crn1998_params *p, const double y0[CRN1998_N_STATES],
                         double dt_ms, const crn_protocol *pr, crn_samples *last,
                         double *vmax_beat, double *cpu_s, int lanes);

/** Argument of crn_gsl_rhs: the constants and the stimulus in force. */
typedef struct {
    const crn1998_params *p;
    double I_stim_pA;
} crn_ode_args;

/** gsl_odeiv2 right-hand side of the model (arg: a crn_ode_args). */
int crn_gsl_rhs(double t, const double y[], double dydt[], void *arg);

/** An rk8pd driver for the model at abs = rel = tol (Cai abs tol x 1e-3)
 *  and maximal step hmax_ms; fills *sys (which must outlive the driver)
 *  with crn_gsl_rhs on args. NULL when GSL fails. */
gsl_odeiv2_driver *crn_gsl_driver(gsl_odeiv2_system *sys, crn_ode_args *args,
                                  double tol, double hmax_ms);

/**
 * The same protocol with gsl_odeiv2 rk8pd at abs = rel = tol (Cai abs
 * tol x 1e-3), hmax 1 ms, restarted at both stimulus edges; samples of the
 * last beat every 0.001 ms for the first 10 ms, then every 0.01 ms; V every
 * 0.1 ms of the other beats for vmax_beat. Returns 0, or -1 when GSL fails,
 * -3 out of memory.
 */
int crn_run_reference(const crn1998_params *p, const double y0[CRN1998_N_STATES],
                      const crn_protocol *pr, double tol, crn_samples *last,
                      double *vmax_beat);

#endif /* CARDEM_CRN_REFERENCE_H */
