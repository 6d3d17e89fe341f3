"""MPI domain decomposition (mpi4py): slabs, halo (ghost) exchange, migration and global reductions.

Under ``mpirun -n R`` (R > 1, mpi4py importable) ``maybe_distribute(sim)`` turns a built ``Simulation`` into a
``SimulationMPI``; with one rank, or without mpi4py, nothing changes. Physics kernels know nothing of MPI:
every rank runs the ordinary ``SolverCSPH`` passes (passes.py) on a local ``State`` that holds its *owned*
particles followed by *ghost* copies of other ranks' particles, and this module moves particles between
ranks on the host (numpy + mpi4py; a GPU rank stages through host memory).

Decomposition. Slabs along the longest axis of the box (within ``dim``), cut at quantiles of the particle
coordinate (balanced by particle count; recut every ``rebalance_every`` steps, the particles then migrate).
Each rank owns the particles whose coordinate lies in its slab [c_r, c_r+1) and runs on ``cuda:<local rank>``
if CUDA is present, else on the CPU.

Halo. Ghosts are every other rank's particles within W of the slab, where W = layers r0 + skin:
r0 = 4 alpha D_max is the largest pair support (M1: r < 2 h_ij, h_ij = alpha (D_i + D_j)), the global D_max
at the start of the step; skin = r0 / 2 covers the motion during the step. Ghosts carry x, v, rho, E, m,
mat, pid (and S, and the lagged kernel moment ell); p, c, D follow from them by the EOS pass, so they equal
the owner's. The ghost set is chosen at the start of each step and kept for both Heun stages; before
stage 2 the owners send the ghosts' predicted values (same particles, same slots). A periodic slab axis
stays periodic in every rank's local model: ghosts are selected by their periodic image nearest the slab
(``halo_select`` returns the shift +-L of that image) and stored at their wrapped position, so the local
minimum image pairs them exactly as one rank does (supports are below L/3, so a pair is within reach in one
image only).

MUSCL (M15–M16). The contact pass of an owned particle i reads the gradients of its neighbours j, and a
ghost j's gradient (M15) is complete only if all of j's neighbours are local. So MUSCL uses a double-width
halo (layers = 2): every ghost within one support of the slab (the ghosts owned particles see) has its whole
neighbourhood on the rank, its gradient is computed there exactly as its owner computes it, and no second
exchange between the gradient and the contact pass is needed (one message round per stage instead of two,
for twice the ghosts). CSPH needs one layer; its lagged kernel moment ell (passes.contact) is sent with the
ghosts, as the owner computed it.

Global reductions. dt: the CFL step (passes.contact's rule, restated in ``_owned_cfl_kernel`` for owned
particles only, since a ghost at the halo's outer edge has a one-sided neighbourhood and a wrong
acceleration limit) is min-reduced over ranks before the predictor. Conservation totals are local float64
sums over owned particles, sum-reduced (so they differ from one rank's by summation order only).
Output and checkpoints gather the owned particles to rank 0 in original particle order (``pid``): one
VTKHDF file, written by rank 0 (no parallel HDF5), and a checkpoint that any R (one rank included) reads.

The leapfrog (``SolverConfig(integrator='leapfrog')``). Its kept derivatives f0 and the ones before them f_-1
(``SolverCSPH.kept_names``) travel with their particles like ell: through migration, and to the ghosts, so a
ghost's predicted state (passes.leapfrog_open) is its owner's to the bit and the step's one evaluation needs no
exchange; the halo covers the drift x0 + dt (v0 + dt/2 f0) of the step (dt is known when it opens). The
derivatives that open a run are evaluated on owned + ghosts and the ghosts then take their owners' (a ghost at
the halo's outer edge has a one-sided sum). The next step's dt is the owned particles' CFL step at the step's
evaluation, min-reduced (what the contact pass keeps on the device on one rank).

Not supported under MPI (refused): scenes with rigid bodies or walls (their host-side body update sums over
all body particles), and MUSCL's reconstruction-following correction k (``muscl_k='reconstruction'``: its
per-pair eta_num sets the viscous step limit, which ``owned_cfl`` does not restate). The state is rebuilt on
the host every step, so a GPU run pays host copies; there is no reordering into cell order (only round-off
changes).
"""

import logging
import math
import os
import time as _time

import numpy as np
import warp as wp

from .eos import ETA
from .model import State
from .neighbors import CellGrid, min_image, query_box, query_rows, row_span
from .passes import CTRL_BAD, CTRL_HALT, F_D_STEP, F_DT, HALT_DT, HALT_GRID, HALT_NONE, HALT_NONFINITE, stable_step
from .simulation import Simulation
from .solver import NonFiniteError, SolverCSPH
from .viscosity import scheme_viscosity

log = logging.getLogger(__name__)

#: per-particle arrays that travel with a particle (ghost copies and migration), besides optional S and ell
CARRIED = ("x", "v", "rho", "E", "m", "mat", "pid")
#: what changes within a step: sent again to the same ghost slots before Heun stage 2
REFRESHED = ("x", "v", "rho", "E")
SKIN = 0.5  # halo skin as a fraction of the support r0: room for the particles' motion within one step


# --------------------------------------------------------------------------- pure functions (no MPI)
def split_axis(lengths, dim: int) -> int:
    """The axis the slabs cut: the longest box edge within ``dim`` (lowest index on a tie)."""
    lengths = np.asarray(lengths, dtype=np.float64)[:dim]
    return int(np.argmax(lengths))


def slab_cuts(coords, n_ranks: int, lo: float, hi: float) -> np.ndarray:
    """Slab boundaries [m], shape [n_ranks + 1]: cuts[0] = lo, cuts[-1] = hi and interior cuts balanced by
    particle count (cut k halfway between the sorted coordinates k N / R - 1 and k N / R, so no particle
    sits on a cut). Rank r owns [cuts[r], cuts[r+1]); fewer particles than ranks leaves empty slabs."""
    c = np.sort(np.asarray(coords, dtype=np.float64))
    n = c.shape[0]
    cuts = np.empty(n_ranks + 1)
    cuts[0], cuts[-1] = lo, hi
    for k in range(1, n_ranks):
        i = (k * n) // n_ranks
        if n == 0:
            cuts[k] = lo + (hi - lo) * k / n_ranks
        elif i <= 0:
            cuts[k] = c[0]
        elif i >= n:
            cuts[k] = np.nextafter(c[-1], np.inf)
        else:
            cuts[k] = 0.5 * (c[i - 1] + c[i])
    return np.maximum.accumulate(cuts)


def slab_owner(coords, cuts) -> np.ndarray:
    """Rank owning each coordinate: r with cuts[r] <= x < cuts[r+1]; below the first slab -> 0 and above
    the last -> R-1 (a non-periodic box does not confine free surfaces)."""
    return np.searchsorted(np.asarray(cuts)[1:-1], np.asarray(coords, dtype=np.float64), side="right").astype(np.int64)


def slab_interval(cuts, r: int, periodic: bool) -> tuple:
    """(lo, hi) of rank r's slab; the end slabs of a non-periodic axis reach to -inf / +inf."""
    lo, hi = float(cuts[r]), float(cuts[r + 1])
    if not periodic:
        if r == 0:
            lo = -math.inf
        if r == len(cuts) - 2:
            hi = math.inf
    return lo, hi


def halo_select(coords, lo: float, hi: float, width: float, length: float | None = None) -> tuple:
    """Particles within ``width`` [m] of the slab [lo, hi) that lie outside it: (indices, shifts).

    ``length``: the period L of a periodic axis (None: not periodic). The shift (0, +L or -L) moves the
    particle's image nearest the slab into [lo - width, hi + width); a particle inside the slab itself is never
    selected (shift 0), but its periodic image may be (a slab wider than L - 2 width)."""
    x = np.asarray(coords, dtype=np.float64)
    shifts = (0.0,) if not length else (0.0, -float(length), float(length))
    idx_all, sh_all = [], []
    taken = np.zeros(x.shape[0], dtype=bool)
    for s in shifts:
        y = x + s
        near = (y >= lo - width) & (y < hi + width) & ~taken
        if s == 0.0:
            near &= ~((y >= lo) & (y < hi))
        k = np.nonzero(near)[0]
        taken[k] = True
        idx_all.append(k)
        sh_all.append(np.full(k.shape[0], s))
    idx = np.concatenate(idx_all)
    order = np.argsort(idx, kind="stable")
    return idx[order], np.concatenate(sh_all)[order]


def balance_stats(counts, times) -> dict:
    """Load-balance figures: particles and seconds per rank, and max / mean of each (1 = balanced)."""
    counts = np.asarray(counts, dtype=np.float64)
    times = np.asarray(times, dtype=np.float64)

    def imb(a):
        return float(a.max() / a.mean()) if a.size and a.mean() > 0 else 1.0

    return {"particles": [int(c) for c in counts], "compute_s": [float(t) for t in times],
            "imbalance_particles": imb(counts), "imbalance_time": imb(times)}


# --------------------------------------------------------------------------- MPI world
def world():
    """mpi4py's COMM_WORLD if mpi4py is importable and the process runs under an MPI launcher with more than
    one rank, else None (a plain run never initialises MPI)."""
    launched = any(k in os.environ for k in ("PMI_RANK", "PMI_SIZE", "OMPI_COMM_WORLD_SIZE", "PMIX_RANK",
                                             "MPI_LOCALNRANKS", "HYDRA_CONTROL_FD"))
    if not launched:
        return None
    try:
        from mpi4py import MPI
    except ImportError:
        return None
    comm = MPI.COMM_WORLD
    return comm if comm.Get_size() > 1 else None


def local_rank(comm) -> int:
    """Rank within the node (the GPU index), from a shared-memory split of ``comm``."""
    from mpi4py import MPI

    node = comm.Split_type(MPI.COMM_TYPE_SHARED)
    r = node.Get_rank()
    node.Free()
    return r


def rank_device(comm, requested=None) -> str:
    """The device of this rank: ``requested`` if given (``cuda`` becomes ``cuda:<local rank>``), else
    ``cuda:<local rank>`` when CUDA is present, else ``cpu``."""
    wp.init()
    if requested not in (None, "cuda"):
        return requested
    if requested == "cuda" or wp.is_cuda_available():
        return f"cuda:{local_rank(comm) % max(wp.get_cuda_device_count(), 1)}"
    return "cpu"


def maybe_distribute(sim, comm=None, **kw):
    """``SimulationMPI(sim, comm)`` under an MPI launch with more than one rank, else ``sim`` unchanged."""
    comm = comm if comm is not None else world()
    if comm is None or comm.Get_size() == 1:
        return sim
    return SimulationMPI(sim, comm, **kw)


# --------------------------------------------------------------------------- owned-only CFL step
_CFL = {}


def _owned_cfl_kernel(scalar, viscous: bool, correction: bool):
    """The CFL step of passes.contact for particles 0..n_owned-1 only, into dt_min[0] [s]: cfl times
    passes.stable_step, the contact pass's own rule (so the same bits), with a_i = dv_i from that pass. The test
    tests/test_mpi.py::test_owned_cfl_matches_contact_pass checks it against the solver's dt_min."""
    key = (scalar, viscous, correction)
    if key in _CFL:
        return _CFL[key]
    vec3 = wp.types.vector(3, scalar)
    module = wp.get_module(f"warp_csph_distributed_{wp.types.type_repr(scalar)}_{int(viscous)}{int(correction)}")

    @wp.kernel(module=module)
    def owned_cfl(grid: CellGrid, xs: wp.array(dtype=vec3), x: wp.array(dtype=vec3), v: wp.array(dtype=vec3),
                  rho: wp.array(dtype=scalar), c: wp.array(dtype=scalar), D: wp.array(dtype=scalar),
                  dv: wp.array(dtype=vec3), table: wp.array2d(dtype=scalar), mat: wp.array(dtype=int),
                  r_max2_dev: wp.array(dtype=scalar), period: vec3, alpha: scalar, cfl: scalar, viscous_cfl: scalar,
                  zeta: scalar, k_num: scalar,
                  # outputs
                  dt_min: wp.array(dtype=scalar)):
        i = wp.tid()
        r_max2 = r_max2_dev[0]
        xi = x[i]
        vi = v[i]
        di = D[i]
        ci = c[i]
        rhoi = rho[i]
        zero = scalar(0.0)
        vsig = zero
        nb_lo, nb_hi = query_box(grid, xs[i])
        for nb_q in range(query_rows(nb_lo, nb_hi)):
            nb_a, nb_b = row_span(grid, nb_lo, nb_hi, nb_q)
            for nb_s in range(nb_a, nb_b):
                j = grid.ids[nb_s]
                if j == i:
                    continue
                dx = min_image(x[j] - xi, period)
                d2 = wp.dot(dx, dx)
                if d2 >= r_max2 or d2 <= zero:
                    continue
                r = wp.sqrt(d2)
                h = alpha * (di + D[j])
                if not (r < scalar(2.0) * h):
                    continue
                e_r = dx * (scalar(1.0) / r)
                vsig = wp.max(vsig, wp.abs(wp.dot(v[j], e_r) - wp.dot(vi, e_r)))
        eta_eff = zero
        if wp.static(viscous):
            eta_n_i = zero
            if wp.static(correction):
                eta_n_i = scheme_viscosity(k_num, rhoi, ci, di)
            eta_eff = table[mat[i], ETA] + zeta * eta_n_i
        wp.atomic_min(dt_min, 0, cfl * stable_step(di, ci, vsig, wp.length(dv[i]), rhoi, eta_eff, cfl, viscous_cfl))

    _CFL[key] = owned_cfl
    return owned_cfl


def owned_cfl_dt(solver: SolverCSPH, state: State, n_owned: int) -> float:
    """This rank's CFL step [s] over particles 0..n_owned-1 after ``solver``'s contact pass on ``state``
    (its grid, r_max2 and dv); inf for n_owned = 0. No communication."""
    c, f = solver.config, solver.model.features
    kernel = _owned_cfl_kernel(f.scalar, f.viscous, f.correction)
    solver.dt_min.fill_(math.inf)
    if n_owned:
        wp.launch(kernel, n_owned,
                  [solver.grid.cells, solver.grid.xs, state.x, state.v, state.rho, state.c, state.D, solver.dv,
                   solver.model.table, state.mat, solver.r_max2, solver.grid.period, solver.scalar(c.alpha),
                   solver.scalar(c.cfl), solver.scalar(c.viscous_cfl), solver.scalar(c.zeta), solver.scalar(solver.k_num),
                   solver.dt_min], device=solver.model.device)
    return float(solver.dt_min.numpy()[0])


# --------------------------------------------------------------------------- the distributed solver
class SolverMPI(SolverCSPH):
    """``SolverCSPH`` on one rank's slab: the same passes on owned + ghost particles, with the halo exchange
    before each Heun stage, the global dt, and migration after each step (module docstring).

    Between steps ``state`` holds exactly this rank's owned particles; ``step`` appends the ghosts, takes the
    step and drops them. comm: an mpi4py communicator; axis: the slab axis; cuts [m]: slab boundaries
    relative to the model origin; rebalance_every: recut by particle count every this many steps (0: never).
    Attributes after a step: ``n_owned``, ``n_ghost``, ``compute_s`` / ``comm_s`` (accumulated seconds).
    """

    def __init__(self, model, config, comm, axis: int, cuts, rebalance_every: int = 50):
        if model.bodies is not None:
            raise ValueError("scenes with rigid bodies or walls are not supported under MPI (warp_csph.distributed)")
        if model.features.reconstructed_k:  # its per-pair eta_num enters the step limit, which owned_cfl restates
            raise ValueError(f"muscl_k={config.muscl_k!r} is not supported under MPI (warp_csph.distributed); "
                             "use muscl_k='table'")
        if model.features.arrangement_k:  # a ghost's k_local would come from its partial neighbourhood
            raise ValueError("csph_k='arrangement' is not supported under MPI (warp_csph.distributed); use csph_k='table'")
        if model.features.shifting:  # not measured across a cut (a ghost's grad C is partial)
            raise ValueError(f"shifting={config.shifting!r} is not supported under MPI (warp_csph.distributed)")
        super().__init__(model, config)
        self.comm = comm
        self.rank, self.size = comm.Get_rank(), comm.Get_size()
        self.axis = int(axis)
        self.cuts = np.asarray(cuts, dtype=np.float64)
        self.rebalance_every = int(rebalance_every)
        self.layers = 2 if model.features.muscl else 1
        f = model.features
        self._lagged = f.moment_correction and not f.muscl
        self.n_owned = 0
        self.n_ghost = 0
        self.steps_taken = 0
        self.compute_s = 0.0
        self.comm_s = 0.0
        self.skin = SKIN
        self._pairs = 0
        self._cell_margin = 1.0  # grows when a stage's supports outgrow the cells (HALT_GRID)
        self.migrated = 0  # particles this rank sent to another owner, in total
        self._lf_dt = math.inf  # leapfrog: the global CFL step of the kept evaluation (valid with _lf_valid)
        self.use_graph = False

    # ----------------------------------------------------------- host <-> device
    def solver_carried(self, state: State) -> list:
        """Names of the solver's per-particle arrays that travel with a particle: ell (lagged moment, once
        valid) and the leapfrog's kept derivatives with the ones before them (``kept_names``, once evaluated)."""
        names = ["ell"] if self._lagged and self._ell_valid else []
        if self.leapfrog and self._lf_valid:
            names += [name for pair in self.kept_names(state) for name in pair]
        return names

    def carried_names(self, state: State) -> list:
        """Arrays that travel with a particle: CARRIED, S (elastic) and ``solver_carried``."""
        return list(CARRIED) + (["S"] if state.S is not None else []) + self.solver_carried(state)

    def _array(self, state: State, name: str):
        return getattr(self, name) if name in self.solver_carried(state) else getattr(state, name)

    def owned_arrays(self, state: State) -> dict:
        """The owned particles' carried arrays as numpy copies (the ghosts, if any, left out)."""
        n = self.n_owned
        return {name: np.array(self._array(state, name).numpy()[:n]) for name in self.carried_names(state)}

    def set_arrays(self, state: State, arrays: dict, n_owned: int):
        """Replace ``state``'s arrays by ``arrays`` (numpy, owned first), size the scratch, put the solver's
        carried arrays (ell, the leapfrog's kept derivatives) back."""
        dev = self.model.device
        for name in CARRIED + (("S",) if state.S is not None else ()):
            like = getattr(state, name)
            setattr(state, name, wp.array(np.ascontiguousarray(arrays[name]), dtype=like.dtype, device=dev))
        n = arrays["x"].shape[0]
        for name in ("p", "c", "D"):
            setattr(state, name, wp.zeros(n, dtype=self.scalar, device=dev))
        state.__dict__.pop("_order_cache", None)
        mine = self.solver_carried(state)
        ell_valid, lf_valid = self._ell_valid, self._lf_valid
        self._ensure_scratch(n)  # re-allocates (and zeroes) every scratch array when n changed
        for name in mine:
            if name in arrays:
                like = getattr(self, name)
                setattr(self, name, wp.array(np.ascontiguousarray(arrays[name]), dtype=like.dtype, device=dev))
        self._ell_valid = ell_valid and "ell" in arrays
        self._lf_valid = lf_valid and "dv" in arrays
        self.n_owned = n_owned

    # ----------------------------------------------------------- communication
    def _alltoall(self, parts: list) -> list:
        t0 = _time.perf_counter()
        out = self.comm.alltoall(parts)
        self.comm_s += _time.perf_counter() - t0
        return out

    def _period(self) -> float | None:
        return float(self.model.lengths[self.axis]) if self.model.periodic[self.axis] else None

    def migrate(self, state: State):
        """Send every owned particle whose slab coordinate left this rank's slab to its new owner (after a step,
        or after ``cuts`` changed): the particle count and the set of pids are conserved."""
        arrays = self.owned_arrays(state)
        owner = slab_owner(arrays["x"][:, self.axis], self.cuts)
        self.migrated += int((owner != self.rank).sum())
        parts = [{k: a[owner == r] for k, a in arrays.items()} for r in range(self.size)]
        got = self._alltoall(parts)
        merged = {k: np.concatenate([g[k] for g in got]) for k in arrays}
        self.set_arrays(state, merged, merged["x"].shape[0])
        self.eval_eos(state)  # p, c, D of the new owned set (frames and checks between steps read them)

    def rebalance(self, state: State):
        """Recut the slabs at the quantiles of all particles' slab coordinates (gathered on rank 0) and migrate."""
        t0 = _time.perf_counter()
        coords = self.comm.gather(np.array(state.x.numpy()[: self.n_owned, self.axis], dtype=np.float64), root=0)
        cuts = None
        if self.rank == 0:
            cuts = slab_cuts(np.concatenate(coords), self.size, self.cuts[0], self.cuts[-1])
        self.cuts = self.comm.bcast(cuts, root=0)
        self.comm_s += _time.perf_counter() - t0
        self.migrate(state)

    def _halo_plan(self, x_axis: np.ndarray, width: float) -> list:
        """Indices of the owned particles each rank r needs as ghosts (none for this rank itself)."""
        period = self._period()
        plan = []
        for r in range(self.size):
            if r == self.rank:
                plan.append(np.zeros(0, dtype=np.int64))
                continue
            lo, hi = slab_interval(self.cuts, r, period is not None)
            idx, _ = halo_select(x_axis, lo, hi, width, period)
            plan.append(idx)
        return plan

    def attach_ghosts(self, state: State, width: float) -> dict:
        """Append the ghosts within ``width`` [m] of the slab to ``state`` (owned particles first); returns the
        owned arrays as they were (to restore a step that has to be taken again)."""
        own = self.owned_arrays(state)
        self._plan = self._halo_plan(own["x"][:, self.axis], width)
        got = self._alltoall([{k: a[idx] for k, a in own.items()} for idx in self._plan])
        allp = {k: np.concatenate([own[k]] + [g[k] for g in got]) for k in own}
        self.set_arrays(state, allp, own["x"].shape[0])
        self.n_ghost = state.n - self.n_owned
        return own

    def refresh_ghosts(self, state: State, names):
        """Send the owned particles' current ``names`` arrays to the ghost slots of the current plan."""
        n = self.n_owned
        cur = {name: self._array(state, name).numpy() for name in names}
        got = self._alltoall([{k: a[:n][idx] for k, a in cur.items()} for idx in self._plan])
        dev = self.model.device
        for name in names:
            full = np.concatenate([cur[name][:n]] + [g[name] for g in got])
            dst = self._array(state, name)
            wp.copy(dst, wp.array(np.ascontiguousarray(full), dtype=dst.dtype, device=dev))

    def allreduce(self, value, op: str = "sum"):
        """Reduce a number or numpy array over ranks ('sum', 'min' or 'max'); counted as communication time."""
        from mpi4py import MPI

        t0 = _time.perf_counter()
        out = self.comm.allreduce(value, op={"sum": MPI.SUM, "min": MPI.MIN, "max": MPI.MAX}[op])
        self.comm_s += _time.perf_counter() - t0
        return out

    # ----------------------------------------------------------- the step
    def _global_d_max(self, state: State) -> float:
        self.eval_eos(state)
        return float(self.allreduce(self._read_d_max() if state.n else 0.0, "max"))

    def _owned_dt(self, state: State) -> float:
        """Min over ranks of the owned particles' CFL step [s] (the contact pass's rule, ghosts excluded)."""
        return float(self.allreduce(owned_cfl_dt(self, state, self.n_owned), "min"))

    def step(self, state: State, dt_limit: float = math.inf) -> float:
        """One step (Heun's or the leapfrog's) of all ranks' particles, at most ``dt_limit`` [s]; returns the
        (global) dt [s]. Collective: every rank calls it with the same ``dt_limit``."""
        if self.rebalance_every and self.steps_taken % self.rebalance_every == 0 and self.steps_taken:
            self.rebalance(state)
        for attempt in range(6):
            t0 = _time.perf_counter()
            r0 = self._support_factor * self._global_d_max(state)
            width = self.layers * r0 + self.skin * r0
            c0 = self.comm_s
            own = self.attach_ghosts(state, width)
            self.grid.set_width(r0 * self._cell_margin, state.n)
            self.grid.ensure_cells(state.n)
            self._write_ctrl(0.0, dt_limit, math.inf, None, 0.0)
            dt, retry = (self._leapfrog_stages if self.leapfrog else self._stages)(state, dt_limit, r0, width, own)
            self.compute_s += (_time.perf_counter() - t0) - (self.comm_s - c0)
            if not retry:
                break
            self.set_arrays(state, own, own["x"].shape[0])  # take the step again from its start
        else:
            raise RuntimeError("distributed step could not be completed within the halo / neighbour cells")
        self._pairs = int(self.allreduce(int(self.nbr_count.numpy()[: self.n_owned].sum()), "sum"))
        self.migrate(state)
        self.steps_taken += 1
        return dt

    def _stages(self, state: State, dt_limit: float, r0: float, width: float, own: dict) -> tuple:
        """Both Heun stages on owned + ghosts (cells and control block set by ``step``); (dt, retry): retry
        when a rank's cells were too small or the halo could not cover the step (then ``skin`` or the cells
        grow)."""
        wp.launch(self.k.step_begin, 1, [state.n, self.ctrl, self.ctrlf, self.first_bad], device=self.model.device)
        self._first_moments(state)
        self._rhs(state)
        dt_cfl = self._owned_dt(state)
        self.dt_min.fill_(dt_cfl)
        self.integrate_predict(state)
        c, f = self._read_ctrl()
        halt = int(self.allreduce(int(c[CTRL_HALT]), "max"))
        if halt == HALT_GRID:
            self._grow_cells(r0, float(f[F_D_STEP]))
            return None, True
        if halt == HALT_DT:
            raise NonFiniteError(f"time step is not positive and finite: dt = {dt_cfl!r}")
        dt = float(f[F_DT])
        vmax = float(np.sqrt((own["v"] ** 2).sum(axis=1)).max()) if own["v"].shape[0] else 0.0
        disp = self.allreduce(dt * vmax, "max")
        self.refresh_ghosts(state, list(REFRESHED) + (["S"] if state.S is not None else [])
                            + (["ell"] if self._lagged else []))
        self._rhs(state)
        self.integrate_correct(state)
        self.end_batch(state)  # the step's end (its halts) now, for the read-back: one step per distributed batch
        c, f = self._read_ctrl()
        local_halt = int(c[CTRL_HALT])
        if local_halt == HALT_NONFINITE and int(c[CTRL_BAD]) >= self.n_owned:
            local_halt = HALT_NONE  # a ghost at the halo's edge (incomplete sums): its values are not used
        r_stage2 = self._support_factor * self.allreduce(self._read_d_max(), "max")
        halt = int(self.allreduce(local_halt if local_halt != HALT_NONFINITE else 0, "max"))
        if halt == HALT_GRID:
            self._grow_cells(r0, float(f[F_D_STEP]))
            return None, True
        if self.layers * r_stage2 + 2.0 * disp > width:
            self.skin *= 2.0  # the particles moved further than the skin: a wider halo, the step again
            log.info("halo skin grown to %.3g supports (moved %.3g m in one step)", self.skin, disp)
            return None, True
        return dt, False

    def _first_moments(self, state: State):
        """CSPH's lagged kernel moment before its first evaluation: each owner computes its own, the ghosts
        get theirs from the owners."""
        if self._lagged and not self._ell_valid:
            self.eval_eos(state)
            self.eval_neighbors(state)
            self.eval_moments(state)
            self._ell_valid = True
            self.refresh_ghosts(state, ["ell"])

    def _leapfrog_stages(self, state: State, dt_limit: float, r0: float, width: float, own: dict) -> tuple:
        """The leapfrog step on owned + ghosts (module docstring); (dt, retry) as ``_stages``. The ghosts carry
        their owners' kept derivatives, so their predicted state is their owners' to the bit and the one
        evaluation needs no exchange; the next step's dt is the owned particles' CFL step at that evaluation
        (the contact pass's, which a single rank keeps on the device)."""
        self._first_moments(state)
        if not self._lf_valid:  # the derivatives at the step's start (the first step, or after invalidate())
            self._rhs(state)
            self.keep_evaluation(state)
            self._lf_valid = True
            # a ghost near the halo's outer edge has a one-sided sum: every ghost takes its owner's
            self.refresh_ghosts(state, [k for k in self.solver_carried(state) if k != "ell"])
            self._lf_dt = self._owned_dt(state)
        self.dt_min.fill_(self._lf_dt)
        self.integrate_open(state)
        c, f = self._read_ctrl()
        if int(self.allreduce(int(c[CTRL_HALT]), "max")) == HALT_DT:
            raise NonFiniteError(f"time step is not positive and finite: dt = {self._lf_dt!r}")
        dt = float(f[F_DT])
        no = self.n_owned
        drift = dt * (self.v0.numpy()[:no] + 0.5 * dt * self.dv0.numpy()[:no])  # x = x0 + dt (v0 + dt/2 dv0)
        disp = self.allreduce(float(np.sqrt((drift ** 2).sum(axis=1)).max()) if no else 0.0, "max")
        r_pred = self._support_factor * self.allreduce(self._read_d_max(), "max")
        self._rhs(state, 2)
        c, f = self._read_ctrl()
        if int(self.allreduce(int(c[CTRL_HALT]), "max")) == HALT_GRID:
            self._grow_cells(r0, float(f[F_D_STEP]))
            return None, True
        if self.layers * r_pred + 2.0 * disp > width:
            self.skin *= 2.0
            log.info("halo skin grown to %.3g supports (moved %.3g m in one step)", self.skin, disp)
            return None, True
        dt_next = self._owned_dt(state)
        self.integrate_close(state)
        self._lf_dt = dt_next
        return dt, False

    def _grow_cells(self, r0: float, d_step: float):
        """A rank's supports outgrew its cells within the step: all ranks take it again on wider cells."""
        need = self._support_factor * float(self.allreduce(d_step if math.isfinite(d_step) else math.inf, "max"))
        if not math.isfinite(need):
            raise NonFiniteError("particle sizes became non-finite within a distributed step")
        self._cell_margin = max(self._cell_margin * 1.25, need / r0)

    # ----------------------------------------------------------- checks and diagnostics
    def check_finite(self, state: State, step: int, time: float):
        """The non-finite check over all ranks' owned particles; every rank raises the same error."""
        pid = -1
        if state.n:
            try:  # the solver's own check (its kernel and arguments), on this rank's owned particles
                super().check_finite(state, step, time)
            except NonFiniteError as err:
                pid = int(err.particle)
        bad = self.allreduce(pid if pid >= 0 else 2**62, "min")
        if bad < 2**62:
            raise NonFiniteError(f"non-finite or non-positive-density state at step {step}, t = {time:.6e} s, "
                                 f"particle {bad}", step=step, time=time, particle=bad)

    @property
    def last_pairs(self) -> int:
        """Ordered pairs of owned particles within the support in the latest step, summed over ranks."""
        return self._pairs


# --------------------------------------------------------------------------- the distributed simulation
class _NullWriter:
    """The output writer of ranks other than 0: frames are gathered to rank 0, which writes them."""

    def __init__(self):
        self.n_frames = 0
        self.path = None

    def write_frame(self, *args, **kw):
        self.n_frames += 1

    def close(self):
        pass


class SimulationMPI(Simulation):
    """A ``Simulation`` whose particles are spread over the ranks of ``comm`` (module docstring).

    Built from a ``Simulation`` that every rank built identically (the scene, or ``load_checkpoint`` of any
    checkpoint, one rank's or a distributed run's): each rank keeps the particles of its slab. ``field``
    returns global fields in original particle order on every rank (collective), ``totals`` global sums,
    ``open_output`` writes one file from rank 0, ``save_checkpoint`` one gathered restart file.
    ``balance`` lists the per-frame load-balance reports (particles, compute seconds per rank).
    """

    def __init__(self, sim: Simulation, comm, rebalance_every: int = 50):
        self.__dict__.update(sim.__dict__)
        self.comm = comm
        self.rank, self.size = comm.Get_rank(), comm.Get_size()
        self.is_root = self.rank == 0
        self._serial = sim if self.is_root else None  # rank 0 writes checkpoints through it
        f = sim.model.features
        axis = split_axis(sim.model.lengths, f.dim)
        glob = self._global_arrays(sim)
        self._n_global = int(glob["x"].shape[0])
        cuts = slab_cuts(glob["x"][:, axis], self.size, 0.0, float(sim.model.lengths[axis]))
        solver = SolverMPI(sim.model, sim.config, comm, axis, cuts, rebalance_every=rebalance_every)
        solver.k_num = sim.solver.k_num
        solver._ell_valid = "ell" in glob
        mine = slab_owner(glob["x"][:, axis], cuts) == self.rank
        st = State(**{name: getattr(sim.state, name) for name in ("x", "v", "rho", "E", "p", "c", "D", "m", "mat", "pid")},
                   origin=np.array(sim.state.origin, dtype=np.float64), S=sim.state.S)
        solver.set_arrays(st, {k: a[mine] for k, a in glob.items()}, int(mine.sum()))
        solver.eval_eos(st)
        self.state, self.solver = st, solver
        self.balance = []
        self._frame_compute = 0.0
        comm.Barrier()

    @staticmethod
    def _global_arrays(sim) -> dict:
        """The carried arrays of a serial ``Simulation`` in original particle order (numpy)."""
        order = np.argsort(sim.state.pid.numpy())
        names = list(CARRIED) + (["S"] if sim.state.S is not None else [])
        out = {name: np.array(getattr(sim.state, name).numpy()[order]) for name in names}
        f = sim.model.features
        sv = sim.solver
        if f.moment_correction and not f.muscl and getattr(sv, "_ell_valid", False) and sv.ell.shape[0] == sim.state.n:
            out["ell"] = np.array(sv.ell.numpy()[order])
        return out

    @property
    def n_particles(self) -> int:
        return self._n_global

    # ----------------------------------------------------------- gathers and global sums
    def gather_arrays(self) -> dict | None:
        """Every rank's carried arrays, concatenated in original particle order, on rank 0 (None elsewhere)."""
        sv = self.solver
        sv.n_owned = self.state.n
        own = sv.owned_arrays(self.state)
        parts = self.comm.gather(own, root=0)
        if not self.is_root:
            return None
        allp = {k: np.concatenate([p[k] for p in parts]) for k in own}
        order = np.argsort(allp["pid"])
        return {k: a[order] for k, a in allp.items()}

    def field(self, name: str) -> np.ndarray:
        """Global field ``name`` in original particle order on every rank (collective; see ``State.numpy``)."""
        local = (self.state.numpy("pid"), self.state.numpy(name))
        parts = self.comm.allgather(local)
        pid = np.concatenate([p[0] for p in parts])
        vals = np.concatenate([p[1] for p in parts])
        return vals[np.argsort(pid, kind="stable")]

    def totals(self) -> dict:
        """Global totals (see ``Simulation.totals``): float64 sums over each rank's owned particles, then
        summed over ranks (round-off differs from one rank's by the summation order)."""
        st = self.state
        m = st.numpy("m").astype(np.float64)
        v = st.numpy("v").astype(np.float64)
        E = st.numpy("E").astype(np.float64)
        r = st.numpy("x").astype(np.float64) - self.centre
        mv = m[:, None] * v
        local = np.concatenate([[m.sum()], mv.sum(axis=0), np.cross(r, mv).sum(axis=0), [(m * E).sum()]])
        tot = self.solver.allreduce(local, "sum")
        return {"mass": float(tot[0]), "momentum": tot[1:4], "angular_momentum": tot[4:7], "energy": float(tot[7])}

    # ----------------------------------------------------------- output, load balance, checkpoints
    def open_output(self, path, attrs: dict | None = None):
        """One VTKHDF file written by rank 0 from frames gathered in original particle order."""
        attrs = dict(attrs or {}, mpi_ranks=self.size)
        if self.is_root:
            return super().open_output(path, attrs=attrs)
        self._writer = _NullWriter()
        return self._writer

    def write_frame(self):
        """Append a frame (collective) and the load-balance report since the previous one."""
        super().write_frame()
        self.report_balance()

    def report_balance(self) -> dict:
        """Particles and compute seconds per rank since the last report (logged by rank 0, kept in ``balance``)."""
        sv = self.solver
        counts = self.comm.allgather(self.state.n)
        times = self.comm.allgather(sv.compute_s - self._frame_compute)
        self._frame_compute = sv.compute_s
        rep = {"t": self.t, "step": self.step_count, **balance_stats(counts, times)}
        self.balance.append(rep)
        if self.is_root:
            log.info("load balance t = %.6g s step %d: particles %s, compute s %s, imbalance %.3f (particles) "
                     "%.3f (time)", self.t, self.step_count, rep["particles"],
                     ["%.3g" % t for t in rep["compute_s"]], rep["imbalance_particles"], rep["imbalance_time"])
        return rep

    def balance_summary(self) -> dict:
        """What a run's JSON summary reports: ranks, slab axis and cuts, per-frame reports, totals per rank."""
        sv = self.solver
        final = {"particles": self.comm.allgather(self.state.n), "compute_s": self.comm.allgather(sv.compute_s),
                 "comm_s": self.comm.allgather(sv.comm_s), "ghosts": self.comm.allgather(sv.n_ghost)}
        return {"ranks": self.size, "axis": sv.axis, "cuts": [float(c) for c in sv.cuts], "layers": sv.layers,
                "frames": self.balance, "final": final}

    def save_checkpoint(self, path):
        """Write one restart file (rank 0) with the particles in original order: a run with any number of
        ranks, one included, reads it with ``checkpoint.load_checkpoint``. Collective; returns the path."""
        from pathlib import Path

        from .checkpoint import save_checkpoint

        glob = self.gather_arrays()
        out = None
        if self.is_root:
            s = self._serial
            dev = s.model.device
            for name in list(CARRIED) + (["S"] if s.state.S is not None else []):
                like = getattr(s.state, name)
                setattr(s.state, name, wp.array(np.ascontiguousarray(glob[name]), dtype=like.dtype, device=dev))
            s.state.__dict__.pop("_order_cache", None)
            s.solver._ensure_scratch(s.state.n)
            if "ell" in glob:
                s.solver.ell = wp.array(glob["ell"], dtype=s.solver.scalar, device=dev)
            s.solver._ell_valid = "ell" in glob
            s.solver.steps_since_reorder = 0
            g = s.solver.grid
            g.clear()  # the reader sizes its own cells
            for k in ("t", "step_count", "wall_s", "dt_first", "next_frame", "frame_interval", "run_t_end", "totals0"):
                setattr(s, k, getattr(self, k))
            out = save_checkpoint(s, path)
        out = self.comm.bcast(str(out) if out is not None else None, root=0)
        return Path(out)

    def run(self, t_end=None, steps=None, callback=None, every: int = 1, checkpoint_every=None, checkpoint_path=None,
            fast=None, **kw):
        """``Simulation.run`` on all ranks (collective), host-stepped; checkpoints (``checkpoint_every``
        N, 0 = at the end only) are gathered restart files. A non-finite state raises on every rank, with
        no emergency restart file (the periodic checkpoints are kept)."""
        if checkpoint_every is not None and checkpoint_path is None:
            raise ValueError("checkpoint_every needs checkpoint_path")
        every_ck = int(checkpoint_every or 0)
        saved = {"step": None}

        def hook(sim):
            if every_ck and sim.step_count % every_ck == 0:
                self.last_checkpoint = self.save_checkpoint(self._checkpoint_file(checkpoint_path))
                saved["step"] = sim.step_count
            if callback is not None and sim.step_count % every == 0:
                callback(sim)

        use = callback is not None or every_ck > 0
        period = math.gcd(every, every_ck) if (callback is not None and every_ck) else (every_ck or every)
        super().run(t_end=t_end, steps=steps, callback=hook if use else None, every=period, fast=False, **kw)
        if checkpoint_path is not None and saved["step"] != self.step_count:
            self.last_checkpoint = self.save_checkpoint(self._checkpoint_file(checkpoint_path))
        return self
