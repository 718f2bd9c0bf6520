/*
 * crn1998_simd.c — crn1998_step_k's rl2 step with the rate table for four
 * cells at once; see crn1998_simd.h. Compiled for AVX2 and FMA (the pragma
 * below), so only crn1998_simd_supported() callers may reach it.
 *
 * The arithmetic is crn1998_eval_k's and advance()'s (crn1998_model.c),
 * expression by expression and in C's evaluation order, on vectors whose
 * lanes are cells: -ffp-contract=off (ISO C) keeps every a * b + c of that
 * code two roundings, as in the scalar build. What differs from the scalar
 * step: explicit FMA in the table interpolation a + (b - a) w and in the
 * Rush-Larsen and forward-Euler updates, and libmvec's exp and log
 * (glibc 2.36 _ZGVdN4v_exp / _ZGVdN4v_log, within 4 ulp) in place of
 * libm's. The source of each formula is at its scalar twin.
 */
#include "crn1998_simd.h"

#if CRN1998_SIMD

#pragma GCC target("avx2,fma")

#include <immintrin.h>
#include <math.h>

typedef __m256d v4d;

/* glibc libmvec, AVX2 variants (x86_64 vector function ABI, 'd' = AVX2,
 * 4 lanes, one vector argument). */
v4d _ZGVdN4v_exp(v4d x);
v4d _ZGVdN4v_log(v4d x);

static inline v4d vset(double x) { return _mm256_set1_pd(x); }
static inline v4d vexp(v4d x) { return _ZGVdN4v_exp(x); }
static inline v4d vlog(v4d x) { return _ZGVdN4v_log(x); }
static inline v4d vsqrt(v4d x) { return _mm256_sqrt_pd(x); }
/* a b + c with one rounding */
static inline v4d vfma(v4d a, v4d b, v4d c) { return _mm256_fmadd_pd(a, b, c); }
/* where mask: b, else a */
static inline v4d vsel(v4d mask, v4d a, v4d b) { return _mm256_blendv_pd(a, b, mask); }

/* Index of a gate among the 15 (crn1998_eval_out.inf order). */
#define GATE(s) ((s) - CRN1998_FIRST_GATE)

/* What a table node gives at the lanes' V: x_inf and the Rush-Larsen decay
 * for this stage of the table's gates, and the current factors. */
typedef struct {
    v4d inf[CRN1998_TABLE_GATES];
    v4d decay[CRN1998_TABLE_GATES];
    v4d factor[CRN1998_TABLE_FACTORS];
} table4;

_Static_assert(CRN1998_LANES == 4 && CRN1998_TABLE_GATES % 4 == 0 &&
                   CRN1998_TABLE_FACTORS == 5,
               "table_at reads the table in blocks of 4 columns");

/* Columns col..col+3 of the four lanes' rows (row[l] + col): a 4 x 4
 * transpose of one load per lane. */
static inline void columns4(const double *const row[CRN1998_LANES], int col, v4d c[4])
{
    const v4d r0 = _mm256_loadu_pd(row[0] + col), r1 = _mm256_loadu_pd(row[1] + col);
    const v4d r2 = _mm256_loadu_pd(row[2] + col), r3 = _mm256_loadu_pd(row[3] + col);
    const v4d t0 = _mm256_unpacklo_pd(r0, r1), t1 = _mm256_unpackhi_pd(r0, r1);
    const v4d t2 = _mm256_unpacklo_pd(r2, r3), t3 = _mm256_unpackhi_pd(r2, r3);
    c[0] = _mm256_permute2f128_pd(t0, t2, 0x20);
    c[1] = _mm256_permute2f128_pd(t1, t3, 0x20);
    c[2] = _mm256_permute2f128_pd(t0, t2, 0x31);
    c[3] = _mm256_permute2f128_pd(t1, t3, 0x31);
}

/* a + (b - a) w of columns col..col+3 (table_gates_at's interpolation). */
static inline void interp4(const double *const a[CRN1998_LANES],
                           const double *const b[CRN1998_LANES], int col, v4d w, v4d out[4])
{
    v4d ca[4], cb[4];
    columns4(a, col, ca);
    columns4(b, col, cb);
    for (int q = 0; q < 4; ++q)
        out[q] = vfma(cb[q] - ca[q], w, ca[q]);
}

/* crn1998_model.c table_gates_at for four lanes: linear interpolation
 * where V is inside the table, the direct formulas (crn1998_table_direct)
 * in the other lanes alone. decay_col is CRN1998_TABLE_DECAY_HALF or
 * _FULL, the column of a stage of h_ms. */
static void table_at(const crn1998_params *p, const crn1998_consts *k, v4d V, double h_ms,
                     int decay_col, table4 *t)
{
    const v4d x = (V - CRN1998_TAU_SCAN_LO_MV) * (1.0 / CRN1998_TABLE_STEP_MV);
    const v4d inside = _mm256_and_pd(_mm256_cmp_pd(x, vset(0.0), _CMP_GE_OQ),
                                     _mm256_cmp_pd(x, vset((double)(k->rate_table_n - 1)),
                                                   _CMP_LT_OQ));
    const v4d xs = _mm256_and_pd(x, inside); /* 0 outside: a valid node */
    const __m128i i = _mm256_cvttpd_epi32(xs);
    const v4d w = xs - _mm256_cvtepi32_pd(i);
    int node[CRN1998_LANES];
    _mm_storeu_si128((__m128i *)node, i);
    const double *a[CRN1998_LANES], *b[CRN1998_LANES];
    for (int l = 0; l < CRN1998_LANES; ++l) {
        a[l] = k->rate_table + (long)node[l] * CRN1998_TABLE_NODE;
        b[l] = a[l] + CRN1998_TABLE_NODE;
    }
    for (int g = 0; g < CRN1998_TABLE_GATES; g += 4) {
        interp4(a, b, CRN1998_TABLE_INF + g, w, &t->inf[g]);
        interp4(a, b, decay_col + g, w, &t->decay[g]);
    }
    /* Factors 0-3, then 1-4 (a block must not read past a node). */
    v4d f[4];
    interp4(a, b, CRN1998_TABLE_FACTOR, w, t->factor);
    interp4(a, b, CRN1998_TABLE_FACTOR + 1, w, f);
    t->factor[4] = f[3];
    const int in_lanes = _mm256_movemask_pd(inside);
    if (in_lanes == (1 << CRN1998_LANES) - 1)
        return;
    for (int l = 0; l < CRN1998_LANES; ++l) {
        if (in_lanes & (1 << l))
            continue;
        double inf[CRN1998_TABLE_GATES], decay[CRN1998_TABLE_GATES];
        double factor[CRN1998_TABLE_FACTORS];
        crn1998_table_direct(p, k, V[l], h_ms, inf, decay, factor);
        for (int g = 0; g < CRN1998_TABLE_GATES; ++g) {
            t->inf[g][l] = inf[g];
            t->decay[g][l] = decay[g];
        }
        for (int q = 0; q < CRN1998_TABLE_FACTORS; ++q)
            t->factor[q][l] = factor[q];
    }
}

/* 1 / (1 + exp(x)) as crn1998_model.c inv_one_plus_exp: 0 above
 * ln(DBL_MAX), 1 below -40; exp's argument is clamped to that range so
 * that libmvec never takes its scalar overflow path (max and min return
 * their second operand for a NaN, so NaN stays NaN, as in the scalar). */
static inline v4d inv_one_plus_exp(v4d x)
{
    const v4d big = vset(0x1.62e42fefa39efp+9);
    const v4d r = 1.0 / (1.0 + vexp(_mm256_min_pd(big, _mm256_max_pd(vset(-40.0), x))));
    return vsel(_mm256_cmp_pd(x, vset(-40.0), _CMP_LT_OQ),
                vsel(_mm256_cmp_pd(x, big, _CMP_GT_OQ), r, vset(0.0)), vset(1.0));
}

/* One evaluation (crn1998_eval_k with the table) for a stage of h_ms: the
 * gates' x_inf and Rush-Larsen decays exp(-h/tau), the derivatives of the
 * other states. */
typedef struct {
    v4d inf[CRN1998_N_GATES];
    v4d decay[CRN1998_N_GATES];
    v4d dydt[CRN1998_N_STATES]; /* V, Nai, Ki, Cai, Ca_up, Ca_rel only */
    v4d dCai_total, dCa_rel_total;
} eval4_out;

/* Stage constants: the decays of the gates with a constant tau (fCa 2 ms,
 * u 8 ms; eqs. 56, 66) for h_ms. */
typedef struct {
    double h_ms;
    int decay_col;
    v4d decay_fCa, decay_u;
} stage4;

static void eval4(const crn1998_params *p, const crn1998_consts *k, const v4d *y,
                  v4d I_stim_pA, v4d I_gap_pA, v4d I_sac_pA, const stage4 *st,
                  eval4_out *out)
{
    const v4d V = y[CRN1998_V];
    const v4d m = y[CRN1998_M], h = y[CRN1998_H], j = y[CRN1998_J];
    const v4d oa = y[CRN1998_OA], oi = y[CRN1998_OI];
    const v4d ua = y[CRN1998_UA], ui = y[CRN1998_UI];
    const v4d xr = y[CRN1998_XR], xs = y[CRN1998_XS];
    const v4d d = y[CRN1998_D], f = y[CRN1998_F], fCa = y[CRN1998_FCA];
    const v4d u = y[CRN1998_U], v = y[CRN1998_VREL], w = y[CRN1998_W];
    const v4d Nai = y[CRN1998_NAI], Ki = y[CRN1998_KI];
    const v4d Cai = y[CRN1998_CAI];
    const v4d Ca_up = y[CRN1998_CA_UP], Ca_rel = y[CRN1998_CA_REL];
    const double Cm = p->Cm_pF;
    const double V_i = k->V_i, V_up = k->V_up, V_rel = k->V_rel;

    /* Eq. 28. */
    const v4d E_Na = k->RTF_mV * vlog(p->Nao / Nai);
    const v4d E_K = k->RTF_mV * vlog(p->Ko / Ki);
    const v4d E_Ca = k->half_RTF_mV * vlog(p->Cao / Cai);

    table4 t;
    table_at(p, k, V, st->h_ms, st->decay_col, &t);
    for (int g = 0; g < CRN1998_TABLE_GATES; ++g) {
        out->inf[GATE(crn1998_table_gates[g])] = t.inf[g];
        out->decay[GATE(crn1998_table_gates[g])] = t.decay[g];
    }
    const v4d d_K1 = t.factor[0], d_Kr = t.factor[1], e_mFV = t.factor[2];
    const v4d d_NaK = t.factor[3], e_gFV = t.factor[4];

    const v4d I_Na = p->g_Na * m * m * m * h * j * (V - E_Na); /* eq. 29 */
    const v4d I_K1 = p->ik1_form == CRN1998_IK1_MALECKAR2009
                         ? p->g_K1 * k->K1_Ko_factor * (V - E_K) /
                               (1.0 + vexp(1.5 * (V - E_K + 3.6) * k->FRT))
                         : p->g_K1 * (V - E_K) / d_K1; /* eq. 35 */
    v4d I_to, I_Kur;
    if (p->kv_form == CRN1998_KV_MALECKAR2009) {
        I_to = p->g_to * oa * oi * (V - E_K);
        I_Kur = p->g_Kur * ua * ui * (V - E_K);
    } else {
        I_to = p->g_to * oa * oa * oa * oi * (V - E_K); /* eq. 36 */
        const v4d g_Kur =
            p->g_Kur_scale * (0.005 + 0.05 / (1.0 + vexp((V - 15.0) / -13.0))); /* eq. 42 */
        I_Kur = g_Kur * ua * ua * ua * ui * (V - E_K); /* eq. 41 */
    }
    const v4d I_Kr = p->g_Kr * xr * (V - E_K) / d_Kr; /* eq. 47 */
    const v4d I_Ks = p->g_Ks * xs * xs * (V - E_K);   /* eq. 50 */

    out->inf[GATE(CRN1998_FCA)] = 1.0 / (1.0 + Cai / 0.00035); /* eq. 56 */
    out->decay[GATE(CRN1998_FCA)] = st->decay_fCa;
    const v4d I_CaL = p->g_CaL * d * f * fCa * (V - p->E_CaL); /* eq. 53 */

    /* INaK, eqs. 57-59. */
    const v4d f_NaK = 1.0 / d_NaK;
    const v4d r_Na = p->Km_Nai_NaK / Nai;
    const v4d I_NaK =
        p->I_NaK_max * f_NaK / (1.0 + r_Na * vsqrt(r_Na)) * p->Ko / k->Ko_plus_Km_NaK;

    /* INaCa, eq. 60. */
    const v4d e_g1FV = e_gFV * e_mFV;
    const v4d I_NaCa =
        p->I_NaCa_max * (e_gFV * Nai * Nai * Nai * p->Cao - e_g1FV * k->Nao3 * Cai) /
        (k->NaCa_den * (1.0 + p->k_sat_NaCa * e_g1FV));

    /* Eqs. 61-63. */
    const v4d I_bNa = p->g_bNa * (V - E_Na);
    const v4d I_bCa = p->g_bCa * (V - E_Ca);
    const v4d I_pCa = p->I_pCa_max * Cai / (0.0005 + Cai);

    /* SR release, eqs. 64-68. */
    const v4d I_rel = p->K_rel * u * u * v * w * (Ca_rel - Cai);
    const v4d Fn = k->Fn_rel * I_rel - k->Fn_F * (0.5 * I_CaL - 0.2 * I_NaCa) * Cm;
    const v4d u_inf = inv_one_plus_exp(-(Fn - 3.4175e-13) / 13.67e-16);
    out->inf[GATE(CRN1998_U)] = u_inf;
    out->decay[GATE(CRN1998_U)] = st->decay_u;
    out->inf[GATE(CRN1998_VREL)] = 1.0 - inv_one_plus_exp(-(Fn - 6.835e-14) / 13.67e-16);
    out->decay[GATE(CRN1998_VREL)] = vexp(-st->h_ms / (1.91 + 2.09 * u_inf));
    /* Eqs. 69-72. */
    const v4d I_tr = (Ca_up - Ca_rel) / p->tau_tr_ms;
    const v4d I_up = p->I_up_max / (1.0 + p->K_up / Cai);
    const v4d I_up_leak = k->leak_I_up * Ca_up / p->Ca_up_max;

    const v4d I_ion = I_Na + I_K1 + I_to + I_Kur + I_Kr + I_Ks + I_CaL + I_pCa + I_NaK +
                      I_NaCa + I_bNa + I_bCa;
    /* Eq. 18, external currents in pA. */
    out->dydt[CRN1998_V] = -I_ion + (I_stim_pA + I_gap_pA - I_sac_pA) / Cm;

    /* Eqs. 21-22 with the SAC's thirds. */
    const double to_mM_per_ms = k->to_mM_per_ms;
    const v4d sac_third_mM_per_ms = I_sac_pA / (3.0 * k->ViF);
    v4d dNai = (-3.0 * I_NaK - 3.0 * I_NaCa - I_bNa - I_Na) * to_mM_per_ms - sac_third_mM_per_ms;
    v4d dKi = (2.0 * I_NaK - (I_K1 + I_to + I_Kur + I_Kr + I_Ks)) * to_mM_per_ms -
              sac_third_mM_per_ms;
    if (p->stim_carries_K)
        dKi += I_stim_pA / k->ViF;
    if (p->clamp_Nai_Ki)
        dNai = dKi = vset(0.0);
    out->dydt[CRN1998_NAI] = dNai;
    out->dydt[CRN1998_KI] = dKi;

    /* Eqs. 23-27, 73-75. */
    const v4d B1 = (2.0 * I_NaCa - (I_pCa + I_CaL + I_bCa)) * to_mM_per_ms * 0.5 +
                   (V_up * (I_up_leak - I_up) + I_rel * V_rel) / V_i -
                   0.5 * sac_third_mM_per_ms;
    const v4d cT = Cai + p->Km_TRPN, cC = Cai + p->Km_CMDN;
    const v4d B2 = 1.0 + k->TRPN_Km / (cT * cT) + k->CMDN_Km / (cC * cC);
    out->dydt[CRN1998_CAI] = B1 / B2;
    out->dCai_total = B1;
    out->dydt[CRN1998_CA_UP] = I_up - (I_up_leak + I_tr * V_rel / V_up);
    const v4d cQ = Ca_rel + p->Km_CSQN;
    out->dydt[CRN1998_CA_REL] = (I_tr - I_rel) / (1.0 + k->CSQN_Km / (cQ * cQ));
    out->dCa_rel_total = I_tr - I_rel;
}

/* Myoplasmic total Ca2+ (eqs. 73-74) and its slope, as cyto_ca_total. */
static inline v4d cyto_ca_total(const crn1998_params *p, const crn1998_consts *k, v4d c,
                                v4d *dtot_dc)
{
    const v4d cT = c + p->Km_TRPN, cC = c + p->Km_CMDN;
    *dtot_dc = 1.0 + k->TRPN_Km / (cT * cT) + k->CMDN_Km / (cC * cC);
    return c + p->TRPN_max * c / cT + p->CMDN_max * c / cC;
}

/* JSR total Ca2+ (eq. 75) and its slope, as jsr_ca_total. */
static inline v4d jsr_ca_total(const crn1998_params *p, const crn1998_consts *k, v4d c,
                               v4d *dtot_dc)
{
    const v4d cQ = c + p->Km_CSQN;
    *dtot_dc = 1.0 + k->CSQN_Km / (cQ * cQ);
    return c + p->CSQN_max * c / cQ;
}

/* Newton steps of advance() (CRN_NEWTON_STEPS in crn1998_model.c). */
#define NEWTON_STEPS 2

/* advance() with Rush-Larsen gates: y1 = y0 advanced by h_ms with the
 * rates o; y1 may be y0. */
static void advance4(const crn1998_params *p, const crn1998_consts *k, const v4d *y0, v4d *y1,
                     const eval4_out *o, double h_ms)
{
    const v4d hv = vset(h_ms);
    for (int g = 0; g < CRN1998_N_GATES; ++g) {
        const v4d inf = o->inf[g];
        y1[CRN1998_FIRST_GATE + g] = vfma(y0[CRN1998_FIRST_GATE + g] - inf, o->decay[g], inf);
    }
    y1[CRN1998_V] = vfma(hv, o->dydt[CRN1998_V], y0[CRN1998_V]);
    y1[CRN1998_NAI] = vfma(hv, o->dydt[CRN1998_NAI], y0[CRN1998_NAI]);
    y1[CRN1998_KI] = vfma(hv, o->dydt[CRN1998_KI], y0[CRN1998_KI]);
    y1[CRN1998_CA_UP] = vfma(hv, o->dydt[CRN1998_CA_UP], y0[CRN1998_CA_UP]);
    if (!p->step_ca_totals) {
        y1[CRN1998_CAI] = vfma(hv, o->dydt[CRN1998_CAI], y0[CRN1998_CAI]);
        y1[CRN1998_CA_REL] = vfma(hv, o->dydt[CRN1998_CA_REL], y0[CRN1998_CA_REL]);
        return;
    }
    v4d slope, x;
    const v4d cai_total = vfma(hv, o->dCai_total, cyto_ca_total(p, k, y0[CRN1998_CAI], &slope));
    x = vfma(hv, o->dydt[CRN1998_CAI], y0[CRN1998_CAI]);
    for (int it = 0; it < NEWTON_STEPS; ++it) {
        const v4d f = cyto_ca_total(p, k, x, &slope) - cai_total;
        x -= f / slope;
    }
    y1[CRN1998_CAI] = x;
    const v4d rel_total =
        vfma(hv, o->dCa_rel_total, jsr_ca_total(p, k, y0[CRN1998_CA_REL], &slope));
    x = vfma(hv, o->dydt[CRN1998_CA_REL], y0[CRN1998_CA_REL]);
    for (int it = 0; it < NEWTON_STEPS; ++it) {
        const v4d f = jsr_ca_total(p, k, x, &slope) - rel_total;
        x -= f / slope;
    }
    y1[CRN1998_CA_REL] = x;
}

void crn1998_step4_rl2_table(const crn1998_params *p, const crn1998_consts *k,
                             double *const y[CRN1998_N_STATES], size_t at, double dt_ms,
                             const double I_stim_pA[CRN1998_LANES],
                             const double I_gap_pA[CRN1998_LANES],
                             const double I_sac_pA[CRN1998_LANES],
                             double dVdt_mV_per_ms[CRN1998_LANES])
{
    v4d y0[CRN1998_N_STATES], ym[CRN1998_N_STATES];
    for (int s = 0; s < CRN1998_N_STATES; ++s)
        y0[s] = _mm256_loadu_pd(y[s] + at);
    const v4d I_stim = _mm256_loadu_pd(I_stim_pA), I_gap = _mm256_loadu_pd(I_gap_pA);
    const v4d I_sac = _mm256_loadu_pd(I_sac_pA);
    /* exp(-h/tau) of fCa and u for both stages, as advance() forms them. */
    const double h_half = 0.5 * dt_ms;
    const v4d e = vexp(_mm256_setr_pd(-h_half / 2.0, -h_half / 8.0, -dt_ms / 2.0, -dt_ms / 8.0));
    const stage4 half = {h_half, CRN1998_TABLE_DECAY_HALF, vset(e[0]), vset(e[1])};
    const stage4 full = {dt_ms, CRN1998_TABLE_DECAY_FULL, vset(e[2]), vset(e[3])};

    /* rl2 (crn1998_step_k): half a step with the rates at y, then the
     * whole step from y with the rates at the half step. */
    eval4_out o;
    eval4(p, k, y0, I_stim, I_gap, I_sac, &half, &o);
    _mm256_storeu_pd(dVdt_mV_per_ms, o.dydt[CRN1998_V]);
    advance4(p, k, y0, ym, &o, h_half);
    eval4(p, k, ym, I_stim, I_gap, I_sac, &full, &o);
    advance4(p, k, y0, y0, &o, dt_ms);
    for (int s = 0; s < CRN1998_N_STATES; ++s)
        _mm256_storeu_pd(y[s] + at, y0[s]);
}

#endif /* CRN1998_SIMD */
