#!/usr/bin/env python3
"""Independent SymPy model of the Whipple bicycle (Meijaard et al. 2007), in
the same coordinates as kanegen's `systems::bicycle`, derived with
sympy.physics.mechanics.KanesMethod: a timing baseline for the derivation,
and a check of kanegen's nonlinear accelerations at a consistent state.

Model (docs/bicycle.md): x forward, y right, z down. Y = N rotated by yaw
about z, A = Y by lean about x, B = A by pitch about y, Bs = B by lambda
about y (z along the steer axis), H = Bs by steer about z, Hp = H by
-lambda about y; rear wheel R = A by rear_spin about y, front wheel
F = H by front_spin about y. Independent speeds lean_rate, steer_rate, v
(rear contact speed: x' = v cos yaw, y' = v sin yaw, rear_spin' = -v/rR);
dependent yaw_rate, pitch_rate, front_rate from the front contact's
material-point velocity (yawed x, y and z components; z is the velocity
form of the configuration constraint, the front contact's height, with
pitch dependent). Parameters: the benchmark's Table 1.

Modes:
  bench [--repeat K] [--json]   time KanesMethod + kanes_equations (min of K,
                                SymPy cache cleared before each); then check
                                the accelerations against `kanegen xdot
                                --system bicycle` ($KANEGEN or
                                target/release/kanegen) at a consistent state.
  linearize [--speed V] [--solver LU] [--timeout S] [--implicit]
            [--vc-order xyz|yzx] [--json]
                                SymPy's own KanesMethod.linearize(A_and_B=True,
                                op_point=..., linear_solver=..., simplify=False)
                                at upright straight running (every angle and
                                rate 0 but v; pitch 0, which the configuration
                                constraint confirms), timed under a wall-clock
                                limit (SIGALRM: "did not finish in S s"); then
                                the benchmark parameters (exact, lam = pi/10,
                                evalf to 30 digits), A reduced to lean, steer
                                and their rates, numpy's eigenvalues against
                                Table 2 and `kanegen eig --system bicycle`.
                                --implicit: A_and_B=False (M, A symbolic, M^-1 A
                                numerically); --vc-order yzx: the velocity
                                constraints reordered (see derive).
"""

import argparse
import cmath
import ctypes
import math
import signal
import json
import os
import subprocess
import sys
import tempfile
import time

import sympy as sm
import sympy.physics.mechanics as me
from sympy.core.cache import clear_cache
from sympy.printing.c import C99CodePrinter

PARAMS = dict(w=1.02, c=0.08, lam=sm.pi / 10, g=9.81, rR=0.3, mR=2.0, IRxx=0.0603,
              IRyy=0.12, xB=0.3, zB=-0.9, mB=85.0, IBxx=9.2, IByy=11.0, IBzz=2.8,
              IBxz=2.4, xH=0.9, zH=-0.7, mH=4.0, IHxx=0.05892, IHyy=0.06, IHzz=0.00708,
              IHxz=-0.00756, rF=0.35, mF=3.0, IFxx=0.1405, IFyy=0.28)


def derive(vc_order='xyz'):
    """The bicycle with KanesMethod. vc_order: the order of the front
    contact's velocity constraints (its yawed x, y, z components) against
    the dependent speeds (yaw_rate, pitch_rate, front_rate); 'yzx' puts
    each constraint against the speed it determines at upright (lateral
    rolling against yaw rate, height rate against pitch rate, longitudinal
    rolling against front wheel rate), as kanegen orders them, so SymPy's
    symbolic LU (which pivots only on structural zeros) has no pivot that
    vanishes there."""
    q = me.dynamicsymbols('x y yaw lean pitch steer rear_spin front_spin')
    x, y, yaw, lean, pitch, steer, rsp, fsp = q
    ul, us, v, uy, up, uf = me.dynamicsymbols('lean_rate steer_rate v yaw_rate pitch_rate front_rate')
    p = {k: sm.Symbol(k) for k in PARAMS}
    w, c, lam, g, rR, rF = (p[k] for k in ('w', 'c', 'lam', 'g', 'rR', 'rF'))
    N = me.ReferenceFrame('N')
    Y = N.orientnew('Y', 'Axis', [yaw, N.z])
    A = Y.orientnew('A', 'Axis', [lean, Y.x])
    B = A.orientnew('B', 'Axis', [pitch, A.y])
    Bs = B.orientnew('Bs', 'Axis', [lam, B.y])
    H = Bs.orientnew('H', 'Axis', [steer, Bs.z])
    Hp = H.orientnew('Hp', 'Axis', [-lam, H.y])
    R = A.orientnew('R', 'Axis', [rsp, A.y])
    F = H.orientnew('F', 'Axis', [fsp, H.y])
    Y.set_ang_vel(N, uy * N.z)
    A.set_ang_vel(Y, ul * Y.x)
    B.set_ang_vel(A, up * A.y)
    Bs.set_ang_vel(B, 0)
    H.set_ang_vel(Bs, us * Bs.z)
    Hp.set_ang_vel(H, 0)
    R.set_ang_vel(A, -v / rR * A.y)
    F.set_ang_vel(H, uf * H.y)
    # geometry (reference configuration): S on the steer axis, nearest the
    # front wheel centre
    t = -(c * sm.sin(lam) + rF * sm.cos(lam))
    sx = w + c + t * sm.sin(lam)
    O = me.Point('O')
    O.set_vel(N, 0)
    P = O.locatenew('P', x * N.x + y * N.y)        # rear contact (geometric)
    Pm = me.Point('Pm')                             # rear wheel's material point there
    Pm.set_vel(N, 0)
    Ro = P.locatenew('Ro', -rR * A.z)
    Pm.set_pos(P, 0)
    Ro.set_vel(N, R.ang_vel_in(N).cross(Ro.pos_from(P)))
    Bo = Ro.locatenew('Bo', p['xB'] * B.x + (p['zB'] + rR) * B.z)
    S = Ro.locatenew('S', sx * B.x + (t * sm.cos(lam) + rR) * B.z)
    Ho = S.locatenew('Ho', (p['xH'] - sx) * Hp.x + (p['zH'] - t * sm.cos(lam)) * Hp.z)
    Fo = S.locatenew('Fo', (-c - t * sm.sin(lam)) * Hp.x + (-rF - t * sm.cos(lam)) * Hp.z)
    Bo.v2pt_theory(Ro, N, B)
    S.v2pt_theory(Ro, N, B)
    Ho.v2pt_theory(S, N, H)
    Fo.v2pt_theory(S, N, H)
    h2z = H.y.dot(Y.z)
    down = (Y.z - h2z * H.y) / sm.sqrt(1 - h2z**2)
    Fc = Fo.locatenew('Fc', rF * down)
    Fc.v2pt_theory(Fo, N, F)
    height = Fc.pos_from(P).dot(Y.z)
    vc = [Fc.vel(N).dot(Y.x), Fc.vel(N).dot(Y.y), Fc.vel(N).dot(Y.z)]
    vc = [vc['xyz'.index(ax)] for ax in vc_order]
    kd = [x.diff() - v * sm.cos(yaw), y.diff() - v * sm.sin(yaw), yaw.diff() - uy,
          lean.diff() - ul, pitch.diff() - up, steer.diff() - us, rsp.diff() + v / rR,
          fsp.diff() - uf]
    I = me.inertia
    bodies = [
        me.RigidBody('R', Ro, R, p['mR'], (I(A, p['IRxx'], p['IRyy'], p['IRxx']), Ro)),
        me.RigidBody('B', Bo, B, p['mB'], (I(B, p['IBxx'], p['IByy'], p['IBzz'], 0, 0, p['IBxz']), Bo)),
        me.RigidBody('H', Ho, H, p['mH'], (I(Hp, p['IHxx'], p['IHyy'], p['IHzz'], 0, 0, p['IHxz']), Ho)),
        me.RigidBody('F', Fo, F, p['mF'], (I(H, p['IFxx'], p['IFyy'], p['IFxx']), Fo)),
    ]
    loads = [(pt, m * g * N.z) for pt, m in ((Ro, p['mR']), (Bo, p['mB']), (Ho, p['mH']), (Fo, p['mF']))]
    km = me.KanesMethod(N, q_ind=[x, y, yaw, lean, steer, rsp, fsp], u_ind=[ul, us, v],
                        kd_eqs=kd, q_dependent=[pitch], configuration_constraints=[height],
                        u_dependent=[uy, up, uf], velocity_constraints=vc)
    km.kanes_equations(bodies, loads)
    return km, q, [ul, us, v, uy, up, uf], p, height, vc


def accelerations(km, q, u, p, height, vc, state):
    """u' of the independent speeds at a state (x..front_spin, lean_rate,
    steer_rate, v) with a consistent pitch, from SymPy's equations."""
    vals = {p[k]: float(sm.N(val)) for k, val in PARAMS.items()}
    qs = dict(zip(q, state[:8]))
    sub = {**vals, **qs, u[0]: state[8], u[1]: state[9], u[2]: state[10]}
    # dependent speeds from the velocity constraints (linear in them)
    A = sm.Matrix([[sm.diff(e, d) for d in u[3:]] for e in vc]).xreplace(sub)
    b = -sm.Matrix([e.xreplace({d: 0 for d in u[3:]}) for e in vc]).xreplace(sub)
    dep = A.evalf().LUsolve(b.evalf())
    sub.update(dict(zip(u[3:], dep)))
    M = km.mass_matrix.xreplace(sub).evalf()
    f = km.forcing.xreplace(sub).evalf()
    ud = M.LUsolve(f)
    return [float(ud[i]) for i in range(3)], float(height.xreplace(sub).evalf())


class FastPrinter(C99CodePrinter):
    """ccode with small integer powers as multiplications (as top_sympy.py)."""

    def _print_Pow(self, expr):
        b, e = expr.base, expr.exp
        if e.is_Integer and 2 <= abs(int(e)) <= 4:
            bs = self.parenthesize(b, 1000)
            prod = "*".join([bs] * abs(int(e)))
            return "(%s)" % prod if e > 0 else "(1.0/(%s))" % prod
        if e == sm.Rational(1, 2):
            return "sqrt(%s)" % self._print(b)
        if e == sm.Rational(-1, 2):
            return "(1.0/sqrt(%s))" % self._print(b)
        return super()._print_Pow(expr)


SOLVE = r"""
static void solve(int n, double *a, double *b) { /* Gaussian elimination, partial pivoting */
  for (int k = 0; k < n; k++) {
    int piv = k;
    for (int r = k + 1; r < n; r++) if (fabs(a[r*n+k]) > fabs(a[piv*n+k])) piv = r;
    if (piv != k) { for (int c = 0; c < n; c++) { double t = a[k*n+c]; a[k*n+c] = a[piv*n+c]; a[piv*n+c] = t; }
                    double t = b[k]; b[k] = b[piv]; b[piv] = t; }
    for (int r = k + 1; r < n; r++) { double f = a[r*n+k] / a[k*n+k];
      for (int c = k; c < n; c++) a[r*n+c] -= f * a[k*n+c]; b[r] -= f * b[k]; }
  }
  for (int k = n - 1; k >= 0; k--) { double s = b[k];
    for (int c = k + 1; c < n; c++) s -= a[k*n+c] * b[c]; b[k] = s / a[k*n+k]; }
}
"""

HARNESS = r"""
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
void xdot(const double *x, const double *p, double *out);
#define NS 1024
static double X[NS][11];
int main(int argc, char **argv) {
  long n = argc > 1 ? atol(argv[1]) : 1000000;
  const double p[26] = {PARAMS};
  for (int i = 0; i < NS; i++) { double s = i / 1024.0;
    double v[11] = {0.1*s, -0.2*s, 0.3 - s, 0.2*(s - 0.5), -1e-3*s, 0.3*(0.5 - s), s, -s, 0.5 - s, s - 0.4, 2.0 + 4.0*s};
    for (int k = 0; k < 11; k++) X[i][k] = v[k]; }
  double out[11], acc = 0.0, times[5];
  for (long i = 0; i < 20000; i++) { xdot(X[i & (NS - 1)], p, out); acc += out[8]; }
  for (int r = 0; r < 5; r++) {
    struct timespec t0, t1;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    for (long i = 0; i < n; i++) { xdot(X[i & (NS - 1)], p, out); acc += out[8] + out[9] + out[10]; }
    clock_gettime(CLOCK_MONOTONIC, &t1);
    times[r] = ((t1.tv_sec - t0.tv_sec) * 1e9 + (t1.tv_nsec - t0.tv_nsec)) / (double)n;
  }
  for (int i = 0; i < 5; i++) for (int j = i + 1; j < 5; j++)
    if (times[j] < times[i]) { double t = times[i]; times[i] = times[j]; times[j] = t; }
  printf("%.3f %.17g\n", times[2], acc);
  return 0;
}
"""


def build_c(km, q, u, p, vc):
    """CSE + C for void xdot(const double *x, const double *p, double *out):
    the dependent speeds from the velocity constraints (3x3, solved in C),
    then the 6x6 mass_matrix / forcing of KanesMethod (3 Kane rows and 3
    acceleration-constraint rows, solved in C)."""
    xs = sm.symbols('x0:11')
    ps = sm.symbols('p0:26')
    ud = sm.symbols('ud0:3')
    names = list(PARAMS)
    rep = {**dict(zip(q, xs[:8])), u[0]: xs[8], u[1]: xs[9], u[2]: xs[10],
           **dict(zip(u[3:], ud)), **{p[k]: ps[i] for i, k in enumerate(names)}}
    A = [sm.diff(e, d).xreplace(rep) for e in vc for d in u[3:]]
    b = [(-e.xreplace({d: 0 for d in u[3:]})).xreplace(rep) for e in vc]
    M = [e.xreplace(rep) for e in km.mass_matrix]
    f = [e.xreplace(rep) for e in km.forcing]
    t0 = time.perf_counter()
    r1, e1 = sm.cse(A + b, symbols=sm.numbered_symbols('s'))
    r2, e2 = sm.cse(M + f, symbols=sm.numbered_symbols('t'))
    cse_s = time.perf_counter() - t0
    ops = sum(sm.count_ops(v) for _, v in r1 + r2) + sum(sm.count_ops(e) for e in e1 + e2)
    t0 = time.perf_counter()
    pr = FastPrinter()
    L = ['#include <math.h>', SOLVE, 'void xdot(const double *x, const double *p, double *out) {']
    L += ['  const double x%d = x[%d];' % (i, i) for i in range(11)]
    L += ['  const double p%d = p[%d];' % (i, i) for i in range(26)]
    L += ['  const double %s = %s;' % (k, pr.doprint(v)) for k, v in r1]
    L += ['  double A[9] = {%s};' % ', '.join(pr.doprint(e) for e in e1[:9])]
    L += ['  double b[3] = {%s};' % ', '.join(pr.doprint(e) for e in e1[9:])]
    L += ['  solve(3, A, b);', '  const double ud0 = b[0], ud1 = b[1], ud2 = b[2];']
    L += ['  const double %s = %s;' % (k, pr.doprint(v)) for k, v in r2]
    L += ['  double M[36] = {%s};' % ', '.join(pr.doprint(e) for e in e2[:36])]
    L += ['  double f[6] = {%s};' % ', '.join(pr.doprint(e) for e in e2[36:])]
    L += ['  solve(6, M, f);']
    L += ['  out[0] = x10*cos(x2); out[1] = x10*sin(x2); out[2] = ud0; out[3] = x8; out[4] = ud1;',
          '  out[5] = x9; out[6] = -x10/p4; out[7] = ud2; out[8] = f[0]; out[9] = f[1]; out[10] = f[2];', '}']
    src = '\n'.join(L) + '\n'
    emit_s = time.perf_counter() - t0
    return src, cse_s, emit_s, ops


def c_bench(src, state, pvals):
    d = tempfile.mkdtemp()
    c = os.path.join(d, 'xdot.c')
    open(c, 'w').write(src)
    so = os.path.join(d, 'libxdot.so')
    t0 = time.perf_counter()
    subprocess.run(['gcc', '-O3', '-march=native', '-shared', '-fPIC', '-o', so, c, '-lm'], check=True)
    gcc_s = time.perf_counter() - t0
    h = os.path.join(d, 'harness.c')
    open(h, 'w').write(HARNESS.replace('PARAMS', ', '.join(repr(v) for v in pvals)))
    exe = os.path.join(d, 'timeit')
    subprocess.run(['gcc', '-O3', '-march=native', '-o', exe, h, c, '-lm'], check=True)
    ns = float(subprocess.run([exe], capture_output=True, text=True, check=True).stdout.split()[0])
    lib = ctypes.CDLL(so)
    dp = ctypes.POINTER(ctypes.c_double)
    lib.xdot.argtypes = [dp, dp, dp]
    xa = (ctypes.c_double * 11)(*state)
    pa = (ctypes.c_double * 26)(*pvals)
    out = (ctypes.c_double * 11)()
    lib.xdot(xa, pa, out)
    return gcc_s, ns, list(out)


# Table 2 of Meijaard et al. (2007) at v = 5 m/s (as runtime/tests/bicycle.rs)
TABLE2 = {5.0: [complex(-14.07838969279822, 0), complex(-0.77534188219585, -4.46486771378823),
                complex(-0.77534188219585, 4.46486771378823), complex(-0.32286642900409, 0)]}


class Timeout(Exception):
    pass


def _alarm(signum, frame):
    raise Timeout()


def match_eigs(ours, ref):
    """Largest |difference| over a best pairing (greedy on the sorted lists
    is enough for 4 well-separated values; a NaN makes it NaN)."""
    ours, ref = list(ours), list(ref)
    if any(cmath.isnan(z) or cmath.isinf(z) for z in ours):
        return float('nan')
    worst = 0.0
    for r in ref:
        j = min(range(len(ours)), key=lambda k: abs(ours[k] - r))
        worst = max(worst, abs(ours.pop(j) - r))
    return worst


def kanegen_eig(speed):
    exe = os.environ.get('KANEGEN', 'target/release/kanegen')
    if not os.path.exists(exe):
        return None
    t0 = time.perf_counter()
    run = subprocess.run([exe, 'eig', '--system', 'bicycle', '--speeds', repr(speed), '--json'],
                         capture_output=True, text=True, check=True)
    wall = time.perf_counter() - t0
    e = json.loads(run.stdout)['eigenvalues'][0]
    return wall, [complex(re, im) for re, im in e]


def linearize_mode(a):
    import numpy as np
    out = {'sympy': sm.__version__, 'speed': a.speed, 'solver': a.solver, 'A_and_B': not a.implicit,
           'vc_order': a.vc_order,
           'timeout_s': a.timeout}
    t0 = time.perf_counter()
    km, q, u, p, height, vc = derive(a.vc_order)
    out['derive_s'] = time.perf_counter() - t0
    x, y, yaw, lean, pitch, steer, rsp, fsp = q
    ul, us, v, uy, up, uf = u
    rF, rR = p['rF'], p['rR']
    # the operating point: upright, straight, at speed V; the dependent
    # speeds from the velocity constraints (front_rate = -V/rF)
    qop = {qi: 0 for qi in q}
    uop = {ul: 0, us: 0, v: a.speed, uy: 0, up: 0, uf: -a.speed / rF}
    qdop = {x.diff(): a.speed, y.diff(): 0, yaw.diff(): 0, lean.diff(): 0, pitch.diff(): 0,
            steer.diff(): 0, rsp.diff(): -a.speed / rR, fsp.diff(): -a.speed / rF}
    udop = {ui.diff(): 0 for ui in u}
    h0 = sm.simplify(height.xreplace(qop))
    out['height_at_op'] = str(h0)
    out['vc_at_op'] = [str(sm.simplify(e.xreplace({**qop, **uop}).doit())) for e in vc]
    signal.signal(signal.SIGALRM, _alarm)
    signal.alarm(int(a.timeout))
    t0 = time.perf_counter()
    try:
        if a.implicit:
            # what KanesMethod.linearize does, with A_and_B=False: M, A
            # symbolic, M^-1 A (and perm_mat.T) numerically below
            lz = km.to_linearizer(linear_solver=a.solver)
            Mi, A, B = lz.linearize(op_point=[qop, uop, qdop, udop], A_and_B=False, simplify=False)
            r = lz.r
        else:
            A, B, r = km.linearize(A_and_B=True, op_point=[qop, uop, qdop, udop],
                                   linear_solver=a.solver, simplify=False)
    except Timeout:
        out['linearize_s'] = time.perf_counter() - t0
        out['finished'] = False
        out['result'] = 'did not finish in %d s' % a.timeout
        return out
    finally:
        signal.alarm(0)
    out['linearize_s'] = time.perf_counter() - t0
    out['finished'] = True
    out['A_shape'] = list(A.shape)
    out['inputs'] = [str(ri) for ri in r]
    states = list(km.q[:7]) + list(km.u[:3])  # x = [q_ind, u_ind]
    out['states'] = [str(s_) for s_ in states]
    keep = [states.index(s_) for s_ in (lean, steer, ul, us)]
    # the benchmark parameters, exactly (lam = pi/10), then 30-digit evalf
    t0 = time.perf_counter()
    exact = {p[k]: (val if not isinstance(val, float) else sm.Rational(repr(val))) for k, val in PARAMS.items()}
    An = A.xreplace(exact)
    out['free_symbols_after_params'] = sorted(str(s_) for s_ in An.free_symbols)
    bad = []
    out['nonfinite_entries'] = 0
    Af = np.zeros(A.shape, dtype=complex)
    for i in range(A.shape[0]):
        for j in range(A.shape[1]):
            e = An[i, j]
            try:
                val = complex(e.evalf(30)) if e.is_number else complex('nan')
            except (TypeError, ValueError):
                val = complex('nan')
            if e.has(sm.zoo, sm.nan, sm.oo, -sm.oo) or not cmath.isfinite(val):
                bad.append([i, j, str(e)[:80]])
            Af[i, j] = val
    out['nonfinite_entries'] = len(bad)
    if a.implicit:
        Mn = Mi.xreplace(exact)
        Mf = np.array([[complex(e.evalf(30)) if e.is_number else complex('nan') for e in Mn.row(i)]
                       for i in range(Mn.shape[0])])
        P = np.array(lz.perm_mat.tolist(), dtype=float)
        out['implicit_M_shape'] = list(Mn.shape)
        out['implicit_M_nonfinite'] = int(np.sum(~np.isfinite(Mf)))
        out['implicit_M_nan_examples'] = [[i, j, str(Mi[i, j])[:80]] for i in range(Mf.shape[0])
                                          for j in range(Mf.shape[1]) if not np.isfinite(Mf[i, j])][:6]
        out['implicit_A_nan_examples'] = bad[:6]
        out['implicit_A_nonfinite'] = len(bad)
        bad = []
        if np.all(np.isfinite(Mf)) and np.all(np.isfinite(Af)):
            Af = P.T @ np.linalg.solve(Mf.real, Af.real)
        else:
            Af = np.full((P.shape[1], P.shape[1]), np.nan)
            bad.append('M or A non-finite')
        out['nonfinite_entries'] = len(bad)
    out['params_evalf_s'] = time.perf_counter() - t0
    out['nonfinite_examples'] = bad[:6]
    sub = Af[np.ix_(keep, keep)]
    out['A_lean_steer'] = [[z.real for z in row] for row in sub]
    # coupling of the set-aside states into lean/steer rows (should be 0)
    others = [k for k in range(Af.shape[0]) if k not in keep]
    out['max_abs_coupling_from_other_states'] = float(np.max(np.abs(Af[np.ix_(keep, others)]))) \
        if np.all(np.isfinite(Af)) else float('nan')
    if np.all(np.isfinite(sub)):
        ev = sorted(np.linalg.eigvals(sub.real).tolist(), key=lambda z: (z.real, z.imag))
        out['eigenvalues'] = [[z.real, z.imag] for z in ev]
        if a.speed in TABLE2:
            out['max_abs_diff_vs_table2'] = match_eigs(ev, TABLE2[a.speed])
    else:
        out['eigenvalues'] = None
        out['result'] = 'A has non-finite entries at the benchmark parameters'
    ke = kanegen_eig(a.speed)
    if ke is not None:
        wall, kev = ke
        out['kanegen_eig_wall_s'] = wall
        out['kanegen_eigenvalues'] = [[z.real, z.imag] for z in kev]
        if a.speed in TABLE2:
            out['kanegen_max_abs_diff_vs_table2'] = match_eigs(kev, TABLE2[a.speed])
        if out.get('eigenvalues'):
            out['max_abs_diff_vs_kanegen'] = match_eigs([complex(*z) for z in out['eigenvalues']], kev)
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('mode', choices=['bench', 'linearize'])
    ap.add_argument('--repeat', type=int, default=3)
    ap.add_argument('--json', action='store_true')
    ap.add_argument('--speed', type=float, default=5.0)
    ap.add_argument('--solver', default='LU', help="linear_solver for KanesMethod.linearize ('LU', 'CRAMER', ...)")
    ap.add_argument('--vc-order', default='xyz', choices=['xyz', 'yzx'],
                    help="order of the front contact's velocity constraints (see derive)")
    ap.add_argument('--implicit', action='store_true',
                    help='A_and_B=False (M, A symbolic; M^-1 A numerically at the parameters)')
    ap.add_argument('--timeout', type=float, default=900, help='wall-clock limit on linearize, s')
    a = ap.parse_args()
    if a.mode == 'linearize':
        out = linearize_mode(a)
        if a.json:
            print(json.dumps(out))
        else:
            for k, val in out.items():
                print(f'{k}: {val}')
        return 0
    times = []
    for _ in range(a.repeat):
        clear_cache()
        t0 = time.perf_counter()
        km, q, u, p, height, vc = derive()
        times.append(time.perf_counter() - t0)
    out = {'sympy': sm.__version__, 'derive_s': min(times), 'derive_all_s': times}
    # a consistent state from kanegen (its pitch solved by Newton's method)
    exe = os.environ.get('KANEGEN', 'target/release/kanegen')
    if os.path.exists(exe):
        state = [0.3, -0.2, 0.4, 0.1, 0.0, 0.05, 0.7, -0.3, 0.3, -0.2, 4.6]
        run = subprocess.run([exe, 'simulate', '--system', 'bicycle', '--x0',
                              ','.join(map(str, state)), '--duration', '1e-9', '--at', '0'],
                             capture_output=True, text=True, check=True)
        row = [float(v) for v in run.stdout.splitlines()[1].split(',')]
        state = row[1:12]
        xd = subprocess.run([exe, 'xdot', '--system', 'bicycle'], input=' '.join(map(repr, state)),
                            capture_output=True, text=True, check=True)
        ours = [float(v) for v in xd.stdout.split()][8:11]
        theirs, h = accelerations(km, q, u, p, height, vc, state)
        out['check_state'] = state
        out['kanegen_udot'] = ours
        out['sympy_udot'] = theirs
        out['sympy_height'] = h
        out['max_rel_diff'] = max(abs(x - y) / max(1e-12, abs(y)) for x, y in zip(ours, theirs))
        src, cse_s, emit_s, ops = build_c(km, q, u, p, vc)
        pvals = [float(sm.N(v)) for v in PARAMS.values()]
        gcc_s, ns, c_out = c_bench(src, state, pvals)
        out.update(cse_s=cse_s, cse_ops=int(ops), emit_c_s=emit_s, gcc_s=gcc_s, c_xdot_ns=ns,
                   c_udot=c_out[8:11],
                   c_max_rel_diff=max(abs(x - y) / max(1e-12, abs(y)) for x, y in zip(c_out[8:11], theirs)))
    if a.json:
        print(json.dumps(out))
    else:
        for k, v in out.items():
            print(f'{k}: {v}')


if __name__ == '__main__':
    sys.exit(main())
