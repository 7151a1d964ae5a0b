"""The course gallery (``ombrage figures``): every figure renders from its scene files, the
course's numbers hold on the renders, ``ombrage render`` of a figure's scene file gives the
gallery's image, and index.html links only to files that are there."""

from __future__ import annotations

import re
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

try:
    import ombrage  # noqa: F401
except ImportError:  # not installed: use the source tree
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

from ombrage.cli import main  # noqa: E402
from ombrage.errors import SceneError  # noqa: E402
from ombrage.gallery import FIGURES, build_gallery, checks, plots  # noqa: E402
from ombrage.gallery.build import figures_folder  # noqa: E402
from ombrage.gallery.compose import GAP, read_png  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
SCENES = ROOT / "examples" / "figures"
BUNNY = ROOT.parent / "shared" / "data" / "meshes" / "stanford-bunny.obj"
WIDTH = 96                      # CI size: every panel 96 pixels wide


@pytest.fixture(scope="module")
def gallery(tmp_path_factory):
    folder = tmp_path_factory.mktemp("gallery")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = build_gallery(folder, width=WIDTH)
    result.warnings = [str(w.message) for w in caught if issubclass(w.category, UserWarning)]
    return result


def test_the_scene_files_are_where_the_gallery_looks():
    assert figures_folder().resolve() == SCENES.resolve()


def test_every_scene_file_is_in_a_figure_and_every_figure_scene_exists():
    used = {s for f in FIGURES for s in f.scenes}
    on_disk = {p.stem for p in SCENES.glob("*.toml")}
    assert used == on_disk, (sorted(used - on_disk), sorted(on_disk - used))
    assert len({f.id for f in FIGURES}) == len(FIGURES)


def test_every_figure_is_rendered(gallery):
    for result in gallery.figures:
        fig = result.figure
        if fig.id == "shading" and not BUNNY.exists():
            assert result.skipped and "no such mesh file" in result.skipped
            continue
        if any(p.plot for p in fig.panels) and not plots.available():
            continue
        assert result.skipped is None, (fig.id, result.skipped)
        assert (gallery.folder / result.image).is_file()
        assert (gallery.folder / result.thumbnail).is_file()
        assert len(result.panels) == len(fig.panels)
        for panel in result.panels:
            assert (gallery.folder / panel.image).is_file()
            if panel.panel.scene:
                assert read_png(gallery.folder / panel.image).shape[:2] == (WIDTH * 3 // 4, WIDTH)


def test_the_course_figures_issue_6_asks_for_are_there():
    ids = {f.id for f in FIGURES}
    assert {"fig02", "fig04", "fig05", "fig07", "fig08", "fig09", "fig10", "fig12", "fig13", "fig14", "fig15",
            "fig16", "shading", "colour", "transparency", "halo", "perspective", "spot", "attenuation"} <= ids


def test_the_numeric_checks_pass(gallery):
    results = gallery.checks
    names = {c.figure for c in results}
    assert {"fig05", "fig07", "fig10", "fig16", "fig14", "fig09", "fig12", "attenuation", "transparency",
            "perspective"} <= names
    assert len(results) >= 20
    failed = [f"{c.figure}: {c.name}: {c.message}" for c in results if not c.passed]
    assert not failed, "\n".join(failed)


def test_figure_5_7_10_numbers_are_the_course_s(gallery):
    """The checks the issue names, with their values: p_a I_a, p_d I_l, the sum."""
    by_name = {c.name: c for c in gallery.checks}
    assert "all 0.2500" in by_name["fig05_pa_0.25: disc = p_a I_a"].message
    assert "p_d I_l = 0.7500" in by_name["fig07_pd_0.75: brightest = p_d I_l"].message
    assert by_name["fig10_components: ambient + diffuse + specular = total"].passed


def test_no_warning_but_the_missing_bunny(gallery):
    expected = [] if BUNNY.exists() else ["figure shading skipped"]
    try:
        import matplotlib  # noqa: F401
    except ImportError:                      # an optional dependency: its plot panels are skipped
        expected.append("matplotlib is not installed")
    unexpected = [w for w in gallery.warnings if not any(w.startswith(e) for e in expected)]
    assert not unexpected, unexpected


def test_index_links_point_to_files_that_exist(gallery):
    html = (gallery.folder / "index.html").read_text(encoding="utf-8")
    links = re.findall(r'(?:href|src)="([^"#][^"]*)"', html)
    assert links
    for link in links:
        assert (gallery.folder / link).is_file(), link
    assert "<script" not in html


def test_index_has_captions_sections_and_scene_links(gallery):
    html = (gallery.folder / "index.html").read_text(encoding="utf-8")
    from html import escape

    for result in gallery.figures:
        fig = result.figure
        assert escape(fig.caption_fr) in html and escape(fig.caption_en) in html
        assert f"section {fig.section}" in html
        for scene in fig.scenes if not result.skipped else ():
            assert f'href="scenes/figures/{scene}.toml"' in html, scene
    assert "numeric checks" in html


def test_copied_scene_files_render_where_they_are(gallery, tmp_path):
    """scenes/ holds the scene files and what they read, so they render from there."""
    copy = gallery.folder / "scenes" / "figures" / "fig02_shaded_textured.toml"
    assert copy.read_bytes() == (SCENES / "fig02_shaded_textured.toml").read_bytes()
    assert (gallery.folder / "scenes" / "meshes" / "spot.obj").is_file()
    assert (gallery.folder / "scenes" / "meshes" / "spot_texture.png").is_file()
    assert (gallery.folder / "scenes" / "figures" / "meshes" / "triangle_rgb.obj").is_file()
    out = tmp_path / "cow.png"
    assert main(["render", str(copy), "-o", str(out), "--width", str(WIDTH), "--height", str(WIDTH * 3 // 4)]) == 0
    assert np.array_equal(read_png(out), read_png(gallery.folder / "panels" / "fig02_shaded_textured.png"))


@pytest.mark.parametrize("scene, aov", [("fig05_pa_0.25", None), ("fig10_components", "specular"),
                                        ("fig10_components", None), ("fig04_spot", None),
                                        ("transparency_t_0.50", None), ("halo_light", None),
                                        ("fig13_coarse_vertex", None), ("perspective_affine", None)])
def test_ombrage_render_of_the_scene_file_gives_the_panel(gallery, tmp_path, capsys, scene, aov):
    out = tmp_path / f"{scene}.png"
    argv = ["render", str(SCENES / f"{scene}.toml"), "-o", str(out), "--width", str(WIDTH),
            "--height", str(WIDTH * 3 // 4)]
    if aov:
        argv += ["--aov", aov]
    assert main(argv) == 0, capsys.readouterr().err
    mine = tmp_path / (f"{scene}.{aov}.png" if aov else f"{scene}.png")
    panel = gallery.folder / "panels" / mine.name
    assert np.array_equal(read_png(mine), read_png(panel))


def test_full_size_render_matches_too(tmp_path, capsys):
    """Without --width, the panel is the scene file's own size, as ombrage render gives it."""
    result = build_gallery(tmp_path / "g", only=["fig16"])
    out = tmp_path / "tri.png"
    assert main(["render", str(SCENES / "fig16_barycentric.toml"), "-o", str(out)]) == 0
    panel = read_png(tmp_path / "g" / "panels" / "fig16_barycentric.png")
    assert panel.shape == (240, 320, 3)
    assert np.array_equal(read_png(out), panel)
    assert all(c.passed for c in result.checks)


def test_figure_image_contains_its_panels_unchanged(gallery):
    fig = gallery.result("fig05")
    whole = read_png(gallery.folder / fig.image)
    for k, panel in enumerate(fig.panels):                  # one row: a gap, a panel, a gap, ...
        tile = read_png(gallery.folder / panel.image)
        h, w = tile.shape[:2]
        x = GAP + k * (w + GAP)
        assert np.array_equal(whole[GAP:GAP + h, x:x + w], tile), panel.image


# ----------------------------------------------------------------------------- the command

def test_cli_only_renders_those_figures(tmp_path, capsys):
    out = tmp_path / "g"
    assert main(["figures", "-o", str(out), "--only", "fig10,fig14", "--width", "64"]) == 0, capsys.readouterr().err
    assert (out / "fig10.png").is_file() and (out / "fig14.png").is_file()
    assert not (out / "fig05.png").exists()
    html = (out / "index.html").read_text(encoding="utf-8")
    assert 'id="fig10"' in html and 'id="fig05"' not in html


def test_cli_list_writes_nothing(tmp_path, capsys):
    out = tmp_path / "g"
    assert main(["figures", "-o", str(out), "--list"]) == 0
    listed = capsys.readouterr().out
    for fig in FIGURES:
        assert fig.id in listed
    assert "fig05_pa_0.25.toml" in listed
    assert not out.exists()


def test_cli_unknown_figure_is_one_line_and_status_2(tmp_path, capsys):
    assert main(["figures", "-o", str(tmp_path / "g"), "--only", "fig10,fig99"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "unknown figure 'fig99'" in err and "--only" in err
    assert not (tmp_path / "g").exists()


def test_output_that_is_a_file_is_refused(tmp_path):
    target = tmp_path / "file"
    target.write_text("x")
    with pytest.raises(SceneError, match="not a folder"):
        build_gallery(target, only=["fig05"], width=32)
    assert target.read_text() == "x"


# ----------------------------------------------------------------------------- degraded builds

def test_without_matplotlib_the_plots_are_skipped_with_a_warning(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "matplotlib", None)          # import matplotlib -> ImportError
    assert not plots.available()
    with pytest.warns(UserWarning, match="matplotlib"):
        result = build_gallery(tmp_path / "g", only=["fig08", "fig15"], width=48)
    fig08, fig15 = result.result("fig08"), result.result("fig15")
    assert fig08.skipped is None and len(fig08.panels) == 5          # the renders, not the plot
    assert fig15.skipped and "matplotlib" in fig15.skipped
    assert (tmp_path / "g" / "index.html").is_file()


def test_a_scene_with_a_key_this_version_lacks_skips_its_figure(tmp_path):
    source = tmp_path / "figures"
    source.mkdir()
    for name in FIGURES[[f.id for f in FIGURES].index("halo")].scenes + ["fig05_pa_0.00"]:
        text = (SCENES / f"{name}.toml").read_text(encoding="utf-8")
        if name == "halo_object_1":
            text = text.replace("[objects.material]", "[objects.material]\nglow_of_the_future = 1.0", 1)
        (source / f"{name}.toml").write_text(text, encoding="utf-8")
    with pytest.warns(UserWarning, match="figure halo skipped.*unknown key 'glow_of_the_future'"):
        result = build_gallery(tmp_path / "g", only=["halo"], width=32, source=source)
    assert result.result("halo").skipped
    assert "Non rendue / not rendered" in (tmp_path / "g" / "index.html").read_text(encoding="utf-8")


def test_a_broken_scene_file_is_an_error_not_a_skip(tmp_path):
    source = tmp_path / "figures"
    source.mkdir()
    for name in ("fig16_barycentric",):
        (source / f"{name}.toml").write_text('[render]\nwidth = "wide"\n', encoding="utf-8")
    with pytest.raises(SceneError, match="render.width"):
        build_gallery(tmp_path / "g", only=["fig16"], width=32, source=source)


# ----------------------------------------------------------------------------- the checks check

def _disc(value=0.25, size=32):
    color = np.zeros((size, size, 4), np.float32)
    y, x = np.mgrid[0:size, 0:size]
    inside = (x - size / 2) ** 2 + (y - size / 2) ** 2 < (size / 3) ** 2
    color[inside] = (value, value, value, 1.0)
    return color, inside


def test_checks_fail_on_wrong_images():
    color, inside = _disc(0.25)
    assert checks.check_uniform_disc(color, 0.25).passed
    assert not checks.check_uniform_disc(color, 0.3).passed
    color[16, 16, 0] = 0.26
    assert not checks.check_uniform_disc(color, 0.25).passed
    assert not checks.check_uniform_disc(np.zeros((4, 4, 4), np.float32), 0.25).passed

    color, _ = _disc(0.5)
    assert checks.check_peak(color, 0.5).passed
    assert not checks.check_peak(color, 0.6).passed

    color, inside = _disc(0.0)
    parts = [np.zeros((32, 32, 3), np.float32) for _ in range(4)]
    parts[1][inside], parts[2][inside], parts[3][inside] = 0.2, 0.5, 0.6          # sums to 1.3: clamped
    color[inside, :3] = 1.0
    assert checks.check_components_sum(color, *parts).passed
    parts[3][inside] = 0.1                                                        # 0.8 != 1
    assert not checks.check_components_sum(color, *parts).passed

    steps = np.repeat(np.repeat(np.array([0.1, 0.2, 0.3], np.float32), 10)[None, :, None], 8, axis=0)
    flat = np.concatenate([np.repeat(steps, 3, axis=2), np.ones((8, 30, 1), np.float32)], axis=2)
    assert checks.check_staircase(flat, [0.1, 0.2, 0.3]).passed
    ramp = flat.copy()
    ramp[:, 9, :3] = 0.15                                                         # a blurred edge
    assert not checks.check_staircase(ramp, [0.1, 0.2, 0.3]).passed

    a = np.ones((8, 8, 3), np.float32)
    assert checks.check_scaled(a, a / 2, 0.5).passed
    assert not checks.check_scaled(a, a / 3, 0.5).passed


def test_barycentric_check_catches_wrong_colours():
    h, w = 40, 40
    corners = np.array([[4.0, 36.0], [36.0, 36.0], [20.0, 4.0]])
    f = np.eye(3)
    y, x = np.mgrid[0:h, 0:w] + 0.5

    def area(ax, ay, bx, by, cx, cy):
        return (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)

    whole = area(*corners.ravel())
    w0 = area(x, y, *corners[1], *corners[2]) / whole
    w1 = area(*corners[0], x, y, *corners[2]) / whole
    w2 = 1 - w0 - w1
    color = np.zeros((h, w, 4), np.float32)
    inside = np.minimum(np.minimum(w0, w1), w2) >= 0
    color[inside, :3] = np.stack([w0, w1, w2], axis=-1)[inside]
    color[inside, 3] = 1
    assert checks.check_barycentric(color, corners, f).passed
    assert not checks.check_barycentric(color, corners, f[[1, 0, 2]]).passed      # two corners swapped


def test_blend_and_highlight_checks_catch_mistakes():
    c0 = np.full((8, 8, 4), 0.8, np.float32)
    c1 = c0.copy()
    c1[2:6, 2:6, :3] = 0.2
    c_half = 0.5 * c0 + 0.5 * c1
    assert checks.check_blend(c_half, c0, c1, 0.5).passed
    assert not checks.check_blend(c1, c0, c1, 0.5).passed                         # opaque: not blended
    spec = np.zeros((20, 20, 3), np.float32)
    spec[10, 10] = 0.8
    lost = spec * 0.1
    assert checks.check_highlight_kept(lost, spec, spec, 0.8).passed
    assert not checks.check_highlight_kept(spec, spec, spec, 0.8).passed          # Gouraud did not lose it
    moved = np.roll(spec, 8, axis=1)
    assert not checks.check_highlight_kept(lost, moved, spec, 0.8).passed         # not where it belongs


def test_perceived_profile_overshoots_at_edges_only():
    step = np.r_[np.full(50, 0.2), np.full(50, 0.8)]
    seen = plots.perceived_profile(step, surround=5.0)
    assert np.allclose(seen[:20], 0.2) and np.allclose(seen[-20:], 0.8)
    assert seen[:50].min() < 0.2 - 0.05 and seen[50:].max() > 0.8 + 0.05            # the Mach bands
