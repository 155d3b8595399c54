//! Hash-consed expression DAG.
//!
//! Every expression lives in a [`Graph`]: a flat arena of [`Node`]s whose
//! children are [`Id`]s. Each distinct node is stored once (hash-consing), and
//! ids are handed out in insertion order, so a node's children always have
//! smaller ids than the node itself: the arena is topologically sorted, and any
//! pass that walks ids in increasing order sees children before parents.
//!
//! Constructors canonicalise as they build:
//! - sums are `c0 + Σ cᵢ·tᵢ` with numeric coefficients, flattened, like terms
//!   collected, zero terms dropped, terms ordered by id;
//! - products are `Π bᵢ^eᵢ` with numeric (integer or real) exponents,
//!   flattened, like powers collected, factors ordered by id; a numeric
//!   coefficient is carried by the enclosing sum node, so `2·x·y` is the sum
//!   `0 + 2·(x·y)`;
//! - constants fold, `sin(-t) = -sin t`, `cos(-t) = cos t`, `|−t| = |t|`.
//!
//! So `x*y - y*x` is the constant 0 as soon as it is built: no separate
//! simplification pass exists or is needed. Powers are the exponent of a
//! product factor: `sqrt(a)` is `a^0.5`, `1/a` is `a^-1`.
//!
//! ```
//! use kanegen_codegen::expr::Graph;
//! let mut g = Graph::new();
//! let x = g.symbol("x");
//! let y = g.symbol("y");
//! let (xs, ys) = (g.sym(x), g.sym(y));
//! let xy = g.mul(xs, ys);
//! let yx = g.mul(ys, xs);
//! assert_eq!(g.sub(xy, yx), g.num(0.0));
//! ```

// Fx hashing (rustc-hash) for the interning and memo tables: their keys
// are small integers and short node slices, for which SipHash was a fifth of
// the Jacobian's generation time; none of these maps is ever iterated to
// order an output.
use rustc_hash::FxHashMap as HashMap;

mod intern;

/// Index of a node in a [`Graph`]. Smaller ids were inserted earlier.
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Debug)]
pub struct Id(pub u32);

impl Id {
    /// The id as an index into the arena.
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// Index of a symbol in a [`Graph`]'s symbol table.
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Debug)]
pub struct SymId(pub u32);

/// An f64 stored by its bits so that nodes can be hashed; `-0.0` is stored as `0.0`.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub struct Num(u64);

impl Num {
    /// Wraps a value.
    pub fn new(v: f64) -> Num {
        Num(if v == 0.0 {
            0.0f64.to_bits()
        } else {
            v.to_bits()
        })
    }
    /// The value.
    pub fn get(self) -> f64 {
        f64::from_bits(self.0)
    }
}

/// Elementary functions of one argument.
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Debug)]
pub enum Func {
    /// sine
    Sin,
    /// cosine
    Cos,
    /// tangent
    Tan,
    /// exponential
    Exp,
    /// natural logarithm
    Ln,
    /// absolute value
    Abs,
    /// arctangent (principal value, in (−π/2, π/2))
    Atan,
}

impl Func {
    /// The Rust `f64` method name.
    pub fn name(self) -> &'static str {
        match self {
            Func::Sin => "sin",
            Func::Cos => "cos",
            Func::Tan => "tan",
            Func::Exp => "exp",
            Func::Ln => "ln",
            Func::Abs => "abs",
            Func::Atan => "atan",
        }
    }
    /// Applies the function to a number.
    pub fn apply(self, v: f64) -> f64 {
        match self {
            Func::Sin => v.sin(),
            Func::Cos => v.cos(),
            Func::Tan => v.tan(),
            Func::Exp => v.exp(),
            Func::Ln => v.ln(),
            Func::Abs => v.abs(),
            Func::Atan => v.atan(),
        }
    }
}

/// One node of the DAG.
#[derive(Clone, PartialEq, Eq, Hash, Debug)]
pub enum Node {
    /// A constant.
    Num(Num),
    /// A symbol.
    Sym(SymId),
    /// `c0 + Σ cᵢ·tᵢ`: no term is a constant or a sum; terms sorted by id; at
    /// least two entries in all, or one term with a coefficient other than 1.
    Add(Num, Box<[(Id, Num)]>),
    /// `Π bᵢ^eᵢ`: no base is a constant or a sum with a single scaled term;
    /// bases sorted by id; at least two factors, or one with exponent ≠ 1.
    Mul(Box<[(Id, Num)]>),
    /// `f(a)`.
    Call(Func, Id),
}

/// A symbol: a name, and optionally its partial derivatives with respect to
/// other symbols (so that `hx` can stand for ∂h/∂x with ∂hx/∂x = `hxx`).
#[derive(Clone, Debug)]
pub struct Symbol {
    /// Display name.
    pub name: String,
    /// Known partial derivatives `(wrt, derivative)`; absent means 0.
    pub partials: Vec<(SymId, Id)>,
}

/// The arena of expressions and symbols. See the module documentation.
#[derive(Clone, Debug, Default)]
pub struct Graph {
    nodes: Vec<Node>,
    /// Which node is stored for a content (hash-consing): ids only, the
    /// nodes themselves live in `nodes` once.
    lookup: intern::Interner,
    /// Scratch buffers of [`Graph::add_terms`] and [`Graph::mul_factors`]
    /// (kept so that building a node that exists allocates nothing).
    scratch: Scratch,
    symbols: Vec<Symbol>,
    symbol_lookup: HashMap<String, SymId>,
    pub(crate) diff_memo: HashMap<(Id, SymId), Id>,
    /// Time derivatives ([`Graph::time_derivative`]) for the rates in
    /// `time_rates`: the derivative of a node is a function of the graph
    /// (hash-consed), so it is computed once per node, not once per call.
    pub(crate) time_memo: HashMap<Id, Id>,
    pub(crate) time_rates: Vec<(SymId, Id)>,
    /// Nodes the differentiation has looked at (memo hits included): a
    /// deterministic measure of its work, for tests ([`Graph::diff_work`]).
    pub(crate) diff_visits: u64,
}

/// Reused buffers: the terms gathered and the terms merged.
#[derive(Clone, Debug, Default)]
struct Scratch {
    acc: Vec<(Id, f64)>,
    merged: Vec<(Id, Num)>,
    stack: Vec<(Id, f64)>,
    items: Vec<(Id, f64)>,
}

impl Graph {
    /// An empty graph.
    pub fn new() -> Graph {
        Graph::default()
    }

    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// True when no node exists yet.
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// The node behind an id.
    pub fn node(&self, id: Id) -> &Node {
        &self.nodes[id.index()]
    }

    /// Nodes looked at by [`Graph::diff`] so far, memoised ones included:
    /// its work, deterministic, for tests of its growth.
    pub fn diff_work(&self) -> u64 {
        self.diff_visits
    }

    /// Number of symbols.
    pub fn symbol_count(&self) -> usize {
        self.symbols.len()
    }

    /// The symbol behind a symbol id.
    pub fn symbol_info(&self, s: SymId) -> &Symbol {
        &self.symbols[s.0 as usize]
    }

    /// Name of a symbol.
    pub fn symbol_name(&self, s: SymId) -> &str {
        &self.symbols[s.0 as usize].name
    }

    /// The symbol called `name`, created if new.
    pub fn symbol(&mut self, name: &str) -> SymId {
        if let Some(&s) = self.symbol_lookup.get(name) {
            return s;
        }
        let s = SymId(self.symbols.len() as u32);
        self.symbols.push(Symbol {
            name: name.to_string(),
            partials: Vec::new(),
        });
        self.symbol_lookup.insert(name.to_string(), s);
        s
    }

    /// Looks a symbol up by name without creating it.
    pub fn find_symbol(&self, name: &str) -> Option<SymId> {
        self.symbol_lookup.get(name).copied()
    }

    /// Declares `∂s/∂wrt = d`. Used for abstract functions such as surface
    /// derivatives. Clears the differentiation memo.
    pub fn set_partial(&mut self, s: SymId, wrt: SymId, d: Id) {
        let p = &mut self.symbols[s.0 as usize].partials;
        p.retain(|(w, _)| *w != wrt);
        p.push((wrt, d));
        p.sort_by_key(|(w, _)| *w);
        self.diff_memo.clear();
        self.time_memo.clear();
    }

    /// Interns a node that is already canonical (children remapped in an
    /// order-preserving way from another graph). For the lowering's workspace.
    pub(crate) fn intern_canonical(&mut self, n: Node) -> Id {
        self.intern(n)
    }

    fn intern(&mut self, n: Node) -> Id {
        let h = intern::hash_node(&n);
        if let Some(id) = self.lookup.find(&self.nodes, h, |m| *m == n) {
            return id;
        }
        self.push_node(h, n)
    }

    /// Appends a node known to be new, with its hash.
    fn push_node(&mut self, h: u64, n: Node) -> Id {
        let id = Id(self.nodes.len() as u32);
        self.nodes.push(n);
        self.lookup.insert(h, id);
        id
    }

    /// The sum `konst + Σ terms` (canonical parts), found or stored; the
    /// slice is copied only when the sum is new.
    fn intern_add(&mut self, konst: Num, terms: &[(Id, Num)]) -> Id {
        let h = intern::hash_add(konst, terms);
        let same = |m: &Node| matches!(m, Node::Add(k, t) if *k == konst && **t == *terms);
        if let Some(id) = self.lookup.find(&self.nodes, h, same) {
            return id;
        }
        self.push_node(h, Node::Add(konst, terms.into()))
    }

    /// The product `Π factors` (canonical parts), found or stored.
    fn intern_mul(&mut self, factors: &[(Id, Num)]) -> Id {
        let h = intern::hash_mul(factors);
        let same = |m: &Node| matches!(m, Node::Mul(t) if **t == *factors);
        if let Some(id) = self.lookup.find(&self.nodes, h, same) {
            return id;
        }
        self.push_node(h, Node::Mul(factors.into()))
    }

    /// Nodes compared while interning so far (each lookup compares the
    /// candidates with its hash): the hash-consing's work, deterministic,
    /// for tests of its growth.
    pub fn intern_work(&self) -> u64 {
        self.lookup.compared
    }

    /// A constant.
    pub fn num(&mut self, v: f64) -> Id {
        self.intern(Node::Num(Num::new(v)))
    }

    /// The value of a constant node.
    pub fn as_num(&self, id: Id) -> Option<f64> {
        match self.node(id) {
            Node::Num(n) => Some(n.get()),
            _ => None,
        }
    }

    /// True if `id` is the constant `v`.
    pub fn is_num(&self, id: Id, v: f64) -> bool {
        self.as_num(id) == Some(v)
    }

    /// A symbol as an expression.
    pub fn sym(&mut self, s: SymId) -> Id {
        self.intern(Node::Sym(s))
    }

    /// Creates (or finds) a symbol by name and returns it as an expression.
    pub fn var(&mut self, name: &str) -> Id {
        let s = self.symbol(name);
        self.sym(s)
    }

    /// Splits an expression into `coefficient · rest` where rest is not scaled.
    fn split_coeff(&self, id: Id) -> (f64, Option<Id>) {
        match self.node(id) {
            Node::Num(n) => (n.get(), None),
            Node::Add(c0, terms) if c0.get() == 0.0 && terms.len() == 1 => {
                (terms[0].1.get(), Some(terms[0].0))
            }
            _ => (1.0, Some(id)),
        }
    }

    /// Sum of `Σ cᵢ·tᵢ` plus a constant, canonicalised.
    pub fn add_terms(&mut self, c0: f64, terms: &[(Id, f64)]) -> Id {
        let mut konst = c0;
        let mut acc = std::mem::take(&mut self.scratch.acc);
        let mut merged = std::mem::take(&mut self.scratch.merged);
        acc.clear();
        merged.clear();
        for &(t, c) in terms {
            if c == 0.0 {
                continue;
            }
            match self.node(t) {
                Node::Num(n) => konst += c * n.get(),
                Node::Add(k, inner) => {
                    konst += c * k.get();
                    for &(it, ic) in inner.iter() {
                        acc.push((it, c * ic.get()));
                    }
                }
                _ => acc.push((t, c)),
            }
        }
        merge_like_terms(&mut acc, &mut merged);
        let r = match merged.len() {
            0 => self.num(konst),
            1 if konst == 0.0 && merged[0].1.get() == 1.0 => merged[0].0,
            _ => self.intern_add(Num::new(konst), &merged),
        };
        self.scratch.acc = acc;
        self.scratch.merged = merged;
        r
    }

    /// Product of `Π bᵢ^eᵢ`, canonicalised (the coefficient is pulled out).
    pub fn mul_factors(&mut self, factors: &[(Id, f64)]) -> Id {
        let mut coeff = 1.0;
        let mut acc = std::mem::take(&mut self.scratch.acc);
        let mut stack = std::mem::take(&mut self.scratch.stack);
        let mut merged = std::mem::take(&mut self.scratch.merged);
        acc.clear();
        merged.clear();
        stack.clear();
        stack.extend_from_slice(factors);
        while let Some((b, e)) = stack.pop() {
            if e == 0.0 {
                continue;
            }
            // (e == 1 first: most exponents are 1, and `fract` and `powf`
            // are calls; x^1 is x exactly)
            let integral = e == 1.0 || e.fract() == 0.0;
            match &self.nodes[b.index()] {
                Node::Num(n) if e == 1.0 => coeff *= n.get(),
                Node::Num(n) => coeff *= n.get().powf(e),
                Node::Mul(inner) if integral => {
                    for &(ib, ie) in inner.iter() {
                        stack.push((ib, ie.get() * e));
                    }
                }
                Node::Add(c0, terms)
                    if c0.get() == 0.0
                        && terms.len() == 1
                        && (integral || terms[0].1.get() > 0.0) =>
                {
                    coeff *= if e == 1.0 {
                        terms[0].1.get()
                    } else {
                        terms[0].1.get().powf(e)
                    };
                    stack.push((terms[0].0, e));
                }
                _ => acc.push((b, e)),
            }
        }
        let core = if coeff == 0.0 {
            None
        } else {
            merge_like_terms(&mut acc, &mut merged);
            Some(match merged.len() {
                0 => None,
                1 if merged[0].1.get() == 1.0 => Some(merged[0].0),
                _ => Some(self.intern_mul(&merged)),
            })
        };
        self.scratch.acc = acc;
        self.scratch.stack = stack;
        self.scratch.merged = merged;
        match core {
            None => self.num(0.0),
            Some(None) => self.num(coeff),
            Some(Some(core)) => self.scale(coeff, core),
        }
    }

    /// `c · a`.
    pub fn scale(&mut self, c: f64, a: Id) -> Id {
        if c == 1.0 {
            return a;
        }
        self.add_terms(0.0, &[(a, c)])
    }

    /// True if `id` is the constant 0 (a node of the graph is canonical:
    /// zero is only ever `Num(0)`).
    fn is_zero(&self, id: Id) -> bool {
        matches!(self.node(id), Node::Num(n) if n.get() == 0.0)
    }

    /// True if `id` is not a constant.
    fn is_symbolic(&self, id: Id) -> bool {
        !matches!(self.node(id), Node::Num(_))
    }

    /// `a + b`.
    pub fn add(&mut self, a: Id, b: Id) -> Id {
        // x + 0 is x itself (its node is canonical already): the answer
        // `add_terms` gives, without the sort and the lookup
        if self.is_zero(b) && self.is_symbolic(a) {
            return a;
        }
        if self.is_zero(a) && self.is_symbolic(b) {
            return b;
        }
        self.add_terms(0.0, &[(a, 1.0), (b, 1.0)])
    }

    /// Sum of many expressions.
    pub fn sum(&mut self, items: &[Id]) -> Id {
        let mut terms = std::mem::take(&mut self.scratch.items);
        terms.clear();
        terms.extend(items.iter().map(|&t| (t, 1.0)));
        let r = self.add_terms(0.0, &terms);
        self.scratch.items = terms;
        r
    }

    /// `a - b`.
    pub fn sub(&mut self, a: Id, b: Id) -> Id {
        if self.is_zero(b) && self.is_symbolic(a) {
            return a;
        }
        self.add_terms(0.0, &[(a, 1.0), (b, -1.0)])
    }

    /// `-a`.
    pub fn neg(&mut self, a: Id) -> Id {
        self.scale(-1.0, a)
    }

    /// `a · b`.
    pub fn mul(&mut self, a: Id, b: Id) -> Id {
        // 1 · x is x and 0 · x is 0 for a symbolic x (canonical nodes): the
        // answers `mul_factors` gives, without its flattening and lookup
        for (k, x) in [(a, b), (b, a)] {
            if let Node::Num(n) = self.node(k) {
                if n.get() == 1.0 {
                    return x;
                }
                if n.get() == 0.0 && self.is_symbolic(x) {
                    return k;
                }
            }
        }
        self.mul_factors(&[(a, 1.0), (b, 1.0)])
    }

    /// Product of many expressions.
    pub fn product(&mut self, items: &[Id]) -> Id {
        let f: Vec<(Id, f64)> = items.iter().map(|&t| (t, 1.0)).collect();
        self.mul_factors(&f)
    }

    /// `a / b`.
    pub fn div(&mut self, a: Id, b: Id) -> Id {
        self.mul_factors(&[(a, 1.0), (b, -1.0)])
    }

    /// `a^e` for a numeric exponent (integer or real).
    pub fn pow(&mut self, a: Id, e: f64) -> Id {
        self.mul_factors(&[(a, e)])
    }

    /// `√a`, stored as `a^0.5`.
    pub fn sqrt(&mut self, a: Id) -> Id {
        self.pow(a, 0.5)
    }

    /// `f(a)` with constant folding and sign rules.
    pub fn call(&mut self, f: Func, a: Id) -> Id {
        if let Some(v) = self.as_num(a) {
            return self.num(f.apply(v));
        }
        let (c, rest) = self.split_coeff(a);
        if let (true, Some(t)) = (c < 0.0, rest) {
            let pos = self.scale(-c, t);
            return match f {
                Func::Sin | Func::Tan | Func::Atan => {
                    let v = self.call(f, pos);
                    self.neg(v)
                }
                Func::Cos | Func::Abs => self.call(f, pos),
                Func::Exp | Func::Ln => self.intern(Node::Call(f, a)),
            };
        }
        if f == Func::Abs
            && let Node::Call(Func::Abs, _) = self.node(a)
        {
            return a;
        }
        self.intern(Node::Call(f, a))
    }

    /// `sin a`.
    pub fn sin(&mut self, a: Id) -> Id {
        self.call(Func::Sin, a)
    }
    /// `cos a`.
    pub fn cos(&mut self, a: Id) -> Id {
        self.call(Func::Cos, a)
    }
    /// `tan a`.
    pub fn tan(&mut self, a: Id) -> Id {
        self.call(Func::Tan, a)
    }
    /// `exp a`.
    pub fn exp(&mut self, a: Id) -> Id {
        self.call(Func::Exp, a)
    }
    /// `ln a`.
    pub fn ln(&mut self, a: Id) -> Id {
        self.call(Func::Ln, a)
    }
    /// `|a|`.
    pub fn abs(&mut self, a: Id) -> Id {
        self.call(Func::Abs, a)
    }
    /// `atan a`.
    pub fn atan(&mut self, a: Id) -> Id {
        self.call(Func::Atan, a)
    }

    /// Children of a node, in order.
    pub fn children(&self, id: Id) -> Vec<Id> {
        match self.node(id) {
            Node::Num(_) | Node::Sym(_) => Vec::new(),
            Node::Add(_, t) | Node::Mul(t) => t.iter().map(|(c, _)| *c).collect(),
            Node::Call(_, a) => vec![*a],
        }
    }

    /// All nodes reachable from `roots`, in increasing id order (children first).
    pub fn reachable(&self, roots: &[Id]) -> Vec<Id> {
        let mut seen = vec![false; self.nodes.len()];
        let mut stack: Vec<Id> = roots.to_vec();
        let mut out = Vec::new();
        while let Some(id) = stack.pop() {
            if seen[id.index()] {
                continue;
            }
            seen[id.index()] = true;
            out.push(id);
            match self.node(id) {
                Node::Add(_, t) | Node::Mul(t) => stack.extend(t.iter().map(|(c, _)| *c)),
                Node::Call(_, a) => stack.push(*a),
                _ => {}
            }
        }
        // in id order: read off the marks where they are dense enough (a
        // scan of the arena), else sorted (ids are distinct, so an
        // unstable sort gives the same)
        if out.len() * 16 >= seen.len() {
            out.clear();
            out.extend(
                seen.iter()
                    .enumerate()
                    .filter(|&(_, &s)| s)
                    .map(|(i, _)| Id(i as u32)),
            );
        } else {
            out.sort_unstable();
        }
        out
    }

    /// The symbols an expression depends on, sorted.
    pub fn free_symbols(&self, roots: &[Id]) -> Vec<SymId> {
        let mut s: Vec<SymId> = self
            .reachable(roots)
            .into_iter()
            .filter_map(|id| match self.node(id) {
                Node::Sym(s) => Some(*s),
                _ => None,
            })
            .collect();
        s.sort();
        s.dedup();
        s
    }

    /// Replaces symbols by expressions everywhere below `roots` (one pass over
    /// the DAG: shared subexpressions are rebuilt once).
    pub fn substitute(&mut self, roots: &[Id], map: &[(SymId, Id)]) -> Vec<Id> {
        let order = self.reachable(roots);
        let mut new: HashMap<Id, Id> =
            HashMap::with_capacity_and_hasher(order.len(), Default::default());
        for &id in &order {
            let n = self.node(id).clone();
            let r = match n {
                Node::Num(_) => id,
                Node::Sym(s) => map.iter().find(|(k, _)| *k == s).map_or(id, |(_, v)| *v),
                Node::Add(c0, terms) => {
                    let t: Vec<(Id, f64)> = terms.iter().map(|(c, k)| (new[c], k.get())).collect();
                    self.add_terms(c0.get(), &t)
                }
                Node::Mul(f) => {
                    let t: Vec<(Id, f64)> = f.iter().map(|(b, e)| (new[b], e.get())).collect();
                    self.mul_factors(&t)
                }
                Node::Call(f, a) => {
                    let a2 = new[&a];
                    self.call(f, a2)
                }
            };
            new.insert(id, r);
        }
        roots.iter().map(|r| new[r]).collect()
    }

    /// Evaluates `roots` with symbol values `env` (indexed by [`SymId`]).
    /// Symbols beyond `env`'s length evaluate to NaN.
    pub fn eval(&self, roots: &[Id], env: &[f64]) -> Vec<f64> {
        let order = self.reachable(roots);
        let mut val: HashMap<Id, f64> =
            HashMap::with_capacity_and_hasher(order.len(), Default::default());
        for &id in &order {
            let v = match self.node(id) {
                Node::Num(n) => n.get(),
                Node::Sym(s) => env.get(s.0 as usize).copied().unwrap_or(f64::NAN),
                Node::Add(c0, terms) => terms
                    .iter()
                    .fold(c0.get(), |acc, (t, c)| acc + c.get() * val[t]),
                Node::Mul(f) => f
                    .iter()
                    .fold(1.0, |acc, (b, e)| acc * powf(val[b], e.get())),
                Node::Call(f, a) => f.apply(val[a]),
            };
            val.insert(id, v);
        }
        roots.iter().map(|r| val[r]).collect()
    }

    /// Number of nodes reachable from `roots`.
    pub fn dag_size(&self, roots: &[Id]) -> usize {
        self.reachable(roots).len()
    }
}

/// `b^e` with exact small integer powers, `sqrt` for ±1/2.
pub fn powf(b: f64, e: f64) -> f64 {
    if e == 1.0 {
        b
    } else if e == 2.0 {
        b * b
    } else if e == -1.0 {
        1.0 / b
    } else if e == 0.5 {
        b.sqrt()
    } else if e == -0.5 {
        1.0 / b.sqrt()
    } else if e.fract() == 0.0 && e.abs() < 64.0 {
        b.powi(e as i32)
    } else {
        b.powf(e)
    }
}

/// Sorts `acc` by id (stably) and appends to `merged` one entry per id with
/// the sum of its values in their order, leaving out the sums that are zero:
/// the like terms of a sum (coefficients) or of a product (exponents).
fn merge_like_terms(acc: &mut [(Id, f64)], merged: &mut Vec<(Id, Num)>) {
    // Stable by id, so that like terms are summed in their given order (the
    // bits of the sum depend on it); many inputs are sorted already (the
    // parts of one canonical node).
    // The longest sorted prefix: a sum of canonical sums is mostly one
    // sorted run with a few terms after it (`E*0.5 + SIN(Q)*COS(Q) - ...`),
    // which are inserted after the last term of an id not above their own
    // (a stable insertion: the order the stable sort gives, without its
    // scratch buffer), while the moves stay few.
    let p = acc
        .windows(2)
        .position(|w| w[0].0 > w[1].0)
        .map_or(acc.len(), |i| i + 1);
    let tail = acc.len() - p;
    if tail <= 32 && tail * acc.len() <= 1 << 16 {
        for j in p..acc.len() {
            let t = acc[j].0;
            let at = acc[..j].partition_point(|(u, _)| *u <= t);
            acc[at..=j].rotate_right(1);
        }
    } else {
        acc.sort_by_key(|(t, _)| *t);
    }
    let mut i = 0;
    while i < acc.len() {
        let t = acc[i].0;
        let mut c = 0.0;
        while i < acc.len() && acc[i].0 == t {
            c += acc[i].1;
            i += 1;
        }
        if c != 0.0 {
            merged.push((t, Num::new(c)));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The insertion of a short unsorted tail gives what the stable sort
    /// gives (like terms summed in their given order), for random inputs:
    /// sorted prefixes with tails of every length to past the insertion's
    /// limit, with repeated ids and values whose sum depends on the order.
    #[test]
    fn merge_like_terms_equals_the_stable_sort() {
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        let mut next = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            seed
        };
        for case in 0..2000 {
            let n = (next() % 80) as usize;
            let ids = 1 + next() % 60;
            let mut acc: Vec<(Id, f64)> = (0..n)
                .map(|_| {
                    let v = [0.1, 0.2, 0.3, 1e16, -1e16, 1.0, -0.3][(next() % 7) as usize];
                    (Id((next() % ids) as u32), v)
                })
                .collect();
            let p = if n == 0 {
                0
            } else {
                (next() as usize) % (n + 1)
            };
            acc[..p].sort_by_key(|(t, _)| *t);
            let mut want_acc = acc.clone();
            want_acc.sort_by_key(|(t, _)| *t);
            let mut want = Vec::new();
            let mut i = 0;
            while i < want_acc.len() {
                let t = want_acc[i].0;
                let mut c = 0.0;
                while i < want_acc.len() && want_acc[i].0 == t {
                    c += want_acc[i].1;
                    i += 1;
                }
                if c != 0.0 {
                    want.push((t, Num::new(c)));
                }
            }
            let mut got = Vec::new();
            merge_like_terms(&mut acc, &mut got);
            assert_eq!(got, want, "case {case}: {n} terms, sorted prefix {p}");
        }
    }

    #[test]
    fn like_terms_cancel() {
        let mut g = Graph::new();
        let x = g.var("x");
        let y = g.var("y");
        let a = g.mul(x, y);
        let b = g.mul(y, x);
        let z = g.sub(a, b);
        assert!(g.is_num(z, 0.0));
        let two_x = g.add(x, x);
        assert_eq!(g.scale(2.0, x), two_x);
        let xx = g.mul(x, x);
        assert_eq!(g.pow(x, 2.0), xx);
        let q = g.div(xx, x);
        assert_eq!(q, x);
    }

    #[test]
    fn hash_consing_and_order() {
        let mut g = Graph::new();
        let x = g.var("x");
        let s1 = g.sin(x);
        let s2 = g.sin(x);
        assert_eq!(s1, s2);
        assert!(x < s1);
        let nx = g.neg(x);
        let sn = g.sin(nx);
        let want = g.neg(s1);
        assert_eq!(sn, want);
        let cn = g.cos(nx);
        let c = g.cos(x);
        assert_eq!(cn, c);
    }

    #[test]
    fn substitute_and_eval() {
        let mut g = Graph::new();
        let xs = g.symbol("x");
        let x = g.sym(xs);
        let one = g.num(1.0);
        let e = g.add(x, one);
        let e2 = g.mul(e, e);
        let three = g.num(3.0);
        let r = g.substitute(&[e2], &[(xs, three)]);
        assert_eq!(g.as_num(r[0]), Some(16.0));
        let v = g.eval(&[e2], &[2.0]);
        assert_eq!(v[0], 9.0);
    }
}
