"""Renders the catalogue's figures into a folder: panels, figures, thumbnails, the scene
files they came from, and index.html."""

from __future__ import annotations

import os
import shutil
import time
import warnings
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

from ..errors import MeshError, OmbrageError, SceneError
from . import checks as _checks
from . import compose, plots
from .catalogue import FIGURES, Figure, Panel
from .stage_images import STAGE_IMAGES

__all__ = ["build_gallery", "figures_folder", "Renders", "Rendered", "Gallery", "FigureResult", "PanelResult",
           "LIGHTING_AOVS", "THUMB_WIDTH"]

LIGHTING_AOVS = ("emission", "ambient", "diffuse", "specular")
THUMB_WIDTH = 200
TEXTURE_KEYS = ("texture", "specular_map", "emission_map", "opacity_map")


def figures_folder() -> Path:
    """The figures' scene files: the package's ``gallery/scenes/`` (installed with it), or
    $OMBRAGE_FIGURES when set (a folder of edited copies)."""
    env = os.environ.get("OMBRAGE_FIGURES", "").strip()
    if env:
        return Path(env)
    return Path(str(resources.files(__package__) / "scenes"))


@dataclass
class Rendered:
    name: str
    scene: object
    frame: object
    seconds: float


class Renders:
    """Scene name -> Rendered, each scene loaded and rendered once, on first use, at the
    scene file's size or at ``width`` (height keeping the file's aspect)."""

    def __init__(self, folder: Path, width: int | None = None) -> None:
        self.folder = Path(folder)
        self.width = width
        self._scenes, self._renders, self._stages = {}, {}, {}

    def path(self, name: str) -> Path:
        return self.folder / f"{name}.toml"

    def scene(self, name: str):
        if name not in self._scenes:
            from ..io.scene_file import load_scene

            self._scenes[name] = load_scene(self.path(name))
        return self._scenes[name]

    def size(self, name: str) -> tuple[int, int] | None:
        """(width, height) overrides for this scene, None to keep the file's."""
        if self.width is None:
            return None
        s = self.scene(name).render
        return self.width, max(1, int(round(self.width * s.height / s.width)))

    def __getitem__(self, name: str) -> Rendered:
        if name not in self._renders:
            from ..renderer import render

            scene = self.scene(name)
            size = self.size(name)
            overrides = {} if size is None else {"width": size[0], "height": size[1]}
            start = time.perf_counter()
            frame = render(scene, aovs=LIGHTING_AOVS, **overrides)
            self._renders[name] = Rendered(name, scene, frame, time.perf_counter() - start)
        return self._renders[name]

    def stages(self, name: str):
        """The pipeline's stages on scene ``name`` (figure 1), at the same size as its render."""
        if name not in self._stages:
            from .stages import pipeline_stages

            size = self.size(name)
            self._stages[name] = pipeline_stages(self.scene(name), *(size or (None, None)))
        return self._stages[name]

    def __contains__(self, name: str) -> bool:
        return name in self._renders

    @staticmethod
    def figure_scenes(figure_id: str) -> list[str]:
        return next(f for f in FIGURES if f.id == figure_id).scenes


@dataclass
class PanelResult:
    panel: Panel
    image: str                 # path relative to the gallery folder
    scene_link: str | None     # the copied scene file, relative to the gallery folder
    command: str | None        # the ombrage render command that reproduces the image


@dataclass
class FigureResult:
    figure: Figure
    image: str | None = None
    thumbnail: str | None = None
    panels: list = field(default_factory=list)
    checks: list = field(default_factory=list)
    skipped: str | None = None          # why the figure was not rendered
    notes: list = field(default_factory=list)
    seconds: float = 0.0


@dataclass
class Gallery:
    folder: Path
    figures: list
    seconds: float
    width: int | None
    animations: list = field(default_factory=list)      # animations.AnimationResult

    @property
    def checks(self) -> list:
        return [c for f in self.figures for c in f.checks]

    def result(self, figure_id: str) -> FigureResult:
        return next(f for f in self.figures if f.figure.id == figure_id)


def _select(only) -> list[Figure]:
    ids = [f.id for f in FIGURES]
    if isinstance(only, str):
        only = only.split(",")
    wanted = [o.strip() for o in (only or ()) if o and o.strip()]
    for o in wanted:
        if o not in ids:
            import difflib

            near = difflib.get_close_matches(o, ids, n=1)
            hint = f"did you mean {near[0]!r}?" if near else f"choose from {', '.join(ids)}"
            raise SceneError(f"unknown figure {o!r}; {hint}", where="--only")
    return [f for f in FIGURES if not wanted or f.id in wanted]


def listing() -> list[str]:
    """One line per figure: id, course section, English title, scene files."""
    from .animations import ANIMATIONS, FOLDER

    lines = []
    for f in FIGURES:
        scenes = ", ".join(f"{s}.toml" for s in f.scenes) or "(plot only)"
        lines.append(f"{f.id:<13} §{f.section:<4} {f.title_en}: {scenes}")
    for a in ANIMATIONS:
        scenes = ", ".join(f"{FOLDER}/{s}.toml" for s in a.scenes)
        lines.append(f"{a.id:<13} §{a.section:<4} {a.title_en} (animated): {scenes}")
    return lines


def _skippable(error: OmbrageError) -> bool:
    """Scene errors that mean 'this build lacks something', not 'this file is wrong':
    a key this version does not know yet, a mesh file that is not there (an edited copy
    of the scenes, through $OMBRAGE_FIGURES, may name one)."""
    return ("unknown key" in error.what or "no such mesh file" in error.what
            or (isinstance(error, MeshError) and "no such file" in error.what))


def _command(renders: Renders, panel: Panel, scene_link: str) -> str:
    out = f"{panel.scene}.png"
    cmd = f"ombrage render {scene_link} -o {out}"
    size = renders.size(panel.scene)
    if size is not None:
        cmd += f" --width {size[0]} --height {size[1]}"
    if panel.aov:
        cmd += f" --aov {panel.aov}"
    return cmd


def _assets(scene_file: Path) -> list[Path]:
    """The files a scene file names (meshes, image textures), resolved."""
    from ..io.scene_file import read_document

    doc = read_document(scene_file)
    found = []
    for obj in doc.get("objects", []) if isinstance(doc.get("objects"), list) else []:
        if not isinstance(obj, dict):
            continue
        if isinstance(obj.get("mesh"), str):
            found.append(scene_file.parent / obj["mesh"])
        material = obj.get("material", {})
        if isinstance(material, dict):
            found.extend(scene_file.parent / material[k] for k in TEXTURE_KEYS if isinstance(material.get(k), str))
    return [p.resolve() for p in found]


def _copy(src: Path, dst: Path) -> None:
    dst.parent.mkdir(parents=True, exist_ok=True)
    if dst.exists():
        dst.unlink()
    shutil.copyfile(src, dst)


def _copy_scene(source: Path, name: str, scenes_out: Path, notes: list) -> str:
    """Copies SOURCE/NAME.toml to DIR/scenes/ with the files it names that lie under SOURCE
    (so its relative paths keep working there); returns the link."""
    root = source.resolve()
    scene_file = root / f"{name}.toml"
    _copy(scene_file, scenes_out / scene_file.name)
    for asset in _assets(scene_file):
        if not asset.is_relative_to(root):
            note = f"{name}.toml reads {asset.name} from outside the scenes' folder (not copied)"
            if note not in notes:
                notes.append(note)
            continue
        licence = asset.with_name(f"{asset.stem}_README.txt")         # a mesh's licence travels with it
        for path in (asset, licence):
            rel = path.relative_to(root)
            if path.is_file() and not (scenes_out / rel).exists():
                _copy(path, scenes_out / rel)
    return f"scenes/{scene_file.name}"


def _font_size(height: int) -> int:
    return max(8, int(round(height * 0.055)))


@dataclass
class _Build:
    """What every panel of a build reads: the renders, the scene files' folder, the output."""

    renders: Renders
    source: Path
    out: Path
    can_plot: bool
    saved: set = field(default_factory=set)      # panel keys written by this build


def _plot_panel(fig: Figure, panel: Panel, b: _Build):
    """(image, PanelResult) for a matplotlib panel, sized like the figure's first render."""
    renders = b.renders
    ref = next((p for p in fig.panels if p.scene), None)
    if ref is not None:
        w0, h0 = renders.size(ref.scene) or (renders.scene(ref.scene).render.width,
                                             renders.scene(ref.scene).render.height)
    else:
        w0, h0 = (renders.width, int(round(renders.width * 0.75))) if renders.width else (320, 240)
    img = plots.draw(panel.plot, renders, max(1, int(round(w0 * panel.width))), h0)
    rel = f"panels/{fig.id}_{panel.plot}.png"
    compose.save_png(b.out / rel, img)
    return img, PanelResult(panel, rel, None, None)


def _scene_panel(panel: Panel, b: _Build, notes: list):
    """(image, PanelResult) for a render (or one of its AOVs) or a pipeline stage of a scene."""
    rel = f"panels/{panel.key}.png"
    target = b.out / rel
    if panel.key not in b.saved:
        b.saved.add(panel.key)
        target.parent.mkdir(parents=True, exist_ok=True)
        if panel.stage:
            scene = b.renders.scene(panel.scene)
            image = STAGE_IMAGES[panel.stage](b.renders.stages(panel.scene), scene.render.background)
            compose.save_png(target, image)
        elif panel.aov:
            b.renders[panel.scene].frame.save_aovs(b.out / "panels" / f"{panel.scene}.png", [panel.aov])
        else:
            b.renders[panel.scene].frame.save(target)
    link = _copy_scene(b.source, panel.scene, b.out / "scenes", notes)
    command = None if panel.stage else _command(b.renders, panel, link)
    return compose.read_png(target), PanelResult(panel, rel, link, command)


def _build_figure(fig: Figure, b: _Build) -> FigureResult:
    result = FigureResult(fig)
    start = time.perf_counter()
    rows, tiles = [], []
    for row in fig.rows:
        row_tiles = []
        for panel in row:
            if panel.plot and not b.can_plot:
                result.notes.append(f"plot '{panel.label}' skipped: matplotlib is not installed")
                continue
            img, panel_result = _plot_panel(fig, panel, b) if panel.plot else _scene_panel(panel, b, result.notes)
            result.panels.append(panel_result)
            tiles.append(img)
            row_tiles.append(compose.labelled(img, panel.label, _font_size(img.shape[0])))
        rows.append(row_tiles)
    result.checks = _checks.run_checks(fig, b.renders)
    if tiles:
        compose.save_png(b.out / f"{fig.id}.png", compose.compose(rows))
        result.image = f"{fig.id}.png"
        (b.out / "thumbs").mkdir(exist_ok=True)
        compose.save_png(b.out / "thumbs" / f"{fig.id}.png", compose.thumbnail(tiles, THUMB_WIDTH), optimize=True)
        result.thumbnail = f"thumbs/{fig.id}.png"
    else:
        result.skipped = "; ".join(result.notes) or "nothing to draw"
    result.seconds = time.perf_counter() - start
    return result


def build_gallery(folder: Path, only=(), width=None, list_only=False, *, source=None,
                  progress=None) -> Gallery | list[str]:
    """Renders the course's figures into ``folder``: FIG.png (panels side by side, with
    labels), panels/ (each panel exactly as ``ombrage render`` writes it), thumbs/,
    scenes/ (copies of the scene files and what they read) and index.html (captions in
    French and English, sections, links, the numeric checks).

    only: figure ids (``--only``); width: every panel this wide, heights keeping their
    aspect (``--width``); list_only: only return the figure list (lines to print).
    source: the folder of the figure scenes (default: ``figures_folder()``, the package's).
    progress: an object with ``start(total)`` and ``done()``, told of each figure.
    The animated figures (animations.py) are GIFs: ID.gif.
    Returns a Gallery (its figures' results and checks). Raises SceneError for an
    unknown figure id or a scene file that cannot be rendered; a figure whose scene needs
    a key this version lacks, or a mesh that is not there, is skipped with a warning.
    """
    from .animations import ANIMATIONS

    only = [o.strip() for o in (only.split(",") if isinstance(only, str) else only or ()) if o and o.strip()]
    animated = [a for a in ANIMATIONS if not only or a.id in only]
    still = [o for o in only if o not in {a.id for a in ANIMATIONS}]
    figures = _select(still) if still or not only else []
    if list_only:
        return [line for line in listing() if line.split()[0] in {f.id for f in figures} | {a.id for a in animated}]
    if width is not None and (isinstance(width, bool) or not isinstance(width, int) or width <= 0):
        raise SceneError(f"must be a positive integer, got {width!r}", where="--width")
    source = Path(source) if source is not None else figures_folder()
    if not source.is_dir():
        raise SceneError("the figures' scene files are not there (a folder of scene files is needed: "
                         "the package's gallery/scenes/, or OMBRAGE_FIGURES set to one)", str(source))
    out = Path(folder)
    if out.exists() and not out.is_dir():
        raise SceneError("exists and is not a folder", str(out))
    out.mkdir(parents=True, exist_ok=True)
    can_plot = plots.available()
    if not can_plot and any(p.plot for f in figures for p in f.panels):
        warnings.warn("matplotlib is not installed: the plot panels are skipped "
                      "(pip install matplotlib)", UserWarning)
    start = time.perf_counter()
    build = _Build(Renders(source, width), source, out, can_plot)
    results = []
    if progress is not None:
        progress.start(len(figures) + len(animated))
    for fig in figures:
        try:
            results.append(_build_figure(fig, build))
        except OmbrageError as error:
            if not _skippable(error):
                raise
            warnings.warn(f"figure {fig.id} skipped: {error.line()}", UserWarning)
            results.append(FigureResult(fig, skipped=error.line()))
        if progress is not None:
            progress.done()
    moving = _build_animations(animated, build, progress)
    gallery = Gallery(out, results, time.perf_counter() - start, width, moving)
    from .html import write_index

    write_index(gallery)
    failed = [c for c in gallery.checks if not c.passed]
    if failed:
        warnings.warn(f"{len(failed)} numeric check(s) failed: "
                      + "; ".join(f"{c.figure}: {c.name}: {c.message}" for c in failed), UserWarning)
    return gallery


def _build_animations(animated, b: _Build, progress) -> list:
    """The animated figures (animations.py), each a GIF."""
    from .animations import FOLDER, build_animation

    notes: list = []
    results = []

    def copy(path: Path, name: str) -> str:                 # into scenes/animated/, as in the package
        _copy_scene(b.source / FOLDER, path.stem, b.out / "scenes" / FOLDER, notes)
        return f"scenes/{FOLDER}/{path.stem}.toml"

    for a in animated:
        results.append(build_animation(a, b.source, b.out, b.renders.width, copy))
        if progress is not None:
            progress.done()
    return results
