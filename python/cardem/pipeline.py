"""Pipelines as plain YAML trees: reading one (load_pipeline), cardem's
--set on it (apply_set), numbers written with units (number), stimuli by
name and their pulse times as written (find_stimulus, stimulus_pulses),
and the pipeline a run used, from its output file (pipeline_of_output).

Units: times in ms. Errors are UserError (cardem.cli)."""
import os
import re

import numpy as np
import yaml

from .cli import UserError
from ._h5 import attr as _attr


def load_pipeline(path):
    """The pipeline file at path as a YAML tree (dict)."""
    try:
        with open(path) as fh:
            text = fh.read()
    except OSError as e:
        raise UserError(f"{path}: {e.strerror}")
    return parse_pipeline_text(text, path)


def parse_pipeline_text(text, name):
    """Pipeline text as a YAML tree; name is used in messages."""
    try:
        tree = yaml.safe_load(text)
    except yaml.YAMLError as e:
        raise UserError(f"{name}: not valid YAML ({str(e).splitlines()[0]})")
    if not isinstance(tree, dict):
        raise UserError(f"{name}: not a pipeline (a YAML mapping)")
    return tree


def apply_set(tree, assignment):
    """cardem's --set PATH=VALUE on a plain YAML tree (core/yaml_tree.c)."""
    if "=" not in assignment or assignment.startswith("="):
        raise UserError(f"--set '{assignment}' is not of the form path.to.key=value")
    path, text = assignment.split("=", 1)
    value = yaml.safe_load(text) if text.strip() else ""
    remove = value is None and text.strip() in ("~", "null")
    parts = path.split(".")
    cur = tree
    for i, part in enumerate(parts):
        last = i == len(parts) - 1
        if isinstance(cur, list):
            if not part.isdigit() or int(part) >= len(cur):
                raise UserError(f"--set '{assignment}': '{part}' is not an item index of the list")
            key = int(part)
        elif isinstance(cur, dict):
            key = part
        else:
            raise UserError(f"--set '{assignment}': '{part}' is under a single value")
        if last:
            if remove:
                if isinstance(cur, dict):
                    cur.pop(key, None)
                else:
                    del cur[key]
            else:
                cur[key] = value
            return tree
        if isinstance(cur, dict) and not isinstance(cur.get(key), (dict, list)):
            cur[key] = {}
        cur = cur[key]
    return tree


_NUM = re.compile(r"^\s*([-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?)\s*([A-Za-z/^0-9]*)\s*$")


def number(v, what="value"):
    """A YAML number, possibly written with its unit ('0.02 ms')."""
    if isinstance(v, bool):
        raise UserError(f"{what} = {v} is not a number")
    if isinstance(v, (int, float)):
        return float(v)
    m = _NUM.match(str(v))
    if not m:
        raise UserError(f"{what} = '{v}' is not a number")
    return float(m.group(1))


def stimulus_pulses(s):
    """Start times (ms) of a stimulus' pulses."""
    if "t_ms" in s:
        return [number(s["t_ms"], "t_ms")]
    start = number(s.get("start_ms", 0), "start_ms")
    period = number(s.get("period_ms", 0), "period_ms")
    count = int(s.get("count", 1))
    return [start + k * period for k in range(count)]


def find_stimulus(tree, name, path):
    """(index, stimulus dict) of the stimulus named name in the tree."""
    stims = tree.get("stimuli") or []
    for i, s in enumerate(stims):
        if isinstance(s, dict) and s.get("name") == name:
            return i, s
    have = ", ".join(str(s.get("name")) for s in stims if isinstance(s, dict)) or "none"
    raise UserError(f"{path}: no stimulus named '{name}' (the pipeline has: {have})")


def pipeline_of_output(f):
    """The pipeline a run used (/meta/pipeline_text with /meta/overrides), or None."""
    if "meta/pipeline_text" not in f:
        return None, None
    def text(d):
        v = d[()]
        if isinstance(v, np.ndarray):
            v = v.reshape(-1)[0]
        return v.decode() if isinstance(v, bytes) else str(v)
    try:
        tree = yaml.safe_load(text(f["meta/pipeline_text"]))
        if not isinstance(tree, dict):
            return None, None
        if "meta/overrides" in f:
            for line in text(f["meta/overrides"]).splitlines():
                if line.strip():
                    apply_set(tree, line.strip())
    except (yaml.YAMLError, UserError):
        return None, None
    p = _attr(f["meta"], "pipeline_path", "") or ""
    return tree, os.path.dirname(os.path.abspath(p)) if p else "."
