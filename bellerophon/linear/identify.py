"""The damping and frequency of a recorded response, and the flight that records one.

:func:`identify_response` reads them three ways: by the overshoot and peak time
(ζ = −ln M_p/√(ln² M_p + π²), ω_d = π/t_p, ω_n = ω_d/√(1 − ζ²); the Beech 99 write-up's eqs. 29-31,
M_p the ratio of successive opposite extrema of a free decay), by the logarithmic decrement between
successive peaks of the same sign (ζ = δ/√(4π² + δ²)), and by a least-squares fit of a damped
sinusoid on a polynomial baseline (scipy.optimize.curve_fit). :func:`identify` flies an aircraft
(after its last pilot input) and compares the identified oscillation with a linear mode.
"""
import math
from dataclasses import dataclass

import numpy as np

from bellerophon.errors import InputError
from bellerophon.flight.simulate import run_flight
from bellerophon.linear.modes import find_mode

IDENTIFY_SETTLE_S = 0.5     # the identification window starts this long after the last pilot input change


@dataclass
class Identified:
    """ζ, ωn, ωd, period of one recorded free response, by three methods (SI; NaN where it fails)."""
    column: str
    t_start: float
    t_end: float
    n_extrema: int
    overshoot: dict          # first two opposite extrema: M_p, t_p -> ζ, ωd, ωn, period
    decrement: dict          # mean log decrement between same-sign peaks -> ζ, ωd, ωn, period
    fit: dict                # damped sinusoid + polynomial baseline: ζ, ωd, ωn, period, rms residual

    def as_dict(self):
        return {"column": self.column, "t_start_s": self.t_start, "t_end_s": self.t_end,
                "extrema_count": self.n_extrema, "overshoot": self.overshoot, "decrement": self.decrement,
                "fit": self.fit}


def _from_zeta_wd(zeta, wd):
    wn = wd / math.sqrt(1.0 - zeta * zeta) if abs(zeta) < 1 else math.nan
    return {"zeta_ratio": zeta, "omega_d_rad_per_s": wd, "omega_n_rad_per_s": wn,
            "period_s": 2 * math.pi / wd if wd > 0 else math.nan}


def _extrema(t, y):
    """Indices of the local extrema of y (sign changes of its slope, interior points)."""
    dy = np.diff(y)
    idx = [k for k in range(1, len(y) - 1) if dy[k - 1] * dy[k] < 0 or (dy[k - 1] != 0 and dy[k] == 0)]
    return [k for k in idx if abs(y[k]) > 0.0]


def _refine(t, y, k):
    """Peak time and value of extremum k by a parabola through its neighbours."""
    y0, y1, y2 = y[k - 1], y[k], y[k + 1]
    den = y0 - 2 * y1 + y2
    if den == 0:
        return t[k], y1
    s = 0.5 * (y0 - y2) / den
    dt = 0.5 * (t[k + 1] - t[k - 1])
    return t[k] + s * dt, y1 - 0.25 * (y0 - y2) * s


def identify_response(t, y, t_start, t_end=None, column="", baseline_degree=1, min_share=0.02):
    """Identify ζ, ωd, ωn and the period of the free oscillation y(t) on [t_start, t_end].

    The baseline c(∞) of the extrema methods is the fitted polynomial baseline (or, if the fit
    fails, the last value). Extrema smaller than ``min_share`` of the first are ignored (the
    decayed tail). Returns an :class:`Identified`.
    """
    from scipy.optimize import curve_fit

    t, y = np.asarray(t, dtype=float), np.asarray(y, dtype=float)
    t_end = t[-1] if t_end is None else t_end
    w = (t >= t_start) & (t <= t_end) & np.isfinite(y)
    tw, yw = t[w] - t_start, y[w]
    if len(tw) < 8:
        raise InputError(None, "--identify-window-s", f"at least 8 samples of {column or 'the column'} in "
                                                      f"[{t_start:g}, {t_end:g}] s, got {len(tw)}")
    nan = {"zeta_ratio": math.nan, "omega_d_rad_per_s": math.nan, "omega_n_rad_per_s": math.nan,
           "period_s": math.nan}

    def peaks(base):
        yd = yw - base
        ks = _extrema(tw, yd)
        pts = [_refine(tw, yd, k) for k in ks]
        if pts:
            first = max(abs(v) for _, v in pts[:2])
            pts = [(tp, v) for tp, v in pts if abs(v) >= min_share * first]
        # keep alternating signs only (merge same-sign neighbours: keep the larger)
        out = []
        for tp, v in pts:
            if out and np.sign(out[-1][1]) == np.sign(v):
                if abs(v) > abs(out[-1][1]):
                    out[-1] = (tp, v)
            else:
                out.append((tp, v))
        return out

    def by_extrema(pts):
        over, dec = dict(nan), dict(nan)
        if len(pts) >= 2:
            (t1, x1), (t2, x2) = pts[0], pts[1]
            mp = abs(x2 / x1)
            lnm = math.log(mp)
            zeta = -lnm / math.sqrt(lnm * lnm + math.pi ** 2)
            over = dict(_from_zeta_wd(zeta, math.pi / (t2 - t1)), overshoot_ratio=mp, peak_time_s=t2 - t1)
        if len(pts) >= 3:
            deltas = [math.log(abs(pts[k][1] / pts[k + 2][1])) for k in range(len(pts) - 2)]
            periods = [pts[k + 2][0] - pts[k][0] for k in range(len(pts) - 2)]
            delta = float(np.mean(deltas))
            zeta = delta / math.sqrt(4 * math.pi ** 2 + delta * delta)
            dec = dict(_from_zeta_wd(zeta, 2 * math.pi / float(np.mean(periods))), log_decrement_ratio=delta,
                       peak_pairs_count=len(deltas))
        return over, dec

    # first pass: extrema about the last value, to start the fit
    pts0 = peaks(yw[-1])
    over0, _ = by_extrema(pts0)
    fit = dict(nan, rms_residual=math.nan, amplitude=math.nan)
    base = np.full_like(yw, yw[-1])
    if len(pts0) >= 2 and math.isfinite(over0["omega_n_rad_per_s"]):
        wd0 = over0["omega_d_rad_per_s"]
        sigma0 = over0["zeta_ratio"] * over0["omega_n_rad_per_s"]
        t1, x1 = pts0[0]
        amp0 = abs(x1) * math.exp(sigma0 * t1)
        ph0 = -wd0 * t1 + (0.0 if x1 > 0 else math.pi)

        def model(tt, amp, sigma, wd, ph, *c):
            return amp * np.exp(-sigma * tt) * np.cos(wd * tt + ph) + np.polyval(c[::-1], tt)

        p0 = [amp0, sigma0, wd0, ph0, yw[-1]] + [0.0] * baseline_degree
        try:
            popt, _ = curve_fit(model, tw, yw, p0=p0, maxfev=20000)
            amp, sigma, wd, ph = popt[:4]
            wd = abs(wd)
            wn = math.hypot(sigma, wd)
            resid = yw - model(tw, *popt)
            fit = {"zeta_ratio": sigma / wn, "omega_d_rad_per_s": wd, "omega_n_rad_per_s": wn,
                   "period_s": 2 * math.pi / wd, "rms_residual": float(np.sqrt(np.mean(resid ** 2))),
                   "amplitude": float(abs(amp))}
            base = np.polyval(popt[4:][::-1], tw)
        except (RuntimeError, ValueError):
            pass
    pts = peaks(base)
    over, dec = by_extrema(pts)
    return Identified(column=column, t_start=float(t_start), t_end=float(t_end), n_extrema=len(pts),
                      overshoot=over, decrement=dec, fit=fit)


def nearest_mode(found, omega_n):
    """The oscillatory mode whose ωn is nearest ``omega_n`` (in ratio), or None."""
    osc = [m for m in found if m.oscillatory and m.axis != "actuator"]
    if not osc or not math.isfinite(omega_n) or omega_n <= 0:
        return None
    return min(osc, key=lambda m: abs(math.log(abs(m.eigenvalue) / omega_n)))


def last_input_change(vehicle):
    """Time [s] of the pilot table's last change (0 if it never changes)."""
    tab = vehicle.table("pilot.input_table")
    t = np.asarray(tab["t_s"], dtype=float)
    cols = [np.asarray(tab[k], dtype=float) for k in ("elevator_deg", "aileron_deg", "rudder_deg",
                                                      "throttle1_ratio", "throttle2_ratio")]
    last = 0.0
    for k in range(1, len(t)):
        if any(c[k] != c[k - 1] for c in cols):
            last = float(t[k])
    return last


def identify(vehicle, found, column, window=None, mode_name=None, baseline_degree=2, history=None):
    """Fly ``vehicle`` (unless ``history`` is given) and identify ``column``'s oscillation; returns
    (Identified, the linear Mode compared with or None)."""
    if history is None:
        rate = float(vehicle.data["simulation"]["gnc_rate_Hz"])
        history = run_flight(vehicle, history_dt=max(1, round(0.02 * rate)) / rate).history   # ~50 Hz
    if column not in history.columns:
        raise InputError(None, "--identify-column", f"a history column ({', '.join(history.columns[1:])}), "
                                                   f"got {column!r}")
    t, y = history["t_s"].to_numpy(), history[column].to_numpy()
    target = None
    if mode_name is not None:
        target = find_mode(found, mode_name)
        if target is None or not target.oscillatory:
            names = ", ".join(m.name for m in found if m.oscillatory)
            raise InputError(None, "--identify-mode", f"an oscillatory mode ({names}), got {mode_name!r}")
    if window is not None:
        t0, t1 = window
    else:
        t0, t1 = last_input_change(vehicle) + IDENTIFY_SETTLE_S, float(t[-1])
        if target is None:
            first = identify_response(t, y, t0, t1, column, baseline_degree)
            target = nearest_mode(found, first.fit["omega_n_rad_per_s"]
                                         if math.isfinite(first.fit["omega_n_rad_per_s"])
                                         else first.overshoot["omega_n_rad_per_s"])
        if target is not None:
            t1 = min(t1, t0 + 4.0 * target.parameters()["period_s"])
    result = identify_response(t, y, t0, t1, column, baseline_degree)
    if target is None:
        target = nearest_mode(found, result.fit["omega_n_rad_per_s"])
    return result, target
