"""The compositor's options from Python under MPI (any number of ranks): radix, remainder and wire
give the default's image (within the wire's rounding) with the stages and bytes they imply; pieces
kept distributed, put together, are the gathered image; every statistic is in .stats; bad or
differing values raise the same Error naming them on every rank.
"""

import numpy as np
import pytest
from mpi4py import MPI

import sortlast

WORLD = MPI.COMM_WORLD
RANK, RANKS = WORLD.Get_rank(), WORLD.Get_size()
HEIGHT, WIDTH = 21, 33


def image(rank=RANK, channels=4):
    """Rank `rank`'s premultiplied image: a half-transparent band that moves with the rank."""
    out = np.zeros((HEIGHT, WIDTH, channels), np.float32)
    alpha = 0.3 + 0.1 * (rank % 4)
    ys, xs = np.mgrid[0:HEIGHT, 0:WIDTH]
    inside = (xs >= 2 * rank) & (xs < 2 * rank + 17) & (ys > rank)
    out[..., 0] = np.where(inside, alpha * xs / WIDTH, 0)
    out[..., 1:-1] = np.where(inside, alpha * 0.5, 0)[..., None]
    out[..., -1] = np.where(inside, alpha, 0)
    return out


def gathered(**options):
    """This rank's image composited with `options` on rank 0 (None elsewhere), and the stats."""
    c = sortlast.Compositor(WORLD, WIDTH, HEIGHT, **options)
    return c.composite(image()), c.stats


def largest(value):
    return WORLD.allreduce(value, op=MPI.MAX)


def test_every_statistic_is_in_stats():
    _, stats = gathered()
    for key in ["t_comp", "t_comm", "t_total", "t_gather", "t_frame", "m_max", "bytes_sent", "stages",
                "rank_bytes_sent", "rank_bytes_received", "rank_t_comp", "rank_t_comm", "rank_t_encode",
                "rank_t_composite", "rank_t_gather", "rank_t_frame"]:
        assert key in stats, key
    if RANK == 0 and RANKS > 1:
        assert stats["t_frame"] > 0 and stats["bytes_sent"] > 0


def test_formats_come_from_the_library():
    assert sortlast.FORMATS == {"rgba32": (4, "float32"), "ga64": (2, "float64"), "ga32": (2, "float32"),
                                "rgba8": (4, "uint8"), "rgbaz32": (5, "float32")}


@pytest.mark.parametrize("method", ["radixk", "radixk-brc"])
def test_radix_of_one_round(method):
    reference, _ = gathered()
    out, stats = gathered(method=method, radix=[RANKS])
    assert largest(stats["stages"]) == 1
    if RANK == 0:
        np.testing.assert_allclose(out, reference, atol=1e-6)


@pytest.mark.parametrize("method", ["bs", "bsbrc", "bsi-rle"])
def test_remainder(method):
    reference, _ = gathered()
    fold, fold_stats = gathered(method=method, remainder="fold")
    telescope, telescope_stats = gathered(method=method, remainder="telescope")
    if RANK == 0:
        np.testing.assert_allclose(fold, reference, atol=1e-6)
        np.testing.assert_allclose(telescope, reference, atol=1e-6)
        if method == "bsbrc" and RANKS & (RANKS - 1) == 0:
            assert fold_stats["bytes_sent"] == telescope_stats["bytes_sent"]


def test_wire_formats_round_within_their_tolerance_and_send_less():
    reference, _ = gathered(method="bs")
    sent = {}
    for wire, tolerance in [("native", 1e-6), ("half", 4e-3 * RANKS), ("rgba8", 4.0 / 255 * RANKS)]:
        out, stats = gathered(method="bs", wire=wire)
        sent[wire] = stats["bytes_sent"]
        if RANK == 0:
            np.testing.assert_allclose(out, reference, atol=tolerance)
    if RANK == 0 and RANKS > 1:
        assert sent["rgba8"] < sent["half"] < sent["native"]


@pytest.mark.parametrize("method", ["bsbrc", "bslc", "bsi-rle", "radixk", "direct-rle", "serial"])
def test_pieces_kept_distributed_make_the_gathered_image(method):
    reference, _ = gathered(method=method)
    c = sortlast.Compositor(WORLD, WIDTH, HEIGHT, method=method)
    piece, region = c.composite(image(), keep_distributed=True)
    assert set(region) == {"x0", "y0", "x1", "y1", "phase", "stride", "rows"}
    assert piece.shape == (region["y1"] - region["y0"], region["x1"] - region["x0"], 4)
    whole = np.zeros((HEIGHT, WIDTH, 4), np.float32)
    owned = np.zeros((HEIGHT, WIDTH), np.int32)
    ys, xs = np.mgrid[region["y0"] : region["y1"], region["x0"] : region["x1"]]
    mine = (ys if region["rows"] else ys * WIDTH + xs) % region["stride"] == region["phase"]
    whole[region["y0"] : region["y1"], region["x0"] : region["x1"]] = np.where(mine[..., None], piece, 0)
    owned[region["y0"] : region["y1"], region["x0"] : region["x1"]] = mine
    assert np.all(piece[~mine] == 0)
    total, cover = np.zeros_like(whole), np.zeros_like(owned)
    WORLD.Reduce(whole, total, op=MPI.SUM, root=0)
    WORLD.Reduce(owned, cover, op=MPI.SUM, root=0)
    if RANK == 0:
        assert np.all(cover == 1)
        np.testing.assert_array_equal(total, reference)


def refused(call, want):
    """call() must raise sortlast.Error holding `want` on every rank, the same text everywhere."""
    try:
        call()
        got = "<no error>"
    except sortlast.Error as e:
        got = str(e)
    everyone = WORLD.allgather(got)
    assert want in got, got
    assert len(set(everyone)) == 1, everyone


def test_bad_values_are_refused_on_every_rank():
    make = lambda **o: sortlast.Compositor(WORLD, WIDTH, HEIGHT, **o)
    refused(lambda: make(remainder="zigzag"), "remainder must be telescope or fold, not 'zigzag'")
    refused(lambda: make(remainder=3), "remainder must be a str")
    refused(lambda: make(wire="float8"), "wire must be native, half or rgba8, not 'float8'")
    refused(lambda: make(wire=None), "wire must be a str")
    refused(lambda: make(method="radixk", radix=[RANKS + 1]), f"radix {RANKS + 1} multiplies to {RANKS + 1}")
    refused(lambda: make(method="radixk", radix="4"), "radix must be a sequence of ints or None")
    refused(lambda: make(method="bsbrc", radix=[RANKS]), "a radix is for the radixk methods, not for method 'bsbrc'")
    refused(lambda: make(rounding="down"), 'rounding "down" is for rgba8 pixels')
    refused(lambda: make(format="rgba8", rounding=1), "rounding must be a str")
    refused(lambda: make(format="rgbaz32", wire="half"), "wire format 'half' would round the depth")
    c = make()
    refused(lambda: c.composite(image(), keep_distributed="yes"), "keep_distributed must be True or False")
    if RANKS > 1:
        refused(lambda: make(wire="half" if RANK == 0 else "native"), "ranks disagree on the method and options")
        refused(lambda: make(method="radixk", radix=[RANKS, 1] if RANK == 0 else [1, RANKS]),
                "ranks disagree on the method and options")
        refused(lambda: c.composite(image(), keep_distributed=RANK == 0), "ranks disagree on where the result goes")
    out = c.composite(image())  # still usable after the refused frames
    assert (out is not None) == (RANK == 0)


def test_rgba8_rounds_down_when_asked():
    """Two ranks' 8-bit pixels: "down" gives front + floor((255 - a) * back / 255), "nearest" the
    rounded value; the two differ."""
    if RANKS != 2:
        return
    a = np.full((HEIGHT, WIDTH, 4), 200, np.uint8)
    a[..., :3] = [150, 90, 17]
    b = np.full((HEIGHT, WIDTH, 4), 255, np.uint8)
    b[..., :3] = [201, 77, 3]
    mine = a if RANK == 0 else b
    results = {}
    for rounding in ["nearest", "down"]:
        c = sortlast.Compositor(WORLD, WIDTH, HEIGHT, format="rgba8", method="bs", rounding=rounding)
        results[rounding] = c.composite(mine)
    if RANK == 0:
        t = (255 - a[..., 3:].astype(int)) * b.astype(int)
        np.testing.assert_array_equal(results["down"], np.minimum(255, a + t // 255))
        np.testing.assert_array_equal(results["nearest"], np.minimum(255, a + (t + 127) // 255))
        assert np.any(results["down"] != results["nearest"])
