"""Temporal VTKHDF PolyData output for particle data (readable by ParaView >= 5.12).

Each output frame ("step") is one partition ("part") of a VTKHDF ``PolyData``
data set: the particle positions are the points, every particle is one vertex
cell, and every per-particle quantity is a point-data array.  All steps are
appended to the same flat HDF5 data sets; the ``/VTKHDF/Steps`` group holds,
per step, the read offsets into them (VTKHDF specification, "Temporal Data").

File layout (``S`` = number of steps, ``N_s`` = particles of step ``s``)::

    /VTKHDF                     attrs Version=[2, 2] (int64), Type=b"PolyData"
      NumberOfPoints            (S,)        int64   N_s
      Points                    (sum N_s, 3) float32|float64
      PointData/<field>         (sum N_s,) or (sum N_s, k)
      Vertices/NumberOfCells    (S,)        int64   N_s
      Vertices/NumberOfConnectivityIds (S,) int64   N_s
      Vertices/Offsets          (sum (N_s+1),) int64  0..N_s per step (local)
      Vertices/Connectivity     (sum N_s,)  int64   0..N_s-1 per step (local)
      Lines|Polygons|Strips/    same four data sets, zero cells per step
                                (Offsets holds one 0 per step)
      Steps                     attr NSteps (int64)
        Values                  (S,)   float64  time of each step
        PartOffsets             (S,)   int64    s (one part per step)
        NumberOfParts           (S,)   int64    1
        PointOffsets            (S,)   int64    sum_{j<s} N_j
        CellOffsets             (S, 4) int64    cells before step s, per topology
                                                (Vertices, Lines, Polygons, Strips)
        ConnectivityIdOffsets   (S, 4) int64    connectivity ids before step s
        PointDataOffsets/<field> (S,)  int64    sum_{j<s} N_j
        FieldDataOffsets/<name> (S,)   int64    s (one row per step)
        FieldDataSizes/<name>   (S, 2) int64    [k, 1]: components, tuples
      FieldData/<name>          (S,) or (S, k)  float64|int  per-frame values
                                (optional: only when frames carry field_data)

Note that ``CellOffsets`` counts cells, not entries of ``Offsets``: a reader
starts the step's ``Offsets`` slice at ``CellOffsets[s, t] + PartOffsets[s]``
because each part stores ``NumberOfCells + 1`` offsets (this is what VTK's own
``vtkHDFWriter`` produces and ``vtkHDFReader`` expects).

Crash safety: every data set is chunked and resizable; a frame is appended to
the bulk data first, then to the per-step bookkeeping, all of it is flushed,
and only then is the ``NSteps`` attribute raised and flushed on its own (one
flush for both can let a SIGKILL land after HDF5 has written the new
``NSteps`` but before a per-step data set's new extent, since a flush writes
its dirty metadata in no set order: the reader refused such a file, "fewer
than NSteps entries", once in the test suite under load; 200 kills of a bare
writer did not reproduce it).  A writer killed
(even with SIGKILL) leaves a file whose ``NSteps`` finished frames are
readable; entries of a half-written frame beyond ``NSteps`` are ignored by
readers.  SWMR is not used: while a writer has the file open, HDF5 file
locking makes other processes' opens fail (``HDF5_USE_FILE_LOCKING=FALSE`` in
the reader's environment lifts that, at the reader's own risk).  With
compression the file uses the HDF5 "none" file-space strategy (superblock v2)
so that moved compressed chunks never overwrite finished frames.

Known VTK quirk (VTK 9.7 ``vtkHDFReader``, and VTK's own ``vtkHDFWriter`` writes
the same layout): after a frame with ``N = 0`` particles, the reader starts the
``Vertices/Offsets`` slice of later frames one entry early, so their vertex
cells are shifted by one (points and point data are read correctly).  The file
follows the specification; :class:`VTKHDFReader` is not affected.

Units are those of the caller: positions in the simulation length unit, times
in the simulation time unit; this module does no conversion.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any, Mapping

import h5py
import numpy as np

__all__ = ["VTKHDFWriter", "VTKHDFReader"]

#: VTKHDF format version written into ``/VTKHDF`` (attribute ``Version``).
VTKHDF_VERSION = (2, 2)
#: The four PolyData cell topologies, in the order used by ``CellOffsets``.
TOPOLOGIES = ("Vertices", "Lines", "Polygons", "Strips")
#: Root attribute listing the names of root attributes stored as JSON strings.
JSON_ATTRS_KEY = "_warp_csph_json_attrs"

_PER_STEP_CHUNK = 256
_TARGET_CHUNK_BYTES = 1 << 20
_MIN_CHUNK_ROWS = 1024


# --------------------------------------------------------------------------- #
# helpers
# --------------------------------------------------------------------------- #
def _chunk_rows(n_hint: int, row_nbytes: int) -> int:
    """Rows per chunk: next power of two >= ``n_hint``, kept to about 1 MiB."""
    cap = max(_MIN_CHUNK_ROWS, _TARGET_CHUNK_BYTES // max(1, row_nbytes))
    rows = 1 << max(0, int(max(1, n_hint) - 1).bit_length())
    return int(min(max(rows, _MIN_CHUNK_ROWS), cap))


def _append(ds: h5py.Dataset, data: np.ndarray) -> None:
    """Append ``data`` along axis 0 of the resizable data set ``ds``."""
    n = int(data.shape[0])
    if n == 0:
        return
    old = int(ds.shape[0])
    ds.resize(old + n, axis=0)
    ds[old:old + n] = data


def _to_attr_value(value: Any) -> tuple[Any, bool]:
    """Convert a provenance value to something h5py stores; (value, is_json)."""
    if isinstance(value, (str, bytes, bool, int, float, np.generic)):
        return value, False
    if isinstance(value, np.ndarray) and value.dtype.kind in "biuf":
        return value, False
    if isinstance(value, (list, tuple)) and len(value) > 0:
        if all(isinstance(v, str) for v in value):
            return np.array(value, dtype=h5py.string_dtype()), False
        numeric = all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)
        if numeric or all(isinstance(v, bool) for v in value):
            return np.asarray(value), False
    return json.dumps(value, default=_json_default, sort_keys=True), True


def _json_default(obj: Any) -> Any:
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, Path):
        return str(obj)
    raise TypeError(f"attribute value of type {type(obj).__name__} is not JSON serializable")


def _from_attr_value(value: Any) -> Any:
    if isinstance(value, bytes):
        return value.decode("utf-8", errors="replace")
    if isinstance(value, np.ndarray) and value.dtype.kind in "OSU":
        return [v.decode("utf-8", errors="replace") if isinstance(v, bytes) else str(v)
                for v in value.tolist()]
    if isinstance(value, np.generic):
        return value.item()
    return value


# --------------------------------------------------------------------------- #
# writer
# --------------------------------------------------------------------------- #
class VTKHDFWriter:
    """Append particle frames to a temporal VTKHDF PolyData file.

    Parameters
    ----------
    path:
        Output file (conventionally ``*.vtkhdf``); an existing file is replaced.
    attrs:
        Provenance stored as root (``/``) attributes.  Strings, numbers, bools,
        numeric arrays and lists of strings or numbers are stored natively;
        dicts, ``None`` and anything else are stored as JSON strings (and
        decoded again by :class:`VTKHDFReader`).
    precision:
        ``np.float32`` (default) or ``np.float64``: storage type of the point
        coordinates and of every floating-point field.  Integer fields keep
        their integer type; booleans are stored as ``uint8``.
    compression:
        ``None`` (default, no filter) or ``"gzip"`` (shuffle + gzip level 4, or
        ``"gzip:L"`` for level ``L`` in 0..9).  Only filters built into HDF5 are
        offered so ParaView can read the file.

    Use as a context manager, or call :meth:`close`.
    """

    def __init__(self, path: str | os.PathLike, attrs: Mapping[str, Any] | None = None,
                 precision: Any = np.float32, compression: str | None = None) -> None:
        self.path = Path(path)
        self._precision = np.dtype(precision)
        if self._precision not in (np.dtype(np.float32), np.dtype(np.float64)):
            raise ValueError(f"precision must be float32 or float64, got {self._precision}")
        self._filters = self._parse_compression(compression)
        self._fields: dict[str, tuple[np.dtype, tuple[int, ...]]] | None = None
        self._field_data: dict[str, tuple[np.dtype, int]] | None = None
        self._n_steps = 0
        self._n_points_total = 0
        self._n_verts_total = 0
        self._closed = False

        # Default (earliest) file format: its superblock has no "open for write"
        # flag, which would block reopening after a crash.  With compression,
        # chunks that grow are moved; the "none" file-space strategy never
        # reuses the space they leave, so the chunks of finished frames (still
        # referenced by the last flushed index) are never overwritten.
        fs = {"fs_strategy": "none"} if self._filters else {}
        self._f = h5py.File(self.path, "w", **fs)
        try:
            self._write_root_attrs(attrs or {})
            self._create_layout()
            self._f.flush()
        except BaseException:
            self._f.close()
            raise

    # ------------------------------------------------------------------ setup
    @staticmethod
    def _parse_compression(compression: str | None) -> dict[str, Any]:
        if compression is None:
            return {}
        if not isinstance(compression, str):
            raise ValueError(f"compression must be None or 'gzip', got {compression!r}")
        name, _, level = compression.partition(":")
        if name != "gzip":
            raise ValueError(f"compression must be None or 'gzip' (or 'gzip:L'), got {compression!r}")
        lvl = 4
        if level:
            try:
                lvl = int(level)
            except ValueError:
                raise ValueError(f"bad gzip level in {compression!r}") from None
            if not 0 <= lvl <= 9:
                raise ValueError(f"gzip level must be in 0..9, got {lvl}")
        return {"compression": "gzip", "compression_opts": lvl, "shuffle": True}

    def _write_root_attrs(self, attrs: Mapping[str, Any]) -> None:
        json_keys = []
        for key, value in attrs.items():
            if not isinstance(key, str) or not key:
                raise ValueError(f"attribute names must be non-empty strings, got {key!r}")
            if key == JSON_ATTRS_KEY:
                raise ValueError(f"attribute name {JSON_ATTRS_KEY!r} is reserved")
            stored, is_json = _to_attr_value(value)
            self._f.attrs[key] = stored
            if is_json:
                json_keys.append(key)
        if json_keys:
            self._f.attrs[JSON_ATTRS_KEY] = json.dumps(json_keys)

    def _ds(self, group: h5py.Group, name: str, dtype: Any, row_shape: tuple[int, ...] = (),
            chunk_rows: int = _PER_STEP_CHUNK, bulk: bool = False) -> h5py.Dataset:
        kw = dict(self._filters) if bulk else {}
        return group.create_dataset(name, shape=(0,) + row_shape, maxshape=(None,) + row_shape,
                                    dtype=dtype, chunks=(chunk_rows,) + row_shape, **kw)

    def _create_layout(self) -> None:
        root = self._f.create_group("VTKHDF")
        root.attrs["Version"] = np.array(VTKHDF_VERSION, dtype=np.int64)
        root.attrs["Type"] = np.bytes_(b"PolyData")  # fixed-length ASCII string
        self._ds(root, "NumberOfPoints", np.int64)
        root.create_group("PointData")
        for topo in TOPOLOGIES:
            g = root.create_group(topo)
            self._ds(g, "NumberOfCells", np.int64)
            self._ds(g, "NumberOfConnectivityIds", np.int64)
            # Offsets/Connectivity of Vertices are created with the first frame
            # (chunk size from its N); the empty topologies get small chunks.
            if topo != "Vertices":
                self._ds(g, "Offsets", np.int64)
                self._ds(g, "Connectivity", np.int64)
        steps = root.create_group("Steps")
        steps.attrs["NSteps"] = np.int64(0)
        self._ds(steps, "Values", np.float64)
        self._ds(steps, "PartOffsets", np.int64)
        self._ds(steps, "NumberOfParts", np.int64)
        self._ds(steps, "PointOffsets", np.int64)
        self._ds(steps, "CellOffsets", np.int64, (len(TOPOLOGIES),))
        self._ds(steps, "ConnectivityIdOffsets", np.int64, (len(TOPOLOGIES),))
        steps.create_group("PointDataOffsets")

    def _create_bulk(self, n: int, fields: dict[str, np.ndarray]) -> None:
        root = self._f["VTKHDF"]
        self._ds(root, "Points", self._precision, (3,),
                 _chunk_rows(n, 3 * self._precision.itemsize), bulk=True)
        vg = root["Vertices"]
        self._ds(vg, "Offsets", np.int64, (), _chunk_rows(n + 1, 8), bulk=True)
        self._ds(vg, "Connectivity", np.int64, (), _chunk_rows(n, 8), bulk=True)
        spec: dict[str, tuple[np.dtype, tuple[int, ...]]] = {}
        for name, arr in fields.items():
            dtype = self._storage_dtype(name, arr.dtype)
            comp = tuple(arr.shape[1:])
            row_nbytes = dtype.itemsize * int(np.prod(comp, dtype=np.int64))
            self._ds(root["PointData"], name, dtype, comp, _chunk_rows(n, row_nbytes), bulk=True)
            self._ds(root["Steps/PointDataOffsets"], name, np.int64)
            spec[name] = (dtype, comp)
        self._fields = spec

    def _storage_dtype(self, name: str, dtype: np.dtype) -> np.dtype:
        if dtype.kind == "f":
            return self._precision
        if dtype.kind == "b":
            return np.dtype(np.uint8)
        if dtype.kind in "iu":
            return dtype.newbyteorder("=")
        raise ValueError(f"field {name!r}: unsupported dtype {dtype} (need float, int or bool)")

    # ------------------------------------------------------------------ API
    @property
    def n_frames(self) -> int:
        """Number of frames written (and flushed) so far."""
        return self._n_steps

    def write_frame(self, time: float, points: np.ndarray,
                    fields: Mapping[str, np.ndarray] | None = None,
                    field_data: Mapping[str, Any] | None = None) -> None:
        """Append one frame and flush it to disk.

        Parameters
        ----------
        time:
            Simulation time of the frame (simulation time unit), finite.
        points:
            Particle positions, shape ``(N, 3)`` (simulation length unit).
            ``N`` may differ between frames (including ``N = 0``).
        fields:
            Per-particle arrays, each of shape ``(N,)`` (scalar) or ``(N, k)``
            (``k``-component vector/tensor).  Names must not contain ``/`` or
            ``.``.  The set of names, the component shape and the kind
            (float / integer) of every field must be the same in every frame.
        field_data:
            Per-frame values that belong to the whole frame (VTK field data,
            e.g. conservation totals): name -> scalar or 1-D array of ``k``
            values, stored as one ``k``-component tuple per step
            (floats as float64).  Same names and ``k`` in every frame.

        Raises
        ------
        ValueError
            Bad shapes, a field set or field shape that differs from the first
            frame (the message names the field), or a closed writer.
        """
        if self._closed:
            raise ValueError(f"VTKHDFWriter for {self.path} is closed")
        t = float(time)
        if not np.isfinite(t):
            raise ValueError(f"time must be finite, got {time!r}")
        pts = np.asarray(points)
        if pts.ndim != 2 or pts.shape[1] != 3:
            raise ValueError(f"points must have shape (N, 3), got {pts.shape}")
        if pts.dtype.kind not in "fiu":
            raise ValueError(f"points must be numeric, got dtype {pts.dtype}")
        n = int(pts.shape[0])
        arrs = self._check_fields(n, fields or {})
        fdata = self._check_field_data(field_data or {})

        if self._fields is None:
            self._create_bulk(n, arrs)
        if self._field_data is None:
            self._create_field_data(fdata)

        root = self._f["VTKHDF"]
        steps = root["Steps"]
        s = self._n_steps
        p0 = self._n_points_total
        v0 = self._n_verts_total

        # 1) bulk data
        _append(root["Points"], pts.astype(self._precision, copy=False))
        for name, arr in arrs.items():
            dtype, _ = self._fields[name]
            _append(root["PointData"][name], arr.astype(dtype, copy=False))
        ids = np.arange(n + 1, dtype=np.int64)
        _append(root["Vertices/Offsets"], ids)
        _append(root["Vertices/Connectivity"], ids[:n])
        zero = np.zeros(1, dtype=np.int64)
        for topo in TOPOLOGIES[1:]:
            _append(root[topo]["Offsets"], zero)
        for name, arr in fdata.items():
            ds = root["FieldData"][name]
            _append(ds, arr.reshape((1,) + ds.shape[1:]).astype(ds.dtype, copy=False))

        # 2) per-part counts
        one = np.array([n], dtype=np.int64)
        _append(root["NumberOfPoints"], one)
        _append(root["Vertices/NumberOfCells"], one)
        _append(root["Vertices/NumberOfConnectivityIds"], one)
        for topo in TOPOLOGIES[1:]:
            _append(root[topo]["NumberOfCells"], zero)
            _append(root[topo]["NumberOfConnectivityIds"], zero)

        # 3) per-step offsets
        _append(steps["Values"], np.array([t], dtype=np.float64))
        _append(steps["PartOffsets"], np.array([s], dtype=np.int64))
        _append(steps["NumberOfParts"], np.array([1], dtype=np.int64))
        _append(steps["PointOffsets"], np.array([p0], dtype=np.int64))
        cells = np.array([[v0, 0, 0, 0]], dtype=np.int64)
        _append(steps["CellOffsets"], cells)
        _append(steps["ConnectivityIdOffsets"], cells)
        for name in arrs:
            _append(steps["PointDataOffsets"][name], np.array([p0], dtype=np.int64))
        for name, arr in fdata.items():
            _append(steps["FieldDataOffsets"][name], np.array([s], dtype=np.int64))
            _append(steps["FieldDataSizes"][name], np.array([[arr.size, 1]], dtype=np.int64))

        # 4) commit: everything above on disk first (HDF5 writes a flush's dirty metadata in no set order), then
        # NSteps alone
        self._f.flush()
        steps.attrs["NSteps"] = np.int64(s + 1)
        self._f.flush()
        self._n_steps = s + 1
        self._n_points_total = p0 + n
        self._n_verts_total = v0 + n

    def _create_field_data(self, fdata: dict[str, np.ndarray]) -> None:
        spec: dict[str, tuple[np.dtype, int]] = {}
        if fdata:
            root = self._f["VTKHDF"]
            grp = root.create_group("FieldData")
            offs = root["Steps"].create_group("FieldDataOffsets")
            sizes = root["Steps"].create_group("FieldDataSizes")
            for name, arr in fdata.items():
                dtype = np.dtype(np.float64) if arr.dtype.kind == "f" else self._storage_dtype(name, arr.dtype)
                k = int(arr.size)
                self._ds(grp, name, dtype, () if k == 1 else (k,))
                self._ds(offs, name, np.int64)
                self._ds(sizes, name, np.int64, (2,))
                spec[name] = (dtype, k)
        self._field_data = spec

    def _check_field_data(self, field_data: Mapping[str, Any]) -> dict[str, np.ndarray]:
        out: dict[str, np.ndarray] = {}
        for name, value in field_data.items():
            if not isinstance(name, str) or not name or "/" in name or "." in name:
                raise ValueError(f"invalid field-data name {name!r} (non-empty, no '/' or '.')")
            arr = np.asarray(value)
            if arr.ndim > 1 or arr.size < 1 or arr.dtype.kind not in "fiub":
                raise ValueError(f"field data {name!r} must be a number or a 1-D numeric array, "
                                 f"got shape {arr.shape} dtype {arr.dtype}")
            out[name] = arr.reshape(-1)
        if self._field_data is not None:
            if set(out) != set(self._field_data):
                raise ValueError(f"field data {sorted(set(out) ^ set(self._field_data))} differ from the first "
                                 f"frame's (field data must be the same every frame: {sorted(self._field_data)})")
            for name, arr in out.items():
                dtype, k = self._field_data[name]
                if arr.size != k or (dtype.kind == "f") != (arr.dtype.kind == "f"):
                    raise ValueError(f"field data {name!r} has {arr.size} values of {arr.dtype}, "
                                     f"first frame had {k} of {dtype}")
        return out

    def _check_fields(self, n: int, fields: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
        arrs: dict[str, np.ndarray] = {}
        for name, value in fields.items():
            if not isinstance(name, str) or not name or "/" in name or "." in name:
                raise ValueError(f"invalid field name {name!r} (non-empty, no '/' or '.')")
            arr = np.asarray(value)
            if arr.ndim not in (1, 2) or arr.shape[0] != n:
                raise ValueError(f"field {name!r} must have shape ({n},) or ({n}, k), "
                                 f"got {arr.shape}")
            if arr.ndim == 2 and arr.shape[1] < 1:
                raise ValueError(f"field {name!r} has zero components")
            arrs[name] = arr
        if self._fields is not None:
            missing = [k for k in self._fields if k not in arrs]
            extra = [k for k in arrs if k not in self._fields]
            if missing:
                raise ValueError(f"field {missing[0]!r} missing in frame {self._n_steps} "
                                 f"(fields must be the same every frame: {sorted(self._fields)})")
            if extra:
                raise ValueError(f"field {extra[0]!r} not present in the first frame "
                                 f"(fields must be the same every frame: {sorted(self._fields)})")
            for name, arr in arrs.items():
                dtype, comp = self._fields[name]
                if tuple(arr.shape[1:]) != comp:
                    raise ValueError(f"field {name!r} has component shape {arr.shape[1:]}, "
                                     f"first frame had {comp}")
                kind = arr.dtype.kind
                if (dtype.kind == "f") != (kind == "f") or kind not in "fiub":
                    raise ValueError(f"field {name!r} has dtype {arr.dtype}, incompatible with "
                                     f"stored {dtype}")
        return arrs

    def close(self) -> None:
        """Flush and close the file (idempotent)."""
        if not self._closed:
            self._closed = True
            self._f.close()

    def __enter__(self) -> "VTKHDFWriter":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def __del__(self) -> None:  # pragma: no cover - best effort
        try:
            self.close()
        except Exception:
            pass


# --------------------------------------------------------------------------- #
# reader
# --------------------------------------------------------------------------- #
class VTKHDFReader:
    """Read a (temporal or static) VTKHDF PolyData file frame by frame.

    Opening validates the layout and the per-step offsets against the sizes of
    the data sets, so truncated or inconsistent files fail here, with a
    ``ValueError`` naming the file, instead of in :meth:`frame`.  Only the first
    ``NSteps`` steps are used (trailing entries of an interrupted write are
    ignored).  A file without a ``Steps`` group is read as one step at time 0.

    Properties: :attr:`n_steps`, :attr:`times` (``(n_steps,)`` float64),
    :attr:`field_names`, :attr:`attrs` (root attributes, JSON ones decoded).
    """

    def __init__(self, path: str | os.PathLike) -> None:
        self.path = Path(path)
        if not self.path.exists():
            raise ValueError(f"{self.path}: file not found")
        if not self.path.is_file():
            raise ValueError(f"{self.path}: not a regular file")
        try:
            is_h5 = h5py.is_hdf5(self.path)
        except OSError as exc:
            raise ValueError(f"{self.path}: cannot read file ({exc})") from exc
        if not is_h5:
            raise ValueError(f"{self.path}: not an HDF5 file")
        try:
            self._f = h5py.File(self.path, "r")
        except OSError as exc:
            if "lock" in str(exc):
                raise ValueError(f"{self.path}: HDF5 file is locked, probably still open for "
                                 f"writing by another process ({exc})") from exc
            raise ValueError(f"{self.path}: HDF5 file cannot be opened, "
                             f"truncated or corrupt? ({exc})") from exc
        try:
            self._load()
        except ValueError:
            self._f.close()
            raise
        except (OSError, KeyError, TypeError, RuntimeError) as exc:
            self._f.close()
            raise ValueError(f"{self.path}: corrupt or inconsistent VTKHDF file ({exc})") from exc

    # ------------------------------------------------------------ validation
    def _bad(self, what: str) -> ValueError:
        return ValueError(f"{self.path}: {what}")

    def _int1d(self, ds: Any, name: str) -> np.ndarray:
        if not isinstance(ds, h5py.Dataset) or ds.ndim != 1 or ds.dtype.kind not in "iu":
            raise self._bad(f"{name} must be a 1-D integer data set")
        return ds[()].astype(np.int64)

    def _load(self) -> None:
        f = self._f
        if "VTKHDF" not in f or not isinstance(f["VTKHDF"], h5py.Group):
            raise self._bad("not a VTKHDF file (no /VTKHDF group)")
        root = f["VTKHDF"]
        typ = root.attrs.get("Type")
        if isinstance(typ, np.ndarray) and typ.size == 1:
            typ = typ.reshape(()).item()
        if isinstance(typ, bytes):
            typ = typ.decode("ascii", errors="replace")
        if typ != "PolyData":
            raise self._bad(f"not a VTKHDF PolyData file (Type={typ!r})")
        ver = np.asarray(root.attrs.get("Version", []))
        if ver.shape != (2,) or ver.dtype.kind not in "iu" or int(ver[0]) != 2:
            raise self._bad(f"unsupported VTKHDF Version {ver.tolist()} (need [2, x])")

        if "Points" not in root and "Steps" in root and np.all(np.asarray(root["Steps"].attrs.get("NSteps", -1)) == 0):
            raise self._bad("no finished frame (NSteps = 0: the writer stopped before its first frame was written)")
        for name in ("NumberOfPoints", "Points"):
            if name not in root:
                raise self._bad(f"missing /VTKHDF/{name}")
        pts = root["Points"]
        if not isinstance(pts, h5py.Dataset) or pts.ndim != 2 or pts.shape[1] != 3:
            raise self._bad("/VTKHDF/Points must have shape (M, 3)")
        n_pts_part = self._int1d(root["NumberOfPoints"], "/VTKHDF/NumberOfPoints")
        n_parts_total = n_pts_part.size

        if "Steps" in root:
            steps = root["Steps"]
            if "NSteps" not in steps.attrs:
                raise self._bad("/VTKHDF/Steps has no NSteps attribute")
            ns = int(np.asarray(steps.attrs["NSteps"]).reshape(-1)[0])
            if ns < 0:
                raise self._bad(f"negative NSteps={ns}")

            def per_step(name: str, default: np.ndarray | None = None) -> np.ndarray:
                if name not in steps:
                    if default is None:
                        raise self._bad(f"missing /VTKHDF/Steps/{name}")
                    return default
                ds = steps[name]
                if not isinstance(ds, h5py.Dataset) or ds.shape[:1] == () or ds.shape[0] < ns:
                    raise self._bad(f"/VTKHDF/Steps/{name} has fewer than NSteps={ns} entries")
                return ds[:ns]

            times = np.asarray(per_step("Values"), dtype=np.float64).reshape(ns)
            part_off = np.asarray(per_step("PartOffsets", np.arange(ns)), dtype=np.int64)
            if "NumberOfParts" in steps:
                n_parts = np.asarray(per_step("NumberOfParts"), dtype=np.int64)
            else:
                per = n_parts_total // ns if ns else 0
                n_parts = np.full(ns, per, dtype=np.int64)
            point_off = np.asarray(per_step("PointOffsets"), dtype=np.int64)
            pdo_grp = steps.get("PointDataOffsets")
            cell_off = steps.get("CellOffsets")
            conn_off = steps.get("ConnectivityIdOffsets")
            cell_off = (np.asarray(per_step("CellOffsets"), dtype=np.int64)
                        if cell_off is not None else np.zeros((ns, 4), np.int64))
            conn_off = (np.asarray(per_step("ConnectivityIdOffsets"), dtype=np.int64)
                        if conn_off is not None else np.zeros((ns, 4), np.int64))
            if cell_off.shape != (ns, 4) or conn_off.shape != (ns, 4):
                raise self._bad("Steps/CellOffsets and ConnectivityIdOffsets must be (NSteps, 4)")
        else:
            ns = 1
            times = np.zeros(1)
            part_off = np.zeros(1, np.int64)
            n_parts = np.array([n_parts_total], np.int64)
            point_off = np.zeros(1, np.int64)
            cell_off = np.zeros((1, 4), np.int64)
            conn_off = np.zeros((1, 4), np.int64)
            pdo_grp = None

        if (np.any(part_off < 0) or np.any(n_parts < 0) or np.any(point_off < 0)
                or np.any(cell_off < 0) or np.any(conn_off < 0)):
            raise self._bad("negative offsets in /VTKHDF/Steps")
        # the parts the NSteps finished steps address; entries beyond are a killed writer's unfinished frame (HDF5
        # may have written any of its per-part counts)
        n_parts_used = int(np.max(part_off + n_parts)) if ns else 0
        if n_parts_used > n_parts_total:
            raise self._bad(f"Steps/PartOffsets + NumberOfParts exceed the "
                            f"{n_parts_total} entries of /VTKHDF/NumberOfPoints")
        if np.any(n_pts_part < 0):
            raise self._bad("negative /VTKHDF/NumberOfPoints")

        csum = np.concatenate([[0], np.cumsum(n_pts_part)])

        def part_sum(counts_csum: np.ndarray) -> np.ndarray:
            return counts_csum[part_off + n_parts] - counts_csum[part_off]

        n_pts_step = part_sum(csum)
        if ns and int(np.max(point_off + n_pts_step)) > pts.shape[0]:
            raise self._bad(f"Steps/PointOffsets + NumberOfPoints exceed the "
                            f"{pts.shape[0]} rows of /VTKHDF/Points (truncated file?)")

        # cell topologies: check the slices the offsets address exist
        for t, topo in enumerate(TOPOLOGIES):
            if topo not in root:
                continue
            g = root[topo]
            for name in ("NumberOfCells", "NumberOfConnectivityIds", "Offsets", "Connectivity"):
                if name not in g:
                    raise self._bad(f"missing /VTKHDF/{topo}/{name}")
            nc = self._int1d(g["NumberOfCells"], f"/VTKHDF/{topo}/NumberOfCells")
            nci = self._int1d(g["NumberOfConnectivityIds"],
                              f"/VTKHDF/{topo}/NumberOfConnectivityIds")
            if nc.size < n_parts_used or nci.size < n_parts_used:
                raise self._bad(f"/VTKHDF/{topo} counts have fewer entries than the "
                                f"{n_parts_used} parts of the NSteps={ns} steps")
            nc, nci = nc[:n_parts_used], nci[:n_parts_used]
            if np.any(nc < 0) or np.any(nci < 0):
                raise self._bad(f"negative counts in /VTKHDF/{topo}")
            nc_csum = np.concatenate([[0], np.cumsum(nc)])
            nci_csum = np.concatenate([[0], np.cumsum(nci)])
            # each part stores NumberOfCells + 1 offsets
            need_off = cell_off[:, t] + part_off + part_sum(nc_csum) + n_parts
            need_conn = conn_off[:, t] + part_sum(nci_csum)
            if ns and int(np.max(need_off)) > g["Offsets"].shape[0]:
                raise self._bad(f"Steps/CellOffsets address beyond /VTKHDF/{topo}/Offsets "
                                f"({g['Offsets'].shape[0]} entries; truncated file?)")
            if ns and int(np.max(need_conn)) > g["Connectivity"].shape[0]:
                raise self._bad(f"Steps/ConnectivityIdOffsets address beyond "
                                f"/VTKHDF/{topo}/Connectivity (truncated file?)")

        # point data
        pd = root.get("PointData")
        names: list[str] = []
        pd_off: dict[str, np.ndarray] = {}
        if pd is not None:
            for name, ds in pd.items():
                if not isinstance(ds, h5py.Dataset) or ds.ndim < 1:
                    continue
                if pdo_grp is not None and name in pdo_grp:
                    ods = pdo_grp[name]
                    if not isinstance(ods, h5py.Dataset) or ods.shape[0] < ns:
                        raise self._bad(f"Steps/PointDataOffsets/{name} has fewer than "
                                        f"NSteps={ns} entries")
                    off = np.asarray(ods[:ns], dtype=np.int64).reshape(ns)
                else:
                    off = point_off.copy()
                if np.any(off < 0) or (ns and int(np.max(off + n_pts_step)) > ds.shape[0]):
                    raise self._bad(f"PointData/{name}: offsets exceed its {ds.shape[0]} "
                                    f"rows (truncated file?)")
                names.append(name)
                pd_off[name] = off

        # field data (one tuple per step, addressed by Steps/FieldDataOffsets)
        fd = root.get("FieldData")
        fd_off: dict[str, np.ndarray] = {}
        fdo_grp = root["Steps"].get("FieldDataOffsets") if "Steps" in root else None
        if isinstance(fd, h5py.Group):
            for name, ds in fd.items():
                if not isinstance(ds, h5py.Dataset) or ds.ndim not in (1, 2):
                    continue
                if fdo_grp is not None and name in fdo_grp:
                    ods = fdo_grp[name]
                    if not isinstance(ods, h5py.Dataset) or ods.ndim != 1 or ods.shape[0] < ns:
                        raise self._bad(f"Steps/FieldDataOffsets/{name} has fewer than NSteps={ns} entries")
                    off = np.asarray(ods[:ns], dtype=np.int64)
                else:
                    off = np.zeros(ns, dtype=np.int64)  # static field data: the same tuple every step
                if np.any(off < 0) or (ns and int(np.max(off)) >= ds.shape[0]):
                    raise self._bad(f"FieldData/{name}: offsets exceed its {ds.shape[0]} rows (truncated file?)")
                fd_off[name] = off
        self._fd_off = fd_off

        self._times = times
        self._point_off = point_off
        self._n_pts_step = n_pts_step
        self._pd_off = pd_off
        self._names = names
        self._attrs = self._read_attrs()

    def _read_attrs(self) -> dict[str, Any]:
        raw = dict(self._f.attrs)
        json_keys: list[str] = []
        if JSON_ATTRS_KEY in raw:
            try:
                json_keys = list(json.loads(_from_attr_value(raw.pop(JSON_ATTRS_KEY))))
            except (TypeError, ValueError):
                json_keys = []
        out: dict[str, Any] = {}
        for key, value in raw.items():
            value = _from_attr_value(value)
            if key in json_keys and isinstance(value, str):
                try:
                    value = json.loads(value)
                except ValueError:
                    pass
            out[key] = value
        return out

    # ------------------------------------------------------------------ API
    @property
    def n_steps(self) -> int:
        """Number of complete frames in the file."""
        return int(self._times.size)

    @property
    def times(self) -> np.ndarray:
        """Frame times, shape ``(n_steps,)`` float64 (simulation time unit)."""
        return self._times.copy()

    @property
    def field_names(self) -> list[str]:
        """Names of the point-data fields (sorted as stored in the file)."""
        return list(self._names)

    @property
    def field_data_names(self) -> list[str]:
        """Names of the per-frame field-data arrays (e.g. conservation totals)."""
        return list(self._fd_off)

    def field_data(self, k: int) -> dict[str, np.ndarray]:
        """Field data of frame ``k``: name -> 1-D array of its components."""
        k = self._index(k)
        grp = self._f["VTKHDF"]["FieldData"] if self._fd_off else None
        return {name: np.atleast_1d(grp[name][int(off[k])]) for name, off in self._fd_off.items()}

    def field_data_series(self) -> dict[str, np.ndarray]:
        """Every frame's field data: name -> array of shape ``(n_steps,)`` or ``(n_steps, k)``."""
        out = {}
        for name, off in self._fd_off.items():
            ds = self._f["VTKHDF"]["FieldData"][name]
            out[name] = ds[()][off] if off.size else np.zeros((0,) + ds.shape[1:], ds.dtype)
        return out

    @property
    def attrs(self) -> dict[str, Any]:
        """Root attributes (provenance); JSON-encoded values are decoded."""
        return dict(self._attrs)

    def n_points(self, k: int) -> int:
        """Number of particles in frame ``k``."""
        return int(self._n_pts_step[self._index(k)])

    def _index(self, k: int) -> int:
        k = int(k)
        n = self.n_steps
        if k < 0:
            k += n
        if not 0 <= k < n:
            raise IndexError(f"{self.path}: frame {k} out of range (n_steps={n})")
        return k

    def frame(self, k: int) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """Return ``(points, fields)`` of frame ``k`` (negative ``k`` counts from the end).

        ``points`` has shape ``(N, 3)`` in the stored precision; ``fields`` maps
        each name to an array of shape ``(N,)`` or ``(N, k)`` in its stored type.
        """
        k = self._index(k)
        n = int(self._n_pts_step[k])
        root = self._f["VTKHDF"]
        try:
            p0 = int(self._point_off[k])
            points = root["Points"][p0:p0 + n]
            fields = {}
            for name in self._names:
                o = int(self._pd_off[name][k])
                fields[name] = root["PointData"][name][o:o + n]
        except OSError as exc:
            raise ValueError(f"{self.path}: cannot read frame {k}, corrupt file ({exc})") from exc
        return points, fields

    def close(self) -> None:
        """Close the file (idempotent)."""
        try:
            self._f.close()
        except Exception:  # pragma: no cover
            pass

    def __len__(self) -> int:
        return self.n_steps

    def __enter__(self) -> "VTKHDFReader":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()
