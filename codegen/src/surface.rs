//! Surface expressions h(x, y): the language shared by `kanegen --surface`
//! and `#[top(surface = |x, y| ...)]`.
//!
//! Rust syntax, parsed with syn: float and integer literals, `x`, `y`,
//! `+ - * /`, unary minus, parentheses, the methods `sqrt()`, `powi(n)`,
//! `powf(c)`, `sin()`, `cos()`, `tan()`, `exp()`, `ln()`, `abs()`, and a block
//! with `let` bindings before its final expression. A closure `|x, y| body`
//! is accepted (its two parameters name the coordinates). Every unsupported
//! construct is a [`syn::Error`] at the offending tokens, so the derive macro
//! reports it at the user's span.
//!
//! ```
//! use kanegen_codegen::{expr::Graph, surface};
//! let mut g = Graph::new();
//! let h = surface::parse_str(&mut g, "0.05 * (x * x + y * y)").unwrap();
//! let (x, y) = (g.find_symbol("x").unwrap(), g.find_symbol("y").unwrap());
//! let mut env = vec![0.0; g.symbol_count()];
//! env[x.0 as usize] = 1.0;
//! env[y.0 as usize] = 2.0;
//! assert!((g.eval(&[h], &env)[0] - 0.25).abs() < 1e-15);
//! ```

use syn::spanned::Spanned;
use syn::{BinOp, Expr, Lit, Pat, Stmt, UnOp};

use crate::expr::{Func, Graph, Id};

/// The built-in surfaces, by name, as expression text.
pub const BUILTINS: [(&str, &str); 3] = [
    (
        "bowl",
        "{ let r = (x * x + y * y).sqrt(); \
         0.0508 - 0.137381 * r + 0.119742 * r.powi(2) - 0.038818 * r.powi(3) + 0.004544 * r.powi(4) }",
    ),
    ("flat", "0.0"),
    ("paraboloid", "0.05 * (x * x + y * y)"),
];

/// The expression text of a built-in surface.
pub fn builtin(name: &str) -> Option<&'static str> {
    BUILTINS.iter().find(|(n, _)| *n == name).map(|(_, e)| *e)
}

const SUPPORTED: &str = "supported: float literals, x, y, + - * /, unary -, parentheses, \
    .sqrt() .powi(n) .powf(c) .sin() .cos() .tan() .exp() .ln() .abs(), and `let` bindings in a block";

/// Longest surface text [`parse_str`] accepts, bytes. The built-in bowl is
/// about 150.
pub const MAX_SOURCE_LEN: usize = 10_000;

/// Deepest nesting [`parse_str`] and [`parse_expr`] accept: brackets, runs
/// of prefix operators, and the constructs syn parses by recursion, counted
/// on the text before syn sees it (syn recurses once per level and overflows
/// the stack at a few hundred levels on a 2 MiB thread); and the depth of the
/// parsed expression tree, which [`parse_expr`] checks without recursion
/// before lowering it (the lowering recurses once per level).
pub const MAX_DEPTH: usize = 64;

/// Deepest expression tree [`parse_expr`] lowers: a sum or product of many
/// terms is a left-leaning chain one level per operator, so this allows long
/// polynomials (the text limit bounds the rest).
pub const MAX_TREE_DEPTH: usize = 512;

/// Checks `src` against [`MAX_SOURCE_LEN`] and [`MAX_DEPTH`] without
/// parsing it (no recursion), so that syn is never handed input deep enough
/// to overflow the stack. The nesting measure counts, at each point of the
/// text, the open brackets, the prefix operators and keywords since the last
/// operand, and the right-associative or recursively parsed tokens (`=`,
/// `|`, `..`, keywords) since the last `;` in each open bracket. It
/// over-counts rather than under-counts.
pub fn check_text(src: &str) -> syn::Result<()> {
    let here = proc_macro2::Span::call_site();
    if src.len() > MAX_SOURCE_LEN {
        return Err(syn::Error::new(
            here,
            format!(
                "the surface expression is {} bytes long; the limit is {MAX_SOURCE_LEN}",
                src.len()
            ),
        ));
    }
    // per open bracket: right-associative tokens since its last `;`
    let mut levels: Vec<usize> = vec![0];
    let mut sticky = 0usize; // sum of `levels`
    let mut run = 0usize; // prefix tokens since the last operand
    let b = src.as_bytes();
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        let mut operand = false;
        let mut prefix = false;
        let mut right = false;
        match c {
            b'(' | b'[' | b'{' => levels.push(0),
            b')' | b']' | b'}' => {
                if levels.len() > 1 {
                    sticky -= levels.pop().unwrap_or(0);
                }
                operand = true;
            }
            b';' => {
                if let Some(l) = levels.last_mut() {
                    sticky -= *l;
                    *l = 0;
                }
                prefix = true;
            }
            b'=' | b'|' => right = true,
            b'.' if b.get(i + 1) == Some(&b'.') => {
                right = true;
                i += 1;
            }
            _ if c.is_ascii_alphanumeric() || c == b'_' || c >= 0x80 => {
                let start = i;
                // a number takes its decimal point; a name stops at `.`
                let number = b[start].is_ascii_digit();
                while i < b.len()
                    && (b[i].is_ascii_alphanumeric()
                        || b[i] == b'_'
                        || b[i] >= 0x80
                        || (b[i] == b'.' && number))
                {
                    i += 1;
                }
                let word = &src[start..i];
                if KEYWORDS.contains(&word) {
                    right = true;
                } else {
                    operand = true;
                }
                i -= 1;
            }
            _ if c.is_ascii_whitespace() => {}
            _ => prefix = true,
        }
        if right {
            if let Some(l) = levels.last_mut() {
                *l += 1;
            }
            sticky += 1;
        }
        if operand {
            run = 0;
        } else if prefix || right {
            run += 1;
        }
        let depth = levels.len() - 1 + sticky + run;
        if depth > MAX_DEPTH {
            return Err(syn::Error::new(
                here,
                format!(
                    "the surface expression nests more than {MAX_DEPTH} levels deep \
                     (brackets, unary operators, `let`, closures) near byte {i}"
                ),
            ));
        }
        i += 1;
    }
    Ok(())
}

/// Words syn parses by recursion (or that open a nested parse), counted by
/// [`check_text`].
const KEYWORDS: &[&str] = &[
    "let", "return", "break", "continue", "yield", "become", "box", "move", "async", "await",
    "static", "const", "unsafe", "if", "else", "match", "while", "for", "loop", "in", "as", "do",
    "try", "gen", "raw", "ref", "mut", "dyn", "impl", "fn", "where", "type",
];

/// Parses surface text into a syn expression after [`check_text`].
pub fn parse_syn(src: &str) -> syn::Result<Expr> {
    check_text(src)?;
    syn::parse_str(src)
}

/// Parses `src` (an expression, a block, or a two-argument closure) into `g`,
/// with the coordinates as the symbols `x` and `y`. Text longer than
/// [`MAX_SOURCE_LEN`] or nested deeper than [`MAX_DEPTH`] is an error.
pub fn parse_str(g: &mut Graph, src: &str) -> syn::Result<Id> {
    let e: Expr = parse_syn(src)?;
    parse_expr(g, &e)
}

/// The depth of an expression tree, computed with an explicit stack. Only
/// the constructs [`lower`] descends into are followed; the first level
/// deeper than `limit` is returned as an error at its span.
fn check_tree(e: &Expr, limit: usize) -> syn::Result<()> {
    let mut stack: Vec<(&Expr, usize)> = vec![(e, 1)];
    while let Some((e, d)) = stack.pop() {
        if d > limit {
            return Err(syn::Error::new(
                e.span(),
                format!("the surface expression is nested more than {limit} levels deep"),
            ));
        }
        match e {
            Expr::Paren(p) => stack.push((&p.expr, d + 1)),
            Expr::Group(p) => stack.push((&p.expr, d + 1)),
            Expr::Unary(u) => stack.push((&u.expr, d + 1)),
            Expr::Binary(b) => {
                stack.push((&b.left, d + 1));
                stack.push((&b.right, d + 1));
            }
            Expr::MethodCall(m) => {
                stack.push((&m.receiver, d + 1));
                stack.extend(m.args.iter().map(|a| (a, d + 1)));
            }
            Expr::Closure(c) => stack.push((&c.body, d + 1)),
            Expr::Block(b) => {
                for s in &b.block.stmts {
                    match s {
                        Stmt::Local(l) => {
                            if let Some(init) = &l.init {
                                stack.push((&init.expr, d + 1));
                            }
                        }
                        Stmt::Expr(e, _) => stack.push((e, d + 1)),
                        _ => {}
                    }
                }
            }
            _ => {}
        }
    }
    Ok(())
}

/// Parses a syn expression (see [`parse_str`]). A tree deeper than
/// [`MAX_TREE_DEPTH`] is an error at the offending tokens.
pub fn parse_expr(g: &mut Graph, e: &Expr) -> syn::Result<Id> {
    check_tree(e, MAX_TREE_DEPTH)?;
    let x = g.var("x");
    let y = g.var("y");
    let mut scope = Scope { names: Vec::new() };
    if let Expr::Closure(c) = e {
        if c.inputs.len() != 2 {
            return Err(syn::Error::new(
                c.inputs.span(),
                format!(
                    "the surface closure takes two arguments |x, y|, found {}",
                    c.inputs.len()
                ),
            ));
        }
        for (p, v) in c.inputs.iter().zip([x, y]) {
            let name = pat_name(p)?;
            scope.names.push((name, v, true));
        }
        let h = lower(g, &c.body, &mut scope)?;
        return check_call_depth(g, h, e);
    }
    scope.names.push(("x".into(), x, true));
    scope.names.push(("y".into(), y, true));
    let h = lower(g, e, &mut scope)?;
    check_call_depth(g, h, e)
}

/// Deepest nesting of functions (`sin`, `exp`, `abs`, ...) in a surface's
/// DAG, `let` bindings included. The derivation differentiates the surface
/// twice and eliminates common subexpressions over the result, and that
/// grows steeply with the nesting: 64 nested calls take about a second.
pub const MAX_CALL_DEPTH: usize = 64;

/// Checks the lowered surface against [`MAX_CALL_DEPTH`] (one pass over the
/// DAG, children before parents, no recursion).
fn check_call_depth(g: &Graph, h: Id, e: &Expr) -> syn::Result<Id> {
    let order = g.reachable(&[h]);
    let mut depth: rustc_hash::FxHashMap<Id, usize> =
        rustc_hash::FxHashMap::with_capacity_and_hasher(order.len(), Default::default());
    let mut deepest = 0;
    for id in order {
        let below = g
            .children(id)
            .iter()
            .map(|c| depth.get(c).copied().unwrap_or(0))
            .max()
            .unwrap_or(0);
        let d = below + usize::from(matches!(g.node(id), crate::expr::Node::Call(..)));
        deepest = deepest.max(d);
        depth.insert(id, d);
    }
    if deepest > MAX_CALL_DEPTH {
        return Err(syn::Error::new(
            e.span(),
            format!(
                "the surface nests functions {deepest} deep (sin, exp, ...); the limit is {MAX_CALL_DEPTH}"
            ),
        ));
    }
    Ok(h)
}

struct Scope {
    /// `(name, value, is_coordinate)`, innermost last.
    names: Vec<(String, Id, bool)>,
}

fn pat_name(p: &Pat) -> syn::Result<String> {
    match p {
        Pat::Ident(pi) if pi.subpat.is_none() && pi.by_ref.is_none() => Ok(pi.ident.to_string()),
        Pat::Type(pt) => pat_name(&pt.pat),
        _ => Err(syn::Error::new(p.span(), "expected a plain name here")),
    }
}

fn literal(l: &Lit) -> syn::Result<f64> {
    let v = match l {
        Lit::Float(f) => f.base10_parse::<f64>()?,
        Lit::Int(i) => i.base10_parse::<f64>()?,
        _ => {
            return Err(syn::Error::new(
                l.span(),
                format!("unsupported literal: only numbers are allowed ({SUPPORTED})"),
            ));
        }
    };
    if !v.is_finite() {
        return Err(syn::Error::new(
            l.span(),
            "this constant is not a finite f64",
        ));
    }
    Ok(v)
}

/// A literal, possibly negated: the argument of `powi` and `powf`.
fn const_arg(e: &Expr) -> syn::Result<f64> {
    match e {
        Expr::Lit(l) => literal(&l.lit),
        Expr::Unary(u) if matches!(u.op, UnOp::Neg(_)) => Ok(-const_arg(&u.expr)?),
        Expr::Paren(p) => const_arg(&p.expr),
        Expr::Group(p) => const_arg(&p.expr),
        _ => Err(syn::Error::new(e.span(), "expected a numeric literal here")),
    }
}

fn is_literal_zero(e: &Expr) -> bool {
    const_arg(e).is_ok_and(|v| v == 0.0)
}

fn lower(g: &mut Graph, e: &Expr, scope: &mut Scope) -> syn::Result<Id> {
    match e {
        Expr::Lit(l) => {
            let v = literal(&l.lit)?;
            Ok(g.num(v))
        }
        Expr::Path(p) => {
            let ident = p.path.get_ident().ok_or_else(|| {
                syn::Error::new(
                    p.span(),
                    format!("unsupported path: use x, y or a `let` name ({SUPPORTED})"),
                )
            })?;
            let name = ident.to_string();
            scope
                .names
                .iter()
                .rev()
                .find(|(n, _, _)| *n == name)
                .map(|(_, v, _)| *v)
                .ok_or_else(|| {
                    syn::Error::new(
                        ident.span(),
                        format!("unknown identifier `{name}`: the surface may use x, y and names bound with `let`"),
                    )
                })
        }
        Expr::Paren(p) => lower(g, &p.expr, scope),
        Expr::Group(p) => lower(g, &p.expr, scope),
        Expr::Unary(u) => match u.op {
            UnOp::Neg(_) => {
                let a = lower(g, &u.expr, scope)?;
                Ok(g.neg(a))
            }
            _ => Err(syn::Error::new(
                u.span(),
                format!("unsupported operator ({SUPPORTED})"),
            )),
        },
        Expr::Binary(b) => {
            let l = lower(g, &b.left, scope)?;
            let r = lower(g, &b.right, scope)?;
            match b.op {
                BinOp::Add(_) => Ok(g.add(l, r)),
                BinOp::Sub(_) => Ok(g.sub(l, r)),
                BinOp::Mul(_) => Ok(g.mul(l, r)),
                BinOp::Div(_) => {
                    if is_literal_zero(&b.right) {
                        return Err(syn::Error::new(b.right.span(), "division by zero"));
                    }
                    Ok(g.div(l, r))
                }
                _ => Err(syn::Error::new(
                    b.op.span(),
                    format!("unsupported operator ({SUPPORTED})"),
                )),
            }
        }
        Expr::MethodCall(m) => {
            let recv = lower(g, &m.receiver, scope)?;
            let name = m.method.to_string();
            let nargs = m.args.len();
            let want = |n: usize| -> syn::Result<()> {
                if nargs == n {
                    Ok(())
                } else {
                    Err(syn::Error::new(
                        m.method.span(),
                        format!("`{name}` takes {n} argument(s), found {nargs}"),
                    ))
                }
            };
            let f = match name.as_str() {
                "sin" => Func::Sin,
                "cos" => Func::Cos,
                "tan" => Func::Tan,
                "exp" => Func::Exp,
                "ln" => Func::Ln,
                "abs" => Func::Abs,
                "sqrt" => {
                    want(0)?;
                    return Ok(g.sqrt(recv));
                }
                "powi" => {
                    want(1)?;
                    let a = &m.args[0];
                    let v = const_arg(a)?;
                    if v.fract() != 0.0 || v.abs() > 1e6 {
                        return Err(syn::Error::new(a.span(), "powi takes an integer literal"));
                    }
                    return Ok(g.pow(recv, v));
                }
                "powf" => {
                    want(1)?;
                    let v = const_arg(&m.args[0])?;
                    return Ok(g.pow(recv, v));
                }
                _ => {
                    return Err(syn::Error::new(
                        m.method.span(),
                        format!("unsupported method `{name}` ({SUPPORTED})"),
                    ));
                }
            };
            want(0)?;
            Ok(g.call(f, recv))
        }
        Expr::Block(b) => {
            if let Some(l) = &b.label {
                return Err(syn::Error::new(l.span(), "labels are not supported"));
            }
            let depth = scope.names.len();
            let stmts = &b.block.stmts;
            let Some((last, init)) = stmts.split_last() else {
                return Err(syn::Error::new(
                    b.span(),
                    "empty block: the block must end in an expression",
                ));
            };
            for s in init {
                match s {
                    Stmt::Local(local) => {
                        let name = pat_name(&local.pat)?;
                        if let Some((_, _, true)) = scope.names.iter().find(|(n, _, _)| *n == name)
                        {
                            return Err(syn::Error::new(
                                local.pat.span(),
                                format!("`let {name}` would shadow the coordinate `{name}`"),
                            ));
                        }
                        let Some(init) = &local.init else {
                            return Err(syn::Error::new(local.span(), "`let` needs a value"));
                        };
                        if let Some((else_tok, _)) = &init.diverge {
                            return Err(syn::Error::new(
                                else_tok.span(),
                                "`let ... else` is not supported",
                            ));
                        }
                        let v = lower(g, &init.expr, scope)?;
                        scope.names.push((name, v, false));
                    }
                    other => {
                        return Err(syn::Error::new(
                            other.span(),
                            "only `let` bindings may come before the block's final expression",
                        ));
                    }
                }
            }
            let v = match last {
                Stmt::Expr(e, None) => lower(g, e, scope)?,
                other => {
                    return Err(syn::Error::new(
                        other.span(),
                        "the block must end in an expression (without a trailing `;`)",
                    ));
                }
            };
            scope.names.truncate(depth);
            Ok(v)
        }
        Expr::Closure(c) => Err(syn::Error::new(
            c.span(),
            "a closure is only allowed at the top level",
        )),
        Expr::Call(c) => Err(syn::Error::new(
            c.func.span(),
            format!("function calls are not supported: use methods such as x.sin() ({SUPPORTED})"),
        )),
        other => Err(syn::Error::new(
            other.span(),
            format!("unsupported expression ({SUPPORTED})"),
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn eval(src: &str, x: f64, y: f64) -> f64 {
        let mut g = Graph::new();
        let h = parse_str(&mut g, src).unwrap();
        let mut env = vec![0.0; g.symbol_count()];
        env[g.find_symbol("x").unwrap().0 as usize] = x;
        env[g.find_symbol("y").unwrap().0 as usize] = y;
        g.eval(&[h], &env)[0]
    }

    #[test]
    fn parses_the_language() {
        assert_eq!(eval("x * 2.0 - y / 4.0", 1.0, 2.0), 1.5);
        assert_eq!(eval("-(x.powi(3)) + y.sqrt()", 2.0, 9.0), -5.0);
        assert_eq!(eval("|a, b| { let r = a + b; r * r }", 1.0, 2.0), 9.0);
        assert!(
            (eval("x.sin().abs() + y.exp().ln() + x.powf(0.5)", 4.0, 0.3)
                - (4f64.sin().abs() + 0.3 + 2.0))
                .abs()
                < 1e-14
        );
        let r = 1.25f64.hypot(0.5);
        let want =
            0.0508 - 0.137381 * r + 0.119742 * r * r - 0.038818 * r.powi(3) + 0.004544 * r.powi(4);
        assert!((eval(builtin("bowl").unwrap(), 1.25, 0.5) - want).abs() < 1e-15);
    }

    #[test]
    fn rejects_with_messages() {
        let mut g = Graph::new();
        let cases = [
            ("z + 1.0", "unknown identifier `z`"),
            ("x % 2.0", "unsupported operator"),
            ("x.cbrt()", "unsupported method `cbrt`"),
            ("\"a\"", "unsupported literal"),
            ("|x| x", "two arguments"),
            ("{ let x = 1.0; x }", "shadow"),
            ("1e999 * x", "not a finite"),
            ("x / 0.0", "division by zero"),
            ("x.powi(1.5)", "integer literal"),
            ("f(x)", "function calls"),
            ("x +", "expected"),
        ];
        for (src, want) in cases {
            let e = parse_str(&mut g, src).unwrap_err().to_string();
            assert!(e.contains(want), "{src}: {e}");
        }
    }

    /// Input an adversarial user would type: deep brackets, long runs of
    /// unary operators and of recursively parsed constructs, long chains.
    /// Each is an error naming the limit, or parses, on a 2 MiB thread (the
    /// size of a test thread; the main thread has 8 MiB), never a stack
    /// overflow.
    #[test]
    fn deep_and_long_input_is_an_error_not_a_crash() {
        let n = 2000;
        let cases: Vec<(String, &str)> = vec![
            (
                format!("{}x{}", "(".repeat(n), ")".repeat(n)),
                "levels deep",
            ),
            (format!("{}x", "-".repeat(n)), "levels deep"),
            (format!("{}x", "- ".repeat(n)), "levels deep"),
            (format!("{}x", "!".repeat(n)), "levels deep"),
            (format!("{}x", "&".repeat(n)), "levels deep"),
            (format!("{}x", "*".repeat(n)), "levels deep"),
            (format!("{}x", "return ".repeat(n / 2)), "levels deep"),
            (format!("{}x", "|a| ".repeat(n / 2)), "levels deep"),
            (format!("x{}", " = x".repeat(n / 2)), "levels deep"),
            (format!("x{}", " += x".repeat(n / 2)), "levels deep"),
            (
                format!("{}x{}", "{".repeat(n), "}".repeat(n)),
                "levels deep",
            ),
            (
                format!("{}x{}", "[".repeat(n), "]".repeat(n)),
                "levels deep",
            ),
            (format!("{}x", "x + ".repeat(n / 2)), "levels deep"),
            (format!("x{}", ".sin()".repeat(1000)), "levels deep"),
            (
                format!("x{}", ".sin()".repeat(MAX_CALL_DEPTH + 1)),
                "nests functions",
            ),
            (
                format!(
                    "{{ let a0 = x; {} a{n} }}",
                    (1..=100)
                        .map(|k| format!("let a{k} = a{}.cos();", k - 1))
                        .collect::<String>(),
                    n = 100
                ),
                "nests functions",
            ),
            (format!("{}x", "x * ".repeat(3000)), "bytes long"),
            (format!("{}0", "(-".repeat(n)), "levels deep"),
            ("x".repeat(MAX_SOURCE_LEN + 1), "bytes long"),
        ];
        std::thread::Builder::new()
            .stack_size(2 << 20)
            .spawn(move || {
                for (src, want) in &cases {
                    let mut g = Graph::new();
                    let e = parse_str(&mut g, src).unwrap_err().to_string();
                    assert!(e.contains(want), "{}...: {e}", &src[..40.min(src.len())]);
                }
                // what is allowed is lowered without overflow: the deepest
                // brackets, and a long sum
                let ok = [
                    format!(
                        "{}x{}",
                        "(".repeat(MAX_DEPTH - 1),
                        ")".repeat(MAX_DEPTH - 1)
                    ),
                    format!("{}x", "-".repeat(MAX_DEPTH - 1)),
                    format!("x{}", " + x * y".repeat(MAX_TREE_DEPTH - 2)),
                    format!("x{}", ".sin()".repeat(MAX_CALL_DEPTH)),
                ];
                for src in &ok {
                    let mut g = Graph::new();
                    assert!(parse_str(&mut g, src).is_ok(), "{}", &src[..40]);
                }
            })
            .unwrap()
            .join()
            .unwrap();
    }
}
