//! kanegen: the command-line program's library part (the commands, their
//! output files, plots and 3D views), so that tests and benchmarks can call
//! it directly. The systems by name are `kanegen_systems`; the runtime is
//! `kanegen_runtime`.

pub mod cmd;
pub mod columnar;
pub mod output;
pub mod plot;
pub mod view;
pub mod workload;
