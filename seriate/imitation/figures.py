"""The analogue of the paper's Figure 5 and a short animation from the child's camera.

- :func:`timeline_figure`: the activity (eq. 16) of each goal's nodes (shape, grasp, carry,
  nest) over the imitation, one row per goal, with the child's actions marked where they were
  commanded, in the paper's wording.
- :func:`camera_animation`: an animated GIF of what the child's eye rendered while it imitated.

Both draw on a bare matplotlib Figure with the Agg canvas (no pyplot, no display).
"""

from __future__ import annotations

import textwrap
from pathlib import Path

import numpy as np

from ..errors import SeriateError
from ..model.figures import _figure, _save
from ..model.retrieval import CHAIN

TITLE_WIDTH = 130  # [characters] per line of the timeline's title (the child's actions)




def timeline_figure(log: list[dict], goals: list, path: str | Path, title: str = "") -> Path:
    """Figure 5 analogue from ``Retrieval.log`` (per tick: t, V (goals x 4), command words)."""
    if not log:
        raise SeriateError("no retrieval ticks were recorded: nothing to draw")
    t = np.array([e["t"] for e in log])
    V = np.stack([e["V"] for e in log])  # (T, goals, 4)
    k = V.shape[1]
    fig = _figure(10, 1.2 + 1.3 * k)
    axes = [fig.add_subplot(k, 1, i + 1) for i in range(k)]
    colours = ("tab:orange", "tab:blue", "tab:green", "tab:red")
    for g, ax in enumerate(axes):
        for node, (name, col) in enumerate(zip(CHAIN, colours)):
            ax.plot(t, V[:, g, node], color=col, lw=1.2, label=name)
        label = goals[g].describe() if g < len(goals) else f"goal {g}"
        ax.set_ylabel(f"goal {g + 1}\n" + textwrap.fill(label.replace("+", "+ "), 16).replace("+ ", "+"),
                      fontsize=6)
        ax.set_ylim(-0.05, 1.1)
        ax.tick_params(labelsize=7)
        for e in log:
            if e["command"]:
                ax.axvline(e["t"], color="0.6", lw=0.6, ls=":")
    for e in log:
        if e["command"]:
            axes[0].annotate(e["command"], (e["t"], 1.08), fontsize=6, rotation=30, ha="left", va="bottom",
                             annotation_clip=False)
    axes[0].legend(fontsize=7, loc="lower right", ncol=4)
    axes[-1].set_xlabel("time [s]")
    title = textwrap.fill(title or "cell-assembly activations during imitation and the actions taken (cf. Figure 5)",
                          TITLE_WIDTH)
    fig.suptitle(title, fontsize=8, y=0.995)
    fig.tight_layout(rect=(0, 0, 1, 0.93 - 0.025 * title.count("\n")))
    return _save(fig, path)


def camera_animation(images: list[np.ndarray], path: str | Path, fps: float = 10.0) -> Path:
    """An animated GIF of (H, W, 3 or 4) uint8 images."""
    if not images:
        raise SeriateError("no camera images were kept: nothing to animate")
    try:
        from PIL import Image
    except ImportError:
        raise SeriateError("the animation needs Pillow (installed with matplotlib)") from None
    frames = [Image.fromarray(np.ascontiguousarray(im[..., :3])) for im in images]
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        frames[0].save(path, save_all=True, append_images=frames[1:], duration=int(1000 / fps), loop=0)
    except OSError as exc:
        raise SeriateError(f"cannot write {str(path)!r}: {exc.strerror}") from None
    return path
