#!/usr/bin/python3
"""tissue_png.py — PNG pictures of a cardem tissue run.

    scripts/tissue_png.py vm OUT.h5 -o v.png --times 10,50,100 [--split]
    scripts/tissue_png.py vm OUT.h5 -o v.png --every 50 [--vmin -90 --vmax 40]
    scripts/tissue_png.py activation OUT.h5 -o act.png [--iso-step 5]

vm: the membrane potential snapshots /fields/Vm (output.snapshot_every_ms
with snapshot_fields: [Vm]) at the snapshot nearest each time (refused if
none lies within half a snapshot interval), one panel per time in one file,
or with --split one file per time (OUT_t<time>ms.png). Fixed colour range
(default -90..40 mV) so that panels and files compare.
activation: the activation-time map /analysis/activation/t_first_ms with
isochrones every --iso-step ms (default: a round step giving about 12
lines); never-activated cells are grey, outside the tissue is white.

Every cell is drawn as its own rectangle, width cell_width_um (x) by its
share of the fibre (y): fibre ix is a column of cells at x = its centre
+- width/2, each cell from halfway to its lower neighbour to halfway to its
upper one (+- length/2 at the fibre's ends). So the per-fibre vertical
offsets of the fibres layout are drawn as they are (a quad mesh with two
vertex columns per fibre); grids are the special case of no offsets.
Axes in mm with equal scales (the tissue's real aspect).
"""
import math
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from tissue_io import Parser, UserError, cli, open_h5, read_tissue, read_tissue_activation  # noqa: E402

import matplotlib  # noqa: E402
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def cell_mesh(T):
    """Vertices (X, Y) in mm of shape (ny+1, 2 nx) and a function mapping a
    per-cell array to the (ny, 2 nx - 1) masked colour array."""
    nx, ny, grid = T["nx"], T["ny"], T["grid"]     # grid[iy, ix] = cell index
    xc = T["x"][grid]                               # (ny, nx) centres
    yc = T["y"][grid]
    X = np.empty((ny + 1, 2 * nx))
    Y = np.empty((ny + 1, 2 * nx))
    xf = xc.mean(axis=0)
    X[:, 0::2] = xf - T["W"] / 2
    X[:, 1::2] = xf + T["W"] / 2
    e = np.empty((ny + 1, nx))
    e[0] = yc[0] - T["L"] / 2
    e[-1] = yc[-1] + T["L"] / 2
    e[1:-1] = 0.5 * (yc[:-1] + yc[1:])
    Y[:, 0::2] = e
    Y[:, 1::2] = e

    def colours(v):
        vv = np.asarray(v, float)[grid]
        data = np.zeros((ny, 2 * nx - 1))
        mask = np.ones((ny, 2 * nx - 1), bool)      # the zero-width quads between fibres
        data[:, 0::2] = np.where(np.isfinite(vv), vv, 0.0)
        mask[:, 0::2] = ~np.isfinite(vv)
        return np.ma.array(data, mask=mask)
    return X / 1000.0, Y / 1000.0, colours


def panel_size(T, width_in=2.6, max_h_in=6.5):
    w = T["nx"] * T["W"]
    h = T["ny"] * T["L"] + T["L"]
    asp = h / w
    pw = width_in if asp * width_in <= max_h_in else max_h_in / asp
    return max(pw, 0.6), min(asp * width_in, max_h_in)


def draw(ax, T, mesh, values, **kw):
    X, Y, colours = mesh
    m = ax.pcolormesh(X, Y, colours(values), shading="flat", antialiased=False, edgecolors="none",
                      rasterized=True, **kw)
    ax.set_aspect("equal")
    ax.set_xlim(X.min(), X.max())
    ax.set_ylim(Y.min(), Y.max())
    ax.set_xlabel("x (mm)")
    return m


def pick_snapshots(times, want, every, path):
    """Indices of the snapshots for --times (nearest, within half an
    interval) or --every (snapshots at multiples of EVERY ms)."""
    if times.size == 0:
        raise UserError(f"{path}: /fields/time_ms is empty")
    half = 0.5 * (np.median(np.diff(times)) if times.size > 1 else 0.0) + 1e-9
    if every is not None:
        if every <= 0:
            raise UserError(f"--every {every} must be a positive number of ms")
        k = np.round(times / every)
        idx = np.nonzero(np.abs(times - k * every) <= 1e-6 * max(1.0, every))[0]
        if idx.size == 0:
            raise UserError(f"{path}: no snapshot at a multiple of {every:g} ms "
                            f"(snapshots {times[0]:g}..{times[-1]:g} ms)")
        return list(idx)
    out = []
    for t in want:
        i = int(np.argmin(np.abs(times - t)))
        if abs(times[i] - t) > half:
            raise UserError(f"{path}: no snapshot near t = {t:g} ms (snapshots {times[0]:g}..{times[-1]:g} ms "
                            f"every {2 * half:.3g} ms)")
        out.append(i)
    return out


def parse_times(text):
    try:
        v = [float(s) for s in text.split(",") if s.strip()]
    except ValueError:
        raise UserError(f"--times '{text}': give times in ms separated by commas, e.g. 10,50,100")
    if not v:
        raise UserError("--times is empty")
    return v


def save(fig, path):
    d = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(d):
        raise UserError(f"{path}: directory {d} does not exist")
    fig.savefig(path, dpi=150)
    plt.close(fig)
    print(path)


def cmd_vm(a):
    f = open_h5(a.file)
    with f:
        T = read_tissue(f, a.file)
        if f"fields/{a.field}" not in f or "fields/time_ms" not in f:
            raise UserError(f"{a.file}: no /fields/{a.field}; set output.snapshot_every_ms and "
                            f"snapshot_fields: [{a.field}]")
        d = f[f"fields/{a.field}"]
        times = np.asarray(f["fields/time_ms"][:], float)
        if d.ndim != 2 or d.shape[1] != T["n"] or d.shape[0] != times.size:
            raise UserError(f"{a.file}: /fields/{a.field} has shape {d.shape}, expected ({times.size}, {T['n']})")
        unit = d.attrs.get("unit", "mV")
        unit = unit.decode() if isinstance(unit, bytes) else str(unit)
        idx = pick_snapshots(times, parse_times(a.times) if a.times else None, a.every, a.file)
        frames = [(times[i], np.asarray(d[i, :], float)) for i in idx]
    if not a.split and len(frames) > a.max_panels:
        raise UserError(f"{len(frames)} panels in one file; use --split for one file per time, "
                        f"or --max-panels {len(frames)}")
    mesh = cell_mesh(T)
    pw, ph = panel_size(T)
    kw = {"cmap": a.cmap, "vmin": a.vmin, "vmax": a.vmax}
    label = f"{a.field} ({unit})"
    if a.split:
        stem, ext = os.path.splitext(a.output)
        for t, v in frames:
            fig, ax = plt.subplots(figsize=(max(pw + 1.4, 2.8), ph + 0.9), layout="constrained")
            m = draw(ax, T, mesh, v, **kw)
            ax.set_ylabel("y (mm)")
            ax.set_title(f"t = {t:g} ms")
            fig.colorbar(m, ax=ax, label=label, shrink=0.8)
            save(fig, f"{stem}_t{t:g}ms{ext or '.png'}")
        return 0
    ncol = min(len(frames), a.columns)
    nrow = math.ceil(len(frames) / ncol)
    fig, axes = plt.subplots(nrow, ncol, figsize=(ncol * (pw + 0.45) + 1.3, nrow * (ph + 0.75)),
                             layout="constrained", squeeze=False, sharex=True, sharey=True)
    for k, ax in enumerate(axes.flat):
        if k >= len(frames):
            ax.set_visible(False)
            continue
        t, v = frames[k]
        m = draw(ax, T, mesh, v, **kw)
        ax.set_title(f"t = {t:g} ms")
        if k % ncol == 0:
            ax.set_ylabel("y (mm)")
    fig.colorbar(m, ax=axes, label=label, shrink=0.8)
    if a.title:
        fig.suptitle(a.title)
    save(fig, a.output)
    return 0


def nice_step(span, target=12):
    if not span > 0:
        return 1.0
    raw = span / target
    p = 10 ** math.floor(math.log10(raw))
    return min((m * p for m in (1, 2, 2.5, 5, 10)), key=lambda s: abs(s - raw))


def cmd_activation(a):
    T, A = read_tissue_activation(a.file)
    t = A["t_first_ms"]
    ok = np.isfinite(t)
    lo, hi = float(t[ok].min()), float(t[ok].max())
    step = a.iso_step or nice_step(hi - lo)
    if step <= 0:
        raise UserError(f"--iso-step {step} must be positive")
    mesh = cell_mesh(T)
    pw, ph = panel_size(T, width_in=3.2, max_h_in=7.0)
    fig, ax = plt.subplots(figsize=(max(pw + 1.6, 3.6), ph + 0.9), layout="constrained")
    m = draw(ax, T, mesh, t, cmap=a.cmap, vmin=lo, vmax=hi if hi > lo else lo + 1)
    if not ok.all():   # never-activated cells in grey
        from matplotlib.colors import ListedColormap
        draw(ax, T, mesh, np.where(ok, np.nan, 1.0), cmap=ListedColormap(["0.6"]), vmin=0, vmax=2)
    levels = np.arange(math.ceil(lo / step) * step, hi + 1e-9, step)
    if levels.size >= 1 and hi > lo and T["nx"] > 1 and T["ny"] > 1:
        grid = T["grid"]
        Z = np.ma.masked_invalid(t[grid])
        cs = ax.contour(T["x"][grid] / 1000.0, T["y"][grid] / 1000.0, Z, levels=levels, colors="k",
                        linewidths=0.6)
        if levels.size <= 30:
            ax.clabel(cs, fmt="%g", fontsize=6, inline=True)
    ax.set_ylabel("y (mm)")
    thr = A["threshold_mV"]
    ax.set_title(a.title or f"activation time, isochrones every {step:g} ms\n"
                            f"(V crossing {thr:g} mV after {A['t_start_ms']:g} ms)", fontsize=9)
    fig.colorbar(m, ax=ax, label="activation time (ms)", shrink=0.8)
    save(fig, a.output)
    return 0


def main(argv):
    ap = Parser(description=__doc__.split("\n\n")[0], formatter_class=Parser.raw, epilog=__doc__)
    sub = ap.add_subparsers(dest="cmd", required=True, parser_class=Parser)
    v = sub.add_parser("vm", help="V snapshots at given times")
    v.add_argument("file")
    v.add_argument("-o", "--output", required=True, help="PNG file (with --split: the stem of one file per time)")
    g = v.add_mutually_exclusive_group(required=True)
    g.add_argument("--times", help="times in ms, e.g. 10,50,100")
    g.add_argument("--every", type=float, help="every snapshot at a multiple of this many ms")
    v.add_argument("--split", action="store_true", help="one file per time instead of one panel per time")
    v.add_argument("--field", default="Vm", help="snapshot field (default Vm)")
    v.add_argument("--vmin", type=float, default=-90.0, help="colour range low end (default -90 mV)")
    v.add_argument("--vmax", type=float, default=40.0, help="colour range high end (default 40 mV)")
    v.add_argument("--cmap", default="viridis")
    v.add_argument("--columns", type=int, default=6, help="panels per row (default 6)")
    v.add_argument("--max-panels", type=int, default=24)
    v.add_argument("--title")
    c = sub.add_parser("activation", help="activation-time map with isochrones")
    c.add_argument("file")
    c.add_argument("-o", "--output", required=True)
    c.add_argument("--iso-step", type=float, help="ms between isochrones (default: about 12 lines)")
    c.add_argument("--cmap", default="plasma")
    c.add_argument("--title")
    a = ap.parse_args(argv)
    return cmd_vm(a) if a.cmd == "vm" else cmd_activation(a)


if __name__ == "__main__":
    cli(main)
