"""cardem.xdmf — an XDMF 3 sidecar so that ParaView opens a cardem run.

    python3 -m cardem.xdmf OUT.h5                 # writes OUT.xmf next to OUT.h5
    python3 -m cardem.xdmf OUT.h5 -o view/OUT.xmf # elsewhere (the HDF5 path is made relative to it)

It references, without copying, one grid per snapshot time: one vertex per
cell at /tissue/x_um, y_um (or the moving /fields/x, y), every snapshot
field as a node attribute. docs/analysis.md, "ParaView".
"""
import os
import xml.etree.ElementTree as ET

import numpy as np

from .cli import Parser, UserError, cli
from .io import open_h5, snapshot_fields


def number_type(d):
    """(NumberType, Precision) of an HDF5 dataset."""
    k, size = d.dtype.kind, d.dtype.itemsize
    if k == "f":
        return "Float", str(size)
    if k in "iu":
        return ("UInt" if k == "u" else "Int"), str(size)
    raise UserError(f"{d.file.filename}: {d.name} has type {d.dtype}, not a number")


def hdf_item(parent, d, ref):
    """A DataItem of the whole dataset d (file reference ref:/path)."""
    nt, prec = number_type(d)
    e = ET.SubElement(parent, "DataItem", Format="HDF", NumberType=nt, Precision=prec,
                      Dimensions=" ".join(str(s) for s in d.shape))
    e.text = f"{ref}:{d.name}"
    return e


def row_item(parent, d, ref, k):
    """The row k of the 2-D dataset d as a HyperSlab DataItem of n values."""
    n = d.shape[1]
    e = ET.SubElement(parent, "DataItem", ItemType="HyperSlab", Dimensions=str(n), Type="HyperSlab")
    sel = ET.SubElement(e, "DataItem", Dimensions="3 2", Format="XML", NumberType="Int")
    sel.text = f"{k} 0 1 1 1 {n}"          # start, stride, count
    hdf_item(e, d, ref)
    return e


def static_datasets(f, n):
    """(name, dataset) of the per-cell 1-D datasets of /tissue and /analysis."""
    out = []

    def visit(path, obj):
        if hasattr(obj, "shape") and obj.ndim == 1 and obj.shape[0] == n and obj.dtype.kind in "fiu":
            out.append((path, obj))
    for g in ("tissue", "analysis"):
        if g in f:
            f[g].visititems(lambda p, o, g=g: visit(f"{g}/{p}", o))
    skip = {"tissue/x_um", "tissue/y_um"}
    return [(p.split("/", 1)[1], d) for p, d in sorted(out) if p not in skip]


def build(path, out):
    """The XDMF tree of the output file path for a sidecar written to out."""
    ref = os.path.relpath(os.path.abspath(path), os.path.dirname(os.path.abspath(out)))
    with open_h5(path) as f:
        for k in ("tissue/x_um", "tissue/y_um"):
            if k not in f:
                raise UserError(f"{path}: no /{k}; not a cardem output")
        x, y = f["tissue/x_um"], f["tissue/y_um"]
        n = x.shape[0]
        if x.ndim != 1 or y.shape != x.shape or n == 0:
            raise UserError(f"{path}: /tissue/x_um and /tissue/y_um differ in shape or are empty")
        names = snapshot_fields(f)
        times = np.asarray(f["fields/time_ms"][:], float) if "fields/time_ms" in f else np.zeros(0)
        fields = []
        for name in names:
            d = f["fields"][name]
            if d.ndim != 2 or d.shape != (times.size, n):
                raise UserError(f"{path}: /fields/{name} has shape {d.shape}, expected ({times.size}, {n})")
            number_type(d)
            fields.append((name, d))
        moving = "x" in names and "y" in names
        root = ET.Element("Xdmf", Version="3.0")
        root.set("xmlns:xi", "http://www.w3.org/2001/XInclude")
        dom = ET.SubElement(root, "Domain")
        static = static_datasets(f, n)

        def grid(parent, name, k):
            g = ET.SubElement(parent, "Grid", Name=name, GridType="Uniform")
            if k is not None:
                ET.SubElement(g, "Time", Value=f"{times[k]:.17g}")
            ET.SubElement(g, "Topology", TopologyType="Polyvertex", NumberOfElements=str(n), NodesPerElement="1")
            geo = ET.SubElement(g, "Geometry", GeometryType="X_Y")
            if moving and k is not None:
                row_item(geo, f["fields/x"], ref, k)
                row_item(geo, f["fields/y"], ref, k)
            else:
                hdf_item(geo, x, ref)
                hdf_item(geo, y, ref)
            if k is not None:
                for fname, d in fields:
                    a = ET.SubElement(g, "Attribute", Name=fname, AttributeType="Scalar", Center="Node")
                    row_item(a, d, ref, k)
            for sname, d in static:
                a = ET.SubElement(g, "Attribute", Name=sname, AttributeType="Scalar", Center="Node")
                hdf_item(a, d, ref)
        if times.size:
            coll = ET.SubElement(dom, "Grid", Name="cells", GridType="Collection", CollectionType="Temporal")
            for k in range(times.size):
                grid(coll, f"t={times[k]:g} ms", k)
        else:
            grid(dom, "cells", None)
    ET.indent(root, space=" ")
    return root, {"cells": n, "snapshots": int(times.size), "fields": [nm for nm, _ in fields],
                  "static": [nm for nm, _ in static], "moving": moving}


def write(path, out=None):
    """Write the XDMF sidecar of the output at path (to out, default PATH.xmf beside it); returns (out, info)."""
    out = out or os.path.splitext(path)[0] + ".xmf"
    root, info = build(path, out)
    d = os.path.dirname(os.path.abspath(out))
    if not os.path.isdir(d):
        raise UserError(f"{out}: directory {d} does not exist")
    try:
        with open(out, "w") as fh:
            fh.write('<?xml version="1.0" ?>\n<!DOCTYPE Xdmf SYSTEM "Xdmf.dtd" []>\n')
            fh.write(ET.tostring(root, encoding="unicode"))
            fh.write("\n")
    except OSError as e:
        raise UserError(f"{out}: {e.strerror}")
    return out, info


def main(argv):
    """The command python3 -m cardem.xdmf: exit status."""
    ap = Parser(description=__doc__.split("\n\n")[0], formatter_class=Parser.raw, epilog=__doc__)
    ap.add_argument("file", help="cardem output (.h5)")
    ap.add_argument("-o", "--output", help="the XDMF file (default: OUT.xmf next to OUT.h5)")
    a = ap.parse_args(argv)
    out, info = write(a.file, a.output)
    geo = "moving (/fields/x, /fields/y)" if info["moving"] else "fixed (/tissue/x_um, y_um)"
    print(f"{out}: {info['snapshots']} snapshot{'s' if info['snapshots'] != 1 else ''} of {info['cells']} cells, "
          f"geometry {geo}; fields {', '.join(info['fields']) or 'none'}; per-cell "
          f"{', '.join(info['static']) or 'none'}")
    return 0


if __name__ == "__main__":
    cli(main, "cardem.xdmf")
