/* output_layout.c — what a run's output file holds and where (the layout
 * of docs/output-format.md): /meta (the run resolved: instances,
 * populations, stimuli and their pulses), /tissue, the probes' and
 * snapshots' datasets, /analysis. run.c decides when; core/output.c does
 * the HDF5. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "output_layout.h"
#include "selector.h"
#include "tissue.h"

#ifndef CARDEM_VERSION
#define CARDEM_VERSION "unknown"
#endif
#ifndef CARDEM_GIT_REVISION
#define CARDEM_GIT_REVISION "unknown"
#endif

static int write_tissue(cdm_sim *sim);

/* The key of instance k under /meta/modules and /analysis:
 * "<stage>:<module>", "@<population>" appended when it runs on a
 * population, and "#<n>" for the n-th (n >= 2) instance of the same stage,
 * module and population (two analysis instances of one module on all
 * cells, say). */
void cdm_instance_key(const cdm_sim *sim, size_t k, char *buf, size_t len)
{
    const cdm_instance_spec *s = sim->inst[k].spec;
    size_t same = 1;
    for (size_t j = 0; j < k; j++) {
        const cdm_instance_spec *o = sim->inst[j].spec;
        same += o->stage == s->stage && strcmp(o->module, s->module) == 0 &&
                (o->population && s->population ? strcmp(o->population, s->population) == 0
                                                : !o->population && !s->population);
    }
    int n = snprintf(buf, len, "%s:%s%s%s", cdm_stage_name(s->stage), sim->inst[k].mod.desc->name,
                     s->population ? "@" : "", s->population ? s->population : "");
    if (same > 1 && n > 0 && (size_t)n < len)
        snprintf(buf + n, len - (size_t)n, "#%zu", same);
}

/* <group>/cell_ranges (the cells as merged half-open ranges) and the
 * attribute n_cells. */
static int write_cell_set(cdm_output *o, const char *group, const size_t *cells, size_t n)
{
    int64_t *r = NULL;
    size_t rows = 0;
    if (cdm_cell_ranges(cells, n, &r, &rows))
        return CARDEM_ENOMEM;
    char path[400];
    snprintf(path, sizeof path, "%s/cell_ranges", group);
    int rc = cdm_output_write_int64_rows(o, path, r, rows, 2, "1");
    free(r);
    return rc | cdm_output_attr_int64(o, group, "n_cells", (long long)n);
}

/* /meta/populations/<name>: the cells of every population. */
static int write_populations(cdm_sim *sim)
{
    const cdm_pipeline *p = sim->p;
    int rc = 0;
    for (size_t i = 0; i < p->n_pops && !rc; i++) {
        size_t *cells = NULL, n = 0;
        cdm_err e = {0};
        if ((rc = cdm_select_cells(p, sim->tissue, &p->pops[i].sel, &cells, &n, &e)))
            break;
        char g[300];
        snprintf(g, sizeof g, "/meta/populations/%s", p->pops[i].name);
        rc = write_cell_set(sim->out, g, cells, n);
        free(cells);
    }
    return rc;
}

/* /meta/stimuli/<name>: the pipeline's settings, the cells reached and
 * every pulse that starts before the run's end, from the schedule the run
 * applies (cdm_stimulus_pulse), the whole of it also on a restored run. */
static int write_stimuli(cdm_sim *sim)
{
    const cdm_pipeline *p = sim->p;
    cdm_output *o = sim->out;
    int rc = 0;
    for (size_t i = 0; i < sim->n_stim && !rc; i++) {
        const cdm_stimulus_spec *s = sim->stim[i].spec;
        char g[300], path[400];
        snprintf(g, sizeof g, "/meta/stimuli/%s", s->name);
        rc = write_cell_set(o, g, sim->stim[i].cells, sim->stim[i].n_cells);
        rc |= cdm_output_attr_double(o, g, "amplitude_nA", s->amplitude_nA);
        rc |= cdm_output_attr_double(o, g, "start_ms", s->start_ms);
        rc |= cdm_output_attr_double(o, g, "period_ms", s->period_ms);
        rc |= cdm_output_attr_int64(o, g, "count", s->count);
        rc |= cdm_output_attr_double(o, g, "duration_ms", s->duration_ms);
        if (s->population)
            rc |= cdm_output_attr_string(o, g, "population", s->population);
        long n = cdm_stimulus_pulses_before(s, p->duration_ms, p->dt_ms);
        double *v = malloc((size_t)(n ? 2 * n : 2) * sizeof *v);
        if (!v)
            return CARDEM_ENOMEM;
        for (long k = 0; k < n; k++)
            cdm_stimulus_pulse(s, k, &v[k], &v[n + k]);
        snprintf(path, sizeof path, "%s/pulse_start_ms", g);
        rc |= cdm_output_write_array(o, path, v, (size_t)n, "ms");
        snprintf(path, sizeof path, "%s/pulse_duration_ms", g);
        rc |= cdm_output_write_array(o, path, v + n, (size_t)n, "ms");
        free(v);
    }
    return rc;
}

int cdm_output_meta(cdm_sim *sim)
{
    cdm_output *o = sim->out;
    const cdm_pipeline *p = sim->p;
    char buf[64];
    time_t now = time(NULL);
    strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", gmtime(&now));
    int rc = cdm_output_attr_string(o, "/meta", "format_version", CDM_OUTPUT_FORMAT_VERSION);
    rc |= cdm_output_attr_string(o, "/meta", "cardem_version", CARDEM_VERSION);
    rc |= cdm_output_attr_string(o, "/meta", "git_revision", CARDEM_GIT_REVISION);
    snprintf(buf + 32, 32, "%d.%d", CARDEM_ABI_MAJOR, CARDEM_ABI_MINOR);
    rc |= cdm_output_attr_string(o, "/meta", "abi", buf + 32);
    buf[31] = '\0';
    rc |= cdm_output_attr_string(o, "/meta", "created_utc", buf);
    rc |= cdm_output_attr_string(o, "/meta", "pipeline_path", p->path);
    rc |= cdm_output_attr_double(o, "/meta", "dt_ms", p->dt_ms);
    rc |= cdm_output_attr_double(o, "/meta", "duration_ms", p->duration_ms);
    rc |= cdm_output_attr_double(o, "/meta", "n_cells", (double)sim->n_cells);
    rc |= cdm_output_attr_double(o, "/meta", "threads", sim->threads);
    rc |= cdm_output_attr_double(o, "/meta", "start_step", (double)sim->start_step);
    rc |= cdm_output_write_text(o, "/meta/pipeline_text", p->text);
    size_t len = 1;
    for (size_t i = 0; i < p->n_overrides; i++)
        len += strlen(p->overrides[i]) + 1;
    char *ov = calloc(len, 1);
    for (size_t i = 0; ov && i < p->n_overrides; i++) {
        strcat(ov, p->overrides[i]);
        strcat(ov, "\n");
    }
    rc |= cdm_output_write_text(o, "/meta/overrides", ov ? ov : "");
    free(ov);
    for (size_t k = 0; k < sim->n_inst; k++) {
        const cdm_instance *in = &sim->inst[k];
        const cardem_module_desc *d = in->mod.desc;
        char g[256];
        memcpy(g, "/meta/modules/", 14);
        cdm_instance_key(sim, k, g + 14, sizeof g - 14);
        rc |= cdm_output_attr_string(o, g, "module", d->name);
        rc |= cdm_output_attr_string(o, g, "version", d->version);
        rc |= cdm_output_attr_string(o, g, "stage", cdm_stage_name(d->stage));
        rc |= cdm_output_attr_string(o, g, "reference", d->reference);
        rc |= cdm_output_attr_string(o, g, "path", in->mod.path);
        rc |= cdm_output_attr_double(o, g, "every", (double)in->spec->every);
        rc |= cdm_output_attr_double(o, g, "dt_ms", p->dt_ms * (double)in->spec->every);
        rc |= cdm_output_attr_string(o, g, "population", in->spec->population ? in->spec->population : "all");
        rc |= write_cell_set(o, g, in->cells, in->n_cells);
        char pg[300];
        snprintf(pg, sizeof pg, "%s/params", g);
        for (size_t i = 0; i < d->n_params; i++)
            rc |= cdm_output_attr_double(o, pg, d->params[i].name, in->params[i]);
    }
    rc |= write_populations(sim);
    rc |= write_stimuli(sim);
    rc |= write_tissue(sim);
    return rc ? CARDEM_EIO : 0;
}

/* /tissue: the layout (centres, fibre and row of each cell, fibre offsets)
 * and the bonding-rule graph's degrees, enough to draw and analyse. */
static int write_tissue(cdm_sim *sim)
{
    cdm_output *o = sim->out;
    const cardem_tissue *t = cdm_tissue_view(sim->tissue);
    const cardem_graph *g = cdm_tissue_graph(sim->tissue);
    size_t N = sim->n_cells;
    int rc = cdm_output_attr_string(o, "/tissue", "layout", cdm_layout_name(t->layout));
    rc |= cdm_output_attr_double(o, "/tissue", "cells_x", (double)t->cells_x);
    rc |= cdm_output_attr_double(o, "/tissue", "cells_y", (double)t->cells_y);
    rc |= cdm_output_attr_double(o, "/tissue", "cell_length_um", t->cell_length_um);
    rc |= cdm_output_attr_double(o, "/tissue", "cell_width_um", t->cell_width_um);
    rc |= cdm_output_attr_double(o, "/tissue", "particles_per_cell", (double)t->particles_per_cell);
    rc |= cdm_output_attr_double(o, "/tissue", "particle_radius_um", t->particle_radius_um);
    rc |= cdm_output_attr_double(o, "/tissue", "bond_gap_r", t->bond_gap_factor);
    rc |= cdm_output_attr_double(o, "/tissue", "n_bonds", (double)t->n_bonds);
    rc |= cdm_output_attr_double(o, "/tissue", "max_degree", (double)g->max_degree);
    rc |= cdm_output_write_array(o, "/tissue/x_um", sim->x_um, N, "um");
    rc |= cdm_output_write_array(o, "/tissue/y_um", sim->y_um, N, "um");
    rc |= cdm_output_write_array(o, "/tissue/fibre_offset_um", t->fibre_offset_um, t->cells_x, "um");
    double *v = malloc((N ? N : 1) * sizeof *v);
    if (!v)
        return CARDEM_ENOMEM;
    for (size_t c = 0; c < N; c++)
        v[c] = (double)(c % t->cells_x);
    rc |= cdm_output_write_array(o, "/tissue/fibre", v, N, "1");
    for (size_t c = 0; c < N; c++)
        v[c] = (double)(c / t->cells_x);
    rc |= cdm_output_write_array(o, "/tissue/row", v, N, "1");
    for (size_t c = 0; c < N; c++)
        v[c] = (double)(g->offsets[c + 1] - g->offsets[c]);
    rc |= cdm_output_write_array(o, "/tissue/degree", v, N, "1");
    free(v);
    return rc;
}

/* /analysis/<module>[@<population>]/<state>: what analysis modules found,
 * per cell over the whole tissue (NaN outside the population), written at
 * the end of the run, also of one stopped early. */
int cdm_output_analysis(cdm_sim *sim)
{
    int rc = 0;
    double *v = NULL;
    for (size_t k = 0; k < sim->n_inst && !rc; k++) {
        const cdm_instance *in = &sim->inst[k];
        if (in->mod.desc->stage != CARDEM_STAGE_ANALYSIS)
            continue;
        if (!v && !(v = malloc(sim->n_cells * sizeof *v)))
            return CARDEM_ENOMEM;
        char key[240], g[256];
        cdm_instance_key(sim, k, key, sizeof key);
        snprintf(g, sizeof g, "/analysis/%s", strchr(key, ':') + 1);
        int again = cdm_output_exists(sim->out, g); /* written at an earlier flush: arrays in place, params kept */
        for (size_t i = 0; i < in->n_states && !rc; i++) {
            const cardem_state_array *sa = &in->states[i];
            char path[400];
            snprintf(path, sizeof path, "%s/%s", g, sa->name);
            if (sa->per_cell && sa->length == in->n_cells) {
                for (size_t c = 0; c < sim->n_cells; c++)
                    v[c] = NAN;
                for (size_t c = 0; c < in->n_cells; c++)
                    v[in->cells[c]] = sa->data[c];
                rc = cdm_output_write_array(sim->out, path, v, sim->n_cells, sa->unit);
            } else {
                rc = cdm_output_write_array(sim->out, path, sa->data, sa->length, sa->unit);
            }
        }
        const cardem_module_desc *d = in->mod.desc;
        for (size_t i = 0; i < d->n_params && !rc && !again; i++)
            rc = cdm_output_attr_double(sim->out, g, d->params[i].name, in->params[i]);
    }
    free(v);
    return rc;
}

/* Samples a series sampled every `every` steps takes between two flushes:
 * its chunk (cdm_output_series). */
static size_t samples_per_flush(const cdm_sim *sim, long every)
{
    const cdm_pipeline *p = sim->p;
    long flush = cdm_steps_of(p->output.flush_every_ms > 0 ? p->output.flush_every_ms : 100, p->dt_ms);
    return every > 0 && flush / every > 0 ? (size_t)(flush / every) : 1;
}

static int add_trace(cdm_sim *sim, cdm_probe *pr, const char *path, const char *unit, const double *src)
{
    cdm_trace *t = realloc(pr->traces, (pr->n_traces + 1) * sizeof *t);
    if (!t)
        return CARDEM_ENOMEM;
    pr->traces = t;
    t[pr->n_traces].src = src;
    int rc = cdm_output_series(sim->out, path, unit, samples_per_flush(sim, pr->every_steps), &t[pr->n_traces].series);
    pr->n_traces++;
    return rc;
}

int cdm_output_probes_setup(cdm_sim *sim)
{
    const cdm_pipeline *p = sim->p;
    sim->probes = calloc(p->n_probes + 1, sizeof *sim->probes);
    if (!sim->probes)
        return CARDEM_ENOMEM;
    sim->n_probes = p->n_probes;
    int rc = 0;
    for (size_t i = 0; i < p->n_probes && !rc; i++) {
        const cdm_probe_spec *s = &p->probes[i];
        cdm_probe *pr = &sim->probes[i];
        pr->spec = s;
        pr->every_steps = s->every_ms > 0 ? cdm_steps_of(s->every_ms, p->dt_ms) : 1;
        char path[512];
        snprintf(path, sizeof path, "/probes/%s/time_ms", s->label);
        rc = cdm_output_series(sim->out, path, "ms", samples_per_flush(sim, pr->every_steps), &pr->time_series);
        snprintf(path, sizeof path, "/probes/%s", s->label);
        rc |= cdm_output_attr_double(sim->out, path, "cell", (double)s->cell);
        rc |= cdm_output_attr_double(sim->out, path, "every_ms", (double)pr->every_steps * p->dt_ms);
        rc |= cdm_output_attr_double(sim->out, path, "x_um", sim->x_um[s->cell]);
        rc |= cdm_output_attr_double(sim->out, path, "y_um", sim->y_um[s->cell]);
        for (size_t f = 0; f < s->n_fields && !rc; f++) {
            const cdm_field *fd = &sim->fields[cdm_sim_field_id(sim, s->fields[f])];
            snprintf(path, sizeof path, "/probes/%s/%s", s->label, fd->name);
            rc = add_trace(sim, pr, path, fd->unit, &fd->data[s->cell]);
        }
        /* States go to /probes/<label>/<stage>/<state>; when more than one
         * instance of a stage covers the cell (two analysis modules, say),
         * to /probes/<label>/<stage>/<module>[@<population>][#<n>]/<state>
         * (the instance key, instance_key), so that equal state names do
         * not collide. */
        size_t per_stage[CARDEM_STAGE_COUNT_] = {0};
        for (size_t k = 0; k < sim->n_inst; k++)
            if (cdm_sim_local_index(&sim->inst[k], s->cell) != SIZE_MAX)
                per_stage[sim->inst[k].spec->stage]++;
        for (size_t k = 0; k < sim->n_inst && !rc; k++) {
            cdm_instance *in = &sim->inst[k];
            size_t li = cdm_sim_local_index(in, s->cell);
            if (li == SIZE_MAX)
                continue;
            char group[300];
            snprintf(group, sizeof group, "%s", cdm_stage_name(in->spec->stage));
            if (per_stage[in->spec->stage] > 1) {
                cdm_instance_key(sim, k, group, sizeof group);
                *strchr(group, ':') = '/';
            }
            for (size_t a = 0; a < in->n_states && !rc; a++) {
                const cardem_state_array *sa = &in->states[a];
                int want = 0;
                for (size_t q = 0; q < s->n_states && !want; q++)
                    want = strcmp(s->states[q], "all") == 0 || strcmp(s->states[q], sa->name) == 0;
                if (!want || !sa->per_cell)
                    continue;
                snprintf(path, sizeof path, "/probes/%s/%s/%s", s->label, group, sa->name);
                rc = add_trace(sim, pr, path, sa->unit, &sa->data[li]);
            }
        }
    }
    return rc;
}

int cdm_output_snapshots_setup(cdm_sim *sim)
{
    const cdm_output_spec *os = &sim->p->output;
    if (!os->n_snapshot_fields)
        return 0;
    sim->snap_ids = calloc(os->n_snapshot_fields, sizeof *sim->snap_ids);
    sim->snap_fields = calloc(os->n_snapshot_fields, sizeof *sim->snap_fields);
    if (!sim->snap_ids || !sim->snap_fields)
        return CARDEM_ENOMEM;
    int rc = cdm_output_series(sim->out, "/fields/time_ms", "ms",
                               samples_per_flush(sim, cdm_steps_of(os->snapshot_every_ms, sim->p->dt_ms)),
                               &sim->snap_time);
    for (size_t i = 0; i < os->n_snapshot_fields && !rc; i++) {
        size_t f = cdm_sim_field_id(sim, os->snapshot_fields[i]);
        char path[300];
        snprintf(path, sizeof path, "/fields/%s", sim->fields[f].name);
        sim->snap_fields[i] = f;
        rc = cdm_output_snapshot(sim->out, path, sim->fields[f].unit, sim->n_cells, os->snapshot_single,
                                 &sim->snap_ids[i]);
    }
    return rc;
}
