/*
 * colman_config.h — the CRN-family kernel configured as the colman2013
 * module configures it (control RA cell and AF3), for the tests and tools
 * that drive the kernel directly. test_colman2013's test_defaults checks
 * these values against the module's parameter table.
 */
#ifndef CARDEM_COLMAN_CONFIG_H
#define CARDEM_COLMAN_CONFIG_H

#include "crn1998_model.h"

/** The control RA cell with the module's defaults (Nai/Ki clamped, rl2,
 *  rate table; crn1998_step itself ignores rate_table and uses the direct
 *  rates, crn_run_stepper honours it). */
static inline void colman_params(crn1998_params *p)
{
    crn1998_default_params(p);
    p->kv_form = CRN1998_KV_MALECKAR2009;
    p->g_Na = 16.0;
    p->g_K1 = 0.1;
    p->g_to = 0.1652;
    p->g_Kur = 0.05874;
    p->g_Kr = 1.2 * 0.029411765;
    p->g_Ks = 0.12941176;
    /* g_bNa: CRN's (crn1998_default_params); MSCSF's 0.004 is unused there. */
    p->Ko = 4.5;
    p->clamp_Nai_Ki = 1;
    p->scheme = CRN1998_SCHEME_RL2;
    p->rate_table = 1;
}

/** AF3 (pipelines/params/ionic/colman2013/af3.yaml) on top of colman_params. */
static inline void af3_params(crn1998_params *p)
{
    colman_params(p);
    p->g_CaL *= 0.35;
    p->g_to *= 0.35;
    p->g_K1 *= 1.75;
}

/** The module's initial state: CRN's, Maleckar gates at rest, MSCSF's
 *  Nai 7.95 and Ki 143.103 mM (colman2013.c, COLMAN_NAI_MM/COLMAN_KI_MM). */
static inline void colman_initial_state(const crn1998_params *p, double y[CRN1998_N_STATES])
{
    crn1998_initial_state(y);
    crn1998_kv_gates_at_rest(p, y);
    y[CRN1998_NAI] = 7.95;
    y[CRN1998_KI] = 143.103;
}

#endif /* CARDEM_COLMAN_CONFIG_H */
