"""Where the ops of an emitted ``xdot`` go (docs/urdf.md, "Size").

    python3 python/tests/pinocchio_urdf.py urdf panda > panda.urdf
    kanegen emit --system panda.urdf > panda.rs
    python3 peers/robots/ops.py panda.rs

Reads a module written by ``kanegen emit`` and counts, in ``xdot``, the
operations as ``kanegen emit --stats`` does (``+ - * /``, unary minus,
calls; ``sin_cos`` counts 2): in total, by kind, before the written-out
LDLᵀ solve (which starts at ``inv_d0``) and in it. The temporaries before
the solve are split into those only the mass matrix needs, only the
forcing, and both (the names of M's and f's entries are read from the
returns of ``mass_matrix`` and ``forcing``, which are the same tape);
then the ops of each entry's own dependency cone (a temporary counted in
every entry it feeds). Standard library only.
"""

import re
import sys
from collections import Counter

NUM = re.compile(r"\d+\.\d*(?:e[+-]?\d+)?|\d+e[+-]?\d+")
IDENT = re.compile(r"[A-Za-z_]\w*")


def body(text, name):
    i = text.index(f"pub fn {name}(")
    i = text.index("{", text.index("->", i))
    depth, j = 0, i
    while True:
        depth += text[j] == "{"
        depth -= text[j] == "}"
        j += 1
        if depth == 0:
            return text[i + 1 : j - 1]


def ops(expr):
    c = Counter()
    e = NUM.sub("N", expr.replace("->", "")).replace("::kanegen_runtime::math::", ".")
    for m in re.finditer(r"\.(\w+)\(", e):
        c[m.group(1)] += 2 if m.group(1) == "sin_cos" else 1
    e = re.sub(r"\.\w+\(", "(", e)
    for ch, k in (("+", "add"), ("-", "sub"), ("*", "mul"), ("/", "div")):
        c[k] += e.count(ch)
    return c


def statements(b):
    out = []
    for s in b.split(";"):
        s = s.strip()
        m = re.match(r"let\s+(\(?[\w\s,]+\)?)\s*(?::[^=]+)?=\s*(.*)$", s, re.S)
        if m:
            out.append((re.findall(r"\w+", m.group(1)), m.group(2)))
        elif s:
            out.append(([], s))
    return out


def is_input(e):
    return re.fullmatch(r"(x|p|inp)\[\d+\]", e.strip()) is not None


def total(b):
    return sum((ops(e) for _, e in statements(b) if not is_input(e)), Counter())


def fmt(c):
    kinds = ", ".join(f"{k} {v}" for k, v in sorted(c.items(), key=lambda kv: (-kv[1], kv[0])))
    return f"{sum(c.values()):6d} ops ({kinds})"


def returned(b):
    st = statements(b)
    alias = {n[0]: e.strip() for n, e in st if len(n) == 1 and IDENT.fullmatch(e.strip())}
    toks = re.findall(r"[A-Za-z_]\w*|-?\d+\.\d*(?:e[+-]?\d+)?", st[-1][1])
    return [alias.get(t, t) for t in toks]


def main(path):
    text = open(path).read()
    x = body(text, "xdot")
    k = x.rfind(";", 0, x.index("inv_d0")) + 1
    print("xdot          ", fmt(total(x)))
    print("  before solve", fmt(total(x[:k])))
    print("  solve       ", fmt(total(x[k:])))
    defs, cost = {}, {}
    for names, e in statements(x[:k]):
        if is_input(e):
            continue
        for n in names:
            defs[n] = e
        cost[names[0]] = ops(e)

    def cone(roots):
        seen, stack = set(), [r for r in roots if r in defs]
        while stack:
            n = stack.pop()
            if n not in seen:
                seen.add(n)
                stack += [m for m in IDENT.findall(defs[n]) if m in defs]
        return seen

    def cost_of(names):
        return sum((cost.get(n, Counter()) for n in names), Counter())

    m, f = returned(body(text, "mass_matrix")), returned(body(text, "forcing"))
    cm, cf = cone(m), cone(f)
    print("  M only      ", fmt(cost_of(cm - cf)))
    print("  f only      ", fmt(cost_of(cf - cm)))
    print("  both        ", fmt(cost_of(cm & cf)))
    n = round(len(m) ** 0.5)
    print("M, lower triangle: ops in each entry's cone")
    for i in range(n):
        print("  " + " ".join(f"{sum(cost_of(cone([m[i * n + j]])).values()):5d}" for j in range(i + 1)))
    print("f: ops in each entry's cone")
    print("  " + " ".join(f"{sum(cost_of(cone([r])).values()):5d}" for r in f))


if __name__ == "__main__":
    if len(sys.argv) != 2:
        raise SystemExit(__doc__)
    main(sys.argv[1])
