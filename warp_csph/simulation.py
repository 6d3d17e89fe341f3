"""``Simulation``: the Python API for scripted runs (build, run to a time or step count, read fields, write).

    sim = Simulation(scene, SolverConfig(precision="f64"), device="cpu")
    sim.run(t_end=0.2, callback=lambda s: print(s.t), every=50)
    rho = sim.field("rho")

Times in s, every field SI. A non-finite state stops the run with ``NonFiniteError`` (step, time,
particle; checked on the device after every step on CUDA, on the host every ``check_every`` steps on the
CPU); a step size collapsing below ``min_dt_fraction`` times the first step's stops it with
``DtCollapseError``. Frames written before are kept and the output file is closed; with checkpointing on
(``checkpoint_every``), the last good state is written as a frame and as a restart file first.
"""

import logging
import math
import time as _time
from pathlib import Path

import numpy as np
import warp as wp

from .config import SolverConfig
from .model import build_model
from .scene import Scene
from .passes import HALT_COLLAPSE, HALT_DT, HALT_NONFINITE
from .solver import NonFiniteError, ParticleSizeError, SolverCSPH

OUTPUT_FIELDS = ("v", "rho", "p", "e", "c", "D", "m", "mat", "pid")
#: Totals logged as per-frame field data (conservation monitor) and their drift relative to the start.
CONSERVED = ("mass", "momentum", "angular_momentum", "energy")

log = logging.getLogger(__name__)


class DtCollapseError(RuntimeError):
    """The stable step fell below ``min_dt_fraction`` times the first step's: the run cannot progress."""

    def __init__(self, message, step=None, time=None, dt=None, dt_first=None):
        super().__init__(message)
        self.step, self.time, self.dt, self.dt_first = step, time, dt, dt_first


class Simulation:
    """A scene with its model, state and solver on one device.

    Attributes: t [s], step_count, wall_s (seconds spent stepping), scene, config, model, state, solver.
    """

    def __init__(self, scene: Scene, config: SolverConfig | None = None, device=None):
        wp.init()
        self.scene = scene
        self.config = config or SolverConfig()
        self.device = wp.get_device(device)
        self.model, self.state, init = build_model(scene, self.config, self.device)
        self.solver = SolverCSPH(self.model, self.config)
        self.solver.initialize(self.state, init["p"], init["e"])
        self.t = 0.0
        self.step_count = 0
        self.wall_s = 0.0
        self._writer = None
        self._last_frame_t = None
        self.dt_first = None  # the first step's dt [s] (reference of the dt-collapse guard)
        self.next_frame = None  # frame schedule [s] kept across run() calls and checkpoints
        self.frame_interval = None
        self.run_t_end = None  # the t_end of the latest run() (a restart continues to it)
        self.totals0 = None  # totals at the start of the first run (conservation drift reference)
        self.last_checkpoint = None  # path of the latest checkpoint written by run()
        self.checkpoint_meta = None  # metadata of the checkpoint this simulation was loaded from

    @property
    def n_particles(self) -> int:
        return self.state.n

    def field(self, name: str) -> np.ndarray:
        """Field ``name`` as numpy, original particle order (see ``State.numpy``)."""
        return self.state.numpy(name)

    @property
    def centre(self) -> np.ndarray:
        """Centre of the domain box [m] (the reference point of the angular momentum)."""
        return 0.5 * (np.array(self.scene.domain.lo, dtype=np.float64) + np.array(self.scene.domain.hi, dtype=np.float64))

    def totals(self) -> dict:
        """Total mass [kg], momentum [kg m/s] (3-vector), angular momentum about the domain centre
        [kg m^2/s] (3-vector, sum of (r - centre) x m v with absolute positions) and energy [J]: float64
        sums on the host in original particle order, so reordering never changes them. On a periodic axis
        positions wrap, so the angular momentum there is a diagnostic, not a conserved quantity."""
        m = self.field("m").astype(np.float64)
        v = self.field("v").astype(np.float64)
        E = self.field("E").astype(np.float64)
        r = self.field("x").astype(np.float64) - self.centre
        mv = m[:, None] * v
        return {"mass": float(m.sum()), "momentum": mv.sum(axis=0), "angular_momentum": np.cross(r, mv).sum(axis=0),
                "energy": float((m * E).sum())}

    def conservation(self) -> dict:
        """Totals now, at the start and their drift: mass and energy relative, (now - start) / |start|;
        momentum and angular momentum as |now - start| / scale, scale = sqrt(2 M |E|) at the start (the
        momentum if all energy were kinetic) times, for the angular momentum, the start's mass-weighted rms
        distance from the domain centre."""
        self._start_totals()
        now = self.totals()
        t0 = self.totals0
        p_scale = math.sqrt(2.0 * abs(t0["mass"]) * abs(t0["energy"])) or 1.0
        r_scale = float(t0.get("r_rms", 0.0)) or 1.0

        def rel(a, b):
            return (a - b) / abs(b) if b != 0.0 else a - b

        drift = {"mass": rel(now["mass"], t0["mass"]), "energy": rel(now["energy"], t0["energy"]),
                 "momentum": float(np.linalg.norm(np.asarray(now["momentum"]) - np.asarray(t0["momentum"]))) / p_scale,
                 "angular_momentum": float(np.linalg.norm(np.asarray(now["angular_momentum"])
                                                          - np.asarray(t0["angular_momentum"]))) / (p_scale * r_scale)}
        return {"t": self.t, "now": now, "start": t0, "drift": drift}

    def _start_totals(self):
        if self.totals0 is None:
            t0 = self.totals()
            m = self.field("m").astype(np.float64)
            r = self.field("x").astype(np.float64) - self.centre
            t0["r_rms"] = float(np.sqrt((m * np.einsum("ij,ij->i", r, r)).sum() / m.sum()))
            self.totals0 = t0

    def open_output(self, path, attrs: dict | None = None):
        """Write frames to a temporal VTKHDF file at ``path`` (see io_vtkhdf)."""
        from .io_vtkhdf import VTKHDFWriter  # I/O is optional for pure compute scripts
        from .provenance import provenance

        meta = {"scene": self.scene.name, "params": self.scene.params, "config": self.config.to_dict(),
                "device": str(self.device), "warp": wp.__version__, "n_particles": self.n_particles}
        meta.update(provenance(self))
        meta.update(attrs or {})
        self._writer = VTKHDFWriter(path, attrs=meta, precision=np.float64 if self.config.precision == "f64" else np.float32)
        return self._writer

    def write_frame(self):
        """Append the current state to the open output file (OUTPUT_FIELDS and any further state array),
        with the conservation totals and their drift (``conservation()``) as per-frame field data."""
        self.solver.eval_eos(self.state)
        fields = {name: self.field(name) for name in OUTPUT_FIELDS}
        for name in self.state.array_names():  # arrays a scene adds (e.g. a solid's deviatoric stress 'S')
            if name not in fields and name not in ("x", "E"):
                fields[name] = self.field(name)
        if self.state.S is not None:  # what a reader of a solid run looks at first (ParaView, the viewer)
            for name in ("von_mises", "sigma_xx"):
                fields[name] = self.field(name)
        self._start_totals()
        c = self.conservation()
        fdata = {name: np.asarray(c["now"][name], dtype=np.float64) for name in CONSERVED}
        fdata.update({f"drift_{name}": np.float64(c["drift"][name]) for name in CONSERVED})
        self._writer.write_frame(self.t, self.field("x"), fields, field_data=fdata)
        self._last_frame_t = self.t

    def close_output(self):
        if self._writer is not None:
            self._writer.close()
            self._writer = None
            self._last_frame_t = None

    def _checkpoint_file(self, checkpoint_path) -> Path:
        text = str(checkpoint_path)
        return Path(text.format(step=self.step_count) if "{step" in text else text)

    def _emergency_file(self, checkpoint_path) -> Path:
        """``<out>.restart.h5`` beside the open output, else ``<checkpoint>.restart.h5``."""
        if self._writer is not None:
            return Path(str(self._writer.path) + ".restart.h5")
        p = self._checkpoint_file(checkpoint_path)
        return p.with_name((p.name[:-3] if p.name.endswith(".h5") else p.name) + ".restart.h5")

    def _abort(self, err, snapshot, checkpoint_path):
        """Before an error leaves run(): put back the last good state (if a snapshot holds it), write it as a
        frame and, with checkpointing on, as ``err.checkpoint``; close the output."""
        from .checkpoint import restore_snapshot, save_checkpoint

        err.checkpoint = None
        collapsed = isinstance(err, DtCollapseError)  # the current state is finite: it is the last good one
        good = collapsed or (snapshot is not None and snapshot.valid)
        try:
            if good and not collapsed:
                restore_snapshot(self, snapshot)
            if good and self._writer is not None and self._last_frame_t != self.t:
                self.write_frame()
            if good and checkpoint_path is not None:
                err.checkpoint = save_checkpoint(self, self._emergency_file(checkpoint_path))
                log.warning("last good state (step %d, t = %.6e s) written to %s", self.step_count, self.t, err.checkpoint)
        except Exception as exc:  # never hide the run's own error behind an I/O one
            log.error("could not write the last good frame / checkpoint: %s", exc)
        finally:
            self.close_output()

    def run(self, t_end: float | None = None, steps: int | None = None, callback=None, every: int = 1,
            output_interval: float | None = None, progress: bool = False, land_on_frames: bool = False,
            checkpoint_every: int | None = None, checkpoint_path=None, min_dt_fraction: float = 1e-6,
            check_every: int = 10, fast: bool | None = None) -> "Simulation":
        """Advance to time ``t_end`` [s] (default: the scene's end time) or by ``steps`` steps.

        ``callback(sim)`` runs every ``every`` steps; with an output file open, a frame is written at
        t = 0 and every ``output_interval`` [s] (steps are shortened to land on frame times; with
        ``land_on_frames`` they are even when no output is open, so that a restarted run without output
        takes the steps of one that wrote frames). The frame schedule continues across run() calls and
        checkpoints while the interval stays the same.

        ``checkpoint_every`` N with ``checkpoint_path``: write a checkpoint (``checkpoint.save_checkpoint``)
        every N steps (0: never) and at the end; ``{step}`` in the path is replaced by the step count. While it is on,
        the last checked state is kept on the device, so that a ``NonFiniteError`` leaves the last good
        state (the one before the step that went bad: the steps since the check are taken again one at a
        time to find it) as a frame and as ``<out>.restart.h5`` (beside the output; else
        ``<checkpoint>.restart.h5``).

        ``min_dt_fraction``: a step size (not shortened by t_end or a frame time) below this fraction of the
        first step's raises ``DtCollapseError`` after writing the state as a frame and, with checkpointing
        on, a restart file (0 disables the guard).

        ``check_every`` N: the host looks at the run every N steps (and at every frame, callback, checkpoint
        and the end). ``fast`` (default: on CUDA): batches of up to N steps are launched with no host
        synchronisation (``SolverCSPH.step_many``: time, frame/end limits, the non-finite check of every step
        and the dt guards on the device, one captured graph per step), one read-back per batch. Otherwise each
        step is ``SolverCSPH.step`` (one read-back of dt) and the non-finite check runs every N steps.
        """
        if t_end is None and steps is None:
            t_end = self.scene.end_time
        if t_end is not None and not (math.isfinite(t_end) and t_end >= self.t):
            raise ValueError(f"t_end must be finite and >= the current time {self.t!r}, got {t_end!r}")
        if steps is not None and (not isinstance(steps, int) or steps < 0):
            raise ValueError(f"steps must be an integer >= 0, got {steps!r}")
        if output_interval is not None and not (output_interval > 0.0):
            raise ValueError(f"output_interval must be > 0, got {output_interval!r}")
        if every < 1:
            raise ValueError(f"every must be >= 1, got {every!r}")
        if checkpoint_every is not None:
            if isinstance(checkpoint_every, bool) or not isinstance(checkpoint_every, int) or checkpoint_every < 0:
                raise ValueError(f"checkpoint_every must be an integer >= 0 (0: only at the end), got {checkpoint_every!r}")
            if checkpoint_path is None:
                raise ValueError("checkpoint_every needs checkpoint_path")
        if not (isinstance(min_dt_fraction, int | float) and 0.0 <= min_dt_fraction < 1.0):
            raise ValueError(f"min_dt_fraction must be in [0, 1), got {min_dt_fraction!r}")
        if isinstance(check_every, bool) or not isinstance(check_every, int) or check_every < 1:
            raise ValueError(f"check_every must be an integer >= 1, got {check_every!r}")
        fast = self.device.is_cuda if fast is None else bool(fast)
        checkpointing = checkpoint_every is not None
        if t_end is not None:
            self.run_t_end = float(t_end)
        self._start_totals()
        bar = None
        if progress:
            from tqdm import tqdm

            bar = tqdm(total=t_end if t_end is not None else steps, unit="s" if t_end is not None else "step",
                       bar_format="{l_bar}{bar}| {n:.3g}/{total:.3g} [{elapsed}<{remaining}]")
        next_frame = None
        if output_interval is not None and (self._writer is not None or land_on_frames):
            if (self.next_frame is not None and self.frame_interval == output_interval
                    and self.next_frame >= self.t * (1.0 - 1e-12)):
                next_frame = self.next_frame
            else:
                next_frame = self.t + output_interval
        self.next_frame, self.frame_interval = next_frame, (output_interval if next_frame is not None else None)
        if self._writer is not None and self._writer.n_frames == 0:
            self.write_frame()
        target_steps = self.step_count + steps if steps is not None else None
        snapshot = None
        if checkpointing:
            from .checkpoint import Snapshot, save_checkpoint

            snapshot = Snapshot()
        saved_step = None
        if snapshot is not None:
            snapshot.take(self)  # the run starts from a checked state (initialize / the previous run)
        try:
            while True:
                if t_end is not None and self.t >= t_end * (1.0 - 1e-14):
                    break
                if target_steps is not None and self.step_count >= target_steps:
                    break
                # steps until the host has to look: the next check, callback, checkpoint or the step target
                n = check_every
                if target_steps is not None:
                    n = min(n, target_steps - self.step_count)
                if callback is not None:
                    n = min(n, every - self.step_count % every)
                if checkpointing and checkpoint_every:
                    n = min(n, checkpoint_every - self.step_count % checkpoint_every)
                start = _time.perf_counter()
                try:
                    if fast:
                        collapsed = self._advance_device(n, t_end, next_frame, min_dt_fraction, bar)
                    else:
                        collapsed = self._advance_host(n, t_end, next_frame, min_dt_fraction, bar)
                        self.solver.check_finite(self.state, self.step_count, self.t)
                except NonFiniteError as err:
                    self.wall_s += _time.perf_counter() - start
                    if snapshot is not None and snapshot.valid:
                        self._locate(err, snapshot, t_end, next_frame)
                    raise
                self.wall_s += _time.perf_counter() - start
                if next_frame is not None and self.t >= next_frame * (1.0 - 1e-12):
                    if self._writer is not None:
                        self.write_frame()
                    next_frame += output_interval
                    self.next_frame = next_frame
                if collapsed is not None:
                    dt = collapsed
                    raise DtCollapseError(
                        f"time step collapsed at step {self.step_count}, t = {self.t:.6e} s: dt = {dt:.3e} s is below "
                        f"min_dt_fraction = {min_dt_fraction:g} x the first step's dt = {self.dt_first:.3e} s",
                        step=self.step_count, time=self.t, dt=dt, dt_first=self.dt_first)
                if checkpointing and checkpoint_every and self.step_count % checkpoint_every == 0:
                    self.last_checkpoint = save_checkpoint(self, self._checkpoint_file(checkpoint_path))
                    saved_step = self.step_count
                if callback is not None and self.step_count % every == 0:
                    self.solver.eval_eos(self.state)
                    callback(self)
                    self.solver.invalidate()  # the callback may have changed the state
                if snapshot is not None:
                    snapshot.take(self)
        except (NonFiniteError, DtCollapseError) as err:
            self._abort(err, snapshot, checkpoint_path if checkpointing else None)
            raise
        finally:
            if bar is not None:
                bar.close()
        self.solver.eval_eos(self.state)
        if checkpointing and saved_step != self.step_count:
            self.last_checkpoint = save_checkpoint(self, self._checkpoint_file(checkpoint_path))
        return self

    @staticmethod
    def _limit(t, t_end, next_frame) -> float:
        """The most the next step may take [s]: to t_end and to the next frame time."""
        limit = math.inf
        if t_end is not None:
            limit = t_end - t
        if next_frame is not None:
            limit = min(limit, next_frame - t)
        return limit

    def _advance_host(self, n, t_end, next_frame, min_dt_fraction, bar):
        """Up to n steps of ``SolverCSPH.step``, stopping at a frame time or t_end; returns the dt of a
        collapsed step (below ``min_dt_fraction`` x the first step's, not shortened by a limit) or None."""
        for _ in range(n):
            limit = self._limit(self.t, t_end, next_frame)
            try:
                dt = self.solver.step(self.state, dt_limit=limit)
            except ParticleSizeError as err:
                raise self._size_error(err) from err
            self.t += dt
            self.step_count += 1
            if self.dt_first is None:
                self.dt_first = dt
            if bar is not None:
                bar.update(dt if t_end is not None else 1)
            if min_dt_fraction > 0.0 and dt < min_dt_fraction * self.dt_first and dt < limit:
                return dt
            if next_frame is not None and self.t >= next_frame * (1.0 - 1e-12):
                break
            if t_end is not None and self.t >= t_end * (1.0 - 1e-14):
                break
        return None

    def _advance_device(self, n, t_end, next_frame, min_dt_fraction, bar):
        """Up to n steps in one ``SolverCSPH.step_many`` batch (time, the frame/end limits, the non-finite
        check and the dt guards on the device); same return value as ``_advance_host``."""
        stop = math.inf
        if next_frame is not None:
            stop = next_frame * (1.0 - 1e-12)
        if t_end is not None:
            stop = min(stop, t_end * (1.0 - 1e-14))
        t_limit = min(t_end if t_end is not None else math.inf, next_frame if next_frame is not None else math.inf)
        t0 = self.t
        try:
            res = self.solver.step_many(self.state, n, t=self.t, t_limit=t_limit, t_stop=stop, dt_first=self.dt_first,
                                        min_dt_fraction=min_dt_fraction, check_every=n)
        except ParticleSizeError as err:
            self.step_count += err.steps_done
            self.t = err.time
            raise self._size_error(err) from err
        self.step_count += res.steps
        self.t = res.t
        if self.dt_first is None and res.dt_first is not None:
            self.dt_first = res.dt_first
        if bar is not None:
            bar.update(self.t - t0 if t_end is not None else res.steps)
        if res.halt == HALT_NONFINITE:
            if res.bad < 0:
                err = NonFiniteError(f"particle sizes became non-finite within step {self.step_count + 1} "
                                     f"(t = {self.t:.6e} s; the step was undone)", step=self.step_count + 1, time=self.t)
                err.state_good = True  # the step was undone: the state is the last good one
                raise err
            raise self.solver.nonfinite_error(self.state, self.step_count, self.t, res.bad)
        if res.halt == HALT_DT:
            err = NonFiniteError(f"time step is not positive and finite: dt = {res.dt!r}", step=self.step_count + 1,
                                 time=self.t)
            err.state_good = True  # the device checked the state after every step taken
            raise err
        if res.halt == HALT_COLLAPSE:
            return res.dt
        return None

    def _size_error(self, err: ParticleSizeError) -> ParticleSizeError:
        """The solver's ParticleSizeError with the step and time of this run (the state, finite, is the one
        before that step: the last good state)."""
        out = ParticleSizeError(f"{err}: step {self.step_count + 1} could not be taken, t = {self.t:.6e} s (the run "
                                f"went unstable; the state kept, the one before that step, is finite)",
                                step=self.step_count + 1, time=self.t, particle=err.particle)
        out.state_good = True
        return out

    def _locate(self, err, snapshot, t_end, next_frame):
        """After a failed check: put back ``snapshot`` (the last checked state) and take the steps since
        again one at a time, checking each, so that the error names the step that went bad and the
        snapshot holds the state before it (raises that error; returns if the failure does not recur)."""
        from .checkpoint import restore_snapshot

        if getattr(err, "state_good", False):
            snapshot.take(self)
            return
        target = err.step if err.step is not None else self.step_count + 1
        restore_snapshot(self, snapshot)
        while self.step_count < target:
            snapshot.take(self)
            dt = self.solver.step(self.state, dt_limit=self._limit(self.t, t_end, next_frame))
            self.t += dt
            self.step_count += 1
            if self.dt_first is None:
                self.dt_first = dt
            self.solver.check_finite(self.state, self.step_count, self.t)

    @property
    def mean_neighbors(self) -> float:
        """Mean number of neighbours per particle within the pair support, from the last step."""
        return self.solver.last_pairs / max(self.n_particles, 1)
