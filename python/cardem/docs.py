"""Writing generated text into docs/: the part of a Markdown page between a
begin and an end marker comment (the tables the studies regenerate)."""
import re

from ._cli import UserError


def replace_between(path, begin, end, text):
    """Put text between the markers begin and end of the file at path
    (markers kept, text outside them kept); UserError when one is missing."""
    doc = open(path).read()
    if begin not in doc or end not in doc:
        raise UserError("markers %s ... %s missing in %s" % (begin, end, path))
    doc = re.sub(re.escape(begin) + ".*?" + re.escape(end),
                 lambda m: begin + "\n" + text + end, doc, flags=re.S)
    open(path, "w").write(doc)
