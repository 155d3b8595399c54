//! What can be wrong with a URDF, with the line of the file where the text
//! shows it.

use crate::kane::KaneError;
use crate::model::BuildError;

/// A URDF that kanegen cannot turn into a model: what is wrong, and the
/// 1-based line of the element at fault when a scan of the text finds it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}{kind}", match line { Some(l) => format!("line {l}: "), None => String::new() })]
pub struct UrdfError {
    /// The line of the element at fault (1-based), when known.
    pub line: Option<usize>,
    /// What is wrong.
    pub kind: UrdfErrorKind,
}

/// What is wrong with a URDF; see [`UrdfError`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum UrdfErrorKind {
    /// The XML or the URDF schema, as the `urdf-rs` crate reports it.
    #[error("not a readable URDF: {0}")]
    Parse(String),
    /// A joint's parent or child is not a link of the file.
    #[error("joint `{joint}` names {role} link `{link}`, which the file does not define")]
    MissingLink {
        /// The joint.
        joint: String,
        /// `parent` or `child`.
        role: &'static str,
        /// The missing link.
        link: String,
    },
    /// A link is the child of two joints (a closed loop: URDF is a tree).
    #[error(
        "link `{link}` is the child of both joint `{first}` and joint `{second}` (a closed loop; URDF describes a tree)"
    )]
    TwoParents {
        /// The link.
        link: String,
        /// The first joint naming it as child.
        first: String,
        /// The second.
        second: String,
    },
    /// Joints that form a cycle (unreachable from the root link).
    #[error("joint `{0}` is on a cycle of joints (URDF describes a tree)")]
    Cycle(String),
    /// No link is free of a parent joint, or two are.
    #[error("{0}")]
    Root(String),
    /// Two links or joints share a name.
    #[error("{what} `{name}` is defined twice")]
    Duplicate {
        /// `link` or `joint`.
        what: &'static str,
        /// The name.
        name: String,
    },
    /// A link's mass or inertia is not physical.
    #[error("the inertia of link `{link}` {why}")]
    Inertia {
        /// The link.
        link: String,
        /// Why not.
        why: String,
    },
    /// A joint type kanegen does not take.
    #[error("joint `{joint}`: {why}")]
    Unsupported {
        /// The joint.
        joint: String,
        /// Which type, and why not.
        why: String,
    },
    /// A joint's axis is zero or not finite.
    #[error("joint `{0}` has a zero (or not finite) axis")]
    Axis(String),
    /// A number (origin, axis, damping) that is not finite.
    #[error("{0} is not a finite number")]
    NonFinite(String),
    /// No revolute, continuous or prismatic joint: nothing moves.
    #[error("the robot has no revolute, continuous or prismatic joint: nothing moves")]
    NoJoints,
    /// Two joints or links whose names become the same identifier.
    #[error("{what} `{a}` and `{b}` both become the identifier `{ident}` in the model")]
    NameClash {
        /// `joint` or `link`.
        what: &'static str,
        /// The first name.
        a: String,
        /// The second.
        b: String,
        /// The identifier.
        ident: String,
    },
    /// Kane's method failed.
    #[error(transparent)]
    Kane(#[from] KaneError),
    /// The model is inconsistent.
    #[error(transparent)]
    Build(#[from] BuildError),
}

impl UrdfError {
    /// An error with no known line.
    pub fn new(kind: UrdfErrorKind) -> UrdfError {
        UrdfError { line: None, kind }
    }
    /// An error at `line`.
    pub fn at(line: Option<usize>, kind: UrdfErrorKind) -> UrdfError {
        UrdfError { line, kind }
    }
}

impl From<KaneError> for UrdfError {
    fn from(e: KaneError) -> UrdfError {
        UrdfError::new(UrdfErrorKind::Kane(e))
    }
}

impl From<BuildError> for UrdfError {
    fn from(e: BuildError) -> UrdfError {
        UrdfError::new(UrdfErrorKind::Build(e))
    }
}

/// The 1-based line of the first `<tag ... name="name" ...>` element in
/// `text` (a scan of the text: the URDF crate keeps no positions).
pub fn line_of(text: &str, tag: &str, name: &str) -> Option<usize> {
    let open = format!("<{tag}");
    let mut from = 0;
    while let Some(i) = text[from..].find(&open) {
        let start = from + i;
        let after = start + open.len();
        from = after;
        // `<jointx` is another tag
        if !text[after..].starts_with(|c: char| c.is_whitespace()) {
            continue;
        }
        let end = text[after..].find('>').map_or(text.len(), |e| after + e);
        let head = &text[after..end];
        if head.contains(&format!("name=\"{name}\"")) || head.contains(&format!("name='{name}'")) {
            return Some(text[..start].matches('\n').count() + 1);
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_the_line_of_an_element_by_name() {
        let t = "<robot>\n <link name=\"a\"/>\n <joint name=\"j\"\n  type=\"fixed\">\n <jointx name=\"k\"/>\n";
        assert_eq!(line_of(t, "link", "a"), Some(2));
        assert_eq!(line_of(t, "joint", "j"), Some(3));
        assert_eq!(line_of(t, "joint", "k"), None);
        let e = UrdfError::at(Some(3), UrdfErrorKind::Cycle("j".into()));
        assert_eq!(
            e.to_string(),
            "line 3: joint `j` is on a cycle of joints (URDF describes a tree)"
        );
    }
}
