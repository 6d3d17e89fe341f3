"""Neighbour search: cell lists of our own (a counting sort) with periodic axes (minimum image).

Positions are stored relative to the domain origin [m]. The cells are built on *cell coordinates*
``x_k / w_k`` with one cell width w_k (at least the largest pair support) per axis, so that on a
periodic axis of length L_k there are exactly n_k = L_k / w_k support-wide cells and the cells wrap onto
themselves: cell indices are taken modulo the cell counts on every axis, so periodic neighbours are
found by the wrap and the pair kernel applies the minimum image to the distance. Queries cover radius 1
(one support-wide cell) around the cell coordinate, so every particle within w_k along each axis is a
candidate; candidates are whole cells, pair kernels test distance. The cells are ``subdiv`` (2) times
finer than the support-wide cells on each axis within dim (2 n_k per periodic axis): a query then scans 5
half-width cells per axis, 2.5 w instead of 3 w, so 0.58x the candidates in 3D and 0.69x in 2D
(``docs/benchmarks.md``).

The build is a counting sort (``CellGrid``): per-cell counts by atomics (with the cell coordinates, or in
the leapfrog's opening kernel, ``bin_particle``), an exclusive scan into cell starts, a scatter of particle
indices and an insertion sort inside each cell, so a cell's particles are in ascending index order whatever
order the atomics ran in (results are reproducible on the GPU); the sort also zeroes the counts for the
next build, so the leapfrog's build is the scan and two launches besides its opening kernel. Cells
are numbered x fastest, so the cells of one row of a query (fixed y, z) are one contiguous range of the
sorted indices (two where the row wraps): a query reads two cell entries per row instead of per cell.
Candidates come in the order of Warp's ``wp.HashGrid`` query on the same cells (the tests check it
index for index), which this replaced: on an H100 the row walk made the 2D contact pass ~20 % faster
(2026-12-13, ``docs/benchmarks.md``, seventh run); the build's fixed cost stayed about what the hash
grid's radix sort had cost.
"""

import math
from typing import Any

import numpy as np
import warp as wp

MAX_CELLS_PER_AXIS = 1 << 16


@wp.struct
class CellGrid:
    """Cell lists on the device, as the pair kernels take them: cell c (numbered (z dims_y + y) dims_x + x)
    holds ``ids[start[c]:start[c + 1]]``, the particle indices sorted by cell (``start`` has one entry more
    than there are cells; its last is n); ``count`` is the binning's scratch (zero between builds);
    ``dims`` the cells per axis, ``sub`` cells per unit of cell coordinate (``NeighborGrid.subdiv`` on every
    axis: on the axes beyond dim, one cell holds everything)."""

    start: wp.array(dtype=int)
    count: wp.array(dtype=int)
    ids: wp.array(dtype=int)
    dims: wp.vec3i
    sub: int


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


@wp.func
def cell_coord(v: Any):
    """floor(v) as an int; 0 for |v| >= 1e9 or NaN (a runaway particle lands in some cell, not out of the
    index range: cells wrap)."""
    lim = type(v)(1.0e9)
    if v > -lim and v < lim:
        return int(wp.floor(v))
    return int(0)


@wp.func
def wrap_cell(c: int, n: int):
    """c modulo n in [0, n)."""
    w = c % n
    if w < 0:
        w += n
    return w


@wp.func
def cell_of(grid: CellGrid, xs: Any):
    """Linear index of the cell holding cell coordinate xs."""
    s = type(xs[0])(float(grid.sub))
    cx = wrap_cell(cell_coord(xs[0] * s), grid.dims[0])
    cy = wrap_cell(cell_coord(xs[1] * s), grid.dims[1])
    cz = wrap_cell(cell_coord(xs[2] * s), grid.dims[2])
    return (cz * grid.dims[1] + cy) * grid.dims[0] + cx


@wp.func
def query_box(grid: CellGrid, xs: Any):
    """The (virtual, unwrapped) cells within radius 1 of cell coordinate xs: lo, hi per axis, at most
    dims_k cells on axis k (no cell twice)."""
    one = type(xs[0])(1.0)
    s = type(xs[0])(float(grid.sub))
    lo = wp.vec3i(0, 0, 0)
    hi = wp.vec3i(0, 0, 0)
    for k in range(3):
        a = cell_coord((xs[k] - one) * s)
        b = cell_coord((xs[k] + one) * s)
        if b - a >= grid.dims[k]:
            b = a + grid.dims[k] - 1
        lo[k] = a
        hi[k] = b
    return lo, hi


@wp.func
def query_rows(lo: wp.vec3i, hi: wp.vec3i):
    """Number of row parts of a query box: two per (y, z) row (the second is empty unless the row wraps)."""
    return 2 * (hi[1] - lo[1] + 1) * (hi[2] - lo[2] + 1)


@wp.func
def row_span(grid: CellGrid, lo: wp.vec3i, hi: wp.vec3i, r: int):
    """Range [a, b) of ``grid.ids`` for row part r of the query box (lo, hi): rows in (y, z) order with
    y fastest, parts in the order of increasing virtual x (the cells from wrap(lo_x) to the row's end,
    then those from 0 past the wrap)."""
    ny = hi[1] - lo[1] + 1
    row = r // 2
    cy = wrap_cell(lo[1] + row % ny, grid.dims[1])
    cz = wrap_cell(lo[2] + row // ny, grid.dims[2])
    nx = hi[0] - lo[0] + 1
    x0 = wrap_cell(lo[0], grid.dims[0])
    first = wp.min(nx, grid.dims[0] - x0)
    base = (cz * grid.dims[1] + cy) * grid.dims[0]
    c0 = base + x0
    cells = first
    if r % 2 == 1:
        c0 = base
        cells = nx - first
    a = int(0)
    b = int(0)
    if cells > 0:
        c1 = c0 + cells - 1
        a = grid.start[c0]
        b = grid.start[c1 + 1]
    return a, b


@wp.func
def bin_particle(grid: CellGrid, i: int, xs: Any, cell: wp.array(dtype=int), slot: wp.array(dtype=int)):
    """Count particle i (cell coordinate xs) into its cell: the cell into cell[i], its place among the
    cell's particles (in atomic order) into slot[i]. ``NeighborGrid.build_lists`` completes the build."""
    c = cell_of(grid, xs)
    cell[i] = c
    slot[i] = wp.atomic_add(grid.count, c, 1)


_KERNELS = {}


def _kernels(scalar):
    if scalar in _KERNELS:
        return _KERNELS[scalar]
    vec3 = wp.types.vector(3, scalar)
    module = wp.get_module(f"warp_csph_neighbors_{wp.types.type_repr(scalar)}")

    @wp.kernel(module=module)
    def cell_coords(x: wp.array(dtype=vec3), inv_width: vec3, grid: CellGrid, out: wp.array(dtype=vec3),
                    cell: wp.array(dtype=int), slot: wp.array(dtype=int)):
        i = wp.tid()
        xs = wp.cw_mul(x[i], inv_width)
        out[i] = xs
        bin_particle(grid, i, xs, cell, slot)

    @wp.kernel(module=module)
    def scatter_cells(grid: CellGrid, cell: wp.array(dtype=int), slot: wp.array(dtype=int),
                      out: wp.array(dtype=int)):
        i = wp.tid()
        out[grid.start[cell[i]] + slot[i]] = i

    # the binning's atomics gave each cell's slots in any order: ascending indices make the pair sums' order,
    # and so the results, reproducible; two ways to them (``NeighborGrid.RANK_PER_CELL`` picks one)

    @wp.kernel(module=module)
    def sort_cells(grid: CellGrid):
        # one thread per cell sorts it in place (cheap for the few particles of 2D half cells)
        c = wp.tid()
        grid.count[c] = 0  # for the next build (the scan has read it)
        a = grid.start[c]
        b = grid.start[c + 1]
        for k in range(a + 1, b):
            v = grid.ids[k]
            m = k - 1
            while m >= a:
                u = grid.ids[m]
                if u <= v:
                    break
                grid.ids[m + 1] = u
                m -= 1
            grid.ids[m + 1] = v

    @wp.kernel(module=module)
    def rank_cells(grid: CellGrid, cell: wp.array(dtype=int), binned: wp.array(dtype=int)):
        # one thread per particle places it by its rank among its cell's binned indices (3D cells of ~16)
        i = wp.tid()
        c = cell[i]
        grid.count[c] = 0  # for the next build (the scan has read it); empty cells were never counted
        a = grid.start[c]
        b = grid.start[c + 1]
        r = int(0)
        for k in range(a, b):
            if binned[k] < i:
                r += 1
        grid.ids[a + r] = i

    @wp.kernel(module=module)
    def cell_keys(xs: wp.array(dtype=vec3), dims: wp.vec3i, keys: wp.array(dtype=int), ids: wp.array(dtype=int)):
        i = wp.tid()
        c = wp.vec3i(0, 0, 0)
        for k in range(3):
            c[k] = wrap_cell(cell_coord(xs[i][k]), dims[k])
        keys[i] = (c[2] * dims[1] + c[1]) * dims[0] + c[0]
        ids[i] = i

    @wp.kernel(module=module)
    def pair_count(grid: CellGrid, xs: wp.array(dtype=vec3), x: wp.array(dtype=vec3), period: vec3,
                   radius: scalar, counts: wp.array(dtype=int)):
        i = wp.tid()
        n = int(0)
        lo, hi = query_box(grid, xs[i])
        for q in range(query_rows(lo, hi)):
            a, b = row_span(grid, lo, hi, q)
            for s in range(a, b):
                j = grid.ids[s]
                if j != i:
                    if wp.length(min_image(x[j] - x[i], period)) < radius:
                        n += 1
        counts[i] = n

    @wp.kernel(module=module)
    def pair_fill(grid: CellGrid, xs: wp.array(dtype=vec3), x: wp.array(dtype=vec3), period: vec3,
                  radius: scalar, start: wp.array(dtype=int), pairs: wp.array(dtype=wp.vec2i)):
        i = wp.tid()
        n = start[i]
        lo, hi = query_box(grid, xs[i])
        for q in range(query_rows(lo, hi)):
            a, b = row_span(grid, lo, hi, q)
            for s in range(a, b):
                j = grid.ids[s]
                if j != i:
                    if wp.length(min_image(x[j] - x[i], period)) < radius:
                        pairs[n] = wp.vec2i(i, j)
                        n += 1

    _KERNELS[scalar] = {"cell_coords": cell_coords, "scatter_cells": scatter_cells, "sort_cells": sort_cells,
                        "rank_cells": rank_cells, "cell_keys": cell_keys, "pair_count": pair_count,
                        "pair_fill": pair_fill}
    return _KERNELS[scalar]


class NeighborGrid:
    """Cell lists over particles in a box, periodic on any subset of axes.

    lengths: box edge lengths [m] (3 values; unused axes may be 0); periodic: 3 bools; dim: 1, 2 or 3.
    Call ``set_width(w)`` with the largest pair support radius [m] before ``build``; it re-sizes the
    cells only when needed. ``build(x)`` sorts positions x (relative to the box origin, shape [n, 3])
    into the cells. ``width``/``dims``: the support-wide cells (and cell_order's keys); the cell lists
    have ``subdiv`` times as many cells per axis within dim (``hash_dims``); ``cells`` is their
    ``CellGrid`` (None until sized), the argument of the pair kernels.
    """

    RANK_PER_CELL = 4
    """Above this many particles per cell on average, the cell lists are ordered by each particle's rank in
    its cell (``rank_cells``, one thread per particle) rather than by sorting each cell (``sort_cells``, one
    thread per cell). H100, CSPH, 2026-12-25 (docs/benchmarks.md, fifteenth run): 3D (~16 per cell) 0.024 /
    0.285 ms against 0.051 / 0.457 ms at 1M / 16M; 2D half cells (~1.6) 0.0125 / 0.160 against 0.0095 / 0.125."""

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
        self.cells = None
        self.xs = None
        self._cell = None
        self._slot = None
        self._binned = None
        self._sort_keys = self._sort_ids = None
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
                        f"periodic axis {k}: box length {float(self.lengths[k])!r} m must be at least 3 kernel supports "
                        f"({3 * width!r} m)")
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
        self.restore(np.array(w), tuple(dims), n_particles)
        return True

    def restore(self, width, dims: tuple, n_particles: int) -> None:
        """Use support-wide cells of ``width`` [m] (3 values) and ``dims`` per axis (as ``set_width`` chose
        them, e.g. from a checkpoint): allocates the cell lists for n_particles."""
        self.width = np.asarray(width, dtype=np.float64)
        self.dims = tuple(int(d) for d in dims)
        hd = self.hash_dims
        n_cells = hd[0] * hd[1] * hd[2]
        cells = CellGrid()
        cells.start = wp.zeros(n_cells + 1, dtype=int, device=self.device)
        cells.count = wp.zeros(n_cells + 1, dtype=int, device=self.device)
        cells.ids = wp.zeros(0, dtype=int, device=self.device)
        cells.dims = wp.vec3i(*hd)
        cells.sub = self.subdiv
        self.cells = cells
        self._cell = None
        self.ensure_cells(n_particles)  # no allocation in build (graph capture)

    def clear(self) -> None:
        """Forget the cell sizes (the next ``set_width`` sizes them afresh)."""
        self.width = self.dims = self.cells = None

    @property
    def hash_dims(self) -> tuple:
        """Cells of the cell lists per axis: ``subdiv`` x ``dims`` on the axes within dim."""
        return tuple(d * self.subdiv if k < self.dim else d for k, d in enumerate(self.dims))

    @property
    def inv_width(self):
        return self.vec3(*(1.0 / self.width))

    def build(self, x: wp.array) -> None:
        """Sort positions ``x`` (relative to the origin, periodic axes wrapped into [0, L)) into the cells."""
        self.build_cells(x)
        self.build_lists()

    def ensure_cells(self, n: int) -> None:
        """Allocate the cell coordinates and the per-particle lists for n points (before a graph capture)."""
        if self.xs is None or self.xs.shape[0] != n:
            self.xs = wp.empty(n, dtype=self.vec3, device=self.device)
        if self.cells is not None and (self._cell is None or self._cell.shape[0] != n):
            self.cells.ids = wp.zeros(n, dtype=int, device=self.device)
            self._cell = wp.empty(n, dtype=int, device=self.device)
            self._slot = wp.empty(n, dtype=int, device=self.device)
        if self.cells is not None:
            rank = n > self.RANK_PER_CELL * (self.cells.count.shape[0] - 1)
            if not rank:
                self._binned = None
            elif self._binned is None or self._binned.shape[0] != n:
                self._binned = wp.empty(n, dtype=int, device=self.device)

    def nbytes(self) -> int:
        """Device bytes of the cell coordinates and cell lists."""
        arrays = [self.xs, self._cell, self._slot, self._binned, self._sort_keys, self._sort_ids]
        if self.cells is not None:
            arrays += [self.cells.start, self.cells.count, self.cells.ids]
        return sum(a.capacity for a in arrays if a is not None)

    @property
    def arrays(self) -> tuple:
        """The device arrays a captured build uses (a graph is valid while these stay)."""
        c = self.cells
        arrays = (self.xs, self._cell, self._slot, self._binned) + ((c.start, c.count, c.ids) if c is not None else ())
        return tuple(a for a in arrays if a is not None)

    def build_cells(self, x: wp.array) -> None:
        """First half of ``build``: cell coordinates x / width, binned into the cells (one launch; the counts
        are zeroed first, in case a kernel of the caller's binned already, e.g. for cells since re-sized)."""
        n = x.shape[0]
        self.ensure_cells(n)
        self.cells.count.zero_()
        wp.launch(self._kernels["cell_coords"], n, [x, self.inv_width, self.cells, self.xs, self._cell, self._slot],
                  device=self.device)

    def build_lists(self) -> None:
        """Second half of ``build``, after the binning (``build_cells``, or ``bin_particle`` in a kernel of
        the caller's with ``cell_args``): the counts' exclusive scan into cell starts, the scatter of
        particle indices (in atomic order), each cell into ascending order (``RANK_PER_CELL``) and the counts
        zeroed (a scan and two launches; no host synchronisation). Every binning must be followed by this
        before the next."""
        c, k, n, dev = self.cells, self._kernels, self.xs.shape[0], self.device
        wp.utils.array_scan(c.count, c.start, inclusive=False)
        if self._binned is None:
            wp.launch(k["scatter_cells"], n, [c, self._cell, self._slot, c.ids], device=dev)
            wp.launch(k["sort_cells"], c.count.shape[0] - 1, [c], device=dev)
        else:
            wp.launch(k["scatter_cells"], n, [c, self._cell, self._slot, self._binned], device=dev)
            wp.launch(k["rank_cells"], n, [c, self._cell, self._binned], device=dev)

    @property
    def cell_args(self) -> list:
        """The arguments of ``bin_particle`` besides i and xs: the cells and the per-particle scratch."""
        return [self.cells, self._cell, self._slot]

    @property
    def module(self):
        """The Warp module of this grid's kernels (to load before a graph capture)."""
        return self._kernels["cell_coords"].module

    def ensure_sort(self, n: int) -> None:
        """Allocate ``cell_order``'s sort keys and ids for n points (kept: before a graph capture)."""
        if self._sort_keys is None or self._sort_keys.shape[0] != 2 * n:
            self._sort_keys = wp.empty(2 * n, dtype=int, device=self.device)
            self._sort_ids = wp.empty(2 * n, dtype=int, device=self.device)

    def cell_order(self, x: wp.array) -> wp.array:
        """Permutation that sorts particles by linear cell index (for physical reordering); a view of the
        grid's sort buffer, valid until the next call."""
        n = x.shape[0]
        self.build(x)
        self.ensure_sort(n)
        keys, ids = self._sort_keys, self._sort_ids
        wp.launch(self._kernels["cell_keys"], n, [self.xs, wp.vec3i(*self.dims), keys, ids], device=self.device)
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
        wp.launch(self._kernels["pair_count"], n, [self.cells, self.xs, x, self.period, self.scalar(radius), counts], device=self.device)
        c = counts.numpy()
        start = np.concatenate([[0], np.cumsum(c)[:-1]]).astype(np.int32)
        out = wp.empty(max(int(c.sum()), 1), dtype=wp.vec2i, device=self.device)
        wp.launch(self._kernels["pair_fill"], n, [self.cells, self.xs, x, self.period, self.scalar(radius),
                                        wp.array(start, dtype=int, device=self.device), out], device=self.device)
        return out.numpy()[: int(c.sum())]
