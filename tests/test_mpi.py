"""MPI domain decomposition (warp_csph.distributed): pure functions without MPI, then runs under
``mpiexec -n 2`` / ``-n 3`` on the CPU (float64) compared with one rank.

Tolerance of the comparisons, 1e-12 relative to each field's largest magnitude: a rank sums a particle's
neighbours in the order of its own hash grid, so every right-hand side differs from one rank's in the last
bits (~1e-16 relative); over the runs' 20–60 steps this grows to at most ~3e-14 (measured), while a missing or
wrong ghost changes the fields by ~1e-3 relative or more within one step. Conservation: mass, momentum and
energy are conserved by the scheme to round-off (antisymmetric pair terms, passes.py); the totals are global
float64 sums, so their drift is bounded by ~1e-13 relative.

The mpiexec of the ``mpich`` PyPI package (the test extra) sits next to the Python executable; the runs are
subprocesses, so pytest-xdist workers never initialise MPI themselves.
"""

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from warp_csph import distributed as dist

ROOT = Path(__file__).resolve().parents[1]
CASE = ROOT / "tests" / "mpi_case.py"
RTOL = 1e-12


# --------------------------------------------------------------------------- pure functions (no MPI)
def test_split_axis_is_the_longest_edge_within_dim():
    assert dist.split_axis([1.0, 3.0, 9.0], 2) == 1
    assert dist.split_axis([2.0, 0.0, 0.0], 1) == 0
    assert dist.split_axis([1.0, 1.0, 1.0], 3) == 0


def test_slab_cuts_balance_particle_counts():
    # Given a clustered distribution (70 % of the particles in the first tenth of the box)
    rng = np.random.default_rng(1)
    x = np.concatenate([rng.uniform(0.0, 0.1, 700), rng.uniform(0.1, 1.0, 300)])
    # When
    cuts = dist.slab_cuts(x, 3, 0.0, 1.0)
    owner = dist.slab_owner(x, cuts)
    # Then: ends are the box, cuts increase, counts differ by at most one, no particle on a cut
    assert cuts[0] == 0.0 and cuts[-1] == 1.0 and np.all(np.diff(cuts) > 0)
    counts = np.bincount(owner, minlength=3)
    assert counts.max() - counts.min() <= 1, counts
    assert not np.isin(x, cuts).any()


def test_slab_owner_clips_outside_the_box():
    cuts = np.array([0.0, 0.4, 0.7, 1.0])
    assert dist.slab_owner([-0.5, 0.0, 0.39, 0.4, 0.69, 0.7, 0.99, 1.7], cuts).tolist() == [0, 0, 0, 1, 1, 2, 2, 2]
    assert dist.slab_interval(cuts, 0, periodic=False) == (-np.inf, 0.4)
    assert dist.slab_interval(cuts, 2, periodic=False) == (0.7, np.inf)
    assert dist.slab_interval(cuts, 0, periodic=True) == (0.0, 0.4)


def test_halo_select_without_period():
    x = np.array([0.05, 0.35, 0.45, 0.55, 0.62, 0.95])
    idx, shift = dist.halo_select(x, 0.4, 0.6, 0.06)
    # 0.35 is within 0.06 below the slab, 0.62 within 0.06 above; 0.45, 0.55 are inside the slab
    assert idx.tolist() == [1, 4] and shift.tolist() == [0.0, 0.0]


def test_halo_select_with_periodic_shift():
    # Given the slab [0, 0.2) of a periodic axis of length 1 and a halo 0.1 wide
    x = np.array([0.05, 0.15, 0.25, 0.5, 0.85, 0.95])
    # When
    idx, shift = dist.halo_select(x, 0.0, 0.2, 0.1, length=1.0)
    # Then: 0.25 is a plain neighbour; 0.95 is one through the wrap (its image 0.95 - 1 = -0.05 lies in the
    # halo), 0.85 (image -0.15) is too far
    assert idx.tolist() == [2, 5]
    assert shift.tolist() == [0.0, -1.0]
    # and the slab at the top end gets the bottom particles shifted by +L
    idx, shift = dist.halo_select(x, 0.8, 1.0, 0.1, length=1.0)
    assert idx.tolist() == [0] and shift.tolist() == [1.0]


def test_halo_select_takes_each_particle_once():
    # a halo wider than half the rest of the box: a particle near both ends of the slab is sent once
    x = np.linspace(0.005, 0.995, 100)
    idx, _ = dist.halo_select(x, 0.0, 0.5, 0.3, length=1.0)
    assert len(idx) == len(set(idx.tolist()))
    assert set(idx.tolist()) == set(np.nonzero(x >= 0.5)[0].tolist())  # 0.5..0.8 above, 0.7..1 via the wrap


def test_balance_stats():
    rep = dist.balance_stats([10, 20, 30], [1.0, 1.0, 4.0])
    assert rep["particles"] == [10, 20, 30]
    assert rep["imbalance_particles"] == pytest.approx(1.5)
    assert rep["imbalance_time"] == pytest.approx(2.0)


def test_world_is_none_outside_mpirun(monkeypatch):
    for key in ("PMI_RANK", "PMI_SIZE", "OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "MPI_LOCALNRANKS", "HYDRA_CONTROL_FD"):
        monkeypatch.delenv(key, raising=False)
    assert dist.world() is None
    sentinel = object()
    assert dist.maybe_distribute(sentinel) is sentinel


@pytest.mark.parametrize("scene, opts", [("shock_tube", {"n": 60}), ("shear_layer", {"nx": 16, "ny": 8})])
def test_owned_cfl_matches_contact_pass(scene, opts):
    """The restated CFL rule over all particles (no ghosts) gives the contact pass's dt_min bit for bit."""
    from warp_csph import scenes
    from warp_csph.config import SolverConfig
    from warp_csph.simulation import Simulation

    entry = scenes.get(scene)
    sim = Simulation(entry.build(entry.params(**opts)), SolverConfig(precision="f64"), device="cpu")
    sim.run(steps=3)  # a flow that has started: velocity differences and accelerations are non-zero
    sim.solver.rhs(sim.state)
    expected = float(sim.solver.dt_min.numpy()[0])
    assert dist.owned_cfl_dt(sim.solver, sim.state, sim.state.n) == expected
    assert np.isfinite(expected) and expected > 0.0


# --------------------------------------------------------------------------- under mpiexec
def mpiexec() -> str:
    """mpiexec next to this Python (the mpich wheel of the test extra), else the one on PATH."""
    here = Path(sys.executable).parent / "mpiexec"
    found = str(here) if here.exists() else shutil.which("mpiexec")
    assert found, "no mpiexec: install the test extra (mpich, mpi4py) or an MPI runtime"
    return found


def _env():
    env = dict(os.environ)
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    for key in ("PMI_RANK", "PMI_SIZE", "PMI_FD", "HYDRA_CONTROL_FD"):  # never inherit an outer MPI launch
        env.pop(key, None)
    return env


def _launch(ranks: int, args: list, cwd, timeout: float = 120.0) -> subprocess.CompletedProcess:
    cmd = [sys.executable, *args]
    if ranks > 1:
        cmd = [mpiexec(), "-n", str(ranks), *cmd]
        if "Open MPI" in subprocess.run([mpiexec(), "--version"], capture_output=True, text=True).stdout:
            cmd.insert(1, "--oversubscribe")
    out = subprocess.run(cmd, cwd=cwd, env=_env(), capture_output=True, text=True, timeout=timeout)
    assert out.returncode == 0, f"{' '.join(cmd)} failed:\n{out.stdout[-3000:]}\n{out.stderr[-3000:]}"
    return out


def _case(case: str, steps: int, ranks: int, tmp_path) -> dict:
    path = tmp_path / f"{case}_{ranks}.npz"
    _launch(ranks, [str(CASE), case, str(steps), str(path)], tmp_path)
    with np.load(path) as f:
        return dict(f)


def _assert_same(one: dict, many: dict):
    assert many["steps"] == one["steps"]
    assert many["t"] == pytest.approx(one["t"], rel=RTOL)
    assert np.array_equal(many["final_pid"], np.arange(len(one["final_pid"])))  # every pid exactly once, in order
    for k in ("x", "v", "rho", "E", "p"):
        a, b = one[f"final_{k}"], many[f"final_{k}"]
        scale = np.abs(a).max()
        assert np.abs(b - a).max() <= RTOL * scale, (k, np.abs(b - a).max() / scale)
        # the run did something well above the tolerance (else the comparison would prove nothing)
    moved = max(np.abs(one["final_v"] - one["initial_v"]).max() / np.abs(one["final_v"]).max(),
                np.abs(one["final_rho"] - one["initial_rho"]).max() / np.abs(one["final_rho"]).max())
    assert moved > 1e-4, moved


def _assert_conserved(res: dict):
    assert res["end_mass"] == pytest.approx(res["start_mass"], rel=1e-14)
    assert res["end_energy"] == pytest.approx(res["start_energy"], rel=1e-13)
    # momentum relative to the momentum scale sqrt(2 M E) (Simulation.conservation)
    scale = np.sqrt(2.0 * res["start_mass"] * abs(res["start_energy"]))
    assert np.abs(res["end_momentum"] - res["start_momentum"]).max() <= 1e-13 * scale


@pytest.mark.parametrize("case, steps, ranks", [("shock_csph", 40, 2), ("shock_csph", 40, 3), ("shock_muscl", 40, 3),
                                                ("shear_csph", 20, 2), ("shear_muscl", 20, 3),
                                                ("shock_csph_lf", 40, 3), ("shock_muscl_lf", 40, 2),
                                                ("shear_csph_lf", 20, 3), ("shear_muscl_lf", 20, 2),
                                                ("piston_muscl", 40, 3), ("piston_muscl_lf", 40, 3)])
def test_mpi_run_matches_one_rank(case, steps, ranks, tmp_path):
    # Given the same scene on one rank and on `ranks` ranks, When both take `steps` steps
    one = _case(case, steps, 1, tmp_path)
    many = _case(case, steps, ranks, tmp_path)
    # Then the fields agree to round-off and the global totals are conserved
    _assert_same(one, many)
    _assert_conserved(many)
    assert sum(many["counts"]) == len(one["final_pid"])


@pytest.mark.parametrize("case", ["advect", "advect_lf"])
def test_mpi_migration_through_slabs_and_the_periodic_wrap(case, tmp_path):
    # Given a sound wave moving at Mach 1.7 through a periodic box on 3 ranks (recut every 7 steps; Heun, and
    # the leapfrog, whose kept derivatives migrate with their particles)
    one = _case(case, 60, 1, tmp_path)
    many = _case(case, 60, 3, tmp_path)
    # Then particles did migrate (0.6 of the box length is crossed), none was lost or duplicated,
    assert many["migrated"] > 50
    assert sum(many["counts"]) == 120 and max(many["counts"]) - min(many["counts"]) <= 20
    # and the result is one rank's to round-off, with mass, momentum and energy conserved
    _assert_same(one, many)
    _assert_conserved(many)


def test_cli_under_mpiexec_one_file_and_restart_with_other_ranks(tmp_path):
    """``warp-csph run`` under mpiexec -n 2 writes one VTKHDF file equal to one rank's, a JSON summary with the
    load-balance report, and a gathered checkpoint that one rank and three ranks continue to the same end."""
    from warp_csph.io_vtkhdf import VTKHDFReader

    base = ["-m", "warp_csph", "run", "shock_tube", "--set", "n=60", "--device", "cpu", "--t-end", "0.02",
            "--output-interval", "0.01", "--json"]
    _launch(1, [*base, "--out", "one.vtkhdf"], tmp_path)
    out = _launch(2, [*base, "--out", "two.vtkhdf", "--checkpoint-every", "10", "--checkpoint", "two.ckpt.h5"],
                  tmp_path)
    summary = json.loads(out.stdout.strip().splitlines()[-1])  # rank 0 alone prints
    assert summary["mpi"]["ranks"] == 2 and summary["status"] == "ok"
    frames = summary["mpi"]["frames"]
    assert len(frames) == 3 and all(sum(f["particles"]) == summary["particles"] for f in frames)
    assert all(len(f["compute_s"]) == 2 for f in frames)
    assert "load balance" in out.stderr
    with VTKHDFReader(tmp_path / "one.vtkhdf") as a, VTKHDFReader(tmp_path / "two.vtkhdf") as b:
        assert a.n_steps == b.n_steps == 3
        assert np.allclose(a.times, b.times, rtol=RTOL, atol=0)
        pa, fa = a.frame(a.n_steps - 1)
        pb, fb = b.frame(b.n_steps - 1)
        assert np.array_equal(fb["pid"], np.arange(len(fb["pid"])))  # original particle order
        assert np.abs(pb - pa).max() <= RTOL * np.abs(pa).max()
        for k in ("rho", "v", "p", "e"):
            assert np.abs(fb[k] - fa[k]).max() <= RTOL * np.abs(fa[k]).max(), k
    # the gathered checkpoint (written at the end, t = 0.02) continues on one and on three ranks alike
    cont = ["-m", "warp_csph", "run", "--restart", "two.ckpt.h5", "--device", "cpu", "--until", "0.03", "--json"]
    r1 = json.loads(_launch(1, cont, tmp_path).stdout.strip().splitlines()[-1])
    r3 = json.loads(_launch(3, cont, tmp_path).stdout.strip().splitlines()[-1])
    assert r1["t"] == pytest.approx(0.03) and r3["t"] == pytest.approx(r1["t"], rel=RTOL)
    assert r3["steps"] == r1["steps"] and r3["mpi"]["ranks"] == 3
    for k in ("rho_L1", "u_L1", "p_L1", "e_L1"):
        assert r3["errors"][k] == pytest.approx(r1["errors"][k], rel=1e-10), k
    assert abs(r3["conservation"]["drift"]["energy"]) < 1e-13


def test_mpi_scaling_app_prints_both_tables(tmp_path):
    out = subprocess.run([sys.executable, str(ROOT / "apps" / "mpi_scaling.py"), "--ranks", "1", "2", "--steps", "2",
                          "--nx", "16", "--ny", "8"], cwd=tmp_path, env=_env(), capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0, out.stderr[-3000:]
    rows = [line for line in out.stdout.splitlines() if line.startswith("| strong") or line.startswith("| weak")]
    assert len(rows) == 4
    # strong: 16 x 8 on both; weak: max(16, nx R / 2) x 8, i.e. also 16 x 8 for R = 1 and 2 at this size
    assert [int(r.split("|")[3]) for r in rows] == [128, 128, 128, 128]


def test_unsupported_configurations_are_refused_by_name():
    """Bodies, MUSCL's reconstruction-following k (whose step limit owned_cfl does not restate), CSPH's
    arrangement k (a ghost's neighbourhood is partial) and particle shifting (not measured across a cut) are refused
    before any communication."""
    from warp_csph import scenes
    from warp_csph.config import SolverConfig
    from warp_csph.simulation import Simulation

    layer = scenes.get("shear_layer")
    cfg = SolverConfig(scheme="muscl", zeta=1.0, muscl_k="reconstruction")
    sim = Simulation(layer.build(layer.params(nx=16, ny=8)), cfg, device="cpu")
    with pytest.raises(ValueError, match="muscl_k='reconstruction' is not supported under MPI"):
        dist.SolverMPI(sim.model, sim.config, None, 0, [0.0])
    sim = Simulation(layer.build(layer.params(nx=16, ny=8)), SolverConfig(zeta=1.0, csph_k="arrangement"), device="cpu")
    with pytest.raises(ValueError, match="csph_k='arrangement' is not supported under MPI"):
        dist.SolverMPI(sim.model, sim.config, None, 0, [0.0])
    cfg = SolverConfig(scheme="muscl", integrator="leapfrog", shifting=2.0)
    sim = Simulation(layer.build(layer.params(nx=16, ny=8)), cfg, device="cpu")
    with pytest.raises(ValueError, match="shifting=2.0 is not supported under MPI"):
        dist.SolverMPI(sim.model, sim.config, None, 0, [0.0])
    cyl = scenes.get("cylinder_array")
    sim = Simulation(cyl.build(cyl.params(n=20, c0_factor=0.01)), SolverConfig(), device="cpu")
    with pytest.raises(ValueError, match="rigid bodies or walls are not supported under MPI"):
        dist.SolverMPI(sim.model, sim.config, None, 0, [0.0])

