"""The layout of cardem's output files, on files the built cardem writes.

    test_output_format.py CARDEM SOURCE_DIR meta
        /meta says what was run, resolved: format_version, every instance's
        key, population, dt_ms and cells, /meta/populations, /meta/stimuli
        (cells and every pulse, against the I_stim the run applied), the
        probes' cell and every_ms; every dataset of every file has a `unit`;
        a run restored from a checkpoint writes the same /meta.
    test_output_format.py CARDEM SOURCE_DIR doc
        docs/output-format.md and the writer agree: every group, dataset and
        attribute in the files has a row of the document's tables, every row
        marked `always` is in every file, and types and units are those of
        the rows.
"""
import os
import re
import subprocess
import sys
import tempfile

import h5py
import numpy as np

CARDEM, SRC, MODE = sys.argv[1], sys.argv[2], sys.argv[3]
FAILS = []


def check(cond, msg):
    if not cond:
        FAILS.append(msg)


def run(tmp, name, pipeline, *args):
    out = os.path.join(tmp, name + ".h5")
    cmd = [CARDEM, "run", os.path.join(SRC, pipeline), "--quiet", "--threads", "1", "--output", out, *args]
    r = subprocess.run(cmd, cwd=tmp, capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f"FAIL: {' '.join(cmd)} exited {r.returncode}: {r.stderr.strip()}")
    return out


def scenes(tmp):
    """The files of the tests: name -> (path, kind), kind "output" or "checkpoint"."""
    files = {
        "fibroblast": run(tmp, "fibroblast", "pipelines/modules/fibroblast_maccannell2007.yaml",
                          "--set", "time.duration_ms=50"),
        "tissue": run(tmp, "tissue", "tests/output/tissue_meta.yaml"),
        "apd": run(tmp, "apd", "pipelines/modules/apd.yaml", "--set", "time.duration_ms=320"),
        "dem": run(tmp, "dem", "pipelines/modules/dem.yaml", "--set", "time.duration_ms=0.4"),
    }
    ckpt = os.path.join(tmp, "apd_first.ckpt.h5")
    files["apd_first"] = run(tmp, "apd_first", "pipelines/modules/apd.yaml", "--set", "time.duration_ms=160",
                             "--checkpoint", ckpt)
    files["apd_second"] = run(tmp, "apd_second", "pipelines/modules/apd.yaml", "--set", "time.duration_ms=320",
                              "--restore", ckpt)
    kinds = {k: "output" for k in files}
    files["apd_checkpoint"] = ckpt
    kinds["apd_checkpoint"] = "checkpoint"
    return files, kinds


def walk(f):
    """Every object of an open file: (path, h5py object), the root included."""
    objs = [("/", f)]
    f.visititems(lambda name, obj: objs.append(("/" + name, obj)))
    return objs


def ranges(a):
    return [list(map(int, r)) for r in np.asarray(a)]


def to_ranges(cells):
    out = []
    for c in sorted(cells):
        if out and out[-1][1] == c:
            out[-1][1] = c + 1
        else:
            out.append([c, c + 1])
    return out


def s(v):
    return v.decode() if isinstance(v, bytes) else str(v)


# ---- meta ------------------------------------------------------------------

def check_instances(f, expect, dt_ms, where):
    mods = f["meta/modules"]
    check(sorted(mods.keys()) == sorted(expect), f"{where}: /meta/modules keys {sorted(mods.keys())}, "
          f"expected {sorted(expect)}")
    for key, (population, cells) in expect.items():
        if key not in mods:
            continue
        g = mods[key]
        check(s(g.attrs["population"]) == population, f"{where}: {key} population {s(g.attrs['population'])}")
        check(ranges(g["cell_ranges"]) == to_ranges(cells), f"{where}: {key} cell_ranges {ranges(g['cell_ranges'])}")
        check(g["cell_ranges"].dtype == np.int64 and g["cell_ranges"].shape[1:] == (2,),
              f"{where}: {key} cell_ranges type {g['cell_ranges'].dtype} shape {g['cell_ranges'].shape}")
        check(int(g.attrs["n_cells"]) == len(cells), f"{where}: {key} n_cells {g.attrs['n_cells']}")
        check(abs(g.attrs["dt_ms"] - g.attrs["every"] * dt_ms) < 1e-15, f"{where}: {key} dt_ms {g.attrs['dt_ms']}")


def check_populations(f, expect, where):
    have = sorted(f["meta/populations"].keys()) if "meta/populations" in f else []
    check(have == sorted(expect), f"{where}: populations {have}, expected {sorted(expect)}")
    for name, cells in expect.items():
        g = f.get(f"meta/populations/{name}")
        if g is None:
            continue
        check(ranges(g["cell_ranges"]) == to_ranges(cells), f"{where}: population {name} {ranges(g['cell_ranges'])}")
        check(g.attrs["n_cells"] == len(cells) and g.attrs["n_cells"].dtype == np.int64,
              f"{where}: population {name} n_cells {g.attrs['n_cells']!r}")


def check_stimuli(f, expect, where):
    have = sorted(f["meta/stimuli"].keys()) if "meta/stimuli" in f else []
    check(have == sorted(expect), f"{where}: stimuli {have}, expected {sorted(expect)}")
    for name, (cells, starts, durations) in expect.items():
        g = f.get(f"meta/stimuli/{name}")
        if g is None:
            continue
        check(ranges(g["cell_ranges"]) == to_ranges(cells), f"{where}: stimulus {name} {ranges(g['cell_ranges'])}")
        check(int(g.attrs["n_cells"]) == len(cells), f"{where}: stimulus {name} n_cells")
        check(list(g["pulse_start_ms"][()]) == starts, f"{where}: stimulus {name} starts {g['pulse_start_ms'][()]}")
        check(list(g["pulse_duration_ms"][()]) == durations,
              f"{where}: stimulus {name} durations {g['pulse_duration_ms'][()]}")


def check_applied(f, stim, probe, where):
    """The pulses of /meta/stimuli/<stim> are exactly the times the probe's
    cell had I_stim on (I_stim at t is the stimulus applied from t on)."""
    t = f[f"probes/{probe}/time_ms"][()]
    on = f[f"probes/{probe}/I_stim"][()] != 0
    g = f[f"meta/stimuli/{stim}"]
    dt = f["meta"].attrs["dt_ms"]
    want = np.zeros_like(on)
    for a, d in zip(g["pulse_start_ms"][()], g["pulse_duration_ms"][()]):
        want |= (t >= a - 1e-6 * dt) & (t < a + d - 1e-6 * dt)
    end = f["meta"].attrs["duration_ms"]
    bad = (on != want) & (t < end)
    check(not bad.any(), f"{where}: I_stim of probe {probe} is {'on' if bad.any() and on[bad][0] else 'off'} at "
          f"t = {t[bad][:4]} ms, against the pulses of {stim}")
    check(on.any(), f"{where}: probe {probe} never saw {stim}")


def meta_of(f):
    """/meta as {path: value}, without what differs between runs of one pipeline."""
    skip = {"created_utc", "threads", "start_step", "step_wall_s", "ns_per_cell_step"}
    out = {}
    for path, obj in walk(f):
        if not path.startswith("/meta"):
            continue
        for k, v in obj.attrs.items():
            if k not in skip:
                out[f"{path}@{k}"] = repr(np.asarray(v).tolist())
        if isinstance(obj, h5py.Dataset):
            out[path] = repr(np.asarray(obj[()]).tolist())
    return out


def test_meta(files, kinds):
    with h5py.File(files["fibroblast"], "r") as f:
        where = "fibroblast_maccannell2007 scene"
        check(s(f["meta"].attrs["format_version"]) == "2.0", f"{where}: format_version")
        check_instances(f, {
            "coupling:gap_junction": ("all", range(5)),
            "ionic:colman2013@myocyte": ("myocyte", [0]),
            "ionic:fibroblast_maccannell2007@free": ("free", [1, 2, 3]),
            "ionic:fibroblast_maccannell2007@clamped": ("clamped", [4]),
            "mechanics:static_grid": ("all", range(5)),
        }, f["meta"].attrs["dt_ms"], where)
        check_populations(f, {"myocyte": [0], "clamped": [4], "free": [1, 2, 3]}, where)
        # the pulse at 100 ms starts after the 50 ms run: none listed
        check_stimuli(f, {"pace": ([0], [10.0], [2.0]), "pulse": ([3], [], [])}, where)
        g = f["meta/stimuli/pace"]
        check(g.attrs["amplitude_nA"] == 2 and g.attrs["start_ms"] == 10 and g.attrs["count"] == 1
              and g.attrs["period_ms"] == 0 and g.attrs["duration_ms"] == 2, f"{where}: pace settings")
        for label, cell in (("myocyte", 0), ("attached", 1), ("pulsed", 3), ("clamped", 4)):
            a = f[f"probes/{label}"].attrs
            check(a["cell"] == cell and a["every_ms"] == f["meta"].attrs["dt_ms"],
                  f"{where}: probe {label} cell {a.get('cell')} every_ms {a.get('every_ms')}")

    with h5py.File(files["tissue"], "r") as f:
        where = "tests/output/tissue_meta.yaml"
        nx = 6
        patch = [y * nx + x for y in (1, 2) for x in (2, 3)]
        rest = [c for c in range(30) if c not in patch]
        picked = [0, 1, 2, 29]
        check_instances(f, {
            "coupling:gap_junction": ("all", range(30)),
            "ionic:courtemanche1998@rest": ("rest", rest),
            "ionic:courtemanche1998@patch": ("patch", patch),
            "mechanics:static_grid": ("all", range(30)),
            "analysis:activation": ("all", range(30)),
            "analysis:activation#2": ("all", range(30)),
            "analysis:activation@picked": ("picked", picked),
        }, f["meta"].attrs["dt_ms"], where)
        check(sorted(f["analysis"].keys()) == ["activation", "activation#2", "activation@picked"],
              f"{where}: /analysis keys {sorted(f['analysis'].keys())}")
        check_populations(f, {"patch": patch, "picked": picked, "rest": rest}, where)
        s1 = [c for c in range(30) if c // nx >= 3]
        s2 = [c for c in rest if c % nx < 3]
        check_stimuli(f, {"s1": (s1, [1.0, 6.0, 11.0], [2.0, 2.0, 2.0]), "s2": (s2, [3.0], [1.0])}, where)
        check(s(f["meta/stimuli/s2"].attrs["population"]) == "rest", f"{where}: s2 population")
        check_applied(f, "s1", "paced", where)
        check_applied(f, "s2", "second", where)
        check(f["probes/corner"].attrs["every_ms"] == 0.1, f"{where}: corner every_ms")

    with h5py.File(files["apd"], "r") as f:
        where = "apd scene, 320 ms"
        # trains of 2 pulses: early at 5 and 305 ms, late at 40 and 355 ms (after the end)
        check_stimuli(f, {"early": ([0, 1], [5.0, 305.0], [2.0, 2.0]), "late": ([2, 3], [40.0], [2.0])}, where)

    # a restored run (its second segment) says what the whole run says
    with h5py.File(files["apd"], "r") as whole, h5py.File(files["apd_second"], "r") as second:
        a, b = meta_of(whole), meta_of(second)
        for k in sorted(set(a) | set(b)):
            if k.startswith("/meta@pipeline_path") or k == "/meta/overrides":
                continue
            check(a.get(k) == b.get(k), f"restored run: {k} is {b.get(k)}, the whole run's {a.get(k)}")
        check(second["meta"].attrs["start_step"] == 8000, "restored run: start_step")

    for name, path in files.items():
        with h5py.File(path, "r") as f:
            n = 0
            for p, obj in walk(f):
                if isinstance(obj, h5py.Dataset):
                    n += 1
                    check("unit" in obj.attrs, f"{name}: dataset {p} has no unit attribute")
            check(n > 0, f"{name}: no datasets")


# ---- doc -------------------------------------------------------------------

DOC = os.path.join(SRC, "docs", "output-format.md")


def doc_rows():
    """Rows of the layout tables: {"output": [...], "checkpoint": [...]}, each
    row a dict path, attribute, type, shape, unit, present."""
    rows = {"output": [], "checkpoint": []}
    section = None
    header = None
    for line in open(DOC, encoding="utf-8"):
        if line.startswith("## "):
            section = "checkpoint" if "checkpoint" in line.lower() else "output"
            header = None
            continue
        if not line.startswith("|"):
            header = None
            continue
        cells = [c.strip().replace("\\|", "|") for c in re.split(r"(?<!\\)\|", line.strip().strip("|"))]
        if header is None:
            header = [c.lower() for c in cells]
            continue
        if set(line.strip()) <= set("|-: "):
            continue
        if header[:3] != ["path", "attribute", "type"] or section is None:
            continue
        r = dict(zip(header, [c.strip("`") for c in cells]))
        rows[section].append(r)
    return rows


STAGES = "(coupling|ionic|sac|myofilament|mechanics|analysis)"


def pattern(text):
    """A documented name with <placeholders> as a regex of one path: <stage>
    a stage's name, any other placeholder one path component."""
    out = ""
    for part in re.split(r"(<[^>]+>)", text):
        out += (STAGES if part == "<stage>" else "[^/]+") if part.startswith("<") else re.escape(part)
    return re.compile(out + r"\Z")


def h5type(v, dset=None):
    dt = v.dtype if hasattr(v, "dtype") else np.asarray(v).dtype
    if h5py.check_string_dtype(dt) is not None or dt.kind in "SUO":
        return "string"
    return {("f", 8): "float64", ("f", 4): "float32", ("i", 8): "int64", ("i", 4): "int32"}.get(
        (dt.kind, dt.itemsize), str(dt))


def test_doc(files, kinds):
    rows = doc_rows()
    check(len(rows["output"]) > 20 and len(rows["checkpoint"]) > 5,
          f"{DOC}: found {len(rows['output'])} output rows and {len(rows['checkpoint'])} checkpoint rows")
    for r in rows["output"] + rows["checkpoint"]:
        r["re"] = pattern(r["path"])
        r["are"] = pattern(r["attribute"]) if r["attribute"] not in ("", "-", "—") else None
        r["always"] = r["present"].lower().startswith("always")
    for name, path in files.items():
        table = rows[kinds[name]]
        objects = [r for r in table if r["are"] is None]
        attrs = [r for r in table if r["are"] is not None]
        with h5py.File(path, "r") as f:
            objs = walk(f)
            for p, obj in objs:
                kind = "group" if isinstance(obj, h5py.Group) else h5type(obj)
                match = [r for r in objects if r["re"].match(p)]
                same = [r for r in match if kind in r["type"].split("|")]
                if p != "/" and not match:
                    check(False, f"{name}: {p} ({kind}) is not in {DOC}")
                elif p != "/" and not same:
                    check(False, f"{name}: {p} is {kind}, the document says {match[0]['type']}")
                elif p != "/":
                    r = same[0]
                    if kind != "group" and not r["unit"].startswith("<"):
                        unit = s(obj.attrs.get("unit", "(none)"))
                        check(unit == r["unit"].strip('"'), f"{name}: {p} unit '{unit}', the document says "
                              f"'{r['unit']}'")
                for k, v in obj.attrs.items():
                    if isinstance(obj, h5py.Dataset) and k == "unit":
                        continue
                    am = [r for r in attrs if r["re"].match(p) and r["are"].match(k)]
                    if not am:
                        check(False, f"{name}: attribute {k} of {p} is not in {DOC}")
                    else:
                        check(h5type(v) in am[0]["type"].split("|"),
                              f"{name}: attribute {k} of {p} is {h5type(v)}, the document says {am[0]['type']}")
            # every row marked always is there
            paths = {p: obj for p, obj in objs}
            for r in table:
                if not r["always"]:
                    continue
                if r["are"] is not None:
                    hits = [p for p in paths if r["re"].match(p)]
                    check(hits, f"{name}: no {r['path']} (which carries attribute {r['attribute']})")
                    for p in hits:
                        check(any(r["are"].match(k) for k in paths[p].attrs),
                              f"{name}: {p} has no attribute {r['attribute']}, which {DOC} says is always there")
                    continue
                parent, _, last = r["path"].rpartition("/")
                if "<" in last:
                    check(any(r["re"].match(p) for p in paths), f"{name}: nothing matches {r['path']}, which "
                          f"{DOC} says is always there")
                    continue
                pre = pattern(parent or "/")
                for p in paths:
                    if pre.match(p) and isinstance(paths[p], h5py.Group):
                        check(f"{p.rstrip('/')}/{last}" in paths,
                              f"{name}: no {p.rstrip('/')}/{last}, which {DOC} says is always there")


def main():
    with tempfile.TemporaryDirectory(prefix="cardem-output-") as tmp:
        files, kinds = scenes(tmp)
        (test_meta if MODE == "meta" else test_doc)(files, kinds)
    for m in FAILS:
        print("FAIL:", m)
    if FAILS:
        sys.exit(1)
    print(f"ok: {MODE}")


main()
