"""The command-line plumbing of the package's tools (python3 -m cardem.X).

Library code raises UserError (bad input of the user's: a file, an
option); only a tool's main(), run through cli(), turns it into one line on
stderr and exit status 2.
"""
import argparse
import json
import math
import os
import sys

import numpy as np


class UserError(Exception):
    """Bad input: reported by cli() as one line, exit status 2."""


class Parser(argparse.ArgumentParser):
    """argparse with a one-line error (UserError, so exit 2, no usage block)."""

    raw = argparse.RawDescriptionHelpFormatter

    def error(self, message):
        """Raise UserError instead of printing the usage block."""
        raise UserError(f"{message} (see --help)")


def cli(main, prog=None):
    """Run main(argv) and turn UserError into one line on stderr + exit 2.

    The only place of the package that calls sys.exit."""
    prog = prog or os.path.basename(sys.argv[0])
    try:
        rc = main(sys.argv[1:])
    except UserError as e:
        print(f"{prog}: {e}", file=sys.stderr)
        sys.exit(2)
    except KeyboardInterrupt:
        print(f"{prog}: interrupted", file=sys.stderr)
        sys.exit(130)
    except BrokenPipeError:
        sys.exit(1)
    sys.exit(rc or 0)


def json_clean(v):
    """NaN and infinities as null, so that --json output is strict JSON."""
    if isinstance(v, dict):
        return {k: json_clean(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [json_clean(x) for x in v]
    if isinstance(v, np.generic):
        v = v.item()
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


def write_json(path, doc):
    """doc (json_clean'ed) to path, atomically: a reader sees the old file or the new, never half of one."""
    with open(path + ".tmp", "w") as fh:
        json.dump(json_clean(doc), fh, indent=1)
    os.replace(path + ".tmp", path)


def read_json(path):
    """The JSON document at path, or None when there is none; UserError when it cannot be read."""
    if not os.path.exists(path):
        return None
    try:
        with open(path) as fh:
            return json.load(fh)
    except (OSError, ValueError) as e:
        raise UserError(f"{path}: unreadable record ({e}); delete it to redo what it records")


def fmt(v, nd=4):
    """v with nd significant digits; 'nan' for None or NaN."""
    return "nan" if v is None or (isinstance(v, float) and math.isnan(v)) else f"{v:.{nd}g}"
