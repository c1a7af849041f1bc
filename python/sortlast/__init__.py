"""sortlast: sort-last image compositing on an MPI communicator (mpi4py).

Every rank holds a full-size image of premultiplied pixels (colour already multiplied by the
opacity, opacity last) as a NumPy array; composite() blends them with "over" in visibility
order and returns the result on the root rank.

    from mpi4py import MPI
    import numpy as np, sortlast
    image = np.zeros((480, 640, 4), np.float32)   # each rank draws its part, premultiplied
    final = sortlast.composite(image, order=None, method="radixk-auto")
    if final is not None: ...                      # rank 0
"""

from . import _core, _settings
from ._core import Error
from ._core import Compositor as _CoreCompositor
from ._core import formats as _formats

__all__ = ["Compositor", "composite", "Error", "FORMATS", "format_of", "options_table", "Renderer", "render",
           "settings_table", "write_png"]

# Pixel formats: name -> (channels, NumPy dtype name), from the library's one table. rgbaz32 is
# RGBA + depth, composited by depth (the nearest fragment wins; no order needed).
FORMATS = _formats()

# Arrays with no format of their own, composited through the float32 format of as many channels
# (one conversion each way; the result has the input's dtype).
_WIDENED = {(4, "float64"): "rgba32", (5, "float64"): "rgbaz32"}


def format_of(image):
    """The pixel format of an (H, W, C) array: its channel count and dtype; ValueError if none fits."""
    shape, dtype = getattr(image, "shape", ()), str(getattr(image, "dtype", type(image).__name__))
    for name, (channels, type_name) in FORMATS.items():
        if len(shape) == 3 and shape[2] == channels and dtype == type_name:
            return name
    kinds = {}
    for channels, type_name in FORMATS.values():
        kinds.setdefault(channels, []).append(type_name)
    expected = ", ".join(f"(H, W, {c}) {' or '.join(types)}" for c, types in sorted(kinds.items()))
    raise ValueError(f"image of shape {tuple(shape)} and dtype {dtype} is no pixel format: expected {expected}")


def _handle(comm):
    """The Fortran handle of an mpi4py communicator (MPI.COMM_WORLD when comm is None)."""
    from mpi4py import MPI

    if comm is None:
        comm = MPI.COMM_WORLD
    if not isinstance(comm, MPI.Comm):
        raise TypeError(f"comm must be an mpi4py communicator, not {type(comm).__name__}")
    return comm.py2f()


class Compositor:
    """A compositor of width x height images of one format on `comm`, reused across frames.

    Made collectively (every rank with the same arguments). The keyword `options` are the rows of
    the library's options table (`options_table()`, docs/options.md): method, parts, remainder,
    radix, wire, rounding and background, each as its row's type (a str, a number, a bool or a
    sequence; None for a list is an empty one). `background`, if given, is one premultiplied value
    per channel composited behind the result. A bad or differing value on any rank raises the
    same Error on every rank.
    """

    def __init__(self, comm, width, height, format="rgba32", **options):
        handle = _handle(comm)
        try:
            texts = _settings.texts(options_table(), options)
        except (TypeError, ValueError) as e:
            _CoreCompositor.refuse_creation(handle, str(e))  # raises on every rank
        self._core = _CoreCompositor(handle, width, height, str(format), texts)

    def composite(self, image, order=None, root=0, keep_distributed=False):
        """Composites this rank's (H, W, C) array with every other rank's, collectively.

        `order` lists the ranks front to back (None: rank order). Returns a new array on `root`
        (of shape (0, 0, C) for a 0 x 0 compositor) and None elsewhere. With keep_distributed,
        nothing is gathered: every rank gets (piece, region), region a dict of x0, y0, x1, y1,
        phase, stride, rows and piece the (y1 - y0, x1 - x0, C) pixels of its rectangle, of which
        those whose index y * width + x (whose row y, when rows) is congruent to phase modulo
        stride are this rank's part of the result (the others are zero). A C-contiguous array of the format's dtype is read without
        a copy. A bad image, order, root or keep_distributed on any rank raises the same Error on
        every rank.
        """
        return self._core.composite(image, order, root, keep_distributed)

    @property
    def stats(self):
        """What the last frame measured, as a dict (totals over ranks are known on rank 0)."""
        return self._core.stats

    width = property(lambda self: self._core.width)
    height = property(lambda self: self._core.height)
    format = property(lambda self: self._core.format)
    method = property(lambda self: self._core.method)
    rank = property(lambda self: self._core.rank)
    size = property(lambda self: self._core.size)


def options_table():
    """The compositing options' rows: dicts of name, type, help, compositing, per_frame, choices."""
    return _core.options_table()


def composite(image, order=None, method="radixk-auto", comm=None, root=0):
    """Composites every rank's (H, W, 4) or (H, W, 2) premultiplied array with "over" in `order`,
    or every rank's (H, W, 5) RGBA + depth array by depth (the nearest fragment wins).

    The format follows from the array: (H, W, 4) float32, float64 or uint8; (H, W, 2) float32 or
    float64; (H, W, 5) float32 or float64. float64 RGBA and RGBA + depth are composited as float32
    (converted once, the result converted back). `comm` is an mpi4py communicator (default
    MPI.COMM_WORLD). Returns the composited array on `root` and None on every other rank.
    Collective: every rank calls it alike.
    """
    import numpy as np

    if not isinstance(image, np.ndarray) or image.ndim != 3:
        what = f"a {type(image).__name__}" if not isinstance(image, np.ndarray) else f"an array of shape {image.shape}"
        _CoreCompositor.refuse_creation(
            _handle(comm), f"composite() takes a NumPy array of shape (H, W, C), got {what}")
    height, width = image.shape[0], image.shape[1]
    key = (image.shape[2], str(image.dtype))
    if key in _WIDENED:
        out = Compositor(comm, width, height, _WIDENED[key], method=method).composite(
            np.ascontiguousarray(image, dtype=np.float32), order, root)
        return None if out is None else out.astype(image.dtype)
    try:
        format = format_of(image)
    except ValueError as e:
        _CoreCompositor.refuse_creation(_handle(comm), str(e))
    return Compositor(comm, width, height, format, method=method).composite(image, order, root)


from .renderer import Renderer, render, settings_table, write_png  # noqa: E402  (volume rendering, sortlast/renderer.py)
