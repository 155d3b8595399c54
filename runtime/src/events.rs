//! Event functions and root location on dense output.
//!
//! An event is a scalar function `g(t, x)` of the time and the state. After
//! every accepted step the integrator ([`crate::ode::integrate`])
//! compares the sign of `g` at the step end with its sign at the step start;
//! when the sign changed in the direction the event asks for
//! ([`Direction::crosses`]) the crossing is located on the step's dense output
//! with [`locate_root`] (Illinois regula falsi with a bisection safeguard),
//! to a bracket no wider than [`time_tolerance`] (1e-12 absolute, or 4 ulps
//! of `t` when that is larger).
//!
//! A value that is exactly zero at the step start does not count as a sign,
//! so an event that was just located (the located time is on the far side of
//! the crossing, where `g` already has its new sign or is zero) does not fire
//! again when the integration is restarted from there.
//!
//! Limitation: only sign changes between the two ends of a step are seen. An
//! event function that crosses zero twice inside one step is missed; bound
//! the step with [`crate::ode::Config::h_max`] if this matters.

/// Which zero crossings of an event function trigger the event.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Direction {
    /// From negative to non-negative (`g` increasing through zero).
    Rising,
    /// From positive to non-positive (`g` decreasing through zero).
    Falling,
    /// Both rising and falling crossings.
    Either,
}

impl Direction {
    /// Does going from `g_start` (value at the step start) to `g_end` (value
    /// at the step end) count as a crossing in this direction?
    ///
    /// A start value of exactly `0.0` never triggers (the crossing, if any,
    /// was already reported when that zero was reached). An end value of
    /// exactly `0.0` does trigger, so a root that falls exactly on a step end
    /// is reported once. NaN values never trigger.
    #[must_use]
    pub fn crosses(self, g_start: f64, g_end: f64) -> bool {
        let rising = g_start < 0.0 && g_end >= 0.0;
        let falling = g_start > 0.0 && g_end <= 0.0;
        match self {
            Direction::Rising => rising,
            Direction::Falling => falling,
            Direction::Either => rising || falling,
        }
    }
}

/// A scalar event function `g(t, x)` whose zero crossings are located
/// during integration.
pub trait EventFn<const N: usize> {
    /// The value `g(t, x)`; the event happens where it crosses zero.
    fn value(&self, t: f64, x: &[f64; N]) -> f64;
    /// Which crossings count.
    fn direction(&self) -> Direction;
    /// `true`: integration stops at the first such crossing;
    /// `false`: the crossing is recorded and integration continues.
    fn terminal(&self) -> bool;
    /// A name for reports (copied into [`EventHit::name`]).
    fn name(&self) -> &str;
}

/// One located event crossing.
#[derive(Clone, Debug, PartialEq)]
pub struct EventHit<const N: usize> {
    /// Index of the event in the slice passed to the integrator.
    pub index: usize,
    /// The event's [`EventFn::name`].
    pub name: String,
    /// Located time of the crossing.
    pub t: f64,
    /// State at `t`, from the step's dense output.
    pub x: [f64; N],
}

/// An [`EventFn`] made from a closure, for the common case.
///
/// ```
/// use kanegen_runtime::events::{ClosureEvent, Direction, EventFn};
/// // stop when the first component falls through zero
/// let ev = ClosureEvent::new("x0 = 0", Direction::Falling, true, |_t: f64, x: &[f64; 2]| x[0]);
/// assert_eq!(ev.value(0.0, &[0.5, 1.0]), 0.5);
/// let _as_dyn: &dyn EventFn<2> = &ev;
/// ```
#[derive(Clone, Debug)]
pub struct ClosureEvent<F> {
    name: String,
    direction: Direction,
    terminal: bool,
    f: F,
}

impl<F> ClosureEvent<F> {
    /// An event named `name` with function `f`, triggering on `direction`
    /// crossings, stopping the integration when `terminal`.
    pub fn new(name: impl Into<String>, direction: Direction, terminal: bool, f: F) -> Self {
        Self {
            name: name.into(),
            direction,
            terminal,
            f,
        }
    }
}

impl<const N: usize, F: Fn(f64, &[f64; N]) -> f64> EventFn<N> for ClosureEvent<F> {
    fn value(&self, t: f64, x: &[f64; N]) -> f64 {
        (self.f)(t, x)
    }
    fn direction(&self) -> Direction {
        self.direction
    }
    fn terminal(&self) -> bool {
        self.terminal
    }
    fn name(&self) -> &str {
        &self.name
    }
}

/// Absolute tolerance used to locate events near time `t`:
/// `max(1e-12, 4 * eps * |t|)` (1e-12 unless `|t|` is so large that 1e-12
/// is below a few ulps of `t`).
#[must_use]
pub fn time_tolerance(t: f64) -> f64 {
    f64::max(1e-12, 4.0 * f64::EPSILON * t.abs())
}

/// A root located by [`locate_root`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Root {
    /// The reported root: equal to [`Root::post`].
    pub t: f64,
    /// End of the final bracket on the side where `g` still has its
    /// pre-crossing sign.
    pub pre: f64,
    /// End of the final bracket on the side where `g` has its post-crossing
    /// sign or is exactly zero. `|post - pre| <= tol` unless a zero was hit
    /// exactly (then `post` is that zero).
    pub post: f64,
    /// Number of evaluations of `g` made.
    pub evaluations: usize,
}

/// [`locate_root`] met a value of `g` that is not finite.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
#[error("event function is not finite ({value}) at t = {t} while locating a root")]
pub struct NonFiniteValue {
    /// Where `g` was evaluated.
    pub t: f64,
    /// The value it returned.
    pub value: f64,
}

/// Maximum number of evaluations in [`locate_root`]; bisection alone needs
/// about 60 to shrink any bracket of `f64`s to a few ulps.
const MAX_ROOT_EVALUATIONS: usize = 200;

/// Locate a zero of `g` between `t_pre` and `t_post` (in either order).
///
/// `g_pre = g(t_pre)` must be non-zero and `g_post = g(t_post)` must have the
/// opposite sign or be zero. Uses the Illinois variant of regula falsi
/// (superlinear), with two safeguards that guarantee the bracket shrinks to
/// `tol`: a trial point is kept at least `tol/2` inside the bracket, and a
/// bisection is forced whenever two iterations failed to halve the bracket.
///
/// Returns the final bracket; [`Root::t`] is its post-crossing end, so that
/// `g(root.t)` has the post-crossing sign (or is zero), which keeps a restart
/// from `root.t` from seeing the same crossing again.
///
/// # Errors
/// [`NonFiniteValue`] if `g` returns NaN or an infinity inside the bracket.
///
/// # Panics
/// Never; if the preconditions are violated the bracket is still shrunk, but
/// the result is meaningless.
pub fn locate_root<F: FnMut(f64) -> f64>(
    mut g: F,
    t_pre: f64,
    g_pre: f64,
    t_post: f64,
    g_post: f64,
    tol: f64,
) -> Result<Root, NonFiniteValue> {
    let mut root = Root {
        t: t_post,
        pre: t_pre,
        post: t_post,
        evaluations: 0,
    };
    if g_post == 0.0 {
        return Ok(root);
    }
    let sign_pre = g_pre.signum();
    let (mut a, mut fa) = (t_pre, g_pre); // pre-crossing end
    let (mut b, mut fb) = (t_post, g_post); // post-crossing end
    // side of the last replaced end: -1 pre, +1 post, 0 none yet
    let mut last_side = 0i8;
    let mut width_at_check = (b - a).abs();
    let mut since_check = 0;
    let mut force_bisect = false;
    while (b - a).abs() > tol && root.evaluations < MAX_ROOT_EVALUATIONS {
        let (lo, hi) = if a < b { (a, b) } else { (b, a) };
        let mut c = if force_bisect {
            0.5 * (a + b)
        } else {
            b - fb * (b - a) / (fb - fa)
        };
        if !(c > lo && c < hi) {
            c = 0.5 * (a + b);
        }
        force_bisect = false;
        let margin = 0.5 * tol;
        c = c.clamp(lo + margin, hi - margin);
        let fc = g(c);
        root.evaluations += 1;
        if !fc.is_finite() {
            return Err(NonFiniteValue { t: c, value: fc });
        }
        if fc == 0.0 {
            b = c;
            break;
        }
        if fc * sign_pre > 0.0 {
            a = c;
            fa = fc;
            if last_side == -1 {
                fb *= 0.5; // Illinois: the post end was retained twice
            }
            last_side = -1;
        } else {
            b = c;
            fb = fc;
            if last_side == 1 {
                fa *= 0.5; // Illinois: the pre end was retained twice
            }
            last_side = 1;
        }
        since_check += 1;
        if since_check == 2 {
            let width = (b - a).abs();
            force_bisect = width > 0.5 * width_at_check;
            width_at_check = width;
            since_check = 0;
        }
    }
    root.t = b;
    root.pre = a;
    root.post = b;
    Ok(root)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn direction_rules() {
        use Direction::*;
        assert!(Rising.crosses(-1.0, 1.0));
        assert!(Rising.crosses(-1.0, 0.0));
        assert!(
            !Rising.crosses(0.0, 1.0),
            "zero at the start must not re-trigger"
        );
        assert!(!Rising.crosses(1.0, -1.0));
        assert!(Falling.crosses(1.0, -1.0));
        assert!(Falling.crosses(1.0, 0.0));
        assert!(
            !Falling.crosses(0.0, -1.0),
            "zero at the start must not re-trigger"
        );
        assert!(!Falling.crosses(-1.0, 1.0));
        assert!(Either.crosses(-1.0, 1.0) && Either.crosses(1.0, -1.0));
        assert!(!Either.crosses(0.0, 1.0) && !Either.crosses(0.0, -1.0));
        assert!(!Either.crosses(f64::NAN, 1.0) && !Either.crosses(1.0, f64::NAN));
    }

    #[test]
    fn root_of_cosine_within_tolerance() {
        // cos falls through zero at pi/2
        let tol = time_tolerance(1.0);
        let r = locate_root(f64::cos, 0.0, 1.0, 3.0, 3.0f64.cos(), tol).unwrap();
        assert!((r.t - std::f64::consts::FRAC_PI_2).abs() <= tol, "{r:?}");
        assert!((r.post - r.pre).abs() <= tol);
        // post end has the post-crossing sign (negative) or is zero
        assert!(r.t.cos() <= 0.0, "{r:?}");
        assert!(r.evaluations < 30, "Illinois should converge fast: {r:?}");
    }

    #[test]
    fn root_with_reversed_bracket_and_rising() {
        // x^3 - 2 rising through zero at 2^(1/3); give the bracket as (pre=0, post=2)
        let f = |x: f64| x * x * x - 2.0;
        let tol = 1e-12;
        let r = locate_root(f, 0.0, f(0.0), 2.0, f(2.0), tol).unwrap();
        assert!((r.t - 2f64.cbrt()).abs() <= tol, "{r:?}");
        assert!(f(r.t) >= 0.0);
        // pre end to the right of post end: g(t) = 2 - x^3 ... falling in t
        let g = |x: f64| 2.0 - x * x * x;
        let r = locate_root(g, 0.0, g(0.0), 2.0, g(2.0), tol).unwrap();
        assert!((r.t - 2f64.cbrt()).abs() <= tol, "{r:?}");
        // a bracket given right-to-left
        let r = locate_root(f, 2.0, f(2.0), 0.0, f(0.0), tol).unwrap();
        assert!((r.t - 2f64.cbrt()).abs() <= tol, "{r:?}");
        assert!(f(r.t) <= 0.0);
    }

    #[test]
    fn root_of_flat_function_needs_safeguard() {
        // very flat near the root: plain regula falsi would crawl from one side
        let f = |x: f64| (x - 0.3).powi(9) + 1e-3 * (x - 0.3);
        let tol = 1e-12;
        let r = locate_root(f, 0.0, f(0.0), 1.0, f(1.0), tol).unwrap();
        assert!((r.t - 0.3).abs() <= tol, "{r:?}");
        assert!(r.evaluations < MAX_ROOT_EVALUATIONS, "{r:?}");
    }

    #[test]
    fn root_exactly_at_post_end_or_hit() {
        let r = locate_root(|x| x - 1.0, 0.0, -1.0, 1.0, 0.0, 1e-12).unwrap();
        assert_eq!(r.t, 1.0);
        assert_eq!(r.evaluations, 0);
        // regula falsi hits the zero of a line exactly on the first try
        let r = locate_root(|x| x - 0.5, 0.0, -0.5, 1.0, 0.5, 1e-12).unwrap();
        assert_eq!(r.t, 0.5);
    }

    #[test]
    fn root_large_time_uses_ulps() {
        let t0 = 1e6;
        let tol = time_tolerance(t0);
        assert!(tol > 1e-12);
        let f = |x: f64| x - (t0 + 0.123_456_789);
        let r = locate_root(f, t0, f(t0), t0 + 1.0, f(t0 + 1.0), tol).unwrap();
        assert!((r.t - (t0 + 0.123_456_789)).abs() <= tol, "{r:?}");
    }

    #[test]
    fn root_non_finite_reported() {
        // first secant lands on 0.5 (finite, pre side), the second on 0.75 (NaN)
        let f = |x: f64| {
            if x <= 0.5 {
                -1.0
            } else if x < 1.0 {
                f64::NAN
            } else {
                1.0
            }
        };
        let e = locate_root(f, 0.0, -1.0, 1.0, 1.0, 1e-12).unwrap_err();
        assert!(e.value.is_nan() && e.t > 0.5 && e.t < 1.0, "{e:?}");
        let g = |x: f64| if x > 0.0 { f64::INFINITY } else { -1.0 };
        assert!(locate_root(g, -1.0, -1.0, 1.0, 1.0, 1e-12).is_err());
    }

    #[test]
    fn closure_event_forwards() {
        let ev = ClosureEvent::new("h", Direction::Falling, true, |t: f64, x: &[f64; 1]| {
            t + x[0]
        });
        assert_eq!(EventFn::<1>::value(&ev, 1.0, &[2.0]), 3.0);
        assert_eq!(EventFn::<1>::direction(&ev), Direction::Falling);
        assert!(EventFn::<1>::terminal(&ev));
        assert_eq!(EventFn::<1>::name(&ev), "h");
    }
}
