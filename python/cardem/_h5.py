"""Opening an output file and reading an attribute as a plain value."""
import os

import numpy as np

from .cli import UserError


def open_h5(path):
    """The HDF5 file at path, read-only (h5py.File); UserError when it is
    missing or not HDF5. The file of a run that was killed keeps HDF5's
    single-writer flag (docs/output-format.md): it is opened in swmr mode."""
    import h5py
    if not os.path.exists(path):
        raise UserError(f"{path}: no such file")
    try:
        return h5py.File(path, "r")
    except OSError as plain:
        try:
            return h5py.File(path, "r", swmr=True)
        except OSError:
            raise UserError(f"{path}: not an HDF5 file ({plain})")


def attr(obj, name, default=None):
    """Attribute name of an h5py object as str / int / float (bytes decoded,
    one-element arrays unwrapped); default when absent."""
    v = obj.attrs.get(name, default)
    if isinstance(v, bytes):
        v = v.decode()
    if isinstance(v, np.ndarray) and v.size == 1:
        v = v.reshape(-1)[0]
    if isinstance(v, np.generic):
        v = v.item()
    return v
