"""Run ``catstudy`` commands in forked processes of one server that imported catstudy once.

Every CLI test used to start a fresh interpreter, and 1-2 s of each command was importing
numba, pandas, Hydra, Optuna and matplotlib, some 70 times a suite. The server (one per
test process, started on first use) imports all that once; each command then runs in a
fork of it: its own process and process group, cwd, environment, stdin/stdout/stderr,
signal handlers and exit code, running the console script's ``sys.exit(main())`` with
the command's arguments, and exiting as the interpreter does (threads joined, exit
functions run). Its kernels load from numba's disk cache, as in a fresh process.

What a fork does not show (a cold interpreter start: import-time errors or output, the
installed console script) is tested with real processes: every module imported by a fresh
interpreter, and simulate, sweep, store and assess started cold (``test_cli.py``), stiffness
(``test_cli.py``), optimize (``test_study.py``), report and a preset through the wheel's
console script (``test_trust.py``); interrupts and parallel workers of one study too.

    python tests/cli_server.py          (the server: requests on stdin, one JSON line each)
"""
from __future__ import annotations

import atexit
import io
import json
import os
import select
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


# ---- the server ---------------------------------------------------------------------
def _preload() -> None:
    """What every command imports, and numba's start-up (its registries load on the first
    call of any compiled function); inherited by each fork. The kernels themselves load
    from the disk cache in each command, as in a fresh process (nothing is compiled here)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot  # noqa: F401
    import optuna  # noqa: F401
    import pandas  # noqa: F401
    import pyarrow.parquet  # noqa: F401
    import scipy.signal  # noqa: F401
    from numba import njit

    import catstudy.cli  # noqa: F401
    import catstudy.commands  # noqa: F401
    import catstudy.configuration  # noqa: F401
    import catstudy.framework.sweep  # noqa: F401

    njit(lambda x: x + 1.0)(1.0)


def _text_stream(fd: int):
    return io.TextIOWrapper(io.FileIO(fd, "w", closefd=False), encoding="utf-8", line_buffering=True,
                            errors="backslashreplace")


def _become(req: dict) -> None:
    """The command's own process: group, signal handlers, cwd, environment, stdin/out/err."""
    os.setpgid(0, 0)  # its own group: a timeout kills it and whatever it started
    signal.signal(signal.SIGINT, signal.default_int_handler)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    os.chdir(req["cwd"])
    os.environ.clear()
    os.environ.update(req["env"])
    fds = [os.open(os.devnull, os.O_RDONLY), os.open(req["stdout"], os.O_WRONLY | os.O_TRUNC),
           os.open(req["stderr"], os.O_WRONLY | os.O_TRUNC)]
    for target, fd in enumerate(fds):
        os.dup2(fd, target)
        os.close(fd)
    sys.stdin = io.TextIOWrapper(io.FileIO(0, "r", closefd=False))
    sys.stdout, sys.stderr = _text_stream(1), _text_stream(2)
    sys.argv = ["catstudy", *req["args"]]


def _child(req: dict) -> None:
    """In the fork: become the command's process, run the console script's ``sys.exit(main())``
    and exit as the interpreter would (threads joined, exit functions run)."""
    import traceback

    try:
        _become(req)
    except BaseException:  # noqa: BLE001 - said on the server's stderr (the caller's), exit 1
        traceback.print_exc()
        os._exit(1)
    code, interrupted = 1, False
    try:
        from catstudy.cli import main

        raise SystemExit(main(list(req["args"])))
    except SystemExit as e:
        if e.code is None or isinstance(e.code, int):
            code = e.code or 0
        else:
            print(e.code, file=sys.stderr)
    except KeyboardInterrupt:  # uncaught: a traceback, then death by SIGINT (returncode -2)
        traceback.print_exc()
        interrupted = True
    except BaseException:  # noqa: BLE001 - as the interpreter would: traceback, exit 1
        traceback.print_exc()
    try:
        atexit.unregister(shutil.rmtree)  # matplotlib's temporary config folder belongs to the server
        threading._shutdown()  # an interpreter's exit: join the threads (loky's executor manager
        atexit._run_exitfuncs()  # registers its shutdown there), then the exit functions
    finally:
        for stream in (sys.stdout, sys.stderr):
            try:
                stream.flush()
            except Exception:  # noqa: BLE001
                pass
        if interrupted:
            signal.signal(signal.SIGINT, signal.SIG_DFL)
            os.kill(os.getpid(), signal.SIGINT)
        os._exit(code)


def serve() -> None:
    control = os.fdopen(os.dup(1), "w", buffering=1)
    os.dup2(2, 1)  # whatever the preload prints must not reach the control pipe
    _preload()
    control.write("ready\n")
    for line in sys.stdin:
        req = json.loads(line)
        pid = os.fork()
        if pid == 0:
            control.close()
            _child(req)
        try:
            os.setpgid(pid, pid)  # also here: the caller may kill the group before the child set it
        except OSError:
            pass
        control.write(json.dumps({"pid": pid}) + "\n")
        _, status = os.waitpid(pid, 0)
        control.write(json.dumps({"code": os.waitstatus_to_exitcode(status)}) + "\n")


# ---- the client ---------------------------------------------------------------------
class ServerError(RuntimeError):
    """The server stopped or answered out of turn (it is then replaced)."""


class _Server:
    def __init__(self):
        self.proc = subprocess.Popen([sys.executable, str(Path(__file__).resolve())], stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, cwd=REPO, bufsize=0)
        self.buf = b""
        self.lock = threading.Lock()
        if self._line(600) != "ready":
            self.close()
            raise ServerError("the catstudy CLI server did not start (its stderr is the test's)")

    def _line(self, timeout):
        """The next control line, or None after ``timeout`` seconds or at end of file (an
        unbuffered pipe and an own buffer: select() never misses a line already read)."""
        deadline = time.monotonic() + timeout
        fd = self.proc.stdout.fileno()
        while b"\n" not in self.buf:
            left = deadline - time.monotonic()
            if left <= 0 or not select.select([fd], [], [], left)[0]:
                return None
            chunk = os.read(fd, 65536)
            if not chunk:
                return None
            self.buf += chunk
        line, self.buf = self.buf.split(b"\n", 1)
        return line.decode().strip()

    def _reply(self, timeout, key):
        line = self._line(timeout)
        if line is None:
            return None
        reply = json.loads(line)
        if key not in reply:
            raise ServerError(f"the catstudy CLI server answered {reply} where {key!r} was due")
        return reply[key]

    def run(self, args, cwd, env, timeout):
        with self.lock, tempfile.TemporaryDirectory(prefix="catstudy-cli-") as tmp:
            out, err = Path(tmp) / "stdout", Path(tmp) / "stderr"
            out.touch(), err.touch()
            req = {"args": [str(a) for a in args], "cwd": os.path.abspath(cwd), "env": env, "stdout": str(out),
                   "stderr": str(err)}
            self.proc.stdin.write((json.dumps(req) + "\n").encode())
            self.proc.stdin.flush()
            pid = self._reply(60, "pid")
            if pid is None:
                raise ServerError(f"the catstudy CLI server stopped (exit {self.proc.poll()}) before running {args}")
            code = self._reply(timeout, "code")
            if code is None:
                try:
                    os.killpg(pid, signal.SIGKILL)
                except ProcessLookupError:
                    pass
                if self._reply(60, "code") is None:
                    raise ServerError(f"the catstudy CLI server stopped (exit {self.proc.poll()}) running {args}")
                raise subprocess.TimeoutExpired(["catstudy", *args], timeout, out.read_text(errors="replace"),
                                                err.read_text(errors="replace"))
            return subprocess.CompletedProcess(["catstudy", *args], code, out.read_text(errors="replace"),
                                               err.read_text(errors="replace"))

    def close(self):
        if self.proc.poll() is None:
            self.proc.stdin.close()
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        self.proc.stdout.close()


_SERVER: _Server | None = None


def run(args, cwd, timeout: float = 600, env: dict | None = None) -> subprocess.CompletedProcess:
    """``catstudy ARGS`` run in ``cwd`` (environment: this process's, or ``env``) in a fork
    of the server; a CompletedProcess with its exit code, stdout and stderr. A server that
    stopped or fell out of step (an interrupt between its replies) is replaced."""
    global _SERVER
    if _SERVER is None or _SERVER.proc.poll() is not None:
        _SERVER = _Server()
        atexit.register(_SERVER.close)
    try:
        return _SERVER.run(args, cwd, dict(os.environ if env is None else env), timeout)
    except BaseException as e:
        if not isinstance(e, subprocess.TimeoutExpired):  # out of step: start afresh next time
            _SERVER.close()
            _SERVER = None
        raise


if __name__ == "__main__":
    serve()
