"""A launcher's nominal flight: altitude and speed, pitch tracking, TVC angles, dynamic pressure
and Mach, ground track (the PNGs ``bellerophon nominal`` writes for a launcher), against time
with the staging marked; altitude in km, speed in km/s, dynamic pressure in kPa."""
from pathlib import Path

import numpy as np

from bellerophon.figures.common import new_figure, save


def _title(fig, what, summary):
    """Suptitle: what the figure shows, and the flight's outcome from its summary."""
    summary = summary or {}
    outcome = summary.get("status", "")
    if "periapsis_alt_km" in summary and "apoapsis_alt_km" in summary:
        outcome += (f": {summary['periapsis_alt_km']:.1f} km × "
                    f"{summary['apoapsis_alt_km']:.1f} km")
    fig.suptitle(f"{what}" + (f" ({outcome})" if outcome else ""))


def _mark_stages(ax, history):
    """Dotted vertical lines where the flying configuration changes (staging)."""
    stage = history["stage"].to_numpy()
    t = history["t_s"].to_numpy()
    for i in np.flatnonzero(np.diff(stage) != 0) + 1:
        ax.axvline(t[i], color="0.5", ls=":", lw=1)
        ax.annotate(f"stage {stage[i]:g}", (t[i], 0.0), xycoords=("data", "axes fraction"),
                    xytext=(2, 3), textcoords="offset points", fontsize=7, color="0.4")


def _finish_time_figure(fig, axes, history, what, summary):
    """Common end of the time-history figures: time label, staging marks, title."""
    axes[-1].set_xlabel("time [s]")
    for ax in axes:
        _mark_stages(ax, history)
    _title(fig, what, summary)
    return fig


def altitude_speed_figure(history, summary=None):
    """Geodetic altitude and speed (inertial and Earth-relative) vs time.

    Parameters
    ----------
    history : pandas.DataFrame
        One flight, columns of :data:`bellerophon.flight.output.HISTORY_COLUMNS`.
    summary : dict, optional
        The flight's summary (``status``, ``periapsis_alt_km``, ``apoapsis_alt_km``) for the
        title.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, (ax_h, ax_v) = new_figure(2, 1)
    t = history["t_s"]
    ax_h.plot(t, history["alt_m"] / 1e3, color="C0")
    ax_h.set_ylabel("geodetic altitude [km]")
    ax_v.plot(t, history["speed_eci_m_per_s"] / 1e3, color="C1", label="inertial (ECI)")
    ax_v.plot(t, history["speed_ecef_m_per_s"] / 1e3, color="C2", ls="--",
              label="Earth-relative (ECEF)")
    ax_v.set_ylabel("speed [km/s]")
    ax_v.legend(loc="upper left")
    return _finish_time_figure(fig, (ax_h, ax_v), history, "Altitude and speed", summary)


def pitch_figure(history, summary=None):
    """Commanded and actual pitch above the local horizontal, and the attitude error, vs time.

    Parameters and return value as :func:`altitude_speed_figure`.
    """
    fig, (ax_p, ax_e) = new_figure(2, 1, height_ratios=(2, 1))
    t = history["t_s"]
    ax_p.plot(t, history["pitch_cmd_deg"], color="k", ls="--", label="commanded θ_cmd")
    ax_p.plot(t, history["pitch_deg"], color="C0", label="actual θ")
    ax_p.set_ylabel("pitch above horizontal [deg]")
    ax_p.legend(loc="upper right")
    ax_e.plot(t, history["attitude_error_deg"], color="C3")
    ax_e.set_ylabel("attitude error [deg]")
    return _finish_time_figure(fig, (ax_p, ax_e), history, "Pitch tracking", summary)


def tvc_figure(history, summary=None):
    """TVC nozzle nutation δ (actual and commanded) and precession κ vs time.

    Parameters and return value as :func:`altitude_speed_figure`.
    """
    fig, (ax_d, ax_k) = new_figure(2, 1)
    t = history["t_s"]
    ax_d.plot(t, history["tvc_delta_cmd_deg"], color="k", ls="--", lw=1, label="commanded δ_cmd")
    ax_d.plot(t, history["tvc_delta_deg"], color="C0", label="actual δ")
    ax_d.set_ylabel("nutation δ [deg]")
    ax_d.legend(loc="best")
    ax_k.plot(t, history["tvc_kappa_deg"], color="C1", ls="none", marker=".", ms=2)
    ax_k.set_ylabel("precession κ [deg]")
    ax_k.set_ylim(-185, 185)
    ax_k.set_yticks(range(-180, 181, 90))
    return _finish_time_figure(fig, (ax_d, ax_k), history, "TVC angles", summary)


def qbar_mach_figure(history, summary=None):
    """Dynamic pressure and Mach number vs time, maximum dynamic pressure marked.

    Parameters and return value as :func:`altitude_speed_figure`.
    """
    fig, (ax_q, ax_m) = new_figure(2, 1)
    t = history["t_s"].to_numpy()
    qbar_kPa = history["qbar_Pa"].to_numpy() / 1e3
    i = int(np.nanargmax(qbar_kPa))
    ax_q.plot(t, qbar_kPa, color="C0")
    ax_q.plot(t[i], qbar_kPa[i], "v", color="C3",
              label=f"max q̄ = {qbar_kPa[i]:.3g} kPa at t = {t[i]:.1f} s")
    ax_q.set_ylabel("dynamic pressure q̄ [kPa]")
    ax_q.legend(loc="upper right")
    ax_m.plot(t, history["mach"], color="C1")
    ax_m.set_ylabel("Mach number [-]")
    return _finish_time_figure(fig, (ax_q, ax_m), history, "Dynamic pressure and Mach", summary)


def ground_track_figure(history, summary=None):
    """Ground track: geodetic latitude vs longitude (WGS84), release and end marked.

    The line is broken where it crosses the ±180° meridian. Axes are scaled so that a
    degree of longitude and of latitude have their true relative length at the mean latitude.

    Parameters and return value as :func:`altitude_speed_figure`.
    """
    fig, ax = new_figure(figsize=(8.0, 4.5))
    lon = history["lon_deg"].to_numpy(dtype=float)
    lat = history["lat_deg"].to_numpy(dtype=float)
    breaks = np.flatnonzero(np.abs(np.diff(lon)) > 180.0) + 1
    ax.plot(np.insert(lon, breaks, np.nan), np.insert(lat, breaks, np.nan), color="C0")
    ax.plot(lon[0], lat[0], "o", color="C2", label="release")
    ax.plot(lon[-1], lat[-1], "s", color="C3", label=f"end (t = {history['t_s'].iloc[-1]:.0f} s)")
    ax.set_aspect(1.0 / max(np.cos(np.radians(np.nanmean(lat))), 0.1), adjustable="datalim")
    ax.set_xlabel("longitude [deg]")
    ax.set_ylabel("geodetic latitude [deg]")
    ax.legend(loc="best")
    _title(fig, "Ground track", summary)
    return fig


NOMINAL_FIGURES = {
    "altitude_speed": altitude_speed_figure,
    "pitch": pitch_figure,
    "tvc": tvc_figure,
    "qbar_mach": qbar_mach_figure,
    "ground_track": ground_track_figure,
}
"""File stem -> figure function, for :func:`nominal_figures`."""


def nominal_figures(history, summary, out_dir):
    """Write the nominal flight's PNGs: one per entry of :data:`NOMINAL_FIGURES`.

    Parameters
    ----------
    history : pandas.DataFrame
        The flight's history (:data:`bellerophon.flight.output.HISTORY_COLUMNS`, any sample rate).
    summary : dict
        The flight's summary (``summary.json``), used in the titles.
    out_dir : str or pathlib.Path
        Folder to write ``<stem>.png`` into; created if missing.

    Returns
    -------
    list of pathlib.Path
        The files written, in :data:`NOMINAL_FIGURES` order.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    return [save(make(history, summary), out_dir / f"{stem}.png")
            for stem, make in NOMINAL_FIGURES.items()]
