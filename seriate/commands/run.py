"""``seriate run``: play a run folder's motor targets on the Robota arm (or its emulator).

Reads ``RUN_FOLDER/motor_targets.json`` (the latest folder under ``runs/`` that has one, unless
``--from`` names it; ``--fresh`` records a new episode with ``seriate demo`` first), maps the moves into the arm's workspace (seriate/robota_driver/workspace.py),
solves IK on urdf/robota_arm.urdf with the QP controller and streams joint targets at
``robota.rate`` (100 Hz), logging the state read back into ``robota_log.npz``/``.csv`` and a
summary into ``robota_run.json`` in the run folder. ``--port emulator`` starts an emulated arm on
a pseudo-terminal in this process. Torque goes off at the end, on any error and on Ctrl-C,
SIGTERM or SIGHUP: each signal unwinds the run as Ctrl-C does (the driver's ``with`` block sends
TORQUE 0), a repeated one cannot cut that clean-up short, and the exit code is 128 + the signal's
number (130 for Ctrl-C, 143 for SIGTERM, 129 for SIGHUP).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

from ..config import load_config
from ..configbase import update
from ..errors import ConfigError, DataFileError
from ..paths import urdf_dir
from ..robota_driver.signals import exit_code, signal_of, stop_signals_unwind, torque_report
from ..world.config import WorldConfig

HELP = "play a run's motor targets on the Robota arm over USB-serial (--port emulator: on its emulator)"
RUNS_DIR = Path("runs")
SUMMARY_FILE = "robota_run.json"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--robot", choices=("robota",), default="robota", help="the robot to drive (default robota)")
    parser.add_argument("--port", required=True, help="serial device (/dev/ttyUSB0), pyserial URL, or 'emulator'")
    parser.add_argument("--calibration", metavar="FILE", help="calibration file (default: the one in calibration/ for the connected device id)")
    parser.add_argument("--from", dest="run_folder", metavar="RUN_FOLDER", help="run folder with motor_targets.json (default: the latest under runs/)")
    parser.add_argument("--fresh", action="store_true", help="first run `seriate demo` (same --config) into a new run folder, then play it")
    parser.add_argument("--config", metavar="FILE", help="TOML configuration file")
    parser.add_argument("--rate", type=float, help="joint target streaming rate [Hz] (robota.rate)")
    parser.add_argument("--moves", type=int, metavar="N", help="play only the first N moves")
    parser.add_argument("--clear-fault", action="store_true",
                        help="clear a fault latched on the arm (watchdog, emergency stop) before playing; remove its cause first")


def find_run_folder(explicit: str | None) -> Path:
    """``explicit`` if given, else the newest folder under runs/ holding motor_targets.json."""
    from ..robota_driver.workspace import MOTOR_TARGETS_FILE

    if explicit:
        folder = Path(explicit)
        if not (folder / MOTOR_TARGETS_FILE).is_file():
            raise DataFileError(f"run folder {str(folder)!r} has no {MOTOR_TARGETS_FILE}; give a folder written by `seriate demo`")
        return folder
    found = sorted((p.parent for p in RUNS_DIR.glob(f"*/{MOTOR_TARGETS_FILE}")), key=lambda p: p.stat().st_mtime)
    if not found:
        raise DataFileError(
            f"no run folder with {MOTOR_TARGETS_FILE} under {str(RUNS_DIR.resolve())!r}: run `seriate demo` "
            "first (it writes a fresh episode there), pass --from RUN_FOLDER, or add --fresh"
        )
    return found[-1]


def fresh_episode(config: str | None) -> Path:
    """Record a new episode with the demo's own code (as ``seriate demo --config CONFIG``)."""
    from . import demo

    parser = argparse.ArgumentParser()
    demo.add_arguments(parser)
    folder = demo._run_folder(None)
    demo_args = parser.parse_args(["--out", str(folder)] + (["--config", config] if config else []))
    demo.run(demo_args)  # exit code 1 (structure not as planned) still leaves its motor targets
    return find_run_folder(str(folder))


def _world_config(folder: Path, default: WorldConfig) -> WorldConfig:
    """The world the run was recorded in (its summary.json, when present), for the workspace map."""
    summary = folder / "summary.json"
    if not summary.is_file():
        return default
    try:
        world = json.loads(summary.read_text()).get("config", {}).get("world")
    except (OSError, ValueError, AttributeError):
        return default
    if not isinstance(world, dict):
        return default
    known = {k: v for k, v in world.items() if k in vars(default)}
    return update(default, known)


def run(args: argparse.Namespace) -> int:
    arms: list = []  # the driver, once connected, to report what became of torque
    try:
        with stop_signals_unwind():
            return _run(args, arms)
    except KeyboardInterrupt as exc:  # Ctrl-C, or a Stopped signal
        print(f"seriate run: stopped by {signal_of(exc).name}; {torque_report(arms[0] if arms else None)}",
              file=sys.stderr)
        return exit_code(exc)


def _run(args: argparse.Namespace, arms: list) -> int:
    from ..robota_driver.calibration import find_calibration
    from ..robota_driver.driver import RobotaDriver, fault_names
    from ..robota_driver.errors import RobotaDeviceFault
    from ..robota_driver.emulator import RobotaEmulator
    from ..robota_driver.player import PlayLog, arm_model, play, write_log
    from ..robota_driver.pty_server import PtyServer
    from ..robota_driver.workspace import MOTOR_TARGETS_FILE, WorkspaceMap, load_motor_targets, waypoints

    cfg = load_config(args.config, {"robota.rate": args.rate})
    if args.fresh and args.run_folder:
        raise ConfigError("--fresh records a new episode; it cannot be combined with --from")
    folder = fresh_episode(args.config) if args.fresh else find_run_folder(args.run_folder)
    moves = load_motor_targets(folder / MOTOR_TARGETS_FILE)
    if args.moves is not None:
        moves = moves[: max(0, args.moves)]
    if not moves:
        raise DataFileError(f"{folder / MOTOR_TARGETS_FILE} has no moves to play")
    wmap = WorkspaceMap.from_config(_world_config(folder, cfg.world), cfg.robota.play)
    path = waypoints(moves, wmap, cfg.robota.play)
    server = None
    port = args.port
    if port == "emulator":
        server = PtyServer(RobotaEmulator(cfg.robota.emulator))
        port = server.start()
        print(f"emulated Robota arm on {port}")
    log = PlayLog()  # filled as the arm moves: kept if the run is cut short
    try:
        with RobotaDriver(port, config=cfg.robota) as arm:
            arms.append(arm)
            cal_path = Path(args.calibration) if args.calibration else find_calibration(arm.info.device_id)
            arm.set_calibration(cal_path)
            model = arm_model(urdf_dir() / "robota_arm.urdf", arm)
            faults = arm.read_state().faults
            if faults and not args.clear_fault:
                raise RobotaDeviceFault(
                    f"the arm has a latched fault ({fault_names(faults)}); remove its cause, then run "
                    "again with --clear-fault", faults=faults)
            if faults:
                arm.clear_fault()
                print(f"cleared the latched fault ({fault_names(faults)})")
            print(f"playing {len(moves)} moves ({len(path)} waypoints) from {folder} on device "
                  f"{arm.info.device_id:#010x} at {cfg.robota.rate:g} Hz")
            result = play(arm, model, path, cfg.robota, cfg.control, log=log,
                          on_torque_on=lambda: print("torque on: streaming joint targets (Ctrl-C stops, torque off)"))
            counters = arm.read_state().counters
        npz, csv_path = write_log(folder, result.log, model.joint_names)
        summary = {
            "port": args.port, "device_id": arm.info.device_id, "calibration": str(cal_path),
            "moves": len(moves), "waypoints": len(path), "reached": sum(result.reached),
            "missed": [f"{i}: {w.label}" for i, (w, ok) in enumerate(zip(path, result.reached)) if not ok],
            "cycles": result.cycles, "duration_s": result.duration, "rate_hz": result.rate,
            "rate_target_hz": cfg.robota.rate, "max_period_s": result.max_period,
            "max_tracking_rad": result.max_tracking, "workspace_map": wmap.to_dict(),
            "device_counters": vars(counters), "log": [npz.name, csv_path.name],
        }
        tmp = folder / (SUMMARY_FILE + ".tmp")
        tmp.write_text(json.dumps(summary, indent=2) + "\n")
        os.replace(tmp, folder / SUMMARY_FILE)
    except KeyboardInterrupt as exc:  # Ctrl-C, SIGTERM, SIGHUP: torque went off as the block ended
        if log.t:
            npz, _ = write_log(folder, log, model.joint_names)
            print(f"the {len(log.t)} cycles played before {signal_of(exc).name} are logged in {folder / npz.name}")
        raise
    finally:
        if server is not None:
            server.stop()
    print(f"reached {sum(result.reached)}/{len(path)} waypoints; {result.cycles} cycles at "
          f"{result.rate:.0f} Hz (longest gap {result.max_period * 1000:.1f} ms); log in {folder / npz.name}")
    return 0 if all(result.reached) else 1
