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
use crate::tape::{Op, Tape};
use crate::top::{ModelError, TopModel};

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
}

impl EmitOptions {
    /// What the derive macro emits: sine and cosine from
    /// `::kanegen_runtime::math::sin_cos` (see that function for why).
    pub fn runtime() -> EmitOptions {
        EmitOptions {
            sin_cos: Some(quote!(::kanegen_runtime::math::sin_cos)),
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

/// The standard inputs of the top's functions: names and how to read them.
fn top_inputs() -> (Vec<Ident>, Vec<TokenStream>) {
    let names = [
        "q1", "q2", "q3", "q4", "q5", "u3", "u4", "u5", "m", "g", "r1", "r2", "i1", "i3", "tau",
    ];
    let idents: Vec<Ident> = names
        .iter()
        .map(|n| Ident::new(n, Span::call_site()))
        .collect();
    let binds = idents
        .iter()
        .enumerate()
        .map(|(k, id)| {
            if k < 8 {
                let k = Literal::usize_unsuffixed(k);
                quote!(let #id = x[#k];)
            } else if k < 14 {
                let k = Literal::usize_unsuffixed(k - 8);
                quote!(let #id = p[#k];)
            } else {
                quote!()
            }
        })
        .collect();
    (idents, binds)
}

fn body_for(tape: &Tape, names: &[Ident], binds: &[TokenStream], opts: &EmitOptions) -> Body {
    emit_body(tape, names, binds, opts)
}

/// Tapes for every emitted function of one top model.
struct Tapes {
    surface: Tape,
    dependent: Tape,
    mass: Tape,
    forcing: Tape,
    dynamics: Tape,
    contact: Tape,
    energy: Tape,
}

/// Timings and sizes of one generation, for `kanegen emit --stats`.
#[derive(Clone, Debug, Default)]
pub struct Stats {
    /// Kane derivation and surface binding, ms.
    pub derive_ms: f64,
    /// Lowering with CSE, ms.
    pub cse_ms: f64,
    /// Token generation and pretty-printing, ms.
    pub emit_ms: f64,
    /// Operations in the emitted `xdot`.
    pub ops: usize,
    /// `let` temporaries in the emitted `xdot`.
    pub temporaries: usize,
}

/// The generated module of one top model: items as tokens and as text.
pub struct Generated {
    /// The items (functions), for the derive macro.
    pub tokens: TokenStream,
    /// Measurements.
    pub stats: Stats,
}

/// Derives the top on the surface `src` (expression text or built-in name)
/// and emits its functions.
pub fn generate(src: &str) -> Result<Generated, ModelError> {
    let source = crate::surface::builtin(src).unwrap_or(src);
    let e: syn::Expr =
        crate::surface::parse_syn(source).map_err(|e| ModelError::Surface(e.to_string()))?;
    generate_expr(&e)
}

/// Derives and emits for a parsed surface expression (closure, block or
/// expression). Errors carry the span of the offending tokens.
pub fn generate_expr(e: &syn::Expr) -> Result<Generated, ModelError> {
    let (tokens, stats) =
        generate_expr_spanned(e, &EmitOptions::default()).map_err(|e| match e {
            GenError::Syn(s) => ModelError::Surface(s.to_string()),
            GenError::Model(m) => m,
        })?;
    Ok(Generated { tokens, stats })
}

/// Error of [`generate_expr_spanned`].
#[derive(Debug)]
pub enum GenError {
    /// A surface error at a span.
    Syn(syn::Error),
    /// Any other failure.
    Model(ModelError),
}

/// Like [`generate_expr`] but keeps syn errors with their spans, and emits
/// with `opts` (for the macro: [`EmitOptions::runtime`]).
pub fn generate_expr_spanned(
    e: &syn::Expr,
    opts: &EmitOptions,
) -> Result<(TokenStream, Stats), GenError> {
    let t0 = std::time::Instant::now();
    let mut top = TopModel::derive().map_err(|k| GenError::Model(k.into()))?;
    let h = crate::surface::parse_expr(&mut top.graph, e).map_err(GenError::Syn)?;
    let out = top.bind_surface(h);
    let derive_ms = t0.elapsed().as_secs_f64() * 1e3;

    let t1 = std::time::Instant::now();
    let inputs = top.inputs();
    let g = &top.graph;
    let build = |outs: &[crate::expr::Id]| {
        Tape::build(g, &inputs, outs).map_err(|t| GenError::Model(t.into()))
    };
    let tapes = Tapes {
        surface: build(&out.surface)?,
        dependent: build(&out.dependent)?,
        mass: build(&out.mass_upper)?,
        forcing: build(&out.forcing)?,
        dynamics: build(&out.dynamics())?,
        contact: build(&out.contact())?,
        energy: build(&[out.energy])?,
    };
    let cse_ms = t1.elapsed().as_secs_f64() * 1e3;

    let t2 = std::time::Instant::now();
    let (tokens, xdot_tokens) = emit_tapes(&tapes, opts);
    let (ops, temporaries) = count_ops(&xdot_tokens);
    let emit_ms = t2.elapsed().as_secs_f64() * 1e3;
    Ok((
        tokens,
        Stats {
            derive_ms,
            cse_ms,
            emit_ms,
            ops,
            temporaries,
        },
    ))
}

fn emit_tapes(t: &Tapes, opts: &EmitOptions) -> (TokenStream, TokenStream) {
    let (names, binds) = top_inputs();
    // the surface function takes (x, y): q1 and q2 stand for them
    let mut sbinds = binds.clone();
    sbinds[0] = quote!(let q1 = x;);
    sbinds[1] = quote!(let q2 = y;);
    let s = body_for(&t.surface, &names, &sbinds, opts);
    let (ss, so) = (&s.stmts, &s.outputs);
    let surface = quote! {
        /// h, ∂h/∂x, ∂h/∂y, ∂²h/∂x², ∂²h/∂x∂y, ∂²h/∂y² at (x, y).
        #[inline]
        pub fn surface(x: f64, y: f64) -> [f64; 6] { #(#ss)* [#(#so),*] }
    };
    let d = body_for(&t.dependent, &names, &binds, opts);
    let (ds, dout) = (&d.stmts, &d.outputs);
    let dependent = quote! {
        /// The dependent speeds u1 = q̇1 and u2 = q̇2 from the rolling constraints.
        #[inline]
        pub fn dependent_speeds(x: &[f64; 8], p: &[f64; 6]) -> [f64; 2] { #(#ds)* [#(#dout),*] }
    };
    let m = body_for(&t.mass, &names, &binds, opts);
    let ms = &m.stmts;
    let mo = &m.outputs;
    let (m00, m01, m02, m11, m12, m22) = (&mo[0], &mo[1], &mo[2], &mo[3], &mo[4], &mo[5]);
    let mass = quote! {
        /// The mass matrix M for (u̇3, u̇4, u̇5); symmetric, its upper triangle computed once.
        #[inline]
        pub fn mass_matrix(x: &[f64; 8], p: &[f64; 6]) -> [[f64; 3]; 3] {
            #(#ms)*
            let m01 = #m01;
            let m02 = #m02;
            let m12 = #m12;
            [[#m00, m01, m02], [m01, #m11, m12], [m02, m12, #m22]]
        }
    };
    let f = body_for(&t.forcing, &names, &binds, opts);
    let (fs, fo) = (&f.stmts, &f.outputs);
    let forcing = quote! {
        /// The forcing vector f of M u̇ = f.
        #[inline]
        pub fn forcing(x: &[f64; 8], p: &[f64; 6], tau: f64) -> [f64; 3] { #(#fs)* [#(#fo),*] }
    };
    let x = body_for(&t.dynamics, &names, &binds, opts);
    let (xs, xo) = (&x.stmts, &x.outputs);
    let (u1, u2) = (&xo[0], &xo[1]);
    let (a00, a01, a02, a11, a12, a22) = (&xo[2], &xo[3], &xo[4], &xo[5], &xo[6], &xo[7]);
    let (f0, f1, f2) = (&xo[8], &xo[9], &xo[10]);
    let xdot_fn = quote! {
        /// The state derivative (q̇1, q̇2, q̇3, q̇4, q̇5, u̇3, u̇4, u̇5) in one pass,
        /// solving M u̇ = f by an LDLᵀ factorisation. NaN if M is not positive definite.
        #[inline]
        pub fn xdot(x: &[f64; 8], p: &[f64; 6], tau: f64) -> [f64; 8] {
            #(#xs)*
            let inv_d0 = 1.0 / #a00;
            let l10 = #a01 * inv_d0;
            let l20 = #a02 * inv_d0;
            let d1 = #a11 - l10 * #a01;
            let inv_d1 = 1.0 / d1;
            let e21 = #a12 - l20 * #a01;
            let l21 = e21 * inv_d1;
            let d2 = #a22 - l20 * #a02 - l21 * e21;
            // NaN unless every pivot is positive, i.e. M is positive definite
            let d2 = d2 + 0.0 * (#a00).min(d1).min(d2).sqrt();
            let y1 = #f1 - l10 * #f0;
            let y2 = #f2 - l20 * #f0 - l21 * y1;
            let w5 = y2 / d2;
            let w4 = y1 * inv_d1 - l21 * w5;
            let w3 = #f0 * inv_d0 - l10 * w4 - l20 * w5;
            [#u1, #u2, x[5], x[6], x[7], w3, w4, w5]
        }
    };
    let c = body_for(&t.contact, &names, &binds, opts);
    let (cs, co) = (&c.stmts, &c.outputs);
    let contact = quote! {
        /// Contact kinematics on C's basis: the remainder acceleration of M
        /// (all u̇ = 0, 3), the partial velocities of M for u3, u4, u5 (3 × 3),
        /// and the unit surface normal n (3).
        #[inline]
        pub fn contact(x: &[f64; 8], p: &[f64; 6]) -> [f64; 15] { #(#cs)* [#(#co),*] }
    };
    let e = body_for(&t.energy, &names, &binds, opts);
    let (es, eo) = (&e.stmts, &e.outputs[0]);
    let energy = quote! {
        /// Total energy: kinetic plus gravitational potential (datum z = 0).
        #[inline]
        pub fn energy(x: &[f64; 8], p: &[f64; 6]) -> f64 { #(#es)* #eo }
    };
    let all = quote! { #surface #dependent #mass #forcing #xdot_fn #contact #energy };
    (all, xdot_fn)
}

/// Counts `+ - * /`, unary minus and f64 method calls (`sin_cos` counts 2)
/// in emitted code, and its `let` temporaries `tN`.
pub fn count_ops(tokens: &TokenStream) -> (usize, usize) {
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

/// Pretty-prints generated items with prettyplease under the `@generated`
/// header, naming the surface they came from.
pub fn pretty(tokens: &TokenStream, surface: &str) -> String {
    let file: syn::File = match syn::parse2(tokens.clone()) {
        Ok(f) => f,
        Err(e) => return format!("{HEADER}\n// emission failed to parse: {e}\n"),
    };
    let surface_line = surface.split_whitespace().collect::<Vec<_>>().join(" ");
    format!(
        "{HEADER}\n// surface: {surface_line}\n\n{}",
        prettyplease::unparse(&file)
    )
}

/// Why [`generate_to`] failed.
#[derive(Debug, thiserror::Error)]
pub enum GenerateToError {
    /// Derivation or emission failed.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// Writing the file failed.
    #[error("cannot write {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
}

/// Build-script path: derives the top on `surface`, writes the pretty-printed
/// module to `out_dir/<name>.rs`, and rewrites the file only if its content
/// changed (so nothing downstream rebuilds needlessly). Returns the path.
/// Include it with `include!(concat!(env!("OUT_DIR"), "/<name>.rs"))`.
pub fn generate_to(out_dir: &Path, name: &str, surface: &str) -> Result<PathBuf, GenerateToError> {
    let g = generate(surface)?;
    let text = pretty(
        &g.tokens,
        crate::surface::builtin(surface).unwrap_or(surface),
    );
    let path = out_dir.join(format!("{name}.rs"));
    if std::fs::read_to_string(&path).ok().as_deref() == Some(text.as_str()) {
        return Ok(path);
    }
    let tmp = out_dir.join(format!(".{name}.rs.tmp"));
    let io = |source| GenerateToError::Io {
        path: path.clone(),
        source,
    };
    std::fs::write(&tmp, &text).map_err(io)?;
    std::fs::rename(&tmp, &path).map_err(io)?;
    Ok(path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn options_choose_where_sine_and_cosine_come_from() {
        let e: syn::Expr = syn::parse_str(crate::surface::builtin("bowl").unwrap()).unwrap();
        let std = generate_expr_spanned(&e, &EmitOptions::default())
            .unwrap()
            .0
            .to_string();
        let rt = generate_expr_spanned(&e, &EmitOptions::runtime())
            .unwrap()
            .0
            .to_string();
        assert!(std.contains(". sin_cos ()") && !std.contains("kanegen_runtime"));
        assert!(rt.contains(":: kanegen_runtime :: math :: sin_cos (q3)"));
        assert!(!rt.contains(". sin_cos ()"));
        // the same code otherwise
        assert_eq!(rt.matches("let ").count(), std.matches("let ").count());
    }

    #[test]
    fn emits_parseable_deterministic_code() {
        let a = generate("paraboloid").unwrap();
        let b = generate("paraboloid").unwrap();
        assert_eq!(a.tokens.to_string(), b.tokens.to_string());
        let text = pretty(&a.tokens, "paraboloid");
        assert!(text.starts_with(HEADER));
        assert!(text.contains("pub fn xdot("));
        assert!(a.stats.ops > 50);
    }

    #[test]
    fn generate_to_writes_only_on_change() {
        let dir = std::env::temp_dir().join(format!("kanegen-gen-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = generate_to(&dir, "flat", "flat").unwrap();
        let t1 = std::fs::metadata(&p).unwrap().modified().unwrap();
        std::thread::sleep(std::time::Duration::from_millis(20));
        generate_to(&dir, "flat", "flat").unwrap();
        let t2 = std::fs::metadata(&p).unwrap().modified().unwrap();
        assert_eq!(t1, t2);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
