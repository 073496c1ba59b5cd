"""The cell list: a uniform grid of robots, periodic in x on a ring, built in compiled code.

Cells are at least C wide and high, where C is the search radius divided by
``config.SWARM_CELL_SPLIT`` (m), so every robot within the search radius of a robot lies
in the (2m + 1) × (2m + 1) cells around it (on a ring too short for 2m + 1 distinct
columns, in every column). The grid spans the robots' current extent (one ring length in x on a ring) and
has at most ``max_cells`` cells, widened when the robots are spread thinner than that;
robots are placed by a stable counting sort, so the build costs O(N + cells) and
allocates nothing. Cells are numbered column by column (c = ix·ny + iy), so the rows
iy − m … iy + m of one column are one contiguous run of ``items``: a search reads 2m + 1
runs instead of (2m + 1)² cells, and robots sorted by cell are sorted along x, so equal
slices of them are equal stretches of the ring (balanced threads). A search radius of inf gives one cell holding every robot: brute force
over all pairs through the same code.

The grid only chooses which robots are looked at, never what is computed for them, so a
reading does not depend on the grid, the cell order or the robots' order (the readings
are minima with an order-free tie rule).
"""

from __future__ import annotations

import math

import numpy as np

from wallchaos._numba_cache import njit

__all__ = ["build_cells", "cell_index", "nearest_image", "GRID_SIZE"]

#: Layout of the grid description array g: x_lo, cell width, nx, y_lo, cell height, ny,
#: ring length (0 off a ring), search radius.
GRID_SIZE = 8


@njit(_nrt=False, inline="always")
def cell_index(x, y, g):
    """(ix, iy) of the cell holding position (x, y) under grid g (cell 0 for a position
    that is not finite: int() of NaN is undefined, and the index must stay in the tables)."""
    if not (math.isfinite(x) and math.isfinite(y)):
        return 0, 0
    nx = int(g[2])
    ny = int(g[5])
    L = g[6]
    if L > 0.0:
        xr = x - L * math.floor(x / L)
    else:
        xr = x - g[0]
    ix = min(max(int(xr / g[1]), 0), nx - 1)
    iy = min(max(int((y - g[3]) / g[4]), 0), ny - 1)
    return ix, iy


@njit(_nrt=False, inline="always")
def nearest_image(pos, j, x, y, L, inv_L):
    """Robot j's centre relative to (x, y), the nearest image in x on a ring of length L > 0.

    In [−L/2, L/2): a multiplication by 1/L can only move the choice at |wx| ≈ L/2, far out
    of range (L > 2(R + ρ)). ``np.floor`` keeps the float: ``math.floor`` is int-valued in
    numba, and the round trip through an integer cost every candidate two conversions.
    """
    wx = pos[j, 0] - x
    if L > 0.0:
        wx -= L * np.floor(wx * inv_L + 0.5)
    return wx, pos[j, 1] - y


@njit(_nrt=False)
def build_cells(pos, L, C, max_cells, g, cell_of, cstart, items):
    """Sort robots (rows of ``pos``: x, y, …) into cells of side >= C; fills g, cell_of, cstart, items.

    g[7] keeps C, the cell side the list was built for.

    ``cstart`` needs ``max_cells + 1`` entries; robots of cell c are
    ``items[cstart[c]:cstart[c + 1]]``, in increasing index.
    """
    n = pos.shape[0]
    xmin = math.inf
    xmax = -math.inf
    ymin = math.inf
    ymax = -math.inf
    for i in range(n):
        xmin = min(xmin, pos[i, 0])
        xmax = max(xmax, pos[i, 0])
        ymin = min(ymin, pos[i, 1])
        ymax = max(ymax, pos[i, 1])
    if L > 0.0:
        nx = max(1, min(int(L / C), max_cells))
        cw = L / nx
        x_lo = 0.0
    else:
        span = xmax - xmin
        nx = max(1, min(int(span / C) + 1, max_cells))
        cw = max(C, span / nx)
        x_lo = xmin
    span_y = ymax - ymin
    ny = max(1, min(int(span_y / C) + 1, max_cells // nx))
    ch = max(C, span_y / ny)
    g[0] = x_lo
    g[1] = cw
    g[2] = nx
    g[3] = ymin
    g[4] = ch
    g[5] = ny
    g[6] = L
    g[7] = C
    nc = nx * ny
    for c in range(nc + 1):
        cstart[c] = 0
    for i in range(n):
        ix, iy = cell_index(pos[i, 0], pos[i, 1], g)
        c = ix * ny + iy
        cell_of[i] = c
        cstart[c + 1] += 1
    for c in range(nc):
        cstart[c + 1] += cstart[c]
    # Place robots in index order (stable); cstart[c] is advanced as a cursor, then restored.
    for i in range(n):
        c = cell_of[i]
        items[cstart[c]] = i
        cstart[c] += 1
    for c in range(nc, 0, -1):
        cstart[c] = cstart[c - 1]
    cstart[0] = 0

