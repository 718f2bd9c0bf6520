#!/usr/bin/python3
"""cardem.cv on synthetic plane waves of known speed (fibres layout with
per-fibre offsets): the fit to 1e-6 relative, the paper's row method to the
row-time precision; bad input exits 2 with one line."""
import json
import os
import shutil

import numpy as np

from common import bad, bad_sub, ok, sub, workdir
import synth

W = workdir()
P = lambda name: os.path.join(W, name)  # noqa: E731


def cv_json(path, *args):
    return json.loads(ok("cv", path, "--json", *args))


def close(a, b, rel, what):
    assert abs(a - b) <= rel * abs(b), f"{what}: {a} vs {b} (rel {abs(a - b) / abs(b):.3g} > {rel})"


# 1. Along the fibres, downwards (S1 at the top), 0.62 m/s.
T = synth.fibres(60, 80, seed=7)
synth.write(P("along.h5"), T, synth.plane_wave(T, 0.62, -90.0))
r = cv_json(P("along.h5"))
close(r["fit"]["speed_m_s"], 0.62, 1e-6, "along fit speed")
close(r["fit"]["vy_m_s"], -0.62, 1e-6, "along fit vy")
assert abs(r["fit"]["angle_deg"] + 90) < 1e-6 and r["fit"]["rms_ms"] < 1e-9, r["fit"]
close(r["paper"]["cv_m_s"], 0.62, 1e-9, "along paper CV")
assert r["paper"]["towards"] == "-y" and r["paper"]["lines"] == [24, 55], r["paper"]
text = ok("cv", P("along.h5"))
assert "CV 0.62 m/s" in text and "speed 0.62 m/s" in text, text

# 2. Across the fibres from the left edge, 0.105 m/s (about 6 times slower).
T2 = synth.fibres(150, 30, seed=8)
synth.write(P("across.h5"), T2, synth.plane_wave(T2, 0.105, 0.0))
r = cv_json(P("across.h5"), "--direction", "across", "--at", "0.6,1.8")
close(r["fit"]["speed_m_s"], 0.105, 1e-6, "across fit speed")
close(r["fit"]["vx_m_s"], 0.105, 1e-6, "across fit vx")
close(r["paper"]["cv_m_s"], 0.105, 1e-9, "across paper CV")
assert r["paper"]["towards"] == "+x", r["paper"]

# 3. Oblique wave: both components of v = (a, b) / (a^2 + b^2).
synth.write(P("oblique.h5"), T, synth.plane_wave(T, 0.3, -60.0))
r = cv_json(P("oblique.h5"))
close(r["fit"]["speed_m_s"], 0.3, 1e-6, "oblique speed")
close(r["fit"]["vx_m_s"], 0.3 * np.cos(np.radians(-60)), 1e-6, "oblique vx")
close(r["fit"]["vy_m_s"], 0.3 * np.sin(np.radians(-60)), 1e-6, "oblique vy")
close(r["fit"]["axis_cv_m_s"], 0.3 / np.sin(np.radians(60)), 1e-6, "oblique axis CV (1/|dt/dy|)")

# 4. Row-time precision: times rounded to a 0.02 ms grid plus 0.05 ms noise;
# each row mean is then good to dt/2 + 3 sd/sqrt(n), so the paper CV is
# good to that over the time between the rows.
rng = np.random.default_rng(1)
t = synth.plane_wave(T, 0.62, -90.0) + rng.normal(0, 0.05, T["x"].size)
t = np.round(t / 0.02) * 0.02
synth.write(P("noisy.h5"), T, t)
r = cv_json(P("noisy.h5"))
p = r["paper"]
bound = 2 * (0.01 + 3 * 0.05 / np.sqrt(min(p["cells"]))) / p["time_ms"]
close(p["cv_m_s"], 0.62, bound, "noisy paper CV")
close(r["fit"]["speed_m_s"], 0.62, 2e-3, "noisy fit speed")
assert 0.03 < r["fit"]["rms_ms"] < 0.07, r["fit"]

# 5. Stimulated cells (from /meta/pipeline_text) are left out: the top 8
# rows fire at 1-3 ms whatever their position; the answers do not change.
t = synth.plane_wave(T, 0.62, -90.0, t0=20.0)
top = T["iy"] >= 72
t[top] = 1.0 + 2.0 * rng.random(top.sum())
pipe = ("tissue: {layout: fibres, cells_x: 60, cells_y: 80}\ntime: {duration_ms: 100, dt_ms: 0.02}\n"
        "stimuli:\n  - {name: s1, t_ms: 1, duration_ms: 2, amplitude_nA: 2, region: {y_cells: [70, 80]}}\n")
synth.write(P("stim.h5"), T, t, pipeline=pipe, overrides="stimuli.0.region.y_cells=[72, 80]\n")
r = cv_json(P("stim.h5"), "--margin", "0.05")
assert r["stimulated_cells"] == 8 * 60 and r["stim_exclusion"] == "on", r
close(r["fit"]["speed_m_s"], 0.62, 1e-6, "fit with stimulated cells excluded")
# The same region as a map file (one label per cell) beside the pipeline.
np.savetxt(P("top.txt"), top.astype(int), fmt="%d")
synth.write(P("map.h5"), T, t, pipeline=pipe.replace("{y_cells: [70, 80]}", "{map: top.txt, label: 1}"),
            pipeline_path=P("p.yaml"))
r = cv_json(P("map.h5"), "--margin", "0.05")
assert r["stimulated_cells"] == 8 * 60, r
close(r["fit"]["speed_m_s"], 0.62, 1e-6, "fit with a map region excluded")
r = cv_json(P("stim.h5"), "--margin", "0.05", "--no-stim-exclusion")
assert abs(r["fit"]["speed_m_s"] - 0.62) > 1e-3, "the stimulated cells should spoil the fit when kept"

# 6. Bad input: exit 2, one line, naming the file.
synth.write(P("noact.h5"), T)
bad_sub("cv", P("noact.h5"), want=(P("noact.h5"), "no /analysis/activation/t_first_ms",
                                  "add the activation module to stages.analysis"))
bad("cv", P("missing.h5"), want=(P("missing.h5"), "no such file"))
with open(P("text.h5"), "w") as fh:
    fh.write("not hdf5\n")
bad("cv", P("text.h5"), want=(P("text.h5"), "not an HDF5 file"))
synth.write(P("nan.h5"), T, np.full(T["x"].size, np.nan))
bad("cv", P("nan.h5"), want=(P("nan.h5"), "no cell was activated"))
bad("cv", P("along.h5"), "--at", "1,900", want=("outside the tissue",))
bad_sub("cv", P("along.h5"), "--bogus", want=("unrecognized arguments",))
p = sub("cv", P("along.h5"))
assert p.returncode == 0 and "CV 0.62 m/s" in p.stdout, (p.returncode, p.stdout, p.stderr)
shutil.rmtree(W)
print("ok: cardem.cv along/across/oblique fit to 1e-6, paper method, noise bound, stimulus exclusion, bad input")
