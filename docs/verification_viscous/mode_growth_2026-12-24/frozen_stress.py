"""Is there a shear force from the arrangement alone? At the shear layer's late-time positions, all velocities set to
zero (and eta = 0, zeta = 0): the y-force on the half x in (0, L/2) against the viscous force eta dU/dx L_y at x = 0."""
import sys, numpy as np, warp as wp
wp.config.quiet = True
from warp_csph import Simulation, SolverConfig, scenes
from warp_csph.eos import ETA
from warp_csph.scenes.shear_layer import wrap_x
D = 2e-6; L = 120e-6; U0 = float(sys.argv[1]); scheme = sys.argv[2]
p = scenes.get("shear_layer").params(material_left="paraffin_liquid", material_right="paraffin_liquid", D=D,
                                     nx=int(round(L / D)), t_end=8e-6, U0=U0)
sim = Simulation(scenes.get("shear_layer").build(p), SolverConfig(scheme=scheme, zeta=1.0, csph_k="arrangement", muscl_k="arrangement"), device="cpu")
s, st = sim.solver, sim.state
mat = p.materials()[0]
table0 = s.model.table.numpy().copy()
Ly = 8 * D
for t_k in (0.0, 1.6e-6, 3.2e-6, 4.8e-6, 6.4e-6, 8e-6):
    if t_k > 0:
        sim.run(t_end=t_k)
    x = wrap_x(sim.field("x")[:, 0], p)
    vy = sim.field("vy")
    xs = st.x.numpy()[:, 0]
    v_save = st.v.numpy().copy()
    pf = sim.field("p")
    print(f"   p: mean {pf.mean():+.4e} min {pf.min():+.4e} max {pf.max():+.4e} Pa; column-mean p at |x| < 2D {pf[np.abs(x) < 2 * D].mean():+.4e}", flush=True)
    # velocity gradient at the interface x = 0 from the columns next to it
    sel = np.abs(x) < 2 * D
    dudx = np.polyfit(x[sel], vy[sel], 1)[0]
    tab = table0.copy(); tab[:, ETA] = 0.0
    s.model.table.assign(tab); z = s.config.zeta; s.config.zeta = 0.0
    st.v.zero_()
    s.rhs(st); s.rhs(st)
    dv = s.dv.numpy().copy(); m = st.m.numpy().copy()
    if len(sys.argv) > 3:  # the same arrangement with the pressure made uniform (its mean): the arrangement's share
        p_save = st.p.numpy().copy(); rho_save = st.rho.numpy().copy()
        st.rho.fill_(float(rho_save.mean())); s.rhs(st); s.rhs(st)
        dv_u = s.dv.numpy().copy(); xw0 = wrap_x(st.x.numpy()[:, 0], p)
        print(f"   uniform rho (its mean: p uniform): stress on the right half {float(np.sum(m[xw0 > 0] * dv_u[xw0 > 0, 1])) / Ly:+.4e} Pa", flush=True)
        st.rho.assign(rho_save)
    xw = wrap_x(st.x.numpy()[:, 0].copy(), p)
    right = (xw > 0)
    F = float(np.sum(m[right] * dv[right, 1])) / Ly  # per unit depth and per unit length along y: a stress [Pa]
    s.model.table.assign(table0); s.config.zeta = z; st.v.assign(v_save); s.rhs(st)
    print(f"t={sim.t*1e6:5.2f} us  arrangement shear stress on the right half {F:+.4e} Pa  viscous eta dU/dx {mat.eta*dudx:+.4e} Pa  ratio to the viscous force on the half, -2 eta dU/dx: {F/(-2*mat.eta*dudx) if dudx else float('nan'):+.4f}", flush=True)
