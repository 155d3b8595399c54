"""The top in quaternion coordinates from Python (issue 27): the paper's
motion in either orientation, the tippe top turning over with Jellett's
integral conserved and the energy never rising, the same rows as the
command line, and bad options as ValueError."""

import math
import os
import pathlib
import subprocess

import numpy as np
import pytest

import kanegen

ROOT = pathlib.Path(__file__).resolve().parents[2]
CASE3 = [1.5, 0.0, 0.05, 0.0, 0.0, 0.0, 0.0, 314.0]
TIPPE = {"m": 15.0, "r1": 1.5, "r2": -0.3, "I1": 12.15, "I3": 13.5}
TIPPE_X0 = [0.0, 0.0, 0.1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 150.0]
SMOOTH = dict(orientation="quaternion", contact="coulomb", friction="smooth", mu_k=0.2, v_eps=1.0)


def wrapped(d):
    return np.abs((np.asarray(d) + math.pi) % (2 * math.pi) - math.pi)


def test_both_orientations_give_the_same_motion():
    top = kanegen.System("top")
    kw = dict(grid=0.01, rtol=1e-12, atol=1e-12)
    e = top.simulate(CASE3, 1.0, **kw)
    q = top.simulate(CASE3, 1.0, orientation="quaternion", **kw)
    assert q.state_names == ["q1", "q2", "e0", "e1", "e2", "e3", "w1", "w2", "w3"]
    assert q.output_names[:4] == ["q3", "q4", "q5", "tilt"]
    assert np.array_equal(e.t, q.t)
    for c in ["q1", "q2"]:
        assert np.max(np.abs(e[c] - q[c])) < 1e-9
    for c in ["q3", "q4", "q5"]:
        assert np.max(wrapped(e[c] - q[c])) < 1e-9
    tilt = np.degrees(np.arccos(np.cos(e["q3"]) * np.cos(e["q4"])))
    assert np.max(np.abs(np.radians(tilt - q["tilt"]))) < 1e-9
    assert np.max(np.abs(e["energy"] - q["energy"])) < 1e-9 * np.max(np.abs(e["energy"]))
    assert np.max(np.abs(q["norm_residual"])) < 1e-10


def test_a_tippe_top_turns_over():
    top = kanegen.System("top", surface="flat", params=TIPPE)
    run = top.simulate(TIPPE_X0, 6.0, grid=0.01, fall_limit=math.inf, **SMOOTH)
    assert run.status == 0, run.message
    tilt, j, energy = run["tilt"], run["jellett"], run["energy"]
    assert abs(tilt[0] - math.degrees(0.1)) < 1e-9
    assert tilt[-1] > 170.0
    assert np.max(np.abs(j - j[0])) / abs(j[0]) < 1e-8
    assert np.max(np.diff(energy)) < 1e-4
    assert energy[-1] < 0.6 * energy[0]
    assert np.all(run["fn"] > 0.0)


def kanegen_bin():
    for p in [os.environ.get("KANEGEN_BIN"), ROOT / "target/release/kanegen", ROOT / "target/debug/kanegen"]:
        if p and pathlib.Path(p).exists():
            return str(p)
    pytest.skip("the kanegen binary is not built")


def command_line_run(law, duration, grid):
    """`kanegen simulate` of the tippe top under `law` (the options after
    --contact coulomb): (header, rows, event lines)."""
    args = [kanegen_bin(), "simulate", "--surface", "flat", "--orientation", "quaternion",
            "--contact", "coulomb"] + law + ["--fall-limit", "none",
            "--x0", ",".join(repr(v) for v in TIPPE_X0), "--duration", repr(duration), "--grid", repr(grid)]
    for k, v in TIPPE.items():
        args += ["--param", "%s=%r" % (k, v)]
    r = subprocess.run(args, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    lines = [l for l in r.stdout.splitlines() if not l.startswith("#")]
    events = [l[len("# event "):] for l in r.stdout.splitlines() if l.startswith("# event ")]
    rows = [[float(v) if v else math.nan for v in l.split(",")] for l in lines[1:]]
    return lines[0].split(","), rows, events


def same_rows(header, rows, run):
    assert header == ["t"] + run.state_names + run.output_names
    for i, name in enumerate(header):
        got = run[name]
        want = np.array([row[i] for row in rows])
        assert np.array_equal(got, want, equal_nan=True), name


def test_the_rows_are_the_command_lines():
    """The same run from Python and from `kanegen simulate`: the same
    numbers, bit for bit (both print shortest round-trip floats)."""
    header, rows, _ = command_line_run(["--friction", "smooth", "--mu-k", "0.2"], 0.5, 0.05)
    run = kanegen.System("top", surface="flat", params=TIPPE).simulate(
        TIPPE_X0, 0.5, grid=0.05, fall_limit=math.inf, **SMOOTH
    )
    same_rows(header, rows, run)
    assert run.output_names[3:7] == ["tilt", "axis_x", "axis_y", "axis_z"]


def test_the_exact_law_in_quaternion_coordinates_is_the_command_lines():
    """The exact stick-slip law in quaternion coordinates (the default
    friction law of contact="coulomb"): the tippe top slides, sticks at
    0.156 s and rolls; the command line's rows and events, bit for bit."""
    header, rows, events = command_line_run(["--mu-s", "0.05", "--mu-k", "0.05"], 0.3, 0.02)
    run = kanegen.System("top", surface="flat", params=TIPPE).simulate(
        TIPPE_X0, 0.3, grid=0.02, fall_limit=math.inf, orientation="quaternion",
        contact="coulomb", mu_s=0.05, mu_k=0.05,
    )
    assert run.status == 0, run.message
    assert run.state_names == ["q1", "q2", "e0", "e1", "e2", "e3", "u1", "u2", "w1", "w2", "w3"]
    assert run.output_names[-2:] == ["work_drive", "work_friction"]
    same_rows(header, rows, run)
    assert [e[1] for e in run.events] == ["stick"]
    assert [(t, "%s,%s" % (k, d)) for t, k, d in run.events] == [
        (float(e.split(",", 1)[0]), e.split(",", 1)[1]) for e in events
    ]
    sliding = run["sliding"]
    assert sliding[0] == 1.0 and sliding[-1] == 0.0
    # the energy lost is the friction's work
    assert np.max(np.abs(run["energy"] + run["work_friction"] - run["energy"][0])) < 1e-6 * run["energy"][0]
    assert np.max(np.abs(run["jellett"] - run["jellett"][0])) < 1e-9 * abs(run["jellett"][0])


def powered_command_line_run(extra):
    """`kanegen simulate --case 3 --powered --orientation quaternion` with
    `extra`, 30 s every 0.5 s: (header, rows, event lines)."""
    args = [kanegen_bin(), "simulate", "--case", "3", "--powered", "--orientation", "quaternion",
            "--grid", "0.5"] + extra
    r = subprocess.run(args, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    lines = [l for l in r.stdout.splitlines() if not l.startswith("#")]
    events = [l[len("# event "):] for l in r.stdout.splitlines() if l.startswith("# event ")]
    rows = [[float(v) if v else math.nan for v in l.split(",")] for l in lines[1:]]
    return lines[0].split(","), rows, events


@pytest.mark.parametrize("contact", ["rolling", "coulomb"])
def test_the_powered_top_in_quaternion_coordinates_is_the_command_lines(contact):
    """powered=True with orientation="quaternion" (rolling, and the exact
    law): powered Case 3 on the bowl, 30 s, the torque band's events, and
    the command line's rows and events, bit for bit; close to the paper's
    angles (the drag acts on w3 = omega.d3 here, on u5 there: the band's
    events within 1e-3 s)."""
    extra = ["--contact", "coulomb"] if contact == "coulomb" else []
    header, rows, events = powered_command_line_run(extra)
    top = kanegen.System("top")
    run = top.simulate(CASE3, 30.0, grid=0.5, powered=True, orientation="quaternion", contact=contact)
    assert run.status == 0, run.message
    same_rows(header, rows, run)
    assert [(t, "%s,%s" % (k, d)) for t, k, d in run.events] == [
        (float(e.split(",", 1)[0]), e.split(",", 1)[1]) for e in events
    ]
    band = [(t, k) for t, k, _ in run.events if k.startswith("band_")]
    assert len(band) >= 10
    if contact == "rolling":
        paper = top.simulate(CASE3, 30.0, grid=0.5, powered=True)
        band_e = [(t, k) for t, k, _ in paper.events if k.startswith("band_")]
        assert [k for _, k in band_e] == [k for _, k in band]
        assert max(abs(a[0] - b[0]) for a, b in zip(band_e, band)) < 1e-3
        assert np.max(np.abs(paper["q1"] - run["q1"])) < 1e-2
    else:
        assert run["work_drive"][-1] > 1e5
        assert [k for _, k, _ in run.events if not k.startswith("band_")] == ["slide", "stick"]


@pytest.mark.parametrize("orientation", ["euler123", "quaternion"])
def test_the_powered_top_under_the_smooth_law_is_the_command_lines(orientation):
    """powered=True with friction="smooth": powered Case 3 on the bowl, 8 s
    every 0.5 s (out of the band at 7.14 s), Python's rows and the torque
    band's events equal to the command line's, bit for bit."""
    args = [kanegen_bin(), "simulate", "--case", "3", "--powered", "--contact", "coulomb", "--friction",
            "smooth", "--orientation", orientation, "--duration", "8", "--grid", "0.5"]
    r = subprocess.run(args, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    lines = [l for l in r.stdout.splitlines() if not l.startswith("#")]
    events = [l[len("# event "):] for l in r.stdout.splitlines() if l.startswith("# event ")]
    rows = [[float(v) if v else math.nan for v in l.split(",")] for l in lines[1:]]
    run = kanegen.System("top").simulate(CASE3, 8.0, grid=0.5, powered=True, contact="coulomb",
                                         friction="smooth", orientation=orientation)
    assert run.status == 0, run.message
    same_rows(lines[0].split(","), rows, run)
    assert [(t, "%s,%s" % (k, d)) for t, k, d in run.events] == [
        (float(e.split(",", 1)[0]), e.split(",", 1)[1]) for e in events
    ]
    assert [k for _, k, _ in run.events] == ["band_exit", "band_enter"]


@pytest.mark.parametrize(
    "kw, want",
    [
        (dict(orientation="euler"), r"^orientation: unknown orientation `euler` \(euler123, quaternion\)"),
        (dict(orientation="quaternion", contact="coulomb", mu_k=0.5), r"^mu_k: mu_k = 0.5 is outside its domain \(within \[0, 0.3\]\)"),
        (dict(friction="smooth"), r"^friction: only with contact coulomb"),
        (dict(contact="coulomb", friction="smooth", v_eps=-1.0), r"^v_eps: expected a positive slip speed"),
    ],
)
def test_bad_options_are_value_errors(kw, want):
    with pytest.raises(ValueError, match=want):
        kanegen.System("top").simulate(CASE3, 1.0, **kw)


def test_other_systems_refuse_the_tops_orientation():
    with pytest.raises(ValueError, match="options of the top"):
        kanegen.System("pendulum:1").simulate([0.0, 0.0, 0.0, 0.0], 1.0, orientation="quaternion")


def test_the_exact_law_in_the_papers_angles_is_the_command_lines():
    """Coulomb's exact stick-slip law in the paper's angles (the default
    orientation): Table 2's Case 1 on the bowl with mu_s = 0.15, mu_k =
    0.1, which slides from the start and sticks; Python's rows, columns and events are
    the command line's (`kanegen simulate --contact coulomb`), bit for bit."""
    case1 = [3.0, 0.0, 0.1, 0.2, 0.0, 0.0, 0.0, 314.0]  # Table 2's Case 1
    args = [kanegen_bin(), "simulate", "--x0", ",".join(repr(v) for v in case1), "--contact", "coulomb",
            "--mu-s", "0.15", "--mu-k", "0.1", "--duration", "0.4", "--grid", "0.02"]
    r = subprocess.run(args, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    lines = [l for l in r.stdout.splitlines() if not l.startswith("#")]
    events = [l[len("# event "):] for l in r.stdout.splitlines() if l.startswith("# event ")]
    rows = [[float(v) if v else math.nan for v in l.split(",")] for l in lines[1:]]
    run = kanegen.System("top").simulate(case1, 0.4, grid=0.02, contact="coulomb", mu_s=0.15, mu_k=0.1)
    assert run.status == 0, run.message
    assert run.state_names == ["q1", "q2", "q3", "q4", "q5", "u1", "u2", "u3", "u4", "u5"]
    assert run.output_names == ["sliding", "slip_speed", "fn", "ff", "energy", "work_drive", "work_friction"]
    same_rows(lines[0].split(","), rows, run)
    assert [(t, "%s,%s" % (k, d)) for t, k, d in run.events] == [
        (float(e.split(",", 1)[0]), e.split(",", 1)[1]) for e in events
    ]
    # it starts sliding (u1 = u2 = 0 is not rolling) and sticks at 0.0148 s
    assert [k for _, k, _ in run.events] == ["stick"]
    assert run["sliding"][0] == 1.0 and run["sliding"][-1] == 0.0
