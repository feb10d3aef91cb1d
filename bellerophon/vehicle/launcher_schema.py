"""The schema of a launcher's ``vehicle.toml`` (``kind = "launcher"``, the default) and its checks.

Every key carries its unit and every number a physical range in that unit (:class:`~bellerophon.
vehicle.schema.Num`), stated once in the tables below: :data:`SECTIONS` (the top-level tables),
:data:`STAGE_KEYS` and :data:`STAGE_SUBSECTIONS` (each ``[stageN]``), :data:`TABLES` (the columns
of its CSV tables). :func:`validate` checks a whole file, with the checks between keys; the same
checks apply to ``--set`` overrides and campaign dispersions. The aircraft schema is
:mod:`bellerophon.vehicle.aircraft_schema`.
"""
from bellerophon.core.model_ids import ATMOSPHERE_MODELS, ROUND_EARTH_GRAVITY
from bellerophon.errors import InputError

from .schema import (ANGLE, ATTITUDE_ERROR, BODY_RATE, DAMPING, DRAG_AREA, DRAG_COEFF, DURATION, GAIN, GUIDANCE_AIMS,
                     GUIDANCE_LAWS, INTEGRAL_GAIN, LATERAL, MASS, MASS_OR_NONE, MISALIGNMENT, RATE, REACHING, SCALE,
                     STATION, WIND, Num, check_section, choice)

# --- section -> key -> kind (a Num is a numeric key and its range) ----------------------
SECTIONS = {
    "": {"name": "str", "description": "str", "kind": choice("launcher", "aircraft")},
    "launch": {
        "lat_deg": Num(-90.0, 90.0), "lon_deg": ANGLE, "alt_m": Num(-1000.0, 1e6), "azimuth_deg": ANGLE,
        "pitch_deg": Num(-90.0, 90.0), "roll_deg": ANGLE, "attitude_error_roll_deg": ATTITUDE_ERROR,
        "attitude_error_pitch_deg": ATTITUDE_ERROR, "attitude_error_yaw_deg": ATTITUDE_ERROR,
        "rate_roll_deg_per_s": BODY_RATE, "rate_pitch_deg_per_s": BODY_RATE, "rate_yaw_deg_per_s": BODY_RATE,
        "greenwich_angle_deg": ANGLE,
    },
    "environment": {
        "atmosphere_model": choice(*ATMOSPHERE_MODELS), "gravity_model": choice(*ROUND_EARTH_GRAVITY),
        "density_scale": SCALE, "wind_table": "table", "wind_north_offset_m_per_s": WIND,
        "wind_east_offset_m_per_s": WIND, "aero_off_alt_km": Num(0.0, 1000.0, lo_open=True),
    },
    "guidance": {"steering_table": "table", "heading_reference_mode": choice("launch_plane", "local"),
                 "target_alt_km": Num(0.0, 1e5, lo_open=True), "freeze_time_s": Num(0.0, 1e4),
                 "solution_rate_Hz": RATE},
    "rcs": {"torque_max_N_m": Num(0.0, 1e6), "surface_gain_per_s": GAIN, "reaching_rad_per_s2": REACHING,
            "boundary_layer_rad_per_s": GAIN, "integral_gain_per_s2": INTEGRAL_GAIN},
    "simulation": {
        "gnc_rate_powered_Hz": RATE, "gnc_rate_coast_Hz": RATE, "gnc_rate_vacuum_coast_Hz": RATE,
        "point_mass_rate_powered_Hz": RATE, "point_mass_rate_coast_Hz": Num(0.01, 10000.0),
        "steps_per_tick_count": Num(1, 100, integer=True), "max_flight_time_s": Num(1.0, 1e6),
        "loss_of_control_deg": Num(0.0, 180.0, lo_open=True), "orbit_min_periapsis_alt_km": Num(0.0, 1e5),
        "jet_damping_mode": choice("on", "off"), "mdot_momentum_term_mode": choice("none", "mathworks"),
    },
    "fairing": {"mass_kg": MASS_OR_NONE, "jettison_stage_count": Num(1, 100, integer=True),
                "drag_area_m2": DRAG_AREA, "drag_coeff": DRAG_COEFF},
    "payload": {"mass_kg": MASS_OR_NONE},
    "margins": {"gain_margin_min_dB": Num(0.0, 100.0), "phase_margin_min_deg": Num(0.0, 180.0),
                "slice_every_s": Num(0.1, 1e4)},
}
OPTIONAL_SECTIONS = ("margins",)
"""Launcher tables a file may leave out: the TVC-loop margin requirement (bellerophon margins)."""
STAGE_KEYS = {
    "propellant_mass_kg": MASS, "inert_mass_kg": MASS, "isp_vac_s": Num(50.0, 500.0),
    "thrust_vac_kN": Num(0.0, 1e5, lo_open=True), "thrust_table": "table",
    "burn_rate_scale": Num(0.1, 10.0), "nozzle_exit_area_m2": Num(0.0, 100.0),
    "thrust_station_m": STATION, "thrust_misalignment_y_deg": MISALIGNMENT,
    "thrust_misalignment_z_deg": MISALIGNMENT, "thrust_offset_y_m": LATERAL, "thrust_offset_z_m": LATERAL,
    "ignition_mode": choice("release", "delay", "time", "apoapsis"), "ignition_delay_s": DURATION,
    "ignition_time_s": DURATION, "ignition_apoapsis_lead_ratio": Num(0.0, 10.0), "separation_delay_s": DURATION,
    "spent_drag_area_m2": DRAG_AREA, "spent_drag_coeff": DRAG_COEFF,
    "steering_mode": choice(*GUIDANCE_LAWS), "steering_aim_mode": choice(*GUIDANCE_AIMS),
}
SPENT_KEYS = ("spent_drag_area_m2", "spent_drag_coeff")
"""Required for every stage that separates (all but the last): its fall to the ground (docs/model.md §6.3)."""
STAGE_OPTIONAL = {"thrust_vac_kN", "thrust_table", "ignition_delay_s", "ignition_time_s",
                  "ignition_apoapsis_lead_ratio", "steering_mode", "steering_aim_mode", *SPENT_KEYS}
SECTION_OPTIONAL = {"guidance": ("target_alt_km", "freeze_time_s", "solution_rate_Hz"),
                    "margins": ("gain_margin_min_dB", "phase_margin_min_deg", "slice_every_s")}
"""Keys a section may leave out: the closed-loop targets, required once a stage flies closed loop."""
SUBSECTION_OPTIONAL = {"mass_properties": ("ixz_full_kg_m2", "ixz_empty_kg_m2")}
"""Stage sub-table keys that may be left out: the product of inertia (0: principal axes)."""
STAGE_SUBSECTIONS = {
    "mass_properties": {
        "cg_full_station_m": STATION, "cg_empty_station_m": STATION,
        "inertia_full_kg_m2": Num(0.0, 1e11, lo_open=True, size=3),
        "inertia_empty_kg_m2": Num(0.0, 1e11, lo_open=True, size=3),
        "inertia_scale": Num(0.0, 10.0, lo_open=True), "cg_offset_y_m": LATERAL, "cg_offset_z_m": LATERAL,
        "ixz_full_kg_m2": Num(-1e11, 1e11), "ixz_empty_kg_m2": Num(-1e11, 1e11),
        "nose_station_m": STATION, "length_m": Num(0.0, 1000.0, lo_open=True),
        "diameter_m": Num(0.0, 100.0, lo_open=True),
    },
    "aero": {"aero_table": "table", "ca_scale": SCALE, "cn_alpha_scale": SCALE, "cp_shift_m": Num(-100.0, 100.0),
             "pitch_damping_per_rad": DAMPING, "roll_damping_per_rad": DAMPING},
    "tvc": {"limit_deg": Num(0.0, 90.0, lo_open=True), "time_constant_s": Num(0.0, 10.0, lo_open=True),
            "rate_limit_deg_per_s": Num(0.0, 1e4, lo_open=True), "bias_y_deg": MISALIGNMENT,
            "bias_z_deg": MISALIGNMENT, "gain_scale": SCALE},
    "autopilot": {"surface_gain_per_s": GAIN, "reaching_rad_per_s2": REACHING,
                  "boundary_layer_rad_per_s": GAIN, "integral_gain_per_s2": INTEGRAL_GAIN},
}
TABLES = {
    "aero_table": ({"mach": Num(0.0, 100.0), "ca_power_off_coeff": Num(0.0, 100.0),
                    "ca_base_coeff": Num(0.0, 100.0), "cn_alpha_per_rad": Num(0.0, 100.0),
                    "cp_ratio": Num(0.0, 1.0)}, "mach"),
    "steering_table": ({"t_s": DURATION, "pitch_deg": Num(-90.0, 90.0), "azimuth_deg": ANGLE}, "t_s"),
    "thrust_table": ({"t_s": DURATION, "thrust_vac_kN": Num(0.0, 1e5)}, "t_s"),
}
"""A launcher's own CSV tables: table key -> ({column: range in its unit}, column that must increase
strictly); the wind table is :data:`~bellerophon.vehicle.schema.WIND_TABLE`."""


def _is_stage(name):
    return name.startswith("stage") and name[5:].isdigit()


def key_spec(path):
    """The schema entry of a dotted launcher path (a :class:`Num` for a numeric key, a kind name
    or a choice otherwise), or None for a path the schema does not have."""
    parts = path.split(".")
    if len(parts) == 1:
        return SECTIONS[""].get(parts[0])
    if _is_stage(parts[0]):
        if len(parts) == 2:
            return STAGE_KEYS.get(parts[1])
        return STAGE_SUBSECTIONS.get(parts[1], {}).get(parts[2]) if len(parts) == 3 else None
    return SECTIONS.get(parts[0], {}).get(parts[1]) if len(parts) == 2 else None


def optional_paths(data):
    """The dotted paths of the optional keys an override may add to the tables of ``data``."""
    for name, keys in SECTION_OPTIONAL.items():
        if isinstance(data.get(name), dict):
            yield from (f"{name}.{key}" for key in keys)
    for name, stage in data.items():
        if _is_stage(name) and isinstance(stage, dict):
            yield from (f"{name}.{key}" for key in sorted(STAGE_OPTIONAL))
            for sub, keys in SUBSECTION_OPTIONAL.items():
                if isinstance(stage.get(sub), dict):
                    yield from (f"{name}.{sub}.{key}" for key in keys)


def validate(file, data):
    """Check every section and key of a launcher's vehicle dictionary and the checks between keys
    (InputError naming ``file`` on the first problem); return the number of stages."""
    for name, spec in SECTIONS.items():
        if name == "":
            check_section(file, "", data, spec, optional=("description", "kind"))
        elif name not in data:
            if name in OPTIONAL_SECTIONS:
                continue
            raise InputError(file, name, f"a required table [{name}] that is missing")
        else:
            check_section(file, name, data[name], spec, SECTION_OPTIONAL.get(name, ()))
    n = 0
    while f"stage{n + 1}" in data:
        n += 1
        _validate_stage(file, data, n)
    if n == 0:
        raise InputError(file, "stage1", "at least one table [stage1]")
    for k in range(1, n + 1):
        stage = data[f"stage{k}"]
        if stage.get("steering_mode") == "linear_tangent" and stage["steering_aim_mode"] == "coast_apoapsis" and \
                (k == n or data[f"stage{k + 1}"]["ignition_mode"] != "apoapsis"):
            raise InputError(file, f"stage{k}.steering_aim_mode", "'insertion' here: 'coast_apoapsis' needs a next "
                                                                  "stage with ignition_mode = 'apoapsis'")
    for k in range(1, n):
        for key in SPENT_KEYS:
            if key not in data[f"stage{k}"]:
                raise InputError(file, f"stage{k}.{key}", "a required key for a stage that separates (every stage "
                                                          "but the last falls to the ground, docs/model.md §6.3)")
    extra = set(data) - set(SECTIONS) - {f"stage{k}" for k in range(1, n + 1)} - {"name", "description", "kind"}
    if extra:
        raise InputError(file, sorted(extra)[0], "an unknown table or key (stages must be numbered stage1, stage2, ...)")
    if data["fairing"]["jettison_stage_count"] > n:
        raise InputError(file, "fairing.jettison_stage_count", f"expected an integer in [1, {n}] (a stage number), "
                                                               f"got {data['fairing']['jettison_stage_count']!r}")
    return n


def _validate_stage(file, data, n):
    """The checks of table [stageN] on its own and against [guidance]."""
    prefix = f"stage{n}"
    stage = data[prefix]
    subs = {k: v for k, v in stage.items() if isinstance(v, dict)}
    check_section(file, prefix, {k: v for k, v in stage.items() if k not in subs}, STAGE_KEYS, STAGE_OPTIONAL)
    for sub, spec in STAGE_SUBSECTIONS.items():
        if sub not in subs:
            raise InputError(file, f"{prefix}.{sub}", f"a required table [{prefix}.{sub}] that is missing")
        check_section(file, f"{prefix}.{sub}", subs[sub], spec, SUBSECTION_OPTIONAL.get(sub, ()))
    for sub in subs:
        if sub not in STAGE_SUBSECTIONS:
            raise InputError(file, f"{prefix}.{sub}", "an unknown table (allowed: " + ", ".join(STAGE_SUBSECTIONS) + ")")
    if ("thrust_vac_kN" in stage) == ("thrust_table" in stage):
        raise InputError(file, f"{prefix}.thrust_vac_kN", "exactly one of thrust_vac_kN or thrust_table")
    needed = {"delay": "ignition_delay_s", "time": "ignition_time_s", "apoapsis": "ignition_apoapsis_lead_ratio"}
    mode = stage["ignition_mode"]
    if mode in needed and needed[mode] not in stage:
        raise InputError(file, f"{prefix}.{needed[mode]}", f"required with ignition_mode = {mode!r}")
    if (mode == "release") != (n == 1):
        raise InputError(file, f"{prefix}.ignition_mode", "'release' for stage1 and only for stage1")
    if stage.get("steering_mode", "pitch_program") == "linear_tangent":
        if "steering_aim_mode" not in stage:
            raise InputError(file, f"{prefix}.steering_aim_mode", "required with steering_mode = 'linear_tangent' "
                                                                  "(one of " + " | ".join(GUIDANCE_AIMS) + ")")
        for key in SECTION_OPTIONAL["guidance"]:
            if key not in data["guidance"]:
                raise InputError(file, f"guidance.{key}", f"required once a stage flies closed loop "
                                                          f"({prefix}.steering_mode = 'linear_tangent')")
