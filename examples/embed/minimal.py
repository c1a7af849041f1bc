# mpirun -n 4 python minimal.py: each rank draws a half-transparent disc, rank 0 saves the composite.
from mpi4py import MPI
import numpy as np
import sortlast

rank, size = MPI.COMM_WORLD.Get_rank(), MPI.COMM_WORLD.Get_size()
y, x = np.mgrid[0:256, 0:256]
image = np.zeros((256, 256, 4), np.float32)  # premultiplied RGBA: colour times opacity
image[(x - 60 - 30 * rank) ** 2 + (y - 128) ** 2 < 50**2] = [0.5, 0.4 * (rank % 2), 0.1 * rank, 0.5]
final = sortlast.composite(image, order=list(range(size)), method="bsbrc")  # rank 0 in front
if final is not None:
    np.save("composite.npy", final)  # on rank 0; None elsewhere
