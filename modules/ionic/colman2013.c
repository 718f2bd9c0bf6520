/*
 * colman2013.c — cardem ionic module: the Colman et al. 2013 (J Physiol
 * 591:4249) human atrial cell model as far as it is public: the CRN 1998
 * model with Colman's membrane changes (INa conductance, Maleckar et al.
 * 2009 Ito and IKur, IKr/IKs/IK1 conductances, K_o 4.5 mM, Nai 7.95 and
 * Ki 143.103 mM), CRN's INab, INaK and Ca2+ handling, the ten regional
 * cell types and every factor and shift the AF remodelling sets use. Equations: crn1998_model.c (kv_form Maleckar);
 * module-ABI operations: crn_family_module.c. Sources and what is unknown:
 * docs/models/colman2013.md.
 */
#include "crn_family_module.h"

/* ------------------------------------------------------------------ */
/* Regional cell types (MSCSF CODE/lib/Model.c, set_celltype_hAM,      */
/* "Heterogeneity according to Colman et al. 2013")                    */
/* ------------------------------------------------------------------ */

/** Factors on conductances and shifts (mV) / slope factors of one type. */
typedef struct {
    double CaL, to, Kur, Kr, Ks, K1;
    double Kur_act_shift, Kur_inact_shift, Kur_act_k, Kur_inact_k;
    double Ks_act_shift, Ks_act_k;
} colman_celltype;

#define COLMAN_CELLTYPES "RA|PM|CT|RAA|AVR|BB|LA|AS|LAA|PV"

/* Order as in COLMAN_CELLTYPES. LAA applies Gto x0.4 and x0.53 in MSCSF
 * (both lines are there), hence 0.212; AS has Gto x0.4 x0.4. */
static const colman_celltype celltypes[] = {
    /*         CaL   to      Kur    Kr    Ks    K1    aSh  iSh   ak    ik     KsSh    Ksk */
    /* RA  */ {1.0,  1.0,    1.0,   1.0,  1.0,  1.0,  0.0, 0.0,  1.0,  1.0,   0.0,    1.0},
    /* PM  */ {0.94, 1.0,    1.0,   1.0,  1.0,  1.0,  0.0, 0.0,  1.0,  1.0,   0.0,    1.0},
    /* CT  */ {1.68, 1.35,   1.0,   1.0,  1.0,  1.0,  0.0, 0.0,  1.0,  1.0,   0.0,    1.0},
    /* RAA */ {1.68, 0.4,    1.0,   1.0,  1.0,  1.0,  14.0, -25.0, 1.0, 1.769, 0.0,   1.0},
    /* AVR */ {0.67, 0.6,    1.0,   1.63, 1.0,  1.0,  0.0, 0.0,  1.0,  1.0,   0.0,    1.0},
    /* BB  */ {2.32, 1.17,   1.0,   1.0,  1.0,  0.85, 0.0, 0.0,  1.0,  1.0,   0.0,    1.0},
    /* LA  */ {1.0,  0.53,   1.0,   1.6,  1.8,  1.0,  0.0, 0.0,  1.0,  1.0,   -13.43, 0.5},
    /* AS  */ {0.4,  0.16,   0.677, 1.0,  1.0,  1.0,  14.0, -25.0, 1.0, 1.769, 0.0,   1.0},
    /* LAA */ {1.68, 0.212,  0.8,   1.6,  1.8,  1.0,  14.0, -25.0, 2.13, 1.769, 0.0,  1.0},
    /* PV  */ {0.75, 0.75,   1.0,   2.4,  1.87, 0.67, 0.0, 0.0,  1.0,  1.0,   0.0,    1.0},
};

/* ------------------------------------------------------------------ */
/* Parameters                                                          */
/* ------------------------------------------------------------------ */

/** Position of each parameter in the table (and in ctx->params). */
enum {
    P_CELLTYPE = 0,
    P_CM_PF,
    P_V_CELL_UM3,
    P_G_NA,
    P_G_K1,
    P_G_TO,
    P_G_KUR,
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
    P_IK1,
    /* Remodelling (factors on top of the cell type; 1 and 0 = control). */
    P_G_CAL_SCALE,
    P_G_TO_SCALE,
    P_G_KUR_SCALE,
    P_G_K1_SCALE,
    P_G_KS_SCALE,
    P_I_NACA_SCALE,
    P_LEAK_SCALE,
    P_RELEASE_SCALE,
    P_TAU_F_SCALE,
    P_ITO_ACT_SHIFT,
    P_COUNT
};

/* Na+ balance (docs/models/colman2013.md, "Na+ balance"): MSCSF's
 * Colman model holds Nai and Ki constant (7.95 and 143.103 mM; it has no
 * Nai/Ki equations); with CRN's INab and INaK the dynamic Nai still
 * drifts up for hundreds of beats (CRN's own slow Na+ loading). */
#define COLMAN_CLAMP_DEFAULT 1.0
#define COLMAN_CLAMP_WHY                                                        \
    "on: MSCSF's Colman model holds them constant, and the dynamic Nai "        \
    "drifts for hundreds of beats (docs/models/colman2013.md)"

/* Intracellular Na+ and K+ (mM): MSCSF CODE/lib/Model_hAM_CAZ_simple.cpp,
 * set_parameters_native_hAM_CAZ_simple ("constant OR initial condition";
 * the same in Initialisation.c, set_default_parameters); CRN's are 11.17
 * and 139.0. */
#define COLMAN_NAI_MM 7.95
#define COLMAN_KI_MM 143.103

/* Time stepping (docs/performance.md, "Schemes and speed against error"):
 * at dt 0.02 ms rl2's errors (APD90 and V_max about 0.1 ms / 0.1 mV,
 * dV/dt max 1 %, peak Cai 0.14 %) are 16-37x below Rush-Larsen's, for
 * twice the cost per step; Rush-Larsen needs dt 0.001 for the same APD90
 * and V_max, about 10x the cost. */
#define SCHEME_DEFAULT CRN1998_SCHEME_RL2

/* Gate rates from a table (docs/performance.md, "Gate rate table"): x_inf within
 * 1.7e-6 and tau within 1.4e-5 (relative) of the formulas, biomarkers
 * within 2e-4 ms / 1e-5 mV, 1000x below rl2's own error; half the time
 * per step. */
#define RATES_DEFAULT 1.0

/* Measured Rush-Larsen V_max overestimate per ms of dt (AF3, the worst
 * set: +2.45 mV at 0.02, +6.2 at 0.05 ms; docs/performance.md). */
#define COLMAN_RL_VMAX_ERROR_MV_PER_MS 123.0

#define SCALE_PARAM(key, what)                                                  \
    {key, CARDEM_PARAM_REAL, 1.0, "1", 0.0, 10.0,                                \
     what " (remodelling; multiplies the cell-type value)", NULL}

/* Conductance ranges are [0, 10 x default], as in courtemanche1998. */
static const cardem_param_decl colman_params[P_COUNT] = {
    [P_CELLTYPE] = {"celltype", CARDEM_PARAM_CHOICE, 0.0, "1", 0.0, 9.0,
                    "regional cell type (Colman 2013; factors of MSCSF "
                    "set_celltype_hAM); RA is the baseline",
                    COLMAN_CELLTYPES},
    [P_CM_PF] = {"Cm_pF", CARDEM_PARAM_REAL, 100.0, "pF", 1.0, 1000.0,
                 "membrane capacitance (CRN Table 1); converts the pA fields "
                 "to pA/pF",
                 NULL},
    [P_V_CELL_UM3] = {"V_cell_um3", CARDEM_PARAM_REAL, 20100.0, "um^3", 1000.0,
                      200000.0, "cell volume (CRN Table 1)", NULL},
    [P_G_NA] = {"g_Na", CARDEM_PARAM_REAL, 16.0, "nS/pF", 0.0, 160.0,
                "maximal INa conductance (Colman 2013; CRN 7.8)", NULL},
    [P_G_K1] = {"g_K1", CARDEM_PARAM_REAL, 0.1, "nS/pF", 0.0, 1.0,
                "maximal IK1 conductance (Colman 2013; CRN 0.09)", NULL},
    [P_G_TO] = {"g_to", CARDEM_PARAM_REAL, 0.1652, "nS/pF", 0.0, 1.652,
                "maximal Ito conductance, Maleckar form (Colman 2013)", NULL},
    [P_G_KUR] = {"g_Kur", CARDEM_PARAM_REAL, 0.05874, "nS/pF", 0.0, 0.5874,
                 "maximal IKur conductance, Maleckar form (Colman 2013)", NULL},
    [P_G_KR] = {"g_Kr", CARDEM_PARAM_REAL, 1.2 * 0.029411765, "nS/pF", 0.0,
                12.0 * 0.029411765, "maximal IKr conductance (Colman 2013: 1.2 x CRN)",
                NULL},
    [P_G_KS] = {"g_Ks", CARDEM_PARAM_REAL, 0.12941176, "nS/pF", 0.0, 1.2941176,
                "maximal IKs conductance (Colman 2013 = CRN CellML)", NULL},
    [P_G_CAL] = {"g_CaL", CARDEM_PARAM_REAL, 0.12375, "nS/pF", 0.0, 1.2375,
                 "maximal ICaL conductance (CRN CellML)", NULL},
    [P_G_BNA] = {"g_bNa", CARDEM_PARAM_REAL, 0.0006744375, "nS/pF", 0.0, 0.04,
                 "background Na+ conductance (CRN CellML; MSCSF's Colman model "
                 "declares 0.004 but has no INab in its total current)",
                 NULL},
    [P_G_BCA] = {"g_bCa", CARDEM_PARAM_REAL, 0.001131, "nS/pF", 0.0, 0.01131,
                 "background Ca2+ conductance (CRN Table 1)", NULL},
    [P_I_NAK_MAX] = {"I_NaK_max", CARDEM_PARAM_REAL, 0.59933874, "pA/pF", 0.0,
                     5.9933874, "maximal Na+/K+ pump current (CRN CellML)", NULL},
    [P_I_NACA_MAX] = {"I_NaCa_max", CARDEM_PARAM_REAL, 1600.0, "pA/pF", 0.0,
                      16000.0, "maximal Na+/Ca2+ exchanger current (CRN Table 1)",
                      NULL},
    [P_I_PCA_MAX] = {"I_pCa_max", CARDEM_PARAM_REAL, 0.275, "pA/pF", 0.0, 2.75,
                     "maximal sarcolemmal Ca2+ pump current (CRN Table 1)", NULL},
    [P_I_UP_MAX] = {"I_up_max", CARDEM_PARAM_REAL, 0.005, "mM/ms", 0.0, 0.05,
                    "maximal SR Ca2+ uptake rate (CRN Table 1)", NULL},
    [P_K_REL] = {"K_rel", CARDEM_PARAM_REAL, 30.0, "1/ms", 0.0, 300.0,
                 "maximal SR Ca2+ release rate constant (CRN Table 1)", NULL},
    [P_NAO] = {"Nao", CARDEM_PARAM_REAL, 140.0, "mM", 1.0, 300.0,
               "extracellular Na+ (CRN Table 1)", NULL},
    [P_KO] = {"Ko", CARDEM_PARAM_REAL, 4.5, "mM", 0.5, 20.0,
              "extracellular K+ (Colman 2013; CRN 5.4)", NULL},
    [P_CAO] = {"Cao", CARDEM_PARAM_REAL, 1.8, "mM", 0.1, 10.0,
               "extracellular Ca2+ (CRN Table 1)", NULL},
    [P_T_K] = {"T_K", CARDEM_PARAM_REAL, 310.0, "K", 273.15, 320.0,
               "temperature in RT/F only (Nernst, INaK, INaCa)", NULL},
    [P_STIM_CARRIES_K] = {"stim_carries_K", CARDEM_PARAM_BOOL, 1.0, "1", 0.0, 1.0,
                          "I_stim enters dKi/dt as a K+ current, so Ki settles "
                          "under long pacing (Hund et al. 2001)",
                          NULL},
    [P_CLAMP_NAI_KI] = CRN_FAMILY_CLAMP_PARAM(COLMAN_CLAMP_DEFAULT, COLMAN_CLAMP_WHY),
    [P_SCHEME] = CRN_FAMILY_SCHEME_PARAM(SCHEME_DEFAULT),
    [P_RATES] = CRN_FAMILY_RATES_PARAM(RATES_DEFAULT),
    [P_SIMD] = CRN_FAMILY_SIMD_PARAM(1.0),
    [P_TROPONIN] = CRN_FAMILY_TROPONIN_PARAM,
    [P_IK1] = {"ik1", CARDEM_PARAM_CHOICE, CRN1998_IK1_CRN, "1", 0.0, 1.0,
               "IK1 form: crn1998 (eq. 35, as Colman 2013's public code) or "
               "maleckar2009 (Nygren 1998 / Maleckar 2009, rectification "
               "referenced to E_K; g_K1 then multiplies (Ko/1 mM)^0.4457, "
               "Maleckar's 3.1 nS / 50 pF = 0.062 nS/pF); docs/models/calibration.md",
               CRN1998_IK1_FORMS},
    [P_G_CAL_SCALE] = SCALE_PARAM("g_CaL_scale", "factor on g_CaL"),
    [P_G_TO_SCALE] = SCALE_PARAM("g_to_scale", "factor on g_to"),
    [P_G_KUR_SCALE] = SCALE_PARAM("g_Kur_scale", "factor on g_Kur"),
    [P_G_K1_SCALE] = SCALE_PARAM("g_K1_scale", "factor on g_K1"),
    [P_G_KS_SCALE] = SCALE_PARAM("g_Ks_scale", "factor on g_Ks"),
    [P_I_NACA_SCALE] = SCALE_PARAM("I_NaCa_scale", "factor on I_NaCa_max (NCX)"),
    [P_LEAK_SCALE] = SCALE_PARAM("leak_scale", "factor on the SR leak I_up_leak"),
    [P_RELEASE_SCALE] = SCALE_PARAM("release_scale",
                                    "factor on K_rel (SR release, also in the "
                                    "release trigger Fn)"),
    [P_TAU_F_SCALE] = {"tau_f_scale", CARDEM_PARAM_REAL, 1.0, "1", 0.1, 10.0,
                       "factor on the ICaL voltage-inactivation time constant "
                       "tau_f (AF1: 1.62)",
                       NULL},
    [P_ITO_ACT_SHIFT] = {"Ito_act_shift", CARDEM_PARAM_REAL, 0.0, "mV", -50.0, 50.0,
                         "shift of the Ito activation steady state r_inf to "
                         "more positive voltages (AF1: +16)",
                         NULL},
};

/* ------------------------------------------------------------------ */
/* Instance                                                            */
/* ------------------------------------------------------------------ */

static int colman_create(const cardem_module_ctx *ctx, void **out)
{
    const double *v = ctx->params;
    crn_family_setup setup = {.module = "colman2013",
                              .doc = "docs/models/colman2013.md",
                              .vmax_error_mV_per_ms = COLMAN_RL_VMAX_ERROR_MV_PER_MS,
                              .publish_dVdt = 1};
    const colman_celltype *c = &celltypes[(int)v[P_CELLTYPE]];
    crn1998_params *p = &setup.p;
    crn1998_default_params(p);
    p->kv_form = CRN1998_KV_MALECKAR2009;
    p->ik1_form = (int)v[P_IK1];
    p->Cm_pF = v[P_CM_PF];
    p->V_cell_um3 = v[P_V_CELL_UM3];
    p->g_Na = v[P_G_NA];
    p->g_K1 = v[P_G_K1] * c->K1 * v[P_G_K1_SCALE];
    p->g_to = v[P_G_TO] * c->to * v[P_G_TO_SCALE];
    p->g_Kur = v[P_G_KUR] * c->Kur * v[P_G_KUR_SCALE];
    p->g_Kr = v[P_G_KR] * c->Kr;
    p->g_Ks = v[P_G_KS] * c->Ks * v[P_G_KS_SCALE];
    p->g_CaL = v[P_G_CAL] * c->CaL * v[P_G_CAL_SCALE];
    p->g_bNa = v[P_G_BNA];
    p->g_bCa = v[P_G_BCA];
    p->I_NaK_max = v[P_I_NAK_MAX];
    p->I_NaCa_max = v[P_I_NACA_MAX] * v[P_I_NACA_SCALE];
    p->I_pCa_max = v[P_I_PCA_MAX];
    p->I_up_max = v[P_I_UP_MAX];
    p->K_rel = v[P_K_REL] * v[P_RELEASE_SCALE];
    p->leak_scale = v[P_LEAK_SCALE];
    p->tau_f_scale = v[P_TAU_F_SCALE];
    p->Ito_act_shift_mV = v[P_ITO_ACT_SHIFT];
    p->IKur_act_shift_mV = c->Kur_act_shift;
    p->IKur_inact_shift_mV = c->Kur_inact_shift;
    p->IKur_act_k_scale = c->Kur_act_k;
    p->IKur_inact_k_scale = c->Kur_inact_k;
    p->IKs_act_shift_mV = c->Ks_act_shift;
    p->IKs_act_k_scale = c->Ks_act_k;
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
    /* CRN's initial state with the Maleckar gates at their steady state
     * there and MSCSF's Nai and Ki (the values its Colman model holds
     * constant, hence the clamp values); pace it (pipelines/pace/) before
     * use. */
    crn1998_initial_state(setup.y0);
    crn1998_kv_gates_at_rest(p, setup.y0);
    setup.y0[CRN1998_NAI] = COLMAN_NAI_MM;
    setup.y0[CRN1998_KI] = COLMAN_KI_MM;
    return crn_family_create(ctx, &setup, out);
}

static const cardem_module_desc colman_desc = {
    .abi_major = CARDEM_ABI_MAJOR,
    .abi_minor = CARDEM_ABI_MINOR,
    .name = "colman2013",
    .version = "1.7.0",
    .stage = CARDEM_STAGE_IONIC,
    .summary = "Colman et al. 2013 human atrial cell (CRN base, Maleckar Ito/IKur, "
               "CRN Ca2+ handling; cell types and AF remodelling factors)",
    .reference = "Colman MA et al. J Physiol 591:4249-4272 (2013); Courtemanche M, "
                 "Ramirez RJ, Nattel S. Am J Physiol 275:H301 (1998); Maleckar MM "
                 "et al. Am J Physiol 297:H1398 (2009)",
    .params = colman_params,
    .n_params = CARDEM_COUNT(colman_params),
    .fields = crn_family_fields,
    .n_fields = CARDEM_COUNT(crn_family_fields),
    .ops = CRN_FAMILY_OPS(colman_create),
    .state_range = crn_family_state_range,
    .reserved = {NULL, NULL, NULL},
};

CARDEM_MODULE_DEFINE(colman_desc)
