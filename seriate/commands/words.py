"""``seriate words``: the child's word learning (cross-situational, grounded in its attention).

- ``seriate words yu-smith [--conditions 2x2,3x3,4x4] [--subjects N] [--alternatives K]
  [--source camera|ground_truth] [--seed S] --out DIR``: Yu & Smith (2007) with N simulated
  subjects per condition; prints each condition's mean accuracy with its 95 % confidence interval
  beside the human value, writes ``trials.csv`` (every test trial), ``yu_smith.png`` and the
  first subject's child of each condition (``child-<condition>.json``); the last line is one JSON
  object.
- ``seriate words learn --stream FEATURES.npz --utterances FILE.json --child FILE``: the child
  (loaded from FILE if it exists) watches a recorded stream while hearing the utterances, and is
  saved back to FILE: a child grows over several episodes.
- ``seriate words show --child FILE``: each word with what it is bound to and how strongly.
"""

from __future__ import annotations

import csv
import json
import sys
from pathlib import Path

HELP = "word learning: Yu & Smith (2007) with the child, learn from a stream, show a child's lexicon"


def _parse_conditions(text: str) -> list[str]:
    return [c.strip() for c in text.split(",") if c.strip()]


def add_arguments(parser) -> None:
    sub = parser.add_subparsers(dest="words_command", metavar="ACTION", parser_class=type(parser))
    ys = sub.add_parser("yu-smith", help="Yu & Smith (2007): 2x2, 3x3, 4x4 cross-situational learning")
    ys.add_argument("--conditions", default="2x2,3x3,4x4", help="comma-separated conditions (2x2,3x3,4x4)")
    ys.add_argument("--subjects", "-N", type=int, default=50, help="simulated subjects per condition")
    ys.add_argument("--alternatives", "-K", type=int, default=4, help="choices per test trial (4 in the original)")
    ys.add_argument("--source", choices=("camera", "ground_truth"), default="ground_truth",
                    help="the child's frames: its eye camera on a PyBullet table, or ground truth (fast)")
    ys.add_argument("--seed", type=int, default=0, help="seed of the subjects (objects, words, trial orders)")
    ys.add_argument("--out", required=True, metavar="DIR", help="folder for trials.csv, the chart and the children")
    ys.add_argument("--config", default=None, metavar="FILE",
                    help="TOML configuration: the child's [words] and [model] sections (default: the defaults)")
    le = sub.add_parser("learn", help="the child watches a recorded stream while hearing utterances")
    le.add_argument("--stream", required=True, metavar="FEATURES.npz", help="a stream of seriate record")
    le.add_argument("--utterances", required=True, metavar="FILE.json",
                    help='JSON list of {"t": seconds, "words": ["look", "the", "red", "cup"]}')
    le.add_argument("--child", required=True, metavar="FILE", help="the child's learned state (read if it exists, written)")
    le.add_argument("--config", default=None, metavar="FILE",
                    help="TOML configuration: the child's [words] and [model] sections (default: the defaults)")
    sh = sub.add_parser("show", help="a child's lexicon: each word, what it is bound to, how strongly")
    sh.add_argument("--child", required=True, metavar="FILE", help="a child file written by yu-smith or learn")


def run(args) -> int:
    cmd = getattr(args, "words_command", None)
    if cmd == "yu-smith":
        return _yu_smith(args)
    if cmd == "learn":
        return _learn(args)
    if cmd == "show":
        return _show(args)
    print("seriate words: choose an action: yu-smith, learn or show (seriate words --help)", file=sys.stderr)
    return 2


def _yu_smith(args) -> int:
    from ..words.errors import WordsError
    from ..words.yu_smith import CONDITIONS, HUMAN, check_request, run_condition

    from ..config import load_config

    conditions = _parse_conditions(args.conditions)
    check_request(conditions, args.alternatives, args.subjects, 18)
    cfg = load_config(args.config)  # the child's defaults: the [words] and [model] sections
    out = Path(args.out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise WordsError(f"cannot create --out {str(out)!r}: {exc.strerror}") from None
    K, N = args.alternatives, args.subjects
    results, summary = [], {}
    print(f"Yu & Smith (2007) with the child: {N} subjects per condition, {K} alternatives "
          f"(chance {1 / K:.2f}), source {args.source}, seed {args.seed}")
    print(f"{'condition':<10} {'accuracy':>8}  {'95% CI':<17} {'human (4AFC)':>12}")
    csv_path = out / "trials.csv"
    with csv_path.open("w", newline="") as fh:
        writer = None
        for c in conditions:
            r = run_condition(c, N, K, args.seed, source=args.source, words_cfg=cfg.words, model_cfg=cfg.model,
                              camera_cfg=cfg.camera)
            results.append(r)
            s = summary[c] = r.summary()
            human = f"{HUMAN[c]:.2f}" if K == 4 else "-"
            print(f"{c:<10} {s['accuracy']:>8.3f}  [{s['ci95'][0]:.3f}, {s['ci95'][1]:.3f}]  {human:>12}", flush=True)
            if writer is None:
                writer = csv.DictWriter(fh, fieldnames=list(r.rows[0]))
                writer.writeheader()
            writer.writerows(r.rows)
            fh.flush()
            r.child(0).save(out / f"child-{c}.json")
    _chart(out / "yu_smith.png", summary, K, HUMAN)
    result = {"conditions": summary, "alternatives": K, "subjects": N}
    (out / "summary.json").write_text(json.dumps({**result, "source": args.source, "seed": args.seed}, indent=1))
    print(json.dumps(result))
    return 0


def _chart(path: Path, summary: dict, K: int, human: dict) -> None:
    try:
        import matplotlib

        matplotlib.use("Agg")
        from matplotlib.figure import Figure
    except ImportError:
        print("(matplotlib is not installed: no chart; pip install -e '.[plots]')")
        return
    conds = list(summary)
    fig = Figure(figsize=(5, 3.4))
    ax = fig.add_subplot()
    acc = [summary[c]["accuracy"] for c in conds]
    err = [[a - summary[c]["ci95"][0] for a, c in zip(acc, conds)], [summary[c]["ci95"][1] - a for a, c in zip(acc, conds)]]
    x = range(len(conds))
    ax.bar([i - 0.2 for i in x], acc, 0.4, yerr=err, capsize=3, label="child (model)")
    if K == 4:
        ax.bar([i + 0.2 for i in x], [human[c] for c in conds], 0.4, label="human (Yu & Smith 2007)")
    ax.axhline(1.0 / K, color="grey", ls="--", lw=1, label=f"chance ({1 / K:.2f})")
    ax.set_xticks(list(x), conds)
    ax.set_ylim(0, 1)
    ax.set_ylabel(f"proportion correct ({K}AFC)")
    ax.legend(fontsize=7, loc="upper right")
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def _learn(args) -> int:
    from ..config import load_config
    from ..vision.stream import load_stream
    from ..words.child import listen_and_watch, load_utterances
    from ..words.learner import WordLearner

    cfg = load_config(args.config)  # the child's defaults: the [words] and [model] sections
    utterances = load_utterances(args.utterances)
    frames = load_stream(args.stream)
    path = Path(args.child)
    learner = WordLearner.load(path, cfg.words) if path.exists() else None
    learner = listen_and_watch(frames, utterances, learner, model_cfg=cfg.model, words_cfg=cfg.words)
    learner.save(path)
    print(f"child saved to {path}: {len(learner.words)} words, {len(learner.object_ids)} objects")
    return 0


def _show(args) -> int:
    from ..config import load_config
    from ..words.learner import WordLearner

    learner = WordLearner.load(args.child, load_config().words)
    print(f"{args.child}: {len(learner.words)} words, {len(learner.object_ids)} objects")
    print(f"{'word':<12} {'strength':>8} {'share':>6}  {'bound to (OR units)':<40} "
          f"{'selectivity colour/size/shape':<30}")
    for e in learner.lexicon():
        objs = ", ".join(f"{o['object']} {o['association']:.3f}" for o in e["objects"]) or "-"
        sel = "/".join(f"{e['features'][f]['selectivity']:.2f}" for f in ("colour", "size", "shape"))
        print(f"{e['word']:<12} {e['strength']:>8.3f} {e['share']:>6.2f}  {objs:<40} {sel:<30}")
    return 0
