"""ombrage: the local-illumination pipeline of the course, on the CPU, in Python."""

from .camera import Camera
from .errors import ImageError, MeshError, OmbrageError, SceneError
from .frame import Frame
from .io.scene_file import load_scene
from .lights import AmbientLight, AreaLight, DirectionalLight, LightHalo, PointLight, SpotLight
from .material import Halo, Material
from .mesh import Mesh
from .renderer import render
from .scene import RenderSettings, Scene, SceneObject
from .texture import Texture, checker, uv_grid
from . import interpolation, primitives

__version__ = "0.1.0"

__all__ = [
    "Camera", "Mesh", "Material", "Scene", "SceneObject", "RenderSettings", "Frame",
    "AmbientLight", "PointLight", "DirectionalLight", "SpotLight", "AreaLight", "LightHalo", "Halo",
    "Texture", "checker", "uv_grid",
    "OmbrageError", "SceneError", "MeshError", "ImageError",
    "load_scene", "render", "interpolation", "primitives", "__version__",
]
