"""The gallery's plots (matplotlib, an optional dependency): figure 6's cosine law
measured on the renders, figure 8's lobes cos^n, figure 12's measured and perceived
Mach-band profiles, figure 15's basis functions.

Each plot function takes the gallery's renders (scene name -> render, on demand) and a
matplotlib Figure to draw on; ``draw`` sizes the figure in pixels and returns the image.
"""

from __future__ import annotations

import numpy as np

__all__ = ["available", "draw", "PLOTS", "perceived_profile"]

BASE_HEIGHT = 240          # pixels at which the fonts below are meant


def available() -> bool:
    """Whether matplotlib can be imported."""
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        return False
    return True


def draw(name: str, renders, width: int, height: int) -> np.ndarray:
    """(height, width, 3) uint8: plot ``name`` drawn at that size (ImportError without matplotlib)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    dpi = 100.0 * height / BASE_HEIGHT
    fig = Figure(figsize=(width / dpi, height / dpi), dpi=dpi, facecolor="white")
    FigureCanvasAgg(fig)
    PLOTS[name](renders, fig)
    fig.canvas.draw()
    rgba = np.asarray(fig.canvas.buffer_rgba())
    out = np.full((height, width, 3), 255, np.uint8)
    h, w = min(height, rgba.shape[0]), min(width, rgba.shape[1])
    out[:h, :w] = rgba[:h, :w, :3]
    return out


def _style(ax) -> None:
    ax.tick_params(labelsize=7)
    for side in ("top", "right"):
        if side in ax.spines:
            ax.spines[side].set_visible(False)


def phong_lobes(renders, fig) -> None:
    """cos(theta')^n around the mirror direction R, for the shininess of figure 8's panels."""
    ns = [renders.scene(s).objects[0].material.shininess for s in renders.figure_scenes("fig08")]
    # a polar axes with a half range draws a half-disc of radius min(box) / 2 centred in its
    # box: a square box of side 1.1 h gives radius 0.55 h, its base 0.1 h above the bottom
    aspect = fig.get_figheight() / fig.get_figwidth()
    ax = fig.add_axes((0.05, 0.1 - 0.275, 1.1 * aspect, 1.1), projection="polar")
    ax.set_theta_zero_location("N")
    ax.set_theta_direction(-1)
    ax.set_thetamin(-90)
    ax.set_thetamax(90)
    theta = np.linspace(-np.pi / 2, np.pi / 2, 1441)
    for n in ns:
        ax.plot(theta, np.cos(theta) ** n, lw=1.2, label=f"$n = {n:g}$")
    ax.set_rlim(0, 1.0)
    ax.set_rticks([0.5, 1.0])
    ax.set_thetagrids([-90, -60, -30, 0, 30, 60, 90])
    ax.tick_params(labelsize=6, pad=1)
    fig.text(0.05 + 0.55 * aspect, 0.9, r"$\cos(\theta')^n$ autour de / around $R$", fontsize=8, ha="center")
    fig.legend(*ax.get_legend_handles_labels(), fontsize=7, loc="center left",
               bbox_to_anchor=(0.08 + 1.1 * aspect, 0.45), frameon=False)


def perceived_profile(profile: np.ndarray, surround: float, gain: float = 0.8) -> np.ndarray:
    """A model of lateral inhibition: the profile plus ``gain`` times itself minus its
    Gaussian blur of std ``surround`` samples (a difference-of-Gaussians filter). Flat
    regions are unchanged; each step gets an overshoot on both sides: Mach bands."""
    profile = np.asarray(profile, np.float64)
    radius = int(np.ceil(4 * surround))
    k = np.exp(-0.5 * (np.arange(-radius, radius + 1) / surround) ** 2)
    k /= k.sum()
    padded = np.pad(profile, radius, mode="edge")
    blurred = np.convolve(padded, k, mode="valid")
    return profile + gain * (profile - blurred)


def mach_profile(renders, fig) -> None:
    """One row of figure 12's staircase render, and the profile a model of the eye perceives."""
    color = renders["fig12_mach_steps"].frame.color
    row = color[color.shape[0] // 2, :, :3].mean(axis=1).astype(np.float64)
    x = (np.arange(len(row)) + 0.5) / len(row)
    seen = perceived_profile(row, surround=len(row) / 60)
    ax = fig.add_subplot()
    ax.plot(x, row, color="0.15", lw=1.4, label="mesuré (rendu) / measured (render)")
    ax.plot(x, seen, color="tab:red", lw=1.0, label="perçu (modèle DoG) / perceived (DoG model)")
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1.1)
    ax.set_xlabel("x (largeur de l'image / image width)", fontsize=7)
    ax.set_ylabel("intensité / intensity", fontsize=7)
    ax.legend(fontsize=6, loc="upper left", frameon=False)
    _style(ax)
    fig.subplots_adjust(left=0.13, right=0.98, top=0.96, bottom=0.17)


def lerp_basis(renders, fig) -> None:
    """Figure 15: f(t) = (1 - t) f_i + t f_j between two samples, and the basis 1 - t, t."""
    xi, xj, fi, fj = 1.0, 3.0, 2.0, 5.0
    t = np.linspace(0.0, 1.0, 101)
    left = fig.add_subplot(1, 2, 1)
    x = xi + t * (xj - xi)
    left.plot(x, (1 - t) * fi + t * fj, color="tab:blue", lw=1.4, label=r"$f(t) = (1 - t)\,f_i + t\,f_j$")
    left.plot([xi, xj], [fi, fj], "o", color="black", ms=4)
    ts = 0.3
    xs, fs = xi + ts * (xj - xi), (1 - ts) * fi + ts * fj
    left.plot([xs, xs], [0, fs], ":", color="0.4", lw=1)
    left.plot([xs], [fs], "s", color="tab:orange", ms=4, label=f"$t = {ts}$")
    for xx, ff, name in ((xi, fi, r"$(x_i, f_i)$"), (xj, fj, r"$(x_j, f_j)$")):
        left.annotate(name, (xx, ff), textcoords="offset points", xytext=(-12, 7), fontsize=8)
    left.set_xlim(0.5, 3.5)
    left.set_ylim(0, 6.2)
    left.set_xticks([xi, xs, xj], [r"$x_i$", r"$x$", r"$x_j$"], fontsize=8)
    left.set_yticks([fi, fs, fj], [r"$f_i$", r"$f(t)$", r"$f_j$"], fontsize=8)
    left.legend(fontsize=6, loc="lower right", frameon=False)
    _style(left)
    right = fig.add_subplot(1, 2, 2)
    right.plot(t, 1 - t, color="tab:green", lw=1.4, label=r"$1 - t$ (poids de / weight of $f_i$)")
    right.plot(t, t, color="tab:purple", lw=1.4, label=r"$t$ (poids de / weight of $f_j$)")
    right.set_xlim(0, 1)
    right.set_ylim(0, 1.25)
    right.set_xlabel(r"$t = (x - x_i) / (x_j - x_i)$", fontsize=8)
    right.legend(fontsize=6, loc="upper center", frameon=False, ncol=1)
    _style(right)
    fig.subplots_adjust(left=0.06, right=0.98, top=0.95, bottom=0.18, wspace=0.25)


def cosine_law(renders, fig) -> None:
    """Figure 6: measured on each render, the brightness at the patch's centre and the patch's
    area, both relative to normal incidence, against cos(theta) and 1 / cos(theta)."""
    names = renders.figure_scenes("fig06")
    thetas, centre, area = [], [], []
    for name in names:
        diffuse = renders[name].frame.aovs["diffuse"][..., 0].astype(np.float64)
        h, w = diffuse.shape
        thetas.append(float(name.rsplit("_", 1)[-1]))
        centre.append(diffuse[h // 2 - 1:h // 2 + 1, w // 2 - 1:w // 2 + 1].mean())   # the pixels round the centre
        area.append(np.count_nonzero(diffuse > 0))
    centre, area = np.array(centre) / centre[0], np.array(area) / area[0]
    t = np.linspace(0.0, 72.0, 200)
    ax = fig.add_subplot()
    ax.plot(t, np.cos(np.radians(t)), color="tab:blue", lw=1.4, label=r"$\cos\theta$")
    ax.plot(t, 1 / np.cos(np.radians(t)), color="tab:orange", lw=1.4, label=r"$1 / \cos\theta$")
    ax.plot(thetas, centre, "o", color="tab:blue", ms=4, label="luminosité au centre / centre brightness")
    ax.plot(thetas, area, "s", color="tab:orange", ms=4, label="surface de la tache / patch area")
    ax.set_xlim(0, 72)
    ax.set_ylim(0, 3.2)
    ax.set_xticks([0, 30, 45, 60])
    ax.set_xlabel(r"incidence $\theta$ (degrés / degrees)", fontsize=7)
    ax.set_ylabel("rapport à / ratio to " + r"$\theta = 0$", fontsize=7)
    ax.legend(fontsize=6, loc="upper left", frameon=False)
    _style(ax)
    fig.subplots_adjust(left=0.13, right=0.98, top=0.96, bottom=0.17)


PLOTS = {"cosine_law": cosine_law, "phong_lobes": phong_lobes, "mach_profile": mach_profile, "lerp_basis": lerp_basis}
