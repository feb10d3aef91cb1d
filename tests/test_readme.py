"""The README's promises: its column tables equal the schema, its commands are the ones CI runs, and
the figures it quotes (the B1 summary, the RCAM trim, the Beech 99 Dutch roll, the bad-input
messages) are what the commands print today."""
import re
from pathlib import Path

from bellerophon.flight.output import readme_tables

ROOT = Path(__file__).resolve().parents[1]


def test_readme_column_tables_are_generated_from_the_schema():
    assert readme_tables() in (ROOT / "README.md").read_text()


def test_ci_installs_and_tests_with_the_readme_commands():
    readme = (ROOT / "README.md").read_text()
    ci = (ROOT / ".ci" / "run").read_text()
    for command in ('pip install -e ".[test]" && .venv/bin/bellerophon warm-up', "python -m pytest"):
        assert command in readme and command in ci, command


# --- figures the README quotes, recomputed -------------------------------------------------------

def _fenced_after(marker):
    """The first fenced block after the line containing ``marker``."""
    text = (ROOT / "README.md").read_text()
    rest = text[text.index(marker):]
    start = rest.index("```\n") + 4
    return rest[start:rest.index("```", start)]


def test_the_bad_input_examples_are_what_the_command_prints(capsys):
    from bellerophon.cli import main

    lines = _fenced_after("Bad input is reported as one line").strip().splitlines()
    pairs = list(zip(lines[0::2], lines[1::2]))
    assert len(pairs) == 2
    for command, message in pairs:
        assert command.startswith("$ bellerophon ")
        assert main(command.split()[2:] + ["--no-plot", "--out", "/nonexistent/never-made"]) == 2
        assert capsys.readouterr().err.strip() == message


def test_the_printed_b1_summary_is_what_nominal_prints():
    from bellerophon.commands.nominal import format_summary
    from bellerophon.flight.simulate import run_nominal

    vehicle, result = run_nominal(history_dt=None)
    assert format_summary(vehicle, dict(result.summary, dof=6)) in _fenced_after("What `bellerophon nominal` prints")


def test_the_rcam_trim_figures_are_what_trim_prints(tmp_path, capsys):
    from bellerophon.cli import main

    assert main(["trim", str(ROOT / "trajectories" / "rcam"), "--speed-m-per-s", "85", "--out", str(tmp_path)]) == 0
    printed = capsys.readouterr().out
    alpha, elevator = re.search(r"alpha (\S+) deg, pitch \S+ deg, elevator (\S+) deg", printed).groups()
    ratio, lever = re.search(r"throttle (\S+) \(lever (\S+) rad\)", printed).groups()
    residual = float(re.search(r"residual (\S+) ", printed).group(1))
    readme = " ".join((ROOT / "README.md").read_text().split())
    quoted = (f"α {alpha}°, stabiliser {elevator.replace('-', '−')}°, throttle lever {lever} rad per engine "
              f"(ratio {ratio} of its 10° travel), residual {residual:.1e}.")
    assert quoted in readme


def test_the_beech99_dutch_roll_periods_are_what_modes_prints(tmp_path, capsys):
    from bellerophon.cli import main

    assert main(["modes", str(ROOT / "trajectories" / "beech99"), "--identify-column", "r_deg_per_s",
                 "--no-plot", "--out", str(tmp_path)]) == 0
    printed = capsys.readouterr().out
    flown = float(re.search(r"damped-sinusoid fit +\S+ +\S+ +\S+ +(\S+)", printed).group(1))
    linear = float(re.search(r"linear model: Dutch roll +\S+ +\S+ +\S+ +(\S+)", printed).group(1))
    readme = " ".join((ROOT / "README.md").read_text().split())
    assert (f"The Dutch roll after the rudder doublet has a period of {flown:.2f} s (the damped-sinusoid fit "
            "of the yaw rate, `bellerophon modes trajectories/beech99 --identify-column r_deg_per_s`), against "
            f"{linear:.2f} s from the linear model.") in readme
