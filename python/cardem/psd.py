"""Power spectra and dominant frequencies of recorded series, by the
GSL-backed `cardem-psd` tool (docs/analysis.md, "Dominant frequency"): the
mean removed, a Hann window, zero padding, the peak above fmin_hz
interpolated. This module runs it and reads its JSON and CSV; it is the
package's one PSD path.

    from cardem import psd
    r = psd.spectra("out/run.h5", probes=["1"], from_ms=1000)
    r["peaks"]["probe 1/Vm"]     # (DF in Hz, peak PSD in mV^2/Hz)
"""
import csv
import json
import os
import re
import subprocess
import tempfile

import numpy as np

from ._bin import find_binary
from .cli import UserError


def spectra(path, field="Vm", probes=(), cells=(), from_ms=None, to_ms=None, pad=None, fmin_hz=None,
            fmax_hz=None, exe=None, option="--psd-bin"):
    """cardem-psd on the output file at path: field (e.g. "Vm") of the given
    probe labels and/or snapshot cells (none: every probe recording it),
    over from_ms..to_ms (ms), zero-padding factor pad, peak search from
    fmin_hz to fmax_hz (Hz). exe: the cardem-psd to run (default: see
    cardem._bin.find_binary; option: its name in messages). Returns {"doc": cardem-psd's JSON document
    (per series DF_Hz, CL_Hz, cycles, ...), "spectra": {series: (f_Hz,
    psd)}, "peaks": {series: (DF_Hz, peak_psd)}}; psd in unit^2/Hz."""
    exe = find_binary("cardem-psd", exe, option)
    cmd = [exe, path, "--json", "--field", field]
    for lb in probes:
        cmd += ["--probe", str(lb)]
    for c in cells:
        cmd += ["--cell", str(c)]
    for opt, v in (("--from-ms", from_ms), ("--to-ms", to_ms), ("--pad", pad), ("--fmin-hz", fmin_hz),
                   ("--fmax-hz", fmax_hz)):
        if v is not None:
            cmd += [opt, f"{v:.17g}"]
    with tempfile.TemporaryDirectory(prefix="cardem_psd_") as tmp:
        out_csv = os.path.join(tmp, "psd.csv")
        try:
            p = subprocess.run(cmd + ["--csv", out_csv], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        except OSError as e:
            raise UserError(f"{exe}: cannot run ({e.strerror})")
        if p.returncode != 0:
            line = next((s for s in p.stderr.splitlines() if s.strip()), f"exit status {p.returncode}")
            raise UserError(line if line.startswith("cardem-psd") else f"cardem-psd: {line}")
        try:
            doc = json.loads(p.stdout)
        except ValueError:
            raise UserError(f"{exe}: did not print JSON (is it cardem-psd?)")
        peaks, spec = {}, {}
        with open(out_csv, newline="") as fh:
            for row in csv.reader(fh):
                if not row:
                    continue
                if row[0].startswith("#"):
                    m = re.match(r"# (.*): DF_Hz (\S+) peak_psd (\S+)\s*$", ",".join(row))
                    if m:
                        peaks[m.group(1)] = (float(m.group(2)), float(m.group(3)))
                    continue
                if row[0] == "series":
                    continue
                spec.setdefault(row[0], ([], []))
                spec[row[0]][0].append(float(row[1]))
                spec[row[0]][1].append(float(row[2]))
    return {"doc": doc, "spectra": {k: (np.array(fr), np.array(ps)) for k, (fr, ps) in spec.items()},
            "peaks": peaks}


def dominant_frequency(path, probe, field="Vm", **kw):
    """DF (Hz) of one probe's field: the peak of its spectrum (see
    spectra(); keyword arguments as there). NaN when it has no peak."""
    doc = spectra(path, field, probes=[probe], **kw)["doc"]
    s = doc["series"]
    if not s:
        raise UserError(f"{path}: probe '{probe}' has no series of {field}")
    df = s[0].get("DF_Hz")
    return float("nan") if df is None else float(df)
