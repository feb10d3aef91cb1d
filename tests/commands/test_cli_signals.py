"""Every command ends cleanly when it is stopped from outside: SIGTERM exits 143 (128 + 15), and a
reader that closes stdout early (``bellerophon nominal | head -1``) ends it quietly with 141
(128 + SIGPIPE), without a traceback."""
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from synthetic import make_campaign_dir

ROOT = Path(__file__).resolve().parents[2]
SMALL = ROOT / "tests" / "data" / "small.toml"


def _bellerophon():
    return f"{sys.executable} -m bellerophon"


def _clean(stderr):
    for word in ("Traceback", "BrokenPipeError", "Exception ignored"):
        assert word not in stderr, stderr


@pytest.mark.parametrize("command", [
    "nominal --no-plot --out {tmp}/nominal",
    "info",
    "montecarlo --campaign {small} -n 2 --jobs 1 --out {tmp}/mc",
], ids=["nominal", "info", "montecarlo"])
def test_a_reader_that_closes_the_pipe_ends_the_command_quietly(tmp_path, command):
    # head -1 takes the echoed line and exits at once: every line bellerophon prints after that
    # meets a closed pipe (with `bellerophon ... | head -1` alone, head may read everything first)
    line = f"{_bellerophon()} {command.format(tmp=tmp_path, small=SMALL)}"
    proc = subprocess.run(["bash", "-c", f"set -o pipefail; {{ echo first; {line}; }} | head -1"],
                          capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert proc.stdout == "first\n"
    _clean(proc.stderr)
    assert proc.returncode == 141, proc.stderr


def test_nominal_into_head_prints_its_first_line(tmp_path):
    proc = subprocess.run(["bash", "-c", f"set -o pipefail; {_bellerophon()} nominal --no-plot "
                                         f"--out {tmp_path / 'n'} | head -1"],
                          capture_output=True, text=True, timeout=300)
    assert proc.stdout.startswith("B1: orbit") and proc.stdout.count("\n") == 1
    _clean(proc.stderr)
    assert proc.returncode in (0, 141), proc.stderr


def _terminate_once(args, ready, tmp_path, timeout=120):
    """Start ``bellerophon ARGS``, wait until ``ready`` exists (the command has started its
    work: the output directory is made before it), send SIGTERM; returns the finished process."""
    proc = subprocess.Popen([sys.executable, "-m", "bellerophon"] + args, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, cwd=tmp_path)
    deadline = time.monotonic() + timeout
    while not ready.exists():
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, "the command never started"
        time.sleep(0.01)
    os.kill(proc.pid, signal.SIGTERM)
    out, err = proc.communicate(timeout=timeout)
    return proc.returncode, err


def test_sigterm_stops_nominal_with_143(tmp_path):
    out = tmp_path / "nominal"
    # a 10 kHz autopilot makes the flight last seconds: the signal lands in the middle of it
    code, err = _terminate_once(["nominal", "--no-plot", "--out", str(out),
                                 "--set", "simulation.gnc_rate_powered_Hz=10000",
                                 "--set", "simulation.gnc_rate_coast_Hz=10000"], out, tmp_path)
    assert code == 143, err
    assert err == "bellerophon: terminated (SIGTERM)\n"
    assert not (out / "summary.json").exists()


def test_sigterm_stops_report_with_143(tmp_path):
    run_dir = tmp_path / "mc"
    make_campaign_dir(run_dir, n=2000, history_runs=60)
    out = tmp_path / "report"
    code, err = _terminate_once(["report", str(run_dir), "--out", str(out)], out, tmp_path)
    assert code == 143, err
    assert err == "bellerophon: terminated (SIGTERM)\n"
    assert not (out / "report.html").exists()


def test_ctrl_c_still_exits_130(monkeypatch, capsys):
    from bellerophon import cli
    from bellerophon.commands import info

    def interrupted(args):
        raise KeyboardInterrupt

    monkeypatch.setattr(info, "run", interrupted)
    before = signal.getsignal(signal.SIGTERM)
    assert cli.main(["info"]) == 130
    assert capsys.readouterr().err == "bellerophon: interrupted\n"
    assert signal.getsignal(signal.SIGTERM) is before             # main puts the old handler back
