"""cardem.cv — conduction velocity of a plane wave from a cardem output file.

    python3 -m cardem.cv OUT.h5 [--direction along|across] [--at P1,P2] [--json]

From /analysis/activation/t_first_ms and /tissue, over the interior cells
(away from the borders and from the cells a stimulus fired): "paper", the
wave timed between two lines of cells, and "fit", least squares
t = a x + b y + c (speed, direction, axis CV, RMS). Positions in um, times
in ms, speeds in m/s. The method, the interior and the tests:
docs/analysis.md, "Conduction velocity".
"""
import json
import math

import numpy as np

from .cli import Parser, UserError, cli, fmt, json_clean
from .io import read_tissue_activation


def interior_mask(T, t_first, stimulated, margin, stim_margin):
    """Cells used by both measures (see the module doc)."""
    nx, ny = T["nx"], T["ny"]
    mx = max(1, int(round(margin * nx))) if nx > 2 else 0
    my = max(1, int(round(margin * ny))) if ny > 2 else 0
    ix, iy = T["ix"], T["iy"]
    ok = (ix >= mx) & (ix < nx - mx) & (iy >= my) & (iy < ny - my) & np.isfinite(t_first)
    n_stim = 0
    if stimulated is not None and stimulated.any():
        from scipy.ndimage import binary_dilation
        sm_y = my if stim_margin is None else stim_margin
        sm_x = mx if stim_margin is None else stim_margin
        g = np.zeros((ny, nx), bool)
        g[iy[stimulated], ix[stimulated]] = True
        n_stim = int(stimulated.sum())
        if sm_x or sm_y:
            g = binary_dilation(g, structure=np.ones((2 * sm_y + 1, 2 * sm_x + 1), bool))
        ok &= ~g[iy, ix]
    return ok, {"border_margin_cols": mx, "border_margin_rows": my, "stimulated_cells": n_stim}


def paper_cv(T, t_first, ok, direction, at_um):
    """Mean activation time of two lines of cells -> distance / time."""
    if direction == "along":
        line, pos, n_lines, size = T["iy"], T["y"], T["ny"], T["L"]
    else:
        line, pos, n_lines, size = T["ix"], T["x"], T["nx"], T["W"]
    centres = np.array([pos[line == k].mean() for k in range(n_lines)])
    if at_um is None:   # 25 % and 75 % of the extent of the lines with interior cells
        used = np.unique(line[ok])
        lo, hi = centres[used].min(), centres[used].max()
        at_um = [lo + 0.25 * (hi - lo), lo + 0.75 * (hi - lo)]
    res = {"positions_um": [], "lines": [], "mean_t_ms": [], "std_t_ms": [], "cells": []}
    for p in at_um:
        k = int(np.argmin(np.abs(centres - p)))
        if abs(centres[k] - p) > size:
            raise UserError(f"position {p / 1000:g} mm is outside the tissue "
                            f"({centres.min() / 1000:g}..{centres.max() / 1000:g} mm)")
        use = (line == k) & ok
        if not use.any():
            raise UserError(f"{'row' if direction == 'along' else 'column'} {k} at {p / 1000:g} mm has no "
                            f"activated interior cell; choose other positions with --at")
        res["positions_um"].append(float(pos[use].mean()))
        res["lines"].append(k)
        res["mean_t_ms"].append(float(t_first[use].mean()))
        res["std_t_ms"].append(float(t_first[use].std()))
        res["cells"].append(int(use.sum()))
    if res["lines"][0] == res["lines"][1]:
        raise UserError("the two positions fall on the same line of cells; move them apart with --at")
    d = abs(res["positions_um"][1] - res["positions_um"][0])
    dt = abs(res["mean_t_ms"][1] - res["mean_t_ms"][0])
    res["distance_um"] = d
    res["time_ms"] = dt
    res["cv_m_s"] = d / dt / 1000.0 if dt > 0 else float("inf")
    # Which way the wave went between the two lines (+ = towards higher position).
    up = (res["mean_t_ms"][1] - res["mean_t_ms"][0]) * (res["positions_um"][1] - res["positions_um"][0])
    res["towards"] = ("+y" if up > 0 else "-y") if direction == "along" else ("+x" if up > 0 else "-x")
    return res


def fit_cv(T, t_first, ok, direction):
    """Least squares t = a x + b y + c; v = (a, b) / (a^2 + b^2)."""
    x, y, t = T["x"][ok], T["y"][ok], t_first[ok]
    if t.size < 3:
        raise UserError(f"only {t.size} interior activated cells; reduce --margin")
    x0, y0 = x.mean(), y.mean()   # centred for conditioning; c refers to the origin
    A = np.column_stack([x - x0, y - y0, np.ones_like(x)])
    coef, _, rank, _ = np.linalg.lstsq(A, t, rcond=None)
    a, b, c0 = (float(v) for v in coef)
    g2 = a * a + b * b
    res = t - A @ coef
    out = {"cells": int(t.size), "a_ms_per_um": a, "b_ms_per_um": b, "c_ms": c0 - a * x0 - b * y0,
           "rms_ms": float(np.sqrt(np.mean(res ** 2))), "rank": int(rank)}
    if rank < 3 or g2 == 0 or not np.isfinite(g2):
        out.update(vx_m_s=float("nan"), vy_m_s=float("nan"), speed_m_s=float("nan"), angle_deg=float("nan"),
                   axis_cv_m_s=float("nan"))
        out["note"] = "activation times do not vary over the interior cells (or they lie on one line)"
        return out
    out["vx_m_s"] = a / g2 / 1000.0
    out["vy_m_s"] = b / g2 / 1000.0
    out["speed_m_s"] = 1.0 / math.sqrt(g2) / 1000.0
    out["angle_deg"] = math.degrees(math.atan2(b, a))   # 0 = +x, 90 = +y, -90 = -y (downwards)
    # Speed along the chosen axis, 1/|dt/dy| (along) or 1/|dt/dx| (across): in
    # an anisotropic tissue a slightly tilted front's normal speed is well
    # below the fibre CV, and the axis speed is what the paper times.
    slow = abs(b if direction == "along" else a)
    out["axis_cv_m_s"] = 1.0 / slow / 1000.0 if slow > 0 else float("inf")
    return out


def parse_at(text):
    """--at 'P1,P2' (mm) as two positions in um."""
    try:
        v = [float(s) * 1000.0 for s in text.split(",")]
    except ValueError:
        raise UserError(f"--at '{text}': give two positions in mm, e.g. --at 10,30")
    if len(v) != 2:
        raise UserError(f"--at '{text}': give exactly two positions in mm")
    return v


def measure(path, direction="along", at_um=None, margin=0.1, stim_margin=None, stim_exclusion=True,
            group="activation"):
    """Both CV measures of the plane wave of the output file at path (see
    the module doc): direction "along" (the fibres, y) or "across" (x);
    at_um: the paper method's two positions (um; default 25 % and 75 % of
    the interior's extent); margin: border margin as a fraction of the cells
    in each index direction; stim_margin: cells left out around stimulated
    ones (default: the border margin); group: the activation record
    /analysis/GROUP (e.g. "activation@all"). Returns a dict: "paper" (cv_m_s,
    positions_um, mean_t_ms, ...), "fit" (speed_m_s, axis_cv_m_s, vx_m_s,
    vy_m_s, angle_deg, rms_ms, ...), and what was used (interior_cells,
    border margins, stimulated_cells, threshold_mV). Speeds in m/s."""
    if not 0 <= margin < 0.5:
        raise UserError(f"--margin {margin} must be in [0, 0.5)")
    T, A = read_tissue_activation(path, group)
    t_first = A["t_first_ms"]
    stim = A["stimulated"] if stim_exclusion else None
    ok, excl = interior_mask(T, t_first, stim, margin, stim_margin)
    if not ok.any():
        raise UserError(f"{path}: no interior activated cell; reduce --margin or --stim-margin")
    paper = paper_cv(T, t_first, ok, direction, at_um)
    fit = fit_cv(T, t_first, ok, direction)
    return {"file": path, "direction": direction, "layout": T["layout"], "cells_x": T["nx"],
            "cells_y": T["ny"], "threshold_mV": A["threshold_mV"], "interior_cells": int(ok.sum()),
            "stim_exclusion": "off" if not stim_exclusion else ("none in file" if stim is None else "on"),
            **excl, "paper": paper, "fit": fit}


def main(argv):
    """The command python3 -m cardem.cv: exit status."""
    ap = Parser(description=__doc__.split("\n\n")[0],
                                 formatter_class=Parser.raw, epilog=__doc__)
    ap.add_argument("file", help="cardem output (.h5) with /analysis/activation")
    ap.add_argument("--direction", choices=["along", "across"], default="along",
                    help="along: the wave runs along the fibres (y, S1 at the top); across: along x "
                         "(stimulated at the left edge). Default along")
    ap.add_argument("--at", help="paper method: two positions in mm along the direction (default: 25%%,75%% "
                                 "of the extent)")
    ap.add_argument("--margin", type=float, default=0.1,
                    help="border margin, fraction of the cells in each index direction (default 0.1)")
    ap.add_argument("--stim-margin", type=int, default=None,
                    help="cells excluded around stimulated cells (default: the border margin)")
    ap.add_argument("--no-stim-exclusion", action="store_true",
                    help="do not exclude stimulated cells (read from /meta/pipeline_text)")
    ap.add_argument("--json", action="store_true", help="print JSON instead of text")
    a = ap.parse_args(argv)
    out = measure(a.file, a.direction, parse_at(a.at) if a.at else None, a.margin, a.stim_margin,
                  not a.no_stim_exclusion)
    paper, fit = out["paper"], out["fit"]
    if a.json:
        print(json.dumps(json_clean(out), indent=1, allow_nan=False))
        return 0
    ln = "row" if a.direction == "along" else "column"
    print(f"{a.file}: {out['layout']} tissue {out['cells_x']} x {out['cells_y']} cells, threshold "
          f"{fmt(out['threshold_mV'])} mV, {out['interior_cells']} interior cells (border margin "
          f"{out['border_margin_cols']} columns, {out['border_margin_rows']} rows; stimulated cells excluded: "
          f"{out['stim_exclusion']})")
    p = paper
    print(f"paper: {ln}s {p['lines'][0]} and {p['lines'][1]} at {p['positions_um'][0] / 1000:.4g} and "
          f"{p['positions_um'][1] / 1000:.4g} mm: mean t {p['mean_t_ms'][0]:.4g} and {p['mean_t_ms'][1]:.4g} ms "
          f"(sd {p['std_t_ms'][0]:.3g}, {p['std_t_ms'][1]:.3g}); {p['distance_um'] / 1000:.4g} mm in "
          f"{p['time_ms']:.4g} ms -> CV {p['cv_m_s']:.4g} m/s towards {p['towards']}")
    q = fit
    print(f"fit:   t = {q['a_ms_per_um'] * 1000:.5g} ms/mm x + {q['b_ms_per_um'] * 1000:.5g} ms/mm y + "
          f"{q['c_ms']:.5g} ms over {q['cells']} cells, RMS {q['rms_ms']:.3g} ms")
    if "note" in q:
        print(f"fit:   {q['note']}")
    else:
        print(f"fit:   speed {q['speed_m_s']:.4g} m/s, v = ({q['vx_m_s']:.4g}, {q['vy_m_s']:.4g}) m/s, "
              f"direction {q['angle_deg']:.1f} deg (0 = +x, -90 = down the fibres); "
              f"along {'y' if a.direction == 'along' else 'x'} {q['axis_cv_m_s']:.4g} m/s")
    return 0


if __name__ == "__main__":
    cli(main, "cardem.cv")
