"""Finding the built cardem binaries (cardem, cardem-psd)."""
import os
import shutil

from .cli import UserError

HERE = os.path.dirname(os.path.abspath(__file__))


def _runnable(p):
    return bool(p) and os.path.isfile(p) and os.access(p, os.X_OK)


def find_binary(name, given=None, option=None):
    """Path of the executable NAME ("cardem" or "cardem-psd"), looked for in
    this order: given (an explicit path, e.g. a command's option); the
    environment variable CARDEM_BIN (a directory holding NAME, or for
    "cardem" the file itself); beside the package in the build tree
    (build/python/cardem -> build/bin) or the install prefix
    (PREFIX/lib/python3/dist-packages/cardem -> PREFIX/bin); beside the
    cardem on PATH; PATH. UserError naming every place tried otherwise."""
    tried = []
    if given:
        if _runnable(given):
            return given
        raise UserError(f"{option + ' ' if option else ''}{given}: no such executable")
    env = os.environ.get("CARDEM_BIN")
    if env:
        cand = env if (name == "cardem" and os.path.isfile(env)) else os.path.join(env, name)
        if _runnable(cand):
            return cand
        tried.append(f"CARDEM_BIN ({cand})")
    real = os.path.realpath(HERE)
    for base in (HERE, real):
        for up in (os.path.join(base, "..", "..", "bin"), os.path.join(base, "..", "..", "..", "..", "bin")):
            cand = os.path.normpath(os.path.join(up, name))
            if _runnable(cand):
                return cand
            tried.append(cand)
    cardem = shutil.which("cardem")
    if cardem:
        cand = os.path.join(os.path.dirname(os.path.realpath(cardem)), name)
        if _runnable(cand):
            return cand
    on_path = shutil.which(name)
    if on_path:
        return on_path
    tried.append("PATH")
    hint = f"; give {option} PATH" if option else ""
    raise UserError(f"{name} not found (looked in {', '.join(dict.fromkeys(tried))}); build it "
                    f"(cmake --build build --target {name}), set CARDEM_BIN to its directory{hint}")
