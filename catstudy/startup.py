"""A run's start on two cores: Hydra composes the configuration in a forked child while
this process imports the command (the physics, numba) and sets numba's compiler up.

Both halves take about a third of a second of pure Python, which threads cannot overlap
(the GIL). The child sends back only plain data: the resolved task config, the run
directory and the texts Hydra records in ``<run dir>/.hydra/``. A refusal
(:class:`~catstudy.errors.ParameterError`) comes back as one; any other failure of the
child (an exception, a crash, an interrupt, a platform without ``fork``) leaves the
composing to this process, so every error reads exactly as it does without the child.
"""
from __future__ import annotations

import gc
import io
import os
import pickle
import select
import signal
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

from .errors import ParameterError

#: commands whose run calls compiled kernels (the others never set numba up)
KERNEL_COMMANDS = ("simulate", "sweep", "report", "optimize", "sensitivity")


@dataclass
class ComposedRun:
    """What a single run needs of Hydra: the resolved task config, the run directory and
    ``record``: {path under the run dir: text} of ``.hydra/`` (empty with output_subdir=null)."""

    task: dict
    out_dir: Path
    record: dict = field(default_factory=dict)
    said: tuple = ("", "")  #: what composing printed (stdout, stderr), shown by the process that runs


def compose_run(name: str, overrides: list[str], argv: list[str]) -> ComposedRun:
    """Compose the command's configuration from Hydra ``overrides`` (:func:`catstudy.cli.hydra_argv`
    of the user's ``argv``) as Hydra's single run would; ParameterError when it does not compose."""
    from hydra.core.hydra_config import HydraConfig
    from hydra.core.utils import setup_globals
    from omegaconf import OmegaConf, open_dict

    from .configuration import compose_config

    setup_globals()  # the ${now:...} resolver of the run directory
    cfg = compose_config(overrides, job_name=name)
    out_dir = Path(str(cfg.hydra.run.dir)).absolute()
    with open_dict(cfg):
        cfg.hydra.runtime.output_dir = str(out_dir)
    HydraConfig.instance().set_config(cfg)  # ${hydra:...} in the task resolves
    task = OmegaConf.masked_copy(cfg, [k for k in cfg if k != "hydra"])
    resolved = OmegaConf.to_container(task, resolve=True)
    subdir = cfg.hydra.get("output_subdir", ".hydra")
    record = {} if subdir is None else {
        f"{subdir}/config.yaml": OmegaConf.to_yaml(task),
        f"{subdir}/hydra.yaml": OmegaConf.to_yaml(cfg.hydra),
        f"{subdir}/overrides.yaml": OmegaConf.to_yaml(OmegaConf.create(list(argv)))}
    return ComposedRun(resolved, out_dir, record)


class ComposeAhead:
    """``compose_run(name, overrides, argv)`` in a forked child; :meth:`result` collects it.
    Nothing is forked but on Linux, where ``os.fork`` exists, and in a process with one thread
    (a fork copies no other thread, and a lock one of them held would hang the child); elsewhere
    (Windows) :meth:`result` is None and this process composes."""

    def __init__(self, name: str, overrides: list[str], argv: list[str], timeout_s: float = 120.0):
        self.pid = self.read = None
        self.deadline = time.monotonic() + timeout_s
        if not sys.platform.startswith("linux") or not hasattr(os, "fork") or threading.active_count() > 1:
            return
        read, write = os.pipe()
        held = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT, signal.SIGTERM})
        try:
            pid = os.fork()
        except OSError:
            signal.pthread_sigmask(signal.SIG_SETMASK, held)
            os.close(read)
            os.close(write)
            return
        if pid == 0:  # the child: compose, send, leave without running the parent's exit code
            _child(name, overrides, argv, read, write, held)
        signal.pthread_sigmask(signal.SIG_SETMASK, held)  # an interrupt held meanwhile arrives here
        os.close(write)
        self.pid, self.read = pid, read

    def result(self) -> ComposedRun | None:
        """The child's composed run; raises its refusal; None when this process must compose
        (no child, a child that failed, or one that said nothing before the deadline)."""
        if self.pid is None:
            return None
        fd, self.read = self.read, None
        parts, poll = [], select.poll()
        poll.register(fd, select.POLLIN)
        try:
            while True:
                left = self.deadline - time.monotonic()
                if left <= 0 or not poll.poll(left * 1e3):
                    return None  # close() stops the child
                part = os.read(fd, 1 << 16)
                if not part:
                    break
                parts.append(part)
        except OSError:
            return None
        finally:
            os.close(fd)
        try:
            status = os.waitpid(self.pid, 0)[1]
        except ChildProcessError:
            status = None
        self.pid = None
        if status is None or not os.WIFEXITED(status) or os.WEXITSTATUS(status) != 0 or not parts:
            return None
        try:
            kind, payload = pickle.loads(b"".join(parts))
        except (pickle.UnpicklingError, EOFError, ValueError, TypeError, AttributeError):
            return None
        if kind == "refused":
            *error, out, err = payload
            show((out, err))
            raise ParameterError(*error)
        return payload if kind == "composed" else None

    def close(self) -> None:
        """Stop and reap a child whose result is not wanted (an interrupt, an error here);
        nothing to do after :meth:`result`."""
        if self.read is not None:
            os.close(self.read)
            self.read = None
        if self.pid is not None:
            try:
                os.kill(self.pid, signal.SIGKILL)
                os.waitpid(self.pid, 0)
            except OSError:
                pass
            self.pid = None


class StartUp:
    """A single run's start: the garbage collector off (start-up allocates much and frees
    little), the configuration composed ahead in a child (:class:`ComposeAhead`); then
    :meth:`composed` loads the command beside it and collects the run, and :meth:`close`
    undoes it. While the run runs, what start-up loaded is frozen (no collection scans it
    again: about 0.1 s of a short run)."""

    def __init__(self, name: str, overrides: list[str], argv: list[str]):
        self.name, self.overrides, self.argv = name, overrides, argv
        self.gc_was_enabled, self.frozen = gc.isenabled(), False
        gc.disable()
        self.ahead = ComposeAhead(name, overrides, argv)

    def composed(self, load) -> ComposedRun:
        """``load()`` (the command's imports) while the child composes; the composed run
        (ParameterError when it does not compose)."""
        try:
            load()
            if self.name in KERNEL_COMMANDS:
                warm_numba()
            run = self.ahead.result()
            if run is None:
                run = compose_run(self.name, self.overrides, self.argv)
            else:
                show(run.said)
            return run
        finally:
            self.ahead.close()
            self._started()

    def _started(self) -> None:
        if self.gc_was_enabled and not gc.isenabled():
            gc.freeze()
            self.frozen = True
            gc.enable()

    def close(self, unfreeze: bool = True) -> None:
        """Stop the child; the collector as it was (``unfreeze=False``: what start-up loaded
        stays frozen, for a process about to exit)."""
        self.ahead.close()
        if self.frozen and unfreeze:
            gc.unfreeze()
            self.frozen = False
        if self.gc_was_enabled:
            gc.enable()


def _child(name: str, overrides: list[str], argv: list[str], read: int, fd: int, held) -> None:
    code = 1
    try:
        os.close(read)
        signal.signal(signal.SIGINT, signal.SIG_DFL)  # an interrupt ends the child at once
        signal.signal(signal.SIGTERM, signal.SIG_DFL)
        signal.pthread_sigmask(signal.SIG_SETMASK, held)
        quiet = os.open(os.devnull, os.O_RDWR)
        for std in (0, 1, 2):  # the caller's terminal or pipes are the parent's alone
            os.dup2(quiet, std)
        sys.stdout, sys.stderr = io.StringIO(), io.StringIO()  # Hydra's warnings: shown by the parent
        try:
            run = compose_run(name, overrides, argv)
            run.said = (sys.stdout.getvalue(), sys.stderr.getvalue())
            out = ("composed", run)
        except ParameterError as e:
            out = ("refused", (e.key, e.value, e.reason, sys.stdout.getvalue(), sys.stderr.getvalue()))
        data = pickle.dumps(out)
        pickle.loads(data)  # the parent must be able to read it back
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        code = 0
    except BaseException:  # noqa: BLE001 - the parent composes again and reports it
        pass
    finally:
        os._exit(code)


def show(said: tuple) -> None:
    """Print what the child's composing printed, to this process's streams."""
    out, err = said
    if out:
        sys.stdout.write(out)
    if err:
        sys.stderr.write(err)


def limit_blas_threads() -> None:
    """One BLAS / OpenMP / numba thread per process unless the user said otherwise (runs
    are parallel over cases); set before numpy loads, and before the child composes (a
    config may read these variables)."""
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
        os.environ.setdefault(var, "1")


def warm_numba() -> None:
    """Compile a one-line function: numba's first compilation in a process sets up its
    typing and lowering registries (about 0.2 s), which every kernel load needs."""
    import numba

    numba.njit("float64(float64)", nogil=True)(_plus_one)


def _plus_one(x):
    return x + 1.0
