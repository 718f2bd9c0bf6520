/* gather_bench — ns per 8-lane load of doubles at scattered indices (within
 * a 8 MB array, L2/L3), three ways: the AVX-512 gather vgatherdpd, eight
 * scalar loads put together (dem_kernel.c's gather8), and a contiguous
 * load for scale. Why dem_kernel.c uses gather8 (docs/performance.md, "The
 * bond kernel"). x86-64 with AVX-512 only (exits 0 with a note elsewhere).
 *
 *   gather_bench [REPS]    (default 40 passes over 131072 vectors)
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>

static double now_s(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

__attribute__((target("avx512f"))) static __m512d load8(int mode, const double *a, const int *idx, size_t k)
{
    __m256i vi = _mm256_loadu_si256((const __m256i *)(idx + k));
    if (mode == 0)
        return _mm512_i32gather_pd(vi, a, 8);
    if (mode == 2)
        return _mm512_loadu_pd(a + k);
    int t[8];
    _mm256_storeu_si256((__m256i *)t, vi);
    __m128d x0 = _mm_loadh_pd(_mm_load_sd(a + t[0]), a + t[1]), x1 = _mm_loadh_pd(_mm_load_sd(a + t[2]), a + t[3]);
    __m128d x2 = _mm_loadh_pd(_mm_load_sd(a + t[4]), a + t[5]), x3 = _mm_loadh_pd(_mm_load_sd(a + t[6]), a + t[7]);
    __m256d y0 = _mm256_insertf128_pd(_mm256_castpd128_pd256(x0), x1, 1);
    __m256d y1 = _mm256_insertf128_pd(_mm256_castpd128_pd256(x2), x3, 1);
    return _mm512_insertf64x4(_mm512_castpd256_pd512(y0), y1, 1);
}

__attribute__((target("avx512f"))) static double run(int mode, const double *a, const int *idx, size_t n, long reps)
{
    __m512d acc = _mm512_setzero_pd();
    for (long r = 0; r < reps; r++)
        for (size_t k = 0; k + 8 <= n; k += 8)
            acc = _mm512_add_pd(acc, load8(mode, a, idx, k));
    return _mm512_reduce_add_pd(acc);
}

int main(int argc, char **argv)
{
    if (argc == 2 && (!strcmp(argv[1], "--help") || !strcmp(argv[1], "-h"))) {
        printf("usage: gather_bench [REPS]   (REPS: passes over the 131072 vectors, default 40; a few seconds)\n");
        return 0;
    }
    char *end = NULL;
    long reps = argc > 1 ? strtol(argv[1], &end, 10) : 40;
    if (argc > 2 || (argc > 1 && (*end != '\0' || reps < 1))) {
        fprintf(stderr, "usage: gather_bench [REPS]   (REPS: passes over the 131072 vectors, a whole number >= 1; "
                        "default 40)\n");
        return 2;
    }
    __builtin_cpu_init();
    if (!__builtin_cpu_supports("avx512f")) {
        printf("gather_bench: no AVX-512 on this CPU: nothing to measure\n");
        return 0;
    }
    size_t n = (size_t)1 << 20; /* doubles: 8 MB */
    double *a = malloc(n * sizeof *a);
    int *idx = malloc(n * sizeof *idx);
    if (!a || !idx)
        return 1;
    srand(1);
    for (size_t i = 0; i < n; i++) {
        a[i] = 1e-3 * (double)i;
        /* lane l of a vector near row l of a 1200-wide lattice, as a bond's j */
        idx[i] = (int)((i + (size_t)(rand() % 1200) + (i % 8) * 1200) % n);
    }
    static const char *what[3] = {"vgatherdpd", "8 scalar loads (gather8)", "contiguous load"};
    for (int mode = 0; mode < 3; mode++) {
        double t0 = now_s(), sum = run(mode, a, idx, n, reps), t = now_s() - t0;
        printf("%-26s %.2f ns per 8-lane load (checksum %.6g)\n", what[mode], 1e9 * t / ((double)reps * (double)(n / 8)),
               sum);
    }
    free(a);
    free(idx);
    return 0;
}
#else
int main(void)
{
    printf("gather_bench: x86-64 only: nothing to measure\n");
    return 0;
}
#endif
