"""Surface materials: the reflection coefficients of the course (p_a, p_d, p_s, n)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from .errors import SceneError
from .texture import Texture

__all__ = ["Material", "Halo", "ALPHA_MODES"]

ALPHA_MODES = ("blend", "opaque", "mask")


@dataclass
class Halo:
    """A glowing volume (course 4.6): a closed mesh with this material adds, along each
    pixel's ray, ``color * (1 - exp(-density * thickness))``, thickness being the length of
    the ray inside the mesh. Its surface itself is not drawn."""

    color: tuple = (1.0, 0.8, 0.3)
    density: float = 4.0

    def check(self, where: str) -> None:
        c = np.asarray(self.color, dtype=np.float64)
        if c.shape != (3,) or not np.all(np.isfinite(c)) or np.any(c < 0):
            raise SceneError(f"expected 3 finite numbers >= 0, got {self.color!r}", where=f"{where}.color")
        if not (np.isfinite(self.density) and self.density > 0):
            raise SceneError(f"must be a finite number > 0, got {self.density!r}", where=f"{where}.density")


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

    def check(self, where: str = "material") -> None:
        """Raise SceneError naming the first coefficient out of range."""
        for key in ("ambient", "diffuse", "specular", "emission"):
            value = np.asarray(getattr(self, key), dtype=np.float64)
            if value.shape != (3,) or not np.all(np.isfinite(value)):
                raise SceneError(f"expected 3 finite numbers, got {getattr(self, key)!r}", where=f"{where}.{key}")
            if np.any(value < 0):
                raise SceneError(f"must be >= 0, got {value.tolist()}", where=f"{where}.{key}")
            if np.any(value > 1e30):                # products and sums of them stay finite (no NaN pixels)
                raise SceneError(f"must be at most 1e30, got {value.tolist()}", where=f"{where}.{key}")
        if not (np.isfinite(self.shininess) and self.shininess >= 0):
            raise SceneError(f"must be a finite number >= 0, got {self.shininess!r}", where=f"{where}.shininess")
        if not (0.0 <= self.opacity <= 1.0):
            raise SceneError(f"must be in [0, 1], got {self.opacity!r}", where=f"{where}.opacity")
        for name, tex in zip(self.MAPS, self.maps()):
            if tex is not None and not isinstance(tex, Texture):
                raise SceneError(f"expected a Texture, got {type(tex).__name__}", where=f"{where}.{name}")
            if tex is not None:
                tex.check(f"{where}.texture")
        if self.alpha_mode not in ALPHA_MODES:
            raise SceneError(f"must be one of {', '.join(map(repr, ALPHA_MODES))}, got {self.alpha_mode!r}",
                             where=f"{where}.alpha_mode")
        if not (isinstance(self.alpha_cutoff, (int, float)) and 0.0 <= self.alpha_cutoff <= 1.0):
            raise SceneError(f"must be in [0, 1], got {self.alpha_cutoff!r}", where=f"{where}.alpha_cutoff")
        if self.halo is not None:
            if not isinstance(self.halo, Halo):
                raise SceneError(f"expected a Halo, got {type(self.halo).__name__}", where=f"{where}.halo")
            self.halo.check(f"{where}.halo")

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
