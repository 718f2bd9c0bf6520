/* selector.c — a pipeline's selectors (all, index_range, x_cells/y_cells,
 * x_um/y_um, cells, map + label, random, all_except) evaluated on the tissue
 * into sorted cell lists. Parsing stays in pipeline.c. */
#include "selector.h"
#include "tissue.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int read_map(const cdm_pipeline *p, const cdm_selector *sel, unsigned char *mask, cdm_err *err)
{
    FILE *f = fopen(sel->map_file, "r");
    if (!f)
        return cdm_err_at(err, CARDEM_ENOTFOUND, sel->mark, "cannot open map %s", sel->map_file);
    size_t i = 0;
    long v;
    int rc = 0;
    while (fscanf(f, "%ld", &v) == 1) {
        if (i < p->tissue.n_cells)
            mask[i] = v == sel->map_label;
        i++;
    }
    if (!feof(f))
        rc = cdm_err_at(err, CARDEM_EINVAL, sel->mark, "map %s: entry %zu is not an integer", sel->map_file, i + 1);
    else if (i != p->tissue.n_cells)
        rc = cdm_err_at(err, CARDEM_EINVAL, sel->mark,
                        "map %s has %zu entries but the tissue has %zu cells; make one label per cell", sel->map_file,
                        i, p->tissue.n_cells);
    fclose(f);
    return rc;
}

typedef struct {
    double u;
    size_t c;
} draw;

static int cmp_draw(const void *a, const void *b)
{
    const draw *x = a, *y = b;
    return x->u < y->u ? -1 : x->u > y->u ? 1 : (x->c > y->c) - (x->c < y->c);
}

/* random: {fraction, seed}: the round(fraction N) cells of the smallest
 * draws u(seed, c) of a counter-based stream (cdm_unit_uniform), so the
 * set depends on (seed, N) only and the density is exact. */
static int random_mask(size_t N, const cdm_selector *sel, unsigned char *mask, cdm_err *err)
{
    size_t k = (size_t)llround(sel->random_fraction * (double)N);
    draw *d = malloc(N * sizeof *d);
    if (!d)
        return cdm_errf(err, CARDEM_ENOMEM, "out of memory");
    for (size_t c = 0; c < N; c++)
        d[c] = (draw){cdm_unit_uniform(sel->random_seed, c), c};
    qsort(d, N, sizeof *d, cmp_draw);
    for (size_t i = 0; i < k; i++)
        mask[d[i].c] = 1;
    free(d);
    return 0;
}

static int fill_mask(const cdm_pipeline *p, const cdm_tissue *geo, const cdm_selector *sel, unsigned char *mask,
                     cdm_err *err)
{
    const cdm_tissue_spec *t = &p->tissue;
    size_t N = t->n_cells;
    if (sel->all) {
        memset(mask, 1, N);
    } else if (sel->has_index_range) {
        if (sel->index_range[1] > N)
            return cdm_err_at(err, CARDEM_EINVAL, sel->mark, "index_range end %zu exceeds the %zu cells of the tissue",
                              sel->index_range[1], N);
        memset(mask + sel->index_range[0], 1, sel->index_range[1] - sel->index_range[0]);
    } else if (sel->has_x || sel->has_y) {
        size_t x0 = sel->has_x ? sel->x_range[0] : 0, x1 = sel->has_x ? sel->x_range[1] : t->cells_x;
        size_t y0 = sel->has_y ? sel->y_range[0] : 0, y1 = sel->has_y ? sel->y_range[1] : t->cells_y;
        if (x1 > t->cells_x || y1 > t->cells_y)
            return cdm_err_at(err, CARDEM_EINVAL, sel->mark,
                              "region [%zu,%zu) x [%zu,%zu) reaches outside the %zu x %zu tissue", x0, x1, y0, y1,
                              t->cells_x, t->cells_y);
        for (size_t y = y0; y < y1; y++)
            memset(mask + y * t->cells_x + x0, 1, x1 - x0);
    } else if (sel->has_x_um || sel->has_y_um) {
        if (!geo)
            return cdm_err_at(err, CARDEM_EINVAL, sel->mark, "x_um/y_um cannot be used here (no tissue layout)");
        double box[4];
        cdm_tissue_bbox(geo, box);
        double x0 = sel->has_x_um ? sel->x_um[0] : box[0], x1 = sel->has_x_um ? sel->x_um[1] : box[1];
        double y0 = sel->has_y_um ? sel->y_um[0] : box[2], y1 = sel->has_y_um ? sel->y_um[1] : box[3];
        double tol = 1e-9 * fmax(box[1], box[3]);
        if (x0 < box[0] - tol || x1 > box[1] + tol || y0 < box[2] - tol || y1 > box[3] + tol)
            return cdm_err_at(err, CARDEM_EINVAL, sel->mark,
                              "region x [%g, %g) y [%g, %g) um reaches outside the tissue, x [%g, %g) y [%g, %g) um; "
                              "keep it inside",
                              x0, x1, y0, y1, box[0], box[1], box[2], box[3]);
        const cardem_tissue *v = cdm_tissue_view(geo);
        for (size_t c = 0; c < N; c++)
            if (v->x_um[c] >= x0 && v->x_um[c] < x1 && v->y_um[c] >= y0 && v->y_um[c] < y1)
                mask[c] = 1;
    } else if (sel->list) {
        for (size_t i = 0; i < sel->n_list; i++) {
            if (mask[sel->list[i]])
                return cdm_err_at(err, CARDEM_EINVAL, sel->mark, "cell %zu is listed twice", sel->list[i]);
            mask[sel->list[i]] = 1;
        }
    } else if (sel->map_file) {
        return read_map(p, sel, mask, err);
    } else if (sel->has_random) {
        return random_mask(N, sel, mask, err);
    } else if (sel->all_except) {
        memset(mask, 1, N);
        unsigned char *other = calloc(N, 1);
        if (!other)
            return cdm_errf(err, CARDEM_ENOMEM, "out of memory");
        for (size_t k = 0; k < sel->n_all_except; k++) {
            size_t j = 0;
            while (j < p->n_pops && strcmp(p->pops[j].name, sel->all_except[k]) != 0)
                j++;
            memset(other, 0, N);
            int rc = fill_mask(p, geo, &p->pops[j].sel, other, err);
            if (rc) {
                free(other);
                return rc;
            }
            for (size_t i = 0; i < N; i++)
                if (other[i])
                    mask[i] = 0;
        }
        free(other);
    }
    return 0;
}

int cdm_select_cells(const cdm_pipeline *p, const cdm_tissue *geo, const cdm_selector *sel, size_t **cells, size_t *n,
                     cdm_err *err)
{
    size_t N = p->tissue.n_cells;
    unsigned char *mask = calloc(N, 1);
    if (!mask)
        return cdm_errf(err, CARDEM_ENOMEM, "out of memory");
    int rc = fill_mask(p, geo, sel, mask, err);
    size_t count = 0;
    for (size_t i = 0; i < N; i++)
        count += mask[i];
    if (!rc && count == 0)
        rc = cdm_err_at(err, CARDEM_EINVAL, sel->mark, "this selection holds no cell");
    size_t *v = rc ? NULL : malloc(count * sizeof *v);
    if (!rc && !v)
        rc = cdm_errf(err, CARDEM_ENOMEM, "out of memory");
    if (!rc) {
        size_t k = 0;
        for (size_t i = 0; i < N; i++)
            if (mask[i])
                v[k++] = i;
        *cells = v;
        *n = count;
    }
    free(mask);
    return rc;
}

int cdm_cell_ranges(const size_t *cells, size_t n, int64_t **ranges, size_t *n_ranges)
{
    size_t rows = 0;
    for (size_t i = 0; i < n; i++)
        rows += i == 0 || cells[i] != cells[i - 1] + 1;
    int64_t *r = malloc((rows ? 2 * rows : 2) * sizeof *r);
    if (!r)
        return CARDEM_ENOMEM;
    size_t k = 0;
    for (size_t i = 0; i < n; i++) {
        if (i == 0 || cells[i] != cells[i - 1] + 1) {
            r[2 * k] = (int64_t)cells[i];
            k++;
        }
        r[2 * k - 1] = (int64_t)cells[i] + 1;
    }
    *ranges = r;
    *n_ranges = rows;
    return 0;
}
