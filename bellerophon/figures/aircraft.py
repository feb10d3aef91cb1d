"""An aircraft's flight: time histories of its velocity, rates, attitude, altitude and controls
(the PNGs ``bellerophon nominal`` writes for an aircraft)."""
from pathlib import Path

import numpy as np

from bellerophon.figures.common import label, new_figure, save


AIRCRAFT_PANELS = {
    "aircraft_velocity": ("Air-relative velocity, body axes", [("u_b_m_per_s", "v_b_m_per_s", "w_b_m_per_s"),
                                                              ("airspeed_m_per_s",), ("alpha_deg", "beta_deg")]),
    "aircraft_rates": ("Body rates", [("p_deg_per_s",), ("q_deg_per_s",), ("r_deg_per_s",)]),
    "aircraft_attitude": ("Euler angles wrt local NED", [("roll_deg",), ("pitch_deg",), ("yaw_deg",)]),
    "aircraft_altitude": ("Altitude, load factor and thrust", [("alt_m",), ("load_factor_ratio",), ("thrust_N",)]),
    "aircraft_controls": ("Controls: servo positions (solid) and commands (dashed)",
                          [("elevator_deg", "elevator_cmd_deg"), ("aileron_deg", "aileron_cmd_deg"),
                           ("rudder_deg", "rudder_cmd_deg"), ("throttle1_ratio", "throttle2_ratio")]),
}
"""Aircraft time-history figures: file stem -> (title, panels of history columns)."""


def aircraft_figures(history, summary, out_dir):
    """Write an aircraft flight's time histories (:data:`AIRCRAFT_PANELS`) as PNGs; returns the paths."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    t = history["t_s"].to_numpy()
    written = []
    for stem, (what, panels) in AIRCRAFT_PANELS.items():
        fig, axes = new_figure(len(panels), 1, figsize=(8.0, 2.0 + 1.8 * len(panels)))
        for ax, columns in zip(np.atleast_1d(axes), panels):
            for k, col in enumerate(columns):
                ax.plot(t, history[col].to_numpy(), lw=1.2, ls="--" if col.endswith("_cmd_deg") else "-",
                        label=label(col))
            ax.set_ylabel(label(columns[0]))
            if len(columns) > 1:
                ax.legend(loc="best", fontsize=7)
        np.atleast_1d(axes)[-1].set_xlabel("time [s]")
        fig.suptitle(f"{what} ({(summary or {}).get('status', '')})")
        written.append(save(fig, out_dir / f"{stem}.png"))
    return written
