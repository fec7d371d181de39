"""bedload: the bed-load DEM of Gotoh & Sakai (2000), native and in YADE and LIGGGHTS."""

from ._version import __version__

from .errors import BedloadError  # noqa: E402
from .scene import Scene, load_scene  # noqa: E402
from .stability import stability  # noqa: E402
from .results import Result, open_result  # noqa: E402
from .engines import run  # noqa: E402

__all__ = ["Scene", "load_scene", "stability", "run", "open_result", "Result",
           "BedloadError", "__version__"]
