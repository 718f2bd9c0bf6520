/* gap_junction — cell-to-cell electrotonic coupling over the neighbour
 * graph the mechanics stage publishes:
 *
 *     I_gap(c) = D * sum_{j in N(c)} (V_j - V_c)        [nS * mV = pA]
 *
 * positive depolarises (C_m dV/dt = -I_ion + I_stim + I_gap); one
 * conductance D per neighbouring cell pair, however many particle contacts
 * join them (Brocklehurst et al. 2017 section 2.2.2, eq. 5 with the sign of
 * current flowing into the cell; ../shared/reference/models.md). D = 600 nS
 * in the paper.
 *
 * Explicit stability: the ionic stage adds dt * I_gap / C_m to V, so cell c
 * is updated as V_c <- V_c (1 - dt D k_c / C_c) + dt D / C_c sum V_j, a
 * convex combination (monotone, maximum principle) iff
 *     dt <= C_c / (D k_c)          for every cell c (k_c its degree),
 * which is the bound dt <= C_m / (D k_max) of the reference for a uniform
 * C_m. The coupling refuses a pipeline that breaks it (or warns, with
 * `stability: warn`, for convergence studies), and checks again whenever
 * the graph changes (a DEM bond that breaks). */
#include <cardem/module.h>

#include <math.h>
#include <stdlib.h>

enum { P_D, P_STABILITY, P_COUNT };

static const cardem_param_decl params[P_COUNT] = {
    [P_D] = {"D_nS", CARDEM_PARAM_REAL, 600.0, "nS", 0.0, 1e6,
             "gap-junction conductance per neighbouring cell pair (Brocklehurst et al. 2017: 600 nS)", NULL},
    [P_STABILITY] = {"stability", CARDEM_PARAM_CHOICE, 0, "1", 0, 1,
                     "dt above the explicit bound C_m / (D k): refuse the pipeline, or warn and run (for studies)",
                     "refuse|warn"},
};

static const cardem_field_decl fields[] = {
    {"Vm", "mV", CARDEM_FIELD_READ, "membrane potential of every cell"},
    {"Cm", "pF", CARDEM_FIELD_READ, "membrane capacitance, for the stability bound"},
    {"I_gap", "pA", CARDEM_FIELD_WRITE, "gap-junction current into the cell, D sum(V_j - V); positive depolarises"},
};

typedef struct {
    const cardem_host *host;
    void *hctx;
    size_t n;
    const size_t *cells;
    double D_nS;
    double dt_ms;
    int warn_only;
    const cardem_graph *graph;
    uint64_t graph_version;
    const double *Vm_mV;
    const double *Cm_pF;
    double *I_gap_pA;
} gj_inst;

static void gj_destroy(void *inst)
{
    free(inst);
}

static int gj_create(const cardem_module_ctx *ctx, void **out)
{
    gj_inst *g = calloc(1, sizeof *g);
    if (!g)
        return ctx->host->error(ctx->hctx, CARDEM_ENOMEM, "out of memory");
    g->host = ctx->host;
    g->hctx = ctx->hctx;
    g->n = ctx->n_cells;
    g->cells = ctx->cells;
    g->D_nS = ctx->params[P_D];
    g->warn_only = ctx->params[P_STABILITY] == 1.0;
    g->dt_ms = ctx->dt_ms;
    *out = g;
    return CARDEM_OK;
}

/* The tightest cell: dt_max = min over my cells of C_c / (D k_c). */
static int gj_check_bound(gj_inst *g)
{
    const cardem_graph *G = g->graph;
    double dt_max = INFINITY;
    size_t worst = 0, worst_k = 0;
    for (size_t i = 0; i < g->n; i++) {
        size_t c = g->cells[i], k = G->offsets[c + 1] - G->offsets[c];
        double Cm = g->Cm_pF[c];
        if (!(Cm > 0))
            return g->host->error(g->hctx, CARDEM_EINVAL,
                                  "cell %zu has membrane capacitance Cm = %g pF; its ionic model must write Cm > 0", c,
                                  Cm);
        double lim = k && g->D_nS > 0 ? Cm / (g->D_nS * (double)k) : INFINITY; /* pF / nS = ms */
        if (lim < dt_max) {
            dt_max = lim;
            worst = c;
            worst_k = k;
        }
    }
    g->graph_version = G->version;
    if (g->dt_ms <= dt_max * (1.0 + 1e-12))
        return CARDEM_OK;
    if (g->warn_only) {
        g->host->log(g->hctx, CARDEM_LOG_WARN,
                     "dt = %g ms exceeds the explicit coupling bound C_m / (D k) = %.4g ms (cell %zu: %g pF, "
                     "D %g nS, %zu neighbours); running anyway (stability: warn)",
                     g->dt_ms, dt_max, worst, g->Cm_pF[worst], g->D_nS, worst_k);
        return CARDEM_OK;
    }
    return g->host->error(g->hctx, CARDEM_EUNSTABLE,
                          "dt = %g ms exceeds the explicit coupling bound dt <= C_m / (D k) = %.4g ms (cell %zu: "
                          "C_m %g pF, D %g nS, %zu neighbours); lower time.dt_ms or D_nS",
                          g->dt_ms, dt_max, worst, g->Cm_pF[worst], g->D_nS, worst_k);
}

static int gj_init(void *inst)
{
    gj_inst *g = inst;
    g->Vm_mV = g->host->field_in(g->hctx, "Vm");
    g->Cm_pF = g->host->field_in(g->hctx, "Cm");
    g->I_gap_pA = g->host->field_out(g->hctx, "I_gap");
    if (!g->Vm_mV || !g->Cm_pF || !g->I_gap_pA)
        return CARDEM_ELINK;
    if (!(g->graph = g->host->graph(g->hctx)))
        return CARDEM_ELINK;
    return gj_check_bound(g);
}

static void gj_range(void *arg, size_t begin, size_t end)
{
    const gj_inst *g = arg;
    const uint32_t *off = g->graph->offsets, *nb = g->graph->neighbours;
    const double *V = g->Vm_mV;
    for (size_t i = begin; i < end; i++) {
        size_t c = g->cells[i];
        double sum = 0.0, Vc = V[c];
        for (uint32_t e = off[c]; e < off[c + 1]; e++)
            sum += V[nb[e]] - Vc;
        g->I_gap_pA[c] = g->D_nS * sum;
    }
}

static int gj_step(void *inst, double t_ms, double dt_ms)
{
    (void)t_ms;
    (void)dt_ms;
    gj_inst *g = inst;
    if (g->graph->version != g->graph_version) {
        int rc = gj_check_bound(g);
        if (rc)
            return rc;
    }
    return g->host->parallel_for(g->hctx, g->n, gj_range, g);
}

static size_t gj_states(void *inst, cardem_state_array *out)
{
    (void)inst;
    (void)out;
    return 0; /* I_gap follows from Vm and the graph */
}

static const cardem_module_desc gj_desc = {
    .abi_major = CARDEM_ABI_MAJOR,
    .abi_minor = CARDEM_ABI_MINOR,
    .name = "gap_junction",
    .version = "1.0.0",
    .stage = CARDEM_STAGE_COUPLING,
    .summary = "gap-junction coupling I_gap = D sum_j (V_j - V) over the published neighbour graph",
    .reference = "Brocklehurst P, et al. (2017) section 2.2.2 (one conductance per neighbouring pair, D = 600 nS)",
    .params = params,
    .n_params = P_COUNT,
    .fields = fields,
    .n_fields = CARDEM_COUNT(fields),
    .ops = {.create = gj_create, .init = gj_init, .step = gj_step, .states = gj_states, .destroy = gj_destroy},
};

CARDEM_MODULE_DEFINE(gj_desc)
