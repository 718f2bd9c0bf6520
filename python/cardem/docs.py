"""Writing generated text into docs/: the part of a Markdown page between a
begin and an end marker comment (the tables the studies regenerate)."""
import re

from .cli import UserError


def replace_between(path, begin, end, text):
    """Put text between the markers begin and end of the file at path
    (markers kept, text outside them kept); UserError when one is missing."""
    doc = open(path).read()
    if begin not in doc or end not in doc:
        raise UserError("markers %s ... %s missing in %s" % (begin, end, path))
    doc = re.sub(re.escape(begin) + ".*?" + re.escape(end),
                 lambda m: begin + "\n" + text + end, doc, flags=re.S)
    open(path, "w").write(doc)


def output_path(path, outdir=None):
    """Where a study writes the generated file path: path itself, or, given
    outdir (a study's --quick or --outdir), outdir/basename(path), a copy
    of path made first when path exists (so its markers are there)."""
    if not outdir:
        return path
    import os
    import shutil
    os.makedirs(outdir, exist_ok=True)
    out = os.path.join(outdir, os.path.basename(path))
    if os.path.exists(path) and not os.path.exists(out):
        shutil.copyfile(path, out)
    return out
