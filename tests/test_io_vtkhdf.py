"""Tests for warp_csph.io_vtkhdf (temporal VTKHDF PolyData output)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import h5py
import numpy as np
import pytest

from warp_csph.io_vtkhdf import VTKHDFReader, VTKHDFWriter

REPO_ROOT = Path(__file__).resolve().parents[1]
NS = [7, 4, 9, 0, 5]  # particle counts per frame (particles removed / added)


def make_frame(k: int, n: int):
    rng = np.random.default_rng(100 + k)
    pts = rng.normal(size=(n, 3))
    fields = {
        "rho": rng.random(n) * 1000.0,                # scalar float
        "vel": rng.normal(size=(n, 3)),               # vector float
        "stress": rng.normal(size=(n, 6)),            # 6-component float
        "id": np.arange(n, dtype=np.int64) + 10 * k,  # int64
        "material": (np.arange(n) % 3).astype(np.int32),
    }
    return 0.25 * k, pts, fields


def write_file(path, ns=NS, **kw):
    with VTKHDFWriter(path, **kw) as w:
        for k, n in enumerate(ns):
            w.write_frame(*make_frame(k, n))
    return path


@pytest.mark.parametrize("precision", [np.float32, np.float64])
@pytest.mark.parametrize("compression", [None, "gzip"])
def test_round_trip(tmp_path, precision, compression):
    attrs = {
        "code": "warp_csph",
        "dx": 0.01,
        "n_steps": 42,
        "config": {"kernel": "wendland", "h": [0.1, 0.2], "flags": {"a": True}},
        "note": None,
        "names": ["a", "bc"],
        "gravity": [0.0, 0.0, -9.81],
    }
    path = write_file(tmp_path / "rt.vtkhdf", attrs=attrs, precision=precision,
                      compression=compression)
    with VTKHDFReader(path) as r:
        assert r.n_steps == len(NS)
        assert len(r) == len(NS)
        np.testing.assert_array_equal(r.times, 0.25 * np.arange(len(NS)))
        assert r.times.dtype == np.float64
        assert set(r.field_names) == {"rho", "vel", "stress", "id", "material"}
        a = r.attrs
        assert a["code"] == "warp_csph" and a["dx"] == 0.01 and a["n_steps"] == 42
        assert a["config"] == attrs["config"]
        assert a["note"] is None
        assert a["names"] == ["a", "bc"]
        np.testing.assert_array_equal(a["gravity"], attrs["gravity"])
        for k, n in enumerate(NS):
            _, pts_ref, f_ref = make_frame(k, n)
            pts, f = r.frame(k)
            assert r.n_points(k) == n
            assert pts.shape == (n, 3) and pts.dtype == np.dtype(precision)
            np.testing.assert_array_equal(pts, pts_ref.astype(precision))
            assert set(f) == set(f_ref)
            for name in ("rho", "vel", "stress"):
                assert f[name].dtype == np.dtype(precision)
                assert f[name].shape == f_ref[name].shape
                np.testing.assert_array_equal(f[name], f_ref[name].astype(precision))
            assert f["id"].dtype == np.int64 and f["material"].dtype == np.int32
            np.testing.assert_array_equal(f["id"], f_ref["id"])
            np.testing.assert_array_equal(f["material"], f_ref["material"])
        # negative index = from the end
        np.testing.assert_array_equal(r.frame(-1)[0], r.frame(len(NS) - 1)[0])
        with pytest.raises(IndexError):
            r.frame(len(NS))


def test_layout_matches_spec(tmp_path):
    """Check the raw HDF5 layout against the VTKHDF temporal PolyData spec."""
    path = write_file(tmp_path / "spec.vtkhdf", precision=np.float64)
    S = len(NS)
    n = np.array(NS, dtype=np.int64)
    before = np.concatenate([[0], np.cumsum(n)[:-1]])  # points/cells before step s
    with h5py.File(path, "r") as f:
        root = f["VTKHDF"]
        ver = root.attrs["Version"]
        assert ver.dtype == np.int64 and ver.tolist() == [2, 2]
        typ_id = root.attrs.get_id("Type")
        assert typ_id.get_type().get_class() == h5py.h5t.STRING
        assert not typ_id.get_type().is_variable_str()  # fixed-length string
        assert root.attrs["Type"] == b"PolyData"

        assert root["NumberOfPoints"].dtype == np.int64
        np.testing.assert_array_equal(root["NumberOfPoints"][()], n)
        assert root["Points"].shape == (n.sum(), 3)
        assert root["Points"].dtype == np.float64
        assert root["Points"].chunks is not None and root["Points"].maxshape[0] is None

        v = root["Vertices"]
        np.testing.assert_array_equal(v["NumberOfCells"][()], n)
        np.testing.assert_array_equal(v["NumberOfConnectivityIds"][()], n)
        assert v["Offsets"].shape == ((n + 1).sum(),)
        np.testing.assert_array_equal(
            v["Offsets"][()], np.concatenate([np.arange(k + 1) for k in NS]))
        np.testing.assert_array_equal(
            v["Connectivity"][()], np.concatenate([np.arange(k) for k in NS]))
        for name in ("Offsets", "Connectivity", "NumberOfCells", "NumberOfConnectivityIds"):
            assert v[name].dtype == np.int64
        for topo in ("Lines", "Polygons", "Strips"):
            g = root[topo]
            np.testing.assert_array_equal(g["NumberOfCells"][()], np.zeros(S))
            np.testing.assert_array_equal(g["NumberOfConnectivityIds"][()], np.zeros(S))
            np.testing.assert_array_equal(g["Offsets"][()], np.zeros(S))  # one 0 per step
            assert g["Connectivity"].shape == (0,) and g["Connectivity"].dtype == np.int64

        st = root["Steps"]
        assert int(st.attrs["NSteps"]) == S
        assert st["Values"].dtype == np.float64
        np.testing.assert_array_equal(st["Values"][()], 0.25 * np.arange(S))
        np.testing.assert_array_equal(st["PartOffsets"][()], np.arange(S))
        np.testing.assert_array_equal(st["NumberOfParts"][()], np.ones(S))
        np.testing.assert_array_equal(st["PointOffsets"][()], before)
        expected4 = np.zeros((S, 4), dtype=np.int64)
        expected4[:, 0] = before
        assert st["CellOffsets"].shape == (S, 4)
        np.testing.assert_array_equal(st["CellOffsets"][()], expected4)
        np.testing.assert_array_equal(st["ConnectivityIdOffsets"][()], expected4)
        assert set(st["PointDataOffsets"]) == set(root["PointData"])
        for name in root["PointData"]:
            np.testing.assert_array_equal(st["PointDataOffsets"][name][()], before)
            assert root["PointData"][name].shape[0] == n.sum()
        assert root["PointData"]["stress"].shape == (n.sum(), 6)

        # reading step s the way the spec prescribes gives the frame back
        for s, ns in enumerate(NS):
            po = st["PointOffsets"][s]
            np.testing.assert_array_equal(root["Points"][po:po + ns], make_frame(s, ns)[1])
            o0 = st["CellOffsets"][s, 0] + st["PartOffsets"][s]  # N+1 offsets per part
            offs = v["Offsets"][o0:o0 + ns + 1]
            np.testing.assert_array_equal(offs, np.arange(ns + 1))
            c0 = st["ConnectivityIdOffsets"][s, 0]
            np.testing.assert_array_equal(v["Connectivity"][c0:c0 + ns], np.arange(ns))


CHILD = textwrap.dedent("""
    import sys
    import numpy as np
    from warp_csph.io_vtkhdf import VTKHDFWriter
    w = VTKHDFWriter(sys.argv[1], attrs={"run": {"seed": 3}}, compression=sys.argv[2] or None)
    k = 0
    while True:
        n = 3000 + 211 * (k % 5)
        rng = np.random.default_rng(k)
        w.write_frame(0.5 * k, rng.random((n, 3)),
                      {"rho": rng.random(n), "vel": rng.random((n, 3)),
                       "id": np.arange(n, dtype=np.int64)})
        print(k, flush=True)
        k += 1
""")


@pytest.mark.parametrize("compression", ["", "gzip"])
def test_sigkill_leaves_readable_file(tmp_path, compression):
    path = tmp_path / "killed.vtkhdf"
    env = dict(os.environ, PYTHONPATH=str(REPO_ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    proc = subprocess.Popen([sys.executable, "-c", CHILD, str(path), compression],
                            stdout=subprocess.PIPE, text=True, env=env)
    reported = -1
    t0 = time.monotonic()
    try:
        while reported < 2:  # >= 3 frames reported
            line = proc.stdout.readline()
            assert line, f"writer exited early (rc={proc.poll()})"
            reported = int(line)
            assert time.monotonic() - t0 < 20, "writer too slow"
        time.sleep(0.003)  # most likely lands inside a later write_frame
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        proc.stdout.close()
    assert proc.returncode == -signal.SIGKILL

    with VTKHDFReader(path) as r:
        assert r.n_steps >= reported + 1
        assert r.attrs["run"] == {"seed": 3}
        np.testing.assert_array_equal(r.times[:reported + 1], 0.5 * np.arange(reported + 1))
        for k in range(r.n_steps):
            n = 3000 + 211 * (k % 5)
            rng = np.random.default_rng(k)
            pts, f = r.frame(k)
            np.testing.assert_array_equal(pts, rng.random((n, 3)).astype(np.float32))
            np.testing.assert_array_equal(f["rho"], rng.random(n).astype(np.float32))
            np.testing.assert_array_equal(f["id"], np.arange(n))


def _assert_bad(path, match=None):
    with pytest.raises(ValueError) as exc:
        VTKHDFReader(path)
    assert str(path) in str(exc.value)
    if match is not None:
        assert match in str(exc.value)


def test_missing_file(tmp_path):
    _assert_bad(tmp_path / "nope.vtkhdf", "not found")


def test_file_without_a_finished_frame(tmp_path):
    # A writer stopped before its first frame (created and closed, or killed) leaves NSteps = 0 and no Points
    p = tmp_path / "empty.vtkhdf"
    VTKHDFWriter(p).close()
    with h5py.File(p, "r") as f:
        assert int(f["VTKHDF/Steps"].attrs["NSteps"]) == 0 and "Points" not in f["VTKHDF"]
    _assert_bad(p, "no finished frame (NSteps = 0")


def test_unfinished_frame_beyond_nsteps_is_ignored(tmp_path):
    # Given three finished frames and a fourth that a killed writer left half-written: its point count and points
    # on disk, its Lines counts not yet (HDF5 writes evicted metadata in no set order), NSteps still 3
    p = write_file(tmp_path / "half.vtkhdf", ns=[200, 300, 250])
    with h5py.File(p, "a") as f:
        root = f["VTKHDF"]
        for name, value in (("NumberOfPoints", 150), ("Vertices/NumberOfCells", 150)):
            ds = root[name]
            ds.resize((ds.shape[0] + 1,))
            ds[-1] = value
        root["Points"].resize((root["Points"].shape[0] + 150, 3))
        assert root["Lines/NumberOfCells"].shape[0] == 3 and int(root["Steps"].attrs["NSteps"]) == 3
    # Then the reader gives the three finished frames, as they were written
    with VTKHDFReader(p) as r:
        assert r.n_steps == 3
        for k, n in enumerate([200, 300, 250]):
            pts, _ = r.frame(k)
            np.testing.assert_array_equal(pts, make_frame(k, n)[1].astype(pts.dtype))


def test_random_bytes(tmp_path):
    p = tmp_path / "random.vtkhdf"
    p.write_bytes(np.random.default_rng(0).integers(0, 256, 4096, dtype=np.uint8).tobytes())
    _assert_bad(p, "not an HDF5 file")


def test_truncated_file(tmp_path):
    p = write_file(tmp_path / "trunc.vtkhdf", ns=[2000, 3000, 2500])
    size = p.stat().st_size
    with open(p, "r+b") as fh:
        fh.truncate(size // 2)
    _assert_bad(p)


def test_wrong_type_and_not_vtkhdf(tmp_path):
    p = write_file(tmp_path / "ug.vtkhdf")
    with h5py.File(p, "r+") as f:
        f["VTKHDF"].attrs["Type"] = np.bytes_(b"UnstructuredGrid")
    _assert_bad(p, "PolyData")

    q = tmp_path / "plain.h5"
    with h5py.File(q, "w") as f:
        f["x"] = np.arange(3)
    _assert_bad(q, "VTKHDF")


def test_inconsistent_offsets(tmp_path):
    p = write_file(tmp_path / "off.vtkhdf")
    with h5py.File(p, "r+") as f:
        f["VTKHDF/Steps/PointOffsets"][-1] = 10_000
    _assert_bad(p, "PointOffsets")

    p = write_file(tmp_path / "short.vtkhdf")
    with h5py.File(p, "r+") as f:  # Points shorter than the offsets say
        f["VTKHDF/Points"].resize(3, axis=0)
    _assert_bad(p, "Points")

    p = write_file(tmp_path / "nsteps.vtkhdf")
    with h5py.File(p, "r+") as f:
        f["VTKHDF/Steps"].attrs["NSteps"] = len(NS) + 2
    _assert_bad(p, "NSteps")


def test_inconsistent_field_set(tmp_path):
    with VTKHDFWriter(tmp_path / "f.vtkhdf") as w:
        t, pts, fields = make_frame(0, 5)
        w.write_frame(t, pts, fields)
        t, pts, fields = make_frame(1, 6)
        missing = {k: v for k, v in fields.items() if k != "vel"}
        with pytest.raises(ValueError, match="vel"):
            w.write_frame(t, pts, missing)
        with pytest.raises(ValueError, match="pressure"):
            w.write_frame(t, pts, {**fields, "pressure": np.zeros(6)})
        with pytest.raises(ValueError, match="vel"):
            w.write_frame(t, pts, {**fields, "vel": np.zeros((6, 2))})
        with pytest.raises(ValueError, match="rho"):
            w.write_frame(t, pts, {**fields, "rho": np.zeros(5)})  # wrong N
        with pytest.raises(ValueError, match="id"):
            w.write_frame(t, pts, {**fields, "id": np.zeros(6)})  # int -> float
        w.write_frame(t, pts, fields)  # a valid frame still works after the errors
    with VTKHDFReader(tmp_path / "f.vtkhdf") as r:
        assert r.n_steps == 2
        assert r.n_points(1) == 6


def test_vtk_reader_opens_file(tmp_path):
    """VTK's own vtkHDFReader (as used by ParaView) reads the file."""
    from vtkmodules.util.numpy_support import vtk_to_numpy
    from vtkmodules.vtkCommonExecutionModel import vtkStreamingDemandDrivenPipeline as sddp
    from vtkmodules.vtkIOHDF import vtkHDFReader

    ns = [7, 4, 9, 5]  # no empty frame: see the module notes on VTK and N = 0
    path = write_file(tmp_path / "vtk.vtkhdf", ns=ns)
    reader = vtkHDFReader()
    reader.SetFileName(str(path))
    reader.UpdateInformation()
    assert reader.GetNumberOfSteps() == len(ns)
    vtk_times = reader.GetOutputInformation(0).Get(sddp.TIME_STEPS())
    np.testing.assert_allclose(vtk_times, 0.25 * np.arange(len(ns)))
    for k, n in enumerate(ns):
        reader.SetStep(k)
        reader.Update()
        out = reader.GetOutput()
        assert out.GetNumberOfPoints() == n
        assert out.GetNumberOfVerts() == n
        _, pts_ref, f_ref = make_frame(k, n)
        np.testing.assert_array_equal(vtk_to_numpy(out.GetPoints().GetData()),
                                      pts_ref.astype(np.float32))
        np.testing.assert_array_equal(vtk_to_numpy(out.GetVerts().GetConnectivityArray()),
                                      np.arange(n))
        pd = out.GetPointData()
        assert pd.GetArray("vel").GetNumberOfComponents() == 3
        np.testing.assert_array_equal(vtk_to_numpy(pd.GetArray("id")), f_ref["id"])


def write_with_field_data(path, ns=(7, 4, 9, 5)):
    with VTKHDFWriter(path) as w:
        for k, n in enumerate(ns):
            t, pts, fields = make_frame(k, n)
            w.write_frame(t, pts, fields, field_data={"mass": 1.0 + k, "momentum": [k, 2.0 * k, -k],
                                                     "count": np.int64(n)})
    return path


def test_field_data_round_trip(tmp_path):
    path = write_with_field_data(tmp_path / "fd.vtkhdf")
    with VTKHDFReader(path) as r:
        assert set(r.field_data_names) == {"mass", "momentum", "count"}
        np.testing.assert_array_equal(r.field_data(2)["momentum"], [2.0, 4.0, -2.0])
        s = r.field_data_series()
        np.testing.assert_array_equal(s["mass"], [1.0, 2.0, 3.0, 4.0])
        assert s["momentum"].shape == (4, 3) and s["count"].tolist() == [7, 4, 9, 5]
    with h5py.File(path, "r") as f:
        st = f["VTKHDF/Steps"]
        np.testing.assert_array_equal(st["FieldDataOffsets/momentum"][()], np.arange(4))
        np.testing.assert_array_equal(st["FieldDataSizes/momentum"][()], [[3, 1]] * 4)
    with VTKHDFWriter(tmp_path / "bad.vtkhdf") as w:
        w.write_frame(0.0, np.zeros((2, 3)), field_data={"mass": 1.0})
        with pytest.raises(ValueError, match="mass"):
            w.write_frame(1.0, np.zeros((2, 3)))
        with pytest.raises(ValueError, match="mass"):
            w.write_frame(1.0, np.zeros((2, 3)), field_data={"mass": [1.0, 2.0]})


def test_vtk_reader_reads_field_data(tmp_path):
    """ParaView's reader gives each step its own field-data tuple (VTKHDF temporal FieldData)."""
    from vtkmodules.util.numpy_support import vtk_to_numpy
    from vtkmodules.vtkIOHDF import vtkHDFReader

    path = write_with_field_data(tmp_path / "fdvtk.vtkhdf")
    reader = vtkHDFReader()
    reader.SetFileName(str(path))
    reader.UpdateInformation()
    for k in range(4):
        reader.SetStep(k)
        reader.Update()
        fd = reader.GetOutput().GetFieldData()
        np.testing.assert_array_equal(vtk_to_numpy(fd.GetArray("mass")), [1.0 + k])
        np.testing.assert_array_equal(vtk_to_numpy(fd.GetArray("momentum")).reshape(-1), [k, 2.0 * k, -k])
