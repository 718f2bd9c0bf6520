#!/usr/bin/python3
"""The worked example of docs/analysis.md, as the doc has it: its `cardem run`
command (the ```sh block of "A worked example", with build/bin/cardem and
pipelines/ taken from the build and the source tree) makes the run in
WORKDIR, then the ```python block between the example markers runs there,
and what it prints must be the doc's "prints" block, line for line.
Usage: test_guide_example.py CARDEM WORKDIR SOURCE_DIR"""
import os
import re
import shlex
import subprocess
import sys

cardem, work, src = sys.argv[1:4]
os.makedirs(work, exist_ok=True)
doc = open(os.path.join(src, "docs", "analysis.md")).read()
sec = doc[doc.index("## A worked example"):]
sh = re.search(r"```sh\n(.*?)```", sec, re.S).group(1).replace("\\\n", " ")
code = re.search(r"<!-- example:begin -->\n```python\n(.*?)```\n<!-- example:end -->", sec, re.S).group(1)
want = re.search(r"<!-- example:end -->\s*prints\s*```\n(.*?)```", sec, re.S).group(1)
args = shlex.split(sh)
assert args[:2] == ["build/bin/cardem", "run"], args[:2]
args = [cardem, "run", os.path.join(src, args[2])] + args[3:] + ["--quiet"]
out = os.path.join(work, "example.h5")
if os.path.exists(out):
    os.unlink(out)
r = subprocess.run(args, cwd=work, capture_output=True, text=True)
assert r.returncode == 0, r.stderr
r = subprocess.run(["/usr/bin/python3", "-c", code], cwd=work, capture_output=True, text=True)
assert r.returncode == 0, r.stderr
assert r.stdout == want, f"the example prints\n{r.stdout}\nthe doc says\n{want}"
print(r.stdout + "ok: the worked example of docs/analysis.md runs and prints what the doc says")
