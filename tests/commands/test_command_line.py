"""The command line as a user meets it: the command table, ``--version``, a wrong flag answered
with its own command's usage, ``--set`` mistakes explained, and a nominal run that owns its
output directory (a new flight replaces the earlier one as a whole)."""
import json
import subprocess
import sys

import pytest

from bellerophon import cli
from bellerophon.commands import COMMANDS


def _run(*argv):
    return subprocess.run([sys.executable, "-m", "bellerophon", *argv], capture_output=True, text=True, timeout=600)


def test_help_lists_every_command_without_markup():
    done = _run("--help")
    assert done.returncode == 0
    assert "``" not in done.stdout
    for name in COMMANDS:
        assert name in done.stdout


def test_version():
    from bellerophon import __version__
    done = _run("--version")
    assert done.returncode == 0 and done.stdout.strip() == f"bellerophon {__version__}"


@pytest.mark.parametrize("command", ["nominal", "montecarlo", "margins", "trim"])
def test_a_wrong_flag_prints_its_own_commands_usage(command, capsys):
    argv = [command, "--no-such-flag"] + (["trajectories/rcam"] if command == "trim" else [])
    with pytest.raises(SystemExit) as stop:
        cli.main(argv)
    assert stop.value.code == 2
    err = capsys.readouterr().err
    assert err.startswith(f"usage: bellerophon {command} ")
    assert "unrecognized arguments: --no-such-flag" in err


@pytest.mark.parametrize("command", ["nominal", "trim", "margins", "steer"])
def test_set_with_a_space_says_what_set_expects(command, capsys):
    """argparse hands the value to VEHICLE_DIR; the message is still about --set, on one line."""
    more = ["--periapsis-km", "600", "--apoapsis-km", "800"] if command == "steer" else []
    assert cli.main([command, "--set", "stage1.isp_vac_s", "285", *more]) == 2
    err = capsys.readouterr().err
    assert err.startswith("bellerophon: error: --set: stage1.isp_vac_s: expected KEY=VALUE") and err.count("\n") == 1


def test_an_unknown_set_key_suggests_the_near_one(capsys):
    assert cli.main(["nominal", "--set", "stage1.isp_vac=285"]) == 2
    assert "did you mean 'stage1.isp_vac_s'?" in capsys.readouterr().err


def test_dof_is_checked_the_same_way_on_every_command(capsys):
    for argv in (["nominal", "--dof", "4"], ["montecarlo", "--dof", "4"], ["sweep", "--dof", "4"]):
        assert cli.main(argv) == 2
        assert capsys.readouterr().err.strip() == "bellerophon: error: <command line>: --dof: 3 (point mass) or 6 (rigid body), got '4'"


def test_a_new_flight_replaces_the_earlier_one_as_a_whole(tmp_path, capsys):
    """An aircraft flown into a directory that held B1's flight and plots leaves no B1 file behind;
    a file the user keeps there is left alone."""
    out = tmp_path / "nominal"
    assert cli.main(["nominal", "--dof", "3", "--out", str(out)]) == 0
    launcher_files = {p.name for p in out.iterdir()}
    assert {"pitch.png", "tvc.png", "summary.json"} <= launcher_files
    (out / "notes.txt").write_text("mine\n")
    assert cli.main(["nominal", "trajectories/rcam", "--out", str(out)]) == 0
    files = {p.name for p in out.iterdir() if not p.name.startswith(".")}
    assert "pitch.png" not in files and "tvc.png" not in files
    assert "notes.txt" in files
    record = json.loads((out / ".bellerophon.json").read_text())
    assert record["command"] == "nominal" and set(record["files"]) == files - {"notes.txt"}
    assert json.loads((out / "summary.json").read_text())["vehicle_file"].endswith("rcam/vehicle.toml")


def test_a_second_command_on_a_locked_directory_is_refused(tmp_path, capsys):
    from bellerophon.rundir import locked

    out = tmp_path / "busy"
    out.mkdir()
    with locked(out):
        assert cli.main(["nominal", "--no-plot", "--dof", "3", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "no other command is writing" in err and err.count("\n") == 1
    assert not (out / "summary.json").exists()
