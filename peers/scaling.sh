#!/usr/bin/env bash
# How cost grows: kanegen against SymPy's KanesMethod on PyDy's n-link
# pendulum on a cart, N = 1, 2, 4, 8, 12, 16, 20, in one run.
#
#   peers/scaling.sh            # build, kanegen (examples/scaling.rs --json),
#                               # SymPy (peers/sympy/pendulum_sympy.py bench
#                               # --json), merged JSON + Markdown table, plot
#
# Outputs (override with the environment):
#   OUT_JSON=target/scaling/scaling.json   kanegen, SymPy and the exponents
#   OUT_MD=target/scaling/scaling.md       the Markdown table
#   PLOT=docs/img/scaling                  PLOT.png and PLOT.svg
# Other overrides:
#   NS=1,2,4,8,12,16,20   the N
#   REPEAT=3              SymPy repetitions per N (minimum taken)
#   MIN_REPS=10 MIN_SECS=1.0   kanegen: at least this many repetitions and
#                              seconds of repetitions per N (minimum taken)
#   FIT_FROM=4            exponents fitted over N >= FIT_FROM
#   SKIP_BUILD=1          do not run cargo build --release --example scaling
#   PYTHON=python3        interpreter for the SymPy side and the JSON handling
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
PY="${PYTHON:-python3}"
NS="${NS:-1,2,4,8,12,16,20}"
REPEAT="${REPEAT:-3}"
MIN_REPS="${MIN_REPS:-10}"
MIN_SECS="${MIN_SECS:-1.0}"
FIT_FROM="${FIT_FROM:-4}"
OUT_JSON="${OUT_JSON:-target/scaling/scaling.json}"
OUT_MD="${OUT_MD:-target/scaling/scaling.md}"
PLOT="${PLOT:-docs/img/scaling}"
EXAMPLE="$ROOT/target/release/examples/scaling"
TMP="$(mktemp -d "${TMPDIR:-/tmp}/kanegen_scaling.XXXXXX")"
trap 'rm -rf "$TMP"' EXIT
mkdir -p "$(dirname "$OUT_JSON")" "$(dirname "$OUT_MD")" "$(dirname "$PLOT")"

die() { echo "scaling.sh: ERROR: $*" >&2; exit 1; }

if [[ "${SKIP_BUILD:-0}" != 1 ]]; then
  echo "== cargo build --release --example scaling" >&2
  cargo build --release --example scaling --bin kanegen >&2 || die "cargo build --release --example scaling --bin kanegen failed"
fi
[[ -x "$EXAMPLE" ]] || die "example binary not found at $EXAMPLE"

echo "== kanegen: examples/scaling --json --n $NS" >&2
"$EXAMPLE" --json --n "$NS" --min-reps "$MIN_REPS" --min-secs "$MIN_SECS" >"$TMP/kanegen.json" \
  || die "kanegen measurement failed"

# As a user meets it: the first call in a fresh process, `kanegen emit
# --system pendulum:N --stats` (its own derive, CSE, emit and Jacobian
# timings), FRESH times per N, the median taken.
FRESH="${FRESH:-5}"
echo "== kanegen: emit --system pendulum:N --stats, $FRESH fresh processes per N" >&2
"$PY" - "$ROOT/target/release/kanegen" "$NS" "$FRESH" >"$TMP/fresh.json" <<'EOF'
import json, subprocess, sys, statistics
exe, ns, reps = sys.argv[1], [int(n) for n in sys.argv[2].split(",")], int(sys.argv[3])
rows = {}
for n in ns:
    runs = [json.loads(subprocess.run([exe, "emit", "--system", "pendulum:%d" % n, "--stats"],
                                      check=True, capture_output=True, text=True).stdout)
            for _ in range(reps)]
    eq = [r["derive_ms"] + r["cse_ms"] + r["emit_ms"] for r in runs]
    rows[n] = dict(equations_ms=statistics.median(eq),
                   jacobian_ms=statistics.median([r["jacobian_ms"] for r in runs]))
json.dump(rows, sys.stdout)
EOF

echo "== SymPy: peers/sympy/pendulum_sympy.py bench --json --n $NS --repeat $REPEAT" >&2
"$PY" peers/sympy/pendulum_sympy.py bench --json --n "$NS" --repeat "$REPEAT" --no-ref-ops \
  >"$TMP/sympy.json" || die "SymPy bench failed"

echo "== plot: $PLOT.png, $PLOT.svg" >&2
"$EXAMPLE" --plot "$PLOT.png" --plot "$PLOT.svg" --kanegen "$TMP/kanegen.json" \
  --sympy "$TMP/sympy.json" --fit-from "$FIT_FROM" >"$TMP/fit.json" || die "plotting failed"

CPU="$(grep -m1 'model name' /proc/cpuinfo 2>/dev/null | sed 's/.*: *//')"
"$PY" - "$TMP/kanegen.json" "$TMP/sympy.json" "$TMP/fit.json" "$TMP/fresh.json" "$OUT_JSON" "$(nproc)" "$CPU" \
  "$(date -u '+%Y-%m-%d %H:%M UTC')" "$(git rev-parse --short HEAD 2>/dev/null || echo unknown)" \
  >"$OUT_MD" <<'EOF'
import json, sys
def last_obj(p):
    return json.loads([l for l in open(p).read().splitlines() if l.strip().startswith("{")][-1])
k, s, fit = (last_obj(p) for p in sys.argv[1:4])
fresh = {int(n): v for n, v in json.load(open(sys.argv[4])).items()}
out, nproc, cpu, date, rev = sys.argv[5:10]
sy = {n: i for i, n in enumerate(s["n"])}

def ldlt_ops(n):
    """Ops of emit's unrolled LDL^T solve of a dense n x n system (pivots, reciprocals,
    e and l, the NaN guard, forward and back substitution); checked against
    count_ops of emit::solve_fn for n = 2, 4, 6, 8, 12, 16, 21."""
    return (sum(2 * j for j in range(n)) + (n - 1) + sum((n - 1 - j) * (2 * j + 1) for j in range(n))
            + (n + 2) + sum(2 * i for i in range(n)) + n + sum(2 * (n - 1 - i) for i in range(n)))
rows = []
for r in k["rows"]:
    i = sy.get(r["n"])
    sd = s["derive_s"][i] if i is not None else None
    rows.append(dict(r, solve_ops=ldlt_ops(r["speeds"]), ops_without_solve=r["ops"] - ldlt_ops(r["speeds"]),
                     sympy_derive_s=sd,
                     sympy_cse_s=s["cse_s"][i] if i is not None else None,
                     sympy_cse_ops=s["cse_ops"][i] if i is not None else None,
                     ratio_sympy_derive_over_kanegen_total=(sd * 1e3 / r["total_ms"]) if sd else None,
                     ratio_sympy_derive_over_kanegen_equations=(sd * 1e3 / r["equations_ms"]) if sd else None,
                     fresh_equations_ms=fresh.get(r["n"], {}).get("equations_ms"),
                     fresh_jacobian_ms=fresh.get(r["n"], {}).get("jacobian_ms"),
                     ratio_sympy_derive_over_fresh_equations=(sd * 1e3 / fresh[r["n"]]["equations_ms"])
                     if sd and r["n"] in fresh else None))
merged = dict(date=date, revision=rev, nproc=int(nproc), cpu=cpu, rows=rows,
              exponents=fit["exponents"], fit_from=fit["fit_from"],
              kanegen=k, sympy=s)
json.dump(merged, open(out, "w"), indent=1)

def f(v, nd):
    return "n/a" if v is None else ("%%.%df" % nd) % v
print("| N | speeds | kanegen derive ms | kanegen CSE ms | kanegen emit ms | kanegen equations ms "
      "(derive + CSE + emit) | kanegen Jacobian ms | kanegen file-text ms "
      "| kanegen total ms | kanegen xdot ops (solve incl.) | of which solve | SymPy derive s | SymPy CSE s "
      "| SymPy cse ops (M, f; no solve) | SymPy derive / kanegen equations | SymPy derive / kanegen total "
      "| fresh process: equations ms | fresh process: Jacobian ms | SymPy derive / fresh equations |")
print("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
for r in rows:
    print("| %d | %d | %s | %s | %s | %s | %s | %s | %s | %d | %d | %s | %s | %s | %s | %s | %s | %s | %s |" % (
        r["n"], r["speeds"], f(r["derive_ms"], 3), f(r["cse_ms"], 3), f(r["emit_ms"], 3),
        f(r["equations_ms"], 3), f(r["jacobian_ms"], 3),
        f(r["pretty_ms"], 3), f(r["total_ms"], 3), r["ops"], r["solve_ops"], f(r["sympy_derive_s"], 3),
        f(r["sympy_cse_s"], 3), "n/a" if r["sympy_cse_ops"] is None else "%d" % r["sympy_cse_ops"],
        f(r["ratio_sympy_derive_over_kanegen_equations"], 0),
        f(r["ratio_sympy_derive_over_kanegen_total"], 0),
        f(r["fresh_equations_ms"], 2), f(r["fresh_jacobian_ms"], 2),
        f(r["ratio_sympy_derive_over_fresh_equations"], 0)))
e = fit["exponents"]

def slope(pts, x_min):
    import math
    pts = [(math.log(x), math.log(y)) for x, y in pts if x >= x_min and x > 0 and y > 0]
    if len(pts) < 2:
        return None
    mx = sum(p[0] for p in pts) / len(pts); my = sum(p[1] for p in pts) / len(pts)
    sxx = sum((p[0] - mx) ** 2 for p in pts)
    return sum((p[0] - mx) * (p[1] - my) for p in pts) / sxx if sxx > 0 else None
e["kanegen_ops_without_solve"] = slope([(r["n"], r["ops_without_solve"]) for r in rows], fit["fit_from"])
merged["exponents"] = e
json.dump(merged, open(out, "w"), indent=1)
print()
print("Fitted exponents (least squares of log y on log N, N >= %g):" % fit["fit_from"])
print()
print("| quantity | exponent |")
print("|---|---:|")
for key, name in [("kanegen_derive_ms", "kanegen derive"), ("kanegen_cse_ms", "kanegen CSE"),
                  ("kanegen_emit_ms", "kanegen emit (text + op count)"),
                  ("kanegen_equations_ms", "kanegen equations (derive + CSE + emit)"),
                  ("kanegen_jacobian_ms", "kanegen Jacobian"),
                  ("kanegen_pretty_ms", "kanegen file text"),
                  ("kanegen_total_ms", "kanegen total"), ("kanegen_ops", "kanegen xdot ops"),
                  ("kanegen_ops_without_solve", "kanegen xdot ops minus the solve"),
                  ("sympy_derive_s", "SymPy derive"), ("sympy_cse_s", "SymPy CSE"),
                  ("sympy_cse_ops", "SymPy cse ops")]:
    print("| %s | %s |" % (name, f(e.get(key), 2)))
print()
print("Machine: %s CPUs (nproc), %s; %s; revision %s; SymPy %s, Python %s; kanegen best of >= %d "
      "repetitions and >= %g s per N, SymPy best of %d." % (
          nproc, cpu or "unknown CPU", date, rev, s.get("sympy"), s.get("python"),
          k["min_reps"], k["min_secs"], s.get("repeat", 1)))
EOF
echo "== wrote $OUT_JSON, $OUT_MD, $PLOT.png, $PLOT.svg" >&2
cat "$OUT_MD"
