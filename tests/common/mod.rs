//! What the command-line tests share: running the built binary, and the
//! tippe top of docs/tops.md.
#![allow(dead_code)]

use std::process::{Command, Output};

/// Runs the built `kanegen` with `args`, `stdin` written to its standard
/// input, and returns its status and output.
pub fn kanegen(args: &[&str], stdin: &str) -> Output {
    use std::io::Write;
    let mut c = Command::new(env!("CARGO_BIN_EXE_kanegen"))
        .args(args)
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("run kanegen");
    c.stdin
        .take()
        .expect("stdin")
        .write_all(stdin.as_bytes())
        .expect("write stdin");
    c.wait_with_output().expect("kanegen output")
}

/// The tippe top of docs/tops.md ("From the command line and Python"): R =
/// r1 = 1.5 cm, r2 = −0.3 cm (α = 0.2), m = 15 g, I1/I3 = 0.9, on the flat
/// surface in quaternion coordinates under the smooth law (μk = 0.2, v_ε = 1
/// cm/s), no fall limit, and with [`TIPPE_PARAMS`] the options `kanegen
/// view` takes too.
pub const TIPPE_TOP: &[&str] = &[
    "--surface",
    "flat",
    "--contact",
    "coulomb",
    "--friction",
    "smooth",
    "--mu-k",
    "0.2",
    "--v-eps",
    "1",
    "--orientation",
    "quaternion",
    "--fall-limit",
    "none",
];

/// The tippe top's parameters (with [`TIPPE_TOP`]).
pub const TIPPE_PARAMS: &[&str] = &[
    "--param", "m=15", "--param", "r1=1.5", "--param", "r2=-0.3", "--param", "I1=12.15", "--param",
    "I3=13.5",
];

/// Its run: spun at 150 rad/s from a tilt of 0.1 rad, R at rest, 6 s,
/// rows every 0.01 s.
pub const TIPPE_RUN: &[&str] = &[
    "--x0",
    "0,0,0.1,0,0,0,0,0,0,150",
    "--duration",
    "6",
    "--grid",
    "0.01",
];
