/* h5util.h — small HDF5 helpers shared by output.c and checkpoint.c. */
#ifndef CARDEM_CORE_H5UTIL_H
#define CARDEM_CORE_H5UTIL_H

#include <hdf5.h>
#include <stddef.h>

/** Write (or replace) a variable-length UTF-8 string attribute; 0 or -1. */
int cdm_h5_put_string(hid_t obj, const char *name, const char *value);
/** Write (or replace) a double attribute; 0 or -1. */
int cdm_h5_put_double(hid_t obj, const char *name, double value);
/** Write (or replace) a 64-bit integer attribute; 0 or -1. */
int cdm_h5_put_int64(hid_t obj, const char *name, long long value);
/** Read a string attribute (fixed or variable length) into buf; 0 or -1. */
int cdm_h5_get_string(hid_t obj, const char *name, char *buf, size_t len);
/** Read a numeric attribute as double; 0 or -1. */
int cdm_h5_get_double(hid_t obj, const char *name, double *value);

#endif
