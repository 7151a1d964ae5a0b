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
from ombrage.gallery.build import _assets, figures_folder  # noqa: E402
from ombrage.gallery.compose import GAP, read_png  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
SCENES = ROOT / "src" / "ombrage" / "gallery" / "scenes"
COURSE = ROOT.parent / "shared" / "course" / "illumination.md"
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


def test_the_scene_files_are_package_data():
    """pyproject.toml ships gallery/scenes/ (its .toml files and meshes/) with the package."""
    import tomllib

    project = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    data = project["tool"]["setuptools"]["package-data"]
    assert "py.typed" in data["ombrage"] and (ROOT / "src" / "ombrage" / "py.typed").is_file()
    patterns = data["ombrage.gallery"]
    for path in SCENES.rglob("*"):
        if path.is_file():
            rel = path.relative_to(SCENES.parent).as_posix()
            assert any(Path(rel).match(p) for p in patterns), rel


def test_shipped_scenes_read_only_shipped_files():
    """The gallery's scenes and examples/*.toml read files of their own folder only (no
    ../shared), and every file they name is there."""
    for scene in sorted(SCENES.glob("*.toml")) + sorted((ROOT / "examples").glob("*.toml")):
        for asset in _assets(scene):
            assert asset.is_file(), (scene.name, asset)
            assert asset.is_relative_to(scene.parent.resolve()), (scene.name, asset)


def test_the_package_s_copy_of_spot_is_the_examples_one():
    for name in ("spot.obj", "spot_texture.png", "spot_README.txt"):
        assert (SCENES / "meshes" / name).read_bytes() == (ROOT / "examples" / "meshes" / name).read_bytes(), name


def test_every_scene_file_is_in_a_figure_and_every_figure_scene_exists():
    used = {s for f in FIGURES for s in f.scenes}
    on_disk = {p.stem for p in SCENES.glob("*.toml")}
    assert used == on_disk, (sorted(used - on_disk), sorted(on_disk - used))
    assert len({f.id for f in FIGURES}) == len(FIGURES)


def test_every_figure_is_rendered(gallery):
    for result in gallery.figures:
        fig = result.figure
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


def test_every_figure_of_the_course_is_in_the_gallery():
    ids = {f.id for f in FIGURES}
    assert {f"fig{n:02d}" for n in range(1, 17)} | {"shading", "colour", "transparency", "halo", "perspective",
                                                    "spot", "attenuation"} <= ids
    if COURSE.is_file():                        # the course itself (beside the repository): every "Figure N:"
        numbers = {int(n) for n in re.findall(r"^Figure (\d+):", COURSE.read_text(encoding="utf-8"), re.M)}
        assert numbers and {f"fig{n:02d}" for n in numbers} <= ids, sorted(numbers)


def test_the_numeric_checks_pass(gallery):
    results = gallery.checks
    names = {c.figure for c in results}
    assert {"fig01", "fig03", "fig05", "fig06", "fig07", "fig10", "fig11", "fig16", "fig14", "fig09", "fig12",
            "attenuation", "transparency", "perspective"} <= names
    assert len(results) >= 30
    failed = [f"{c.figure}: {c.name}: {c.message}" for c in results if not c.passed]
    assert not failed, "\n".join(failed)


def test_figure_5_7_10_numbers_are_the_course_s(gallery):
    """The checks the issue names, with their values: p_a I_a, p_d I_l, the sum."""
    by_name = {c.name: c for c in gallery.checks}
    assert "all 0.2500" in by_name["fig05_pa_0.25: disc = p_a I_a"].message
    assert "p_d I_l = 0.7500" in by_name["fig07_pd_0.75: brightest = p_d I_l"].message
    assert by_name["fig10_components: ambient + diffuse + specular = total"].passed


def test_no_warning(gallery):
    expected = []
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
            assert f'href="scenes/{scene}.toml"' in html, scene
    assert "numeric checks" in html


def test_copied_scene_files_render_where_they_are(gallery, tmp_path):
    """scenes/ holds the scene files and what they read, so they render from there."""
    copy = gallery.folder / "scenes" / "fig02_shaded_textured.toml"
    assert copy.read_bytes() == (SCENES / "fig02_shaded_textured.toml").read_bytes()
    assert (gallery.folder / "scenes" / "meshes" / "spot.obj").is_file()
    assert (gallery.folder / "scenes" / "meshes" / "spot_texture.png").is_file()
    assert (gallery.folder / "scenes" / "meshes" / "spot_README.txt").is_file()          # its licence
    assert (gallery.folder / "scenes" / "meshes" / "triangle_rgb.obj").is_file()
    copied = {p.stem for p in (gallery.folder / "scenes").glob("*.toml")}
    assert copied == {s for f in FIGURES for s in f.scenes}
    out = tmp_path / "cow.png"
    assert main(["render", str(copy), "-o", str(out), "--width", str(WIDTH), "--height", str(WIDTH * 3 // 4)]) == 0
    assert np.array_equal(read_png(out), read_png(gallery.folder / "panels" / "fig02_shaded_textured.png"))


@pytest.mark.parametrize("scene, aov", [("fig05_pa_0.25", None), ("fig10_components", "specular"),
                                        ("fig10_components", None), ("fig04_spot", None),
                                        ("transparency_t_0.50", None), ("halo_light", None),
                                        ("fig13_coarse_vertex", None), ("perspective_affine", None),
                                        ("fig01_pipeline", None), ("fig01_pipeline", "depth"),
                                        ("fig03_arriving", None), ("fig03_shaded", "specular"),
                                        ("fig06_theta_45", None), ("fig11_coarse_gouraud", None),
                                        ("fig11_local_sphere", None), ("shading_spot_flat_closeup", None)])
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


# ----------------------------------------------------------------------------- figure 1: the stages

def test_pipeline_stages_are_the_render_s(tmp_path):
    """The stages' vertices are the scene's vertices projected by the camera's matrices,
    their triangles are the faces kept plus clipping's pieces, and the fragments and depth
    are those of the frame ombrage.render gives."""
    from ombrage import load_scene, transforms
    from ombrage.gallery.stages import pipeline_stages

    scene = load_scene(SCENES / "fig01_pipeline.toml")
    st = pipeline_stages(scene, 120, 90)
    assert st.face.shape == st.depth.shape == (90, 120) and st.color.shape == (90, 120, 4)
    world = np.concatenate([transforms.transform_points(o.world_from_object(), o.mesh.positions)
                            for o in scene.objects])
    m = scene.camera.clip_from_view(120 / 90) @ scene.camera.view_from_world()
    clip = np.concatenate([world, np.ones((len(world), 1))], axis=1) @ m.T
    ndc = clip[:, :3] / clip[:, 3:4]
    expected = np.stack([(ndc[:, 0] + 1) * 60, (1 - ndc[:, 1]) * 45], axis=1)
    assert np.allclose(st.vertices, expected, rtol=0, atol=1e-6)
    assert np.array_equal(st.vertex_inside, np.all(np.abs(ndc) <= 1, axis=1) & (clip[:, 3] > 0))
    assert (~st.vertex_inside).any() and st.vertex_inside.any()            # some beyond the far plane
    n_faces = sum(len(o.mesh.faces) for o in scene.objects)
    assert st.faces_cut > 0 and st.is_piece.sum() >= st.faces_cut
    assert len(st.triangles) == n_faces - st.faces_cut - st.faces_dropped + st.is_piece.sum()
    assert np.array_equal(st.depth, st.frame_depth)
    assert np.array_equal(st.face >= 0, st.color[..., 3] > 0)
    assert st.triangle_depth[st.is_piece].max() == pytest.approx(scene.camera.far)   # cut at the far plane


def test_stage_images_show_the_stages():
    from ombrage import load_scene
    from ombrage.gallery import stage_images
    from ombrage.gallery.stages import pipeline_stages

    scene = load_scene(SCENES / "fig01_pipeline.toml")
    st = pipeline_stages(scene, 160, 120)
    bg = np.round(255 * np.asarray(scene.render.background)).astype(np.uint8)
    for name, draw in stage_images.STAGE_IMAGES.items():
        img = draw(st, scene.render.background)
        assert img.shape == (120, 160, 3) and img.dtype == np.uint8, name
        assert np.any(img != bg, axis=2).any(), name
    wire = stage_images.triangles_image(st, scene.render.background)
    assert np.all(wire == stage_images.PIECE, axis=2).any()                  # the pieces are drawn, orange
    frags = stage_images.fragments_image(st, scene.render.background)
    assert np.array_equal(np.all(frags == bg, axis=2), st.face < 0)          # background exactly where no fragment
    colors = stage_images.triangle_colors(st.face)
    same_face = st.face[:, 1:] == st.face[:, :-1]
    same_color = np.all(colors[:, 1:] == colors[:, :-1], axis=2)
    assert np.array_equal(same_color[same_face], np.ones(same_face.sum(), bool))   # one colour per triangle
    assert len(np.unique(colors[st.face >= 0].reshape(-1, 3), axis=0)) > 50


# ----------------------------------------------------------------------------- new checks fail when wrong

def test_figure_1_3_6_11_checks_fail_on_wrong_arrays():
    a = np.arange(12.0).reshape(3, 4)
    assert checks.check_identical(a, a.copy()).passed
    b = a.copy()
    b[1, 2] = np.nextafter(b[1, 2], 99)
    assert not checks.check_identical(a, b).passed
    assert not checks.check_identical(a, a[:2]).passed

    assert checks.check_between_planes(np.array([[0.1, 2.0, 3.4]]), 0.1, 3.4).passed
    assert not checks.check_between_planes(np.array([[0.1, 2.0, 3.41]]), 0.1, 3.4).passed
    assert not checks.check_between_planes(np.zeros((0, 3)), 0.1, 3.4).passed       # nothing was clipped

    arriving = np.full((4, 4, 3), 0.5)
    factors = [(0.8, 0.1, 0.1), (0.2, 0.2, 0.9)]
    leaving = arriving * np.array(factors[0])
    leaving[2:] = arriving[2:] * np.array(factors[1])
    lit = np.ones((4, 4), bool)
    assert checks.check_ratio_in_set(leaving, arriving, factors, lit).passed
    leaving[0, 0] *= 1.01                                                   # one pixel is not p_d E
    assert not checks.check_ratio_in_set(leaving, arriving, factors, lit).passed
    assert not checks.check_ratio_in_set(leaving, arriving, factors, np.zeros((4, 4), bool)).passed

    assert checks.check_matches(a, a + 1e-7, a > 3).passed
    assert not checks.check_matches(a, a * np.cos(0.1), a > 3).passed

    assert checks.check_same_energy([1.0, 1.004, 0.997], 1.0, 0.01, ["0", "30", "60"]).passed
    assert not checks.check_same_energy([1.0, 1.004, 0.5], 1.0, 0.01, ["0", "30", "60"]).passed   # no cos law

    assert checks.check_decreasing([0.08, 0.06, 0.04], "abc").passed
    assert not checks.check_decreasing([0.08, 0.04, 0.06], "abc").passed

    floor = np.full((6, 6, 4), 0.6, np.float32)
    with_sphere = floor.copy()
    with_sphere[:2, :2] = 0.1                                               # the sphere
    same = np.ones((6, 6), bool)
    same[:2, :2] = False
    shadow = np.zeros((6, 6), bool)
    shadow[2:4, 2:4] = True
    assert checks.check_unlit_shadow(floor, with_sphere, same, shadow).passed
    shaded = with_sphere.copy()
    shaded[3, 3, :3] = 0.3                                                  # a shadow: not a local model
    assert not checks.check_unlit_shadow(floor, shaded, same, shadow).passed
    assert not checks.check_unlit_shadow(floor, with_sphere, same, np.zeros((6, 6), bool)).passed


def _edited_copies(tmp_path, names, edit):
    source = tmp_path / "scenes"
    source.mkdir()
    for name in names:
        text = (SCENES / f"{name}.toml").read_text(encoding="utf-8")
        (source / f"{name}.toml").write_text(edit(name, text), encoding="utf-8")
    return source


def test_figure_6_check_fails_without_the_cosine(tmp_path):
    """Half the light at 60 degrees (F_a doubled there) breaks the energy check, and only
    it: the pixel-by-pixel check reads F_a from the scene and still holds."""
    names = FIGURES[[f.id for f in FIGURES].index("fig06")].scenes

    def edit(name, text):
        return text.replace("attenuation = [0.0, 0.0, 1.0]", "attenuation = [0.0, 0.0, 2.0]") \
            if name.endswith("60") else text

    with pytest.warns(UserWarning, match="numeric check"):
        result = build_gallery(tmp_path / "g", only=["fig06"], width=64, source=_edited_copies(tmp_path, names, edit))
    failed = [c.name for c in result.checks if not c.passed]
    assert failed == ["fig06: the energy on the patch is the same at every angle"], failed


def test_figure_11_check_fails_when_no_shadow_would_show(tmp_path):
    names = FIGURES[[f.id for f in FIGURES].index("fig11")].scenes

    def edit(name, text):                       # the light below the floor: nothing to shadow
        return text.replace("position = [-1.0, 0.45, 0.75]", "position = [-1.0, -2.0, 0.75]")

    with pytest.warns(UserWarning, match="numeric check"):
        result = build_gallery(tmp_path / "g", only=["fig11"], width=48, source=_edited_copies(tmp_path, names, edit))
    failed = [c for c in result.checks if not c.passed]
    assert len(failed) == 1 and "no visible floor pixel lies where the shadow would be" in failed[0].message


# ----------------------------------------------------------------------------- the documentation

DOCS = sorted((ROOT / "docs").glob("*.md")) + [ROOT / "README.md"]


def test_every_link_of_the_readme_and_docs_resolves():
    checked = 0
    for page in DOCS:
        text = page.read_text(encoding="utf-8")
        links = re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", text) + re.findall(r'<img src="([^"]+)"', text)
        for link in links:
            if re.match(r"[a-z]+://", link):
                continue
            target = (page.parent / link).resolve()
            assert target.exists(), f"{page.relative_to(ROOT)}: {link}"
            checked += 1
    assert checked > 40


def test_no_issue_numbers_in_the_readme_or_the_reference():
    for page in DOCS:
        if page.name == "performance.md":          # the speed section, moved as it was: rewritten later
            continue
        assert not re.search(r"\bissues? \d+|#\d+\b", page.read_text(encoding="utf-8"), re.I), page.name


def test_the_readme_keeps_the_two_set_up_commands():
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    assert "python3 -m pip install . && ombrage render examples/spot.toml -o spot.png" in readme
    test_command = 'python3 -m pip install -e ".[test]" && python3 -m pytest'
    assert test_command in readme
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8").splitlines()
    assert ci[-1] == test_command                                      # CI runs exactly the README's command


def test_the_scene_file_page_names_every_key():
    from ombrage.io import scene_file as sf

    text = (ROOT / "docs" / "scene-file.md").read_text(encoding="utf-8")
    keys = set(sf.RENDER_KEYS) | set(sf.CAMERA_KEYS) | set(sf.MATERIAL_KEYS) | set(sf.HALO_KEYS)
    keys |= set(sf.LIGHT_HALO_KEYS) | set(sf.COMMON_LIGHT_KEYS) | set(sf.OBJECT_KEYS) | set(sf.LIGHT_KEYS)
    keys |= {k for kind in sf.LIGHT_KEYS.values() for k in kind} | {k for p in sf.PRIMITIVE_KEYS.values() for k in p}
    keys |= set(sf.PRIMITIVE_KEYS)
    missing = sorted(k for k in keys if not re.search(rf"\b{re.escape(k)}\b", text))
    assert not missing, missing


def test_the_readme_examples_run(tmp_path, monkeypatch):
    """The README's TOML scene loads and renders; its Python block runs (from the repository)."""
    import tomllib

    import ombrage

    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    toml_block = re.search(r"```toml\n(.*?)```", readme, re.S).group(1)
    tomllib.loads(toml_block)
    (tmp_path / "readme.toml").write_text(toml_block, encoding="utf-8")
    frame = ombrage.render(ombrage.load_scene(tmp_path / "readme.toml"), width=64, height=48)
    assert frame.color[..., 3].any()
    python_block = re.search(r"```python\n(.*?)```", readme, re.S).group(1)
    python_block = python_block.replace('"examples/spot.toml"', repr(str(ROOT / "examples" / "spot.toml")))
    python_block = python_block.replace("aovs=(", "width=64, height=48, aovs=(")
    monkeypatch.chdir(tmp_path)
    exec(compile(python_block, "README.md", "exec"), {})
    assert (tmp_path / "spot.png").is_file()
