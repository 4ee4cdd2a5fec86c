//! Errors of the spatial core.

use thiserror::Error;

/// What can go wrong building bodies or querying the spatial index.
#[derive(Debug, Error, PartialEq)]
pub enum SpatialError {
    /// A shape with no geometry (e.g. `ExternalShape`) cannot be related to anything.
    #[error("object `{object}` has no usable geometry ({reason})")]
    NoGeometry {
        /// The object's name.
        object: String,
        /// Why its shape was unusable.
        reason: String,
    },
    /// Two bodies given to the index share a name.
    #[error("body `{0}` appears twice in the spatial index")]
    DuplicateBody(String),
    /// A query or update named a body the index does not hold.
    #[error("no body named `{0}` in the spatial index")]
    UnknownBody(String),
    /// A pose or extent was NaN or infinite.
    #[error("body `{object}` has a non-finite {what}")]
    NonFinite {
        /// The body's name.
        object: String,
        /// `pose` or `extent`.
        what: &'static str,
    },
    /// The BVH and all-pairs broad phases gave different answers on the same cell.
    #[error("the BVH and all-pairs broad phases disagree on a cell of {objects} bodies")]
    BroadPhasesDisagree {
        /// Bodies in the cell.
        objects: usize,
    },
}
