"""Robots from URDF in Python: ``kanegen.System("robot.urdf")`` against
Pinocchio from Python, at random states and efforts: ``xdot`` against
``pin.aba``, ``mass_matrix`` against ``pin.crba`` and ``inverse_dynamics``
against ``pin.rnea(q, v, a)`` (damping parameters set to zero: Pinocchio's
algorithms have no joint damping), to 1e-10 relative; bad input as
ValueError. The robots are those of the Rust test
(codegen/tests/urdf_pinocchio.rs, texts from pinocchio_urdf.py).

Needs pip ``pin`` and ``example-robot-data`` (python/requirements-test.txt):
skipped without them, unless KANEGEN_PINOCCHIO_TEST=1 (then it fails)."""

import os
import re

import numpy as np
import pytest

import kanegen

try:
    import pinocchio as pin

    import pinocchio_urdf
except ImportError:  # pragma: no cover - CI installs both
    if os.environ.get("KANEGEN_PINOCCHIO_TEST") == "1":
        raise
    pytest.skip("needs pip pin and example-robot-data", allow_module_level=True)


def ident(name):
    """A URDF name as kanegen's identifier (lower case, other characters _)."""
    return re.sub(r"[^a-z0-9]", "_", name.lower())


def relative(a, b):
    return np.max(np.abs(a - b)) / max(np.max(np.abs(b)), np.finfo(float).tiny)


@pytest.fixture(params=["panda", "ur5", "chain5"])
def robot(request, tmp_path):
    text = pinocchio_urdf.urdf(request.param)
    path = tmp_path / f"{request.param}.urdf"
    path.write_text(text)
    probe = kanegen.System(str(path))
    zero = {k: 0.0 for k in probe.params if k.startswith("damping_")}
    sys = kanegen.System(str(path), params=zero)
    model = pin.buildModelFromXML(text)
    return sys, model, model.createData()


def test_xdot_mass_matrix_and_inverse_dynamics_agree_with_pinocchio(robot):
    sys, model, data = robot
    n = model.nv
    assert len(sys.state_names) == 2 * n
    ours = [s[2:] for s in sys.state_names[:n]]
    # perm[i]: our index of Pinocchio's joint i
    perm = [ours.index(ident(j)) for j in list(model.names)[1:]]
    assert sys.input_names == [f"tau_{j}" for j in ours]
    rng = np.random.default_rng(28)
    worst = [0.0, 0.0, 0.0]
    for _ in range(20):
        q, v = rng.uniform(-3.1, 3.1, n), rng.uniform(-2, 2, n)
        tau, a = rng.uniform(-10, 10, n), rng.uniform(-5, 5, n)
        x = np.concatenate([q, v])
        xd = sys.xdot(x, inputs=list(tau))
        assert np.array_equal(xd[:n], v)
        e = [
            relative(xd[n:][perm], pin.aba(model, data, q[perm], v[perm], tau[perm])),
            relative(
                sys.mass_matrix(x)[np.ix_(perm, perm)],
                (lambda m: np.triu(m) + np.triu(m, 1).T)(pin.crba(model, data, q[perm])),
            ),
            relative(
                sys.inverse_dynamics(x, a)[perm],
                pin.rnea(model, data, q[perm], v[perm], a[perm]),
            ),
        ]
        assert max(e) < 1e-10, e
        worst = [max(w, x) for w, x in zip(worst, e)]
    # inverse dynamics at the model's own accelerations gives the efforts
    back = sys.inverse_dynamics(x, xd[n:], inputs=list(tau))
    assert np.max(np.abs(back)) < 1e-9 * max(1.0, np.max(np.abs(tau)))
    print(f"{model.name}: aba {worst[0]:.1e}, crba {worst[1]:.1e}, rnea {worst[2]:.1e}")


def test_a_robot_steps_many_states_at_once(robot):
    sys, model, _ = robot
    x = np.random.default_rng(3).uniform(-1, 1, (4, 2 * model.nv))
    many = sys.xdot(x)
    for k in range(4):
        assert np.array_equal(many[k], sys.xdot(x[k]))


def test_bad_input_is_a_value_error(robot, tmp_path):
    sys, model, _ = robot
    x = np.zeros(2 * model.nv)
    with pytest.raises(ValueError, match="one per speed"):
        sys.inverse_dynamics(x, [0.0] * (model.nv + 1))
    with pytest.raises(ValueError, match="not finite"):
        sys.inverse_dynamics(x, [np.nan] * model.nv)
    with pytest.raises(ValueError):
        sys.xdot(np.zeros(2 * model.nv + 1))
    bad = tmp_path / "bad.urdf"
    bad.write_text('<robot name="r"><link name="a"/><joint name="j" type="revolute">'
                   '<parent link="a"/><child link="b"/></joint></robot>')
    with pytest.raises(ValueError, match="link"):
        kanegen.System(str(bad))


@pytest.mark.parametrize("name", ["panda", "ur5"])
def test_a_floating_base_agrees_with_pinocchios_free_flyer(name, tmp_path):
    """A robot on a floating base (``<joint type="floating">`` from a world
    link to its root) from Python: its state is the base's position and
    unit quaternion e0..e3, the joints, then the base's linear and angular
    velocity in its own frame and the joints' speeds, as Pinocchio's
    free-flyer root has them (quaternion x, y, z, w there); accelerations
    against ``pin.aba`` and the mass matrix against ``pin.crba`` to 1e-10
    relative at random states with unit quaternions."""
    text = pinocchio_urdf.urdf(name)
    path = tmp_path / f"{name}_floating.urdf"
    path.write_text(pinocchio_urdf.floating(text))
    probe = kanegen.System(str(path))
    zero = {k: 0.0 for k in probe.params if k.startswith("damping_")}
    sys = kanegen.System(str(path), params=zero)
    model = pin.buildModelFromXML(text, pin.JointModelFreeFlyer())
    data = model.createData()
    nj = model.nv - 6
    names = sys.state_names
    assert names[:7] == [f"q_root_joint_{c}" for c in ("x", "y", "z", "e0", "e1", "e2", "e3")]
    assert names[7 + nj : 13 + nj] == [
        f"u_root_joint_{c}" for c in ("vx", "vy", "vz", "wx", "wy", "wz")
    ]
    assert len(names) == 7 + nj + model.nv
    ours = [s[2:] for s in names[7 : 7 + nj]]
    perm = [ours.index(ident(j)) for j in list(model.names)[2:]]
    assert sys.input_names == [f"tau_{j}" for j in ours]
    rng = np.random.default_rng(29)
    worst = [0.0, 0.0]
    for _ in range(10):
        e = rng.normal(size=4)
        e /= np.linalg.norm(e)
        p, qj = rng.uniform(-1, 1, 3), rng.uniform(-3.1, 3.1, nj)
        vb, vj = rng.uniform(-2, 2, 6), rng.uniform(-2, 2, nj)
        tau = rng.uniform(-10, 10, nj)
        x = np.concatenate([p, e, qj, vb, vj])
        xd = sys.xdot(x, inputs=list(tau))
        q_pin = np.concatenate([p, e[1:], e[:1], qj[perm]])
        v_pin = np.concatenate([vb, vj[perm]])
        a_pin = pin.aba(model, data, q_pin, v_pin, np.concatenate([np.zeros(6), tau[perm]]))
        acc = xd[7 + nj :]
        m = sys.mass_matrix(x)
        order = list(range(6)) + [6 + k for k in perm]
        err = [
            relative(acc[order], a_pin),
            relative(
                m[np.ix_(order, order)],
                (lambda mm: np.triu(mm) + np.triu(mm, 1).T)(pin.crba(model, data, q_pin)),
            ),
        ]
        assert max(err) < 1e-10, err
        worst = [max(w, v) for w, v in zip(worst, err)]
        # the joints' coordinates move with their speeds
        assert np.array_equal(xd[7 : 7 + nj], vj)
    print(f"{name} on a free-flyer: aba {worst[0]:.1e}, crba {worst[1]:.1e}")
