#!/usr/bin/python3
"""A study in its quick mode: studies/STUDY.py ARGS... run from the source
tree must exit 0, write every FILE (non-empty) into OUTDIR (made afresh),
and leave docs/ and the paced states out/states/ as they were (every
file's bytes hashed before and after).
Usage: test_quick.py SOURCE_DIR STUDY OUTDIR FILE[,FILE...] ARGS..."""
import hashlib
import os
import shutil
import subprocess
import sys

src, study, outdir, files, *args = sys.argv[1:]


def docs_state():
    h = {}
    for d, _, names in [w for top in ("docs", os.path.join("out", "states")) for w in os.walk(os.path.join(src, top))]:
        for n in names:
            p = os.path.join(d, n)
            h[p] = hashlib.sha1(open(p, "rb").read()).hexdigest()
    return h


shutil.rmtree(outdir, ignore_errors=True)
os.makedirs(outdir)
before = docs_state()
r = subprocess.run(["/usr/bin/python3", os.path.join(src, "studies", study + ".py"), *args], cwd=src,
                   capture_output=True, text=True)
tail = "\n".join((r.stdout + r.stderr).strip().splitlines()[-15:])
assert r.returncode == 0, f"{study} {' '.join(args)}: exit {r.returncode}\n{tail}"
missing = [f for f in files.split(",") if not os.path.getsize(os.path.join(outdir, f)) > 0] \
    if all(os.path.exists(os.path.join(outdir, f)) for f in files.split(",")) else files.split(",")
assert not missing, f"{study}: {missing} not written in {outdir}\n{tail}"
changed = sorted(p for p, v in docs_state().items() if before.get(p) != v)
assert not changed, f"{study} --quick changed {changed}"
print(tail + f"\nok: {study} quick mode wrote {files} into {outdir}, docs/ and out/states/ untouched")
