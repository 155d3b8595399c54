//! The Jacobian of a model's ODE, `∂ẋ/∂w` for any list `w` of its tape
//! inputs (the state for the variational equations and the system matrix
//! `A`, the inputs for `B`), by symbolic differentiation.
//!
//! `ẋ = (q̇, u̇)` with `q̇ = k(q, u)` explicit and `u̇ = M⁻¹ f` implicit, so
//! the derivative of the accelerations is never an expression to
//! differentiate: from `M u̇ = f`,
//!
//! ```text
//! ∂u̇/∂wⱼ = M⁻¹ (∂f/∂wⱼ − ∂M/∂wⱼ · u̇)
//! ```
//!
//! The symbolic part is `∂k/∂w`, `∂M/∂w` (its packed upper triangle) and
//! `∂f/∂w`, lowered with the dynamics onto one tape so they share their
//! subexpressions ([`JacobianTape`]); the numeric part, [`assemble`], solves
//! `M u̇ = f` and the `n_w` right-hand sides with one factorisation. The
//! emitter ([`crate::emit`]) prints the same tape and the same assembly as
//! a `jacobian` function beside `xdot`.

use crate::expr::{Graph, Id, SymId};
use crate::model::{EvalError, Model};
use crate::tape::{Tape, TapeError};

/// The outputs of a Jacobian tape, in order: the dynamics (q̇, the mass
/// matrix's packed upper triangle, f), then `∂q̇/∂w` (`nq × nw`, row-major),
/// `∂M⁺/∂w` (`nm × nw`, the packed upper triangle's entries by row) and
/// `∂f/∂w` (`nu × nw`). `g` must be (a clone of) the model's graph; it gains
/// the derivative nodes.
pub fn jacobian_exprs(g: &mut Graph, model: &Model, wrt: &[SymId]) -> Vec<Id> {
    let dynamics = model.dynamics();
    let mut out = dynamics.clone();
    for &e in &dynamics {
        for &w in wrt {
            out.push(g.diff(e, w));
        }
    }
    out
}

/// The sizes a Jacobian tape's outputs are laid out by.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Layout {
    /// Number of coordinates.
    pub nq: usize,
    /// Number of independent speeds.
    pub nu: usize,
    /// Number of symbols differentiated by.
    pub nw: usize,
}

impl Layout {
    /// Entries of the packed upper triangle of the mass matrix.
    pub fn nm(&self) -> usize {
        self.nu * (self.nu + 1) / 2
    }
    /// Length of the dynamics block.
    pub fn n_dynamics(&self) -> usize {
        self.nq + self.nm() + self.nu
    }
    /// Total number of tape outputs.
    pub fn len(&self) -> usize {
        self.n_dynamics() * (1 + self.nw)
    }
    /// True when there is nothing to evaluate.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// From the evaluated outputs `d` of a Jacobian tape with layout `l`,
/// writes `ẋ` (`nq + nu` values) into `xdot` and `∂ẋ/∂w` (`(nq + nu) × nw`,
/// row-major) into `jac`; `work` is scratch. False when the mass matrix is
/// not positive definite (or not finite).
pub fn assemble(
    l: Layout,
    d: &[f64],
    xdot: &mut [f64],
    jac: &mut [f64],
    work: &mut Vec<f64>,
) -> bool {
    let (nq, nu, nw, nm) = (l.nq, l.nu, l.nw, l.nm());
    let nd = l.n_dynamics();
    let deriv = |row: usize, j: usize| d[nd + row * nw + j];
    xdot[..nq].copy_from_slice(&d[..nq]);
    work.clear();
    work.extend_from_slice(&d[nq..nq + nm]);
    xdot[nq..nq + nu].copy_from_slice(&d[nq + nm..nd]);
    if !crate::linalg::cholesky_solve_in_place(nu, work, &mut xdot[nq..nq + nu]) {
        return false;
    }
    for r in 0..nq {
        for j in 0..nw {
            jac[r * nw + j] = deriv(r, j);
        }
    }
    // right-hand sides ∂f/∂wⱼ − ∂M/∂wⱼ · u̇, column by column
    let ud = &xdot[nq..nq + nu];
    let mut rhs = vec![0.0; nu];
    for j in 0..nw {
        for (r, v) in rhs.iter_mut().enumerate() {
            let mut s = deriv(nq + nm + r, j);
            for (c, &u) in ud.iter().enumerate() {
                let (a, b) = (r.min(c), r.max(c));
                let k = crate::linalg::upper_index(nu, a, b);
                s -= deriv(nq + k, j) * u;
            }
            *v = s;
        }
        // the factor in `work` is reused: forward and back substitution only
        crate::linalg::cholesky_substitute(nu, work, &mut rhs);
        for r in 0..nu {
            jac[(nq + r) * nw + j] = rhs[r];
        }
    }
    true
}

/// A model's Jacobian with respect to some of its tape inputs, on a tape.
#[derive(Clone, Debug)]
pub struct JacobianTape {
    /// Output sizes.
    pub layout: Layout,
    /// State length.
    pub n_state: usize,
    /// Number of parameters.
    pub n_params: usize,
    /// Number of inputs.
    pub n_inputs: usize,
    /// The dynamics and their derivatives, laid out as [`jacobian_exprs`].
    pub tape: Tape,
}

impl JacobianTape {
    /// `∂ẋ/∂w` for the symbols `wrt` (each a state, parameter or input of
    /// `model`).
    pub fn new(model: &Model, wrt: &[SymId]) -> Result<JacobianTape, TapeError> {
        let mut g = model.graph.clone();
        let outs = jacobian_exprs(&mut g, model, wrt);
        let tape = Tape::build(&g, &model.tape_inputs(), &outs)?;
        Ok(JacobianTape {
            layout: Layout {
                nq: model.n_coordinates,
                nu: model.n_speeds(),
                nw: wrt.len(),
            },
            n_state: model.n_state(),
            n_params: model.params.len(),
            n_inputs: model.inputs.len(),
            tape,
        })
    }

    /// `∂ẋ/∂x`, the Jacobian of the state derivative.
    pub fn state(model: &Model) -> Result<JacobianTape, TapeError> {
        JacobianTape::new(model, &model.state)
    }

    /// [`JacobianTape::state`], or `None` without lowering when the
    /// derivatives' DAG ([`crate::tape::dag_size`]) exceeds `max_dag`: the
    /// lowering is the expensive part, and a DAG that large lowers to more
    /// operations than anyone emits (the top on 200 nested `sin`: a DAG of
    /// 4.3 million, 5.8 s to lower to 48,575 operations).
    pub fn state_within(model: &Model, max_dag: usize) -> Result<Option<JacobianTape>, TapeError> {
        let mut g = model.graph.clone();
        // as `jacobian_exprs`, stopping as soon as the derivatives alone
        // have made more new nodes than the bound (their DAG is larger)
        let base = g.len();
        let dynamics = model.dynamics();
        let mut outs = dynamics.clone();
        for &e in &dynamics {
            for &w in &model.state {
                outs.push(g.diff(e, w));
            }
            if g.len() - base > max_dag {
                return Ok(None);
            }
        }
        if crate::tape::dag_size(&g, &outs) > max_dag {
            return Ok(None);
        }
        let tape = Tape::build(&g, &model.tape_inputs(), &outs)?;
        Ok(Some(JacobianTape {
            layout: Layout {
                nq: model.n_coordinates,
                nu: model.n_speeds(),
                nw: model.state.len(),
            },
            n_state: model.n_state(),
            n_params: model.params.len(),
            n_inputs: model.inputs.len(),
            tape,
        }))
    }

    /// `(ẋ, ∂ẋ/∂w)` at `(x, p, inp)`; the Jacobian is row-major,
    /// `n_state × nw`.
    pub fn eval(
        &self,
        x: &[f64],
        p: &[f64],
        inp: &[f64],
    ) -> Result<(Vec<f64>, Vec<f64>), EvalError> {
        let packed =
            crate::model::pack_inputs([self.n_state, self.n_params, self.n_inputs], x, p, inp)?;
        let d = self.tape.eval(&packed);
        let mut xdot = vec![0.0; self.n_state];
        let mut jac = vec![0.0; self.n_state * self.layout.nw];
        if !assemble(self.layout, &d, &mut xdot, &mut jac, &mut Vec::new()) {
            return Err(EvalError::MassMatrix);
        }
        Ok((xdot, jac))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::systems;

    /// Central differences of the tape's ẋ, step h·(1 + |xⱼ|).
    fn central(model: &Model, x: &[f64], h: f64) -> Vec<f64> {
        let t = model.tapes().unwrap();
        let (p, inp) = (model.defaults(), model.input_defaults());
        let n = x.len();
        let mut jac = vec![0.0; n * n];
        for j in 0..n {
            let hj = h * (1.0 + x[j].abs());
            let mut xp = x.to_vec();
            let mut xm = x.to_vec();
            xp[j] += hj;
            xm[j] -= hj;
            let fp = t.xdot(&xp, &p, &inp).unwrap();
            let fm = t.xdot(&xm, &p, &inp).unwrap();
            for i in 0..n {
                jac[i * n + j] = (fp[i] - fm[i]) / (2.0 * hj);
            }
        }
        jac
    }

    fn check(model: &Model, x: &[f64]) {
        let jt = JacobianTape::state(model).unwrap();
        let (p, inp) = (model.defaults(), model.input_defaults());
        let (xdot, jac) = jt.eval(x, &p, &inp).unwrap();
        let want = model.tapes().unwrap().xdot(x, &p, &inp).unwrap();
        for (a, b) in xdot.iter().zip(&want) {
            assert!((a - b).abs() <= 1e-12 * (1.0 + b.abs()), "{a} vs {b}");
        }
        let fd = central(model, x, 1e-6);
        let scale = fd.iter().fold(1.0f64, |m, v| m.max(v.abs()));
        for (k, (a, b)) in jac.iter().zip(&fd).enumerate() {
            assert!(
                (a - b).abs() <= 1e-6 * scale,
                "{}: entry ({}, {}): exact {a}, central differences {b}",
                model.name,
                k / x.len(),
                k % x.len()
            );
        }
    }

    #[test]
    fn pendulum_jacobian_matches_central_differences() {
        let m = systems::pendulum(3).unwrap();
        check(&m, &[0.1, 0.4, -0.7, 1.1, 0.3, -0.2, 0.5, 0.9]);
    }

    #[test]
    fn rolling_disk_jacobian_matches_central_differences() {
        let m = systems::rolling_disk().unwrap();
        check(&m, &[0.3, 0.2, 0.5, 0.1, -0.4, 0.7, -0.3, 8.0]);
    }

    /// The paper's top on its bowl (eq. 46), away from the bowl's apex
    /// where h is not differentiable, tilted and spinning.
    fn top_on_the_bowl() -> Model {
        let mut top = crate::top::TopDerivation::derive().unwrap();
        let src = crate::surface::builtin("bowl").unwrap();
        let h = crate::surface::parse_str(&mut top.graph, src).unwrap();
        let out = top.bind_surface(h);
        top.into_model("top", &out).unwrap()
    }

    #[test]
    fn top_jacobian_on_the_bowl_matches_central_differences() {
        let m = top_on_the_bowl();
        check(&m, &[1.2, -0.8, 0.15, 0.4, 0.3, 0.7, -1.1, 150.0]);
    }

    #[test]
    fn inputs_as_columns() {
        // ∂ẋ/∂F of the pendulum: the force only enters f, so ∂u̇/∂F = M⁻¹ e₀
        let m = systems::pendulum(1).unwrap();
        let f = m.inputs[0].sym;
        let jt = JacobianTape::new(&m, &[f]).unwrap();
        let x = [0.0, 0.3, 0.0, 0.0];
        let (_, b) = jt.eval(&x, &m.defaults(), &[0.0]).unwrap();
        let t = m.tapes().unwrap();
        let a = t.xdot(&x, &m.defaults(), &[1.0]).unwrap();
        let z = t.xdot(&x, &m.defaults(), &[0.0]).unwrap();
        for i in 0..4 {
            assert!(
                (b[i] - (a[i] - z[i])).abs() < 1e-12,
                "{i}: {} vs {}",
                b[i],
                a[i] - z[i]
            );
        }
    }

    #[test]
    fn bad_lengths_are_errors() {
        let m = systems::pendulum(1).unwrap();
        let jt = JacobianTape::state(&m).unwrap();
        assert!(matches!(
            jt.eval(&[0.0; 3], &m.defaults(), &[0.0]),
            Err(EvalError::Length { .. })
        ));
    }
}
