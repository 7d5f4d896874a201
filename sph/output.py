"""Crash-safe output of an SPH run.

Every file a run produces is written *atomically*: the content goes to a
hidden temporary file in the destination folder (``.<name>.<pid>-<hex>.tmp``),
which is flushed and ``os.fsync``-ed and then moved over the destination with
``os.replace``; finally the folder itself is fsync-ed so the rename is durable.
A reader (or a run resumed after ``kill -9``) therefore only ever sees either
the previous complete version of a file or the new complete version, and the
PVD collection is rewritten only after the frame it adds is in place, so it
never references a missing or partial frame.

Files written into ``out_dir``:

``particles_00000.vtu ...``  one VTK UnstructuredGrid (vertex cells) per frame
``particles.pvd``            ParaView collection of (time, frame file)
``probes.csv``               ``time,<probe names>`` then one row per step
``summary.json``             final run summary
``checkpoint.npz``           everything needed to continue a run bit-identically

Stale temporaries left by a killed run are hidden names (leading ``.``) and
are removed by :class:`FrameWriter` / :class:`ProbeWriter` on construction.
"""

from __future__ import annotations

import base64
import contextlib
import json
import math
import os
import re
import secrets
import warnings
import xml.etree.ElementTree as ET
from collections.abc import Iterator, Mapping, Sequence
from typing import Any, BinaryIO
from xml.sax.saxutils import quoteattr

import numpy as np

__all__ = [
    "atomic_write_bytes",
    "atomic_write_text",
    "remove_stale_temporaries",
    "FrameWriter",
    "ProbeWriter",
    "write_summary",
    "save_checkpoint",
    "load_checkpoint",
    "read_pvd",
    "PVD_NAME",
    "PROBES_NAME",
    "SUMMARY_NAME",
    "CHECKPOINT_NAME",
]

PVD_NAME = "particles.pvd"
PROBES_NAME = "probes.csv"
SUMMARY_NAME = "summary.json"
CHECKPOINT_NAME = "checkpoint.npz"
FRAME_PATTERN = "particles_{:05d}.vtu"
_FRAME_RE = re.compile(r"^particles_(\d+)\.vtu$")

# Temporary names: ".<target name>.<pid>-<8 hex>.tmp" in the target's folder.
_TMP_RE = re.compile(r"^\.(?P<name>.+)\.(?P<pid>\d+)-[0-9a-f]{8}\.tmp$")

#: Set to False to skip os.fsync (e.g. in unit tests).  Atomicity against a
#: killed process does not depend on fsync (os.replace is atomic either way);
#: fsync only adds durability against an OS crash or power loss.
FSYNC = True

# Tolerance used when comparing times against a resume time.
_TIME_TOL = 1e-12


def _time_cut(t: float) -> float:
    """Largest time kept when resuming at ``t``."""
    t = float(t)
    return t + _TIME_TOL * max(1.0, abs(t))


# ---------------------------------------------------------------------------
# atomic writing
# ---------------------------------------------------------------------------


def _tmp_path(path: str) -> str:
    folder, name = os.path.split(path)
    return os.path.join(folder, f".{name}.{os.getpid()}-{secrets.token_hex(4)}.tmp")


def _fsync_file(path: str) -> None:
    if not FSYNC:
        return
    fd = os.open(path, os.O_RDWR if os.name == "nt" else os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _fsync_dir(folder: str) -> None:
    """Make a rename in ``folder`` durable (POSIX only; a no-op elsewhere)."""
    if not FSYNC or os.name != "posix":
        return
    try:
        fd = os.open(folder or ".", os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:  # some file systems refuse fsync on directories
        pass
    finally:
        os.close(fd)


@contextlib.contextmanager
def _atomic_path(path: str | os.PathLike) -> Iterator[str]:
    """Yield a temporary path next to ``path``; on success make it ``path``.

    The body must create the temporary file (any writer will do).  It is then
    fsync-ed and renamed over ``path``.  On any exception the temporary is
    removed and ``path`` is left untouched.
    """
    path = os.path.abspath(os.fspath(path))
    tmp = _tmp_path(path)
    try:
        yield tmp
        if not os.path.isfile(tmp):
            raise OSError(f"temporary file for {path!r} was not created")
        _fsync_file(tmp)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise
    _fsync_dir(os.path.dirname(path))


@contextlib.contextmanager
def _atomic_file(path: str | os.PathLike) -> Iterator[BinaryIO]:
    """Binary file object whose content replaces ``path`` atomically on exit."""
    with _atomic_path(path) as tmp:
        with open(tmp, "xb") as f:
            yield f
            f.flush()


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically (temp file, fsync, os.replace)."""
    data = memoryview(data)  # type check before anything touches the disk
    with _atomic_file(path) as f:
        f.write(data)


def atomic_write_text(path: str | os.PathLike, text: str) -> None:
    """Write ``text`` (UTF-8, newlines untranslated) to ``path`` atomically."""
    if not isinstance(text, str):
        raise TypeError(f"text must be str, not {type(text).__name__}")
    atomic_write_bytes(path, text.encode("utf-8"))


def _pid_alive(pid: int) -> bool:
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # exists, owned by someone else
        return True
    except (OSError, OverflowError):
        return False
    return True


def remove_stale_temporaries(out_dir: str | os.PathLike) -> list[str]:
    """Delete temporaries left in ``out_dir`` by killed writers.

    Only names of the form ``.<name>.<pid>-<hex>.tmp`` are touched, and only
    if the process ``pid`` no longer exists (or is this process), so a writer
    still running in the same folder is not disturbed.  Returns the removed
    names.
    """
    removed: list[str] = []
    try:
        names = os.listdir(out_dir)
    except FileNotFoundError:
        return removed
    me = os.getpid()
    for name in names:
        m = _TMP_RE.match(name)
        if m is None:
            continue
        pid = int(m.group("pid"))
        if pid != me and _pid_alive(pid):
            continue
        with contextlib.suppress(FileNotFoundError):
            os.unlink(os.path.join(out_dir, name))
            removed.append(name)
    return removed


# ---------------------------------------------------------------------------
# frames (VTU) and the PVD collection
# ---------------------------------------------------------------------------


def read_pvd(path: str | os.PathLike) -> list[tuple[float, str]]:
    """(time, file) of every DataSet of a PVD collection, in file order."""
    root = ET.parse(os.fspath(path)).getroot()
    frames: list[tuple[float, str]] = []
    for collection in root.iter("Collection"):
        for ds in collection.findall("DataSet"):
            frames.append((float(ds.attrib.get("timestep", 0.0)), ds.attrib["file"]))
    return frames


def _pvd_text(frames: Sequence[tuple[float, str]]) -> str:
    lines = [
        '<?xml version="1.0"?>',
        '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">',
        "  <Collection>",
    ]
    for t, fname in frames:
        lines.append(
            f'    <DataSet timestep="{float(t)!r}" group="" part="0" file={quoteattr(fname)}/>'
        )
    lines += ["  </Collection>", "</VTKFile>", ""]
    return "\n".join(lines)


def _point_array(name: str, value: Any, n: int) -> np.ndarray:
    if not isinstance(name, str) or not name:
        raise ValueError(f"point_data names must be non-empty strings, got {name!r}")
    arr = np.asarray(value)
    if arr.dtype == np.bool_:
        arr = arr.astype(np.uint8)
    elif arr.dtype == np.float16:  # VTK has no half floats
        arr = arr.astype(np.float32)
    if arr.dtype.kind not in "iuf":
        raise TypeError(f"point_data[{name!r}] has unsupported dtype {arr.dtype}")
    if arr.ndim not in (1, 2) or arr.shape[0] != n:
        raise ValueError(f"point_data[{name!r}] must have shape (N,) or (N, k) with N={n}, got {arr.shape}")
    if arr.ndim == 2 and arr.shape[1] == 2:  # 2-D vector -> 3 components for ParaView
        arr = np.concatenate([arr, np.zeros((n, 1), dtype=arr.dtype)], axis=1)
    return np.ascontiguousarray(arr)


def _points3(positions: Any) -> np.ndarray:
    pos = np.asarray(positions, dtype=np.float64)
    if pos.ndim != 2 or pos.shape[1] not in (2, 3):
        raise ValueError(f"positions must have shape (N, 2), got {pos.shape}")
    points = np.zeros((pos.shape[0], 3), dtype=np.float64)
    points[:, : pos.shape[1]] = pos
    return points


def _write_grid(path: str, points: np.ndarray, cells: np.ndarray, celltype: int,
                point_data: Mapping[str, Any], time: float | None) -> None:
    """One VTU writer for every file: cells of one type (each row a cell's point
    indices), the point data, the time as field data "TimeValue"; appended raw data,
    uncompressed (zlib took five times as long for 30% fewer bytes), written atomically."""
    import pyvista as pv
    from vtkmodules.vtkIOXML import vtkXMLUnstructuredGridWriter

    n = points.shape[0]
    arrays = {name: _point_array(name, value, n) for name, value in point_data.items()}
    cells = np.asarray(cells, dtype=np.int64)
    flat = np.column_stack([np.full(len(cells), cells.shape[1], dtype=np.int64), cells]).ravel()
    grid = pv.UnstructuredGrid(flat, np.full(len(cells), celltype, dtype=np.uint8), points)
    for name, arr in arrays.items():
        grid.point_data[name] = arr
    if time is not None:
        grid.field_data["TimeValue"] = np.array([float(time)], dtype=np.float64)

    writer = vtkXMLUnstructuredGridWriter()
    writer.SetInputData(grid)
    writer.SetDataModeToAppended()
    writer.EncodeAppendedDataOff()
    writer.SetCompressorTypeToNone()
    writer.SetHeaderTypeToUInt64()
    with _atomic_path(path) as tmp:
        writer.SetFileName(tmp)
        if writer.Write() != 1:
            raise OSError(f"VTK could not write {tmp!r}")


def _write_vtu(path: str, time: float, positions: Any, point_data: Mapping[str, Any]) -> None:
    import pyvista as pv

    points = _points3(positions)
    vertices = np.arange(points.shape[0], dtype=np.int64)[:, None]
    _write_grid(path, points, vertices, int(pv.CellType.VERTEX), point_data, time)


def write_triangles_vtu(path: str | os.PathLike, positions: Any, triangles: Any,
                        point_data: Mapping[str, Any]) -> None:
    """A triangle mesh (positions (N, 2), triangles (M, 3) point indices) with its
    point data, through the writer of the particle frames (the FEM fields, fem.vtu)."""
    import pyvista as pv

    _write_grid(os.fspath(path), _points3(positions), np.asarray(triangles), int(pv.CellType.TRIANGLE),
                point_data, None)


def _remove_quietly(path: str) -> None:
    with contextlib.suppress(FileNotFoundError):
        os.unlink(path)


class FrameWriter:
    """Writes ``particles_NNNNN.vtu`` frames and keeps ``particles.pvd`` current.

    ``resume_time=None`` starts a new series: an existing ``particles.pvd``
    and all ``particles_NNNNN.vtu`` files in ``out_dir`` are deleted.
    ``resume_time=t`` keeps the frames of the existing PVD with time <= t
    (within 1e-12), deletes every other ``particles_NNNNN.vtu`` and continues
    the numbering after the kept frames.

    Attributes: ``out_dir``, ``pvd_path``, ``frames`` (list of (time, file
    name relative to ``out_dir``)).
    """

    def __init__(self, out_dir: str | os.PathLike, resume_time: float | None = None):
        self.out_dir = os.path.abspath(os.fspath(out_dir))
        os.makedirs(self.out_dir, exist_ok=True)
        self.pvd_path = os.path.join(self.out_dir, PVD_NAME)
        remove_stale_temporaries(self.out_dir)

        kept: list[tuple[float, str]] = []
        if resume_time is not None and os.path.isfile(self.pvd_path):
            cut = _time_cut(resume_time)
            for t, fname in read_pvd(self.pvd_path):
                if t <= cut and os.path.isfile(os.path.join(self.out_dir, fname)):
                    kept.append((t, fname))
        self.frames: list[tuple[float, str]] = kept

        # The PVD is made consistent first, then unlisted frames are deleted,
        # so at no instant does the PVD reference a missing file.  An empty
        # collection is not written (pyvista cannot read one): it is removed.
        if kept:
            atomic_write_text(self.pvd_path, _pvd_text(kept))
        else:
            _remove_quietly(self.pvd_path)
            _fsync_dir(self.out_dir)
        keep_names = {fname for _, fname in kept}
        for name in os.listdir(self.out_dir):
            if _FRAME_RE.match(name) and name not in keep_names:
                _remove_quietly(os.path.join(self.out_dir, name))

        indices = [int(m.group(1)) for _, f in kept if (m := _FRAME_RE.match(os.path.basename(f)))]
        self._next_index = max(indices) + 1 if indices else len(kept)

    @property
    def next_index(self) -> int:
        """Number of the next frame file."""
        return self._next_index

    def write(self, time: float, positions: Any, point_data: Mapping[str, Any] | None = None) -> str:
        """Write one frame at ``time`` and add it to the PVD; returns its path.

        Writing again at the time of the last frame (within 1e-12) replaces
        that frame; a time earlier than the last frame raises ``ValueError``.
        """
        time = float(time)
        if not math.isfinite(time):
            raise ValueError(f"frame time must be finite, got {time!r}")
        frames = list(self.frames)
        index = self._next_index
        if frames:
            last_t, last_name = frames[-1]
            if time <= _time_cut(last_t) and time >= last_t - _TIME_TOL * max(1.0, abs(last_t)):
                frames.pop()  # same time again (e.g. after a resume): overwrite that frame
                m = _FRAME_RE.match(os.path.basename(last_name))
                index = int(m.group(1)) if m else index
            elif time < last_t:
                raise ValueError(f"frame time {time!r} is earlier than the last frame ({last_t!r})")
        name = FRAME_PATTERN.format(index)
        path = os.path.join(self.out_dir, name)
        _write_vtu(path, time, positions, point_data or {})
        frames.append((time, name))
        atomic_write_text(self.pvd_path, _pvd_text(frames))
        self.frames = frames
        self._next_index = max(self._next_index, index + 1)
        return path


# ---------------------------------------------------------------------------
# probes.csv
# ---------------------------------------------------------------------------


def _fmt(x: Any) -> str:
    return repr(float(x))  # shortest exact repr; NaN -> 'nan', inf -> 'inf'


class ProbeWriter:
    """Time series of probe values, rewritten whole (atomically) by ``flush``.

    The file is ``probes.csv``: header ``time,<name1>,...`` and one row per
    ``add``.  Construction writes the file (header only for a new run, or the
    rows with time <= ``resume_time`` (within 1e-12) of the existing file when
    resuming), so the file on disk always matches the writer's state as of
    the last flush.
    """

    def __init__(self, out_dir: str | os.PathLike, names: Sequence[str], resume_time: float | None = None,
                 filename: str = PROBES_NAME):
        self.out_dir = os.path.abspath(os.fspath(out_dir))
        os.makedirs(self.out_dir, exist_ok=True)
        self.path = os.path.join(self.out_dir, filename)
        self.names = [str(n) for n in names]
        for n in self.names:
            if not n or any(c in n for c in ',\n\r"'):
                raise ValueError(f"invalid probe name {n!r}")
        self.header = ",".join(["time", *self.names])
        remove_stale_temporaries(self.out_dir)

        self._times: list[float] = []
        self._lines: list[str] = []
        if resume_time is not None:
            if os.path.isfile(self.path):
                self._load(_time_cut(resume_time))
            # no rows before a resume at t = 0 (a checkpoint of the start) lose nothing
            last = self._times[-1] if self._times else None
            if (0.0 if last is None else last) < float(resume_time) - _TIME_TOL * max(1.0, abs(float(resume_time))):
                warnings.warn(
                    f"{self.path}: last probe row (t={last!r}) is before the resume time "
                    f"{float(resume_time)!r}; rows were lost (flush probes before saving a checkpoint)",
                    RuntimeWarning,
                    stacklevel=2,
                )
        self.flush()

    def _load(self, cut: float) -> None:
        with open(self.path, encoding="utf-8") as f:
            header = f.readline().rstrip("\r\n")
            if header != self.header:
                raise ValueError(f"{self.path}: header {header!r} does not match probes {self.header!r}")
            ncol = len(self.names) + 1
            for lineno, line in enumerate(f, start=2):
                line = line.rstrip("\r\n")
                if not line:
                    continue
                fields = line.split(",")
                if len(fields) != ncol:
                    raise ValueError(f"{self.path}:{lineno}: expected {ncol} fields, got {len(fields)}")
                t = float(fields[0])
                if t <= cut:
                    self._times.append(t)
                    self._lines.append(line + "\n")

    def __len__(self) -> int:
        return len(self._lines)

    @property
    def times(self) -> list[float]:
        return list(self._times)

    def add(self, time: float, values: Sequence[float]) -> None:
        """Append one row (in memory; call ``flush`` to write the file)."""
        vals = np.asarray(values, dtype=np.float64).ravel()
        if vals.size != len(self.names):
            raise ValueError(f"expected {len(self.names)} probe values, got {vals.size}")
        time = float(time)
        self._times.append(time)
        self._lines.append(",".join([_fmt(time), *map(_fmt, vals.tolist())]) + "\n")

    def flush(self) -> None:
        """Rewrite the whole ``probes.csv`` atomically."""
        atomic_write_text(self.path, self.header + "\n" + "".join(self._lines))


# ---------------------------------------------------------------------------
# summary.json
# ---------------------------------------------------------------------------


def _jsonable(obj: Any) -> Any:
    if obj is None or isinstance(obj, (bool, str)):
        return obj
    if isinstance(obj, np.generic):
        return _jsonable(obj.item())
    if isinstance(obj, int):
        return int(obj)
    if isinstance(obj, float):
        return float(obj) if math.isfinite(obj) else None
    if isinstance(obj, complex):
        return [_jsonable(obj.real), _jsonable(obj.imag)]
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    if isinstance(obj, Mapping):
        return {str(_jsonable(k)) if not isinstance(k, str) else k: _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, (set, frozenset)):
        return [_jsonable(v) for v in sorted(obj, key=repr)]
    if isinstance(obj, os.PathLike):
        return os.fspath(obj)
    if isinstance(obj, bytes):
        return obj.decode("utf-8", errors="replace")
    return str(obj)


def write_summary(out_dir: str | os.PathLike, summary: Mapping[str, Any]) -> str:
    """Write ``summary.json`` atomically; returns its path.

    numpy scalars/arrays become plain JSON numbers/lists; NaN and +-inf
    become ``null``; unknown objects are written as ``str(obj)``.
    """
    out_dir = os.fspath(out_dir)
    os.makedirs(out_dir, exist_ok=True)
    path = os.path.join(out_dir, SUMMARY_NAME)
    text = json.dumps(_jsonable(summary), indent=2, sort_keys=True, allow_nan=False) + "\n"
    atomic_write_text(path, text)
    return path


# ---------------------------------------------------------------------------
# checkpoint.npz
# ---------------------------------------------------------------------------

_META_KEY = "__checkpoint_meta__"
_CKPT_FORMAT = 1
_TAGS = ("__ndarray__", "__npscalar__", "__tuple__", "__bytes__", "__dict__")


def _check_dtype(dtype: np.dtype) -> None:
    if dtype.hasobject:
        raise TypeError("object arrays cannot be checkpointed")


def _enc(obj: Any) -> Any:
    """Exact, pickle-free JSON encoding of nested Python/numpy values."""
    if obj is None or isinstance(obj, (bool, str)):
        return obj
    if isinstance(obj, np.ndarray):
        _check_dtype(obj.dtype)
        a = np.ascontiguousarray(obj)
        return {"__ndarray__": a.dtype.str, "shape": list(a.shape),
                "data": base64.b64encode(a.tobytes()).decode("ascii")}
    if isinstance(obj, np.generic):
        _check_dtype(obj.dtype)
        return {"__npscalar__": obj.dtype.str, "data": base64.b64encode(obj.tobytes()).decode("ascii")}
    if isinstance(obj, (int, float)):  # JSON round-trips Python ints/floats exactly (NaN/inf too)
        return obj
    if isinstance(obj, bytes):
        return {"__bytes__": base64.b64encode(obj).decode("ascii")}
    if isinstance(obj, tuple):
        return {"__tuple__": [_enc(v) for v in obj]}
    if isinstance(obj, list):
        return [_enc(v) for v in obj]
    if isinstance(obj, Mapping):
        out = {}
        for k, v in obj.items():
            if not isinstance(k, str):
                raise TypeError(f"checkpoint dict keys must be str, got {k!r}")
            out[k] = _enc(v)
        return {"__dict__": out} if any(t in out for t in _TAGS) else out
    raise TypeError(f"cannot checkpoint value of type {type(obj).__name__}")


def _dec(obj: Any) -> Any:
    if isinstance(obj, list):
        return [_dec(v) for v in obj]
    if not isinstance(obj, dict):
        return obj
    if "__ndarray__" in obj:
        dtype = np.dtype(obj["__ndarray__"])
        return np.frombuffer(base64.b64decode(obj["data"]), dtype=dtype).reshape(obj["shape"]).copy()
    if "__npscalar__" in obj:
        dtype = np.dtype(obj["__npscalar__"])
        return np.frombuffer(base64.b64decode(obj["data"]), dtype=dtype)[0]
    if "__tuple__" in obj:
        return tuple(_dec(v) for v in obj["__tuple__"])
    if "__bytes__" in obj:
        return base64.b64decode(obj["__bytes__"])
    if "__dict__" in obj:
        obj = obj["__dict__"]
    return {k: _dec(v) for k, v in obj.items()}


def _checkpoint_path(out_dir: str | os.PathLike) -> str:
    p = os.fspath(out_dir)
    return p if p.endswith(".npz") else os.path.join(p, CHECKPOINT_NAME)


def save_checkpoint(out_dir: str | os.PathLike, state: Mapping[str, Any]) -> str:
    """Write ``checkpoint.npz`` atomically; returns its path.

    Top-level ndarrays are stored as npz members (bitwise, dtype and shape
    preserved); numpy scalars come back as numpy scalars of the same dtype;
    Python ``None/bool/int/float/str/bytes`` and nested ``dict/list/tuple``
    (e.g. ``rng.bit_generator.state``, ndarrays inside included) come back
    as equal Python objects.  No pickling is used.  The previous checkpoint
    stays in place until the new one is complete.
    """
    path = _checkpoint_path(out_dir)
    os.makedirs(os.path.dirname(path) or ".", exist_ok=True)
    arrays: dict[str, np.ndarray] = {}
    entries: list[list[Any]] = []
    for key, value in state.items():
        if not isinstance(key, str) or not key or key == _META_KEY:
            raise ValueError(f"invalid checkpoint key {key!r}")
        if isinstance(value, np.ndarray):
            _check_dtype(value.dtype)
            arrays[key] = value
            entries.append([key, "array", None])
        elif isinstance(value, np.generic):
            _check_dtype(value.dtype)
            arrays[key] = np.asarray(value)
            entries.append([key, "npscalar", None])
        else:
            entries.append([key, "json", _enc(value)])
    meta = json.dumps({"format": _CKPT_FORMAT, "entries": entries})
    arrays[_META_KEY] = np.frombuffer(meta.encode("utf-8"), dtype=np.uint8)
    with _atomic_file(path) as f:
        np.savez(f, **arrays)
    return path


def load_checkpoint(out_dir: str | os.PathLike) -> dict[str, Any] | None:
    """Load what :func:`save_checkpoint` wrote, or ``None`` if there is none.

    ``out_dir`` may also be the path of an ``.npz`` file.
    """
    path = _checkpoint_path(out_dir)
    if not os.path.isfile(path):
        return None
    with np.load(path, allow_pickle=False) as z:
        meta = json.loads(bytes(z[_META_KEY]).decode("utf-8"))
        if meta.get("format") != _CKPT_FORMAT:
            raise ValueError(f"{path}: unsupported checkpoint format {meta.get('format')!r}")
        state: dict[str, Any] = {}
        for key, kind, value in meta["entries"]:
            if kind == "array":
                state[key] = z[key]
            elif kind == "npscalar":
                state[key] = z[key][()]
            else:
                state[key] = _dec(value)
    return state


def write_particles_vtu(path: str | os.PathLike, positions: Any, point_data: Mapping[str, Any],
                        time: float = 0.0) -> None:
    """One particle VTU file (vertex cells, z = 0), written atomically."""
    _write_vtu(os.fspath(path), time, positions, point_data)
