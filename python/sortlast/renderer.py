"""sortlast.Renderer: sort-last volume rendering on an MPI communicator (mpi4py), of a named
volume or file (every rank reading its own k-d brick) or of each rank's own brick of a
decomposition (a NumPy array, no ghost layer needed).

    from mpi4py import MPI
    import numpy as np, sortlast
    # this rank's block [x0, x1) x [y0, y1) x [z0, z1) of an nx x ny x nz field, indexed [z, y, x]
    r = sortlast.Renderer(block, box=((x0, y0, z0), (x1, y1, z1)), global_shape=(nx, ny, nz),
                          transfer=[(0.0, 0, 0, 1, 0), (1.0, 1, 1, 0, 0.5)])
    image = r.render(azimuth=30, elevation=20)    # (H, W, 4) float32 on rank 0, None elsewhere
"""

from . import _settings


def _communicator(comm):
    from mpi4py import MPI

    if comm is None:
        comm = MPI.COMM_WORLD
    if not isinstance(comm, MPI.Comm):
        raise TypeError(f"comm must be an mpi4py communicator, not {type(comm).__name__}")
    return comm


def _agreed(comm, error):
    """Raises the first failing rank's `error` (a message or None) on every rank of `comm`."""
    errors = comm.allgather(error)
    for rank, message in enumerate(errors):
        if message is not None:
            raise ValueError(message if rank == comm.Get_rank() else f"rank {rank}: {message}")


def _brick_error(volume, box, global_shape, spacing, ghost):
    """Why this rank's array cannot be its brick (None when it can): dtype, shape, box."""
    import numpy as np

    from . import _render

    voxel_types = _render.voxel_types()
    if str(volume.dtype) not in voxel_types:
        return f"a brick of dtype {volume.dtype} (expected one of {', '.join(voxel_types)})"
    try:
        lo, hi = (tuple(int(v) for v in corner) for corner in box)
        dims = tuple(int(v) for v in global_shape)
        if len(lo) != 3 or len(hi) != 3 or len(dims) != 3 or len(tuple(spacing)) != 3:
            raise ValueError
    except (TypeError, ValueError):
        return "box must be ((x0, y0, z0), (x1, y1, z1)), global_shape (nx, ny, nz) and spacing (sx, sy, sz)"
    if any(h < l for l, h in zip(lo, hi)):
        return f"box {box} ends before it begins"
    if any(h == l for l, h in zip(lo, hi)):
        return None if volume.size == 0 else f"an empty box {box} with an array of shape {volume.shape}"
    given = [min(d, h + ghost) - max(0, l - ghost) for l, h, d in zip(lo, hi, dims)]
    expected = (given[2], given[1], given[0])
    if volume.ndim != 3 or tuple(volume.shape) != expected:
        return (f"the brick's array has shape {tuple(volume.shape)} but box {box} with {ghost} ghost layers "
                f"needs {expected} (indexed [z, y, x])")
    return None


class Renderer:
    """A renderer made collectively on `comm` (default MPI.COMM_WORLD), reused for every frame.

    `volume`: a name (ct-head, sphere:64, ...) or a file path, every rank reading its own brick;
    or this rank's NumPy array indexed [z, y, x], shape (z1-z0, y1-y0, x1-x0) for
    `box=((x0, y0, z0), (x1, y1, z1))` (half-open global voxel indices) of a volume of
    `global_shape=(nx, ny, nz)` voxels and `spacing` (default 1, 1, 1); with `ghost` layers the
    array also holds that many layers around the box (clipped to the volume). A C-contiguous
    array of uint8, int8, uint16, int16 or float32 is read where it is, never copied; keep it
    unchanged between update() calls. A rank with nothing passes an empty array and an empty box.
    For a volume the ranks read, `rays_along` (x, y, z), each in [0, 1], says how far the frames'
    rays will run along each axis (the largest |component| of the unit view directions: (1, 1,
    0.5) for an orbit about z within 30 degrees of elevation); the k-d bricks are then cut on the
    planes the rays cross least. Default: cut the longest axis.
    `size` is (width, height); `transfer` a preset name or a list of (value, r, g, b, opacity) in
    the volume's units. The other keyword arguments are the rows of the settings table
    (`settings_table()`, docs/options.md), each as its row's type: method, parts, remainder, radix,
    wire, rounding, background, format, skip_empty_ranks, step, termination, renderer,
    compact_memory, threads, split and shading. Errors raise ValueError with the same message on
    every rank. The image size, transfer function and every setting but split can be changed
    between frames (set_size, set_transfer, set, or the method and threads properties) without
    making a new Renderer. `size` (the attribute) is the communicator's size; the image's is
    `image_size`.
    """

    def __init__(self, volume, comm=None, box=None, global_shape=None, spacing=None, size=(768, 768),
                 transfer="ct-skin", ghost=0, data_dir=None, rays_along=None, array=None, **settings):
        from . import _render

        self._comm = _communicator(comm)
        width, height = (int(v) for v in size)
        names, points = (transfer, None) if isinstance(transfer, str) else (None, [tuple(map(float, p)) for p in transfer])
        error, texts = None, []
        if settings.get("threads", 0) is None:
            settings["threads"] = 0  # the rank's share of its node
        try:
            texts = _settings.texts(_render.settings_table(), settings)
        except (TypeError, ValueError) as e:
            error = str(e)
        _agreed(self._comm, error)
        if isinstance(volume, str):
            along = (0.0, 0.0, 0.0) if rays_along is None else rays_along
            error = None
            try:
                along = tuple(float(v) for v in along)
            except (TypeError, ValueError):
                error = f"rays_along must be 3 numbers in [0, 1], not {rays_along!r}"
            if error is None and len(along) != 3:
                error = f"rays_along must be 3 numbers in [0, 1], not {len(along)}"
            _agreed(self._comm, error)
            self._core = _render.Renderer(self._comm.py2f(), volume, data_dir or "", along, array or "", width,
                                          height, names, points, texts)
            return
        _agreed(self._comm, None if rays_along is None else
                "rays_along is for a volume the ranks read (a name or a path); bricks of arrays are cut already")
        _agreed(self._comm, None if array is None else
                "array names a .vti file's array, for a volume the ranks read; this one is a NumPy array")
        import numpy as np

        array = volume
        if not isinstance(array, np.ndarray):
            raise TypeError(f"volume must be a name, a path or a NumPy array, not {type(volume).__name__}")
        if box is None and global_shape is None:  # the whole volume on this rank
            box = ((0, 0, 0), tuple(reversed(array.shape)))
            global_shape = box[1]
        spacing = (1.0, 1.0, 1.0) if spacing is None else tuple(float(s) for s in spacing)
        error = None
        if box is None or global_shape is None:
            error = "a brick needs both box and global_shape"
        else:
            error = _brick_error(array, box, global_shape, spacing, int(ghost))
        _agreed(self._comm, error)
        if not array.flags.c_contiguous:
            array = np.ascontiguousarray(array)
        self._array = array
        lo, hi = (tuple(int(v) for v in corner) for corner in box)
        self._core = _render.Renderer(self._comm.py2f(), array, lo, hi, tuple(int(v) for v in global_shape), spacing,
                                      int(ghost), width, height, names, points, texts)

    def render(self, azimuth=0, elevation=0, zoom=1, perspective=False, root=0, size=None):
        """One frame, collectively: an (H, W, 4) float32 premultiplied RGBA array on `root`, None elsewhere.
        `size` (width, height), when given, is set first (see set_size)."""
        if size is not None:
            self.set_size(size)
        return self._core.render(float(azimuth), float(elevation), float(zoom), bool(perspective), int(root))

    # The settings of the frames to come. Each setter is collective (every rank passes the same,
    # except for threads) and cheap to repeat; a bad value raises ValueError with the same message
    # on every rank, and the renderer keeps the settings it had.

    def _set(self, convert, apply):
        """apply(convert()), collectively: when `convert` refuses this rank's value, this rank takes
        its part in the other ranks' setter, which then raises the same ValueError on all of them."""
        try:
            value = convert()
        except (TypeError, ValueError) as e:
            self._core.refuse_settings(str(e))  # raises
        apply(value)

    def set_size(self, size, height=None):
        """The image size: set_size((width, height)) or set_size(width, height), each 1..16384.
        Buffers are made again only when the size changes."""

        def convert():
            pair = size if height is None else (size, height)
            try:
                width_, height_ = pair
                return int(width_), int(height_)
            except (TypeError, ValueError):
                raise ValueError(f"size must be (width, height) in pixels, not {pair!r}") from None

        self._set(convert, lambda wh: self._core.set_size(*wh))

    @property
    def image_size(self):
        """(width, height) of the frames; settable, as set_size."""
        return (self._core.width, self._core.height)

    @image_size.setter
    def image_size(self, size):
        self.set_size(size)

    def set(self, **changes):
        """Changes the named settings of the table (as the constructor takes them), keeping the
        others, collectively; e.g. set(method="bslc", step=0.25). background=None composites
        nothing behind; radix=None lets the library choose."""

        def convert():
            if "threads" in changes and changes["threads"] is None:
                changes["threads"] = 0  # the rank's share of its node
            return _settings.texts(settings_table(), changes)

        self._set(convert, self._core.set_settings)

    @property
    def settings(self):
        """Every setting of the table, by name, as its row's Python type."""
        return _settings.typed(settings_table(), self._core.settings)

    @property
    def method(self):
        """The compositing method ("radixk-auto", "bslc", ...); settable, collectively."""
        return self.settings["method"]

    @method.setter
    def method(self, method):
        self.set(method=method)

    @property
    def threads(self):
        """The ray-casting threads of this rank; settable (None or 0: the rank's share of its node).
        The ranks may set different counts."""
        return self._core.threads

    @threads.setter
    def threads(self, threads):
        self.set(threads=0 if threads is None else threads)

    @property
    def options(self):
        """The compositing options, as sortlast.Compositor takes them (the table's compositing rows)."""
        compositing = {row["name"] for row in settings_table() if row["compositing"]}
        return {k: v for k, v in self.settings.items() if k in compositing}

    def set_options(self, **changes):
        """Changes the named compositing options, keeping the others (as set, for those rows)."""
        compositing = {row["name"] for row in settings_table() if row["compositing"]}
        unknown = sorted(set(changes) - compositing)
        if unknown:
            self._core.refuse_settings(f"unknown compositing option {unknown[0]!r} "
                                       f"(expected one of {', '.join(sorted(compositing))})")
        self.set(**changes)

    def update(self, volume=None):
        """The brick's voxels changed (in place, or in `volume` of the same shape and dtype): read them again."""
        if volume is not None:
            import numpy as np

            error = None
            if tuple(volume.shape) != tuple(self._array.shape) or volume.dtype != self._array.dtype:
                error = (f"update() takes an array of shape {tuple(self._array.shape)} and dtype {self._array.dtype}, "
                         f"not {tuple(volume.shape)} {volume.dtype}")
            _agreed(self._comm, error)
            self._array = np.ascontiguousarray(volume)
            self._core.update(self._array)
        else:
            self._core.update(None)

    def set_volume(self, volume):
        """The next step of a time series: the file `volume` (of the first one's dimensions), each
        rank reading its brick, collectively; a normalized transfer function keeps the first step's
        range unless `range` is set."""
        self._core.set_volume(str(volume))

    def prefetch_volume(self, volume):
        """Starts reading this rank's brick of `volume` in the background, for the set_volume(volume)
        to come; not collective."""
        self._core.prefetch_volume(str(volume))

    def set_transfer(self, transfer):
        """A new transfer function: a preset name or a list of (value, r, g, b, opacity)."""
        if isinstance(transfer, str):
            self._core.set_transfer(transfer, None)
        else:
            self._core.set_transfer(None, [tuple(map(float, p)) for p in transfer])

    @property
    def stats(self):
        """What the last frame measured: t_frame, t_render, t_composite (largest over ranks, on the
        root), samples, and this rank's rank_t_render and rank_rendered."""
        return self._core.stats

    rank = property(lambda self: self._core.rank)
    size = property(lambda self: self._core.size)


def render(volume, azimuth=0, elevation=0, zoom=1, perspective=False, **options):
    """One frame of `volume` (as Renderer takes it, with its keyword options), collectively:
    an (H, W, 4) float32 array on rank 0, None elsewhere."""
    return Renderer(volume, **options).render(azimuth, elevation, zoom, perspective)


def settings_table():
    """The Renderer's settings' rows: dicts of name, type, help, compositing, per_frame, choices."""
    from . import _render
    return _render.settings_table()


def write_png(path, image):
    """Writes `image`, an (H, W, 4) float32 array as render() returns it, as an 8-bit RGB PNG file,
    as `sortlast render` writes its frames (over black, whole or not at all). Not collective."""
    from . import _render
    _render.write_png(str(path), image)
