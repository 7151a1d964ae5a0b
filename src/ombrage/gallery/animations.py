"""The gallery's animated figures: where motion teaches what a still cannot (n growing; a
light moving over a coarse mesh under Gouraud, beside Phong).

Each is one or more animated scene files of ``scenes/animated/`` (package data) shown side
by side, frame by frame, as a GIF; ``ombrage animate`` of each scene file gives its frames,
pixel for pixel (the gallery renders them through ``ombrage.animation``, in this process).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from .catalogue import Entry

__all__ = ["Animated", "ANIMATIONS", "AnimationResult", "build_animation", "FOLDER"]

FOLDER = "animated"          # under the figures' scene folder


@dataclass(frozen=True)
class Animated(Entry):
    """An animated figure: panels (label, scene stem) side by side; ``caption_key``: a
    key path whose value at each frame is shown under the panels, with ``caption_format``."""

    panels: tuple
    caption_key: str | None = None
    caption_format: str = "{}"

    @property
    def scenes(self) -> list[str]:
        return [stem for _, stem in self.panels]


ANIMATIONS: tuple[Animated, ...] = (
    Animated(
        "anim_shininess", "4.4", "Réflexion spéculaire (Phong)", "Specular reflection (Phong)",
        "L'exposant n grandit", "The exponent n growing",
        "La sphère de la figure 8, éclairée par une source ponctuelle, pendant que l'exposant de Phong n passe de 1 "
        "à 200 (à peu près géométriquement). La tache spéculaire p_s I_l max(0, R.V)^n rétrécit et devient nette : "
        "son pixel le plus brillant reste p_s I_l (là où R = V), seule son étendue change.",
        "Figure 8's sphere under a point light while Phong's exponent n goes from 1 to 200 (about geometrically). "
        "The highlight p_s I_l max(0, R.V)^n shrinks and sharpens: its brightest pixel stays p_s I_l (where R = V), "
        "only its spread changes.",
        (("Phong", "anim_shininess"),),
        caption_key="objects[0].material.shininess", caption_format="n = {:.1f}",
    ),
    Animated(
        "anim_light", "5", "Modèles d'ombrage", "Shading models",
        "Une lumière qui se déplace sur une sphère grossière : Gouraud et Phong",
        "A light moving over a coarse sphere: Gouraud and Phong",
        "Une source ponctuelle passe de gauche à droite au-dessus d'une sphère de 16 x 8 facettes. À gauche, "
        "l'ombrage de Gouraud : l'éclairage n'est calculé qu'aux sommets puis interpolé, si bien que la tache "
        "spéculaire saute d'un sommet à l'autre, s'éteint quand elle tombe au milieu d'une facette, et que les "
        "arêtes des facettes se voient (bandes de Mach). À droite, l'ombrage de Phong (la normale interpolée, "
        "l'éclairage en chaque pixel) : la même tache glisse. Seul « shading » diffère entre les deux fichiers.",
        "A point light sweeps from left to right above a sphere of 16 x 8 facets. Left, Gouraud shading: the "
        "lighting is computed at the vertices only and interpolated, so the highlight jumps from vertex to vertex, "
        "fades out when it falls inside a facet, and the facets' edges show (Mach bands). Right, Phong shading (the "
        "normal interpolated, the lighting at every pixel): the same highlight glides. Only 'shading' differs "
        "between the two files.",
        (("Gouraud", "anim_light_gouraud"), ("Phong", "anim_light_phong")),
    ),
)


@dataclass
class AnimationResult:
    animated: Animated
    image: str | None = None        # the GIF, relative to the gallery folder
    scene_links: tuple = ()          # the copied scene files
    commands: tuple = ()             # ombrage animate commands giving each panel's frames
    frames: int = 0
    seconds: float = 0.0


def build_animation(animated: Animated, source: Path, out: Path, width: int | None, copy_scene) -> AnimationResult:
    """Renders the animation's panels frame by frame into ``out/ID.gif``; ``copy_scene(path,
    name)`` copies a scene file into the gallery and returns its link."""
    import time

    from .. import animation as anim
    from ..io.video import write_video
    from . import compose

    start = time.perf_counter()
    loaded = [anim.load(Path(source) / FOLDER / f"{stem}.toml") for _, stem in animated.panels]
    frames = min(a.frames for a in loaded)
    size = {}
    if width is not None:
        s = loaded[0].scene.render
        size = {"width": width, "height": max(1, int(round(width * s.height / s.width)))}
    font = max(8, int(round((size.get("height") or loaded[0].scene.render.height) * 0.07)))
    images = []
    for k in range(frames):
        tiles = [compose.labelled(_image(a, k, size), label, font) for (label, _), a in zip(animated.panels, loaded)]
        image = compose.compose([tiles])
        if animated.caption_key:
            value = dict(loaded[0].changes_at(k)).get(animated.caption_key)
            image = compose.labelled(image, animated.caption_format.format(value), font)
        images.append(image)
    rel = f"{animated.id}.gif"
    write_video(out / rel, images, loaded[0].fps)
    links = tuple(copy_scene(Path(source) / FOLDER / f"{stem}.toml", f"{FOLDER}/{stem}.toml")
                  for _, stem in animated.panels)
    flags = f" --width {size['width']} --height {size['height']}" if size else ""
    commands = tuple(f"ombrage animate {link} -o {stem}.gif{flags}" for link, (_, stem) in zip(links, animated.panels))
    return AnimationResult(animated, rel, links, commands, frames, time.perf_counter() - start)


def _image(animation, k: int, size: dict):
    from ..renderer import render

    return render(animation.scene_at(k), **size).image()
