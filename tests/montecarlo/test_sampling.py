"""Per-run input draws: keyed streams, distributions, Latin hypercube, independence."""
import zlib

import numpy as np
import pytest
from scipy import stats

from bellerophon.montecarlo import load_campaign
from bellerophon.montecarlo.distributions import Normal
from bellerophon.montecarlo.sampling import draw_inputs, lhs_permutation, seed_sequence_words, uniforms
from bellerophon.vehicle import load_vehicle


@pytest.fixture(scope="module")
def vehicle():
    return load_vehicle()


def _campaign(tmp_path, vehicle, dispersions, runs=200, seed=11, sampling="random", name="c.toml"):
    text = f'[campaign]\nvehicle = "unused"\nruns = {runs}\nseed = {seed}\nsampling = "{sampling}"\n'
    for d in dispersions:
        text += "\n[[dispersion]]\n" + "\n".join(f"{k} = {v!r}".replace("'", '"') for k, v in d.items()) + "\n"
    path = tmp_path / name
    path.write_text(text)
    return load_campaign(path, vehicle=vehicle)


ISP = {"path": "stage1.isp_vac_s", "dist": "normal", "mode": "scale", "sigma": 0.005}
DENS = {"path": "environment.density_scale", "dist": "uniform", "half_width": 0.1}
ROLL = {"path": "launch.attitude_error_roll_deg", "dist": "uniform", "low": 0.0, "high": 1.0}
BIAS = {"path": "stage2.tvc.bias_y_deg", "dist": "choice", "values": [-0.05, 0.0, 0.05], "weights": [1.0, 2.0, 1.0]}
PITCH = {"path": "launch.attitude_error_pitch_deg", "dist": "normal", "sigma": 1.0, "clip_sigma": 2.0}


def test_run_zero_is_the_nominal(tmp_path, vehicle):
    c = _campaign(tmp_path, vehicle, [ISP, DENS, BIAS, PITCH])
    row = draw_inputs(c).loc[0]
    assert row["stage1.isp_vac_s"] == 280.0
    assert row["environment.density_scale"] == 1.0
    assert row["stage2.tvc.bias_y_deg"] == 0.0
    assert row["launch.attitude_error_pitch_deg"] == 0.0


def _u(seed, k, path):
    word = int(np.random.SeedSequence(seed, spawn_key=(k, zlib.crc32(path))).generate_state(1, np.uint64)[0])
    return ((word >> 11) + 0.5) / 2.0 ** 53


def test_value_is_a_function_of_seed_run_and_path(tmp_path, vehicle):
    """Run k, path p: one uniform from the first state word of SeedSequence(seed, spawn_key=(k, crc32(p)))."""
    c = _campaign(tmp_path, vehicle, [PITCH, ISP], seed=11)
    table = draw_inputs(c)
    for k in (1, 17, 199):
        u = _u(11, k, b"launch.attitude_error_pitch_deg")
        expected = 1.0 * stats.truncnorm.ppf(u, -2.0, 2.0)
        assert table.loc[k, "launch.attitude_error_pitch_deg"] == pytest.approx(expected, rel=1e-9, abs=1e-12)
        u = _u(11, k, b"stage1.isp_vac_s")
        expected = 280.0 * (1 + 0.005 * stats.truncnorm.ppf(u, -3.0, 3.0))
        assert table.loc[k, "stage1.isp_vac_s"] == pytest.approx(expected, rel=1e-12)


def test_the_vectorised_hash_is_numpys_seed_sequence():
    """seed_sequence_words (the chunk's uniforms at once) returns, bit for bit, the first uint64 of
    SeedSequence(seed, spawn_key=(run, key)).generate_state for seeds of 1 to 5 words, run ids up
    to the campaign cap and any 32-bit key."""
    rng = np.random.default_rng(3)
    for seed in [0, 1, 20240611, 2**32 - 1, 2**32, 2**64 + 7, 2**150 + 12345]:
        runs = np.r_[0, 1, 2, rng.integers(3, 10_000_000, 40)]
        keys = np.r_[0, 2**32 - 1, rng.integers(0, 2**32, 6)]
        got = seed_sequence_words(seed, runs, keys)
        want = np.array([[np.random.SeedSequence(seed, spawn_key=(int(r), int(k))).generate_state(1, np.uint64)[0]
                          for k in keys] for r in runs], dtype=np.uint64)
        np.testing.assert_array_equal(got, want)


@pytest.mark.parametrize("sampling", ["random", "lhs"])
def test_subset_rows_equal_full_rows(tmp_path, vehicle, sampling):
    c = _campaign(tmp_path, vehicle, [ISP, DENS, BIAS], sampling=sampling)
    full = draw_inputs(c)
    ids = [0, 199, 5, 42]
    part = draw_inputs(c, ids)
    assert list(part.index) == ids
    np.testing.assert_array_equal(part.to_numpy(), full.loc[ids].to_numpy())
    np.testing.assert_array_equal(draw_inputs(c).to_numpy(), full.to_numpy())     # repeatable


@pytest.mark.parametrize("sampling", ["random", "lhs"])
def test_adding_a_dispersion_leaves_the_others_unchanged(tmp_path, vehicle, sampling):
    a = _campaign(tmp_path, vehicle, [ISP, DENS], sampling=sampling, name="a.toml")
    b = _campaign(tmp_path, vehicle, [BIAS, DENS, PITCH, ISP], sampling=sampling, name="b.toml")
    ta, tb = draw_inputs(a), draw_inputs(b)
    for col in ("stage1.isp_vac_s", "environment.density_scale"):
        np.testing.assert_array_equal(ta[col].to_numpy(), tb[col].to_numpy())


def test_seed_changes_the_draws(tmp_path, vehicle):
    a = draw_inputs(_campaign(tmp_path, vehicle, [ISP], seed=1, name="a.toml"))
    b = draw_inputs(_campaign(tmp_path, vehicle, [ISP], seed=2, name="b.toml"))
    assert (a["stage1.isp_vac_s"].iloc[1:] != b["stage1.isp_vac_s"].iloc[1:]).all()


def test_truncated_normal_matches_scipy_truncnorm(tmp_path, vehicle):
    c = _campaign(tmp_path, vehicle, [PITCH], runs=4001)
    z = draw_inputs(c)["launch.attitude_error_pitch_deg"].to_numpy()[1:]
    assert z.min() >= -2.0 and z.max() <= 2.0
    assert stats.kstest(z, stats.truncnorm(-2.0, 2.0).cdf).pvalue > 1e-3
    assert abs(z.std() - stats.truncnorm(-2, 2).std()) < 0.03


def test_scale_mode_is_relative(tmp_path, vehicle):
    c = _campaign(tmp_path, vehicle, [ISP], runs=4001)
    isp = draw_inputs(c)["stage1.isp_vac_s"].to_numpy()[1:]
    assert isp.std() == pytest.approx(280.0 * 0.005 * stats.truncnorm(-3, 3).std(), rel=0.05)
    assert abs(isp.mean() - 280.0) < 0.1
    assert isp.min() >= 280.0 * (1 - 0.015) and isp.max() <= 280.0 * (1 + 0.015)


def test_uniform_and_choice(tmp_path, vehicle):
    c = _campaign(tmp_path, vehicle, [DENS, BIAS], runs=4001)
    t = draw_inputs(c).iloc[1:]
    dens = t["environment.density_scale"].to_numpy()
    assert dens.min() >= 0.9 and dens.max() <= 1.1
    assert stats.kstest(dens, stats.uniform(0.9, 0.2).cdf).pvalue > 1e-3
    values, counts = np.unique(t["stage2.tvc.bias_y_deg"].to_numpy(), return_counts=True)
    np.testing.assert_allclose(values, [-0.05, 0.0, 0.05])
    assert stats.chisquare(counts, f_exp=np.array([0.25, 0.5, 0.25]) * counts.sum()).pvalue > 1e-3


def test_perturbation_uses_one_uniform_per_draw():
    u = np.array([1e-9, 0.5, 1 - 1e-9])
    np.testing.assert_allclose(Normal(sigma=2.0, clip_sigma=3.0).draw(u), 2.0 * stats.truncnorm.ppf(u, -3, 3),
                               rtol=1e-9)
    assert np.all(np.isfinite(Normal(sigma=1.0, clip_sigma=float("inf")).draw(uniforms(5, range(1000), "x_m"))))


def test_latin_hypercube_fills_every_stratum_once(tmp_path, vehicle):
    runs = 101
    c = _campaign(tmp_path, vehicle, [ROLL, DENS], runs=runs, sampling="lhs")
    t = draw_inputs(c)
    u = t["launch.attitude_error_roll_deg"].to_numpy()[1:]          # value = 0 + U(0, 1)
    strata = np.floor(u * (runs - 1)).astype(int)
    np.testing.assert_array_equal(np.sort(strata), np.arange(runs - 1))
    np.testing.assert_array_equal(strata, lhs_permutation(11, "launch.attitude_error_roll_deg", runs - 1))
    d = (t["environment.density_scale"].to_numpy()[1:] - 0.9) / 0.2
    np.testing.assert_array_equal(np.sort(np.floor(d * (runs - 1)).astype(int)), np.arange(runs - 1))
    # the two dispersions are stratified independently
    assert abs(stats.spearmanr(u, d).statistic) < 0.3
