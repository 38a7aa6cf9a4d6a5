#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

mod polygon2d;
mod stance;
mod vector3;

pub use nalgebra::{Point2, Point3, Vector2, Vector3};
pub use polygon2d::{
    cross, cross2, hull_indices, hull_points, shoelace_area, ConvexPolygon, Edge, HULL_TOLERANCE,
};
pub use stance::{
    ComBound, Contact, Stance, MAX_FRICTION, MAX_GRAVITY, MAX_LIMIT, MAX_MASS, MAX_POSITION,
    STANDARD_GRAVITY,
};
pub use vector3::{skew, tangent_basis};

/// Errors building geometric objects.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum GeomError {
    /// A polygon needs at least three non-collinear vertices.
    #[error("a convex polygon needs at least 3 non-collinear vertices, got {count}")]
    TooFewVertices {
        /// How many distinct hull vertices there were.
        count: usize,
    },
    /// A coordinate is NaN or infinite.
    #[error("vertex {index} has a non-finite coordinate")]
    NonFinite {
        /// Index of the vertex.
        index: usize,
    },
    /// The vertices do not turn left at `index`.
    #[error("vertices are not strictly convex and counter-clockwise at vertex {index}")]
    NotConvex {
        /// Index of the offending vertex.
        index: usize,
    },
}

/// What is wrong with a field of a stance.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum Problem {
    /// NaN or infinite.
    NotFinite(f64),
    /// Negative where it must be ≥ 0.
    Negative(f64),
    /// Zero or negative where it must be > 0.
    NotPositive(f64),
    /// A vector of zero length where a direction is needed.
    ZeroVector,
    /// Beyond the accepted range (README, "What is refused, and the accepted ranges"): the
    /// magnitude must be at most `max`, in the field's unit.
    OutOfRange {
        /// The value given.
        value: f64,
        /// The largest accepted magnitude.
        max: f64,
    },
    /// An empty list or name.
    Empty,
    /// A list whose length must equal another's.
    LengthMismatch {
        /// The length it must have.
        expected: usize,
        /// The length it has.
        found: usize,
    },
    /// A required field is absent; the text names what to give.
    Missing(&'static str),
    /// Two fields that exclude each other are both given; names the other one.
    Conflict(&'static str),
    /// A name that refers to nothing defined.
    Unknown(String),
    /// Two consecutive stances of a motion that do not differ by exactly one contact.
    Step {
        /// The earlier stance.
        from: String,
        /// The later stance.
        to: String,
        /// Contacts added.
        added: Vec<String>,
        /// Contacts removed.
        removed: Vec<String>,
    },
    /// A name used twice.
    Duplicate {
        /// Index of the first use.
        first: usize,
        /// The name.
        name: String,
    },
}

impl std::fmt::Display for Problem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Problem::NotFinite(x) => write!(f, "must be finite, got {x}"),
            Problem::Negative(x) => write!(f, "must be >= 0, got {x}"),
            Problem::NotPositive(x) => write!(f, "must be > 0, got {x}"),
            Problem::ZeroVector => write!(f, "must be a non-zero vector"),
            Problem::OutOfRange { value, max } => {
                write!(f, "must be at most {max:e} in magnitude, got {value:e}")
            }
            Problem::Empty => write!(f, "must not be empty"),
            Problem::LengthMismatch { expected, found } => {
                write!(f, "must have one entry per point ({expected}), got {found}")
            }
            Problem::Missing(what) => write!(f, "missing: give either `{what}` or `{what}s`"),
            Problem::Conflict(other) => write!(f, "conflicts with {other}: give only one of the two"),
            Problem::Unknown(name) => write!(f, "{name:?} is not defined"),
            Problem::Step { from, to, added, removed } => write!(
                f,
                "stances {from:?} and {to:?} must differ by exactly one contact added or removed, but {} added {added:?} and {} removed {removed:?}",
                added.len(),
                removed.len()
            ),
            Problem::Duplicate { first, name } => write!(f, "name {name:?} is already used by contacts[{first}]"),
        }
    }
}

/// An invalid stance field: its path (`contacts[1].friction`) and what is wrong with it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{field}: {problem}")]
pub struct StanceError {
    /// Field path, for example `contacts[1].friction`.
    pub field: String,
    /// What is wrong.
    pub problem: Problem,
}
