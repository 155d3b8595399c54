//! The subcommands. Each returns `Result<(), CliError>`; `main` prints the
//! error as one line and exits with status 2.

pub mod bench;
pub mod check;
pub mod eig;
pub mod emit;
pub mod eq40;
pub mod paper;
pub mod paper_sliding;
pub mod runs;
pub mod simulate;
pub mod stability;
pub mod sweep;
pub mod top_args;
pub mod system;
pub mod systems;
pub mod view;
pub mod xdot;

/// A command-line error: the library's error, printed as one line, exit
/// status 2.
pub use kanegen_systems::Error as CliError;
pub use kanegen_systems::top::{TopOn as Model, top_params};
pub use kanegen_systems::values::{friction_error, param_error, parse_numbers};

pub use kanegen_systems::csv::csv_record;
