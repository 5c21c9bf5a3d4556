"""A sweep's results: ``results.csv`` (one row per episode), ``points.csv`` (one row per parameter
point, means with 95 % confidence intervals) and the table printed on stdout.

Per episode: every swept value, the seed, whether the child completed the seriation, its
combining acts by method (pairing, pot, subassembly) and each choice's criteria (proximity,
contiguity, size) as counts and as shares of its acts, each criterion's chance (the acts' summed
shares of the possible choices that fit it, ``seriate.analysis.chance``), the wall time and the error. An episode
whose task raised (``outcome`` "exception") has no counts and is left out of the means.

Per point: completion as a share of episodes with its Wilson 95 % interval; method and criterion
shares pooled over the point's combining acts with the Wilson interval over acts (acts of one
episode are not independent, so these intervals are on the narrow side); each criterion's lift
(observed / chance) with a bootstrap 95 % interval over episodes; mean acts and wall time
with Student's t 95 % interval over episodes.
"""

from __future__ import annotations

import csv
import io
import math
import os
from pathlib import Path

from ..analysis import CRITERIA, METHODS, lift

RESULTS_FILE = "results.csv"
POINTS_FILE = "points.csv"
EPISODE_COLUMNS = ("seed", "outcome", "complete", "acts", *METHODS, *CRITERIA,
                   *(f"{c}_share" for c in CRITERIA), *(f"chance_{c}" for c in CRITERIA), "demo_ok", "simulated_time", "wall_time",
                   "error", "actions", "structure", "key")
TIMING_COLUMNS = ("wall_time",)  # differ between runs; everything else is deterministic

# Student's t, two-sided 95 %, by degrees of freedom (1 .. 30); 1.96 beyond
_T95 = (12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160,
        2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056,
        2.052, 2.048, 2.045, 2.042)


def wilson(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """Wilson score 95 % interval of a share k/n ((nan, nan) when n = 0)."""
    if n <= 0:
        return math.nan, math.nan
    p = k / n
    d = 1 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return max(0.0, c - h), min(1.0, c + h)


def mean_ci(xs: list[float]) -> tuple[float, float, float]:
    """Mean and Student's t 95 % interval (the interval is nan for fewer than two values)."""
    n = len(xs)
    if n == 0:
        return math.nan, math.nan, math.nan
    m = sum(xs) / n
    if n < 2:
        return m, math.nan, math.nan
    sd = math.sqrt(sum((x - m) ** 2 for x in xs) / (n - 1))
    t = _T95[n - 2] if n - 1 <= len(_T95) else 1.96
    h = t * sd / math.sqrt(n)
    return m, m - h, m + h


def _truthy(v) -> bool:
    return str(v).strip().lower() in ("1", "true", "yes")


def episode_row(axis_names: list[str], data: dict) -> dict:
    """The results.csv row of one result file's data."""
    row = data.get("row") or {}
    point = dict((a, v) for a, v in data.get("point", []))
    out = {a: point.get(a, "") for a in axis_names}
    ok = data.get("outcome") == "ok"
    acts = int(row.get("acts", 0) or 0) if ok else ""
    out.update(seed=data.get("seed", ""), outcome=data.get("outcome", ""),
               complete=bool(row.get("complete", False)) if ok else "", acts=acts)
    for k in (*METHODS, *CRITERIA):
        out[k] = int(row.get(k, 0) or 0) if ok else ""
    for c in CRITERIA:
        out[f"{c}_share"] = (round(out[c] / acts, 4) if acts else "") if ok else ""
    for c in CRITERIA:  # the acts' summed chance shares: lift = count / chance (analysis.chance)
        ch = row.get(f"chance_{c}", "")
        out[f"chance_{c}"] = round(float(ch), 4) if ok and ch not in ("", None) else ""
    out.update(demo_ok=row.get("demo_ok", "") if ok else "", simulated_time=row.get("simulated_time", ""),
               wall_time=data.get("wall_time", ""), error=data.get("error", ""),
               actions=row.get("actions", ""), structure=row.get("structure", ""), key=data.get("key", ""))
    return out


def _write_csv(path: Path, columns: list[str], rows: list[dict]) -> None:
    tmp = path.with_name(path.name + ".part")
    with tmp.open("w", newline="") as fh:
        w = csv.DictWriter(fh, columns, extrasaction="ignore")
        w.writeheader()
        w.writerows(rows)
    os.replace(tmp, path)


def write_results(folder: Path, axis_names: list[str], rows: list[dict]) -> Path:
    path = Path(folder) / RESULTS_FILE
    _write_csv(path, [*axis_names, *EPISODE_COLUMNS], rows)
    return path


def read_results(folder: Path) -> tuple[list[str], list[dict]]:
    """(axis names, rows) of a results.csv."""
    path = Path(folder) / RESULTS_FILE
    text = path.read_text()
    rows = list(csv.DictReader(io.StringIO(text)))
    header = text.splitlines()[0].split(",") if text else []
    axes = header[: header.index("seed")] if "seed" in header else []
    return axes, rows


def _fmt(x: float, nd: int = 2) -> str:
    return "" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.{nd}f}"


def point_rows(axis_names: list[str], rows: list[dict]) -> list[dict]:
    """One row per parameter point, in the order of the points' first episodes."""
    by: dict[tuple, list[dict]] = {}
    for r in rows:
        by.setdefault(tuple(str(r[a]) for a in axis_names), []).append(r)
    out = []
    for point, rs in by.items():
        good = [r for r in rs if r.get("outcome") == "ok"]
        n = len(good)
        done = sum(_truthy(r["complete"]) for r in good)
        acts = sum(int(r["acts"] or 0) for r in good)
        p = dict(zip(axis_names, point))
        lo, hi = wilson(done, n)
        p.update(episodes=len(rs), failed=len(rs) - n, errors=sum(1 for r in rs if r.get("error")),
                 complete=_fmt(done / n if n else math.nan, 4), complete_lo=_fmt(lo, 4), complete_hi=_fmt(hi, 4))
        m, mlo, mhi = mean_ci([float(r["acts"] or 0) for r in good])
        p.update(acts=_fmt(m, 3), acts_lo=_fmt(mlo, 3), acts_hi=_fmt(mhi, 3))
        for k in (*METHODS, *CRITERIA):
            c = sum(int(r[k] or 0) for r in good)
            lo, hi = wilson(c, acts)
            p.update({k: _fmt(c / acts if acts else math.nan, 4), f"{k}_lo": _fmt(lo, 4), f"{k}_hi": _fmt(hi, 4)})
        lifts = lift([r for r in good if all(r.get(f"chance_{c}") not in ("", None) for c in CRITERIA)])
        for c in CRITERIA:  # observed / chance, bootstrap 95 % interval over episodes
            lf = lifts[c]
            p.update({f"lift_{c}": _fmt(lf.lift, 3), f"lift_{c}_lo": _fmt(lf.lo, 3), f"lift_{c}_hi": _fmt(lf.hi, 3)})
        m, mlo, mhi = mean_ci([float(r["wall_time"]) for r in rs if r.get("wall_time") not in ("", None)])
        p.update(wall_time=_fmt(m, 2), wall_time_lo=_fmt(mlo, 2), wall_time_hi=_fmt(mhi, 2))
        out.append(p)
    return out


def point_columns(axis_names: list[str]) -> list[str]:
    cols = [*axis_names, "episodes", "failed", "errors", "complete", "complete_lo", "complete_hi",
            "acts", "acts_lo", "acts_hi"]
    for k in (*METHODS, *CRITERIA):
        cols += [k, f"{k}_lo", f"{k}_hi"]
    for c in CRITERIA:
        cols += [f"lift_{c}", f"lift_{c}_lo", f"lift_{c}_hi"]
    return cols + ["wall_time", "wall_time_lo", "wall_time_hi"]


def write_points(folder: Path, axis_names: list[str], points: list[dict]) -> Path:
    path = Path(folder) / POINTS_FILE
    _write_csv(path, point_columns(axis_names), points)
    return path


def _lift_cell(p: dict, c: str) -> str:
    v = p.get(f"lift_{c}") or ""
    return f"{v} [{p.get(f'lift_{c}_lo') or '-'}, {p.get(f'lift_{c}_hi') or '-'}]" if v else "-"


def table(axis_names: list[str], points: list[dict]) -> str:
    """One line per parameter point: episodes, completion [95 % CI], method and criterion shares."""
    heads = [*axis_names, "n", "err", "complete [95% CI]", "acts", *METHODS, *CRITERIA,
             *(f"lift {c} [95% CI]" for c in CRITERIA)]
    lines = []
    for p in points:
        ci = f"{p['complete'] or '-'} [{p['complete_lo'] or '-'}, {p['complete_hi'] or '-'}]"
        lines.append([*(str(p[a]) for a in axis_names), str(p["episodes"]), str(p["failed"]),
                      ci, p["acts"] or "-", *((p[k] or "-")[:4] for k in (*METHODS, *CRITERIA)),
                      *(_lift_cell(p, c) for c in CRITERIA)])
    widths = [max(len(h), *(len(r[i]) for r in lines)) if lines else len(h) for i, h in enumerate(heads)]
    fmt = lambda cells: "  ".join(c.rjust(w) if i >= len(axis_names) else c.ljust(w)  # noqa: E731
                                  for i, (c, w) in enumerate(zip(cells, widths)))
    out = [fmt(heads)] + [fmt(r) for r in lines]
    out.append("shares: of the point's combining acts (methods) and choices (criteria); lift: choices "
               "fitting the criterion over those expected by chance in the same world states (> 1: the "
               "criterion drives the choice); err: episodes whose task raised (left out of the means)")
    return "\n".join(out)
