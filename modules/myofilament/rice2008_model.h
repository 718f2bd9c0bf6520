/*
 * rice2008_model.h — equations of the Rice, Wang, Bers & de Tombe 2008
 * cardiac myofilament model (11 states), one cell at a time, with no
 * dependence on the cardem core. The module rice2008.c, the steady-state
 * force-pCa solver (rice2008_fpca.c), the refitting command and the tests
 * all compile this file, so what a simulation runs is what the validation
 * measures.
 *
 * Source of the equations: Rice JJ, Wang F, Bers DM, de Tombe PP. Biophys J
 * 95:2368-2390 (2008), equations 1-53 (numbers given at each formula in
 * rice2008_model.c), with the signs and constants of the CellML encoding
 * rice_wang_bers_detombe_2008_version01 (checked by its authors against
 * Rice's Matlab code) where the printed paper differs; every difference is
 * listed in docs/models/rice2008.md.
 *
 * Units: t in ms, lengths in um, [Ca2+] in uM inside the model (the module
 * converts the cardem field Cai from mM), rates in 1/ms (1/(uM ms) for
 * kon), forces normalised (Rice's "unit normalised force": 1 is the force of
 * a fully activated isosarcometric sarcomere at optimal overlap, eq. 35).
 */
#ifndef CARDEM_RICE2008_MODEL_H
#define CARDEM_RICE2008_MODEL_H

#include <cardem/module.h>

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/** Index of each state in a per-cell state vector y[RICE2008_N_STATES]. */
typedef enum {
    RICE2008_SL = 0,        /**< sarcomere length, um */
    RICE2008_INTF = 1,      /**< integral of the net force, normalised force ms */
    RICE2008_TRPNCAL = 2,   /**< fraction of low-affinity troponin with Ca2+, 1 */
    RICE2008_TRPNCAH = 3,   /**< fraction of high-affinity troponin with Ca2+, 1 */
    RICE2008_N_NOXB = 4,    /**< non-permissive RUs without nearby XBs, 1 */
    RICE2008_P_NOXB = 5,    /**< permissive RUs without nearby XBs, 1 */
    RICE2008_N = 6,         /**< non-permissive RUs (N_XB), 1 */
    RICE2008_XBPRER = 7,    /**< pre-rotated strongly bound XBs, 1 */
    RICE2008_XBPOSTR = 8,   /**< post-rotated (force-generating) XBs, 1 */
    RICE2008_XXBPRER = 9,   /**< mean distortion of XBPreR, um */
    RICE2008_XXBPOSTR = 10, /**< mean distortion of XBPostR, um */
    RICE2008_N_STATES = 11  /**< number of states (not a state) */
} rice2008_state;

/** How the sarcomere length moves (Rice 2008 eqs. 50-53). */
typedef enum {
    RICE2008_MODE_ISOSARCOMETRIC = 0, /**< dSL/dt = 0, SL = SL0 (eq. 50) */
    RICE2008_MODE_ISOMETRIC_SE = 1,   /**< fixed muscle length, series
                                           elastic element KSE (eq. 53) */
    RICE2008_MODE_ISOTONIC = 2        /**< constant load F_afterload after
                                           release (see rice2008_release) */
} rice2008_mode;

/** When an isotonic cell is released (parameter "release"). */
typedef enum {
    RICE2008_RELEASE_ON_FORCE = 0, /**< held at SL0 until F_active reaches
                                        F_afterload (Rice's afterloaded twitch) */
    RICE2008_RELEASE_AT_START = 1  /**< free from t = 0: the load stretches
                                        the resting cell (paper 2.1.2) */
} rice2008_release;

/** Position of each parameter in rice2008_param_decls (and in the module's
 *  ctx->params): the module's parameter table is this table. */
typedef enum {
    RICE2008_P_T_C = 0,
    RICE2008_P_Q_KON, RICE2008_P_Q_KOFF, RICE2008_P_Q_KN_P, RICE2008_P_Q_KP_N,
    RICE2008_P_Q_FAPP, RICE2008_P_Q_GAPP, RICE2008_P_Q_HF, RICE2008_P_Q_HB,
    RICE2008_P_Q_GXB,
    RICE2008_P_LEN_THIN, RICE2008_P_LEN_THICK, RICE2008_P_LEN_HBARE,
    RICE2008_P_KON, RICE2008_P_KOFFL, RICE2008_P_KOFFH, RICE2008_P_KOFFMOD,
    RICE2008_P_PERM50, RICE2008_P_NPERM, RICE2008_P_KN_P, RICE2008_P_KP_N,
    RICE2008_P_FAPP, RICE2008_P_GAPP, RICE2008_P_GSLMOD, RICE2008_P_HF,
    RICE2008_P_HFMDC, RICE2008_P_HB, RICE2008_P_HBMDC, RICE2008_P_GXB,
    RICE2008_P_SIGMAP, RICE2008_P_SIGMAN, RICE2008_P_XBMODSP,
    RICE2008_P_X_0, RICE2008_P_XPSI,
    RICE2008_P_SL_REST, RICE2008_P_PCON_T, RICE2008_P_PEXP_T,
    RICE2008_P_COLLAGEN, RICE2008_P_SL_C, RICE2008_P_PCON_C, RICE2008_P_PEXP_C,
    RICE2008_P_MODE, RICE2008_P_SL0, RICE2008_P_SLMIN, RICE2008_P_SLMAX,
    RICE2008_P_MASS, RICE2008_P_VISC, RICE2008_P_KSE, RICE2008_P_F_AFTERLOAD,
    RICE2008_P_RELEASE,
    RICE2008_P_TROP_CONC,
    RICE2008_P_CELL_REST_LENGTH, RICE2008_P_SL_CELL_REST,
    RICE2008_P_SIMD,
    RICE2008_P_COUNT /**< number of parameters (not a parameter) */
} rice2008_param;

/** The parameter table: name, unit, default (Rice's rat values, CellML
 *  digits), range and source of every constant. */
extern const cardem_param_decl rice2008_param_decls[RICE2008_P_COUNT];

/** Model constants, one double per parameter in table order, plus what
 *  rice2008_params_prepare derives from them. */
typedef struct {
    double v[RICE2008_P_COUNT]; /**< values, indexed by rice2008_param */
    /* Derived by rice2008_params_prepare (do not set). */
    double konT, koffLT, koffHT;          /**< eqs. 4-6, 1/(uM ms), 1/ms */
    double kn_pQ, kp_nQ;                  /**< kn_p, kp_n times Q10 term (eqs. 11, 13) */
    double fappT, gappQ, hfQ, hbQ, gxbQ;  /**< rates times species and Q10 (eqs. 18-25) */
    double Fnordv;  /**< normalisation: kxb x_0 XBPostR_max (eqs. 34-35) */
    double XBmax;   /**< XBPreR_max + XBPostR_max (eqs. 33-34, 36) */
    double F_preload; /**< F_passive(SL0) (eq. 52) */
    int mode;       /**< rice2008_mode */
} rice2008_params;

/** Fill p with the defaults of rice2008_param_decls and prepare it. */
void rice2008_default_params(rice2008_params *p);

/** Set p->v from values[RICE2008_P_COUNT] (table order) and prepare it. */
void rice2008_params_from_array(rice2008_params *p, const double *values);

/** Recompute the derived members after changing p->v. */
void rice2008_params_prepare(rice2008_params *p);

/** Index of the parameter called name, or -1. */
int rice2008_param_index(const char *name);

/** Name of state i ("SL", "intf", ...); NULL when out of range. */
const char *rice2008_state_name(int i);

/** Unit of state i; NULL when out of range. */
const char *rice2008_state_unit(int i);

/** Rice's initial state (CellML / Rice Table 2 at diastolic Ca) with
 *  SL = SL0 and xXBPostR = x_0. */
void rice2008_initial_state(const rice2008_params *p, double y[RICE2008_N_STATES]);

/** What one evaluation of the model yields besides the derivatives. */
typedef struct {
    double F_active;   /**< normalised active force (eq. 35), 1 */
    double F_passive;  /**< normalised passive force (eqs. 47-49), 1 */
    double F_afterload;/**< afterload term of eq. 51 as used, 1 */
    double dSL;        /**< dSL/dt (eq. 50), um/ms */
    double TropTot;    /**< apparent Ca2+ bound to troponin (eqs. 37, 56), uM */
    /* Frozen-rate data the step uses (diagonal decay rates, 1/ms). */
    double k_trpnL, k_trpnH;  /**< konT Ca + koffLT, konT Ca + koffHT */
    double kn_pT, kp_nT;      /**< eqs. 11, 13 */
    double fappT, gappT, hfT, hbT, gxbT; /**< eqs. 18-25 */
    double k_xprer, k_xpostr; /**< decay rates of the two strains (eqs. 29-30) */
    double dintf_explicit;    /**< active and passive part of d(intf)/dt */
} rice2008_eval_out;

/**
 * Right-hand side at state y and [Ca2+] Ca_uM: fills dydt (all 11; SL and
 * intf follow the mode: isosarcometric and an unreleased isotonic cell
 * have dSL/dt = d(intf)/dt = 0). released: isotonic only, nonzero once the
 * cell has been released. out may be NULL. Returns F_active.
 */
double rice2008_rhs(const rice2008_params *p, const double y[RICE2008_N_STATES],
                    double Ca_uM, int released, double dydt[RICE2008_N_STATES],
                    rice2008_eval_out *out);

/**
 * Advance one cell by dt_ms in place, all rates frozen at the start of the
 * step: exact exponential update of each state's own linear decay
 * (troponin, the N_NoXB/P_NoXB pair conserving its sum, N, XBPreR,
 * XBPostR, both strains) with the other states' terms held, and a
 * linearly implicit (backward Euler) update of the SL/intf spring-damper
 * (viscosity, KSE, passive stiffness) with the active force explicit. For
 * the isotonic mode *released latches to 1 when F_active reaches
 * F_afterload. Returns F_active after the step.
 */
double rice2008_step(const rice2008_params *p, double y[RICE2008_N_STATES],
                     double Ca_uM, int *released, double dt_ms);

/** Apparent Ca2+ bound to troponin of state y (eqs. 36-37, 56), uM of
 *  myoplasm: what two-way coupling exchanges with the cell model. */
double rice2008_trop_tot_uM(const rice2008_params *p, const double y[RICE2008_N_STATES]);

/** Normalised active force of state y (eq. 35), 1. */
double rice2008_active_force(const rice2008_params *p, const double y[RICE2008_N_STATES]);

/** Largest dt (ms) rice2008_step accepts. The stiff terms are exact or
 *  implicit, so nothing blows up (no NaN measured up to 10 ms), but the
 *  explicit active-force feedback on SL and the frozen rates make the
 *  output meaningless near 1 ms (max force error 20-100% at 1 ms, 96-145%
 *  at 2 ms); at 0.1 ms it is 0.35-2.7% (docs/models/rice2008.md). */
#define RICE2008_DT_MAX_MS 0.1

#ifdef __cplusplus
}
#endif

#endif /* CARDEM_RICE2008_MODEL_H */
