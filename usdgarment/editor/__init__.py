"""The sketch editor in the browser: ``usdgarment edit STAGE`` (Sec. 3's sketching, drawn).

A local page over the front and back views of the mannequin where strokes are drawn with
the pointer, edited and saved into the stage, and the garment made from them
(``usdgarment process``) is shown: previews, Table 1 and the patterns. Standard library
HTTP server; every asset ships in the package (``static/``), nothing from the network.
"""

from usdgarment.editor.server import make_server, serve
from usdgarment.editor.session import EditSession

__all__ = ["EditSession", "make_server", "serve"]
