//! The help texts say what kanegen is now: not only the top, every
//! built-in system by the names `--system` accepts
//! (`kanegen_systems::NAMES`), and tolerances as they are typed (`1e-10`).

use std::process::Command;

fn help(args: &[&str]) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_kanegen"))
        .args(args)
        .arg("--help")
        .output()
        .expect("kanegen runs");
    assert!(out.status.success(), "{args:?} --help failed");
    String::from_utf8(out.stdout).expect("UTF-8 help")
}

#[test]
fn the_top_level_help_is_about_every_system() {
    let text = help(&[]);
    assert!(
        !text.contains("for a top with a spherical tip"),
        "the about text is the top's alone:\n{text}"
    );
    for name in ["rolling disk", "Whipple bicycle", "pendulum"] {
        assert!(text.contains(name), "no `{name}` in:\n{text}");
    }
    assert!(!text.contains("Integrate the top and"), "{text}");
    assert!(!text.contains("module for a surface"), "{text}");
}

#[test]
fn every_system_option_lists_the_built_in_systems() {
    for cmd in ["simulate", "xdot", "emit", "sweep", "view", "eig"] {
        let text = help(&[cmd]);
        assert!(
            text.contains(kanegen_systems::NAMES),
            "`{cmd} --help` does not list {}:\n{text}",
            kanegen_systems::NAMES
        );
    }
}

#[test]
fn tolerances_show_their_defaults_as_typed() {
    for cmd in ["simulate", "sweep", "paper"] {
        let text = help(&[cmd]);
        let rtol = text.lines().find(|l| l.contains("--rtol")).expect("--rtol");
        let atol = text.lines().find(|l| l.contains("--atol")).expect("--atol");
        for line in [rtol, atol] {
            assert!(line.contains("[default: 1e-10]"), "`{cmd}`: {line}");
        }
    }
}
