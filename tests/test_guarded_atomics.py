"""The guarded single-address atomics of passes.py (lower_into / raise_into): the EOS pass's largest D and the
contact pass's stable step."""

import numpy as np
import warp as wp

from warp_csph.passes import lower_into, raise_into


@wp.kernel
def _extremes(vals: wp.array(dtype=float), lo: wp.array(dtype=float), hi: wp.array(dtype=float)):
    i = wp.tid()
    lower_into(lo, vals[i])
    raise_into(hi, vals[i])


def test_lower_and_raise_into_give_the_exact_extremes():
    """A plain read skips the atomic where it cannot change the target; the result is still the exact minimum
    and maximum of 10 000 random values, from +-inf and from a start inside their range (which must stay
    where no value passes it)."""
    vals = np.random.default_rng(1).standard_normal(10_000).astype(np.float32)
    dev_vals = wp.array(vals, dtype=float, device="cpu")
    for lo0, hi0, lo_ok, hi_ok in ((np.inf, -np.inf, vals.min(), vals.max()), (-10.0, 10.0, -10.0, 10.0)):
        lo = wp.array([lo0], dtype=float, device="cpu")
        hi = wp.array([hi0], dtype=float, device="cpu")
        wp.launch(_extremes, len(vals), [dev_vals, lo, hi], device="cpu")
        assert lo.numpy()[0] == np.float32(lo_ok) and hi.numpy()[0] == np.float32(hi_ok)
