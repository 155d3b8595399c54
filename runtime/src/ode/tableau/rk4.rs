//! The classical fourth-order Runge-Kutta method (fixed step), and the
//! alarm that calls a step numerically unstable from its own stages.

use super::{MAX_STAGES, Tableau};

/// Kutta (1901): the classical RK4. Dense output by cubic Hermite
/// interpolation from the endpoint values and derivatives (order 3); the
/// derivative at the step's end, `k[4]`, is evaluated after each step and
/// is the next step's first stage. Its error estimate is the embedded
/// third-order solution of [`rk4_unstable`], used only for the alarm.
pub(crate) static RK4: Tableau = Tableau {
    order: 4,
    error_orders: &[3],
    stages: 4,
    fsal: false,
    f_end: 4,
    dense_order: 3,
    dense_stages: 0,
    c: &[0.0, 0.5, 0.5, 1.0],
    a: &[&[], &[(0, 0.5)], &[(1, 0.5)], &[(2, 1.0)]],
    b: &[
        (0, 1.0 / 6.0),
        (1, 1.0 / 3.0),
        (2, 1.0 / 3.0),
        (3, 1.0 / 6.0),
    ],
};

/// How large, relative to the component itself, a fixed RK4 step's local
/// error estimate may be before the step is called numerically unstable
/// ([`crate::ode::IntegrateError::Unstable`]): an error as large as the state means the
/// step does not resolve the motion, and what follows is an artefact of the
/// step, not of the model. Measured on the top (Case 3, `kanegen simulate
/// --integrator rk4 --step h`): resolved runs stay below 0.13 (unpowered h
/// up to 0.01 s, powered up to 0.005 s); h = 0.02 s unpowered reaches 1.95
/// (q3 4% off at 10 s), powered h = 0.01 s reaches 3.1 (and "loses
/// contact" at 7.7 s, which the accurate run does not); an unstable step
/// (0.05 s) grows by 1e3 to 1e6 on its second step.
pub const RK4_ALARM: f64 = 1.0;

/// The local error estimate of a classical RK4 step from its own stages and
/// the derivative at the step's end, which the next step needs anyway
/// (`k[4]`): the embedded third-order solution with weights
/// (1/6, 1/3, 1/3, 0, 1/6) (c = 0, 1/2, 1/2, 1, 1 satisfies the four
/// third-order conditions), so the estimate is `h (k4 - k5) / 6`. Returns
/// the first component whose estimate exceeds [`RK4_ALARM`] times
/// `|x_i| + |x_new_i|` (plus 1e-12 of the largest component, so a
/// component that stays at round-off does not count), with the ratio.
pub(crate) fn rk4_unstable<const N: usize>(
    h: f64,
    x: &[f64; N],
    x_new: &[f64; N],
    k: &[[f64; N]; MAX_STAGES],
) -> Option<(usize, f64)> {
    let big = x.iter().chain(x_new).fold(0.0_f64, |m, v| m.max(v.abs()));
    (0..N).find_map(|i| {
        let est = (h / 6.0 * (k[3][i] - k[4][i])).abs();
        let size = x[i].abs() + x_new[i].abs() + 1e-12 * big;
        let ratio = est / size;
        (ratio > RK4_ALARM).then_some((i, ratio))
    })
}

#[cfg(test)]
mod tests {
    use super::super::order::{defect, dense_weights, matrix, order_of, row_sum_defect};
    use super::RK4;

    #[test]
    fn facts() {
        assert_eq!((RK4.stages, RK4.a.len(), RK4.c.len()), (4, 4, 4));
        assert!(!RK4.fsal);
        // f(t + h, x_new) is evaluated after the step, past the stages
        assert_eq!(RK4.f_end, RK4.stages);
        assert_eq!(RK4.dense_stages, 0);
        assert_eq!(row_sum_defect(&RK4), 0.0);
    }

    #[test]
    fn order_conditions_of_order_four_exactly() {
        let a = matrix(&RK4, 4);
        let b = super::super::order::dense_row(RK4.b, 4);
        for p in 1..=4 {
            assert!(defect(&a, &b, p, 1.0) < 1e-15, "order {p}");
        }
        assert!(defect(&a, &b, 5, 1.0) > 1e-3);
        assert_eq!(order_of(&a, &b, 6, 1.0, 1e-14), RK4.order as usize);
    }

    /// The alarm's estimate `h (k4 - k5) / 6` is `b - b̂` for the embedded
    /// weights b̂ = (1/6, 1/3, 1/3, 0, 1/6) with k5 = f(t + h, x_new), which
    /// are of order 3 (not 4).
    #[test]
    fn the_alarms_embedded_solution_is_of_order_three() {
        let a = matrix(&RK4, 5);
        let bhat = [1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 0.0, 1.0 / 6.0];
        let b = super::super::order::dense_row(RK4.b, 5);
        let e: Vec<f64> = (0..5).map(|j| b[j] - bhat[j]).collect();
        assert_eq!(e, [0.0, 0.0, 0.0, 1.0 / 6.0, -1.0 / 6.0]);
        assert_eq!(order_of(&a, &bhat, 6, 1.0, 1e-15), 3);
        assert_eq!(RK4.error_orders, [3]);
    }

    #[test]
    fn cubic_hermite_dense_output_is_of_order_three() {
        let a = matrix(&RK4, 5);
        for theta in [0.25, 0.5, 0.8] {
            let w = dense_weights(&RK4, &[], 5, theta);
            assert_eq!(
                order_of(&a, &w, 6, theta, 1e-15),
                RK4.dense_order as usize,
                "θ = {theta}"
            );
        }
    }
}
