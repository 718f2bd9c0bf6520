/* pipeline.c — reading a pipeline: every section's keys checked against
 * its schema, every value typed and range-checked, with the file, line and
 * column of the offending text in each message. */
#include "pipeline.h"

#include <libgen.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "module_loader.h"
#include "strset.h"

#ifndef CARDEM_SOURCE_PARAMS_DIR
#define CARDEM_SOURCE_PARAMS_DIR ""
#endif
#ifndef CARDEM_INSTALL_PARAMS_DIR
#define CARDEM_INSTALL_PARAMS_DIR ""
#endif

#define COUNT(a) (sizeof(a) / sizeof((a)[0]))

static int file_exists(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0 && S_ISREG(st.st_mode);
}

char *cdm_resolve_data_file(const char *name, const char *base_dir, const char *subdir)
{
    char buf[4096];
    if (name[0] == '/')
        return file_exists(name) ? strdup(name) : NULL;
    /* Beside the pipeline, in its subfolder, then relative to the working
     * directory (where outputs such as state files are written), then the
     * project's and the installed parameter sets. */
    const char *bases[] = {base_dir, base_dir, ".", CARDEM_SOURCE_PARAMS_DIR, CARDEM_INSTALL_PARAMS_DIR};
    const char *subs[] = {"", subdir, "", "", ""};
    for (size_t i = 0; i < COUNT(bases); i++) {
        if (!bases[i] || !*bases[i] || !subs[i])
            continue;
        snprintf(buf, sizeof buf, "%s%s%s/%s", bases[i], *subs[i] ? "/" : "", subs[i], name);
        if (file_exists(buf))
            return strdup(buf);
    }
    return NULL;
}

/* ---- small typed getters ------------------------------------------------ */

static int get_double(const cdm_ynode *map, const char *key, const char *unit, int required, double lo, double hi,
                      double *out, const char *section, cdm_err *err)
{
    const cdm_ynode *n = cdm_ymap_get(map, key);
    char what[160];
    snprintf(what, sizeof what, "%s.%s", section, key);
    if (!n) {
        if (required)
            return cdm_err_at(err, CARDEM_EINVAL, map->mark, "%s is missing; add '%s: <number>'", what, key);
        return 0;
    }
    int rc = cdm_yscalar_double(n, what, unit, out, err);
    if (rc)
        return rc;
    if (*out < lo || *out > hi)
        return cdm_err_at(err, CARDEM_EINVAL, n->mark, "%s = %g is out of range [%g, %g]", what, *out, lo, hi);
    return 0;
}

static int get_long(const cdm_ynode *map, const char *key, int required, long lo, long hi, long *out,
                    const char *section, cdm_err *err)
{
    const cdm_ynode *n = cdm_ymap_get(map, key);
    char what[160];
    snprintf(what, sizeof what, "%s.%s", section, key);
    if (!n) {
        if (required)
            return cdm_err_at(err, CARDEM_EINVAL, map->mark, "%s is missing; add '%s: <whole number>'", what, key);
        return 0;
    }
    int rc = cdm_yscalar_long(n, what, out, err);
    if (rc)
        return rc;
    if (*out < lo || *out > hi)
        return cdm_err_at(err, CARDEM_EINVAL, n->mark, "%s = %ld is out of range [%ld, %ld]", what, *out, lo, hi);
    return 0;
}

static int get_string(const cdm_ynode *map, const char *key, int required, char **out, cdm_mark *mark,
                      const char *section, cdm_err *err)
{
    const cdm_ynode *n = cdm_ymap_get(map, key);
    char what[160];
    snprintf(what, sizeof what, "%s.%s", section, key);
    if (!n) {
        if (required)
            return cdm_err_at(err, CARDEM_EINVAL, map->mark, "%s is missing", what);
        return 0;
    }
    const char *s;
    int rc = cdm_yscalar_string(n, what, &s, err);
    if (rc)
        return rc;
    if (!*s)
        return cdm_err_at(err, CARDEM_EINVAL, n->mark, "%s is empty", what);
    if (!(*out = strdup(s)))
        return cdm_errf(err, CARDEM_ENOMEM, "out of memory");
    if (mark)
        *mark = n->mark;
    return 0;
}

/* A list of strings, or a single string taken as a list of one. */
static int get_string_list(const cdm_ynode *n, const char *what, char ***out, cdm_mark **marks, size_t *count,
                           cdm_err *err)
{
    size_t m = n->kind == CDM_YSEQ ? n->n : 1;
    char **v = calloc(m + 1, sizeof *v);
    cdm_mark *mk = calloc(m + 1, sizeof *mk);
    if (!v || !mk) {
        free(v);
        free(mk);
        return cdm_errf(err, CARDEM_ENOMEM, "out of memory");
    }
    for (size_t i = 0; i < m; i++) {
        const cdm_ynode *it = n->kind == CDM_YSEQ ? n->items[i] : n;
        const char *s;
        int rc = cdm_yscalar_string(it, what, &s, err);
        if (!rc && n->kind != CDM_YSEQ && strchr(s, ','))
            rc = cdm_err_at(err, CARDEM_EINVAL, it->mark, "%s: '%s' is one value; write a list: [%s]", what, s, s);
        if (rc) {
            cdm_strv_free(v);
            free(mk);
            return rc;
        }
        for (size_t j = 0; j < i; j++)
            if (strcmp(v[j], s) == 0) {
                cdm_strv_free(v);
                free(mk);
                return cdm_err_at(err, CARDEM_EINVAL, it->mark, "%s lists '%s' twice; name each once", what, s);
            }
        v[i] = strdup(s);
        mk[i] = it->mark;
        if (!v[i]) {
            cdm_strv_free(v);
            free(mk);
            return cdm_errf(err, CARDEM_ENOMEM, "out of memory");
        }
    }
    *out = v;
    if (marks)
        *marks = mk;
    else
        free(mk);
    *count = m;
    return 0;
}

static int get_range(const cdm_ynode *n, const char *what, size_t out[2], cdm_err *err)
{
    if (n->kind != CDM_YSEQ || n->n != 2)
        return cdm_err_at(err, CARDEM_EINVAL, n->mark, "%s must be a list [first, end) of two whole numbers", what);
    long v[2];
    for (int i = 0; i < 2; i++) {
        int rc = cdm_yscalar_long(n->items[i], what, &v[i], err);
        if (rc)
            return rc;
    }
    if (v[0] < 0 || v[1] <= v[0])
        return cdm_err_at(err, CARDEM_EINVAL, n->mark, "%s = [%ld, %ld) is empty or negative; write [first, end)",
                          what, v[0], v[1]);
    out[0] = (size_t)v[0];
    out[1] = (size_t)v[1];
    return 0;
}

static int get_um_range(const cdm_ynode *n, const char *what, double out[2], cdm_err *err)
{
    if (n->kind != CDM_YSEQ || n->n != 2)
        return cdm_err_at(err, CARDEM_EINVAL, n->mark, "%s must be a list [from, to) of two lengths in um", what);
    for (int i = 0; i < 2; i++) {
        int rc = cdm_yscalar_double(n->items[i], what, "um", &out[i], err);
        if (rc)
            return rc;
    }
    if (!(out[1] > out[0]))
        return cdm_err_at(err, CARDEM_EINVAL, n->mark, "%s = [%g, %g) is empty; write [from, to) with from < to", what,
                          out[0], out[1]);
    return 0;
}

/* Intervals of simulated time must be whole numbers of steps, so that
 * sampling and pulses fall on steps exactly. */
static int check_whole_steps(const cdm_ynode *map, const char *key, double ms, double dt_ms, const char *what,
                             cdm_err *err)
{
    double steps = ms / dt_ms;
    if (ms > 0 && fabs(steps - round(steps)) > 1e-6 * fmax(1.0, steps))
        return cdm_err_at(err, CARDEM_EINVAL, cdm_ymap_get(map, key)->mark,
                          "%s.%s = %g is not a whole number of steps of dt_ms = %g", what, key, ms, dt_ms);
    if (ms > 0 && round(steps) < 1)
        return cdm_err_at(err, CARDEM_EINVAL, cdm_ymap_get(map, key)->mark,
                          "%s.%s = %g ms is shorter than one step (dt_ms = %g); give a whole number of steps", what,
                          key, ms, dt_ms);
    return 0;
}

/* ---- sections ------------------------------------------------------------ */

/* tissue.edges of layout cells: [[a, b], ...], each pair of distinct cells
 * once (either order); they become the tissue's neighbour graph. */
static int parse_edges(cdm_tissue_spec *ts, const cdm_ynode *e, cdm_err *err)
{
    if (e->kind != CDM_YSEQ || e->n == 0)
        return cdm_err_at(err, CARDEM_EINVAL, e->mark,
                          "tissue.edges must be a non-empty list of cell pairs, e.g. [[0, 1], [0, 2]]");
    if (!(ts->edges = calloc(2 * e->n, sizeof *ts->edges)))
        return cdm_errf(err, CARDEM_ENOMEM, "out of memory");
    ts->n_edges = e->n;
    for (size_t i = 0; i < e->n; i++) {
        const cdm_ynode *it = e->items[i];
        char what[64];
        snprintf(what, sizeof what, "tissue.edges[%zu]", i);
        if (it->kind != CDM_YSEQ || it->n != 2)
            return cdm_err_at(err, CARDEM_EINVAL, it->mark, "%s must be a pair [a, b] of cell indices", what);
        long v[2];
        for (int k = 0; k < 2; k++) {
            int rc = cdm_yscalar_long(it->items[k], what, &v[k], err);
            if (rc)
                return rc;
            if (v[k] < 0 || (size_t)v[k] >= ts->n_cells)
                return cdm_err_at(err, CARDEM_EINVAL, it->items[k]->mark,
                                  "%s: cell %ld is outside the tissue's cells 0..%zu", what, v[k], ts->n_cells - 1);
        }
        if (v[0] == v[1])
            return cdm_err_at(err, CARDEM_EINVAL, it->mark, "%s = [%ld, %ld] joins a cell to itself; remove it",
                              what, v[0], v[1]);
        for (size_t j = 0; j < i; j++) {
            long a = ts->edges[2 * j], b = ts->edges[2 * j + 1];
            if ((a == v[0] && b == v[1]) || (a == v[1] && b == v[0]))
                return cdm_err_at(err, CARDEM_EINVAL, it->mark,
                                  "%s = [%ld, %ld] repeats tissue.edges[%zu] (line %d); give each pair once", what,
                                  v[0], v[1], j, e->items[j]->mark.line);
        }
        ts->edges[2 * i] = (uint32_t)v[0];
        ts->edges[2 * i + 1] = (uint32_t)v[1];
    }
    return 0;
}

static int parse_tissue(cdm_pipeline *p, const cdm_ynode *t, cdm_err *err)
{
    static const char *const keys[] = {"layout",        "count", "cells_x",           "cells_y",   "cell_length_um",
                                       "cell_width_um", "seed",  "particles_per_cell", "bond_gap_r", "edges"};
    int rc = cdm_ymap_check_keys(t, keys, COUNT(keys), "tissue", err);
    if (rc)
        return rc;
    char *layout = NULL;
    cdm_mark lm;
    if ((rc = get_string(t, "layout", 1, &layout, &lm, "tissue", err)))
        return rc;
    static const char *const layouts[] = {"cells", "grid", "fibres"};
    cdm_tissue_spec *ts = &p->tissue;
    long count = 0, nx = 0, ny = 0, seed = 1;
    if (strcmp(layout, "cells") == 0) {
        ts->layout = CDM_LAYOUT_CELLS;
        if (cdm_ymap_get(t, "cells_x") || cdm_ymap_get(t, "cells_y"))
            rc = cdm_err_at(err, CARDEM_EINVAL, t->mark, "layout 'cells' takes 'count', not cells_x/cells_y");
        if (!rc)
            rc = get_long(t, "count", 1, 1, 100000000L, &count, "tissue", err);
        nx = count;
        ny = 1;
    } else if (strcmp(layout, "grid") == 0 || strcmp(layout, "fibres") == 0) {
        ts->layout = layout[0] == 'g' ? CDM_LAYOUT_GRID : CDM_LAYOUT_FIBRES;
        if (cdm_ymap_get(t, "count"))
            rc = cdm_err_at(err, CARDEM_EINVAL, t->mark, "layout '%s' takes cells_x and cells_y, not 'count'", layout);
        if (!rc)
            rc = get_long(t, "cells_x", 1, 1, 100000, &nx, "tissue", err);
        if (!rc)
            rc = get_long(t, "cells_y", 1, 1, 100000, &ny, "tissue", err);
        if (!rc && (double)nx * (double)ny > 1e8)
            rc = cdm_err_at(err, CARDEM_EINVAL, t->mark, "tissue of %ld x %ld cells exceeds 1e8 cells", nx, ny);
    } else {
        const char *near = cdm_nearest(layout, layouts, COUNT(layouts));
        rc = cdm_err_at(err, CARDEM_EINVAL, lm, "unknown tissue layout '%s'%s%s%s; this build has: cells, grid, fibres",
                        layout, near ? " (did you mean '" : "", near ? near : "", near ? "'?)" : "");
    }
    free(layout);
    if (rc)
        return rc;
    ts->cells_x = (size_t)nx;
    ts->cells_y = (size_t)ny;
    ts->n_cells = (size_t)nx * (size_t)ny;
    ts->cell_length_um = 100.0;
    ts->cell_width_um = 16.0;
    if ((rc = get_double(t, "cell_length_um", "um", 0, 1, 1000, &ts->cell_length_um, "tissue", err)) ||
        (rc = get_double(t, "cell_width_um", "um", 0, 1, 1000, &ts->cell_width_um, "tissue", err)) ||
        (rc = get_long(t, "seed", 0, 0, 0x7fffffffL, &seed, "tissue", err)))
        return rc;
    ts->seed = (uint64_t)seed;
    long ppc = 9;
    ts->bond_gap_r = 0.25;
    if (ts->layout == CDM_LAYOUT_CELLS) {
        const cdm_ynode *k = cdm_ymap_get(t, "particles_per_cell") ? cdm_ymap_get(t, "particles_per_cell")
                                                                   : cdm_ymap_get(t, "bond_gap_r");
        if (k)
            return cdm_err_at(err, CARDEM_EINVAL, k->key_mark,
                              "layout 'cells' has no clumps or bonds; remove '%s' or use layout grid or fibres",
                              k->key);
    }
    /* Brocklehurst et al. 2017 section 2.3: 9 particles per cell, bonds at a
     * surface gap <= 0.25 r. */
    if ((rc = get_long(t, "particles_per_cell", 0, 1, 255, &ppc, "tissue", err)) ||
        (rc = get_double(t, "bond_gap_r", "1", 0, 0, 2, &ts->bond_gap_r, "tissue", err)))
        return rc;
    ts->particles_per_cell = (unsigned)ppc;
    const cdm_ynode *e = cdm_ymap_get(t, "edges");
    if (e && ts->layout != CDM_LAYOUT_CELLS)
        return cdm_err_at(err, CARDEM_EINVAL, e->key_mark,
                          "tissue.edges is for layout 'cells'; grid and fibres get their neighbours from the bonding "
                          "rule");
    if (e && (rc = parse_edges(ts, e, err)))
        return rc;
    if (ts->layout != CDM_LAYOUT_CELLS && ts->cell_length_um < ts->cell_width_um)
        return cdm_err_at(err, CARDEM_EINVAL, t->mark,
                          "tissue: cell_length_um = %g is shorter than cell_width_um = %g; a clump of discs of "
                          "diameter the width needs length >= width",
                          ts->cell_length_um, ts->cell_width_um);
    return 0;
}

static int parse_time(cdm_pipeline *p, const cdm_ynode *t, cdm_err *err)
{
    static const char *const keys[] = {"duration_ms", "dt_ms"};
    int rc = cdm_ymap_check_keys(t, keys, COUNT(keys), "time", err);
    if (rc || (rc = get_double(t, "duration_ms", "ms", 1, 0, 1e9, &p->duration_ms, "time", err)) ||
        (rc = get_double(t, "dt_ms", "ms", 1, 1e-6, 10, &p->dt_ms, "time", err)))
        return rc;
    p->n_steps = lround(p->duration_ms / p->dt_ms);
    return check_whole_steps(t, "duration_ms", p->duration_ms, p->dt_ms, "time", err);
}

static int parse_selector(const cdm_pipeline *p, const cdm_ynode *n, const char *what, int allow_except,
                          cdm_selector *s, cdm_err *err)
{
    static const char *const keys[] = {"all",  "index_range", "x_cells", "y_cells", "x_um",      "y_um",
                                       "cells", "map",        "label",   "random",  "all_except"};
    memset(s, 0, sizeof *s);
    s->mark = n->mark;
    int rc = cdm_ymap_check_keys(n, keys, allow_except ? COUNT(keys) : COUNT(keys) - 1, what, err);
    if (rc)
        return rc;
    int kinds = 0;
    char w[160];
    const cdm_ynode *v;
    if ((v = cdm_ymap_get(n, "all"))) {
        snprintf(w, sizeof w, "%s.all", what);
        if ((rc = cdm_yscalar_bool(v, w, &s->all, err)))
            return rc;
        if (!s->all)
            return cdm_err_at(err, CARDEM_EINVAL, v->mark, "%s: 'all: false' selects nothing; remove it", what);
        kinds++;
    }
    if ((v = cdm_ymap_get(n, "index_range"))) {
        snprintf(w, sizeof w, "%s.index_range", what);
        if ((rc = get_range(v, w, s->index_range, err)))
            return rc;
        s->has_index_range = 1;
        kinds++;
    }
    int xy = 0;
    if ((v = cdm_ymap_get(n, "x_cells"))) {
        snprintf(w, sizeof w, "%s.x_cells", what);
        if ((rc = get_range(v, w, s->x_range, err)))
            return rc;
        s->has_x = xy = 1;
    }
    if ((v = cdm_ymap_get(n, "y_cells"))) {
        snprintf(w, sizeof w, "%s.y_cells", what);
        if ((rc = get_range(v, w, s->y_range, err)))
            return rc;
        s->has_y = xy = 1;
    }
    int xy_um = 0;
    if ((v = cdm_ymap_get(n, "x_um"))) {
        snprintf(w, sizeof w, "%s.x_um", what);
        if ((rc = get_um_range(v, w, s->x_um, err)))
            return rc;
        s->has_x_um = xy_um = 1;
    }
    if ((v = cdm_ymap_get(n, "y_um"))) {
        snprintf(w, sizeof w, "%s.y_um", what);
        if ((rc = get_um_range(v, w, s->y_um, err)))
            return rc;
        s->has_y_um = xy_um = 1;
    }
    if (xy && xy_um)
        return cdm_err_at(err, CARDEM_EINVAL, n->mark, "%s: give the region in cells (x_cells/y_cells) or in "
                          "micrometres (x_um/y_um), not both", what);
    kinds += xy + xy_um;
    if ((v = cdm_ymap_get(n, "cells"))) {
        snprintf(w, sizeof w, "%s.cells", what);
        if (v->kind != CDM_YSEQ || v->n == 0)
            return cdm_err_at(err, CARDEM_EINVAL, v->mark, "%s must be a non-empty list of cell indices", w);
        s->list = calloc(v->n, sizeof *s->list);
        if (!s->list)
            return cdm_errf(err, CARDEM_ENOMEM, "out of memory");
        s->n_list = v->n;
        for (size_t i = 0; i < v->n; i++) {
            long c;
            if ((rc = cdm_yscalar_long(v->items[i], w, &c, err)))
                return rc;
            if (c < 0 || (size_t)c >= p->tissue.n_cells)
                return cdm_err_at(err, CARDEM_EINVAL, v->items[i]->mark, "%s: cell %ld is outside 0..%zu", w, c,
                                  p->tissue.n_cells - 1);
            s->list[i] = (size_t)c;
        }
        kinds++;
    }
    if ((v = cdm_ymap_get(n, "map"))) {
        snprintf(w, sizeof w, "%s.map", what);
        const char *f;
        if ((rc = cdm_yscalar_string(v, w, &f, err)))
            return rc;
        s->map_file = cdm_resolve_data_file(f, p->dir, "maps");
        if (!s->map_file)
            return cdm_err_at(err, CARDEM_ENOTFOUND, v->mark, "%s: file '%s' not found (looked beside %s, in its maps/, "
                              "and in the working directory)",
                              w, f, p->path);
        if (!cdm_ymap_get(n, "label"))
            return cdm_err_at(err, CARDEM_EINVAL, v->mark, "%s needs 'label: <integer>' to select cells of the map", w);
        if ((rc = get_long(n, "label", 1, -1000000, 1000000, &s->map_label, what, err)))
            return rc;
        kinds++;
    } else if ((v = cdm_ymap_get(n, "label"))) {
        return cdm_err_at(err, CARDEM_EINVAL, v->key_mark, "%s: 'label' only goes with 'map'", what);
    }
    if ((v = cdm_ymap_get(n, "random"))) {
        snprintf(w, sizeof w, "%s.random", what);
        static const char *const rkeys[] = {"fraction", "seed"};
        long seed = 0;
        if ((rc = cdm_ynode_expect(v, CDM_YMAP, w, err)) || (rc = cdm_ymap_check_keys(v, rkeys, 2, w, err)) ||
            (rc = get_double(v, "fraction", "1", 1, 0, 1, &s->random_fraction, w, err)) ||
            (rc = get_long(v, "seed", 1, 0, 0x7fffffffL, &seed, w, err)))
            return rc;
        if (!(s->random_fraction > 0))
            return cdm_err_at(err, CARDEM_EINVAL, v->mark, "%s.fraction = 0 selects nothing; use a fraction in (0, 1]",
                              w);
        s->random_seed = (uint64_t)seed;
        s->has_random = 1;
        kinds++;
    }
    if ((v = cdm_ymap_get(n, "all_except"))) {
        snprintf(w, sizeof w, "%s.all_except", what);
        if ((rc = get_string_list(v, w, &s->all_except, NULL, &s->n_all_except, err)))
            return rc;
        kinds++;
    }
    if (kinds != 1)
        return cdm_err_at(err, CARDEM_EINVAL, n->mark,
                          "%s must name its cells one way: all, index_range, x_cells/y_cells, x_um/y_um, cells, map+label, "
                          "random or all_except (found %d)",
                          what, kinds);
    if (s->has_y && p->tissue.layout == CDM_LAYOUT_CELLS)
        return cdm_err_at(err, CARDEM_EINVAL, n->mark, "%s: y_cells needs a grid or fibres layout", what);
    return 0;
}

static void selector_free(cdm_selector *s)
{
    free(s->list);
    free(s->map_file);
    cdm_strv_free(s->all_except);
}

static int parse_populations(cdm_pipeline *p, const cdm_ynode *n, cdm_err *err)
{
    int rc = cdm_ynode_expect(n, CDM_YMAP, "populations", err);
    if (rc)
        return rc;
    p->pops = calloc(n->n + 1, sizeof *p->pops);
    if (!p->pops)
        return cdm_errf(err, CARDEM_ENOMEM, "out of memory");
    for (size_t i = 0; i < n->n; i++) {
        char what[160];
        snprintf(what, sizeof what, "populations.%s", n->items[i]->key);
        p->pops[i].name = strdup(n->items[i]->key);
        p->n_pops = i + 1;
        if (!p->pops[i].name)
            return cdm_errf(err, CARDEM_ENOMEM, "out of memory");
        if ((rc = parse_selector(p, n->items[i], what, 1, &p->pops[i].sel, err)))
            return rc;
    }
    for (size_t i = 0; i < p->n_pops; i++)
        for (size_t k = 0; k < p->pops[i].sel.n_all_except; k++) {
            const char *name = p->pops[i].sel.all_except[k];
            size_t j = 0;
            while (j < p->n_pops && strcmp(p->pops[j].name, name) != 0)
                j++;
            if (j == p->n_pops || j == i)
                return cdm_err_at(err, CARDEM_EINVAL, p->pops[i].sel.mark,
                                  "populations.%s.all_except names '%s', which is not another population",
                                  p->pops[i].name, name);
            if (p->pops[j].sel.n_all_except)
                return cdm_err_at(err, CARDEM_EINVAL, p->pops[i].sel.mark,
                                  "populations.%s.all_except names '%s', which is itself all_except; chains are not "
                                  "allowed",
                                  p->pops[i].name, name);
        }
    return 0;
}

static int find_population(const cdm_pipeline *p, const char *name, cdm_mark mark, const char *what, cdm_err *err)
{
    const char *names[64];
    size_t k = 0;
    for (size_t i = 0; i < p->n_pops; i++) {
        if (strcmp(p->pops[i].name, name) == 0)
            return 0;
        if (k < 64)
            names[k++] = p->pops[i].name;
    }
    const char *near = cdm_nearest(name, names, k);
    if (near)
        return cdm_err_at(err, CARDEM_EINVAL, mark, "%s: unknown population '%s'; did you mean '%s'?", what, name,
                          near);
    return cdm_err_at(err, CARDEM_EINVAL, mark, "%s: unknown population '%s'; declare it under 'populations:'", what,
                      name);
}

/* Keys of an instance mapping that belong to the core; every other key is
 * a module parameter, checked against the module's table in sim.c. */
static const char *const instance_core_keys[] = {"module", "params", "population", "every", "initial_state"};

int cdm_instance_key_is_core(const char *key)
{
    for (size_t i = 0; i < COUNT(instance_core_keys); i++)
        if (strcmp(instance_core_keys[i], key) == 0)
            return 1;
    return 0;
}

static int parse_instance(cdm_pipeline *p, const cdm_ynode *n, cardem_stage stage, size_t index, cdm_err *err)
{
    char what[160];
    snprintf(what, sizeof what, "stages.%s%s", cdm_stage_name(stage), "");
    int rc = cdm_ynode_expect(n, CDM_YMAP, what, err);
    if (rc)
        return rc;
    cdm_instance_spec *s = &p->inst[p->n_inst++];
    s->stage = stage;
    s->index = index;
    s->mark = n->mark;
    s->node = n;
    s->every = 1;
    if ((rc = get_string(n, "module", 1, &s->module, &s->module_mark, what, err)) ||
        (rc = get_string(n, "population", 0, &s->population, &s->population_mark, what, err)) ||
        (rc = get_long(n, "every", 0, 1, 1000000, &s->every, what, err)))
        return rc;
    if (s->population && (rc = find_population(p, s->population, s->population_mark, what, err)))
        return rc;
    char *state = NULL;
    if ((rc = get_string(n, "initial_state", 0, &state, &s->initial_state_mark, what, err)))
        return rc;
    if (state) {
        s->initial_state = cdm_resolve_data_file(state, p->dir, "states");
        if (!s->initial_state)
            rc = cdm_err_at(err, CARDEM_ENOTFOUND, s->initial_state_mark,
                            "initial state file '%s' not found (looked beside %s, in its states/ and in the working "
                            "directory); make it with a pipeline whose output has final_state (paced cells: bash "
                            "scripts/make-initial-states.sh)",
                            state, p->path);
        free(state);
        if (rc)
            return rc;
    }
    const cdm_ynode *pf = cdm_ymap_get(n, "params");
    if (pf) {
        char **names;
        char w[200];
        snprintf(w, sizeof w, "%s.params", what);
        if ((rc = get_string_list(pf, w, &names, &s->param_file_marks, &s->n_param_files, err)))
            return rc;
        s->param_files = calloc(s->n_param_files + 1, sizeof *s->param_files);
        if (!s->param_files)
            rc = cdm_errf(err, CARDEM_ENOMEM, "out of memory");
        for (size_t i = 0; i < s->n_param_files && !rc; i++) {
            s->param_files[i] = cdm_resolve_data_file(names[i], p->dir, "params");
            if (!s->param_files[i])
                rc = cdm_err_at(err, CARDEM_ENOTFOUND, s->param_file_marks[i],
                                "parameter file '%s' not found (looked in %s, %s/params and the installed "
                                "pipelines/params)",
                                names[i], p->dir, p->dir);
        }
        cdm_strv_free(names);
    }
    return rc;
}

static int parse_stages(cdm_pipeline *p, const cdm_ynode *n, cdm_err *err)
{
    static const char *const keys[] = {"coupling", "ionic", "sac", "myofilament", "mechanics", "analysis"};
    int rc = cdm_ymap_check_keys(n, keys, COUNT(keys), "stages", err);
    if (rc)
        return rc;
    size_t total = 0;
    for (size_t i = 0; i < n->n; i++)
        total += n->items[i]->kind == CDM_YSEQ ? n->items[i]->n : 1;
    p->inst = calloc(total + 1, sizeof *p->inst);
    if (!p->inst)
        return cdm_errf(err, CARDEM_ENOMEM, "out of memory");
    /* Stage order, not file order: the cycle is fixed. */
    for (int st = 0; st < CARDEM_STAGE_COUNT_; st++) {
        const cdm_ynode *v = cdm_ymap_get(n, cdm_stage_name((cardem_stage)st));
        if (!v)
            continue;
        if (v->kind == CDM_YSEQ) {
            if (v->n == 0)
                return cdm_err_at(err, CARDEM_EINVAL, v->mark, "stages.%s is an empty list; remove it",
                                  cdm_stage_name((cardem_stage)st));
            for (size_t i = 0; i < v->n && !rc; i++)
                rc = parse_instance(p, v->items[i], (cardem_stage)st, i, err);
        } else {
            rc = parse_instance(p, v, (cardem_stage)st, 0, err);
        }
        if (rc)
            return rc;
    }
    return 0;
}

/* The start of a list section (stimuli, probes): a list, with room for
 * one spec per item. */
static int begin_list(const cdm_ynode *n, const char *section, void **specs, size_t spec_size, cdm_err *err)
{
    int rc = cdm_ynode_expect(n, CDM_YSEQ, section, err);
    if (rc)
        return rc;
    if (!(*specs = calloc(n->n + 1, spec_size)))
        return cdm_errf(err, CARDEM_ENOMEM, "out of memory");
    return 0;
}

/* One item of a list section: named "section[i]" in messages, keys checked. */
static int list_item(const cdm_ynode *m, const char *section, size_t i, const char *const *keys, size_t n_keys,
                     char *what, size_t what_len, cdm_err *err)
{
    snprintf(what, what_len, "%s[%zu]", section, i);
    return cdm_ymap_check_keys(m, keys, n_keys, what, err);
}

/* Refuse a name already given to an earlier item of the list (hashed: a
 * list of n names is checked in O(n)). */
static int unique_name(cdm_strset *names, const char *name, size_t i, cdm_mark mark, const char *what,
                       const char *kind, cdm_err *err)
{
    int rc = cdm_strset_add(names, name, i, NULL);
    if (rc < 0)
        return cdm_errf(err, CARDEM_ENOMEM, "out of memory");
    if (rc == 1)
        return cdm_err_at(err, CARDEM_EINVAL, mark, "%s: %s '%s' already exists", what, kind, name);
    return 0;
}

static int parse_stimuli_items(cdm_pipeline *p, const cdm_ynode *n, cdm_strset *names, cdm_err *err)
{
    static const char *const keys[] = {"name", "t_ms", "start_ms", "period_ms", "count", "duration_ms",
                                       "amplitude_nA", "population", "region"};
    int rc = begin_list(n, "stimuli", (void **)&p->stim, sizeof *p->stim, err);
    if (rc)
        return rc;
    for (size_t i = 0; i < n->n; i++) {
        const cdm_ynode *m = n->items[i];
        char what[160];
        if ((rc = list_item(m, "stimuli", i, keys, COUNT(keys), what, sizeof what, err)))
            return rc;
        cdm_stimulus_spec *s = &p->stim[p->n_stim++];
        s->mark = m->mark;
        if ((rc = get_string(m, "name", 1, &s->name, NULL, what, err)))
            return rc;
        if ((rc = unique_name(names, s->name, p->n_stim - 1, m->mark, what, "a stimulus named", err)))
            return rc;
        int single = cdm_ymap_get(m, "t_ms") != NULL;
        int periodic = cdm_ymap_get(m, "period_ms") || cdm_ymap_get(m, "start_ms") || cdm_ymap_get(m, "count");
        if (single == periodic)
            return cdm_err_at(err, CARDEM_EINVAL, m->mark,
                              "%s '%s': give either t_ms (one pulse) or start_ms, period_ms and count (pacing)", what,
                              s->name);
        if (single) {
            s->count = 1;
            rc = get_double(m, "t_ms", "ms", 1, 0, 1e9, &s->start_ms, what, err);
        } else {
            if (!rc)
                rc = get_double(m, "start_ms", "ms", 1, 0, 1e9, &s->start_ms, what, err);
            if (!rc)
                rc = get_double(m, "period_ms", "ms", 1, 1e-3, 1e9, &s->period_ms, what, err);
            if (!rc)
                rc = get_long(m, "count", 1, 1, 100000000L, &s->count, what, err);
        }
        if (!rc)
            rc = get_double(m, "duration_ms", "ms", 1, 1e-6, 1e6, &s->duration_ms, what, err);
        if (!rc)
            rc = get_double(m, "amplitude_nA", "nA", 1, -1e3, 1e3, &s->amplitude_nA, what, err);
        if (!rc && s->period_ms > 0 && s->duration_ms >= s->period_ms)
            rc = cdm_err_at(err, CARDEM_EINVAL, m->mark, "%s '%s': duration_ms %g must be shorter than period_ms %g",
                            what, s->name, s->duration_ms, s->period_ms);
        if (!rc)
            rc = get_string(m, "population", 0, &s->population, NULL, what, err);
        if (!rc && s->population)
            rc = find_population(p, s->population, cdm_ymap_get(m, "population")->mark, what, err);
        const cdm_ynode *r = cdm_ymap_get(m, "region");
        if (!rc && r) { /* with a population too: the region's cells of that population */
            char w[200];
            snprintf(w, sizeof w, "%s.region", what);
            rc = parse_selector(p, r, w, 0, &s->region, err);
            s->has_region = 1;
        }
        if (rc)
            return rc;
    }
    return 0;
}

int cdm_stimulus_pulse(const cdm_stimulus_spec *s, long k, double *start_ms, double *duration_ms)
{
    if (k < 0 || k >= s->count)
        return 0;
    *start_ms = s->start_ms + (double)k * s->period_ms;
    *duration_ms = s->duration_ms;
    return 1;
}

/* Tolerance of the stimulus schedule: it keeps a pulse of n dt exactly n
 * steps long. */
static double stimulus_eps_ms(double dt_ms)
{
    return 1e-6 * dt_ms;
}

int cdm_stimulus_on(const cdm_stimulus_spec *s, double t_ms, double dt_ms)
{
    /* Pulse k covers [start_k, start_k + duration) (cdm_stimulus_pulse). */
    double eps = stimulus_eps_ms(dt_ms);
    double rel = t_ms - s->start_ms + eps;
    if (rel < 0)
        return 0;
    long k = s->period_ms > 0 ? (long)floor(rel / s->period_ms) : 0;
    double start_ms, duration_ms;
    if (!cdm_stimulus_pulse(s, k, &start_ms, &duration_ms))
        return 0;
    return t_ms - start_ms + eps < duration_ms;
}

long cdm_stimulus_pulses_before(const cdm_stimulus_spec *s, double end_ms, double dt_ms)
{
    double start_ms, duration_ms;
    long n = 0;
    while (cdm_stimulus_pulse(s, n, &start_ms, &duration_ms) && start_ms < end_ms - stimulus_eps_ms(dt_ms))
        n++;
    return n;
}

static int parse_probes_items(cdm_pipeline *p, const cdm_ynode *n, cdm_strset *names, cdm_err *err)
{
    static const char *const keys[] = {"label", "cell", "fields", "states", "every_ms"};
    int rc = begin_list(n, "probes", (void **)&p->probes, sizeof *p->probes, err);
    if (rc)
        return rc;
    for (size_t i = 0; i < n->n; i++) {
        const cdm_ynode *m = n->items[i];
        char what[160];
        if ((rc = list_item(m, "probes", i, keys, COUNT(keys), what, sizeof what, err)))
            return rc;
        cdm_probe_spec *s = &p->probes[p->n_probes++];
        s->mark = m->mark;
        long cell = 0;
        if ((rc = get_string(m, "label", 1, &s->label, NULL, what, err)) ||
            (rc = get_long(m, "cell", 1, 0, (long)p->tissue.n_cells - 1, &cell, what, err)) ||
            (rc = get_double(m, "every_ms", "ms", 0, 0, 1e9, &s->every_ms, what, err)))
            return rc;
        s->cell = (size_t)cell;
        if (strchr(s->label, '/'))
            return cdm_err_at(err, CARDEM_EINVAL, m->mark, "%s: label '%s' may not contain '/'", what, s->label);
        if ((rc = unique_name(names, s->label, p->n_probes - 1, m->mark, what, "a probe labelled", err)))
            return rc;
        const cdm_ynode *f = cdm_ymap_get(m, "fields");
        char w[200];
        snprintf(w, sizeof w, "%s.fields", what);
        if (f && (rc = get_string_list(f, w, &s->fields, &s->field_marks, &s->n_fields, err)))
            return rc;
        f = cdm_ymap_get(m, "states");
        snprintf(w, sizeof w, "%s.states", what);
        if (f && (rc = get_string_list(f, w, &s->states, &s->state_marks, &s->n_states, err)))
            return rc;
        if (s->n_fields + s->n_states == 0)
            return cdm_err_at(err, CARDEM_EINVAL, m->mark, "%s: record at least one of fields: or states:", what);
        if ((rc = check_whole_steps(m, "every_ms", s->every_ms, p->dt_ms, what, err)))
            return rc;
    }
    return 0;
}


static int parse_stimuli(cdm_pipeline *p, const cdm_ynode *n, cdm_err *err)
{
    cdm_strset names = {0};
    int rc = parse_stimuli_items(p, n, &names, err);
    cdm_strset_free(&names);
    return rc;
}

static int parse_probes(cdm_pipeline *p, const cdm_ynode *n, cdm_err *err)
{
    cdm_strset names = {0};
    int rc = parse_probes_items(p, n, &names, err);
    cdm_strset_free(&names);
    return rc;
}

static int parse_output(cdm_pipeline *p, const cdm_ynode *n, cdm_err *err)
{
    static const char *const keys[] = {"file", "flush_every_ms", "snapshot_every_ms", "snapshot_fields",
                                       "snapshot_precision", "final_state"};
    int rc = cdm_ymap_check_keys(n, keys, COUNT(keys), "output", err);
    cdm_output_spec *o = &p->output;
    o->flush_every_ms = 100;
    if (rc || (rc = get_string(n, "file", 1, &o->file, NULL, "output", err)) ||
        (rc = get_string(n, "final_state", 0, &o->final_state, NULL, "output", err)) ||
        (rc = get_double(n, "flush_every_ms", "ms", 0, 1e-6, 1e9, &o->flush_every_ms, "output", err)) ||
        (rc = get_double(n, "snapshot_every_ms", "ms", 0, 0, 1e9, &o->snapshot_every_ms, "output", err)))
        return rc;
    const cdm_ynode *f = cdm_ymap_get(n, "snapshot_fields");
    if (f && (rc = get_string_list(f, "output.snapshot_fields", &o->snapshot_fields, &o->snapshot_marks,
                                   &o->n_snapshot_fields, err)))
        return rc;
    if ((o->snapshot_every_ms > 0) != (o->n_snapshot_fields > 0))
        return cdm_err_at(err, CARDEM_EINVAL, n->mark,
                          "output: snapshot_every_ms and snapshot_fields go together; give both or neither");
    char *prec = NULL;
    cdm_mark pm;
    if ((rc = get_string(n, "snapshot_precision", 0, &prec, &pm, "output", err)))
        return rc;
    if (prec) {
        o->snapshot_single = strcmp(prec, "single") == 0;
        if (!o->snapshot_single && strcmp(prec, "double") != 0)
            rc = cdm_err_at(err, CARDEM_EINVAL, pm, "output.snapshot_precision is '%s'; write double or single", prec);
        free(prec);
        if (rc)
            return rc;
    }
    return check_whole_steps(n, "snapshot_every_ms", o->snapshot_every_ms, p->dt_ms, "output", err);
}

int cdm_pipeline_load(cdm_pipeline *p, const char *path, const char *const *sets, size_t n_sets, cdm_err *err)
{
    memset(p, 0, sizeof *p);
    p->path = strdup(path);
    char *tmp = strdup(path);
    p->dir = tmp ? strdup(dirname(tmp)) : NULL;
    free(tmp);
    if (!p->path || !p->dir)
        return cdm_errf(err, CARDEM_ENOMEM, "out of memory");
    size_t text_len = 0;
    p->text = cdm_read_text_file(path, &text_len, err);
    if (!p->text)
        return err->status;
    p->root = cdm_yaml_load_buffer(p->text, text_len, cdm_intern(path), err);
    if (!p->root)
        return err->status;
    int rc = cdm_ynode_expect(p->root, CDM_YMAP, "a pipeline file", err);
    p->overrides = calloc(n_sets + 1, sizeof *p->overrides);
    if (!p->overrides && !rc)
        return cdm_errf(err, CARDEM_ENOMEM, "out of memory");
    for (size_t i = 0; i < n_sets && !rc; i++) {
        rc = cdm_yaml_set(p->root, sets[i], err);
        p->overrides[i] = strdup(sets[i]);
        p->n_overrides = i + 1;
    }
    if (rc)
        return rc;
    static const char *const keys[] = {"description", "tissue", "time", "populations", "stages",
                                       "stimuli", "probes", "output"};
    const cdm_ynode *r = p->root;
    if ((rc = cdm_ymap_check_keys(r, keys, COUNT(keys), "the pipeline", err)))
        return rc;
    const cdm_ynode *v;
    if ((rc = get_string(r, "description", 0, &p->description, NULL, "pipeline", err)))
        return rc;
    if (!(v = cdm_ymap_get(r, "tissue")))
        return cdm_err_at(err, CARDEM_EINVAL, r->mark, "the pipeline has no 'tissue:' section; add e.g. 'tissue: "
                                                        "{layout: cells, count: 1}'");
    if ((rc = parse_tissue(p, v, err)))
        return rc;
    if (!(v = cdm_ymap_get(r, "time")))
        return cdm_err_at(err, CARDEM_EINVAL, r->mark,
                          "the pipeline has no 'time:' section; add e.g. 'time: {duration_ms: 1000, dt_ms: 0.02}'");
    if ((rc = parse_time(p, v, err)))
        return rc;
    if ((v = cdm_ymap_get(r, "populations")) && (rc = parse_populations(p, v, err)))
        return rc;
    if (!(v = cdm_ymap_get(r, "stages")))
        return cdm_err_at(err, CARDEM_EINVAL, r->mark, "the pipeline has no 'stages:' section; nothing would run");
    if ((rc = parse_stages(p, v, err)))
        return rc;
    if ((v = cdm_ymap_get(r, "stimuli")) && (rc = parse_stimuli(p, v, err)))
        return rc;
    if ((v = cdm_ymap_get(r, "probes")) && (rc = parse_probes(p, v, err)))
        return rc;
    if ((v = cdm_ymap_get(r, "output")) && (rc = parse_output(p, v, err)))
        return rc;
    return 0;
}

static void instance_free(cdm_instance_spec *s)
{
    free(s->module);
    free(s->population);
    free(s->initial_state);
    cdm_strv_free(s->param_files);
    free(s->param_file_marks);
}

void cdm_pipeline_free(cdm_pipeline *p)
{
    free(p->path);
    free(p->dir);
    free(p->text);
    cdm_ynode_free(p->root);
    free(p->description);
    for (size_t i = 0; i < p->n_pops; i++) {
        free(p->pops[i].name);
        selector_free(&p->pops[i].sel);
    }
    free(p->pops);
    free(p->tissue.edges);
    for (size_t i = 0; i < p->n_inst; i++)
        instance_free(&p->inst[i]);
    free(p->inst);
    for (size_t i = 0; i < p->n_stim; i++) {
        free(p->stim[i].name);
        free(p->stim[i].population);
        selector_free(&p->stim[i].region);
    }
    free(p->stim);
    for (size_t i = 0; i < p->n_probes; i++) {
        free(p->probes[i].label);
        cdm_strv_free(p->probes[i].fields);
        cdm_strv_free(p->probes[i].states);
        free(p->probes[i].field_marks);
        free(p->probes[i].state_marks);
    }
    free(p->probes);
    free(p->output.file);
    free(p->output.final_state);
    cdm_strv_free(p->output.snapshot_fields);
    free(p->output.snapshot_marks);
    cdm_strv_free(p->overrides);
    memset(p, 0, sizeof *p);
}
