"""Figures of a sweep, drawn from ``results.csv`` alone (so ``seriate sweep --report`` redraws them).

- ``strategies_<axis>.png``: the shares of pairing, pot and subassembly among the combining acts
  along each axis with two or more values (the other axes pooled), Wilson 95 % intervals;
- ``criteria_<axis>.png``: the shares of choices fitting proximity, contiguity and size, likewise;
- ``completion_<a>_<b>.png``: the share of complete seriations as a heatmap over each pair of
  axes with two or more values (the others pooled), each cell annotated with its share, its
  95 % interval and its number of episodes.
"""

from __future__ import annotations

import itertools
import re
from pathlib import Path

from ..analysis import CRITERIA, METHODS
from .results import _truthy, wilson


def _order(values: list[str]) -> list[str]:
    def key(v):
        try:
            return (0, float(v), "")
        except ValueError:
            return (1, 0.0, v)
    return sorted(set(values), key=key)


def _safe(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", name)


def _shares(rows: list[dict], axis: str, keys: tuple[str, ...]):
    xs = _order([r[axis] for r in rows])
    out = {k: [] for k in keys}
    for x in xs:
        rs = [r for r in rows if r[axis] == x and r.get("outcome") == "ok"]
        acts = sum(int(r["acts"] or 0) for r in rs)
        for k in keys:
            c = sum(int(r[k] or 0) for r in rs)
            lo, hi = wilson(c, acts)
            out[k].append((c / acts if acts else float("nan"), lo, hi))
    return xs, out


def write_figures(folder: str | Path, axis_names: list[str], rows: list[dict]) -> list[Path]:
    """Draw every figure into ``folder``; return their paths (none without matplotlib)."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return []
    folder = Path(folder)
    varied = [a for a in axis_names if len(set(r[a] for r in rows)) > 1]
    written: list[Path] = []
    for a in varied:
        for kind, keys, what in (("strategies", METHODS, "share of combining acts"),
                                 ("criteria", CRITERIA, "share of choices")):
            xs, sh = _shares(rows, a, keys)
            fig, ax = plt.subplots(figsize=(6, 4))
            pos = list(range(len(xs)))
            for j, k in enumerate(keys):
                dx = (j - 1) * 0.08
                m = [s[0] for s in sh[k]]
                err = [[max(0.0, s[0] - s[1]) if s[1] == s[1] else 0.0 for s in sh[k]],
                       [max(0.0, s[2] - s[0]) if s[2] == s[2] else 0.0 for s in sh[k]]]
                ax.errorbar([p + dx for p in pos], m, yerr=err, marker="o", capsize=3, label=k)
            ax.set_xticks(pos, xs)
            ax.set_xlabel(a)
            ax.set_ylabel(what)
            ax.set_ylim(-0.02, 1.02)
            ax.set_title(f"{kind} along {a} (95 % CI)")
            ax.legend()
            fig.tight_layout()
            p = folder / f"{kind}_{_safe(a)}.png"
            fig.savefig(p, dpi=100)
            plt.close(fig)
            written.append(p)
    for a, b in itertools.combinations(varied, 2):
        xa, xb = _order([r[a] for r in rows]), _order([r[b] for r in rows])
        grid = [[float("nan")] * len(xa) for _ in xb]
        fig, ax = plt.subplots(figsize=(1.6 * len(xa) + 2, 1.0 * len(xb) + 1.6))
        for i, vb in enumerate(xb):
            for j, va in enumerate(xa):
                rs = [r for r in rows if r[a] == va and r[b] == vb and r.get("outcome") == "ok"]
                k = sum(_truthy(r["complete"]) for r in rs)
                if rs:
                    grid[i][j] = k / len(rs)
                    lo, hi = wilson(k, len(rs))
                    ax.text(j, i, f"{k / len(rs):.2f}\n[{lo:.2f}, {hi:.2f}]\nn={len(rs)}", ha="center",
                            va="center", fontsize=8, color="black" if grid[i][j] > 0.5 else "white")
        im = ax.imshow(grid, vmin=0.0, vmax=1.0, cmap="viridis", origin="lower", aspect="auto")
        ax.set_xticks(range(len(xa)), xa)
        ax.set_yticks(range(len(xb)), xb)
        ax.set_xlabel(a)
        ax.set_ylabel(b)
        ax.set_title("complete seriation (share of episodes, 95 % CI)")
        fig.colorbar(im, ax=ax)
        fig.tight_layout()
        p = folder / f"completion_{_safe(a)}_{_safe(b)}.png"
        fig.savefig(p, dpi=100)
        plt.close(fig)
        written.append(p)
    return written
