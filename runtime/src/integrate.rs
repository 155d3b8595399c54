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
    /// Number of stages needed for `x_new` (stage 0 included).
    stages: usize,
}

static RK4: Tableau = Tableau {
    c: &[0.0, 0.5, 0.5, 1.0],
    a: &[&[], &[(0, 0.5)], &[(1, 0.5)], &[(2, 1.0)]],
    b: &[(0, 1.0 / 6.0), (1, 1.0 / 3.0), (2, 1.0 / 3.0), (3, 1.0 / 6.0)],
    stages: 4,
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
    stages: 6,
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
    stages: 12,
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

impl Scheme {
    fn tableau(self) -> &'static Tableau {
        match self {
            Scheme::Rk4 => &RK4,
            Scheme::Dopri5 => &DOPRI5,
            Scheme::Dop853 => &DOP853,
        }
    }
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

/// `x + h * sum_j a_j k_j`.
fn combine<const N: usize>(
    x: &[f64; N],
    h: f64,
    row: Row,
    k: &[[f64; N]; MAX_STAGES],
) -> [f64; N] {
    let mut y = [0.0; N];
    for (i, yi) in y.iter_mut().enumerate() {
        let s: f64 = row.iter().map(|&(j, a)| a * k[j][i]).sum();
        *yi = x[i] + h * s;
    }
    y
}

/// `h * sum_j a_j k_j`.
fn weighted<const N: usize>(h: f64, row: Row, k: &[[f64; N]; MAX_STAGES]) -> [f64; N] {
    let mut y = [0.0; N];
    for (i, yi) in y.iter_mut().enumerate() {
        let s: f64 = row.iter().map(|&(j, a)| a * k[j][i]).sum();
        *yi = h * s;
    }
    y
}

/// Evaluate the right-hand side, counting it, mapping a model error and
/// rejecting non-finite derivatives.
fn eval_rhs<const N: usize, S: OdeSystem<N>>(
    sys: &mut S,
    t: f64,
    x: &[f64; N],
    stats: &mut Stats,
) -> Result<[f64; N], IntegrateError> {
    stats.evaluations += 1;
    let f = sys.rhs(t, x).map_err(|cause| IntegrateError::Model {
        t,
        x: x.to_vec(),
        cause,
    })?;
    if let Some(i) = first_non_finite(&f) {
        return Err(IntegrateError::NonFinite {
            t,
            x: x.to_vec(),
            what: format!("right-hand side component {i} is {}", f[i]),
        });
    }
    Ok(f)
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
    let tab = scheme.tableau();
    k[0] = *f0;
    for i in 1..tab.stages {
        let ts = t + tab.c[i] * h;
        let y = combine(x, h, tab.a[i], k);
        if let Some(component) = first_non_finite(&y) {
            return Ok(Trial::Overflow {
                t: ts,
                x: y,
                component,
            });
        }
        k[i] = eval_rhs(sys, ts, &y, stats)?;
    }
    let x_new = combine(x, h, tab.b, k);
    if let Some(component) = first_non_finite(&x_new) {
        return Ok(Trial::Overflow {
            t: t + h,
            x: x_new,
            component,
        });
    }
    let err = match scheme {
        Scheme::Rk4 => 0.0,
        Scheme::Dopri5 => {
            k[6] = eval_rhs(sys, t + h, &x_new, stats)?;
            dopri5_error(x, &x_new, h, tol, k)
        }
        Scheme::Dop853 => dop853_error(x, &x_new, h, tol, k),
    };
    Ok(Trial::Done { x_new, err })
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
fn dop853_error<const N: usize>(
    x: &[f64; N],
    x_new: &[f64; N],
    h: f64,
    tol: &Tolerances<N>,
    k: &[[f64; N]; MAX_STAGES],
) -> f64 {
    if N == 0 {
        return 0.0;
    }
    let bsum = weighted(1.0, dop853::B, k);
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
        let fac11 = err.powf(self.expo1);
        if err <= 1.0 {
            // Lund stabilisation
            let fac = fac11 / self.facold.powf(self.beta);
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
                k[4]
            }
            Scheme::Dop853 => {
                k[12] = eval_rhs(sys, t_new, &x_new, &mut stats)?;
                k[12]
            }
        };
        let dense = if need_dense {
            Some(build_dense(
                scheme, sys, t, &x, h_step, &x_new, &mut k, &mut stats,
            )?)
        } else {
            None
        };

        // ---- events ----
        let mut terminal: Option<(f64, usize, [f64; N])> = None;
        if let Some(d) = dense.as_ref().filter(|_| !events.is_empty()) {
            crossings.clear();
            for (i, ev) in events.iter().enumerate() {
                let g1 = ev.value(t_new, &x_new);
                if !g1.is_finite() {
                    return Err(event_not_finite(i, *ev, t_new, &x_new, g1));
                }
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
                g_new[i] = g1;
            }
            std::mem::swap(&mut g_prev, &mut g_new);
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
                stop: Stop::Event { index, t: te, x: xe },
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

