//! Emission of flat Rust from tapes.
//!
//! Each function is one straight line of f64 arithmetic: a `let` per value
//! used more than once (named `t0, t1, ...` in topological order, so the
//! output is byte-identical from run to run), single-use values inlined with
//! only the parentheses the tape's evaluation order needs, sine and cosine of
//! the same argument from one `sin_cos` (std's, or the function that
//! [`EmitOptions`] names), no loops, no allocation, no other calls than
//! f64 methods. `xdot` solves `M u̇ = f` inline by an unrolled
//! LDLᵀ factorisation (M is symmetric positive definite; a non-positive
//! pivot gives NaN through a square root of the smallest pivot, which the
//! runtime reports).
//!
//! The emitter writes the module's final text directly, in one pass into a
//! `String` (no token streams, no pretty-printer): 4-space indentation, one
//! `let` per line, `///` doc comments, attributes on their own lines, and
//! array literals over [`WIDTH`] columns broken one element per line (long
//! arithmetic stays on one line). Consumers that need tokens (the derive
//! macro) parse the text; the tokens are the ones the quote-based emitter
//! this replaced produced (issue 26).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::expr::Func;
use crate::jacobian::JacobianTape;
use crate::model::{Domain, Model, ModelTapes};
use crate::tape::{Op, Tape, TapeError};
use crate::top::ModelError;

/// Lines of emitted code are kept within this many columns where they can
/// be broken (array literals); a long expression stays on one line.
pub const WIDTH: usize = 100;

/// A Rust expression's text with its precedence: 0 additive,
/// 1 multiplicative, 2 unary minus, 3 atom (literal, name, method call,
/// parenthesised).
#[derive(Clone)]
struct Code {
    s: String,
    prec: u8,
}

impl Code {
    fn atom(s: String) -> Code {
        Code { s, prec: 3 }
    }
    /// Appends the expression to `out`, parenthesised unless it binds at
    /// least as tightly as `p`.
    fn push_at_least(&self, p: u8, out: &mut String) {
        if self.prec >= p {
            out.push_str(&self.s);
        } else {
            out.push('(');
            out.push_str(&self.s);
            out.push(')');
        }
    }
}

/// Appends `v` as proc-macro2's `Literal::f64_unsuffixed` prints it: its
/// `Display`, with `.0` appended when that has no point.
fn push_float_lit(v: f64, out: &mut String) {
    let start = out.len();
    let _ = write!(out, "{v}");
    if !out[start..].contains('.') {
        out.push_str(".0");
    }
}

/// A float as an expression: the literal of its magnitude, with a unary
/// minus (precedence 2) when it is negative (or negative zero).
fn float(v: f64) -> Code {
    let mut s = String::new();
    if v < 0.0 || (v == 0.0 && v.is_sign_negative()) {
        s.push('-');
        push_float_lit(v.abs(), &mut s);
        Code { s, prec: 2 }
    } else {
        push_float_lit(v, &mut s);
        Code::atom(s)
    }
}

/// Appends `s` as a string literal, escaped as proc-macro2's
/// `Literal::string` escapes it (`char::escape_debug`, except that `'` stays
/// and a NUL before an octal digit is `\x00`).
fn push_str_lit(s: &str, out: &mut String) {
    out.push('"');
    // printable ASCII but `"` and `\` is its own escape
    if s.bytes()
        .all(|b| (0x20..0x7f).contains(&b) && b != b'"' && b != b'\\')
    {
        out.push_str(s);
        out.push('"');
        return;
    }
    let mut chars = s.chars();
    while let Some(ch) = chars.next() {
        if ch == '\0' {
            out.push_str(if chars.as_str().starts_with(|n: char| n.is_digit(8)) {
                r"\x00"
            } else {
                r"\0"
            });
        } else if ch == '\'' {
            out.push(ch);
        } else {
            out.extend(ch.escape_debug());
        }
    }
    out.push('"');
}

/// `s` as a string literal ([`push_str_lit`]).
fn str_lit(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 2);
    push_str_lit(s, &mut out);
    out
}

/// Writes a doc comment line at `indent`: `/// text` (the doc is the
/// space-prefixed ` text`), or `#[doc = "..."]` when the text cannot be a
/// line comment (it holds a line break).
fn push_doc(out: &mut String, indent: usize, text: &str) {
    push_indent(out, indent);
    if text.contains(['\n', '\r']) {
        out.push_str("#[doc = ");
        push_str_lit(&format!(" {text}"), out);
        out.push_str("]\n");
    } else {
        out.push_str("/// ");
        out.push_str(text);
        out.push('\n');
    }
}

fn push_indent(out: &mut String, indent: usize) {
    for _ in 0..indent {
        out.push(' ');
    }
}

/// Columns `s` takes.
fn width(s: &str) -> usize {
    if s.is_ascii() {
        s.len()
    } else {
        s.chars().count()
    }
}

/// Writes the array literal `head[items]tail` and a newline at `indent`:
/// on one line if it fits in [`WIDTH`] columns, else one element per line
/// (`trailing`: a comma after the last element too, as the tokens have it).
fn push_array(
    out: &mut String,
    indent: usize,
    head: &str,
    items: &[String],
    tail: &str,
    trailing: bool,
) {
    let sum: usize = items.iter().map(|s| width(s) + 2).sum();
    let one_line = indent + width(head) + 2 + sum + width(tail) - if trailing { 1 } else { 2 };
    push_indent(out, indent);
    out.push_str(head);
    out.push('[');
    if items.is_empty() || one_line <= WIDTH {
        for (k, it) in items.iter().enumerate() {
            if k > 0 {
                out.push_str(", ");
            }
            out.push_str(it);
        }
        if trailing && !items.is_empty() {
            out.push(',');
        }
    } else {
        out.push('\n');
        for (k, it) in items.iter().enumerate() {
            push_indent(out, indent + 4);
            out.push_str(it);
            if trailing || k + 1 < items.len() {
                out.push(',');
            }
            out.push('\n');
        }
        push_indent(out, indent);
    }
    out.push(']');
    out.push_str(tail);
    out.push('\n');
}

/// `[a, b, c]` on one line.
fn one_line_array(items: &[String]) -> String {
    let mut s = String::from("[");
    for (k, it) in items.iter().enumerate() {
        if k > 0 {
            s.push_str(", ");
        }
        s.push_str(it);
    }
    s.push(']');
    s
}

/// Writes the nested array literal `head[[row], [row], ...]tail` at
/// `indent`: on one line if it fits, else one row per line, each row
/// itself broken if it does not fit.
fn push_nested_array(
    out: &mut String,
    indent: usize,
    head: &str,
    rows: &[Vec<String>],
    tail: &str,
) {
    let lines: Vec<String> = rows.iter().map(|r| one_line_array(r)).collect();
    let sum: usize = lines.iter().map(|s| width(s) + 2).sum();
    let one_line = indent + width(head) + sum + width(tail);
    push_indent(out, indent);
    out.push_str(head);
    out.push('[');
    if rows.is_empty() || one_line <= WIDTH {
        out.push_str(&lines.join(", "));
        out.push(']');
        out.push_str(tail);
        out.push('\n');
        return;
    }
    out.push('\n');
    for (k, (row, line)) in rows.iter().zip(&lines).enumerate() {
        let comma = if k + 1 < rows.len() { "," } else { "" };
        if indent + 4 + width(line) + comma.len() <= WIDTH {
            push_indent(out, indent + 4);
            out.push_str(line);
            out.push_str(comma);
            out.push('\n');
        } else {
            push_array(out, indent + 4, "", row, comma, false);
        }
    }
    push_indent(out, indent);
    out.push(']');
    out.push_str(tail);
    out.push('\n');
}

/// Statements and output expressions for a tape, with inputs given as names.
struct Body {
    /// The bindings of the used inputs and the `let`s, one per line,
    /// indented for a function body.
    stmts: String,
    outputs: Vec<String>,
}

/// A path to a function, e.g. `::kanegen_runtime::math::sin_cos`: Rust
/// path syntax (`::`-separated identifiers, optionally with a leading
/// `::`), checked when made.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FnPath(String);

impl FnPath {
    /// `path` if it is a plain Rust path (identifiers separated by `::`, an
    /// optional leading `::`, no generic arguments), else why not.
    pub fn new(path: &str) -> Result<FnPath, String> {
        let p: syn::Path =
            syn::parse_str(path).map_err(|e| format!("`{path}` is not a Rust path: {e}"))?;
        if p.segments.iter().any(|s| !s.arguments.is_none()) {
            return Err(format!(
                "`{path}`: a function path without generic arguments"
            ));
        }
        let mut s = String::new();
        if p.leading_colon.is_some() {
            s.push_str("::");
        }
        for (k, seg) in p.segments.iter().enumerate() {
            if k > 0 {
                s.push_str("::");
            }
            let _ = write!(s, "{}", seg.ident);
        }
        Ok(FnPath(s))
    }
    /// The path's text.
    pub fn as_str(&self) -> &str {
        &self.0
    }
}

impl std::fmt::Display for FnPath {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

/// Choices in the emitted code that depend on where it is compiled.
#[derive(Clone, Debug, Default)]
pub struct EmitOptions {
    /// The function that computes `(sin x, cos x)`: `None` for std's
    /// `x.sin_cos()` (self-contained output), or the path of a
    /// `fn(f64) -> (f64, f64)`, e.g. `::kanegen_runtime::math::sin_cos`
    /// for the derive macro.
    pub sin_cos: Option<FnPath>,
    /// Largest mass matrix solved loop-free (`None`: [`UNROLL_MAX`]).
    pub unroll_max: Option<usize>,
    /// Largest Jacobian tape (in operations) emitted as `jacobian` (`None`:
    /// [`JACOBIAN_MAX_OPS`]); a larger one is left out, and the system's
    /// `jacobian` then reports none (the tape has it). `Some(0)`: no
    /// Jacobian at all, not even derived (it costs several times the
    /// equations' own lowering: `Stats::jacobian_ms`).
    pub jacobian_max_ops: Option<usize>,
}

/// Jacobians up to this many operations are emitted. rustc 1.95 (LLVM 22)
/// crashed with SIGSEGV while writing the full DWARF debug information
/// (`DwarfCompileUnit::applyConcreteDbgVariableAttributes`) of the
/// bicycle's 15,565-operation `jacobian` (about 5,000 `let`s, each a nested
/// scope): with `-C debuginfo=2` it crashes, with `debuginfo=0` or `1` it
/// compiles in 3-4 s at opt-level 1, and with `RUST_MIN_STACK=268435456`
/// `debuginfo=2` compiles too, so it is rustc's stack. The top's and the
/// pendulums' Jacobians are under 3,000 operations.
pub const JACOBIAN_MAX_OPS: usize = 8_000;

/// The runtime's `sin_cos`, which [`EmitOptions::runtime`] names.
const RUNTIME_SIN_COS: &str = "::kanegen_runtime::math::sin_cos";

impl EmitOptions {
    /// What the derive macro emits: sine and cosine from
    /// `::kanegen_runtime::math::sin_cos` (see that function for why).
    pub fn runtime() -> EmitOptions {
        EmitOptions {
            // a known-good path: not parsed again on every emission
            sin_cos: Some(FnPath(RUNTIME_SIN_COS.to_string())),
            unroll_max: None,
            jacobian_max_ops: None,
        }
    }
}

/// Indentation of a function body's statements.
const BODY: &str = "    ";

fn emit_body(tape: &Tape, input_names: &[String], binds: &[String], opts: &EmitOptions) -> Body {
    let n_in = tape.n_inputs;
    let base = n_in + tape.consts.len();
    let n = tape.instrs.len();
    let mut uses = vec![0usize; tape.n_regs()];
    for ins in &tape.instrs {
        uses[ins.a as usize] += 1;
        if ins.op.is_binary() {
            uses[ins.b as usize] += 1;
        }
    }
    for &o in &tape.outputs {
        uses[o as usize] += 2; // outputs are always named
    }
    // pair sin and cos of the same argument
    let mut partner: Vec<Option<usize>> = vec![None; n];
    for (i, ins) in tape.instrs.iter().enumerate() {
        if ins.op == Op::Call(Func::Sin)
            && let Some(j) = tape
                .instrs
                .iter()
                .position(|k| k.op == Op::Call(Func::Cos) && k.a == ins.a)
        {
            partner[i] = Some(j);
            partner[j] = Some(i);
        }
    }
    let mut code: Vec<Option<Code>> = vec![None; tape.n_regs()];
    let mut used_inputs = vec![false; n_in];
    for (k, name) in input_names.iter().enumerate().take(n_in) {
        code[k] = Some(Code::atom(name.clone()));
    }
    for (k, &c) in tape.consts.iter().enumerate() {
        code[n_in + k] = Some(float(c));
    }
    let mut stmts = String::new();
    let mut next_temp = 0usize;
    // a single-use value is moved into its one consumer, not copied
    let take = |code: &mut Vec<Option<Code>>, reg: usize| -> Code {
        if reg >= base && uses[reg] == 1 {
            code[reg].take().expect("operand emitted")
        } else {
            code[reg].clone().expect("operand emitted")
        }
    };
    for (i, ins) in tape.instrs.iter().enumerate() {
        let r = base + i;
        if code[r].is_some() {
            continue; // the cosine half of an emitted sin_cos
        }
        let a_reg = ins.a as usize;
        if a_reg < n_in {
            used_inputs[a_reg] = true;
        }
        if ins.op.is_binary() && (ins.b as usize) < n_in {
            used_inputs[ins.b as usize] = true;
        }
        if let Some(j) = partner[i] {
            let a = take(&mut code, a_reg);
            let (s, c) = (next_temp, next_temp + 1);
            next_temp += 2;
            let _ = write!(stmts, "{BODY}let (t{s}, t{c}) = ");
            match &opts.sin_cos {
                None => {
                    a.push_at_least(3, &mut stmts);
                    stmts.push_str(".sin_cos();\n");
                }
                Some(f) => {
                    stmts.push_str(f.as_str());
                    stmts.push('(');
                    a.push_at_least(3, &mut stmts);
                    stmts.push_str(");\n");
                }
            }
            let (si, ci) = if ins.op == Op::Call(Func::Sin) {
                (i, j)
            } else {
                (j, i)
            };
            code[base + si] = Some(Code::atom(format!("t{s}")));
            code[base + ci] = Some(Code::atom(format!("t{c}")));
            continue;
        }
        let a = take(&mut code, a_reg);
        let b = if ins.op.is_binary() {
            Some(take(&mut code, ins.b as usize))
        } else {
            None
        };
        let b_len = b.as_ref().map_or(0, |b| b.s.len());
        let mut s = String::with_capacity(a.s.len() + b_len + 16);
        let binary = |s: &mut String, pa: u8, op: &str, pb: u8| {
            a.push_at_least(pa, s);
            s.push_str(op);
            b.as_ref().expect("binary").push_at_least(pb, s);
        };
        let prec = match ins.op {
            Op::Add => {
                binary(&mut s, 0, " + ", 1);
                0
            }
            Op::Sub => {
                binary(&mut s, 0, " - ", 1);
                0
            }
            Op::Mul => {
                binary(&mut s, 1, " * ", 2);
                1
            }
            Op::Div => {
                binary(&mut s, 1, " / ", 2);
                1
            }
            Op::Neg => {
                s.push('-');
                a.push_at_least(3, &mut s);
                2
            }
            Op::Powi(k) => {
                a.push_at_least(3, &mut s);
                let _ = write!(s, ".powi({k})");
                3
            }
            Op::Powf => {
                a.push_at_least(3, &mut s);
                s.push_str(".powf(");
                s.push_str(&b.as_ref().expect("binary").s);
                s.push(')');
                3
            }
            op => {
                a.push_at_least(3, &mut s);
                s.push('.');
                s.push_str(match op {
                    Op::Sqrt => "sqrt",
                    Op::Call(f) => f.name(),
                    _ => unreachable!("binary and power ops handled above"),
                });
                s.push_str("()");
                3
            }
        };
        code[r] = Some(if uses[r] > 1 {
            let t = next_temp;
            next_temp += 1;
            let _ = writeln!(stmts, "{BODY}let t{t} = {s};");
            Code::atom(format!("t{t}"))
        } else {
            Code { s, prec }
        });
    }
    let outputs = tape
        .outputs
        .iter()
        .map(|&o| {
            if (o as usize) < n_in {
                used_inputs[o as usize] = true;
            }
            code[o as usize].as_ref().expect("output emitted").s.clone()
        })
        .collect();
    // bind only the inputs that are used
    let mut all = String::with_capacity(stmts.len() + 24 * binds.len());
    for (b, _) in binds.iter().zip(&used_inputs).filter(|(_, u)| **u) {
        all.push_str(BODY);
        all.push_str(b);
        all.push('\n');
    }
    all.push_str(&stmts);
    Body {
        stmts: all,
        outputs,
    }
}

// ---------------------------------------------------------------------------
// Any model: consts, xdot with a solve of its size, mass matrix, forcing,
// outputs, and the runtime trait
// ---------------------------------------------------------------------------

/// Mass matrices up to this size are solved by a loop-free LDLᵀ written out
/// entry by entry; larger ones by the same LDLᵀ as loops over stack arrays.
/// `cargo bench --bench solve_crossover` found no crossover up to n = 21:
/// the two are level at n <= 4 and the unrolled solve is 1.4-3x faster from
/// n = 6 on (docs/scaling.md), so loops are kept for sizes past the measured
/// range, where the unrolled code (n³/3 operations) grows past ~5,000 lines.
pub const UNROLL_MAX: usize = 24;

/// True for names the emitted functions use for their own locals.
fn is_local_name(s: &str) -> bool {
    let digits = |t: &str| !t.is_empty() && t.chars().all(|c| c.is_ascii_digit());
    let pair = |t: &str| {
        t.split_once('_')
            .is_some_and(|(a, b)| digits(a) && digits(b))
    };
    ["x", "p", "inp", "a", "b", "l", "dd", "min_d", "guard"].contains(&s)
        || ["t", "d", "y", "w", "f", "inv_d"]
            .iter()
            .any(|pre| s.strip_prefix(pre).is_some_and(digits))
        || ["l", "e", "m"]
            .iter()
            .any(|pre| s.strip_prefix(pre).is_some_and(pair))
        || s.strip_prefix("in_").is_some_and(digits)
}

/// The Rust name a state, parameter or input is bound to in emitted code:
/// its own name where that is a usable identifier, else `in_<k>`.
fn binding_name(name: &str, k: usize, taken: &mut std::collections::BTreeSet<String>) -> String {
    // `taken` starts with the module's own items (its consts and struct): a
    // `let N = p[0];` would be a pattern against the const N
    let usable =
        syn::parse_str::<syn::Ident>(name).is_ok() && !is_local_name(name) && !taken.contains(name);
    let s = if usable {
        name.to_string()
    } else {
        format!("in_{k}")
    };
    taken.insert(s.clone());
    s
}

/// Input names and their bindings (`let q1 = x[0];`) for a model's
/// functions: the state from `x`, the parameters from `p`, the inputs from
/// `inp`.
fn model_inputs(model: &Model) -> (Vec<String>, Vec<String>) {
    let mut taken: std::collections::BTreeSet<String> = crate::model::MODULE_CONSTS
        .iter()
        .map(|s| s.to_string())
        .chain([camel_case(&model.name)])
        .collect();
    let mut names = Vec::new();
    let mut binds = Vec::new();
    let groups: [(Vec<String>, &str); 3] = [
        (model.state_names(), "x"),
        (model.params.iter().map(|q| q.name.clone()).collect(), "p"),
        (model.inputs.iter().map(|q| q.name.clone()).collect(), "inp"),
    ];
    for (group, array) in groups {
        for (k, name) in group.iter().enumerate() {
            let id = binding_name(name, names.len(), &mut taken);
            binds.push(format!("let {id} = {array}[{k}];"));
            names.push(id);
        }
    }
    (names, binds)
}

/// The value of register `r` when it holds a constant.
fn const_value(tape: &Tape, r: u32) -> Option<f64> {
    let r = r as usize;
    (r >= tape.n_inputs)
        .then(|| tape.consts.get(r - tape.n_inputs).copied())
        .flatten()
}

/// An entry of the solve: its code, or a known zero.
#[derive(Clone)]
enum Entry {
    Zero,
    Code(String),
}

impl Entry {
    fn of(s: &str, tape_zero: bool) -> Entry {
        if tape_zero {
            Entry::Zero
        } else {
            Entry::Code(s.to_string())
        }
    }
    /// The entry's code, `0.0` for a zero.
    fn text(&self) -> &str {
        match self {
            Entry::Zero => "0.0",
            Entry::Code(c) => c,
        }
    }
}

/// `base - Σ l·e` over the nonzero products, left to right; None when
/// everything is zero.
fn minus_products<'a>(
    base: &Entry,
    products: impl Iterator<Item = (&'a Entry, &'a Entry)>,
) -> Entry {
    let mut acc: Option<String> = match base {
        Entry::Zero => None,
        Entry::Code(c) => Some(c.clone()),
    };
    for (l, e) in products {
        if let (Entry::Code(l), Entry::Code(e)) = (l, e) {
            match &mut acc {
                None => acc = Some(format!("-({l} * {e})")),
                Some(a) => {
                    let _ = write!(a, " - {l} * {e}");
                }
            }
        }
    }
    acc.map_or(Entry::Zero, Entry::Code)
}

/// The unrolled LDLᵀ solve of `M w = f`, `M` given by its upper triangle
/// (`upper[r][c]`, `r <= c`): its statements (appended to `st`, one per
/// line) and the solution's names. The
/// order of operations is the one `xdot` always had for the 3×3 top:
/// `e_ij = a_ij − Σ_{k<j} l_ik e_jk`, `d_j = a_jj − Σ_{k<j} l_jk e_jk`,
/// `l_ij = e_ij / d_j` (by the reciprocal), forward `y_i = f_i − Σ l_ik y_k`,
/// back `w_i = y_i / d_i − Σ_{k>i} l_ki w_k`; the last pivot divides, and
/// adding `0 / √min(d)` makes every result NaN unless all pivots are
/// positive (M positive definite): NaN for a negative pivot (the root) and
/// for a zero one (0 / 0), as the tape's Cholesky refuses both. (It was
/// `0 · √min(d)`, which let a zero pivot through: a speed that carries no
/// inertia gave finite, meaningless accelerations.)
fn unrolled_ldlt(upper: &[Vec<Entry>], f: &[Entry], st: &mut String) -> Vec<String> {
    let n = f.len();
    let mut e: Vec<Vec<Entry>> = vec![vec![Entry::Zero; n]; n]; // e[i][j], i > j
    let mut l: Vec<Vec<Entry>> = vec![vec![Entry::Zero; n]; n];
    let mut d: Vec<String> = Vec::new();
    let mut inv: Vec<String> = Vec::new();
    for j in 0..n {
        // the pivot
        let prods = (0..j).map(|k| (&l[j][k], &e[j][k]));
        let dj = match minus_products(&upper[j][j], prods) {
            Entry::Code(c) if j == 0 => c,
            Entry::Code(c) => {
                let _ = writeln!(st, "{BODY}let d{j} = {c};");
                format!("d{j}")
            }
            Entry::Zero => "0.0".to_string(),
        };
        if j + 1 < n {
            let _ = writeln!(st, "{BODY}let inv_d{j} = 1.0 / {dj};");
            inv.push(format!("inv_d{j}"));
        }
        d.push(dj);
        for i in j + 1..n {
            let prods = (0..j).map(|k| (&l[i][k], &e[j][k]));
            let eij = match minus_products(&upper[j][i], prods) {
                Entry::Code(c) if j == 0 => Entry::Code(c),
                Entry::Code(c) => {
                    let _ = writeln!(st, "{BODY}let e{i}_{j} = {c};");
                    Entry::Code(format!("e{i}_{j}"))
                }
                Entry::Zero => Entry::Zero,
            };
            if let Entry::Code(c) = &eij {
                let _ = writeln!(st, "{BODY}let l{i}_{j} = {c} * {};", inv[j]);
                l[i][j] = Entry::Code(format!("l{i}_{j}"));
            }
            e[i][j] = eij;
        }
    }
    // NaN unless every pivot is positive
    let last = format!("d{}", n - 1);
    let _ = write!(st, "{BODY}let {last} = {} + 0.0 / ", d[n - 1]);
    let d0 = &d[0];
    // a constant first pivot (a floating base's total mass) is a bare
    // literal, whose float type a method call cannot infer (a negative
    // constant is `-lit`, an expression, as its tokens were)
    if !d0.starts_with('-') && d0.trim().parse::<f64>().is_ok() {
        let _ = write!(st, "({d0} as f64)");
    } else {
        let _ = write!(st, "({d0})");
    }
    for dk in &d[1..] {
        let _ = write!(st, ".min({dk})");
    }
    st.push_str(".sqrt();\n");
    // forward
    let mut y: Vec<Entry> = Vec::new();
    for i in 0..n {
        let prods = (0..i).map(|k| (&l[i][k], &y[k]));
        let yi = match minus_products(&f[i], prods) {
            Entry::Code(c) if i == 0 => Entry::Code(c),
            Entry::Code(c) => {
                let _ = writeln!(st, "{BODY}let y{i} = {c};");
                Entry::Code(format!("y{i}"))
            }
            Entry::Zero => Entry::Zero,
        };
        y.push(yi);
    }
    // back; a w_i that does not depend on the last pivot (which carries
    // the NaN guard), where M's structure decouples it, gets the guard
    // added: `+ 0 · d_last`
    let mut w: Vec<Entry> = vec![Entry::Zero; n];
    for i in (0..n).rev() {
        let scaled = match &y[i] {
            Entry::Zero => Entry::Zero,
            Entry::Code(c) if i + 1 == n => Entry::Code(format!("{c} / {last}")),
            Entry::Code(c) => Entry::Code(format!("{c} * {}", inv[i])),
        };
        let prods = (i + 1..n).map(|k| (&l[k][i], &w[k]));
        // w_(n-1) divides by the last pivot; every later one is guarded
        // once written, so w_i is if some l_ki is not zero
        let guarded = i + 1 == n || (i + 1..n).any(|k| matches!(l[k][i], Entry::Code(_)));
        let _ = write!(st, "{BODY}let w{i} = ");
        match minus_products(&scaled, prods) {
            Entry::Code(c) if guarded => st.push_str(&c),
            Entry::Code(c) => {
                let _ = write!(st, "{c} + 0.0 * {last}");
            }
            // a zero solution component still carries the NaN guard
            Entry::Zero => {
                let _ = write!(st, "0.0 * {last}");
            }
        }
        st.push_str(";\n");
        w[i] = Entry::Code(format!("w{i}"));
    }
    (0..n).map(|i| format!("w{i}")).collect()
}

/// The same LDLᵀ as loops over stack arrays (for large mass matrices):
/// its statements appended to `st`, and the solution's expressions.
fn looped_ldlt(upper: &[Vec<Entry>], f: &[Entry], st: &mut String) -> Vec<String> {
    let n = f.len();
    let rows: Vec<Vec<String>> = (0..n)
        .map(|r| {
            (0..n)
                .map(|c| {
                    let e = if r <= c { &upper[r][c] } else { &upper[c][r] };
                    e.text().to_string()
                })
                .collect()
        })
        .collect();
    let fs: Vec<String> = f.iter().map(|e| e.text().to_string()).collect();
    st.push_str(
        "    // a[i][j] (i > j) becomes e_ij, then l holds e_ij / d_j; dd holds the pivots\n",
    );
    push_nested_array(
        st,
        4,
        &format!("let mut a: [[f64; {n}]; {n}] = "),
        &rows,
        ";",
    );
    push_array(st, 4, &format!("let mut b: [f64; {n}] = "), &fs, ";", false);
    let _ = write!(
        st,
        "    let mut l = [[0.0f64; {n}]; {n}];
    let mut dd = [0.0f64; {n}];
    let mut min_d = f64::INFINITY;
    for j in 0..{n} {{
        let mut dj = a[j][j];
        for k in 0..j {{
            dj -= l[j][k] * a[j][k];
        }}
        dd[j] = dj;
        min_d = min_d.min(dj);
        let inv = 1.0 / dj;
        for i in j + 1..{n} {{
            let mut e = a[i][j];
            for k in 0..j {{
                e -= l[i][k] * a[j][k];
            }}
            a[i][j] = e;
            l[i][j] = e * inv;
        }}
    }}
    for i in 0..{n} {{
        for k in 0..i {{
            b[i] -= l[i][k] * b[k];
        }}
    }}
    let guard = 0.0 / min_d.sqrt();
    for i in (0..{n}).rev() {{
        let mut w = b[i] / dd[i] + guard;
        for k in i + 1..{n} {{
            w -= l[k][i] * b[k];
        }}
        b[i] = w;
    }}
"
    );
    (0..n).map(|i| format!("b[{i}]")).collect()
}

/// The emitted functions of one model, as text.
pub struct ModelCode {
    /// Consts and functions (no trait impl; see [`system_impl`]).
    pub items: String,
    /// The `xdot` function written out loop-free whatever the size (what
    /// [`count_ops`] counts: the operations `xdot` performs).
    pub xdot_unrolled: String,
    /// Time spent writing the `jacobian` function, ms (part of
    /// [`Stats::jacobian_ms`], not of [`Stats::emit_ms`]).
    pub jacobian_ms: f64,
}

/// Writes `xdot` (its statements, the solve's, and the result) to `out`.
fn push_xdot(out: &mut String, sig: &str, n: usize, stmts: &str, solve: &str, result: &[String]) {
    let trailing = solve.is_empty() && !result.is_empty();
    let _ = write!(
        out,
        "/// The state derivative ẋ = (q̇, u̇) in one pass, solving M u̇ = f by
/// LDLᵀ. NaN if M is not positive definite.
#[inline]
#[allow(unused_variables, non_snake_case, clippy::all)]
pub fn xdot({sig}) -> [f64; {n}] {{
"
    );
    out.push_str(stmts);
    out.push_str(solve);
    // with no speeds (no solve) the tokens had a comma after each
    // coordinate's entry
    push_array(out, 4, "", result, "", trailing);
    out.push_str("}\n");
}

/// Emits a model's consts and functions from its tapes: `N`, `NQ`, `NU`,
/// `NP`, `NI`, the names and defaults, `xdot(x, p, inp)`, `mass_matrix`,
/// `forcing` and one function per output.
pub fn emit_model(model: &Model, tapes: &ModelTapes, opts: &EmitOptions) -> ModelCode {
    let (names, binds) = model_inputs(model);
    let (n, nq, nu) = (model.n_state(), model.n_coordinates, model.n_speeds());
    let (np, ni) = (model.params.len(), model.inputs.len());
    let sig = format!("x: &[f64; {n}], p: &[f64; {np}], inp: &[f64; {ni}]");
    let dy = emit_body(&tapes.dynamics, &names, &binds, opts);
    let zero_out: Vec<bool> = tapes
        .dynamics
        .outputs
        .iter()
        .map(|&r| const_value(&tapes.dynamics, r) == Some(0.0))
        .collect();
    let mut upper: Vec<Vec<Entry>> = vec![vec![Entry::Zero; nu]; nu];
    let mut k = nq;
    for (r, row) in upper.iter_mut().enumerate() {
        for cell in &mut row[r..] {
            *cell = Entry::of(&dy.outputs[k], zero_out[k]);
            k += 1;
        }
    }
    let f: Vec<Entry> = (0..nu)
        .map(|i| Entry::of(&dy.outputs[k + i], zero_out[k + i]))
        .collect();
    let stmts = &dy.stmts;
    let mut items = String::with_capacity(4 * stmts.len() + 4096);
    model_consts(model, &mut items);
    items.push('\n');
    let xdot_with = |out: &mut String, unrolled: bool| {
        let mut solve = String::new();
        let w = if nu == 0 {
            vec![]
        } else if unrolled {
            unrolled_ldlt(&upper, &f, &mut solve)
        } else {
            looped_ldlt(&upper, &f, &mut solve)
        };
        let result: Vec<String> = dy.outputs[..nq].iter().cloned().chain(w).collect();
        push_xdot(out, &sig, n, stmts, &solve, &result);
    };
    let start = items.len();
    let unrolled = nu <= opts.unroll_max.unwrap_or(UNROLL_MAX);
    xdot_with(&mut items, unrolled);
    let xdot_unrolled = if unrolled {
        items[start..].to_string()
    } else {
        let mut s = String::new();
        xdot_with(&mut s, true);
        s
    };
    // mass matrix and forcing on their own tapes would repeat the dynamics
    // tape's work; they are rarely on a hot path, so they reuse it
    let _ = write!(
        items,
        "
/// The mass matrix M of M u̇ = f (symmetric; the upper triangle is computed once).
#[inline]
#[allow(unused_variables, non_snake_case, clippy::all)]
pub fn mass_matrix({sig}) -> [[f64; {nu}]; {nu}] {{
"
    );
    items.push_str(stmts);
    let mut mrows = Vec::with_capacity(nu);
    for r in 0..nu {
        let mut cells = Vec::with_capacity(nu);
        for c in 0..nu {
            if r == c {
                cells.push(upper[r][r].text().to_string());
            } else {
                let (a, b) = (r.min(c), r.max(c));
                if r < c {
                    let _ = writeln!(items, "{BODY}let m{a}_{b} = {};", upper[a][b].text());
                }
                cells.push(format!("m{a}_{b}"));
            }
        }
        mrows.push(cells);
    }
    push_nested_array(&mut items, 4, "", &mrows, "");
    let _ = write!(
        items,
        "}}

/// The forcing vector f of M u̇ = f.
#[inline]
#[allow(unused_variables, non_snake_case, clippy::all)]
pub fn forcing({sig}) -> [f64; {nu}] {{
"
    );
    items.push_str(stmts);
    let fcells: Vec<String> = f.iter().map(|e| e.text().to_string()).collect();
    push_array(&mut items, 4, "", &fcells, "", false);
    items.push_str("}\n");
    let tj = std::time::Instant::now();
    if let Some(jt) = emitted_jacobian(tapes, opts) {
        items.push('\n');
        jacobian_fn(jt, &names, &binds, &sig, opts, &mut items);
    }
    let jacobian_ms = tj.elapsed().as_secs_f64() * 1e3;
    for (o, tape) in model.outputs.iter().zip(&tapes.outputs) {
        let b = emit_body(tape, &names, &binds, opts);
        items.push('\n');
        push_doc(
            &mut items,
            0,
            if o.doc.is_empty() { &o.name } else { &o.doc },
        );
        let _ = writeln!(
            items,
            "#[inline]
#[allow(unused_variables, non_snake_case, clippy::all)]
pub fn {}({sig}) -> [f64; {}] {{",
            o.name,
            o.values.len()
        );
        items.push_str(&b.stmts);
        push_array(&mut items, 4, "", &b.outputs, "", false);
        items.push_str("}\n");
    }
    ModelCode {
        items,
        xdot_unrolled,
        jacobian_ms,
    }
}

/// The Jacobian tape [`emit_model`] emits: the one in `tapes`, unless it
/// is larger than the options allow.
pub fn emitted_jacobian<'a>(tapes: &'a ModelTapes, opts: &EmitOptions) -> Option<&'a JacobianTape> {
    let max = opts.jacobian_max_ops.unwrap_or(JACOBIAN_MAX_OPS);
    tapes
        .jacobian
        .as_ref()
        .filter(|jt| jt.tape.op_count() <= max)
}

/// Writes `jacobian(x, p, inp) -> [[f64; N]; N]`, ∂ẋ/∂x: the straight-line
/// dynamics and their derivatives from the Jacobian tape, then the
/// assembly of [`crate::jacobian::assemble`] as loops over stack arrays (a
/// Cholesky factorisation of M, u̇ = M⁻¹ f, and one solve per column of
/// ∂f/∂x − ∂M/∂x · u̇). NaN if M is not positive definite.
fn jacobian_fn(
    jt: &JacobianTape,
    names: &[String],
    binds: &[String],
    sig: &str,
    opts: &EmitOptions,
    out: &mut String,
) {
    let l = jt.layout;
    let b = emit_body(&jt.tape, names, binds, opts);
    let (n, nq, nu, nm, nd, nout) = (jt.n_state, l.nq, l.nu, l.nm(), l.n_dynamics(), l.len());
    let _ = write!(
        out,
        "/// The Jacobian ∂ẋ/∂x (row i: ẋᵢ; column j: xⱼ), exact: the symbolic
/// derivatives of q̇, M and f, with ∂u̇/∂xⱼ = M⁻¹ (∂f/∂xⱼ − ∂M/∂xⱼ · u̇).
/// NaN if M is not positive definite.
#[inline]
#[allow(unused_variables, unused_mut, non_snake_case, clippy::all)]
pub fn jacobian({sig}) -> [[f64; {n}]; {n}] {{
"
    );
    out.push_str(&b.stmts);
    push_array(
        out,
        4,
        &format!("let jd: [f64; {nout}] = "),
        &b.outputs,
        ";",
        false,
    );
    let _ = write!(
        out,
        "    let dv = |row: usize, j: usize| jd[{nd} + row * {n} + j];
    let pk = |r: usize, c: usize| {{
        let (a, b) = if r <= c {{ (r, c) }} else {{ (c, r) }};
        a * {nu} - a * (a + 1) / 2 + b
    }};
    let mut ll = [[0.0f64; {nu}]; {nu}];
    for j in 0..{nu} {{
        let mut s = jd[{nq} + pk(j, j)];
        for k in 0..j {{
            s -= ll[j][k] * ll[j][k];
        }}
        if !(s > 0.0) {{
            return [[f64::NAN; {n}]; {n}];
        }}
        let ljj = s.sqrt();
        ll[j][j] = ljj;
        for i in j + 1..{nu} {{
            let mut e = jd[{nq} + pk(j, i)];
            for k in 0..j {{
                e -= ll[i][k] * ll[j][k];
            }}
            ll[i][j] = e / ljj;
        }}
    }}
    let solve = |bv: &mut [f64; {nu}]| {{
        for i in 0..{nu} {{
            let mut y = bv[i];
            for k in 0..i {{
                y -= ll[i][k] * bv[k];
            }}
            bv[i] = y / ll[i][i];
        }}
        for i in (0..{nu}).rev() {{
            let mut y = bv[i];
            for k in i + 1..{nu} {{
                y -= ll[k][i] * bv[k];
            }}
            bv[i] = y / ll[i][i];
        }}
    }};
    let mut ud = [0.0f64; {nu}];
    for i in 0..{nu} {{
        ud[i] = jd[{nq} + {nm} + i];
    }}
    solve(&mut ud);
    let mut jac = [[0.0f64; {n}]; {n}];
    for r in 0..{nq} {{
        for j in 0..{n} {{
            jac[r][j] = dv(r, j);
        }}
    }}
    for j in 0..{n} {{
        let mut bv = [0.0f64; {nu}];
        for r in 0..{nu} {{
            let mut s = dv({nq} + {nm} + r, j);
            for c in 0..{nu} {{
                s -= dv({nq} + pk(r, c), j) * ud[c];
            }}
            bv[r] = s;
        }}
        solve(&mut bv);
        for r in 0..{nu} {{
            jac[{nq} + r][j] = bv[r];
        }}
    }}
    jac
}}
"
    );
}

/// Writes the model's consts: its name and doc, the sizes, and the names,
/// defaults, units and docs of its state, parameters, inputs and outputs.
fn model_consts(model: &Model, out: &mut String) {
    let (n, nq, nu) = (model.n_state(), model.n_coordinates, model.n_speeds());
    let (np, ni, no) = (model.params.len(), model.inputs.len(), model.outputs.len());
    let state: Vec<String> = model.state_names().iter().map(|s| str_lit(s)).collect();
    let quantities = |qs: &[crate::model::Quantity]| -> Vec<String> {
        qs.iter()
            .map(|q| {
                let mut s = String::from("(");
                push_str_lit(&q.name, &mut s);
                s.push_str(", ");
                s.push_str(&float(q.default).s);
                s.push_str(", ");
                push_str_lit(&q.unit, &mut s);
                s.push_str(", ");
                push_str_lit(&q.doc, &mut s);
                s.push(')');
                s
            })
            .collect()
    };
    let params = quantities(&model.params);
    let domains: Vec<String> = model
        .params
        .iter()
        .map(|q| str_lit(&q.domain.to_string()))
        .collect();
    let inputs = quantities(&model.inputs);
    let outputs: Vec<String> = model
        .outputs
        .iter()
        .map(|o| {
            format!(
                "({}, {}, {})",
                str_lit(&o.name),
                o.values.len(),
                str_lit(&o.doc)
            )
        })
        .collect();
    let _ = write!(
        out,
        "/// The model's name.
pub const NAME: &str = {};
/// What the model is.
pub const DOC: &str = {};
/// State length: coordinates, then independent speeds.
pub const N: usize = {n};
/// Number of coordinates.
pub const NQ: usize = {nq};
/// Number of independent speeds (the mass matrix's size).
pub const NU: usize = {nu};
/// Number of parameters.
pub const NP: usize = {np};
/// Number of inputs.
pub const NI: usize = {ni};
/// Number of outputs.
pub const NO: usize = {no};
/// State names, in order.
",
        str_lit(&model.name),
        str_lit(&model.doc),
    );
    push_array(out, 0, "pub const STATE: [&str; N] = ", &state, ";", false);
    out.push_str("/// Parameters: (name, default, unit, doc).\n");
    push_array(
        out,
        0,
        "pub const PARAMS: [(&str, f64, &str, &str); NP] = ",
        &params,
        ";",
        false,
    );
    out.push_str(
        "/// The values each parameter may take, in the order of `PARAMS`
/// (what `kanegen` prints when a value is outside).
",
    );
    push_array(
        out,
        0,
        "pub const PARAM_DOMAINS: [&str; NP] = ",
        &domains,
        ";",
        false,
    );
    out.push_str("/// Inputs: (name, default, unit, doc).\n");
    push_array(
        out,
        0,
        "pub const INPUTS: [(&str, f64, &str, &str); NI] = ",
        &inputs,
        ";",
        false,
    );
    out.push_str("/// Outputs: (name, length, doc).\n");
    push_array(
        out,
        0,
        "pub const OUTPUTS: [(&str, usize, &str); NO] = ",
        &outputs,
        ";",
        false,
    );
}

/// A domain as the runtime's value (`::kanegen_runtime::Domain`, the
/// re-export of [`crate::model::Domain`]).
fn domain_text(d: Domain) -> String {
    let rt = "::kanegen_runtime::Domain";
    match d {
        Domain::Any => format!("{rt}::Any"),
        Domain::Positive => format!("{rt}::Positive"),
        Domain::NonNegative => format!("{rt}::NonNegative"),
        Domain::Negative => format!("{rt}::Negative"),
        Domain::Open(lo, hi) => format!("{rt}::Open({}, {})", float(lo).s, float(hi).s),
        Domain::Closed(lo, hi) => format!("{rt}::Closed({}, {})", float(lo).s, float(hi).s),
    }
}

/// `impl ::kanegen_runtime::System<N> for <ty>`, delegating to the
/// functions of the generated module at the path `module` (`self` when
/// they are in scope), as text. `with_jacobian`: the module has `jacobian`
/// (emitted from [`ModelTapes::jacobian`]), which the impl's `jacobian`
/// then calls.
pub fn system_impl(model: &Model, ty: &str, module: &str, with_jacobian: bool) -> String {
    let mut out = String::with_capacity(4096);
    push_system_impl(&mut out, model, ty, module, with_jacobian);
    out
}

fn push_system_impl(out: &mut String, model: &Model, ty: &str, module: &str, with_jacobian: bool) {
    let rt = "::kanegen_runtime";
    let n = model.n_state();
    let (np, ni) = (model.params.len(), model.inputs.len());
    let domains: Vec<String> = model.params.iter().map(|q| domain_text(q.domain)).collect();
    let m = module;
    let args = format!("x: &[f64; {n}], p: &[f64], inp: &[f64]");
    let tried = format!("(<&[f64; {np}]>::try_from(p), <&[f64; {ni}]>::try_from(inp))");
    let _ = writeln!(
        out,
        "#[allow(clippy::all)]
impl {rt}::System<{n}> for {ty} {{
    fn info(&self) -> {rt}::SystemInfo {{
        {rt}::SystemInfo::from_consts(
            {m}::NAME,
            {m}::DOC,
            &{m}::STATE,
            {m}::NQ,
            &{m}::PARAMS,
            &{m}::INPUTS,
            &{m}::OUTPUTS,
        )"
    );
    push_array(out, 8, ".with_param_domains(&", &domains, ")", false);
    let _ = write!(
        out,
        "    }}
    #[inline]
    fn xdot(&self, {args}) -> [f64; {n}] {{
        match {tried} {{
            (Ok(p), Ok(inp)) => {m}::xdot(x, p, inp),
            _ => [f64::NAN; {n}],
        }}
    }}
    fn mass_matrix(&self, {args}, out: &mut [f64]) {{
        if let (Ok(p), Ok(inp)) = {tried} {{
            {rt}::system::copy_into(out, {m}::mass_matrix(x, p, inp).as_flattened());
        }}
    }}
    fn forcing(&self, {args}, out: &mut [f64]) {{
        if let (Ok(p), Ok(inp)) = {tried} {{
            {rt}::system::copy_into(out, &{m}::forcing(x, p, inp));
        }}
    }}
"
    );
    if with_jacobian {
        let _ = write!(
            out,
            "    fn jacobian(&self, {args}, out: &mut [f64]) -> bool {{
        if let (Ok(p), Ok(inp)) = {tried} {{
            {rt}::system::copy_into(out, {m}::jacobian(x, p, inp).as_flattened());
            true
        }} else {{
            false
        }}
    }}
"
        );
    }
    let _ = writeln!(
        out,
        "    // inline: a caller asking for one output by a constant index
    // (the top's surface, contact and energy) gets that function
    // alone, not a call through the match
    #[inline]
    #[allow(unused_variables)]
    fn output(&self, k: usize, {args}, out: &mut [f64]) {{
        if let (Ok(p), Ok(inp)) = {tried} {{
            match k {{"
    );
    for (k, o) in model.outputs.iter().enumerate() {
        let _ = writeln!(
            out,
            "                {k} => {rt}::system::copy_into(out, &{m}::{}(x, p, inp)),",
            o.name
        );
    }
    out.push_str(
        "                _ => {}
            }
        }
    }
}
",
    );
}

/// A model's module as a build script writes it, as text: the consts and
/// functions, a unit struct named after the model (CamelCase), and its
/// `kanegen_runtime::System` impl.
pub fn model_module(model: &Model, opts: &EmitOptions) -> Result<(String, Stats), TapeError> {
    let items = model_items(model, opts)?;
    let t = std::time::Instant::now();
    let ty = camel_case(&model.name);
    let mut text = items.text;
    text.reserve(4096);
    text.push('\n');
    push_doc(
        &mut text,
        0,
        if model.doc.is_empty() {
            &model.name
        } else {
            &model.doc
        },
    );
    let _ = writeln!(
        text,
        "#[derive(Clone, Copy, Debug, Default)]\npub struct {ty};\n"
    );
    push_system_impl(&mut text, model, &ty, "self", items.jacobian);
    let mut stats = items.stats;
    stats.emit_ms += t.elapsed().as_secs_f64() * 1e3;
    Ok((text, stats))
}

/// The state Jacobian's tape for emission, and the time its derivation and
/// lowering took (ms). `jacobian_max_ops: Some(0)` asks for no Jacobian:
/// none is derived.
fn timed_jacobian(
    model: &Model,
    opts: &EmitOptions,
) -> Result<(Option<crate::jacobian::JacobianTape>, f64), TapeError> {
    let max_ops = opts.jacobian_max_ops.unwrap_or(JACOBIAN_MAX_OPS);
    if max_ops == 0 {
        return Ok((None, 0.0));
    }
    let t = std::time::Instant::now();
    let jt = JacobianTape::state_within(model, max_ops.saturating_mul(JACOBIAN_DAG_PER_OP))?;
    Ok((jt, t.elapsed().as_secs_f64() * 1e3))
}

/// A Jacobian whose DAG is more than this many times the largest emitted
/// tape ([`JACOBIAN_MAX_OPS`]) is not lowered for emission. Measured
/// DAG-to-operations ratios: 11 (pendulum, N = 20), 19 and 41 (the top on
/// 50 and 100 nested `sin`); a DAG over 25 times the limit has, in every
/// case measured, lowered to more operations than the limit.
pub const JACOBIAN_DAG_PER_OP: usize = 25;

/// `pendulum_3` → `Pendulum3`.
pub fn camel_case(name: &str) -> String {
    name.split('_')
        .filter(|w| !w.is_empty())
        .map(|w| {
            let mut c = w.chars();
            c.next()
                .map(|f| f.to_ascii_uppercase().to_string() + c.as_str())
                .unwrap_or_default()
        })
        .collect()
}

/// The build-script path for any model, in the style of prost-build:
/// `Config::new().compile(&model, "name")` writes the module's text
/// ([`file_text`] of [`model_module`]) to `$OUT_DIR/name.rs` (only when its
/// content changed); include it with
/// `include!(concat!(env!("OUT_DIR"), "/name.rs"));` inside a module.
#[derive(Clone, Debug, Default)]
pub struct Config {
    out_dir: Option<PathBuf>,
    opts: EmitOptions,
}

impl Config {
    /// Defaults: `$OUT_DIR`, sine and cosine from `kanegen_runtime::math`,
    /// the solve unrolled up to [`UNROLL_MAX`].
    pub fn new() -> Config {
        Config {
            out_dir: None,
            opts: EmitOptions::runtime(),
        }
    }
    /// Writes into `dir` instead of `$OUT_DIR`.
    pub fn out_dir(mut self, dir: impl Into<PathBuf>) -> Config {
        self.out_dir = Some(dir.into());
        self
    }
    /// Solves mass matrices up to `n`×`n` loop-free (default [`UNROLL_MAX`]).
    pub fn unroll_max(mut self, n: usize) -> Config {
        self.opts.unroll_max = Some(n);
        self
    }
    /// Emission options.
    pub fn options(mut self, opts: EmitOptions) -> Config {
        self.opts = opts;
        self
    }
    /// Emits `model` to `<out_dir>/<file>.rs`; returns the path.
    pub fn compile(&self, model: &Model, file: &str) -> Result<PathBuf, GenerateToError> {
        let dir = match &self.out_dir {
            Some(d) => d.clone(),
            None => std::env::var_os("OUT_DIR")
                .map(PathBuf::from)
                .ok_or(GenerateToError::NoOutDir)?,
        };
        let (code, _) = model_module(model, &self.opts).map_err(ModelError::from)?;
        let text = file_text(&code, &format!("model: {}", model.name));
        write_if_changed(&dir, file, &text)
    }

    /// Reads the model file at `path` (Autolev, `.al`: [`crate::autolev`];
    /// a robot, `.urdf`: [`crate::urdf`]),
    /// emits its model to `<out_dir>/<stem>.rs` (the model, and so its
    /// struct, named after the file's stem: `double_pendulum.al` gives
    /// `DoublePendulum`) and prints `cargo::rerun-if-changed=<path>`, so
    /// that a build script compiles a user's model with no graph code:
    /// `Config::new().compile_file("models/double_pendulum.al")?`.
    /// Returns the path written.
    pub fn compile_file(&self, path: impl AsRef<Path>) -> Result<PathBuf, GenerateToError> {
        let path = path.as_ref();
        println!("cargo::rerun-if-changed={}", path.display());
        let text = std::fs::read_to_string(path).map_err(|source| GenerateToError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let stem = path
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or("model")
            .to_ascii_lowercase()
            .replace(|c: char| !c.is_ascii_alphanumeric(), "_");
        if crate::urdf::is_urdf_file(&path.to_string_lossy()) {
            let model =
                crate::urdf::read_named(&stem, &text).map_err(|e| GenerateToError::UrdfFile {
                    path: path.to_path_buf(),
                    error: Box::new(e),
                })?;
            return self.compile(&model, &stem);
        }
        let read =
            crate::autolev::read_named(&stem, &text).map_err(|e| GenerateToError::ModelFile {
                path: path.to_path_buf(),
                error: Box::new(e),
            })?;
        self.compile(&read.model, &stem)
    }
}

// ---------------------------------------------------------------------------
// A model's items, for a build script (`Config`), the derive macro and
// `kanegen emit`
// ---------------------------------------------------------------------------

/// Timings and sizes of one generation, for `kanegen emit --stats`.
#[derive(Clone, Debug, Default)]
pub struct Stats {
    /// Kane derivation (and, for the top, surface binding), ms.
    pub derive_ms: f64,
    /// Lowering of the equations (and outputs) with CSE, ms.
    pub cse_ms: f64,
    /// Writing the code of everything but `jacobian` (the module's final
    /// text: nothing is pretty-printed after), ms.
    pub emit_ms: f64,
    /// The state Jacobian ∂ẋ/∂x: its symbolic derivation, lowering and the
    /// writing of `jacobian`, ms. A product beside the equations of motion
    /// (what SymPy's `KanesMethod` derives), so timed on its own.
    pub jacobian_ms: f64,
    /// Operations in the emitted `xdot`, the solve included.
    pub ops: usize,
    /// `let` temporaries `tN` in the emitted `xdot`.
    pub temporaries: usize,
}

/// The emitted items of one model (consts and functions, no type and no
/// impl), with what [`system_impl`] needs and the measurements.
pub struct ModelItems {
    /// The consts and functions, as text (parse it for tokens).
    pub text: String,
    /// Whether `jacobian` was emitted (for [`system_impl`]).
    pub jacobian: bool,
    /// Measurements (`derive_ms` is the caller's to fill).
    pub stats: Stats,
}

/// Lowers `model` (CSE) and emits its consts and functions with `opts`:
/// what [`model_module`] wraps in a type, and what the derive macro puts
/// beside the user's type.
pub fn model_items(model: &Model, opts: &EmitOptions) -> Result<ModelItems, TapeError> {
    let t1 = std::time::Instant::now();
    let mut tapes = model.tapes()?;
    let cse_ms = t1.elapsed().as_secs_f64() * 1e3;
    let (tj, derive_jacobian_ms) = timed_jacobian(model, opts)?;
    tapes.jacobian = tj;
    let t2 = std::time::Instant::now();
    let code = emit_model(model, &tapes, opts);
    let (ops, temporaries) = count_ops(&code.xdot_unrolled);
    let emit_ms = t2.elapsed().as_secs_f64() * 1e3 - code.jacobian_ms;
    Ok(ModelItems {
        text: code.items,
        jacobian: emitted_jacobian(&tapes, opts).is_some(),
        stats: Stats {
            derive_ms: 0.0,
            cse_ms,
            emit_ms,
            jacobian_ms: derive_jacobian_ms + code.jacobian_ms,
            ops,
            temporaries,
        },
    })
}

/// Counts `+ - * /`, unary minus (not of a literal: that is a constant) and
/// f64 method calls (`sin_cos`, and a call of a path ending in `sin_cos`,
/// count 2) in emitted code, and its `let` temporaries `tN`.
///
/// A scan of the text, not a parse: emitted code has a small, known
/// grammar (comments, string literals, compound operators such as `->`,
/// `-=`, `..` and `::` are skipped). `count_ops_parsed` (tests) is the syn
/// count it must equal.
pub fn count_ops(text: &str) -> (usize, usize) {
    let b = text.as_bytes();
    let is_ident = |c: u8| c.is_ascii_alphanumeric() || c == b'_' || c >= 0x80;
    let skip_ws = |mut i: usize| {
        while i < b.len() && b[i].is_ascii_whitespace() {
            i += 1;
        }
        i
    };
    let is_temp = |s: &[u8]| s.len() > 1 && s[0] == b't' && s[1..].iter().all(u8::is_ascii_digit);
    let (mut ops, mut temps) = (0, 0);
    // whether the last token ends an operand (a name, literal or closing
    // bracket): a `-` after one is binary
    let mut after_operand = false;
    // whether the last token was `::`
    let mut after_path = false;
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        if c.is_ascii_whitespace() {
            i += 1;
            continue;
        }
        let path = std::mem::take(&mut after_path);
        match c {
            b'/' if b.get(i + 1) == Some(&b'/') => {
                while i < b.len() && b[i] != b'\n' {
                    i += 1;
                }
                after_path = path;
                continue;
            }
            b'"' => {
                i += 1;
                while i < b.len() && b[i] != b'"' {
                    i += if b[i] == b'\\' { 2 } else { 1 };
                }
                i += 1;
                after_operand = true;
                continue;
            }
            c if c.is_ascii_digit() => {
                // a number: digits, letters (suffix, exponent), a point
                // followed by a digit, an exponent's sign
                while i < b.len() {
                    let d = b[i];
                    if is_ident(d) {
                        i += 1;
                        if (d == b'e' || d == b'E') && matches!(b.get(i), Some(b'+' | b'-')) {
                            i += 1;
                        }
                    } else if d == b'.' && b.get(i + 1).is_some_and(u8::is_ascii_digit) {
                        i += 1;
                    } else {
                        break;
                    }
                }
                after_operand = true;
                continue;
            }
            c if is_ident(c) => {
                let start = i;
                while i < b.len() && is_ident(b[i]) {
                    i += 1;
                }
                let word = &b[start..i];
                let j = skip_ws(i);
                if word == b"sin_cos" && path && b.get(j) == Some(&b'(') {
                    ops += 2;
                }
                if word == b"let" {
                    if b.get(j) == Some(&b'(') {
                        let end = j + b[j..].iter().position(|&c| c == b')').unwrap_or(0);
                        temps += b[j + 1..end]
                            .split(|&c| c == b',')
                            .filter(|s| is_temp(s.trim_ascii()))
                            .count();
                    } else {
                        let k = j + b[j..].iter().take_while(|&&c| is_ident(c)).count();
                        if is_temp(&b[j..k]) {
                            temps += 1;
                        }
                    }
                }
                after_operand = true;
                continue;
            }
            _ => {}
        }
        let next = b.get(i + 1).copied();
        let mut len = 1;
        match c {
            b'+' | b'*' | b'/' if next == Some(b'=') => len = 2,
            b'+' | b'*' | b'/' => ops += 1,
            b'-' if matches!(next, Some(b'=' | b'>')) => len = 2,
            b'-' => {
                let j = skip_ws(i + 1);
                let literal_next = b.get(j).is_some_and(u8::is_ascii_digit);
                if after_operand || !literal_next {
                    ops += 1;
                }
            }
            b'.' if next == Some(b'.') => len = 2,
            b'.' => {
                // a method call: `.name(...)`
                let j = skip_ws(i + 1);
                let k = j + b[j..].iter().take_while(|&&c| is_ident(c)).count();
                if k > j && b.get(skip_ws(k)) == Some(&b'(') {
                    ops += if &b[j..k] == b"sin_cos" { 2 } else { 1 };
                }
            }
            b':' if next == Some(b':') => {
                len = 2;
                after_path = true;
            }
            b'=' if next == Some(b'>') => len = 2,
            _ => {}
        }
        after_operand = matches!(c, b')' | b']' | b'}');
        i += len;
    }
    (ops, temps)
}

/// [`count_ops`] by parsing with syn (the reference the text scan is
/// tested against).
#[cfg(test)]
pub(crate) fn count_ops_parsed(text: &str) -> (usize, usize) {
    use syn::visit::Visit;
    struct Counter {
        ops: usize,
        temps: usize,
    }
    impl<'a> Visit<'a> for Counter {
        fn visit_expr_binary(&mut self, e: &'a syn::ExprBinary) {
            if matches!(
                e.op,
                syn::BinOp::Add(_) | syn::BinOp::Sub(_) | syn::BinOp::Mul(_) | syn::BinOp::Div(_)
            ) {
                self.ops += 1;
            }
            syn::visit::visit_expr_binary(self, e);
        }
        fn visit_expr_unary(&mut self, e: &'a syn::ExprUnary) {
            // a negative literal is a constant, not an operation
            if matches!(e.op, syn::UnOp::Neg(_)) && !matches!(*e.expr, syn::Expr::Lit(_)) {
                self.ops += 1;
            }
            syn::visit::visit_expr_unary(self, e);
        }
        fn visit_expr_call(&mut self, e: &'a syn::ExprCall) {
            // `path::sin_cos(x)` (EmitOptions::sin_cos) is two operations
            if let syn::Expr::Path(p) = &*e.func
                && p.path.segments.last().is_some_and(|s| s.ident == "sin_cos")
            {
                self.ops += 2;
            }
            syn::visit::visit_expr_call(self, e);
        }
        fn visit_expr_method_call(&mut self, e: &'a syn::ExprMethodCall) {
            self.ops += if e.method == "sin_cos" { 2 } else { 1 };
            syn::visit::visit_expr_method_call(self, e);
        }
        fn visit_local(&mut self, l: &'a syn::Local) {
            let name = match &l.pat {
                syn::Pat::Ident(p) => vec![p.ident.to_string()],
                syn::Pat::Tuple(t) => t
                    .elems
                    .iter()
                    .filter_map(|p| match p {
                        syn::Pat::Ident(p) => Some(p.ident.to_string()),
                        _ => None,
                    })
                    .collect(),
                _ => vec![],
            };
            self.temps += name
                .iter()
                .filter(|n| {
                    n.starts_with('t') && n[1..].chars().all(|c| c.is_ascii_digit()) && n.len() > 1
                })
                .count();
            syn::visit::visit_local(self, l);
        }
    }
    let Ok(f) = syn::parse_file(text) else {
        return (0, 0);
    };
    let mut c = Counter { ops: 0, temps: 0 };
    c.visit_file(&f);
    (c.ops, c.temps)
}

/// The header line of generated files.
pub const HEADER: &str = "// @generated by kanegen: do not edit; regenerate with `kanegen emit`.";

/// A generated file's text: the `@generated` [`HEADER`], a second comment
/// line `what`, a blank line and the code. Plain `//` comments only, so the
/// text can be `include!`d.
pub fn file_text(code: &str, what: &str) -> String {
    let mut s = String::with_capacity(HEADER.len() + what.len() + code.len() + 8);
    let _ = write!(s, "{HEADER}\n// {what}\n\n{code}");
    s
}

/// Parses `text` as a Rust file (with syn), for tests and tools that check
/// emitted code without a Rust parser of their own (pretty-printing the
/// tokens used to be that check).
pub fn parse_check(text: &str) -> Result<(), String> {
    syn::parse_file(text).map(|_| ()).map_err(|e| e.to_string())
}

/// Why [`Config::compile`] failed.
#[derive(Debug, thiserror::Error)]
pub enum GenerateToError {
    /// Derivation or emission failed.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// A model file could not be read (`path:line:col: message`, then the
    /// line and a caret).
    #[error("{}:{error}", path.display())]
    ModelFile {
        /// The file.
        path: PathBuf,
        /// What is wrong where.
        error: Box<crate::autolev::AutolevError>,
    },
    /// A URDF file could not be read (`path: line N: message`).
    #[error("{}: {error}", path.display())]
    UrdfFile {
        /// The file.
        path: PathBuf,
        /// What is wrong where.
        error: Box<crate::urdf::UrdfError>,
    },
    /// No output directory: not run from a build script and none given.
    #[error("OUT_DIR is not set: call from a build script or give Config::out_dir")]
    NoOutDir,
    /// Writing the file failed.
    #[error("cannot write {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
}

/// Writes `text` to `dir/<name>.rs` unless the file already holds exactly
/// that (so nothing downstream rebuilds needlessly), through a temporary
/// file and a rename. Returns the path.
pub fn write_if_changed(dir: &Path, name: &str, text: &str) -> Result<PathBuf, GenerateToError> {
    let path = dir.join(format!("{name}.rs"));
    if std::fs::read_to_string(&path).ok().as_deref() == Some(text) {
        return Ok(path);
    }
    let tmp = dir.join(format!(".{name}.rs.tmp"));
    let io = |source| GenerateToError::Io {
        path: path.clone(),
        source,
    };
    std::fs::write(&tmp, text).map_err(io)?;
    std::fs::rename(&tmp, &path).map_err(io)?;
    Ok(path)
}

/// A stand-alone `M w = f` solve of size `n` with the same LDLᵀ the emitted
/// `xdot` uses, as text: `unrolled` picks the loop-free form (what `xdot`
/// gets up to [`UNROLL_MAX`] speeds), otherwise the loops over stack
/// arrays. Emits `pub fn <name>(a: &[f64; n(n+1)/2], f: &[f64; n]) -> [f64; n]`
/// with `a` the upper triangle packed row by row (`a[0..n]` is row 0 from
/// the diagonal on, then row 1 from its diagonal, ...). NaN unless M is
/// positive definite. For benchmarking the two forms against each other.
pub fn solve_fn(name: &str, n: usize, unrolled: bool) -> String {
    assert!(n > 0, "solve_fn: n must be positive");
    let mut upper: Vec<Vec<Entry>> = vec![vec![Entry::Zero; n]; n];
    let mut k = 0;
    for (r, row) in upper.iter_mut().enumerate() {
        for cell in row.iter_mut().skip(r) {
            *cell = Entry::Code(format!("a[{k}]"));
            k += 1;
        }
    }
    let f: Vec<Entry> = (0..n).map(|i| Entry::Code(format!("f[{i}]"))).collect();
    let mut st = String::new();
    let out = if unrolled {
        unrolled_ldlt(&upper, &f, &mut st)
    } else {
        looped_ldlt(&upper, &f, &mut st)
    };
    let mut s = String::with_capacity(st.len() + 512);
    push_doc(
        &mut s,
        0,
        &format!(
            "M w = f for a {n}×{n} M (upper triangle packed by rows), LDLᵀ {}.",
            if unrolled { "unrolled" } else { "looped" }
        ),
    );
    let _ = writeln!(
        s,
        "#[allow(unused_variables, unused_mut, non_snake_case, clippy::all)]
pub fn {name}(a: &[f64; {k}], f: &[f64; {n}]) -> [f64; {n}] {{"
    );
    s.push_str(&st);
    push_array(&mut s, 4, "", &out, "", false);
    s.push_str("}\n");
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The text scan counts what the syn parse counts, on the `xdot` of
    /// every built-in system (unrolled and looped solves, both sin_cos
    /// forms) and on whole modules.
    #[test]
    fn token_count_of_operations_equals_the_parsed_count() {
        let mut models = vec![
            crate::systems::rolling_disk().unwrap(),
            crate::systems::bicycle().unwrap(),
            crate::systems::pendulum(3).unwrap(),
            crate::systems::pendulum(12).unwrap(),
            crate::sliding::model_on("bowl").unwrap(),
        ];
        for src in [
            "bowl",
            "paraboloid",
            "flat",
            "x.sin() * y.cos() - (0.1 * x).exp()",
        ] {
            models.push(crate::top::model_on(src).unwrap());
        }
        for m in &models {
            let tapes = m.tapes_with_jacobian().unwrap();
            for opts in [
                EmitOptions::default(),
                EmitOptions::runtime(),
                EmitOptions {
                    unroll_max: Some(0),
                    ..EmitOptions::runtime()
                },
            ] {
                let code = emit_model(m, &tapes, &opts);
                for t in [&code.xdot_unrolled, &code.items] {
                    assert_eq!(count_ops(t), count_ops_parsed(t), "{}", m.name);
                }
                assert!(count_ops(&code.xdot_unrolled).0 > 10, "{}", m.name);
            }
        }
    }

    #[test]
    fn options_choose_where_sine_and_cosine_come_from() {
        let m = crate::top::model_on("bowl").unwrap();
        let std = model_items(&m, &EmitOptions::default()).unwrap().text;
        let rt = model_items(&m, &EmitOptions::runtime()).unwrap().text;
        assert!(std.contains(".sin_cos()") && !std.contains("kanegen_runtime"));
        assert!(rt.contains("::kanegen_runtime::math::sin_cos(q3)"));
        assert!(!rt.contains(".sin_cos()"));
        // the same code otherwise
        assert_eq!(rt.matches("let ").count(), std.matches("let ").count());
    }

    #[test]
    fn emits_parseable_deterministic_code() {
        let gen_ = || {
            model_items(
                &crate::top::model_on("paraboloid").unwrap(),
                &EmitOptions::default(),
            )
            .unwrap()
        };
        let (a, b) = (gen_(), gen_());
        assert_eq!(a.text, b.text);
        let text = file_text(&a.text, "surface: paraboloid");
        assert!(text.starts_with(HEADER));
        assert!(text.contains("pub fn xdot("));
        assert!(a.stats.ops > 50);
    }

    #[test]
    fn a_constant_first_pivot_is_typed() {
        // a floating rigid body: M's first entry is its mass, a number
        let text = "<robot name=\"b\"><link name=\"world\"/><link name=\"body\"><inertial><mass value=\"2.5\"/><inertia ixx=\"1\" ixy=\"0\" ixz=\"0\" iyy=\"2\" iyz=\"0\" izz=\"3\"/></inertial></link><joint name=\"free\" type=\"floating\"><parent link=\"world\"/><child link=\"body\"/></joint></robot>";
        let model = crate::urdf::read_named("body", text).unwrap();
        let (code, _) = model_module(&model, &EmitOptions::runtime()).unwrap();
        assert!(code.contains("(2.5 as f64).min"), "{code}");
    }

    #[test]
    fn config_compiles_a_model_file() {
        let dir = std::env::temp_dir().join(format!("kanegen-al-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let al = dir.join("Two-Link.al");
        std::fs::write(
            &al,
            "NEWTONIAN N\nFRAMES A\nMOTIONVARIABLES' Q', U'\nCONSTANTS L, M, G\n\
             SIMPROT(N, A, 3, Q)\nW_A_N> = U*N3>\nPOINT O\nPARTICLES P\nP_O_P> = L*A1>\n\
             V_O_N> = 0>\nV2PTS(N, A, O, P)\nMASS P = M\nQ' = U\nGRAVITY(G*N1>)\n\
             ZERO = FR() + FRSTAR()\nKANE()\n",
        )
        .unwrap();
        let config = Config::new().out_dir(&dir);
        let p = config.compile_file(&al).unwrap();
        assert_eq!(p, dir.join("two_link.rs"));
        let text = std::fs::read_to_string(&p).unwrap();
        assert!(text.starts_with(HEADER));
        assert!(text.contains("pub struct TwoLink;"), "{text}");
        assert!(syn::parse_file(&text).is_ok());
        // a mistake names the file, the line and the column
        std::fs::write(&al, "NEWTONIAN N\nSIMPROT(N, B, 3, Q)\n").unwrap();
        let e = config.compile_file(&al).unwrap_err().to_string();
        assert!(e.starts_with(&format!("{}:2:", al.display())), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn config_compiles_a_urdf_file() {
        let dir = std::env::temp_dir().join(format!("kanegen-urdf-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let urdf = dir.join("Two-Link.urdf");
        let src = concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/data/two_link.urdf");
        std::fs::copy(src, &urdf).unwrap();
        let config = Config::new().out_dir(&dir);
        let p = config.compile_file(&urdf).unwrap();
        assert_eq!(p, dir.join("two_link.rs"));
        let text = std::fs::read_to_string(&p).unwrap();
        assert!(text.contains("pub struct TwoLink;"), "{text}");
        assert!(text.contains("pub fn bias("), "{text}");
        assert!(syn::parse_file(&text).is_ok());
        // a mistake names the file and the line
        let bad = std::fs::read_to_string(src)
            .unwrap()
            .replace("<parent link=\"upper\"/>", "<parent link=\"uper\"/>");
        std::fs::write(&urdf, bad).unwrap();
        let e = config.compile_file(&urdf).unwrap_err().to_string();
        assert!(
            e.starts_with(&format!("{}: line 27: joint `elbow`", urdf.display())),
            "{e}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn config_writes_only_on_change() {
        let dir = std::env::temp_dir().join(format!("kanegen-gen-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let config = Config::new().out_dir(&dir);
        let model = crate::top::model_on("flat").unwrap();
        let p = config.compile(&model, "flat").unwrap();
        let t1 = std::fs::metadata(&p).unwrap().modified().unwrap();
        std::thread::sleep(std::time::Duration::from_millis(20));
        config.compile(&model, "flat").unwrap();
        let t2 = std::fs::metadata(&p).unwrap().modified().unwrap();
        assert_eq!(t1, t2);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn sin_cos_paths_are_checked() {
        assert_eq!(
            FnPath::new(" ::a::b ").unwrap().as_str(),
            "::a::b",
            "normalised"
        );
        assert_eq!(FnPath::new("m::sc").unwrap().to_string(), "m::sc");
        for bad in ["", "a::", "a b", "a::<f64>::b", "x.sin_cos", "a; b"] {
            assert!(FnPath::new(bad).is_err(), "{bad}");
        }
        let p = FnPath::new(RUNTIME_SIN_COS).unwrap();
        assert_eq!(EmitOptions::runtime().sin_cos, Some(p));
    }

    /// The text is the file's final form: it parses, pretty-printing it
    /// is stable, and no line is over `WIDTH` columns but a
    /// long expression's.
    #[test]
    fn module_text_is_formatted_and_parses() {
        let models = [
            crate::top::model_on("bowl").unwrap(),
            crate::systems::pendulum(2).unwrap(),
            crate::systems::rolling_disk().unwrap(),
        ];
        for m in &models {
            for opts in [
                EmitOptions::runtime(),
                EmitOptions {
                    unroll_max: Some(0),
                    ..EmitOptions::default()
                },
            ] {
                let (text, _) = model_module(m, &opts).unwrap();
                let file = syn::parse_file(&text).unwrap_or_else(|e| panic!("{}: {e}", m.name));
                // pretty-printing it is stable (what the quote-based emitter
                // printed: the tokens' prettyplease form)
                let pretty = prettyplease::unparse(&file);
                let again = prettyplease::unparse(&syn::parse_file(&pretty).unwrap());
                assert_eq!(pretty, again, "{}", m.name);
                for line in text.lines() {
                    assert!(!line.contains('\t') && !line.ends_with(' '), "{line:?}");
                    let indent = line.len() - line.trim_start().len();
                    assert_eq!(indent % 4, 0, "{line:?}");
                    let t = line.trim_start();
                    let breakable = t.starts_with('[') || t.contains(" = [");
                    assert!(
                        !breakable || width(line) <= WIDTH || !t.contains(", "),
                        "{}: {line}",
                        m.name
                    );
                }
                assert!(text.contains("\n    let "));
            }
        }
    }

    #[test]
    fn long_arrays_are_broken_one_element_per_line() {
        let items: Vec<String> = (0..30).map(|k| format!("t{k}")).collect();
        let mut s = String::new();
        push_array(&mut s, 4, "let a = ", &items[..3], ";", false);
        assert_eq!(s, "    let a = [t0, t1, t2];\n");
        s.clear();
        push_array(&mut s, 0, "", &items, "", false);
        assert!(s.starts_with("[\n    t0,\n    t1,\n"), "{s}");
        assert!(s.ends_with("    t29\n]\n"), "{s}");
        s.clear();
        push_array(&mut s, 0, "", &items[..2], "", true);
        assert_eq!(s, "[t0, t1,]\n");
        // the break is at WIDTH columns exactly
        let wide = vec!["x".repeat(WIDTH - 2)];
        s.clear();
        push_array(&mut s, 0, "", &wide, "", false);
        assert_eq!(s.lines().count(), 1);
        let wider = vec!["x".repeat(WIDTH - 1)];
        s.clear();
        push_array(&mut s, 0, "", &wider, "", false);
        assert_eq!(s.lines().count(), 3);
    }

    #[test]
    fn literals_print_as_proc_macro2_prints_them() {
        for v in [
            0.0,
            1.0,
            0.5,
            1e-7,
            123456789.0,
            1e21,
            2.5e-300,
            f64::MIN_POSITIVE,
        ] {
            let mut s = String::new();
            push_float_lit(v, &mut s);
            assert_eq!(s, proc_macro2::Literal::f64_unsuffixed(v).to_string());
        }
        assert_eq!(float(-2.0).s, "-2.0");
        assert_eq!(float(-0.0).prec, 2);
        for s in [
            "plain: m/s^2 (x, y)",
            "",
            "back\\slash",
            "a\"b",
            "tab\there",
            "nl\n",
            "q'",
            "nul\0x",
            "nul\u{0}7",
            "ü → ∂",
        ] {
            assert_eq!(
                str_lit(s),
                proc_macro2::Literal::string(s).to_string(),
                "{s:?}"
            );
        }
    }
}
