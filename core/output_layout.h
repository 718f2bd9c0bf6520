/* output_layout.h — the layout of a run's output file (output_layout.c;
 * docs/output-format.md), written through output.h. */
#ifndef CARDEM_CORE_OUTPUT_LAYOUT_H
#define CARDEM_CORE_OUTPUT_LAYOUT_H

#include <stddef.h>

#include "sim_impl.h"

/** The key of instance k under /meta/modules: "<stage>:<module>", with
 *  "@<population>" when it runs on a population and "#<n>" for the n-th
 *  (n >= 2) instance of the same stage, module and population. */
void cdm_instance_key(const cdm_sim *sim, size_t k, char *buf, size_t len);
/** /meta (the run resolved) and /tissue, at the start of a run. */
int cdm_output_meta(cdm_sim *sim);
/** /probes: every probe's series, attributes and traces. */
int cdm_output_probes_setup(cdm_sim *sim);
/** /fields: the snapshot datasets and their time axis. */
int cdm_output_snapshots_setup(cdm_sim *sim);
/** /analysis: the analysis instances' state arrays, at the end of a run. */
int cdm_output_analysis(cdm_sim *sim);

#endif
