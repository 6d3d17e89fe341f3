"""Smooth acoustic wave in a periodic 1D tube: order of accuracy (method.md §5, issue 3).

An ideal gas (gamma 1.4, rho0 = 1 kg/m^3, c0 = 1 m/s) carries a right-running sound wave of relative
amplitude A: rho = rho0 (1 + A sin 2πx/L), u = c0 A sin, p = p0 + c0^2 rho0 A sin. In linear acoustics
it translates at c0 unchanged; the error norm is the L1 density error relative to the amplitude,
after ``periods`` periods. A = 1e-4 keeps nonlinear steepening (O(A^2)) below the discretisation error.
"""

from dataclasses import dataclass

import numpy as np

from ..materials import ideal_gas
from ..scene import Domain, ParticleSet, Scene
from . import SceneEntry, register

GAMMA = 1.4


@dataclass
class AcousticWaveParams:
    """n particles in the tube of length L = 1 m; amplitude A; periods (t_end = periods L / c0)."""

    n: int = 64
    amplitude: float = 1e-4
    periods: float = 1.0

    def __post_init__(self):
        if self.n < 8:
            raise ValueError(f"acoustic_wave.n must be >= 8, got {self.n!r}")
        if not (0.0 < self.amplitude < 0.1):
            raise ValueError(f"acoustic_wave.amplitude must be in (0, 0.1), got {self.amplitude!r}")
        if not (self.periods > 0.0 and np.isfinite(self.periods)):
            raise ValueError(f"acoustic_wave.periods must be finite and > 0, got {self.periods!r}")


P0 = 1.0 / GAMMA  # Pa: c0 = sqrt(gamma p0 / rho0) = 1 m/s


def _profile(x, t, a):
    s = a * np.sin(2.0 * np.pi * (x - t))
    return 1.0 + s, s, P0 + s


def build(p: AcousticWaveParams) -> Scene:
    dx = 1.0 / p.n
    x = (np.arange(p.n) + 0.5) * dx
    rho, u, pres = _profile(x, 0.0, p.amplitude)
    scene = Scene(name="acoustic_wave", dim=1, domain=Domain(lo=(0.0,), hi=(1.0,), periodic=(True,)),
                  materials={"gas": ideal_gas(GAMMA)}, end_time=p.periods, params=vars(p).copy())
    return scene.add(ParticleSet("gas", x=x, v=u, rho=rho, p=pres, m=rho * dx))


def errors(sim, p: AcousticWaveParams) -> dict:
    """L1 of (rho - exact) / A and of (u - exact) / A, averaged over the tube."""
    x = sim.field("x")[:, 0]
    rho, u, _ = _profile(x, sim.t, p.amplitude)
    return {"rho_L1": float(np.mean(np.abs(sim.field("rho") - rho)) / p.amplitude),
            "u_L1": float(np.mean(np.abs(sim.field("u") - u)) / p.amplitude)}


def check(sim, p: AcousticWaveParams) -> None:
    """The wave keeps its amplitude within 50 % (it neither blows up nor vanishes)."""
    amp = 0.5 * (sim.field("rho").max() - sim.field("rho").min())
    assert 0.5 * p.amplitude < amp < 1.5 * p.amplitude, amp


register(SceneEntry("acoustic_wave", AcousticWaveParams, build, errors, check,
                    "1D periodic sound wave (order of accuracy)"))
