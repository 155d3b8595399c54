//! What the command-line tests share: running the built binary.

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
