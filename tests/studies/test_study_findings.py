#!/usr/bin/python3
"""studies/study.py's judgement of the study's findings (findings_lines) on
rows of known values: a difference beyond the uncertainty in the finding's
direction is reproduced, one against it or within it is not, "~" holds
within the uncertainty; a missing case or value, and a spiral measure of a
case without re-entry (block, single wave), are not decidable. The
uncertainties: CV from the convergence rows (at least 1 %), DF from the
probe spread or the dt/2 change (at least 0.1 Hz), counts 1, the rest 10 %.

usage: test_study_findings.py"""
import sys

from common import STUDIES, module

sys.path.insert(0, STUDIES)   # study.py imports four_cases from its own directory
st = module("study.py")


def row(case, outcome="sustained_spiral", **kw):
    r = {"case": case, "outcome": outcome, "cv_along_cm_s": 60.0, "df_cell1_hz": 6.0, "df_probe_spread_hz": 0.05,
         "tip_speed_cm_s": 20.0, "meander_area_mm2": 100.0, "tips_10ms": 10, "strain_min": None,
         "strain_max": None, "shortening_pct": None}
    r.update(kw)
    return r


def verdicts(rows, conv=()):
    """{finding text: (values cell, verdict cell)} of findings_lines."""
    out = {}
    for ln in st.findings_lines(rows, list(conv)):
        cells = [c.strip() for c in ln.split("|")[1:-1]]
        if len(cells) == 6 and cells[0] not in ("finding", "---"):
            out[cells[0]] = (cells[3], cells[5])
    return out


rows = [row("E", cv_along_cm_s=58.4, df_cell1_hz=6.08, df_probe_spread_hz=0.19, tips_10ms=31, tip_speed_cm_s=21.5,
            meander_area_mm2=134.8, outcome="transient_reentry"),
        row("M", cv_along_cm_s=55.0, df_cell1_hz=6.05, tips_10ms=40, tip_speed_cm_s=21.9, meander_area_mm2=200.0,
            strain_min=-0.08, strain_max=0.01, shortening_pct=8.0),
        row("ER", cv_along_cm_s=58.6, tips_10ms=29),
        row("MR", "block", cv_along_cm_s=58.5, strain_min=-0.01, strain_max=0.002, shortening_pct=1.5)]
conv = [{"case": "E", "rows": [{"quantity": "CV along", "relative": 0.02, "difference": 1.2},
                               {"quantity": "DF cell 1", "relative": 0.01, "difference": 0.3}]}]
v = verdicts(rows, conv)
# CV: 55.0 < 58.4 by 3.4, beyond 2 % of 58.4 (1.17): reproduced; the uncertainty names its source
assert v["MEF slows conduction in normal tissue"] == ("55 vs 58.4", "reproduced"), v
# ~: MR 58.5 vs ER 58.6 within 2 %
assert v["MEF barely changes conduction with AF remodelling"][1] == "reproduced", v
assert v["AF remodelling with AF3 does not reduce the CV"][1] == "reproduced", v
# DF: 6.05 vs 6.08 is within the dt/2 change 0.3 Hz: not reproduced ("<" needs more than the uncertainty)
assert v["MEF lowers the dominant frequency (control)"][1] == "**not reproduced**", v
# tips: 40 > 31 + 1; speed 21.9 vs 21.5 within 10 %: not reproduced; meander 200 > 134.8 + 20
assert v["MEF destabilises the spiral: more tips (control)"][1] == "reproduced", v
assert v["MEF raises the tip speed (control)"][1] == "**not reproduced**", v
assert v["MEF raises the meander area (control)"][1] == "reproduced", v
# ER 29 < E 31 by 2 > 1 tip
assert v["AF remodelling stabilises the spiral: fewer tips"][1] == "reproduced", v
# MR is a block: no spiral measure compares, the mechanical ones do
for f in ("MEF raises the tip speed (AF3)", "MEF destabilises the spiral: more tips (AF3)",
          "MEF lowers the dominant frequency (AF3)"):
    assert v[f][1].startswith("not decidable (no re-entry to compare: MR block, ER sustained spiral"), (f, v[f])
assert v["AF remodelling reduces contraction"] == ("1.5 vs 8", "reproduced"), v
assert v["AF remodelling reduces the strain drastically"][1] == "reproduced", v
# ER_bosch absent: not decidable
assert v["AF remodelling after Bosch reduces the CV"][1] == "not decidable (a case or value missing)", v
# without convergence rows the CV uncertainty is 1 %: 58.4 vs 57.9 (0.86 %) is then "~", not "<"
rows[1]["cv_along_cm_s"] = 57.9
v = verdicts(rows)
assert v["MEF slows conduction in normal tissue"][1] == "**not reproduced**", v
print("study findings: ok")
