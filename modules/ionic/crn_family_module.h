/*
 * crn_family_module.h — the module-ABI half of every CRN-family ionic
 * module (courtemanche1998, colman2013): a population of cells stepped by
 * crn1998_step, states as structure of arrays, fields I_stim, I_gap, I_sac
 * in and Vm, Cai out. A module file declares its parameter table, turns the
 * parameter values into a crn_family_setup and hands the ops below to its
 * descriptor; nothing model-specific lives here.
 */
#ifndef CARDEM_CRN_FAMILY_MODULE_H
#define CARDEM_CRN_FAMILY_MODULE_H

#include "crn1998_model.h"

#include <cardem/module.h>

/** What a CRN-family module decides from its parameters. */
typedef struct {
    const char *module;      /**< module name, for messages */
    const char *doc;         /**< its documentation page, for messages */
    crn1998_params p;        /**< model constants */
    double y0[CRN1998_N_STATES]; /**< initial state of every cell */
    double vmax_error_mV_per_ms; /**< measured V_max overestimate per ms of
                                      dt with rush_larsen, for the accuracy
                                      warning; 0: none measured (the
                                      warning, and that of the other
                                      schemes, gives no number) */
    int publish_dVdt;        /**< nonzero: publish the diagnostic state
                                  array "dVdt" (mV/ms), dV/dt from the
                                  right-hand side at the start of the last
                                  step; overwritten every step, so restoring
                                  it changes nothing */
    int simd;                /**< crn_family_simd: whether and how wide
                                  the rl2 table step may run on several
                                  cells per vector (crn1998_simd.h); off:
                                  always the scalar crn1998_step_k */
    int troponin;            /**< crn_family_troponin: whose troponin
                                  buffers the myoplasmic Ca2+ */
} crn_family_setup;

/** The vector step (parameter `simd`, in its choice order). */
typedef enum {
    CRN_SIMD_OFF = 0,    /**< the scalar step always */
    CRN_SIMD_AUTO = 1,   /**< the widest the CPU runs: 8 lanes with
                              AVX-512F/DQ, else 4 with AVX2 + FMA, else
                              the scalar step */
    CRN_SIMD_AVX2 = 2,   /**< 4 lanes; refused where the CPU lacks them */
    CRN_SIMD_AVX512 = 3, /**< 8 lanes; refused where the CPU lacks them */
} crn_family_simd;

/** Who owns the troponin Ca2+ buffer (parameter `troponin`). */
typedef enum {
    CRN_TROPONIN_AUTO = 0,       /**< the myofilament's when a module writes
                                      J_TRPN for every cell, else the ionic
                                      model's own (none of the cells: own;
                                      some only: refused) */
    CRN_TROPONIN_IONIC = 1,      /**< the model's own rapid buffer
                                      (TRPN_max, Km_TRPN); J_TRPN ignored:
                                      Ca2+ flows one way, to the myofilament */
    CRN_TROPONIN_MYOFILAMENT = 2 /**< the myofilament's: the own buffer is
                                      removed and -dt J_TRPN enters the
                                      myoplasmic Ca2+ every step (two-way);
                                      refused without a J_TRPN writer */
} crn_family_troponin;

/** Parameter declaration of the troponin owner (crn_family_setup.troponin),
 *  shared by the CRN-family modules. */
#define CRN_FAMILY_TROPONIN_PARAM                                               \
    {"troponin", CARDEM_PARAM_CHOICE, CRN_TROPONIN_AUTO, "1", 0.0, 2.0,         \
     "who buffers Ca2+ on troponin: auto (the myofilament when one writes "    \
     "J_TRPN, two-way Ca2+ coupling; else the ionic model), ionic (own "       \
     "buffer, one-way coupling), myofilament (two-way; needs J_TRPN); "        \
     "docs/models/rice2008.md, 'Troponin Ca2+ feedback'",                     \
     "auto|ionic|myofilament"}

/** Parameter declaration of the Nai/Ki clamp (crn1998_params.clamp_Nai_Ki),
 *  shared by the CRN-family modules; `dflt` 0 or 1, `why` says why that
 *  default for this model. */
#define CRN_FAMILY_CLAMP_PARAM(dflt, why)                                       \
    {"clamp_Nai_Ki", CARDEM_PARAM_BOOL, (dflt), "1", 0.0, 1.0,                  \
     "hold Nai and Ki at the values the cell starts from (dNai/dt = dKi/dt "   \
     "= 0); " why, NULL}

/** Parameter declaration of the time-stepping scheme
 *  (crn1998_params.scheme, choices CRN1998_SCHEMES), shared by the
 *  CRN-family modules; `dflt` a crn1998_scheme value. */
#define CRN_FAMILY_SCHEME_PARAM(dflt)                                           \
    {"scheme", CARDEM_PARAM_CHOICE, (dflt), "1", 0.0, 2.0,                      \
     "time stepping: rush_larsen (RL gates, forward Euler otherwise), euler "  \
     "(forward Euler on every state; dt <= the smallest gate time constant), " \
     "rl2 (second-order midpoint Rush-Larsen, two evaluations per step); "     \
     "errors and cost in docs/performance.md",                                 \
     CRN1998_SCHEMES}

/** Parameter declaration of the gate rates (crn1998_params.rate_table),
 *  shared by the CRN-family modules: direct formulas (0) or a table over V
 *  with linear interpolation (1); `dflt` one of them. */
#define CRN_FAMILY_RATES_PARAM(dflt)                                            \
    {"rates", CARDEM_PARAM_CHOICE, (dflt), "1", 0.0, 1.0,                       \
     "gate x_inf, tau and Rush-Larsen decays, and the V-only current "        \
     "factors: direct formulas, or a table over -100..80 mV every 0.05 mV "    \
     "with linear interpolation (faster; its error is in docs/performance.md)", \
     "direct|table"}

/** Parameter declaration of the vector step (crn_family_setup.simd,
 *  crn_family_simd), shared by the CRN-family modules: off (the scalar step
 *  always), auto (for scheme rl2 with rates table, 8 cells per AVX-512
 *  vector or 4 per AVX2 vector, the widest the CPU has, when the population
 *  has at least that many cells), avx2 or avx512 (that width, refused
 *  where the CPU lacks it); `dflt` a crn_family_simd. */
#define CRN_FAMILY_SIMD_PARAM(dflt)                                             \
    {"simd", CARDEM_PARAM_CHOICE, (dflt), "1", 0.0, 3.0,                        \
     "vector step: off (scalar, one cell at a time), auto (rl2 with rates "    \
     "table on 8 cells per AVX-512 vector or 4 per AVX2 + FMA vector, the "    \
     "widest the CPU has, when the population has at least that many "        \
     "cells), avx2 or avx512 (that width; refused where the CPU lacks it); "   \
     "not bit-identical to off, within rounding, 3-5x faster; "                \
     "docs/performance.md)",                                                   \
     "off|auto|avx2|avx512"}

/** The fields every CRN-family module declares (same table for all). */
extern const cardem_field_decl crn_family_fields[7];

/** create: check dt against the scheme's bound (crn_family_dt_max_ms),
 *  refusing with CARDEM_EUNSTABLE, the dt and the bound; warn above
 *  CRN1998_DT_ACCURATE_MS; allocate and set every cell to setup->y0. */
int crn_family_create(const cardem_module_ctx *ctx, const crn_family_setup *setup,
                      void **inst);
/** Largest dt (ms) the scheme setup->p.scheme accepts: crn1998_dt_max_ms
 *  (V, all schemes) and, for euler, the smallest gate time constant over
 *  CRN1998_TAU_SCAN_LO_MV..HI_MV at setup->y0. A one-line reason goes to
 *  why (size n) when not NULL. */
double crn_family_dt_max_ms(const crn_family_setup *setup, char *why, size_t n);
/** init: bind the fields, settle who owns troponin (removing the own
 *  buffer when the myofilament's takes over), write Vm and Cai. */
int crn_family_init(void *inst);
/** step: crn1998_step on every cell of the population, in parallel (4
 *  cells per vector, crn1998_step4_rl2_table, where `simd` allows it). */
int crn_family_step(void *inst, double t_ms, double dt_ms);
/** states: the 21 model states (names for the setup's Ito/IKur form), then
 *  "dVdt" when published. */
size_t crn_family_states(void *inst, cardem_state_array *out);
/** state_range (ABI 1.4): gates in [0, 1] (fractions of channels),
 *  concentrations in [0, inf) mM; V (checked by step) and dVdt unbounded. */
int crn_family_state_range(void *inst, size_t a, double *min_value, double *max_value);
/** restored: rebind and republish Vm and Cai. */
int crn_family_restored(void *inst);
/** destroy: free the instance. */
void crn_family_destroy(void *inst);

/** The ops of a CRN-family descriptor: its own create, the shared rest. */
#define CRN_FAMILY_OPS(create_fn)                                              \
    {                                                                          \
        .create = (create_fn), .init = crn_family_init, .step = crn_family_step, \
        .states = crn_family_states, .restored = crn_family_restored,          \
        .destroy = crn_family_destroy,                                         \
    }

#endif /* CARDEM_CRN_FAMILY_MODULE_H */
