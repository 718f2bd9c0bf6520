/* test_conformance.c — what every module in the build tree must pass
 * (after SUNDIALS' shared vector-backend suite): it loads; its declarations
 * are sane; it has a default scene in pipelines/modules/NAME.yaml that runs
 * without NaN; a checkpoint taken mid-run and restored continues bit for
 * bit like the uninterrupted run, on 1 and 2 threads alike. */
#include <check.h>
#include <ctype.h>
#include <dirent.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "module_loader.h"
#include "pipeline.h"
#include "sim_impl.h"

static char **module_names(size_t *n)
{
    cdm_modpath mp = {0};
    char *dirs[1] = {(char *)CARDEM_TEST_BUILD_MODULE_DIR};
    mp.dirs = dirs;
    mp.n = 1;
    return cdm_module_names(&mp, n);
}

static int is_identifier(const char *s)
{
    if (!s || !(isalpha((unsigned char)*s) || *s == '_'))
        return 0;
    for (; *s; s++)
        if (!(isalnum((unsigned char)*s) || *s == '_'))
            return 0;
    return 1;
}

static void open_module(const char *name, cdm_module *m)
{
    char path[4096];
    cdm_err err = {0};
    snprintf(path, sizeof path, "%s/%s.so", CARDEM_TEST_BUILD_MODULE_DIR, name);
    ck_assert_msg(cdm_module_open_path(path, m, &err) == 0, "%s: %s", name, err.msg);
}

START_TEST(declarations_are_sane)
{
    size_t n = 0;
    char **names = module_names(&n);
    ck_assert_msg(n > 0, "no module in %s", CARDEM_TEST_BUILD_MODULE_DIR);
    for (size_t i = 0; i < n; i++) {
        cdm_module m;
        open_module(names[i], &m);
        const cardem_module_desc *d = m.desc;
        ck_assert_str_eq(d->name, names[i]);
        ck_assert_msg(is_identifier(d->name), "%s: name is not an identifier", d->name);
        ck_assert_msg(strlen(d->summary) > 10 && strlen(d->reference) > 10, "%s: summary/reference too short",
                      d->name);
        ck_assert_msg(d->n_fields > 0, "%s declares no field: it cannot talk to the pipeline", d->name);
        int writes = 0;
        for (size_t k = 0; k < d->n_params; k++) {
            const cardem_param_decl *p = &d->params[k];
            ck_assert_msg(is_identifier(p->name), "%s: parameter '%s' is not an identifier", d->name, p->name);
            ck_assert_msg(*p->unit && strlen(p->doc) > 5, "%s: parameter %s lacks unit or doc", d->name, p->name);
            ck_assert_msg(p->min <= p->max, "%s: parameter %s has an empty range", d->name, p->name);
            if (p->type == CARDEM_PARAM_INT || p->type == CARDEM_PARAM_BOOL)
                ck_assert_msg(p->default_value == floor(p->default_value), "%s: %s default not whole", d->name,
                              p->name);
        }
        for (size_t k = 0; k < d->n_fields; k++) {
            const cardem_field_decl *f = &d->fields[k];
            ck_assert_msg(is_identifier(f->name), "%s: field '%s' is not an identifier", d->name, f->name);
            ck_assert_msg(*f->unit && strlen(f->doc) > 5, "%s: field %s lacks unit or doc", d->name, f->name);
            writes += f->access == CARDEM_FIELD_WRITE;
        }
        if (d->stage != CARDEM_STAGE_ANALYSIS)
            ck_assert_msg(writes > 0, "%s writes no field", d->name);
        for (size_t k = 0; k < CARDEM_COUNT(d->reserved); k++)
            ck_assert_msg(d->reserved[k] == NULL, "%s: reserved[%zu] must be NULL", d->name, k);
        cdm_module_close(&m);
    }
    cdm_strv_free(names);
}
END_TEST

static char *scene_of(const char *name)
{
    static char path[4096];
    snprintf(path, sizeof path, "%s/pipelines/modules/%s.yaml", CARDEM_TEST_SOURCE_DIR, name);
    return access(path, R_OK) == 0 ? path : NULL;
}

/* Build the module's scene with overrides; output into a temp dir. */
static cdm_sim *build(const char *scene, cdm_pipeline *p, const char *const *sets, size_t n_sets,
                      cdm_run_options *ro)
{
    cdm_err err = {0};
    cdm_modpath mp;
    ck_assert_int_eq(cdm_modpath_init(&mp, NULL, 0, &err), 0);
    int rc = cdm_pipeline_load(p, scene, sets, n_sets, &err);
    ck_assert_msg(rc == 0, "%s", err.msg);
    cdm_sim *sim = NULL;
    rc = cdm_sim_build(&sim, p, &mp, ro, &err);
    ck_assert_msg(rc == 0, "%s", err.msg);
    cdm_modpath_free(&mp);
    return sim;
}

/* Everything that defines where a run is: fields and module states. */
static double *snapshot(const cdm_sim *sim, size_t *n)
{
    size_t total = sim->n_fields * sim->n_cells;
    for (size_t k = 0; k < sim->n_inst; k++)
        for (size_t a = 0; a < sim->inst[k].n_states; a++)
            total += sim->inst[k].states[a].length;
    double *v = malloc(total * sizeof *v), *w = v;
    for (size_t f = 0; f < sim->n_fields; f++, w += sim->n_cells)
        memcpy(w, sim->fields[f].data, sim->n_cells * sizeof *w);
    for (size_t k = 0; k < sim->n_inst; k++)
        for (size_t a = 0; a < sim->inst[k].n_states; a++) {
            memcpy(w, sim->inst[k].states[a].data, sim->inst[k].states[a].length * sizeof *w);
            w += sim->inst[k].states[a].length;
        }
    *n = total;
    return v;
}

START_TEST(default_scene_runs_and_restores_bit_for_bit)
{
    size_t n = 0;
    char **names = module_names(&n);
    char dir[] = "/tmp/cardem-conformance-XXXXXX";
    ck_assert_ptr_nonnull(mkdtemp(dir));
    for (size_t i = 0; i < n; i++) {
        const char *scene = scene_of(names[i]);
        ck_assert_msg(scene, "module %s has no default scene pipelines/modules/%s.yaml", names[i], names[i]);
        char out[4200], ckpt[4200], set_out[4300];
        snprintf(out, sizeof out, "%s/%s.h5", dir, names[i]);
        snprintf(ckpt, sizeof ckpt, "%s/%s.ckpt.h5", dir, names[i]);
        snprintf(set_out, sizeof set_out, "output.file=%s", out);
        const char *sets[] = {set_out};

        /* Uncontested run of the whole scene. */
        cdm_pipeline p;
        cdm_run_options ro = {.threads = 1, .quiet = 1};
        cdm_sim *a = build(scene, &p, sets, 1, &ro);
        cdm_err err = {0};
        int rc = cdm_sim_run(a, &err);
        ck_assert_msg(rc == 0, "%s: default scene failed: %s", names[i], err.msg);
        size_t na;
        double *va = snapshot(a, &na);
        for (size_t k = 0; k < na; k++)
            ck_assert_msg(isfinite(va[k]), "%s: value %zu is not finite after the scene", names[i], k);
        cdm_sim_free(a);
        /* The same scene stopped at 60 % (a whole number of steps) with a
         * checkpoint: cardem writes it at the end of that run. */
        char set_dur[64];
        snprintf(set_dur, sizeof set_dur, "time.duration_ms=%.17g", round(0.6 * p.n_steps) * p.dt_ms);
        cdm_pipeline_free(&p);
        const char *sets_part[] = {set_out, set_dur};
        cdm_run_options rp = {.threads = 1, .quiet = 1, .checkpoint_file = ckpt};
        cdm_sim *c = build(scene, &p, sets_part, 2, &rp);
        rc = cdm_sim_run(c, &err);
        ck_assert_msg(rc == 0, "%s: the scene to 60 %% failed: %s", names[i], err.msg);
        cdm_sim_free(c);
        cdm_pipeline_free(&p);

        /* Restored runs on 1 and 2 threads end on the same bits. */
        for (int threads = 1; threads <= 2; threads++) {
            cdm_run_options rb = {.threads = threads, .quiet = 1, .restore_file = ckpt};
            cdm_sim *b = build(scene, &p, sets, 1, &rb);
            ck_assert_msg(b->step > 0 && b->step < p.n_steps, "%s: restore set step %ld", names[i], b->step);
            cdm_err e2 = {0};
            rc = cdm_sim_run(b, &e2);
            ck_assert_msg(rc == 0, "%s: restored run failed: %s", names[i], e2.msg);
            size_t nb;
            double *vb = snapshot(b, &nb);
            ck_assert_uint_eq(na, nb);
            ck_assert_msg(memcmp(va, vb, na * sizeof *va) == 0,
                          "%s: restored run (%d threads) differs from the uninterrupted one", names[i], threads);
            free(vb);
            cdm_sim_free(b);
            cdm_pipeline_free(&p);
        }
        free(va);
        remove(out);
        remove(ckpt);
    }
    rmdir(dir);
    cdm_strv_free(names);
}
END_TEST

static Suite *suite(void)
{
    Suite *s = suite_create("conformance");
    TCase *t = tcase_create("modules");
    tcase_set_timeout(t, 600);
    tcase_add_test(t, declarations_are_sane);
    tcase_add_test(t, default_scene_runs_and_restores_bit_for_bit);
    suite_add_tcase(s, t);
    return s;
}

int main(void)
{
    SRunner *r = srunner_create(suite());
    srunner_run_all(r, CK_NORMAL);
    int failed = srunner_ntests_failed(r);
    srunner_free(r);
    return failed ? EXIT_FAILURE : EXIT_SUCCESS;
}
