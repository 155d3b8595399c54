#!/usr/bin/env python3
"""heyoka (Taylor's method, LLVM) as a peer integrator for Case 3 of Table 2.

The equations of motion come from peers/sympy/top_sympy.py (an independent
SymPy KanesMethod derivation; imported, not copied): the reduced symmetric
3x3 system M(q,u) [u3',u4',u5'] = f plus the dependent speeds u1, u2. They are
converted with heyoka.from_sympy and the 3x3 system is solved inside heyoka's
expression system (LDL^T, see ldlt_solve), so heyoka integrates
    q1' = u1, q2' = u2, q3' = u3, q4' = u4, q5' = u5, [u3', u4', u5'] = M^-1 f.

Steps (see README.md):
  1. check the heyoka right-hand side against top_sympy's lambdify xdot and,
     if built, `kanegen xdot --surface bowl` (must agree to 1e-10 relative);
  2. reference final state at t = 30 s: heyoka in long double at tol 1e-18,
     checked against the same at tol 1e-17 and against
     `kanegen simulate --case 3 --at 30 --rtol 1e-15 --atol 1e-15`;
  3. kanegen at rtol = atol = 1e-10, 1e-12, 1e-15: final-state error;
  4. heyoka: one tolerance per order, JIT compile (timed) and final-state
     error; then timing in rounds (one run of every heyoka integrator's
     propagate_until(30) and every kanegen process per round, fastest per
     row), kanegen in-process from `kanegen bench` before and after;
  5. scipy DOP853 on SymPy's C (gcc) at 1e-10 and 1e-12;
  then print a Markdown table (or one JSON object with --json).

Final-state error: err = max_i |x_i - ref_i| / max(1, |ref_i|) over the 8
state components (cm, rad, rad/s), i.e. the mixed absolute/relative measure
that rtol = atol asks for.
"""

import argparse
import ctypes
import json
import os
import platform
import re
import subprocess
import sys
import tempfile
import time

import numpy as np
import sympy as sp

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.abspath(os.path.join(HERE, "..", ".."))
sys.path.insert(0, os.path.join(REPO, "bench", "sympy"))
import top_sympy as ts  # noqa: E402

import heyoka as hy  # noqa: E402

T_END = 30.0
X0 = ts.CASE3.copy()  # q1..q5, u3, u4, u5 = 1.5, 0, 0.05, 0, 0, 0, 0, 314


def log(*a):
    print(*a, file=sys.stderr, flush=True)


# ---------------------------------------------------------------------------
# Model: SymPy -> heyoka
# ---------------------------------------------------------------------------
def ldlt_solve(m, f):
    """Solve the symmetric 3x3 system M a = f written as heyoka expressions.

    m = (m00, m01, m02, m11, m12, m22) (upper triangle), f = (f0, f1, f2).

    Why LDL^T: M is the reduced Kane mass matrix, symmetric positive definite,
    so a factorisation without pivoting is stable. In Taylor's method every
    product or quotient of two time-dependent series costs a convolution
    (O(order)) at every order, so what counts is the number of non-linear
    operations. Cholesky needs 3 square roots on top of the divisions; LDL^T
    needs none: 6 divisions and 10 products here. Cramer's rule (adjugate of
    the symmetric matrix) needs 24 products and 3 divisions. heyoka's
    decomposition merges identical sub-expressions, so nothing below is
    evaluated twice.
    """
    m00, m01, m02, m11, m12, m22 = m
    f0, f1, f2 = f
    d0 = m00
    l10 = m01 / d0
    l20 = m02 / d0
    d1 = m11 - l10 * m01              # m11 - l10^2 d0
    e12 = m12 - l20 * m01             # m12 - l20 l10 d0
    l21 = e12 / d1
    d2 = m22 - l20 * m02 - l21 * e12  # m22 - l20^2 d0 - l21^2 d1
    # L z = f, D w = z, L^T a = w
    z1 = f1 - l10 * f0
    z2 = f2 - l20 * f0 - l21 * z1
    a2 = z2 / d2
    a1 = z1 / d1 - l21 * a2
    a0 = f0 / d0 - l10 * a1 - l20 * a2
    return a0, a1, a2


def build_model(surface="bowl", numeric_pars=False):
    """Returns (state variables, right-hand sides, timings) for heyoka.

    Parameters m, g, r1, r2, I1, I3 become hy.par[0..5] (values ts.PVEC), so
    the compiled integrator, like kanegen's, takes them at run time; tau = 0
    (unpowered Case 3). numeric_pars: the numbers instead (for comparison).
    """
    t0 = time.perf_counter()
    md = ts.derive(ts.surface_expr(surface))
    t1 = time.perf_counter()
    qS, uS, sub = ts.plain_symbols(md)
    udep = [ts.to_plain(e, sub).xreplace({md.tau: 0}) for e in md.udep]
    dep_sub = {uS[0]: udep[0], uS[1]: udep[1]}
    Mr = ts.to_plain(md.Mr, sub).xreplace({md.tau: 0}).xreplace(dep_sub)
    fr = ts.to_plain(md.fr_red, sub).xreplace({md.tau: 0}).xreplace(dep_sub)
    ts.check_no_derivatives(udep + list(Mr) + list(fr))
    mlist = [Mr[0, 0], Mr[0, 1], Mr[0, 2], Mr[1, 1], Mr[1, 2], Mr[2, 2]]
    outs = udep + mlist + list(fr)

    # heyoka variables in kanegen's state order x = (q1..q5, u3, u4, u5)
    names = ["q1", "q2", "q3", "q4", "q5", "u3", "u4", "u5"]
    hv = hy.make_vars(*names)
    smap = {s: v for s, v in zip(list(qS) + list(uS[2:]), hv)}
    for i, p in enumerate(md.par):
        smap[p] = hy.expression(float(ts.PVEC[i])) if numeric_pars else hy.par[i]
    # SymPy's CSE first, then convert replacement by replacement: every
    # replacement symbol maps to its heyoka expression, so shared
    # sub-expressions stay shared (and from_sympy never sees the whole tree)
    repl, red = sp.cse(outs, symbols=sp.numbered_symbols("t"), optimizations=None)
    t2 = time.perf_counter()
    for s, e in repl:
        smap[s] = hy.from_sympy(e, s_dict=smap)
    hred = [hy.from_sympy(e, s_dict=smap) for e in red]
    t3 = time.perf_counter()
    u1, u2 = hred[0], hred[1]
    a0, a1, a2 = ldlt_solve(hred[2:8], hred[8:11])
    rhs = [u1, u2, hv[5], hv[6], hv[7], a0, a1, a2]
    info = dict(derive_ms=(t1 - t0) * 1e3, subs_cse_ms=(t2 - t1) * 1e3,
                from_sympy_ms=(t3 - t2) * 1e3, cse_replacements=len(repl))
    # symmetry of the reduced mass matrix, which LDL^T relies on (same check
    # as top_sympy's bench): lambdified lower minus upper triangle
    args = list(qS) + list(uS[2:]) + list(md.par)
    fsym = sp.lambdify(args, [Mr[1, 0] - Mr[0, 1], Mr[2, 0] - Mr[0, 2], Mr[2, 1] - Mr[1, 2],
                              Mr[0, 1], Mr[0, 2], Mr[1, 2]], modules="numpy", cse=True)
    return md, hv, rhs, info, fsym


# ---------------------------------------------------------------------------
# Helpers
# ---------------------------------------------------------------------------
STATE_NAMES = ["q1", "q2", "q3", "q4", "q5", "u3", "u4", "u5"]


def err_vec(x, ref):
    x = np.asarray(x, dtype=float)
    ref = np.asarray(ref, dtype=float)
    return np.abs(x - ref) / np.maximum(1.0, np.abs(ref))


def final_err(x, ref):
    return float(np.max(err_vec(x, ref)))


def worst(x, ref):
    """Name of the state component with the largest error."""
    return STATE_NAMES[int(np.argmax(err_vec(x, ref)))]


def kanegen_exe(path=None):
    exe = path or os.environ.get("KANEGEN") or os.path.join(REPO, "target", "release", "kanegen")
    return exe if (os.path.isfile(exe) and os.access(exe, os.X_OK)) else None


def kanegen_final(exe, tol):
    """`kanegen simulate --case 3 --at 30 --rtol tol --atol tol` -> final state (8)."""
    p = subprocess.run([exe, "simulate", "--case", "3", "--at", "%g" % T_END,
                        "--rtol", "%g" % tol, "--atol", "%g" % tol],
                       capture_output=True, text=True, check=True)
    rows = [l for l in p.stdout.splitlines() if l.strip() and not l.startswith("#")]
    hdr = [h.strip() for h in rows[0].split(",")]
    vals = [float(v) for v in rows[-1].split(",")]
    row = dict(zip(hdr, vals))
    if abs(row["t"] - T_END) > 1e-12:
        raise RuntimeError("kanegen last row is at t = %r" % row["t"])
    keys = ["q1", "q2", "q3", "q4", "q5", "u3", "u4", "u5"]
    missing = [k for k in keys if k not in row]
    if missing:
        raise RuntimeError("kanegen output lacks columns %s (header %s)" % (missing, hdr))
    m = re.search(r"(\d+) steps \((\d+) rejected\), (\d+) evaluations", p.stderr)
    stats = dict(steps=int(m.group(1)), rejected=int(m.group(2)), evaluations=int(m.group(3))) \
        if m else {}
    return np.array([row[k] for k in keys]), stats


def time_process(cmd, n):
    best = float("inf")
    for _ in range(n):
        t = time.perf_counter()
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        best = min(best, time.perf_counter() - t)
    return best


WITH_PARS = True  # False with --numeric-pars


def make_ta(hv, rhs, tol, fp_type=float, compact_mode=False):
    # an honest compile time: nothing from heyoka's in-memory cache (the
    # on-disk cache is switched off in main unless --cache)
    hy.llvm_state.clear_memcache()
    x0 = X0.astype(fp_type)
    pars = ts.PVEC.astype(fp_type) if WITH_PARS else np.zeros(0, dtype=fp_type)
    t = time.perf_counter()
    ta = hy.taylor_adaptive(list(zip(hv, rhs)), x0, tol=fp_type(tol), pars=pars,
                            fp_type=fp_type, compact_mode=compact_mode)
    return ta, time.perf_counter() - t


def run_ta(ta, fp_type=float):
    ta.state[:] = X0.astype(fp_type)
    ta.time = fp_type(0.0)
    t = time.perf_counter()
    res = ta.propagate_until(fp_type(T_END))
    el = time.perf_counter() - t
    if res[0] != hy.taylor_outcome.time_limit:
        raise RuntimeError("heyoka stopped early: %s" % (res[0],))
    return el, int(res[3]), ta.state.copy()


# ---------------------------------------------------------------------------
def main():
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--json", action="store_true", help="print one JSON object instead of the table")
    ap.add_argument("--json-out", default=None, help="also write the JSON object to this file")
    ap.add_argument("--runs", type=int, default=20, help="timing rounds (fastest per row reported)")
    ap.add_argument("--tols", default="1e-10,3e-11,1e-12,3e-13,3e-14,1e-14,1e-15,1e-16,1e-17",
                    help="heyoka tolerances to scan (double precision)")
    ap.add_argument("--ref-tol", type=float, default=1e-18, help="heyoka long-double reference tol")
    ap.add_argument("--scan-mode", choices=["default", "compact"], default="default",
                    help="heyoka compile mode of the scan: default (unrolled, fast to run, 5-30 s "
                         "to compile each) or compact (about 1 s to compile, slower to run)")
    ap.add_argument("--kanegen", default=None, help="kanegen binary (default target/release/kanegen)")
    ap.add_argument("--no-scipy", action="store_true", help="skip scipy DOP853 on SymPy's C")
    ap.add_argument("--check-only", action="store_true", help="only the right-hand-side check")
    ap.add_argument("--cache", action="store_true",
                    help="keep heyoka's on-disk cache of compiled code on (compile times then "
                         "measure cache hits)")
    ap.add_argument("--numeric-pars", action="store_true",
                    help="m, g, r1, r2, I1, I3 as numbers in the expressions instead of hy.par")
    args = ap.parse_args()
    global WITH_PARS
    WITH_PARS = not args.numeric_pars
    if not args.cache:
        hy.llvm_state.set_diskcache_enabled(False)
    res = dict(heyoka_version=hy.__version__, sympy_version=sp.__version__,
               python=platform.python_version(), cpus=os.cpu_count(),
               scan_mode=args.scan_mode, runs=args.runs, numeric_pars=args.numeric_pars,
               heyoka_diskcache=bool(hy.llvm_state.get_diskcache_enabled()))

    # ---- 1. model and right-hand-side check ---------------------------------
    md, hv, rhs, info, fsym = build_model("bowl", numeric_pars=args.numeric_pars)
    res.update(info)
    log("SymPy derive %.0f ms, substitution + cse %.0f ms (%d replacements), from_sympy %.0f ms"
        % (info["derive_ms"], info["subs_cse_ms"], info["cse_replacements"], info["from_sympy_ms"]))
    states = np.vstack([ts.SAMPLE_STATES, ts.random_states(20, seed=7), X0])
    asym = 0.0
    for s in states:
        d = np.array(fsym(*s, *ts.PVEC), dtype=float)
        asym = max(asym, float(np.max(np.abs(d[:3]) / np.maximum(np.abs(d[3:]), 1e-300))))
    if asym > 1e-10:
        sys.exit("reduced mass matrix not symmetric (%.3g); LDL^T not applicable" % asym)
    t = time.perf_counter()
    cf = hy.cfunc(rhs, vars=hv)
    npar = ts.PVEC if WITH_PARS else np.zeros(0)
    res["cfunc_compile_s"] = time.perf_counter() - t
    H = np.array([cf(s, pars=npar) if len(npar) else cf(s) for s in states])
    fl = ts.lambdify_xdot(md)
    L = np.array([fl(s) for s in states])
    res["check_lambdify_max_rel"] = ts.rel_diff(H, L)
    log("check heyoka cfunc vs top_sympy lambdify (%d states): max rel diff %.3g"
        % (len(states), res["check_lambdify_max_rel"]))
    if not res["check_lambdify_max_rel"] < 1e-10:
        sys.exit("heyoka right-hand side disagrees with top_sympy's lambdify xdot")
    exe = kanegen_exe(args.kanegen)
    old = os.environ.get("KANEGEN")
    if exe:
        os.environ["KANEGEN"] = exe
    K, note = ts.run_kanegen(states)
    if old is None:
        os.environ.pop("KANEGEN", None)
    if K is None:
        log("NOTE: " + note)
        res["check_kanegen_max_rel"] = None
    else:
        res["check_kanegen_max_rel"] = ts.rel_diff(H, K)
        log("check heyoka cfunc vs kanegen xdot --surface bowl (%d states): max rel diff %.3g"
            % (len(states), res["check_kanegen_max_rel"]))
        if not res["check_kanegen_max_rel"] < 1e-10:
            sys.exit("heyoka right-hand side disagrees with kanegen's")
    if args.check_only:
        print(json.dumps(res) if args.json else "\n".join("%s: %s" % kv for kv in res.items()))
        return

    # ---- 2. reference -------------------------------------------------------
    ld = np.longdouble
    # compact mode: the unrolled long-double code takes minutes to compile
    ta_ref, c_ref = make_ta(hv, rhs, args.ref_tol, fp_type=ld, compact_mode=True)
    el, nst, xref_ld = run_ta(ta_ref, ld)
    ref = np.array(xref_ld, dtype=float)
    res.update(ref_tol=args.ref_tol, ref_compile_s=c_ref, ref_run_s=el, ref_steps=nst,
               ref_order=int(ta_ref.order), ref_state=ref.tolist(),
               longdouble_eps=float(np.finfo(ld).eps))
    log("reference: heyoka long double (eps %.3g) tol %g, order %d: compile %.1f s, %d steps, %.2f s"
        % (np.finfo(ld).eps, args.ref_tol, ta_ref.order, c_ref, nst, el))
    log("  x(30) = %s" % ts.fmt(ref))
    # the reference's own error, estimated from a looser long-double run
    ta2, _ = make_ta(hv, rhs, args.ref_tol * 10, fp_type=ld, compact_mode=True)
    _, _, x2 = run_ta(ta2, ld)
    res["ref_vs_ref_tol_x10"] = final_err(np.array(x2, dtype=float), ref)
    log("  long double at tol %g vs reference: err %.3g" % (args.ref_tol * 10, res["ref_vs_ref_tol_x10"]))
    if exe:
        k15, _ = kanegen_final(exe, 1e-15)
        res["ref_vs_kanegen_1e-15"] = final_err(k15, ref)
        log("  kanegen DOP853 1e-15 vs reference: err %.3g" % res["ref_vs_kanegen_1e-15"])

    # ---- 3. kanegen: errors ---------------------------------------------------
    def kanegen_bench_ms():
        p = subprocess.run([exe, "bench", "--json"], capture_output=True, text=True, check=True)
        kb = json.loads([l for l in p.stdout.splitlines() if l.strip().startswith("{")][-1])
        return kb["simulate_case3_ms"]

    kan = []
    kbench = []
    if exe:
        kbench.append(kanegen_bench_ms())
        for tol in (1e-10, 1e-12, 1e-15):
            x, kst = kanegen_final(exe, tol)
            cmd = [exe, "simulate", "--case", "3", "--at", "30", "--rtol", "%g" % tol,
                   "--atol", "%g" % tol]
            kan.append(dict(tol=tol, err=final_err(x, ref), worst=worst(x, ref), cmd=cmd,
                            process_ms=float("inf"), **kst))

    # ---- 4. heyoka: compile and errors ---------------------------------------
    # heyoka's tolerance sets only the order (the step size comes from the
    # Taylor coefficients), so tolerances of the same order give the same
    # steps and the same result; the default list has one per order, 13..21.
    # Each is compiled in the default (unrolled) mode, heyoka's fast one;
    # --scan-mode compact compiles in about 1 s instead of 5-30 s but runs
    # slower, and near the rounding floor its errors differ from the default
    # mode's.
    compact = args.scan_mode == "compact"
    hey, tas = [], []
    for tol in [float(v) for v in args.tols.split(",")]:
        ta, comp = make_ta(hv, rhs, tol, compact_mode=compact)
        _, nst, xf = run_ta(ta)
        row = dict(tol=tol, order=int(ta.order), mode=args.scan_mode, compile_s=comp,
                   run_ms=float("inf"), steps=nst, err=final_err(xf, ref), worst=worst(xf, ref))
        hey.append(row)
        tas.append(ta)
        row["decomposition"] = len(ta.decomposition)
        log("heyoka tol %g (order %d), %s mode: JIT compile %.1f s, %d steps, err %.3g (%s)"
            % (tol, row["order"], args.scan_mode, comp, nst, row["err"], row["worst"]))

    # ---- timing: rounds over all rows -----------------------------------------
    # one run of every heyoka integrator and every kanegen process per round,
    # --runs rounds, fastest per row: a burst of load from the rest of this
    # shared machine then hits all rows, instead of spoiling one row's runs
    for _ in range(args.runs):
        for row, ta in zip(hey, tas):
            el, nst, _ = run_ta(ta)
            assert nst == row["steps"]
            row["run_ms"] = min(row["run_ms"], el * 1e3)
        for row in kan:
            row["process_ms"] = min(row["process_ms"], time_process(row["cmd"], 1) * 1e3)
    if exe:
        kbench.append(kanegen_bench_ms())
        res["kanegen_bench_simulate_case3_ms"] = kbench
    for row in kan:
        row["inprocess_ms"] = min(kbench) if row["tol"] == 1e-10 else None
        log("kanegen DOP853 %g: %d steps, err %.3g (%s), whole process %.1f ms (fastest of %d)%s"
            % (row["tol"], row.get("steps", -1), row["err"], row["worst"], row["process_ms"],
               args.runs, "; in-process (kanegen bench, best of 2 calls) %.1f ms (%s)"
               % (row["inprocess_ms"], ", ".join("%.1f" % v for v in kbench))
               if row["inprocess_ms"] else ""))
    for row in hey:
        log("heyoka tol %g (order %d): propagate_until(30) %.1f ms (fastest of %d)"
            % (row["tol"], row["order"], row["run_ms"], args.runs))
    res["kanegen"] = kan
    res["heyoka"] = hey
    # match: the loosest tolerance whose error is at most kanegen's, and the
    # next looser one that misses it (the error moves in jumps of one order,
    # so the time for exactly kanegen's error lies between the two)
    for row in kan:
        ok = [h for h in hey if h["err"] <= row["err"]]
        row["heyoka_match"] = max(ok, key=lambda h: h["tol"]) if ok else None
        looser = [h for h in hey if h["err"] > row["err"]
                  and (row["heyoka_match"] is None or h["tol"] > row["heyoka_match"]["tol"])]
        row["heyoka_miss"] = min(looser, key=lambda h: h["tol"]) if looser else None

    # ---- 5. scipy DOP853 on SymPy's C ---------------------------------------
    sci = []
    if not args.no_scipy:
        from scipy.integrate import solve_ivp
        cg = ts.build_c(md)
        with tempfile.TemporaryDirectory(prefix="case3_heyoka_") as td:
            so, _, _ = ts.compile_c(cg["src"], td)
            cfn = ts.load_c(so)
            dp = ctypes.POINTER(ctypes.c_double)
            pbuf = np.ascontiguousarray(ts.PVEC, dtype=float)
            xbuf, obuf = np.zeros(8), np.zeros(8)
            xp, pp, op = xbuf.ctypes.data_as(dp), pbuf.ctypes.data_as(dp), obuf.ctypes.data_as(dp)

            def f(t, y):
                xbuf[:] = y
                cfn(xp, pp, 0.0, op)
                return obuf.copy()

            for tol in (1e-10, 1e-12):
                best = float("inf")
                for _ in range(3):
                    t = time.perf_counter()
                    sol = solve_ivp(f, (0.0, T_END), X0, method="DOP853", rtol=tol, atol=tol)
                    best = min(best, time.perf_counter() - t)
                row = dict(tol=tol, run_ms=best * 1e3, nfev=int(sol.nfev),
                           err=final_err(sol.y[:, -1], ref), worst=worst(sol.y[:, -1], ref))
                sci.append(row)
                log("scipy DOP853 on SymPy C %g: %.0f ms (fastest of 3), err %.3g"
                    % (tol, row["run_ms"], row["err"]))
    res["scipy"] = sci

    # ---- print --------------------------------------------------------------
    if args.json_out:
        with open(args.json_out, "w") as fh:
            json.dump(res, fh)
    if args.json:
        print(json.dumps(res))
        return
    print(table(res))


def table(res):
    out = []
    out.append("Case 3 (unpowered, bowl), 30 s. err = max_i |x_i - ref_i| / max(1, |ref_i|) at t = 30 s;")
    out.append("reference: heyoka long double, tol %g, order %d (%d steps); the same at tol %g "
               "differs from it by %.2g, kanegen DOP853 at 1e-15 by %s."
               % (res["ref_tol"], res["ref_order"], res["ref_steps"], res["ref_tol"] * 10,
                  res["ref_vs_ref_tol_x10"], "%.2g" % res["ref_vs_kanegen_1e-15"]
                  if "ref_vs_kanegen_1e-15" in res else "n/a"))
    out.append("")
    out.append("| integrator | tolerance | final-state error | time (ms) | what is timed |")
    out.append("|---|---|---|---|---|")
    for k in res["kanegen"]:
        if k["inprocess_ms"] is not None:
            out.append("| kanegen DOP853 | rtol=atol=%g (%s steps) | %.2g | %.1f | in-process, "
                       "`kanegen bench` simulate_case3 (best of 40, best of 2 calls) |"
                       % (k["tol"], k.get("steps", "?"), k["err"], k["inprocess_ms"]))
        out.append("| kanegen DOP853 | rtol=atol=%g (%s steps) | %.2g | %.1f | whole `kanegen simulate` "
                   "process (fastest of %d) |" % (k["tol"], k.get("steps", "?"), k["err"],
                                                  k["process_ms"], res["runs"]))
        for h, what in ((k["heyoka_miss"], "heyoka, next looser (misses)"),
                        (k["heyoka_match"], "heyoka (matched)")):
            if h:
                out.append("| %s | tol=%g (order %d, %d steps) | %.2g | %.1f | "
                           "propagate_until(30), %s mode (fastest of %d); JIT compile %.1f s |"
                           % (what, h["tol"], h["order"], h["steps"], h["err"], h["run_ms"],
                              h["mode"], res["runs"], h["compile_s"]))
            elif what.endswith("(matched)"):
                out.append("| heyoka (matched) | none of the scanned tolerances reached %.2g | | | |"
                           % k["err"])
    for s in res["scipy"]:
        out.append("| scipy DOP853 on SymPy's C | rtol=atol=%g | %.2g | %.0f | solve_ivp, fastest "
                   "of 3 (%d evaluations) |" % (s["tol"], s["err"], s["run_ms"], s["nfev"]))
    out.append("")
    out.append("heyoka scan (double precision, %s mode):" % res["scan_mode"])
    out.append("")
    out.append("| tol | order | steps | final-state error (worst component) "
               "| propagate_until(30) (ms) | JIT compile (s) |")
    out.append("|---|---|---|---|---|---|")
    for h in res["heyoka"]:
        out.append("| %g | %d | %d | %.2g (%s) | %.1f | %.1f |"
                   % (h["tol"], h["order"], h["steps"], h["err"], h["worst"], h["run_ms"],
                      h["compile_s"]))
    out.append("")
    out.append("heyoka %s, SymPy %s, Python %s, %s CPUs; right-hand side vs kanegen: max rel diff %s, "
               "vs top_sympy lambdify: %.2g" % (res["heyoka_version"], res["sympy_version"],
                                                res["python"], res["cpus"],
                                                "%.2g" % res["check_kanegen_max_rel"]
                                                if res["check_kanegen_max_rel"] is not None else "n/a",
                                                res["check_lambdify_max_rel"]))
    return "\n".join(out)


if __name__ == "__main__":
    main()
