//! Robots from URDF: a file read by the `urdf-rs` crate into a kinematic
//! tree ([`tree`]), and its equations of motion on the same symbolic
//! engine as every other system ([`dynamics`]: Kane's generalized forces
//! summed from the leaves up, a composite-rigid-body mass matrix and a
//! recursive Newton–Euler bias), into an ordinary [`Model`].
//!
//! What is used from the file: links' `<inertial>` (mass, origin xyz/rpy,
//! inertia), joints of type revolute, continuous and prismatic (origin
//! xyz/rpy, axis, and `<dynamics damping>` as the default of a viscous
//! damping parameter `damping_<joint>`), fixed joints (their child links
//! merged into the parent body, inertia included). Gravity is the parameter
//! `g` (9.81) along −z of the root link, which is fixed, unless a
//! `<joint type="floating">` joins it (a world link) to the robot's base:
//! then the base flies free (Pinocchio's free-flyer: position and unit
//! quaternion e0..e3 first in the coordinates, the base frame's linear and
//! angular velocity first in the speeds; docs/urdf.md).
//!
//! What is ignored: joint `<limit>`s (position, velocity and effort limits
//! are not enforced), `<dynamics friction>` (Coulomb friction), `<safety_controller>`,
//! `<calibration>`, visual and collision geometry, materials, transmissions
//! and Gazebo tags. Refused with an error naming the joint: planar and
//! spherical joints, a floating joint other than the root link's only one,
//! and `<mimic>` on a moving joint.
//!
//! The model: state `q_<joint>` (angles or displacements along the axes),
//! then `u_<joint>` = q̇; inputs `tau_<joint>` (joint efforts); outputs
//! `bias` (h with M u̇ + h = τ, Pinocchio's `rnea(q, v, 0)` when the
//! damping is zero), `energy` and `<leaf>_position` (the origin of each
//! link with no child joint, in the base frame). The mass matrix is the
//! model's own. Names are the URDF's, lower-cased, with every character
//! other than a letter or digit made `_`.

pub mod dynamics;
pub mod error;
pub mod tree;

pub use error::{UrdfError, UrdfErrorKind};

use crate::model::Model;

/// Reads URDF text into the tree of moving bodies.
pub fn read_tree(text: &str) -> Result<tree::Tree, UrdfError> {
    let robot = urdf_rs::read_from_string(text)
        .map_err(|e| UrdfError::new(UrdfErrorKind::Parse(e.to_string())))?;
    tree::build(&robot, text)
}

/// Reads URDF text into a model named `name` (a snake-case identifier:
/// the emitted struct is its CamelCase).
pub fn read_named(name: &str, text: &str) -> Result<Model, UrdfError> {
    dynamics::model(&read_tree(text)?, name)
}

/// Whether `path` names a URDF file (extension `.urdf`, any case).
pub fn is_urdf_file(path: &str) -> bool {
    std::path::Path::new(path)
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("urdf"))
}

/// Reads URDF text as a model file (`kanegen check`, `--system FILE.urdf`):
/// the model named `name`, the initial state zero, no run defaults, and in
/// `ignored` the elements of the file that do not change the model (joint
/// limits, Coulomb friction), each with its joint's line.
pub fn read_model_file(name: &str, text: &str) -> Result<crate::autolev::AutolevModel, UrdfError> {
    let robot = urdf_rs::read_from_string(text)
        .map_err(|e| UrdfError::new(UrdfErrorKind::Parse(e.to_string())))?;
    let tree = tree::build(&robot, text)?;
    let model = dynamics::model(&tree, name)?;
    let mut ignored = Vec::new();
    for j in &robot.joints {
        if j.joint_type == urdf_rs::JointType::Fixed {
            continue;
        }
        let line = error::line_of(text, "joint", &j.name).unwrap_or(0);
        if text_has_limit(text, &j.name) {
            ignored.push(crate::autolev::Ignored {
                line,
                statement: format!("<limit> of joint `{}`", j.name),
                reason: "joint limits (position, velocity, effort) are not enforced".into(),
            });
        }
        if j.dynamics.as_ref().is_some_and(|d| d.friction != 0.0) {
            ignored.push(crate::autolev::Ignored {
                line,
                statement: format!("<dynamics friction> of joint `{}`", j.name),
                reason: "Coulomb joint friction is not modelled (damping is: damping_<joint>)"
                    .into(),
            });
        }
    }
    // at rest at the origin; a floating base unturned (e0 = 1)
    let mut initial_state = vec![0.0; model.n_state()];
    if tree.floating.is_some() {
        initial_state[3] = 1.0;
    }
    Ok(crate::autolev::AutolevModel {
        initial_state,
        model,
        tfinal: None,
        integstp: None,
        abserr: None,
        relerr: None,
        tinitial: None,
        printint: None,
        inputs: Vec::new(),
        ignored,
    })
}

/// Whether the `<joint name="name">` element of `text` holds a `<limit`.
fn text_has_limit(text: &str, name: &str) -> bool {
    let Some(line) = error::line_of(text, "joint", name) else {
        return false;
    };
    let start: usize = text
        .split_inclusive('\n')
        .take(line - 1)
        .map(str::len)
        .sum();
    let rest = &text[start..];
    let end = rest.find("</joint>").unwrap_or(rest.len());
    rest[..end].contains("<limit")
}
