/* test_pipeline.c — core/pipeline.c: every class of bad input refused at
 * the right file:line:column with a hint; good pipelines read into the
 * expected specs; selectors resolved to cells; --set overrides; parameter
 * precedence (defaults < params files in order < inline keys < --set). */
#include <math.h>
#include <sys/stat.h>

#include "selector.h"
#include "sim_impl.h"
#include "tissue.h"
#include "test_util.h"

/* ---- helpers ------------------------------------------------------------ */

#define col_of tu_col_of

static int load(cdm_pipeline *p, const char *text, const char *const *sets, size_t n_sets, cdm_err *err)
{
    memset(err, 0, sizeof *err);
    const char *path = tu_write("p.yaml", text);
    return cdm_pipeline_load(p, path, sets, n_sets, err);
}

/* Load text with --set overrides; expect status, a message starting with
 * file:line:col of token (line 0: "file: "), and containing needle. */
static void refused_set(const char *text, const char *const *sets, size_t n_sets, int status, const char *file,
                        int line, const char *token, const char *needle)
{
    cdm_pipeline p;
    cdm_err err;
    int rc = load(&p, text, sets, n_sets, &err);
    ck_assert_msg(rc == status, "status %d, expected %d, for\n%s\nmessage: %s", rc, status, text, err.msg);
    ck_assert_int_eq(err.status, status);
    int col = line > 0 ? col_of(text, line, token) : 0;
    tu_assert_at(err.msg, file ? file : tu_path("p.yaml"), line, col);
    tu_assert_has(err.msg, needle);
    cdm_pipeline_free(&p);
}

static void refused(const char *text, int line, const char *token, const char *needle)
{
    refused_set(text, NULL, 0, CARDEM_EINVAL, NULL, line, token, needle);
}

static void accepted(cdm_pipeline *p, const char *text)
{
    cdm_err err;
    int rc = load(p, text, NULL, 0, &err);
    ck_assert_msg(rc == 0, "refused:\n%s\nmessage: %s", text, err.msg);
}

#define HEAD "tissue: {layout: cells, count: 8}\ntime: {duration_ms: 10, dt_ms: 0.02}\n"
#define STAGES "stages:\n  ionic: {module: test_writer}\n"
#define BASE HEAD STAGES

/* ---- bad input ---------------------------------------------------------- */

START_TEST(unknown_top_level_key)
{
    refused(BASE "stagez: 1\n", 5, "stagez", "unknown key 'stagez' in the pipeline; did you mean 'stages'?");
    refused(BASE "outptu: {file: x.h5}\n", 5, "outptu", "did you mean 'output'?");
    refused(BASE "zzzzzzzzzz: 1\n", 5, "zzz",
            "valid keys: description, tissue, time, populations, stages, stimuli, probes, output");
}
END_TEST

START_TEST(unknown_section_keys)
{
    refused("tissue: {layout: cells, count: 8, sede: 3}\ntime: {duration_ms: 10, dt_ms: 0.02}\n" STAGES, 1, "sede",
            "unknown key 'sede' in tissue; did you mean 'seed'?");
    refused("tissue: {layout: cells, count: 8}\ntime: {duration_ms: 10, dtms: 0.02}\n" STAGES, 2, "dtms",
            "unknown key 'dtms' in time; did you mean 'dt_ms'?");
    refused(HEAD "populations:\n  left: {index_rnge: [0, 4]}\n" STAGES, 4, "index_rnge",
            "unknown key 'index_rnge' in populations.left; did you mean 'index_range'?");
    refused(HEAD "stages:\n  ionc: {module: test_writer}\n", 4, "ionc",
            "unknown key 'ionc' in stages; did you mean 'ionic'?");
    refused(BASE "stimuli:\n  - {name: s, t_ms: 1, duration_ms: 1, amplitude: 2}\n", 6, "amplitude",
            "unknown key 'amplitude' in stimuli[0]; did you mean 'amplitude_nA'?");
    refused(BASE "stimuli:\n  - {name: s, t_ms: 1, duration_ms: 1, amplitude_nA: 2, region: {cell: [0]}}\n", 6,
            "cell:", "unknown key 'cell' in stimuli[0].region; did you mean 'cells'?");
    refused(BASE "stimuli:\n  - {name: s, t_ms: 1, duration_ms: 1, amplitude_nA: 2, region: {all_except: [a]}}\n",
            6, "all_except", "unknown key 'all_except' in stimuli[0].region");
    refused(BASE "probes:\n  - {label: a, cell: 0, feilds: [Vm]}\n", 6, "feilds",
            "unknown key 'feilds' in probes[0]; did you mean 'fields'?");
    refused(BASE "output: {file: o.h5, flush_ms: 10}\n", 5, "flush_ms",
            "unknown key 'flush_ms' in output; valid keys: file, flush_every_ms, snapshot_every_ms, snapshot_fields");
}
END_TEST

START_TEST(wrong_types)
{
    refused("tissue: [cells, 8]\ntime: {duration_ms: 10, dt_ms: 0.02}\n" STAGES, 1, "[",
            "tissue must be a mapping (key: value), not a list");
    refused(BASE "stimuli: {name: s}\n", 5, "{", "stimuli must be a list, not a mapping (key: value)");
    refused(BASE "probes: cell\n", 5, "cell", "probes must be a list, not a single value");
    refused(HEAD "populations: [a, b]\n" STAGES, 3, "[", "populations must be a mapping (key: value), not a list");
    refused(HEAD "stages:\n  ionic: test_writer\n", 4, "test_writer",
            "stages.ionic must be a mapping (key: value), not a single value");
    refused(HEAD "stages:\n  ionic: []\n", 4, "[]", "stages.ionic is an empty list; remove it");
    refused("tissue: {layout: cells, count: 8}\ntime: {duration_ms: [10], dt_ms: 0.02}\n" STAGES, 2, "[10]",
            "time.duration_ms must be a single value, not a list");
    refused("tissue: {layout: cells, count: eight}\ntime: {duration_ms: 10, dt_ms: 0.02}\n" STAGES, 1, "eight",
            "tissue.count must be a whole number, not 'eight'");
    refused("tissue: {layout: cells, count: 8}\ntime: {duration_ms: 10, dt_ms: 0.02 s}\n" STAGES, 2, "0.02 s",
            "wrong unit 's' for time.dt_ms: it is in ms; convert the value to ms");
    refused(HEAD "stages:\n  ionic: {module: test_writer, every: 1.5}\n", 4, "1.5",
            "stages.ionic.every must be a whole number");
    refused("- a\n- b\n", 1, "-", "a pipeline file must be a mapping (key: value), not a list");
}
END_TEST

START_TEST(out_of_range)
{
    refused("tissue: {layout: cells, count: 8}\ntime: {duration_ms: 10, dt_ms: 0}\n" STAGES, 2, "0}",
            "time.dt_ms = 0 is out of range [1e-06, 10]");
    refused("tissue: {layout: cells, count: 8}\ntime: {duration_ms: -10, dt_ms: 0.02}\n" STAGES, 2, "-10",
            "time.duration_ms = -10 is out of range");
    refused("tissue: {layout: cells, count: -3}\ntime: {duration_ms: 10, dt_ms: 0.02}\n" STAGES, 1, "-3",
            "tissue.count = -3 is out of range [1, 100000000]");
    refused("tissue: {layout: cells, count: 0}\ntime: {duration_ms: 10, dt_ms: 0.02}\n" STAGES, 1, "0}",
            "tissue.count = 0 is out of range");
    refused("tissue: {layout: cells, count: 8, seed: -1}\ntime: {duration_ms: 10, dt_ms: 0.02}\n" STAGES, 1, "-1",
            "tissue.seed = -1 is out of range");
    refused("tissue: {layout: cells, count: 8, cell_length_um: 0.5 um}\ntime: {duration_ms: 10, dt_ms: 0.02}\n" STAGES,
            1, "0.5", "tissue.cell_length_um = 0.5 is out of range [1, 1000]");
    refused(HEAD "stages:\n  ionic: {module: test_writer, every: 0}\n", 4, "0}",
            "stages.ionic.every = 0 is out of range [1, 1000000]");
    refused(BASE "stimuli:\n  - {name: s, start_ms: 0, period_ms: 5, count: 2, duration_ms: 5, amplitude_nA: 1}\n", 6,
            "{", "stimuli[0] 's': duration_ms 5 must be shorter than period_ms 5");
    refused(BASE "stimuli:\n  - {name: s, t_ms: 0, duration_ms: 1, amplitude_nA: 5000}\n", 6, "5000",
            "stimuli[0].amplitude_nA = 5000 is out of range [-1000, 1000]");
    refused(BASE "stimuli:\n  - {name: s, start_ms: 0, period_ms: 5, count: 0, duration_ms: 1, amplitude_nA: 1}\n", 6,
            "0, dur", "stimuli[0].count = 0 is out of range");
}
END_TEST

START_TEST(duration_not_multiple)
{
    refused("tissue: {layout: cells, count: 8}\ntime: {duration_ms: 10.01, dt_ms: 0.02}\n" STAGES, 2, "10.01",
            "time.duration_ms = 10.01 is not a whole number of steps of dt_ms = 0.02");
    refused(BASE "probes:\n  - {label: a, cell: 0, fields: [Vm], every_ms: 0.03}\n", 6, "0.03",
            "probes[0].every_ms = 0.03 is not a whole number of steps of dt_ms = 0.02");
    refused(BASE "output: {file: o.h5, snapshot_every_ms: 0.05, snapshot_fields: [Vm]}\n", 5, "0.05",
            "output.snapshot_every_ms = 0.05 is not a whole number of steps");
    /* Rounding noise is not a fraction: 1000 steps of 0.01 are fine. */
    cdm_pipeline p;
    accepted(&p, "tissue: {layout: cells, count: 1}\ntime: {duration_ms: 10, dt_ms: 0.01}\n" STAGES);
    ck_assert_int_eq(p.n_steps, 1000);
    cdm_pipeline_free(&p);
    accepted(&p, "tissue: {layout: cells, count: 1}\ntime: {duration_ms: 0.3, dt_ms: 0.1}\n" STAGES);
    ck_assert_int_eq(p.n_steps, 3);
    cdm_pipeline_free(&p);
}
END_TEST

START_TEST(missing_required)
{
    refused("time: {duration_ms: 10, dt_ms: 0.02}\n" STAGES, 1, "time",
            "the pipeline has no 'tissue:' section; add e.g. 'tissue: {layout: cells, count: 1}'");
    refused("tissue: {layout: cells, count: 8}\n" STAGES, 1, "tissue", "the pipeline has no 'time:' section");
    refused(HEAD, 1, "tissue", "the pipeline has no 'stages:' section; nothing would run");
    refused("tissue: {layout: cells, count: 8}\ntime: {duration_ms: 10}\n" STAGES, 2, "{",
            "time.dt_ms is missing; add 'dt_ms: <number>'");
    refused("tissue: {count: 8}\ntime: {duration_ms: 10, dt_ms: 0.02}\n" STAGES, 1, "{", "tissue.layout is missing");
    refused("tissue: {layout: cells}\ntime: {duration_ms: 10, dt_ms: 0.02}\n" STAGES, 1, "{",
            "tissue.count is missing; add 'count: <whole number>'");
    refused("tissue: {layout: grid, cells_x: 4}\ntime: {duration_ms: 10, dt_ms: 0.02}\n" STAGES, 1, "{",
            "tissue.cells_y is missing");
    refused(HEAD "stages:\n  ionic: {tau_ms: 3}\n", 4, "{", "stages.ionic.module is missing");
    refused(BASE "stimuli:\n  - {name: s, t_ms: 1, duration_ms: 1}\n", 6, "{", "stimuli[0].amplitude_nA is missing");
    refused(BASE "stimuli:\n  - {t_ms: 1, duration_ms: 1, amplitude_nA: 1}\n", 6, "{", "stimuli[0].name is missing");
    refused(BASE "stimuli:\n  - {name: s, start_ms: 0, period_ms: 5, duration_ms: 1, amplitude_nA: 1}\n", 6, "{",
            "stimuli[0].count is missing");
    refused(BASE "probes:\n  - {cell: 0, fields: [Vm]}\n", 6, "{", "probes[0].label is missing");
    refused(BASE "probes:\n  - {label: a, cell: 0}\n", 6, "{",
            "probes[0]: record at least one of fields: or states:");
    refused(BASE "output: {flush_every_ms: 10}\n", 5, "{", "output.file is missing");
    refused(BASE "description: ''\n", 5, "''", "pipeline.description is empty");
}
END_TEST

START_TEST(stimulus_forms)
{
    refused(BASE "stimuli:\n  - {name: s, t_ms: 1, period_ms: 100, duration_ms: 1, amplitude_nA: 1}\n", 6, "{",
            "stimuli[0] 's': give either t_ms (one pulse) or start_ms, period_ms and count (pacing)");
    refused(BASE "stimuli:\n  - {name: s, duration_ms: 1, amplitude_nA: 1}\n", 6, "{", "give either t_ms");
    refused(BASE "stimuli:\n  - {name: s, t_ms: 1, duration_ms: 1, amplitude_nA: 1}\n"
                 "  - {name: s, t_ms: 2, duration_ms: 1, amplitude_nA: 1}\n",
            7, "{", "stimuli[1]: a stimulus named 's' already exists");
    refused(BASE "stimuli:\n  - {name: s, t_ms: 1, duration_ms: 1, amplitude_nA: 1, region: {cells: [2, 8]}}\n", 6,
            "8]", "stimuli[0].region.cells: cell 8 is outside 0..7");
}
END_TEST

START_TEST(unknown_population)
{
    const char *pops = HEAD "populations:\n  left: {index_range: [0, 4]}\n  right: {all_except: [left]}\n";
    char text[1024];
    snprintf(text, sizeof text, "%sstages:\n  ionic: {module: test_writer, population: lft}\n", pops);
    refused(text, 7, "lft", "stages.ionic: unknown population 'lft'; did you mean 'left'?");
    snprintf(text, sizeof text,
             "%sstages:\n  ionic: {module: test_writer}\nstimuli:\n  - {name: s, t_ms: 1, duration_ms: 1, "
             "amplitude_nA: 1, population: rihgt}\n",
             pops);
    refused(text, 9, "rihgt", "stimuli[0]: unknown population 'rihgt'; did you mean 'right'?");
    refused(HEAD "stages:\n  ionic: {module: test_writer, population: everyone}\n", 4, "everyone",
            "unknown population 'everyone'; declare it under 'populations:'");
    refused(HEAD "populations:\n  a: {all_except: [nobody]}\n" STAGES, 4, "{",
            "populations.a.all_except names 'nobody', which is not another population");
    refused(HEAD "populations:\n  a: {all_except: a}\n" STAGES, 4, "{",
            "populations.a.all_except names 'a', which is not another population");
    refused(HEAD "populations:\n  a: {index_range: [0, 2]}\n  b: {all_except: [a]}\n  c: {all_except: [b]}\n" STAGES,
            6, "{", "populations.c.all_except names 'b', which is itself all_except; chains are not allowed");
}
END_TEST

START_TEST(bad_selectors)
{
    refused(HEAD "populations:\n  left: {all: true, index_range: [0, 2]}\n" STAGES, 4, "{",
            "populations.left must name its cells one way: all, index_range, x_cells/y_cells, x_um/y_um, cells, map+label, "
            "random or all_except (found 2)");
    refused(HEAD "populations:\n  left: {random: {fraction: 0, seed: 1}}\n" STAGES, 4, "{fraction",
            "populations.left.random.fraction = 0 selects nothing; use a fraction in (0, 1]");
    refused(HEAD "populations:\n  left: {random: {fraction: 0.5}}\n" STAGES, 4, "{fraction",
            "populations.left.random.seed is missing");
    refused(HEAD "populations:\n  left: {all: false}\n" STAGES, 4, "false",
            "populations.left: 'all: false' selects nothing; remove it");
    refused(HEAD "populations:\n  left: {index_range: [3, 3]}\n" STAGES, 4, "[3",
            "populations.left.index_range = [3, 3) is empty or negative; write [first, end)");
    refused(HEAD "populations:\n  left: {index_range: [1, 2, 3]}\n" STAGES, 4, "[1",
            "populations.left.index_range must be a list [first, end) of two whole numbers");
    refused(HEAD "populations:\n  left: {cells: [1, 9]}\n" STAGES, 4, "9]",
            "populations.left.cells: cell 9 is outside 0..7");
    refused(HEAD "populations:\n  left: {cells: []}\n" STAGES, 4, "[]",
            "populations.left.cells must be a non-empty list of cell indices");
    refused(HEAD "populations:\n  left: {label: 2}\n" STAGES, 4, "label",
            "populations.left: 'label' only goes with 'map'");
    refused(HEAD "populations:\n  left: {y_cells: [0, 1]}\n" STAGES, 4, "{",
            "populations.left: y_cells needs a grid or fibres layout");
    refused_set(HEAD "populations:\n  left: {map: nomap.txt, label: 1}\n" STAGES, NULL, 0, CARDEM_ENOTFOUND, NULL, 4,
                "nomap", "populations.left.map: file 'nomap.txt' not found");
    tu_write("m.txt", "0 1 0 1 0 1 0 1\n");
    refused(HEAD "populations:\n  left: {map: m.txt}\n" STAGES, 4, "m.txt",
            "populations.left.map needs 'label: <integer>'");
}
END_TEST

START_TEST(missing_params_file)
{
    refused_set(HEAD "stages:\n  ionic: {module: test_writer, params: nothere.yaml}\n", NULL, 0, CARDEM_ENOTFOUND,
                NULL, 4, "nothere", "parameter file 'nothere.yaml' not found (looked in");
    tu_write("a.yaml", "tau_ms: 1\n");
    refused_set(HEAD "stages:\n  ionic: {module: test_writer, params: [a.yaml, b.yaml]}\n", NULL, 0,
                CARDEM_ENOTFOUND, NULL, 4, "b.yaml", "parameter file 'b.yaml' not found");
}
END_TEST

START_TEST(probe_checks)
{
    refused(BASE "probes:\n  - {label: a, cell: 8, fields: [Vm]}\n", 6, "8,",
            "probes[0].cell = 8 is out of range [0, 7]");
    refused(BASE "probes:\n  - {label: a, cell: -1, fields: [Vm]}\n", 6, "-1", "probes[0].cell = -1 is out of range");
    refused(BASE "probes:\n  - {label: a/b, cell: 1, fields: [Vm]}\n", 6, "{",
            "probes[0]: label 'a/b' may not contain '/'");
    refused(BASE "probes:\n  - {label: a, cell: 1, fields: [Vm]}\n  - {label: a, cell: 2, fields: Vm}\n", 7, "{",
            "probes[1]: a probe labelled 'a' already exists");
}
END_TEST

START_TEST(snapshot_checks)
{
    refused(BASE "output: {file: o.h5, snapshot_fields: [Vm]}\n", 5, "{",
            "output: snapshot_every_ms and snapshot_fields go together; give both or neither");
    refused(BASE "output: {file: o.h5, snapshot_every_ms: 1}\n", 5, "{",
            "output: snapshot_every_ms and snapshot_fields go together");
    refused(BASE "output: {file: o.h5, flush_every_ms: 0}\n", 5, "0}", "output.flush_every_ms = 0 is out of range");
}
END_TEST

START_TEST(layouts)
{
    refused("tissue: {layout: gird, cells_x: 2, cells_y: 2}\ntime: {duration_ms: 10, dt_ms: 0.02}\n" STAGES, 1, "gird",
            "unknown tissue layout 'gird' (did you mean 'grid'?); this build has: cells, grid");
    refused("tissue: {layout: cells, count: 4, cells_x: 2}\ntime: {duration_ms: 10, dt_ms: 0.02}\n" STAGES, 1, "{",
            "layout 'cells' takes 'count', not cells_x/cells_y");
    refused("tissue: {layout: grid, count: 4}\ntime: {duration_ms: 10, dt_ms: 0.02}\n" STAGES, 1, "{",
            "layout 'grid' takes cells_x and cells_y, not 'count'");
    refused("tissue: {layout: grid, cells_x: 100000, cells_y: 10000}\ntime: {duration_ms: 10, dt_ms: 0.02}\n" STAGES,
            1, "{", "tissue of 100000 x 10000 cells exceeds 1e8 cells");
}
END_TEST

/* ---- good pipelines ----------------------------------------------------- */

static const char *const full_text =
    "# every section\n"
    "description: a full test pipeline\n"
    "tissue: {layout: grid, cells_x: 4, cells_y: 3, cell_length_um: 120 um, seed: 7}\n"
    "time: {duration_ms: 100 ms, dt_ms: 0.025}\n"
    "populations:\n"
    "  left: {x_cells: [0, 2]}\n"
    "  right: {all_except: [left]}\n"
    "  corner: {cells: [11, 0]}\n"
    "stages:\n"
    "  analysis: {module: test_analysis_writes}\n"
    "  ionic:\n"
    "    - {module: test_writer, population: left, tau_ms: 3}\n"
    "    - module: test_writer\n"
    "      population: right\n"
    "      every: 2\n"
    "  coupling: {module: test_writer_coupling}\n"
    "stimuli:\n"
    "  - {name: pace, start_ms: 5, period_ms: 50, count: 2, duration_ms: 2, amplitude_nA: 1.5 nA}\n"
    "  - {name: kick, t_ms: 30, duration_ms: 0.5, amplitude_nA: -2, region: {y_cells: [1, 3]}}\n"
    "  - {name: left_only, t_ms: 1, duration_ms: 1, amplitude_nA: 1, population: left}\n"
    "probes:\n"
    "  - {label: centre, cell: 5, fields: [Vm, I_stim], states: all, every_ms: 0.5}\n"
    "  - {label: other, cell: 11, states: V}\n"
    "output: {file: out.h5, flush_every_ms: 20, snapshot_every_ms: 10, snapshot_fields: [Vm]}\n";

START_TEST(full_pipeline_values)
{
    cdm_pipeline p;
    accepted(&p, full_text);
    ck_assert_str_eq(p.path, tu_path("p.yaml"));
    ck_assert_str_eq(p.dir, tu_dir);
    ck_assert_str_eq(p.text, full_text);
    ck_assert_str_eq(p.description, "a full test pipeline");
    ck_assert_int_eq(p.tissue.layout, CDM_LAYOUT_GRID);
    ck_assert_uint_eq(p.tissue.cells_x, 4);
    ck_assert_uint_eq(p.tissue.cells_y, 3);
    ck_assert_uint_eq(p.tissue.n_cells, 12);
    ck_assert_double_eq(p.tissue.cell_length_um, 120);
    ck_assert_double_eq(p.tissue.cell_width_um, 16); /* default */
    ck_assert_uint_eq(p.tissue.seed, 7);
    ck_assert_double_eq(p.duration_ms, 100);
    ck_assert_double_eq(p.dt_ms, 0.025);
    ck_assert_int_eq(p.n_steps, 4000);

    ck_assert_uint_eq(p.n_pops, 3);
    ck_assert_str_eq(p.pops[0].name, "left");
    ck_assert_int_eq(p.pops[0].sel.has_x, 1);
    ck_assert_int_eq(p.pops[0].sel.has_y, 0);
    ck_assert_uint_eq(p.pops[0].sel.x_range[0], 0);
    ck_assert_uint_eq(p.pops[0].sel.x_range[1], 2);
    ck_assert_int_eq(p.pops[0].sel.mark.line, 6);
    ck_assert_uint_eq(p.pops[1].sel.n_all_except, 1);
    ck_assert_str_eq(p.pops[1].sel.all_except[0], "left");
    ck_assert_uint_eq(p.pops[2].sel.n_list, 2);

    /* Instances in stage order, not file order. */
    ck_assert_uint_eq(p.n_inst, 4);
    ck_assert_int_eq(p.inst[0].stage, CARDEM_STAGE_COUPLING);
    ck_assert_str_eq(p.inst[0].module, "test_writer_coupling");
    ck_assert_ptr_null(p.inst[0].population);
    ck_assert_int_eq(p.inst[1].stage, CARDEM_STAGE_IONIC);
    ck_assert_uint_eq(p.inst[1].index, 0);
    ck_assert_str_eq(p.inst[1].population, "left");
    ck_assert_int_eq(p.inst[1].every, 1);
    ck_assert_int_eq(p.inst[1].module_mark.line, 12);
    ck_assert_int_eq(p.inst[1].module_mark.col, col_of(full_text, 12, "test_writer"));
    ck_assert_str_eq(cdm_ymap_get(p.inst[1].node, "tau_ms")->value, "3");
    ck_assert_int_eq(p.inst[2].stage, CARDEM_STAGE_IONIC);
    ck_assert_uint_eq(p.inst[2].index, 1);
    ck_assert_str_eq(p.inst[2].population, "right");
    ck_assert_int_eq(p.inst[2].every, 2);
    ck_assert_int_eq(p.inst[2].mark.line, 13);
    ck_assert_int_eq(p.inst[3].stage, CARDEM_STAGE_ANALYSIS);
    ck_assert_str_eq(p.inst[3].module, "test_analysis_writes");

    ck_assert_uint_eq(p.n_stim, 3);
    ck_assert_str_eq(p.stim[0].name, "pace");
    ck_assert_double_eq(p.stim[0].start_ms, 5);
    ck_assert_double_eq(p.stim[0].period_ms, 50);
    ck_assert_int_eq(p.stim[0].count, 2);
    ck_assert_double_eq(p.stim[0].duration_ms, 2);
    ck_assert_double_eq(p.stim[0].amplitude_nA, 1.5);
    ck_assert_int_eq(p.stim[0].has_region, 0);
    ck_assert_ptr_null(p.stim[0].population);
    ck_assert_double_eq(p.stim[1].start_ms, 30);
    ck_assert_double_eq(p.stim[1].period_ms, 0);
    ck_assert_int_eq(p.stim[1].count, 1);
    ck_assert_double_eq(p.stim[1].amplitude_nA, -2);
    ck_assert_int_eq(p.stim[1].has_region, 1);
    ck_assert_int_eq(p.stim[1].region.has_y, 1);
    ck_assert_str_eq(p.stim[2].population, "left");

    ck_assert_uint_eq(p.n_probes, 2);
    ck_assert_str_eq(p.probes[0].label, "centre");
    ck_assert_uint_eq(p.probes[0].cell, 5);
    ck_assert_uint_eq(p.probes[0].n_fields, 2);
    ck_assert_str_eq(p.probes[0].fields[1], "I_stim");
    ck_assert_uint_eq(p.probes[0].n_states, 1);
    ck_assert_str_eq(p.probes[0].states[0], "all");
    ck_assert_double_eq(p.probes[0].every_ms, 0.5);
    ck_assert_uint_eq(p.probes[1].n_fields, 0);
    ck_assert_uint_eq(p.probes[1].n_states, 1); /* a single name is a list of one */
    ck_assert_str_eq(p.probes[1].states[0], "V");
    ck_assert_double_eq(p.probes[1].every_ms, 0);

    ck_assert_str_eq(p.output.file, "out.h5");
    ck_assert_double_eq(p.output.flush_every_ms, 20);
    ck_assert_double_eq(p.output.snapshot_every_ms, 10);
    ck_assert_uint_eq(p.output.n_snapshot_fields, 1);
    ck_assert_str_eq(p.output.snapshot_fields[0], "Vm");
    ck_assert_uint_eq(p.n_overrides, 0);
    cdm_pipeline_free(&p);
}
END_TEST

START_TEST(minimal_pipeline_defaults)
{
    cdm_pipeline p;
    accepted(&p, BASE);
    ck_assert_ptr_null(p.description);
    ck_assert_int_eq(p.tissue.layout, CDM_LAYOUT_CELLS);
    ck_assert_uint_eq(p.tissue.cells_x, 8);
    ck_assert_uint_eq(p.tissue.cells_y, 1);
    ck_assert_uint_eq(p.tissue.n_cells, 8);
    ck_assert_double_eq(p.tissue.cell_length_um, 100);
    ck_assert_uint_eq(p.tissue.seed, 1);
    ck_assert_int_eq(p.n_steps, 500);
    ck_assert_uint_eq(p.n_pops, 0);
    ck_assert_uint_eq(p.n_inst, 1);
    ck_assert_int_eq(p.inst[0].every, 1);
    ck_assert_uint_eq(p.inst[0].n_param_files, 0);
    ck_assert_uint_eq(p.n_stim, 0);
    ck_assert_uint_eq(p.n_probes, 0);
    ck_assert_ptr_null(p.output.file);
    cdm_pipeline_free(&p);
}
END_TEST

/* ---- selectors ---------------------------------------------------------- */

static void expect_cells(const cdm_pipeline *p, const char *pop, const size_t *want, size_t n_want)
{
    const cdm_selector *sel = NULL;
    for (size_t i = 0; i < p->n_pops; i++)
        if (strcmp(p->pops[i].name, pop) == 0)
            sel = &p->pops[i].sel;
    ck_assert_msg(sel != NULL, "no population %s", pop);
    size_t *cells = NULL, n = 0;
    cdm_err err = {0};
    cdm_tissue *geo = NULL;
    ck_assert_msg(cdm_tissue_build(&p->tissue, &geo, &err) == 0, "%s", err.msg);
    ck_assert_msg(cdm_select_cells(p, geo, sel, &cells, &n, &err) == 0, "%s: %s", pop, err.msg);
    cdm_tissue_free(geo);
    ck_assert_msg(n == n_want, "%s: %zu cells, expected %zu", pop, n, n_want);
    for (size_t i = 0; i < n; i++)
        ck_assert_msg(cells[i] == want[i], "%s: cell[%zu] = %zu, expected %zu", pop, i, cells[i], want[i]);
    free(cells);
}

static void expect_select_error(const cdm_pipeline *p, const char *pop, const char *needle)
{
    const cdm_selector *sel = NULL;
    for (size_t i = 0; i < p->n_pops; i++)
        if (strcmp(p->pops[i].name, pop) == 0)
            sel = &p->pops[i].sel;
    size_t *cells = NULL, n = 0;
    cdm_err err = {0};
    cdm_tissue *geo = NULL;
    ck_assert_msg(cdm_tissue_build(&p->tissue, &geo, &err) == 0, "%s", err.msg);
    ck_assert_int_eq(cdm_select_cells(p, geo, sel, &cells, &n, &err), CARDEM_EINVAL);
    cdm_tissue_free(geo);
    tu_assert_at(err.msg, p->path, sel->mark.line, sel->mark.col);
    tu_assert_has(err.msg, needle);
}

START_TEST(selectors_resolve)
{
    tu_write("labels.txt", "0 1 1 0\n2 2 1 0\n0 0 0 1\n");
    cdm_pipeline p;
    accepted(&p, "tissue: {layout: grid, cells_x: 4, cells_y: 3}\n"
                 "time: {duration_ms: 1, dt_ms: 0.1}\n"
                 "populations:\n"
                 "  range: {index_range: [2, 5]}\n"
                 "  block: {x_cells: [1, 3], y_cells: [0, 2]}\n"
                 "  rows: {y_cells: [2, 3]}\n"
                 "  list: {cells: [9, 1, 4]}\n"
                 "  mapped: {map: labels.txt, label: 1}\n"
                 "  rest: {all_except: [range, list]}\n"
                 "  everyone: {all: yes}\n"
                 "  toolong: {index_range: [10, 13]}\n"
                 "  dup: {cells: [3, 3]}\n"
                 "  nothing: {map: labels.txt, label: 7}\n" STAGES);
    expect_cells(&p, "range", (const size_t[]){2, 3, 4}, 3);
    expect_cells(&p, "block", (const size_t[]){1, 2, 5, 6}, 4);
    expect_cells(&p, "rows", (const size_t[]){8, 9, 10, 11}, 4);
    expect_cells(&p, "list", (const size_t[]){1, 4, 9}, 3);
    expect_cells(&p, "mapped", (const size_t[]){1, 2, 6, 11}, 4);
    expect_cells(&p, "rest", (const size_t[]){0, 5, 6, 7, 8, 10, 11}, 7);
    expect_cells(&p, "everyone", (const size_t[]){0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11}, 12);
    expect_select_error(&p, "toolong", "index_range end 13 exceeds the 12 cells of the tissue");
    expect_select_error(&p, "dup", "cell 3 is listed twice");
    expect_select_error(&p, "nothing", "this selection holds no cell");
    cdm_pipeline_free(&p);
}
END_TEST

START_TEST(selector_map_errors)
{
    tu_write("short.txt", "0 1 1\n");
    tu_write("junk.txt", "0 1 x 1\n");
    mkdir(tu_path("maps"), 0755);
    tu_write("maps/sub.txt", "1 1 0 0\n");
    cdm_pipeline p;
    accepted(&p, "tissue: {layout: cells, count: 4}\n"
                 "time: {duration_ms: 1, dt_ms: 0.1}\n"
                 "populations:\n"
                 "  short: {map: short.txt, label: 1}\n"
                 "  junk: {map: junk.txt, label: 1}\n"
                 "  sub: {map: sub.txt, label: 1}\n" STAGES);
    expect_select_error(&p, "short", "has 3 entries but the tissue has 4 cells; make one label per cell");
    expect_select_error(&p, "junk", "entry 3 is not an integer");
    /* Found in the maps/ subdirectory of the pipeline's directory. */
    ck_assert_str_eq(p.pops[2].sel.map_file, tu_path("maps/sub.txt"));
    expect_cells(&p, "sub", (const size_t[]){0, 1}, 2);
    cdm_pipeline_free(&p);
}
END_TEST

START_TEST(resolve_data_file)
{
    mkdir(tu_path("params"), 0755);
    tu_write("here.yaml", "a: 1\n");
    tu_write("params/there.yaml", "a: 1\n");
    tu_write("params/here.yaml", "a: 2\n");
    char *f = cdm_resolve_data_file("here.yaml", tu_dir, "params");
    ck_assert_str_eq(f, tu_path("here.yaml")); /* beside the pipeline first */
    free(f);
    f = cdm_resolve_data_file("there.yaml", tu_dir, "params");
    ck_assert_str_eq(f, tu_path("params/there.yaml"));
    free(f);
    f = cdm_resolve_data_file(tu_path("here.yaml"), "/nonexistent", "params");
    ck_assert_str_eq(f, tu_path("here.yaml")); /* absolute */
    free(f);
    ck_assert_ptr_null(cdm_resolve_data_file("none.yaml", tu_dir, "params"));
    ck_assert_ptr_null(cdm_resolve_data_file(tu_path("none.yaml"), tu_dir, "params"));
    ck_assert_int_eq(cdm_instance_key_is_core("module"), 1);
    ck_assert_int_eq(cdm_instance_key_is_core("params"), 1);
    ck_assert_int_eq(cdm_instance_key_is_core("population"), 1);
    ck_assert_int_eq(cdm_instance_key_is_core("every"), 1);
    ck_assert_int_eq(cdm_instance_key_is_core("tau_ms"), 0);
}
END_TEST

/* ---- --set -------------------------------------------------------------- */

START_TEST(set_overrides)
{
    const char *sets[] = {"time.dt_ms=0.01", "stages.ionic.tau_ms=30", "stimuli.0.amplitude_nA=3",
                          "tissue.count=5", "tissue.count=6"};
    cdm_pipeline p;
    cdm_err err;
    int rc = load(&p, BASE "stimuli:\n  - {name: s, t_ms: 1, duration_ms: 1, amplitude_nA: 1}\n", sets, 5, &err);
    ck_assert_msg(rc == 0, "%s", err.msg);
    ck_assert_double_eq(p.dt_ms, 0.01);
    ck_assert_int_eq(p.n_steps, 1000);
    ck_assert_str_eq(cdm_ymap_get(p.inst[0].node, "tau_ms")->value, "30");
    ck_assert_double_eq(p.stim[0].amplitude_nA, 3);
    ck_assert_uint_eq(p.tissue.n_cells, 6); /* the later --set wins */
    ck_assert_uint_eq(p.n_overrides, 5);
    ck_assert_str_eq(p.overrides[1], "stages.ionic.tau_ms=30");
    /* The file text is kept as written. */
    tu_assert_has(p.text, "dt_ms: 0.02");
    cdm_pipeline_free(&p);
}
END_TEST

START_TEST(set_errors)
{
    const char *bad_value[] = {"tissue.count=abc"};
    refused_set(BASE, bad_value, 1, CARDEM_EINVAL, "--set tissue.count", 1, "", "tissue.count must be a whole number, not 'abc'");
    const char *bad_key[] = {"tissue.bogus=1"};
    refused_set(BASE, bad_key, 1, CARDEM_EINVAL, "--set tissue.bogus", 1, "", "unknown key 'bogus' in tissue");
    const char *no_eq[] = {"tissue.count"};
    refused_set(BASE, no_eq, 1, CARDEM_EINVAL, "--set", 0, NULL, "'tissue.count' is not of the form path.to.key=value");
    const char *range[] = {"time.dt_ms=0"};
    refused_set(BASE, range, 1, CARDEM_EINVAL, "--set time.dt_ms", 1, "", "time.dt_ms = 0 is out of range");
}
END_TEST

/* ---- parameter precedence (through cdm_sim_build) ----------------------- */

enum { TW_TAU, TW_CM, TW_V0, TW_INTEGRATOR, TW_FAIL };

static const char *const precedence_text =
    HEAD "stages:\n"
         "  ionic: {module: test_writer, params: [a.yaml, b.yaml], V0_mV: -2}\n";

static void write_param_files(void)
{
    mkdir(tu_path("params"), 0755);
    tu_write("a.yaml", "tau_ms: 11\nCm_pF: 50 pF\nV0_mV: -1\n");
    tu_write("params/b.yaml", "# later file\ntau_ms: 22\n");
}

START_TEST(param_precedence)
{
    write_param_files();
    cdm_pipeline p;
    cdm_sim *sim = NULL;
    cdm_err err = {0};
    int rc = tu_build(precedence_text, NULL, 0, 1, &p, &sim, &err);
    ck_assert_msg(rc == 0, "%s", err.msg);
    ck_assert_uint_eq(p.inst[0].n_param_files, 2);
    ck_assert_str_eq(p.inst[0].param_files[0], tu_path("a.yaml"));
    ck_assert_str_eq(p.inst[0].param_files[1], tu_path("params/b.yaml"));
    ck_assert_uint_eq(sim->n_inst, 1);
    const cdm_instance *in = &sim->inst[0];
    ck_assert_str_eq(in->name, "ionic:test_writer");
    ck_assert_double_eq(in->params[TW_TAU], 22);       /* b.yaml over a.yaml */
    ck_assert_double_eq(in->params[TW_CM], 50);        /* a.yaml over default */
    ck_assert_double_eq(in->params[TW_V0], -2);        /* inline over files */
    ck_assert_double_eq(in->params[TW_INTEGRATOR], 0); /* default */
    ck_assert_str_eq(in->param_marks[TW_TAU].file, tu_path("params/b.yaml"));
    ck_assert_int_eq(in->param_marks[TW_TAU].line, 2);
    ck_assert_str_eq(in->param_marks[TW_CM].file, tu_path("a.yaml"));
    ck_assert_str_eq(in->param_marks[TW_V0].file, tu_path("p.yaml"));
    ck_assert_ptr_null(in->param_marks[TW_INTEGRATOR].file);
    ck_assert_ptr_eq(in->ctx.params, in->params);
    cdm_sim_free(sim);
    cdm_pipeline_free(&p);
}
END_TEST

START_TEST(param_set_wins)
{
    write_param_files();
    const char *sets[] = {"stages.ionic.tau_ms=33", "stages.ionic.integrator=euler", "stages.ionic.V0_mV=5 mV"};
    cdm_pipeline p;
    cdm_sim *sim = NULL;
    cdm_err err = {0};
    int rc = tu_build(precedence_text, sets, 3, 1, &p, &sim, &err);
    ck_assert_msg(rc == 0, "%s", err.msg);
    const cdm_instance *in = &sim->inst[0];
    ck_assert_double_eq(in->params[TW_TAU], 33);
    ck_assert_double_eq(in->params[TW_CM], 50);
    ck_assert_double_eq(in->params[TW_V0], 5);
    ck_assert_double_eq(in->params[TW_INTEGRATOR], 1); /* index of "euler" */
    ck_assert_str_eq(in->param_marks[TW_TAU].file, "--set stages.ionic.tau_ms");
    cdm_sim_free(sim);
    cdm_pipeline_free(&p);
}
END_TEST

START_TEST(param_file_errors)
{
    tu_write("bad.yaml", "tau_ms: 5\ntau_m: 1\n");
    cdm_pipeline p;
    cdm_sim *sim = NULL;
    cdm_err err = {0};
    int rc = tu_build(HEAD "stages:\n  ionic: {module: test_writer, params: bad.yaml}\n", NULL, 0, 1, &p, &sim, &err);
    ck_assert_int_eq(rc, CARDEM_EINVAL);
    tu_assert_at(err.msg, tu_path("bad.yaml"), 2, 1);
    tu_assert_has(err.msg, "unknown parameter 'tau_m' of module test_writer (parameter file for ionic:test_writer); "
                           "did you mean 'tau_ms'?");
    cdm_sim_free(sim);
    cdm_pipeline_free(&p);

    tu_write("list.yaml", "- tau_ms: 5\n");
    memset(&err, 0, sizeof err);
    rc = tu_build(HEAD "stages:\n  ionic: {module: test_writer, params: list.yaml}\n", NULL, 0, 1, &p, &sim, &err);
    ck_assert_int_eq(rc, CARDEM_EINVAL);
    tu_assert_at(err.msg, tu_path("list.yaml"), 1, 1);
    tu_assert_has(err.msg, "a parameter file must be a mapping");
    cdm_sim_free(sim);
    cdm_pipeline_free(&p);

    tu_write("unit.yaml", "tau_ms: 5 s\n");
    memset(&err, 0, sizeof err);
    rc = tu_build(HEAD "stages:\n  ionic: {module: test_writer, params: unit.yaml}\n", NULL, 0, 1, &p, &sim, &err);
    ck_assert_int_eq(rc, CARDEM_EINVAL);
    tu_assert_at(err.msg, tu_path("unit.yaml"), 1, 9);
    tu_assert_has(err.msg, "wrong unit 's' for test_writer parameter tau_ms: it is in ms");
    cdm_sim_free(sim);
    cdm_pipeline_free(&p);
}
END_TEST

int main(void)
{
    Suite *s = suite_create("pipeline");
    TCase *tc = tu_tcase("refused", 20);
    tcase_add_test(tc, unknown_top_level_key);
    tcase_add_test(tc, unknown_section_keys);
    tcase_add_test(tc, wrong_types);
    tcase_add_test(tc, out_of_range);
    tcase_add_test(tc, duration_not_multiple);
    tcase_add_test(tc, missing_required);
    tcase_add_test(tc, stimulus_forms);
    tcase_add_test(tc, unknown_population);
    tcase_add_test(tc, bad_selectors);
    tcase_add_test(tc, missing_params_file);
    tcase_add_test(tc, probe_checks);
    tcase_add_test(tc, snapshot_checks);
    tcase_add_test(tc, layouts);
    suite_add_tcase(s, tc);
    tc = tu_tcase("accepted", 20);
    tcase_add_test(tc, full_pipeline_values);
    tcase_add_test(tc, minimal_pipeline_defaults);
    tcase_add_test(tc, selectors_resolve);
    tcase_add_test(tc, selector_map_errors);
    tcase_add_test(tc, resolve_data_file);
    suite_add_tcase(s, tc);
    tc = tu_tcase("overrides", 20);
    tcase_add_test(tc, set_overrides);
    tcase_add_test(tc, set_errors);
    tcase_add_test(tc, param_precedence);
    tcase_add_test(tc, param_set_wins);
    tcase_add_test(tc, param_file_errors);
    suite_add_tcase(s, tc);
    return tu_run_suite(s);
}
