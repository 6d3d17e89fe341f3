"""python flux_balance.py U0 T1 T2 ... [us] [columns]. Y-momentum flux into the right half (x in (0, L/2)) of each force piece at the CSPH arrangement-k run's
states (paraffin alone, D = 2 um, the box of diag_ak.py): pressure part (v = 0), M6 (a(v) - a(0), eta = zeta = 0), the correction
(zeta 1 - zeta 0, eta = 0), physical viscous (eta on - off, zeta 0), each as the force on the half per unit
length [Pa] and as its power against the run's velocities. The v = 0 column is frozen_stress.py's force. With
'columns' also each piece's y-force per lattice column within 8 D of the interface x = 0, in units of the largest
column's physical viscous force."""
import sys, numpy as np, warp as wp
wp.config.quiet = True
from warp_csph import Simulation, SolverConfig, scenes
from warp_csph.eos import ETA
from warp_csph.scenes.shear_layer import wrap_x
D = 2e-6; L = 120e-6; U0 = float(sys.argv[1])
columns = sys.argv[-1] == "columns"
times = [float(a) * 1e-6 for a in sys.argv[2:len(sys.argv) - columns]]
p = scenes.get("shear_layer").params(material_left="paraffin_liquid", material_right="paraffin_liquid", D=D,
                                     nx=int(round(L / D)), t_end=8e-6, U0=U0)
sim = Simulation(scenes.get("shear_layer").build(p), SolverConfig(scheme="csph", zeta=1.0, csph_k="arrangement"), device="cpu")
s, st = sim.solver, sim.state
table0 = s.model.table.numpy().copy(); Ly = 8 * D
def flux(eta_on, zeta, v_on):
    tab = table0.copy()
    if not eta_on:
        tab[:, ETA] = 0.0
    s.model.table.assign(tab); s.config.zeta = zeta
    if not v_on:
        st.v.zero_()
    s.rhs(st); s.rhs(st)
    dv = s.dv.numpy().copy(); m = st.m.numpy().copy()
    xw = wrap_x(st.x.numpy()[:, 0].copy(), p)
    fy = m * dv[:, 1]
    return np.array([float(np.sum(fy[xw > 0])) / Ly, float(np.sum(m[:, None] * v_save * dv))]), fy
for t_k in times:
    sim.run(t_end=t_k)
    v_save = st.v.numpy().copy()
    (f0, y0) = flux(False, 0.0, False); st.v.assign(v_save)
    (fm6, ym6) = flux(False, 0.0, True); fm6 = fm6 - f0; ym6 = ym6 - y0; st.v.assign(v_save)
    (fc, yc) = flux(False, 1.0, True); fc = fc - f0 - fm6; yc = yc - y0 - ym6; st.v.assign(v_save)
    (fv, yv) = flux(True, 0.0, True); fv = fv - f0 - fm6; yv = yv - y0 - ym6; st.v.assign(v_save)
    s.model.table.assign(table0); s.config.zeta = 1.0; s.rhs(st)
    r = (fm6 + fc) / fv
    print(f"t={sim.t*1e6:5.2f} us  flux: (M6+corr)/visc {r[0]:+.4f}  p/visc {f0[0] / fv[0]:+.4f}  total/visc {(f0[0] + fm6[0] + fc[0] + fv[0]) / fv[0]:+.4f}"
          f"  | power: (M6+corr)/visc {r[1]:+.4f}  M6/visc {fm6[1] / fv[1]:+.2f}", flush=True)
    if columns:
        col = np.round(wrap_x(st.x.numpy()[:, 0].copy(), p) / D - 0.5).astype(int)
        near = [c for c in np.unique(col) if abs(c + 0.5) < 8]
        scale = max(abs(yv[col == c].sum()) for c in near)
        print("   column x/D, v_y/U0, per-column force: M6+corr, velocity-independent, viscous", flush=True)
        for c in near:
            sel = col == c
            print(f"   {c:+3d} {v_save[sel, 1].mean() / U0:+.4f} {(ym6[sel].sum() + yc[sel].sum()) / scale:+.3f}"
                  f" {y0[sel].sum() / scale:+.3f} {yv[sel].sum() / scale:+.3f}", flush=True)
