/* fuzz_checkpoint.c — checkpoint restore (cdm_checkpoint_read) under a
 * fuzzer (bench/run_fuzz.sh --target checkpoint), and replayed by
 * fuzz_replay.c in ctest.
 *
 * Structure-aware: a valid checkpoint of a small tissue (gap junctions,
 * CRN cells, the activation analysis) is written once; each input is read
 * as a list of edits of a copy of it, made through HDF5 (delete an object
 * or attribute, resize or retype a dataset, fill it with NaN, infinities or
 * huge values, replace an attribute by another number, string or type),
 * and the copy is restored into a freshly built simulation. The fuzzer so
 * exercises cardem's reader, not libhdf5's own file-format parser (a file
 * that is not HDF5, or a cut or zeroed one, is tested in cli_run_faults).
 * Beyond "no crash, no leak, no hang" it checks the core's contract: a
 * refusal carries its status and a message, a success none. */
#include <hdf5.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "module_loader.h"
#include "pipeline.h"
#include "sim.h"
#include "sim_impl.h"

static const char scene[] = "tissue: {layout: fibres, cells_x: 4, cells_y: 6, seed: 3}\n"
                            "time: {duration_ms: 10, dt_ms: 0.02}\n"
                            "stages:\n"
                            "  coupling: {module: gap_junction, D_nS: 600}\n"
                            "  ionic: {module: courtemanche1998}\n"
                            "  mechanics: {module: static_grid}\n"
                            "  analysis: {module: activation}\n";

#define MAX_TARGETS 512

typedef struct {
    char path[256];  /* object */
    char attr[64];   /* attribute name, "" for the object itself */
    int dataset;     /* the object is a dataset */
} target;

static target targets[MAX_TARGETS];
static size_t n_targets;
static char dir[200], base[260], work[260], pipe_path[260];
static cdm_modpath mp;

static void die(const char *what, const char *msg)
{
    fprintf(stderr, "fuzz_checkpoint: %s: %s\n", what, msg);
    abort();
}

static herr_t add_attr(hid_t obj, const char *name, const H5A_info_t *info, void *path)
{
    (void)obj;
    (void)info;
    if (n_targets < MAX_TARGETS) {
        snprintf(targets[n_targets].path, sizeof targets[n_targets].path, "%s", (const char *)path);
        snprintf(targets[n_targets].attr, sizeof targets[n_targets].attr, "%s", name);
        n_targets++;
    }
    return 0;
}

static herr_t add_object(hid_t root, const char *name, const H5O_info_t *info, void *arg)
{
    (void)arg;
    char path[256];
    snprintf(path, sizeof path, "/%s", strcmp(name, ".") ? name : "");
    if (strcmp(name, ".") && n_targets < MAX_TARGETS) {
        snprintf(targets[n_targets].path, sizeof targets[n_targets].path, "%s", path);
        targets[n_targets].attr[0] = '\0';
        targets[n_targets].dataset = info->type == H5O_TYPE_DATASET;
        n_targets++;
    }
    hid_t o = H5Oopen(root, name, H5P_DEFAULT);
    H5Aiterate2(o, H5_INDEX_NAME, H5_ITER_NATIVE, NULL, add_attr, path);
    H5Oclose(o);
    return 0;
}

static void setup(void)
{
    cdm_err err = {0};
    snprintf(dir, sizeof dir, "%s/cardem-fuzz-ckpt-%d", getenv("TMPDIR") ? getenv("TMPDIR") : "/tmp", (int)getpid());
    snprintf(pipe_path, sizeof pipe_path, "%s.yaml", dir);
    snprintf(base, sizeof base, "%s.base.h5", dir);
    snprintf(work, sizeof work, "%s.work.h5", dir);
    FILE *f = fopen(pipe_path, "w");
    if (!f || fputs(scene, f) < 0 || fclose(f) != 0)
        die(pipe_path, "cannot write");
    cdm_run_options opt = {0};
    opt.threads = 1;
    opt.quiet = 1;
    cdm_sim *sim = NULL;
    cdm_pipeline p;
    if (cdm_modpath_init(&mp, NULL, 0, &err) || cdm_pipeline_load(&p, pipe_path, NULL, 0, &err) ||
        cdm_sim_build(&sim, &p, &mp, &opt, &err) || cdm_checkpoint_write(sim, base, &err))
        die("setup", err.msg);
    cdm_sim_free(sim);
    cdm_pipeline_free(&p);
    H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
    hid_t file = H5Fopen(base, H5F_ACC_RDONLY, H5P_DEFAULT);
    H5Aiterate2(file, H5_INDEX_NAME, H5_ITER_NATIVE, NULL, add_attr, "/");
    H5Ovisit2(file, H5_INDEX_NAME, H5_ITER_NATIVE, add_object, NULL, H5O_INFO_BASIC);
    H5Fclose(file);
    if (n_targets == 0)
        die(base, "no objects");
}

static void copy_file(const char *from, const char *to)
{
    FILE *a = fopen(from, "rb"), *b = fopen(to, "wb");
    char buf[65536];
    size_t n;
    if (!a || !b)
        die(to, "cannot copy the checkpoint");
    while ((n = fread(buf, 1, sizeof buf, a)) > 0)
        if (fwrite(buf, 1, n, b) != n)
            die(to, "cannot copy the checkpoint");
    fclose(a);
    if (fclose(b) != 0)
        die(to, "cannot copy the checkpoint");
}

/* The values an edit writes: chosen by a byte, or the next 8 bytes. */
static double value_of(const uint8_t *d, size_t n, size_t *at)
{
    static const double special[] = {NAN, INFINITY, -INFINITY, 1e308, -1.0, 0.0, 1e-320, 3.5, 1e9, -1e9};
    uint8_t k = *at < n ? d[(*at)++] : 0;
    if (k < 200)
        return special[k % (sizeof special / sizeof special[0])];
    double v = 0;
    if (*at + sizeof v <= n) {
        memcpy(&v, d + *at, sizeof v);
        *at += sizeof v;
    }
    return v;
}

static void replace_dataset(hid_t file, const char *path, hid_t type, hsize_t len, double fill)
{
    H5Ldelete(file, path, H5P_DEFAULT);
    hid_t space = H5Screate_simple(1, &len, NULL);
    hid_t d = H5Dcreate2(file, path, type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    double *v = malloc((len ? len : 1) * sizeof *v);
    for (hsize_t i = 0; v && i < len; i++)
        v[i] = fill;
    if (d >= 0 && v && len)
        H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v);
    free(v);
    if (d >= 0)
        H5Dclose(d);
    H5Sclose(space);
}

static void edit(hid_t file, const target *t, uint8_t op, const uint8_t *d, size_t n, size_t *at)
{
    if (H5Lexists(file, t->path[0] ? t->path : "/", H5P_DEFAULT) <= 0 && t->path[0])
        return;
    hid_t obj = H5Oopen(file, t->path[0] ? t->path : "/", H5P_DEFAULT);
    if (obj < 0)
        return;
    if (t->attr[0]) {
        if (H5Aexists(obj, t->attr) > 0)
            H5Adelete(obj, t->attr);
        hid_t space = H5Screate(H5S_SCALAR);
        if (op % 3 == 1) { /* another number */
            double v = value_of(d, n, at);
            hid_t a = H5Acreate2(obj, t->attr, H5T_IEEE_F64LE, space, H5P_DEFAULT, H5P_DEFAULT);
            if (a >= 0) {
                H5Awrite(a, H5T_NATIVE_DOUBLE, &v);
                H5Aclose(a);
            }
        } else if (op % 3 == 2) { /* a string made of the input's bytes */
            char s[64] = "";
            size_t len = *at < n ? d[(*at)++] % sizeof s : 0;
            for (size_t i = 0; i + 1 < sizeof s && i < len && *at < n; i++)
                s[i] = (char)d[(*at)++];
            hid_t type = H5Tcopy(H5T_C_S1);
            H5Tset_size(type, H5T_VARIABLE);
            const char *p = s;
            hid_t a = H5Acreate2(obj, t->attr, type, space, H5P_DEFAULT, H5P_DEFAULT);
            if (a >= 0) {
                H5Awrite(a, type, &p);
                H5Aclose(a);
            }
            H5Tclose(type);
        } /* op % 3 == 0: deleted */
        H5Sclose(space);
    } else if (t->dataset) {
        hid_t s = H5Dget_space(obj);
        hssize_t len = H5Sget_simple_extent_npoints(s);
        H5Sclose(s);
        H5Oclose(obj);
        obj = -1;
        switch (op % 4) {
        case 0:
            H5Ldelete(file, t->path, H5P_DEFAULT);
            break;
        case 1: /* another length */
            replace_dataset(file, t->path, H5T_IEEE_F64LE, *at < n ? d[(*at)++] : 0, 0.5);
            break;
        case 2: /* values out of any range */
            replace_dataset(file, t->path, H5T_IEEE_F64LE, len < 0 ? 0 : (hsize_t)len, value_of(d, n, at));
            break;
        default: /* integers */
            replace_dataset(file, t->path, H5T_STD_I32LE, len < 0 ? 0 : (hsize_t)len, 1.0);
        }
    } else if (op % 2 == 0 && t->path[0]) {
        H5Oclose(obj);
        obj = -1;
        H5Ldelete(file, t->path, H5P_DEFAULT);
    }
    if (obj >= 0)
        H5Oclose(obj);
}

static void contract(int rc, const cdm_err *err, const char *where)
{
    if ((rc != 0) != (err->status != 0) || (rc != 0 && (err->status != rc || err->msg[0] == '\0')))
        die(where, err->msg[0] ? err->msg : "refused without a message, or a message on success");
    /* a message quotes what the file holds: it stays one printable line */
    for (const unsigned char *c = (const unsigned char *)err->msg; *c; c++)
        if (*c < 0x20 || *c >= 0x7f)
            die(where, "a message with a byte that is not printable ASCII");
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static int ready;
    if (!ready) {
        setup();
        ready = 1;
    }
    copy_file(base, work);
    hid_t file = H5Fopen(work, H5F_ACC_RDWR, H5P_DEFAULT);
    if (file < 0)
        die(work, "cannot open the copy");
    size_t at = 0;
    for (int e = 0; e < 8 && at + 2 <= size; e++) {
        const target *t = &targets[data[at] % n_targets];
        uint8_t op = data[at + 1];
        at += 2;
        edit(file, t, op, data, size, &at);
    }
    H5Fclose(file);
    cdm_err err = {0};
    cdm_run_options opt = {0};
    opt.threads = 1;
    opt.quiet = 1;
    opt.restore_file = work;
    cdm_sim *sim = NULL;
    cdm_pipeline p;
    if (cdm_pipeline_load(&p, pipe_path, NULL, 0, &err))
        die(pipe_path, err.msg);
    int rc = cdm_sim_build(&sim, &p, &mp, &opt, &err); /* the restore is part of the build */
    contract(rc, &err, "restore");
    if (getenv("CARDEM_FUZZ_VERBOSE"))
        fprintf(stderr, "fuzz_checkpoint: %s\n", rc ? err.msg : "restored");
    cdm_sim_free(sim);
    cdm_pipeline_free(&p);
    unlink(work);
    return 0;
}
