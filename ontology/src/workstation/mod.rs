//! NIST kitting workstations: the typed model and its loaders.

mod aprs2017;
mod error;
mod load;
pub mod model;
mod read;
mod resolve;
mod units;

pub use aprs2017::SLOT_LOCATION_TYPE;
pub use error::WorkstationError;
pub use load::{
    Format, class_named, detect_format, load_document, load_file, load_str, location_kind,
};
pub use model::*;
pub use read::rotation_from_axes;
