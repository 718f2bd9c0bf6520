/*
 * test_crn_schemes.c — the time-stepping schemes of the CRN-family kernel:
 * accuracy of colman2013's default (rl2 at dt 0.02 ms, rate table) and of
 * rl2 for
 * courtemanche1998 against the GSL reference (the per-scheme dt refusal
 * is in test_colman2013.c). Numbers: docs/performance.md, "Schemes and speed
 * against error" (studies/scheme_study.py, the same protocol and code,
 * crn_reference.c).
 */
#include "colman_config.h"
#include "crn1998_model.h"
#include "crn1998_simd.h"
#include "crn_reference.h"

#include <check.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* The recommended dt of docs/performance.md. */
#define DEFAULT_DT_MS 0.02

/* Largest |error| allowed, about twice the error measured with
 * studies/scheme_study.py (Debian 12, gcc 12, -O3), rounded up. */
typedef struct {
    const char *model;
    double APD90_ms, V_max_mV, dVdt_max, Cai_peak_pct;
} scheme_bound;

static const scheme_bound rl2_bounds[] = {
    /* measured: APD90 +0.036 ms, V_max -0.0688 mV, dV/dt max -0.313 mV/ms,
     * peak Cai -0.0080 % */
    {"crn", 0.08, 0.14, 0.7, 0.02},
    /* measured (colman2013 1.3.0: CRN INab, Nai 7.95, Ki 143.103 mM):
     * +0.0855, -0.0619, -0.485, +0.119 % */
    {"colman", 0.18, 0.13, 1.0, 0.24},
    /* measured: +0.0059, -0.0565, -2.90, +0.0286 % */
    {"colman_af3", 0.02, 0.12, 5.8, 0.06},
};

static void configure(const char *model, crn1998_params *p, double y0[CRN1998_N_STATES])
{
    if (!strcmp(model, "crn")) {
        crn1998_default_params(p);
        crn1998_initial_state(y0);
        return;
    }
    if (!strncmp(model, "colman_af3", 10)) af3_params(p); else colman_params(p);
    if (strstr(model, "_ik1m")) { /* the Maleckar 2009 IK1 (colman2013 `ik1: maleckar2009`) */
        p->ik1_form = CRN1998_IK1_MALECKAR2009;
        p->g_K1 = 0.062;
    }
    colman_initial_state(p, y0);
}

START_TEST(test_rl2_accuracy)
{
    const scheme_bound *e = &rl2_bounds[_i];
    crn1998_params p;
    double y0[CRN1998_N_STATES];
    configure(e->model, &p, y0);
    const crn_protocol pr = CRN_PROTOCOL_1HZ;
    crn_samples s = {0};
    ck_assert_int_eq(crn_run_reference(&p, y0, &pr, 1e-10, &s, NULL), 0);
    const crn_biomarkers ref = crn_beat_biomarkers(&s);
    p.scheme = CRN1998_SCHEME_RL2;
    ck_assert_int_eq(crn_run_stepper(&p, y0, DEFAULT_DT_MS, &pr, &s, NULL, NULL), 0);
    const crn_biomarkers b = crn_beat_biomarkers(&s);
    const double e_apd = b.APD90 - ref.APD90, e_vmax = b.V_max - ref.V_max;
    const double e_dv = b.dVdt_max - ref.dVdt_max;
    const double e_ca = 100.0 * (b.Cai_peak - ref.Cai_peak) / ref.Cai_peak;
    printf("%-10s rl2 dt %g: APD90 %+.4f ms, V_max %+.4f mV, dV/dt max %+.3f mV/ms, "
           "peak Cai %+.4f %%\n", e->model, DEFAULT_DT_MS, e_apd, e_vmax, e_dv, e_ca);
    ck_assert_double_le(fabs(e_apd), e->APD90_ms);
    ck_assert_double_le(fabs(e_vmax), e->V_max_mV);
    ck_assert_double_le(fabs(e_dv), e->dVdt_max);
    ck_assert_double_le(fabs(e_ca), e->Cai_peak_pct);
    /* The point of rl2: at the same dt, Rush-Larsen's errors are an order
     * of magnitude larger (measured x18-37 in APD90, x16-25 in V_max). */
    p.scheme = CRN1998_SCHEME_RUSH_LARSEN;
    ck_assert_int_eq(crn_run_stepper(&p, y0, DEFAULT_DT_MS, &pr, &s, NULL, NULL), 0);
    const crn_biomarkers r = crn_beat_biomarkers(&s);
    ck_assert_double_gt(fabs(r.APD90 - ref.APD90), 10.0 * fabs(e_apd));
    ck_assert_double_gt(fabs(r.V_max - ref.V_max), 10.0 * fabs(e_vmax));
    crn_samples_free(&s);
}
END_TEST

/* The rate table against the direct formulas over its whole range, every
 * 0.001 mV, for both Ito/IKur forms (CRN and Colman's Maleckar gates):
 * the interpolation error of x_inf and the relative error of tau stay
 * small everywhere but in the one 0.05 mV interval that straddles the
 * INa h/j branch point at -40 mV, where the formulas themselves jump
 * (measured maxima printed). */
START_TEST(test_rate_table)
{
    for (int form = 0; form < 2; ++form) {
        crn1998_params p;
        double y[CRN1998_N_STATES];
        configure(form ? "colman" : "crn", &p, y);
        crn1998_consts direct, table;
        crn1998_consts_init(&direct, &p);
        crn1998_consts_init(&table, &p);
        table.table_dt_ms = DEFAULT_DT_MS; /* as the modules build it: with the decays */
        ck_assert_int_eq(crn1998_rate_table_build(&table, &p), 0);
        double worst_inf = 0.0, worst_tau = 0.0, at_inf = 0.0, at_tau = 0.0;
        double worst_decay = 0.0, at_decay = 0.0, worst_exp_tau = 0.0;
        int g_inf = 0, g_tau = 0, g_decay = 0;
        long n_decay = 0, n_points = 0;
        for (long i = 0; i <= 180000; ++i) {
            y[CRN1998_V] = CRN1998_TAU_SCAN_LO_MV + 0.001 * (double)i;
            if (y[CRN1998_V] > -40.05 && y[CRN1998_V] < -39.95) continue; /* h/j jump */
            crn1998_eval_out a, b;
            crn1998_eval_k(&p, &direct, y, 0.0, 0.0, 0.0, &a, NULL);
            crn1998_eval_k(&p, &table, y, 0.0, 0.0, 0.0, &b, NULL);
            n_points += b.decay_dt_ms > 0.0;
            for (int g = 0; g < CRN1998_N_GATES; ++g) {
                const double di = fabs(a.inf[g] - b.inf[g]);
                const double dt = fabs(a.tau_ms[g] - b.tau_ms[g]) / a.tau_ms[g];
                if (di > worst_inf) { worst_inf = di; at_inf = y[CRN1998_V]; g_inf = g; }
                if (dt > worst_tau) { worst_tau = dt; at_tau = y[CRN1998_V]; g_tau = g; }
                /* The Rush-Larsen decays against exp(-dt/tau) of the direct tau;
                 * the gates outside the table (fCa, u, v) carry -1 (computed). */
                if (y[CRN1998_V] >= CRN1998_TAU_SCAN_HI_MV) { /* the last node: direct formulas */
                    ck_assert_double_eq(b.decay_dt_ms, 0.0);
                    continue;
                }
                ck_assert_double_eq(b.decay_dt_ms, DEFAULT_DT_MS);
                if (b.decay_full[g] < 0.0) {
                    ck_assert_double_lt(b.decay_half[g], 0.0);
                    continue;
                }
                n_decay++;
                const double ef = fabs(b.decay_full[g] - exp(-DEFAULT_DT_MS / a.tau_ms[g]));
                const double eh = fabs(b.decay_half[g] - exp(-0.5 * DEFAULT_DT_MS / a.tau_ms[g]));
                const double e = ef > eh ? ef : eh;
                /* what the table gave before: exp of the interpolated tau */
                const double eo = fabs(exp(-DEFAULT_DT_MS / b.tau_ms[g]) - exp(-DEFAULT_DT_MS / a.tau_ms[g]));
                if (eo > worst_exp_tau) worst_exp_tau = eo;
                if (e > worst_decay) { worst_decay = e; at_decay = y[CRN1998_V]; g_decay = g; }
            }
        }
        printf("rate table, %s: max |decay error| %.2e (exp of the interpolated tau: %.2e) (%s at %.3f mV; "
               "exp(-dt/tau), dt %g ms, %d gate values)\n", form ? "colman2013" : "courtemanche1998", worst_decay,
               worst_exp_tau,
               crn1998_state_name(CRN1998_FIRST_GATE + g_decay), at_decay, DEFAULT_DT_MS,
               (int)(n_decay / n_points));
        ck_assert_int_eq(n_decay, 12 * n_points); /* every tabulated gate, at every point */
        ck_assert_double_lt(worst_decay, 2e-6);
        ck_assert_double_le(worst_decay, worst_exp_tau); /* no worse than the table's tau was */
        printf("rate table, %s: max |x_inf error| %.2e (%s at %.3f mV), max tau "
               "error %.2e relative (%s at %.3f mV)\n", form ? "colman2013" : "courtemanche1998",
               worst_inf, crn1998_state_name(CRN1998_FIRST_GATE + g_inf), at_inf, worst_tau,
               crn1998_state_name(CRN1998_FIRST_GATE + g_tau), at_tau);
        ck_assert_double_lt(worst_inf, 4e-6);
        ck_assert_double_lt(worst_tau, 3e-5);
        crn1998_rate_table_free(&table);
    }
}
END_TEST

/* With the table, rl2 at dt 0.02 ms moves the biomarkers of colman2013 AF3
 * by far less than rl2's own error (measured: APD90 1.7e-4 ms, V_max
 * 8.3e-6 mV, dV/dt max 4.2e-4 mV/ms, peak Cai 3e-5 %). */
START_TEST(test_rate_table_biomarkers)
{
    crn1998_params p;
    double y0[CRN1998_N_STATES];
    configure("colman_af3", &p, y0);
    p.scheme = CRN1998_SCHEME_RL2;
    p.rate_table = 0;
    const crn_protocol pr = CRN_PROTOCOL_1HZ;
    crn_samples s = {0};
    ck_assert_int_eq(crn_run_stepper(&p, y0, DEFAULT_DT_MS, &pr, &s, NULL, NULL), 0);
    const crn_biomarkers d = crn_beat_biomarkers(&s);
    p.rate_table = 1;
    ck_assert_int_eq(crn_run_stepper(&p, y0, DEFAULT_DT_MS, &pr, &s, NULL, NULL), 0);
    const crn_biomarkers t = crn_beat_biomarkers(&s);
    printf("rate table vs direct, colman_af3 rl2 dt %g: APD90 %+.2e ms, V_max %+.2e mV, "
           "dV/dt max %+.2e mV/ms, peak Cai %+.2e %%\n", DEFAULT_DT_MS, t.APD90 - d.APD90,
           t.V_max - d.V_max, t.dVdt_max - d.dVdt_max,
           100.0 * (t.Cai_peak - d.Cai_peak) / d.Cai_peak);
    ck_assert_double_lt(fabs(t.APD90 - d.APD90), 1e-3);
    ck_assert_double_lt(fabs(t.V_max - d.V_max), 1e-4);
    ck_assert_double_lt(fabs(t.dVdt_max - d.dVdt_max), 5e-3);
    ck_assert_double_lt(fabs(t.Cai_peak - d.Cai_peak) / d.Cai_peak, 1e-5);
    crn_samples_free(&s);
}
END_TEST

/* The vector steps (crn1998_step4_rl2_table and crn1998_step8_rl2_table,
 * the modules' `simd: avx2` and `avx512`) against the scalar one, all rl2
 * with the rate table at dt 0.02 ms: biomarkers of the 10th beat at 1 Hz.
 * Not bit-identical (FMA, libmvec's exp and log, reciprocals of constant
 * divisors); bounds 100-200x the largest differences measured on the
 * development machine (AMD EPYC, Debian 12, gcc 12, glibc 2.36; printed
 * by the test; docs/performance.md, "SIMD across cells"). A width the CPU
 * cannot run is skipped with a line that says so. */
typedef struct {
    const char *model;
    double APD90_ms, V_max_mV, dVdt_max, Cai_peak_rel;
} simd_bound;

static const simd_bound simd_bounds[] = {
    /* measured, 4 and 8 lanes alike: APD90 -1.0e-11 ms, V_max +3.9e-14 mV, dV/dt max
     * +2.8e-13 mV/ms, peak Cai -1.3e-13 relative */
    {"crn", 1e-9, 1e-11, 1e-10, 1e-11},
    /* measured: -5.2e-12, +2.1e-14, +6.3e-13, -9.7e-14 */
    {"colman", 1e-9, 1e-11, 1e-10, 1e-11},
    /* measured: -1.1e-12, -2.8e-14, +4.8e-12, -1.7e-13 */
    {"colman_af3", 1e-9, 1e-11, 1e-10, 1e-11},
    /* measured (colman2013 with `ik1: maleckar2009`, g_K1 0.062): -1.2e-11, -6.4e-14, -1.1e-13, -8.8e-14 */
    {"colman_ik1m", 1e-9, 1e-11, 1e-10, 1e-11},
};
#define N_SIMD_BOUNDS ((int)(sizeof simd_bounds / sizeof simd_bounds[0]))

/* Loop index i of a vector-step test: lanes 4 for the first n, 8 after. */
static int simd_lanes_of(int i, int n) { return i < n ? CRN1998_LANES_AVX2 : CRN1998_LANES_AVX512; }

static int simd_skip(int lanes)
{
    if (crn1998_simd_supported(lanes))
        return 0;
    printf("simd: this CPU cannot run the %d-lane vector step; not run\n", lanes);
    return 1;
}

START_TEST(test_simd_biomarkers)
{
    const int lanes = simd_lanes_of(_i, N_SIMD_BOUNDS);
    if (simd_skip(lanes))
        return;
    const simd_bound *e = &simd_bounds[_i % N_SIMD_BOUNDS];
    crn1998_params p;
    double y0[CRN1998_N_STATES];
    configure(e->model, &p, y0);
    p.scheme = CRN1998_SCHEME_RL2;
    p.rate_table = 1;
    const crn_protocol pr = CRN_PROTOCOL_1HZ;
    crn_samples s = {0};
    ck_assert_int_eq(crn_run_stepper(&p, y0, DEFAULT_DT_MS, &pr, &s, NULL, NULL), 0);
    const crn_biomarkers a = crn_beat_biomarkers(&s);
    ck_assert_int_eq(crn_run_stepper_simd(&p, y0, DEFAULT_DT_MS, &pr, &s, NULL, NULL, lanes), 0);
    const crn_biomarkers v = crn_beat_biomarkers(&s);
    printf("simd (%d lanes) vs scalar, %s rl2+table dt %g, beat %d: APD90 %+.2e ms, V_max %+.2e mV, "
           "dV/dt max %+.2e mV/ms, peak Cai %+.2e (relative)\n",
           lanes, e->model, DEFAULT_DT_MS, pr.beats, v.APD90 - a.APD90, v.V_max - a.V_max,
           v.dVdt_max - a.dVdt_max, (v.Cai_peak - a.Cai_peak) / a.Cai_peak);
    ck_assert_double_le(fabs(v.APD90 - a.APD90), e->APD90_ms);
    ck_assert_double_le(fabs(v.V_max - a.V_max), e->V_max_mV);
    ck_assert_double_le(fabs(v.dVdt_max - a.dVdt_max), e->dVdt_max);
    ck_assert_double_le(fabs(v.Cai_peak - a.Cai_peak) / a.Cai_peak, e->Cai_peak_rel);
    crn_samples_free(&s);
}
END_TEST

/* One vector step against crn1998_step_k lane by lane, along a beat of
 * the AF3 and the CRN cell (the kernel options of each below), for 4 and
 * 8 lanes: lanes in the table, below and above it (the direct formulas),
 * with different stimulus, gap and SAC currents; the same cells in
 * rotated lanes give the same bits (no lane sees another); and with the
 * Nai/Ki terms cached (crn1998_simd_cache_ions, the modules' way; AF3
 * clamps them, every lane holds y's) the same bits as without. */
START_TEST(test_simd_step)
{
    const int L = simd_lanes_of(_i, 2);
    if (simd_skip(L))
        return;
    const int crn = _i % 2;
    crn1998_params p;
    double y[CRN1998_N_STATES];
    configure(crn ? "crn" : "colman_af3", &p, y);
    p.scheme = CRN1998_SCHEME_RL2;
    p.rate_table = 1;
    /* AF3: Nai/Ki clamped, Ca2+ stepped through its totals, the stimulus
     * carries K+ (the module's defaults); crn: dynamic Nai and Ki, plain
     * forward Euler on free Ca2+, a stimulus that moves no ion */
    p.clamp_Nai_Ki = !crn;
    p.step_ca_totals = !crn;
    p.stim_carries_K = !crn;
    crn1998_consts k;
    crn1998_consts_init(&k, &p);
    k.table_dt_ms = DEFAULT_DT_MS;
    ck_assert_int_eq(crn1998_rate_table_build(&k, &p), 0);
    ck_assert(crn1998_simd_applies(&p, &k, DEFAULT_DT_MS));
    ck_assert(!crn1998_simd_applies(&p, &k, 0.5 * DEFAULT_DT_MS));
    crn1998_simd_consts sc;
    crn1998_simd_prepare(&sc, &p, &k, DEFAULT_DT_MS);
    const crn1998_simd_step_fn step = crn1998_simd_step(L);
    crn1998_simd_consts cached = sc;
    ck_assert(step != NULL);
    /* lane 0: y's V; 3 and 7: y's V plus this; the others: this V */
    const double V_lane[CRN1998_LANES_MAX] = {0.0, -130.0, 95.0, 0.0137, -101.0, 81.0, -40.0, -0.02};
    const double stim[CRN1998_LANES_MAX] = {2000.0, 0.0, -300.0, 150.0, 0.0, 700.0, 0.0, -20.0};
    const double gap[CRN1998_LANES_MAX] = {0.0, 1500.0, -800.0, 20.0, 300.0, 0.0, -50.0, 5.0};
    const double sac[CRN1998_LANES_MAX] = {0.0, -40.0, 60.0, 5.0, 0.0, 10.0, -7.0, 0.0};
    double worst[CRN1998_N_STATES + 1] = {0.0};
    for (long n = 0; n < 50000; ++n) {
        if (n % 250 == 0) {
            double yv[CRN1998_N_STATES][CRN1998_LANES_MAX], rv[CRN1998_N_STATES][CRN1998_LANES_MAX];
            double *lanes[CRN1998_N_STATES], *rot[CRN1998_N_STATES];
            double ys[CRN1998_LANES_MAX][CRN1998_N_STATES], dVv[CRN1998_LANES_MAX];
            double dVr[CRN1998_LANES_MAX];
            double stim_r[CRN1998_LANES_MAX], gap_r[CRN1998_LANES_MAX], sac_r[CRN1998_LANES_MAX];
            for (int l = 0; l < L; ++l) {
                memcpy(ys[l], y, sizeof y);
                if (l) ys[l][CRN1998_V] = V_lane[l] + (l % 4 == 3 ? y[CRN1998_V] : 0.0);
                const int r = (l + 1) % L; /* lane l of the rotation holds cell r */
                stim_r[l] = stim[r];
                gap_r[l] = gap[r];
                sac_r[l] = sac[r];
            }
            for (int st = 0; st < CRN1998_N_STATES; ++st) {
                lanes[st] = yv[st];
                rot[st] = rv[st];
                for (int l = 0; l < L; ++l) {
                    yv[st][l] = ys[l][st];
                    rv[st][l] = ys[(l + 1) % L][st];
                }
            }
            step(&sc, lanes, 0, stim, gap, sac, dVv);
            step(&sc, rot, 0, stim_r, gap_r, sac_r, dVr);
            if (p.clamp_Nai_Ki) {
                double yc[CRN1998_N_STATES][CRN1998_LANES_MAX], dVc[CRN1998_LANES_MAX];
                double *lc[CRN1998_N_STATES];
                for (int st = 0; st < CRN1998_N_STATES; ++st) {
                    lc[st] = yc[st];
                    for (int l = 0; l < L; ++l)
                        yc[st][l] = ys[l][st];
                }
                crn1998_simd_cache_ions(&cached, L, y[CRN1998_NAI], y[CRN1998_KI]);
                ck_assert_int_eq(cached.ion_lanes, L);
                step(&cached, lc, 0, stim, gap, sac, dVc);
                ck_assert(memcmp(dVc, dVv, (size_t)L * sizeof(double)) == 0);
                for (int st = 0; st < CRN1998_N_STATES; ++st)
                    ck_assert(memcmp(yc[st], yv[st], (size_t)L * sizeof(double)) == 0);
            }
            for (int l = 0; l < L; ++l) {
                const int r = (l + L - 1) % L; /* cell l's rotated lane */
                const double dV =
                    crn1998_step_k(&p, &k, ys[l], DEFAULT_DT_MS, stim[l], gap[l], sac[l]);
                ck_assert(memcmp(&dVv[l], &dVr[r], sizeof dV) == 0);
                const double e_dV = fabs(dVv[l] - dV) / fmax(fabs(dV), 1.0);
                if (e_dV > worst[CRN1998_N_STATES]) worst[CRN1998_N_STATES] = e_dV;
                for (int st = 0; st < CRN1998_N_STATES; ++st) {
                    ck_assert(memcmp(&yv[st][l], &rv[st][r], sizeof(double)) == 0);
                    /* relative, with a floor for states that pass through 0 */
                    const double floor = st == CRN1998_V ? 1.0 : 1e-6;
                    const double e_s =
                        fabs(yv[st][l] - ys[l][st]) / fmax(fabs(ys[l][st]), floor);
                    if (e_s > worst[st]) worst[st] = e_s;
                }
            }
        }
        crn1998_step_k(&p, &k, y, DEFAULT_DT_MS, n < 100 ? 2000.0 : 0.0, 0.0, 0.0);
    }
    double w = 0.0;
    int at = 0;
    for (int st = 0; st <= CRN1998_N_STATES; ++st)
        if (worst[st] > w) { w = worst[st]; at = st; }
    printf("simd step vs scalar step (%s, one step from 200 states of a beat, %d lanes): "
           "largest relative difference %.2e (%s), V %.2e, dV/dt %.2e\n",
           crn ? "crn" : "colman_af3", L, w,
           at == CRN1998_N_STATES ? "dV/dt" : crn1998_kv_state_name(p.kv_form, at),
           worst[CRN1998_V], worst[CRN1998_N_STATES]);
    /* measured, 4 / 8 lanes: 6.5e-14 / 6.8e-14 (AF3, xr), 2.2e-14 (u) / 5.1e-14 (xr) (crn) */
    ck_assert_double_le(w, 1e-12);
    crn1998_rate_table_free(&k);
}
END_TEST

/* The 8-lane troponin exchange against crn1998_cyto_ca_add lane by lane:
 * the same bits, with troponin kept and removed, for uptakes and releases
 * of a step, no exchange (J = 0), and a release larger than the pool
 * (the total below zero: Cai 0, the modules' rule). */
START_TEST(test_ca_add8)
{
    if (simd_skip(CRN1998_LANES_AVX512))
        return;
    crn1998_params p;
    double y[CRN1998_N_STATES];
    configure("colman_af3", &p, y);
    crn1998_consts k;
    crn1998_consts_init(&k, &p);
    long same = 0;
    for (int off = 0; off < 2; ++off) {
        if (off)
            crn1998_troponin_off(&p, &k);
        uint64_t r = 12345;
        for (int n = 0; n < 2000; ++n) {
            double cai[8], J[8], ref[8];
            for (int l = 0; l < 8; ++l) {
                r = r * 6364136223846793005ull + 1442695040888963407ull;
                const double u = (double)(r >> 11) / 9007199254740992.0;
                cai[l] = 1e-5 + 2e-3 * u * u;           /* 10 nM .. 2 uM */
                J[l] = (u - 0.5) * 4e-3;                 /* mM/ms, either way */
            }
            J[n % 8] = 0.0;
            if (n % 50 == 0)
                J[(n + 3) % 8] = 1e3; /* releases far more than the pool holds */
            for (int l = 0; l < 8; ++l) {
                ref[l] = cai[l];
                if (crn1998_cyto_ca_add(&p, &k, &ref[l], -0.02 * J[l]) != 0)
                    ref[l] = 0.0;
            }
            crn1998_cyto_ca_add8(&p, &k, cai, J, 0.02);
            for (int l = 0; l < 8; ++l) {
                ck_assert_msg(memcmp(&cai[l], &ref[l], sizeof ref[l]) == 0, "lane %d: %.17g against %.17g", l,
                              cai[l], ref[l]);
                same++;
            }
        }
    }
    printf("ca_add8: %ld lanes, the same bits as crn1998_cyto_ca_add\n", same);
}
END_TEST

int main(void)
{
    Suite *s = suite_create("crn_schemes");
    TCase *tc = tcase_create("schemes");
    tcase_set_timeout(tc, 120);
    tcase_add_loop_test(tc, test_rl2_accuracy, 0,
                        (int)(sizeof rl2_bounds / sizeof rl2_bounds[0]));
    tcase_add_test(tc, test_rate_table);
    tcase_add_test(tc, test_rate_table_biomarkers);
    tcase_add_loop_test(tc, test_simd_biomarkers, 0, 2 * N_SIMD_BOUNDS);
    tcase_add_loop_test(tc, test_simd_step, 0, 4);
    tcase_add_test(tc, test_ca_add8);
    suite_add_tcase(s, tc);
    SRunner *sr = srunner_create(s);
    srunner_run_all(sr, CK_NORMAL);
    const int failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed ? EXIT_FAILURE : EXIT_SUCCESS;
}
