/* sac — the stretch-activated current of Brocklehurst et al. (eqs. 1-2):
 *
 *     I_SAC = G P_m (V - E),   P_m = 1 / (1 + exp(-(eps - eps_half) / K))
 *
 * G = 0.0061 nS/pF (the paper prints ms/uF; read as mS/uF = nS/pF, i.e. per
 * unit capacitance), E = -1 mV, eps_half = 0.163, K = 0.0266, eps the
 * engineering strain of the cell. Written as a whole-cell current in pA
 * (G Cm P_m (V - E)), outward positive like every membrane current; the
 * ionic module subtracts it in C_m dV/dt and, being equally permeable to
 * Na+, K+ and Ca2+, splits its charge among the three. */
#include <cardem/module.h>

#include <math.h>
#include <stdlib.h>

enum { P_G, P_E, P_EPS_HALF, P_K, P_CM, P_COUNT };

static const cardem_param_decl params[P_COUNT] = {
    [P_G] = {"G", CARDEM_PARAM_REAL, 0.0061, "nS/pF", 0.0, 1.0,
             "maximal SAC conductance per capacitance (Brocklehurst et al. eq. 1)", NULL},
    [P_E] = {"E", CARDEM_PARAM_REAL, -1.0, "mV", -100.0, 100.0, "SAC reversal potential (eq. 1)", NULL},
    [P_EPS_HALF] = {"strain_half", CARDEM_PARAM_REAL, 0.163, "1", -1.0, 1.0,
                    "strain of half-maximal open probability (eq. 2)", NULL},
    [P_K] = {"K", CARDEM_PARAM_REAL, 0.0266, "1", 1e-6, 1.0, "slope of the open probability in strain (eq. 2)",
             NULL},
    [P_CM] = {"Cm_pF", CARDEM_PARAM_REAL, 100.0, "pF", 1.0, 10000.0,
              "membrane capacitance of the cell; must equal the ionic module's Cm_pF", NULL},
};

static const cardem_field_decl fields[] = {
    {"Vm", "mV", CARDEM_FIELD_READ, "membrane potential"},
    {"strain", "1", CARDEM_FIELD_READ, "engineering strain of the cell along the fibre"},
    {"I_sac", "pA", CARDEM_FIELD_WRITE, "stretch-activated current, outward positive"},
};

typedef struct {
    const cardem_host *host;
    void *hctx;
    size_t n;
    const size_t *cells;
    double G_nS, E_mV, eps_half, K; /* G_nS = G * Cm: whole-cell conductance */
    double *P_m;                    /* open probability of the last step (diagnostic) */
    const double *Vm, *strain;
    double *I_sac;
} sac_inst;

static void sac_destroy(void *inst)
{
    sac_inst *s = inst;
    if (s)
        free(s->P_m);
    free(s);
}

static int sac_create(const cardem_module_ctx *ctx, void **out)
{
    sac_inst *s = calloc(1, sizeof *s);
    if (!s || !(s->P_m = calloc(ctx->n_cells ? ctx->n_cells : 1, sizeof *s->P_m))) {
        sac_destroy(s);
        return ctx->host->error(ctx->hctx, CARDEM_ENOMEM, "out of memory for %zu cells", ctx->n_cells);
    }
    const double *p = ctx->params;
    s->host = ctx->host;
    s->hctx = ctx->hctx;
    s->n = ctx->n_cells;
    s->cells = ctx->cells; /* the core keeps the population for the run */
    s->G_nS = p[P_G] * p[P_CM];
    s->E_mV = p[P_E];
    s->eps_half = p[P_EPS_HALF];
    s->K = p[P_K];
    *out = s;
    return CARDEM_OK;
}

static void sac_range(void *arg, size_t begin, size_t end)
{
    sac_inst *s = arg;
    for (size_t k = begin; k < end; k++) {
        size_t c = s->cells[k];
        double P = 1.0 / (1.0 + exp(-(s->strain[c] - s->eps_half) / s->K)); /* eq. 2 */
        s->P_m[k] = P;
        s->I_sac[c] = s->G_nS * P * (s->Vm[c] - s->E_mV); /* eq. 1, nS * mV = pA */
    }
}

/* restored (initial_state or checkpoint): I_sac from the restored open
 * probability and Vm. The strain field cannot be used here: the mechanics
 * stage that writes it comes after the SAC, so when the SAC is set up it
 * still holds zeros, and init's I_sac is that of an unstretched cell. P_m
 * is the open probability of the saved run's last step, so the first
 * ionic step sees exactly the I_sac the saved run would have given it
 * next (G P_m (V - E) with the same V). */
static int sac_restored(void *inst)
{
    sac_inst *s = inst;
    for (size_t k = 0; k < s->n; k++) {
        size_t c = s->cells[k];
        s->I_sac[c] = s->G_nS * s->P_m[k] * (s->Vm[c] - s->E_mV); /* eq. 1 */
    }
    return CARDEM_OK;
}

static int sac_init(void *inst)
{
    sac_inst *s = inst;
    s->Vm = s->host->field_in(s->hctx, "Vm");
    s->strain = s->host->field_in(s->hctx, "strain");
    s->I_sac = s->host->field_out(s->hctx, "I_sac");
    if (!s->Vm || !s->strain || !s->I_sac)
        return CARDEM_ELINK;
    sac_range(s, 0, s->n); /* I_sac of the initial Vm and strain (see sac_restored) */
    return CARDEM_OK;
}

static int sac_step(void *inst, double t_ms, double dt_ms)
{
    (void)t_ms;
    (void)dt_ms;
    sac_inst *s = inst;
    return s->host->parallel_for(s->hctx, s->n, sac_range, s);
}

static size_t sac_states(void *inst, cardem_state_array *out)
{
    sac_inst *s = inst;
    if (out)
        out[0] = (cardem_state_array){"P_m", "1", s->P_m, s->n, 1};
    return 1;
}

/* P_m is an open probability (eq. 2): [0, 1] (ABI 1.4). */
static int sac_state_range(void *inst, size_t a, double *min_value, double *max_value)
{
    (void)inst;
    (void)a;
    *min_value = 0.0;
    *max_value = 1.0;
    return 1;
}

static const cardem_module_desc sac_desc = {
    .abi_major = CARDEM_ABI_MAJOR,
    .abi_minor = CARDEM_ABI_MINOR,
    .name = "sac",
    .version = "1.1.0",
    .stage = CARDEM_STAGE_SAC,
    .summary = "stretch-activated current I = G P_m(strain) (V - E) in pA, outward positive",
    .reference = "Brocklehurst P, et al. spiral waves in a discrete 2D model of human atrial tissue, eqs. 1-2",
    .params = params,
    .n_params = P_COUNT,
    .fields = fields,
    .n_fields = CARDEM_COUNT(fields),
    .ops = {.create = sac_create, .init = sac_init, .step = sac_step, .states = sac_states,
            .restored = sac_restored, .destroy = sac_destroy},
    .state_range = sac_state_range,
};

CARDEM_MODULE_DEFINE(sac_desc)
