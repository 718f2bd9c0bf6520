# colman2013 calibrated control: written by
#   PYTHONPATH=build/python /usr/bin/python3 studies/calibrate_colman2013.py fit
# (Nelder-Mead on the targets of docs/models/calibration.md; do not edit by hand).
# Put it before the remodelling file: params: [ionic/colman2013/calibrated.yaml,
# ionic/colman2013/af3.yaml]; reconstruction.yaml holds the uncalibrated values.
# Objective 110.5863 after 89 evaluations; residuals (in tolerances): M0_rest -5.83, M_rest -6.69, M_short -1.41, M0_APD90 -1.56, M_M0_APD90 5.24
g_K1: 0.09448 nS/pF   # reconstruction 0.1, range 0.045-0.18
g_bNa: 0.0006748 nS/pF   # reconstruction 0.000674438, range 0.000674438-0.004
g_CaL: 0.1319 nS/pF   # reconstruction 0.12375, range 0.0619-0.2475
I_up_max: 0.009981 mM/ms   # reconstruction 0.005, range 0.0025-0.01
