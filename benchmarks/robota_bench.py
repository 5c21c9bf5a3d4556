"""Robota link: command-and-state cycles per second over a pseudo-terminal, against the wire time.

One cycle is what a control loop does each tick: ``RobotaDriver.command(q)`` (SET_GOALS, whose
reply carries the state) - encode, flush, write, wait for and check the reply, decode. The
emulator runs as its own process (``seriate robota-emulator``), as a device would, and a second
row runs it in a thread of the benchmark's process. The floor is the time the same bytes take on
a 1 Mbaud 8N1 line (10 bits a byte), with no processing at either end.

    python benchmarks/robota_bench.py [--seconds 3]

Prints a table, then one JSON line: cycles_per_s (the emulator process), ratio (our cycle time
over the wire time), target (cycles per second).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time

import numpy as np

from seriate.paths import calibration_dir
from seriate.robota_driver import protocol as P
from seriate.robota_driver.config import RobotaConfig
from seriate.robota_driver.driver import RobotaDriver
from seriate.robota_driver.emulator import RobotaEmulator
from seriate.robota_driver.pty_server import PtyServer

TARGET = 500.0  # [cycles/s]
BAUD = 1_000_000  # [bit/s]
BITS_PER_BYTE = 10  # 8N1: start bit, 8 data bits, stop bit


def wire_bytes(n_joints: int = 5) -> int:
    """Bytes on the line for one cycle: leading delimiter + SET_GOALS frame, and the state reply."""
    req = 1 + len(P.encode_frame(P.Frame(0, P.Command.SET_GOALS, P.pack_goals([2048] * n_joints, 1000))))
    state = P.RawState((2048,) * n_joints, 0x1F, 0, 0, P.Counters())
    rep = len(P.encode_frame(P.Frame(0, P.Command.SET_GOALS | P.REPLY_BIT, b"\x00" + P.pack_state(state))))
    return req + rep


def measure(port: str, seconds: float) -> dict:
    cfg = RobotaConfig(max_speed=20.0, max_step=3.0)
    periods = []
    with RobotaDriver(port, calibration=calibration_dir() / "robota_emulator.json", config=cfg) as arm:
        q0 = arm.torque_on().q
        for k in range(200):  # warm-up
            arm.command(q0)
        t_end = time.perf_counter() + seconds
        k = 0
        t = time.perf_counter()
        while t < t_end:
            arm.command(q0 + 0.2 * np.sin(k * 0.01))
            now = time.perf_counter()
            periods.append(now - t)
            t = now
            k += 1
        errors = arm.read_state().counters
    p = np.array(periods)
    return {"cycles": len(p), "cycles_per_s": len(p) / p.sum(), "p50_us": 1e6 * np.median(p),
            "p99_us": 1e6 * np.percentile(p, 99), "device_errors": errors.crc_errors + errors.frame_errors}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=3.0, help="measuring time per row [s]")
    args = ap.parse_args(argv)
    nbytes = wire_bytes()
    t_wire = nbytes * BITS_PER_BYTE / BAUD  # [s]
    proc = subprocess.Popen([sys.executable, "-m", "seriate", "robota-emulator"], stdout=subprocess.PIPE,
                            stderr=subprocess.DEVNULL, text=True)
    try:
        path = proc.stdout.readline().strip()
        process_row = measure(path, args.seconds)
    finally:
        proc.terminate()
        proc.wait(timeout=5)
    with PtyServer(RobotaEmulator()) as server:
        thread_row = measure(server.path, args.seconds)
    rows = [("emulator process, pty", process_row), ("emulator thread, pty", thread_row)]
    print(f"{'link':<24} {'cycles/s':>10} {'p50 [us]':>9} {'p99 [us]':>9} {'x wire':>7}")
    for name, r in rows:
        print(f"{name:<24} {r['cycles_per_s']:>10.0f} {r['p50_us']:>9.0f} {r['p99_us']:>9.0f} "
              f"{1 / r['cycles_per_s'] / t_wire:>7.2f}")
    print(f"{'wire floor, 1 Mbaud 8N1':<24} {1 / t_wire:>10.0f} {1e6 * t_wire:>9.0f} {'':>9} {1.0:>7.2f}"
          f"   ({nbytes} bytes a cycle)")
    cps = process_row["cycles_per_s"]
    print(json.dumps({
        "cycles_per_s": round(cps, 1), "ratio": round((1 / cps) / t_wire, 3), "target": TARGET,
        "wire_floor_cycles_per_s": round(1 / t_wire, 1), "bytes_per_cycle": nbytes,
        "p50_us": round(process_row["p50_us"], 1), "p99_us": round(process_row["p99_us"], 1),
        "thread_cycles_per_s": round(thread_row["cycles_per_s"], 1),
        "device_errors": process_row["device_errors"] + thread_row["device_errors"],
    }))
    return 0


if __name__ == "__main__":
    sys.exit(main())
