//! Orientation statements beyond `SIMPROT`: a frame oriented by its
//! direction cosine matrix (`N_A = [...]`, as SymPy's translation reads
//! it: `A.orient(N, 'DCM', ...)`) and by Euler parameters
//! (`EULERPARAMETERS(N, B, E0, E1, E2, E3, W1, W2, W3)`), both on the
//! generic [`Frames::orient_matrix`] and [`Frames::orient_quaternion`].

use super::error::{ErrorKind, Span};
use super::eval::{R, Session};
use super::parser::{Expr, ExprKind, Name};
use crate::expr::{Id, SymId};
use crate::frame::quaternion_kinematics;

impl Session<'_> {
    /// Checks that child `ck` may be oriented from `pk` now and returns
    /// the parent's frame.
    fn new_orientation(&self, pk: &str, pn: Span, ch: &Name, at: Span) -> R<crate::frame::FrameId> {
        self.mechanics_change("an orientation", at)?;
        let pid = self.frame_id(pk, pn)?;
        if self.frame_ids.len() >= super::eval::MAX_FRAMES {
            return Err(self.err(
                ErrorKind::Limit,
                format!(
                    "more than {} frames (the Newtonian frame included)",
                    super::eval::MAX_FRAMES
                ),
                at,
            ));
        }
        if self.frame_ids.contains_key(&ch.key()) {
            return Err(self.err(
                ErrorKind::Unsupported,
                format!(
                    "`{}` is already oriented (a frame is oriented once, from its parent)",
                    ch.text
                ),
                ch.span,
            ));
        }
        Ok(pid)
    }

    /// Records frame `ck` oriented from `pk` and brings the angular
    /// velocities up to date.
    fn oriented(&mut self, ck: String, pk: String, fid: crate::frame::FrameId, at: Span) -> R<()> {
        self.frame_ids.insert(ck.clone(), fid);
        self.simprot_parent.insert(ck, pk);
        self.sync_omegas(at)?;
        Ok(())
    }

    /// `P_C = [3×3]`: frame `C` oriented from `P` by the direction cosines
    /// `P_C[i, j]` = pᵢ·cⱼ. Its angular velocity on its own basis is read
    /// off `Cᵀ Ċ` (the time derivative through the kinematic equations, as
    /// for `SIMPROT`'s rate), unless the file defines `W_C_P>` itself.
    pub(super) fn orient_by_dcm(&mut self, pn: &Name, ch: &Name, e: &Expr, at: Span) -> R<()> {
        let pk = pn.key();
        let pid = self.new_orientation(&pk, pn.span, ch, at)?;
        let (rows, cols, data) = match self.value(e)? {
            super::eval::Value::Matrix { rows, cols, data } => (rows, cols, data),
            _ => (0, 0, Vec::new()),
        };
        if (rows, cols) != (3, 3) {
            return Err(self.err(
                ErrorKind::Semantic,
                format!(
                    "a direction cosine matrix is 3×3 (`{}_{} = [c11, c12, c13; c21, c22, c23; c31, c32, c33]`), got {}",
                    pn.text,
                    ch.text,
                    if rows == 0 {
                        "no matrix".to_string()
                    } else {
                        format!("{rows}×{cols}")
                    }
                ),
                e.span,
            ));
        }
        let c: [[Id; 3]; 3] = [0, 1, 2].map(|i| [0, 1, 2].map(|j| data[3 * i + j]));
        if let Some(why) = not_a_rotation(&self.graph, &data) {
            return Err(self.err(
                ErrorKind::Semantic,
                format!("`{}_{}` is not a rotation matrix ({why})", pn.text, ch.text),
                e.span,
            ));
        }
        let cd: [[Id; 3]; 3] = c.map(|row| row.map(|x| self.graph.time_derivative(x, &self.rates)));
        // Ω = Cᵀ Ċ = [[0, −w3, w2], [w3, 0, −w1], [−w2, w1, 0]]
        let mut omega = |i: usize, j: usize| {
            let p: Vec<Id> = (0..3).map(|k| self.graph.mul(c[k][i], cd[k][j])).collect();
            self.graph.sum(&p)
        };
        let w = [omega(2, 1), omega(0, 2), omega(1, 0)];
        let ck = ch.key();
        let name = ck.to_ascii_lowercase();
        let Some(fr) = self.frames.as_mut() else {
            return Err(self.err(ErrorKind::Semantic, "no Newtonian frame", at));
        };
        let fid = fr.orient_matrix(&mut self.graph, &name, pid, c, w);
        self.oriented(ck, pk, fid, at)
    }

    /// `EULERPARAMETERS(N, B, E0, E1, E2, E3, W1, W2, W3)`: frame `B`
    /// oriented from `N` by the Euler parameters `E0` (scalar part) to `E3`,
    /// turning with `W_B_N> = W1*B1> + W2*B2> + W3*B3>`; the kinematic
    /// equations `E0' = ...` to `E3' = ...` (ė = ½ E(e) ω) are set, and the
    /// unit norm is the model's invariant (its configuration residual). The
    /// E's and W's are motion variables.
    pub(super) fn euler_parameters(&mut self, f: &Name, args: &[Expr]) -> R<()> {
        let at = f.span;
        if args.len() != 9 {
            return Err(self.err(
                ErrorKind::Arity,
                format!(
                    "EULERPARAMETERS takes 9 arguments (N, B, E0, E1, E2, E3, W1, W2, W3: the parent frame, the frame, four Euler parameters and three angular speeds on B), got {}",
                    args.len()
                ),
                at,
            ));
        }
        let name_arg = |s: &Self, i: usize| -> R<Name> {
            match &args[i].kind {
                ExprKind::Name(n, 0) => Ok(n.clone()),
                _ => Err(s.err(ErrorKind::Semantic, "expected a name", args[i].span)),
            }
        };
        let (pn, ch) = (name_arg(self, 0)?, name_arg(self, 1)?);
        let (pk, ck) = (self.frame_key(&pn)?, self.frame_key(&ch)?);
        let pid = self.new_orientation(&pk, pn.span, &ch, at)?;
        let mut syms: Vec<(String, SymId, Span)> = Vec::with_capacity(7);
        for (i, a) in args.iter().enumerate().skip(2) {
            let n = name_arg(self, i)?;
            let Some(s) = self.motion_symbol(&n) else {
                return Err(self.err(
                    ErrorKind::Semantic,
                    format!(
                        "`{}` must be a motion variable (declare it in MOTIONVARIABLES)",
                        n.text
                    ),
                    a.span,
                ));
            };
            if syms.iter().any(|(k, _, _)| *k == n.key()) {
                return Err(self.err(
                    ErrorKind::Semantic,
                    format!("`{}` appears twice", n.text),
                    a.span,
                ));
            }
            syms.push((n.key(), s, a.span));
        }
        let e: [Id; 4] = [0, 1, 2, 3].map(|k| self.graph.sym(syms[k].1));
        let w: [Id; 3] = [4, 5, 6].map(|k| self.graph.sym(syms[k].1));
        let name = ck.to_ascii_lowercase();
        let Some(fr) = self.frames.as_mut() else {
            return Err(self.err(ErrorKind::Semantic, "no Newtonian frame", at));
        };
        let fid = fr.orient_quaternion(&mut self.graph, &name, pid, e, w);
        let rates = quaternion_kinematics(&mut self.graph, e, w);
        for (k, rate) in rates.into_iter().enumerate() {
            let (q, _, sp) = syms[k].clone();
            self.add_kinematics(&q, rate, sp)?;
        }
        self.quaternions
            .push([syms[0].1, syms[1].1, syms[2].1, syms[3].1]);
        self.oriented(ck, pk, fid, at)
    }
}

/// Why the 3×3 matrix `m` (row-major) is not a rotation, if it is not:
/// `mᵀm = 1` and `det m = 1` are checked to 1e-9 at three deterministic
/// samples of its symbols in [−2, 2] (at once for a constant matrix).
fn not_a_rotation(g: &crate::expr::Graph, m: &[Id]) -> Option<String> {
    let mut env = vec![0.0; g.symbol_count()];
    let mut state: u64 = 0x2545_f491_4f6c_dd1d;
    for _ in 0..3 {
        for v in env.iter_mut() {
            // xorshift64*: a fixed stream, so the check is deterministic
            state ^= state >> 12;
            state ^= state << 25;
            state ^= state >> 27;
            let r = state.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11;
            *v = 4.0 * (r as f64 / (1u64 << 53) as f64) - 2.0;
        }
        let x = g.eval(m, &env);
        let a = |i: usize, j: usize| x[3 * i + j];
        let mut worst: f64 = 0.0;
        for i in 0..3 {
            for j in 0..3 {
                let d: f64 = (0..3).map(|k| a(k, i) * a(k, j)).sum();
                worst = worst.max((d - if i == j { 1.0 } else { 0.0 }).abs());
            }
        }
        if worst.is_nan() || worst > 1e-9 {
            return Some(format!(
                "its columns are not orthonormal: |CᵀC − 1| = {worst:.3e}"
            ));
        }
        let det = a(0, 0) * (a(1, 1) * a(2, 2) - a(1, 2) * a(2, 1))
            - a(0, 1) * (a(1, 0) * a(2, 2) - a(1, 2) * a(2, 0))
            + a(0, 2) * (a(1, 0) * a(2, 1) - a(1, 1) * a(2, 0));
        if det < 0.0 {
            return Some("its determinant is −1, a reflection".into());
        }
        if m.iter().all(|&id| g.as_num(id).is_some()) {
            break;
        }
    }
    None
}
