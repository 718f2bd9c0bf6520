/*
 * courtemanche1998.c — cardem ionic module: Courtemanche, Ramirez & Nattel
 * 1998 human atrial cell model (21 states) on a population of cells.
 *
 * The equations and the per-cell Rush-Larsen / forward-Euler step live in
 * crn1998_model.c (shared with tests/ionic/test_crn1998_reference.c, which
 * measures the step against a GSL reference); the module-ABI operations
 * (fields, structure-of-arrays state, parallel stepping) are shared with
 * colman2013 in crn_family_module.c. This file holds only the parameter
 * table and its mapping. Documentation: docs/models/courtemanche1998.md.
 */
#include "crn_family_module.h"

/* Measured V_max overestimate of the step per ms of dt (0.85 mV at 0.01,
 * 1.74 at 0.02, 4.4 at 0.05 ms; docs/models/courtemanche1998.md). */
#define CRN_VMAX_ERROR_MV_PER_MS 87.0

/* Time stepping (docs/performance.md, "Default: rl2 at dt 0.02 ms"): at
 * dt 0.02 ms rl2 with the rate table has 18-37x smaller APD90 and 16-25x
 * smaller V_max errors than the published Rush-Larsen step at the same dt,
 * for about the same scalar cost, and it is the step that runs 8 cells per
 * AVX-512 vector. `scheme: rush_larsen, rates: direct` is the published
 * scheme (module 1.x's default), bit-identical to it. */
#define SCHEME_DEFAULT CRN1998_SCHEME_RL2
#define RATES_DEFAULT 1.0 /* table: x_inf within 1.7e-6, tau within 1.4e-5 */

/* ------------------------------------------------------------------ */
/* Parameters                                                          */
/* ------------------------------------------------------------------ */

/** Position of each parameter in the table (and in ctx->params). */
enum {
    P_CM_PF = 0,
    P_V_CELL_UM3,
    P_G_NA,
    P_G_K1,
    P_G_TO,
    P_G_KUR_SCALE,
    P_G_KR,
    P_G_KS,
    P_G_CAL,
    P_G_BNA,
    P_G_BCA,
    P_I_NAK_MAX,
    P_I_NACA_MAX,
    P_I_PCA_MAX,
    P_I_UP_MAX,
    P_K_REL,
    P_NAO,
    P_KO,
    P_CAO,
    P_T_K,
    P_STIM_CARRIES_K,
    P_CLAMP_NAI_KI,
    P_SCHEME,
    P_RATES,
    P_SIMD,
    P_TROPONIN,
    P_CA_STEP,
    P_COUNT
};

/* Conductance ranges are [0, 10 x default]: wide enough for remodelling
 * sets (the largest factor in use is x2.06) and block, narrow enough to
 * catch a unit slip (nS vs nS/pF is a factor 100). */
static const cardem_param_decl crn_params[P_COUNT] = {
    [P_CM_PF] = {"Cm_pF", CARDEM_PARAM_REAL, 100.0, "pF", 1.0, 1000.0,
                 "membrane capacitance (Table 1); converts the pA fields to pA/pF",
                 NULL},
    [P_V_CELL_UM3] = {"V_cell_um3", CARDEM_PARAM_REAL, 20100.0, "um^3", 1000.0,
                      200000.0,
                      "cell volume (Table 1); V_i, V_up, V_rel are 0.68, 0.0552, "
                      "0.0048 of it",
                      NULL},
    [P_G_NA] = {"g_Na", CARDEM_PARAM_REAL, 7.8, "nS/pF", 0.0, 78.0,
                "maximal INa conductance (Table 1)", NULL},
    [P_G_K1] = {"g_K1", CARDEM_PARAM_REAL, 0.09, "nS/pF", 0.0, 0.9,
                "maximal IK1 conductance (Table 1)", NULL},
    [P_G_TO] = {"g_to", CARDEM_PARAM_REAL, 0.1652, "nS/pF", 0.0, 1.652,
                "maximal Ito conductance (Table 1)", NULL},
    [P_G_KUR_SCALE] = {"g_Kur_scale", CARDEM_PARAM_REAL, 1.0, "1", 0.0, 10.0,
                       "factor on g_Kur(V) = 0.005 + 0.05/(1+exp(-(V-15)/13)) "
                       "nS/pF (eq. 42)",
                       NULL},
    [P_G_KR] = {"g_Kr", CARDEM_PARAM_REAL, 0.029411765, "nS/pF", 0.0, 0.29411765,
                "maximal IKr conductance (CellML digits; paper 0.0294)", NULL},
    [P_G_KS] = {"g_Ks", CARDEM_PARAM_REAL, 0.12941176, "nS/pF", 0.0, 1.2941176,
                "maximal IKs conductance (CellML digits; paper 0.129)", NULL},
    [P_G_CAL] = {"g_CaL", CARDEM_PARAM_REAL, 0.12375, "nS/pF", 0.0, 1.2375,
                 "maximal ICaL conductance (CellML 0.12375; paper 0.1238)", NULL},
    [P_G_BNA] = {"g_bNa", CARDEM_PARAM_REAL, 0.0006744375, "nS/pF", 0.0,
                 0.006744375,
                 "background Na+ conductance (CellML digits; paper 6.744e-4)", NULL},
    [P_G_BCA] = {"g_bCa", CARDEM_PARAM_REAL, 0.001131, "nS/pF", 0.0, 0.01131,
                 "background Ca2+ conductance (Table 1)", NULL},
    [P_I_NAK_MAX] = {"I_NaK_max", CARDEM_PARAM_REAL, 0.59933874, "pA/pF", 0.0,
                     5.9933874,
                     "maximal Na+/K+ pump current (CellML 0.59933874; paper 0.60)",
                     NULL},
    [P_I_NACA_MAX] = {"I_NaCa_max", CARDEM_PARAM_REAL, 1600.0, "pA/pF", 0.0,
                      16000.0, "maximal Na+/Ca2+ exchanger current (Table 1)", NULL},
    [P_I_PCA_MAX] = {"I_pCa_max", CARDEM_PARAM_REAL, 0.275, "pA/pF", 0.0, 2.75,
                     "maximal sarcolemmal Ca2+ pump current (Table 1)", NULL},
    [P_I_UP_MAX] = {"I_up_max", CARDEM_PARAM_REAL, 0.005, "mM/ms", 0.0, 0.05,
                    "maximal SR Ca2+ uptake rate (Table 1)", NULL},
    [P_K_REL] = {"K_rel", CARDEM_PARAM_REAL, 30.0, "1/ms", 0.0, 300.0,
                 "maximal SR Ca2+ release rate constant (Table 1)", NULL},
    [P_NAO] = {"Nao", CARDEM_PARAM_REAL, 140.0, "mM", 1.0, 300.0,
               "extracellular Na+ (Table 1)", NULL},
    [P_KO] = {"Ko", CARDEM_PARAM_REAL, 5.4, "mM", 0.5, 20.0,
              "extracellular K+ (Table 1)", NULL},
    [P_CAO] = {"Cao", CARDEM_PARAM_REAL, 1.8, "mM", 0.1, 10.0,
               "extracellular Ca2+ (Table 1)", NULL},
    [P_T_K] = {"T_K", CARDEM_PARAM_REAL, 310.0, "K", 273.15, 320.0,
               "temperature in RT/F only (Nernst, INaK, INaCa); the Ito/IKur "
               "factor KQ10 = 3 stays fixed as in the paper",
               NULL},
    [P_STIM_CARRIES_K] = {"stim_carries_K", CARDEM_PARAM_BOOL, 1.0, "1", 0.0, 1.0,
                          "I_stim enters dKi/dt as a K+ current, so Ki settles "
                          "under long pacing (Hund et al. 2001; as Myokit)",
                          NULL},
    [P_CLAMP_NAI_KI] = CRN_FAMILY_CLAMP_PARAM(0.0, "off: CRN's dynamic Nai and Ki"),
    [P_SCHEME] = CRN_FAMILY_SCHEME_PARAM(SCHEME_DEFAULT),
    [P_RATES] = CRN_FAMILY_RATES_PARAM(RATES_DEFAULT),
    [P_SIMD] = CRN_FAMILY_SIMD_PARAM(1.0),
    [P_TROPONIN] = CRN_FAMILY_TROPONIN_PARAM,
    [P_CA_STEP] = {"ca_step", CARDEM_PARAM_CHOICE, 0.0, "1", 0.0, 1.0,
                   "the buffered Ca2+ pools (Cai, Ca_rel): totals (forward Euler on free + bound, then the free value "
                   "by Newton: Ca2+ conserved to rounding) or free (forward Euler on the free values with the "
                   "buffering factors of eqs. 23-27, as the paper and a generated module step them)",
                   "totals|free"},
};

/* ------------------------------------------------------------------ */
/* Instance                                                            */
/* ------------------------------------------------------------------ */

static int crn_create(const cardem_module_ctx *ctx, void **out)
{
    const double *v = ctx->params;
    crn_family_setup setup = {.module = "courtemanche1998",
                              .doc = "docs/models/courtemanche1998.md",
                              .vmax_error_mV_per_ms = CRN_VMAX_ERROR_MV_PER_MS,
                              .publish_dVdt = 0};
    crn1998_params *p = &setup.p;
    crn1998_default_params(p);
    p->Cm_pF = v[P_CM_PF];
    p->V_cell_um3 = v[P_V_CELL_UM3];
    p->g_Na = v[P_G_NA];
    p->g_K1 = v[P_G_K1];
    p->g_to = v[P_G_TO];
    p->g_Kur_scale = v[P_G_KUR_SCALE];
    p->g_Kr = v[P_G_KR];
    p->g_Ks = v[P_G_KS];
    p->g_CaL = v[P_G_CAL];
    p->g_bNa = v[P_G_BNA];
    p->g_bCa = v[P_G_BCA];
    p->I_NaK_max = v[P_I_NAK_MAX];
    p->I_NaCa_max = v[P_I_NACA_MAX];
    p->I_pCa_max = v[P_I_PCA_MAX];
    p->I_up_max = v[P_I_UP_MAX];
    p->K_rel = v[P_K_REL];
    p->Nao = v[P_NAO];
    p->Ko = v[P_KO];
    p->Cao = v[P_CAO];
    p->T_K = v[P_T_K];
    p->stim_carries_K = v[P_STIM_CARRIES_K] != 0.0;
    p->clamp_Nai_Ki = v[P_CLAMP_NAI_KI] != 0.0;
    p->scheme = (int)v[P_SCHEME];
    p->rate_table = (int)v[P_RATES];
    setup.simd = (int)v[P_SIMD];
    setup.troponin = (int)v[P_TROPONIN];
    p->step_ca_totals = v[P_CA_STEP] == 0.0;
    crn1998_initial_state(setup.y0);
    return crn_family_create(ctx, &setup, out);
}

static const cardem_module_desc crn_desc = {
    .abi_major = CARDEM_ABI_MAJOR,
    .abi_minor = CARDEM_ABI_MINOR,
    .name = "courtemanche1998",
    .version = "2.1.0",
    .stage = CARDEM_STAGE_IONIC,
    .summary = "Courtemanche-Ramirez-Nattel 1998 human atrial cell model "
               "(21 states, Rush-Larsen gates, forward Euler otherwise)",
    .reference = "Courtemanche M, Ramirez RJ, Nattel S. Am J Physiol "
                 "275:H301-H321 (1998)",
    .params = crn_params,
    .n_params = CARDEM_COUNT(crn_params),
    .fields = crn_family_fields,
    .n_fields = CARDEM_COUNT(crn_family_fields),
    .ops = CRN_FAMILY_OPS(crn_create),
    .state_range = crn_family_state_range,
    .reserved = {NULL, NULL, NULL},
};

CARDEM_MODULE_DEFINE(crn_desc)
