"""The Robota 5-DOF arm over USB-serial: protocol, driver, device emulator, calibration.

- ``protocol``: frames (COBS, CRC-16/CCITT-FALSE) and command layouts, pure functions.
- ``driver.RobotaDriver``: joint angles in radians, safety limits, torque, watchdog feeding.
- ``emulator.RobotaEmulator``: the device model; ``pty_server.PtyServer`` serves it on a pty.
- ``calibration``: the per-joint calibration file (JSON), loading and validation.
"""
