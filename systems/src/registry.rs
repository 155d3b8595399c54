//! The built-in systems by name, compiled or on the tape, behind one type.
//!
//! `top` is the paper's top (its own commands: torque band, eq. (40), the
//! paper); every other system goes through the generic path: a
//! [`kanegen_runtime::System`] of its state size, compiled by `build.rs`
//! (`rolling_disk`, `pendulum:1` to `pendulum:4`) or derived now and run on
//! the tape (`pendulum:N` for any other N up to 20, or any system with
//! `--tape`). The state size is a const generic of the runtime, so a
//! system chosen at run time is held as [`DynSystem`], one variant per
//! supported size, and [`with_system!`] runs generic code on it.

use kanegen_codegen::model::Model;
use kanegen_codegen::systems;
use kanegen_runtime::{System, SystemInfo, TapeSystem};

use crate::Error;

/// The generated modules of the compiled systems (`build.rs`).
#[allow(missing_docs)]
pub mod generated {
    /// The text `build.rs` wrote for some of them, for tests that check it
    /// equals a fresh emission: (module name, text).
    pub const SOURCES: [(&str, &str); 5] = [
        (
            "pendulum_1",
            include_str!(concat!(env!("OUT_DIR"), "/pendulum_1.rs")),
        ),
        (
            "pendulum_2",
            include_str!(concat!(env!("OUT_DIR"), "/pendulum_2.rs")),
        ),
        (
            "pendulum_3",
            include_str!(concat!(env!("OUT_DIR"), "/pendulum_3.rs")),
        ),
        (
            "pendulum_4",
            include_str!(concat!(env!("OUT_DIR"), "/pendulum_4.rs")),
        ),
        (
            "rolling_disk",
            include_str!(concat!(env!("OUT_DIR"), "/rolling_disk.rs")),
        ),
    ];

    pub mod rolling_disk {
        include!(concat!(env!("OUT_DIR"), "/rolling_disk.rs"));
    }
    pub mod bicycle {
        include!(concat!(env!("OUT_DIR"), "/bicycle.rs"));
    }
    pub mod pendulum_1 {
        include!(concat!(env!("OUT_DIR"), "/pendulum_1.rs"));
    }
    pub mod pendulum_2 {
        include!(concat!(env!("OUT_DIR"), "/pendulum_2.rs"));
    }
    pub mod pendulum_3 {
        include!(concat!(env!("OUT_DIR"), "/pendulum_3.rs"));
    }
    pub mod pendulum_4 {
        include!(concat!(env!("OUT_DIR"), "/pendulum_4.rs"));
    }
    pub mod double_pendulum {
        include!(concat!(env!("OUT_DIR"), "/double_pendulum.rs"));
    }
    pub mod top_sliding_bowl {
        include!(concat!(env!("OUT_DIR"), "/top_sliding_bowl.rs"));
    }
    pub mod top_sliding_flat {
        include!(concat!(env!("OUT_DIR"), "/top_sliding_flat.rs"));
    }
    pub mod top_sliding_paraboloid {
        include!(concat!(env!("OUT_DIR"), "/top_sliding_paraboloid.rs"));
    }
}

/// The sliding top on a surface (`kanegen_codegen::sliding`): compiled for
/// the built-in surfaces (unless `force_tape`), derived now and run on the
/// tape for any other.
pub fn sliding_top(
    surface: &str,
    force_tape: bool,
) -> Result<Box<dyn System<10> + Send + Sync>, Error> {
    use generated::*;
    if !force_tape {
        match surface {
            "bowl" => return Ok(Box::new(top_sliding_bowl::TopSliding)),
            "flat" => return Ok(Box::new(top_sliding_flat::TopSliding)),
            "paraboloid" => return Ok(Box::new(top_sliding_paraboloid::TopSliding)),
            _ => {}
        }
    }
    let m = kanegen_codegen::sliding::model_on(surface)
        .map_err(|e| Error::arg("--surface", e.to_string()))?;
    Ok(Box::new(
        TapeSystem::<10>::new(&m).map_err(|e| Error::arg("--surface", e.to_string()))?,
    ))
}

/// Largest pendulum the command line runs (its state, 2(N + 1), must be a
/// size [`DynSystem`] has).
pub const PENDULUM_CLI_MAX: usize = 20;

/// State sizes a system chosen at run time may have: 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20, 21, 22, 23, 24, 25, 26, 27, 28, 30, 32, 34, 36, 38, 40, 42 (the odd
/// sizes 13 to 27: robots from URDF on a floating base, 7 + n coordinates
/// and 6 + n speeds).
pub const SIZES: [usize; 35] = [
    1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20, 21, 22, 23, 24, 25, 26,
    27, 28, 30, 32, 34, 36, 38, 40, 42,
];

/// A system of any supported state size.
pub enum DynSystem {
    /// 1 states.
    S1(Box<dyn System<1> + Send + Sync>),
    /// 2 states.
    S2(Box<dyn System<2> + Send + Sync>),
    /// 3 states.
    S3(Box<dyn System<3> + Send + Sync>),
    /// 4 states.
    S4(Box<dyn System<4> + Send + Sync>),
    /// 5 states.
    S5(Box<dyn System<5> + Send + Sync>),
    /// 6 states.
    S6(Box<dyn System<6> + Send + Sync>),
    /// 7 states.
    S7(Box<dyn System<7> + Send + Sync>),
    /// 8 states.
    S8(Box<dyn System<8> + Send + Sync>),
    /// 9 states.
    S9(Box<dyn System<9> + Send + Sync>),
    /// 10 states.
    S10(Box<dyn System<10> + Send + Sync>),
    /// 11 states.
    S11(Box<dyn System<11> + Send + Sync>),
    /// 12 states.
    S12(Box<dyn System<12> + Send + Sync>),
    /// 13 states.
    S13(Box<dyn System<13> + Send + Sync>),
    /// 14 states.
    S14(Box<dyn System<14> + Send + Sync>),
    /// 15 states.
    S15(Box<dyn System<15> + Send + Sync>),
    /// 16 states.
    S16(Box<dyn System<16> + Send + Sync>),
    /// 17 states.
    S17(Box<dyn System<17> + Send + Sync>),
    /// 18 states.
    S18(Box<dyn System<18> + Send + Sync>),
    /// 19 states.
    S19(Box<dyn System<19> + Send + Sync>),
    /// 20 states.
    S20(Box<dyn System<20> + Send + Sync>),
    /// 21 states.
    S21(Box<dyn System<21> + Send + Sync>),
    /// 22 states.
    S22(Box<dyn System<22> + Send + Sync>),
    /// 23 states.
    S23(Box<dyn System<23> + Send + Sync>),
    /// 24 states.
    S24(Box<dyn System<24> + Send + Sync>),
    /// 25 states.
    S25(Box<dyn System<25> + Send + Sync>),
    /// 26 states.
    S26(Box<dyn System<26> + Send + Sync>),
    /// 27 states.
    S27(Box<dyn System<27> + Send + Sync>),
    /// 28 states.
    S28(Box<dyn System<28> + Send + Sync>),
    /// 30 states.
    S30(Box<dyn System<30> + Send + Sync>),
    /// 32 states.
    S32(Box<dyn System<32> + Send + Sync>),
    /// 34 states.
    S34(Box<dyn System<34> + Send + Sync>),
    /// 36 states.
    S36(Box<dyn System<36> + Send + Sync>),
    /// 38 states.
    S38(Box<dyn System<38> + Send + Sync>),
    /// 40 states.
    S40(Box<dyn System<40> + Send + Sync>),
    /// 42 states.
    S42(Box<dyn System<42> + Send + Sync>),
}

/// Runs `$body` with `$s` bound to the `&Box<dyn System<$N>>` inside a
/// [`DynSystem`] and `$N` a const of its state size.
#[macro_export]
macro_rules! with_system {
    ($sys:expr, $s:ident, $N:ident => $body:expr) => {
        match $sys {
            $crate::DynSystem::S1($s) => {
                #[allow(dead_code)]
                const $N: usize = 1;
                $body
            }
            $crate::DynSystem::S2($s) => {
                #[allow(dead_code)]
                const $N: usize = 2;
                $body
            }
            $crate::DynSystem::S3($s) => {
                #[allow(dead_code)]
                const $N: usize = 3;
                $body
            }
            $crate::DynSystem::S4($s) => {
                #[allow(dead_code)]
                const $N: usize = 4;
                $body
            }
            $crate::DynSystem::S5($s) => {
                #[allow(dead_code)]
                const $N: usize = 5;
                $body
            }
            $crate::DynSystem::S6($s) => {
                #[allow(dead_code)]
                const $N: usize = 6;
                $body
            }
            $crate::DynSystem::S7($s) => {
                #[allow(dead_code)]
                const $N: usize = 7;
                $body
            }
            $crate::DynSystem::S8($s) => {
                #[allow(dead_code)]
                const $N: usize = 8;
                $body
            }
            $crate::DynSystem::S9($s) => {
                #[allow(dead_code)]
                const $N: usize = 9;
                $body
            }
            $crate::DynSystem::S10($s) => {
                #[allow(dead_code)]
                const $N: usize = 10;
                $body
            }
            $crate::DynSystem::S11($s) => {
                #[allow(dead_code)]
                const $N: usize = 11;
                $body
            }
            $crate::DynSystem::S12($s) => {
                #[allow(dead_code)]
                const $N: usize = 12;
                $body
            }
            $crate::DynSystem::S13($s) => {
                #[allow(dead_code)]
                const $N: usize = 13;
                $body
            }
            $crate::DynSystem::S14($s) => {
                #[allow(dead_code)]
                const $N: usize = 14;
                $body
            }
            $crate::DynSystem::S15($s) => {
                #[allow(dead_code)]
                const $N: usize = 15;
                $body
            }
            $crate::DynSystem::S16($s) => {
                #[allow(dead_code)]
                const $N: usize = 16;
                $body
            }
            $crate::DynSystem::S17($s) => {
                #[allow(dead_code)]
                const $N: usize = 17;
                $body
            }
            $crate::DynSystem::S18($s) => {
                #[allow(dead_code)]
                const $N: usize = 18;
                $body
            }
            $crate::DynSystem::S19($s) => {
                #[allow(dead_code)]
                const $N: usize = 19;
                $body
            }
            $crate::DynSystem::S20($s) => {
                #[allow(dead_code)]
                const $N: usize = 20;
                $body
            }
            $crate::DynSystem::S21($s) => {
                #[allow(dead_code)]
                const $N: usize = 21;
                $body
            }
            $crate::DynSystem::S22($s) => {
                #[allow(dead_code)]
                const $N: usize = 22;
                $body
            }
            $crate::DynSystem::S23($s) => {
                #[allow(dead_code)]
                const $N: usize = 23;
                $body
            }
            $crate::DynSystem::S24($s) => {
                #[allow(dead_code)]
                const $N: usize = 24;
                $body
            }
            $crate::DynSystem::S25($s) => {
                #[allow(dead_code)]
                const $N: usize = 25;
                $body
            }
            $crate::DynSystem::S26($s) => {
                #[allow(dead_code)]
                const $N: usize = 26;
                $body
            }
            $crate::DynSystem::S27($s) => {
                #[allow(dead_code)]
                const $N: usize = 27;
                $body
            }
            $crate::DynSystem::S28($s) => {
                #[allow(dead_code)]
                const $N: usize = 28;
                $body
            }
            $crate::DynSystem::S30($s) => {
                #[allow(dead_code)]
                const $N: usize = 30;
                $body
            }
            $crate::DynSystem::S32($s) => {
                #[allow(dead_code)]
                const $N: usize = 32;
                $body
            }
            $crate::DynSystem::S34($s) => {
                #[allow(dead_code)]
                const $N: usize = 34;
                $body
            }
            $crate::DynSystem::S36($s) => {
                #[allow(dead_code)]
                const $N: usize = 36;
                $body
            }
            $crate::DynSystem::S38($s) => {
                #[allow(dead_code)]
                const $N: usize = 38;
                $body
            }
            $crate::DynSystem::S40($s) => {
                #[allow(dead_code)]
                const $N: usize = 40;
                $body
            }
            $crate::DynSystem::S42($s) => {
                #[allow(dead_code)]
                const $N: usize = 42;
                $body
            }
        }
    };
}

/// A system's own defaults for a run: a model file's `INPUT` (the initial
/// state, TFINAL, INTEGSTP, ABSERR, RELERR). The built-ins have none.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RunDefaults {
    /// The initial state, in state order.
    pub x0: Option<Vec<f64>>,
    /// The duration, s (TFINAL minus TINITIAL).
    pub duration: Option<f64>,
    /// The output spacing, s (INTEGSTP).
    pub step: Option<f64>,
    /// The relative tolerance (RELERR).
    pub rtol: Option<f64>,
    /// The absolute tolerance (ABSERR).
    pub atol: Option<f64>,
}

/// A system resolved from `--system`: a built-in or a model file.
pub struct Resolved {
    /// Its name as given (`pendulum:3`, `models/double_pendulum.al`).
    pub name: String,
    /// Compiled or on the tape.
    pub compiled: bool,
    /// The system.
    pub system: DynSystem,
    /// Its own run defaults (a model file's `INPUT`).
    pub defaults: RunDefaults,
}

impl Resolved {
    /// Names, sizes and defaults.
    pub fn info(&self) -> SystemInfo {
        with_system!(&self.system, s, N => s.info())
    }
}

/// How the runs of a system are driven: what a front end does beyond
/// integrating its equations. The registry says which scenario a name
/// has; the commands and Python dispatch on it, never on a name.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scenario {
    /// The equations integrated as they are: the system's parameters and
    /// inputs by name (`--param`), an initial state in its state order
    /// (`--x0`), no events.
    Plain,
    /// The paper's top rolling on a surface: `--surface`, Table 2's cases
    /// (`--case`), the torque band (`--powered`, `--torque`, `--nu`,
    /// `--r3`, `--r4`), the fall, loss-of-contact and slip events, Coulomb
    /// sliding (`--contact coulomb`) and the eq. (40) variants (`--model`):
    /// the options of [`crate::scenario::TopOptions`], checked in one place
    /// into a [`crate::scenario::TopScenario`].
    RollingTop,
}

/// The scenario of the system `name` names (a built-in or a model file).
pub fn scenario(name: &str) -> Scenario {
    match name {
        "top" => Scenario::RollingTop,
        _ => Scenario::Plain,
    }
}

impl Resolved {
    /// How its runs are driven.
    pub fn scenario(&self) -> Scenario {
        scenario(&self.name)
    }
}

/// The built-in systems' names, for messages.
pub const NAMES: &str = "top, top_sliding, rolling_disk, bicycle, rattleback, rattleback:paraboloid, pendulum:N (N = 1..20), an Autolev model file (FILE.al) or a robot (FILE.urdf)";

/// Whether `--system` names a model file (an Autolev `.al` file or a
/// robot's `.urdf`) rather than a built-in.
pub fn is_model_file(name: &str) -> bool {
    kanegen_codegen::urdf::is_urdf_file(name)
        || std::path::Path::new(name)
            .extension()
            .and_then(|e| e.to_str())
            .is_some_and(|e| e.eq_ignore_ascii_case("al"))
}

/// The model's name for a file: its stem as a Rust identifier
/// (`models/double-pendulum.al` -> `double_pendulum`).
pub fn model_file_name(path: &str) -> String {
    let stem = std::path::Path::new(path)
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("model");
    kanegen_codegen::model::snake_identifier(stem, "model_")
}

/// Reads the Autolev text `text` (from `origin`, a path or `<text>`, for
/// messages) into a model named `name` with its run defaults. An error is
/// `origin:line:col: message`, then the line and a caret under the place.
pub fn read_autolev(
    origin: &str,
    name: &str,
    text: &str,
) -> Result<kanegen_codegen::autolev::AutolevModel, Error> {
    kanegen_codegen::autolev::read_named(name, text).map_err(|e| Error(format!("{origin}:{e}")))
}

/// Reads the model file at `path` (Autolev, or URDF by its extension).
pub fn model_file(path: &str) -> Result<kanegen_codegen::autolev::AutolevModel, Error> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| Error::arg("--system", format!("cannot read `{path}`: {e}")))?;
    if kanegen_codegen::urdf::is_urdf_file(path) {
        return kanegen_codegen::urdf::read_model_file(&model_file_name(path), &text)
            .map_err(|e| Error(format!("{path}: {e}")));
    }
    read_autolev(path, &model_file_name(path), &text)
}

/// The run defaults of a model file's `INPUT`.
pub fn run_defaults(m: &kanegen_codegen::autolev::AutolevModel) -> RunDefaults {
    RunDefaults {
        x0: Some(m.initial_state.clone()),
        duration: m.tfinal.map(|t| t - m.tinitial.unwrap_or(0.0)),
        step: m.integstp,
        rtol: m.relerr,
        atol: m.abserr,
    }
}

/// A model read from Autolev text, lowered to the tape.
pub fn resolve_autolev(origin: &str, name: &str, text: &str) -> Result<Resolved, Error> {
    let m = read_autolev(origin, name, text)?;
    Ok(Resolved {
        name: origin.into(),
        compiled: false,
        system: on_tape(&m.model)?,
        defaults: run_defaults(&m),
    })
}

/// The symbolic model of a built-in system other than the top.
pub fn model(name: &str) -> Result<Model, Error> {
    let bad = |why: String| Error::arg("--system", why);
    if is_model_file(name) {
        return model_file(name).map(|m| m.model);
    }
    let m = if name == "top" {
        return kanegen_codegen::top::model_on("bowl").map_err(|e| bad(e.to_string()));
    } else if name == "rolling_disk" {
        systems::rolling_disk()
    } else if name == "bicycle" {
        systems::bicycle()
    } else if name == "rattleback" {
        kanegen_codegen::rattleback::model()
    } else if name == "rattleback:paraboloid" {
        kanegen_codegen::rattleback::model_of(kanegen_codegen::rattleback::BodySurface::Paraboloid)
    } else if name == "top_sliding" {
        return kanegen_codegen::sliding::model_on("bowl").map_err(|e| bad(e.to_string()));
    } else if let Some(n) = name.strip_prefix("pendulum:") {
        let n: usize = n.parse().map_err(|_| {
            bad(format!(
                "`{name}`: expected pendulum:N with N a whole number"
            ))
        })?;
        if !(1..=PENDULUM_CLI_MAX).contains(&n) {
            return Err(bad(format!(
                "`{name}`: the pendulum takes 1 to 20 links here"
            )));
        }
        systems::pendulum(n)
    } else {
        return Err(bad(format!("unknown system `{name}` (built-ins: {NAMES})")));
    };
    m.map_err(|e| bad(e.to_string()))
}

/// Whether the system `name` names stands on a surface (`--surface`): the
/// top and the sliding top.
pub fn takes_surface(name: &str) -> bool {
    matches!(name, "top" | "top_sliding")
}

/// The symbolic model of a built-in system, the top and the sliding top on
/// `surface` (expression text or built-in name; every other system takes
/// only the default, `bowl`).
pub fn model_on(name: &str, surface: &str) -> Result<Model, Error> {
    let surface_error = |e: &dyn std::fmt::Display| Error::arg("--surface", e);
    match name {
        "top" => kanegen_codegen::top::model_on(surface).map_err(|e| surface_error(&e)),
        "top_sliding" => kanegen_codegen::sliding::model_on(surface).map_err(|e| surface_error(&e)),
        _ if surface != "bowl" => Err(Error::arg(
            "--surface",
            "only for --system top or top_sliding",
        )),
        _ => model(name),
    }
}

/// Lowers `model` to a tape system of its size.
pub fn on_tape(model: &Model) -> Result<DynSystem, Error> {
    let err = |e: kanegen_runtime::system::TapeSystemError| Error::arg("--system", e.to_string());
    Ok(match model.n_state() {
        1 => DynSystem::S1(Box::new(TapeSystem::<1>::new(model).map_err(err)?)),
        2 => DynSystem::S2(Box::new(TapeSystem::<2>::new(model).map_err(err)?)),
        3 => DynSystem::S3(Box::new(TapeSystem::<3>::new(model).map_err(err)?)),
        4 => DynSystem::S4(Box::new(TapeSystem::<4>::new(model).map_err(err)?)),
        5 => DynSystem::S5(Box::new(TapeSystem::<5>::new(model).map_err(err)?)),
        6 => DynSystem::S6(Box::new(TapeSystem::<6>::new(model).map_err(err)?)),
        7 => DynSystem::S7(Box::new(TapeSystem::<7>::new(model).map_err(err)?)),
        8 => DynSystem::S8(Box::new(TapeSystem::<8>::new(model).map_err(err)?)),
        9 => DynSystem::S9(Box::new(TapeSystem::<9>::new(model).map_err(err)?)),
        10 => DynSystem::S10(Box::new(TapeSystem::<10>::new(model).map_err(err)?)),
        11 => DynSystem::S11(Box::new(TapeSystem::<11>::new(model).map_err(err)?)),
        12 => DynSystem::S12(Box::new(TapeSystem::<12>::new(model).map_err(err)?)),
        13 => DynSystem::S13(Box::new(TapeSystem::<13>::new(model).map_err(err)?)),
        14 => DynSystem::S14(Box::new(TapeSystem::<14>::new(model).map_err(err)?)),
        15 => DynSystem::S15(Box::new(TapeSystem::<15>::new(model).map_err(err)?)),
        16 => DynSystem::S16(Box::new(TapeSystem::<16>::new(model).map_err(err)?)),
        17 => DynSystem::S17(Box::new(TapeSystem::<17>::new(model).map_err(err)?)),
        18 => DynSystem::S18(Box::new(TapeSystem::<18>::new(model).map_err(err)?)),
        19 => DynSystem::S19(Box::new(TapeSystem::<19>::new(model).map_err(err)?)),
        20 => DynSystem::S20(Box::new(TapeSystem::<20>::new(model).map_err(err)?)),
        21 => DynSystem::S21(Box::new(TapeSystem::<21>::new(model).map_err(err)?)),
        22 => DynSystem::S22(Box::new(TapeSystem::<22>::new(model).map_err(err)?)),
        23 => DynSystem::S23(Box::new(TapeSystem::<23>::new(model).map_err(err)?)),
        24 => DynSystem::S24(Box::new(TapeSystem::<24>::new(model).map_err(err)?)),
        25 => DynSystem::S25(Box::new(TapeSystem::<25>::new(model).map_err(err)?)),
        26 => DynSystem::S26(Box::new(TapeSystem::<26>::new(model).map_err(err)?)),
        27 => DynSystem::S27(Box::new(TapeSystem::<27>::new(model).map_err(err)?)),
        28 => DynSystem::S28(Box::new(TapeSystem::<28>::new(model).map_err(err)?)),
        30 => DynSystem::S30(Box::new(TapeSystem::<30>::new(model).map_err(err)?)),
        32 => DynSystem::S32(Box::new(TapeSystem::<32>::new(model).map_err(err)?)),
        34 => DynSystem::S34(Box::new(TapeSystem::<34>::new(model).map_err(err)?)),
        36 => DynSystem::S36(Box::new(TapeSystem::<36>::new(model).map_err(err)?)),
        38 => DynSystem::S38(Box::new(TapeSystem::<38>::new(model).map_err(err)?)),
        40 => DynSystem::S40(Box::new(TapeSystem::<40>::new(model).map_err(err)?)),
        42 => DynSystem::S42(Box::new(TapeSystem::<42>::new(model).map_err(err)?)),
        n => {
            return Err(Error::arg(
                "--system",
                format!("{n} states: not a size this program is built for ({SIZES:?})"),
            ));
        }
    })
}

/// The compiled system of this name, if there is one.
pub fn compiled(name: &str) -> Option<DynSystem> {
    use generated::*;
    Some(match name {
        "top" => DynSystem::S8(Box::new(crate::top::Bowl)),
        "rolling_disk" => DynSystem::S8(Box::new(rolling_disk::RollingDisk)),
        "bicycle" => DynSystem::S11(Box::new(bicycle::Bicycle)),
        "top_sliding" => DynSystem::S10(Box::new(top_sliding_bowl::TopSliding)),
        "pendulum:1" => DynSystem::S4(Box::new(pendulum_1::Pendulum1)),
        "pendulum:2" => DynSystem::S6(Box::new(pendulum_2::Pendulum2)),
        "pendulum:3" => DynSystem::S8(Box::new(pendulum_3::Pendulum3)),
        "pendulum:4" => DynSystem::S10(Box::new(pendulum_4::Pendulum4)),
        _ => return None,
    })
}

/// Resolves `--system NAME`: the compiled system unless
/// `force_tape` or there is none, else derived now and run on the tape.
pub fn resolve(name: &str, force_tape: bool) -> Result<Resolved, Error> {
    // `pendulum:01` and `pendulum:+1` are pendulum:1, compiled
    let canonical = match name.strip_prefix("pendulum:").map(str::parse::<usize>) {
        Some(Ok(n)) => format!("pendulum:{n}"),
        _ => name.to_string(),
    };
    if !force_tape && let Some(system) = compiled(&canonical) {
        return Ok(Resolved {
            name: name.into(),
            compiled: true,
            system,
            defaults: RunDefaults::default(),
        });
    }
    if is_model_file(name) {
        let m = model_file(name)?;
        return Ok(Resolved {
            name: name.into(),
            compiled: false,
            system: on_tape(&m.model)?,
            defaults: run_defaults(&m),
        });
    }
    let m = model(name)?;
    Ok(Resolved {
        name: name.into(),
        compiled: false,
        system: on_tape(&m)?,
        defaults: RunDefaults {
            x0: builtin_x0(name),
            ..RunDefaults::default()
        },
    })
}

/// A built-in's own initial state, where the zero state is no state at all
/// (the rattleback's Euler parameters, with either body surface): Kane
/// and Levinson's start.
fn builtin_x0(name: &str) -> Option<Vec<f64>> {
    matches!(name, "rattleback" | "rattleback:paraboloid")
        .then(|| kanegen_codegen::rattleback::initial_state().to_vec())
}
