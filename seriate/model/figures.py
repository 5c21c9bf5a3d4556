"""The paper's Figures 3 and 4 from what the model recorded, written as PNG files (matplotlib Agg).

- :func:`attention_figure` (Figure 3): for the objects that competed for the focus, the
  saliency output V^SA-O (the focus) against the activation of the inhibitory unit V^I over time;
  ticks where the caretaker's gaze points at the object (V^T = 1) are marked with arrows; the
  linguistic cue V^T_word (the heard words' reference, issue 16), where the trace has it, is
  drawn as a dashed line, and the time the words were heard (``trace["heard"]``) is shaded.
- :func:`structure_figure` (Figure 4): the cell assemblies from left to right in order of
  construction, visible ones at the bottom, hidden ones above, and their precedence links, the
  darker the stronger.

Figures are drawn on a bare :class:`matplotlib.figure.Figure` with the Agg canvas: no pyplot, no
display, no global backend state.
"""

from __future__ import annotations

import re
import textwrap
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


def object_name(structure: LearnedStructure, i: int) -> str:
    """An object's name as the figures show it: "cup3", "caretaker's left hand"."""
    robot, _, part = structure.object_ids[i].rpartition(".")
    if part.endswith("_hand"):
        return f"{robot}'s {part.replace('_hand', '')} hand" if robot else part.replace("_", " ")
    return part


def attention_figure(structure: LearnedStructure, path: str | Path, objects: list[int] | None = None,
                     t_range: tuple[float, float] | None = None, title: str = "") -> Path:
    """Figure 3: saliency output against inhibition, one panel per competing object (by default
    the 3 that held the focus longest; the title says of how many)."""
    tr = structure.trace
    if not tr or len(tr.get("t", ())) == 0:
        raise ModelError("the structure has no trace: observe the stream with record=True")
    ranked = competitors(structure, len(structure.object_ids), t_range)
    chosen = objects is not None
    objects = objects if chosen else ranked[:3]
    sel = _window(tr["t"], t_range)
    t = tr["t"][sel]
    share = tr["V_SA_O"][sel].mean(axis=0) if sel.any() else np.zeros(len(structure.object_ids))
    fig = _figure(9.0, 1.7 * max(1, len(objects)) + 1.0)
    fig.set_layout_engine("constrained")
    axes = fig.subplots(max(1, len(objects)), 1, sharex=True, squeeze=False)[:, 0]
    for ax, i in zip(axes, objects):
        ax.fill_between(t, 0, tr["V_SA_O"][sel, i], step="post", color="0.75", label="saliency output $V^{SA-O}$ (eq. 6)")
        ax.plot(t, tr["V_I"][sel, i], color="k", lw=1.2, label="inhibition $V^{I}$ (eq. 7)")
        gazed = t[tr["V_T"][sel, i] > 0]
        if gazed.size:
            marks = gazed[:: max(1, gazed.size // 12)]
            ax.plot(marks, np.full(marks.size, 1.12), "v", color="k", ms=5, label="caretaker's gaze on it ($V^T$ = 1)")
        V_word = tr.get("V_T_word") if hasattr(tr, "get") else None
        if V_word is not None and len(V_word) == len(tr["t"]) and np.any(V_word[sel, i] > 0):
            ax.plot(t, V_word[sel, i], "--", color="tab:red", lw=1.2, label="word cue $V^T_{word}$ (eqs. 4-5)")
        for k, (a, b) in enumerate(tr.get("heard", ()) if hasattr(tr, "get") else ()):
            ax.axvspan(a, b, color="tab:red", alpha=0.08, lw=0, label="words heard" if k == 0 else None)
        ax.set_ylim(0, 1.25)
        ax.set_yticks([0, 0.5, 1])
        ax.set_ylabel("activity", fontsize=8)
        ax.set_title(f"{object_name(structure, i)}: in focus {share[i]:.0%} of the time", fontsize=8, loc="left")
    handles = {}
    for ax in axes:
        for h, lab in zip(*ax.get_legend_handles_labels()):
            handles.setdefault(lab, h)
    if "words heard" in handles:  # the shading spans the panels: the legend goes below them
        fig.legend(handles.values(), handles.keys(), loc="outside lower center", fontsize=7, ncol=5)
    else:
        axes[0].legend(handles.values(), handles.keys(), loc="upper right", fontsize=7, ncol=3)
    axes[-1].set_xlabel("time while watching [s]")
    if not title:
        shown = "the objects chosen" if chosen else f"the {len(objects)} objects that held the focus longest"
        rest = [object_name(structure, i) for i in ranked if i not in objects]
        title = (f"Figure 3: saliency output vs. inhibition for {shown}, of {len(ranked)} that held it"
                 + (f"\n(not shown: {', '.join(rest)})" if rest else ""))
    fig.suptitle(title, fontsize=9)
    return _save(fig, path)


TARGET_KINDS = ("nest", "contact")  # target states (as seriate.model.retrieval reads them)
STEP_STARTS = ("shape", "grasp")  # the CAs with which a new step begins after a target state
LABEL_WIDTH = 14  # [characters] per line of a CA's label in Figure 4


def member_label(names: list[str]) -> str:
    """Members of a CA in a few characters: "R c0-3" for the caretaker's right hand with cups
    0 to 3 (hands L / R, the child's "child L" / "child R"; cups by number, runs as ranges)."""
    hands, cups, other = [], [], []
    for name in names:
        robot, _, part = name.rpartition(".")
        m = re.fullmatch(r"cup(\d+)", part)
        if m and not robot:
            cups.append(int(m.group(1)))
        elif part.endswith("_hand"):
            side = part[0].upper()
            hands.append(side if robot in ("", "caretaker") else f"{robot} {side}")
        else:
            other.append(part)
    runs: list[str] = []
    for c in sorted(cups):
        if runs and runs[-1][1] == c - 1:
            runs[-1] = (runs[-1][0], c)
        else:
            runs.append((c, c))
    cup_text = ",".join(f"{a}" if a == b else f"{a}-{b}" for a, b in runs)
    parts = hands + ([f"c{cup_text}"] if cups else []) + other
    return " ".join(parts)


def ca_label(structure: LearnedStructure, i: int) -> str:
    """A CA's label for Figure 4: its kind and its members (:func:`member_label`), wrapped."""
    names = [structure.object_ids[k] for k in np.flatnonzero(structure.members[i])]
    return textwrap.fill(f"{structure.kinds[i]} {member_label(names)}", LABEL_WIDTH)


def step_columns(structure: LearnedStructure) -> list[list[int]]:
    """The CAs grouped for Figure 4: first the visible CAs (first parsing), then one group per
    demonstrated step in order of construction, each ending with its target state (a nest or
    contact CA; a step begins with the first shape or grasp CA after one); CAs after the last
    target state form a last group."""
    columns: list[list[int]] = [[i for i in range(len(structure)) if structure.visible[i]]]
    cur: list[int] = []
    last_target = -1  # position in ``cur`` of the last target state
    for i in range(len(structure)):
        if structure.visible[i]:
            continue
        kind = structure.kinds[i]
        if kind in STEP_STARTS and last_target >= 0:
            columns.append(cur[: last_target + 1])
            cur, last_target = cur[last_target + 1:], -1
        cur.append(i)
        if kind in TARGET_KINDS:
            last_target = len(cur) - 1
    if last_target >= 0:
        columns.append(cur[: last_target + 1])
        cur = cur[last_target + 1:]
    columns.append(cur)
    return [c for c in columns if c]


def structure_figure(structure: LearnedStructure, path: str | Path, min_weight: float = 0.1) -> Path:
    """Figure 4: the CAs laid out by step (one column per demonstrated step, in order of
    construction from the top, the target state at its foot; the visible CAs first) with their
    precedence links by darkness; links backwards in construction order in red.

    Links weaker than ``min_weight`` times the strongest are not drawn."""
    m = len(structure)
    if m == 0:
        raise ModelError("the structure has no cell assemblies to draw")
    cols = step_columns(structure)
    rows = max(len(c) for c in cols)
    col_w, row_h = 1.45, 0.42  # [inch]
    fig = _figure(max(6.0, col_w * len(cols) + 0.4), 1.5 + row_h * rows)
    ax = fig.add_axes((0.01, 0.02, 0.98, 1.0 - 1.0 / (1.5 + row_h * rows)))
    x, y = np.zeros(m), np.zeros(m)
    for c, members in enumerate(cols):
        for r, i in enumerate(members):
            x[i], y[i] = c, -r
    W = np.clip(structure.W_P, 0.0, None)
    top = W.max() if W.size and W.max() > 0 else 1.0
    js, is_ = np.nonzero(W > min_weight * top)
    for j, i in sorted(zip(js, is_), key=lambda p: W[p[0], p[1]]):
        s = W[j, i] / top
        back = structure.created_t[j] > structure.created_t[i] or (structure.created_t[j] == structure.created_t[i] and j > i)
        shade = 0.85 - 0.85 * s
        colour = (1.0, shade, shade) if back else (shade, shade, shade)
        same_col = x[i] == x[j]
        rad = (0.5 if back else -0.5) if same_col else (0.08 if back else -0.08)
        ax.annotate("", xy=(x[i], y[i]), xytext=(x[j], y[j]),
                    arrowprops=dict(arrowstyle="-|>", color=colour, lw=0.4 + 1.4 * s, shrinkA=7, shrinkB=7,
                                    connectionstyle=f"arc3,rad={rad}"), zorder=1 + s)
    target = np.array([k in TARGET_KINDS for k in structure.kinds])
    for i in range(m):
        face = "white" if structure.visible[i] else ("0.25" if target[i] else "0.88")
        ax.text(x[i], y[i], ca_label(structure, i), ha="center", va="center", fontsize=7,
                color="white" if target[i] else "black", zorder=5,
                bbox=dict(boxstyle="round,pad=0.25", fc=face, ec="k", lw=0.6))
    for c, members in enumerate(cols):
        if c == 0 and structure.visible[members[0]]:
            head = "seen first\n(visible CAs)"
        else:
            k = c if structure.visible[cols[0][0]] else c + 1
            ends = target[members[-1]]
            head = (f"step {k}\nt = {structure.created_t[members[0]]:.1f}-{structure.created_t[members[-1]]:.1f} s"
                    if ends else f"after step {k - 1}\n(no target state)")
        ax.text(c, 0.75, head, ha="center", va="bottom", fontsize=8, fontweight="bold")
    ax.set_xlim(-0.55, len(cols) - 0.45)
    ax.set_ylim(-rows + 0.4, 1.5)
    ax.axis("off")
    fig.suptitle("Figure 4: cell assemblies by demonstrated step (top to bottom in order of construction; "
                 "dark box = target state)\nprecedence links: darker = stronger, red = backwards in time; "
                 f"links under {min_weight:.0%} of the strongest not drawn. L / R: the caretaker's hands, "
                 "c0-3: cups 0 to 3", fontsize=8, y=0.995)
    return _save(fig, path)


def write_figures(structure: LearnedStructure, run_dir: str | Path) -> list[Path]:
    """Figures 3 and 4 into ``run_dir``: fig3_attention.png, fig4_structure.png."""
    d = Path(run_dir)
    return [attention_figure(structure, d / "fig3_attention.png"), structure_figure(structure, d / "fig4_structure.png")]
