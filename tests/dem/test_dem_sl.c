/* test_dem_sl — myofilament-stage test module for tests/dem: every cell at
 * SL_um except one cell, whose SL goes linearly from SL_um at t = 0 to
 * cell_SL_um at t = ramp_ms and stays there. */
#include <cardem/module.h>

#include <stdlib.h>

enum { P_SL, P_CELL, P_CELL_SL, P_RAMP, P_COUNT };

static const cardem_param_decl params[P_COUNT] = {
    [P_SL] = {"SL_um", CARDEM_PARAM_REAL, 1.9, "um", 0.5, 5.0, "sarcomere length of every cell", NULL},
    [P_CELL] = {"cell", CARDEM_PARAM_INT, -1.0, "1", -1.0, 1e9, "the one other cell (-1: none)", NULL},
    [P_CELL_SL] = {"cell_SL_um", CARDEM_PARAM_REAL, 1.9, "um", 0.1, 10.0, "its SL after the ramp", NULL},
    [P_RAMP] = {"ramp_ms", CARDEM_PARAM_REAL, 1.0, "ms", 0.0, 1e6, "duration of its ramp", NULL},
};

static const cardem_field_decl fields[] = {
    {"SL", "um", CARDEM_FIELD_WRITE, "prescribed sarcomere length"},
};

typedef struct {
    size_t n;
    const size_t *cells;
    double v[P_COUNT];
    double *SL;
    const cardem_host *host;
    void *hctx;
} tds;

static int tds_create(const cardem_module_ctx *ctx, void **out)
{
    tds *s = calloc(1, sizeof *s);
    if (!s)
        return CARDEM_ENOMEM;
    s->host = ctx->host;
    s->hctx = ctx->hctx;
    s->n = ctx->n_cells;
    s->cells = ctx->cells;
    for (int k = 0; k < P_COUNT; k++)
        s->v[k] = ctx->params[k];
    *out = s;
    return CARDEM_OK;
}

static void tds_set(tds *s, double t)
{
    double f = s->v[P_RAMP] > 0 ? t / s->v[P_RAMP] : 1.0;
    if (f > 1.0)
        f = 1.0;
    for (size_t k = 0; k < s->n; k++) {
        size_t c = s->cells[k];
        s->SL[c] = s->v[P_SL];
        if ((double)c == s->v[P_CELL])
            s->SL[c] = s->v[P_SL] + f * (s->v[P_CELL_SL] - s->v[P_SL]);
    }
}

static int tds_init(void *inst)
{
    tds *s = inst;
    if (!(s->SL = s->host->field_out(s->hctx, "SL")))
        return CARDEM_ELINK;
    tds_set(s, 0.0);
    return CARDEM_OK;
}

static int tds_step(void *inst, double t_ms, double dt_ms)
{
    tds_set(inst, t_ms + dt_ms);
    return CARDEM_OK;
}

static size_t tds_states(void *inst, cardem_state_array *out)
{
    (void)inst;
    (void)out;
    return 0;
}

static void tds_destroy(void *inst)
{
    free(inst);
}

static const cardem_module_desc desc = {
    .abi_major = CARDEM_ABI_MAJOR,
    .abi_minor = CARDEM_ABI_MINOR,
    .name = "test_dem_sl",
    .version = "0.0.1",
    .stage = CARDEM_STAGE_MYOFILAMENT,
    .summary = "test: uniform SL, one cell ramped to another SL",
    .reference = "tests/dem",
    .params = params,
    .n_params = P_COUNT,
    .fields = fields,
    .n_fields = CARDEM_COUNT(fields),
    .ops = {.create = tds_create, .init = tds_init, .step = tds_step, .states = tds_states, .destroy = tds_destroy},
};

CARDEM_MODULE_DEFINE(desc)
