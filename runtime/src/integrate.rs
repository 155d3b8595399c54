//! Explicit Runge-Kutta integrators on stack-allocated states `[f64; N]`.
//!
//! Three methods ([`Method`]):
//! - **RK4**: the classical fourth-order scheme with a fixed step (the last
//!   step is shortened to land on `t_end`), dense output by cubic Hermite
//!   interpolation from the endpoint values and derivatives.
//! - **DOPRI5**: Dormand-Prince 5(4) with the step-size control of Hairer's
//!   `dopri5.f` (safety 0.9, `1/fac1 <= h_old/h_new <= 1/fac2` with
//!   fac1 = 0.2, fac2 = 10, Lund/PI stabilisation beta = 0.04, initial step
//!   by `hinit`) and Shampine's 4th-order continuous extension (`contd5`).
//! - **DOP853**: Dormand-Prince 8(5,3) with the combined 5th/3rd-order error
//!   estimate and step control of `dop853.f` (safety 0.9, fac1 = 0.333,
//!   fac2 = 6, beta = 0, as in Hairer's defaults) and the 7th-order dense
//!   output of `contd8` (three extra stages per step, computed only when
//!   dense output is needed: events present or `Output::At`/`Output::Grid`).
//!
//! Both embedded methods reuse the last stage as the first stage of the next
//! step (FSAL). The error norm is
//! `sqrt(mean_i((err_i / (atol_i + rtol_i * max(|x_i|, |x_new_i|)))^2))`.
//!
//! No heap allocation is made per step: stages, dense-output coefficients
//! and states are arrays on the stack. The only allocations are made once
//! per call (event-value buffers) and when something is reported (an
//! [`EventHit`], an error).
//!
//! Only forward integration (`t_end >= t0`) is supported.

use crate::events::{EventFn, EventHit, locate_root, time_tolerance};

/// A system of first-order ODEs `x' = f(t, x)` with `N` states.
///
/// Closures `FnMut(f64, &[f64; N]) -> Result<[f64; N], String>` implement it.
pub trait OdeSystem<const N: usize> {
    /// Right-hand side. Err(cause) when the model cannot be evaluated at
    /// (t, x) (e.g. a surface that is not differentiable there, a mass matrix
    /// not positive definite).
    fn rhs(&mut self, t: f64, x: &[f64; N]) -> Result<[f64; N], String>;
}

impl<const N: usize, F> OdeSystem<N> for F
where
    F: FnMut(f64, &[f64; N]) -> Result<[f64; N], String>,
{
    fn rhs(&mut self, t: f64, x: &[f64; N]) -> Result<[f64; N], String> {
        self(t, x)
    }
}

/// Integration method.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Method {
    /// Classical 4th-order Runge-Kutta with fixed step `step` (> 0); the last
    /// step is shortened to end exactly at `t_end`. Tolerances, `h0` and
    /// `h_max` are not used (tolerances are still validated).
    Rk4 {
        /// The step size.
        step: f64,
    },
    /// Adaptive Dormand-Prince 5(4) (Hairer's `dopri5`).
    Dopri5,
    /// Adaptive Dormand-Prince 8(5,3) (Hairer's `dop853`).
    Dop853,
}

/// Per-component relative and absolute error tolerances.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tolerances<const N: usize> {
    /// Relative tolerances (finite, > 0).
    pub rtol: [f64; N],
    /// Absolute tolerances (finite, > 0).
    pub atol: [f64; N],
}

impl<const N: usize> Tolerances<N> {
    /// The same `rtol` and `atol` for every component.
    #[must_use]
    pub fn scalar(rtol: f64, atol: f64) -> Self {
        Self {
            rtol: [rtol; N],
            atol: [atol; N],
        }
    }
}

/// Which rows are passed to the observer.
#[derive(Clone, Debug, PartialEq)]
pub enum Output {
    /// Every accepted step: the first row at `t0`, the last at `t_end` (or
    /// at the terminal event's time).
    Steps,
    /// Only the requested times (non-decreasing, within `[t0, t_end]`),
    /// from the dense output (a time equal to a step end gets the step's
    /// state exactly). If a terminal event stops the integration, only the
    /// requested times strictly before the event are emitted, and no row is
    /// emitted at the event time itself (it is in [`Outcome`]).
    At(Vec<f64>),
    /// The fixed grid `t0, t0 + dt, t0 + 2 dt, ...` (points strictly below
    /// `t_end - 1e-9 dt`) plus `t_end`, from the dense output. With a
    /// terminal event, like [`Output::At`]: only grid times strictly before
    /// the event, and no row at the event.
    Grid(f64),
}

/// Integrator settings.
#[derive(Clone, Debug, PartialEq)]
pub struct Config<const N: usize> {
    /// The method.
    pub method: Method,
    /// Error tolerances (adaptive methods).
    pub tol: Tolerances<N>,
    /// Initial step for the adaptive methods; `None`: Hairer's `hinit`.
    pub h0: Option<f64>,
    /// Largest step for the adaptive methods (> 0; `f64::INFINITY` for
    /// none: the step is then bounded by `t_end - t0`).
    pub h_max: f64,
    /// Largest number of attempted steps (accepted + rejected), >= 1.
    pub max_steps: usize,
    /// Which rows go to the observer.
    pub output: Output,
}

impl<const N: usize> Config<N> {
    /// `method` with tolerances `tol`, `h0 = None`, no `h_max`,
    /// `max_steps = 100_000` (Hairer's default) and [`Output::Steps`].
    #[must_use]
    pub fn new(method: Method, tol: Tolerances<N>) -> Self {
        Self {
            method,
            tol,
            h0: None,
            h_max: f64::INFINITY,
            max_steps: 100_000,
            output: Output::Steps,
        }
    }
}

/// Work counters.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Stats {
    /// Accepted steps.
    pub accepted: usize,
    /// Rejected steps (all of them, including those before the first
    /// accepted step).
    pub rejected: usize,
    /// Calls of [`OdeSystem::rhs`].
    pub evaluations: usize,
}

/// Why the integration stopped.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Stop<const N: usize> {
    /// `t_end` was reached.
    Finished,
    /// A terminal event occurred.
    Event {
        /// Index of the event in the slice given to [`integrate`].
        index: usize,
        /// Located event time.
        t: f64,
        /// State at the event time.
        x: [f64; N],
    },
}

/// Result of a successful integration.
#[derive(Clone, Debug, PartialEq)]
pub struct Outcome<const N: usize> {
    /// Why it stopped.
    pub stop: Stop<N>,
    /// Final time: `t_end`, or the terminal event's time.
    pub t: f64,
    /// State at `t`.
    pub x: [f64; N],
    /// Work counters.
    pub stats: Stats,
    /// Every located event crossing, in time order, including the terminal
    /// one (last) if any.
    pub events: Vec<EventHit<N>>,
}

/// Integration failure.
#[derive(thiserror::Error, Debug, Clone, PartialEq)]
pub enum IntegrateError {
    /// The model's right-hand side returned an error.
    #[error("model cannot be evaluated at t = {t}, x = {x:?}: {cause}")]
    Model {
        /// Time of the failed evaluation (may be a stage time inside a step).
        t: f64,
        /// State of the failed evaluation (may be a stage state).
        x: Vec<f64>,
        /// The model's message.
        cause: String,
    },
    /// A right-hand side value, an accepted state, an interpolated state or
    /// an event value is NaN or infinite.
    #[error("non-finite value at t = {t}, x = {x:?}: {what}")]
    NonFinite {
        /// Time where it appeared.
        t: f64,
        /// State there (the argument of the evaluation, or the state itself).
        x: Vec<f64>,
        /// What was not finite (which component).
        what: String,
    },
    /// The adaptive step fell below `16 * eps * |t|`.
    #[error(
        "step size underflow at t = {t}: h = {h} is below 16*eps*|t| (singularity or severe stiffness?)"
    )]
    StepUnderflow {
        /// Time where it happened.
        t: f64,
        /// The too-small step.
        h: f64,
    },
    /// `max_steps` steps were attempted before reaching `t_end`.
    #[error("too many steps: {steps} steps attempted and t = {t} is still before t_end")]
    TooManySteps {
        /// Time reached.
        t: f64,
        /// Steps attempted (accepted + rejected).
        steps: usize,
    },
    /// A fixed RK4 step is numerically unstable: its local error estimate
    /// is many times the state (see [`RK4_ALARM`]). The motion after it is
    /// an artefact of the step, not of the model.
    #[error(
        "numerical failure at t = {t}: the fixed step h = {h} is unstable (the local error estimate of state component {component} is {ratio:.3e} times its size); use a smaller step or an adaptive integrator"
    )]
    Unstable {
        /// End of the step where it was seen.
        t: f64,
        /// The step.
        h: f64,
        /// Index of the state component.
        component: usize,
        /// Error estimate over the component's size.
        ratio: f64,
    },
    /// The run was cancelled through [`crate::driver::with_cancel`] (the
    /// rows before it were handed to the observer).
    #[error("interrupted at t = {t}")]
    Interrupted {
        /// Time of the evaluation that saw the cancellation.
        t: f64,
    },
    /// Bad input.
    #[error("invalid integrator configuration: {0}")]
    InvalidConfig(String),
}

/// Integrate `x' = f(t, x)` from `(t0, x0)` to `t_end` (or to the first
/// terminal event).
///
/// `observer` receives the rows selected by `cfg.output` (see [`Output`]);
/// it is never given a non-finite value. Under [`Output::Steps`] and
/// [`Output::Grid`] the first row is `(t0, x0)`; under [`Output::At`] only
/// requested times are emitted (`t0` if requested).
///
/// After each accepted step every event is evaluated at the step end; a sign
/// change in the event's direction relative to the value at the step start
/// (a start value of exactly 0 does not count) is located on the dense
/// output to `|dt| <= max(1e-12, 4 ulp(t))`. If several events cross in one
/// step they are taken in time order: non-terminal ones are recorded in
/// [`Outcome::events`], and the earliest terminal one stops the integration
/// (under [`Output::Steps`] with a last row at the event time). The returned
/// event time lies on the far side of the crossing, so restarting from
/// `(outcome.t, outcome.x)` does not see the same crossing again.
///
/// With `t_end == t0` nothing is integrated: the observer gets `(t0, x0)`
/// per the output rules and `Stop::Finished` is returned.
///
/// # Errors
/// [`IntegrateError::InvalidConfig`] for bad input (`t_end < t0`, non-finite
/// `x0`, tolerances not finite and > 0, a non-positive RK4 step, `h0`, `h_max`
/// or grid step, `max_steps == 0`, output times outside `[t0, t_end]` or
/// decreasing); [`IntegrateError::Model`] when the model fails;
/// [`IntegrateError::NonFinite`] when a derivative, an accepted or
/// interpolated state or an event value is not finite;
/// [`IntegrateError::StepUnderflow`] and [`IntegrateError::TooManySteps`].
pub fn integrate<const N: usize, S: OdeSystem<N>>(
    sys: &mut S,
    t0: f64,
    x0: [f64; N],
    t_end: f64,
    cfg: &Config<N>,
    events: &[&dyn EventFn<N>],
    observer: &mut dyn FnMut(f64, &[f64; N]),
) -> Result<Outcome<N>, IntegrateError> {
    let (scheme, fixed) = match cfg.method {
        Method::Rk4 { step } => (Scheme::Rk4, Some(step)),
        Method::Dopri5 => (Scheme::Dopri5, None),
        Method::Dop853 => (Scheme::Dop853, None),
    };
    run(
        sys,
        Problem { t0, x0, t_end },
        cfg,
        scheme,
        fixed,
        events,
        observer,
    )
}

// ---------------------------------------------------------------------------
// Coefficients
// ---------------------------------------------------------------------------

/// A sparse row of Runge-Kutta coefficients: (stage index, coefficient).
type Row = &'static [(usize, f64)];

/// An explicit Runge-Kutta tableau, stages 0-based (stage 0 = f(t, x)).
struct Tableau {
    /// Nodes c_i of all stages, including extra dense-output stages.
    c: &'static [f64],
    /// Rows a_ij (row i gives stage i's state), including extra stages.
    a: &'static [Row],
    /// Weights of the propagated solution.
    b: Row,
}

static RK4: Tableau = Tableau {
    c: &[0.0, 0.5, 0.5, 1.0],
    a: &[&[], &[(0, 0.5)], &[(1, 0.5)], &[(2, 1.0)]],
    b: &[
        (0, 1.0 / 6.0),
        (1, 1.0 / 3.0),
        (2, 1.0 / 3.0),
        (3, 1.0 / 6.0),
    ],
};

/// Dormand & Prince (1980), as in `dopri5.f` (`CDOPRI`).
static DOPRI5: Tableau = Tableau {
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
    b: DOPRI5_B,
};

const DOPRI5_B: Row = &[
    (0, 35.0 / 384.0),
    (2, 500.0 / 1113.0),
    (3, 125.0 / 192.0),
    (4, -2187.0 / 6784.0),
    (5, 11.0 / 84.0),
];

/// Error coefficients e_i = b_i - b*_i (stage 6 is f(t + h, x_new)).
const DOPRI5_E: Row = &[
    (0, 71.0 / 57600.0),
    (2, -71.0 / 16695.0),
    (3, 71.0 / 1920.0),
    (4, -17253.0 / 339200.0),
    (5, 22.0 / 525.0),
    (6, -1.0 / 40.0),
];

/// Dense output of Shampine (1986), as in `dopri5.f`.
const DOPRI5_D: Row = &[
    (0, -12715105075.0 / 11282082432.0),
    (2, 87487479700.0 / 32700410799.0),
    (3, -10690763975.0 / 1880347072.0),
    (4, 701980252875.0 / 199316789632.0),
    (5, -1453857185.0 / 822651844.0),
    (6, 69997945.0 / 29380423.0),
];

/// Coefficients of `dop853.f` (Hairer's `DP86CO`), 0-based stages:
/// stages 0..=11 for the step, 12 = f(t + h, x_new) (FSAL), 13..=15 the
/// extra stages of the dense output.
#[allow(clippy::excessive_precision)]
mod dop853 {
    use super::Row;

    pub(super) const C: [f64; 16] = [
        0.0,
        0.526001519587677318785587544488e-01,
        0.789002279381515978178381316732e-01,
        0.118350341907227396726757197510e+00,
        0.281649658092772603273242802490e+00,
        0.333333333333333333333333333333e+00,
        0.25e+00,
        0.307692307692307692307692307692e+00,
        0.651282051282051282051282051282e+00,
        0.6e+00,
        0.857142857142857142857142857142e+00,
        1.0,
        1.0,
        0.1e+00,
        0.2e+00,
        0.777777777777777777777777777778e+00,
    ];

    pub(super) const A: [Row; 16] = [
        &[],
        &[(0, 5.26001519587677318785587544488e-2)],
        &[
            (0, 1.97250569845378994544595329183e-2),
            (1, 5.91751709536136983633785987549e-2),
        ],
        &[
            (0, 2.95875854768068491816892993775e-2),
            (2, 8.87627564304205475450678981324e-2),
        ],
        &[
            (0, 2.41365134159266685502369798665e-1),
            (2, -8.84549479328286085344864962717e-1),
            (3, 9.24834003261792003115737966543e-1),
        ],
        &[
            (0, 3.7037037037037037037037037037e-2),
            (3, 1.70828608729473871279604482173e-1),
            (4, 1.25467687566822425016691814123e-1),
        ],
        &[
            (0, 3.7109375e-2),
            (3, 1.70252211019544039314978060272e-1),
            (4, 6.02165389804559606850219397283e-2),
            (5, -1.7578125e-2),
        ],
        &[
            (0, 3.70920001185047927108779319836e-2),
            (3, 1.70383925712239993810214054705e-1),
            (4, 1.07262030446373284651809199168e-1),
            (5, -1.53194377486244017527936158236e-2),
            (6, 8.27378916381402288758473766002e-3),
        ],
        &[
            (0, 6.24110958716075717114429577812e-1),
            (3, -3.36089262944694129406857109825e0),
            (4, -8.68219346841726006818189891453e-1),
            (5, 2.75920996994467083049415600797e1),
            (6, 2.01540675504778934086186788979e1),
            (7, -4.34898841810699588477366255144e1),
        ],
        &[
            (0, 4.77662536438264365890433908527e-1),
            (3, -2.48811461997166764192642586468e0),
            (4, -5.90290826836842996371446475743e-1),
            (5, 2.12300514481811942347288949897e1),
            (6, 1.52792336328824235832596922938e1),
            (7, -3.32882109689848629194453265587e1),
            (8, -2.03312017085086261358222928593e-2),
        ],
        &[
            (0, -9.3714243008598732571704021658e-1),
            (3, 5.18637242884406370830023853209e0),
            (4, 1.09143734899672957818500254654e0),
            (5, -8.14978701074692612513997267357e0),
            (6, -1.85200656599969598641566180701e1),
            (7, 2.27394870993505042818970056734e1),
            (8, 2.49360555267965238987089396762e0),
            (9, -3.0467644718982195003823669022e0),
        ],
        &[
            (0, 2.27331014751653820792359768449e0),
            (3, -1.05344954667372501984066689879e1),
            (4, -2.00087205822486249909675718444e0),
            (5, -1.79589318631187989172765950534e1),
            (6, 2.79488845294199600508499808837e1),
            (7, -2.85899827713502369474065508674e0),
            (8, -8.87285693353062954433549289258e0),
            (9, 1.23605671757943030647266201528e1),
            (10, 6.43392746015763530355970484046e-1),
        ],
        B,
        &[
            (0, 5.61675022830479523392909219681e-2),
            (6, 2.53500210216624811088794765333e-1),
            (7, -2.46239037470802489917441475441e-1),
            (8, -1.24191423263816360469010140626e-1),
            (9, 1.5329179827876569731206322685e-1),
            (10, 8.20105229563468988491666602057e-3),
            (11, 7.56789766054569976138603589584e-3),
            (12, -8.298e-3),
        ],
        &[
            (0, 3.18346481635021405060768473261e-2),
            (5, 2.83009096723667755288322961402e-2),
            (6, 5.35419883074385676223797384372e-2),
            (7, -5.49237485713909884646569340306e-2),
            (10, -1.08347328697249322858509316994e-4),
            (11, 3.82571090835658412954920192323e-4),
            (12, -3.40465008687404560802977114492e-4),
            (13, 1.41312443674632500278074618366e-1),
        ],
        &[
            (0, -4.28896301583791923408573538692e-1),
            (5, -4.69762141536116384314449447206e0),
            (6, 7.68342119606259904184240953878e0),
            (7, 4.06898981839711007970213554331e0),
            (8, 3.56727187455281109270669543021e-1),
            (12, -1.39902416515901462129418009734e-3),
            (13, 2.9475147891527723389556272149e0),
            (14, -9.15095847217987001081870187138e0),
        ],
    ];

    pub(super) const B: Row = &[
        (0, 5.42937341165687622380535766363e-2),
        (5, 4.45031289275240888144113950566e0),
        (6, 1.89151789931450038304281599044e0),
        (7, -5.8012039600105847814672114227e0),
        (8, 3.1116436695781989440891606237e-1),
        (9, -1.52160949662516078556178806805e-1),
        (10, 2.01365400804030348374776537501e-1),
        (11, 4.47106157277725905176885569043e-2),
    ];

    /// 3rd-order embedded weights (subtracted from B): bhh1, bhh2, bhh3.
    pub(super) const BHH: Row = &[
        (0, 0.244094488188976377952755905512e+00),
        (8, 0.733846688281611857341361741547e+00),
        (11, 0.220588235294117647058823529412e-01),
    ];

    /// 5th-order error coefficients er1, er6..er12.
    pub(super) const ER: Row = &[
        (0, 0.1312004499419488073250102996e-01),
        (5, -0.1225156446376204440720569753e+01),
        (6, -0.4957589496572501915214079952e+00),
        (7, 0.1664377182454986536961530415e+01),
        (8, -0.3503288487499736816886487290e+00),
        (9, 0.3341791187130174790297318841e+00),
        (10, 0.8192320648511571246570742613e-01),
        (11, -0.2235530786388629525884427845e-01),
    ];

    /// Dense output rows d4*, d5*, d6*, d7* of `dop853.f`.
    pub(super) const D: [Row; 4] = [
        &[
            (0, -0.84289382761090128651353491142e+01),
            (5, 0.56671495351937776962531783590e+00),
            (6, -0.30689499459498916912797304727e+01),
            (7, 0.23846676565120698287728149680e+01),
            (8, 0.21170345824450282767155149946e+01),
            (9, -0.87139158377797299206789907490e+00),
            (10, 0.22404374302607882758541771650e+01),
            (11, 0.63157877876946881815570249290e+00),
            (12, -0.88990336451333310820698117400e-01),
            (13, 0.18148505520854727256656404962e+02),
            (14, -0.91946323924783554000451984436e+01),
            (15, -0.44360363875948939664310572000e+01),
        ],
        &[
            (0, 0.10427508642579134603413151009e+02),
            (5, 0.24228349177525818288430175319e+03),
            (6, 0.16520045171727028198505394887e+03),
            (7, -0.37454675472269020279518312152e+03),
            (8, -0.22113666853125306036270938578e+02),
            (9, 0.77334326684722638389603898808e+01),
            (10, -0.30674084731089398182061213626e+02),
            (11, -0.93321305264302278729567221706e+01),
            (12, 0.15697238121770843886131091075e+02),
            (13, -0.31139403219565177677282850411e+02),
            (14, -0.93529243588444783865713862664e+01),
            (15, 0.35816841486394083752465898540e+02),
        ],
        &[
            (0, 0.19985053242002433820987653617e+02),
            (5, -0.38703730874935176555105901742e+03),
            (6, -0.18917813819516756882830838328e+03),
            (7, 0.52780815920542364900561016686e+03),
            (8, -0.11573902539959630126141871134e+02),
            (9, 0.68812326946963000169666922661e+01),
            (10, -0.10006050966910838403183860980e+01),
            (11, 0.77771377980534432092869265740e+00),
            (12, -0.27782057523535084065932004339e+01),
            (13, -0.60196695231264120758267380846e+02),
            (14, 0.84320405506677161018159903784e+02),
            (15, 0.11992291136182789328035130030e+02),
        ],
        &[
            (0, -0.25693933462703749003312586129e+02),
            (5, -0.15418974869023643374053993627e+03),
            (6, -0.23152937917604549567536039109e+03),
            (7, 0.35763911791061412378285349910e+03),
            (8, 0.93405324183624310003907691704e+02),
            (9, -0.37458323136451633156875139351e+02),
            (10, 0.10409964950896230045147246184e+03),
            (11, 0.29840293426660503123344363579e+02),
            (12, -0.43533456590011143754432175058e+02),
            (13, 0.96324553959188282948394950600e+02),
            (14, -0.39177261675615439165231486172e+02),
            (15, -0.14972683625798562581422125276e+03),
        ],
    ];
}

static DOP853: Tableau = Tableau {
    c: &dop853::C,
    a: &dop853::A,
    b: dop853::B,
};

// ---------------------------------------------------------------------------
// Internals
// ---------------------------------------------------------------------------

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Scheme {
    Rk4,
    Dopri5,
    Dop853,
}

/// Initial value problem data.
#[derive(Clone, Copy)]
struct Problem<const N: usize> {
    t0: f64,
    x0: [f64; N],
    t_end: f64,
}

/// Room for the 16 stages of DOP853 with its dense output.
const MAX_STAGES: usize = 16;

/// Index of the first non-finite component.
fn first_non_finite<const N: usize>(x: &[f64; N]) -> Option<usize> {
    x.iter().position(|v| !v.is_finite())
}

/// Whether every component is finite. Without early exit, so that it
/// compiles to a few vector compares on the hot path; [`first_non_finite`]
/// names the component once something is wrong.
#[inline(always)]
fn all_finite<const N: usize>(x: &[f64; N]) -> bool {
    x.iter().fold(true, |ok, v| ok & v.is_finite())
}

/// `x + h * sum_j a_j k_j`.
#[inline(always)]
fn combine<const N: usize>(x: &[f64; N], h: f64, row: Row, k: &[[f64; N]; MAX_STAGES]) -> [f64; N] {
    let s = row_sum(row, k);
    std::array::from_fn(|i| x[i] + h * s[i])
}

/// `h * sum_j a_j k_j`.
#[inline(always)]
fn weighted<const N: usize>(h: f64, row: Row, k: &[[f64; N]; MAX_STAGES]) -> [f64; N] {
    let s = row_sum(row, k);
    std::array::from_fn(|i| h * s[i])
}

/// `sum_j a_j k_j`, stage by stage (so the loop over components
/// vectorises); each component is summed in the row's order, as before.
/// Inlined where the row is a constant, the loop unrolls with the
/// coefficients as immediates.
#[inline(always)]
fn row_sum<const N: usize>(row: Row, k: &[[f64; N]; MAX_STAGES]) -> [f64; N] {
    let mut s = [0.0; N];
    for &(j, a) in row {
        for (si, kji) in s.iter_mut().zip(&k[j]) {
            *si += a * kji;
        }
    }
    s
}

/// Evaluate the right-hand side, counting it, mapping a model error and
/// rejecting non-finite derivatives. The error paths are out of line.
#[inline(always)]
fn eval_rhs<const N: usize, S: OdeSystem<N>>(
    sys: &mut S,
    t: f64,
    x: &[f64; N],
    stats: &mut Stats,
) -> Result<[f64; N], IntegrateError> {
    stats.evaluations += 1;
    match sys.rhs(t, x) {
        Ok(f) if all_finite(&f) => Ok(f),
        Ok(f) => Err(rhs_not_finite(t, x, &f)),
        Err(cause) => Err(model_error(t, x, cause)),
    }
}

#[cold]
#[inline(never)]
fn rhs_not_finite<const N: usize>(t: f64, x: &[f64; N], f: &[f64; N]) -> IntegrateError {
    let i = first_non_finite(f).unwrap_or(0);
    IntegrateError::NonFinite {
        t,
        x: x.to_vec(),
        what: format!("right-hand side component {i} is {}", f[i]),
    }
}

#[cold]
#[inline(never)]
fn model_error<const N: usize>(t: f64, x: &[f64; N], cause: String) -> IntegrateError {
    IntegrateError::Model {
        t,
        x: x.to_vec(),
        cause,
    }
}

/// Outcome of one trial step.
enum Trial<const N: usize> {
    /// The step was computed; `err` is the scaled error norm (0 for RK4).
    Done { x_new: [f64; N], err: f64 },
    /// A stage state or the new state overflowed (not finite).
    Overflow {
        t: f64,
        x: [f64; N],
        component: usize,
    },
}

#[cold]
#[inline(never)]
fn overflow<const N: usize>(t: f64, x: [f64; N]) -> Trial<N> {
    Trial::Overflow {
        t,
        x,
        component: first_non_finite(&x).unwrap_or(0),
    }
}

/// Stage `i` of `tab`: `k[i] = f(t + c_i h, x + h sum_j a_ij k_j)`, or the
/// overflowed stage state. Inlined at call sites where `tab` and `i` are
/// constants, so each stage's combination is straight-line code.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn stage<const N: usize, S: OdeSystem<N>>(
    tab: &'static Tableau,
    i: usize,
    sys: &mut S,
    t: f64,
    x: &[f64; N],
    h: f64,
    k: &mut [[f64; N]; MAX_STAGES],
    stats: &mut Stats,
) -> Result<Option<Trial<N>>, IntegrateError> {
    let ts = t + tab.c[i] * h;
    let y = combine(x, h, tab.a[i], k);
    if !all_finite(&y) {
        return Ok(Some(overflow(ts, y)));
    }
    k[i] = eval_rhs(sys, ts, &y, stats)?;
    Ok(None)
}

/// One trial step of `scheme` from `(t, x)` with `f0 = f(t, x)`.
/// On return `k[0..stages]` hold the stages (DOPRI5 also `k[6]`, its FSAL).
#[allow(clippy::too_many_arguments)]
fn attempt<const N: usize, S: OdeSystem<N>>(
    scheme: Scheme,
    sys: &mut S,
    t: f64,
    x: &[f64; N],
    f0: &[f64; N],
    h: f64,
    tol: &Tolerances<N>,
    k: &mut [[f64; N]; MAX_STAGES],
    stats: &mut Stats,
) -> Result<Trial<N>, IntegrateError> {
    k[0] = *f0;
    // The stages written out, one call per stage with constant indices
    // (a loop over a runtime tableau kept the rows' loops rolled).
    macro_rules! stages {
        ($tab:expr; $($i:literal)*) => {
            $(
                if let Some(o) = stage($tab, $i, sys, t, x, h, k, stats)? {
                    return Ok(o);
                }
            )*
        };
    }
    let tab = match scheme {
        Scheme::Rk4 => {
            stages!(&RK4; 1 2 3);
            &RK4
        }
        Scheme::Dopri5 => {
            stages!(&DOPRI5; 1 2 3 4 5);
            &DOPRI5
        }
        Scheme::Dop853 => {
            stages!(&DOP853; 1 2 3 4 5 6 7 8 9 10 11);
            &DOP853
        }
    };
    // sum_j b_j k_j, also the 8th-order increment in DOP853's error estimate
    let bsum = row_sum(tab.b, k);
    let x_new: [f64; N] = std::array::from_fn(|i| x[i] + h * bsum[i]);
    if !all_finite(&x_new) {
        return Ok(overflow(t + h, x_new));
    }
    let err = match scheme {
        Scheme::Rk4 => 0.0,
        Scheme::Dopri5 => {
            k[6] = eval_rhs(sys, t + h, &x_new, stats)?;
            dopri5_error(x, &x_new, h, tol, k)
        }
        Scheme::Dop853 => dop853_error(x, &x_new, &bsum, h, tol, k),
    };
    Ok(Trial::Done { x_new, err })
}

/// How large, relative to the component itself, a fixed RK4 step's local
/// error estimate may be before the step is called numerically unstable
/// ([`IntegrateError::Unstable`]): an error as large as the state means the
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
fn rk4_unstable<const N: usize>(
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

/// Scale `atol_i + rtol_i * max(|x_i|, |x_new_i|)`.
fn scale<const N: usize>(tol: &Tolerances<N>, x: &[f64; N], x_new: &[f64; N], i: usize) -> f64 {
    tol.atol[i] + tol.rtol[i] * x[i].abs().max(x_new[i].abs())
}

/// DOPRI5 error norm: `sqrt(mean((h * sum e_j k_j / sk)^2))`.
fn dopri5_error<const N: usize>(
    x: &[f64; N],
    x_new: &[f64; N],
    h: f64,
    tol: &Tolerances<N>,
    k: &[[f64; N]; MAX_STAGES],
) -> f64 {
    if N == 0 {
        return 0.0;
    }
    let e = weighted(h, DOPRI5_E, k);
    let sum: f64 = (0..N)
        .map(|i| (e[i] / scale(tol, x, x_new, i)).powi(2))
        .sum();
    (sum / N as f64).sqrt()
}

/// DOP853 combined error estimate of `dop853.f`:
/// `|h| * err5^2 / sqrt(N * (err5^2 + 0.01 * err3^2))` with `errP^2` the
/// sums of squares of the scaled 5th- and 3rd-order estimates.
#[inline(always)]
fn dop853_error<const N: usize>(
    x: &[f64; N],
    x_new: &[f64; N],
    bsum: &[f64; N],
    h: f64,
    tol: &Tolerances<N>,
    k: &[[f64; N]; MAX_STAGES],
) -> f64 {
    if N == 0 {
        return 0.0;
    }
    let bhh = weighted(1.0, dop853::BHH, k);
    let er = weighted(1.0, dop853::ER, k);
    let (mut err5, mut err3) = (0.0, 0.0);
    for i in 0..N {
        let sk = scale(tol, x, x_new, i);
        err3 += ((bsum[i] - bhh[i]) / sk).powi(2);
        err5 += (er[i] / sk).powi(2);
    }
    let mut deno = err5 + 0.01 * err3;
    if deno <= 0.0 {
        deno = 1.0;
    }
    h.abs() * err5 * (1.0 / (N as f64 * deno)).sqrt()
}

/// Hairer's step-size controller (`dopri5.f` / `dop853.f`).
struct Controller {
    safe: f64,
    /// 1 / fac1: largest decrease factor h_old / h_new.
    facc1: f64,
    /// 1 / fac2: smallest h_old / h_new.
    facc2: f64,
    beta: f64,
    expo1: f64,
    facold: f64,
    reject: bool,
}

impl Controller {
    fn new(scheme: Scheme) -> Self {
        // Hairer's defaults: dopri5 fac1 = 0.2, fac2 = 10, beta = 0.04,
        // expo1 = 1/5 - 0.75 beta; dop853 fac1 = 0.333, fac2 = 6, beta = 0,
        // expo1 = 1/8 - 0.2 beta.
        let (fac1, fac2, beta, expo1) = match scheme {
            Scheme::Dop853 => (0.333, 6.0, 0.0, 1.0 / 8.0),
            Scheme::Dopri5 | Scheme::Rk4 => (0.2, 10.0, 0.04, 0.2 - 0.04 * 0.75),
        };
        Self {
            safe: 0.9,
            facc1: 1.0 / fac1,
            facc2: 1.0 / fac2,
            beta,
            expo1,
            facold: 1e-4,
            reject: false,
        }
    }

    /// Accept or reject a step of size `h` with error norm `err`; returns
    /// (accepted, next step size).
    fn decide(&mut self, err: f64, h: f64, h_max: f64) -> (bool, f64) {
        let err = if err.is_nan() { f64::INFINITY } else { err };
        // err^(1/8) as three square roots for DOP853: a pow per step showed
        // in the profile (2% of a Case 3 run); the two agree to an ulp or so
        let fac11 = if self.expo1 == 0.125 {
            err.sqrt().sqrt().sqrt()
        } else {
            err.powf(self.expo1)
        };
        if err <= 1.0 {
            // Lund stabilisation (none for DOP853, beta = 0)
            let fac = if self.beta == 0.0 {
                fac11
            } else {
                fac11 / self.facold.powf(self.beta)
            };
            let fac = self.facc2.max(self.facc1.min(fac / self.safe));
            let mut h_new = h / fac;
            self.facold = err.max(1e-4);
            h_new = h_new.min(h_max);
            if self.reject {
                h_new = h_new.min(h);
            }
            self.reject = false;
            (true, h_new)
        } else {
            self.reject = true;
            (false, h / self.facc1.min(fac11 / self.safe))
        }
    }
}

/// Hairer's `hinit`: initial step guess for a method of order `iord`.
#[allow(clippy::too_many_arguments)]
fn hinit<const N: usize, S: OdeSystem<N>>(
    sys: &mut S,
    t: f64,
    x: &[f64; N],
    f0: &[f64; N],
    iord: i32,
    h_max: f64,
    tol: &Tolerances<N>,
    stats: &mut Stats,
) -> Result<f64, IntegrateError> {
    let sk = |i: usize| tol.atol[i] + tol.rtol[i] * x[i].abs();
    let dnf: f64 = (0..N).map(|i| (f0[i] / sk(i)).powi(2)).sum();
    let dny: f64 = (0..N).map(|i| (x[i] / sk(i)).powi(2)).sum();
    let mut h = if dnf <= 1e-10 || dny <= 1e-10 {
        1e-6
    } else {
        (dny / dnf).sqrt() * 0.01
    };
    h = h.min(h_max);
    // explicit Euler step
    let mut y1 = [0.0; N];
    for i in 0..N {
        y1[i] = x[i] + h * f0[i];
    }
    if first_non_finite(&y1).is_some() {
        return Ok((h * 1e-3).min(h_max));
    }
    let f1 = eval_rhs(sys, t + h, &y1, stats)?;
    let der2 = (0..N)
        .map(|i| ((f1[i] - f0[i]) / sk(i)).powi(2))
        .sum::<f64>()
        .sqrt()
        / h;
    let der12 = der2.abs().max(dnf.sqrt());
    let h1 = if der12 <= 1e-15 {
        (h * 1e-3).max(1e-6)
    } else {
        (0.01 / der12).powf(1.0 / f64::from(iord))
    };
    Ok((100.0 * h).min(h1).min(h_max))
}

/// Dense output of one step: `y(t + theta h) = c0 + theta (c1 + theta1 (c2
/// + theta (c3 + theta1 (c4 + ...))))` with `theta1 = 1 - theta`, the form of
/// Hairer's `contd5` / `contd8` (cubic Hermite is the case `n = 4`).
#[derive(Clone, Copy)]
struct Dense<const N: usize> {
    t: f64,
    h: f64,
    n: usize,
    c: [[f64; N]; 8],
}

impl<const N: usize> Dense<N> {
    fn eval(&self, tau: f64) -> [f64; N] {
        let th = (tau - self.t) / self.h;
        let th1 = 1.0 - th;
        let mut out = [0.0; N];
        for (i, o) in out.iter_mut().enumerate() {
            let mut r = self.c[self.n - 1][i];
            for j in (0..self.n - 1).rev() {
                let w = if j % 2 == 0 { th } else { th1 };
                r = self.c[j][i] + w * r;
            }
            *o = r;
        }
        out
    }
}

/// Build the dense output of the accepted step `(t, x) -> (t + h, x_new)`;
/// `k` holds the stages and the FSAL derivative (RK4: `k[4]`, DOPRI5:
/// `k[6]`, DOP853: `k[12]`). DOP853 computes its three extra stages here.
#[allow(clippy::too_many_arguments)]
fn build_dense<const N: usize, S: OdeSystem<N>>(
    scheme: Scheme,
    sys: &mut S,
    t: f64,
    x: &[f64; N],
    h: f64,
    x_new: &[f64; N],
    k: &mut [[f64; N]; MAX_STAGES],
    stats: &mut Stats,
) -> Result<Dense<N>, IntegrateError> {
    let f1_index = match scheme {
        Scheme::Rk4 => 4,
        Scheme::Dopri5 => 6,
        Scheme::Dop853 => 12,
    };
    let mut d = Dense {
        t,
        h,
        n: 4,
        c: [[0.0; N]; 8],
    };
    for i in 0..N {
        let ydiff = x_new[i] - x[i];
        let bspl = h * k[0][i] - ydiff;
        d.c[0][i] = x[i];
        d.c[1][i] = ydiff;
        d.c[2][i] = bspl;
        d.c[3][i] = ydiff - h * k[f1_index][i] - bspl;
    }
    match scheme {
        Scheme::Rk4 => {}
        Scheme::Dopri5 => {
            d.n = 5;
            d.c[4] = weighted(h, DOPRI5_D, k);
        }
        Scheme::Dop853 => {
            d.n = 8;
            for s in 13..16 {
                let ts = t + dop853::C[s] * h;
                let y = combine(x, h, dop853::A[s], k);
                if let Some(i) = first_non_finite(&y) {
                    return Err(IntegrateError::NonFinite {
                        t: ts,
                        x: y.to_vec(),
                        what: format!("dense-output stage state component {i} is {}", y[i]),
                    });
                }
                k[s] = eval_rhs(sys, ts, &y, stats)?;
            }
            for (r, row) in dop853::D.iter().enumerate() {
                d.c[4 + r] = weighted(h, row, k);
            }
        }
    }
    Ok(d)
}

/// Requested output times not yet emitted.
enum Schedule<'a> {
    Steps,
    At {
        times: &'a [f64],
        next: usize,
    },
    Grid {
        t0: f64,
        dt: f64,
        t_end: f64,
        k: usize,
        done: bool,
    },
}

impl<'a> Schedule<'a> {
    fn new(output: &'a Output, t0: f64, t_end: f64) -> Self {
        match output {
            Output::Steps => Schedule::Steps,
            Output::At(times) => Schedule::At { times, next: 0 },
            Output::Grid(dt) => Schedule::Grid {
                t0,
                dt: *dt,
                t_end,
                k: 0,
                done: false,
            },
        }
    }

    fn peek(&self) -> Option<f64> {
        match *self {
            Schedule::Steps => None,
            Schedule::At { times, next } => times.get(next).copied(),
            Schedule::Grid {
                t0,
                dt,
                t_end,
                k,
                done,
            } => {
                if done {
                    None
                } else {
                    let g = t0 + k as f64 * dt;
                    Some(if g >= t_end - 1e-9 * dt { t_end } else { g })
                }
            }
        }
    }

    fn advance(&mut self) {
        match self {
            Schedule::Steps => {}
            Schedule::At { next, .. } => *next += 1,
            Schedule::Grid {
                t0,
                dt,
                t_end,
                k,
                done,
            } => {
                if *t0 + *k as f64 * *dt >= *t_end - 1e-9 * *dt {
                    *done = true;
                } else {
                    *k += 1;
                }
            }
        }
    }
}

/// Emit scheduled times up to `upto` (inclusive or not); a time equal to
/// `t_new` gets `x_new`, others the dense output.
fn emit_scheduled<const N: usize>(
    schedule: &mut Schedule<'_>,
    upto: f64,
    inclusive: bool,
    t_new: f64,
    x_new: &[f64; N],
    dense: Option<&Dense<N>>,
    observer: &mut dyn FnMut(f64, &[f64; N]),
) -> Result<(), IntegrateError> {
    while let Some(tau) = schedule.peek() {
        if tau > upto || (!inclusive && tau >= upto) {
            break;
        }
        let x = if tau == t_new {
            *x_new
        } else {
            match dense {
                Some(d) => d.eval(tau),
                // unreachable by construction: without dense output only the
                // step end itself can be emitted
                None => break,
            }
        };
        if let Some(i) = first_non_finite(&x) {
            return Err(IntegrateError::NonFinite {
                t: tau,
                x: x.to_vec(),
                what: format!("interpolated state component {i} is {}", x[i]),
            });
        }
        observer(tau, &x);
        schedule.advance();
    }
    Ok(())
}

fn invalid<T>(msg: String) -> Result<T, IntegrateError> {
    Err(IntegrateError::InvalidConfig(msg))
}

fn positive_finite(v: f64) -> bool {
    v.is_finite() && v > 0.0
}

fn validate<const N: usize>(
    p: &Problem<N>,
    cfg: &Config<N>,
    fixed: Option<f64>,
) -> Result<(), IntegrateError> {
    let Problem { t0, x0, t_end } = *p;
    if !t0.is_finite() {
        return invalid(format!("t0 = {t0} is not finite"));
    }
    if !t_end.is_finite() {
        return invalid(format!("t_end = {t_end} is not finite"));
    }
    if t_end < t0 {
        return invalid(format!(
            "t_end = {t_end} is before t0 = {t0} (only forward integration is supported)"
        ));
    }
    if let Some(i) = first_non_finite(&x0) {
        return invalid(format!("x0[{i}] = {} is not finite", x0[i]));
    }
    for i in 0..N {
        if !positive_finite(cfg.tol.rtol[i]) {
            return invalid(format!(
                "rtol[{i}] = {} must be finite and > 0",
                cfg.tol.rtol[i]
            ));
        }
        if !positive_finite(cfg.tol.atol[i]) {
            return invalid(format!(
                "atol[{i}] = {} must be finite and > 0",
                cfg.tol.atol[i]
            ));
        }
    }
    if let Some(step) = fixed
        && !positive_finite(step)
    {
        return invalid(format!("fixed step = {step} must be finite and > 0"));
    }
    if let Some(h0) = cfg.h0
        && !positive_finite(h0)
    {
        return invalid(format!("h0 = {h0} must be finite and > 0"));
    }
    if cfg.h_max.is_nan() || cfg.h_max <= 0.0 {
        return invalid(format!(
            "h_max = {} must be > 0 (f64::INFINITY for no limit)",
            cfg.h_max
        ));
    }
    if cfg.max_steps == 0 {
        return invalid("max_steps must be at least 1".to_string());
    }
    match &cfg.output {
        Output::Steps => {}
        Output::At(times) => {
            for (i, &tau) in times.iter().enumerate() {
                if !(tau >= t0 && tau <= t_end) {
                    return invalid(format!(
                        "Output::At time[{i}] = {tau} is outside [t0, t_end] = [{t0}, {t_end}]"
                    ));
                }
                if i > 0 && tau < times[i - 1] {
                    return invalid(format!(
                        "Output::At times must be non-decreasing: time[{i}] = {tau} < time[{}] = {}",
                        i - 1,
                        times[i - 1]
                    ));
                }
            }
        }
        Output::Grid(dt) => {
            if !positive_finite(*dt) {
                return invalid(format!("Output::Grid step = {dt} must be finite and > 0"));
            }
        }
    }
    Ok(())
}

/// The integration loop. `fixed = Some(h)` forces fixed steps of size `h`
/// (always for RK4; for the embedded methods it is a testing mode in which
/// every step is accepted regardless of the error estimate).
#[allow(clippy::too_many_arguments, clippy::too_many_lines)]
fn run<const N: usize, S: OdeSystem<N>>(
    sys: &mut S,
    p: Problem<N>,
    cfg: &Config<N>,
    scheme: Scheme,
    fixed: Option<f64>,
    events: &[&dyn EventFn<N>],
    observer: &mut dyn FnMut(f64, &[f64; N]),
) -> Result<Outcome<N>, IntegrateError> {
    validate(&p, cfg, fixed)?;
    let Problem { t0, x0, t_end } = p;
    let mut stats = Stats::default();
    let mut schedule = Schedule::new(&cfg.output, t0, t_end);
    let steps_output = matches!(cfg.output, Output::Steps);

    if steps_output {
        observer(t0, &x0);
    }
    emit_scheduled(&mut schedule, t0, true, t0, &x0, None, observer)?;
    if t_end == t0 {
        return Ok(Outcome {
            stop: Stop::Finished,
            t: t0,
            x: x0,
            stats,
            events: Vec::new(),
        });
    }

    // Buffers allocated once per call, never per step.
    let mut hits: Vec<EventHit<N>> = Vec::new();
    let mut g_prev = Vec::with_capacity(events.len());
    for (i, ev) in events.iter().enumerate() {
        let g = ev.value(t0, &x0);
        if !g.is_finite() {
            return Err(event_not_finite(i, *ev, t0, &x0, g));
        }
        g_prev.push(g);
    }
    let mut g_new = vec![0.0; events.len()];
    let mut crossings: Vec<(f64, usize, [f64; N])> = Vec::with_capacity(events.len());
    let need_dense = !events.is_empty() || !steps_output;

    let mut k = [[0.0; N]; MAX_STAGES];
    let mut t = t0;
    let mut x = x0;
    let mut f = eval_rhs(sys, t, &x, &mut stats)?;
    let h_max = cfg.h_max.min(t_end - t0);
    let iord = if scheme == Scheme::Dop853 { 8 } else { 5 };
    let mut h = match (fixed, cfg.h0) {
        (Some(hf), _) => hf,
        (None, Some(h0)) => h0.min(h_max),
        (None, None) => hinit(sys, t, &x, &f, iord, h_max, &cfg.tol, &mut stats)?,
    };
    let mut ctrl = Controller::new(scheme);
    let mut fixed_steps_done: usize = 0;

    loop {
        let attempts = stats.accepted + stats.rejected;
        if attempts >= cfg.max_steps {
            return Err(IntegrateError::TooManySteps { t, steps: attempts });
        }
        if !(h > 0.0 && h >= 16.0 * f64::EPSILON * t.abs()) {
            return Err(IntegrateError::StepUnderflow { t, h });
        }
        let mut last = false;
        let (h_step, t_new) = if let Some(hf) = fixed {
            let mut tn = t0 + (fixed_steps_done + 1) as f64 * hf;
            if tn >= t_end - 1e-9 * hf {
                tn = t_end;
                last = true;
            }
            (tn - t, tn)
        } else {
            // Hairer: stretch the last step by up to 1% to land on t_end
            if t + 1.01 * h >= t_end {
                h = t_end - t;
                last = true;
            }
            (h, if last { t_end } else { t + h })
        };

        let trial = attempt(scheme, sys, t, &x, &f, h_step, &cfg.tol, &mut k, &mut stats)?;
        let (x_new, err) = match trial {
            Trial::Done { x_new, err } => (x_new, err),
            Trial::Overflow {
                t: ts,
                x: xs,
                component,
            } => {
                if fixed.is_some() {
                    return Err(IntegrateError::NonFinite {
                        t: ts,
                        x: xs.to_vec(),
                        what: format!(
                            "stage state component {component} is {} (step {h_step} too large?)",
                            xs[component]
                        ),
                    });
                }
                (xs, f64::INFINITY)
            }
        };
        let mut h_next = h;
        if fixed.is_none() {
            let (accepted, h_new) = ctrl.decide(err, h_step, h_max);
            if !accepted {
                stats.rejected += 1;
                h = h_new;
                continue;
            }
            h_next = h_new;
        }

        // ---- accepted step ----
        stats.accepted += 1;
        if let Some(i) = first_non_finite(&x_new) {
            return Err(IntegrateError::NonFinite {
                t: t_new,
                x: x_new.to_vec(),
                what: format!("accepted state component {i} is {}", x_new[i]),
            });
        }
        let f_new = match scheme {
            Scheme::Dopri5 => k[6],
            Scheme::Rk4 => {
                k[4] = eval_rhs(sys, t_new, &x_new, &mut stats)?;
                if let Some((i, ratio)) = rk4_unstable(h_step, &x, &x_new, &k) {
                    return Err(IntegrateError::Unstable {
                        t: t_new,
                        h: h_step,
                        component: i,
                        ratio,
                    });
                }
                k[4]
            }
            Scheme::Dop853 => {
                k[12] = eval_rhs(sys, t_new, &x_new, &mut stats)?;
                k[12]
            }
        };
        // The dense output costs extra stages (three for DOP853): build it
        // only when this step needs it, for an event crossing to locate or a
        // requested output time strictly inside the step.
        let mut crossed = false;
        for (i, ev) in events.iter().enumerate() {
            let g1 = ev.value(t_new, &x_new);
            if !g1.is_finite() {
                return Err(event_not_finite(i, *ev, t_new, &x_new, g1));
            }
            g_new[i] = g1;
            crossed |= ev.direction().crosses(g_prev[i], g1);
        }
        let inside = !steps_output && schedule.peek().is_some_and(|tau| tau < t_new);
        let dense = if need_dense && (crossed || inside) {
            Some(build_dense(
                scheme, sys, t, &x, h_step, &x_new, &mut k, &mut stats,
            )?)
        } else {
            None
        };

        // ---- events ----
        let mut terminal: Option<(f64, usize, [f64; N])> = None;
        if let Some(d) = dense.as_ref().filter(|_| crossed) {
            crossings.clear();
            for (i, ev) in events.iter().enumerate() {
                let g1 = g_new[i];
                if ev.direction().crosses(g_prev[i], g1) {
                    let root = locate_root(
                        |s| ev.value(s, &d.eval(s)),
                        t,
                        g_prev[i],
                        t_new,
                        g1,
                        time_tolerance(t_new),
                    )
                    .map_err(|e| event_not_finite(i, *ev, e.t, &d.eval(e.t), e.value))?;
                    let te = root.t;
                    let xe = if te == t_new { x_new } else { d.eval(te) };
                    if let Some(c) = first_non_finite(&xe) {
                        return Err(IntegrateError::NonFinite {
                            t: te,
                            x: xe.to_vec(),
                            what: format!("interpolated state component {c} is {}", xe[c]),
                        });
                    }
                    crossings.push((te, i, xe));
                }
            }
            // in place, no allocation; ties broken by event index
            crossings.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            for &(te, i, xe) in &crossings {
                hits.push(EventHit {
                    index: i,
                    name: events[i].name().to_string(),
                    t: te,
                    x: xe,
                });
                if events[i].terminal() {
                    terminal = Some((te, i, xe));
                    break;
                }
            }
        }
        std::mem::swap(&mut g_prev, &mut g_new);

        if let Some((te, index, xe)) = terminal {
            emit_scheduled(
                &mut schedule,
                te,
                false,
                t_new,
                &x_new,
                dense.as_ref(),
                observer,
            )?;
            if steps_output {
                observer(te, &xe);
            }
            return Ok(Outcome {
                stop: Stop::Event {
                    index,
                    t: te,
                    x: xe,
                },
                t: te,
                x: xe,
                stats,
                events: hits,
            });
        }

        if steps_output {
            observer(t_new, &x_new);
        }
        emit_scheduled(
            &mut schedule,
            t_new,
            true,
            t_new,
            &x_new,
            dense.as_ref(),
            observer,
        )?;
        t = t_new;
        x = x_new;
        f = f_new;
        fixed_steps_done += 1;
        if last {
            return Ok(Outcome {
                stop: Stop::Finished,
                t,
                x,
                stats,
                events: hits,
            });
        }
        h = h_next;
    }
}

fn event_not_finite<const N: usize>(
    index: usize,
    ev: &dyn EventFn<N>,
    t: f64,
    x: &[f64; N],
    value: f64,
) -> IntegrateError {
    IntegrateError::NonFinite {
        t,
        x: x.to_vec(),
        what: format!("event {index} ({:?}) value is {value}", ev.name()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::events::{ClosureEvent, Direction};
    use std::f64::consts::{FRAC_PI_2, FRAC_PI_3, PI};

    type Sys2 = fn(f64, &[f64; 2]) -> Result<[f64; 2], String>;

    /// x'' = -x as a first-order system; with x0 = [1, 0]: x = cos t, v = -sin t.
    fn oscillator(_t: f64, x: &[f64; 2]) -> Result<[f64; 2], String> {
        Ok([x[1], -x[0]])
    }

    fn exact(t: f64) -> [f64; 2] {
        [t.cos(), -t.sin()]
    }

    fn err_inf(a: &[f64; 2], b: &[f64; 2]) -> f64 {
        (a[0] - b[0]).abs().max((a[1] - b[1]).abs())
    }

    fn cfg(method: Method, tol: f64) -> Config<2> {
        Config::new(method, Tolerances::scalar(tol, tol))
    }

    fn no_obs() -> impl FnMut(f64, &[f64; 2]) {
        |_t, _x| {}
    }

    /// Integrate the oscillator over [0, t_end], returning the outcome.
    fn osc(c: &Config<2>, t_end: f64) -> Outcome<2> {
        let mut sys: Sys2 = oscillator;
        integrate(&mut sys, 0.0, [1.0, 0.0], t_end, c, &[], &mut no_obs()).unwrap()
    }

    /// Fixed-step run of an embedded method (testing mode).
    fn osc_fixed(
        scheme: Scheme,
        h: f64,
        t_end: f64,
        output: Output,
    ) -> (Outcome<2>, Vec<(f64, [f64; 2])>) {
        let mut sys: Sys2 = oscillator;
        let mut c = cfg(Method::Dopri5, 1e-6);
        c.output = output;
        let mut rows = Vec::new();
        let out = run(
            &mut sys,
            Problem {
                t0: 0.0,
                x0: [1.0, 0.0],
                t_end,
            },
            &c,
            scheme,
            Some(h),
            &[],
            &mut |t, x| rows.push((t, *x)),
        )
        .unwrap();
        (out, rows)
    }

    fn observed_order(e_coarse: f64, e_fine: f64) -> f64 {
        (e_coarse / e_fine).log2()
    }

    #[test]
    fn rk4_order_four_on_oscillator() {
        let t_end = 10.0;
        let e = |step: f64| {
            err_inf(
                &osc(&cfg(Method::Rk4 { step }, 1e-6), t_end).x,
                &exact(t_end),
            )
        };
        let (e1, e2, e3) = (e(0.1), e(0.05), e(0.025));
        let (p1, p2) = (observed_order(e1, e2), observed_order(e2, e3));
        eprintln!(
            "rk4 errors {e1:.3e} {e2:.3e} {e3:.3e}, ratios {:.2} {:.2}, orders {p1:.3} {p2:.3}",
            e1 / e2,
            e2 / e3
        );
        assert!((3.7..4.3).contains(&p1), "order {p1}");
        assert!((3.7..4.3).contains(&p2), "order {p2}");
    }

    #[test]
    fn rk4_order_four_on_exponential_and_last_step_shortened() {
        // y' = y over [0, 1] with steps that do not divide 1: the last step is shortened
        let run1 = |step: f64| {
            let mut sys = |_t: f64, y: &[f64; 1]| Ok([y[0]]);
            let mut last_t = f64::NAN;
            let c = Config::new(Method::Rk4 { step }, Tolerances::scalar(1e-6, 1e-6));
            let out =
                integrate(&mut sys, 0.0, [1.0], 1.0, &c, &[], &mut |t, _| last_t = t).unwrap();
            assert_eq!(out.t, 1.0);
            assert_eq!(last_t, 1.0);
            assert_eq!(out.stats.accepted, (1.0 / step).ceil() as usize);
            (out.x[0] - 1f64.exp()).abs()
        };
        let (e1, e2) = (run1(0.3 / 4.0), run1(0.3 / 8.0));
        let p = observed_order(e1, e2);
        eprintln!("rk4 exp errors {e1:.3e} {e2:.3e} order {p:.3}");
        assert!((3.7..4.3).contains(&p), "order {p}");
    }

    #[test]
    fn rk4_evaluations_four_per_step() {
        let out = osc(&cfg(Method::Rk4 { step: 0.1 }, 1e-6), 1.0);
        assert_eq!(out.stats.accepted, 10);
        assert_eq!(out.stats.rejected, 0);
        assert_eq!(out.stats.evaluations, 1 + 4 * 10);
    }

    #[test]
    fn dopri5_error_falls_with_tolerance() {
        let t_end = 20.0;
        let mut prev = f64::INFINITY;
        let mut prev_steps = 0;
        for tol in [1e-4, 1e-6, 1e-8, 1e-10] {
            let out = osc(&cfg(Method::Dopri5, tol), t_end);
            let e = err_inf(&out.x, &exact(t_end));
            eprintln!("dopri5 tol {tol:e}: error {e:.3e}, {:?}", out.stats);
            assert!(e < prev, "error must fall: {e} !< {prev}");
            assert!(e < 1e3 * tol, "error {e} too large for tol {tol}");
            assert!(out.stats.accepted > prev_steps);
            prev = e;
            prev_steps = out.stats.accepted;
        }
    }

    #[test]
    fn dop853_error_falls_with_tolerance() {
        let t_end = 20.0;
        let mut prev = f64::INFINITY;
        for tol in [1e-4, 1e-6, 1e-8, 1e-10] {
            let out = osc(&cfg(Method::Dop853, tol), t_end);
            let e = err_inf(&out.x, &exact(t_end));
            eprintln!("dop853 tol {tol:e}: error {e:.3e}, {:?}", out.stats);
            assert!(e < prev, "error must fall: {e} !< {prev}");
            assert!(e < 1e3 * tol, "error {e} too large for tol {tol}");
            prev = e;
        }
    }

    #[test]
    fn dop853_ten_periods_at_rtol_1e12() {
        let t_end = 20.0 * PI;
        let out = osc(&cfg(Method::Dop853, 1e-12), t_end);
        let e = err_inf(&out.x, &exact(t_end));
        eprintln!(
            "dop853 rtol 1e-12 over 10 periods: error {e:.3e}, {:?}",
            out.stats
        );
        assert!(e < 1e-10, "error {e}");
    }

    #[test]
    fn evaluation_counts_show_fsal_reuse() {
        // DOPRI5: 1 (f(t0)) + 1 (hinit) + 6 per attempted step (k2..k7, k7 reused)
        let out = osc(&cfg(Method::Dopri5, 1e-6), 10.0);
        let s = out.stats;
        assert_eq!(s.evaluations, 2 + 6 * (s.accepted + s.rejected), "{s:?}");
        // DOP853: 1 + 1 + 11 per attempt + 1 per accepted step (FSAL) ...
        let out = osc(&cfg(Method::Dop853, 1e-6), 10.0);
        let s = out.stats;
        assert_eq!(
            s.evaluations,
            2 + 11 * (s.accepted + s.rejected) + s.accepted,
            "{s:?}"
        );
        // ... + 3 per accepted step that needs its dense output: here one
        // holding a grid point strictly inside (at most the 19 interior points
        // of the 0.5 grid over (0, 10)), never the others
        let mut c = cfg(Method::Dop853, 1e-6);
        c.output = Output::Grid(0.5);
        let s = osc(&c, 10.0).stats;
        let base = 2 + 11 * (s.accepted + s.rejected) + s.accepted;
        let dense = s.evaluations - base;
        assert!(
            dense.is_multiple_of(3) && dense > 0 && dense <= 3 * 19,
            "{s:?}"
        );
        // with h0 given, no hinit evaluation
        let mut c = cfg(Method::Dopri5, 1e-6);
        c.h0 = Some(0.01);
        let s = osc(&c, 10.0).stats;
        assert_eq!(s.evaluations, 1 + 6 * (s.accepted + s.rejected), "{s:?}");
    }

    #[test]
    fn dop853_fixed_step_order_eight() {
        let t_end = 10.0;
        let e = |h: f64| {
            err_inf(
                &osc_fixed(Scheme::Dop853, h, t_end, Output::Steps).0.x,
                &exact(t_end),
            )
        };
        let (e1, e2) = (e(0.5), e(0.25));
        let p = observed_order(e1, e2);
        eprintln!(
            "dop853 fixed errors {e1:.3e} {e2:.3e} ratio {:.1} order {p:.3}",
            e1 / e2
        );
        assert!(
            e2 > 1e-13,
            "fine error {e2} is at roundoff level: test meaningless"
        );
        assert!((7.5..8.5).contains(&p), "order {p}");
    }

    #[test]
    fn dopri5_fixed_step_order_five() {
        let t_end = 10.0;
        let e = |h: f64| {
            err_inf(
                &osc_fixed(Scheme::Dopri5, h, t_end, Output::Steps).0.x,
                &exact(t_end),
            )
        };
        let (e1, e2) = (e(0.1), e(0.05));
        let p = observed_order(e1, e2);
        eprintln!(
            "dopri5 fixed errors {e1:.3e} {e2:.3e} ratio {:.1} order {p:.3}",
            e1 / e2
        );
        assert!((4.7..5.3).contains(&p), "order {p}");
    }

    /// Max error of the dense output at the midpoints of the accepted steps,
    /// and max error at the step ends.
    fn midstep_errors(method: Method, tol: f64, t_end: f64) -> (f64, f64, usize) {
        let mut sys: Sys2 = oscillator;
        let c = cfg(method, tol);
        let mut step_rows = Vec::new();
        integrate(&mut sys, 0.0, [1.0, 0.0], t_end, &c, &[], &mut |t, x| {
            step_rows.push((t, *x))
        })
        .unwrap();
        let e_end = step_rows
            .iter()
            .map(|(t, x)| err_inf(x, &exact(*t)))
            .fold(0.0, f64::max);
        let mids: Vec<f64> = step_rows
            .windows(2)
            .map(|w| 0.5 * (w[0].0 + w[1].0))
            .collect();
        let mut c = c;
        c.output = Output::At(mids.clone());
        let mut mid_rows = Vec::new();
        let out = integrate(&mut sys, 0.0, [1.0, 0.0], t_end, &c, &[], &mut |t, x| {
            mid_rows.push((t, *x))
        })
        .unwrap();
        assert_eq!(
            out.stats.accepted,
            step_rows.len() - 1,
            "dense output must not change the steps"
        );
        let ts: Vec<f64> = mid_rows.iter().map(|r| r.0).collect();
        assert_eq!(ts, mids);
        let e_mid = mid_rows
            .iter()
            .map(|(t, x)| err_inf(x, &exact(*t)))
            .fold(0.0, f64::max);
        (e_mid, e_end, mids.len())
    }

    #[test]
    fn dense_output_dop853_midsteps() {
        for tol in [1e-6, 1e-10] {
            let (e_mid, e_end, n) = midstep_errors(Method::Dop853, tol, 4.0 * PI);
            eprintln!(
                "dop853 tol {tol:e}: {n} mid-steps, max error {e_mid:.3e} (step ends {e_end:.3e})"
            );
            assert!(e_mid < 100.0 * tol, "mid-step error {e_mid} vs tol {tol}");
            assert!(
                e_mid < 3.0 * e_end + tol,
                "mid-step error {e_mid} vs step-end error {e_end}"
            );
        }
    }

    #[test]
    fn dense_output_dopri5_midsteps() {
        for tol in [1e-5, 1e-8] {
            let (e_mid, e_end, n) = midstep_errors(Method::Dopri5, tol, 4.0 * PI);
            eprintln!(
                "dopri5 tol {tol:e}: {n} mid-steps, max error {e_mid:.3e} (step ends {e_end:.3e})"
            );
            assert!(e_mid < 100.0 * tol, "mid-step error {e_mid} vs tol {tol}");
            assert!(
                e_mid < 3.0 * e_end + tol,
                "mid-step error {e_mid} vs step-end error {e_end}"
            );
        }
    }

    #[test]
    fn dense_output_local_order() {
        // one step of length h from exact data; interpolant error at theta = 0.37
        // is O(h^(p+1)) with p the interpolant's order (7, 4, 3 for Hermite)
        let e = |scheme: Scheme, h: f64| {
            let tau = 0.37 * h;
            let (_, rows) = osc_fixed(scheme, h, h, Output::At(vec![tau]));
            assert_eq!(rows.len(), 1);
            err_inf(&rows[0].1, &exact(tau))
        };
        for (scheme, h, lo, hi) in [
            (Scheme::Dop853, 0.8, 7.5, 8.6),
            (Scheme::Dopri5, 0.2, 4.6, 5.4),
            (Scheme::Rk4, 0.2, 3.6, 4.4),
        ] {
            let (e1, e2) = (e(scheme, h), e(scheme, h / 2.0));
            let p = observed_order(e1, e2);
            eprintln!("{scheme:?} dense local errors {e1:.3e} {e2:.3e}, order {p:.2}");
            assert!((lo..hi).contains(&p), "{scheme:?}: local dense order {p}");
        }
    }

    fn x_event(
        name: &str,
        dir: Direction,
        terminal: bool,
    ) -> ClosureEvent<impl Fn(f64, &[f64; 2]) -> f64> {
        ClosureEvent::new(name, dir, terminal, |_t: f64, x: &[f64; 2]| x[0])
    }

    #[test]
    fn events_either_direction_on_cosine() {
        let ev = x_event("x = 0", Direction::Either, false);
        let mut sys: Sys2 = oscillator;
        for method in [Method::Dop853, Method::Dopri5] {
            let c = cfg(method, 1e-12);
            let out =
                integrate(&mut sys, 0.0, [1.0, 0.0], 10.0, &c, &[&ev], &mut no_obs()).unwrap();
            assert_eq!(out.stop, Stop::Finished);
            assert_eq!(out.t, 10.0);
            let want = [FRAC_PI_2, 3.0 * FRAC_PI_2, 5.0 * FRAC_PI_2];
            assert_eq!(out.events.len(), want.len(), "{:?}", out.events);
            for (hit, w) in out.events.iter().zip(want) {
                eprintln!(
                    "{method:?}: event at {:.15} (error {:.2e}), x = {:?}",
                    hit.t,
                    hit.t - w,
                    hit.x
                );
                assert!((hit.t - w).abs() < 1e-10, "{hit:?} vs {w}");
                assert!(hit.x[0].abs() < 1e-10);
                assert_eq!(hit.index, 0);
                assert_eq!(hit.name, "x = 0");
            }
        }
    }

    #[test]
    fn events_falling_and_rising_only() {
        let fall = x_event("fall", Direction::Falling, false);
        let rise = x_event("rise", Direction::Rising, false);
        let mut sys: Sys2 = oscillator;
        let c = cfg(Method::Dop853, 1e-12);
        let out = integrate(
            &mut sys,
            0.0,
            [1.0, 0.0],
            12.0,
            &c,
            &[&fall, &rise],
            &mut no_obs(),
        )
        .unwrap();
        let got: Vec<(usize, f64)> = out.events.iter().map(|h| (h.index, h.t)).collect();
        let want = [(0, FRAC_PI_2), (1, 1.5 * PI), (0, 2.5 * PI), (1, 3.5 * PI)];
        assert_eq!(got.len(), want.len(), "{got:?}");
        for ((gi, gt), (wi, wt)) in got.iter().zip(want) {
            assert_eq!(*gi, wi);
            assert!((gt - wt).abs() < 1e-10, "{gt} vs {wt}");
        }
    }

    #[test]
    fn terminal_event_stops_and_last_row_is_event() {
        let ev = x_event("rise", Direction::Rising, true);
        let mut sys: Sys2 = oscillator;
        for (method, tol_t) in [
            (Method::Dop853, 1e-10),
            (Method::Dopri5, 1e-8),
            (Method::Rk4 { step: 0.01 }, 1e-7),
        ] {
            let c = cfg(method, 1e-12);
            let mut rows = Vec::new();
            let out = integrate(&mut sys, 0.0, [1.0, 0.0], 10.0, &c, &[&ev], &mut |t, x| {
                rows.push((t, *x))
            })
            .unwrap();
            let te = 1.5 * PI;
            eprintln!(
                "{method:?}: terminal event at {:.15}, error {:.2e}",
                out.t,
                out.t - te
            );
            assert!((out.t - te).abs() < tol_t, "{method:?}: {}", out.t);
            match out.stop {
                Stop::Event { index, t, x } => {
                    assert_eq!(index, 0);
                    assert_eq!(t, out.t);
                    assert_eq!(x, out.x);
                }
                Stop::Finished => panic!("should stop at the event"),
            }
            let (t_last, x_last) = *rows.last().unwrap();
            assert_eq!(t_last, out.t, "last observed row must be at the event");
            assert_eq!(x_last, out.x);
            assert!(rows.windows(2).all(|w| w[0].0 < w[1].0));
            assert_eq!(out.events.len(), 1);
            // the returned time is on the post-crossing side
            assert!(out.x[0] >= 0.0);
        }
    }

    /// Classical RK4 on x'' = -x is stable for h < 2.78 (|hλ| on the
    /// imaginary axis): a step past that is reported as a numerical failure
    /// at once, a coarse stable one (h = 1.6, as in the event test) and a
    /// fine one are not.
    #[test]
    fn an_unstable_fixed_step_is_a_numerical_failure() {
        let mut sys: Sys2 = oscillator;
        for step in [0.01, 0.1, 1.6] {
            let c = cfg(Method::Rk4 { step }, 1e-6);
            let r = integrate(&mut sys, 0.0, [1.0, 0.0], 30.0, &c, &[], &mut no_obs());
            assert!(r.is_ok(), "h = {step}: {r:?}");
        }
        let c = cfg(Method::Rk4 { step: 3.5 }, 1e-6);
        let r = integrate(&mut sys, 0.0, [1.0, 0.0], 30.0, &c, &[], &mut no_obs());
        match r {
            Err(IntegrateError::Unstable { h, ratio, t, .. }) => {
                assert_eq!(h, 3.5);
                assert!(ratio > RK4_ALARM);
                assert!(t <= 2.0 * 3.5, "seen within two steps, at {t}");
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn earliest_of_several_events_in_one_step() {
        // one RK4 step of 1.6 covers both cos t = 0.5 (pi/3) and cos t = 0 (pi/2)
        let at_half =
            ClosureEvent::new("half", Direction::Falling, true, |_t: f64, x: &[f64; 2]| {
                x[0] - 0.5
            });
        let at_zero = x_event("zero", Direction::Falling, true);
        let mut sys: Sys2 = oscillator;
        let c = cfg(Method::Rk4 { step: 1.6 }, 1e-6);
        let out = integrate(
            &mut sys,
            0.0,
            [1.0, 0.0],
            3.0,
            &c,
            &[&at_zero, &at_half],
            &mut no_obs(),
        )
        .unwrap();
        assert_eq!(out.stats.accepted, 1);
        match out.stop {
            Stop::Event { index, t, .. } => {
                assert_eq!(index, 1, "the earlier event is the second in the list");
                // cubic Hermite over a step of 1.6 is coarse: ~1.5e-2 off
                assert!((t - FRAC_PI_3).abs() < 5e-2, "{t}");
            }
            Stop::Finished => panic!("should stop"),
        }
        assert_eq!(out.events.len(), 1, "the later crossing is not reached");
        // non-terminal: both recorded in time order, and integration continues
        let half_nt = ClosureEvent::new(
            "half",
            Direction::Falling,
            false,
            |_t: f64, x: &[f64; 2]| x[0] - 0.5,
        );
        let zero_nt = x_event("zero", Direction::Falling, false);
        let out = integrate(
            &mut sys,
            0.0,
            [1.0, 0.0],
            3.0,
            &c,
            &[&zero_nt, &half_nt],
            &mut no_obs(),
        )
        .unwrap();
        assert_eq!(out.stop, Stop::Finished);
        let idx: Vec<usize> = out.events.iter().map(|h| h.index).collect();
        assert_eq!(idx, vec![1, 0]);
        assert!(out.events[0].t < out.events[1].t);
        assert!(
            (out.events[1].t - FRAC_PI_2).abs() < 5e-2,
            "{:?}",
            out.events
        );
    }

    #[test]
    fn zero_at_start_does_not_retrigger_and_restart_is_clean() {
        // v = -sin t is exactly 0 at t = 0 and falls: not an event; next crossing at pi
        let v_ev = ClosureEvent::new("v", Direction::Either, true, |_t: f64, x: &[f64; 2]| x[1]);
        let mut sys: Sys2 = oscillator;
        let c = cfg(Method::Dop853, 1e-12);
        let out = integrate(&mut sys, 0.0, [1.0, 0.0], 10.0, &c, &[&v_ev], &mut no_obs()).unwrap();
        assert!((out.t - PI).abs() < 1e-10, "{}", out.t);
        // restart from the located event with the same event: next crossing at 2 pi
        let out2 = integrate(&mut sys, out.t, out.x, 10.0, &c, &[&v_ev], &mut no_obs()).unwrap();
        assert!(
            (out2.t - 2.0 * PI).abs() < 1e-9,
            "restart re-triggered at {}",
            out2.t
        );
        // same with a rising terminal event on x restarted at 3pi/2
        let ev = x_event("rise", Direction::Rising, true);
        let a = integrate(&mut sys, 0.0, [1.0, 0.0], 20.0, &c, &[&ev], &mut no_obs()).unwrap();
        let b = integrate(&mut sys, a.t, a.x, 20.0, &c, &[&ev], &mut no_obs()).unwrap();
        assert!((b.t - 3.5 * PI).abs() < 1e-9, "{} then {}", a.t, b.t);
    }

    #[test]
    fn output_modes() {
        let mut sys: Sys2 = oscillator;
        // Steps: first row t0, last t_end, increasing
        let mut rows = Vec::new();
        let c = cfg(Method::Dopri5, 1e-8);
        integrate(&mut sys, 0.5, exact(0.5), 3.0, &c, &[], &mut |t, x| {
            rows.push((t, *x))
        })
        .unwrap();
        assert_eq!(rows[0], (0.5, exact(0.5)));
        assert_eq!(rows.last().unwrap().0, 3.0);
        assert!(rows.windows(2).all(|w| w[0].0 < w[1].0));
        // At: exactly the requested times (t0 included when requested, duplicates kept)
        let want = vec![0.0, 0.5, 0.5, 1.0, 2.0, 3.0];
        let mut c = cfg(Method::Dop853, 1e-10);
        c.output = Output::At(want.clone());
        let mut rows = Vec::new();
        integrate(&mut sys, 0.0, [1.0, 0.0], 3.0, &c, &[], &mut |t, x| {
            rows.push((t, *x))
        })
        .unwrap();
        assert_eq!(rows.iter().map(|r| r.0).collect::<Vec<_>>(), want);
        assert_eq!(rows[0].1, [1.0, 0.0]);
        for (t, x) in &rows {
            assert!(err_inf(x, &exact(*t)) < 1e-8, "{t}: {x:?}");
        }
        // At without t0: no row at t0
        c.output = Output::At(vec![1.0]);
        let mut ts = Vec::new();
        integrate(&mut sys, 0.0, [1.0, 0.0], 3.0, &c, &[], &mut |t, _| {
            ts.push(t)
        })
        .unwrap();
        assert_eq!(ts, vec![1.0]);
        // Grid: t0, t0 + dt, ..., plus t_end; no near-duplicate at t_end
        for (dt, want) in [
            (0.3, vec![0.0, 0.3, 0.6, 0.9, 1.0]),
            (0.25, vec![0.0, 0.25, 0.5, 0.75, 1.0]),
            (0.1, (0..=10).map(|k| k as f64 * 0.1).collect()),
        ] {
            c.output = Output::Grid(dt);
            let mut ts = Vec::new();
            integrate(&mut sys, 0.0, [1.0, 0.0], 1.0, &c, &[], &mut |t, _| {
                ts.push(t)
            })
            .unwrap();
            assert_eq!(ts.len(), want.len(), "dt {dt}: {ts:?}");
            for (a, b) in ts.iter().zip(&want) {
                assert!((a - b).abs() < 1e-12, "dt {dt}: {ts:?}");
            }
            assert_eq!(*ts.last().unwrap(), 1.0);
        }
    }

    #[test]
    fn at_and_grid_with_terminal_event_stop_before_event() {
        let ev = x_event("rise", Direction::Rising, true);
        let mut sys: Sys2 = oscillator;
        let mut c = cfg(Method::Dop853, 1e-10);
        c.output = Output::At(vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        let mut ts = Vec::new();
        let out = integrate(&mut sys, 0.0, [1.0, 0.0], 6.0, &c, &[&ev], &mut |t, _| {
            ts.push(t)
        })
        .unwrap();
        assert!((out.t - 1.5 * PI).abs() < 1e-10);
        assert_eq!(
            ts,
            vec![1.0, 2.0, 3.0, 4.0],
            "only times before the event, no event row"
        );
        c.output = Output::Grid(1.0);
        let mut ts = Vec::new();
        integrate(&mut sys, 0.0, [1.0, 0.0], 6.0, &c, &[&ev], &mut |t, _| {
            ts.push(t)
        })
        .unwrap();
        assert_eq!(ts, vec![0.0, 1.0, 2.0, 3.0, 4.0]);
    }

    #[test]
    fn trivial_interval() {
        let mut sys: Sys2 = oscillator;
        let mut rows = Vec::new();
        let out = integrate(
            &mut sys,
            1.0,
            [1.0, 2.0],
            1.0,
            &cfg(Method::Dop853, 1e-6),
            &[],
            &mut |t, x| rows.push((t, *x)),
        )
        .unwrap();
        assert_eq!(rows, vec![(1.0, [1.0, 2.0])]);
        assert_eq!(out.stop, Stop::Finished);
        assert_eq!((out.t, out.x), (1.0, [1.0, 2.0]));
        assert_eq!(out.stats, Stats::default());
    }

    #[test]
    fn nan_derivative_is_non_finite_error() {
        for method in [Method::Rk4 { step: 0.1 }, Method::Dopri5, Method::Dop853] {
            let mut sys = |t: f64, x: &[f64; 2]| {
                Ok(if t > 1.0 {
                    [x[1], f64::NAN]
                } else {
                    [x[1], -x[0]]
                })
            };
            let mut saw_nan = false;
            let mut c = cfg(method, 1e-8);
            c.output = Output::Grid(0.05);
            let e = integrate(&mut sys, 0.0, [1.0, 0.0], 3.0, &c, &[], &mut |t, x| {
                saw_nan |= !t.is_finite() || x.iter().any(|v| !v.is_finite());
            })
            .unwrap_err();
            assert!(!saw_nan, "the observer got a NaN");
            match &e {
                IntegrateError::NonFinite { t, x, what } => {
                    assert!(*t > 1.0 && *t < 1.2, "{t}");
                    assert_eq!(x.len(), 2);
                    assert!(what.contains("component 1"), "{what}");
                }
                other => panic!("{method:?}: wrong error {other:?}"),
            }
            let msg = e.to_string();
            eprintln!("{msg}");
            assert!(
                msg.contains("t = 1.") && msg.contains("x = [") && msg.contains("NaN"),
                "{msg}"
            );
            assert!(!msg.contains('\n'));
        }
    }

    #[test]
    fn model_error_propagates() {
        for method in [Method::Rk4 { step: 0.1 }, Method::Dopri5, Method::Dop853] {
            let mut sys = |_t: f64, x: &[f64; 2]| {
                if x[0] < 0.5 {
                    Err(format!("surface not differentiable at x = {}", x[0]))
                } else {
                    Ok([x[1], -x[0]])
                }
            };
            let e = integrate(
                &mut sys,
                0.0,
                [1.0, 0.0],
                3.0,
                &cfg(method, 1e-8),
                &[],
                &mut no_obs(),
            )
            .unwrap_err();
            match &e {
                IntegrateError::Model { t, x, cause } => {
                    assert!(x[0] < 0.5 && (0.9..1.1).contains(t), "{t} {x:?}");
                    assert!(cause.starts_with("surface not differentiable"));
                }
                other => panic!("{method:?}: wrong error {other:?}"),
            }
            let msg = e.to_string();
            assert!(
                msg.contains("surface not differentiable")
                    && msg.contains("t = ")
                    && msg.contains("x = ["),
                "{msg}"
            );
        }
    }

    #[test]
    fn non_finite_event_value_is_error() {
        let ev = ClosureEvent::new("bad", Direction::Either, false, |t: f64, _x: &[f64; 2]| {
            if t > 1.0 { f64::NAN } else { 1.0 }
        });
        let mut sys: Sys2 = oscillator;
        let e = integrate(
            &mut sys,
            0.0,
            [1.0, 0.0],
            3.0,
            &cfg(Method::Dopri5, 1e-8),
            &[&ev],
            &mut no_obs(),
        )
        .unwrap_err();
        assert!(
            matches!(&e, IntegrateError::NonFinite { what, .. } if what.contains("event 0")),
            "{e}"
        );
    }

    #[test]
    fn bad_config_rejected() {
        let mut sys: Sys2 = oscillator;
        let good = cfg(Method::Dopri5, 1e-6);
        let check = |c: &Config<2>, t0: f64, x0: [f64; 2], t_end: f64, needle: &str| {
            let mut sys: Sys2 = oscillator;
            let mut called = false;
            let e =
                integrate(&mut sys, t0, x0, t_end, c, &[], &mut |_, _| called = true).unwrap_err();
            assert!(!called, "observer called for an invalid config");
            match &e {
                IntegrateError::InvalidConfig(m) => {
                    assert!(m.contains(needle), "{m:?} should mention {needle:?}")
                }
                other => panic!("expected InvalidConfig for {needle}, got {other:?}"),
            }
        };
        check(&good, 1.0, [1.0, 0.0], 0.0, "t_end");
        check(&good, f64::NAN, [1.0, 0.0], 1.0, "t0");
        check(&good, 0.0, [1.0, 0.0], f64::INFINITY, "t_end");
        check(&good, 0.0, [f64::NAN, 0.0], 1.0, "x0[0]");
        check(&good, 0.0, [1.0, f64::INFINITY], 1.0, "x0[1]");
        let mut c = good.clone();
        c.tol.rtol[1] = 0.0;
        check(&c, 0.0, [1.0, 0.0], 1.0, "rtol[1]");
        let mut c = good.clone();
        c.tol.atol[0] = -1e-9;
        check(&c, 0.0, [1.0, 0.0], 1.0, "atol[0]");
        let mut c = good.clone();
        c.tol.atol[0] = f64::NAN;
        check(&c, 0.0, [1.0, 0.0], 1.0, "atol[0]");
        check(
            &cfg(Method::Rk4 { step: 0.0 }, 1e-6),
            0.0,
            [1.0, 0.0],
            1.0,
            "step",
        );
        check(
            &cfg(Method::Rk4 { step: -0.1 }, 1e-6),
            0.0,
            [1.0, 0.0],
            1.0,
            "step",
        );
        check(
            &cfg(Method::Rk4 { step: f64::NAN }, 1e-6),
            0.0,
            [1.0, 0.0],
            1.0,
            "step",
        );
        let mut c = good.clone();
        c.h0 = Some(0.0);
        check(&c, 0.0, [1.0, 0.0], 1.0, "h0");
        let mut c = good.clone();
        c.h_max = 0.0;
        check(&c, 0.0, [1.0, 0.0], 1.0, "h_max");
        let mut c = good.clone();
        c.max_steps = 0;
        check(&c, 0.0, [1.0, 0.0], 1.0, "max_steps");
        let mut c = good.clone();
        c.output = Output::At(vec![0.5, 1.5]);
        check(&c, 0.0, [1.0, 0.0], 1.0, "outside");
        c.output = Output::At(vec![-0.5]);
        check(&c, 0.0, [1.0, 0.0], 1.0, "outside");
        c.output = Output::At(vec![f64::NAN]);
        check(&c, 0.0, [1.0, 0.0], 1.0, "outside");
        c.output = Output::At(vec![0.5, 0.25]);
        check(&c, 0.0, [1.0, 0.0], 1.0, "non-decreasing");
        c.output = Output::Grid(0.0);
        check(&c, 0.0, [1.0, 0.0], 1.0, "Grid");
        // the good config works
        integrate(&mut sys, 0.0, [1.0, 0.0], 1.0, &good, &[], &mut no_obs()).unwrap();
    }

    #[test]
    fn step_underflow_at_singularity() {
        // y' = y^2, y(0) = 1: y = 1/(1 - t) blows up at t = 1
        let mut sys = |_t: f64, y: &[f64; 1]| Ok([y[0] * y[0]]);
        for method in [Method::Dopri5, Method::Dop853] {
            let c = Config::new(method, Tolerances::scalar(1e-8, 1e-8));
            let e = integrate(&mut sys, 0.0, [1.0], 2.0, &c, &[], &mut |_, _| {}).unwrap_err();
            eprintln!("{method:?}: {e}");
            match e {
                IntegrateError::StepUnderflow { t, h } => {
                    assert!((t - 1.0).abs() < 1e-3, "{t}");
                    assert!(h < 16.0 * f64::EPSILON * t.abs());
                }
                other => panic!("{method:?}: expected StepUnderflow, got {other:?}"),
            }
        }
    }

    #[test]
    fn too_many_steps() {
        let mut c = cfg(Method::Dopri5, 1e-10);
        c.max_steps = 20;
        let mut sys: Sys2 = oscillator;
        let e = integrate(&mut sys, 0.0, [1.0, 0.0], 100.0, &c, &[], &mut no_obs()).unwrap_err();
        assert!(
            matches!(e, IntegrateError::TooManySteps { steps: 20, t } if t > 0.0 && t < 100.0),
            "{e:?}"
        );
        let mut c = cfg(Method::Rk4 { step: 0.1 }, 1e-6);
        c.max_steps = 10;
        assert!(integrate(&mut sys, 0.0, [1.0, 0.0], 1.0, &c, &[], &mut no_obs()).is_ok());
        assert!(matches!(
            integrate(&mut sys, 0.0, [1.0, 0.0], 1.05, &c, &[], &mut no_obs()),
            Err(IntegrateError::TooManySteps { steps: 10, .. })
        ));
    }

    #[test]
    fn h_max_bounds_steps() {
        let mut c = cfg(Method::Dop853, 1e-6);
        c.h_max = 0.1;
        let mut ts = Vec::new();
        let mut sys: Sys2 = oscillator;
        integrate(&mut sys, 0.0, [1.0, 0.0], 5.0, &c, &[], &mut |t, _| {
            ts.push(t)
        })
        .unwrap();
        assert!(
            ts.windows(2).all(|w| w[1] - w[0] <= 0.1 * (1.0 + 1e-12)),
            "{ts:?}"
        );
    }

    #[test]
    fn overflowing_trial_step_is_rejected_not_fatal() {
        // a huge h0 makes the first DOPRI5 trial on a fast exponential overflow:
        // the step must be rejected and retried, not reported as an error
        let mut sys = |_t: f64, y: &[f64; 1]| Ok([200.0 * y[0]]);
        let mut c = Config::new(Method::Dopri5, Tolerances::scalar(1e-6, 1e-6));
        c.h0 = Some(10.0);
        let out = integrate(&mut sys, 0.0, [1.0], 1.0, &c, &[], &mut |_, _| {}).unwrap();
        assert!(out.stats.rejected > 0);
        assert!(
            ((out.x[0] - 200f64.exp()) / 200f64.exp()).abs() < 1e-4,
            "{:?}",
            out.x
        );
    }

    /// Hairer's driver for DOPRI5 on the Arenstorf orbit (rtol = atol = 1e-7,
    /// h0 = 1e-4, default controller); reference output of the Fortran code,
    /// as run by cpmech/hwode (`examples/dopri5_aren.f`).
    #[test]
    #[allow(clippy::excessive_precision)]
    fn dopri5_reproduces_hairer_arenstorf_run() {
        const MU: f64 = 0.012277471;
        let mut sys = |_t: f64, y: &[f64; 4]| {
            let mup = 1.0 - MU;
            let r1 = (y[0] + MU).powi(2) + y[1] * y[1];
            let r1 = r1 * r1.sqrt();
            let r2 = (y[0] - mup).powi(2) + y[1] * y[1];
            let r2 = r2 * r2.sqrt();
            Ok([
                y[2],
                y[3],
                y[0] + 2.0 * y[3] - mup * (y[0] + MU) / r1 - MU * (y[0] - mup) / r2,
                y[1] - 2.0 * y[2] - mup * y[1] / r1 - MU * y[1] / r2,
            ])
        };
        let x0 = [0.994, 0.0, 0.0, -2.00158510637908252240537862224];
        let t_end = 17.0652165601579625588917206249;
        let mut c = Config::new(Method::Dopri5, Tolerances::scalar(1e-7, 1e-7));
        c.h0 = Some(1e-4);
        c.output = Output::At((1..=17).map(f64::from).chain([t_end]).collect());
        let mut rows = Vec::new();
        let out = integrate(&mut sys, 0.0, x0, t_end, &c, &[], &mut |t, x| {
            rows.push((t, *x))
        })
        .unwrap();
        eprintln!("arenstorf dopri5: {:?}, final {:?}", out.stats, out.x);
        // Fortran: 238 steps, 217 accepted, 21 rejected, 1430 evaluations
        // (it always counts 2 for the start, we count 1 when h0 is given)
        assert_eq!((out.stats.accepted, out.stats.rejected), (217, 21));
        assert_eq!(out.stats.evaluations, 1429);
        let reference = [
            (
                1,
                [
                    3.132838429324978E-01,
                    3.480091155210374E-01,
                    -1.042618215839560E+00,
                    6.733839248384575E-01,
                ],
            ),
            (
                5,
                [
                    2.268867961342928E-02,
                    8.665401519108538E-01,
                    -1.177361292733348E-01,
                    -4.217863140456828E-01,
                ],
            ),
            (
                12,
                [
                    1.314719824382037E-02,
                    -8.385751955510712E-01,
                    1.752757009860339E-01,
                    -4.358668845307599E-01,
                ],
            ),
            (
                17,
                [
                    9.413011551544933E-01,
                    3.531669084568508E-02,
                    6.983649876011137E-01,
                    -1.853067154749635E-01,
                ],
            ),
            (
                18,
                [
                    9.940021704030663E-01,
                    9.040891036151961E-06,
                    1.459758305600828E-03,
                    -2.001245515834718E+00,
                ],
            ),
        ];
        for (i, want) in reference {
            let (t, got) = rows[i - 1];
            // same steps, so agreement to round-off; the last row is close to
            // a primary, where an ulp in t moves the velocity by ~1e-11
            let bound = if i == 18 { 1e-10 } else { 1e-12 };
            for j in 0..4 {
                assert!(
                    (got[j] - want[j]).abs() < bound,
                    "t = {t}, component {j}: {} vs {}",
                    got[j],
                    want[j]
                );
            }
        }
    }

    /// Hairer's driver for DOP853 on van der Pol, eps = 1e-3 (rtol = atol =
    /// 1e-9, h0 = 1e-6); reference output of the Fortran code (cpmech/hwode
    /// `examples/dop853_vdp.f`), dense output by `contd8` at 0.1, 0.2, ...
    #[test]
    #[allow(clippy::excessive_precision)]
    fn dop853_reproduces_hairer_van_der_pol_run() {
        let mut sys =
            |_t: f64, y: &[f64; 2]| Ok([y[1], ((1.0 - y[0] * y[0]) * y[1] - y[0]) / 1e-3]);
        let mut c = Config::new(Method::Dop853, Tolerances::scalar(1e-9, 1e-9));
        c.h0 = Some(1e-6);
        c.output = Output::At((1..=19).map(|k| f64::from(k) * 0.1).chain([2.0]).collect());
        let mut rows = Vec::new();
        let out = integrate(&mut sys, 0.0, [2.0, 0.0], 2.0, &c, &[], &mut |t, x| {
            rows.push((t, *x))
        })
        .unwrap();
        eprintln!("van der Pol dop853: {:?}, final {:?}", out.stats, out.x);
        // Fortran: 1469 steps, 1348 accepted, 121 rejected, 21553 evaluations
        // (2 at the start + 11 per step + 1 + 3 dense stages per accepted
        // step). We book one start-up call fewer, and build the dense output
        // only for the 19 steps that hold an output time strictly inside:
        // the same steps, 3 x (1348 - 19) evaluations fewer.
        assert_eq!((out.stats.accepted, out.stats.rejected), (1348, 121));
        assert_eq!(out.stats.evaluations, 21553 - 1 - 3 * (1348 - 19));
        let reference = [
            (1, [1.931611417501184E+00, -7.070951240604973E-01]),
            (8, [1.102733648413240E+00, -4.482889108091831E+00]),
            (9, [-1.959570969570627E+00, 6.898639929483857E-01]),
            (16, [-1.227570508060995E+00, 2.379082947865465E+00]),
            (19, [1.843292936171062E+00, -7.685214701753735E-01]),
            (20, [1.763234540172087E+00, -8.356886819301910E-01]),
        ];
        for (i, want) in reference {
            let (t, got) = rows[i - 1];
            // same steps; round-off is amplified right after the fast transitions
            for j in 0..2 {
                assert!(
                    (got[j] - want[j]).abs() < 1e-10 * want[j].abs().max(1.0),
                    "t = {t}, component {j}: {} vs {}",
                    got[j],
                    want[j]
                );
            }
        }
    }
}
