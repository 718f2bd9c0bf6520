/* run.c — the scheduler: the fixed cycle coupling -> ionic -> sac ->
 * myofilament -> mechanics -> analysis, each instance every k steps; core
 * stimuli; when probes and snapshots are sampled, flushes, checkpoints;
 * progress; stopping cleanly on SIGINT/SIGTERM. What the output file holds
 * and where is output_layout.c's. */
#include <errno.h>
#include <math.h>
#include <signal.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "output_layout.h"
#include "sim_impl.h"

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

/* ---- stimuli ------------------------------------------------------------ */

static void update_stimuli(cdm_sim *sim, double t_ms)
{
    int changed = 0;
    for (size_t i = 0; i < sim->n_stim; i++) {
        int on = cdm_stimulus_on(sim->stim[i].spec, t_ms, sim->p->dt_ms);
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
    long every = cdm_steps_of(os->snapshot_every_ms, sim->p->dt_ms);
    if (every && sim->step % every == 0) {
        if (!rc)
            rc = cdm_output_series_push(sim->out, sim->snap_time, t_ms);
        for (size_t i = 0; i < os->n_snapshot_fields && !rc; i++)
            rc = cdm_output_snapshot_push(sim->out, sim->snap_ids[i], sim->fields[sim->snap_fields[i]].data);
    }
    return rc;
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
            cdm_instance_key(sim, k, g + 14, sizeof g - 14);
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
        if ((rc = cdm_output_meta(sim)) || (rc = cdm_output_probes_setup(sim)) || (rc = cdm_output_snapshots_setup(sim)))
            return cdm_errf(err, rc, "%s: cannot set up the output file", sim->output_path);
        if ((rc = sample(sim, (double)sim->step * dt)))
            return cdm_errf(err, rc, "%s: %s while writing output", sim->output_path, cdm_strerror(rc));
        /* /analysis exists from the start (written in place at each flush),
         * so the layout is complete: the run writes in single-writer mode */
        if ((rc = cdm_output_analysis(sim)))
            return cdm_errf(err, rc, "%s: %s while writing the analysis results", sim->output_path, cdm_strerror(rc));
        if ((rc = cdm_output_swmr_begin(sim->out, err)))
            return rc;
    }
    long flush_every = cdm_steps_of(p->output.flush_every_ms > 0 ? p->output.flush_every_ms : 100, dt);
    if (flush_every < 1)
        flush_every = 1;
    /* the fault check (check.c): every step with --check-every-step, else
     * every CDM_CHECK_EVERY_MS of simulated time and at every flush (about
     * 1 % of a CRN-family tissue step, docs/reliability.md) */
    long check_every = sim->opt.check_every_step ? 1 : cdm_steps_of(CDM_CHECK_EVERY_MS, dt);
    if (check_every < 1)
        check_every = 1;
    long ckpt_every = cdm_steps_of(sim->opt.checkpoint_every_ms, dt);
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
        int flush_now = sim->step % flush_every == 0 || last_step;
        if (!rc && (flush_now || sim->step % check_every == 0))
            rc = cdm_sim_check_states(sim, tn, 0, err);
        if (!rc && flush_now && sim->out) {
            /* the analysis results as they stand go with every flush, so a
             * killed run keeps them too (the run's end writes its last) */
            if (!last_step && (rc = cdm_output_analysis(sim)))
                cdm_errf(err, rc, "%s: %s while writing the analysis results", sim->output_path, cdm_strerror(rc));
            if (!rc)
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
    if (sim->out) {
        cdm_err serr = {0};
        int src = cdm_output_swmr_end(sim->out, &serr);
        if (src && !rc) {
            *err = serr;
            rc = src;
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
        int arc = cdm_output_analysis(sim);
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
    long n = cdm_steps_of(sim->opt.predict_ms, p->dt_ms);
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
