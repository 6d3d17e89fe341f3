"""Checkpoint / restart: the full state of a ``Simulation`` in one HDF5 file, refused when it is not intact.

    save_checkpoint(sim, "run.ckpt.h5")
    sim = load_checkpoint("run.ckpt.h5")          # same scene, config, device; continues bit for bit
    sim.run(t_end=...)

What is stored (raw device arrays in their current cell order, so nothing is re-sorted on restart):

    /state/<name>     every array of ``State.array_names()`` (generic: new arrays such as a deviatoric
                      stress are saved when the state has them)
    /solver/ell       the lagged kernel moment (when the state has one of length n)
    /model/table      the material table (compared on load) and /model/origin
    root attributes   ``format``, ``format_version``, ``meta`` (JSON: scene name and parameters,
                      SolverConfig, precision, features, device, package version, t, step_count, the
                      solver's carried scalars — whether ell is valid, steps since the last reorder, the
                      neighbour grid's cell widths and dims, the scheme-viscosity k — and the frame
                      schedule), ``sha256`` (checksum of ``meta`` and every data set) and the provenance
                      attributes of ``provenance.py``.

The file is written under a temporary name in the same folder, fsync'ed, then ``os.replace``'d onto the
final name: a process killed while writing leaves the previous checkpoint (or none), never half a file
(it may leave a stale ``.<name>.tmp<pid>``). ``load_checkpoint`` raises ``ValueError`` naming the file and
the problem: missing file, not HDF5, truncated, not a checkpoint, missing data set, checksum mismatch,
unknown scene, precision / feature / scene mismatch.
"""

import hashlib
import json
import math
import os
from pathlib import Path

import h5py
import numpy as np
import warp as wp

FORMAT = "warp_csph-checkpoint"
FORMAT_VERSION = 1


# --------------------------------------------------------------------------- capture / apply
def _solver_meta(sim) -> dict:
    solver, grid = sim.solver, sim.solver.grid
    return {"ell_valid": bool(getattr(solver, "_ell_valid", False)),
            "steps_since_reorder": int(solver.steps_since_reorder),
            "grid_width": None if grid.width is None else [float(w) for w in grid.width],
            "grid_dims": None if grid.dims is None else [int(d) for d in grid.dims],
            "k_num": float(solver.k_num),
            "bodies": _bodies_meta(sim.model.bodies)}


def _bodies_meta(bodies):
    """The rigid bodies' host state (centre, rotation, velocity, spin, last mean force and torque)."""
    if bodies is None:
        return None
    return {k: np.asarray(getattr(bodies, k), dtype=np.float64).tolist() for k in ("X", "R", "V", "W", "force", "torque")}


def _run_meta(sim) -> dict:
    return {"t": float(sim.t), "step_count": int(sim.step_count), "wall_s": float(sim.wall_s),
            "dt_first": sim.dt_first, "next_frame": sim.next_frame, "frame_interval": sim.frame_interval,
            "run_t_end": sim.run_t_end, "totals0": _plain(sim.totals0)}


def _plain(obj):
    if isinstance(obj, dict):
        return {k: _plain(v) for k, v in obj.items()}
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    return obj


def _carries_ell(sim) -> bool:
    ell = getattr(sim.solver, "ell", None)
    return ell is not None and ell.shape[0] == sim.state.n


class Snapshot:
    """A device-side copy of everything ``save_checkpoint`` stores (``take`` is a few device copies; buffers
    are reused). Used by ``Simulation.run`` to keep the last good state while checkpointing is on."""

    def __init__(self):
        self._bufs = {}
        self.meta = None

    def _copy(self, key, arr):
        buf = self._bufs.get(key)
        if buf is None or buf.shape != arr.shape or buf.dtype != arr.dtype or buf.device != arr.device:
            buf = wp.empty_like(arr)
            self._bufs[key] = buf
        wp.copy(buf, arr)

    def take(self, sim):
        names = list(sim.state.array_names())
        for name in names:
            self._copy(("state", name), getattr(sim.state, name))
        has_ell = _carries_ell(sim)
        if has_ell:
            self._copy(("solver", "ell"), sim.solver.ell)
        self.meta = {"names": names, "has_ell": has_ell, "origin": np.array(sim.state.origin, dtype=np.float64),
                     "solver": _solver_meta(sim), "run": _run_meta(sim)}

    @property
    def valid(self) -> bool:
        return self.meta is not None

    def arrays(self) -> tuple:
        """(state arrays, solver arrays) as Warp arrays (the snapshot's own buffers)."""
        state = {name: self._bufs[("state", name)] for name in self.meta["names"]}
        solver = {"ell": self._bufs[("solver", "ell")]} if self.meta["has_ell"] else {}
        return state, solver


def _capture(sim, snapshot: Snapshot | None = None) -> tuple:
    """(host arrays {dataset path: ndarray}, solver meta, run meta, array names) of ``sim`` or of a snapshot."""
    if snapshot is not None:
        state, solver = snapshot.arrays()
        names, origin = snapshot.meta["names"], snapshot.meta["origin"]
        smeta, rmeta = snapshot.meta["solver"], snapshot.meta["run"]
    else:
        names = list(sim.state.array_names())
        state = {name: getattr(sim.state, name) for name in names}
        solver = {"ell": sim.solver.ell} if _carries_ell(sim) else {}
        origin = np.array(sim.state.origin, dtype=np.float64)
        smeta, rmeta = _solver_meta(sim), _run_meta(sim)
    data = {f"state/{k}": np.ascontiguousarray(a.numpy()) for k, a in state.items()}
    data.update({f"solver/{k}": np.ascontiguousarray(a.numpy()) for k, a in solver.items()})
    data["model/table"] = np.ascontiguousarray(sim.model.table.numpy())
    data["model/origin"] = origin
    return data, smeta, rmeta, names


def _apply(sim, state: dict, solver: dict, origin, smeta: dict, rmeta: dict):
    """Overwrite ``sim``'s state, solver carried arrays and run counters (arrays: numpy or Warp); a
    leapfrog run evaluates its derivatives afresh at the restored state."""
    st = sim.state
    sim.solver.invalidate()

    def to_device(src, like):
        if isinstance(src, wp.array):
            return wp.clone(src)
        return wp.array(np.ascontiguousarray(src), dtype=like.dtype, device=like.device)

    for name in st.array_names():
        setattr(st, name, to_device(state[name], getattr(st, name)))
    st.origin = np.array(origin, dtype=np.float64)
    st.__dict__.pop("_order_cache", None)  # keyed by id(pid): never trust it across a restore
    sv = sim.solver
    if "ell" in solver:
        sv.ell = to_device(solver["ell"], sv.ell)
    sv._ell_valid = bool(smeta["ell_valid"])
    sv.steps_since_reorder = int(smeta["steps_since_reorder"])
    sv.k_num = float(smeta["k_num"])
    if sim.model.bodies is not None:
        bodies = sim.model.bodies
        for k, value in smeta["bodies"].items():
            setattr(bodies, k, np.array(value, dtype=np.float64))
        bodies._upload()
    grid = sv.grid
    if smeta["grid_width"] is None:
        grid.clear()
    else:
        width, dims = np.array(smeta["grid_width"], dtype=np.float64), tuple(int(d) for d in smeta["grid_dims"])
        if grid.cells is None or grid.dims != dims or not np.array_equal(grid.width, width):
            grid.restore(width, dims, st.n)
    sim.t = float(rmeta["t"])
    sim.step_count = int(rmeta["step_count"])
    sim.wall_s = float(rmeta["wall_s"])
    sim.dt_first = rmeta["dt_first"]
    sim.next_frame = rmeta["next_frame"]
    sim.frame_interval = rmeta["frame_interval"]
    sim.run_t_end = rmeta["run_t_end"]
    t0 = rmeta["totals0"]
    sim.totals0 = None if t0 is None else {k: (np.array(v) if isinstance(v, list) else v) for k, v in t0.items()}


def restore_snapshot(sim, snapshot: Snapshot):
    """Put ``sim`` back to the state ``snapshot.take(sim)`` saw."""
    state, solver = snapshot.arrays()
    m = snapshot.meta
    _apply(sim, state, solver, m["origin"], m["solver"], m["run"])


# --------------------------------------------------------------------------- file format
def _digest(meta_json: str, data: dict) -> str:
    """SHA-256 over the metadata JSON and every data set (name, dtype, shape, bytes), in name order."""
    h = hashlib.sha256()
    h.update(meta_json.encode("utf-8"))
    for name in sorted(data):
        a = np.ascontiguousarray(data[name])
        h.update(f"\0{name}\0{a.dtype.str}\0{a.shape}\0".encode())
        h.update(a.tobytes())
    return h.hexdigest()


def _json_dumps(obj) -> str:
    return json.dumps(_plain(obj), sort_keys=True, allow_nan=True)


def save_checkpoint(sim, path, snapshot: Snapshot | None = None) -> Path:
    """Write ``sim``'s full state (or that of ``snapshot``, a ``Snapshot`` taken from ``sim``) to ``path``.

    Atomic: written to a temporary file next to ``path`` and renamed onto it. Returns the path.
    """
    from . import __version__
    from .provenance import provenance

    path = Path(path)
    data, smeta, rmeta, names = _capture(sim, snapshot)
    meta = {"scene": sim.scene.name, "params": sim.scene.params, "config": sim.config.to_dict(),
            "precision": sim.config.precision, "features": sim.model.features.key, "device": str(sim.device),
            "package_version": __version__, "n": int(sim.state.n), "array_names": names,
            "datasets": sorted(data), "solver": smeta, "run": rmeta}
    meta_json = _json_dumps(meta)
    digest = _digest(meta_json, data)
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    try:
        with h5py.File(tmp, "w") as f:
            for key, value in provenance(sim).items():
                f.attrs[key] = value
            f.attrs["format"] = FORMAT
            f.attrs["format_version"] = np.int64(FORMAT_VERSION)
            f.attrs["meta"] = meta_json
            f.attrs["t"] = float(rmeta["t"])
            f.attrs["step_count"] = np.int64(rmeta["step_count"])
            for name, a in data.items():
                f.create_dataset(name, data=a)
            f.attrs["sha256"] = digest
        fd = os.open(tmp, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
        os.replace(tmp, path)
    except BaseException:
        try:
            tmp.unlink()
        except OSError:
            pass
        raise
    return path


def read_checkpoint(path) -> tuple:
    """(meta dict, {dataset path: ndarray}) of an intact checkpoint file; ValueError naming the problem."""
    path = Path(path)
    if not path.exists():
        raise ValueError(f"{path}: checkpoint file not found")
    if not path.is_file():
        raise ValueError(f"{path}: checkpoint is not a regular file")
    try:
        is_h5 = h5py.is_hdf5(path)
    except OSError as exc:
        raise ValueError(f"{path}: cannot read checkpoint file ({exc})") from exc
    if not is_h5:
        raise ValueError(f"{path}: not an HDF5 file (not a warp_csph checkpoint)")
    try:
        f = h5py.File(path, "r")
    except OSError as exc:
        what = "truncated checkpoint file" if "truncated" in str(exc) else "checkpoint file cannot be opened, corrupt?"
        raise ValueError(f"{path}: {what} ({exc})") from exc
    with f:
        try:
            fmt = f.attrs.get("format")
            fmt = fmt.decode() if isinstance(fmt, bytes) else fmt
            if fmt != FORMAT:
                raise ValueError(f"{path}: not a warp_csph checkpoint (format attribute {fmt!r}, "
                                 f"expected {FORMAT!r})")
            version = int(f.attrs.get("format_version", -1))
            if version != FORMAT_VERSION:
                raise ValueError(f"{path}: checkpoint format version {version}, this build reads {FORMAT_VERSION}")
            for key in ("meta", "sha256"):
                if key not in f.attrs:
                    raise ValueError(f"{path}: checkpoint has no {key!r} attribute (incomplete file)")
            meta_json = f.attrs["meta"]
            meta_json = meta_json.decode() if isinstance(meta_json, bytes) else str(meta_json)
            stored = f.attrs["sha256"]
            stored = stored.decode() if isinstance(stored, bytes) else str(stored)
            try:
                meta = json.loads(meta_json)
            except ValueError as exc:
                raise ValueError(f"{path}: checkpoint metadata is not valid JSON ({exc})") from exc
            data = {}
            for name in meta.get("datasets", []):
                if name not in f or not isinstance(f[name], h5py.Dataset):
                    raise ValueError(f"{path}: checkpoint is missing dataset {name!r}")
                data[name] = f[name][()]
        except OSError as exc:
            raise ValueError(f"{path}: truncated or corrupt checkpoint file (cannot read its data: {exc})") from exc
    for key in ("scene", "params", "config", "precision", "features", "n", "array_names", "solver", "run"):
        if key not in meta:
            raise ValueError(f"{path}: checkpoint metadata lacks {key!r}")
    for name in ("model/table", "model/origin", *(f"state/{k}" for k in meta["array_names"])):
        if name not in data:
            raise ValueError(f"{path}: checkpoint is missing dataset {name!r}")
    actual = _digest(meta_json, data)
    if actual != stored:
        raise ValueError(f"{path}: checkpoint checksum mismatch (sha256 {actual[:16]}… != stored {stored[:16]}…): "
                         f"the file is corrupt or was modified")
    return meta, data


def load_checkpoint(path, device=None, scene=None):
    """Rebuild the ``Simulation`` saved in ``path`` and restore its state, so that continuing reproduces the
    uninterrupted run bit for bit (same device and precision).

    device: None = the device the checkpoint was written on. scene: a ``Scene`` to use instead of rebuilding
    the saved one from the scene registry (for hand-built scenes; it must be the same scene).
    """
    from . import scenes as registry
    from .config import SolverConfig
    from .simulation import Simulation

    path = Path(path)
    meta, data = read_checkpoint(path)
    if scene is None:
        try:
            entry = registry.get(meta["scene"])
        except ValueError as exc:
            raise ValueError(f"{path}: unknown scene {meta['scene']!r} in checkpoint ({exc}); "
                             f"pass scene= for a hand-built scene") from None
        try:
            params = entry.params(**meta["params"])
        except TypeError as exc:
            raise ValueError(f"{path}: checkpoint parameters of scene {meta['scene']!r} do not match this "
                             f"build's ({exc})") from None
        scene = entry.build(params)
    try:
        config = SolverConfig(**meta["config"])
    except TypeError as exc:
        raise ValueError(f"{path}: checkpoint solver configuration does not match this build's ({exc})") from None
    if config.precision != meta["precision"]:
        raise ValueError(f"{path}: precision mismatch: metadata says {meta['precision']!r}, "
                         f"solver configuration {config.precision!r}")
    if device is None:
        device = meta.get("device", "cpu")
        try:
            wp.init()
            wp.get_device(device)
        except Exception:
            raise ValueError(f"{path}: checkpoint was written on device {device!r}, which is not available "
                             f"here; pass device= (results then differ in round-off)") from None
    sim = Simulation(scene, config, device=device)
    st = sim.state
    if sim.model.features.key != meta["features"]:
        raise ValueError(f"{path}: feature mismatch: checkpoint was written with features {meta['features']!r}, "
                         f"the rebuilt simulation compiles {sim.model.features.key!r}")
    if st.n != int(meta["n"]):
        raise ValueError(f"{path}: scene mismatch: checkpoint holds {meta['n']} particles, the rebuilt scene "
                         f"{meta['scene']!r} has {st.n}")
    names = list(st.array_names())
    missing = [k for k in names if f"state/{k}" not in data]
    if missing:
        raise ValueError(f"{path}: checkpoint is missing dataset 'state/{missing[0]}' (the rebuilt simulation "
                         f"has arrays {names}, the checkpoint {meta['array_names']}): feature mismatch")
    extra = [k for k in meta["array_names"] if k not in names]
    if extra:
        raise ValueError(f"{path}: feature mismatch: checkpoint holds arrays {extra} that the rebuilt "
                         f"simulation does not have")
    for k in names:
        ref = getattr(st, k).numpy()
        a = data[f"state/{k}"]
        if a.dtype != ref.dtype:
            raise ValueError(f"{path}: precision mismatch: dataset 'state/{k}' is {a.dtype}, the {config.precision} "
                             f"simulation needs {ref.dtype}")
        if a.shape != ref.shape:
            raise ValueError(f"{path}: dataset 'state/{k}' has shape {a.shape}, the rebuilt simulation {ref.shape}")
    table = sim.model.table.numpy()
    if data["model/table"].shape != table.shape or not np.array_equal(data["model/table"], table):
        raise ValueError(f"{path}: material table of the rebuilt scene differs from the checkpoint's "
                         f"(materials changed since it was written?)")
    if not np.allclose(data["model/origin"], sim.model.origin, rtol=0.0, atol=0.0):
        raise ValueError(f"{path}: domain origin of the rebuilt scene differs from the checkpoint's")
    order = np.argsort(data["state/pid"])
    for k in ("m", "mat"):
        if k in names and not np.array_equal(data[f"state/{k}"][order], getattr(st, k).numpy()):
            raise ValueError(f"{path}: scene mismatch: particle field {k!r} of the rebuilt scene "
                             f"{meta['scene']!r} differs from the checkpoint's")
    solver_arrays = {}
    if "solver/ell" in data:
        if sim.solver.ell.shape[0] != st.n or data["solver/ell"].dtype != sim.solver.ell.numpy().dtype:
            raise ValueError(f"{path}: feature mismatch: checkpoint carries a kernel moment 'solver/ell' the "
                             f"rebuilt solver cannot take")
        solver_arrays["ell"] = data["solver/ell"]
    state = {k: data[f"state/{k}"] for k in names}
    _apply(sim, state, solver_arrays, data["model/origin"], meta["solver"], meta["run"])
    if not (math.isfinite(sim.t) and sim.t >= 0.0):
        raise ValueError(f"{path}: checkpoint time t = {sim.t!r} is not finite and >= 0")
    sim.checkpoint_meta = meta
    return sim
