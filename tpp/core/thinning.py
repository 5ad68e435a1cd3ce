"""Zhang and Suen's parallel thinning, compiled, visiting only the border of what is left.

The result is ``skimage.morphology.skeletonize``'s (its Zhang-Suen method) pixel for pixel: the
same two sub-iterations, each deciding every pixel from the image as it was when the
sub-iteration began, repeated until nothing is removed. Only a set pixel with an unset neighbour
can be removed (all eight set: no 0-1 transition around it), so each sub-iteration looks at the
set pixels next to an unset one and no others; after it, the set neighbours of the removed pixels
join them. skimage scans the whole image in every sub-iteration; on fine grids, where the free
space is hundreds of cells thick, that is most of the cost.

Zhang, T. Y. and Suen, C. Y. (1984), A fast parallel algorithm for thinning digital patterns,
Communications of the ACM 27(3).
"""

from __future__ import annotations

import numba
import numpy as np
from numpy.typing import NDArray

__all__ = ["skeleton"]

#: Neighbour offsets ``(row, col)``; neighbour ``k`` is bit ``k`` of a pattern (the north-west
#: one first, then clockwise, as scikit-image numbers them).
_RING = ((-1, -1), (-1, 0), (-1, 1), (0, 1), (1, 1), (1, 0), (1, -1), (0, -1))

#: Per pattern of the eight neighbours (bit ``k`` set: neighbour ``_RING[k]`` set), whether the
#: centre goes in the first sub-iteration (1), the second (2), both (3) or neither (0): the
#: table of scikit-image's Zhang-Suen ``skeletonize`` (BSD-3-Clause), which differs from the
#: textbook tests in 25 patterns; the tests check the result against scikit-image's.
_TABLE = np.array(
    [
        int(c)
        for c in (
            "0001001300311013000000002020303300000000300000000000000020003022"
            "0000000000000000000000000000000020000000200020003000000030003020"
            "0031001300000001000000000000000131000000000000002000000000000000"
            "2313001300000001000000000000000023010001000000003301000022002000"
        )
    ],
    dtype=np.uint8,
)


@numba.njit(cache=True)
def _thin(image: NDArray[np.uint8], table: NDArray[np.uint8]) -> NDArray[np.uint8]:
    rows, cols = image.shape
    grid = image.copy()  # padded by the caller: the outer ring is unset
    queued = np.zeros((rows, cols), dtype=np.uint8)
    dr = np.array([-1, -1, -1, 0, 1, 1, 1, 0])  # _RING's rows
    dc = np.array([-1, 0, 1, 1, 1, 0, -1, -1])  # and columns
    # The border: set pixels with an unset neighbour, in row-major order.
    border = np.empty((rows * cols, 2), dtype=np.int64)
    size = 0
    for r in range(1, rows - 1):
        for c in range(1, cols - 1):
            if grid[r, c]:
                for k in range(8):
                    if not grid[r + dr[k], c + dc[k]]:
                        border[size, 0], border[size, 1] = r, c
                        queued[r, c] = 1
                        size += 1
                        break
    removed = np.empty((rows * cols, 2), dtype=np.int64)
    changed = True
    while changed:
        changed = False
        for sub in range(2):
            want = 1 if sub == 0 else 2
            count = 0
            for j in range(size):
                r, c = border[j, 0], border[j, 1]
                if not grid[r, c]:
                    continue
                pattern = 0
                for k in range(8):
                    if grid[r + dr[k], c + dc[k]]:
                        pattern |= 1 << k
                kind = table[pattern]
                if kind == 3 or kind == want:
                    removed[count, 0], removed[count, 1] = r, c
                    count += 1
            if count == 0:
                continue
            changed = True
            # All decided on the image as it was: now remove them, and queue the set
            # neighbours of each (they are on the border now).
            for j in range(count):
                grid[removed[j, 0], removed[j, 1]] = 0
            keep = 0
            for j in range(size):
                r, c = border[j, 0], border[j, 1]
                if grid[r, c]:
                    border[keep, 0], border[keep, 1] = r, c
                    keep += 1
                else:
                    queued[r, c] = 0
            size = keep
            for j in range(count):
                r, c = removed[j, 0], removed[j, 1]
                for k in range(8):
                    rr, cc = r + dr[k], c + dc[k]
                    if grid[rr, cc] and not queued[rr, cc]:
                        queued[rr, cc] = 1
                        border[size, 0], border[size, 1] = rr, cc
                        size += 1
    return grid


def skeleton(mask: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """The Zhang-Suen skeleton of ``mask`` ``(rows, cols)``, equal to
    ``skimage.morphology.skeletonize(mask)`` (module docstring)."""
    padded = np.zeros((mask.shape[0] + 2, mask.shape[1] + 2), dtype=np.uint8)
    padded[1:-1, 1:-1] = mask
    return np.asarray(_thin(padded, _TABLE)[1:-1, 1:-1], dtype=bool)
