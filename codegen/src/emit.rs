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

use std::path::{Path, PathBuf};

use proc_macro2::{Ident, Literal, Span, TokenStream};
use quote::{format_ident, quote};

use crate::expr::Func;
use crate::jacobian::JacobianTape;
use crate::model::{Domain, Model, ModelTapes};
use crate::tape::{Op, Tape, TapeError};
use crate::top::ModelError;

/// A Rust expression with its precedence: 0 additive, 1 multiplicative,
/// 2 unary minus, 3 atom (literal, name, method call, parenthesised).
#[derive(Clone)]
struct Code {
    ts: TokenStream,
    prec: u8,
}

impl Code {
    fn atom(ts: TokenStream) -> Code {
        Code { ts, prec: 3 }
    }
    fn at_least(&self, p: u8) -> TokenStream {
        let ts = &self.ts;
        if self.prec >= p {
            ts.clone()
        } else {
            quote!((#ts))
        }
    }
}

fn float(v: f64) -> Code {
    let lit = Literal::f64_unsuffixed(v.abs());
    if v < 0.0 || (v == 0.0 && v.is_sign_negative()) {
        Code {
            ts: quote!(-#lit),
            prec: 2,
        }
    } else {
        Code::atom(quote!(#lit))
    }
}

/// Statements and output expressions for a tape, with inputs given as names.
struct Body {
    stmts: Vec<TokenStream>,
    outputs: Vec<TokenStream>,
}

/// Choices in the emitted code that depend on where it is compiled.
#[derive(Clone, Debug, Default)]
pub struct EmitOptions {
    /// The function that computes `(sin x, cos x)`: `None` for std's
    /// `x.sin_cos()` (self-contained output), or the path of a
    /// `fn(f64) -> (f64, f64)`, e.g. `::kanegen_runtime::math::sin_cos`
    /// for the derive macro.
    pub sin_cos: Option<TokenStream>,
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

impl EmitOptions {
    /// What the derive macro emits: sine and cosine from
    /// `::kanegen_runtime::math::sin_cos` (see that function for why).
    pub fn runtime() -> EmitOptions {
        EmitOptions {
            sin_cos: Some(quote!(::kanegen_runtime::math::sin_cos)),
            unroll_max: None,
            jacobian_max_ops: None,
        }
    }
}

fn emit_body(
    tape: &Tape,
    input_names: &[Ident],
    binds: &[TokenStream],
    opts: &EmitOptions,
) -> Body {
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
        code[k] = Some(Code::atom(quote!(#name)));
    }
    for (k, &c) in tape.consts.iter().enumerate() {
        code[n_in + k] = Some(float(c));
    }
    let mut stmts = Vec::new();
    let mut next_temp = 0usize;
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
            let a = code[a_reg].as_ref().expect("operand emitted").at_least(3);
            let (s, c) = (
                format_ident!("t{}", next_temp),
                format_ident!("t{}", next_temp + 1),
            );
            next_temp += 2;
            stmts.push(match &opts.sin_cos {
                None => quote!(let (#s, #c) = #a.sin_cos();),
                Some(f) => quote!(let (#s, #c) = #f(#a);),
            });
            let (si, ci) = if ins.op == Op::Call(Func::Sin) {
                (i, j)
            } else {
                (j, i)
            };
            code[base + si] = Some(Code::atom(quote!(#s)));
            code[base + ci] = Some(Code::atom(quote!(#c)));
            continue;
        }
        let a = code[a_reg].clone().expect("operand emitted");
        let b = if ins.op.is_binary() {
            code[ins.b as usize].clone().expect("operand emitted")
        } else {
            a.clone()
        };
        let value = match ins.op {
            Op::Add => Code {
                ts: {
                    let (x, y) = (a.at_least(0), b.at_least(1));
                    quote!(#x + #y)
                },
                prec: 0,
            },
            Op::Sub => Code {
                ts: {
                    let (x, y) = (a.at_least(0), b.at_least(1));
                    quote!(#x - #y)
                },
                prec: 0,
            },
            Op::Mul => Code {
                ts: {
                    let (x, y) = (a.at_least(1), b.at_least(2));
                    quote!(#x * #y)
                },
                prec: 1,
            },
            Op::Div => Code {
                ts: {
                    let (x, y) = (a.at_least(1), b.at_least(2));
                    quote!(#x / #y)
                },
                prec: 1,
            },
            Op::Neg => Code {
                ts: {
                    let x = a.at_least(3);
                    quote!(-#x)
                },
                prec: 2,
            },
            Op::Powi(k) => {
                let x = a.at_least(3);
                let k = Literal::i32_unsuffixed(k);
                Code::atom(quote!(#x.powi(#k)))
            }
            Op::Powf => {
                let x = a.at_least(3);
                let y = &b.ts;
                Code::atom(quote!(#x.powf(#y)))
            }
            op => {
                let x = a.at_least(3);
                let m = Ident::new(
                    match op {
                        Op::Sqrt => "sqrt",
                        Op::Call(f) => f.name(),
                        _ => unreachable!("binary and power ops handled above"),
                    },
                    Span::call_site(),
                );
                Code::atom(quote!(#x.#m()))
            }
        };
        code[r] = Some(if uses[r] > 1 {
            let name = format_ident!("t{}", next_temp);
            next_temp += 1;
            let v = value.ts;
            stmts.push(quote!(let #name = #v;));
            Code::atom(quote!(#name))
        } else {
            value
        });
    }
    let outputs = tape
        .outputs
        .iter()
        .map(|&o| {
            if (o as usize) < n_in {
                used_inputs[o as usize] = true;
            }
            code[o as usize]
                .as_ref()
                .expect("output emitted")
                .ts
                .clone()
        })
        .collect();
    // bind only the inputs that are used
    let mut all: Vec<TokenStream> = binds
        .iter()
        .zip(&used_inputs)
        .filter(|(_, u)| **u)
        .map(|(b, _)| b.clone())
        .collect();
    all.extend(stmts);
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
fn binding_name(name: &str, k: usize, taken: &mut std::collections::BTreeSet<String>) -> Ident {
    // `taken` starts with the module's own items (its consts and struct): a
    // `let N = p[0];` would be a pattern against the const N
    let usable =
        syn::parse_str::<Ident>(name).is_ok() && !is_local_name(name) && !taken.contains(name);
    let s = if usable {
        name.to_string()
    } else {
        format!("in_{k}")
    };
    taken.insert(s.clone());
    Ident::new(&s, Span::call_site())
}

/// Input names and their bindings for a model's functions: the state from
/// `x`, the parameters from `p`, the inputs from `inp`.
fn model_inputs(model: &Model) -> (Vec<Ident>, Vec<TokenStream>) {
    let mut taken: std::collections::BTreeSet<String> = crate::model::MODULE_CONSTS
        .iter()
        .map(|s| s.to_string())
        .chain([camel_case(&model.name)])
        .collect();
    let mut names = Vec::new();
    let mut binds = Vec::new();
    let groups: [(Vec<String>, TokenStream); 3] = [
        (model.state_names(), quote!(x)),
        (
            model.params.iter().map(|q| q.name.clone()).collect(),
            quote!(p),
        ),
        (
            model.inputs.iter().map(|q| q.name.clone()).collect(),
            quote!(inp),
        ),
    ];
    for (group, array) in groups {
        for (k, name) in group.iter().enumerate() {
            let id = binding_name(name, names.len(), &mut taken);
            let k = Literal::usize_unsuffixed(k);
            binds.push(quote!(let #id = #array[#k];));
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
    Code(TokenStream),
}

impl Entry {
    fn of(ts: &TokenStream, tape_zero: bool) -> Entry {
        if tape_zero {
            Entry::Zero
        } else {
            Entry::Code(ts.clone())
        }
    }
}

/// `base - Σ l·e` over the nonzero products, left to right; None when
/// everything is zero.
fn minus_products(base: &Entry, products: &[(Entry, Entry)]) -> Entry {
    let mut acc: Option<TokenStream> = match base {
        Entry::Zero => None,
        Entry::Code(c) => Some(c.clone()),
    };
    for (l, e) in products {
        if let (Entry::Code(l), Entry::Code(e)) = (l, e) {
            acc = Some(match acc {
                None => quote!(-(#l * #e)),
                Some(a) => quote!(#a - #l * #e),
            });
        }
    }
    acc.map_or(Entry::Zero, Entry::Code)
}

/// The unrolled LDLᵀ solve of `M w = f`, `M` given by its upper triangle
/// (`upper[r][c]`, `r <= c`), as statements and the solution's names. The
/// order of operations is the one `xdot` always had for the 3×3 top:
/// `e_ij = a_ij − Σ_{k<j} l_ik e_jk`, `d_j = a_jj − Σ_{k<j} l_jk e_jk`,
/// `l_ij = e_ij / d_j` (by the reciprocal), forward `y_i = f_i − Σ l_ik y_k`,
/// back `w_i = y_i / d_i − Σ_{k>i} l_ki w_k`; the last pivot divides, and
/// adding `0 / √min(d)` makes every result NaN unless all pivots are
/// positive (M positive definite): NaN for a negative pivot (the root) and
/// for a zero one (0 / 0), as the tape's Cholesky refuses both. (It was
/// `0 · √min(d)`, which let a zero pivot through: a speed that carries no
/// inertia gave finite, meaningless accelerations.)
fn unrolled_ldlt(upper: &[Vec<Entry>], f: &[Entry]) -> (Vec<TokenStream>, Vec<TokenStream>) {
    let n = f.len();
    let mut st = Vec::new();
    let name = |s: String| Ident::new(&s, Span::call_site());
    let mut e: Vec<Vec<Entry>> = vec![vec![Entry::Zero; n]; n]; // e[i][j], i > j
    let mut l: Vec<Vec<Entry>> = vec![vec![Entry::Zero; n]; n];
    let mut d: Vec<TokenStream> = Vec::new();
    let mut inv: Vec<TokenStream> = Vec::new();
    for j in 0..n {
        // the pivot
        let prods: Vec<(Entry, Entry)> =
            (0..j).map(|k| (l[j][k].clone(), e[j][k].clone())).collect();
        let dj = match minus_products(&upper[j][j], &prods) {
            Entry::Code(c) if j == 0 => c,
            Entry::Code(c) => {
                let id = name(format!("d{j}"));
                st.push(quote!(let #id = #c;));
                quote!(#id)
            }
            Entry::Zero => quote!(0.0),
        };
        d.push(dj.clone());
        if j + 1 < n {
            let id = name(format!("inv_d{j}"));
            st.push(quote!(let #id = 1.0 / #dj;));
            inv.push(quote!(#id));
        }
        for i in j + 1..n {
            let prods: Vec<(Entry, Entry)> =
                (0..j).map(|k| (l[i][k].clone(), e[j][k].clone())).collect();
            let eij = match minus_products(&upper[j][i], &prods) {
                Entry::Code(c) if j == 0 => Entry::Code(c),
                Entry::Code(c) => {
                    let id = name(format!("e{i}_{j}"));
                    st.push(quote!(let #id = #c;));
                    Entry::Code(quote!(#id))
                }
                Entry::Zero => Entry::Zero,
            };
            if let Entry::Code(c) = &eij {
                let id = name(format!("l{i}_{j}"));
                let invj = &inv[j];
                st.push(quote!(let #id = #c * #invj;));
                l[i][j] = Entry::Code(quote!(#id));
            }
            e[i][j] = eij;
        }
    }
    // NaN unless every pivot is positive
    let last = name(format!("d{}", n - 1));
    let dl = &d[n - 1];
    let mut min_chain = {
        let d0 = &d[0];
        // a constant first pivot (a floating base's total mass) is a bare
        // literal, whose float type a method call cannot infer
        if d0.to_string().trim().parse::<f64>().is_ok() {
            quote!((#d0 as f64))
        } else {
            quote!((#d0))
        }
    };
    for dk in &d[1..] {
        min_chain = quote!(#min_chain.min(#dk));
    }
    st.push(quote!(let #last = #dl + 0.0 / #min_chain.sqrt();));
    // forward
    let mut y: Vec<Entry> = Vec::new();
    for i in 0..n {
        let prods: Vec<(Entry, Entry)> = (0..i).map(|k| (l[i][k].clone(), y[k].clone())).collect();
        let yi = match minus_products(&f[i], &prods) {
            Entry::Code(c) if i == 0 => Entry::Code(c),
            Entry::Code(c) => {
                let id = name(format!("y{i}"));
                st.push(quote!(let #id = #c;));
                Entry::Code(quote!(#id))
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
            Entry::Code(c) if i + 1 == n => Entry::Code(quote!(#c / #last)),
            Entry::Code(c) => {
                let invi = &inv[i];
                Entry::Code(quote!(#c * #invi))
            }
        };
        let prods: Vec<(Entry, Entry)> = (i + 1..n)
            .map(|k| (l[k][i].clone(), w[k].clone()))
            .collect();
        let id = name(format!("w{i}"));
        // w_(n-1) divides by the last pivot; every later one is guarded
        // once written, so w_i is if some l_ki is not zero
        let guarded = i + 1 == n || (i + 1..n).any(|k| matches!(l[k][i], Entry::Code(_)));
        let wi = match minus_products(&scaled, &prods) {
            Entry::Code(c) if guarded => c,
            Entry::Code(c) => quote!(#c + 0.0 * #last),
            // a zero solution component still carries the NaN guard
            Entry::Zero => quote!(0.0 * #last),
        };
        st.push(quote!(let #id = #wi;));
        w[i] = Entry::Code(quote!(#id));
    }
    let out = (0..n)
        .map(|i| {
            let id = name(format!("w{i}"));
            quote!(#id)
        })
        .collect();
    (st, out)
}

/// The same LDLᵀ as loops over stack arrays (for large mass matrices).
fn looped_ldlt(upper: &[Vec<Entry>], f: &[Entry]) -> (Vec<TokenStream>, Vec<TokenStream>) {
    let n = f.len();
    let nl = Literal::usize_unsuffixed(n);
    let code = |e: &Entry| match e {
        Entry::Zero => quote!(0.0),
        Entry::Code(c) => c.clone(),
    };
    let rows: Vec<TokenStream> = (0..n)
        .map(|r| {
            let cells: Vec<TokenStream> = (0..n)
                .map(|c| code(if r <= c { &upper[r][c] } else { &upper[c][r] }))
                .collect();
            quote!([#(#cells),*])
        })
        .collect();
    let fs: Vec<TokenStream> = f.iter().map(code).collect();
    let st = vec![quote! {
        // a[i][j] (i > j) becomes e_ij, then l holds e_ij / d_j; dd holds the pivots
        let mut a: [[f64; #nl]; #nl] = [#(#rows),*];
        let mut b: [f64; #nl] = [#(#fs),*];
        let mut l = [[0.0f64; #nl]; #nl];
        let mut dd = [0.0f64; #nl];
        let mut min_d = f64::INFINITY;
        for j in 0..#nl {
            let mut dj = a[j][j];
            for k in 0..j {
                dj -= l[j][k] * a[j][k];
            }
            dd[j] = dj;
            min_d = min_d.min(dj);
            let inv = 1.0 / dj;
            for i in j + 1..#nl {
                let mut e = a[i][j];
                for k in 0..j {
                    e -= l[i][k] * a[j][k];
                }
                a[i][j] = e;
                l[i][j] = e * inv;
            }
        }
        for i in 0..#nl {
            for k in 0..i {
                b[i] -= l[i][k] * b[k];
            }
        }
        let guard = 0.0 / min_d.sqrt();
        for i in (0..#nl).rev() {
            let mut w = b[i] / dd[i] + guard;
            for k in i + 1..#nl {
                w -= l[k][i] * b[k];
            }
            b[i] = w;
        }
    }];
    let out = (0..n)
        .map(|i| {
            let i = Literal::usize_unsuffixed(i);
            quote!(b[#i])
        })
        .collect();
    (st, out)
}

/// The emitted functions of one model.
pub struct ModelCode {
    /// Consts and functions (no trait impl; see [`system_impl`]).
    pub items: TokenStream,
    /// The `xdot` function written out loop-free whatever the size (what
    /// [`count_ops`] counts: the operations `xdot` performs).
    pub xdot_unrolled: TokenStream,
    /// Time spent writing the `jacobian` function, ms (part of
    /// [`Stats::jacobian_ms`], not of [`Stats::emit_ms`]).
    pub jacobian_ms: f64,
}

fn array_type(n: usize) -> TokenStream {
    let n = Literal::usize_unsuffixed(n);
    quote!([f64; #n])
}

/// Emits a model's consts and functions from its tapes: `N`, `NQ`, `NU`,
/// `NP`, `NI`, the names and defaults, `xdot(x, p, inp)`, `mass_matrix`,
/// `forcing` and one function per output.
pub fn emit_model(model: &Model, tapes: &ModelTapes, opts: &EmitOptions) -> ModelCode {
    let (names, binds) = model_inputs(model);
    let (n, nq, nu) = (model.n_state(), model.n_coordinates, model.n_speeds());
    let (np, ni) = (model.params.len(), model.inputs.len());
    let (xt, pt, it) = (array_type(n), array_type(np), array_type(ni));
    let sig = quote!(x: &#xt, p: &#pt, inp: &#it);
    let dy = emit_body(&tapes.dynamics, &names, &binds, opts);
    let zero_out: Vec<bool> = tapes
        .dynamics
        .outputs
        .iter()
        .map(|&r| const_value(&tapes.dynamics, r) == Some(0.0))
        .collect();
    let kin = &dy.outputs[..nq];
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
    let xdot_with = |(solve, w): (Vec<TokenStream>, Vec<TokenStream>)| {
        quote! {
            /// The state derivative ẋ = (q̇, u̇) in one pass, solving M u̇ = f by
            /// LDLᵀ. NaN if M is not positive definite.
            #[inline]
            #[allow(unused_variables, non_snake_case, clippy::all)]
            pub fn xdot(#sig) -> #xt {
                #(#stmts)*
                #(#solve)*
                [#(#kin,)* #(#w),*]
            }
        }
    };
    let (xdot_fn, xdot_unrolled) = if nu == 0 {
        let t = xdot_with((vec![], vec![]));
        (t.clone(), t)
    } else {
        let unrolled = xdot_with(unrolled_ldlt(&upper, &f));
        if nu <= opts.unroll_max.unwrap_or(UNROLL_MAX) {
            (unrolled.clone(), unrolled)
        } else {
            (xdot_with(looped_ldlt(&upper, &f)), unrolled)
        }
    };
    // mass matrix and forcing on their own tapes would repeat the dynamics
    // tape's work; they are rarely on a hot path, so they reuse it
    let mut mstmts = Vec::new();
    let cell = |e: &Entry| match e {
        Entry::Zero => quote!(0.0),
        Entry::Code(c) => c.clone(),
    };
    let mut mrows = Vec::new();
    for r in 0..nu {
        let mut cells = Vec::new();
        for c in 0..nu {
            if r == c {
                cells.push(cell(&upper[r][r]));
            } else {
                let (a, b) = (r.min(c), r.max(c));
                let id = format_ident!("m{}_{}", a, b);
                if r < c {
                    let v = cell(&upper[a][b]);
                    mstmts.push(quote!(let #id = #v;));
                }
                cells.push(quote!(#id));
            }
        }
        mrows.push(quote!([#(#cells),*]));
    }
    let ut = array_type(nu);
    let nu_lit = Literal::usize_unsuffixed(nu);
    let fcells: Vec<TokenStream> = f.iter().map(cell).collect();
    let mass = quote! {
        /// The mass matrix M of M u̇ = f (symmetric; the upper triangle is computed once).
        #[inline]
        #[allow(unused_variables, non_snake_case, clippy::all)]
        pub fn mass_matrix(#sig) -> [#ut; #nu_lit] {
            #(#stmts)*
            #(#mstmts)*
            [#(#mrows),*]
        }
    };
    let forcing = quote! {
        /// The forcing vector f of M u̇ = f.
        #[inline]
        #[allow(unused_variables, non_snake_case, clippy::all)]
        pub fn forcing(#sig) -> #ut {
            #(#stmts)*
            [#(#fcells),*]
        }
    };
    let mut outs = Vec::new();
    for (o, tape) in model.outputs.iter().zip(&tapes.outputs) {
        let b = emit_body(tape, &names, &binds, opts);
        let (bs, bo) = (&b.stmts, &b.outputs);
        let id = Ident::new(&o.name, Span::call_site());
        let doc = format!(" {}", if o.doc.is_empty() { &o.name } else { &o.doc });
        let ot = array_type(o.values.len());
        outs.push(quote! {
            #[doc = #doc]
            #[inline]
            #[allow(unused_variables, non_snake_case, clippy::all)]
            pub fn #id(#sig) -> #ot { #(#bs)* [#(#bo),*] }
        });
    }
    let tj = std::time::Instant::now();
    let jac = emitted_jacobian(tapes, opts).map(|jt| jacobian_fn(jt, &names, &binds, &sig, opts));
    let jacobian_ms = tj.elapsed().as_secs_f64() * 1e3;
    let consts = model_consts(model);
    ModelCode {
        items: quote! { #consts #xdot_fn #mass #forcing #jac #(#outs)* },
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

/// `jacobian(x, p, inp) -> [[f64; N]; N]`, ∂ẋ/∂x: the straight-line
/// dynamics and their derivatives from the Jacobian tape, then the
/// assembly of [`crate::jacobian::assemble`] as loops over stack arrays (a
/// Cholesky factorisation of M, u̇ = M⁻¹ f, and one solve per column of
/// ∂f/∂x − ∂M/∂x · u̇). NaN if M is not positive definite.
fn jacobian_fn(
    jt: &JacobianTape,
    names: &[Ident],
    binds: &[TokenStream],
    sig: &TokenStream,
    opts: &EmitOptions,
) -> TokenStream {
    let l = jt.layout;
    let b = emit_body(&jt.tape, names, binds, opts);
    let (stmts, outs) = (&b.stmts, &b.outputs);
    let lit = |v: usize| Literal::usize_unsuffixed(v);
    let (n, nq, nu, nm, nd, nout) = (
        lit(jt.n_state),
        lit(l.nq),
        lit(l.nu),
        lit(l.nm()),
        lit(l.n_dynamics()),
        lit(l.len()),
    );
    quote! {
        /// The Jacobian ∂ẋ/∂x (row i: ẋᵢ; column j: xⱼ), exact: the symbolic
        /// derivatives of q̇, M and f, with ∂u̇/∂xⱼ = M⁻¹ (∂f/∂xⱼ − ∂M/∂xⱼ · u̇).
        /// NaN if M is not positive definite.
        #[inline]
        #[allow(unused_variables, unused_mut, non_snake_case, clippy::all)]
        pub fn jacobian(#sig) -> [[f64; #n]; #n] {
            #(#stmts)*
            let jd: [f64; #nout] = [#(#outs),*];
            let dv = |row: usize, j: usize| jd[#nd + row * #n + j];
            let pk = |r: usize, c: usize| {
                let (a, b) = if r <= c { (r, c) } else { (c, r) };
                a * #nu - a * (a + 1) / 2 + b
            };
            let mut ll = [[0.0f64; #nu]; #nu];
            for j in 0..#nu {
                let mut s = jd[#nq + pk(j, j)];
                for k in 0..j {
                    s -= ll[j][k] * ll[j][k];
                }
                if !(s > 0.0) {
                    return [[f64::NAN; #n]; #n];
                }
                let ljj = s.sqrt();
                ll[j][j] = ljj;
                for i in j + 1..#nu {
                    let mut e = jd[#nq + pk(j, i)];
                    for k in 0..j {
                        e -= ll[i][k] * ll[j][k];
                    }
                    ll[i][j] = e / ljj;
                }
            }
            let solve = |bv: &mut [f64; #nu]| {
                for i in 0..#nu {
                    let mut y = bv[i];
                    for k in 0..i {
                        y -= ll[i][k] * bv[k];
                    }
                    bv[i] = y / ll[i][i];
                }
                for i in (0..#nu).rev() {
                    let mut y = bv[i];
                    for k in i + 1..#nu {
                        y -= ll[k][i] * bv[k];
                    }
                    bv[i] = y / ll[i][i];
                }
            };
            let mut ud = [0.0f64; #nu];
            for i in 0..#nu {
                ud[i] = jd[#nq + #nm + i];
            }
            solve(&mut ud);
            let mut jac = [[0.0f64; #n]; #n];
            for r in 0..#nq {
                for j in 0..#n {
                    jac[r][j] = dv(r, j);
                }
            }
            for j in 0..#n {
                let mut bv = [0.0f64; #nu];
                for r in 0..#nu {
                    let mut s = dv(#nq + #nm + r, j);
                    for c in 0..#nu {
                        s -= dv(#nq + pk(r, c), j) * ud[c];
                    }
                    bv[r] = s;
                }
                solve(&mut bv);
                for r in 0..#nu {
                    jac[#nq + r][j] = bv[r];
                }
            }
            jac
        }
    }
}

fn model_consts(model: &Model) -> TokenStream {
    let nl = |v: usize| Literal::usize_unsuffixed(v);
    let (n, nq, nu) = (
        nl(model.n_state()),
        nl(model.n_coordinates),
        nl(model.n_speeds()),
    );
    let (np, ni, no) = (
        nl(model.params.len()),
        nl(model.inputs.len()),
        nl(model.outputs.len()),
    );
    let name = &model.name;
    let doc = &model.doc;
    let state = model.state_names();
    let quantities = |qs: &[crate::model::Quantity]| -> Vec<TokenStream> {
        qs.iter()
            .map(|q| {
                let (nm, u, d) = (&q.name, &q.unit, &q.doc);
                let v = float(q.default).ts;
                quote!((#nm, #v, #u, #d))
            })
            .collect()
    };
    let params = quantities(&model.params);
    let domains: Vec<String> = model.params.iter().map(|q| q.domain.to_string()).collect();
    let inputs = quantities(&model.inputs);
    let outputs: Vec<TokenStream> = model
        .outputs
        .iter()
        .map(|o| {
            let (nm, d) = (&o.name, &o.doc);
            let len = nl(o.values.len());
            quote!((#nm, #len, #d))
        })
        .collect();
    quote! {
        /// The model's name.
        pub const NAME: &str = #name;
        /// What the model is.
        pub const DOC: &str = #doc;
        /// State length: coordinates, then independent speeds.
        pub const N: usize = #n;
        /// Number of coordinates.
        pub const NQ: usize = #nq;
        /// Number of independent speeds (the mass matrix's size).
        pub const NU: usize = #nu;
        /// Number of parameters.
        pub const NP: usize = #np;
        /// Number of inputs.
        pub const NI: usize = #ni;
        /// Number of outputs.
        pub const NO: usize = #no;
        /// State names, in order.
        pub const STATE: [&str; N] = [#(#state),*];
        /// Parameters: (name, default, unit, doc).
        pub const PARAMS: [(&str, f64, &str, &str); NP] = [#(#params),*];
        /// The values each parameter may take, in the order of `PARAMS`
        /// (what `kanegen` prints when a value is outside).
        pub const PARAM_DOMAINS: [&str; NP] = [#(#domains),*];
        /// Inputs: (name, default, unit, doc).
        pub const INPUTS: [(&str, f64, &str, &str); NI] = [#(#inputs),*];
        /// Outputs: (name, length, doc).
        pub const OUTPUTS: [(&str, usize, &str); NO] = [#(#outputs),*];
    }
}

/// A domain as the runtime's value (`::kanegen_runtime::Domain`, the
/// re-export of [`crate::model::Domain`]).
fn domain_tokens(d: Domain, rt: &TokenStream) -> TokenStream {
    match d {
        Domain::Any => quote!(#rt::Domain::Any),
        Domain::Positive => quote!(#rt::Domain::Positive),
        Domain::NonNegative => quote!(#rt::Domain::NonNegative),
        Domain::Negative => quote!(#rt::Domain::Negative),
        Domain::Open(lo, hi) => {
            let (lo, hi) = (float(lo).ts, float(hi).ts);
            quote!(#rt::Domain::Open(#lo, #hi))
        }
        Domain::Closed(lo, hi) => {
            let (lo, hi) = (float(lo).ts, float(hi).ts);
            quote!(#rt::Domain::Closed(#lo, #hi))
        }
    }
}

/// `impl ::kanegen_runtime::System<N> for #ty`, delegating to the functions
/// of the generated module at `#module` (`self` when they are in scope).
/// `with_jacobian`: the module has `jacobian` (emitted from
/// [`ModelTapes::jacobian`]), which the impl's `jacobian` then calls.
pub fn system_impl(
    model: &Model,
    ty: &TokenStream,
    module: &TokenStream,
    with_jacobian: bool,
) -> TokenStream {
    let rt = quote!(::kanegen_runtime);
    let n = Literal::usize_unsuffixed(model.n_state());
    let (np, ni) = (
        Literal::usize_unsuffixed(model.params.len()),
        Literal::usize_unsuffixed(model.inputs.len()),
    );
    let domains: Vec<TokenStream> = model
        .params
        .iter()
        .map(|q| domain_tokens(q.domain, &rt))
        .collect();
    let arms: Vec<TokenStream> = model
        .outputs
        .iter()
        .enumerate()
        .map(|(k, o)| {
            let k = Literal::usize_unsuffixed(k);
            let id = Ident::new(&o.name, Span::call_site());
            quote!(#k => #rt::system::copy_into(out, &#module::#id(x, p, inp)),)
        })
        .collect();
    let jacobian = if with_jacobian {
        quote! {
            fn jacobian(&self, x: &[f64; #n], p: &[f64], inp: &[f64], out: &mut [f64]) -> bool {
                if let (Ok(p), Ok(inp)) = (<&[f64; #np]>::try_from(p), <&[f64; #ni]>::try_from(inp)) {
                    #rt::system::copy_into(out, #module::jacobian(x, p, inp).as_flattened());
                    true
                } else {
                    false
                }
            }
        }
    } else {
        quote!()
    };
    quote! {
        #[allow(clippy::all)]
        impl #rt::System<#n> for #ty {
            fn info(&self) -> #rt::SystemInfo {
                #rt::SystemInfo::from_consts(
                    #module::NAME, #module::DOC, &#module::STATE, #module::NQ,
                    &#module::PARAMS, &#module::INPUTS, &#module::OUTPUTS,
                )
                .with_param_domains(&[#(#domains),*])
            }
            #[inline]
            fn xdot(&self, x: &[f64; #n], p: &[f64], inp: &[f64]) -> [f64; #n] {
                match (<&[f64; #np]>::try_from(p), <&[f64; #ni]>::try_from(inp)) {
                    (Ok(p), Ok(inp)) => #module::xdot(x, p, inp),
                    _ => [f64::NAN; #n],
                }
            }
            fn mass_matrix(&self, x: &[f64; #n], p: &[f64], inp: &[f64], out: &mut [f64]) {
                if let (Ok(p), Ok(inp)) = (<&[f64; #np]>::try_from(p), <&[f64; #ni]>::try_from(inp)) {
                    #rt::system::copy_into(out, #module::mass_matrix(x, p, inp).as_flattened());
                }
            }
            fn forcing(&self, x: &[f64; #n], p: &[f64], inp: &[f64], out: &mut [f64]) {
                if let (Ok(p), Ok(inp)) = (<&[f64; #np]>::try_from(p), <&[f64; #ni]>::try_from(inp)) {
                    #rt::system::copy_into(out, &#module::forcing(x, p, inp));
                }
            }
            #jacobian
            // inline: a caller asking for one output by a constant index
            // (the top's surface, contact and energy) gets that function
            // alone, not a call through the match
            #[inline]
            #[allow(unused_variables)]
            fn output(&self, k: usize, x: &[f64; #n], p: &[f64], inp: &[f64], out: &mut [f64]) {
                if let (Ok(p), Ok(inp)) = (<&[f64; #np]>::try_from(p), <&[f64; #ni]>::try_from(inp)) {
                    match k {
                        #(#arms)*
                        _ => {}
                    }
                }
            }
        }
    }
}

/// A model's module as a build script writes it: the consts and functions,
/// a unit struct named after the model (CamelCase), and its
/// `kanegen_runtime::System` impl.
pub fn model_module(model: &Model, opts: &EmitOptions) -> Result<(TokenStream, Stats), TapeError> {
    let items = model_items(model, opts)?;
    let t = std::time::Instant::now();
    let ty = Ident::new(&camel_case(&model.name), Span::call_site());
    let doc = format!(
        " {}",
        if model.doc.is_empty() {
            &model.name
        } else {
            &model.doc
        }
    );
    let imp = system_impl(model, &quote!(#ty), &quote!(self), items.jacobian);
    let body = &items.tokens;
    let tokens = quote! {
        #body
        #[doc = #doc]
        #[derive(Clone, Copy, Debug, Default)]
        pub struct #ty;
        #imp
    };
    let mut stats = items.stats;
    stats.emit_ms += t.elapsed().as_secs_f64() * 1e3;
    Ok((tokens, stats))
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
/// `Config::new().compile(&model, "name")` writes the pretty-printed module
/// to `$OUT_DIR/name.rs` (only when its content changed); include it with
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
        let (tokens, _) = model_module(model, &self.opts).map_err(ModelError::from)?;
        let text = pretty_items(&tokens, &format!("model: {}", model.name));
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
    /// Token generation of everything but `jacobian` (and pretty-printing
    /// where it applies), ms.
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
    /// The consts and functions.
    pub tokens: TokenStream,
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
        tokens: code.items,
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

/// Counts `+ - * /`, unary minus and f64 method calls (`sin_cos` counts 2)
/// in emitted code, and its `let` temporaries `tN`.
pub fn count_ops(tokens: &TokenStream) -> (usize, usize) {
    // Walks the tokens instead of parsing them with syn: the parse was an
    // eighth of the whole build-script path of the bicycle (issue 26), and
    // emitted code has a small, known grammar. `count_ops_parsed` (tests)
    // is the syn count it must equal.
    let mut c = (0, 0);
    count_tokens(tokens.clone(), &mut c);
    c
}

fn count_tokens(tokens: TokenStream, c: &mut (usize, usize)) {
    use proc_macro2::{Delimiter, Spacing, TokenTree as T};
    let toks: Vec<T> = tokens.into_iter().collect();
    let punct = |i: usize| match toks.get(i) {
        Some(T::Punct(p)) => Some((p.as_char(), p.spacing())),
        _ => None,
    };
    let is_temp =
        |s: &str| s.len() > 1 && s.starts_with('t') && s[1..].chars().all(|c| c.is_ascii_digit());
    for (i, t) in toks.iter().enumerate() {
        match t {
            T::Group(g) => count_tokens(g.stream(), c),
            T::Punct(p) => {
                let joint = p.spacing() == Spacing::Joint;
                let next = punct(i + 1).map(|(ch, _)| ch);
                // the first of a compound (`->`, `+=`, `..`, `::`) is not an
                // operation of its own
                let compound = joint && matches!(next, Some('>' | '=' | '.' | ':' | '-' | '+'));
                let after_compound = i > 0
                    && matches!(punct(i - 1), Some((_, Spacing::Joint)))
                    && matches!(p.as_char(), '>' | '=' | '.' | ':');
                match p.as_char() {
                    '+' | '*' | '/' if !compound && !after_compound => c.0 += 1,
                    '-' if !compound => {
                        // a unary minus on a literal is a constant
                        let unary = i == 0 || matches!(toks[i - 1], T::Punct(_));
                        let literal_next = matches!(toks.get(i + 1), Some(T::Literal(_)));
                        if !(unary && literal_next) {
                            c.0 += 1;
                        }
                    }
                    '.' if !compound && !after_compound => {
                        // a method call: `.name(...)`
                        if let (Some(T::Ident(m)), Some(T::Group(g))) =
                            (toks.get(i + 1), toks.get(i + 2))
                            && g.delimiter() == Delimiter::Parenthesis
                        {
                            c.0 += if m == "sin_cos" { 2 } else { 1 };
                        }
                    }
                    _ => {}
                }
            }
            T::Ident(id) => {
                // `path::sin_cos(x)` (EmitOptions::sin_cos) is two operations
                let called = matches!(toks.get(i + 1), Some(T::Group(g)) if g.delimiter() == Delimiter::Parenthesis);
                let pathed = i > 0 && matches!(punct(i - 1), Some((':', _)));
                if id == "sin_cos" && called && pathed {
                    c.0 += 2;
                }
                // `let tN = ...` and `let (tN, tM) = ...`
                if id == "let" {
                    match toks.get(i + 1) {
                        Some(T::Ident(n)) if is_temp(&n.to_string()) => c.1 += 1,
                        Some(T::Group(g)) if g.delimiter() == Delimiter::Parenthesis => {
                            c.1 += g
                                .stream()
                                .into_iter()
                                .filter(|t| matches!(t, T::Ident(n) if is_temp(&n.to_string())))
                                .count();
                        }
                        _ => {}
                    }
                }
            }
            T::Literal(_) => {}
        }
    }
}

/// [`count_ops`] by parsing with syn (the reference the token walk is
/// tested against).
#[cfg(test)]
pub(crate) fn count_ops_parsed(tokens: &TokenStream) -> (usize, usize) {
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
    let Ok(f) = syn::parse2::<syn::File>(tokens.clone()) else {
        return (0, 0);
    };
    let mut c = Counter { ops: 0, temps: 0 };
    c.visit_file(&f);
    (c.ops, c.temps)
}

/// The header line of generated files.
pub const HEADER: &str = "// @generated by kanegen: do not edit; regenerate with `kanegen emit`.";

/// Pretty-prints generated items under the `@generated` header and a second
/// comment line `what`. Plain `//` comments only, so the text can be
/// `include!`d.
pub fn pretty_items(tokens: &TokenStream, what: &str) -> String {
    let file: syn::File = match syn::parse2(tokens.clone()) {
        Ok(f) => f,
        Err(e) => return format!("{HEADER}\n// emission failed to parse: {e}\n"),
    };
    format!("{HEADER}\n// {what}\n\n{}", prettyplease::unparse(&file))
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
/// `xdot` uses: `unrolled` picks the loop-free form (what `xdot` gets up to
/// [`UNROLL_MAX`] speeds), otherwise the loops over stack arrays. Emits
/// `pub fn <name>(a: &[f64; n(n+1)/2], f: &[f64; n]) -> [f64; n]` with `a`
/// the upper triangle packed row by row (`a[0..n]` is row 0 from the
/// diagonal on, then row 1 from its diagonal, ...). NaN unless M is
/// positive definite. For benchmarking the two forms against each other.
pub fn solve_fn(name: &str, n: usize, unrolled: bool) -> TokenStream {
    assert!(n > 0, "solve_fn: n must be positive");
    let id = Ident::new(name, Span::call_site());
    let mut upper: Vec<Vec<Entry>> = vec![vec![Entry::Zero; n]; n];
    let mut k = 0;
    for (r, row) in upper.iter_mut().enumerate() {
        for cell in row.iter_mut().skip(r) {
            let kl = Literal::usize_unsuffixed(k);
            *cell = Entry::Code(quote!(a[#kl]));
            k += 1;
        }
    }
    let f: Vec<Entry> = (0..n)
        .map(|i| {
            let il = Literal::usize_unsuffixed(i);
            Entry::Code(quote!(f[#il]))
        })
        .collect();
    let (st, out) = if unrolled {
        unrolled_ldlt(&upper, &f)
    } else {
        looped_ldlt(&upper, &f)
    };
    let (na, nf) = (Literal::usize_unsuffixed(k), Literal::usize_unsuffixed(n));
    let doc = format!(
        " M w = f for a {n}×{n} M (upper triangle packed by rows), LDLᵀ {}.",
        if unrolled { "unrolled" } else { "looped" }
    );
    quote! {
        #[doc = #doc]
        #[allow(unused_variables, unused_mut, non_snake_case, clippy::all)]
        pub fn #id(a: &[f64; #na], f: &[f64; #nf]) -> [f64; #nf] {
            #(#st)*
            [#(#out),*]
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The token walk counts what the syn parse counts, on the `xdot` of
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
        let std = model_items(&m, &EmitOptions::default())
            .unwrap()
            .tokens
            .to_string();
        let rt = model_items(&m, &EmitOptions::runtime())
            .unwrap()
            .tokens
            .to_string();
        assert!(std.contains(". sin_cos ()") && !std.contains("kanegen_runtime"));
        assert!(rt.contains(":: kanegen_runtime :: math :: sin_cos (q3)"));
        assert!(!rt.contains(". sin_cos ()"));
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
        assert_eq!(a.tokens.to_string(), b.tokens.to_string());
        let text = pretty_items(&a.tokens, "surface: paraboloid");
        assert!(text.starts_with(HEADER));
        assert!(text.contains("pub fn xdot("));
        assert!(a.stats.ops > 50);
    }

    #[test]
    fn a_constant_first_pivot_is_typed() {
        // a floating rigid body: M's first entry is its mass, a number
        let text = "<robot name=\"b\"><link name=\"world\"/><link name=\"body\"><inertial><mass value=\"2.5\"/><inertia ixx=\"1\" ixy=\"0\" ixz=\"0\" iyy=\"2\" iyz=\"0\" izz=\"3\"/></inertial></link><joint name=\"free\" type=\"floating\"><parent link=\"world\"/><child link=\"body\"/></joint></robot>";
        let model = crate::urdf::read_named("body", text).unwrap();
        let (tokens, _) = model_module(&model, &EmitOptions::runtime()).unwrap();
        let code = tokens.to_string();
        assert!(code.contains("(2.5 as f64) . min"), "{code}");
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
}
