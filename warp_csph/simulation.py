"""``Simulation``: the Python API for scripted runs (build, run to a time or step count, read fields, write).

    sim = Simulation(scene, SolverConfig(precision="f64"), device="cpu")
    sim.run(t_end=0.2, callback=lambda s: print(s.t), every=50)
    rho = sim.field("rho")

Times in s, every field SI. A non-finite state stops the run with ``NonFiniteError`` (step, time,
particle); frames written before are kept and the output file is closed.
"""

import math
import time as _time

import numpy as np
import warp as wp

from .config import SolverConfig
from .model import build_model
from .scene import Scene
from .solver import NonFiniteError, SolverCSPH

OUTPUT_FIELDS = ("v", "rho", "p", "e", "c", "D", "m", "mat", "pid")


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

    @property
    def n_particles(self) -> int:
        return self.state.n

    def field(self, name: str) -> np.ndarray:
        """Field ``name`` as numpy, original particle order (see ``State.numpy``)."""
        return self.state.numpy(name)

    def totals(self) -> dict:
        """Total mass [kg], momentum [kg m/s] (3-vector) and energy [J]: float64 sums on the host in original
        particle order, so reordering never changes them."""
        m = self.field("m").astype(np.float64)
        v = self.field("v").astype(np.float64)
        E = self.field("E").astype(np.float64)
        return {"mass": float(m.sum()), "momentum": (m[:, None] * v).sum(axis=0), "energy": float((m * E).sum())}

    def open_output(self, path, attrs: dict | None = None):
        """Write frames to a temporal VTKHDF file at ``path`` (see io_vtkhdf)."""
        from .io_vtkhdf import VTKHDFWriter  # I/O is optional for pure compute scripts

        meta = {"scene": self.scene.name, "params": self.scene.params, "config": self.config.to_dict(),
                "device": str(self.device), "warp": wp.__version__, "n_particles": self.n_particles}
        meta.update(attrs or {})
        self._writer = VTKHDFWriter(path, attrs=meta, precision=np.float64 if self.config.precision == "f64" else np.float32)
        return self._writer

    def write_frame(self):
        """Append the current state to the open output file."""
        self.solver.eval_eos(self.state)
        fields = {name: self.field(name) for name in OUTPUT_FIELDS}
        self._writer.write_frame(self.t, self.field("x"), fields)

    def close_output(self):
        if self._writer is not None:
            self._writer.close()
            self._writer = None

    def run(self, t_end: float | None = None, steps: int | None = None, callback=None, every: int = 1,
            output_interval: float | None = None, progress: bool = False) -> "Simulation":
        """Advance to time ``t_end`` [s] (default: the scene's end time) or by ``steps`` steps.

        ``callback(sim)`` runs every ``every`` steps; with an output file open, a frame is written at
        t = 0 and every ``output_interval`` [s] (steps are shortened to land on frame times).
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
        bar = None
        if progress:
            from tqdm import tqdm

            bar = tqdm(total=t_end if t_end is not None else steps, unit="s" if t_end is not None else "step",
                       bar_format="{l_bar}{bar}| {n:.3g}/{total:.3g} [{elapsed}<{remaining}]")
        next_frame = None
        if self._writer is not None:
            if output_interval is not None:
                next_frame = self.t + output_interval
            if self._writer.n_frames == 0:
                self.write_frame()
        target_steps = self.step_count + steps if steps is not None else None
        try:
            while True:
                if t_end is not None and self.t >= t_end * (1.0 - 1e-14):
                    break
                if target_steps is not None and self.step_count >= target_steps:
                    break
                limit = math.inf
                if t_end is not None:
                    limit = t_end - self.t
                if next_frame is not None:
                    limit = min(limit, next_frame - self.t)
                start = _time.perf_counter()
                dt = self.solver.step(self.state, dt_limit=limit)
                self.t += dt
                self.step_count += 1
                self.solver.check_finite(self.state, self.step_count, self.t)
                self.wall_s += _time.perf_counter() - start
                if bar is not None:
                    bar.update(dt if t_end is not None else 1)
                if next_frame is not None and self.t >= next_frame * (1.0 - 1e-12):
                    self.write_frame()
                    next_frame += output_interval
                if callback is not None and self.step_count % every == 0:
                    self.solver.eval_eos(self.state)
                    callback(self)
        except NonFiniteError:
            self.close_output()
            raise
        finally:
            if bar is not None:
                bar.close()
        self.solver.eval_eos(self.state)
        return self

    @property
    def mean_neighbors(self) -> float:
        """Mean number of neighbours per particle within the pair support, from the last step."""
        return self.solver.last_pairs / max(self.n_particles, 1)
