/*
 * crn_reference.c — protocol, biomarkers and GSL reference of the
 * CRN-family accuracy studies; see crn_reference.h.
 */
#define _POSIX_C_SOURCE 200809L /* clock_gettime */

#include "crn_reference.h"
#include "crn1998_simd.h"

#include <gsl/gsl_errno.h>
#include <gsl/gsl_odeiv2.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

/* Reference samples: fine through the upstroke, coarse after. */
#define REF_FINE_MS 0.001
#define REF_FINE_SPAN_MS 10.0
#define REF_COARSE_MS 0.01

int crn_samples_push(crn_samples *s, double t, double V, double dV, double Ca)
{
    if (s->n == s->cap) {
        const size_t cap = s->cap ? 2 * s->cap : 65536;
        double **arrays[4] = {&s->t, &s->V, &s->dV, &s->Ca};
        for (int i = 0; i < 4; ++i) {
            double *a = realloc(*arrays[i], cap * sizeof **arrays[i]);
            if (!a)
                return -1;
            *arrays[i] = a;
        }
        s->cap = cap;
    }
    s->t[s->n] = t;
    s->V[s->n] = V;
    s->dV[s->n] = dV;
    s->Ca[s->n] = Ca;
    s->n++;
    return 0;
}

void crn_samples_free(crn_samples *s)
{
    free(s->t);
    free(s->V);
    free(s->dV);
    free(s->Ca);
    memset(s, 0, sizeof *s);
}

/* First downward crossing of level after sample i0, linearly interpolated. */
static double crossing_down(const crn_samples *s, size_t i0, double level)
{
    for (size_t i = i0; i + 1 < s->n; ++i)
        if (s->V[i] >= level && s->V[i + 1] < level)
            return s->t[i] + (s->t[i + 1] - s->t[i]) * (level - s->V[i]) /
                                 (s->V[i + 1] - s->V[i]);
    return NAN;
}

crn_biomarkers crn_beat_biomarkers(const crn_samples *s)
{
    crn_biomarkers b;
    size_t i_act = 0, i_peak = 0, i_ca = 0;
    for (size_t i = 1; i < s->n; ++i) {
        if (s->dV[i] > s->dV[i_act]) i_act = i;
        if (s->V[i] > s->V[i_peak]) i_peak = i;
        if (s->Ca[i] > s->Ca[i_ca]) i_ca = i;
    }
    b.V_rest = s->V[0];
    b.V_max = s->V[i_peak];
    b.dVdt_max = s->dV[i_act];
    b.t_act = s->t[i_act];
    b.Cai_peak = s->Ca[i_ca];
    const double amp = b.V_max - b.V_rest;
    b.APD50 = crossing_down(s, i_peak, b.V_max - 0.5 * amp) - b.t_act;
    b.APD90 = crossing_down(s, i_peak, b.V_max - 0.9 * amp) - b.t_act;
    return b;
}

static double thread_cpu_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* crn_run_stepper's loop; simd (4 or 8): the cell in that many lanes of
 * the vector step, lane 0 sampled. */
static int run_stepper(const crn1998_params *p, const double y0[CRN1998_N_STATES],
                       double dt_ms, const crn_protocol *pr, crn_samples *last,
                       double *vmax_beat, double *cpu_s, int simd)
{
    const long steps_beat = lround(pr->bcl_ms / dt_ms);
    const long steps_stim = lround(pr->stim_ms / dt_ms);
    if (fabs(steps_beat * dt_ms - pr->bcl_ms) > 1e-9 ||
        fabs(steps_stim * dt_ms - pr->stim_ms) > 1e-9)
        return -2;
    double y[CRN1998_N_STATES], y4[CRN1998_N_STATES][CRN1998_LANES_MAX];
    double *lanes[CRN1998_N_STATES];
    memcpy(y, y0, sizeof y);
    for (int s = 0; s < CRN1998_N_STATES; ++s) {
        lanes[s] = y4[s];
        for (int l = 0; l < CRN1998_LANES_MAX; ++l)
            y4[s][l] = y0[s];
    }
    crn1998_consts kc; /* once, as the modules do */
    crn1998_consts_init(&kc, p);
    kc.table_dt_ms = dt_ms; /* the table with its Rush-Larsen decays, as crn_family_module builds it */
    if (p->rate_table && crn1998_rate_table_build(&kc, p) != 0)
        return -3;
    const crn1998_simd_step_fn step = crn1998_simd_step(simd);
    if (simd && !(step && crn1998_simd_supported(simd) && crn1998_simd_applies(p, &kc, dt_ms))) {
        crn1998_rate_table_free(&kc);
        return -4;
    }
    crn1998_simd_consts sc;
    crn1998_simd_prepare(&sc, p, &kc, dt_ms);
    const double zero[CRN1998_LANES_MAX] = {0.0};
    const double c0 = thread_cpu_s();
    int rc = 0;
    for (int k = 1; k <= pr->beats && rc == 0; ++k) {
        double vmax = -INFINITY;
        last->n = 0;
        for (long n = 0; n < steps_beat; ++n) {
            const double I_stim_pA = n < steps_stim ? pr->stim_pA : 0.0;
            double V, Ca, dV;
            if (simd) {
                double stim[CRN1998_LANES_MAX], dV4[CRN1998_LANES_MAX];
                for (int l = 0; l < CRN1998_LANES_MAX; ++l)
                    stim[l] = I_stim_pA;
                V = y4[CRN1998_V][0];
                Ca = y4[CRN1998_CAI][0];
                step(&sc, lanes, 0, stim, zero, zero, dV4);
                dV = dV4[0];
            } else {
                V = y[CRN1998_V];
                Ca = y[CRN1998_CAI];
                dV = crn1998_step_k(p, &kc, y, dt_ms, I_stim_pA, 0.0, 0.0);
            }
            if (V > vmax) vmax = V;
            if (k == pr->beats && crn_samples_push(last, n * dt_ms, V, dV, Ca)) {
                rc = -3;
                break;
            }
        }
        if (vmax_beat) vmax_beat[k - 1] = vmax;
        for (int s = 0; s < CRN1998_N_STATES && rc == 0; ++s)
            if (!isfinite(simd ? y4[s][0] : y[s])) rc = -1;
    }
    if (cpu_s) *cpu_s = thread_cpu_s() - c0;
    crn1998_rate_table_free(&kc);
    return rc;
}

int crn_run_stepper(const crn1998_params *p, const double y0[CRN1998_N_STATES],
                    double dt_ms, const crn_protocol *pr, crn_samples *last,
                    double *vmax_beat, double *cpu_s)
{
    return run_stepper(p, y0, dt_ms, pr, last, vmax_beat, cpu_s, 0);
}

int crn_run_stepper_simd(const crn1998_params *p, const double y0[CRN1998_N_STATES],
                         double dt_ms, const crn_protocol *pr, crn_samples *last,
                         double *vmax_beat, double *cpu_s, int lanes)
{
    return run_stepper(p, y0, dt_ms, pr, last, vmax_beat, cpu_s, lanes);
}

int crn_gsl_rhs(double t, const double y[], double dydt[], void *arg)
{
    (void)t;
    const crn_ode_args *a = arg;
    crn1998_rhs(a->p, y, a->I_stim_pA, 0.0, 0.0, dydt, NULL);
    return GSL_SUCCESS;
}

gsl_odeiv2_driver *crn_gsl_driver(gsl_odeiv2_system *sys, crn_ode_args *args,
                                  double tol, double hmax_ms)
{
    *sys = (gsl_odeiv2_system){crn_gsl_rhs, NULL, CRN1998_N_STATES, args};
    double scale_abs[CRN1998_N_STATES];
    for (int i = 0; i < CRN1998_N_STATES; ++i) scale_abs[i] = 1.0;
    scale_abs[CRN1998_CAI] = 1e-3; /* Cai ~ 1e-4 mM */
    gsl_odeiv2_driver *drv = gsl_odeiv2_driver_alloc_scaled_new(
        sys, gsl_odeiv2_step_rk8pd, 1e-4, tol, tol, 1.0, 0.0, scale_abs);
    if (drv && gsl_odeiv2_driver_set_hmax(drv, hmax_ms) != GSL_SUCCESS) {
        gsl_odeiv2_driver_free(drv);
        drv = NULL;
    }
    return drv;
}

int crn_run_reference(const crn1998_params *p, const double y0[CRN1998_N_STATES],
                      const crn_protocol *pr, double tol, crn_samples *last,
                      double *vmax_beat)
{
    crn_ode_args args = {p, 0.0};
    gsl_odeiv2_system sys;
    gsl_odeiv2_driver *drv = crn_gsl_driver(&sys, &args, tol, 1.0);
    if (!drv)
        return -1;
    double y[CRN1998_N_STATES];
    memcpy(y, y0, sizeof y);
    double t = 0.0;
    int rc = 0;
    const long n_fine = lround(REF_FINE_SPAN_MS / REF_FINE_MS);
    for (int k = 1; k <= pr->beats && rc == 0; ++k) {
        const double tb = (k - 1) * pr->bcl_ms;
        last->n = 0;
        double vmax = y[CRN1998_V];
        for (int seg = 0; seg < 2 && rc == 0; ++seg) {
            const double t1 = tb + (seg ? pr->bcl_ms : pr->stim_ms);
            args.I_stim_pA = seg ? 0.0 : pr->stim_pA;
            gsl_odeiv2_driver_reset(drv); /* the RHS jumps at the edges */
            /* Sample times from integer counts, so the edges are exact. */
            const int fine = (k == pr->beats);
            for (long i = 0;; ++i) {
                double ti;
                if (fine)
                    ti = (i < n_fine) ? tb + i * REF_FINE_MS
                                      : tb + REF_FINE_SPAN_MS + (i - n_fine) * REF_COARSE_MS;
                else
                    ti = tb + i * 0.1;
                if (ti < t - 1e-12) continue;
                if (ti > t1 - 1e-9) break;
                if (ti > t && gsl_odeiv2_driver_apply(drv, &t, ti, y) != GSL_SUCCESS) {
                    rc = -1;
                    break;
                }
                if (y[CRN1998_V] > vmax) vmax = y[CRN1998_V];
                if (fine) {
                    double dydt[CRN1998_N_STATES];
                    const double dV = crn1998_rhs(p, y, args.I_stim_pA, 0.0, 0.0, dydt, NULL);
                    if (crn_samples_push(last, ti - tb, y[CRN1998_V], dV, y[CRN1998_CAI])) {
                        rc = -3;
                        break;
                    }
                }
            }
            if (rc == 0 && gsl_odeiv2_driver_apply(drv, &t, t1, y) != GSL_SUCCESS)
                rc = -1;
        }
        if (vmax_beat) vmax_beat[k - 1] = vmax;
    }
    gsl_odeiv2_driver_free(drv);
    return rc;
}
