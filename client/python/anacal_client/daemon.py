"""Run a local anacald for notebooks, scripts and tests: kernel-picked port, wait until SERVING,
SIGTERM on exit.

    with Daemon("/usr/bin/anacald", args=["--allowed-root", "/data"]) as d:
        table = Client(d.target).measure("/data/img.fits", server_path=True)
"""
from __future__ import annotations

import os
import shutil
import signal
import subprocess
import tempfile
import time
from typing import Dict, List, Optional, Sequence


class DaemonError(RuntimeError):
    pass


class Daemon:
    def __init__(self, binary: str = "anacald", args: Sequence[str] = (), listen: str = "127.0.0.1:0",
                 env: Optional[Dict[str, str]] = None, startup_timeout: float = 60.0):
        self.binary = binary
        self.args = list(args)
        self.listen = listen
        self.env = env
        self.startup_timeout = startup_timeout
        self.proc: Optional[subprocess.Popen] = None
        self.port: Optional[int] = None
        self._dir: Optional[str] = None
        self._log = None

    @property
    def target(self) -> str:
        if self.listen.startswith("unix:"):
            return self.listen
        host = self.listen.rsplit(":", 1)[0]
        return f"{host}:{self.port}"

    @property
    def pid(self) -> int:
        assert self.proc is not None
        return self.proc.pid

    @property
    def log_path(self) -> str:
        assert self._dir is not None
        return os.path.join(self._dir, "anacald.log")

    def log(self) -> str:
        try:
            with open(self.log_path, encoding="utf-8", errors="replace") as f:
                return f.read()
        except OSError:
            return ""

    def command(self, port_file: str) -> List[str]:
        return [self.binary, "--listen", self.listen, "--port-file", port_file, *self.args]

    def start(self) -> "Daemon":
        self._dir = tempfile.mkdtemp(prefix="anacald-py-")
        port_file = os.path.join(self._dir, "port")
        self._log = open(self.log_path, "wb")
        env = dict(os.environ if self.env is None else self.env)
        env.setdefault("TMPDIR", self._dir)
        self.proc = subprocess.Popen(self.command(port_file), stdout=self._log, stderr=subprocess.STDOUT,
                                     env=env, start_new_session=True)
        deadline = time.monotonic() + self.startup_timeout
        unix = self.listen.startswith("unix:")
        while True:
            if self.proc.poll() is not None:
                raise DaemonError(f"anacald exited with {self.proc.returncode} during start-up:\n{self.log()}")
            # The port file appears once the daemon is SERVING; a unix-only daemon writes none,
            # so there the health service is asked instead.
            if not unix and os.path.exists(port_file):
                with open(port_file) as f:
                    text = f.read().strip()
                if text:
                    self.port = int(text)
                    break
            if unix and os.path.exists(self.listen[len("unix:"):]) and self._serving():
                break
            if time.monotonic() > deadline:
                self.kill()
                raise DaemonError(f"anacald did not become ready within {self.startup_timeout} s:\n{self.log()}")
            time.sleep(0.02)
        return self

    def _serving(self) -> bool:
        from .client import Client
        from .errors import AnacalError

        try:
            with Client(self.listen) as c:
                return c.health(timeout=2) == "SERVING"
        except AnacalError:
            return False

    def stop(self, timeout: float = 60.0, sig: int = signal.SIGTERM) -> int:
        """Send `sig` (SIGTERM: drain) and wait; returns the exit code."""
        if self.proc is None:
            return 0
        if self.proc.poll() is None:
            self.proc.send_signal(sig)
        try:
            rc = self.proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            rc = self.proc.wait()
            raise DaemonError(f"anacald did not exit within {timeout} s of signal {sig}") from None
        finally:
            self._close()
        return rc

    def kill(self) -> None:
        if self.proc is not None and self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait()
        self._close()

    def _close(self) -> None:
        if self._log is not None:
            self._log.close()
            self._log = None

    def cleanup(self) -> None:
        if self._dir:
            shutil.rmtree(self._dir, ignore_errors=True)
            self._dir = None

    def __enter__(self) -> "Daemon":
        return self.start()

    def __exit__(self, *exc) -> None:
        try:
            if self.proc is not None and self.proc.poll() is None:
                self.stop()
        finally:
            self.cleanup()
