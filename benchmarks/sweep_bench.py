"""Parallel efficiency of `seriate sweep` on Dask: the same 8 short episodes with 1 and 2 workers.

The 8 episodes are 2-cup ground-truth episodes (multiple constraint satisfaction, seeds
SEED..SEED+7, one task each), run through the sweep's own machinery (``run_sweep``: task per
demonstration group, result files written atomically, results.csv collected) on an embedded
LocalCluster of 1 and then of 2 worker processes, each cluster started and warmed up (every
worker imports seriate and runs one untimed 2-cup episode) before it is timed. Throughput =
episodes / wall time; ``ratio`` = parallel efficiency = throughput with 2 workers /
(2 x throughput with 1 worker), target >= 0.9 on a 2-core machine.

Scheduler overhead per task: 200 empty tasks with explicit keys through the same kind of
cluster (submit -> result, ms per task), and, for the episodes, the 1-worker wall time less the
sum of the tasks' own episode times, per task; both against the episode's own mean time.

    python benchmarks/sweep_bench.py [--seed 100] [--episodes 8]

Last line: one JSON object with ratio and target.
"""

from __future__ import annotations

import argparse
import io
import json
import os
import sys
import tempfile
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")


def _warm(i: int) -> float:
    """One untimed 2-cup episode in the worker: the imports and first-use costs."""
    from seriate.config import load_config
    from seriate.sweep.tasks import real_episode

    t0 = time.perf_counter()
    real_episode(load_config(None, {"world.n_cups": 2, "camera.source": "ground_truth"}), "mcs", 999, False, {})
    return time.perf_counter() - t0


def _noop(i: int) -> int:
    return i


def run_with(workers: int, plan, folder: str) -> dict:
    from distributed import Client

    from seriate.sweep.runner import local_cluster, run_sweep

    cluster = local_cluster(workers)
    try:
        with Client(cluster) as client:
            client.wait_for_workers(workers)
            addrs = list(client.scheduler_info()["workers"])
            client.gather([client.submit(_warm, i, workers=[a], key=f"warm-{workers}-{i}", pure=False)
                           for i, a in enumerate(addrs)])  # every worker, in parallel
            t0 = time.perf_counter()
            n = 200
            futs = [client.submit(_noop, i, key=f"noop-{workers}-{i}", pure=False) for i in range(n)]
            client.gather(futs)
            overhead_ms = (time.perf_counter() - t0) / n * 1e3
            t0 = time.perf_counter()
            rows = run_sweep(plan, folder, episode_fn=None, stream=io.StringIO(), client=client)
            wall = time.perf_counter() - t0
    finally:
        cluster.close()
    bad = [r["error"] for r in rows if r["outcome"] != "ok"]
    if bad:
        raise SystemExit(f"episodes failed: {bad}")
    own = [float(r["wall_time"]) for r in rows]
    return {"workers": workers, "episodes": len(rows), "wall_s": round(wall, 2),
            "throughput_per_min": round(60 * len(rows) / wall, 3), "episode_mean_s": round(sum(own) / len(own), 3),
            "noop_task_ms": round(overhead_ms, 2),
            "per_task_overhead_ms": round((wall - sum(own)) / len(rows) * 1e3, 1) if workers == 1 else None,
            "rows": [{k: r[k] for k in ("seed", "complete", "acts", "structure")} for r in rows]}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=100, help="first seed (default 100)")
    ap.add_argument("--episodes", type=int, default=8)
    args = ap.parse_args(argv)
    from seriate.quiet import quiet_import_pybullet

    quiet_import_pybullet()
    from seriate.sweep.spec import build_plan

    plan = build_plan([("retrieval_model", ["mcs"])], list(range(args.seed, args.seed + args.episodes)),
                      settings={"cups": 2, "source": "ground_truth"})
    load0 = os.getloadavg()[0]
    with tempfile.TemporaryDirectory() as tmp:
        one = run_with(1, plan, os.path.join(tmp, "one"))
        two = run_with(2, plan, os.path.join(tmp, "two"))
    load1 = os.getloadavg()[0]
    same = one.pop("rows") == two.pop("rows")
    ratio = two["throughput_per_min"] / (2 * one["throughput_per_min"])
    print(f"{'workers':>8}{'episodes':>9}{'wall s':>9}{'episodes/min':>13}{'episode s':>10}{'no-op task ms':>14}")
    for r in (one, two):
        print(f"{r['workers']:>8}{r['episodes']:>9}{r['wall_s']:>9.2f}{r['throughput_per_min']:>13.3f}"
              f"{r['episode_mean_s']:>10.2f}{r['noop_task_ms']:>14.2f}")
    print(f"scheduler overhead per episode task (1 worker: wall - sum of episode times) "
          f"{one['per_task_overhead_ms']} ms against {one['episode_mean_s'] * 1e3:.0f} ms per episode; "
          f"results identical with 1 and 2 workers: {same}; load average {load0:.2f} -> {load1:.2f}")
    print(json.dumps({"benchmark": "sweep_bench", "one": one, "two": two, "identical": same,
                      "load": [round(load0, 2), round(load1, 2)], "cores": os.cpu_count(),
                      "ratio": round(ratio, 3), "target": 0.9}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
