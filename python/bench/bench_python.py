"""The Python binding's cost, measured in one run:

1. Case 3 (30 s, DOP853 rtol = atol = 1e-10, every accepted step kept) from
   Python, `System("top").simulate(...)`, against the same run in-process in
   Rust (`examples/case3_once`, which also keeps every row) and against the
   whole `kanegen simulate --case 3 --out f.csv` process.
2. xdot of the top on the bowl over 10,000 states: `System.xdot` on a
   (10000, 8) array against SymPy's lambdify (peers/sympy/top_sympy.py, one
   call per state, as a SymPy user runs it).

    python python/bench/bench_python.py [--json]

Needs the package installed (`pip install ./python`), release builds of
`kanegen` and `examples/case3_once` (`cargo build --release --bin kanegen
--example case3_once`) and, for 2., SymPy (peers/sympy/requirements.txt).
"""

import json
import pathlib
import subprocess
import sys
import tempfile
import time

import numpy as np

import kanegen

ROOT = pathlib.Path(__file__).resolve().parents[2]
CASE3 = [1.5, 0.0, 0.05, 0.0, 0.0, 0.0, 0.0, 314.0]


def best(f, n):
    t = float("inf")
    for _ in range(n):
        t0 = time.perf_counter()
        f()
        t = min(t, time.perf_counter() - t0)
    return t


def main():
    top = kanegen.System("top")
    res = {}
    run = top.simulate(CASE3, 30.0)
    res["rows"] = len(run.t)
    res["python_simulate_ms"] = best(lambda: top.simulate(CASE3, 30.0), 20) * 1e3
    out = subprocess.run([str(ROOT / "target/release/examples/case3_once"), "20"],
                         capture_output=True, text=True, check=True).stdout
    res["rust_in_process_ms"] = float(out.split()[1])
    with tempfile.TemporaryDirectory() as d:
        exe = str(ROOT / "target/release/kanegen")
        res["cli_process_ms"] = best(lambda: subprocess.run(
            [exe, "simulate", "--case", "3", "--out", d + "/f.csv"], check=True,
            stderr=subprocess.DEVNULL), 20) * 1e3
    res["python_overhead_pct"] = 100 * (res["python_simulate_ms"] / res["rust_in_process_ms"] - 1)

    rng = np.random.default_rng(1)
    xs = np.array(CASE3) + rng.normal(scale=[0.3, 0.3, 0.05, 0.05, 1, 0.5, 0.5, 10], size=(10_000, 8))
    res["kanegen_xdot_10k_ms"] = best(lambda: top.xdot(xs), 10) * 1e3
    sys.path.insert(0, str(ROOT / "peers/sympy"))
    try:
        import top_sympy

        t0 = time.perf_counter()
        md = top_sympy.derive(top_sympy.surface_expr("bowl"))
        f = top_sympy.lambdify_xdot(md)
        res["sympy_derive_lambdify_s"] = time.perf_counter() - t0
        ref = np.array([f(x) for x in xs[:100]])
        res["max_rel_diff_vs_sympy"] = float(np.max(np.abs(top.xdot(xs[:100]) - ref) / (np.abs(ref) + 1e-12)))
        res["sympy_lambdify_xdot_10k_ms"] = best(lambda: [f(x) for x in xs], 2) * 1e3
        res["xdot_speedup"] = res["sympy_lambdify_xdot_10k_ms"] / res["kanegen_xdot_10k_ms"]
    except ImportError as e:
        res["sympy"] = "not run: %s" % e
    if "--json" in sys.argv:
        print(json.dumps(res))
        return
    print("| | ms |")
    print("|---|---:|")
    print("| Case 3 from Python, `System.simulate` (%d rows) | %.2f |" % (res["rows"], res["python_simulate_ms"]))
    print("| the same in-process in Rust (`examples/case3_once`) | %.2f |" % res["rust_in_process_ms"])
    print("| the whole `kanegen simulate --case 3 --out f.csv` process | %.2f |" % res["cli_process_ms"])
    print("| xdot, 10,000 states, `System.xdot` | %.2f |" % res["kanegen_xdot_10k_ms"])
    if "sympy_lambdify_xdot_10k_ms" in res:
        print("| xdot, 10,000 states, SymPy lambdify (one call a state) | %.1f |" % res["sympy_lambdify_xdot_10k_ms"])
    print()
    print("binding overhead on Case 3: %+.1f%%; xdot %.0fx faster than lambdify; max rel diff %.1e"
          % (res["python_overhead_pct"], res.get("xdot_speedup", float("nan")), res.get("max_rel_diff_vs_sympy", float("nan"))))


if __name__ == "__main__":
    main()
