"""matplotlib without a display (Agg), and the one figure-save helper."""
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from .cli import UserError  # noqa: E402


def save(fig, path, dpi=150):
    """Write fig to path (PNG at dpi) and close it; returns path. UserError
    when the directory does not exist."""
    d = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(d):
        raise UserError(f"{path}: directory {d} does not exist")
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path


def unit_label(name, unit):
    """Axis label "name (unit)"; "(dimensionless)" for unit "1"."""
    if unit in ("", None):
        return name
    return f"{name} (dimensionless)" if unit == "1" else f"{name} ({unit})"
