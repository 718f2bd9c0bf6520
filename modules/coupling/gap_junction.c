/* gap_junction — cell-to-cell electrotonic coupling over the neighbour
 * graph the mechanics stage publishes:
 *
 *     I_gap(c) = sum_{j in N(c)} G_cj (V_j - V_c)        [nS * mV = pA]
 *
 * positive depolarises (C_m dV/dt = -I_ion + I_stim + I_gap); one
 * conductance per neighbouring cell pair, however many particle contacts
 * join them (Brocklehurst et al. 2017 section 2.2.2, eq. 5 with the sign of
 * current flowing into the cell; docs/models/tissue.md). The pair
 * conductance depends on the kinds of the two cells, read from the
 * optional field `fibroblast` (1 on fibroblast cells, written by a
 * fibroblast ionic module; 0 elsewhere, and everywhere when no module
 * writes it):
 *
 *     G_cj = D_nS     myocyte - myocyte   (600 nS in the paper)
 *            G_mf_nS  myocyte - fibroblast
 *            G_ff_nS  fibroblast - fibroblast
 *
 * so G_cj = G_jc and the currents of a pair cancel (charge is conserved).
 * A pipeline with fibroblast cells must set G_mf_nS and G_ff_nS (their
 * default -1 means "unset" and is refused then); without fibroblasts they
 * are ignored and the update is the one of version 1.0.0, operation for
 * operation (D * sum (V_j - V_c)), so such pipelines give the same bits.
 *
 * Explicit stability: the ionic stage adds dt * I_gap / C_m to V, so cell c
 * is updated as V_c <- V_c (1 - dt S_c / C_c) + dt / C_c sum G_cj V_j with
 * S_c = sum_j G_cj, a convex combination (monotone, maximum principle) iff
 *     dt <= C_c / S_c              for every cell c,
 * which is the bound dt <= C_m / (D k_max) of the reference for uniform
 * cells (S_c = D k_c). A fibroblast (C_m 6.3 pF, MacCannell et al. 2007)
 * has its own, often the tightest. The coupling refuses a pipeline that
 * breaks it (or warns, with `stability: warn`, for convergence studies),
 * and checks again whenever the graph changes (a DEM bond that breaks). */
#include <cardem/module.h>

#include <math.h>
#include <stdlib.h>

enum { P_D, P_STABILITY, P_G_MF, P_G_FF, P_COUNT };

/* Default of G_mf_nS and G_ff_nS: unset (the parameter system has no NaN
 * default); refused when the pipeline has fibroblast cells. */
#define GJ_UNSET (-1.0)

static const cardem_param_decl params[P_COUNT] = {
    [P_D] = {"D_nS", CARDEM_PARAM_REAL, 600.0, "nS", 0.0, 1e6,
             "gap-junction conductance per neighbouring cell pair (Brocklehurst et al. 2017: 600 nS)", NULL},
    [P_STABILITY] = {"stability", CARDEM_PARAM_CHOICE, 0, "1", 0, 1,
                     "dt above the explicit bound C_m / (D k): refuse the pipeline, or warn and run (for studies)",
                     "refuse|warn"},
    [P_G_MF] = {"G_mf_nS", CARDEM_PARAM_REAL, GJ_UNSET, "nS", GJ_UNSET, 1e6,
                "myocyte-fibroblast conductance per pair (field fibroblast); -1 = unset, required with fibroblasts "
                "(MacCannell et al. 2007 use 0.5-8 nS)",
                NULL},
    [P_G_FF] = {"G_ff_nS", CARDEM_PARAM_REAL, GJ_UNSET, "nS", GJ_UNSET, 1e6,
                "fibroblast-fibroblast conductance per pair; -1 = unset, required with fibroblasts", NULL},
};

static const cardem_field_decl fields[] = {
    {"Vm", "mV", CARDEM_FIELD_READ, "membrane potential of every cell"},
    {"Cm", "pF", CARDEM_FIELD_READ, "membrane capacitance, for the stability bound"},
    {"fibroblast", "1", CARDEM_FIELD_READ_OPTIONAL, "1 on fibroblast cells, 0 on myocytes (zeros if nobody writes it)"},
    {"I_gap", "pA", CARDEM_FIELD_WRITE, "gap-junction current into the cell, sum G_cj (V_j - V); positive depolarises"},
};

typedef struct {
    const cardem_host *host;
    void *hctx;
    size_t n;
    const size_t *cells;
    double D_nS, G_mf_nS, G_ff_nS;
    int has_fibroblasts; /* some cell of the tissue has fibroblast != 0 */
    double dt_ms;
    int warn_only;
    const cardem_graph *graph;
    uint64_t graph_version;
    const double *Vm_mV;
    const double *Cm_pF;
    const double *fibroblast;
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
    g->G_mf_nS = ctx->params[P_G_MF];
    g->G_ff_nS = ctx->params[P_G_FF];
    g->warn_only = ctx->params[P_STABILITY] == 1.0;
    g->dt_ms = ctx->dt_ms;
    *out = g;
    return CARDEM_OK;
}

/* Conductance of the pair (c, j) by the kinds of the two cells. */
static double gj_pair(const gj_inst *g, size_t c, size_t j)
{
    int fc = g->fibroblast[c] != 0.0, fj = g->fibroblast[j] != 0.0;
    return fc && fj ? g->G_ff_nS : (fc || fj ? g->G_mf_nS : g->D_nS);
}

/* The tightest cell: dt_max = min over my cells of C_c / sum_j G_cj. */
static int gj_check_bound(gj_inst *g)
{
    const cardem_graph *G = g->graph;
    double dt_max = INFINITY, worst_S = 0;
    size_t worst = 0, worst_k = 0;
    for (size_t i = 0; i < g->n; i++) {
        size_t c = g->cells[i], k = G->offsets[c + 1] - G->offsets[c];
        double Cm = g->Cm_pF[c];
        if (!(Cm > 0))
            return g->host->error(g->hctx, CARDEM_EINVAL,
                                  "cell %zu has membrane capacitance Cm = %g pF; its ionic model must write Cm > 0", c,
                                  Cm);
        double S = g->D_nS * (double)k; /* nS */
        if (g->has_fibroblasts) {
            S = 0;
            for (uint32_t e = G->offsets[c]; e < G->offsets[c + 1]; e++)
                S += gj_pair(g, c, G->neighbours[e]);
        }
        double lim = k && S > 0 ? Cm / S : INFINITY; /* pF / nS = ms */
        if (lim < dt_max) {
            dt_max = lim;
            worst = c;
            worst_k = k;
            worst_S = S;
        }
    }
    g->graph_version = G->version;
    if (g->dt_ms <= dt_max * (1.0 + 1e-12))
        return CARDEM_OK;
    const char *kind = g->has_fibroblasts && g->fibroblast[worst] != 0.0 ? "fibroblast" : "myocyte";
    if (g->warn_only) {
        g->host->log(g->hctx, CARDEM_LOG_WARN,
                     "dt = %g ms exceeds the explicit coupling bound C_m / sum G = %.4g ms (%s cell %zu: %g pF, "
                     "sum G %g nS over %zu neighbours); running anyway (stability: warn)",
                     g->dt_ms, dt_max, kind, worst, g->Cm_pF[worst], worst_S, worst_k);
        return CARDEM_OK;
    }
    if (!g->has_fibroblasts)
        return g->host->error(g->hctx, CARDEM_EUNSTABLE,
                              "dt = %g ms exceeds the explicit coupling bound dt <= C_m / (D k) = %.4g ms (cell %zu: "
                              "C_m %g pF, D %g nS, %zu neighbours); lower time.dt_ms or D_nS",
                              g->dt_ms, dt_max, worst, g->Cm_pF[worst], g->D_nS, worst_k);
    return g->host->error(g->hctx, CARDEM_EUNSTABLE,
                          "dt = %g ms exceeds the explicit coupling bound dt <= C_m / sum_j G_cj = %.4g ms (%s cell "
                          "%zu: C_m %g pF, sum G %g nS over %zu neighbours); lower time.dt_ms, D_nS, G_mf_nS or "
                          "G_ff_nS",
                          g->dt_ms, dt_max, kind, worst, g->Cm_pF[worst], worst_S, worst_k);
}

static int gj_init(void *inst)
{
    gj_inst *g = inst;
    g->Vm_mV = g->host->field_in(g->hctx, "Vm");
    g->Cm_pF = g->host->field_in(g->hctx, "Cm");
    g->fibroblast = g->host->field_in(g->hctx, "fibroblast");
    g->I_gap_pA = g->host->field_out(g->hctx, "I_gap");
    if (!g->Vm_mV || !g->Cm_pF || !g->fibroblast || !g->I_gap_pA)
        return CARDEM_ELINK;
    if (!(g->graph = g->host->graph(g->hctx)))
        return CARDEM_ELINK;
    /* The kinds are fixed for the run: the fibroblast module writes its
     * field in init (the ionic stage is initialised before coupling). */
    size_t n_fib = 0, first = 0, N = g->graph->n_cells;
    for (size_t c = 0; c < N; c++)
        if (g->fibroblast[c] != 0.0 && n_fib++ == 0)
            first = c;
    g->has_fibroblasts = n_fib > 0;
    if (g->has_fibroblasts && (g->G_mf_nS < 0 || g->G_ff_nS < 0))
        return g->host->error(g->hctx, CARDEM_EINVAL,
                              "the tissue has %zu fibroblast cells (first: cell %zu) but %s%s%s %s unset; set the "
                              "myocyte-fibroblast and fibroblast-fibroblast conductances per pair (nS)",
                              n_fib, first, g->G_mf_nS < 0 ? "G_mf_nS" : "",
                              g->G_mf_nS < 0 && g->G_ff_nS < 0 ? " and " : "", g->G_ff_nS < 0 ? "G_ff_nS" : "",
                              g->G_mf_nS < 0 && g->G_ff_nS < 0 ? "are" : "is");
    if (g->has_fibroblasts)
        g->host->log(g->hctx, CARDEM_LOG_INFO,
                     "%zu fibroblast cells: G_mf %g nS, G_ff %g nS per pair, myocytes D %g nS", n_fib, g->G_mf_nS,
                     g->G_ff_nS, g->D_nS);
    return gj_check_bound(g);
}

/* No fibroblasts: D sum (V_j - V_c), as in version 1.0.0. */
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

/* With fibroblasts: sum over myocyte neighbours and over fibroblast
 * neighbours, each times the conductance of its pair kind. */
static void gj_range_kinds(void *arg, size_t begin, size_t end)
{
    const gj_inst *g = arg;
    const uint32_t *off = g->graph->offsets, *nb = g->graph->neighbours;
    const double *V = g->Vm_mV, *F = g->fibroblast;
    for (size_t i = begin; i < end; i++) {
        size_t c = g->cells[i];
        double sum_m = 0.0, sum_f = 0.0, Vc = V[c];
        for (uint32_t e = off[c]; e < off[c + 1]; e++) {
            uint32_t j = nb[e];
            if (F[j] != 0.0)
                sum_f += V[j] - Vc;
            else
                sum_m += V[j] - Vc;
        }
        g->I_gap_pA[c] = F[c] != 0.0 ? g->G_mf_nS * sum_m + g->G_ff_nS * sum_f : g->D_nS * sum_m + g->G_mf_nS * sum_f;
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
    return g->host->parallel_for(g->hctx, g->n, g->has_fibroblasts ? gj_range_kinds : gj_range, g);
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
    .version = "1.1.0",
    .stage = CARDEM_STAGE_COUPLING,
    .summary = "gap-junction coupling I_gap = sum_j G_cj (V_j - V) over the published neighbour graph; G by cell kind "
               "(myocyte D_nS, myocyte-fibroblast G_mf_nS, fibroblast-fibroblast G_ff_nS)",
    .reference = "Brocklehurst P, et al. (2017) section 2.2.2 (one conductance per neighbouring pair, D = 600 nS); "
                 "MacCannell KA, et al. (2007) (myocyte-fibroblast pair conductance)",
    .params = params,
    .n_params = P_COUNT,
    .fields = fields,
    .n_fields = CARDEM_COUNT(fields),
    .ops = {.create = gj_create, .init = gj_init, .step = gj_step, .states = gj_states, .destroy = gj_destroy},
};

CARDEM_MODULE_DEFINE(gj_desc)
