/*
 * rice2008_twitch.h — twitch protocols of the rice2008 accuracy test: the
 * module's step at a given dt against a GSL rk8pd reference, driven by
 * Rice's analytic Ca2+ transient (Rice 2008 eqs. 54-55, Table 3).
 */
#ifndef CARDEM_TESTS_RICE2008_TWITCH_H
#define CARDEM_TESTS_RICE2008_TWITCH_H

#include "rice2008_model.h"

/** Sampled twitch: F_active and SL every sample_ms. */
typedef struct {
    double *F, *SL;
    size_t n;
    double sample_ms;
} rice_twitch;

/** Rice's Ca2+ transient at t_ms, uM (eqs. 54-55; Table 3: diastolic 0.09,
 *  amplitude 1.45 uM, tau1 20 ms, tau2 110 ms, start 5 ms). */
double rice_twitch_ca_uM(double t_ms);

/** Run duration_ms with rice2008_step at dt_ms (reference: dt_ms <= 0,
 *  GSL rk8pd, abs = rel = 1e-10). Returns 0, or -1 on NaN/solver failure. */
int rice_twitch_run(const rice2008_params *p, double dt_ms, double duration_ms,
                    double sample_ms, rice_twitch *out);

/** p = the module defaults, then myofilament/rice2008/rat.yaml, then (human
 *  nonzero) human_atrial.yaml on top, then the overrides "name=value" of
 *  the NULL-terminated sets (may be NULL). Returns 0, or -1 (message on
 *  stderr) when a file or an override is refused. */
int rice_twitch_params(rice2008_params *p, int human, const char *const *sets);

/** Free the samples. */
void rice_twitch_free(rice_twitch *t);

#endif
