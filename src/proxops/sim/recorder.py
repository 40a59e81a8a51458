"""Per-step time-series recording into preallocated, growable numpy columns.

A :class:`Recorder` takes one row per step: a mapping of field name to a scalar or a small
fixed-size array (``t``, ``altitude``, ``x[6]``, ``u[3]``, ``qp_time``, ...). The first row fixes
each field's dtype and shape (or pass ``schema=`` explicitly); every later row must have the same
fields. Rows are written into preallocated numpy columns whose capacity doubles when full, so a
120k-step mission costs a few microseconds per step and no Python lists.

Dtypes: Python ``float`` -> float64, ``int`` -> int64, ``bool`` -> bool, numpy values keep their
dtype. Integer and bool columns reject float values (that would truncate silently), so record
``0.0``, not ``0``, for a real-valued field that happens to start at zero, or declare the schema.

Parquet layout (:meth:`Recorder.to_table`, :meth:`Recorder.write_parquet`): array fields are split
into flat scalar columns ``name_0 .. name_{k-1}`` (C order for multi-dimensional fields), so that
any Parquet reader (pandas, polars, DuckDB, a spreadsheet) sees plain columns. The field shapes,
dtypes and units are stored in the schema metadata under ``proxops.recorder``, and
:func:`read_parquet` uses them to give back ``x`` as an ``(n, 6)`` array. A Parquet file without
that metadata is read column by column.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from proxops.validation import InputError

if TYPE_CHECKING:
    import pyarrow as pa

__all__ = ["Recorder", "columns_to_table", "read_parquet"]

_META_KEY = b"proxops.recorder"
_STATE_VERSION = 1


def _flat_names(name: str, shape: tuple[int, ...]) -> list[str]:
    if not shape:
        return [name]
    return [f"{name}_{i}" for i in range(math.prod(shape))]


def _infer_spec(name: str, value: Any) -> tuple[np.dtype, tuple[int, ...]]:
    if isinstance(value, bool | np.bool_):
        return np.dtype(bool), ()
    if isinstance(value, int) and not isinstance(value, np.generic):
        return np.dtype(np.int64), ()
    if isinstance(value, float) and not isinstance(value, np.generic):
        return np.dtype(np.float64), ()
    arr = np.asarray(value)
    if arr.dtype.kind not in "biufc":
        raise InputError(name, value, "must be numeric or bool (record text in the summary)")
    if arr.dtype.kind == "i" and arr.dtype.itemsize < 8 and not isinstance(value, np.generic):
        arr = arr.astype(np.int64)  # lists of Python ints: platform-independent int64
    return arr.dtype, arr.shape


class Recorder:
    """Collect per-step rows into growable numpy columns.

    Parameters
    ----------
    capacity:
        Initial number of rows allocated; doubled whenever it is exceeded.
    schema:
        Optional ``{name: dtype}`` or ``{name: (dtype, shape)}``; otherwise inferred from the
        first row.
    units:
        Optional ``{name: unit}`` stored in the Parquet metadata (e.g. ``{"t": "s"}``).
    """

    def __init__(
        self,
        capacity: int = 1024,
        *,
        schema: Mapping[str, Any] | None = None,
        units: Mapping[str, str] | None = None,
    ) -> None:
        if isinstance(capacity, bool) or not isinstance(capacity, int | np.integer) or capacity < 1:
            raise InputError("capacity", capacity, "must be an integer >= 1")
        self._capacity = int(capacity)
        self._n = 0
        self._cols: dict[str, np.ndarray] = {}
        self._keys: frozenset[str] = frozenset()
        self._shaped: list[tuple[str, tuple[int, ...]]] = []  # array fields: checked per row
        self._strict: list[str] = []  # int/bool fields: reject floats
        self.units: dict[str, str] = dict(units or {})
        if schema is not None:
            specs = {}
            for name, spec in schema.items():
                if isinstance(spec, tuple):
                    dtype, shape = spec
                    shape = (int(shape),) if np.isscalar(shape) else tuple(int(s) for s in shape)
                else:
                    dtype, shape = spec, ()
                specs[name] = (np.dtype(dtype), shape)
            self._define(specs)

    # schema
    def _define(self, specs: Mapping[str, tuple[np.dtype, tuple[int, ...]]]) -> None:
        if not specs:
            raise InputError("row", {}, "must have at least one field")
        flat: dict[str, str] = {}
        for name, (dtype, shape) in specs.items():
            if not isinstance(name, str) or not name:
                raise InputError("field name", name, "must be a non-empty string")
            if dtype.kind not in "biufc":
                raise InputError(name, str(dtype), "dtype must be numeric or bool")
            for col in _flat_names(name, shape):
                if col in flat:
                    raise InputError(name, col, f"Parquet column name clashes with field "
                                                f"{flat[col]!r}; rename one of them")
                flat[col] = name
        self._cols = {
            name: np.empty((self._capacity, *shape), dtype=dtype)
            for name, (dtype, shape) in specs.items()
        }
        self._keys = frozenset(self._cols)
        self._shaped = [(n, s) for n, (_, s) in specs.items() if s]
        self._strict = [n for n, (d, _) in specs.items() if d.kind in "biu"]

    @property
    def fields(self) -> dict[str, tuple[np.dtype, tuple[int, ...]]]:
        """``{name: (dtype, shape)}`` of each field (empty before the first row)."""
        return {n: (c.dtype, c.shape[1:]) for n, c in self._cols.items()}

    def __len__(self) -> int:
        return self._n

    @property
    def capacity(self) -> int:
        return self._capacity

    def __contains__(self, name: object) -> bool:
        return name in self._cols

    # recording
    def append(self, row: Mapping[str, Any] | None = None, /, **fields: Any) -> None:
        """Record one row: ``rec.append({"t": t, "x": x})`` or ``rec.append(t=t, x=x)``."""
        if row is None:
            row = fields
        elif fields:
            row = {**row, **fields}
        if not self._cols:
            self._define({k: _infer_spec(k, v) for k, v in row.items()})
        if row.keys() != self._keys:
            have = set(row)
            raise InputError("row", sorted(have), f"fields differ from the recorder's: missing "
                             f"{sorted(self._keys - have)}, unexpected {sorted(have - self._keys)}")
        for name, shape in self._shaped:
            if np.shape(row[name]) != shape:
                raise InputError(name, row[name], f"must have shape {shape}")
        for name in self._strict:
            v = row[name]
            if isinstance(v, float | np.floating | np.complexfloating) or (
                isinstance(v, np.ndarray) and v.dtype.kind in "fc"
            ):
                dtype = self._cols[name].dtype
                raise InputError(name, v, f"is a float but the field is {dtype} (fixed by the "
                                          f"first row or the schema); record floats from the start")
        self._store(row)

    def append_unchecked(self, row: Mapping[str, Any]) -> None:
        """Record one row without :meth:`append`'s checks of its fields, shapes and dtypes,
        for a caller that writes the same fields every step (a closed loop's record): the
        schema must already be fixed (a first row given to :meth:`append`, or ``schema=``).
        A missing field raises ``KeyError``; a value numpy cannot cast raises its error."""
        if not self._cols:
            raise InputError("row", sorted(row), "the schema is not fixed yet: give the first "
                                                 "row to append()")
        self._store(row)

    def _store(self, row: Mapping[str, Any]) -> None:
        """Write one row at the end, doubling the columns' capacity when they are full."""
        n = self._n
        if n == self._capacity:
            self._grow(2 * self._capacity)
        for name, col in self._cols.items():
            col[n] = row[name]
        self._n = n + 1

    def _grow(self, capacity: int) -> None:
        for name, col in self._cols.items():
            new = np.empty((capacity, *col.shape[1:]), dtype=col.dtype)
            new[: self._n] = col[: self._n]
            self._cols[name] = new
        self._capacity = capacity

    def clear(self) -> None:
        """Forget all rows (the schema is kept)."""
        self._n = 0

    # access
    def __getitem__(self, name: str) -> np.ndarray:
        """A read-only view of the recorded values of ``name`` (shape ``(n, *field_shape)``)."""
        if name not in self._cols:
            raise KeyError(name)
        view = self._cols[name][: self._n]
        view.flags.writeable = False
        return view

    def as_dict(self, *, copy: bool = True) -> dict[str, np.ndarray]:
        """All fields as ``{name: array}`` (copies unless ``copy=False``)."""
        return {n: (c[: self._n].copy() if copy else self[n]) for n, c in self._cols.items()}

    # export
    def to_table(self) -> pa.Table:
        """A ``pyarrow.Table``: array fields split into ``name_0..name_k`` columns (see module)."""
        return columns_to_table(self.as_dict(copy=False), units=self.units)

    def write_parquet(self, path: str | os.PathLike[str], *, compression: str = "zstd") -> Path:
        """Write :meth:`to_table` to ``path`` atomically; return the path."""
        import pyarrow.parquet as pq

        from proxops.sim.results import atomic_write_bytes

        table = self.to_table()
        return atomic_write_bytes(path, lambda p: pq.write_table(table, p, compression=compression))

    # checkpoints
    def state_dict(self) -> dict[str, Any]:
        """The recorder as plain data (arrays trimmed to the rows recorded) for a checkpoint."""
        return {
            "version": _STATE_VERSION,
            "n": self._n,
            "capacity": self._capacity,
            "units": dict(self.units),
            "columns": {n: c[: self._n].copy() for n, c in self._cols.items()},
        }

    @classmethod
    def from_state_dict(cls, state: Mapping[str, Any]) -> Recorder:
        """Rebuild a recorder from :meth:`state_dict`; recording continues where it stopped."""
        if state.get("version") != _STATE_VERSION:
            raise InputError("recorder state version", state.get("version"),
                             f"must be {_STATE_VERSION}")
        n = int(state["n"])
        columns = {k: np.asarray(v) for k, v in state["columns"].items()}
        rec = cls(max(int(state.get("capacity", 1)), n, 1), units=state.get("units"))
        if columns:
            for name, arr in columns.items():
                if len(arr) != n:
                    raise InputError(f"recorder state column {name}", arr.shape,
                                     f"must have {n} rows")
            rec._define({k: (v.dtype, v.shape[1:]) for k, v in columns.items()})
            for name, arr in columns.items():
                rec._cols[name][:n] = arr
            rec._n = n
        return rec


def columns_to_table(
    columns: Mapping[str, Any], *, units: Mapping[str, str] | None = None
) -> pa.Table:
    """A ``pyarrow.Table`` from ``{name: array}`` (first axis = rows), array fields split.

    The field shapes, dtypes and units go into the schema metadata so :func:`read_parquet` can
    reassemble them.
    """
    import pyarrow as pa

    arrays, names, meta = [], [], {}
    n_rows = None
    units = dict(units or {})
    for name, values in columns.items():
        arr = np.asarray(values)
        if arr.ndim == 0:
            raise InputError(name, values, "must be an array with one entry per row")
        if n_rows is None:
            n_rows = len(arr)
        elif len(arr) != n_rows:
            raise InputError(name, arr.shape, f"must have {n_rows} rows like the other columns")
        shape = arr.shape[1:]
        flat = np.ascontiguousarray(arr.reshape(len(arr), -1)) if shape else arr
        for i, col in enumerate(_flat_names(name, shape)):
            names.append(col)
            arrays.append(pa.array(flat[:, i] if shape else flat))
        meta[name] = {"dtype": arr.dtype.str, "shape": list(shape)}
        if name in units:
            meta[name]["units"] = units[name]
    if len(set(names)) != len(names):
        raise InputError("columns", names, "flattened column names must be unique")
    text = json.dumps({"version": 1, "fields": meta})
    return pa.table(arrays, names=names, metadata={_META_KEY: text.encode()})


def read_parquet(path: str | os.PathLike[str]) -> dict[str, np.ndarray]:
    """Read a Parquet file as ``{field: array}``, reassembling array fields written by
    :func:`columns_to_table` (``x_0..x_5`` -> ``x`` of shape ``(n, 6)``)."""
    import pyarrow.parquet as pq

    table = pq.read_table(path)
    meta = (table.schema.metadata or {}).get(_META_KEY)
    cols = {name: table.column(name).to_numpy() for name in table.column_names}
    if meta is None:
        return cols
    fields = json.loads(meta)["fields"]
    out: dict[str, np.ndarray] = {}
    for name, spec in fields.items():
        shape = tuple(spec["shape"])
        dtype = np.dtype(spec["dtype"])
        if shape:
            parts = [cols.pop(c) for c in _flat_names(name, shape)]
            arr = np.stack(parts, axis=1).reshape(len(table), *shape)
        else:
            arr = cols.pop(name)
        out[name] = arr.astype(dtype, copy=False)
    out.update(cols)  # columns added by other tools
    return out
