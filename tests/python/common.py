"""Helpers of the package's tool tests. Most calls run a tool's main() in
this process (importing numpy, h5py and matplotlib once keeps the suite
fast); sub() runs it as a command (python3 -m cardem.TOOL, or a study's
file), for exit status and the one-line error. The package comes from
PYTHONPATH (build/python, set by ctest)."""
import contextlib
import importlib
import importlib.util
import io
import os
import subprocess
import sys
import tempfile

from cardem import UserError

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
STUDIES = os.path.join(ROOT, "studies")
PY = "/usr/bin/python3"
sys.dont_write_bytecode = True


def module(tool):
    """cardem.TOOL, or the study studies/TOOL.py when TOOL ends in .py."""
    if tool.endswith(".py"):
        name = "study_" + tool[:-3]
        if name not in sys.modules:
            spec = importlib.util.spec_from_file_location(name, os.path.join(STUDIES, tool))
            m = importlib.util.module_from_spec(spec)
            sys.modules[name] = m
            spec.loader.exec_module(m)
        return sys.modules[name]
    return importlib.import_module("cardem." + tool)


def call(tool, *args):
    """(exit status, stdout) of main(args) in this process; UserError -> 2."""
    out = io.StringIO()
    try:
        with contextlib.redirect_stdout(out):
            rc = module(tool).main([str(a) for a in args]) or 0
    except UserError as e:
        return 2, out.getvalue(), str(e)
    return rc, out.getvalue(), ""


def ok(tool, *args):
    rc, out, err = call(tool, *args)
    assert rc == 0, f"{tool} {args}: exit {rc}: {err}"
    return out


def bad(tool, *args, want=()):
    """A user error of one line containing every string of want."""
    rc, _, err = call(tool, *args)
    assert rc == 2 and err and "\n" not in err, f"{tool} {args}: exit {rc}, error {err!r}"
    for w in want:
        assert w in err, f"{tool} {args}: {w!r} not in {err!r}"
    return err


def command(tool):
    """The command line of a tool (cardem.TOOL) or a study (TOOL.py)."""
    return [PY, os.path.join(STUDIES, tool)] if tool.endswith(".py") else [PY, "-m", "cardem." + tool]


def sub(tool, *args):
    env = dict(os.environ, PYTHONDONTWRITEBYTECODE="1")
    return subprocess.run([*command(tool), *map(str, args)], stdout=subprocess.PIPE,
                          stderr=subprocess.PIPE, text=True, env=env)


def bad_sub(tool, *args, want=()):
    """As a command: exit 2, exactly one line on stderr, no traceback."""
    p = sub(tool, *args)
    lines = p.stderr.strip().splitlines()
    assert p.returncode == 2, f"{tool} {args}: exit {p.returncode}, stderr {p.stderr!r}"
    assert len(lines) == 1 and "Traceback" not in p.stderr, f"{tool} {args}: not one line: {p.stderr!r}"
    for w in want:
        assert w in lines[0], f"{tool} {args}: {w!r} not in {lines[0]!r}"
    return lines[0]


def workdir():
    return tempfile.mkdtemp(prefix="cardem_py_test_")
