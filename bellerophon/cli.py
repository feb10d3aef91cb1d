"""The ``bellerophon`` command line: one subcommand per module of :mod:`bellerophon.commands`.

Progress and summaries go to stderr/stdout; results go to files under ``--out``.
Bad input prints one line naming the file, the key and what was expected, and exits 2.
"""
import argparse
import importlib
import re
import sys

from bellerophon.commands import COMMANDS
from bellerophon.errors import InputError
from bellerophon.version import package_version

DESCRIPTION = ("Launch-vehicle (and aircraft) 6DOF flight, Monte Carlo dispersion campaigns and their analysis. "
               "Commands: " + ", ".join(COMMANDS) + "; `bellerophon COMMAND --help` for each.")


def _module(name):
    return importlib.import_module(f"bellerophon.commands.{name.replace('-', '')}")


def _plain(doc):
    """A command module's docstring as ``--help`` text: without reST markup (````x````, :func:`x`)."""
    return re.sub(r":[a-z]+:`~?([^`]+)`", r"\1", (doc or "").strip()).replace("``", "")


def _parser():
    """The top-level parser and {command: its subparser}."""
    p = argparse.ArgumentParser(prog="bellerophon", description=DESCRIPTION)
    p.add_argument("--version", action="version", version=f"bellerophon {package_version()}")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")
    parsers = {}
    for name in COMMANDS:
        module = _module(name)
        parsers[name] = sub.add_parser(name, help=module.HELP, description=_plain(module.__doc__) or None,
                                       formatter_class=argparse.RawDescriptionHelpFormatter)
        module.add_arguments(parsers[name])
    return p, parsers


def _parse(argv):
    """Parse ``argv``; an unknown argument is reported with its own command's usage (exit 2)."""
    parser, parsers = _parser()
    args, extra = parser.parse_known_args(argv)
    if extra:
        parsers[args.command].error("unrecognized arguments: " + " ".join(extra))
    return args


def main(argv=None):
    """Run one command; returns its exit status.

    0: done. 1: a montecarlo ``--strict`` failure, or a file could not be written (one line
    naming the path). 2: bad input (one line naming the file, the key and what was expected; a
    bad ``--out`` is found before any work). 130: Ctrl-C. 141: stdout was closed early
    (``bellerophon nominal | head``: quiet, no traceback). 143: SIGTERM.
    """
    import os

    from bellerophon.signals import interruptible

    args = _parse(argv)
    try:
        with interruptible():
            status = _module(args.command).run(args)
            sys.stdout.flush()              # a reader that went away shows here, not at exit
        return status
    except InputError as err:
        print(f"bellerophon: error: {err}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        # stdout's reader closed the pipe: stop quietly; point stdout at /dev/null so that the
        # interpreter's last flush does not raise again
        with open(os.devnull, "wb") as devnull:
            os.dup2(devnull.fileno(), sys.stdout.fileno())
        return 141
    except OSError as err:
        where = err.filename if err.filename is not None else "(output)"
        print(f"bellerophon: error: {where}: {err.strerror or err}", file=sys.stderr)
        return 1
    except KeyboardInterrupt as err:
        status = getattr(err, "exit_status", 130)
        print("bellerophon: " + ("terminated (SIGTERM)" if status == 143 else "interrupted"), file=sys.stderr)
        return status


def entry():
    """The ``bellerophon`` executable: :func:`main`, then exit. A finished command first stops its
    local worker pool, if it started one (the idle workers are ended rather than left to their
    own teardown), and freezes the garbage collector's objects: the interpreter's last collections
    would otherwise walk every object numba, pandas and pyarrow made (0.2 s, as much as flying 70
    3DOF runs). An interrupted command (130, 143) ends with ``os._exit`` after flushing its
    output, skipping the interpreter's teardown, which can crash when the signal landed inside a C
    extension (docs: bellerophon/signals.py)."""
    import gc
    import os

    status = main()
    if status in (130, 143):
        sys.stdout.flush()
        sys.stderr.flush()
        _end_child_processes()
        os._exit(status)
    pool = _local_pool()
    if pool is not None:
        pool.shutdown(wait=True, kill_workers=True)
    gc.freeze()
    sys.exit(status)


def _local_pool():
    """The executor of the local worker pool, or None when none was started (loky's reusable
    executor module is then not even loaded: nothing to import either)."""
    loky = sys.modules.get("joblib.externals.loky.reusable_executor")
    return None if loky is None else getattr(loky, "_executor", None)


def _end_child_processes(grace_s=2.0):
    """Stop this process's children (local Monte Carlo workers, their resource tracker) before an
    interrupted exit: a worker still starting up when the signal came would otherwise outlive the
    command, holding its output pipes open. The pool is told to stop first (no new worker is
    spawned), then every child gets SIGTERM, and SIGKILL after ``grace_s``; children that appear
    meanwhile are caught by looking again. Only after a local pool was started (the module of
    loky's reusable executor is loaded)."""
    import contextlib

    if "joblib.externals.loky.reusable_executor" not in sys.modules:
        return      # no local pool was started: nothing to stop, nothing more to allocate in a process
                    # whose signal may have landed in C code
    executor = _local_pool()
    if executor is not None:
        with contextlib.suppress(Exception):
            executor.shutdown(wait=False, kill_workers=True)
    try:
        import psutil
    except ImportError:            # psutil comes with dask.distributed; without it, nothing more to do
        return
    me = psutil.Process()
    for _ in range(3):
        children = me.children(recursive=True)
        if not children:
            return
        for child in children:
            with contextlib.suppress(psutil.Error):
                child.terminate()
        _, alive = psutil.wait_procs(children, timeout=grace_s)
        for child in alive:
            with contextlib.suppress(psutil.Error):
                child.kill()
