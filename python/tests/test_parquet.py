"""`kanegen simulate/sweep --out F.parquet` read by pandas and polars: the
same columns and values as `pandas.read_csv` of the CSV of the same command
(exact equality, NaN or null where the CSV field is empty), and the `#`
lines in the file's metadata. Needs only the kanegen binary (KANEGEN_BIN, or
the one cargo built), not the Python package."""

import json
import os
import pathlib
import subprocess

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import polars as pl
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


def kanegen_bin():
    """The command-line program (KANEGEN_BIN, or the one cargo built)."""
    for p in [os.environ.get("KANEGEN_BIN"), ROOT / "target/release/kanegen", ROOT / "target/debug/kanegen"]:
        if p and pathlib.Path(p).exists():
            return str(p)
    if os.environ.get("KANEGEN_PYTHON_TEST"):
        raise AssertionError("the kanegen binary is missing (cargo build first)")
    pytest.skip("the kanegen binary is not built")


def both(tmp_path, name, *args):
    """Runs the command with --out NAME.csv and --out NAME.parquet."""
    paths = tmp_path / f"{name}.csv", tmp_path / f"{name}.parquet"
    for out in paths:
        r = subprocess.run([kanegen_bin(), *args, "--out", str(out)], capture_output=True, text=True)
        assert r.returncode == 0, r.stderr
    return paths


def csv_frame(path):
    # pandas 3's default float parsing reads the shortest digits back to
    # the same bits (its `float_precision` option is deprecated)
    return pd.read_csv(path, comment="#")


def assert_same(csv_df, other, text=()):
    """Column by column: text equal where present, null where empty; numbers
    equal as float64 bits, NaN exactly where the CSV field is empty."""
    assert list(other.columns) == list(csv_df.columns)
    assert len(other) == len(csv_df) > 0
    for c in csv_df.columns:
        want, got = csv_df[c], other[c]
        if c in text:
            assert got.isna().tolist() == want.isna().tolist(), c
            keep = ~want.isna()
            assert got[keep].astype(str).tolist() == want[keep].astype(str).tolist(), c
        else:
            assert got.dtype == np.float64, c
            w = want.to_numpy(dtype=np.float64)
            g = got.to_numpy(dtype=np.float64)
            assert np.array_equal(np.isnan(w), np.isnan(g)), c
            assert np.array_equal(w[~np.isnan(w)].view(np.uint64), g[~np.isnan(g)].view(np.uint64)), c


def read_both(path):
    """pandas and polars frames of a Parquet file (polars as pandas, nulls as NaN/None)."""
    pdf = pd.read_parquet(path)
    plf = pl.read_parquet(path)
    assert plf.columns == list(pdf.columns)
    return pdf, plf.to_pandas()


def comments(path):
    kv = pq.read_metadata(path).metadata
    return [(c["row"], c["line"]) for c in json.loads(kv[b"kanegen.comments"])]


def test_simulate_parquet_equals_the_csv(tmp_path):
    c, p = both(tmp_path, "case3", "simulate", "--case", "3", "--powered")
    want = csv_frame(c)
    for got in read_both(p):
        assert_same(want, got)
    # the `#` lines and the number of rows before each
    lines = c.read_text().splitlines()[1:]
    rows, expected = 0, []
    for line in lines:
        if line.startswith("#"):
            expected.append((rows, line))
        else:
            rows += 1
    assert expected and comments(p) == expected
    assert pq.read_metadata(p).metadata[b"kanegen.system"] == b"top"


def test_sweep_parquet_equals_the_csv(tmp_path):
    c, p = both(
        tmp_path, "sweep", "sweep", "--param", "q1=0.3..2.8", "--param", "u5=40..340",
        "--samples", "8", "--powered", "--duration", "2", "--quiet",
    )
    want = csv_frame(c)
    pdf, plf = read_both(p)
    for got in (pdf, plf):
        assert_same(want, got, text=("outcome", "detail"))
    assert set(pdf["outcome"]) <= {"ran", "fell", "lost_contact", "slipped", "error"}
    # nothing before the first row, no comment in a sweep
    assert comments(p) == []


def test_paper_data_parquet_equals_the_csv(tmp_path):
    """`kanegen paper --data parquet`: each Table 2 run's file holds what
    `kanegen simulate --out F.csv` of the same case writes, events included."""
    out = tmp_path / "paper"
    r = subprocess.run(
        [kanegen_bin(), "paper", "--quiet", "--extended", "20", "--lyapunov", "30",
         "--data", "parquet", "--out", str(out)],
        capture_output=True, text=True,
    )
    assert r.returncode == 0, r.stderr
    names = sorted(p.name for p in (out / "data").iterdir())
    assert len(names) == 24 and all(n.endswith(".parquet") for n in names), names
    for case, powered in [(2, False), (4, True)]:
        stem = ("powered" if powered else "unpowered") + f"_case{case}"
        c = tmp_path / f"{stem}.csv"
        args = [kanegen_bin(), "simulate", "--case", str(case), "--out", str(c)]
        r = subprocess.run(args + (["--powered"] if powered else []), capture_output=True, text=True)
        assert r.returncode == 0, r.stderr
        p = out / "data" / f"{stem}.parquet"
        for got in read_both(p):
            assert_same(csv_frame(c), got)
        assert [line for _, line in comments(p)] == [
            line for line in c.read_text().splitlines() if line.startswith("#")
        ]
