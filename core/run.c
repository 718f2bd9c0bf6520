/* run.c — the scheduler: the fixed cycle coupling -> ionic -> sac ->
 * myofilament -> mechanics -> analysis, each instance every k steps; core
 * stimuli; probes, snapshots, flushes, checkpoints; progress; stopping
 * cleanly on SIGINT/SIGTERM. */
#include <errno.h>
#include <math.h>
#include <signal.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "selector.h"
#include "sim_impl.h"
#include "tissue.h"

#ifndef CARDEM_VERSION
#define CARDEM_VERSION "unknown"
#endif
#ifndef CARDEM_GIT_REVISION
#define CARDEM_GIT_REVISION "unknown"
#endif

static volatile sig_atomic_t stop_signal;

void cdm_sim_request_stop(int signal_number)
{
    stop_signal = signal_number;
}

int cdm_sim_stop_signal(void)
{
    return stop_signal;
}

static double wall_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* Steps in an interval of simulated time (validated whole in pipeline.c). */
static long steps_of(double ms, double dt_ms)
{
    return ms > 0 ? (long)llround(ms / dt_ms) : 0;
}

/* ---- stimuli ------------------------------------------------------------ */

/* Tolerance of the stimulus schedule: it keeps a pulse of n dt exactly n
 * steps long. */
static double stimulus_eps_ms(double dt_ms)
{
    return 1e-6 * dt_ms;
}

static int stimulus_on(const cdm_stimulus_spec *s, double t_ms, double dt_ms)
{
    /* Pulse k covers [start_k, start_k + duration) (cdm_stimulus_pulse). */
    double eps = stimulus_eps_ms(dt_ms);
    double rel = t_ms - s->start_ms + eps;
    if (rel < 0)
        return 0;
    long k = s->period_ms > 0 ? (long)floor(rel / s->period_ms) : 0;
    double start_ms, duration_ms;
    if (!cdm_stimulus_pulse(s, k, &start_ms, &duration_ms))
        return 0;
    return t_ms - start_ms + eps < duration_ms;
}

static void update_stimuli(cdm_sim *sim, double t_ms)
{
    int changed = 0;
    for (size_t i = 0; i < sim->n_stim; i++) {
        int on = stimulus_on(sim->stim[i].spec, t_ms, sim->p->dt_ms);
        changed |= on != sim->stim[i].on;
        sim->stim[i].on = on;
    }
    if (!changed)
        return;
    double *I = sim->fields[sim->stim_field].data;
    memset(I, 0, sim->n_cells * sizeof *I);
    for (size_t i = 0; i < sim->n_stim; i++) {
        if (!sim->stim[i].on)
            continue;
        double amp_pA = sim->stim[i].spec->amplitude_nA * 1000.0; /* 1 nA = 1000 pA */
        for (size_t c = 0; c < sim->stim[i].n_cells; c++)
            I[sim->stim[i].cells[c]] += amp_pA;
    }
}

/* ---- output ------------------------------------------------------------- */

static int write_tissue(cdm_sim *sim);

/* The key of instance k under /meta/modules and /analysis:
 * "<stage>:<module>", "@<population>" appended when it runs on a
 * population, and "#<n>" for the n-th (n >= 2) instance of the same stage,
 * module and population (two analysis instances of one module on all
 * cells, say). */
static void instance_key(const cdm_sim *sim, size_t k, char *buf, size_t len)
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
    double end_ms = p->duration_ms - stimulus_eps_ms(p->dt_ms), start_ms, duration_ms;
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
        long n = 0;
        while (cdm_stimulus_pulse(s, n, &start_ms, &duration_ms) && start_ms < end_ms)
            n++;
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

static int write_meta(cdm_sim *sim)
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
        instance_key(sim, k, g + 14, sizeof g - 14);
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
static int write_analysis(cdm_sim *sim)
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
        instance_key(sim, k, key, sizeof key);
        snprintf(g, sizeof g, "/analysis/%s", strchr(key, ':') + 1);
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
        for (size_t i = 0; i < d->n_params && !rc; i++)
            rc = cdm_output_attr_double(sim->out, g, d->params[i].name, in->params[i]);
    }
    free(v);
    return rc;
}

static int add_trace(cdm_sim *sim, cdm_probe *pr, const char *path, const char *unit, const double *src)
{
    cdm_trace *t = realloc(pr->traces, (pr->n_traces + 1) * sizeof *t);
    if (!t)
        return CARDEM_ENOMEM;
    pr->traces = t;
    t[pr->n_traces].src = src;
    int rc = cdm_output_series(sim->out, path, unit, &t[pr->n_traces].series);
    pr->n_traces++;
    return rc;
}

static int setup_probes(cdm_sim *sim)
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
        pr->every_steps = s->every_ms > 0 ? steps_of(s->every_ms, p->dt_ms) : 1;
        char path[512];
        snprintf(path, sizeof path, "/probes/%s/time_ms", s->label);
        rc = cdm_output_series(sim->out, path, "ms", &pr->time_series);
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
                instance_key(sim, k, group, sizeof group);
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

static int setup_snapshots(cdm_sim *sim)
{
    const cdm_output_spec *os = &sim->p->output;
    if (!os->n_snapshot_fields)
        return 0;
    sim->snap_ids = calloc(os->n_snapshot_fields, sizeof *sim->snap_ids);
    sim->snap_fields = calloc(os->n_snapshot_fields, sizeof *sim->snap_fields);
    if (!sim->snap_ids || !sim->snap_fields)
        return CARDEM_ENOMEM;
    int rc = cdm_output_series(sim->out, "/fields/time_ms", "ms", &sim->snap_time);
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

static int sample(cdm_sim *sim, double t_ms)
{
    int rc = 0;
    for (size_t i = 0; i < sim->n_probes; i++) {
        cdm_probe *pr = &sim->probes[i];
        if (sim->step % pr->every_steps)
            continue;
        if (!rc)
            rc = cdm_output_series_push(sim->out, pr->time_series, t_ms);
        for (size_t k = 0; k < pr->n_traces && !rc; k++)
            rc = cdm_output_series_push(sim->out, pr->traces[k].series, *pr->traces[k].src);
    }
    const cdm_output_spec *os = &sim->p->output;
    long every = steps_of(os->snapshot_every_ms, sim->p->dt_ms);
    if (every && sim->step % every == 0) {
        if (!rc)
            rc = cdm_output_series_push(sim->out, sim->snap_time, t_ms);
        for (size_t i = 0; i < os->n_snapshot_fields && !rc; i++)
            rc = cdm_output_snapshot_push(sim->out, sim->snap_ids[i], sim->fields[sim->snap_fields[i]].data);
    }
    return rc;
}

/* A NaN anywhere means the run is lost: say where, and what to try. */
static int check_finite(cdm_sim *sim, double t_ms, cdm_err *err)
{
    for (size_t f = 0; f < sim->n_fields; f++) {
        const double *v = sim->fields[f].data;
        for (size_t i = 0; i < sim->n_cells; i++)
            if (!isfinite(v[i]))
                return cdm_errf(err, CARDEM_ENUMERIC,
                                "field '%s' (written by %s) became %g at cell %zu by t = %g ms; the run is unstable: "
                                "reduce time.dt_ms or check the parameters",
                                sim->fields[f].name, sim->fields[f].writer_desc ? sim->fields[f].writer_desc : "?",
                                v[i], i, t_ms);
    }
    return 0;
}

static void progress(const cdm_sim *sim, double t0, int final)
{
    const cdm_pipeline *p = sim->p;
    double el = wall_s() - t0;
    long done = sim->step - sim->start_step, total = p->n_steps - sim->start_step;
    double rate = el > 0 ? (double)done * (double)sim->n_cells / el : 0;
    double eta = done > 0 ? el * (double)(total - done) / (double)done : 0;
    if (final)
        fprintf(stderr, "cardem: t = %.6g ms, %ld steps of %zu cells in %.3g s (%.3g cell-steps/s, %d threads)\n",
                (double)sim->step * p->dt_ms, done, sim->n_cells, el, rate, sim->threads);
    else
        fprintf(stderr, "\rcardem: t = %10.3f / %g ms  %5.1f%%  ETA %6.0f s  %.3g cell-steps/s   ",
                (double)sim->step * p->dt_ms, p->duration_ms, total ? 100.0 * (double)done / (double)total : 100.0,
                eta, rate);
}

/* Where the time went, per instance: in the output's /meta and, with
 * --verbose, on stderr (ns per cell-step of each module). */
static void stage_times(cdm_sim *sim)
{
    long steps = sim->step - sim->start_step;
    for (size_t k = 0; k < sim->n_inst; k++) {
        const cdm_instance *in = &sim->inst[k];
        double cell_steps = (double)in->n_cells * (double)(steps / in->spec->every);
        double ns = cell_steps > 0 ? 1e9 * in->step_wall_s / cell_steps : 0;
        if (sim->out) {
            char g[256];
            memcpy(g, "/meta/modules/", 14);
            instance_key(sim, k, g + 14, sizeof g - 14);
            cdm_output_attr_double(sim->out, g, "step_wall_s", in->step_wall_s);
            cdm_output_attr_double(sim->out, g, "ns_per_cell_step", ns);
        }
        if (sim->opt.verbose)
            fprintf(stderr, "cardem: %s: %.3g s in step, %.4g ns per cell-step\n", in->name, in->step_wall_s, ns);
    }
}

int cdm_sim_run(cdm_sim *sim, cdm_err *err)
{
    const cdm_pipeline *p = sim->p;
    double dt = p->dt_ms;
    sim->err = err;
    sim->start_step = sim->step;
    int rc = 0;
    /* I_stim holds the stimulus applied from the current time on; it is
     * refreshed after every step, so the loop needs no update of its own. */
    update_stimuli(sim, (double)sim->step * dt);
    if (sim->output_path) {
        rc = cdm_output_open(&sim->out, sim->output_path, err);
        if (rc)
            return rc;
        if ((rc = write_meta(sim)) || (rc = setup_probes(sim)) || (rc = setup_snapshots(sim)))
            return cdm_errf(err, rc, "%s: cannot set up the output file", sim->output_path);
        if ((rc = sample(sim, (double)sim->step * dt)))
            return cdm_errf(err, rc, "%s: %s while writing output", sim->output_path, cdm_strerror(rc));
    }
    long flush_every = steps_of(p->output.flush_every_ms > 0 ? p->output.flush_every_ms : 100, dt);
    if (flush_every < 1)
        flush_every = 1;
    long ckpt_every = steps_of(sim->opt.checkpoint_every_ms, dt);
    long ckpt_step = -1; /* step of the last checkpoint written */
    int tty = isatty(2) && !sim->opt.quiet;
    double t0 = wall_s(), last = t0;
    stop_signal = 0;
    long end_step = sim->end_step > 0 && sim->end_step < p->n_steps ? sim->end_step : p->n_steps;
    while (!rc && sim->step < end_step) {
        if (stop_signal) {
            rc = cdm_errf(err, CARDEM_EINTR, "stopped by signal %d at t = %g ms; the output file holds the run so far",
                          (int)stop_signal, (double)sim->step * dt);
            break;
        }
        double t = (double)sim->step * dt;
        for (size_t k = 0; k < sim->n_inst && !rc; k++) {
            cdm_instance *in = &sim->inst[k];
            long every = in->spec->every;
            /* A physical instance with every k advances [t, t + k dt] on the
             * steps that are multiples of k. An analysis instance runs after
             * the physical stages, so it sees the fields at t + dt; with every k
             * it runs on the steps that end a multiple of k and is given the
             * window its samples span, [t + dt - k dt, t + dt] (its previous
             * samples are k dt old), so crossings interpolated inside the
             * window fall at their true times. */
            int analysis = in->mod.desc->stage == CARDEM_STAGE_ANALYSIS;
            if ((analysis ? sim->step + 1 : sim->step) % every)
                continue;
            double t_in = analysis ? (double)(sim->step + 1 - every) * dt : t;
            sim->current = in;
            double w0 = wall_s();
            in->in_step = 1;
            rc = in->mod.desc->ops.step(in->inst, t_in, dt * (double)every);
            in->in_step = 0;
            in->step_wall_s += wall_s() - w0;
            if (rc && !err->status)
                cdm_errf(err, rc, "%s: step failed at t = %g ms: %s", in->name, t, cdm_strerror(rc));
        }
        if (rc)
            break;
        sim->step++;
        double tn = (double)sim->step * dt;
        /* Fields are sampled as they stand at tn: I_stim is the stimulus
         * applied from tn on, like every other field's value at tn. */
        update_stimuli(sim, tn);
        if (sim->out && (rc = sample(sim, tn)))
            cdm_errf(err, rc, "%s: %s while writing output", sim->output_path, cdm_strerror(rc));
        int last_step = sim->step == end_step;
        if (!rc && (sim->step % flush_every == 0 || last_step)) {
            rc = check_finite(sim, tn, err);
            if (!rc && sim->out)
                rc = cdm_output_flush(sim->out, err);
        }
        if (!rc && ckpt_every && sim->step % ckpt_every == 0) {
            rc = cdm_checkpoint_write(sim, sim->opt.checkpoint_file, err);
            ckpt_step = sim->step;
        }
        if (tty && sim->step % 64 == 0) {
            double now = wall_s();
            if (now - last > 0.5) {
                progress(sim, t0, 0);
                last = now;
            }
        }
    }
    /* The run's last state goes to --checkpoint too, at the end or when a
     * signal stopped it (between steps: the state is whole), so that a run
     * of any length, or one stopped, can be continued from where it ended. */
    int stopped = rc == CARDEM_EINTR && stop_signal;
    if ((!rc || stopped) && !sim->sampling && sim->opt.checkpoint_file && ckpt_step != sim->step &&
        sim->step > sim->start_step) {
        cdm_err cerr = {0};
        int crc = cdm_checkpoint_write(sim, sim->opt.checkpoint_file, &cerr);
        if (crc) {
            *err = cerr;
            rc = crc;
        }
    }
    if (!rc && !sim->sampling && p->output.final_state)
        rc = cdm_checkpoint_write(sim, p->output.final_state, err);
    if (tty)
        fprintf(stderr, "\n");
    sim->run_wall_s = wall_s() - t0;
    if (!sim->sampling) {
        progress(sim, t0, 1);
        stage_times(sim);
    }
    if (sim->out) {
        int arc = write_analysis(sim);
        if (arc && !rc)
            rc = cdm_errf(err, arc, "%s: %s while writing the analysis results", sim->output_path, cdm_strerror(arc));
        cdm_err cerr = {0};
        int crc = cdm_output_close(sim->out, &cerr);
        sim->out = NULL;
        if (crc && !rc)
            rc = cdm_errf(err, crc, "%s", cerr.msg);
    }
    return rc;
}

/* ---- prediction ---------------------------------------------------------- */

static void print_duration(FILE *f, double s)
{
    if (s < 120.0)
        fprintf(f, "%.1f s", s);
    else if (s < 7200.0)
        fprintf(f, "%.1f min", s / 60.0);
    else
        fprintf(f, "%.2f h", s / 3600.0);
}

/* Events of work recurring every P steps in a run of `total` steps that
 * starts on a multiple of P (as the sample did): ceil(total / P). */
static long periodic_events(long total, long P)
{
    return (total + P - 1) / P;
}

int cdm_sim_predict(cdm_sim *sim, double setup_s, FILE *f, cdm_err *err)
{
    const cdm_pipeline *p = sim->p;
    long total = p->n_steps - sim->step;
    long n = steps_of(sim->opt.predict_ms, p->dt_ms);
    if (n < 1)
        return cdm_errf(err, CARDEM_EINVAL, "--predict-ms %g is less than one step of %g ms", sim->opt.predict_ms,
                        p->dt_ms);
    if (n > total)
        n = total;
    /* the sample writes the pipeline's output to a scratch file */
    char scratch[] = "/tmp/cardem-predict-XXXXXX";
    char *saved = sim->output_path;
    int fd = -1;
    if (saved) {
        fd = mkstemp(scratch);
        if (fd < 0)
            return cdm_errf(err, CARDEM_EIO, "cannot make a scratch file in /tmp for the sample: %s", strerror(errno));
        close(fd);
        unlink(scratch); /* HDF5 creates it */
        sim->output_path = scratch;
    }
    cdm_run_options keep = sim->opt;
    sim->opt.checkpoint_every_ms = 0;
    sim->opt.quiet = 1;
    sim->sampling = 1;
    sim->end_step = sim->step + n;
    int rc = cdm_sim_run(sim, err);
    sim->opt = keep;
    sim->sampling = 0;
    sim->end_step = 0;
    if (saved) {
        unlink(scratch);
        sim->output_path = saved;
    }
    if (rc)
        return rc;
    /* Each instance: its step time in proportion to the steps, except the
     * work it reported through host->cost - once-only work counted once,
     * recurring work at its mean per event times the events of the whole
     * run (ceil(total / period): the periods count from step 0, and the
     * run starts where the sample did). */
    double modules = 0.0, modules_pred = 0.0;
    double *pred = calloc(sim->n_inst ? sim->n_inst : 1, sizeof *pred);
    if (!pred)
        return cdm_errf(err, CARDEM_ENOMEM, "out of memory for the prediction");
    int events = 0;
    for (size_t k = 0; k < sim->n_inst; k++) {
        const cdm_instance *in = &sim->inst[k];
        double lin = in->step_wall_s - in->cost_once_s, ev = in->cost_once_s;
        events |= in->cost_once_s > 0.0;
        for (size_t q = 0; q < CDM_COST_PERIODS; q++) {
            long P = in->cost_periodic[q].every_steps, ne = in->cost_periodic[q].events;
            if (ne <= 0)
                continue;
            events = 1;
            lin -= in->cost_periodic[q].wall_s;
            ev += in->cost_periodic[q].wall_s / (double)ne * (double)periodic_events(total, P);
        }
        pred[k] = fmax(lin, 0.0) / (double)n * (double)total + ev;
        modules += in->step_wall_s;
        modules_pred += pred[k];
    }
    double rest = (sim->run_wall_s - modules) / (double)n * (double)total;
    double predicted = setup_s + modules_pred + rest;
    fprintf(f, "predicted wall time: ");
    print_duration(f, predicted);
    fprintf(f, " for %g ms (%ld steps) on %d thread(s): setup %.3g s + %.4g s per step, from a sample of %g ms (%ld "
               "steps, output included%s)\n",
            (double)total * p->dt_ms, total, sim->threads, setup_s, (predicted - setup_s) / (double)total,
            (double)n * p->dt_ms, n, events ? "; work the modules report as once-only or periodic counted as the "
                                              "whole run does it" : "");
    for (size_t k = 0; k < sim->n_inst; k++) {
        const cdm_instance *in = &sim->inst[k];
        fprintf(f, "  %-28s ", in->name);
        print_duration(f, pred[k]);
        fprintf(f, " (%.1f %%)", 100.0 * pred[k] / (predicted - setup_s));
        const char *sep = ": of which";
        if (in->cost_once_s > 0.0) {
            fprintf(f, "%s once %.3g s", sep, in->cost_once_s);
            sep = ",";
        }
        for (size_t q = 0; q < CDM_COST_PERIODS; q++) {
            long P = in->cost_periodic[q].every_steps, ne = in->cost_periodic[q].events;
            if (ne > 0) {
                fprintf(f, "%s every %ld steps %.3g s x %ld in the run (%ld in the sample)", sep, P,
                        in->cost_periodic[q].wall_s / (double)ne, periodic_events(total, P), ne);
                sep = ",";
            }
        }
        fputc('\n', f);
    }
    fprintf(f, "  %-28s ", "stimuli, probes, output");
    print_duration(f, rest);
    fprintf(f, " (%.1f %%)\n", 100.0 * rest / (predicted - setup_s));
    free(pred);
    return CARDEM_OK;
}
