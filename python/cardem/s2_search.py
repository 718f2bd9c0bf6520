"""cardem.s2_search — find the earliest S2 time that starts a sustained spiral.

    python3 -m cardem.s2_search PIPELINE.yaml --t-min 250 --t-max 450 [--step 20] [--tol 1]
                         [--s2 s2] [--observe 1000] [--set PATH=VALUE ...] [--jobs 2] [--json] [--keep]
                         [--dir DIR]     (resumable: finished trials in DIR are read, not rerun)
    python3 -m cardem.s2_search --classify OUT.h5 [--s2 s2]      classify one finished run

Each trial is `cardem run` of the pipeline with the S2 stimulus (found by
name) moved to time T, from a checkpoint of the shared S1 part; its
activation record, counted from S2 on, is classified as block,
single_wave, transient_reentry, sustained_spiral or unresolved; a scan by
--step then a bisection to --tol find the earliest spiral (with --jobs J,
J points at a time: each round shrinks the bracket J + 1 times). Times in ms.
With --dir DIR the trials live in DIR (kept), each finished one recorded
in DIR/trial_T.json beside its output, the S1 checkpoint in s1.json: a
search stopped at any moment and run again with the same arguments loses
at most the trials that were running; a record whose arguments differ is
refused.
docs/analysis.md, "S2 timing" (the classes' rules, the options).
"""
import concurrent.futures
import json
import math
import os
import shutil
import subprocess
import tempfile
import time

import numpy as np

from ._bin import find_binary
from .cli import Parser, UserError, cli, json_clean, read_json, write_json
from .io import end_time_ms, format_version, open_h5, read_activation, read_tissue, stimuli
from .pipeline import apply_set, find_stimulus, load_pipeline, number, pipeline_of_output

CLASSES = ("block", "single_wave", "transient_reentry", "sustained_spiral", "unresolved")

DEFAULT_RULES = {"s2_fraction": 0.5, "near_fibres": 10, "near_rows": 3, "escape_cells": 10,
                 "reentry_cells": 5, "reentry_gap_ms": 50.0, "active_window_ms": 50.0, "spiral_turns": 2}


# ---- classification (no cardem needed) ---------------------------------------

def neighbourhood(T, s2_mask, near_fibres, near_rows):
    """Cells inside the S2 region's (fibre, row) index box grown by the margins."""
    ix, iy = T["ix"], T["iy"]
    x0, x1 = ix[s2_mask].min() - near_fibres, ix[s2_mask].max() + near_fibres
    y0, y1 = iy[s2_mask].min() - near_rows, iy[s2_mask].max() + near_rows
    return (ix >= x0) & (ix <= x1) & (iy >= y0) & (iy <= y1)


def classify(T, act, s2_mask, t_end, rules=None):
    """Class of one trial from its activation record (counted from S2 on).

    T: read_tissue() dict; act: t_first_ms, t_last_ms, count arrays;
    s2_mask: S2 cells; t_end: end of the run (ms). Returns (class, facts)."""
    r = dict(DEFAULT_RULES, **(rules or {}))
    tf, tl, cnt = (np.asarray(act[k], float) for k in ("t_first_ms", "t_last_ms", "count"))
    on = np.isfinite(tf) & (cnt >= 1)
    s2_mask = np.asarray(s2_mask, bool)
    if not s2_mask.any():
        raise UserError("the S2 stimulus has no cells")
    near = neighbourhood(T, s2_mask, r["near_fibres"], r["near_rows"])
    outside = ~near
    n_out = int(outside.sum())
    with np.errstate(invalid="ignore"):
        reac = on & (cnt >= 2) & (tl - tf >= r["reentry_gap_ms"])
        turned = reac & (cnt >= 1 + r["spiral_turns"])
    last = float(np.nanmax(tl[on])) if on.any() else float("nan")
    facts = {
        "s2_cells": int(s2_mask.sum()),
        "s2_activated_fraction": float(on[s2_mask].mean()),
        "activated_cells": int(on.sum()),
        "escaped_cells": int((on & outside).sum()),
        "outside_cells": n_out,
        "reactivated_cells": int(reac.sum()),
        "cells_reentered_twice": int(turned.sum()),
        "max_count": int(np.nanmax(cnt)) if cnt.size else 0,
        "last_activation_ms": last,
        "t_end_ms": float(t_end),
    }
    escaped = facts["escaped_cells"] >= min(r["escape_cells"], n_out) if n_out else True
    active_end = math.isfinite(last) and last >= t_end - r["active_window_ms"]
    facts["still_active_at_end"] = bool(active_end)
    if facts["s2_activated_fraction"] < r["s2_fraction"] or not escaped:
        cls = "block"
    elif facts["reactivated_cells"] >= r["reentry_cells"]:
        if not active_end:
            cls = "transient_reentry"
        else:  # a full-size control E loop was still running 150 ms after S2 and died at 165 ms
            cls = "sustained_spiral" if facts["cells_reentered_twice"] >= r["reentry_cells"] else "unresolved"
    else:
        cls = "unresolved" if active_end else "single_wave"
    return cls, facts


def s2_of_output(f, path, n_cells, s2_name="s2"):
    """(mask of the S2 cells, first S2 pulse time in ms) of an output file:
    its /meta/stimuli (format 2.0), else its pipeline (older files)."""
    st = stimuli(f, path)
    if not st and format_version(f) < (2, 0) and pipeline_of_output(f)[0] is None:
        raise UserError(f"{path}: no /meta/pipeline_text to find the S2 region in")
    if s2_name not in st:
        raise UserError(f"{path}: no stimulus named '{s2_name}' (the pipeline has: {', '.join(st) or 'none'})")
    mask = np.zeros(n_cells, bool)
    cells = st[s2_name]["cells"]
    if cells.size and cells.max() >= n_cells:
        raise UserError(f"{path}: stimulus {s2_name} names cell {cells.max()} of a tissue of {n_cells}")
    mask[cells] = True
    return mask, float(st[s2_name]["pulse_start_ms"].min())


def classify_file(path, s2_mask=None, t_s2=None, s2_name="s2", rules=None):
    """Classify a finished run; the S2 cells come from its /meta/pipeline_text
    unless given."""
    with open_h5(path) as f:
        T = read_tissue(f, path)
        act = read_activation(f, path)
        t_end = end_time_ms(f)
        if s2_mask is None:
            s2_mask, t_s2 = s2_of_output(f, path, T["n"], s2_name)
    if t_end is None:
        raise UserError(f"{path}: no /meta duration_ms: cannot tell the end of the run")
    if s2_mask.size != T["n"]:
        raise UserError(f"{path}: the S2 region has {s2_mask.size} cells for a tissue of {T['n']}")
    cls, facts = classify(T, act, s2_mask, t_end, rules)
    facts["t_s2_ms"] = t_s2
    facts["t_start_ms"] = act["t_start_ms"]
    return cls, facts


# ---- search (no cardem needed: trial is any function time -> class) -----------

def search(trial, t_min, t_max, step, tol, dt, jobs=1, full_scan=False):
    """Coarse scan, then bisection. trial(t) -> class. Returns a dict."""
    def snap(t):
        return round(round(t / dt) * dt, 10)
    coarse = []
    t = t_min
    while t <= t_max + 1e-9:
        coarse.append(snap(t))
        t += step
    coarse = sorted(set(coarse))
    results = {}
    first_spiral = None
    with concurrent.futures.ThreadPoolExecutor(max_workers=max(1, jobs)) as ex:
        for i in range(0, len(coarse), max(1, jobs)):
            batch = coarse[i:i + max(1, jobs)]
            for tt, cls in zip(batch, ex.map(trial, batch)):
                results[tt] = cls
            spir = [tt for tt in batch if results[tt] == "sustained_spiral"]
            if spir and first_spiral is None:
                first_spiral = spir[0]
                if not full_scan:
                    break
    out = {"coarse": [[tt, results[tt]] for tt in sorted(results)], "bisection": []}
    if first_spiral is None:
        out.update(found=False, t_s2_ms=None, note="no sustained spiral between t-min and t-max")
        return out
    below = [tt for tt in results if tt < first_spiral]
    if not below:
        out.update(found=True, t_s2_ms=first_spiral, bracket=[None, first_spiral],
                   note="already a spiral at t-min: the earliest time may be lower; lower --t-min")
        return out
    lo, hi = max(below), first_spiral
    # Bisection with one job; with J jobs, J points at once split the bracket into J + 1
    # (multisection): each round shrinks it (J + 1) times for the wall time of one trial.
    n = max(1, jobs)
    with concurrent.futures.ThreadPoolExecutor(max_workers=n) as ex:
        while hi - lo > tol + 1e-9:
            pts = sorted({snap(lo + k * (hi - lo) / (n + 1)) for k in range(1, n + 1)})
            pts = [p for p in pts if lo < p < hi]
            if not pts:
                break
            for p, cls in zip(pts, ex.map(trial, pts)):
                results[p] = cls
                out["bisection"].append([p, cls])
            spir = [p for p in pts if results[p] == "sustained_spiral"]
            if spir:
                hi = spir[0]
            lo = max([lo] + [p for p in pts if p < hi])
    out.update(found=True, t_s2_ms=hi, bracket=[lo, hi])
    return out


# ---- running cardem -------------------------------------------------------------

def activation_path(tree, path):
    """The --set path (stages.analysis or stages.analysis.K) of the pipeline's activation module."""
    st = (tree.get("stages") or {}).get("analysis")
    if isinstance(st, dict) and st.get("module") == "activation":
        return "stages.analysis"
    if isinstance(st, list):
        for k, e in enumerate(st):
            if isinstance(e, dict) and e.get("module") == "activation":
                return f"stages.analysis.{k}"
    raise UserError(f"{path}: no activation module in stages.analysis; add e.g. "
                    f"'analysis: {{module: activation, threshold_mV: -20}}'")


class Runner:
    """Runs trials of one pipeline in a work directory."""

    def __init__(self, a, tree, workdir):
        self.a, self.workdir = a, workdir
        self.cardem = a.cardem or find_binary("cardem")
        self.idx, s = find_stimulus(tree, a.s2, a.pipeline)
        self.key = "t_ms" if "t_ms" in s else "start_ms"
        if self.key == "start_ms" and int(s.get("count", 1)) != 1:
            raise UserError(f"{a.pipeline}: stimulus '{a.s2}' is periodic (count {s.get('count')}); "
                            f"give it t_ms or count: 1")
        self.act = activation_path(tree, a.pipeline)
        self.base_dir = os.path.dirname(os.path.abspath(a.pipeline))
        self.tree, self.s2 = tree, s
        self.s2_mask = None   # from the first trial's /tissue (x_um/y_um regions need the centres)
        self.dt = number((tree.get("time") or {}).get("dt_ms"), "time.dt_ms")
        self.restore = None
        self.log = []

    def sets(self, t_s2, duration):
        """The --set arguments of a trial with S2 at t_s2 (ms)."""
        out = []
        for s in self.a.set:
            out += ["--set", s]
        out += ["--set", f"stimuli.{self.idx}.{self.key}={t_s2:.10g}",
                "--set", f"time.duration_ms={duration:.10g}",
                "--set", f"{self.act}.t_start_ms={t_s2:.10g}"]
        return out

    def duration(self, t_s2):
        """End time (ms) of a trial with S2 at t_s2: S2 + the observation time."""
        d = self.a.duration if self.a.duration else t_s2 + self.a.observe
        return math.ceil(d / self.dt - 1e-9) * self.dt

    def cardem_run(self, extra, out, what, threads=None):
        """Run cardem with extra arguments writing out; UserError naming what when it fails."""
        cmd = [self.cardem, "run", self.a.pipeline, "--output", out, "--quiet"] + extra
        threads = threads or self.a.threads
        if threads:
            cmd += ["--threads", str(threads)]
        try:
            p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        except OSError as e:
            raise UserError(f"{self.cardem}: cannot run ({e.strerror}); build it or give --cardem")
        if p.returncode != 0:
            lines = [ln for ln in p.stderr.splitlines() if "error" in ln] or p.stderr.splitlines() or ["?"]
            raise UserError(f"{what} failed (exit {p.returncode}): {lines[-1]}")

    def record_path(self, name):
        return os.path.join(self.workdir, name + ".json")

    def recall(self, name, key):
        """A finished run's record in a resumable --dir, or None; refuses one of other arguments."""
        if not self.a.dir:
            return None
        path = self.record_path(name)
        rec = read_json(path)
        if rec is None:
            return None
        if rec.get("key") != key:
            raise UserError(f"{path}: recorded with other arguments ({rec.get('key')}); use another --dir, or "
                            f"delete it to rerun")
        return rec

    def remember(self, name, key, rec):
        """Write a finished run's record atomically (resumable --dir only)."""
        if not self.a.dir:
            return
        write_json(self.record_path(name), {"key": key, **rec})

    def record_key(self, **extra):
        """What a trial's result depends on, to refuse a record of other arguments."""
        return json_clean({"pipeline": os.path.abspath(self.a.pipeline), "set": list(self.a.set), "s2": self.a.s2,
                           "rules": self.a.rules, "observe": self.a.observe, "duration": self.a.duration,
                           "trial_checkpoints": bool(self.a.trial_checkpoints), **extra})

    def checkpoint(self, t_min):
        """Run S1 to just before t-min once and keep its checkpoint."""
        t_ck = math.floor((t_min - self.a.checkpoint_lead) / self.dt + 1e-9) * self.dt
        if t_ck < self.dt or self.a.no_checkpoint:
            return None
        ck = os.path.join(self.workdir, "s1.ckpt.h5")
        key = self.record_key(t_ck_ms=t_ck)
        rec = self.recall("s1", key)
        if rec and os.path.exists(ck):
            self.restore = ck
            return t_ck, rec["wall_s"]
        extra = []
        for s in self.a.set:
            extra += ["--set", s]
        far = t_ck + 1e6
        extra += ["--set", f"stimuli.{self.idx}.{self.key}={far:.10g}",
                  "--set", f"time.duration_ms={t_ck:.10g}",
                  "--set", f"{self.act}.t_start_ms={t_ck:.10g}",
                  "--checkpoint-every", f"{t_ck:.10g}", "--checkpoint", ck]
        w0 = time.monotonic()
        # The S1 run is alone on the machine: it gets the threads of all the jobs
        s1_threads = self.a.s1_threads or (self.a.threads * self.a.jobs if self.a.threads else None)
        self.cardem_run(extra, os.path.join(self.workdir, "s1.h5"), f"the S1 run to {t_ck:g} ms", s1_threads)
        if not os.path.exists(ck):
            raise UserError(f"the S1 run to {t_ck:g} ms wrote no checkpoint {ck}")
        self.restore = ck
        wall = time.monotonic() - w0
        self.remember("s1", key, {"t_ck_ms": t_ck, "wall_s": wall})
        return t_ck, wall

    def trial(self, t_s2):
        """Class of the trial with S2 at t_s2 (ms), run and classified."""
        out = os.path.join(self.workdir, f"trial_{t_s2:g}.h5")
        key = self.record_key(t_s2_ms=t_s2, restore=bool(self.restore))
        rec = self.recall(f"trial_{t_s2:g}", key)
        if rec and os.path.exists(out):
            rec = {k: v for k, v in rec.items() if k != "key"}
            self.log.append(rec)
            if not self.a.json:
                print(f"S2 = {t_s2:9.6g} ms  {rec['class']:18s} (recorded in {self.record_path(f'trial_{t_s2:g}')})",
                      flush=True)
            return rec["class"]
        extra = self.sets(t_s2, self.duration(t_s2))
        if self.restore:
            extra += ["--restore", self.restore]
        if self.a.trial_checkpoints:
            # the trial's end state, so that a spiral trial can be continued
            # (scripts/run_segments.sh with the same --set) instead of rerun
            extra += ["--checkpoint", os.path.join(self.workdir, f"trial_{t_s2:g}.ckpt.h5"),
                      "--checkpoint-every", f"{self.duration(t_s2):.10g}"]
        w0 = time.monotonic()
        self.cardem_run(extra, out, f"trial S2 = {t_s2:g} ms")
        wall = time.monotonic() - w0
        if self.s2_mask is None:
            with open_h5(out) as f:
                if format_version(f) >= (2, 0):
                    self.s2_mask = s2_of_output(f, out, read_tissue(f, out)["n"], self.a.s2)[0]
                else:   # before format 2.0 the file may not say: the trial's own pipeline does
                    from ._legacy_meta import stimulus_cells
                    from .io import centres
                    self.s2_mask = stimulus_cells(self.tree, self.s2, self.base_dir, centres(f))
        cls, facts = classify_file(out, self.s2_mask, t_s2, rules=self.a.rules)
        rec = {"t_s2_ms": t_s2, "class": cls, "wall_s": wall, **facts}
        self.log.append(rec)
        self.remember(f"trial_{t_s2:g}", key, rec)
        if not self.a.json:
            print(f"S2 = {t_s2:9.6g} ms  {cls:18s} {wall:7.2f} s   (S2 cells activated "
                  f"{100 * facts['s2_activated_fraction']:.0f} %, escaped {facts['escaped_cells']}, "
                  f"re-activated {facts['reactivated_cells']}, last activation "
                  f"{facts['last_activation_ms']:.6g} of {facts['t_end_ms']:g} ms)", flush=True)
        return cls


# (option, rules key, type, meaning): the classification thresholds.
RULE_ARGS = [
    ("--s2-fraction", "s2_fraction", float, "block if fewer of the S2 cells activate"),
    ("--near-fibres", "near_fibres", int, "S2 neighbourhood margin in fibres (x)"),
    ("--near-rows", "near_rows", int, "S2 neighbourhood margin in cells along the fibre (y)"),
    ("--escape-cells", "escape_cells", int, "cells that must activate outside the neighbourhood"),
    ("--reentry-cells", "reentry_cells", int, "re-activated cells that make re-entry"),
    ("--reentry-gap", "reentry_gap_ms", float, "ms between first and last activation of a re-activated cell"),
    ("--active-window", "active_window_ms", float, "still active if anything activates this many ms before the end"),
    ("--spiral-turns", "spiral_turns", int, "re-entries (activations after the first) a spiral's cells must show"),
]


def add_rule_args(ap):
    """The classifier's rule options (DEFAULT_RULES) on parser ap."""
    for opt, key, typ, doc in RULE_ARGS:
        ap.add_argument(opt, dest=key, type=typ, default=DEFAULT_RULES[key], help=doc + " (default %(default)s)")


def rules_of(a):
    """The rule values of the parsed options."""
    return {key: getattr(a, key) for _, key, _, _ in RULE_ARGS}


def main(argv):
    """The command python3 -m cardem.s2_search: exit status."""
    ap = Parser(description=__doc__.split("\n\n")[0], formatter_class=Parser.raw, epilog=__doc__)
    ap.add_argument("pipeline", metavar="PIPELINE.yaml|OUT.h5")
    ap.add_argument("--classify", action="store_true", help="classify one finished run OUT.h5 and stop")
    ap.add_argument("--s2", default="s2", help="name of the S2 stimulus (default s2)")
    ap.add_argument("--t-min", type=float, help="first S2 time of the coarse scan (ms)")
    ap.add_argument("--t-max", type=float, help="last S2 time of the coarse scan (ms)")
    ap.add_argument("--step", type=float, default=20.0, help="coarse step (default 20 ms)")
    ap.add_argument("--tol", type=float, default=1.0, help="bisection tolerance (default 1 ms)")
    ap.add_argument("--observe", type=float, default=1000.0,
                    help="ms simulated after S2 in each trial (default 1000)")
    ap.add_argument("--duration", type=float, help="fixed time.duration_ms of every trial instead of S2 + observe")
    ap.add_argument("--full-scan", action="store_true", help="run the whole coarse scan even after a spiral")
    ap.add_argument("--set", action="append", default=[], metavar="PATH=VALUE",
                    help="extra cardem override for every run (repeatable)")
    ap.add_argument("--cardem", help="cardem binary (default: $CARDEM_BIN, else beside the package, else PATH)")
    ap.add_argument("--threads", type=int, help="--threads for each cardem run")
    ap.add_argument("--jobs", type=int, default=1, help="coarse-scan trials run at once (default 1)")
    ap.add_argument("--s1-threads", type=int,
                    help="--threads of the S1 checkpoint run, which runs alone (default: --threads x --jobs)")
    ap.add_argument("--checkpoint-lead", type=float, default=1.0,
                    help="the S1 checkpoint is taken this many ms before t-min (default 1)")
    ap.add_argument("--no-checkpoint", action="store_true", help="run every trial from t = 0")
    ap.add_argument("--workdir", help="parent of the temporary trial directory (default: system temp)")
    ap.add_argument("--keep", action="store_true", help="keep the trial directory")
    ap.add_argument("--dir", help="the trial directory itself, kept and resumable: finished trials recorded there "
                                  "are read instead of rerun (implies --keep)")
    ap.add_argument("--trial-checkpoints", action="store_true",
                    help="each trial also writes its end state to trial_T.ckpt.h5 in the trial directory "
                         "(implies --keep), to continue a spiral trial instead of rerunning it")
    ap.add_argument("--json", action="store_true", help="print one JSON document instead of text")
    add_rule_args(ap)
    a = ap.parse_args(argv)
    a.rules = rules_of(a)
    a.keep = a.keep or a.trial_checkpoints or bool(a.dir)
    if a.classify:
        cls, facts = classify_file(a.pipeline, s2_name=a.s2, rules=a.rules)
        if a.json:
            print(json.dumps(json_clean({"file": a.pipeline, "class": cls, **facts}), indent=1))
        else:
            print(f"{a.pipeline}: {cls} ({', '.join(f'{k} {v:.6g}' if isinstance(v, float) else f'{k} {v}' for k, v in facts.items())})")
        return 0
    if a.t_min is None or a.t_max is None:
        raise UserError("give --t-min and --t-max (ms), or --classify OUT.h5")
    if not (0 < a.t_min <= a.t_max) or a.step <= 0 or a.tol <= 0 or a.observe <= 0 or a.jobs < 1:
        raise UserError("need 0 < t-min <= t-max and positive --step, --tol, --observe, --jobs")
    tree = load_pipeline(a.pipeline)
    for s in a.set:
        apply_set(tree, s)
    if a.dir:
        os.makedirs(a.dir, exist_ok=True)
        workdir = a.dir
    else:
        workdir = tempfile.mkdtemp(prefix="s2_search_", dir=a.workdir)
    try:
        R = Runner(a, tree, workdir)
        if a.duration and a.duration <= a.t_max:
            raise UserError(f"--duration {a.duration:g} must exceed --t-max {a.t_max:g}")
        w0 = time.monotonic()
        ck = R.checkpoint(a.t_min)
        if ck and not a.json:
            print(f"S1 checkpoint at {ck[0]:g} ms ({ck[1]:.2f} s)", flush=True)
        res = search(R.trial, a.t_min, a.t_max, a.step, a.tol, R.dt, a.jobs, a.full_scan)
        res["wall_s"] = time.monotonic() - w0
        res["checkpoint_ms"] = ck[0] if ck else None
        res["trials"] = sorted(R.log, key=lambda r: r["t_s2_ms"])
        res["workdir"] = workdir if a.keep else None
        if a.json:
            print(json.dumps(json_clean({"pipeline": a.pipeline, "s2": a.s2, "rules": a.rules, **res}), indent=1))
        elif res["found"]:
            b = res["bracket"]
            print(f"result: earliest sustained spiral at S2 = {res['t_s2_ms']:g} ms"
                  + (f" (last non-spiral {b[0]:g} ms, tol {a.tol:g} ms)" if b[0] is not None else "")
                  + (f"; {res['note']}" if res.get("note") else "")
                  + f"; {len(R.log)} trials, {res['wall_s']:.1f} s")
        else:
            print(f"result: {res['note']}; {len(R.log)} trials, {res['wall_s']:.1f} s")
        if a.keep and not a.json:
            print(f"trials kept in {workdir}")
        return 0 if res["found"] else 1
    finally:
        if not a.keep:
            shutil.rmtree(workdir, ignore_errors=True)


if __name__ == "__main__":
    cli(main, "cardem.s2_search")
