"""warp_csph: contact SPH (CSPH) on NVIDIA Warp — gases, liquids and (later) elastoplastic solids.

Public API: ``Scene``, ``Domain``, ``ParticleSet``, ``Material``, ``SolverConfig``, ``Simulation``,
``scenes`` (registry). SI units throughout; equation tags refer to ``shared/method.md``.
"""

__version__ = "0.1.0"

from .config import SolverConfig
from .materials import Material, ideal_gas, load_material
from .scene import Domain, ParticleSet, Scene
from .simulation import DtCollapseError, Simulation
from .solver import DomainExitError, NonFiniteError, ParticleSizeError, RunawayError

__all__ = ["SolverConfig", "Material", "ideal_gas", "load_material", "Domain", "ParticleSet", "Scene",
           "Simulation", "NonFiniteError", "DomainExitError", "ParticleSizeError", "RunawayError", "DtCollapseError", "__version__"]
