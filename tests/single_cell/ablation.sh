#!/usr/bin/env bash
# Ablation without recompiling (docs/results/single_cell.md): the M case
# (pipelines/single_cell/M.yaml) without its sac stage (--set stages.sac=~) and M with
# --set stages.sac.G=0 give the same V (to round-off; in fact bit for bit),
# and M with the SAC differs from both. All three start from one short
# paced electro-mechanical state (2 s stretch + 2 beats of
# pipelines/pace/colman2013_control_sac.yaml).
# Usage: ablation.sh CARDEM SOURCE_DIR [clamp_Nai_Ki value]
set -u
cardem=$1
src=$2
clamp=${3:-true}
py=/usr/bin/python3
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }
cd "$src" || fail "no source directory $src"

mode=(--set "stages.ionic.clamp_Nai_Ki=$clamp")
"$cardem" run pipelines/pace/colman2013_control_sac.yaml --quiet --threads 1 "${mode[@]}" \
    --set time.duration_ms=4000 --set stimuli.0.count=2 \
    --set "output.file=$tmp/pace.h5" --set "output.final_state=$tmp/state.h5" 2>"$tmp/err" ||
    fail "short pacing run failed: $(cat "$tmp/err")"
from=()
for s in ionic sac myofilament; do from+=(--set "stages.$s.initial_state=$tmp/state.h5"); done

# M without the sac stage: one --set removes it (a YAML null drops a key).
nosac=(--set stages.sac=~)
for s in ionic myofilament; do nosac+=(--set "stages.$s.initial_state=$tmp/state.h5"); done

beat=(--quiet --threads 1 "${mode[@]}" --set time.duration_ms=600)
"$cardem" run pipelines/single_cell/M.yaml "${beat[@]}" "${from[@]}" --set "output.file=$tmp/sac.h5" 2>"$tmp/err" ||
    fail "M failed: $(cat "$tmp/err")"
"$cardem" run pipelines/single_cell/M.yaml "${beat[@]}" "${from[@]}" --set stages.sac.G=0 \
    --set "output.file=$tmp/g0.h5" 2>"$tmp/err" || fail "M with G=0 failed: $(cat "$tmp/err")"
"$cardem" run pipelines/single_cell/M.yaml "${beat[@]}" "${nosac[@]}" --set "output.file=$tmp/nosac.h5" 2>"$tmp/err" ||
    fail "M without sac failed: $(cat "$tmp/err")"

"$py" - "$tmp/sac.h5" "$tmp/g0.h5" "$tmp/nosac.h5" <<'PY' || fail "ablation comparison"
import sys, h5py, numpy as np
sac, g0, nosac = (h5py.File(f, "r") for f in sys.argv[1:4])
V = {k: f["probes/cell/Vm"][()] for k, f in (("sac", sac), ("g0", g0), ("nosac", nosac))}
assert all(len(v) == len(V["sac"]) for v in V.values())
d0 = np.max(np.abs(V["g0"] - V["nosac"]))
d1 = min(np.max(np.abs(V["sac"] - V["g0"])), np.max(np.abs(V["sac"] - V["nosac"])))
assert np.all(g0["probes/cell/I_sac"][()] == 0.0), "G = 0 must give I_sac = 0"
# Started from a state file, the first I_sac is that of the restored P_m
# (sac's restored op), not of the still-empty strain field.
g = sac["probes/cell"]
I0 = 0.0061 * 100.0 * g["sac/P_m"][0] * (g["Vm"][0] + 1.0)
assert abs(g["I_sac"][0] - I0) <= 1e-12 * abs(I0) and g["sac/P_m"][0] > 0.3, (g["I_sac"][0], I0)
assert d0 <= 1e-9 * np.max(np.abs(V["g0"])), "G=0 and no sac stage differ by %g mV" % d0
assert d1 > 0.1, "with the SAC V differs by only %g mV" % d1
print("ok: G=0 vs no sac stage max |dV| = %g mV (%s); with SAC vs without: %.3g mV"
      % (d0, "bit for bit" if d0 == 0 else "round-off", d1))
PY
