/*
 * rice2008_dt_study.c — not a test: error of the rice2008 step against the
 * GSL reference for the twitch protocols of docs/models/rice2008.md, at a
 * list of dt, and the first dt at which the step blows up.
 *
 *   rice2008-dt-study [--params FILE]... [--set name=value]...
 */
#include "rice2008_twitch.h"
#include "rice_params_file.h"

#include <math.h>
#include <stdio.h>

int main(int argc, char **argv)
{
    rice2008_params p;
    rice2008_default_params(&p);
    for (int a = 1; a + 1 < argc; a += 2) {
        if (rice_params_option(&p, argv[a], argv[a + 1]) != 0)
            return 2;
    }
    const double T = 600.0, sample = 1.0;
    rice_twitch ref;
    if (rice_twitch_run(&p, 0.0, T, sample, &ref)) {
        fprintf(stderr, "reference failed\n");
        return 1;
    }
    double Fpk = 0.0, SLmin = INFINITY;
    size_t ipk = 0;
    for (size_t i = 0; i < ref.n; ++i) {
        if (ref.F[i] > Fpk) { Fpk = ref.F[i]; ipk = i; }
        SLmin = fmin(SLmin, ref.SL[i]);
    }
    printf("reference: F_peak %.6f at %.1f ms, SL_min %.6f um\n", Fpk, (double)ipk * sample, SLmin);
    printf("dt_ms   F_peak_err_%%  max|dF|/F_peak_%%  SL_min_err_um  max|dSL|_um\n");
    const double dts[] = {0.005, 0.01, 0.02, 0.04, 0.05, 0.1, 0.2, 0.5, 1.0, 2.0, 5.0, 10.0};
    for (size_t k = 0; k < sizeof dts / sizeof dts[0]; ++k) {
        rice_twitch tw;
        if (rice_twitch_run(&p, dts[k], T, sample, &tw)) {
            printf("%-6g  unstable (NaN)\n", dts[k]);
            rice_twitch_free(&tw);
            continue;
        }
        double pk = 0.0, slm = INFINITY, eF = 0.0, eSL = 0.0;
        for (size_t i = 0; i < tw.n; ++i) {
            pk = fmax(pk, tw.F[i]);
            slm = fmin(slm, tw.SL[i]);
            eF = fmax(eF, fabs(tw.F[i] - ref.F[i]));
            eSL = fmax(eSL, fabs(tw.SL[i] - ref.SL[i]));
        }
        printf("%-6g  %-12.3g  %-16.3g  %-13.3g  %.3g\n", dts[k], 100.0 * (pk - Fpk) / Fpk,
               100.0 * eF / Fpk, slm - SLmin, eSL);
        rice_twitch_free(&tw);
    }
    rice_twitch_free(&ref);
    return 0;
}
