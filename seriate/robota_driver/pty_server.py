"""Serve a :class:`~seriate.robota_driver.emulator.RobotaEmulator` on a real pseudo-terminal.

``PtyServer(emulator).start()`` returns the slave's path (``/dev/pts/N``), which any serial
program opens like a USB-serial adapter. A thread copies bytes between the pty's master side and
the emulator and wakes at least every ``tick`` seconds so the watchdog and the servos keep time.
:meth:`PtyServer.unplug` closes the master: the other side's next read or write fails, as when
a cable is pulled.
"""

from __future__ import annotations

import errno
import os
import select
import threading
import tty

from .emulator import RobotaEmulator


class PtyServer:
    def __init__(self, emulator: RobotaEmulator | None = None, tick: float | None = None) -> None:
        self.emulator = emulator or RobotaEmulator()
        self.tick = tick if tick is not None else self.emulator.config.tick  # [s]
        self.path = ""
        self._master = -1
        self._slave = -1
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._pending = b""
        self._fd_lock = threading.Lock()

    def open(self) -> str:
        """Create the pseudo-terminal; return the device path of its slave side."""
        if self._master < 0:
            self._master, self._slave = os.openpty()
            tty.setraw(self._slave)  # no echo, no line editing: bytes pass unchanged
            os.set_blocking(self._master, False)
            self.path = os.ttyname(self._slave)
        return self.path

    def start(self) -> str:
        """Open the pseudo-terminal and serve it from a thread; return the device path."""
        self.open()
        self._thread = threading.Thread(target=self._serve, name="robota-emulator", daemon=True)
        self._thread.start()
        return self.path

    def serve_forever(self) -> None:
        """Serve in the calling thread until :meth:`request_stop` (from a signal handler) or Ctrl-C."""
        self.open()
        self._serve()

    def request_stop(self) -> None:
        self._stop.set()

    def _serve(self) -> None:
        emu = self.emulator
        try:
            while not self._stop.is_set() and not emu.unplugged:
                wait = self.tick
                due = emu.next_due()
                if due is not None:
                    wait = max(0.0, min(wait, due - emu.clock()))
                ready, _, _ = select.select([self._master], [], [], wait)
                if ready:
                    try:
                        data = os.read(self._master, 4096)
                    except BlockingIOError:
                        data = b""
                    except OSError as exc:  # EIO: no process has the slave open
                        if exc.errno != errno.EIO:
                            raise
                        data = b""
                    if data:
                        emu.receive(data)
                self._write(emu.output())
        finally:
            self._close()

    def _write(self, data: bytes) -> None:
        data = self._pending + data
        self._pending = b""
        if not data:
            return
        try:
            n = os.write(self._master, data)
        except (BlockingIOError, OSError):
            n = len(data)  # nobody reads: a UART drops what it cannot send
        self._pending = data[n:][-4096:]

    def _close(self) -> None:
        with self._fd_lock:
            for fd in (self._master, self._slave):
                if fd >= 0:
                    try:
                        os.close(fd)
                    except OSError:
                        pass
            self._master = self._slave = -1

    def unplug(self) -> None:
        """Pull the cable: the emulator stops answering and the pty closes."""
        self.emulator.unplug()
        if self._thread is not None:
            self._thread.join(timeout=1.0)

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=1.0)
        self._close()

    def __enter__(self) -> "PtyServer":
        if self._master < 0:
            self.start()
        return self

    def __exit__(self, *exc) -> None:
        self.stop()
