"""Reading a recording back: summaries, rows of an entity, last poses, the last map.

Uses :class:`rerun.chunk.RrdReader`. Rerun cuts rows into chunks as its batcher flushes,
which depends on timing, and gives every row and chunk a fresh id; a summary therefore
regroups rows per entity in the order they were logged (row ids increase within a
recording) and never looks at ids or chunk boundaries. Two recordings of the same logged
sequence have equal summaries.
"""

from __future__ import annotations

import hashlib
import math
import os
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc
from rerun.chunk import RrdReader

from fleet.recording import entities as ent
from fleet.recording import mapgrid

_ROW_ID = "rerun.controls.RowId"
_PROPERTIES = "/__properties"
_NS = 1e-9


@dataclass(frozen=True, eq=False)
class EntityRows:
    """All rows of one entity, in logging order.

    Attributes
    ----------
    path : str
        Entity path with a leading ``/``.
    static : (n,) bool
        Whether each row is static.
    times : dict of str to (n,) float64
        Per timeline: ``sim_time`` in seconds, ``step`` as a float; NaN where the row is
        not on that timeline.
    columns : dict of str to pyarrow.Array
        Per component (``"Points3D:positions"``...), one list entry per row (null where the
        row does not carry it).
    """

    path: str
    static: np.ndarray
    times: dict[str, np.ndarray]
    columns: dict[str, pa.Array]

    @property
    def n_rows(self) -> int:
        return int(self.static.shape[0])

    def values(self, component: str) -> list[Any]:
        """Python values of a component, one per row (None where absent)."""
        if component not in self.columns:
            raise KeyError(f"{self.path} has no component {component!r}; "
                           f"it has {sorted(self.columns)}")
        return self.columns[component].to_pylist()

    def first(self, component: str) -> list[Any]:
        """The first instance of a component in each row (None where the row has none)."""
        return [v[0] if isinstance(v, list) and v else None for v in self.values(component)]


def _kind(field: pa.Field) -> str:
    meta = field.metadata or {}
    return meta.get(b"rerun:kind", b"").decode()


class Recording:
    """A recording file loaded into memory, regrouped per entity.

    Raises
    ------
    FileNotFoundError
        When ``path`` does not exist.
    ValueError
        When the file holds no recording.
    """

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.path = Path(path)
        if not self.path.is_file():
            raise FileNotFoundError(f"no recording at {self.path}")
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # a file without a footer still streams
            reader = RrdReader(self.path)
            stores = reader.recordings()
            if not stores:
                raise ValueError(f"{self.path}: the file holds no recording")
            self.has_blueprint = bool(reader.blueprints())
            self.application_id = stores[0].application_id
            self.recording_id = stores[0].recording_id
            batches: dict[str, list[tuple[pa.RecordBatch, bool]]] = {}
            for chunk in reader.stream():
                if chunk.num_rows:
                    batches.setdefault(chunk.entity_path, []).append(
                        (chunk.to_record_batch(), bool(chunk.is_static)))
        self._entities = {p: _regroup(p, parts) for p, parts in batches.items()}

    @property
    def entity_paths(self) -> list[str]:
        """Every entity path with data (leading ``/``), sorted; properties left out."""
        return sorted(p for p in self._entities if p != _PROPERTIES)

    def has(self, path: str) -> bool:
        return _norm(path) in self._entities

    def rows(self, path: str) -> EntityRows:
        key = _norm(path)
        if key not in self._entities:
            raise KeyError(f"{self.path} has no entity {key!r}")
        return self._entities[key]

    def summary(self) -> dict[str, Any]:
        """Entity paths, row counts, timeline ranges, vantage steps, and content hashes
        (of everything, and per entity: its timelines and component values)."""
        digest = hashlib.sha256()
        entities: dict[str, Any] = {}
        span: dict[str, list[float]] = {}
        for path in self.entity_paths:
            rows = self._entities[path]
            digest.update(path.encode())
            own = hashlib.sha256()
            timelines = {}
            for name, t in sorted(rows.times.items()):
                on = t[np.isfinite(t)]
                digest.update(name.encode())
                digest.update(np.nan_to_num(t, nan=-1.0).tobytes())
                own.update(name.encode())
                own.update(np.nan_to_num(t, nan=-1.0).tobytes())
                if on.size:
                    timelines[name] = [float(on.min()), float(on.max()), int(on.size)]
                    lo, hi, n = span.get(name, [math.inf, -math.inf, 0])
                    span[name] = [min(lo, float(on.min())), max(hi, float(on.max())),
                                  n + int(on.size)]
            for name, column in sorted(rows.columns.items()):
                part = hashlib.sha256()
                part.update(name.encode())
                _feed(part, column)
                digest.update(part.digest())
                own.update(part.digest())
            entities[path] = {
                "rows": rows.n_rows,
                "static_rows": int(rows.static.sum()),
                "components": sorted(rows.columns),
                "timelines": timelines,
                "hash": own.hexdigest()[:16],
            }
        return {
            "entities": entities,
            "timelines": {k: {"min": v[0], "max": v[1], "rows": v[2]} for k, v in sorted(span.items())},
            "vantage_steps": self.vantage_steps(),
            "rows": sum(e["rows"] for e in entities.values()),
            "content_hash": digest.hexdigest(),
        }

    def robot_ids(self) -> list[int]:
        """Robots that have a pose in the recording."""
        out = []
        prefix = f"/{ent.ROBOTS}/"
        for path in self.entity_paths:
            parts = path[len(prefix):].split("/") if path.startswith(prefix) else []
            if len(parts) == 2 and parts[1] == "base" and parts[0].isdigit():
                out.append(int(parts[0]))
        return sorted(out)

    def vantage_steps(self) -> dict[str, int]:
        """Per robot (id as a string), the number of visibility rows on the ``step`` line."""
        out = {}
        prefix = f"/{ent.PERCEPTION}/"
        for path in self.entity_paths:
            if path.startswith(prefix) and path.endswith("/polygon"):
                robot = path[len(prefix):-len("/polygon")]
                steps = self._entities[path].times.get(ent.STEP)
                out[robot] = 0 if steps is None else int(np.isfinite(steps).sum())
        return dict(sorted(out.items(), key=lambda kv: int(kv[0])))

    def last_poses(self) -> dict[int, tuple[float, float, float, float]]:
        """Per robot, ``(t_s, x, y, yaw)`` of its latest pose on ``sim_time``."""
        out = {}
        for robot in self.robot_ids():
            rows = self.rows(ent.robot_base(robot))
            t = rows.times.get(ent.SIM_TIME, np.full(rows.n_rows, np.nan))
            on = np.flatnonzero(np.isfinite(t))
            if not on.size:
                continue
            last = int(on[_last_max(t[on])])
            x, y, _ = _one(rows.values("Transform3D:translation")[last])
            qx, qy, qz, qw = _one(rows.values("Transform3D:quaternion")[last])
            out[robot] = (float(t[last]), float(x), float(y), 2.0 * math.atan2(qz, qw))
        return out

    def maps(self) -> list[tuple[float, int, mapgrid.MapGrid]]:
        """Every logged map as ``(t_s, step, grid)``, in logging order."""
        if not self.has(ent.MAP_GRID):
            return []
        rows = self.rows(ent.MAP_GRID)
        data = rows.values("GridMap:data")
        fmt = rows.values("GridMap:format")
        cell = rows.values("GridMap:cell_size")
        origin = rows.values("GridMap:translation")
        out = []
        for i in range(rows.n_rows):
            f = fmt[i][0] if isinstance(fmt[i], list) else fmt[i]
            grid = mapgrid.decode(
                np.asarray(_one(data[i]), dtype=np.uint8), int(f["width"]), int(f["height"]),
                np.asarray(_one(origin[i]), float), float(_one(cell[i])),
            )
            t = rows.times.get(ent.SIM_TIME, np.full(rows.n_rows, np.nan))[i]
            s = rows.times.get(ent.STEP, np.full(rows.n_rows, np.nan))[i]
            out.append((float(t), int(s) if np.isfinite(s) else -1, grid))
        return out


def _one(value: Any) -> Any:
    """The single element of a one-element batch."""
    return value[0] if isinstance(value, list) and len(value) == 1 else value


def _last_max(t: np.ndarray) -> int:
    """Index of the last occurrence of the maximum (the latest row at the latest time)."""
    return int(len(t) - 1 - np.argmax(t[::-1]))


def _norm(path: str) -> str:
    return path if path.startswith("/") else "/" + path


def _regroup(path: str, parts: list[tuple[pa.RecordBatch, bool]]) -> EntityRows:
    row_ids: list[bytes] = []
    statics: list[np.ndarray] = []
    times: dict[str, list[tuple[int, np.ndarray]]] = {}
    comps: dict[str, list[tuple[int, pa.Array]]] = {}
    offset = 0
    sizes = []
    for batch, static in parts:
        n = batch.num_rows
        for field, column in zip(batch.schema, batch.columns):
            kind = _kind(field)
            if field.name == _ROW_ID or kind == "control":
                row_ids.extend(column.to_pylist())
            elif kind == "index":
                values = column.cast(pa.int64()).to_numpy(zero_copy_only=False).astype(float)
                if pa.types.is_duration(field.type) or pa.types.is_timestamp(field.type):
                    values = values * _NS
                times.setdefault(field.name, []).append((offset, values))
            else:
                comps.setdefault(field.name, []).append((offset, column))
        statics.append(np.full(n, static))
        sizes.append(n)
        offset += n
    total = offset
    order = np.array(sorted(range(total), key=row_ids.__getitem__), dtype=np.int64) \
        if len(row_ids) == total else np.arange(total)
    static_all = np.concatenate(statics)[order] if statics else np.zeros(0, bool)
    times_out = {}
    for name, pieces in times.items():
        full = np.full(total, np.nan)
        for start, values in pieces:
            full[start:start + len(values)] = values
        times_out[name] = full[order]
    columns_out = {}
    starts = np.cumsum([0] + sizes[:-1])
    for name, pieces in comps.items():
        typ = pieces[0][1].type
        have = {start: col for start, col in pieces}
        arrays = [have[s] if s in have else pa.nulls(n, typ) for s, n in zip(starts, sizes)]
        arrays = [a.cast(typ) if a.type != typ else a for a in arrays]
        columns_out[name] = pa.concat_arrays(arrays).take(pa.array(order))
    return EntityRows(path, static_all, times_out, columns_out)


def _feed(digest: Any, arr: pa.Array) -> None:
    """Hash an arrow array's values and nulls, independent of its buffers' layout."""
    typ = arr.type
    digest.update(str(typ).encode())
    if isinstance(arr, pa.ExtensionArray):
        arr = arr.storage
        typ = arr.type
    digest.update(len(arr).to_bytes(8, "little"))
    if pa.types.is_null(typ):
        return
    digest.update(np.asarray(arr.is_valid().to_numpy(zero_copy_only=False)).tobytes())
    if pa.types.is_list(typ) or pa.types.is_large_list(typ):
        lengths = pc.fill_null(pc.list_value_length(arr), 0).to_numpy(zero_copy_only=False)
        digest.update(np.asarray(lengths, dtype=np.int64).tobytes())
        _feed(digest, arr.flatten())
    elif pa.types.is_fixed_size_list(typ):
        _feed(digest, arr.flatten())
    elif pa.types.is_struct(typ):
        for child in arr.flatten():
            _feed(digest, child)
    elif pa.types.is_dictionary(typ):
        _feed(digest, arr.dictionary_decode())
    elif pa.types.is_integer(typ) or pa.types.is_floating(typ) or pa.types.is_boolean(typ):
        filled = pc.fill_null(arr, False if pa.types.is_boolean(typ) else 0)
        digest.update(np.ascontiguousarray(filled.to_numpy(zero_copy_only=False)).tobytes())
    else:  # strings, binaries, unions: small in this project's recordings
        digest.update(repr(arr.to_pylist()).encode())


def summarize(path: str | os.PathLike[str]) -> dict[str, Any]:
    """Summary of a recording file; see :meth:`Recording.summary`."""
    return Recording(path).summary()
