/* selector.h — a pipeline's selectors evaluated into cell lists. */
#ifndef CARDEM_CORE_SELECTOR_H
#define CARDEM_CORE_SELECTOR_H

#include <stddef.h>
#include <stdint.h>

#include "error.h"
#include "pipeline.h"

struct cdm_tissue;

/** Resolve a selector to a sorted list of cells. `tissue` (the laid-out
 *  tissue: cell centres and bounding box) is needed by x_um/y_um selectors
 *  and may be NULL otherwise. */
int cdm_select_cells(const cdm_pipeline *p, const struct cdm_tissue *tissue, const cdm_selector *sel, size_t **cells,
                     size_t *n, cdm_err *err);

/** A sorted cell list as merged half-open ranges: *n_ranges rows of two
 *  values, [first, end), sorted, neither overlapping nor adjacent (the
 *  whole tissue is one row), in *ranges (malloc'd; free it). 0 or
 *  CARDEM_ENOMEM. */
int cdm_cell_ranges(const size_t *cells, size_t n, int64_t **ranges, size_t *n_ranges);

#endif
