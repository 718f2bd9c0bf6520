/*
 * test_rice2008_simd.c — rice2008's vector steps (rice2008_simd.h, 4 lanes
 * AVX2 and 8 lanes AVX-512) against the scalar step the module runs with
 * simd: off (rice2008_step plus the module's troponin uptake and fields):
 *
 *  - one step from many states (twitch trajectories of four protocols,
 *    every SL-dynamics mode, states perturbed and Ca2+ varied): every
 *    state (relative to its size before or after the step) and output
 *    within a relative 1e-12 (the printed maxima are the measured ones),
 *    the release latch exact;
 *  - a cell's bits do not depend on its lane or on the other lanes;
 *  - twitch biomarkers (peak force, time to peak, SL excursion) of 8
 *    cells stepped 600 ms by the vector step within 1e-10 of the scalar's.
 *
 * The CPU must have AVX2 for the 4-lane cases and AVX-512 for the 8-lane
 * ones; a width the CPU lacks is skipped with a message (this machine has
 * both, so both run here).
 */
#include "rice2008_simd.h"
#include "rice2008_twitch.h"
#include "rice_params_file.h"

#include <check.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

enum { MAXL = RICE2008_SIMD_MAX_LANES };

static void params(rice2008_params *p, int human, const char *const *sets)
{
    ck_assert_int_eq(rice_twitch_params(p, human, sets), 0);
}

/* The four protocols: the M scene's cell (human, isotonic from the start),
 * rat with series elasticity, rat afterloaded isotonic released on force
 * at SL0 2.3 (collagen above SL_c 2.25), rat isosarcometric. */
static void protocol(int c, rice2008_params *p)
{
    static const char *const hu_iso[] = {"mode=isotonic", "release=at_start",
                                         "F_afterload=0.06293346", "SL0=1.9", NULL};
    static const char *const rat_se[] = {"mode=isometric_se", "KSE=1", "T_C=22.5", "SL0=2.2", NULL};
    static const char *const rat_on_force[] = {"mode=isotonic", "release=on_force",
                                               "F_afterload=0.2", "SL0=2.3", "T_C=37", NULL};
    static const char *const rat_sarc[] = {"mode=isosarcometric", "SL0=2.1", NULL};
    const char *const *sets[] = {hu_iso, rat_se, rat_on_force, rat_sarc};
    params(p, c == 0, sets[c]);
}

#define N_PROTOCOLS 4

/* One cell as the module keeps it. */
typedef struct {
    double y[RICE2008_N_STATES];
    double released, J;
    double Cai_mM;
    double F, SL, L_cell; /* fields after the step */
} cell;

/* The module's scalar body (rice2008.c rice_step_range) on one cell. */
static void scalar_step(const rice2008_params *p, cell *c, double dt_ms)
{
    int released = c->released != 0.0;
    const double trop0 = rice2008_trop_tot_uM(p, c->y);
    c->F = rice2008_step(p, c->y, 1000.0 * c->Cai_mM, &released, dt_ms);
    c->J = 1e-3 * (rice2008_trop_tot_uM(p, c->y) - trop0) / dt_ms;
    c->released = released ? 1.0 : 0.0;
    c->SL = c->y[RICE2008_SL];
    c->L_cell = p->v[RICE2008_P_CELL_REST_LENGTH] * c->y[RICE2008_SL] / p->v[RICE2008_P_SL_CELL_REST];
}

#if RICE2008_SIMD
/* The vector step of `lanes` lanes on cells c[0 .. lanes-1] in place. */
static void vector_step(const rice2008_params *p, int lanes, cell *c, double dt_ms)
{
    double y[RICE2008_N_STATES][MAXL], rel[MAXL], J[MAXL], Cai[MAXL];
    double F[MAXL], SL[MAXL], Lc[MAXL], Jf[MAXL];
    size_t cells[MAXL];
    int nonfinite = 0;
    rice2008_simd_io io = {.released = rel, .J_state = J, .cells = cells, .Cai_mM = Cai,
                           .F_active = F, .SL_um = SL, .L_cell_um = Lc, .J_trpn = Jf,
                           .nonfinite = &nonfinite};
    for (int l = 0; l < lanes; ++l) {
        for (int s = 0; s < RICE2008_N_STATES; ++s)
            y[s][l] = c[l].y[s];
        rel[l] = c[l].released;
        J[l] = c[l].J;
        Cai[l] = c[l].Cai_mM;
        cells[l] = (size_t)(lanes - 1 - l); /* fields in reverse: the index is used */
    }
    for (int s = 0; s < RICE2008_N_STATES; ++s)
        io.y[s] = y[s];
    /* Cai is read through cells too: store it where the lane's index points. */
    double Cai_field[MAXL];
    for (int l = 0; l < lanes; ++l)
        Cai_field[cells[l]] = Cai[l];
    io.Cai_mM = Cai_field;
    if (lanes == 8)
        rice2008_simd_step8(p, &io, 0, 1, dt_ms);
    else
        rice2008_simd_step4(p, &io, 0, 1, dt_ms);
    ck_assert_int_eq(nonfinite, 0);
    for (int l = 0; l < lanes; ++l) {
        for (int s = 0; s < RICE2008_N_STATES; ++s)
            c[l].y[s] = y[s][l];
        c[l].released = rel[l];
        c[l].J = J[l];
        c[l].F = F[cells[l]];
        c[l].SL = SL[cells[l]];
        c[l].L_cell = Lc[cells[l]];
        ck_assert(memcmp(&Jf[cells[l]], &J[l], sizeof J[l]) == 0); /* field = state */
    }
}

static int have_lanes(int lanes)
{
    if (rice2008_simd_lanes() >= lanes && (lanes == 4 || rice2008_simd_lanes() == 8))
        return 1;
    printf("rice2008 simd: the CPU lacks the %d-lane step; skipped\n", lanes);
    return 0;
}
#endif

/* Relative difference, 0 when both are 0. */
static double rel_diff(double a, double b)
{
    const double m = fmax(fabs(a), fabs(b));
    return m > 0.0 ? fabs(a - b) / m : 0.0;
}

/* Test states of protocol c: a scalar twitch (Rice's transient) sampled
 * every 4 ms, each sample also with the Ca2+ scaled, SL moved, the strains'
 * signs flipped; n_max states into out. Returns how many. */
static int make_states(const rice2008_params *p, cell *out, int n_max)
{
    cell c = {0};
    rice2008_initial_state(p, c.y);
    c.released = p->v[RICE2008_P_RELEASE] == RICE2008_RELEASE_AT_START ? 1.0 : 0.0;
    int n = 0;
    const double dt = 0.02;
    for (long step = 0; step < 30000 && n + 4 <= n_max; ++step) {
        const double t = step * dt;
        c.Cai_mM = 1e-3 * rice_twitch_ca_uM(t);
        if (step % 200 == 0) {
            out[n++] = c;
            cell v = c;
            v.Cai_mM *= 0.5 + (n % 7) * 0.4; /* 0.5 .. 2.9 x */
            out[n++] = v;
            v = c;
            v.y[RICE2008_SL] += ((n % 5) - 2) * 0.06; /* +-0.12 um, the collagen range too */
            if (v.y[RICE2008_SL] > p->v[RICE2008_P_SLMAX])
                v.y[RICE2008_SL] = p->v[RICE2008_P_SLMAX];
            v.released = (n % 3) != 0;
            out[n++] = v;
            v = c;
            v.y[RICE2008_XXBPRER] = -2.0 * v.y[RICE2008_XXBPRER] - 1e-4;
            v.y[RICE2008_XXBPOSTR] = 0.5 * v.y[RICE2008_XXBPOSTR];
            out[n++] = v;
        }
        scalar_step(p, &c, dt);
    }
    return n;
}

START_TEST(vector_step_matches_scalar)
{
#if RICE2008_SIMD
    enum { NS = 600 };
    static cell states[NS];
    for (int lanes = 4; lanes <= 8; lanes += 4) {
        if (!have_lanes(lanes))
            continue;
        for (int c = 0; c < N_PROTOCOLS; ++c) {
            rice2008_params p;
            protocol(c, &p);
            const int n = make_states(&p, states, NS) / lanes * lanes;
            ck_assert_int_ge(n, 400);
            double e_state[RICE2008_N_STATES] = {0}, e_F = 0.0, e_J = 0.0, e_L = 0.0;
            int n_released = 0, n_differ = 0;
            for (int g = 0; g < n; g += lanes) {
                cell a[MAXL], b[MAXL];
                memcpy(a, states + g, (size_t)lanes * sizeof *a);
                memcpy(b, a, sizeof a);
                for (int l = 0; l < lanes; ++l)
                    scalar_step(&p, &a[l], 0.02);
                vector_step(&p, lanes, b, 0.02);
                for (int l = 0; l < lanes; ++l) {
                    for (int s = 0; s < RICE2008_N_STATES; ++s) {
                        /* relative to the state's size before or after the
                         * step: a state that a fast rate empties (XBprer
                         * from 0.05 to 1e-12 when hf is 1e10 x its own at a
                         * negative strain) keeps only that accuracy */
                        const double scale = fmax(fmax(fabs(a[l].y[s]), fabs(b[l].y[s])),
                                                  fabs(states[g + l].y[s]));
                        if (scale > 0.0)
                            e_state[s] = fmax(e_state[s], fabs(a[l].y[s] - b[l].y[s]) / scale);
                        n_differ += a[l].y[s] != b[l].y[s];
                    }
                    e_F = fmax(e_F, rel_diff(a[l].F, b[l].F));
                    /* J is a difference of two TropTot: relative to their scale */
                    const double trop = rice2008_trop_tot_uM(&p, a[l].y);
                    e_J = fmax(e_J, fabs(a[l].J - b[l].J) / (1e-3 * trop / 0.02));
                    e_L = fmax(e_L, rel_diff(a[l].L_cell, b[l].L_cell));
                    ck_assert(a[l].SL == b[l].SL ? 1 : rel_diff(a[l].SL, b[l].SL) < 1e-12);
                    ck_assert_double_eq(a[l].released, b[l].released);
                    n_released += a[l].released != 0.0;
                }
            }
            double e_max = fmax(fmax(e_F, e_J), e_L);
            printf("rice2008 simd %d lanes, protocol %d: %d states (%d released), max relative "
                   "difference", lanes, c, n, n_released);
            for (int s = 0; s < RICE2008_N_STATES; ++s) {
                printf(" %s %.1e", rice2008_state_name(s), e_state[s]);
                e_max = fmax(e_max, e_state[s]);
            }
            printf(", F_active %.1e, J_TRPN %.1e, cell length %.1e; %d state values differ\n",
                   e_F, e_J, e_L, n_differ);
            ck_assert_double_lt(e_max, 1e-12);
            /* libmvec is not libm: some results must differ, or the
             * comparison did not compare two implementations. */
            ck_assert_int_gt(n_differ, 0);
        }
    }
#endif
}
END_TEST

/* A cell's result is the same bits in any lane and next to any cells. */
START_TEST(lanes_are_independent)
{
#if RICE2008_SIMD
    enum { NS = 64 };
    static cell states[NS];
    rice2008_params p;
    protocol(0, &p);
    ck_assert_int_ge(make_states(&p, states, NS), 16);
    for (int lanes = 4; lanes <= 8; lanes += 4) {
        if (!have_lanes(lanes))
            continue;
        cell ref[MAXL];
        memcpy(ref, states, (size_t)lanes * sizeof *ref);
        vector_step(&p, lanes, ref, 0.02);
        for (int shift = 1; shift < lanes; ++shift) {
            /* cell i in lane (i + shift) % lanes; the other lanes hold
             * copies of cell 0 (how the module pads a cut group) */
            for (int i = 0; i < lanes; ++i) {
                cell v[MAXL];
                for (int l = 0; l < lanes; ++l)
                    v[l] = states[(l - shift + lanes) % lanes];
                vector_step(&p, lanes, v, 0.02);
                const cell *got = &v[(i + shift) % lanes];
                ck_assert(memcmp(got->y, ref[i].y, sizeof got->y) == 0);
                ck_assert(memcmp(&got->F, &ref[i].F, sizeof got->F) == 0);
                ck_assert(memcmp(&got->J, &ref[i].J, sizeof got->J) == 0);
                for (int l = 0; l < lanes; ++l)
                    v[l] = l == (i + shift) % lanes ? states[i] : states[0];
                vector_step(&p, lanes, v, 0.02);
                got = &v[(i + shift) % lanes];
                ck_assert(memcmp(got->y, ref[i].y, sizeof got->y) == 0);
                ck_assert(memcmp(&got->F, &ref[i].F, sizeof got->F) == 0);
            }
        }
    }
    printf("rice2008 simd: every cell's bits independent of its lane and neighbours\n");
#endif
}
END_TEST

/* Biomarkers of a 600 ms twitch (Rice's transient scaled per lane). */
typedef struct {
    double F_peak, t_peak_ms;
    double SL_min_um, SL_max_um; /* the SL excursion: shortening or stretch */
} biomarkers;

static void twitch(const rice2008_params *p, int lanes, int vector, biomarkers *out)
{
    cell c[MAXL];
    for (int l = 0; l < lanes; ++l) {
        memset(&c[l], 0, sizeof c[l]);
        rice2008_initial_state(p, c[l].y);
        c[l].released = p->v[RICE2008_P_RELEASE] == RICE2008_RELEASE_AT_START ? 1.0 : 0.0;
        out[l] = (biomarkers){0.0, 0.0, c[l].y[RICE2008_SL], c[l].y[RICE2008_SL]};
    }
    const double dt = 0.02;
    for (long step = 0; step < 30000; ++step) {
        for (int l = 0; l < lanes; ++l)
            c[l].Cai_mM = 1e-3 * (0.7 + 0.1 * l) * rice_twitch_ca_uM(step * dt);
#if RICE2008_SIMD
        if (vector)
            vector_step(p, lanes, c, dt);
        else
#endif
            for (int l = 0; l < lanes; ++l)
                scalar_step(p, &c[l], dt);
        for (int l = 0; l < lanes; ++l) {
            if (c[l].F > out[l].F_peak) {
                out[l].F_peak = c[l].F;
                out[l].t_peak_ms = (step + 1) * dt;
            }
            out[l].SL_min_um = fmin(out[l].SL_min_um, c[l].SL);
            out[l].SL_max_um = fmax(out[l].SL_max_um, c[l].SL);
        }
    }
    (void)vector;
}

START_TEST(twitch_biomarkers_match_scalar)
{
#if RICE2008_SIMD
    for (int lanes = 4; lanes <= 8; lanes += 4) {
        if (!have_lanes(lanes))
            continue;
        for (int c = 0; c < 3; ++c) { /* the three protocols where SL moves */
            rice2008_params p;
            protocol(c, &p);
            biomarkers s[MAXL], v[MAXL];
            twitch(&p, lanes, 0, s);
            twitch(&p, lanes, 1, v);
            double eF = 0.0, eS = 0.0, dt_peak = 0.0;
            for (int l = 0; l < lanes; ++l) {
                eF = fmax(eF, rel_diff(s[l].F_peak, v[l].F_peak));
                eS = fmax(eS, rel_diff(s[l].SL_max_um - s[l].SL_min_um,
                                       v[l].SL_max_um - v[l].SL_min_um));
                eS = fmax(eS, rel_diff(s[l].SL_min_um, v[l].SL_min_um));
                dt_peak = fmax(dt_peak, fabs(s[l].t_peak_ms - v[l].t_peak_ms));
                ck_assert_double_gt(s[l].F_peak, 0.01); /* a twitch happened */
            }
            printf("rice2008 simd %d lanes, protocol %d twitch: lane 0 F_peak %.6f at %.2f ms, "
                   "SL %.4f .. %.4f um; max relative difference F_peak %.1e, SL excursion "
                   "and minimum %.1e, time to peak %.2g ms\n", lanes, c, s[0].F_peak,
                   s[0].t_peak_ms, s[0].SL_min_um, s[0].SL_max_um, eF, eS, dt_peak);
            ck_assert_double_lt(eF, 1e-10);
            ck_assert_double_lt(eS, 1e-10);
            ck_assert_double_le(dt_peak, 0.0);
            ck_assert_double_gt(s[0].SL_max_um - s[0].SL_min_um, 1e-3); /* SL moved */
        }
    }
#endif
}
END_TEST

int main(void)
{
    Suite *s = suite_create("rice2008_simd");
    TCase *tc = tcase_create("rice2008_simd");
    tcase_set_timeout(tc, 120);
    tcase_add_test(tc, vector_step_matches_scalar);
    tcase_add_test(tc, lanes_are_independent);
    tcase_add_test(tc, twitch_biomarkers_match_scalar);
    suite_add_tcase(s, tc);
    SRunner *sr = srunner_create(s);
    srunner_run_all(sr, CK_NORMAL);
    const int failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed ? 1 : 0;
}
