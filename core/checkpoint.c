/* checkpoint.c — checkpoints: every field and every published module
 * state, bit for bit, with the names that make a mismatched restore
 * refusable (module names and major versions, ABI, state names and
 * lengths). */
#include <hdf5.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "h5util.h"
#include "output.h"
#include "sim_impl.h"

#define CKPT_FORMAT "cardem-checkpoint-1"

static int put_array(hid_t g, const char *name, const double *v, size_t n, const char *unit)
{
    hsize_t dims[1] = {n};
    hid_t s = H5Screate_simple(1, dims, NULL);
    hid_t d = H5Dcreate2(g, name, H5T_NATIVE_DOUBLE, s, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    herr_t rc = d < 0 ? -1 : H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v);
    if (d >= 0) {
        cdm_h5_put_string(d, "unit", unit);
        H5Dclose(d);
    }
    H5Sclose(s);
    return rc < 0 ? -1 : 0;
}

int cdm_checkpoint_write(cdm_sim *sim, const char *path, cdm_err *err)
{
    char tmp[4200];
    snprintf(tmp, sizeof tmp, "%s.tmp", path);
    if (cdm_mkdirs_for(path) != 0)
        return cdm_errf(err, CARDEM_EIO, "%s: cannot create its directory", path);
    hid_t f = H5Fcreate(tmp, H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    if (f < 0)
        return cdm_errf(err, CARDEM_EIO, "%s: cannot create the checkpoint file", tmp);
    hid_t root = H5Gopen2(f, "/", H5P_DEFAULT);
    cdm_h5_put_string(root, "format", CKPT_FORMAT);
    cdm_h5_put_double(root, "abi_major", CARDEM_ABI_MAJOR);
    cdm_h5_put_double(root, "abi_minor", CARDEM_ABI_MINOR);
    cdm_h5_put_double(root, "step", (double)sim->step);
    cdm_h5_put_double(root, "t_ms", (double)sim->step * sim->p->dt_ms);
    cdm_h5_put_double(root, "dt_ms", sim->p->dt_ms);
    cdm_h5_put_double(root, "n_cells", (double)sim->n_cells);
    cdm_h5_put_string(root, "pipeline_path", sim->p->path);
    int rc = 0;
    hid_t gf = H5Gcreate2(f, "fields", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    for (size_t i = 0; i < sim->n_fields && !rc; i++)
        rc = put_array(gf, sim->fields[i].name, sim->fields[i].data, sim->n_cells, sim->fields[i].unit);
    H5Gclose(gf);
    hid_t gi = H5Gcreate2(f, "instances", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    cdm_h5_put_double(gi, "count", (double)sim->n_inst);
    for (size_t k = 0; k < sim->n_inst && !rc; k++) {
        const cdm_instance *in = &sim->inst[k];
        char name[32];
        snprintf(name, sizeof name, "%zu", k);
        hid_t g = H5Gcreate2(gi, name, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
        cdm_h5_put_string(g, "instance", in->name);
        cdm_h5_put_string(g, "module", in->mod.desc->name);
        cdm_h5_put_string(g, "version", in->mod.desc->version);
        cdm_h5_put_double(g, "n_states", (double)in->n_states);
        for (size_t a = 0; a < in->n_states && !rc; a++)
            rc = put_array(g, in->states[a].name, in->states[a].data, in->states[a].length, in->states[a].unit);
        H5Gclose(g);
    }
    H5Gclose(gi);
    H5Gclose(root);
    if (H5Fclose(f) < 0 || rc) {
        remove(tmp);
        return cdm_errf(err, CARDEM_EIO, "%s: writing the checkpoint failed", tmp);
    }
    if (rename(tmp, path) != 0) {
        remove(tmp);
        return cdm_errf(err, CARDEM_EIO, "%s: cannot move the checkpoint into place", path);
    }
    return 0;
}

/* What a read that HDF5 refuses inside a checkpoint means to the user. */
static int damaged(const char *path, const char *what, const char *name, cdm_err *err)
{
    return cdm_errf(err, CARDEM_ESTATE, "%s: %s '%s' cannot be read: the checkpoint is damaged; restore from an "
                    "earlier one", path, what, name);
}

static int read_array(hid_t g, const char *name, double *v, size_t n, const char *path, const char *what,
                      cdm_err *err)
{
    htri_t there = H5Lexists(g, name, H5P_DEFAULT);
    if (there < 0)
        return damaged(path, what, name, err);
    if (there == 0)
        return cdm_errf(err, CARDEM_ESTATE, "%s: checkpoint has no %s '%s'; it was written by another pipeline", path,
                        what, name);
    hid_t d = H5Dopen2(g, name, H5P_DEFAULT);
    hid_t s = d < 0 ? H5I_INVALID_HID : H5Dget_space(d);
    hssize_t have = s < 0 ? -1 : H5Sget_simple_extent_npoints(s);
    if (s >= 0)
        H5Sclose(s);
    int rc = 0;
    if (have < 0)
        rc = damaged(path, what, name, err);
    else if (have != (hssize_t)n)
        rc = cdm_errf(err, CARDEM_ESTATE, "%s: %s '%s' has %lld values in the checkpoint, %zu here", path, what, name,
                      (long long)have, n);
    else if (H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v) < 0)
        rc = damaged(path, what, name, err);
    if (d >= 0)
        H5Dclose(d);
    return rc;
}

/* A string read from a checkpoint made fit for a one-line message, whatever
 * the file holds (non-printable bytes become '?'). */
static void printable(char *s)
{
    for (; *s; s++)
        if ((unsigned char)*s < 0x20 || (unsigned char)*s > 0x7e)
            *s = '?';
}

/* The major number of a "MAJOR.MINOR.PATCH" module version (-1 if it has none). */
static long version_major(const char *v)
{
    char *end;
    long m = strtol(v, &end, 10);
    return end == v ? -1 : m;
}

static hsize_t count_links(hid_t g)
{
    H5G_info_t info;
    H5Gget_info(g, &info);
    return info.nlinks;
}

int cdm_checkpoint_read(cdm_sim *sim, const char *path, cdm_err *err)
{
    H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
    FILE *probe = fopen(path, "rb");
    if (!probe)
        return cdm_errf(err, CARDEM_ENOTFOUND, "%s: checkpoint not found", path);
    fclose(probe);
    hid_t f = H5Fopen(path, H5F_ACC_RDONLY, H5P_DEFAULT);
    if (f < 0)
        return cdm_errf(err, CARDEM_ESTATE, "%s: not an HDF5 checkpoint", path);
    hid_t root = H5Gopen2(f, "/", H5P_DEFAULT);
    char fmt[64] = "";
    double major = -1, step = -1, dt = -1, ncells = -1, ninst = -1;
    int rc = 0;
    cdm_h5_get_string(root, "format", fmt, sizeof fmt);
    cdm_h5_get_double(root, "abi_major", &major);
    cdm_h5_get_double(root, "step", &step);
    cdm_h5_get_double(root, "dt_ms", &dt);
    cdm_h5_get_double(root, "n_cells", &ncells);
    if (strcmp(fmt, CKPT_FORMAT) != 0) {
        printable(fmt);
        rc = cdm_errf(err, CARDEM_ESTATE, "%s: not a cardem checkpoint (format '%s')", path, fmt);
    }
    else if (major != CARDEM_ABI_MAJOR)
        rc = cdm_errf(err, CARDEM_ESTATE, "%s: checkpoint of ABI major %g, this core has %d", path, major,
                      CARDEM_ABI_MAJOR);
    else if (ncells != (double)sim->n_cells)
        rc = cdm_errf(err, CARDEM_ESTATE, "%s: checkpoint has %g cells, the pipeline %zu", path, ncells, sim->n_cells);
    else if (dt != sim->p->dt_ms)
        rc = cdm_errf(err, CARDEM_ESTATE, "%s: checkpoint was run with dt_ms = %g, the pipeline has %g", path, dt,
                      sim->p->dt_ms);
    else if (!(step >= 0 && step <= (double)sim->p->n_steps && step == floor(step)))
        rc = cdm_errf(err, CARDEM_ESTATE, "%s: checkpoint at step %g is not a step of this pipeline (0 to %ld)", path,
                      step, sim->p->n_steps);
    if (!rc) {
        /* A field nobody writes (an optional read, zeros) may be missing
         * from a checkpoint of a pipeline whose modules did not declare it
         * yet, e.g. gap_junction 1.0's before the field fibroblast; every
         * field the checkpoint holds must be one of the pipeline's. */
        hid_t gf = H5Gopen2(f, "fields", H5P_DEFAULT);
        size_t n_read = 0;
        for (size_t i = 0; i < sim->n_fields && !rc; i++) {
            if (!sim->fields[i].writer_desc && H5Lexists(gf, sim->fields[i].name, H5P_DEFAULT) <= 0)
                continue;
            rc = read_array(gf, sim->fields[i].name, sim->fields[i].data, sim->n_cells, path, "field", err);
            n_read++;
        }
        if (!rc && (size_t)count_links(gf) != n_read)
            rc = cdm_errf(err, CARDEM_ESTATE,
                          "%s: checkpoint has %llu fields, of which this pipeline has %zu; it was written by another "
                          "pipeline", path, (unsigned long long)count_links(gf), n_read);
        H5Gclose(gf);
    }
    if (!rc) {
        hid_t gi = H5Gopen2(f, "instances", H5P_DEFAULT);
        cdm_h5_get_double(gi, "count", &ninst);
        if (ninst != (double)sim->n_inst)
            rc = cdm_errf(err, CARDEM_ESTATE, "%s: checkpoint has %g module instances, the pipeline %zu", path, ninst,
                          sim->n_inst);
        for (size_t k = 0; k < sim->n_inst && !rc; k++) {
            cdm_instance *in = &sim->inst[k];
            char name[32], iname[200] = "", mname[200] = "", vname[64] = "";
            double ns = -1;
            snprintf(name, sizeof name, "%zu", k);
            hid_t g = H5Gopen2(gi, name, H5P_DEFAULT);
            cdm_h5_get_string(g, "instance", iname, sizeof iname);
            cdm_h5_get_string(g, "module", mname, sizeof mname);
            cdm_h5_get_string(g, "version", vname, sizeof vname);
            cdm_h5_get_double(g, "n_states", &ns);
            printable(iname);
            printable(mname);
            printable(vname);
            if (strcmp(mname, in->mod.desc->name) != 0 || strcmp(iname, in->name) != 0)
                rc = cdm_errf(err, CARDEM_ESTATE, "%s: instance %zu is %s in the checkpoint but %s here", path, k,
                              iname, in->name);
            /* Semantic versions: a minor or patch release keeps the meaning
             * of the states (gap_junction 1.0 -> 1.1 added an optional
             * field); another major may not, so it is refused even when
             * the state names and lengths agree. */
            else if (version_major(vname) != version_major(in->mod.desc->version))
                rc = cdm_errf(err, CARDEM_ESTATE,
                              "%s: %s was written by %s %s, this is %s %s (another major version); rerun from the "
                              "start or give the old module's directory with --module-path",
                              path, in->name, mname, vname[0] ? vname : "(no version)", in->mod.desc->name,
                              in->mod.desc->version);
            else if (ns != (double)in->n_states)
                rc = cdm_errf(err, CARDEM_ESTATE, "%s: %s has %g states in the checkpoint, %zu here", path, in->name,
                              ns, in->n_states);
            else if (strcmp(vname, in->mod.desc->version) != 0)
                /* restored, but never silently: the run is not the checkpoint's module */
                fprintf(stderr, "cardem: note: %s: %s was %s %s in the checkpoint, is %s now (same major version: "
                        "restored)\n", path, in->name, mname, vname, in->mod.desc->version);
            for (size_t a = 0; a < in->n_states && !rc; a++)
                rc = read_array(g, in->states[a].name, in->states[a].data, in->states[a].length, path, "state", err);
            H5Gclose(g);
            if (!rc && in->mod.desc->ops.restored && (rc = in->mod.desc->ops.restored(in->inst)) && !err->status)
                cdm_errf(err, rc, "%s: restore failed", in->name);
        }
        H5Gclose(gi);
    }
    H5Gclose(root);
    H5Fclose(f);
    if (!rc)
        sim->step = (long)step;
    return rc;
}

/* Initial states: a checkpoint (typically a paced single cell's
 * output.final_state) gives one instance its starting state. The instance
 * in the file must run the same module and publish the same states; a
 * state of length 1 is given to every cell of the population, one of the
 * population's length is copied. */
int cdm_initial_state_apply(cdm_instance *in, cdm_err *err)
{
    const char *path = in->spec->initial_state;
    cdm_mark mark = in->spec->initial_state_mark;
    H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
    hid_t f = H5Fopen(path, H5F_ACC_RDONLY, H5P_DEFAULT);
    if (f < 0)
        return cdm_err_at(err, CARDEM_ESTATE, mark, "%s is not an HDF5 state file", path);
    hid_t root = H5Gopen2(f, "/", H5P_DEFAULT);
    char fmt[64] = "";
    cdm_h5_get_string(root, "format", fmt, sizeof fmt);
    H5Gclose(root);
    int rc = 0;
    double ninst = -1;
    hid_t gi = -1, g = -1;
    if (strcmp(fmt, CKPT_FORMAT) != 0 || H5Lexists(f, "instances", H5P_DEFAULT) <= 0)
        rc = cdm_err_at(err, CARDEM_ESTATE, mark, "%s is not a cardem state file (format '%s')", path, fmt);
    if (!rc) {
        gi = H5Gopen2(f, "instances", H5P_DEFAULT);
        cdm_h5_get_double(gi, "count", &ninst);
        char found_list[600] = "";
        size_t used = 0;
        int matches = 0;
        for (int k = 0; k < (int)ninst; k++) {
            char name[32], mname[200] = "";
            snprintf(name, sizeof name, "%d", k);
            hid_t h = H5Gopen2(gi, name, H5P_DEFAULT);
            cdm_h5_get_string(h, "module", mname, sizeof mname);
            used += (size_t)snprintf(found_list + used, used < sizeof found_list ? sizeof found_list - used : 0,
                                     "%s%s", k ? ", " : "", mname);
            if (strcmp(mname, in->mod.desc->name) == 0 && matches++ == 0) {
                g = h;
                continue;
            }
            H5Gclose(h);
        }
        if (matches == 0)
            rc = cdm_err_at(err, CARDEM_ESTATE, mark, "%s holds no state of module %s (it has: %s)", path,
                            in->mod.desc->name, used ? found_list : "nothing");
        else if (matches > 1)
            rc = cdm_err_at(err, CARDEM_ESTATE, mark,
                            "%s holds %d instances of module %s; use a state file with one", path, matches,
                            in->mod.desc->name);
    }
    if (!rc) {
        hsize_t nlinks = count_links(g);
        if (nlinks != in->n_states)
            rc = cdm_err_at(err, CARDEM_ESTATE, mark, "%s: %s has %llu states in the file, %zu here", path,
                            in->mod.desc->name, (unsigned long long)nlinks, in->n_states);
    }
    for (size_t a = 0; a < in->n_states && !rc; a++) {
        cardem_state_array *sa = &in->states[a];
        if (H5Lexists(g, sa->name, H5P_DEFAULT) <= 0) {
            rc = cdm_err_at(err, CARDEM_ESTATE, mark, "%s: no state '%s' of %s in the file", path, sa->name,
                            in->mod.desc->name);
            break;
        }
        hid_t d = H5Dopen2(g, sa->name, H5P_DEFAULT);
        hid_t s = H5Dget_space(d);
        hssize_t len = H5Sget_simple_extent_npoints(s);
        H5Sclose(s);
        if (len == (hssize_t)sa->length) {
            if (H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, sa->data) < 0)
                rc = cdm_err_at(err, CARDEM_EIO, mark, "%s: cannot read state '%s'", path, sa->name);
        } else if (len == 1 && sa->per_cell) {
            double v;
            if (H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, &v) < 0)
                rc = cdm_err_at(err, CARDEM_EIO, mark, "%s: cannot read state '%s'", path, sa->name);
            for (size_t i = 0; i < sa->length; i++)
                sa->data[i] = v;
        } else {
            rc = cdm_err_at(err, CARDEM_ESTATE, mark,
                            "%s: state '%s' has %lld values, %s here has %zu; use a single-cell state file or one "
                            "of this population",
                            path, sa->name, (long long)len, in->name, sa->length);
        }
        H5Dclose(d);
    }
    if (g >= 0)
        H5Gclose(g);
    if (gi >= 0)
        H5Gclose(gi);
    H5Fclose(f);
    if (!rc && in->mod.desc->ops.restored && (rc = in->mod.desc->ops.restored(in->inst)) && !err->status)
        cdm_err_at(err, rc, mark, "%s: applying the initial state failed", in->name);
    return rc;
}
