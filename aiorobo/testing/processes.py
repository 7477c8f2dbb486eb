"""Helpers for tests that start other processes: free loopback ports, waiting for a port to
listen, stopping a process for sure.

Every wait is bounded and fails with a message that says what did not happen.
"""

from __future__ import annotations

import queue
import signal
import socket
import subprocess
import threading
import time
from typing import IO, Any

__all__ = ["LineReader", "free_port", "interrupt_process", "stop_process", "wait_for_port"]


def free_port() -> int:
    """A TCP port on 127.0.0.1 that nothing listens on right now."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as sock:
        sock.bind(("127.0.0.1", 0))
        port: int = sock.getsockname()[1]
        return port


def wait_for_port(
    port: int, *, process: subprocess.Popen[Any] | None = None, timeout: float = 30.0
) -> None:
    """Wait until something accepts TCP connections on 127.0.0.1:``port``.

    With ``process``, fail early (``RuntimeError`` with its exit status) when it exits first;
    ``RuntimeError`` after ``timeout`` seconds otherwise.
    """
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if process is not None and process.poll() is not None:
            raise RuntimeError(
                f"the process {_command(process)} exited with {process.returncode} "
                f"before listening on 127.0.0.1:{port}{_output(process.stdout)}"
            )
        with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as sock:
            sock.settimeout(0.5)
            if sock.connect_ex(("127.0.0.1", port)) == 0:
                return
        time.sleep(0.05)  # polling a port: nothing to wait on but time
    raise RuntimeError(f"nothing listened on 127.0.0.1:{port} within {timeout} s")


def stop_process(process: subprocess.Popen[Any], timeout: float = 10.0) -> None:
    """Terminate ``process`` (SIGTERM), killing it if it does not end within ``timeout``."""
    if process.poll() is None:
        process.terminate()
        try:
            process.wait(timeout)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait(timeout)


def interrupt_process(process: subprocess.Popen[str], timeout: float = 20.0) -> tuple[str, str]:
    """Ctrl-C ``process`` (SIGINT), killing it if it does not end within ``timeout``; returns
    its remaining (stdout, stderr) (empty strings for streams that are not pipes)."""
    if process.poll() is None:
        process.send_signal(signal.SIGINT)
    try:
        out, err = process.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        process.kill()
        out, err = process.communicate()
    return out or "", err or ""


class LineReader:
    """Reads a child's text stdout on a thread of its own (so the pipe never fills);
    :meth:`wait_for` the next line with a prefix."""

    def __init__(self, proc: subprocess.Popen[str]) -> None:
        self.lines: queue.Queue[str] = queue.Queue()
        assert proc.stdout is not None
        stdout = proc.stdout

        def pump() -> None:
            for line in stdout:
                self.lines.put(line.rstrip("\n"))

        threading.Thread(target=pump, daemon=True).start()

    def wait_for(self, prefix: str, timeout: float) -> str:
        """The next line starting with ``prefix``; AssertionError after ``timeout`` s."""
        deadline = time.monotonic() + timeout
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                raise AssertionError(f"no line starting with {prefix!r} within {timeout} s")
            try:
                line = self.lines.get(timeout=left)
            except queue.Empty:
                continue
            if line.startswith(prefix):
                return line


def _command(process: subprocess.Popen[Any]) -> str:
    args = process.args
    return " ".join(map(str, args)) if isinstance(args, list | tuple) else str(args)


def _output(stream: IO[Any] | None) -> str:
    if stream is None:
        return ""
    try:
        data = stream.read()
    except (OSError, ValueError):
        return ""
    text = data.decode(errors="replace") if isinstance(data, bytes) else str(data)
    return f": {text.strip()}" if text.strip() else ""
