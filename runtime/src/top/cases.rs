//! Table 2 of the paper: the curved-surface initial conditions.

/// One initial condition of Table 2.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Case {
    /// Case number, 1..=4.
    pub number: usize,
    /// Initial state (q1, q2, q3, q4, q5, u3, u4, u5); q5 = 0.
    pub x0: [f64; 8],
    /// The paper's run length, s.
    pub duration: f64,
}

/// Table 2: cases 1-4.
pub const CASES: [Case; 4] = [
    Case {
        number: 1,
        x0: [3.0, 0.0, 0.1, 0.2, 0.0, 0.0, 0.0, 314.0],
        duration: 10.0,
    },
    Case {
        number: 2,
        x0: [0.2, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 314.0],
        duration: 10.0,
    },
    Case {
        number: 3,
        x0: [1.5, 0.0, 0.05, 0.0, 0.0, 0.0, 0.0, 314.0],
        duration: 30.0,
    },
    Case {
        number: 4,
        x0: [0.5, 1.0, -0.01, 0.033, 0.0, 0.025, -0.011, 314.0],
        duration: 30.0,
    },
];

/// Case `n` (1-based).
pub fn case(n: usize) -> Option<Case> {
    CASES.iter().copied().find(|c| c.number == n)
}
