"""Impact footprints: where one spent body lands over a campaign, with its CEP circles and
covariance ellipses."""
from matplotlib.patches import Ellipse as EllipsePatch

from bellerophon.analysis.dispersion import sigma_probability
from bellerophon.figures.common import new_figure


def body_label(body):
    """'spent stage 1' for ``stage1``, 'fairing' for ``fairing`` (the summary's impact labels)."""
    return "fairing" if body == "fairing" else f"spent stage {body[5:]}"


def _lat_lon_text(lat_deg, lon_deg):
    return f"{abs(lat_deg):.3f}° {'N' if lat_deg >= 0 else 'S'}, {abs(lon_deg):.3f}° {'E' if lon_deg >= 0 else 'W'}"


def footprint_figure(fp):
    """Impact footprint of one spent body: the impact points in local east/north km about the
    nominal impact, the 50 % CEP circles about the mean impact (from the sample and from the
    fitted bivariate normal) and the 1σ/2σ/3σ covariance ellipses (chi-square 2-dof convention,
    :func:`bellerophon.analysis.dispersion.ellipse_scale`) with their semi-axes.

    Parameters
    ----------
    fp : bellerophon.analysis.footprints.Footprint
        From :func:`bellerophon.analysis.footprints.impact_footprint`.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.patches import Circle

    fig, ax = new_figure(figsize=(7.5, 6.5))
    ax.scatter(fp.east_km, fp.north_km, s=8, color="C0", alpha=0.5, label=f"impacts ({fp.n} dispersed runs)")
    cx, cy = fp.mean_km
    for e, color in zip(fp.ellipses, ("C2", "C1", "C4")):
        p = 100 * sigma_probability(e.n_sigma)
        ax.add_patch(EllipsePatch(e.center, 2 * e.semi_axes[0], 2 * e.semi_axes[1], angle=e.angle_deg,
                                  fill=False, color=color, lw=1.5,
                                  label=f"{e.n_sigma:g}σ ellipse ({p:.2f} %): semi-axes {e.semi_axes[0]:.3g} × "
                                        f"{e.semi_axes[1]:.3g} km"))
    ax.add_patch(Circle((cx, cy), fp.cep_sample_km, fill=False, color="C3", lw=2.0,
                        label=f"CEP 50 %, sample (median miss from the mean): {fp.cep_sample_km:.3g} km"))
    ax.add_patch(Circle((cx, cy), fp.cep_gaussian_km, fill=False, color="C3", lw=1.5, ls="--",
                        label=f"CEP 50 %, fitted normal: {fp.cep_gaussian_km:.3g} km"))
    ax.plot(cx, cy, "+", ms=12, mew=2, color="k", ls="none", label="mean impact")
    if fp.reference == "nominal":
        ax.plot(0.0, 0.0, "*", ms=14, color="k", ls="none", label="run 0 (nominal) impact")
    ax.set_aspect("equal", adjustable="datalim")
    where = "the nominal impact" if fp.reference == "nominal" else "the mean impact"
    ax.set_xlabel(f"east of {where} [km]")
    ax.set_ylabel(f"north of {where} [km]")
    missing = f", {fp.missing} without an impact" if fp.missing else ""
    ax.set_title(f"Impact footprint, {body_label(fp.body)}: {fp.n} dispersed runs{missing}\n"
                 f"origin {_lat_lon_text(fp.lat0_deg, fp.lon0_deg)} ({where})", fontsize=10)
    ax.legend(loc="best", fontsize=7)
    return fig
