#!/usr/bin/env python3
"""Independent SymPy model of PyDy's n-link pendulum on a sliding cart.

Written from first principles with sympy.physics.mechanics.KanesMethod, in the
same shape as PyDy's classic "n-pendulum" example (one frame, point and
Particle per link, Kane's method with q' = u). Used (a) as an independent check
of kanegen's equations of motion and (b) as a benchmark baseline of how SymPy's
derivation and CSE scale with N.

Model (see README.md):
  Inertial frame I, x to the right, y up, z = x cross y out of the plane.
  Cart: point P0 at x = q0 on the horizontal line through O, mass m0,
  horizontal input force F (default 0).
  Links i = 1..N: massless, length l_i, ABSOLUTE angle q_i measured from the
  downward vertical, counter-clockwise (about +z) positive. Frame B_i is I
  rotated by q_i about I.z and P_i = P_{i-1} + l_i (sin q_i, -cos q_i)
  = P_{i-1} - l_i B_i.y. A point mass m_i sits at P_i.
  Gravity -m_i g I.y on every mass (the cart's is included as in PyDy; it does
  no work on the horizontal cart coordinate).
  Kinematics u_i = q_i' (kd_eqs q_i' - u_i = 0, so the kinematic block of
  mass_matrix_full is the identity).
  Defaults: m0..mN = 1 kg, l1..lN = 1 m, g = 9.81 m/s^2, F = 0.

State  x    = (q0, q1..qN, u0, u1..uN)            (2N + 2 numbers)
       xdot = (q0'..qN', u0'..uN') = (u0..uN, u0'..uN')

Modes:
  bench  [--n 1,2,4,8,12,16,20] [--json] [--repeat K] [--convention down|pydy]
         per N in one process (SymPy cache cleared before each N and run):
           derive_s  build frames/points/particles/loads, KanesMethod(...),
                     kanes_equations(...), mass_matrix_full and forcing_full
                     (no solve);
           cse_s     sympy.cse (optimizations=None) of all (N+1)^2 entries of
                     KanesMethod.mass_matrix and the N+1 entries of
                     KanesMethod.forcing (the dynamic equations only, i.e.
                     WITHOUT the identity kinematic block of *_full), after
                     replacing q_i(t), u_i(t), F(t) by plain symbols;
           cse_ops   sum(count_ops) over replacements and reduced expressions,
                     exactly as top_sympy.py counts the top;
           cse_ops_full_dynsym (table column ops_full_t)  the same count over
                     mass_matrix_full + forcing_full with q(t), u(t), F(t)
                     left as functions of t (count_ops counts each as 1 op),
                     not timed; only for comparison with counts taken that
                     way (--no-ref-ops skips it).
         With --repeat K each timing is the minimum over K runs.
         --convention pydy builds PyDy's original example instead (q_i from
         the +x axis, P_i = P_{i-1} + l_i B_i.x); same dynamics, slightly
         different expressions; for comparing op counts with PyDy's code.
  xdot   --n N [--param name=value ...] [--F value]
         states (2N+2 numbers per line, whitespace or comma separated) on
         stdin -> xdot on stdout, one line per state, "%.17g"; computed by
         lambdifying mass_matrix / forcing and numpy.linalg.solve.
         Parameter names: m0..mN, l1..lN, g.
  verify (a) N = 1 against the hand-derived cart-pendulum equations below at
             random states, parameters and forces;
         (b) N = 3, F = 0: energy drift over a 3 s scipy DOP853 integration
             at rtol = atol = 1e-13 (must be < 1e-9 relative);
         (c) mass matrix symmetric positive definite at random states (N = 3).
         Exits non-zero on failure.

Closed form for N = 1 (verify (a)). Cart mass M = m0 at x = q0, bob m = m1 on
a link of length l = l1 at angle q = q1 from the downward vertical, so the bob
is at (x + l sin q, -l cos q) with velocity (x' + l cos q q', l sin q q').
  T = 1/2 M x'^2 + 1/2 m [(x' + l cos q q')^2 + (l sin q q')^2]
    = 1/2 (M+m) x'^2 + m l cos q x' q' + 1/2 m l^2 q'^2
  V = -m g l cos q,  generalized forces: F on x, 0 on q.
Lagrange, x:  d/dt[(M+m) x' + m l cos q q'] = F
          =>  (M+m) x'' + m l cos q q'' - m l sin q q'^2 = F
Lagrange, q:  d/dt[m l cos q x' + m l^2 q'] + m l sin q x' q' + m g l sin q = 0
          =>  m l cos q x'' + m l^2 q'' + m g l sin q = 0
(the -m l sin q q' x' from the time derivative cancels dT/dq). Solved as a
2x2 linear system in (x'', q'').
"""

import argparse
import json
import platform
import re
import sys
import time

import numpy as np
import sympy as sp
from sympy.core.cache import clear_cache
from sympy.physics.mechanics import (KanesMethod, Particle, Point,
                                     ReferenceFrame, dynamicsymbols)

DEFAULT_NS = [1, 2, 4, 8, 12, 16, 20]


# ---------------------------------------------------------------------------
# Derivation
# ---------------------------------------------------------------------------
class Model:
    pass


def derive(n, convention="down"):
    """Kane's method for the N-link pendulum on a cart. Returns a Model with
    derive_s (build + kanes_equations + mass_matrix_full + forcing_full) and
    kanes_s (build + kanes_equations only).

    convention="down" is the model of this file (q_i from the downward
    vertical, link i along -B_i.y). convention="pydy" is PyDy's original
    example (q_i from the +x axis, link i along +B_i.x); it is the same system
    up to q_i -> q_i + pi/2 and is offered ONLY for bench, to reproduce op
    counts taken on PyDy's code. xdot and verify always use "down"."""
    t0 = time.perf_counter()
    q = dynamicsymbols("q0:%d" % (n + 1))
    u = dynamicsymbols("u0:%d" % (n + 1))
    F = dynamicsymbols("F")
    m = sp.symbols("m0:%d" % (n + 1), real=True)
    l = sp.symbols("l1:%d" % (n + 1), real=True)
    g = sp.Symbol("g", real=True)
    t = dynamicsymbols._t

    I = ReferenceFrame("I")
    O = Point("O")
    O.set_vel(I, 0)
    P0 = O.locatenew("P0", q[0] * I.x)
    P0.set_vel(I, u[0] * I.x)
    frames, points = [I], [P0]
    particles = [Particle("Pa0", P0, m[0])]
    loads = [(P0, F * I.x - m[0] * g * I.y)]
    kd = [q[0].diff(t) - u[0]]
    for i in range(1, n + 1):
        Bi = I.orientnew("B%d" % i, "Axis", [q[i], I.z])
        Bi.set_ang_vel(I, u[i] * I.z)
        # end of link i: previous end + l_i (sin q_i, -cos q_i) = -l_i B_i.y
        link = -Bi.y if convention == "down" else Bi.x
        Pi = points[-1].locatenew("P%d" % i, l[i - 1] * link)
        Pi.v2pt_theory(points[-1], I, Bi)
        frames.append(Bi)
        points.append(Pi)
        particles.append(Particle("Pa%d" % i, Pi, m[i]))
        loads.append((Pi, -m[i] * g * I.y))
        kd.append(q[i].diff(t) - u[i])

    kane = KanesMethod(I, q_ind=q, u_ind=u, kd_eqs=kd)
    fr, frstar = kane.kanes_equations(particles, loads)
    t1 = time.perf_counter()
    MMf = kane.mass_matrix_full
    Ff = kane.forcing_full
    t2 = time.perf_counter()

    md = Model()
    md.n = n
    md.kanes_s = t1 - t0
    md.derive_s = t2 - t0
    md.kane, md.fr, md.frstar = kane, fr, frstar
    md.MMf, md.Ff = MMf, Ff
    md.q, md.u, md.F, md.m, md.l, md.g = list(q), list(u), F, list(m), list(l), g
    md.frames, md.points = frames, points
    assert list(kane.q) == md.q and list(kane.u) == md.u
    return md


def plain(md):
    """Plain real symbols for q(t), u(t), F(t): (qS, uS, FS, substitution)."""
    qS = sp.symbols("q0:%d" % (md.n + 1), real=True)
    uS = sp.symbols("u0:%d" % (md.n + 1), real=True)
    FS = sp.Symbol("F", real=True)
    sub = dict(zip(md.q + md.u + [md.F], list(qS) + list(uS) + [FS]))
    return list(qS), list(uS), FS, sub


def check_no_derivatives(exprs):
    for e in exprs:
        if e.atoms(sp.Derivative):
            raise RuntimeError("unexpected derivative left: %s" % list(e.atoms(sp.Derivative))[:3])


def dynamic_equations(md):
    """(M, f) of the dynamic equations M u' = f in plain symbols."""
    qS, uS, FS, sub = plain(md)
    M = md.kane.mass_matrix.xreplace(sub)
    f = md.kane.forcing.xreplace(sub)
    check_no_derivatives(list(M) + list(f))
    return M, f


def param_symbols(md):
    return md.m + md.l + [md.g]


def default_params(n):
    p = {"m%d" % i: 1.0 for i in range(n + 1)}
    p.update({"l%d" % i: 1.0 for i in range(1, n + 1)})
    p["g"] = 9.81
    return p


# ---------------------------------------------------------------------------
# Numerics
# ---------------------------------------------------------------------------
def lambdify_xdot(md):
    """xdot(x, p, F) with p ordered (m0..mN, l1..lN, g)."""
    qS, uS, FS, _ = plain(md)
    M, f = dynamic_equations(md)
    args = qS + uS + param_symbols(md) + [FS]
    fM = sp.lambdify(args, M, modules="numpy", cse=True)
    ff = sp.lambdify(args, f, modules="numpy", cse=True)
    n1 = md.n + 1

    def xdot(x, p, F=0.0):
        a = list(x) + list(p) + [F]
        Mv = np.array(fM(*a), dtype=float)
        fv = np.array(ff(*a), dtype=float).reshape(-1)
        return np.concatenate([np.asarray(x[n1:], dtype=float), np.linalg.solve(Mv, fv)])

    xdot.fM = fM
    return xdot


def energy_function(md):
    """T + V = sum 1/2 m_i v_i.v_i + m_i g y_i as a numpy function of (x, p)."""
    I = md.frames[0]
    O_ = md.points[0]
    T = sp.Integer(0)
    V = sp.Integer(0)
    for mi, Pi in zip(md.m, md.points):
        v = Pi.vel(I)
        T += sp.Rational(1, 2) * mi * v.dot(v)
        V += mi * md.g * Pi.pos_from(O_).dot(I.y)   # P0 is on y = 0
    qS, uS, FS, sub = plain(md)
    E = (T + V).xreplace(sub)
    check_no_derivatives([E])
    fE = sp.lambdify(qS + uS + param_symbols(md), E, modules="numpy", cse=True)
    return lambda x, p: float(fE(*x, *p))


def fmt(v):
    return " ".join("%.17g" % (float(z) + 0.0) for z in v)


def rel_diff(a, b):
    """Max per-component |a-b|/max(|a|,|b|), denominator floored at
    1e-12 * max|row| (as in top_sympy.py)."""
    a = np.atleast_2d(a)
    b = np.atleast_2d(b)
    scale = np.maximum(np.abs(a).max(axis=1, keepdims=True), np.abs(b).max(axis=1, keepdims=True))
    den = np.maximum(np.maximum(np.abs(a), np.abs(b)), 1e-12 * scale)
    den = np.where(den == 0, 1.0, den)
    return float(np.max(np.abs(a - b) / den))


# ---------------------------------------------------------------------------
# Modes
# ---------------------------------------------------------------------------
def cse_of(md):
    """CSE of mass_matrix (all entries, row-major) + forcing; returns
    (cse_s, cse_ops, n_replacements)."""
    M, f = dynamic_equations(md)
    outs = list(M) + list(f)
    t0 = time.perf_counter()
    repl, red = sp.cse(outs, symbols=sp.numbered_symbols("t"), optimizations=None)
    t1 = time.perf_counter()
    return t1 - t0, count_cse_ops(repl, red), len(repl)


def count_cse_ops(repl, red):
    """The op count used by top_sympy.py."""
    return int(sum(sp.count_ops(e) for _, e in repl) + sum(sp.count_ops(e) for e in red))


def ref_ops(md):
    """cse_ops of mass_matrix_full + forcing_full with q(t), u(t), F(t) left as
    functions of t (each counts as one op in count_ops) -- the methodology of
    the earlier reference measurement, for comparison only."""
    repl, red = sp.cse(list(md.MMf) + list(md.Ff), symbols=sp.numbered_symbols("t"),
                       optimizations=None)
    return count_cse_ops(repl, red)


def mode_bench(args):
    ns = [int(v) for v in args.n.split(",") if v.strip()]
    log = (lambda *a: print(*a, file=sys.stderr)) if args.json else print
    res = dict(n=[], derive_s=[], cse_s=[], cse_ops=[], kanes_s=[], cse_replacements=[],
               cse_ops_full_dynsym=[],
               repeat=max(1, args.repeat), convention=args.convention, sympy=sp.__version__, python=platform.python_version(),
               cse_input="KanesMethod.mass_matrix (all (N+1)^2 entries) + forcing; "
                         "no kinematic block; plain symbols; optimizations=None",
               derive="build + KanesMethod + kanes_equations + mass_matrix_full + forcing_full",
               cse_ops_full_dynsym_note="same count over mass_matrix_full + forcing_full with "
                                        "q(t), u(t), F(t) not replaced (each counts 1 op); "
                                        "comparison with the earlier reference only")
    if not args.json:
        log("SymPy %s, Python %s; convention %s; min over %d run(s), cache cleared before each"
            % (sp.__version__, platform.python_version(), args.convention, res["repeat"]))
        log("%4s %10s %10s %10s %9s %7s %11s" % ("N", "kanes_s", "derive_s", "cse_s", "cse_ops", "repl",
                                                  "ops_full_t"))
    for n in ns:
        ds, ks, cs = [], [], []
        for _ in range(res["repeat"]):
            clear_cache()
            md = derive(n, args.convention)
            clear_cache()
            c_s, ops, nrep = cse_of(md)
            ds.append(md.derive_s)
            ks.append(md.kanes_s)
            cs.append(c_s)
        res["n"].append(n)
        res["derive_s"].append(min(ds))
        res["kanes_s"].append(min(ks))
        res["cse_s"].append(min(cs))
        res["cse_ops"].append(ops)
        res["cse_replacements"].append(nrep)
        rops = ref_ops(md) if not args.no_ref_ops else None
        res["cse_ops_full_dynsym"].append(rops)
        if not args.json:
            log("%4d %10.4f %10.4f %10.4f %9d %7d %11s" % (n, min(ks), min(ds), min(cs), ops, nrep, rops))
        else:
            log("N=%d derive %.4f s, cse %.4f s, ops %d" % (n, min(ds), min(cs), ops))
    if args.json:
        print(json.dumps(res))


def parse_params(n, items):
    p = default_params(n)
    for it in items or []:
        if "=" not in it:
            sys.exit("--param expects name=value, got %r" % it)
        k, v = it.split("=", 1)
        k = k.strip()
        if k not in p:
            sys.exit("unknown parameter %r for N=%d (known: %s)" % (k, n, " ".join(p)))
        p[k] = float(v)
    names = ["m%d" % i for i in range(n + 1)] + ["l%d" % i for i in range(1, n + 1)] + ["g"]
    return np.array([p[k] for k in names], dtype=float)


def mode_xdot(args):
    n = args.n
    pv = parse_params(n, args.param)
    md = derive(n)
    f = lambdify_xdot(md)
    nx = 2 * n + 2
    out = sys.stdout
    for line in sys.stdin:
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        vals = [float(v) for v in re.split(r"[,\s]+", line) if v]
        if len(vals) != nx:
            sys.exit("expected %d numbers per line (N=%d), got %d: %r" % (nx, n, len(vals), line))
        out.write(fmt(f(np.array(vals), pv, args.F)) + "\n")
    out.flush()


def closed_form_n1(x, p, F):
    """Hand-derived cart-pendulum (see module docstring): xdot for N = 1."""
    x0, q, xd, qd = x
    M, m, l, g = p
    A = np.array([[M + m, m * l * np.cos(q)],
                  [m * l * np.cos(q), m * l * l]])
    b = np.array([F + m * l * np.sin(q) * qd * qd,
                  -m * g * l * np.sin(q)])
    acc = np.linalg.solve(A, b)
    return np.array([xd, qd, acc[0], acc[1]])


def mode_verify(args):
    ok = True
    lines = []
    # ---- (a) N = 1 vs closed form --------------------------------------------
    md = derive(1)
    f = lambdify_xdot(md)
    rng = np.random.default_rng(20240611)
    worst = 0.0
    ns = 50
    for k in range(ns):
        x = np.concatenate([rng.uniform(-2, 2, 1), rng.uniform(-np.pi, np.pi, 1),
                            rng.uniform(-3, 3, 2)])
        if k < 10:   # default parameters, F = 0
            p, F = parse_params(1, []), 0.0
        else:
            p = np.array([rng.uniform(0.2, 5), rng.uniform(0.2, 5), rng.uniform(0.3, 3),
                          rng.uniform(1, 20)])
            F = float(rng.uniform(-10, 10))
        worst = max(worst, rel_diff(f(x, p, F), closed_form_n1(x, p, F)))
    pa = worst < 1e-12
    ok &= pa
    lines.append("(a) N=1 vs hand-derived cart-pendulum, %d random states (10 with defaults/F=0, "
                 "40 with random m0, m1, l1, g, F): max rel diff %.3g  [%s, tol 1e-12]"
                 % (ns, worst, "PASS" if pa else "FAIL"))

    # ---- (b) N = 3 energy ----------------------------------------------------
    from scipy.integrate import solve_ivp
    md = derive(3)
    f = lambdify_xdot(md)
    en = energy_function(md)
    p = parse_params(3, [])
    x0 = np.array([0.0, 0.5, -0.3, 0.8, 0.2, -0.4, 0.6, -1.0])
    T_END, TOL = 3.0, 1e-13
    t0 = time.perf_counter()
    sol = solve_ivp(lambda tt, y: f(y, p, 0.0), (0.0, T_END), x0, method="DOP853",
                    rtol=TOL, atol=TOL, t_eval=np.linspace(0, T_END, 301))
    el = time.perf_counter() - t0
    E = np.array([en(y, p) for y in sol.y.T])
    drift = float(np.max(np.abs(E - E[0])) / abs(E[0]))
    # the motion must be non-trivial, or the check would pass vacuously
    swing = float(np.max(np.abs(sol.y[:4] - x0[:4, None])))
    pb = sol.status == 0 and drift < 1e-9 and swing > 0.1
    ok &= pb
    lines.append("(b) N=3, F=0, x0 = (%s), DOP853 rtol=atol=%g over %g s (%d fev, %.1f s):"
                 % (fmt(x0), TOL, T_END, sol.nfev, el))
    lines.append("    E0 = %.17g J, max |E-E0|/|E0| = %.3g, final %.3g  [%s, tol 1e-9]"
                 % (E[0], drift, abs(E[-1] - E[0]) / abs(E[0]), "PASS" if pb else "FAIL"))
    lines.append("    max |q(t) - q(0)| = %.3g rad/m; final state %s" % (swing, fmt(sol.y[:, -1])))

    # ---- (c) mass matrix SPD -------------------------------------------------
    worst_asym, min_eig = 0.0, np.inf
    for _ in range(20):
        x = np.concatenate([rng.uniform(-np.pi, np.pi, 4), rng.uniform(-3, 3, 4)])
        pr = np.concatenate([rng.uniform(0.2, 5, 4), rng.uniform(0.3, 3, 3), [9.81]])
        Mv = np.array(f.fM(*x, *pr, 0.0), dtype=float)
        worst_asym = max(worst_asym, float(np.max(np.abs(Mv - Mv.T)) / np.max(np.abs(Mv))))
        min_eig = min(min_eig, float(np.linalg.eigvalsh(0.5 * (Mv + Mv.T)).min()))
    pc = worst_asym < 1e-14 and min_eig > 0
    ok &= pc
    lines.append("(c) N=3 mass matrix, 20 random states/params: max rel asymmetry %.3g, "
                 "min eigenvalue %.3g  [%s]" % (worst_asym, min_eig, "PASS" if pc else "FAIL"))
    print("\n".join(lines))
    print("verify: %s" % ("PASS" if ok else "FAIL"))
    if not ok:
        sys.exit(1)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="mode", required=True)
    b = sub.add_parser("bench", help="derive / cse / cse_ops for several N")
    b.add_argument("--n", default=",".join(str(v) for v in DEFAULT_NS),
                   help="comma-separated link counts (default %(default)s)")
    b.add_argument("--json", action="store_true")
    b.add_argument("--repeat", type=int, default=1,
                   help="runs per N (SymPy cache cleared each time); min reported")
    b.add_argument("--convention", choices=["down", "pydy"], default="down",
                   help="angles from the downward vertical (this model, default) or PyDy's "
                        "original angles from +x (bench only; same dynamics)")
    b.add_argument("--no-ref-ops", action="store_true",
                   help="skip the extra cse_ops_full_dynsym count (saves one cse per N)")
    a = sub.add_parser("xdot", help="stdin states -> xdot")
    a.add_argument("--n", type=int, required=True, help="number of links N")
    a.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                   help="m0..mN, l1..lN, g (repeatable; defaults m=1, l=1, g=9.81)")
    a.add_argument("--F", type=float, default=0.0, help="horizontal force on the cart")
    sub.add_parser("verify", help="N=1 closed form, N=3 energy drift, mass matrix SPD")
    args = ap.parse_args()
    {"bench": mode_bench, "xdot": mode_xdot, "verify": mode_verify}[args.mode](args)


if __name__ == "__main__":
    main()
