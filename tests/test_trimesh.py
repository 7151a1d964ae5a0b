"""trimesh in (SceneObject(mesh=trimesh.Trimesh), Scene.from_trimesh) and Jupyter out
(Frame._repr_png_, Frame.to_pil, Scene._repr_png_)."""

import io
import warnings

import numpy as np
import trimesh
from PIL import Image

import ombrage
from ombrage.io.meshes import load_mesh


def _same_mesh(a: ombrage.Mesh, b: ombrage.Mesh) -> None:
    assert np.array_equal(a.positions, b.positions) and np.array_equal(a.faces, b.faces)
    for key in ("normals", "uvs", "colors"):
        x, y = getattr(a, key), getattr(b, key)
        assert (x is None) == (y is None), key
        if x is not None:
            assert np.allclose(x, y, atol=1e-6), key


def _from_file(path) -> ombrage.Mesh:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        part = load_mesh(path)[0]
    return ombrage.Mesh(part.positions, part.faces, part.normals, part.uvs, part.colors)


def _render(obj, **kw):
    scene = ombrage.Scene([obj], ombrage.Scene.default_lights(), ombrage.Camera(position=(0.3, 0.5, 3.0)))
    return ombrage.render(scene, width=48, height=36, **kw).color


def test_a_trimesh_mesh_equals_the_same_mesh_from_a_file(tmp_path):
    mesh = trimesh.creation.icosphere(subdivisions=2)
    mesh.vertices = mesh.vertices.astype(np.float32).astype(np.float64)     # a PLY holds float32
    mesh.visual.vertex_colors = np.random.default_rng(1).integers(0, 256, (len(mesh.vertices), 4), dtype=np.uint8)
    path = tmp_path / "s.ply"
    path.write_bytes(mesh.export(file_type="ply", encoding="binary"))
    obj = ombrage.SceneObject(mesh=mesh)
    assert isinstance(obj.mesh, ombrage.Mesh) and obj.mesh.normals is None         # trimesh's own not taken
    _same_mesh(obj.mesh, _from_file(path))
    assert np.array_equal(_render(obj), _render(ombrage.SceneObject(_from_file(path))))


def test_a_textured_trimesh_mesh_equals_its_obj_file(tmp_path):
    """UVs (trimesh's convention is ombrage's), the texture image and the material come in:
    the mesh renders the very image of the OBJ + MTL + PNG that trimesh writes of it."""
    image = Image.fromarray(np.random.default_rng(2).integers(0, 256, (8, 8, 3), dtype=np.uint8))
    box = trimesh.creation.box()
    uv = np.random.default_rng(3).integers(0, 257, (len(box.vertices), 2)) / 256     # exact in the OBJ's digits
    box.visual = trimesh.visual.TextureVisuals(uv=uv, image=image)
    obj = ombrage.SceneObject(mesh=box)
    assert np.array_equal(obj.material.texture.data[..., :3], np.asarray(image, np.float32) / 255)
    assert obj.mesh.uvs is not None and np.array_equal(obj.mesh.uvs, uv)
    box.export(tmp_path / "b.obj")                                   # b.obj, material.mtl, material_0.png
    scene_file = tmp_path / "s.toml"
    scene_file.write_text('[[objects]]\nmesh = "b.obj"\nfit = false\n')
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        from_file = ombrage.load_scene(scene_file).objects[0]
    _same_mesh(obj.mesh, from_file.mesh)
    assert from_file.material.texture is not None
    a, b = _render(obj), _render(from_file)
    assert np.array_equal(a, b) and len(np.unique(a[..., :3].reshape(-1, 3), axis=0)) > 20   # texels seen


def test_an_explicit_material_wins_and_the_mesh_keeps_its_arrays():
    mesh = trimesh.creation.box()
    obj = ombrage.SceneObject(mesh=mesh, material=ombrage.Material(diffuse=(1, 0, 0)))
    assert obj.material.diffuse == (1, 0, 0)
    assert np.array_equal(obj.mesh.positions, mesh.vertices) and np.array_equal(obj.mesh.faces, mesh.faces)


def test_scene_from_trimesh_places_each_node_by_its_transform():
    sphere, box = trimesh.creation.icosphere(1), trimesh.creation.box()
    source = trimesh.Scene()
    m = trimesh.transformations.rotation_matrix(0.7, [0, 1, 0])
    m[:3, 3] = [2, 0, 0]
    parent = trimesh.transformations.rotation_matrix(-0.4, [1, 0, 0]) @ np.diag([2.0, 2.0, 2.0, 1.0])
    parent[:3, 3] = [0, 1, 0]
    source.graph.update(frame_to="table", frame_from=source.graph.base_frame, matrix=parent)
    sphere.visual.vertex_colors = np.random.default_rng(4).integers(0, 256, (len(sphere.vertices), 4), np.uint8)
    source.add_geometry(sphere, node_name="ball", parent_node_name="table", transform=m)   # nested
    source.add_geometry(box, node_name="crate")
    scene = ombrage.Scene.from_trimesh(source)
    by_name = {o.name: o for o in scene.objects}
    assert set(by_name) == {"ball", "crate"}
    world = parent @ m                                               # composed down the graph
    assert np.allclose(by_name["ball"].mesh.positions, sphere.vertices @ world[:3, :3].T + world[:3, 3])
    assert np.array_equal(by_name["ball"].mesh.colors, sphere.visual.vertex_colors[:, :3] / 255.0)
    assert np.array_equal(by_name["crate"].mesh.positions, box.vertices)
    assert len(scene.lights) == 2 and ombrage.render(scene, width=32, height=24).color[..., 3].max() == 1.0
    single = ombrage.Scene.from_trimesh(sphere, lights=[ombrage.AmbientLight(intensity=1.0)])
    assert len(single.objects) == 1 and isinstance(single.lights[0], ombrage.AmbientLight)


def test_repr_png_decodes_to_the_frames_8_bit_image():
    scene = ombrage.Scene([ombrage.SceneObject(ombrage.primitives.sphere(0.5))])
    frame = ombrage.render(scene, width=40, height=30)
    png = frame._repr_png_()
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    assert np.array_equal(np.asarray(Image.open(io.BytesIO(png))), frame.image())
    assert np.array_equal(np.asarray(frame.to_pil()), frame.image())
    assert frame.to_pil(alpha=True).mode == "RGBA"
    assert Image.open(io.BytesIO(scene._repr_png_())).size == (320, 240)
