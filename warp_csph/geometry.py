"""Particle builders for bodies (scene.Body): wall layers, cylinders and spheres, SI units.

Each builder returns positions, outward normals (into the fluid) and depths below the surface of
``layers`` particle layers, enough to fill the kernel support of the fluid next to it (2 h = 2.4 dx at
alpha = 0.6 needs 3). Layer k sits at depth (k + 1/2) dx, so the surface is where a fluid lattice of
spacing dx would continue.

A curved body next to a fluid carved from a lattice is better taken from that same lattice
(``lattice_ball``, ``lattice_tube``): fluid and body particles then form one lattice, with no gap or overlap
between the fluid's last particle volumes and the body's first. Concentric layers under a carved fluid leave
such a gap wherever the lattice's nearest row sits more than dx / 2 from the surface, and the viscous
coupling across it is missing: the cylinder array's no-slip radius sat 0.24 dx inside the surface
(docs/verification.md, "Curved bodies from the fluid's lattice").
"""

import numpy as np

LAYERS = 3
BODY_PARTICLES = ("lattice", "layers")  # scene choice: bodies from the fluid's lattice, or concentric layers


def wall_layers(dim: int, axis: int, surface: float, side: int, extent: list, dx: float, layers: int = LAYERS):
    """A plane wall whose surface is at x[axis] = surface [m], fluid on ``side`` (+1: above, -1: below).

    extent: for each other axis of the dim, (lo, hi) [m] of the wall (particles at lo + (i + 1/2) dx).
    Returns (x [n, dim], normal [n, dim], depth [n]).
    """
    if side not in (1, -1):
        raise ValueError(f"side must be +1 or -1, got {side!r}")
    if not (0 <= axis < dim):
        raise ValueError(f"axis must be in [0, {dim}), got {axis!r}")
    others = [a for a in range(dim) if a != axis]
    if len(extent) != len(others):
        raise ValueError(f"extent needs {len(others)} (lo, hi) pairs for a {dim}D wall, got {len(extent)}")
    axes = [lo + (np.arange(max(1, int(round((hi - lo) / dx)))) + 0.5) * dx for lo, hi in extent]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, len(others)) if others else np.zeros((1, 0))
    xs, depth = [], []
    for k in range(layers):
        x = np.zeros((grid.shape[0], dim))
        x[:, others] = grid
        x[:, axis] = surface - side * (k + 0.5) * dx
        xs.append(x)
        depth.append(np.full(grid.shape[0], (k + 0.5) * dx))
    x = np.concatenate(xs)
    normal = np.zeros_like(x)
    normal[:, axis] = side
    return x, normal, np.concatenate(depth)


def _ring(radius: float, dx: float, center) -> np.ndarray:
    n = max(3, int(round(2.0 * np.pi * radius / dx)))
    phi = (np.arange(n) + 0.5) * 2.0 * np.pi / n
    return np.stack([center[0] + radius * np.cos(phi), center[1] + radius * np.sin(phi)], 1)


def cylinder(center, radius: float, dx: float, layers: int = LAYERS):
    """A 2D solid cylinder (disk) of ``radius`` [m] at ``center``: ``layers`` concentric rings inside the
    surface, spaced dx, each with about 2 pi r / dx particles. Returns (x, normal, depth)."""
    if not (radius > layers * dx):
        raise ValueError(f"cylinder radius {radius!r} m must exceed layers x dx = {layers * dx!r} m")
    xs, depth = [], []
    for k in range(layers):
        ring = _ring(radius - (k + 0.5) * dx, dx, center)
        xs.append(ring)
        depth.append(np.full(len(ring), (k + 0.5) * dx))
    x = np.concatenate(xs)
    r = x - np.asarray(center)[None, :2]
    return x, r / np.linalg.norm(r, axis=1)[:, None], np.concatenate(depth)


def sphere(center, radius: float, dx: float, layers: int = LAYERS):
    """A 3D sphere of ``radius`` [m]: ``layers`` shells inside the surface, spaced dx, each a Fibonacci
    lattice of about 4 pi r^2 / dx^2 particles. Returns (x, normal, depth)."""
    if not (radius > layers * dx):
        raise ValueError(f"sphere radius {radius!r} m must exceed layers x dx = {layers * dx!r} m")
    xs, normals, depth = [], [], []
    golden = np.pi * (3.0 - np.sqrt(5.0))
    for k in range(layers):
        r = radius - (k + 0.5) * dx
        n = max(8, int(round(4.0 * np.pi * r * r / (dx * dx))))
        i = np.arange(n) + 0.5
        z = 1.0 - 2.0 * i / n
        rho = np.sqrt(1.0 - z * z)
        u = np.stack([rho * np.cos(golden * i), rho * np.sin(golden * i), z], 1)
        xs.append(np.asarray(center)[None, :] + r * u)
        normals.append(u)
        depth.append(np.full(n, (k + 0.5) * dx))
    return np.concatenate(xs), np.concatenate(normals), np.concatenate(depth)


def _shell(points: np.ndarray, depth: np.ndarray, normal: np.ndarray, dx: float, layers: int):
    keep = (depth >= 0.0) & (depth < layers * dx)
    return points[keep], normal[keep], depth[keep]


def lattice_ball(points, center, radius: float, dx: float, layers: int = LAYERS):
    """A solid disk (2D) or sphere (3D) of ``radius`` [m] at ``center`` taken from a lattice: the ``points``
    [n, dim] (spacing dx [m]) within ``layers`` dx below the surface, radius - layers dx < |x - c| <= radius
    (the fluid keeps |x - c| > radius). Returns (x, normal, depth): radial normals, depth = radius - |x - c|."""
    points = np.asarray(points, dtype=np.float64)
    if not (radius > layers * dx):
        raise ValueError(f"lattice_ball radius {radius!r} m must exceed layers x dx = {layers * dx!r} m")
    rel = points - np.asarray(center, dtype=np.float64)[None, :points.shape[1]]
    r = np.linalg.norm(rel, axis=1)
    safe = np.where(r > 0.0, r, 1.0)
    return _shell(points, radius - r, rel / safe[:, None], dx, layers)


def lattice_tube(points, radius: float, dx: float, layers: int = LAYERS):
    """The side wall of a cylinder of ``radius`` [m] about the z axis, fluid inside, taken from a 3D lattice:
    the ``points`` with radius <= r_xy < radius + layers dx (the fluid keeps r_xy < radius). Returns (x, normal,
    depth): normals pointing in, depth = r_xy - radius."""
    points = np.asarray(points, dtype=np.float64)
    r = np.hypot(points[:, 0], points[:, 1])
    normal = np.zeros_like(points)
    safe = np.where(r > 0.0, r, 1.0)
    normal[:, 0], normal[:, 1] = -points[:, 0] / safe, -points[:, 1] / safe
    return _shell(points, r - radius, normal, dx, layers)


def disk_mass_properties(radius: float, density: float) -> tuple:
    """Mass [kg/m] and principal moments (0, 0, M R^2 / 2) [kg m] of a filled 2D disk (per unit depth)."""
    m = density * np.pi * radius * radius
    return m, (0.0, 0.0, 0.5 * m * radius * radius)


def sphere_mass_properties(radius: float, density: float) -> tuple:
    """Mass [kg] and principal moments (2/5 M R^2, ...) [kg m^2] of a filled sphere."""
    m = density * 4.0 / 3.0 * np.pi * radius**3
    i = 0.4 * m * radius * radius
    return m, (i, i, i)


def lattice(lo, hi, dx: float) -> np.ndarray:
    """Cell-centred lattice of spacing dx [m] filling the box [lo, hi] (len(lo) = dim)."""
    axes = [a + (np.arange(max(1, int(round((b - a) / dx)))) + 0.5) * dx for a, b in zip(lo, hi)]
    return np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, len(lo))
