"""The SE(2) lattice on which formations are searched: cell centres (x, y, yaw).

Resolution adapts to the map: about 15k planar cells (5-10 cm, rounded to whole
centimetres, nodes on multiples of the step from the map corner so round-numbered walls
and passages fall on grid lines) and as many yaw bins (48-96) as a budget of about two
million cells allows. A small lab thus gets the fine spacing its 65 cm passage (6.6 cm
clearance per side for a 51.7 cm base) needs, while large scenes stay cheap.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Lattice:
    x0: float
    y0: float
    step: float
    nx: int
    ny: int
    n_yaw: int

    @classmethod
    def covering(cls, bounds, planar_cells: int = 15000, cell_budget: int = 2_200_000, refine: int = 1) -> Lattice:
        (x0, y0), (x1, y1) = bounds
        step = round(min(max(math.sqrt((x1 - x0) * (y1 - y0) / planar_cells), 0.05), 0.10), 2)
        nx, ny = int(math.ceil((x1 - x0) / step)) - 1, int(math.ceil((y1 - y0) / step)) - 1
        n_yaw = int(np.clip(8 * (cell_budget // (nx * ny) // 8), 48, 96))
        step /= refine
        nx, ny = int(math.ceil((x1 - x0) / step)) - 1, int(math.ceil((y1 - y0) / step)) - 1
        return cls(x0 + step, y0 + step, step, nx, ny, n_yaw * refine)

    @property
    def shape(self) -> tuple[int, int, int]:
        return (self.n_yaw, self.ny, self.nx)

    @property
    def yaw_step(self) -> float:
        return 2 * math.pi / self.n_yaw

    def yaws(self) -> np.ndarray:
        return -math.pi + self.yaw_step * np.arange(self.n_yaw)

    def xs(self) -> np.ndarray:
        return self.x0 + self.step * np.arange(self.nx)

    def ys(self) -> np.ndarray:
        return self.y0 + self.step * np.arange(self.ny)

    def nearest(self, x: float, y: float, yaw: float) -> tuple[int, int, int]:
        ix = int(np.clip(round((x - self.x0) / self.step), 0, self.nx - 1))
        iy = int(np.clip(round((y - self.y0) / self.step), 0, self.ny - 1))
        t = int(round((yaw + math.pi) / self.yaw_step)) % self.n_yaw
        return t, iy, ix
