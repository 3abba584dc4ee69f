"""Reading a results folder back: the pandas-free column reader against pandas, on every kind of column."""

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from cosim.errors import InputError
from cosim.results.reading import read_columns, read_frame, upgrade


def _same(path):
    cols, frame = read_columns(path), read_frame(path)
    assert list(cols) == list(frame.columns)
    for c in frame.columns:
        want = frame[c].to_numpy()
        assert cols[c].dtype == want.dtype, c
        assert np.array_equal(cols[c], want, equal_nan=want.dtype.kind == "f"), c


def test_columns_equal_pandas_on_numbers_booleans_nans_and_row_groups(tmp_path):
    rng = np.random.default_rng(3)
    n = 1003  # not a multiple of 8 (the bit-packed Booleans) nor of the row group
    df = pd.DataFrame({
        "t": np.arange(n) * 2e-4,
        "u1": np.where(rng.random(n) < 0.3, np.nan, rng.normal(size=n)),  # NaN is a value, not a null
        "status": rng.integers(-3, 5, n),
        "n_qp": rng.integers(0, 200, n).astype(np.int32),
        "fallback": rng.random(n) < 0.4,
        "f32": rng.normal(size=n).astype(np.float32),
    })  # fmt: skip
    f = tmp_path / "t.parquet"
    pq.write_table(pa.Table.from_pandas(df, preserve_index=False), f, row_group_size=97)
    assert pq.ParquetFile(f).num_row_groups > 1
    _same(f)


def test_a_sliced_chunk_keeps_its_offset(tmp_path):
    # a chunk that is a slice of a larger buffer (offset != 0): what a concatenated or filtered table holds
    a = pa.array(np.arange(40, dtype=np.float64)).slice(5, 30)
    b = pa.array(np.arange(40) % 3 == 0).slice(3, 30)
    table = pa.table({"x": pa.chunked_array([a, a]), "ok": pa.chunked_array([b, b])})
    cols = {n: c for n, c in zip(table.column_names, table.columns, strict=True)}
    from cosim.results.reading import _array

    assert np.array_equal(_array(cols["x"]), np.concatenate([np.arange(5, 35)] * 2))
    assert np.array_equal(_array(cols["ok"]), np.concatenate([np.arange(3, 33) % 3 == 0] * 2))


def test_nulls_strings_and_an_empty_table_fall_back_to_pyarrow(tmp_path):
    f = tmp_path / "n.parquet"
    pq.write_table(pa.table({"i": pa.array([1, None, 3]), "s": ["a", "b", "c"]}), f)
    cols = read_columns(f)
    assert np.isnan(cols["i"][1]) and list(cols["s"]) == ["a", "b", "c"]
    e = tmp_path / "e.parquet"
    pq.write_table(pa.Table.from_pandas(pd.DataFrame({"t": np.array([], float), "k": np.array([], bool)})), e)
    _same(e)


def test_a_damaged_table_is_one_input_error(tmp_path):
    f = tmp_path / "timeseries.parquet"
    f.write_bytes(b"PAR1 not really")
    with pytest.raises(InputError, match="damaged: not a readable Parquet table"):
        read_columns(f)
    with pytest.raises(InputError, match="no missing.parquet"):
        read_columns(tmp_path / "missing.parquet")


def test_an_old_folder_is_upgraded_alike_as_columns_and_as_a_frame():
    sigma = np.array([0.0, 1.0, 0.0, 1.0])
    u1 = np.array([0.1, np.nan, 0.3, np.nan])
    for shared in (True, False):
        summary = {"run": {"sharing": shared}}
        s1, cols = upgrade(dict(summary, run=dict(summary["run"])), {"sigma": sigma, "u1": u1})
        s2, frame = upgrade(dict(summary, run=dict(summary["run"])), pd.DataFrame({"sigma": sigma, "u1": u1}))
        assert s1 == s2 and s1["run"]["amplifiers"] == ([[1, 2]] if shared else [[1], [2]])
        assert np.array_equal(cols["pattern"], frame["pattern"].to_numpy(), equal_nan=True)
