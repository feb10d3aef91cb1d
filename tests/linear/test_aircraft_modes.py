"""Linear analysis of the aircraft (bellerophon/linear/aircraft.py, modes.py, identify.py; issue 8 first part): the mode
parameters of a pure second-order system, the identification of a synthetic damped sinusoid, the
Jacobian's two step sizes, the 747's short period and phugoid against the classical
approximations, and the linear modes against responses flown by the nonlinear model.

Nelson's published 747 modes at 40 000 ft / M 0.9 (the condition of the shipped derivative set) were
not found in the reference material available here; the run at that condition
(``--set initial.alt_m=12192 --set initial.airspeed_m_per_s=265.56``) is checked against the
short-period approximation and against its own flown pulse instead.
"""
import cmath
import json
import math
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from bellerophon.cli import main
from bellerophon.core.atmosphere import MODELS as ATMOSPHERES, atmosphere
from bellerophon.flight.simulate import run_flight
from bellerophon.linear.aircraft import LATERAL, LONGITUDINAL, linearise
from bellerophon.linear.identify import identify_response
from bellerophon.linear.modes import find_mode, mode_parameters, modes
from bellerophon.vehicle import load_vehicle

ROOT = Path(__file__).resolve().parents[2] / "trajectories"
NELSON_CONDITION = {"initial.alt_m": 12192.0, "initial.airspeed_m_per_s": 265.56}   # 40 000 ft, M 0.9


@pytest.fixture(scope="module")
def b747():
    v = load_vehicle(ROOT / "b747")
    lin = linearise(v)
    return v, lin, modes(lin)


@pytest.fixture(scope="module")
def b747_nelson():
    v = load_vehicle(ROOT / "b747").with_overrides(NELSON_CONDITION, origin="test")
    lin = linearise(v)
    return v, lin, modes(lin)


@pytest.fixture(scope="module")
def rcam():
    v = load_vehicle(ROOT / "rcam")
    lin = linearise(v)
    return v, lin, modes(lin)


# --------------------------------------------------------------------------- closed forms


@pytest.mark.parametrize("zeta, wn", [(0.3, 2.0), (0.05, 0.07), (0.7, 1.5)])
def test_mode_parameters_of_a_second_order_system(zeta, wn):
    """ẍ + 2ζωn ẋ + ωn² x = 0: its eigenvalues give back ωn, ζ, ωd = ωn√(1 − ζ²), the period
    2π/ωd and the time to half amplitude ln 2/(ζωn), exactly."""
    a = np.array([[0.0, 1.0], [-wn * wn, -2.0 * zeta * wn]])
    lam = max(np.linalg.eigvals(a), key=lambda z: z.imag)
    p = mode_parameters(lam)
    wd = wn * math.sqrt(1 - zeta * zeta)
    assert p["omega_n_rad_per_s"] == pytest.approx(wn, rel=1e-12)
    assert p["zeta_ratio"] == pytest.approx(zeta, rel=1e-12)
    assert p["omega_d_rad_per_s"] == pytest.approx(wd, rel=1e-12)
    assert p["period_s"] == pytest.approx(2 * math.pi / wd, rel=1e-12)
    assert p["t_half_s"] == pytest.approx(math.log(2) / (zeta * wn), rel=1e-12)
    assert math.isnan(p["t_double_s"]) and math.isnan(p["time_constant_s"])


def test_mode_parameters_of_real_roots():
    stable, unstable = mode_parameters(-0.5), mode_parameters(complex(0.1, 0.0))
    assert stable["time_constant_s"] == pytest.approx(2.0) and stable["t_half_s"] == pytest.approx(math.log(2) / 0.5)
    assert stable["zeta_ratio"] == 1.0 and math.isnan(stable["period_s"])
    assert unstable["t_double_s"] == pytest.approx(math.log(2) / 0.1) and unstable["zeta_ratio"] == -1.0
    assert math.isnan(unstable["t_half_s"])


def test_identification_of_a_synthetic_damped_sinusoid():
    """A known free decay on a sloping baseline, sampled at 50 Hz: the overshoot / peak-time
    formulas, the log decrement and the fitted sinusoid all give back ζ and ωn."""
    zeta, wn = 0.25, 1.2
    sigma, wd = zeta * wn, wn * math.sqrt(1 - zeta * zeta)
    t = np.arange(0.0, 30.0, 0.02)
    y = 3.0 * np.exp(-sigma * t) * np.cos(wd * t + 0.4) + 0.5 + 0.01 * t
    idf = identify_response(t, y, 0.0, 30.0, column="y", baseline_degree=1)
    assert idf.n_extrema >= 4
    assert idf.fit["zeta_ratio"] == pytest.approx(zeta, rel=1e-6)
    assert idf.fit["omega_n_rad_per_s"] == pytest.approx(wn, rel=1e-6)
    for method in (idf.overshoot, idf.decrement):       # peak times refined by a parabola: 1e-3
        assert method["zeta_ratio"] == pytest.approx(zeta, rel=5e-3)
        assert method["omega_n_rad_per_s"] == pytest.approx(wn, rel=5e-3)


# --------------------------------------------------------------------------- the Jacobian


@pytest.mark.parametrize("case", ["b747", "rcam"])
def test_jacobian_two_step_sizes_agree(case, b747, rcam):
    """Central differences at steps 1e-5 and 1e-4 of each state's scale: every scaled entry of A
    and B agrees to 1e-7 of the largest, and so do the eigenvalues."""
    _, lin, _ = {"b747": b747, "rcam": rcam}[case]
    assert lin.step_check < 1e-7
    e1 = np.sort_complex(np.linalg.eigvals(lin.a[:10, :10]))
    e2 = np.sort_complex(np.linalg.eigvals(lin.a_check[:10, :10]))
    assert np.max(np.abs(e1 - e2)) < 1e-6
    # the trim is an equilibrium of the local model (round Earth: Earth rotation leaves ~1e-4)
    assert np.max(np.abs(lin.f0)) < (1e-9 if lin.flat_earth else 2e-4)


def test_rcam_flat_earth_decouples_exactly(rcam):
    """Flat Earth, symmetric trim: the longitudinal and lateral blocks of A do not couple; nothing
    depends on heading, nor (constant density) on height: two integrators (to the rounding of the
    quaternion built from the perturbed heading, ~1e-16)."""
    _, lin, found = rcam
    idx = {s: k for k, s in enumerate(lin.states)}
    lon = [idx[s] for s in LONGITUDINAL]
    lat = [idx[s] for s in LATERAL]
    scale = np.max(np.abs(lin.a))
    assert np.max(np.abs(lin.a[np.ix_(lon, lat)])) < 1e-9 * scale
    assert np.max(np.abs(lin.a[np.ix_(lat, lon)])) < 1e-9 * scale
    assert np.max(np.abs(lin.a[:, idx["psi"]])) < 1e-12 and np.max(np.abs(lin.a[:, idx["h"]])) < 1e-12
    names = [m.name for m in found]
    for name in ("short period", "phugoid", "Dutch roll", "roll", "spiral", "heading", "altitude",
                 "elevator servo", "throttle servo"):
        assert name in names
    servo = find_mode(found, "elevator servo")
    assert servo.eigenvalue.real == pytest.approx(-1.0 / 0.05, rel=1e-8)      # 20/(s + 20)


# --------------------------------------------------------------------------- classical approximations


def _classical(vehicle, lin):
    """Short-period and Lanchester phugoid approximations from the vehicle file's numbers
    (Nelson §4.4-4.5): ωn² = Z_α M_q/u0 − M_α, 2ζωn = −(M_q + M_α̇ + Z_α/u0);
    ωn = √2 g/u0, ζ = C_D/(√2 C_L)."""
    tr = lin.trim
    rho = atmosphere(tr.alt, ATMOSPHERES["ussa1976"])[2]
    u0, g = tr.airspeed, lin.gravity
    qbar = 0.5 * rho * u0 ** 2
    d, a, mass = vehicle.data["derivatives"], vehicle.data["aero"], vehicle.data["mass"]
    s, c, m, iy = a["ref_area_m2"], a["chord_m"], mass["mass_kg"], mass["inertia_kg_m2"][1]
    cl = m * g / (qbar * s)
    cd = d["drag_0_coeff"] + d["drag_alpha_per_rad"] * (tr.alpha - math.radians(a["alpha_ref_deg"]))
    z_alpha = -(d["lift_alpha_per_rad"] + cd) * qbar * s / m
    m_alpha = d["pitch_alpha_per_rad"] * qbar * s * c / iy
    m_q = d["pitch_q_per_rad"] * c / (2 * u0) * qbar * s * c / iy
    m_ad = d["pitch_alpha_dot_per_rad"] * c / (2 * u0) * qbar * s * c / iy
    wn_sp = math.sqrt(z_alpha * m_q / u0 - m_alpha)
    return {"sp_wn": wn_sp, "sp_zeta": -(m_q + m_ad + z_alpha / u0) / (2 * wn_sp),
            "ph_wn": math.sqrt(2) * g / u0, "ph_zeta": cd / (math.sqrt(2) * cl), "rho": rho}


@pytest.mark.parametrize("case", ["shipped", "nelson"])
def test_747_short_period_matches_its_approximation(case, b747, b747_nelson):
    """The short-period pair of the full linear model within 2 % of the two-state approximation
    (ωn and ζ) at 20 000 ft / M 0.65 and at 40 000 ft / M 0.9 (measured: < 0.7 %)."""
    v, lin, found = {"shipped": b747, "nelson": b747_nelson}[case]
    ref = _classical(v, lin)
    sp = find_mode(found, "short period").parameters()
    assert sp["omega_n_rad_per_s"] == pytest.approx(ref["sp_wn"], rel=0.02)
    assert sp["zeta_ratio"] == pytest.approx(ref["sp_zeta"], rel=0.02)


def test_747_phugoid_against_lanchester(b747, b747_nelson):
    """Lanchester's phugoid, ωn = √2 g/u0 and ζ = C_D/(√2 C_L), assumes a constant drag coefficient
    and a uniform atmosphere.

    * ωn at 20 000 ft: within 5 % (measured +1.6 %). At 40 000 ft, above the tropopause where the
      density falls faster (σ = −ρ'/ρ = g/(R T)), ωn is 19 % above Lanchester's and within 6 % of the
      density-gradient form ωn² = 2 (g/u0)² + g σ (the lift change of a height change at constant
      α; Etkin & Reid, Dynamics of Flight, §6.5 "the effect of the density gradient").
    * ζ: with C_Dα = 0 (Lanchester's assumption) within 15 % at 20 000 ft (measured −10 %); the
      shipped C_Dα = 0.47 lowers it (the drag falls as α falls while the speed rises): the linear ζ
      lies between 0.5 and 0.9 of Lanchester's (measured 0.69).
    """
    v, lin, found = b747
    ref = _classical(v, lin)
    ph = find_mode(found, "phugoid").parameters()
    assert ph["omega_n_rad_per_s"] == pytest.approx(ref["ph_wn"], rel=0.05)
    assert 0.5 < ph["zeta_ratio"] / ref["ph_zeta"] < 0.9
    v0 = v.with_overrides({"derivatives.drag_alpha_per_rad": 0.0}, origin="test")
    lin0 = linearise(v0)
    ph0 = find_mode(modes(lin0), "phugoid").parameters()
    assert ph0["zeta_ratio"] == pytest.approx(_classical(v0, lin0)["ph_zeta"], rel=0.15)
    # 40 000 ft: the density-gradient form (isothermal stratosphere, T = 216.65 K)
    vn, linn, foundn = b747_nelson
    refn = _classical(vn, linn)
    sigma = linn.gravity / (287.05287 * 216.65)
    wn_gradient = math.sqrt(2 * (linn.gravity / linn.trim.airspeed) ** 2 + linn.gravity * sigma)
    phn = find_mode(foundn, "phugoid").parameters()
    assert phn["omega_n_rad_per_s"] == pytest.approx(wn_gradient, rel=0.06)
    assert phn["omega_n_rad_per_s"] > 1.1 * refn["ph_wn"]


def test_747_mode_set_and_dominant_states(b747):
    """Every classical mode is found once; the short period is α/q, the phugoid V/θ, the Dutch
    roll has sideslip and yaw rate, the roll mode roll rate and bank."""
    _, _, found = b747
    names = [m.name for m in found]
    for name in ("short period", "phugoid", "Dutch roll", "roll", "spiral", "heading", "altitude"):
        assert names.count(name) == 1, names
    sp, ph = find_mode(found, "short period"), find_mode(found, "phugoid")
    assert sp.shape["alpha"] > 0.5 and sp.shape["q"] > 0.5 and sp.shape["V"] < 0.1
    assert ph.shape["V"] > 0.5 and ph.shape["theta"] > 0.5 and ph.shape["alpha"] < 0.1
    dr, roll = find_mode(found, "Dutch roll"), find_mode(found, "roll")
    assert dr.axis == "lateral" and dr.shape["beta"] > 0.3 and dr.shape["r"] > 0.3
    assert roll.shape["phi"] > 0.5 and roll.shape["p"] > 0.3 and roll.eigenvalue.real < -0.3
    assert all(m.eigenvalue.real < 0 for m in found if m.name in ("short period", "phugoid", "Dutch roll", "roll"))


# --------------------------------------------------------------------------- flown responses


@pytest.fixture(scope="module")
def b747_pulse():
    return run_flight(load_vehicle(ROOT / "b747"), history_dt=0.02).history


def test_747_flown_pulse_matches_the_linear_short_period_and_phugoid(b747, b747_pulse):
    """The shipped +2° elevator pulse (1-3 s) flown by the nonlinear model: the pitch rate after the
    pulse gives the linear short period's ζ and ωn within 2 % by the fit and within 3 % by the
    overshoot / peak time; the airspeed over the next two minutes gives the phugoid within 2 %
    (measured: 0.1-0.6 % and < 0.1 %)."""
    _, _, found = b747
    h = b747_pulse
    sp = find_mode(found, "short period").parameters()
    idf = identify_response(h["t_s"], h["q_deg_per_s"], 3.5, 20.0, column="q_deg_per_s", baseline_degree=2)
    assert idf.fit["zeta_ratio"] == pytest.approx(sp["zeta_ratio"], rel=0.02)
    assert idf.fit["omega_n_rad_per_s"] == pytest.approx(sp["omega_n_rad_per_s"], rel=0.02)
    assert idf.overshoot["zeta_ratio"] == pytest.approx(sp["zeta_ratio"], rel=0.03)
    assert idf.overshoot["omega_n_rad_per_s"] == pytest.approx(sp["omega_n_rad_per_s"], rel=0.03)
    ph = find_mode(found, "phugoid").parameters()
    idp = identify_response(h["t_s"], h["airspeed_m_per_s"], 10.0, 120.0, baseline_degree=0)
    assert idp.fit["zeta_ratio"] == pytest.approx(ph["zeta_ratio"], rel=0.02)
    assert idp.fit["omega_n_rad_per_s"] == pytest.approx(ph["omega_n_rad_per_s"], rel=0.02)


def test_747_flown_rudder_pulse_matches_the_linear_dutch_roll(tmp_path, b747):
    """A 2° rudder pulse (1-2 s) from the trim: the yaw rate's oscillation has the linear Dutch
    roll's ζ within 5 % and ωn within 3 % (measured +0.5 %, −0.9 %; the roll and spiral modes in
    the same signal are what is left)."""
    shutil.copytree(ROOT / "b747", tmp_path / "b747")
    (tmp_path / "b747" / "inputs.csv").write_text(
        "t_s,elevator_deg,aileron_deg,rudder_deg,throttle1_ratio,throttle2_ratio\n"
        "0,0,0,0,0,0\n1,0,0,2,0,0\n2,0,0,0,0,0\n")
    v = load_vehicle(tmp_path / "b747").with_overrides({"simulation.duration_s": 30.0}, origin="test")
    h = run_flight(v, history_dt=0.02).history
    _, _, found = b747
    dr = find_mode(found, "Dutch roll").parameters()
    idf = identify_response(h["t_s"], h["r_deg_per_s"], 2.5, 25.0, column="r_deg_per_s", baseline_degree=2)
    assert idf.fit["zeta_ratio"] == pytest.approx(dr["zeta_ratio"], rel=0.05)
    assert idf.fit["omega_n_rad_per_s"] == pytest.approx(dr["omega_n_rad_per_s"], rel=0.03)


def test_modes_command_at_nelsons_condition_identifies_the_short_period(tmp_path, capsys, b747_nelson):
    """``bellerophon modes`` at 40 000 ft / M 0.9 with ``--identify-column q_deg_per_s``: prints
    the table and the identification, writes modes.csv (unit-suffixed columns), modes.json and
    the pole map; the flown short period within 2 % of the linear one."""
    out = tmp_path / "modes"
    args = ["modes", str(ROOT / "b747"), "--out", str(out), "--identify-column", "q_deg_per_s"]
    for k, val in NELSON_CONDITION.items():
        args += ["--set", f"{k}={val}"]
    assert main(args) == 0
    text = capsys.readouterr().out
    assert "short period" in text and "Dutch roll" in text and "damped-sinusoid fit" in text
    table = pd.read_csv(out / "modes.csv")
    for col in ("name", "omega_n_rad_per_s", "zeta_ratio", "period_s", "t_half_s", "t_double_s",
                "eigenvalue_real_per_s", "eigenvalue_imag_rad_per_s", "dominant_states"):
        assert col in table.columns
    doc = json.loads((out / "modes.json").read_text())
    assert doc["identification"]["linear_mode"] == "short period"
    fit, lin = doc["identification"]["fit"], doc["identification"]["linear"]
    assert fit["zeta_ratio"] == pytest.approx(lin["zeta_ratio"], rel=0.02)
    assert fit["omega_n_rad_per_s"] == pytest.approx(lin["omega_n_rad_per_s"], rel=0.02)
    assert len(doc["a_matrix"]) == 14 and doc["states"][0] == {"name": "V", "unit": "m/s"}
    assert (out / "pole_map.png").stat().st_size > 10_000
    sp = find_mode(b747_nelson[2], "short period").eigenvalue
    row = table[table["name"] == "short period"].iloc[0]
    assert cmath.isclose(complex(row["eigenvalue_real_per_s"], row["eigenvalue_imag_rad_per_s"]), sp, rel_tol=1e-9)


def test_modes_of_a_launcher_without_times_is_one_line_exit_2(tmp_path, capsys):
    """A launcher's modes are at times of its ascent: without --at-s, one line naming the flag."""
    assert main(["modes", str(ROOT / "b1"), "--out", str(tmp_path / "m")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "--at-s" in err


def test_rcam_flown_pulses_match_the_linear_modes(tmp_path, rcam):
    """The RCAM on its flat Earth (where the linearisation is exact), started from the 85 m/s trim:
    a 1° stabiliser pulse (1-2 s) and a 2° rudder pulse (60-61 s). The pitch rate gives the short
    period, the airspeed the phugoid, the yaw rate the Dutch roll (on a cubic baseline that takes
    the spiral, τ = 9 s): ζ and ωn within 3 % (measured: 0.1-1.8 %)."""
    shutil.copytree(ROOT / "rcam", tmp_path / "rcam")
    (tmp_path / "rcam" / "inputs.csv").write_text(
        "t_s,elevator_deg,aileron_deg,rudder_deg,throttle1_ratio,throttle2_ratio\n"
        "0,0,0,0,0,0\n1,1,0,0,0,0\n2,0,0,0,0,0\n60,0,0,2,0,0\n61,0,0,0,0,0\n")
    v = load_vehicle(tmp_path / "rcam").with_overrides(
        {"initial.start_mode": "trim", "pilot.inputs_mode": "relative_to_trim", "simulation.duration_s": 100.0},
        origin="test")
    h = run_flight(v, history_dt=0.02).history
    _, _, found = rcam
    for name, column, t0, t1, degree in (("short period", "q_deg_per_s", 2.5, 12.0, 2),
                                         ("phugoid", "airspeed_m_per_s", 5.0, 58.0, 2),
                                         ("Dutch roll", "r_deg_per_s", 62.5, 85.0, 3)):   # cubic: the spiral
        lin = find_mode(found, name).parameters()
        idf = identify_response(h["t_s"], h[column], t0, t1, column=column, baseline_degree=degree)
        assert idf.fit["zeta_ratio"] == pytest.approx(lin["zeta_ratio"], rel=0.03), name
        assert idf.fit["omega_n_rad_per_s"] == pytest.approx(lin["omega_n_rad_per_s"], rel=0.03), name
