/*
 * cardem/module.h — the whole module ABI of cardem, in one header.
 *
 * A module is a shared object exporting one function, made by
 * CARDEM_MODULE_DEFINE(desc), that returns a const descriptor. The core
 * hands each module instance a host table of function pointers (logging,
 * errors, field lookup, parallel-for), so modules never link against core
 * symbols (the Redis-modules model). This header includes nothing from the
 * core and may be copied into out-of-tree module projects.
 *
 * Versioning: a module built against ABI major M, minor m loads in a core
 * with the same major and a minor >= m. Structs that may grow carry their
 * size or version in their first fields.
 *
 * History: 1.0 first ABI; 1.1 adds the tissue geometry (cardem_tissue),
 * the neighbour graph (cardem_graph) and the host functions tissue, graph
 * and publish_graph; 1.2 adds field_writers (does a peer supply an optional
 * read?); 1.3 adds host->cost; 1.4 adds the descriptor's state_range (the
 * physical range of each published state, checked by the core).
 */
#ifndef CARDEM_MODULE_H
#define CARDEM_MODULE_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/** ABI major version: a change breaks every existing module. */
#define CARDEM_ABI_MAJOR 1
/** ABI minor version: additions that older modules do not see. */
#define CARDEM_ABI_MINOR 4

/** Name of the one symbol a module shared object exports. */
#define CARDEM_MODULE_SYMBOL "cardem_module_descriptor"

/** Marks a symbol as exported from a module built with -fvisibility=hidden. */
#if defined(__GNUC__)
#define CARDEM_EXPORT __attribute__((visibility("default")))
#else
#define CARDEM_EXPORT
#endif

/* ------------------------------------------------------------------ */
/* Status codes (negative, libuv style; 0 is success).                 */
/* ------------------------------------------------------------------ */

/** X-macro list of status codes: one list makes the enum and the messages. */
#define CARDEM_STATUS_LIST(X)                                              \
    X(CARDEM_OK, 0, "success")                                             \
    X(CARDEM_EINVAL, -1, "invalid argument or input")                      \
    X(CARDEM_ENOMEM, -2, "out of memory")                                  \
    X(CARDEM_EIO, -3, "input/output error")                                \
    X(CARDEM_ENOTFOUND, -4, "not found")                                   \
    X(CARDEM_EABI, -5, "module ABI mismatch")                              \
    X(CARDEM_ELINK, -6, "field link error")                                \
    X(CARDEM_EUNSTABLE, -7, "numerically unstable configuration")          \
    X(CARDEM_ENUMERIC, -8, "numerical failure (NaN or overflow)")          \
    X(CARDEM_EINTR, -9, "interrupted")                                     \
    X(CARDEM_ESTATE, -10, "state mismatch")

/** Status codes returned by core and module functions. */
typedef enum {
#define CARDEM_STATUS_ENUM_(name, value, msg) name = value,
    CARDEM_STATUS_LIST(CARDEM_STATUS_ENUM_)
#undef CARDEM_STATUS_ENUM_
} cardem_status;

/* ------------------------------------------------------------------ */
/* Stages                                                              */
/* ------------------------------------------------------------------ */

/** The stages of the fixed cycle, in the order the scheduler runs them. */
typedef enum {
    CARDEM_STAGE_COUPLING = 0,    /**< cell-to-cell currents (gap junctions) */
    CARDEM_STAGE_IONIC = 1,       /**< membrane models: Vm, Cai */
    CARDEM_STAGE_SAC = 2,         /**< stretch-activated currents */
    CARDEM_STAGE_MYOFILAMENT = 3, /**< active force, sarcomere length */
    CARDEM_STAGE_MECHANICS = 4,   /**< tissue motion, strain, neighbour graph */
    CARDEM_STAGE_ANALYSIS = 5,    /**< observers; write no field others read */
    CARDEM_STAGE_COUNT_ = 6       /**< number of stages (not a stage) */
} cardem_stage;

/* ------------------------------------------------------------------ */
/* Parameters                                                          */
/* ------------------------------------------------------------------ */

/** Type of a module parameter. Every value reaches the module as a double. */
typedef enum {
    CARDEM_PARAM_REAL = 0,   /**< a real number */
    CARDEM_PARAM_INT = 1,    /**< an integer (passed as an exact double) */
    CARDEM_PARAM_BOOL = 2,   /**< true/false (passed as 1.0 / 0.0) */
    CARDEM_PARAM_CHOICE = 3  /**< one of `choices` (passed as its index) */
} cardem_param_type;

/** Declaration of one parameter. */
typedef struct {
    const char *name;          /**< YAML key, e.g. "g_Na" */
    cardem_param_type type;    /**< value type */
    double default_value;      /**< default (choice: index into choices) */
    const char *unit;          /**< unit, "1" for dimensionless */
    double min;                /**< smallest allowed value (inclusive) */
    double max;                /**< largest allowed value (inclusive) */
    const char *doc;           /**< one line: meaning and source */
    const char *choices;       /**< CHOICE only: "RA|PM|CT"; else NULL */
} cardem_param_decl;

/* ------------------------------------------------------------------ */
/* Fields                                                              */
/* ------------------------------------------------------------------ */

/** How a module uses a field. */
typedef enum {
    CARDEM_FIELD_READ = 0,          /**< must have a writer for my cells */
    CARDEM_FIELD_WRITE = 1,         /**< I write it for my cells */
    CARDEM_FIELD_READ_OPTIONAL = 2  /**< read; zero where nobody writes it */
} cardem_field_access;

/** Declaration of one per-cell field a module uses. */
typedef struct {
    const char *name;            /**< e.g. "Vm" */
    const char *unit;            /**< e.g. "mV"; readers and writer must agree */
    cardem_field_access access;  /**< read, write, optional read */
    const char *doc;             /**< one line */
} cardem_field_decl;

/* ------------------------------------------------------------------ */
/* State arrays (what a module publishes for output and checkpoints)   */
/* ------------------------------------------------------------------ */

/**
 * One named state array of a module instance. Everything an instance
 * needs to continue a run must be published this way: the core saves and
 * restores exactly these arrays (bit for bit) and lets probes record them.
 */
typedef struct {
    const char *name;   /**< e.g. "m", "Nai" */
    const char *unit;   /**< e.g. "1", "mM" */
    double *data;       /**< the module's own storage */
    size_t length;      /**< number of doubles (usually the population size) */
    int per_cell;       /**< 1: data[k] belongs to population cell k */
} cardem_state_array;

/**
 * The physical range of state array `a` of an instance, numbered as
 * states() fills them (ABI 1.4): set *min_value and *max_value (inclusive;
 * -INFINITY / INFINITY where a side is unbounded) and return 1, or return 0
 * when the state has no range. A gate is a fraction of channels: [0, 1]; a
 * concentration cannot be negative: [0, INFINITY). The core checks every
 * bounded state wherever it checks for NaN (every 1 ms of simulated time and
 * each flush, or each step with `cardem run --check-every-step`) and stops
 * the run naming the module,
 * state, cell, value and time when one lies beyond a bound by more than
 * 1e-9 (1 + |bound|) (round-off of an exact scheme stays far inside that).
 */
typedef int (*cardem_state_range_fn)(void *inst, size_t a, double *min_value, double *max_value);

/* ------------------------------------------------------------------ */
/* Tissue geometry and the neighbour graph (ABI 1.1)                   */
/* ------------------------------------------------------------------ */

struct cardem_graph;

/** Tissue layouts. */
typedef enum {
    CARDEM_LAYOUT_CELLS = 0,  /**< independent cells, no geometry, no neighbours */
    CARDEM_LAYOUT_GRID = 1,   /**< cells_x fibres of cells_y cells, no offsets */
    CARDEM_LAYOUT_FIBRES = 2  /**< fibres with a seeded random offset each */
} cardem_layout;

/**
 * The tissue as laid out by the core, before any motion (read-only).
 *
 * Cells of the grid and fibre layouts: cell index c = row * cells_x + fibre;
 * fibres are vertical (the cell axis is +y); row 0 is the bottom of its
 * fibre. Each cell is a clump of `particles_per_cell` discs of radius
 * `particle_radius_um` whose centres lie on the cell axis, evenly spaced
 * by `particle_spacing_um`, particle p at
 *     (x[c], y[c] + (p - (particles_per_cell - 1) / 2) * particle_spacing_um),
 * so the clump spans the cell length end to end. Bonds are the particle
 * pairs of different cells whose surface gap is <= bond_gap_factor * r.
 */
typedef struct {
    size_t size;                  /**< sizeof(cardem_tissue) in the core */
    cardem_layout layout;         /**< layout kind */
    size_t n_cells;               /**< cells */
    size_t cells_x;               /**< fibres (columns) */
    size_t cells_y;               /**< cells per fibre (rows) */
    double cell_length_um;        /**< cell length, along the fibre (y) */
    double cell_width_um;         /**< cell width (x) */
    const double *x_um;           /**< [n_cells] cell centre x */
    const double *y_um;           /**< [n_cells] cell centre y */
    const double *fibre_offset_um; /**< [cells_x] vertical offset of each fibre */
    uint32_t particles_per_cell;  /**< particles in a clump (0 for CELLS) */
    double particle_radius_um;    /**< disc radius at the reference length */
    double particle_spacing_um;   /**< distance of neighbouring centres in a clump */
    double bond_gap_factor;       /**< bond when surface gap <= factor * radius */
    size_t n_bonds;               /**< particle pairs bonded by the rule */
    const uint32_t *bond_cell;    /**< [2 n_bonds] cells of bond b: 2b, 2b+1 (first < second) */
    const uint8_t *bond_particle; /**< [2 n_bonds] their particle numbers */
    const struct cardem_graph *bond_graph; /**< cells joined by >= 1 bond (what static_grid publishes) */
} cardem_tissue;

/**
 * An undirected neighbour graph over all cells in compressed rows: the
 * neighbours of cell c are neighbours[offsets[c] .. offsets[c+1]), sorted,
 * without c itself; each pair appears in both rows.
 */
typedef struct cardem_graph {
    size_t n_cells;               /**< rows */
    const uint32_t *offsets;      /**< [n_cells + 1] */
    const uint32_t *neighbours;   /**< [offsets[n_cells]] */
    size_t max_degree;            /**< largest row length */
    uint64_t version;             /**< changes whenever the graph changes */
} cardem_graph;

/* ------------------------------------------------------------------ */
/* Host table: what the core offers a module.                          */
/* ------------------------------------------------------------------ */

/** Log levels for cardem_host.log. */
typedef enum {
    CARDEM_LOG_ERROR = 0,
    CARDEM_LOG_WARN = 1,
    CARDEM_LOG_INFO = 2,
    CARDEM_LOG_DEBUG = 3
} cardem_log_level;

/** Body of a parallel loop over [begin, end); must not depend on the split. */
typedef void (*cardem_range_fn)(void *arg, size_t begin, size_t end);

/** Function table the core passes to every module instance. */
typedef struct cardem_host {
    uint32_t abi_major;   /**< core's CARDEM_ABI_MAJOR */
    uint32_t abi_minor;   /**< core's CARDEM_ABI_MINOR */
    size_t size;          /**< sizeof(cardem_host) in the core */

    /** Log a message (printf format). */
    void (*log)(void *hctx, cardem_log_level level, const char *fmt, ...)
#if defined(__GNUC__)
        __attribute__((format(printf, 3, 4)))
#endif
        ;
    /** Record an error message for the user (one line, says what to do);
     *  the core prefixes the pipeline position and instance name, so do
     *  not repeat them. Returns `status`: `return host->error(...)`. */
    int (*error)(void *hctx, int status, const char *fmt, ...)
#if defined(__GNUC__)
        __attribute__((format(printf, 3, 4)))
#endif
        ;
    /** Field this module declared as read or optional read (length: all
     *  cells of the tissue). NULL and an error if undeclared. */
    const double *(*field_in)(void *hctx, const char *name);
    /** Field this module declared as written. NULL and an error otherwise. */
    double *(*field_out)(void *hctx, const char *name);
    /** Run fn over [0, n) in chunks on the core's threads; returns status.
     *  Each thread gets one contiguous chunk, in order; a loop of fewer
     *  than 64 items a thread runs whole on the calling thread, so a few
     *  coarse tasks are spread over many items each (dem_run_tasks). */
    int (*parallel_for)(void *hctx, size_t n, cardem_range_fn fn, void *arg);

    /* ABI 1.1 */
    /** The tissue layout and its bonds (valid for the run). */
    const cardem_tissue *(*tissue)(void *hctx);
    /** The neighbour graph published by the mechanics stage; NULL and an
     *  error when no mechanics module publishes one. Valid from init on
     *  (mechanics modules publish in create); check `version` each step if
     *  the graph may change. */
    const cardem_graph *(*graph)(void *hctx);
    /** Publish (or republish after a change) the graph of the tissue; only
     *  mechanics-stage instances may. The core keeps the pointer: the
     *  caller keeps the arrays alive and bumps `version` on change. */
    int (*publish_graph)(void *hctx, const cardem_graph *graph);

    /* ABI 1.2 */
    /** How many cells of this instance's population have a writer of
     *  field `name` (0 .. n_cells), which the instance declared as a read
     *  or optional read; negative status and an error when it did not.
     *  Fixed once the pipeline is linked (valid from init on). Lets a
     *  module model a quantity itself only when no peer supplies it (e.g.
     *  an ionic model hands its troponin buffer to the myofilament model
     *  that writes J_TRPN). */
    long (*field_writers)(void *hctx, const char *name);

    /* ABI 1.3 */
    /** For the run-time prediction (`cardem check --predict-ms`), called
     *  from the step op: `wall_s` of the step now running went to work that
     *  recurs every `every_steps` steps of the run (counted from step 0),
     *  or happens once (`every_steps` 0) - e.g. a matrix ordering, once,
     *  and its factorization, kept for some steps. The prediction counts
     *  such work as often as the whole run does it, instead of in
     *  proportion to the sample. Returns a negative status and an error for
     *  a negative time or period, or a call outside the step op. Modules
     *  check `host->abi_minor >= 3` before calling it. */
    int (*cost)(void *hctx, double wall_s, long every_steps);
} cardem_host;

/* ------------------------------------------------------------------ */
/* Instance context and ops                                            */
/* ------------------------------------------------------------------ */

/** What the core tells a module instance at create time. */
typedef struct {
    const cardem_host *host;  /**< the host table */
    void *hctx;               /**< first argument to every host function */
    const char *instance;     /**< e.g. "ionic[0]" or "ionic:fibroblasts" */
    size_t n_cells_total;     /**< cells in the tissue (field length) */
    size_t n_cells;           /**< cells in this instance's population */
    const size_t *cells;      /**< population: indices into fields, sorted */
    const double *params;     /**< one value per declared parameter */
    double dt_ms;             /**< this instance's step (dt * every) */
    uint64_t seed;            /**< seed of the run, for reproducible streams */
} cardem_module_ctx;

/**
 * Operations of a module. create, step, states and destroy are required;
 * init and restored may be NULL.
 */
typedef struct {
    /** Allocate an instance; validate parameters and dt against the
     *  module's own limits (return CARDEM_EUNSTABLE with host->error). */
    int (*create)(const cardem_module_ctx *ctx, void **inst);
    /** Bind fields and write initial values of written fields. Called after
     *  every instance is created and the pipeline is linked. */
    int (*init)(void *inst);
    /** Advance the population from t_ms to t_ms + dt_ms (dt_ms = dt * every).
     *  An analysis instance sees the fields at t_ms + dt_ms; its previous
     *  call saw them at t_ms (with every k it runs on the steps that end a
     *  multiple of k). */
    int (*step)(void *inst, double t_ms, double dt_ms);
    /** Number of state arrays; with out != NULL, fill out[0..n-1]. The
     *  arrays must stay valid for the instance's life. */
    size_t (*states)(void *inst, cardem_state_array *out);
    /** Called after the core wrote restored values into the state arrays
     *  (checkpoint, initial_state), to rebuild derived data. */
    int (*restored)(void *inst);
    /** Free the instance. */
    void (*destroy)(void *inst);
} cardem_module_ops;

/** The descriptor a module exports. abi_major and abi_minor come first so
 *  the core can read them before trusting the rest. */
typedef struct cardem_module_desc {
    uint32_t abi_major;                 /**< CARDEM_ABI_MAJOR at build */
    uint32_t abi_minor;                 /**< CARDEM_ABI_MINOR at build */
    const char *name;                   /**< unique, e.g. "courtemanche1998" */
    const char *version;                /**< module version, e.g. "1.0.0" */
    cardem_stage stage;                 /**< which stage it belongs to */
    const char *summary;                /**< one line */
    const char *reference;              /**< literature reference */
    const cardem_param_decl *params;    /**< parameter table */
    size_t n_params;                    /**< entries in params */
    const cardem_field_decl *fields;    /**< field table */
    size_t n_fields;                    /**< entries in fields */
    cardem_module_ops ops;              /**< operations */
    cardem_state_range_fn state_range;  /**< ABI 1.4; may be NULL (no ranges) */
    void *reserved[3];                  /**< zero; room to grow in a minor */
} cardem_module_desc;

/** Signature of the exported descriptor function. */
typedef const cardem_module_desc *(*cardem_module_entry_fn)(void);

/** Defines the one exported symbol of a module from a descriptor variable. */
#define CARDEM_MODULE_DEFINE(desc_variable)                                 \
    CARDEM_EXPORT const cardem_module_desc *cardem_module_descriptor(void); \
    CARDEM_EXPORT const cardem_module_desc *cardem_module_descriptor(void)  \
    {                                                                       \
        return &(desc_variable);                                            \
    }

/** Number of entries of a static array (for n_params, n_fields). */
#define CARDEM_COUNT(array) (sizeof(array) / sizeof((array)[0]))

#ifdef __cplusplus
}
#endif

#endif /* CARDEM_MODULE_H */
