"""Raster grids computed by hand, the fill rule, clipping, and the raster kernels against
their pure-Python twins (tests/reference.py)."""

import numpy as np
import pytest
import reference as ref
from analytic import camera_rays, hit_plane

import ombrage
from ombrage.kernels import clipping as kclip
from ombrage.kernels import raster as kr
from ombrage.kernels.bundles import Bins, FragmentBuffers, Raster, ScreenVertices, TriangleSetup
from ombrage.pipeline import raster as pipeline_raster
from ombrage.pipeline.clipping import RasterInput, clip_faces, clip_planes
from ombrage.pipeline.raster import bin_triangles, rasterize, tile_grid


def screen_triangles(tris_xy, width, height):
    """Clip coordinates (w = 1) of triangles given in pixel coordinates (x right, y down)."""
    xy = np.asarray(tris_xy, dtype=np.float64).reshape(-1, 2)
    clip = np.zeros((len(xy), 4))
    clip[:, 0] = xy[:, 0] / width * 2 - 1
    clip[:, 1] = 1 - xy[:, 1] / height * 2
    clip[:, 3] = 1.0
    return clip, np.arange(len(xy), dtype=np.int32).reshape(-1, 3)


def coverage(tris_xy, width=8, height=8):
    """(H, W) int: how many of the triangles own each pixel (each rasterized alone)."""
    clip, tris = screen_triangles(tris_xy, width, height)
    count = np.zeros((height, width), int)
    for t in range(len(tris)):
        ri = RasterInput(clip, 1 / clip[:, 3], np.ones(len(clip)), tris[t:t + 1], np.zeros(1, bool),
                         np.empty(0, np.int32), np.empty((0, 3)), 1, len(clip))
        count += rasterize(ri, width, height, False, True).face >= 0
    return count


def grid(text):
    return np.array([[c == "#" for c in row.strip()] for row in text.strip().splitlines()], int)


def test_hand_computed_right_triangle():
    # vertices at pixel corners (1,1), (7,1), (1,7): centres with x, y > 1 and x + y < 8,
    # those on the hypotenuse x + y = 8 belong to the right edge: not drawn.
    expected = grid("""
        ........
        .#####..
        .####...
        .###....
        .##.....
        .#......
        ........
        ........""")
    assert np.array_equal(coverage([[(1, 1), (7, 1), (1, 7)]]), expected)
    assert np.array_equal(coverage([[(1, 1), (1, 7), (7, 1)]]), expected)     # either winding


def test_top_and_left_edges_through_pixel_centres_are_drawn_right_and_bottom_are_not():
    expected = grid("""
        ####....
        ###.....
        ##......
        #.......
        ........
        ........
        ........
        ........""")
    assert np.array_equal(coverage([[(0.5, 0.5), (4.5, 0.5), (0.5, 4.5)]]), expected)
    # the same square's other half: its bottom and right edges pass through centres too
    other = coverage([[(4.5, 0.5), (4.5, 4.5), (0.5, 4.5)]])
    assert other[4].sum() == 0 and other[:, 4].sum() == 0
    assert np.array_equal(coverage([[(0.5, 0.5), (4.5, 0.5), (0.5, 4.5)], [(4.5, 0.5), (4.5, 4.5), (0.5, 4.5)]])[:4, :4],
                          np.ones((4, 4), int))


def test_shared_edges_cover_every_pixel_exactly_once():
    rng = np.random.default_rng(3)
    # a jittered 6x6 grid of points over a 40x40 image, split into triangles
    n = 6
    pts = np.stack(np.meshgrid(np.linspace(0, 40, n), np.linspace(0, 40, n)), axis=-1)
    pts[1:-1, 1:-1] += rng.uniform(-2.5, 2.5, (n - 2, n - 2, 2))
    pts[1:-1, 1:-1] = np.round(pts[1:-1, 1:-1] * 2) / 2                     # many edges through centres
    tris = []
    for i in range(n - 1):
        for j in range(n - 1):
            a, b, c, d = pts[i, j], pts[i, j + 1], pts[i + 1, j], pts[i + 1, j + 1]
            tris += [[a, b, d], [a, d, c]]
    count = coverage(tris, 40, 40)
    assert np.all(count == 1), np.argwhere(count != 1)


def test_a_triangle_crossing_the_near_plane_renders_like_the_exact_plane():
    # an 80 x 80 floor under a camera 1 above it: it surrounds the camera, so it crosses
    # the near plane; the covered pixels and their depth are the exact ray-plane hits.
    floor = ombrage.SceneObject(ombrage.primitives.plane(80.0, 1), rotate=(-90, 0, 0))
    cam = ombrage.Camera(position=(0, 1, 0), target=(0, 1, -1), near=0.1, far=1000)
    frame = ombrage.render(ombrage.Scene([floor], [ombrage.AmbientLight()], cam), width=64, height=48)
    origins, dirs = camera_rays(cam, 64, 48)
    t, p = hit_plane(origins, dirs, np.zeros(3), np.array([0.0, 1.0, 0.0]))
    on = np.isfinite(t) & (np.abs(p[..., 0]) < 40) & (np.abs(p[..., 2]) < 40)
    drawn = frame.depth < np.inf
    assert drawn.sum() > 600
    assert (drawn != on).sum() <= 64                                       # only along the far edge
    both = drawn & on
    depth = np.einsum("...k,k", p - np.asarray(cam.position), cam.forward())
    # 1/depth is linear on screen; vertices snap to 1/256 pixel, so 1/depth may be off by
    # at most its change over 1/256 of a pixel
    with np.errstate(divide="ignore"):
        slope = np.nanmax(np.abs(np.diff(np.where(on, 1 / depth, np.nan), axis=0)))
    assert np.abs(1 / frame.depth[both] - 1 / depth[both]).max() <= slope / 256


def test_a_triangle_behind_the_camera_vanishes_and_one_partly_behind_is_cut():
    mesh = ombrage.Mesh([[-1, -1, 3], [1, -1, 3], [0, 1, 3]], [[0, 1, 2]])     # behind the eye at z = 2.5
    frame = ombrage.render(ombrage.Scene([ombrage.SceneObject(mesh)], [ombrage.AmbientLight()]), width=32, height=32)
    assert np.all(frame.depth == np.inf)
    clip = np.array([[0, 0, 0, 1.0], [0.5, 0, 0, 1.0], [0, 0.5, 0, -1.0]])     # one vertex with w < 0
    pieces, source = kclip.clip_triangles(np.concatenate([clip[None], np.zeros((1, 3, 4))], axis=2),
                                          clip_planes(32, 32))
    assert len(pieces) >= 1 and np.all(pieces[:, :, 3] > 0)


def test_orthographic_and_perspective_hand_grids():
    # an orthographic camera 8 units tall over an 8x8 image: one world unit per pixel
    cam = ombrage.Camera(projection="orthographic", height=8.0, position=(0, 0, 1))
    mesh = ombrage.Mesh([[-3, 3, 0], [-3, -3, 0], [3, 3, 0]], [[0, 1, 2]])     # pixels (1,1), (1,7), (7,1)
    frame = ombrage.render(ombrage.Scene([ombrage.SceneObject(mesh)], [ombrage.AmbientLight()], cam), width=8, height=8)
    assert np.array_equal(frame.depth < np.inf, coverage([[(1, 1), (1, 7), (7, 1)]]) == 1)
    # perspective: a triangle at z = 0 seen from z = 1 with fov 90: [-1, 1] fills the image
    cam = ombrage.Camera(position=(0, 0, 1), fov_y=90.0)
    mesh = ombrage.Mesh([[-0.75, 0.75, 0], [-0.75, -0.75, 0], [0.75, 0.75, 0]], [[0, 1, 2]])
    frame = ombrage.render(ombrage.Scene([ombrage.SceneObject(mesh)], [ombrage.AmbientLight()], cam), width=8, height=8)
    assert np.array_equal(frame.depth < np.inf, coverage([[(1, 1), (1, 7), (7, 1)]]) == 1)
    assert np.allclose(frame.depth[frame.depth < np.inf], 1.0)


# --- kernels against their twins ----------------------------------------------------
def random_clip(rng, n_tris, width, height, spread=1.3):
    clip = np.zeros((n_tris * 3, 4))
    clip[:, :2] = rng.uniform(-spread, spread, (n_tris * 3, 2))
    clip[:, 2] = rng.uniform(-1, 1, n_tris * 3)
    clip[:, 3] = rng.uniform(0.5, 2.0, n_tris * 3)
    clip[:, :3] *= clip[:, 3:4]
    return clip, np.arange(n_tris * 3, dtype=np.int32).reshape(-1, 3)


def kernel_raster(ri: RasterInput, width, height, cull=False, perspective_correct=True):
    """The kernels one by one: setup, binning, tile rasterization -> Fragments arrays."""
    t = len(ri.tris)
    setup = TriangleSetup(edges=np.empty((t, 3, 3), np.int64), bias=np.empty((t, 3), np.int64),
                          inv_area2=np.empty(t, np.float64), zplane=np.empty((t, 3)), bbox=np.empty((t, 4), np.int32))
    screen = ScreenVertices(xy=np.empty((len(ri.clip), 2), np.int64), z=np.empty(len(ri.clip)))
    kr.snap_vertices(0, len(ri.clip), ri.clip, width, height, screen)
    kr.setup_triangles(0, t, screen, ri.tris, ri.skip, width, height, cull, setup)
    tiles_x, tiles_y = tile_grid(width, height)
    start, items = bin_triangles(setup.bbox, tiles_x, tiles_y)
    raster = Raster(triangles=ri.triangles(), setup=setup,
                    bins=Bins(start=start, items=items, tiles_x=tiles_x, order=np.arange(len(start) - 1)))
    out = FragmentBuffers(face=np.empty((height, width), np.int32), bary=np.empty((height, width, 3), np.float32),
                          depth=np.empty((height, width), np.float32), zndc=np.empty((height, width), np.float32))
    kr.rasterize_tiles(0, len(start) - 1, raster, perspective_correct, out)
    return out.face, out.bary, out.depth


def twin_raster(ri: RasterInput, width, height, cull=False, perspective_correct=True):
    tri, _ = ref.rasterize(ri.clip, ri.tris, ri.skip, width, height, cull)
    return ref.resolve(tri, ri.clip, ri.tris, ri.view_depth, ri.n_faces, ri.parent, ri.piece_bary,
                       ri.n_vertices, perspective_correct)


@pytest.mark.parametrize("cull", [False, True])
def test_setup_bin_and_rasterize_match_the_python_twin(cull):
    rng = np.random.default_rng(7)
    width, height = kr.TILE + 45, kr.TILE // 2 + 37     # 2 x 2 tiles, neither side a multiple of TILE
    clip, tris = random_clip(rng, 40, width, height)
    ri = RasterInput(clip, 1 / clip[:, 3], clip[:, 3].copy(), tris, rng.random(len(tris)) < 0.1,
                     np.empty(0, np.int32), np.empty((0, 3)), len(tris), len(clip))
    face, bary, depth = kernel_raster(ri, width, height, cull)
    ref_face, ref_bary, ref_depth = twin_raster(ri, width, height, cull)
    assert np.array_equal(face, ref_face)
    assert (face >= 0).sum() > 300
    assert np.allclose(bary, ref_bary, atol=1e-6)
    assert np.allclose(depth, ref_depth, rtol=1e-6)


def test_resolve_matches_the_python_twin_with_clipped_pieces():
    rng = np.random.default_rng(11)
    width, height = kr.TILE + 24, 20                 # two tiles side by side
    clip, faces = random_clip(rng, 12, width, height)
    clip[0, 3] = -0.5                                # makes face 0 cross the near plane
    ri = clip_faces(clip, clip[:, 3].copy(), faces, clip_planes(width, height))
    assert ri.skip[0] and len(ri.tris) > len(faces)
    for correct in (True, False):
        face, bary, depth = kernel_raster(ri, width, height, perspective_correct=correct)
        rf, rb, rd = twin_raster(ri, width, height, perspective_correct=correct)
        assert np.array_equal(face, rf) and (face == 0).sum() > 0
        assert np.allclose(bary, rb, atol=1e-6)
        assert np.allclose(depth[face >= 0], rd[face >= 0], rtol=1e-6)


def test_classify_and_clip_match_the_python_twin():
    rng = np.random.default_rng(5)
    clip = rng.uniform(-3, 3, (60, 4))
    clip[:, 3] = rng.uniform(-1, 3, 60)
    tris = np.arange(60, dtype=np.int32).reshape(-1, 3)
    planes = clip_planes(64, 64)
    planes[2:, 3] = 1.2                               # a tight guard band so that every plane cuts
    code = np.empty(len(tris), np.uint8)
    codes = np.empty(len(clip), np.uint8)
    kclip.outcodes(0, len(clip), clip, planes, codes)
    kclip.classify(0, len(tris), codes, tris, code)
    assert np.array_equal(code, ref.classify(clip, tris, planes))
    verts = np.concatenate([clip[tris], rng.random((len(tris), 3, 4))], axis=2)
    pieces, source = kclip.clip_triangles(verts, planes)
    ref_pieces, ref_source = ref.clip_triangles(verts, planes)
    assert np.array_equal(source, ref_source)
    assert np.allclose(pieces, ref_pieces, atol=1e-12)
    d = np.einsum("mkc,pc->mkp", pieces[:, :, :4], planes)
    assert np.all(d > -1e-9)                           # every piece inside every plane


def test_prepare_reuses_a_named_thread_buffer_and_gives_the_same_setup():
    from ombrage.pipeline.raster import prepare
    clip, tris = screen_triangles([(1, 1), (7, 1), (1, 7), (6, 6), (2, 7), (7, 3)], 8, 8)
    ri = RasterInput(clip, 1 / clip[:, 3], np.ones(len(clip)), tris, np.zeros(len(tris), bool),
                     np.empty(0, np.int32), np.empty((0, 3)), len(tris), len(clip))
    fresh = prepare(ri, 8, 8, False, None)
    a = prepare(ri, 8, 8, False, None, kept="t")
    for x, y in zip(fresh.setup, a.setup):
        np.testing.assert_array_equal(x, y)
    np.testing.assert_array_equal(fresh.bins.items, a.bins.items)
    b = prepare(ri, 8, 8, False, None, kept="t")
    assert np.shares_memory(a.setup.edges, b.setup.edges) and not np.shares_memory(fresh.setup.edges, b.setup.edges)
    c = prepare(ri, 8, 8, False, None, kept="other")
    assert not np.shares_memory(c.setup.edges, b.setup.edges)
    one = RasterInput(ri.clip, ri.inv_w, ri.view_depth, tris[:1], np.zeros(1, bool), ri.parent, ri.piece_bary, 1,
                      len(clip))
    d = prepare(one, 8, 8, False, None, kept="t")           # fewer triangles: a view of the same memory
    assert d.setup.edges.shape == (1, 3, 3) and np.shares_memory(d.setup.edges, b.setup.edges)


def test_scratch_fragments_reuse_the_largest_frame_memory_and_plain_ones_are_fresh():
    # the renderer rasterizes into the thread's kept arrays (no page faults every frame);
    # a caller of rasterize() gets arrays of its own, and the depth is always fresh
    from ombrage.pipeline import raster as pipeline_raster
    pipeline_raster._kept.__dict__.clear()              # this thread's buffers, as in a fresh process
    clip, tris = screen_triangles([(1, 1), (7, 1), (1, 7)], 8, 8)
    ri = RasterInput(clip, 1 / clip[:, 3], np.ones(len(clip)), tris, np.zeros(1, bool),
                     np.empty(0, np.int32), np.empty((0, 3)), 1, len(clip))
    a, b = rasterize(ri, 8, 8, False, True, scratch=True), rasterize(ri, 8, 8, False, True, scratch=True)
    assert all(np.shares_memory(x, y) for x, y in ((a.face, b.face), (a.bary, b.bary), (a.zndc, b.zndc)))
    assert not np.shares_memory(a.depth, b.depth)
    c, d = rasterize(ri, 8, 8, False, True), rasterize(ri, 8, 8, False, True)
    assert not np.shares_memory(c.face, d.face) and not np.shares_memory(c.face, a.face)
    assert np.array_equal(c.face, a.face)
    e = rasterize(ri, 8, 6, False, True, scratch=True)                 # a smaller frame: the same memory
    assert e.face.shape == (6, 8) and np.shares_memory(e.face, a.face) and np.shares_memory(e.bary, a.bary)
    np.testing.assert_array_equal(e.face, rasterize(ri, 8, 6, False, True).face)
    g = rasterize(ri, 10, 10, False, True, scratch=True)               # a larger one: grown, then shared
    assert not np.shares_memory(g.face, a.face)
    assert np.shares_memory(rasterize(ri, 8, 8, False, True, scratch=True).face, g.face)
    # two frames in turn give the images each gives alone
    scene = ombrage.Scene([ombrage.SceneObject(ombrage.primitives.sphere(0.5, 16, 8))],
                          lights=[ombrage.PointLight(position=(1.0, 1.0, 2.0))],
                          render=ombrage.RenderSettings(width=24, height=20))
    scene.frame_objects()
    first = ombrage.render(scene, aovs=("normal",))
    other = ombrage.render(scene, width=24, height=20, shading="flat")
    small = ombrage.render(scene, width=12, height=10)              # in the larger frame's memory
    again = ombrage.render(scene, aovs=("normal",))
    assert np.array_equal(small.color, ombrage.render(scene, width=12, height=10).color)
    assert np.array_equal(first.color, again.color) and np.array_equal(first.depth, again.depth)
    assert np.array_equal(first.aovs["normal"], again.aovs["normal"]) and not np.array_equal(first.color, other.color)


@pytest.mark.parametrize("chunks", [1, 2, 3, 16])
def test_tile_lists_ascend_and_are_the_same_in_any_number_of_chunks(monkeypatch, chunks):
    # the binning counts, then writes, chunk by chunk on the threads: each tile's list must
    # still be every triangle whose box touches it, in increasing order
    rng = np.random.default_rng(chunks)
    tiles_x, tiles_y = 5, 3
    lo = rng.integers(0, [tiles_y * kr.TILE, tiles_x * kr.TILE], (500, 2))
    size = rng.integers(-3, 90, (500, 2))                   # some boxes empty (size < 0)
    bbox = np.stack([lo[:, 0], np.minimum(lo[:, 0] + size[:, 0], tiles_y * kr.TILE - 1),
                     lo[:, 1], np.minimum(lo[:, 1] + size[:, 1], tiles_x * kr.TILE - 1)], axis=1).astype(np.int32)
    monkeypatch.setattr(pipeline_raster, "chunk_count", lambda n, grain=1: chunks)
    start, items = bin_triangles(bbox, tiles_x, tiles_y)
    for k in range(tiles_x * tiles_y):
        ty, tx = divmod(k, tiles_x)
        touch = ((bbox[:, 0] // kr.TILE <= ty) & (ty <= bbox[:, 1] // kr.TILE) & (bbox[:, 2] // kr.TILE <= tx)
                 & (tx <= bbox[:, 3] // kr.TILE) & (bbox[:, 1] >= bbox[:, 0]) & (bbox[:, 3] >= bbox[:, 2]))
        assert items[start[k]:start[k + 1]].tolist() == np.flatnonzero(touch).tolist()
