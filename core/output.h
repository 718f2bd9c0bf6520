/* output.h — the run's HDF5 file: metadata, buffered time series (probe
 * traces) and chunked, compressed field snapshots, flushed at intervals so
 * a file left by a crash or an interrupt still opens. */
#ifndef CARDEM_CORE_OUTPUT_H
#define CARDEM_CORE_OUTPUT_H

#include <stddef.h>
#include <stdint.h>

#include "error.h"

/** The layout version of an output file, /meta's format_version
 *  (docs/output-format.md): the minor grows when the layout gains
 *  something, the major when something a reader relies on changes or goes. */
#define CDM_OUTPUT_FORMAT_VERSION "2.0"

/** An open output file. */
typedef struct cdm_output cdm_output;

/** Create the directories leading to path (like mkdir -p of its dirname). */
int cdm_mkdirs_for(const char *path);
/** Create path (directories included); refuses to run without it. */
int cdm_output_open(cdm_output **out, const char *path, cdm_err *err);
/** Store a string attribute `name` on group `group` (created if needed). */
int cdm_output_attr_string(cdm_output *o, const char *group, const char *name, const char *value);
/** Store a numeric attribute on group `group`. */
int cdm_output_attr_double(cdm_output *o, const char *group, const char *name, double value);
/** Store a 64-bit integer attribute on group `group`. */
int cdm_output_attr_int64(cdm_output *o, const char *group, const char *name, long long value);
/** Store a whole 1-D dataset of doubles with a unit attribute (NULL: "");
 *  an existing one of the same length is overwritten in place. */
int cdm_output_write_array(cdm_output *o, const char *path, const double *v, size_t n, const char *unit);
/** Store a whole 2-D dataset of int64, rows x cols, with a unit attribute. */
int cdm_output_write_int64_rows(cdm_output *o, const char *path, const int64_t *v, size_t rows, size_t cols,
                                const char *unit);
/** Store a string dataset (e.g. the pipeline text) with unit "text". */
int cdm_output_write_text(cdm_output *o, const char *path, const char *text);

/** Does path (a group or dataset) exist in the file? */
int cdm_output_exists(cdm_output *o, const char *path);

/** Declare a 1-D extendible series at path (parents created); id returned.
 *  chunk: the samples the run makes between two flushes (capped at 65536):
 *  a flush writes whole chunks only, so that no chunk is written twice and
 *  a killed run leaves every series readable up to its last flush. */
int cdm_output_series(cdm_output *o, const char *path, const char *unit, size_t chunk, size_t *id);
/** Append one sample to series id (buffered until the next flush). */
int cdm_output_series_push(cdm_output *o, size_t id, double value);

/** Declare a 2-D (time x cells) extendible snapshot dataset, stored in
 *  double or (single != 0) single precision. */
int cdm_output_snapshot(cdm_output *o, const char *path, const char *unit, size_t n_cells, int single, size_t *id);
/** Append one row (n_cells values) to snapshot id. */
int cdm_output_snapshot_push(cdm_output *o, size_t id, const double *row);

/** Write the buffered samples that fill whole chunks and flush the file. */
int cdm_output_flush(cdm_output *o, cdm_err *err);
/** Write every buffered sample, flush and close; returns the first error seen. */
int cdm_output_close(cdm_output *o, cdm_err *err);

#endif
