"""``SolverCSPH``: advances a ``State`` by one adaptive step of first-order contact SPH (method.md §3–4).

The step is a flat list of passes, each one kernel launch:
  eos        p, c, D from (rho, E, v)                         (§2)
  neighbors  cell lists on cell coordinates                    (neighbors.py)
  gradient   SPH gradients of p and v, MUSCL only              (M15)
  contact    fused M3–M5 sums with the M6–M7 contact           (passes.contact)
             (elastic media: M11–M13, and the velocity gradient of M19–M20)
  integrate  Heun (SSP-RK2) predictor / corrector              (2nd order in time)
             (elastic media: S by M14 with the radial return M2, stress_predict / stress_correct)
The two stages each run eos → neighbors → [gradient] → contact. The step size is the CFL limit of stage 1.

``SolverConfig(integrator='leapfrog')``: kick-drift-kick with one evaluation per step. The derivatives f
of a step's end (at its final positions, with v, rho, E predicted there from the kept derivatives,
y0 + dt (3/4 f0 + 1/4 f_-1): ``passes.LEAPFROG_THETA``) close that step, y = y0 + dt (f0 + f1) / 2, and open
the next; their CFL limit is the next step's dt. Second order like Heun at half the right-hand-side
evaluations, with Heun's damping limit (lambda dt < 2) and the leapfrog's oscillation limit (omega dt < 2),
so it takes Heun's step limits, walls and viscosity included. Its step is fused to four kernels (five with MUSCL's
gradient pass) besides the cell-list build (leapfrog_begin with the previous step's end, leapfrog_open with the EOS
and the cell coordinates, [gradient], contact, leapfrog_close with the non-finite check; a batch's last step ends in
batch_end): at 1M particles each graph node costs ~0.6 % of a step (2D, H100), and the stage's support and its
halt are computed in every thread of the pair passes (``passes.open_stage``) instead of a one-thread node of their own.
Elastic media: S is kicked with the kept Jaumann rate (M14) of the previous evaluation and closed with the
trapezoid of the two rates, each followed by the radial return (M2), as Heun's stages. The derivatives and
their step limit are kept on the device between steps, batches and runs (and through reordering); a step
halted before its evaluation (its supports outgrew the cells) puts them back with the state, so its retake
on grown cells is the step it would have been; a restart or a callback that may have changed the state makes
the next batch start with one extra evaluation (``invalidate``). Moving bodies drift and kick alike on the host (``RigidBodies.leapfrog_open`` /
``leapfrog_close``; with read-backs inside the step, as under Heun: such scenes step one at a time).

No host synchronisation inside a step: dt, the largest pair support and the step's halt flags live in a
small device control block (``ctrl``/``ctrlf``, slots ``passes.CTRL_*``/``F_*``) that the kernels read and
write; ``step_many`` launches a batch of steps (on CUDA one captured graph per step) and reads the block
back once per batch (``check_every`` steps), ``step`` is one step and one read-back.
"""

import math
from dataclasses import dataclass

import numpy as np
import warp as wp

from .config import TRANSVERSE_IMPEDANCE, SolverConfig
from .model import Model, State
from .neighbors import NeighborGrid
from .passes import (CTRL_BAD, CTRL_HALT, CTRL_SIZE, CTRL_STEPS, F_D_STEP, F_DT, F_DT_FIRST, F_DT_FRACTION,
                     F_DT_MAX, F_SIZE, F_T, F_T_LIMIT, F_T_STOP, HALT_COLLAPSE, HALT_DT, HALT_GRID, HALT_NONE,
                     HALT_NONFINITE, HALT_STOP, make_passes)
from .sph_kernel import SUPPORT
from .viscosity import viscous_coefficients, viscous_split

PAIR_BLOCK_CUDA = 128
# Threads per block of the pair passes (contact, gradient, moments) on CUDA: 128 instead of Warp's 256 made the
# whole 2D leapfrog step 4 % faster at 1M, 4M and 16M particles, CSPH and MUSCL alike (H100, 2026-12-13,
# docs/benchmarks.md); the per-particle work is the same, more blocks of fewer threads fill the SMs better.

# cap of the Morris et al. (1997) no-slip extrapolation factor 1 + d_wall / d_fluid. Morris's 1.5 leaves
# the no-slip plane of a steady Poiseuille flow 0.1-0.4 dx outside the wall surface (u_mean +7 %, MUSCL,
# 10 and 20 particles across); with 3 it sits within 0.03 dx of it (u_mean within 2.3 %): measured,
# docs/verification.md. Next to a lattice-aligned flat wall d_fluid = dx/2 (beta <= 6); next to a curved body carved
# from the lattice d_fluid can be ~0, where the cap binds: 10 is unstable on the n = 7 sphere (docs/verification_sphere.md).
BETA_MAX = 3.0


class NonFiniteError(RuntimeError):
    """A particle field became non-finite (or density non-positive)."""

    def __init__(self, message, step=None, time=None, particle=None):
        super().__init__(message)
        self.step, self.time, self.particle = step, time, particle


class DomainExitError(NonFiniteError):
    """A particle left the domain by more than ``Domain.escape`` box lengths (its state is finite)."""


class RunawayError(NonFiniteError):
    """A particle moved faster than ``Scene.speed_limit`` (its state is finite): the run diverged."""


class ParticleSizeError(NonFiniteError):
    """A particle's size D grew until its kernel support no longer fits a periodic box (3 supports per
    axis) during a run: the run went unstable although every field is finite. ``steps_done`` and ``time``
    [s] say where ``step_many`` stood (the step that outgrew the cells was undone)."""

    steps_done = 0


@dataclass
class StepResult:
    """What ``SolverCSPH.step_many`` did: steps taken, time t [s] after them (t + their dts), dt of the
    last step [s] (None if none was taken; for HALT_DT the offending value), the first step's dt, the
    halt code (passes.HALT_*: NONE = all steps taken, STOP = t reached t_stop, DT = dt not positive and
    finite, COLLAPSE = dt collapsed, NONFINITE = the state after the last step is non-finite) and the
    storage index of the first bad particle (NONFINITE; -1 if unknown)."""

    steps: int
    t: float
    dt: float | None
    dt_first: float | None
    halt: int
    bad: int

    HALT_NAMES = {HALT_NONE: "none", HALT_STOP: "stop", HALT_GRID: "grid", HALT_DT: "dt", HALT_COLLAPSE: "collapse",
                  HALT_NONFINITE: "nonfinite"}

    @property
    def reason(self) -> str:
        return self.HALT_NAMES.get(self.halt, str(self.halt))


class SolverCSPH:
    """First-order CSPH solver for one ``Model``; owns scratch arrays and the neighbour grid.

    ``check_every``: steps per host read-back in ``step_many``; ``use_graph``: capture the step as a graph
    (default on CUDA); after a batch ``graph_mode`` says how its steps were launched ('graph', 'segments':
    captured between eager cell-list builds, or 'eager') and ``graph_error`` why capture failed, if it did;
    ``reorder`` is captured too where ``use_graph`` is on (``reorder_graph_error`` says why not, if not);
    ``syncs`` counts host read-backs.
    """

    def __init__(self, model: Model, config: SolverConfig):
        self.model = model
        self.config = config
        f = model.features
        self.k = make_passes(f)
        self.scalar, self.vec3 = f.scalar, f.vec3
        self.grid = NeighborGrid(model.lengths, model.periodic, f.dim, scalar=f.scalar, device=model.device)
        self.visc_norm = self._viscous_normalisation()
        self.k_num = self._scheme_viscosity_k()
        self.k_first = self._first_order_k()
        self.visc_ab = tuple(c / self.visc_norm for c in viscous_coefficients(config.viscous_form, f.dim))
        self.visc_split = viscous_split(config.viscous_form)
        self.shear_mode = TRANSVERSE_IMPEDANCE.index(config.transverse_impedance)
        self.gravity = self.vec3(*[float(g) for g in model.gravity])
        self.guard_lo, self.guard_hi = (self.vec3(*b) for b in model.guard_box())  # the static domain guard
        self.guard_v2 = self.scalar(model.speed_limit * model.speed_limit)  # the speed guard (inf: none)
        self.bodies = model.bodies
        self._scratch_n = -1
        self.steps_since_reorder = 0
        self._support_factor = SUPPORT * config.alpha * 2.0  # r_max = 2 h_max = 2 alpha (2 D_max)
        # a moving body's rigid update runs on the host between stages; fixed bodies need nothing there
        self._host_sync = self.bodies is not None and self.bodies.moving
        self._body_dt = None
        self.check_every = 10
        self.use_graph = wp.get_device(model.device).is_cuda
        self.graph_mode = None
        self.graph_error = None
        self.syncs = 0
        self.captures = 0  # graph captures so far: a key that changes every batch shows here (bench records it)
        self._graph = self._graph_key = None
        self._graph_failed = False
        self._segments = None
        self._reorder_graph = self._reorder_graph_key = None
        self.reorder_graph_error = None
        self.reorder_buffers = {}  # (dtype, shape) -> the transient array reordering gathers into
        self.leapfrog = config.integrator == "leapfrog"
        self._lf_valid = False  # leapfrog: dv, drho, dE and dt_min hold the evaluation at the current state

    def invalidate(self):
        """The state may have been changed outside a step: the leapfrog derivatives are evaluated afresh
        before the next step (Heun needs nothing)."""
        self._lf_valid = False

    def _viscous_normalisation(self) -> float:
        """What the viscous pair is divided by (calibration.viscous_gain): for viscous_form 'normalised' the
        consistent pair's long-wave gain on the particle lattice, else 1. Without it the lattice's viscous
        stress is 3.3 % (2D) / 2.2 % (3D) low at alpha 0.6 at every resolution: a drag K 3.3 % low on the
        cylinder array (docs/verification.md, "The viscous operator's lattice gain")."""
        from .calibration import viscous_gain

        f, c = self.model.features, self.config
        if c.viscous_form == "normalised" and not f.moment_correction:
            if f.viscous or f.correction:  # a gas scene never evaluates the viscous pair
                raise ValueError("viscous_form 'normalised' (the default) divides by the lattice gain of the "
                                 "moment-corrected pair weights: it needs moment_correction=True, got False; with "
                                 "moment_correction=False give viscous_form='consistent' or 'method'")
            return 1.0
        return viscous_gain(c.alpha, f.kernel, c.viscous_form, f.dim)

    def _table_k(self, scheme: str) -> float:
        """The table's correction k for ``scheme`` and this run's viscous pair (calibration.lookup_k)."""
        from .calibration import lookup_k  # reads assets/: only scenes that correct pay for it

        f = self.model.features
        return lookup_k(scheme, f.kernel, self.config.alpha, f.dim, f.moment_correction,
                        viscous_form=self.config.viscous_form)

    def _scheme_viscosity_k(self) -> float:
        """k of eta_num = k Z D (M18): the user's value, else the calibrated table (only if correcting). MUSCL
        with SolverConfig.muscl_floor f adds f times CSPH's k: the floor dissipates f of CSPH's first-order jump
        (lead layer, D = 4 nm: +0.0068 / +0.0071 at r = 4 / 8 for f = 0.05, against f k_CSPH = 0.0073); with
        muscl_k='floor' that share alone (SolverConfig.muscl_k)."""
        f, c = self.model.features, self.config
        floor_only = f.correction and f.muscl and c.muscl_k == "floor"
        if c.eta_num_k is not None and not floor_only:
            return float(c.eta_num_k)
        if not f.correction:
            return 0.0
        k = 0.0 if floor_only else self._table_k(f.scheme)
        if f.muscl and c.muscl_floor > 0.0:
            k += c.muscl_floor * self._table_k("csph")
        return k

    def _first_order_k(self) -> float:
        """k of M18 on the near-body side of a MUSCL pair, whose velocity gradient is zeroed
        (features.first_order_near_bodies), and the k that features.reconstructed_k scales per pair: CSPH's
        calibrated k (muscl_k='arrangement': the k of a particle without a shear); 0 where not compiled."""
        f = self.model.features
        if not (f.first_order_near_bodies or f.reconstructed_k):
            return 0.0
        return self._table_k("csph")

    @property
    def passes(self) -> list:
        """Names of the passes one step runs, in order."""
        f = self.model.features
        grad = ["gradient"] if f.muscl else []
        local_k = ["arrangement_k"] if f.arrangement_k else []
        return ["eos", "neighbors", *grad, *local_k, "contact", "integrate"]

    def scratch_names(self) -> list:
        """Names of the solver's per-particle scratch arrays."""
        f = self.model.features
        grad = ["grad_p", "grad_v"] if f.muscl else []
        ell = (["ell"] if f.muscl else ["ell", "ell_next"]) if f.moment_correction else []
        solid = (["S0", "grad_u"] + (["grad_S"] if f.muscl else []) + (["dS", "dS0"] if self.leapfrog else [])) \
            if f.elastic else []
        near = ["first_order"] if f.first_order_near_bodies else []
        local_k = ["k_local"] if f.arrangement_k else []
        lf = ["dv0", "drho0", "dE0"] if self.leapfrog else []
        shift = ["grad_c"] if f.shifting else []
        return ["x0", "v0", "rho0", "E0", "dv", "drho", "dE", *lf, *grad, *ell, *solid, *near, *local_k, *shift]

    def _ensure_scratch(self, n: int):
        if self._scratch_n == n:
            return
        dev, s, v = self.model.device, self.scalar, self.vec3
        self.x0, self.v0, self.dv = (wp.empty(n, dtype=v, device=dev) for _ in range(3))
        self.rho0, self.E0, self.drho, self.dE = (wp.empty(n, dtype=s, device=dev) for _ in range(4))
        nl = n if self.leapfrog else 1  # the leapfrog's saved derivatives f0
        self.dv0 = wp.zeros(nl, dtype=v, device=dev)
        self.drho0, self.dE0 = (wp.zeros(nl, dtype=s, device=dev) for _ in range(2))
        self._lf_valid = False
        self.d_max = wp.zeros(1, dtype=s, device=dev)
        self.dt_min = wp.zeros(1, dtype=s, device=dev)
        self.nbr_count = wp.zeros(n, dtype=int, device=dev)
        self.first_bad = wp.zeros(1, dtype=int, device=dev)
        # CSPH never reads the gradients: a one-element placeholder keeps one kernel signature
        ng = n if self.model.features.muscl else 1
        self.grad_p = wp.zeros(ng, dtype=v, device=dev)
        self.grad_v = wp.zeros(ng, dtype=self.k.mat33, device=dev)
        self.grad_c = wp.zeros(n if self.model.features.shifting else 1, dtype=v, device=dev)
        self.ell = wp.zeros(n if self.model.features.moment_correction else 1, dtype=s, device=dev)
        self.first_order = wp.zeros(n if self.model.features.first_order_near_bodies else 1,
                                    dtype=self.scalar if self.model.features.near_body_fade else int, device=dev)
        self.k_local = wp.zeros(n if self.model.features.arrangement_k else 1, dtype=s, device=dev)
        self.jump_scale = wp.zeros(1, dtype=s, device=dev)  # max_i D_i |grad v_i| (passes.KEPT_JUMP_FLOOR)
        lagged = self.model.features.moment_correction and not self.model.features.muscl
        self.ell_next = wp.zeros(n if lagged else 1, dtype=s, device=dev)
        # stress scratch only for elastic scenes (one-element placeholders keep the kernel signatures)
        f = self.model.features
        ne = n if f.elastic else 1
        self.S0 = wp.zeros(ne, dtype=self.k.svec, device=dev)
        nes = ne if self.leapfrog else 1  # the leapfrog's kept stress rate and its saved f0
        self.dS, self.dS0 = (wp.zeros(nes, dtype=self.k.svec, device=dev) for _ in range(2))
        self.grad_u = wp.zeros(ne, dtype=self.k.mat33, device=dev)
        self.grad_S = wp.zeros(n if f.elastic and f.muscl else 1, dtype=self.k.sgrad, device=dev)
        # body placeholders of a scene without bodies
        self._no_body = wp.full(1, -1, dtype=int, device=dev)
        self._no_vec = wp.zeros(1, dtype=v, device=dev)
        self._no_flag = wp.zeros(1, dtype=int, device=dev)
        self._no_scalar = wp.zeros(1, dtype=s, device=dev)
        # device control block of a step (passes.CTRL_*, F_*), dt and r_max2 for the kernels, host staging
        self.ctrl = wp.zeros(CTRL_SIZE, dtype=wp.int32, device=dev)
        self.ctrlf = wp.zeros(F_SIZE, dtype=wp.float64, device=dev)
        self.dt = wp.zeros(1, dtype=s, device=dev)
        self.r_max2 = wp.zeros(1, dtype=s, device=dev)
        pinned = wp.get_device(dev).is_cuda
        self._ctrl_h = wp.zeros(CTRL_SIZE, dtype=wp.int32, device="cpu", pinned=pinned)
        self._ctrlf_h = wp.zeros(F_SIZE, dtype=wp.float64, device="cpu", pinned=pinned)
        self._dmax_h = wp.zeros(1, dtype=s, device="cpu", pinned=pinned)
        self._graph = self._graph_key = None
        self._ell_valid = False
        self._scratch_n = n

    def initialize(self, state: State, p: np.ndarray, e: np.ndarray):
        """Set E from initial pressures (or energies) and compute p, c, D."""
        dev = self.model.device
        e0 = np.where(np.isnan(e), 0.0, e)
        wp.launch(self.k.init_energy, state.n, [self.model.table, state.mat, state.rho, state.v,
                                                 wp.array(p, dtype=self.scalar, device=dev),
                                                 wp.array(e0, dtype=self.scalar, device=dev), state.E], device=dev)
        self._ensure_scratch(state.n)
        self.eval_eos(state)
        self.check_finite(state, step=0, time=0.0)

    # ------------------------------------------------------------------ passes (device launches only)
    def _w_min(self) -> float:
        """Narrowest neighbour-cell width [m] (inf before the grid is sized)."""
        return math.inf if self.grid.width is None else float(self.grid.width[: self.model.features.dim].min())

    def eval_eos(self, state: State):
        """Pass 'eos': p, c, D from (rho, E, v) and the largest D into d_max, from which the stage's pair
        passes take their support and halt a step whose support outgrew the neighbour cells
        (``passes.open_stage``). No read-back, except for scenes with moving bodies, whose host-side
        rigid-body update needs the host anyway: there the grid is sized here from D_max, as before."""
        self.d_max.zero_()
        self.block_launch(self.k.eos_update, state.n, [self.model.table, state.mat, state.m, state.rho, state.v,
                                                       state.E, state.p, state.c, state.D, self.d_max])
        self._stage_cells(state)

    def _stage_cells(self, state: State):
        """After an EOS pass: scenes with moving bodies size the cells from D_max at once (no graph there)."""
        if self._host_sync:
            self._size_cells(state, self._read_d_max())

    def _support_args(self) -> list:
        """The pair passes' (d_max, support factor 2 x 2 alpha, narrowest cell width [m]) for ``open_stage``."""
        return [self.d_max, wp.float64(self._support_factor), wp.float64(self._w_min())]

    def pair_launch(self, kernel, n: int, args: list):
        """Launch a pair pass over n particles (``PAIR_BLOCK_CUDA`` threads to a block on CUDA)."""
        dev = wp.get_device(self.model.device)
        wp.launch(kernel, n, args, device=dev, block_dim=PAIR_BLOCK_CUDA if dev.is_cuda else 256)

    def block_launch(self, kernel, n: int, args: list):
        """Launch a kernel written for whole thread blocks (``passes.block_max_into``) over n particles:
        its first argument is n, its threads are (block, lane), 256 to a block on CUDA and 1 on the CPU
        (where Warp runs a tile block as one thread)."""
        dev = wp.get_device(self.model.device)
        bd = 256 if dev.is_cuda else 1
        wp.launch_tiled(kernel, dim=[max(1, -(-n // bd))], inputs=[n, *args], block_dim=bd, device=dev)

    @property
    def last_pairs(self) -> int:
        """Ordered pairs within the support in the latest contact pass (a device reduction; not free)."""
        if self._scratch_n < 0:
            return 0
        return int(self.nbr_count.numpy().sum())

    def eval_neighbors(self, state: State, cells: bool = True):
        """Pass 'neighbors': cell coordinates (unless ``cells`` is False: the leapfrog's opening kernel
        wrote them) and the cell lists of the current positions (cells sized by the host beforehand, see
        ``_regrid``; a support that outgrows them halts the step in the first pair pass, ``passes.open_stage``)."""
        if cells:
            self.grid.build_cells(state.x)
        if self._segments is not None:  # segmented capture: the cell-list build runs between graph segments
            dev = self.model.device
            self._segments.append(wp.capture_end(device=dev))
            self._segments.append(None)
            wp.capture_begin(device=dev)
        else:
            self.grid.build_lists()

    def eval_gradient(self, state: State):
        """Pass 'gradient' (MUSCL): grad_p [Pa/m] and grad_v [1/s] by M15."""
        c = self.config
        if self.model.features.reconstructed_k:
            self.jump_scale.zero_()
        self.pair_launch(self.k.gradient, state.n,
                         [self.grid.cells, self.grid.xs, state.x, state.v, state.m, state.rho, state.p, state.D,
                          *self._support_args(), self.ctrl, self.ctrlf, self.grid.period, self.scalar(c.alpha),
                          self._stress(state), self._body(state), self.grad_p, self.grad_v, self.ell, self.grad_S,
                          self.first_order, self.jump_scale, self.grad_c, self.r_max2])

    def eval_arrangement_k(self, state: State):
        """Pass 'arrangement_k' (csph_k='arrangement', or MUSCL's muscl_k='arrangement' after its gradient pass):
        each particle's k of M18 into k_local; a particle without a shear keeps the table's k (MUSCL: CSPH's, since
        its pairs take their kept fraction of it)."""
        c = self.config
        fallback = self.k_first if self.model.features.muscl else self.k_num
        self.pair_launch(self.k.arrangement_k, state.n,
                         [self.grid.cells, self.grid.xs, state.x, state.v, state.m, state.rho, state.D,
                          *self._support_args(), self.ctrl, self.ctrlf, self.grid.period, self.scalar(c.alpha),
                          self.scalar(self.visc_ab[0]), self.scalar(self.visc_ab[1]), self.scalar(fallback),
                          self.grad_v, self.scalar(1.0 - c.muscl_floor), self.jump_scale, self.k_local, self.r_max2])

    def eval_moments(self, state: State):
        """Pass 'moments': ell_i from scratch (CSPH at start and after reordering; otherwise the contact
        pass of the previous evaluation provides it)."""
        self.pair_launch(self.k.moments, state.n,
                         [self.grid.cells, self.grid.xs, state.x, state.m, state.rho, state.D, self.d_max,
                          wp.float64(self._support_factor), self.grid.period, self.scalar(self.config.alpha), self.ell])

    def _body(self, state: State):
        return state.body if state.body is not None else self._no_body

    def _stress(self, state: State):
        """The state's deviatoric stress, or the placeholder of a fluid scene."""
        return state.S if state.S is not None else self.S0

    def eval_contact(self, state: State, in_leapfrog_step: bool = False):
        """Pass 'contact': fills dv, drho, dE and the stable step into dt_min (reset here, except inside a
        leapfrog step, whose ``leapfrog_begin`` did it; between passes it keeps the latest evaluation's
        step, which opens the next leapfrog step). CSPH's lagged moment: ell_next becomes ell (inside a
        leapfrog step ``leapfrog_close`` moves it)."""
        c = self.config
        if not in_leapfrog_step:
            self.dt_min.fill_(math.inf)
        self.pair_launch(self.k.contact, state.n,
                         [self.grid.cells, self.grid.xs, state.x, state.v, state.m, state.rho, state.p, state.c,
                          state.D, *self._support_args(), self.ctrl, self.ctrlf, self.grad_p, self.grad_v, self.ell,
                          self.model.table, state.mat, self.grid.period, self.scalar(c.alpha),
                          self.scalar(c.impedance_slope), self.scalar(c.cfl), self.scalar(self.k_num),
                          self.scalar(c.zeta), self.scalar(c.viscous_cfl),
                          self.scalar(self.visc_ab[0]), self.scalar(self.visc_ab[1]), self.scalar(self.visc_split),
                          self._stress(state), self.grad_S, self.shear_mode,
                          self._body(state), state.normal if state.body is not None else self._no_vec,
                          state.depth if state.body is not None else self._no_scalar,
                          self.bodies.no_slip if self.bodies is not None else self._no_flag, self.gravity,
                          self.scalar(BETA_MAX), self.first_order, self.scalar(self.k_first),
                          self.scalar(1.0 - c.muscl_floor), self.jump_scale, self.k_local,
                          # outputs
                          self.drho, self.dv, self.dE, self.dt_min, self.nbr_count, self.ell_next, self.grad_u,
                          self.r_max2])
        if self.model.features.moment_correction and not self.model.features.muscl:
            if self.leapfrog:  # one contact pass per step: a swap would leave a captured step's arrays alternating
                if not in_leapfrog_step:
                    wp.copy(self.ell, self.ell_next)
            else:
                self.ell, self.ell_next = self.ell_next, self.ell

    def rhs(self, state: State):
        """eos → neighbors → [gradient] → contact on ``state``, on its own: the cells are sized for the state
        first (one read-back) and the control block is reset, so every pass runs."""
        self._ensure_scratch(state.n)
        self._regrid(state)
        self.grid.ensure_cells(state.n)
        self._write_ctrl(0.0, math.inf, math.inf, None, 0.0)
        self._rhs(state)
        if self.leapfrog:
            self.keep_evaluation(state)
        self._lf_valid = True

    def keep_evaluation(self, state: State):
        """Leapfrog: the evaluation just made (``_rhs`` at the current state) becomes the kept derivatives f0
        (with the Jaumann rate of S, M14, for elastic media); there is none before it, so the first step's
        predictor takes it alone (f_-1 = f0)."""
        if state.S is not None:
            wp.launch(self.k.stress_rate, state.n, [self.model.table, state.mat, self.grad_u, state.S, self.dS],
                      device=self.model.device)
        for kept, before in self.kept_pairs(state):
            wp.copy(before, kept)

    @staticmethod
    def kept_names(state: State) -> list:
        """Leapfrog: names of the (f0, f_-1) solver arrays, the kept derivatives and the ones before them (held
        in the saved f0 arrays between steps): dv, drho, dE (and dS)."""
        names = [("dv", "dv0"), ("drho", "drho0"), ("dE", "dE0")]
        return names + ([("dS", "dS0")] if state.S is not None else [])

    def kept_pairs(self, state: State) -> list:
        """The arrays of ``kept_names``."""
        return [(getattr(self, a), getattr(self, b)) for a, b in self.kept_names(state)]

    def _rhs(self, state: State, stage: int = 0):
        """eos → neighbors → [gradient] → contact: launches only (a Heun step's stage 0 or 1; 2: a leapfrog
        step's evaluation, whose EOS, cell coordinates and dt_min reset ``integrate_open`` made;
        ``RigidBodies.sums``)."""
        drifted = stage == 2
        if drifted:
            self._stage_cells(state)
        else:
            self.eval_eos(state)
        # moving bodies' particles were placed after the drift wrote the cell coordinates
        self.eval_neighbors(state, cells=not drifted or self._host_sync)
        if self.model.features.muscl:
            self.eval_gradient(state)
        elif self.model.features.moment_correction and not self._ell_valid:
            self.eval_moments(state)
            self._ell_valid = True
        if self.model.features.arrangement_k:
            self.eval_arrangement_k(state)
        self.eval_contact(state, in_leapfrog_step=drifted)
        if self.bodies is not None:
            self._body_sums = self.bodies.sums(self.k, state, self.dv, self.grid.period, self.ctrl, stage)

    @property
    def body_force(self) -> np.ndarray:
        """Contact force on every body [N] (2D: N/m) of the latest right-hand-side evaluation, shape (n, 3)."""
        return self.bodies.stage_sum(0)

    @property
    def body_torque(self) -> np.ndarray:
        """Contact torque on every body about its centre [N m] (2D: N) of the latest evaluation."""
        return self.bodies.stage_sum(1)

    def integrate_predict(self, state: State):
        """Heun stage 1 with the step's dt from stage 1's CFL step (both in ``heun_predict``), and S by M14:
        launches only."""
        n, dev, period = state.n, self.model.device, self.grid.period
        wp.launch(self.k.heun_predict, max(n, 1), [n, self.dt_min, period, self.dv, self.drho, self.dE, state.x,
                                                    state.v, state.rho, state.E, self.x0, self.v0, self.rho0,
                                                    self.E0, self.dt, self.ctrl, self.ctrlf], device=dev)
        if state.S is not None:
            wp.launch(self.k.stress_predict, n, [self.dt, self.ctrl, self.model.table, state.mat, self.grad_u, state.S,
                                                  self.S0], device=dev)
        self._bodies_open(state, "predict")

    def integrate_correct(self, state: State):
        """Heun stage 2 (and S) with the non-finite check of the new state: launches only. The step's
        bookkeeping (t += dt, steps += 1, halts) is the next step's ``step_begin``'s, or the batch's
        ``batch_end`` (``end_batch``)."""
        n, dev, period = state.n, self.model.device, self.grid.period
        wp.launch(self.k.heun_correct, n, [self.dt, self.ctrl, period, self.dv, self.drho, self.dE, self.x0, self.v0,
                                            self.rho0, self.E0, state.p, self.model.table, state.mat, self.guard_lo,
                                            self.guard_hi, self.guard_v2, state.x, state.v, state.rho, state.E,
                                            self.first_bad], device=dev)
        if state.S is not None:
            wp.launch(self.k.stress_correct, n, [self.dt, self.ctrl, self.model.table, state.mat, self.grad_u, self.S0,
                                                  state.S], device=dev)
        self._bodies_close(state, "correct")

    def _bodies_open(self, state: State, open_: str):
        """Moving bodies at a step's start (host side, one read-back for dt): the ``RigidBodies`` method
        ``open_`` (Heun's 'predict' or the leapfrog's 'leapfrog_open') with the latest evaluation's force and
        torque unless the step is halted, and their particles placed."""
        if not self._host_sync:
            return
        c, f = self._read_ctrl()
        self._body_dt = None if c[CTRL_HALT] != HALT_NONE else float(f[F_DT])
        if self._body_dt is not None:
            getattr(self.bodies, open_)(self._body_dt, *self._body_sums, np.asarray(self.model.gravity))
            self.bodies.place(self.k, state, self.grid.period)

    def _bodies_close(self, state: State, close: str):
        """Moving bodies at a step's end (host side): the ``RigidBodies`` method ``close`` (Heun's 'correct' or
        the leapfrog's 'leapfrog_close') with the step's last evaluation, and their particles placed. No halt
        can come between the bodies' first move and here: for these scenes the host sizes the cells before
        every evaluation (``eval_eos``, ``_rhs``), so HALT_GRID does not occur, and HALT_DT comes before."""
        if self._host_sync and self._body_dt is not None:
            getattr(self.bodies, close)(self._body_dt, *self._body_sums, np.asarray(self.model.gravity))
            self.bodies.place(self.k, state, self.grid.period)

    def _step_body(self, state: State):
        """One Heun step as a fixed sequence of device launches (what a graph captures): step_begin (with the
        previous step's end), eos → neighbors → [gradient] → contact, predict (with dt), eos → neighbors →
        [gradient] → contact, correct + non-finite check. The two contact passes swap ell/ell_next twice, so a
        captured step leaves them where they were. Leapfrog: leapfrog_begin (with the previous step's end), open
        (kick, drift, EOS, cell coordinates), cell lists → [gradient] → contact, close + non-finite check. A
        batch's last step ends in ``batch_end`` (``end_batch``, launched by ``_launch``)."""
        if self.leapfrog:
            self._leapfrog_step(state)
            return
        wp.launch(self.k.step_begin, 1, [state.n, self.ctrl, self.ctrlf, self.first_bad], device=self.model.device)
        self._rhs(state, 0)
        self.integrate_predict(state)
        self._rhs(state, 1)
        self.integrate_correct(state)

    def _leapfrog_step(self, state: State):
        self.integrate_open(state)
        self._rhs(state, 2)
        self.integrate_close(state)

    def integrate_open(self, state: State):
        """Leapfrog: the step's start with dt from the kept evaluation's CFL limit (``leapfrog_begin``), then
        the opening kick and drift with the EOS and the cell coordinates of the predicted state
        (``passes.leapfrog_open``): launches only."""
        n, dev = state.n, self.model.device
        wp.launch(self.k.leapfrog_begin, 1, [n, self.dt_min, self.ctrl, self.ctrlf, self.first_bad, self.dt,
                                              self.d_max], device=dev)
        self.grid.ensure_cells(n)
        self.block_launch(self.k.leapfrog_open, n,
                          [self.dt, self.ctrl, self.grid.period, self.grid.inv_width, self.model.table, state.mat,
                           state.m, self.dv, self.drho, self.dE, state.x, state.v, state.rho, state.E, self.x0,
                           self.v0, self.rho0, self.E0, self.dv0, self.drho0, self.dE0, state.p, state.c, state.D,
                           self.d_max, self.grid.xs, *self.grid.cell_args, self._stress(state), self.S0, self.dS,
                           self.dS0])
        self._bodies_open(state, "leapfrog_open")  # with the kept evaluation's force and torque

    def integrate_close(self, state: State):
        """Leapfrog: the closing kick with the non-finite check of the new state (``passes.leapfrog_close``)
        and the step's bookkeeping on the device: launches only."""
        n, dev = state.n, self.model.device
        wp.launch(self.k.leapfrog_close, n, [self.dt, self.ctrl, self.ctrlf, self.dt_min, self.x0, self.v0, self.rho0, self.E0, self.dv0,
                                              self.drho0, self.dE0, state.p, self.model.table, state.mat,
                                              self.guard_lo, self.guard_hi, self.guard_v2, state.x, state.v, state.rho,
                                              state.E,
                                              self.dv, self.drho, self.dE, self.first_bad, self.ell_next, self.ell,
                                              self._stress(state), self.S0, self.dS, self.dS0, self.grad_u,
                                              self.scalar(self.config.shifting), self.scalar(self.config.alpha),
                                              self.grid.period, state.D, state.c, self.grad_c, self.grad_p,
                                              self.grad_v, self._body(state)], device=dev)
        self._bodies_close(state, "leapfrog_close")
        # the step's end (t, the step count, the halts after it) is the next step's leapfrog_begin's, or the
        # batch's batch_end (``end_batch``)

    def end_batch(self, state: State):
        """After a batch of steps (either integrator): the end of its last step on the device (``batch_end``:
        t += dt, steps += 1, the halts after it), which each step otherwise leaves to the next one's first
        kernel."""
        wp.launch(self.k.batch_end, 1, [state.n, self.first_bad, self.ctrl, self.ctrlf], device=self.model.device)

    # ------------------------------------------------------------------ host side
    def _read_d_max(self) -> float:
        """The latest eos pass's largest particle size D [m] (one read-back)."""
        wp.copy(self._dmax_h, self.d_max)
        wp.synchronize_device(self.model.device)
        self.syncs += 1
        return float(self._dmax_h.numpy()[0])

    def _write_ctrl(self, t, t_limit, t_stop, dt_first, min_dt_fraction):
        c = self._ctrl_h.numpy()
        c[:] = 0
        f = self._ctrlf_h.numpy()
        f[:] = 0.0
        f[F_T], f[F_T_LIMIT], f[F_T_STOP] = t, t_limit, t_stop
        f[F_DT_FIRST] = dt_first if dt_first else 0.0
        f[F_DT_FRACTION], f[F_DT_MAX] = min_dt_fraction, self.config.dt_max
        wp.copy(self.ctrl, self._ctrl_h)
        wp.copy(self.ctrlf, self._ctrlf_h)

    def _read_ctrl(self) -> tuple:
        """(ctrl, ctrlf) as numpy copies: the one host synchronisation of a batch of steps."""
        wp.copy(self._ctrl_h, self.ctrl)
        wp.copy(self._ctrlf_h, self.ctrlf)
        wp.synchronize_device(self.model.device)
        self.syncs += 1
        return self._ctrl_h.numpy().copy(), self._ctrlf_h.numpy().copy()

    def _size_cells(self, state: State, d_max: float):
        """Cells for the support of the largest particle size d_max [m] (``NeighborGrid.set_width``). Once a
        run has sized them, a support that no longer fits a periodic box raises ParticleSizeError naming the
        particle of the largest D (the first sizing keeps the grid's ValueError: the scene's box is too
        small for its particles)."""
        sized = self.grid.cells is not None
        try:
            self.grid.set_width(self._support_factor * d_max, state.n)
        except ValueError as err:
            if not sized:
                raise
            D = state.D.numpy()
            k = int(np.argmax(np.where(np.isfinite(D), D, np.inf)))
            pid = int(state.pid.numpy()[k])
            raise ParticleSizeError(f"particle {pid}'s size D = {float(D[k]):.6e} m (largest D {d_max:.6e} m) "
                                    f"outgrew the neighbour cells: {err}", particle=pid) from err

    def _regrid(self, state: State):
        """Size the neighbour cells from the current largest D (one read-back): at the first step and at
        every reordering (``NeighborGrid.set_width`` grows or shrinks them). Between those points a support
        that outgrows the cells halts the step on the device and ``step_many`` grows them."""
        self.eval_eos(state)
        self._size_cells(state, self._read_d_max())

    def _prepare(self, state: State):
        if self.grid.cells is None:
            self._regrid(state)
        self.grid.ensure_cells(state.n)

    def _device_arrays(self, state: State) -> list:
        arrays = [getattr(state, name) for name in state.array_names()]
        arrays += [a for _, a in sorted(vars(self).items()) if isinstance(a, wp.array)]
        return arrays

    def _arrays_key(self, state: State) -> tuple:
        """What a captured graph depends on: every device array's address, the cells' width and counts, n."""
        g = self.grid
        return (tuple(a.ptr for a in self._device_arrays(state) + list(g.arrays)), tuple(g.width), g.dims, state.n)

    def _graph_for(self, state: State):
        """The captured step for the current arrays and grid (captured again when any of them changed), or
        None where capture is off or failed (then ``graph_error`` says why and steps launch eagerly)."""
        g = self.grid
        key = self._arrays_key(state)
        if self._graph is not None and self._graph_key == key:
            return self._graph
        self._graph, self._graph_key = None, None
        if self._graph_failed:
            return None
        dev = self.model.device
        wp.load_module(self.k.module, device=dev)
        wp.load_module(g.module, device=dev)
        g.ensure_cells(state.n)
        ell = (self.ell, self.ell_next)
        graph = None
        self.captures += 1
        try:
            with wp.ScopedCapture(device=dev) as cap:
                self._step_body(state)
            graph = ("graph", cap.graph)
        except Exception as err:  # noqa: BLE001 - e.g. a cell-list build that cannot be captured
            self.ell, self.ell_next = ell
            self.graph_error = f"{type(err).__name__}: {err}"
            self._segments = []
            try:  # capture the launches between the cell-list builds, which then run eagerly
                wp.capture_begin(device=dev)
                try:
                    self._step_body(state)
                finally:
                    self._segments.append(wp.capture_end(device=dev))
                graph = ("segments", list(self._segments))
            except Exception as err2:  # noqa: BLE001
                self.ell, self.ell_next = ell
                self.graph_error += f"; segments: {type(err2).__name__}: {err2}"
                self._graph_failed = True
            finally:
                self._segments = None
        self._graph, self._graph_key = graph, key if graph is not None else None
        return graph

    def _launch(self, state: State, k: int, use_graph: bool):
        """Launch k steps (no read-back)."""
        mode = "eager"
        if use_graph and k > 0 and not self._ell_ready():
            self._step_body(state)  # the lagged moment's first evaluation is a separate pass: not captured
            k -= 1
        graph = self._graph_for(state) if use_graph and k > 0 else None
        if graph is not None:
            mode = graph[0]
            for _ in range(k):
                if mode == "graph":
                    wp.capture_launch(graph[1])
                else:
                    for seg in graph[1]:
                        if seg is None:
                            self.grid.build_lists()
                        else:
                            wp.capture_launch(seg)
        else:
            for _ in range(k):
                self._step_body(state)
        self.end_batch(state)
        if k > 0 or self.graph_mode is None:
            self.graph_mode = mode

    def _ell_ready(self) -> bool:
        f = self.model.features
        return self._ell_valid or f.muscl or not f.moment_correction

    def step_many(self, state: State, n_steps: int, t: float = 0.0, t_limit: float = math.inf,
                  t_stop: float = math.inf, dt_first: float | None = None, min_dt_fraction: float = 0.0,
                  check_every: int | None = None, graph: bool | None = None) -> "StepResult":
        """Advance ``state`` by up to ``n_steps`` Heun steps with no host synchronisation inside a step.

        Time ``t`` [s] is carried on the device: each dt is min(CFL step, dt_max, t_limit - t), and the
        launch stops once t >= t_stop (frame or end times) or on a halt: a non-positive or non-finite dt,
        a non-finite state after a step (its step is counted, its state kept), or a dt below
        ``min_dt_fraction`` x ``dt_first`` (the first step's; 0 disables the guard) that t_limit did not
        shorten. Steps are launched ``check_every`` (default ``self.check_every``) at a time, as one
        captured graph each on CUDA (``graph``: default ``self.use_graph``), and the control block is read
        back once per batch; batches end at reorder points, where the cell width is set from D_max (one
        more read-back). A support that outgrows the cells within a batch halts that step on the device,
        undoes it, and it is taken again on grown cells; one that no longer fits a periodic box raises
        ``ParticleSizeError`` (with ``steps_done`` and ``time``). Returns a ``StepResult``.
        """
        n_steps = int(n_steps)
        self._ensure_scratch(state.n)
        every = self.config.reorder_every
        batch = 1 if self._host_sync else max(1, int(check_every or self.check_every))
        use_graph = (self.use_graph if graph is None else bool(graph)) and not self._host_sync
        res = StepResult(steps=0, t=float(t), dt=None, dt_first=dt_first, halt=HALT_NONE, bad=-1)
        try:
            stuck = 0
            while res.steps < n_steps:
                if every and self.steps_since_reorder >= every:
                    self._regrid(state)
                    self.reorder(state)
                    self.steps_since_reorder = 0
                self._prepare(state)
                if self.leapfrog and not self._lf_valid:
                    self.rhs(state)  # the derivatives that open the batch (cells sized for the state: it cannot halt)
                k = min(n_steps - res.steps, batch)
                if every:
                    k = min(k, every - self.steps_since_reorder)
                self._write_ctrl(res.t, t_limit, t_stop, res.dt_first, min_dt_fraction)
                self._launch(state, k, use_graph)
                c, f = self._read_ctrl()
                done = int(c[CTRL_STEPS])
                res.steps += done
                self.steps_since_reorder += done
                res.t = float(f[F_T])
                if done or c[CTRL_HALT] == HALT_DT:
                    res.dt = float(f[F_DT])
                if f[F_DT_FIRST] > 0.0:
                    res.dt_first = float(f[F_DT_FIRST])
                halt = int(c[CTRL_HALT])
                if halt == HALT_GRID:
                    d = float(f[F_D_STEP])
                    if not (math.isfinite(d) and d > 0.0):  # a stage went non-finite; the step was undone
                        res.halt, res.bad = HALT_NONFINITE, -1
                        break
                    stuck = stuck + 1 if done == 0 else 1
                    if stuck > 4:
                        raise RuntimeError(f"neighbour grid keeps outgrowing: D_max = {d!r} m after {stuck} re-sizes")
                    self._size_cells(state, d)
                    continue
                if halt != HALT_NONE:
                    res.halt, res.bad = halt, int(c[CTRL_BAD])
                    break
        except ParticleSizeError as err:  # where the batches stood, for the caller's step count and time
            err.steps_done, err.time = res.steps, res.t
            raise
        return res

    def reorder(self, state: State):
        """Sort particle arrays by grid cell (memory locality); values are unchanged, only their order. The
        arrays are permuted in place (through ``reorder_buffers``), so captured steps stay valid. Where
        ``use_graph`` is on (CUDA), the reordering's ~35 operations (leapfrog: 18 kernels, 14 copies, a fill, a scan,
        a sort) replay as one captured graph: launched from the host one by one they left the GPU idle for ~1-2 ms
        per reordering (H100 / H200, 2026-12-25), ~10 % of a 1M-particle 2D step at one reordering per 20 steps."""
        # CUDA only: Warp 1.20.1's CPU capture replayed this body's float gathers with garbage, its int ones
        # right (2026-12-25)
        capture = self.use_graph and wp.get_device(self.model.device).is_cuda
        graph = self._reorder_graph_for(state) if capture else None
        if graph is None:
            self._reorder_body(state)
        else:
            wp.capture_launch(graph)
        state.__dict__.pop("_order_cache", None)  # keyed by id(pid), which in-place reordering keeps

    def _reorder_graph_for(self, state: State):
        """The captured reordering for the current arrays (captured again when any changed), or None after a
        failed capture (``reorder_graph_error`` says why; reordering then runs eagerly)."""
        key = (self._arrays_key(state), self._ell_valid)
        if self._reorder_graph is not None and self._reorder_graph_key == key:
            return self._reorder_graph
        self._reorder_graph = self._reorder_graph_key = None
        if self.reorder_graph_error is not None:
            return None
        dev = self.model.device
        wp.load_module(self.k.module, device=dev)
        wp.load_module(self.grid.module, device=dev)
        self._reorder_buffers(state)
        try:
            with wp.ScopedCapture(device=dev) as cap:
                self._reorder_body(state)
        except Exception as err:  # noqa: BLE001 - e.g. a cell-list build that cannot be captured
            self.reorder_graph_error = f"{type(err).__name__}: {err}"
            return None
        self.captures += 1
        self._reorder_graph, self._reorder_graph_key = cap.graph, key
        return cap.graph

    def _reorder_carried(self, state: State) -> list:
        """Every per-particle array reordering permutes: the state's, the leapfrog's kept derivatives (and the
        ones before them, in the f0 arrays) and the lagged kernel moment (round-off changes only)."""
        arrays = [getattr(state, name) for name in ("x", "v", "rho", "E", "m", "mat", "pid", "S", "body", "normal",
                                                    "normal0", "offset", "depth")]
        if self.leapfrog:
            arrays += [a for pair in self.kept_pairs(state) for a in pair]
        if self._ell_valid and self.ell.shape[0] == state.n:
            arrays.append(self.ell)
        return [a for a in arrays if a is not None]

    def _reorder_buffers(self, state: State) -> list:
        """(array, its buffer) for every array of ``_reorder_carried``: one buffer per (dtype, shape), kept between
        reorderings with the grid's sort buffers (allocated outside a capture, at fixed addresses for the graph)."""
        old, bufs, pairs = self.reorder_buffers, {}, []
        for a in self._reorder_carried(state):
            key = (a.dtype, a.shape)
            if key not in bufs:
                bufs[key] = old[key] if key in old else wp.empty_like(a)
            pairs.append((a, bufs[key]))
        self.reorder_buffers = bufs
        self.grid.ensure_sort(state.n)
        return pairs

    def _reorder_body(self, state: State):
        """``reorder``'s launches (captured or eager): each carried array gathered in cell order into its
        buffer and copied back."""
        pairs = self._reorder_buffers(state)
        order = self.grid.cell_order(state.x)
        for a, tmp in pairs:
            wp.launch(self.k.gather, state.n, [order, a, tmp], device=self.model.device)
            wp.copy(a, tmp)

    def stable_dt(self, state: State) -> float:
        """Evaluate the right-hand side at ``state`` and return its CFL step [s] (no state change)."""
        self.rhs(state)
        return min(float(self.dt_min.numpy()[0]), self.config.dt_max)

    def step(self, state: State, dt_limit: float = math.inf) -> float:
        """Advance ``state`` in place by one Heun step of at most ``dt_limit`` [s]; returns the dt taken.
        The same device launches as ``step_many`` (plain launches: one step gains nothing from a graph) plus one
        read-back of the control block."""
        res = self.step_many(state, 1, t=0.0, t_limit=dt_limit, graph=False)
        if res.halt == HALT_DT:
            raise NonFiniteError(f"time step is not positive and finite: dt = {res.dt!r}")
        if res.halt == HALT_NONFINITE and res.steps == 0:
            raise NonFiniteError("particle sizes became non-finite within the step (the step was undone)")
        return res.dt

    def check_finite(self, state: State, step: int, time: float):
        """Raise NonFiniteError naming step, time and the original particle index if any field is bad."""
        self.first_bad.fill_(state.n)
        wp.launch(self.k.find_nonfinite, state.n, self._check_args(state),
                  device=self.model.device)
        k = int(self.first_bad.numpy()[0])
        if k < state.n:
            raise self.nonfinite_error(state, step, time, k)

    def _check_args(self, state: State) -> list:
        """Arguments of ``find_nonfinite`` for ``state``."""
        return [state.x, state.v, state.rho, state.E, state.p, self.model.table, state.mat, self.guard_lo,
                self.guard_hi, self.guard_v2, self.first_bad]

    def nonfinite_error(self, state: State, step: int, time: float, k: int) -> NonFiniteError:
        """The error for particle k (storage index) found bad at ``step``, t = ``time``: names its original
        index and its values (DomainExitError when they are finite and it is outside the guard box,
        RunawayError when it is inside and faster than the scene's speed limit)."""
        pid = int(state.pid.numpy()[k])
        vals = {name: getattr(state, name).numpy()[k].tolist() for name in ("x", "v", "rho", "E", "p")}
        x = np.asarray(vals["x"], dtype=np.float64)
        lo, hi = self.model.guard_box()
        finite = all(np.all(np.isfinite(np.asarray(vals[n], dtype=np.float64))) for n in vals) and vals["rho"] > 0
        dim = self.model.features.dim
        where = (x + self.model.origin)[:dim].tolist()
        if finite and (np.any(x < lo) or np.any(x > hi)):
            box = [(float(a), float(b)) for a, b in zip((lo + self.model.origin)[:dim], (hi + self.model.origin)[:dim])]
            return DomainExitError(f"particle {pid} left the domain at step {step}, t = {time:.6e} s: x = {where} m "
                                   f"is outside {box} m (the box widened by domain.escape = {self.model.escape:g} "
                                   f"times its largest edge); v = {vals['v'][:dim]} m/s", step=step, time=time,
                                   particle=pid)
        speed = float(np.linalg.norm(np.asarray(vals["v"], dtype=np.float64)))
        if finite and speed > self.model.speed_limit:
            return RunawayError(f"particle {pid} moved at {speed:.6g} m/s at step {step}, t = {time:.6e} s, above the "
                                f"scene's speed_limit = {self.model.speed_limit:g} m/s: the run diverged; x = {where} m",
                                step=step, time=time, particle=pid)
        return NonFiniteError(f"non-finite or non-positive-density state at step {step}, t = {time:.6e} s, "
                              f"particle {pid}: {vals}", step=step, time=time, particle=pid)
