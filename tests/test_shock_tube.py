"""Sod's shock tube against the exact Riemann solution (method.md §8; shared/references.md)."""

import numpy as np
import pytest

from warp_csph import Simulation, SolverConfig, exact_riemann, scenes

ENTRY = scenes.get("shock_tube")


def _run(**kw):
    """Sod with M3–M7 exactly as the method writes them (no moment correction) unless told otherwise."""
    cont = kw.pop("continuity", "contact")
    mc = kw.pop("moment_correction", False)
    p = ENTRY.params(**kw)
    sim = Simulation(ENTRY.build(p), SolverConfig(continuity=cont, moment_correction=mc), device="cpu")
    sim.run()
    return sim, p, ENTRY.errors(sim, p)


def test_sod_400_first_order_csph_density_l1():
    # Given Sod (gamma 1.4), 400 equally spaced particles in [0, 1], first-order CSPH exactly as M3–M7
    # When it runs to t = 0.2
    sim, p, err = _run(n=400, setup="equal_spacing")
    # Then the density L1 error meets the 3e-2 (measured 2.6e-2; docs/verification.md)
    assert sim.t == pytest.approx(0.2, rel=1e-12)
    assert err["rho_L1"] <= 3e-2
    # and the error falls with resolution (slowly: 3.0e-2 at 200, 2.6e-2 at 400; docs/verification.md)
    _, _, err200 = _run(n=200, setup="equal_spacing")
    assert err200["rho_L1"] > 1.05 * err["rho_L1"]


def test_sod_pair_average_continuity_has_less_density_diffusion():
    # Given the pair-average velocity in the continuity equation instead of U*^R (M3)
    _, _, avg = _run(n=400, continuity="average")
    _, _, contact = _run(n=400, continuity="contact")
    # Then the density L1 error is less than 0.6 of the contact variant's (measured 1.27e-2 vs 3.02e-2,
    # equal-mass setup): U* in M3 acts as a density diffusion (shared/references.md)
    assert avg["rho_L1"] < 0.6 * contact["rho_L1"]


def test_sod_rarefaction_and_shock_position():
    # Given Sod at 400 equal-mass particles with the pair-average continuity (no density diffusion)
    sim, p, err = _run(n=400, continuity="average")
    x, rho, u = sim.field("x")[:, 0], sim.field("rho"), sim.field("u")
    # Then inside the rarefaction fan, a smooth region, the density is the exact one within 2 %
    # (measured 1.5 %, largest next to the fan head, whose corner the kernel rounds off)
    fan = (x > 0.30) & (x < 0.45)
    ex = exact_riemann.sample(x[fan], sim.t, p.x0, p.left, p.right, p.gamma)
    assert np.max(np.abs(rho[fan] / ex[0] - 1.0)) < 0.02
    # and the shock sits at the exact 0.85043 within 2 spacings of the right state (8/900 each),
    # measured where the velocity, left to right, first falls below u*/2
    order = np.argsort(x)
    xs, us = x[order], u[order]
    right = xs > 0.75
    shock_x = xs[right][np.argmax(us[right] < 0.5 * 0.927453)]
    assert abs(shock_x - 0.85043) < 2 * (8.0 / 900)


def test_sod_moment_correction_removes_most_of_the_error():
    # Given the default solver (kernel-moment correction of the pair weights, symmetric, conservative)
    _, _, plain = _run(n=396)
    _, _, corrected = _run(n=396, moment_correction=True)
    # Then first-order CSPH's density L1 drops from 3.02e-2 to 1.11e-2 (measured), below 0.5x
    assert corrected["rho_L1"] < 0.5 * plain["rho_L1"]


def test_colliding_streams_shocked_density_with_moment_correction():
    # Given two colliding streams (u = +-1, rho = p = 1): two shocks, no contact discontinuity,
    # first-order CSPH with the pair-average continuity
    sims = {}
    for mc in (False, True):
        q = ENTRY.params(n=400, u_l=1.0, u_r=-1.0, rho_r=1.0, p_r=1.0)
        sim = Simulation(ENTRY.build(q), SolverConfig(continuity="average", moment_correction=mc), device="cpu")
        sim.run()
        sims[mc] = sim
    star = exact_riemann.star_state(q.left, q.right, q.gamma)

    def plateau(s):
        return np.median(s.field("rho")[np.abs(s.field("x")[:, 0] - 0.575) < 0.025])

    # Then without the correction the shocked density is 2.4 % high (measured 2.129 vs 2.079, the same
    # at 1600 particles: the cubic spline's moment sum is 1.022 at h = 1.2 dx), with it within 1 %
    # (measured +0.4 %). The contact variant stays 6 % low either way (docs/verification.md).
    assert plateau(sims[False]) > 1.015 * star.rho_star_l
    assert plateau(sims[True]) == pytest.approx(star.rho_star_l, rel=0.01)
