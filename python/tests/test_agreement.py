"""Calls on which the ranks disagree, or one rank's arguments are bad, under MPI (any number of
ranks from 2): each must raise sortlast.Error with the same message on every rank, naming the field
or the rank at fault, and must not hang. After a refused frame the compositor composites again.
"""

import numpy as np
import pytest
from mpi4py import MPI

import sortlast

WORLD = MPI.COMM_WORLD
RANK, RANKS = WORLD.Get_rank(), WORLD.Get_size()
LAST = RANKS - 1

pytestmark = pytest.mark.skipif(RANKS < 2, reason="disagreement needs two ranks")


def rank_list(first, last):
    """The ranks first..last as the messages list them: "rank 3", "ranks 1 and 2", "ranks 1-4"."""
    if first == last:
        return f"rank {first}"
    return f"ranks {first} and {last}" if last == first + 1 else f"ranks {first}-{last}"


OTHERS = rank_list(1, LAST)
DIFFER = "differs" if RANKS == 2 else "differ"


def refused(call, want, exact=True):
    """Runs call() on every rank; it must raise sortlast.Error with message `want` (or holding it)
    on every rank, the same text everywhere."""
    try:
        call()
        got = "<no error>"
    except sortlast.Error as e:
        got = str(e)
    except Exception as e:  # any other type is a failure too, reported with its name
        got = f"<{type(e).__name__}> {e}"
    everyone = WORLD.allgather(got)
    assert got == want if exact else want in got, f"rank {RANK}"
    assert len(set(everyone)) == 1, everyone


def image(height=16, width=24):
    out = np.zeros((height, width, 4), np.float32)
    out[...] = [0.5 * (RANK % 2), 0.25, 0.0, 0.5]
    return out


def good_frame(c):
    out = c.composite(image())
    if RANK == 0:
        assert out[0, 0, 3] == pytest.approx(1 - 0.5**RANKS)
    else:
        assert out is None


def test_different_widths():
    width = 24 if RANK == 0 else 25
    refused(lambda: sortlast.composite(image(16, width)),
            f"ranks disagree on the image width: 24 on rank 0, 25 on {OTHERS}")


def test_different_dtypes():
    mine = image() if RANK == 0 else (image() * 255).astype(np.uint8)
    refused(lambda: sortlast.composite(mine), f"ranks disagree on the pixel format: rgba32 on rank 0, rgba8 on {OTHERS}")


def test_different_methods():
    refused(lambda: sortlast.composite(image(), method="bs" if RANK == 0 else "bsbrc"),
            f"ranks disagree on the method and options: {OTHERS} {DIFFER} from rank 0")


def test_a_list_on_one_rank():
    mine = image().tolist() if RANK == LAST else image()
    refused(lambda: sortlast.composite(mine),
            f"rank {LAST}: composite() takes a NumPy array of shape (H, W, C), got a list")


def test_a_1d_array_everywhere():
    refused(lambda: sortlast.composite(np.zeros(10)),
            "composite() takes a NumPy array of shape (H, W, C), got an array of shape (10,)")


def test_no_pixel_format_on_one_rank():
    mine = np.zeros((16, 24, 3), np.float32) if RANK == LAST else image()
    refused(lambda: sortlast.composite(mine), f"rank {LAST}: image of shape (16, 24, 3) and dtype float32 is no pixel format",
            exact=False)


def test_unknown_format_on_one_rank():
    refused(lambda: sortlast.Compositor(WORLD, 24, 16, format="bogus" if RANK == LAST else "rgba32"),
            f"rank {LAST}: unknown pixel format 'bogus'", exact=False)


def test_a_size_that_overflows():
    refused(lambda: sortlast.Compositor(WORLD, 2**40, 2**40),
            "image of 1099511627776 x 1099511627776 rgba32 pixels needs 1.8e+16 GiB, more than 64-bit sizes can address")


def test_a_size_beyond_memory():
    refused(lambda: sortlast.Compositor(WORLD, 2**31, 2**20), "GiB of memory of this machine", exact=False)


def test_frames_refused_alike_and_the_compositor_still_works():
    c = sortlast.Compositor(WORLD, 24, 16)
    good_frame(c)
    wanted = "composite() takes a NumPy array of shape (16, 24, 4) and dtype float32 (rgba32 images), got "

    refused(lambda: c.composite(image(16, 25) if RANK == LAST else image()),
            f"rank {LAST}: {wanted}an array of shape (16, 25, 4) and dtype float32")
    good_frame(c)
    refused(lambda: c.composite(image().astype(np.float64) if RANK == 0 else image()),
            f"rank 0: {wanted}an array of shape (16, 24, 4) and dtype float64")
    good_frame(c)
    refused(lambda: c.composite(image().tolist() if RANK == LAST else image()), f"rank {LAST}: {wanted}a list")
    good_frame(c)
    refused(lambda: c.composite(np.zeros(5, np.float32)), wanted + "an array of shape (5,) and dtype float32")
    good_frame(c)

    bad = list(range(RANKS))
    bad[1] = 0
    refused(lambda: c.composite(image(), order=bad if RANK == LAST else None),
            f"rank {LAST}: visibility order is not a permutation of the ranks (at entry 1: 0); "
            f"ranks disagree on the visibility order: rank {LAST} {'differs'} from {rank_list(0, LAST - 1)}")
    good_frame(c)
    refused(lambda: c.composite(image(), order="back to front" if RANK == 0 else None),
            "rank 0: the order must be a sequence of ranks (ints) or None, got a str")
    good_frame(c)
    refused(lambda: c.composite(image(), order=list(reversed(range(RANKS))) if RANK == 0 else None),
            f"ranks disagree on the visibility order: {OTHERS} {DIFFER} from rank 0")
    good_frame(c)
    refused(lambda: c.composite(image(), root=0 if RANK == 0 else 1),
            f"ranks disagree on the root: 0 on rank 0, 1 on {OTHERS}")
    good_frame(c)
    refused(lambda: c.composite(image(), root=RANKS), f"root {RANKS} is not a rank of {RANKS}")
    good_frame(c)


@pytest.mark.parametrize("format,channels,dtype", [("rgba32", 4, np.float32), ("ga64", 2, np.float64),
                                                   ("rgba8", 4, np.uint8), ("rgbaz32", 5, np.float32)])
def test_an_empty_image_gives_an_empty_result_on_the_root(format, channels, dtype):
    c = sortlast.Compositor(WORLD, 0, 0, format=format)
    out = c.composite(np.zeros((0, 0, channels), dtype), root=LAST)
    if RANK == LAST:
        assert out.shape == (0, 0, channels) and out.dtype == dtype
    else:
        assert out is None
    whole = sortlast.composite(np.zeros((0, 0, channels), dtype))
    assert (whole.shape == (0, 0, channels)) if RANK == 0 else whole is None
