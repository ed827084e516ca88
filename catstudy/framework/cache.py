"""A folder of named array bundles shared by every process of a study (the stiffness
tables of the 1-dof models, the FE catenary bases of :mod:`catstudy.catenary.fe.cms` and
:mod:`catstudy.catenary.fe.modal`), and the same interface kept in memory.

``DirectoryCache(folder).get_or_build(name, build)`` returns the arrays stored under
``name``, or calls ``build()`` (-> dict of arrays), stores its result and returns it;
``get(name)`` only reads (and creates nothing), ``put(name, arrays)`` stores unless another
process already did. The folder is created by the first write, so a run refused before
any work leaves nothing behind.

- An entry is a folder ``<name>/`` of ``.npy`` files (one per array) and a
  ``manifest.json`` naming each array with its shape, dtype and checksum; arrays load
  memory-mapped (cheap, and shared between the processes of one machine), copy-on-write
  (``mmap_mode='c'``: nothing ever reaches the file). Writable like the arrays a basis
  is built with, they are of the same numba type: a read-only array would make numba
  compile every FE kernel a second time (13 s for cms, 8 s for modal, per fresh cache).
- It is written under a temporary name in the cache folder, then renamed: readers never
  see part of an entry.
- One builder at a time per name: an OS lock on ``<name>.lock`` (:class:`filelock.FileLock`:
  ``flock`` on POSIX, ``msvcrt.locking`` on Windows, released by the system when its holder
  dies, so a killed builder blocks no one); a second process waits for the lock, then loads
  what the first one stored.
- An entry that does not read back (missing or truncated file, checksum or manifest
  mismatch) is moved to ``quarantine/`` with one warning and built again.
- A small in-process memo keeps the last few entries.

:class:`LayeredCache` puts a store's cache in front of this machine's, which keeps the small
entries a process computed (stiffness tables, up to 1 MB) for every store on the machine.

It imports no other framework module.
"""
from __future__ import annotations

import hashlib
import json
import os
import re
import shutil
import time
import uuid
import warnings
from collections import OrderedDict
from contextlib import contextmanager
from pathlib import Path
from typing import Callable

import numpy as np

MANIFEST = "manifest.json"
_NAME = re.compile(r"^[A-Za-z0-9_.-]+$")
_FORMAT = 1


class DirectoryCache:
    """Array bundles under ``folder`` (created if needed); ``folder=None`` keeps them in
    the in-process memo only. ``memo_size``: entries the memo keeps."""

    def __init__(self, folder, memo_size: int = 4):
        self.folder = None if folder is None else Path(folder)
        self.memo_size = int(memo_size)
        self._memo: OrderedDict = OrderedDict()

    def __repr__(self) -> str:
        return f"DirectoryCache({str(self.folder)!r})"

    def __getstate__(self):  # a worker gets the folder, not this process's memo
        return {"folder": self.folder, "memo_size": self.memo_size}

    def __setstate__(self, state):
        self.__init__(state["folder"], state["memo_size"])

    def get_or_build(self, name: str, build: Callable[[], dict]) -> dict:
        """The arrays stored under ``name``; built (once across processes) when absent."""
        _check_name(name)
        if name in self._memo:
            self._memo.move_to_end(name)
            return self._memo[name]
        arrays = None if self.folder is None else self._load_or_build(name, build)
        if arrays is None:
            arrays = _checked(build(), name)
        self._remember(name, arrays)
        return arrays

    def get(self, name: str) -> dict | None:
        """The arrays stored under ``name``, or None; creates nothing."""
        _check_name(name)
        if name in self._memo:
            return self._memo[name]
        if self.folder is None:
            return None
        arrays, _ = self._load(self.folder / name)
        if arrays is not None:
            self._remember(name, arrays)
        return arrays

    def put(self, name: str, arrays: dict) -> None:
        """Store ``arrays`` under ``name`` unless another process already did."""
        _check_name(name)
        arrays = _checked(arrays, name)
        if self.folder is not None:
            self._load_or_build(name, lambda: arrays)
        self._remember(name, arrays)

    def _remember(self, name, arrays):
        self._memo[name] = arrays
        while len(self._memo) > self.memo_size:
            self._memo.popitem(last=False)

    def _load_or_build(self, name, build):
        path = self.folder / name
        arrays, _ = self._load(path)
        if arrays is not None:
            return arrays
        with self._lock(name):  # damage is dealt with under the lock only: a reader never moves a fresh entry
            arrays, why = self._load(path)  # built by another process while we waited?
            if arrays is not None:
                return arrays
            if why is not None:
                self._quarantine(path, why)
            self._remove_stale_temporaries(name)
            arrays = _checked(build(), name)
            self._write(path, arrays)
            loaded, _ = self._load(path)
            return arrays if loaded is None else loaded

    @contextmanager
    def _lock(self, name):
        self.folder.mkdir(parents=True, exist_ok=True)
        from filelock import FileLock  # here: a run that finds every entry stored never pays its import (about 20 ms)

        with FileLock(self.folder / f"{name}.lock"):
            yield

    @staticmethod
    def _load(path: Path):
        """(arrays, None), or (None, None) when there is no entry, or (None, why) when it
        does not read back as its manifest says."""
        if not path.exists():
            return None, None
        try:
            manifest = json.loads((path / MANIFEST).read_text())
            if manifest.get("format") != _FORMAT:
                raise ValueError(f"format {manifest.get('format')!r}")
            out = {}
            for key, meta in manifest["arrays"].items():
                a = np.load(path / meta["file"], mmap_mode="c", allow_pickle=False)
                if list(a.shape) != meta["shape"] or str(a.dtype) != meta["dtype"]:
                    raise ValueError(f"{meta['file']}: shape {a.shape} {a.dtype}, "
                                     f"manifest {meta['shape']} {meta['dtype']}")
                if _digest(a) != meta["blake2b"]:
                    raise ValueError(f"{meta['file']}: checksum mismatch")
                out[key] = np.asarray(a)
            return out, None
        except (OSError, ValueError, KeyError, TypeError, AttributeError, json.JSONDecodeError) as e:
            return None, f"{type(e).__name__}: {e}"

    def _quarantine(self, path: Path, why: str):
        """Move a damaged entry out of the way, with one warning."""
        target = self.folder / "quarantine" / f"{path.name}.{time.strftime('%Y%m%dT%H%M%S')}.{uuid.uuid4().hex[:8]}"
        target.parent.mkdir(exist_ok=True)
        os.rename(path, target)
        warnings.warn(f"FE cache entry {path} does not read back ({why}); moved to {target}, building it again",
                      stacklevel=5)

    def _remove_stale_temporaries(self, name):
        """Temporaries of ``name`` left by a writer that died (we hold its lock)."""
        for tmp in self.folder.glob(f".{name}.tmp-*"):
            shutil.rmtree(tmp, ignore_errors=True)

    def _write(self, path: Path, arrays: dict):
        tmp = self.folder / f".{path.name}.tmp-{os.getpid()}-{uuid.uuid4().hex[:8]}"
        tmp.mkdir()
        try:
            meta = {}
            for i, (key, a) in enumerate(arrays.items()):
                fname = f"{i:03d}.npy"
                np.save(tmp / fname, a, allow_pickle=False)
                meta[key] = {"file": fname, "shape": list(a.shape), "dtype": str(a.dtype), "blake2b": _digest(a)}
            (tmp / MANIFEST).write_text(json.dumps({"format": _FORMAT, "arrays": meta}, indent=1))
            for f in tmp.iterdir():
                with open(f, "rb") as fh:
                    os.fsync(fh.fileno())
            os.rename(tmp, path)
        except BaseException:
            shutil.rmtree(tmp, ignore_errors=True)
            raise


class MemoryCache(DirectoryCache):
    """The same interface kept in this process only (no store): nothing is written."""

    def __init__(self, memo_size: int = 64):
        super().__init__(None, memo_size)

    def __getstate__(self):  # a worker without a store gets what this process built
        return {"memo": dict(self._memo), "memo_size": self.memo_size}

    def __setstate__(self, state):
        self.__init__(state["memo_size"])
        self._memo.update(state["memo"])


class LayeredCache:
    """A store's cache in front of this machine's (:func:`machine_cache_folder`): an entry is
    read from the store's, else from the machine's; what is stored goes into the store's,
    and an entry of at most ``small_bytes`` (a 1-dof stiffness table is a few kB, an S0
    uplift a few bytes; FE bases are usually far larger) that this process computed goes
    into the machine's as well, so that a new store on the same line reuses it instead of
    running the nested Newton again. Both folders are per physics version, so nothing other
    code computed is reused. The machine's cache is a convenience: when it cannot be read
    or written (permissions, a full disk) one warning says so and this process goes on with
    the store's alone."""

    def __init__(self, store: DirectoryCache, machine: DirectoryCache | None, small_bytes: int = 1_000_000):
        self.store, self.machine, self.small_bytes = store, machine, int(small_bytes)

    def __repr__(self) -> str:
        return f"LayeredCache({self.store!r}, {self.machine!r})"

    def _small(self, arrays: dict) -> bool:
        return self.machine is not None and sum(np.asarray(a).nbytes for a in arrays.values()) <= self.small_bytes

    def _machine(self, what, *args):
        """``self.machine.<what>(*args)``, or None once the machine cache has failed here."""
        if self.machine is None:
            return None
        try:
            return getattr(self.machine, what)(*args)
        except OSError as e:
            warnings.warn(f"the machine cache {self.machine.folder} is not usable ({type(e).__name__}: {e}); "
                          "going on with the store's cache only", stacklevel=3)
            self.machine = None
            return None

    def get(self, name: str) -> dict | None:
        """The arrays stored under ``name`` in either cache, or None; creates nothing."""
        arrays = self.store.get(name)
        return arrays if arrays is not None else self._machine("get", name)

    def put(self, name: str, arrays: dict) -> None:
        """Store ``arrays`` (computed by the caller) in the store's cache, and a small entry
        in the machine's."""
        self.store.put(name, arrays)
        if self._small(arrays):
            self._machine("put", name, arrays)

    def get_or_build(self, name: str, build: Callable[[], dict]) -> dict:
        built = []

        def from_machine_or_build():
            found = self._machine("get", name)
            if found is None:
                found = build()
                built.append(True)
            return found

        arrays = self.store.get_or_build(name, from_machine_or_build)
        if built and self._small(arrays):  # only what this process computed: a store never seeds the machine
            self._machine("put", name, arrays)
        return arrays


def machine_cache_folder() -> Path | None:
    """This machine's cache of small shared data: ``$CATSTUDY_CACHE_DIR``, else
    ``$XDG_CACHE_HOME/catstudy/shared``, else ``~/.cache/catstudy/shared`` (relative values
    are ignored, as the XDG specification says). None when there is no home folder or the
    folder could not be made there; nothing is created here (the first entry creates it)."""
    own = os.environ.get("CATSTUDY_CACHE_DIR")
    xdg = os.environ.get("XDG_CACHE_HOME")
    if own and os.path.isabs(own):
        folder = Path(own)
    elif xdg and os.path.isabs(xdg):
        folder = Path(xdg) / "catstudy" / "shared"
    else:
        home = os.path.expanduser("~")
        if not home or home.startswith("~") or not os.path.isabs(home) or home == "/":
            return None
        folder = Path(home) / ".cache" / "catstudy" / "shared"
    probe = folder
    try:
        while not probe.exists():
            if probe.parent == probe:
                return None
            probe = probe.parent
        return folder if probe.is_dir() and os.access(probe, os.W_OK | os.X_OK) else None
    except OSError:
        return None


def _check_name(name) -> None:
    if not isinstance(name, str) or not _NAME.match(name) or name.startswith("."):
        raise ValueError(f"cache entry name {name!r}: letters, digits, '_', '-', '.' only")


def _checked(arrays, name) -> dict:
    if not isinstance(arrays, dict) or not all(isinstance(k, str) for k in arrays):
        raise TypeError(f"the builder of cache entry {name!r} must return a dict of named arrays")
    out = {k: np.asarray(v) for k, v in arrays.items()}
    bad = [k for k, v in out.items() if v.dtype == object]
    if bad:
        raise TypeError(f"cache entry {name!r}: {bad[0]!r} is not a numeric array")
    return out


def _digest(a: np.ndarray) -> str:
    return hashlib.blake2b(np.ascontiguousarray(a).view(np.uint8).ravel().data, digest_size=16).hexdigest()
