"""A gas scene compiles and allocates only what it needs (no viscous, stress or MUSCL code)."""

import numpy as np
import pytest

from warp_csph import Simulation, SolverConfig, eos, scenes
from warp_csph.features import Features


def test_gas_scene_builds_only_gas_passes_and_arrays():
    entry = scenes.get("shock_tube")
    sim = Simulation(entry.build(entry.params(n=50)), SolverConfig(), device="cpu")
    # the feature record: one EOS family (stiffened/ideal), first-order CSPH
    assert sim.model.features == Features(dim=1, precision="f64", kernel="cubic",
                                          eos_families=frozenset({eos.STIFFENED}), scheme="csph", continuity="contact",
                                          moment_correction=True)
    # exactly these passes and arrays, nothing for viscosity, stress or gradients
    assert sim.solver.passes == ["eos", "neighbors", "contact", "integrate"]
    assert sim.state.array_names() == ["x", "v", "rho", "E", "p", "c", "D", "m", "mat", "pid"]
    assert sim.solver.scratch_names() == ["x0", "v0", "rho0", "E0", "dv", "drho", "dE", "ell", "ell_next"]
    plain = Simulation(entry.build(entry.params(n=50)), SolverConfig(moment_correction=False), device="cpu")
    assert plain.solver.passes == ["eos", "neighbors", "contact", "integrate"]
    assert "ell" not in plain.solver.scratch_names() and plain.solver.ell.shape == (1,)
    # the generated module contains no other EOS family's code
    source = _module_source(sim)
    assert "stiffened_pc" in source
    assert "tait_pc" not in source and "mie_gruneisen" not in source


def test_liquid_scene_compiles_its_eos():
    entry = scenes.get("periodic_box")
    sim = Simulation(entry.build(entry.params(dim=2, n=8, dx=1e-3, material="water", rho=1000.0, p=1e5,
                                              amplitude=0.001)), device="cpu")
    assert sim.model.features.eos_families == frozenset({eos.TAIT})
    source = _module_source(sim)
    assert "tait_pc" in source and "stiffened_pc" not in source
    assert np.all(sim.field("c") > 1400.0)


def _module_source(sim) -> str:
    """The C++ that Warp generated for the solver's module (newest build in the kernel cache)."""
    import glob
    import os

    import warp as wp

    name = sim.solver.k.module.name
    paths = glob.glob(os.path.join(wp.config.kernel_cache_dir, f"wp_{name}_*", f"wp_{name}_*.cpp"))
    with open(max(paths, key=os.path.getmtime)) as f:
        return f.read()


def test_normalised_continuity_is_for_fluids_without_bodies():
    assert Features(dim=2, continuity="normalised").continuity == "normalised"
    for flag in ("elastic", "boundaries"):
        with pytest.raises(ValueError, match=f"'normalised' is built for fluids without bodies.*{flag}=True"):
            Features(dim=2, continuity="normalised", **{flag: True})


def test_linear_gradient_is_muscl_fluids_only_and_names_its_module():
    """muscl_gradient='linear' compiles L^-1 into MUSCL's fluid gradient pass (its own module, '_lg'); CSPH has no
    gradient pass and elastic media normalise it with strain_normalisation, so there the flag is dropped."""
    lg = Features(dim=2, scheme="muscl", linear_gradient=True)
    assert lg.linear_gradient and "_lg" in lg.key and lg.key != Features(dim=2, scheme="muscl").key
    assert not Features(dim=2, scheme="csph", linear_gradient=True).linear_gradient
    assert not Features(dim=2, scheme="muscl", elastic=True, linear_gradient=True).linear_gradient


def test_shifting_compiles_and_allocates_only_when_asked():
    """SolverConfig.shifting > 0 compiles grad C into the gradient pass and the shift into the closing kick (its own
    module, '_sh') and allocates grad_c; without it neither exists (MUSCL fluids only)."""
    assert "_sh" in Features(dim=2, scheme="muscl", shifting=True).key
    assert not Features(dim=2, scheme="csph", shifting=True).shifting
    assert not Features(dim=2, scheme="muscl", elastic=True, shifting=True).shifting
    entry = scenes.get("periodic_box")
    p = entry.params(dim=2, n=8, dx=1e-3, material="water", rho=1000.0, p=1e5, amplitude=0.001)
    names = {a: Simulation(entry.build(p), SolverConfig(scheme="muscl", integrator="leapfrog", shifting=a),
                           device="cpu").solver.scratch_names() for a in (0.0, 1.0)}
    assert "grad_c" in names[1.0] and "grad_c" not in names[0.0]
