"""Beech 99 (trajectories/beech99) and the momentum-theory propeller engine (docs/model.md §16.3):
the cubic's root against numpy, its limits, the trim at Roskam's low-cruise condition, the mode
case against the Dutch-roll approximation, the top speed against an independent solve, bad input."""
import math
import shutil
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import brentq, fsolve

from bellerophon.cli import main
from bellerophon.core.engines import engines_force_moment_b, induced_velocity, propeller
from bellerophon.errors import InputError
from bellerophon.flight.simulate import run_flight
from bellerophon.flight.trim import trim
from bellerophon.params.pack_aircraft import aircraft_models
from bellerophon.vehicle import load_vehicle

ROOT = Path(__file__).resolve().parents[2] / "trajectories"
KT = 1852.0 / 3600.0                       # m/s per knot
G0 = 9.80665


@pytest.fixture(scope="module")
def vehicle():
    return load_vehicle(ROOT / "beech99")


@pytest.fixture(scope="module")
def engine(vehicle):
    return aircraft_models(vehicle)[0].engines[0]


def _numpy_root(k, speed):
    """The positive real root of v³ + 2V v² + V² v − k = 0 by numpy's companion-matrix roots."""
    roots = np.roots([1.0, 2.0 * speed, speed * speed, -k])
    real = [r.real for r in roots if abs(r.imag) <= 1e-9 * max(1.0, abs(r)) and r.real > 0.0]
    assert len(real) == 1
    return real[0]


@pytest.mark.parametrize("speed", [0.0, 0.5, 5.0, 30.0, 103.4, 250.0, 1000.0])
@pytest.mark.parametrize("k", [1.0, 3.3e4, 1e6])
def test_induced_velocity_is_the_cubics_positive_root(k, speed):
    assert induced_velocity(k, speed) == pytest.approx(_numpy_root(k, speed), rel=1e-9)


def _shaft_power(engine, tau, rho):
    """P = τ P_max min(1, ρ/ρ_r)^n, with ρ_r the ISA density at the flat-rating altitude (written out
    again from the troposphere formula, not the package's atmosphere)."""
    rated = _isa_density(4267.2)
    return tau * engine.power_max * min(1.0, rho / rated) ** engine.power_lapse


def test_flat_rated_power_is_held_to_the_rating_altitude_then_lapses(engine):
    """The static thrust T = (2ρA)^(1/3) (ηP)^(2/3) gives back the shaft power: the full rated power at
    any density above the rating altitude's, (ρ/ρ_r)^1.04 of it above 14 000 ft (this troposphere
    formula's density differs from the package's US 1976 by 3e-7)."""
    area = math.pi * engine.prop_diameter ** 2 / 4.0
    assert engine.rated_density == pytest.approx(_isa_density(4267.2), rel=1e-6)
    for alt_ft in (0.0, 5000.0, 13000.0, 16000.0, 26000.0):
        rho = _isa_density(alt_ft * 0.3048)
        thrust = propeller(0.8, rho, 0.0, engine)[0]
        power = math.sqrt(thrust ** 3 / (2.0 * rho * area)) / engine.efficiency
        assert power == pytest.approx(_shaft_power(engine, 0.8, rho), rel=1e-6)   # ISA formula vs US 1976: 3e-7
        assert (power == pytest.approx(0.8 * engine.power_max, rel=1e-12)) is (alt_ft < 14000.0)


def test_static_and_high_speed_limits(engine):
    """V = 0: T = 2ρA v_i² with v_i = (ηP/(2ρA))^(1/3); V ≫ v_i: T → ηP/V; always T (V + v_i) = ηP."""
    rho, tau = 1.1, 0.7                  # below the rating altitude: the full rated power
    power = tau * engine.power_max * engine.efficiency
    area = math.pi * engine.prop_diameter ** 2 / 4.0
    v_static = (power / (2.0 * rho * area)) ** (1.0 / 3.0)
    assert propeller(tau, rho, 0.0, engine)[0] == pytest.approx(2.0 * rho * area * v_static ** 2, rel=1e-13)
    assert propeller(tau, rho, -5.0, engine)[0] == propeller(tau, rho, 0.0, engine)[0]
    for speed in (50.0, 150.0, 2000.0):
        thrust = propeller(tau, rho, speed, engine)[0]
        v_i = _numpy_root(power / (2.0 * rho * area), speed)
        assert thrust * (speed + v_i) == pytest.approx(power, rel=1e-9)
    assert propeller(tau, rho, 2000.0, engine)[0] == pytest.approx(power / 2000.0, rel=1e-4)
    assert propeller(0.0, rho, 100.0, engine)[0] == 0.0


def test_one_engine_out_yaws_toward_the_dead_engine(vehicle):
    """Left engine (y < 0) idle, right at full power: the thrust moment yaws the nose left (N < 0)."""
    engines = aircraft_models(vehicle)[0].engines
    force, moment, total, flow = engines_force_moment_b((0.0, 1.0), engines, 1.05, 100.0)
    assert flow == 0.0                                                   # no [fuel] table: no burn
    assert force[0] == total > 0.0 and moment[1] == 0.0
    assert moment[2] == pytest.approx(-engines[1].position[1] * total, rel=1e-15) and moment[2] < 0.0


def test_trims_at_the_low_cruise_condition(vehicle):
    """5 000 ft, 201 kt, 7 000 lb: residual ≤ 1e-10; the trim is Roskam's condition (α ≈ 0, a small
    trailing-edge-down elevator) and thrust equals the polar's drag there."""
    t = trim(vehicle)
    assert t.residual <= 1e-10
    assert abs(math.degrees(t.alpha)) < 0.2 and 1.0 < math.degrees(t.controls[0]) < 2.0
    assert 0.0 < t.controls[3] == t.controls[4] < 1.0
    d, a = vehicle.data["derivatives"], vehicle.data["aero"]
    rho = _isa_density(vehicle.data["initial"]["alt_m"])
    qbar_s = 0.5 * rho * t.airspeed ** 2 * a["ref_area_m2"]
    drag = qbar_s * (d["drag_0_coeff"] + d["drag_alpha_per_rad"] * t.alpha)
    assert t.thrust == pytest.approx(drag, rel=2e-3)


@pytest.fixture(scope="module")
def flight(vehicle):
    return run_flight(vehicle, history_dt=0.02)


def test_mode_case_shows_the_dutch_roll_of_the_approximation(vehicle, flight):
    """After the rudder doublet (30–33 s) the yaw rate oscillates with the Dutch-roll period of the
    classical approximation (Nelson §5.3: ωn² ≈ N_β + Y_β N_r/u0, 2ζωn ≈ −(Y_β/u0 + N_r)) to 25 %,
    and decays; the short period, the roll and the spiral leave the flight trimmed-level-like."""
    s, h = flight.summary, flight.history
    assert s["status"] == "completed" and s["trim"]["residual"] <= 1e-10
    before = h[h["t_s"] < 1.0]
    assert np.ptp(before["alt_m"]) < 0.01 and np.ptp(before["r_deg_per_s"]) < 0.01   # Earth rotation: ~3e-3 deg/s
    d, a, m = vehicle.data["derivatives"], vehicle.data["aero"], vehicle.data["mass"]
    u0, rho = s["trim"]["airspeed_m_per_s"], h["density_kg_per_m3"].iloc[0]
    qbar = 0.5 * rho * u0 ** 2
    sb, iz = a["ref_area_m2"] * a["span_m"], m["inertia_kg_m2"][2]
    y_beta = d["side_beta_per_rad"] * qbar * a["ref_area_m2"] / m["mass_kg"]
    n_beta = d["yaw_beta_per_rad"] * qbar * sb / iz
    n_r = d["yaw_r_per_rad"] * a["span_m"] / (2.0 * u0) * qbar * sb / iz
    wn = math.sqrt(n_beta + y_beta * n_r / u0)
    zeta = -(y_beta / u0 + n_r) / (2.0 * wn)
    period = 2.0 * math.pi / (wn * math.sqrt(1.0 - zeta ** 2))
    assert 1.5 < period < 5.0                                  # s: a commuter's Dutch roll
    t, r = h["t_s"].to_numpy(), h["r_deg_per_s"].to_numpy()
    window = (t > 33.0) & (t < 48.0)
    tw, rw = t[window], r[window]
    rw = rw - np.polyval(np.polyfit(tw, rw, 1), tw)           # the slow turn and spiral taken out
    up = [tw[i] for i in range(len(rw) - 1) if rw[i] < 0.0 <= rw[i + 1]]
    assert len(up) >= 3
    seen = float(np.mean(np.diff(up[:3])))
    assert abs(seen - period) / period < 0.25
    first, later = np.max(np.abs(rw[tw < up[1]])), np.max(np.abs(rw[tw > up[2]]))
    assert later < 0.5 * first                                 # damped
    assert np.max(np.abs(h["q_deg_per_s"][(h["t_s"] > 1.0) & (h["t_s"] < 4.0)])) > 1.0   # short period excited
    assert np.max(np.abs(h["roll_deg"][(h["t_s"] > 16.0) & (h["t_s"] < 30.0)])) > 5.0    # the pulse banks it


def _isa_density(alt_m):
    """ISA troposphere density at geometric height ``alt_m`` (geopotential with r0 = 6 356 766 m)."""
    h = 6356766.0 * alt_m / (6356766.0 + alt_m)
    temperature = 288.15 - 0.0065 * h
    return 1.225 * (temperature / 288.15) ** (9.80665 / (287.05287 * 0.0065) - 1.0)


def _cardano_induced_velocity(k, speed):
    """docs/aircraft_data.md §4.5 (Cardano with −d/2a): the one real root of v³ + 2V v² + V² v − k."""
    b, c, d = 2.0 * speed, speed * speed, -k
    q = -b ** 3 / 27.0 + b * c / 6.0 - d / 2.0
    r = c / 3.0 - b * b / 9.0
    s = math.sqrt(q * q + r ** 3)
    return np.cbrt(q + s) + np.cbrt(q - s) - b / 3.0


def _independent_top_speed(vehicle):
    """Level flight at full throttle on a flat non-rotating Earth (g0), written out again: the
    speed where two Cardano propellers' thrust balances the trimmed polar's drag, with the body-axis
    X, Z and pitching-moment balances solved for α and δe (thrust line at the CG's height), below
    the flat-rating altitude (full rated power)."""
    d, a, m = vehicle.data["derivatives"], vehicle.data["aero"], vehicle.data["mass"]
    p = vehicle.data["propeller1"]
    rho = _isa_density(vehicle.data["initial"]["alt_m"])
    assert vehicle.data["initial"]["alt_m"] < p["power_flat_rated_alt_m"]
    area = math.pi * p["diameter_m"] ** 2 / 4.0
    power = p["power_max_kW"] * 1e3 * p["efficiency_ratio"]
    weight = m["mass_kg"] * G0

    def residual_x(speed):
        def balance(z):
            alpha, elevator = z
            qs = 0.5 * rho * speed ** 2 * a["ref_area_m2"]
            lift = qs * (d["lift_0_coeff"] + d["lift_alpha_per_rad"] * alpha + d["lift_elevator_per_rad"] * elevator)
            drag = qs * (d["drag_0_coeff"] + d["drag_alpha_per_rad"] * alpha)
            return [-drag * math.sin(alpha) - lift * math.cos(alpha) + weight * math.cos(alpha),
                    d["pitch_0_coeff"] + d["pitch_alpha_per_rad"] * alpha + d["pitch_elevator_per_rad"] * elevator]
        alpha, elevator = fsolve(balance, [0.0, 0.02], xtol=1e-12)
        qs = 0.5 * rho * speed ** 2 * a["ref_area_m2"]
        lift = qs * (d["lift_0_coeff"] + d["lift_alpha_per_rad"] * alpha + d["lift_elevator_per_rad"] * elevator)
        drag = qs * (d["drag_0_coeff"] + d["drag_alpha_per_rad"] * alpha)
        u = speed * math.cos(alpha)
        v_i = _cardano_induced_velocity(power / (2.0 * rho * area), u)
        thrust = 2.0 * (2.0 * rho * area * v_i * (u + v_i))
        return thrust - drag * math.cos(alpha) + lift * math.sin(alpha) - weight * math.sin(alpha)

    return brentq(residual_x, 80.0, 200.0, xtol=1e-9)


def _model_top_speed(vehicle):
    """The fastest speed the package trims at (above it the trim names controls.throttle_max_ratio)."""
    lo, hi = 103.0, 160.0
    with pytest.raises(InputError, match="controls.throttle_max_ratio"):
        trim(vehicle, speed=hi)
    while hi - lo > 2e-3:
        mid = 0.5 * (lo + hi)
        try:
            trim(vehicle, speed=mid)
            lo = mid
        except InputError:
            hi = mid
    return lo


C99 = {"propeller1.power_max_kW": 533.2, "propeller2.power_max_kW": 533.2,   # 2 x PT6A-36, 715 shp
       "mass.mass_kg": 5125.6, "initial.alt_m": 2438.4}                       # 11 300 lb, 8 000 ft


@pytest.mark.parametrize("overrides, published_kt", [({}, 247.0), (C99, 268.0)], ids=["model99", "c99"])
def test_top_speed_matches_an_independent_balance_and_the_published_speed(vehicle, overrides, published_kt):
    """Full power, level: the package's top speed (trim bisection) is the speed at which an
    independent Cardano propeller balances Roskam's drag, to 0.15 % (Earth rotation and gravity
    model account for ~0.03 %; leaving out the induced velocity would move it 0.6 %, η twice 5 %),
    and within ±3 % of the published figure:
    - the shipped Model 99 (2 × 550 shp, 7 000 lb, 5 000 ft): 244.5 kt against the write-up's
      247 kt (the speed it flew at full power; its table gives it as the B99's maximum cruising speed);
    - the C99 (2 × 715 shp, 11 300 lb, 8 000 ft, its PT6A-36 taken to hold its rating there as the
      PT6A-21 does): 268.9 kt against its published maximum speed, 268 kt at 8 000 ft."""
    v = vehicle.with_overrides(overrides, origin="test")
    top = _model_top_speed(v)
    expected = _independent_top_speed(v)
    assert abs(top - expected) / expected < 1.5e-3
    assert abs(top / KT / published_kt - 1.0) < 0.03


def test_flown_top_speed_case_holds_the_altitude_and_reaches_the_trim_top_speed(vehicle):
    """trajectories/beech99/top_speed.toml, as the write-up flew it: full power from the 201 kt trim,
    altitude held by the elevator. The speed settles (less than 1e-3 m/s in the last 10 s, from 1 m/s/s at
    full throttle; what is left is the slow drift of a wings-free flight over the round Earth), the
    height is back on 5 000 ft within 0.05 m, and the final speed is the trim bisection's top
    speed to 0.05 %, within ±3 % of 247 kt."""
    top_case = load_vehicle(ROOT / "beech99" / "top_speed.toml")
    flown = run_flight(top_case, history_dt=1.0)
    s, h = flown.summary, flown.history
    assert s["status"] == "completed"
    end = h[h["t_s"] >= h["t_s"].iloc[-1] - 10.0]
    assert np.ptp(end["airspeed_m_per_s"]) < 1e-3
    assert abs(end["alt_m"].iloc[-1] - 1524.0) < 0.05
    assert np.max(np.abs(h["alt_m"] - 1524.0)) < 30.0
    final = end["airspeed_m_per_s"].iloc[-1]
    assert final == pytest.approx(_model_top_speed(vehicle), rel=5e-4)
    assert abs(final / KT / 247.0 - 1.0) < 0.03
    assert h["throttle1_ratio"].iloc[-1] == h["throttle2_ratio"].iloc[-1] == pytest.approx(1.0, abs=1e-12)


def _copy(tmp_path):
    shutil.copytree(ROOT / "beech99", tmp_path / "beech99")
    return tmp_path / "beech99" / "vehicle.toml"


@pytest.mark.parametrize("edit, key", [
    (("power_max_kW = 410.13           # PT6A-20, 550 shp\n", ""), "propeller1.power_max_kW"),
    (("power_flat_rated_alt_m = 4267.2 # 14 000 ft\n", "power_flat_rated_alt_m = -1.0\n"), "propeller1.power_flat_rated_alt_m"),
    (("[propeller2]\npower_max_kW = 410.13\n", "[propeller2]\n"), "propeller2.power_max_kW"),
    (("efficiency_ratio = 0.85\n", "efficiency_ratio = 1.5\n"), "propeller1.efficiency_ratio"),
    (("[propeller2]", "[propellerX]"), "propeller2"),                     # engine2 is a propeller without one
    (('engine_model = "propeller"\nthrust_max_kN = 0.0             # not used',
      'engine_model = "constant_thrust"\nthrust_max_kN = 0.0             # not used'), "propeller1"),
])
def test_bad_propeller_input_is_one_line_naming_the_key(tmp_path, capsys, edit, key):
    toml = _copy(tmp_path)
    text = toml.read_text()
    assert edit[0] in text
    text = text.replace(edit[0], edit[1], 1)
    if key == "propeller2":          # the renamed table is unknown; drop it so the cross-check speaks
        text = text[:text.index("[propellerX]")] + text[text.index("[controls]"):]
    toml.write_text(text)
    assert main(["nominal", str(toml.parent), "--out", str(tmp_path / "out"), "--no-plot"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and key in err and "vehicle.toml" in err


def test_altitude_hold_flies_to_its_reference_from_either_side(vehicle):
    """The hold's signs: with the reference 15 m above or below the trim altitude, the aircraft
    climbs or descends to it (within 0.1 m after 200 s) at full power."""
    top_case = load_vehicle(ROOT / "beech99" / "top_speed.toml")
    for offset in (15.0, -15.0):
        moved = top_case.with_overrides({"altitude_hold.alt_m": 1524.0 + offset, "simulation.duration_s": 200.0},
                                        origin="test")
        h = run_flight(moved, history_dt=1.0).history
        assert abs(h["alt_m"].iloc[-1] - (1524.0 + offset)) < 0.1
        assert np.sign(h["alt_m"].iloc[40] - 1524.0) == np.sign(offset)


def test_height_and_climb_on_the_flat_earth_are_minus_down():
    """Flat Earth (the RCAM's): the hold reads h = −(NED down) and ḣ = −v_down from the state."""
    from bellerophon.core.aircraft import _height_and_climb
    from bellerophon.core.state import N_STATE, R_ECI, V_ECI
    _, core = aircraft_models(load_vehicle(ROOT / "rcam"))
    x = np.zeros(N_STATE)
    x[R_ECI:R_ECI + 3] = (10.0, 20.0, -1234.5)
    x[V_ECI:V_ECI + 3] = (80.0, 3.0, -4.25)
    assert _height_and_climb(0.0, x, core) == (1234.5, 4.25)


@pytest.mark.parametrize("edit, key", [
    (("alt_gain_deg_per_m = 0.0134\n", "alt_gain_deg_per_m = -0.0134\n"), "altitude_hold.alt_gain_deg_per_m"),
    (("integral_gain_deg_per_m_s = 0.0008\n", ""), "altitude_hold.integral_gain_deg_per_m_s"),
    (("alt_m = 1524.0\n", 'alt_m = "high"\n'), "altitude_hold.alt_m"),
])
def test_bad_altitude_hold_is_one_line_naming_the_key(tmp_path, capsys, edit, key):
    toml = _copy(tmp_path).parent / "top_speed.toml"
    text = toml.read_text()
    assert edit[0] in text
    toml.write_text(text.replace(edit[0], edit[1], 1))
    assert main(["nominal", str(toml), "--out", str(tmp_path / "out"), "--no-plot"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and key in err and "top_speed.toml" in err
