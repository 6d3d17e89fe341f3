"""Smoothing kernels W(r, h) of compact support 2h, normalised in 1, 2 and 3 dimensions (method.md §1, M1).

Each kernel is split into a dimensionless shape ``f(q)``, ``q = r / h`` in [0, 2], and a normalisation
``sigma_d`` so that ``W = sigma_d f(q) / h^d`` [1/m^d] and ``dW/dr = sigma_d f'(q) / h^(d+1)`` [1/m^(d+1)].
Pair passes multiply the dimensionless pieces with volumes first, which keeps float32 in range at
nanometre scales (h^-(d+1) alone overflows float32 for h < 1e-9 m in 3D).

The kernels are generic (``typing.Any``) so the same code serves float32 and float64.
"""

import math
from typing import Any

import warp as wp

SUPPORT = 2.0
"""Kernel support radius in units of h, for every kernel here."""


@wp.func
def cubic_shape(q: Any):
    """Cubic B-spline shape f(q) (Monaghan 1992), zero for q >= 2."""
    one = type(q)(1.0)
    two = type(q)(2.0)
    if q < one:
        return one - type(q)(1.5) * q * q + type(q)(0.75) * q * q * q
    if q < two:
        t = two - q
        return type(q)(0.25) * t * t * t
    return type(q)(0.0)


@wp.func
def cubic_dshape(q: Any):
    """Derivative df/dq of the cubic B-spline shape (<= 0)."""
    one = type(q)(1.0)
    two = type(q)(2.0)
    if q < one:
        return -type(q)(3.0) * q + type(q)(2.25) * q * q
    if q < two:
        t = two - q
        return -type(q)(0.75) * t * t
    return type(q)(0.0)


@wp.func
def wendland1_shape(q: Any):
    """Wendland C2 shape for 1D, support 2h: (1 - q/2)^3 (1.5 q + 1)."""
    two = type(q)(2.0)
    if q < two:
        t = type(q)(1.0) - type(q)(0.5) * q
        return t * t * t * (type(q)(1.5) * q + type(q)(1.0))
    return type(q)(0.0)


@wp.func
def wendland1_dshape(q: Any):
    """Derivative of the 1D Wendland C2 shape: -3 q (1 - q/2)^2."""
    two = type(q)(2.0)
    if q < two:
        t = type(q)(1.0) - type(q)(0.5) * q
        return -type(q)(3.0) * q * t * t
    return type(q)(0.0)


@wp.func
def wendland23_shape(q: Any):
    """Wendland C2 shape for 2D and 3D, support 2h: (1 - q/2)^4 (2 q + 1)."""
    two = type(q)(2.0)
    if q < two:
        t = type(q)(1.0) - type(q)(0.5) * q
        return t * t * t * t * (type(q)(2.0) * q + type(q)(1.0))
    return type(q)(0.0)


@wp.func
def wendland23_dshape(q: Any):
    """Derivative of the 2D/3D Wendland C2 shape: -5 q (1 - q/2)^3."""
    two = type(q)(2.0)
    if q < two:
        t = type(q)(1.0) - type(q)(0.5) * q
        return -type(q)(5.0) * q * t * t * t
    return type(q)(0.0)


class KernelSpec:
    """A kernel's shape functions for one dimension and its normalisation sigma_d."""

    def __init__(self, name: str, dim: int, shape, dshape, sigma: float):
        self.name = name
        self.dim = dim
        self.shape = shape
        self.dshape = dshape
        self.sigma = sigma


_SIGMA = {
    "cubic": (2.0 / 3.0, 10.0 / (7.0 * math.pi), 1.0 / math.pi),
    "wendland": (5.0 / 8.0, 7.0 / (4.0 * math.pi), 21.0 / (16.0 * math.pi)),
}

KERNEL_NAMES = tuple(_SIGMA)


def kernel_spec(name: str, dim: int) -> KernelSpec:
    """Return the kernel ``name`` ('cubic' or 'wendland') specialised to ``dim`` (1, 2 or 3)."""
    if name not in _SIGMA:
        raise ValueError(f"kernel must be one of {KERNEL_NAMES}, got {name!r}")
    if isinstance(dim, bool) or not isinstance(dim, int) or dim not in (1, 2, 3):
        raise ValueError(f"dim must be 1, 2 or 3, got {dim!r} (an int is required)")
    if name == "cubic":
        shape, dshape = cubic_shape, cubic_dshape
    elif dim == 1:
        shape, dshape = wendland1_shape, wendland1_dshape
    else:
        shape, dshape = wendland23_shape, wendland23_dshape
    return KernelSpec(name, dim, shape, dshape, _SIGMA[name][dim - 1])
