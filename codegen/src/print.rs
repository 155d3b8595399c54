//! Printing expressions as readable text and as LaTeX.
//!
//! The printers expand the DAG into a tree (shared nodes are printed at each
//! use), so they are meant for the small coefficients of a linearization or
//! for debugging, not for whole equations of motion; the emitter is what
//! prints those, with temporaries.

use crate::expr::{Func, Graph, Id, Node};

/// Formats a coefficient: integers without a fraction, others with the
/// shortest representation that round-trips.
fn number(v: f64) -> String {
    if v.fract() == 0.0 && v.abs() < 1e15 {
        format!("{}", v as i64)
    } else {
        format!("{v}")
    }
}

#[derive(Clone, Copy, PartialEq)]
enum Style {
    Text,
    Latex,
}

fn sym_latex(name: &str) -> String {
    // I1 -> I_{1}, r2 -> r_{2}, hxx -> h_{xx}, q3 -> q_{3}, u5 -> u_{5}, w -> \omega
    match name {
        "w" | "omega" => return "\\omega".into(),
        "tau" => return "\\tau".into(),
        "nu" => return "\\nu".into(),
        _ => {}
    }
    if let Some(rest) = name.strip_prefix('h')
        && !rest.is_empty()
        && rest.chars().all(|c| c == 'x' || c == 'y')
    {
        return format!("h_{{{rest}}}");
    }
    let split = name.find(|c: char| c.is_ascii_digit());
    match split {
        Some(i) if i > 0 => format!("{}_{{{}}}", &name[..i], &name[i..]),
        _ => name.to_string(),
    }
}

impl Graph {
    /// Plain-text infix form, e.g. `g*m*r2/(I1 + m*r2^2)`.
    pub fn to_text(&self, id: Id) -> String {
        self.fmt(id, Style::Text, 0)
    }

    /// LaTeX form.
    pub fn to_latex(&self, id: Id) -> String {
        self.fmt(id, Style::Latex, 0)
    }

    /// `prec`: 0 = sum context, 1 = product context, 2 = power base.
    fn fmt(&self, id: Id, st: Style, prec: u8) -> String {
        let s = match self.node(id) {
            Node::Num(n) => {
                let v = n.get();
                let t = number(v);
                if v < 0.0 && prec > 0 {
                    return format!("({t})");
                }
                t
            }
            Node::Sym(s) => {
                let n = self.symbol_name(*s);
                return if st == Style::Latex {
                    sym_latex(n)
                } else {
                    n.to_string()
                };
            }
            Node::Call(f, a) => {
                let inner = self.fmt(*a, st, 0);
                return match (st, f) {
                    (Style::Latex, Func::Abs) => format!("\\left|{inner}\\right|"),
                    (Style::Latex, Func::Ln) => format!("\\ln\\left({inner}\\right)"),
                    (Style::Latex, Func::Exp) => format!("e^{{{inner}}}"),
                    (Style::Latex, Func::Atan) => format!("\\arctan\\left({inner}\\right)"),
                    (Style::Latex, f) => format!("\\{}\\left({inner}\\right)", f.name()),
                    (Style::Text, f) => format!("{}({inner})", f.name()),
                };
            }
            Node::Add(c0, terms) => {
                let mut out = String::new();
                for (i, (t, c)) in terms.iter().enumerate() {
                    let c = c.get();
                    let body = self.fmt(*t, st, 1);
                    let mag = c.abs();
                    let term = if mag == 1.0 {
                        body
                    } else if st == Style::Latex {
                        format!("{} {body}", number(mag))
                    } else {
                        format!("{}*{body}", number(mag))
                    };
                    if i == 0 {
                        if c < 0.0 {
                            out.push('-');
                        }
                    } else {
                        out.push_str(if c < 0.0 { " - " } else { " + " });
                    }
                    out.push_str(&term);
                }
                let k = c0.get();
                if k != 0.0 {
                    out.push_str(if k < 0.0 { " - " } else { " + " });
                    out.push_str(&number(k.abs()));
                }
                if prec > 0 && (terms.len() > 1 || k != 0.0 || terms[0].1.get() < 0.0) {
                    return if st == Style::Latex {
                        format!("\\left({out}\\right)")
                    } else {
                        format!("({out})")
                    };
                }
                return out;
            }
            Node::Mul(factors) => {
                let mut num = Vec::new();
                let mut den = Vec::new();
                for (b, e) in factors.iter() {
                    let e = e.get();
                    let (list, e) = if e > 0.0 {
                        (&mut num, e)
                    } else {
                        (&mut den, -e)
                    };
                    let base = self.fmt(*b, st, 2);
                    let p = if e == 1.0 {
                        base
                    } else if e == 0.5 {
                        let inner = self.fmt(*b, st, 0);
                        if st == Style::Latex {
                            format!("\\sqrt{{{inner}}}")
                        } else {
                            format!("sqrt({inner})")
                        }
                    } else if st == Style::Latex {
                        format!("{base}^{{{}}}", number(e))
                    } else {
                        format!("{base}^{}", number(e))
                    };
                    list.push(p);
                }
                let sep = if st == Style::Latex { " " } else { "*" };
                let n = if num.is_empty() {
                    "1".to_string()
                } else {
                    num.join(sep)
                };
                if den.is_empty() {
                    n
                } else if st == Style::Latex {
                    format!("\\frac{{{n}}}{{{}}}", den.join(" "))
                } else if den.len() == 1 {
                    format!("{n}/{}", den[0])
                } else {
                    format!("{n}/({})", den.join("*"))
                }
            }
        };
        if prec == 2 && matches!(self.node(id), Node::Mul(_)) {
            return if st == Style::Latex {
                format!("\\left({s}\\right)")
            } else {
                format!("({s})")
            };
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use crate::expr::Graph;

    #[test]
    fn prints_readably() {
        let mut g = Graph::new();
        let m = g.var("m");
        let r2 = g.var("r2");
        let i1 = g.var("I1");
        let gr = g.var("g");
        let r22 = g.pow(r2, 2.0);
        let mr = g.mul(m, r22);
        let den = g.add(i1, mr);
        let num = g.product(&[gr, m, r2]);
        let k = g.div(num, den);
        assert_eq!(g.to_text(k), "m*r2*g/(I1 + m*r2^2)");
        assert_eq!(
            g.to_latex(k),
            "\\frac{m r_{2} g}{\\left(I_{1} + m r_{2}^{2}\\right)}"
        );
        let neg = g.neg(k);
        assert_eq!(g.to_text(neg), "-m*r2*g/(I1 + m*r2^2)");
    }
}
