/*
 * rice2008.c — cardem myofilament module: Rice, Wang, Bers & de Tombe 2008
 * cardiac myofilament model (11 states) on a population of cells, driven
 * by the ionic model's Cai.
 *
 * The equations and the per-cell step live in rice2008_model.c (shared
 * with the force-pCa solver, the refitting command and the tests); this
 * file binds them to the module ABI. Documentation: docs/models/rice2008.md.
 *
 * Units at the boundary: Cai is read in mM (the cardem field) and passed
 * to the model in uM (x 1000), the unit of Rice's kon. F_active is Rice's
 * normalised force (unit "1"), as in the paper's Fig. 1.
 */
#include "rice2008_model.h"
#include "rice2008_simd.h"

#include <cardem/module.h>

#include <math.h>
#include <stdlib.h>
#include <string.h>

static const cardem_field_decl rice_fields[] = {
    {"Cai", "mM", CARDEM_FIELD_READ, "myoplasmic free Ca2+ (converted to uM inside)"},
    {"F_active", "1", CARDEM_FIELD_WRITE,
     "normalised active force (Rice 2008 eq. 35; 1 = full activation at optimal overlap)"},
    {"SL", "um", CARDEM_FIELD_WRITE, "sarcomere length"},
    {"cell_length_target", "um", CARDEM_FIELD_WRITE,
     "cell length for mechanics: cell_rest_length_um * SL / SL_cell_rest"},
    {"J_TRPN", "mM/ms", CARDEM_FIELD_WRITE,
     "net Ca2+ binding to troponin over the last step, d(TropTot)/dt (eqs. 36-37, 56); "
     "the ionic model takes it from the myoplasm (two-way coupling)"},
};

/** One population of Rice myofilaments, states as structure of arrays. */
typedef struct {
    const cardem_host *host;
    void *hctx;
    rice2008_params p;
    size_t n;
    size_t *cells;
    double *store;                /**< (RICE2008_N_STATES + 2) x n */
    double *y[RICE2008_N_STATES]; /**< y[s][k]: state s of population cell k */
    double *released;             /**< isotonic release latch per cell, 0/1 */
    double *J_trpn_state;         /**< last step's troponin uptake, mM/ms (a
                                       state: the ionic model pays it back
                                       on its next step, so a restart needs it) */
    const double *Cai_mM;
    double *F_active, *SL_um, *L_cell_um, *J_trpn;
    double step_dt_ms;
    int lanes;     /**< cells per vector step (4 or 8), 0: the scalar step */
    int nonfinite; /**< set by a step range that met a non-finite SL or
                        F_active; rice_step then finds the first such cell */
} rice_instance;

static void rice_destroy(void *inst)
{
    rice_instance *in = inst;
    if (!in)
        return;
    free(in->store);
    free(in->cells);
    free(in);
}

static int rice_create(const cardem_module_ctx *ctx, void **out)
{
    const cardem_host *host = ctx->host;
    *out = NULL;
    if (!(ctx->dt_ms > 0.0) || ctx->dt_ms > RICE2008_DT_MAX_MS)
        return host->error(ctx->hctx, CARDEM_EUNSTABLE,
                           "dt_ms = %g outside the rice2008 limit (0, %g] ms (beyond it the "
                           "force error passes 3%% of peak, 100%% near 1 ms); lower dt or "
                           "every",
                           ctx->dt_ms, RICE2008_DT_MAX_MS);
    const double *v = ctx->params;
    if (!(v[RICE2008_P_SLMIN] < v[RICE2008_P_SL0] && v[RICE2008_P_SL0] <= v[RICE2008_P_SLMAX]))
        return host->error(ctx->hctx, CARDEM_EINVAL,
                           "SL0 = %g um must lie in (SLmin, SLmax] = (%g, %g]",
                           v[RICE2008_P_SL0], v[RICE2008_P_SLMIN], v[RICE2008_P_SLMAX]);
    if (!(v[RICE2008_P_LEN_THICK] > v[RICE2008_P_LEN_HBARE]))
        return host->error(ctx->hctx, CARDEM_EINVAL,
                           "len_thick = %g um must exceed len_hbare = %g um",
                           v[RICE2008_P_LEN_THICK], v[RICE2008_P_LEN_HBARE]);
    for (size_t k = 0; k < ctx->n_cells; ++k)
        if (ctx->cells[k] >= ctx->n_cells_total)
            return host->error(ctx->hctx, CARDEM_EINVAL,
                               "population cell %zu has field index %zu >= %zu cells; "
                               "the population list is corrupt",
                               k, ctx->cells[k], ctx->n_cells_total);

    rice_instance *in = calloc(1, sizeof *in);
    if (!in)
        goto fail_nomem;
    in->host = host;
    in->hctx = ctx->hctx;
    rice2008_params_from_array(&in->p, v);
    in->n = ctx->n_cells;
    const size_t n_alloc = in->n ? in->n : 1;
    in->cells = malloc(n_alloc * sizeof *in->cells);
    in->store = malloc(n_alloc * (RICE2008_N_STATES + 2) * sizeof *in->store);
    if (!in->cells || !in->store)
        goto fail_nomem;
    if (in->n)
        memcpy(in->cells, ctx->cells, in->n * sizeof *in->cells);
    /* States are set here, not in init, so a restore between create and
     * init is not overwritten. */
    double y0[RICE2008_N_STATES];
    rice2008_initial_state(&in->p, y0);
    for (int s = 0; s < RICE2008_N_STATES; ++s) {
        in->y[s] = in->store + (size_t)s * n_alloc;
        for (size_t k = 0; k < in->n; ++k)
            in->y[s][k] = y0[s];
    }
    in->released = in->store + (size_t)RICE2008_N_STATES * n_alloc;
    const double released0 = v[RICE2008_P_RELEASE] == RICE2008_RELEASE_AT_START ? 1.0 : 0.0;
    in->J_trpn_state = in->store + (size_t)(RICE2008_N_STATES + 1) * n_alloc;
    for (size_t k = 0; k < in->n; ++k) {
        in->released[k] = released0;
        in->J_trpn_state[k] = 0.0;
    }
    /* simd (parameter): off 0, auto 1, avx2 2. Fewer cells than lanes
     * would step padding for most of each vector: one cell (the pacing
     * pipelines) keeps the scalar step and its bits. */
    const int simd = (int)v[RICE2008_P_SIMD];
    const int cpu_lanes = rice2008_simd_lanes();
    if (simd == 2 && cpu_lanes < 4) {
        rice_destroy(in);
        return host->error(ctx->hctx, CARDEM_EINVAL,
                           "simd: avx2 needs a CPU with AVX2 and FMA (and x86-64 Linux with "
                           "glibc's libmvec); use auto or off");
    }
    in->lanes = simd == 0 ? 0 : simd == 2 ? 4 : cpu_lanes;
    if (in->n < (size_t)in->lanes)
        in->lanes = 0;
    host->log(ctx->hctx, CARDEM_LOG_DEBUG, "%s",
              simd == 0         ? "scalar step (simd: off)"
              : in->lanes == 8  ? "step on 8 cells per AVX-512 vector"
              : in->lanes == 4  ? "step on 4 cells per AVX2 vector"
              : cpu_lanes == 0  ? "scalar step (the CPU lacks AVX2 and FMA)"
                                : "scalar step (fewer cells than vector lanes)");
    *out = in;
    return CARDEM_OK;

fail_nomem:
    rice_destroy(in);
    return host->error(ctx->hctx, CARDEM_ENOMEM, "out of memory for %zu rice2008 cells",
                       ctx->n_cells);
}

static int rice_bind(rice_instance *in)
{
    if (in->F_active)
        return CARDEM_OK;
    in->Cai_mM = in->host->field_in(in->hctx, "Cai");
    in->SL_um = in->host->field_out(in->hctx, "SL");
    in->L_cell_um = in->host->field_out(in->hctx, "cell_length_target");
    in->F_active = in->host->field_out(in->hctx, "F_active");
    in->J_trpn = in->host->field_out(in->hctx, "J_TRPN");
    if (!in->Cai_mM || !in->SL_um || !in->L_cell_um || !in->F_active || !in->J_trpn) {
        in->F_active = NULL;
        return CARDEM_ELINK; /* the host already recorded which field */
    }
    return CARDEM_OK;
}

/* Fields of population cell k from its states. */
static void rice_write_cell(rice_instance *in, size_t k, double F)
{
    const size_t c = in->cells[k];
    const double *v = in->p.v;
    in->F_active[c] = F;
    in->SL_um[c] = in->y[RICE2008_SL][k];
    in->L_cell_um[c] = v[RICE2008_P_CELL_REST_LENGTH] * in->y[RICE2008_SL][k] /
                       v[RICE2008_P_SL_CELL_REST];
    in->J_trpn[c] = in->J_trpn_state[k];
}

static void rice_write_fields(rice_instance *in)
{
    for (size_t k = 0; k < in->n; ++k) {
        double y[RICE2008_N_STATES];
        for (int s = 0; s < RICE2008_N_STATES; ++s)
            y[s] = in->y[s][k];
        rice_write_cell(in, k, rice2008_active_force(&in->p, y));
    }
}

/* init and restored: bind the fields once and write them from the states
 * (restored values included). */
static int rice_init(void *inst)
{
    rice_instance *in = inst;
    int rc = rice_bind(in);
    if (rc != CARDEM_OK)
        return rc;
    rice_write_fields(in);
    return CARDEM_OK;
}

#if RICE2008_SIMD
/* The vector body: population cells in groups of in->lanes aligned to the
 * absolute index k (k / lanes), whole groups stepped in place by one call;
 * a group that the split cuts, or the population's last, partial group,
 * goes through lane buffers whose other lanes hold copies of a cell of
 * this range (its field writes repeat that cell's values), and only this
 * range's cells are written back. Lanes are independent
 * (rice2008_simd.h), so every cell gets the same bits on any split. */
__attribute__((noinline)) static void rice_step_range_simd(rice_instance *in, size_t begin,
                                                          size_t end)
{
    const size_t lanes = (size_t)in->lanes;
    rice2008_simd_io io = {
        .released = in->released, .J_state = in->J_trpn_state, .cells = in->cells,
        .Cai_mM = in->Cai_mM, .F_active = in->F_active, .SL_um = in->SL_um,
        .L_cell_um = in->L_cell_um, .J_trpn = in->J_trpn, .nonfinite = &in->nonfinite};
    for (int s = 0; s < RICE2008_N_STATES; ++s)
        io.y[s] = in->y[s];
    void (*step)(const rice2008_params *, const rice2008_simd_io *, size_t, size_t, double) =
        lanes == 8 ? rice2008_simd_step8 : rice2008_simd_step4;
    const size_t g0 = (begin + lanes - 1) / lanes * lanes; /* first whole group */
    const size_t g1 = end / lanes * lanes;                /* end of the whole groups */
    if (g0 < g1)
        step(&in->p, &io, g0, (g1 - g0) / lanes, in->step_dt_ms);
    /* Cut groups at both ends: [begin, g0) and [max(g1, g0), end). */
    const size_t cut[2][2] = {{begin, g0 < end ? g0 : end}, {g1 > g0 ? g1 : g0, end}};
    for (int c = 0; c < 2; ++c) {
        const size_t lo = cut[c][0], hi = cut[c][1];
        if (lo >= hi)
            continue;
        double buf[RICE2008_N_STATES + 2][RICE2008_SIMD_MAX_LANES];
        size_t cells[RICE2008_SIMD_MAX_LANES];
        rice2008_simd_io b = io;
        for (size_t l = 0; l < lanes; ++l) {
            const size_t k = lo + l < hi ? lo + l : lo; /* pad with lo */
            cells[l] = in->cells[k];
            for (int s = 0; s < RICE2008_N_STATES; ++s)
                buf[s][l] = in->y[s][k];
            buf[RICE2008_N_STATES][l] = in->released[k];
            buf[RICE2008_N_STATES + 1][l] = in->J_trpn_state[k];
        }
        for (int s = 0; s < RICE2008_N_STATES; ++s)
            b.y[s] = buf[s];
        b.released = buf[RICE2008_N_STATES];
        b.J_state = buf[RICE2008_N_STATES + 1];
        b.cells = cells;
        step(&in->p, &b, 0, 1, in->step_dt_ms);
        for (size_t k = lo; k < hi; ++k) {
            for (int s = 0; s < RICE2008_N_STATES; ++s)
                in->y[s][k] = buf[s][k - lo];
            in->released[k] = buf[RICE2008_N_STATES][k - lo];
            in->J_trpn_state[k] = buf[RICE2008_N_STATES + 1][k - lo];
        }
    }
}
#endif

/* Cells are independent: any split of [begin, end) gives the same bits. */
static void rice_step_range(void *arg, size_t begin, size_t end)
{
    rice_instance *in = arg;
#if RICE2008_SIMD
    if (in->lanes) {
        rice_step_range_simd(in, begin, end);
        return;
    }
#endif
    int nonfinite = 0;
    for (size_t k = begin; k < end; ++k) {
        double y[RICE2008_N_STATES];
        for (int s = 0; s < RICE2008_N_STATES; ++s)
            y[s] = in->y[s][k];
        int released = in->released[k] != 0.0;
        const double Ca_uM = 1000.0 * in->Cai_mM[in->cells[k]];
        const double trop0_uM = rice2008_trop_tot_uM(&in->p, y);
        const double F = rice2008_step(&in->p, y, Ca_uM, &released, in->step_dt_ms);
        /* uM -> mM: the ionic model's unit (1 uM = 1e-3 mM). */
        in->J_trpn_state[k] =
            1e-3 * (rice2008_trop_tot_uM(&in->p, y) - trop0_uM) / in->step_dt_ms;
        for (int s = 0; s < RICE2008_N_STATES; ++s)
            in->y[s][k] = y[s];
        in->released[k] = released ? 1.0 : 0.0;
        rice_write_cell(in, k, F);
        nonfinite |= !(isfinite(y[RICE2008_SL]) & isfinite(F));
    }
    if (nonfinite)
        __atomic_store_n(&in->nonfinite, 1, __ATOMIC_RELAXED);
}

static int rice_step(void *inst, double t_ms, double dt_ms)
{
    rice_instance *in = inst;
    if (!in->F_active)
        return in->host->error(in->hctx, CARDEM_ESTATE, "step before init; the core must call init");
    if (!(dt_ms > 0.0) || dt_ms > RICE2008_DT_MAX_MS)
        return in->host->error(in->hctx, CARDEM_EUNSTABLE,
                               "step dt_ms = %g outside (0, %g]; use the dt the instance "
                               "was created with", dt_ms, RICE2008_DT_MAX_MS);
    in->step_dt_ms = dt_ms;
    in->nonfinite = 0;
    int rc = in->host->parallel_for(in->hctx, in->n, rice_step_range, in);
    if (rc != CARDEM_OK)
        return rc;
    /* The step ranges flag a non-finite SL or F_active; only then look for
     * the first such cell (a second pass over every cell's SL and F_active
     * would read them from memory again at full size). */
    const double *SL = in->y[RICE2008_SL];
    for (size_t k = 0; in->nonfinite && k < in->n; ++k)
        if (!isfinite(SL[k]) || !isfinite(in->F_active[in->cells[k]]))
            return in->host->error(in->hctx, CARDEM_ENUMERIC,
                                   "SL = %g um, F_active = %g in cell %zu at t = %g ms; "
                                   "lower dt_ms or check the parameters and Cai (mM)",
                                   SL[k], in->F_active[in->cells[k]], in->cells[k], t_ms + dt_ms);
    return CARDEM_OK;
}

static size_t rice_states(void *inst, cardem_state_array *out)
{
    rice_instance *in = inst;
    if (out) {
        for (int s = 0; s < RICE2008_N_STATES; ++s) {
            out[s].name = rice2008_state_name(s);
            out[s].unit = rice2008_state_unit(s);
            out[s].data = in->y[s];
            out[s].length = in->n;
            out[s].per_cell = 1;
        }
        out[RICE2008_N_STATES].name = "released";
        out[RICE2008_N_STATES].unit = "1";
        out[RICE2008_N_STATES].data = in->released;
        out[RICE2008_N_STATES].length = in->n;
        out[RICE2008_N_STATES].per_cell = 1;
        cardem_state_array *j = &out[RICE2008_N_STATES + 1];
        j->name = "J_TRPN";
        j->unit = "mM/ms";
        j->data = in->J_trpn_state;
        j->length = in->n;
        j->per_cell = 1;
    }
    return RICE2008_N_STATES + 2;
}

/* Physical ranges (ABI 1.4): SL within the model's [SLmin, SLmax] (eq. 50,
 * where its overlap geometry is defined); the troponin fractions, RU
 * fractions and XB occupancies (eqs. 4-28) in [0, 1]; the release latch
 * 0/1; intf, the XB distortions and J_TRPN unbounded. */
static int rice_state_range(void *inst, size_t a, double *min_value, double *max_value)
{
    const rice_instance *in = inst;
    if (a == RICE2008_SL) {
        *min_value = in->p.v[RICE2008_P_SLMIN];
        *max_value = in->p.v[RICE2008_P_SLMAX];
        return 1;
    }
    if ((a >= RICE2008_TRPNCAL && a <= RICE2008_XBPOSTR) || a == RICE2008_N_STATES) {
        *min_value = 0.0;
        *max_value = 1.0;
        return 1;
    }
    return 0;
}

static const cardem_module_desc rice_desc = {
    .abi_major = CARDEM_ABI_MAJOR,
    .abi_minor = CARDEM_ABI_MINOR,
    .name = "rice2008",
    .version = "1.2.0",
    .stage = CARDEM_STAGE_MYOFILAMENT,
    .summary = "Rice-Wang-Bers-de Tombe 2008 myofilament model (11 states, exponential "
               "and linearly implicit step), normalised active force and SL",
    .reference = "Rice JJ, Wang F, Bers DM, de Tombe PP. Biophys J 95:2368-2390 (2008)",
    .params = rice2008_param_decls,
    .n_params = RICE2008_P_COUNT,
    .fields = rice_fields,
    .n_fields = CARDEM_COUNT(rice_fields),
    .ops = {
        .create = rice_create,
        .init = rice_init,
        .step = rice_step,
        .states = rice_states,
        .restored = rice_init,
        .destroy = rice_destroy,
    },
    .state_range = rice_state_range,
    .reserved = {NULL, NULL, NULL},
};

CARDEM_MODULE_DEFINE(rice_desc)
