/* output.c — HDF5 output (libhdf5, serial). Output goes through here only,
 * so a parallel HDF5 backend can replace it without touching a module. */
#include "output.h"

#include "h5util.h"

#include <errno.h>
#include <hdf5.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>

typedef struct {
    hid_t dset;
    double *buf;
    size_t n, cap;   /* buffered samples */
    size_t chunk;    /* samples per chunk: a flush writes whole chunks only */
    hsize_t written; /* samples in the file */
} series_t;

/* A chunk of a series holds at most this many samples (512 KiB). */
#define SERIES_CHUNK_MAX 65536

typedef struct {
    hid_t dset;
    size_t n_cells;
    hsize_t rows;
} snapshot_t;

struct cdm_output {
    hid_t file;
    char *path;
    series_t *series;
    size_t n_series;
    snapshot_t *snaps;
    size_t n_snaps;
    int failed;
};

int cdm_mkdirs_for(const char *path)
{
    char *p = strdup(path);
    if (!p)
        return -1;
    for (char *s = p + 1; *s; s++) {
        if (*s != '/')
            continue;
        *s = '\0';
        if (mkdir(p, 0777) != 0 && errno != EEXIST) {
            free(p);
            return -1;
        }
        *s = '/';
    }
    free(p);
    return 0;
}

int cdm_output_open(cdm_output **out, const char *path, cdm_err *err)
{
    H5Eset_auto2(H5E_DEFAULT, NULL, NULL); /* errors are ours to report */
    if (cdm_mkdirs_for(path) != 0)
        return cdm_errf(err, CARDEM_EIO, "%s: cannot create its directory: %s", path, strerror(errno));
    cdm_output *o = calloc(1, sizeof *o);
    if (!o)
        return cdm_errf(err, CARDEM_ENOMEM, "out of memory");
    /* An existing file is replaced, as LAMMPS and openCARP replace theirs,
     * but never without a word (docs/reliability.md). */
    struct stat st;
    if (stat(path, &st) == 0 && S_ISREG(st.st_mode)) {
        char when[32] = "?";
        struct tm tm;
        if (localtime_r(&st.st_mtime, &tm))
            strftime(when, sizeof when, "%Y-%m-%d %H:%M", &tm);
        fprintf(stderr, "cardem: note: replacing %s (%.3g MB, written %s)\n", path, (double)st.st_size / 1e6, when);
    }
    o->file = H5Fcreate(path, H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    if (o->file < 0) {
        free(o);
        return cdm_errf(err, CARDEM_EIO, "%s: cannot create the HDF5 file (is the directory writable?)", path);
    }
    o->path = strdup(path);
    *out = o;
    return 0;
}

/* Open group path, creating every missing level. */
static hid_t group_at(hid_t file, const char *path)
{
    if (!path || !*path || strcmp(path, "/") == 0)
        return H5Gopen2(file, "/", H5P_DEFAULT);
    hid_t lcpl = H5Pcreate(H5P_LINK_CREATE);
    H5Pset_create_intermediate_group(lcpl, 1);
    hid_t g = H5Lexists(file, path, H5P_DEFAULT) > 0 ? H5Gopen2(file, path, H5P_DEFAULT)
                                                      : H5Gcreate2(file, path, lcpl, H5P_DEFAULT, H5P_DEFAULT);
    H5Pclose(lcpl);
    return g;
}

int cdm_output_attr_string(cdm_output *o, const char *group, const char *name, const char *value)
{
    hid_t g = group_at(o->file, group);
    if (g < 0)
        return o->failed = CARDEM_EIO;
    int rc = cdm_h5_put_string(g, name, value ? value : "");
    H5Gclose(g);
    return rc ? (o->failed = CARDEM_EIO) : 0;
}

int cdm_output_attr_double(cdm_output *o, const char *group, const char *name, double value)
{
    hid_t g = group_at(o->file, group);
    if (g < 0)
        return o->failed = CARDEM_EIO;
    int rc = cdm_h5_put_double(g, name, value);
    H5Gclose(g);
    return rc ? (o->failed = CARDEM_EIO) : 0;
}

int cdm_output_attr_int64(cdm_output *o, const char *group, const char *name, long long value)
{
    hid_t g = group_at(o->file, group);
    if (g < 0)
        return o->failed = CARDEM_EIO;
    int rc = cdm_h5_put_int64(g, name, value);
    H5Gclose(g);
    return rc ? (o->failed = CARDEM_EIO) : 0;
}

static hid_t lcpl_intermediate(void)
{
    hid_t lcpl = H5Pcreate(H5P_LINK_CREATE);
    H5Pset_create_intermediate_group(lcpl, 1);
    return lcpl;
}

/* A whole dataset of rank 1 or 2 (dims) of file type ftype from v of
 * memory type mtype, with its unit attribute ("" when unit is NULL). */
static int write_whole(cdm_output *o, const char *path, hid_t ftype, hid_t mtype, const void *v, int rank,
                       const hsize_t *dims, const char *unit)
{
    hid_t space = H5Screate_simple(rank, dims, NULL);
    hid_t lcpl = lcpl_intermediate();
    hid_t d = H5Dcreate2(o->file, path, ftype, space, lcpl, H5P_DEFAULT, H5P_DEFAULT);
    int empty = dims[0] == 0 || (rank == 2 && dims[1] == 0);
    herr_t rc = d < 0 ? -1 : (empty ? 0 : H5Dwrite(d, mtype, H5S_ALL, H5S_ALL, H5P_DEFAULT, v));
    if (d >= 0) {
        if (cdm_h5_put_string(d, "unit", unit ? unit : "") != 0)
            rc = -1;
        H5Dclose(d);
    }
    H5Pclose(lcpl);
    H5Sclose(space);
    return rc < 0 ? (o->failed = CARDEM_EIO) : 0;
}

int cdm_output_write_array(cdm_output *o, const char *path, const double *v, size_t n, const char *unit)
{
    hsize_t dims[1] = {n};
    /* An existing dataset of this length is written in place (the analysis
     * results at every flush): nothing moves in the file. */
    hid_t d = H5Lexists(o->file, path, H5P_DEFAULT) > 0 ? H5Dopen2(o->file, path, H5P_DEFAULT) : H5I_INVALID_HID;
    if (d >= 0) {
        hid_t fs = H5Dget_space(d);
        hssize_t have = H5Sget_simple_extent_npoints(fs);
        H5Sclose(fs);
        herr_t rc = have != (hssize_t)n ? -1 : (n ? H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v) : 0);
        H5Dclose(d);
        return rc < 0 ? (o->failed = CARDEM_EIO) : 0;
    }
    return write_whole(o, path, H5T_NATIVE_DOUBLE, H5T_NATIVE_DOUBLE, v, 1, dims, unit);
}

int cdm_output_write_int64_rows(cdm_output *o, const char *path, const int64_t *v, size_t rows, size_t cols,
                                const char *unit)
{
    hsize_t dims[2] = {rows, cols};
    return write_whole(o, path, H5T_STD_I64LE, H5T_NATIVE_INT64, v, 2, dims, unit);
}

int cdm_output_exists(cdm_output *o, const char *path)
{
    return H5Lexists(o->file, path, H5P_DEFAULT) > 0;
}

int cdm_output_write_text(cdm_output *o, const char *path, const char *text)
{
    hid_t type = H5Tcopy(H5T_C_S1);
    H5Tset_size(type, H5T_VARIABLE);
    H5Tset_cset(type, H5T_CSET_UTF8);
    hid_t space = H5Screate(H5S_SCALAR);
    hid_t lcpl = lcpl_intermediate();
    hid_t d = H5Dcreate2(o->file, path, type, space, lcpl, H5P_DEFAULT, H5P_DEFAULT);
    herr_t rc = d < 0 ? -1 : H5Dwrite(d, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, &text);
    if (d >= 0) {
        if (cdm_h5_put_string(d, "unit", "text") != 0)
            rc = -1;
        H5Dclose(d);
    }
    H5Pclose(lcpl);
    H5Sclose(space);
    H5Tclose(type);
    return rc < 0 ? (o->failed = CARDEM_EIO) : 0;
}

/* An extendible dataset of doubles: rank 1 (samples, `len` per chunk) or 2
 * (rows of w). */
static hid_t create_extendible(cdm_output *o, const char *path, const char *unit, int rank, hsize_t w, int single,
                               hsize_t len)
{
    hsize_t dims[2] = {0, w}, maxd[2] = {H5S_UNLIMITED, w};
    /* Series: the samples of one flush interval per chunk. Snapshots: one
     * row per chunk, capped near 1 MiB; a snapshot is written once and
     * read whole or by cells. Either way no chunk is ever written twice:
     * a rewritten compressed chunk moves in the file, and a kill between
     * the move and the next flush of the index left it unreadable. */
    hsize_t chunk[2] = {rank == 1 ? len : 1, w > 131072 ? 131072 : w};
    hid_t space = H5Screate_simple(rank, dims, maxd);
    hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
    H5Pset_chunk(dcpl, rank, chunk);
    if (rank == 2)
        H5Pset_shuffle(dcpl);
    H5Pset_deflate(dcpl, 1);
    hid_t lcpl = lcpl_intermediate();
    /* Values are always handed over as doubles; a single-precision file
     * type makes HDF5 convert them on write (half the disk). */
    hid_t d = H5Dcreate2(o->file, path, single ? H5T_IEEE_F32LE : H5T_IEEE_F64LE, space, lcpl, dcpl, H5P_DEFAULT);
    H5Pclose(lcpl);
    H5Pclose(dcpl);
    H5Sclose(space);
    if (d >= 0)
        cdm_h5_put_string(d, "unit", unit ? unit : "");
    return d;
}

int cdm_output_series(cdm_output *o, const char *path, const char *unit, size_t chunk, size_t *id)
{
    chunk = chunk < 1 ? 1 : chunk > SERIES_CHUNK_MAX ? SERIES_CHUNK_MAX : chunk;
    hid_t d = create_extendible(o, path, unit, 1, 0, 0, chunk);
    if (d < 0)
        return o->failed = CARDEM_EIO;
    series_t *s = realloc(o->series, (o->n_series + 1) * sizeof *s);
    if (!s) {
        H5Dclose(d);
        return o->failed = CARDEM_ENOMEM;
    }
    o->series = s;
    memset(&s[o->n_series], 0, sizeof *s);
    s[o->n_series].dset = d;
    s[o->n_series].chunk = chunk;
    *id = o->n_series++;
    return 0;
}

int cdm_output_series_push(cdm_output *o, size_t id, double value)
{
    series_t *s = &o->series[id];
    if (s->n == s->cap) {
        size_t cap = s->cap ? s->cap * 2 : 1024;
        double *b = realloc(s->buf, cap * sizeof *b);
        if (!b)
            return o->failed = CARDEM_ENOMEM;
        s->buf = b;
        s->cap = cap;
    }
    s->buf[s->n++] = value;
    return 0;
}

/* Append n values (rows of width w) to an extendible dataset of rank 1 or 2. */
static int append(hid_t d, int rank, hsize_t *have, const double *v, size_t n, size_t w)
{
    hsize_t newdims[2] = {*have + n, w}, start[2] = {*have, 0}, count[2] = {n, w};
    if (H5Dset_extent(d, newdims) < 0)
        return CARDEM_EIO;
    hid_t fs = H5Dget_space(d);
    H5Sselect_hyperslab(fs, H5S_SELECT_SET, start, NULL, count, NULL);
    hid_t ms = H5Screate_simple(rank, count, NULL);
    herr_t rc = H5Dwrite(d, H5T_NATIVE_DOUBLE, ms, fs, H5P_DEFAULT, v);
    H5Sclose(ms);
    H5Sclose(fs);
    if (rc < 0)
        return CARDEM_EIO;
    *have += n;
    return 0;
}

int cdm_output_snapshot(cdm_output *o, const char *path, const char *unit, size_t n_cells, int single, size_t *id)
{
    hid_t d = create_extendible(o, path, unit, 2, n_cells, single, 1);
    if (d < 0)
        return o->failed = CARDEM_EIO;
    snapshot_t *s = realloc(o->snaps, (o->n_snaps + 1) * sizeof *s);
    if (!s) {
        H5Dclose(d);
        return o->failed = CARDEM_ENOMEM;
    }
    o->snaps = s;
    s[o->n_snaps].dset = d;
    s[o->n_snaps].n_cells = n_cells;
    s[o->n_snaps].rows = 0;
    *id = o->n_snaps++;
    return 0;
}

int cdm_output_snapshot_push(cdm_output *o, size_t id, const double *row)
{
    snapshot_t *s = &o->snaps[id];
    int rc = append(s->dset, 2, &s->rows, row, 1, s->n_cells);
    return rc ? (o->failed = rc) : 0;
}

/* Write the buffered samples of every series: the whole chunks among them
 * (the rest waits for the next flush), or all of them when final. */
static int flush(cdm_output *o, int final, cdm_err *err)
{
    for (size_t i = 0; i < o->n_series && !o->failed; i++) {
        series_t *s = &o->series[i];
        size_t n = final ? s->n : s->n / s->chunk * s->chunk;
        if (n) {
            int rc = append(s->dset, 1, &s->written, s->buf, n, 1);
            if (rc)
                o->failed = rc;
            memmove(s->buf, s->buf + n, (s->n - n) * sizeof *s->buf);
            s->n -= n;
        }
    }
    if (!o->failed && H5Fflush(o->file, H5F_SCOPE_GLOBAL) < 0)
        o->failed = CARDEM_EIO;
    if (o->failed)
        return cdm_errf(err, o->failed, "%s: writing failed (%s); is the disk full?", o->path,
                        cdm_strerror(o->failed));
    return 0;
}

int cdm_output_flush(cdm_output *o, cdm_err *err)
{
    return flush(o, 0, err);
}

int cdm_output_close(cdm_output *o, cdm_err *err)
{
    if (!o)
        return 0;
    int rc = flush(o, 1, err);
    for (size_t i = 0; i < o->n_series; i++) {
        H5Dclose(o->series[i].dset);
        free(o->series[i].buf);
    }
    for (size_t i = 0; i < o->n_snaps; i++)
        H5Dclose(o->snaps[i].dset);
    if (H5Fclose(o->file) < 0 && !rc)
        rc = cdm_errf(err, CARDEM_EIO, "%s: closing failed", o->path);
    free(o->series);
    free(o->snaps);
    free(o->path);
    free(o);
    return rc;
}
