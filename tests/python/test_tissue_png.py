#!/usr/bin/python3
"""cardem.png writes valid PNGs (V panels, one file per time, activation
map, any snapshot field, cells at their deformed positions) of a synthetic
fibres tissue, and refuses bad input in one line."""
import os
import shutil

import matplotlib.image
import numpy as np

from common import bad, bad_sub, module, ok, workdir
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


out = ok("png", "vm", P("run.h5"), "-o", P("v.png"), "--times", "0,10,20.4")
assert out.strip() == P("v.png"), out
s3 = png(P("v.png"))
ok("png", "vm", P("run.h5"), "-o", P("one.png"), "--times", "10")
assert s3[1] > png(P("one.png"))[1], "three panels should be wider than one"
out = ok("png", "vm", P("run.h5"), "-o", P("s.png"), "--every", "20", "--split")
names = ["s_t0ms.png", "s_t20ms.png", "s_t40ms.png"]
assert out.split() == [P(n) for n in names], out
for n in names:
    png(P(n))
ok("png", "activation", P("run.h5"), "-o", P("act.png"))
png(P("act.png"))

bad("png", "vm", P("run.h5"), "-o", P("x.png"), "--times", "100", want=("no snapshot near t = 100 ms",))
synth.write(P("nofields.h5"), T, tf)
bad("png", "vm", P("nofields.h5"), "-o", P("x.png"), "--times", "1",
    want=(P("nofields.h5"), "no /fields/Vm", "snapshot_every_ms"))
synth.write(P("noact.h5"), T)
bad("png", "activation", P("noact.h5"), "-o", P("x.png"), want=("no /analysis/activation",))
bad_sub("png", "vm", P("run.h5"), "-o", P("x.png"), want=("--times", "--every"))
assert not os.path.exists(P("x.png"))

# ---- field: any snapshot field; deformed: cells at /fields/x, /fields/y ----
tp = module("png")


def drawn(*argv):
    """[(clim, xlim, ylim, titles, colour bar label)] of the figures of a vm/field command."""
    out = []
    for fig, _ in tp.figures(tp.parse([str(v) for v in argv])):
        axes = [ax for ax in fig.axes if ax.collections and ax.get_label() != "<colorbar>"]
        cb = [ax for ax in fig.axes if ax.get_label() == "<colorbar>"]
        ax = axes[0]
        titles = [x.get_title() for x in axes] + [t.get_text() for t in fig.texts]   # fig.texts: the suptitle
        out.append((ax.collections[0].get_clim(), ax.get_xlim(), ax.get_ylim(), titles, cb[0].get_ylabel()))
        tp.plt.close(fig)
    return out


# a strain of known extremes: at 10 ms from -0.002 to +0.001, at 20 ms from
# -0.0005 to +0.0015, far larger at the times not drawn
ramp = (T["y"] - T["y"].min()) / np.ptp(T["y"])            # 0 .. 1 down the fibres
fs = np.array([-0.002 + 0.003 * ramp if t == 10 else -0.0005 + 0.002 * ramp if t == 20 else 0.05 * ramp
               for t in times])
isac = np.array([-3.0 + 5.0 * ramp + 0.01 * t for t in times])
ex, ey = -0.001, 0.003                                      # a uniform stretch at 20 ms only
grow = np.where(times >= 20, 1.0, 0.0)[:, None]
px = T["x"][None, :] * (1 + ex * grow)
py = T["y"][None, :] * (1 + ey * grow)
synth.write(P("em.h5"), T, tf, vm=vm, times=times,
            fields={"fibre_strain": (fs, "1"), "I_sac": (isac, "pA"), "x": (px, "um"), "y": (py, "um")})

out = ok("png", "field", P("em.h5"), "--field", "fibre_strain", "-o", P("fs.png"), "--times", "10,20")
assert out.strip() == P("fs.png"), out
png(P("fs.png"))
(clim, xl, yl, titles, cb), = drawn("field", P("em.h5"), "--field", "fibre_strain", "-o", P("fs.png"), "--times", "10,20")
assert np.allclose(clim, (-0.002, 0.002), rtol=1e-12, atol=0), f"strain colours not symmetric about 0: {clim}"
assert cb == "fibre_strain (dimensionless)", cb
(clim, *_), = drawn("field", P("em.h5"), "--field", "fibre_strain", "-o", P("x.png"), "--times", "20", "--vmax", "0.01")
assert clim == (-0.01, 0.01), clim
(clim, *_, cb), = drawn("field", P("em.h5"), "--field", "I_sac", "-o", P("x.png"), "--times", "10,20")
assert np.allclose(clim, (-3.0 + 0.1, 2.0 + 0.2)) and cb == "I_sac (pA)", (clim, cb)
(clim, *_, cb), = drawn("vm", P("em.h5"), "-o", P("x.png"), "--times", "10")
assert clim == (-90.0, 40.0) and cb == "Vm (mV)", (clim, cb)
bad("png", "field", P("em.h5"), "--field", "SL", "-o", P("x.png"), "--times", "10",
    want=(P("em.h5"), "no /fields/SL", "fields present: I_sac, Vm, fibre_strain, x, y"))
bad_sub("png", "field", P("em.h5"), "--field", "SL", "-o", P("x.png"), "--times", "10",
        want=("no /fields/SL", "fibre_strain"))

# deformed: the drawn extent is the layout's, each centre moved by M times its displacement
L, Wd = synth.L_UM, synth.W_UM


def extent(k):
    """(x, y) limits in mm of the tissue stretched by k (ex, ey) about the origin."""
    x, y = T["x"] * (1 + k * ex), T["y"] * (1 + k * ey)
    return ((x.min() - Wd / 2) / 1000, (x.max() + Wd / 2) / 1000), ((y.min() - L / 2) / 1000, (y.max() + L / 2) / 1000)


(_, xl0, yl0, _, _), = drawn("vm", P("em.h5"), "-o", P("x.png"), "--times", "20")
assert np.allclose((xl0, yl0), extent(0), rtol=1e-12), (xl0, yl0, extent(0))
for M in (1, 50):
    (_, xl, yl, titles, _), = drawn("vm", P("em.h5"), "-o", P("x.png"), "--times", "20", "--deformed", "--magnify", M)
    assert np.allclose((xl, yl), extent(M), rtol=1e-12), (M, xl, yl, extent(M))
    assert any(f"displacement ×{M}" in t for t in titles), titles
assert yl[1] - yl0[1] > 0.2, f"a 0.3 % stretch x50 should move the top edge visibly: {yl0} -> {yl}"
# two panels (0 ms undeformed, 20 ms stretched) share the union of their extents
(_, xl, yl, _, _), = drawn("field", P("em.h5"), "--field", "fibre_strain", "-o", P("x.png"), "--times", "0,20",
                           "--deformed", "--magnify", "50")
(x50, y50), (x0, y0) = extent(50), extent(0)
assert np.allclose((xl, yl), ((x50[0], x0[1]), (y0[0], y50[1])), rtol=1e-12), (xl, yl)
# each cell a quad of the cell width at its displaced centre, reaching halfway to its fibre neighbours
Tr = synth.fibres(4, 3, seed=5)
Tr.update(n=12, L=L, W=Wd, grid=np.arange(12).reshape(3, 4))
cx, cy = Tr["x"] + np.arange(12), Tr["y"] + 10.0 * np.arange(12)
X, Y, colours = tp.cell_mesh(Tr, tp.displaced(Tr, cx, cy, 2.0))
c = colours(np.arange(12.0))
for i in range(12):
    iy, ix = divmod(i, 4)
    qx, qy = X[2 * iy:2 * iy + 2, 2 * ix:2 * ix + 2] * 1000, Y[2 * iy:2 * iy + 2, 2 * ix:2 * ix + 2] * 1000
    dx, dy = Tr["x"][i] + 2 * i, Tr["y"][i] + 20.0 * i
    lo = dy - L / 2 if iy == 0 else 0.5 * (dy + Tr["y"][i - 4] + 20.0 * (i - 4))
    hi = dy + L / 2 if iy == 2 else 0.5 * (dy + Tr["y"][i + 4] + 20.0 * (i + 4))
    assert np.allclose(qx, [[dx - Wd / 2, dx + Wd / 2]] * 2) and np.allclose(qy, [[lo, lo], [hi, hi]]), (i, qx, qy)
    assert c[2 * iy, 2 * ix] == i and not c.mask[2 * iy, 2 * ix]
assert c.mask.sum() == c.size - 12, "only the cells' own quads are coloured"
out = ok("png", "field", P("em.h5"), "--field", "fibre_strain", "-o", P("d.png"), "--every", "10",
         "--split", "--deformed", "--magnify", "50")
assert out.split() == [P(f"d_t{t}ms.png") for t in (0, 10, 20, 30, 40)], out
png(P("d_t20ms.png"))
bad("png", "vm", P("run.h5"), "-o", P("x.png"), "--times", "10", "--deformed",
    want=(P("run.h5"), "--deformed needs", "/fields/x", "snapshot_fields"))
bad_sub("png", "field", P("run.h5"), "--field", "Vm", "-o", P("x.png"), "--times", "10", "--deformed",
        want=("--deformed needs",))
bad("png", "vm", P("em.h5"), "-o", P("x.png"), "--times", "10", "--magnify", "5", want=("--deformed",))
assert not os.path.exists(P("x.png"))
shutil.rmtree(W)
print("ok: cardem.png panels, per-time files, activation map and snapshot fields are PNGs; strain colours "
      "symmetric; deformed cells at layout + M x displacement; bad input refused")
