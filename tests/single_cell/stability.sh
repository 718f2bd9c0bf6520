#!/usr/bin/env bash
# Stability of the coupled single cell (docs/results/single_cell.md): colman2013 + sac +
# rice2008 + cell_strain at the default dt (0.02 ms), stretched to SL 2.2 um
# for 2 s (pipelines/pace/colman2013_<set>_sac.yaml) and then paced BEATS
# beats at PERIOD ms. After the run, from the 1 ms probe trace: every value
# finite, SL strictly inside (SLmin, SLmax) = (1.4, 2.4) um, i.e. never on
# the module's clamp, V in [-100, 80] mV, Cai in (0, 0.01) mM, and F_active
# in [0, 1].
# Usage: stability.sh CARDEM SOURCE_DIR SET PERIOD_MS BEATS CLAMP
set -u
cardem=$1
src=$2
set_=$3
period=$4
beats=$5
clamp=$6
py=/usr/bin/python3
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }
cd "$src" || fail "no source directory $src"
dur=$($py -c "print(2000 + $beats * $period)")
t0=$(date +%s.%N)
"$cardem" run "pipelines/pace/colman2013_${set_}_sac.yaml" --quiet --threads 1 \
    --set "stages.ionic.clamp_Nai_Ki=$clamp" --set "stimuli.0.period_ms=$period" \
    --set "stimuli.0.count=$beats" --set "time.duration_ms=$dur" \
    --set "output.file=$tmp/run.h5" --set "output.final_state=$tmp/state.h5" 2>"$tmp/err" ||
    fail "run failed: $(cat "$tmp/err")"
t1=$(date +%s.%N)
"$py" - "$tmp/run.h5" "$set_" "$period" "$beats" "$clamp" "$t0" "$t1" <<'PY' || fail "bounds"
import sys, h5py, numpy as np
f = h5py.File(sys.argv[1], "r")
g = f["probes/cell"]
t = g["time_ms"][()]
x = {k: g[k][()] for k in ("Vm", "Cai", "SL", "F_active", "I_sac", "strain")}
for k, v in x.items():
    assert np.all(np.isfinite(v)), "%s not finite" % k
SL, V, Ca, F = x["SL"], x["Vm"], x["Cai"], x["F_active"]
assert SL.min() > 1.4 and SL.max() < 2.4, "SL left (1.4, 2.4): [%g, %g]" % (SL.min(), SL.max())
assert V.min() >= -100 and V.max() <= 80, "V range [%g, %g]" % (V.min(), V.max())
assert Ca.min() > 0 and Ca.max() < 0.01, "Cai range [%g, %g] mM" % (Ca.min(), Ca.max())
assert F.min() >= 0 and F.max() <= 1, "F_active range [%g, %g]" % (F.min(), F.max())
period, beats = float(sys.argv[3]), int(sys.argv[4])
paced = t >= 2000
ups = np.sum((V[paced][1:] > 0) & (V[paced][:-1] <= 0))
print("ok: %s clamp_Nai_Ki=%s, %d beats at %g ms: SL [%.4f, %.4f] um, V [%.1f, %.1f] mV, "
      "Cai max %.3g uM, F max %.3f, %d upstrokes through 0 mV; run %.1f s"
      % (sys.argv[2], sys.argv[5], beats, period, SL.min(), SL.max(), V.min(), V.max(), Ca.max() * 1e3,
         F.max(), ups, float(sys.argv[7]) - float(sys.argv[6])))
PY
