"""In-situ rendering of a small simulation, in Python: the 3-D heat equation on an MPI Cartesian
block grid, each rank owning one block of the field (a NumPy array indexed [z, y, x]) and no
ghost layer. Every N steps each rank hands its own block to one sortlast.Renderer; rank 0
writes the frame as heat_NNNN.png.

    mpirun -n 4 python heat.py [steps=60] [every=20] [folder=.]
"""

import os
import sys

import numpy as np
from mpi4py import MPI

import sortlast

GLOBAL = (48, 40, 36)  # the whole field's voxels (nx, ny, nz)
TRANSFER = [(0.0, 0.0, 0.0, 0.5, 0.0), (0.15, 0.1, 0.3, 1.0, 0.03), (0.6, 1.0, 0.8, 0.1, 0.25), (1.5, 1.0, 0.2, 0.0, 0.8)]


def exchange_faces(u, cart):
    """The six faces the neighbours send (None beyond the domain): -x, +x, -y, +y, -z, +z."""
    faces = [None] * 6
    for axis in range(3):  # axis 0 is x, the last index of u
        index = 2 - axis
        for side in (0, 1):
            source, dest = cart.Shift(axis, 1)
            if side == 1:
                source, dest = dest, source
            mine = np.ascontiguousarray(np.take(u, -1 if side == 0 else 0, axis=index))
            got = np.empty_like(mine)
            cart.Sendrecv(mine, dest=dest, sendtag=axis, recvbuf=got, source=source, recvtag=axis)
            faces[2 * axis + (0 if side == 0 else 1)] = got if source != MPI.PROC_NULL else None
    return faces


def step(u, faces, lo, t, dt=0.12):
    """One explicit step of du/dt = laplacian(u) + heat from three sources; cold walls."""
    padded = np.pad(u, 1)
    for axis in range(3):
        index = 2 - axis
        for side in (0, 1):
            face = faces[2 * axis + side]
            if face is None:
                continue
            where = [slice(1, -1)] * 3
            where[index] = 0 if side == 0 else -1
            padded[tuple(where)] = face
    lap = (padded[1:-1, 1:-1, :-2] + padded[1:-1, 1:-1, 2:] + padded[1:-1, :-2, 1:-1] + padded[1:-1, 2:, 1:-1]
           + padded[:-2, 1:-1, 1:-1] + padded[2:, 1:-1, 1:-1] - 6 * u)
    nz, ny, nx = u.shape
    z, y, x = np.meshgrid(np.arange(nz) + lo[2], np.arange(ny) + lo[1], np.arange(nx) + lo[0], indexing="ij")
    source = np.zeros_like(u)
    for cx, cy, cz in ((12, 10, 10), (34, 28, 18), (24, 16 + 8 * np.sin(0.05 * t), 28)):
        source += np.exp(-((x - cx) ** 2 + (y - cy) ** 2 + (z - cz) ** 2) / 8.0).astype(np.float32)
    u += dt * (lap + 0.6 * source)


def run(steps=60, every=20, folder=".", comm=MPI.COMM_WORLD):
    """Runs the simulation on `comm`, rendering every `every` steps; returns the files written (rank 0)."""
    dims = MPI.Compute_dims(comm.Get_size(), 3)
    cart = comm.Create_cart(dims, periods=[False] * 3, reorder=True)
    coords = cart.Get_coords(cart.Get_rank())
    lo = tuple(n * c // d for n, c, d in zip(GLOBAL, coords, dims))
    hi = tuple(n * (c + 1) // d for n, c, d in zip(GLOBAL, coords, dims))
    u = np.zeros((hi[2] - lo[2], hi[1] - lo[1], hi[0] - lo[0]), np.float32)
    # The renderer over this rank's own block, made once; u changes in place, so update() suffices.
    renderer = sortlast.Renderer(u, comm=cart, box=(lo, hi), global_shape=GLOBAL, size=(320, 320),
                                 transfer=TRANSFER, threads=1)
    written = []
    for t in range(1, steps + 1):
        step(u, exchange_faces(u, cart), lo, t)
        if t % every:
            continue
        renderer.update()
        image = renderer.render(azimuth=30 + t, elevation=25)
        if image is not None:
            path = os.path.join(folder, f"heat_{t:04d}.png")
            sortlast.write_png(path, image)
            written.append(path)
            print(f"step {t}: {os.path.basename(path)} in {renderer.stats['t_frame']:.3f} s", flush=True)
    cart.Free()
    return written


if __name__ == "__main__":
    args = sys.argv[1:]
    run(int(args[0]) if args else 60, int(args[1]) if len(args) > 1 else 20, args[2] if len(args) > 2 else ".")
