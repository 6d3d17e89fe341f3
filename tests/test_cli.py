"""The command line: scenes listing, headless runs with a JSON summary, errors for bad input."""

import json
import subprocess
import sys

import pytest

from warp_csph.cli import main
from warp_csph.io_vtkhdf import VTKHDFReader


def test_scenes_lists_registered_scenes(capsys):
    assert main(["scenes", "--params"]) == 0
    out = capsys.readouterr().out
    assert "shock_tube" in out and "periodic_box" in out and "rho_l = 1.0" in out


def test_run_json_summary_and_output(tmp_path, capsys):
    out = tmp_path / "sod.vtkhdf"
    code = main(["run", "shock_tube", "--set", "n=100", "--set", "t_end=0.1", "--device", "cpu", "--json",
                 "--out", str(out), "--output-interval", "0.05"])
    assert code == 0
    summary = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert summary["scene"] == "shock_tube" and summary["device"] == "cpu" and summary["precision"] == "f64"
    assert summary["parameters"]["n"] == 100 and summary["steps"] > 0 and summary["wall_s"] > 0
    assert summary["t"] == pytest.approx(0.1)
    assert set(summary["errors"]) == {"rho_L1", "u_L1", "p_L1", "e_L1"} and summary["errors"]["rho_L1"] < 0.1
    with VTKHDFReader(out) as r:
        assert r.n_steps == 3 and r.times[-1] == pytest.approx(0.1)
        assert r.attrs["scene"] == "shock_tube"


@pytest.mark.parametrize("argv, message", [
    (["run", "nope"], "unknown scene 'nope'"),
    (["run", "shock_tube", "--set", "bogus=1"], "unknown parameter 'bogus'"),
    (["run", "shock_tube", "--set", "rho_l=-1"], "shock_tube.rho_l must be > 0, got -1.0"),
    (["run", "shock_tube", "--set", "gamma=1"], "shock_tube.gamma must be > 1"),
    (["run", "shock_tube", "--set", "p_r=nan"], "shock_tube.p_r must be finite"),
    (["run", "shock_tube", "--set", "n"], "--set expects key=value"),
    (["run", "shock_tube", "--cfl", "2"], "cfl must be in (0, 1]"),
])
def test_bad_input_exits_2_naming_the_field(argv, message, capsys):
    assert main(argv + ["--device", "cpu"]) == 2
    assert message in capsys.readouterr().err


def test_python_m_entry_point():
    res = subprocess.run([sys.executable, "-m", "warp_csph", "scenes"], capture_output=True, text=True, timeout=120)
    assert res.returncode == 0 and "shock_tube" in res.stdout
