"""Scenarios of catstudy.startup run in a fresh interpreter (tests/test_startup.py): a
fork needs a process with one thread, which a test process that ran other tests is not."""
import json
import os
import sys
import threading
import time
from pathlib import Path

from catstudy import startup
from catstudy.cli import hydra_argv
from catstudy.errors import ParameterError


def _argv(tmp, *extra):
    argv = ["model=NSWC", "speeds_kmh=[200,250]", "pantograph.m1=7.25", f"hydra.run.dir={tmp / 'run'}",
            f"store.path={tmp / 'st'}", *extra]
    return hydra_argv("sweep", argv), argv


def _ahead(*args, **kw):
    """(forked, result or the refusal's fields)"""
    ahead = startup.ComposeAhead("sweep", *args, **kw)
    forked = ahead.pid is not None
    try:
        try:
            got = ahead.result()
        except ParameterError as e:
            got = ("refused", e.key, e.value, e.reason)
    finally:
        ahead.close()
    return forked, got


def _plain(run):
    return None if run is None else {"task": run.task, "out_dir": str(run.out_dir), "record": run.record,
                                     "said": list(run.said)}


def same(tmp):
    forked, child = _ahead(*_argv(tmp))  # first: the child of a cold process, as the CLI's
    here = startup.compose_run("sweep", *_argv(tmp))
    null = startup.compose_run("sweep", *_argv(tmp, "hydra.output_subdir=null"))
    return {"forked": forked, "child": _plain(child), "here": _plain(here), "null_record": null.record}


def refusal(tmp):
    forked, child = _ahead(*_argv(tmp, "model=NSCW"))
    try:
        startup.compose_run("sweep", *_argv(tmp, "model=NSCW"))
        here = None
    except ParameterError as e:
        here = ("refused", e.key, e.value, e.reason)
    return {"forked": forked, "child": list(child), "here": list(here)}


def _patched(compose):
    startup.compose_run = compose  # the fork copies the patched module
    return _ahead([], [])


def raises(tmp):
    def compose(*args):
        raise RuntimeError("not a refusal")

    forked, got = _patched(compose)
    return {"forked": forked, "got": got}


def dies(tmp):
    forked, got = _patched(lambda *args: os._exit(3))
    return {"forked": forked, "got": got}


def talks(tmp):
    def compose(*args):
        print("from the child")
        print("a warning", file=sys.stderr)
        return startup.ComposedRun({"a": 1}, Path("/nowhere"))

    forked, got = _patched(compose)
    return {"forked": forked, "got": _plain(got)}


def unwanted(tmp):
    startup.compose_run = lambda *args: time.sleep(60)
    ahead = startup.ComposeAhead("sweep", [], [])
    pid, t0 = ahead.pid, time.monotonic()
    ahead.close()
    try:
        os.waitpid(pid, os.WNOHANG)
        reaped = False
    except ChildProcessError:
        reaped = True
    return {"forked": pid is not None, "close_s": time.monotonic() - t0, "reaped": reaped}


def timeout(tmp):
    startup.compose_run = lambda *args: time.sleep(60)
    t0 = time.monotonic()
    forked, got = _ahead([], [], timeout_s=0.5)
    return {"forked": forked, "got": got, "wait_s": time.monotonic() - t0}


def beside_a_thread(tmp):
    release = threading.Event()
    other = threading.Thread(target=release.wait)
    other.start()
    try:
        ahead = startup.ComposeAhead("sweep", *_argv(tmp))
        return {"forked": ahead.pid is not None, "got": ahead.result()}
    finally:
        release.set()
        other.join()


if __name__ == "__main__":
    name, tmp = sys.argv[1], Path(sys.argv[2])
    print(json.dumps(globals()[name](tmp)))
