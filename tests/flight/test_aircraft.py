"""Aircraft through the core (docs/model.md §16): RCAM against an independent implementation,
trim, the 747 pulse against its short-period approximation, and bad input."""
import math
import re
import shutil
import sys
from pathlib import Path

import numpy as np
import pytest

from bellerophon.cli import main
from bellerophon.core.dynamics import rate_derivative_ixz
from bellerophon.errors import InputError
from bellerophon.flight.simulate import run_flight
from bellerophon.flight.trim import trim
from bellerophon.vehicle import load_vehicle

from reference import rcam  # the scipy oracle, not the package's code (tests/ is on sys.path: tests/conftest.py)

ROOT = Path(__file__).resolve().parents[2] / "trajectories"
RAD_PER_LEVER = math.radians(10.0)        # RCAM lever travel: throttle ratio 1 = 10 deg


def test_rcam_trim_matches_the_independent_trim():
    """85 m/s, level: the package's trim (compiled RHS, least squares + Newton) and the oracle's
    (its own equations, scipy) agree to 1e-9 rad, with a residual below 1e-10."""
    t = trim(load_vehicle(ROOT / "rcam"), speed=85.0)
    ref = rcam.trim_level(85.0)
    assert t.residual <= 1e-10 and t.lateral_residual <= 1e-10
    assert abs(t.alpha - ref.alpha) < 1e-9
    assert abs(t.controls[0] - ref.stabiliser) < 1e-9
    assert abs(t.controls[3] * RAD_PER_LEVER - ref.throttle) < 1e-9


def test_rcam_standard_case_matches_the_independent_solve_ivp_to_50_s():
    """The standard 50 s constant-input case (flat Earth, ρ = 1.225, g = 9.81) against the
    oracle's DOP853 at 1e-10: the package's fixed-step RK4 at 100 Hz agrees to < 1e-6 relative."""
    r = run_flight(load_vehicle(ROOT / "rcam"), history_dt=1.0)
    assert r.summary["status"] == "completed"
    h = r.history
    x0 = np.array([85.0, 0, 0, 0, 0, 0, 0, 0.1, 0, 0, 0, 3000.0])
    t, y, _ = rcam.simulate(x0, [0.0, -0.1, 0.0, 0.08, 0.08], 50.0, t_eval=h["t_s"].to_numpy())
    np.testing.assert_allclose(h["u_b_m_per_s"], y[:, 0], rtol=0, atol=1e-4)
    np.testing.assert_allclose(h["w_b_m_per_s"], y[:, 2], rtol=0, atol=1e-4)
    np.testing.assert_allclose(np.radians(h["q_deg_per_s"]), y[:, 4], rtol=0, atol=1e-7)
    np.testing.assert_allclose(np.radians(h["pitch_deg"]), y[:, 7], rtol=0, atol=1e-7)
    np.testing.assert_allclose(h["north_m"], y[:, 9], rtol=0, atol=1e-2)
    np.testing.assert_allclose(h["alt_m"], y[:, 11], rtol=0, atol=1e-2)
    # and the symmetric case stays symmetric
    assert np.max(np.abs(h[["v_b_m_per_s", "p_deg_per_s", "r_deg_per_s", "roll_deg"]].to_numpy())) < 1e-9


def test_rate_equations_with_ixz_match_the_matrix_solve():
    """The closed-form ω̇ with Ixz against numpy's solve of J ω̇ = M − ω × Jω."""
    inertia, ixz = (2.46759e7, 4.48776e7, 6.73842e7), 1.31514e6
    j = np.array([[inertia[0], 0, -ixz], [0, inertia[1], 0], [-ixz, 0, inertia[2]]])
    w, m = np.array([0.1, -0.2, 0.3]), np.array([1e6, -2e6, 3e5])
    expected = np.linalg.solve(j, m - np.cross(w, j @ w))
    np.testing.assert_allclose(rate_derivative_ixz(tuple(m), tuple(w), inertia, ixz, (0.0, 0.0, 0.0), 0.0), expected,
                               rtol=1e-13)


@pytest.fixture(scope="module")
def b747():
    return run_flight(load_vehicle(ROOT / "b747"), history_dt=0.02)


def test_747_trims_level_and_holds_before_the_pulse(b747):
    s = b747.summary
    assert s["trim"]["residual"] <= 1e-10
    h = b747.history
    before = h[h["t_s"] < 1.0]
    assert np.ptp(before["alt_m"]) < 0.01 and np.ptp(before["airspeed_m_per_s"]) < 1e-3


def test_747_pulse_follows_the_short_period_approximation(b747):
    """+2° elevator (nose down) for 2 s: the pitch rate peaks negative during the pulse, then the
    short-period oscillation decays at the ωn, ζ of the classical approximation
    (Nelson §4.4: ωn² = Z_α M_q/u0 − M_α, 2ζωn = −(M_q + M_α̇ + Z_α/u0)) to 20 %."""
    h = b747.history
    t, q = h["t_s"].to_numpy(), np.radians(h["q_deg_per_s"].to_numpy())
    i = int(np.argmin(q))
    assert 1.0 < t[i] < 3.2 and q[i] < -0.01
    v = load_vehicle(ROOT / "b747")
    tr = b747.summary["trim"]
    rho = h["density_kg_per_m3"].iloc[0]
    u0, qbar = tr["airspeed_m_per_s"], 0.5 * rho * tr["airspeed_m_per_s"] ** 2
    d, a = v.data["derivatives"], v.data["aero"]
    s, c, m, iy = a["ref_area_m2"], a["chord_m"], v.data["mass"]["mass_kg"], v.data["mass"]["inertia_kg_m2"][1]
    z_alpha = -(d["lift_alpha_per_rad"] + d["drag_0_coeff"]) * qbar * s / m
    m_alpha = d["pitch_alpha_per_rad"] * qbar * s * c / iy
    m_q = d["pitch_q_per_rad"] * c / (2 * u0) * qbar * s * c / iy
    m_ad = d["pitch_alpha_dot_per_rad"] * c / (2 * u0) * qbar * s * c / iy
    wn = math.sqrt(z_alpha * m_q / u0 - m_alpha)
    zeta = -(m_q + m_ad + z_alpha / u0) / (2 * wn)
    after = (t > 3.0) & (t < 20.0)
    tq, qq = t[after], q[after] - np.mean(q[(t > 25) & (t < 35)])
    peaks = [k for k in range(1, len(qq) - 1) if abs(qq[k]) >= abs(qq[k - 1]) and abs(qq[k]) > abs(qq[k + 1])]
    assert len(peaks) >= 2
    half_period = tq[peaks[1]] - tq[peaks[0]]
    wd = math.pi / half_period
    assert abs(wd - wn * math.sqrt(1 - zeta ** 2)) / (wn * math.sqrt(1 - zeta ** 2)) < 0.2
    ratio = abs(qq[peaks[1]] / qq[peaks[0]])
    expected = math.exp(-zeta * wn * half_period)
    assert abs(ratio - expected) < 0.2


def _specialisations():
    """Signatures held by every compiled function of the package loaded so far."""
    from numba.core.dispatcher import Dispatcher
    return {(name, attr): len(f.signatures) for name, module in list(sys.modules.items())
            if name.startswith("bellerophon.") for attr, f in vars(module).items() if isinstance(f, Dispatcher)}


def test_a_repeated_747_flight_compiles_nothing(b747):
    """After the first flight, another one (and one of a lighter 747, trimmed anew) reuses the
    machine code: no kernel gains a specialisation, none is compiled. Its time (under 0.05 s
    for 120 s of flight) is measured by benchmarks/bench_aircraft.py, not here."""
    from numba.core import event

    v = load_vehicle(ROOT / "b747")
    tr = trim(v)
    from bellerophon.flight.aircraft_flight import run_aircraft
    run_aircraft(v, trim_result=tr)
    before = _specialisations()
    with event.install_recorder("numba:compile") as compiled:
        run_aircraft(v, trim_result=tr)
        lighter = v.with_overrides({"mass.mass_kg": 250000.0}, origin="test")
        run_aircraft(lighter, trim_result=trim(lighter))
    assert compiled.buffer == [] and _specialisations() == before and sum(before.values()) > 0


def _copy(tmp_path, name):
    shutil.copytree(ROOT / name, tmp_path / name)
    return tmp_path / name / "vehicle.toml"


@pytest.mark.parametrize("edit, key", [
    (('aero_model = "stability_derivatives"', 'aero_model = "panel"'), "aero.aero_model"),
    (("yaw_r_per_rad = -0.325\n", ""), "derivatives.yaw_r_per_rad"),
    (("aileron_limit_deg = 20.0", "aileron_limit_deg = 0.0"), "controls.aileron_limit_deg"),
    (("elevator_min_deg = -20.0", "elevator_min_deg = 30.0"), "controls.elevator_max_deg"),
    (('gravity_model = "point"', 'gravity_model = "constant"'), "environment.gravity_model"),
    (('engine_model = "constant_thrust"', 'engine_model = "jet"'), "engine1.engine_model"),
    (("mass_kg = 288756.9", "mass_kg = -1.0"), "mass.mass_kg"),
])
def test_bad_aircraft_input_is_one_line_naming_the_key(tmp_path, capsys, edit, key):
    toml = _copy(tmp_path, "b747")
    text = toml.read_text()
    assert edit[0] in text
    toml.write_text(text.replace(edit[0], edit[1], 1))
    assert main(["nominal", str(toml.parent), "--out", str(tmp_path / "out"), "--no-plot"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and key in err and "vehicle.toml" in err


def test_impossible_trim_names_the_limit(tmp_path, capsys):
    """Not enough thrust: the trim says which limit binds, exit 2."""
    assert main(["trim", str(ROOT / "b747"), "--set", "engine1.thrust_max_kN=50", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "controls.throttle_max_ratio" in err and len(err.strip().splitlines()) == 1


def test_trim_below_the_stall_speed_says_how_much_weight_is_carried(tmp_path, capsys):
    """RCAM at 40 m/s: no bound is touched (its lift falls past the 14.5° break); the one line names
    initial.airspeed_m_per_s and says what share of the weight the best α carries, past the break."""
    assert main(["trim", str(ROOT / "rcam"), "--speed-m-per-s", "40", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "initial.airspeed_m_per_s" in err and "fly faster" in err
    share, alpha = re.search(r"at most (\d+) % of the weight is carried, at alpha ([\d.]+) deg", err).groups()
    assert 30 < int(share) < 100 and 14.5 < float(alpha) < 25.0


def test_trim_command_prints_and_writes(tmp_path, capsys):
    assert main(["trim", str(ROOT / "rcam"), "--speed-m-per-s", "85", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert re.search(r"alpha 0\.8569\d+ deg", out) and (tmp_path / "trim.json").exists()


def test_aircraft_campaign_and_report(tmp_path):
    """campaigns/b747_pulse.toml through the same runner and report: every run trims and flies,
    the requirement is over aircraft columns, the report ranks the dispersions."""
    from bellerophon.report.build import build_report
    from bellerophon.montecarlo.campaign import REPO_ROOT, load_campaign
    from bellerophon.montecarlo.runner import RunOptions, run_campaign

    campaign = load_campaign(REPO_ROOT / "campaigns" / "b747_pulse.toml").replace(runs=12)
    assert campaign.requirement.statuses == ("completed",)
    table = run_campaign(campaign, RunOptions(out_dir=tmp_path / "mc", jobs_count=1, progress=False))
    assert set(table["status"]) == {"completed"} and len(table) == 12
    assert table["max_load_factor_ratio"].between(1.0, 1.5).all()
    nominal = table[table["run_id"] == 0].iloc[0]
    alone = run_flight(load_vehicle(ROOT / "b747")).summary
    assert nominal["min_load_factor_ratio"] == alone["min_load_factor_ratio"]
    page = build_report(tmp_path / "mc", tmp_path / "rep").read_text()
    assert "min load factor ratio" in page and "periapsis" not in page.lower()


def test_aircraft_requirement_names_aircraft_columns(tmp_path):
    from bellerophon.montecarlo.campaign import REPO_ROOT, load_campaign

    text = (REPO_ROOT / "campaigns" / "b747_pulse.toml").read_text().replace(
        "min_airspeed_m_per_s = 180.0", "periapsis_alt_km = 300.0").replace('"../trajectories/b747"',
                                                                            repr(str(ROOT / "b747")))
    (tmp_path / "c.toml").write_text(text)
    with pytest.raises(InputError) as err:
        load_campaign(tmp_path / "c.toml")
    assert "requirement.min.periapsis_alt_km" in str(err.value)


def test_second_747_case_extends_the_first():
    """trajectories/b747/cruise40k.toml: the same aircraft at 40 000 ft / M 0.9 through
    extends_file; it trims near Heffley & Jewell's 2.4 deg with about the 51 300 lbf (228 kN)
    that C_D = 0.042 needs there."""
    v = load_vehicle(ROOT / "b747" / "cruise40k.toml")
    assert v.base == (ROOT / "b747" / "vehicle.toml").resolve()
    assert v.get("derivatives.pitch_q_per_rad") == -25.0 and v.get("initial.alt_m") == 12192.0
    t = trim(v)
    assert t.residual <= 1e-10
    assert abs(math.degrees(t.alpha) - 2.4) < 0.3 and abs(t.thrust / 1e3 - 228.0) < 15.0


@pytest.mark.parametrize("text, key", [
    ('extends_file = "missing.toml"\n', "missing.toml"),
    ('extends_file = "../b747/vehicle.toml"\n', "extends_file"),
    ('extends_file = "c.toml"\n', "extends_file"),
])
def test_vehicle_extends_errors(tmp_path, text, key):
    shutil.copytree(ROOT / "b747", tmp_path / "v")
    (tmp_path / "v" / "c.toml").write_text(text)
    with pytest.raises(InputError) as err:
        load_vehicle(tmp_path / "v" / "c.toml")
    assert key in str(err.value)


def test_vehicle_extends_no_chain(tmp_path):
    shutil.copytree(ROOT / "b747", tmp_path / "v")
    (tmp_path / "v" / "a.toml").write_text('extends_file = "vehicle.toml"\n')
    (tmp_path / "v" / "b.toml").write_text('extends_file = "a.toml"\n')
    with pytest.raises(InputError) as err:
        load_vehicle(tmp_path / "v" / "b.toml")
    assert "extends no other" in str(err.value)


def test_nominal_starts_from_a_trim_file(tmp_path, capsys):
    """trim writes trim.json; nominal --trim-file flies from it the flight that trims itself."""
    import json
    assert main(["trim", str(ROOT / "b747"), "--out", str(tmp_path / "t")]) == 0
    assert main(["nominal", str(ROOT / "b747"), "--trim-file", str(tmp_path / "t" / "trim.json"),
                 "--out", str(tmp_path / "a"), "--no-plot"]) == 0
    assert main(["nominal", str(ROOT / "b747"), "--out", str(tmp_path / "b"), "--no-plot"]) == 0
    a, b = (json.loads((tmp_path / d / "summary.json").read_text()) for d in ("a", "b"))
    assert abs(a["alt_change_m"] - b["alt_change_m"]) < 1e-6
    assert main(["nominal", str(ROOT / "rcam"), "--trim-file", str(tmp_path / "t" / "trim.json"),
                 "--out", str(tmp_path / "c"), "--no-plot"]) == 2
    assert "vehicle_file" in capsys.readouterr().err
