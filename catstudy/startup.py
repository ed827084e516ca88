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
    Nothing is forked but on Linux and in a process with one thread (a fork copies no other
    thread, and a lock one of them held would hang the child)."""

    def __init__(self, name: str, overrides: list[str], argv: list[str]):
        self.pid = self.read = None
        if not sys.platform.startswith("linux") or threading.active_count() > 1:
            return
        read, write = os.pipe()
        try:
            pid = os.fork()
        except OSError:
            os.close(read)
            os.close(write)
            return
        if pid == 0:  # the child: compose, send, leave without running the parent's exit code
            os.close(read)
            _child(name, overrides, argv, write)
        os.close(write)
        self.pid, self.read = pid, read

    def result(self, timeout_s: float = 60.0) -> ComposedRun | None:
        """The child's composed run; raises its refusal; None when this process must compose
        (no child, a child that failed, or one that said nothing within ``timeout_s``)."""
        if self.pid is None:
            return None
        fd, self.read = self.read, None
        parts, deadline = [], time.monotonic() + timeout_s
        try:
            while True:
                left = deadline - time.monotonic()
                if left <= 0 or not select.select([fd], [], [], left)[0]:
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
        """Stop and reap a child whose result is not wanted (an interrupt, an error here)."""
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


def _child(name: str, overrides: list[str], argv: list[str], fd: int) -> None:
    code = 1
    try:
        signal.signal(signal.SIGINT, signal.SIG_DFL)  # an interrupt ends the child at once
        signal.signal(signal.SIGTERM, signal.SIG_DFL)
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


def warm_numba() -> None:
    """Compile a one-line function: numba's first compilation in a process sets up its
    typing and lowering registries (about 0.2 s), which every kernel load needs."""
    import numba

    numba.njit("float64(float64)", nogil=True)(_plus_one)


def _plus_one(x):
    return x + 1.0
