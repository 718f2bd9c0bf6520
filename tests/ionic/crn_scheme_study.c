/*
 * crn_scheme_study — error and cost of the CRN-family time-stepping
 * schemes against the GSL reference (docs/performance.md, "Schemes and
 * speed against error"). A tool, not a test:
 * studies/scheme_study.py runs it and writes the table and figure of
 * docs/performance.md; tests/ionic/test_crn_schemes.c asserts the default.
 *
 *   crn_scheme_study --model crn|colman|colman_af3 [--beats N] [--tol EPS]
 *                    [--schemes rush_larsen,euler,rl2,rl2+table,rl2+table+simd,rl2+table+simd8]
 *                    [--dts 0.001,...]
 *
 * Protocol (crn_reference.h): from the module's initial state, N beats
 * (default 10) at 1 Hz, 2 nA for 2 ms; biomarkers of the last beat. Every
 * (scheme, dt) runs the kernel directly, also beyond the modules' dt
 * limits (the line says limit_ok=0 there), so the table can show what
 * the refusal prevents. "S+table": scheme S with the gate rate table
 * (modules' `rates: table`); "rl2+table+simd": that on four cells per AVX2
 * vector (crn1998_step4_rl2_table, the modules' `simd: avx2`), and
 * "rl2+table+simd8" on eight per AVX-512 vector (crn1998_step8_rl2_table,
 * `simd: avx512`; the cell in every lane, so ns_per_step is
 * cpu_s / (lanes x steps), per cell). Output: one `ref ...` line, then one `run ...`
 * line per scheme and dt (key=value; cpu_s is the thread CPU time of the
 * stepping, ns_per_step = cpu_s / steps).
 */
#define _POSIX_C_SOURCE 200809L /* clock_gettime */

#include "colman_config.h"
#include "crn1998_model.h"
#include "crn1998_simd.h"
#include "crn_reference.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static const char *const scheme_names[] = {"rush_larsen", "euler", "rl2"};

/* "rl2", "rl2+table" (the rate table, crn1998_rate_table_build),
 * "rl2+table+simd" (crn1998_step4_rl2_table; *simd = 4 lanes) or
 * "rl2+table+simd8" (crn1998_step8_rl2_table; 8). */
static int scheme_index(const char *name, int *table, int *simd)
{
    const char *plus = strchr(name, '+');
    const size_t len = plus ? (size_t)(plus - name) : strlen(name);
    *simd = !plus                           ? 0
            : !strcmp(plus, "+table+simd")  ? CRN1998_LANES_AVX2
            : !strcmp(plus, "+table+simd8") ? CRN1998_LANES_AVX512
                                            : 0;
    *table = plus && (*simd || !strcmp(plus, "+table"));
    if (plus && !*table) return -1;
    for (int i = 0; i < 3; ++i)
        if (strlen(scheme_names[i]) == len && !strncmp(scheme_names[i], name, len)) return i;
    return -1;
}

static void print_b(const crn_biomarkers *b)
{
    printf(" V_rest=%.9g V_max=%.9g dVdt_max=%.9g APD50=%.9g APD90=%.9g Cai_peak=%.9g",
           b->V_rest, b->V_max, b->dVdt_max, b->APD50, b->APD90, b->Cai_peak);
}

static double wall_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

int main(int argc, char **argv)
{
    const char *model = "crn", *schemes = "rush_larsen,euler,rl2";
    const char *dts = "0.001,0.002,0.005,0.01,0.02,0.05";
    crn_protocol pr = CRN_PROTOCOL_1HZ;
    double tol = 1e-10;
    for (int i = 1; i + 1 < argc; i += 2) {
        if (!strcmp(argv[i], "--model")) model = argv[i + 1];
        else if (!strcmp(argv[i], "--schemes")) schemes = argv[i + 1];
        else if (!strcmp(argv[i], "--dts")) dts = argv[i + 1];
        else if (!strcmp(argv[i], "--beats")) pr.beats = atoi(argv[i + 1]);
        else if (!strcmp(argv[i], "--tol")) tol = atof(argv[i + 1]);
        else { fprintf(stderr, "crn_scheme_study: unknown option %s\n", argv[i]); return 2; }
    }
    if (argc % 2 == 0 || pr.beats < 1) {
        fprintf(stderr, "usage: crn_scheme_study --model crn|colman|colman_af3 [--beats N] "
                        "[--tol EPS] [--schemes a,b] [--dts x,y]\n");
        return 2;
    }
    crn1998_params p;
    double y0[CRN1998_N_STATES];
    if (!strcmp(model, "crn")) {
        crn1998_default_params(&p);
        crn1998_initial_state(y0);
    } else if (!strcmp(model, "colman") || !strcmp(model, "colman_af3")) {
        if (model[6]) af3_params(&p); else colman_params(&p);
        colman_initial_state(&p, y0);
    } else {
        fprintf(stderr, "crn_scheme_study: unknown model %s\n", model);
        return 2;
    }
    const double v_bound = crn1998_dt_max_ms(&p);
    const double tau_min = crn1998_gate_tau_min_ms(&p, y0, CRN1998_TAU_SCAN_LO_MV,
                                                   CRN1998_TAU_SCAN_HI_MV, NULL, NULL);
    printf("limits model=%s v_bound_ms=%.6g tau_min_ms=%.6g\n", model, v_bound, tau_min);

    crn_samples s = {0};
    double *vmax = malloc((size_t)pr.beats * sizeof *vmax);
    if (!vmax) return 1;
    double w0 = wall_s();
    if (crn_run_reference(&p, y0, &pr, tol, &s, vmax) != 0) {
        fprintf(stderr, "crn_scheme_study: GSL reference failed\n");
        return 1;
    }
    crn_biomarkers b = crn_beat_biomarkers(&s);
    printf("ref model=%s tol=%g beats=%d wall_s=%.3f", model, tol, pr.beats, wall_s() - w0);
    print_b(&b);
    printf("\n");
    fflush(stdout);

    char list[256];
    snprintf(list, sizeof list, "%s", schemes);
    for (char *sn = strtok(list, ","); sn; sn = strtok(NULL, ",")) {
        int table = 0, simd = 0;
        const int sc = scheme_index(sn, &table, &simd);
        if (sc < 0) { fprintf(stderr, "crn_scheme_study: unknown scheme %s\n", sn); return 2; }
        p.scheme = sc;
        p.rate_table = table;
        const double bound = sc == CRN1998_SCHEME_EULER && tau_min < v_bound ? tau_min : v_bound;
        for (const char *d = dts; *d;) {
            char *end;
            const double dt = strtod(d, &end);
            if (end == d) { fprintf(stderr, "crn_scheme_study: bad --dts\n"); return 2; }
            d = *end ? end + 1 : end;
            double cpu = 0.0;
            w0 = wall_s();
            const int rc = simd ? crn_run_stepper_simd(&p, y0, dt, &pr, &s, vmax, &cpu, simd)
                                : crn_run_stepper(&p, y0, dt, &pr, &s, vmax, &cpu);
            const double w = wall_s() - w0;
            const long steps = lround(pr.beats * pr.bcl_ms / dt) * (simd ? simd : 1);
            int fired = rc == 0;
            for (int k = 0; k < pr.beats && fired; ++k) fired = vmax[k] > 0.0;
            printf("run model=%s scheme=%s dt=%g limit_ok=%d finite=%d fired=%d steps=%ld "
                   "cpu_s=%.4f wall_s=%.4f ns_per_step=%.2f",
                   model, sn, dt, dt <= bound, rc == 0, fired, steps, cpu, w,
                   1e9 * cpu / (double)steps);
            if (rc == 0) {
                b = crn_beat_biomarkers(&s);
                print_b(&b);
            }
            printf("\n");
            fflush(stdout);
        }
    }
    crn_samples_free(&s);
    free(vmax);
    return 0;
}
