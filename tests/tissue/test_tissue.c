/* test_tissue — the layout, the bonding rule and the neighbour graph of
 * core/tissue.c against a brute-force count over all particle pairs, the
 * geometry of the clumps, and reproducibility from the seed. */
#include <check.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "tissue.h"

static cdm_tissue_spec spec(cdm_layout layout, size_t nx, size_t ny, uint64_t seed)
{
    cdm_tissue_spec s = {.layout = layout,
                         .cells_x = nx,
                         .cells_y = ny,
                         .n_cells = nx * ny,
                         .cell_length_um = 100.0,
                         .cell_width_um = 16.0,
                         .seed = seed,
                         .particles_per_cell = 9,
                         .bond_gap_r = 0.25};
    return s;
}

static cdm_tissue *build(const cdm_tissue_spec *s)
{
    cdm_tissue *t = NULL;
    cdm_err err = {0};
    ck_assert_msg(cdm_tissue_build(s, &t, &err) == 0, "%s", err.msg);
    return t;
}

/* Every pair of particles of different cells, the rule written out
 * directly: surface gap d - 2r <= g r. Returns the bond count and fills
 * adj[a * N + b] for cell pairs. */
static size_t brute_force(const cardem_tissue *v, unsigned char *adj)
{
    size_t N = v->n_cells, np = v->particles_per_cell, nb = 0;
    double r = v->particle_radius_um;
    for (size_t a = 0; a < N; a++)
        for (size_t b = a + 1; b < N; b++)
            for (unsigned p = 0; p < np; p++)
                for (unsigned q = 0; q < np; q++) {
                    double xa, ya, xb, yb;
                    cdm_tissue_particle(v, a, p, &xa, &ya);
                    cdm_tissue_particle(v, b, q, &xb, &yb);
                    double gap = hypot(xb - xa, yb - ya) - 2 * r;
                    if (gap <= v->bond_gap_factor * r + 1e-9) {
                        nb++;
                        adj[a * N + b] = adj[b * N + a] = 1;
                    }
                }
    return nb;
}

static void check_against_brute_force(const cdm_tissue_spec *s)
{
    cdm_tissue *t = build(s);
    const cardem_tissue *v = cdm_tissue_view(t);
    const cardem_graph *g = cdm_tissue_graph(t);
    size_t N = v->n_cells;
    unsigned char *adj = calloc(N * N, 1);
    size_t nb = brute_force(v, adj);
    ck_assert_uint_eq(v->n_bonds, nb);
    size_t maxd = 0;
    for (size_t c = 0; c < N; c++) {
        size_t deg = 0;
        for (size_t j = 0; j < N; j++)
            deg += adj[c * N + j];
        ck_assert_uint_eq(g->offsets[c + 1] - g->offsets[c], deg);
        for (uint32_t e = g->offsets[c]; e < g->offsets[c + 1]; e++) {
            ck_assert_msg(adj[c * N + g->neighbours[e]], "cell %zu lists %u, not a neighbour", c, g->neighbours[e]);
            if (e > g->offsets[c])
                ck_assert_uint_lt(g->neighbours[e - 1], g->neighbours[e]);
        }
        maxd = deg > maxd ? deg : maxd;
    }
    ck_assert_uint_eq(g->max_degree, maxd);
    /* bonds: first cell < second, particles in range, each a real bond */
    for (size_t b = 0; b < v->n_bonds; b++) {
        uint32_t ca = v->bond_cell[2 * b], cb = v->bond_cell[2 * b + 1];
        ck_assert_uint_lt(ca, cb);
        ck_assert_uint_lt(v->bond_particle[2 * b], v->particles_per_cell);
        ck_assert(adj[ca * N + cb]);
    }
    free(adj);
    cdm_tissue_free(t);
}

START_TEST(fibres_match_brute_force)
{
    for (uint64_t seed = 1; seed <= 4; seed++) {
        cdm_tissue_spec s = spec(CDM_LAYOUT_FIBRES, 9, 6, seed);
        check_against_brute_force(&s);
    }
}
END_TEST

/* Dense clumps and a wide gap: a particle has hundreds of bonding
 * candidates (here up to ~500), every one of which must be kept. */
START_TEST(dense_clumps_match_brute_force)
{
    cdm_tissue_spec s = spec(CDM_LAYOUT_FIBRES, 3, 2, 8);
    s.particles_per_cell = 200;
    s.bond_gap_r = 2.0;
    check_against_brute_force(&s);
    /* the case is the one it claims: some particle has > 256 bonds */
    cdm_tissue *t = build(&s);
    const cardem_tissue *v = cdm_tissue_view(t);
    size_t run = 0, longest = 0;
    for (size_t b = 0; b < v->n_bonds; b++) {
        int same = b && v->bond_cell[2 * b] == v->bond_cell[2 * b - 2] &&
                   v->bond_particle[2 * b] == v->bond_particle[2 * b - 2];
        run = same ? run + 1 : 1;
        longest = run > longest ? run : longest;
    }
    ck_assert_msg(longest > 256, "densest particle has %zu bonds", longest);
    cdm_tissue_free(t);
}
END_TEST

START_TEST(grid_matches_brute_force_and_has_four_neighbours)
{
    cdm_tissue_spec s = spec(CDM_LAYOUT_GRID, 7, 5, 1);
    check_against_brute_force(&s);
    cdm_tissue *t = build(&s);
    const cardem_graph *g = cdm_tissue_graph(t);
    /* interior cell (3, 2): left, right, above, below */
    size_t c = 2 * 7 + 3;
    ck_assert_uint_eq(g->offsets[c + 1] - g->offsets[c], 4);
    /* one bond along the fibre (end discs touch), 9 to each side */
    ck_assert_uint_eq(cdm_tissue_view(t)->n_bonds, (size_t)(7 * 4) + 6 * 5 * 9);
    cdm_tissue_free(t);
}
END_TEST

/* Clump geometry: 9 discs of radius w/2 spanning the cell end to end. */
START_TEST(clump_geometry)
{
    cdm_tissue_spec s = spec(CDM_LAYOUT_FIBRES, 3, 2, 5);
    cdm_tissue *t = build(&s);
    const cardem_tissue *v = cdm_tissue_view(t);
    ck_assert_double_eq_tol(v->particle_radius_um, 8.0, 1e-12);
    ck_assert_double_eq_tol(v->particle_spacing_um, 10.5, 1e-12);
    double x0, y0, x8, y8;
    cdm_tissue_particle(v, 4, 0, &x0, &y0);
    cdm_tissue_particle(v, 4, 8, &x8, &y8);
    ck_assert_double_eq_tol((y8 + 8.0) - (y0 - 8.0), 100.0, 1e-9);
    ck_assert_double_eq_tol(0.5 * (y0 + y8), v->y_um[4], 1e-9);
    /* fibres: cells of one fibre stacked from its offset in [0, L) */
    for (size_t c = 0; c < v->n_cells; c++) {
        size_t ix = c % 3, iy = c / 3;
        ck_assert_double_eq_tol(v->x_um[c], (ix + 0.5) * 16.0, 1e-12);
        ck_assert_double_eq_tol(v->y_um[c], v->fibre_offset_um[ix] + (iy + 0.5) * 100.0, 1e-9);
        ck_assert(v->fibre_offset_um[ix] >= 0 && v->fibre_offset_um[ix] < 100.0);
    }
    cdm_tissue_free(t);
}
END_TEST

/* Adjacent fibres: a cell neighbours the cells of the next fibre whose
 * centres lie within 92.25 um in y: end particles within
 * sqrt((2.25 r)^2 - w^2) = sqrt(324 - 256) = 8.246 um of the axis span 84 um. */
START_TEST(fibre_neighbours_follow_the_closed_form)
{
    cdm_tissue_spec s = spec(CDM_LAYOUT_FIBRES, 12, 10, 11);
    cdm_tissue *t = build(&s);
    const cardem_tissue *v = cdm_tissue_view(t);
    const cardem_graph *g = cdm_tissue_graph(t);
    double reach = 84.0 + sqrt(18.0 * 18.0 - 16.0 * 16.0);
    for (size_t a = 0; a < v->n_cells; a++)
        for (size_t b = 0; b < v->n_cells; b++) {
            if (a == b)
                continue;
            long dx = (long)(b % 12) - (long)(a % 12);
            double dy = fabs(v->y_um[b] - v->y_um[a]);
            int expect = (dx == 0 && fabs(dy - 100.0) < 1e-9) || ((dx == 1 || dx == -1) && dy <= reach);
            int found = 0;
            for (uint32_t e = g->offsets[a]; e < g->offsets[a + 1]; e++)
                found |= g->neighbours[e] == b;
            ck_assert_msg(found == expect, "cells %zu, %zu: dy %g, expected %d", a, b, dy, expect);
        }
    ck_assert_uint_le(g->max_degree, 6);
    cdm_tissue_free(t);
}
END_TEST

START_TEST(same_seed_same_tissue)
{
    cdm_tissue_spec s = spec(CDM_LAYOUT_FIBRES, 30, 8, 42);
    cdm_tissue *a = build(&s), *b = build(&s);
    s.seed = 43;
    cdm_tissue *c = build(&s);
    const cardem_tissue *va = cdm_tissue_view(a), *vb = cdm_tissue_view(b), *vc = cdm_tissue_view(c);
    ck_assert_mem_eq(va->y_um, vb->y_um, va->n_cells * sizeof(double));
    ck_assert_uint_eq(va->n_bonds, vb->n_bonds);
    ck_assert_mem_eq(va->bond_cell, vb->bond_cell, 2 * va->n_bonds * sizeof(uint32_t));
    ck_assert(memcmp(va->fibre_offset_um, vc->fibre_offset_um, 30 * sizeof(double)) != 0);
    /* offsets spread over [0, L): mean near L/2 for 30 fibres */
    double m = 0;
    for (int i = 0; i < 30; i++)
        m += va->fibre_offset_um[i] / 30;
    ck_assert(m > 25 && m < 75);
    cdm_tissue_free(a);
    cdm_tissue_free(b);
    cdm_tissue_free(c);
}
END_TEST

/* Hard cases: one cell, one fibre, the cells layout (no neighbours). */
START_TEST(single_cell_fibre_and_cells_layout)
{
    cdm_tissue_spec s = spec(CDM_LAYOUT_FIBRES, 1, 1, 1);
    cdm_tissue *t = build(&s);
    ck_assert_uint_eq(cdm_tissue_graph(t)->max_degree, 0);
    ck_assert_uint_eq(cdm_tissue_view(t)->n_bonds, 0);
    cdm_tissue_free(t);
    s = spec(CDM_LAYOUT_FIBRES, 1, 5, 1);
    t = build(&s);
    const cardem_graph *g = cdm_tissue_graph(t);
    ck_assert_uint_eq(g->offsets[1] - g->offsets[0], 1);
    ck_assert_uint_eq(g->offsets[3] - g->offsets[2], 2);
    ck_assert_uint_eq(cdm_tissue_view(t)->n_bonds, 4);
    cdm_tissue_free(t);
    s = spec(CDM_LAYOUT_CELLS, 6, 1, 1);
    t = build(&s);
    ck_assert_uint_eq(cdm_tissue_graph(t)->max_degree, 0);
    ck_assert_uint_eq(cdm_tissue_view(t)->particles_per_cell, 0);
    cdm_tissue_free(t);
}
END_TEST

/* The degree distribution of a tissue, printed for the record (the full
 * 1200 x 400 tissue's is in docs/performance.md, from cardem check). */
START_TEST(degree_histogram_sums_to_cells)
{
    cdm_tissue_spec s = spec(CDM_LAYOUT_FIBRES, 120, 40, 1);
    cdm_tissue *t = build(&s);
    const cardem_graph *g = cdm_tissue_graph(t);
    size_t *h = cdm_graph_degree_histogram(g), sum = 0, edges2 = 0;
    for (size_t k = 0; k <= g->max_degree; k++) {
        sum += h[k];
        edges2 += k * h[k];
    }
    ck_assert_uint_eq(sum, s.n_cells);
    ck_assert_uint_eq(edges2, g->offsets[s.n_cells]);
    free(h);
    cdm_tissue_free(t);
}
END_TEST

int main(void)
{
    Suite *s = suite_create("tissue");
    TCase *tc = tcase_create("tissue");
    tcase_set_timeout(tc, 60);
    tcase_add_test(tc, fibres_match_brute_force);
    tcase_add_test(tc, dense_clumps_match_brute_force);
    tcase_add_test(tc, grid_matches_brute_force_and_has_four_neighbours);
    tcase_add_test(tc, clump_geometry);
    tcase_add_test(tc, fibre_neighbours_follow_the_closed_form);
    tcase_add_test(tc, same_seed_same_tissue);
    tcase_add_test(tc, single_cell_fibre_and_cells_layout);
    tcase_add_test(tc, degree_histogram_sums_to_cells);
    suite_add_tcase(s, tc);
    SRunner *sr = srunner_create(s);
    srunner_run_all(sr, CK_NORMAL);
    int failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed ? 1 : 0;
}
