//! Robots from URDF: a file read by the `urdf-rs` crate into a kinematic
//! tree ([`tree`]), and Kane's method on the tree by the same engine as
//! every other system ([`dynamics`]), into an ordinary [`Model`].
//!
//! What is used from the file: links' `<inertial>` (mass, origin xyz/rpy,
//! inertia), joints of type revolute, continuous and prismatic (origin
//! xyz/rpy, axis, and `<dynamics damping>` as the default of a viscous
//! damping parameter `damping_<joint>`), fixed joints (their child links
//! merged into the parent body, inertia included). Gravity is the parameter
//! `g` (9.81) along −z of the root link, which is fixed (no floating base).
//!
//! What is ignored: joint `<limit>`s (position, velocity and effort limits
//! are not enforced), `<dynamics friction>` (Coulomb friction), `<safety_controller>`,
//! `<calibration>`, visual and collision geometry, materials, transmissions
//! and Gazebo tags. Refused with an error naming the joint: floating, planar
//! and spherical joints, and `<mimic>` on a moving joint.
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
