"""CSPH's scheme viscosity against the particle arrangement (issue 6, docs/verification.md "k against the
particle arrangement"): the shear_layer scene's 'diagonal' / 'hex' / jittered starts, and the Stokes-layer
measurement on the lattice turned 45 degrees against its exact linear theory."""

import numpy as np
import pytest

from warp_csph import calibration, scenes
from warp_csph.scenes.shear_layer import positions


@pytest.mark.parametrize("arrangement,jitter", [("square", 0.0), ("diagonal", 0.0), ("hex", 0.0), ("square", 0.3)])
def test_arrangements_fill_the_box_at_one_particle_per_D2(arrangement, jitter):
    p = scenes.get("shear_layer").params(nx=20, ny=8, D=1.0, arrangement=arrangement, jitter=jitter, seed=3)
    x, H, area = positions(p)
    lo, hi = p.x_range
    assert abs(area - 1.0) < 1e-12  # the number density 1 / D^2 of the square lattice
    assert abs(len(x) * area - (hi - lo) * H) < 1e-9 * (hi - lo) * H  # the periodic box is filled exactly
    assert H >= p.ny * p.D and x[:, 0].min() >= lo and x[:, 0].max() < hi and 0 <= x[:, 1].min() and x[:, 1].max() < H
    d = np.abs(x[:, None, :] - x[None, :, :])
    d = np.minimum(d, np.array([hi - lo, H]) - d)
    r = np.hypot(d[..., 0], d[..., 1]) + np.eye(len(x)) * 1e9
    if jitter == 0.0:  # nearest neighbour: D (square, diagonal), sqrt(2 / sqrt 3) D (hex), to the <= 1 % stretch
        want = np.sqrt(2.0 / np.sqrt(3.0)) if arrangement == "hex" else 1.0
        assert np.allclose(r.min(axis=1), want, rtol=0.015)
    else:
        assert r.min() > 1.0 - 2 * np.sqrt(2) * jitter


def test_bad_arrangement_is_refused():
    entry = scenes.get("shear_layer")
    with pytest.raises(ValueError, match="arrangement"):
        entry.params(arrangement="glass")
    with pytest.raises(ValueError, match="jitter"):
        entry.params(jitter=0.7)
    with pytest.raises(ValueError, match="seed"):
        entry.params(seed=-1)


def test_csph_k_on_the_turned_lattice_matches_linear_theory():
    """Stokes' first problem on the lattice turned 45 degrees against the shear, physical viscosity off
    (lead, D = 4 nm, smooth start delta = 8 D, ~180 steps): eta_num / (Z D) against
    ``lattice_prediction(angle=45)`` = 0.1755, 20 % above the axis-aligned lattice's 0.1463 (the Riemann
    dissipation acts on the normal velocity jump, so nearest neighbours along the gradient of an aligned
    lattice add nothing). Measured 0.17528 (0.1 % off). Tolerance 1 %: the theory's long-wave limit is
    0.3 % above k at this layer width, the staggered columns are stretched by 1 % to fill the box, and the
    aligned lattice meets its prediction to 0.1 % (docs/verification.md)."""
    run = calibration.layer_run("lead_liquid", 4e-9, 8.0, "csph", 0.6, eta=0.0, arrangement="diagonal")
    k = run["eta_eff"] / (run["Z"] * run["D"])
    theory = calibration.lattice_prediction(0.6, angle=45.0)["k"]
    aligned = calibration.lattice_prediction(0.6)["k"]
    assert theory > 1.15 * aligned
    assert abs(k / theory - 1.0) < 0.01, (k, theory)
    assert run["eta_err"] / run["eta_eff"] < 1e-3
