/* cli.c — the cardem command: run, check, inspect. Only this file exits;
 * every error below it comes back as a status and one line of text.
 * Exit status: 0 success, 2 bad input (nothing written), 1 run failure,
 * 128+N stopped by signal N. */
#include <getopt.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "module_loader.h"
#include "pipeline.h"
#include "sim.h"

#ifndef CARDEM_VERSION
#define CARDEM_VERSION "unknown"
#endif

static const char usage[] =
    "usage: cardem run PIPELINE.yaml [options]     run a pipeline\n"
    "       cardem check PIPELINE.yaml [options]   validate and link a pipeline, run nothing\n"
    "       cardem inspect [MODULE] [--module-path DIR]\n"
    "                                              list modules, or show one's parameters and fields\n"
    "       cardem --version | --help\n"
    "options:\n"
    "  --set PATH=VALUE        override a pipeline value, e.g. --set stages.ionic.g_Na=7.8 (repeatable)\n"
    "  --module-path DIR[:DIR] search these directories first for modules (repeatable)\n"
    "  --threads N             threads for cell loops (default: all cores)\n"
    "  --output FILE           write the HDF5 output here instead of output.file\n"
    "  --checkpoint-every MS   write a checkpoint every MS of simulated time\n"
    "  --checkpoint FILE       checkpoint path (default: OUTPUT.ckpt.h5); also written at\n"
    "                          the end of the run and when a signal stops it\n"
    "  --restore FILE          start from a checkpoint written by the same pipeline\n"
    "  --quiet                 no progress line\n"
    "  --verbose               module debug messages\n"
    "  --check-every-step      look for NaN, infinity and states outside their physical range\n"
    "                          after every step (default: every 1 ms of simulated time; docs/reliability.md)\n"
    "  --predict-ms MS         check: run the first MS of the pipeline (output to a scratch file,\n"
    "                          deleted) and print the whole run's projected wall time\n";

static int exit_code(int status)
{
    switch (status) {
    case 0:
        return 0;
    case CARDEM_EINVAL:
    case CARDEM_ENOTFOUND:
    case CARDEM_EABI:
    case CARDEM_ELINK:
    case CARDEM_EUNSTABLE:
    case CARDEM_ESTATE:
        return 2;
    default:
        return 1;
    }
}

static void on_signal(int sig)
{
    cdm_sim_request_stop(sig);
}

/* ---- inspect ------------------------------------------------------------ */

static void list_one(void *arg, const char *path, const cdm_module *m, const cdm_err *err)
{
    int *count = arg;
    if (m)
        printf("  %-28s %-12s %-8s %s\n", m->desc->name, cdm_stage_name(m->desc->stage), m->desc->version,
               m->desc->summary);
    else
        printf("  %-28s refused: %s\n", path, err->msg);
    (*count)++;
}

static const char *access_name(cardem_field_access a)
{
    return a == CARDEM_FIELD_WRITE ? "write" : a == CARDEM_FIELD_READ ? "read" : "read (optional)";
}

static const char *type_name(cardem_param_type t)
{
    static const char *n[] = {"real", "int", "bool", "choice"};
    return (unsigned)t < 4 ? n[t] : "?";
}

static int inspect_one(const cdm_modpath *mp, const char *name)
{
    cdm_module m;
    cdm_err err = {0};
    if (cdm_module_open(mp, name, &m, &err) != 0) {
        size_t n = 0;
        char **names = cdm_module_names(mp, &n);
        const char *near = err.status == CARDEM_ENOTFOUND ? cdm_nearest(name, (const char *const *)names, n) : NULL;
        fprintf(stderr, "cardem: %s%s%s%s\n", err.msg, near ? "; did you mean '" : "", near ? near : "",
                near ? "'?" : "");
        cdm_strv_free(names);
        return exit_code(err.status);
    }
    const cardem_module_desc *d = m.desc;
    printf("%s %s (stage %s, ABI %u.%u)\n  %s\n  reference: %s\n  file: %s\n", d->name, d->version,
           cdm_stage_name(d->stage), d->abi_major, d->abi_minor, d->summary, d->reference, m.path);
    printf("\nparameters (%zu):\n", d->n_params);
    printf("  %-20s %-7s %-14s %-12s %-25s %s\n", "name", "type", "default", "unit", "range", "meaning");
    for (size_t i = 0; i < d->n_params; i++) {
        const cardem_param_decl *p = &d->params[i];
        char def[64], range[64];
        if (p->type == CARDEM_PARAM_CHOICE) {
            const char *c = p->choices;
            for (int k = 0; k < (int)p->default_value && strchr(c, '|'); k++)
                c = strchr(c, '|') + 1;
            snprintf(def, sizeof def, "%.*s", (int)(strchr(c, '|') ? (size_t)(strchr(c, '|') - c) : strlen(c)), c);
            snprintf(range, sizeof range, "%s", p->choices);
        } else if (p->type == CARDEM_PARAM_BOOL) {
            snprintf(def, sizeof def, "%s", p->default_value ? "true" : "false");
            snprintf(range, sizeof range, "true|false");
        } else {
            snprintf(def, sizeof def, "%.8g", p->default_value);
            snprintf(range, sizeof range, "[%g, %g]", p->min, p->max);
        }
        printf("  %-20s %-7s %-14s %-12s %-25s %s\n", p->name, type_name(p->type), def, p->unit, range, p->doc);
    }
    printf("\nfields (%zu):\n", d->n_fields);
    for (size_t i = 0; i < d->n_fields; i++)
        printf("  %-20s %-16s %-10s %s\n", d->fields[i].name, access_name(d->fields[i].access), d->fields[i].unit,
               d->fields[i].doc);
    cdm_module_close(&m);
    return 0;
}

/* ---- arguments ---------------------------------------------------------- */

typedef struct {
    const char *cmd;        /* run, check or inspect */
    const char **sets;      /* --set values */
    size_t n_sets;
    const char **mpaths;    /* --module-path values */
    size_t n_mpaths;
    cdm_run_options ro;     /* run options */
    int first;              /* index of the first operand in argv */
} cli_args;

/* Parse options after the command; -1 to go on, else the exit code. */
static int parse_args(int argc, char **argv, cli_args *a)
{
    static const struct option opts[] = {{"set", required_argument, 0, 's'},
                                         {"module-path", required_argument, 0, 'm'},
                                         {"threads", required_argument, 0, 't'},
                                         {"output", required_argument, 0, 'o'},
                                         {"checkpoint-every", required_argument, 0, 'c'},
                                         {"checkpoint", required_argument, 0, 'C'},
                                         {"restore", required_argument, 0, 'r'},
                                         {"quiet", no_argument, 0, 'q'},
                                         {"verbose", no_argument, 0, 'v'},
                                         {"check-every-step", no_argument, 0, 'k'},
                                         {"predict-ms", required_argument, 0, 'p'},
                                         {"help", no_argument, 0, 'h'},
                                         {0, 0, 0, 0}};
    char *end;
    int c;
    optind = 2;
    opterr = 0;
    while ((c = getopt_long(argc, argv, "", opts, NULL)) != -1) {
        switch (c) {
        case 's':
            a->sets[a->n_sets++] = optarg;
            break;
        case 'm':
            a->mpaths[a->n_mpaths++] = optarg;
            break;
        case 't':
            a->ro.threads = (int)strtol(optarg, &end, 10);
            if (*end || a->ro.threads < 1 || a->ro.threads > 1024) {
                fprintf(stderr, "cardem: --threads '%s' must be a whole number from 1 to 1024\n", optarg);
                return 2;
            }
            break;
        case 'o':
            a->ro.output_file = optarg;
            break;
        case 'c':
            a->ro.checkpoint_every_ms = strtod(optarg, &end);
            if (*end || !(a->ro.checkpoint_every_ms > 0)) {
                fprintf(stderr, "cardem: --checkpoint-every '%s' must be a positive number of ms\n", optarg);
                return 2;
            }
            break;
        case 'C':
            a->ro.checkpoint_file = optarg;
            break;
        case 'r':
            a->ro.restore_file = optarg;
            break;
        case 'q':
            a->ro.quiet = 1;
            break;
        case 'v':
            a->ro.verbose = 1;
            break;
        case 'k':
            a->ro.check_every_step = 1;
            break;
        case 'p':
            a->ro.predict_ms = strtod(optarg, &end);
            if (*end || !(a->ro.predict_ms > 0) || !isfinite(a->ro.predict_ms)) {
                fprintf(stderr, "cardem: --predict-ms '%s' must be a positive number of ms\n", optarg);
                return 2;
            }
            if (strcmp(argv[1], "check")) {
                fprintf(stderr, "cardem: --predict-ms is an option of cardem check (it times a sample, then "
                                "projects the run)\n");
                return 2;
            }
            break;
        case 'h':
            fputs(usage, stdout);
            return 0;
        default:
            fprintf(stderr, "cardem: unknown or incomplete option '%s' (cardem --help)\n", argv[optind - 1]);
            return 2;
        }
    }
    a->first = optind;
    return -1;
}

/* ---- commands ------------------------------------------------------------ */

static int cmd_inspect(const cdm_modpath *mp, int argc, char **argv, int first)
{
    int rc = 0;
    for (int i = first; i < argc && !rc; i++)
        rc = inspect_one(mp, argv[i]);
    if (first < argc)
        return rc;
    int count = 0;
    printf("modules (search path:");
    for (size_t i = 0; i < mp->n; i++)
        printf(" %s", mp->dirs[i]);
    printf("):\n");
    cdm_module_scan(mp, list_one, &count);
    if (!count)
        printf("  none found\n");
    return 0;
}

/* run or check one pipeline; returns the exit code. */
static int cmd_run(const cdm_modpath *mp, const cli_args *a, const char *path)
{
    cdm_err err = {0};
    cdm_pipeline p;
    cdm_sim *sim = NULL;
    int ran = 0;
    struct timespec t0, t1;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    int rc = cdm_pipeline_load(&p, path, a->sets, a->n_sets, &err);
    if (!rc)
        rc = cdm_sim_build(&sim, &p, mp, &a->ro, &err);
    clock_gettime(CLOCK_MONOTONIC, &t1);
    if (!rc && !strcmp(a->cmd, "check")) {
        printf("%s: ok (%zu cells, %ld steps of %g ms)\n", path, cdm_sim_n_cells(sim), p.n_steps, p.dt_ms);
        cdm_sim_describe(sim, stdout);
        if (a->ro.predict_ms > 0) {
            fflush(stdout);
            double setup = (double)(t1.tv_sec - t0.tv_sec) + 1e-9 * (double)(t1.tv_nsec - t0.tv_nsec);
            rc = cdm_sim_predict(sim, setup, stdout, &err);
            ran = rc != 0 && rc != CARDEM_EINVAL;
        }
    } else if (!rc) {
        struct sigaction sa;
        memset(&sa, 0, sizeof sa);
        sa.sa_handler = on_signal;
        sigaction(SIGINT, &sa, NULL);
        sigaction(SIGTERM, &sa, NULL);
        /* A reader of stdout/stderr that has gone (`| head`, a killed
         * parent) must not kill the run before its output file is
         * finished: the summary line is written before the analyses'
         * results, so SIGPIPE lost them. Writes to a closed pipe now fail
         * with EPIPE and the run goes on. */
        signal(SIGPIPE, SIG_IGN);
        rc = cdm_sim_run(sim, &err);
        ran = 1;
        if (cdm_sim_output_path(sim) && (rc == 0 || cdm_sim_steps_done(sim) > 0))
            fprintf(stderr, "cardem: output: %s\n", cdm_sim_output_path(sim));
    }
    int code = exit_code(rc);
    if (rc == CARDEM_EINTR && cdm_sim_stop_signal())
        code = 128 + cdm_sim_stop_signal();
    else if (rc && ran)
        code = 1; /* bad input is refused before running; a run that fails is a run failure */
    if (rc)
        fprintf(stderr, "cardem: error: %s\n", err.msg[0] ? err.msg : cdm_strerror(rc));
    cdm_sim_free(sim);
    cdm_pipeline_free(&p);
    return code;
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        fputs(usage, stderr);
        return 2;
    }
    const char *cmd = argv[1];
    if (!strcmp(cmd, "--help") || !strcmp(cmd, "-h") || !strcmp(cmd, "help")) {
        fputs(usage, stdout);
        return 0;
    }
    if (!strcmp(cmd, "--version")) {
        printf("cardem %s (module ABI %d.%d)\n", CARDEM_VERSION, CARDEM_ABI_MAJOR, CARDEM_ABI_MINOR);
        return 0;
    }
    if (strcmp(cmd, "run") && strcmp(cmd, "check") && strcmp(cmd, "inspect")) {
        fprintf(stderr, "cardem: unknown command '%s'; use run, check or inspect (cardem --help)\n", cmd);
        return 2;
    }
    cli_args a = {.cmd = cmd};
    a.sets = calloc((size_t)argc, sizeof *a.sets);
    a.mpaths = calloc((size_t)argc, sizeof *a.mpaths);
    cdm_modpath mp = {0};
    cdm_err err = {0};
    int code = !a.sets || !a.mpaths ? 1 : parse_args(argc, argv, &a);
    if (code < 0 && cdm_modpath_init(&mp, a.mpaths, a.n_mpaths, &err) != 0) {
        fprintf(stderr, "cardem: %s\n", err.msg);
        code = 1;
    }
    if (code < 0 && !strcmp(cmd, "inspect")) {
        code = cmd_inspect(&mp, argc, argv, a.first);
    } else if (code < 0 && a.first != argc - 1) {
        fprintf(stderr, "cardem: %s takes exactly one pipeline file (cardem --help)\n", cmd);
        code = 2;
    } else if (code < 0) {
        code = cmd_run(&mp, &a, argv[a.first]);
    }
    cdm_modpath_free(&mp);
    free(a.sets);
    free(a.mpaths);
    return code;
}
