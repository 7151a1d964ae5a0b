"""Surface materials: the reflection coefficients of the course (p_a, p_d, p_s, n)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from .errors import SceneError
from .texture import Texture
from .values import choice, kind_of, number, vec3

MAX_COEFFICIENT = 1e30      # products and sums of coefficients and radiances stay finite (no NaN pixels)

__all__ = ["Material", "Halo", "ALPHA_MODES"]

ALPHA_MODES = ("blend", "opaque", "mask")


@dataclass
class Halo:
    """A glowing volume (course 4.6): a closed mesh with this material adds, along each
    pixel's ray, ``color * (1 - exp(-density * thickness))``, thickness being the length of
    the ray inside the mesh. Its surface itself is not drawn."""

    color: tuple = (1.0, 0.8, 0.3)
    density: float = 4.0

    def validated(self, where: str = "halo") -> "Halo":
        """A copy with its values checked and converted to Python numbers."""
        return Halo(vec3(self.color, f"{where}.color", lo=0.0, hi=MAX_COEFFICIENT),
                    number(self.density, f"{where}.density", 0.0, open_lo=True))

    def check(self, where: str = "halo") -> None:
        self.validated(where)


@dataclass
class Material:
    """Per-channel (RGB) coefficients, each in [0, 1] (emission may exceed 1).

    ambient = p_a, diffuse = p_d, specular = p_s, shininess = n (>= 0),
    emission: light the surface gives off by itself, opacity = t (1 = opaque).
    """

    ambient: tuple = (0.1, 0.1, 0.1)
    diffuse: tuple = (0.7, 0.7, 0.7)
    specular: tuple = (0.3, 0.3, 0.3)
    shininess: float = 32.0
    emission: tuple = (0.0, 0.0, 0.0)
    opacity: float = 1.0
    texture: Texture | None = None        # modulates p_a and p_d (GL_MODULATE); its alpha, the opacity
    specular_map: Texture | None = None   # modulates p_s
    emission_map: Texture | None = None   # modulates the emission
    opacity_map: Texture | None = None    # its first channel modulates the opacity
    halo: Halo | None = None              # makes the object a glowing volume instead of a surface
    alpha_mode: str = "blend"             # glTF's: "blend" | "opaque" (alpha ignored) | "mask"
    alpha_cutoff: float = 0.5             # "mask": opaque where alpha >= cutoff, absent elsewhere

    MAPS: ClassVar[tuple] = ("texture", "specular_map", "emission_map", "opacity_map")

    def maps(self) -> list:
        """The four texture slots, in the kernels' order (None where empty)."""
        return [getattr(self, name) for name in self.MAPS]

    def validated(self, where: str = "material") -> "Material":
        """A copy with every coefficient checked and converted to Python numbers (the same
        textures); SceneError naming the first one out of range."""
        colours = {key: vec3(getattr(self, key), f"{where}.{key}", lo=0.0, hi=MAX_COEFFICIENT)
                   for key in ("ambient", "diffuse", "specular", "emission")}
        shininess = number(self.shininess, f"{where}.shininess", 0.0)
        opacity = number(self.opacity, f"{where}.opacity", 0.0, 1.0)
        for name, tex in zip(self.MAPS, self.maps()):
            if tex is not None and not isinstance(tex, Texture):
                raise SceneError(f"expected a Texture, got {kind_of(tex)}", where=f"{where}.{name}")
            if tex is not None:
                tex.check(f"{where}.texture")
        alpha_mode = choice(self.alpha_mode, f"{where}.alpha_mode", ALPHA_MODES)
        alpha_cutoff = number(self.alpha_cutoff, f"{where}.alpha_cutoff", 0.0, 1.0)
        halo = self.halo
        if halo is not None:
            if not isinstance(halo, Halo):
                raise SceneError(f"expected a Halo, got {kind_of(halo)}", where=f"{where}.halo")
            halo = halo.validated(f"{where}.halo")
        return dataclasses.replace(self, **colours, shininess=shininess, opacity=opacity, alpha_mode=alpha_mode,
                                   alpha_cutoff=alpha_cutoff, halo=halo)

    def check(self, where: str = "material") -> None:
        """Raise SceneError naming the first coefficient out of range."""
        self.validated(where)

    @property
    def transparent(self) -> bool:
        """Whether light passes through: opacity < 1, an opacity map, a texture with alpha < 1."""
        if self.alpha_mode != "blend":
            return self.alpha_mode == "mask"
        return (self.opacity < 1.0 or self.opacity_map is not None
                or (self.texture is not None and not self.texture.opaque))

    def packed(self) -> np.ndarray:
        """(16,) float64: ambient(3) diffuse(3) specular(3) emission(3) shininess opacity
        alpha mode (0 blend, 1 opaque, 2 mask) alpha cutoff."""
        return np.concatenate([self.ambient, self.diffuse, self.specular, self.emission,
                               [self.shininess, self.opacity, ALPHA_MODES.index(self.alpha_mode),
                                self.alpha_cutoff]]).astype(np.float64)
