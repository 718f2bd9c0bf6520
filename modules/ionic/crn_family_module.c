/*
 * crn_family_module.c — module-ABI operations shared by the CRN-family
 * ionic modules; see crn_family_module.h. The per-cell arithmetic is
 * crn1998_step_k (crn1998_model.c), or its rl2 table step on 4 or 8 cells
 * at once, crn1998_step4_rl2_table / crn1998_step8_rl2_table
 * (crn1998_simd.c, `simd: auto|avx2|avx512`), and nothing else.
 */
#include "crn_family_module.h"
#include "crn1998_simd.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

const cardem_field_decl crn_family_fields[7] = {
    {"I_stim", "pA", CARDEM_FIELD_READ,
     "stimulus current, positive depolarises (2 nA for 2 ms in the paper)"},
    {"I_gap", "pA", CARDEM_FIELD_READ_OPTIONAL,
     "gap-junction current D sum(V_j - V), positive depolarises"},
    {"I_sac", "pA", CARDEM_FIELD_READ_OPTIONAL,
     "stretch-activated membrane current, outward positive"},
    {"Vm", "mV", CARDEM_FIELD_WRITE, "membrane potential"},
    {"Cai", "mM", CARDEM_FIELD_WRITE, "myoplasmic free Ca2+"},
    {"Cm", "pF", CARDEM_FIELD_WRITE, "membrane capacitance (the Cm_pF parameter; coupling needs it)"},
    {"J_TRPN", "mM/ms", CARDEM_FIELD_READ_OPTIONAL,
     "net Ca2+ binding to the myofilament's troponin, per myoplasmic volume (parameter troponin)"},
};

/** One population of CRN-family cells, states as structure of arrays. */
typedef struct {
    const cardem_host *host;
    void *hctx;
    const char *module;         /**< module name, for messages */
    crn1998_params p;           /**< model constants from the parameters */
    crn1998_consts k;           /**< constants derived from p, once */
    double dt_max_ms;           /**< crn1998_dt_max_ms(&p) */
    size_t n;                   /**< population size */
    size_t *cells;              /**< own copy of ctx->cells */
    double *store;              /**< one block: (CRN1998_N_STATES + 1) x n */
    double *y[CRN1998_N_STATES]; /**< y[s][k]: state s of population cell k */
    double *dVdt;               /**< diagnostic dV/dt per cell, mV/ms */
    int publish_dVdt;           /**< publish dVdt as a state array */
    const double *I_stim_pA;    /**< fields, bound in init */
    const double *I_gap_pA;     /**< NULL: treated as zero */
    const double *I_sac_pA;     /**< NULL: treated as zero */
    const double *J_trpn;       /**< mM/ms; NULL unless the myofilament owns troponin */
    int troponin;               /**< crn_family_troponin as asked */
    double *Vm_mV;
    double *Cai_mM;
    double step_dt_ms;          /**< dt of the step being run */
    int lanes;                  /**< nonzero: steps that crn1998_simd_applies
                                     to run the vector step of this many
                                     cells, simd_step (the `simd` parameter
                                     allows it, the population has at least
                                     that many cells and the CPU runs it) */
    crn1998_simd_step_fn simd_step;
    int identity;               /**< cells[k] == k for every k: a whole
                                     group's fields are the vectors at k */
    crn1998_simd_consts simd_consts; /**< prepared by each step */
} crn_family_instance;

void crn_family_destroy(void *inst)
{
    crn_family_instance *in = inst;
    if (!in)
        return;
    crn1998_rate_table_free(&in->k);
    free(in->store);
    free(in->cells);
    free(in);
}

static const char *scheme_name(int scheme)
{
    static const char *const names[] = {"rush_larsen", "euler", "rl2"};
    return (scheme >= 0 && scheme < 3) ? names[scheme] : "?";
}

double crn_family_dt_max_ms(const crn_family_setup *setup, char *why, size_t n)
{
    const crn1998_params *p = &setup->p;
    double dt_max = crn1998_dt_max_ms(p);
    if (why)
        snprintf(why, n, "V: 1 / sum of maximal conductances, which the parameters set");
    if (p->scheme == CRN1998_SCHEME_EULER) {
        int gate = 0;
        double at_mV = 0.0;
        const double tau = crn1998_gate_tau_min_ms(p, setup->y0, CRN1998_TAU_SCAN_LO_MV,
                                                   CRN1998_TAU_SCAN_HI_MV, &gate, &at_mV);
        if (tau < dt_max) {
            dt_max = tau;
            if (why)
                snprintf(why, n,
                         "forward Euler on the gates: the smallest gate time constant "
                         "over %g..%g mV, tau_%s at %.2f mV; rush_larsen or rl2 have "
                         "no gate limit",
                         CRN1998_TAU_SCAN_LO_MV, CRN1998_TAU_SCAN_HI_MV,
                         crn1998_kv_state_name(p->kv_form, gate), at_mV);
        }
    }
    return dt_max;
}

int crn_family_create(const cardem_module_ctx *ctx, const crn_family_setup *setup,
                      void **out)
{
    const cardem_host *host = ctx->host;
    const char *name = setup->module;
    *out = NULL;

    char why[200];
    const double dt_max_ms = crn_family_dt_max_ms(setup, why, sizeof why);
    if (!(ctx->dt_ms > 0.0))
        return host->error(ctx->hctx, CARDEM_EINVAL, "dt_ms = %g; %s needs dt_ms > 0",
                           ctx->dt_ms, name);
    if (ctx->dt_ms > dt_max_ms)
        return host->error(
            ctx->hctx, CARDEM_EUNSTABLE,
            "dt_ms = %g exceeds the %s limit %.4g ms of scheme %s (%s); set dt "
            "(or every) so that dt_ms <= %.4g",
            ctx->dt_ms, name, dt_max_ms, scheme_name(setup->p.scheme), why, dt_max_ms);
    if (ctx->dt_ms > CRN1998_DT_ACCURATE_MS) {
        if (setup->vmax_error_mV_per_ms > 0.0 &&
            setup->p.scheme == CRN1998_SCHEME_RUSH_LARSEN)
            host->log(ctx->hctx, CARDEM_LOG_WARN,
                      "dt_ms = %g > %g: %s is stable but overestimates V_max "
                      "by about %.1f mV (%s)",
                      ctx->dt_ms, CRN1998_DT_ACCURATE_MS, name,
                      setup->vmax_error_mV_per_ms * ctx->dt_ms, setup->doc);
        else
            host->log(ctx->hctx, CARDEM_LOG_WARN,
                      "dt_ms = %g > %g: %s (scheme %s) is stable but its "
                      "upstroke (V_max, dV/dt max) loses accuracy "
                      "(docs/performance.md)",
                      ctx->dt_ms, CRN1998_DT_ACCURATE_MS, name,
                      scheme_name(setup->p.scheme));
    }
    for (size_t k = 0; k < ctx->n_cells; ++k)
        if (ctx->cells[k] >= ctx->n_cells_total)
            return host->error(ctx->hctx, CARDEM_EINVAL,
                               "population cell %zu has field index %zu >= "
                               "%zu cells; the population list is corrupt",
                               k, ctx->cells[k], ctx->n_cells_total);

    crn_family_instance *in = calloc(1, sizeof *in);
    if (!in)
        goto fail_nomem;
    in->host = host;
    in->hctx = ctx->hctx;
    in->module = name;
    in->p = setup->p;
    crn1998_consts_init(&in->k, &in->p);
    in->k.table_dt_ms = ctx->dt_ms; /* the table's Rush-Larsen decays are for this step */
    if (in->p.rate_table && crn1998_rate_table_build(&in->k, &in->p) != 0)
        goto fail_nomem;
    in->dt_max_ms = dt_max_ms;
    in->publish_dVdt = setup->publish_dVdt != 0;
    in->troponin = setup->troponin;
    in->n = ctx->n_cells;
    const size_t n_alloc = in->n ? in->n : 1;
    in->cells = malloc(n_alloc * sizeof *in->cells);
    in->store = malloc(n_alloc * (CRN1998_N_STATES + 1) * sizeof *in->store);
    if (!in->cells || !in->store)
        goto fail_nomem;
    if (in->n)
        memcpy(in->cells, ctx->cells, in->n * sizeof *in->cells);
    in->identity = 1;
    for (size_t k = 0; k < in->n && in->identity; ++k)
        in->identity = in->cells[k] == k;
    /* auto: the widest step the CPU runs; an explicit width it cannot run
     * is refused rather than replaced, so that an A/B comparison measures
     * what it names. Fewer cells than lanes would step padding for most of
     * each vector: one cell (the pacing pipelines) keeps the scalar step,
     * and its bits. */
    const int want = setup->simd == CRN_SIMD_AUTO     ? crn1998_simd_lanes()
                     : setup->simd == CRN_SIMD_AVX2   ? CRN1998_LANES_AVX2
                     : setup->simd == CRN_SIMD_AVX512 ? CRN1998_LANES_AVX512
                                                      : 0;
    if (setup->simd >= CRN_SIMD_AVX2 && !crn1998_simd_supported(want)) {
        crn_family_destroy(in);
        return host->error(ctx->hctx, CARDEM_EINVAL,
                           "simd: %s, but this CPU lacks %s (or the build has no "
                           "vector step); use simd: auto or off",
                           setup->simd == CRN_SIMD_AVX2 ? "avx2" : "avx512",
                           setup->simd == CRN_SIMD_AVX2 ? "AVX2 or FMA"
                                                        : "AVX-512F, AVX-512DQ, AVX2 or FMA");
    }
    in->lanes = want && in->n >= (size_t)want ? want : 0;
    in->simd_step = crn1998_simd_step(in->lanes);
    if (!in->simd_step)
        in->lanes = 0;
    host->log(ctx->hctx, CARDEM_LOG_DEBUG, "%s",
              !setup->simd                ? "scalar step (simd: off)"
              : !want                     ? "scalar step (the CPU lacks AVX2 or FMA)"
              : in->n < (size_t)want      ? "scalar step (fewer cells than vector lanes)"
              : !crn1998_simd_applies(&in->p, &in->k, ctx->dt_ms)
                  ? "scalar step (the vector step is rl2 with rates: table only)"
              : in->lanes == CRN1998_LANES_AVX512 ? "rl2 table step on 8 cells per AVX-512 vector"
                                                  : "rl2 table step on 4 cells per AVX2 vector");

    /* States are set here, not in init, so that a restore done between
     * create and init (initial_state, checkpoint) is not overwritten. */
    for (int s = 0; s < CRN1998_N_STATES; ++s) {
        in->y[s] = in->store + (size_t)s * n_alloc;
        for (size_t k = 0; k < in->n; ++k)
            in->y[s][k] = setup->y0[s];
    }
    in->dVdt = in->store + (size_t)CRN1998_N_STATES * n_alloc;
    for (size_t k = 0; k < in->n; ++k)
        in->dVdt[k] = 0.0;
    *out = in;
    return CARDEM_OK;

fail_nomem:
    crn_family_destroy(in);
    return host->error(ctx->hctx, CARDEM_ENOMEM, "out of memory for %zu %s cells",
                       ctx->n_cells, name);
}

/* Look the fields up once; the core keeps them valid for the run. */
static int crn_family_bind(crn_family_instance *in)
{
    if (in->Vm_mV)
        return CARDEM_OK;
    in->I_stim_pA = in->host->field_in(in->hctx, "I_stim");
    in->I_gap_pA = in->host->field_in(in->hctx, "I_gap");
    in->I_sac_pA = in->host->field_in(in->hctx, "I_sac");
    const long trpn_writers = in->host->field_writers(in->hctx, "J_TRPN");
    if (trpn_writers < 0)
        return (int)trpn_writers;
    const int partial = trpn_writers > 0 && (size_t)trpn_writers < in->n;
    if (in->troponin == CRN_TROPONIN_MYOFILAMENT && (size_t)trpn_writers < in->n)
        return in->host->error(in->hctx, CARDEM_ELINK,
                               "troponin: myofilament, but J_TRPN is written for %ld of its %zu "
                               "cells; add a myofilament stage (rice2008) on the same cells or "
                               "set troponin: ionic",
                               trpn_writers, in->n);
    if (in->troponin == CRN_TROPONIN_AUTO && partial)
        return in->host->error(in->hctx, CARDEM_ELINK,
                               "troponin: auto, but J_TRPN is written for %ld of its %zu cells "
                               "only; give the myofilament stage the ionic population, or set "
                               "troponin: ionic (own buffer everywhere)",
                               trpn_writers, in->n);
    if (in->troponin != CRN_TROPONIN_IONIC && trpn_writers > 0) {
        /* Two-way: the myofilament's troponin replaces the own buffer, so
         * no Ca2+ is buffered twice (docs/models/rice2008.md). */
        in->J_trpn = in->host->field_in(in->hctx, "J_TRPN");
        crn1998_troponin_off(&in->p, &in->k);
        in->host->log(in->hctx, CARDEM_LOG_DEBUG,
                      "troponin Ca2+ from the myofilament (J_TRPN); own buffer removed");
    }
    in->Vm_mV = in->host->field_out(in->hctx, "Vm");
    in->Cai_mM = in->host->field_out(in->hctx, "Cai");
    double *Cm_pF = in->host->field_out(in->hctx, "Cm");
    if (!in->I_stim_pA || !in->Vm_mV || !in->Cai_mM || !Cm_pF) {
        in->Vm_mV = NULL;
        return CARDEM_ELINK; /* the host already recorded which field */
    }
    for (size_t k = 0; k < in->n; ++k)
        Cm_pF[in->cells[k]] = in->p.Cm_pF;
    return CARDEM_OK;
}

static void crn_family_write_fields(crn_family_instance *in)
{
    for (size_t k = 0; k < in->n; ++k) {
        in->Vm_mV[in->cells[k]] = in->y[CRN1998_V][k];
        in->Cai_mM[in->cells[k]] = in->y[CRN1998_CAI][k];
    }
}

int crn_family_init(void *inst)
{
    crn_family_instance *in = inst;
    int rc = crn_family_bind(in);
    if (rc != CARDEM_OK)
        return rc;
    crn_family_write_fields(in);
    return CARDEM_OK;
}

/* Two-way troponin coupling, operator split after the membrane step: the
 * myofilament's troponin took up J_TRPN dt of Ca2+ over its last step, so
 * the myoplasm gives exactly that up (crn1998_cyto_ca_add). Myoplasmic +
 * troponin Ca2+ is then conserved to rounding (the ionic total plus
 * TropTot minus the last step's uptake, which this step pays back). A
 * uptake larger than the whole myoplasmic pool (only with a broken J) is
 * clamped to it, so Cai stays >= 0; the step's NaN check still sees V. */
static void troponin_exchange(const crn_family_instance *in, double *Cai_mM, size_t cell,
                              double dt_ms)
{
    if (crn1998_cyto_ca_add(&in->p, &in->k, Cai_mM, -dt_ms * in->J_trpn[cell]) != 0)
        *Cai_mM = 0.0;
}

#if CRN1998_SIMD
/* How far ahead (cells) the vector body prefetches each state array. */
#define CRN1998_PREFETCH_CELLS 32

/* The vector body: population cells in groups of L = in->lanes aligned to
 * the absolute index k (k / L). A whole group is stepped in
 * place; one that the split cuts, or the population's last, partial
 * group, goes through a lane buffer whose other lanes hold copies of a
 * cell of this range, and only this range's cells are written back. Lanes
 * are independent (crn1998_simd.h), so every cell gets the same bits on
 * any split. Where population cell k is field cell k (in->identity), a
 * whole group reads its currents and writes dV/dt in place too: the same
 * inputs, so the same bits, without the per-lane copies. */
static void crn_family_step_range_simd(crn_family_instance *in, size_t begin, size_t end)
{
    const double dt_ms = in->step_dt_ms;
    const double *I_stim = in->I_stim_pA, *I_gap = in->I_gap_pA, *I_sac = in->I_sac_pA;
    const size_t L = (size_t)in->lanes;
    for (size_t g = begin - begin % L; g < end; g += L) {
        const size_t lo = g < begin ? begin : g;
        const size_t hi = g + L < end ? g + L : end;
        const int whole = lo == g && hi == g + L;
        const int prefetch = g + CRN1998_PREFETCH_CELLS < in->n;
        if (whole && in->identity) {
            static const double zero[CRN1998_LANES_MAX];
            if (prefetch)
                for (int s = 0; s < CRN1998_N_STATES; ++s)
                    __builtin_prefetch(in->y[s] + g + CRN1998_PREFETCH_CELLS, 1);
            in->simd_step(&in->simd_consts, in->y, g, I_stim + g, I_gap ? I_gap + g : zero,
                          I_sac ? I_sac + g : zero, in->dVdt + g);
            const int trpn8 = in->J_trpn && L == 8; /* the same bits as troponin_exchange, 8 at once */
            if (trpn8)
                crn1998_cyto_ca_add8(&in->p, &in->k, in->y[CRN1998_CAI] + g, in->J_trpn + g, dt_ms);
            for (size_t k = g; k < hi; ++k) {
                if (in->J_trpn && !trpn8)
                    troponin_exchange(in, &in->y[CRN1998_CAI][k], k, dt_ms);
                in->Vm_mV[k] = in->y[CRN1998_V][k];
                in->Cai_mM[k] = in->y[CRN1998_CAI][k];
            }
            continue;
        }
        double buf[CRN1998_N_STATES][CRN1998_LANES_MAX], *lanes[CRN1998_N_STATES];
        double stim[CRN1998_LANES_MAX], gap[CRN1998_LANES_MAX], sac[CRN1998_LANES_MAX];
        double dVdt[CRN1998_LANES_MAX];
        size_t cell[CRN1998_LANES_MAX];
        for (size_t l = 0; l < L; ++l) {
            const size_t k = g + l >= lo && g + l < hi ? g + l : lo; /* pad with lo */
            cell[l] = in->cells[k];
            stim[l] = I_stim[cell[l]];
            gap[l] = I_gap ? I_gap[cell[l]] : 0.0;
            sac[l] = I_sac ? I_sac[cell[l]] : 0.0;
            if (!whole)
                for (int s = 0; s < CRN1998_N_STATES; ++s)
                    buf[s][l] = in->y[s][k];
        }
        for (int s = 0; s < CRN1998_N_STATES; ++s) {
            lanes[s] = whole ? in->y[s] : buf[s];
            /* 21 streams are more than the hardware prefetcher follows:
             * without this the loads of the states wait for memory
             * (measured: 3/4 of the kernel's own time at 300 x 100) */
            if (prefetch)
                __builtin_prefetch(in->y[s] + g + CRN1998_PREFETCH_CELLS, 1);
        }
        in->simd_step(&in->simd_consts, lanes, whole ? g : 0, stim, gap, sac, dVdt);
        for (size_t k = lo; k < hi; ++k) {
            const size_t l = k - g;
            if (!whole)
                for (int s = 0; s < CRN1998_N_STATES; ++s)
                    in->y[s][k] = buf[s][l];
            if (in->J_trpn)
                troponin_exchange(in, &in->y[CRN1998_CAI][k], cell[l], dt_ms);
            in->dVdt[k] = dVdt[l];
            in->Vm_mV[cell[l]] = in->y[CRN1998_V][k];
            in->Cai_mM[cell[l]] = in->y[CRN1998_CAI][k];
        }
    }
}
#endif

/* Body of the parallel loop: cells are independent, so any split of
 * [begin, end) gives the same bits. */
static void crn_family_step_range(void *arg, size_t begin, size_t end)
{
    crn_family_instance *in = arg;
    const double dt_ms = in->step_dt_ms;
#if CRN1998_SIMD
    if (in->lanes && crn1998_simd_applies(&in->p, &in->k, dt_ms)) {
        crn_family_step_range_simd(in, begin, end);
        return;
    }
#endif
    const double *I_stim = in->I_stim_pA, *I_gap = in->I_gap_pA, *I_sac = in->I_sac_pA;
    for (size_t k = begin; k < end; ++k) {
        const size_t c = in->cells[k];
        double y[CRN1998_N_STATES];
        for (int s = 0; s < CRN1998_N_STATES; ++s)
            y[s] = in->y[s][k];
        in->dVdt[k] = crn1998_step_k(&in->p, &in->k, y, dt_ms, I_stim[c],
                                     I_gap ? I_gap[c] : 0.0, I_sac ? I_sac[c] : 0.0);
        if (in->J_trpn)
            troponin_exchange(in, &y[CRN1998_CAI], c, dt_ms);
        for (int s = 0; s < CRN1998_N_STATES; ++s)
            in->y[s][k] = y[s];
        in->Vm_mV[c] = y[CRN1998_V];
        in->Cai_mM[c] = y[CRN1998_CAI];
    }
}

int crn_family_step(void *inst, double t_ms, double dt_ms)
{
    crn_family_instance *in = inst;
    if (!in->Vm_mV)
        return in->host->error(in->hctx, CARDEM_ESTATE,
                               "step before init; the core must call init");
    if (!(dt_ms > 0.0) || dt_ms > in->dt_max_ms)
        return in->host->error(in->hctx, CARDEM_EUNSTABLE,
                               "step dt_ms = %g outside (0, %.4g]; use the "
                               "dt the instance was created with",
                               dt_ms, in->dt_max_ms);
    in->step_dt_ms = dt_ms;
    if (in->lanes) {
        crn1998_simd_prepare(&in->simd_consts, &in->p, &in->k, dt_ms);
        crn1998_simd_cache_ions(&in->simd_consts, in->lanes, in->y[CRN1998_NAI][0],
                                in->y[CRN1998_KI][0]);
    }
    int rc = in->host->parallel_for(in->hctx, in->n, crn_family_step_range, in);
    if (rc != CARDEM_OK)
        return rc;
    /* One serial pass: far cheaper than the ~50 exp() per cell above, and
     * it keeps the parallel body free of shared flags. NaN fails the test. */
    const double *V = in->y[CRN1998_V];
    for (size_t k = 0; k < in->n; ++k)
        if (!(fabs(V[k]) < 500.0))
            return in->host->error(
                in->hctx, CARDEM_ENUMERIC,
                "V = %g mV in cell %zu at t = %g ms; lower dt_ms or check "
                "the parameters and the I_stim/I_gap/I_sac fields (pA)",
                V[k], in->cells[k], t_ms + dt_ms);
    return CARDEM_OK;
}

size_t crn_family_states(void *inst, cardem_state_array *out)
{
    crn_family_instance *in = inst;
    const size_t n_states = CRN1998_N_STATES + (in->publish_dVdt ? 1 : 0);
    if (!out)
        return n_states;
    for (int s = 0; s < CRN1998_N_STATES; ++s) {
        out[s].name = crn1998_kv_state_name(in->p.kv_form, s);
        out[s].unit = crn1998_state_unit(s);
        out[s].data = in->y[s];
        out[s].length = in->n;
        out[s].per_cell = 1;
    }
    if (in->publish_dVdt) {
        cardem_state_array *d = &out[CRN1998_N_STATES];
        d->name = "dVdt";
        d->unit = "mV/ms";
        d->data = in->dVdt;
        d->length = in->n;
        d->per_cell = 1;
    }
    return n_states;
}

int crn_family_state_range(void *inst, size_t a, double *min_value, double *max_value)
{
    (void)inst;
    if (a >= CRN1998_FIRST_GATE && a <= CRN1998_LAST_GATE) {
        *min_value = 0.0;
        *max_value = 1.0;
        return 1;
    }
    if (a > CRN1998_LAST_GATE && a < CRN1998_N_STATES) {
        *min_value = 0.0;
        *max_value = INFINITY;
        return 1;
    }
    return 0;
}

int crn_family_restored(void *inst)
{
    /* Binding is idempotent, so rebuilding after a restore is init again. */
    return crn_family_init(inst);
}
