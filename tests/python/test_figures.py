#!/usr/bin/python3
"""cardem.figures (traces, psd, strain-range, all) and cardem.xdmf on synthetic
outputs: a fibres tissue with snapshots (a plane wave, a strain field of
known extremes, moving cell positions) and probes recording sinusoids of
known frequency and a periodic AP train for 3 s.

- every subcommand writes a non-empty PNG, with one panel per field, one
  line per probe, the units on the axes and the time in the title;
- psd runs cardem-psd (argv[1], else build/bin/cardem-psd): the marked
  peak and the legend carry its DF, within 2e-4 Hz of the sinusoids'
  5 and 7.3 Hz (docs/analysis-psd.md: bias <= 1.4e-4 Hz at T = 2 s);
  1/CL of the train exactly 4 Hz;
- strain-range --json: the planted minimum and maximum exactly (value, time,
  cell), the percentiles those of numpy over the finite cells;
- missing probes, fields, cardem-psd: exit 2 and one line;
- the XDMF sidecar: parsed with xml.etree, every HDF5 reference resolved
  with h5py (path, shape, type), every attribute equal to the row of its
  dataset at the grid's time, the times those of /fields/time_ms; and,
  when pvpython is installed, opened by ParaView's XDMF reader.
"""
import json
import os
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET

import h5py
import matplotlib.image
import numpy as np

from common import bad, bad_sub, module, ok, workdir
import synth

PSD = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(synth.__file__), "..", "..", "build",
                                                          "bin", "cardem-psd")
assert os.access(PSD, os.X_OK), f"cardem-psd not found at {PSD}: build it or pass its path"
W = workdir()
P = lambda name: os.path.join(W, name)  # noqa: E731
fg = module("figures")
strain = module("strain")
cardem_bin = module("_bin")

# ---- the synthetic run -------------------------------------------------------
T = synth.fibres(20, 12, seed=4)
n = T["x"].size
times = np.arange(0.0, 61.0, 1.0)
tf = synth.plane_wave(T, 0.5, -90.0)
vm = synth.plane_wave_vm(T, times, -90.0, 0.5, 40.0)
rng = np.random.default_rng(7)
fs = 1e-3 * rng.uniform(-1.0, 1.0, (times.size, n))
fs[23, 17], fs[41, 200], fs[10, 5] = -0.0125, 0.0375, np.nan     # planted extremes, one cell without value
grow = (times / times[-1])[:, None]
px, py = T["x"] * (1 - 0.002 * grow), T["y"] * (1 + 0.003 * grow)
synth.write(P("run.h5"), T, tf, vm=vm, times=times,
            fields={"fibre_strain": (fs, "1"), "x": (px, "um"), "y": (py, "um")})
tp = np.arange(0.0, 3000.5, 1.0)
sine = lambda f_hz: -40.0 + 40.0 * np.sin(2 * np.pi * f_hz * tp / 1000.0)  # noqa: E731
ap = synth.ap_shape(2 * np.pi * (tp - 10.0) / 250.0)
sl = 2.0 + 0.05 * np.cos(2 * np.pi * 4 * tp / 1000.0)
cai = 1e-4 * (1 + np.sin(2 * np.pi * 4 * tp / 1000.0))
probes = {"1": (0, T["x"][0], T["y"][0], tp, {"Vm": (sine(5.0), "mV"), "SL": (sl, "um"), "ionic/Cai": (cai, "mM")}),
          "3": (130, T["x"][130], T["y"][130], tp, {"Vm": (ap, "mV"), "SL": (sl + 0.01, "um"),
                                                     "ionic/Cai": (cai, "mM")}),
          "5": (239, T["x"][239], T["y"][239], tp, {"Vm": (sine(7.3), "mV"), "SL": (sl - 0.01, "um")})}
with h5py.File(P("run.h5"), "a") as f:            # /probes/LABEL as cardem writes them (nested states too)
    for label, (cell, x, y, t, series) in probes.items():
        g = f.create_group(f"probes/{label}")
        g.attrs["cell"], g.attrs["x_um"], g.attrs["y_um"] = float(cell), x, y
        g.create_dataset("time_ms", data=t).attrs["unit"] = "ms"
        for name, (v, unit) in series.items():
            g.create_dataset(name, data=v).attrs["unit"] = unit
synth.write(P("vmonly.h5"), T, vm=vm, times=times)              # no probes, no strain, no activation
synth.write(P("bare.h5"), T)                                     # nothing to draw


def png(path):
    """A PNG of some size that is not one flat colour."""
    with open(path, "rb") as fh:
        assert fh.read(8) == b"\x89PNG\r\n\x1a\n", f"{path}: not a PNG"
    img = matplotlib.image.imread(path)
    assert min(img.shape[:2]) >= 200 and img[..., :3].std() > 0.05, (path, img.shape)


def panels(fig):
    return [ax for ax in fig.axes if ax.get_label() != "<colorbar>"]


# ---- traces --------------------------------------------------------------------
out = ok("figures", "traces", P("run.h5"), "-o", P("tr.png"))
assert out.strip() == P("tr.png"), out
png(P("tr.png"))
fig = fg.traces_figure(fg.parse(["traces", P("run.h5"), "-o", P("x.png")]))
axes = panels(fig)
assert [ax.get_ylabel() for ax in axes] == ["Vm (mV)", "SL (um)"], [ax.get_ylabel() for ax in axes]
assert all(len(ax.get_lines()) == 3 for ax in axes) and axes[-1].get_xlabel() == "t (ms)"
assert np.array_equal(axes[0].get_lines()[2].get_ydata(), sine(7.3)), "probe 5's V is the third line"
title = fig.texts[0].get_text()
assert "probes 1, 3, 5" in title and "t = 0–3000 ms" in title, title
legend = [t.get_text() for t in axes[0].get_legend().get_texts()]
assert legend[1].startswith("3 (cell 130 at "), legend
fg.plt.close(fig)
fig = fg.traces_figure(fg.parse(["traces", P("run.h5"), "-o", P("x.png"), "--probes", "5,1", "--fields", "Cai,Vm",
                                 "--from-ms", "100", "--to-ms", "200"]))
axes = panels(fig)
assert [ax.get_ylabel() for ax in axes] == ["Cai (mM)", "Vm (mV)"], [ax.get_ylabel() for ax in axes]
assert len(axes[0].get_lines()) == 1 and len(axes[1].get_lines()) == 2, "Cai only at probe 1"
assert axes[1].get_xlim() == (100.0, 200.0) and np.array_equal(axes[1].get_lines()[0].get_xdata(), tp[100:201])
fg.plt.close(fig)
ok("figures", "traces", P("run.h5"), "-o", P("trc.png"), "--cells", "3,200", "--fields", "Vm,fibre_strain")
png(P("trc.png"))
fig = fg.traces_figure(fg.parse(["traces", P("run.h5"), "-o", P("x.png"), "--cells", "3,200", "--fields",
                                 "fibre_strain"]))
(ax,) = panels(fig)
assert np.array_equal(ax.get_lines()[1].get_ydata(), fs[:, 200], equal_nan=True) and \
    ax.get_ylabel() == "fibre_strain (dimensionless)"
fg.plt.close(fig)
bad_sub("figures", "traces", P("run.h5"), "-o", P("x.png"), "--probes", "1,7", want=("no probe '7'", "1, 3, 5"))
bad_sub("figures", "traces", P("run.h5"), "-o", P("x.png"), "--fields", "Vm,Nai",
        want=("record no 'Nai'", "ionic/Cai"))
bad("figures", "traces", P("run.h5"), "-o", P("x.png"), "--probes", "5", "--fields", "Cai",
    want=("probe 5 records no 'Cai'",))
bad("figures", "traces", P("vmonly.h5"), "-o", P("x.png"), want=("no /probes",))
bad("figures", "traces", P("run.h5"), "-o", P("x.png"), "--cells", "240", want=("cell 240 is outside",))
bad("figures", "traces", P("run.h5"), "-o", P("x.png"), "--cells", "1", "--fields", "SL", want=("no /fields/SL",))

# ---- psd ---------------------------------------------------------------------
out = ok("figures", "psd", P("run.h5"), "-o", P("psd.png"), "--psd-bin", PSD)
png(P("psd.png"))
fig, doc, peaks = fg.psd_figure(fg.parse(["psd", P("run.h5"), "-o", P("x.png"), "--psd-bin", PSD]))
(ax,) = panels(fig)
assert ax.get_yscale() == "log" and ax.get_xlabel() == "frequency (Hz)" and "mV²/Hz" in ax.get_ylabel()
names = [s["name"] for s in doc["series"]]
assert names == ["probe 1/Vm", "probe 3/Vm", "probe 5/Vm"], names
for name, f0, tol in (("probe 1/Vm", 5.0, 2e-4), ("probe 5/Vm", 7.3, 2e-4), ("probe 3/Vm", 4.0, 2e-3)):
    assert abs(peaks[name][0] - f0) < tol, (name, peaks[name], f0)
marks = [ln for ln in ax.get_lines() if ln.get_marker() == "v"]
assert [m.get_xdata()[0] for m in marks] == [peaks[k][0] for k in names], "a marker at each DF"
assert [m.get_ydata()[0] for m in marks] == [peaks[k][1] for k in names], "... at the peak's height"
legend = [t.get_text() for t in ax.get_legend().get_texts()]
s1 = doc["series"][0]
assert legend[0] == f"probe 1/Vm: DF {peaks['probe 1/Vm'][0]:.6g} Hz (1/CL {s1['CL_Hz']:.6g} Hz, 9 cycles)", legend
assert legend[1] == f"probe 3/Vm: DF {peaks['probe 3/Vm'][0]:.6g} Hz (1/CL 4 Hz, 7 cycles)", legend
assert "t = 1000–3000 ms" in ax.get_title(), ax.get_title()
fg.plt.close(fig)
fig, doc, peaks = fg.psd_figure(fg.parse(["psd", P("run.h5"), "-o", P("x.png"), "--psd-bin", PSD, "--probe", "5",
                                          "--from-ms", "500", "--to-ms", "2600"]))
legend = [t.get_text() for t in panels(fig)[0].get_legend().get_texts()]
assert legend[0] == f"probe 5/Vm: DF {peaks['probe 5/Vm'][0]:.6g} Hz (1/CL {doc['series'][0]['CL_Hz']:.6g} Hz, " \
    "14 cycles)", legend
assert list(peaks) == ["probe 5/Vm"] and abs(peaks["probe 5/Vm"][0] - 7.3) < 2e-4 and doc["window_ms"] == [500, 2600]
fg.plt.close(fig)
fig, doc, peaks = fg.psd_figure(fg.parse(["psd", P("run.h5"), "-o", P("x.png"), "--psd-bin", PSD, "--probe", "1",
                                          "--field", "SL"]))
(ax,) = panels(fig)
legend = [t.get_text() for t in ax.get_legend().get_texts()]
assert abs(peaks["probe 1/SL"][0] - 4.0) < 2e-4 and "SL" in ax.get_ylabel() and "um²/Hz" in ax.get_ylabel(), peaks
assert legend[0].endswith("(1/CL none: 0 crossings of -20 um)"), legend
fg.plt.close(fig)
bad_sub("figures", "psd", P("run.h5"), "-o", P("x.png"), "--psd-bin", PSD, "--probe", "9",
        want=("cardem-psd", "no probe '9'"))
bad("figures", "psd", P("run.h5"), "-o", P("x.png"), "--psd-bin", PSD, "--cell", "3", want=("covers 0-60 ms",))
bad_sub("figures", "psd", P("run.h5"), "-o", P("x.png"), "--psd-bin", P("nonexistent"),
        want=("--psd-bin", "no such executable"))
path, here = os.environ.get("PATH", ""), cardem_bin.HERE
os.environ["PATH"], cardem_bin.HERE = W, W         # no build/bin/cardem-psd beside the package, nothing on PATH
try:
    bad("figures", "psd", P("run.h5"), "-o", P("x.png"), want=("cardem-psd not found", "--psd-bin", "CARDEM_BIN"))
    os.environ["CARDEM_BIN"] = os.path.dirname(PSD)  # the environment variable finds it
    fig = fg.psd_figure(fg.parse(["psd", P("run.h5"), "-o", P("x.png"), "--probe", "1"]))[0]
    fg.plt.close(fig)
finally:
    os.environ["PATH"], cardem_bin.HERE = path, here
    os.environ.pop("CARDEM_BIN")

# ---- strain-range ------------------------------------------------------------
out = ok("figures", "strain-range", P("run.h5"), "-o", P("sr.png"), "--json")
lines = out.splitlines()
assert lines[0] == P("sr.png"), lines[0]
png(P("sr.png"))
s = json.loads("\n".join(lines[1:]))
assert (s["min"], s["t_min_ms"], s["cell_min"]) == (-0.0125, 23.0, 17), s
assert (s["max"], s["t_max_ms"], s["cell_max"]) == (0.0375, 41.0, 200), s
p5 = np.nanpercentile(fs, 5, axis=1)
p95 = np.nanpercentile(fs, 95, axis=1)
assert np.isclose(s["p5_low"], p5.min(), rtol=1e-15, atol=0) and np.isclose(s["p95_high"], p95.max(), rtol=1e-15,
                                                                              atol=0), (s, p5.min(), p95.max())
assert s["unit"] == "1" and s["snapshots"] == 61 and s["snapshots_without_values"] == 0
s = json.loads(ok("figures", "strain-range", P("run.h5"), "--json", "--from-ms", "30", "--to-ms", "60"))
row = np.nanmin(fs[30:], axis=1)
assert s["min"] == row.min() and s["t_min_ms"] == 30.0 + row.argmin() and s["max"] == 0.0375, s
a = fg.parse(["strain-range", P("run.h5"), "-o", P("x.png")])
t, st, s = strain.field_range(a.file, a.field, a.from_ms, a.to_ms)
fig = fg.range_figure(a, t, st, s)
(ax,) = panels(fig)
mx = [ln for ln in ax.get_lines() if ln.get_label() == "max"][0]
assert np.array_equal(mx.get_ydata(), np.nanmax(fs, axis=1)) and ax.get_ylabel() == "fibre_strain (dimensionless)"
assert "range -0.0125 (t = 23 ms) to 0.0375 (t = 41 ms)" in ax.get_title(), ax.get_title()
fg.plt.close(fig)
bad_sub("figures", "strain-range", P("run.h5"), "-o", P("x.png"), "--field", "strain",
        want=("no /fields/strain", "fibre_strain"))
bad("figures", "strain-range", P("run.h5"), want=("-o", "--json"))
bad("figures", "strain-range", P("run.h5"), "--json", "--from-ms", "70", want=("no snapshot in",))
assert not os.path.exists(P("x.png"))

# ---- all ---------------------------------------------------------------------
os.mkdir(P("all"))
out = ok("figures", "all", P("run.h5"), "--outdir", P("all"), "--psd-bin", PSD)
made = sorted(os.listdir(P("all")))
want = [f"run_{k}.png" for k in ("activation", "fibre_strain", "fibre_strain_range", "psd", "tips", "traces", "vm")]
assert made == sorted(want + ["run_tips.txt"]), (made, out)
for k in want:
    png(os.path.join(P("all"), k))
assert "note:" not in out and out.splitlines()[-1].startswith("7 figures in"), out
os.mkdir(P("all2"))
out = ok("figures", "all", P("vmonly.h5"), "--outdir", P("all2"), "--psd-bin", PSD, "--panels", "3")
notes = [ln for ln in out.splitlines() if ln.startswith("note:")]
assert len(notes) == 4 and "traces skipped: no /probes" in notes[0] and "covers 0-60 ms" in notes[1] and \
    "strain maps and range skipped" in notes[2] and "activation map skipped" in notes[3], out
assert sorted(os.listdir(P("all2"))) == ["vmonly_tips.png", "vmonly_tips.txt", "vmonly_vm.png"], os.listdir(P("all2"))
bad("figures", "all", P("bare.h5"), "--outdir", P("all2"), want=("no figure could be made",))
bad("figures", "all", P("run.h5"), "--outdir", P("nodir"), want=("--outdir", "no such directory"))

# ---- XDMF sidecar ------------------------------------------------------------


def resolve(item, base):
    """The values a DataItem stands for, checking each HDF5 reference: the
    file and dataset exist, with the stated dimensions and number type."""
    dims = tuple(int(v) for v in item.get("Dimensions").split())
    if item.get("ItemType") == "HyperSlab":
        sel, src = list(item)
        start, stride, count = np.array(sel.text.split(), int).reshape(3, -1)
        data = resolve(src, base)
        assert (start + stride * (count - 1) < data.shape).all(), "hyperslab outside its dataset"
        out = data[tuple(slice(a, a + b * c, b) for a, b, c in zip(start, stride, count))]
        assert out.size == np.prod(dims), (out.shape, dims)
        return out.reshape(dims)
    if item.get("Format") == "XML":
        return np.array(item.text.split(), float).reshape(dims)
    assert item.get("Format") == "HDF", item.attrib
    fname, dset = item.text.strip().rsplit(":", 1)
    fpath = os.path.join(base, fname)
    assert os.path.exists(fpath), fpath
    with h5py.File(fpath, "r") as f:
        assert dset in f, (fpath, dset)
        d = f[dset]
        assert d.shape == dims, (dset, d.shape, dims)
        kind = {"Float": "f", "Int": "i", "UInt": "u"}[item.get("NumberType")]
        assert d.dtype.kind == kind and d.dtype.itemsize == int(item.get("Precision")), (dset, d.dtype, item.attrib)
        return d[()]


def check_xdmf(xmf, h5, moving):
    """Every grid of the sidecar against the HDF5 file: times, positions, attributes."""
    base = os.path.dirname(xmf)
    root = ET.parse(xmf).getroot()
    assert root.tag == "Xdmf" and root.get("Version") == "3.0", root.attrib
    (coll,) = root.find("Domain").findall("Grid")
    assert coll.get("GridType") == "Collection" and coll.get("CollectionType") == "Temporal", coll.attrib
    grids = coll.findall("Grid")
    with h5py.File(h5, "r") as f:
        t = f["fields/time_ms"][:]
        fields = sorted(k for k in f["fields"] if k != "time_ms")
        static = {"fibre": f["tissue/fibre"][:], "row": f["tissue/row"][:]}
        if "analysis" in f:
            for k in f["analysis/activation"]:
                static["activation/" + k] = f["analysis/activation/" + k][:]
        assert [float(g.find("Time").get("Value")) for g in grids] == list(t), "one grid per snapshot time"
        for k, g in enumerate(grids):
            top = g.find("Topology")
            assert (top.get("TopologyType"), top.get("NumberOfElements"), top.get("NodesPerElement")) == \
                ("Polyvertex", str(n), "1"), top.attrib
            geo = g.find("Geometry")
            assert geo.get("GeometryType") == "X_Y"
            gx, gy = (resolve(it, base) for it in geo.findall("DataItem"))
            wx, wy = (f["fields/x"][k], f["fields/y"][k]) if moving else (f["tissue/x_um"][:], f["tissue/y_um"][:])
            assert np.array_equal(gx, wx) and np.array_equal(gy, wy), f"geometry of grid {k}"
            att = {a.get("Name"): resolve(a.find("DataItem"), base) for a in g.findall("Attribute")}
            assert sorted(att) == sorted(fields + list(static)), sorted(att)
            for name in fields:
                assert np.array_equal(att[name], f["fields/" + name][k], equal_nan=True), (k, name)
            for name, v in static.items():
                assert np.array_equal(att[name], v, equal_nan=True), name
    return len(grids)


out = ok("xdmf", P("run.h5"))
assert out.startswith(P("run.xmf") + ": 61 snapshots of 240 cells, geometry moving"), out
assert check_xdmf(P("run.xmf"), P("run.h5"), moving=True) == 61
os.mkdir(P("view"))
ok("xdmf", P("vmonly.h5"), "-o", P("view/v.xmf"))
assert "../vmonly.h5:/fields/Vm" in open(P("view/v.xmf")).read(), "the HDF5 path relative to the sidecar"
assert check_xdmf(P("view/v.xmf"), P("vmonly.h5"), moving=False) == 61
# the checker itself fails on a wrong reference, shape or time
text = open(P("run.xmf")).read()
for old, new in (("run.h5:/fields/Vm", "run.h5:/fields/Vmm"), ('Dimensions="61 240"', 'Dimensions="60 240"'),
                 ('<Time Value="7"', '<Time Value="7.5"')):
    with open(P("broken.xmf"), "w") as fh:
        fh.write(text.replace(old, new, 1))
    try:
        check_xdmf(P("broken.xmf"), P("run.h5"), moving=True)
    except AssertionError:
        pass
    else:
        raise AssertionError(f"check_xdmf accepted {new}")
out = ok("xdmf", P("bare.h5"))
grid = ET.parse(P("bare.xmf")).getroot().find("Domain/Grid")
assert grid.get("GridType") == "Uniform" and grid.find("Time") is None and "0 snapshots" in out, out
bad_sub("xdmf", P("missing.h5"), want=("no such file",))
bad("xdmf", P("run.h5"), "-o", P("nodir/x.xmf"), want=("does not exist",))

PV = shutil.which("pvpython")
if PV:
    script = P("pv_check.py")
    with open(script, "w") as fh:
        fh.write(
            "import sys, json\n"
            "import paraview.simple as ps\n"
            "from paraview import servermanager as sm\n"
            "from vtk.numpy_interface import dataset_adapter as dsa\n"
            "r = ps.XDMFReader(FileNames=[sys.argv[1]])\n"
            "ts = list(r.TimestepValues)\n"
            "r.UpdatePipeline(ts[int(sys.argv[2])])\n"
            "w = dsa.WrapDataObject(sm.Fetch(r))\n"
            "print(json.dumps({'times': ts, 'points': [list(map(float, p)) for p in w.Points],\n"
            "                  'Vm': [float(v) for v in w.PointData['Vm']], 'arrays': sorted(w.PointData.keys())}))\n")
    p = subprocess.run([PV, script, P("run.xmf"), "40"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                       timeout=120)
    assert p.returncode == 0, p.stderr[-2000:]
    pv = json.loads(p.stdout.strip().splitlines()[-1])
    pts = np.array(pv["points"])
    assert pv["times"] == list(times), pv["times"][:5]
    assert np.array_equal(pts[:, 0], px[40]) and np.array_equal(pts[:, 1], py[40]) and not pts[:, 2].any()
    assert np.array_equal(pv["Vm"], vm[40]) and "fibre_strain" in pv["arrays"], pv["arrays"]
    note = "ParaView's XDMF reader (pvpython) opens it: times, moving positions and Vm as written"
else:
    note = "pvpython not installed: the ParaView check was skipped"
shutil.rmtree(W)
print("ok: cardem.figures traces/psd/strain-range/all write PNGs with units and times; DF of 5 and 7.3 Hz marked within "
      "2e-4 Hz; the planted strain range exactly; missing probes, fields and cardem-psd refused in one line; "
      f"XDMF references, shapes, rows and times checked; {note}")
