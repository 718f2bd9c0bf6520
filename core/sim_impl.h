/* sim_impl.h — the insides of a simulation, shared by sim.c, run.c,
 * host.c and checkpoint.c. Nothing outside core/ includes this. */
#ifndef CARDEM_CORE_SIM_IMPL_H
#define CARDEM_CORE_SIM_IMPL_H

#include <math.h>

#include "cardem/module.h"
#include "output.h"
#include "sim.h"

/** A field: one double per cell. */
typedef struct {
    char *name;        /**< field name */
    char *unit;        /**< unit (all declarations agree) */
    double *data;      /**< n_cells values */
    const char *writer_desc; /**< writer instance name, for messages */
    const char *declared_by; /**< instance that declared it first, for messages */
} cdm_field;

typedef struct cdm_instance cdm_instance;

/** Periods of recurring work (host->cost) kept per instance. */
#define CDM_COST_PERIODS 4

/** A module instance. */
struct cdm_instance {
    cdm_sim *sim;                   /**< owner */
    const cdm_instance_spec *spec;  /**< from the pipeline */
    cdm_module mod;                 /**< opened module */
    char name[160];                 /**< "ionic:courtemanche1998" */
    size_t *cells;                  /**< population, sorted */
    size_t n_cells;                 /**< entries */
    double *params;                 /**< parameter values */
    cdm_mark *param_marks;          /**< where each was set (file 0: default) */
    size_t *field_ids;              /**< per declared field: index in sim->fields */
    size_t *field_writers;          /**< per declared field: cells of the population with a writer */
    cardem_module_ctx ctx;          /**< handed to create */
    void *inst;                     /**< module instance */
    cardem_state_array *states;     /**< published state arrays */
    size_t n_states;                /**< entries */
    double *state_range;            /**< [2 n_states] physical range (min, max) of each; +-INFINITY unbounded */
    double step_wall_s;             /**< wall time spent in its step op this run */
    int in_step;                    /**< inside its step op (host->cost is allowed) */
    double cost_once_s;             /**< host->cost: once-only work in step_wall_s */
    struct {
        long every_steps;           /**< period in run steps */
        double wall_s;              /**< summed over its events in step_wall_s */
        long events;
    } cost_periodic[CDM_COST_PERIODS]; /**< host->cost: recurring work, by period */
};

/** A resolved stimulus. */
typedef struct {
    const cdm_stimulus_spec *spec;  /**< from the pipeline */
    size_t *cells;                  /**< cells it reaches */
    size_t n_cells;                 /**< entries */
    int on;                         /**< on during the current step */
} cdm_stimulus;

/** One traced quantity of a probe. */
typedef struct {
    const double *src;   /**< value to sample */
    size_t series;       /**< output series id */
} cdm_trace;

/** A resolved probe. */
typedef struct {
    const cdm_probe_spec *spec;  /**< from the pipeline */
    long every_steps;            /**< sampling interval in steps */
    size_t time_series;          /**< output id of its time axis */
    cdm_trace *traces;           /**< quantities */
    size_t n_traces;             /**< entries */
} cdm_probe;

struct cdm_sim {
    cdm_pipeline *p;              /**< the pipeline (not owned) */
    cdm_run_options opt;          /**< run options */
    size_t n_cells;               /**< cells */
    struct cdm_tissue *tissue;    /**< layout, bonds, bonding-rule graph */
    const double *x_um, *y_um;    /**< cell centres (the tissue's) */
    const cardem_graph *graph;    /**< graph published by mechanics, or NULL */
    const cdm_instance *graph_owner; /**< who published it */
    cdm_field *fields;            /**< fields */
    size_t n_fields;              /**< entries */
    cdm_instance *inst;           /**< instances, in cycle order */
    size_t n_inst;                /**< entries */
    cdm_stimulus *stim;           /**< stimuli */
    size_t n_stim;                /**< entries */
    size_t stim_field;            /**< id of I_stim */
    cdm_probe *probes;            /**< probes */
    size_t n_probes;              /**< entries */
    cardem_host host;             /**< host table handed to modules */
    int threads;                  /**< resolved thread count */
    long step;                    /**< steps done */
    long start_step;              /**< first step of this run (restore) */
    long end_step;                /**< run up to this step (0: the pipeline's n_steps) */
    int sampling;                 /**< a prediction's sample: no checkpoint, final state or summary */
    double run_wall_s;            /**< wall time of the last cdm_sim_run's stepping loop (s) */
    char *output_path;            /**< output file, or NULL */
    char *checkpoint_path;        /**< default checkpoint file (owned), or NULL */
    cdm_output *out;              /**< open output, or NULL */
    size_t *snap_ids;             /**< snapshot dataset per snapshot field */
    size_t *snap_fields;          /**< field ids of snapshots */
    size_t snap_time;             /**< series id of snapshot times */
    cdm_err *err;                 /**< where host->error writes */
    cdm_instance *current;        /**< instance being called (for messages) */
};

/** Steps in an interval of simulated time (validated whole in pipeline.c). */
static inline long cdm_steps_of(double ms, double dt_ms)
{
    return ms > 0 ? (long)llround(ms / dt_ms) : 0;
}

/** Fill the host table. */
void cdm_host_init(cdm_sim *sim);
/** Find a field id by name; SIZE_MAX if none. */
size_t cdm_sim_field_id(const cdm_sim *sim, const char *name);

/** Index of cell within an instance's sorted population, or SIZE_MAX. */
size_t cdm_sim_local_index(const cdm_instance *in, size_t cell);

/** Write a checkpoint of the current step to path (atomically). */
int cdm_checkpoint_write(cdm_sim *sim, const char *path, cdm_err *err);
/** Give an instance the state named by its spec's initial_state. */
int cdm_initial_state_apply(cdm_instance *in, cdm_err *err);
/** (check.c) NaN, infinity or a physical-range violation in any state of a physical
 *  stage or any field: CARDEM_ENUMERIC naming module, state, cell and time;
 *  at_start (the state the run starts from): CARDEM_ESTATE naming the file
 *  it came from. 0 when all is well. */
int cdm_sim_check_states(cdm_sim *sim, double t_ms, int at_start, cdm_err *err);
/** Simulated time between two fault checks without --check-every-step (ms). */
#define CDM_CHECK_EVERY_MS 1.0
/** Restore fields, module states and the step counter from path. */
int cdm_checkpoint_read(cdm_sim *sim, const char *path, cdm_err *err);

#endif
