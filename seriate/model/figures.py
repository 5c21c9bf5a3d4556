"""The paper's Figures 3 and 4 from what the model recorded, written as PNG files (matplotlib Agg).

- :func:`attention_figure` (Figure 3): for the objects that competed for the focus, the
  saliency output V^SA-O (the focus) against the activation of the inhibitory unit V^I over time;
  ticks where the caretaker's gaze points at the object (V^T = 1) are marked with arrows.
- :func:`structure_figure` (Figure 4): the cell assemblies from left to right in order of
  construction, visible ones at the bottom, hidden ones above, and their precedence links, the
  darker the stronger.

Figures are drawn on a bare :class:`matplotlib.figure.Figure` with the Agg canvas: no pyplot, no
display, no global backend state.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .errors import ModelError
from .structure import LearnedStructure


def _figure(width: float, height: float):
    """A matplotlib Figure on the Agg canvas (no pyplot, no display); shared by the figures of
    the model and of the imitation."""
    try:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
    except ImportError:
        raise ModelError("the figures need matplotlib: pip install 'seriate[plots]'") from None
    fig = Figure(figsize=(width, height), dpi=100)
    FigureCanvasAgg(fig)
    return fig


def _save(fig, path: str | Path) -> Path:
    p = Path(path)
    try:
        p.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(p)
    except OSError as exc:
        raise ModelError(f"cannot write the figure {str(p)!r}: {exc.strerror}") from None
    return p


def competitors(structure: LearnedStructure, k: int = 3, t_range: tuple[float, float] | None = None) -> list[int]:
    """The k objects that held the focus most (within ``t_range`` [s])."""
    tr = structure.trace
    sel = _window(tr["t"], t_range)
    share = tr["V_SA_O"][sel].sum(axis=0)
    order = np.argsort(-share, kind="stable")
    return [int(i) for i in order[:k] if share[i] > 0]


def _window(t: np.ndarray, t_range: tuple[float, float] | None) -> np.ndarray:
    if t_range is None:
        return np.ones(len(t), bool)
    return (t >= t_range[0]) & (t <= t_range[1])


def attention_figure(structure: LearnedStructure, path: str | Path, objects: list[int] | None = None,
                     t_range: tuple[float, float] | None = None, title: str = "") -> Path:
    """Figure 3: saliency output against inhibition, one panel per competing object."""
    tr = structure.trace
    if not tr or len(tr.get("t", ())) == 0:
        raise ModelError("the structure has no trace: observe the stream with record=True")
    objects = objects if objects is not None else competitors(structure, 3, t_range)
    sel = _window(tr["t"], t_range)
    t = tr["t"][sel]
    fig = _figure(9.0, 1.8 * max(1, len(objects)) + 0.6)
    axes = fig.subplots(max(1, len(objects)), 1, sharex=True, squeeze=False)[:, 0]
    for ax, i in zip(axes, objects):
        ax.fill_between(t, 0, tr["V_SA_O"][sel, i], step="post", color="0.75", label="saliency output SA-O")
        ax.plot(t, tr["V_I"][sel, i], color="k", lw=1.2, label="inhibition I")
        gazed = t[tr["V_T"][sel, i] > 0]
        if gazed.size:
            marks = gazed[:: max(1, gazed.size // 12)]
            ax.plot(marks, np.full(marks.size, 1.12), "v", color="k", ms=5, label="gaze")
        ax.set_ylim(0, 1.25)
        ax.set_ylabel(structure.object_ids[i].replace("caretaker.", ""), fontsize=8)
    axes[0].legend(loc="upper right", fontsize=7, ncol=3)
    axes[-1].set_xlabel("time [s]")
    fig.suptitle(title or "Saliency output vs. inhibition (Figure 3)", fontsize=10)
    return _save(fig, path)


def _short(structure: LearnedStructure, i: int) -> str:
    names = [structure.object_ids[k].replace("caretaker.", "").replace("_hand", "") for k in
             np.flatnonzero(structure.members[i])]
    return f"{structure.kinds[i]}\n" + "+".join(names)


def structure_figure(structure: LearnedStructure, path: str | Path, min_weight: float = 0.02) -> Path:
    """Figure 4: CAs in order of construction with their precedence links by darkness.

    Links weaker than ``min_weight`` times the strongest are not drawn."""
    m = len(structure)
    if m == 0:
        raise ModelError("the structure has no cell assemblies to draw")
    x = np.arange(m, dtype=float)
    y = np.where(structure.visible, 0.0, 1.0 + (np.arange(m) % 2) * 0.35)
    fig = _figure(max(8.0, 0.55 * m + 1.5), 4.2)
    ax = fig.add_subplot(1, 1, 1)
    W = np.clip(structure.W_P, 0.0, None)
    top = W.max() if W.size and W.max() > 0 else 1.0
    js, is_ = np.nonzero(W > min_weight * top)
    for j, i in sorted(zip(js, is_), key=lambda p: W[p[0], p[1]]):
        s = W[j, i] / top
        ax.annotate("", xy=(x[i], y[i]), xytext=(x[j], y[j]),
                    arrowprops=dict(arrowstyle="-|>", color=str(round(0.9 - 0.9 * s, 3)), lw=0.5 + 1.5 * s,
                                    shrinkA=9, shrinkB=9, connectionstyle="arc3,rad=0.15"))
    ax.scatter(x[structure.visible], y[structure.visible], s=160, c="white", edgecolors="k", zorder=3)
    ax.scatter(x[~structure.visible], y[~structure.visible], s=160, c="0.6", edgecolors="k", zorder=3)
    for i in range(m):
        ax.text(x[i], y[i] - 0.2 if structure.visible[i] else y[i] + 0.17, _short(structure, i),
                ha="center", va="top" if structure.visible[i] else "bottom", fontsize=6)
    ax.set_xlim(-0.8, m - 0.2)
    ax.set_ylim(-0.7, 2.0)
    ax.set_yticks([0.0, 1.15], ["visible", "hidden"])
    ax.set_xlabel("cell assemblies in order of construction")
    ax.set_title("CA structure and precedence weights (Figure 4; darker = stronger)", fontsize=10)
    return _save(fig, path)


def write_figures(structure: LearnedStructure, run_dir: str | Path) -> list[Path]:
    """Figures 3 and 4 into ``run_dir``: fig3_attention.png, fig4_structure.png."""
    d = Path(run_dir)
    return [attention_figure(structure, d / "fig3_attention.png"), structure_figure(structure, d / "fig4_structure.png")]
