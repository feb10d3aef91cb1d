"""A command's output directory (``--out``): one command at a time, and replaced as a whole.

* Lock: a command holds an exclusive ``fcntl.flock`` on ``OUT/.lock`` (which holds its PID) from
  before it writes anything until it ends; the kernel releases it when the process exits, however
  it exits. A second command on the same directory is refused at once with one
  :class:`~bellerophon.errors.InputError` naming the directory and the PID that holds it.
* Replaced as a whole (:func:`command_output`, for the one-flight commands): the new results are
  written into a fresh ``OUT/.staging-NANOSECONDS/``; only when the command has written all of
  them are they moved into ``OUT``, after the files of the earlier run are moved aside and deleted.
  ``OUT/.bellerophon.json`` records which command wrote which files, so a later run removes
  exactly those (and nothing else a user keeps there), and no file of an earlier flight is left
  beside a new one. A command that fails leaves the earlier results as they were.
"""
from __future__ import annotations

import contextlib
import json
import os
import shutil
import time
from pathlib import Path

from bellerophon.errors import InputError
from bellerophon.tables import prepare_out_dir

LOCK = ".lock"
RECORD = ".bellerophon.json"
STAGING_PREFIX = ".staging-"


@contextlib.contextmanager
def locked(out):
    """Hold the exclusive lock of the output directory ``out`` (which must exist)."""
    import fcntl

    path = Path(out) / LOCK
    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.pread(fd, 32, 0).decode(errors="replace").strip() or "unknown"
            raise InputError(out, "--out", f"a directory no other command is writing (process {holder} "
                             f"holds its lock {path}; wait for it to end or choose another --out)") from None
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        yield
    finally:
        os.close(fd)                              # releases the lock


def recorded_files(out):
    """The files the earlier command recorded in ``OUT/.bellerophon.json`` (plain names only)."""
    try:
        files = json.loads((Path(out) / RECORD).read_text()).get("files")
    except (OSError, ValueError, AttributeError):
        return []
    if not isinstance(files, list):
        return []
    return [f for f in files if isinstance(f, str) and f == Path(f).name and not f.startswith(".")]


@contextlib.contextmanager
def command_output(out, command, key="--out"):
    """Give ``command`` a staging directory to write its results into; on a normal exit, its files
    replace the earlier run's in ``out`` (see the module docstring). Yields the staging Path."""
    out = prepare_out_dir(out, key)
    with locked(out):
        stage = out / f"{STAGING_PREFIX}{time.time_ns()}"
        stage.mkdir()
        try:
            yield stage
            _replace(out, stage, command)
        finally:
            shutil.rmtree(stage, ignore_errors=True)


def _replace(out, stage, command):
    new = sorted(p.name for p in stage.iterdir())
    old = dict.fromkeys([*recorded_files(out), *new])
    trash = out / f".old-{time.time_ns()}"
    trash.mkdir()
    try:
        for name in old:
            if (out / name).exists() or (out / name).is_symlink():
                os.replace(out / name, trash / name)
        for name in new:
            os.replace(stage / name, out / name)
        tmp = stage.with_name(stage.name + ".record")
        tmp.write_text(json.dumps({"command": command, "files": new}, indent=1) + "\n")
        os.replace(tmp, out / RECORD)
    finally:
        shutil.rmtree(trash, ignore_errors=True)
