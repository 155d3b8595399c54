"""Pinocchio's side of the URDF check (codegen/tests/urdf_pinocchio.rs).

    python3 pinocchio_urdf.py urdf ROBOT     print a robot's URDF text
    python3 pinocchio_urdf.py urdf ROBOT floating
                                             the same on a floating base: a
                                             ``world`` link and a ``<joint
                                             type="floating">`` named
                                             ``root_joint`` to the root link
    python3 pinocchio_urdf.py reference      JSON in, Pinocchio's numbers out

ROBOT is ``panda`` (example-robot-data's Franka Panda with its two finger
joints made fixed: 7 DoF), ``panda9`` (the same with the fingers moving and
their ``<mimic>`` dropped: 9 DoF, a branching tree), ``ur5`` (the UR5) or
``chainN`` (a generated spatial chain of N links with random axes, origins
and full inertias; seed fixed, so the same text every time).

``reference`` reads ``{"urdf": TEXT, "states": [{"q": [...], "v": [...],
"tau": [...], "a": [...]}, ...], "frames": [LINK, ...]}`` (joint values in
Pinocchio's joint order, given as ``names``; ``a`` and ``frames``
optional; ``"floating": true`` builds the model on Pinocchio's free-flyer
root, ``pin.buildModelFromXML(urdf, pin.JointModelFreeFlyer())``, whose
``q`` starts with the base's position and quaternion x, y, z, w and ``v``
with its linear and angular velocity in the base frame) and prints ``{"names": [...], "aba": [...], "crba": [...],
"rnea": [...], "rnea_a": [...], "positions": [...], "rotations": [...]}``:
``pin.aba(q, v, tau)``, the full mass matrix ``pin.crba(q)`` (its upper
triangle mirrored), ``pin.rnea(q, v, 0)``, ``pin.rnea(q, v, a)`` when
``a`` is given, and each named link's placement ``oMf`` (translation, and
rotation row-major) for each state. Test-only packages: ``pin`` and ``example-robot-data``
(python/requirements-test.txt).
"""

import importlib.metadata
import json
import re
import sys

import numpy as np


def robots_dir():
    dist = importlib.metadata.distribution("example-robot-data")
    return dist.locate_file("cmeel.prefix/share/example-robot-data/robots")


def panda(fingers):
    text = (robots_dir() / "panda_description/urdf/panda.urdf").read_text()
    if fingers:
        return re.sub(r"\s*<mimic[^>]*/>", "", text)
    return re.sub(
        r'(<joint name="panda_finger_joint[12]") type="prismatic"', r'\1 type="fixed"', text
    )


def ur5():
    return (robots_dir() / "ur_description/urdf/ur5_robot.urdf").read_text()


def rot(axis, a):
    c, s = np.cos(a), np.sin(a)
    i, j = (axis + 1) % 3, (axis + 2) % 3
    r = np.eye(3)
    r[i, i] = r[j, j] = c
    r[j, i], r[i, j] = s, -s
    return r


def chain(n, seed=2026):
    """A spatial chain: each joint revolute about a random unit axis, at a
    random origin with random rpy; each link a random mass with a random
    full inertia tensor (principal moments obeying the triangle inequality,
    turned by a random rotation) at a random centre of mass."""
    rng = np.random.default_rng(seed)
    f = lambda v: " ".join(repr(float(x)) for x in v)  # noqa: E731
    lines = [f'<robot name="chain{n}">', '  <link name="base"/>']
    for i in range(1, n + 1):
        m = rng.uniform(0.5, 3.0)
        a, b = rng.uniform(0.01, 0.05, 2)
        c = rng.uniform(abs(a - b) + 0.002, a + b - 0.002)
        r = rot(2, rng.uniform(-3, 3)) @ rot(1, rng.uniform(-3, 3)) @ rot(0, rng.uniform(-3, 3))
        inertia = r @ np.diag([a, b, c]) @ r.T
        (ixx, ixy, ixz), (_, iyy, iyz), (_, _, izz) = inertia.tolist()
        lines += [
            f'  <link name="link{i}">',
            "    <inertial>",
            f'      <origin xyz="{f(rng.uniform(-0.1, 0.1, 3))}" rpy="{f(rng.uniform(-1, 1, 3))}"/>',
            f'      <mass value="{float(m)!r}"/>',
            f'      <inertia ixx="{ixx!r}" ixy="{ixy!r}" ixz="{ixz!r}" iyy="{iyy!r}" iyz="{iyz!r}" izz="{izz!r}"/>',
            "    </inertial>",
            "  </link>",
        ]
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        parent = "base" if i == 1 else f"link{i - 1}"
        lines += [
            f'  <joint name="joint{i}" type="revolute">',
            f'    <origin xyz="{f(rng.uniform(-0.3, 0.3, 3))}" rpy="{f(rng.uniform(-1.5, 1.5, 3))}"/>',
            f'    <parent link="{parent}"/>',
            f'    <child link="link{i}"/>',
            f'    <axis xyz="{f(axis)}"/>',
            '    <limit lower="-3" upper="3" effort="100" velocity="10"/>',
            "  </joint>",
        ]
    lines.append("</robot>")
    return "\n".join(lines) + "\n"


def urdf(name):
    if name == "panda":
        return panda(fingers=False)
    if name == "panda9":
        return panda(fingers=True)
    if name == "ur5":
        return ur5()
    if name.startswith("chain"):
        return chain(int(name[5:]))
    raise SystemExit(f"unknown robot {name!r} (panda, panda9, ur5, chainN)")


def floating(text):
    """``text`` with a ``world`` link joined to its root link by a floating
    joint ``root_joint`` (kanegen's floating base)."""
    import xml.etree.ElementTree as ET

    robot = ET.fromstring(text)
    children = {j.find("child").get("link") for j in robot.findall("joint")}
    (root,) = [lk.get("name") for lk in robot.findall("link") if lk.get("name") not in children]
    extra = (
        '  <link name="fb_world"/>\n'
        '  <joint name="root_joint" type="floating">\n'
        '    <parent link="fb_world"/>\n'
        f'    <child link="{root}"/>\n'
        "  </joint>\n"
    )
    at = text.rindex("</robot>")
    return text[:at] + extra + text[at:]


def reference(request):
    import pinocchio as pin

    if request.get("floating"):
        model = pin.buildModelFromXML(request["urdf"], pin.JointModelFreeFlyer())
    else:
        model = pin.buildModelFromXML(request["urdf"])
    data = model.createData()
    frames = [model.getFrameId(f) for f in request.get("frames", [])]
    out = {"names": list(model.names)[1:], "aba": [], "crba": [], "rnea": []}
    out.update({"rnea_a": [], "positions": [], "rotations": []})
    for s in request["states"]:
        q, v, tau = (np.array(s[k], dtype=float) for k in ("q", "v", "tau"))
        out["aba"].append(pin.aba(model, data, q, v, tau).tolist())
        m = pin.crba(model, data, q)
        m = np.triu(m) + np.triu(m, 1).T
        out["crba"].append(m.tolist())
        out["rnea"].append(pin.rnea(model, data, q, v, np.zeros(model.nv)).tolist())
        if "a" in s:
            a = np.array(s["a"], dtype=float)
            out["rnea_a"].append(pin.rnea(model, data, q, v, a).tolist())
        pin.framesForwardKinematics(model, data, q)
        out["positions"].append([data.oMf[f].translation.tolist() for f in frames])
        out["rotations"].append([data.oMf[f].rotation.flatten().tolist() for f in frames])
    return out


if __name__ == "__main__":
    if sys.argv[1:2] == ["urdf"] and len(sys.argv) == 3:
        sys.stdout.write(urdf(sys.argv[2]))
    elif sys.argv[1:2] == ["urdf"] and sys.argv[3:] == ["floating"]:
        sys.stdout.write(floating(urdf(sys.argv[2])))
    elif sys.argv[1:] == ["reference"]:
        json.dump(reference(json.load(sys.stdin)), sys.stdout)
    else:
        raise SystemExit(__doc__)
