"""rpo.rundir.write_csv: the bytes pandas' to_csv writes with the same float format, faster."""

from __future__ import annotations

import numpy as np
import pandas as pd

from rpo.rundir import write_csv


def _table(n: int = 3000) -> pd.DataFrame:
    rng = np.random.default_rng(0)
    df = pd.DataFrame(
        {
            "route": np.where(rng.random(n) < 0.5, "through", "diverging"),
            "seed": rng.integers(1, 6, n),
            "loaded": rng.random(n) < 0.3,
            "x": rng.normal(0.0, 1e3, n),
            "y": rng.normal(0.0, 1e-4, n),
            "empty": np.nan,
        }
    )
    df.loc[::7, "y"] = np.nan
    df.loc[::11, "x"] = np.inf
    df.loc[::13, "x"] = -0.0
    return df


def test_write_csv_writes_what_pandas_writes(tmp_path):
    """Floats to 6 significant digits, missing values empty, infinities, signed zeros, integers and booleans:
    byte for byte pandas' own output."""
    df = _table()
    df.to_csv(tmp_path / "pandas.csv", index=False, float_format="%.6g")
    write_csv(df, tmp_path / "fast.csv")
    assert (tmp_path / "fast.csv").read_bytes() == (tmp_path / "pandas.csv").read_bytes()


def test_write_csv_leaves_cells_that_need_quoting_to_pandas(tmp_path):
    df = _table(50)
    df.loc[3, "route"] = 'a "quoted", route'
    df.loc[4, "route"] = "nan-like"
    df.to_csv(tmp_path / "pandas.csv", index=False, float_format="%.6g")
    write_csv(df, tmp_path / "fast.csv")
    assert (tmp_path / "fast.csv").read_bytes() == (tmp_path / "pandas.csv").read_bytes()
    assert pd.read_csv(tmp_path / "fast.csv")["route"][3] == 'a "quoted", route'


def test_write_csv_without_header_continues_a_table(tmp_path):
    """A table written in two parts, the second without its header (``rpo dynamics`` writes the last rows in
    another process), is the whole table's bytes; also for a table left to pandas."""
    for df in (_table(), _table(50).assign(route='a "quoted", route')):
        df.to_csv(tmp_path / "pandas.csv", index=False, float_format="%.6g")
        write_csv(df.iloc[:1234], tmp_path / "head.csv")
        write_csv(df.iloc[1234:], tmp_path / "rest.csv", header=False)
        joined = (tmp_path / "head.csv").read_bytes() + (tmp_path / "rest.csv").read_bytes()
        assert joined == (tmp_path / "pandas.csv").read_bytes()
