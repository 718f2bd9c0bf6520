"""cardem.figures — the figures of a cardem run, each a PNG from its HDF5 file.

    python3 -m cardem.figures traces OUT.h5 -o tr.png [--probes 1,3,5] [--fields Vm,SL,Cai] [--cells 0,240]
    python3 -m cardem.figures psd OUT.h5 -o psd.png [--probe 1,5 | --cell 1234] [--from-ms 1000 --to-ms 3000]
    python3 -m cardem.figures strain-range OUT.h5 -o sr.png [--field fibre_strain] [--json]
    python3 -m cardem.figures all OUT.h5 --outdir DIR

traces: probe series (or snapshot columns) against time; psd: the spectra
of cardem-psd (cardem.psd) with the dominant peak marked; strain-range:
min, max and 5th/95th percentiles of a snapshot field over the tissue
(cardem.strain); all: every figure the file allows (traces, psd, V
snapshots, strain maps and ranges, activation map, tip trajectories), what
it lacks skipped with a note. docs/analysis.md, "Figures and ParaView".
"""
import contextlib
import io
import json
import math
import os
import re
import time

import numpy as np

from . import png as tissue_png
from . import psd as _psd
from . import strain
from .cli import Parser, UserError, cli, json_clean
from ._h5 import attr as _attr
from .plot import plt, save, unit_label
from .io import open_h5, probe_datasets, probe_field, read_tissue, snapshot_field, snapshot_fields, snapshot_times

STRAIN_FIELDS = strain.STRAIN_FIELDS


def csv_list(text, what):
    """The non-empty items of a comma-separated option value."""
    v = [s.strip() for s in (text or "").split(",") if s.strip()]
    if text is not None and not v:
        raise UserError(f"{what} is empty")
    return v


def natural(s):
    """Sort key that orders embedded numbers by value (probe 2 before probe 10)."""
    return [int(p) if p.isdigit() else p for p in re.split(r"(\d+)", s)]


def window(t, a):
    """Mask of the samples within --from-ms..--to-ms (both ends included)."""
    return strain.window(t, a.from_ms, a.to_ms)


def span(a):
    """' A–B ms' of --from-ms/--to-ms for messages."""
    return strain.span(a.from_ms, a.to_ms)


# ---- traces -----------------------------------------------------------------

def probe_series(f, path, a):
    """[(label, legend, {field: (t, v, unit)})] of the chosen probes."""
    if "probes" not in f or not len(f["probes"]):
        raise UserError(f"{path}: no /probes; add probes to the pipeline (or use --cells for snapshot columns)")
    have = sorted(f["probes"], key=natural)
    labels = csv_list(a.probes, "--probes") if a.probes else have
    missing = [p for p in labels if p not in f["probes"]]
    if missing:
        raise UserError(f"{path}: no probe '{missing[0]}' (probes: {', '.join(have)})")
    fields = csv_list(a.fields, "--fields") if a.fields else None
    want = fields or ["Vm", "SL"]
    found = {p: {n: probe_field(f["probes"][p], n) for n in want} for p in labels}
    for n in want:
        if fields and not any(found[p][n] for p in labels):
            rec = sorted({d for p in labels for d in probe_datasets(f["probes"][p])}, key=natural)
            raise UserError(f"{path}: probe{'s' if len(labels) > 1 else ''} {', '.join(labels)} "
                            f"record{'' if len(labels) > 1 else 's'} no '{n}' (recorded: {', '.join(rec)})")
    want = [n for n in want if any(found[p][n] for p in labels)]
    if not want:
        rec = sorted({d for p in labels for d in probe_datasets(f["probes"][p])}, key=natural)
        raise UserError(f"{path}: the probes record neither Vm nor SL; choose --fields from: {', '.join(rec)}")
    out = []
    for p in labels:
        g = f["probes"][p]
        if "time_ms" not in g:
            raise UserError(f"{path}: probe '{p}' has no time_ms")
        t = np.asarray(g["time_ms"][:], float)
        m = window(t, a)
        series = {}
        for n in want:
            if found[p][n]:
                d = g[found[p][n]]
                series[n] = (t[m], np.asarray(d[:], float)[m], str(_attr(d, "unit", "") or ""))
        cell = _attr(g, "cell")
        where = f"cell {int(cell)}" if cell is not None else ""
        if "x_um" in g.attrs and "y_um" in g.attrs:
            where += f" at {_attr(g, 'x_um') / 1000:.2f}, {_attr(g, 'y_um') / 1000:.2f} mm"
        out.append((p, f"{p} ({where})" if where else p, series))
    return out, want


def cell_series(f, path, a):
    """The same for snapshot columns (--cells), read one snapshot row at a time."""
    T = read_tissue(f, path)
    times = snapshot_times(f, path, (csv_list(a.fields, "--fields") or ["Vm"])[0])
    try:
        cells = [int(c) for c in csv_list(a.cells, "--cells")]
    except ValueError:
        raise UserError(f"--cells '{a.cells}': give cell indices separated by commas, e.g. 0,240")
    bad = [c for c in cells if not 0 <= c < T["n"]]
    if bad:
        raise UserError(f"{path}: cell {bad[0]} is outside the tissue (0..{T['n'] - 1})")
    want = csv_list(a.fields, "--fields") if a.fields else [n for n in ("Vm", "SL") if f"fields/{n}" in f]
    if not want:
        snapshot_field(f, path, "Vm", T["n"], times.size)      # the one-line "no /fields/Vm" error
    m = window(times, a)
    rows = np.nonzero(m)[0]
    vals = {}
    for n in want:
        d, unit = snapshot_field(f, path, n, T["n"], times.size)
        vals[n] = (np.array([np.asarray(d[i], float)[cells] for i in rows]).reshape(rows.size, len(cells)), unit)
    out = []
    for k, c in enumerate(cells):
        legend = f"cell {c} at {T['x'][c] / 1000:.2f}, {T['y'][c] / 1000:.2f} mm"
        out.append((f"cell {c}", legend, {n: (times[m], v[:, k], u) for n, (v, u) in vals.items()}))
    return out, want


def traces_figure(a):
    """The figure of the traces command, not yet saved."""
    with open_h5(a.file) as f:
        series, fields = (cell_series if a.cells else probe_series)(f, a.file, a)
    spans = [s[n][0] for _, _, s in series for n in s if s[n][0].size]
    if not spans:
        raise UserError(f"{a.file}: no sample in the window{span(a)}")
    t0, t1 = min(t.min() for t in spans), max(t.max() for t in spans)
    fig, axes = plt.subplots(len(fields), 1, figsize=(7.5, 1.2 + 2.1 * len(fields)), sharex=True, squeeze=False,
                             layout="constrained")
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for ax, n in zip(axes[:, 0], fields):
        unit = ""
        for k, (label, legend, s) in enumerate(series):
            if n in s:
                t, v, unit = s[n]
                ax.plot(t, v, lw=1.0, color=colours[k % len(colours)], label=legend)
        ax.set_ylabel(unit_label(n, unit or ("mV" if n == "Vm" else "")))
        ax.grid(alpha=0.3)
        ax.yaxis.get_major_formatter().set_powerlimits((-3, 4))
    axes[0, 0].legend(fontsize=7, loc="best", title="probe" if not a.cells else None, title_fontsize=7)
    axes[-1, 0].set_xlabel("t (ms)")
    axes[-1, 0].set_xlim(t0, t1)
    what = "snapshot cells" if a.cells else "probes " + ", ".join(lb for lb, _, _ in series)
    fig.suptitle(a.title or f"{os.path.basename(a.file)}: {', '.join(fields)} at {what}\n"
                            f"t = {t0:g}–{t1:g} ms", fontsize=10)
    return fig


def cmd_traces(a):
    """figures traces: writes the PNG, prints its path."""
    print(save(traces_figure(a), a.output))
    return 0


# ---- psd --------------------------------------------------------------------

def psd_figure(a):
    """(figure, cardem-psd's JSON document, {series: (DF_Hz, peak_psd)}) of the psd command."""
    r = _psd.spectra(a.file, a.field, [lb for p in a.probe or [] for lb in csv_list(p, "--probe")],
                     [n for c in a.cell or [] for n in csv_list(c, "--cell")], a.from_ms, a.to_ms, a.pad,
                     a.fmin_hz, a.fmax_hz, a.psd_bin)
    doc, spectra, peaks = r["doc"], r["spectra"], r["peaks"]
    series = doc["series"]
    if not series:
        raise UserError(f"{a.file}: cardem-psd found no series of {a.field}")
    dfs = [peaks[s["name"]][0] for s in series if math.isfinite(peaks.get(s["name"], (math.nan,))[0])]
    fmax = min(s["fmax_Hz"] for s in series)
    xmax = a.xmax_hz or min(fmax, max(20.0, 3.0 * max(dfs, default=0.0)))
    fig, ax = plt.subplots(figsize=(7.5, 4.6), layout="constrained")
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    tops, lows = [], []
    for k, s in enumerate(series):
        fr, ps = spectra[s["name"]]
        show = (fr <= xmax) & (ps > 0)
        c = colours[k % len(colours)]
        df, pk = peaks[s["name"]]
        if math.isfinite(df):
            lab = f"{s['name']}: DF {df:.6g} Hz"
            nc = s.get("crossings", 0)
            lab += (f" (1/CL {s['CL_Hz']:.6g} Hz, {s['cycles']} cycles)" if s.get("CL_Hz") else
                    f" (1/CL none: {nc} crossing{'' if nc == 1 else 's'} of {doc['threshold']:g} {s.get('unit', '')})")
        else:
            lab = f"{s['name']}: no peak ({s.get('no_peak') or 'none in the band'})"
        ax.semilogy(fr[show], ps[show], lw=1.0, color=c, label=lab)
        if math.isfinite(df):
            ax.axvline(df, color=c, ls=":", lw=0.8)
            ax.plot([df], [pk], marker="v", ms=7, color=c, mec="k", mew=0.6, ls="none")
            tops.append(pk)
            lows.append(pk)
        elif show.any():
            tops.append(ps[show].max())
            lows.append(ps[show].max())
    if tops:
        top = 4.0 * max(tops)
        ax.set_ylim(max(min(lows) * 1e-4, top * 1e-16), top)
    ax.axvspan(0, doc["fmin_Hz"], color="0.9", lw=0, zorder=0, label=f"not searched (< {doc['fmin_Hz']:g} Hz)")
    ax.set_xlim(0, xmax)
    ax.set_xlabel("frequency (Hz)")
    unit = series[0].get("psd_unit", "").replace("^2", "²")
    ax.set_ylabel(f"PSD of {a.field} ({unit})" if unit else f"PSD of {a.field}")
    ax.grid(alpha=0.3, lw=0.5)
    ax.legend(fontsize=7, loc="best", title="▼ dominant peak", title_fontsize=7)
    t0, t1 = doc["window_ms"]
    ax.set_title(a.title or f"{os.path.basename(a.file)}: power spectrum of {a.field}, t = {t0:g}–{t1:g} ms\n"
                            f"mean removed, Hann window, zero-padded ×{doc['pad']:g}, peak above "
                            f"{doc['fmin_Hz']:g} Hz ({doc['interp']})", fontsize=9)
    return fig, doc, peaks


def cmd_psd(a):
    """figures psd: writes the PNG, prints its path."""
    print(save(psd_figure(a)[0], a.output))
    return 0


# ---- strain-range -----------------------------------------------------------

def range_figure(a, t, st, s):
    """The figure of strain-range from field_range()'s (t, stats, summary)."""
    fig, ax = plt.subplots(figsize=(7.5, 4.2), layout="constrained")
    ax.fill_between(t, st[:, 1], st[:, 2], color="C0", alpha=0.3, lw=0, label="5–95th percentile")
    ax.plot(t, st[:, 3], color="C3", lw=1.0, label="max")
    ax.plot(t, st[:, 0], color="C0", lw=1.0, label="min")
    ax.plot(t, st[:, 1], color="C0", lw=0.5)
    ax.plot(t, st[:, 2], color="C3", lw=0.5)
    if s["min"] < 0 < s["max"]:
        ax.axhline(0, color="0.5", lw=0.6)
    ax.set_xlabel("t (ms)")
    ax.set_ylabel(unit_label(a.field, s["unit"]))
    ax.yaxis.get_major_formatter().set_powerlimits((-3, 4))
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    if t.size == 1:
        ax.set_xlim(t[0] - 1, t[0] + 1)
    else:
        ax.set_xlim(t[0], t[-1])
    g = lambda v: f"{v:.3g}"  # noqa: E731
    ax.set_title(a.title or f"{os.path.basename(a.file)}: {a.field} over the tissue, t = {s['t0_ms']:g}–"
                 f"{s['t1_ms']:g} ms ({s['snapshots']} snapshots)\nrange {g(s['min'])} (t = {s['t_min_ms']:g} ms)"
                 f" to {g(s['max'])} (t = {s['t_max_ms']:g} ms); 5–95 %: {g(s['p5_low'])} to "
                 f"{g(s['p95_high'])}", fontsize=9)
    return fig


def cmd_strain_range(a):
    """figures strain-range: the PNG and/or the JSON summary."""
    if not a.output and not a.json:
        raise UserError("give -o FILE.png, --json, or both")
    t, st, s = strain.field_range(a.file, a.field, a.from_ms, a.to_ms)
    if a.output:
        print(save(range_figure(a, t, st, s), a.output))
    if a.json:
        print(json.dumps(json_clean(s), indent=1, allow_nan=False))
    return 0


# ---- all --------------------------------------------------------------------

def quiet(fn, argv):
    """fn(argv) with its stdout captured: (status, text)."""
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        rc = fn(argv) or 0
    return rc, buf.getvalue()


def spread_times(times, k):
    """Up to k snapshot times evenly spread over the run, as --times text."""
    idx = np.unique(np.round(np.linspace(0, times.size - 1, min(k, times.size))).astype(int))
    return ",".join(f"{times[i]:.12g}" for i in idx)


def centre_cell(T):
    """The cell nearest the centre of the tissue's extent."""
    cx, cy = 0.5 * (T["x"].min() + T["x"].max()), 0.5 * (T["y"].min() + T["y"].max())
    return int(np.argmin(np.hypot(T["x"] - cx, T["y"] - cy)))


def plan(a):
    """[(name, output file, function, argv)] of every figure for the file."""
    from . import tips
    base = os.path.basename(a.file)
    stem = os.path.join(a.outdir, os.path.splitext(base)[0])
    with open_h5(a.file) as f:
        T = read_tissue(f, a.file)
        snaps = snapshot_fields(f)
        times = np.asarray(f["fields/time_ms"][:], float) if "fields/time_ms" in f else np.zeros(0)
        probes = "probes" in f and len(f["probes"]) > 0
        activation = "analysis/activation/t_first_ms" in f
    me = lambda argv: main(argv)  # noqa: E731
    win = [x for opt, v in (("--from-ms", a.from_ms), ("--to-ms", a.to_ms)) if v is not None for x in (opt, f"{v:g}")]
    steps = []
    tr = [a.file, "-o", stem + "_traces.png"] + (["--probes", a.probes] if a.probes else [])
    steps.append(("traces", me, ["traces"] + tr if probes else None, "no /probes in the file"))
    psd = ["psd", a.file, "-o", stem + "_psd.png"] + win + (["--psd-bin", a.psd_bin] if a.psd_bin else [])
    if probes:
        psd += ["--probe", a.probes] if a.probes else []
    elif "Vm" in snaps:
        psd += ["--cell", str(centre_cell(T))]
    steps.append(("psd", me, psd if probes or "Vm" in snaps else None, "no probes and no /fields/Vm"))
    pick = a.times or (spread_times(times, a.panels) if times.size else None)
    steps.append(("V snapshots", tissue_png.main,
                  ["vm", a.file, "-o", stem + "_vm.png", "--times", pick, "--title", f"{base}: membrane potential"]
                  if "Vm" in snaps else None,
                  "no /fields/Vm (snapshot_fields: [Vm])"))
    strains = [s for s in STRAIN_FIELDS if s in snaps]
    for s in strains:
        steps.append((f"{s} maps", tissue_png.main,
                      ["field", a.file, "--field", s, "-o", f"{stem}_{s}.png", "--times", pick,
                       "--title", f"{base}: {s.replace('_', ' ')}"], None))
        steps.append((f"{s} range", me, ["strain-range", a.file, "--field", s, "-o", f"{stem}_{s}_range.png"] + win,
                      None))
    if not strains:
        steps.append(("strain maps and range", None, None, "no /fields/fibre_strain or /fields/strain"))
    steps.append(("activation map", tissue_png.main,
                  ["activation", a.file, "-o", stem + "_activation.png"] if activation else None,
                  "no /analysis/activation"))
    steps.append(("tip trajectories", tips.main,
                  [a.file, "--png", stem + "_tips.png"] if "Vm" in snaps and times.size >= 3 else None,
                  "needs /fields/Vm at three or more snapshots"))
    return stem, steps


def cmd_all(a):
    """figures all: every figure the file allows into --outdir."""
    if not os.path.isdir(a.outdir):
        raise UserError(f"--outdir {a.outdir}: no such directory")
    if a.panels < 1:
        raise UserError(f"--panels {a.panels} must be at least 1")
    stem, steps = plan(a)
    made = 0
    t_all = time.perf_counter()
    for name, fn, argv, why in steps:
        if argv is None:
            print(f"note: {name} skipped: {why}")
            continue
        t0 = time.perf_counter()
        try:
            rc, text = quiet(fn, argv)
        except UserError as e:
            print(f"note: {name} skipped: {e}")
            continue
        if rc:
            print(f"note: {name} failed (exit status {rc})")
            continue
        if name == "tip trajectories":
            with open(stem + "_tips.txt", "w") as fh:
                fh.write(text)
        for line in text.splitlines():
            if line.endswith(".png") and os.path.exists(line):
                print(f"{line}  ({name}, {time.perf_counter() - t0:.1f} s)")
                made += 1
        if name == "tip trajectories":
            print(f"{stem}_tips.png  ({name}, {time.perf_counter() - t0:.1f} s; report {stem}_tips.txt)")
            made += 1
    print(f"{made} figures in {time.perf_counter() - t_all:.1f} s")
    if not made:
        raise UserError(f"{a.file}: no figure could be made")
    return 0


# ---- command line -----------------------------------------------------------

def parse(argv):
    """The figures command's options from argv."""
    ap = Parser(description=__doc__.split("\n\n")[0], formatter_class=Parser.raw, epilog=__doc__)
    sub = ap.add_subparsers(dest="cmd", required=True, parser_class=Parser)

    def common(p, output=True):
        p.add_argument("file", help="cardem output (.h5)")
        if output:
            p.add_argument("-o", "--output", required=True, help="PNG file")
        p.add_argument("--from-ms", type=float, help="first time (ms)")
        p.add_argument("--to-ms", type=float, help="last time (ms)")
        p.add_argument("--title", help="replace the title")

    t = sub.add_parser("traces", help="AP, SL and any recorded field at the probes against time")
    common(t)
    t.add_argument("--probes", help="probe labels, e.g. 1,3,5 (default: every probe)")
    t.add_argument("--cells", help="instead of probes: snapshot columns /fields/FIELD of these cells")
    t.add_argument("--fields", help="fields, e.g. Vm,SL,Cai (default: Vm and SL where recorded)")
    p = sub.add_parser("psd", help="power spectrum by cardem-psd with the dominant peak marked")
    common(p)
    p.add_argument("--probe", action="append", help="probe label(s), e.g. 1,5 (repeatable)")
    p.add_argument("--cell", action="append", help="snapshot cell(s) (repeatable)")
    p.add_argument("--field", default="Vm", help="field (default Vm)")
    p.add_argument("--pad", type=float)
    p.add_argument("--fmin-hz", type=float)
    p.add_argument("--fmax-hz", type=float)
    p.add_argument("--xmax-hz", type=float, help="plot up to this frequency (default max(20, 3 DF) Hz)")
    p.add_argument("--psd-bin", help="the cardem-psd executable (default: beside build/bin/cardem)")
    s = sub.add_parser("strain-range", help="min, max, 5/95th percentile of a field over the tissue against time")
    s.add_argument("file", help="cardem output (.h5)")
    s.add_argument("-o", "--output", help="PNG file")
    s.add_argument("--field", default="fibre_strain", help="snapshot field (default fibre_strain)")
    s.add_argument("--json", action="store_true", help="print the overall range as JSON")
    s.add_argument("--from-ms", type=float, help="first snapshot time (ms)")
    s.add_argument("--to-ms", type=float, help="last snapshot time (ms)")
    s.add_argument("--title", help="replace the title")
    al = sub.add_parser("all", help="every figure the file allows, in --outdir")
    al.add_argument("file", help="cardem output (.h5)")
    al.add_argument("--outdir", required=True, help="directory for the PNGs (STEM_traces.png, ...)")
    al.add_argument("--probes", help="probes for traces and psd (default: every probe)")
    al.add_argument("--times", help="snapshot times of the maps (default: --panels spread over the run)")
    al.add_argument("--panels", type=int, default=6, help="maps: number of snapshot times (default 6)")
    al.add_argument("--from-ms", type=float, help="psd and strain range: first time (ms)")
    al.add_argument("--to-ms", type=float, help="psd and strain range: last time (ms)")
    al.add_argument("--psd-bin", help="the cardem-psd executable")
    return ap.parse_args(argv)


def main(argv):
    """The command python3 -m cardem.figures: exit status."""
    a = parse(argv)
    return {"traces": cmd_traces, "psd": cmd_psd, "strain-range": cmd_strain_range, "all": cmd_all}[a.cmd](a)


if __name__ == "__main__":
    cli(main, "cardem.figures")
