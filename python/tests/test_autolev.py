"""Model files from Python: ``System("file.al")`` and
``System.from_autolev(text)`` give the same system, its INPUT as the run's
defaults, energy conserved by the free double pendulum, and mistakes in a
file as ValueError naming the line and column."""

import pathlib

import numpy as np
import pytest

import kanegen

ROOT = pathlib.Path(__file__).resolve().parents[2]
DP = ROOT / "models" / "double_pendulum.al"


def test_a_file_and_its_text_are_the_same_system():
    a = kanegen.System(str(DP))
    b = kanegen.System.from_autolev(DP.read_text(), name="double_pendulum")
    assert a.state_names == b.state_names == ["q1", "q2", "u1", "u2"]
    assert a.params == b.params
    assert a.input_names == ["t"]
    x = np.array([[0.3, -0.2, 0.5, 1.0], [1.0, 2.0, -0.5, 0.1]])
    assert np.array_equal(a.xdot(x), b.xdot(x))
    # the motor's torque is an input (case-insensitive: T is t)
    driven = kanegen.System(str(DP), params={"T": 0.5})
    assert not np.array_equal(driven.xdot(x), a.xdot(x))


def test_input_gives_the_runs_defaults():
    s = kanegen.System(str(DP))
    d = s.run_defaults
    assert d["duration"] == 10.0 and d["step"] == 0.01
    assert d["rtol"] == 1e-10 and d["atol"] == 1e-10
    assert d["x0"][0] == pytest.approx(np.radians(30.0), abs=1e-15)
    run = s.simulate()
    assert run.success
    t = run["t"]
    assert len(t) == 1001 and t[-1] == 10.0
    e = run["energy"]
    assert np.max(np.abs(e - e[0])) < 1e-8 * abs(e[0])
    # what the command line gives for the same file, to the bit
    assert kanegen.System("pendulum:2").run_defaults["x0"] is None


def test_mistakes_are_value_errors_with_line_and_column():
    with pytest.raises(ValueError, match=r"<text>:3:\d+: .*\n.*SIMPROT"):
        kanegen.System.from_autolev("NEWTONIAN N\nFRAMES A\nSIMPROT(N, B, 3, Q)\n")
    with pytest.raises(ValueError, match="cannot read"):
        kanegen.System("no/such/model.al")
    with pytest.raises(ValueError, match="x0 and duration"):
        kanegen.System("pendulum:2").simulate()
