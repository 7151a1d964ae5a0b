"""glTF scenes in (io/gltf.py, load_scene): glTF files built here by hand, node by node,
render the very same image (bit for bit) as the equivalent scene file written by hand;
the material rule, the hierarchy and bad files are checked on their own."""

import base64
import io
import json
import warnings

import numpy as np
import pytest
from PIL import Image

import ombrage
from ombrage.cli import main
from ombrage.errors import MeshError, SceneError
from ombrage.io.gltf import shininess_of, specular_of
from ombrage.io.meshes import load_mesh

DOWN = [1, 0, 0, 0, 0, 0, -1, 0, 0, 1, 0, 0, 0, 0, 0, 1]     # a node matrix whose -Z points down (-Y), +Y to -Z


def down_at(x, y, z):
    return DOWN[:12] + [x, y, z, 1]


class Gltf:
    """A glTF document built by hand, its one buffer a data: URI (or a GLB's binary chunk)."""

    def __init__(self):
        self.blob = bytearray()
        self.doc = {"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": []}], "nodes": [], "meshes": [],
                    "accessors": [], "bufferViews": [], "materials": []}

    def view(self, data: bytes) -> int:
        self.blob += bytes(-len(self.blob) % 4)
        self.doc["bufferViews"].append({"buffer": 0, "byteOffset": len(self.blob), "byteLength": len(data)})
        self.blob += data
        return len(self.doc["bufferViews"]) - 1

    def accessor(self, values, dtype, kind, component, normalized=False) -> int:
        data = np.ascontiguousarray(values, dtype)
        item = {"bufferView": self.view(data.tobytes()), "componentType": component, "count": len(data), "type": kind}
        if normalized:
            item["normalized"] = True
        self.doc["accessors"].append(item)
        return len(self.doc["accessors"]) - 1

    def mesh(self, positions, indices=None, normals=None, uvs=None, colors=None, material=None, mode=None) -> int:
        attributes = {"POSITION": self.accessor(positions, "<f4", "VEC3", 5126)}
        if normals is not None:
            attributes["NORMAL"] = self.accessor(normals, "<f4", "VEC3", 5126)
        if uvs is not None:
            attributes["TEXCOORD_0"] = self.accessor(uvs, "<f4", "VEC2", 5126)
        if colors is not None:
            attributes["COLOR_0"] = self.accessor(colors, "u1", "VEC4", 5121, normalized=True)
        prim = {"attributes": attributes}
        if indices is not None:
            prim["indices"] = self.accessor(np.ravel(indices), "<u2", "SCALAR", 5123)
        if material is not None:
            prim["material"] = material
        if mode is not None:
            prim["mode"] = mode
        self.doc["meshes"].append({"primitives": [prim]})
        return len(self.doc["meshes"]) - 1

    def node(self, root=True, **node) -> int:
        self.doc["nodes"].append(node)
        index = len(self.doc["nodes"]) - 1
        if root:
            self.doc["scenes"][0]["nodes"].append(index)
        return index

    def light(self, **light) -> int:
        self.doc.setdefault("extensionsUsed", []).append("KHR_lights_punctual")
        lights = self.doc.setdefault("extensions", {}).setdefault("KHR_lights_punctual", {"lights": []})["lights"]
        lights.append(light)
        return len(lights) - 1

    def material(self, **material) -> int:
        self.doc["materials"].append(material)
        return len(self.doc["materials"]) - 1

    def write(self, path):
        doc = dict(self.doc, buffers=[{"byteLength": len(self.blob), "uri": "data:application/octet-stream;base64,"
                                       + base64.b64encode(bytes(self.blob)).decode()}])
        path.write_text(json.dumps(doc))
        return path


def obj_file(path, positions, faces, normals=None, uvs=None):
    """An OBJ of exactly these numbers (float32 values written as their float64 repr)."""
    lines = [f"v {' '.join(repr(float(x)) for x in p)}" for p in np.asarray(positions, np.float32)]
    lines += [f"vn {' '.join(repr(float(x)) for x in n)}" for n in np.asarray(normals if normals is not None else [],
                                                                            np.float32).reshape(-1, 3)]
    lines += [f"vt {' '.join(repr(float(x)) for x in t)}" for t in np.asarray(uvs if uvs is not None else [],
                                                                            np.float64).reshape(-1, 2)]
    for face in np.asarray(faces) + 1:
        if uvs is not None:
            lines.append("f " + " ".join(f"{k}/{k}" for k in face))
        elif normals is not None:
            lines.append("f " + " ".join(f"{k}//{k}" for k in face))
        else:
            lines.append("f " + " ".join(map(str, face)))
    path.write_text("\n".join(lines) + "\n")
    return path


QUAD = np.array([[-0.5, -0.5, 0], [0.5, -0.5, 0], [0.5, 0.5, 0], [-0.5, 0.5, 0]], np.float32)   # facing +Z
QUAD_FACES = np.array([[0, 1, 2], [0, 2, 3]])
FLOOR = np.array([[-2, 0, 2], [2, 0, 2], [2, 0, -2], [-2, 0, -2]], np.float32)              # facing +Y
UP_NORMALS = np.tile(np.float32([0, 1, 0]), (4, 1))


def render_both(gltf_path, toml_path, **size):
    size = size or {"width": 80, "height": 60}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        a = ombrage.render(ombrage.load_scene(gltf_path), **size)
        b = ombrage.render(ombrage.load_scene(toml_path), **size)
    assert a.color[..., :3].max() > 0.05, "nothing lit: the comparison would prove nothing"
    return a.color, b.color


def rule(roughness, metallic=0.0, base=(1.0, 1.0, 1.0)):
    """The specular and shininess docs/gltf.md's rule gives (the formula, written again)."""
    f0 = ((1.5 - 1) / (1.5 + 1)) ** 2
    spec = [(f0 * (1 - metallic) + b * metallic) * (1 - roughness) ** 2 for b in base]
    return spec, min(2 / roughness ** 4 - 2, 1024.0)


def test_nested_nodes_camera_and_point_light_render_as_the_scene_file(tmp_path):
    g = Gltf()
    mat = g.material(pbrMetallicRoughness={"baseColorFactor": [0.8, 0.4, 0.2, 1.0], "metallicFactor": 0.0,
                                           "roughnessFactor": 0.5})
    quad = g.mesh(QUAD, QUAD_FACES, material=mat)
    child = g.node(root=False, name="child", mesh=quad, translation=[0, 0.25, 0])
    light = g.light(type="point", color=[1.0, 0.9, 0.8], intensity=3.0)
    lamp = g.node(root=False, name="lamp", translation=[0, 0, 1], extensions={"KHR_lights_punctual": {"light": light}})
    inner = g.node(root=False, mesh=quad, matrix=[0.5, 0, 0, 0, 0, 0.5, 0, 0, 0, 0, 0.5, 0, -0.5, -0.5, 0.25, 1])
    g.node(name="table", translation=[0.25, 0, 0], scale=[2, 2, 2], children=[child, lamp, inner])
    g.doc["cameras"] = [{"type": "perspective", "perspective": {"yfov": 0.7, "znear": 0.5, "zfar": 50.0}}]
    g.node(camera=0, translation=[0, 0, 6])
    g.write(tmp_path / "s.gltf")
    obj_file(tmp_path / "quad.obj", QUAD, QUAD_FACES)
    spec, n = rule(0.5)
    material = (f"ambient = [0.8, 0.4, 0.2]\ndiffuse = [0.8, 0.4, 0.2]\nspecular = {spec}\nshininess = {n!r}\n"
                'alpha_mode = "opaque"\n')
    (tmp_path / "s.toml").write_text(
        f"[camera]\nposition = [0.0, 0.0, 6.0]\ntarget = [0.0, 0.0, 5.0]\nfov_y = {float(np.degrees(0.7))!r}\n"
        "near = 0.5\nfar = 50.0\n"
        "[[lights]]\ntype = \"point\"\ncolor = [1.0, 0.9, 0.8]\nintensity = 3.0\nposition = [0.25, 0.0, 2.0]\n"
        "attenuation = [0.0, 0.0, 1.0]\n"
        f"[[objects]]\nmesh = \"quad.obj\"\nscale = 2.0\ntranslate = [0.25, 0.5, 0.0]\n[objects.material]\n{material}"
        f"[[objects]]\nmesh = \"quad.obj\"\nscale = 1.0\ntranslate = [-0.75, -1.0, 0.5]\n[objects.material]\n"
        f"{material}")
    a, b = render_both(tmp_path / "s.gltf", tmp_path / "s.toml")
    assert np.array_equal(a, b)


def _lit_floor(g, **material):
    mat = g.material(pbrMetallicRoughness={"baseColorFactor": [0.5, 0.6, 0.7, 1.0], "metallicFactor": 0.0,
                                           "roughnessFactor": 1.0}, **material)
    g.node(mesh=g.mesh(FLOOR, [[0, 1, 2], [0, 2, 3]], normals=UP_NORMALS, material=mat))


FLOOR_TOML = ("[[objects]]\nmesh = \"floor.obj\"\n[objects.material]\nambient = [0.5, 0.6, 0.7]\n"
              "diffuse = [0.5, 0.6, 0.7]\nspecular = [0.0, 0.0, 0.0]\nshininess = 0.0\nalpha_mode = \"opaque\"\n")
ORTHO_DOWN = ("[camera]\nprojection = \"orthographic\"\nposition = [0.0, 5.0, 0.0]\ntarget = [0.0, 4.0, 0.0]\n"
              "up = [0.0, 0.0, -1.0]\nheight = 4.0\nnear = 0.5\nfar = 20.0\n")


@pytest.mark.parametrize("kind", ["point", "spot", "directional"])
def test_each_light_type_and_an_orthographic_camera_render_as_the_scene_file(tmp_path, kind):
    g = Gltf()
    _lit_floor(g)
    obj_file(tmp_path / "floor.obj", FLOOR, [[0, 1, 2], [0, 2, 3]], normals=UP_NORMALS)
    g.doc["cameras"] = [{"type": "orthographic", "orthographic": {"xmag": 3, "ymag": 2, "znear": 0.5, "zfar": 20}}]
    g.node(camera=0, matrix=down_at(0, 5, 0))
    if kind == "point":
        light = g.light(type="point", intensity=2.0, range=2.5)
        toml = "type = \"point\"\nintensity = 2.0\nposition = [0.5, 1.0, 0.0]\nrange = 2.5\nattenuation = [0.0, 0.0, 1.0]\n"
        g.node(translation=[0.5, 1, 0], extensions={"KHR_lights_punctual": {"light": light}})
    elif kind == "spot":
        light = g.light(type="spot", intensity=4.0, spot={"innerConeAngle": 0.3, "outerConeAngle": 0.6})
        toml = (f"type = \"spot\"\nintensity = 4.0\nposition = [0.0, 2.0, 0.0]\ndirection = [0.0, -1.0, 0.0]\n"
                f"cutoff = {float(np.degrees(0.6))!r}\ninner_cutoff = {float(np.degrees(0.3))!r}\nexponent = 0.0\n"
                "attenuation = [0.0, 0.0, 1.0]\n")
        g.node(matrix=down_at(0, 2, 0), extensions={"KHR_lights_punctual": {"light": light}})
    else:
        light = g.light(type="directional", color=[1.0, 0.5, 0.25], intensity=0.75)
        toml = "type = \"directional\"\ndirection = [0.0, -1.0, 0.0]\ncolor = [1.0, 0.5, 0.25]\nintensity = 0.75\n"
        g.node(matrix=DOWN, extensions={"KHR_lights_punctual": {"light": light}})
    g.write(tmp_path / "s.gltf")
    (tmp_path / "s.toml").write_text(ORTHO_DOWN + "[[lights]]\n" + toml + FLOOR_TOML)
    a, b = render_both(tmp_path / "s.gltf", tmp_path / "s.toml")
    assert np.array_equal(a, b)
    if kind != "directional":              # the falloff is seen: the floor is not evenly lit
        assert a[..., 0].max() > 2 * np.percentile(a[..., 0], 10)


def _png(pixels) -> bytes:
    out = io.BytesIO()
    Image.fromarray(np.asarray(pixels, np.uint8)).save(out, format="PNG")
    return out.getvalue()


def test_texture_with_sampler_and_texture_transform_renders_as_the_scene_file(tmp_path):
    texels = np.random.default_rng(5).integers(0, 256, (4, 4, 3))
    (tmp_path / "tex.png").write_bytes(_png(texels))
    g = Gltf()
    g.doc["extensionsUsed"] = ["KHR_texture_transform"]
    g.doc["images"] = [{"bufferView": g.view(_png(texels)), "mimeType": "image/png"}]
    g.doc["samplers"] = [{"magFilter": 9728, "minFilter": 9728, "wrapS": 33071, "wrapT": 33071}]
    g.doc["textures"] = [{"source": 0, "sampler": 0}]
    transform = {"KHR_texture_transform": {"offset": [0.25, 0.0], "scale": [2.0, 2.0]}}
    mat = g.material(pbrMetallicRoughness={"baseColorTexture": {"index": 0, "extensions": transform},
                                           "metallicFactor": 0.0})
    uv_gltf = np.array([[0, 1], [1, 1], [1, 0], [0, 0]], np.float32) * 0.5       # v = 0 at the top
    g.node(mesh=g.mesh(QUAD, QUAD_FACES, uvs=uv_gltf, material=mat), scale=[3, 3, 3])
    light = g.light(type="directional", intensity=1.0)
    g.node(extensions={"KHR_lights_punctual": {"light": light}})             # along -Z: onto the quad
    g.doc["cameras"] = [{"type": "perspective", "perspective": {"yfov": 0.9, "znear": 0.1, "zfar": 10.0}}]
    g.node(camera=0, translation=[0, 0, 3])
    g.write(tmp_path / "s.gltf")
    uv = uv_gltf.astype(np.float64) * 2 + [0.25, 0.0]                         # T * S, in glTF's UV space
    obj_file(tmp_path / "quad.obj", QUAD, QUAD_FACES, uvs=np.column_stack([uv[:, 0], 1 - uv[:, 1]]))
    (tmp_path / "s.toml").write_text(
        f"[camera]\nposition = [0.0, 0.0, 3.0]\ntarget = [0.0, 0.0, 2.0]\nfov_y = {float(np.degrees(0.9))!r}\n"
        "near = 0.1\nfar = 10.0\n[[lights]]\ntype = \"directional\"\ndirection = [0.0, 0.0, -1.0]\n"
        "[[objects]]\nmesh = \"quad.obj\"\nscale = 3.0\n[objects.material]\nambient = 1.0\ndiffuse = 1.0\n"
        "specular = 0.0\nshininess = 0.0\nalpha_mode = \"opaque\"\ntexture = \"tex.png\"\n"
        "texture_filter = \"nearest\"\ntexture_wrap = \"clamp\"\n")
    a, b = render_both(tmp_path / "s.gltf", tmp_path / "s.toml")
    assert np.array_equal(a, b)
    assert len(np.unique(a[..., :3].reshape(-1, 3), axis=0)) >= 8     # the texels show, not a flat colour


def test_rotations_compose_down_the_tree(tmp_path):
    """Quaternions and scales, parent then child: every vertex where numpy's product puts it."""
    g = Gltf()
    q = [0.0, np.sin(np.pi / 6), 0.0, np.cos(np.pi / 6)]                  # 60 degrees about +Y
    child = g.node(root=False, mesh=g.mesh(QUAD, QUAD_FACES), rotation=[np.sin(np.pi / 8), 0, 0, np.cos(np.pi / 8)],
                   translation=[1, 2, 3])
    g.node(rotation=q, scale=[1, 2, 3], translation=[-1, 0, 0.5], children=[child])
    g.write(tmp_path / "r.gltf")
    part = ombrage.io.meshes.load_mesh(tmp_path / "r.gltf")[0]

    def rot(axis, angle):
        c, s = np.cos(angle), np.sin(angle)
        i, j = [(1, 2), (2, 0), (0, 1)][axis]
        m = np.eye(4)
        m[i, i], m[i, j], m[j, i], m[j, j] = c, -s, s, c
        return m

    def trs(t, r, s):
        m = r @ np.diag([*s, 1.0])
        m[:3, 3] = t
        return m

    world = trs([-1, 0, 0.5], rot(1, np.pi / 3), [1, 2, 3]) @ trs([1, 2, 3], rot(0, np.pi / 4), [1, 1, 1])
    assert np.allclose(part.positions, QUAD @ world[:3, :3].T + world[:3, 3], atol=1e-12)


def test_strips_fans_unindexed_primitives_and_vertex_colours(tmp_path):
    g = Gltf()
    colors = np.array([[255, 0, 0, 255], [0, 255, 0, 255], [0, 0, 255, 255], [255, 255, 255, 255]])
    g.node(name="list", mesh=g.mesh(QUAD[[0, 1, 2, 0, 2, 3]]))
    g.node(name="strip", mesh=g.mesh(QUAD[[0, 1, 3, 2]], mode=5, colors=colors))
    g.node(name="fan", mesh=g.mesh(QUAD, [0, 1, 2, 3], mode=6))
    g.write(tmp_path / "m.gltf")
    parts = {p.name: p for p in ombrage.io.meshes.load_mesh(tmp_path / "m.gltf")}
    assert parts["list"].faces.tolist() == [[0, 1, 2], [3, 4, 5]]
    assert parts["strip"].faces.tolist() == [[0, 1, 2], [2, 1, 3]]              # both counter-clockwise
    assert parts["fan"].faces.tolist() == [[0, 1, 2], [0, 2, 3]]
    assert np.array_equal(parts["strip"].colors, colors[:, :3] / 255.0)
    for part in parts.values():
        p = part.positions[part.faces]
        assert (np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])[:, 2] > 0).all()


def test_material_rule():
    """docs/gltf.md: p_d = p_a = base; p_s = mix(F0, base, metallic) (1 - roughness)^2;
    n = 2 / roughness^4 - 2 (at most 1024); a rough surface (roughness 1) has no highlight."""
    assert shininess_of(1.0) == 0.0 and shininess_of(0.5) == 30.0 and shininess_of(0.0) == 1024.0
    assert specular_of([0.2, 0.4, 0.6], 1.0, 0.0, [0.04] * 3) == (0.2, 0.4, 0.6)
    assert specular_of([0.2, 0.4, 0.6], 0.0, 0.5, [0.04] * 3) == pytest.approx((0.01,) * 3)
    assert specular_of([0.2, 0.4, 0.6], 0.3, 1.0, [0.04] * 3) == (0.0, 0.0, 0.0)


def _one_material(tmp_path, material, extensions=()):
    g = Gltf()
    g.doc["extensionsUsed"] = list(extensions)
    g.node(mesh=g.mesh(QUAD, QUAD_FACES, material=g.material(**material)))
    g.doc["cameras"] = [{"type": "perspective", "perspective": {"yfov": 0.9, "znear": 0.1}}]
    g.node(camera=0, translation=[0, 0, 3])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return ombrage.load_scene(g.write(tmp_path / "m.gltf")).objects[0].material


def test_material_extensions_and_alpha_modes(tmp_path):
    m = _one_material(tmp_path, {"emissiveFactor": [0.5, 0.25, 1.0], "alphaMode": "MASK", "alphaCutoff": 0.3,
                                 "pbrMetallicRoughness": {"baseColorFactor": [1, 1, 1, 0.5], "roughnessFactor": 0.0,
                                                          "metallicFactor": 0.0},
                                 "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": 4.0},
                                                "KHR_materials_specular": {"specularFactor": 0.5,
                                                                           "specularColorFactor": [1, 0, 2]}}},
                      ["KHR_materials_emissive_strength", "KHR_materials_specular"])
    assert m.emission == (2.0, 1.0, 4.0) and m.alpha_mode == "mask" and m.alpha_cutoff == 0.3 and m.opacity == 0.5
    assert m.specular == pytest.approx([0.02, 0.0, 0.04]) and m.shininess == 1024.0
    assert _one_material(tmp_path, {"alphaMode": "BLEND"}).alpha_mode == "blend"
    assert _one_material(tmp_path, {}).alpha_mode == "opaque"


def test_camera_by_name(tmp_path, capsys):
    g = Gltf()
    g.node(mesh=g.mesh(QUAD, QUAD_FACES))
    g.doc["cameras"] = [{"name": "front", "type": "perspective", "perspective": {"yfov": 0.9, "znear": 0.1}},
                        {"name": "far", "type": "perspective", "perspective": {"yfov": 0.3, "znear": 0.1}}]
    g.node(camera=0, translation=[0, 0, 3])
    g.node(camera=1, translation=[0, 0, 9])
    path = g.write(tmp_path / "c.gltf")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert ombrage.load_scene(path).camera.position == (0.0, 0.0, 3.0)
        chosen = ombrage.load_scene(path, camera="far").camera
    assert chosen.position == (0.0, 0.0, 9.0) and chosen.fov_y == pytest.approx(np.degrees(0.3))
    assert main(["render", str(path), "-o", str(tmp_path / "o.png"), "--camera", "side"]) == 2
    err = capsys.readouterr().err
    assert "no camera named 'side'" in err and "'front', 'far'" in err and err.count("\n") == 1
    assert not (tmp_path / "o.png").exists()
    assert main(["render", str(path), "-o", str(tmp_path / "o.png"), "--camera", "far", "--width", "40",
                 "--height", "30"]) == 0                  # another size: the camera stays the author's
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        want = ombrage.render(ombrage.load_scene(path, camera="far"), width=40, height=30).image()
    assert np.array_equal(np.asarray(Image.open(tmp_path / "o.png")), want)


def test_without_camera_or_lights_it_is_a_bare_mesh_as_before(tmp_path):
    g = Gltf()
    g.node(mesh=g.mesh(QUAD * 7, QUAD_FACES), translation=[3, 0, 0])
    path = g.write(tmp_path / "bare.gltf")
    scene = ombrage.load_scene(path)
    bare = ombrage.io.scene_file.scene_from_mesh(path)
    assert scene.camera == bare.camera and scene.lights == bare.lights and scene.objects[0].fit
    assert np.array_equal(ombrage.render(scene, width=40, height=30).color,
                          ombrage.render(bare, width=40, height=30).color)


@pytest.mark.parametrize("spoil, words", [
    (lambda d: d["buffers"][0].update(uri="gone.bin"), ["the file 'gone.bin' it refers to is missing"]),
    (lambda d: d["accessors"][0].update(count=400), ["accessors[0]", "do not fit in bufferView"]),
    (lambda d: d["accessors"].append({"bufferView": 1, "componentType": 5123, "count": 1, "type": "SCALAR",
                                      "byteOffset": 4000}), None),
    (lambda d: d.update(extensionsRequired=["KHR_draco_mesh_compression"]),
     ["requires the extension KHR_draco_mesh_compression", "ombrage does not support"]),
    (lambda d: d["nodes"].append({"mesh": 7}), None),
])
def test_bad_gltf_is_one_clear_error(tmp_path, capsys, spoil, words):
    g = Gltf()
    g.node(mesh=g.mesh(QUAD, QUAD_FACES))
    path = g.write(tmp_path / "b.gltf")
    doc = json.loads(path.read_text())
    spoil(doc)
    if words is None and doc["nodes"][-1].get("mesh") == 7:
        doc["scenes"][0]["nodes"].append(len(doc["nodes"]) - 1)
        words = ["nodes[1]: mesh 7 does not exist"]
    elif words is None:                       # an accessor past its buffer's end, used as indices
        doc["meshes"][0]["primitives"][0]["indices"] = len(doc["accessors"]) - 1
        words = ["accessors[2]", "do not fit"]
    path.write_text(json.dumps(doc))
    with pytest.raises(MeshError) as err:
        ombrage.load_scene(path)
    assert all(w in err.value.line() for w in words), err.value.line()
    assert main(["render", str(path), "-o", str(tmp_path / "o.png")]) == 2
    out = capsys.readouterr().err
    assert out.startswith("error: ") and out.count("\n") == 1 and "Traceback" not in out


def test_index_out_of_range_names_the_primitive(tmp_path):
    g = Gltf()
    g.node(mesh=g.mesh(QUAD, [[0, 1, 2], [0, 2, 9]]))
    with pytest.raises(MeshError) as err:
        ombrage.load_scene(g.write(tmp_path / "i.gltf"))
    assert err.value.where == "meshes[0].primitives[0].indices[5]" and "index 9 out of range" in err.value.what
    assert "4 vertices" in err.value.what


# --- a scene file that takes a glTF's scene ----------------------------------------------

def _lamp_scene(tmp_path):
    g = Gltf()
    _lit_floor(g)
    g.doc["cameras"] = [{"name": "top", "type": "orthographic",
                         "orthographic": {"xmag": 3, "ymag": 2, "znear": 0.5, "zfar": 20}}]
    g.node(camera=0, matrix=down_at(0, 5, 0))
    g.node(extensions={"KHR_lights_punctual": {"light": g.light(name="lamp", type="point", intensity=2.0)}},
           translation=[0.5, 1, 0])
    g.node(extensions={"KHR_lights_punctual": {"light": g.light(name="sun", type="directional", intensity=0.1)}},
           matrix=DOWN)
    return g.write(tmp_path / "lamp.gltf")


def test_scene_file_takes_a_gltf_and_overrides_its_camera_and_lights(tmp_path):
    _lamp_scene(tmp_path)
    path = tmp_path / "s.toml"
    path.write_text('[scene]\ngltf = "lamp.gltf"\n[camera]\nheight = 2.0\n'
                    '[[lights]]\ngltf = "lamp"\nintensity = 5.0\n[[lights]]\ntype = "ambient"\nintensity = 0.2\n')
    scene = ombrage.load_scene(path)
    plain = ombrage.load_scene(tmp_path / "lamp.gltf")
    assert scene.camera == ombrage.Camera(**{**vars(plain.camera), "height": 2.0})
    assert [type(light).__name__ for light in scene.lights] == ["PointLight", "DirectionalLight", "AmbientLight"]
    assert scene.lights[0] == ombrage.PointLight(**{**vars(plain.lights[0]), "intensity": 5.0})
    assert len(scene.objects) == 1
    path.write_text('[scene]\ngltf = "lamp.gltf"\nlights = false\nobjects = false\n[[lights]]\ntype = "ambient"\n'
                    '[[objects]]\nprimitive = "sphere"\n')
    scene = ombrage.load_scene(path)
    assert [type(light).__name__ for light in scene.lights] == ["AmbientLight"] and len(scene.objects) == 1
    for text, where, words in [('[scene]\ngltf = "lamp.gltf"\n[[lights]]\ngltf = "moon"\n', "lights[0].gltf",
                                "no light named 'moon'"),
                               ('[scene]\ngltf = "lamp.gltf"\ncamera = "side"\n', "scene.camera", "'top'"),
                               ('[scene]\ngltf = "lamp.gltf"\nlight = false\n', "scene.light", "did you mean"),
                               ('[scene]\ngltf = "nowhere.glb"\n', "scene.gltf", "no such glTF file")]:
        path.write_text(text)
        with pytest.raises(SceneError) as err:
            ombrage.load_scene(path)
        assert err.value.where == where and words in err.value.what, err.value.line()


def test_a_scene_file_with_a_gltf_writes_back_as_the_same_scene(tmp_path):
    """The scene writer's round trip holds: the glTF's camera and lights written out as
    scene-file tables, its objects as ``mesh = "lamp.gltf"``."""
    from ombrage.io.scene_writer import write_scene

    _lamp_scene(tmp_path)
    (tmp_path / "s.toml").write_text('[scene]\ngltf = "lamp.gltf"\n[[lights]]\ngltf = "sun"\nintensity = 0.3\n')
    scene = ombrage.load_scene(tmp_path / "s.toml")
    again = ombrage.load_scene(write_scene(scene, tmp_path / "w.toml"))
    assert again.camera == scene.camera and again.lights == scene.lights and again.render == scene.render
    assert np.array_equal(ombrage.render(scene, width=48, height=32).color,
                          ombrage.render(again, width=48, height=32).color)


def test_a_spoilt_gltf_is_always_one_clear_error(tmp_path):
    """Random values put in random places of a valid glTF (its structure, its extensions):
    it loads, or it is one OmbrageError saying what is wrong in ombrage's words, never a
    Python exception's name (found by this test: a list as a type or a material's table)."""
    import copy
    import random

    from ombrage.errors import OmbrageError

    base = json.loads(_lamp_scene(tmp_path).read_text())
    values = [None, -1, 0, 7, 1e308, -0.5, "x", [], {}, [1, 2], True, [0, 0, 0, 0], {"index": 99}]

    def places(node, prefix=()):
        items = node.items() if isinstance(node, dict) else enumerate(node) if isinstance(node, list) else ()
        for key, value in items:
            yield prefix + (key,)
            yield from places(value, prefix + (key,))
    spots = [p for p in places(base) if p[0] != "buffers"]
    rng = random.Random(7)
    for _ in range(300):
        doc = copy.deepcopy(base)
        for _ in range(rng.randint(1, 2)):
            place = rng.choice(spots)
            holder = doc
            try:
                for key in place[:-1]:
                    holder = holder[key]
                holder[place[-1]] = rng.choice(values)
            except (KeyError, IndexError, TypeError):
                pass
        path = tmp_path / "f.gltf"
        path.write_text(json.dumps(doc))
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                ombrage.load_scene(path)
        except OmbrageError as error:
            assert "Error" not in error.what, (error.line(), place)


def test_a_mirroring_node_keeps_the_front_of_its_triangles(tmp_path):
    """glTF: a node whose transform has a negative determinant turns its triangles over, so
    that the face seen from +Z stays the front (counter-clockwise) and its normals follow."""
    g = Gltf()
    normals = np.tile(np.float32([0, 0, 1]), (4, 1))
    g.node(mesh=g.mesh(QUAD, QUAD_FACES, normals=normals), scale=[-1, 1, 1], translation=[0.5, 0, 0])
    part = load_mesh(g.write(tmp_path / "m.gltf"))[0]
    assert np.array_equal(part.positions, QUAD * [-1, 1, 1] + [0.5, 0, 0])
    p = part.positions[part.faces]
    assert (np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])[:, 2] > 0).all()
    assert np.allclose(part.normals, [[0, 0, 1]] * 4)


def test_no_output_overwrites_the_files_a_scene_files_gltf_names(tmp_path, capsys):
    """`[scene] gltf` reads the glTF's files under the scene's policy: its texture is an
    input of the scene, which neither `render -o` nor `convert -o` may overwrite."""
    (tmp_path / "albedo.png").write_bytes(_png(np.full((2, 2, 3), 200)))
    g = Gltf()
    g.doc["images"], g.doc["textures"] = [{"uri": "albedo.png"}], [{"source": 0}]
    mat = g.material(pbrMetallicRoughness={"baseColorTexture": {"index": 0}})
    g.node(mesh=g.mesh(QUAD, QUAD_FACES, uvs=np.zeros((4, 2)), material=mat))
    g.write(tmp_path / "m.gltf")
    (tmp_path / "s.toml").write_text('[scene]\ngltf = "m.gltf"\n')
    saved = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    assert main(["render", str(tmp_path / "s.toml"), "-o", str(tmp_path / "albedo.png"), "--width", "8",
                 "--height", "6"]) == 2
    assert "refusing to overwrite" in capsys.readouterr().err
    assert main(["convert", str(tmp_path / "s.toml"), "-o", str(tmp_path / "m.gltf")]) == 2
    assert "an input of the scene" in capsys.readouterr().err
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir()} == saved


def test_many_inputs_keep_a_gltfs_camera_at_another_size(tmp_path):
    """`ombrage render a.gltf b.gltf -o DIR/ --width W` renders each through its author's
    camera (`--camera` too), as one input does; only an auto-framed scene is framed anew."""
    g = Gltf()
    g.node(mesh=g.mesh(QUAD, QUAD_FACES))
    g.doc["cameras"] = [{"name": "front", "type": "perspective", "perspective": {"yfov": 0.9, "znear": 0.1}},
                        {"name": "far", "type": "perspective", "perspective": {"yfov": 0.3, "znear": 0.1}}]
    g.node(camera=0, translation=[0.3, 0, 3])
    g.node(camera=1, translation=[0, 0.2, 9])
    a = g.write(tmp_path / "a.gltf")
    b = tmp_path / "b.gltf"
    b.write_text(a.read_text())
    out = tmp_path / "out"
    assert main(["render", str(a), str(b), "-o", f"{out}/", "--camera", "far", "--width", "40", "--height",
                 "30"]) == 0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        want = ombrage.render(ombrage.load_scene(a, camera="far"), width=40, height=30).image()
    for name in ("a.png", "b.png"):
        assert np.array_equal(np.asarray(Image.open(out / name)), want)


@pytest.mark.parametrize("sampler, want", [
    ({"minFilter": 9987, "magFilter": 9729}, ("trilinear", "repeat")),           # LINEAR_MIPMAP_LINEAR
    ({"minFilter": 9984}, ("trilinear", "repeat")),                              # NEAREST_MIPMAP_NEAREST
    ({"minFilter": 9729, "wrapS": 33648, "wrapT": 33648}, ("bilinear", "mirror")),
    ({"minFilter": 9728, "wrapS": 33071, "wrapT": 33071}, ("nearest", "clamp")),
    ({"magFilter": 9728}, ("nearest", "repeat")),
    ({}, ("trilinear", "repeat")),
])
def test_samplers_map_onto_filters_and_wraps(tmp_path, sampler, want):
    """docs/gltf.md's sampler rows: a mipmapped minification filter is trilinear, LINEAR
    bilinear, NEAREST nearest; without one, magFilter NEAREST is nearest; wraps by name."""
    g = Gltf()
    g.doc["images"] = [{"bufferView": g.view(_png(np.full((2, 2, 3), 128))), "mimeType": "image/png"}]
    g.doc["samplers"] = [sampler]
    g.doc["textures"] = [{"source": 0, "sampler": 0}]
    mat = g.material(pbrMetallicRoughness={"baseColorTexture": {"index": 0}})
    g.node(mesh=g.mesh(QUAD, QUAD_FACES, uvs=np.zeros((4, 2)), material=mat))
    texture = load_mesh(g.write(tmp_path / "s.gltf"))[0].material["texture"]
    assert (texture.filter, texture.wrap) == want


def test_texture_transform_rotation_turns_uvs_as_implementations_do(tmp_path):
    """KHR_texture_transform's rotation r: u' = cos r u + sin r v, v' = -sin r u + cos r v in
    glTF's UV space (v down), as Blender, Babylon.js, three.js and assimp read it (the GLSL
    listing of the extension is transposed: KhronosGroup/glTF#1563)."""
    g = Gltf()
    g.doc["extensionsUsed"] = ["KHR_texture_transform"]
    g.doc["images"] = [{"bufferView": g.view(_png(np.full((2, 2, 3), 128))), "mimeType": "image/png"}]
    g.doc["textures"] = [{"source": 0}]
    turn = {"KHR_texture_transform": {"rotation": np.pi / 2, "offset": [0.25, 0.5]}}
    mat = g.material(pbrMetallicRoughness={"baseColorTexture": {"index": 0, "extensions": turn}})
    uv = np.array([[1, 0], [0, 1], [0, 0], [0.5, 0.5]], np.float32)
    g.node(mesh=g.mesh(QUAD, QUAD_FACES, uvs=uv, material=mat))
    part = load_mesh(g.write(tmp_path / "t.gltf"))[0]
    turned = np.column_stack([uv[:, 1], -uv[:, 0]]) + [0.25, 0.5]        # (v, -u) at r = pi/2, then T
    assert np.allclose(part.uvs, np.column_stack([turned[:, 0], 1 - turned[:, 1]]), atol=1e-7)
