/* test_sac_charge.c — the SAC's charge in the CRN-family kernel's
 * concentrations: I_SAC, equally permeable to Na+, K+ and
 * Ca2+, is split into equal current thirds (docs/results/single_cell.md,
 * "SAC charge split"): per step dNai = dKi = -dt I_SAC / (3 F V_i) and
 * d(total myoplasmic Ca2+) = -dt I_SAC / (6 F V_i), so the charge
 * invariant crn1998_charge_mM stays constant with a SAC current (it
 * drifted by I_SAC / (F V_i) per ms before). Compiles the kernel source. */
#include <check.h>
#include <math.h>
#include <stdlib.h>

#include "crn1998_model.h"

static const double I_SAC_PA = -20.0; /* the resting SAC at SL 2.2 um */

/* Myoplasmic total Ca2+ (free + troponin + calmodulin, eqs. 73-74). */
static double cyto_total(const crn1998_params *p, double c)
{
    return c + p->TRPN_max * c / (c + p->Km_TRPN) + p->CMDN_max * c / (c + p->Km_CMDN);
}

START_TEST(one_step_split_in_thirds)
{
    crn1998_params p;
    crn1998_default_params(&p);
    const double dt = 0.02, FVi = p.F * 0.68 * p.V_cell_um3; /* C/mmol um^3: pA -> mM/ms */
    for (int scheme = 0; scheme < 3; scheme++) {
        p.scheme = scheme;
        double y0[CRN1998_N_STATES], y1[CRN1998_N_STATES];
        crn1998_initial_state(y0);
        crn1998_initial_state(y1);
        crn1998_step(&p, y0, dt, 0.0, 0.0, 0.0);
        crn1998_step(&p, y1, dt, 0.0, 0.0, I_SAC_PA);
        const double third = -dt * I_SAC_PA / (3.0 * FVi); /* mM, > 0: inward brings ions in */
        const double dNa = y1[CRN1998_NAI] - y0[CRN1998_NAI], dK = y1[CRN1998_KI] - y0[CRN1998_KI];
        const double dCa = cyto_total(&p, y1[CRN1998_CAI]) - cyto_total(&p, y0[CRN1998_CAI]);
        if (scheme == CRN1998_SCHEME_RL2)
            continue; /* its second evaluation sees the changed V: shares are checked by charge below */
        ck_assert_msg(fabs(dNa - third) < 1e-6 * third, "scheme %d: dNai %.6g, expected %.6g", scheme, dNa, third);
        ck_assert_msg(fabs(dK - third) < 1e-6 * third, "scheme %d: dKi %.6g, expected %.6g", scheme, dK, third);
        ck_assert_msg(fabs(dCa - 0.5 * third) < 1e-3 * third, "scheme %d: dCa_total %.6g, expected %.6g",
                      scheme, dCa, 0.5 * third);
    }
}
END_TEST

START_TEST(charge_conserved_with_a_sac_current)
{
    for (int scheme = 0; scheme < 3; scheme++) {
        crn1998_params p;
        crn1998_default_params(&p);
        p.scheme = scheme;
        double y[CRN1998_N_STATES];
        crn1998_initial_state(y);
        const double q0 = crn1998_charge_mM(&p, y);
        const double dt = 0.02;
        /* 1 s: one stimulated beat (2 nA, 2 ms) under a constant SAC. */
        for (int k = 0; k < 50000; k++)
            crn1998_step(&p, y, dt, k < 100 ? 2000.0 : 0.0, 0.0, I_SAC_PA);
        const double drift = crn1998_charge_mM(&p, y) - q0;
        const double unsplit = -I_SAC_PA * 1000.0 / (p.F * 0.68 * p.V_cell_um3); /* mM per s without it */
        ck_assert_msg(fabs(drift) < 1e-9, "scheme %d: charge drift %.3g mM over 1 s (unsplit: %.3g)", scheme,
                      drift, unsplit);
        ck_assert(unsplit > 1e-3); /* the test could see a missing split */
    }
}
END_TEST

START_TEST(zero_sac_changes_nothing)
{
    crn1998_params p;
    crn1998_default_params(&p);
    double a[CRN1998_N_STATES], b[CRN1998_N_STATES];
    crn1998_initial_state(a);
    crn1998_initial_state(b);
    for (int k = 0; k < 20000; k++) {
        crn1998_step(&p, a, 0.02, k < 100 ? 2000.0 : 0.0, 0.0, 0.0);
        crn1998_step(&p, b, 0.02, k < 100 ? 2000.0 : 0.0, 0.0, -0.0); /* G = 0 below E gives -0.0 */
    }
    for (int s = 0; s < CRN1998_N_STATES; s++)
        ck_assert_msg(a[s] == b[s], "state %d differs", s);
}
END_TEST

int main(void)
{
    Suite *s = suite_create("sac_charge");
    TCase *tc = tcase_create("split");
    tcase_set_timeout(tc, 60);
    tcase_add_test(tc, one_step_split_in_thirds);
    tcase_add_test(tc, charge_conserved_with_a_sac_current);
    tcase_add_test(tc, zero_sac_changes_nothing);
    suite_add_tcase(s, tc);
    SRunner *sr = srunner_create(s);
    srunner_run_all(sr, CK_NORMAL);
    int failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed ? EXIT_FAILURE : EXIT_SUCCESS;
}
