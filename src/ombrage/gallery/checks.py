"""The numbers the course gives, checked on the rendered arrays.

Each ``check_*`` function takes arrays (a frame's linear ``color`` (H, W, 4), its AOVs
(H, W, 3), expected values) and returns a ``CheckResult``; it knows nothing of files.
The ``FIGURE_CHECKS`` functions read the expected values from the figures' scenes (so a
scene edited to p_a = 0.3 is checked against 0.3) and call them. ``build_gallery``
writes the results into index.html; tests/test_gallery.py runs them too.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import transforms

__all__ = ["CheckResult", "check_uniform_disc", "check_peak", "check_components_sum", "check_staircase",
           "check_highlight_area", "check_highlight_kept", "check_barycentric", "check_scaled",
           "check_blend", "check_checker_lookup", "check_identical", "check_between_planes",
           "check_ratio_in_set", "check_matches", "check_same_energy", "check_decreasing", "check_unlit_shadow",
           "check_cast_shadow", "check_penumbra",
           "FIGURE_CHECKS", "run_checks"]


@dataclass(frozen=True)
class CheckResult:
    """status: "pass" or "fail"; message: what was measured against what was expected."""

    figure: str
    name: str
    status: str
    message: str

    @property
    def passed(self) -> bool:
        return self.status == "pass"


def _result(name: str, ok: bool, message: str, figure: str = "") -> CheckResult:
    return CheckResult(figure, name, "pass" if ok else "fail", message)


def _v(x) -> str:
    x = np.atleast_1d(np.asarray(x, dtype=np.float64))
    if np.allclose(x, x[0]):
        return f"{x[0]:.4f}"
    return "(" + ", ".join(f"{v:.4f}" for v in x) + ")"


def _covered(color: np.ndarray) -> np.ndarray:
    return color[..., 3] > 0


# ----------------------------------------------------------------------------- array checks

def check_uniform_disc(color, expected, name="uniform disc", tol=1e-6) -> CheckResult:
    """Every covered pixel equals ``expected`` (figure 5: I_p = p_a I_a, the same everywhere)."""
    covered = _covered(color)
    if not covered.any():
        return _result(name, False, "no pixel is covered by the object")
    values = color[covered][:, :3].astype(np.float64)
    expected = np.broadcast_to(np.asarray(expected, np.float64), (3,))
    dev = float(np.abs(values - expected).max())
    return _result(name, dev <= tol, f"{covered.sum()} pixels, all {_v(values.mean(axis=0))} "
                   f"(max deviation {dev:.1e}); p_a I_a = {_v(expected)}")


def check_peak(color, expected, name="brightest pixel", tol=None) -> CheckResult:
    """The brightest covered pixel equals ``expected`` (figure 7: p_d I_l, where N faces L).
    The default tolerance allows for the pixel grid missing the exact point: 0.3 / side."""
    covered = _covered(color)
    if not covered.any():
        return _result(name, False, "no pixel is covered by the object")
    tol = max(2e-3, 0.3 / min(color.shape[:2])) if tol is None else tol
    peak = color[covered][:, :3].astype(np.float64).max(axis=0)
    expected = np.broadcast_to(np.asarray(expected, np.float64), (3,))
    dev = float(np.abs(peak - expected).max())
    return _result(name, dev <= tol, f"brightest pixel {_v(peak)}, p_d I_l = {_v(expected)} "
                   f"(difference {dev:.1e}, tolerance {tol:.0e})")


def check_components_sum(color, emission, ambient, diffuse, specular, name="sum of the components",
                         tol=1e-5) -> CheckResult:
    """emission + ambient + diffuse + specular, clamped to [0, 1], equals the colour
    (figure 10: the total image is the sum of the terms, before clamping)."""
    covered = _covered(color)
    if not covered.any():
        return _result(name, False, "no pixel is covered by the object")
    total = (np.asarray(emission, np.float64) + ambient + diffuse + specular)[covered]
    dev = float(np.abs(np.clip(total, 0.0, 1.0) - color[covered][:, :3]).max())
    clamped = float(np.mean(np.any(total > 1.0, axis=1)))
    return _result(name, dev <= tol, f"max |clamp(a + d + s) - total| = {dev:.1e} on {covered.sum()} pixels; "
                   f"unclamped sum up to {total.max():.3f}, {100 * clamped:.1f}% of pixels clamped")


def check_staircase(color, levels, name="flat steps", tol=1e-6) -> CheckResult:
    """Figure 12's staircase is flat: every column is one value, and the values met from
    left to right are the strips' emissions, increasing, each strip perfectly uniform."""
    rgb = color[..., :3].astype(np.float64)
    column_spread = float((rgb.max(axis=0) - rgb.min(axis=0)).max())
    row = rgb[rgb.shape[0] // 2, :, 0]
    plateaus = [row[0]]
    for v in row[1:]:
        if abs(v - plateaus[-1]) > tol:
            plateaus.append(v)
    levels = sorted(float(x) for x in levels)
    ok = (column_spread <= tol and len(plateaus) == len(levels)
          and all(abs(p - q) <= tol for p, q in zip(plateaus, levels)))
    return _result(name, ok, f"{len(plateaus)} flat steps {', '.join(f'{p:.2f}' for p in plateaus)} "
                   f"(expected {', '.join(f'{q:.2f}' for q in levels)}); within a column values vary by "
                   f"{column_spread:.1e}: any band the eye sees is not in the image")


def _area(spec, threshold) -> int:
    return int(np.count_nonzero(np.asarray(spec).max(axis=2) > threshold))


def check_highlight_area(spec_phong, spec_blinn_same, spec_blinn_4n, threshold,
                         name="Blinn-Phong n' = 4n matches Phong n") -> CheckResult:
    """Figure 9: the highlight (specular > threshold) of Blinn-Phong with the same n is
    much wider than Phong's (> 2x the area); with 4n it is the same size (within 40%)."""
    a_p, a_b, a_b4 = _area(spec_phong, threshold), _area(spec_blinn_same, threshold), _area(spec_blinn_4n, threshold)
    if a_p == 0:
        return _result(name, False, "the Phong highlight is empty")
    ok = a_b >= 2 * a_p and 0.6 <= a_b4 / a_p <= 1.4
    return _result(name, ok, f"highlight areas (specular > {threshold:.2f}): Phong n {a_p} px, Blinn-Phong n "
                   f"{a_b} px ({a_b / a_p:.2f}x), Blinn-Phong 4n {a_b4} px ({a_b4 / a_p:.2f}x)")


def check_highlight_kept(spec_gouraud, spec_phong, spec_fine, expected_peak,
                         name="Phong shading keeps the highlight") -> CheckResult:
    """Figures 13-14: on the coarse sphere, with the highlight's centre inside a facet,
    Phong shading reaches the full p_s I_l (>= 90%) where Gouraud stays below half of it,
    and the Phong highlight is where the fine sphere's is (within 3% of the width)."""
    g, p = np.asarray(spec_gouraud).max(axis=2), np.asarray(spec_phong).max(axis=2)
    f = np.asarray(spec_fine).max(axis=2)
    peak = float(np.max(expected_peak))
    at_p = np.array(np.unravel_index(np.argmax(p), p.shape))
    at_f = np.array(np.unravel_index(np.argmax(f), f.shape))
    distance = float(np.linalg.norm(at_p - at_f))
    allowed = max(2.0, 0.03 * p.shape[1])
    ok = p.max() >= 0.9 * peak and g.max() <= 0.5 * p.max() and distance <= allowed
    return _result(name, ok, f"peak specular: Gouraud {g.max():.3f}, Phong {p.max():.3f} (p_s I_l = {peak:.3f}); "
                   f"Phong's highlight {distance:.1f} px from the fine sphere's (allowed {allowed:.1f})")


def check_barycentric(color, corners_px, corner_colors, scale=1.0, name="barycentric interpolation",
                      tol=2e-3) -> CheckResult:
    """Figure 16: each pixel inside the triangle equals sum w_k f_k, the w_k being ratios of
    areas computed here from the corners' pixel positions (x right, y down)."""
    h, w = color.shape[:2]
    y, x = np.mgrid[0:h, 0:w] + 0.5
    (x0, y0), (x1, y1), (x2, y2) = np.asarray(corners_px, np.float64)

    def area(ax, ay, bx, by, cx, cy):
        return (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)

    whole = area(x0, y0, x1, y1, x2, y2)
    w0 = area(x, y, x1, y1, x2, y2) / whole
    w1 = area(x0, y0, x, y, x2, y2) / whole
    w2 = 1.0 - w0 - w1
    inside = (np.minimum(np.minimum(w0, w1), w2) > 0.01) & _covered(color)
    if not inside.any():
        return _result(name, False, "no pixel inside the triangle")
    f = np.asarray(corner_colors, np.float64)
    expected = (w0[..., None] * f[0] + w1[..., None] * f[1] + w2[..., None] * f[2]) * scale
    dev = float(np.abs(expected[inside] - color[inside][:, :3]).max())
    return _result(name, dev <= tol, f"{inside.sum()} pixels inside the triangle: max |w_i f_i + w_j f_j + "
                   f"w_k f_k - pixel| = {dev:.1e}")


def check_scaled(reference, image, factor, name="scaled", tol=1e-5) -> CheckResult:
    """image == factor * reference (attenuation: a constant c divides by c)."""
    reference, image = np.asarray(reference, np.float64), np.asarray(image, np.float64)
    dev = float(np.abs(image - factor * reference).max())
    return _result(name, dev <= tol * max(1.0, float(reference.max())),
                   f"max |image - {factor:g} x reference| = {dev:.1e} (reference up to {reference.max():.3f})")


def check_blend(color_t, color_0, color_1, t, name="blend", tol=2e-3) -> CheckResult:
    """Transparency (4.6): where the object is (the t = 0 and t = 1 images differ) and not
    clamped, I = t I(P) + (1 - t) I(behind P), I(P) from t = 1, I(behind) from t = 0."""
    c_t, c_0, c_1 = (np.asarray(c, np.float64)[..., :3] for c in (color_t, color_0, color_1))
    where = np.any(np.abs(c_1 - c_0) > 1e-3, axis=2) & np.all(c_1 < 0.999, axis=2)
    if not where.any():
        return _result(name, False, "the object is not visible: the t = 0 and t = 1 images are the same")
    dev = float(np.abs(c_t - (t * c_1 + (1 - t) * c_0))[where].max())
    return _result(name, dev <= tol, f"{where.sum()} pixels: max |I - (t I(P) + (1 - t) I(behind))| = {dev:.1e}")


def check_checker_lookup(color, parity, valid, colors, name="texture lookup", min_match=0.99,
                         expect_match=True) -> CheckResult:
    """Section 6.3: ``parity`` (H, W) is the checker square each pixel should show (from
    the exact ray-floor intersection), ``valid`` where that is unambiguous. With
    ``expect_match``, at least ``min_match`` of those pixels show it; without, fewer do
    (the screen-space image is visibly wrong)."""
    rgb = np.asarray(color, np.float64)[..., :3].mean(axis=2)
    light, dark = float(np.mean(colors[0])), float(np.mean(colors[1]))
    shows0 = np.abs(rgb - light) < np.abs(rgb - dark)
    n = int(valid.sum())
    if n == 0:
        return _result(name, False, "no pixel of the floor to check")
    match = float(np.mean(shows0[valid] == (parity[valid] == 0)))
    ok = match >= min_match if expect_match else match < min_match
    want = f">= {min_match:.0%}" if expect_match else f"< {min_match:.0%}: the error is visible"
    return _result(name, ok, f"{100 * match:.1f}% of {n} pixels show the square the exact ray-floor "
                   f"intersection gives (expected {want})")


def check_identical(a, b, name="identical") -> CheckResult:
    """a and b are the same array, bit for bit (figure 1: a stage's output against the frame)."""
    a, b = np.asarray(a), np.asarray(b)
    if a.shape != b.shape:
        return _result(name, False, f"shapes differ: {a.shape} against {b.shape}")
    same = (a == b) | (np.isnan(a) & np.isnan(b)) if a.dtype.kind == "f" else a == b
    return _result(name, bool(np.all(same)), f"{int(np.count_nonzero(~same))} of {a.size} values differ")


def check_between_planes(depths, near, far, name="clipped between the planes", rel=1e-9) -> CheckResult:
    """Figure 1: every corner of the pieces clipping made lies between the near and far
    planes (view-space depth in [near, far], to a rounding); and there are pieces."""
    d = np.asarray(depths, np.float64).ravel()
    if d.size == 0:
        return _result(name, False, "clipping made no piece: nothing crosses a plane")
    ok = d.min() >= near * (1 - rel) and d.max() <= far * (1 + rel)
    return _result(name, ok, f"{d.size // 3} pieces, corners' depth {d.min():.4f} to {d.max():.4f} "
                   f"(near {near:g}, far {far:g})")


def check_ratio_in_set(leaving, arriving, factors, where, name="leaving = p_d x arriving", tol=1e-4) -> CheckResult:
    """Figure 3: at every pixel of ``where``, leaving / arriving (per channel) is one of the
    ``factors`` (RGB rows: the materials' p_d), within ``tol``."""
    where = np.asarray(where, bool)
    if not where.any():
        return _result(name, False, "no lit pixel to compare")
    ratio = np.asarray(leaving, np.float64)[where] / np.asarray(arriving, np.float64)[where]
    f = np.asarray(factors, np.float64).reshape(-1, 3)
    dev = np.abs(ratio[:, None, :] - f[None, :, :]).max(axis=2)          # (P, materials)
    best = dev.argmin(axis=1)
    worst = float(dev.min(axis=1).max())
    counts = ", ".join(f"{_v(f[k])}: {int(np.count_nonzero(best == k))} px" for k in range(len(f)))
    return _result(name, worst <= tol, f"{where.sum()} lit pixels, each a material's p_d times E (largest "
                   f"deviation {worst:.1e}): {counts}")


def check_matches(image, expected, where, name="matches", tol=1e-5) -> CheckResult:
    """image == expected on the pixels of ``where`` (figure 6: the cosine law, pixel by pixel)."""
    where = np.asarray(where, bool)
    if not where.any():
        return _result(name, False, "no pixel to compare")
    dev = float(np.abs(np.asarray(image, np.float64) - np.asarray(expected, np.float64))[where].max())
    return _result(name, dev <= tol, f"{where.sum()} pixels: max |pixel - p_d F_a S I_l cos(theta)| = {dev:.1e}")


def check_same_energy(totals, expected, tol, labels, name="the same energy at every angle") -> CheckResult:
    """Figure 6: each sum over the lit patch (``totals``) equals ``expected`` within the
    relative ``tol``."""
    totals = np.asarray(totals, np.float64)
    dev = np.abs(totals / expected - 1.0)
    shown = ", ".join(f"{lab}: {t / expected:.4f}" for lab, t in zip(labels, totals))
    return _result(name, bool(np.all(dev <= tol)), f"sum over the patch / (p_d I Omega) = {shown} "
                   f"(tolerance {tol:.1%}: the patch's edge pixels)")


def check_decreasing(values, labels, name="decreasing") -> CheckResult:
    """Figure 11: ``values`` (one per label) decrease strictly, in order."""
    values = [float(v) for v in values]
    ok = all(a > b for a, b in zip(values, values[1:]))
    return _result(name, ok, " > ".join(f"{lab} {v:.4f}" for lab, v in zip(labels, values))
                   + ("" if ok else " (not decreasing)"))


def check_unlit_shadow(without, with_, same_surface, shadow, name="no shadow") -> CheckResult:
    """Figure 11: where the floor shows in both renders (``same_surface``), the colour is the
    same bit for bit, the pixels of ``shadow`` (where a shadow would fall) among them."""
    same_surface, shadow = np.asarray(same_surface, bool), np.asarray(shadow, bool) & same_surface
    if not shadow.any():
        return _result(name, False, "no visible floor pixel lies where the shadow would be")
    differ = np.any(np.asarray(without)[..., :3] != np.asarray(with_)[..., :3], axis=-1) & same_surface
    return _result(name, not differ.any(), f"{same_surface.sum()} floor pixels in both, {shadow.sum()} of them "
                   f"in the sphere's shadow: {differ.sum()} differ")


def check_cast_shadow(diffuse, specular, shadow, name="cast shadow") -> CheckResult:
    """Cast shadows: on the pixels of ``shadow`` (where the segment to the point light meets
    the caster), the light's diffuse and specular terms are exactly 0."""
    shadow = np.asarray(shadow, bool)
    if not shadow.any():
        return _result(name, False, "no visible floor pixel lies in the shadow")
    lit = np.any((np.asarray(diffuse)[shadow] != 0) | (np.asarray(specular)[shadow] != 0), axis=-1)
    return _result(name, not lit.any(), f"{shadow.sum()} floor pixels in the sphere's exact shadow: "
                   f"{lit.sum()} get some of the light")


def check_penumbra(soft, hard, soft_local, hard_local, floor, name="penumbra", least=500) -> CheckResult:
    """Cast shadows: an extended source's diffuse light on the floor (``soft``) lies between
    none and the local model's under the same source (``soft_local``), strictly at ``least``
    pixels (a penumbra) and at four times as many as the point light's (``hard`` against
    ``hard_local``: all or nothing, but for the texel or two of its filtered edge)."""
    floor = np.asarray(floor, bool)
    s, h, lo, hl = (np.asarray(a, np.float64)[floor][:, 1] for a in (soft, hard, soft_local, hard_local))
    tol = 1e-6 * max(lo.max(initial=0.0), 1e-30)
    between = (s > tol) & (s < lo - tol)
    hard_between = (h > tol) & (h < hl - tol)
    ok = bool(np.all((s >= -tol) & (s <= lo + tol)) and between.sum() >= max(least, 4 * hard_between.sum()))
    return _result(name, ok, f"{floor.sum()} floor pixels: {between.sum()} partly lit by the extended source "
                   f"(at least {least} and 4 x the point light's expected), {hard_between.sum()} by the point "
                   "light (its filtered edge)")


# ----------------------------------------------------------------------------- scene helpers

def _ambient_sum(scene) -> np.ndarray:
    from ..lights import AmbientLight

    return sum((l.radiance() for l in scene.lights if isinstance(l, AmbientLight)), np.zeros(3))


def _the(scene, kind):
    lights = [l for l in scene.lights if isinstance(l, kind)]
    if len(lights) != 1:
        raise ValueError(f"{scene.source}: expected one {kind.__name__}, found {len(lights)}")
    return lights[0]


def _pixels(scene, points, width, height) -> np.ndarray:
    """(N, 2) pixel coordinates (x right, y down) of world points."""
    cam = scene.camera
    m = cam.clip_from_view(width / height) @ cam.view_from_world()
    p = np.concatenate([np.asarray(points, np.float64), np.ones((len(points), 1))], axis=1) @ m.T
    ndc = p[:, :2] / p[:, 3:4]
    return np.stack([(ndc[:, 0] + 1) / 2 * width, (1 - ndc[:, 1]) / 2 * height], axis=1)


def _named(scene, name):
    return next(o for o in scene.objects if o.name == name)


def _view_rays(scene, width, height):
    """(origins, directions) (H, W, 3) world-space rays through the pixel centres."""
    cam = scene.camera
    world_from_view = np.linalg.inv(cam.view_from_world())
    j, i = np.meshgrid(np.arange(width) + 0.5, np.arange(height) + 0.5)
    x_ndc, y_ndc = j / width * 2 - 1, 1 - i / height * 2
    aspect = width / height
    if cam.is_orthographic:
        half = cam.height / 2
        o_view = np.stack([x_ndc * half * aspect, y_ndc * half, np.zeros_like(x_ndc)], axis=-1)
        d_view = np.broadcast_to(np.array([0.0, 0.0, -1.0]), o_view.shape)
    else:
        tan_y = np.tan(np.radians(cam.fov_y) / 2)
        o_view = np.zeros(x_ndc.shape + (3,))
        d_view = np.stack([x_ndc * tan_y * aspect, y_ndc * tan_y, -np.ones_like(x_ndc)], axis=-1)
    origins = o_view @ world_from_view[:3, :3].T + world_from_view[:3, 3]
    return origins, d_view @ world_from_view[:3, :3].T


def _plane_points(scene, plane, width, height):
    """(points (H, W, 3), unit normal (3,)) world: where each pixel's ray meets the plane of a
    ``plane`` primitive (z = 0 in its object space, facing +Z); NaN where it does not."""
    m = plane.world_from_object()
    normal = np.linalg.inv(m[:3, :3]).T @ np.array([0.0, 0.0, 1.0])
    normal /= np.linalg.norm(normal)
    origins, dirs = _view_rays(scene, width, height)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = ((m[:3, 3] - origins) @ normal) / (dirs @ normal)
    points = origins + t[..., None] * dirs
    points[~(t > 0)] = np.nan
    return points, normal


def _spot_diffuse(spot, material, points, normal):
    """(diffuse (H, W, 3), angle to the axis (H, W) degrees): p_d F_a S I_l max(0, N.L) of a
    spot light at ``points`` of a surface with that normal, written out from the course."""
    to_light = np.asarray(spot.position, np.float64) - points
    d = np.linalg.norm(to_light, axis=-1)
    L = to_light / d[..., None]
    axis = np.asarray(spot.direction, np.float64) / np.linalg.norm(spot.direction)
    cos_axis = -(L @ axis)
    S = np.where(cos_axis >= np.cos(np.radians(spot.cutoff)), np.maximum(cos_axis, 0.0) ** spot.exponent, 0.0)
    c, lin, q = spot.attenuation
    energy = S / (c + lin * d + q * d * d) * np.maximum(L @ normal, 0.0)
    diffuse = np.asarray(material.diffuse, np.float64) * spot.radiance() * energy[..., None]
    return diffuse, np.degrees(np.arccos(np.clip(cos_axis, -1.0, 1.0)))


def _in_shadow(points, light_position, centre, radius):
    """(H, W) bool: the segment from each point to the light passes through the sphere."""
    d = np.asarray(light_position, np.float64) - points
    f = points - np.asarray(centre, np.float64)
    a, b, c = (d * d).sum(-1), 2 * (f * d).sum(-1), (f * f).sum(-1) - radius * radius
    disc = b * b - 4 * a * c
    with np.errstate(invalid="ignore"):
        root = np.sqrt(disc)
        t0, t1 = (-b - root) / (2 * a), (-b + root) / (2 * a)
    return (disc >= 0) & (t1 > 0) & (t0 < 1)


def _floor_parity(scene, width, height, n_squares):
    """Per pixel, which checker square the exact ray-floor intersection lands on (0 or 1),
    and where that is unambiguous (on the floor, near, away from the squares' edges)."""
    cam = scene.camera
    floor = next(o for o in scene.objects if o.name == "floor")
    view_from_world = cam.view_from_world()
    world_from_view = np.linalg.inv(view_from_world)
    j, i = np.meshgrid(np.arange(width) + 0.5, np.arange(height) + 0.5)
    x_ndc, y_ndc = j / width * 2 - 1, 1 - i / height * 2
    tan_y = np.tan(np.radians(cam.fov_y) / 2)
    d_view = np.stack([x_ndc * tan_y * width / height, y_ndc * tan_y, -np.ones_like(x_ndc)], axis=-1)
    d_world = d_view @ world_from_view[:3, :3].T
    object_from_world = np.linalg.inv(floor.world_from_object())
    o = object_from_world[:3, :3] @ np.asarray(cam.position, np.float64) + object_from_world[:3, 3]
    d = d_world @ object_from_world[:3, :3].T
    with np.errstate(divide="ignore", invalid="ignore"):
        s = -o[2] / d[..., 2]
    p = o + s[..., None] * d
    lo, hi = floor.mesh.positions.min(axis=0), floor.mesh.positions.max(axis=0)
    size = float(hi[0] - lo[0])
    u, v = p[..., 0] / size + 0.5, p[..., 1] / size + 0.5
    su, sv = u * n_squares, v * n_squares
    parity = (np.floor(su) + np.floor(sv)).astype(np.int64) % 2
    edge = np.minimum(np.abs(su - np.round(su)), np.abs(sv - np.round(sv)))
    valid = (s > 0) & (u > 0) & (u < 1) & (v > 0) & (v < 1) & (edge > 0.2) & (i > height * 0.55)
    return parity, valid


# ----------------------------------------------------------------------------- per figure

def _fig05(r):
    out = []
    for name in r.figure_scenes("fig05"):
        scene, frame = r[name].scene, r[name].frame
        expected = np.asarray(scene.objects[0].material.ambient) * _ambient_sum(scene)
        out.append(check_uniform_disc(frame.color, expected, name=f"{name}: disc = p_a I_a"))
    return out


def _fig07(r):
    from ..lights import DirectionalLight

    out = []
    for name in r.figure_scenes("fig07"):
        scene, frame = r[name].scene, r[name].frame
        m = scene.objects[0].material
        expected = (np.asarray(m.diffuse) * _the(scene, DirectionalLight).radiance()
                    + np.asarray(m.ambient) * _ambient_sum(scene))
        out.append(check_peak(frame.color, expected, name=f"{name}: brightest = p_d I_l"))
    return out


def _fig09(r):
    from ..lights import PointLight

    out = []
    for row in ("sphere", "floor"):
        p, b, b4 = (r[f"fig09_{row}_{t}"] for t in ("phong", "blinn", "blinn_4n"))
        if row == "floor":
            continue                       # grazing view: the shapes differ by design, shown, not measured
        obj = next(o for o in p.scene.objects)
        threshold = 0.5 * float(np.max(np.asarray(obj.material.specular) * _the(p.scene, PointLight).radiance()))
        out.append(check_highlight_area(p.frame.aovs["specular"], b.frame.aovs["specular"], b4.frame.aovs["specular"],
                                        threshold, name=f"fig09_{row}: Blinn-Phong 4n matches Phong n"))
    return out


def _fig10(r):
    f = r["fig10_components"].frame
    return [check_components_sum(f.color, f.aovs["emission"], f.aovs["ambient"], f.aovs["diffuse"],
                                 f.aovs["specular"], name="fig10_components: ambient + diffuse + specular = total")]


def _fig12(r):
    x = r["fig12_mach_steps"]
    levels = [float(np.mean(o.material.emission)) for o in x.scene.objects]
    return [check_staircase(x.frame.color, levels, name="fig12_mach_steps: the measured steps are flat")]


def _fig14(r):
    from ..lights import DirectionalLight

    g, p, f = r["fig13_coarse_facet"], r["fig14_coarse_facet"], r["fig14_fine"]
    peak = np.asarray(p.scene.objects[0].material.specular) * _the(p.scene, DirectionalLight).radiance()
    return [check_highlight_kept(g.frame.aovs["specular"], p.frame.aovs["specular"], f.frame.aovs["specular"], peak,
                                 name="fig14_coarse_facet: the highlight Gouraud loses is where it belongs")]


def _fig16(r):
    x = r["fig16_barycentric"]
    obj = x.scene.objects[0]
    h, w = x.frame.color.shape[:2]
    world = transforms.transform_points(obj.world_from_object(), obj.mesh.positions)
    corners = _pixels(x.scene, world[obj.mesh.faces[0]], w, h)
    scale = np.asarray(obj.material.ambient) * _ambient_sum(x.scene)
    return [check_barycentric(x.frame.color, corners, obj.mesh.colors[obj.mesh.faces[0]], scale,
                              name="fig16_barycentric: pixel = w_i f_i + w_j f_j + w_k f_k")]


def _attenuation(r):
    base = r["attenuation_constant_1"]
    c1 = float(_point(base.scene).attenuation[0])
    out = []
    for name in ("attenuation_constant_2", "attenuation_constant_4"):
        x = r[name]
        factor = c1 / float(_point(x.scene).attenuation[0])
        for aov in ("diffuse", "specular"):
            out.append(check_scaled(base.frame.aovs[aov], x.frame.aovs[aov], factor,
                                    name=f"{name}: {aov} = {factor:g} x that of c = {c1:g}"))
    return out


def _point(scene):
    from ..lights import PointLight

    return _the(scene, PointLight)


def _transparency(r):
    names = r.figure_scenes("transparency")
    c0, c1 = r[names[0]].frame.color, r[names[-1]].frame.color
    out = []
    for name in names[1:-1]:
        x = r[name]
        t = float(next(o for o in x.scene.objects if o.name == "pane").material.opacity)
        out.append(check_blend(x.frame.color, c0, c1, t, name=f"{name}: I = t I(P) + (1 - t) I(behind)"))
    return out


def _perspective(r):
    out = []
    for name, expect in (("perspective_correct", True), ("perspective_affine", False)):
        x = r[name]
        h, w = x.frame.color.shape[:2]
        floor = next(o for o in x.scene.objects if o.name == "floor")
        bottom = floor.material.texture.rgba[-1, :, :3]                # the texture's bottom row (v = 0)
        changes = np.flatnonzero(np.any(bottom[1:] != bottom[:-1], axis=1))
        n = len(changes) + 1                                            # squares per side
        colors = (bottom[0], bottom[changes[0] + 1])                    # the square at u = v = 0, its neighbour
        parity, valid = _floor_parity(x.scene, w, h, n)
        out.append(check_checker_lookup(x.frame.color, parity, valid, colors, expect_match=expect,
                                        name=f"{name}: " + ("texels where the exact intersection says" if expect
                                                            else "screen-space interpolation is visibly wrong")))
    return out


def _fig01(r):
    st = r.stages("fig01_pipeline")
    return [check_identical(st.depth, st.frame_depth, name="fig01_pipeline: the fragments' depth is the frame's"),
            check_identical(st.face >= 0, st.color[..., 3] > 0,
                            name="fig01_pipeline: the fragments cover the pixels the frame covers"),
            check_between_planes(st.triangle_depth[st.is_piece], st.near, st.far,
                                 name="fig01_pipeline: the clipped pieces lie between near and far")]


def _fig03(r):
    a, s = r["fig03_arriving"], r["fig03_shaded"]
    arriving = a.frame.aovs["ambient"] + a.frame.aovs["diffuse"]                 # E (p_a = p_d = 1)
    leaving = s.frame.aovs["ambient"] + s.frame.aovs["diffuse"]                  # p_a I_a + p_d sum(...)
    lit = (arriving.min(axis=2) > 0.02) & (a.frame.aovs["emission"].max(axis=2) == 0) & _covered(a.frame.color)
    factors = [o.material.diffuse for o in s.scene.objects if not np.any(o.material.emission)]
    return [check_ratio_in_set(leaving, arriving, factors, lit,
                               name="fig03_shaded: ambient + diffuse = p_d x the arriving light E")]


def _fig06(r):
    from ..lights import SpotLight

    out, totals, labels, expected_total, radius_px = [], [], [], None, None
    for name in r.figure_scenes("fig06"):
        x = r[name]
        spot, floor = _the(x.scene, SpotLight), _named(x.scene, "floor")
        h, w = x.frame.color.shape[:2]
        points, normal = _plane_points(x.scene, floor, w, h)
        expected, angle = _spot_diffuse(spot, floor.material, points, normal)
        valid = np.isfinite(angle) & (np.abs(angle - spot.cutoff) > 0.02 * spot.cutoff)   # off the cone's edge
        out.append(check_matches(x.frame.aovs["diffuse"], expected, valid,
                                 name=f"{name}: pixel = p_d F_a S I_l cos(theta)"))
        pixel_area = float(np.linalg.norm(np.cross(points[0, 1] - points[0, 0], points[1, 0] - points[0, 0])))
        totals.append(float(x.frame.aovs["diffuse"][..., 0].sum(dtype=np.float64)) * pixel_area)
        labels.append(name.rsplit("_", 1)[-1] + " deg")
        c, lin, q = spot.attenuation
        if c or lin or spot.exponent:
            raise ValueError(f"{x.scene.source}: the energy check needs F_a = 1 / (q d^2) and exponent 0")
        omega = 2 * np.pi * (1 - np.cos(np.radians(spot.cutoff)))                # the cone's solid angle
        expected_total = float(np.asarray(floor.material.diffuse, np.float64)[0] * spot.radiance()[0]) * omega / q
        if radius_px is None:
            radius_px = float(np.sqrt(np.count_nonzero(x.frame.aovs["diffuse"][..., 0] > 0) / np.pi))
    # centre sampling counts each edge pixel of the patch in or out: about r^(-4/3) of the sum
    # for a patch r pixels wide (the lattice points of a disc, Gauss's circle problem)
    tol = max(0.005, max(radius_px, 1.0) ** (-4 / 3))
    out.append(check_same_energy(totals, expected_total, tol, labels,
                                 name="fig06: the energy on the patch is the same at every angle"))
    return out


def _fig11(r):
    a, b = r["fig11_local_floor"], r["fig11_local_sphere"]
    h, w = a.frame.color.shape[:2]
    same = np.isfinite(a.frame.depth) & (a.frame.depth == b.frame.depth)        # the floor shows in both
    sphere = _named(b.scene, "sphere")
    centre = transforms.transform_points(sphere.world_from_object(), np.zeros((1, 3)))[0]
    world = transforms.transform_points(sphere.world_from_object(), sphere.mesh.positions)
    radius = 0.98 * float(np.linalg.norm(world - centre, axis=1).min())        # inside the polygonal sphere
    points, _ = _plane_points(a.scene, _named(a.scene, "floor"), w, h)
    shadow = _in_shadow(points, _point(b.scene).position, centre, radius)
    errors = []
    for shading in ("flat", "gouraud", "phong"):
        coarse, fine = r[f"fig11_coarse_{shading}"].frame.color, r[f"fig11_fine_{shading}"].frame.color
        both = _covered(coarse) & _covered(fine)
        errors.append(float(np.abs(coarse[..., :3] - fine[..., :3])[both].mean(dtype=np.float64)))
    return [check_decreasing(errors, ("flat", "Gouraud", "Phong"),
                             name="fig11_coarse: mean |coarse - fine| shrinks from flat to Gouraud to Phong"),
            check_unlit_shadow(a.frame.color, b.frame.color, same, shadow,
                               name="fig11_local_sphere: the floor is lit as if the sphere were not there")]


def _shadows(r):
    local, point, soft = r["shadows_local"], r["shadows_point"], r["shadows_area"]
    h, w = local.frame.color.shape[:2]
    floor_obj, sphere = _named(local.scene, "floor"), _named(point.scene, "sphere")
    centre = transforms.transform_points(sphere.world_from_object(), np.zeros((1, 3)))[0]
    world = transforms.transform_points(sphere.world_from_object(), sphere.mesh.positions)
    radius = 0.95 * float(np.linalg.norm(world - centre, axis=1).min())        # well inside the polygonal sphere
    points, _ = _plane_points(local.scene, floor_obj, w, h)
    cam = local.scene.camera
    forward = np.asarray(cam.target, np.float64) - cam.position
    plane_depth = (points - np.asarray(cam.position, np.float64)) @ (forward / np.linalg.norm(forward))
    with np.errstate(invalid="ignore"):             # the pixels where the floor shows (not the sphere, the cube)
        floor = np.abs(local.frame.depth - plane_depth) <= 1e-4 * plane_depth
    shadow = _in_shadow(points, _point(point.scene).position, centre, radius) & floor
    return [check_cast_shadow(point.frame.aovs["diffuse"], point.frame.aovs["specular"], shadow,
                              name="shadows_point: no light from the point light in the sphere's exact shadow"),
            check_penumbra(soft.frame.aovs["diffuse"], point.frame.aovs["diffuse"], _unshadowed(soft, "diffuse"),
                           local.frame.aovs["diffuse"], floor,
                           name="shadows_area: a penumbra, between the shadow and the local model")]


def _unshadowed(rendered, aov):
    """AOV ``aov`` of a figure's scene rendered again at the same size with every light's
    shadows off: the local model under the same lights."""
    import dataclasses

    from ..renderer import render

    scene = rendered.scene
    lights = [dataclasses.replace(light, shadows=False) if hasattr(light, "shadows") else light
              for light in scene.lights]
    h, w = rendered.frame.color.shape[:2]
    local = dataclasses.replace(scene, lights=lights) if dataclasses.is_dataclass(scene) else scene
    return render(local, aovs=(aov,), width=w, height=h).aovs[aov]


FIGURE_CHECKS = {"fig01": _fig01, "fig03": _fig03, "fig05": _fig05, "fig06": _fig06, "fig07": _fig07,
                 "fig09": _fig09, "fig10": _fig10, "fig11": _fig11, "fig12": _fig12, "fig14": _fig14, "fig16": _fig16,
                 "attenuation": _attenuation, "transparency": _transparency, "perspective": _perspective,
                 "shadows": _shadows}


def run_checks(figure, renders) -> list[CheckResult]:
    """The checks of ``figure`` (a catalogue Figure) on ``renders`` (scene name ->
    object with .scene and .frame, rendering on demand); [] if it has none."""
    if not figure.checks:
        return []
    results = FIGURE_CHECKS[figure.checks](renders)
    return [CheckResult(figure.id, c.name, c.status, c.message) for c in results]
