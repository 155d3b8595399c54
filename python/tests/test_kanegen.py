"""pytest suite of the Python package: the same numbers as the command line
(bit for bit where both print shortest round-trip floats), the same errors as
ValueError, energy conservation, vectorized xdot, pandas frames."""

import math
import os
import pathlib
import subprocess
import sys

import numpy as np
import pytest

import kanegen

ROOT = pathlib.Path(__file__).resolve().parents[2]
CASE3 = [1.5, 0.0, 0.05, 0.0, 0.0, 0.0, 0.0, 314.0]


def kanegen_bin():
    """The command-line program (KANEGEN_BIN, or the one cargo built)."""
    for p in [os.environ.get("KANEGEN_BIN"), ROOT / "target/release/kanegen", ROOT / "target/debug/kanegen"]:
        if p and pathlib.Path(p).exists():
            return str(p)
    if os.environ.get("KANEGEN_PYTHON_TEST"):
        raise AssertionError("the kanegen binary is missing (cargo build first)")
    pytest.skip("the kanegen binary is not built")


def cli(*args, stdin=None):
    r = subprocess.run([kanegen_bin(), *args], input=stdin, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    return r.stdout


def test_systems_lists_the_built_ins():
    names = [s["name"] for s in kanegen.systems()]
    assert "top" in names and "rolling_disk" in names and "pendulum:N" in names
    top = next(s for s in kanegen.systems() if s["name"] == "top")
    assert top["state"] == ["q1", "q2", "q3", "q4", "q5", "u3", "u4", "u5"]


def test_top_xdot_equals_the_command_line_bit_for_bit():
    top = kanegen.System("top")
    rng = np.random.default_rng(1)
    xs = np.array(CASE3) + rng.normal(scale=[0.3, 0.3, 0.05, 0.05, 1, 0.5, 0.5, 10], size=(20, 8))
    got = top.xdot(xs, tau=0.5)
    text = "\n".join(" ".join(repr(float(v)) for v in row) for row in xs) + "\n"
    out = cli("xdot", "--surface", "bowl", "--tau", "0.5", stdin=text)
    want = np.array([[float(v) for v in line.split()] for line in out.splitlines()])
    assert got.shape == (20, 8)
    assert np.array_equal(got, want)
    # one state: shape (8,), the same as the row
    assert np.array_equal(top.xdot(xs[3], tau=0.5), got[3])


def test_simulate_case3_matches_the_command_line_and_conserves_energy():
    top = kanegen.System("top")
    run = top.simulate(CASE3, 30.0, t_eval=[0.0, 10.0, 30.0])
    assert run.status == 0 and run.success, run.message
    assert run.t.tolist() == [0.0, 10.0, 30.0]
    out = cli("simulate", "--case", "3", "--at", "0,10,30")
    rows = [line.split(",") for line in out.splitlines()[1:] if not line.startswith("#")]
    want = np.array([[float(v) for v in r[1:9]] for r in rows])
    assert np.array_equal(run.x, want)
    e = run["energy"]
    assert abs(e[-1] - e[0]) / abs(e[0]) < 1e-8
    df = run.to_pandas()
    assert list(df.columns) == top.state_names + ["fn", "ff", "energy"]
    assert df.index.name == "t" and len(df) == 3


def test_every_step_by_default_and_events_of_a_powered_run():
    top = kanegen.System("top")
    run = top.simulate(CASE3, 5.0, powered=True)
    assert len(run.t) > 1000
    assert all(kind in ("band_enter", "band_exit", "slip") for _, kind, _ in run.events)
    assert np.all(np.diff(run.t) > 0)


def test_a_failed_run_keeps_its_rows_and_says_why():
    top = kanegen.System("top")
    run = top.simulate(CASE3, 30.0, method="rk4", step=0.05)
    assert run.status == -1 and not run.success
    assert "numerical failure" in run.message
    assert len(run.t) >= 1


def test_another_system_pendulum():
    p = kanegen.System("pendulum:2", params={"m1": 2.0})
    assert p.state_names == ["q0", "q1", "q2", "u0", "u1", "u2"]
    assert p.params["m1"] == 2.0
    x0 = [0.0, 1.0, 0.5, 0.0, 0.0, 0.0]
    m = p.mass_matrix(x0)
    assert m.shape == (3, 3) and np.allclose(m, m.T)
    assert np.all(np.linalg.eigvalsh(m) > 0)
    run = p.simulate(x0, 5.0, grid=0.5, rtol=1e-12, atol=1e-12)
    assert run.status == 0
    e = p.energy(run.x)
    assert np.max(np.abs(e - e[0])) < 1e-8 * max(1.0, abs(e[0]))
    out = cli("simulate", "--system", "pendulum:2", "--param", "m1=2", "--x0", "0,1,0.5,0,0,0",
              "--duration", "5", "--grid", "0.5", "--rtol", "1e-12", "--atol", "1e-12")
    rows = [line.split(",") for line in out.splitlines()[1:]]
    assert np.array_equal(run.x, np.array([[float(v) for v in r[1:7]] for r in rows]))


def test_sweep_equals_the_command_line():
    args = ["q1=1:2:4", "u5=250:320:3"]
    text = kanegen.sweep_csv(args, duration=2.0, threads=2)
    out = cli("sweep", "--param", args[0], "--param", args[1], "--duration", "2", "--quiet")
    assert text == out
    df = kanegen.sweep(args, duration=2.0)
    assert len(df) == 12 and set(df["outcome"]) <= {"ran", "fell", "lost_contact", "slipped", "error"}
    assert df["q1"].tolist() == [1.0] * 3 + [1 + 1 / 3] * 3 + [1 + 2 / 3] * 3 + [2.0] * 3


def test_eq40_comparison_as_data():
    d = kanegen.eq40()
    text = str(d)
    assert "agree" in text


@pytest.mark.parametrize(
    "make, want",
    [
        (lambda: kanegen.System("no_such_system"), "unknown system"),
        (lambda: kanegen.System("top", surface="x +* y"), "--surface"),
        (lambda: kanegen.System("top", params={"m": -1.0}), r"m = -1 is outside its domain \(positive\)"),
        (lambda: kanegen.System("pendulum:2", params={"zz": 1.0}), "zz"),
        (lambda: kanegen.System("top").xdot(np.zeros(7)), "shape"),
        (lambda: kanegen.System("top").xdot([1.0, 0, 0, 0, 0, 0, 0, math.nan]), "not finite"),
        (lambda: kanegen.System("top").xdot([0.0, 0, 0, 0, 0, 0, 0, 300]), "not differentiable"),
        (lambda: kanegen.System("top").simulate(CASE3, -1.0), "duration"),
        (lambda: kanegen.System("top").simulate(CASE3[:7], 1.0), "x0"),
        (lambda: kanegen.System("top").simulate(CASE3, 1.0, rtol=1.0), "--rtol"),
        (lambda: kanegen.System("pendulum:1").simulate([0, 1, 0, 0], 1.0, powered=True), "options of the top"),
        (lambda: kanegen.sweep(["q9=1:2:3"]), "unknown parameter"),
        (lambda: kanegen.System("top").simulate(CASE3, 1.0, mu_s=-1), r"mu_s = -1 is outside its domain \(positive\)"),
        (lambda: kanegen.sweep(["m=0"], duration=1.0), r"params: m = 0 is outside its domain \(positive\)"),
        (lambda: kanegen.sweep(["I1=-1..1"], samples=2), r"params: I1 = -1 is outside its domain \(positive\)"),
        (lambda: kanegen.System("pendulum:2", params={"l1": -1.0}), r"l1 = -1 is outside its domain \(positive\)"),
    ],
)
def test_bad_input_is_a_value_error_with_the_cli_message(make, want):
    with pytest.raises(ValueError, match=want):
        make()


def test_the_example_draws_the_figure(tmp_path):
    pytest.importorskip("matplotlib")
    out = tmp_path / "case3.png"
    r = subprocess.run(
        [sys.executable, str(ROOT / "python/examples/case3_trajectory.py"), str(out)],
        capture_output=True, text=True,
    )
    assert r.returncode == 0, r.stderr
    assert out.stat().st_size > 10_000
