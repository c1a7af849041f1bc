"""sortlast.Renderer under MPI (mpirun -n P python -m pytest python/tests, any P).

Each rank renders its block of a grid decomposition of a field it computes itself, as a NumPy
array; the frame equals, within 1/255, the frame of the same field read from a NRRD file as k-d
bricks (what `sortlast render --volume` does). Bad bricks raise ValueError on every rank, each
test making its collective calls on every rank before asserting.
"""

import os
import tempfile

import numpy as np
import pytest
from mpi4py import MPI

import sortlast

WORLD = MPI.COMM_WORLD
SHAPE = (30, 26, 22)  # (nx, ny, nz)
SPACING = (1.0, 1.2, 0.9)
SIZE = (48, 40)


def field():
    """The whole field, indexed [z, y, x]."""
    z, y, x = np.meshgrid(*(np.arange(n, dtype=np.float64) for n in reversed(SHAPE)), indexing="ij")
    blob = np.exp(-((x - 14.5) ** 2 + (y - 12.0) ** 2 + (z - 10.5) ** 2) / 60.0)
    return (blob + 0.3 * np.sin(0.4 * x)).astype(np.float32)


def grid_box(rank, size):
    """This rank's block of MPI's grid of `size` blocks, as ((x0, y0, z0), (x1, y1, z1))."""
    blocks = MPI.Compute_dims(size, 3)
    coord = (rank % blocks[0], rank // blocks[0] % blocks[1], rank // (blocks[0] * blocks[1]))
    lo = tuple(n * c // b for n, c, b in zip(SHAPE, coord, blocks))
    hi = tuple(n * (c + 1) // b for n, c, b in zip(SHAPE, coord, blocks))
    return lo, hi


def block_of(volume, box):
    (x0, y0, z0), (x1, y1, z1) = box
    return np.ascontiguousarray(volume[z0:z1, y0:y1, x0:x1])


TRANSFER = [(-0.3, 0.1, 0.2, 0.9, 0.0), (0.4, 0.3, 0.6, 0.9, 0.02), (1.3, 1.0, 0.9, 0.3, 0.5)]


@pytest.fixture(scope="module")
def nrrd_path():
    """The field as a NRRD file that every rank can read (written by rank 0)."""
    folder = WORLD.bcast(tempfile.mkdtemp() if WORLD.Get_rank() == 0 else None, root=0)
    path = os.path.join(folder, "field.nrrd")
    if WORLD.Get_rank() == 0:
        header = (f"NRRD0004\ntype: float\ndimension: 3\nsizes: {SHAPE[0]} {SHAPE[1]} {SHAPE[2]}\n"
                  f"spacings: {SPACING[0]} {SPACING[1]} {SPACING[2]}\nencoding: raw\nendian: little\n\n")
        with open(path, "wb") as f:
            f.write(header.encode() + field().astype("<f4").tobytes())
    WORLD.Barrier()
    return path


@pytest.mark.parametrize("view", [dict(), dict(azimuth=35, elevation=20), dict(azimuth=120, elevation=30, perspective=True)])
def test_grid_bricks_equal_the_kd_bricks_of_the_file(nrrd_path, view):
    box = grid_box(WORLD.Get_rank(), WORLD.Get_size())
    mine = block_of(field(), box)
    grid = sortlast.Renderer(mine, box=box, global_shape=SHAPE, spacing=SPACING, size=SIZE, transfer=TRANSFER,
                             threads=1)
    image = grid.render(**view)
    reference = sortlast.render(nrrd_path, size=SIZE, transfer=TRANSFER, threads=1, **view)
    if WORLD.Get_rank() == 0:
        assert image.shape == (SIZE[1], SIZE[0], 4) and image.dtype == np.float32
        assert image[..., 3].max() > 0.1
        assert np.abs(image - reference).max() <= 1 / 255
        assert grid.stats["t_frame"] > 0
    else:
        assert image is None and reference is None


def test_the_array_is_read_where_it_is():
    box = grid_box(WORLD.Get_rank(), WORLD.Get_size())
    mine = block_of(field(), box)
    r = sortlast.Renderer(mine, box=box, global_shape=SHAPE, spacing=SPACING, size=SIZE, transfer=TRANSFER, threads=1)
    first = r.render(azimuth=10)
    mine *= 0.5  # in place: update() reads the same memory again
    r.update()
    second = r.render(azimuth=10)
    assert r._array is mine
    if WORLD.Get_rank() == 0:
        assert not np.array_equal(first, second)


def test_ghost_layers_given_equal_ghost_layers_exchanged():
    box = grid_box(WORLD.Get_rank(), WORLD.Get_size())
    (x0, y0, z0), (x1, y1, z1) = box
    whole = field()
    ghosted = np.ascontiguousarray(whole[max(0, z0 - 1):z1 + 1, max(0, y0 - 1):y1 + 1, max(0, x0 - 1):x1 + 1])
    a = sortlast.render(block_of(whole, box), box=box, global_shape=SHAPE, spacing=SPACING, size=SIZE,
                        transfer=TRANSFER, threads=1, azimuth=40)
    b = sortlast.render(ghosted, box=box, global_shape=SHAPE, spacing=SPACING, size=SIZE, transfer=TRANSFER,
                        threads=1, ghost=1, azimuth=40)
    if WORLD.Get_rank() == 0:
        assert np.array_equal(a, b)


def refusal(volume, box, **options):
    """The message every rank got making a renderer of `volume` over `box` (None: no error)."""
    try:
        sortlast.Renderer(volume, box=box, global_shape=SHAPE, size=SIZE, transfer=TRANSFER, threads=1, **options)
    except ValueError as e:
        return str(e)
    return None


def test_bad_bricks_are_refused_on_every_rank():
    rank, size = WORLD.Get_rank(), WORLD.Get_size()
    box = grid_box(rank, size)
    whole = field()
    mine = block_of(whole, box)
    wrong_shape = refusal(mine[:, :, :-1] if rank == size - 1 else mine, box)
    wrong_dtype = refusal(mine.astype(np.float64) if rank == 0 else mine, box)
    lo, hi = box
    grown = box
    if rank == 0:  # one more layer along the first axis with a neighbour
        for axis in range(3):
            if hi[axis] < SHAPE[axis]:
                grown = (lo, tuple(h + (a == axis) for a, h in enumerate(hi)))
                break
    overlap = refusal(block_of(whole, grown), grown) if size > 1 else "overlap"
    assert wrong_shape is not None and "needs" in wrong_shape
    assert wrong_dtype is not None and "float64" in wrong_dtype
    assert overlap is not None and ("overlap" in overlap or "outside" in overlap)


def test_the_insitu_example_writes_its_frames():
    """examples/insitu/heat.py: the heat equation on a Cartesian grid, rendering its own blocks."""
    import importlib.util

    path = os.path.join(os.path.dirname(__file__), "..", "..", "examples", "insitu", "heat.py")
    spec = importlib.util.spec_from_file_location("heat", path)
    heat = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(heat)
    folder = WORLD.bcast(tempfile.mkdtemp() if WORLD.Get_rank() == 0 else None, root=0)
    written = heat.run(steps=20, every=10, folder=folder)
    if WORLD.Get_rank() == 0:
        assert [os.path.basename(p) for p in written] == ["heat_0010.png", "heat_0020.png"]
        assert all(os.path.getsize(p) > 100 for p in written)
    else:
        assert written == []


def test_write_png_writes_the_frame():
    """sortlast.write_png: the frame as `sortlast render` writes it; bad arrays raise ValueError."""
    import struct

    box = grid_box(WORLD.Get_rank(), WORLD.Get_size())
    image = sortlast.Renderer(block_of(field(), box), box=box, global_shape=SHAPE, spacing=SPACING, size=SIZE,
                              transfer=TRANSFER, threads=1).render(azimuth=35, elevation=20)
    if WORLD.Get_rank() != 0:
        return
    folder = tempfile.mkdtemp()
    path = os.path.join(folder, "frame.png")
    sortlast.write_png(path, image)
    with open(path, "rb") as f:
        head = f.read(24)
    assert head[:8] == b"\x89PNG\r\n\x1a\n" and head[12:16] == b"IHDR"
    assert struct.unpack(">II", head[16:24]) == (SIZE[0], SIZE[1])
    with pytest.raises(ValueError, match="float32"):
        sortlast.write_png(path, image.astype(np.float64))
    with pytest.raises(ValueError, match="C-contiguous"):
        sortlast.write_png(path, image[:, ::2])
    missing = os.path.join(folder, "no-such-folder", "frame.png")
    with pytest.raises(ValueError, match="no-such-folder"):
        sortlast.write_png(missing, image)
    assert sorted(os.listdir(folder)) == ["frame.png"]


def test_settings_change_between_frames(nrrd_path):
    """set_size / image_size, method, set_options and threads, without a new Renderer."""
    box = grid_box(WORLD.Get_rank(), WORLD.Get_size())
    r = sortlast.Renderer(block_of(field(), box), box=box, global_shape=SHAPE, spacing=SPACING, size=SIZE,
                          transfer=TRANSFER, threads=1)
    view = dict(azimuth=35, elevation=20)
    half = (SIZE[0] // 2, SIZE[1] // 2)
    r.set_size(half)
    assert r.image_size == half
    small = r.render(**view)
    reference = sortlast.render(nrrd_path, size=half, transfer=TRANSFER, threads=1, **view)
    full = r.render(size=SIZE, **view)
    assert r.image_size == SIZE
    r.method = "bs"
    r.threads = 2
    assert r.method == "bs" and r.threads == 2
    with_bs = r.render(**view)
    r.set_options(background=(0, 0, 0, 1), wire="half")
    assert r.options["background"] == (0, 0, 0, 1) and r.options["wire"] == "half" and r.method == "bs"
    opaque = r.render(**view)
    r.set_options(background=None, wire="native")
    r.threads = None
    assert r.threads >= 1
    # Every other setting of the table, by keyword: the pixel format, the caster and its step.
    r.set(format="rgba8", renderer="scalar", step=0.25, termination=0.99, skip_empty_ranks=False)
    s = r.settings
    assert (s["format"], s["renderer"], s["step"], s["termination"], s["skip_empty_ranks"]) == \
        ("rgba8", "scalar", 0.25, 0.99, False)
    assert s["background"] == () and s["method"] == "bs"
    eight_bit = r.render(**view)
    r.set(format="rgba32", renderer="simd", step=0.5, termination=0.999, skip_empty_ranks=True)
    if WORLD.Get_rank() == 0:
        assert small.shape == (half[1], half[0], 4) and full.shape == (SIZE[1], SIZE[0], 4)
        assert np.abs(small - reference).max() <= 1 / 255
        assert np.abs(full - with_bs).max() <= 1e-5
        assert np.abs(opaque[..., 3] - 1).max() <= 1e-6
        assert eight_bit.shape == full.shape and eight_bit[..., 3].max() > 0.1
        assert np.abs(eight_bit - np.round(eight_bit * 255) / 255).max() <= 1e-6  # 8-bit values
    else:
        assert small is None and full is None and opaque is None and eight_bit is None


def message_of(call):
    """The ValueError message `call` raised on this rank (None: no error), checked alike on every rank."""
    try:
        call()
        message = None
    except ValueError as e:
        message = str(e)
    assert len(set(WORLD.allgather(message))) == 1
    return message


def test_bad_settings_are_refused_on_every_rank():
    rank, size = WORLD.Get_rank(), WORLD.Get_size()
    box = grid_box(rank, size)
    r = sortlast.Renderer(block_of(field(), box), box=box, global_shape=SHAPE, spacing=SPACING, size=SIZE,
                          transfer=TRANSFER, threads=1)
    assert "image size 0x10" in message_of(lambda: r.set_size((0, 10)))
    assert "size must be (width, height)" in message_of(lambda: r.set_size("big" if rank == 0 else (20, 20)))
    bad_method = message_of(lambda: setattr(r, "method", "no-such-method"))
    assert "unknown method 'no-such-method'" in bad_method
    assert "method must be a str" in message_of(lambda: setattr(r, "method", 3 if rank == size - 1 else "bs"))
    assert "threads must be in 0..1024" in message_of(lambda: setattr(r, "threads", -2))
    assert "step must be in (0, 100]" in message_of(lambda: r.set(step=0))
    assert "unknown setting 'colour'" in message_of(lambda: r.set(colour=1))
    assert "split is chosen when the renderer is made" in message_of(lambda: r.set(split="longest"))
    assert "unknown compositing option 'colour'" in message_of(lambda: r.set_options(colour=(1, 1, 1, 1)))
    assert "background has 3 values" in message_of(lambda: r.set_options(background=(0, 0, 1)))
    if size > 1:
        assert "disagree on the image width" in message_of(lambda: r.set_size((20 + (rank == 0), 20)))
    assert r.image_size == SIZE and r.method == "radixk-auto"
    image = r.render()
    if rank == 0:
        assert image.shape == (SIZE[1], SIZE[0], 4) and image[..., 3].max() > 0.1


def test_bricks_cut_for_the_rays_give_the_same_frame(nrrd_path):
    """rays_along changes which planes the k-d bricks are cut on, not the frame (within 1/255)."""
    frames = [sortlast.Renderer(nrrd_path, size=SIZE, transfer=TRANSFER, threads=1, rays_along=along).render(azimuth=90)
              for along in (None, (1, 1, 0.5), (0, 0, 1))]
    if WORLD.Get_rank() == 0:
        assert frames[0][..., 3].max() > 0.1
        for other in frames[1:]:
            assert np.abs(other - frames[0]).max() <= 1 / 255


def test_bad_rays_along_is_refused_on_every_rank(nrrd_path):
    rank, size = WORLD.Get_rank(), WORLD.Get_size()
    assert "rays_along must be 3 values in [0, 1]" in message_of(
        lambda: sortlast.Renderer(nrrd_path, size=SIZE, transfer=TRANSFER, rays_along=(1, 2 if rank == 0 else 1, 0)))
    # Checked in Python before any collective call: every rank raises rank 0's message.
    expected = "rays_along must be 3 numbers in [0, 1], not 2"
    assert raised(lambda: sortlast.Renderer(nrrd_path, size=SIZE, transfer=TRANSFER, rays_along=(1, 1))) in (
        expected, "rank 0: " + expected)
    box = grid_box(rank, size)
    expected = "rays_along is for a volume the ranks read (a name or a path); bricks of arrays are cut already"
    assert raised(lambda: sortlast.Renderer(block_of(field(), box), box=box, global_shape=SHAPE, size=SIZE,
                                            transfer=TRANSFER, rays_along=(1, 1, 0))) in (expected, "rank 0: " + expected)


def raised(call):
    """The ValueError message `call` raised on this rank, or None."""
    try:
        call()
    except ValueError as e:
        return str(e)
    return None


def test_clip_gradient_range_and_legend_by_keyword(nrrd_path):
    """The settings that choose what is shown and how it is coloured, as keyword arguments: a clip
    box equals the same half-spaces as planes (a list of 4-tuples), and each does what it says."""
    common = dict(size=SIZE, transfer=TRANSFER, threads=1, azimuth=35, elevation=20)
    plain = sortlast.render(nrrd_path, **common)
    x_mid = (SHAPE[0] - 1) * SPACING[0] / 2
    y_top = (SHAPE[1] - 1) * SPACING[1]
    z_top = (SHAPE[2] - 1) * SPACING[2]
    boxed = sortlast.render(nrrd_path, clip_box=(0, x_mid, 0, y_top, 0, z_top), **common)
    planed = sortlast.render(nrrd_path, clip_planes=[(1, 0, 0, x_mid)], **common)
    flat = sortlast.render(nrrd_path, gradient_opacity=(0, 0, 1e9, 0), **common)
    big = dict(common, size=(256, 256))  # room for the legend's text
    legend, unlabelled = (sortlast.render(nrrd_path, legend=on, **big) for on in (True, False))
    r = sortlast.Renderer(nrrd_path, size=SIZE, transfer=TRANSFER, threads=1, range=(-1, 2))
    assert r.settings["range"] == (-1.0, 2.0)
    message = message_of(lambda: r.set(clip_planes=[(0, 0, 0, 1)]))
    assert message is not None and "non-zero normal" in message
    if WORLD.Get_rank() == 0:
        assert np.abs(boxed - planed).max() <= 1 / 255
        assert 0 < boxed[..., 3].sum() < plain[..., 3].sum()
        assert flat[..., 3].max() == 0
        assert np.abs(legend - unlabelled).max() > 0.1


def test_set_volume_renders_the_next_step(nrrd_path):
    """A time series through the library: set_volume() reads the next file (prefetched), and its
    frame is that file's frame with the first step's range; other dimensions are refused alike."""
    folder = os.path.dirname(nrrd_path)
    second = os.path.join(folder, "field2.nrrd")
    other = os.path.join(folder, "other.nrrd")
    if WORLD.Get_rank() == 0:
        with open(nrrd_path, "rb") as f:
            data = f.read()
        header, _, _ = data.partition(b"\n\n")
        with open(second, "wb") as f:
            f.write(header + b"\n\n" + (field() * 0.5).astype("<f4").tobytes())
        with open(other, "wb") as f:
            f.write(header.replace(f"sizes: {SHAPE[0]} ".encode(), f"sizes: {SHAPE[0] - 1} ".encode()) + b"\n\n" +
                    field()[:, :, 1:].astype("<f4").tobytes())
    WORLD.Barrier()
    # A normalized transfer function (JSON text): it spans the first step's range.
    normalized = ('{"domain": "normalized", "opacity": [[0, 0], [0.2, 0.05], [1, 0.6]], '
                  '"color": [[0, 0.2, 0.3, 0.9], [1, 1, 0.8, 0.2]]}')
    r = sortlast.Renderer(nrrd_path, size=SIZE, transfer=normalized, threads=1)
    first = r.render()
    r.prefetch_volume(second)
    r.set_volume(second)
    following = r.render()
    lo, hi = float(field().min()), float(field().max())
    alone = sortlast.render(second, size=SIZE, transfer=normalized, threads=1, range=(lo, hi))
    message = message_of(lambda: r.set_volume(other))
    assert message is not None and "other.nrrd" in message and "differ" in message
    if WORLD.Get_rank() == 0:
        assert np.abs(following - alone).max() <= 1 / 255
        assert first[..., 3].max() > 0.1 and following[..., 3].max() > 0.05
        assert np.abs(following - first).max() > 0.01
