/*
 * rice2008_model.c — Rice et al. 2008 myofilament equations and step.
 * Equation numbers are those of Rice JJ, Wang F, Bers DM, de Tombe PP,
 * Biophys J 95:2368 (2008); "CellML" is rice_wang_bers_detombe_2008_version01.
 * docs/models/rice2008.md lists every equation, constant and difference.
 */
#include "rice2008_model.h"

#include <math.h>
#include <string.h>

/* Rates may be set to zero where the model tolerates it; the XB rates that
 * divide (fapp, hf, gxb: duty fractions of eqs. 31-32) must stay positive.
 * Ranges are [min, 20 x default] for rates: wide enough for the human fit
 * (largest change x0.4 .. x2) and refits, narrow enough to catch a
 * 1/s-for-1/ms slip (x1000). */
const cardem_param_decl rice2008_param_decls[RICE2008_P_COUNT] = {
    [RICE2008_P_T_C] = {"T_C", CARDEM_PARAM_REAL, 24.0, "degC", 15.0, 37.0,
                        "temperature TmpC of the Q10 factors Q^((T-37)/10) (Table 1 range "
                        "15-37; CellML default 24)", NULL},
    [RICE2008_P_Q_KON] = {"Q_kon", CARDEM_PARAM_REAL, 1.5, "1", 1.0, 10.0, "Q10 of kon (Table 1)", NULL},
    [RICE2008_P_Q_KOFF] = {"Q_koff", CARDEM_PARAM_REAL, 1.3, "1", 1.0, 10.0, "Q10 of koffL, koffH (Table 1)", NULL},
    [RICE2008_P_Q_KN_P] = {"Q_kn_p", CARDEM_PARAM_REAL, 1.6, "1", 1.0, 10.0, "Q10 of kn_p (Table 1)", NULL},
    [RICE2008_P_Q_KP_N] = {"Q_kp_n", CARDEM_PARAM_REAL, 1.6, "1", 1.0, 10.0, "Q10 of kp_n (Table 1)", NULL},
    [RICE2008_P_Q_FAPP] = {"Q_fapp", CARDEM_PARAM_REAL, 6.25, "1", 1.0, 10.0, "Q10 of fapp (Table 1)", NULL},
    [RICE2008_P_Q_GAPP] = {"Q_gapp", CARDEM_PARAM_REAL, 2.5, "1", 1.0, 10.0, "Q10 of gapp (Table 1)", NULL},
    [RICE2008_P_Q_HF] = {"Q_hf", CARDEM_PARAM_REAL, 6.25, "1", 1.0, 10.0, "Q10 of hf (Table 1)", NULL},
    [RICE2008_P_Q_HB] = {"Q_hb", CARDEM_PARAM_REAL, 6.25, "1", 1.0, 10.0, "Q10 of hb (Table 1)", NULL},
    [RICE2008_P_Q_GXB] = {"Q_gxb", CARDEM_PARAM_REAL, 6.25, "1", 1.0, 10.0, "Q10 of gxb (Table 1)", NULL},
    [RICE2008_P_LEN_THIN] = {"len_thin", CARDEM_PARAM_REAL, 1.2, "um", 0.5, 2.0, "thin filament length (Table 1)", NULL},
    [RICE2008_P_LEN_THICK] = {"len_thick", CARDEM_PARAM_REAL, 1.65, "um", 0.5, 2.5, "thick filament length (Table 1)", NULL},
    [RICE2008_P_LEN_HBARE] = {"len_hbare", CARDEM_PARAM_REAL, 0.1, "um", 0.0, 0.5, "bare zone length (Table 1)", NULL},
    [RICE2008_P_KON] = {"kon", CARDEM_PARAM_REAL, 0.05, "1/(uM ms)", 0.0, 1.0,
                        "Ca2+ on-rate to troponin (Table 1: 50 /(uM s))", NULL},
    [RICE2008_P_KOFFL] = {"koffL", CARDEM_PARAM_REAL, 0.25, "1/ms", 0.0, 5.0,
                          "Ca2+ off-rate, low-affinity troponin (Table 1: 250 /s)", NULL},
    [RICE2008_P_KOFFH] = {"koffH", CARDEM_PARAM_REAL, 0.025, "1/ms", 0.0, 0.5,
                          "Ca2+ off-rate, high-affinity troponin (Table 1: 25 /s)", NULL},
    [RICE2008_P_KOFFMOD] = {"koffmod", CARDEM_PARAM_REAL, 1.0, "1", 0.0, 10.0,
                            "species factor on koffL, koffH (eqs. 5-6; rat 1)", NULL},
    [RICE2008_P_PERM50] = {"perm50", CARDEM_PARAM_REAL, 0.5, "1", 0.01, 2.0,
                           "half-activation of permtot (eq. 10, Table 1)", NULL},
    [RICE2008_P_NPERM] = {"nperm", CARDEM_PARAM_REAL, 15.0, "1", 1.0, 40.0,
                          "cooperativity exponent of permtot (eq. 10, Table 1)", NULL},
    [RICE2008_P_KN_P] = {"kn_p", CARDEM_PARAM_REAL, 0.5, "1/ms", 0.0, 10.0,
                         "N to P rate (eq. 11); CellML 0.5 /ms, Table 1 prints 50 /s "
                         "(swapped with kp_n; see docs)", NULL},
    [RICE2008_P_KP_N] = {"kp_n", CARDEM_PARAM_REAL, 0.05, "1/ms", 0.0, 1.0,
                         "P to N rate (eq. 13); CellML 0.05 /ms, Table 1 prints 500 /s", NULL},
    [RICE2008_P_FAPP] = {"fapp", CARDEM_PARAM_REAL, 0.5, "1/ms", 1e-4, 10.0,
                         "XB attachment P to XBPreR (eq. 18, Table 1: 500 /s)", NULL},
    [RICE2008_P_GAPP] = {"gapp", CARDEM_PARAM_REAL, 0.07, "1/ms", 0.0, 1.4,
                         "XB detachment XBPreR to P (eq. 19, Table 1: 70 /s)", NULL},
    [RICE2008_P_GSLMOD] = {"gslmod", CARDEM_PARAM_REAL, 6.0, "1", 0.0, 60.0,
                           "SL dependence of gapp (eq. 20, Table 1)", NULL},
    [RICE2008_P_HF] = {"hf", CARDEM_PARAM_REAL, 2.0, "1/ms", 1e-4, 40.0,
                       "XB isomerisation XBPreR to XBPostR (eq. 21, Table 1: 2000 /s)", NULL},
    [RICE2008_P_HFMDC] = {"hfmdc", CARDEM_PARAM_REAL, 5.0, "1", 0.0, 50.0,
                          "strain dependence of hf (eq. 22, Table 1)", NULL},
    [RICE2008_P_HB] = {"hb", CARDEM_PARAM_REAL, 0.4, "1/ms", 0.0, 8.0,
                       "XB reverse isomerisation (eq. 23, Table 1: 400 /s)", NULL},
    [RICE2008_P_HBMDC] = {"hbmdc", CARDEM_PARAM_REAL, 0.0, "1", 0.0, 50.0,
                          "strain dependence of hb (CellML; 0 leaves eq. 23 as printed)", NULL},
    [RICE2008_P_GXB] = {"gxb", CARDEM_PARAM_REAL, 0.07, "1/ms", 1e-4, 1.4,
                        "XB detachment XBPostR to P (eq. 25, Table 1: 70 /s)", NULL},
    [RICE2008_P_SIGMAP] = {"sigmap", CARDEM_PARAM_REAL, 8.0, "1", 0.0, 20.0,
                           "strain dependence of gxb for x < x_0 (eq. 24, Table 1 sp)", NULL},
    [RICE2008_P_SIGMAN] = {"sigman", CARDEM_PARAM_REAL, 1.0, "1", 0.0, 20.0,
                           "strain dependence of gxb for x >= x_0 (eq. 24, Table 1 sn)", NULL},
    [RICE2008_P_XBMODSP] = {"xbmodsp", CARDEM_PARAM_REAL, 1.0, "1", 0.01, 10.0,
                            "species factor on the XB rates (eqs. 18-25; rat 1, rabbit 0.2)", NULL},
    [RICE2008_P_X_0] = {"x_0", CARDEM_PARAM_REAL, 0.007, "um", 0.001, 0.05,
                        "XB distortion of the power stroke (Table 1)", NULL},
    [RICE2008_P_XPSI] = {"xPsi", CARDEM_PARAM_REAL, 2.0, "1", 0.1, 20.0,
                         "strain relaxation factor phi (eqs. 29-30, Table 1)", NULL},
    [RICE2008_P_SL_REST] = {"SL_rest", CARDEM_PARAM_REAL, 1.85, "um", 1.4, 2.4,
                            "titin rest length (eq. 47; CellML 1.85, Table 1 prints 1.9)", NULL},
    [RICE2008_P_PCON_T] = {"PCon_t", CARDEM_PARAM_REAL, 0.002, "1", 0.0, 0.1,
                           "titin force scale (eq. 47, Table 1)", NULL},
    [RICE2008_P_PEXP_T] = {"PExp_t", CARDEM_PARAM_REAL, 10.0, "1/um", 0.0, 100.0,
                           "titin exponent (eq. 47, Table 1)", NULL},
    [RICE2008_P_COLLAGEN] = {"collagen", CARDEM_PARAM_BOOL, 1.0, "1", 0.0, 1.0,
                             "add the collagen term to F_passive (eq. 49: trabeculae; "
                             "false: isolated cell; CellML true)", NULL},
    [RICE2008_P_SL_C] = {"SL_c", CARDEM_PARAM_REAL, 2.25, "um", 1.4, 2.4,
                         "collagen onset length (eq. 48, Table 1)", NULL},
    [RICE2008_P_PCON_C] = {"PCon_c", CARDEM_PARAM_REAL, 0.02, "1", 0.0, 1.0,
                           "collagen force scale (eq. 48, Table 1)", NULL},
    [RICE2008_P_PEXP_C] = {"PExp_c", CARDEM_PARAM_REAL, 70.0, "1/um", 0.0, 200.0,
                           "collagen exponent (eq. 48, Table 1)", NULL},
    [RICE2008_P_MODE] = {"mode", CARDEM_PARAM_CHOICE, 1.0, "1", 0.0, 2.0,
                         "SL dynamics (eqs. 50-53): fixed SL, fixed muscle length with "
                         "series elasticity KSE, or afterloaded isotonic",
                         "isosarcometric|isometric_se|isotonic"},
    [RICE2008_P_SL0] = {"SL0", CARDEM_PARAM_REAL, 1.9, "um", 1.4, 2.4,
                        "initial (set) sarcomere length SL0 (eqs. 50-53; CellML SLset)", NULL},
    [RICE2008_P_SLMIN] = {"SLmin", CARDEM_PARAM_REAL, 1.4, "um", 1.0, 2.4,
                          "shortest sarcomere length (eq. 50, Table 1)", NULL},
    [RICE2008_P_SLMAX] = {"SLmax", CARDEM_PARAM_REAL, 2.4, "um", 1.4, 3.0,
                          "longest sarcomere length (eq. 50, Table 1)", NULL},
    [RICE2008_P_MASS] = {"mass", CARDEM_PARAM_REAL, 50.0, "ms^2/um", 1.0, 1000.0,
                         "sarcomere mass, normalised force ms^2/um (Table 1: 5e-5 s^2/um "
                         "rat, 2.5e-4 rabbit)", NULL},
    [RICE2008_P_VISC] = {"visc", CARDEM_PARAM_REAL, 3.0, "ms/um", 0.1, 100.0,
                         "viscosity, normalised force ms/um (Table 1: 0.003 s/um)", NULL},
    [RICE2008_P_KSE] = {"KSE", CARDEM_PARAM_REAL, 1.0, "1/um", 0.0, 200.0,
                        "series elastic stiffness, isometric_se mode (eq. 53; Table 1 "
                        "range 1-200; CellML 1)", NULL},
    [RICE2008_P_F_AFTERLOAD] = {"F_afterload", CARDEM_PARAM_REAL, 0.0, "1", 0.0, 1.0,
                                "constant afterload after release, isotonic mode (eq. 53; "
                                "Table 1 range 0-1)", NULL},
    [RICE2008_P_RELEASE] = {"release", CARDEM_PARAM_CHOICE, 0.0, "1", 0.0, 1.0,
                            "isotonic mode: released when F_active reaches F_afterload "
                            "(Rice 2008) or from the start (the paper's stretch protocol)",
                            "on_force|at_start"},
    [RICE2008_P_TROP_CONC] = {"Trop_conc", CARDEM_PARAM_REAL, 70.0, "uM", 0.0, 500.0,
                              "total troponin for the apparent Ca2+ binding (eq. 56)", NULL},
    [RICE2008_P_CELL_REST_LENGTH] = {"cell_rest_length_um", CARDEM_PARAM_REAL, 100.0, "um",
                                     10.0, 500.0,
                                     "cell length at SL_cell_rest (paper 2.2.1: 100 um)", NULL},
    [RICE2008_P_SL_CELL_REST] = {"SL_cell_rest", CARDEM_PARAM_REAL, 1.9, "um", 1.4, 2.4,
                                 "SL at which the cell has its rest length (paper 2.1.2: "
                                 "resting SL 1.9 um)", NULL},
    /* How the module steps its cells, not a model constant (the equations
     * and the tools ignore it). */
    [RICE2008_P_SIMD] = {"simd", CARDEM_PARAM_CHOICE, 1.0, "1", 0.0, 2.0,
                         "vector step: off (scalar, one cell at a time), auto (8 cells per "
                         "AVX-512 vector, else 4 per AVX2 vector, else scalar; populations "
                         "of at least 8 cells) or avx2 (4 per AVX2 vector); libmvec exp, "
                         "expm1, pow: not bit-identical to off (relative 1e-13 per step), "
                         "same bits on any thread count; docs/performance.md",
                         "off|auto|avx2"},
};

static const char *const state_names[RICE2008_N_STATES] = {
    "SL", "intf", "TRPNCaL", "TRPNCaH", "N_NoXB", "P_NoXB", "N",
    "XBprer", "XBpostr", "xXBprer", "xXBpostr"};
static const char *const state_units[RICE2008_N_STATES] = {
    "um", "ms", "1", "1", "1", "1", "1", "1", "1", "um", "um"};

const char *rice2008_state_name(int i)
{
    return i >= 0 && i < RICE2008_N_STATES ? state_names[i] : NULL;
}

const char *rice2008_state_unit(int i)
{
    return i >= 0 && i < RICE2008_N_STATES ? state_units[i] : NULL;
}

int rice2008_param_index(const char *name)
{
    for (int i = 0; i < RICE2008_P_COUNT; ++i)
        if (strcmp(rice2008_param_decls[i].name, name) == 0)
            return i;
    return -1;
}

/* Passive force, eqs. 47-49 (titin signed about SL_rest; collagen only
 * above SL_c). dF_dSL (may be NULL) gets its slope, for the implicit step. */
static double passive_force(const double *v, double SL, double *dF_dSL)
{
    const double d = SL - v[RICE2008_P_SL_REST];
    const double e = exp(v[RICE2008_P_PEXP_T] * fabs(d));
    double F = copysign(v[RICE2008_P_PCON_T] * (e - 1.0), d);
    double k = v[RICE2008_P_PCON_T] * v[RICE2008_P_PEXP_T] * e;
    if (v[RICE2008_P_COLLAGEN] != 0.0 && SL > v[RICE2008_P_SL_C]) {
        const double ec = exp(v[RICE2008_P_PEXP_C] * (SL - v[RICE2008_P_SL_C]));
        F += v[RICE2008_P_PCON_C] * (ec - 1.0);
        k += v[RICE2008_P_PCON_C] * v[RICE2008_P_PEXP_C] * ec;
    }
    if (dF_dSL)
        *dF_dSL = k;
    return F;
}

/* Q10 factor Q^((TmpC - 37)/10) of eq. 3. */
static double q10(double Q, double T_C)
{
    return pow(Q, (T_C - 37.0) / 10.0);
}

void rice2008_params_prepare(rice2008_params *p)
{
    const double *v = p->v;
    const double T = v[RICE2008_P_T_C];
    const double sp = v[RICE2008_P_XBMODSP];
    p->konT = v[RICE2008_P_KON] * q10(v[RICE2008_P_Q_KON], T);                 /* eq. 4 */
    p->koffHT = v[RICE2008_P_KOFFH] * v[RICE2008_P_KOFFMOD] * q10(v[RICE2008_P_Q_KOFF], T); /* eq. 5 */
    p->koffLT = v[RICE2008_P_KOFFL] * v[RICE2008_P_KOFFMOD] * q10(v[RICE2008_P_Q_KOFF], T); /* eq. 6 */
    p->kn_pQ = v[RICE2008_P_KN_P] * q10(v[RICE2008_P_Q_KN_P], T);              /* eq. 11 */
    p->kp_nQ = v[RICE2008_P_KP_N] * q10(v[RICE2008_P_Q_KP_N], T);              /* eq. 13 */
    p->fappT = v[RICE2008_P_FAPP] * sp * q10(v[RICE2008_P_Q_FAPP], T);         /* eq. 18 */
    p->gappQ = v[RICE2008_P_GAPP] * sp * q10(v[RICE2008_P_Q_GAPP], T);         /* eq. 19 */
    p->hfQ = v[RICE2008_P_HF] * sp * q10(v[RICE2008_P_Q_HF], T);               /* eq. 21 */
    p->hbQ = v[RICE2008_P_HB] * sp * q10(v[RICE2008_P_Q_HB], T);               /* eq. 23 */
    p->gxbQ = v[RICE2008_P_GXB] * sp * q10(v[RICE2008_P_Q_GXB], T);            /* eq. 25 */
    /* Eqs. 33-34: occupancies at optimal activation with the untempered
     * default rates (the paper: "fapp versus fappT"). */
    const double fapp = v[RICE2008_P_FAPP], gapp = v[RICE2008_P_GAPP];
    const double hf = v[RICE2008_P_HF], hb = v[RICE2008_P_HB], gxb = v[RICE2008_P_GXB];
    const double den = gxb * hf + fapp * hf + gapp * hb + gapp * gxb + fapp * hb + fapp * gxb;
    const double prer_max = (fapp * hb + fapp * gxb) / den;
    const double postr_max = fapp * hf / den;
    p->XBmax = prer_max + postr_max;
    p->Fnordv = v[RICE2008_P_X_0] * postr_max; /* eq. 35 denominator (kxb cancels) */
    p->F_preload = passive_force(v, v[RICE2008_P_SL0], NULL); /* eq. 52 */
    p->mode = (int)v[RICE2008_P_MODE];
}

void rice2008_params_from_array(rice2008_params *p, const double *values)
{
    memcpy(p->v, values, sizeof p->v);
    rice2008_params_prepare(p);
}

void rice2008_default_params(rice2008_params *p)
{
    for (int i = 0; i < RICE2008_P_COUNT; ++i)
        p->v[i] = rice2008_param_decls[i].default_value;
    rice2008_params_prepare(p);
}

void rice2008_initial_state(const rice2008_params *p, double y[RICE2008_N_STATES])
{
    /* CellML initial values (Rice's Matlab steady state at diastolic Ca);
     * Table 2 of the paper gives rounder numbers for the same protocol. */
    y[RICE2008_SL] = p->v[RICE2008_P_SL0];
    y[RICE2008_INTF] = 0.0;
    y[RICE2008_TRPNCAL] = 0.0147730085064;
    y[RICE2008_TRPNCAH] = 0.130660965615;
    y[RICE2008_N_NOXB] = 0.999999959256;
    y[RICE2008_P_NOXB] = 4.07437173989e-08;
    y[RICE2008_N] = 0.99999783454;
    y[RICE2008_XBPRER] = 3.049496488e-07;
    y[RICE2008_XBPOSTR] = 1.81017564384e-06;
    y[RICE2008_XXBPRER] = 3.41212828972e-08;
    y[RICE2008_XXBPOSTR] = p->v[RICE2008_P_X_0];
}

/* Overlap fractions of the thick and thin filaments, eqs. 42-46, with SL
 * limited to [SLmin, SLmax] as the equations are defined there. */
static void overlap(const double *v, double SL, double *sovf_thick, double *sovf_thin)
{
    if (SL < v[RICE2008_P_SLMIN]) SL = v[RICE2008_P_SLMIN];
    if (SL > v[RICE2008_P_SLMAX]) SL = v[RICE2008_P_SLMAX];
    const double lthick = v[RICE2008_P_LEN_THICK], lthin = v[RICE2008_P_LEN_THIN];
    const double lhbare = v[RICE2008_P_LEN_HBARE];
    const double sovr_ze = fmin(0.5 * lthick, 0.5 * SL);               /* eq. 42 */
    const double sovr_cle = fmax(0.5 * SL - (SL - lthin), 0.5 * lhbare); /* eq. 43 */
    const double len_sovr = sovr_ze - sovr_cle;                       /* eq. 44 */
    *sovf_thick = 2.0 * len_sovr / (lthick - lhbare);                 /* eq. 45 */
    *sovf_thin = len_sovr / lthin;                                    /* eq. 46 */
}

double rice2008_active_force(const rice2008_params *p, const double y[RICE2008_N_STATES])
{
    double thick, thin;
    overlap(p->v, y[RICE2008_SL], &thick, &thin);
    /* eq. 35 */
    return thick * (y[RICE2008_XXBPRER] * y[RICE2008_XBPRER] +
                    y[RICE2008_XXBPOSTR] * y[RICE2008_XBPOSTR]) / p->Fnordv;
}

double rice2008_trop_tot_uM(const rice2008_params *p, const double y[RICE2008_N_STATES])
{
    double thick, thin;
    overlap(p->v, y[RICE2008_SL], &thick, &thin);
    const double L = y[RICE2008_TRPNCAL], H = y[RICE2008_TRPNCAH];
    /* Apparent Ca2+ bound to troponin, eqs. 36-37 and 56: outside the
     * overlap only the low-affinity state; inside it, the high-affinity
     * state where crossbridges are strongly bound. */
    const double frac_sbxb = (y[RICE2008_XBPRER] + y[RICE2008_XBPOSTR]) / p->XBmax; /* eq. 36 */
    return p->v[RICE2008_P_TROP_CONC] *
           ((1.0 - thin) * L + thin * (frac_sbxb * H + (1.0 - frac_sbxb) * L));
}

static int sl_moves(const rice2008_params *p, int released)
{
    return p->mode == RICE2008_MODE_ISOMETRIC_SE ||
           (p->mode == RICE2008_MODE_ISOTONIC && released);
}

double rice2008_rhs(const rice2008_params *p, const double y[RICE2008_N_STATES],
                    double Ca_uM, int released, double dydt[RICE2008_N_STATES],
                    rice2008_eval_out *out)
{
    const double *v = p->v;
    rice2008_eval_out o;
    const double SL = y[RICE2008_SL];
    const double L = y[RICE2008_TRPNCAL], H = y[RICE2008_TRPNCAH];
    const double N = y[RICE2008_N], prer = y[RICE2008_XBPRER], postr = y[RICE2008_XBPOSTR];
    const double xprer = y[RICE2008_XXBPRER], xpostr = y[RICE2008_XXBPOSTR];
    const double x0 = v[RICE2008_P_X_0];
    double thick, thin;
    overlap(v, SL, &thick, &thin);

    /* Ca2+ binding to troponin, eqs. 1-2. */
    dydt[RICE2008_TRPNCAH] = p->konT * Ca_uM * (1.0 - H) - p->koffHT * H;
    dydt[RICE2008_TRPNCAL] = p->konT * Ca_uM * (1.0 - L) - p->koffLT * L;
    o.k_trpnL = p->konT * Ca_uM + p->koffLT;
    o.k_trpnH = p->konT * Ca_uM + p->koffHT;

    /* Thin filament regulation, eqs. 9-13. */
    /* eq. 9; kept positive so that roots searched outside [0, 1] (the
     * steady-state solver) meet no pow of a negative base. */
    const double trop_reg = fmax((1.0 - thin) * L + thin * H, 1e-300);
    const double permtot = sqrt(1.0 / (1.0 + pow(v[RICE2008_P_PERM50] / trop_reg,
                                                 v[RICE2008_P_NPERM])));         /* eq. 10 */
    const double inprmt = fmin(1.0 / permtot, 100.0);                             /* eq. 12 */
    o.kn_pT = p->kn_pQ * permtot;                                                 /* eq. 11 */
    o.kp_nT = p->kp_nQ * inprmt;                                                  /* eq. 13 */
    dydt[RICE2008_N_NOXB] = -o.kn_pT * y[RICE2008_N_NOXB] + o.kp_nT * y[RICE2008_P_NOXB]; /* eq. 7 */
    dydt[RICE2008_P_NOXB] = -dydt[RICE2008_N_NOXB];                                       /* eq. 8 */

    /* Crossbridge cycling rates, eqs. 18-25. */
    o.fappT = p->fappT;                                                           /* eq. 18 */
    o.gappT = p->gappQ * (1.0 + (1.0 - thick) * v[RICE2008_P_GSLMOD]);            /* eqs. 19-20 */
    const double hfmd = exp(-copysign(1.0, xprer) * v[RICE2008_P_HFMDC] *
                            (xprer / x0) * (xprer / x0));                         /* eq. 22 */
    o.hfT = p->hfQ * hfmd;                                                        /* eq. 21 */
    const double dx = (xpostr - x0) / x0;
    const double hbmd = exp(copysign(1.0, xpostr - x0) * v[RICE2008_P_HBMDC] * dx * dx); /* CellML */
    o.hbT = p->hbQ * hbmd;                                                        /* eq. 23 */
    const double gxbmd = xpostr < x0 ? exp(v[RICE2008_P_SIGMAP] * dx * dx)
                                     : exp(v[RICE2008_P_SIGMAN] * dx * dx);       /* eq. 24 */
    o.gxbT = p->gxbQ * gxbmd;                                                     /* eq. 25 */

    /* Regulation and crossbridge states, eqs. 14-17 (P_XB = 1 - N - XBs). */
    const double P = 1.0 - N - prer - postr;
    dydt[RICE2008_N] = -o.kn_pT * N + o.kp_nT * P;                                /* eq. 14 */
    dydt[RICE2008_XBPRER] = o.fappT * P - (o.gappT + o.hfT) * prer + o.hbT * postr; /* eq. 16 */
    dydt[RICE2008_XBPOSTR] = o.hfT * prer - (o.hbT + o.gxbT) * postr;             /* eq. 17 */

    /* Forces and sarcomere length, eqs. 35, 47-53 (signs of the CellML:
     * active and passive force shorten, preload and afterload lengthen). */
    o.F_active = thick * (xprer * prer + xpostr * postr) / p->Fnordv;             /* eq. 35 */
    o.F_passive = passive_force(v, SL, NULL);                                     /* eqs. 47-49 */
    const int moves = sl_moves(p, released);
    o.F_afterload = 0.0;
    if (p->mode == RICE2008_MODE_ISOMETRIC_SE)
        o.F_afterload = v[RICE2008_P_KSE] * (v[RICE2008_P_SL0] - SL);             /* eq. 53 */
    else if (moves)
        o.F_afterload = v[RICE2008_P_F_AFTERLOAD];                                /* eq. 53 */
    o.dintf_explicit = -o.F_active - o.F_passive + p->F_preload;
    o.dSL = 0.0;
    dydt[RICE2008_INTF] = 0.0;
    if (moves) {
        dydt[RICE2008_INTF] = o.dintf_explicit + o.F_afterload;                   /* eq. 51 */
        if (SL > v[RICE2008_P_SLMIN] && SL <= v[RICE2008_P_SLMAX])
            o.dSL = (y[RICE2008_INTF] + (v[RICE2008_P_SL0] - SL) * v[RICE2008_P_VISC]) /
                    v[RICE2008_P_MASS];                                           /* eq. 50 */
    }
    dydt[RICE2008_SL] = o.dSL;

    /* Mean strains, eqs. 29-32 (King-Altman duty fractions). */
    const double den = o.fappT * o.hfT + o.gxbT * o.hfT + o.gxbT * o.gappT +
                       o.hbT * o.fappT + o.hbT * o.gappT + o.gxbT * o.fappT;
    const double duty_prer = (o.hbT * o.fappT + o.gxbT * o.fappT) / den;          /* eq. 31 */
    const double duty_postr = o.fappT * o.hfT / den;                              /* eq. 32 */
    const double psi = v[RICE2008_P_XPSI];
    dydt[RICE2008_XXBPRER] = 0.5 * o.dSL + psi / duty_prer *
        (-o.fappT * xprer + o.hbT * (xpostr - x0 - xprer));                        /* eq. 29 */
    dydt[RICE2008_XXBPOSTR] = 0.5 * o.dSL + psi / duty_postr * o.hfT *
        (xprer + x0 - xpostr);                                                    /* eq. 30 */
    o.k_xprer = psi / duty_prer * (o.fappT + o.hbT);
    o.k_xpostr = psi / duty_postr * o.hfT;

    o.TropTot = rice2008_trop_tot_uM(p, y);
    if (out)
        *out = o;
    return o.F_active;
}

/* Exact solution over dt of y' = b - a y with a, b frozen (a >= 0). */
static double relax(double y, double a, double b, double dt)
{
    if (a > 0.0)
        return y + (b - a * y) * (-expm1(-a * dt)) / a;
    return y + b * dt;
}

double rice2008_step(const rice2008_params *p, double y[RICE2008_N_STATES],
                     double Ca_uM, int *released, double dt_ms)
{
    const double *v = p->v;
    double d[RICE2008_N_STATES];
    rice2008_eval_out o;
    const int was_released = released ? *released : 0;
    rice2008_rhs(p, y, Ca_uM, was_released, d, &o);
    double y1[RICE2008_N_STATES];

    /* Troponin (eqs. 1-2): exact for frozen Ca. */
    y1[RICE2008_TRPNCAL] = relax(y[RICE2008_TRPNCAL], o.k_trpnL, p->konT * Ca_uM, dt_ms);
    y1[RICE2008_TRPNCAH] = relax(y[RICE2008_TRPNCAH], o.k_trpnH, p->konT * Ca_uM, dt_ms);
    /* N_NoXB/P_NoXB (eqs. 7-8): exact two-state solution, sum conserved. */
    const double S = y[RICE2008_N_NOXB] + y[RICE2008_P_NOXB];
    y1[RICE2008_P_NOXB] = relax(y[RICE2008_P_NOXB], o.kn_pT + o.kp_nT, o.kn_pT * S, dt_ms);
    y1[RICE2008_N_NOXB] = S - y1[RICE2008_P_NOXB];
    /* N, XBPreR, XBPostR (eqs. 14, 16, 17): each relaxes along its own
     * decay rate (P = 1 - N - XBs expanded), the others held. gxbT reaches
     * 0.07 e^8 = 209 /ms when xXBPostR falls to 0, which forward Euler
     * could not take at dt 0.01 ms. */
    const double N = y[RICE2008_N], prer = y[RICE2008_XBPRER], postr = y[RICE2008_XBPOSTR];
    y1[RICE2008_N] = relax(N, o.kn_pT + o.kp_nT, o.kp_nT * (1.0 - prer - postr), dt_ms);
    y1[RICE2008_XBPRER] = relax(prer, o.fappT + o.gappT + o.hfT,
                                o.fappT * (1.0 - N - postr) + o.hbT * postr, dt_ms);
    y1[RICE2008_XBPOSTR] = relax(postr, o.hbT + o.gxbT, o.hfT * prer, dt_ms);

    /* SL and intf (eqs. 50-53): trapezoidal (Crank-Nicolson) in the
     * linear spring-damper (viscosity, series elasticity KSE, passive
     * stiffness K linearised at the start), active force explicit. With
     * s = SL1 - SL: s (mass + dt visc / 2 + dt^2 K / 4) =
     * dt (intf + dt dintf / 2 - visc (SL - SL0)). Backward Euler here
     * damped the lightly damped mass-spring oscillation numerically by
     * about K dt / (2 mass) per ms, as much as the viscosity does. */
    double vel = 0.0;
    y1[RICE2008_SL] = y[RICE2008_SL];
    y1[RICE2008_INTF] = y[RICE2008_INTF];
    if (sl_moves(p, was_released)) {
        double k_pass;
        passive_force(v, y[RICE2008_SL], &k_pass);
        const double K = k_pass + (p->mode == RICE2008_MODE_ISOMETRIC_SE ? v[RICE2008_P_KSE] : 0.0);
        double s = 0.0;
        if (y[RICE2008_SL] > v[RICE2008_P_SLMIN] && y[RICE2008_SL] <= v[RICE2008_P_SLMAX])
            s = dt_ms * (y[RICE2008_INTF] + 0.5 * dt_ms * d[RICE2008_INTF] -
                         v[RICE2008_P_VISC] * (y[RICE2008_SL] - v[RICE2008_P_SL0])) /
                (v[RICE2008_P_MASS] + 0.5 * dt_ms * v[RICE2008_P_VISC] +
                 0.25 * dt_ms * dt_ms * K);
        double SL1 = y[RICE2008_SL] + s;
        if (SL1 > v[RICE2008_P_SLMAX]) SL1 = v[RICE2008_P_SLMAX];
        if (SL1 < v[RICE2008_P_SLMIN]) SL1 = v[RICE2008_P_SLMIN];
        s = SL1 - y[RICE2008_SL];
        y1[RICE2008_SL] = SL1;
        y1[RICE2008_INTF] = y[RICE2008_INTF] + dt_ms * (d[RICE2008_INTF] - 0.5 * K * s);
        vel = s / dt_ms;
    }

    /* Strains (eqs. 29-30): exact relaxation with the step's mean SL
     * velocity, so the strain follows the length change of the step. */
    const double x0 = v[RICE2008_P_X_0];
    const double xprer = y[RICE2008_XXBPRER], xpostr = y[RICE2008_XXBPOSTR];
    const double c_prer = o.k_xprer / (o.fappT + o.hbT); /* psi / duty_prer */
    y1[RICE2008_XXBPRER] = relax(xprer, o.k_xprer, 0.5 * vel + c_prer * o.hbT * (xpostr - x0), dt_ms);
    y1[RICE2008_XXBPOSTR] = relax(xpostr, o.k_xpostr, 0.5 * vel + o.k_xpostr * (xprer + x0), dt_ms);

    memcpy(y, y1, sizeof y1);
    const double F = rice2008_active_force(p, y);
    if (released && p->mode == RICE2008_MODE_ISOTONIC && !*released &&
        F >= v[RICE2008_P_F_AFTERLOAD])
        *released = 1;
    return F;
}
