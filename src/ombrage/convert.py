"""``ombrage convert SCENE|MESH -o OUT.glb|OUT.gltf [--camera NAME]``: any scene as glTF 2.0.

The written file renders in ombrage as the scene does, bit for bit; what other glTF
viewers will not show of it (io/gltf_writer.limits: halos, ambient lights, the course's
attenuations, Phong reflection...) is said, one ``note:`` line each, on stderr (by cli.py).
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["add_parser", "run", "convert"]


def add_parser(commands) -> None:
    p = commands.add_parser("convert", help="write a scene (or a glTF, or a mesh) as glTF 2.0",
                            description="Write SCENE (.toml/.json), a glTF or a mesh as OUT (.glb, or .gltf with "
                            "its data inside): meshes, materials, the camera and KHR_lights_punctual lights. "
                            "ombrage renders OUT as it renders SCENE; a note says what other viewers will not show.")
    p.add_argument("input", metavar="SCENE|MESH")
    p.add_argument("-o", "--output", required=True, metavar="OUT", help="glTF file to write (.glb or .gltf)")
    p.add_argument("--camera", metavar="NAME", help="a glTF input's camera to look through (default: its first)")


def convert(source, output, camera: str | None = None) -> list:
    """Writes the scene of ``source`` to the glTF file ``output``; returns the lines of what
    other viewers will not show (io/gltf_writer.limits). SceneError for bad input or an
    output that would overwrite an input."""
    import os

    from .errors import SceneError
    from .io.gltf_writer import limits, write_gltf
    from .io.scene_file import load_scene

    source, output = Path(source), Path(output)
    if output.suffix.lower() not in (".glb", ".gltf"):
        raise SceneError(f"unknown glTF file type {output.suffix or '(none)'!r}: expected .glb or .gltf", str(output))
    if output.is_dir():
        raise SceneError("is a directory, not a glTF file", str(output))
    if not output.parent.is_dir():
        raise SceneError(f"the output folder {str(output.parent)!r} does not exist", str(output))
    scene = load_scene(source, camera=camera)
    for used in [str(source)] + [f.path for f in scene.inputs]:
        try:
            same = os.path.samefile(output, used)
        except (OSError, ValueError):
            same = False
        if same:
            raise SceneError(f"refusing to overwrite {used}, an input of the scene", str(output))
    write_gltf(scene, output)
    return limits(scene)


def run(args) -> list:
    """Converts; returns the lines for the command line to print (cli.py prints)."""
    notes = convert(args.input, args.output, args.camera)
    lines = [f"note: {args.output}: other glTF viewers will not show {line}" for line in notes]
    if notes:
        lines.append(f"note: {args.output}: ombrage renders it as the scene all the same (it reads the course's "
                     "values back from the file's extras)")
    return lines
