/* psd_lib.h — dominant frequency of a uniformly sampled signal
 * (docs/analysis-psd.md): the mean-removed, Hann-windowed, zero-
 * padded one-sided periodogram (GSL radix-2 real FFT), its largest local
 * maximum above fmin refined by interpolation of the three bins around it,
 * and as a cross-check 1 / mean cycle length from interpolated upward
 * crossings of a threshold. Also the reading of such series from a cardem
 * HDF5 file (probes and snapshot columns). Functions return a cardem_status
 * (0 on success) and fill err with one line. */
#ifndef CARDEM_TOOLS_PSD_LIB_H
#define CARDEM_TOOLS_PSD_LIB_H

#include <stddef.h>

#include "error.h"

/** Peak refinement from the three bins k-1, k, k+1 around the maximum. */
typedef enum {
    PSD_INTERP_PARABOLIC, /**< parabola through the PSD values (the reference method) */
    PSD_INTERP_GAUSSIAN,  /**< parabola through their logarithms (a Gaussian) */
} psd_interp;

/** Fewest samples in a window. */
#define PSD_MIN_SAMPLES 16
/** Largest padded FFT length (2^26 doubles: 512 MiB). */
#define PSD_MAX_FFT ((size_t)1 << 26)

typedef struct {
    double from_ms, to_ms; /**< the window, both ends included (1000, 3000) */
    size_t pad;            /**< FFT length: the power of two >= pad x samples (8) */
    double fmin_hz;        /**< the peak is searched from here up (0.5) ... */
    double fmax_hz;        /**< ... to here, capped at Nyquist (100); also the CSV range */
    double threshold;      /**< upward crossings for the cycle lengths, signal unit (-20 mV) */
    psd_interp interp;     /**< PSD_INTERP_PARABOLIC */
} psd_options;

/** The defaults above. */
void psd_default_options(psd_options *o);

typedef struct {
    /* The window. */
    size_t first, n;    /**< samples t[first .. first + n) */
    double t0_ms, t1_ms; /**< their first and last time */
    double dt_ms;       /**< sample spacing */
    double fs_hz;       /**< 1000 / dt_ms */
    double T_s;         /**< n dt: the window length */
    double resolution_hz; /**< 1 / T_s */
    double mean, rms;   /**< of the signal over the window (rms after removing the mean) */
    /* The spectrum. */
    size_t n_fft;       /**< padded length */
    double bin_hz;      /**< fs / n_fft */
    double fmax_hz;     /**< the search's upper end (fmax capped at Nyquist) */
    double *psd;        /**< one-sided PSD of bins 0 .. n_fft / 2, unit^2/Hz (owned) */
    size_t n_psd;       /**< n_fft / 2 + 1 */
    /* The dominant peak. */
    int has_peak;       /**< 0: no_peak says why, the peak fields are NAN */
    const char *no_peak; /**< a static phrase, NULL with a peak */
    size_t peak_bin;    /**< the bin of the largest local maximum in [fmin, fmax] */
    double df_hz;       /**< the dominant frequency, interpolated */
    double peak_psd;    /**< the interpolated PSD there, unit^2/Hz */
    double peak_share;  /**< share of the power in [fmin, fmax] within DF +- 2 / T (Hann main lobe) */
    /* The cross-check: upward crossings of threshold in the window. */
    size_t n_crossings; /**< cycles = n_crossings - 1 */
    double first_crossing_ms, last_crossing_ms; /**< NAN without crossings */
    double mean_cl_ms;  /**< (last - first) / cycles; NAN below two crossings */
    double cl_hz;       /**< 1000 / mean_cl_ms */
} psd_result;

/** Locate the window [from_ms, to_ms] in t[0..n) (increasing, ms): refused
 *  (CARDEM_EINVAL) unless t covers it, the samples in it are uniformly
 *  spaced and there are at least PSD_MIN_SAMPLES of them. */
int psd_window(const double *t_ms, size_t n, double from_ms, double to_ms, size_t *first, size_t *count,
               cdm_err *err);

/** Upward crossings of threshold by x[0..n) sampled at t_ms (x[i] below,
 *  x[i+1] at or above), linearly interpolated: count, first, last, mean
 *  cycle length and its frequency into r. */
void psd_crossings(const double *t_ms, const double *x, size_t n, double threshold, psd_result *r);

/** The vertex of the interpolant through (-1, ym), (0, y0), (1, yp) with
 *  y0 the largest: its offset in bins (in [-0.5, 0.5]) and its height. */
void psd_interpolate(double ym, double y0, double yp, psd_interp how, double *offset, double *height);

/** The whole analysis of x over the window of o. r->psd is allocated
 *  (psd_result_free); a signal without a peak is a result, not an error. */
int psd_analyse(const double *t_ms, const double *x, size_t n, const psd_options *o, psd_result *r, cdm_err *err);
void psd_result_free(psd_result *r);

/* Reading series from a cardem HDF5 file. */

/** An open file. */
typedef struct psd_file psd_file;

/** One series read over a window. */
typedef struct {
    char name[192];  /**< "probe LABEL/FIELD" or "cell N [(probe LABEL)]" */
    char unit[32];   /**< the dataset's unit attribute */
    long cell;       /**< tissue index; -1 when the probe does not say */
    double *t_ms, *x; /**< the rows of the window (owned) */
    size_t n;
} psd_series;

int psd_file_open(const char *path, psd_file **f, cdm_err *err);
void psd_file_close(psd_file *f);

/** Labels of the probes in the file (none when there is no /probes). */
int psd_probe_labels(psd_file *f, char ***labels, size_t *n, cdm_err *err);
void psd_free_labels(char **labels, size_t n);
/** The `cell` attribute of probe label. */
int psd_probe_cell(psd_file *f, const char *label, long *cell, cdm_err *err);

/** /probes/LABEL/FIELD (FIELD may be a path like ionic/V) over [from_ms, to_ms]. */
int psd_read_probe(psd_file *f, const char *label, const char *field, double from_ms, double to_ms, psd_series *s,
                   cdm_err *err);
/** Columns cells[0..k) of the snapshots /fields/FIELD over [from_ms, to_ms]
 *  into s[0..k), read in one pass over the rows. */
int psd_read_cells(psd_file *f, const char *field, const long *cells, size_t k, double from_ms, double to_ms,
                   psd_series *s, cdm_err *err);
void psd_series_free(psd_series *s);

#endif
