"""Static ``Model`` (features, material table, domain) and time-varying ``State`` (particle arrays).

Positions are stored relative to ``Model.origin`` (the domain's lower corner) so that float32 keeps
its resolution in a micrometre-sized box far from the coordinate origin; ``State.numpy`` adds it back.
"""

from dataclasses import dataclass, field

import numpy as np
import warp as wp

from .config import SolverConfig
from .features import Features
from .scene import Scene


@dataclass
class Model:
    """What does not change during a run.

    features: compiled feature set; materials: list of Material (index = material id);
    table: device material table [n_materials, eos.NCOL]; origin [m]: domain lower corner (float64);
    lengths [m]: box edges; periodic: flags per axis; device: Warp device.
    """

    features: Features
    materials: list
    table: wp.array
    origin: np.ndarray
    lengths: np.ndarray
    periodic: tuple
    device: object


@dataclass
class State:
    """Particle arrays on the device, shape [n] or [n] of 3-vectors, in cell order after reordering.

    x [m] (relative to Model.origin), v [m/s], rho [kg/m^3], E [J/kg] total specific energy,
    p [Pa], c [m/s], D [m] particle size, m [kg] mass, mat material id, pid original particle index.
    """

    x: wp.array
    v: wp.array
    rho: wp.array
    E: wp.array
    p: wp.array
    c: wp.array
    D: wp.array
    m: wp.array
    mat: wp.array
    pid: wp.array
    origin: np.ndarray = field(default_factory=lambda: np.zeros(3))

    @property
    def n(self) -> int:
        return self.x.shape[0]

    def array_names(self) -> list:
        """Names of the arrays this state holds."""
        return ["x", "v", "rho", "E", "p", "c", "D", "m", "mat", "pid"]

    def _original_order(self) -> np.ndarray:
        """argsort of pid, cached until reordering replaces the pid array (a frame reads many fields)."""
        key = id(self.pid)
        cached = getattr(self, "_order_cache", None)
        if cached is None or cached[0] != key:
            cached = (key, np.argsort(self.pid.numpy()))
            self._order_cache = cached
        return cached[1]

    def numpy(self, name: str) -> np.ndarray:
        """Field ``name`` as a numpy array in the original particle order (x in absolute coordinates).

        Besides the stored arrays: 'e' internal energy [J/kg], 'speed' |v| [m/s], 'u','vy','vz' velocity components.
        """
        order = self._original_order()
        if name == "e":
            v = self.v.numpy()
            return (self.E.numpy() - 0.5 * np.einsum("ij,ij->i", v, v))[order]
        if name == "speed":
            return np.linalg.norm(self.v.numpy(), axis=1)[order]
        if name in ("u", "vx", "vy", "vz"):
            k = {"u": 0, "vx": 0, "vy": 1, "vz": 2}[name]
            return self.v.numpy()[order, k]
        if name not in self.array_names():
            raise ValueError(f"unknown field {name!r}; fields: {self.array_names() + ['e', 'speed', 'u', 'vy', 'vz']}")
        a = getattr(self, name).numpy()[order]
        if name == "x":
            a = a.astype(np.float64) + self.origin
        return a


def build_model(scene: Scene, config: SolverConfig, device=None):
    """Validate ``scene`` and return (Model, State, initial arrays) on ``device`` (M1 sizes, EOS energies)."""
    device = wp.get_device(device)
    a = scene.validated_arrays()
    materials = a["materials"]
    features = Features(dim=scene.dim, precision=config.precision, kernel=config.kernel,
                        eos_families=frozenset(m.family for m in materials), scheme=config.scheme,
                        continuity=config.continuity, limiter=config.limiter,
                        moment_correction=config.moment_correction,
                        viscous=any(m.eta > 0.0 for m in materials) or config.zeta > 0.0,
                        correction=config.zeta > 0.0)
    scalar, vec3 = features.scalar, features.vec3
    for k in range(scene.dim, 3):
        if scene.domain.periodic[k]:
            raise ValueError(f"domain.periodic[{k}] is set but the scene is {scene.dim}D")
    origin = np.array(scene.domain.lo)
    table = wp.array(np.stack([m.row() for m in materials]), dtype=scalar, device=device)
    model = Model(features=features, materials=materials, table=table, origin=origin,
                  lengths=scene.domain.lengths, periodic=scene.domain.periodic, device=device)
    x = a["x"] - origin
    for k in range(scene.dim):
        if scene.domain.periodic[k]:
            x[:, k] = np.mod(x[:, k], model.lengths[k])
    n = x.shape[0]

    def arr(data, dtype):
        return wp.array(np.ascontiguousarray(data), dtype=dtype, device=device)

    state = State(x=arr(x, vec3), v=arr(a["v"], vec3), rho=arr(a["rho"], scalar),
                  E=wp.zeros(n, dtype=scalar, device=device), p=wp.zeros(n, dtype=scalar, device=device),
                  c=wp.zeros(n, dtype=scalar, device=device), D=wp.zeros(n, dtype=scalar, device=device),
                  m=arr(a["m"], scalar), mat=arr(a["mat"], wp.int32), pid=arr(np.arange(n, dtype=np.int32), wp.int32),
                  origin=origin)
    return model, state, a
