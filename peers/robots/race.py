"""The URDF race (docs/benchmarks.md, docs/urdf.md): forward dynamics of the
Franka Panda (7 DoF, fingers fixed), the UR5 and generated spatial chains
of 3, 5, 7 and 10 links, every row on this machine in one run:

- kanegen's emitted ``xdot`` compiled in release (``peers/robots/bench``: a
  build script emits the robot with ``Config``, built once per robot), the
  same model on the tape (``TapeSystem``), the emitted exact Jacobian of the
  dynamics and forward differences of the emitted ``xdot``;
- Pinocchio's ABA in C++ (``race.cpp``, compiled here with g++ -O3
  -march=native against the headers of pip ``pin``), its
  ``computeABADerivatives`` and forward differences of ABA;
- Pinocchio's ABA from Python (the call included);
- MuJoCo's ``mj_forward`` in C++ (the URDF converted by MuJoCo's compiler;
  contacts, constraints, limits, damping, springs and friction loss off).

Times are ns per call, best of 7 rounds in each program, and the programs
run ``--rounds`` times alternated (best kept). The accelerations of all
three are compared at the same 64 states. Also: derivation, emission and
compile times of each robot.

    python peers/robots/race.py [--robots panda,ur5,chain3] [--rounds 3] [--json out.json] [--cpp BIN]

Needs pip ``pin``, ``example-robot-data`` and ``mujoco`` (and
``cmeel-eigen`` for Eigen's headers), g++ and cargo.
"""

import argparse
import importlib.metadata
import json
import os
import pathlib
import re
import shutil
import subprocess
import sys
import tempfile
import time

import numpy as np
import pinocchio as pin

ROOT = pathlib.Path(__file__).resolve().parents[2]
HERE = ROOT / "peers" / "robots"
sys.path.insert(0, str(ROOT / "python" / "tests"))
import pinocchio_urdf  # noqa: E402

ROBOTS = ["panda", "ur5", "chain3", "chain5", "chain7", "chain10"]


def prefix(dist, *path):
    return pathlib.Path(importlib.metadata.distribution(dist).locate_file(pathlib.Path(*path)))


def compile_cpp(out):
    """race.cpp against Pinocchio's headers (header templates instantiated
    here) and MuJoCo's library; returns the seconds it took."""
    import mujoco

    mj = pathlib.Path(mujoco.__file__).parent
    lib = sorted(mj.glob("libmujoco.so.*"))[0]
    cmd = [
        "g++", "-O3", "-march=native", "-DNDEBUG", "-std=c++17",
        # what Pinocchio's CMake config sets (a 25-type joint variant)
        "-DBOOST_MPL_LIMIT_LIST_SIZE=30", "-DBOOST_MPL_LIMIT_VECTOR_SIZE=30",
        "-DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS", "-DBOOST_FUSION_INVOKE_MAX_ARITY=12",
        f"-I{prefix('libpinocchio', 'cmeel.prefix', 'include')}",
        f"-I{prefix('cmeel-boost', 'cmeel.prefix', 'include')}",
        f"-I{prefix('cmeel-eigen', 'cmeel.prefix', 'include', 'eigen3')}",
        f"-I{mj / 'include'}",
        str(HERE / "race.cpp"), "-o", str(out), str(lib), f"-Wl,-rpath,{mj}",
    ]
    t = time.perf_counter()
    subprocess.run(cmd, check=True)
    return time.perf_counter() - t


def ident(name):
    return re.sub(r"[^a-z0-9]", "_", name.lower())


def pin_model_text(model):
    """One line per joint for race.cpp: parent, type, axis, placement,
    inertia (the model Pinocchio's URDF parser built)."""
    lines = []
    for i in range(1, model.njoints):
        j = model.joints[i]
        short = j.shortname()
        kind = {
            "JointModelRX": "RX", "JointModelRY": "RY", "JointModelRZ": "RZ",
            "JointModelRevoluteUnaligned": "RU",
            "JointModelPX": "PX", "JointModelPY": "PY", "JointModelPZ": "PZ",
            "JointModelPrismaticUnaligned": "PU",
        }[short]
        axis = j.extract().axis if kind in ("RU", "PU") else np.zeros(3)
        pl = model.jointPlacements[i]
        inert = model.inertias[i]
        nums = [*axis, *pl.rotation.flatten(), *pl.translation, inert.mass, *inert.lever,
                *inert.inertia.flatten()]
        lines.append(f"{model.parents[i]} {kind} " + " ".join(repr(float(x)) for x in nums))
    return "\n".join(lines) + "\n"


def mujoco_xml(text, path):
    """The URDF through MuJoCo's compiler (geometry dropped: the race has no
    contacts), saved as a binary model (MJCF text would round the inertias:
    accelerations then differ by 1e-6); returns its joint names in MuJoCo's
    order."""
    import mujoco

    text = re.sub(r"<(visual|collision)\b.*?</\1>", "", text, flags=re.S)
    text = re.sub(r"(<robot[^>]*>)", r'\1<mujoco><compiler fusestatic="false" '
                  r'discardvisual="true" balanceinertia="false"/></mujoco>', text, count=1)
    m = mujoco.MjModel.from_xml_string(text)
    mujoco.mj_saveModel(m, str(path), None)
    return [m.joint(i).name for i in range(m.njnt)]


def best_ns(f, calls=20000, rounds=5):
    best = float("inf")
    for _ in range(rounds):
        t0 = time.perf_counter_ns()
        for _ in range(calls):
            f()
        best = min(best, (time.perf_counter_ns() - t0) / calls)
    return best


def build_kanegen(urdf, out, target, jacobian_max):
    """The bench binary for one robot; returns (seconds, the build's stderr)."""
    env = dict(os.environ, KANEGEN_RACE_URDF=str(urdf), CARGO_TARGET_DIR=str(target),
               KANEGEN_RACE_JACOBIAN_MAX=str(jacobian_max))
    t = time.perf_counter()
    subprocess.run(
        ["cargo", "build", "--release", "--quiet", "--manifest-path", str(HERE / "bench" / "Cargo.toml")],
        check=True, env=env,
    )
    secs = time.perf_counter() - t
    shutil.copy(target / "release" / "kanegen-robot-race", out)
    return secs


def rel(a, b):
    a, b = np.asarray(a), np.asarray(b)
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--robots", default=",".join(ROBOTS))
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--json")
    ap.add_argument("--cpp", help="race.cpp already compiled by compile_cpp's command (it is slow)")
    ap.add_argument("--jacobian-max", type=int, default=100_000,
                    help="largest Jacobian (operations) emitted")
    ap.add_argument("--target", default=str(ROOT / "target" / "race"))
    args = ap.parse_args()
    target = pathlib.Path(args.target)
    results = []
    with tempfile.TemporaryDirectory() as d:
        d = pathlib.Path(d)
        if args.cpp:
            cpp, cpp_s = pathlib.Path(args.cpp), None
        else:
            cpp = d / "race"
            cpp_s = compile_cpp(cpp)
            print(f"race.cpp compiled in {cpp_s:.1f} s", file=sys.stderr)
        prepared = []
        for name in args.robots.split(","):
            text = pinocchio_urdf.urdf(name)
            urdf = d / f"{name}.urdf"
            urdf.write_text(text)
            exe = d / f"kanegen-{name}"
            build_s = build_kanegen(urdf, exe, target, args.jacobian_max)
            print(f"{name}: kanegen bench built in {build_s:.1f} s", file=sys.stderr)
            model = pin.buildModelFromXML(text)
            (d / f"{name}.pin").write_text(pin_model_text(model))
            mj_names = mujoco_xml(text, d / f"{name}.mjb")
            pin_names = list(model.names)[1:]
            n = model.nv
            rng = np.random.default_rng(28)
            q = rng.uniform(-3, 3, (64, n))
            v = rng.uniform(-2, 2, (64, n))
            tau = rng.uniform(-10, 10, (64, n))
            # the states in each tool's joint order, from Pinocchio's
            ours = None
            prepared.append(dict(name=name, d=d, exe=exe, build_s=build_s, model=model,
                                 q=q, v=v, tau=tau, pin_names=pin_names, mj_names=mj_names,
                                 ours=ours))
        while not cpp.exists():  # a --cpp still being compiled
            time.sleep(5)
        load = [os.getloadavg()]
        rows = {p["name"]: {} for p in prepared}
        for r in range(args.rounds):
            for p in prepared:
                name, n = p["name"], p["model"].nv
                q, v, tau = p["q"], p["v"], p["tau"]
                # kanegen, in its joint order (its JSON names the state)
                probe = json.loads(subprocess.run([p["exe"]], input="", capture_output=True,
                                                  text=True, check=True).stdout) if p["ours"] is None else None
                if probe is not None:
                    p["ours"] = [s[2:] for s in probe["state"][:n]]
                k_of_pin = [p["ours"].index(ident(j)) for j in p["pin_names"]]
                perm = np.argsort(k_of_pin)  # ours[i] = pin[perm[i]]
                lines = "\n".join(" ".join(repr(float(x)) for x in np.concatenate([q[i][perm], v[i][perm], tau[i][perm]]))
                                  for i in range(64))
                k = json.loads(subprocess.run([p["exe"]], input=lines, capture_output=True,
                                              text=True, check=True).stdout)
                pin_states = d / f"{name}.pin.states"
                pin_states.write_text("\n".join(" ".join(repr(float(x)) for x in np.concatenate([q[i], v[i], tau[i]]))
                                                for i in range(64)) + "\n")
                pc = json.loads(subprocess.run([cpp, "pin", d / f"{name}.pin", pin_states],
                                               capture_output=True, text=True, check=True).stdout)
                mperm = [p["pin_names"].index(j) for j in p["mj_names"]]
                mj_states = d / f"{name}.mj.states"
                mj_states.write_text("\n".join(" ".join(repr(float(x)) for x in np.concatenate([q[i][mperm], v[i][mperm], tau[i][mperm]]))
                                               for i in range(64)) + "\n")
                mj = json.loads(subprocess.run([cpp, "mujoco", d / f"{name}.mjb", mj_states],
                                               capture_output=True, text=True, check=True).stdout)
                data = p["model"].createData()
                py_ns = best_ns(lambda: pin.aba(p["model"], data, q[0], v[0], tau[0]))
                # accelerations in Pinocchio's order
                ka = np.array(k["accelerations"])[:, k_of_pin]
                pa = np.array(pc["accelerations"])
                ma = np.empty_like(pa)
                ma[:, mperm] = np.array(mj["accelerations"])
                pya = np.array([pin.aba(p["model"], data, q[i], v[i], tau[i]) for i in range(64)])
                row = rows[name]
                for key, val in [
                    ("emitted_ns", k["emitted_ns"]), ("latency_ns", k.get("latency_ns")), ("tape_ns", k["tape_ns"]),
                    ("jacobian_ns", k["jacobian_ns"]), ("fd_jacobian_ns", k["fd_jacobian_ns"]),
                    ("aba_ns", pc["aba_ns"]), ("aba_derivatives_ns", pc["aba_derivatives_ns"]),
                    ("fd_aba_jacobian_ns", pc["fd_aba_jacobian_ns"]),
                    ("mj_forward_ns", mj["mj_forward_ns"]), ("aba_python_ns", py_ns),
                ]:
                    if val is not None:
                        row[key] = min(row.get(key, float("inf")), val)
                row.update(dof=n, build_s=p["build_s"], derive_ms=float(k["derive_ms"]),
                           emit_ms=float(k["emit_ms"]), rs_bytes=int(k["rs_bytes"]),
                           ops=int(k["ops"]), cse_ms=float(k["cse_ms"]),
                           jacobian_ms=float(k["jacobian_ms"]),
                           jacobian_vs_central_differences=k["jacobian_vs_central_differences"],
                           tape_vs_emitted=k["tape_vs_emitted"],
                           kanegen_vs_pinocchio=rel(ka, pa), mujoco_vs_pinocchio=rel(ma, pa),
                           pinocchio_cpp_vs_python=rel(pa, pya))
            load.append(os.getloadavg())
        results = dict(rows=rows, load=load, rounds=args.rounds, cpp_compile_s=cpp_s,
                       cpu=subprocess.run(["sh", "-c", "grep -m1 'model name' /proc/cpuinfo"],
                                          capture_output=True, text=True).stdout.strip())
    if args.json:
        pathlib.Path(args.json).write_text(json.dumps(results, indent=1))
    f = lambda x: "-" if x is None else f"{x:,.0f}"  # noqa: E731
    print(f"load averages (1, 5, 15 min) during the run: {results['load']}")
    print("| robot | DoF | kanegen emitted | kanegen tape | Pinocchio ABA C++ | MuJoCo mj_forward | Pinocchio ABA Python | emitted vs best C++ |")
    print("|---|---|---|---|---|---|---|---|")
    for name, r in rows.items():
        best = min(r["aba_ns"], r["mj_forward_ns"])
        print(f"| {name} | {r['dof']} | {f(r['emitted_ns'])} | {f(r['tape_ns'])} | {f(r['aba_ns'])} | "
              f"{f(r['mj_forward_ns'])} | {f(r['aba_python_ns'])} | {best / r['emitted_ns']:.2f}x |")
    print()
    print("| robot | kanegen Jacobian (exact) | FD of kanegen xdot | Pinocchio computeABADerivatives | FD of Pinocchio ABA |")
    print("|---|---|---|---|---|")
    for name, r in rows.items():
        print(f"| {name} | {f(r.get('jacobian_ns'))} | {f(r['fd_jacobian_ns'])} | {f(r['aba_derivatives_ns'])} | {f(r['fd_aba_jacobian_ns'])} |")
    print()
    print("| robot | ops in xdot | derive ms | emit ms (CSE, Jacobian) | generated .rs KB | cargo build s (build script + rustc) | accelerations vs Pinocchio: kanegen | MuJoCo | Jacobian vs central differences |")
    print("|---|---|---|---|---|---|---|---|---|")
    for name, r in rows.items():
        print(f"| {name} | {r['ops']:,} | {r['derive_ms']:.0f} | {r['emit_ms']:.0f} ({r['cse_ms']:.0f}, {r['jacobian_ms']:.0f}) | {r['rs_bytes'] / 1024:.0f} | {r['build_s']:.1f} | "
              f"{r['kanegen_vs_pinocchio']:.1e} | {r['mujoco_vs_pinocchio']:.1e} | {r['jacobian_vs_central_differences']} |")


if __name__ == "__main__":
    main()
