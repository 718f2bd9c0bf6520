/* fuzz_pipeline.c — the pipeline loader and the linker (cdm_pipeline_load,
 * cdm_sim_build) under a fuzzer (libFuzzer: bench/run_fuzz.sh), and the
 * same entry point replayed over files by fuzz_replay.c in ctest.
 *
 * Each input is written to a file (the loader reads files) and loaded as a
 * pipeline; a pipeline that loads is linked against the built modules.
 * Beyond "no crash, no leak, no hang" it checks the core's contract: a
 * refusal carries its status and a message, a success carries none. */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "module_loader.h"
#include "pipeline.h"
#include "sim.h"

/* Linking allocates every state of every cell: the fuzzer looks for faults
 * in the logic, not for the memory a large tissue legitimately needs. */
#define FUZZ_MAX_LINK_CELLS 20000

static void contract(int rc, const cdm_err *err, const char *where)
{
    if ((rc != 0) != (err->status != 0) || (rc != 0 && (err->status != rc || err->msg[0] == '\0')) ||
        (rc == 0 && err->msg[0] != '\0')) {
        fprintf(stderr, "fuzz_pipeline: %s returned %d with error record %d '%s'\n", where, rc, err->status,
                err->msg);
        abort();
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static char path[128];
    static cdm_modpath mp;
    static int ready;
    if (!ready) {
        cdm_err e = {0};
        const char *dir = getenv("TMPDIR") ? getenv("TMPDIR") : "/tmp";
        snprintf(path, sizeof path, "%s/cardem-fuzz-%d.yaml", dir, (int)getpid());
        if (cdm_modpath_init(&mp, NULL, 0, &e) != 0) {
            fprintf(stderr, "fuzz_pipeline: %s\n", e.msg);
            abort();
        }
        ready = 1;
    }
    FILE *f = fopen(path, "wb");
    if (!f || fwrite(data, 1, size, f) != size || fclose(f) != 0) {
        perror(path);
        abort();
    }
    cdm_err err = {0};
    cdm_pipeline p;
    int rc = cdm_pipeline_load(&p, path, NULL, 0, &err);
    contract(rc, &err, "cdm_pipeline_load");
    if (!rc && p.tissue.n_cells <= FUZZ_MAX_LINK_CELLS) {
        cdm_sim *sim = NULL;
        cdm_run_options opt = {0};
        opt.threads = 1;
        opt.quiet = 1;
        rc = cdm_sim_build(&sim, &p, &mp, &opt, &err);
        contract(rc, &err, "cdm_sim_build");
        cdm_sim_free(sim);
    }
    if (getenv("CARDEM_FUZZ_VERBOSE")) /* what each input reached: replayed corpora are read by people too */
        fprintf(stderr, "fuzz_pipeline: %s\n", rc ? err.msg : "linked");
    cdm_pipeline_free(&p);
    unlink(path);
    return 0;
}
