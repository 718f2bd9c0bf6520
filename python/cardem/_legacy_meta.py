"""For output files written before format 2.0 (no /meta format_version):
which cells a population or stimulus covered, found by re-evaluating the
run's own pipeline (/meta/pipeline_text with /meta/overrides) with the
selectors of core/pipeline.c (fill_mask). Files of format 2.0 and later
carry the cell ranges themselves (/meta/populations, /meta/stimuli), which
cardem.io reads instead; keep this module only for the old files."""
import os

import numpy as np

from .cli import UserError
from .pipeline import number, pipeline_of_output, stimulus_pulses


def tissue_shape(tree):
    """(cells_x, cells_y) of a pipeline tree (count x 1 for layout cells)."""
    t = tree.get("tissue") or {}
    if t.get("layout") == "cells":
        return int(t.get("count", 1)), 1
    return int(t.get("cells_x", 1)), int(t.get("cells_y", 1))

def select_mask(tree, sel, base_dir, what="selector", xy=None):
    """Boolean mask of the cells a selector names (core/pipeline.c
    fill_mask). xy: the cell centres (um), needed by x_um/y_um."""
    nx, ny = tissue_shape(tree)
    n = nx * ny
    m = np.zeros(n, bool)
    if not isinstance(sel, dict):
        raise UserError(f"{what}: a selector must be a mapping")
    if sel.get("all"):
        m[:] = True
    elif "index_range" in sel:
        a, b = (int(v) for v in sel["index_range"])
        m[a:b] = True
    elif "x_um" in sel or "y_um" in sel:
        if xy is None:
            raise UserError(f"{what}: x_um/y_um need the cell centres of a run")
        x, y = (np.asarray(v, float) for v in xy)
        x0, x1 = (number(v, "x_um") for v in sel.get("x_um", [-np.inf, np.inf]))
        y0, y1 = (number(v, "y_um") for v in sel.get("y_um", [-np.inf, np.inf]))
        m = (x >= x0) & (x < x1) & (y >= y0) & (y < y1)
    elif "x_cells" in sel or "y_cells" in sel:
        x0, x1 = (int(v) for v in sel.get("x_cells", [0, nx]))
        y0, y1 = (int(v) for v in sel.get("y_cells", [0, ny]))
        g = m.reshape(ny, nx)
        g[y0:y1, x0:x1] = True
    elif "cells" in sel:
        m[np.asarray(sel["cells"], int)] = True
    elif "map" in sel:
        mp = sel["map"]
        # cardem's order (cdm_resolve_data_file): beside the pipeline, its maps/, the working directory
        for cand in ((mp,) if os.path.isabs(mp) else
                     (os.path.join(base_dir, mp), os.path.join(base_dir, "maps", mp), mp)):
            if os.path.exists(cand):
                labels = np.loadtxt(cand, dtype=int).reshape(-1)
                break
        else:
            raise UserError(f"{what}: map file '{mp}' not found beside the pipeline")
        if labels.size != n:
            raise UserError(f"{what}: map '{mp}' has {labels.size} entries for {n} cells")
        m = labels == int(sel.get("label"))
    elif "all_except" in sel:
        names = sel["all_except"]
        names = [names] if isinstance(names, str) else names
        m[:] = True
        for name in names:
            m &= ~population_mask(tree, name, base_dir, xy)
    else:
        raise UserError(f"{what}: names no cells (all, index_range, x_cells/y_cells, cells, map+label)")
    return m

def population_mask(tree, name, base_dir, xy=None):
    """Boolean mask of the cells of population NAME of the pipeline tree."""
    pops = tree.get("populations") or {}
    if name not in pops:
        raise UserError(f"population '{name}' is not declared under populations:")
    return select_mask(tree, pops[name], base_dir, f"populations.{name}", xy)

def stimulus_cells(tree, s, base_dir, xy=None):
    """Boolean mask of the cells a stimulus s reaches: its region, its population, both (their
    intersection), or all."""
    nx, ny = tissue_shape(tree)
    m = np.ones(nx * ny, bool)
    if "region" in s:
        m &= select_mask(tree, s["region"], base_dir, f"stimulus {s.get('name')}.region", xy)
    if "population" in s:   # with a region: the population's cells inside it, as the core does
        m &= population_mask(tree, s["population"], base_dir, xy)
    return m


def stimuli(f, xy):
    """{name: {"cells": index array, "pulse_start_ms": array}} of an old
    output file, from its pipeline; {} when it carries none. xy: the cell
    centres (um). A stimulus whose cells cannot be evaluated is left out."""
    tree, base = pipeline_of_output(f)
    if tree is None:
        return {}
    out = {}
    for k, s in enumerate(tree.get("stimuli") or []):
        if not isinstance(s, dict):
            continue
        try:
            cells = stimulus_cells(tree, s, base, xy)
        except (UserError, OSError, ValueError):
            continue
        name = str(s.get("name", k))
        out[name if name not in out else f"{name}#{k}"] = {"cells": np.nonzero(cells)[0],
                                      "pulse_start_ms": np.asarray(stimulus_pulses(s), float)}
    return out


def populations(f, xy):
    """{name: index array} of the populations of an old output file."""
    tree, base = pipeline_of_output(f)
    if tree is None:
        return {}
    out = {}
    for name in tree.get("populations") or {}:
        try:
            out[name] = np.nonzero(population_mask(tree, name, base, xy))[0]
        except (UserError, OSError, ValueError):
            continue
    return out
