//! Lowering of DAG outputs to a straight-line program, and its evaluation.
//!
//! A [`Tape`] is the common lowered form of a set of outputs: a list of
//! binary and unary f64 instructions over a register file that holds the
//! inputs first, then the constants, then one register per instruction.
//! Instructions are hash-consed as they are lowered, so a subexpression shared
//! by several outputs (or produced twice by the lowering, such as `b·b` for
//! both `b²` and `b³`) is computed once: this is the common-subexpression
//! elimination for everything downstream. The emitter ([`crate::emit`]) prints
//! a tape as Rust; [`Tape::eval`] interprets it, so equations derived at run
//! time are evaluated without compiling anything.

use std::collections::HashMap;

use crate::expr::{Graph, Id, Node, SymId};

/// An instruction's operation.
#[derive(Clone, Copy, PartialEq, Debug)]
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
    /// `a.sin()`
    Sin,
    /// `a.cos()`
    Cos,
    /// `a.tan()`
    Tan,
    /// `a.exp()`
    Exp,
    /// `a.ln()`
    Ln,
    /// `a.abs()`
    Abs,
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
            Op::Sin => (8, 0),
            Op::Cos => (9, 0),
            Op::Tan => (10, 0),
            Op::Exp => (11, 0),
            Op::Ln => (12, 0),
            Op::Abs => (13, 0),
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

struct Builder<'g> {
    g: &'g Graph,
    n_inputs: usize,
    consts: Vec<f64>,
    const_lookup: HashMap<u64, u32>,
    instrs: Vec<Instr>,
    instr_lookup: HashMap<((u8, i32), u32, u32), u32>,
    reg_of: HashMap<Id, u32>,
    const_base: u32,
}

/// Registers of instructions are numbered after inputs and constants; while
/// building we do not know how many constants there will be, so instruction
/// registers are provisionally tagged with a high bit and renumbered at the end.
const INSTR_TAG: u32 = 1 << 31;

impl Builder<'_> {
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

    /// `|e|`-th power of `b`, for the magnitude of an exponent.
    fn power(&mut self, b: u32, e: f64) -> u32 {
        let half = (e * 2.0).fract() == 0.0 && e.fract() != 0.0;
        let int_part = e.trunc();
        if e.fract() == 0.0 {
            self.int_power(b, e as i64)
        } else if half && e < 64.0 {
            let s = self.emit(Op::Sqrt, b, 0);
            if int_part == 0.0 {
                s
            } else {
                let p = self.int_power(b, int_part as i64);
                self.emit(Op::Mul, p, s)
            }
        } else {
            let c = self.konst(e);
            self.emit(Op::Powf, b, c)
        }
    }

    fn int_power(&mut self, b: u32, n: i64) -> u32 {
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
            _ => self.emit(
                Op::Powi(n.clamp(i32::MIN as i64, i32::MAX as i64) as i32),
                b,
                0,
            ),
        }
    }

    fn product(&mut self, regs: &[u32]) -> Option<u32> {
        let mut it = regs.iter();
        let first = *it.next()?;
        Some(it.fold(first, |acc, &r| self.emit(Op::Mul, acc, r)))
    }

    fn lower(&mut self, id: Id) -> Result<u32, TapeError> {
        if let Some(&r) = self.reg_of.get(&id) {
            return Ok(r);
        }
        let r = match self.g.node(id) {
            Node::Num(n) => self.konst(n.get()),
            Node::Sym(s) => {
                return Err(TapeError::UnboundSymbol(self.g.symbol_name(*s).to_string()));
            }
            Node::Call(f, a) => {
                let a = self.reg_of[a];
                let op = match f {
                    crate::expr::Func::Sin => Op::Sin,
                    crate::expr::Func::Cos => Op::Cos,
                    crate::expr::Func::Tan => Op::Tan,
                    crate::expr::Func::Exp => Op::Exp,
                    crate::expr::Func::Ln => Op::Ln,
                    crate::expr::Func::Abs => Op::Abs,
                };
                self.emit(op, a, 0)
            }
            Node::Mul(factors) => {
                let mut num = Vec::new();
                let mut den = Vec::new();
                for (b, e) in factors.iter() {
                    let br = self.reg_of[b];
                    let e = e.get();
                    if e > 0.0 {
                        let p = self.power(br, e);
                        num.push(p);
                    } else {
                        let p = self.power(br, -e);
                        den.push(p);
                    }
                }
                match (self.product(&num), self.product(&den)) {
                    (Some(n), Some(d)) => self.emit(Op::Div, n, d),
                    (Some(n), None) => n,
                    (None, Some(d)) => {
                        let one = self.konst(1.0);
                        self.emit(Op::Div, one, d)
                    }
                    (None, None) => self.konst(1.0),
                }
            }
            Node::Add(c0, terms) => {
                // Positive terms first, then subtract the negative ones, so
                // that no unary minus is needed unless every term is negative.
                let mut pos = Vec::new();
                let mut neg = Vec::new();
                for (t, c) in terms.iter() {
                    let tr = self.reg_of[t];
                    let c = c.get();
                    let mag = c.abs();
                    let v = if mag == 1.0 {
                        tr
                    } else {
                        let k = self.konst(mag);
                        self.emit(Op::Mul, k, tr)
                    };
                    if c > 0.0 { pos.push(v) } else { neg.push(v) }
                }
                let c0 = c0.get();
                let mut acc = match pos.first() {
                    Some(&p) => {
                        let mut acc = p;
                        for &q in &pos[1..] {
                            acc = self.emit(Op::Add, acc, q);
                        }
                        for &q in &neg {
                            acc = self.emit(Op::Sub, acc, q);
                        }
                        acc
                    }
                    None if c0 != 0.0 => {
                        let mut acc = self.konst(c0);
                        for &q in &neg {
                            acc = self.emit(Op::Sub, acc, q);
                        }
                        self.reg_of.insert(id, acc);
                        return Ok(acc);
                    }
                    None => {
                        let mut acc = neg[0];
                        for &q in &neg[1..] {
                            acc = self.emit(Op::Add, acc, q);
                        }
                        self.emit(Op::Neg, acc, 0)
                    }
                };
                if c0 > 0.0 {
                    let k = self.konst(c0);
                    acc = self.emit(Op::Add, acc, k);
                } else if c0 < 0.0 {
                    let k = self.konst(-c0);
                    acc = self.emit(Op::Sub, acc, k);
                }
                acc
            }
        };
        self.reg_of.insert(id, r);
        Ok(r)
    }
}

impl Tape {
    /// Lowers `outputs` with the given input symbols (in register order).
    pub fn build(g: &Graph, inputs: &[SymId], outputs: &[Id]) -> Result<Tape, TapeError> {
        let mut b = Builder {
            g,
            n_inputs: inputs.len(),
            consts: Vec::new(),
            const_lookup: HashMap::new(),
            instrs: Vec::new(),
            instr_lookup: HashMap::new(),
            reg_of: HashMap::new(),
            const_base: inputs.len() as u32,
        };
        let order = g.reachable(outputs);
        for &id in &order {
            if let Node::Sym(s) = g.node(id)
                && let Some(k) = inputs.iter().position(|i| i == s)
            {
                b.reg_of.insert(id, k as u32);
            }
        }
        for &id in &order {
            b.lower(id)?;
        }
        let outs: Vec<u32> = outputs.iter().map(|o| b.reg_of[o]).collect();
        let base = (b.n_inputs + b.consts.len()) as u32;
        let fix = |r: u32| {
            if r & INSTR_TAG != 0 {
                (r & !INSTR_TAG) + base
            } else {
                r
            }
        };
        let instrs = b
            .instrs
            .iter()
            .map(|i| Instr {
                op: i.op,
                a: fix(i.a),
                b: if i.op.is_binary() { fix(i.b) } else { 0 },
            })
            .collect();
        Ok(Tape {
            n_inputs: inputs.len(),
            inputs: inputs.to_vec(),
            consts: b.consts,
            instrs,
            outputs: outs.into_iter().map(fix).collect(),
        })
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
                Op::Sin => a.sin(),
                Op::Cos => a.cos(),
                Op::Tan => a.tan(),
                Op::Exp => a.exp(),
                Op::Ln => a.ln(),
                Op::Abs => a.abs(),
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
}
