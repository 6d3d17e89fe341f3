"""Frozen-arrangement check of csph_k='arrangement': on the particle positions of the shear layer at time t,
impose a small long-wave shear mode and compare M6's dissipation rate (eta = 0, zeta = 0) with the net rate
M6 - correction (eta = 0, zeta = 1): net / M6 is the fraction of M6's dissipation the correction leaves."""
import sys, numpy as np, warp as wp
wp.config.quiet = True
from warp_csph import Simulation, SolverConfig, scenes
from warp_csph.eos import ETA
D = 2e-6; L = 120e-6; U0 = float(sys.argv[1])
p = scenes.get("shear_layer").params(material_left="paraffin_liquid", material_right="paraffin_liquid", D=D,
                                     nx=int(round(L / D)), t_end=8e-6, U0=U0)
sim = Simulation(scenes.get("shear_layer").build(p), SolverConfig(scheme="csph", zeta=1.0, csph_k=sys.argv[2] if len(sys.argv) > 2 else "arrangement"), device="cpu")
s, st = sim.solver, sim.state
table0 = s.model.table.numpy().copy()
def rates(kmode=1):
    v_save = st.v.numpy().copy()
    x = st.x.numpy()
    xr = x[:, 0] - x[:, 0].min()
    kk = 2 * np.pi * kmode / L
    eps = 1e-3 * max(U0, 1e-9)
    out = {}
    tab = table0.copy(); tab[:, ETA] = 0.0
    s.model.table.assign(tab)
    m = st.m.numpy()
    for zeta in (0.0, 1.0):
        s.config.zeta = zeta
        tot = 0.0
        for sign in (1.0, -1.0):  # the pressure forces' work is odd in the mode, the dissipation even
            vm = np.zeros_like(v_save); vm[:, 1] = sign * eps * np.sin(kk * xr)
            st.v.assign(vm)
            s.rhs(st); s.rhs(st)
            dv = s.dv.numpy()
            tot += 0.5 * float(np.sum(m * np.sum(vm * dv, axis=1)))
        out[zeta] = tot
    s.config.zeta = 1.0
    s.model.table.assign(table0)
    st.v.assign(v_save)
    s.rhs(st)
    return out
print("t [us]  mode  kD  M6 rate  net rate (zeta 1)  net / M6 (paraffin: eta_num / eta = 98 at D = 2 um)", flush=True)
for t_k in [0.0, 3.2e-6, 6.4e-6]:
    if t_k > 0:
        sim.run(t_end=t_k)
    for mode in (1, 3, 6, 10):
        r = rates(mode)
        print(f"{sim.t*1e6:5.2f} {mode:3d} {2*np.pi*mode/L*D:.3f} {r[0.0]:+.4e} {r[1.0]:+.4e} {r[1.0]/r[0.0]:+.4f}", flush=True)
