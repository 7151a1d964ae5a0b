"""ombrage: the local-illumination pipeline of the course, on the CPU, in Python.

``render``, ``load_scene``, ``interpolation`` and ``primitives`` load on first use (they
bring in numba, which takes a few tenths of a second to import).
"""

import importlib

from .camera import Camera
from .errors import ImageError, MeshError, OmbrageError, SceneError
from .frame import Frame
from .lights import AmbientLight, AreaLight, DirectionalLight, LightHalo, PointLight, SpotLight
from .material import Halo, Material
from .mesh import Mesh
from .scene import RenderSettings, Scene, SceneObject
from .texture import Texture, checker, uv_grid

_LAZY = {"render": (".renderer", "render"), "load_scene": (".io.scene_file", "load_scene"),
         "interpolation": (".interpolation", None), "primitives": (".primitives", None),
         "explain": (".explain", "explain"), "explore": (".explore", "explore"),
         "animation": (".animation", None)}


def __getattr__(name):
    if name not in _LAZY:
        raise AttributeError(f"module 'ombrage' has no attribute {name!r}")
    module, attribute = _LAZY[name]
    value = importlib.import_module(module, __name__)
    return getattr(value, attribute) if attribute else value


def __dir__():
    return sorted(list(globals()) + list(_LAZY))

__version__ = "0.1.0"

__all__ = [
    "Camera", "Mesh", "Material", "Scene", "SceneObject", "RenderSettings", "Frame",
    "AmbientLight", "PointLight", "DirectionalLight", "SpotLight", "AreaLight", "LightHalo", "Halo",
    "Texture", "checker", "uv_grid",
    "OmbrageError", "SceneError", "MeshError", "ImageError",
    "load_scene", "render", "interpolation", "primitives", "explain", "explore", "animation", "__version__",
]
