"""Plots of a GPDM's fitted latent trajectories: one 3-D panel per class, one colour per clip."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def plot_latent_trajectories(
    trajectories: dict[str, list[np.ndarray]], out: str | Path, title: str = "", cols: int = 4
) -> Path:
    """`trajectories`: class name -> one (n_i, d) latent path per training clip (d >= 2; the first
    three dimensions are drawn). Each clip a colour, its first point a dot; writes a PNG."""
    names = list(trajectories)
    cols = max(1, min(cols, len(names)))
    rows = math.ceil(len(names) / cols)
    fig = plt.figure(figsize=(3.2 * cols, 3.0 * rows), dpi=100)
    cmap = plt.get_cmap("tab20")
    for k, name in enumerate(names):
        paths = trajectories[name]
        three = all(p.shape[1] >= 3 for p in paths)
        ax = fig.add_subplot(rows, cols, k + 1, projection="3d" if three else None)
        for i, p in enumerate(paths):
            colour = cmap(i % 20)
            if three:
                ax.plot(p[:, 0], p[:, 1], p[:, 2], color=colour, lw=1.0)
                ax.scatter(p[:1, 0], p[:1, 1], p[:1, 2], color=colour, s=8)
            else:
                ax.plot(p[:, 0], p[:, 1], color=colour, lw=1.0)
                ax.scatter(p[:1, 0], p[:1, 1], color=colour, s=8)
        ax.set_title(f"{name} ({len(paths)} clips)", fontsize=9)
        ax.tick_params(labelsize=6)
    if title:
        fig.suptitle(title, fontsize=11)
    fig.tight_layout()
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out)
    plt.close(fig)
    return out
