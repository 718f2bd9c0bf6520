#!/usr/bin/env bash
# cli_tests.sh CASE CARDEM SOURCE_DIR — one command-line test case.
set -uo pipefail
case_name=$1 cardem=$2 src=$3
py=/usr/bin/python3
tmp=$(mktemp -d /tmp/cardem-cli-XXXXXX)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

# A small valid pipeline to derive bad ones from.
write_good() {
  cat > "$tmp/good.yaml" <<YAML
tissue: {layout: cells, count: 2}
time: {duration_ms: 20, dt_ms: 0.02}
stages:
  ionic: {module: courtemanche1998}
stimuli:
  - {name: s1, t_ms: 1, duration_ms: 2, amplitude_nA: 2}
probes:
  - {label: c0, cell: 0, fields: [Vm]}
output: {file: $tmp/out/run.h5}
YAML
}

# expect_bad NAME PATTERN [cardem args...]: exit 2, one stderr line matching
# PATTERN, and no output file.
expect_bad() {
  local name=$1 pattern=$2
  shift 2
  rm -rf "$tmp/out"
  "$cardem" "$@" > "$tmp/stdout" 2> "$tmp/stderr"
  local rc=$?
  [ $rc -eq 2 ] || fail "$name: exit status $rc, expected 2; stderr: $(cat "$tmp/stderr")"
  [ "$(wc -l < "$tmp/stderr")" -eq 1 ] || fail "$name: expected one line on stderr, got: $(cat "$tmp/stderr")"
  grep -Eq -e "$pattern" "$tmp/stderr" || fail "$name: stderr '$(cat "$tmp/stderr")' does not match /$pattern/"
  [ ! -e "$tmp/out/run.h5" ] || fail "$name: an output file was created"
  echo "ok: $name: $(cat "$tmp/stderr")"
}

# variant NAME SED-EXPRESSION: a copy of good.yaml changed by sed.
variant() { sed -e "$2" "$tmp/good.yaml" > "$tmp/$1.yaml"; echo "$tmp/$1.yaml"; }

case "$case_name" in
bad_input)
  write_good
  "$cardem" check "$tmp/good.yaml" > /dev/null || fail "the good pipeline is refused"
  f=$(variant malformed 's/^stages:/stages: [/')
  expect_bad malformed-yaml "malformed\.yaml:[0-9]+:[0-9]+: malformed YAML" run "$f"
  f=$(variant unknown_key 's/^time:/tyme:/')
  expect_bad unknown-key "unknown_key\.yaml:2:1: unknown key 'tyme'.*did you mean 'time'" run "$f"
  f=$(variant unknown_section_key 's/dt_ms: 0.02/dt_msec: 0.02/')
  expect_bad unknown-time-key "unknown_section_key\.yaml:2:[0-9]+: unknown key 'dt_msec' in time; did you mean 'dt_ms'" run "$f"
  f=$(variant unknown_module 's/courtemanche1998/courtemanche1989/')
  expect_bad unknown-module "unknown_module\.yaml:4:[0-9]+: unknown module 'courtemanche1989'; did you mean 'courtemanche1998'" run "$f"
  f=$(variant wrong_unit 's/dt_ms: 0.02/dt_ms: 0.02 s/')
  expect_bad wrong-unit "wrong_unit\.yaml:2:[0-9]+: wrong unit 's' for time.dt_ms: it is in ms" run "$f"
  f=$(variant wrong_param_unit 's/{module: courtemanche1998}/{module: courtemanche1998, g_Na: 7.8 mS\/cm^2}/')
  expect_bad wrong-param-unit "wrong_param_unit\.yaml:4:[0-9]+: wrong unit 'mS/cm\^2' for courtemanche1998 parameter g_Na: it is in nS/pF" run "$f"
  f=$(variant unknown_param 's/{module: courtemanche1998}/{module: courtemanche1998, g_NA: 7.8}/')
  expect_bad unknown-param "unknown_param\.yaml:4:[0-9]+: unknown parameter 'g_NA' of module courtemanche1998; did you mean 'g_Na'" run "$f"
  f=$(variant out_of_range 's/{module: courtemanche1998}/{module: courtemanche1998, g_Na: -1}/')
  expect_bad out-of-range "out_of_range\.yaml:4:[0-9]+: courtemanche1998 parameter g_Na = -1 nS/pF is out of its allowed range" run "$f"
  f=$(variant wrong_type 's/count: 2/count: two/')
  expect_bad wrong-type "wrong_type\.yaml:1:[0-9]+: tissue.count must be a whole number, not 'two'" run "$f"
  f=$(variant missing_params 's/{module: courtemanche1998}/{module: courtemanche1998, params: [nowhere.yaml]}/')
  expect_bad missing-params-file "missing_params\.yaml:4:[0-9]+: parameter file 'nowhere.yaml' not found" run "$f"
  f=$(variant unstable 's/dt_ms: 0.02/dt_ms: 1/')
  expect_bad unstable-dt "unstable\.yaml:4:[0-9]+: ionic:courtemanche1998: .*dt" run "$f"
  expect_bad missing-file "nowhere\.yaml: cannot open" run "$tmp/nowhere.yaml"
  expect_bad bad-set "--set stages.ionic.g_Na=: no value|has no value" run "$tmp/good.yaml" --set stages.ionic.g_Na=
  expect_bad set-unknown-key "--set stages.ionic.g_Nax.*unknown parameter 'g_Nax'" run "$tmp/good.yaml" --set stages.ionic.g_Nax=1
  expect_bad bad-option "unknown or incomplete option '--frobnicate'" run "$tmp/good.yaml" --frobnicate
  expect_bad bad-probe-field "--set probes.0.fields:1:2: probe 'c0': no field 'Vn' in this pipeline; did you mean 'Vm'" \
    run "$tmp/good.yaml" --set 'probes.0.fields=[Vn]'
  expect_bad repeated-probe-field "--set probes.0.fields:1:6: probes\[0\].fields lists 'Vm' twice" \
    run "$tmp/good.yaml" --set 'probes.0.fields=[Vm, Vm]'
  ;;
hostile_input)
  # Input built to hurt (docs/reliability.md): each refused quickly with a
  # one-line error, exit 2 and no output file; none of it reaches a run.
  write_good
  # a NUL byte before probes: once silently truncated the pipeline
  "$py" -c "import sys; t = open(sys.argv[1], 'rb').read(); open(sys.argv[2], 'wb').write(t.replace(b'probes:', b'#\0\nprobes:'))" \
    "$tmp/good.yaml" "$tmp/nul.yaml"
  expect_bad nul-byte "nul\.yaml:7:2: a NUL byte" run "$tmp/nul.yaml"
  # a million open brackets: refused at level 65 while parsing, not after
  "$py" -c "import sys; open(sys.argv[1], 'w').write('[' * 1000000)" "$tmp/deep.yaml"
  expect_bad deep-nesting "deep\.yaml:1:65: nesting deeper than 64 levels.*CARDEM_YAML_MAX_DEPTH" \
    check "$tmp/deep.yaml"
  # ten levels of ten aliases (10^10 nodes expanded)
  "$py" - "$tmp/laughs.yaml" <<'PY'
import sys
lines = ["l0: &l0 [ha]"] + ["l%d: &l%d [%s]" % (i, i, ", ".join(["*l%d" % (i - 1)] * 10)) for i in range(1, 10)]
open(sys.argv[1], "w").write("\n".join(lines) + "\n")
PY
  expect_bad billion-laughs "laughs\.yaml:[0-9]+:[0-9]+: aliases expand to more than 100000 nodes.*CARDEM_YAML_MAX_ALIAS_NODES" \
    check "$tmp/laughs.yaml"
  # 10 million list items: the node cap, and with the cap raised out of
  # memory under a 400 MB limit, reported as such (it once said "ok")
  "$py" -c "import sys; open(sys.argv[1], 'w').write('a: [' + '1,' * 10000000 + '1]\n')" "$tmp/big.yaml"
  expect_bad node-cap "big\.yaml:1:[0-9]+: more than 4194304 YAML nodes.*CARDEM_YAML_MAX_NODES" check "$tmp/big.yaml"
  case "$(ldd "$cardem")" in *libasan*) asan=1 ;; *) asan=0 ;; esac  # (grep -q under pipefail: SIGPIPE)
  if [ $asan = 1 ]; then
    # AddressSanitizer reserves terabytes of address space: no ulimit -v
    echo "ok: out-of-memory: skipped in a sanitizer build"
  else
    (ulimit -v 400000; CARDEM_YAML_MAX_NODES=100000000 "$cardem" check "$tmp/big.yaml" > "$tmp/stdout" 2> "$tmp/stderr")
    rc=$?
    [ $rc -ne 0 ] || fail "out of memory reported success: $(cat "$tmp/stdout")"
    grep -q "out of memory while reading $tmp/big.yaml" "$tmp/stderr" || fail "out of memory: stderr '$(cat "$tmp/stderr")'"
    echo "ok: out-of-memory: exit $rc: $(cat "$tmp/stderr")"
  fi
  CARDEM_YAML_MAX_BYTES=100 expect_bad byte-cap "good\.yaml: larger than 100 bytes, the cap on an input file; raise it with CARDEM_YAML_MAX_BYTES=N" \
    check "$tmp/good.yaml"
  CARDEM_YAML_MAX_NODES=lots expect_bad bad-cap "CARDEM_YAML_MAX_NODES='lots': give a whole number above 0" \
    check "$tmp/good.yaml"
  # 400,000 stimuli, the last a duplicate name: found in linear time (the
  # quadratic check took ~8 min, beyond this test's timeout); the good file is accepted
  "$py" - "$tmp" <<'PY'
import sys
head = open(sys.argv[1] + "/good.yaml").read().split("stimuli:")[0] + "stimuli:\n"
items = "".join("  - {name: s%d, t_ms: 1, duration_ms: 2, amplitude_nA: 2}\n" % i for i in range(400000))
open(sys.argv[1] + "/many.yaml", "w").write(head + items)
open(sys.argv[1] + "/many_dup.yaml", "w").write(head + items + "  - {name: s7, t_ms: 1, duration_ms: 2, amplitude_nA: 2}\n")
PY
  timeout 60 "$cardem" check "$tmp/many.yaml" > /dev/null || fail "400,000 stimuli: not checked within 60 s"
  expect_bad many-stimuli-duplicate "many_dup\.yaml:400006:5: stimuli\[400000\]: a stimulus named 's7' already exists" \
    check "$tmp/many_dup.yaml"
  ;;
run_faults)
  # Faults found by attacking cardem (docs/reliability.md, F1, F2, F7)
  write_good
  f=$(variant tiny_probe 's/fields: \[Vm\]}/fields: [Vm], every_ms: 1e-9}/')
  expect_bad probe-every-below-a-step "tiny_probe\.yaml:8:[0-9]+: probes\[0\]\.every_ms = 1e-09 ms is shorter than one step" run "$f"
  f=$(variant tiny_snap "s|output: {file: \(.*\)}|output: {file: \1, snapshot_every_ms: 1e-9, snapshot_fields: [Vm]}|")
  expect_bad snapshot-every-below-a-step "tiny_snap\.yaml:9:[0-9]+: output\.snapshot_every_ms = 1e-09 ms is shorter than one step" run "$f"
  mkdir -p "$tmp/out"
  expect_bad checkpoint-is-output "--checkpoint $tmp/out/\.\./out/run\.h5 is the output file" \
    run "$tmp/good.yaml" --checkpoint "$tmp/out/../out/run.h5"
  "$cardem" run "$tmp/good.yaml" --output "$tmp/first.h5" --checkpoint "$tmp/first.ckpt.h5" > /dev/null 2>&1 \
    || fail "the good pipeline does not run"
  expect_bad restore-is-output "--restore $tmp/first\.ckpt\.h5 is the output file" \
    run "$tmp/good.yaml" --set time.duration_ms=40 --restore "$tmp/first.ckpt.h5" --output "$tmp/first.ckpt.h5"
  [ -s "$tmp/first.ckpt.h5" ] || fail "restore-is-output: the checkpoint was damaged"
  "$cardem" run "$tmp/good.yaml" --output "$tmp/first.h5" --quiet 2> "$tmp/err" || fail "second run into first.h5"
  grep -q "^cardem: note: replacing $tmp/first\.h5 ([0-9.]* MB, written 20[0-9-]* [0-9:]*)$" "$tmp/err" \
    || fail "an existing output replaced without a word: $(cat "$tmp/err")"
  echo "ok: replacing-output: $(head -1 "$tmp/err")"
  expect_bad directory-pipeline "$tmp: is a directory; give a YAML file" run "$tmp"
  expect_bad scalar-with-commas "--set probes\.0\.fields:1:1: probes\[0\]\.fields: 'Vm, I_stim' is one value; write a list: \[Vm, I_stim\]" \
    run "$tmp/good.yaml" --set 'probes.0.fields=Vm, I_stim'
  # OMP_NUM_THREADS is honoured when --threads is absent, refused when malformed
  OMP_NUM_THREADS=1 "$cardem" run "$tmp/good.yaml" --output "$tmp/omp.h5" > /dev/null 2>&1 || fail "OMP_NUM_THREADS=1 run"
  th=$("$py" -c "import h5py, sys; print(int(h5py.File(sys.argv[1], 'r')['meta'].attrs['threads']))" "$tmp/omp.h5")
  [ "$th" = 1 ] || fail "OMP_NUM_THREADS=1: the run used $th threads"
  rm -rf "$tmp/out"
  OMP_NUM_THREADS=zero "$cardem" run "$tmp/good.yaml" > "$tmp/stdout" 2> "$tmp/stderr"
  [ $? -eq 2 ] || fail "OMP_NUM_THREADS=zero: not refused"
  grep -q "OMP_NUM_THREADS='zero': give a whole number" "$tmp/stderr" || fail "OMP_NUM_THREADS=zero: $(cat "$tmp/stderr")"
  [ ! -e "$tmp/out/run.h5" ] || fail "OMP_NUM_THREADS=zero: an output file was created"
  # a damaged checkpoint: truncated, or its second half zeroed, is named damaged (not "written by another pipeline")
  "$py" - "$tmp/first.ckpt.h5" "$tmp" <<'PY'
import sys
d = bytearray(open(sys.argv[1], "rb").read())
open(sys.argv[2] + "/cut.ckpt.h5", "wb").write(d[: len(d) // 2])
d[len(d) // 2:] = bytes(len(d) - len(d) // 2)
open(sys.argv[2] + "/zero.ckpt.h5", "wb").write(d)
PY
  expect_bad truncated-checkpoint "cut\.ckpt\.h5: not an HDF5 checkpoint|cut\.ckpt\.h5: .*damaged" \
    run "$tmp/good.yaml" --set time.duration_ms=40 --restore "$tmp/cut.ckpt.h5"
  expect_bad zeroed-checkpoint "zero\.ckpt\.h5: .*damaged; restore from an earlier one" \
    run "$tmp/good.yaml" --set time.duration_ms=40 --restore "$tmp/zero.ckpt.h5"
  ;;
crash_consistency)
  # kill -9 at random moments: every dataset reads back whole, each probe's
  # traces hold whole flush intervals (1,000 samples of 0.1 ms per 100 ms
  # flush; within one interval of each other when the kill fell inside a
  # flush), /analysis is there; a tissue with snapshots likewise.
  cat > "$tmp/cells.yaml" <<YAML
tissue: {layout: cells, count: 2}
time: {duration_ms: 1000000, dt_ms: 0.02}
stages:
  ionic: {module: courtemanche1998}
  analysis: {module: activation}
stimuli:
  - {name: pace, start_ms: 10, period_ms: 1000, count: 100000, duration_ms: 2, amplitude_nA: 2}
probes:
  - {label: c0, cell: 0, fields: [Vm], states: all, every_ms: 0.1}
output: {file: $tmp/cells.h5, flush_every_ms: 100}
YAML
  cat > "$tmp/tissue.yaml" <<YAML
tissue: {layout: fibres, cells_x: 60, cells_y: 40, seed: 1}
time: {duration_ms: 100000, dt_ms: 0.02}
stages:
  coupling: {module: gap_junction, D_nS: 600}
  ionic: {module: courtemanche1998}
  mechanics: {module: static_grid}
  analysis: {module: activation}
stimuli:
  - {name: pace, start_ms: 1, period_ms: 400, count: 1000, duration_ms: 2, amplitude_nA: 2, region: {y_cells: [36, 40]}}
probes:
  - {label: a, cell: 1230, fields: [Vm, I_gap], every_ms: 0.1}
output: {file: $tmp/tissue.h5, flush_every_ms: 10, snapshot_every_ms: 1, snapshot_fields: [Vm]}
YAML
  # the random moment is counted from the output file's creation (a busy
  # machine or a sanitizer build may take a second to get there)
  started() { for _ in $(seq 600); do [ -f "$1" ] && return 0; sleep 0.05; done; fail "$1 not created in 30 s"; }
  check_h5() {
    "$py" - "$1" "$2" <<'PY'
import sys, h5py, numpy as np
path, per_flush = sys.argv[1], int(sys.argv[2])
with h5py.File(path, "r", swmr=True) as f:  # a killed run leaves the single-writer flag set
    names = []
    f.visititems(lambda n, o: names.append(n) if isinstance(o, h5py.Dataset) else None)
    for n in names:
        try:
            f[n][()]
        except Exception as e:
            sys.exit("%s: %s unreadable after kill -9: %s" % (path, n, e))
    assert "analysis" in f and len(f["analysis"]), "%s: no /analysis after kill -9" % path
    for label, g in f["probes"].items():
        # a kill inside a flush may leave its last chunk named but unwritten:
        # it reads as NaN (the fill value), never as made-up samples
        lens = {n: f[n].shape[0] for n in names if n.startswith("probes/%s/" % label)}
        assert all(n % per_flush in (0, 1) for n in lens.values()), "%s: probe %s: not whole flushes: %s" % (path, label, lens)
        assert max(lens.values()) - min(lens.values()) <= per_flush, "%s: probe %s: %s" % (path, label, lens)
        t = g["time_ms"][()]
        whole = int(np.count_nonzero(~np.isnan(t)))
        assert not np.any(np.isnan(t[:whole])) and t.size - whole <= per_flush, \
            "%s: probe %s: time_ms has NaN inside, or more than one chunk of NaN at its end" % (path, label)
        t = g["time_ms"][()]
        t = t[~np.isnan(t)]
        assert t.size < 2 or np.allclose(np.diff(t), 0.1), "%s: probe %s: time axis broken" % (path, label)
    if "fields" in f:
        n = f["fields/time_ms"].shape[0]
        assert abs(f["fields/Vm"].shape[0] - n) <= 10, "%s: %d snapshots, %d times" % (path, f["fields/Vm"].shape[0], n)
    print("%d datasets whole, %s" % (len(names), {k: g["time_ms"].shape[0] for k, g in f["probes"].items()}))
PY
  }
  for d in 0.4 0.9 1.3 1.8 2.6 3.5; do
    rm -f "$tmp/cells.h5"
    "$cardem" run "$tmp/cells.yaml" --quiet 2> /dev/null & pid=$!
    started "$tmp/cells.h5"; sleep "$d"; kill -9 $pid; wait $pid 2> /dev/null
    [ -f "$tmp/cells.h5" ] || fail "cells: no output file after ${d} s"
    out=$(check_h5 "$tmp/cells.h5" 1000) || fail "cells, killed after $d s: $out"
    echo "ok: cells killed after $d s: $out"
  done
  for d in 1.5 2.5 4; do
    rm -f "$tmp/tissue.h5"
    "$cardem" run "$tmp/tissue.yaml" --quiet --threads 1 2> /dev/null & pid=$!
    started "$tmp/tissue.h5"; sleep "$d"; kill -9 $pid; wait $pid 2> /dev/null
    [ -f "$tmp/tissue.h5" ] || fail "tissue: no output file after ${d} s"
    out=$(check_h5 "$tmp/tissue.h5" 100) || fail "tissue, killed after $d s: $out"
    echo "ok: tissue killed after $d s: $out"
  done
  ;;
numeric_faults)
  # A module parameter set that blows up (test_passive: explicit Euler with
  # dt g/C = 2e7): the NaN or infinity is named with its module, state, cell
  # and time; within 1 ms of simulated time by default (the check runs every
  # 1 ms), within one step with --check-every-step; the output up to it stays
  # readable.
  mods="$(dirname "$cardem")/../tests/modules"
  cat > "$tmp/blow.yaml" <<YAML
tissue: {layout: cells, count: 3}
time: {duration_ms: 500, dt_ms: 0.02}
stages:
  ionic: {module: test_passive, g_m_nS: 1e6, Cm_pF: 1e-3, E_mV: 1}
stimuli:
  - {name: s1, t_ms: 1, duration_ms: 2, amplitude_nA: 2}
probes:
  - {label: c0, cell: 0, fields: [Vm], states: all}
output: {file: $tmp/blow.h5}
YAML
  # A finite state beyond its declared physical range (ABI 1.4 state_range):
  # a 300 ms, 2 nA stimulus holds the passive V at I/g = 200 mV, beyond its
  # declared |V| <= 30 mV.
  sed -e 's/g_m_nS: 1e6, Cm_pF: 1e-3, E_mV: 1/g_m_nS: 10, Cm_pF: 100, E_mV: 0, V_bound_mV: 30/' \
      -e 's/duration_ms: 2, amplitude_nA: 2/duration_ms: 300, amplitude_nA: 2/' "$tmp/blow.yaml" > "$tmp/range.yaml"
  for case in blow range; do
    if [ $case = blow ]; then
      want="ionic:test_passive: state 'V' became -?(nan|inf) at cell 0 by t = [0-9.]+ ms; the run is unstable"
    else
      want="ionic:test_passive: state 'V' = [0-9.]+ mV at cell 0 by t = [0-9.]+ ms is outside its physical range \[-30, 30\]"
    fi
    for mode in default step; do
      extra=(); [ $mode = step ] && extra=(--check-every-step)
      "$cardem" run "$tmp/$case.yaml" --module-path "$mods" --quiet "${extra[@]}" 2> "$tmp/err"; rc=$?
      [ $rc -eq 1 ] || fail "$case $mode: exit $rc, expected 1: $(cat "$tmp/err")"
      msg=$(grep "error:" "$tmp/err")
      echo "$msg" | grep -Eq "$want" || fail "$case $mode: $msg"
      t=$(echo "$msg" | sed -n 's/.* by t = \([0-9.]*\) ms.*/\1/p')
      "$py" - "$tmp/blow.h5" "$t" "$mode" "$case" <<'PY' || fail "$case $mode: the output does not hold the run up to the fault"
import sys, h5py, numpy as np
path, t, mode, case = sys.argv[1], float(sys.argv[2]), sys.argv[3], sys.argv[4]
with h5py.File(path, "r") as f:
    time, v = f["probes/c0/time_ms"][()], f["probes/c0/ionic/V"][()]
assert abs(time[-1] - t) < 1e-9, (time[-1], t)
bad = ~np.isfinite(v) if case == "blow" else np.abs(v) > 30
first_bad = np.flatnonzero(bad)[0]
if mode == "default":                      # the first 1 ms check after the fault
    assert abs(t - round(t)) < 1e-9 and 0 <= t - time[first_bad] < 1.0, (t, time[first_bad])
else:
    assert first_bad == v.size - 1, (first_bad, v.size)  # caught on the step it happened
print(case, mode, "caught at", t, "ms; first bad sample at", time[first_bad], "ms")
PY
      echo "ok: $case $mode: $msg"
    done
  done
  # A starting state beyond its range is bad input (exit 2, nothing
  # written), named with the file it came from: a courtemanche1998 state
  # whose m gate is 1.5.
  cat > "$tmp/crn0.yaml" <<YAML
tissue: {layout: cells, count: 2}
time: {duration_ms: 1, dt_ms: 0.02}
stages:
  ionic: {module: courtemanche1998}
output: {file: $tmp/crn0.h5, final_state: $tmp/crn0_state.h5}
YAML
  "$cardem" run "$tmp/crn0.yaml" --quiet 2> "$tmp/err" || fail "state run failed: $(cat "$tmp/err")"
  "$py" - "$tmp/crn0_state.h5" <<'PY' || fail "cannot edit the state file"
import sys, h5py
with h5py.File(sys.argv[1], "r+") as f:
    f["instances/0/m"][1] = 1.5
PY
  sed -e "s|module: courtemanche1998}|module: courtemanche1998, initial_state: $tmp/crn0_state.h5}|" \
      -e "s|file: $tmp/crn0.h5, final_state: $tmp/crn0_state.h5|file: $tmp/crn1.h5|" "$tmp/crn0.yaml" > "$tmp/crn1.yaml"
  "$cardem" run "$tmp/crn1.yaml" --quiet 2> "$tmp/err"; rc=$?
  [ $rc -eq 2 ] || fail "gate 1.5 at the start: exit $rc, expected 2: $(cat "$tmp/err")"
  grep -q "ionic:courtemanche1998: state 'm' = 1.5 at cell 1 at the start (t = 0 ms) is outside its physical range \[0, 1\]; the state comes from $tmp/crn0_state.h5" "$tmp/err" \
    || fail "gate 1.5 at the start: $(cat "$tmp/err")"
  [ ! -e "$tmp/crn1.h5" ] || fail "gate 1.5 at the start: output written"
  echo "ok: $(grep error: "$tmp/err")"
  ;;
tissue_bad_input)
  # the gap_junction conformance scene: 20 x 24 fibres, S1 to rows 18-23
  g="$src/pipelines/modules/gap_junction.yaml"
  o=(--output "$tmp/out/run.h5")
  "$cardem" check "$g" > "$tmp/check" || fail "the tissue scene is refused"
  grep -q "cells by degree:" "$tmp/check" || fail "check does not report the degree distribution: $(cat "$tmp/check")"
  expect_bad region-cells-outside "gap_junction\.yaml:[0-9]+:[0-9]+: region \[0,20\) x \[18,30\) reaches outside the 20 x 24 tissue" \
    run "$g" "${o[@]}" --set 'stimuli.0.region.y_cells=[18,30]'
  expect_bad region-um-outside "reaches outside the tissue, x \[0, 320\) y \[0, [0-9.]+\) um; keep it inside" \
    run "$g" "${o[@]}" --set 'stimuli.0.region.y_cells=~' --set 'stimuli.0.region.x_um=[0, 5000]'
  expect_bad region-um-empty "this selection holds no cell" \
    run "$g" "${o[@]}" --set 'stimuli.0.region.y_cells=~' --set 'stimuli.0.region.x_um=[0, 3]'
  expect_bad region-um-unit "wrong unit 'mm' for stimuli\[0\]\.region\.x_um: it is in um" \
    run "$g" "${o[@]}" --set 'stimuli.0.region.y_cells=~' --set 'stimuli.0.region.x_um=[0 mm, 1 mm]'
  expect_bad no-mechanics "coupling:gap_junction: needs the neighbour graph, which no mechanics module publishes; add static_grid" \
    run "$g" "${o[@]}" --set 'stages.mechanics=~'
  expect_bad coupling-bound "dt = 0.02 ms exceeds the explicit coupling bound dt <= C_m / \(D k\) = 0\.01667 ms" \
    run "$g" "${o[@]}" --set 'stages.coupling.D_nS=1000'
  expect_bad layout-typo "unknown tissue layout 'fibre' \\(did you mean 'fibres'\\?\\); this build has: cells, grid, fibres" run "$g" "${o[@]}" --set tissue.layout=fibre
  expect_bad clumps-on-cells "layout 'cells' has no clumps or bonds; remove 'particles_per_cell'" \
    run "$g" "${o[@]}" --set tissue.layout=cells --set tissue.cells_x=~ --set tissue.cells_y=~ --set tissue.count=4 \
    --set tissue.particles_per_cell=9
  expect_bad short-cell "cell_length_um = 10 is shorter than cell_width_um = 16" run "$g" "${o[@]}" --set tissue.cell_length_um=10
  ;;
population_bad_input)
  # Populations that do not fit the tissue or the stage, and a
  # module of another ABI major; each refused with one line naming the file
  # and line (the module's path) and what to do, exit 2, no output file.
  write_good
  printf '1\n2\n1\n' > "$tmp/three.map"   # 3 labels for the 2 cells
  cat > "$tmp/pops.yaml" <<YAML
tissue: {layout: cells, count: 2}
time: {duration_ms: 20, dt_ms: 0.02}
populations:
  a: {map: $tmp/three.map, label: 1}
  b: {all_except: [a]}
stages:
  ionic:
    - {module: courtemanche1998, population: a}
    - {module: courtemanche1998, population: b}
output: {file: $tmp/out/run.h5}
YAML
  expect_bad map-size "pops\.yaml:4:[0-9]+: map .*three\.map has 3 entries but the tissue has 2 cells; make one label per cell" \
    run "$tmp/pops.yaml"
  printf '1\n2\n' > "$tmp/three.map"
  "$cardem" check "$tmp/pops.yaml" > /dev/null || fail "a map of the tissue's size is refused"
  expect_bad uncovered "pops\.yaml:8:[0-9]+: stage ionic leaves 1 cells without a module \(first: cell 1\); give them a population" \
    run "$tmp/pops.yaml" --set 'stages.ionic.1=~'
  expect_bad overlap "pops\.yaml:[0-9]+:[0-9]+: populations overlap in stage ionic: cell 0 belongs to both .*a.* and .*; each cell needs exactly one module per stage" \
    run "$tmp/pops.yaml" --set 'populations.b.all_except=~' --set 'populations.b.all=true'
  f=$(variant wrong_major 's/{module: courtemanche1998}/{module: test_wrong_major}/')
  mods=$(dirname "$cardem")/../tests/modules
  expect_bad wrong-abi-major "wrong_major\.yaml:4:[0-9]+: .*test_wrong_major\.so: module built for cardem ABI 2\.[0-9]+, this core has ABI 1\.[0-9]+; rebuild the module against this cardem" \
    run "$f" --module-path "$mods"
  ;;
keeps_existing_output)
  write_good
  mkdir -p "$tmp/out" && echo precious > "$tmp/out/run.h5"
  f=$(variant bad 's/^time:/tyme:/')
  "$cardem" run "$f" 2> /dev/null && fail "a bad pipeline ran"
  [ "$(cat "$tmp/out/run.h5")" = precious ] || fail "a bad pipeline touched the existing output"
  echo "ok: existing output kept"
  ;;
inspect)
  "$cardem" inspect > "$tmp/list" || fail "inspect failed"
  grep -Eq '^  courtemanche1998 +ionic' "$tmp/list" || fail "inspect does not list courtemanche1998: $(cat "$tmp/list")"
  "$cardem" inspect courtemanche1998 > "$tmp/one" || fail "inspect courtemanche1998 failed"
  grep -Eq '^  g_Na +real +7.8 +nS/pF +\[' "$tmp/one" || fail "inspect does not show g_Na with unit and range"
  grep -Eq '^  Vm +write +mV' "$tmp/one" || fail "inspect does not show the Vm field"
  "$cardem" inspect courtemanche1989 2> "$tmp/err"; rc=$?
  [ $rc -eq 2 ] && grep -q "did you mean 'courtemanche1998'" "$tmp/err" || fail "inspect of a typo: rc $rc, $(cat "$tmp/err")"
  echo "ok: inspect"
  ;;
restore_trace)
  cat > "$tmp/p.yaml" <<YAML
tissue: {layout: cells, count: 3}
time: {duration_ms: 1500, dt_ms: 0.02}
stages:
  ionic: {module: courtemanche1998}
stimuli:
  - {name: pace, start_ms: 5, period_ms: 700, count: 3, duration_ms: 2, amplitude_nA: 2}
probes:
  - {label: a, cell: 1, fields: [Vm, Cai, I_stim], states: all}
output: {file: $tmp/full.h5, flush_every_ms: 10}
YAML
  "$cardem" run "$tmp/p.yaml" --quiet 2> /dev/null || fail "uninterrupted run failed"
  # checkpoints at 700.5 and 1401 ms and at the run's end, 1420.5 ms: the last one is restored
  "$cardem" run "$tmp/p.yaml" --quiet --output "$tmp/first.h5" --checkpoint-every 700.5 \
      --set time.duration_ms=1420.5 --checkpoint "$tmp/c.h5" 2> /dev/null || fail "checkpointing run failed"
  "$cardem" run "$tmp/p.yaml" --quiet --output "$tmp/rest.h5" --restore "$tmp/c.h5" 2> /dev/null ||
      fail "restored run failed"
  "$py" - "$tmp/full.h5" "$tmp/rest.h5" <<'PY' || fail "restored trace differs"
import sys, h5py, numpy as np
a, b = h5py.File(sys.argv[1]), h5py.File(sys.argv[2])
ta, tb = a["probes/a/time_ms"][:], b["probes/a/time_ms"][:]
assert abs(tb[0] - 1420.5) < 1e-9, tb[0]
i0 = int(np.argmin(abs(ta - tb[0])))
n = 0
def walk(name, d):
    global n
    if isinstance(d, h5py.Dataset):
        x, y = a["probes/a/" + name][i0:], d[:]
        assert x.shape == y.shape and np.array_equal(x.view(np.uint64), y.view(np.uint64)), name
        n += 1
b["probes/a"].visititems(walk)
assert n >= 20, n
print("ok: %d traces bit-identical from t = %g ms" % (n, tb[0]))
PY
  # A checkpoint of another pipeline is refused.
  sed -e 's/count: 3}/count: 4}/' "$tmp/p.yaml" > "$tmp/q.yaml"
  "$cardem" run "$tmp/q.yaml" --restore "$tmp/c.h5" --output "$tmp/x.h5" 2> "$tmp/err"; rc=$?
  [ $rc -eq 2 ] && grep -q "checkpoint has 3 cells, the pipeline 4" "$tmp/err" || fail "mismatched restore: $rc $(cat "$tmp/err")"
  [ ! -e "$tmp/x.h5" ] || fail "mismatched restore created output"
  ;;
restore_unwritten_field)
  # A checkpoint from before a module declared an optional read that nobody
  # writes (gap_junction 1.0 had no field fibroblast) restores; a missing
  # written field or an extra one is refused.
  cat > "$tmp/p.yaml" <<YAML
tissue: {layout: fibres, cells_x: 4, cells_y: 6, seed: 3}
time: {duration_ms: 30, dt_ms: 0.02}
stages:
  coupling: {module: gap_junction, D_nS: 600}
  ionic: {module: courtemanche1998}
  mechanics: {module: static_grid}
stimuli:
  - {name: s1, t_ms: 1, duration_ms: 2, amplitude_nA: 2, region: {y_cells: [5, 6]}}
probes:
  - {label: a, cell: 3, fields: [Vm, I_gap]}
output: {file: $tmp/full.h5}
YAML
  "$cardem" run "$tmp/p.yaml" --quiet --output "$tmp/first.h5" --set time.duration_ms=10 --checkpoint-every 10 \
      --checkpoint "$tmp/c.h5" 2> /dev/null || fail "checkpointing run failed"
  "$py" - "$tmp/c.h5" "$tmp/old.h5" "$tmp/novm.h5" "$tmp/extra.h5" "$tmp/minor.h5" "$tmp/major.h5" <<'PY' ||
import shutil, sys, h5py, numpy as np
src, old, novm, extra, minor, major = sys.argv[1:]
with h5py.File(src, "r") as f:
    assert "fibroblast" in f["fields"], list(f["fields"])
    ionic = [g.name for g in f["instances"].values() if g.attrs["module"] == "courtemanche1998"]
    assert len(ionic) == 1, ionic
for dst in (old, novm, extra, minor, major):
    shutil.copy(src, dst)
with h5py.File(src, "r") as f:
    v0 = f[ionic[0]].attrs["version"]
cur = int((v0.decode() if isinstance(v0, bytes) else str(v0)).split(".")[0])
for dst, v in ((minor, "%d.99.7" % cur), (major, "%d.0.0" % (cur + 5))):  # another minor, another major
    with h5py.File(dst, "a") as f:
        f[ionic[0]].attrs.modify("version", v)
with h5py.File(old, "a") as f:
    del f["fields/fibroblast"]
with h5py.File(novm, "a") as f:
    del f["fields/fibroblast"], f["fields/Vm"]
with h5py.File(extra, "a") as f:
    f["fields/not_here"] = np.zeros(24)
PY
      fail "cannot edit the checkpoint"
  "$cardem" run "$tmp/p.yaml" --quiet --output "$tmp/r_new.h5" --restore "$tmp/c.h5" 2> /dev/null || fail "restore failed"
  "$cardem" run "$tmp/p.yaml" --quiet --output "$tmp/r_old.h5" --restore "$tmp/old.h5" 2> "$tmp/err" ||
      fail "restore of a checkpoint without the unwritten field failed: $(cat "$tmp/err")"
  "$py" - "$tmp/r_new.h5" "$tmp/r_old.h5" <<'PY' || fail "restored traces differ"
import sys, h5py, numpy as np
a, b = h5py.File(sys.argv[1]), h5py.File(sys.argv[2])
for k in ("Vm", "I_gap", "time_ms"):
    x, y = a["probes/a/" + k][:], b["probes/a/" + k][:]
    assert x.size > 100 and np.array_equal(x.view(np.uint64), y.view(np.uint64)), k
print("ok: a checkpoint without the unwritten field fibroblast restores bit for bit")
PY
  "$cardem" run "$tmp/p.yaml" --output "$tmp/x.h5" --restore "$tmp/novm.h5" 2> "$tmp/err"; rc=$?
  [ $rc -eq 2 ] && grep -q "checkpoint has no field 'Vm'" "$tmp/err" || fail "missing written field: $rc $(cat "$tmp/err")"
  [ ! -e "$tmp/x.h5" ] || fail "refused restore created output"
  "$cardem" run "$tmp/p.yaml" --output "$tmp/x.h5" --restore "$tmp/extra.h5" 2> "$tmp/err"; rc=$?
  [ $rc -eq 2 ] && grep -q "checkpoint has 12 fields, of which this pipeline has 11" "$tmp/err" || fail "extra field: $rc $(cat "$tmp/err")"
  [ ! -e "$tmp/x.h5" ] || fail "refused restore created output"
  echo "ok: missing written field and extra field refused: $(cat "$tmp/err")"
  # Module versions: another minor restores, another major is refused.
  "$cardem" run "$tmp/p.yaml" --quiet --output "$tmp/r_minor.h5" --restore "$tmp/minor.h5" 2> "$tmp/err" ||
      fail "restore of another minor version failed: $(cat "$tmp/err")"
  grep -q "note: .*minor\.h5: ionic:courtemanche1998 was courtemanche1998 [0-9]*\.99\.7 in the checkpoint, is .* now (same major version: restored)" \
      "$tmp/err" || fail "another minor version restored without a word: $(cat "$tmp/err")"
  "$cardem" run "$tmp/p.yaml" --output "$tmp/x.h5" --restore "$tmp/major.h5" 2> "$tmp/err"; rc=$?
  [ $rc -eq 2 ] && grep -q "ionic:courtemanche1998 was written by courtemanche1998 7.0.0, this is courtemanche1998 .* (another major version)" \
      "$tmp/err" || fail "another major version: $rc $(cat "$tmp/err")"
  [ ! -e "$tmp/x.h5" ] || fail "refused restore created output"
  echo "ok: another minor version restores, another major is refused: $(cat "$tmp/err")"
  ;;
checkpoint_end)
  # --checkpoint holds the run's last state: at the end of a run whose length is
  # no multiple of --checkpoint-every, with --checkpoint alone, and at a stop by
  # SIGTERM; a run continued from the latter ends as the run made at once.
  cat > "$tmp/p.yaml" <<YAML
tissue: {layout: fibres, cells_x: 30, cells_y: 20, seed: 1}
time: {duration_ms: 7, dt_ms: 0.02}
stages:
  coupling: {module: gap_junction, D_nS: 600}
  ionic: {module: courtemanche1998}
  mechanics: {module: static_grid}
stimuli:
  - {name: s1, t_ms: 1, duration_ms: 2, amplitude_nA: 2, region: {y_cells: [0, 20]}}
probes:
  - {label: a, cell: 7, fields: [Vm]}
output: {file: $tmp/out.h5}
YAML
  t_of() { "$py" -c "import h5py, sys; print(h5py.File(sys.argv[1], 'r').attrs['t_ms'])" "$1"; }
  "$cardem" run "$tmp/p.yaml" --quiet --checkpoint "$tmp/c1.h5" --checkpoint-every 5 2> /dev/null || fail "run failed"
  [ "$(t_of "$tmp/c1.h5")" = 7.0 ] || fail "checkpoint at $(t_of "$tmp/c1.h5") ms, expected the end, 7 ms"
  "$cardem" run "$tmp/p.yaml" --quiet --checkpoint "$tmp/c2.h5" 2> /dev/null || fail "run failed"
  [ "$(t_of "$tmp/c2.h5")" = 7.0 ] || fail "--checkpoint alone: no checkpoint at the end"
  "$cardem" run "$tmp/p.yaml" --quiet --set time.duration_ms=100000 --output "$tmp/long.h5" --checkpoint "$tmp/c3.h5" \
      2> "$tmp/err" & pid=$!
  sleep 2; kill -TERM $pid; wait $pid; rc=$?
  [ $rc -eq 143 ] || fail "exit status after SIGTERM: $rc; $(cat "$tmp/err")"
  t_stop=$(sed -n 's/.*stopped by signal 15 at t = \([0-9.e+]*\) ms.*/\1/p' "$tmp/err")
  [ -n "$t_stop" ] && [ "$("$py" -c "print(abs(float('$(t_of "$tmp/c3.h5")') - float('$t_stop')) < 1e-9)")" = True ] ||
      fail "checkpoint at $(t_of "$tmp/c3.h5") ms, the stop at '$t_stop' ms"
  t_end=$("$py" -c "print(float('$t_stop') + 5)")
  "$cardem" run "$tmp/p.yaml" --quiet --set time.duration_ms=$t_end --output "$tmp/whole.h5" 2> /dev/null || fail "whole run"
  "$cardem" run "$tmp/p.yaml" --quiet --set time.duration_ms=$t_end --output "$tmp/rest.h5" --restore "$tmp/c3.h5" \
      2> /dev/null || fail "restore from the stop's checkpoint failed"
  "$py" - "$tmp/whole.h5" "$tmp/rest.h5" <<'PY' || fail "continued run differs"
import sys, h5py
a, b = h5py.File(sys.argv[1], "r"), h5py.File(sys.argv[2], "r")
x, y = a["probes/a/Vm"][:], b["probes/a/Vm"][:]
assert x[-1].tobytes() == y[-1].tobytes() and a["probes/a/time_ms"][-1] == b["probes/a/time_ms"][-1]
print("ok: checkpoint at the end (7 ms), with --checkpoint alone, and at the SIGTERM stop; continued = whole run")
PY
  ;;
broken_pipe)
  # The reader of cardem's stderr is gone before the run ends (a killed
  # parent, `| head`): the run still finishes its output file, analyses
  # included, and exits 0 (it was killed by SIGPIPE before /analysis was written).
  cat > "$tmp/p.yaml" <<YAML
tissue: {layout: fibres, cells_x: 12, cells_y: 10, seed: 1}
time: {duration_ms: 30, dt_ms: 0.02}
stages:
  coupling: {module: gap_junction, D_nS: 600}
  ionic: {module: courtemanche1998}
  mechanics: {module: static_grid}
  analysis: {module: activation}
stimuli:
  - {name: s1, t_ms: 1, duration_ms: 2, amplitude_nA: 2, region: {y_cells: [0, 10]}}
output: {file: $tmp/out.h5}
YAML
  "$cardem" run "$tmp/p.yaml" 2>&1 | true
  rc=${PIPESTATUS[0]}
  [ "$rc" -eq 0 ] || fail "exit status $rc with the reader of stderr gone, expected 0"
  "$py" -c "
import h5py, numpy as np
f = h5py.File('$tmp/out.h5', 'r')
t = f['analysis/activation/t_first_ms'][:]
assert t.size == 120 and np.all(np.isfinite(t)), t
print('ok: stderr reader gone, the run finished its file: %d activation times' % t.size)
" || fail "output file incomplete"
  ;;
sigint)
  cat > "$tmp/long.yaml" <<YAML
tissue: {layout: cells, count: 2000}
time: {duration_ms: 100000, dt_ms: 0.02}
stages:
  ionic: {module: courtemanche1998}
stimuli:
  - {name: pace, start_ms: 1, period_ms: 1000, count: 100, duration_ms: 2, amplitude_nA: 2}
probes:
  - {label: a, cell: 0, fields: [Vm]}
output: {file: $tmp/long.h5, flush_every_ms: 5}
YAML
  "$cardem" run "$tmp/long.yaml" --quiet 2> "$tmp/err" &
  pid=$!
  sleep 3
  kill -INT $pid
  wait $pid; rc=$?
  [ $rc -eq 130 ] || fail "exit status after SIGINT: $rc, expected 130; $(cat "$tmp/err")"
  grep -q "stopped by signal 2" "$tmp/err" || fail "no stop message: $(cat "$tmp/err")"
  "$py" -c "
import h5py, numpy as np, sys
f = h5py.File('$tmp/long.h5', 'r')
t = f['probes/a/time_ms'][:]; v = f['probes/a/Vm'][:]
assert len(t) > 10 and len(t) == len(v) and np.all(np.diff(t) > 0) and t[-1] < 100000, (len(t), t[-1])
print('ok: interrupted file opens, %d samples to t = %g ms' % (len(t), t[-1]))
" || fail "the interrupted output does not read back"
  ;;
read_trace_example)
  write_good
  sed -i 's/duration_ms: 20,/duration_ms: 400,/' "$tmp/good.yaml"
  "$cardem" run "$tmp/good.yaml" --quiet 2> /dev/null || fail "run failed"
  "$py" "$src/docs/examples/read_trace.py" "$tmp/out/run.h5" --plot "$tmp/p.png" > "$tmp/o" || fail "example failed"
  grep -Eq 'APD90 = [0-9]+\.[0-9] ms' "$tmp/o" || fail "example printed no APD90: $(cat "$tmp/o")"
  [ -s "$tmp/p.png" ] || fail "example wrote no plot"
  cat "$tmp/o"
  ;;
predict)
  # cardem check --predict-ms: a sample of the pipeline is timed (its output
  # goes to a scratch file that is deleted), the whole run projected; no
  # output, checkpoint or scratch file is left behind.
  write_good
  before=$(ls /tmp | grep -c '^cardem-predict-' || true)
  "$cardem" check "$tmp/good.yaml" --predict-ms 5 > "$tmp/stdout" 2> "$tmp/stderr" || fail "check --predict-ms failed: $(cat "$tmp/stderr")"
  grep -Eq '^predicted wall time: [0-9.]+ (s|min|h) for 20 ms \(1000 steps\) on [0-9]+ thread\(s\): setup .* from a sample of 5 ms \(250 steps, output included\)$' "$tmp/stdout" \
    || fail "no prediction line: $(cat "$tmp/stdout")"
  grep -Eq '^  ionic:courtemanche1998 +[0-9.]+ (s|min|h) \([0-9.]+ %\)$' "$tmp/stdout" || fail "no per-stage line: $(cat "$tmp/stdout")"
  [ ! -e "$tmp/out/run.h5" ] || fail "check --predict-ms wrote the pipeline's output file"
  [ ! -e "$tmp/out/run.h5.ckpt.h5" ] || fail "check --predict-ms wrote a checkpoint"
  after=$(ls /tmp | grep -c '^cardem-predict-' || true)
  [ "$after" -le "$before" ] || fail "a scratch file was left in /tmp"
  expect_bad predict-too-short "predict-ms 0.001 is less than one step of 0.02 ms" check "$tmp/good.yaml" --predict-ms 0.001
  expect_bad predict-not-positive "--predict-ms '-3' must be a positive number of ms" check "$tmp/good.yaml" --predict-ms -3
  expect_bad predict-on-run "--predict-ms is an option of cardem check" run "$tmp/good.yaml" --predict-ms 5
  echo "ok: predict: $(head -1 "$tmp/stdout" | grep -o 'predicted.*')"
  ;;
snapshots)
  cat > "$tmp/g.yaml" <<YAML
tissue: {layout: grid, cells_x: 4, cells_y: 3}
time: {duration_ms: 50, dt_ms: 0.02}
stages:
  ionic: {module: courtemanche1998}
stimuli:
  - {name: s1, t_ms: 1, duration_ms: 2, amplitude_nA: 2, region: {x_cells: [0, 2], y_cells: [1, 3]}}
output: {file: $tmp/g.h5, snapshot_every_ms: 5, snapshot_fields: [Vm, I_stim]}
YAML
  "$cardem" run "$tmp/g.yaml" --quiet 2> /dev/null || fail "run failed"
  "$py" - "$tmp/g.h5" <<'PY' || fail "snapshots are wrong"
import sys, h5py, numpy as np
f = h5py.File(sys.argv[1], "r")
v, t = f["fields/Vm"], f["fields/time_ms"][:]
assert v.shape == (11, 12), v.shape
assert np.allclose(t, np.arange(0, 51, 5)), t
assert v.attrs["unit"] == "mV" and v.compression == "gzip" and v.chunks is not None
# At 5 ms the stimulated block (x 0-1, rows 1-2) has fired, the rest rests.
row = v[1].reshape(3, 4)
hit = np.zeros((3, 4), bool); hit[1:3, 0:2] = True
assert (row[hit] > 0).all() and (row[~hit] < -70).all(), row
assert np.allclose(f["tissue/x_um"][:4], [8, 24, 40, 56]) and np.allclose(f["tissue/y_um"][::4], [50, 150, 250])
m = f["meta/modules/ionic:courtemanche1998"].attrs
assert m["step_wall_s"] > 0 and m["ns_per_cell_step"] > 0, dict(m)
print("ok: snapshots", v.shape, "and per-module step time", m["ns_per_cell_step"], "ns/cell-step")
PY
  # single precision on disk: the same values rounded to float32
  "$cardem" run "$tmp/g.yaml" --quiet --output "$tmp/g32.h5" --set output.snapshot_precision=single 2> /dev/null \
    || fail "single-precision run failed"
  "$py" - "$tmp/g.h5" "$tmp/g32.h5" <<'PY' || fail "single-precision snapshots are wrong"
import sys, h5py, numpy as np
a, b = h5py.File(sys.argv[1], "r")["fields/Vm"], h5py.File(sys.argv[2], "r")["fields/Vm"]
assert a.dtype == np.float64 and b.dtype == np.float32, (a.dtype, b.dtype)
assert np.array_equal(a[:].astype(np.float32), b[:])
print("ok: snapshot_precision single stores float32 of the same values")
PY
  ;;
initial_state)
  cat > "$tmp/pace.yaml" <<YAML
tissue: {layout: cells, count: 1}
time: {duration_ms: 2000, dt_ms: 0.02}
stages:
  ionic: {module: courtemanche1998, g_K1: 0.1}
stimuli:
  - {name: pacing, start_ms: 0, period_ms: 1000, count: 2, duration_ms: 2, amplitude_nA: 2}
output: {file: $tmp/pace.h5, final_state: $tmp/states/crn.h5}
YAML
  "$cardem" run "$tmp/pace.yaml" --quiet 2> /dev/null || fail "pacing run failed"
  [ -s "$tmp/states/crn.h5" ] || fail "no final state written"
  cat > "$tmp/use.yaml" <<YAML
tissue: {layout: cells, count: 4}
time: {duration_ms: 0.04, dt_ms: 0.02}
stages:
  ionic: {module: courtemanche1998, initial_state: $tmp/states/crn.h5}
probes:
  - {label: c3, cell: 3, fields: [Vm], states: all}
output: {file: $tmp/use.h5}
YAML
  "$cardem" run "$tmp/use.yaml" --quiet 2> /dev/null || fail "run from the initial state failed"
  "$py" - "$tmp/states/crn.h5" "$tmp/use.h5" <<'PY' || fail "the initial state was not applied"
import sys, h5py
s, u = h5py.File(sys.argv[1]), h5py.File(sys.argv[2])
g = s["instances/0"]
assert g.attrs["module"] == "courtemanche1998"
n = 0
for name, d in g.items():
    assert u["probes/c3/ionic/" + name][0] == d[0], name   # t = 0: exactly the saved state
    n += 1
assert n == 21, n
assert u["probes/c3/Vm"][0] == s["fields/Vm"][0]
print("ok: 21 states of the paced cell start all 4 cells")
PY
  # A state file of another module is refused before anything is written.
  sed -e 's/module: courtemanche1998,/module: test_writer,/' "$tmp/use.yaml" > "$tmp/other.yaml"
  "$cardem" run "$tmp/other.yaml" --module-path "$(dirname "$cardem")/../tests/modules" 2> "$tmp/err"; rc=$?
  [ $rc -eq 2 ] && grep -q "holds no state of module test_writer (it has: courtemanche1998)" "$tmp/err" ||
      fail "state of another module: rc $rc, $(cat "$tmp/err")"
  [ ! -e "$tmp/use2.h5" ] || fail "output written"
  sed -e "s|initial_state: [^}]*}|initial_state: $tmp/nothing.h5}|" "$tmp/use.yaml" > "$tmp/missing.yaml"
  "$cardem" run "$tmp/missing.yaml" 2> "$tmp/err"; rc=$?
  [ $rc -eq 2 ] && grep -q "initial state file '.*nothing.h5' not found" "$tmp/err" || fail "missing state: $(cat "$tmp/err")"
  cat "$tmp/err"
  ;;
probe_two_analyses)
  # Two analysis modules on the probed cell both have a state `count`: their
  # traces go under /probes/<label>/analysis/<module>/, the single ionic
  # instance's under /probes/<label>/ionic/ as always.
  cat > "$tmp/two.yaml" <<YAML
tissue: {layout: cells, count: 2}
time: {duration_ms: 30, dt_ms: 0.02}
stages:
  ionic: {module: courtemanche1998}
  analysis:
    - {module: activation}
    - {module: apd}
stimuli:
  - {name: s1, t_ms: 1, duration_ms: 2, amplitude_nA: 2}
probes:
  - {label: c0, cell: 0, fields: [Vm], states: all}
output: {file: $tmp/two.h5}
YAML
  "$cardem" run "$tmp/two.yaml" --quiet 2> "$tmp/err" || fail "two analyses probed: $(cat "$tmp/err")"
  "$py" - "$tmp/two.h5" <<'PY' || fail "probe layout"
import sys, h5py
f = h5py.File(sys.argv[1])
a, b = f["probes/c0/analysis/activation/count"][:], f["probes/c0/analysis/apd/count"][:]
assert a[-1] == 1 and b[-1] == 1, (a[-1], b[-1])
assert "V" in f["probes/c0/ionic"] and "count" not in f["probes/c0/analysis"]
print("ok: /probes/c0/analysis/{activation,apd}/count, /probes/c0/ionic/V")
PY
  ;;
*) fail "unknown case $case_name" ;;
esac
exit 0
