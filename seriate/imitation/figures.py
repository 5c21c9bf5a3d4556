"""The analogue of the paper's Figure 5 and a short animation from the child's camera.

- :func:`timeline_figure`: the activity (eq. 16) of each goal's nodes (shape, grasp, carry,
  nest) over the imitation, one row per goal, with the child's actions marked where they were
  commanded, in the paper's wording.
- :func:`camera_animation`: an animated GIF of what the child's eye rendered while it imitated,
  with the simulated time and the outline of the object it attended (the saliency winner, eq. 6).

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


def label_levels(times: list[float], lengths: list[int], span: float, width_chars: float) -> list[int]:
    """Rows for labels that start at ``times`` and are ``lengths`` characters long on an axis of
    ``span`` seconds that holds ``width_chars`` characters: each label takes the lowest row in
    which it does not run into an earlier one (so that no two labels overlap)."""
    per_char = span / max(1.0, width_chars)
    ends: list[float] = []  # per row: where its last label ends [s]
    rows = []
    for t, n in zip(times, lengths):
        row = next((r for r, e in enumerate(ends) if e < t), len(ends))
        if row == len(ends):
            ends.append(0.0)
        ends[row] = t + (n + 2) * per_char
        rows.append(row)
    return rows


def timeline_figure(log: list[dict], goals: list, path: str | Path, title: str = "") -> Path:
    """Figure 5 analogue from ``Retrieval.log`` (per tick: t, V (goals x 4), command words): one
    panel per goal with the activity of its nodes, and a strip above with the commands."""
    if not log:
        raise SeriateError("no retrieval ticks were recorded: nothing to draw")
    t = np.array([e["t"] for e in log])
    V = np.stack([e["V"] for e in log])  # (T, goals, 4)
    k = V.shape[1]
    cmds = [(e["t"], e["command"]) for e in log if e["command"]]
    span = float(t[-1] - t[0]) or 1.0
    width = 10.0
    rows = label_levels([c[0] - t[0] for c in cmds], [len(c[1]) for c in cmds], span, width * 72 / 7 * 0.82 / 0.62)
    n_rows = max(rows, default=-1) + 1
    strip = 0.25 + 0.16 * n_rows  # [inch]
    title = textwrap.fill(title or "cell-assembly activations during imitation and the actions taken (cf. Figure 5)",
                          TITLE_WIDTH)
    head = 0.2 + 0.15 * (title.count("\n") + 1)
    fig = _figure(width, head + strip + 1.05 * k + 0.6)
    fig.set_layout_engine("constrained")
    axes = fig.subplots(k + 1, 1, sharex=True, squeeze=False,
                        gridspec_kw={"height_ratios": [strip] + [1.05] * k})[:, 0]
    top, axes = axes[0], axes[1:]
    for (tc, words), r in zip(cmds, rows):
        top.plot([tc, tc], [0, n_rows - r - 0.15], color="0.6", lw=0.6, ls=":")
        top.text(tc, n_rows - r - 0.5, " " + words, fontsize=7, ha="left", va="center")
    top.set_ylim(0, max(1, n_rows))
    top.set_yticks([])
    top.set_ylabel("actions", fontsize=7)
    for side in ("top", "right", "left"):
        top.spines[side].set_visible(False)
    colours = ("tab:orange", "tab:blue", "tab:green", "tab:red")
    for g, ax in enumerate(axes):
        for node, (name, col) in enumerate(zip(CHAIN, colours)):
            ax.plot(t, V[:, g, node], color=col, lw=1.2, label=name)
        label = goals[g].describe() if g < len(goals) else f"goal {g}"
        ax.set_ylabel(f"goal {g + 1}\n" + textwrap.fill(label.replace("+", "+ "), 16).replace("+ ", "+"),
                      fontsize=6)
        ax.set_ylim(-0.05, 1.1)
        ax.tick_params(labelsize=7)
        for tc, _ in cmds:
            ax.axvline(tc, color="0.6", lw=0.6, ls=":")
    axes[0].legend(fontsize=7, loc="lower right", ncol=4)
    axes[-1].set_xlabel("time while imitating [s]")
    fig.supylabel("activity $V_i$ of each goal's nodes (eq. 16)", fontsize=8)
    fig.suptitle(title, fontsize=8)
    return _save(fig, path)


def outline(mask: np.ndarray) -> np.ndarray:
    """The boundary pixels of a (H, W) bool mask: in the mask, with a 4-neighbour outside it."""
    m = np.asarray(mask, bool)
    inner = m.copy()
    inner[1:, :] &= m[:-1, :]
    inner[:-1, :] &= m[1:, :]
    inner[:, 1:] &= m[:, :-1]
    inner[:, :-1] &= m[:, 1:]
    inner[0, :] = inner[-1, :] = inner[:, 0] = inner[:, -1] = False
    return m & ~inner


OUTLINE_RGB = (255, 255, 255)  # the attended object's outline in the animation (on a dark ring,
OUTLINE_DARK = (0, 0, 0)  # visible on any cup colour)
ANIMATION_SCALE = 3  # the eye's pixels are drawn 3 x 3 in the animation


def annotate_image(image: np.ndarray, t: float | None = None, mask: np.ndarray | None = None,
                   scale: int = ANIMATION_SCALE) -> np.ndarray:
    """An eye image (H, W, 3 or 4) enlarged ``scale`` times, with the outline of ``mask`` (the
    attended object) and the simulated time ``t`` [s] written in the corner."""
    rgb = np.ascontiguousarray(np.asarray(image)[..., :3], dtype=np.uint8)
    big = np.repeat(np.repeat(rgb, scale, axis=0), scale, axis=1)
    if mask is not None and np.any(mask):
        m = np.repeat(np.repeat(np.asarray(mask, bool), scale, axis=0), scale, axis=1)
        grown = m.copy()  # one pixel outwards: a dark ring around the light outline
        grown[1:, :] |= m[:-1, :]
        grown[:-1, :] |= m[1:, :]
        grown[:, 1:] |= m[:, :-1]
        grown[:, :-1] |= m[:, 1:]
        big[outline(grown)] = OUTLINE_DARK
        big[outline(m)] = OUTLINE_RGB
    if t is not None:
        from PIL import Image, ImageDraw

        im = Image.fromarray(big)
        draw = ImageDraw.Draw(im)
        text = f"t = {t:.1f} s"
        box = draw.textbbox((4, 3), text)
        draw.rectangle((box[0] - 2, box[1] - 2, box[2] + 2, box[3] + 2), fill=(0, 0, 0))
        draw.text((4, 3), text, fill=(255, 255, 255))
        big = np.asarray(im)
    return big


def camera_animation(images: list[np.ndarray], path: str | Path, fps: float = 10.0,
                     times: list[float] | None = None, masks: list | None = None) -> Path:
    """An animated GIF of (H, W, 3 or 4) uint8 images, each with its simulated time ``times``
    [s] and the outline of the attended object ``masks`` ((H, W) bool or None) when given."""
    if not images:
        raise SeriateError("no camera images were kept: nothing to animate")
    try:
        from PIL import Image
    except ImportError:
        raise SeriateError("the animation needs Pillow (installed with matplotlib)") from None
    times = times if times is not None else [None] * len(images)
    masks = masks if masks is not None else [None] * len(images)
    frames = [Image.fromarray(annotate_image(im, t, m)) for im, t, m in zip(images, times, masks)]
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        frames[0].save(path, save_all=True, append_images=frames[1:], duration=int(1000 / fps), loop=0)
    except OSError as exc:
        raise SeriateError(f"cannot write {str(path)!r}: {exc.strerror}") from None
    return path
