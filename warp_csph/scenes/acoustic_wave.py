"""Smooth acoustic wave in a periodic 1D tube: order of accuracy (method.md §5, issue 3).

An ideal gas (gamma 1.4, rho0 = 1 kg/m^3, c0 = 1 m/s) carries a right-running sound wave of relative
amplitude A: rho = rho0 (1 + A sin 2πx/L), u = c0 A sin, p = p0 + c0^2 rho0 A sin. With dim = 2 the
wave runs along the diagonal of a periodic unit square, phase 2π (x + y) / L, wavelength L / sqrt 2,
on an n x n lattice (a genuinely two-dimensional test of the pair sums). In linear acoustics
it translates at c0 unchanged; the error norm is the L1 density error relative to the amplitude,
after ``periods`` periods. A = 1e-4 keeps nonlinear steepening (O(A^2)) below the discretisation error.
"""

from dataclasses import dataclass

import numpy as np

from .. import validation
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
    dim: int = 1

    def __post_init__(self):
        validation.choice("acoustic_wave", self, "dim", (1, 2))
        validation.count("acoustic_wave", self, "n", 8)
        validation.interval("acoustic_wave", self, "amplitude", 0.0, 0.1, "()")
        validation.positive("acoustic_wave", self, "periods")


P0 = 1.0 / GAMMA  # Pa: c0 = sqrt(gamma p0 / rho0) = 1 m/s


def _phase(x, t, dim):
    """Phase of the wave at positions x [m] (shape [n, 3]) and time t [s]; returns (phase, unit direction)."""
    if dim == 1:
        return 2.0 * np.pi * (x[:, 0] - t), np.array([1.0, 0.0, 0.0])
    # along the diagonal: wavelength 1/sqrt(2), so one period takes 1/sqrt(2) s
    return 2.0 * np.pi * (x[:, 0] + x[:, 1] - np.sqrt(2.0) * t), np.array([1.0, 1.0, 0.0]) / np.sqrt(2.0)


def _profile(x, t, a, dim=1):
    phase, direction = _phase(np.atleast_2d(x) if np.ndim(x) == 2 else np.stack([x, 0 * x, 0 * x], 1), t, dim)
    s = a * np.sin(phase)
    return 1.0 + s, s[:, None] * direction[None, :], P0 + s


def build(p: AcousticWaveParams) -> Scene:
    dx = 1.0 / p.n
    axis = (np.arange(p.n) + 0.5) * dx
    if p.dim == 1:
        x = axis[:, None]
    else:
        x = np.stack(np.meshgrid(axis, axis, indexing="ij"), -1).reshape(-1, 2)
    x3 = np.zeros((x.shape[0], 3))
    x3[:, : p.dim] = x
    rho, u, pres = _profile(x3, 0.0, p.amplitude, p.dim)
    period = 1.0 if p.dim == 1 else 1.0 / np.sqrt(2.0)
    scene = Scene(name="acoustic_wave", dim=p.dim, domain=Domain(lo=(0.0,) * p.dim, hi=(1.0,) * p.dim, periodic=(True,) * p.dim),
                  materials={"gas": ideal_gas(GAMMA)}, end_time=p.periods * period, params=vars(p).copy())
    return scene.add(ParticleSet("gas", x=x, v=u[:, : p.dim], rho=rho, p=pres, m=rho * dx**p.dim))


def errors(sim, p: AcousticWaveParams) -> dict:
    """L1 of (rho - exact) / A and of (u - exact) / A, averaged over the tube."""
    rho, u, _ = _profile(sim.field("x"), sim.t, p.amplitude, p.dim)
    return {"rho_L1": float(np.mean(np.abs(sim.field("rho") - rho)) / p.amplitude),
            "u_L1": float(np.mean(np.abs(sim.field("v") - u).sum(axis=1)) / p.amplitude)}


def check(sim, p: AcousticWaveParams) -> None:
    """The wave keeps its amplitude within 50 % (it neither blows up nor vanishes)."""
    amp = 0.5 * (sim.field("rho").max() - sim.field("rho").min())
    assert 0.5 * p.amplitude < amp < 1.5 * p.amplitude, amp


register(SceneEntry("acoustic_wave", AcousticWaveParams, build, errors, check,
                    "1D periodic sound wave (order of accuracy)"))
