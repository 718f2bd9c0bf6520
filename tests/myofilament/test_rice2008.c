/*
 * test_rice2008.c — the rice2008 step against a GSL reference, and the
 * steady-state force-pCa relations against Rice 2008 (rat) and the values
 * measured for the paper's human atrial set (docs/models/rice2008.md).
 *
 * Margins: each bound is the measured value with room for compiler and
 * libm differences, and far tighter than the effect it guards (a unit slip
 * in kon moves pCa50 by 3, the kn_p/kp_n swap moves F_max from 0.83 to
 * 0.28 at SL 2.2).
 */
#include "rice2008_fpca.h"
#include "rice2008_twitch.h"
#include "rice_params_file.h"

#include <check.h>
#include <math.h>
#include <stdio.h>

/* Rat set (module defaults) or the human atrial file on top, with
 * overrides "name=value". */
static void params(rice2008_params *p, int human, const char *const *sets)
{
    ck_assert_int_eq(rice_twitch_params(p, human, sets), 0);
}

/* Steady-state force (or shortening, isotonic) over pCa 4-7.5 at p's SL0,
 * and its Hill fit. */
static rice2008_hill fpca_fit(const rice2008_params *p)
{
    enum { N = 36 };
    double pca[N], F[N], SL[N];
    for (int i = 0; i < N; ++i)
        pca[i] = 4.0 + 3.5 * i / (N - 1.0);
    ck_assert_int_eq(rice2008_force_pca(p, pca, N, F, SL), 0);
    if (p->mode == RICE2008_MODE_ISOTONIC)
        for (int i = 0; i < N; ++i)
            F[i] = p->v[RICE2008_P_SL0] - SL[i];
    rice2008_hill h;
    ck_assert_int_eq(rice2008_fit_hill(pca, F, N, &h), 0);
    return h;
}

/* Isosarcometric Hill fit of the rat (human = 0) or human set at T_C
 * and SL0 = sl, printed. */
static rice2008_hill isosarcometric_fit(int human, const char *T_C, double sl)
{
    char set_sl[64], set_T[64];
    snprintf(set_sl, sizeof set_sl, "SL0=%g", sl);
    snprintf(set_T, sizeof set_T, "T_C=%s", T_C);
    const char *const sets[] = {"mode=isosarcometric", set_T, set_sl, NULL};
    rice2008_params p;
    params(&p, human, sets);
    const rice2008_hill h = fpca_fit(&p);
    printf("%s isosarcometric SL %.1f: F_max %.4f n_H %.2f pCa50 %.3f\n",
           human ? "human" : "rat", sl, h.F_max, h.n_H, h.pCa50);
    return h;
}

/* ------------------------------------------------------------------ */

/* Max |F - F_ref| over a 600 ms twitch, as a fraction of the reference
 * peak, at dt_ms. */
static double twitch_error(const rice2008_params *p, double dt_ms)
{
    rice_twitch ref, tw;
    ck_assert_int_eq(rice_twitch_run(p, 0.0, 600.0, 1.0, &ref), 0);
    ck_assert_int_eq(rice_twitch_run(p, dt_ms, 600.0, 1.0, &tw), 0);
    double pk = 0.0, e = 0.0;
    for (size_t i = 0; i < ref.n; ++i) {
        pk = fmax(pk, ref.F[i]);
        e = fmax(e, fabs(tw.F[i] - ref.F[i]));
    }
    rice_twitch_free(&ref);
    rice_twitch_free(&tw);
    return e / pk;
}

/* Measured at dt 0.02 / 0.1 ms: 0.50% / 2.5% (rat, KSE 1), 0.61% / 2.7%
 * (human isotonic stretch), 0.48% / 2.5% (rat isotonic, collagen). */
START_TEST(step_matches_reference)
{
    static const char *const rat_se[] = {"mode=isometric_se", "KSE=1", "T_C=22.5", "SL0=2.2", NULL};
    static const char *const hu_iso[] = {"mode=isotonic", "release=at_start", "F_afterload=0.06293", NULL};
    static const char *const rat_iso[] = {"mode=isotonic", "release=at_start", "F_afterload=0.5",
                                          "SL0=2.0", "T_C=37", NULL};
    const char *const *cases[] = {rat_se, hu_iso, rat_iso};
    const int human[] = {0, 1, 0};
    for (int c = 0; c < 3; ++c) {
        rice2008_params p;
        params(&p, human[c], cases[c]);
        const double e02 = twitch_error(&p, 0.02), e10 = twitch_error(&p, 0.1);
        printf("rice2008 twitch case %d: max |dF| / F_peak %.3f%% at dt 0.02, %.3f%% at 0.1 ms\n",
               c, 100.0 * e02, 100.0 * e10);
        ck_assert_double_lt(e02, 0.008);
        ck_assert_double_lt(e10, 0.035);
        ck_assert_double_gt(e10 / e02, 3.0); /* first order: about 5 */
    }
}
END_TEST

/* Rice 2008 Fig. 3 A: isosarcometric, n_H near 7.6 changing little with
 * SL, leftward shift and higher plateau with SL. Measured at 22.5 degC:
 * n_H 6.81 .. 7.59, pCa50 5.942 .. 6.149, F_max 0.600 .. 0.922. */
START_TEST(rat_isosarcometric)
{
    const double sl[] = {1.9, 2.0, 2.1, 2.2, 2.3};
    double last_p50 = 0.0, last_F = 0.0;
    for (int i = 0; i < 5; ++i) {
        const rice2008_hill h = isosarcometric_fit(0, "22.5", sl[i]);
        ck_assert_double_gt(h.n_H, 6.5);
        ck_assert_double_lt(h.n_H, 8.0);
        ck_assert_double_gt(h.pCa50, last_p50 + 0.03);
        ck_assert_double_gt(h.F_max, last_F + 0.05);
        last_p50 = h.pCa50;
        last_F = h.F_max;
        if (sl[i] == 2.2)
            ck_assert_double_lt(fabs(h.pCa50 - 6.10), 0.03);
    }
}
END_TEST

/* Rice 2008 Fig. 3 B-C (SL0 2.2, fixed muscle length): KSE 50: n_H 7.6,
 * pCa50 6.1; KSE 1: n_H 4.0, pCa50 6.0; unloaded SL-Ca from 1.9 um: n_H
 * 3.0, pCa50 5.9. Measured: 7.14 / 6.097, 4.07 / 6.024, 2.79 / 5.981. */
START_TEST(rat_series_elastic_and_unloaded)
{
    static const char *const k50[] = {"mode=isometric_se", "KSE=50", "T_C=22.5", "SL0=2.2", NULL};
    static const char *const k1[] = {"mode=isometric_se", "KSE=1", "T_C=22.5", "SL0=2.2", NULL};
    static const char *const unl[] = {"mode=isotonic", "F_afterload=0", "T_C=22.5", "SL0=1.9",
                                      "SL_rest=1.9", NULL};
    rice2008_params p;
    params(&p, 0, k50);
    rice2008_hill h = fpca_fit(&p);
    printf("rat KSE 50: n_H %.2f pCa50 %.3f\n", h.n_H, h.pCa50);
    ck_assert_double_lt(fabs(h.n_H - 7.6), 0.7);
    ck_assert_double_lt(fabs(h.pCa50 - 6.1), 0.03);
    params(&p, 0, k1);
    h = fpca_fit(&p);
    printf("rat KSE 1: n_H %.2f pCa50 %.3f\n", h.n_H, h.pCa50);
    ck_assert_double_lt(fabs(h.n_H - 4.0), 0.25);
    ck_assert_double_lt(fabs(h.pCa50 - 6.0), 0.05);
    params(&p, 0, unl);
    h = fpca_fit(&p);
    printf("rat unloaded SL-pCa: n_H %.2f pCa50 %.3f\n", h.n_H, h.pCa50);
    ck_assert_double_lt(fabs(h.n_H - 3.0), 0.4);
    ck_assert_double_lt(fabs(h.pCa50 - 5.9), 0.12);
}
END_TEST

/* Paper Fig. 1 b: the human atrial set shifts left with SL. Measured at
 * 24 degC (room temperature of the fit), pCa 4-7.5: n_H 2.48 .. 2.62,
 * pCa50 5.521 .. 5.789 for SL 1.9 .. 2.3. */
START_TEST(human_left_shift)
{
    const double sl[] = {1.9, 2.0, 2.1, 2.2, 2.3};
    const double p50[] = {5.521, 5.584, 5.650, 5.718, 5.789};
    for (int i = 0; i < 5; ++i) {
        const rice2008_hill h = isosarcometric_fit(1, "24", sl[i]);
        ck_assert_double_lt(fabs(h.pCa50 - p50[i]), 0.02);
        ck_assert_double_gt(h.n_H, 2.3);
        ck_assert_double_lt(h.n_H, 2.9);
    }
}
END_TEST

/* The steady state is a root of the module's right-hand side, and the
 * step leaves it there. */
START_TEST(steady_state_is_fixed_point_of_step)
{
    static const char *const sets[] = {"mode=isometric_se", "KSE=1", "SL0=2.2", NULL};
    rice2008_params p;
    params(&p, 1, sets);
    double y[RICE2008_N_STATES], d[RICE2008_N_STATES];
    rice2008_initial_state(&p, y);
    ck_assert_int_eq(rice2008_steady_state(&p, 1.0, 2000.0, y), 0);
    const double F0 = rice2008_active_force(&p, y);
    int released = 1;
    for (int k = 0; k < 1000; ++k)
        rice2008_step(&p, y, 1.0, &released, 0.02);
    rice2008_rhs(&p, y, 1.0, 1, d, NULL);
    ck_assert_double_lt(fabs(rice2008_active_force(&p, y) - F0), 1e-9);
    for (int s = 0; s < RICE2008_N_STATES; ++s)
        ck_assert_double_lt(fabs(d[s]), 1e-9);
}
END_TEST

int main(void)
{
    Suite *s = suite_create("rice2008");
    TCase *tc = tcase_create("rice2008");
    tcase_set_timeout(tc, 120);
    tcase_add_test(tc, step_matches_reference);
    tcase_add_test(tc, rat_isosarcometric);
    tcase_add_test(tc, rat_series_elastic_and_unloaded);
    tcase_add_test(tc, human_left_shift);
    tcase_add_test(tc, steady_state_is_fixed_point_of_step);
    suite_add_tcase(s, tc);
    SRunner *sr = srunner_create(s);
    srunner_run_all(sr, CK_NORMAL);
    const int failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed ? 1 : 0;
}
