/* host.c — the function table the core hands to modules. */
#include <omp.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "sim_impl.h"
#include "tissue.h"

size_t cdm_sim_field_id(const cdm_sim *sim, const char *name)
{
    for (size_t i = 0; i < sim->n_fields; i++)
        if (strcmp(sim->fields[i].name, name) == 0)
            return i;
    return SIZE_MAX;
}

static void host_log(void *hctx, cardem_log_level level, const char *fmt, ...)
{
    cdm_instance *in = hctx;
    if (level > CARDEM_LOG_INFO && !in->sim->opt.verbose)
        return;
    if (level == CARDEM_LOG_INFO && in->sim->opt.quiet)
        return;
    static const char *names[] = {"error", "warning", "info", "debug"};
    char msg[1024];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    fprintf(stderr, "cardem: %s: %s: %s\n", in->name, names[level <= CARDEM_LOG_DEBUG ? level : 3], msg);
}

static int host_error(void *hctx, int status, const char *fmt, ...)
{
    cdm_instance *in = hctx;
    char msg[900];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    int st = status ? status : CARDEM_EINVAL; /* an error is never success */
    cdm_err_at(in->sim->err, st, in->spec->mark, "%s: %s", in->name, msg);
    return st;
}

static const cardem_field_decl *declared(const cdm_instance *in, const char *name, size_t *k)
{
    const cardem_module_desc *d = in->mod.desc;
    for (size_t i = 0; i < d->n_fields; i++)
        if (strcmp(d->fields[i].name, name) == 0) {
            *k = i;
            return &d->fields[i];
        }
    return NULL;
}

static const double *host_field_in(void *hctx, const char *name)
{
    cdm_instance *in = hctx;
    size_t k;
    const cardem_field_decl *f = declared(in, name, &k);
    if (!f) {
        host_error(hctx, CARDEM_ELINK, "asked for field '%s' it did not declare (a bug in the module)", name);
        return NULL;
    }
    return in->sim->fields[in->field_ids[k]].data;
}

static double *host_field_out(void *hctx, const char *name)
{
    cdm_instance *in = hctx;
    size_t k;
    const cardem_field_decl *f = declared(in, name, &k);
    if (!f || f->access != CARDEM_FIELD_WRITE) {
        host_error(hctx, CARDEM_ELINK, "asked to write field '%s' it did not declare as written (a bug in the module)",
                   name);
        return NULL;
    }
    return in->sim->fields[in->field_ids[k]].data;
}

static long host_field_writers(void *hctx, const char *name)
{
    cdm_instance *in = hctx;
    size_t k;
    const cardem_field_decl *f = declared(in, name, &k);
    if (!f || f->access == CARDEM_FIELD_WRITE)
        return host_error(hctx, CARDEM_ELINK,
                          "asked who writes field '%s', which it did not declare as read (a bug in the module)",
                          name);
    return (long)in->field_writers[k];
}

static int host_cost(void *hctx, double wall_s, long every_steps)
{
    cdm_instance *in = hctx;
    if (!in->in_step)
        return host_error(hctx, CARDEM_EINVAL, "reported a cost outside its step op (a bug in the module)");
    if (!(wall_s >= 0.0) || every_steps < 0)
        return host_error(hctx, CARDEM_EINVAL,
                          "reported a cost of %g s every %ld steps: needs a time >= 0 and a period >= 0 (a bug in "
                          "the module)",
                          wall_s, every_steps);
    if (every_steps == 0) {
        in->cost_once_s += wall_s;
        return 0;
    }
    for (size_t k = 0; k < CDM_COST_PERIODS; k++)
        if (in->cost_periodic[k].every_steps == every_steps || in->cost_periodic[k].events == 0) {
            in->cost_periodic[k].every_steps = every_steps;
            in->cost_periodic[k].wall_s += wall_s;
            in->cost_periodic[k].events++;
            return 0;
        }
    return 0; /* more periods than kept: this one stays in the linear part */
}

/* Static contiguous split: chunk boundaries depend only on n and the thread
 * count, and a body that is cell-wise gives the same bits on any split. */
static int host_parallel_for(void *hctx, size_t n, cardem_range_fn fn, void *arg)
{
    cdm_instance *in = hctx;
    int nt = in->sim->threads;
    if (nt <= 1 || n < (size_t)nt * 64) { /* module.h: parallel_for */
        if (n)
            fn(arg, 0, n);
        return 0;
    }
#pragma omp parallel num_threads(nt)
    {
        size_t t = (size_t)omp_get_thread_num(), T = (size_t)omp_get_num_threads();
        size_t b = n * t / T, e = n * (t + 1) / T;
        if (b < e)
            fn(arg, b, e);
    }
    return 0;
}

static const cardem_tissue *host_tissue(void *hctx)
{
    cdm_instance *in = hctx;
    return cdm_tissue_view(in->sim->tissue);
}

static const cardem_graph *host_graph(void *hctx)
{
    cdm_instance *in = hctx;
    if (!in->sim->graph)
        host_error(hctx, CARDEM_ELINK,
                   "needs the neighbour graph, which no mechanics module publishes; add static_grid (or dem) "
                   "to stages.mechanics");
    return in->sim->graph;
}

static int host_publish_graph(void *hctx, const cardem_graph *g)
{
    cdm_instance *in = hctx;
    cdm_sim *sim = in->sim;
    if (in->mod.desc->stage != CARDEM_STAGE_MECHANICS)
        return host_error(hctx, CARDEM_ELINK, "published a neighbour graph, which only mechanics modules may (a bug "
                                              "in the module)");
    if (sim->graph_owner && sim->graph_owner != in)
        return host_error(hctx, CARDEM_ELINK, "publishes a neighbour graph, but %s already does; keep one mechanics "
                                              "module that owns the graph",
                          sim->graph_owner->name);
    if (!g || g->n_cells != sim->n_cells || !g->offsets || (g->offsets[g->n_cells] && !g->neighbours))
        return host_error(hctx, CARDEM_EINVAL, "published a graph that does not cover the %zu cells (a bug in the "
                                               "module)",
                          sim->n_cells);
    sim->graph = g;
    sim->graph_owner = in;
    return 0;
}

void cdm_host_init(cdm_sim *sim)
{
    cardem_host *h = &sim->host;
    memset(h, 0, sizeof *h);
    h->abi_major = CARDEM_ABI_MAJOR;
    h->abi_minor = CARDEM_ABI_MINOR;
    h->size = sizeof *h;
    h->log = host_log;
    h->error = host_error;
    h->field_in = host_field_in;
    h->field_out = host_field_out;
    h->parallel_for = host_parallel_for;
    h->tissue = host_tissue;
    h->graph = host_graph;
    h->publish_graph = host_publish_graph;
    h->field_writers = host_field_writers;
    h->cost = host_cost;
}
