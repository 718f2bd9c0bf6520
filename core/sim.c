/* sim.c — building a simulation: modules opened and checked against their
 * stage, parameters resolved (defaults < params files < inline < --set),
 * populations checked to cover each stage's cells exactly once, fields
 * linked (one writer per cell, matching units), instances created. */
#include <limits.h>
#include <math.h>
#include <omp.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "params.h"
#include "selector.h"
#include "sim_impl.h"
#include "tissue.h"

#define NO_WRITER SIZE_MAX

/* ---- parameters --------------------------------------------------------- */

static int set_param(cdm_instance *in, const cdm_ynode *node, const char *origin, cdm_err *err)
{
    const cardem_module_desc *d = in->mod.desc;
    return cdm_param_set(d->params, d->n_params, d->name, node, origin, in->params, in->param_marks, err);
}

static int resolve_params(cdm_instance *in, cdm_err *err)
{
    const cardem_module_desc *d = in->mod.desc;
    in->params = calloc(d->n_params + 1, sizeof *in->params);
    in->param_marks = calloc(d->n_params + 1, sizeof *in->param_marks);
    if (!in->params || !in->param_marks)
        return cdm_errf(err, CARDEM_ENOMEM, "out of memory");
    for (size_t i = 0; i < d->n_params; i++)
        in->params[i] = d->params[i].default_value;
    int rc = 0;
    for (size_t f = 0; f < in->spec->n_param_files && !rc; f++) {
        cdm_ynode *t = cdm_yaml_load_file(in->spec->param_files[f], err);
        if (!t)
            return err->status;
        rc = cdm_ynode_expect(t, CDM_YMAP, "a parameter file", err);
        char origin[300];
        snprintf(origin, sizeof origin, " (parameter file for %s)", in->name);
        for (size_t k = 0; k < t->n && !rc; k++)
            rc = set_param(in, t->items[k], origin, err);
        cdm_ynode_free(t);
    }
    const cdm_ynode *n = in->spec->node;
    for (size_t k = 0; k < n->n && !rc; k++)
        if (!cdm_instance_key_is_core(n->items[k]->key))
            rc = set_param(in, n->items[k], "", err);
    return rc;
}

/* ---- modules and populations ------------------------------------------- */

static int open_instance(cdm_sim *sim, cdm_instance *in, const cdm_modpath *mp, cdm_err *err)
{
    const cdm_instance_spec *s = in->spec;
    cdm_err e = {0};
    int rc = cdm_module_open(mp, s->module, &in->mod, &e);
    if (rc == CARDEM_ENOTFOUND) {
        size_t n = 0;
        char **names = cdm_module_names(mp, &n);
        const char *near = cdm_nearest(s->module, (const char *const *)names, n);
        char list[600] = "";
        size_t used = 0;
        for (size_t i = 0; i < n && used < sizeof list - 1; i++)
            used += (size_t)snprintf(list + used, sizeof list - used, "%s%s", i ? ", " : "", names[i]);
        if (near)
            rc = cdm_err_at(err, rc, s->module_mark, "unknown module '%s'; did you mean '%s'?", s->module, near);
        else
            rc = cdm_err_at(err, rc, s->module_mark,
                            "unknown module '%s'; found: %s (search path: --module-path, CARDEM_MODULE_PATH, build "
                            "tree, install prefix)",
                            s->module, n ? list : "none");
        cdm_strv_free(names);
        return rc;
    }
    if (rc)
        return cdm_err_at(err, rc, s->module_mark, "%s", e.msg);
    const cardem_module_desc *d = in->mod.desc;
    if (d->stage != s->stage)
        return cdm_err_at(err, CARDEM_EINVAL, s->module_mark, "module '%s' belongs to stage %s, not %s", d->name,
                          cdm_stage_name(d->stage), cdm_stage_name(s->stage));
    snprintf(in->name, sizeof in->name, "%s%s%s:%s", cdm_stage_name(s->stage), s->population ? "@" : "",
             s->population ? s->population : "", d->name);
    in->sim = sim;
    return 0;
}

static int resolve_population(cdm_sim *sim, cdm_instance *in, cdm_err *err)
{
    const cdm_pipeline *p = sim->p;
    if (!in->spec->population) {
        cdm_selector all = {.mark = in->spec->mark, .all = 1};
        return cdm_select_cells(p, sim->tissue, &all, &in->cells, &in->n_cells, err);
    }
    for (size_t i = 0; i < p->n_pops; i++)
        if (strcmp(p->pops[i].name, in->spec->population) == 0)
            return cdm_select_cells(p, sim->tissue, &p->pops[i].sel, &in->cells, &in->n_cells, err);
    return cdm_err_at(err, CARDEM_EINVAL, in->spec->population_mark, "unknown population '%s'", in->spec->population);
}

/* Each physical stage present must give every cell exactly one module. */
static int check_coverage(cdm_sim *sim, cdm_err *err)
{
    size_t *owner = malloc(sim->n_cells * sizeof *owner);
    if (!owner)
        return cdm_errf(err, CARDEM_ENOMEM, "out of memory");
    int rc = 0;
    for (int st = 0; st < CARDEM_STAGE_ANALYSIS && !rc; st++) {
        int present = 0;
        for (size_t i = 0; i < sim->n_cells; i++)
            owner[i] = NO_WRITER;
        for (size_t k = 0; k < sim->n_inst && !rc; k++) {
            cdm_instance *in = &sim->inst[k];
            if ((int)in->spec->stage != st)
                continue;
            present = 1;
            for (size_t c = 0; c < in->n_cells; c++) {
                size_t cell = in->cells[c];
                if (owner[cell] != NO_WRITER) {
                    rc = cdm_err_at(err, CARDEM_EINVAL, in->spec->population_mark.line ? in->spec->population_mark
                                                                                       : in->spec->mark,
                                    "populations overlap in stage %s: cell %zu belongs to both %s and %s; each cell "
                                    "needs exactly one module per stage",
                                    cdm_stage_name((cardem_stage)st), cell, sim->inst[owner[cell]].name, in->name);
                    break;
                }
                owner[cell] = k;
            }
        }
        if (!present || rc)
            continue;
        size_t missing = 0, first = 0;
        for (size_t i = 0; i < sim->n_cells; i++)
            if (owner[i] == NO_WRITER && missing++ == 0)
                first = i;
        if (missing) {
            const cdm_instance_spec *s = NULL;
            for (size_t k = 0; k < sim->n_inst && !s; k++)
                if ((int)sim->inst[k].spec->stage == st)
                    s = sim->inst[k].spec;
            rc = cdm_err_at(err, CARDEM_EINVAL, s->mark,
                            "stage %s leaves %zu cells without a module (first: cell %zu); give them a population "
                            "(e.g. one with all_except)",
                            cdm_stage_name((cardem_stage)st), missing, first);
        }
    }
    free(owner);
    return rc;
}

/* ---- fields ------------------------------------------------------------- */

static size_t add_field(cdm_sim *sim, const char *name, const char *unit)
{
    cdm_field *f = realloc(sim->fields, (sim->n_fields + 1) * sizeof *f);
    if (!f)
        return SIZE_MAX;
    sim->fields = f;
    f = &sim->fields[sim->n_fields];
    memset(f, 0, sizeof *f);
    f->name = strdup(name);
    f->unit = strdup(unit);
    f->data = calloc(sim->n_cells ? sim->n_cells : 1, sizeof *f->data);
    if (!f->name || !f->unit || !f->data)
        return SIZE_MAX;
    return sim->n_fields++;
}

/* Modules on the search path that write `field`, for the link message. */
static void writers_on_path(const cdm_modpath *mp, const char *field, char *buf, size_t len)
{
    size_t n = 0, used = 0;
    char **names = cdm_module_names(mp, &n);
    buf[0] = '\0';
    for (size_t i = 0; i < n; i++) {
        cdm_module m;
        cdm_err e = {0};
        if (cdm_module_open(mp, names[i], &m, &e) != 0)
            continue;
        for (size_t k = 0; k < m.desc->n_fields; k++)
            if (m.desc->fields[k].access == CARDEM_FIELD_WRITE && strcmp(m.desc->fields[k].name, field) == 0 &&
                used < len - 1)
                used += (size_t)snprintf(buf + used, len - used, "%s%s (%s)", used ? ", " : "", m.desc->name,
                                         cdm_stage_name(m.desc->stage));
        cdm_module_close(&m);
    }
    cdm_strv_free(names);
    if (!used)
        snprintf(buf, len, "none found on the module path");
}

static int link_fields(cdm_sim *sim, const cdm_modpath *mp, cdm_err *err)
{
    /* The core writes I_stim for every cell: stimuli are a core section. */
    sim->stim_field = add_field(sim, "I_stim", "pA");
    if (sim->stim_field == SIZE_MAX)
        return cdm_errf(err, CARDEM_ENOMEM, "out of memory");
    sim->fields[sim->stim_field].writer_desc = "the core (stimuli)";
    sim->fields[sim->stim_field].declared_by = "the core (stimuli)";

    /* Declare every field with its unit. */
    for (size_t k = 0; k < sim->n_inst; k++) {
        cdm_instance *in = &sim->inst[k];
        const cardem_module_desc *d = in->mod.desc;
        in->field_ids = calloc(d->n_fields + 1, sizeof *in->field_ids);
        in->field_writers = calloc(d->n_fields + 1, sizeof *in->field_writers);
        if (!in->field_ids || !in->field_writers)
            return cdm_errf(err, CARDEM_ENOMEM, "out of memory");
        for (size_t j = 0; j < d->n_fields; j++) {
            const cardem_field_decl *fd = &d->fields[j];
            size_t id = cdm_sim_field_id(sim, fd->name);
            if (id == SIZE_MAX) {
                id = add_field(sim, fd->name, fd->unit);
                if (id == SIZE_MAX)
                    return cdm_errf(err, CARDEM_ENOMEM, "out of memory");
                sim->fields[id].declared_by = in->name;
            } else if (strcmp(sim->fields[id].unit, fd->unit) != 0) {
                const char *other = sim->fields[id].declared_by;
                return cdm_err_at(err, CARDEM_ELINK, in->spec->module_mark,
                                  "field '%s': %s uses unit '%s' but %s uses '%s'; units of a field must match",
                                  fd->name, in->name, fd->unit, other, sim->fields[id].unit);
            }
            in->field_ids[j] = id;
        }
    }

    /* One writer per cell. */
    size_t **writer = calloc(sim->n_fields, sizeof *writer);
    if (!writer)
        return cdm_errf(err, CARDEM_ENOMEM, "out of memory");
    int rc = 0;
    for (size_t f = 0; f < sim->n_fields && !rc; f++) {
        writer[f] = malloc(sim->n_cells * sizeof **writer);
        if (!writer[f]) {
            rc = cdm_errf(err, CARDEM_ENOMEM, "out of memory");
            break;
        }
        for (size_t i = 0; i < sim->n_cells; i++)
            writer[f][i] = f == sim->stim_field ? sim->n_inst : NO_WRITER;
    }
    for (size_t k = 0; k < sim->n_inst && !rc; k++) {
        cdm_instance *in = &sim->inst[k];
        const cardem_module_desc *d = in->mod.desc;
        for (size_t j = 0; j < d->n_fields && !rc; j++) {
            if (d->fields[j].access != CARDEM_FIELD_WRITE)
                continue;
            size_t f = in->field_ids[j];
            for (size_t c = 0; c < in->n_cells; c++) {
                size_t cell = in->cells[c], w = writer[f][cell];
                if (w != NO_WRITER) {
                    rc = cdm_err_at(err, CARDEM_ELINK, in->spec->module_mark,
                                    "field '%s' has two writers for cell %zu: %s and %s; a field has one writer per "
                                    "cell",
                                    d->fields[j].name, cell, w == sim->n_inst ? "the core (stimuli)" : sim->inst[w].name,
                                    in->name);
                    break;
                }
                writer[f][cell] = k;
            }
            sim->fields[f].writer_desc = in->name;
        }
    }
    /* Every required read has a writer on every cell of the reader; how
     * many cells of each reader have one (host field_writers). */
    for (size_t k = 0; k < sim->n_inst && !rc; k++) {
        cdm_instance *in = &sim->inst[k];
        const cardem_module_desc *d = in->mod.desc;
        for (size_t j = 0; j < d->n_fields && !rc; j++) {
            size_t f = in->field_ids[j];
            in->field_writers[j] = 0;
            for (size_t c = 0; c < in->n_cells; c++)
                in->field_writers[j] += writer[f][in->cells[c]] != NO_WRITER;
            if (d->fields[j].access == CARDEM_FIELD_READ) {
                for (size_t c = 0; c < in->n_cells; c++) {
                    if (writer[f][in->cells[c]] != NO_WRITER)
                        continue;
                    char cands[600];
                    writers_on_path(mp, d->fields[j].name, cands, sizeof cands);
                    rc = cdm_err_at(err, CARDEM_ELINK, in->spec->module_mark,
                                    "%s reads field '%s' [%s] but no module writes it for cell %zu; modules that "
                                    "write it: %s",
                                    in->name, d->fields[j].name, d->fields[j].unit, in->cells[c], cands);
                    break;
                }
            }
            /* Observers write nothing another module reads. */
            if (!rc && d->stage == CARDEM_STAGE_ANALYSIS && d->fields[j].access == CARDEM_FIELD_WRITE)
                for (size_t q = 0; q < sim->n_inst && !rc; q++)
                    for (size_t r = 0; q != k && r < sim->inst[q].mod.desc->n_fields; r++)
                        if (sim->inst[q].field_ids[r] == f &&
                            sim->inst[q].mod.desc->fields[r].access != CARDEM_FIELD_WRITE)
                            rc = cdm_err_at(err, CARDEM_ELINK, in->spec->module_mark,
                                            "analysis module %s writes field '%s', which %s reads; observers may not "
                                            "feed the cycle",
                                            in->name, d->fields[j].name, sim->inst[q].name);
        }
    }
    for (size_t f = 0; f < sim->n_fields; f++)
        free(writer[f]);
    free(writer);
    return rc;
}

/* ---- stimuli, probes, snapshots ---------------------------------------- */


/* A stimulus with a population and a region: the population's cells that
 * lie in the region (e.g. the myocytes of the stimulated rows, so that a
 * 2 nA pulse meant for 100 pF cells does not reach 6.3 pF fibroblasts). */
static int keep_region(cdm_sim *sim, const cdm_stimulus_spec *s, cdm_stimulus *st, cdm_err *err)
{
    size_t *reg = NULL, n_reg = 0, k = 0;
    int rc = cdm_select_cells(sim->p, sim->tissue, &s->region, &reg, &n_reg, err);
    if (rc)
        return rc;
    for (size_t i = 0, r = 0; i < st->n_cells; i++) { /* both sorted */
        while (r < n_reg && reg[r] < st->cells[i])
            r++;
        if (r < n_reg && reg[r] == st->cells[i])
            st->cells[k++] = st->cells[i];
    }
    free(reg);
    st->n_cells = k;
    if (!k)
        return cdm_err_at(err, CARDEM_EINVAL, s->region.mark,
                          "stimulus '%s': the region holds no cell of population '%s'", s->name, s->population);
    return 0;
}

static int resolve_stimuli(cdm_sim *sim, cdm_err *err)
{
    const cdm_pipeline *p = sim->p;
    sim->stim = calloc(p->n_stim + 1, sizeof *sim->stim);
    if (!sim->stim)
        return cdm_errf(err, CARDEM_ENOMEM, "out of memory");
    sim->n_stim = p->n_stim;
    for (size_t i = 0; i < p->n_stim; i++) {
        const cdm_stimulus_spec *s = &p->stim[i];
        cdm_stimulus *st = &sim->stim[i];
        st->spec = s;
        st->on = -1; /* unknown: the first step (or a restore) writes I_stim */
        int rc;
        if (s->population) {
            size_t j = 0;
            while (strcmp(p->pops[j].name, s->population) != 0)
                j++;
            rc = cdm_select_cells(p, sim->tissue, &p->pops[j].sel, &st->cells, &st->n_cells, err);
            if (!rc && s->has_region)
                rc = keep_region(sim, s, st, err);
        } else if (s->has_region) {
            rc = cdm_select_cells(p, sim->tissue, &s->region, &st->cells, &st->n_cells, err);
        } else {
            cdm_selector all = {.mark = s->mark, .all = 1};
            rc = cdm_select_cells(p, sim->tissue, &all, &st->cells, &st->n_cells, err);
        }
        if (rc)
            return rc;
    }
    return 0;
}

/* Index of cell within a sorted population, or SIZE_MAX. */
static size_t local_index(const cdm_instance *in, size_t cell)
{
    size_t lo = 0, hi = in->n_cells;
    while (lo < hi) {
        size_t mid = (lo + hi) / 2;
        if (in->cells[mid] < cell)
            lo = mid + 1;
        else
            hi = mid;
    }
    return lo < in->n_cells && in->cells[lo] == cell ? lo : SIZE_MAX;
}

static int check_probes(cdm_sim *sim, cdm_err *err)
{
    const cdm_pipeline *p = sim->p;
    for (size_t i = 0; i < p->n_probes; i++) {
        const cdm_probe_spec *s = &p->probes[i];
        for (size_t f = 0; f < s->n_fields; f++)
            if (cdm_sim_field_id(sim, s->fields[f]) == SIZE_MAX) {
                const char *names[128];
                size_t n = 0;
                for (size_t q = 0; q < sim->n_fields && n < 128; q++)
                    names[n++] = sim->fields[q].name;
                const char *near = cdm_nearest(s->fields[f], names, n);
                return cdm_err_at(err, CARDEM_EINVAL, s->field_marks[f],
                                  "probe '%s': no field '%s' in this pipeline%s%s%s", s->label, s->fields[f],
                                  near ? "; did you mean '" : "", near ? near : "", near ? "'?" : "");
            }
        for (size_t q = 0; q < s->n_states; q++) {
            if (strcmp(s->states[q], "all") == 0)
                continue;
            int found = 0;
            for (size_t k = 0; k < sim->n_inst && !found; k++) {
                cdm_instance *in = &sim->inst[k];
                if (local_index(in, s->cell) == SIZE_MAX)
                    continue;
                for (size_t a = 0; a < in->n_states && !found; a++)
                    found = in->states[a].per_cell && strcmp(in->states[a].name, s->states[q]) == 0;
            }
            if (!found)
                return cdm_err_at(err, CARDEM_EINVAL, s->state_marks[q],
                                  "probe '%s': no module on cell %zu has a per-cell state '%s' (probe 'states: all' to "
                                  "see them)",
                                  s->label, s->cell, s->states[q]);
        }
    }
    for (size_t i = 0; i < p->output.n_snapshot_fields; i++)
        if (cdm_sim_field_id(sim, p->output.snapshot_fields[i]) == SIZE_MAX)
            return cdm_err_at(err, CARDEM_EINVAL, p->output.snapshot_marks[i],
                              "output.snapshot_fields: no field '%s' in this pipeline", p->output.snapshot_fields[i]);
    return 0;
}

/* path made absolute and reduced lexically ("a/./b" and "a/x/../b" are
 * "a/b"), for files that do not exist yet. */
static void lexical_path(const char *path, char *out, size_t len)
{
    char buf[PATH_MAX];
    if (path[0] == '/' || !getcwd(buf, sizeof buf))
        snprintf(buf, sizeof buf, "%s", path);
    else
        snprintf(buf + strlen(buf), sizeof buf - strlen(buf), "/%s", path);
    size_t n = 0;
    out[0] = '\0';
    for (char *save = NULL, *part = strtok_r(buf, "/", &save); part; part = strtok_r(NULL, "/", &save)) {
        if (strcmp(part, ".") == 0)
            continue;
        if (strcmp(part, "..") == 0) {
            while (n > 0 && out[--n] != '/')
                ;
            out[n] = '\0';
            continue;
        }
        n += (size_t)snprintf(out + n, n < len ? len - n : 0, "/%s", part);
    }
}

/* Do paths a and b name one file? The same inode when both exist, else
 * the same path once reduced. */
static int same_file(const char *a, const char *b)
{
    struct stat sa, sb;
    if (stat(a, &sa) == 0 && stat(b, &sb) == 0)
        return sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino;
    char la[PATH_MAX], lb[PATH_MAX];
    lexical_path(a, la, sizeof la);
    lexical_path(b, lb, sizeof lb);
    return strcmp(la, lb) == 0;
}

/* The output, the checkpoint and the restored checkpoint are three files:
 * one given twice would be destroyed by the other's writer. */
static int distinct_files(cdm_sim *sim, cdm_err *err)
{
    const char *o = sim->output_path;
    const char *c = sim->opt.checkpoint_file, *r = sim->opt.restore_file;
    if (o && c && same_file(o, c))
        return cdm_errf(err, CARDEM_EINVAL, "--checkpoint %s is the output file; give the checkpoint its own file "
                        "(the default is OUTPUT.ckpt.h5)", c);
    if (o && r && same_file(o, r))
        return cdm_errf(err, CARDEM_EINVAL, "--restore %s is the output file; write the restored run to another "
                        "file (--output)", r);
    return 0;
}

/* --checkpoint-every must fall on steps; the file defaults to OUTPUT.ckpt.h5. */
static int checkpoint_options(cdm_sim *sim, cdm_err *err)
{
    double every = sim->opt.checkpoint_every_ms, dt = sim->p->dt_ms;
    int rc = distinct_files(sim, err);
    if (rc)
        return rc;
    if (every <= 0)
        return 0;
    double steps = every / dt;
    if (steps < 0.5 || fabs(steps - round(steps)) > 1e-6 * steps)
        return cdm_errf(err, CARDEM_EINVAL, "--checkpoint-every %g is not a whole number of steps of dt_ms = %g",
                        every, dt);
    if (!sim->opt.checkpoint_file) {
        const char *o = sim->output_path;
        size_t len = strlen(o ? o : "cardem") + 16;
        if (!(sim->checkpoint_path = malloc(len)))
            return cdm_errf(err, CARDEM_ENOMEM, "out of memory");
        snprintf(sim->checkpoint_path, len, "%s.ckpt.h5", o ? o : "cardem");
        sim->opt.checkpoint_file = sim->checkpoint_path;
    }
    return 0;
}

/* ---- build -------------------------------------------------------------- */

/* The physical range of each published state (ABI 1.4 state_range; none
 * for older modules), checked with the NaNs in check.c. A range the module
 * gets wrong (min > max, NaN) is the module's fault, named at build time. */
static int state_ranges(cdm_instance *in, cdm_err *err)
{
    const cardem_module_desc *d = in->mod.desc;
    in->state_range = malloc((2 * in->n_states + 1) * sizeof *in->state_range);
    if (!in->state_range)
        return cdm_errf(err, CARDEM_ENOMEM, "out of memory");
    for (size_t a = 0; a < in->n_states; a++) {
        double lo, hi;
        if (d->abi_minor < 4 || !d->state_range || !d->state_range(in->inst, a, &lo, &hi))
            lo = -INFINITY, hi = INFINITY;
        else if (!(lo <= hi))
            return cdm_errf(err, CARDEM_EABI, "module '%s' gives state '%s' the range [%g, %g]; fix its state_range",
                            d->name, in->states[a].name, lo, hi);
        in->state_range[2 * a] = lo;
        in->state_range[2 * a + 1] = hi;
    }
    return 0;
}

/* Threads: --threads, else OMP_NUM_THREADS (its first number: OpenMP 5.2,
 * section 21.1.2, allows a list per nesting level), else every core. */
static int thread_count(const cdm_run_options *opt, int *threads, cdm_err *err)
{
    *threads = opt->threads > 0 ? opt->threads : omp_get_num_procs();
    const char *env = getenv("OMP_NUM_THREADS");
    if (opt->threads > 0 || !env || !*env)
        return 0;
    char *end = NULL;
    long n = strtol(env, &end, 10);
    if (end == env || (*end && *end != ',') || n < 1 || n > 1024)
        return cdm_errf(err, CARDEM_EINVAL, "OMP_NUM_THREADS='%s': give a whole number from 1 to 1024, or unset it "
                        "(--threads N takes precedence)", env);
    *threads = (int)n;
    return 0;
}

int cdm_sim_build(cdm_sim **out, cdm_pipeline *p, const cdm_modpath *mp, const cdm_run_options *opt, cdm_err *err)
{
    cdm_sim *sim = calloc(1, sizeof *sim);
    if (!sim)
        return cdm_errf(err, CARDEM_ENOMEM, "out of memory");
    *out = sim;
    sim->p = p;
    sim->opt = *opt;
    sim->err = err;
    int rc = thread_count(opt, &sim->threads, err);
    if (rc)
        return rc;
    sim->n_cells = p->tissue.n_cells;
    rc = cdm_tissue_build(&p->tissue, &sim->tissue, err);
    if (rc)
        return rc;
    sim->x_um = cdm_tissue_view(sim->tissue)->x_um;
    sim->y_um = cdm_tissue_view(sim->tissue)->y_um;
    cdm_host_init(sim);

    sim->inst = calloc(p->n_inst + 1, sizeof *sim->inst);
    if (!sim->inst)
        return cdm_errf(err, CARDEM_ENOMEM, "out of memory");
    for (size_t k = 0; k < p->n_inst && !rc; k++) {
        cdm_instance *in = &sim->inst[k];
        in->spec = &p->inst[k];
        sim->n_inst = k + 1;
        rc = open_instance(sim, in, mp, err);
        if (!rc)
            rc = resolve_population(sim, in, err);
        if (!rc)
            rc = resolve_params(in, err);
    }
    if (!rc)
        rc = check_coverage(sim, err);
    if (!rc)
        rc = link_fields(sim, mp, err);
    for (size_t k = 0; k < sim->n_inst && !rc; k++) {
        cdm_instance *in = &sim->inst[k];
        cardem_module_ctx *c = &in->ctx;
        c->host = &sim->host;
        c->hctx = in;
        c->instance = in->name;
        c->n_cells_total = sim->n_cells;
        c->n_cells = in->n_cells;
        c->cells = in->cells;
        c->params = in->params;
        c->dt_ms = p->dt_ms * (double)in->spec->every;
        c->seed = p->tissue.seed;
        sim->current = in;
        rc = in->mod.desc->ops.create(c, &in->inst);
        if (rc && !err->status)
            cdm_err_at(err, rc, in->spec->mark, "%s: create failed: %s", in->name, cdm_strerror(rc));
        if (!rc) {
            in->n_states = in->mod.desc->ops.states(in->inst, NULL);
            in->states = calloc(in->n_states + 1, sizeof *in->states);
            if (!in->states)
                rc = cdm_errf(err, CARDEM_ENOMEM, "out of memory");
            else
                in->mod.desc->ops.states(in->inst, in->states);
        }
        if (!rc)
            rc = state_ranges(in, err);
    }
    /* init writes each instance's initial fields; the modules that read
     * other stages' values to set up (coupling: Vm, Cm; analysis: Vm) go
     * after those that write them: ionic .. mechanics, then coupling, then
     * analysis. */
    for (int pass = 0; pass < 3 && !rc; pass++)
        for (size_t k = 0; k < sim->n_inst && !rc; k++) {
            cdm_instance *in = &sim->inst[k];
            cardem_stage st = in->mod.desc->stage;
            int want = st == CARDEM_STAGE_COUPLING ? 1 : st == CARDEM_STAGE_ANALYSIS ? 2 : 0;
            if (want != pass)
                continue;
            sim->current = in;
            if (in->mod.desc->ops.init && (rc = in->mod.desc->ops.init(in->inst)) && !err->status)
                cdm_err_at(err, rc, in->spec->mark, "%s: init failed: %s", in->name, cdm_strerror(rc));
            if (!rc && in->spec->initial_state)
                rc = cdm_initial_state_apply(in, err);
        }
    if (!rc)
        rc = resolve_stimuli(sim, err);
    if (!rc)
        rc = check_probes(sim, err);
    if (!rc && opt->restore_file)
        rc = cdm_checkpoint_read(sim, opt->restore_file, err);
    if (!rc)
        rc = cdm_sim_check_states(sim, (double)sim->step * p->dt_ms, 1, err);
    if (!rc) {
        const char *o = opt->output_file ? opt->output_file : p->output.file;
        if (o && !(sim->output_path = strdup(o)))
            rc = cdm_errf(err, CARDEM_ENOMEM, "out of memory");
    }
    if (!rc)
        rc = checkpoint_options(sim, err);
    return rc;
}

void cdm_sim_free(cdm_sim *sim)
{
    if (!sim)
        return;
    cdm_err ignore = {0};
    cdm_output_close(sim->out, &ignore);
    for (size_t k = 0; k < sim->n_inst; k++) {
        cdm_instance *in = &sim->inst[k];
        if (in->inst)
            in->mod.desc->ops.destroy(in->inst);
        cdm_module_close(&in->mod);
        free(in->cells);
        free(in->params);
        free(in->param_marks);
        free(in->field_ids);
        free(in->field_writers);
        free(in->states);
        free(in->state_range);
    }
    free(sim->inst);
    for (size_t f = 0; f < sim->n_fields; f++) {
        free(sim->fields[f].name);
        free(sim->fields[f].unit);
        free(sim->fields[f].data);
    }
    free(sim->fields);
    for (size_t i = 0; i < sim->n_stim; i++)
        free(sim->stim[i].cells);
    free(sim->stim);
    for (size_t i = 0; i < sim->n_probes; i++)
        free(sim->probes[i].traces);
    free(sim->probes);
    free(sim->snap_ids);
    free(sim->snap_fields);
    cdm_tissue_free(sim->tissue);
    free(sim->output_path);
    free(sim->checkpoint_path);
    free(sim);
}

size_t cdm_sim_n_cells(const cdm_sim *sim)
{
    return sim->n_cells;
}

long cdm_sim_steps_done(const cdm_sim *sim)
{
    return sim->step;
}

const char *cdm_sim_output_path(const cdm_sim *sim)
{
    return sim->output_path;
}

size_t cdm_sim_local_index(const cdm_instance *in, size_t cell)
{
    return local_index(in, cell);
}

void cdm_sim_describe(const cdm_sim *sim, FILE *f)
{
    const cardem_tissue *t = cdm_tissue_view(sim->tissue);
    const cardem_graph *g = cdm_tissue_graph(sim->tissue);
    double box[4];
    cdm_tissue_bbox(sim->tissue, box);
    fprintf(f, "tissue: %s, %zu x %zu cells of %g x %g um, %.4g x %.4g mm\n", cdm_layout_name(t->layout), t->cells_x,
            t->cells_y, t->cell_width_um, t->cell_length_um, (box[1] - box[0]) / 1000, (box[3] - box[2]) / 1000);
    if (t->particles_per_cell)
        fprintf(f, "clumps: %u particles per cell (r %g um, spacing %g um), %zu particles; %zu bonds (gap <= %g r), "
                   "%.3g per cell\n",
                t->particles_per_cell, t->particle_radius_um, t->particle_spacing_um,
                t->n_cells * t->particles_per_cell, t->n_bonds, t->bond_gap_factor,
                t->n_cells ? (double)t->n_bonds / (double)t->n_cells : 0.0);
    size_t *h = cdm_graph_degree_histogram(g);
    if (!h)
        return;
    fprintf(f, "neighbours (bonding rule): mean %.4g, max %zu; cells by degree:",
            t->n_cells ? (double)g->offsets[t->n_cells] / (double)t->n_cells : 0.0, g->max_degree);
    for (size_t k = 0; k <= g->max_degree; k++)
        if (h[k])
            fprintf(f, " %zu: %zu", k, h[k]);
    fprintf(f, "\n");
    free(h);
}
