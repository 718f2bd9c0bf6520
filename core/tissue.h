/* tissue.h — the tissue laid out from the pipeline's tissue section: cell
 * centres, the 9-particle clump of each cell, the particle bonds of the
 * bonding rule and the cell neighbour graph they give. One implementation,
 * used by every mechanics module (static grid and DEM), so that electrical
 * and electro-mechanical cases run on the same network.
 *
 * Geometry (Brocklehurst et al. 2017 section 2.3; docs/models/tissue.md):
 * fibre ix is the column x = (ix + 1/2) w; its cells are stacked along y
 * from the fibre's offset o_ix, cell iy centred at o_ix + (iy + 1/2) L.
 * The fibres layout draws o_ix uniformly in [0, L) from a counter-based
 * stream of (seed, ix), so the tissue depends on the seed only (not on
 * threads or order). A cell's clump: n discs of radius r = w/2 on the axis,
 * spacing s = (L - 2r)/(n - 1), so the clump spans L end to end. Particles
 * of different cells are bonded when their surface gap d - 2r <= g r. */
#ifndef CARDEM_CORE_TISSUE_H
#define CARDEM_CORE_TISSUE_H

#include <stddef.h>

#include "cardem/module.h"
#include "error.h"
#include "pipeline.h"

/** A laid-out tissue: the public view plus the arrays it points to. */
typedef struct cdm_tissue cdm_tissue;

/** Lay out the tissue of spec, find its bonds and build its graph. */
int cdm_tissue_build(const cdm_tissue_spec *spec, cdm_tissue **out, cdm_err *err);
/** Free (NULL is fine). */
void cdm_tissue_free(cdm_tissue *t);

/** "cells", "grid" or "fibres": the layout's name in pipelines and output. */
const char *cdm_layout_name(cardem_layout layout);

/** The public, read-only view handed to modules. */
const cardem_tissue *cdm_tissue_view(const cdm_tissue *t);
/** The neighbour graph of the bonding rule. */
const cardem_graph *cdm_tissue_graph(const cdm_tissue *t);
/** Bounding box of the cells (um): x0, x1, y0, y1. */
void cdm_tissue_bbox(const cdm_tissue *t, double box[4]);

/** Histogram of the graph's degrees: hist[k] cells with k neighbours,
 *  k = 0..max_degree (hist has max_degree + 1 entries, caller frees). */
size_t *cdm_graph_degree_histogram(const cardem_graph *g);

/** Uniform draw in [0, 1) number k of the counter-based stream of seed
 *  (splitmix64): fibre offsets, the random selector. */
double cdm_unit_uniform(uint64_t seed, uint64_t k);

/** Position of particle p of cell c at the reference length (um). */
void cdm_tissue_particle(const cardem_tissue *t, size_t c, unsigned p, double *x_um, double *y_um);

#endif
