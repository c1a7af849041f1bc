"""A lower bound on the time of one sort-last compositing call with the final image gathered to
rank 0, from a case's inputs and the bandwidths bench/limits measured (docs/performance.md, "How far
from the limit"). Used by bench/paper_sweep.py for its rows and for IceT's.

The model: P ranks, each holding a W x H subimage of s-byte pixels over a blank background, with no
other knowledge of where its non-blank pixels are; a pixel travels whole (s bytes, no compression);
rank 0 receives at most at the best MPI bandwidth measured between two ranks, and one core reads at
most at the best memory read bandwidth measured. Then no method can take less than the larger of

    t_wire   = s * |union over ranks r != 0 of r's non-blank pixels| / B_mpi
               (rank 0 must receive something for every pixel another rank drew on), and
    t_memory = s * W * H * P / min(P, cores) / B_read
               (every rank reads all of its subimage to find its blank pixels; P ranks share the cores).

Only the larger counts, because a method may overlap the two; blending and every write are left out.
"""

import math

import numpy as np


def nonblank_mask(path):
    """The (H, W) mask of the non-blank pixels (any channel not zero; -0 is blank) of the .npy
    subimage at `path`, an (H, W, C) array."""
    image = np.load(path, mmap_mode="r")
    if image.ndim != 3:
        raise ValueError(f"{path}: expected an (H, W, C) array, found shape {image.shape}")
    return np.any(image != 0, axis=2)


def counts_from_masks(masks):
    """From rank 0's mask first, then the others' (equal shapes): each rank's non-blank pixel count
    and the count of pixels non-blank on at least one rank other than 0."""
    if not masks:
        raise ValueError("no subimages")
    shape = masks[0].shape
    for r, m in enumerate(masks):
        if m.shape != shape:
            raise ValueError(f"subimage {r}: shape {m.shape} differs from rank 0's {shape}")
    others = np.zeros(shape, dtype=bool)
    for m in masks[1:]:
        others |= m
    return [int(m.sum()) for m in masks], int(others.sum())


def bandwidths_from_limits(limits):
    """The bandwidths the bound uses, in bytes per second, from bench/limits' JSON: the best over
    its runs (the conservative choice for a lower bound), MPI the faster of one way and exchange."""
    mpi = [limits[k]["best_gbps"] for k in ("mpi_one_way", "mpi_exchange") if k in limits]
    if not mpi or "read" not in limits:
        raise ValueError("the limits JSON has no MPI or memory read figures: run bench/limits under mpirun -n 2")
    return {"mpi": max(mpi) * 1e9, "read": limits["read"]["best_gbps"] * 1e9}


def lower_bound(ranks, width, height, pixel_bytes, nonblank, union_others=None, *, mpi_bandwidth,
                read_bandwidth, cores):
    """The bound for one case: P = `ranks`, a `width` x `height` image of `pixel_bytes`-byte pixels,
    `nonblank[r]` non-blank pixels on rank r (rank 0 first) and, if known, `union_others` pixels
    non-blank on some rank other than 0 (else the largest count among those ranks, a weaker bound).
    Bandwidths in bytes per second. Returns the bytes and seconds of each part and t_bound."""
    if ranks < 1 or len(nonblank) != ranks:
        raise ValueError(f"{len(nonblank)} non-blank counts for {ranks} ranks")
    pixels = width * height
    if any(n < 0 or n > pixels for n in nonblank):
        raise ValueError(f"a non-blank count outside 0..{pixels}: {list(nonblank)}")
    if union_others is None:
        union_others = max(nonblank[1:], default=0)
    if not max(nonblank[1:], default=0) <= union_others <= min(pixels, sum(nonblank[1:])):
        raise ValueError(f"union of the other ranks' non-blank pixels {union_others} is impossible for counts "
                         f"{list(nonblank)}")
    wire_bytes = pixel_bytes * union_others
    sharing = ranks / min(ranks, max(1, cores))
    memory_bytes = pixel_bytes * pixels * sharing
    t_wire = wire_bytes / mpi_bandwidth
    t_memory = memory_bytes / read_bandwidth
    return {
        "wire_bytes": wire_bytes,
        "memory_bytes": memory_bytes,
        "t_wire": t_wire,
        "t_memory": t_memory,
        "t_bound": max(t_wire, t_memory),
        "bound_by": "wire" if t_wire >= t_memory else "memory",
    }


def case_bound(paths, pixel_bytes, limits, cores):
    """The bound for the case whose subimages are the .npy files `paths` (rank 0's first), with
    the bandwidths of bench/limits' JSON `limits` and `cores` cores; as lower_bound, plus the counts."""
    masks = [nonblank_mask(p) for p in paths]
    nonblank, union_others = counts_from_masks(masks)
    height, width = masks[0].shape
    b = bandwidths_from_limits(limits)
    out = lower_bound(len(paths), width, height, pixel_bytes, nonblank, union_others, mpi_bandwidth=b["mpi"],
                      read_bandwidth=b["read"], cores=cores)
    out.update({"nonblank": nonblank, "union_others": union_others})
    return out


def ratio(seconds, bound):
    """`seconds` over the bound's t_bound, or None when either is missing or the bound is zero."""
    if seconds is None or not bound or not bound.get("t_bound") or math.isnan(seconds):
        return None
    return seconds / bound["t_bound"]
