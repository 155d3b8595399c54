#!/usr/bin/env python3
"""Independent SymPy model of a top with a spherical tip rolling on a surface.

Written from first principles with sympy.physics.mechanics.KanesMethod; used
(a) as an independent check of kanegen's equations of motion and (b) as the
benchmark baseline (SymPy derivation + CSE + C code + gcc).

Model (see README.md):
  C inertial (c3 up); C' = C rotated q3 about c1; D = C' rotated q4 about c'2;
  E = D rotated q5 about d3.  u_i = q_i', w_D/C = u3 c1 + u4 c'2,
  w_E/C = w_D/C + u5 d3.  R = q1 c1 + q2 c2 + h(q1,q2) c3 (tip-sphere centre),
  P = R - r1 n, rolling v_P = 0 (c1, c2 components; u1, u2 dependent),
  M = R + r2 d3, central inertia I1 (d1d1 + d2d2) + I3 d3d3, gravity -m g c3
  at M, optional torque tau d3 on E.

State x = (q1, q2, q3, q4, q5, u3, u4, u5);
xdot   = (q1', q2', q3', q4', q5', u3', u4', u5')  with q1' = u1, q2' = u2.

Modes:
  xdot   --surface S [--tau T]   states on stdin -> xdot on stdout (%.17g)
  bench  [--json]                bowl: derive / cse / emit C / gcc / ns per call /
                                 scipy DOP853 Case 3 (30 s); checks vs lambdify
                                 and (if built) target/release/kanegen
  verify                         flat-surface check against the paper's printed
                                 eqs. (24)-(28) and energy drift (Case 3, 2 s)
"""

import argparse
import ctypes
import json
import os
import re
import subprocess
import sys
import tempfile
import time

import numpy as np
import sympy as sp
from sympy.physics.mechanics import (KanesMethod, Point, ReferenceFrame,
                                     RigidBody, dynamicsymbols, inertia)
from sympy.printing.c import C99CodePrinter

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.abspath(os.path.join(HERE, "..", ".."))

# Table 1 (g, cm, s)
PARAMS = dict(m=2.81, g=981.0, r1=0.064, r2=0.71234, I1=0.583271, I3=0.856495)
PARAM_ORDER = ["m", "g", "r1", "r2", "I1", "I3"]
PVEC = np.array([PARAMS[k] for k in PARAM_ORDER])

X, Y = sp.symbols("x y", real=True)


def surface_expr(name):
    """Surface locus of R, h(x, y), as a SymPy expression in x, y."""
    if name == "bowl":  # eq. (46)
        r = sp.sqrt(X**2 + Y**2)
        return (sp.Float("0.0508") - sp.Float("0.137381") * r
                + sp.Float("0.119742") * r**2 - sp.Float("0.038818") * r**3
                + sp.Float("0.004544") * r**4)
    if name == "flat":
        return sp.Integer(0)
    if name == "paraboloid":
        return sp.Float("0.05") * (X**2 + Y**2)
    return sp.sympify(name, locals={"x": X, "y": Y})


# ---------------------------------------------------------------------------
# Derivation
# ---------------------------------------------------------------------------
class Model:
    pass


def derive(h_xy):
    """Kane's method for the top on surface h(x, y). Returns a Model."""
    t0 = time.perf_counter()
    q1, q2, q3, q4, q5 = dynamicsymbols("q1:6")
    u1, u2, u3, u4, u5 = dynamicsymbols("u1:6")
    m, g, r1, r2, I1, I3, tau = sp.symbols("m g r1 r2 I1 I3 tau", real=True)
    t = dynamicsymbols._t

    h = h_xy.subs({X: q1, Y: q2})
    hx = sp.diff(h, q1)
    hy = sp.diff(h, q2)

    C = ReferenceFrame("C")
    Cp = ReferenceFrame("Cp")
    D = ReferenceFrame("D")
    E = ReferenceFrame("E")
    Cp.orient_axis(C, C.x, q3)
    D.orient_axis(Cp, Cp.y, q4)
    E.orient_axis(D, D.z, q5)
    # angular velocities set explicitly in terms of the chosen speeds
    Cp.set_ang_vel(C, u3 * C.x)
    D.set_ang_vel(Cp, u4 * Cp.y)
    E.set_ang_vel(D, u5 * D.z)
    D.set_ang_vel(C, u3 * C.x + u4 * Cp.y)
    E.set_ang_vel(C, u3 * C.x + u4 * Cp.y + u5 * D.z)

    O = Point("O")
    O.set_vel(C, 0)
    R = O.locatenew("R", q1 * C.x + q2 * C.y + h * C.z)
    R.set_vel(C, u1 * C.x + u2 * C.y + (hx * u1 + hy * u2) * C.z)
    Mp = R.locatenew("M", r2 * D.z)
    Mp.v2pt_theory(R, C, E)

    nrm = sp.sqrt(1 + hx**2 + hy**2)
    n = (-hx * C.x - hy * C.y + C.z) / nrm
    wE = E.ang_vel_in(C)
    vP = R.vel(C) - wE.cross(r1 * n)
    vel_cons = [vP.dot(C.x), vP.dot(C.y)]

    kd = [qi.diff(t) - ui for qi, ui in zip([q1, q2, q3, q4, q5], [u1, u2, u3, u4, u5])]
    kane = KanesMethod(C, q_ind=[q1, q2, q3, q4, q5], u_ind=[u3, u4, u5],
                       u_dependent=[u1, u2], kd_eqs=kd,
                       velocity_constraints=vel_cons)
    # central inertia I1 (d1d1 + d2d2) + I3 d3d3 (symmetric: same dyadic in E)
    top = RigidBody("top", Mp, E, m, (inertia(D, I1, I1, I3), Mp))
    loads = [(Mp, -m * g * C.z), (E, tau * D.z)]
    fr, frstar = kane.kanes_equations([top], loads)
    t1 = time.perf_counter()

    md = Model()
    md.derive_ms = (t1 - t0) * 1e3
    md.kane, md.fr, md.frstar = kane, fr, frstar
    md.qs = [q1, q2, q3, q4, q5]
    md.us = [u1, u2, u3, u4, u5]
    md.par = [m, g, r1, r2, I1, I3]
    md.tau = tau
    md.frames = (C, Cp, D, E)
    md.points = (O, R, Mp)
    md.h, md.hx, md.hy, md.n = h, hx, hy, n

    # dependent speeds from the velocity constraints (linear in u1, u2)
    cons = sp.Matrix(vel_cons)
    Bd = cons.jacobian([u1, u2])
    Bi = cons.jacobian([u3, u4, u5])
    rest = cons - Bd * sp.Matrix([u1, u2]) - Bi * sp.Matrix([u3, u4, u5])
    assert all(sp.expand(e) == 0 for e in rest)
    md.udep = -Bd.LUsolve(Bi * sp.Matrix([u3, u4, u5]))  # (u1, u2)

    # full 5x5 system: rows = Kane eqs (3) + acceleration constraints (2),
    # unknowns ordered kane.u = (u3, u4, u5, u1, u2)
    md.MM5 = kane.mass_matrix
    md.F5 = kane.forcing
    assert list(kane.u) == [u3, u4, u5, u1, u2]

    # reduced 3x3 system in u3', u4', u5': eliminate u1', u2' with the
    # acceleration constraints  A_i ui' + A_d ud' = F_a
    K = md.MM5[:3, :]
    Fd = md.F5[:3, :]
    A = md.MM5[3:, :]
    Fa = md.F5[3:, :]
    Ki, Kd = K[:, :3], K[:, 3:]
    Ai, Ad = A[:, :3], A[:, 3:]
    AdinvAi = Ad.LUsolve(Ai)
    AdinvFa = Ad.LUsolve(Fa)
    md.Mr = Ki - Kd * AdinvAi
    md.fr_red = Fd - Kd * AdinvFa
    md.reduce_ms = (time.perf_counter() - t1) * 1e3
    return md


def plain_symbols(md):
    qS = sp.symbols("q1:6", real=True)
    uS = sp.symbols("u1:6", real=True)
    sub = {}
    t = dynamicsymbols._t
    for a, b in zip(md.qs + md.us, list(qS) + list(uS)):
        sub[a] = b
    return qS, uS, sub


def to_plain(expr, sub):
    # only xreplace: any leftover derivative would be a bug (checked below)
    return expr.xreplace(sub)


def check_no_derivatives(exprs):
    for e in exprs:
        if e.atoms(sp.Derivative):
            raise RuntimeError("unexpected derivative left: %s" % list(e.atoms(sp.Derivative))[:3])


# ---------------------------------------------------------------------------
# Numerical xdot via lambdify (5x5 route: mass_matrix / forcing of KanesMethod)
# ---------------------------------------------------------------------------
def lambdify_xdot(md):
    qS, uS, sub = plain_symbols(md)
    udep = [to_plain(e, sub) for e in md.udep]
    MM5 = to_plain(md.MM5, sub)
    F5 = to_plain(md.F5, sub)
    check_no_derivatives(udep + list(MM5) + list(F5))
    args = list(qS) + list(uS) + list(md.par) + [md.tau]
    f_udep = sp.lambdify(args, udep, modules="numpy", cse=True)
    f_MM = sp.lambdify(args, MM5, modules="numpy", cse=True)
    f_F = sp.lambdify(args, F5, modules="numpy", cse=True)

    def xdot(x, p=PVEC, tau=0.0):
        q = list(x[:5])
        ui = list(x[5:8])
        a0 = q + [0.0, 0.0] + ui + list(p) + [tau]
        u1v, u2v = f_udep(*a0)
        a = q + [u1v, u2v] + ui + list(p) + [tau]
        MMv = np.array(f_MM(*a), dtype=float)
        Fv = np.array(f_F(*a), dtype=float).reshape(-1)
        ud = np.linalg.solve(MMv, Fv)  # (u3', u4', u5', u1', u2')
        return np.array([u1v, u2v, ui[0], ui[1], ui[2], ud[0], ud[1], ud[2]], dtype=float)

    return xdot


def energy_function(md):
    """Total energy 1/2 m vM.vM + 1/2 w.I.w + m g zM as a numpy function of x."""
    C, Cp, D, E = md.frames
    O, R, Mp = md.points
    m, g, r1, r2, I1, I3 = md.par
    vM = Mp.vel(C)
    w = E.ang_vel_in(C)
    Idy = inertia(D, I1, I1, I3)
    T = sp.Rational(1, 2) * m * vM.dot(vM) + sp.Rational(1, 2) * w.dot(Idy.dot(w))
    zM = Mp.pos_from(O).dot(C.z)
    Etot = T + m * g * zM
    u1, u2 = md.us[0], md.us[1]
    Etot = Etot.xreplace({u1: md.udep[0], u2: md.udep[1]})
    qS, uS, sub = plain_symbols(md)
    Etot = to_plain(Etot, sub)
    check_no_derivatives([Etot])
    args = list(qS) + list(uS[2:]) + list(md.par)
    f = sp.lambdify(args, Etot, modules="numpy", cse=True)
    return lambda x, p=PVEC: float(f(*x, *p))


# ---------------------------------------------------------------------------
# C emission (reduced 3x3 route + Cholesky)
# ---------------------------------------------------------------------------
class FastPrinter(C99CodePrinter):
    """ccode with small integer powers expanded into multiplications."""

    def _print_Pow(self, expr):
        b, e = expr.base, expr.exp
        if e.is_Integer and 2 <= abs(int(e)) <= 4:
            bs = self.parenthesize(b, 1000)
            prod = "*".join([bs] * abs(int(e)))
            return "(%s)" % prod if e > 0 else "(1.0/(%s))" % prod
        if e == sp.Rational(-1, 2):
            return "(1.0/sqrt(%s))" % self._print(b)
        if e.is_Rational and e.q == 2 and abs(e.p) <= 7:
            k = abs(int(e.p))
            bs = self.parenthesize(b, 1000)
            s = "sqrt(%s)" % self._print(b)
            body = "*".join([s] + [bs] * ((k - 1) // 2))
            return "(%s)" % body if e > 0 else "(1.0/(%s))" % body
        return super()._print_Pow(expr)


def build_c(md):
    """CSE + C for void xdot(const double *x, const double *p, double tau, double *out)."""
    qS, uS, sub = plain_symbols(md)
    xs = sp.symbols("x0:8", real=True)
    ps = sp.symbols("p0:6", real=True)
    tauS = sp.Symbol("tau", real=True)
    rep = {qS[0]: xs[0], qS[1]: xs[1], qS[2]: xs[2], qS[3]: xs[3], qS[4]: xs[4],
           uS[2]: xs[5], uS[3]: xs[6], uS[4]: xs[7]}
    for a, b in zip(md.par, ps):
        rep[a] = b
    rep[md.tau] = tauS
    udep = [to_plain(e, sub).xreplace(rep) for e in md.udep]
    dep_sub = {uS[0]: udep[0], uS[1]: udep[1]}
    Mr = to_plain(md.Mr, sub).xreplace(rep).xreplace(dep_sub)
    fr = to_plain(md.fr_red, sub).xreplace(rep).xreplace(dep_sub)
    check_no_derivatives(udep + list(Mr) + list(fr))
    # upper triangle (the reduced Kane mass matrix is symmetric; verified
    # numerically in bench before use)
    mlist = [Mr[0, 0], Mr[0, 1], Mr[0, 2], Mr[1, 1], Mr[1, 2], Mr[2, 2]]
    outs = udep + mlist + list(fr)

    t0 = time.perf_counter()
    repl, red = sp.cse(outs, symbols=sp.numbered_symbols("t"), optimizations=None)
    t1 = time.perf_counter()
    cse_ops = int(sum(sp.count_ops(e) for _, e in repl) + sum(sp.count_ops(e) for e in red))
    uncse_ops = None

    t2 = time.perf_counter()
    pr = FastPrinter()
    lines = []
    lines.append("#include <math.h>")
    lines.append("/* generated by peers/sympy/top_sympy.py (SymPy %s) */" % sp.__version__)
    lines.append("void xdot(const double *x, const double *p, double tau, double *out) {")
    for i in range(8):
        lines.append("  const double x%d = x[%d];" % (i, i))
    for i in range(6):
        lines.append("  const double p%d = p[%d];" % (i, i))
    lines.append("  (void)tau;")
    for s, e in repl:
        lines.append("  const double %s = %s;" % (s, pr.doprint(e)))
    names = ["ud1", "ud2", "m00", "m01", "m02", "m11", "m12", "m22", "f0", "f1", "f2"]
    for nm, e in zip(names, red):
        lines.append("  const double %s = %s;" % (nm, pr.doprint(e)))
    lines += [
        "  /* Cholesky M = L L^T and solve M a = f */",
        "  const double l00 = sqrt(m00);",
        "  const double l10 = m01 / l00;",
        "  const double l20 = m02 / l00;",
        "  const double l11 = sqrt(m11 - l10*l10);",
        "  const double l21 = (m12 - l20*l10) / l11;",
        "  const double l22 = sqrt(m22 - l20*l20 - l21*l21);",
        "  const double w0 = f0 / l00;",
        "  const double w1 = (f1 - l10*w0) / l11;",
        "  const double w2 = (f2 - l20*w0 - l21*w1) / l22;",
        "  const double a2 = w2 / l22;",
        "  const double a1 = (w1 - l21*a2) / l11;",
        "  const double a0 = (w0 - l10*a1 - l20*a2) / l00;",
        "  out[0] = ud1; out[1] = ud2;",
        "  out[2] = x5; out[3] = x6; out[4] = x7;",
        "  out[5] = a0; out[6] = a1; out[7] = a2;",
        "}",
    ]
    src = "\n".join(lines) + "\n"
    t3 = time.perf_counter()
    # symmetric check helper: lambdify the lower entries too
    args = list(xs) + list(ps) + [tauS]
    f_sym = sp.lambdify(args, [Mr[1, 0] - Mr[0, 1], Mr[2, 0] - Mr[0, 2], Mr[2, 1] - Mr[1, 2],
                               Mr[0, 1], Mr[0, 2], Mr[1, 2]], modules="numpy", cse=True)
    return dict(src=src, cse_ms=(t1 - t0) * 1e3, cse_ops=cse_ops, emit_c_ms=(t3 - t2) * 1e3,
                n_repl=len(repl), f_sym=f_sym)


HARNESS = r"""
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
void xdot(const double *x, const double *p, double tau, double *out);
#define NS 1024
static double X[NS][8];
int main(int argc, char **argv) {
  long n = argc > 1 ? atol(argv[1]) : 1000000;
  int reps = argc > 2 ? atoi(argv[2]) : 5;
  const double p[6] = {2.81, 981.0, 0.064, 0.71234, 0.583271, 0.856495};
  unsigned long long s = 88172645463325252ULL;
  for (int i = 0; i < NS; i++) {
    double r[8];
    for (int k = 0; k < 8; k++) { s ^= s << 13; s ^= s >> 7; s ^= s << 17;
      r[k] = (double)(s >> 11) / 9007199254740992.0; }
    double rad = 0.3 + 2.2 * r[0], ang = 6.283185307179586 * r[1];
    X[i][0] = rad * __builtin_cos(ang); X[i][1] = rad * __builtin_sin(ang);
    X[i][2] = 0.6 * r[2] - 0.3; X[i][3] = 0.6 * r[3] - 0.3; X[i][4] = 6.28 * r[4];
    X[i][5] = 4.0 * r[5] - 2.0; X[i][6] = 4.0 * r[6] - 2.0; X[i][7] = 100.0 + 300.0 * r[7];
  }
  double out[8], acc = 0.0, best = 1e300, times[64];
  for (long i = 0; i < 20000; i++) { xdot(X[i & (NS - 1)], p, 0.0, out); acc += out[5]; }
  for (int r = 0; r < reps && r < 64; r++) {
    struct timespec t0, t1;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    for (long i = 0; i < n; i++) {
      xdot(X[i & (NS - 1)], p, 0.0, out);
      acc += out[0] + out[1] + out[5] + out[6] + out[7];
    }
    clock_gettime(CLOCK_MONOTONIC, &t1);
    double ns = ((t1.tv_sec - t0.tv_sec) * 1e9 + (t1.tv_nsec - t0.tv_nsec)) / (double)n;
    times[r] = ns; if (ns < best) best = ns;
  }
  /* median */
  for (int i = 0; i < reps; i++) for (int j = i + 1; j < reps; j++)
    if (times[j] < times[i]) { double t = times[i]; times[i] = times[j]; times[j] = t; }
  printf("%.3f %.3f %.17g\n", times[reps / 2], best, acc);
  return 0;
}
"""


def compile_c(src, tmpdir):
    cpath = os.path.join(tmpdir, "xdot.c")
    with open(cpath, "w") as f:
        f.write(src)
    so = os.path.join(tmpdir, "libxdot.so")
    t0 = time.perf_counter()
    subprocess.run(["gcc", "-O3", "-march=native", "-shared", "-fPIC", "-o", so, cpath, "-lm"],
                   check=True)
    gcc_ms = (time.perf_counter() - t0) * 1e3
    hpath = os.path.join(tmpdir, "harness.c")
    with open(hpath, "w") as f:
        f.write(HARNESS)
    exe = os.path.join(tmpdir, "timeit")
    # separate translation units: no cross-TU inlining of xdot into the loop
    subprocess.run(["gcc", "-O3", "-march=native", "-o", exe, hpath, cpath, "-lm"], check=True)
    return so, exe, gcc_ms


def load_c(so):
    lib = ctypes.CDLL(so)
    fn = lib.xdot
    dp = ctypes.POINTER(ctypes.c_double)
    fn.argtypes = [dp, dp, ctypes.c_double, dp]
    fn.restype = None
    return fn


def random_states(n, seed=1):
    rng = np.random.default_rng(seed)
    rad = rng.uniform(0.3, 2.5, n)
    ang = rng.uniform(0, 2 * np.pi, n)
    S = np.empty((n, 8))
    S[:, 0] = rad * np.cos(ang)
    S[:, 1] = rad * np.sin(ang)
    S[:, 2] = rng.uniform(-0.3, 0.3, n)
    S[:, 3] = rng.uniform(-0.3, 0.3, n)
    S[:, 4] = rng.uniform(0, 2 * np.pi, n)
    S[:, 5] = rng.uniform(-2, 2, n)
    S[:, 6] = rng.uniform(-2, 2, n)
    S[:, 7] = rng.uniform(100, 400, n)
    return S


def rel_diff(a, b):
    """Per-component relative difference |a-b|/max(|a|,|b|), with the
    denominator floored at 1e-12 * max|row| so that components that are zero
    up to rounding do not dominate. Returns the max over all components."""
    a = np.atleast_2d(a)
    b = np.atleast_2d(b)
    scale = np.maximum(np.abs(a).max(axis=1, keepdims=True), np.abs(b).max(axis=1, keepdims=True))
    den = np.maximum(np.maximum(np.abs(a), np.abs(b)), 1e-12 * scale)
    den = np.where(den == 0, 1.0, den)
    return float(np.max(np.abs(a - b) / den))


SAMPLE_STATES = np.array([
    [1.5, 0, 0.05, 0, 0, 0, 0, 314],
    [0.5, 1.0, -0.01, 0.033, 0.2, 0.025, -0.011, 314],
    [2.0, -0.7, 0.3, -0.2, 1.0, 1.5, -2.0, 150],
], dtype=float)

CASE3 = np.array([1.5, 0.0, 0.05, 0.0, 0.0, 0.0, 0.0, 314.0])


def fmt(v):
    return " ".join("%.17g" % (float(z) + 0.0) for z in v)


# ---------------------------------------------------------------------------
# Modes
# ---------------------------------------------------------------------------
def mode_xdot(args):
    md = derive(surface_expr(args.surface))
    f = lambdify_xdot(md)
    out = sys.stdout
    for line in sys.stdin:
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        vals = [float(v) for v in re.split(r"[,\s]+", line) if v]
        if len(vals) != 8:
            sys.exit("expected 8 numbers per line, got %d: %r" % (len(vals), line))
        out.write(fmt(f(np.array(vals), PVEC, args.tau)) + "\n")
    out.flush()


def run_kanegen(states):
    exe = os.environ.get("KANEGEN") or os.path.join(REPO, "target", "release", "kanegen")
    if not (os.path.isfile(exe) and os.access(exe, os.X_OK)):
        return None, "%s not found: kanegen check skipped" % exe
    inp = "\n".join(fmt(s) for s in states) + "\n"
    try:
        p = subprocess.run([exe, "xdot", "--surface", "bowl"], input=inp, capture_output=True,
                           text=True, timeout=600)
    except Exception as e:  # noqa: BLE001
        return None, "kanegen xdot failed to run: %s" % e
    if p.returncode != 0:
        return None, "kanegen xdot exited %d: %s" % (p.returncode, p.stderr.strip()[:500])
    rows = [[float(v) for v in re.split(r"[,\s]+", l.strip()) if v]
            for l in p.stdout.splitlines() if l.strip()]
    if len(rows) != len(states) or any(len(r) != 8 for r in rows):
        return None, "kanegen xdot output malformed (%d rows)" % len(rows)
    return np.array(rows), None


def mode_bench(args):
    log = (lambda *a: print(*a, file=sys.stderr)) if args.json else print
    from sympy.core.cache import clear_cache
    dts, cts, rts = [], [], []
    for _ in range(max(1, args.repeat)):
        clear_cache()
        md = derive(surface_expr("bowl"))
        clear_cache()
        cg = build_c(md)
        dts.append(md.derive_ms)
        rts.append(md.reduce_ms)
        cts.append(cg["cse_ms"])
    md.derive_ms = min(dts)
    md.reduce_ms = min(rts)
    cg["cse_ms"] = min(cts)
    log("derive (KanesMethod, bowl): %.1f ms (min of %s)" % (md.derive_ms, ", ".join("%.0f" % v for v in dts)))
    log("  (+ dependent speeds and 3x3 reduction, not included: %.1f ms)" % md.reduce_ms)
    log("cse runs: %s ms" % ", ".join("%.0f" % v for v in cts))
    log("cse: %.1f ms, %d replacements, count_ops = %d" % (cg["cse_ms"], cg["n_repl"], cg["cse_ops"]))
    log("emit C: %.1f ms (%d bytes)" % (cg["emit_c_ms"], len(cg["src"])))
    fl = lambdify_xdot(md)

    states = np.vstack([SAMPLE_STATES, random_states(20, seed=7)])
    # symmetry of the reduced mass matrix (Cholesky uses the upper triangle)
    asym = 0.0
    for s in states:
        d = np.array(cg["f_sym"](*s, *PVEC, 0.0), dtype=float)
        asym = max(asym, float(np.max(np.abs(d[:3]) / np.maximum(np.abs(d[3:]), 1e-300))))
    log("reduced mass matrix max relative asymmetry: %.3g" % asym)
    if asym > 1e-10:
        sys.exit("reduced mass matrix not symmetric; Cholesky not applicable")

    with tempfile.TemporaryDirectory(prefix="top_sympy_") as td:
        if args.keep_c:
            with open(args.keep_c, "w") as f:
                f.write(cg["src"])
        so, exe, gcc_ms = compile_c(cg["src"], td)
        log("gcc -O3 -march=native -shared -fPIC: %.1f ms" % gcc_ms)
        cfn = load_c(so)
        dp = ctypes.POINTER(ctypes.c_double)
        pbuf = np.ascontiguousarray(PVEC, dtype=float)
        xbuf = np.zeros(8)
        obuf = np.zeros(8)
        xp, pp, op = xbuf.ctypes.data_as(dp), pbuf.ctypes.data_as(dp), obuf.ctypes.data_as(dp)

        def cxdot(x):
            xbuf[:] = x
            cfn(xp, pp, 0.0, op)
            return obuf.copy()

        A = np.array([cxdot(s) for s in states])
        B = np.array([fl(s) for s in states])
        chk_l = rel_diff(A, B)
        log("check C vs lambdify (%d states): max rel diff %.3g" % (len(states), chk_l))
        if not chk_l < 1e-10:
            sys.exit("C xdot disagrees with lambdified xdot: %g" % chk_l)

        K, note = run_kanegen(states)
        chk_k = None
        if K is None:
            log("NOTE: " + note)
        else:
            chk_k = rel_diff(K, B)
            log("check kanegen vs SymPy (%d states): max rel diff %.3g" % (len(states), chk_k))
            if not chk_k < 1e-9:
                for s, a, b in zip(states, K, B):
                    log("  state  ", fmt(s))
                    log("  kanegen", fmt(a))
                    log("  sympy  ", fmt(b))
                log("FAIL: kanegen disagrees with SymPy beyond 1e-9")

        pr = subprocess.run([exe, str(args.calls), "5"], capture_output=True, text=True, check=True)
        med_ns, best_ns, _ = pr.stdout.split()
        c_ns = float(med_ns)
        log("C xdot: %.1f ns/call (median of 5 x %d calls; best %s)" % (c_ns, args.calls, best_ns))

        from scipy.integrate import solve_ivp
        nfev = [0]

        def rhs(t, y):
            xbuf[:] = y
            cfn(xp, pp, 0.0, op)
            return obuf.copy()

        # best of 3, as kanegen's side reports its best run
        runs = []
        for _ in range(3):
            t0 = time.perf_counter()
            sol = solve_ivp(rhs, (0.0, 30.0), CASE3, method="DOP853", rtol=1e-10, atol=1e-10)
            runs.append(time.perf_counter() - t0)
        scipy_s = min(runs)
        log("scipy DOP853 Case 3 30 s: %.3f s best of 3 (%s; nfev %d, status %d); final state %s"
            % (scipy_s, ", ".join("%.3f" % r for r in runs), sol.nfev, sol.status, fmt(sol.y[:, -1])))

    res = dict(derive_ms=md.derive_ms, reduce_ms=md.reduce_ms, cse_ms=cg["cse_ms"], cse_ops=cg["cse_ops"],
               emit_c_ms=cg["emit_c_ms"], gcc_ms=gcc_ms, c_xdot_ns=c_ns, scipy_case3_s=scipy_s,
               check_lambdify_max_rel=chk_l, check_kanegen_max_rel=chk_k)
    if args.json:
        print(json.dumps(res))
    else:
        for k, v in res.items():
            print("%-24s %s" % (k, v))
        print("\nsample bowl states -> xdot (%.17g):")
        for s in SAMPLE_STATES:
            print("x    ", fmt(s))
            print("xdot ", fmt(fl(s)))


def paper_flat_equations():
    """Eqs. (26)-(28) exactly as printed (h = 0). Returns (syms, [e26, e27, e28])."""
    q3, q4, u3, u4, u5, d3, d4, d5 = sp.symbols("q3 q4 u3 u4 u5 ud3 ud4 ud5", real=True)
    m, g, r1, r2, I1, I3 = sp.symbols("m g r1 r2 I1 I3", real=True)
    c3, s3, c4, s4 = sp.cos(q3), sp.sin(q3), sp.cos(q4), sp.sin(q4)
    A = (u3**2 * c3 * c4 + u4**2 * c3 * c4 + c4 * d3 * s3 + c3 * d4 * s4 - 2 * u3 * u4 * s3 * s4)
    Bx = (-(r1 * (u4 * u5 * c4 + d3 + d5 * s4))
          + r2 * (-(c3 * c4 * d3) + u3**2 * c4 * s3 + u4**2 * c4 * s3 + 2 * u3 * u4 * c3 * s4
                  + d4 * s3 * s4))
    Cy = (r2 * c4 * d4 - r2 * u4**2 * s4
          + r1 * (-(u3 * u5 * c3 * c4) + c3 * d4 - u3 * u4 * s3 - c4 * d5 * s3 + u4 * u5 * s3 * s4))
    e26 = (g * m * r2 * c4 * s3
           - c4 * (I3 * u4 * u5 + I1 * c4 * d3 - 2 * I1 * u3 * u4 * s4 + I3 * u3 * u4 * s4)
           - I3 * s4 * (u3 * u4 * c4 + d5 + d3 * s4)
           - m * r2**2 * c4 * s3 * A
           - m * (-r1 - r2 * c3 * c4) * Bx)
    e27 = (I1 * u3 * u5 * c4 - I1 * u3 * u5 * c4**3 + I3 * u3 * u5 * c4**3
           - I1 * d4 + g * m * r2 * c3 * s4
           + (-I1 + I3) * u3 * u5 * c4 * s4**2
           - m * r2**2 * c3 * s4 * A
           - m * (r1 * c3 + r2 * c4) * Cy
           - m * r2 * s3 * s4 * Bx
           + ((-I1 + I3) * u3**2 * sp.sin(2 * q4)) / 2)
    e28 = (-(I3 * (u3 * u4 * c4 + d5 + d3 * s4))
           + m * r1 * c4 * s3 * Cy
           + m * r1 * s4 * Bx)
    q1d = r1 * u4 * c3 - r1 * u5 * c4 * s3          # (24)
    q2d = -(r1 * u3) - r1 * u5 * s4                 # (25)
    syms = (q3, q4, u3, u4, u5, d3, d4, d5, m, g, r1, r2, I1, I3)
    return syms, [e26, e27, e28], [q1d, q2d]


def mode_verify(args):
    out = []
    # ---- flat surface vs paper eqs. (24)-(28) -------------------------------
    md = derive(surface_expr("flat"))
    f = lambdify_xdot(md)
    syms, eqs, kin = paper_flat_equations()
    q3, q4, u3, u4, u5, d3, d4, d5 = syms[:8]
    fe = [sp.lambdify(syms, e, "numpy") for e in eqs]
    fk = [sp.lambdify(syms, e, "numpy") for e in kin]
    # per-term magnitudes for a relative measure
    fterms = [[sp.lambdify(syms, tm, "numpy") for tm in sp.Add.make_args(sp.expand(e))] for e in eqs]
    S = random_states(200, seed=3)
    S[:, 0:2] = np.random.default_rng(5).uniform(-3, 3, (200, 2))
    max_abs = [0.0, 0.0, 0.0]
    max_rel = [0.0, 0.0, 0.0]
    max_kin = 0.0
    for s in S:
        xd = f(s)
        a = (s[2], s[3], s[5], s[6], s[7], xd[5], xd[6], xd[7], *PVEC)
        for i in range(3):
            r = abs(float(fe[i](*a)))
            sc = sum(abs(float(tf(*a))) for tf in fterms[i])
            max_abs[i] = max(max_abs[i], r)
            max_rel[i] = max(max_rel[i], r / sc)
        kd = np.array([float(fk[0](*a)), float(fk[1](*a))])
        max_kin = max(max_kin, rel_diff(kd, xd[:2]))
    out.append("flat surface, 200 random states, my xdot substituted into the paper's printed eqs:")
    out.append("  (24),(25) q1', q2': max rel diff %.3g" % max_kin)
    for i, nm in enumerate(["(26)", "(27)", "(28)"]):
        out.append("  %s residual: max abs %.3g, max rel (|res| / sum|terms|) %.3g"
                   % (nm, max_abs[i], max_rel[i]))

    # symbolic comparison term by term: my (Fr + Fr*) with u1', u2', u1, u2
    # eliminated, vs the printed equations
    qS, uS, sub = plain_symbols(md)
    t = dynamicsymbols._t
    udots = [u.diff(t) for u in md.us]
    kane = md.kane
    # my Kane equations (3 rows): MM5[:3] u' - F5[:3] = 0 with u_dep' from constraints
    ud_syms = sp.symbols("ud1:6", real=True)
    K = md.MM5[:3, :]
    Fd = md.F5[:3, :]
    A = md.MM5[3:, :]
    Fa = md.F5[3:, :]
    uvec = sp.Matrix([ud_syms[2], ud_syms[3], ud_syms[4]])
    uddep = A[:, 3:].LUsolve(Fa - A[:, :3] * uvec)
    # Fr + Fr* = F - K u'  (KanesMethod: mass_matrix u' = forcing)
    mine = Fd - K[:, :3] * uvec - K[:, 3:] * uddep
    mine = mine.xreplace({md.us[0]: md.udep[0], md.us[1]: md.udep[1], md.tau: 0})
    mine = to_plain(mine, sub)
    rep = {qS[2]: q3, qS[3]: q4, uS[2]: u3, uS[3]: u4, uS[4]: u5,
           ud_syms[2]: d3, ud_syms[3]: d4, ud_syms[4]: d5}
    for a, b in zip(md.par, syms[8:]):
        rep[a] = b
    mine = mine.xreplace(rep)
    out.append("symbolic: printed eq minus my Fr+Fr* (tau = 0), expand_trig + expand + trigsimp:")
    for i, nm in enumerate(["(26)", "(27)", "(28)"]):
        d = sp.expand(sp.expand_trig(eqs[i] - mine[i]))
        if d != 0:
            d = sp.trigsimp(d)
        if d == 0:
            out.append("  %s: identical to my Kane equation %d (difference simplifies to 0)" % (nm, i + 3))
        else:
            out.append("  %s differs from my Kane equation %d: printed - mine = %s" % (nm, i + 3, d))

    # ---- energy conservation on the bowl -------------------------------------
    md = derive(surface_expr("bowl"))
    f = lambdify_xdot(md)
    en = energy_function(md)
    from scipy.integrate import solve_ivp
    t0 = time.perf_counter()
    sol = solve_ivp(lambda tt, y: f(y), (0.0, 2.0), CASE3, method="DOP853", rtol=1e-12,
                    atol=1e-12, dense_output=False, t_eval=np.linspace(0, 2, 201))
    el = time.perf_counter() - t0
    E = np.array([en(y) for y in sol.y.T])
    drift = float(np.max(np.abs(E - E[0])) / abs(E[0]))
    out.append("energy (bowl, Case 3, 2 s, DOP853 rtol=atol=1e-12, lambdified xdot, %.1f s):"
               % el)
    out.append("  E0 = %.17g erg, max |E-E0|/|E0| = %.3g (final %.3g)"
               % (E[0], drift, abs(E[-1] - E[0]) / abs(E[0])))
    print("\n".join(out))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="mode", required=True)
    a = sub.add_parser("xdot", help="stdin states -> xdot")
    a.add_argument("--surface", default="bowl",
                   help="bowl | flat | paraboloid | sympy expression in x, y")
    a.add_argument("--tau", type=float, default=0.0, help="constant torque tau*d3 on E")
    b = sub.add_parser("bench", help="benchmark (bowl)")
    b.add_argument("--json", action="store_true")
    b.add_argument("--calls", type=int, default=1000000)
    b.add_argument("--repeat", type=int, default=3,
                   help="derive+cse repetitions (sympy cache cleared each time); min reported")
    b.add_argument("--keep-c", default=None, help="also write the generated C to this path")
    sub.add_parser("verify", help="flat-surface check vs paper eqs (24)-(28) and energy drift")
    args = ap.parse_args()
    {"xdot": mode_xdot, "bench": mode_bench, "verify": mode_verify}[args.mode](args)


if __name__ == "__main__":
    main()
