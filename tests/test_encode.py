"""8-bit images: kernels/encode.py against its twin (tests/reference.py), Frame.image, and
8-bit PNGs unchanged by the kernel (the bytes of the float32 numpy path it replaced)."""

import numpy as np
import pytest
import reference as ref
from PIL import Image

import ombrage
from ombrage import primitives
from ombrage.io.images import srgb8_table, to_bytes, write_image
from ombrage.kernels.encode import BUCKETS

SPECIAL = np.array([np.nan, np.inf, -np.inf, -0.0, 0.0, 1.0, np.nextafter(np.float32(1), np.float32(2)), -1e-30,
                    2.0, 0.5, 1e-30, 0.0031308, 0.04045, 1.0 / 255, 0.5 / 255, 254.5 / 255], np.float32)


def random_pixels(rng, height, width, channels):
    """Values in [-0.1, 1.1] with the special values spread over the first row."""
    x = rng.uniform(-0.1, 1.1, (height, width, channels)).astype(np.float32)
    x[0, :len(SPECIAL) // channels + 1] = np.resize(SPECIAL, (len(SPECIAL) // channels + 1, channels))
    return x


@pytest.mark.parametrize("encoding", ["linear", "srgb"])
@pytest.mark.parametrize("channels", [1, 2, 3, 4])
def test_bytes_match_the_twin_for_every_channel_count(encoding, channels):
    x = random_pixels(np.random.default_rng(channels), 37, 53, channels)
    assert np.array_equal(to_bytes(x, encoding), ref.image_bytes(x, encoding))
    if channels == 4:
        assert np.array_equal(to_bytes(x, encoding, 3), ref.image_bytes(x[..., :3], encoding))



@pytest.mark.parametrize("encoding", ["linear", "srgb"])
def test_straight_colour_matches_the_twin_to_the_last_rounding(encoding):
    """Frame.image(alpha=True) of random colours and alphas (0, 1 and tiny ones among them):
    enough values (786k) that a change of one rounding in the float32 arithmetic of
    (c - (1 - a) background) / a would change some bytes."""
    rng = np.random.default_rng(7)
    color = rng.random((512, 512, 4), dtype=np.float32)
    color[:8, :, 3] = np.resize(np.array([0.0, 1.0, 1e-30, 1e-7, np.nan, 0.5], np.float32), (8, 512))
    frame = ombrage.Frame(color, np.zeros((512, 512), np.float32), encoding=encoding, background=(0.3, 0.0, 0.8))
    assert np.array_equal(frame.image(alpha=True), ref.image_bytes(ref.straight_rgba(color, frame.background),
                                                                   encoding))

def test_srgb_bytes_match_the_twin_on_every_float_near_every_step():
    """The table's steps are where the byte changes: every float32 within 300 of one, all
    the bucket edges, and every 1009th float32 of [0, 1]."""
    table = srgb8_table()
    one = int(np.float32(1).view(np.uint32))
    steps = table.step_at[table.step_at <= 1].view(np.uint32).astype(np.int64)
    edges = (np.arange(BUCKETS + 1, dtype=np.float32) / BUCKETS).view(np.uint32).astype(np.int64)
    near = (np.concatenate([steps, edges])[:, None] + np.arange(-300, 301)).ravel()
    bits = np.unique(np.concatenate([near[(near >= 0) & (near <= one)], np.arange(0, one + 1, 1009)]))
    x = bits.astype(np.uint32).view(np.float32).reshape(-1, 1, 1)
    assert len(np.unique(table.step_at[table.step_at <= 1])) == 255       # every byte 1..255 has its step
    assert np.array_equal(to_bytes(x, "srgb"), ref.image_bytes(x, "srgb"))


def frames():
    """Rendered frames with coverage 0, partial (transparent) and full, over a coloured background."""
    glass = ombrage.Material(diffuse=(0.2, 0.6, 0.9), opacity=0.4)
    objects = [ombrage.SceneObject(primitives.sphere(0.5, 32, 17), ombrage.Material(diffuse=(0.9, 0.5, 0.2),
                                   specular=(0.6, 0.6, 0.6), shininess=20)),
               ombrage.SceneObject(primitives.torus(0.45, 0.12, 32, 16), glass, translate=(0.2, 0.1, 0.4))]
    lights = [ombrage.AmbientLight(intensity=0.2), ombrage.PointLight(position=(2, 2, 2), intensity=1.5)]
    for shading, background in (("phong", (0.0, 0.0, 0.0)), ("gouraud", (0.25, 0.5, 0.75))):
        scene = ombrage.Scene(objects, lights, render=ombrage.RenderSettings(width=80, height=60, shading=shading,
                                                                             background=background))
        scene.frame_objects(margin=0.9)
        yield ombrage.render(scene)


@pytest.mark.parametrize("encoding", ["linear", "srgb"])
def test_frame_image_is_the_twin_of_the_frame_and_of_rgba(encoding):
    for frame in frames():
        a = frame.color[..., 3]
        assert a.min() == 0 and a.max() == 1 and np.any((a > 0) & (a < 1))      # empty, transparent, opaque
        rgb, rgba = frame.image(encoding), frame.image(encoding, alpha=True)
        assert rgb.dtype == np.uint8 and rgb.shape == frame.color.shape[:2] + (3,) and rgba.shape[2] == 4
        assert np.array_equal(rgb, ref.image_bytes(frame.color[..., :3], encoding))
        assert np.array_equal(rgba, ref.image_bytes(ref.straight_rgba(frame.color, frame.background), encoding))
        assert np.array_equal(rgba, ref.image_bytes(frame.rgba(), encoding))
        assert np.array_equal(frame.image(encoding, threads=1), frame.image(encoding, threads=2))
    assert np.array_equal(frame.image(), frame.image(frame.encoding))


def _png_before(path, pixels, encoding):
    """The 8-bit PNG that write_image wrote before kernels/encode.py (Pillow, from the twin)."""
    q = ref.image_bytes(pixels, encoding)
    Image.fromarray(q[..., 0] if q.shape[2] == 1 else q).save(path, format="PNG")


@pytest.mark.parametrize("encoding", ["linear", "srgb"])
def test_8_bit_pngs_are_the_bytes_of_before(tmp_path, encoding):
    for k, frame in enumerate(frames()):
        for alpha in (False, True):
            frame.save(tmp_path / "new.png", encoding=encoding, alpha=alpha)
            _png_before(tmp_path / "old.png", frame.rgba() if alpha else frame.color[..., :3], encoding)
            assert (tmp_path / "new.png").read_bytes() == (tmp_path / "old.png").read_bytes(), (k, alpha)
            assert np.array_equal(np.asarray(Image.open(tmp_path / "new.png")), frame.image(encoding, alpha))
    ramp = np.linspace(-0.2, 1.2, 48 * 5, dtype=np.float32).reshape(48, 5)
    write_image(tmp_path / "grey.png", ramp, encoding)   # (H, W): one grey channel (before, srgb encoded 3 columns)
    _png_before(tmp_path / "old.png", ramp[..., None], encoding)
    assert (tmp_path / "grey.png").read_bytes() == (tmp_path / "old.png").read_bytes()


def test_impossible_channel_counts_are_refused():
    x = np.zeros((2, 2, 3), np.float32)
    with pytest.raises(ValueError, match="cannot make 4 channels of 3"):
        to_bytes(x, channels=4)
    with pytest.raises(ValueError, match="with a background"):
        to_bytes(x, background=(0, 0, 0))


@pytest.mark.parametrize("encoding", ["linear", "srgb"])
def test_the_image_an_opaque_frame_writes_with_its_colour_is_the_twin(encoding):
    # an opaque frame's 8-bit image is written by the kernel with the colour (Frame.image8);
    # over a black background the colour and the image are made as zeros and the pixels no
    # surface covers are not written at all: they must still be the background
    sphere = ombrage.SceneObject(primitives.sphere(0.5, 32, 17), ombrage.Material(diffuse=(0.9, 0.5, 0.2),
                                 specular=(0.6, 0.6, 0.6), shininess=20))
    lights = [ombrage.AmbientLight(intensity=0.2), ombrage.PointLight(position=(2, 2, 2), intensity=1.5)]
    for background in ((1.0, 1.0, 1.0), (0.0, 0.0, 0.0), (0.25, 0.5, 0.75), (0.0, 0.0, 0.0)):
        settings = ombrage.RenderSettings(width=200, height=150, background=background, encoding=encoding)
        scene = ombrage.Scene([sphere], lights, render=settings)
        scene.frame_objects(margin=0.6)
        frame = ombrage.render(scene)
        assert frame.image8 is not None
        empty = frame.color[..., 3] == 0
        assert 0.2 < empty.mean() < 0.9
        assert np.array_equal(frame.color[empty], np.broadcast_to(np.float32((*background, 0.0)), (empty.sum(), 4)))
        assert np.isinf(frame.depth[empty]).all() and np.isfinite(frame.depth[~empty]).all()
        assert np.array_equal(frame.image(), ref.image_bytes(frame.color[..., :3], encoding))
