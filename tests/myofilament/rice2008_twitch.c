/*
 * rice2008_twitch.c — see rice2008_twitch.h.
 */
#include "rice2008_twitch.h"
#include "rice_params_file.h"

#include <gsl/gsl_errno.h>
#include <gsl/gsl_odeiv2.h>

#include <math.h>
#include <stdlib.h>

double rice_twitch_ca_uM(double t_ms)
{
    const double dia = 0.09, amp = 1.45, tau1 = 20.0, tau2 = 110.0, start = 5.0;
    if (t_ms <= start)
        return dia;
    const double r = tau1 / tau2;
    const double beta = pow(r, -1.0 / (r - 1.0)) - pow(r, -1.0 / (1.0 - 1.0 / r)); /* eq. 54 */
    return (amp - dia) / beta * (exp(-(t_ms - start) / tau1) - exp(-(t_ms - start) / tau2)) +
           dia; /* eq. 55 */
}

typedef struct {
    const rice2008_params *p;
    int released;
} ref_arg;

static int ref_rhs(double t, const double y[], double dydt[], void *arg)
{
    const ref_arg *a = arg;
    rice2008_rhs(a->p, y, rice_twitch_ca_uM(t), a->released, dydt, NULL);
    return GSL_SUCCESS;
}

int rice_twitch_run(const rice2008_params *p, double dt_ms, double duration_ms,
                    double sample_ms, rice_twitch *out)
{
    out->n = (size_t)floor(duration_ms / sample_ms + 0.5) + 1;
    out->sample_ms = sample_ms;
    out->F = malloc(out->n * sizeof *out->F);
    out->SL = malloc(out->n * sizeof *out->SL);
    if (!out->F || !out->SL)
        return -1;
    double y[RICE2008_N_STATES];
    rice2008_initial_state(p, y);
    /* The reference runs the released cell only (isotonic at_start). */
    int released = p->v[RICE2008_P_RELEASE] == RICE2008_RELEASE_AT_START;
    out->F[0] = rice2008_active_force(p, y);
    out->SL[0] = y[RICE2008_SL];
    if (dt_ms > 0.0) {
        const long per_sample = lround(sample_ms / dt_ms);
        long step = 0;
        for (size_t i = 1; i < out->n; ++i) {
            for (long k = 0; k < per_sample; ++k, ++step)
                rice2008_step(p, y, rice_twitch_ca_uM((double)step * dt_ms), &released, dt_ms);
            out->F[i] = rice2008_active_force(p, y);
            out->SL[i] = y[RICE2008_SL];
            if (!isfinite(out->F[i]) || !isfinite(out->SL[i]))
                return -1;
        }
        return 0;
    }
    ref_arg a = {p, released};
    gsl_odeiv2_system sys = {ref_rhs, NULL, RICE2008_N_STATES, &a};
    gsl_odeiv2_driver *d =
        gsl_odeiv2_driver_alloc_y_new(&sys, gsl_odeiv2_step_rk8pd, 1e-4, 1e-10, 1e-10);
    gsl_odeiv2_driver_set_hmax(d, 0.5);
    double t = 0.0;
    int rc = 0;
    for (size_t i = 1; i < out->n && rc == 0; ++i) {
        /* Restart at the kink of the transient so no step straddles it. */
        const double t1 = (double)i * sample_ms;
        if (t < 5.0 && t1 > 5.0) {
            rc = gsl_odeiv2_driver_apply(d, &t, 5.0, y);
            gsl_odeiv2_driver_reset(d);
        }
        if (rc == 0)
            rc = gsl_odeiv2_driver_apply(d, &t, t1, y);
        out->F[i] = rice2008_active_force(p, y);
        out->SL[i] = y[RICE2008_SL];
    }
    gsl_odeiv2_driver_free(d);
    return rc == GSL_SUCCESS ? 0 : -1;
}

void rice_twitch_free(rice_twitch *t)
{
    free(t->F);
    free(t->SL);
}

int rice_twitch_params(rice2008_params *p, int human, const char *const *sets)
{
    rice2008_default_params(p);
    if (rice_params_apply_file(p, "myofilament/rice2008/rat.yaml") != 0)
        return -1;
    if (human && rice_params_apply_file(p, "myofilament/rice2008/human_atrial.yaml") != 0)
        return -1;
    for (; sets && *sets; ++sets)
        if (rice_params_apply_set(p, *sets) != 0)
            return -1;
    return 0;
}
