/*
 * membw.c — STREAM-style memory bandwidth (copy and triad) with OpenMP.
 * A benchmark (bench/), not a test.
 *
 *   membw [--array-mib M] [--reps R] [--threads 1,2] [--min-sample-mb S]
 *
 * Kernels, on double arrays of M MiB each, split statically over T threads
 * (the same contiguous split as the host's parallel_for), first-touched by
 * the thread that later uses each part:
 *   copy   c[i] = a[i]             counted as 16 B per element (8 read + 8 written)
 *   triad  a[i] = b[i] + s * c[i]  counted as 24 B per element (16 read + 8 written)
 * This is STREAM's counting: bytes the program names. With ordinary
 * (write-allocate) stores the hardware also reads each destination line
 * before writing it, so the DRAM traffic is 24 B (copy) and 32 B (triad)
 * per element, i.e. x1.5 and x1.33 the reported figure; the loops are kept
 * as loops (-fno-tree-loop-distribute-patterns) so that the compiler does
 * not turn copy into memcpy, whose large-size path uses non-temporal stores.
 *
 * Default array size: 4 x the L3 size reported by sysconf (each array,
 * STREAM's rule), at least 256 MiB, and at most 1/8 of MemAvailable. A
 * sample repeats the kernel until it has moved at least S MB (default 2000),
 * so small (in-cache) arrays are timed over many sweeps; the result is the
 * best of R samples (default 10), with the mean beside it. Within a sample
 * each thread sweeps its own part with no barrier between sweeps (the parts
 * are disjoint); a barrier per sweep made 2-thread runs on ~10 MiB arrays
 * 10x slower on this VM (threads sleeping in the barrier and waking late),
 * which measures the barrier, not the memory.
 *
 * Output: one machine-readable line per kernel and thread count,
 *   membw: kernel=copy threads=1 array_MiB=2032.0 sweeps=1 best_GBps=... mean_GBps=... counted_B_per_elem=16
 * (GB = 1e9 bytes).
 */
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static double mem_available_bytes(void)
{
    FILE *f = fopen("/proc/meminfo", "r");
    char line[256];
    double kb = 0;
    while (f && fgets(line, sizeof line, f))
        if (sscanf(line, "MemAvailable: %lf kB", &kb) == 1)
            break;
    if (f)
        fclose(f);
    return kb * 1024.0;
}

static void split(size_t n, int t, int T, size_t *b, size_t *e)
{
    *b = n * (size_t)t / (size_t)T;
    *e = n * (size_t)(t + 1) / (size_t)T;
}

static void kern_copy(double *restrict c, const double *restrict a, size_t b, size_t e)
{
    for (size_t i = b; i < e; i++)
        c[i] = a[i];
}

static void kern_triad(double *restrict a, const double *restrict b_, const double *restrict c, double s, size_t b,
                       size_t e)
{
    for (size_t i = b; i < e; i++)
        a[i] = b_[i] + s * c[i];
}

int main(int argc, char **argv)
{
    double array_mib = 0, min_sample_mb = 2000;
    int reps = 10;
    char threads_arg[256] = "";
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--array-mib") && i + 1 < argc)
            array_mib = atof(argv[++i]);
        else if (!strcmp(argv[i], "--reps") && i + 1 < argc)
            reps = atoi(argv[++i]);
        else if (!strcmp(argv[i], "--threads") && i + 1 < argc)
            snprintf(threads_arg, sizeof threads_arg, "%s", argv[++i]);
        else if (!strcmp(argv[i], "--min-sample-mb") && i + 1 < argc)
            min_sample_mb = atof(argv[++i]);
        else {
            fprintf(stderr,
                    "usage: membw [--array-mib M] [--reps R] [--threads 1,2] [--min-sample-mb S]\n"
                    "  STREAM-style copy/triad bandwidth; see the comment at the top of bench/membw.c\n");
            return 2;
        }
    }
    if (reps < 1)
        reps = 1;
    long l3 = sysconf(_SC_LEVEL3_CACHE_SIZE);
    if (array_mib <= 0) {
        array_mib = l3 > 0 ? 4.0 * (double)l3 / 1048576.0 : 256.0;
        if (array_mib < 256)
            array_mib = 256;
        double cap = mem_available_bytes() / 8.0 / 1048576.0;
        if (cap > 0 && array_mib > cap)
            array_mib = cap;
    }
    size_t n = (size_t)(array_mib * 1048576.0 / sizeof(double));
    if (n < 1024)
        n = 1024;
    array_mib = (double)n * sizeof(double) / 1048576.0;

    int tlist[16], nt = 0;
    if (!*threads_arg) {
        tlist[nt++] = 1;
        if (omp_get_num_procs() > 1)
            tlist[nt++] = omp_get_num_procs();
    } else {
        for (char *tok = strtok(threads_arg, ","); tok && nt < 16; tok = strtok(NULL, ","))
            if (atoi(tok) > 0)
                tlist[nt++] = atoi(tok);
    }

    /* C11 7.22.3.1: the size must be a multiple of the alignment */
    size_t bytes = (n * sizeof(double) + 64 + 63) / 64 * 64;
    double *a = aligned_alloc(64, bytes);
    double *b = aligned_alloc(64, bytes);
    double *c = aligned_alloc(64, bytes);
    if (!a || !b || !c) {
        fprintf(stderr, "membw: cannot allocate 3 x %.1f MiB\n", array_mib);
        return 1;
    }
    printf("# membw: 3 arrays of %.1f MiB (%zu doubles); L3 reported by sysconf: %.1f MiB; %d reps\n", array_mib, n,
           l3 > 0 ? (double)l3 / 1048576.0 : 0.0, reps);
    printf("# counted bytes: copy 16 B/elem, triad 24 B/elem (STREAM); with write-allocate the DRAM traffic is "
           "x1.5 (copy), x1.33 (triad)\n");

    double checksum = 0;
    for (int ti = 0; ti < nt; ti++) {
        int T = tlist[ti];
        /* First touch by the thread that will use the part. */
#pragma omp parallel num_threads(T)
        {
            size_t lo, hi;
            split(n, omp_get_thread_num(), omp_get_num_threads(), &lo, &hi);
            for (size_t i = lo; i < hi; i++) {
                a[i] = 1.0;
                b[i] = 2.0;
                c[i] = 0.0;
            }
        }
        for (int k = 0; k < 2; k++) {
            const char *name = k == 0 ? "copy" : "triad";
            double bpe = k == 0 ? 16.0 : 24.0;
            double bytes_per_sweep = bpe * (double)n;
            long sweeps = (long)(min_sample_mb * 1e6 / bytes_per_sweep + 0.999);
            if (sweeps < 1)
                sweeps = 1;
            double best = 1e300, sum = 0;
            for (int r = 0; r < reps + 1; r++) { /* sample 0 warms up, not counted */
                double t0 = omp_get_wtime();
#pragma omp parallel num_threads(T)
                {
                    size_t lo, hi;
                    split(n, omp_get_thread_num(), omp_get_num_threads(), &lo, &hi);
                    for (long s = 0; s < sweeps; s++) {
                        if (k == 0)
                            kern_copy(c, a, lo, hi);
                        else
                            kern_triad(a, b, c, 3.0, lo, hi);
                    }
                }
                double dt = omp_get_wtime() - t0;
                if (r == 0)
                    continue;
                if (dt < best)
                    best = dt;
                sum += dt;
            }
            double moved = bytes_per_sweep * (double)sweeps;
            printf("membw: kernel=%s threads=%d array_MiB=%.1f sweeps=%ld best_GBps=%.3f mean_GBps=%.3f "
                   "counted_B_per_elem=%.0f\n",
                   name, T, array_mib, sweeps, moved / best / 1e9, moved / (sum / reps) / 1e9, bpe);
            fflush(stdout);
        }
        checksum += a[n / 2] + c[n / 3];
    }
    printf("# checksum %g\n", checksum);
    free(a);
    free(b);
    free(c);
    return 0;
}
