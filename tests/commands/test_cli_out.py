"""Output directories and ``--history-dt`` are checked before any work: a bad ``--out`` (a
regular file, a place under /proc, a read-only directory) or a bad interval is one line naming
it, exit 2, and no flight is flown and no figure drawn."""
import os
import subprocess
import sys

import pytest

from bellerophon.figures import campaign
from bellerophon.cli import main
from bellerophon.flight import simulate
from synthetic import make_campaign_dir


def _no_work(monkeypatch):
    def refuse(*args, **kwargs):
        raise AssertionError("work started before --out was checked")
    monkeypatch.setattr(simulate, "run_flight", refuse)
    monkeypatch.setattr(campaign, "histogram_figure", refuse)


def _bad_out(kind, tmp_path):
    """(path given as --out, the path the message must name)."""
    if kind == "regular_file":
        f = tmp_path / "taken"
        f.write_text("a file, not a directory\n")
        return f, f
    if kind == "under_regular_file":
        f = tmp_path / "taken"
        f.write_text("a file, not a directory\n")
        return f / "sub", f / "sub"
    if kind == "proc":
        return "/proc/bellerophon-out", "/proc/bellerophon-out"
    d = tmp_path / "read_only"
    d.mkdir()
    d.chmod(0o555)
    return d / "out", d / "out"


KINDS = ["regular_file", "under_regular_file", "proc",
         pytest.param("read_only", marks=pytest.mark.skipif(os.geteuid() == 0, reason="root ignores permissions"))]


@pytest.mark.parametrize("kind", KINDS)
def test_nominal_checks_out_before_flying(tmp_path, capsys, monkeypatch, kind):
    out, named = _bad_out(kind, tmp_path)
    _no_work(monkeypatch)
    assert main(["nominal", "--no-plot", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"bellerophon: error: {named}: --out: a director") and err.count("\n") == 1, err


@pytest.mark.parametrize("kind", KINDS)
def test_report_checks_out_before_drawing(tmp_path, capsys, monkeypatch, kind):
    run_dir = tmp_path / "mc"
    make_campaign_dir(run_dir, n=30, history_runs=0)
    out, named = _bad_out(kind, tmp_path)
    _no_work(monkeypatch)
    assert main(["report", str(run_dir), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"bellerophon: error: {named}: --out: a director") and err.count("\n") == 1, err


def test_a_bad_out_from_a_real_process_has_no_traceback(tmp_path):
    taken = tmp_path / "taken"
    taken.write_text("x\n")
    proc = subprocess.run([sys.executable, "-m", "bellerophon", "nominal", "--out", str(taken)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert proc.stderr == (f"bellerophon: error: {taken}: --out: a directory to write into "
                           "(this is an existing file, not a directory)\n")
    assert taken.read_text() == "x\n"


def test_out_is_made_and_left_without_a_probe(tmp_path, monkeypatch):
    out = tmp_path / "a" / "b"
    calls = []
    monkeypatch.setattr(simulate, "run_flight", lambda *a, **k: calls.append(sorted(os.listdir(out))) or 1 / 0)
    with pytest.raises(ZeroDivisionError):
        main(["nominal", "--no-plot", "--out", str(out)])
    # made, probed, locked and staged when the flight starts; a failed flight leaves only the lock
    assert len(calls) == 1 and calls[0][0] == ".lock" and len(calls[0]) == 2 and calls[0][1].startswith(".staging-")
    assert os.listdir(out) == [".lock"]


@pytest.mark.parametrize("value, expected", [
    ("inf", ("positive, finite", "got inf")),
    ("nan", ("positive, finite", "got nan")),
    ("0", ("positive, finite", "got 0.0")),
    ("-0.1", ("positive, finite", "got -0.1")),
    ("1e-6", ("at least 0.0015 s", "max_flight_time_s 3000 s")),      # 3000 s / 2e6 rows
])
def test_history_dt_is_checked_before_flying(tmp_path, capsys, monkeypatch, value, expected):
    _no_work(monkeypatch)
    out = tmp_path / "out"
    assert main(["nominal", "--no-plot", "--history-dt", value, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("bellerophon: error: <command line>: --history-dt: ") and err.count("\n") == 1, err
    assert all(e in err for e in expected), err
    assert not out.exists()


def test_history_dt_bound_follows_the_flight_time(tmp_path, capsys, monkeypatch):
    _no_work(monkeypatch)
    code = main(["nominal", "--no-plot", "--history-dt", "0.001", "--set", "simulation.max_flight_time_s=4000",
                 "--out", str(tmp_path / "out")])
    assert code == 2 and "at least 0.002 s: max_flight_time_s 4000 s" in capsys.readouterr().err
