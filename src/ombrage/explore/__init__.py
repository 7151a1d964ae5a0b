"""The explorer: the course, live, in the browser (``ombrage explore SCENE|MESH``).

Every key of the scene is a control (its ``name`` the key's path), the image follows
each change, a click explains a pixel; ``explore(scene)`` shows the same page in Jupyter.
server.py is the web server, session.py a page's state, controls.py the controls,
frames.py the images, paths.py which files may be read; static/ the page itself.
Needs the ``explore`` extra (starlette, uvicorn, websockets).
"""

from __future__ import annotations

import sys
import types

from .app import Running, explore, serve

__all__ = ["Running", "explore", "serve"]


class _Callable(types.ModuleType):
    """``ombrage.explore(scene)``: once this subpackage is imported, ``ombrage.explore`` is
    the module, so the module calls ``explore``."""

    def __call__(self, *args, **kwargs):
        return explore(*args, **kwargs)


sys.modules[__name__].__class__ = _Callable
