"""Strain fields of a run: the range of a snapshot field over the tissue
and time (cardem.figures's strain-range, the four-case table's strain cells).
Strains are dimensionless (unit "1")."""
import numpy as np

from .cli import UserError
from .io import open_h5, read_tissue, snapshot_field, snapshot_times

STRAIN_FIELDS = ("fibre_strain", "strain")


def window(t, from_ms=None, to_ms=None):
    """Mask of the times t (ms) within from_ms..to_ms (both ends included)."""
    lo = -np.inf if from_ms is None else from_ms
    hi = np.inf if to_ms is None else to_ms
    if hi < lo:
        raise UserError(f"--to-ms {hi:g} is before --from-ms {lo:g}")
    return (t >= lo) & (t <= hi)


def span(from_ms=None, to_ms=None):
    """' A–B ms' of a window for messages, '' when it is open."""
    if from_ms is None and to_ms is None:
        return ""
    return f" {'' if from_ms is None else f'{from_ms:g}'}–{'' if to_ms is None else f'{to_ms:g}'} ms"


def field_range(path, name="fibre_strain", from_ms=None, to_ms=None):
    """Per snapshot min, 5th and 95th percentile and max of the snapshot
    field /fields/NAME over the cells (NaN cells left out), snapshots within
    from_ms..to_ms (ms, both ends included; None: open). Returns (t_ms,
    stats (n, 4): min, p5, p95, max, summary dict: overall min and max (in
    the field's unit), where (cell) and when (t_min_ms, t_max_ms), the
    lowest 5th and highest 95th percentile). Read a snapshot at a time."""
    with open_h5(path) as f:
        T = read_tissue(f, path)
        times = snapshot_times(f, path, name)
        d, unit = snapshot_field(f, path, name, T["n"], times.size)
        rows = np.nonzero(window(times, from_ms, to_ms))[0]
        if rows.size == 0:
            raise UserError(f"{path}: no snapshot in{span(from_ms, to_ms)} (snapshots {times[0]:g}..{times[-1]:g} ms)"
                            if times.size else f"{path}: /fields/time_ms is empty")
        st = np.full((rows.size, 4), np.nan)
        arg = np.full((rows.size, 2), -1)
        for k, i in enumerate(rows):
            v = np.asarray(d[i], float)
            ok = np.isfinite(v)
            if ok.any():
                w = v[ok]
                st[k] = (w.min(), *np.percentile(w, (5.0, 95.0)), w.max())
                idx = np.nonzero(ok)[0]
                arg[k] = idx[np.argmin(w)], idx[np.argmax(w)]
    t = times[rows]
    good = np.isfinite(st[:, 0])
    if not good.any():
        raise UserError(f"{path}: /fields/{name} has no finite value{span(from_ms, to_ms) and ' in' + span(from_ms, to_ms)}")
    kmin = int(np.nanargmin(st[:, 0]))
    kmax = int(np.nanargmax(st[:, 3]))
    summary = {"file": path, "field": name, "unit": unit, "snapshots": int(rows.size),
               "t0_ms": float(t[0]), "t1_ms": float(t[-1]),
               "min": float(st[kmin, 0]), "t_min_ms": float(t[kmin]), "cell_min": int(arg[kmin, 0]),
               "max": float(st[kmax, 3]), "t_max_ms": float(t[kmax]), "cell_max": int(arg[kmax, 1]),
               "p5_low": float(np.nanmin(st[:, 1])), "p95_high": float(np.nanmax(st[:, 2])),
               "snapshots_without_values": int((~good).sum())}
    return t, st, summary
