/* test_passive — a passive membrane, the ionic stage of coupling tests:
 *     C_m dV/dt = -g_m (V - E) + I_stim + I_gap        (forward Euler)
 * Its steady states on a chain have a closed form (tests/coupling). V's
 * declared range, |V| <= V_bound_mV, lets tests drive a finite state out of
 * its range (the core's ABI 1.4 range check). */
#include <cardem/module.h>

#include <stdlib.h>

enum { P_G, P_CM, P_E, P_VB, P_COUNT };

static const cardem_param_decl params[P_COUNT] = {
    [P_G] = {"g_m_nS", CARDEM_PARAM_REAL, 10.0, "nS", 0.0, 1e6, "membrane conductance", NULL},
    [P_CM] = {"Cm_pF", CARDEM_PARAM_REAL, 100.0, "pF", 1e-3, 1e6, "membrane capacitance", NULL},
    [P_E] = {"E_mV", CARDEM_PARAM_REAL, 0.0, "mV", -200.0, 200.0, "reversal (and initial) potential", NULL},
    [P_VB] = {"V_bound_mV", CARDEM_PARAM_REAL, 0.0, "mV", 0.0, 1e6,
              "declared physical range of V: [-V_bound, V_bound]; 0: none", NULL},
};

static const cardem_field_decl fields[] = {
    {"I_stim", "pA", CARDEM_FIELD_READ, "stimulus"},
    {"I_gap", "pA", CARDEM_FIELD_READ_OPTIONAL, "coupling current"},
    {"Vm", "mV", CARDEM_FIELD_WRITE, "membrane potential"},
    {"Cm", "pF", CARDEM_FIELD_WRITE, "membrane capacitance"},
};

typedef struct {
    const cardem_host *host;
    void *hctx;
    size_t n;
    const size_t *cells;
    double g, cm, e, v_bound;
    double *V; /* state, per population cell */
    const double *I_stim, *I_gap;
    double *Vm, *Cm;
} pas_inst;

static void pas_destroy(void *inst)
{
    pas_inst *p = inst;
    if (p)
        free(p->V);
    free(p);
}

static int pas_create(const cardem_module_ctx *ctx, void **out)
{
    pas_inst *p = calloc(1, sizeof *p);
    if (!p || !(p->V = malloc((ctx->n_cells + 1) * sizeof *p->V))) {
        free(p);
        return CARDEM_ENOMEM;
    }
    p->host = ctx->host;
    p->hctx = ctx->hctx;
    p->n = ctx->n_cells;
    p->cells = ctx->cells;
    p->g = ctx->params[P_G];
    p->cm = ctx->params[P_CM];
    p->e = ctx->params[P_E];
    p->v_bound = ctx->params[P_VB];
    for (size_t k = 0; k < p->n; k++)
        p->V[k] = p->e;
    *out = p;
    return CARDEM_OK;
}

static void pas_publish(pas_inst *p)
{
    for (size_t k = 0; k < p->n; k++)
        p->Vm[p->cells[k]] = p->V[k];
}

static int pas_init(void *inst)
{
    pas_inst *p = inst;
    p->I_stim = p->host->field_in(p->hctx, "I_stim");
    p->I_gap = p->host->field_in(p->hctx, "I_gap");
    p->Vm = p->host->field_out(p->hctx, "Vm");
    p->Cm = p->host->field_out(p->hctx, "Cm");
    if (!p->I_stim || !p->I_gap || !p->Vm || !p->Cm)
        return CARDEM_ELINK;
    for (size_t k = 0; k < p->n; k++)
        p->Cm[p->cells[k]] = p->cm;
    pas_publish(p);
    return CARDEM_OK;
}

static int pas_step(void *inst, double t_ms, double dt_ms)
{
    (void)t_ms;
    pas_inst *p = inst;
    for (size_t k = 0; k < p->n; k++) {
        size_t c = p->cells[k];
        p->V[k] += dt_ms / p->cm * (-p->g * (p->V[k] - p->e) + p->I_stim[c] + p->I_gap[c]);
    }
    pas_publish(p);
    return CARDEM_OK;
}

static size_t pas_states(void *inst, cardem_state_array *out)
{
    pas_inst *p = inst;
    if (out)
        out[0] = (cardem_state_array){"V", "mV", p->V, p->n, 1};
    return 1;
}

static int pas_state_range(void *inst, size_t a, double *min_value, double *max_value)
{
    const pas_inst *p = inst;
    (void)a;
    if (p->v_bound == 0.0)
        return 0;
    *min_value = -p->v_bound;
    *max_value = p->v_bound;
    return 1;
}

static int pas_restored(void *inst)
{
    pas_publish(inst);
    return CARDEM_OK;
}

static const cardem_module_desc pas_desc = {
    .abi_major = CARDEM_ABI_MAJOR,
    .abi_minor = CARDEM_ABI_MINOR,
    .name = "test_passive",
    .version = "1.0.0",
    .stage = CARDEM_STAGE_IONIC,
    .summary = "passive membrane for coupling tests",
    .reference = "closed-form cable (tests/coupling)",
    .params = params,
    .n_params = P_COUNT,
    .fields = fields,
    .n_fields = CARDEM_COUNT(fields),
    .ops = {.create = pas_create,
            .init = pas_init,
            .step = pas_step,
            .states = pas_states,
            .restored = pas_restored,
            .destroy = pas_destroy},
    .state_range = pas_state_range,
};

CARDEM_MODULE_DEFINE(pas_desc)
