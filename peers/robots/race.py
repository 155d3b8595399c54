"""The URDF race, as far as it goes (docs/urdf.md): for the Panda (7 DoF,
fingers fixed), the UR5 and generated spatial chains of 3, 5, 7 and 10
links, kanegen's symbolic size (`kanegen emit --system R.urdf --stats`:
operations in the emitted xdot, the solve included, and the generation
times) and Pinocchio's ABA and CRBA timed from Python (ns per call, the
Python call included; best of 5 rounds of 20,000 calls).

    python3 peers/robots/race.py [path/to/kanegen]

Not measured here yet: kanegen's emitted code compiled in release, kanegen
on the tape, Pinocchio in C++ and MuJoCo (see docs/urdf.md).
"""

import json
import pathlib
import subprocess
import sys
import tempfile
import time

import numpy as np
import pinocchio as pin

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "python" / "tests"))
import pinocchio_urdf  # noqa: E402

KANEGEN = sys.argv[1] if len(sys.argv) > 1 else str(ROOT / "target" / "debug" / "kanegen")


def best_ns(f, calls=20000, rounds=5):
    best = float("inf")
    for _ in range(rounds):
        t0 = time.perf_counter_ns()
        for _ in range(calls):
            f()
        best = min(best, (time.perf_counter_ns() - t0) / calls)
    return best


def main():
    rows = []
    with tempfile.TemporaryDirectory() as d:
        for name in ["panda", "ur5", "chain3", "chain5", "chain7", "chain10"]:
            text = pinocchio_urdf.urdf(name)
            path = pathlib.Path(d) / f"{name}.urdf"
            path.write_text(text)
            stats = json.loads(
                subprocess.run(
                    [KANEGEN, "emit", "--system", str(path), "--stats"],
                    check=True,
                    capture_output=True,
                    text=True,
                ).stdout
            )
            model = pin.buildModelFromXML(text)
            data = model.createData()
            rng = np.random.default_rng(1)
            q = rng.uniform(-3, 3, model.nq)
            v = rng.uniform(-2, 2, model.nv)
            tau = rng.uniform(-10, 10, model.nv)
            aba = best_ns(lambda: pin.aba(model, data, q, v, tau))
            crba = best_ns(lambda: pin.crba(model, data, q))
            rows.append((name, model.nv, stats, aba, crba))
    print("| robot | DoF | kanegen xdot ops | derive ms | CSE ms | Pinocchio aba from Python, ns | crba from Python, ns |")
    print("|---|---|---|---|---|---|---|")
    for name, nv, s, aba, crba in rows:
        print(
            f"| {name} | {nv} | {s['ops']} | {s['derive_ms']:.0f} | {s['cse_ms']:.0f} | {aba:.0f} | {crba:.0f} |"
        )


if __name__ == "__main__":
    main()
