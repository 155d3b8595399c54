//! Order conditions of explicit Runge-Kutta methods, checked numerically
//! (Butcher): weights `w` have order `p` when `sum_i w_i Φ_i(t) = 1/γ(t)`
//! for every rooted tree `t` with at most `p` vertices, and a continuous
//! extension `w(θ)` has order `q` when `sum_i w_i(θ) Φ_i(t) = θ^|t|/γ(t)`
//! for `|t| <= q`. The trees are generated as plane trees (children in
//! order), which repeats some conditions and misses none.

use super::{Row, Tableau};

/// A plane rooted tree: its subtrees, in order.
#[derive(Clone)]
struct Tree(Vec<Tree>);

impl Tree {
    /// Number of vertices, |t|.
    fn order(&self) -> usize {
        1 + self.0.iter().map(Tree::order).sum::<usize>()
    }

    /// The density γ(t) = |t| prod γ(children).
    fn gamma(&self) -> f64 {
        self.order() as f64 * self.0.iter().map(Tree::gamma).product::<f64>()
    }

    /// Φ_i(t) for every stage i: the product over the children `u` of
    /// `sum_j a_ij Φ_j(u)` (1 for the single vertex).
    fn phi(&self, a: &[Vec<f64>]) -> Vec<f64> {
        let s = a.len();
        let mut g = vec![1.0; s];
        for u in &self.0 {
            let gu = u.phi(a);
            for (i, gi) in g.iter_mut().enumerate() {
                *gi *= (0..s).map(|j| a[i][j] * gu[j]).sum::<f64>();
            }
        }
        g
    }
}

/// All plane trees with `n >= 1` vertices.
fn trees(n: usize) -> Vec<Tree> {
    forests(n - 1).into_iter().map(Tree).collect()
}

/// All ordered forests with `n` vertices.
fn forests(n: usize) -> Vec<Vec<Tree>> {
    if n == 0 {
        return vec![Vec::new()];
    }
    let mut out = Vec::new();
    for first in 1..=n {
        let rests = forests(n - first);
        for t in trees(first) {
            for rest in &rests {
                let mut f = vec![t.clone()];
                f.extend(rest.iter().cloned());
                out.push(f);
            }
        }
    }
    out
}

/// A sparse row as a dense vector of `s` entries.
pub(super) fn dense_row(row: Row, s: usize) -> Vec<f64> {
    let mut v = vec![0.0; s];
    for &(j, a) in row {
        v[j] = a;
    }
    v
}

/// The `s x s` matrix a_ij of the first `s` stages of `tab`; a stage past
/// `tab.a` is f(t + h, x_new), whose row is `b` (RK4's and DOPRI5's
/// `f_end`).
pub(super) fn matrix(tab: &Tableau, s: usize) -> Vec<Vec<f64>> {
    (0..s)
        .map(|i| dense_row(tab.a.get(i).copied().unwrap_or(tab.b), s))
        .collect()
}

/// The largest |c_i - sum_j a_ij| over the stages of `tab.a`.
pub(super) fn row_sum_defect(tab: &Tableau) -> f64 {
    let s = tab.a.len();
    let a = matrix(tab, s);
    (0..s)
        .map(|i| (tab.c[i] - a[i].iter().sum::<f64>()).abs())
        .fold(0.0, f64::max)
}

/// The largest defect `|sum_i w_i Φ_i(t) - θ^|t|/γ(t)|` over the trees of
/// exactly `p` vertices (θ = 1: the plain order conditions).
pub(super) fn defect(a: &[Vec<f64>], w: &[f64], p: usize, theta: f64) -> f64 {
    let p_i32 = i32::try_from(p).unwrap();
    trees(p)
        .iter()
        .map(|t| {
            let phi = t.phi(a);
            let lhs: f64 = w.iter().zip(&phi).map(|(wi, fi)| wi * fi).sum();
            (lhs - theta.powi(p_i32) / t.gamma()).abs()
        })
        .fold(0.0, f64::max)
}

/// The order of the weights `w`: the largest `p <= p_max` such that every
/// condition up to `p` holds to `tol`.
pub(super) fn order_of(a: &[Vec<f64>], w: &[f64], p_max: usize, theta: f64, tol: f64) -> usize {
    (1..=p_max)
        .take_while(|&p| defect(a, w, p, theta) <= tol)
        .last()
        .unwrap_or(0)
}

/// The weights `w(θ)` (times h) of the dense output of `tab` at θ, in the
/// form of `Dense::eval`: `c1 = b`, `c2 = e_0 - b`, `c3 = b - e_f - c2`
/// (`e_f` the unit weight of `f_end`), then the rows `d` (c4, c5, ...).
pub(super) fn dense_weights(tab: &Tableau, d: &[Row], s: usize, theta: f64) -> Vec<f64> {
    let b = dense_row(tab.b, s);
    let mut e0 = vec![0.0; s];
    e0[0] = 1.0;
    let mut ef = vec![0.0; s];
    ef[tab.f_end] = 1.0;
    let c2: Vec<f64> = (0..s).map(|j| e0[j] - b[j]).collect();
    let c3: Vec<f64> = (0..s).map(|j| b[j] - ef[j] - c2[j]).collect();
    let mut c = vec![vec![0.0; s], b, c2, c3];
    c.extend(d.iter().map(|r| dense_row(r, s)));
    let n = c.len();
    let th1 = 1.0 - theta;
    let mut r = c[n - 1].clone();
    for j in (0..n - 1).rev() {
        let w = if j % 2 == 0 { theta } else { th1 };
        r = (0..s).map(|i| c[j][i] + w * r[i]).collect();
    }
    r
}
