/* test_dem_kernel — the DEM kernel (modules/dem/dem_kernel.[ch]) against
 * the six verification cases of docs/models/dem.md (after Itasca PFC 5,
 * linear contact bond), each with a
 * known answer, plus the clump geometry, bond breaking, conservation and
 * split independence. Plain units (m = 1, R = 1): every formula is
 * unit-free. Each tolerance says in its comment why it is what it is. */
#include <check.h>
#include <omp.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dem_fsolve.h"
#include "dem_implicit.h"
#include "dem_kernel.h"
#include "tissue.h"

/* DEM_REPORT=1 prints the measured numbers (docs/models/dem.md's table). */
static void report(const char *what, double measured, double expected)
{
    if (getenv("DEM_REPORT"))
        printf("%-44s measured %.10g expected %.10g rel %.2e\n", what, measured, expected,
               expected != 0.0 ? measured / expected - 1.0 : measured);
}

/* Density giving a unit disc of radius 1 the mass 1 (I = 1/2). */
static const double RHO1 = 1.0 / M_PI;

static dem_bond_props props(double kn, double ks, double bn, double bs)
{
    dem_bond_props p = {.kn = kn, .ks = ks, .beta_n = bn, .beta_s = bs};
    return p;
}

/* Two unit discs touching at x = 1, bonded. */
static dem_system *two_discs(dem_bond_props p)
{
    dem_system *s = dem_create();
    ck_assert_ptr_nonnull(s);
    ck_assert_int_eq(dem_add_props(s, &p), 0);
    ck_assert_int_eq(dem_add_disc(s, 0.0, 0.0, 1.0, RHO1), 0);
    ck_assert_int_eq(dem_add_disc(s, 2.0, 0.0, 1.0, RHO1), 1);
    ck_assert_int_eq(dem_add_bond(s, 0, 1, 0), 0);
    return s;
}

/* Upward zero crossings of a sampled signal, linearly interpolated. */
typedef struct {
    double prev, t_prev;
    int have;
    size_t count;
    double first, last;
    double times[4096];
} crossings;

static void cross_feed(crossings *c, double t, double v)
{
    if (c->have && c->prev < 0.0 && v >= 0.0) {
        double tc = c->t_prev + (t - c->t_prev) * (-c->prev) / (v - c->prev);
        if (c->count == 0)
            c->first = tc;
        c->last = tc;
        if (c->count < 4096)
            c->times[c->count] = tc;
        c->count++;
    }
    c->prev = v;
    c->t_prev = t;
    c->have = 1;
}

static double cross_period(const crossings *c)
{
    ck_assert_uint_gt(c->count, 2);
    return (c->last - c->first) / (double)(c->count - 1);
}

static double bond_stretch(const dem_system *s, size_t k)
{
    uint32_t i = s->bi[k], j = s->bj[k];
    return hypot(s->px[j] - s->px[i], s->py[j] - s->py[i]) - s->radius[i] - s->radius[j] - s->g0[k];
}

static double vv_period(double omega, double h)
{
    return 2.0 * M_PI / ((2.0 / h) * asin(0.5 * omega * h));
}

/* ---------------------------------------------------------------- */
/* Case 1: two bodies, normal direction                               */
/* ---------------------------------------------------------------- */

START_TEST(case1_two_body_period)
{
    /* m = 1 each, m_c = 1/2, kn = 1/2: omega = 1; omega h = 0.707, where
     * the Verlet period is 2.2 % shorter than the continuum's. */
    dem_system *s = two_discs(props(0.5, 0.0, 0.0, 0.0));
    s->vx[0] = -1e-3;
    s->vx[1] = 1e-3;
    ck_assert_int_eq(dem_finalize(s), 0);
    double h = 0.707, T = vv_period(1.0, h);
    crossings c = {0};
    for (int n = 0; n < 9000; n++) { /* 1000 periods */
        dem_step(s, h, NULL);
        cross_feed(&c, s->time, bond_stretch(s, 0));
    }
    double Tm = cross_period(&c);
    /* Linear interpolation puts a crossing of a sine sampled every
     * omega h = 0.707 rad within (omega h)^3/24 = 0.015 rad; over 999
     * periods the period is then within 0.03 / (2 pi 999) = 5e-6. */
    report("1 two-body period (omega h 0.707) vs Verlet", Tm, T);
    report("1 two-body period vs continuum 2 pi", Tm, 2.0 * M_PI);
    ck_assert_msg(fabs(Tm / T - 1.0) < 1e-5, "period %.9f, Verlet %.9f", Tm, T);
    /* ...and it is not the continuum period 2 pi (2.2 % away). */
    ck_assert_msg(fabs(Tm / (2.0 * M_PI) - 1.0) > 0.02, "period %.9f", Tm);
    dem_free(s);
}
END_TEST

START_TEST(case1_damped_envelope_restitution)
{
    /* omega = 1, beta = 0.3, omega h = 0.01. */
    const double beta = 0.3, h = 0.01;
    dem_system *s = two_discs(props(0.5, 0.0, beta, 0.0));
    s->vx[0] = -1e-3;
    s->vx[1] = 1e-3;
    ck_assert_int_eq(dem_finalize(s), 0);
    double peaks[16], vcross[16], prev = 0.0, prev2 = 0.0, vprev = 0.0, tprev = 0.0;
    int np = 0, nv = 0;
    crossings c = {0};
    for (int n = 0; n < 3000 && (np < 4 || nv < 6); n++) {
        dem_step(s, h, NULL);
        double x = bond_stretch(s, 0), v = s->vx[1] - s->vx[0];
        /* positive peaks (parabolic interpolation through three samples) */
        if (n >= 2 && prev > prev2 && prev >= x && prev > 0.0 && np < 16) {
            double a = 0.5 * (x + prev2) - prev, b = 0.5 * (x - prev2);
            peaks[np++] = prev - b * b / (4.0 * a);
        }
        /* |relative velocity| at every zero crossing of the stretch */
        if (n >= 1 && ((prev < 0.0) != (x < 0.0)) && nv < 16) {
            double f = -prev / (x - prev);
            vcross[nv++] = fabs(vprev + f * (v - vprev));
        }
        cross_feed(&c, s->time, x);
        prev2 = prev;
        prev = x;
        vprev = v;
        tprev = s->time;
    }
    (void)tprev;
    ck_assert_int_ge(np, 3);
    ck_assert_int_ge(nv, 5);
    double wd = sqrt(1.0 - beta * beta), Td = 2.0 * M_PI / wd, e = exp(-M_PI * beta / wd);
    /* The exact discrete solution: the dashpot acts on the half-step
     * velocity, so (x, h v) advance by [[1 - w, a], [-w, a]] with
     * w = (omega h)^2, a = 1 - 2 beta omega h: |lambda| = sqrt(a) per
     * step and cos(theta) = (1 - w + a) / (2 sqrt a). */
    double w = h * h, a = 1.0 - 2.0 * beta * h, th = acos((1.0 - w + a) / (2.0 * sqrt(a)));
    double Tdisc = 2.0 * M_PI * h / th, rate_disc = -log(a) / (2.0 * h), e_disc = pow(a, Tdisc / (4.0 * h));
    double Tm = (c.times[c.count - 1] - c.times[0]) / (double)(c.count - 1);
    double decay = log(peaks[0] / peaks[1]) / Tm, decay2 = log(peaks[1] / peaks[2]) / Tm;
    /* against the discrete solution: interpolation errors only (crossings
     * (omega h)^3/24 = 4e-8 rad; parabolic peaks ~(omega h)^4): 1e-5 */
    report("1 damped decay rate vs beta omega", decay, beta);
    report("1 damped decay rate vs discrete", decay, rate_disc);
    report("1 damped period vs continuum", Tm, Td);
    report("1 restitution vs exp(-pi b/sqrt(1-b^2))", vcross[1] / vcross[0], e);
    ck_assert_msg(fabs(Tm / Tdisc - 1.0) < 1e-5, "damped period %.8f, discrete %.8f", Tm, Tdisc);
    ck_assert_msg(fabs(decay / rate_disc - 1.0) < 1e-5, "decay %.8f, discrete %.8f", decay, rate_disc);
    ck_assert_msg(fabs(decay2 / rate_disc - 1.0) < 1e-5, "decay %.8f, discrete %.8f", decay2, rate_disc);
    /* against the continuum (envelope exp(-beta omega t), frequency
     * omega sqrt(1 - beta^2), restitution exp(-pi beta / sqrt(1 - beta^2))):
     * the half-step lag shifts rate and frequency by O(beta omega h)
     * (0.3 % and 0.14 % here): allow 2 beta omega h = 0.6 %. */
    ck_assert_msg(fabs(decay / beta - 1.0) < 2.0 * beta * h, "decay rate %.6f, beta omega %.6f", decay, beta);
    ck_assert_msg(fabs(Tm / Td - 1.0) < 2.0 * beta * h, "damped period %.6f, continuum %.6f", Tm, Td);
    for (int k = 1; k < 5; k++) {
        double em = vcross[k] / vcross[k - 1];
        /* linear interpolation of v at its extremum: (omega h)^2/8 ~ 1e-5 */
        ck_assert_msg(fabs(em / e_disc - 1.0) < 1e-4, "restitution %.8f, discrete %.8f", em, e_disc);
        ck_assert_msg(fabs(em / e - 1.0) < 2.0 * beta * h, "restitution %.6f, continuum %.6f", em, e);
    }
    dem_free(s);
}
END_TEST

/* ---------------------------------------------------------------- */
/* Case 2: shear spring between two free equal discs                   */
/* ---------------------------------------------------------------- */

static dem_implicit *implicit(const dem_system *s, double rho, dem_solver solver);

/* Period of the shear spring of two free discs (locked: rotations fixed),
 * by the explicit kernel or (implicit) the implicit step with rho_inf 1. */
static double shear_period_by(int locked, double ks, double h, double periods_est, int use_implicit)
{
    dem_system *s = two_discs(props(10.0, ks, 0.0, 0.0));
    const double v = 1e-7; /* small: the geometric coupling is O((v/omega)^2) */
    s->vy[0] = -v;
    s->vy[1] = v;
    if (locked) {
        dem_fix(s, 0, DEM_FIX_ROT);
        dem_fix(s, 1, DEM_FIX_ROT);
    } else {
        /* the pure shear mode: zero angular momentum, spins -2v/R */
        s->omega[0] = s->omega[1] = -2.0 * v;
    }
    ck_assert_int_eq(dem_finalize(s), 0);
    dem_implicit *I = use_implicit ? implicit(s, 1.0, DEM_SOLVE_CHOLMOD) : NULL;
    crossings c = {0};
    long steps = (long)(periods_est / h);
    for (long n = 0; n < steps; n++) {
        if (I)
            ck_assert_msg(dem_implicit_step(I, s, h, n, NULL) >= 0, "%s", dem_implicit_why(I));
        else
            dem_step(s, h, NULL);
        cross_feed(&c, s->time, s->us[0]);
    }
    double T = cross_period(&c);
    dem_implicit_free(I);
    dem_free(s);
    return T;
}

static double shear_period(int locked, double ks, double h, double periods_est)
{
    return shear_period_by(locked, ks, h, periods_est, 0);
}

START_TEST(case2_shear_free_and_locked)
{
    /* ks = 1/6: free omega^2 = 6 ks/m = 1; locked 2 ks/m = 1/3. */
    const double ks = 1.0 / 6.0, h = 0.1;
    double Tf = shear_period(0, ks, h, 500 * 2 * M_PI), Tl = shear_period(1, ks, h, 300 * 2 * M_PI * sqrt(3.0));
    double wf = sqrt(6.0 * ks), wl = sqrt(2.0 * ks);
    /* crossing interpolation at omega h <= 0.1: (0.1)^3/24 rad per
     * crossing over >= 300 periods: < 1e-7; allow 1e-6. A wrong lever arm
     * or a missing omega x r would move omega^2 by tens of %. */
    report("2 shear free, omega^2 = 6 ks/m", pow(2.0 * sin(0.5 * h * 2 * M_PI / Tf) / h, 2), 6 * ks);
    report("2 shear locked, omega^2 = 2 ks/m", pow(2.0 * sin(0.5 * h * 2 * M_PI / Tl) / h, 2), 2 * ks);
    ck_assert_msg(fabs(Tf / vv_period(wf, h) - 1.0) < 1e-6, "free: %.9f vs %.9f", Tf, vv_period(wf, h));
    ck_assert_msg(fabs(Tl / vv_period(wl, h) - 1.0) < 1e-6, "locked: %.9f vs %.9f", Tl, vv_period(wl, h));
}
END_TEST

/* ---------------------------------------------------------------- */
/* Case 3: critical time step                                         */
/* ---------------------------------------------------------------- */

static uint64_t lcg(uint64_t *st)
{
    *st = *st * 6364136223846793005ULL + 1442695040888963407ULL;
    return *st >> 11;
}

static double urand(uint64_t *st)
{
    return (double)lcg(st) * 0x1.0p-53 - 0.5;
}

/* A free chain of N unit discs (kn = 1, no shear), random x-displacements;
 * returns 1 when the largest displacement grows past 1e6 times the start
 * within `steps`. */
static dem_system *chain(int N, double kn, double beta)
{
    dem_system *s = dem_create();
    dem_bond_props p = props(kn, 0.0, beta, 0.0);
    dem_add_props(s, &p);
    for (int k = 0; k < N; k++)
        dem_add_disc(s, 2.0 * k, 0.0, 1.0, RHO1);
    for (int k = 0; k + 1 < N; k++)
        dem_add_bond(s, (size_t)k, (size_t)k + 1, 0);
    return s;
}

/* with body damping (dem_damp after each step; DEM_DAMP_NONE: nothing) and,
 * when `moving`, random initial velocities too */
static int blows_up_with(int N, double beta, dem_damp_model model, double coef, int moving, double h, long steps)
{
    dem_system *s = chain(N, 1.0, beta);
    uint64_t st = 12345;
    for (int k = 0; k < N; k++)
        s->x[k] += 1e-6 * urand(&st);
    for (int k = 0; k < N; k++) {
        s->px[k] = s->x[k];
        if (moving)
            s->vx[k] = 1e-6 * urand(&st);
    }
    ck_assert_int_eq(dem_finalize(s), 0);
    int blown = 0;
    for (long n = 0; n < steps && !blown; n++) {
        dem_step(s, h, NULL);
        dem_damp(s, h, model, coef, NULL);
        for (int k = 0; k < N; k++)
            if (!(fabs(s->x[k] - 2.0 * k) < 1.0))
                blown = 1;
    }
    dem_free(s);
    return blown;
}

static int blows_up(int N, double beta, double h, long steps)
{
    return blows_up_with(N, beta, DEM_DAMP_NONE, 0.0, 0, h, steps);
}

/* The chain with body damping and no dashpots, started with random
 * velocities too: local damping is not linear, and a start from rest is a
 * special orbit (with the sign taken from the on-step velocity instead, a
 * single oscillator released from rest at alpha 0.7 stayed bounded up to
 * 1.55 times the limit). */
static int blows_up_damped(int N, dem_damp_model model, double coef, double h, long steps)
{
    return blows_up_with(N, 0.0, model, coef, 1, h, steps);
}

static double measured_limit_with(int N, double beta, dem_damp_model model, double coef, double lo, double hi,
                                  long steps)
{
    for (int it = 0; it < 30; it++) {
        double mid = 0.5 * (lo + hi);
        if (model == DEM_DAMP_NONE ? blows_up(N, beta, mid, steps) : blows_up_damped(N, model, coef, mid, steps))
            hi = mid;
        else
            lo = mid;
    }
    return 0.5 * (lo + hi);
}

static double measured_limit(int N, double beta, double lo, double hi, long steps)
{
    return measured_limit_with(N, beta, DEM_DAMP_NONE, 0.0, lo, hi, steps);
}

static double measured_limit_damped(int N, dem_damp_model model, double coef, double lo, double hi, long steps)
{
    return measured_limit_with(N, 0.0, model, coef, lo, hi, steps);
}

START_TEST(case3_critical_step)
{
    /* free chain, N = 10, m = k = 1: h_c = sqrt(m/k) / cos(pi / 2N) */
    const int N = 10;
    double hc = 1.0 / cos(M_PI / (2.0 * N));
    ck_assert_msg(!blows_up(N, 0.0, 0.98 * hc, 20000), "stable at 0.98 h_c");
    ck_assert_msg(blows_up(N, 0.0, 1.02 * hc, 20000), "unstable at 1.02 h_c");
    /* Bisection on the blow-up: 6000 steps amplify by |lambda|^6000 with
     * |lambda| - 1 ~ 2 sqrt(delta) just above h_c (1 + delta), so a factor
     * 1e6 / 1e-6 = 1e12 is reached for delta >~ 2e-5: the threshold is
     * found to 1e-4. */
    double hm = measured_limit(N, 0.0, 0.9 * hc, 1.1 * hc, 6000);
    report("3 chain N=10 blow-up step", hm, hc);
    ck_assert_msg(fabs(hm / hc - 1.0) < 1e-4, "chain: measured %.6f, theory %.6f", hm, hc);
    /* two bodies: h_c = 2 / omega, omega = sqrt(k / m_c) = sqrt 2 */
    double h2 = measured_limit(2, 0.0, 1.0, 2.0, 6000);
    report("3 two-body blow-up step 2/omega", h2, sqrt(2.0));
    ck_assert_msg(fabs(h2 / sqrt(2.0) - 1.0) < 1e-4, "two bodies: measured %.6f, theory %.6f", h2, sqrt(2.0));
    /* damped (beta = 0.5): (2/omega)(sqrt(1 + beta^2) - beta). Here a real
     * eigenvalue crosses -1, so |lambda| - 1 grows only linearly in delta
     * (~0.7 delta): 1e5 steps resolve delta ~ 4e-4 ... allow 1e-3. */
    double hd = measured_limit(2, 0.5, 0.5, 1.5, 100000), hdt = sqrt(2.0) * (sqrt(1.25) - 0.5);
    report("3 two-body damped b=0.5 blow-up step", hd, hdt);
    ck_assert_msg(fabs(hd / hdt - 1.0) < 1e-3, "damped: measured %.6f, theory %.6f", hd, hdt);
    /* The PFC estimate: interior body sqrt(m / 2k), below the measured
     * limit (safe) by the factor sqrt 2 cos(pi/2N) for the chain. */
    dem_system *s = chain(N, 1.0, 0.0);
    ck_assert_int_eq(dem_finalize(s), 0);
    dem_dt_estimate e = dem_critical_step(s);
    ck_assert_double_eq_tol(e.dt_translation, sqrt(0.5), 1e-14);
    ck_assert(isinf(e.dt_rotation)); /* central forces only: no rotational stiffness */
    ck_assert(e.dt < hm);
    dem_free(s);
    s = chain(2, 1.0, 0.5);
    ck_assert_int_eq(dem_finalize(s), 0);
    e = dem_critical_step(s);
    ck_assert_double_eq_tol(e.dt, sqrt(1.25) - 0.5, 1e-14);
    ck_assert(e.dt < hd);
    dem_free(s);
}
END_TEST

/* The leapfrog limits of the body damping models (docs/models/dem.md,
 * "Damping models"). Local damping: in the fastest mode (period 2 steps)
 * each body's force opposes its velocity, so D = -alpha |F| sign(v) adds
 * alpha to the stiffness and the limit is (2/omega)/sqrt(1 + alpha), not
 * the undamped 2/omega. Drag with the half-step velocity: a dashpot of
 * ratio z = c/(2 omega), (2/omega)(sqrt(1 + z^2) - z). */
START_TEST(damping_critical_step)
{
    const int N = 10;
    double hc = 1.0 / cos(M_PI / (2.0 * N)), w2 = sqrt(2.0); /* chain limit; two-body omega */
    /* Local: past the limit the 2-cycle grows as an undamped mode of
     * stiffness k (1 + alpha) (measured to 1e-9); allow 1e-3 as for the
     * damped dashpot of case 3. */
    double a = 0.7, th = (2.0 / w2) / sqrt(1.0 + a);
    double hl = measured_limit_damped(2, DEM_DAMP_LOCAL, a, 0.5, 1.6, 100000);
    report("damp two-body local alpha 0.7 blow-up", hl, th);
    ck_assert_msg(fabs(hl / th - 1.0) < 1e-3, "local two bodies: measured %.6f, theory %.6f", hl, th);
    ck_assert_msg(hl < 0.8 * (2.0 / w2), "local damping must lower the undamped limit 2/omega (measured %.6f)", hl);
    a = 0.3;
    th = hc / sqrt(1.0 + a);
    hl = measured_limit_damped(N, DEM_DAMP_LOCAL, a, 0.7, 1.2, 100000);
    report("damp chain N=10 local alpha 0.3 blow-up", hl, th);
    ck_assert_msg(fabs(hl / th - 1.0) < 1e-3, "local chain: measured %.6f, theory %.6f", hl, th);
    /* Drag, c = 0.5 on the two bodies (omega sqrt 2, z = c / 2 omega). */
    double c = 0.5, z = c / (2.0 * w2), td = (2.0 / w2) * (sqrt(1.0 + z * z) - z);
    double hd = measured_limit_damped(2, DEM_DAMP_DRAG, c, 0.8, 1.6, 100000);
    report("damp two-body drag c 0.5 blow-up", hd, td);
    ck_assert_msg(fabs(hd / td - 1.0) < 1e-3, "drag two bodies: measured %.6f, theory %.6f", hd, td);
    ck_assert_msg(hd < 0.9 * (2.0 / w2), "drag c 0.5 lowers the limit by %.4f (measured %.6f)", td / (2.0 / w2),
                  hd);
    /* A light drag (c / omega = 1e-2) moves the chain's limit by c/2 omega
     * only: drag changes the limit slightly. */
    c = 0.01;
    double wc = 2.0 / hc; /* the chain's fastest omega */
    z = c / (2.0 * wc);
    td = hc * (sqrt(1.0 + z * z) - z);
    hd = measured_limit_damped(N, DEM_DAMP_DRAG, c, 0.9, 1.1, 100000);
    report("damp chain N=10 drag c 0.01 blow-up", hd, td);
    ck_assert_msg(fabs(hd / td - 1.0) < 1e-3, "drag chain: measured %.6f, theory %.6f", hd, td);
}
END_TEST

/* What each model does to a slow oscillation (omega h = 0.01): two bodies
 * released from a stretch. Local damping takes the amplitude down by
 * sqrt((1 - alpha)/(1 + alpha)) every half period whatever the frequency
 * (stiffness k (1 + alpha) on the way out, k (1 - alpha) on the way back);
 * drag by exp(-c t / 2). */
static double half_period_ratio(dem_damp_model model, double coef)
{
    dem_system *s = two_discs(props(1.0, 0.0, 0.0, 0.0));
    ck_assert_int_eq(dem_finalize(s), 0);
    s->x[1] += 1e-3;
    s->px[1] = s->x[1];
    dem_refresh_forces(s, NULL);
    double h = 0.01 / sqrt(2.0), ext[3] = {0}, uprev = 1e-3, vprev = 0.0;
    int n_ext = 0;
    for (long n = 0; n < 400000 && n_ext < 3; n++) {
        dem_step(s, h, NULL);
        dem_damp(s, h, model, coef, NULL);
        double u = s->x[1] - s->x[0] - 2.0, v = s->vx[1] - s->vx[0];
        if (n > 0 && ((vprev < 0.0 && v >= 0.0) || (vprev > 0.0 && v <= 0.0)))
            ext[n_ext++] = fabs(fabs(u) > fabs(uprev) ? u : uprev);
        uprev = u;
        vprev = v;
    }
    dem_free(s);
    ck_assert_int_eq(n_ext, 3);
    return ext[2] / ext[1];
}

START_TEST(damping_decay)
{
    double a = 0.5, want = sqrt((1.0 - a) / (1.0 + a));
    double got = half_period_ratio(DEM_DAMP_LOCAL, a);
    report("damp local alpha 0.5: amplitude ratio per half period", got, want);
    /* continuum result; the step (omega h 0.01) and the sampling of the
     * extremum at whole steps put it off by ~omega h = 1e-2 */
    ck_assert_msg(fabs(got / want - 1.0) < 1e-2, "local: ratio %.6f, expected %.6f", got, want);
    double c = 0.1, w = sqrt(2.0), want_d = exp(-0.5 * c * M_PI / (w * sqrt(1.0 - c * c / (4.0 * w * w))));
    got = half_period_ratio(DEM_DAMP_DRAG, c);
    report("damp drag c 0.1: amplitude ratio per half period", got, want_d);
    ck_assert_msg(fabs(got / want_d - 1.0) < 1e-2, "drag: ratio %.6f, expected %.6f", got, want_d);
}
END_TEST

/* ---------------------------------------------------------------- */
/* Case 4: energy                                                     */
/* ---------------------------------------------------------------- */

/* Velocity Verlet conserves exactly, for a linear system, the shadow
 * energy E - (h^2/8) F^T M^-1 F (for x'' = -w^2 x: v^2/2 + w^2 x^2 (1 -
 * (w h)^2/4)/2): its drift measures the integrator free of the on-step
 * swing. */
static double shadow_energy(const dem_system *s, double h)
{
    double c = 0.0;
    for (size_t b = 0; b < s->n_bodies; b++)
        c += s->fx[b] * s->fx[b] * s->inv_mx[b] + s->fy[b] * s->fy[b] * s->inv_my[b] +
             s->torque[b] * s->torque[b] * s->inv_I[b];
    return dem_kinetic_energy(s) + dem_potential_energy(s) - h * h / 8.0 * c;
}

START_TEST(case4_energy_two_body)
{
    const double h = 0.2; /* omega h = 0.2 */
    dem_system *s = two_discs(props(0.5, 0.0, 0.0, 0.0));
    s->vx[0] = -1e-1;
    s->vx[1] = 1e-1;
    ck_assert_int_eq(dem_finalize(s), 0);
    long steps = (long)(1000 * 2.0 * M_PI / h);
    double emin = INFINITY, emax = 0.0, S0 = shadow_energy(s, h), Smax = 0.0;
    for (long n = 0; n < steps; n++) {
        dem_step(s, h, NULL);
        double E = dem_kinetic_energy(s) + dem_potential_energy(s);
        emin = fmin(emin, E);
        emax = fmax(emax, E);
        Smax = fmax(Smax, fabs(shadow_energy(s, h) / S0 - 1.0));
    }
    /* The energy swings by q/(1 - q), q = (omega h)^2/4 = 0.01; the
     * extremes are sampled within a phase of ~1e-3 over 1000
     * incommensurate periods (relative error ~1e-6); allow 1e-4. */
    double q = 0.25 * h * h, swing = (emax - emin) / emin;
    report("4 energy swing (omega h 0.2)", swing, q / (1 - q));
    report("4 shadow energy drift, 1000 periods", Smax, 0.0);
    ck_assert_msg(fabs(swing / (q / (1.0 - q)) - 1.0) < 1e-4, "swing %.8g, expected %.8g", swing, q / (1 - q));
    /* No drift: the shadow energy stays put to round-off. Positions of
     * size 2 carry a stretch of 0.1, so each step rounds it by ~2e-16 x
     * 2 / 0.1 = 4e-15, a random walk of ~1e-12 over 31400 steps; allow
     * 1e-11, a billion times below the swing (at a stretch of 1e-3 the
     * same round-off gives 1.4e-11, as measured). RK4 at omega h = 0.2 would lose
     * ~(omega h)^6/144 per step: 14 % here. */
    ck_assert_msg(Smax < 1e-11, "shadow energy drifts by %.3g", Smax);
    dem_free(s);
}
END_TEST

/* Seven unit discs of a triangular lattice (spacing 2) around the origin
 * and their 12 bonds, bond type 0. */
static void add_hexagon(dem_system *s)
{
    dem_add_disc(s, 0.0, 0.0, 1.0, RHO1);
    for (int k = 0; k < 6; k++)
        dem_add_disc(s, 2.0 * cos(k * M_PI / 3.0), 2.0 * sin(k * M_PI / 3.0), 1.0, RHO1);
    for (int k = 1; k <= 6; k++) {
        dem_add_bond(s, 0, (size_t)k, 0);
        dem_add_bond(s, (size_t)k, (size_t)(k % 6 + 1), 0);
    }
}

/* A hexagon of 7 unit discs plus three 3-disc clumps around it, all
 * bonded with normal and shear springs, free rotation: the rotation
 * integrator and the incremental shear under drift. */
static dem_system *network(double kn, double ks, double bn, double bs)
{
    dem_system *s = dem_create();
    dem_bond_props p = props(kn, ks, bn, bs);
    dem_add_props(s, &p);
    add_hexagon(s);
    /* clumps of three unit discs spacing 1, radial, outside discs 1, 3, 5 */
    for (int c = 0; c < 3; c++) {
        double a = 2.0 * c * M_PI / 3.0, ex = cos(a), ey = sin(a);
        size_t p0 = s->n_particles;
        dem_add_line_clump(s, 4.0 * ex, 4.0 * ey, 6.0 * ex, 6.0 * ey, 3, 1.0, RHO1);
        dem_add_bond(s, (size_t)(2 * c + 1), p0, 0);
    }
    return s;
}

static void random_velocities(dem_system *s, double amp, uint64_t seed)
{
    uint64_t st = seed;
    for (size_t b = 0; b < s->n_bodies; b++) {
        s->vx[b] = amp * urand(&st);
        s->vy[b] = amp * urand(&st);
        s->omega[b] = amp * urand(&st);
    }
}

START_TEST(case4_energy_network)
{
    dem_system *s = network(1.0, 0.5, 0.0, 0.0);
    random_velocities(s, 1e-4, 7);
    ck_assert_int_eq(dem_finalize(s), 0);
    /* the fastest mode has omega <= sqrt 2 / dt_est (the estimate is
     * about sqrt 2 below the limit 2 / omega): h = 0.1 dt_est gives
     * omega h <= 0.14, and 1000 of its periods take 45000 steps */
    double h = 0.1 * dem_critical_step(s).dt;
    const long steps = 45000;
    double E0 = dem_kinetic_energy(s) + dem_potential_energy(s), emin = E0, emax = E0;
    double S0 = shadow_energy(s, h), Smax = 0.0;
    for (long n = 0; n < steps; n++) {
        dem_step(s, h, NULL);
        double E = dem_kinetic_energy(s) + dem_potential_energy(s);
        emin = fmin(emin, E);
        emax = fmax(emax, E);
        Smax = fmax(Smax, fabs(shadow_energy(s, h) / S0 - 1.0));
    }
    /* on-step swing of order (omega h)^2/4 <= 5e-3 */
    report("4 network swing", (emax - emin) / E0, 0.0);
    report("4 network shadow drift (45000 steps)", Smax, 0.0);
    ck_assert_msg((emax - emin) / E0 < 1e-2, "swing %.3g", (emax - emin) / E0);
    /* The shadow energy is exact only for a linear system; this one is
     * linear up to contact rotations of ~1e-4 rad (turning normals, the
     * incremental shear spring), so it wanders at that order (measured
     * 6.5e-7 of E). Allow 1.1e-5: 40 times below the on-step swing
     * (4.2e-4), which an RK4 rotation update (dissipating ~(omega h)^6/144
     * a step, ~4e-8 x 45000 = 2e-3 here) would cross. */
    ck_assert_msg(Smax < 1.1e-5, "shadow energy drifts by %.3g (swing %.3g)", Smax, (emax - emin) / E0);
    dem_free(s);
}
END_TEST

/* ---------------------------------------------------------------- */
/* Case 5: chain waves and lattice moduli                              */
/* ---------------------------------------------------------------- */

START_TEST(case5_chain_dispersion)
{
    /* fixed-fixed chain: N free unit discs between two fixed anchors,
     * spacing a = 2, k = 1: mode j has q = j pi / ((N + 1) a) and
     * omega = 2 sqrt(k/m) sin(q a / 2) (group velocity a sqrt(k/m)
     * cos(q a / 2)); its Verlet period follows vv_period. */
    const int N = 20;
    const double a = 2.0, h = 0.05;
    int modes[] = {1, 5, 12, 20};
    for (int mi = 0; mi < 4; mi++) {
        int j = modes[mi];
        dem_system *s = chain(N + 2, 1.0, 0.0);
        dem_fix(s, 0, DEM_FIX_ALL);
        dem_fix(s, (size_t)N + 1, DEM_FIX_ALL);
        for (int n = 1; n <= N; n++)
            s->x[n] += 1e-6 * sin(j * n * M_PI / (N + 1));
        for (int n = 0; n < N + 2; n++)
            s->px[n] = s->x[n];
        ck_assert_int_eq(dem_finalize(s), 0);
        double q = j * M_PI / ((N + 1) * a), w = 2.0 * sin(0.5 * q * a);
        long steps = (long)(200.0 * 2.0 * M_PI / w / h);
        int probe = (j == 12) ? 4 : 1;
        crossings c = {0};
        for (long n = 0; n < steps; n++) {
            dem_step(s, h, NULL);
            cross_feed(&c, s->time, s->x[probe] - a * probe);
        }
        double T = cross_period(&c);
        /* 200 periods, omega h <= 0.1: crossing error / 200 periods < 1e-6 */
        report("5 chain mode period", T, vv_period(w, h));
        ck_assert_msg(fabs(T / vv_period(w, h) - 1.0) < 1e-5, "mode %d: %.9f vs %.9f", j, T, vv_period(w, h));
        if (j == 1) {
            /* the long wave travels at a sqrt(k/m): omega/q within
             * 1 - (qa)^2/24 = 0.9991 of it */
            double cph = (2.0 * M_PI / T) / q;
            report("5 long-wave speed vs a sqrt(k/m)", cph, a);
            ck_assert_msg(fabs(cph / (a * 1.0) - 1.0) < 2e-3, "wave speed %.5f, a sqrt(k/m) = %.5f", cph, a);
        }
        dem_free(s);
    }
}
END_TEST

/* Stress of a 7-disc hexagon (12 bonds, 4 of each orientation) strained
 * affinely by prescribed velocities: sigma = -W / (12 A_bond), A_bond =
 * (sqrt 3 / 6) a^2 the area per bond of the triangular lattice. */
static void hexagon_stress(double kn, double ks, const double L[4], double eps, double sig[4])
{
    dem_system *s = dem_create();
    dem_bond_props p = props(kn, ks, 0.0, 0.0);
    dem_add_props(s, &p);
    add_hexagon(s);
    const int steps = 100;
    const double h = 1.0, rate = eps / (steps * h);
    for (size_t b = 0; b < s->n_bodies; b++) {
        dem_fix(s, b, DEM_FIX_ALL);
        s->vx[b] = rate * (L[0] * s->x[b] + L[1] * s->y[b]);
        s->vy[b] = rate * (L[2] * s->x[b] + L[3] * s->y[b]);
    }
    ck_assert_int_eq(dem_finalize(s), 0);
    for (int n = 0; n < steps; n++)
        dem_step(s, h, NULL);
    double W[4];
    dem_bond_virial(s, W);
    double A = 12.0 * (sqrt(3.0) / 6.0) * 4.0;
    for (int k = 0; k < 4; k++)
        sig[k] = -W[k] / A;
    dem_free(s);
}

START_TEST(case5_lattice_moduli)
{
    const double kn = 1.0, ks = 0.3, eps = 1e-6;
    double lam = sqrt(3.0) / 4.0 * (kn - ks), mu = sqrt(3.0) / 4.0 * (kn + ks), sig[4];
    /* geometric non-linearity is O(eps) = 1e-6 relative: allow 1e-5 */
    double uni[4] = {1, 0, 0, 0};
    hexagon_stress(kn, ks, uni, eps, sig);
    report("5 lattice lambda + 2 mu", sig[0] / eps, lam + 2 * mu);
    report("5 lattice lambda", sig[3] / eps, lam);
    ck_assert_msg(fabs(sig[0] / (eps * (lam + 2 * mu)) - 1.0) < 1e-5, "sxx %.9g, (l+2m) e %.9g", sig[0],
                  eps * (lam + 2 * mu));
    ck_assert_msg(fabs(sig[3] / (eps * lam) - 1.0) < 1e-5, "syy %.9g, l e %.9g", sig[3], eps * lam);
    ck_assert(fabs(sig[1]) < 1e-5 * eps * mu && fabs(sig[2]) < 1e-5 * eps * mu);
    double shear[4] = {0, 1, 1, 0}; /* eps_xy = eps */
    hexagon_stress(kn, ks, shear, eps, sig);
    report("5 lattice mu", sig[1] / (2 * eps), mu);
    ck_assert_msg(fabs(sig[1] / (2 * mu * eps) - 1.0) < 1e-5, "sxy %.9g, 2 mu e %.9g", sig[1], 2 * mu * eps);
    ck_assert_msg(fabs(sig[2] / (2 * mu * eps) - 1.0) < 1e-5, "syx %.9g", sig[2]);
    ck_assert(fabs(sig[0]) < 1e-5 * eps * mu && fabs(sig[3]) < 1e-5 * eps * mu);
    /* ks = 0: lambda = mu = sqrt(3) kn / 4 (central springs) */
    hexagon_stress(kn, 0.0, uni, eps, sig);
    ck_assert(fabs(sig[3] / sig[0] - 1.0 / 3.0) < 1e-5);
}
END_TEST

/* ---------------------------------------------------------------- */
/* Case 6 and the clump geometry                                      */
/* ---------------------------------------------------------------- */

/* The union's moments by a midpoint rule in y of the cross-section
 * [-h(y), h(y)], h = max over ALL discs (not the nearest-centre slicing
 * of the kernel): independent of its bookkeeping. Error ~ M^-1.5 at the
 * sqrt ends: ~1e-9 for M = 2e6. */
static void union_by_quadrature(unsigned n, const double *u, double r, double *A, double *c, double *J)
{
    const long M = 2000000;
    double y0 = u[0] - r, y1 = u[n - 1] + r, dy = (y1 - y0) / M, a = 0, m1 = 0, jx = 0, jy = 0;
    for (long k = 0; k < M; k++) {
        double y = y0 + (k + 0.5) * dy, hh = 0.0;
        for (unsigned i = 0; i < n; i++) {
            double q = r * r - (y - u[i]) * (y - u[i]);
            if (q > hh * hh)
                hh = sqrt(q);
        }
        a += 2 * hh * dy;
        m1 += 2 * hh * y * dy;
        jy += 2 * hh * y * y * dy;
        jx += (2.0 / 3.0) * hh * hh * hh * dy;
    }
    *A = a;
    *c = m1 / a;
    *J = jx + jy - a * (*c) * (*c);
}

START_TEST(case6_clump_mass_union)
{
    /* three unit discs, spacing 1: union = 3 pi - 2 lens(1, 1) = 6.968 */
    double lens = 2.0 * acos(0.5) - 0.5 * sqrt(3.0), A3 = 3 * M_PI - 2 * lens;
    ck_assert_double_eq_tol(dem_lens_area(1.0, 1.0), lens, 1e-15);
    ck_assert_double_eq_tol(dem_union_area_line(3, 1.0, 1.0), A3, 1e-14);
    dem_system *s = dem_create();
    long b = dem_add_line_clump(s, -1.0, 0.0, 1.0, 0.0, 3, 1.0, 2.5);
    ck_assert_int_eq(b, 0);
    ck_assert_double_eq_tol(s->mass[0], 2.5 * A3, 1e-13);
    double below = 1.0 - s->mass[0] / (2.5 * 3 * M_PI);
    /* 26.1 % below the sum of the discs (the sum is 35 % above the union) */
    report("6 clump mass / sum of discs", s->mass[0] / (2.5 * 3 * M_PI), A3 / (3 * M_PI));
    ck_assert_msg(fabs(below - 0.2607) < 5e-4, "union %.4f below the discs' sum", below);
    dem_free(s);

    /* exact moments against quadrature: the example, a cell (9 discs r = 8
     * spacing 10.5), discs closer than r (second neighbours overlap too),
     * discs apart (s > 2r) and uneven centres; 1e-7 relative covers the
     * quadrature's ~1e-9 */
    double ex1[] = {-1, 0, 1}, ex3[] = {-1, -0.5, 0, 0.5, 1}, ex4[] = {0, 2.5, 5}, ex5[] = {0, 0.7, 2.9, 3.1};
    double cell[9];
    for (int k = 0; k < 9; k++)
        cell[k] = (k - 4) * 10.5;
    struct {
        unsigned n;
        const double *u;
        double r;
    } cases[] = {{3, ex1, 1.0}, {9, cell, 8.0}, {5, ex3, 1.0}, {3, ex4, 1.0}, {4, ex5, 1.0}};
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        double A, c, J, Aq, cq, Jq;
        dem_union_line_moments(cases[k].n, cases[k].u, cases[k].r, &A, &c, &J);
        union_by_quadrature(cases[k].n, cases[k].u, cases[k].r, &Aq, &cq, &Jq);
        ck_assert_msg(fabs(A / Aq - 1) < 1e-7, "case %zu area %.10g vs %.10g", k, A, Aq);
        ck_assert_msg(fabs(c - cq) < 1e-7 * cases[k].r, "case %zu centroid %.10g vs %.10g", k, c, cq);
        ck_assert_msg(fabs(J / Jq - 1) < 1e-7, "case %zu polar %.10g vs %.10g", k, J, Jq);
    }
    /* equal spacing: the moments' area is the closed form */
    double A;
    dem_union_line_moments(9, cell, 8.0, &A, NULL, NULL);
    ck_assert_double_eq_tol(A, dem_union_area_line(9, 8.0, 10.5), 1e-9);
    double A5;
    dem_union_line_moments(5, ex3, 1.0, &A5, NULL, NULL);
    ck_assert_double_eq_tol(A5, dem_union_area_line(5, 1.0, 0.5), 1e-12);
}
END_TEST

START_TEST(radius_for_constant_area)
{
    /* a cell: 9 discs r = 8 spanning 100 um; keep its area as L changes */
    const double A0 = dem_union_area_line(9, 8.0, 10.5);
    double r, prev = INFINITY;
    ck_assert_int_eq(dem_radius_for_area(9, 100.0, A0, &r), CARDEM_OK);
    ck_assert_double_eq_tol(r, 8.0, 1e-12);
    for (double L = 60.0; L <= 125.0; L += 5.0) {
        ck_assert_int_eq(dem_radius_for_area(9, L, A0, &r), CARDEM_OK);
        double s = (L - 2 * r) / 8.0;
        /* Newton to round-off: the area is kept to 1e-13 relative */
        ck_assert_msg(fabs(dem_union_area_line(9, r, s) / A0 - 1.0) < 1e-13, "L %g: r %.12g", L, r);
        ck_assert(r < prev); /* shorter cell, fatter discs */
        prev = r;
    }
    /* from the radius at a length 1 % longer: the same radius to
     * round-off in fewer area evaluations than from the bracket's middle */
    int cold = 0, warm = 0;
    double rc, rw, r1;
    ck_assert_int_eq(dem_radius_for_area(9, 94.0 * 1.01, A0, &r1), CARDEM_OK);
    ck_assert_int_eq(dem_radius_for_area_from(9, 94.0, A0, 0.25 * 94.0, &rc, &cold), CARDEM_OK);
    ck_assert_int_eq(dem_radius_for_area_from(9, 94.0, A0, r1, &rw, &warm), CARDEM_OK);
    report("radius for area: evaluations from the middle, from the last radius", (double)cold, (double)warm);
    ck_assert_msg(fabs(rw / rc - 1.0) < 1e-14, "warm %.17g cold %.17g", rw, rc);
    ck_assert_msg(warm < cold && warm <= 4, "evaluations: warm %d, cold %d", warm, cold);
    /* the discs separate (s = 2r) at L = 18 r, 9 pi r^2 = A0: L = 128.5 */
    ck_assert_int_eq(dem_radius_for_area(9, 128.0, A0, &r), CARDEM_OK);
    ck_assert_int_eq(dem_radius_for_area(9, 129.0, A0, &r), CARDEM_EINVAL);
    /* bad input: no radius gives this area, or the discs fall apart */
    ck_assert_int_eq(dem_radius_for_area(9, 100.0, 0.25 * M_PI * 1e4, &r), CARDEM_EINVAL);
    ck_assert_int_eq(dem_radius_for_area(1, 100.0, A0, &r), CARDEM_EINVAL);
    ck_assert_int_eq(dem_radius_for_area(9, -1.0, A0, &r), CARDEM_EINVAL);
    ck_assert_int_eq(dem_radius_for_area(9, 2000.0, A0, &r), CARDEM_EINVAL);
}
END_TEST

/* ---------------------------------------------------------------- */
/* Breaking, conservation, split independence, tissue                  */
/* ---------------------------------------------------------------- */

START_TEST(bond_breaks_at_strength)
{
    /* disc 1 pulled away at v = 0.01 per unit time; kn = 2, tensile
     * strength 0.1: the spring force 2 (0.01 t) passes 0.1 at t = 5, i.e.
     * in step 51 of h = 0.1 (positions after step n: 0.01 n h). */
    dem_bond_props p = props(2.0, 1.0, 0.0, 0.0);
    p.tensile_strength = 0.1;
    dem_system *s = two_discs(p);
    dem_fix(s, 1, DEM_FIX_ALL);
    dem_fix(s, 0, DEM_FIX_ALL);
    s->vx[1] = 0.01;
    s->records = 1; /* bfx, bfn read below */
    ck_assert_int_eq(dem_finalize(s), 0);
    uint32_t out[4];
    int broke_at = -1;
    for (int n = 1; n <= 100; n++) {
        size_t k = dem_step(s, 0.1, NULL);
        if (k) {
            ck_assert_int_eq(broke_at, -1);
            broke_at = n;
            ck_assert_double_eq(s->bfx[0], 0.0);
            ck_assert_uint_eq(dem_take_broken(s, out, 4), 1);
            ck_assert_uint_eq(out[0], 0);
            ck_assert_uint_eq(dem_take_broken(s, out, 4), 0); /* reported once */
        } else if (broke_at < 0) {
            ck_assert(-s->bfn[0] <= 0.1);
        }
    }
    ck_assert_int_eq(broke_at, 51);
    ck_assert_double_eq(dem_potential_energy(s), 0.0);
    ck_assert_uint_eq(s->n_broken, 1);
    dem_free(s);

    /* shear: disc 1 slides in y; ks = 1, shear strength 0.05 -> u_s 0.05 */
    p = props(2.0, 1.0, 0.0, 0.0);
    p.shear_strength = 0.05;
    s = two_discs(p);
    dem_fix(s, 0, DEM_FIX_ALL);
    dem_fix(s, 1, DEM_FIX_ALL);
    s->vy[1] = 0.01;
    ck_assert_int_eq(dem_finalize(s), 0);
    broke_at = -1;
    for (int n = 1; n <= 100 && broke_at < 0; n++)
        if (dem_step(s, 0.1, NULL))
            broke_at = n;
    /* u_s = 0.001 n (to O(rotation of the contact) ~ 1e-6 at 5 %): 51 */
    ck_assert_int_eq(broke_at, 51);
    dem_free(s);
}
END_TEST

START_TEST(momentum_conserved)
{
    /* internal forces act at one contact point, equal and opposite: linear
     * and angular momentum are conserved by the kicks and the drifts
     * exactly, so to round-off (1e-12 of the scale), damped or not. */
    dem_system *s = network(1.0, 0.7, 0.3, 0.3);
    random_velocities(s, 1e-2, 3);
    ck_assert_int_eq(dem_finalize(s), 0);
    double P0[3] = {0}, P[3];
    for (size_t b = 0; b < s->n_bodies; b++) {
        P0[0] += s->mass[b] * s->vx[b];
        P0[1] += s->mass[b] * s->vy[b];
        P0[2] += s->mass[b] * (s->x[b] * s->vy[b] - s->y[b] * s->vx[b]) + s->inertia[b] * s->omega[b];
    }
    double E0 = dem_kinetic_energy(s);
    double h = 0.2 * dem_critical_step(s).dt;
    for (int n = 0; n < 20000; n++)
        dem_step(s, h, NULL);
    memset(P, 0, sizeof P);
    for (size_t b = 0; b < s->n_bodies; b++) {
        P[0] += s->mass[b] * s->vx[b];
        P[1] += s->mass[b] * s->vy[b];
        P[2] += s->mass[b] * (s->x[b] * s->vy[b] - s->y[b] * s->vx[b]) + s->inertia[b] * s->omega[b];
    }
    for (int k = 0; k < 3; k++)
        ck_assert_msg(fabs(P[k] - P0[k]) < 1e-12, "momentum %d: %.3g -> %.3g", k, P0[k], P[k]);
    /* and the dashpots took energy out (relative motion damped) */
    ck_assert(dem_kinetic_energy(s) + dem_potential_energy(s) < 0.9 * E0);
    dem_free(s);
}
END_TEST

/* A parallel-for that cuts [0, n) into uneven chunks run in reverse. */
static int reverse_chunks(void *ctx, size_t n, dem_range_fn fn, void *arg)
{
    size_t chunk = *(size_t *)ctx;
    size_t nchunks = (n + chunk - 1) / chunk;
    for (size_t c = nchunks; c-- > 0;) {
        size_t b = c * chunk, e = b + chunk < n ? b + chunk : n;
        fn(arg, b, e);
    }
    return 0;
}

static int omp_for(void *ctx, size_t n, dem_range_fn fn, void *arg)
{
    (void)ctx;
#pragma omp parallel num_threads(2)
    {
        size_t t = (size_t)omp_get_thread_num(), T = (size_t)omp_get_num_threads();
        size_t b = n * t / T, e = n * (t + 1) / T;
        if (b < e)
            fn(arg, b, e);
    }
    return 0;
}

/* The core's parallel_for (core/host.c): a loop of fewer than 64 items a
 * thread runs whole on the calling thread, else one chunk per thread. */
static int host_like_for(void *ctx, size_t n, dem_range_fn fn, void *arg)
{
    if (n < 2 * 64) {
        fn(arg, 0, n);
        return 0;
    }
    return omp_for(ctx, n, fn, arg);
}

typedef struct {
    int runs[64];
    int thread[64];
} tasks_seen;

static void note_tasks(void *arg, size_t b, size_t e)
{
    tasks_seen *S = arg;
    for (size_t k = b; k < e; k++) {
#pragma omp atomic
        S->runs[k]++;
        S->thread[k] = omp_get_thread_num();
    }
}

/* dem_run_tasks: every task once, whatever the count; on the host's
 * parallel_for two tasks land on two threads (dem_run would run them
 * serially: 2 < 64 items a thread). */
START_TEST(run_tasks_spread)
{
    dem_par par = {.fn = host_like_for};
    size_t counts[] = {1, 2, 3, 7, 64};
    for (size_t c = 0; c < sizeof counts / sizeof *counts; c++) {
        tasks_seen S = {{0}, {0}};
        dem_run_tasks(&par, counts[c], note_tasks, &S);
        for (size_t k = 0; k < 64; k++)
            ck_assert_int_eq(S.runs[k], k < counts[c] ? 1 : 0);
        if (counts[c] == 2)
            ck_assert_int_ne(S.thread[0], S.thread[1]);
        tasks_seen R = {{0}, {0}};
        dem_run_tasks(NULL, counts[c], note_tasks, &R);
        for (size_t k = 0; k < 64; k++)
            ck_assert_int_eq(R.runs[k], k < counts[c] ? 1 : 0);
    }
}
END_TEST

static cdm_tissue *small_tissue(size_t nx, size_t ny)
{
    cdm_tissue_spec sp = {.layout = CDM_LAYOUT_FIBRES,
                          .cells_x = nx,
                          .cells_y = ny,
                          .n_cells = nx * ny,
                          .cell_length_um = 100.0,
                          .cell_width_um = 16.0,
                          .seed = 5,
                          .particles_per_cell = 9,
                          .bond_gap_r = 0.25};
    cdm_tissue *t = NULL;
    cdm_err err = {0};
    ck_assert_msg(cdm_tissue_build(&sp, &t, &err) == 0, "%s", err.msg);
    return t;
}

/* Settings of the next tissue_system: scalar bond pass only, tensile
 * strength (0: unbreakable). */
static int g_no_simd, g_no_fuse;
static double g_tensile;

static dem_system *tissue_system(const cardem_tissue *v, dem_rest_rule rest)
{
    /* cell units: um, ms, ng; kn 100 pN/um, ks 50, damping 0.2 */
    dem_bond_props p = {.kn = 100.0, .ks = 50.0, .beta_n = 0.2, .beta_s = 0.2, .tensile_strength = g_tensile};
    dem_system *s = NULL;
    ck_assert_int_eq(dem_from_tissue(v, 1.06e-3 * 16.0, &p, rest, &s), CARDEM_OK);
    s->no_simd = g_no_simd;
    return s;
}

static void run_tissue(dem_system *s, const dem_par *par, int steps)
{
    random_velocities(s, 1e-2, 11);
    ck_assert_int_eq(dem_finalize(s), 0);
    if (g_no_fuse)
        s->ring_mask = 0; /* every body gathered in the gather loop */
    double h = 0.3 * dem_critical_step(s).dt;
    for (int n = 0; n < steps; n++)
        dem_step(s, h, par);
}

/* Particles placed one body at a time or 8 angles at a time from any
 * start are the same bits (libmvec's cos and sin are lane by lane), and
 * within a few ulp of libm's placement. */
START_TEST(place_grouped_same_bits)
{
    cdm_tissue *t = small_tissue(7, 3);
    dem_system *a = tissue_system(cdm_tissue_view(t), DEM_REST_AT_SETUP);
    dem_system *b = tissue_system(cdm_tissue_view(t), DEM_REST_AT_SETUP);
    size_t nb = a->n_bodies, np = a->n_particles;
    for (size_t k = 0; k < nb; k++)
        a->theta[k] = b->theta[k] = 3.0 * sin(1.7 * (double)k + 0.3) + (k % 5 == 0 ? 1e3 : 0.0);
    for (size_t k = 0; k < nb; k++)
        dem_place_body(a, k);
    for (size_t start = 0; start < 9; start += 3) {
        memset(b->px, 0, np * sizeof(double));
        memset(b->py, 0, np * sizeof(double));
        dem_place_bodies(b, start, nb);
        dem_place_bodies(b, 0, start);
        ck_assert(memcmp(a->px, b->px, np * sizeof(double)) == 0);
        ck_assert(memcmp(a->py, b->py, np * sizeof(double)) == 0);
    }
    for (size_t k = 0; k < nb; k++)
        for (uint32_t p = a->pstart[k]; p < a->pstart[k + 1]; p++) {
            double c = cos(a->theta[k]), sn = sin(a->theta[k]);
            double ex = a->x[k] + c * a->lx[p] - sn * a->ly[p], ey = a->y[k] + sn * a->lx[p] + c * a->ly[p];
            ck_assert_msg(fabs(a->px[p] - ex) <= 1e-13 * (fabs(ex) + 100.0) && fabs(a->py[p] - ey) <= 1e-13 * (fabs(ey) + 100.0),
                          "particle %u: (%.17g, %.17g) against libm (%.17g, %.17g)", p, a->px[p], a->py[p], ex, ey);
        }
    dem_free(a);
    dem_free(b);
    cdm_tissue_free(t);
}
END_TEST

START_TEST(split_independent)
{
    cdm_tissue *t = small_tissue(6, 5);
    const cardem_tissue *v = cdm_tissue_view(t);
    dem_system *ref = tissue_system(v, DEM_REST_AT_SETUP);
    run_tissue(ref, NULL, 300);
    size_t chunks[] = {1, 7, 13};
    for (int c = 0; c < 4; c++) {
        dem_system *s = tissue_system(v, DEM_REST_AT_SETUP);
        dem_par par = {.fn = c < 3 ? reverse_chunks : omp_for, .ctx = c < 3 ? &chunks[c] : NULL};
        run_tissue(s, &par, 300);
        ck_assert(memcmp(s->x, ref->x, s->n_bodies * sizeof(double)) == 0);
        ck_assert(memcmp(s->vy, ref->vy, s->n_bodies * sizeof(double)) == 0);
        ck_assert(memcmp(s->omega, ref->omega, s->n_bodies * sizeof(double)) == 0);
        ck_assert(memcmp(s->us, ref->us, s->n_bonds * sizeof(double)) == 0);
        dem_free(s);
    }
    dem_free(ref);
    cdm_tissue_free(t);
}
END_TEST

static int same_state(const dem_system *a, const dem_system *b)
{
    return memcmp(a->x, b->x, a->n_bodies * sizeof(double)) == 0 &&
           memcmp(a->y, b->y, a->n_bodies * sizeof(double)) == 0 &&
           memcmp(a->vx, b->vx, a->n_bodies * sizeof(double)) == 0 &&
           memcmp(a->vy, b->vy, a->n_bodies * sizeof(double)) == 0 &&
           memcmp(a->omega, b->omega, a->n_bodies * sizeof(double)) == 0 &&
           memcmp(a->torque, b->torque, a->n_bodies * sizeof(double)) == 0 &&
           memcmp(a->us, b->us, a->n_bonds * sizeof(double)) == 0 &&
           memcmp(a->bstate, b->bstate, a->n_bonds) == 0;
}

START_TEST(simd_same_bits)
{
    /* The vector bond pass (8 bonds per AVX-512 vector where the CPU has
     * it) against the scalar one: the same bits, with bonds breaking
     * during the run, serially and on 2 threads; per-bond records on
     * (scalar pass) change nothing; nor does the gather outside the pass
     * (not fused), serially and in reversed chunks of 5 bodies. */
    cdm_tissue *t = small_tissue(14, 9);
    const cardem_tissue *v = cdm_tissue_view(t);
    g_tensile = 0.35;
    g_no_simd = 1;
    dem_system *ref = tissue_system(v, DEM_REST_AT_SETUP);
    run_tissue(ref, NULL, 300);
    report("simd: bonds broken in the run (of)", (double)ref->n_broken, (double)ref->n_bonds);
    ck_assert(ref->n_broken > 10 && ref->n_broken < ref->n_bonds / 2);
    ck_assert(ref->ring_mask != 0);
    for (int c = 0; c < 5; c++) {
        g_no_simd = 0;
        g_no_fuse = c >= 3;
        dem_system *s = tissue_system(v, DEM_REST_AT_SETUP);
        if (c == 2)
            s->records = 1;
        report("simd: bond-pass vector width", (double)dem_pass_vector_width(s), c == 2 ? 1.0 : 8.0);
        size_t chunk = 5;
        dem_par par = {.fn = omp_for}, rev = {.fn = reverse_chunks, .ctx = &chunk};
        run_tissue(s, c == 1 ? &par : c == 4 ? &rev : NULL, 300);
        ck_assert(c >= 3 ? s->ring_mask == 0 : s->ring_mask != 0);
        ck_assert_msg(same_state(s, ref), "case %d: vector and scalar bond pass differ", c);
        dem_free(s);
    }
    g_tensile = 0.0;
    g_no_simd = g_no_fuse = 0;
    dem_free(ref);
    cdm_tissue_free(t);
}
END_TEST

START_TEST(unsorted_bonds)
{
    /* Bonds not sorted by the body of i (here: reversed, every other one
     * with i and j swapped) take the owner lists: the same bits for any
     * split, and the motion of the sorted system up to round-off. */
    cdm_tissue *t = small_tissue(6, 5);
    const cardem_tissue *v = cdm_tissue_view(t);
    dem_system *sorted = tissue_system(v, DEM_REST_AT_SETUP);
    dem_system *sys[2];
    for (int c = 0; c < 2; c++) {
        dem_system *s = dem_create();
        ck_assert_int_eq(dem_add_props(s, &sorted->props[0]), 0);
        for (size_t b = 0; b < sorted->n_bodies; b++) {
            unsigned n = sorted->pstart[b + 1] - sorted->pstart[b];
            double lxy[18], r[9];
            for (unsigned q = 0; q < n; q++) {
                lxy[2 * q] = sorted->lx[sorted->pstart[b] + q];
                lxy[2 * q + 1] = sorted->ly[sorted->pstart[b] + q];
                r[q] = sorted->radius[sorted->pstart[b] + q];
            }
            ck_assert_int_eq(dem_add_body(s, sorted->x[b], sorted->y[b], sorted->mass[b], sorted->inertia[b], n, lxy, r),
                             (long)b);
        }
        for (size_t k = sorted->n_bonds; k-- > 0;) {
            int swap = k % 2;
            ck_assert(dem_add_bond(s, swap ? sorted->bj[k] : sorted->bi[k], swap ? sorted->bi[k] : sorted->bj[k], 0) >= 0);
        }
        size_t chunk = 7;
        dem_par par = {.fn = reverse_chunks, .ctx = &chunk};
        run_tissue(s, c ? &par : NULL, 300);
        ck_assert(s->own_k != NULL);
        ck_assert_int_eq(dem_pass_vector_width(s), 1);
        sys[c] = s;
    }
    ck_assert_msg(same_state(sys[0], sys[1]), "unsorted bonds: split changes the bits");
    double *x0 = malloc(sorted->n_bodies * sizeof *x0);
    memcpy(x0, sorted->x, sorted->n_bodies * sizeof *x0);
    run_tissue(sorted, NULL, 300);
    ck_assert(sorted->own_k == NULL);
    double d = 0.0, span = 0.0, moved = 0.0;
    for (size_t b = 0; b < sorted->n_bodies; b++) {
        d = fmax(d, fmax(fabs(sys[0]->x[b] - sorted->x[b]), fabs(sys[0]->y[b] - sorted->y[b])));
        span = fmax(span, fabs(sorted->x[b] - sorted->x[0]));
        moved = fmax(moved, fabs(sorted->x[b] - x0[b]));
    }
    free(x0);
    report("unsorted bonds: largest motion in x (um)", moved, 0.0);
    report("unsorted bonds: largest position difference (um)", d, 0.0);
    ck_assert(moved > 1e-3);
    ck_assert_msg(d < 1e-12 * span, "unsorted bonds differ by %g um", d);
    dem_free(sys[0]);
    dem_free(sys[1]);
    dem_free(sorted);
    cdm_tissue_free(t);
}
END_TEST

START_TEST(from_tissue)
{
    cdm_tissue *t = small_tissue(4, 3);
    const cardem_tissue *v = cdm_tissue_view(t);
    dem_system *s = tissue_system(v, DEM_REST_AT_SETUP);
    ck_assert_uint_eq(s->n_bodies, v->n_cells);
    ck_assert_uint_eq(s->n_particles, 9 * v->n_cells);
    ck_assert_uint_eq(s->n_bonds, v->n_bonds);
    double rho = 1.06e-3 * 16.0, A = dem_union_area_line(9, 8.0, 10.5);
    for (size_t c = 0; c < v->n_cells; c++) {
        ck_assert_double_eq_tol(s->mass[c], rho * A, 1e-12);
        ck_assert_double_eq_tol(s->x[c], v->x_um[c], 1e-12);
        ck_assert_double_eq_tol(s->y[c], v->y_um[c], 1e-12);
        for (unsigned p = 0; p < 9; p++) {
            double px, py;
            cdm_tissue_particle(v, c, p, &px, &py);
            ck_assert_double_eq_tol(s->px[9 * c + p], px, 1e-12);
            ck_assert_double_eq_tol(s->py[9 * c + p], py, 1e-12);
        }
    }
    ck_assert_int_eq(dem_finalize(s), 0);
    /* rest gaps at setup: the layout is stress-free */
    for (size_t b = 0; b < s->n_bodies; b++)
        ck_assert(s->fx[b] == 0.0 && s->fy[b] == 0.0 && s->torque[b] == 0.0);
    dem_dt_estimate e = dem_critical_step(s);
    ck_assert(isfinite(e.dt) && e.dt > 0.0);
    dem_free(s);
    /* touching rest gaps pull gapped particles together */
    s = tissue_system(v, DEM_REST_TOUCHING);
    ck_assert_int_eq(dem_finalize(s), 0);
    double Fmax = 0.0;
    for (size_t b = 0; b < s->n_bodies; b++)
        Fmax = fmax(Fmax, hypot(s->fx[b], s->fy[b]));
    ck_assert(Fmax > 1.0);
    dem_free(s);
    /* a tissue without clumps is refused */
    cardem_tissue none = *v;
    none.particles_per_cell = 0;
    dem_bond_props p = {.kn = 1.0};
    ck_assert_int_eq(dem_from_tissue(&none, 1.0, &p, DEM_REST_AT_SETUP, &s), CARDEM_EINVAL);
    ck_assert_ptr_null(s);
    cdm_tissue_free(t);
}
END_TEST

START_TEST(bad_input)
{
    dem_system *s = dem_create();
    dem_bond_props p = props(-1.0, 0.0, 0.0, 0.0);
    ck_assert_int_eq(dem_add_props(s, &p), -1);
    p = props(NAN, 0.0, 0.0, 0.0);
    ck_assert_int_eq(dem_add_props(s, &p), -1);
    p = props(1.0, 0.0, 0.0, 0.0);
    ck_assert_int_eq(dem_add_props(s, &p), 0);
    ck_assert_int_eq(dem_add_disc(s, 0, 0, 0.0, 1.0), -1);  /* zero radius */
    ck_assert_int_eq(dem_add_disc(s, 0, 0, 1.0, -1.0), -1); /* negative mass */
    ck_assert_int_eq(dem_add_line_clump(s, 0, 0, 2, 0, 3, 1.0, 1.0), 0);
    ck_assert_int_eq(dem_add_bond(s, 0, 1, 0), -1); /* same body */
    ck_assert_int_eq(dem_add_disc(s, 5, 0, 1.0, 1.0), 1);
    ck_assert_int_eq(dem_add_bond(s, 2, 3, 1), -1); /* no such type */
    ck_assert_int_eq(dem_add_bond(s, 2, 9, 0), -1); /* no such particle */
    ck_assert_int_eq(dem_add_bond(s, 2, 3, 0), 0);
    ck_assert_int_eq(dem_finalize(s), 0);
    ck_assert_int_eq(dem_finalize(s), CARDEM_EINVAL);
    ck_assert_int_eq(dem_add_disc(s, 9, 0, 1.0, 1.0), -1); /* after finalize */
    dem_free(s);
}
END_TEST

/* ---------------------------------------------------------------- */
/* The implicit step (dem_implicit.h)                                 */
/* ---------------------------------------------------------------- */

static dem_implicit *implicit(const dem_system *s, double rho, dem_solver solver)
{
    dem_implicit_opts o = dem_implicit_defaults();
    o.rho_inf = rho;
    o.solver = solver;
    o.tol_um = 1e-13;
    o.lever_um = 1.0;
    dem_implicit *I = NULL;
    char why[256];
    ck_assert_msg(dem_implicit_create(s, &o, &I, why, sizeof why) == CARDEM_OK, "%s", why);
    return I;
}

static void istep(dem_implicit *I, dem_system *s, double h, long index, const dem_par *par)
{
    long rc = dem_implicit_step(I, s, h, index, par);
    ck_assert_msg(rc >= 0, "step %ld: %s", index, dem_implicit_why(I));
}

/* One body on a spring to a fixed wall, moving along the bond only:
 * m = 1, kn = 1 (omega = 1), damping ratio beta, displaced by u0. */
static dem_system *wall_oscillator(double beta, double u0)
{
    dem_system *s = two_discs(props(1.0, 0.0, beta, 0.0));
    dem_fix(s, 0, DEM_FIX_ALL);
    dem_fix(s, 1, DEM_FIX_Y | DEM_FIX_ROT);
    ck_assert_int_eq(dem_finalize(s), 0);
    s->x[1] += u0;
    dem_refresh_forces(s, NULL);
    return s;
}

/* u(t) of the damped oscillator released from u0 at rest (omega = 1). */
static double damped_u(double beta, double u0, double t)
{
    double wd = sqrt(1.0 - beta * beta);
    return u0 * exp(-beta * t) * (cos(wd * t) + beta / wd * sin(wd * t));
}

static double oscillator_error(double beta, double rho, double h, double T)
{
    const double u0 = 1e-3;
    dem_system *s = wall_oscillator(beta, u0);
    dem_implicit *I = implicit(s, rho, DEM_SOLVE_CHOLMOD);
    double err = 0.0;
    long n = lround(T / h);
    for (long k = 0; k < n; k++) {
        istep(I, s, h, k, NULL);
        err = fmax(err, fabs((s->x[1] - 2.0) - damped_u(beta, u0, (double)(k + 1) * h)));
    }
    dem_implicit_free(I);
    dem_free(s);
    return err / u0;
}

START_TEST(implicit_damped_bond_order)
{
    /* Generalized-alpha is second order for any rho_inf (Chung & Hulbert
     * 1993, eq. 23): halving h divides the error by 4. 20 time units of a
     * beta = 0.1 oscillator at omega h = 0.1 and 0.05; the ratio of the two
     * errors is 4 up to the next term, O(h) relative: within 3.6..4.4. */
    for (int r = 0; r < 3; r++) {
        double rho = (double[]){1.0, 0.8, 0.5}[r];
        double e1 = oscillator_error(0.1, rho, 0.1, 20.0), e2 = oscillator_error(0.1, rho, 0.05, 20.0);
        if (getenv("DEM_REPORT"))
            printf("implicit damped bond rho %.1f: max error / u0 %.4g (h 0.1), %.4g (h 0.05), ratio %.4f\n", rho, e1,
                   e2, e1 / e2);
        ck_assert_msg(e1 / e2 > 3.6 && e1 / e2 < 4.4, "rho %g: error ratio %g (errors %g, %g)", rho, e1 / e2, e1, e2);
        /* the size: phase error ~ (omega h)^2/12 per radian over 20 rad */
        ck_assert_msg(e2 < 20.0 * 0.05 * 0.05 / 12.0 * 2.0, "rho %g: error %g at h 0.05", rho, e2);
    }
}
END_TEST

/* The implicit step's background drag: the wall oscillator (m = k = 1)
 * with no dashpot and a drag c = 0.2 is the damped oscillator of ratio
 * c / 2 = 0.1, to second order; and the Newton iteration, whose matrix
 * has the drag's (1-af) gamma/(beta h) c M, converges in 1-2 corrections
 * per step on this linear problem. */
static double drag_oscillator_error(double h, double T, long *corr)
{
    const double u0 = 1e-3;
    dem_system *s = wall_oscillator(0.0, u0);
    dem_implicit_opts o = dem_implicit_defaults();
    o.tol_um = 1e-13;
    o.lever_um = 1.0;
    o.drag_per_ms = 0.2;
    dem_implicit *I = NULL;
    char why[256];
    ck_assert_msg(dem_implicit_create(s, &o, &I, why, sizeof why) == CARDEM_OK, "%s", why);
    double err = 0.0;
    long n = lround(T / h);
    for (long k = 0; k < n; k++) {
        istep(I, s, h, k, NULL);
        err = fmax(err, fabs((s->x[1] - 2.0) - damped_u(0.1, u0, (double)(k + 1) * h)));
    }
    *corr = dem_implicit_get_stats(I)->newton_total;
    dem_implicit_free(I);
    dem_free(s);
    return err / u0;
}

START_TEST(implicit_drag)
{
    long c1, c2;
    double e1 = drag_oscillator_error(0.1, 20.0, &c1), e2 = drag_oscillator_error(0.05, 20.0, &c2);
    if (getenv("DEM_REPORT"))
        printf("implicit drag c 0.2: max error / u0 %.4g (h 0.1), %.4g (h 0.05), ratio %.4f; corrections per step "
               "%.2f, %.2f\n",
               e1, e2, e1 / e2, (double)c1 / 200.0, (double)c2 / 400.0);
    ck_assert_msg(e1 / e2 > 3.6 && e1 / e2 < 4.4, "error ratio %g (errors %g, %g)", e1 / e2, e1, e2);
    ck_assert_msg(e2 < 20.0 * 0.05 * 0.05 / 12.0 * 2.0, "error %g at h 0.05", e2);
    ck_assert_msg((double)c2 / 400.0 < 3.0, "%.2f corrections per step on a linear problem", (double)c2 / 400.0);
}
END_TEST

START_TEST(implicit_undamped_period_energy)
{
    /* rho_inf 1 is the trapezoidal rule (Newmark average acceleration):
     * for a linear oscillator it keeps the energy exactly and its period
     * is 2 pi / omega~ with tan(omega~ h / 2) = omega h / 2. At omega h =
     * 0.5 that is 2.1 % longer than 2 pi. */
    const double h = 0.5, u0 = 1e-3;
    dem_system *s = wall_oscillator(0.0, u0);
    dem_implicit *I = implicit(s, 1.0, DEM_SOLVE_CHOLMOD);
    crossings c = {0};
    double E0 = 0.5 * u0 * u0, Emax = 0.0;
    for (long k = 0; k < 2600; k++) { /* 200 periods */
        istep(I, s, h, k, NULL);
        double u = s->x[1] - 2.0, E = 0.5 * u * u + 0.5 * s->vx[1] * s->vx[1];
        Emax = fmax(Emax, fabs(E / E0 - 1.0));
        cross_feed(&c, s->time, u);
    }
    double T = cross_period(&c), Tt = 2.0 * M_PI / ((2.0 / h) * atan(0.5 * h));
    report("implicit period (omega h 0.5) vs trapezoid", T, Tt);
    /* linear interpolation of crossings sampled every 0.5 rad: within
     * 0.5^3/24 rad, over 199 periods 4e-6 relative */
    ck_assert_msg(fabs(T / Tt - 1.0) < 1e-5, "period %.9f, trapezoid %.9f", T, Tt);
    ck_assert_msg(fabs(T / (2.0 * M_PI) - 1.0) > 0.02, "period %.9f", T);
    /* energy: round-off only (2600 steps) */
    ck_assert_msg(Emax < 1e-10, "energy swing %g", Emax);
    dem_implicit_free(I);
    dem_free(s);
}
END_TEST

START_TEST(implicit_shear_free_and_locked)
{
    /* Case 2 with the implicit step at h = 0.5: the shear modes (free
     * omega^2 = 6 ks/m = 1, locked 2 ks/m = 1/3) against the trapezoid's
     * period 2 pi / ((2/h) atan(omega h/2)); the normal mode (kn = 10,
     * omega 4.47) is past the explicit limit 2/omega = 0.45 at this step. */
    const double ks = 1.0 / 6.0, h = 0.5;
    double wf = sqrt(6.0 * ks), wl = sqrt(2.0 * ks);
    double Tf = shear_period_by(0, ks, h, 200 * 2 * M_PI, 1), Tl = shear_period_by(1, ks, h, 150 * 2 * M_PI * sqrt(3.0), 1);
    double Tft = 2.0 * M_PI / ((2.0 / h) * atan(0.5 * wf * h)), Tlt = 2.0 * M_PI / ((2.0 / h) * atan(0.5 * wl * h));
    report("implicit shear free period (h 0.5) vs trapezoid", Tf, Tft);
    report("implicit shear locked period (h 0.5) vs trapezoid", Tl, Tlt);
    /* crossings sampled every omega h <= 0.5 rad: within 0.5^3/24 rad, over
     * >= 150 periods 6e-6 relative */
    ck_assert_msg(fabs(Tf / Tft - 1.0) < 2e-5, "free: %.9f vs %.9f", Tf, Tft);
    ck_assert_msg(fabs(Tl / Tlt - 1.0) < 2e-5, "locked: %.9f vs %.9f", Tl, Tlt);
}
END_TEST

START_TEST(implicit_chain_lowest_mode)
{
    /* The lowest mode of a fixed-fixed chain of 20 discs (k = m = 1,
     * omega_1 = 2 sin(pi / 42) = 0.1495) at h = 5, far above the explicit
     * limit sqrt(m/k) = 1 of the chain's fastest mode: the period follows
     * the trapezoid's tan(omega~ h/2) = omega h/2 (1.6 % longer). */
    const int N = 20;
    const double h = 5.0;
    dem_system *s = chain(N + 2, 1.0, 0.0);
    dem_fix(s, 0, DEM_FIX_ALL);
    dem_fix(s, (size_t)N + 1, DEM_FIX_ALL);
    for (int n = 1; n <= N; n++) {
        dem_fix(s, (size_t)n, DEM_FIX_Y | DEM_FIX_ROT);
        s->x[n] += 1e-6 * sin(n * M_PI / (N + 1));
        s->px[n] = s->x[n];
    }
    ck_assert_int_eq(dem_finalize(s), 0);
    ck_assert(dem_critical_step(s).dt < 0.3 * h);
    dem_implicit *I = implicit(s, 1.0, DEM_SOLVE_CHOLMOD);
    double w = 2.0 * sin(0.5 * M_PI / (N + 1)), Tt = 2.0 * M_PI / ((2.0 / h) * atan(0.5 * w * h));
    crossings c = {0};
    long steps = (long)(100.0 * Tt / h);
    for (long k = 0; k < steps; k++) {
        istep(I, s, h, k, NULL);
        cross_feed(&c, s->time, s->x[1] - 2.0);
    }
    double T = cross_period(&c);
    report("implicit chain mode 1 period (h 5) vs trapezoid", T, Tt);
    /* sampled every omega h = 0.75 rad: crossing error 0.75^3/24 rad over
     * 99 periods, 3e-5 relative */
    ck_assert_msg(fabs(T / Tt - 1.0) < 1e-4, "period %.9f, trapezoid %.9f", T, Tt);
    dem_implicit_free(I);
    dem_free(s);
}
END_TEST

static double total_energy(const dem_system *s)
{
    return dem_kinetic_energy(s) + dem_potential_energy(s);
}

/* Energy of the undamped tissue network run implicitly at 5 times the
 * explicit critical step from random velocities of amplitude amp:
 * largest swing of E / E0 - 1 and the mean of the last tenth minus that
 * of the first. */
static void network_energy(const cardem_tissue *v, double rho, double amp, double *swing, double *drift)
{
    dem_bond_props p = {.kn = 100.0, .ks = 50.0};
    dem_system *s = NULL;
    ck_assert_int_eq(dem_from_tissue(v, 1.06e-3 * 16.0, &p, DEM_REST_AT_SETUP, &s), CARDEM_OK);
    random_velocities(s, amp, 11);
    ck_assert_int_eq(dem_finalize(s), 0);
    double h = 5.0 * dem_critical_step(s).dt, E0 = total_energy(s), first = 0.0, last = 0.0;
    dem_implicit *I = implicit(s, rho, DEM_SOLVE_CHOLMOD);
    const long n = 2000;
    *swing = 0.0;
    for (long k = 0; k < n; k++) {
        istep(I, s, h, k, NULL);
        double E = total_energy(s) / E0 - 1.0;
        *swing = fmax(*swing, fabs(E));
        if (k < n / 10)
            first += E / (double)(n / 10);
        if (k >= n - n / 10)
            last += E / (double)(n / 10);
    }
    *drift = last - first;
    if (getenv("DEM_REPORT"))
        printf("implicit network rho %.1f, amplitude %g: energy swing %.3g, drift %.3g\n", rho, amp, *swing, *drift);
    dem_implicit_free(I);
    dem_free(s);
}

START_TEST(implicit_network_energy)
{
    /* A network of clumps with shear springs and rotation, undamped, at 5
     * times the explicit critical step. rho_inf 1 (the trapezoidal rule)
     * keeps the energy of a linear system exactly; here the network is
     * non-linear through its contacts' rotation, and the energy stays
     * within 1e-4 at two amplitudes. rho_inf 0.5 removes the energy of the
     * modes the step does not resolve. */
    cdm_tissue *t = small_tissue(6, 5);
    const cardem_tissue *v = cdm_tissue_view(t);
    double sw1, dr1, sw2, dr2, sw3, dr3;
    network_energy(v, 1.0, 1e-4, &sw1, &dr1);
    network_energy(v, 1.0, 1e-3, &sw2, &dr2);
    /* With the shear increment at the step's middle (dem_pass_opts.px0):
     * measured swing 8.1e-6 / 7.7e-5, drift -6.4e-6 / -5.9e-5 at amplitude
     * 1e-4 / 1e-3. With the end-of-step tangent and levers the drift at 1e-3
     * was +5.0e-4 (second order in the amplitude, from that first-order
     * shear law): the bound below fails it. */
    ck_assert_msg(sw1 < 3e-5 && fabs(dr1) < 2e-5, "energy swing %g, drift %g", sw1, dr1);
    ck_assert_msg(sw2 < 3e-4 && fabs(dr2) < 1.5e-4, "amplitude 1e-3: energy swing %g, drift %g", sw2, dr2);
    network_energy(v, 0.5, 1e-4, &sw3, &dr3);
    /* measured: 98 % of the energy gone (swing 0.983) */
    ck_assert_msg(sw3 > 0.5 && dr3 < 0.0, "rho 0.5 kept the energy: swing %g, drift %g", sw3, dr3);
    cdm_tissue_free(t);
}
END_TEST

static dem_system *run_implicit_tissue(const cardem_tissue *v, dem_solver solver, const dem_par *par, int steps)
{
    dem_system *s = tissue_system(v, DEM_REST_AT_SETUP);
    random_velocities(s, 1e-2, 11);
    ck_assert_int_eq(dem_finalize(s), 0);
    double h = 20.0 * dem_critical_step(s).dt;
    dem_implicit_opts o = dem_implicit_defaults();
    o.solver = solver;
    o.refactor_every = 7;
    o.rho_inf = 0.8;
    dem_implicit *I = NULL;
    char why[256];
    ck_assert_msg(dem_implicit_create(s, &o, &I, why, sizeof why) == 0, "%s", why);
    for (int n = 0; n < steps; n++)
        istep(I, s, h, n, par);
    dem_implicit_free(I);
    return s;
}

START_TEST(implicit_split_independent)
{
    /* Each solver gives the same bits serially, in reversed chunks of 1,
     * 7 and 13, and on 2 OpenMP threads, and with the scalar bond pass;
     * and they agree with each other within their tolerances. */
    cdm_tissue *t = small_tissue(6, 5);
    const cardem_tissue *v = cdm_tissue_view(t);
    dem_system *ref[3];
    for (int sv = 0; sv < 3; sv++) {
        dem_solver solver = (dem_solver[]){DEM_SOLVE_CHOLMOD, DEM_SOLVE_PCG, DEM_SOLVE_CHOLMOD_DOUBLE}[sv];
        ref[sv] = run_implicit_tissue(v, solver, NULL, 40);
        size_t chunks[] = {1, 7, 13};
        for (int c = 0; c < 4; c++) {
            dem_par par = {.fn = c < 3 ? reverse_chunks : omp_for, .ctx = c < 3 ? &chunks[c] : NULL};
            dem_system *s = run_implicit_tissue(v, solver, &par, 40);
            ck_assert(memcmp(s->x, ref[sv]->x, s->n_bodies * sizeof(double)) == 0);
            ck_assert(memcmp(s->vy, ref[sv]->vy, s->n_bodies * sizeof(double)) == 0);
            ck_assert(memcmp(s->omega, ref[sv]->omega, s->n_bodies * sizeof(double)) == 0);
            ck_assert(memcmp(s->us, ref[sv]->us, s->n_bonds * sizeof(double)) == 0);
            dem_free(s);
        }
    }
    /* the scalar bond pass (the midpoint shear law) against the vector one */
    g_no_simd = 1;
    dem_system *sc = run_implicit_tissue(v, DEM_SOLVE_CHOLMOD, NULL, 40);
    g_no_simd = 0;
    ck_assert_msg(same_state(sc, ref[0]), "implicit: vector and scalar bond pass differ");
    dem_free(sc);
    /* Newton to 1e-6 um: positions agree to well below 1e-5 um */
    for (int sv = 1; sv < 3; sv++) {
        double d = 0.0;
        for (size_t b = 0; b < ref[0]->n_bodies; b++)
            d = fmax(d, fmax(fabs(ref[0]->x[b] - ref[sv]->x[b]), fabs(ref[0]->y[b] - ref[sv]->y[b])));
        report(sv == 1 ? "implicit cholmod (single) vs pcg, largest position difference (um)"
                       : "implicit cholmod (single) vs cholmod (double), largest position difference (um)",
               d, 0.0);
        ck_assert_msg(d < 1e-5, "solver %d differs from cholmod by %g um", sv, d);
    }
    for (int sv = 0; sv < 3; sv++)
        dem_free(ref[sv]);
    cdm_tissue_free(t);
}
END_TEST

START_TEST(implicit_newton_failure)
{
    /* One correction allowed, an unreachable tolerance: the step fails
     * with a reason naming the step, and the system stays at its start. */
    cdm_tissue *t = small_tissue(4, 3);
    const cardem_tissue *v = cdm_tissue_view(t);
    dem_system *s = tissue_system(v, DEM_REST_AT_SETUP);
    random_velocities(s, 1e-1, 3);
    ck_assert_int_eq(dem_finalize(s), 0);
    dem_implicit_opts o = dem_implicit_defaults();
    o.max_iter = 1;
    o.tol_um = 1e-14;
    dem_implicit *I = NULL;
    char why[256];
    ck_assert_int_eq(dem_implicit_create(s, &o, &I, why, sizeof why), 0);
    double x0 = s->x[5], vy0 = s->vy[5], p0 = s->px[40];
    long rc = dem_implicit_step(I, s, 50.0 * dem_critical_step(s).dt, 3, NULL);
    ck_assert_int_eq(rc, CARDEM_ENUMERIC); /* statuses are negative */
    ck_assert_msg(strstr(dem_implicit_why(I), "step 3: Newton did not converge in 1 corrections"), "%s",
                  dem_implicit_why(I));
    ck_assert(s->x[5] == x0 && s->vy[5] == vy0 && s->px[40] == p0);
    dem_implicit_free(I);
    /* bad options are refused with the values */
    o = dem_implicit_defaults();
    o.rho_inf = 1.5;
    ck_assert_int_eq(dem_implicit_create(s, &o, &I, why, sizeof why), CARDEM_EINVAL);
    ck_assert_ptr_null(I);
    ck_assert_msg(strstr(why, "rho_inf 1.5"), "%s", why);
    dem_free(s);
    cdm_tissue_free(t);
}
END_TEST

START_TEST(implicit_bond_breaks)
{
    /* A bond pulled at a prescribed speed (disc 1's x fixed, velocity
     * 0.01) breaks on the first step whose converged stretch passes the
     * tensile strength kn 0.05 (stretch 0.05: step 5.0 -> the 6th at
     * h = 1, since 0.05 is reached exactly at step 5 and not passed). */
    dem_bond_props p = props(1.0, 0.0, 0.0, 0.0);
    p.tensile_strength = 0.05 + 1e-9;
    dem_system *s = two_discs(p);
    dem_fix(s, 0, DEM_FIX_ALL);
    dem_fix(s, 1, DEM_FIX_ALL);
    s->vx[1] = 0.01;
    s->records = 1; /* bfx read below */
    ck_assert_int_eq(dem_finalize(s), 0);
    dem_implicit *I = implicit(s, 1.0, DEM_SOLVE_CHOLMOD);
    long broke_at = -1;
    for (long k = 0; k < 10; k++) {
        dem_implicit_step(I, s, 1.0, k, NULL);
        if (s->bstate[0] == DEM_BOND_BROKEN && broke_at < 0)
            broke_at = k;
    }
    ck_assert_int_eq(broke_at, 5);
    ck_assert_uint_eq(s->n_broken, 1);
    ck_assert(s->fx[1] == 0.0 && s->bfx[0] == 0.0);
    dem_implicit_free(I);
    dem_free(s);
}
END_TEST

START_TEST(fsolve_against_cholmod)
{
    /* The single-precision two-group solve against CHOLMOD's own on a
     * 5-point Laplacian of 120 x 80 nodes plus a diagonal (condition number
     * ~ 4e3): relative error within float rounding times the condition
     * (6e-8 x 4e3 = 2.4e-4; measured ~1e-6), most of the factor in the
     * parallel groups, and the same bits serially and on 2 threads. */
    const int nx = 120, ny = 80;
    size_t n = (size_t)nx * ny;
    cholmod_common cc;
    cholmod_start(&cc);
    cc.supernodal = CHOLMOD_SUPERNODAL;
    cholmod_triplet *T = cholmod_allocate_triplet(n, n, 3 * n, -1, CHOLMOD_REAL, &cc);
    int *Ti = T->i, *Tj = T->j;
    double *Tx = T->x;
    size_t k = 0;
    for (int j = 0; j < ny; j++)
        for (int i = 0; i < nx; i++) {
            int c = j * nx + i;
            Ti[k] = c, Tj[k] = c, Tx[k++] = 4.0 + 1e-3;
            if (i + 1 < nx)
                Ti[k] = c + 1, Tj[k] = c, Tx[k++] = -1.0;
            if (j + 1 < ny)
                Ti[k] = c + nx, Tj[k] = c, Tx[k++] = -1.0;
        }
    T->nnz = k;
    cholmod_sparse *A = cholmod_triplet_to_sparse(T, k, &cc);
    cholmod_factor *L = cholmod_analyze(A, &cc);
    ck_assert(cholmod_factorize(A, L, &cc));
    cholmod_dense *B = cholmod_zeros(n, 1, CHOLMOD_REAL, &cc);
    double *b = B->x;
    uint64_t st = 99;
    for (size_t e = 0; e < n; e++)
        b[e] = urand(&st) - 0.5;
    cholmod_dense *X = cholmod_solve(CHOLMOD_A, L, B, &cc);
    const double *xd = X->x;
    dem_fsolve *F = NULL;
    ck_assert_int_eq(dem_fsolve_update(&F, L, NULL), CARDEM_OK);
    double *x1 = malloc(n * sizeof *x1), *x2 = malloc(n * sizeof *x2);
    dem_fsolve_solve(F, b, x1, NULL);
    dem_par par = {.fn = omp_for};
    dem_fsolve_solve(F, b, x2, &par);
    ck_assert(memcmp(x1, x2, n * sizeof *x1) == 0);
    double num = 0.0, den = 0.0;
    for (size_t e = 0; e < n; e++) {
        num = fmax(num, fabs(x1[e] - xd[e]));
        den = fmax(den, fabs(xd[e]));
    }
    report("fsolve: largest error / largest |x| against CHOLMOD (double)", num / den, 0.0);
    report("fsolve: fraction of the factor in the parallel groups", dem_fsolve_parallel_fraction(F), 1.0);
    ck_assert_msg(num / den < 2.4e-4, "relative error %g", num / den);
    ck_assert_msg(num / den > 1e-12, "no single-precision rounding at all (%g): not the float factor?", num / den);
    ck_assert_msg(dem_fsolve_parallel_fraction(F) > 0.8, "parallel fraction %g", dem_fsolve_parallel_fraction(F));
    /* the other kernels (scalar when the default is AVX-512): the same
     * answer to rounding, the same bits on 1 and 2 threads */
    int simd = dem_fsolve_use_simd(F, 1);
    dem_fsolve_use_simd(F, !simd);
    dem_fsolve_solve(F, b, x2, NULL);
    double dk = 0.0;
    for (size_t e = 0; e < n; e++)
        dk = fmax(dk, fabs(x2[e] - x1[e]));
    report("fsolve: AVX-512 against scalar kernels, largest difference / largest |x|", dk / den, 0.0);
    ck_assert_msg(dk / den < 1e-10, "kernels differ by %g", dk / den);
    dem_fsolve_solve(F, b, x1, &par);
    ck_assert(memcmp(x1, x2, n * sizeof *x1) == 0);
    free(x1);
    free(x2);
    dem_fsolve_free(F);
    cholmod_free_dense(&X, &cc);
    cholmod_free_dense(&B, &cc);
    cholmod_free_factor(&L, &cc);
    cholmod_free_sparse(&A, &cc);
    cholmod_free_triplet(&T, &cc);
    cholmod_finish(&cc);
}
END_TEST

int main(void)
{
    Suite *su = suite_create("dem_kernel");
    TCase *tc = tcase_create("dem");
    tcase_set_timeout(tc, 120);
    tcase_add_test(tc, case1_two_body_period);
    tcase_add_test(tc, case1_damped_envelope_restitution);
    tcase_add_test(tc, case2_shear_free_and_locked);
    tcase_add_test(tc, case3_critical_step);
    tcase_add_test(tc, damping_critical_step);
    tcase_add_test(tc, damping_decay);
    tcase_add_test(tc, case4_energy_two_body);
    tcase_add_test(tc, case4_energy_network);
    tcase_add_test(tc, case5_chain_dispersion);
    tcase_add_test(tc, case5_lattice_moduli);
    tcase_add_test(tc, case6_clump_mass_union);
    tcase_add_test(tc, radius_for_constant_area);
    tcase_add_test(tc, bond_breaks_at_strength);
    tcase_add_test(tc, momentum_conserved);
    tcase_add_test(tc, split_independent);
    tcase_add_test(tc, simd_same_bits);
    tcase_add_test(tc, unsorted_bonds);
    tcase_add_test(tc, from_tissue);
    tcase_add_test(tc, bad_input);
    tcase_add_test(tc, implicit_damped_bond_order);
    tcase_add_test(tc, implicit_drag);
    tcase_add_test(tc, implicit_undamped_period_energy);
    tcase_add_test(tc, implicit_shear_free_and_locked);
    tcase_add_test(tc, implicit_chain_lowest_mode);
    tcase_add_test(tc, implicit_network_energy);
    tcase_add_test(tc, implicit_split_independent);
    tcase_add_test(tc, implicit_newton_failure);
    tcase_add_test(tc, implicit_bond_breaks);
    tcase_add_test(tc, fsolve_against_cholmod);
    tcase_add_test(tc, run_tasks_spread);
    tcase_add_test(tc, place_grouped_same_bits);
    suite_add_tcase(su, tc);
    SRunner *sr = srunner_create(su);
    srunner_run_all(sr, CK_NORMAL);
    int failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed ? EXIT_FAILURE : EXIT_SUCCESS;
}
