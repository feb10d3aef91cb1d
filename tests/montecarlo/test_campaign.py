"""Campaign files: the shipped campaigns, and every kind of bad file -> one InputError."""
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from bellerophon.montecarlo import load_campaign
from bellerophon.results.requirement import Requirement
from bellerophon.errors import InputError

REPO = Path(__file__).resolve().parents[2]
B1 = REPO / "trajectories" / "b1"


def test_default_campaign_has_the_issue_dispersions_with_physics_sigmas():
    c = load_campaign(REPO / "campaigns" / "default.toml")
    by = {d.path: d for d in c.dispersions}
    assert c.runs == 1000 and c.vehicle.n_stages == 3
    for k in (1, 2, 3):
        s = f"stage{k}"
        assert (by[f"{s}.isp_vac_s"].mode, by[f"{s}.isp_vac_s"].distribution.sigma) == ("scale", 0.005)
        assert (by[f"{s}.propellant_mass_kg"].mode, by[f"{s}.propellant_mass_kg"].distribution.sigma) == ("scale", 0.005)
        assert (by[f"{s}.inert_mass_kg"].mode, by[f"{s}.inert_mass_kg"].distribution.sigma) == ("scale", 0.02)
        for ax in "yz":
            assert by[f"{s}.thrust_misalignment_{ax}_deg"].distribution.sigma == 0.1
            assert by[f"{s}.mass_properties.cg_offset_{ax}_m"].distribution.sigma == 0.002
            assert by[f"{s}.tvc.bias_{ax}_deg"].distribution.sigma == 0.05
        assert by[f"{s}.aero.ca_scale"].distribution.sigma == 0.10
        assert by[f"{s}.aero.cn_alpha_scale"].distribution.sigma == 0.10
    assert by["environment.density_scale"].distribution.sigma == 0.05
    assert by["environment.wind_north_offset_m_per_s"].distribution.sigma == 5.0
    assert by["environment.wind_east_offset_m_per_s"].distribution.sigma == 5.0
    for ax in ("roll", "pitch", "yaw"):
        assert by[f"launch.attitude_error_{ax}_deg"].distribution.sigma == 1.0
    assert all(d.dist == "normal" and d.distribution.clip_sigma == 3.0 for d in c.dispersions)
    assert c.requirement.minimum == {"periapsis_alt_km": 300.0}
    assert c.requirement.success_ratio == 0.9986


def test_purdue_campaign_varies_only_masses_and_isp():
    c = load_campaign(REPO / "campaigns" / "purdue.toml")
    assert {d.path.split(".", 1)[1] for d in c.dispersions} == {"isp_vac_s", "propellant_mass_kg", "inert_mass_kg"}
    assert len(c.dispersions) == 9
    assert all(d.distribution.clip_sigma == 3.0 and d.dist == "normal" for d in c.dispersions)
    assert c.requirement.minimum == {"periapsis_alt_km": 300.0}
    assert c.requirement.success_ratio == 0.9986
    assert c.runs == 10000


def test_vehicle_is_resolved_relative_to_the_campaign_file(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    c = load_campaign(REPO / "tests" / "data" / "small.toml")
    assert c.vehicle.source == (B1 / "vehicle.toml").resolve()
    assert c.name == "small" and c.chunk_runs == 2
    assert len(c.sha256) == 64


def test_apply_overrides_without_touching_the_nominal():
    c = load_campaign(REPO / "tests" / "data" / "small.toml")
    v = c.apply(pd.Series({"stage1.isp_vac_s": 281.5, "stage3.inert_mass_kg": 3.0,
                           "environment.density_scale": 1.05, "stage2.tvc.bias_y_deg": 0.05,
                           "launch.attitude_error_pitch_deg": -0.2}))
    assert v.get("stage1.isp_vac_s") == 281.5 and v.get("stage2.tvc.bias_y_deg") == 0.05
    assert c.vehicle.get("stage1.isp_vac_s") == 280.0


GOOD = f'''[campaign]
vehicle = "{B1}"
runs = 10
seed = 1

[requirement]
[requirement.min]
periapsis_alt_km = 300.0

[[dispersion]]
path = "stage1.isp_vac_s"
dist = "normal"
mode = "scale"
sigma = 0.005
'''

# name -> (text replacement (old, new) applied to GOOD, or full text; key expected in the message)
BAD = {
    "unknown_path": (("stage1.isp_vac_s", "stage1.isp_vacuum_s"), "dispersion[0] (stage1.isp_vacuum_s).path"),
    "non_numeric_path": (("stage1.isp_vac_s", "stage1.ignition_mode"), "dispersion[0] (stage1.ignition_mode).path"),
    "negative_sigma": (("sigma = 0.005", "sigma = -0.005"), "dispersion[0] (stage1.isp_vac_s).sigma"),
    "unknown_distribution": (('dist = "normal"', 'dist = "gaussian"'), "dispersion[0] (stage1.isp_vac_s).dist"),
    "unknown_mode": (('mode = "scale"', 'mode = "multiply"'), "dispersion[0] (stage1.isp_vac_s).mode"),
    "malformed_toml": (("sigma = 0.005", "sigma = = 0.005"), "(TOML syntax)"),
    "missing_runs": (("runs = 10\n", ""), "campaign.runs"),
    "missing_seed": (("seed = 1\n", ""), "campaign.seed"),
    "missing_path": (('path = "stage1.isp_vac_s"\n', ""), "dispersion[0].path"),
    "missing_sigma": (("sigma = 0.005\n", ""), "dispersion[0] (stage1.isp_vac_s).sigma"),
    "typo_key": (("sigma = 0.005", "sigma = 0.005\nsigm = 1"), "dispersion[0].sigm"),
    "unknown_table": (("[requirement]\n", "[requirements]\nx = 1\n[requirement]\n"), "requirements"),
    "zero_runs": (("runs = 10", "runs = 0"), "campaign.runs"),
    "float_seed": (("seed = 1", "seed = 1.5"), "campaign.seed"),
    "bad_sampling": (("seed = 1", 'seed = 1\nsampling = "sobol"'), "campaign.sampling"),
    "scale_too_wide": (("sigma = 0.005", "sigma = 0.5"), "dispersion[0] (stage1.isp_vac_s).sigma"),
    "unknown_requirement_column": (("periapsis_alt_km = 300.0", "perigee_km = 300.0"), "requirement.min.perigee_km"),
    "wrong_parameter": (("sigma = 0.005", "sigma = 0.005\nhalf_width = 1.0"), "dispersion[0] (stage1.isp_vac_s).half_width"),
    "duplicate_path": (("sigma = 0.005\n", 'sigma = 0.005\n\n[[dispersion]]\npath = "stage1.isp_vac_s"\n'
                        'dist = "uniform"\nhalf_width = 1.0\n'), "dispersion[1] (stage1.isp_vac_s).path"),
    "uniform_low_above_high": (('dist = "normal"\nmode = "scale"\nsigma = 0.005',
                                'dist = "uniform"\nlow = 2.0\nhigh = 1.0'), "dispersion[0] (stage1.isp_vac_s).high"),
    "choice_weights_mismatch": (('dist = "normal"\nmode = "scale"\nsigma = 0.005',
                                 'dist = "choice"\nvalues = [1.0, 2.0]\nweights = [1.0]'),
                                "dispersion[0] (stage1.isp_vac_s).weights"),
    "set_with_normal": (('mode = "scale"', 'mode = "set"'), "dispersion[0] (stage1.isp_vac_s).mode"),
    "bad_success_ratio": (("[requirement]\n", "[requirement]\nsuccess_ratio = 99.86\n"), "requirement.success_ratio"),
    "too_many_runs": (("runs = 10", "runs = 10000001"), "campaign.runs"),
    "lhs_too_many_runs": (("runs = 10\nseed = 1", 'runs = 1000001\nseed = 1\nsampling = "lhs"'), "campaign.runs"),
    "missing_vehicle_dir": ((f'vehicle = "{B1}"', 'vehicle = "no/such/vehicle"'), "campaign.vehicle"),
}


def bad_campaign_text(name):
    (old, new), _ = BAD[name]
    assert old in GOOD, name
    return GOOD.replace(old, new, 1)


def test_good_template_loads(tmp_path):
    p = tmp_path / "good.toml"
    p.write_text(GOOD)
    c = load_campaign(p)
    assert c.runs == 10 and c.dispersions[0].nominal == 280.0


@pytest.mark.parametrize("name", sorted(BAD))
def test_bad_campaign_is_one_input_error_naming_file_and_key(tmp_path, name):
    p = tmp_path / f"{name}.toml"
    p.write_text(bad_campaign_text(name))
    with pytest.raises(InputError) as info:
        load_campaign(p)
    err = info.value
    assert BAD[name][1] in str(err)
    assert err.file == str(p)
    assert "\n" not in str(err)


def test_unknown_path_suggests_the_nearest_key(tmp_path):
    p = tmp_path / "c.toml"
    p.write_text(bad_campaign_text("unknown_path"))
    with pytest.raises(InputError, match="did you mean 'stage1.isp_vac_s'"):
        load_campaign(p)


def test_requirement_evaluation():
    runs = pd.DataFrame({"status": ["orbit", "orbit", "suborbital", "orbit", "error", "orbit"],
                         "periapsis_alt_km": [350.0, 250.0, -10.0, np.nan, np.nan, 400.0],
                         "tvc_saturated_time_s": [0.0, 0.0, 0.0, 0.0, np.nan, 9.0]})
    req = Requirement(minimum={"periapsis_alt_km": 300.0}, maximum={"tvc_saturated_time_s": 5.0})
    ok, mode = req.evaluate(runs)
    assert ok.tolist() == [True, False, False, False, False, False]
    assert mode.tolist() == ["", "periapsis_alt_km<300", "suborbital", "periapsis_alt_km<300", "error",
                             "tvc_saturated_time_s>5"]
