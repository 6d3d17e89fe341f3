"""The benchmark harness on tiny CPU cases: finite positive numbers, neighbour counts checked against a numpy
brute force, the plain-WCSPH baseline conserving momentum, the Warp-example baseline at equal neighbours,
and the ``bench`` sub-command through ``add_cli``."""

import argparse
import json
import math

import numpy as np
import pytest

from warp_csph import bench
from warp_csph.config import SolverConfig
from warp_csph.materials import load_material
from warp_csph.scenes import parse_overrides

SIZES = {2: (144,), 3: (512,)}  # 12 x 12 and 8 x 8 x 8 particles
ALPHA = 0.6  # SolverConfig's default


@pytest.fixture(scope="module")
def records():
    return bench.run_bench("cpu", dims=(2, 3), sizes=SIZES, steps=2, warmup=1, phase_steps=1)


def _positive_finite(x):
    return isinstance(x, int | float) and math.isfinite(x) and x > 0


def brute_force_mean_neighbors(dim, n_axis):
    """Mean count of j != i with minimum-image r_ij < 2 alpha (D_i + D_j), D = (m/rho)^(1/dim), in numpy."""
    scene = bench.case_scene(dim, n_axis)
    a = scene.validated_arrays()
    x = a["x"][:, :dim].astype(np.float64)
    L = scene.domain.lengths[:dim]
    D = (a["m"] / a["rho"]) ** (1.0 / dim)
    d = x[None, :, :] - x[:, None, :]
    d -= L * np.round(d / L)
    r = np.sqrt((d * d).sum(axis=-1))
    inside = r < 2.0 * ALPHA * (D[:, None] + D[None, :])
    np.fill_diagonal(inside, False)
    return inside.sum() / len(x)


def test_records_positive_and_finite(records):
    assert [(r["dim"], r["particles"]) for r in records] == [(2, 144), (3, 512)]
    for r in records:
        for key in ("particles", "mean_neighbors", "step_ms", "particle_steps_per_s", "pairs_per_s",
                    "mem_bytes_per_particle"):
            assert _positive_finite(r[key]), (key, r[key])
        assert r["scheme"] == "csph" and r["precision"] == "f32" and r["steps"] == 2
        assert r["pairs_per_s"] == pytest.approx(2 * r["mean_neighbors"] * r["particle_steps_per_s"])
        for name in ("neighbors", "contact", "eos", "integrate", "reorder"):
            assert _positive_finite(r["phases_ms"][name]), name
        assert math.isfinite(r["phases_ms"]["other"]) and r["phases_error"] is None
        assert set(r["passes"]) <= set(r["phases_ms"])  # every pass the solver lists was timed
        assert r["pair_passes_per_step"] >= 2
        # State + scratch + grid: at least 13 float32 scalars and 4 vec3 per particle
        assert r["mem_bytes_per_particle"] > 4 * (13 + 12)
        for name in ("wcsph", "warp_example"):
            b = r["baselines"][name]
            assert b["finite"], name
            for key in ("step_ms", "particle_steps_per_s", "pairs_per_s", "mean_neighbors"):
                assert _positive_finite(b[key]), (name, key)
            assert _positive_finite(r[f"ratio_{name}"])
        assert r["device"] == "cpu" and r["warp"] and r["date"]
        json.loads(bench.to_json(r))


@pytest.mark.parametrize("dim", [2, 3])
def test_mean_neighbors_match_brute_force(records, dim):
    r = next(r for r in records if r["dim"] == dim)
    expected = brute_force_mean_neighbors(dim, r["n_axis"])
    assert r["mean_neighbors_initial"] == pytest.approx(expected, rel=1e-3)
    assert r["mean_neighbors"] == pytest.approx(expected, rel=0.02)  # particles moved a little
    assert r["baselines"]["wcsph"]["mean_neighbors"] == pytest.approx(expected, rel=1e-3)


@pytest.mark.parametrize("dim", [2, 3])
def test_warp_example_at_equal_neighbors(records, dim):
    r = next(r for r in records if r["dim"] == dim)
    ex = r["baselines"]["warp_example"]
    assert ex["mean_neighbors"] == pytest.approx(r["mean_neighbors_initial"], rel=0.10)
    assert ex["smoothing_length_over_dx"] > 1.0


@pytest.mark.parametrize("dim, n_axis", [(2, 12), (3, 8)])
def test_wcsph_baseline_conserves_momentum(dim, n_axis):
    # float32, the precision it is benchmarked in (float64 measured 2e-16 of the gross exchange, f32 5e-8)
    scene = bench.case_scene(dim, n_axis)
    a = scene.validated_arrays()
    D = (a["m"] / a["rho"]) ** (1.0 / dim)
    b = bench.PlainWCSPH(a["x"], a["v"], a["m"], D, scene.domain.lengths, dim, load_material("water"),
                         precision="f32", reorder_every=2, device="cpu")
    p0 = b.momentum()
    gross = 0.0  # sum over steps of sum_i m_i |a_i| dt: the momentum the pair forces move around
    for _ in range(5):
        b.step()
        gross += float((b.m.numpy()[:, None] * np.abs(b.acc.numpy())).sum()) * b.dt
    assert gross > 0 and b.finite()
    assert np.abs(b.momentum() - p0).max() <= 1e-6 * gross


def test_cli_json_through_add_cli(capsys):
    ap = argparse.ArgumentParser(prog="warp-csph")
    sub = ap.add_subparsers(dest="command", required=True)
    bench.add_cli(sub)
    args = ap.parse_args(["bench", "--device", "cpu", "--dims", "2", "--sizes", "144", "--steps", "1",
                          "--warmup", "0", "--json"])
    assert args.func(args) == 0
    lines = [json.loads(line) for line in capsys.readouterr().out.strip().splitlines()]
    assert len(lines) == 1
    rec = lines[0]
    assert rec["device"] == "cpu" and rec["dim"] == 2 and rec["particles"] == 144
    assert rec["date"] and rec["warp"] and rec["ratio_wcsph"] > 0 and rec["ratio_warp_example"] > 0


def test_cli_table(capsys):
    ap = argparse.ArgumentParser(prog="warp-csph")
    bench.add_cli(ap.add_subparsers(dest="command"))
    args = ap.parse_args(["bench", "--device", "cpu", "--dims", "3", "--sizes", "512", "--steps", "1",
                          "--warmup", "0", "--no-baselines"])
    assert args.func(args) == 0
    out = capsys.readouterr().out
    assert "| 3 | water | csph | heun | f32 | 512 |" in out and "particle-steps/s" in out and "warp 1." in out


def test_sizes_and_bad_input():
    assert bench.parse_size("4k") == 4000 and bench.parse_size("16M") == 16_000_000
    assert bench.parse_size("1e6") == 10 ** 6 and bench.parse_size(512) == 512
    assert bench.n_per_axis(4_000_000, 3) == 159 and bench.n_per_axis(16_000_000, 2) == 4000
    assert bench.n_per_axis(10, 3) == 8
    with pytest.raises(argparse.ArgumentTypeError):
        bench.parse_size("lots")
    with pytest.raises(ValueError, match="scheme"):
        bench.run_bench("cpu", dims=(2,), sizes=(144,), schemes=("nope",))
    with pytest.raises(ValueError, match="steps"):
        bench.run_bench("cpu", dims=(2,), sizes=(144,), steps=0)


def test_loops_and_materials():
    # Given the three ways of launching the timed steps and the inviscid, viscous and elastic boxes
    recs = bench.run_bench("cpu", dims=(2,), sizes=(144,), steps=2, warmup=1, phase_steps=1, baselines=False,
                           materials=("water", "water_viscous", "aluminium"), loops=bench.LOOPS)
    # Then every case times every loop, the first giving step_ms, and the materials compile what they model
    assert [r["material"] for r in recs] == ["water", "water_viscous", "aluminium"]
    for r in recs:
        assert set(r["loop_ms"]) == set(bench.LOOPS) and r["step_ms"] == pytest.approx(r["loop_ms"]["graph"])
        assert all(_positive_finite(v) for v in r["loop_ms"].values())
        assert r["loop_modes"]["graph"] == "graph" and r["loop_modes"]["eager"] == "eager"
        assert r["syncs_per_step"] <= 1.0  # one read-back per batch and per reordering, none per step
        assert r["captures_timed"] == 0  # the warm-up captured the step: the timed batches only replay it
        assert _positive_finite(r["phases_ms"]["contact"]) and r["phases_error"] is None
    keys = [r["config"] for r in recs]
    assert keys[0] == keys[1] == keys[2]  # same solver options: the material alone changes the compiled path
    water, viscous, solid = (bench.case_scene(2, 12, m).materials for m in ("water", "water_viscous", "aluminium"))
    assert water["water"].eta == 0.0 and viscous["water"].eta > 0.0
    assert solid["aluminium"].shear_g > 0.0 and solid["aluminium"].yield_stress is None
    with pytest.raises(ValueError, match="material"):
        bench.case_scene(2, 12, "gold")


def test_leapfrog_cases_count_one_evaluation_per_step():
    # Given both integrators on the same tiny box
    recs = bench.run_bench("cpu", dims=(2,), sizes=(144,), steps=2, warmup=1, phase_steps=1, baselines=False,
                           integrators=("heun", "leapfrog"))
    heun, lf = recs
    # Then each is a case of its own, with its evaluations per step in the pair rate and the pass count
    assert (heun["integrator"], lf["integrator"]) == ("heun", "leapfrog")
    assert (heun["evaluations_per_step"], lf["evaluations_per_step"]) == (2, 1)
    assert lf["pairs_per_s"] == pytest.approx(lf["mean_neighbors"] * lf["particle_steps_per_s"])
    assert lf["pair_passes_per_step"] == heun["pair_passes_per_step"] / 2
    assert _positive_finite(lf["phases_ms"]["integrate"]) and lf["phases_error"] is None
    assert "| leapfrog |" in bench.table(recs)
    with pytest.raises(ValueError, match="integrator"):
        bench.run_bench("cpu", dims=(2,), sizes=(144,), steps=1, integrators=("euler",))


def test_solver_options_time_the_correction_passes(capsys):
    # Given the viscous box with MUSCL's correction, its k from the arrangement, through the CLI's --config
    ap = argparse.ArgumentParser(prog="warp-csph")
    bench.add_cli(ap.add_subparsers(dest="command"))
    args = ap.parse_args(["bench", "--device", "cpu", "--dims", "2", "--sizes", "144", "--steps", "1", "--warmup",
                          "1", "--no-baselines", "--scheme", "muscl", "--material", "water_viscous", "--config",
                          "zeta=1", "muscl_k=arrangement", "--json"])
    assert args.func(args) == 0
    rec = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    # Then the record carries the options, and the extra pair pass is listed and timed as a phase of its own
    assert rec["config"]["zeta"] == 1.0 and rec["config"]["muscl_k"] == "arrangement"
    assert "arrangement_k" in rec["passes"] and _positive_finite(rec["phases_ms"]["arrangement_k"])
    plain = bench.run_bench("cpu", dims=(2,), sizes=(144,), steps=1, warmup=1, phase_steps=1, baselines=False,
                            schemes=("muscl",), materials=("water_viscous",))[0]
    assert "arrangement_k" not in plain["passes"] and plain["pair_passes_per_step"] < rec["pair_passes_per_step"]
    # And a bad option is refused before any case runs, naming the field and the value
    with pytest.raises(ValueError, match="muscl_k.*'nope'"):
        bench.run_bench("cpu", dims=(2,), sizes=(144,), schemes=("muscl",), options={"muscl_k": "nope"})
    assert parse_overrides(SolverConfig, ["eta_num_k=0.1", "moment_correction=off"], what="the solver") == {
        "eta_num_k": 0.1, "moment_correction": False}  # 'float | None' and bool fields take their types
    with pytest.raises(ValueError, match="unknown parameter 'zetta' for the solver"):
        args = ap.parse_args(["bench", "--device", "cpu", "--sizes", "144", "--config", "zetta=1"])
        args.func(args)


def test_git_sha_names_the_code_measured(tmp_path):
    """The record's commit: None for a file git does not track (a copied tree inside another checkout, or no
    checkout at all), the commit for a clean tracked file, '-dirty' once its folder differs from the commit."""
    import shutil
    import subprocess

    if shutil.which("git") is None:
        pytest.fail("git is needed to check bench._git_sha")
    repo = tmp_path / "repo"
    (repo / "pkg").mkdir(parents=True)
    f = repo / "pkg" / "bench.py"
    f.write_text("x = 1\n")
    assert bench._git_sha(str(f)) is None  # tmp_path is in no checkout
    run = dict(cwd=repo, check=True, capture_output=True)
    subprocess.run(["git", "init", "-q"], **run)
    assert bench._git_sha(str(f)) is None  # in a checkout, not tracked
    subprocess.run(["git", "add", "pkg/bench.py"], **run)
    subprocess.run(["git", "-c", "user.name=t", "-c", "user.email=t@t", "commit", "-qm", "c"], **run)
    head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], **run, text=True).stdout.strip()
    assert bench._git_sha(str(f)) == head
    f.write_text("x = 2\n")
    assert bench._git_sha(str(f)) == head + "-dirty"


def test_kernel_times_aggregate_per_step_dearest_first():
    # Given timing records of two steps: a contact kernel twice per step, a fill once per step
    class Rec:
        def __init__(self, name, elapsed):
            self.name, self.elapsed = name, elapsed

    recs = [Rec("contact", 0.5), Rec("contact", 0.25), Rec("fill", 0.125), Rec("contact", 0.5),
            Rec("contact", 0.25), Rec("fill", 0.375)]
    # Then each name's ms and launches are divided by the steps, and the dearest comes first
    out = bench.aggregate_kernel_times(recs, steps=2)
    assert list(out) == ["contact", "fill"]
    assert out["contact"] == [0.75, 2.0] and out["fill"] == [0.25, 1.0]
    with pytest.raises(ValueError, match="steps"):
        bench.aggregate_kernel_times(recs, steps=0)


def test_kernel_steps_on_the_cpu_record_nothing_and_refuse_negative():
    # Warp records no activity on the CPU: the record says so by an empty split and 0 steps, not by zeros
    rec = bench.run_bench("cpu", dims=(2,), sizes=(144,), steps=1, warmup=1, phase_steps=0, baselines=False,
                          kernel_steps=2)[0]
    assert rec["kernels_ms"] == {} and rec["kernel_steps"] == 0 and rec["kernels_sum_ms"] is None
    sim = bench.Simulation(bench.case_scene(2, 12), SolverConfig(), device="cpu")
    assert bench.kernel_times(sim, 2) == {}
    with pytest.raises(ValueError, match="kernel_steps must be >= 0, got -1"):
        bench.run_bench("cpu", dims=(2,), sizes=(144,), kernel_steps=-1)


def test_kernel_table_lists_the_dearest_kernels_and_the_time_between():
    # Given one record with a kernel split and one without (the CPU's)
    rec = {"dim": 2, "scheme": "csph", "integrator": "leapfrog", "particles": 1000, "step_ms": 1.0,
           "kernels_sum_ms": 0.75, "kernels_ms": {"contact": [0.5, 1.0], "close": [0.25, 1.0]}}
    cpu = dict(rec, kernels_ms={}, kernels_sum_ms=None)
    out = bench.kernel_table([rec, cpu], top=1)
    # Then only the dearest kernel of the first is listed, with its share, and the 0.25 ms between kernels
    assert "| contact | 0.5 | 1.00 | 50.0 % |" in out and "close" not in out
    assert "between kernels 0.25 ms" in out and out.count("N = 1000") == 1
    assert bench.kernel_table([cpu]) == ""
