"""TVC-loop margins (bellerophon/linear/tvc_loop.py, slices.py): the margin computation against closed
forms, the linearisation of the flight code against itself at two step sizes and against the
sliding law's own bandwidth, and B1 along its ascent (the commands: tests/commands/test_linear_commands.py)."""
import math

import numpy as np
import pytest

from bellerophon.cli import main
from bellerophon.linear import slices as S, tvc_loop as L
from bellerophon.vehicle import load_vehicle


@pytest.mark.parametrize("gain", [0.3, 0.5, 0.8])
def test_margins_of_an_integrator_with_a_tick_delay(gain):
    """L(z) = K/(z(z − 1)) with tick T: ∠L = −π/2 − 3ωT/2, |L| = K/(2 sin(ωT/2)), so the phase
    crosses −180° at ω = π/(3T) where |L| = K (GM = 1/K), and |L| = 1 at ω_c = (2/T) asin(K/2),
    PM = π/2 − 3 asin(K/2), delay margin PM/ω_c."""
    import control

    tick = 0.02
    sys = control.ss([[0.0, 0.0], [1.0, 1.0]], [[1.0], [0.0]], [[0.0, gain]], [[0.0]], dt=tick)
    m = L.margins(sys)
    w_c = 2.0 / tick * math.asin(gain / 2.0)
    pm = math.pi / 2.0 - 3.0 * math.asin(gain / 2.0)
    assert m.gain_margin_db == pytest.approx(-20.0 * math.log10(gain), abs=1e-3)
    assert m.phase_crossover == pytest.approx(math.pi / (3.0 * tick), rel=1e-4)
    assert m.phase_margin_deg == pytest.approx(math.degrees(pm), abs=1e-3)
    assert m.gain_crossover == pytest.approx(w_c, rel=1e-5)
    assert m.delay_margin == pytest.approx(pm / w_c, rel=1e-4)


@pytest.fixture(scope="module")
def b1():
    return S.margin_table(load_vehicle(), every_s=20.0)


def test_jacobians_agree_at_two_step_sizes():
    p, slices = S.nominal_slices(load_vehicle(), every_s=60.0)
    for t, x, z, phase, stage in slices[:3]:
        a, b = L.linearize(t, x, z, phase, stage, p.core), L.linearize(t, x, z, phase, stage, p.core, scale=10.0)
        for name in ("phi", "gamma", "k_xi", "k_z", "z_xi"):
            u, v = getattr(a, name), getattr(b, name)
            assert np.max(np.abs(u - v)) < 1e-5 * max(1.0, np.max(np.abs(u))), name


def test_b1_crossover_is_the_sliding_law_bandwidth(b1):
    """Inside the boundary layer ṡ = −(η/Φ) s: the loop crosses over near η/Φ (10 rad/s for every
    B1 stage); every slice is inside the layer and stable with margin on both axes."""
    table, _ = b1
    v = load_vehicle()
    for k in (1, 2, 3):
        ap = v.data[f"stage{k}"]["autopilot"]
        bandwidth = ap["reaching_rad_per_s2"] / ap["boundary_layer_rad_per_s"]
        rows = table[table["stage"] == k]
        assert len(rows) >= 2
        assert np.all(np.abs(rows["gain_crossover_rad_per_s"] / bandwidth - 1.0) < 0.15)
    assert table["in_boundary_layer"].all()
    assert set(table["axis"]) == {"pitch", "yaw"}
    assert (table["phase_margin_deg"] > 0).all() and (table["gain_margin_dB"] > 0).all()


def test_b1_meets_its_margin_requirement(b1):
    table, _ = b1
    assert S.requirement_checks(table, load_vehicle()) == []
    req = load_vehicle().data["margins"]
    assert table["phase_margin_deg"].min() >= req["phase_margin_min_deg"]


def test_b1_closed_loop_is_stable_at_every_slice(b1):
    table, _ = b1
    assert table["closed_loop_stable"].all()


def test_launcher_modes_include_the_designed_attitude_loop(tmp_path):
    """Closed-loop modes of B1 at 25 s: the pitch and yaw attitude pairs sit at the integral
    sliding surface's ωn = √(k_i/2) (θ̈ + (k/2)θ̇ + (k_i/2)θ = 0, docs/model.md §8.3), the nozzle
    pairs near the actuator and boundary-layer bandwidths; ``bellerophon modes --at-s`` prints them."""
    v = load_vehicle()
    rows = S.launcher_modes(v, [25.0])
    ki = v.data["stage1"]["autopilot"]["integral_gain_per_s2"]
    for axis in ("pitch attitude loop", "yaw attitude loop"):
        osc = [r for r in rows if r["name"] == axis and r["eigenvalue_imag_rad_per_s"] > 0.1]
        assert len(osc) == 1
        assert osc[0]["omega_n_rad_per_s"] == pytest.approx(math.sqrt(ki / 2.0), rel=0.05)
        assert osc[0]["eigenvalue_real_per_s"] < 0
    assert sum(r["name"] == "nozzle actuator" for r in rows) == 2
    assert main(["modes", "--at-s", "25", "--out", str(tmp_path)]) == 0
    assert (tmp_path / "modes.csv").exists()
    assert main(["modes", "--out", str(tmp_path / "x")]) == 2          # a launcher needs --at-s
