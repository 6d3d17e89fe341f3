"""MUSCL-SPH reconstruction at the contact (method.md §5, M15–M16).

For a pair (i, j) and a scalar Φ with SPH gradients grad Φ_i, grad Φ_j (M15), the left and right
states at the contact are (M16)
    Φ_l = Φ_i + δΦ_i / 2,   δΦ_i = lim(Φ_j - Φ_i, grad Φ_i · r_ji)
    Φ_r = Φ_j - δΦ_j / 2,   δΦ_j = lim(grad Φ_j · r_ji, Φ_j - Φ_i)
with a symmetric, odd two-slope limiter ``lim`` — so the pair seen from j gives the same contact
state, and conservation (§3) is kept. Every limiter here returns a slope of magnitude at most
2 |Φ_j - Φ_i|, so Φ_l and Φ_r stay between Φ_i and Φ_j: a positive pressure stays positive.
"""

from typing import Any

import numpy as np

import warp as wp


@wp.func
def limiter_minmod(a: Any, b: Any):
    """minmod(a, b): the smaller slope if both have the same sign, else 0 (the method's choice, M16)."""
    zero = type(a)(0.0)
    if a * b <= zero:
        return zero
    if wp.abs(a) < wp.abs(b):
        return a
    return b


@wp.func
def limiter_vanleer(a: Any, b: Any):
    """van Leer's harmonic mean 2ab/(a + b) for same-sign slopes, else 0 (less diffusive than minmod)."""
    zero = type(a)(0.0)
    if a * b <= zero:
        return zero
    return type(a)(2.0) * a * b / (a + b)


@wp.func
def limiter_mc(a: Any, b: Any):
    """Monotonised central: minmod(2a, 2b, (a + b)/2) (least diffusive of the three)."""
    zero = type(a)(0.0)
    if a * b <= zero:
        return zero
    two = type(a)(2.0)
    c = type(a)(0.5) * (a + b)
    s = wp.min(wp.min(two * wp.abs(a), two * wp.abs(b)), wp.abs(c))
    if a < zero:
        return -s
    return s


LIMITERS = {"minmod": limiter_minmod, "vanleer": limiter_vanleer, "mc": limiter_mc}


def make_reconstruct(limiter: str):
    """Return ``reconstruct(phi_i, phi_j, slope_i, slope_j) -> (phi_l, phi_r)`` (M16) for ``limiter``.

    slope_i = grad Φ_i · r_ji and slope_j = grad Φ_j · r_ji (the change of Φ along the pair).
    """
    if limiter not in LIMITERS:
        raise ValueError(f"limiter must be one of {tuple(LIMITERS)}, got {limiter!r}")
    lim = LIMITERS[limiter]

    @wp.func
    def reconstruct(phi_i: Any, phi_j: Any, slope_i: Any, slope_j: Any):
        d = phi_j - phi_i
        half = type(phi_i)(0.5)
        return phi_i + half * lim(d, slope_i), phi_j - half * lim(slope_j, d)

    return reconstruct


_HOST_KERNELS = {}


def reconstruct_host(limiter: str, phi_i, phi_j, slope_i, slope_j) -> tuple:
    """M16's contact states (phi_l, phi_r) for float64 numpy arrays, through the same Warp limiter on the CPU (for
    host-side lattice sums such as ``calibration.reconstruction_gain``)."""
    if limiter not in _HOST_KERNELS:
        rec = make_reconstruct(limiter)

        @wp.kernel(module="unique")
        def states(a: wp.array(dtype=wp.float64), b: wp.array(dtype=wp.float64), sa: wp.array(dtype=wp.float64),
                   sb: wp.array(dtype=wp.float64), left: wp.array(dtype=wp.float64), right: wp.array(dtype=wp.float64)):
            t = wp.tid()
            l, r = rec(a[t], b[t], sa[t], sb[t])
            left[t] = l
            right[t] = r

        _HOST_KERNELS[limiter] = states
    arrays = [wp.array(np.ascontiguousarray(q, dtype=np.float64).ravel(), dtype=wp.float64, device="cpu")
              for q in (phi_i, phi_j, slope_i, slope_j)]
    n = arrays[0].shape[0]
    left, right = wp.zeros(n, dtype=wp.float64, device="cpu"), wp.zeros(n, dtype=wp.float64, device="cpu")
    wp.launch(_HOST_KERNELS[limiter], n, [*arrays, left, right], device="cpu")
    shape = np.shape(phi_i)
    return left.numpy().reshape(shape), right.numpy().reshape(shape)
