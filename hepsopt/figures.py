"""The figures' common ground: matplotlib without a display, saving and closing, the look every hepsopt figure
shares (km/h, kW and degrees at this edge only)."""

from __future__ import annotations

import warnings
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
with warnings.catch_warnings():
    # pyplot's import tries the 3-D projection and warns on any failure of it; hepsopt draws no 3-D axes, and
    # the warning (seen once on a loaded machine, in the figure process) would break a CLI's one-line error
    warnings.filterwarnings("ignore", message="Unable to import Axes3D", category=UserWarning)
    import matplotlib.pyplot as plt  # noqa: E402

from .outdir import save_figure  # noqa: E402

__all__ = ["decorate", "plt", "save", "warm_up"]


def save(fig: plt.Figure, path: Path, layout: bool = True) -> Path:
    """Save ``fig`` to ``path`` (tight layout unless ``layout`` is False) and close it, also on a failed write."""
    if layout:
        fig.tight_layout()
    try:
        save_figure(fig, path)
    finally:
        plt.close(fig)
    return path


def warm_up() -> None:
    """Draw a small figure with every font size the solution figures use into memory: the first figure
    a process draws otherwise pays for loading the fonts and the renderer (about 0.1 s)."""
    import io

    fig, ax = plt.subplots(figsize=(3, 2))
    ax.plot([0.0, 1.0], [0.0, 1.0], label="warm-up")
    ax.set(xlabel="t (s)", ylabel="speed (km/h)", title="warm-up")
    ax.legend(fontsize=7)
    fig.suptitle("warm-up")
    ax.text(0.5, 0.5, "8", fontsize=8)
    fig.savefig(io.BytesIO(), format="png", dpi=110)
    plt.close(fig)


def decorate(*axes: plt.Axes, fontsize: int = 8, ncol: int = 1, loc: str = "best") -> None:
    """Light grid and a legend on each axis."""
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=fontsize, ncol=ncol, loc=loc)

