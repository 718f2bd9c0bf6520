"""Reading a cardem output file (HDF5): the tissue, the activation record,
snapshots, probe traces and the run's metadata.

    from cardem import io
    with io.open_run("out/run.h5") as run:
        T = run.tissue()                 # centres x, y (um), index grid
        t, v, unit = run.probe("1", "Vm")  # a probe's trace (ms, mV)
        s1 = run.stimuli()["s1"]         # cells (indices), pulse_start_ms

Files of format 2.0 and later (/meta attribute format_version) carry the
cells of every population, stimulus and module stage as half-open index
ranges (/meta/populations, /meta/stimuli, /meta/modules) and every pulse as
run; older files are read through the run's pipeline (cardem._legacy_meta).
Errors of the user's input are cardem.UserError, one line naming the file.
Units: positions in um, times in ms, Vm in mV.
"""
import numpy as np

from .cli import UserError
from ._h5 import attr as _attr
from ._h5 import open_h5

__all__ = ["open_run", "Run", "open_h5", "read_tissue", "read_activation", "read_tissue_activation",
           "snapshot_fields", "snapshot_times", "snapshot_field", "end_time_ms", "centres", "format_version",
           "cells_of_ranges", "populations", "stimuli", "modules", "stimulated_before_activation",
           "probe_labels", "probe_datasets", "probe_field", "probe_trace"]


def _need(f, path, name, hint=""):
    if name not in f:
        raise UserError(f"{path}: no /{name}{'; ' + hint if hint else ''}")
    return f[name]


def read_tissue(f, path):
    """Cell centres (um), cell size, and each cell's (ix, iy) index.

    ix/iy come from /tissue/fibre and /tissue/row when present (fibres
    layout), else from the index (cell = iy*cells_x + ix) with cells_x from
    the attributes or from the distinct x centres (grid layout)."""
    x = np.asarray(_need(f, path, "tissue/x_um")[:], float)
    y = np.asarray(_need(f, path, "tissue/y_um")[:], float)
    n = x.size
    if y.size != n or n == 0:
        raise UserError(f"{path}: /tissue/x_um and /tissue/y_um differ in length or are empty")
    g = f["tissue"]
    layout = _attr(g, "layout", "")
    L = float(_attr(g, "cell_length_um", 100.0))
    W = float(_attr(g, "cell_width_um", 16.0))
    if "tissue/fibre" in f and "tissue/row" in f:
        ix = np.asarray(f["tissue/fibre"][:], int)
        iy = np.asarray(f["tissue/row"][:], int)
        if ix.size != n or iy.size != n:
            raise UserError(f"{path}: /tissue/fibre or /tissue/row has not one entry per cell")
        nx, ny = int(ix.max()) + 1, int(iy.max()) + 1
    else:
        nx = _attr(g, "cells_x")
        if nx is None:
            nx = len(np.unique(np.round(x, 6)))
        nx = int(nx)
        if nx <= 0 or n % nx:
            raise UserError(f"{path}: {n} cells are not a whole number of rows of {nx}")
        ny = n // nx
        ix, iy = np.arange(n) % nx, np.arange(n) // nx
    if nx * ny != n:
        raise UserError(f"{path}: {n} cells but a {nx} x {ny} index grid")
    grid = np.full((ny, nx), -1, int)
    grid[iy, ix] = np.arange(n)
    if (grid < 0).any():
        raise UserError(f"{path}: the (fibre, row) indices do not cover the {nx} x {ny} grid once each")
    return {"x": x, "y": y, "ix": ix, "iy": iy, "nx": nx, "ny": ny, "n": n, "L": L, "W": W,
            "layout": layout or "?", "grid": grid}


def read_activation(f, path, group="activation"):
    """/analysis/GROUP (an activation module's record): t_first_ms,
    t_last_ms (ms, NaN where a cell never activated), count, and the
    module's threshold_mV and t_start_ms."""
    hint = "add the activation module to stages.analysis"
    out = {}
    for k in ("t_first_ms", "t_last_ms", "count"):
        out[k] = np.asarray(_need(f, path, f"analysis/{group}/{k}", hint)[:], float)
    g = f["analysis/" + group]
    out["threshold_mV"] = _attr(g, "threshold_mV", float("nan"))
    out["t_start_ms"] = _attr(g, "t_start_ms", 0.0)
    return out


def read_tissue_activation(path, group="activation"):
    """(tissue, activation) of an output file whose t_first_ms has one value
    per cell and at least one activated cell."""
    with open_h5(path) as f:
        T = read_tissue(f, path)
        A = read_activation(f, path, group)
        A["stimulated"] = stimulated_before_activation(f, A["t_first_ms"])
    t = A["t_first_ms"]
    if t.size != T["n"]:
        raise UserError(f"{path}: t_first_ms has {t.size} values for {T['n']} cells")
    if not np.isfinite(t).any():
        raise UserError(f"{path}: no cell was activated (t_first_ms is NaN everywhere)")
    return T, A


def snapshot_fields(f):
    """Names of the snapshot fields of /fields (without time_ms)."""
    return sorted(k for k in f["fields"] if k != "time_ms") if "fields" in f else []


def snapshot_times(f, path, name="Vm"):
    """/fields/time_ms (ms); NAME is the field the caller wants, for the hint."""
    if "fields/time_ms" not in f:
        raise UserError(f"{path}: no /fields/{name}; set output.snapshot_every_ms and "
                        f"snapshot_fields: [{name}]")
    return np.asarray(f["fields/time_ms"][:], float)


def snapshot_field(f, path, name, n_cells, n_times):
    """The dataset /fields/NAME [snapshot, cell] and its unit attribute
    ('' when it has none). Missing: one line naming the fields present."""
    if f"fields/{name}" not in f:
        have = snapshot_fields(f)
        if not have:
            raise UserError(f"{path}: no /fields/{name}; set output.snapshot_every_ms and "
                            f"snapshot_fields: [{name}]")
        raise UserError(f"{path}: no /fields/{name} (fields present: {', '.join(have)}); "
                        f"add {name} to output.snapshot_fields")
    d = f[f"fields/{name}"]
    if d.ndim != 2 or d.shape[1] != n_cells or d.shape[0] != n_times:
        raise UserError(f"{path}: /fields/{name} has shape {d.shape}, expected ({n_times}, {n_cells})")
    return d, str(_attr(d, "unit", "") or "")


def end_time_ms(f):
    """Simulated end time of a run: /meta duration_ms, else the last snapshot."""
    if "meta" in f and "duration_ms" in f["meta"].attrs:
        return float(_attr(f["meta"], "duration_ms"))
    if "fields/time_ms" in f and f["fields/time_ms"].size:
        return float(f["fields/time_ms"][-1])
    return None


def centres(f):
    """(x, y) cell centres (um) of /tissue."""
    return np.asarray(f["tissue/x_um"][:], float), np.asarray(f["tissue/y_um"][:], float)


# ---- metadata ----------------------------------------------------------------

def format_version(f):
    """/meta format_version as a tuple of ints, (1, 0) for files without it."""
    v = _attr(f["meta"], "format_version") if "meta" in f else None
    if v is None:
        return (1, 0)
    try:
        return tuple(int(p) for p in str(v).split("."))
    except ValueError:
        return (1, 0)


def cells_of_ranges(ranges):
    """Cell indices (int64 array, sorted) of half-open rows [first, end)."""
    r = np.asarray(ranges, np.int64).reshape(-1, 2)
    if not r.size:
        return np.zeros(0, np.int64)
    return np.concatenate([np.arange(a, b, dtype=np.int64) for a, b in r])


def _group_cells(g, path, where):
    if "cell_ranges" not in g:
        raise UserError(f"{path}: /{where} has no cell_ranges")
    cells = cells_of_ranges(g["cell_ranges"][()])
    n = _attr(g, "n_cells")
    if n is not None and int(n) != cells.size:
        raise UserError(f"{path}: /{where} says n_cells {n} but its cell_ranges hold {cells.size} cells")
    return cells


def populations(f, path=""):
    """{population name: cell indices} of the run."""
    if format_version(f) >= (2, 0):
        g = f["meta"].get("populations", {})
        return {k: _group_cells(g[k], path, f"meta/populations/{k}") for k in g}
    from . import _legacy_meta
    return _legacy_meta.populations(f, centres(f))


def stimuli(f, path=""):
    """{stimulus name: {"cells": indices, "pulse_start_ms": array,
    "pulse_duration_ms": array or None, "amplitude_nA": float or None}}: every
    pulse as run (format 2.0), else as the run's pipeline writes them."""
    if format_version(f) >= (2, 0):
        g = f["meta"].get("stimuli", {})
        out = {}
        for k in g:
            s = g[k]
            out[k] = {"cells": _group_cells(s, path, f"meta/stimuli/{k}"),
                      "pulse_start_ms": np.asarray(s["pulse_start_ms"][()], float).reshape(-1),
                      "pulse_duration_ms": np.asarray(s["pulse_duration_ms"][()], float).reshape(-1),
                      "amplitude_nA": _attr(s, "amplitude_nA")}
        return out
    from . import _legacy_meta
    return {k: dict(v, pulse_duration_ms=None, amplitude_nA=None)
            for k, v in _legacy_meta.stimuli(f, centres(f)).items()}


def modules(f, path=""):
    """{"stage:module": {"dt_ms", "population", "cells"}} of a format 2.0
    file (the cells a module stage ran on, its step in ms); {} before 2.0."""
    if format_version(f) < (2, 0) or "meta/modules" not in f:
        return {}
    g = f["meta/modules"]
    out = {}
    for k in g:
        m = g[k]
        out[k] = {"dt_ms": _attr(m, "dt_ms"), "population": _attr(m, "population"),
                  "cells": _group_cells(m, path, f"meta/modules/{k}") if "cell_ranges" in m else None}
    return out


def stimulated_before_activation(f, t_first):
    """Cells of a stimulus whose first pulse starts at or before the cell's
    activation t_first (ms; NaN counts as stimulated), so that the stimulus,
    not the wave, may have fired them. None when the file says nothing of
    its stimuli."""
    st = stimuli(f)
    if not st and format_version(f) < (2, 0):
        from .pipeline import pipeline_of_output
        if pipeline_of_output(f)[0] is None:
            return None
    n = t_first.size
    out = np.zeros(n, bool)
    for s in st.values():
        cells = np.zeros(n, bool)
        idx = s["cells"]
        if idx.size and idx.max() >= n:
            continue
        cells[idx] = True
        if not s["pulse_start_ms"].size:
            continue
        t0 = float(s["pulse_start_ms"].min())
        with np.errstate(invalid="ignore"):
            out |= cells & ~(t_first < t0)
    return out


# ---- probes ------------------------------------------------------------------

def probe_labels(f):
    """Labels of the probes (/probes/LABEL), in the file's order."""
    return list(f["probes"]) if "probes" in f else []


def probe_datasets(g, prefix=""):
    """Paths (relative to the probe's group g) of its recorded series."""
    out = []
    for k, v in g.items():
        if hasattr(v, "shape"):
            if not (prefix == "" and k == "time_ms"):
                out.append(prefix + k)
        else:
            out += probe_datasets(v, prefix + k + "/")
    return out


def probe_field(g, name):
    """The path of NAME in a probe group: the path itself, else the one
    series whose last part is NAME ("Cai" for "ionic/Cai"); None when none."""
    have = probe_datasets(g)
    if name in have:
        return name
    ends = [p for p in have if p.rsplit("/", 1)[-1] == name]
    if len(ends) > 1:
        raise UserError(f"'{name}' is ambiguous in probe '{g.name.rsplit('/', 1)[-1]}' "
                        f"({', '.join(ends)}); give the path")
    return ends[0] if ends else None


def probe_trace(f, path, label, name="Vm"):
    """(t_ms, values, unit) of field NAME recorded by probe LABEL."""
    if label not in (f["probes"] if "probes" in f else {}):
        raise UserError(f"{path}: no probe '{label}' (probes: {', '.join(probe_labels(f)) or 'none'})")
    g = f["probes"][label]
    p = probe_field(g, name)
    if p is None or "time_ms" not in g:
        raise UserError(f"{path}: probe '{label}' records no '{name}' "
                        f"(recorded: {', '.join(probe_datasets(g))})")
    d = g[p]
    return np.asarray(g["time_ms"][:], float), np.asarray(d[:], float), str(_attr(d, "unit", "") or "")


class Run:
    """An open output file; each method reads what it names. Use as a
    context manager, or call close()."""

    def __init__(self, path):
        self.path = str(path)
        self.h5 = open_h5(self.path)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def close(self):
        """Close the HDF5 file."""
        self.h5.close()

    def tissue(self):
        """read_tissue(): centres x, y (um), ix, iy, nx, ny, grid, L, W (um)."""
        return read_tissue(self.h5, self.path)

    def activation(self):
        """read_activation(): t_first_ms, t_last_ms (ms), count, threshold_mV."""
        return read_activation(self.h5, self.path)

    def probes(self):
        """Probe labels."""
        return probe_labels(self.h5)

    def probe(self, label, name="Vm"):
        """(t_ms, values, unit) of a probe's field."""
        return probe_trace(self.h5, self.path, label, name)

    def snapshot_times(self, name="Vm"):
        """Snapshot times (ms)."""
        return snapshot_times(self.h5, self.path, name)

    def snapshot(self, name, k):
        """Field NAME at snapshot k, one value per cell (float64), and its unit."""
        T = self.tissue()
        d, unit = snapshot_field(self.h5, self.path, name, T["n"], self.snapshot_times(name).size)
        return np.asarray(d[k], float), unit

    def meta(self):
        """The attributes of /meta as a dict of plain values."""
        g = self.h5["meta"] if "meta" in self.h5 else None
        return {k: _attr(g, k) for k in g.attrs} if g is not None else {}

    def populations(self):
        """{name: cell indices}."""
        return populations(self.h5, self.path)

    def stimuli(self):
        """{name: {"cells", "pulse_start_ms", "pulse_duration_ms", "amplitude_nA"}}."""
        return stimuli(self.h5, self.path)

    def modules(self):
        """{"stage:module": {"dt_ms", "population", "cells"}} (format 2.0)."""
        return modules(self.h5, self.path)


def open_run(path):
    """Run(path): an output file opened for reading."""
    return Run(path)
