/* pipeline.h — a pipeline file read and validated into plain specs.
 * Nothing here opens a module or a file other than the pipeline and the
 * files it names; module parameters are resolved in sim.c, where the
 * module's parameter table is known. */
#ifndef CARDEM_CORE_PIPELINE_H
#define CARDEM_CORE_PIPELINE_H

#include <stddef.h>
#include <stdint.h>

#include "cardem/module.h"
#include "error.h"
#include "yaml_tree.h"

/** Tissue layouts available in this build. */
typedef enum {
    CDM_LAYOUT_CELLS = CARDEM_LAYOUT_CELLS,  /**< `count` independent cells in a row */
    CDM_LAYOUT_GRID = CARDEM_LAYOUT_GRID,    /**< cells_x fibres of cells_y cells, row-major, y up */
    CDM_LAYOUT_FIBRES = CARDEM_LAYOUT_FIBRES /**< the grid with a seeded random offset per fibre */
} cdm_layout;

/** The tissue section. */
typedef struct {
    cdm_layout layout;     /**< layout kind */
    size_t cells_x;        /**< cells along x (CELLS: count) */
    size_t cells_y;        /**< cells along y (CELLS: 1) */
    size_t n_cells;        /**< cells_x * cells_y */
    double cell_length_um; /**< cell length (along y, the fibre) */
    double cell_width_um;  /**< cell width (along x) */
    uint64_t seed;         /**< seed of every random stream of the run */
    unsigned particles_per_cell; /**< discs per clump (grid, fibres) */
    double bond_gap_r;     /**< bonding rule: surface gap <= bond_gap_r * radius */
    uint32_t *edges;       /**< CELLS: `edges:` pairs (2 per edge), the published graph; NULL: none */
    size_t n_edges;        /**< entries of edges / 2 */
} cdm_tissue_spec;

/** A set of cells, as written (resolved by cdm_select_cells, selector.h). */
typedef struct {
    cdm_mark mark;           /**< where the selector stands */
    int all;                 /**< every cell */
    int has_index_range;     /**< index_range: [a, b) */
    size_t index_range[2];   /**< half-open cell index range */
    int has_x;               /**< x_cells: [a, b) */
    size_t x_range[2];       /**< half-open column range */
    int has_y;               /**< y_cells: [a, b) */
    size_t y_range[2];       /**< half-open row range */
    int has_x_um;            /**< x_um: [a, b) on cell centres */
    double x_um[2];          /**< its bounds */
    int has_y_um;            /**< y_um: [a, b) on cell centres */
    double y_um[2];          /**< its bounds */
    size_t *list;            /**< cells: [i, j, ...] */
    size_t n_list;           /**< entries in list */
    char *map_file;          /**< map: text file, one integer label per cell */
    long map_label;          /**< label selected in map_file */
    char **all_except;       /**< population names excluded (populations only) */
    size_t n_all_except;     /**< entries in all_except */
    int has_random;          /**< random: {fraction, seed} */
    double random_fraction;  /**< share of the tissue's cells, (0, 1] */
    uint64_t random_seed;    /**< seed of the draw */
} cdm_selector;

/** A named population. */
typedef struct {
    char *name;         /**< population name */
    cdm_selector sel;   /**< its cells */
} cdm_population_spec;

/** One module instance of a stage. */
typedef struct {
    cardem_stage stage;       /**< its stage */
    size_t index;             /**< position within the stage */
    char *module;             /**< module name */
    cdm_mark mark;            /**< where the instance is declared */
    cdm_mark module_mark;     /**< where its module name stands */
    char *population;         /**< population name, NULL: all cells */
    cdm_mark population_mark; /**< where the population name stands */
    long every;               /**< runs every `every` electrical steps */
    const cdm_ynode *node;    /**< the instance mapping (for parameters) */
    char **param_files;       /**< resolved paths of `params:` files */
    cdm_mark *param_file_marks; /**< where each was named */
    size_t n_param_files;     /**< entries */
    char *initial_state;      /**< state file (a checkpoint) to start from, or NULL */
    cdm_mark initial_state_mark; /**< where it was named */
} cdm_instance_spec;

/** One stimulus protocol. */
typedef struct {
    char *name;           /**< stimulus name */
    cdm_mark mark;        /**< where it is declared */
    double start_ms;      /**< first pulse onset */
    double period_ms;     /**< 0 for a single pulse */
    long count;           /**< number of pulses */
    double duration_ms;   /**< pulse duration */
    double amplitude_nA;  /**< pulse amplitude (positive depolarises) */
    char *population;     /**< population name, or NULL */
    cdm_selector region;  /**< cells (with a population: its cells inside the region) */
    int has_region;       /**< region given */
} cdm_stimulus_spec;

/** One probe: a cell whose fields and module states are traced. */
typedef struct {
    char *label;       /**< probe label, e.g. "1" or "centre" */
    cdm_mark mark;     /**< where it is declared */
    size_t cell;       /**< cell index */
    char **fields;     /**< field names */
    size_t n_fields;   /**< entries */
    cdm_mark *field_marks; /**< marks of field names */
    char **states;     /**< state names; {"all"} for every state */
    size_t n_states;   /**< entries */
    cdm_mark *state_marks; /**< marks of state names */
    double every_ms;   /**< sampling interval; 0: every step */
} cdm_probe_spec;

/** The output section. */
typedef struct {
    char *file;                /**< HDF5 output path; NULL: no output file */
    double flush_every_ms;     /**< flush interval (simulated time) */
    double snapshot_every_ms;  /**< 0: no snapshots */
    char **snapshot_fields;    /**< fields written as snapshots */
    cdm_mark *snapshot_marks;  /**< marks of snapshot field names */
    size_t n_snapshot_fields;  /**< entries */
    int snapshot_single;       /**< snapshot_precision: single (float32 on disk) */
    char *final_state;         /**< write the end state here (a checkpoint), or NULL */
} cdm_output_spec;

/** A validated pipeline. */
typedef struct {
    char *path;                 /**< pipeline file */
    char *dir;                  /**< its directory (for relative paths) */
    char *text;                 /**< its text, stored in output */
    cdm_ynode *root;            /**< the tree after --set overrides */
    char *description;          /**< optional one line */
    cdm_tissue_spec tissue;     /**< tissue */
    double duration_ms;         /**< simulated duration */
    double dt_ms;               /**< electrical time step */
    long n_steps;               /**< duration / dt */
    cdm_population_spec *pops;  /**< populations */
    size_t n_pops;              /**< entries */
    cdm_instance_spec *inst;    /**< instances in stage order */
    size_t n_inst;              /**< entries */
    cdm_stimulus_spec *stim;    /**< stimuli */
    size_t n_stim;              /**< entries */
    cdm_probe_spec *probes;     /**< probes */
    size_t n_probes;            /**< entries */
    cdm_output_spec output;     /**< output */
    char **overrides;           /**< the --set strings, stored in output */
    size_t n_overrides;         /**< entries */
} cdm_pipeline;

/** Read path, apply --set overrides, validate. 0 or status with err set. */
int cdm_pipeline_load(cdm_pipeline *p, const char *path, const char *const *sets, size_t n_sets, cdm_err *err);
/** Free everything. */
void cdm_pipeline_free(cdm_pipeline *p);

/** Pulse k (from 0) of stimulus s: it covers [*start_ms, *start_ms +
 *  *duration_ms), start_ms + k period_ms. 1 if the stimulus has a pulse k,
 *  0 if not (k < 0 or k >= count). The run applies the stimulus (run.c)
 *  and the output lists its pulses (/meta/stimuli) from this one schedule. */
int cdm_stimulus_pulse(const cdm_stimulus_spec *s, long k, double *start_ms, double *duration_ms);

/** 1 if stimulus s is on at t_ms, in a run of step dt_ms: t_ms lies in a
 *  pulse (to a tolerance that makes a pulse of n dt exactly n steps). */
int cdm_stimulus_on(const cdm_stimulus_spec *s, double t_ms, double dt_ms);
/** How many pulses of s start before end_ms (the same tolerance). */
long cdm_stimulus_pulses_before(const cdm_stimulus_spec *s, double end_ms, double dt_ms);

/** 1 if key of an instance mapping belongs to the core (module, params,
 *  population, every, initial_state), 0 if it is a module parameter. */
int cdm_instance_key_is_core(const char *key);

/** Find a file named in the pipeline: as given if absolute, else relative
 *  to base_dir, then base_dir/subdir, then the working directory, then the
 *  project's and the installed pipelines/params. */
char *cdm_resolve_data_file(const char *name, const char *base_dir, const char *subdir);

#endif
