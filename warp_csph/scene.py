"""Scene description: materials, particle sets, domain, end time (host side, numpy, SI units).

A scene is validated when it is turned into a model: every bad value is reported with the particle
set, field and value that caused it.
"""

from dataclasses import dataclass, field

import numpy as np

from .materials import Material


@dataclass
class Domain:
    """Axis-aligned box [lo, hi] [m] with periodic flags per axis (3 values each; unused axes ignored).

    Particles may leave the non-periodic bounds (free surfaces, splashes, ejecta) by up to ``escape`` times
    the box's largest edge; one farther out stops the run (``solver.DomainExitError``): a particle that far
    is a runaway, not flow. ``escape = inf`` lifts the guard.
    """

    lo: tuple = (0.0, 0.0, 0.0)
    hi: tuple = (1.0, 0.0, 0.0)
    periodic: tuple = (False, False, False)
    escape: float = 1.0

    def __post_init__(self):
        self.lo = tuple(float(a) for a in (tuple(self.lo) + (0.0, 0.0, 0.0))[:3])
        self.hi = tuple(float(a) for a in (tuple(self.hi) + (0.0, 0.0, 0.0))[:3])
        self.periodic = tuple(bool(a) for a in (tuple(self.periodic) + (False, False, False))[:3])
        for k in range(3):
            if not (np.isfinite(self.lo[k]) and np.isfinite(self.hi[k])):
                raise ValueError(f"domain bounds must be finite, got lo={self.lo} hi={self.hi}")
            if self.hi[k] < self.lo[k]:
                raise ValueError(f"domain.hi[{k}] = {self.hi[k]!r} is below domain.lo[{k}] = {self.lo[k]!r}")
        self.escape = float(self.escape)
        if not self.escape >= 0.0:
            raise ValueError(f"domain.escape must be >= 0 (inf: no guard), got {self.escape!r}")

    @property
    def lengths(self) -> np.ndarray:
        return np.array(self.hi) - np.array(self.lo)


@dataclass
class ParticleSet:
    """Particles of one material. Arrays have one row per particle.

    x [m]: positions, shape [n, dim] (or [n] in 1D); v [m/s]: velocities, same shape (default 0);
    rho [kg/m^3] > 0; m [kg] > 0: masses; exactly one of p [Pa] or e [J/kg] (specific internal energy).
    Scalars broadcast to every particle.
    """

    material: str
    x: np.ndarray
    rho: object
    m: object
    v: object = 0.0
    p: object = None
    e: object = None

    def arrays(self, dim: int, name: str) -> dict:
        """Validated float64 arrays x, v (shape [n, 3]), rho, m and p or e (shape [n])."""
        x = np.asarray(self.x, dtype=np.float64)
        if x.ndim == 1:
            x = x[:, None]
        n = x.shape[0]
        if x.shape[1] != dim:
            raise ValueError(f"{name}.x must have {dim} columns for a {dim}D scene, got shape {x.shape}")
        out = {"x": _pad3(x)}
        v = np.asarray(self.v, dtype=np.float64)
        if v.ndim == 0:
            v = np.full((n, dim), float(v))
        elif v.ndim == 1 and dim == 1:
            v = v[:, None]
        if v.shape != (n, dim):
            raise ValueError(f"{name}.v must have shape ({n}, {dim}), got {v.shape}")
        out["v"] = _pad3(v)
        if (self.p is None) == (self.e is None):
            raise ValueError(f"{name}: give exactly one of p (pressure) or e (specific internal energy)")
        for key in ("rho", "m", "p", "e"):
            val = getattr(self, key)
            if val is None:
                continue
            arr = np.broadcast_to(np.asarray(val, dtype=np.float64), (n,)).copy()
            out[key] = arr
        for key, arr in out.items():
            bad = ~np.isfinite(arr)
            if bad.any():
                k = int(np.argwhere(bad)[0][0])
                raise ValueError(f"{name}.{key} must be finite, got {arr.reshape(n, -1)[k].tolist()} at particle {k}")
        for key in ("rho", "m"):
            low = out[key] <= 0.0
            if low.any():
                k = int(np.argmax(low))
                raise ValueError(f"{name}.{key} must be > 0, got {float(out[key][k])!r} at particle {k}")
        return out


def _pad3(a: np.ndarray) -> np.ndarray:
    out = np.zeros((a.shape[0], 3))
    out[:, : a.shape[1]] = a
    return out


MOTIONS = ("fixed", "prescribed", "free")


@dataclass
class Body:
    """A rigid boundary made of particles: a wall, an obstacle or a free body (method.md §8 flow tests).

    Its particles take part in the contacts of the fluid next to them: the normal contact mirrors the
    fluid particle's state about the body's velocity (so U*^R is the body's normal velocity), and with
    ``no_slip`` the viscous contact sees the body velocity extrapolated behind the surface (Morris et al.
    1997), so the no-slip plane is the surface itself, not the first particle layer. Bodies do not touch
    each other.

    name; material: the scene material of the adjacent fluid (sets its rest density and viscosity);
    x [m]: particle positions [n, dim]; normal: outward unit normals [n, dim] (into the fluid);
    depth [m]: each particle's distance below the surface (>= 0); rho [kg/m^3], m [kg]: particle density and
    mass (V = m / rho sets the particle's size in the pair support); motion: 'fixed', 'prescribed'
    (constant velocity and spin) or 'free' (integrated from the contact force and torque and gravity);
    velocity [m/s] and omega [rad/s] (3-vectors; prescribed, or the initial state of a free body) about
    ``center`` [m] (default: the particle centroid); density [kg/m^3]: the free body's solid density;
    mass [kg] and inertia [kg m^2] (principal moments about the centre, 3 numbers; per unit depth in 2D):
    the free body's, default the particle volumes times density (right for a filled body; a body of a
    few surface layers must give them, e.g. geometry.disk_mass_properties); no_slip: viscous contact with
    the body (else free slip).
    """

    name: str
    material: str
    x: np.ndarray
    normal: np.ndarray
    depth: object
    rho: float
    m: object
    motion: str = "fixed"
    velocity: tuple = (0.0, 0.0, 0.0)
    omega: tuple = (0.0, 0.0, 0.0)
    center: tuple | None = None
    density: float = 0.0
    mass: float | None = None
    inertia: tuple | None = None
    no_slip: bool = True

    def arrays(self, dim: int) -> dict:
        """Validated float64 arrays x, normal (shape [n, 3]), depth, rho, m (shape [n])."""
        label = f"body {self.name!r}"
        if self.motion not in MOTIONS:
            raise ValueError(f"{label}: motion must be one of {MOTIONS}, got {self.motion!r}")
        x = np.asarray(self.x, dtype=np.float64)
        x = x[:, None] if x.ndim == 1 else x
        n = x.shape[0]
        if n == 0 or x.shape[1] != dim:
            raise ValueError(f"{label}.x must have shape (n > 0, {dim}), got {x.shape}")
        nrm = np.asarray(self.normal, dtype=np.float64).reshape(n, -1)
        if nrm.shape != (n, dim):
            raise ValueError(f"{label}.normal must have shape ({n}, {dim}), got {nrm.shape}")
        out = {"x": _pad3(x), "normal": _pad3(nrm)}
        for key in ("depth", "rho", "m"):
            out[key] = np.broadcast_to(np.asarray(getattr(self, key), dtype=np.float64), (n,)).copy()
        for key, arr in out.items():
            bad = ~np.isfinite(arr)
            if bad.any():
                k = int(np.argwhere(bad)[0][0])
                raise ValueError(f"{label}.{key} must be finite, got {arr.reshape(n, -1)[k].tolist()} at particle {k}")
        length = np.linalg.norm(out["normal"], axis=1)
        if np.any(np.abs(length - 1.0) > 1e-6):
            k = int(np.argmax(np.abs(length - 1.0)))
            raise ValueError(f"{label}.normal must be unit vectors, got length {length[k]!r} at particle {k}")
        if np.any(out["depth"] < 0.0):
            k = int(np.argmax(out["depth"] < 0.0))
            raise ValueError(f"{label}.depth must be >= 0, got {out['depth'][k]!r} at particle {k}")
        for key in ("rho", "m"):
            if np.any(out[key] <= 0.0):
                k = int(np.argmax(out[key] <= 0.0))
                raise ValueError(f"{label}.{key} must be > 0, got {out[key][k]!r} at particle {k}")
        for key in ("velocity", "omega"):
            v = np.asarray(getattr(self, key), dtype=np.float64)
            if v.shape != (3,) or not np.all(np.isfinite(v)):
                raise ValueError(f"{label}.{key} must be 3 finite numbers, got {getattr(self, key)!r}")
        if self.center is not None:
            c = np.asarray(self.center, dtype=np.float64)
            if c.ndim != 1 or not (dim <= c.size <= 3) or not np.all(np.isfinite(c)):
                raise ValueError(f"{label}.center must be {dim} to 3 finite numbers [m], got {self.center!r}")
        if self.motion == "free" and not (np.isfinite(self.density) and self.density > 0.0):
            raise ValueError(f"{label}: a free body needs density > 0, got {self.density!r}")
        if self.mass is not None and not (np.isfinite(self.mass) and self.mass > 0.0):
            raise ValueError(f"{label}.mass must be finite and > 0, got {self.mass!r}")
        if self.inertia is not None:
            inertia = np.asarray(self.inertia, dtype=np.float64)
            if inertia.shape != (3,) or not np.all(np.isfinite(inertia)) or np.any(inertia < 0.0):
                raise ValueError(f"{label}.inertia must be 3 finite principal moments >= 0, got {self.inertia!r}")
        return out


RUNAWAY_SPEED_FACTOR = 100.0
# a flow scene's Scene.speed_limit in units of its speed scale (the driven mean speed, the wall speed, the free-fall
# speed): far above any particle of a healthy run (the cylinder array's gap flow ~2-5x its mean, an over-corrected
# run's overshoot 2x), far below where a diverging Stokes flow ends (the 40-across d/s 0.3 cylinder runs reached
# 300x and 15 000x their mean speed with every field finite, docs/verification.md)


def runaway_speed(scale: float) -> float:
    """``Scene.speed_limit`` [m/s] for a flow whose speed scale is ``scale`` [m/s]: RUNAWAY_SPEED_FACTOR times
    it, or inf (no guard) where the scale is 0."""
    scale = abs(float(scale))
    return RUNAWAY_SPEED_FACTOR * scale if scale > 0.0 else float("inf")


@dataclass
class Scene:
    """Everything a run needs besides solver options.

    name: scene name; dim: 1, 2 or 3; domain: the box; materials: name -> Material;
    particles: list of ParticleSet; end_time [s]; params: the scene's parameters (provenance);
    bodies: list of Body (walls, obstacles, free bodies); gravity [m/s^2]: uniform body force per unit
    mass on the fluid and on free bodies (also the driving acceleration of a periodic channel).
    speed_limit [m/s]: a particle faster than this stops the run (``solver.RunawayError``): the scene knows
    its flow's speed scale, and a run that diverges while every field stays finite (a slow instability of a
    Stokes flow) is caught by it long before it overflows; inf (the default) lifts the guard.
    """

    name: str
    dim: int
    domain: Domain
    materials: dict
    particles: list = field(default_factory=list)
    end_time: float = 0.0
    params: dict = field(default_factory=dict)
    bodies: list = field(default_factory=list)
    gravity: tuple = (0.0, 0.0, 0.0)
    speed_limit: float = float("inf")

    def add_body(self, body: Body) -> "Scene":
        self.bodies.append(body)
        return self

    def add(self, particles: ParticleSet) -> "Scene":
        self.particles.append(particles)
        return self

    def validated_arrays(self) -> dict:
        """Concatenate and validate every particle set: x, v, rho, m, p, e (NaN where not given), mat, and material list."""
        if self.dim not in (1, 2, 3):
            raise ValueError(f"scene {self.name!r}: dim must be 1, 2 or 3, got {self.dim!r}")
        if not (np.isfinite(self.end_time) and self.end_time >= 0.0):
            raise ValueError(f"scene {self.name!r}: end_time must be finite and >= 0, got {self.end_time!r}")
        try:
            limit = float(self.speed_limit)
        except (TypeError, ValueError):
            limit = float("nan")
        if not limit > 0.0:
            raise ValueError(f"scene {self.name!r}: speed_limit must be > 0 m/s (inf: no guard), got {self.speed_limit!r}")
        if not self.particles:
            raise ValueError(f"scene {self.name!r} has no particles")
        names = list(self.materials)
        for mname, mat in self.materials.items():
            if not isinstance(mat, Material):
                raise ValueError(f"scene {self.name!r}: materials[{mname!r}] must be a Material, got {type(mat).__name__}")
        parts = {k: [] for k in ("x", "v", "rho", "m", "p", "e", "mat")}
        for s, ps in enumerate(self.particles):
            label = f"particles[{s}] ({ps.material})"
            if ps.material not in self.materials:
                raise ValueError(f"{label}: unknown material {ps.material!r}; scene materials: {names}")
            a = ps.arrays(self.dim, label)
            n = a["x"].shape[0]
            mat = self.materials[ps.material]
            if "p" in a:
                mat.check_pressure(a["p"], label)
            for k in ("x", "v", "rho", "m"):
                parts[k].append(a[k])
            parts["p"].append(a.get("p", np.full(n, np.nan)))
            parts["e"].append(a.get("e", np.full(n, np.nan)))
            parts["mat"].append(np.full(n, names.index(ps.material), dtype=np.int32))
        n_fluid = sum(len(a) for a in parts["x"])
        parts.update(body=[np.full(n_fluid, -1, dtype=np.int32)], normal=[np.zeros((n_fluid, 3))], depth=[np.zeros(n_fluid)])
        g = np.asarray(self.gravity, dtype=np.float64)
        if g.shape != (3,) or not np.all(np.isfinite(g)):
            raise ValueError(f"scene {self.name!r}: gravity must be 3 finite numbers [m/s^2], got {self.gravity!r}")
        for b, body in enumerate(self.bodies):
            if body.material not in self.materials:
                raise ValueError(f"body {body.name!r}: unknown material {body.material!r}; scene materials: {names}")
            a = body.arrays(self.dim)
            n = a["x"].shape[0]
            for k in ("x", "rho", "m", "normal", "depth"):
                parts[k].append(a[k])
            parts["v"].append(np.zeros((n, 3)))  # set from the body's motion by the model
            parts["p"].append(np.full(n, np.nan))
            parts["e"].append(np.zeros(n))
            parts["mat"].append(np.full(n, names.index(body.material), dtype=np.int32))
            parts["body"].append(np.full(n, b, dtype=np.int32))
        out = {k: np.concatenate(v) for k, v in parts.items()}
        out["materials"] = [self.materials[k] for k in names]
        return out
