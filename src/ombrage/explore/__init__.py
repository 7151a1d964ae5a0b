"""The explorer: the course, live, in the browser (``ombrage explore SCENE|MESH``).

Every key of the scene is a control (its ``name`` the key's path), the image follows
each change, a click explains a pixel; ``explore(scene)`` shows the same page in Jupyter.
server.py is the web server, session.py a page's state, controls.py the controls,
frames.py the images, paths.py which files may be read; static/ the page itself.
Needs the ``explore`` extra (starlette, uvicorn, websockets).
"""

from __future__ import annotations

from .app import explore, Running, serve

__all__ = ["explore", "Running", "serve"]
