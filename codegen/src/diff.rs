//! Symbolic differentiation on the DAG.
//!
//! Derivatives are memoised on `(node, symbol)` inside the [`Graph`], and
//! computed bottom-up over the reachable nodes in id order, so a shared
//! subexpression is differentiated once and nothing recurses deeply.
//! A symbol's declared partials ([`Graph::set_partial`]) make abstract
//! functions work: if `h` has `∂h/∂x = hx` and `hx` has `∂hx/∂x = hxx`, then
//! `d/dx (h·hx) = hx² + h·hxx`.

use crate::expr::{Func, Graph, Id, Node, SymId};

impl Graph {
    /// `∂e/∂s`.
    pub fn diff(&mut self, e: Id, s: SymId) -> Id {
        if let Some(&d) = self.diff_memo.get(&(e, s)) {
            return d;
        }
        // The nodes below `e` not yet differentiated by `s`: a memoised
        // node's descendants are all memoised, so the walk stops there. Its
        // scratch is sized by the walk, not by the graph: a Jacobian calls
        // this once per output and symbol (11,424 times for the 20-link
        // pendulum, on a graph of ~100k nodes), and a `seen` vector over
        // the whole graph per call (`Graph::reachable`) cost more than the
        // differentiation itself.
        let mut todo = Vec::new();
        let mut seen = rustc_hash::FxHashSet::default();
        let mut stack = vec![e];
        while let Some(id) = stack.pop() {
            self.diff_visits += 1;
            if self.diff_memo.contains_key(&(id, s)) || !seen.insert(id) {
                continue;
            }
            todo.push(id);
            match self.node(id) {
                Node::Add(_, t) | Node::Mul(t) => stack.extend(t.iter().map(|(c, _)| *c)),
                Node::Call(_, a) => stack.push(*a),
                _ => {}
            }
        }
        // children have smaller ids than their parents
        todo.sort_unstable();
        for id in todo {
            let d = self.diff_node(id, s);
            self.diff_memo.insert((id, s), d);
        }
        self.diff_memo[&(e, s)]
    }

    fn d(&self, id: Id, s: SymId) -> Id {
        self.diff_memo[&(id, s)]
    }

    fn diff_node(&mut self, id: Id, s: SymId) -> Id {
        match self.node(id).clone() {
            Node::Num(_) => self.num(0.0),
            Node::Sym(t) => {
                if t == s {
                    self.num(1.0)
                } else {
                    match self.symbol_info(t).partials.iter().find(|(w, _)| *w == s) {
                        Some(&(_, d)) => d,
                        None => self.num(0.0),
                    }
                }
            }
            Node::Add(_, terms) => {
                let t: Vec<(Id, f64)> = terms
                    .iter()
                    .map(|(t, c)| (self.d(*t, s), c.get()))
                    .collect();
                self.add_terms(0.0, &t)
            }
            Node::Mul(factors) => {
                // d(Π bᵢ^eᵢ) = Σ eᵢ · bᵢ^(eᵢ-1) · Π_{j≠i} bⱼ^eⱼ · dbᵢ
                let mut terms = Vec::with_capacity(factors.len());
                for (i, (b, e)) in factors.iter().enumerate() {
                    let db = self.d(*b, s);
                    if self.is_num(db, 0.0) {
                        continue;
                    }
                    let mut f: Vec<(Id, f64)> = factors
                        .iter()
                        .enumerate()
                        .map(|(j, (bj, ej))| (*bj, if i == j { ej.get() - 1.0 } else { ej.get() }))
                        .collect();
                    f.push((db, 1.0));
                    let p = self.mul_factors(&f);
                    terms.push((p, e.get()));
                }
                self.add_terms(0.0, &terms)
            }
            Node::Call(f, a) => {
                let da = self.d(a, s);
                if self.is_num(da, 0.0) {
                    return da;
                }
                let outer = self.outer_derivative(f, a, id);
                self.mul(outer, da)
            }
        }
    }

    /// `f′(a)` for the node `id = f(a)`.
    fn outer_derivative(&mut self, f: Func, a: Id, id: Id) -> Id {
        match f {
            Func::Sin => self.cos(a),
            Func::Cos => {
                let si = self.sin(a);
                self.neg(si)
            }
            Func::Tan => {
                let t = self.tan(a);
                let t2 = self.pow(t, 2.0);
                self.add_terms(1.0, &[(t2, 1.0)])
            }
            Func::Exp => id,
            Func::Ln => self.pow(a, -1.0),
            Func::Abs => self.div(a, id),
            Func::Atan => {
                let a2 = self.pow(a, 2.0);
                let one_a2 = self.add_terms(1.0, &[(a2, 1.0)]);
                self.pow(one_a2, -1.0)
            }
        }
    }

    /// Total time derivative `de/dt = Σ ∂e/∂sᵢ · ṡᵢ` given the rates of the
    /// symbols that vary in time (coordinates and speeds).
    ///
    /// Computed forward, node by node in id order: each shared subexpression
    /// gets one derivative node (`ḣx = hxx·q̇1 + hxy·q̇2`, say) that its
    /// parents use, instead of one partial derivative per symbol summed at
    /// the top. The result is the same function.
    pub fn time_derivative(&mut self, e: Id, rates: &[(SymId, Id)]) -> Id {
        // Memoised across calls for the same rates (the components of a
        // frame's vectors share most of their nodes): recomputing a node's
        // derivative would find every node it builds already there and
        // return the same id, so the memo changes no node and no id.
        if self.time_rates != rates {
            self.time_memo.clear();
            self.time_rates = rates.to_vec();
        }
        if let Some(&r) = self.time_memo.get(&e) {
            return r;
        }
        // the nodes below `e` not yet differentiated (a memoised node's
        // descendants are all memoised), children first
        let mut order = Vec::new();
        let mut seen = rustc_hash::FxHashSet::default();
        let mut stack = vec![e];
        while let Some(id) = stack.pop() {
            if self.time_memo.contains_key(&id) || !seen.insert(id) {
                continue;
            }
            order.push(id);
            match self.node(id) {
                Node::Add(_, t) | Node::Mul(t) => stack.extend(t.iter().map(|(c, _)| *c)),
                Node::Call(_, a) => stack.push(*a),
                _ => {}
            }
        }
        order.sort_unstable();
        let zero = self.num(0.0);
        for id in order {
            let r = match self.node(id).clone() {
                Node::Num(_) => zero,
                Node::Sym(_) => {
                    let mut terms = Vec::new();
                    for &(s, rate) in rates {
                        let p = self.diff(id, s);
                        if !self.is_num(p, 0.0) {
                            terms.push((self.mul(p, rate), 1.0));
                        }
                    }
                    self.add_terms(0.0, &terms)
                }
                Node::Add(_, terms) => {
                    let t: Vec<(Id, f64)> = terms
                        .iter()
                        .map(|(t, c)| (self.time_memo[t], c.get()))
                        .collect();
                    self.add_terms(0.0, &t)
                }
                Node::Mul(factors) => {
                    let mut terms = Vec::with_capacity(factors.len());
                    for (i, (b, e)) in factors.iter().enumerate() {
                        let db = self.time_memo[b];
                        if self.is_num(db, 0.0) {
                            continue;
                        }
                        let mut f: Vec<(Id, f64)> = factors
                            .iter()
                            .enumerate()
                            .map(|(j, (bj, ej))| {
                                (*bj, if i == j { ej.get() - 1.0 } else { ej.get() })
                            })
                            .collect();
                        f.push((db, 1.0));
                        let p = self.mul_factors(&f);
                        terms.push((p, e.get()));
                    }
                    self.add_terms(0.0, &terms)
                }
                Node::Call(f, a) => {
                    let da = self.time_memo[&a];
                    if self.is_num(da, 0.0) {
                        zero
                    } else {
                        let outer = self.outer_derivative(f, a, id);
                        self.mul(outer, da)
                    }
                }
            };
            self.time_memo.insert(id, r);
        }
        self.time_memo[&e]
    }
}

#[cfg(test)]
mod tests {
    use crate::expr::Graph;

    #[test]
    fn product_rule_and_chain() {
        let mut g = Graph::new();
        let xs = g.symbol("x");
        let x = g.sym(xs);
        let s = g.sin(x);
        let e = g.mul(x, s);
        let d = g.diff(e, xs);
        let c = g.cos(x);
        let xc = g.mul(x, c);
        let want = g.add(s, xc);
        assert_eq!(d, want);
    }

    #[test]
    fn abstract_partials() {
        let mut g = Graph::new();
        let xs = g.symbol("x");
        let h = g.symbol("h");
        let hx = g.var("hx");
        g.set_partial(h, xs, hx);
        let he = g.sym(h);
        let e = g.pow(he, 2.0);
        let d = g.diff(e, xs);
        let want = {
            let p = g.mul(he, hx);
            g.scale(2.0, p)
        };
        assert_eq!(d, want);
    }
}
