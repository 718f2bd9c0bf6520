/* module_loader.c — discovery along a search path, dlopen with RTLD_NOW |
 * RTLD_LOCAL (a missing symbol fails at load, not mid-run), and refusal of
 * descriptors from another ABI or with insane declarations. */
#include "module_loader.h"

#include <dirent.h>
#include <dlfcn.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#ifndef CARDEM_BUILD_MODULE_DIR
#define CARDEM_BUILD_MODULE_DIR ""
#endif
#ifndef CARDEM_INSTALL_MODULE_DIR
#define CARDEM_INSTALL_MODULE_DIR ""
#endif

static const char *const stage_names[CARDEM_STAGE_COUNT_] = {"coupling", "ionic", "sac", "myofilament", "mechanics",
                                                             "analysis"};

const char *cdm_stage_name(cardem_stage stage)
{
    return (unsigned)stage < CARDEM_STAGE_COUNT_ ? stage_names[stage] : NULL;
}

int cdm_stage_from_name(const char *name)
{
    for (int i = 0; i < CARDEM_STAGE_COUNT_; i++)
        if (strcmp(stage_names[i], name) == 0)
            return i;
    return -1;
}

static int add_dir(cdm_modpath *mp, const char *dir, size_t len)
{
    if (len == 0)
        return 0;
    char **d = realloc(mp->dirs, (mp->n + 1) * sizeof *d);
    if (!d)
        return CARDEM_ENOMEM;
    mp->dirs = d;
    if (!(mp->dirs[mp->n] = strndup(dir, len)))
        return CARDEM_ENOMEM;
    mp->n++;
    return 0;
}

static int add_list(cdm_modpath *mp, const char *list)
{
    while (list && *list) {
        const char *colon = strchr(list, ':');
        size_t len = colon ? (size_t)(colon - list) : strlen(list);
        if (add_dir(mp, list, len))
            return CARDEM_ENOMEM;
        list = colon ? colon + 1 : NULL;
    }
    return 0;
}

int cdm_modpath_init(cdm_modpath *mp, const char *const *cli, size_t n_cli, cdm_err *err)
{
    mp->dirs = NULL;
    mp->n = 0;
    int rc = 0;
    for (size_t i = 0; i < n_cli && !rc; i++)
        rc = add_list(mp, cli[i]);
    if (!rc)
        rc = add_list(mp, getenv("CARDEM_MODULE_PATH"));
    if (!rc)
        rc = add_list(mp, CARDEM_BUILD_MODULE_DIR);
    if (!rc)
        rc = add_list(mp, CARDEM_INSTALL_MODULE_DIR);
    if (rc) {
        cdm_modpath_free(mp);
        return cdm_errf(err, rc, "out of memory");
    }
    return 0;
}

void cdm_modpath_free(cdm_modpath *mp)
{
    for (size_t i = 0; i < mp->n; i++)
        free(mp->dirs[i]);
    free(mp->dirs);
    mp->dirs = NULL;
    mp->n = 0;
}

/* A descriptor is trusted only after every table entry is checked: the
 * core never wants to discover a NULL unit or a default outside its range
 * in the middle of a run. */
static int validate(const cardem_module_desc *d, const char *path, cdm_err *err)
{
    if (!d->name || !*d->name || !d->version || !d->summary || !d->reference)
        return cdm_errf(err, CARDEM_EABI, "%s: descriptor lacks name, version, summary or reference", path);
    if ((unsigned)d->stage >= CARDEM_STAGE_COUNT_)
        return cdm_errf(err, CARDEM_EABI, "%s: module '%s' declares an unknown stage %d", path, d->name, (int)d->stage);
    if (!d->ops.create || !d->ops.step || !d->ops.states || !d->ops.destroy)
        return cdm_errf(err, CARDEM_EABI, "%s: module '%s' lacks a required op (create, step, states, destroy)", path,
                        d->name);
    if ((d->n_params && !d->params) || (d->n_fields && !d->fields))
        return cdm_errf(err, CARDEM_EABI, "%s: module '%s' declares tables without entries", path, d->name);
    for (size_t i = 0; i < d->n_params; i++) {
        const cardem_param_decl *p = &d->params[i];
        if (!p->name || !p->unit || !p->doc)
            return cdm_errf(err, CARDEM_EABI, "%s: module '%s' parameter %zu lacks name, unit or doc", path, d->name, i);
        if (!(p->min <= p->default_value && p->default_value <= p->max) || isnan(p->default_value))
            return cdm_errf(err, CARDEM_EABI, "%s: module '%s' parameter '%s' default %g is outside [%g, %g]", path,
                            d->name, p->name, p->default_value, p->min, p->max);
        if ((p->type == CARDEM_PARAM_CHOICE) != (p->choices != NULL))
            return cdm_errf(err, CARDEM_EABI, "%s: module '%s' parameter '%s': choices belong to CHOICE parameters only",
                            path, d->name, p->name);
        if (p->type != CARDEM_PARAM_REAL && p->default_value != floor(p->default_value))
            return cdm_errf(err, CARDEM_EABI, "%s: module '%s' parameter '%s': default %g is not a whole number", path,
                            d->name, p->name, p->default_value);
        if (p->type == CARDEM_PARAM_CHOICE) {
            double n_choices = 1;
            for (const char *c = p->choices; *c; c++)
                n_choices += *c == '|';
            if (p->min < 0 || p->max > n_choices - 1)
                return cdm_errf(err, CARDEM_EABI, "%s: module '%s' parameter '%s': range [%g, %g] exceeds its %g choices",
                                path, d->name, p->name, p->min, p->max, n_choices);
        }
        for (size_t j = 0; j < i; j++)
            if (strcmp(d->params[j].name, p->name) == 0)
                return cdm_errf(err, CARDEM_EABI, "%s: module '%s' declares parameter '%s' twice", path, d->name,
                                p->name);
    }
    for (size_t i = 0; i < d->n_fields; i++) {
        const cardem_field_decl *f = &d->fields[i];
        if (!f->name || !f->unit || !f->doc || (unsigned)f->access > CARDEM_FIELD_READ_OPTIONAL)
            return cdm_errf(err, CARDEM_EABI, "%s: module '%s' field %zu lacks name, unit, doc or access", path,
                            d->name, i);
        for (size_t j = 0; j < i; j++)
            if (strcmp(d->fields[j].name, f->name) == 0)
                return cdm_errf(err, CARDEM_EABI, "%s: module '%s' declares field '%s' twice", path, d->name, f->name);
    }
    return 0;
}

int cdm_module_open_path(const char *path, cdm_module *out, cdm_err *err)
{
    memset(out, 0, sizeof *out);
    void *h = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!h)
        return cdm_errf(err, CARDEM_EABI, "cannot load module: %s", dlerror());
    cardem_module_entry_fn entry;
    *(void **)&entry = dlsym(h, CARDEM_MODULE_SYMBOL);
    if (!entry) {
        dlclose(h);
        return cdm_errf(err, CARDEM_EABI, "%s: no symbol %s (build the module with CARDEM_MODULE_DEFINE)", path,
                        CARDEM_MODULE_SYMBOL);
    }
    const cardem_module_desc *d = entry();
    if (!d) {
        dlclose(h);
        return cdm_errf(err, CARDEM_EABI, "%s: %s returned NULL", path, CARDEM_MODULE_SYMBOL);
    }
    if (d->abi_major != CARDEM_ABI_MAJOR || d->abi_minor > CARDEM_ABI_MINOR) {
        unsigned maj = d->abi_major, min = d->abi_minor;
        dlclose(h);
        return cdm_errf(err, CARDEM_EABI,
                        "%s: module built for cardem ABI %u.%u, this core has ABI %u.%u; rebuild the module against "
                        "this cardem's include/cardem/module.h",
                        path, maj, min, CARDEM_ABI_MAJOR, CARDEM_ABI_MINOR);
    }
    int rc = validate(d, path, err);
    if (rc) {
        dlclose(h);
        return rc;
    }
    out->handle = h;
    out->desc = d;
    out->name = strdup(d->name);
    out->path = strdup(path);
    if (!out->name || !out->path) {
        cdm_module_close(out);
        return cdm_errf(err, CARDEM_ENOMEM, "out of memory");
    }
    return 0;
}

void cdm_module_close(cdm_module *m)
{
    /* CARDEM_RESIDENT_MODULES=1 keeps modules mapped after close, so that
     * leak checkers (LeakSanitizer, valgrind) can name a module's frames
     * (GLib's G_DEBUG=resident-modules does the same for its plugins). */
    const char *resident = getenv("CARDEM_RESIDENT_MODULES");
    if (m->handle && !(resident && strcmp(resident, "1") == 0))
        dlclose(m->handle);
    free(m->name);
    free(m->path);
    memset(m, 0, sizeof *m);
}

static int is_file(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0 && S_ISREG(st.st_mode);
}

int cdm_module_open(const cdm_modpath *mp, const char *name, cdm_module *out, cdm_err *err)
{
    char path[4096];
    for (size_t i = 0; i < mp->n; i++) {
        snprintf(path, sizeof path, "%s/%s.so", mp->dirs[i], name);
        if (!is_file(path))
            continue;
        int rc = cdm_module_open_path(path, out, err);
        if (rc)
            return rc;
        if (strcmp(out->desc->name, name) != 0) {
            cdm_errf(err, CARDEM_EABI, "%s: file name says '%s' but the module calls itself '%s'; rename one", path,
                     name, out->desc->name);
            cdm_module_close(out);
            return CARDEM_EABI;
        }
        return 0;
    }
    return cdm_errf(err, CARDEM_ENOTFOUND, "module '%s' not found", name);
}

static int cmp_str(const void *a, const void *b)
{
    return strcmp(*(char *const *)a, *(char *const *)b);
}

void cdm_strv_free(char **v)
{
    for (char **p = v; p && *p; p++)
        free(*p);
    free(v);
}

/* File stems (first occurrence along the path), sorted, with their paths. */
static char **scan_files(const cdm_modpath *mp, size_t *n_out, char ***paths_out)
{
    char **names = NULL, **paths = NULL;
    size_t n = 0;
    for (size_t i = 0; i < mp->n; i++) {
        DIR *dir = opendir(mp->dirs[i]);
        if (!dir)
            continue;
        struct dirent *e;
        while ((e = readdir(dir))) {
            size_t len = strlen(e->d_name);
            if (len < 4 || strcmp(e->d_name + len - 3, ".so") != 0)
                continue;
            char *stem = strndup(e->d_name, len - 3);
            int seen = 0;
            for (size_t k = 0; k < n && !seen; k++)
                seen = strcmp(names[k], stem) == 0;
            char path[4096];
            snprintf(path, sizeof path, "%s/%s", mp->dirs[i], e->d_name);
            if (seen || !is_file(path)) {
                free(stem);
                continue;
            }
            names = realloc(names, (n + 2) * sizeof *names);
            paths = realloc(paths, (n + 2) * sizeof *paths);
            names[n] = stem;
            paths[n] = strdup(path);
            n++;
            names[n] = paths[n] = NULL;
        }
        closedir(dir);
    }
    /* sort names and paths together */
    for (size_t a = 1; a < n; a++)
        for (size_t b = a; b > 0 && strcmp(names[b - 1], names[b]) > 0; b--) {
            char *t = names[b];
            names[b] = names[b - 1];
            names[b - 1] = t;
            t = paths[b];
            paths[b] = paths[b - 1];
            paths[b - 1] = t;
        }
    *n_out = n;
    if (paths_out)
        *paths_out = paths;
    else
        cdm_strv_free(paths);
    return names;
}

char **cdm_module_names(const cdm_modpath *mp, size_t *n)
{
    char **v = scan_files(mp, n, NULL);
    if (v)
        qsort(v, *n, sizeof *v, cmp_str);
    return v;
}

int cdm_module_scan(const cdm_modpath *mp, cdm_scan_fn fn, void *arg)
{
    size_t n = 0;
    char **paths = NULL;
    char **names = scan_files(mp, &n, &paths);
    for (size_t i = 0; i < n; i++) {
        cdm_err err = {0};
        cdm_module m;
        if (cdm_module_open_path(paths[i], &m, &err) == 0) {
            fn(arg, paths[i], &m, NULL);
            cdm_module_close(&m);
        } else {
            fn(arg, paths[i], NULL, &err);
        }
    }
    cdm_strv_free(names);
    cdm_strv_free(paths);
    return 0;
}
