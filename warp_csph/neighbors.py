"""Neighbour search on ``wp.HashGrid`` with periodic axes (minimum image) and cell-order keys.

Positions are stored relative to the domain origin [m]. The grid is built on *cell coordinates*
``x_k / w_k`` with one cell width w_k (at least the largest pair support) per axis, so that on a
periodic axis of length L_k there are exactly n_k = L_k / w_k support-wide cells and the grid wraps onto
itself; Warp's hash grid then returns periodic neighbours by itself (cells wrap modulo the grid dims) and
the pair kernel applies the minimum image to the distance. Queries use radius 1 (one support-wide cell)
around the cell coordinate, so every particle within w_k along each axis is a candidate; candidates are
whole hash cells, pair kernels test distance. The hash cells are ``subdiv`` (2) times finer than the
support-wide cells (2 n_k per periodic axis): a query then scans 5 half-width cells per axis, 2.5 w
instead of 3 w, so 0.58x the candidates in 3D and 0.69x in 2D (``docs/benchmarks.md``).
"""

import math
from typing import Any

import numpy as np
import warp as wp

MAX_CELLS_PER_AXIS = 1 << 16


@wp.func
def min_image(dx: Any, period: Any):
    """Minimum-image displacement [m] of two positions wrapped into [0, L] (so |dx_k| <= L): on each axis
    with period L > 0, dx - L if dx > L/2 and dx + L if dx < -L/2. No division (this runs for every
    candidate of every pair pass), and exactly antisymmetric: min_image(-dx) = -min_image(dx), ties at
    |dx| = L/2 included (both of which are minimum images)."""
    out = dx
    zero = type(dx[0])(0.0)
    half = type(dx[0])(0.5)
    for k in range(3):
        length = period[k]
        if length > zero:
            h = half * length
            if dx[k] > h:
                out[k] = dx[k] - length
            elif dx[k] < -h:
                out[k] = dx[k] + length
    return out


@wp.func
def wrap_position(x: Any, period: Any):
    """Wrap a position into [0, L) on each periodic axis (positions are relative to the origin)."""
    out = x
    for k in range(3):
        if period[k] > type(x[0])(0.0):
            out[k] = x[k] - period[k] * wp.floor(x[k] / period[k])
    return out


_KERNELS = {}


def _kernels(scalar):
    if scalar in _KERNELS:
        return _KERNELS[scalar]
    vec3 = wp.types.vector(3, scalar)
    module = wp.get_module(f"warp_csph_neighbors_{wp.types.type_repr(scalar)}")

    @wp.kernel(module=module)
    def cell_coords(x: wp.array(dtype=vec3), inv_width: vec3, out: wp.array(dtype=vec3)):
        i = wp.tid()
        out[i] = wp.cw_mul(x[i], inv_width)

    @wp.kernel(module=module)
    def cell_keys(xs: wp.array(dtype=vec3), dims: wp.vec3i, keys: wp.array(dtype=int), ids: wp.array(dtype=int)):
        i = wp.tid()
        c = wp.vec3i(0, 0, 0)
        for k in range(3):
            ck = int(wp.floor(xs[i][k])) % dims[k]
            if ck < 0:
                ck += dims[k]
            c[k] = ck
        keys[i] = (c[2] * dims[1] + c[1]) * dims[0] + c[0]
        ids[i] = i

    @wp.kernel(module=module)
    def pair_count(grid: wp.uint64, xs: wp.array(dtype=vec3), x: wp.array(dtype=vec3), period: vec3,
                   radius: scalar, counts: wp.array(dtype=int)):
        i = wp.tid()
        n = int(0)
        for j in wp.hash_grid_query(grid, xs[i], scalar(1.0)):
            if j != i:
                if wp.length(min_image(x[j] - x[i], period)) < radius:
                    n += 1
        counts[i] = n

    @wp.kernel(module=module)
    def pair_fill(grid: wp.uint64, xs: wp.array(dtype=vec3), x: wp.array(dtype=vec3), period: vec3,
                  radius: scalar, start: wp.array(dtype=int), pairs: wp.array(dtype=wp.vec2i)):
        i = wp.tid()
        n = start[i]
        for j in wp.hash_grid_query(grid, xs[i], scalar(1.0)):
            if j != i:
                if wp.length(min_image(x[j] - x[i], period)) < radius:
                    pairs[n] = wp.vec2i(i, j)
                    n += 1

    _KERNELS[scalar] = (cell_coords, cell_keys, pair_count, pair_fill)
    return _KERNELS[scalar]


class NeighborGrid:
    """Hash grid over particles in a box, periodic on any subset of axes.

    lengths: box edge lengths [m] (3 values; unused axes may be 0); periodic: 3 bools; dim: 1, 2 or 3.
    Call ``set_width(w)`` with the largest pair support radius [m] before ``build``; it re-sizes the
    grid only when needed. ``build(x)`` hashes positions x (relative to the box origin, shape [n, 3]).
    ``width``/``dims``: the support-wide cells (and cell_order's keys); the hash grid itself has
    ``subdiv`` times as many cells per axis (``hash_dims``).
    """

    SUBDIV = {1: 2, 2: 2, 3: 1}
    """Hash cells per support-wide cell and axis, by dimension (1: the query scans 3 cells per axis, 2: 5
    half cells). Measured on an H100 (docs/benchmarks.md, 2026-12-12, CSPH, 16M particles): half cells make
    the 2D step 9 % faster (27.5 vs 30.2 ms) and the 3D step 8 % slower (152 vs 140 ms; 125 cell lookups
    outweigh the 0.58x candidates there)."""

    def __init__(self, lengths, periodic, dim: int, scalar=wp.float64, device=None, subdiv: int | None = None):
        self.lengths = np.asarray(lengths, dtype=np.float64)
        self.periodic = tuple(bool(p) for p in periodic)
        self.dim = dim
        self.scalar = scalar
        self.vec3 = wp.types.vector(3, scalar)
        self.device = wp.get_device(device)
        for k in range(3):
            if self.periodic[k] and not (k < dim and self.lengths[k] > 0.0):
                raise ValueError(f"periodic axis {k} needs a positive box length within dim={dim}, got {self.lengths[k]!r}")
        self.period = self.vec3(*[self.lengths[k] if self.periodic[k] else 0.0 for k in range(3)])
        self.width = None
        self.dims = None
        self.grid = None
        self.xs = None
        self.subdiv = int(self.SUBDIV[dim] if subdiv is None else subdiv)
        if self.subdiv < 1:
            raise ValueError(f"subdiv must be >= 1, got {subdiv!r}")
        self._kernels = _kernels(scalar)

    def set_width(self, width: float, n_particles: int, margin: float = 1.05, shrink: float = 1.3) -> bool:
        """Ensure cells are at least ``width`` [m] wide; returns True if the grid was re-sized.

        The solver calls this before every build with the current largest support, so cells only need
        a small ``margin`` (fewer re-allocations while supports grow); the grid is rebuilt smaller once the
        cells exceed ``shrink`` x width. Every 1 % of cell width costs ~3 % more candidates in 3D (the
        query scans 27 cells). Periodic axes get exactly L / floor(L / w) cells.
        """
        if not (math.isfinite(width) and width > 0.0):
            raise ValueError(f"neighbour cell width must be positive and finite, got {width!r}")
        if self.width is not None and width <= self.width[: self.dim].min() and width * shrink > self.width[: self.dim].min():
            return False
        target = width * margin
        cap_total = max(64, 4 * n_particles)
        dims = [1, 1, 1]
        w = [1.0, 1.0, 1.0]
        for k in range(self.dim):
            if self.periodic[k]:
                n = int(math.floor(self.lengths[k] / width))
                if n < 3:
                    raise ValueError(
                        f"periodic axis {k}: box length {self.lengths[k]!r} m must be at least 3 kernel supports ({3 * width!r} m)")
                # the margin where the box allows it, else the exact width (cells never below `width`)
                n = min(max(int(math.floor(self.lengths[k] / target)), 3), n, MAX_CELLS_PER_AXIS)
                dims[k], w[k] = n, self.lengths[k] / n
            else:
                extent = self.lengths[k] if self.lengths[k] > 0.0 else target
                dims[k] = max(1, min(int(math.ceil(extent / target)) + 2, MAX_CELLS_PER_AXIS))
                w[k] = target
        sub = [self.subdiv if k < self.dim else 1 for k in range(3)]
        while dims[0] * dims[1] * dims[2] * sub[0] * sub[1] * sub[2] > cap_total:
            k = int(np.argmax([dims[a] if not self.periodic[a] else 0 for a in range(3)]))
            if self.periodic[k] or dims[k] == 1:
                break
            dims[k] = max(1, dims[k] // 2)
        self.width = np.array(w)
        self.dims = tuple(dims)
        self.grid = wp.HashGrid(*self.hash_dims, device=self.device, dtype=self.scalar)
        self.grid.reserve(n_particles)  # no re-allocation in build (graph capture)
        return True

    @property
    def hash_dims(self) -> tuple:
        """Cells of the hash grid per axis: ``subdiv`` x ``dims`` on the axes within dim."""
        return tuple(d * self.subdiv if k < self.dim else d for k, d in enumerate(self.dims))

    @property
    def inv_width(self):
        return self.vec3(*(1.0 / self.width))

    def build(self, x: wp.array) -> None:
        """Hash positions ``x`` (relative to the origin, periodic axes wrapped into [0, L))."""
        self.build_cells(x)
        self.build_hash()

    def ensure_cells(self, n: int) -> None:
        """Allocate the cell-coordinate array for n points (before a graph capture)."""
        if self.xs is None or self.xs.shape[0] != n:
            self.xs = wp.empty(n, dtype=self.vec3, device=self.device)

    def build_cells(self, x: wp.array) -> None:
        """First half of ``build``: cell coordinates x / width (one kernel launch)."""
        n = x.shape[0]
        self.ensure_cells(n)
        wp.launch(self._kernels[0], n, [x, self.inv_width, self.xs], device=self.device)

    def build_hash(self) -> None:
        """Second half of ``build``: Warp's hash-grid build on the cell coordinates (cells 1/subdiv wide)."""
        self.grid.build(self.xs, 1.0 / self.subdiv)

    @property
    def module(self):
        """The Warp module of this grid's kernels (to load before a graph capture)."""
        return self._kernels[0].module

    def cell_order(self, x: wp.array) -> wp.array:
        """Permutation that sorts particles by linear cell index (for physical reordering)."""
        n = x.shape[0]
        self.build(x)
        keys = wp.empty(2 * n, dtype=int, device=self.device)
        ids = wp.empty(2 * n, dtype=int, device=self.device)
        wp.launch(self._kernels[1], n, [self.xs, wp.vec3i(*self.dims), keys, ids], device=self.device)
        wp.utils.radix_sort_pairs(keys, ids, n)
        return ids[:n]

    def pairs(self, x: wp.array, radius: float) -> np.ndarray:
        """All ordered pairs (i, j), i != j, with minimum-image distance < radius [m]; shape [n_pairs, 2].

        ``radius`` must not exceed the cell width set by ``set_width``.
        """
        if self.width is None:
            raise ValueError("call NeighborGrid.set_width(width, n) before pairs()")
        if radius > self.width[: self.dim].min() * (1 + 1e-12):
            raise ValueError(f"radius {radius!r} exceeds the cell width {self.width[: self.dim].min()!r}")
        n = x.shape[0]
        self.build(x)
        counts = wp.empty(n, dtype=int, device=self.device)
        wp.launch(self._kernels[2], n, [self.grid.id, self.xs, x, self.period, self.scalar(radius), counts], device=self.device)
        c = counts.numpy()
        start = np.concatenate([[0], np.cumsum(c)[:-1]]).astype(np.int32)
        out = wp.empty(max(int(c.sum()), 1), dtype=wp.vec2i, device=self.device)
        wp.launch(self._kernels[3], n, [self.grid.id, self.xs, x, self.period, self.scalar(radius),
                                        wp.array(start, dtype=int, device=self.device), out], device=self.device)
        return out.numpy()[: int(c.sum())]
