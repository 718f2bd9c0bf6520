"""cardem.join — one output file from a run made in restored segments.

    python3 -m cardem.join SEG0.h5 SEG1.h5 ... -o OUT.h5 [--no-fields] [--virtual] [--force]

Each segment (cardem run --restore of the previous one's checkpoint) repeats
the previous one's last sample: OUT.h5 holds /fields and /probes
concatenated with each joint sample once, /analysis of the last segment,
/meta of the first with the last one's duration and stimulus pulses (each
segment lists the pulses up to its own end) and /meta/joined_from, as one
uninterrupted run would write them;
segments out of order, with gaps, or of another run are refused. With
--virtual the snapshots (/fields) are not copied: OUT.h5 holds HDF5
virtual datasets that read them from the segments in place (found by
their paths relative to OUT.h5's directory), so a full-size run is not
stored twice; keep the segments beside it.
docs/analysis.md, "Runs made in segments".
"""
import argparse
import os

import h5py
import numpy as np

from .cli import UserError, cli
from ._h5 import open_h5

BLOCK = 64  # snapshots copied at a time (a full-size Vm snapshot is 1.9 MB as float32)


def open_segment(path):
    """A segment opened read-only; UserError unless it is a cardem output (/meta with dt_ms, n_cells)."""
    f = open_h5(path)
    if "meta" not in f or "dt_ms" not in f["meta"].attrs or "n_cells" not in f["meta"].attrs:
        raise UserError(f"{path}: not a cardem output (no /meta with dt_ms and n_cells)")
    return f


def series(f, group):
    """{name: dataset} of the time series in group (time_ms first), or {}."""
    if group not in f or "time_ms" not in f[group]:
        return {}
    g = f[group]
    return {k: g[k] for k in g if isinstance(g[k], h5py.Dataset)}


def check_chain(prev, cur, what, half_dt):
    """How cur's series in `what` continue prev's: (stop, start), keep prev's
    samples [0, stop) and cur's [start, ...). cur starts
      at prev's last time: (len, 1), that sample bit for bit prev's;
      later, by at most one of prev's sampling intervals: (len, 0);
      inside prev, at one of its sample times (prev was stopped after the
      checkpoint cur was restored from): (i, 0), prev's sample i bit for
      bit cur's first."""
    pf, pname = prev
    cf, cname = cur
    a, b = series(pf, what), series(cf, what)
    if set(a) != set(b):
        raise UserError(f"{cname}: {what} holds {sorted(b)}, {pname} {sorted(a)}; not segments of one run")
    if not a:
        return 0, 0
    ta = a["time_ms"][:]
    n, t_end, t0 = ta.shape[0], ta[-1], b["time_ms"][0]
    interval = ta[-1] - ta[-2] if n > 1 else 0.0
    if t0 > t_end + half_dt and t0 <= t_end + interval + half_dt:
        return n, 0
    hit = np.nonzero(np.abs(ta - t0) <= half_dt)[0]
    if not hit.size:
        raise UserError(f"{cname}: {what} starts at {t0:g} ms, {pname} spans {ta[0]:g}-{t_end:g} ms; "
                        f"give the segments in order, without gaps or overlaps")
    i = int(hit[-1])
    for k in a:
        if k == "time_ms":
            continue
        x, y = a[k][i], b[k][0]
        if np.asarray(x).tobytes() != np.asarray(y).tobytes():
            raise UserError(f"{cname}: {what}/{k} at {t0:g} ms differs from {pname}'s sample there; "
                            f"it was not restored from that segment's checkpoint")
    return (n, 1) if i == n - 1 else (i, 0)


def copy_attrs(src, dst):
    """Copy every attribute of src to dst."""
    for k, v in src.attrs.items():
        dst.attrs[k] = v


def create_like(out, name, d, n):
    """A dataset like d in out with n rows along time (chunks and compression kept)."""
    kw = {}
    if d.chunks:  # extendable, as cardem writes its series (a chunk may be longer than the data)
        kw["chunks"] = d.chunks
        kw["maxshape"] = (None,) + d.shape[1:]
    if d.compression:
        kw["compression"] = d.compression
        kw["compression_opts"] = d.compression_opts
    if d.shuffle:
        kw["shuffle"] = True
    o = out.create_dataset(name, shape=(n,) + d.shape[1:], dtype=d.dtype, **kw)
    copy_attrs(d, o)
    return o


def join_series(out, files, what, spans):
    """Concatenate each series of `what` over files, file f's samples spans[f] = [start, stop)."""
    first = series(files[0], what)
    for k, d0 in first.items():
        parts = [series(f, what)[k] for f in files]
        n = sum(stop - start for start, stop in spans)
        o = create_like(out, f"{what}/{k}", d0, n)
        at = 0
        for p, (start, stop) in zip(parts, spans):
            for i in range(start, stop, BLOCK):
                j = min(i + BLOCK, stop)
                o[at:at + j - i] = p[i:j]
                at += j - i
        assert at == n


def join_virtual(out, out_path, files, paths, what, spans):
    """Each series of `what` as a virtual dataset over the segments' own (no copy)."""
    first = series(files[0], what)
    base = os.path.dirname(os.path.abspath(out_path))
    for k, d0 in first.items():
        n = sum(stop - start for start, stop in spans)
        layout = h5py.VirtualLayout(shape=(n,) + d0.shape[1:], dtype=d0.dtype)
        at = 0
        for f, path, (start, stop) in zip(files, paths, spans):
            d = series(f, what)[k]
            src = h5py.VirtualSource(os.path.relpath(os.path.abspath(path), base), d.name, shape=d.shape)
            layout[at:at + stop - start] = src[start:stop]
            at += stop - start
        fill = np.nan if np.issubdtype(d0.dtype, np.floating) else 0
        o = out.create_virtual_dataset(f"{what}/{k}", layout, fillvalue=fill)
        copy_attrs(d0, o)


def main(argv):
    """The command python3 -m cardem.join: exit status."""
    ap = argparse.ArgumentParser(description="join the output files of a run made in restored segments")
    ap.add_argument("segments", nargs="+", metavar="SEG.h5", help="the segments' outputs, in time order")
    ap.add_argument("-o", "--output", required=True, help="the joined file")
    ap.add_argument("--no-fields", action="store_true", help="leave out the snapshots (/fields)")
    ap.add_argument("--virtual", action="store_true",
                    help="/fields as virtual datasets reading the segments in place (no copy)")
    ap.add_argument("--force", action="store_true", help="replace an existing output")
    a = ap.parse_args(argv)
    if os.path.exists(a.output) and not a.force:
        raise UserError(f"{a.output}: exists; give --force to replace it")
    if os.path.abspath(a.output) in {os.path.abspath(s) for s in a.segments}:
        raise UserError(f"{a.output}: is one of the segments")
    files = [open_segment(p) for p in a.segments]
    m0 = files[0]["meta"].attrs
    for f, p in zip(files[1:], a.segments[1:]):
        m = f["meta"].attrs
        for key in ("n_cells", "dt_ms"):
            if m[key] != m0[key]:
                raise UserError(f"{p}: {key} = {m[key]:g}, {a.segments[0]} has {m0[key]:g}; not segments of one run")
    half_dt = 0.5 * float(m0["dt_ms"])
    groups = ["probes/" + k for k in files[0].get("probes", {})]
    if not a.no_fields and series(files[0], "fields"):   # a run without snapshots has no /fields series
        groups.append("fields")
    spans = {}
    for g in groups:
        sp = [[0, series(f, g)["time_ms"].shape[0]] for f in files]
        for i in range(1, len(files)):
            sp[i - 1][1], sp[i][0] = check_chain((files[i - 1], a.segments[i - 1]), (files[i], a.segments[i]),
                                                 g, half_dt)
        if any(stop <= start for start, stop in sp[:-1]):
            raise UserError(f"{g}: a segment lies wholly inside the next one's time; give each segment once")
        spans[g] = sp
    tmp = a.output + ".tmp"
    try:
        with h5py.File(tmp, "w") as out:
            for g in ("meta", "tissue"):
                if g in files[0]:
                    files[0].copy(g, out)
            out["meta"].attrs["duration_ms"] = files[-1]["meta"].attrs["duration_ms"]
            if "meta/stimuli" in files[-1]:   # each segment lists the pulses up to its end: the last has them all
                if "stimuli" in out["meta"]:
                    del out["meta/stimuli"]
                files[-1].copy("meta/stimuli", out["meta"])
            out["meta/joined_from"] = "\n".join(os.path.abspath(p) for p in a.segments)
            if "analysis" in files[-1]:
                files[-1].copy("analysis", out)
            for g in groups:
                if a.virtual and g == "fields":
                    join_virtual(out, a.output, files, a.segments, g, spans[g])
                else:
                    join_series(out, files, g, spans[g])
        os.replace(tmp, a.output)
    except BaseException:
        if os.path.exists(tmp):
            os.remove(tmp)
        raise
    n = {g: sum(stop - start for start, stop in spans[g]) for g in groups}
    print(f"cardem.join: {a.output}: {len(files)} segments, " +
          ", ".join(f"{g} {n[g]} samples" for g in groups))
    return 0


if __name__ == "__main__":
    cli(main, "cardem.join")
