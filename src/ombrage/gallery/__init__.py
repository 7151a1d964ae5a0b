"""The course as a gallery: every figure that can be rendered, from scene files.

``ombrage figures -o DIR [--only fig10,fig14] [--width W] [--list]`` calls
``build_gallery``. Each rendered panel is one scene file of ``scenes/`` (package data,
installed with ombrage; ``ombrage render`` of it gives the same image); catalogue.py
lists the figures, checks.py the course's numbers checked on the renders, plots.py the
matplotlib plots (optional), stages.py and stage_images.py figure 1's pipeline stages,
compose.py the layout, html.py the index page.
"""

from __future__ import annotations

from .build import Gallery, build_gallery, figures_folder, listing
from .catalogue import FIGURES, Figure, Panel
from .checks import CheckResult, run_checks

__all__ = ["build_gallery", "listing", "figures_folder", "Gallery", "FIGURES", "Figure", "Panel",
           "CheckResult", "run_checks"]
