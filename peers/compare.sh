#!/usr/bin/env bash
# Compare kanegen against the independent SymPy + gcc baseline (peers/sympy).
#
#   peers/compare.sh            # cargo build --release, kanegen bench --json,
#                               # SymPy bench --json, print a Markdown table
#
# Environment overrides (for testing the script itself):
#   KANEGEN=path   kanegen binary to use (default: target/release/kanegen)
#   SKIP_BUILD=1   do not run cargo build --release
#   PYTHON=python3 interpreter for the SymPy side and the JSON handling
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
PY="${PYTHON:-python3}"
export KANEGEN="${KANEGEN:-$ROOT/target/release/kanegen}"
TMP="$(mktemp -d "${TMPDIR:-/tmp}/kanegen_compare.XXXXXX")"
trap 'rm -rf "$TMP"' EXIT

die() { echo "compare.sh: ERROR: $*" >&2; exit 1; }

if [[ "${SKIP_BUILD:-0}" != 1 ]]; then
  echo "== cargo build --release" >&2
  cargo build --release >&2 || die "cargo build --release failed"
fi
[[ -x "$KANEGEN" ]] || die "kanegen binary not found at $KANEGEN"

echo "== $KANEGEN bench --json" >&2
if ! "$KANEGEN" bench --json >"$TMP/kanegen.json" 2>"$TMP/kanegen.err"; then
  cat "$TMP/kanegen.err" >&2
  die "'kanegen bench --json' is not available yet or failed (see stderr above)"
fi

"$PY" - "$TMP/kanegen.json" <<'EOF' || die "'kanegen bench --json' did not print the expected JSON object"
import json, sys
raw = open(sys.argv[1]).read()
objs = [l for l in raw.splitlines() if l.strip().startswith("{")]
try:
    d = json.loads(raw) if raw.strip().startswith("{") else json.loads(objs[-1])
except Exception as e:
    sys.exit("cannot parse kanegen JSON (%s): %r" % (e, raw[:300]))
need = ["derive_ms", "cse_ms", "emit_ms", "ops", "xdot_ns", "tape_ns", "eq40_ns",
        "simulate_case3_ms", "sweep_1thread_s", "sweep_2thread_s"]
miss = [k for k in need if k not in d]
if miss:
    sys.exit("kanegen JSON lacks keys: %s" % ", ".join(miss))
json.dump(d, open(sys.argv[1], "w"))
EOF

echo "== whole process: $KANEGEN simulate --case 3 --out (every accepted step)" >&2
# the fastest of 20 runs of the command a user runs, process start and the
# CSV writing included
"$PY" - "$KANEGEN" "$TMP" "$TMP/kanegen.json" <<'EOF' || die "timing 'kanegen simulate' failed"
import json, subprocess, sys, time
exe, tmp, path = sys.argv[1], sys.argv[2], sys.argv[3]
best = float("inf")
for _ in range(20):
    t = time.perf_counter()
    subprocess.run([exe, "simulate", "--case", "3", "--out", tmp + "/case3.csv"],
                   check=True, stderr=subprocess.DEVNULL)
    best = min(best, time.perf_counter() - t)
d = json.load(open(path))
d["simulate_process_ms"] = best * 1e3
json.dump(d, open(path, "w"))
EOF

echo "== SymPy bench --json (peers/sympy/top_sympy.py)" >&2
"$PY" peers/sympy/top_sympy.py bench --json >"$TMP/sympy.json" 2>"$TMP/sympy.err" || {
  cat "$TMP/sympy.err" >&2; die "SymPy bench failed"; }
cat "$TMP/sympy.err" >&2

CPU="$(grep -m1 'model name' /proc/cpuinfo 2>/dev/null | sed 's/.*: *//')"
NPROC="$(nproc)"

"$PY" - "$TMP/kanegen.json" "$TMP/sympy.json" "$NPROC" "$CPU" <<'EOF'
import json, sys
k = json.load(open(sys.argv[1]))
s = json.loads([l for l in open(sys.argv[2]).read().splitlines() if l.strip().startswith("{")][-1])
nproc, cpu = sys.argv[3], sys.argv[4]

def f(v, nd=1):
    if v is None:
        return "n/a"
    if isinstance(v, int) or float(v).is_integer() and abs(v) >= 100:
        return "%d" % round(v)
    return ("%%.%df" % nd) % v

def ratio(a, b):
    try:
        return "%.2f" % (float(b) / float(a))
    except (TypeError, ValueError, ZeroDivisionError):
        return "n/a"

rows = [
    ("derivation (ms)", k["derive_ms"], s["derive_ms"], 1),
    ("CSE'd op count", k["ops"], s["cse_ops"], 0),
    ("derivative per call (ns)", k["xdot_ns"], s["c_xdot_ns"], 1),
    ("Case 3 30 s DOP853 rtol 1e-10 (ms)", k["simulate_case3_ms"], s["scipy_case3_s"] * 1e3, 1),
    ("same, whole `kanegen simulate` process writing every step to CSV (ms)",
     k["simulate_process_ms"], s["scipy_case3_s"] * 1e3, 1),
]
print("| | kanegen | SymPy+gcc | ratio (SymPy+gcc / kanegen) |")
print("|---|---:|---:|---:|")
for name, a, b, nd in rows:
    print("| %s | %s | %s | %s |" % (name, f(a, nd), f(b, nd), ratio(a, b)))
print()
print("Machine: %s CPUs (nproc), %s" % (nproc, cpu or "unknown CPU"))
print()
print("Other: kanegen cse_ms=%s emit_ms=%s tape_ns=%s eq40_ns=%s sweep_1thread_s=%s sweep_2thread_s=%s; "
      "SymPy cse_ms=%.1f emit_c_ms=%.1f gcc_ms=%.1f."
      % (k["cse_ms"], k["emit_ms"], k["tape_ns"], k["eq40_ns"], k["sweep_1thread_s"],
         k["sweep_2thread_s"], s["cse_ms"], s["emit_c_ms"], s["gcc_ms"]))
ck = s["check_kanegen_max_rel"]
print("Checks: SymPy C vs lambdify max rel %.3g; kanegen xdot vs SymPy max rel %s (requirement 1e-9)%s."
      % (s["check_lambdify_max_rel"], "not run" if ck is None else "%.3g" % ck,
         "" if ck is None or ck < 1e-9 else " -- FAIL"))
print("Op counts are not strictly comparable: SymPy's is sympy.count_ops of the CSE'd "
      "dependent speeds, 3x3 mass matrix (upper triangle) and forcing, excluding the Cholesky solve.")
EOF
