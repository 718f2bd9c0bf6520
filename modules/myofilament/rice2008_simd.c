/*
 * rice2008_simd.c — the 4-lane (AVX2) and 8-lane (AVX-512) vector steps of
 * rice2008_simd.h. One source, rice2008_simd_body.h, is compiled twice
 * under a target pragma each, so the two widths cannot drift apart; the
 * VEX/EVEX code stays inside these functions (the dispatch,
 * rice2008_simd_lanes, is compiled for the baseline).
 */
#include "rice2008_simd.h"

#if RICE2008_SIMD

#include <immintrin.h>

int rice2008_simd_lanes(void)
{
    __builtin_cpu_init();
    if (__builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq"))
        return 8;
    if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma"))
        return 4;
    return 0;
}

/* ---- 4 lanes, AVX2: glibc libmvec 'd' variants (x86-64 vector function
 * ABI: AVX2, 4 doubles, one or two vector arguments). ---- */
#pragma GCC push_options
#pragma GCC target("avx2,fma")

typedef __m256d rv4;
typedef long long rm4 __attribute__((vector_size(32)));
rv4 _ZGVdN4v_exp(rv4 x);
rv4 _ZGVdN4v_expm1(rv4 x);
rv4 _ZGVdN4vv_pow(rv4 x, rv4 y);

#define RV rv4
#define RM rm4
#define RL 4
#define R_(name) rv4_##name
#define R_EXP _ZGVdN4v_exp
#define R_EXPM1 _ZGVdN4v_expm1
#define R_POW _ZGVdN4vv_pow
#define R_SQRT _mm256_sqrt_pd
#define R_FN rice2008_simd_step4
#include "rice2008_simd_body.h"
#undef RV
#undef RM
#undef RL
#undef R_
#undef R_EXP
#undef R_EXPM1
#undef R_POW
#undef R_SQRT
#undef R_FN
#pragma GCC pop_options

/* ---- 8 lanes, AVX-512: libmvec 'e' variants. ---- */
#pragma GCC push_options
#pragma GCC target("avx512f,avx512dq")

typedef __m512d rv8;
typedef long long rm8 __attribute__((vector_size(64)));
rv8 _ZGVeN8v_exp(rv8 x);
rv8 _ZGVeN8v_expm1(rv8 x);
rv8 _ZGVeN8vv_pow(rv8 x, rv8 y);

#define RV rv8
#define RM rm8
#define RL 8
#define R_(name) rv8_##name
#define R_EXP _ZGVeN8v_exp
#define R_EXPM1 _ZGVeN8v_expm1
#define R_POW _ZGVeN8vv_pow
#define R_SQRT _mm512_sqrt_pd
#define R_FN rice2008_simd_step8
#include "rice2008_simd_body.h"
#pragma GCC pop_options

#else /* !RICE2008_SIMD */

int rice2008_simd_lanes(void)
{
    return 0;
}

#endif
