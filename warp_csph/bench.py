"""Benchmark: CSPH step speed on periodic liquid boxes, with two baselines at equal neighbour count.

    python -m warp_csph.bench --device cuda --dims 3 2 --sizes 1M 4M 16M --json
    warp-csph bench --device cpu --dims 2 3 --sizes 4k 16k            (once cli.py wires ``add_cli``)

Each case is a periodic box (scene ``periodic_box``, dx = 1 mm, relative density/pressure perturbations
1e-3, velocity perturbations 1 m/s, positions jittered by 0.1 dx), n particles per axis with n^dim
closest to the requested size, of one of the ``MATERIALS``: 'water' (Tait water, rho = 1000 kg/m^3,
p = 1e5 Pa, inviscid: the liquid the WCSPH baseline and the issue's minimal pass model), 'water_viscous'
(the same with the library's eta = 1e-3 Pa s: the viscous contact M8–M10 compiled in) or 'aluminium'
(the elastic solid, yield_stress=None: deviatoric stress, elastic contact M11–M13, Jaumann update).
What is measured:

* **whole step**: ``steps`` steps of the integrator (``EVALUATIONS``: Heun two right-hand-side
  evaluations each, the leapfrog one; an evaluation is eos -> neighbour build ->
  [gradient | moments] -> contact; reordering every ``reorder_every`` steps) after ``warmup`` steps,
  bracketed by ``wp.synchronize_device``, launched by one of the ``LOOPS``: 'graph' (``step_many``, one
  captured CUDA graph per step, one read-back per batch), 'eager' (``step_many`` with plain launches) or
  'step' (``SolverCSPH.step`` per step: one read-back of dt each); with ``repeats`` > 1 the fastest loop is
  kept;
* **phases**: a separate loop of ``phase_steps`` steps that runs the solver's step sequence
  (``_step_body``) with each of its ``eval_*`` methods (eos, neighbors, gradient, moments, contact) and
  ``integrate_*`` methods (dt, Heun stages, non-finite check: 'integrate') wrapped in a synchronised timer,
  and times ``reorder`` calls on their own; medians over steps in ms per step, reorder amortised over
  ``reorder_every`` steps, 'other' = whole-step time minus the phases (host work, read-backs, noise);
* **kernels** (``kernel_steps`` > 0, CUDA): every kernel's GPU time per step over that many eager steps,
  from CUDA events around each launch (``kernel_times``); the graph step minus their sum is the time between
  kernels;
* **pairs**: ``solver.last_pairs`` (pairs with r < 2 h_ij, i != j, counted by the contact pass) per
  right-hand-side evaluation x the integrator's evaluations per step;
* **memory per particle**: nbytes of every State array, the solver's scratch arrays and the neighbour
  grid's arrays (cell coordinates, plus Warp's native hash-grid buffers computed from their documented
  allocation: 2 x 1.5 n ints for point ids and cells each, 2 ints per cell), divided by N; on CUDA also
  the growth of Warp's memory pool across building and running the case.

Baselines, same process, same device, same particles in the same memory order:

* ``wcsph``: plain weakly compressible SPH on the project's ``NeighborGrid``: one density-summation pass
  (Tait pressure written there), one force pass (symmetric pressure force, no viscosity), symplectic
  Euler, the same kernel and pair support 2 h_ij = 2 alpha (D_i + D_j), the same reordering schedule;
* ``warp_example``: the kernels of Warp's bundled ``warp/examples/core/example_sph.py`` (Müller et al.
  2003), launched in the order of its ``Example.step`` (grid build, density, acceleration, bounds, kick,
  drift), with its smoothing length raised until its mean neighbour count (non-periodic, as the example
  computes distances) equals ours, and its hash grid sized to the box.

Ratios are step-time ratios: ``ratio_wcsph = t_step(ours) / t_step(wcsph)`` (2 means our step costs twice).
"""

import argparse
import datetime
import gc
import json
import math
import sys
import time

import numpy as np
import warp as wp

from . import __version__
from .config import SolverConfig
from .features import PRECISIONS, SCHEMES
from .materials import load_material
from .neighbors import CellGrid, NeighborGrid, min_image, query_box, query_rows, row_span, wrap_position
from .simulation import Simulation
from .solver import PAIR_BLOCK_CUDA
from . import passes as solver_ctrl
from .sph_kernel import SUPPORT, kernel_spec

EVALUATIONS = {"heun": 2, "leapfrog": 1}
"""Right-hand-side evaluations per step of each integrator (each runs one contact pass)."""

BOX = {"material": "water", "rho": 1000.0, "p": 1.0e5, "dx": 1.0e-3, "amplitude": 1.0e-3, "u0": 1.0,
       "jitter": 0.1, "seed": 1}
"""Parameters of the benchmark's periodic box (scene 'periodic_box'); n and dim come from the case."""

MATERIALS = {
    "water": ({"material": "water"}, {"eta": 0.0}),
    "water_viscous": ({"material": "water"}, {}),
    "aluminium": ({"material": "aluminium", "rho": 2790.0}, {"yield_stress": None}),
}
"""Benchmark materials: (periodic_box parameters over ``BOX``, overrides of the library material)."""

LOOPS = ("graph", "eager", "step")
"""How the timed steps are launched (module doc)."""

CPU_SIZES = {1: (4096, 16384), 2: (4096, 16384), 3: (8000, 32768)}
CUDA_SIZES = (1_000_000, 4_000_000, 16_000_000)


# ---------------------------------------------------------------------------------------------- cases

def parse_size(text) -> int:
    """'4096', '4k' (x1000), '16M' (x1e6), '1e6' -> particle count."""
    if isinstance(text, int):
        return text
    s = str(text).strip()
    mult = 1
    if s[-1:] in ("k", "K"):
        mult, s = 1000, s[:-1]
    elif s[-1:] in ("m", "M"):
        mult, s = 1_000_000, s[:-1]
    try:
        value = float(s) * mult
    except ValueError:
        raise argparse.ArgumentTypeError(f"size must be a number with optional k/M suffix, got {text!r}") from None
    if not (math.isfinite(value) and value >= 1):
        raise argparse.ArgumentTypeError(f"size must be >= 1, got {text!r}")
    return int(round(value))


def n_per_axis(size: int, dim: int) -> int:
    """Particles per axis whose dim-th power is closest to ``size`` (at least 8, the smallest box that
    holds 3 kernel supports)."""
    return max(8, int(round(size ** (1.0 / dim))))


def case_scene(dim: int, n: int, material: str = "water", **overrides):
    """The benchmark box: a periodic_box scene of one of the ``MATERIALS``, ``n`` particles per axis (see
    ``BOX``); the scene's material is the library's with that entry's overrides (inviscid water by default)."""
    from . import scenes

    if material not in MATERIALS:
        raise ValueError(f"material must be one of {tuple(MATERIALS)}, got {material!r}")
    box, mat_overrides = MATERIALS[material]
    entry = scenes.get("periodic_box")
    params = dict(BOX, dim=dim, n=n, t_end=1.0)
    params.update(box)
    params.update(overrides)
    scene = entry.build(entry.params(**params))
    name = params["material"]
    scene.materials[name] = load_material(name, **mat_overrides)
    return scene


# ---------------------------------------------------------------------------------------------- helpers

def _sync(device):
    wp.synchronize_device(device)


class _Timer:
    """Synchronised wall time per phase name, collected per step (``new_step``); medians over steps."""

    def __init__(self, device):
        self.device = device
        self.steps = []

    def new_step(self):
        self.steps.append({})

    def __call__(self, name, fn, *args, **kwargs):
        if not self.steps:
            self.new_step()
        _sync(self.device)
        t0 = time.perf_counter()
        out = fn(*args, **kwargs)
        _sync(self.device)
        cur = self.steps[-1]
        cur[name] = cur.get(name, 0.0) + time.perf_counter() - t0
        return out

    def median_ms(self) -> dict:
        """Median over steps of each phase's time in the step [ms] (robust to other load on the machine)."""
        names = dict.fromkeys(k for st in self.steps for k in st)
        return {k: 1e3 * float(np.median([st.get(k, 0.0) for st in self.steps])) for k in names}


def _nbytes(a) -> int:
    """Bytes of a Warp array (elements x element size; 0 for anything else)."""
    if not isinstance(a, wp.array):
        return 0
    return int(a.size) * int(wp.types.type_size_in_bytes(a.dtype))


def _mempool_bytes(device):
    try:
        if device.is_cuda and wp.is_mempool_enabled(device):
            return int(wp.get_mempool_used_mem_current(device))
    except Exception:  # noqa: BLE001 - a query that is unavailable just yields no number
        pass
    return None


def memory_breakdown(sim) -> dict:
    """Device bytes of the case: State arrays, solver scratch, neighbour-grid arrays (see module doc)."""
    st, s = sim.state, sim.solver
    state_b = sum(_nbytes(getattr(st, name, None)) for name in st.array_names())
    scratch = list(s.scratch_names()) + ["d_max", "dt_min", "nbr_count", "first_bad", "ctrl", "ctrlf", "dt", "r_max2"]
    scratch_b = sum(_nbytes(getattr(s, name, None)) for name in scratch)
    scratch_b += sum(_nbytes(a) for a in s.reorder_buffers.values())
    grid_b = s.grid.nbytes()
    return {"state": state_b, "scratch": scratch_b, "grid": grid_b, "total": state_b + scratch_b + grid_b}


def _finite(x) -> bool:
    return x is not None and isinstance(x, int | float) and math.isfinite(x)


# ---------------------------------------------------------------------------------------------- our step

PAIR_PASSES = ("gradient", "arrangement_k", "moments", "contact")
"""Passes (names in ``SolverCSPH.passes``) that loop over the neighbour pairs."""


def _rhs_passes(solver) -> list:
    """The solver's timed methods: ``eval_*`` (eos, neighbors, gradient, moments, contact, ...) and
    ``integrate_*`` (both timed as 'integrate')."""
    return [name for name in dir(type(solver)) if name.startswith(("eval_", "integrate_"))
            and callable(getattr(solver, name))]


def _phase_step(solver, state, timer):
    """One Heun step with every pass timed separately: the solver's step sequence (``_step_body``, what
    ``step_many`` launches or captures) runs with each of its ``eval_*`` / ``integrate_*`` methods wrapped
    in a synchronised timer, so whatever passes a step makes are timed under their own names. Reordering
    is timed on its own (``time_phases``). Returns dt."""
    names = _rhs_passes(solver)

    def wrap(name):
        fn = getattr(solver, name)
        label = "integrate" if name.startswith("integrate_") else name[len("eval_"):]
        return lambda *a, **kw: timer(label, fn, *a, **kw)

    solver._prepare(state)
    solver._write_ctrl(0.0, math.inf, math.inf, None, 0.0)
    for name in names:
        setattr(solver, name, wrap(name))
    try:
        solver._step_body(state)
    finally:
        for name in names:
            solver.__dict__.pop(name, None)
    c, f = solver._read_ctrl()
    return float(f[solver_ctrl.F_DT])


def time_phases(sim, steps: int, reorders: int = 3) -> dict:
    """Per-step ms of each pass: medians over ``steps`` phase-timed steps; 'reorder' is the median of
    ``reorders`` timed ``solver.reorder`` calls divided by ``reorder_every`` ('reorder_call' undivided)."""
    solver, state = sim.solver, sim.state
    timer = _Timer(sim.device)
    for _ in range(steps):
        timer.new_step()
        _phase_step(solver, state, timer)
    out = timer.median_ms()
    every = solver.config.reorder_every
    if every and reorders > 0:
        rt = _Timer(sim.device)
        for _ in range(reorders):
            rt.new_step()
            rt("reorder", solver.reorder, state)
        out["reorder_call"] = rt.median_ms()["reorder"]
        out["reorder"] = out["reorder_call"] / every
    else:
        out["reorder"] = 0.0
    return out


def aggregate_kernel_times(results, steps: int) -> dict:
    """{activity name: [GPU ms per step, launches per step]} from ``wp.timing_end``'s records of ``steps``
    steps, dearest first."""
    if steps < 1:
        raise ValueError(f"steps must be >= 1, got {steps!r}")
    acc = {}
    for r in results:
        ms, count = acc.get(r.name, (0.0, 0))
        acc[r.name] = (ms + r.elapsed, count + 1)
    return {name: [ms / steps, count / steps] for name, (ms, count) in sorted(acc.items(), key=lambda kv: -kv[1][0])}


def kernel_times(sim, steps: int) -> dict:
    """GPU time of every kernel, copy and fill ``steps`` eager steps launch (``step_many`` without a graph, one
    read-back at the end), from the CUDA events Warp records around each (``wp.timing_begin``), per step
    (``aggregate_kernel_times``). Their sum against the graph's step time is the time between kernels (launch
    gaps, each kernel's fill and drain). {} on the CPU, where Warp records no activity."""
    if not wp.get_device(sim.device).is_cuda:
        return {}
    solver, state = sim.solver, sim.state
    wp.timing_begin(cuda_filter=wp.TIMING_KERNEL | wp.TIMING_KERNEL_BUILTIN | wp.TIMING_MEMCPY | wp.TIMING_MEMSET)
    try:
        solver.step_many(state, steps, check_every=max(steps, 1), graph=False)
    finally:
        results = wp.timing_end()
    return aggregate_kernel_times(results, steps)


def _timed_loop(solver, state, device, steps, loop):
    """Seconds for ``steps`` steps launched as ``loop`` (``LOOPS``), bracketed by synchronisation; and the
    per-step times where the loop synchronises every step ('step'), else None."""
    per_step = []
    _sync(device)
    t0 = t_prev = time.perf_counter()
    if loop == "step":
        for _ in range(steps):
            solver.step(state)
            t_now = time.perf_counter()
            per_step.append(t_now - t_prev)
            t_prev = t_now
    else:
        solver.step_many(state, steps, check_every=max(steps, 1), graph=(loop == "graph"))
    _sync(device)
    return time.perf_counter() - t0, (per_step or None)


def copy_bandwidth(device, nbytes: int = 1 << 30, repeats: int = 5) -> float:
    """Device-to-device copy rate [bytes/s] of an ``nbytes`` array (read + write counted: 2 nbytes per
    copy), best of ``repeats``: the memory bandwidth a streaming pass can reach on this device."""
    dev = wp.get_device(device)
    n = nbytes // 4
    a = wp.zeros(n, dtype=wp.float32, device=dev)
    b = wp.empty(n, dtype=wp.float32, device=dev)
    wp.copy(b, a)
    best = math.inf
    for _ in range(repeats):
        _sync(dev)
        t0 = time.perf_counter()
        wp.copy(b, a)
        _sync(dev)
        best = min(best, time.perf_counter() - t0)
    del a, b
    return 2.0 * 4 * n / best


def bench_csph(scene, scheme, precision, device, steps, warmup, phase_steps, repeats=1, loops=None,
               integrator="heun", options=None, kernel_steps=0):
    """Time our solver on ``scene``; returns (record, sim, initial arrays in storage order). ``loops``: the
    ``LOOPS`` to time (default: 'graph' on CUDA, 'eager' on the CPU); the first one gives step_ms. ``options``:
    further ``SolverConfig`` fields (e.g. zeta, muscl_k: the correction's passes). ``kernel_steps`` > 0: also
    ``kernel_times`` over that many steps ('kernels_ms', 'kernels_sum_ms'; CUDA only)."""
    dev = wp.get_device(device)
    loops = tuple(loops or (("graph",) if dev.is_cuda else ("eager",)))
    for loop in loops:
        if loop not in LOOPS:
            raise ValueError(f"loop must be one of {LOOPS}, got {loop!r}")
    pool0 = _mempool_bytes(device)
    config = SolverConfig(scheme=scheme, precision=precision, integrator=integrator, **(options or {}))
    evals = EVALUATIONS[integrator]
    sim = Simulation(scene, config, device=device)
    solver, state = sim.solver, sim.state
    solver._ensure_scratch(state.n)
    solver._regrid(state)  # size the grid, then
    solver.reorder(state)  # start in cell order (the baselines get the same order)
    init = {name: getattr(state, name).numpy().copy() for name in ("x", "v", "m", "rho", "D")}
    reorder_every = config.reorder_every
    first_pairs = None
    if warmup > 0:
        solver.step(state)
        first_pairs = solver.last_pairs
        for loop in loops:  # compile, capture, settle every loop kind
            _timed_loop(solver, state, device, max(1, warmup - 1), loop)
    loop_ms, loop_modes, wall, per_step, syncs, captures = {}, {}, math.inf, None, None, None
    for loop in loops:
        best = math.inf
        for _ in range(max(1, repeats)):  # best of ``repeats`` loops of ``steps`` steps
            s0, c0 = solver.syncs, solver.captures
            t, ps = _timed_loop(solver, state, device, steps, loop)
            if t < best:
                best, best_ps, best_syncs, best_caps = t, ps, solver.syncs - s0, solver.captures - c0
        loop_ms[loop] = 1e3 * best / steps
        loop_modes[loop] = solver.graph_mode if loop != "step" else "step"
        if loop == loops[0]:
            wall, per_step, syncs, captures = best, best_ps, best_syncs, best_caps
    pairs = solver.last_pairs * steps  # counted once after the loops: the count is a device reduction
    reorders = (steps + (reorder_every - 1)) // reorder_every if reorder_every else 0
    if first_pairs is None:
        first_pairs = solver.last_pairs
    sim.solver.check_finite(state, step=warmup + steps, time=float("nan"))
    pool1 = _mempool_bytes(device)
    mem = memory_breakdown(sim)
    candidates = grid_candidates(solver.grid, scene.dim)
    phases, phases_error = {}, None
    if phase_steps > 0:
        try:  # the phase loop mirrors SolverCSPH.step; if the solver changed under it, keep the step numbers
            phases = time_phases(sim, phase_steps)
            sim.solver.check_finite(state, step=warmup + steps + phase_steps, time=float("nan"))
        except Exception as err:  # noqa: BLE001
            phases, phases_error = {}, f"{type(err).__name__}: {err}"
    kernels = kernel_times(sim, kernel_steps) if kernel_steps > 0 else {}
    if kernels:
        sim.solver.check_finite(state, step=warmup + steps + phase_steps + kernel_steps, time=float("nan"))
    passes = list(getattr(solver, "passes", []))
    pair_passes = sum(1 for p in passes if p in PAIR_PASSES) or 1
    n = state.n
    step_s = wall / steps
    mean_pairs = pairs / steps
    rec = {
        "scheme": scheme, "integrator": integrator, "evaluations_per_step": evals, "precision": precision, "particles": n, "config": config.to_dict(),
        "mean_neighbors": mean_pairs / n, "mean_neighbors_initial": first_pairs / n,
        "candidates_per_particle": candidates,
        "steps": steps, "warmup": warmup, "repeats": max(1, repeats), "reorders_timed": reorders,
        "reorder_every": reorder_every, "loop": loops[0], "loop_ms": loop_ms, "loop_modes": loop_modes,
        "graph_error": solver.graph_error, "syncs_per_step": syncs / steps if syncs is not None else None,
        "captures_timed": captures,
        "subdiv": solver.grid.subdiv,
        "step_ms": 1e3 * step_s, "step_ms_median": 1e3 * float(np.median(per_step)) if per_step else None,
        "particle_steps_per_s": n / step_s, "pairs_per_s": evals * mean_pairs / step_s,
        "mem_bytes_per_particle": mem["total"] / n,
        "mem_breakdown_bytes_per_particle": {k: v / n for k, v in mem.items()},
        "mempool_bytes_per_particle": (pool1 - pool0) / n if pool0 is not None and pool1 is not None else None,
        "passes": passes, "pair_passes_per_step": evals * pair_passes,
        "phases_ms": phases, "phase_steps": phase_steps, "phases_error": phases_error,
        "kernels_ms": kernels, "kernel_steps": kernel_steps if kernels else 0,
        "kernels_sum_ms": sum(ms for ms, _ in kernels.values()) if kernels else None,
    }
    if phases:
        per_step = sum(v for k, v in phases.items() if k != "reorder_call")
        rec["phases_ms"]["other"] = rec["step_ms"] - per_step
    return rec, sim, init


# ---------------------------------------------------------------------------------------------- WCSPH baseline

_WCSPH = {}


def _wcsph_kernels(dim: int, scalar, kernel: str = "cubic"):
    key = (dim, wp.types.type_repr(scalar), kernel)
    if key in _WCSPH:
        return _WCSPH[key]
    vec3 = wp.types.vector(3, scalar)
    spec = kernel_spec(kernel, dim)
    sigma, shape, dshape = spec.sigma, spec.shape, spec.dshape
    module = wp.get_module(f"warp_csph_bench_wcsph_d{dim}_{key[1]}_{kernel}")

    @wp.func
    def h_pow_d(h: scalar):
        if wp.static(dim == 1):
            return h
        if wp.static(dim == 2):
            return h * h
        return h * h * h

    @wp.kernel(module=module)
    def density(grid: CellGrid, xs: wp.array(dtype=vec3), x: wp.array(dtype=vec3), m: wp.array(dtype=scalar),
                D: wp.array(dtype=scalar), period: vec3, alpha: scalar, rho0: scalar, bulk: scalar, gamma: scalar,
                p0: scalar,
                # outputs
                rho: wp.array(dtype=scalar), p: wp.array(dtype=scalar)):
        """Summation density rho_i = sum_j m_j W(r_ij, h_ij) (self included), Tait pressure."""
        tid = wp.tid()
        i = grid.ids[tid]
        xi = x[i]
        di = D[i]
        two = scalar(2.0)
        hii = two * alpha * di
        s = m[i] * scalar(sigma) * shape(scalar(0.0)) / h_pow_d(hii)
        nb_lo, nb_hi = query_box(grid, xs[i])
        for nb_q in range(query_rows(nb_lo, nb_hi)):
            nb_a, nb_b = row_span(grid, nb_lo, nb_hi, nb_q)
            for nb_s in range(nb_a, nb_b):
                j = grid.ids[nb_s]
                if j == i:
                    continue
                r = wp.length(min_image(x[j] - xi, period))
                h = alpha * (di + D[j])
                if r < two * h:
                    s += m[j] * scalar(sigma) * shape(r / h) / h_pow_d(h)
        rho[i] = s
        p[i] = bulk * (wp.pow(s / rho0, gamma) - scalar(1.0)) + p0

    @wp.kernel(module=module)
    def force(grid: CellGrid, xs: wp.array(dtype=vec3), x: wp.array(dtype=vec3), m: wp.array(dtype=scalar),
              rho: wp.array(dtype=scalar), p: wp.array(dtype=scalar), D: wp.array(dtype=scalar), period: vec3,
              alpha: scalar,
              # outputs
              acc: wp.array(dtype=vec3)):
        """a_i = -sum_j m_j (p_i/rho_i^2 + p_j/rho_j^2) grad_i W_ij (antisymmetric pair terms)."""
        tid = wp.tid()
        i = grid.ids[tid]
        xi = x[i]
        di = D[i]
        ri = rho[i]
        pi = p[i] / (ri * ri)
        zero = scalar(0.0)
        two = scalar(2.0)
        a = vec3(zero, zero, zero)
        nb_lo, nb_hi = query_box(grid, xs[i])
        for nb_q in range(query_rows(nb_lo, nb_hi)):
            nb_a, nb_b = row_span(grid, nb_lo, nb_hi, nb_q)
            for nb_s in range(nb_a, nb_b):
                j = grid.ids[nb_s]
                if j == i:
                    continue
                dx = min_image(x[j] - xi, period)
                r = wp.length(dx)
                h = alpha * (di + D[j])
                if r >= two * h or r <= zero:
                    continue
                dwdr = scalar(sigma) * dshape(r / h) / (h_pow_d(h) * h)
                rj = rho[j]
                a += (m[j] * (pi + p[j] / (rj * rj)) * dwdr / r) * dx
        acc[i] = a

    @wp.kernel(module=module)
    def integrate(dt: scalar, period: vec3, acc: wp.array(dtype=vec3), x: wp.array(dtype=vec3),
                  v: wp.array(dtype=vec3)):
        """Symplectic Euler: v += dt a; x += dt v (wrapped into the periodic box)."""
        i = wp.tid()
        vi = v[i] + dt * acc[i]
        v[i] = vi
        x[i] = wrap_position(x[i] + dt * vi, period)

    @wp.kernel(module=module)
    def pair_count(grid: CellGrid, xs: wp.array(dtype=vec3), x: wp.array(dtype=vec3), D: wp.array(dtype=scalar),
                   period: vec3, alpha: scalar, counts: wp.array(dtype=int)):
        """Neighbours j != i with r_ij < 2 alpha (D_i + D_j), per particle."""
        i = wp.tid()
        c = int(0)
        nb_lo, nb_hi = query_box(grid, xs[i])
        for nb_q in range(query_rows(nb_lo, nb_hi)):
            nb_a, nb_b = row_span(grid, nb_lo, nb_hi, nb_q)
            for nb_s in range(nb_a, nb_b):
                j = grid.ids[nb_s]
                if j != i:
                    if wp.length(min_image(x[j] - x[i], period)) < scalar(2.0) * alpha * (D[i] + D[j]):
                        c += 1
        counts[i] = c

    @wp.kernel(module=module)
    def permute(order: wp.array(dtype=int), x: wp.array(dtype=vec3), v: wp.array(dtype=vec3),
                m: wp.array(dtype=scalar), D: wp.array(dtype=scalar),
                x_o: wp.array(dtype=vec3), v_o: wp.array(dtype=vec3), m_o: wp.array(dtype=scalar),
                D_o: wp.array(dtype=scalar)):
        i = wp.tid()
        k = order[i]
        x_o[i] = x[k]
        v_o[i] = v[k]
        m_o[i] = m[k]
        D_o[i] = D[k]

    @wp.kernel(module=module)
    def candidates(grid: CellGrid, xs: wp.array(dtype=vec3), counts: wp.array(dtype=int)):
        """Candidates the cell-list query returns per particle (whole cells, before the distance test)."""
        i = wp.tid()
        c = int(0)
        nb_lo, nb_hi = query_box(grid, xs[i])
        for nb_q in range(query_rows(nb_lo, nb_hi)):
            nb_a, nb_b = row_span(grid, nb_lo, nb_hi, nb_q)
            c += nb_b - nb_a
        counts[i] = c - 1

    from types import SimpleNamespace

    ns = SimpleNamespace(density=density, force=force, integrate=integrate, pair_count=pair_count, permute=permute,
                         candidates=candidates)
    _WCSPH[key] = ns
    return ns


class PlainWCSPH:
    """Plain WCSPH on ``NeighborGrid``: one density pass and one force pass per step (see module doc).

    x, v [m, m/s] (n, 3) relative to the box origin; m [kg]; D [m] particle sizes (fixed: the pair
    support is 2 alpha (D_i + D_j) as in our solver). Tait constants from ``material``.
    """

    def __init__(self, x, v, m, D, lengths, dim, material, alpha=0.6, kernel="cubic", precision="f32",
                 cfl=0.3, reorder_every=20, device=None):
        self.device = wp.get_device(device)
        self.scalar = PRECISIONS[precision]
        self.vec3 = wp.types.vector(3, self.scalar)
        self.k = _wcsph_kernels(dim, self.scalar, kernel)
        dev = self.device
        self.x = wp.array(np.asarray(x), dtype=self.vec3, device=dev)
        self.v = wp.array(np.asarray(v), dtype=self.vec3, device=dev)
        self.m = wp.array(np.asarray(m), dtype=self.scalar, device=dev)
        self.D = wp.array(np.asarray(D), dtype=self.scalar, device=dev)
        n = self.n = self.x.shape[0]
        self.rho = wp.zeros(n, dtype=self.scalar, device=dev)
        self.p = wp.zeros(n, dtype=self.scalar, device=dev)
        self.acc = wp.zeros(n, dtype=self.vec3, device=dev)
        self.alpha = alpha
        self.rho0, self.gamma, self.p0 = material.rho0, material.gamma, material.p0
        self.bulk = material.rho0 * material.c0 ** 2 / material.gamma
        self.dt = cfl * float(np.min(D)) / material.c0
        self.reorder_every = reorder_every
        self.steps_since_reorder = 0
        self._block = PAIR_BLOCK_CUDA if dev.is_cuda else 256  # the block size of our pair passes
        self.grid = NeighborGrid(lengths, (True,) * dim + (False,) * (3 - dim), dim, scalar=self.scalar, device=dev)
        self.grid.set_width(SUPPORT * alpha * 2.0 * float(np.max(D)), n)

    def _build(self):
        self.grid.build(self.x)

    def density(self):
        s = self.scalar
        wp.launch(self.k.density, self.n, [self.grid.cells, self.grid.xs, self.x, self.m, self.D, self.grid.period,
                                            s(self.alpha), s(self.rho0), s(self.bulk), s(self.gamma), s(self.p0),
                                            self.rho, self.p], device=self.device, block_dim=self._block)

    def force(self):
        wp.launch(self.k.force, self.n, [self.grid.cells, self.grid.xs, self.x, self.m, self.rho, self.p, self.D,
                                          self.grid.period, self.scalar(self.alpha), self.acc], device=self.device,
                  block_dim=self._block)

    def integrate(self):
        wp.launch(self.k.integrate, self.n, [self.scalar(self.dt), self.grid.period, self.acc, self.x, self.v],
                  device=self.device)

    def reorder(self):
        order = self.grid.cell_order(self.x)
        new = [wp.empty_like(a) for a in (self.x, self.v, self.m, self.D)]
        wp.launch(self.k.permute, self.n, [order, self.x, self.v, self.m, self.D, *new], device=self.device)
        self.x, self.v, self.m, self.D = new

    def step(self):
        if self.reorder_every and self.steps_since_reorder >= self.reorder_every:
            self.reorder()
            self.steps_since_reorder = 0
        self._build()
        self.density()
        self.force()
        self.integrate()
        self.steps_since_reorder += 1

    def pair_count(self) -> int:
        """Pairs (i, j), i != j, within the support at the current positions."""
        self._build()
        counts = wp.empty(self.n, dtype=int, device=self.device)
        wp.launch(self.k.pair_count, self.n, [self.grid.cells, self.grid.xs, self.x, self.D, self.grid.period,
                                               self.scalar(self.alpha), counts], device=self.device)
        return int(counts.numpy().astype(np.int64).sum())

    def momentum(self) -> np.ndarray:
        """Total momentum [kg m/s] as a float64 host sum."""
        return (self.m.numpy().astype(np.float64)[:, None] * self.v.numpy().astype(np.float64)).sum(axis=0)

    def finite(self) -> bool:
        return bool(np.isfinite(self.x.numpy()).all() and np.isfinite(self.v.numpy()).all())


def grid_candidates(grid: NeighborGrid, dim: int) -> float:
    """Mean number of candidates j != i a query on ``grid`` (as last built) returns per particle."""
    k = _wcsph_kernels(dim, grid.scalar)
    n = grid.xs.shape[0]
    counts = wp.empty(n, dtype=int, device=grid.device)
    wp.launch(k.candidates, n, [grid.cells, grid.xs, counts], device=grid.device)
    return float(counts.numpy().astype(np.int64).sum()) / n


def time_loop(step, device, steps, warmup, repeats=1):
    """Seconds per call of ``step`` after ``warmup`` calls, synchronised; best of ``repeats`` loops."""
    for _ in range(warmup):
        step()
    best = math.inf
    for _ in range(max(1, repeats)):
        _sync(device)
        t0 = time.perf_counter()
        for _ in range(steps):
            step()
        _sync(device)
        best = min(best, (time.perf_counter() - t0) / steps)
    return best


def bench_wcsph(init, scene, precision, device, steps, warmup, alpha, kernel, reorder_every, repeats=1):
    mat = load_material(BOX["material"])
    b = PlainWCSPH(init["x"], init["v"], init["m"], init["D"], scene.domain.lengths, scene.dim, mat, alpha=alpha,
                   kernel=kernel, precision=precision, reorder_every=reorder_every, device=device)
    pairs = b.pair_count()
    step_s = time_loop(b.step, device, steps, warmup, repeats)
    timer = _Timer(device)
    for _ in range(min(steps, 5)):
        timer.new_step()
        for name in ("build", "density", "force", "integrate"):
            timer(name, getattr(b, "_build" if name == "build" else name))
    phases = timer.median_ms()
    rt = _Timer(device)
    for _ in range(3):
        rt.new_step()
        rt("reorder", b.reorder)
    phases["reorder"] = rt.median_ms()["reorder"] / max(reorder_every, 1) if reorder_every else 0.0
    return {"step_ms": 1e3 * step_s, "particle_steps_per_s": b.n / step_s, "mean_neighbors": pairs / b.n,
            "mean_neighbors_end": b.pair_count() / b.n, "pairs_per_s": 2 * pairs / step_s,
            "candidates_per_particle": grid_candidates(b.grid, scene.dim), "phases_ms": phases,
            "precision": precision, "finite": b.finite()}


# ---------------------------------------------------------------------------------------------- Warp's example

_EX = {}


def _example_helpers():
    """Kernels to size the Warp example's smoothing length (non-periodic distances, as it computes them)."""
    if _EX:
        return _EX
    module = wp.get_module("warp_csph_bench_example_helpers")

    @wp.kernel(module=module)
    def radius_hist(grid: wp.uint64, x: wp.array(dtype=wp.vec3), sample: wp.array(dtype=int), r_max: float,
                    nbins: int, hist: wp.array(dtype=int)):
        t = wp.tid()
        i = sample[t]
        xi = x[i]
        for j in wp.hash_grid_query(grid, xi, r_max):
            if j != i:
                r = wp.length(x[j] - xi)
                if r < r_max:
                    b = wp.min(int(r / r_max * float(nbins)), nbins - 1)
                    wp.atomic_add(hist, b, 1)

    @wp.kernel(module=module)
    def count_within(grid: wp.uint64, x: wp.array(dtype=wp.vec3), radius: float, counts: wp.array(dtype=int)):
        i = wp.tid()
        xi = x[i]
        c = int(0)
        for j in wp.hash_grid_query(grid, xi, radius):
            if j != i:
                if wp.length(x[j] - xi) < radius:
                    c += 1
        counts[i] = c

    _EX.update(radius_hist=radius_hist, count_within=count_within)
    return _EX


def _grid_dims(lengths, dim, width):
    return tuple(max(1, int(math.floor(lengths[k] / width)) + 1) if k < dim else 1 for k in range(3))


def example_neighbors(x: wp.array, lengths, dim, radius, device) -> float:
    """Mean count of j != i with |x_j - x_i| < radius (no periodic image), over all particles."""
    h = _example_helpers()
    grid = wp.HashGrid(*_grid_dims(lengths, dim, radius), device=device)
    grid.build(x, radius)
    counts = wp.empty(x.shape[0], dtype=int, device=device)
    wp.launch(h["count_within"], x.shape[0], [grid.id, x, float(radius), counts], device=device)
    return float(counts.numpy().astype(np.int64).sum()) / x.shape[0]


def match_example_radius(x: wp.array, lengths, dim, dx, target, device, sample=65536, nbins=4096, seed=0) -> float:
    """Smallest radius R [m] whose mean non-periodic neighbour count reaches ``target`` (histogram of the
    distances from a random sample of particles, resolution R_max / nbins)."""
    h = _example_helpers()
    n = x.shape[0]
    vd = {1: 2.0, 2: math.pi, 3: 4.0 * math.pi / 3.0}[dim]
    r_max = 2.0 * ((target + 1.0) * dx ** dim / vd) ** (1.0 / dim)
    rng = np.random.default_rng(seed)
    ids = np.arange(n) if n <= sample else np.sort(rng.choice(n, sample, replace=False))
    sample_ids = wp.array(ids.astype(np.int32), dtype=int, device=device)
    for _ in range(12):
        grid = wp.HashGrid(*_grid_dims(lengths, dim, r_max), device=device)
        grid.build(x, r_max)
        hist = wp.zeros(nbins, dtype=int, device=device)
        wp.launch(h["radius_hist"], len(ids), [grid.id, x, sample_ids, float(r_max), nbins, hist], device=device)
        mean = np.cumsum(hist.numpy().astype(np.int64)) / len(ids)  # mean count with r < (b + 1) r_max / nbins
        if mean[-1] >= target:
            b = int(np.searchsorted(mean, target))
            lo = mean[b - 1] if b > 0 else 0.0
            frac = (target - lo) / max(mean[b] - lo, 1e-12)
            return (b + min(max(frac, 0.0), 1.0)) * r_max / nbins
        r_max *= 1.5
    raise RuntimeError(f"no radius up to {r_max!r} m gives {target!r} neighbours")


class WarpExampleSPH:
    """Warp's ``example_sph`` step on our particles with smoothing length ``radius`` [m] (see module doc).

    Constants follow ``Example.__init__`` with SI stand-ins: particle mass m, isotropic_exp = c0^2,
    base_density = the median of the first density pass (so the box starts near rest), dynamic
    viscosity 1e-3 Pa s, no gravity, dt = 0.05 dx / c0, bounds at the box faces.
    """

    def __init__(self, x, v, mass, lengths, dim, radius, c0, dx, device=None):
        from warp.examples.core import example_sph as ex

        self.ex = ex
        self.device = wp.get_device(device)
        dev = self.device
        self.n = len(x)
        self.smoothing_length = float(radius)
        self.width, self.height, self.length = (float(lengths[k]) if k < dim else 0.0 for k in range(3))
        self.isotropic_exp = float(c0) ** 2
        self.particle_mass = float(mass)
        self.dt = 0.05 * dx / float(c0)
        self.dynamic_visc = 1.0e-3
        self.damping_coef = -0.95
        self.gravity = 0.0
        h = self.smoothing_length
        self.density_normalization = (315.0 * self.particle_mass) / (64.0 * np.pi * h ** 9)
        self.pressure_normalization = -(45.0 * self.particle_mass) / (np.pi * h ** 6)
        self.viscous_normalization = (45.0 * self.dynamic_visc * self.particle_mass) / (np.pi * h ** 6)
        self.x = wp.array(np.asarray(x, dtype=np.float32), dtype=wp.vec3, device=dev)
        self.v = wp.array(np.asarray(v, dtype=np.float32), dtype=wp.vec3, device=dev)
        self.rho = wp.zeros(self.n, dtype=float, device=dev)
        self.a = wp.zeros(self.n, dtype=wp.vec3, device=dev)
        self.grid = wp.HashGrid(*_grid_dims(lengths, dim, h), device=dev)
        self.grid.build(self.x, h)
        self._density()
        self.base_density = float(np.median(self.rho.numpy()))

    def _density(self):
        wp.launch(self.ex.compute_density, self.n,
                  [self.grid.id, self.x, self.rho, self.density_normalization, self.smoothing_length],
                  device=self.device)

    def step(self):
        """One substep of ``Example.step``: grid build, density, acceleration, bounds, kick, drift."""
        ex, dev, n = self.ex, self.device, self.n
        self.grid.build(self.x, self.smoothing_length)
        self._density()
        wp.launch(ex.get_acceleration, n,
                  [self.grid.id, self.x, self.v, self.rho, self.a, self.isotropic_exp, self.base_density,
                   self.gravity, self.pressure_normalization, self.viscous_normalization, self.smoothing_length],
                  device=dev)
        wp.launch(ex.apply_bounds, n, [self.x, self.v, self.damping_coef, self.width, self.height, self.length],
                  device=dev)
        wp.launch(ex.kick, n, [self.v, self.a, self.dt], device=dev)
        wp.launch(ex.drift, n, [self.x, self.v, self.dt], device=dev)

    def finite(self) -> bool:
        return bool(np.isfinite(self.x.numpy()).all() and np.isfinite(self.v.numpy()).all())


def bench_warp_example(init, scene, target, device, steps, warmup, repeats=1):
    dim, lengths, dx = scene.dim, scene.domain.lengths, BOX["dx"]
    x = wp.array(init["x"].astype(np.float32), dtype=wp.vec3, device=device)
    radius = match_example_radius(x, lengths, dim, dx, target, device)
    nbrs = example_neighbors(x, lengths, dim, radius, device)
    mass = float(np.mean(init["m"]))
    b = WarpExampleSPH(init["x"], init["v"], mass, lengths, dim, radius, load_material(BOX["material"]).c0, dx,
                       device=device)
    step_s = time_loop(b.step, device, steps, warmup, repeats)
    return {"step_ms": 1e3 * step_s, "particle_steps_per_s": b.n / step_s, "mean_neighbors": nbrs,
            "mean_neighbors_end": example_neighbors(b.x, lengths, dim, radius, device),
            "pairs_per_s": 2 * nbrs * b.n / step_s, "smoothing_length_over_dx": radius / dx,
            "precision": "f32", "finite": b.finite()}


# ---------------------------------------------------------------------------------------------- driver

def default_steps(device) -> tuple:
    """(steps, warmup) by device kind."""
    return (20, 3) if wp.get_device(device).is_cuda else (10, 2)


def run_bench(device, dims, sizes, schemes=("csph",), precision="f32", steps=None, warmup=None, baselines=True,
              phase_steps=None, repeats=1, callback=None, materials=("water",), loops=None,
              bandwidth=None, integrators=("heun",), options=None, kernel_steps=0) -> list:
    """Benchmark every (dim, size, scheme) case on ``device``; returns one dict per case (module doc).

    sizes: particle counts (n per axis is the dim-th root, rounded); a dict {dim: sizes} gives sizes per dim.
    schemes, integrators: names SolverConfig accepts (every pair is a case). steps/warmup: timed and untimed steps (default by device).
    phase_steps: phase-timed steps (default min(steps, 5)). repeats: timed loops per measurement, the
    fastest kept (for machines shared with other work). callback(record) runs after each case.
    materials: ``MATERIALS`` names (one case each). loops: ``LOOPS`` to time (``bench_csph``). bandwidth:
    measure the device's copy bandwidth once (default: on CUDA) into every record ('copy_GBps'). options: further
    ``SolverConfig`` fields for every case (the record's 'config' shows them). kernel_steps: eager steps
    timed kernel by kernel (``kernel_times``; CUDA only, 0 = none).
    """
    wp.init()
    dev = wp.get_device(device)
    d_steps, d_warm = default_steps(dev)
    steps = d_steps if steps is None else int(steps)
    warmup = d_warm if warmup is None else int(warmup)
    if steps < 1 or warmup < 0:
        raise ValueError(f"steps must be >= 1 and warmup >= 0, got steps={steps!r}, warmup={warmup!r}")
    if kernel_steps < 0:
        raise ValueError(f"kernel_steps must be >= 0, got {kernel_steps!r}")
    phase_steps = min(steps, 5) if phase_steps is None else int(phase_steps)
    for scheme in schemes:
        for integrator in integrators:
            SolverConfig(scheme=scheme, precision=precision, integrator=integrator,
                         **(options or {}))  # refuse bad names and values before any work
    for material in materials:
        if material not in MATERIALS:
            raise ValueError(f"material must be one of {tuple(MATERIALS)}, got {material!r}")
    copy_gbps = None
    if bandwidth if bandwidth is not None else dev.is_cuda:
        copy_gbps = copy_bandwidth(dev) / 1e9
    out = []
    sha = _git_sha()
    for dim in dims:
        if dim not in (1, 2, 3):
            raise ValueError(f"dims must be 1, 2 or 3, got {dim!r}")
        dim_sizes = sizes[dim] if isinstance(sizes, dict) else sizes
        for size, material in ((sz, mt) for sz in dim_sizes for mt in materials):
            n_axis = n_per_axis(parse_size(size), dim)
            scene = case_scene(dim, n_axis, material)
            base = None  # the baselines depend on the case only: measured once, shared by every scheme
            for scheme, integrator in ((sc, it) for sc in schemes for it in integrators):
                rec = {"device": str(dev), "device_name": dev.name, "date": _now(), "warp": wp.__version__,
                       "warp_csph": __version__, "git": sha, "dim": dim, "n_axis": n_axis,
                       "requested": parse_size(size), "material": material, "copy_GBps": copy_gbps}
                ours, sim, init = bench_csph(scene, scheme, precision, dev, steps, warmup, phase_steps, repeats,
                                             loops, integrator, options, kernel_steps)
                rec.update(ours)
                cfg = sim.solver.config
                alpha, kernel, reorder_every = cfg.alpha, cfg.kernel, cfg.reorder_every
                del sim
                gc.collect()
                if baselines and base is None:
                    target = rec["mean_neighbors_initial"]
                    base = {"wcsph": bench_wcsph(init, scene, precision, dev, steps, warmup, alpha, kernel,
                                                 reorder_every, repeats)}
                    gc.collect()
                    try:
                        base["warp_example"] = bench_warp_example(init, scene, target, dev, steps, warmup, repeats)
                    except ImportError as err:  # the example ships with warp-lang; report if it is missing
                        base["warp_example"] = {"error": f"{type(err).__name__}: {err}"}
                    gc.collect()
                rec["baselines"] = dict(base or {})
                for name, b in rec["baselines"].items():
                    if _finite(b.get("step_ms")):
                        rec[f"ratio_{name}"] = rec["step_ms"] / b["step_ms"]
                out.append(rec)
                if callback is not None:
                    callback(rec)
    return out


def _git_sha(path: str | None = None):
    """Short commit of the checkout that holds ``path`` (default: this file), with '-dirty' when the package
    folder differs from that commit (a patched tree), None when the file is not tracked there (a copy inside
    another checkout) or outside any git checkout: a benchmark record names the code it measured."""
    import os
    import subprocess

    path = os.path.abspath(path or __file__)
    where = os.path.dirname(path)

    def git(*args):
        return subprocess.run(["git", *args], capture_output=True, text=True, timeout=5, cwd=where)

    try:
        if git("ls-files", "--error-unmatch", path).returncode != 0:
            return None
        sha = git("rev-parse", "--short", "HEAD").stdout.strip() or None
        if sha and git("diff", "--quiet", "HEAD", "--", where).returncode != 0:
            sha += "-dirty"
        return sha
    except (OSError, subprocess.SubprocessError):
        return None


def _now() -> str:
    return datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")


# ---------------------------------------------------------------------------------------------- output

PHASE_ORDER = ("neighbors", "reorder", "gradient", "arrangement_k", "moments", "contact", "eos", "integrate", "other")


def _g(x, fmt=".3g"):
    return "–" if not _finite(x) else format(x, fmt)


def table(records) -> str:
    """Markdown table of ``run_bench`` records."""
    head = ("| dim | material | scheme | integrator | prec | N | nbrs | step ms | particle-steps/s | pairs/s | B/particle | "
            "phase ms: nbr / reorder / grad / arrangement k / moments / contact / eos / integ / other | "
            "WCSPH ms (nbrs) | ours/WCSPH | "
            "Warp example ms (nbrs, R/dx) | ours/example |")
    lines = [head, "|" + "---|" * (head.count("|") - 1)]
    for r in records:
        ph = r.get("phases_ms") or {}
        phases = " / ".join(_g(ph.get(k), ".3g") if k in ph else "–" for k in PHASE_ORDER)
        b = r.get("baselines", {})
        w, e = b.get("wcsph", {}), b.get("warp_example", {})
        wcol = f"{_g(w.get('step_ms'))} ({_g(w.get('mean_neighbors'), '.1f')})" if w else "–"
        if e and "error" not in e:
            ecol = (f"{_g(e.get('step_ms'))} ({_g(e.get('mean_neighbors'), '.1f')}, "
                    f"{_g(e.get('smoothing_length_over_dx'), '.2f')})")
        else:
            ecol = "–"
        lines.append(
            f"| {r['dim']} | {r.get('material', 'water')} | {r['scheme']} | {r.get('integrator', 'heun')} | {r['precision']} | {r['particles']} | "
            f"{r['mean_neighbors']:.1f} | "
            f"{_g(r['step_ms'])} | {_g(r['particle_steps_per_s'])} | {_g(r['pairs_per_s'])} | "
            f"{r['mem_bytes_per_particle']:.0f} | {phases} | {wcol} | {_g(r.get('ratio_wcsph'), '.2f')} | {ecol} | "
            f"{_g(r.get('ratio_warp_example'), '.2f')} |")
    return "\n".join(lines)


def kernel_table(records, top: int = 8) -> str:
    """The ``top`` dearest kernels of each record with a kernel split ('kernels_ms', CUDA), as markdown: ms and
    launches per step, share of the graph step, and the step's time between kernels; '' when none has one."""
    lines = []
    for r in records:
        k = r.get("kernels_ms") or {}
        if not k:
            continue
        step, total = r["step_ms"], r["kernels_sum_ms"]
        lines += ["", f"{r['dim']}D {r['scheme']} {r.get('integrator', 'heun')}, N = {r['particles']}: "
                      f"step {_g(step)} ms, kernels {_g(total)} ms, between kernels {_g(step - total)} ms",
                  "| kernel | ms / step | launches / step | share of the step |", "|---|---|---|---|"]
        for name, (ms, count) in list(k.items())[:top]:
            lines.append(f"| {name} | {_g(ms)} | {count:.2f} | {100 * ms / step:.1f} % |")
    return "\n".join(lines)


def _json_default(o):
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    return str(o)


def _clean(o):
    if isinstance(o, float) and not math.isfinite(o):
        return None
    if isinstance(o, dict):
        return {k: _clean(v) for k, v in o.items()}
    if isinstance(o, list | tuple):
        return [_clean(v) for v in o]
    return o


def to_json(rec) -> str:
    return json.dumps(_clean(rec), default=_json_default)


# ---------------------------------------------------------------------------------------------- CLI

def add_arguments(ap: argparse.ArgumentParser) -> argparse.ArgumentParser:
    ap.add_argument("--device", default=None, help="cpu, cuda or cuda:N (default: cuda if present, else cpu)")
    ap.add_argument("--dims", type=int, nargs="+", choices=(1, 2, 3), default=[2, 3])
    ap.add_argument("--sizes", type=parse_size, nargs="+", default=None,
                    help="particle counts, k/M suffixes allowed (default: CPU 4k 16k in 1D/2D, 8k 32k in 3D; "
                         "CUDA 1M 4M 16M)")
    ap.add_argument("--scheme", nargs="+", default=["csph"], choices=SCHEMES, dest="schemes")
    ap.add_argument("--integrator", nargs="+", default=["heun"], choices=("heun", "leapfrog"), dest="integrators",
                    help="time integrators to time (each a case; the leapfrog makes one evaluation per step)")
    ap.add_argument("--precision", choices=tuple(PRECISIONS), default="f32")
    ap.add_argument("--steps", type=int, default=None, help="timed steps per case (default: 20 on CUDA, 10 on CPU)")
    ap.add_argument("--warmup", type=int, default=None, help="untimed steps first (default: 3 on CUDA, 2 on CPU)")
    ap.add_argument("--phase-steps", type=int, default=None, help="phase-timed steps (default: min(steps, 5))")
    ap.add_argument("--kernel-steps", type=int, default=0,
                    help="eager steps timed kernel by kernel from CUDA events (CUDA only; default 0: none)")
    ap.add_argument("--repeats", type=int, default=1, help="timed loops per measurement, fastest kept (default 1)")
    ap.add_argument("--no-baselines", dest="baselines", action="store_false", help="skip both baselines")
    ap.add_argument("--material", nargs="+", default=["water"], choices=tuple(MATERIALS), dest="materials",
                    help="box materials: water (inviscid Tait, default), water_viscous (eta = 1e-3 Pa s), "
                         "aluminium (elastic solid)")
    ap.add_argument("--loop", nargs="+", default=None, choices=LOOPS, dest="loops",
                    help="how timed steps are launched; the first gives step_ms (default: graph on CUDA, eager on CPU)")
    ap.add_argument("--config", nargs="+", default=[], metavar="KEY=VALUE", dest="options",
                    help="further solver options for every case (SolverConfig fields), e.g. zeta=1 muscl_k=arrangement "
                         "with --material water_viscous: the correction's passes")
    ap.add_argument("--json", action="store_true", help="one JSON object per case per line instead of the table")
    return ap


def cmd_bench(args) -> int:
    from .logging_setup import quiet_warp
    from .scenes import parse_overrides

    quiet_warp()
    wp.init()
    device = args.device or ("cuda" if wp.is_cuda_available() else "cpu")
    dev = wp.get_device(device)
    sizes = args.sizes if args.sizes else (dict(CPU_SIZES) if dev.is_cpu else CUDA_SIZES)

    def emit(rec):
        if args.json:
            print(to_json(rec), flush=True)

    recs = run_bench(device, args.dims, sizes, schemes=tuple(args.schemes), precision=args.precision,
                     steps=args.steps, warmup=args.warmup, baselines=args.baselines, phase_steps=args.phase_steps,
                     repeats=args.repeats, materials=tuple(args.materials), loops=args.loops,
                     callback=emit, integrators=tuple(args.integrators), kernel_steps=args.kernel_steps,
                     options=parse_overrides(SolverConfig, args.options, what="the solver"))
    if not args.json:
        print(table(recs))
        split = kernel_table(recs)
        if split:
            print(split)
        print(f"\ndevice {dev} ({dev.name}), warp {wp.__version__}, {_now()}")
    return 0


def add_cli(subparsers):
    """Add the ``bench`` sub-command to an argparse ``subparsers`` object; returns its parser."""
    p = subparsers.add_parser("bench", help="benchmark the step against plain WCSPH and Warp's SPH example",
                              description=__doc__.split("\n\n")[0])
    add_arguments(p)
    p.set_defaults(func=cmd_bench)
    return p


def main(argv=None) -> int:
    ap = add_arguments(argparse.ArgumentParser(prog="python -m warp_csph.bench", description=__doc__,
                                               formatter_class=argparse.RawDescriptionHelpFormatter))
    args = ap.parse_args(argv)
    try:
        return cmd_bench(args)
    except ValueError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
