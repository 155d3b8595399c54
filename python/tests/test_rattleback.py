"""Kane and Levinson's rattleback from Python: ``System("rattleback")``
(the ellipsoid), ``System("rattleback:paraboloid")`` and the model file
``models/rattleback.al`` start from Kane and Levinson's state, conserve
energy and the unit norm of their Euler parameters, and reverse their
spin and back; the file's equations are the built-in's. Under Coulomb
friction (``simulate(..., contact="coulomb")``) the run is the command
line's (``kanegen simulate --system rattleback --contact coulomb``), bit
for bit."""

import math
import os
import pathlib
import subprocess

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

# Kane and Levinson's start with G pushed 0.05 m/s sideways (on n2): the
# sliding rattleback's 11 numbers e0..e3, x, y, vx, vy, w1, w2, w3
PUSHED = [0.9999809615320856, 0.004363267749186967, 0.004363267749186967, 0.000019038467914355635,
          0.0, 0.0, -0.0019559443652495075, -0.03692769957252447, 0.0, 0.0, -5.0]


def kanegen_bin():
    for p in [os.environ.get("KANEGEN_BIN"), ROOT / "target/release/kanegen", ROOT / "target/debug/kanegen"]:
        if p and pathlib.Path(p).exists():
            return str(p)
    pytest.skip("the kanegen binary is not built")


@pytest.mark.parametrize("name", ["rattleback", "rattleback:paraboloid"])
def test_the_rattlebacks_coulomb_run_is_the_command_lines(name):
    """The pushed start slides, stops and rolls (either body surface);
    Python's rows, columns and events are the command line's, bit for bit,
    and E + W_friction = E0 to the integration's accuracy."""
    args = [kanegen_bin(), "simulate", "--system", name, "--contact", "coulomb", "--mu-s", "0.3",
            "--mu-k", "0.3", "--x0", ",".join(repr(v) for v in PUSHED), "--duration", "0.5", "--grid", "0.02"]
    r = subprocess.run(args, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    lines = [l for l in r.stdout.splitlines() if not l.startswith("#")]
    events = [l[len("# event "):] for l in r.stdout.splitlines() if l.startswith("# event ")]
    rows = [[float(v) if v else math.nan for v in l.split(",")] for l in lines[1:]]
    run = kanegen.System(name).simulate(PUSHED, 0.5, grid=0.02, contact="coulomb", mu_s=0.3, mu_k=0.3)
    assert run.status == 0, run.message
    assert run.state_names == ["e0", "e1", "e2", "e3", "x", "y", "vx", "vy", "w1", "w2", "w3"]
    assert run.output_names == ["sliding", "slip_speed", "fn", "ff", "energy", "work_drive", "work_friction",
                                "spin", "configuration_residual"]
    header = lines[0].split(",")
    assert header == ["t"] + run.state_names + run.output_names
    for i, name in enumerate(header):
        assert np.array_equal(run[name], np.array([row[i] for row in rows]), equal_nan=True), name
    assert [(t, "%s,%s" % (k, d)) for t, k, d in run.events] == [
        (float(e.split(",", 1)[0]), e.split(",", 1)[1]) for e in events
    ]
    assert run["sliding"][0] == 1.0 and run.events[0][1] == "stick"
    # E + W_friction = E0 to the integration's accuracy at the default
    # tolerances (1e-10): each stop drops the slip left at the event, about
    # 2e-9 J here (3e-11 J at 1e-12, runtime/tests/coulomb_rattleback.rs)
    e = run["energy"] + run["work_friction"]
    assert np.all(np.abs(e - e[0]) < 2e-8)


@pytest.mark.parametrize(
    "kw, want",
    [
        (dict(contact="coulomb", mu_s=0.2, mu_k=0.3), r"^mu_k: mu_k = 0.3 is outside its domain"),
        (dict(contact="coulomb", mu_s=-1.0), r"^mu_s: mu_s = -1 is outside its domain"),
        (dict(contact="coulomb", powered=True), r"takes contact, mu_s and mu_k"),
    ],
)
def test_bad_coefficients_are_value_errors(kw, want):
    with pytest.raises(ValueError, match=want):
        kanegen.System("rattleback").simulate(PUSHED, 0.1, **kw)
