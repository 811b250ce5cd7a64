"""Matplotlib for the studies' figures: the ``figures`` dependency group, off-screen."""

from __future__ import annotations

import sys


def pyplot(study: str):
    """``matplotlib.pyplot`` on the Agg backend with the studies' sizes; without matplotlib,
    exit with one line saying how to install it (``study`` names the command)."""
    try:
        import matplotlib
    except ImportError:  # pragma: no cover - depends on the environment
        sys.exit(
            f"{study}: matplotlib is missing; install the `figures` dependency group "
            "(`uv sync --group figures`), or use --numbers"
        )
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    plt.rcParams.update({"figure.dpi": 110, "font.size": 9, "axes.titlesize": 9})
    return plt
