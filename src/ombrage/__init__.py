"""ombrage: the local-illumination pipeline of the course, on the CPU, in Python."""

from .camera import Camera
from .errors import ImageError, MeshError, OmbrageError, SceneError
from .frame import Frame
from .lights import AmbientLight, AreaLight, DirectionalLight, PointLight, SpotLight
from .material import Material
from .mesh import Mesh
from .renderer import render
from .scene import RenderSettings, Scene, SceneObject
from . import primitives

__version__ = "0.1.0"

__all__ = [
    "Camera", "Mesh", "Material", "Scene", "SceneObject", "RenderSettings", "Frame",
    "AmbientLight", "PointLight", "DirectionalLight", "SpotLight", "AreaLight",
    "OmbrageError", "SceneError", "MeshError", "ImageError",
    "render", "primitives", "__version__",
]
