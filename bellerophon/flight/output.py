"""Every output column, once: name (with its unit suffix), unit and description, and the one
function that converts SI values into them.

A column's SI source is its name without the unit suffix (:func:`bellerophon.units.si_name`):
``alt_m`` comes from the logged ``alt`` [m], ``inclination_deg`` from the summary's
``inclination`` [rad]. The history columns are the fields of
:class:`bellerophon.core.log.LogRow` in that order; a summary is a dict of SI values keyed
by source name. :func:`to_output` is the only place where values leave SI. Adding a summary
column is one declaration here plus the line in ``flight/simulate.py`` that computes it.

The README's output tables are generated from this module (:func:`readme_tables`; a test keeps
them equal), so the documentation cannot drift from what the code writes.
"""
import functools
from dataclasses import dataclass

from bellerophon.units import from_si, si_name


@dataclass(frozen=True)
class Column:
    name: str
    unit: str
    description: str

    @functools.cached_property
    def source(self):
        """The SI quantity this column is converted from."""
        return si_name(self.name)


def to_output(columns, si):
    """{column name: value in the column's unit} from ``si`` ({source name: SI value}; text
    values such as ``status`` pass through). Works on scalars and on arrays."""
    return {c.name: (si[c.source] if isinstance(si[c.source], str) else from_si(c.name, si[c.source]))
            for c in columns}


def _c(name, unit, description):
    return Column(name, unit, description)


HISTORY_COLUMNS = (
    _c("t_s", "s", "time since stage-1 ignition (balloon release)"),
    _c("stage", "-", "configuration flying: k while stage k burns or coasts attached"),
    _c("r_eci_x_m", "m", "position of the CG, ECI x"),
    _c("r_eci_y_m", "m", "position of the CG, ECI y"),
    _c("r_eci_z_m", "m", "position of the CG, ECI z"),
    _c("v_eci_x_m_per_s", "m/s", "inertial velocity, ECI x"),
    _c("v_eci_y_m_per_s", "m/s", "inertial velocity, ECI y"),
    _c("v_eci_z_m_per_s", "m/s", "inertial velocity, ECI z"),
    _c("r_ecef_x_m", "m", "position, ECEF x"),
    _c("r_ecef_y_m", "m", "position, ECEF y"),
    _c("r_ecef_z_m", "m", "position, ECEF z"),
    _c("lat_deg", "deg", "geodetic latitude (WGS84)"),
    _c("lon_deg", "deg", "longitude (WGS84), -180..180"),
    _c("alt_m", "m", "geodetic height above the WGS84 ellipsoid"),
    _c("speed_eci_m_per_s", "m/s", "inertial speed |v_eci|"),
    _c("speed_ecef_m_per_s", "m/s", "Earth-relative speed |v_ecef|"),
    _c("q0", "-", "attitude quaternion body->ECI, scalar part (Hamilton, scalar first)"),
    _c("q1", "-", "attitude quaternion body->ECI, x"),
    _c("q2", "-", "attitude quaternion body->ECI, y"),
    _c("q3", "-", "attitude quaternion body->ECI, z"),
    _c("roll_deg", "deg", "3-2-1 Euler roll of the body wrt local NED"),
    _c("pitch_deg", "deg", "3-2-1 Euler pitch of the body wrt local NED (above the local horizontal)"),
    _c("yaw_deg", "deg", "3-2-1 Euler yaw (heading) of the body wrt local NED"),
    _c("pitch_cmd_deg", "deg", "commanded pitch above the local horizontal (steering law)"),
    _c("yaw_cmd_deg", "deg", "commanded heading in local NED"),
    _c("attitude_error_deg", "deg", "angle between the body x axis and the commanded x axis"),
    _c("w_bi_b_x_deg_per_s", "deg/s", "body rate wrt ECI, body x (roll rate)"),
    _c("w_bi_b_y_deg_per_s", "deg/s", "body rate wrt ECI, body y (pitch rate)"),
    _c("w_bi_b_z_deg_per_s", "deg/s", "body rate wrt ECI, body z (yaw rate)"),
    _c("mass_kg", "kg", "vehicle mass"),
    _c("thrust_N", "N", "thrust after the ambient-pressure loss"),
    _c("isp_s", "s", "effective specific impulse at the current ambient pressure"),
    _c("mach", "-", "Mach number of the air-relative velocity"),
    _c("qbar_Pa", "Pa", "dynamic pressure"),
    _c("alpha_deg", "deg", "total angle of attack"),
    _c("temperature_K", "K", "air temperature (molecular-scale below 86 km)"),
    _c("pressure_Pa", "Pa", "ambient pressure"),
    _c("density_kg_per_m3", "kg/m^3", "air density (after the run's density scale)"),
    _c("tvc_delta_deg", "deg", "nozzle nutation: angle of the thrust line from body +x"),
    _c("tvc_kappa_deg", "deg", "nozzle precession: azimuth of the deflection from +y toward +z"),
    _c("tvc_delta_cmd_deg", "deg", "commanded nutation after saturation"),
    _c("moment_cmd_y_N_m", "N m", "autopilot commanded pitch moment, body y"),
    _c("moment_cmd_z_N_m", "N m", "autopilot commanded yaw moment, body z"),
)


AIRCRAFT_HISTORY_COLUMNS = (
    _c("t_s", "s", "time since the start of the flight"),
    _c("lat_deg", "deg", "geodetic latitude (WGS84)"),
    _c("lon_deg", "deg", "longitude (WGS84), -180..180"),
    _c("alt_m", "m", "geodetic height above the WGS84 ellipsoid"),
    _c("r_ecef_x_m", "m", "position, ECEF x"),
    _c("r_ecef_y_m", "m", "position, ECEF y"),
    _c("r_ecef_z_m", "m", "position, ECEF z"),
    _c("north_m", "m", "flat Earth: north of the origin (NaN on the round Earth)"),
    _c("east_m", "m", "flat Earth: east of the origin (NaN on the round Earth)"),
    _c("v_north_m_per_s", "m/s", "Earth-relative velocity, local north"),
    _c("v_east_m_per_s", "m/s", "Earth-relative velocity, local east"),
    _c("v_down_m_per_s", "m/s", "Earth-relative velocity, local down"),
    _c("airspeed_m_per_s", "m/s", "true airspeed |v_air|"),
    _c("u_b_m_per_s", "m/s", "air-relative velocity, body x"),
    _c("v_b_m_per_s", "m/s", "air-relative velocity, body y"),
    _c("w_b_m_per_s", "m/s", "air-relative velocity, body z"),
    _c("alpha_deg", "deg", "angle of attack atan2(w, u)"),
    _c("beta_deg", "deg", "sideslip asin(v / V)"),
    _c("roll_deg", "deg", "3-2-1 Euler roll of the body wrt local NED"),
    _c("pitch_deg", "deg", "3-2-1 Euler pitch of the body wrt local NED"),
    _c("yaw_deg", "deg", "3-2-1 Euler yaw (heading) of the body wrt local NED"),
    _c("p_deg_per_s", "deg/s", "roll rate, body x"),
    _c("q_deg_per_s", "deg/s", "pitch rate, body y"),
    _c("r_deg_per_s", "deg/s", "yaw rate, body z"),
    _c("elevator_deg", "deg", "elevator (RCAM: stabiliser) servo position, trailing edge down positive"),
    _c("aileron_deg", "deg", "aileron servo position"),
    _c("rudder_deg", "deg", "rudder servo position"),
    _c("throttle1_ratio", "-", "engine 1 throttle position"),
    _c("throttle2_ratio", "-", "engine 2 throttle position"),
    _c("elevator_cmd_deg", "deg", "elevator command (pilot table + trim, within the limits)"),
    _c("aileron_cmd_deg", "deg", "aileron command"),
    _c("rudder_cmd_deg", "deg", "rudder command"),
    _c("thrust_N", "N", "total thrust"),
    _c("fuel_flow_kg_per_s", "kg/s", "total fuel flow (0 without a [fuel] table)"),
    _c("mass_kg", "kg", "mass (falls as fuel burns)"),
    _c("mach", "-", "Mach number"),
    _c("qbar_Pa", "Pa", "dynamic pressure"),
    _c("load_factor_ratio", "-", "normal load factor n_z = -Z_b / (m g0), +1 in level flight"),
    _c("density_kg_per_m3", "kg/m^3", "air density"),
)


def aircraft_summary_columns():
    """Columns of one aircraft flight's summary."""
    return (
        _c("status", "-", "completed | impact | non_finite | error | timeout"),
        _c("reason", "-", "why the flight ended that way, in words"),
        _c("flight_time_s", "s", "time flown"),
        _c("alt_change_m", "m", "final minus initial geodetic height"),
        _c("final_alt_m", "m", "geodetic height at the end"),
        _c("min_alt_m", "m", "lowest geodetic height"),
        _c("max_alt_m", "m", "highest geodetic height"),
        _c("min_airspeed_m_per_s", "m/s", "lowest true airspeed"),
        _c("max_airspeed_m_per_s", "m/s", "highest true airspeed"),
        _c("final_airspeed_m_per_s", "m/s", "true airspeed at the end"),
        _c("max_load_factor_ratio", "-", "largest normal load factor n_z"),
        _c("min_load_factor_ratio", "-", "smallest normal load factor n_z"),
        _c("max_alpha_deg", "deg", "largest |angle of attack|"),
        _c("max_beta_deg", "deg", "largest |sideslip|"),
        _c("final_pitch_deg", "deg", "pitch at the end"),
        _c("final_roll_deg", "deg", "roll at the end"),
        _c("final_yaw_deg", "deg", "heading at the end"),
        _c("final_lat_deg", "deg", "geodetic latitude at the end"),
        _c("final_lon_deg", "deg", "longitude at the end"),
        _c("fuel_used_kg", "kg", "fuel burned (0 without a [fuel] table)"),
        _c("final_mass_kg", "kg", "mass at the end"),
    )


MARGIN_COLUMNS = (
    _c("min_phase_margin_deg", "deg", "smallest TVC-loop phase margin along the ascent"),
    _c("min_gain_margin_dB", "dB", "smallest upper TVC-loop gain margin along the ascent"),
    _c("max_gain_margin_low_dB", "dB", "lower gain margin closest to 0 dB (an aerodynamically unstable airframe's)"),
    _c("min_delay_margin_s", "s", "smallest TVC-loop delay margin along the ascent"),
)
"""Summary columns that ``bellerophon montecarlo --margins`` adds to a launcher's runs
(:func:`bellerophon.linear.slices.flight_with_margins`; a flight function lists the columns
it adds in its ``extra_columns`` attribute)."""


def normal_end_status(n_stages):
    """The status of a flight that ended as planned: ``orbit`` for a launcher, ``completed`` for
    an aircraft (n_stages = 0); statistics of a campaign are over the runs with this status."""
    return "completed" if n_stages == 0 else "orbit"


@functools.lru_cache(maxsize=None)
def summary_columns(n_stages):
    """Columns of one flight's summary (``summary.json`` and one row of ``runs.parquet``) for a
    launcher of ``n_stages`` stages; ``n_stages = 0`` is an aircraft (its ``Vehicle.n_stages``),
    :func:`aircraft_summary_columns`."""
    if n_stages == 0:
        return aircraft_summary_columns()
    cols = [
        _c("status", "-", "orbit | suborbital | escape | impact | loss_of_control | non_finite | error | timeout"),
        _c("reason", "-", "why the flight ended that way, in words"),
        _c("periapsis_alt_km", "km", "Keplerian periapsis radius minus the WGS84 equatorial radius 6378.137 km"),
        _c("apoapsis_alt_km", "km", "Keplerian apoapsis radius minus 6378.137 km (inf for escape)"),
        _c("periapsis_alt_seed_km", "km", "periapsis radius minus 6356.75 km (the Purdue simulator's radius)"),
        _c("eccentricity", "-", "Keplerian eccentricity at final burnout"),
        _c("inclination_deg", "deg", "orbit inclination to the equator"),
        _c("sma_km", "km", "semi-major axis (negative for a hyperbola)"),
        _c("period_s", "s", "Keplerian period (NaN unless elliptic)"),
        _c("final_mass_kg", "kg", "mass at the end of the flight"),
        _c("flight_time_s", "s", "time from stage-1 ignition to the end of the flight"),
        _c("insertion_alt_km", "km", "geodetic altitude at final burnout"),
        _c("insertion_speed_m_per_s", "m/s", "inertial speed at final burnout"),
        _c("max_qbar_Pa", "Pa", "maximum dynamic pressure"),
        _c("max_alpha_deg", "deg", "maximum total angle of attack while qbar > 50 Pa"),
        _c("max_alpha_air_deg", "deg", "maximum total angle of attack wherever the air acts (qbar > 0), separation coasts included"),
        _c("max_qbar_alpha_Pa_deg", "Pa deg", "maximum of qbar x total angle of attack"),
        _c("max_tvc_delta_deg", "deg", "maximum nozzle nutation"),
        _c("tvc_saturated_time_s", "s", "time with the commanded nutation at its limit"),
        _c("max_attitude_error_deg", "deg", "maximum angle between body x and commanded x during powered flight"),
    ]
    for k in range(1, n_stages + 1):
        cols.append(_c(f"isp_stage{k}_s", "s", f"delivered average Isp of stage {k}: total impulse / (g0 x propellant burned)"))
        cols.append(_c(f"burnout_mass_stage{k}_kg", "kg", f"vehicle mass at stage-{k} burnout"))
        cols.append(_c(f"burnout_time_stage{k}_s", "s", f"time of stage-{k} burnout"))
    for body in spent_bodies(n_stages):
        what = "the fairing" if body == "fairing" else f"spent stage {body[5:]}"
        cols.append(_c(f"impact_lat_{body}_deg", "deg", f"geodetic latitude where {what} lands (NaN: it does not)"))
        cols.append(_c(f"impact_lon_{body}_deg", "deg", f"longitude where {what} lands, -180..180"))
        cols.append(_c(f"impact_time_{body}_s", "s", f"time when {what} lands, since stage-1 ignition"))
        cols.append(_c(f"impact_speed_{body}_m_per_s", "m/s", f"Earth-relative speed of {what} at impact"))
    return tuple(cols)


def spent_bodies(n_stages):
    """Labels of the bodies that separate and fall (docs/model.md §6.3): ``stage1`` … ``stage{n-1}``
    and ``fairing``; the summary has ``impact_{lat,lon,time,speed}_<label>_<unit>`` for each."""
    return tuple(f"stage{k}" for k in range(1, n_stages)) + ("fairing",)


def markdown_table(columns):
    lines = ["| column | unit | description |", "|---|---|---|"]
    lines += [f"| `{c.name}` | {c.unit} | {c.description} |" for c in columns]
    return "\n".join(lines)


def readme_tables(n_stages=3):
    """The output-column tables of README.md (tests/test_readme.py keeps the README equal to this)."""
    return ("#### history (`history.parquet`, `history.csv`)\n\n" + markdown_table(HISTORY_COLUMNS)
            + f"\n\n#### summary (`summary.json`; one row of `runs.parquet`), {n_stages} stages\n\n"
            + markdown_table(summary_columns(n_stages)) + "\n")
