/*
 * test_colman2013.c — numerical stability of the colman2013 model (the
 * CRN-family kernel in its Maleckar/Colman configuration): rapid pacing,
 * premature stimuli, the removable singularities, a long run with the
 * concentrations in physiological bounds, and the refusal of a dt beyond
 * the forward-Euler bound. The module source is compiled in, so the
 * parameters reach the kernel exactly as in a simulation.
 *
 * Protocol: stimulus 2 nA (20 pA/pF at 100 pF) for 2 ms, as in
 * Brocklehurst et al.; I_stim is carried by K+ (stim_carries_K, default),
 * so Ki has a steady state (Hund et al. 2001). dt 0.02 ms unless stated.
 */
#include "colman_config.h"
#include "crn1998_model.h"
#include "crn_reference.h"

#include <cardem/module.h>

#include <check.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* The module's exported function (colman2013.c is compiled in). */
const cardem_module_desc *cardem_module_descriptor(void);

#define STIM_PA 2000.0
#define STIM_MS 2.0
#define DT_MS 0.02

/* ------------------------------------------------------------------ */
/* A minimal host: create only needs error and log.                    */
/* ------------------------------------------------------------------ */

static char last_error[512];

static void quiet_log(void *hctx, cardem_log_level level, const char *fmt, ...)
{
    (void)hctx;
    (void)level;
    (void)fmt;
}

static int record_error(void *hctx, int status, const char *fmt, ...)
{
    (void)hctx;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(last_error, sizeof last_error, fmt, ap);
    va_end(ap);
    return status;
}

static const cardem_host create_host = {.abi_major = CARDEM_ABI_MAJOR,
                                        .abi_minor = CARDEM_ABI_MINOR,
                                        .size = sizeof(cardem_host),
                                        .log = quiet_log,
                                        .error = record_error};

static int param_index(const cardem_module_desc *d, const char *name)
{
    for (size_t i = 0; i < d->n_params; ++i)
        if (!strcmp(d->params[i].name, name)) return (int)i;
    ck_abort_msg("no parameter %s", name);
    return -1;
}

/* One stimulus at t = 0 of a period of length period_ms; returns V_max
 * after the stimulus and the largest dV/dt (RHS) in the period. Asserts
 * every state stays finite. */
static double run_period(const crn1998_params *p, double y[CRN1998_N_STATES],
                         double period_ms, double dt_ms, double *dVdt_max)
{
    const long steps = lround(period_ms / dt_ms), stim = lround(STIM_MS / dt_ms);
    double vmax = -INFINITY, dmax = -INFINITY;
    for (long n = 0; n < steps; ++n) {
        const double dV = crn1998_step(p, y, dt_ms, n < stim ? STIM_PA : 0.0, 0.0, 0.0);
        if (dV > dmax) dmax = dV;
        if (n >= stim && y[CRN1998_V] > vmax) vmax = y[CRN1998_V];
        if (!isfinite(y[CRN1998_V]) || fabs(y[CRN1998_V]) > 200.0) {
            for (int s = 0; s < CRN1998_N_STATES; ++s)
                ck_assert_msg(isfinite(y[s]), "%s not finite", crn1998_state_name(s));
            ck_abort_msg("V = %g mV", y[CRN1998_V]);
        }
    }
    if (dVdt_max) *dVdt_max = dmax;
    return vmax;
}

/* A beat "captures" when the upstroke is regenerative: V_max after the
 * stimulus above 0 mV and dV/dt max above twice what the stimulus alone
 * gives (20 mV/ms), i.e. INa fired. */
#define CAPTURE_DVDT 40.0

static void check_bounds(const double y[CRN1998_N_STATES], const char *when)
{
    ck_assert_msg(y[CRN1998_NAI] > 5.0 && y[CRN1998_NAI] < 25.0, "%s: Nai %g", when,
                  y[CRN1998_NAI]);
    ck_assert_msg(y[CRN1998_KI] > 120.0 && y[CRN1998_KI] < 150.0, "%s: Ki %g", when,
                  y[CRN1998_KI]);
    ck_assert_msg(y[CRN1998_CAI] > 1e-5 && y[CRN1998_CAI] < 5e-3, "%s: Cai %g", when,
                  y[CRN1998_CAI]);
    ck_assert_msg(y[CRN1998_CA_UP] > 0.0 && y[CRN1998_CA_UP] < 15.0, "%s: Ca_up %g", when,
                  y[CRN1998_CA_UP]);
    ck_assert_msg(y[CRN1998_CA_REL] > 0.0 && y[CRN1998_CA_REL] < 15.0, "%s: Ca_rel %g",
                  when, y[CRN1998_CA_REL]);
    for (int s = CRN1998_FIRST_GATE; s <= CRN1998_LAST_GATE; ++s)
        ck_assert_msg(y[s] >= 0.0 && y[s] <= 1.0, "%s: gate %s = %g", when,
                      crn1998_state_name(s), y[s]);
}

/* ------------------------------------------------------------------ */
/* Tests                                                               */
/* ------------------------------------------------------------------ */

START_TEST(test_defaults)
{
    const cardem_module_desc *d = cardem_module_descriptor();
    ck_assert_str_eq(d->name, "colman2013");
    ck_assert_str_eq(d->version, "1.7.0");
    ck_assert_int_eq(d->stage, CARDEM_STAGE_IONIC);
    crn1998_params p;
    colman_params(&p);
    ck_assert_double_eq(d->params[param_index(d, "g_Na")].default_value, p.g_Na);
    ck_assert_double_eq(d->params[param_index(d, "g_K1")].default_value, p.g_K1);
    ck_assert_double_eq(d->params[param_index(d, "g_to")].default_value, p.g_to);
    ck_assert_double_eq(d->params[param_index(d, "g_Kur")].default_value, p.g_Kur);
    ck_assert_double_eq(d->params[param_index(d, "g_Kr")].default_value, p.g_Kr);
    ck_assert_double_eq(d->params[param_index(d, "g_Ks")].default_value, p.g_Ks);
    ck_assert_double_eq(d->params[param_index(d, "g_bNa")].default_value, p.g_bNa);
    ck_assert_double_eq(d->params[param_index(d, "Ko")].default_value, p.Ko);
    ck_assert_double_eq(d->params[param_index(d, "g_CaL")].default_value, p.g_CaL);
    ck_assert_double_eq(d->params[param_index(d, "clamp_Nai_Ki")].default_value,
                        p.clamp_Nai_Ki);
    ck_assert_double_eq(d->params[param_index(d, "scheme")].default_value, p.scheme);
    ck_assert_double_eq(d->params[param_index(d, "rates")].default_value, p.rate_table);
    const cardem_param_decl *ct = &d->params[param_index(d, "celltype")];
    ck_assert_int_eq(ct->type, CARDEM_PARAM_CHOICE);
    ck_assert_str_eq(ct->choices, "RA|PM|CT|RAA|AVR|BB|LA|AS|LAA|PV");
    ck_assert_double_eq(ct->default_value, 0.0);
    const cardem_param_decl *ik1 = &d->params[param_index(d, "ik1")];
    ck_assert_int_eq(ik1->type, CARDEM_PARAM_CHOICE);
    ck_assert_str_eq(ik1->choices, "crn1998|maleckar2009");
    ck_assert_double_eq(ik1->default_value, p.ik1_form);
    for (size_t i = 0; i < d->n_params; ++i) {
        const cardem_param_decl *q = &d->params[i];
        ck_assert_msg(q->min <= q->default_value && q->default_value <= q->max,
                      "parameter %s default outside its range", q->name);
    }
}
END_TEST

/* IK1 of both forms against their published formulas, written out here
 * from the papers (not from crn1998_model.c), over -120..+40 mV and at two
 * Ki (E_K -91.6 and -84.6 mV at Ko 4.5): CRN 1998 eq. 35, and Nygren et al.
 * 1998 Table 10 as Maleckar et al. 2009 keep it, g (Ko/1 mM)^0.4457 (V - E_K)
 * / (1 + exp(1.5 (V - E_K + 3.6) F/RT)). Also where each rectifies: the
 * outward peak of CRN's is fixed in V (near -70 mV at E_K -91.6), the
 * Maleckar form's moves with E_K (22 mV above it). */
START_TEST(test_ik1_forms)
{
    for (int form = 0; form < 2; ++form) {
        crn1998_params p;
        colman_params(&p);
        p.ik1_form = form;
        p.g_K1 = form ? 0.062 : 0.1;
        const double RTF = p.R * p.T_K / p.F;
        for (int ki = 0; ki < 2; ++ki) {
            double y[CRN1998_N_STATES];
            colman_initial_state(&p, y);
            y[CRN1998_KI] = ki ? 100.0 : 139.0;
            const double E_K = RTF * log(p.Ko / y[CRN1998_KI]);
            double V_peak = 0.0, I_peak = -1e9;
            for (double V = -120.0; V <= 40.0; V += 0.25) {
                y[CRN1998_V] = V;
                crn1998_eval_out o;
                crn1998_currents c;
                crn1998_eval(&p, y, 0.0, 0.0, 0.0, &o, &c);
                const double ref =
                    form ? p.g_K1 * pow(p.Ko, 0.4457) * (V - E_K) /
                               (1.0 + exp(1.5 * (V - E_K + 3.6) / RTF))
                         : p.g_K1 * (V - E_K) / (1.0 + exp(0.07 * (V + 80.0)));
                ck_assert_msg(fabs(c.I_K1 - ref) <= 1e-13 * fmax(1.0, fabs(ref)),
                              "IK1 form %d at %g mV: %.17g, formula %.17g", form, V, c.I_K1, ref);
                if (c.I_K1 > I_peak) { I_peak = c.I_K1; V_peak = V; }
            }
            if (form)
                ck_assert_double_le(fabs(V_peak - E_K - 22.0), 1.5);
            else if (!ki)
                ck_assert_double_le(fabs(V_peak + 70.5), 1.5);
        }
    }
}
END_TEST

/* 4 Hz (250 ms) for 40 beats after 10 beats at 1 Hz: stability and
 * bounds, and both cells follow 1:1 once adapted (1 Hz APD90 about 130 ms
 * control, 65 ms AF3; docs/models/colman2013.md; measured: 40 of 40). */
START_TEST(test_pacing_4hz)
{
    for (int set = 0; set < 2; ++set) {
        crn1998_params p;
        if (set) af3_params(&p); else colman_params(&p);
        double y[CRN1998_N_STATES];
        colman_initial_state(&p, y);
        for (int k = 0; k < 10; ++k)
            run_period(&p, y, 1000.0, DT_MS, NULL);
        int captured = 0, captured_last10 = 0;
        for (int k = 0; k < 40; ++k) {
            double dmax;
            const double vmax = run_period(&p, y, 250.0, DT_MS, &dmax);
            const int cap = vmax > 0.0 && dmax > CAPTURE_DVDT;
            captured += cap;
            if (k >= 30) captured_last10 += cap;
            check_bounds(y, set ? "AF3 4 Hz" : "control 4 Hz");
        }
        printf("4 Hz, %s: %d of 40 beats captured (%d of the last 10)\n",
               set ? "AF3" : "control", captured, captured_last10);
        ck_assert_int_gt(captured, 0);
        ck_assert_int_eq(captured_last10, 10);
    }
}
END_TEST

/* Shortest S1-S2 interval that captures, by bisection to 1 ms after 10 S1
 * beats at 1 Hz; every trial stays finite (run_period asserts it). */
START_TEST(test_s1s2)
{
    double hi_control = 0.0;
    for (int set = 0; set < 2; ++set) {
        crn1998_params p;
        if (set) af3_params(&p); else colman_params(&p);
        double y0[CRN1998_N_STATES], y[CRN1998_N_STATES];
        colman_initial_state(&p, y0);
        for (int k = 0; k < 10; ++k)
            run_period(&p, y0, 1000.0, DT_MS, NULL);
        double lo = 20.0, hi = 1000.0; /* lo: no capture, hi: capture */
        while (hi - lo > 1.0) {
            const double s2 = 0.5 * (lo + hi);
            memcpy(y, y0, sizeof y);
            run_period(&p, y, s2, DT_MS, NULL); /* S1 beat */
            double dmax;
            const double vmax = run_period(&p, y, 400.0, DT_MS, &dmax);
            check_bounds(y, "S2");
            if (vmax > 0.0 && dmax > CAPTURE_DVDT) hi = s2; else lo = s2;
        }
        printf("S1-S2, %s: shortest capturing S2 interval %.0f ms\n",
               set ? "AF3" : "control", hi);
        ck_assert_double_gt(hi, 50.0);
        ck_assert_double_lt(hi, 900.0);
        if (set) /* AF3 shortens refractoriness (APD90 far below control) */
            ck_assert_double_lt(hi, hi_control);
        else
            hi_control = hi;
    }
}
END_TEST

/* Every removable singularity of the CRN rates the kernel still uses
 * (alpha_m, xr, xs rates, tau_d, tau_w; the Maleckar Ito/IKur have none:
 * Gaussians and logistic functions only), with every cell type and AF
 * factor set: the whole right-hand side is finite at exactly those
 * voltages, and at the IKs steady-state point moved by LA's shift. */
START_TEST(test_singular_points)
{
    const cardem_module_desc *d = cardem_module_descriptor();
    const char *types = d->params[param_index(d, "celltype")].choices;
    int n_types = 1;
    for (const char *c = types; *c; ++c) n_types += *c == '|';
    double V[CRN1998_RATE_COUNT + 2];
    for (int r = 0; r < CRN1998_RATE_COUNT; ++r)
        V[r] = crn1998_singular_point((crn1998_rate)r);
    V[CRN1998_RATE_COUNT] = 19.9 - 13.43; /* LA-shifted IKs midpoint */
    V[CRN1998_RATE_COUNT + 1] = -40.0;    /* INa h/j branch point */
    for (int t = 0; t < n_types; ++t)
        for (int set = 0; set < 2; ++set) {
            double values[64];
            ck_assert_uint_le(d->n_params, 64);
            for (size_t i = 0; i < d->n_params; ++i)
                values[i] = d->params[i].default_value;
            values[param_index(d, "celltype")] = t;
            if (set) { /* AF1: the set with shifts and tau scale */
                values[param_index(d, "g_CaL_scale")] = 0.3;
                values[param_index(d, "Ito_act_shift")] = 16.0;
                values[param_index(d, "tau_f_scale")] = 1.62;
            }
            /* The module accepts the type and set and publishes 21 + dVdt. */
            cardem_module_ctx ctx = {&create_host, NULL, "ionic[test]", 1, 1,
                                     (const size_t[]){0}, values, DT_MS, 1};
            void *inst = NULL;
            ck_assert_int_eq(d->ops.create(&ctx, &inst), CARDEM_OK);
            cardem_state_array st[CRN1998_N_STATES + 1];
            ck_assert_uint_eq(d->ops.states(inst, st), CRN1998_N_STATES + 1);
            ck_assert_str_eq(st[CRN1998_N_STATES].name, "dVdt");
            ck_assert_str_eq(st[CRN1998_OA].name, "r");
            d->ops.destroy(inst);
            crn1998_params p;
            colman_params(&p);
            for (size_t k = 0; k < sizeof V / sizeof V[0]; ++k) {
                double y[CRN1998_N_STATES], dydt[CRN1998_N_STATES];
                colman_initial_state(&p, y);
                y[CRN1998_V] = V[k];
                p.IKs_act_shift_mV = (t == 6) ? -13.43 : 0.0; /* LA */
                p.IKs_act_k_scale = (t == 6) ? 0.5 : 1.0;
                p.tau_f_scale = set ? 1.62 : 1.0;
                p.Ito_act_shift_mV = set ? 16.0 : 0.0;
                crn1998_rhs(&p, y, 0.0, 0.0, 0.0, dydt, NULL);
                for (int s = 0; s < CRN1998_N_STATES; ++s)
                    ck_assert_msg(isfinite(dydt[s]), "type %d: d%s/dt not finite at %.17g mV",
                                  t, crn1998_state_name(s), V[k]);
                double y2[CRN1998_N_STATES];
                memcpy(y2, y, sizeof y2);
                crn1998_step(&p, y2, DT_MS, 0.0, 0.0, 0.0);
                for (int s = 0; s < CRN1998_N_STATES; ++s)
                    ck_assert_msg(isfinite(y2[s]), "type %d: %s not finite after a step at %g mV",
                                  t, crn1998_state_name(s), V[k]);
            }
        }
}
END_TEST

/* Long run: LONG_BEATS at 1 Hz from the initial state, dt 0.025 ms, with
 * the concentrations checked after every beat, in both Na+ modes. Dynamic
 * Nai/Ki: charge conserved to rounding. Clamped (the default): Nai and Ki
 * stay at their initial values bit for bit, and the cell reaches a steady
 * state (repolarisation time of the last two of 100 beats within 0.1 ms;
 * measured: below 0.001 ms). */
#ifndef LONG_BEATS
#define LONG_BEATS 300
#endif

/* Time from the stimulus onset to the first downward crossing of -70 mV
 * after the peak: a cheap repolarisation marker for the steady-state check. */
static double run_beat_repol(const crn1998_params *p, double y[CRN1998_N_STATES],
                             double *dVdt_max, double *vmax)
{
    const double dt_ms = 0.025;
    const long steps = lround(1000.0 / dt_ms), stim = lround(STIM_MS / dt_ms);
    double t_repol = NAN, dmax = -INFINITY, vm = -INFINITY;
    for (long n = 0; n < steps; ++n) {
        const double V0 = y[CRN1998_V];
        const double dV = crn1998_step(p, y, dt_ms, n < stim ? STIM_PA : 0.0, 0.0, 0.0);
        if (dV > dmax) dmax = dV;
        if (n >= stim && y[CRN1998_V] > vm) vm = y[CRN1998_V];
        if (isnan(t_repol) && vm > 0.0 && V0 >= -70.0 && y[CRN1998_V] < -70.0)
            t_repol = n * dt_ms;
        if (!isfinite(y[CRN1998_V])) /* ck_assert writes a mark per call: not in the loop */
            ck_abort_msg("V not finite at step %ld", n);
    }
    *dVdt_max = dmax;
    *vmax = vm;
    return t_repol;
}

START_TEST(test_long_run)
{
    for (int clamp = 0; clamp <= 1; ++clamp) {
        crn1998_params p;
        colman_params(&p);
        p.clamp_Nai_Ki = clamp;
        double y[CRN1998_N_STATES];
        colman_initial_state(&p, y);
        const double q0 = crn1998_charge_mM(&p, y);
        const double nai0 = y[CRN1998_NAI], ki0 = y[CRN1998_KI];
        double nai_prev = y[CRN1998_NAI], repol_prev = NAN, repol = NAN;
        /* Clamped, the cell settles within ~100 beats: 100 keep the test short. */
        const int beats = clamp ? 100 : LONG_BEATS;
        for (int k = 0; k < beats; ++k) {
            double dmax, vmax;
            repol_prev = repol;
            repol = run_beat_repol(&p, y, &dmax, &vmax);
            ck_assert_msg(vmax > 0.0 && dmax > CAPTURE_DVDT, "beat %d did not capture", k + 1);
            check_bounds(y, clamp ? "long run, clamped" : "long run, dynamic");
            if (k == beats - 2) nai_prev = y[CRN1998_NAI];
        }
        const double dq = crn1998_charge_mM(&p, y) - q0;
        printf("long run, %d beats, Nai/Ki %s: Nai %.4f Ki %.4f Cai %.3e mM, Nai "
               "drift in the last beat %.2e mM, charge drift %.2e mM, repolarisation "
               "to -70 mV at %.2f ms (last beat change %+.3f ms)\n",
               beats, clamp ? "clamped" : "dynamic", y[CRN1998_NAI], y[CRN1998_KI],
               y[CRN1998_CAI], y[CRN1998_NAI] - nai_prev, dq, repol, repol - repol_prev);
        if (clamp) {
            ck_assert(memcmp(&y[CRN1998_NAI], &nai0, sizeof nai0) == 0);
            ck_assert(memcmp(&y[CRN1998_KI], &ki0, sizeof ki0) == 0);
            ck_assert_double_lt(fabs(repol - repol_prev), 0.1);
        } else {
            ck_assert_double_lt(fabs(dq), 1e-8);
        }
    }
}
END_TEST

/* dt beyond 1 / sum of maximal conductances is refused at create with the
 * offending dt and the bound in the message; the bound follows the
 * parameters (g_Na, the largest term). Without the check the raw step
 * does blow up there: shown with the kernel directly. */
START_TEST(test_refuses_unstable_dt)
{
    const cardem_module_desc *d = cardem_module_descriptor();
    double values[64];
    for (size_t i = 0; i < d->n_params; ++i)
        values[i] = d->params[i].default_value;
    crn1998_params p;
    colman_params(&p);
    const double bound = crn1998_dt_max_ms(&p);
    printf("colman2013 forward-Euler bound: %.5f ms\n", bound);
    ck_assert_double_gt(bound, 0.05);
    ck_assert_double_lt(bound, 0.07);
    cardem_module_ctx ctx = {&create_host, NULL, "ionic[test]", 1, 1,
                             (const size_t[]){0}, values, 0.07, 1};
    void *inst = (void *)&ctx;
    last_error[0] = '\0';
    ck_assert_int_eq(d->ops.create(&ctx, &inst), CARDEM_EUNSTABLE);
    ck_assert_ptr_null(inst);
    ck_assert_ptr_nonnull(strstr(last_error, "dt_ms = 0.07"));
    char b[32];
    snprintf(b, sizeof b, "%.4g", bound);
    ck_assert_msg(strstr(last_error, b) != NULL, "bound %s not in '%s'", b, last_error);
    /* Half the g_Na: the bound roughly doubles and 0.07 is accepted. */
    values[param_index(d, "g_Na")] = 8.0;
    ck_assert_int_eq(d->ops.create(&ctx, &inst), CARDEM_OK);
    d->ops.destroy(inst);
    /* Twice the g_Na: 0.04 is refused. */
    values[param_index(d, "g_Na")] = 32.0;
    ctx.dt_ms = 0.04;
    ck_assert_int_eq(d->ops.create(&ctx, &inst), CARDEM_EUNSTABLE);

    /* What the refusal prevents: the unchecked step at 20x the bound on an
     * upstroke leaves the physiological range (V beyond E_Na or NaN). */
    double y[CRN1998_N_STATES];
    colman_initial_state(&p, y);
    int blew_up = 0;
    for (int n = 0; n < 200 && !blew_up; ++n) {
        crn1998_step(&p, y, 20.0 * bound, n < 2 ? STIM_PA : 0.0, 0.0, 0.0);
        blew_up = !isfinite(y[CRN1998_V]) || y[CRN1998_V] > 80.0 || y[CRN1998_V] < -150.0;
    }
    ck_assert_msg(blew_up, "the step at 20x the bound stayed physiological");
}
END_TEST

/* ------------------------------------------------------------------ */
/* Refusal of an unstable dt, per scheme                               */
/* ------------------------------------------------------------------ */

static int create_with(const char *scheme, double dt_ms)
{
    const cardem_module_desc *d = cardem_module_descriptor();
    double values[64];
    ck_assert_uint_le(d->n_params, 64);
    for (size_t i = 0; i < d->n_params; ++i) {
        values[i] = d->params[i].default_value;
        if (!strcmp(d->params[i].name, "scheme")) {
            /* choice value = position of the name in CRN1998_SCHEMES */
            const char *c = d->params[i].choices, *at = strstr(c, scheme);
            ck_assert_ptr_nonnull(at);
            int pos = 0;
            for (const char *q = c; q < at; ++q) pos += *q == '|';
            values[i] = pos;
        }
    }
    cardem_module_ctx ctx = {&create_host, NULL, "ionic[test]", 1, 1,
                             (const size_t[]){0}, values, dt_ms, 1};
    void *inst = NULL;
    last_error[0] = '\0';
    const int rc = d->ops.create(&ctx, &inst);
    if (inst) d->ops.destroy(inst);
    return rc;
}

/* Forward Euler on the gates keeps them in [0, 1] only for dt <= tau (the
 * same monotone criterion as the V bound). The smallest tau is tau_m at
 * -100 mV, 1.408 us: 0.001 ms is accepted, 0.002 refused naming the dt and
 * the bound; rush_larsen and rl2 accept 0.05 (V bound 0.0602 ms). */
START_TEST(test_refusal_per_scheme)
{
    crn1998_params p;
    double y0[CRN1998_N_STATES];
    colman_params(&p);
    colman_initial_state(&p, y0);
    int gate = -1;
    double at = 0.0;
    const double tau = crn1998_gate_tau_min_ms(&p, y0, CRN1998_TAU_SCAN_LO_MV,
                                               CRN1998_TAU_SCAN_HI_MV, &gate, &at);
    printf("smallest gate time constant: %.6g ms (%s at %g mV)\n", tau,
           crn1998_state_name(gate), at);
    ck_assert_int_eq(gate, CRN1998_M);
    ck_assert_double_gt(tau, 0.0013);
    ck_assert_double_lt(tau, 0.0015);

    ck_assert_int_eq(create_with("euler", 0.001), CARDEM_OK);
    ck_assert_int_eq(create_with("euler", 0.002), CARDEM_EUNSTABLE);
    ck_assert_ptr_nonnull(strstr(last_error, "dt_ms = 0.002"));
    ck_assert_ptr_nonnull(strstr(last_error, "scheme euler"));
    ck_assert_ptr_nonnull(strstr(last_error, "tau_m"));
    char b[32];
    snprintf(b, sizeof b, "%.4g", tau);
    ck_assert_msg(strstr(last_error, b) != NULL, "bound %s not in '%s'", b, last_error);
    ck_assert_int_eq(create_with("rush_larsen", 0.05), CARDEM_OK);
    ck_assert_int_eq(create_with("rl2", 0.05), CARDEM_OK);
    ck_assert_int_eq(create_with("rl2", 0.07), CARDEM_EUNSTABLE);
    ck_assert_ptr_nonnull(strstr(last_error, "scheme rl2"));

    /* What the euler refusal prevents: the kernel at 0.05 ms blows up. */
    p.scheme = CRN1998_SCHEME_EULER;
    const crn_protocol pr = {1000.0, 2.0, 2000.0, 1};
    crn_samples s = {0};
    ck_assert_int_eq(crn_run_stepper(&p, y0, 0.05, &pr, &s, NULL, NULL), -1);
    crn_samples_free(&s);
}
END_TEST

static Suite *colman2013_suite(void)
{
    Suite *s = suite_create("colman2013");
    TCase *tc = tcase_create("stability");
    tcase_set_timeout(tc, 280); /* per test; ctest allows 300 s for all: a loaded machine, not the code, was what timed out at 120 */
    tcase_add_test(tc, test_defaults);
    tcase_add_test(tc, test_ik1_forms);
    tcase_add_test(tc, test_pacing_4hz);
    tcase_add_test(tc, test_s1s2);
    tcase_add_test(tc, test_singular_points);
    tcase_add_test(tc, test_refuses_unstable_dt);
    tcase_add_test(tc, test_refusal_per_scheme);
    tcase_add_test(tc, test_long_run);
    suite_add_tcase(s, tc);
    return s;
}

int main(void)
{
    SRunner *sr = srunner_create(colman2013_suite());
    srunner_run_all(sr, CK_NORMAL);
    const int failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed ? EXIT_FAILURE : EXIT_SUCCESS;
}
