/*
 * psd.c — the cardem-psd command: dominant frequency of V (or any field)
 * at chosen cells of a cardem HDF5 file, from the Hann-windowed, zero-
 * padded periodogram with the peak interpolated, and 1 / mean cycle length
 * as a cross-check (docs/analysis-psd.md).
 *
 *   cardem-psd FILE.h5 [--probe LABEL]... [--field Vm] [--cell N]... [--cells-from-probes]
 *              [--from-ms 1000] [--to-ms 3000] [--pad 8] [--fmin-hz 0.5] [--fmax-hz 100]
 *              [--threshold-mV -20] [--interp parabolic|gaussian] [--json] [--csv OUT.csv]
 *
 * Series: probes (/probes/LABEL/FIELD) and columns of the snapshots
 * (/fields/FIELD); without --probe or --cell, every probe that records the
 * field. One line per series (--json: one JSON document); the CSV holds the
 * spectra up to fmax. Exit status 0, 2 for bad input (one line on stderr
 * naming the file and what to do), 1 when out of memory.
 */
#include "psd_lib.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define USAGE                                                                                                  \
    "usage: cardem-psd FILE.h5 [--probe LABEL]... [--field NAME] [--cell N]... [--cells-from-probes] "        \
    "[--from-ms MS] [--to-ms MS] [--pad K] [--fmin-hz F] [--fmax-hz F] [--threshold-mV V] "                  \
    "[--interp parabolic|gaussian] [--json] [--csv OUT]\n"

typedef struct {
    psd_series s;
    psd_result r;
} item;

typedef struct {
    const char *file, *field, *csv;
    const char **probes;
    size_t n_probes;
    long *cells;
    size_t n_cells;
    int cells_from_probes, json;
    psd_options o;
} args;

static int parse_double(const char *s, double *out)
{
    char *end;
    *out = strtod(s, &end);
    return end != s && *end == '\0';
}

static int parse_long(const char *s, long lo, long hi, long *out)
{
    char *end;
    *out = strtol(s, &end, 10);
    return end != s && *end == '\0' && *out >= lo && *out <= hi;
}

static int bad(const char *opt, const char *val, const char *want)
{
    fprintf(stderr, "cardem-psd: %s %s: expected %s\n", opt, val, want);
    return 2;
}

/* 0, or the exit status after printing one line. */
static int parse_args(int argc, char **argv, args *a)
{
    psd_default_options(&a->o);
    a->field = "Vm";
    a->probes = calloc((size_t)argc, sizeof *a->probes);
    a->cells = calloc((size_t)argc, sizeof *a->cells);
    if (!a->probes || !a->cells)
        return 1;
    for (int i = 1; i < argc; ++i) {
        const char *opt = argv[i];
        if (strcmp(opt, "-h") == 0 || strcmp(opt, "--help") == 0) {
            fputs(USAGE, stdout);
            exit(0);
        }
        if (strcmp(opt, "--json") == 0) {
            a->json = 1;
            continue;
        }
        if (strcmp(opt, "--cells-from-probes") == 0) {
            a->cells_from_probes = 1;
            continue;
        }
        if (opt[0] != '-' && !a->file) {
            a->file = opt;
            continue;
        }
        const char *val = i + 1 < argc ? argv[i + 1] : NULL;
        if (opt[0] != '-' || opt[1] != '-' || !val) {
            fputs(opt[0] == '-' && !val ? "cardem-psd: option without its value; " USAGE : USAGE, stderr);
            return 2;
        }
        ++i;
        long l;
        if (strcmp(opt, "--probe") == 0)
            a->probes[a->n_probes++] = val;
        else if (strcmp(opt, "--field") == 0)
            a->field = val;
        else if (strcmp(opt, "--csv") == 0)
            a->csv = val;
        else if (strcmp(opt, "--cell") == 0) {
            if (!parse_long(val, 0, 2147483647L, &l))
                return bad(opt, val, "a cell index (0, 1, ...)");
            a->cells[a->n_cells++] = l;
        } else if (strcmp(opt, "--pad") == 0) {
            if (!parse_long(val, 1, 1024, &l))
                return bad(opt, val, "a padding factor 1-1024");
            a->o.pad = (size_t)l;
        } else if (strcmp(opt, "--interp") == 0) {
            if (strcmp(val, "parabolic") && strcmp(val, "gaussian"))
                return bad(opt, val, "parabolic or gaussian");
            a->o.interp = strcmp(val, "gaussian") == 0 ? PSD_INTERP_GAUSSIAN : PSD_INTERP_PARABOLIC;
        } else {
            const struct {
                const char *name;
                double *v;
            } num[] = {{"--from-ms", &a->o.from_ms}, {"--to-ms", &a->o.to_ms}, {"--fmin-hz", &a->o.fmin_hz},
                       {"--fmax-hz", &a->o.fmax_hz}, {"--threshold-mV", &a->o.threshold}};
            size_t j = 0;
            while (j < sizeof num / sizeof num[0] && strcmp(opt, num[j].name))
                ++j;
            if (j == sizeof num / sizeof num[0]) {
                fprintf(stderr, "cardem-psd: unknown option %s; %s", opt, USAGE);
                return 2;
            }
            if (!parse_double(val, num[j].v))
                return bad(opt, val, "a number");
        }
    }
    if (!a->file) {
        fputs("cardem-psd: no input file; " USAGE, stderr);
        return 2;
    }
    return 0;
}

static int fail(const cdm_err *err)
{
    fprintf(stderr, "cardem-psd: %s\n", err->msg);
    return err->status == CARDEM_ENOMEM ? 1 : 2;
}

static item *push(item **items, size_t *n)
{
    item *v = realloc(*items, (*n + 1) * sizeof *v);
    if (!v)
        return NULL;
    *items = v;
    memset(&v[*n], 0, sizeof *v);
    return &v[(*n)++];
}

/* Read every series the arguments name; 0 or the exit status. */
static int read_series(psd_file *f, args *a, item **items, size_t *n)
{
    cdm_err err = {0};
    char **labels = NULL;
    size_t n_labels = 0;
    int rc = 0;
    for (size_t i = 0; i < a->n_probes && !rc; ++i) {
        item *it = push(items, n);
        rc = !it ? CARDEM_ENOMEM : psd_read_probe(f, a->probes[i], a->field, a->o.from_ms, a->o.to_ms, &it->s, &err);
    }
    if (!rc && (a->cells_from_probes || (!a->n_probes && !a->n_cells)))
        rc = psd_probe_labels(f, &labels, &n_labels, &err);
    if (!rc && !a->n_probes && !a->n_cells && !a->cells_from_probes) {
        /* Every probe that records the field. */
        for (size_t i = 0; i < n_labels && !rc; ++i) {
            item *it = push(items, n);
            cdm_err e = {0};
            rc = !it ? CARDEM_ENOMEM : psd_read_probe(f, labels[i], a->field, a->o.from_ms, a->o.to_ms, &it->s, &e);
            if (rc == CARDEM_ENOTFOUND) {
                --*n;
                rc = 0;
            } else if (rc)
                err = e;
        }
        if (!rc && !*n)
            rc = cdm_errf(&err, CARDEM_ENOTFOUND, "%s: no probe records '%s'%s; name series with --probe or --cell",
                          a->file, a->field, n_labels ? "" : " (the file has no probes)");
    }
    size_t k = a->n_cells, first = *n;
    long *cells = a->cells;
    if (!rc && a->cells_from_probes) {
        if (!n_labels)
            rc = cdm_errf(&err, CARDEM_ENOTFOUND, "%s: --cells-from-probes: the file has no probes", a->file);
        long *c = realloc(a->cells, (k + n_labels + 1) * sizeof *c);
        if (!rc && !c)
            rc = CARDEM_ENOMEM;
        if (c)
            a->cells = cells = c;
        for (size_t i = 0; i < n_labels && !rc; ++i)
            rc = psd_probe_cell(f, labels[i], &cells[k++], &err);
    }
    for (size_t j = 0; j < k && !rc; ++j)
        if (!push(items, n))
            rc = CARDEM_ENOMEM;
    if (!rc && k) {
        psd_series *s = malloc(k * sizeof *s);
        rc = !s ? CARDEM_ENOMEM : psd_read_cells(f, a->field, cells, k, a->o.from_ms, a->o.to_ms, s, &err);
        for (size_t j = 0; !rc && j < k; ++j) {
            (*items)[first + j].s = s[j];
            if (j >= a->n_cells)
                snprintf((*items)[first + j].s.name, sizeof s[j].name, "cell %ld (probe %s)", cells[j],
                         labels[j - a->n_cells]);
        }
        free(s);
    }
    psd_free_labels(labels, n_labels);
    if (rc == CARDEM_ENOMEM && !err.status)
        cdm_errf(&err, rc, "%s: out of memory", a->file);
    return rc ? fail(&err) : 0;
}

static void json_str(FILE *o, const char *s)
{
    fputc('"', o);
    for (; *s; ++s) {
        if (*s == '"' || *s == '\\')
            fprintf(o, "\\%c", *s);
        else if ((unsigned char)*s < 0x20)
            fprintf(o, "\\u%04x", (unsigned)(unsigned char)*s);
        else
            fputc(*s, o);
    }
    fputc('"', o);
}

static void json_num(FILE *o, const char *key, double v, const char *sep)
{
    fprintf(o, "\"%s\": ", key);
    if (v == v && v - v == 0)
        fprintf(o, "%.12g%s", v, sep);
    else
        fprintf(o, "null%s", sep);
}

/* "mV" -> "mV2_per_Hz"; dimensionless -> "per_Hz"; other characters -> '_'. */
static void psd_unit_name(const char *unit, char *buf, size_t len)
{
    if (!*unit || strcmp(unit, "1") == 0) {
        snprintf(buf, len, "per_Hz");
        return;
    }
    size_t k = 0;
    for (; unit[k] && k + 12 < len; ++k)
        buf[k] = (unit[k] >= 'a' && unit[k] <= 'z') || (unit[k] >= 'A' && unit[k] <= 'Z') ||
                         (unit[k] >= '0' && unit[k] <= '9')
                     ? unit[k]
                     : '_';
    snprintf(buf + k, len - k, "2_per_Hz");
}

static const char *interp_name(psd_interp i)
{
    return i == PSD_INTERP_GAUSSIAN ? "gaussian" : "parabolic";
}

static void print_json(const args *a, const item *items, size_t n)
{
    FILE *o = stdout;
    fputs("{\"file\": ", o);
    json_str(o, a->file);
    fputs(", \"field\": ", o);
    json_str(o, a->field);
    fprintf(o, ", \"window_ms\": [%.12g, %.12g], \"pad\": %zu, ", a->o.from_ms, a->o.to_ms, a->o.pad);
    json_num(o, "fmin_Hz", a->o.fmin_hz, ", ");
    json_num(o, "threshold", a->o.threshold, ", ");
    fprintf(o, "\"interp\": \"%s\", \"window\": \"hann\", \"series\": [", interp_name(a->o.interp));
    for (size_t i = 0; i < n; ++i) {
        const psd_series *s = &items[i].s;
        const psd_result *r = &items[i].r;
        fputs(i ? ",\n  {\"name\": " : "\n  {\"name\": ", o);
        json_str(o, s->name);
        fputs(", \"unit\": ", o);
        json_str(o, s->unit);
        fprintf(o, ", \"psd_unit\": \"%s^2/Hz\", \"cell\": ", s->unit);
        if (s->cell >= 0)
            fprintf(o, "%ld, ", s->cell);
        else
            fputs("null, ", o);
        fprintf(o, "\"samples\": %zu, \"n_fft\": %zu, ", r->n, r->n_fft);
        json_num(o, "t0_ms", r->t0_ms, ", ");
        json_num(o, "t1_ms", r->t1_ms, ", ");
        json_num(o, "dt_ms", r->dt_ms, ", ");
        json_num(o, "bin_Hz", r->bin_hz, ", ");
        json_num(o, "resolution_Hz", r->resolution_hz, ", ");
        json_num(o, "fmax_Hz", r->fmax_hz, ", ");
        json_num(o, "mean", r->mean, ", ");
        json_num(o, "rms", r->rms, ", ");
        fprintf(o, "\"peak\": %s, \"no_peak\": ", r->has_peak ? "true" : "false");
        if (r->has_peak)
            fputs("null, ", o);
        else {
            json_str(o, r->no_peak);
            fputs(", ", o);
        }
        json_num(o, "DF_Hz", r->df_hz, ", ");
        json_num(o, "peak_psd", r->peak_psd, ", ");
        json_num(o, "peak_share", r->peak_share, ", ");
        fprintf(o, "\"crossings\": %zu, \"cycles\": %zu, ", r->n_crossings, r->n_crossings ? r->n_crossings - 1 : 0);
        json_num(o, "mean_CL_ms", r->mean_cl_ms, ", ");
        json_num(o, "CL_Hz", r->cl_hz, "}");
    }
    fputs("\n]}\n", o);
}

static void print_text(const args *a, const item *items, size_t n)
{
    printf("# cardem-psd %s: %s over %g-%g ms, mean removed, Hann window, zero-padded x%zu to a power of two; "
           "peak above %g Hz, %s interpolation; cycles from upward crossings of %g %s\n",
           a->file, a->field, a->o.from_ms, a->o.to_ms, a->o.pad, a->o.fmin_hz, interp_name(a->o.interp),
           a->o.threshold, n ? items[0].s.unit : "");
    for (size_t i = 0; i < n; ++i) {
        const psd_series *s = &items[i].s;
        const psd_result *r = &items[i].r;
        printf("%s: ", s->name);
        if (r->has_peak)
            printf("DF %.6g Hz (PSD %.4g %s^2/Hz, share %.2f)", r->df_hz, r->peak_psd, s->unit, r->peak_share);
        else
            printf("no peak (%s)", r->no_peak);
        if (r->n_crossings >= 2)
            printf("; 1/CL %.6g Hz over %zu cycles (mean CL %.6g ms)", r->cl_hz, r->n_crossings - 1, r->mean_cl_ms);
        else
            printf("; 1/CL none (%zu crossing%s of %g %s)", r->n_crossings, r->n_crossings == 1 ? "" : "s",
                   a->o.threshold, s->unit);
        printf("; %zu samples of %g ms, FFT %zu, bin %.3g Hz\n", r->n, r->dt_ms, r->n_fft, r->bin_hz);
    }
}

static void csv_name(FILE *o, const char *name)
{
    if (strpbrk(name, ",\"")) {
        fputc('"', o);
        for (; *name; ++name)
            fputs(*name == '"' ? "\"\"" : (char[2]){*name, 0}, o);
        fputc('"', o);
    } else {
        fputs(name, o);
    }
}

static int write_csv(const args *a, const item *items, size_t n)
{
    FILE *o = fopen(a->csv, "w");
    if (!o) {
        fprintf(stderr, "cardem-psd: %s: cannot write the CSV file; check the directory\n", a->csv);
        return 2;
    }
    char unit[48];
    psd_unit_name(n ? items[0].s.unit : "", unit, sizeof unit);
    fprintf(o, "# cardem-psd %s: %s over %g-%g ms, one-sided PSD of the mean-removed, Hann-windowed series\n", a->file,
            a->field, a->o.from_ms, a->o.to_ms);
    for (size_t i = 0; i < n; ++i)
        fprintf(o, "# %s: DF_Hz %.10g peak_psd %.10g\n", items[i].s.name, items[i].r.df_hz, items[i].r.peak_psd);
    fprintf(o, "series,frequency_Hz,psd_%s\n", unit);
    for (size_t i = 0; i < n; ++i) {
        const psd_result *r = &items[i].r;
        for (size_t k = 0; k < r->n_psd && (double)k * r->bin_hz <= r->fmax_hz * (1 + 1e-12); ++k) {
            csv_name(o, items[i].s.name);
            fprintf(o, ",%.10g,%.10g\n", (double)k * r->bin_hz, r->psd[k]);
        }
    }
    if (fclose(o)) {
        fprintf(stderr, "cardem-psd: %s: writing the CSV file failed (disk full?)\n", a->csv);
        return 2;
    }
    return 0;
}

int main(int argc, char **argv)
{
    args a = {0};
    int rc = parse_args(argc, argv, &a);
    psd_file *f = NULL;
    item *items = NULL;
    size_t n = 0;
    cdm_err err = {0};
    if (!rc && psd_file_open(a.file, &f, &err))
        rc = fail(&err);
    if (!rc)
        rc = read_series(f, &a, &items, &n);
    for (size_t i = 0; !rc && i < n; ++i) {
        const psd_series *s = &items[i].s;
        cdm_err e = {0};
        if (psd_analyse(s->t_ms, s->x, s->n, &a.o, &items[i].r, &e)) {
            cdm_errf(&err, e.status, "%s: %s: %s", a.file, s->name, e.msg);
            rc = fail(&err);
        }
    }
    if (!rc && a.csv)
        rc = write_csv(&a, items, n);
    if (!rc) {
        if (a.json)
            print_json(&a, items, n);
        else
            print_text(&a, items, n);
    }
    for (size_t i = 0; i < n; ++i) {
        psd_series_free(&items[i].s);
        psd_result_free(&items[i].r);
    }
    free(items);
    psd_file_close(f);
    free(a.probes);
    free(a.cells);
    return rc;
}
