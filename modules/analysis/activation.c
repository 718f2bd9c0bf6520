/* activation — local activation times: every upward crossing of a
 * threshold by Vm, linearly interpolated between steps,
 *
 *     t* = t_n + dt (V_th - V_n) / (V_{n+1} - V_n)
 *
 * (docs/models/tissue.md; Niederer SA et al. Phil Trans R Soc A 369:4331
 * (2011) use 0 mV). Per
 * cell it keeps the first and the last crossing at or after t_start_ms and
 * how many there were: enough for activation maps, conduction velocity,
 * cycle length and re-entry detection. The core writes the arrays to
 * /analysis/activation/ at the end of the run. */
#include <cardem/module.h>

#include <math.h>
#include <stdlib.h>

enum { P_THRESHOLD, P_T_START, P_COUNT };

static const cardem_param_decl params[P_COUNT] = {
    [P_THRESHOLD] = {"threshold_mV", CARDEM_PARAM_REAL, -20.0, "mV", -100.0, 100.0,
                     "activation threshold (upward crossing); -20 mV sits below every overshoot of the study's cells",
                     NULL},
    [P_T_START] = {"t_start_ms", CARDEM_PARAM_REAL, 0.0, "ms", 0.0, 1e9,
                   "ignore crossings before this time (e.g. the S2 time when looking for re-entry)", NULL},
};

static const cardem_field_decl fields[] = {
    {"Vm", "mV", CARDEM_FIELD_READ, "membrane potential"},
};

enum { S_VPREV, S_FIRST, S_LAST, S_COUNT, S_N };

typedef struct {
    const cardem_host *host;
    void *hctx;
    size_t n;
    const size_t *cells;
    double threshold_mV, t_start_ms;
    const double *Vm_mV;
    double *s[S_N]; /* V_prev (mV), t_first (ms), t_last (ms), count (1) */
    double t_ms, dt_ms; /* of the step being processed, for the range body */
} act_inst;

static void act_destroy(void *inst)
{
    act_inst *a = inst;
    if (!a)
        return;
    for (int i = 0; i < S_N; i++)
        free(a->s[i]);
    free(a);
}

static int act_create(const cardem_module_ctx *ctx, void **out)
{
    act_inst *a = calloc(1, sizeof *a);
    if (!a)
        return ctx->host->error(ctx->hctx, CARDEM_ENOMEM, "out of memory");
    a->host = ctx->host;
    a->hctx = ctx->hctx;
    a->n = ctx->n_cells;
    a->cells = ctx->cells;
    a->threshold_mV = ctx->params[P_THRESHOLD];
    a->t_start_ms = ctx->params[P_T_START];
    for (int i = 0; i < S_N; i++)
        if (!(a->s[i] = malloc((a->n ? a->n : 1) * sizeof(double)))) {
            act_destroy(a);
            return ctx->host->error(ctx->hctx, CARDEM_ENOMEM, "out of memory for %zu cells", ctx->n_cells);
        }
    for (size_t k = 0; k < a->n; k++) {
        a->s[S_FIRST][k] = NAN;
        a->s[S_LAST][k] = NAN;
        a->s[S_COUNT][k] = 0.0;
    }
    *out = a;
    return CARDEM_OK;
}

static int act_init(void *inst)
{
    act_inst *a = inst;
    if (!(a->Vm_mV = a->host->field_in(a->hctx, "Vm")))
        return CARDEM_ELINK;
    for (size_t k = 0; k < a->n; k++)
        a->s[S_VPREV][k] = a->Vm_mV[a->cells[k]];
    return CARDEM_OK;
}

static void act_range(void *arg, size_t begin, size_t end)
{
    act_inst *a = arg;
    const double th = a->threshold_mV, t = a->t_ms, dt = a->dt_ms;
    double *vp = a->s[S_VPREV], *first = a->s[S_FIRST], *last = a->s[S_LAST], *count = a->s[S_COUNT];
    for (size_t k = begin; k < end; k++) {
        double v1 = a->Vm_mV[a->cells[k]], v0 = vp[k];
        if (v0 < th && v1 >= th) {
            double ts = t + dt * (th - v0) / (v1 - v0);
            if (ts >= a->t_start_ms) {
                if (count[k] == 0.0)
                    first[k] = ts;
                last[k] = ts;
                count[k] += 1.0;
            }
        }
        vp[k] = v1;
    }
}

/* Runs after the physical stages: Vm is V(t + dt), V_prev is V(t). */
static int act_step(void *inst, double t_ms, double dt_ms)
{
    act_inst *a = inst;
    a->t_ms = t_ms;
    a->dt_ms = dt_ms;
    return a->host->parallel_for(a->hctx, a->n, act_range, a);
}

static size_t act_states(void *inst, cardem_state_array *out)
{
    act_inst *a = inst;
    if (out) {
        out[0] = (cardem_state_array){"V_prev", "mV", a->s[S_VPREV], a->n, 1};
        out[1] = (cardem_state_array){"t_first_ms", "ms", a->s[S_FIRST], a->n, 1};
        out[2] = (cardem_state_array){"t_last_ms", "ms", a->s[S_LAST], a->n, 1};
        out[3] = (cardem_state_array){"count", "1", a->s[S_COUNT], a->n, 1};
    }
    return S_N;
}

static const cardem_module_desc act_desc = {
    .abi_major = CARDEM_ABI_MAJOR,
    .abi_minor = CARDEM_ABI_MINOR,
    .name = "activation",
    .version = "1.0.0",
    .stage = CARDEM_STAGE_ANALYSIS,
    .summary = "activation times: first and last interpolated upward threshold crossing of Vm per cell, and count",
    .reference = "Niederer SA, et al. (2011) Phil Trans R Soc A 369:4331 (activation time: interpolated crossing)",
    .params = params,
    .n_params = P_COUNT,
    .fields = fields,
    .n_fields = CARDEM_COUNT(fields),
    .ops = {.create = act_create, .init = act_init, .step = act_step, .states = act_states, .destroy = act_destroy},
};

CARDEM_MODULE_DEFINE(act_desc)
