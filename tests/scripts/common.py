#!/usr/bin/python3
"""Helpers of the script tests. Most calls run a script's main() in this
process (importing numpy, h5py and matplotlib once keeps the suite fast);
sub() runs it as a command, for exit status and the one-line error."""
import contextlib
import importlib
import io
import os
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
SCRIPTS = os.path.join(os.path.dirname(os.path.dirname(HERE)), "scripts")
PY = "/usr/bin/python3"
sys.dont_write_bytecode = True
sys.path.insert(0, HERE)
sys.path.insert(0, SCRIPTS)
from tissue_io import UserError  # noqa: E402


def module(script):
    return importlib.import_module(os.path.splitext(script)[0])


def call(script, *args):
    """(exit status, stdout) of main(args) in this process; UserError -> 2."""
    out = io.StringIO()
    try:
        with contextlib.redirect_stdout(out):
            rc = module(script).main([str(a) for a in args]) or 0
    except UserError as e:
        return 2, out.getvalue(), str(e)
    return rc, out.getvalue(), ""


def ok(script, *args):
    rc, out, err = call(script, *args)
    assert rc == 0, f"{script} {args}: exit {rc}: {err}"
    return out


def bad(script, *args, want=()):
    """A user error of one line containing every string of want."""
    rc, _, err = call(script, *args)
    assert rc == 2 and err and "\n" not in err, f"{script} {args}: exit {rc}, error {err!r}"
    for w in want:
        assert w in err, f"{script} {args}: {w!r} not in {err!r}"
    return err


def sub(script, *args):
    env = dict(os.environ, PYTHONDONTWRITEBYTECODE="1")
    return subprocess.run([PY, os.path.join(SCRIPTS, script), *map(str, args)], stdout=subprocess.PIPE,
                          stderr=subprocess.PIPE, text=True, env=env)


def bad_sub(script, *args, want=()):
    """As a command: exit 2, exactly one line on stderr, no traceback."""
    p = sub(script, *args)
    lines = p.stderr.strip().splitlines()
    assert p.returncode == 2, f"{script} {args}: exit {p.returncode}, stderr {p.stderr!r}"
    assert len(lines) == 1 and "Traceback" not in p.stderr, f"{script} {args}: not one line: {p.stderr!r}"
    for w in want:
        assert w in lines[0], f"{script} {args}: {w!r} not in {lines[0]!r}"
    return lines[0]


def workdir():
    return tempfile.mkdtemp(prefix="cardem_script_test_")
