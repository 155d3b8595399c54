"""Kane and Levinson's rattleback from Python: ``System("rattleback")``
(the ellipsoid), ``System("rattleback:paraboloid")`` and the model file
``models/rattleback.al`` start from Kane and Levinson's state, conserve
energy and the unit norm of their Euler parameters, and reverse their
spin and back; the file's equations are the built-in's."""

import pathlib

import numpy as np
import pytest

import kanegen

ROOT = pathlib.Path(__file__).resolve().parents[2]
FILE = ROOT / "models" / "rattleback.al"


@pytest.mark.parametrize("name", ["rattleback", "rattleback:paraboloid", str(FILE)])
def test_the_rattleback_reverses_its_spin(name):
    s = kanegen.System(name)
    assert s.state_names == ["e0", "e1", "e2", "e3", "x", "y", "w1", "w2", "w3"]
    run = s.simulate(duration=50.0, rtol=1e-12, atol=1e-12)
    assert run.success
    t, e, spin = run["t"], run["energy"], run["spin"]
    assert t[-1] == 50.0
    assert np.max(np.abs(e - e[0])) < 1e-9 * abs(e[0])
    assert np.max(np.abs(run["configuration_residual"])) < 1e-9
    assert spin[0] == pytest.approx(5.0, abs=1e-3)
    # clockwise after the first reversal, anticlockwise again later
    first = np.argmax(spin < -1.0)
    assert spin[first] < -1.0 and t[first] < 5.0
    assert np.any(spin[first:] > 1.0)


def test_the_model_file_is_the_built_in():
    a, b = kanegen.System("rattleback"), kanegen.System(str(FILE))
    rng = np.random.default_rng(27)
    x = rng.uniform(-1.0, 1.0, size=(20, 9))
    da, db = a.xdot(x), b.xdot(x)
    assert np.max(np.abs(da - db)) <= 1e-12 * np.max(np.abs(da))
