"""cardem.png — PNG pictures of a cardem tissue run.

    python3 -m cardem.png vm OUT.h5 -o v.png --times 10,50,100 [--split] [--deformed --magnify 100]
    python3 -m cardem.png field OUT.h5 --field fibre_strain -o s.png --times 100,200 [--cmap RdBu_r]
    python3 -m cardem.png activation OUT.h5 -o act.png [--iso-step 5]

vm and field: snapshots of /fields/Vm or any /fields/NAME drawn on the
cells (one panel per time, or one file each with --split; strains on a
symmetric colour range; --deformed at the moving centres /fields/x, y);
activation: the map of /analysis/activation/t_first_ms with isochrones.
docs/analysis.md, "Pictures".
"""
import math
import os

import numpy as np

from .cli import Parser, UserError, cli
from .io import open_h5, read_tissue, read_tissue_activation, snapshot_field, snapshot_times

from .plot import plt, save, unit_label


def cell_mesh(T, xy=None):
    """Vertices (X, Y) in mm and a function mapping a per-cell array to the
    masked colour array. xy: cell centres (um) to draw at instead of the
    layout's (the deformed view). Layout: (ny+1, 2 nx) vertices, the cells
    of a fibre sharing their vertex rows at the fibre's x; xy: (2 ny, 2 nx),
    each cell its own pair of rows at its own x (the zero-height quads
    between the cells of a fibre masked, as the zero-width ones between
    fibres are)."""
    nx, ny, grid = T["nx"], T["ny"], T["grid"]     # grid[iy, ix] = cell index
    x, y = (T["x"], T["y"]) if xy is None else xy
    xc = np.asarray(x, float)[grid]                 # (ny, nx) centres
    yc = np.asarray(y, float)[grid]
    e = np.empty((ny + 1, nx))                      # the cells' lower/upper edges
    e[0] = yc[0] - T["L"] / 2
    e[-1] = yc[-1] + T["L"] / 2
    e[1:-1] = 0.5 * (yc[:-1] + yc[1:])
    if xy is None:
        step, xv, yv = 1, np.broadcast_to(xc.mean(axis=0), e.shape), e
    else:
        step, xv = 2, np.repeat(xc, 2, axis=0)
        yv = np.empty((2 * ny, nx))
        yv[0::2], yv[1::2] = e[:-1], e[1:]
    X = np.empty((xv.shape[0], 2 * nx))
    X[:, 0::2] = xv - T["W"] / 2
    X[:, 1::2] = xv + T["W"] / 2
    Y = np.repeat(yv, 2, axis=1)
    shape = (X.shape[0] - 1, 2 * nx - 1)

    def colours(v):
        vv = np.asarray(v, float)[grid]
        data = np.zeros(shape)
        mask = np.ones(shape, bool)
        data[0::step, 0::2] = np.where(np.isfinite(vv), vv, 0.0)
        mask[0::step, 0::2] = ~np.isfinite(vv)
        return np.ma.array(data, mask=mask)
    return X / 1000.0, Y / 1000.0, colours


def displaced(T, sx, sy, magnify):
    """Centres (um) to draw at: layout + magnify * (snapshot - layout); a
    cell without a finite snapshot position stays at its layout place."""
    dx, dy = sx - T["x"], sy - T["y"]
    good = np.isfinite(dx) & np.isfinite(dy)
    return (T["x"] + magnify * np.where(good, dx, 0.0), T["y"] + magnify * np.where(good, dy, 0.0))


def panel_size(T, width_in=2.6, max_h_in=6.5):
    """(width, height) in inches of one tissue panel, the tissue's aspect kept."""
    w = T["nx"] * T["W"]
    h = T["ny"] * T["L"] + T["L"]
    asp = h / w
    pw = width_in if asp * width_in <= max_h_in else max_h_in / asp
    return max(pw, 0.6), min(asp * width_in, max_h_in)


def draw(ax, T, mesh, values, **kw):
    """Draw per-cell values on the mesh (mm) into ax; returns the QuadMesh."""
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
    """--times 'T1,T2,...' (ms) as a list of floats."""
    try:
        v = [float(s) for s in text.split(",") if s.strip()]
    except ValueError:
        raise UserError(f"--times '{text}': give times in ms separated by commas, e.g. 10,50,100")
    if not v:
        raise UserError("--times is empty")
    return v


def read_frames(a):
    """(tissue, [(t, values, mesh)], unit) of the chosen snapshots of a.field;
    with a.deformed each mesh is drawn at the displaced cell centres."""
    with open_h5(a.file) as f:
        T = read_tissue(f, a.file)
        times = snapshot_times(f, a.file, a.field)
        d, unit = snapshot_field(f, a.file, a.field, T["n"], times.size)
        if a.deformed:
            if not all(f"fields/{k}" in f for k in ("x", "y")):
                raise UserError(f"{a.file}: --deformed needs the cell positions /fields/x and /fields/y; "
                                f"add x and y to output.snapshot_fields")
            px, py = (snapshot_field(f, a.file, k, T["n"], times.size)[0] for k in ("x", "y"))
        idx = pick_snapshots(times, parse_times(a.times) if a.times else None, a.every, a.file)
        if not a.split and len(idx) > a.max_panels:
            raise UserError(f"{len(idx)} panels in one file; use --split for one file per time, "
                            f"or --max-panels {len(idx)}")
        layout = cell_mesh(T)
        frames = [(times[i], np.asarray(d[i, :], float),
                   cell_mesh(T, displaced(T, np.asarray(px[i, :], float), np.asarray(py[i, :], float),
                                          a.magnify)) if a.deformed else layout) for i in idx]
    return T, frames, unit


def colour_range(name, frames, vmin, vmax):
    """--vmin/--vmax, or for a strain (name contains "strain") +-max |v|
    (one end given: the other its mirror), else min..max over the frames."""
    strain = "strain" in name
    if strain and (vmin is None) != (vmax is None):
        vmin, vmax = (-vmax, vmax) if vmin is None else (vmin, -vmin)
    if vmin is None or vmax is None:
        v = np.concatenate([fr[1] for fr in frames])
        v = v[np.isfinite(v)]
        if v.size == 0:
            raise UserError(f"{name} has no finite value at the chosen times; give --vmin and --vmax")
        if strain:
            m = float(np.abs(v).max()) or 1.0
            lo, hi = -m, m
        else:
            lo, hi = float(v.min()), float(v.max())
            if hi <= lo:
                pad = 0.01 * abs(lo) or 1.0
                lo, hi = lo - pad, hi + pad
        vmin = lo if vmin is None else vmin
        vmax = hi if vmax is None else vmax
    if not vmax > vmin:
        raise UserError(f"colour range {vmin:g}..{vmax:g}: --vmax must be above --vmin")
    return vmin, vmax


def limits(axes, frames):
    """The same limits on every panel: the union of the frames' extents."""
    xs = [fr[2][0] for fr in frames]
    ys = [fr[2][1] for fr in frames]
    for ax in axes:
        ax.set_xlim(min(X.min() for X in xs), max(X.max() for X in xs))
        ax.set_ylim(min(Y.min() for Y in ys), max(Y.max() for Y in ys))


def colour_bar(fig, m, ax, label):
    """A colour bar beside ax with label and compact tick labels."""
    cb = fig.colorbar(m, ax=ax, label=label, shrink=0.8)
    cb.formatter.set_powerlimits((-3, 4))      # strains of 1e-4 as "1e-4" times a few, not 0.000100
    cb.update_ticks()


def figures(a):
    """(figure, file) of a vm/field command, one at a time, not yet saved."""
    T, frames, unit = read_frames(a)
    unit = unit or ("mV" if a.field == "Vm" else "")
    vmin, vmax = colour_range(a.field, frames, a.vmin, a.vmax)
    cmap = a.cmap or ("RdBu_r" if "strain" in a.field else "viridis")
    pw, ph = panel_size(T)
    kw = {"cmap": cmap, "vmin": vmin, "vmax": vmax}
    label = unit_label(a.field, unit)
    note = f"deformed, displacement ×{a.magnify:g}" if a.deformed else ""
    if a.split:
        stem, ext = os.path.splitext(a.output)
        for t, v, mesh in frames:
            fig, ax = plt.subplots(figsize=(max(pw + 1.9, 3.2), ph + (1.2 if note else 0.9)),
                                   layout="constrained")
            m = draw(ax, T, mesh, v, **kw)
            limits([ax], frames)          # every file the same extent
            ax.set_ylabel("y (mm)")
            if note:
                ax.set_title(f"t = {t:g} ms\n{note}", fontsize=9)
            else:
                ax.set_title(f"t = {t:g} ms")
            colour_bar(fig, m, ax, label)
            yield fig, f"{stem}_t{t:g}ms{ext or '.png'}"
        return
    ncol = min(len(frames), a.columns)
    nrow = math.ceil(len(frames) / ncol)
    fig, axes = plt.subplots(nrow, ncol, figsize=(ncol * (pw + 0.45) + 1.3, nrow * (ph + 0.75) + (0.3 if note else 0)),
                             layout="constrained", squeeze=False, sharex=True, sharey=True)
    for k, ax in enumerate(axes.flat):
        if k >= len(frames):
            ax.set_visible(False)
            continue
        t, v, mesh = frames[k]
        m = draw(ax, T, mesh, v, **kw)
        ax.set_title(f"t = {t:g} ms")
        if k % ncol == 0:
            ax.set_ylabel("y (mm)")
    limits(axes.flat, frames)
    colour_bar(fig, m, axes, label)
    title = "\n".join(s for s in (a.title, note) if s)
    if title:
        fig.suptitle(title)
    yield fig, a.output


def cmd_field(a):
    """png vm / png field: writes the PNG(s), prints their paths."""
    for fig, path in figures(a):
        print(save(fig, path))
    return 0


def nice_step(span, target=12):
    """A round isochrone step (1, 2, 2.5, 5 or 10 x 10^k ms) nearest span / target (ms)."""
    if not span > 0:
        return 1.0
    raw = span / target
    p = 10 ** math.floor(math.log10(raw))
    return min((m * p for m in (1, 2, 2.5, 5, 10)), key=lambda s: abs(s - raw))


def cmd_activation(a):
    """png activation: the activation map with isochrones, prints its path."""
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
    print(save(fig, a.output))
    return 0


def snapshot_parser(sub, name, help, vm):
    """The vm and field subcommands: vm is field Vm with -90..40 mV."""
    v = sub.add_parser(name, help=help)
    v.add_argument("file")
    v.add_argument("-o", "--output", required=True, help="PNG file (with --split: the stem of one file per time)")
    g = v.add_mutually_exclusive_group(required=True)
    g.add_argument("--times", help="times in ms, e.g. 10,50,100")
    g.add_argument("--every", type=float, help="every snapshot at a multiple of this many ms")
    v.add_argument("--split", action="store_true", help="one file per time instead of one panel per time")
    if vm:
        v.add_argument("--field", default="Vm", help="snapshot field (default Vm)")
        v.add_argument("--vmin", type=float, default=-90.0, help="colour range low end (default -90 mV)")
        v.add_argument("--vmax", type=float, default=40.0, help="colour range high end (default 40 mV)")
        v.add_argument("--cmap", default="viridis")
    else:
        v.add_argument("--field", required=True, help="snapshot field, e.g. fibre_strain, strain, I_sac, SL")
        v.add_argument("--vmin", type=float, help="colour range low end (default: see below)")
        v.add_argument("--vmax", type=float, help="colour range high end (default: +-max|v| for a strain, "
                       "else the maximum over the chosen times)")
        v.add_argument("--cmap", help="colormap (default RdBu_r for a strain, else viridis)")
    v.add_argument("--deformed", action="store_true",
                   help="draw each cell at its snapshot position /fields/x, /fields/y")
    v.add_argument("--magnify", type=float, default=1.0,
                   help="with --deformed: displacements from the layout times this (default 1)")
    v.add_argument("--columns", type=int, default=6, help="panels per row (default 6)")
    v.add_argument("--max-panels", type=int, default=24)
    v.add_argument("--title")


def parse(argv):
    """The png command's options from argv."""
    ap = Parser(description=__doc__.split("\n\n")[0], formatter_class=Parser.raw, epilog=__doc__)
    sub = ap.add_subparsers(dest="cmd", required=True, parser_class=Parser)
    snapshot_parser(sub, "vm", "V snapshots at given times", vm=True)
    snapshot_parser(sub, "field", "any snapshot field (strain, I_sac, SL, ...) at given times", vm=False)
    c = sub.add_parser("activation", help="activation-time map with isochrones")
    c.add_argument("file")
    c.add_argument("-o", "--output", required=True)
    c.add_argument("--iso-step", type=float, help="ms between isochrones (default: about 12 lines)")
    c.add_argument("--cmap", default="plasma")
    c.add_argument("--title")
    a = ap.parse_args(argv)
    if a.cmd != "activation" and a.magnify != 1.0 and not a.deformed:
        raise UserError("--magnify needs --deformed")
    if a.cmd != "activation" and not (math.isfinite(a.magnify) and a.magnify > 0):
        raise UserError(f"--magnify {a.magnify:g} must be a positive number")
    return a


def main(argv):
    """The command python3 -m cardem.png: exit status."""
    a = parse(argv)
    return cmd_activation(a) if a.cmd == "activation" else cmd_field(a)


if __name__ == "__main__":
    cli(main, "cardem.png")
