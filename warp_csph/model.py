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
    lengths [m]: box edges; periodic: flags per axis; device: Warp device; gravity [m/s^2] (3-vector);
    bodies: bodies.RigidBodies of the scene's walls and bodies (None without any); escape: how far particles
    may leave the non-periodic bounds, in units of the largest box edge (``scene.Domain``); speed_limit [m/s]:
    the fastest a particle may move (``Scene.speed_limit``).
    """

    features: Features
    materials: list
    table: wp.array
    origin: np.ndarray
    lengths: np.ndarray
    periodic: tuple
    device: object
    gravity: np.ndarray = field(default_factory=lambda: np.zeros(3))
    bodies: object = None
    escape: float = 1.0
    speed_limit: float = float("inf")

    def guard_box(self) -> tuple:
        """(lo, hi) [m, relative to ``origin``] of the positions allowed: the box widened by ``escape`` times its
        largest edge on each non-periodic axis of the scene's dimension, unbounded elsewhere."""
        dim = self.features.dim
        margin = self.escape * float(np.max(self.lengths[:dim]))
        lo, hi = np.full(3, -np.inf), np.full(3, np.inf)
        for k in range(dim):
            if not self.periodic[k]:
                lo[k], hi[k] = -margin, self.lengths[k] + margin
        return lo, hi


@dataclass
class State:
    """Particle arrays on the device, shape [n] or [n] of 3-vectors, in cell order after reordering.

    x [m] (relative to Model.origin), v [m/s], rho [kg/m^3], E [J/kg] total specific energy,
    p [Pa], c [m/s], D [m] particle size, m [kg] mass, mat material id, pid original particle index.
    body: body id per particle (-1 = fluid), normal: body particles' outward normals, depth [m]: their
    distance below the surface, offset [m] / normal0: position and normal in the body frame (scenes with
    bodies only, else None).
    S [Pa]: stored deviatoric stress components (stress.py; elastic scenes only, else None: a gas or
    liquid scene allocates no stress array). c of an elastic material is its longitudinal speed C^l.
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
    S: wp.array | None = None
    body: wp.array | None = None
    normal: wp.array | None = None
    depth: wp.array | None = None
    offset: wp.array | None = None
    normal0: wp.array | None = None

    @property
    def n(self) -> int:
        return self.x.shape[0]

    def array_names(self) -> list:
        """Names of the arrays this state holds."""
        names = ["x", "v", "rho", "E", "p", "c", "D", "m", "mat", "pid"]
        bodies = ["body", "normal", "depth", "offset", "normal0"] if self.body is not None else []
        return names + (["S"] if self.S is not None else []) + bodies

    def derived_names(self) -> list:
        """Fields ``numpy`` computes from the stored arrays."""
        solid = ["von_mises", "sigma_xx", "sigma_yy", "sigma_zz", "sigma_xy"] if self.S is not None else []
        return ["e", "speed", "u", "vx", "vy", "vz", *solid]

    def stress_tensor(self) -> np.ndarray:
        """Full deviatoric stress tensors [n, 3, 3] [Pa] in the original order (implied components filled)."""
        from .stress import full_tensor

        return full_tensor(self.S.numpy()[self._original_order()])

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

        Besides the stored arrays: 'e' internal energy [J/kg], 'speed' |v| [m/s], 'u','vy','vz' velocity
        components; for solids 'von_mises' sqrt(1.5 S:S) [Pa] and total stresses 'sigma_xx' = -p + S_xx, ... [Pa].
        """
        order = self._original_order()
        if self.S is not None and name in ("von_mises", "sigma_xx", "sigma_yy", "sigma_zz", "sigma_xy"):
            t = self.stress_tensor()
            if name == "von_mises":
                return np.sqrt(1.5 * np.einsum("nij,nij->n", t, t))
            r, c = {"sigma_xx": (0, 0), "sigma_yy": (1, 1), "sigma_zz": (2, 2), "sigma_xy": (0, 1)}[name]
            return t[:, r, c] - (self.p.numpy()[order] if r == c else 0.0)
        if name == "e":
            v = self.v.numpy()
            return (self.E.numpy() - 0.5 * np.einsum("ij,ij->i", v, v))[order]
        if name == "speed":
            return np.linalg.norm(self.v.numpy(), axis=1)[order]
        if name in ("u", "vx", "vy", "vz"):
            k = {"u": 0, "vx": 0, "vy": 1, "vz": 2}[name]
            return self.v.numpy()[order, k]
        if name not in self.array_names():
            raise ValueError(f"unknown field {name!r}; fields: {self.array_names() + self.derived_names()}")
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
                        correction=config.zeta > 0.0, elastic=any(m.is_solid for m in materials),
                        strain_normalisation=config.strain_normalisation, boundaries=bool(scene.bodies),
                        linear_gradient=config.muscl_gradient == "linear", shifting=config.shifting > 0.0,
                        reconstructed_k=config.muscl_k in ("reconstruction", "arrangement"),
                        arrangement_k=(config.csph_k if config.scheme == "csph" else config.muscl_k) == "arrangement",
                        wall_ghost=config.wall_contact == "ghost", near_body_fade=config.near_body == "fade")
    if config.shifting > 0.0 and features.elastic:
        raise ValueError(f"shifting={config.shifting!r} is for fluids: scene {scene.name!r} has an elastic material")
    if (config.scheme == "muscl" and config.muscl_gradient == "linear" and features.elastic
            and not config.strain_normalisation):
        # elastic media take L^-1 from strain_normalisation, which this config turns off: say so, not drop it
        raise ValueError(f"muscl_gradient='linear' in scene {scene.name!r} (elastic) needs "
                         "strain_normalisation=True, which applies L^-1 there; got strain_normalisation=False")
    scalar, vec3 = features.scalar, features.vec3
    for k in range(scene.dim, 3):
        if scene.domain.periodic[k]:
            raise ValueError(f"domain.periodic[{k}] is set but the scene is {scene.dim}D")
    origin = np.array(scene.domain.lo)
    table = wp.array(np.stack([m.row() for m in materials]), dtype=scalar, device=device)
    model = Model(features=features, materials=materials, table=table, origin=origin,
                  lengths=scene.domain.lengths, periodic=scene.domain.periodic, device=device,
                  gravity=np.asarray(scene.gravity, dtype=np.float64), escape=scene.domain.escape,
                  speed_limit=float(scene.speed_limit))
    if scene.bodies:
        from .bodies import RigidBodies

        model.bodies = RigidBodies(scene.bodies, a, origin, device, scalar, vec3, wp.types.matrix((3, 3), scalar))
        a["v"] = np.where((a["body"] >= 0)[:, None], model.bodies.particle_velocities(a["body"]), a["v"])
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
    if scene.bodies:
        state.body = arr(a["body"], wp.int32)
        state.normal = arr(a["normal"], vec3)
        state.normal0 = arr(a["normal"], vec3)
        state.depth = arr(a["depth"], scalar)
        state.offset = arr(model.bodies.offset, vec3)
    if features.elastic:
        from .stress import make_stress

        state.S = wp.zeros(n, dtype=make_stress(scene.dim, scalar).svec, device=device)
    return model, state, a
