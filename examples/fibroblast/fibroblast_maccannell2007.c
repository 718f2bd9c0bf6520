/*
 * fibroblast_maccannell2007 — cardem ionic module built outside the source
 * tree: the active fibroblast of MacCannell, Bien, Reichelt, Zhou & Giles,
 * Biophys J 92:4121-4132 (2007), on a population of cells.
 *
 * Membrane (currents in pA/pF, outward positive; V in mV, t in ms):
 *
 *   C dV/dt = -C (I_Kv + I_K1 + I_NaK + I_b,Na) + I_stim + I_gap
 *
 *   I_Kv   = g_Kv r s (V - E_K)                  time- and voltage-dependent K+
 *     r_inf = 1 / (1 + exp(-(V + 20) / 11))
 *     tau_r = 20.3 + 138 exp(-((V + 20) / 25.9)^2)
 *     s_inf = 1 / (1 + exp((V + 23) / 7))
 *     tau_s = 1574 + 5268 exp(-((V + 23) / 22.7)^2)
 *   I_K1   = g_K1 a / (a + b) (V - E_K)          inward rectifier, with
 *     a = 0.1 / (1 + exp(0.06 (V - E_K - 200)))
 *     b = (3 exp(0.0002 (V - E_K + 100)) + exp(0.1 (V - E_K - 10)))
 *         / (1 + exp(-0.5 (V - E_K)))
 *   I_NaK  = I_NaK_max Ko / (Ko + K_mK) Nai^1.5 / (Nai^1.5 + K_mNa^1.5)
 *            (V - V_rev) / (V - B)                Na+/K+ pump
 *   I_b,Na = g_bNa (V - E_Na)                    background Na+
 *
 * E_K, E_Na are Nernst potentials of the (constant) concentrations. States:
 * V, r, s. With `clamp: on` V is held at V_clamp_mV from t = 0 while r and
 * s start at their steady state at V0 (a voltage-clamp step from the
 * holding potential V0); the currents are written to the fb_I_* fields
 * every step in both modes. Gates by Rush-Larsen, V by forward Euler, both with the V of the
 * start of the step. I_stim and I_gap are whole-cell currents in pA,
 * positive depolarising, as for the myocyte modules; the fibroblast's own
 * capacitance (Cm_pF, 6.3 pF) converts them, and is published in the field
 * Cm for the coupling stage, and 1 in the field `fibroblast`, by which
 * gap_junction gives these cells their own pair conductances.
 */
#include <cardem/module.h>

#include <math.h>
#include <stdlib.h>
#include <string.h>

enum {
    P_CM_PF = 0,
    P_G_KV,
    P_G_K1,
    P_I_NAK_MAX,
    P_K_MK,
    P_K_MNA,
    P_V_REV,
    P_B,
    P_G_BNA,
    P_KO,
    P_KI,
    P_NAO,
    P_NAI,
    P_T_K,
    P_V0,
    P_CLAMP,
    P_V_CLAMP,
    P_COUNT
};

static const cardem_param_decl params[P_COUNT] = {
    [P_CM_PF] = {"Cm_pF", CARDEM_PARAM_REAL, 6.3, "pF", 0.1, 1000.0,
                 "membrane capacitance of the fibroblast (MacCannell et al. 2007)", NULL},
    [P_G_KV] = {"g_Kv", CARDEM_PARAM_REAL, 0.25, "nS/pF", 0.0, 2.5, "maximal I_Kv conductance", NULL},
    [P_G_K1] = {"g_K1", CARDEM_PARAM_REAL, 0.4822, "nS/pF", 0.0, 4.822, "maximal I_K1 conductance", NULL},
    [P_I_NAK_MAX] = {"I_NaK_max", CARDEM_PARAM_REAL, 2.002, "pA/pF", 0.0, 20.02,
                     "maximal Na+/K+ pump current", NULL},
    [P_K_MK] = {"K_mK", CARDEM_PARAM_REAL, 1.0, "mM", 0.01, 100.0, "pump half-activation by Ko", NULL},
    [P_K_MNA] = {"K_mNa", CARDEM_PARAM_REAL, 11.0, "mM", 0.01, 100.0, "pump half-activation by Nai", NULL},
    [P_V_REV] = {"V_rev", CARDEM_PARAM_REAL, -150.0, "mV", -500.0, 0.0,
                 "pump reversal potential, (V - V_rev) / (V - B)", NULL},
    [P_B] = {"B", CARDEM_PARAM_REAL, -200.0, "mV", -1000.0, -100.0,
             "pump voltage-dependence constant, (V - V_rev) / (V - B)", NULL},
    [P_G_BNA] = {"g_bNa", CARDEM_PARAM_REAL, 0.0095, "nS/pF", 0.0, 0.095, "background Na+ conductance", NULL},
    [P_KO] = {"Ko", CARDEM_PARAM_REAL, 5.4, "mM", 0.5, 20.0, "extracellular K+", NULL},
    [P_KI] = {"Ki", CARDEM_PARAM_REAL, 129.4349, "mM", 10.0, 300.0, "intracellular K+ (constant)", NULL},
    [P_NAO] = {"Nao", CARDEM_PARAM_REAL, 140.0, "mM", 1.0, 300.0, "extracellular Na+", NULL},
    [P_NAI] = {"Nai", CARDEM_PARAM_REAL, 8.5547, "mM", 0.1, 100.0, "intracellular Na+ (constant)", NULL},
    [P_T_K] = {"T_K", CARDEM_PARAM_REAL, 310.0, "K", 273.15, 320.0, "temperature (RT/F of the Nernst potentials)",
               NULL},
    [P_V0] = {"V0", CARDEM_PARAM_REAL, -49.6, "mV", -150.0, 50.0,
              "initial V; r and s start at their steady state there (with clamp: the holding potential before "
              "the step)",
              NULL},
    [P_CLAMP] = {"clamp", CARDEM_PARAM_CHOICE, 0, "1", 0, 1,
                 "off: V follows the membrane equation; on: V is held at V_clamp_mV from t = 0 (a voltage-clamp "
                 "step from V0) and the currents are read from the fb_I_* fields",
                 "off|on"},
    [P_V_CLAMP] = {"V_clamp_mV", CARDEM_PARAM_REAL, -80.0, "mV", -150.0, 50.0,
                   "command potential of the voltage clamp (clamp: on)", NULL},
};

static const cardem_field_decl fields[] = {
    {"I_stim", "pA", CARDEM_FIELD_READ, "stimulus current, positive depolarises"},
    {"I_gap", "pA", CARDEM_FIELD_READ_OPTIONAL, "gap-junction current, positive depolarises"},
    {"Vm", "mV", CARDEM_FIELD_WRITE, "membrane potential"},
    {"Cm", "pF", CARDEM_FIELD_WRITE, "membrane capacitance (the Cm_pF parameter; coupling needs it)"},
    {"fibroblast", "1", CARDEM_FIELD_WRITE,
     "1 on these cells: gap_junction couples them with G_mf_nS / G_ff_nS instead of D_nS"},
    {"fb_I_Kv", "pA/pF", CARDEM_FIELD_WRITE, "I_Kv at the end of the step (outward positive)"},
    {"fb_I_K1", "pA/pF", CARDEM_FIELD_WRITE, "I_K1 at the end of the step"},
    {"fb_I_NaK", "pA/pF", CARDEM_FIELD_WRITE, "I_NaK at the end of the step"},
    {"fb_I_bNa", "pA/pF", CARDEM_FIELD_WRITE, "I_b,Na at the end of the step"},
    {"fb_I_ion", "pA/pF", CARDEM_FIELD_WRITE, "I_Kv + I_K1 + I_NaK + I_b,Na at the end of the step"},
};

enum { C_KV = 0, C_K1, C_NAK, C_BNA, C_ION, N_CURRENTS };
static const char *const current_fields[N_CURRENTS] = {"fb_I_Kv", "fb_I_K1", "fb_I_NaK", "fb_I_bNa", "fb_I_ion"};

enum { S_V = 0, S_R, S_S, N_STATES };
static const char *const state_names[N_STATES] = {"V", "r", "s"};
static const char *const state_units[N_STATES] = {"mV", "1", "1"};

typedef struct {
    double Cm_pF, g_Kv, g_K1, g_bNa, V_rev, B;
    double I_NaK_k; /* I_NaK_max Ko / (Ko + K_mK) Nai^1.5 / (Nai^1.5 + K_mNa^1.5), pA/pF */
    double E_K, E_Na;
} fb_consts;

typedef struct {
    const cardem_host *host;
    void *hctx;
    fb_consts k;
    double dt_max_ms;
    size_t n;
    size_t *cells;
    double *y[N_STATES];
    double *store;
    const double *I_stim, *I_gap;
    double *Vm, *Cm, *fibroblast;
    double *I_out[N_CURRENTS];
    int clamp;
    double V_clamp;
    double step_dt_ms;
} fb_inst;

static double r_inf(double V) { return 1.0 / (1.0 + exp(-(V + 20.0) / 11.0)); }
static double s_inf(double V) { return 1.0 / (1.0 + exp((V + 23.0) / 7.0)); }
static double tau_r(double V) { return 20.3 + 138.0 * exp(-pow((V + 20.0) / 25.9, 2)); }
static double tau_s(double V) { return 1574.0 + 5268.0 * exp(-pow((V + 23.0) / 22.7, 2)); }

/* The four currents (pA/pF) at V with gates r, s into I[C_KV..C_BNA] and
 * their sum into I[C_ION], which is also returned. */
static double fb_currents(const fb_consts *k, double V, double r, double s, double I[N_CURRENTS])
{
    const double dK = V - k->E_K;
    I[C_KV] = k->g_Kv * r * s * dK;
    const double a = 0.1 / (1.0 + exp(0.06 * (dK - 200.0)));
    const double b = (3.0 * exp(0.0002 * (dK + 100.0)) + exp(0.1 * (dK - 10.0))) / (1.0 + exp(-0.5 * dK));
    I[C_K1] = k->g_K1 * a / (a + b) * dK;
    I[C_NAK] = k->I_NaK_k * (V - k->V_rev) / (V - k->B);
    I[C_BNA] = k->g_bNa * (V - k->E_Na);
    I[C_ION] = I[C_KV] + I[C_K1] + I[C_NAK] + I[C_BNA];
    return I[C_ION];
}

static void fb_destroy(void *inst)
{
    fb_inst *in = inst;
    if (!in)
        return;
    free(in->store);
    free(in->cells);
    free(in);
}

static int fb_create(const cardem_module_ctx *ctx, void **out)
{
    const double *p = ctx->params;
    const cardem_host *host = ctx->host;
    *out = NULL;
    fb_consts k = {.Cm_pF = p[P_CM_PF], .g_Kv = p[P_G_KV], .g_K1 = p[P_G_K1], .g_bNa = p[P_G_BNA],
                   .V_rev = p[P_V_REV], .B = p[P_B]};
    const double RTF = 8.314472 * p[P_T_K] / 96.4853415; /* mV */
    k.E_K = RTF * log(p[P_KO] / p[P_KI]);
    k.E_Na = RTF * log(p[P_NAO] / p[P_NAI]);
    const double nai15 = pow(p[P_NAI], 1.5);
    k.I_NaK_k = p[P_I_NAK_MAX] * p[P_KO] / (p[P_KO] + p[P_K_MK]) * nai15 / (nai15 + pow(p[P_K_MNA], 1.5));
    if (!(p[P_V0] > k.B))
        return host->error(ctx->hctx, CARDEM_EINVAL, "V0 = %g mV must exceed B = %g mV (I_NaK divides by V - B)",
                           p[P_V0], k.B);

    /* Forward Euler on V: stable for dt below 2 / (largest dI_ion/dV); the
     * bound below, 1 / (g_Kv + g_K1 + g_bNa + I_NaK_k / 50 mV), keeps a
     * margin (the pump's slope is at most I_NaK_k (V_rev - B) / (V - B)^2). */
    const double dt_max = 1.0 / (k.g_Kv + k.g_K1 + k.g_bNa + k.I_NaK_k / 50.0);
    if (!(ctx->dt_ms > 0.0) || ctx->dt_ms > dt_max)
        return host->error(ctx->hctx, CARDEM_EUNSTABLE,
                           "dt_ms = %g outside (0, %.3g], the forward-Euler bound of V for these conductances; "
                           "set dt (or every) so that dt_ms <= %.3g",
                           ctx->dt_ms, dt_max, dt_max);

    fb_inst *in = calloc(1, sizeof *in);
    const size_t n_alloc = ctx->n_cells ? ctx->n_cells : 1;
    if (!in || !(in->cells = malloc(n_alloc * sizeof *in->cells)) ||
        !(in->store = malloc(n_alloc * N_STATES * sizeof *in->store))) {
        fb_destroy(in);
        return host->error(ctx->hctx, CARDEM_ENOMEM, "out of memory for %zu fibroblasts", ctx->n_cells);
    }
    in->host = host;
    in->hctx = ctx->hctx;
    in->k = k;
    in->dt_max_ms = dt_max;
    in->clamp = p[P_CLAMP] == 1.0;
    in->V_clamp = p[P_V_CLAMP];
    in->n = ctx->n_cells;
    if (in->n)
        memcpy(in->cells, ctx->cells, in->n * sizeof *in->cells);
    const double V0 = p[P_V0], y0[N_STATES] = {in->clamp ? in->V_clamp : V0, r_inf(V0), s_inf(V0)};
    for (int s = 0; s < N_STATES; s++) {
        in->y[s] = in->store + (size_t)s * n_alloc;
        for (size_t c = 0; c < in->n; c++)
            in->y[s][c] = y0[s];
    }
    *out = in;
    return CARDEM_OK;
}

static int fb_init(void *inst)
{
    fb_inst *in = inst;
    in->I_stim = in->host->field_in(in->hctx, "I_stim");
    in->I_gap = in->host->field_in(in->hctx, "I_gap");
    in->Vm = in->host->field_out(in->hctx, "Vm");
    in->Cm = in->host->field_out(in->hctx, "Cm");
    in->fibroblast = in->host->field_out(in->hctx, "fibroblast");
    int ok = in->I_stim && in->Vm && in->Cm && in->fibroblast;
    for (int j = 0; j < N_CURRENTS; j++)
        ok = (in->I_out[j] = in->host->field_out(in->hctx, current_fields[j])) && ok;
    if (!ok) {
        in->Vm = NULL;
        return CARDEM_ELINK;
    }
    for (size_t k = 0; k < in->n; k++) {
        const size_t c = in->cells[k];
        double I[N_CURRENTS];
        fb_currents(&in->k, in->y[S_V][k], in->y[S_R][k], in->y[S_S][k], I);
        in->Vm[c] = in->y[S_V][k];
        in->Cm[c] = in->k.Cm_pF;
        in->fibroblast[c] = 1.0;
        for (int j = 0; j < N_CURRENTS; j++)
            in->I_out[j][c] = I[j];
    }
    return CARDEM_OK;
}

static void fb_range(void *arg, size_t begin, size_t end)
{
    fb_inst *in = arg;
    const fb_consts *k = &in->k;
    const double dt = in->step_dt_ms;
    for (size_t i = begin; i < end; i++) {
        const size_t c = in->cells[i];
        const double V = in->y[S_V][i], r = in->y[S_R][i], s = in->y[S_S][i];
        const double I_in = in->I_stim[c] + (in->I_gap ? in->I_gap[c] : 0.0); /* pA, depolarising */
        double I[N_CURRENTS];
        const double dVdt = -fb_currents(k, V, r, s, I) + I_in / k->Cm_pF;
        const double ri = r_inf(V), si = s_inf(V);
        in->y[S_R][i] = ri + (r - ri) * exp(-dt / tau_r(V)); /* Rush-Larsen */
        in->y[S_S][i] = si + (s - si) * exp(-dt / tau_s(V));
        in->y[S_V][i] = in->clamp ? in->V_clamp : V + dt * dVdt;
        in->Vm[c] = in->y[S_V][i];
        fb_currents(k, in->y[S_V][i], in->y[S_R][i], in->y[S_S][i], I); /* the currents of the new state */
        for (int j = 0; j < N_CURRENTS; j++)
            in->I_out[j][c] = I[j];
    }
}

static int fb_step(void *inst, double t_ms, double dt_ms)
{
    fb_inst *in = inst;
    if (!in->Vm)
        return in->host->error(in->hctx, CARDEM_ESTATE, "step before init; the core must call init");
    if (!(dt_ms > 0.0) || dt_ms > in->dt_max_ms)
        return in->host->error(in->hctx, CARDEM_EUNSTABLE, "step dt_ms = %g outside (0, %.3g]", dt_ms,
                               in->dt_max_ms);
    in->step_dt_ms = dt_ms;
    int rc = in->host->parallel_for(in->hctx, in->n, fb_range, in);
    if (rc != CARDEM_OK)
        return rc;
    for (size_t i = 0; i < in->n; i++)
        if (!(fabs(in->y[S_V][i]) < 500.0) || !(in->y[S_V][i] > in->k.B))
            return in->host->error(in->hctx, CARDEM_ENUMERIC,
                                   "V = %g mV in cell %zu at t = %g ms; lower dt_ms or check I_stim/I_gap (pA)",
                                   in->y[S_V][i], in->cells[i], t_ms + dt_ms);
    return CARDEM_OK;
}

static size_t fb_states(void *inst, cardem_state_array *out)
{
    fb_inst *in = inst;
    if (out)
        for (int s = 0; s < N_STATES; s++)
            out[s] = (cardem_state_array){state_names[s], state_units[s], in->y[s], in->n, 1};
    return N_STATES;
}

/* The gates r and s are fractions of channels, [0, 1]; V has no range
 * (ABI 1.4: the core checks the ranges where it checks for NaN). */
static int fb_state_range(void *inst, size_t a, double *min_value, double *max_value)
{
    (void)inst;
    if (a == S_V)
        return 0;
    *min_value = 0.0;
    *max_value = 1.0;
    return 1;
}

static int fb_restored(void *inst)
{
    return fb_init(inst); /* republish Vm and Cm from the restored V */
}

static const cardem_module_desc fb_desc = {
    .abi_major = CARDEM_ABI_MAJOR,
    .abi_minor = CARDEM_ABI_MINOR,
    .name = "fibroblast_maccannell2007",
    .version = "0.2.0",
    .stage = CARDEM_STAGE_IONIC,
    .summary = "MacCannell et al. 2007 active fibroblast: I_Kv (r, s), I_K1, I_NaK, I_b,Na; 3 states, own Cm",
    .reference = "MacCannell KA, Bien H, Reichelt ME, Zhou L, Giles WR. Biophys J 92:4121-4132 (2007)",
    .params = params,
    .n_params = P_COUNT,
    .fields = fields,
    .n_fields = CARDEM_COUNT(fields),
    .ops = {.create = fb_create, .init = fb_init, .step = fb_step, .states = fb_states,
            .restored = fb_restored, .destroy = fb_destroy},
    .state_range = fb_state_range,
};

CARDEM_MODULE_DEFINE(fb_desc)
