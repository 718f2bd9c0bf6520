/* static_grid — the mechanics stage of the electrical-only cases: the
 * tissue stays where the core laid it out. It publishes the neighbour
 * graph of the bonding rule (cells joined by at least one particle bond,
 * Brocklehurst et al. 2017 sections 2.2.2 and 2.3) — the same network the
 * DEM starts from, so E and M run on one tissue — and writes the cell
 * positions and a zero `strain` (the field the sac reads; unlike dem it
 * writes no `fibre_strain`). */
#include <cardem/module.h>

#include <stdlib.h>

static const cardem_field_decl fields[] = {
    {"x", "um", CARDEM_FIELD_WRITE, "cell centre x (the layout's, no motion)"},
    {"y", "um", CARDEM_FIELD_WRITE, "cell centre y (the layout's, no motion)"},
    {"strain", "1", CARDEM_FIELD_WRITE, "the strain the sac reads, zero: the static grid does not move"},
};

typedef struct {
    const cardem_host *host;
    void *hctx;
    size_t n;
    const size_t *cells;
    const cardem_tissue *tissue;
} sg_inst;

static void sg_destroy(void *inst)
{
    free(inst);
}

static int sg_create(const cardem_module_ctx *ctx, void **out)
{
    const cardem_tissue *t = ctx->host->tissue(ctx->hctx);
    if (ctx->n_cells != ctx->n_cells_total)
        return ctx->host->error(ctx->hctx, CARDEM_EINVAL,
                                "covers %zu of the %zu cells; the tissue's mechanics must cover all cells "
                                "(remove its population)",
                                ctx->n_cells, ctx->n_cells_total);
    sg_inst *s = calloc(1, sizeof *s);
    if (!s)
        return ctx->host->error(ctx->hctx, CARDEM_ENOMEM, "out of memory");
    s->host = ctx->host;
    s->hctx = ctx->hctx;
    s->n = ctx->n_cells;
    s->cells = ctx->cells;
    s->tissue = t;
    /* Published in create, so that coupling modules find it in init. */
    int rc = ctx->host->publish_graph(ctx->hctx, t->bond_graph);
    if (rc) {
        free(s);
        return rc;
    }
    *out = s;
    return CARDEM_OK;
}

static int sg_init(void *inst)
{
    sg_inst *s = inst;
    double *x = s->host->field_out(s->hctx, "x"), *y = s->host->field_out(s->hctx, "y");
    double *sac_strain = s->host->field_out(s->hctx, "strain");
    if (!x || !y || !sac_strain)
        return CARDEM_ELINK;
    for (size_t k = 0; k < s->n; k++) {
        size_t c = s->cells[k];
        x[c] = s->tissue->x_um[c];
        y[c] = s->tissue->y_um[c];
        sac_strain[c] = 0.0;
    }
    return CARDEM_OK;
}

static int sg_step(void *inst, double t_ms, double dt_ms)
{
    (void)inst;
    (void)t_ms;
    (void)dt_ms;
    return CARDEM_OK; /* nothing moves */
}

static size_t sg_states(void *inst, cardem_state_array *out)
{
    (void)inst;
    (void)out;
    return 0; /* positions follow from the layout */
}

static const cardem_module_desc sg_desc = {
    .abi_major = CARDEM_ABI_MAJOR,
    .abi_minor = CARDEM_ABI_MINOR,
    .name = "static_grid",
    .version = "1.0.0",
    .stage = CARDEM_STAGE_MECHANICS,
    .summary = "tissue without motion: publishes the bonding-rule neighbour graph, the cell positions, zero strain",
    .reference = "Brocklehurst P, et al. (2017) sections 2.2.2, 2.3 (neighbours: cells joined by a DEM contact)",
    .params = NULL,
    .n_params = 0,
    .fields = fields,
    .n_fields = CARDEM_COUNT(fields),
    .ops = {.create = sg_create, .init = sg_init, .step = sg_step, .states = sg_states, .destroy = sg_destroy},
};

CARDEM_MODULE_DEFINE(sg_desc)
