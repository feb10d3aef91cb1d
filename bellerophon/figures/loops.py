"""Linear loops and modes: the TVC-loop margins along the ascent, Bode and Nichols charts of a
discrete loop transfer, the pole maps of an aircraft's modes and of a launcher's closed TVC loop."""
import math

import numpy as np

from bellerophon.figures.common import new_figure


def margins_figure(table, requirement=None):
    """Gain margins (upper and lower) and phase margin against time, per axis, with the
    requirement lines; ``table`` from :func:`bellerophon.linear.slices.margin_table`."""
    requirement = requirement or {}
    fig, (ax_g, ax_p) = new_figure(2, 1, figsize=(8.0, 6.0))
    for k, (axis, g) in enumerate(table.groupby("axis")):
        for n, (_, burn) in enumerate(g.groupby("stage")):        # one line per burn: no line across a coast
            first = n == 0
            ax_g.plot(burn["t_s"], burn["gain_margin_dB"], "o-", ms=3, color=f"C{k}",
                      label=f"{axis}: upper" if first else None)
            ax_g.plot(burn["t_s"], -burn["gain_margin_low_dB"], "s--", ms=3, color=f"C{k}",
                      label=f"{axis}: lower (sign flipped)" if first else None)
            ax_p.plot(burn["t_s"], burn["phase_margin_deg"], "o-", ms=3, color=f"C{k}", label=axis if first else None)
    if "gain_margin_min_dB" in requirement:
        ax_g.axhline(requirement["gain_margin_min_dB"], color="C3", ls=":", label="requirement")
    if "phase_margin_min_deg" in requirement:
        ax_p.axhline(requirement["phase_margin_min_deg"], color="C3", ls=":", label="requirement")
    ax_g.set_ylabel("gain margin [dB]")
    ax_p.set_ylabel("phase margin [deg]")
    ax_p.set_xlabel("time [s]")
    ax_g.legend(loc="best", fontsize=7)
    ax_p.legend(loc="best", fontsize=7)
    fig.suptitle("TVC-loop stability margins along the ascent (loop broken at the nozzle command)")
    return fig


def _loop_response(sys, points=1500):
    import control

    w = np.logspace(-2.0, math.log10(math.pi / sys.dt) - 1e-9, points)
    resp = control.frequency_response(sys, w)
    mag = np.abs(np.asarray(resp.complex).ravel())
    phase = np.degrees(np.unwrap(np.angle(np.asarray(resp.complex).ravel())))
    return w, 20.0 * np.log10(mag), phase


def bode_figure(sys, what):
    """Bode plot of a discrete loop transfer (up to the Nyquist frequency)."""
    w, mag_db, phase = _loop_response(sys)
    fig, (ax_m, ax_p) = new_figure(2, 1, figsize=(8.0, 6.0))
    ax_m.semilogx(w, mag_db, color="C0")
    ax_m.axhline(0.0, color="0.4", lw=1)
    ax_p.semilogx(w, phase, color="C1")
    for k in range(-3, 2):
        ax_p.axhline(-180.0 + 360.0 * k, color="0.4", lw=1, ls=":")
    ax_m.set_ylabel("|L| [dB]")
    ax_p.set_ylabel("phase of L [deg]")
    ax_p.set_xlabel("frequency [rad/s]")
    fig.suptitle(f"Loop transfer at the nozzle command: {what}")
    return fig


def nichols_figure(sys, what):
    """Nichols chart of a discrete loop transfer with the critical point (−180°, 0 dB)."""
    _, mag_db, phase = _loop_response(sys)
    fig, ax = new_figure(figsize=(7.0, 5.5))
    ax.plot(phase, mag_db, color="C0")
    for k in range(-2, 2):
        ax.plot(-180.0 + 360.0 * k, 0.0, "x", color="C3", ms=10, mew=2)
    ax.set_xlabel("phase of L [deg]")
    ax.set_ylabel("|L| [dB]")
    fig.suptitle(f"Nichols chart: {what} (x: critical points)")
    return fig


def pole_map_figure(found, title=""):
    """The eigenvalues in the complex plane: every pole; the rigid-body poles; the slow poles."""
    fig, axes = new_figure(1, 3, figsize=(15.0, 5.0), sharex=False)
    colors = {"longitudinal": "tab:blue", "lateral": "tab:red", "actuator": "tab:gray"}
    rigid = [m for m in found if m.axis != "actuator"]
    slow = [m for m in rigid if abs(m.eigenvalue) < 0.3]
    servos = [m for m in found if m.axis == "actuator"]
    for ax, group in zip(axes, (found, rigid, slow)):
        placed = []
        for m in group:
            lam = m.eigenvalue
            pts = [lam, lam.conjugate()] if m.oscillatory else [lam]
            ax.plot([p.real for p in pts], [p.imag for p in pts], "x", ms=9, mew=2, color=colors[m.axis])
            if m.axis == "actuator" and m is not servos[0]:
                continue
            label = f"servos ({len(servos)})" if m.axis == "actuator" else m.name
            near = sum(1 for q in placed if abs(q - lam) < 0.04 * max(1e-9, max(abs(x.eigenvalue) for x in group)))
            placed.append(lam)
            ax.annotate(label, (lam.real, lam.imag), textcoords="offset points", xytext=(5, 5 + 10 * near),
                        fontsize=7)
        ax.axvline(0.0, color="k", lw=0.8)
        ax.axhline(0.0, color="k", lw=0.8)
        ax.set_xlabel("real part [1/s]")
        ax.set_ylabel("imaginary part [rad/s]")
    for ax, group in ((axes[1], rigid), (axes[2], slow)):
        if not group:
            continue
        r = max(max(abs(m.eigenvalue) for m in group) * 1.25, 1e-3)
        ax.set_xlim(-r, 0.4 * r)
        ax.set_ylim(-r, r)
        for zeta in (0.1, 0.3, 0.5, 0.7):              # lines of constant damping
            s = math.sqrt(1 - zeta * zeta)
            ax.plot([0, -zeta * r], [0, s * r], ":", color="0.6", lw=0.8)
            ax.plot([0, -zeta * r], [0, -s * r], ":", color="0.6", lw=0.8)
            ax.annotate(f"ζ {zeta:g}", (-zeta * r * 0.9, -s * r * 0.9), fontsize=6, color="0.4")
    axes[0].set_title("all poles (blue longitudinal, red lateral, grey servos)", fontsize=9)
    axes[1].set_title("rigid-body poles", fontsize=9)
    axes[2].set_title("slow poles (|λ| < 0.3 1/s)", fontsize=9)
    fig.suptitle(title)
    return fig


def launcher_pole_map_figure(table):
    """The closed-loop poles of the sampled TVC loop (λ = ln z / T), one colour per time."""
    fig, ax = new_figure(figsize=(8.0, 6.0))
    for k, (t, g) in enumerate(table.groupby("t_s")):
        re, im = g["eigenvalue_real_per_s"].to_numpy(), g["eigenvalue_imag_rad_per_s"].to_numpy()
        ax.plot(np.r_[re, re], np.r_[im, -im], "x", ms=8, mew=2, color=f"C{k}", label=f"t = {t:.2f} s")
        for _, r in g[g["eigenvalue_imag_rad_per_s"] > 0].iterrows():
            ax.annotate(r["name"], (r["eigenvalue_real_per_s"], r["eigenvalue_imag_rad_per_s"]),
                        textcoords="offset points", xytext=(4, 4), fontsize=7)
    ax.axvline(0.0, color="k", lw=0.8)
    ax.axhline(0.0, color="k", lw=0.8)
    ax.set_xlabel("real part [1/s]")
    ax.set_ylabel("imaginary part [rad/s]")
    ax.legend(loc="best", fontsize=8)
    fig.suptitle("Closed-loop poles of the sampled TVC loop (λ = ln z / T)")
    return fig
