"""pytest suite of the Python package: the same numbers as the command line
(bit for bit where both print shortest round-trip floats), the same errors as
ValueError, energy conservation, vectorized xdot, pandas frames."""

import math
import os
import pathlib
import re
import signal
import subprocess
import sys
import threading
import time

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
        (lambda: kanegen.System("top", surface="x +* y"), "^surface: "),
        (lambda: kanegen.System("top", params={"m": -1.0}), r"m = -1 is outside its domain \(positive\)"),
        (lambda: kanegen.System("pendulum:2", params={"zz": 1.0}), "zz"),
        (lambda: kanegen.System("top").xdot(np.zeros(7)), "shape"),
        (lambda: kanegen.System("top").xdot([1.0, 0, 0, 0, 0, 0, 0, math.nan]), "not finite"),
        (lambda: kanegen.System("top").xdot([0.0, 0, 0, 0, 0, 0, 0, 300]), "not differentiable"),
        (lambda: kanegen.System("top").simulate(CASE3, -1.0), "duration"),
        (lambda: kanegen.System("top").simulate(CASE3[:7], 1.0), "x0"),
        (lambda: kanegen.System("top").simulate(CASE3, 1.0, rtol=1.0), "^rtol: "),
        (lambda: kanegen.System("pendulum:1").simulate([0, 1, 0, 0], 1.0, powered=True), "options of the top"),
        (lambda: kanegen.sweep(["q9=1:2:3"]), "unknown parameter"),
        (lambda: kanegen.System("top").simulate(CASE3, 1.0, mu_s=-1), r"mu_s = -1 is outside its domain \(positive\)"),
        # the top's options checked by the library's one check, as the command line's
        (lambda: kanegen.System("top").simulate(CASE3, 1.0, fall_limit=0.0), r"^fall_limit: expected degrees in \(0, 180\] or none, got 0"),
        (lambda: kanegen.System("top").simulate(CASE3, 1.0, model="eq41"), r"^model: unknown model `eq41` \(full, eq40, eq40-corrected\)"),
        (lambda: kanegen.sweep(["m=0"], duration=1.0), r"params: m = 0 is outside its domain \(positive\)"),
        (lambda: kanegen.sweep(["I1=-1..1"], samples=2), r"params: I1 = -1 is outside its domain \(positive\)"),
        (lambda: kanegen.System("pendulum:2", params={"l1": -1.0}), r"l1 = -1 is outside its domain \(positive\)"),
        # Python names, the system as the user named it
        (lambda: kanegen.System("pendulum:3", params={"mass": 1.0}),
         r"^params: `mass` is not a parameter of pendulum:3 \("),
        (lambda: kanegen.System("top", params={"tau": 1.0}), r"^params: tau is the top's input: use tau .*powered=True"),
        (lambda: kanegen.System("top").simulate(CASE3, 1.0, method="rk4"), r"^step: "),
        # every argument used or refused
        (lambda: kanegen.sweep(["mu_k=0.05:0.3:3"], duration=1.0), r"^params: mu_k .*sliding top"),
        (lambda: kanegen.sweep(["torque=1:2:2"], duration=1.0), r"^params: torque and nu .*powered=True"),
        (lambda: kanegen.System("top").xdot(CASE3, tau=1.0, inputs=[1.0]), "not both"),
        (lambda: kanegen.System("top").xdot(CASE3, inputs=[1.0, 2.0]), r"^inputs: expected 1 value"),
        (lambda: kanegen.System("pendulum:1").xdot([0, 1, 0, 0], tau=1.0), r"^tau: only for the top"),
        # a bad grid or t_eval: ValueError before the run, not status -1
        (lambda: kanegen.System("top").simulate(CASE3, 1.0, grid=-0.1), r"^grid: expected a positive number"),
        (lambda: kanegen.System("top").simulate(CASE3, 1.0, grid=0.0), r"^grid: expected a positive number"),
        (lambda: kanegen.System("top").simulate(CASE3, 1.0, grid=math.nan), r"^grid: expected a positive number"),
        (lambda: kanegen.System("top").simulate(CASE3, 30.0, grid=1e-9), r"^grid: .*rows; the limit is 2e6"),
        (lambda: kanegen.System("pendulum:1").simulate([0, 1, 0, 0], 30.0, grid=1e-9), r"^grid: .*the limit is 2e6"),
        (lambda: kanegen.System("top").simulate(CASE3, 1.0, t_eval=[0.0, 2.0]), r"^t_eval: time 2 is outside the run \[0, 1\]"),
        (lambda: kanegen.System("top").simulate(CASE3, 1.0, t_eval=[0.5, 0.2]), r"^t_eval: times must be in increasing order"),
        (lambda: kanegen.System("top").simulate(CASE3, 1.0, t_eval=[math.nan]), r"^t_eval: time NaN is outside"),
        (lambda: kanegen.System("top").simulate(CASE3, 1.0, t_eval=[]), r"^t_eval: expected at least one time"),
        (lambda: kanegen.System("pendulum:1").simulate([0, 1, 0, 0], 1.0, t_eval=[-1.0]), r"^t_eval: time -1 is outside"),
    ],
)
def test_bad_input_is_a_value_error_with_the_cli_message(make, want):
    t0 = time.monotonic()
    with pytest.raises(ValueError, match=want) as e:
        make()
    # in Python terms: no command-line option names
    assert not re.search(r"(^|[^\w-])--[a-z]", str(e.value)), str(e.value)
    # at once (a grid of 3e10 rows used to be allocated, and abort)
    assert time.monotonic() - t0 < 1.0


def test_the_system_is_named_as_given():
    p = kanegen.System("pendulum:3")
    assert p.name == "pendulum:3"
    assert repr(p).startswith("System('pendulum:3'")


def test_the_top_takes_its_torque_as_inputs_too():
    top = kanegen.System("top")
    a = top.xdot(CASE3, inputs=[1.0])
    assert np.array_equal(a, top.xdot(CASE3, tau=1.0))
    assert not np.array_equal(a, top.xdot(CASE3))


def test_to_pandas_without_pandas_says_how_to_install_it(monkeypatch):
    run = kanegen.System("top").simulate(CASE3, 1.0, grid=0.5)
    monkeypatch.setitem(sys.modules, "pandas", None)  # import pandas fails
    with pytest.raises(ImportError, match=r"kanegen\[pandas\]"):
        run.to_pandas()
    cols = kanegen.sweep(["q1=1:2:2"], duration=0.5, as_frame=False)
    assert cols["q1"].tolist() == [1.0, 2.0]


def interrupt_after(seconds):
    """Sends this process SIGINT (Ctrl-C) after `seconds` from a timer
    thread; returns the timer and a list that receives the time it fired."""
    fired = []

    def send():
        fired.append(time.monotonic())
        os.kill(os.getpid(), signal.SIGINT)

    timer = threading.Timer(seconds, send)
    timer.start()
    return timer, fired


def test_ctrl_c_stops_simulate_at_once_and_keeps_the_rows_so_far():
    top = kanegen.System("top")
    # 6e7 fixed rk4 steps: minutes of work
    kw = dict(method="rk4", step=1e-5, grid=0.01, max_steps=10**9)
    timer, fired = interrupt_after(0.3)
    try:
        with pytest.raises(KeyboardInterrupt) as e:
            top.simulate(CASE3, 600.0, **kw)
        caught = time.monotonic()
    finally:
        timer.cancel()
    assert fired and caught - fired[0] < 1.0, caught - fired[0]
    part = e.value.partial
    assert isinstance(part, kanegen.Trajectory)
    assert part.status == -2 and not part.success
    assert part.message.startswith("interrupted at t = "), part.message
    k = len(part.t)
    assert k >= 3 and part.t[-1] < 600.0
    assert part.x.shape == (k, 8) and part.outputs.shape == (k, 3)
    assert np.all(np.diff(part.t) > 0)
    # the rows are those of an uninterrupted run (the last one is the end
    # of the shorter run, off the grid)
    whole = top.simulate(CASE3, float(part.t[-1]), **kw)
    assert whole.status == 0, whole.message
    assert np.array_equal(whole.x[: k - 1], part.x[: k - 1])
    # and the next run is not interrupted
    assert top.simulate(CASE3, 0.5, grid=0.25).status == 0


def test_ctrl_c_stops_another_system_too():
    p = kanegen.System("pendulum:2")
    timer, fired = interrupt_after(0.3)
    try:
        with pytest.raises(KeyboardInterrupt) as e:
            p.simulate([0, 1, 0.5, 0, 0, 0], 1e5, method="rk4", step=1e-4, grid=1.0, max_steps=10**10)
        caught = time.monotonic()
    finally:
        timer.cancel()
    assert fired and caught - fired[0] < 1.0
    assert e.value.partial.status == -2 and len(e.value.partial.t) >= 1


def test_ctrl_c_stops_a_sweep_and_keeps_the_finished_runs():
    args = ["q1=0.5:2.5:2000"]  # 2000 runs of 60 s: a minute or more of work
    timer, fired = interrupt_after(1.0)
    try:
        with pytest.raises(KeyboardInterrupt) as e:
            kanegen.sweep(args, duration=60.0, threads=2)
        caught = time.monotonic()
    finally:
        timer.cancel()
    assert fired and caught - fired[0] < 1.0, caught - fired[0]
    part = e.value.partial
    assert 1 <= len(part) < 2000
    assert "error" not in set(part["outcome"])  # no run cut short is kept
    # each kept row is that run's row
    for q1, steps in zip(part["q1"][:3], part["steps"][:3]):
        run = kanegen.System("top").simulate([q1] + CASE3[1:], 60.0, t_eval=[60.0])
        assert run.steps == steps


def python_blocks(path):
    return re.findall(r"```python\n(.*?)```", path.read_text(), flags=re.S)


@pytest.mark.parametrize("readme", ["README.md", "python/README.md"])
def test_the_readme_snippet_runs_as_printed(readme):
    pytest.importorskip("pandas")
    blocks = python_blocks(ROOT / readme)
    assert blocks
    # the first block is the tour (a later one shows Ctrl-C, not run here)
    scope = {}
    exec(compile(blocks[0], readme, "exec"), scope)
    assert scope["kanegen"].System


def test_the_example_draws_the_figure(tmp_path):
    pytest.importorskip("matplotlib")
    out = tmp_path / "case3.png"
    r = subprocess.run(
        [sys.executable, str(ROOT / "python/examples/case3_trajectory.py"), str(out)],
        capture_output=True, text=True,
    )
    assert r.returncode == 0, r.stderr
    assert out.stat().st_size > 10_000
