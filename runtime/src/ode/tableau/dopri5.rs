//! Dormand-Prince 5(4) (Hairer's `dopri5`): the tableau, its error
//! estimate and the coefficients of Shampine's continuous extension.

use super::{MAX_STAGES, Row, Tableau, scale, weighted};
use crate::ode::problem::Tolerances;

/// Dormand & Prince (1980), as in `dopri5.f` (`CDOPRI`): order 5, error
/// estimate against an embedded order-4 solution that uses the FSAL stage
/// `k[6] = f(t + h, x_new)`, dense output of order 4.
pub(crate) static DOPRI5: Tableau = Tableau {
    order: 5,
    error_orders: &[4],
    stages: 6,
    fsal: true,
    f_end: 6,
    dense_order: 4,
    dense_stages: 0,
    c: &[0.0, 0.2, 0.3, 0.8, 8.0 / 9.0, 1.0, 1.0],
    a: &[
        &[],
        &[(0, 0.2)],
        &[(0, 3.0 / 40.0), (1, 9.0 / 40.0)],
        &[(0, 44.0 / 45.0), (1, -56.0 / 15.0), (2, 32.0 / 9.0)],
        &[
            (0, 19372.0 / 6561.0),
            (1, -25360.0 / 2187.0),
            (2, 64448.0 / 6561.0),
            (3, -212.0 / 729.0),
        ],
        &[
            (0, 9017.0 / 3168.0),
            (1, -355.0 / 33.0),
            (2, 46732.0 / 5247.0),
            (3, 49.0 / 176.0),
            (4, -5103.0 / 18656.0),
        ],
    ],
    b: B,
};

/// Weights of the propagated (5th-order) solution.
pub(crate) const B: Row = &[
    (0, 35.0 / 384.0),
    (2, 500.0 / 1113.0),
    (3, 125.0 / 192.0),
    (4, -2187.0 / 6784.0),
    (5, 11.0 / 84.0),
];

/// Error coefficients e_i = b_i - b*_i (stage 6 is f(t + h, x_new)).
pub(crate) const E: Row = &[
    (0, 71.0 / 57600.0),
    (2, -71.0 / 16695.0),
    (3, 71.0 / 1920.0),
    (4, -17253.0 / 339200.0),
    (5, 22.0 / 525.0),
    (6, -1.0 / 40.0),
];

/// Dense output of Shampine (1986), as in `dopri5.f`.
pub(crate) const D: Row = &[
    (0, -12715105075.0 / 11282082432.0),
    (2, 87487479700.0 / 32700410799.0),
    (3, -10690763975.0 / 1880347072.0),
    (4, 701980252875.0 / 199316789632.0),
    (5, -1453857185.0 / 822651844.0),
    (6, 69997945.0 / 29380423.0),
];

/// DOPRI5 error norm: `sqrt(mean((h * sum e_j k_j / sk)^2))`.
pub(crate) fn dopri5_error<const N: usize>(
    x: &[f64; N],
    x_new: &[f64; N],
    h: f64,
    tol: &Tolerances<N>,
    k: &[[f64; N]; MAX_STAGES],
) -> f64 {
    if N == 0 {
        return 0.0;
    }
    let e = weighted(h, E, k);
    let sum: f64 = (0..N)
        .map(|i| (e[i] / scale(tol, x, x_new, i)).powi(2))
        .sum();
    (sum / N as f64).sqrt()
}

#[cfg(test)]
mod tests {
    use super::super::order::{dense_row, dense_weights, matrix, order_of, row_sum_defect};
    use super::{D, DOPRI5, E};

    #[test]
    fn facts() {
        assert_eq!((DOPRI5.stages, DOPRI5.a.len()), (6, 6));
        // c has the FSAL stage's node too
        assert_eq!((DOPRI5.c.len(), DOPRI5.c[DOPRI5.f_end]), (7, 1.0));
        assert!(DOPRI5.fsal);
        // the error estimate uses the FSAL stage
        assert_eq!(E.iter().map(|&(j, _)| j).max(), Some(DOPRI5.f_end));
        assert_eq!(DOPRI5.dense_stages, 0);
        assert!(row_sum_defect(&DOPRI5) < 1e-15);
    }

    #[test]
    fn order_conditions_of_order_five_exactly() {
        let a = matrix(&DOPRI5, 7);
        let b = dense_row(DOPRI5.b, 7);
        assert_eq!(order_of(&a, &b, 7, 1.0, 1e-14), DOPRI5.order as usize);
    }

    /// The embedded solution `b - e` (with the FSAL stage) is of order 4.
    #[test]
    fn embedded_solution_of_order_four() {
        let a = matrix(&DOPRI5, 7);
        let b = dense_row(DOPRI5.b, 7);
        let e = dense_row(E, 7);
        let bhat: Vec<f64> = (0..7).map(|j| b[j] - e[j]).collect();
        assert_eq!(order_of(&a, &bhat, 7, 1.0, 1e-14), 4);
        assert_eq!(DOPRI5.error_orders, [4]);
    }

    #[test]
    fn dense_output_of_order_four() {
        let a = matrix(&DOPRI5, 7);
        for theta in [0.25, 0.5, 0.8] {
            let w = dense_weights(&DOPRI5, &[D], 7, theta);
            assert_eq!(
                order_of(&a, &w, 7, theta, 1e-14),
                DOPRI5.dense_order as usize,
                "θ = {theta}"
            );
        }
    }
}
