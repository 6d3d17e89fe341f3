"""The example scripts in apps/ run at tiny size and produce their outputs."""

import runpy
import sys

import pytest

from warp_csph.config import SolverConfig


def _run_app(path, argv, monkeypatch):
    monkeypatch.setattr(sys, "argv", [path, *argv])
    runpy.run_path(path, run_name="__main__")


def test_shock_tube_app_plots(tmp_path, monkeypatch, capsys):
    png = tmp_path / "st.png"
    _run_app("apps/shock_tube.py", ["--set", "n=60", "--set", "t_end=0.05", "--plot", str(png)], monkeypatch)
    out = capsys.readouterr().out
    assert "csph:" in out and "muscl:" in out and png.stat().st_size > 5000


def test_resolution_sweep_app_prints_table(monkeypatch, capsys):
    _run_app("apps/resolution_sweep.py", ["--sizes", "40", "80", "--continuity", "contact", "--setup", "equal_mass"],
             monkeypatch)
    rows = [line for line in capsys.readouterr().out.splitlines() if line.startswith("| contact")]
    assert len(rows) == 2
    # errors fall with resolution
    l1 = [float(r.split("|")[6]) for r in rows]
    assert l1[1] < l1[0]


def test_rotating_cylinder_app_writes_json_and_plot(tmp_path, monkeypatch):
    """Tiny run of every variant; MUSCL with L^-1 keeps more spin than CSPH (which the contact brakes)."""
    import json

    _run_app("apps/rotating_cylinder.py", ["--n-radius", "5", "--turns", "0.01", "--samples", "2", "--out", str(tmp_path)],
             monkeypatch)
    data = json.loads((tmp_path / "rotating_cylinder.json").read_text())
    assert len(data["variants"]) == 5 and (tmp_path / "rotating_cylinder.png").stat().st_size > 5000
    by = {(v["scheme"], v["normalisation"], v["transverse_impedance"]): v for v in data["variants"]}
    assert by[("muscl", True, "longitudinal")]["omega_err"] > by[("csph", True, "longitudinal")]["omega_err"]


def test_cylinder_array_app_writes_json_and_plot(tmp_path, monkeypatch, capsys):
    """Two short runs (zeta 0 and 1); the JSON rows carry the drag error and the run's size and time, and every
    sample is printed as it is taken (a run stopped by a time limit keeps them in its log)."""
    import json

    _run_app("apps/cylinder_array.py", ["--n", "16", "--zeta", "0", "1", "--t-visc", "0.02", "--samples", "2",
                                        "--alpha", "0.65", "--out", str(tmp_path)], monkeypatch)
    printed = [line for line in capsys.readouterr().out.splitlines() if line.startswith("sample ")]
    rows = json.loads((tmp_path / "cylinder_array.json").read_text())["rows"]
    assert len(printed) == 4 and printed[-1].startswith("sample 2/2 t=")
    assert float(printed[-1].split("U=")[1].split()[0]) == pytest.approx(rows[-1]["history"]["U"][-1], rel=1e-6)
    assert [r["zeta"] for r in rows] == [0.0, 1.0] and all(r["steps"] > 0 and r["wall_s"] > 0 for r in rows)
    assert all(r["muscl_k"] == SolverConfig.muscl_k and r["muscl_gradient"] == SolverConfig.muscl_gradient
               and r["shifting"] == SolverConfig.shifting and r["near_body"] == SolverConfig.near_body
               and r["kernel"] == SolverConfig.kernel and r["alpha"] == 0.65
               for r in rows)  # the run's settings, as the solver got them, are recorded with it
    assert all(r["K_err"] == pytest.approx(r["K"] / r["K_exact"] - 1.0) and r["status"] == "ok" for r in rows)
    assert (tmp_path / "cylinder_array.png").stat().st_size > 5000


def test_cylinder_array_app_keeps_a_diverged_case_and_goes_on(tmp_path, monkeypatch, capsys):
    """A case that diverges (here a stand-in for drag_history: two samples, then the runaway check's error) gives a
    row with its status and the samples taken, no K, and the next case still runs; the JSON and the plot are written."""
    import json

    from warp_csph.scenes import cylinder_array as ca
    from warp_csph.solver import RunawayError

    def diverging(sim, p, samples=20, on_sample=None):
        for k in (1, 2):
            on_sample(k, (k * 1e-6, 1e-3 * k, 2e-3 * k))
        raise RunawayError("particle 3 moved at 1 m/s at step 7, t = 2e-06 s", step=7, time=2e-6, particle=3)

    monkeypatch.setattr(ca, "drag_history", diverging)
    _run_app("apps/cylinder_array.py", ["--n", "16", "--zeta", "0", "1", "--t-visc", "0.02", "--out", str(tmp_path)],
             monkeypatch)
    rows = json.loads((tmp_path / "cylinder_array.json").read_text())["rows"]
    assert [r["zeta"] for r in rows] == [0.0, 1.0]
    assert all(r["status"].startswith("diverged: particle 3 moved") and "K" not in r for r in rows)
    assert all(r["history"]["F"] == [1e-3, 2e-3] for r in rows)
    assert capsys.readouterr().out.count("diverged: particle 3 moved") == 2
    assert (tmp_path / "cylinder_array.png").stat().st_size > 5000


def test_dam_break_app_writes_errors_at_the_data_points(tmp_path, monkeypatch):
    """A tiny column collapse to T = 1 (n = 6, zeta 0 and 1): one data point inside the run (T = 0.849), its signed
    error is the largest and the mean error of that run, and Z(T) starts at the column's width (Z = 1)."""
    import json

    _run_app("apps/dam_break.py", ["--n", "6", "--zeta", "0", "1", "--T-end", "1.0", "--out", str(tmp_path)], monkeypatch)
    data = json.loads((tmp_path / "dam_break.json").read_text())
    assert [r["zeta"] for r in data["runs"]] == [0.0, 1.0] and data["no_slip"]
    for r in data["runs"]:
        assert r["T_data"] == [0.849] and r["Z_err"][0] == pytest.approx(r["Z_max_err"]) == pytest.approx(r["Z_mean_err"])
        assert r["history"][0][1] == pytest.approx(1.0, abs=1.0 / 6) and r["steps"] > 0
    assert (tmp_path / "dam_break.png").stat().st_size > 5000


def test_dam_break_app_passes_the_sound_speed(tmp_path, monkeypatch):
    """--mach-factor reaches the scene: twice the water's c0 halves the acoustic step (the limit here: water's
    viscous step is ~1e4x longer), so a run to the same T takes twice the steps (within 5 %: the flow speed adds
    to c0 in the signal speed), and the JSON records the factor."""
    import json

    steps = {}
    for mach in (10.0, 20.0):
        out = tmp_path / f"m{mach:g}"
        _run_app("apps/dam_break.py", ["--n", "6", "--zeta", "0", "--T-end", "0.5", "--mach-factor", f"{mach:g}",
                                       "--out", str(out)], monkeypatch)
        data = json.loads((out / "dam_break.json").read_text())
        assert data["mach_factor"] == mach
        steps[mach] = data["runs"][0]["steps"]
    assert steps[20.0] / steps[10.0] == pytest.approx(2.0, rel=0.05)


@pytest.mark.parametrize("app, argv, message", [
    ("dam_break", ["--n", "6", "--zeta", "0", "--mach-factor", "-1"], "dam_break.mach_factor must be finite and > 0, got -1.0"),
    ("tin_jets", ["--n-lambda", "-4"], "tin_jets.n_lambda must be an integer >= 8, got -4"),
    ("shock_tube", ["--set", "n=-5"], "shock_tube.n must be an integer >= 10, got -5"),
    ("shear_similarity", ["--D", "-1"], "shear_layer.D must be finite and > 0, got -1.0"),
])
def test_apps_refuse_bad_input_with_the_field_and_status_2(app, argv, message, tmp_path, monkeypatch, capsys):
    """A scene parameter out of range reaches the user as one line naming it (exit status 2), not a traceback."""
    out = ["--out", str(tmp_path)] if app != "shock_tube" else []
    with pytest.raises(SystemExit) as done:
        _run_app(f"apps/{app}.py", argv + out, monkeypatch)
    assert done.value.code == 2
    assert f"{app}: error: {message}" in capsys.readouterr().err
