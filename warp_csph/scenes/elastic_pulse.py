"""Sound pulses in elastic aluminium (method.md §8 'sound wave in elastic aluminium').

A periodic 1D bar (uniaxial strain) of length ``length`` starts at rest density and zero stress with a
Gaussian velocity pulse u0(x) = A exp(-(x - x0)^2 / (2 w^2)). In linear elasticity it splits into two
pulses of amplitude A/2 running at the longitudinal speed C^l = sqrt(c0^2 + 4 G / (3 rho0)) (bulk and
shear stiffness together: u(x, t) = [u0(x - C^l t) + u0(x + C^l t)] / 2). The run ends when each pulse
has travelled ``travel`` bar lengths (default 1/4, so the two pulses are half a bar apart).

mode = 'shear' runs the transverse counterpart on a 2D strip (``ny`` rows, periodic in x and y): a
pulse of v_y splits into two shear pulses at C^t = sqrt(G / rho0), carried by S_xy alone; it is the
case that tells the transverse contact impedance of M13 (rho C^l as the talk writes, or rho C^t) apart.

Errors: amplitude loss 1 - max u / (A/2) of the right-running pulse, its phase error (centroid
position minus the exact one, divided by the travel distance), and the L1 velocity error relative to A/2.
A = 1 m/s gives a strain of 1.5e-4: nonlinear steepening (Hugoniot slope s = 1.34) shifts the pulse by
less than 1e-4 of its travel.
"""

from dataclasses import dataclass

import numpy as np

from .. import exact_elastoplastic, validation
from ..materials import load_material
from ..scene import Domain, ParticleSet, Scene
from . import SceneEntry, register


@dataclass
class ElasticPulseParams:
    """n particles in the bar; length [m]; width w [m] (Gaussian standard deviation); amplitude A [m/s];
    travel: distance each pulse runs, in bar lengths (t_end = travel length / C);
    mode: 'longitudinal' (1D, C = C^l) or 'shear' (2D strip of ny rows, C = C^t)."""

    n: int = 400
    length: float = 0.1
    width: float = 0.004
    amplitude: float = 1.0
    travel: float = 0.25
    mode: str = "longitudinal"
    ny: int = 8

    def __post_init__(self):
        validation.positive("elastic_pulse", self, "length", "width", "amplitude")
        validation.interval("elastic_pulse", self, "travel", 0.0, 0.4, "(]", why="bar lengths; the pulses must not meet")
        validation.count("elastic_pulse", self, "n", 16)
        validation.count("elastic_pulse", self, "ny", 6, "three kernel supports across the strip")
        validation.choice("elastic_pulse", self, "mode", ("longitudinal", "shear"))
        if self.width > 0.1 * self.length:
            raise ValueError(f"elastic_pulse.width must be <= length / 10 = {0.1 * self.length!r} m "
                             f"(the pulse must fit the bar), got {self.width!r}")


def material():
    return load_material("aluminium", yield_stress=None)


def speed(mode: str = "longitudinal") -> float:
    """Longitudinal C^l or shear C^t = sqrt(G / rho0) sound speed [m/s] of the elastic aluminium."""
    m = material()
    if mode == "shear":
        return float(np.sqrt(m.shear_g / m.rho0))
    return exact_elastoplastic.elastic_wave_speed(m.rho0, m.c0, m.shear_g)


def _pulse(x, center, p):
    d = (x - center + 0.5 * p.length) % p.length - 0.5 * p.length
    return p.amplitude * np.exp(-0.5 * (d / p.width) ** 2)


def x0(p: ElasticPulseParams) -> float:
    return 0.25 * p.length


def exact_u(x, t, p: ElasticPulseParams):
    """Linear-elastic solution of the pulsed velocity component (u, or v_y for 'shear') [m/s]."""
    c = speed(p.mode)
    return 0.5 * (_pulse(x, x0(p) + c * t, p) + _pulse(x, x0(p) - c * t, p))


def build(p: ElasticPulseParams) -> Scene:
    m = material()
    dx = p.length / p.n
    xs = (np.arange(p.n) + 0.5) * dx
    if p.mode == "longitudinal":
        x, v, dim = xs[:, None], _pulse(xs, x0(p), p)[:, None], 1
        domain = Domain(lo=(0.0,), hi=(p.length,), periodic=(True,))
    else:
        ys = (np.arange(p.ny) + 0.5) * dx
        x = np.stack(np.meshgrid(xs, ys, indexing="ij"), -1).reshape(-1, 2)
        v = np.zeros_like(x)
        v[:, 1] = _pulse(x[:, 0], x0(p), p)
        dim = 2
        domain = Domain(lo=(0.0, 0.0), hi=(p.length, p.ny * dx), periodic=(True, True))
    scene = Scene(name="elastic_pulse", dim=dim, domain=domain, materials={"aluminium": m},
                  end_time=p.travel * p.length / speed(p.mode), params=vars(p).copy())
    return scene.add(ParticleSet("aluminium", x=x, v=v, rho=m.rho0, m=m.rho0 * dx**dim, e=0.0))


def _component(sim, p):
    return sim.field("u") if p.mode == "longitudinal" else sim.field("vy")


def errors(sim, p: ElasticPulseParams) -> dict:
    x = sim.field("x")[:, 0] % p.length
    u = _component(sim, p)
    c = speed(p.mode)
    center = (x0(p) + c * sim.t) % p.length
    d = (x - center + 0.5 * p.length) % p.length - 0.5 * p.length
    window = np.abs(d) < 0.2 * p.length  # the right-running pulse only (the other is 0.5 length away)
    half = 0.5 * p.amplitude
    shift = np.sum(d[window] * u[window]) / np.sum(u[window])
    return {"amplitude_loss": float(1.0 - u[window].max() / half),
            "phase_err": float(shift / (p.travel * p.length)),
            "u_L1": float(np.mean(np.abs(u - exact_u(x, sim.t, p))) / half)}


def check(sim, p: ElasticPulseParams) -> None:
    """Smoke check: the pulse neither grows nor disappears, and the bar stays elastic."""
    e = errors(sim, p)
    assert -0.05 < e["amplitude_loss"] < 0.9, e


def profiles(sim, p: ElasticPulseParams) -> dict:
    """The pulsed velocity component along the bar against the linear-elastic solution (plots)."""
    x = sim.field("x")[:, 0] % p.length
    o = np.argsort(x)
    xs = np.linspace(0.0, p.length, 4001)
    return {"u": (x[o], _component(sim, p)[o], xs, exact_u(xs, sim.t, p))}


register(SceneEntry("elastic_pulse", ElasticPulseParams, build, errors, check,
                    "longitudinal sound pulse in elastic aluminium (amplitude loss and phase error vs C^l)", profiles))
