"""What ``bellerophon margins`` and ``bellerophon modes`` refuse (issue 17): each in one line
``bellerophon: error: ...`` naming the flag or key, exit 2, before any slice is linearised (and,
where the vehicle alone decides, before the nominal is flown)."""
from pathlib import Path

import pytest

from bellerophon.cli import main
from bellerophon.linear import aircraft, slices

RCAM = str(Path(__file__).resolve().parents[2] / "trajectories" / "rcam")


def _nothing_computed(monkeypatch, flight=True):
    """Make a flight (when ``flight``) and any linearisation fail the test if they start."""
    def boom(*a, **k):
        raise AssertionError("computed before the refusal")
    if flight:
        monkeypatch.setattr(slices, "fly", boom)
    monkeypatch.setattr(slices, "linearize", boom)
    monkeypatch.setattr(aircraft, "linearise", boom)


def _refused(capsys, argv, *words):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("bellerophon: error:"), err
    for w in words:
        assert w in err, err
    return err


@pytest.mark.parametrize("every", ["1e-6", "0.001"])
def test_margins_bounds_the_slice_count_up_front(tmp_path, capsys, monkeypatch, every):
    """``--every-s 1e-6`` planned millions of slices (3.7 GB, > 300 s): refused before the
    nominal is flown, stating the smallest spacing for this vehicle (one 50 Hz tick here)."""
    _nothing_computed(monkeypatch)
    err = _refused(capsys, ["margins", "--every-s", every, "--out", str(tmp_path / "m")], "--every-s",
                   "at least 0.02 s", "10000 slices")
    assert every in err.replace("1e-06", "1e-6")
    assert not (tmp_path / "m").exists()


@pytest.mark.parametrize("every", ["0", "-5", "nan", "inf"])
def test_margins_refuses_a_spacing_that_is_not_a_positive_number(tmp_path, capsys, monkeypatch, every):
    _nothing_computed(monkeypatch)
    _refused(capsys, ["margins", "--every-s", every, "--out", str(tmp_path / "m")], "--every-s")


def test_margins_refuses_a_time_past_the_burns(tmp_path, capsys, monkeypatch):
    """``--at-s 5000`` (and a time in a coast between burns) was silently dropped: refused, naming
    the burns' spans, after the nominal (which places them) and before any slice."""
    _nothing_computed(monkeypatch, flight=False)
    for t in ("5000", "300"):
        _refused(capsys, ["margins", "--every-s", "40", "--at-s", t, "--out", str(tmp_path / "m")], "--at-s",
                 "stage 1 0.00 - 61.46 s", "stage 3 539.48 - 596.75 s", f"got {t}")


@pytest.mark.parametrize("t", ["-1", "nan", "inf"])
def test_margins_refuses_a_time_that_is_not_one(tmp_path, capsys, monkeypatch, t):
    _nothing_computed(monkeypatch)
    _refused(capsys, ["margins", "--at-s", t, "--out", str(tmp_path / "m")], "--at-s")


def test_margins_with_every_tvc_gain_scale_zero_is_one_line(tmp_path, capsys, monkeypatch):
    """Every ``stageN.tvc.gain_scale`` 0 (no loop to break) ended in a ZeroDivisionError traceback:
    one line naming the keys, before the nominal is flown."""
    _nothing_computed(monkeypatch)
    sets = [a for k in (1, 2, 3) for a in ("--set", f"stage{k}.tvc.gain_scale=0")]
    _refused(capsys, ["margins", *sets, "--out", str(tmp_path / "m")],
             "stage1.tvc.gain_scale, stage2.tvc.gain_scale, stage3.tvc.gain_scale", "no loop to close or break")
    _refused(capsys, ["margins", "--set", "stage2.tvc.gain_scale=0", "--out", str(tmp_path / "m")],
             ": stage2.tvc.gain_scale:")


def test_modes_of_a_launcher_with_a_zero_gain_scale_is_one_line(tmp_path, capsys, monkeypatch):
    _nothing_computed(monkeypatch)
    _refused(capsys, ["modes", "--at-s", "25", "--set", "stage1.tvc.gain_scale=0", "--out", str(tmp_path / "m")],
             ": stage1.tvc.gain_scale:")


def test_modes_refuses_at_s_on_an_aircraft(tmp_path, capsys, monkeypatch):
    _nothing_computed(monkeypatch)
    _refused(capsys, ["modes", RCAM, "--at-s", "30", "--out", str(tmp_path / "m")], "--at-s", "aircraft")


@pytest.mark.parametrize("option", [["--identify-column", "q_deg_per_s"], ["--no-servos"],
                                    ["--identify-window-s", "1:5"], ["--identify-mode", "short period"],
                                    ["--identify-baseline-degree", "1"]])
def test_modes_refuses_aircraft_options_on_a_launcher(tmp_path, capsys, monkeypatch, option):
    _nothing_computed(monkeypatch)
    _refused(capsys, ["modes", "--at-s", "25", *option, "--out", str(tmp_path / "m")], option[0], "launcher")


@pytest.mark.parametrize("option", [["--identify-window-s", "1:5"], ["--identify-mode", "phugoid"],
                                    ["--identify-baseline-degree", "1"]])
def test_modes_refuses_an_identify_option_without_a_column(tmp_path, capsys, monkeypatch, option):
    _nothing_computed(monkeypatch)
    _refused(capsys, ["modes", RCAM, *option, "--out", str(tmp_path / "m")], option[0], "--identify-column")


def test_modes_refuses_at_s_outside_the_burns(tmp_path, capsys, monkeypatch):
    """A time outside the burns was dropped when another was inside: refused, naming the burns."""
    _nothing_computed(monkeypatch, flight=False)
    _refused(capsys, ["modes", "--at-s", "25", "--at-s", "300", "--out", str(tmp_path / "m")], "--at-s",
             "stage 2 63.46 - 127.44 s", "got 300")
    _refused(capsys, ["modes", "--at-s", "nan", "--out", str(tmp_path / "m")], "--at-s")
