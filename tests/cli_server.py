"""Run ``catstudy`` commands in forked processes of one server that imported catstudy once.

Every CLI test used to start a fresh interpreter, and about 1.5-2.5 s of each command was
importing numba, pandas, Hydra, Optuna and matplotlib and loading the compiled kernels,
some 70 times a suite. The server (one per test process, started on first use) imports
all that once; each command then runs in a fork of it: its own process, cwd, environment,
stdout/stderr (files), signal handlers and exit code, calling the console script's entry
point ``catstudy.cli.main`` with the command's arguments, exactly as ``catstudy`` does.

What needs a real interpreter start (the console script of an installed wheel, interrupts
sent to a process group, a fresh process loading kernels from the disk cache, workers of one
study in parallel) is still tested with real subprocesses.

    python tests/cli_server.py          (the server: requests on stdin, one JSON line each)
"""
from __future__ import annotations

import atexit
import io
import json
import os
import select
import signal
import subprocess
import sys
import tempfile
import threading
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


# ---- the server ---------------------------------------------------------------------
def _preload() -> None:
    """What every command would import, and the 1-dof kernels of every contact model
    loaded (numba's registries included): inherited by each fork."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot  # noqa: F401
    import optuna  # noqa: F401
    import pandas  # noqa: F401
    import pyarrow.parquet  # noqa: F401
    import scipy.signal  # noqa: F401

    import catstudy.cli  # noqa: F401
    import catstudy.commands  # noqa: F401
    import catstudy.configuration  # noqa: F401
    import catstudy.framework.sweep  # noqa: F401
    from catstudy.dynamics.contact import MODELS, contact_model
    from catstudy.dynamics.pantograph import PantographParams
    from catstudy.dynamics.profile import StiffnessProfile
    from catstudy.dynamics.simulate import SimulationSettings, System, simulate

    for name in MODELS:
        try:
            s = System(PantographParams(6.5, 120, 39000, 8.5, 30, 0, 54), StiffnessProfile.constant(3000.0, 50.0),
                       contact_model(name))
            simulate(s, SimulationSettings(400.0, spans=1, transient_spans=0, dt=1e-4))
        except Exception:  # noqa: BLE001 - a model that needs parameters loads on first use instead
            pass


def _text_stream(fd: int):
    return io.TextIOWrapper(io.FileIO(fd, "w", closefd=False), encoding="utf-8", line_buffering=True,
                            errors="backslashreplace")


def _child(req: dict) -> None:
    """In the fork: become the command's process, run it, exit with its code."""
    code = 1
    try:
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
        from catstudy.cli import main

        try:
            main(list(req["args"]))
            code = 0
        except SystemExit as e:
            if e.code is None or isinstance(e.code, int):
                code = e.code or 0
            else:
                print(e.code, file=sys.stderr)
                code = 1
        except KeyboardInterrupt:
            code = 130
        except BaseException:  # noqa: BLE001 - as the interpreter would: traceback, exit 1
            import traceback

            traceback.print_exc()
            code = 1
        threading._shutdown()  # what an interpreter's exit runs: join the threads (loky's executor manager
        atexit._run_exitfuncs()  # registers its shutdown here), then the exit functions
    finally:
        for stream in (sys.stdout, sys.stderr):
            try:
                stream.flush()
            except Exception:  # noqa: BLE001
                pass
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
            _child(req)
        control.write(json.dumps({"pid": pid}) + "\n")
        _, status = os.waitpid(pid, 0)
        control.write(json.dumps({"code": os.waitstatus_to_exitcode(status)}) + "\n")


# ---- the client ---------------------------------------------------------------------
class _Server:
    def __init__(self):
        env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(REPO / "tests"), os.environ.get("PYTHONPATH", "")]))
        self.proc = subprocess.Popen([sys.executable, str(Path(__file__).resolve())], stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, text=True, cwd=REPO, env=env, bufsize=1)
        self.lock = threading.Lock()
        if self._line(600) != "ready":
            raise RuntimeError("the catstudy CLI server did not start")

    def _line(self, timeout):
        ready, _, _ = select.select([self.proc.stdout], [], [], timeout)
        if not ready:
            return None
        return self.proc.stdout.readline().strip()

    def run(self, args, cwd, env, timeout):
        with self.lock, tempfile.TemporaryDirectory(prefix="catstudy-cli-") as tmp:
            out, err = Path(tmp) / "stdout", Path(tmp) / "stderr"
            out.touch(), err.touch()
            req = {"args": [str(a) for a in args], "cwd": str(cwd), "env": env, "stdout": str(out), "stderr": str(err)}
            self.proc.stdin.write(json.dumps(req) + "\n")
            self.proc.stdin.flush()
            started = self._line(60)
            if not started:
                raise RuntimeError(f"the catstudy CLI server stopped (exit {self.proc.poll()}) before running {args}")
            pid = json.loads(started)["pid"]
            reply = self._line(timeout)
            if reply is None:
                os.killpg(pid, signal.SIGKILL)
                self._line(60)
                raise subprocess.TimeoutExpired(["catstudy", *args], timeout, out.read_text(), err.read_text())
            if not reply:
                raise RuntimeError(f"the catstudy CLI server stopped (exit {self.proc.poll()}) while running {args}")
            code = json.loads(reply)["code"]
            return subprocess.CompletedProcess(["catstudy", *args], code, out.read_text(errors="replace"),
                                               err.read_text(errors="replace"))

    def close(self):
        if self.proc.poll() is None:
            self.proc.stdin.close()
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.proc.kill()


_SERVER: _Server | None = None


def run(args, cwd, timeout: float = 600, env: dict | None = None) -> subprocess.CompletedProcess:
    """``catstudy ARGS`` run in ``cwd`` (environment: this process's, or ``env``) in a fork
    of the server; a CompletedProcess with its exit code, stdout and stderr."""
    global _SERVER
    if _SERVER is None or _SERVER.proc.poll() is not None:
        _SERVER = _Server()
        atexit.register(_SERVER.close)
    return _SERVER.run(args, cwd, dict(os.environ if env is None else env), timeout)


if __name__ == "__main__":
    serve()
