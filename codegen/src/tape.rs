//! Lowering of DAG outputs to a straight-line program, and its evaluation.
//!
//! A [`Tape`] is the common lowered form of a set of outputs: a list of
//! binary and unary f64 instructions over a register file that holds the
//! inputs first, then the constants, then one register per instruction.
//! The DAG is canonical and never expanded, which is right for building and
//! differentiating but not for evaluating; the lowering reshapes a private
//! copy of the outputs' DAG in three steps, each keeping the value exactly
//! (up to rounding):
//! 1. sums are factored: the base shared by most terms comes out at its
//!    smallest power, `x·a + x²·b + c → x·(a + x·b) + c` (a greedy
//!    multivariate Horner scheme), and `P·sin²a + P·cos²a` is `P`; a
//!    factoring that grows past [`FACTOR_GROWTH`] times the input is
//!    abandoned, and the outputs are also lowered as they are, that tape
//!    kept when it is shorter by a tenth (the factoring pays on polynomials
//!    in few symbols, and
//!    breaks the sharing of long sums with numeric coefficients, such as a
//!    robot's constant rotations make);
//! 2. each sum and product becomes a multiset of signed operands: terms with
//!    equal coefficients share one multiplication, `c·a + c·b → c·(a + b)`,
//!    signs move into the parent where they cost nothing (`b − a` is
//!    `−(a − b)` once `a − b` exists), and small powers are repeated operands;
//! 3. the operand pair shared by most products (then by most sums) is
//!    computed once and replaces its operands wherever they occur together,
//!    repeatedly, so `a·b·c` and `a·b·d` share `a·b` and `a·c·d` and `b·c·d`
//!    share `c·d`.
//!
//! Cost: every step is about linear in the size of the DAG (nodes plus
//! operands), whatever its depth or width. The factoring of step 1 rewrites
//! the remaining terms once per base it takes out, so it only runs on sums
//! of at most 256 terms and 2²⁰ terms × factors (checked at every level:
//! a quotient that is a larger sum is flattened into one); counting all pairs in
//! step 3 costs the square of a plan's length, so plans longer than 24
//! operands share adjacent pairs instead (Re-Pair: the most frequent pair
//! replaces its occurrences in place, so a run of operands common to many
//! plans becomes one chain), and the most-shared pair is kept in ordered
//! counts updated only for the plans that contain it. No walk recurses
//! (values nest as deep as the input), and an input larger than
//! [`MAX_DAG_SIZE`] is an error rather than a long wait.
//!
//! Instructions are hash-consed as they are emitted, so anything the steps
//! above still produce twice is computed once: together this is the
//! common-subexpression elimination for everything downstream. The emitter
//! ([`crate::emit`]) prints a tape as Rust; [`Tape::eval`] interprets it, so
//! equations derived at run time are evaluated without compiling anything.

use std::collections::{BTreeMap, BinaryHeap};

use crate::expr::{Func, Graph, Id, Node, Num, SymId};

/// An instruction's operation.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub enum Op {
    /// `a + b`
    Add,
    /// `a - b`
    Sub,
    /// `a * b`
    Mul,
    /// `a / b`
    Div,
    /// `-a`
    Neg,
    /// `a.sqrt()`
    Sqrt,
    /// `a.powi(n)`
    Powi(i32),
    /// `a.powf(b)` (b is a constant register)
    Powf,
    /// An elementary function of `a`: `a.sin()`, `a.cos()`, ...
    Call(Func),
}

impl Op {
    fn key(self) -> (u8, i32) {
        match self {
            Op::Add => (0, 0),
            Op::Sub => (1, 0),
            Op::Mul => (2, 0),
            Op::Div => (3, 0),
            Op::Neg => (4, 0),
            Op::Sqrt => (5, 0),
            Op::Powi(n) => (6, n),
            Op::Powf => (7, 0),
            Op::Call(f) => (8, f as i32),
        }
    }
    /// True for operations with two register operands.
    pub fn is_binary(self) -> bool {
        matches!(self, Op::Add | Op::Sub | Op::Mul | Op::Div | Op::Powf)
    }
}

/// One instruction: `reg[n_inputs + n_consts + i] = op(reg[a], reg[b])`.
#[derive(Clone, Copy, Debug)]
pub struct Instr {
    /// The operation.
    pub op: Op,
    /// First operand register.
    pub a: u32,
    /// Second operand register (unused by unary operations).
    pub b: u32,
}

/// Lowering failed.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum TapeError {
    /// An output depends on a symbol that is not among the inputs.
    #[error("expression uses symbol `{0}`, which is not an input")]
    UnboundSymbol(String),
    /// The outputs' DAG exceeds what the lowering takes on ([`MAX_DAG_SIZE`]):
    /// its size counts every node and every operand of a sum or product.
    #[error("expression too large: {size} nodes and operands (limit {limit})")]
    TooLarge {
        /// Size of the outputs' DAG.
        size: usize,
        /// The limit.
        limit: usize,
    },
}

/// Largest DAG (nodes plus operands of sums and products) that
/// [`Tape::build`] lowers; its time and memory grow about linearly with this
/// size (some hundred bytes per unit at the peak).
pub const MAX_DAG_SIZE: usize = 1 << 25;

/// Inputs ([`dag_size`]) from which [`Tape::build`] runs its factored and
/// unfactored lowerings on two threads: starting a thread costs some tens
/// of microseconds, a lowering of this size some hundreds.
const PARALLEL_MIN_SIZE: usize = 2000;

/// Nodes plus operands of sums and products reachable from `roots`.
pub fn dag_size(g: &Graph, roots: &[Id]) -> usize {
    g.reachable(roots)
        .iter()
        .map(|&id| match g.node(id) {
            Node::Add(_, t) | Node::Mul(t) => 1 + t.len(),
            _ => 1,
        })
        .sum()
}

/// How much one lowering handled ([`Tape::build_measured`]): counts that grow
/// with its time and memory, so tests can check their growth without timing.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LoweringWork {
    /// [`dag_size`] of the outputs.
    pub input: usize,
    /// Nodes plus operands of the factored private copy, counting every node
    /// the factoring created (those it then discarded too).
    pub factored: usize,
    /// Operands of all products and sums before the pair sharing.
    pub plans: usize,
    /// Instructions of the tape.
    pub instrs: usize,
}

/// Nodes plus operands of every node of `g`.
fn total_size(g: &Graph) -> usize {
    (0..g.len() as u32)
        .map(|i| match g.node(Id(i)) {
            Node::Add(_, t) | Node::Mul(t) => 1 + t.len(),
            _ => 1,
        })
        .sum()
}

/// A lowered set of outputs. See the module documentation.
#[derive(Clone, Debug)]
pub struct Tape {
    /// Number of input registers.
    pub n_inputs: usize,
    /// Input symbols, in register order.
    pub inputs: Vec<SymId>,
    /// Constants, in register order after the inputs.
    pub consts: Vec<f64>,
    /// Instructions, in evaluation order.
    pub instrs: Vec<Instr>,
    /// Output registers.
    pub outputs: Vec<u32>,
}

/// The lowering's private tables hash with Fx (rustc-hash): their keys are
/// small integers; none is iterated to order any output (counts go through
/// ordered sets and heaps first).
type FxMap<K, V> = rustc_hash::FxHashMap<K, V>;

/// Registers of instructions are numbered after inputs and constants; while
/// building we do not know how many constants there will be, so instruction
/// registers are provisionally tagged with a high bit and renumbered at the end.
const INSTR_TAG: u32 = 1 << 31;

/// Appends hash-consed instructions and constants.
struct Emitter {
    const_base: u32,
    consts: Vec<f64>,
    const_lookup: FxMap<u64, u32>,
    instrs: Vec<Instr>,
    instr_lookup: FxMap<((u8, i32), u32, u32), u32>,
}

impl Emitter {
    fn konst(&mut self, v: f64) -> u32 {
        let bits = if v == 0.0 { 0 } else { v.to_bits() };
        if let Some(&r) = self.const_lookup.get(&bits) {
            return r;
        }
        let r = self.const_base + self.consts.len() as u32;
        self.consts.push(v);
        self.const_lookup.insert(bits, r);
        r
    }

    fn emit(&mut self, op: Op, a: u32, b: u32) -> u32 {
        let (a, b) = if matches!(op, Op::Add | Op::Mul) && b < a {
            (b, a)
        } else {
            (a, b)
        };
        let key = (op.key(), a, if op.is_binary() { b } else { 0 });
        if let Some(&r) = self.instr_lookup.get(&key) {
            return r;
        }
        let r = INSTR_TAG | self.instrs.len() as u32;
        self.instrs.push(Instr { op, a, b });
        self.instr_lookup.insert(key, r);
        r
    }

    /// `b^n` for `n ≥ 2`, reusing `b²` for `b³` and `b⁴`.
    fn int_power(&mut self, b: u32, n: i32) -> u32 {
        match n {
            1 => b,
            2 => self.emit(Op::Mul, b, b),
            3 => {
                let b2 = self.emit(Op::Mul, b, b);
                self.emit(Op::Mul, b2, b)
            }
            4 => {
                let b2 = self.emit(Op::Mul, b, b);
                self.emit(Op::Mul, b2, b2)
            }
            _ => self.emit(Op::Powi(n), b, 0),
        }
    }
}

// ---------------------------------------------------------------------------
// Stage 1: a private copy of the DAG, with sums factored (multivariate Horner).

/// Copies the nodes reachable from `roots` into a fresh graph. Ids are
/// remapped in increasing order, so every node stays canonical.
fn workspace(g: &Graph, roots: &[Id]) -> (Graph, Vec<Id>) {
    let order = g.reachable(roots);
    let mut w = Graph::new();
    let mut map: Vec<Id> = vec![Id(u32::MAX); g.len()];
    for &id in &order {
        let m = |c: &Id| map[c.index()];
        let n = match g.node(id) {
            Node::Add(c0, t) => Node::Add(*c0, t.iter().map(|(c, k)| (m(c), *k)).collect()),
            Node::Mul(f) => Node::Mul(f.iter().map(|(b, e)| (m(b), *e)).collect()),
            Node::Call(f, a) => Node::Call(*f, m(a)),
            n => n.clone(),
        };
        map[id.index()] = w.intern_canonical(n);
    }
    let roots = roots.iter().map(|r| map[r.index()]).collect();
    (w, roots)
}

/// The factors of a sum's term: its own factors if it is a product.
fn factors_of(w: &Graph, t: Id) -> Vec<(Id, f64)> {
    match w.node(t) {
        Node::Mul(f) => f.iter().map(|(b, e)| (*b, e.get())).collect(),
        _ => vec![(t, 1.0)],
    }
}

/// `c0 + Σ cᵢ·tᵢ` with common factors taken out greedily: the base shared by
/// most terms (with exponents of one sign) is factored out at its smallest
/// power, `x·a + x²·b + c → x·(a + x·b) + c`, and both parts are factored
/// again. Every step replaces two or more terms by one, so this terminates.
///
/// Every level is bounded by [`horner_affordable`], not just the first: a
/// quotient that is a lone sum is flattened into the level below
/// (`x·a + x·(b + c) → x·(a + b + c)`), and that sum may be one too large
/// to factor (the second derivative of a deeply nested surface: n terms of
/// n factors), which is then left as it is, as it is everywhere else.
fn horner(w: &mut Graph, c0: f64, terms: &[(Id, f64)]) -> Id {
    let s = w.add_terms(c0, terms);
    let (c0, terms): (f64, Vec<(Id, f64)>) = match w.node(s) {
        Node::Add(c0, t) if t.len() >= 2 && horner_affordable(w, s) => {
            (c0.get(), t.iter().map(|(a, k)| (*a, k.get())).collect())
        }
        _ => return s,
    };
    if let Some(fewer) = pythagoras(w, &terms) {
        return horner(w, c0, &fewer);
    }
    // The terms' factors in one list (`starts[i]..starts[i + 1]` for term
    // i), and per (base, sign) the number of terms with it and its smallest
    // power, from the list sorted by (base, sign): a base occurs once in a
    // product, so a run of equal (base, sign) counts terms. (A `BTreeMap`
    // per sum, and a vector per term, were a third of the factoring's
    // instructions.)
    let mut flat: Vec<(Id, f64)> = Vec::new();
    let mut starts: Vec<usize> = Vec::with_capacity(terms.len() + 1);
    for &(t, _) in &terms {
        starts.push(flat.len());
        match w.node(t) {
            Node::Mul(f) => flat.extend(f.iter().map(|(b, e)| (*b, e.get()))),
            _ => flat.push((t, 1.0)),
        }
    }
    starts.push(flat.len());
    let mut keyed: Vec<((Id, bool), f64)> =
        flat.iter().map(|&(b, e)| ((b, e < 0.0), e.abs())).collect();
    keyed.sort_unstable_by_key(|x| x.0);
    // most terms first; among equals, the smallest (base, sign)
    let mut best: Option<((Id, bool), usize, f64)> = None;
    let mut i = 0;
    while i < keyed.len() {
        let k = keyed[i].0;
        let (mut n, mut mag) = (0, f64::INFINITY);
        while i < keyed.len() && keyed[i].0 == k {
            n += 1;
            mag = mag.min(keyed[i].1);
            i += 1;
        }
        if n >= 2 && best.is_none_or(|b| n > b.1) {
            best = Some((k, n, mag));
        }
    }
    let Some(((base, neg), _, mag)) = best else {
        return s;
    };
    let e = if neg { -mag } else { mag };
    let mut quot = Vec::new();
    let mut rest = Vec::new();
    let mut f = Vec::new();
    for (x, &(t, k)) in terms.iter().enumerate() {
        let list = &flat[starts[x]..starts[x + 1]];
        match list
            .iter()
            .position(|&(b, x)| b == base && (x < 0.0) == neg)
        {
            Some(p) => {
                f.clear();
                f.extend_from_slice(list);
                f[p].1 -= e;
                quot.push((w.mul_factors(&f), k));
            }
            None => rest.push((t, k)),
        }
    }
    let q = horner(w, 0.0, &quot);
    let p = w.mul_factors(&[(base, e), (q, 1.0)]);
    rest.push((p, 1.0));
    horner(w, c0, &rest)
}

/// Largest sum (terms) that [`horner`] factors.
const HORNER_MAX_TERMS: usize = 256;
/// Largest `terms × factors` of a sum that [`horner`] factors: its work and
/// the nodes it creates grow like that product (one level per factored
/// base, every level rewriting the remaining terms), and its recursion
/// depth like the number of terms.
const HORNER_MAX_WORK: usize = 1 << 20;

/// Whether the sum `s` is small enough for [`horner`]; larger sums are left
/// as they are (their products still share pairs in stage 3).
fn horner_affordable(w: &Graph, s: Id) -> bool {
    let Node::Add(_, t) = w.node(s) else {
        return true;
    };
    if t.len() > HORNER_MAX_TERMS {
        return false;
    }
    let factors: usize = t
        .iter()
        .map(|(a, _)| match w.node(*a) {
            Node::Mul(f) => f.len(),
            _ => 1,
        })
        .sum();
    t.len() * factors <= HORNER_MAX_WORK
}

/// `c·P·sin²a + c·P·cos²a → c·P` for one such pair of terms, if any.
fn pythagoras(w: &mut Graph, terms: &[(Id, f64)]) -> Option<Vec<(Id, f64)>> {
    for (i, &(t, c)) in terms.iter().enumerate() {
        // most terms have no sin² factor: looked for before the copy
        let sin2 = |f: &[(Id, Num)]| {
            f.iter()
                .any(|(b, e)| e.get() == 2.0 && matches!(w.node(*b), Node::Call(Func::Sin, _)))
        };
        if !matches!(w.node(t), Node::Mul(f) if sin2(f)) {
            continue;
        }
        let f = factors_of(w, t);
        for (k, &(b, e)) in f.iter().enumerate() {
            let Node::Call(Func::Sin, a) = *w.node(b) else {
                continue;
            };
            if e != 2.0 {
                continue;
            }
            let cos = w.cos(a);
            let mut other = f.clone();
            other[k].0 = cos;
            let partner = w.mul_factors(&other);
            if let Some(j) = terms.iter().position(|&(u, d)| u == partner && d == c) {
                let mut rest = f.clone();
                rest.remove(k);
                let p = w.mul_factors(&rest);
                let mut out: Vec<(Id, f64)> = terms
                    .iter()
                    .enumerate()
                    .filter(|&(x, _)| x != i && x != j)
                    .map(|(_, &y)| y)
                    .collect();
                out.push((p, c));
                return Some(out);
            }
        }
    }
    None
}

/// `−s` if `s` is a sum whose first term is subtracted.
fn oriented(w: &mut Graph, s: Id) -> Option<Id> {
    match w.node(s) {
        Node::Add(_, t) if t[0].1.get() < 0.0 => Some(w.neg(s)),
        _ => None,
    }
}

/// The factoring of [`factor_sums`] is abandoned when it has created more
/// than this many times the input's size (nodes plus operands): it is then
/// rewriting shared terms into unshared ones (sums of many terms with
/// numeric coefficients, as constant rotations make them), and the outputs
/// are lowered unfactored. The built-in systems stay under 5.
pub const FACTOR_GROWTH: usize = 8;

/// Nodes plus operands of the node `id`.
fn node_size(g: &Graph, id: Id) -> usize {
    match g.node(id) {
        Node::Add(_, t) | Node::Mul(t) => 1 + t.len(),
        _ => 1,
    }
}

/// Rebuilds the workspace bottom-up with every sum factored, or `None`
/// once it has created more than `budget` (nodes plus operands).
fn factor_sums(w: &mut Graph, roots: &[Id], budget: usize) -> Option<Vec<Id>> {
    let n0 = w.len();
    let mut new: Vec<Id> = Vec::with_capacity(n0);
    let mut created = 0;
    for i in 0..n0 {
        let before = w.len();
        let id = Id(i as u32);
        let r = match w.node(id).clone() {
            Node::Num(_) | Node::Sym(_) => id,
            Node::Add(c0, t) => {
                let terms: Vec<(Id, f64)> =
                    t.iter().map(|(c, k)| (new[c.index()], k.get())).collect();
                horner(w, c0.get(), &terms)
            }
            Node::Mul(f) => {
                // orient sum factors (first term added), so that `x·(a − b)`
                // and `y·(b − a)` have a factor in common
                let mut odd = false;
                let mut fs = Vec::with_capacity(f.len());
                for (b, e) in f.iter() {
                    let (b, e) = (new[b.index()], e.get());
                    match oriented(w, b) {
                        Some(nb) if e.fract() == 0.0 => {
                            odd ^= e.rem_euclid(2.0) == 1.0;
                            fs.push((nb, e));
                        }
                        _ => fs.push((b, e)),
                    }
                }
                let m = w.mul_factors(&fs);
                if odd { w.neg(m) } else { m }
            }
            Node::Call(f, a) => w.call(f, new[a.index()]),
        };
        new.push(r);
        created += (before..w.len())
            .map(|k| node_size(w, Id(k as u32)))
            .sum::<usize>();
        if created > budget {
            return None;
        }
    }
    Some(roots.iter().map(|r| new[r.index()]).collect())
}

// ---------------------------------------------------------------------------
// Stage 2: n-ary values with signs, then shared pairs, then instructions.

type VId = u32;

/// Plans (operand lists of products and sums) longer than this share pairs
/// by [`Lower::share_runs`] rather than by counting all their pairs.
const LONG_PLAN: usize = 24;

/// Integer powers up to this are products of repeated operands.
const SMALL_POWER: i32 = 4;

/// A value of the lowering: products and sums are multisets of operands,
/// each flagged (denominator / subtracted); numeric coefficients are either
/// folded into the parent or appear as constant operands.
#[derive(Clone, PartialEq, Eq, Hash, Debug)]
enum V {
    /// An input or constant register.
    Leaf(u32),
    /// A unary operation.
    Un(Op, VId),
    /// An integer power ≥ 2.
    Pow(VId, i32),
    /// A real power that is neither an integer nor a half-integer.
    Powf(VId, Num),
    /// `Π num / Π den`; entries sorted, flag = in the denominator.
    Prod(Box<[(VId, bool)]>),
    /// `Σ pos − Σ neg`; entries sorted, flag = subtracted.
    Sum(Box<[(VId, bool)]>),
}

type Entry = (VId, bool);
type PairKey = (Entry, Entry);

struct Lower<'a> {
    /// The caller's graph (for symbol names).
    source: &'a Graph,
    /// The factored private copy.
    w: &'a Graph,
    inputs: &'a [SymId],
    em: Emitter,
    vals: Vec<V>,
    lookup: FxMap<V, VId>,
    /// How each value is computed (products and sums after pair extraction).
    plan: Vec<Option<Vec<Entry>>>,
    regs: Vec<Option<u32>>,
}

/// The pair of two entries as counted: a pair that is subtracted (or divided
/// by) as a whole is the same pair as its positive form.
fn pair_key(a: Entry, b: Entry) -> PairKey {
    let (a, b) = if a <= b { (a, b) } else { (b, a) };
    if a.1 && b.1 {
        ((a.0, false), (b.0, false))
    } else {
        (a, b)
    }
}

/// The distinct pairs of `plan`, sorted, into `k`.
fn job_keys(plan: &[Entry], k: &mut Vec<PairKey>) {
    k.clear();
    for i in 0..plan.len() {
        for j in i + 1..plan.len() {
            k.push(pair_key(plan[i], plan[j]));
        }
    }
    k.sort_unstable();
    k.dedup();
}

/// A pair's count in [`Lower::share_pairs`] (0: not counted) and the head
/// of its list of jobs in the arena of [`push_occ`].
#[derive(Clone, Copy)]
struct Tally {
    count: u32,
    occurs: u32,
}

impl Default for Tally {
    fn default() -> Tally {
        Tally {
            count: 0,
            occurs: NO_OCC,
        }
    }
}

/// The end of a list of jobs.
const NO_OCC: u32 = u32::MAX;

/// Prepends job `ji` to the list starting at `head`; returns the new head.
fn push_occ(occ: &mut Vec<(u32, u32)>, head: u32, ji: usize) -> u32 {
    occ.push((ji as u32, head));
    (occ.len() - 1) as u32
}

/// The positions of one `a` and one `b` in `plan`, if both are there: the
/// first `a`, then the first `b` but that `a`.
fn pair_at(plan: &[Entry], a: Entry, b: Entry) -> Option<(usize, usize)> {
    let i = plan.iter().position(|&e| e == a)?;
    let j = plan
        .iter()
        .enumerate()
        .position(|(k, &e)| k != i && e == b)?;
    Some((i, j))
}

impl Lower<'_> {
    fn intern(&mut self, v: V) -> VId {
        if let Some(&id) = self.lookup.get(&v) {
            return id;
        }
        let id = self.vals.len() as VId;
        self.vals.push(v.clone());
        self.plan.push(None);
        self.regs.push(None);
        self.lookup.insert(v, id);
        id
    }

    fn leaf_const(&mut self, c: f64) -> VId {
        let r = self.em.konst(c);
        self.intern(V::Leaf(r))
    }

    /// A product of entries, flattening nested products.
    fn prod(&mut self, entries: Vec<Entry>) -> VId {
        let mut flat = Vec::with_capacity(entries.len() + 2);
        for (v, d) in entries {
            match &self.vals[v as usize] {
                V::Prod(inner) => flat.extend(inner.iter().map(|&(x, dx)| (x, dx ^ d))),
                _ => flat.push((v, d)),
            }
        }
        flat.sort_unstable();
        if flat.len() == 1 && !flat[0].1 {
            return flat[0].0;
        }
        self.intern(V::Prod(flat.into_boxed_slice()))
    }

    /// A sum of entries as `(sign, value)`. A sum that only subtracts is
    /// negated as a whole, and `b − a` is `−(a − b)` when `a − b` exists
    /// already: the parent absorbs the sign (a sum subtracts, a product
    /// changes its sign).
    fn sum(&mut self, mut entries: Vec<Entry>) -> (f64, VId) {
        entries.sort_unstable();
        let swapped = |e: &[Entry]| -> Vec<Entry> { e.iter().map(|&(x, n)| (x, !n)).collect() };
        if entries.iter().all(|e| e.1) {
            entries = swapped(&entries);
            if entries.len() == 1 {
                return (-1.0, entries[0].0);
            }
            return (-1.0, self.intern(V::Sum(entries.into_boxed_slice())));
        }
        if entries.len() == 1 {
            return (1.0, entries[0].0);
        }
        let other = V::Sum(swapped(&entries).into_boxed_slice());
        if let Some(&o) = self.lookup.get(&other) {
            return (-1.0, o);
        }
        (1.0, self.intern(V::Sum(entries.into_boxed_slice())))
    }

    /// `c · v` as a value. A negated sum with something to subtract is
    /// that sum with its signs swapped, so only `−(a + b)` needs a minus.
    fn materialize(&mut self, c: f64, v: VId) -> VId {
        if c == 1.0 {
            return v;
        }
        let mut c = c;
        let mut v = v;
        if c < 0.0
            && let Some(nv) = self.negated(v)
        {
            v = nv;
            c = -c;
        }
        let m = c.abs();
        let p = if m == 1.0 {
            v
        } else {
            let k = self.leaf_const(m);
            self.prod(vec![(k, false), (v, false)])
        };
        if c < 0.0 {
            self.intern(V::Sum(vec![(p, true)].into_boxed_slice()))
        } else {
            p
        }
    }

    /// `−v` without a unary minus, if `v` is a sum that subtracts something
    /// or a product with such a sum among its operands.
    fn negated(&mut self, v: VId) -> Option<VId> {
        let swap = |e: &[Entry]| -> Option<Vec<Entry>> {
            e.iter()
                .any(|x| x.1)
                .then(|| e.iter().map(|&(x, n)| (x, !n)).collect())
        };
        match self.vals[v as usize].clone() {
            V::Sum(e) => {
                let s = swap(&e)?;
                Some(self.intern(V::Sum(s.into_boxed_slice())))
            }
            V::Prod(e) => {
                let once = |x: VId| e.iter().filter(|y| y.0 == x).count() == 1;
                let (k, s) =
                    e.iter()
                        .enumerate()
                        .find_map(|(k, &(x, _))| match &self.vals[x as usize] {
                            V::Sum(inner) if once(x) => swap(inner).map(|s| (k, s)),
                            _ => None,
                        })?;
                let mut e = e.to_vec();
                e[k].0 = self.intern(V::Sum(s.into_boxed_slice()));
                Some(self.prod(e))
            }
            _ => None,
        }
    }

    /// The entries of `v^mag` (mag > 0): half-integer powers are a square
    /// root times an integer power.
    fn power_entries(&mut self, v: VId, mag: f64) -> Vec<VId> {
        if mag.fract() == 0.0 && mag < 2f64.powi(31) {
            self.int_power_entries(v, mag as i32)
        } else if (2.0 * mag).fract() == 0.0 && mag < 2f64.powi(31) {
            let mut e = self.int_power_entries(v, mag.trunc() as i32);
            e.push(self.intern(V::Un(Op::Sqrt, v)));
            e
        } else {
            vec![self.intern(V::Powf(v, Num::new(mag)))]
        }
    }

    /// `v^k` as repeated operands for small `k` (so that the pair sharing
    /// sees `v·v` like any other product), else one power.
    fn int_power_entries(&mut self, v: VId, k: i32) -> Vec<VId> {
        if k <= SMALL_POWER {
            vec![v; k as usize]
        } else {
            vec![self.intern(V::Pow(v, k))]
        }
    }

    /// Converts a workspace node, given its children's conversions.
    fn convert(&mut self, id: Id, conv: &[Option<(f64, VId)>]) -> Result<(f64, VId), TapeError> {
        let get = |x: &Id| conv[x.index()].expect("children converted first");
        Ok(match self.w.node(id) {
            Node::Num(n) => (1.0, self.leaf_const(n.get())),
            Node::Sym(s) => match self.inputs.iter().position(|i| i == s) {
                Some(k) => (1.0, self.intern(V::Leaf(k as u32))),
                None => {
                    let name = self.source.symbol_name(*s).to_string();
                    return Err(TapeError::UnboundSymbol(name));
                }
            },
            Node::Call(f, a) => {
                let (c, v) = get(a);
                let op = Op::Call(*f);
                let odd = matches!(f, Func::Sin | Func::Tan | Func::Atan);
                let even = matches!(f, Func::Cos);
                if c == 1.0 || (c == -1.0 && (odd || even)) {
                    let u = self.intern(V::Un(op, v));
                    (if c == -1.0 && odd { -1.0 } else { 1.0 }, u)
                } else if *f == Func::Abs {
                    (c.abs(), self.intern(V::Un(op, v)))
                } else {
                    let m = self.materialize(c, v);
                    (1.0, self.intern(V::Un(op, m)))
                }
            }
            Node::Mul(f) => {
                let mut coef = 1.0;
                let mut entries = Vec::with_capacity(f.len() + 1);
                for (b, e) in f.iter() {
                    let e = e.get();
                    let (cb, mut vb) = get(b);
                    if cb != 1.0 {
                        if e.fract() == 0.0 || cb > 0.0 {
                            coef *= crate::expr::powf(cb, e);
                        } else {
                            vb = self.materialize(cb, vb);
                        }
                    }
                    for x in self.power_entries(vb, e.abs()) {
                        entries.push((x, e < 0.0));
                    }
                }
                (coef, self.prod(entries))
            }
            Node::Add(c0, t) => {
                let mut items: Vec<(VId, f64)> = Vec::with_capacity(t.len());
                for (a, k) in t.iter() {
                    let (c, v) = get(a);
                    let c = c * k.get();
                    match &self.vals[v as usize] {
                        V::Sum(inner) if c.abs() == 1.0 => {
                            for &(x, n) in inner.iter() {
                                items.push((x, if n { -c } else { c }));
                            }
                        }
                        _ => items.push((v, c)),
                    }
                }
                items.sort_by_key(|x| x.0);
                let mut merged: Vec<(VId, f64)> = Vec::with_capacity(items.len());
                for (v, c) in items {
                    match merged.last_mut() {
                        Some(last) if last.0 == v => last.1 += c,
                        _ => merged.push((v, c)),
                    }
                }
                merged.retain(|x| x.1 != 0.0);
                let c0 = c0.get();
                if merged.is_empty() {
                    return Ok((1.0, self.leaf_const(c0)));
                }
                let m0 = merged[0].1.abs();
                if c0 == 0.0 && merged.iter().all(|x| x.1.abs() == m0) {
                    // content: m·(±a ± b ...)
                    let (s, v) = self.sum(merged.iter().map(|&(v, c)| (v, c < 0.0)).collect());
                    return Ok((s * m0, v));
                }
                // c·a + c·b → c·(a + b): group the terms by coefficient magnitude
                let mut groups: BTreeMap<u64, Vec<Entry>> = BTreeMap::new();
                for &(v, c) in &merged {
                    groups
                        .entry(c.abs().to_bits())
                        .or_default()
                        .push((v, c < 0.0));
                }
                let mut entries = Vec::with_capacity(merged.len() + 1);
                for (bits, g) in groups {
                    let m = f64::from_bits(bits);
                    if m == 1.0 {
                        entries.extend(g);
                        continue;
                    }
                    let k = self.leaf_const(m);
                    if g.len() >= 2 {
                        let (s, inner) = self.sum(g);
                        let p = self.prod(vec![(k, false), (inner, false)]);
                        entries.push((p, s < 0.0));
                    } else {
                        let (v, n) = g[0];
                        let p = self.prod(vec![(k, false), (v, false)]);
                        entries.push((p, n));
                    }
                }
                if c0 != 0.0 {
                    let k = self.leaf_const(c0.abs());
                    entries.push((k, c0 < 0.0));
                }
                self.sum(entries)
            }
        })
    }

    /// Values reachable from `roots`, in increasing id order.
    fn reachable(&self, roots: &[VId]) -> Vec<VId> {
        let mut seen = vec![false; self.vals.len()];
        let mut stack = roots.to_vec();
        let mut out = Vec::new();
        while let Some(v) = stack.pop() {
            if std::mem::replace(&mut seen[v as usize], true) {
                continue;
            }
            out.push(v);
            match &self.vals[v as usize] {
                V::Leaf(_) => {}
                V::Un(_, a) | V::Pow(a, _) | V::Powf(a, _) => stack.push(*a),
                V::Prod(e) | V::Sum(e) => stack.extend(e.iter().map(|x| x.0)),
            }
        }
        out.sort_unstable();
        out
    }

    /// Greedy extraction of the operand pair shared by most products (or
    /// sums), repeated while some pair is shared by two or more: the pair is
    /// computed once and replaces its operands wherever they occur together.
    ///
    /// Counting every pair of a plan costs the square of its length, so
    /// plans longer than [`LONG_PLAN`] first go through [`Lower::share_runs`]
    /// (adjacent pairs only), and take part here only if that leaves them
    /// short. Counts are kept in a set ordered by (count, pair), so the
    /// best pair is the last one; each extraction rewrites only the plans
    /// that contain the pair.
    fn share_pairs(&mut self, sums: bool, jobs: &[VId]) {
        let long: Vec<VId> = jobs
            .iter()
            .copied()
            .filter(|&j| self.plan_len(j) > LONG_PLAN)
            .collect();
        if !long.is_empty() {
            self.share_runs(sums, &long);
        }
        let jobs: Vec<VId> = jobs
            .iter()
            .copied()
            .filter(|&j| self.plan_len(j) <= LONG_PLAN)
            .collect();
        // Per pair: how many plans hold it (0: none counted) and the head of
        // its list of jobs that may hold it (a chain in `occ`, newest first;
        // validated when used). One map and one flat arena rather than a map
        // of counts and a map of small vectors: their allocations were a
        // large part of this function's cost.
        let all: usize = jobs
            .iter()
            .map(|&j| {
                let l = self.plan_len(j);
                l * l.saturating_sub(1) / 2
            })
            .sum();
        let mut pairs: FxMap<PairKey, Tally> =
            FxMap::with_capacity_and_hasher(all, Default::default());
        let mut occ: Vec<(u32, u32)> = Vec::with_capacity(all);
        let mut keys = Vec::new();
        for (ji, &j) in jobs.iter().enumerate() {
            job_keys(self.plan[j as usize].as_deref().unwrap_or(&[]), &mut keys);
            for &k in &keys {
                let t = pairs.entry(k).or_default();
                t.count += 1;
                t.occurs = push_occ(&mut occ, t.occurs, ji);
            }
        }
        // The pairs by (count, key), greatest first: a heap with lazy
        // deletion (an entry is current while `pairs` holds its count;
        // every change of a count pushes the new one), so the pair taken is
        // the greatest current (count, key), as an ordered set would give,
        // without its removals (a fifth of the lowering's instructions on
        // the bicycle when it was a `BTreeSet`). Only counts of two or more
        // are pushed: a pair held once is never taken, and one that comes
        // to be held twice is pushed then.
        let mut ranked: BinaryHeap<(u32, PairKey)> = pairs
            .iter()
            .filter(|(_, t)| t.count >= 2)
            .map(|(&k, t)| (t.count, k))
            .collect();
        let mut old_keys = Vec::new();
        let mut list = Vec::new();
        loop {
            let mut best = None;
            while let Some(&(n, k)) = ranked.peek() {
                if pairs.get(&k).map(|t| t.count) != Some(n) {
                    ranked.pop(); // stale
                    continue;
                }
                if n >= 2 {
                    best = Some(k);
                }
                break;
            }
            let Some(key) = best else { break };
            let (a, b) = key;
            let pv = if sums {
                self.intern(V::Sum(vec![a, b].into_boxed_slice()))
            } else {
                self.intern(V::Prod(vec![a, b].into_boxed_slice()))
            };
            list.clear();
            let t = pairs.get_mut(&key).expect("a current pair");
            let mut p = std::mem::replace(&mut t.occurs, NO_OCC);
            while p != NO_OCC {
                let (ji, next) = occ[p as usize];
                list.push(ji);
                p = next;
            }
            list.sort_unstable();
            list.dedup();
            for &ji in &list {
                let j = jobs[ji as usize];
                if j == pv {
                    continue;
                }
                // rewritten in place; left as it is where the pair is not in it
                let Some(plan) = self.plan[j as usize].as_mut() else {
                    continue;
                };
                let found = match pair_at(plan, a, b) {
                    Some(ij) => Some((ij, false)),
                    None if !a.1 && !b.1 => {
                        pair_at(plan, (a.0, true), (b.0, true)).map(|ij| (ij, true))
                    }
                    None => None,
                };
                let Some(((i, k), flipped)) = found else {
                    continue;
                };
                job_keys(plan, &mut old_keys);
                plan.remove(i.max(k));
                plan.remove(i.min(k));
                plan.push((pv, flipped));
                plan.sort_unstable();
                job_keys(plan, &mut keys);
                // The counts change by the difference of the two key sets:
                // a pair only in the old plan loses one (if counted), a pair
                // only in the new one gains one, a pair in both keeps its
                // count (or is counted once if it was not: as taking one
                // off and adding one back would). Every job that holds a
                // pair is on its list; the pair taken lost its list above.
                let (mut x, mut y) = (0, 0);
                while x < old_keys.len() || y < keys.len() {
                    let (ko, kn) = (old_keys.get(x), keys.get(y));
                    let ord = match (ko, kn) {
                        (Some(o), Some(n)) => o.cmp(n),
                        (Some(_), None) => std::cmp::Ordering::Less,
                        _ => std::cmp::Ordering::Greater,
                    };
                    match ord {
                        std::cmp::Ordering::Less => {
                            let k = old_keys[x];
                            x += 1;
                            if let Some(t) = pairs.get_mut(&k)
                                && t.count > 0
                            {
                                t.count -= 1;
                                if t.count >= 2 {
                                    ranked.push((t.count, k));
                                }
                            }
                        }
                        std::cmp::Ordering::Greater => {
                            let k = keys[y];
                            y += 1;
                            let t = pairs.entry(k).or_default();
                            t.count += 1;
                            if t.count >= 2 {
                                ranked.push((t.count, k));
                            }
                            t.occurs = push_occ(&mut occ, t.occurs, ji as usize);
                        }
                        std::cmp::Ordering::Equal => {
                            let k = keys[y];
                            x += 1;
                            y += 1;
                            let t = pairs.entry(k).or_default();
                            if t.count == 0 {
                                t.count = 1;
                            }
                            if k == key {
                                t.occurs = push_occ(&mut occ, t.occurs, ji as usize);
                            }
                        }
                    }
                }
            }
            if let Some(t) = pairs.get_mut(&key) {
                t.count = 0;
            }
        }
    }

    fn plan_len(&self, v: VId) -> usize {
        self.plan[v as usize].as_ref().map_or(0, Vec::len)
    }

    /// Pair extraction for long plans, in time and memory linear in their
    /// total length (Re-Pair): each plan is a sequence (sorted at first),
    /// and only pairs of neighbours are counted, by occurrence. The most
    /// frequent pair (ties: the greatest) is computed once and replaces
    /// each of its non-overlapping occurrences in place, where it forms new
    /// pairs with its neighbours; repeated while some pair occurs twice. A
    /// run of operands shared by several plans (`a·b·c·d·x`, `a·b·c·d·y`)
    /// so becomes one chain of products.
    fn share_runs(&mut self, sums: bool, jobs: &[VId]) {
        const NONE: u32 = u32::MAX;
        let mut ent: Vec<Entry> = Vec::new();
        let mut prv: Vec<u32> = Vec::new();
        let mut nxt: Vec<u32> = Vec::new();
        let mut starts: Vec<u32> = Vec::with_capacity(jobs.len());
        for &j in jobs {
            let p = self.plan[j as usize].as_deref().unwrap_or(&[]);
            let s = ent.len() as u32;
            starts.push(s);
            for (i, &e) in p.iter().enumerate() {
                let i = i as u32;
                ent.push(e);
                prv.push(if i == 0 { NONE } else { s + i - 1 });
                nxt.push(if i + 1 == p.len() as u32 {
                    NONE
                } else {
                    s + i + 1
                });
            }
        }
        let mut alive = vec![true; ent.len()];
        // occurrences by the position of their left operand; validated when used
        let mut occurs: FxMap<PairKey, Vec<u32>> = FxMap::default();
        let mut counts: FxMap<PairKey, u32> = FxMap::default();
        for p in 0..ent.len() {
            let q = nxt[p];
            if q != NONE {
                let k = pair_key(ent[p], ent[q as usize]);
                *counts.entry(k).or_default() += 1;
                occurs.entry(k).or_default().push(p as u32);
            }
        }
        let mut heap: BinaryHeap<(u32, PairKey)> = counts.iter().map(|(&k, &n)| (n, k)).collect();
        while let Some((n, key)) = heap.pop() {
            if counts.get(&key) != Some(&n) {
                continue; // stale
            }
            if n < 2 {
                break;
            }
            counts.remove(&key);
            let (a, b) = key;
            let pv = if sums {
                self.intern(V::Sum(vec![a, b].into_boxed_slice()))
            } else {
                self.intern(V::Prod(vec![a, b].into_boxed_slice()))
            };
            let mut list = occurs.remove(&key).unwrap_or_default();
            list.sort_unstable();
            list.dedup();
            let mut changed: Vec<PairKey> = Vec::new();
            for p in list {
                let p = p as usize;
                if !alive[p] || nxt[p] == NONE {
                    continue;
                }
                let q = nxt[p] as usize;
                let (x, y) = (ent[p], ent[q]);
                if pair_key(x, y) != key {
                    continue;
                }
                let l = prv[p];
                let r = nxt[q];
                let gone = [
                    (l != NONE).then(|| pair_key(ent[l as usize], x)),
                    (r != NONE).then(|| pair_key(y, ent[r as usize])),
                ];
                for k in gone.into_iter().flatten() {
                    if let Some(c) = counts.get_mut(&k) {
                        *c -= 1;
                        changed.push(k);
                    }
                }
                // a pair subtracted (or divided by) as a whole
                ent[p] = (pv, x.1 && y.1);
                alive[q] = false;
                nxt[p] = r;
                if r != NONE {
                    prv[r as usize] = p as u32;
                }
                for (s, t) in [(l, p as u32), (p as u32, r)] {
                    if s != NONE && t != NONE {
                        let k = pair_key(ent[s as usize], ent[t as usize]);
                        *counts.entry(k).or_default() += 1;
                        occurs.entry(k).or_default().push(s);
                        changed.push(k);
                    }
                }
            }
            changed.sort_unstable();
            changed.dedup();
            for k in changed {
                match counts.get(&k) {
                    Some(0) => {
                        counts.remove(&k);
                    }
                    Some(&c) => heap.push((c, k)),
                    None => {}
                }
            }
        }
        for (&j, &s) in jobs.iter().zip(&starts) {
            let mut p = s;
            let mut out = Vec::new();
            while p != NONE {
                out.push(ent[p as usize]);
                p = nxt[p as usize];
            }
            out.sort_unstable();
            self.plan[j as usize] = Some(out);
        }
    }

    /// The register of a value, emitting its instructions (operands first,
    /// each product's multiplications as soon as their operands exist). The
    /// walk keeps its own stack: values nest as deep as the input does.
    fn reg(&mut self, root: VId) -> u32 {
        if let Some(r) = self.regs[root as usize] {
            return r;
        }
        let mut stack = vec![self.frame(root)];
        loop {
            let f = stack.last_mut().expect("nonempty");
            if let Some(&(x, d)) = f.operands.get(f.next) {
                let Some(r) = self.regs[x as usize] else {
                    let child = self.frame(x);
                    stack.push(child);
                    continue;
                };
                f.next += 1;
                if matches!(self.vals[f.v as usize], V::Prod(_)) {
                    let acc = if d { &mut f.den } else { &mut f.num };
                    *acc = Some(match *acc {
                        Some(p) => self.em.emit(Op::Mul, p, r),
                        None => r,
                    });
                } else {
                    f.regs.push((r, d));
                }
                continue;
            }
            let f = stack.pop().expect("nonempty");
            let r = self.finish(f);
            if stack.is_empty() {
                return r;
            }
        }
    }

    /// A value to emit and its operands (the plan of a product or sum).
    fn frame(&self, v: VId) -> Frame {
        let operands = match &self.vals[v as usize] {
            V::Leaf(_) => Vec::new(),
            V::Un(_, a) | V::Pow(a, _) | V::Powf(a, _) => vec![(*a, false)],
            V::Prod(e) | V::Sum(e) => self.plan[v as usize].clone().unwrap_or_else(|| e.to_vec()),
        };
        Frame {
            v,
            operands,
            next: 0,
            num: None,
            den: None,
            regs: Vec::new(),
        }
    }

    /// Emits a value whose operands all have registers.
    fn finish(&mut self, f: Frame) -> u32 {
        let v = f.v;
        let a = f.regs.first().map_or(0, |x| x.0);
        let r = match self.vals[v as usize].clone() {
            V::Leaf(r) => r,
            V::Un(op, _) => self.em.emit(op, a, 0),
            V::Pow(_, k) => self.em.int_power(a, k),
            V::Powf(_, e) => {
                let c = self.em.konst(e.get());
                self.em.emit(Op::Powf, a, c)
            }
            V::Prod(_) => match (f.num, f.den) {
                (Some(n), Some(d)) => self.em.emit(Op::Div, n, d),
                (Some(n), None) => n,
                (None, Some(d)) => {
                    let one = self.em.konst(1.0);
                    self.em.emit(Op::Div, one, d)
                }
                (None, None) => self.em.konst(1.0),
            },
            V::Sum(_) => {
                let mut regs = f.regs;
                // positive operands first, so that subtractions need no unary minus
                regs.sort_by_key(|x| x.1);
                let mut acc = regs[0].0;
                let all_neg = regs[0].1;
                for &(r, n) in &regs[1..] {
                    acc = if n && !all_neg {
                        self.em.emit(Op::Sub, acc, r)
                    } else {
                        self.em.emit(Op::Add, acc, r)
                    };
                }
                if all_neg {
                    acc = self.em.emit(Op::Neg, acc, 0);
                }
                acc
            }
        };
        self.regs[v as usize] = Some(r);
        r
    }
}

/// A value being emitted by [`Lower::reg`].
struct Frame {
    v: VId,
    /// Operands in plan order (the argument of a unary operation or power).
    operands: Vec<Entry>,
    /// Operands done so far.
    next: usize,
    /// A product's numerator and denominator so far.
    num: Option<u32>,
    den: Option<u32>,
    /// A sum's (or unary operation's) operand registers so far.
    regs: Vec<(u32, bool)>,
}

impl Tape {
    /// Lowers `outputs` with the given input symbols (in register order),
    /// as the module documentation describes. `g` is not changed.
    pub fn build(g: &Graph, inputs: &[SymId], outputs: &[Id]) -> Result<Tape, TapeError> {
        Tape::build_measured(g, inputs, outputs).map(|(t, _)| t)
    }

    /// [`Tape::build`], also returning how much it handled.
    pub fn build_measured(
        g: &Graph,
        inputs: &[SymId],
        outputs: &[Id],
    ) -> Result<(Tape, LoweringWork), TapeError> {
        let size = dag_size(g, outputs);
        if size > MAX_DAG_SIZE {
            return Err(TapeError::TooLarge {
                size,
                limit: MAX_DAG_SIZE,
            });
        }
        // factored (within its budget), and as it is: the shorter tape
        let plain = || {
            let (w, roots) = workspace(g, outputs);
            Tape::lower(g, inputs, w, &roots, size)
        };
        let factored = || {
            let (mut w, roots) = workspace(g, outputs);
            factor_sums(&mut w, &roots, FACTOR_GROWTH * size)
                .map(|roots| Tape::lower(g, inputs, w, &roots, size))
        };
        // The two lowerings are independent (each on its own copy of the
        // outputs): above a size where a thread's start is small against
        // them they run side by side, the unfactored one on a second thread.
        let (factored, unfactored) = if size >= PARALLEL_MIN_SIZE {
            std::thread::scope(|s| {
                let other = s.spawn(plain);
                let f = factored();
                (f, other.join().expect("the unfactored lowering panicked"))
            })
        } else {
            match factored() {
                Some(f) => (Some(f), plain()),
                None => (None, plain()),
            }
        };
        match factored {
            Some(factored) => {
                let factored = factored?;
                let unfactored = unfactored?;
                // the factored form unless the other is clearly shorter
                // (by a tenth), so that a near tie keeps today's tapes
                Ok(
                    if 10 * unfactored.0.instrs.len() < 9 * factored.0.instrs.len() {
                        unfactored
                    } else {
                        factored
                    },
                )
            }
            None => unfactored,
        }
    }

    /// Stage 2 and 3 on the workspace `w` (factored or not).
    fn lower(
        g: &Graph,
        inputs: &[SymId],
        w: Graph,
        roots: &[Id],
        size: usize,
    ) -> Result<(Tape, LoweringWork), TapeError> {
        let factored = total_size(&w);
        let mut lw = Lower {
            source: g,
            w: &w,
            inputs,
            em: Emitter {
                const_base: inputs.len() as u32,
                consts: Vec::new(),
                const_lookup: FxMap::default(),
                instrs: Vec::new(),
                instr_lookup: FxMap::default(),
            },
            vals: Vec::new(),
            lookup: FxMap::default(),
            plan: Vec::new(),
            regs: Vec::new(),
        };
        let mut conv: Vec<Option<(f64, VId)>> = vec![None; w.len()];
        for id in w.reachable(roots) {
            conv[id.index()] = Some(lw.convert(id, &conv)?);
        }
        let outs: Vec<VId> = roots
            .iter()
            .map(|r| {
                let (c, v) = conv[r.index()].expect("converted");
                lw.materialize(c, v)
            })
            .collect();
        let live = lw.reachable(&outs);
        let mut prods = Vec::new();
        let mut sums = Vec::new();
        for &v in &live {
            match &lw.vals[v as usize] {
                V::Prod(e) => {
                    lw.plan[v as usize] = Some(e.to_vec());
                    prods.push(v);
                }
                V::Sum(e) => {
                    lw.plan[v as usize] = Some(e.to_vec());
                    sums.push(v);
                }
                _ => {}
            }
        }
        let plans = prods.iter().chain(&sums).map(|&v| lw.plan_len(v)).sum();
        lw.share_pairs(false, &prods);
        lw.share_pairs(true, &sums);
        let out_regs: Vec<u32> = outs.iter().map(|&v| lw.reg(v)).collect();
        let em = lw.em;
        let base = (inputs.len() + em.consts.len()) as u32;
        let fix = |r: u32| {
            if r & INSTR_TAG != 0 {
                (r & !INSTR_TAG) + base
            } else {
                r
            }
        };
        let instrs = em
            .instrs
            .iter()
            .map(|i| Instr {
                op: i.op,
                a: fix(i.a),
                b: if i.op.is_binary() { fix(i.b) } else { 0 },
            })
            .collect();
        let tape = Tape {
            n_inputs: inputs.len(),
            inputs: inputs.to_vec(),
            consts: em.consts,
            instrs,
            outputs: out_regs.into_iter().map(fix).collect(),
        };
        let work = LoweringWork {
            input: size,
            factored,
            plans,
            instrs: tape.instrs.len(),
        };
        Ok((tape, work))
    }

    /// Total number of registers.
    pub fn n_regs(&self) -> usize {
        self.n_inputs + self.consts.len() + self.instrs.len()
    }

    /// A scratch register file for [`Tape::eval_with`]: allocate once, reuse.
    pub fn scratch(&self) -> Vec<f64> {
        let mut r = vec![0.0; self.n_regs()];
        r[self.n_inputs..self.n_inputs + self.consts.len()].copy_from_slice(&self.consts);
        r
    }

    /// Evaluates into `out` using a scratch from [`Tape::scratch`]; no allocation.
    pub fn eval_with(&self, inputs: &[f64], scratch: &mut [f64], out: &mut [f64]) {
        let n = self.n_inputs;
        scratch[..n].copy_from_slice(&inputs[..n]);
        let base = n + self.consts.len();
        for (i, ins) in self.instrs.iter().enumerate() {
            let a = scratch[ins.a as usize];
            let v = match ins.op {
                Op::Add => a + scratch[ins.b as usize],
                Op::Sub => a - scratch[ins.b as usize],
                Op::Mul => a * scratch[ins.b as usize],
                Op::Div => a / scratch[ins.b as usize],
                Op::Neg => -a,
                Op::Sqrt => a.sqrt(),
                Op::Powi(k) => a.powi(k),
                Op::Powf => a.powf(scratch[ins.b as usize]),
                Op::Call(f) => f.apply(a),
            };
            scratch[base + i] = v;
        }
        for (o, &r) in out.iter_mut().zip(&self.outputs) {
            *o = scratch[r as usize];
        }
    }

    /// Evaluates the outputs (allocates; for one-off use).
    pub fn eval(&self, inputs: &[f64]) -> Vec<f64> {
        let mut s = self.scratch();
        let mut out = vec![0.0; self.outputs.len()];
        self.eval_with(inputs, &mut s, &mut out);
        out
    }

    /// Operation count: every instruction counts 1 (a fused `sin_cos` in
    /// emitted code counts 2, which is the same as a sine and a cosine here).
    pub fn op_count(&self) -> usize {
        self.instrs.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tape_matches_eval() {
        let mut g = Graph::new();
        let xs = g.symbol("x");
        let ys = g.symbol("y");
        let x = g.sym(xs);
        let y = g.sym(ys);
        let s = g.sin(x);
        let c = g.cos(y);
        let a = g.mul(s, c);
        let b = g.pow(a, 3.0);
        let d = g.div(b, x);
        let e = g.sqrt(y);
        let f = g.add_terms(2.5, &[(d, -3.0), (e, 1.0)]);
        let t = Tape::build(&g, &[xs, ys], &[f, b]).unwrap();
        let got = t.eval(&[0.7, 1.3]);
        let want = g.eval(&[f, b], &[0.7, 1.3]);
        for (a, b) in got.iter().zip(&want) {
            assert!((a - b).abs() <= 1e-15 * b.abs().max(1.0), "{a} vs {b}");
        }
    }

    #[test]
    fn unbound_symbol_is_an_error() {
        let mut g = Graph::new();
        let x = g.var("x");
        assert_eq!(
            Tape::build(&g, &[], &[x]).unwrap_err(),
            TapeError::UnboundSymbol("x".into())
        );
    }

    /// Symbols a, b, c, d, x, y and a tape of `outs`, checked against
    /// `Graph::eval` at one point; returns the operation count.
    fn lowered(g: &Graph, outs: &[Id]) -> usize {
        let inputs: Vec<SymId> = (0..g.symbol_count() as u32).map(SymId).collect();
        let t = Tape::build(g, &inputs, outs).unwrap();
        let env: Vec<f64> = (0..inputs.len()).map(|k| 0.3 + 0.7 * k as f64).collect();
        let (got, want) = (t.eval(&env), g.eval(outs, &env));
        for (a, b) in got.iter().zip(&want) {
            assert!((a - b).abs() <= 1e-14 * b.abs().max(1.0), "{a} vs {b}");
        }
        t.op_count()
    }

    fn vars(g: &mut Graph) -> [Id; 6] {
        ["a", "b", "c", "d", "x", "y"].map(|n| g.var(n))
    }

    #[test]
    fn sums_are_factored() {
        let mut g = Graph::new();
        let [a, b, c, _, x, _] = vars(&mut g);
        // x·a + 2·x·b + x² + c  →  x·(a + 2·b + x) + c: 5 operations, not 7
        let xa = g.mul(x, a);
        let xb = g.mul(x, b);
        let xx = g.mul(x, x);
        let s = g.add_terms(0.0, &[(xa, 1.0), (xb, 2.0), (xx, 1.0), (c, 1.0)]);
        assert_eq!(lowered(&g, &[s]), 5);
        // a common denominator: a/x + b/x → (a + b)/x
        let ax = g.div(a, x);
        let bx = g.div(b, x);
        let q = g.add(ax, bx);
        assert_eq!(lowered(&g, &[q]), 2);
    }

    #[test]
    fn equal_coefficients_share_one_multiplication() {
        let mut g = Graph::new();
        let [a, b, c, ..] = vars(&mut g);
        let s = g.add_terms(1.0, &[(a, 0.5), (b, -0.5), (c, 3.0)]);
        // 0.5·(a − b) + 3·c + 1
        assert_eq!(lowered(&g, &[s]), 5);
    }

    #[test]
    fn sine_squared_plus_cosine_squared_is_one() {
        let mut g = Graph::new();
        let [a, b, _, _, x, _] = vars(&mut g);
        let (s, c) = (g.sin(x), g.cos(x));
        let (s2, c2) = (g.pow(s, 2.0), g.pow(c, 2.0));
        let ab = g.mul(a, b);
        let t1 = g.mul(ab, s2);
        let t2 = g.mul(ab, c2);
        let e = g.add_terms(0.0, &[(t1, 2.0), (t2, 2.0), (a, 1.0)]);
        // 2·a·b + a
        assert!(lowered(&g, &[e]) <= 3);
    }

    #[test]
    fn pairs_are_shared_across_products_and_sums() {
        let mut g = Graph::new();
        let [a, b, c, d, x, y] = vars(&mut g);
        // a·c·d and b·c·d share c·d; x + a + b and y + a + b share a + b
        let p1 = g.product(&[a, c, d]);
        let p2 = g.product(&[b, c, d]);
        let s1 = g.sum(&[x, a, b]);
        let s2 = g.sum(&[y, a, b]);
        assert_eq!(lowered(&g, &[p1, p2, s1, s2]), 6);
        // a − b and b − a are one subtraction and a sign:
        // x·(a − b) + y·(b − a) = (x − y)·(a − b)
        let d1 = g.sub(a, b);
        let d2 = g.sub(b, a);
        let xd1 = g.mul(x, d1);
        let yd2 = g.mul(y, d2);
        let e = g.add(xd1, yd2);
        assert_eq!(lowered(&g, &[e]), 3);
    }

    #[test]
    fn negated_outputs_swap_a_difference() {
        let mut g = Graph::new();
        let [a, b, _, _, x, _] = vars(&mut g);
        let d = g.sub(a, b);
        let p = g.mul(x, d);
        let n = g.neg(p);
        // −x·(a − b) is x·(b − a): no unary minus
        assert_eq!(lowered(&g, &[n]), 2);
    }
}
