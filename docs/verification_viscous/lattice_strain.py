"""Linear theory of CSPH's shear dissipation on a sheared square lattice (issue 4, docs/verification.md item 5).

The shear layer's particles are displaced y -> y + gamma x by the flow (gamma = U0 t / delta ~ 0.2 at U0 = 1 m/s),
and M6's long-wave scheme viscosity for the mode U_y = sin(k x) changes with them. This script sums, as
``calibration.lattice_prediction`` does for the unstrained lattice (cubic spline, alpha 0.6, moment-corrected pair
weights, the consistent viscous pair), over the sheared lattice:
  eta_R(k)   M6's dissipation, Z sum_j w_j e_y^2 (1 - cos k x_j) / k^2
  g(k)       the viscous pair's gain for the same mode
  iso        an isotropic (mode-averaged) per-particle estimate of the same ratio eta_R / g
  pred(k)    the part of eta_R a correction would remove if it subtracted M6's dissipation of the normal jump
             predicted by the L^-1-normalised SPH velocity gradients, (G_i + G_j) / 2 . dx
and prints the residual viscosity of M18 (constant k = eta_R(0) / g(0) of the unstrained lattice) and of the
gradient-predicted correction, in units of paraffin's physical viscosity at D = 1 um (eta_num / eta = 49).
Run: python docs/verification_viscous/lattice_strain.py
"""
import numpy as np

from warp_csph.calibration import _dshape_np
from warp_csph.sph_kernel import _SIGMA
from warp_csph.viscosity import viscous_coefficients

A, B = viscous_coefficients("consistent", 2)
ALPHA, H = 0.6, 1.2  # h = 2 alpha D with D = 1
RATIO = 49.0  # CSPH's eta_num / eta_phys for paraffin at D = 1 um


def lattice(gamma, n=8):
    i, j = (q.ravel() for q in np.meshgrid(np.arange(-n, n + 1), np.arange(-n, n + 1), indexing="ij"))
    x, y = i.astype(float), j + gamma * i
    r = np.hypot(x, y)
    sel = (r > 0) & (r < 2 * H)
    x, y, r = x[sel], y[sel], r[sel]
    w = (-_SIGMA["cubic"][1] * _dshape_np("cubic", r / H) / H) / H**2
    return x, y, r, w / (np.sum(w * r) / 2)


def sums(gamma, k):
    x, y, r, w = lattice(gamma)
    ey2, th = (y / r) ** 2, k * x
    eta_r = np.sum(w * ey2 * (1 - np.cos(th))) / k**2
    gain = 2 * np.sum(w / r * (A + B * ey2) * (1 - np.cos(th))) / k**2
    iso = np.sum(w * r * r / 8) / (np.sum(w * r * (A / 2 + B / 8)))
    lm = np.array([[np.sum(w / r * x * x), np.sum(w / r * x * y)], [np.sum(w / r * x * y), np.sum(w / r * y * y)]])
    grad = np.linalg.solve(lm.T, np.array([np.sum(w / r * np.sin(th) * x), np.sum(w / r * np.sin(th) * y)]))
    pred = np.sum(w * ey2 * np.sin(th) * (grad[0] * x + grad[1] * y) / 2) / k**2
    return eta_r, gain, iso, pred


def main():
    e0, g0, i0, _ = sums(0.0, 1e-3)
    k_m18 = e0 / g0
    print("gamma  kD   eta_R/g vs unstrained  iso estimate  M18 residual / eta  gradient-predicted residual / eta")
    for gamma in (0.0, 0.1, 0.2, 0.3):
        for kd in (1e-3, 0.1, 0.3):
            e, g, iso, pred = sums(gamma, kd)
            print(f"{gamma:5.2f} {kd:5.3f}  {e / g / k_m18:10.4f}  {iso / i0:12.4f}  {(e - k_m18 * g) / e0 * RATIO:+14.3f}"
                  f"  {(e - pred) / e0 * RATIO:+14.3f}")


if __name__ == "__main__":
    main()
