/* sim.h — a simulation built from a pipeline: modules opened, parameters
 * resolved, populations resolved, fields linked, instances created. */
#ifndef CARDEM_CORE_SIM_H
#define CARDEM_CORE_SIM_H

#include <stddef.h>
#include <stdio.h>

#include "error.h"
#include "module_loader.h"
#include "pipeline.h"

/** A simulation (opaque; see sim_impl.h). */
typedef struct cdm_sim cdm_sim;

/** Options of a run that do not belong to the pipeline. */
typedef struct {
    int threads;               /**< threads for parallel_for; 0: all cores */
    const char *output_file;   /**< overrides output.file when set */
    double checkpoint_every_ms; /**< 0: no checkpoints */
    const char *checkpoint_file; /**< where checkpoints go */
    const char *restore_file;  /**< checkpoint to start from, or NULL */
    int quiet;                 /**< no progress, only errors and the summary */
    int verbose;               /**< debug log from modules */
    int check_every_step;      /**< fault check (NaN, ranges) after every step (else every 1 ms and at flushes) */
    double predict_ms;         /**< check: time a sample of this many ms and project the run (0: no) */
} cdm_run_options;

/** Build: open modules, resolve parameters and populations, link fields,
 *  create and init instances. Creates no file. */
int cdm_sim_build(cdm_sim **sim, cdm_pipeline *p, const cdm_modpath *mp, const cdm_run_options *opt,
                  cdm_err *err);
/** Run to the end (or until a signal asked to stop: CARDEM_EINTR). */
int cdm_sim_run(cdm_sim *sim, cdm_err *err);
/** Run the first sample_ms of the pipeline with its output going to a
 *  scratch file (deleted after; no checkpoint, no final state), then print
 *  to f the projected wall time of the whole run: setup_s plus the
 *  sample's wall time per step times the run's steps, and each stage's
 *  share. The sample must cover a whole cycle of any module's own
 *  schedule (e.g. the implicit mechanics' refactor_every) to be
 *  representative. */
int cdm_sim_predict(cdm_sim *sim, double setup_s, FILE *f, cdm_err *err);
/** Free everything. */
void cdm_sim_free(cdm_sim *sim);

/** Ask a running simulation to stop at the end of the current step
 *  (async-signal-safe). */
void cdm_sim_request_stop(int signal_number);
/** Signal that stopped the last run, or 0. */
int cdm_sim_stop_signal(void);

/** Number of cells; steps done; output path (NULL if none). */
/** Print the tissue: layout, particles, bonds, the degree distribution. */
void cdm_sim_describe(const cdm_sim *sim, FILE *f);
size_t cdm_sim_n_cells(const cdm_sim *sim);
/** Steps done so far. */
long cdm_sim_steps_done(const cdm_sim *sim);
/** Output path of the run, or NULL. */
const char *cdm_sim_output_path(const cdm_sim *sim);

#endif
