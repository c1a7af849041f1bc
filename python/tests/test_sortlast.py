"""The Python package under MPI: mpirun -n 4 python -m pytest python/tests (any number of ranks).

Every rank runs every test; each test makes its collective calls on every rank before any rank
asserts, so a failure on one rank cannot leave the others waiting.
"""

import numpy as np
import pytest
from mpi4py import MPI

import sortlast

WORLD = MPI.COMM_WORLD


def subimage(rank, height=24, width=31, channels=4, dtype=np.float32, seed=0):
    """Rank `rank`'s premultiplied image: a random half-transparent patch, blank elsewhere."""
    rng = np.random.default_rng(seed * 1000 + rank)
    image = np.zeros((height, width, channels), dtype=np.float64)
    y0, x0 = rng.integers(0, height // 2), rng.integers(0, width // 2)
    alpha = rng.uniform(0.2, 0.9, size=(height // 2, width // 2))
    colour = rng.uniform(0.0, 1.0, size=(height // 2, width // 2, channels - 1))
    image[y0 : y0 + height // 2, x0 : x0 + width // 2, :-1] = colour * alpha[..., None]
    image[y0 : y0 + height // 2, x0 : x0 + width // 2, -1] = alpha
    return image.astype(dtype)


def over_reference(images, order):
    """NumPy's "over" of images[order[0]] over images[order[1]] over ..., front to back."""
    acc = np.zeros_like(images[0], dtype=np.float64)
    for r in order:
        acc += (1.0 - acc[..., -1:]) * images[r].astype(np.float64)
    return acc


def all_subimages(comm, **kwargs):
    return [subimage(r, **kwargs) for r in range(comm.Get_size())]


@pytest.mark.parametrize("method", ["bsbrc", "bs", "bslc", "radixk", "direct-rle", "serial"])
@pytest.mark.parametrize("dtype,channels", [(np.float32, 4), (np.float64, 4), (np.float64, 2), (np.float32, 2)])
def test_composite_matches_numpy(method, dtype, channels):
    size = WORLD.Get_size()
    order = list(reversed(range(size)))
    images = all_subimages(WORLD, channels=channels, dtype=dtype, seed=7)
    out = sortlast.composite(images[WORLD.Get_rank()], order=order, method=method)
    if WORLD.Get_rank() == 0:
        assert out.shape == images[0].shape and out.dtype == images[0].dtype
        np.testing.assert_allclose(out, over_reference(images, order), atol=1e-5)
        assert np.count_nonzero(out[..., -1]) > 0
    else:
        assert out is None


def test_compositor_reused_on_a_split_communicator_with_a_root():
    half = WORLD.Get_rank() % 2
    comm = WORLD.Split(half, WORLD.Get_rank())
    try:
        c = sortlast.Compositor(comm, 31, 24, format="rgba32", method="bsbr")
        images = all_subimages(comm, seed=11 + half)
        mine = images[comm.Get_rank()]
        shuffled = np.random.default_rng(3).permutation(comm.Get_size()).tolist()
        root = comm.Get_size() - 1
        first = c.composite(mine, order=shuffled, root=root)
        second = c.composite(mine)
        stats, rank = c.stats, comm.Get_rank()
        del c
    finally:
        comm.Free()
    if rank == root:
        np.testing.assert_allclose(first, over_reference(images, shuffled), atol=1e-5)
    if rank == 0:
        np.testing.assert_allclose(second, over_reference(images, range(len(images))), atol=1e-5)
        assert stats["method"] == "bsbr" and stats["ranks"] == len(images)
        if len(images) > 1:
            assert stats["bytes_sent"] > 0 and stats["stages"] > 0
    assert (first is None) == (rank != root)


def test_contiguous_input_is_not_copied_and_strided_input_is():
    c = sortlast.Compositor(WORLD, 31, 24)
    image = subimage(WORLD.Get_rank())
    c.composite(image)
    contiguous = c.stats["input_copied"]
    wide = np.zeros((24, 62, 4), np.float32)
    wide[:, ::2] = image
    strided = c.composite(wide[:, ::2])
    copied = c.stats["input_copied"]
    assert contiguous is False and copied is True
    if WORLD.Get_rank() == 0:
        np.testing.assert_allclose(strided, over_reference(all_subimages(WORLD), range(WORLD.Get_size())), atol=1e-5)


def depth_subimage(rank, height=24, width=31, seed=0):
    """Rank `rank`'s RGBA + depth image: opaque fragments at random depths (a few tied across
    ranks), the background (+inf) elsewhere."""
    rng = np.random.default_rng(seed * 1000 + rank)
    image = np.zeros((height, width, 5), np.float32)
    image[..., 4] = np.inf
    mask = rng.uniform(size=(height, width)) < 0.6
    image[mask, :3] = rng.uniform(0.0, 1.0, size=(int(mask.sum()), 3))
    image[mask, 3] = 1.0
    image[mask, 4] = rng.integers(0, 8, size=int(mask.sum())).astype(np.float32)  # ties between ranks
    return image


def depth_reference(images):
    """The nearest non-blank fragment of every pixel, ties to the lowest rank; blank pixels
    (0, 0, 0, 0, +inf)."""
    stack = np.stack(images)
    depth = np.where(stack[..., 3] > 0, stack[..., 4], np.inf)
    winner = np.argmin(depth, axis=0)  # the first (lowest rank) of equal depths
    out = np.take_along_axis(stack, winner[None, ..., None], axis=0)[0]
    blank = ~np.isfinite(np.min(depth, axis=0))
    out[blank] = [0, 0, 0, 0, np.inf]
    return out


@pytest.mark.parametrize("method", ["bsbrc", "bslc", "radixk-auto", "direct-rle"])
def test_depth_matches_numpy(method):
    images = [depth_subimage(r, seed=5) for r in range(WORLD.Get_size())]
    out = sortlast.composite(images[WORLD.Get_rank()], method=method)
    wide = sortlast.composite(images[WORLD.Get_rank()].astype(np.float64), method=method)
    if WORLD.Get_rank() == 0:
        np.testing.assert_array_equal(out, depth_reference(images))
        assert wide.dtype == np.float64
        np.testing.assert_array_equal(wide, depth_reference(images).astype(np.float64))


def test_rgba8():
    image = (subimage(WORLD.Get_rank()) * 255).round().astype(np.uint8)
    out = sortlast.composite(image)
    if WORLD.Get_rank() == 0:
        assert out.dtype == np.uint8 and out.shape == image.shape


def test_errors_name_the_problem():
    with pytest.raises(ValueError, match="unknown method"):
        sortlast.Compositor(WORLD, 8, 8, method="no-such-method")
    with pytest.raises(ValueError, match="no pixel format"):
        sortlast.composite(np.zeros((8, 8, 3), np.float32))
    c = sortlast.Compositor(WORLD, 8, 8, format="rgba32")
    with pytest.raises(ValueError, match=r"shape \(8, 9, 4\)"):
        c.composite(np.zeros((8, 9, 4), np.float32))
    with pytest.raises(ValueError, match="dtype float64"):
        c.composite(np.zeros((8, 8, 4), np.float64))
    if WORLD.Get_size() > 1:
        with pytest.raises(ValueError, match="not a permutation"):
            c.composite(np.zeros((8, 8, 4), np.float32), order=[0] * WORLD.Get_size())
    with pytest.raises(ValueError, match="root"):
        c.composite(np.zeros((8, 8, 4), np.float32), root=WORLD.Get_size())


def test_background():
    c = sortlast.Compositor(WORLD, 31, 24, background=[0.0, 0.0, 0.2, 1.0])
    images = all_subimages(WORLD)
    out = c.composite(images[WORLD.Get_rank()])
    if WORLD.Get_rank() == 0:
        want = over_reference(images, range(len(images)))
        want += (1.0 - want[..., -1:]) * np.array([0.0, 0.0, 0.2, 1.0])
        np.testing.assert_allclose(out, want, atol=1e-5)


def test_readme_example(tmp_path_factory):
    """examples/embed/minimal.py (the README's example) runs, and rank 0 saves the composite."""
    import os
    import pathlib
    import runpy

    example = pathlib.Path(__file__).resolve().parents[2] / "examples" / "embed" / "minimal.py"
    where = WORLD.bcast(str(tmp_path_factory.mktemp("readme")) if WORLD.Get_rank() == 0 else None)
    here = os.getcwd()
    os.chdir(where)
    try:
        runpy.run_path(str(example), run_name="__main__")
    finally:
        os.chdir(here)
    if WORLD.Get_rank() == 0:
        saved = np.load(os.path.join(where, "composite.npy"))
        assert saved.shape == (256, 256, 4) and saved.dtype == np.float32
        assert saved[128, 60, 3] > 0.49 and saved[0, 0, 3] == 0
