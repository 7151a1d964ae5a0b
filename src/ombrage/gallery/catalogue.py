"""The figures of the course the gallery reproduces: what each shows, in French and
English, the section it illustrates, and the scene files (``gallery/scenes/`` of the
package, installed with it) of its panels.

Every rendered panel is one scene file: ``ombrage render NAME.toml`` gives that panel,
pixel for pixel (with ``--aov NAME`` for a lighting-component or depth panel). Plot
panels are drawn with matplotlib (optional) from the course's formulas or from the
renders of the same figure; stage panels (figure 1) from the pipeline's intermediate
arrays (stages.py).
"""

from __future__ import annotations

from dataclasses import dataclass, field

__all__ = ["Panel", "Figure", "FIGURES", "figure_ids", "scene_names"]


@dataclass(frozen=True)
class Panel:
    """One image of a figure: a render of ``scene`` (a scene file's stem), optionally one of
    its AOVs or one of the pipeline's stages on it (``stage``: a name of
    stage_images.STAGE_IMAGES), or a ``plot`` (a function of plots.py), ``width`` panels wide."""

    label: str
    scene: str | None = None
    aov: str | None = None
    plot: str | None = None
    width: float = 1.0
    stage: str | None = None

    @property
    def key(self) -> str:
        """A file-name stem for this panel, unique within the gallery."""
        if self.plot:
            return f"plot_{self.plot}"
        extra = self.aov or self.stage
        return f"{self.scene}.{extra}" if extra else self.scene


@dataclass(frozen=True)
class Entry:
    """What every entry of the gallery has (a figure, an animated figure): its id, the
    course's section, titles and captions in French and English."""

    id: str
    section: str                  # the course's section number, e.g. "4.2"
    section_fr: str
    section_en: str
    title_fr: str
    title_en: str
    caption_fr: str
    caption_en: str


@dataclass(frozen=True)
class Figure(Entry):
    """A figure of the course: rows of panels, captions, the section, the numeric checks."""

    rows: tuple                   # tuple of tuples of Panel
    checks: str | None = None     # name of the function of checks.py for this figure
    notes: tuple = field(default=())

    @property
    def panels(self) -> list[Panel]:
        return [p for row in self.rows for p in row]

    @property
    def scenes(self) -> list[str]:
        """The scene stems this figure renders, in order, each once."""
        seen = []
        for p in self.panels:
            if p.scene and p.scene not in seen:
                seen.append(p.scene)
        return seen


def _sweep(prefix: str, values, label, **kw) -> tuple:
    return tuple(Panel(label(v), f"{prefix}{s}", **kw) for v, s in values)


FIGURES: tuple[Figure, ...] = (
    Figure(
        "fig01", "1", "Introduction à l'illumination", "Introduction to illumination",
        "Les étapes du pipeline graphique", "The stages of the graphics pipeline",
        "Les étapes d'un même rendu (Spot sur un sol), dans l'ordre : les sommets transformés (en blanc ; en rouge "
        "ceux qui sont hors du volume de vue, ici au-delà du plan lointain) ; les triangles après le découpage "
        "(clipping) : en bleu ceux qui passent tels quels, en orange les morceaux des triangles du sol coupés par le "
        "plan lointain (et, hors de l'image, par le plan proche) ; les fragments que garde le z-buffer, colorés par "
        "triangle ; leur profondeur (proche = blanc) ; l'image ombrée. ombrage évalue l'éclairage après la "
        "rastérisation, par pixel (par sommet en ombrage de Gouraud). Vérifié : la profondeur et la couverture des "
        "fragments sont celles de l'image rendue, et aucun morceau ne dépasse le plan lointain.",
        "The stages of one render (Spot on a floor), in order: the transformed vertices (white; red those outside the "
        "view volume, here beyond the far plane); the triangles after clipping: blue those passed on whole, orange the "
        "pieces of the floor's triangles cut by the far plane (and, out of sight, by the near plane); the fragments "
        "the z-buffer keeps, coloured by triangle; their depth (near = white); the shaded image. ombrage evaluates the "
        "lighting after rasterization, per pixel (per vertex with Gouraud shading). Checked: the fragments' depth and "
        "coverage are the rendered image's, and no piece reaches beyond the far plane.",
        ((Panel("sommets / vertices", "fig01_pipeline", stage="vertices"),
          Panel("triangles découpés / clipped", "fig01_pipeline", stage="triangles"),
          Panel("fragments par triangle / by triangle", "fig01_pipeline", stage="fragments"),
          Panel("profondeur / depth", "fig01_pipeline", aov="depth"),
          Panel("image ombrée / shaded", "fig01_pipeline")),),
        checks="fig01",
    ),
    Figure(
        "fig02", "1", "Introduction à l'illumination", "Introduction to illumination",
        "Ombrage et texture", "Shading and texture",
        "Le même objet (Spot, la vache de Keenan Crane) : ombré par le seul modèle d'éclairage, puis la "
        "texture seule (l'image plaquée, sans éclairage), puis les deux : la texture module p_a et p_d.",
        "The same object (Spot, Keenan Crane's cow): shaded by the lighting model alone, then the texture "
        "alone (the image pasted on, no lighting), then both: the texture modulates p_a and p_d.",
        ((Panel("ombrage / shading", "fig02_shaded"), Panel("texture seule / texture only", "fig02_texture"),
          Panel("ombrage + texture / both", "fig02_shaded_textured")),),
    ),
    Figure(
        "fig03", "2", "Définitions fondamentales", "Fundamental definitions",
        "Illumination, éclairement et ombrage", "Illumination, irradiance (éclairement) and shading",
        "L'illumination transporte la lumière des sources (les petites sphères) vers les objets. À gauche, "
        "l'éclairement : la lumière qui arrive en chaque point, E = I_a + Σ F_a S I_l max(0, N.L), rendue "
        "sur des surfaces blanches (p_a = p_d = 1, p_s = 0) ; il dépend des sources, de la position et de la "
        "normale, pas du matériau. Au milieu, l'ombrage : la lumière que chaque point renvoie vers l'œil, "
        "I = p_a I_a + p_d Σ(...) + p_s Σ(...), avec les vrais matériaux. À droite, sa part spéculaire, la "
        "seule qui dépend de la position de l'œil. Vérifié : en chaque pixel éclairé, ambiant + diffus = "
        "p_d E, avec le p_d d'un des matériaux.",
        "Illumination carries the light from the sources (the small spheres) to the objects. Left: the "
        "irradiance (éclairement), the light arriving at each point, E = I_a + Σ F_a S I_l max(0, N.L), "
        "rendered on white surfaces (p_a = p_d = 1, p_s = 0); it depends on the lights, the position and the "
        "normal, not on the material. Middle: the shading, the light each point sends back to the eye, "
        "I = p_a I_a + p_d Σ(...) + p_s Σ(...), with the real materials. Right: its specular part, the only "
        "one that depends on where the eye is. Checked: at every lit pixel, ambient + diffuse = p_d E, with "
        "the p_d of one of the materials.",
        ((Panel("éclairement E / arriving light", "fig03_arriving"),
          Panel("ombrage / light leaving", "fig03_shaded"),
          Panel("part spéculaire / specular part", "fig03_shaded", aov="specular")),),
        checks="fig03",
    ),
    Figure(
        "fig04", "3", "Sources de lumière", "Light sources",
        "Les types de sources lumineuses", "The types of light sources",
        "La même scène sous chaque type de source : ambiante (ni position ni direction), ponctuelle "
        "isotrope, ponctuelle anisotrope (S = cos^e de l'angle à l'axe), directionnelle (rayons "
        "parallèles), projecteur (un cône) et étendue (un rectangle échantillonné). Une petite sphère "
        "émissive marque la position de la source ; des tiges montrent son axe ou, pour la source "
        "directionnelle, la direction des rayons.",
        "The same scene under each type of source: ambient (no position, no direction), isotropic point, "
        "anisotropic point (S = cos^e of the angle to the axis), directional (parallel rays), spot (a cone) "
        "and extended (a sampled rectangle). A small emissive sphere marks where the light is; rods show "
        "its axis or, for the directional light, the direction of the rays.",
        ((Panel("ambiante / ambient", "fig04_ambient"), Panel("ponctuelle / point", "fig04_point"),
          Panel("ponctuelle anisotrope / anisotropic", "fig04_point_anisotropic")),
         (Panel("directionnelle / directional", "fig04_directional"), Panel("projecteur / spot", "fig04_spot"),
          Panel("étendue / area", "fig04_area"))),
    ),
    Figure(
        "spot", "3", "Sources de lumière : projecteur", "Light sources: spot",
        "Projecteur : angle du cône et concentration", "Spot light: cone angle and concentration",
        "En haut, le demi-angle du cône (cutoff) de 10 à 45 degrés, exposant 2 ; en bas, le facteur de "
        "concentration S = max(0, -L.D)^e de 0 à 100, cône de 40 degrés. La sphère blanche marque le projecteur.",
        "Top: the cone's half-angle (cutoff) from 10 to 45 degrees, exponent 2. Bottom: the concentration "
        "S = max(0, -L.D)^e from 0 to 100, a 40 degree cone. The white sphere marks the spot.",
        (_sweep("spot_cutoff_", [(10, "10"), (20, "20"), (30, "30"), (45, "45")], lambda v: f"cutoff = {v}°"),
         _sweep("spot_exponent_", [(0, "000"), (5, "005"), (20, "020"), (100, "100")],
                lambda v: f"exposant / exponent = {v}")),
    ),
    Figure(
        "attenuation", "3", "Sources de lumière : atténuation", "Light sources: attenuation",
        "Atténuation avec la distance", "Attenuation with distance",
        "F_a(d) = 1 / (c + l d + q d^2) multiplie les termes diffus et spéculaire d'une source ponctuelle "
        "(la sphère blanche, à gauche). Ligne 1 : la constante c divise tout uniformément (c = 2 : moitié, "
        "vérifié ci-dessous) ; ligne 2 : le terme linéaire l ; ligne 3 : le terme quadratique q, qui "
        "assombrit le plus vite les objets lointains.",
        "F_a(d) = 1 / (c + l d + q d^2) scales the diffuse and specular terms of a point light (the white "
        "sphere, left). Row 1: the constant c divides everything evenly (c = 2: half, checked below); "
        "row 2: the linear term l; row 3: the quadratic term q, which darkens far objects fastest.",
        (_sweep("attenuation_constant_", [(1, "1"), (2, "2"), (4, "4")], lambda v: f"c = {v}"),
         _sweep("attenuation_linear_", [(0.5, "0p5"), (1, "1"), (2, "2")], lambda v: f"c = 1, l = {v}"),
         _sweep("attenuation_quadratic_", [(0.5, "0p5"), (1, "1"), (2, "2")], lambda v: f"c = 1, q = {v}")),
        checks="attenuation",
    ),
    Figure(
        "fig05", "4.2", "Lumière ambiante", "Ambient light",
        "Réflexion ambiante, p_a de 0 à 1", "Ambient reflection, p_a from 0 to 1",
        "Une sphère sous la seule lumière ambiante (I_a = 1) : I_p = p_a I_a est la même en tout point, "
        "la sphère n'est qu'un disque uniforme qui s'éclaircit avec p_a ; aucune forme 3D n'est visible.",
        "A sphere under ambient light only (I_a = 1): I_p = p_a I_a is the same at every point, so the "
        "sphere is a uniform disc that brightens with p_a; no 3D shape shows.",
        (_sweep("fig05_pa_", [(v, f"{v:.2f}") for v in (0.0, 0.25, 0.5, 0.75, 1.0)], lambda v: f"p_a = {v:g}"),),
        checks="fig05",
    ),
    Figure(
        "fig06", "4.3", "Réflexion diffuse (Lambert)", "Diffuse reflection (Lambert)",
        "La loi du cosinus : l'énergie répartie", "The cosine law: the energy spread out",
        "Un faisceau étroit (des rayons presque parallèles) éclaire un sol vu de dessus, sous une incidence θ "
        "de 0 à 60 degrés. Le même flux couvre une tache 1 / cos θ fois plus grande, donc chaque point reçoit "
        "cos θ fois la lumière : I_p = p_d I_l cos θ. À droite, mesurées sur les rendus, la luminosité au "
        "centre de la tache et sa surface, contre cos θ et 1 / cos θ. Vérifié : chaque pixel de la tache vaut "
        "p_d F_a S I_l cos θ, et la somme sur la tache (l'énergie reçue) est la même à chaque angle.",
        "A narrow beam (nearly parallel rays) lights a floor seen from above, at an incidence θ from 0 to 60 "
        "degrees. The same flux covers a patch 1 / cos θ times larger, so each point gets cos θ times the "
        "light: I_p = p_d I_l cos θ. Right: measured on the renders, the brightness at the patch's centre "
        "and its area, against cos θ and 1 / cos θ. Checked: every pixel of the patch is p_d F_a S I_l "
        "cos θ, and the sum over the patch (the energy received) is the same at every angle.",
        (_sweep("fig06_theta_", [(v, f"{v:02d}") for v in (0, 30, 45, 60)], lambda v: f"θ = {v}°")
         + (Panel("cos θ", plot="cosine_law", width=1.5),),),
        checks="fig06",
    ),
    Figure(
        "fig07", "4.3", "Réflexion diffuse (Lambert)", "Diffuse reflection (Lambert)",
        "Réflexion diffuse, p_d de 0 à 1 (p_a = 0)", "Diffuse reflection, p_d from 0 to 1 (p_a = 0)",
        "Lambert seul, I_p = p_d I_l max(0, N.L), une source directionnelle I_l = 1 : la forme apparaît "
        "grâce à l'ombrage. Le point le plus clair, où N fait face à la lumière, vaut p_d I_l.",
        "Lambert alone, I_p = p_d I_l max(0, N.L), a directional light I_l = 1: the shape shows through "
        "the shading. The brightest point, where N faces the light, is p_d I_l.",
        (_sweep("fig07_pd_", [(v, f"{v:.2f}") for v in (0.0, 0.25, 0.5, 0.75, 1.0)], lambda v: f"p_d = {v:g}"),),
        checks="fig07",
    ),
    Figure(
        "fig08", "4.4", "Réflexion spéculaire", "Specular reflection",
        "Spéculaire de Phong, brillance n de 1 à 200", "Phong specular, shininess n from 1 to 200",
        "I_s = p_s I_l max(0, R.V)^n. Un n faible donne une tache large et terne (surface rugueuse), un n "
        "élevé une tache petite et vive (surface lisse). À droite, cos(θ')^n en coordonnées polaires pour "
        "les mêmes n : la distribution de la lumière réfléchie autour de la direction miroir R.",
        "I_s = p_s I_l max(0, R.V)^n. A small n gives a wide, dull highlight (a rough surface), a large n a "
        "small, sharp one (a smooth surface). Right: cos(θ')^n in polar coordinates for the same n, the "
        "distribution of the reflected light around the mirror direction R.",
        (_sweep("fig08_n_", [(v, f"{v:03d}") for v in (1, 5, 20, 50, 200)], lambda v: f"n = {v}")
         + (Panel("cos(θ')^n", plot="phong_lobes", width=1.5),),),
    ),
    Figure(
        "fig09", "4.4", "Réflexion spéculaire : Blinn-Phong", "Specular reflection: Blinn-Phong",
        "Phong contre Blinn-Phong", "Phong against Blinn-Phong",
        "Avec le même n, la tache de Blinn-Phong (N.H)^n est plus large que celle de Phong (R.V)^n, car "
        "l'angle (N, H) vaut environ la moitié de l'angle (R, V) ; l'exposant n' = 4n la fait coïncider. "
        "En bas, un sol vu en incidence rasante : la tache de Blinn-Phong s'allonge vers l'observateur, "
        "comme un reflet sur l'eau, celle de Phong reste ronde.",
        "With the same n, the Blinn-Phong highlight (N.H)^n is wider than Phong's (R.V)^n, since the "
        "angle (N, H) is about half the angle (R, V); the exponent n' = 4n matches it. Bottom: a floor at a "
        "grazing angle: the Blinn-Phong highlight stretches towards the viewer, like a reflection on water, "
        "Phong's stays round.",
        ((Panel("Phong, n = 32", "fig09_sphere_phong"), Panel("Blinn-Phong, n = 32", "fig09_sphere_blinn"),
          Panel("Blinn-Phong, n = 4 x 32", "fig09_sphere_blinn_4n")),
         (Panel("Phong, n = 32", "fig09_floor_phong"), Panel("Blinn-Phong, n = 32", "fig09_floor_blinn"),
          Panel("Blinn-Phong, n = 4 x 32", "fig09_floor_blinn_4n"))),
        checks="fig09",
    ),
    Figure(
        "fig10", "4.5", "Modèle complet", "The full model",
        "Les composantes du modèle d'éclairage", "The components of the lighting model",
        "Une seule sphère, un seul rendu : les termes ambiant p_a I_a, diffus p_d I_l (N.L) et "
        "spéculaire p_s I_l (N.H)^n (les AOV du rendu), puis leur somme, l'image totale. La somme est "
        "vérifiée égale au total avant écrêtage à [0, 1].",
        "One sphere, one render: the ambient p_a I_a, diffuse p_d I_l (N.L) and specular p_s I_l (N.H)^n "
        "terms (the render's AOVs), then their sum, the total image. The sum is checked to equal the total "
        "before clamping to [0, 1].",
        ((Panel("ambiante / ambient", "fig10_components", aov="ambient"),
          Panel("diffuse", "fig10_components", aov="diffuse"),
          Panel("spéculaire / specular", "fig10_components", aov="specular"),
          Panel("total", "fig10_components")),),
        checks="fig10",
    ),
    Figure(
        "colour", "4.6", "Modèle coloré, sources multiples (4.6, 5.4)", "Coloured model, several lights (4.6, 5.4)",
        "Le modèle coloré", "The coloured model",
        "Chaque canal R, V, B est calculé séparément et les sources s'additionnent. À gauche, trois "
        "sources colorées sur une sphère blanche ; au milieu, trois projecteurs rouge, vert et bleu sur un "
        "sol blanc : rouge + vert = jaune, vert + bleu = cyan, bleu + rouge = magenta, les trois = blanc ; "
        "à droite, des sphères rouge, verte, bleue et blanche sous une lumière jaune (sans bleu) : la "
        "sphère bleue reste sombre.",
        "Each channel R, G, B is computed on its own and the lights add up. Left: three coloured lights on "
        "a white sphere. Middle: red, green and blue spots on a white floor: red + green = yellow, "
        "green + blue = cyan, blue + red = magenta, all three = white. Right: red, green, blue and white "
        "spheres under a yellow light (no blue): the blue sphere stays dark.",
        ((Panel("3 sources colorées / 3 coloured lights", "colour_lights"),
          Panel("synthèse additive / additive mixing", "colour_spots"),
          Panel("lumière jaune / yellow light", "colour_materials")),),
    ),
    Figure(
        "transparency", "4.6", "Autres modèles et effets : transparence", "Other models and effects: transparency",
        "Transparence", "Transparency",
        "I_final = t I(P) + (1 - t) I(derrière P) : une vitre d'opacité t de 0 (invisible) à 1 (opaque) "
        "devant une sphère opaque et un mur en damier. Le mélange est vérifié pixel par pixel à partir des "
        "images t = 0 (ce qui est derrière) et t = 1 (la vitre seule).",
        "I_final = t I(P) + (1 - t) I(behind P): a pane of opacity t from 0 (invisible) to 1 (opaque) in "
        "front of an opaque sphere and a checkered wall. The blend is checked pixel by pixel against the "
        "t = 0 (what is behind) and t = 1 (the pane alone) images.",
        (_sweep("transparency_t_", [(v, f"{v:.2f}") for v in (0.0, 0.25, 0.5, 0.75, 1.0)], lambda v: f"t = {v:g}"),),
        checks="transparency",
    ),
    Figure(
        "halo", "4.6", "Autres modèles et effets : halo", "Other models and effects: halo",
        "Halo", "Halo",
        "Une lumière diffuse autour d'une source ou d'un objet brillant. À gauche, le halo d'une source "
        "ponctuelle (sa position est marquée) ; puis un objet lumineux dont la couleur et l'intensité "
        "croissent avec l'épaisseur traversée, de densité 1 puis 4.",
        "A diffuse glow around a light source or a bright object. Left: the halo of a point light (its "
        "position is marked); then a glowing object whose colour and intensity grow with the thickness "
        "the eye looks through, density 1 then 4.",
        ((Panel("halo d'une source / light halo", "halo_light"),
          Panel("objet lumineux / glowing object, densité 1", "halo_object_1"),
          Panel("densité / density 4", "halo_object_4")),),
    ),
    Figure(
        "fig11", "5", "Modèles d'ombrage", "Shading models",
        "Les familles de modèles d'ombrage", "The families of shading models",
        "Les modèles locaux, ceux que rend ombrage : plat, Gouraud et Phong sur un même tore, grossier (12 x 6, en "
        "haut) puis fin (96 x 48, au milieu). Sur le maillage grossier, l'ombrage plat montre les facettes, Gouraud "
        "lisse les couleurs mais déforme les reflets, Phong les place bien ; sur le maillage fin, les trois se "
        "rapprochent (vérifié : l'écart moyen au maillage fin diminue de plat à Gouraud à Phong). En bas, ce que « "
        "local » veut dire : chaque objet est éclairé comme s'il était seul, et la sphère ne projette aucune ombre "
        "(vérifié : le sol est le même, pixel pour pixel, avec et sans elle). Les modèles globaux (lancer de rayons, "
        "radiosité), qui calculent les ombres portées et les réflexions entre objets, ne sont pas rendus ici.",
        "The local models, the ones ombrage renders: flat, Gouraud and Phong on the same torus, coarse (12 x 6, top) "
        "then fine (96 x 48, middle). On the coarse mesh, flat shading shows the facets, Gouraud smooths the colours "
        "but distorts the highlights, Phong puts them where they belong; on the fine mesh the three come close "
        "(checked: the mean difference to the fine mesh shrinks from flat to Gouraud to Phong). Bottom: what \"local\" "
        "means: each object is lit as if it were alone, and the sphere casts no shadow (checked: the floor is the "
        "same, pixel for pixel, with and without it). The global models (ray tracing, radiosity), which compute cast "
        "shadows and reflections between objects, are not rendered here.",
        tuple(tuple(Panel(f"{label}, {size}", f"fig11_{mesh}_{shading}")
                    for shading, label in (("flat", "plat / flat"), ("gouraud", "Gouraud"), ("phong", "Phong")))
              for mesh, size in (("coarse", "12 x 6"), ("fine", "96 x 48")))
        + ((Panel("local : le sol seul / the floor alone", "fig11_local_floor"),
          Panel("avec une sphère : pas d'ombre / no shadow", "fig11_local_sphere")),),
        checks="fig11",
    ),
    Figure(
        "shadows", "5", "Au-delà du modèle local", "Beyond the local model",
        "Ombres portées", "Cast shadows",
        "Le modèle local ignore les autres objets : à gauche, la sphère et le cube n'arrêtent pas la lumière et le "
        "sol est éclairé sous eux. Au milieu, la même scène avec des ombres portées (shadows = true sur la source, "
        "docs/shadows.md) : un point du sol que la sphère cache à la source ne reçoit que le terme ambiant "
        "(vérifié : aucune lumière de la source là où le segment vers elle traverse la sphère). À droite, la source "
        "ponctuelle remplacée par un carré de 16 échantillons au même endroit : chaque point voit une partie du "
        "carré, V est cette part, d'où une pénombre, large loin de l'objet qui fait ombre, nulle là où le cube "
        "touche le sol (vérifié : la lumière diffuse y est entre zéro et celle du modèle local).",
        "The local model ignores the other objects: left, the sphere and the cube do not stop the light and the "
        "floor is lit beneath them. Middle: the same scene with cast shadows (shadows = true on the light, "
        "docs/shadows.md): a point of the floor that the sphere hides from the light gets the ambient term alone "
        "(checked: no light from the source where the segment to it crosses the sphere). Right: the point light "
        "replaced by a square of 16 samples in the same place: each point sees part of the square, V is that share, "
        "hence a penumbra, wide far from the caster, none where the cube touches the floor (checked: the diffuse "
        "light there lies between none and the local model's).",
        ((Panel("modèle local / local model", "shadows_local"),
          Panel("ombres portées, source ponctuelle / cast shadows, point light", "shadows_point"),
          Panel("source étendue : pénombre / extended source: penumbra", "shadows_area")),),
        checks="shadows",
    ),
    Figure(
        "fig12", "5.1", "Ombrage plat (Lambert)", "Flat (Lambert) shading",
        "Ombrage plat et bandes de Mach", "Flat shading and Mach bands",
        "À gauche, une sphère en ombrage plat : une seule valeur par facette. Au milieu, un escalier de "
        "bandes grises uniformes ; à droite, son profil mesuré sur le rendu (des marches parfaitement "
        "plates) et le profil perçu selon un modèle de l'inhibition latérale de l'œil (convolution par "
        "une différence de gaussiennes) : l'œil exagère chaque transition, d'où les bandes de Mach.",
        "Left: a sphere with flat shading, one value per facet. Middle: a staircase of uniform grey strips; "
        "right: its profile measured on the render (perfectly flat steps) and the profile perceived "
        "according to a model of the eye's lateral inhibition (a difference-of-Gaussians convolution): the "
        "eye exaggerates each transition, hence the Mach bands.",
        ((Panel("ombrage plat / flat shading", "fig12_flat_sphere"),
          Panel("escalier / staircase", "fig12_mach_steps"),
          Panel("profil mesuré et perçu / measured and perceived", plot="mach_profile", width=1.5)),),
        checks="fig12",
    ),
    Figure(
        "fig13", "5.2", "Ombrage de Gouraud", "Gouraud shading",
        "Ombrage de Gouraud", "Gouraud shading",
        "L'éclairage est calculé aux sommets puis les couleurs sont interpolées. Sur une sphère fine le "
        "résultat est lisse ; sur une sphère grossière (16 x 8), si le centre du reflet tombe au milieu "
        "d'une facette, loin des sommets, le reflet est perdu ; s'il tombe sur un sommet, il est étalé "
        "en étoile sur les facettes voisines.",
        "Lighting is computed at the vertices, then the colours are interpolated. On a fine sphere the "
        "result is smooth; on a coarse sphere (16 x 8), when the highlight's centre falls inside a facet, "
        "far from the vertices, the highlight is lost; when it falls on a vertex, it is smeared into a star "
        "over the neighbouring facets.",
        ((Panel("sphère fine / fine sphere", "fig13_fine"),
          Panel("reflet dans une facette : perdu / lost", "fig13_coarse_facet"),
          Panel("reflet sur un sommet : étalé / smeared", "fig13_coarse_vertex")),),
    ),
    Figure(
        "fig14", "5.3", "Ombrage de Phong", "Phong shading",
        "Ombrage de Phong", "Phong shading",
        "Les normales sont interpolées et l'éclairage est calculé à chaque pixel : sur la même sphère "
        "grossière et sous les mêmes lumières que la figure 13, le reflet est à sa place, qu'il tombe dans "
        "une facette ou sur un sommet (vérifié : même position que sur la sphère fine).",
        "Normals are interpolated and lighting is computed at every pixel: on the same coarse sphere and "
        "under the same lights as figure 13, the highlight is where it belongs, whether it falls inside a "
        "facet or on a vertex (checked: the same position as on the fine sphere).",
        ((Panel("sphère fine / fine sphere", "fig14_fine"),
          Panel("reflet dans une facette / inside a facet", "fig14_coarse_facet"),
          Panel("reflet sur un sommet / on a vertex", "fig14_coarse_vertex")),),
        checks="fig14",
    ),
    Figure(
        "shading", "5", "Modèles d'ombrage", "Shading models",
        "Plat, Gouraud et Phong sur un même maillage", "Flat, Gouraud and Phong on one mesh",
        "Spot (5 856 triangles) en ombrage plat, de Gouraud et de Phong ; en bas, la tête de près, où les "
        "triangles font plusieurs pixels : facettes de l'ombrage plat, reflets flous et irréguliers de Gouraud, "
        "reflets nets de Phong.",
        "Spot (5,856 triangles) with flat, Gouraud and Phong shading; bottom: the head close up, where "
        "triangles are several pixels wide: the facets of flat shading, Gouraud's blurred, uneven "
        "highlights, Phong's sharp ones.",
        ((Panel("plat / flat", "shading_spot_flat"), Panel("Gouraud", "shading_spot_gouraud"),
          Panel("Phong", "shading_spot_phong")),
         (Panel("plat / flat", "shading_spot_flat_closeup"), Panel("Gouraud", "shading_spot_gouraud_closeup"),
          Panel("Phong", "shading_spot_phong_closeup"))),
    ),
    Figure(
        "fig15", "6.1", "Interpolation linéaire 1D", "1D linear interpolation",
        "Interpolation linéaire 1D et ses fonctions de base", "1D linear interpolation and its basis functions",
        "f(t) = (1 - t) f_i + t f_j entre x_i et x_j, t = (x - x_i) / (x_j - x_i) ; c'est une combinaison "
        "des deux fonctions de base 1 - t (1 en x_i, 0 en x_j) et t (0 en x_i, 1 en x_j).",
        "f(t) = (1 - t) f_i + t f_j between x_i and x_j, t = (x - x_i) / (x_j - x_i); it is a combination "
        "of the two basis functions 1 - t (1 at x_i, 0 at x_j) and t (0 at x_i, 1 at x_j).",
        ((Panel("f(t) et ses fonctions de base / and its basis functions", plot="lerp_basis", width=2.0),),),
    ),
    Figure(
        "fig16", "6.2", "Interpolation linéaire 2D (triangles)", "2D linear interpolation (triangles)",
        "Interpolation barycentrique des couleurs", "Barycentric interpolation of colours",
        "Un triangle dont les sommets sont rouge, vert et bleu : chaque pixel vaut w_i f_i + w_j f_j + "
        "w_k f_k, les w étant les rapports d'aires. Vérifié pixel par pixel contre un calcul direct des "
        "coordonnées barycentriques.",
        "A triangle with red, green and blue corners: each pixel is w_i f_i + w_j f_j + w_k f_k, the w "
        "being ratios of areas. Checked pixel by pixel against a direct computation of the barycentric "
        "coordinates.",
        ((Panel("couleurs aux sommets / vertex colours", "fig16_barycentric"),),),
        checks="fig16",
    ),
    Figure(
        "perspective", "6.3", "Interpolation en projection perspective", "Interpolation under perspective",
        "Correction de perspective", "Perspective correction",
        "Un sol en damier fait de deux grands triangles, vu en perspective. À gauche, l'interpolation "
        "corrigée (1/z et q/z interpolés, puis divisés) : les lignes restent droites et convergent. Au "
        "milieu, l'interpolation linéaire en espace écran : le damier se tord le long de la diagonale des "
        "deux triangles. À droite, la même erreur sur un sol découpé en 8 x 8 : elle diminue sans disparaître.",
        "A checkerboard floor made of two large triangles, seen in perspective. Left: perspective-correct "
        "interpolation (1/z and q/z interpolated, then divided): lines stay straight and converge. Middle: "
        "screen-space linear interpolation: the board bends along the diagonal between the two triangles. "
        "Right: the same error on a floor cut into 8 x 8: it shrinks but does not vanish.",
        ((Panel("corrigée / perspective-correct", "perspective_correct"),
          Panel("espace écran / screen-space", "perspective_affine"),
          Panel("espace écran, 8 x 8 / screen-space, 8 x 8", "perspective_affine_subdivided")),),
        checks="perspective",
    ),
)


def figure_ids() -> list[str]:
    return [f.id for f in FIGURES]


def scene_names() -> list[str]:
    """Every scene stem the catalogue renders."""
    return [s for f in FIGURES for s in f.scenes]
