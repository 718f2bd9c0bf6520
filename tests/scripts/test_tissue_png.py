#!/usr/bin/python3
"""tissue_png.py writes valid PNGs (V panels, one file per time, activation
map) of a synthetic fibres tissue, and refuses bad input in one line."""
import os
import shutil

import matplotlib.image
import numpy as np

from common import bad, bad_sub, ok, workdir
import synth

W = workdir()
P = lambda name: os.path.join(W, name)  # noqa: E731
T = synth.fibres(48, 30, seed=2)
times = np.arange(0.0, 41.0, 5.0)
tf = synth.plane_wave(T, 0.5, -90.0)
vm = np.array([np.where(t >= tf, 20.0 - 2.0 * (t - tf), -85.0) for t in times])
tf[:10] = np.nan
synth.write(P("run.h5"), T, tf, vm=vm, times=times)


def png(path, min_w=200, min_h=200):
    with open(path, "rb") as fh:
        assert fh.read(8) == b"\x89PNG\r\n\x1a\n", f"{path}: not a PNG"
    img = matplotlib.image.imread(path)
    assert img.shape[0] >= min_h and img.shape[1] >= min_w, (path, img.shape)
    assert img[..., :3].std() > 0.05, f"{path}: blank image"
    return img.shape


out = ok("tissue_png.py", "vm", P("run.h5"), "-o", P("v.png"), "--times", "0,10,20.4")
assert out.strip() == P("v.png"), out
s3 = png(P("v.png"))
ok("tissue_png.py", "vm", P("run.h5"), "-o", P("one.png"), "--times", "10")
assert s3[1] > png(P("one.png"))[1], "three panels should be wider than one"
out = ok("tissue_png.py", "vm", P("run.h5"), "-o", P("s.png"), "--every", "20", "--split")
names = ["s_t0ms.png", "s_t20ms.png", "s_t40ms.png"]
assert out.split() == [P(n) for n in names], out
for n in names:
    png(P(n))
ok("tissue_png.py", "activation", P("run.h5"), "-o", P("act.png"))
png(P("act.png"))

bad("tissue_png.py", "vm", P("run.h5"), "-o", P("x.png"), "--times", "100", want=("no snapshot near t = 100 ms",))
synth.write(P("nofields.h5"), T, tf)
bad("tissue_png.py", "vm", P("nofields.h5"), "-o", P("x.png"), "--times", "1",
    want=(P("nofields.h5"), "no /fields/Vm", "snapshot_every_ms"))
synth.write(P("noact.h5"), T)
bad("tissue_png.py", "activation", P("noact.h5"), "-o", P("x.png"), want=("no /analysis/activation",))
bad_sub("tissue_png.py", "vm", P("run.h5"), "-o", P("x.png"), want=("--times", "--every"))
assert not os.path.exists(P("x.png"))
shutil.rmtree(W)
print("ok: tissue_png.py panels, per-time files and activation map are PNGs; bad input refused")
