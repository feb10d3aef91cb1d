"""The schema of an aircraft's ``vehicle.toml`` (``kind = "aircraft"``, docs/model.md §16) and its checks.

Same rules as a launcher's file (:mod:`bellerophon.vehicle.launcher_schema`): every key carries its
unit, every number has a physical range (:class:`~bellerophon.vehicle.schema.Num`), and the same
``--set`` paths and campaign dispersions apply; :func:`validate` checks a whole file. Sections::

    [initial]      where and how the flight starts: trimmed (start_mode = "trim") or as given
    [environment]  round (rotating WGS84) or flat Earth, atmosphere, gravity, wind
    [mass]         constant mass, inertia about the CG with the product Ixz
    [aero]         aero_model = "stability_derivatives" (+ [derivatives]) | "rcam"
    [engine1], [engine2]   thrust through a point; engine2 optional
    [propeller1], [propeller2]   engine_model = "propeller": shaft power and propeller of engine 1, 2
    [controls]     servo lag, position and rate limits
    [pilot]        the input table (held values) and whether it adds to the trim
    [simulation]   tick rate, steps per tick, duration
"""
from bellerophon.core.model_ids import (AERO_DERIVATIVES, AERO_MODELS, ATMOSPHERE_MODELS, ENGINE_MODELS, ENGINE_PROPELLER,
                                        FLAT_EARTH_GRAVITY, GRAVITY_CONSTANT, GRAVITY_MODELS, ROUND_EARTH_GRAVITY)
from bellerophon.errors import InputError

from .schema import ANGLE, BODY_RATE, RATE, SCALE, WIND, Num, check_section, choice

DERIVATIVE = Num(-1e3, 1e3)            # per rad (or per unit of the rate's non-dimensional form)
SURFACE = Num(-90.0, 90.0)             # deg

AIRCRAFT_SECTIONS = {
    "": {"name": "str", "description": "str", "kind": choice("aircraft")},
    "initial": {
        "lat_deg": Num(-90.0, 90.0), "lon_deg": ANGLE, "alt_m": Num(-500.0, 1e5), "heading_deg": ANGLE,
        "airspeed_m_per_s": Num(0.0, 3000.0, lo_open=True), "flight_path_deg": Num(-90.0, 90.0),
        "start_mode": choice("trim", "given"), "alpha_deg": Num(-90.0, 90.0), "beta_deg": Num(-90.0, 90.0),
        "pitch_deg": Num(-90.0, 90.0), "roll_deg": ANGLE,
        "rate_roll_deg_per_s": BODY_RATE, "rate_pitch_deg_per_s": BODY_RATE, "rate_yaw_deg_per_s": BODY_RATE,
        "greenwich_angle_deg": ANGLE,
    },
    "environment": {
        "earth_model": choice("round", "flat"), "atmosphere_model": choice(*ATMOSPHERE_MODELS),
        "density_scale": SCALE, "density_fixed_kg_per_m3": Num(0.0, 100.0),
        "gravity_model": choice(*sorted(GRAVITY_MODELS)),     # cross_checks: the ones of the earth_model
        "gravity_fixed_m_per_s2": Num(0.0, 100.0), "wind_table": "table",
        "wind_north_offset_m_per_s": WIND, "wind_east_offset_m_per_s": WIND,
    },
    "mass": {"mass_kg": Num(0.0, 1e7, lo_open=True), "inertia_kg_m2": Num(0.0, 1e11, lo_open=True, size=3),
             "ixz_kg_m2": Num(-1e11, 1e11), "inertia_scale": Num(0.0, 10.0, lo_open=True)},
    "aero": {"aero_model": choice(*AERO_MODELS), "ref_area_m2": Num(0.0, 1e4, lo_open=True),
             "span_m": Num(0.0, 1e3, lo_open=True), "chord_m": Num(0.0, 1e3, lo_open=True),
             "alpha_ref_deg": Num(-90.0, 90.0)},
    "engine1": {"engine_model": choice(*ENGINE_MODELS), "thrust_max_kN": Num(0.0, 1e4),
                "position_m": Num(-1e3, 1e3, size=3)},
    "controls": {
        "servo_time_constant_s": Num(0.0, 10.0, lo_open=True),
        "elevator_min_deg": SURFACE, "elevator_max_deg": SURFACE, "aileron_limit_deg": Num(0.0, 90.0),
        "rudder_limit_deg": Num(0.0, 90.0), "throttle_min_ratio": Num(0.0, 1.0), "throttle_max_ratio": Num(0.0, 1.0),
        "elevator_rate_deg_per_s": Num(0.0, 1e4, lo_open=True), "aileron_rate_deg_per_s": Num(0.0, 1e4, lo_open=True),
        "rudder_rate_deg_per_s": Num(0.0, 1e4, lo_open=True), "throttle_rate_per_s": Num(0.0, 1e4, lo_open=True),
    },
    "pilot": {"input_table": "table", "inputs_mode": choice("relative_to_trim", "absolute")},
    "altitude_hold": {"alt_m": Num(-500.0, 3e4), "alt_gain_deg_per_m": Num(0.0, 10.0),
                      "climb_gain_deg_per_m_per_s": Num(0.0, 100.0), "integral_gain_deg_per_m_s": Num(0.0, 10.0)},
    "fuel": {"fuel_kg": Num(0.0, 1e7), "tsfc_g_per_kN_s": Num(0.0, 1e3), "psfc_kg_per_kW_h": Num(0.0, 10.0)},
    "simulation": {"gnc_rate_Hz": RATE, "steps_per_tick_count": Num(1, 100, integer=True),
                   "duration_s": Num(0.0, 1e6, lo_open=True)},
}
AIRCRAFT_SECTIONS["engine2"] = AIRCRAFT_SECTIONS["engine1"]
AIRCRAFT_SECTIONS["propeller1"] = {
    "power_max_kW": Num(0.0, 1e5, lo_open=True),            # rated shaft power at throttle 1
    "power_flat_rated_alt_m": Num(0.0, 3e4),                # rated power held up to here (standard day)
    "diameter_m": Num(0.0, 20.0, lo_open=True),
    "efficiency_ratio": Num(0.0, 1.0, lo_open=True),        # share of the shaft power the disk absorbs
    "power_lapse_exponent_coeff": Num(0.0, 3.0),            # n of P = tau P_max min(1, rho/rho_rated)^n; 0: no lapse
}
AIRCRAFT_SECTIONS["propeller2"] = AIRCRAFT_SECTIONS["propeller1"]
AIRCRAFT_OPTIONAL = {"": ("description",), "environment": ("density_fixed_kg_per_m3", "gravity_fixed_m_per_s2"),
                     "fuel": ("tsfc_g_per_kN_s", "psfc_kg_per_kW_h")}
"""Keys a section may leave out. [fuel]: each engine needs the consumption of its kind only."""
AIRCRAFT_OPTIONAL_SECTIONS = ("engine2", "propeller1", "propeller2", "altitude_hold", "fuel")
"""Tables a file may leave out. [propellerN] is a table of its own, not optional keys of [engineN],
so that a propeller's keys are all required together."""

DERIVATIVE_KEYS = (
    "lift_0_coeff", "lift_alpha_per_rad", "lift_alpha_dot_per_rad", "lift_q_per_rad", "lift_elevator_per_rad",
    "drag_0_coeff", "drag_alpha_per_rad", "drag_elevator_per_rad",
    "pitch_0_coeff", "pitch_alpha_per_rad", "pitch_alpha_dot_per_rad", "pitch_q_per_rad", "pitch_elevator_per_rad",
    "side_beta_per_rad", "side_p_per_rad", "side_r_per_rad", "side_aileron_per_rad", "side_rudder_per_rad",
    "roll_beta_per_rad", "roll_p_per_rad", "roll_r_per_rad", "roll_aileron_per_rad", "roll_rudder_per_rad",
    "yaw_beta_per_rad", "yaw_p_per_rad", "yaw_r_per_rad", "yaw_aileron_per_rad", "yaw_rudder_per_rad",
)
"""[derivatives] of aero_model = "stability_derivatives", in core.aircraft_aero.D_* order: stability
axes; rate derivatives on q c̄/2V, α̇ c̄/2V, p b/2V, r b/2V; *_0_coeff at alpha_ref_deg."""
DERIVATIVES_SECTION = {k: DERIVATIVE for k in DERIVATIVE_KEYS}

PILOT_TABLE = ({"t_s": Num(0.0, 1e6), "elevator_deg": SURFACE, "aileron_deg": SURFACE, "rudder_deg": SURFACE,
                "throttle1_ratio": Num(-1.0, 1.0), "throttle2_ratio": Num(-1.0, 1.0)}, "t_s")
"""Pilot input table: held (zero-order hold) values; throttles may be negative only as increments
added to the trim (inputs_mode = "relative_to_trim")."""


def _name(models, model_id):
    """The name of ``model_id`` in ``models`` ({name: id} of core.model_ids)."""
    return next(name for name, i in models.items() if i == model_id)


CONSTANT_GRAVITY = _name(GRAVITY_MODELS, GRAVITY_CONSTANT)
PROPELLER = _name(ENGINE_MODELS, ENGINE_PROPELLER)
DERIVATIVES = _name(AERO_MODELS, AERO_DERIVATIVES)
THRUST_ENGINES = tuple(name for name in ENGINE_MODELS if name != PROPELLER)


def cross_checks(file, data):
    """The checks between keys of an aircraft file (InputError naming ``file`` on the first problem)."""
    def error(key, expected):
        raise InputError(file, key, f"expected {expected}")

    env = data["environment"]
    flat = env["earth_model"] == "flat"
    allowed = FLAT_EARTH_GRAVITY if flat else ROUND_EARTH_GRAVITY
    if env["gravity_model"] not in allowed:
        error("environment.gravity_model", f"one of {' | '.join(allowed)} with earth_model = {env['earth_model']!r}")
    if env["gravity_model"] == CONSTANT_GRAVITY and not env.get("gravity_fixed_m_per_s2", 0.0) > 0.0:
        error("environment.gravity_fixed_m_per_s2", f"a positive number with gravity_model = {CONSTANT_GRAVITY!r}")
    c = data["controls"]
    if not c["elevator_min_deg"] < c["elevator_max_deg"]:
        error("controls.elevator_max_deg", f"more than elevator_min_deg ({c['elevator_min_deg']:g})")
    if not c["throttle_min_ratio"] < c["throttle_max_ratio"]:
        error("controls.throttle_max_ratio", f"more than throttle_min_ratio ({c['throttle_min_ratio']:g})")
    for key in ("aileron_limit_deg", "rudder_limit_deg"):
        if not c[key] > 0.0:
            error(f"controls.{key}", "a positive limit (a surface that cannot move: leave it out of the inputs)")
    for k in (1, 2):
        engine, propeller = data.get(f"engine{k}"), f"propeller{k}"
        is_propeller = engine is not None and engine["engine_model"] == PROPELLER
        if is_propeller and propeller not in data:
            error(propeller, f"a table [{propeller}] (power_max_kW, power_flat_rated_alt_m, diameter_m, "
                             f"efficiency_ratio, power_lapse_exponent_coeff) with engine{k}.engine_model = {PROPELLER!r}")
        if not is_propeller and propeller in data:
            error(propeller, f"no [{propeller}] unless engine{k}.engine_model = {PROPELLER!r}")
    if "fuel" in data:
        models = {data[f"engine{k}"]["engine_model"] for k in (1, 2) if f"engine{k}" in data}
        for key, burns, kind in (("psfc_kg_per_kW_h", PROPELLER in models, "a propeller engine"),
                                 ("tsfc_g_per_kN_s", bool(models - {PROPELLER}),
                                  f"a thrust engine ({', '.join(THRUST_ENGINES)})")):
            if burns and key not in data["fuel"]:
                error(f"fuel.{key}", f"the fuel consumption of {kind}: this aircraft has one")
            if not burns and key in data["fuel"]:
                error(f"fuel.{key}", f"no {key} without {kind}")
        if not data["fuel"]["fuel_kg"] < data["mass"]["mass_kg"]:
            error("fuel.fuel_kg", f"less than mass.mass_kg ({data['mass']['mass_kg']:g}): the usable fuel is part of the mass")
    needs = data["aero"]["aero_model"] == DERIVATIVES
    if needs and "derivatives" not in data:
        error("derivatives", f"a table [derivatives] with aero_model = {DERIVATIVES!r}")
    if not needs and "derivatives" in data:
        error("derivatives", f"no [derivatives] with aero_model = {data['aero']['aero_model']!r}")


def optional_paths(data):
    """The dotted paths of the optional keys an override may add to the tables of ``data``."""
    for name, keys in AIRCRAFT_OPTIONAL.items():
        if name and isinstance(data.get(name), dict):
            yield from (f"{name}.{key}" for key in keys)


def validate(file, data):
    """Check every section and key of an aircraft's vehicle dictionary and the checks between
    keys (:func:`cross_checks`); InputError naming ``file`` on the first problem; returns 0 (stages)."""
    sections = dict(AIRCRAFT_SECTIONS, derivatives=DERIVATIVES_SECTION)
    for name, spec in sections.items():
        optional = AIRCRAFT_OPTIONAL.get(name, ())
        if name == "":
            check_section(file, "", data, spec, optional=optional)
        elif name not in data:
            if name in AIRCRAFT_OPTIONAL_SECTIONS or name == "derivatives":
                continue
            raise InputError(file, name, f"a required table [{name}] that is missing")
        else:
            check_section(file, name, data[name], spec, optional)
    extra = set(data) - set(sections) - {"name", "description", "kind"}
    if extra:
        raise InputError(file, sorted(extra)[0], "an unknown table or key of an aircraft (allowed: "
                                                 + ", ".join(s for s in sections if s) + ")")
    cross_checks(file, data)
    return 0
