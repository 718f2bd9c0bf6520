/*
 * test_crn1998_reference.c — accuracy of the courtemanche1998 step against
 * a GSL reference, the singular points of the rate functions, and the
 * module's ABI operations on a fake host.
 *
 * Protocol (docs/models/courtemanche1998.md): from the paper's initial
 * state, 10 beats at 1 Hz, stimulus 2 nA (20 pA/pF at Cm 100 pF) for 2 ms at
 * the start of each beat, as in the paper's Fig. 14. Biomarkers of the 10th
 * beat per /work/shared/reference/analysis.md.
 *
 * The reference is gsl_odeiv2 rk8pd with abs = rel = 1e-10 (Cai abs 1e-13),
 * hmax 1 ms, restarted at both stimulus edges. rk8pd rather than a BDF
 * method: the stiffness (tau_m about 8 us at rest) only limits explicit
 * steps to ~0.02 ms, which 10 s of simulation affords (~2.5 s), and no
 * Jacobian is needed. Its biomarkers agree with tolerance 1e-12 and 1e-8 to
 * the digits printed in the documentation, so its own error is negligible
 * against the errors asserted here.
 */
#include "crn1998_model.h"
#include "crn_reference.h"

#include <cardem/module.h>

#include <check.h>
#include <gsl/gsl_errno.h>
#include <gsl/gsl_odeiv2.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* The module's exported function (courtemanche1998.c is compiled in). */
const cardem_module_desc *cardem_module_descriptor(void);

/* ------------------------------------------------------------------ */
/* Protocol and biomarkers                                             */
/* ------------------------------------------------------------------ */

#define BCL_MS 1000.0
#define STIM_MS 2.0
#define STIM_PA 2000.0 /* 2 nA: 20 pA/pF at Cm = 100 pF */
#define N_BEATS 10
typedef crn_biomarkers biomarkers;

/* Module step: `beats` beats at dt_ms from the paper's initial state;
 * samples of the last beat in s and V_max of every beat in vmax_beat. */
static void run_stepper(const crn1998_params *p, double dt_ms, double stim_pA,
                        int beats, crn_samples *s, double *vmax_beat)
{
    double y0[CRN1998_N_STATES];
    crn1998_initial_state(y0);
    const crn_protocol pr = {BCL_MS, STIM_MS, stim_pA, beats};
    ck_assert_int_eq(crn_run_stepper(p, y0, dt_ms, &pr, s, vmax_beat, NULL), 0);
}

/* GSL reference, same protocol; samples of the last beat in s. */
static void run_reference(const crn1998_params *p, int beats, crn_samples *s,
                          double *vmax_beat)
{
    double y0[CRN1998_N_STATES];
    crn1998_initial_state(y0);
    const crn_protocol pr = {BCL_MS, STIM_MS, STIM_PA, beats};
    ck_assert_int_eq(crn_run_reference(p, y0, &pr, 1e-10, s, vmax_beat), 0);
}

static void print_biomarkers(const char *label, const biomarkers *b)
{
    printf("%-12s V_rest %9.4f  V_max %8.4f  dVdt_max %9.4f  APD50 %8.3f  "
           "APD90 %8.3f  Cai_peak %.6e\n",
           label, b->V_rest, b->V_max, b->dVdt_max, b->APD50, b->APD90, b->Cai_peak);
}

/* ------------------------------------------------------------------ */
/* Accuracy against the reference                                      */
/* ------------------------------------------------------------------ */

/* Errors of beat 10 (stepper - reference) measured on Debian 12, gcc 12,
 * Release (-O3); the asserted bound is twice the measured absolute error,
 * rounded up (see docs/models/courtemanche1998.md for the table). */
typedef struct {
    double dt_ms;
    double APD90_ms, APD50_ms, V_max_mV, dVdt_max, V_rest_mV, Cai_peak_rel;
} error_bound;

static const error_bound bounds[] = {
    /* measured at 0.01: APD90 -0.6555 ms, APD50 -1.2867 ms, V_max +0.8523 mV,
     * dV/dt max -1.2334 mV/ms, V_rest +0.00004 mV, Cai_peak -0.0246% */
    {0.01, 1.4, 2.6, 1.8, 2.5, 1e-4, 5e-4},
    /* measured at 0.02: APD90 -1.3262 ms, APD50 -2.6087 ms, V_max +1.7379 mV,
     * dV/dt max -4.2494 mV/ms, V_rest +0.00033 mV, Cai_peak -0.0744% */
    {0.02, 2.7, 5.3, 3.5, 8.6, 7e-4, 1.5e-3},
};

START_TEST(test_step_vs_reference)
{
    crn1998_params p;
    crn1998_default_params(&p);
    crn_samples ref = {0}, run = {0};
    double vmax_beat[N_BEATS];

    run_reference(&p, N_BEATS, &ref, vmax_beat);
    for (int k = 0; k < N_BEATS; ++k)
        ck_assert_msg(vmax_beat[k] > 0.0, "reference beat %d did not fire", k + 1);
    const biomarkers b_ref = crn_beat_biomarkers(&ref);
    print_biomarkers("reference", &b_ref);

    double e_prev_vmax = 0.0;
    for (size_t i = 0; i < sizeof bounds / sizeof bounds[0]; ++i) {
        const error_bound *e = &bounds[i];
        run_stepper(&p, e->dt_ms, STIM_PA, N_BEATS, &run, vmax_beat);
        for (int k = 0; k < N_BEATS; ++k)
            ck_assert_msg(vmax_beat[k] > 0.0, "dt %g beat %d did not fire", e->dt_ms, k + 1);
        const biomarkers b = crn_beat_biomarkers(&run);
        char label[32];
        snprintf(label, sizeof label, "dt %.3g", e->dt_ms);
        print_biomarkers(label, &b);
        printf("%-12s errors: APD90 %+.4f ms  APD50 %+.4f ms  V_max %+.4f mV  "
               "dVdt_max %+.4f mV/ms  V_rest %+.5f mV  Cai_peak %+.4f%%\n",
               label, b.APD90 - b_ref.APD90, b.APD50 - b_ref.APD50,
               b.V_max - b_ref.V_max, b.dVdt_max - b_ref.dVdt_max,
               b.V_rest - b_ref.V_rest,
               100.0 * (b.Cai_peak - b_ref.Cai_peak) / b_ref.Cai_peak);
        ck_assert_double_le(fabs(b.APD90 - b_ref.APD90), e->APD90_ms);
        ck_assert_double_le(fabs(b.APD50 - b_ref.APD50), e->APD50_ms);
        ck_assert_double_le(fabs(b.V_max - b_ref.V_max), e->V_max_mV);
        ck_assert_double_le(fabs(b.dVdt_max - b_ref.dVdt_max), e->dVdt_max);
        ck_assert_double_le(fabs(b.V_rest - b_ref.V_rest), e->V_rest_mV);
        ck_assert_double_le(fabs(b.Cai_peak - b_ref.Cai_peak) / b_ref.Cai_peak,
                            e->Cai_peak_rel);
        /* First order in dt: the V_max error doubles from 0.01 to 0.02
         * (measured ratio 2.04). */
        const double e_vmax = b.V_max - b_ref.V_max;
        if (i > 0) {
            const double order = log2(e_vmax / e_prev_vmax);
            printf("observed order of the V_max error: %.3f\n", order);
            ck_assert_double_gt(order, 0.8);
            ck_assert_double_lt(order, 1.2);
        }
        e_prev_vmax = e_vmax;
    }
    /* Published-model plausibility at beat 10 (paper Fig. 14: rest near
     * -81 mV, APD90 near 300 ms, overshoot about +25 mV). */
    ck_assert_double_gt(b_ref.V_rest, -82.0);
    ck_assert_double_lt(b_ref.V_rest, -80.0);
    ck_assert_double_gt(b_ref.APD90, 280.0);
    ck_assert_double_lt(b_ref.APD90, 320.0);
    crn_samples_free(&ref);
    crn_samples_free(&run);
}
END_TEST

/* Charge conservation (Hund et al. 2001): with the stimulus carried by K+
 * the charge invariant stays put. Plain forward Euler on the buffered free
 * Ca2+ lost 8.6e-5 mM per beat at dt 0.01 ms (Ki drift 0.09 mM per 1000
 * beats); the step's total-Ca2+ update keeps it to rounding (measured drift
 * over 20 beats at dt 0.02: below 1e-11 mM). Without the K+ stimulus it
 * moves by the stimulus charge, 2000 pA x 2 ms / (F V_i) = 3.03e-3 mM per
 * beat. */
START_TEST(test_charge_conservation)
{
    crn1998_params p;
    crn1998_default_params(&p);
    for (int carries = 1; carries >= 0; --carries) {
        p.stim_carries_K = carries;
        double y[CRN1998_N_STATES];
        crn1998_initial_state(y);
        const double q0 = crn1998_charge_mM(&p, y);
        const int beats = 20;
        const double dt_ms = 0.02;
        const long steps_beat = lround(BCL_MS / dt_ms), steps_stim = lround(STIM_MS / dt_ms);
        for (int k = 0; k < beats; ++k)
            for (long n = 0; n < steps_beat; ++n)
                crn1998_step(&p, y, dt_ms, n < steps_stim ? STIM_PA : 0.0, 0.0, 0.0);
        const double dq = crn1998_charge_mM(&p, y) - q0;
        const double per_beat_stim = STIM_PA * STIM_MS / (p.F * 0.68 * p.V_cell_um3);
        printf("charge drift over %d beats, stim_carries_K %d: %.3e mM\n", beats,
               carries, dq);
        if (carries)
            ck_assert_double_le(fabs(dq), 1e-9);
        else
            ck_assert_double_eq_tol(dq, -beats * per_beat_stim, 1e-9);
    }
    /* The check is sensitive: plain forward Euler on the free Ca2+ loses
     * charge (measured -3.5e-3 mM over these 20 beats at dt 0.02). */
    p.stim_carries_K = 1;
    p.step_ca_totals = 0;
    double y[CRN1998_N_STATES];
    crn1998_initial_state(y);
    const double q0 = crn1998_charge_mM(&p, y);
    for (int k = 0; k < 20; ++k)
        for (long n = 0; n < lround(BCL_MS / 0.02); ++n)
            crn1998_step(&p, y, 0.02, n < lround(STIM_MS / 0.02) ? STIM_PA : 0.0, 0.0, 0.0);
    printf("charge drift over 20 beats, plain forward Euler on free Ca2+: %.3e mM\n",
           crn1998_charge_mM(&p, y) - q0);
    ck_assert_double_lt(crn1998_charge_mM(&p, y) - q0, -1e-3);
}
END_TEST

/* Myokit's stored state of its CRN model (myokit/models
 * c/courtemanche-1998.mmt, version 20230323): the 1 Hz steady state of its
 * protocol (0.5 ms of 2 x 4618 pA from t = 50 ms, stimulus carried by K+),
 * taken at t = 0 of a beat. An independent implementation of the same
 * CellML equations, so one beat of ours from it must return to it. u is
 * left out: Myokit stores -1.98e-40, rounding noise around 0. */
static const double myokit_state[CRN1998_N_STATES] = {
    [CRN1998_V] = -81.9463303822041098, [CRN1998_M] = 2.56385228666526068e-03,
    [CRN1998_H] = 9.70298907063270155e-01, [CRN1998_J] = 9.81123905023234988e-01,
    [CRN1998_OA] = 2.91755626557170314e-02, [CRN1998_OI] = 9.99342865333055497e-01,
    [CRN1998_UA] = 4.58838038240151104e-03, [CRN1998_UI] = 9.91468962753066063e-01,
    [CRN1998_XR] = 8.33819909884048389e-04, [CRN1998_XS] = 1.86683180787284714e-02,
    [CRN1998_D] = 1.24231529593716656e-04, [CRN1998_F] = 9.51907788168154578e-01,
    [CRN1998_FCA] = 7.39682838459564729e-01, [CRN1998_U] = 0.0,
    [CRN1998_VREL] = 1.0, [CRN1998_W] = 9.99233799248152699e-01,
    [CRN1998_NAI] = 1.38169746305367962e+01, [CRN1998_KI] = 1.36355229902154434e+02,
    [CRN1998_CAI] = 1.23092247890489894e-04, [CRN1998_CA_UP] = 1.54668119199095355e+00,
    [CRN1998_CA_REL] = 1.07650740580354909e+00};

/* Measured: after one GSL beat the largest relative change of a state is
 * 1.32e-5 (xr); our own 3000-beat GSL steady state
 * at that phase matches Myokit's to 2.6e-5 relative (xr) and < 1e-5 in
 * every other state but u. Bound: 3e-5, about twice the measured change. */
START_TEST(test_myokit_steady_state)
{
    crn1998_params p;
    crn1998_default_params(&p);
    crn_ode_args args = {&p, 0.0};
    gsl_odeiv2_system sys = {crn_gsl_rhs, NULL, CRN1998_N_STATES, &args};
    gsl_odeiv2_driver *drv = gsl_odeiv2_driver_alloc_y_new(
        &sys, gsl_odeiv2_step_rk8pd, 1e-4, 1e-10, 1e-10);
    ck_assert_ptr_nonnull(drv);
    gsl_odeiv2_driver_set_hmax(drv, 0.25);
    double y[CRN1998_N_STATES];
    memcpy(y, myokit_state, sizeof y);
    const double edges_ms[4] = {0.0, 50.0, 50.5, 1000.0};
    double t = 0.0;
    for (int seg = 0; seg < 3; ++seg) {
        args.I_stim_pA = (seg == 1) ? 2.0 * 4618.0 : 0.0;
        gsl_odeiv2_driver_reset(drv);
        ck_assert_int_eq(gsl_odeiv2_driver_apply(drv, &t, edges_ms[seg + 1], y),
                         GSL_SUCCESS);
    }
    gsl_odeiv2_driver_free(drv);
    double worst = 0.0;
    int worst_s = 0;
    for (int s = 0; s < CRN1998_N_STATES; ++s) {
        if (s == CRN1998_U) continue;
        const double rel = fabs(y[s] - myokit_state[s]) / fabs(myokit_state[s]);
        if (rel > worst) { worst = rel; worst_s = s; }
    }
    printf("one beat from Myokit's steady state: largest relative change %.2e (%s)\n",
           worst, crn1998_state_name(worst_s));
    fflush(stdout);
    ck_assert_double_lt(worst, 3e-5);
}
END_TEST

/* The paper's 2 nA is "twice diastolic threshold": 2 nA fires from the
 * initial state, 1 nA does not (measured threshold 1.05-1.1 nA). */
START_TEST(test_stimulus_threshold)
{
    crn1998_params p;
    crn1998_default_params(&p);
    crn_samples s = {0};
    double vmax;
    run_stepper(&p, 0.01, STIM_PA, 1, &s, &vmax);
    ck_assert_double_gt(vmax, 0.0);
    run_stepper(&p, 0.01, 0.5 * STIM_PA, 1, &s, &vmax);
    ck_assert_double_lt(vmax, -40.0);
    crn_samples_free(&s);
}
END_TEST

/* ------------------------------------------------------------------ */
/* Singular points                                                     */
/* ------------------------------------------------------------------ */

START_TEST(test_singular_points)
{
    /* Analytic limits: k times the prefactor (or the tau formulas at 0). */
    const double limits[CRN1998_RATE_COUNT] = {
        0.32 * 10.0, 3.0e-4 * 5.0, 7.3898e-5 * 5.1237, 4.0e-5 * 17.0,
        3.5e-5 * 9.0, 1.0 / (0.035 * 6.24 * 2.0), 6.0 / (5.0 * 1.3)};
    /* The k of each x / (1 - exp(-x/k)) form: the window is |x| < 1e-4 k. */
    const double window_k_mV[CRN1998_RATE_COUNT] = {10.0, 5.0, 5.1237, 17.0,
                                                    9.0, 6.24, 5.0};
    for (int r = 0; r < CRN1998_RATE_COUNT; ++r) {
        const double V0 = crn1998_singular_point((crn1998_rate)r);
        const double at = crn1998_singular_rate((crn1998_rate)r, V0);
        ck_assert_msg(isfinite(at), "rate %d not finite at %g mV", r, V0);
        ck_assert_double_eq_tol(at, limits[r], 1e-12 * limits[r]);
        /* Just beside it (rates change by ~5% per mV here, so 1e-6
         * relative means within ~1e-5 mV): finite and within 1e-6. */
        const double offsets_mV[] = {1e-12, 1e-9, 1e-7, 5e-6};
        for (size_t i = 0; i < sizeof offsets_mV / sizeof offsets_mV[0]; ++i)
            for (int sgn = -1; sgn <= 1; sgn += 2) {
                const double side =
                    crn1998_singular_rate((crn1998_rate)r, V0 + sgn * offsets_mV[i]);
                ck_assert_msg(isfinite(side), "rate %d not finite beside %g", r, V0);
                ck_assert_msg(fabs(side - at) <= 1e-6 * fabs(at),
                              "rate %d: %.17g at %g mV vs %.17g at %+g mV", r, at,
                              V0, side, sgn * offsets_mV[i]);
            }
        /* No jump where the Taylor form hands over to expm1 (|x| = 1e-4 k):
         * the value at the edge is the mean of its neighbours 1e-7 mV away
         * on either side (a jump J would leave J/2; curvature leaves
         * ~1e-17). */
        for (int sgn = -1; sgn <= 1; sgn += 2) {
            const double edge = V0 + sgn * 1e-4 * window_k_mV[r];
            const double lo = crn1998_singular_rate((crn1998_rate)r, edge - 1e-7);
            const double mid = crn1998_singular_rate((crn1998_rate)r, edge);
            const double hi = crn1998_singular_rate((crn1998_rate)r, edge + 1e-7);
            ck_assert_msg(fabs(mid - 0.5 * (lo + hi)) <= 1e-13 * fabs(at),
                          "rate %d: jump of %g at the window edge %g mV", r,
                          2.0 * (mid - 0.5 * (lo + hi)), edge);
        }
        /* The whole model at that voltage: every rate and derivative finite. */
        crn1998_params p;
        crn1998_default_params(&p);
        double y[CRN1998_N_STATES], dydt[CRN1998_N_STATES];
        crn1998_initial_state(y);
        y[CRN1998_V] = V0;
        crn1998_rhs(&p, y, 0.0, 0.0, 0.0, dydt, NULL);
        for (int s = 0; s < CRN1998_N_STATES; ++s)
            ck_assert_msg(isfinite(dydt[s]), "d%s/dt not finite at V = %g",
                          crn1998_state_name(s), V0);
    }
}
END_TEST

/* ------------------------------------------------------------------ */
/* Module on a fake host                                               */
/* ------------------------------------------------------------------ */

#define N_TOTAL 5
#define N_POP 3
static const size_t pop_cells[N_POP] = {0, 2, 3};

typedef struct {
    double I_stim[N_TOTAL], I_gap[N_TOTAL], I_sac[N_TOTAL];
    double Vm[N_TOTAL], Cai[N_TOTAL], Cm[N_TOTAL];
    size_t chunk; /* parallel_for chunk size (0: one chunk) */
    int last_status;
    char last_error[512];
} fake_host_ctx;

static void fake_log(void *hctx, cardem_log_level level, const char *fmt, ...)
{
    (void)hctx;
    (void)level;
    va_list ap;
    va_start(ap, fmt);
    vfprintf(stderr, fmt, ap);
    va_end(ap);
    fputc('\n', stderr);
}

static int fake_error(void *hctx, int status, const char *fmt, ...)
{
    fake_host_ctx *h = hctx;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(h->last_error, sizeof h->last_error, fmt, ap);
    va_end(ap);
    h->last_status = status;
    return status;
}

static const double *fake_field_in(void *hctx, const char *name)
{
    fake_host_ctx *h = hctx;
    if (!strcmp(name, "I_stim")) return h->I_stim;
    if (!strcmp(name, "I_gap")) return h->I_gap;
    if (!strcmp(name, "I_sac")) return h->I_sac;
    fake_error(hctx, CARDEM_ELINK, "field %s not declared", name);
    return NULL;
}

static double *fake_field_out(void *hctx, const char *name)
{
    fake_host_ctx *h = hctx;
    if (!strcmp(name, "Vm")) return h->Vm;
    if (!strcmp(name, "Cai")) return h->Cai;
    if (!strcmp(name, "Cm")) return h->Cm;
    fake_error(hctx, CARDEM_ELINK, "field %s not declared as written", name);
    return NULL;
}

static int fake_parallel_for(void *hctx, size_t n, cardem_range_fn fn, void *arg)
{
    fake_host_ctx *h = hctx;
    const size_t chunk = h->chunk ? h->chunk : (n ? n : 1);
    for (size_t b = 0; b < n; b += chunk)
        fn(arg, b, b + chunk < n ? b + chunk : n);
    return CARDEM_OK;
}

/* Nobody writes anything for this host's instance (J_TRPN included): the
 * module keeps its own troponin buffer, as crn1998_step does. */
static long fake_field_writers(void *hctx, const char *name)
{
    (void)hctx;
    (void)name;
    return 0;
}

static const cardem_host fake_host = {.abi_major = CARDEM_ABI_MAJOR,
                                      .abi_minor = CARDEM_ABI_MINOR,
                                      .size = sizeof(cardem_host),
                                      .log = fake_log,
                                      .error = fake_error,
                                      .field_in = fake_field_in,
                                      .field_out = fake_field_out,
                                      .parallel_for = fake_parallel_for,
                                      .field_writers = fake_field_writers};

static void default_param_values(const cardem_module_desc *d, double *v)
{
    for (size_t i = 0; i < d->n_params; ++i)
        v[i] = d->params[i].default_value;
}

static void set_param(const cardem_module_desc *d, double *v, const char *name, double value)
{
    for (size_t i = 0; i < d->n_params; ++i)
        if (!strcmp(d->params[i].name, name)) {
            v[i] = value;
            return;
        }
    ck_abort_msg("no parameter %s", name);
}

static double param_default(const cardem_module_desc *d, const char *name)
{
    for (size_t i = 0; i < d->n_params; ++i)
        if (!strcmp(d->params[i].name, name)) return d->params[i].default_value;
    ck_abort_msg("no parameter %s", name);
    return NAN;
}

/* External currents of population cell k at step n (pA): distinct per cell
 * so that every input path is used. */
static void inputs(size_t k, long n, double *I_stim, double *I_gap, double *I_sac)
{
    *I_stim = (k != 1 && n < 200) ? STIM_PA : 0.0;
    *I_gap = (k == 1) ? 1500.0 * (n >= 100 && n < 400) : 0.0;
    *I_sac = (k == 2) ? 5.0 : 0.0;
}

START_TEST(test_descriptor)
{
    const cardem_module_desc *d = cardem_module_descriptor();
    ck_assert_uint_eq(d->abi_major, CARDEM_ABI_MAJOR);
    ck_assert_uint_eq(d->abi_minor, CARDEM_ABI_MINOR);
    ck_assert_str_eq(d->name, "courtemanche1998");
    ck_assert_str_eq(d->version, "2.1.0");
    ck_assert_int_eq(d->stage, CARDEM_STAGE_IONIC);
    ck_assert(d->ops.create != NULL);
    ck_assert(d->ops.step != NULL);
    ck_assert(d->ops.states != NULL);
    ck_assert(d->ops.destroy != NULL);
    for (size_t i = 0; i < d->n_params; ++i) {
        const cardem_param_decl *q = &d->params[i];
        ck_assert_msg(q->min <= q->default_value && q->default_value <= q->max,
                      "parameter %s default outside its range", q->name);
        ck_assert_ptr_nonnull(q->unit);
        ck_assert_ptr_nonnull(q->doc);
    }
    /* Parameter defaults agree with the model's own defaults. */
    crn1998_params p;
    crn1998_default_params(&p);
    ck_assert_double_eq(param_default(d, "g_Na"), p.g_Na);
    ck_assert_double_eq(param_default(d, "g_CaL"), p.g_CaL);
    ck_assert_double_eq(param_default(d, "I_NaK_max"), p.I_NaK_max);
    ck_assert_double_eq(param_default(d, "Cm_pF"), p.Cm_pF);
    ck_assert_double_eq(param_default(d, "T_K"), p.T_K);
    /* module 2.0.0: rl2 (2 in CRN1998_SCHEMES) with the rate table (1) */
    ck_assert_double_eq(param_default(d, "scheme"), 2.0);
    ck_assert_double_eq(param_default(d, "rates"), 1.0);
    ck_assert_uint_eq(d->n_fields, 7);
}
END_TEST

START_TEST(test_module_matches_stepper)
{
    const cardem_module_desc *d = cardem_module_descriptor();
    double values[64];
    ck_assert_uint_le(d->n_params, 64);
    default_param_values(d, values);
    /* crn1998_step is the published scheme: rush_larsen (0), rates direct (0) */
    set_param(d, values, "scheme", 0.0);
    set_param(d, values, "rates", 0.0);
    const double dt_ms = 0.01;
    const long n_steps = 2000;

    /* Two runs with different chunkings must agree bit for bit with each
     * other and with crn1998_step called directly. */
    double V_run[2][N_POP], state_run[2][CRN1998_N_STATES][N_POP];
    for (int run = 0; run < 2; ++run) {
        fake_host_ctx h = {0};
        h.chunk = run ? 1 : 0;
        cardem_module_ctx ctx = {&fake_host, &h, "ionic[test]", N_TOTAL, N_POP,
                                 pop_cells, values, dt_ms, 1};
        void *inst = NULL;
        ck_assert_int_eq(d->ops.create(&ctx, &inst), CARDEM_OK);
        ck_assert_int_eq(d->ops.init(inst), CARDEM_OK);
        for (size_t k = 0; k < N_POP; ++k)
            ck_assert_double_eq(h.Vm[pop_cells[k]], -81.18);
        for (long n = 0; n < n_steps; ++n) {
            for (size_t k = 0; k < N_POP; ++k)
                inputs(k, n, &h.I_stim[pop_cells[k]], &h.I_gap[pop_cells[k]],
                       &h.I_sac[pop_cells[k]]);
            ck_assert_int_eq(d->ops.step(inst, n * dt_ms, dt_ms), CARDEM_OK);
        }
        cardem_state_array st[CRN1998_N_STATES];
        ck_assert_uint_eq(d->ops.states(inst, NULL), CRN1998_N_STATES);
        ck_assert_uint_eq(d->ops.states(inst, st), CRN1998_N_STATES);
        for (int s = 0; s < CRN1998_N_STATES; ++s) {
            ck_assert_str_eq(st[s].name, crn1998_state_name(s));
            ck_assert_uint_eq(st[s].length, N_POP);
            ck_assert_int_eq(st[s].per_cell, 1);
            memcpy(state_run[run][s], st[s].data, N_POP * sizeof(double));
        }
        for (size_t k = 0; k < N_POP; ++k) {
            V_run[run][k] = h.Vm[pop_cells[k]];
            ck_assert_double_eq(h.Vm[pop_cells[k]], st[CRN1998_V].data[k]);
            ck_assert_double_eq(h.Cai[pop_cells[k]], st[CRN1998_CAI].data[k]);
        }
        /* Cells outside the population are untouched. */
        ck_assert_double_eq(h.Vm[1], 0.0);
        ck_assert_double_eq(h.Vm[4], 0.0);

        /* restored: edited states reach the fields. */
        st[CRN1998_V].data[1] = -70.0;
        st[CRN1998_CAI].data[1] = 2e-4;
        ck_assert_int_eq(d->ops.restored(inst), CARDEM_OK);
        ck_assert_double_eq(h.Vm[2], -70.0);
        ck_assert_double_eq(h.Cai[2], 2e-4);
        d->ops.destroy(inst);
    }
    ck_assert_mem_eq(state_run[0], state_run[1], sizeof state_run[0]);

    crn1998_params p;
    crn1998_default_params(&p);
    for (size_t k = 0; k < N_POP; ++k) {
        double y[CRN1998_N_STATES];
        crn1998_initial_state(y);
        for (long n = 0; n < n_steps; ++n) {
            double Is, Ig, Isac;
            inputs(k, n, &Is, &Ig, &Isac);
            crn1998_step(&p, y, dt_ms, Is, Ig, Isac);
        }
        for (int s = 0; s < CRN1998_N_STATES; ++s)
            ck_assert_msg(memcmp(&y[s], &state_run[0][s][k], sizeof(double)) == 0,
                          "cell %zu state %s: direct %.17g module %.17g", k,
                          crn1998_state_name(s), y[s], state_run[0][s][k]);
        ck_assert_double_eq(V_run[0][k], y[CRN1998_V]);
    }
    /* The gap-current-driven cell fired, so I_gap is used with its sign. */
    ck_assert_double_gt(state_run[0][CRN1998_V][1], -30.0);
}
END_TEST

START_TEST(test_module_refuses_large_dt)
{
    const cardem_module_desc *d = cardem_module_descriptor();
    double values[64];
    default_param_values(d, values);
    fake_host_ctx h = {0};
    cardem_module_ctx ctx = {&fake_host, &h, "ionic[test]", N_TOTAL, N_POP,
                             pop_cells, values, 0.2, 1};
    void *inst = (void *)&h;
    ck_assert_int_eq(d->ops.create(&ctx, &inst), CARDEM_EUNSTABLE);
    ck_assert_ptr_null(inst);
    ck_assert_int_eq(h.last_status, CARDEM_EUNSTABLE);
    ck_assert_ptr_nonnull(strstr(h.last_error, "dt_ms"));
    /* The bound follows the conductances: x10 g_Na lowers it below 0.02. */
    ctx.dt_ms = 0.02;
    for (size_t i = 0; i < d->n_params; ++i)
        if (!strcmp(d->params[i].name, "g_Na")) values[i] = 78.0;
    ck_assert_int_eq(d->ops.create(&ctx, &inst), CARDEM_EUNSTABLE);
    default_param_values(d, values);
    ctx.dt_ms = 0.1;
    ck_assert_int_eq(d->ops.create(&ctx, &inst), CARDEM_OK);
    d->ops.destroy(inst);
}
END_TEST

static Suite *crn1998_suite(void)
{
    Suite *s = suite_create("crn1998");
    TCase *tc = tcase_create("reference");
    tcase_set_timeout(tc, 120);
    tcase_add_test(tc, test_step_vs_reference);
    tcase_add_test(tc, test_stimulus_threshold);
    tcase_add_test(tc, test_charge_conservation);
    tcase_add_test(tc, test_myokit_steady_state);
    suite_add_tcase(s, tc);
    tc = tcase_create("singular");
    tcase_add_test(tc, test_singular_points);
    suite_add_tcase(s, tc);
    tc = tcase_create("module");
    tcase_add_test(tc, test_descriptor);
    tcase_add_test(tc, test_module_matches_stepper);
    tcase_add_test(tc, test_module_refuses_large_dt);
    suite_add_tcase(s, tc);
    return s;
}

int main(void)
{
    SRunner *sr = srunner_create(crn1998_suite());
    srunner_run_all(sr, CK_NORMAL);
    const int failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed ? EXIT_FAILURE : EXIT_SUCCESS;
}
