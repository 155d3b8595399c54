"""Reference numbers for codegen/tests/autolev_pydy.rs, from SymPy's own
translation of each Autolev file (the .py beside the .al, as SymPy 1.14
ships it), run by hand:

    cd codegen/tests/data/autolev && python3 reference.py

It writes reference.json (committed). Needs sympy 1.14, numpy and mpmath;
not pydy: two fixes are made to the translated scripts (docs/autolev.md lists
them): (1) each is run up to (not including) its `from pydy.system
import System` line, the simulation SymPy appends, which needs pydy and
changes nothing in the equations; (2) see run_translation. The equations are then SymPy's
KanesMethod's: xdot = mass_matrix_full^-1 forcing_full, evaluated at
seeded random states and parameters with 30-digit arithmetic (mpmath), so
the reference is exact to well below the 1e-12 the test asks of kanegen.
"""

import ast
import json
import re
import random

import mpmath
import sympy as sm
from sympy.core.function import AppliedUndef
import sympy.physics.mechanics as me

mpmath.mp.dps = 30

CASES = 5
FILES = ["chaos_pendulum", "double_pendulum", "mass_spring_damper", "non_min_pendulum"]


def run_translation(name):
    env = {}
    exec(compile(fixed_source(name), name + ".py", "exec"), env)
    return env


def fixed_source(name):
    src = open(name + ".py").read()
    cut = src.find("from pydy.system import System")
    if cut >= 0:
        src = src[:cut]
    # fix 2: `dynamicsymbols('q1_ q2_', 1)` names the derivatives of new
    # functions q1_(t), q2_(t), not of q1(t), q2(t): the kinematic equations
    # then do not contain q1', and KanesMethod raises
    # NonInvertibleMatrixError. Dropping the trailing underscores makes them
    # the derivatives of the coordinates, as the Autolev file means.
    src = re.sub(
        r"dynamicsymbols\('([^']*)', (\d)\)",
        lambda m: "dynamicsymbols('"
        + " ".join(w.rstrip("_") for w in m.group(1).split())
        + "', "
        + m.group(2)
        + ")",
        src,
    )
    return src


def dyadic_history(name, var, frame):
    """Each dyadic value `var` takes, in order, as a 3x3 matrix on `frame`:
    the script run one statement at a time."""
    tree = ast.parse(fixed_source(name))
    env = {}
    out = []
    for node in tree.body:
        exec(compile(ast.Module([node], []), name + ".py", "exec"), env)
        if isinstance(node, (ast.Assign, ast.AugAssign)) and isinstance(env.get(var), me.Dyadic):
            targets = node.targets if isinstance(node, ast.Assign) else [node.target]
            if any(isinstance(t, ast.Name) and t.id == var for t in targets):
                out.append(env[var].to_matrix(env[frame]))
    return out


def plain(s):
    """The kanegen name of a SymPy symbol or dynamic symbol: u_q1_d (the
    speed SymPy makes for Q1'') is kanegen's q1_d."""
    n = s.name if hasattr(s, "name") else str(s.func)
    if n.startswith("u_") and n.endswith("_d"):
        n = n[2:]
    return n


def ranges(name, sym):
    n = plain(sym)
    if name == "non_min_pendulum" and n == "q1":
        return (0.5, 1.5)  # away from q1 = 0 (atan(q2/q1))
    return (-1.0, 1.0)


def main():
    out = {}
    for name in FILES:
        env = run_translation(name)
        kane = env["kane"]
        q = list(kane.q)
        u = list(kane.u)
        n_ind = len(kane._u) - len(kane._udep) if hasattr(kane, "_udep") else len(u)
        u_ind = [s for s in u if s not in list(getattr(kane, "_udep", []))]
        M = kane.mass_matrix_full
        F = kane.forcing_full
        t = me.dynamicsymbols._t
        free = (M.free_symbols | F.free_symbols) - {t}
        funcs = set()
        for e in list(M) + list(F):
            funcs |= {f for f in e.atoms(AppliedUndef) if f.args == (t,)}
        states = set(q) | set(u)
        specified = sorted((f for f in funcs if f not in states), key=lambda f: str(f.func))
        params = sorted(free, key=str)
        dummies = {f: sm.Dummy() for f in funcs}
        uses_t = any(t in e.xreplace(dummies).free_symbols for e in list(M) + list(F))
        rng = random.Random(24 + FILES.index(name))
        cases = []
        for _ in range(CASES):
            vals = {}
            x = {}
            for s in q + u_ind:
                lo, hi = ranges(name, s)
                v = rng.uniform(lo, hi)
                vals[s] = v
                x[plain(s)] = v
            p = {}
            for s in params:
                v = rng.uniform(0.5, 2.0)
                vals[s] = v
                p[str(s)] = v
            inp = {}
            for f in specified:
                v = rng.uniform(-1.0, 1.0)
                vals[f] = v
                inp[str(f.func)] = v
            if uses_t:
                v = rng.uniform(0.0, 3.0)
                vals[t] = v
                inp["t"] = v
            # dependent speeds are not given: solve the constraints for them
            sub = {k: sm.Float(repr(v), 30) for k, v in vals.items()}
            udep = list(getattr(kane, "_udep", []))
            if udep:
                sol = kane._Ars  # u_dep = Ars u_ind
                dep_vals = (sol.xreplace(sub) * sm.Matrix([sub[s] for s in u_ind])).evalf(30)
                for s, v in zip(udep, dep_vals):
                    sub[s] = v
            Mn = mpmath.matrix(M.xreplace(sub).evalf(30).tolist())
            Fn = mpmath.matrix(F.xreplace(sub).evalf(30).tolist())
            xd = mpmath.lu_solve(Mn, Fn)
            order = q + u
            xdot = {plain(s): float(xd[i]) for i, s in enumerate(order) if s in q or s in u_ind}
            cases.append({"x": x, "p": p, "inp": inp, "xdot": xdot})
        out[name] = {
            "state": [plain(s) for s in q + u_ind],
            "params": [str(s) for s in params],
            "inputs": [str(f.func) for f in specified] + (["t"] if uses_t else []),
            "cases": cases,
        }
        print(name, out[name]["state"], out[name]["params"], out[name]["inputs"])
    with open("reference.json", "w") as f:
        json.dump(out, f, indent=1, sort_keys=True)
        f.write("\n")


# The rule tests' quantities: name in SymPy's script -> the frame a vector
# is expressed in (None for scalars and matrices).
RULES = {
    "ruletest1": {"e1": None, "e2": None},
    "ruletest2": {"f1": None, "f2": None},
    "ruletest4": {
        "dcm": None,
        "m": None,
        "circle_area": None,
        "expr2": None,
        "expr3": None,
        "dyadic": "frame_a",
    },
    "ruletest8": {"u": "frame_a", "m": None, "b": "frame_a", "a": "frame_a"},
    "ruletest9": {"a_b_c": None, "yy": None, "m": None, "f": "frame_n"},
    "ruletest3": {"v3": "frame_n"},
}


def sym_name(e):
    """kanegen's name of a symbol, dynamic symbol or derivative."""
    t = me.dynamicsymbols._t
    if e == t:
        return "t"
    if isinstance(e, sm.Derivative):
        n = sum(c for v, c in e.variable_count)
        return str(e.expr.func) + "_" + "d" * n
    if isinstance(e, AppliedUndef):
        return str(e.func)
    return str(e)


def rules():
    out = {}
    t = me.dynamicsymbols._t
    for name, wanted in RULES.items():
        env = run_translation(name)
        rng = random.Random(124 + list(RULES).index(name))
        exprs = {}
        for k, frame in wanted.items():
            v = env[k]
            if frame is not None:
                v = v.to_matrix(env[frame])
            exprs[k] = sm.Matrix([v]) if not isinstance(v, sm.MatrixBase) else v
        if name == "ruletest8":
            # `a` is assigned seven dyadics (then a vector): each one
            for i, d in enumerate(dyadic_history(name, "a", "frame_a")):
                exprs["a_dyadic_%d" % (i + 1)] = d
        # every symbol, function of time and derivative, highest derivative first
        atoms = set()
        for m in exprs.values():
            for e in m:
                e = sm.sympify(e)
                atoms |= e.atoms(sm.Derivative) | e.atoms(AppliedUndef) | e.free_symbols
        atoms.discard(t)
        uses_t = False
        vals = {}
        for a in sorted(atoms, key=lambda a: sym_name(a)):
            vals[a] = rng.uniform(0.5, 2.0)
        for m in exprs.values():
            for e in m:
                e = sm.sympify(e)
                d = {a: sm.Dummy() for a in e.atoms(sm.Derivative) | e.atoms(AppliedUndef)}
                uses_t |= t in e.xreplace(d).free_symbols
        if uses_t:
            vals[t] = rng.uniform(0.5, 2.0)
        derivs = sorted((a for a in vals if isinstance(a, sm.Derivative)), key=lambda a: -len(sym_name(a)))
        rest = [a for a in vals if not isinstance(a, sm.Derivative)]
        q = {}
        for k, m in exprs.items():
            col = []
            for e in m:
                e = sm.sympify(e)
                e = e.xreplace({a: sm.Float(repr(vals[a]), 30) for a in derivs})
                e = e.xreplace({a: sm.Float(repr(vals[a]), 30) for a in rest if a != t})
                if t in vals:
                    e = e.xreplace({t: sm.Float(repr(vals[t]), 30)})
                col.append(float(sm.N(e, 30)))
            q[k] = col
        out[name] = {"symbols": {sym_name(a): v for a, v in vals.items()}, "quantities": q}
        print(name, out[name]["symbols"], {k: len(v) for k, v in q.items()})
    with open("ruletest_reference.json", "w") as f:
        json.dump(out, f, indent=1, sort_keys=True)
        f.write("\n")


if __name__ == "__main__":
    main()
    rules()
