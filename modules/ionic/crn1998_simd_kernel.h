/*
 * crn1998_simd_kernel.h — the body of the vector rl2 table step, included
 * by crn1998_simd.c once per instruction set (not a header of its own:
 * no include guard). The includer defines, for vectors of KL lanes:
 *
 *   vd, vm          vector of KL doubles, and the mask of a comparison
 *   K(name)         name with the width's suffix (functions of the body)
 *   K_STEP          the public step's name
 *   vset(x), vload(p), vstore(p, v), vexp, vlog, vsqrt, vfma(a, b, c),
 *   vmin, vmax, vlt(a, b), vge, vgt, veq (masks), vmask_and(a, b),
 *   vmask_bits(m) (bit l: lane l), vsel(m, a, b) (where m: b, else a),
 *   vkeep(m, x) (where m: x, else +0), vnodes(x, node) (truncate x >= 0 to
 *   int into node[KL], return it as doubles), columns4(row, col, c) (c[q]
 *   lane l = row[l][col + q], q < 4)
 *
 * and the body undefines them all at its end.
 *
 * The arithmetic is crn1998_eval_k's and advance()'s (crn1998_model.c),
 * expression by expression and in C's evaluation order, on vectors whose
 * lanes are cells: -ffp-contract=off (ISO C) keeps every a * b + c of that
 * code two roundings, as in the scalar build. What differs from the scalar
 * step (crn1998_simd.h): explicit FMA in the table interpolation
 * a + (b - a) w and in the Rush-Larsen and forward-Euler updates;
 * libmvec's exp and log in place of libm's; divisions by constants as
 * multiplications by their reciprocals (crn1998_simd_consts, or literal
 * ones folded by the compiler); a / (1 + b / c) as a c / (c + b) and
 * sums of fractions over one shared reciprocal; one exp for u_inf and
 * v_inf (K(release_gates)) and a polynomial for v's decay
 * (K(exp_small)); E_Na, E_K and INaK's
 * Nai term once per step when Nai and Ki are clamped (the second stage's
 * Nai and Ki are the first's, so that is bit-identical), or taken from
 * crn1998_simd_cache_ions for the Nai and Ki it was given (the same
 * bits). The source of each formula is at its scalar twin.
 */

/* Gate index (crn1998_eval_out.inf order) of the table's gate g: the
 * table holds m..f (contiguous) and then w (crn1998_table_gates; a wrong
 * map would fail every comparison with the scalar step). */
_Static_assert(CRN1998_TABLE_GATES == CRN1998_F - CRN1998_M + 2, "table gates m..f, w");
#define TABLE_GATE(g) ((g) < CRN1998_TABLE_GATES - 1 ? GATE(CRN1998_M) + (g) : GATE(CRN1998_W))

/* a + (b - a) w of columns col..col+3 (table_gates_at's interpolation). */
static inline void K(interp4)(const double *const a[KL], const double *const b[KL], int col,
                              vd w, vd out[4])
{
    vd ca[4], cb[4];
    columns4(a, col, ca);
    columns4(b, col, cb);
    for (int q = 0; q < 4; ++q)
        out[q] = vfma(cb[q] - ca[q], w, ca[q]);
}

/* crn1998_model.c table_gates_at for KL lanes: linear interpolation
 * where V is inside the table, the direct formulas (crn1998_table_direct)
 * in the other lanes alone. decay_col is CRN1998_TABLE_DECAY_HALF or
 * _FULL, the column of a stage of h_ms. x_inf and the Rush-Larsen decay
 * of the table's gates go straight to their places among the 15 gates
 * (inf, decay), the current factors to factor. */
static void K(table_at)(const crn1998_params *p, const crn1998_consts *k, vd V, double h_ms,
                        int decay_col, vd *inf_out, vd *decay_out,
                        vd factor_out[CRN1998_TABLE_FACTORS])
{
    const vd x = (V - CRN1998_TAU_SCAN_LO_MV) * (1.0 / CRN1998_TABLE_STEP_MV);
    const vm inside =
        vmask_and(vge(x, vset(0.0)), vlt(x, vset((double)(k->rate_table_n - 1))));
    const vd xs = vkeep(inside, x); /* 0 outside: a valid node */
    int node[KL];
    const vd w = xs - vnodes(xs, node);
    const double *a[KL], *b[KL];
    for (int l = 0; l < KL; ++l) {
        a[l] = k->rate_table + (long)node[l] * CRN1998_TABLE_NODE;
        b[l] = a[l] + CRN1998_TABLE_NODE;
    }
    for (int g = 0; g < CRN1998_TABLE_GATES; g += 4) {
        vd q[4];
        K(interp4)(a, b, CRN1998_TABLE_INF + g, w, q);
        for (int i = 0; i < 4; ++i)
            inf_out[TABLE_GATE(g + i)] = q[i];
        K(interp4)(a, b, decay_col + g, w, q);
        for (int i = 0; i < 4; ++i)
            decay_out[TABLE_GATE(g + i)] = q[i];
    }
    /* Factors 0-3, then 1-4 (a block must not read past a node). */
    vd f[4];
    K(interp4)(a, b, CRN1998_TABLE_FACTOR, w, factor_out);
    K(interp4)(a, b, CRN1998_TABLE_FACTOR + 1, w, f);
    factor_out[4] = f[3];
    const int in_lanes = vmask_bits(inside);
    if (in_lanes == (1 << KL) - 1)
        return;
    for (int l = 0; l < KL; ++l) {
        if (in_lanes & (1 << l))
            continue;
        double inf[CRN1998_TABLE_GATES], decay[CRN1998_TABLE_GATES];
        double factor[CRN1998_TABLE_FACTORS];
        crn1998_table_direct(p, k, V[l], h_ms, inf, decay, factor);
        for (int g = 0; g < CRN1998_TABLE_GATES; ++g) {
            inf_out[TABLE_GATE(g)][l] = inf[g];
            decay_out[TABLE_GATE(g)][l] = decay[g];
        }
        for (int q = 0; q < CRN1998_TABLE_FACTORS; ++q)
            factor_out[q][l] = factor[q];
    }
}

/* u_inf and v_inf of the SR release (eqs. 66-67): 1 / (1 + exp(x_u)) and
 * 1 - 1 / (1 + exp(x_v)), x_u = -(Fn - 3.4175e-13) / 13.67e-16 and x_v =
 * -(Fn - 6.835e-14) / 13.67e-16, each as crn1998_model.c inv_one_plus_exp
 * takes it (0 above ln(DBL_MAX), 1 below -40), over one exp: x_u = x_v +
 * 200 (the constants' difference), so exp(x_u) = exp(x_v) e^200
 * (c->exp_release_shift). exp(x_v) is taken on [-240, ln(DBL_MAX)], which
 * covers both; above x_v = 509.8 the product is +inf and 1 / (1 + inf) =
 * 0, what the clamp gives anyway. The clamp keeps libmvec off its scalar
 * overflow path (max and min return their second operand for a NaN, so
 * NaN stays NaN, as in the scalar). */
static inline void K(release_gates)(const crn1998_simd_consts *c, vd Fn, vd *u_inf, vd *v_inf)
{
    const vd big = vset(0x1.62e42fefa39efp+9), lo = vset(-40.0);
    const vd x_u = (Fn - 3.4175e-13) * (-1.0 / 13.67e-16);
    const vd x_v = (Fn - 6.835e-14) * (-1.0 / 13.67e-16);
    const vd e_v = vexp(vmin(big, vmax(vset(-240.0), x_v)));
    const vd r_u = 1.0 / (1.0 + e_v * c->exp_release_shift), r_v = 1.0 / (1.0 + e_v);
    *u_inf = vsel(vlt(x_u, lo), vsel(vgt(x_u, big), r_u, vset(0.0)), vset(1.0));
    *v_inf = 1.0 - vsel(vlt(x_v, lo), vsel(vgt(x_v, big), r_v, vset(0.0)), vset(1.0));
}

/* exp(x) for |x| <= EXP_SMALL_MAX: its Taylor polynomial of degree 9 by
 * Horner with FMA; the remainder, below |x|^10 / 10! = 2.9e-21 there, is
 * far under an ulp, so the result is exp(x) to rounding (a few ulp, as
 * libmvec's 4). */
#define EXP_SMALL_MAX 0.04
static inline vd K(exp_small)(vd x)
{
    vd e = vset(1.0 / 362880.0);
    e = vfma(e, x, vset(1.0 / 40320.0));
    e = vfma(e, x, vset(1.0 / 5040.0));
    e = vfma(e, x, vset(1.0 / 720.0));
    e = vfma(e, x, vset(1.0 / 120.0));
    e = vfma(e, x, vset(1.0 / 24.0));
    e = vfma(e, x, vset(1.0 / 6.0));
    e = vfma(e, x, vset(0.5));
    e = vfma(e, x, vset(1.0));
    return vfma(e, x, vset(1.0));
}

/* One evaluation (crn1998_eval_k with the table) for a stage of h_ms: the
 * gates' x_inf and Rush-Larsen decays exp(-h/tau), the derivatives of the
 * other states. */
typedef struct {
    vd inf[CRN1998_N_GATES];
    vd decay[CRN1998_N_GATES];
    vd dydt[CRN1998_N_STATES]; /* V, Nai, Ki, Cai, Ca_up, Ca_rel only */
    vd dCai_total, dCa_rel_total;
} K(eval_out);

/* The terms of an evaluation that depend on Nai and Ki only: E_Na, E_K
 * (eq. 28) and INaK's 1 + (Km_Nai / Nai)^1.5 (eq. 57); once per step
 * when they are clamped. */
typedef struct {
    vd E_Na, E_K, NaK_Nai;
} K(ion_terms);

static inline void K(ion_terms_at)(const crn1998_params *p, const crn1998_consts *k, vd Nai,
                                   vd Ki, K(ion_terms) *e)
{
    e->E_Na = k->RTF_mV * vlog(p->Nao / Nai);
    e->E_K = k->RTF_mV * vlog(p->Ko / Ki);
    const vd r_Na = p->Km_Nai_NaK / Nai;
    e->NaK_Nai = 1.0 + r_Na * vsqrt(r_Na);
}

/* crn1998_simd_cache_ions for this width: the terms in every lane, lane 0
 * kept (lanes are independent, so any lane holding these Nai and Ki gets
 * these bits). */
static void K(cache_ions)(crn1998_simd_consts *c, double Nai_mM, double Ki_mM)
{
    K(ion_terms) e;
    K(ion_terms_at)(c->p, c->k, vset(Nai_mM), vset(Ki_mM), &e);
    c->ion_Nai = Nai_mM;
    c->ion_Ki = Ki_mM;
    c->ion_E_Na = e.E_Na[0];
    c->ion_E_K = e.E_K[0];
    c->ion_NaK_Nai = e.NaK_Nai[0];
    c->ion_lanes = KL;
}

/* Stage: h_ms, its table decay column, and which decays of fCa and u
 * (crn1998_simd_consts, 0 half step, 1 whole). */
typedef struct {
    double h_ms;
    int decay_col, which;
} K(stage);

/* ion: the Nai/Ki terms at y (clamped), or NULL to compute them here. */
static void K(eval)(const crn1998_simd_consts *c, const vd *y, vd I_stim_pA, vd I_gap_pA,
                    vd I_sac_pA, const K(stage) *st, const K(ion_terms) *ion,
                    K(eval_out) *out)
{
    const crn1998_params *p = c->p;
    const crn1998_consts *k = c->k;
    const vd V = y[CRN1998_V];
    const vd m = y[CRN1998_M], h = y[CRN1998_H], j = y[CRN1998_J];
    const vd oa = y[CRN1998_OA], oi = y[CRN1998_OI];
    const vd ua = y[CRN1998_UA], ui = y[CRN1998_UI];
    const vd xr = y[CRN1998_XR], xs = y[CRN1998_XS];
    const vd d = y[CRN1998_D], f = y[CRN1998_F], fCa = y[CRN1998_FCA];
    const vd u = y[CRN1998_U], v = y[CRN1998_VREL], w = y[CRN1998_W];
    const vd Nai = y[CRN1998_NAI];
    const vd Cai = y[CRN1998_CAI];
    const vd Ca_up = y[CRN1998_CA_UP], Ca_rel = y[CRN1998_CA_REL];
    const double V_up = k->V_up, V_rel = k->V_rel;

    K(ion_terms) own;
    if (!ion) {
        K(ion_terms_at)(p, k, Nai, y[CRN1998_KI], &own);
        ion = &own;
    }
    const vd E_Na = ion->E_Na, E_K = ion->E_K;
    const vd E_Ca = k->half_RTF_mV * vlog(p->Cao / Cai); /* eq. 28 */

    vd factor[CRN1998_TABLE_FACTORS];
    K(table_at)(p, k, V, st->h_ms, st->decay_col, out->inf, out->decay, factor);
    const vd d_K1 = factor[0], d_Kr = factor[1], e_mFV = factor[2];
    const vd d_NaK = factor[3], e_gFV = factor[4];

    const vd I_Na = p->g_Na * m * m * m * h * j * (V - E_Na); /* eq. 29 */
    const vd I_K1 = p->ik1_form == CRN1998_IK1_MALECKAR2009
                        ? p->g_K1 * k->K1_Ko_factor * (V - E_K) /
                              (1.0 + vexp(1.5 * (V - E_K + 3.6) * k->FRT))
                        : p->g_K1 * (V - E_K) / d_K1; /* eq. 35 */
    vd I_to, I_Kur;
    if (p->kv_form == CRN1998_KV_MALECKAR2009) {
        I_to = p->g_to * oa * oi * (V - E_K);
        I_Kur = p->g_Kur * ua * ui * (V - E_K);
    } else {
        I_to = p->g_to * oa * oa * oa * oi * (V - E_K); /* eq. 36 */
        const vd g_Kur = p->g_Kur_scale *
                         (0.005 + 0.05 / (1.0 + vexp((V - 15.0) * (1.0 / -13.0)))); /* eq. 42 */
        I_Kur = g_Kur * ua * ua * ua * ui * (V - E_K); /* eq. 41 */
    }
    const vd I_Kr = p->g_Kr * xr * (V - E_K) / d_Kr; /* eq. 47 */
    const vd I_Ks = p->g_Ks * xs * xs * (V - E_K);   /* eq. 50 */

    out->inf[GATE(CRN1998_FCA)] = 0.00035 / (0.00035 + Cai); /* eq. 56 */
    out->decay[GATE(CRN1998_FCA)] = vset(c->decay_fCa[st->which]);
    const vd I_CaL = p->g_CaL * d * f * fCa * (V - p->E_CaL); /* eq. 53 */

    /* INaK, eqs. 57-59: I_NaK_max Ko / (Ko + Km_Ko) / (d_NaK (1 + r^1.5)). */
    const vd I_NaK = c->NaK_scale / (d_NaK * ion->NaK_Nai);

    /* INaCa, eq. 60. */
    const vd e_g1FV = e_gFV * e_mFV;
    const vd I_NaCa = c->NaCa_scale *
                      (e_gFV * Nai * Nai * Nai * p->Cao - e_g1FV * k->Nao3 * Cai) /
                      (1.0 + p->k_sat_NaCa * e_g1FV);

    /* Eqs. 61-63. */
    const vd I_bNa = p->g_bNa * (V - E_Na);
    const vd I_bCa = p->g_bCa * (V - E_Ca);
    const vd I_pCa = p->I_pCa_max * Cai / (0.0005 + Cai);

    /* SR release, eqs. 64-68. */
    const vd I_rel = p->K_rel * u * u * v * w * (Ca_rel - Cai);
    const vd Fn = k->Fn_rel * I_rel - k->Fn_F * (0.5 * I_CaL - 0.2 * I_NaCa) * p->Cm_pF;
    vd u_inf, v_inf;
    K(release_gates)(c, Fn, &u_inf, &v_inf);
    out->inf[GATE(CRN1998_U)] = u_inf;
    out->decay[GATE(CRN1998_U)] = vset(c->decay_u[st->which]);
    out->inf[GATE(CRN1998_VREL)] = v_inf;
    /* tau_v = 1.91 + 2.09 u_inf >= 1.91 ms (u_inf in [0, 1]), so the
     * exponent is in [-h / 1.91, 0]: the polynomial for every h up to
     * 0.076 ms (rl2 refuses dt above 0.07 ms for these cells) */
    const vd x_v = -st->h_ms / (1.91 + 2.09 * u_inf);
    out->decay[GATE(CRN1998_VREL)] =
        st->h_ms <= EXP_SMALL_MAX * 1.91 ? K(exp_small)(x_v) : vexp(x_v);
    /* Eqs. 69-72. */
    const vd I_tr = (Ca_up - Ca_rel) * c->inv_tau_tr;
    const vd I_up = p->I_up_max * Cai / (Cai + p->K_up);
    const vd I_up_leak = c->leak_per_Ca_up_max * Ca_up;

    const vd I_ion = I_Na + I_K1 + I_to + I_Kur + I_Kr + I_Ks + I_CaL + I_pCa + I_NaK +
                     I_NaCa + I_bNa + I_bCa;
    /* Eq. 18, external currents in pA. */
    out->dydt[CRN1998_V] = -I_ion + (I_stim_pA + I_gap_pA - I_sac_pA) * c->inv_Cm;

    /* Eqs. 21-22 with the SAC's thirds. */
    const double to_mM_per_ms = k->to_mM_per_ms;
    const vd sac_third_mM_per_ms = I_sac_pA * c->inv_3ViF;
    if (p->clamp_Nai_Ki) {
        out->dydt[CRN1998_NAI] = out->dydt[CRN1998_KI] = vset(0.0);
    } else {
        out->dydt[CRN1998_NAI] = (-3.0 * I_NaK - 3.0 * I_NaCa - I_bNa - I_Na) * to_mM_per_ms -
                                 sac_third_mM_per_ms;
        vd dKi = (2.0 * I_NaK - (I_K1 + I_to + I_Kur + I_Kr + I_Ks)) * to_mM_per_ms -
                 sac_third_mM_per_ms;
        if (p->stim_carries_K)
            dKi += I_stim_pA * c->inv_ViF;
        out->dydt[CRN1998_KI] = dKi;
    }

    /* Eqs. 23-27, 73-75; the buffers' 1 / (c + Km) over one division. */
    const vd B1 = (2.0 * I_NaCa - (I_pCa + I_CaL + I_bCa)) * to_mM_per_ms * 0.5 +
                  (V_up * (I_up_leak - I_up) + I_rel * V_rel) * c->inv_V_i -
                  0.5 * sac_third_mM_per_ms;
    const vd cT = Cai + p->Km_TRPN, cC = Cai + p->Km_CMDN;
    const vd r = 1.0 / (cT * cC), rT = cC * r, rC = cT * r;
    const vd B2 = 1.0 + k->TRPN_Km * rT * rT + k->CMDN_Km * rC * rC;
    out->dydt[CRN1998_CAI] = B1 / B2;
    out->dCai_total = B1;
    out->dydt[CRN1998_CA_UP] = I_up - (I_up_leak + I_tr * c->V_rel_per_V_up);
    const vd cQ = Ca_rel + p->Km_CSQN, cQ2 = cQ * cQ;
    out->dydt[CRN1998_CA_REL] = (I_tr - I_rel) * cQ2 / (cQ2 + k->CSQN_Km);
    out->dCa_rel_total = I_tr - I_rel;
}

/* Myoplasmic total Ca2+ (eqs. 73-74) and its slope, as cyto_ca_total,
 * both buffers over one division. */
static inline vd K(cyto_ca_total)(const crn1998_params *p, const crn1998_consts *k, vd c,
                                  vd *dtot_dc)
{
    const vd cT = c + p->Km_TRPN, cC = c + p->Km_CMDN;
    const vd r = 1.0 / (cT * cC), rT = cC * r, rC = cT * r;
    *dtot_dc = 1.0 + k->TRPN_Km * rT * rT + k->CMDN_Km * rC * rC;
    return c + p->TRPN_max * c * rT + p->CMDN_max * c * rC;
}

/* JSR total Ca2+ (eq. 75) and its slope, as jsr_ca_total. */
static inline vd K(jsr_ca_total)(const crn1998_params *p, const crn1998_consts *k, vd c,
                                 vd *dtot_dc)
{
    const vd rQ = 1.0 / (c + p->Km_CSQN);
    *dtot_dc = 1.0 + k->CSQN_Km * rQ * rQ;
    return c + p->CSQN_max * c * rQ;
}

/* advance() with Rush-Larsen gates: y1 = y0 advanced by h_ms with the
 * rates o; y1 may be y0. */
static void K(advance)(const crn1998_params *p, const crn1998_consts *k, const vd *y0, vd *y1,
                       const K(eval_out) *o, double h_ms)
{
    const vd hv = vset(h_ms);
    for (int g = 0; g < CRN1998_N_GATES; ++g) {
        const vd inf = o->inf[g];
        y1[CRN1998_FIRST_GATE + g] = vfma(y0[CRN1998_FIRST_GATE + g] - inf, o->decay[g], inf);
    }
    y1[CRN1998_V] = vfma(hv, o->dydt[CRN1998_V], y0[CRN1998_V]);
    if (!p->clamp_Nai_Ki) {
        y1[CRN1998_NAI] = vfma(hv, o->dydt[CRN1998_NAI], y0[CRN1998_NAI]);
        y1[CRN1998_KI] = vfma(hv, o->dydt[CRN1998_KI], y0[CRN1998_KI]);
    } else {
        y1[CRN1998_NAI] = y0[CRN1998_NAI];
        y1[CRN1998_KI] = y0[CRN1998_KI];
    }
    y1[CRN1998_CA_UP] = vfma(hv, o->dydt[CRN1998_CA_UP], y0[CRN1998_CA_UP]);
    if (!p->step_ca_totals) {
        y1[CRN1998_CAI] = vfma(hv, o->dydt[CRN1998_CAI], y0[CRN1998_CAI]);
        y1[CRN1998_CA_REL] = vfma(hv, o->dydt[CRN1998_CA_REL], y0[CRN1998_CA_REL]);
        return;
    }
    vd slope, x;
    const vd cai_total =
        vfma(hv, o->dCai_total, K(cyto_ca_total)(p, k, y0[CRN1998_CAI], &slope));
    x = vfma(hv, o->dydt[CRN1998_CAI], y0[CRN1998_CAI]);
    for (int it = 0; it < NEWTON_STEPS; ++it) {
        const vd f = K(cyto_ca_total)(p, k, x, &slope) - cai_total;
        x -= f / slope;
    }
    y1[CRN1998_CAI] = x;
    const vd rel_total =
        vfma(hv, o->dCa_rel_total, K(jsr_ca_total)(p, k, y0[CRN1998_CA_REL], &slope));
    x = vfma(hv, o->dydt[CRN1998_CA_REL], y0[CRN1998_CA_REL]);
    for (int it = 0; it < NEWTON_STEPS; ++it) {
        const vd f = K(jsr_ca_total)(p, k, x, &slope) - rel_total;
        x -= f / slope;
    }
    y1[CRN1998_CA_REL] = x;
}

void K_STEP(const crn1998_simd_consts *c, double *const y[CRN1998_N_STATES], size_t at,
            const double *I_stim_pA, const double *I_gap_pA, const double *I_sac_pA,
            double *dVdt_mV_per_ms)
{
    const crn1998_params *p = c->p;
    const crn1998_consts *k = c->k;
    const double dt_ms = c->dt_ms, h_half = 0.5 * dt_ms;
    vd y0[CRN1998_N_STATES], ym[CRN1998_N_STATES];
    for (int s = 0; s < CRN1998_N_STATES; ++s)
        y0[s] = vload(y[s] + at);
    const vd I_stim = vload(I_stim_pA), I_gap = vload(I_gap_pA), I_sac = vload(I_sac_pA);
    const K(stage) half = {h_half, CRN1998_TABLE_DECAY_HALF, 0};
    const K(stage) full = {dt_ms, CRN1998_TABLE_DECAY_FULL, 1};
    /* Clamped Nai and Ki: the half step keeps them (advance copies them),
     * so both stages share one set of their terms, which are c's when
     * every lane holds the cached Nai and Ki. */
    K(ion_terms) ion;
    const K(ion_terms) *clamped = NULL;
    if (p->clamp_Nai_Ki) {
        const vm same = vmask_and(veq(y0[CRN1998_NAI], vset(c->ion_Nai)),
                                  veq(y0[CRN1998_KI], vset(c->ion_Ki)));
        if (c->ion_lanes == KL && vmask_bits(same) == (1 << KL) - 1) {
            ion.E_Na = vset(c->ion_E_Na);
            ion.E_K = vset(c->ion_E_K);
            ion.NaK_Nai = vset(c->ion_NaK_Nai);
        } else {
            K(ion_terms_at)(p, k, y0[CRN1998_NAI], y0[CRN1998_KI], &ion);
        }
        clamped = &ion;
    }

    /* rl2 (crn1998_step_k): half a step with the rates at y, then the
     * whole step from y with the rates at the half step. */
    K(eval_out) o;
    K(eval)(c, y0, I_stim, I_gap, I_sac, &half, clamped, &o);
    vstore(dVdt_mV_per_ms, o.dydt[CRN1998_V]);
    K(advance)(p, k, y0, ym, &o, h_half);
    K(eval)(c, ym, I_stim, I_gap, I_sac, &full, clamped, &o);
    K(advance)(p, k, y0, y0, &o, dt_ms);
    for (int s = 0; s < CRN1998_N_STATES; ++s)
        vstore(y[s] + at, y0[s]);
}

/* The includer's names, so that the next width can define its own. */
#undef KL
#undef vd
#undef vm
#undef K
#undef K_STEP
#undef vset
#undef vload
#undef vstore
#undef vexp
#undef vlog
#undef vsqrt
#undef vfma
#undef vmin
#undef vmax
#undef vlt
#undef vge
#undef vgt
#undef veq
#undef vmask_and
#undef vmask_bits
#undef vsel
#undef vkeep
#undef vnodes
#undef columns4
#undef TABLE_GATE
#undef EXP_SMALL_MAX
