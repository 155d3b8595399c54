//! The error of every check a front end makes on what its user gave: one
//! line naming the argument (`--param: m = 0 is outside its domain
//! (positive)`). The command line prints it and exits with status 2;
//! Python raises it as a `ValueError`.

/// A bad argument, a system that cannot be resolved, a model file that
/// cannot be read: one line, starting with the argument it is about.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct Error(pub String);

impl Error {
    /// An error about one argument: `name: msg`.
    pub fn arg(name: &str, msg: impl std::fmt::Display) -> Error {
        Error(format!("{name}: {msg}"))
    }
}
