#!/usr/bin/python3
"""Synthetic cardem outputs in the layout of a tissue run (fibres layout,
/analysis/activation, /fields/Vm and other snapshot fields, /meta) for the
script tests."""
import h5py
import numpy as np

L_UM, W_UM = 100.0, 16.0


def fibres(nx, ny, seed=3, offsets=True):
    """Cell centres of a fibres tissue: nx fibres of ny cells, a random
    vertical offset in [0, L) per fibre; cell index = iy*nx + ix."""
    rng = np.random.default_rng(seed)
    off = rng.uniform(0, L_UM, nx) if offsets else np.zeros(nx)
    iy, ix = np.divmod(np.arange(nx * ny), nx)
    x = (ix + 0.5) * W_UM
    y = (iy + 0.5) * L_UM + off[ix]
    return {"nx": nx, "ny": ny, "ix": ix, "iy": iy, "x": x, "y": y}


def write(path, T, t_first=None, t_last=None, count=None, vm=None, times=None, pipeline=None,
          overrides="", pipeline_path="/nonexistent/p.yaml", duration_ms=None, threshold=-20.0, t_start=0.0, layout="fibres", index_arrays=True,
          fields=None):
    """fields: more snapshot fields {name: (array [snapshot, cell], unit)}
    beside vm, as cardem writes them (e.g. x, y in um, fibre_strain in 1)."""
    with h5py.File(path, "w") as f:
        g = f.create_group("tissue")
        g.create_dataset("x_um", data=T["x"])
        g.create_dataset("y_um", data=T["y"])
        if index_arrays:
            g.create_dataset("fibre", data=T["ix"].astype(np.int32))
            g.create_dataset("row", data=T["iy"].astype(np.int32))
        g.attrs["layout"] = layout
        g.attrs["cells_x"], g.attrs["cells_y"] = T["nx"], T["ny"]
        g.attrs["cell_length_um"], g.attrs["cell_width_um"] = L_UM, W_UM
        m = f.create_group("meta")
        if duration_ms is not None:
            m.attrs["duration_ms"] = float(duration_ms)
        if pipeline is not None:
            m.create_dataset("pipeline_text", data=pipeline)
            m.create_dataset("overrides", data=overrides)
            m.attrs["pipeline_path"] = pipeline_path
        if t_first is not None:
            a = f.create_group("analysis/activation")
            n = t_first.size
            a.create_dataset("t_first_ms", data=np.asarray(t_first, float))
            a.create_dataset("t_last_ms", data=np.asarray(t_first if t_last is None else t_last, float))
            if count is None:
                count = np.where(np.isfinite(t_first), 1.0, 0.0)
            a.create_dataset("count", data=np.asarray(count, float) * np.ones(n))
            a.attrs["threshold_mV"] = threshold
            a.attrs["t_start_ms"] = t_start
        snap = dict(fields or {})
        if vm is not None:
            snap["Vm"] = (vm, "mV")
        if snap:
            fl = f.create_group("fields")
            fl.create_dataset("time_ms", data=np.asarray(times, float)).attrs["unit"] = "ms"
            for name, (v, unit) in snap.items():
                v = np.asarray(v, float)
                d = fl.create_dataset(name, data=v, chunks=(1, v.shape[1]), compression="gzip")
                d.attrs["unit"] = unit


def plane_wave(T, speed_m_s, direction_deg, t0=5.0):
    """Activation times of a plane wave of the given speed (m/s) and
    direction (0 = +x, -90 = down): t = t0 + (r - r0) . n / v."""
    v = speed_m_s * 1000.0   # um/ms
    n = np.array([np.cos(np.radians(direction_deg)), np.sin(np.radians(direction_deg))])
    s = T["x"] * n[0] + T["y"] * n[1]
    return t0 + (s - s.min()) / v


def s2_activation(T, s2_mask, t_s2, t_end, cls, v_um_ms=300.0):
    """Activation records (counted from S2 on) of each trial class:
    block (S2 cells stay quiet), block_local (S2 cells and one cell around
    them fire, nothing beyond), single_wave (one wave out of the S2 region
    over the whole tissue, long before the end), transient_reentry (part of
    the tissue fires again 200 ms later, then quiet), sustained_spiral
    (cells keep firing until the end), unresolved (one wave still travelling
    at the end)."""
    n = T["x"].size
    d = np.full(n, np.inf)
    for c in np.nonzero(s2_mask)[0]:
        d = np.minimum(d, np.hypot((T["x"] - T["x"][c]) / 6.0, T["y"] - T["y"][c]))
    tf = t_s2 + 1.0 + d / v_um_ms
    tl = tf.copy()
    cnt = np.ones(n)
    if cls == "block":
        tf[:] = np.nan
    elif cls == "block_local":
        from scipy.ndimage import binary_dilation
        g = np.zeros((T["iy"].max() + 1, T["ix"].max() + 1), bool)
        g[T["iy"][s2_mask], T["ix"][s2_mask]] = True
        near = binary_dilation(g, np.ones((3, 3), bool))[T["iy"], T["ix"]]   # one cell around
        tf[~near] = np.nan
    elif cls == "unresolved":
        tf = t_s2 + 1.0 + (t_end - t_s2 - 10.0) * d / d.max()
        tl = tf.copy()
    elif cls in ("transient_reentry", "sustained_spiral"):
        again = d > 0.5 * d.max()
        if cls == "transient_reentry":
            tl[again] = tf[again] + 200.0
            cnt[again] = 2
        else:
            # the rotating wave passes every 180 ms; the last pass sweeps
            # the tissue over the final 45 ms
            tl[again] = t_end - 5.0 - 40.0 * d[again] / d.max()
            cnt[again] = 1 + np.floor((tl[again] - tf[again]) / 180.0)
    if cls.startswith("block"):
        tl = tf.copy()
        cnt = np.where(np.isfinite(tf), 1.0, 0.0)
    return tf, tl, cnt


def ap_shape(phase, v_rest=-80.0, v_peak=20.0, up=0.1, down=0.5, creep=0.0):
    """A periodic action-potential-like waveform of a phase (rad, period
    2 pi, growing with time): a half-cosine rise over the first `up` of the
    cycle, a half-cosine fall until `down`, rest after; plus creep (mV) x
    (1 - cycle fraction), a slow fall over the whole cycle like the resting
    tissue of a real run still settling (creep = 0: flat rest, dV/dt = 0)."""
    s = np.mod(phase, 2 * np.pi) / (2 * np.pi)
    g = np.where(s < up, 0.5 * (1 - np.cos(np.pi * s / up)),
                 np.where(s < down, 0.5 * (1 + np.cos(np.pi * (s - up) / (down - up))), 0.0))
    return v_rest + (v_peak - v_rest) * g + creep * (1 - s)


def spirals(T, times, centres, period_ms, wavelength_um, core_um=100.0, v_core=-30.0, **shape):
    """Vm [snapshot, cell] of rigidly rotating Archimedean spirals:
    phase = 2 pi t / period - sum_i s_i theta_i - 2 pi min_i rho_i / wavelength,
    theta_i, rho_i the angle and distance from centre i, s_i = +1 turns the
    waves counterclockwise, -1 clockwise; waves leave the centres outwards.
    V = v_core + (ap_shape(phase) - v_core) prod_i (1 - exp(-(rho_i/core)^2)),
    so V -> v_core at each centre and, with the isovalue at v_core, the signs
    of V - I and dV/dt are those of the untapered waveform.
    centres: [(x0, y0, s)] in um, or [(f, s)] with f(t) -> (x0, y0) for a
    moving centre."""
    times = np.asarray(times, float)
    vm = np.empty((times.size, T["x"].size))
    for k, t in enumerate(times):
        ph = np.full(T["x"].size, 2 * np.pi * t / period_ms)
        rho_min = np.full(T["x"].size, np.inf)
        taper = np.ones(T["x"].size)
        for c in centres:
            (x0, y0), s = (c[0](t), c[1]) if callable(c[0]) else ((c[0], c[1]), c[2])
            dx, dy = T["x"] - x0, T["y"] - y0
            rho = np.hypot(dx, dy)
            ph -= s * np.arctan2(dy, dx)
            rho_min = np.minimum(rho_min, rho)
            taper *= 1 - np.exp(-(rho / core_um) ** 2) if core_um > 0 else 1.0
        ph -= 2 * np.pi * rho_min / wavelength_um
        vm[k] = v_core + (ap_shape(ph, **shape) - v_core) * taper
    return vm


def plane_wave_vm(T, times, direction_deg, speed_m_s, period_ms, **shape):
    """Vm [snapshot, cell] of a periodic plane wave train moving in the
    direction (0 = +x, -90 = down the fibres) at speed_m_s."""
    n = np.array([np.cos(np.radians(direction_deg)), np.sin(np.radians(direction_deg))])
    s = T["x"] * n[0] + T["y"] * n[1]
    t = np.asarray(times, float)[:, None]
    return ap_shape(2 * np.pi * (t - s[None, :] / (speed_m_s * 1000.0)) / period_ms, **shape)


def add_activation(path, group, t_first, t_last=None, count=None, threshold=-20.0, t_start=0.0):
    """One more activation record, e.g. /analysis/activation@all (an
    activation instance on a population), beside what write() made."""
    with h5py.File(path, "a") as f:
        a = f.create_group(f"analysis/{group}")
        t_first = np.asarray(t_first, float)
        a.create_dataset("t_first_ms", data=t_first)
        a.create_dataset("t_last_ms", data=t_first if t_last is None else np.asarray(t_last, float))
        a.create_dataset("count", data=np.where(np.isfinite(t_first), 1.0, 0.0) if count is None else count)
        a.attrs["threshold_mV"] = threshold
        a.attrs["t_start_ms"] = t_start


def add_probes(path, probes):
    """Probe series as cardem writes them: /probes/LABEL/{time_ms, FIELD...}
    with the attribute cell; probes = {label: (cell, times, {field: values})}."""
    with h5py.File(path, "a") as f:
        for label, (cell, t, series) in probes.items():
            g = f.create_group(f"probes/{label}")
            g.attrs["cell"] = float(cell)
            g.create_dataset("time_ms", data=np.asarray(t, float)).attrs["unit"] = "ms"
            for name, v in series.items():
                g.create_dataset(name, data=np.asarray(v, float)).attrs["unit"] = {"Vm": "mV", "SL": "um"}.get(name, "1")
