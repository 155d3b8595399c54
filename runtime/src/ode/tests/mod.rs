//! Tests of the integrators through `integrate` (and the fixed-step testing
//! mode of `run`), by topic: orders and work (`accuracy`), dense output,
//! events, output modes, errors, and Hairer's reference runs. The helpers
//! here integrate the harmonic oscillator.

mod accuracy;
mod dense;
mod errors;
mod events;
mod hairer;
mod output;

use super::problem::Problem;
use super::run::run;
use super::tableau::Scheme;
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

/// An event on the oscillator's position x.
fn x_event(
    name: &str,
    dir: Direction,
    terminal: bool,
) -> ClosureEvent<impl Fn(f64, &[f64; 2]) -> f64> {
    ClosureEvent::new(name, dir, terminal, |_t: f64, x: &[f64; 2]| x[0])
}
