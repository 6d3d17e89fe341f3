"""Tests for warp_csph.neighbors.NeighborGrid: pair lists against numpy brute force, cell ordering, errors.

Brute force: all ordered pairs (i, j), i != j, with minimum-image distance < r (float64 arithmetic on the positions
actually handed to the grid). Radii are nudged so that no pair distance lies within a margin of r (1e-9 relative in
float64, 1e-5 in float32, whose positions and arithmetic carry ~1e-7 relative error), so the expected set is
unambiguous in either precision.
"""

import itertools

import numpy as np
import pytest
import warp as wp

from warp_csph.neighbors import CellGrid, NeighborGrid, query_box, query_rows, row_span

wp.config.quiet = True

SCALARS = {"f32": (wp.float32, np.float32, 1e-5), "f64": (wp.float64, np.float64, 1e-9)}
# Box lengths per dim [m] and a nominal radius giving ~10-30 neighbours per particle for the point counts below
BOX = {1: (1.0, 0.0, 0.0), 2: (1.0, 0.7, 0.0), 3: (1.0, 0.8, 0.6)}
RADIUS = {1: 0.05, 2: 0.12, 3: 0.18}
LATTICE = {1: (200, 1, 1), 2: (20, 14, 1), 3: (7, 6, 5)}
PERIODIC = {
    1: {"none": (False, False, False), "all": (True, False, False)},
    2: {"none": (False, False, False), "all": (True, True, False), "x": (True, False, False)},
    3: {"none": (False, False, False), "all": (True, True, True), "xz": (True, False, True)},
}


def make_points(dim, layout, seed=0):
    """Positions [m] in the box, shape (n, 3), unused axes 0, all coordinates in [0, L)."""
    lengths = np.array(BOX[dim])
    rng = np.random.default_rng(seed + 10 * dim)
    if layout == "random":
        x = np.zeros((300 if dim > 1 else 200, 3))
        x[:, :dim] = rng.uniform(0.0, 0.999, size=(len(x), dim)) * lengths[:dim]
    else:
        # a lattice of cell-centred nodes that tiles the box exactly (so its periodic images are a lattice too)
        counts = LATTICE[dim]
        axes = [(np.arange(counts[k]) + 0.5) * (lengths[k] / counts[k]) if k < dim else np.zeros(1) for k in range(3)]
        x = np.array(list(itertools.product(*axes)))
    return x


def min_image(dx, period):
    out = dx.copy()
    for k in range(3):
        if period[k] > 0.0:
            out[..., k] -= period[k] * np.round(dx[..., k] / period[k])
    return out


def brute_distances(x, period):
    d = min_image(x[None, :, :] - x[:, None, :], period)
    dist = np.sqrt(np.sum(d * d, axis=-1))
    np.fill_diagonal(dist, np.inf)
    return dist


def safe_radius(dist, r0, rel_margin):
    """The first of r0 (1 + 0.01 k) with no pair distance within rel_margin r of it."""
    for k in range(100):
        r = r0 * (1.0 + 0.01 * k)
        if not np.any(np.abs(dist - r) < rel_margin * r):
            return r
    raise AssertionError("no safe radius found")


def brute_pairs(dist, r):
    i, j = np.nonzero(dist < r)
    return set(zip(i.tolist(), j.tolist()))


def grid_pairs(grid, x_wp, r):
    pairs = grid.pairs(x_wp, r)
    as_set = set(map(tuple, pairs.tolist()))
    assert len(as_set) == len(pairs), "duplicate pairs"
    return as_set


def setup(dim, periodic_name, layout, scalar_name, seed=0):
    wp_scalar, np_scalar, margin = SCALARS[scalar_name]
    periodic = PERIODIC[dim][periodic_name]
    lengths = np.array(BOX[dim])
    x = make_points(dim, layout, seed).astype(np_scalar)
    period = np.where(periodic, lengths, 0.0)
    dist = brute_distances(x.astype(np.float64), period)
    r = safe_radius(dist, RADIUS[dim], margin)
    grid = NeighborGrid(lengths, periodic, dim, scalar=wp_scalar, device="cpu")
    x_wp = wp.array(x, dtype=grid.vec3, device="cpu")
    return grid, x, x_wp, dist, r


CASES = [(dim, per, layout, sc) for dim in (1, 2, 3) for per in PERIODIC[dim] for layout in ("random", "lattice")
         for sc in SCALARS]


@pytest.mark.parametrize("dim, periodic_name, layout, scalar_name", CASES,
                         ids=[f"{d}d-per_{p}-{l}-{s}" for d, p, l, s in CASES])
def test_pairs_match_brute_force(dim, periodic_name, layout, scalar_name):
    # Given a point set in a box, periodic on none / all / a subset of axes, and a radius r away from all distances
    grid, x, x_wp, dist, r = setup(dim, periodic_name, layout, scalar_name)
    # When the grid is sized for r and asked for the pairs within r
    assert grid.set_width(r, len(x)) is True
    found = grid_pairs(grid, x_wp, r)
    # Then it returns exactly the ordered pairs (i, j), i != j, with minimum-image distance < r
    expected = brute_pairs(dist, r)
    assert len(expected) > 5 * len(x)  # non-trivial: several neighbours per particle
    if periodic_name != "none":
        # and some of them are found only through the periodic images
        direct = brute_pairs(brute_distances(x.astype(np.float64), np.zeros(3)), r)
        assert expected - direct
    assert found == expected, (len(found - expected), len(expected - found))


@pytest.mark.parametrize("scalar_name", list(SCALARS))
def test_width_reuse_and_resize(scalar_name):
    # Given a 2D grid periodic in x, sized for r
    grid, x, x_wp, dist, r = setup(2, "x", "random", scalar_name, seed=5)
    assert grid.set_width(r, len(x)) is True
    # When the support shrinks a little (0.9 r) or grows within the 5 % margin (1.03 r), the grid is kept
    _, _, margin = SCALARS[scalar_name]
    for factor in (0.9, 1.03):
        rk = safe_radius(dist, factor * r, margin)
        assert grid.set_width(rk, len(x)) is False
        # Then the pairs within the new radius are still exact
        assert grid_pairs(grid, x_wp, rk) == brute_pairs(dist, rk)
    # When it shrinks a lot (0.3 r), the grid is re-sized finer and still exact
    rk = safe_radius(dist, 0.3 * r, margin)
    assert grid.set_width(rk, len(x)) is True
    assert grid.width[:2].max() < r
    assert grid_pairs(grid, x_wp, rk) == brute_pairs(dist, rk)
    # and a radius beyond the cell width is refused
    with pytest.raises(ValueError, match="exceeds the cell width"):
        grid.pairs(x_wp, 2.0 * r)


@pytest.mark.parametrize("lengths", [(10.0, 10.0, 10.0), (0.0, 0.0, 0.0)], ids=["large-box", "unknown-extent"])
def test_coarse_aliased_grid(lengths):
    # Given 3D clustered points in a large open box (cells capped at 4 n, so distant cells share hash buckets), or a
    # box of unknown extent (length 0 on every axis: one cell per axis)
    rng = np.random.default_rng(7)
    centres = np.array([[1.0, 1.0, 1.0], [8.5, 2.0, 6.0], [4.0, 9.0, 9.5]])
    x = (centres[rng.integers(0, 3, 300)] + rng.normal(scale=0.08, size=(300, 3))).clip(0.0, 9.99)
    dist = brute_distances(x, np.zeros(3))
    r = safe_radius(dist, 0.05, 1e-9)
    grid = NeighborGrid(lengths, (False, False, False), 3, scalar=wp.float64, device="cpu")
    grid.set_width(r, len(x))
    # When the pairs are listed
    found = grid_pairs(grid, wp.array(x, dtype=grid.vec3, device="cpu"), r)
    # Then they are exactly the brute-force pairs (aliased candidates are rejected by the distance test)
    assert np.prod(grid.dims) <= 4 * len(x)
    assert found == brute_pairs(dist, r) and len(found) > len(x)


@pytest.mark.parametrize("dim, periodic_name, scalar_name",
                         [(1, "all", "f64"), (2, "x", "f32"), (3, "all", "f64"), (3, "none", "f32")])
def test_cell_order_sorts_cell_keys(dim, periodic_name, scalar_name):
    # Given a random point set and a grid sized for its radius
    grid, x, x_wp, dist, r = setup(dim, periodic_name, "random", scalar_name, seed=3)
    grid.set_width(r, len(x))
    # When the cell order is requested
    perm = grid.cell_order(x_wp).numpy()
    # Then it is a permutation of 0..n-1
    assert perm.shape == (len(x),)
    np.testing.assert_array_equal(np.sort(perm), np.arange(len(x)))
    # and the linear cell keys (z dims_y + y) dims_x + x of the permuted particles are non-decreasing; the keys are
    # recomputed here in the grid's precision (cell coordinate = x * (1/width), one rounding)
    _, np_scalar, _ = SCALARS[scalar_name]
    inv_w = (1.0 / grid.width).astype(np_scalar)
    cells = np.floor(x.astype(np_scalar) * inv_w).astype(np.int64) % np.array(grid.dims)
    keys = (cells[:, 2] * grid.dims[1] + cells[:, 1]) * grid.dims[0] + cells[:, 0]
    assert np.all(np.diff(keys[perm]) >= 0)
    assert len(np.unique(keys)) > 3  # several cells are occupied, so the order is not trivial


@pytest.mark.parametrize("length, width", [(1.0, 0.4), (1.0, 0.34), (0.29, 0.1)])
def test_periodic_box_shorter_than_three_supports(length, width):
    # Given a periodic axis shorter than 3 kernel supports / When the grid is sized / Then ValueError names the axis
    grid = NeighborGrid((length, 1.0, 0.0), (True, False, False), 2, device="cpu")
    with pytest.raises(ValueError, match=r"periodic axis 0: box length .* must be at least 3 kernel supports"):
        grid.set_width(width, 100)


@pytest.mark.parametrize("width", [0.0, -0.1, float("nan"), float("inf")])
def test_width_must_be_positive_and_finite(width):
    # Given a non-positive or non-finite width / When the grid is sized / Then ValueError
    grid = NeighborGrid((1.0, 1.0, 0.0), (False, False, False), 2, device="cpu")
    with pytest.raises(ValueError, match="neighbour cell width must be positive and finite"):
        grid.set_width(width, 100)


@pytest.mark.parametrize("lengths, periodic, dim", [
    ((1.0, 1.0, 1.0), (False, False, True), 2),   # periodic axis beyond dim
    ((1.0, 0.0, 0.0), (True, True, False), 2),    # periodic axis without a length
])
def test_periodic_axis_needs_length_within_dim(lengths, periodic, dim):
    # Given an impossible periodic axis / When the grid is built / Then ValueError names the axis
    with pytest.raises(ValueError, match=r"periodic axis \d needs a positive box length"):
        NeighborGrid(lengths, periodic, dim, device="cpu")


@wp.kernel
def _candidates_ours(grid: CellGrid, xs: wp.array(dtype=wp.vec3d), out: wp.array2d(dtype=int), cnt: wp.array(dtype=int)):
    i = wp.tid()
    n = int(0)
    lo, hi = query_box(grid, xs[i])
    for q in range(query_rows(lo, hi)):
        a, b = row_span(grid, lo, hi, q)
        for s in range(a, b):
            if n < out.shape[1]:
                out[i, n] = grid.ids[s]
            n += 1
    cnt[i] = n


@wp.kernel
def _candidates_warp(grid: wp.uint64, xs: wp.array(dtype=wp.vec3d), out: wp.array2d(dtype=int), cnt: wp.array(dtype=int)):
    i = wp.tid()
    n = int(0)
    for j in wp.hash_grid_query(grid, xs[i], wp.float64(1.0)):
        if n < out.shape[1]:
            out[i, n] = j
        n += 1
    cnt[i] = n


@pytest.mark.parametrize("dim, periodic_name", [(1, "all"), (2, "all"), (2, "x"), (3, "xz"), (3, "none")])
def test_candidates_in_warp_hash_grid_order(dim, periodic_name):
    # Given random points and cell lists sized for the radius, and Warp's own wp.HashGrid built on the same cell
    # coordinates with the same cells (the independent reference the cell lists replaced)
    grid, x, x_wp, dist, r = setup(dim, periodic_name, "random", "f64", seed=11)
    grid.set_width(r, len(x))
    grid.build(x_wp)
    n = len(x)
    ref = wp.HashGrid(*grid.hash_dims, device="cpu", dtype=wp.float64)
    ref.build(grid.xs, 1.0 / grid.subdiv)
    # When both list every particle's candidates in query order
    got = [wp.zeros((n, 400), dtype=int, device="cpu"), wp.zeros(n, dtype=int, device="cpu")]
    want = [wp.zeros((n, 400), dtype=int, device="cpu"), wp.zeros(n, dtype=int, device="cpu")]
    wp.launch(_candidates_ours, n, [grid.cells, grid.xs, *got], device="cpu")
    wp.launch(_candidates_warp, n, [ref.id, grid.xs, *want], device="cpu")
    # Then the sequences are the same, index for index (so pair sums are taken in the same order)
    counts = got[1].numpy()
    assert counts.max() <= 400 and counts.min() > 5
    np.testing.assert_array_equal(counts, want[1].numpy())
    np.testing.assert_array_equal(got[0].numpy(), want[0].numpy())


@pytest.mark.parametrize("rank", [False, True])
def test_cells_sorted_whatever_order_the_atomics_gave(rank):
    # Given built 3D cell lists, ordered by sorting each cell or by each particle's rank in its cell (on the CPU
    # the atomics run in index order, so each cell is already sorted)
    grid, x, x_wp, dist, r = setup(3, "all", "random", "f64", seed=2)
    grid.RANK_PER_CELL = -1 if rank else 10 ** 9
    grid.set_width(r, len(x))
    grid.build(x_wp)
    assert (grid._binned is not None) == rank
    ids = grid.cells.ids.numpy()
    start = grid.cells.start.numpy()[:-1]
    count = np.diff(grid.cells.start.numpy())
    assert count.sum() == len(x) and count.max() >= 3
    assert not grid.cells.count.numpy().any()  # the binning's counts are zeroed for the next build
    # When each cell's indices are shuffled (as the GPU's atomics may leave them) and the ordering runs again
    rng = np.random.default_rng(0)
    shuffled = ids.copy()
    for a, c in zip(start, count):
        shuffled[a:a + c] = rng.permutation(shuffled[a:a + c])
    assert not np.array_equal(shuffled, ids)
    if rank:
        grid._binned.assign(shuffled)
        grid.cells.ids.zero_()
        wp.launch(grid._kernels["rank_cells"], len(x), [grid.cells, grid._cell, grid._binned], device="cpu")
    else:
        grid.cells.ids.assign(shuffled)
        wp.launch(grid._kernels["sort_cells"], len(count), [grid.cells], device="cpu")
    # Then every cell holds its particles in ascending order again: the stable order of a sort by cell
    np.testing.assert_array_equal(grid.cells.ids.numpy(), ids)
    np.testing.assert_array_equal(ids, np.argsort(grid._cell.numpy(), kind="stable"))


def test_rank_or_sort_by_particles_per_cell():
    # Given the solver's cells on liquid boxes: 2D half cells hold ~2 particles, 3D support-wide cells ~19
    from warp_csph import bench
    from warp_csph.config import SolverConfig
    from warp_csph.simulation import Simulation

    for dim, n, rank in ((2, 12, False), (3, 8, True)):
        sim = Simulation(bench.case_scene(dim, n), SolverConfig(), device="cpu")
        sim.solver._regrid(sim.state)
        sim.solver.grid.ensure_cells(sim.state.n)
        grid = sim.solver.grid
        per_cell = sim.state.n / (grid.cells.count.shape[0] - 1)
        # Then the 2D lists are sorted per cell and the 3D ones ranked per particle
        assert (per_cell > grid.RANK_PER_CELL) == rank and (grid._binned is not None) == rank


def test_restore_clear_and_nbytes():
    # Given a grid sized for a radius and its pairs
    grid, x, x_wp, dist, r = setup(2, "all", "random", "f32", seed=4)
    grid.set_width(r, len(x))
    before = grid_pairs(grid, x_wp, r)
    width, dims, n_cells = grid.width.copy(), grid.dims, int(np.prod(grid.hash_dims))
    # Then its device bytes are the cell coordinates (3 floats), ids, cell and slot (3 ints; a ranked grid one
    # more) per particle and the start and count (with one end entry each) per cell
    assert grid._binned is None  # 2D half cells: sorted per cell
    assert grid.nbytes() == len(x) * (3 * 4 + 3 * 4) + 2 * (n_cells + 1) * 4
    # and a reordering's sort keys and ids (2 x 2n ints) once it has run
    grid.cell_order(x_wp)
    assert grid.nbytes() == len(x) * (3 * 4 + 3 * 4 + 4 * 4) + 2 * (n_cells + 1) * 4
    # When it is cleared, then restored with the same cells (as a checkpoint does)
    grid.clear()
    assert grid.cells is None and grid.width is None
    grid.restore(width, dims, len(x))
    # Then it gives the same pairs
    assert grid_pairs(grid, x_wp, r) == before
