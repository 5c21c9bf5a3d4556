#!/usr/bin/env python3
"""Calibrate the Robota arm and verify the calibration.

    python tools/calibrate_robota.py --port /dev/ttyUSB0            # interactive, with a person
    python tools/calibrate_robota.py --port emulator --non-interactive --out calibration/robota_emulator.json
    python tools/calibrate_robota.py --port /dev/ttyUSB0 --verify-only calibration/robota_1234abcd.json

Interactive: torque goes off; you move each joint through its range, hold the zero pose and
confirm each joint's direction. The file is written atomically (default
calibration/robota_<device id>.json); then the arm moves under torque to known poses and the
error at each is printed. ``--port emulator`` starts an emulated arm on a pseudo-terminal; with
``--non-interactive`` a script plays the person's part on it.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from seriate.errors import SeriateError
from seriate.robota_driver import calibrate as C
from seriate.robota_driver.calibration import default_calibration_path, load_calibration, save_calibration
from seriate.robota_driver.driver import RobotaDriver
from seriate.robota_driver.emulator import RobotaEmulator
from seriate.robota_driver.pty_server import PtyServer
from seriate.robota_driver.signals import exit_code, signal_of, stop_signals_unwind, torque_report


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--port", required=True, help="serial device, pyserial URL, or 'emulator'")
    ap.add_argument("--out", type=Path, help="calibration file to write (default calibration/robota_<device id>.json)")
    ap.add_argument("--non-interactive", action="store_true", help="scripted operator (only with --port emulator)")
    ap.add_argument("--verify-only", type=Path, metavar="FILE", help="only verify an existing calibration file")
    ap.add_argument("--no-verify", action="store_true", help="skip the verification moves")
    ap.add_argument("--settle", type=float, default=1.5, help="time at each verification pose [s]")
    args = ap.parse_args(argv)
    with stop_signals_unwind():  # SIGTERM and SIGHUP unwind as Ctrl-C does: torque off
        return _main(args)


def _main(args) -> int:
    server = None
    arms = []
    try:
        if args.port == "emulator":
            server = PtyServer(RobotaEmulator())
            port = server.start()
            print(f"emulated Robota arm on {port}")
        else:
            port = args.port
            if args.non_interactive:
                raise SeriateError("--non-interactive needs scripted hands, which only the emulator has: use --port emulator")
        operator = C.EmulatorOperator(server.emulator) if args.non_interactive else C.ConsoleOperator()
        truth = server.emulator.true_angles if server is not None else None
        with RobotaDriver(port) as arm:
            arms.append(arm)
            print(f"connected: device id {arm.info.device_id:#010x}, {arm.n_joints} joints, firmware {arm.info.firmware}")
            if args.verify_only:
                cal = load_calibration(args.verify_only)
            else:
                cal = C.calibrate(arm, operator, arm.joint_names)  # the URDF's joints, in its order
                out = args.out or default_calibration_path(cal.device_id)
                save_calibration(cal, out)
                print(f"wrote {out}")
            arm.set_calibration(cal)
            poses = C.verification_poses(cal)
            if not args.no_verify and not operator.confirm(
                    f"Torque goes on and the arm moves to {len(poses)} known poses. Is the area clear?"):
                print("verification skipped")
            elif not args.no_verify:
                checks = C.verify(arm, poses, settle=args.settle, truth=truth)
                print(C.report(checks, [j.name for j in cal.joints]))
    except SeriateError as exc:
        print(f"calibrate_robota: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as exc:  # Ctrl-C, SIGTERM, SIGHUP
        print(f"calibrate_robota: stopped by {signal_of(exc).name}; {torque_report(arms[0] if arms else None)} "
              "(a calibration file is only written once complete)", file=sys.stderr)
        return exit_code(exc)
    finally:
        if server is not None:
            server.stop()
    return 0


if __name__ == "__main__":
    sys.exit(main())
