"""Benchmark scenes: one configuration (a dict) -> an ombrage Scene, and the same scene for GL.

A configuration is ``{"mesh", "size": [w, h], "shading", "reflection", "lights", "threads"}``.
Meshes: the bunny and the ogre from ../shared/data/meshes (beside the repository), and UV
spheres with exact triangle counts (``primitives.sphere`` has 2*segments*(rings-1) faces).

Two more groups add keys (and ``"group"``):

- ``"group": "textures"``: ``"texture"`` (None or a filter: nearest, bilinear, trilinear) and
  ``"samples"`` (1, 4, ...); meshes ``spot`` (examples/spot.toml as it is: camera, lights,
  material, the spot texture; only size, samples and filter changed) and the UV spheres
  (suite lights and material, the spot texture, repeat wrap); no ``"lights"`` key.
- ``"group": "transparency"``: mesh ``spheres-10x10k`` (ten interpenetrating 10k-triangle
  spheres), ``"surface"`` (opaque, transparent, halo), ``"light_halo"`` (bool) and
  ``"max_layers"``; ``"lights"`` is 1 (a point light in view, plus ambient).

Used by worker.py (inside the ombrage interpreter) and run.py (names and paths only).
"""
from __future__ import annotations

import math
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
MESH_DIR = REPO.parent / "shared" / "data" / "meshes"
MESH_FILES = {"bunny": "stanford-bunny.obj", "ogre": "ogre.obj"}
SPHERES = {  # name: (segments, rings) -> 2 * segments * (rings - 1) faces
    "sphere-10k": (100, 51), "sphere-100k": (250, 201),
    "sphere-1m": (1000, 501), "sphere-4m": (2000, 1001),
}
SPOT_SCENE = REPO / "examples" / "spot.toml"
SPOT_FILES = (SPOT_SCENE, REPO / "examples" / "meshes" / "spot.obj", REPO / "examples" / "meshes" / "spot_texture.png")
SPOT_TEXTURE = SPOT_FILES[2]
CLUSTER = "spheres-10x10k"          # ten spheres of 2 * 100 * 50 = 10k faces, centres within one radius
CLUSTER_SPHERE = dict(radius=0.25, segments=100, rings=51, count=10)
CLUSTER_LIGHT = (0.3, 0.25, 0.45)   # in view, outside the cluster: its LightHalo shows in the frame
OPACITY = 0.4
HALO = dict(color=(1.0, 0.8, 0.3), density=2.0)
LIGHT_HALO = dict(radius=0.3, intensity=0.5)
FIRST_LIGHT = (2.0, 2.0, 2.0)
AMBIENT = 0.15
MATERIAL = dict(ambient=(0.7, 0.55, 0.4), diffuse=(0.7, 0.55, 0.4), specular=(0.4, 0.4, 0.4), shininess=32.0)
STEP = 0.01  # radians about world Y per frame, for the first point light (as gl_reference.time_frames)


def missing_mesh(name: str) -> str | None:
    """Why configuration mesh ``name`` cannot be built, or None."""
    if name in SPHERES or name == CLUSTER:
        return None
    if name == "spot":
        lost = [str(f) for f in SPOT_FILES if not f.is_file()]
        return f"file missing: {', '.join(lost)}" if lost else None
    if name not in MESH_FILES:
        return f"unknown mesh {name!r}"
    path = MESH_DIR / MESH_FILES[name]
    return None if path.is_file() else f"mesh file missing: {path}"


def label(cfg: dict) -> str:
    w, h = cfg["size"]
    group = cfg.get("group")
    if group == "textures":
        return (f"{cfg['mesh']} {w}x{h} {cfg['shading']}/{cfg['reflection']} tex={cfg['texture'] or 'none'} "
                f"S{cfg['samples']} T{cfg['threads']}")
    if group == "transparency":
        return (f"{cfg['mesh']} {w}x{h} {cfg['surface']}{' +light-halo' if cfg['light_halo'] else ''} "
                f"K{cfg['max_layers']} T{cfg['threads']}")
    return f"{cfg['mesh']} {w}x{h} {cfg['shading']}/{cfg['reflection']} L{cfg['lights']} T{cfg['threads']}"


def point_lights(n: int):
    """n point lights: the first at FIRST_LIGHT, the others spread in front of the object."""
    import ombrage
    if n == 1:
        return [ombrage.PointLight(position=FIRST_LIGHT, intensity=1.0)]
    lights = [ombrage.PointLight(position=FIRST_LIGHT, intensity=0.3)]
    for k in range(1, n):
        a = math.radians(-70 + 140 * k / (n - 1))
        tint = (1.0, 0.9 + 0.1 * (k % 2), 0.8 + 0.2 * (k % 3) / 2)
        lights.append(ombrage.PointLight(position=(3 * math.sin(a), -1.5 + 3.0 * (k % 3) / 2, 3 * math.cos(a)),
                                         color=tint, intensity=0.3))
    return lights


def cluster_centres(n: int, spread: float) -> list[tuple]:
    """n points on a Fibonacci sphere of radius spread / 2: every two at most ``spread`` apart."""
    golden = math.pi * (3 - math.sqrt(5))
    out = []
    for k in range(n):
        z = 1 - 2 * (k + 0.5) / n
        r = math.sqrt(1 - z * z)
        out.append((spread / 2 * r * math.cos(golden * k), spread / 2 * z, spread / 2 * r * math.sin(golden * k)))
    return out


def build_textured(cfg: dict):
    """The spot cow of examples/spot.toml, or a UV sphere with the spot texture; texture None = untextured."""
    import ombrage
    from ombrage.io.textures import texture_from_file
    w, h = cfg["size"]
    if cfg["mesh"] == "spot":
        scene = ombrage.load_scene(SPOT_SCENE)
        texture = scene.objects[0].material.texture
    else:
        mesh = ombrage.primitives.sphere(0.5, *SPHERES[cfg["mesh"]])
        scene = ombrage.Scene(objects=[ombrage.SceneObject(mesh, ombrage.Material(**MATERIAL), fit=True)],
                              lights=[ombrage.AmbientLight(intensity=AMBIENT)] + point_lights(1),
                              render=ombrage.RenderSettings(width=w, height=h))
        scene.frame_objects()
        texture = texture_from_file(SPOT_TEXTURE, srgb=scene.render.encoding == "srgb")
    for obj in scene.objects:
        obj.material.texture = None
        if cfg["texture"]:
            texture.filter = cfg["texture"]
            obj.material.texture = texture
    s = scene.render
    s.width, s.height, s.samples, s.shading, s.reflection = w, h, cfg["samples"], cfg["shading"], cfg["reflection"]
    return scene


def build_cluster(cfg: dict):
    """Ten interpenetrating spheres, all opaque, all transparent (OPACITY) or all halos; an ambient
    light and a point light in view (with a LightHalo if asked)."""
    import ombrage
    w, h = cfg["size"]
    r = CLUSTER_SPHERE["radius"]
    opacity = OPACITY if cfg["surface"] == "transparent" else 1.0
    halo = ombrage.Halo(**HALO) if cfg["surface"] == "halo" else None
    material = ombrage.Material(**MATERIAL, opacity=opacity, halo=halo)
    mesh = ombrage.primitives.sphere(r, CLUSTER_SPHERE["segments"], CLUSTER_SPHERE["rings"])
    objects = [ombrage.SceneObject(mesh, material, translate=c, name=f"sphere {k}")
               for k, c in enumerate(cluster_centres(CLUSTER_SPHERE["count"], r))]
    scene = ombrage.Scene(objects=objects, render=ombrage.RenderSettings(
        width=w, height=h, shading=cfg["shading"], reflection=cfg["reflection"], max_layers=cfg["max_layers"]))
    scene.frame_objects(margin=0.8)
    scene.lights = [ombrage.AmbientLight(intensity=AMBIENT), ombrage.PointLight(
        position=CLUSTER_LIGHT, intensity=1.0, halo=ombrage.LightHalo(**LIGHT_HALO) if cfg["light_halo"] else None)]
    return scene


def build_scene(cfg: dict):
    """The ombrage Scene of a configuration (objects fitted to the unit box, camera framing them)."""
    import ombrage
    from ombrage.io.scene_file import scene_from_mesh
    if cfg.get("group") == "textures":
        return build_textured(cfg)
    if cfg.get("group") == "transparency":
        return build_cluster(cfg)
    w, h = cfg["size"]
    material = ombrage.Material(**MATERIAL)
    if cfg["mesh"] in SPHERES:
        mesh = ombrage.primitives.sphere(0.5, *SPHERES[cfg["mesh"]])
        scene = ombrage.Scene(objects=[ombrage.SceneObject(mesh, material, fit=True)],
                              render=ombrage.RenderSettings(width=w, height=h))
        scene.frame_objects()
    else:
        scene = scene_from_mesh(MESH_DIR / MESH_FILES[cfg["mesh"]], width=w, height=h)
        for obj in scene.objects:
            obj.material = ombrage.Material(**MATERIAL)
    scene.lights = [ombrage.AmbientLight(intensity=AMBIENT)] + point_lights(cfg["lights"])
    scene.render.shading, scene.render.reflection = cfg["shading"], cfg["reflection"]
    return scene


def rotate_first_light(scene, angle: float = STEP) -> None:
    """Turn the first point light about the world Y axis (same formula as gl_reference)."""
    import ombrage
    light = next(li for li in scene.lights if isinstance(li, ombrage.PointLight))
    c, s = math.cos(angle), math.sin(angle)
    x, y, z = (float(v) for v in light.position)
    light.position = (c * x + s * z, y, -s * x + c * z)


def gl_inputs(scene) -> tuple[dict, dict]:
    """(arrays, parameters) for gl_reference.GLRenderer.render, from ombrage's own vertex stage:
    world-space positions and unit normals, faces, clip_from_world, eye, lights, ambient, material."""
    import numpy as np

    import ombrage
    from ombrage.pipeline.vertex import View, gather
    cam, s = scene.camera, scene.render
    view = View.of(cam, s.width, s.height)
    clip_from_world, eye = view.clip_from_world, view.eye
    geo = gather(scene.objects, view)
    materials = {tuple(o.material.packed()) for o in scene.objects}
    if len(materials) != 1:
        raise ValueError("the GL reference takes one material per scene")
    m = scene.objects[0].material
    specular = (0.0, 0.0, 0.0) if s.reflection == "lambert" else tuple(m.specular)  # lambert == no specular
    ambient = sum((np.asarray(li.radiance()) for li in scene.lights if isinstance(li, ombrage.AmbientLight)),
                  np.zeros(3))
    lights = [dict(position=[float(v) for v in li.position], radiance=[float(v) for v in li.radiance()],
                   attenuation=[float(v) for v in li.attenuation])
              for li in scene.lights if isinstance(li, ombrage.PointLight)]
    params = dict(clip_from_world=clip_from_world.tolist(), eye=eye.tolist(), lights=lights,
                  ambient=ambient.tolist(), shading=s.shading, background=list(s.background),
                  material=dict(ambient=list(m.ambient), diffuse=list(m.diffuse), specular=list(specular),
                                emission=list(m.emission), shininess=float(m.shininess)),
                  width=s.width, height=s.height)
    arrays = dict(positions=geo.p_world.astype(np.float32), normals=geo.n_world.astype(np.float32),
                  faces=geo.faces.astype(np.uint32))
    return arrays, params
