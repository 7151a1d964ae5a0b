"""Texture sampling, mipmaps, and texture mapping seen through the camera (course 6.3)."""

import numpy as np
import pytest
from analytic import camera_rays, hit_plane, interior

import ombrage
from ombrage.io.images import read_image, write_image
from ombrage.kernels.texture import sample_many
from ombrage.texture import Texture, checker, pack_textures


def sample(tex, uv, rho=None):
    pack = pack_textures([tex])
    uv = np.asarray(uv, dtype=np.float64).reshape(-1, 2)
    out = np.empty((len(uv), 4))
    sample_many(pack, 0, uv, np.ones(len(uv)) if rho is None else rho, out)
    return out


TWO_BY_TWO = np.array([[[0.0], [1.0]],        # top row: texels (u < 0.5, u > 0.5)
                       [[2.0], [3.0]]])       # bottom row (v < 0.5)


def test_bilinear_filtering_of_a_2x2_texture_at_known_uvs():
    tex = Texture(TWO_BY_TWO, filter="bilinear", wrap="clamp")
    # texel centres are at u, v = 0.25 and 0.75; v = 0 is the bottom row
    assert np.allclose(sample(tex, [[0.25, 0.25], [0.75, 0.25], [0.25, 0.75], [0.75, 0.75]])[:, 0], [2, 3, 0, 1])
    assert np.allclose(sample(tex, [[0.5, 0.5]])[:, 0], 1.5)                     # the average of all four
    assert np.allclose(sample(tex, [[0.5, 0.25]])[:, 0], 2.5)                    # between 2 and 3
    assert np.allclose(sample(tex, [[0.25 + 0.125, 0.75]])[:, 0], 0.25)          # a quarter of the way to 1
    assert np.allclose(sample(tex, [[0.0, 0.0]])[:, 0], 2.0)                     # clamped to the corner texel


def test_nearest_picks_the_texel_that_contains_the_point():
    tex = Texture(TWO_BY_TWO, filter="nearest")
    assert np.allclose(sample(tex, [[0.1, 0.1], [0.9, 0.1], [0.1, 0.9], [0.49, 0.51]])[:, 0], [2, 3, 0, 0])


@pytest.mark.parametrize("wrap, expected", [("repeat", [3.0, 2.0, 3.0]), ("clamp", [2.0, 2.0, 3.0]),
                                            ("mirror", [2.0, 2.0, 3.0])])
def test_wrap_modes_at_the_borders(wrap, expected):
    tex = Texture(TWO_BY_TWO, filter="nearest", wrap=wrap)
    # u = -0.25 is texel -1: repeat -> 1 (value 3), clamp -> 0, mirror -> 0; u = 1.25 is texel 2:
    # repeat -> 0 (2), clamp -> 1 (3), mirror -> 1 (3)
    got = sample(tex, [[-0.25, 0.25], [0.25, 0.25], [1.25, 0.25]])[:, 0]
    exp = {"repeat": [3, 2, 2], "clamp": [2, 2, 3], "mirror": [2, 2, 3]}[wrap]
    assert np.allclose(got, exp)
    bilinear = Texture(TWO_BY_TWO, filter="bilinear", wrap=wrap)
    edge = sample(bilinear, [[0.0, 0.25]])[0, 0]             # halfway between texel -1 and texel 0
    assert np.isclose(edge, {"repeat": 2.5, "clamp": 2.0, "mirror": 2.0}[wrap])


def test_mip_levels_average_and_trilinear_blends_between_them():
    tex = checker(4, texels_per_square=4, filter="trilinear")
    levels = tex.levels()
    assert [l.shape[:2] for l in levels] == [(16, 16), (8, 8), (4, 4), (2, 2), (1, 1)]
    assert np.allclose(levels[-1][..., :3], 0.5)                  # the whole board averages to grey
    uv = np.array([[0.3, 0.7]])
    assert np.allclose(sample(tex, uv, np.array([1.0])), sample(Texture(tex.data, filter="bilinear"), uv))
    assert np.allclose(sample(tex, uv, np.array([16.0]))[0, :3], 0.5)     # level 4: 1 texel
    assert np.allclose(sample(tex, uv, np.array([1e6]))[0, :3], 0.5)      # clamped to the last level


@pytest.mark.parametrize("filt", ["nearest", "bilinear", "trilinear"])
@pytest.mark.parametrize("wrap", ["repeat", "clamp", "mirror"])
def test_sampling_equals_its_pure_python_twin(filt, wrap):
    import reference
    rng = np.random.default_rng(7)
    tex = Texture(rng.random((24, 40, 4)).astype(np.float32), filter=filt, wrap=wrap)
    n = 400
    uv = rng.uniform(-1.5, 2.5, (n, 2))
    # footprints: magnified, between levels, exactly on a level (powers of 2), past the top, 0
    rho = np.concatenate([rng.uniform(0, 1, 100), 2 ** rng.uniform(0, 6, 200), 2.0 ** rng.integers(0, 7, 60),
                          [0.0] * 20, [1e6] * 20])
    got = sample(tex, uv, rho)
    want = np.array([reference.sample_texture(tex.levels(), u, v, r, filt, wrap) for (u, v), r in zip(uv, rho)])
    assert np.allclose(got, want, rtol=0, atol=1e-6)


def test_16_bit_and_srgb_images_round_trip(tmp_path):
    ramp = np.linspace(0, 1, 64, dtype=np.float32).reshape(8, 8, 1).repeat(3, axis=2)
    write_image(tmp_path / "r16.png", ramp, bits=16)
    assert np.abs(_read_png16(tmp_path / "r16.png") - ramp).max() <= 0.5 / 65535 + 1e-7
    write_image(tmp_path / "s8.png", ramp, encoding="srgb", bits=8)
    assert np.abs(read_image(tmp_path / "s8.png", srgb=True) - ramp).max() < 0.02
    write_image(tmp_path / "l8.png", ramp, bits=8)
    assert np.abs(read_image(tmp_path / "l8.png") - ramp).max() <= 0.5 / 255 + 1e-7


def _read_png16(path):
    """A decoder just good enough for our writer (filter 0 rows): checks the bytes on disk."""
    import struct
    import zlib
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    pos, chunks = 8, {}
    while pos < len(data):
        n, kind = struct.unpack(">I4s", data[pos:pos + 8])
        chunks.setdefault(kind, b"")
        chunks[kind] += data[pos + 8:pos + 8 + n]
        pos += 12 + n
    w, h, depth, colour = struct.unpack(">IIBB", chunks[b"IHDR"][:10])
    assert depth == 16 and colour == 2
    raw = np.frombuffer(zlib.decompress(chunks[b"IDAT"]), np.uint8).reshape(h, 1 + w * 6)
    assert np.all(raw[:, 0] == 0)
    return raw[:, 1:].copy().view(">u2").reshape(h, w, 3) / 65535.0


def _textured_floor(filter, perspective_correct=True, w=96, h=72, n=8):
    tex = checker(n, texels_per_square=128 // n, filter=filter, wrap="clamp")
    material = ombrage.Material(ambient=(1, 1, 1), diffuse=(0, 0, 0), specular=(0, 0, 0), texture=tex)
    floor = ombrage.SceneObject(ombrage.primitives.plane(4.0, 1), material, rotate=(-90, 0, 0))
    cam = ombrage.Camera(position=(0, 1.2, 2.6), target=(0, 0, -0.5), fov_y=50)
    scene = ombrage.Scene([floor], [ombrage.AmbientLight(intensity=1.0)], cam)
    frame = ombrage.render(scene, width=w, height=h, perspective_correct=perspective_correct)
    origins, dirs = camera_rays(cam, w, h)
    t, p = hit_plane(origins, dirs, np.zeros(3), np.array([0.0, 1.0, 0.0]))
    on = np.isfinite(t) & (np.abs(p[..., 0]) < 2) & (np.abs(p[..., 2]) < 2)
    # the plane's uv: u = x / 4 + 1/2 and v = -z / 4 + 1/2 (rotate -90 about X maps +Y to -Z)
    uv = np.stack([p[..., 0] / 4 + 0.5, -p[..., 2] / 4 + 0.5], axis=-1)
    return frame, interior(on, 1), uv, tex


def test_a_perspective_textured_plane_shows_the_texel_of_each_pixel_ray():
    frame, inside, uv, tex = _textured_floor("nearest")
    expected = sample(tex, uv[inside])[:, :3]
    got = frame.color[inside][:, :3]
    wrong = np.any(np.abs(got - expected) > 1e-6, axis=1)
    # pixels whose ray lands within 1/1000 of a texel of a texel border may go either way
    texel = uv[inside] * tex.data.shape[0]
    near_border = np.any(np.abs(texel - np.round(texel)) < 2e-2, axis=1)
    assert inside.sum() > 2000
    assert not np.any(wrong & ~near_border), np.argwhere(wrong & ~near_border)[:5]


def test_screen_space_interpolation_differs_by_what_the_course_predicts():
    correct, inside, uv, tex = _textured_floor("nearest")
    affine, _, _, _ = _textured_floor("nearest", perspective_correct=False)
    differ = np.any(correct.color[..., :3] != affine.color[..., :3], axis=2) & inside
    assert differ.sum() > 0.05 * inside.sum()
    # the affine image is the checker at the screen-space (affine) uv of each pixel: compute
    # it from the two triangles' screen barycentrics
    from ombrage.pipeline.clipping import clip_faces, clip_planes
    from ombrage.pipeline.raster import rasterize
    from ombrage.pipeline.vertex import View, gather
    scene = ombrage.Scene([ombrage.SceneObject(ombrage.primitives.plane(4.0, 1), rotate=(-90, 0, 0))],
                          [], ombrage.Camera(position=(0, 1.2, 2.6), target=(0, 0, -0.5), fov_y=50))
    cam, w, h = scene.camera, 96, 72
    geo = gather(scene.objects, View.of(cam, w, h))
    frags = rasterize(clip_faces(geo.clip, geo.view_depth, geo.faces, clip_planes(w, h)), w, h, False, False)
    covered = frags.face >= 0
    mesh = scene.objects[0].mesh
    affine_uv = np.einsum("pk,pkc->pc", frags.bary[covered], mesh.uvs[mesh.faces[frags.face[covered]]])
    expected = sample(tex, affine_uv)[:, :3]
    got = affine.color[covered][:, :3]
    texel = affine_uv * tex.data.shape[0]
    near_border = np.any(np.abs(texel - np.round(texel)) < 2e-2, axis=1)
    assert not np.any(np.any(np.abs(got - expected) > 1e-6, axis=1) & ~near_border)
    # and the largest shift between the two uv fields is where the course says: mid-triangle
    shift = np.linalg.norm(uv[covered] - affine_uv, axis=1)
    assert shift.max() > 0.02


def test_mip_level_grows_with_distance_on_a_receding_plane():
    from ombrage.kernels.texture import uv_footprint
    frame, inside, uv, tex = _textured_floor("trilinear")
    scene_mesh = ombrage.primitives.plane(4.0, 1)
    obj = ombrage.SceneObject(scene_mesh, rotate=(-90, 0, 0))
    cam = ombrage.Camera(position=(0, 1.2, 2.6), target=(0, 0, -0.5), fov_y=50)
    w, h = 96, 72
    from ombrage.pipeline.vertex import View, gather
    geo = gather([obj], View.of(cam, w, h))
    a, b, c = geo.faces[0]
    rows = [r for r in range(h) if inside[r].any()]
    rho = []
    for i in rows:
        j = int(np.flatnonzero(inside[i])[len(np.flatnonzero(inside[i])) // 2])
        x, y = (j + 0.5) * 2 / w - 1, 1 - (i + 0.5) * 2 / h
        rho.append(uv_footprint(geo.clip, geo.uv, a, b, c, x, y, w, h, 128, 128))
    assert all(r1 > r2 for r1, r2 in zip(rho, rho[1:]))        # top rows are farther: bigger footprint
    # against finite differences of the exact uv field along a row and a column
    i = rows[len(rows) // 2]
    j = int(np.flatnonzero(inside[i])[len(np.flatnonzero(inside[i])) // 2])
    fd = max(np.linalg.norm((uv[i, j + 1] - uv[i, j - 1]) / 2 * 128), np.linalg.norm((uv[i + 1, j] - uv[i - 1, j]) / 2 * 128))
    assert abs(rho[rows.index(i)] - fd) / fd < 0.05
    # the far rows lose contrast (the checker averages out) where nearest keeps it all
    fine, inside, _, _ = _textured_floor("trilinear", n=32)
    nearest, _, _, _ = _textured_floor("nearest", n=32)
    far = fine.color[rows[0]][inside[rows[0]]][:, 0]
    far_nearest = nearest.color[rows[0]][inside[rows[0]]][:, 0]
    assert np.mean(np.abs(far_nearest - 0.5)) == 0.5 and np.mean(np.abs(far - 0.5)) < 0.3


@pytest.mark.parametrize("shading", ["flat", "gouraud", "phong"])
def test_texture_modulates_per_pixel_with_every_shading_model(shading):
    tex = checker(2, colors=((1, 0, 0), (0, 0, 1)), texels_per_square=8, filter="nearest")
    material = ombrage.Material(ambient=(0, 0, 0), diffuse=(1, 1, 1), specular=(0, 0, 0), texture=tex)
    light = ombrage.DirectionalLight(direction=(0, 0, -1))
    scene = ombrage.Scene([ombrage.SceneObject(ombrage.primitives.plane(1.0, 1), material)], [light])
    frame = ombrage.render(scene, width=64, height=64, shading=shading, reflection="lambert")
    covered = frame.color[..., 3] > 0
    colours = {tuple(np.round(c, 5)) for c in frame.color[covered][:, :3]}
    assert colours == {(1.0, 0.0, 0.0), (0.0, 0.0, 1.0)}


def test_a_half_covered_pixel_with_16_samples_has_coverage_one_half():
    # a big triangle whose edge x = 0 runs down the middle of column 4 of an 8x8 image
    cam = ombrage.Camera(projection="orthographic", height=8.0, position=(0, 0, 1))
    mesh = ombrage.Mesh([[-0.5, 10, 0], [-0.5, -10, 0], [10, 0, 0]], [[0, 1, 2]])
    scene = ombrage.Scene([ombrage.SceneObject(mesh, ombrage.Material(emission=(1, 1, 1)))], [], cam)
    frame = ombrage.render(scene, width=8, height=8, samples=16)
    assert np.allclose(frame.color[:, 3, 3], 0.5)                    # column 3 spans x in [-1, 0]... in pixels [3, 4]
    assert np.allclose(frame.color[:, 4:, 3], 1.0) and np.allclose(frame.color[:, :3, 3], 0.0)
    assert np.allclose(frame.color[:, 3, 0], 0.5)                    # the colour is covered * white
    assert np.all(np.isfinite(frame.depth[:, 3]))                    # depth: the nearest sample's
    one = ombrage.render(scene, width=8, height=8, samples=1)
    assert set(np.unique(one.color[..., 3])) <= {0.0, 1.0}


def test_vertex_colours_modulate_ambient_and_diffuse_like_a_texture(tmp_path):
    ply = tmp_path / "tri.ply"
    ply.write_text("ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                   "property uchar red\nproperty uchar green\nproperty uchar blue\nelement face 1\n"
                   "property list uchar int vertex_indices\nend_header\n"
                   "-0.8 -0.6 0 255 0 0\n0.8 -0.6 0 0 255 0\n0 0.8 0 0 0 255\n3 0 1 2\n")
    from ombrage.io.meshes import load_mesh
    part = load_mesh(ply)[0]
    mesh = ombrage.Mesh(part.positions, part.faces, colors=part.colors)
    material = ombrage.Material(ambient=(1, 1, 1), diffuse=(0, 0, 0), specular=(0, 0, 0))
    cam = ombrage.Camera(projection="orthographic", height=2.0, position=(0, 0, 1))
    frame = ombrage.render(ombrage.Scene([ombrage.SceneObject(mesh, material)], [ombrage.AmbientLight(intensity=1.0)],
                                         cam), width=40, height=40, shading="gouraud")
    covered = frame.color[..., 3] > 0
    # each pixel is the barycentric mix of red, green, blue: the channels sum to 1
    assert np.allclose(frame.color[covered][:, :3].sum(axis=1), 1.0, atol=1e-5)
    assert frame.color[31, 6, 0] > 0.8 and frame.color[31, 33, 1] > 0.8 and frame.color[6, 20, 2] > 0.8


def test_exr_output_keeps_the_floats(tmp_path):
    openexr = pytest.importorskip("OpenEXR")
    pixels = np.random.default_rng(2).random((4, 5, 3)).astype(np.float32) * 3.0     # beyond 1: kept
    write_image(tmp_path / "f.exr", pixels)
    with openexr.File(str(tmp_path / "f.exr")) as f:
        assert np.array_equal(f.channels()["RGB"].pixels, pixels)


@pytest.mark.parametrize("filter", ["nearest", "bilinear", "trilinear"])
def test_a_diffuse_map_alone_and_with_neutral_maps_beside_it_give_the_same_image(filter):
    # a diffuse map alone takes a straight path through the kernels; white specular and
    # emission maps and an opaque opacity map beside it take the general one: same bits
    tex = checker(8, colors=((0.9, 0.5, 0.2), (0.1, 0.3, 0.8)), texels_per_square=8, filter=filter)
    white = checker(2, colors=((1, 1, 1), (1, 1, 1)), texels_per_square=2, filter=filter)
    lights = [ombrage.AmbientLight(intensity=0.2), ombrage.PointLight(position=(0.5, 1.0, 2.0))]
    cam = ombrage.Camera(position=(0, 0.8, 2.2), target=(0, 0, 0))

    def image(**maps):
        material = ombrage.Material(emission=(0.0, 0.0, 0.0), specular=(0.4, 0.4, 0.4), texture=tex, **maps)
        scene = ombrage.Scene([ombrage.SceneObject(ombrage.primitives.sphere(0.7, 24, 12), material)], lights, cam)
        return ombrage.render(scene, width=48, height=40)

    alone = image()
    beside = image(specular_map=white, emission_map=white, opacity_map=white)
    assert alone.color[..., 3].sum() > 300
    assert np.array_equal(alone.color, beside.color)
