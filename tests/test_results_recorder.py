"""Recorder: growable columns, Parquet round trip, checkpoint state."""

from __future__ import annotations

import numpy as np
import pyarrow.parquet as pq
import pytest

from proxops.sim.recorder import Recorder, columns_to_table, read_parquet
from proxops.validation import InputError


def _fill(rec: Recorder, n: int, start: int = 0) -> None:
    for k in range(start, start + n):
        rec.append(t=120.0 * k, step=k, ok=k % 2 == 0, x=np.arange(6.0) + k,
                   R=np.eye(3) * k, qp_time=1e-4 * k)


def test_grows_and_keeps_values() -> None:
    rec = Recorder(capacity=4)
    _fill(rec, 37)
    assert len(rec) == 37 and rec.capacity == 64
    assert rec["x"].shape == (37, 6) and rec["R"].shape == (37, 3, 3)
    assert rec["step"].dtype == np.int64 and rec["ok"].dtype == bool
    np.testing.assert_array_equal(rec["t"], 120.0 * np.arange(37))
    np.testing.assert_array_equal(rec["x"][10], np.arange(6.0) + 10)
    with pytest.raises(ValueError):
        rec["t"][0] = 1.0  # views are read-only


def test_row_mismatch_and_shape_errors() -> None:
    rec = Recorder()
    rec.append({"t": 0.0, "x": np.zeros(3)})
    with pytest.raises(InputError, match="missing"):
        rec.append(t=1.0)
    with pytest.raises(InputError, match="shape"):
        rec.append(t=1.0, x=0.0)  # would broadcast silently without the check
    with pytest.raises(InputError, match="shape"):
        rec.append(t=1.0, x=np.zeros(4))
    ints = Recorder()
    ints.append(n=0)
    with pytest.raises(InputError, match="float"):
        ints.append(n=0.5)
    with pytest.raises(InputError, match="numeric"):
        Recorder().append(name="abc")
    with pytest.raises(InputError, match="clashes"):
        Recorder().append(x=np.zeros(2), x_0=1.0)
    assert len(rec) == 1


def test_explicit_schema() -> None:
    rec = Recorder(schema={"t": float, "u": (np.float32, 3), "mode": np.int8})
    rec.append(t=0, u=[1, 2, 3], mode=2)  # the schema wins over the first row's types
    assert rec["t"].dtype == np.float64 and rec["u"].dtype == np.float32
    assert rec.fields["u"] == (np.dtype(np.float32), (3,))


def test_parquet_round_trip(tmp_path) -> None:
    rec = Recorder(capacity=8, units={"t": "s", "x": "m, m/s"})
    _fill(rec, 25)
    path = rec.write_parquet(tmp_path / "ts.parquet")
    names = pq.read_schema(path).names
    assert names[:3] == ["t", "step", "ok"] and "x_5" in names and "R_8" in names
    back = read_parquet(path)
    assert list(back) == list(rec.fields)
    for name in rec.fields:
        np.testing.assert_array_equal(back[name], rec[name])
        assert back[name].dtype == rec[name].dtype


def test_parquet_without_metadata_reads_flat(tmp_path) -> None:
    table = columns_to_table({"a": np.arange(3.0), "v": np.ones((3, 2))})
    pq.write_table(table.replace_schema_metadata(None), tmp_path / "plain.parquet")
    back = read_parquet(tmp_path / "plain.parquet")
    assert sorted(back) == ["a", "v_0", "v_1"]


def test_state_dict_continues_identically() -> None:
    full = Recorder(capacity=2)
    _fill(full, 50)
    part = Recorder(capacity=2)
    _fill(part, 20)
    resumed = Recorder.from_state_dict(part.state_dict())
    _fill(resumed, 30, start=20)
    for name in full.fields:
        np.testing.assert_array_equal(resumed[name], full[name])
    empty = Recorder.from_state_dict(Recorder().state_dict())
    assert len(empty) == 0


def test_many_appends_keep_every_row() -> None:
    # the buffers grow geometrically; every row must survive the reallocations
    # (speed is measured by the benchmarks, not asserted here)
    rec = Recorder()
    u = np.zeros(3)
    n = 20_000
    for k in range(n):
        rec.append(t=float(k), altitude=1.0, x=np.full(6, k, float), u=u, qp_time=0.0, step=k)
    assert len(rec) == n and rec.capacity >= n
    np.testing.assert_array_equal(rec["t"], np.arange(n, dtype=float))
    np.testing.assert_array_equal(rec["x"][:, 3], np.arange(n, dtype=float))
    np.testing.assert_array_equal(rec["step"], np.arange(n))


def test_append_unchecked_writes_what_append_writes() -> None:
    rows = [{"t": 120.0 * k, "step": k, "ok": k % 2 == 0, "x": np.arange(6.0) + k,
             "R": np.eye(3) * k, "qp_time": 1e-4 * k} for k in range(37)]
    checked, fast = Recorder(capacity=4), Recorder(capacity=4)
    with pytest.raises(InputError, match="schema is not fixed"):
        fast.append_unchecked(rows[0])
    for r in rows:
        checked.append(r)
    fast.append(rows[0])
    for r in rows[1:]:
        fast.append_unchecked(r)  # grows past the capacity too
    assert len(fast) == 37 and fast.capacity == 64
    for name in checked.fields:
        np.testing.assert_array_equal(fast[name], checked[name])
    with pytest.raises(KeyError):
        fast.append_unchecked({"t": 0.0})
