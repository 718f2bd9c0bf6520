#!/usr/bin/python3
"""cardem.join against the run it stands for: a small tissue run once
for 20 ms and again as three restored segments (0-7, 7-13, 13-20 ms, probes
every 0.3 ms, which does not divide the joints; made by run_segments.sh);
the joined file must hold the whole run's probes, snapshots, analysis and
tissue bit for bit; so must an interrupted segment joined with the one
restored from its last checkpoint (they overlap). Then the refusals: segments out of order, a segment of another run, a missing file,
an existing output; --no-fields."""
import os
import shutil
import subprocess
import sys

import h5py
import numpy as np

from common import bad_sub, sub, workdir

cardem = sys.argv[1]
W = workdir()
P = lambda *a: os.path.join(W, *a)  # noqa: E731
with open(P("p.yaml"), "w") as fh:
    fh.write(f"""tissue: {{layout: fibres, cells_x: 12, cells_y: 10, seed: 1}}
time: {{duration_ms: 20, dt_ms: 0.02}}
stages:
  coupling: {{module: gap_junction, D_nS: 600}}
  ionic: {{module: courtemanche1998}}
  mechanics: {{module: static_grid}}
  analysis: {{module: activation}}
stimuli:
  - {{name: s1, t_ms: 1, duration_ms: 2, amplitude_nA: 2, region: {{y_cells: [5, 10]}}}}
probes:
  - {{label: a, cell: 3, fields: [Vm, I_gap], every_ms: 0.3}}
  - {{label: b, cell: 100, fields: [Vm]}}
output: {{file: {P('whole.h5')}, snapshot_every_ms: 1, snapshot_fields: [Vm], snapshot_precision: single}}
""")


def run(*args):
    p = subprocess.run([cardem, "run", P("p.yaml"), "--quiet", *map(str, args)], stdout=subprocess.PIPE,
                       stderr=subprocess.PIPE, text=True)
    assert p.returncode == 0, (args, p.stderr)


run("--output", P("whole.h5"))
# scripts/run_segments.sh makes the segments: 0-7, 7-14, 14-20 ms.
SEGSH = os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))), "scripts",
                     "run_segments.sh")
env = dict(os.environ, CARDEM=cardem)
p = subprocess.run(["bash", SEGSH, P("p.yaml"), P("s"), "20", "7", "--checkpoint-every", "1"], env=env,
                   stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
assert p.returncode == 0, p.stderr
segs = [P("s_seg0000.h5"), P("s_seg0007.h5"), P("s_seg0014.h5")]
assert sorted(f for f in os.listdir(W) if f.startswith("s_seg")) == [os.path.basename(x) for x in segs], os.listdir(W)
# Run again: at the end already, nothing to do.
p = subprocess.run(["bash", SEGSH, P("p.yaml"), P("s"), "20", "7", "--checkpoint-every", "1"], env=env,
                   stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
assert p.returncode == 0 and " -> " not in p.stderr, p.stderr


def datasets(g, pre=""):
    for k in g:
        if isinstance(g[k], h5py.Dataset):
            yield pre + k
        else:
            yield from datasets(g[k], pre + k + "/")


p = sub("join", *segs, "-o", P("joined.h5"))
assert p.returncode == 0, p.stderr
with h5py.File(P("whole.h5"), "r") as a, h5py.File(P("joined.h5"), "r") as b:
    names = [k for k in datasets(a) if not k.startswith("meta")]
    assert {"fields/Vm", "probes/a/I_gap", "probes/b/Vm", "analysis/activation/t_first_ms"} <= set(names), names
    assert a["probes/a/time_ms"].shape[0] > 60 and np.isfinite(a["analysis/activation/t_first_ms"][:]).any()
    for k in names:
        x, y = a[k][()], b[k][()]
        assert x.shape == y.shape and x.dtype == y.dtype and x.tobytes() == y.tobytes(), k
    assert b["meta"].attrs["duration_ms"] == 20
    assert b["meta/joined_from"][()].decode().splitlines() == [os.path.abspath(s) for s in segs]
print(f"ok: three segments joined = the whole run bit for bit ({len(names)} datasets)")

# --virtual: /fields read from the segments in place, the same bits; the
# directory moved as a whole still reads (paths relative to the file).
p = sub("join", *segs, "-o", P("virtual.h5"), "--virtual")
assert p.returncode == 0, p.stderr
moved = P("moved")
os.mkdir(moved)
for f in segs + [P("virtual.h5")]:
    shutil.copy(f, moved)
with h5py.File(P("whole.h5"), "r") as a, h5py.File(os.path.join(moved, "virtual.h5"), "r") as b:
    assert b["fields/Vm"].is_virtual and not b["probes/a/Vm"].is_virtual
    for k in names:
        assert a[k][()].tobytes() == b[k][()].tobytes(), k
shutil.rmtree(moved)
print("ok: --virtual: the same bits with /fields left in the segments")

# A segment stopped after its last checkpoint (run to 10 ms, checkpoint at 7) and the next restored from
# that checkpoint overlap by 3 ms: the first is cut where the second starts.
run("--output", P("cut0.h5"), "--set", "time.duration_ms=10", "--checkpoint", P("c3.h5"), "--checkpoint-every", 7)
run("--output", P("cut1.h5"), "--restore", P("c3.h5"))
p = sub("join", P("cut0.h5"), P("cut1.h5"), "-o", P("cut.h5"))
assert p.returncode == 0, p.stderr
with h5py.File(P("whole.h5"), "r") as a, h5py.File(P("cut.h5"), "r") as b:
    for k in names:
        assert a[k][()].tobytes() == b[k][()].tobytes(), k
print("ok: an interrupted segment and the one restored from its last checkpoint join to the whole run")

p = sub("join", *segs, "-o", P("probes.h5"), "--no-fields")
assert p.returncode == 0, p.stderr
with h5py.File(P("probes.h5"), "r") as f:
    assert "fields" not in f and f["probes/a/Vm"].shape == h5py.File(P("whole.h5"), "r")["probes/a/Vm"].shape

# Refusals: one line, exit 2, no output left.
bad_sub("join", segs[1], segs[0], "-o", P("x.h5"), want=(segs[0], "without gaps or overlaps"))
bad_sub("join", segs[0], segs[2], "-o", P("x.h5"), want=(segs[2], "starts at 14"))
# A segment restored from another run's checkpoint: same times, other states.
run("--output", P("other0.h5"), "--set", "time.duration_ms=7", "--set", "stimuli.0.amplitude_nA=3",
    "--checkpoint", P("c2.h5"), "--checkpoint-every", 7)
run("--output", P("other1.h5"), "--set", "time.duration_ms=13", "--restore", P("c2.h5"))
bad_sub("join", segs[0], P("other1.h5"), "-o", P("x.h5"),
        want=(P("other1.h5"), "differs from", "not restored from that segment's checkpoint"))
bad_sub("join", segs[0], P("nothing.h5"), "-o", P("x.h5"), want=(P("nothing.h5"), "no such file"))
bad_sub("join", *segs, "-o", P("joined.h5"), want=(P("joined.h5"), "exists", "--force"))
bad_sub("join", P("p.yaml"), "-o", P("x.h5"), want=(P("p.yaml"), "not an HDF5 file"))
assert not os.path.exists(P("x.h5")) and not os.path.exists(P("x.h5.tmp"))
shutil.rmtree(W)
print("ok: out of order, gap, another run's segment, missing file, existing output, not HDF5: refused")
