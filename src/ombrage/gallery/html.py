"""index.html: a static page (no script) showing every figure with its captions in French
and English, the course section, links to the scene files, and the numeric checks."""

from __future__ import annotations

from html import escape
from pathlib import Path

from ..io.images import atomic_write

__all__ = ["write_index", "page"]

STYLE = """
body { font-family: system-ui, sans-serif; max-width: 1100px; margin: 2em auto; padding: 0 1em;
       color: #222; line-height: 1.45; }
h1 { font-size: 1.6em; } h2 { font-size: 1.25em; margin-top: 2.2em; border-bottom: 1px solid #ccc; }
.section { color: #666; font-size: 0.92em; margin-top: -0.5em; }
img.figure { max-width: 100%; height: auto; border: 1px solid #ddd; }
p.fr { margin-bottom: 0.2em; } p.en { color: #444; margin-top: 0.2em; }
table { border-collapse: collapse; font-size: 0.88em; margin: 0.6em 0; }
td, th { border: 1px solid #ddd; padding: 0.2em 0.5em; text-align: left; vertical-align: top; }
code { font-size: 0.9em; background: #f4f4f4; padding: 0 0.2em; }
.pass { color: #11772b; font-weight: bold; } .fail { color: #b00020; font-weight: bold; }
.skipped { color: #a15c00; } nav a { margin-right: 0.6em; white-space: nowrap; }
"""


def _status(status: str) -> str:
    word = {"pass": "OK", "fail": "ÉCHEC / FAIL"}.get(status, status)
    return f'<span class="{escape(status)}">{word}</span>'


def page(gallery) -> str:
    figs = gallery.figures
    rendered = [f for f in figs if not f.skipped]
    checks = gallery.checks
    passed = sum(c.passed for c in checks)
    h = []
    h.append("<!DOCTYPE html>\n<html lang=\"fr\">\n<head>\n<meta charset=\"utf-8\">\n"
             "<title>ombrage : les figures du cours / the course's figures</title>\n"
             f"<style>{STYLE}</style>\n</head>\n<body>\n")
    h.append("<h1>Les figures du cours, rendues par ombrage<br><small>The course's figures, rendered by ombrage"
             "</small></h1>\n")
    size = f" à / at {gallery.width} px de large / wide" if gallery.width else ""
    h.append("<p class=\"fr\">Chaque image vient d'un fichier de scène (lien sous la figure), que l'on peut "
             "ouvrir, modifier et rendre à nouveau avec <code>ombrage render</code> : l'image obtenue est "
             "identique, pixel pour pixel. Galerie régénérée par <code>ombrage figures -o DOSSIER</code>.</p>\n"
             "<p class=\"en\">Every image comes from a scene file (linked under its figure) that you can open, "
             "change and render again with <code>ombrage render</code>: the image you get is the same, pixel "
             "for pixel. Rebuild the gallery with <code>ombrage figures -o DIR</code>.</p>\n")
    h.append(f"<p>{len(rendered)} figure(s){size} en / in {gallery.seconds:.1f} s ; "
             f"contrôles numériques / numeric checks : {passed} / {len(checks)} OK.</p>\n")
    h.append("<nav>" + " ".join(f'<a href="#{escape(f.figure.id)}">{escape(f.figure.id)}</a>' for f in figs)
             + "".join(f' <a href="#{escape(r.animated.id)}">{escape(r.animated.id)}</a>'
                       for r in getattr(gallery, "animations", ())) + "</nav>\n")
    if checks:
        h.append("<h2 id=\"checks\">Contrôles numériques / Numeric checks</h2>\n<table>\n"
                 "<tr><th>figure</th><th>contrôle / check</th><th></th><th>mesure / measured</th></tr>\n")
        for c in checks:
            h.append(f"<tr><td><a href=\"#{escape(c.figure)}\">{escape(c.figure)}</a></td><td>{escape(c.name)}</td>"
                     f"<td>{_status(c.status)}</td><td>{escape(c.message)}</td></tr>\n")
        h.append("</table>\n")
    for f in figs:
        fig = f.figure
        number = f"Figure {int(fig.id[3:])}" if fig.id.startswith("fig") and fig.id[3:].isdigit() else None
        title = f"{number} : {fig.title_fr}" if number else fig.title_fr
        title_en = f"{number}: {fig.title_en}" if number else fig.title_en
        h.append(f"<h2 id=\"{escape(fig.id)}\">{escape(title)} <small>/ {escape(title_en)}</small></h2>\n")
        h.append(f"<p class=\"section\">Cours, section {escape(fig.section)} : {escape(fig.section_fr)} / "
                 f"course section {escape(fig.section)}: {escape(fig.section_en)} "
                 f"&middot; <code>ombrage figures --only {escape(fig.id)}</code></p>\n")
        if f.skipped:
            h.append(f"<p class=\"skipped\">Non rendue / not rendered: {escape(f.skipped)}</p>\n")
        elif f.image:
            h.append(f"<a href=\"{escape(f.image)}\"><img class=\"figure\" src=\"{escape(f.image)}\" "
                     f"alt=\"{escape(fig.title_en)}\"></a>\n")
        h.append(f"<p class=\"fr\" lang=\"fr\">{escape(fig.caption_fr)}</p>\n")
        h.append(f"<p class=\"en\" lang=\"en\">{escape(fig.caption_en)}</p>\n")
        if f.panels:
            h.append("<table>\n<tr><th>panneau / panel</th><th>scène / scene</th><th>image</th>"
                     "<th>la reproduire / reproduce it</th></tr>\n")
            for p in f.panels:
                scene = (f"<a href=\"{escape(p.scene_link)}\">{escape(p.scene_link.rsplit('/', 1)[-1])}</a>"
                         if p.scene_link else "graphique matplotlib / matplotlib plot")
                cmd = (f"<code>{escape(p.command)}</code>" if p.command else
                       "étape interne du rendu / an internal stage of the render: "
                       "<code>ombrage.gallery.stages.pipeline_stages</code>" if p.panel.stage else "")
                h.append(f"<tr><td>{escape(p.panel.label)}</td><td>{scene}</td>"
                         f"<td><a href=\"{escape(p.image)}\">{escape(p.image.rsplit('/', 1)[-1])}</a></td>"
                         f"<td>{cmd}</td></tr>\n")
            h.append("</table>\n")
        for note in f.notes:
            h.append(f"<p class=\"skipped\">{escape(note)}</p>\n")
        for c in f.checks:
            h.append(f"<p>{_status(c.status)} {escape(c.name)} : {escape(c.message)}</p>\n")
    h.append(_animations(gallery))
    h.append("<p class=\"section\">Les commandes se lancent depuis ce dossier : <code>scenes/</code> contient les "
             "fichiers de scène et ce qu'ils lisent (maillages, textures). / Run the commands from this folder: "
             "<code>scenes/</code> holds the scene files and what they read (meshes, textures).</p>\n"
             "</body>\n</html>\n")
    return "".join(h)


def write_index(gallery) -> None:
    text = page(gallery)
    atomic_write(gallery.folder / "index.html", lambda tmp: Path(tmp).write_text(text, encoding="utf-8"))


def _animations(gallery) -> str:
    """The animated figures (GIFs), their captions, scene files and commands."""
    h = []
    for r in getattr(gallery, "animations", ()):
        a = r.animated
        h.append(f"<h2 id=\"{escape(a.id)}\">{escape(a.title_fr)} <small>/ {escape(a.title_en)} "
                 "(animation)</small></h2>\n")
        h.append(f"<p class=\"section\">Cours, section {escape(a.section)} : {escape(a.section_fr)} / "
                 f"course section {escape(a.section)}: {escape(a.section_en)} "
                 f"&middot; <code>ombrage figures --only {escape(a.id)}</code></p>\n")
        h.append(f"<img class=\"figure\" src=\"{escape(r.image)}\" alt=\"{escape(a.title_en)}\">\n")
        h.append(f"<p class=\"fr\" lang=\"fr\">{escape(a.caption_fr)}</p>\n")
        h.append(f"<p class=\"en\" lang=\"en\">{escape(a.caption_en)}</p>\n<table>\n<tr><th>scène / scene</th>"
                 "<th>ses images / its frames</th></tr>\n")
        for link, command in zip(r.scene_links, r.commands):
            h.append(f"<tr><td><a href=\"{escape(link)}\">{escape(link.rsplit('/', 1)[-1])}</a></td>"
                     f"<td><code>{escape(command)}</code></td></tr>\n")
        h.append("</table>\n")
    return "".join(h)
