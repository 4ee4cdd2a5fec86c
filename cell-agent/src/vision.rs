//! The vision side of the basis set: a `VisionSource` answers `kitfleet.v1.VisionQuery`s.
//! Production asks the cell's Zenoh vision queryable (`ZenohVision`); unit tests may answer
//! in process. Conversions between the wire's poses and nalgebra live here too.

use std::time::Duration;

use futures::future::BoxFuture;
use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};
use wire::msg::{self, VisionQuery, VisionReply};

/// Why vision gave no usable answer.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum VisionError {
    /// No reply arrived (no queryable, or it did not answer in time).
    #[error("vision on {key}: no reply within {timeout:?}; {}", no_sim_hint(key))]
    NoReply {
        /// The key asked.
        key: String,
        /// How long the agent waited.
        timeout: Duration,
    },
    /// The transport failed.
    #[error("vision on {key}: {message}")]
    Transport {
        /// The key asked.
        key: String,
        /// What failed.
        message: String,
    },
    /// The camera was blacked out.
    #[error("vision blackout: {0}")]
    Blackout(String),
    /// The vision system answered with an error.
    #[error("vision error: {0}")]
    Answered(String),
}

/// Why a cell's own key (`.../cells/<cell>/vision` or `/supply`) most likely got no answer:
/// no simulated (or real) cell of the same id on the same Zenoh network.
pub fn no_sim_hint(key: &str) -> String {
    let mut chunks = key.rsplit('/');
    let what = chunks.next().unwrap_or("vision");
    let cell = chunks.next().unwrap_or("?");
    format!(
        "nothing answers {what} for cell `{cell}`: is `kitfleet sim serve --cell {cell}` \
         running on the same Zenoh network (the same router and --fleet)?"
    )
}

/// Something that answers vision queries.
pub trait VisionSource: Send + Sync {
    /// Answer one query.
    fn query(&self, q: VisionQuery) -> BoxFuture<'_, Result<VisionReply, VisionError>>;
}

/// A reply with its error and blackout flags turned into `Err`.
pub fn checked(reply: VisionReply) -> Result<VisionReply, VisionError> {
    if reply.blackout {
        return Err(VisionError::Blackout(reply.error));
    }
    if !reply.error.is_empty() {
        return Err(VisionError::Answered(reply.error));
    }
    Ok(reply)
}

/// The cell's vision queryable over Zenoh.
pub struct ZenohVision {
    session: zenoh::Session,
    key: String,
    timeout: Duration,
}

impl ZenohVision {
    /// A client of the queryable on `key` (`FleetKeys::cell_vision`).
    pub fn new(session: zenoh::Session, key: impl Into<String>, timeout: Duration) -> Self {
        ZenohVision {
            session,
            key: key.into(),
            timeout,
        }
    }

    async fn ask(&self, q: VisionQuery) -> Result<VisionReply, VisionError> {
        let transport = |e: zenoh::Error| VisionError::Transport {
            key: self.key.clone(),
            message: e.to_string(),
        };
        let replies = self
            .session
            .get(self.key.clone())
            .payload(msg::encode(&q))
            .timeout(self.timeout)
            .await
            .map_err(transport)?;
        let reply = replies
            .recv_async()
            .await
            .map_err(|_| VisionError::NoReply {
                key: self.key.clone(),
                timeout: self.timeout,
            })?;
        let sample = reply.result().map_err(|e| VisionError::Transport {
            key: self.key.clone(),
            message: format!("error reply: {e:?}"),
        })?;
        msg::decode_payload(sample.payload()).map_err(|e| VisionError::Transport {
            key: self.key.clone(),
            message: e.to_string(),
        })
    }
}

impl VisionSource for ZenohVision {
    fn query(&self, q: VisionQuery) -> BoxFuture<'_, Result<VisionReply, VisionError>> {
        Box::pin(self.ask(q))
    }
}

/// A wire pose as an isometry; degenerate axes give the identity rotation.
pub fn isometry_of(p: &msg::Pose) -> Isometry3<f64> {
    let pt = p.point.unwrap_or_default();
    let v = |v: &Option<msg::Vector>, d: Vector3<f64>| {
        v.as_ref().map_or(d, |v| Vector3::new(v.i, v.j, v.k))
    };
    let rotation = frame(v(&p.x_axis, Vector3::x()), v(&p.z_axis, Vector3::z()));
    Isometry3::from_parts(Translation3::new(pt.x, pt.y, pt.z), rotation)
}

/// The rotation whose x and z axes are these (re-orthogonalised).
pub fn frame(x: Vector3<f64>, z: Vector3<f64>) -> UnitQuaternion<f64> {
    let z = z.try_normalize(1e-12).unwrap_or_else(Vector3::z);
    let x = (x - z * x.dot(&z))
        .try_normalize(1e-12)
        .unwrap_or_else(|| z.cross(&Vector3::y()).normalize());
    let y = z.cross(&x);
    let m = Matrix3::from_columns(&[x, y, z]);
    UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(m))
}

/// A CRCL pose as an isometry.
pub fn isometry_of_crcl(p: &crcl::Pose) -> Isometry3<f64> {
    let rotation = frame(
        Vector3::new(p.x_axis.i, p.x_axis.j, p.x_axis.k),
        Vector3::new(p.z_axis.i, p.z_axis.j, p.z_axis.k),
    );
    Isometry3::from_parts(Translation3::new(p.point.x, p.point.y, p.point.z), rotation)
}

/// An isometry as a CRCL pose.
pub fn crcl_pose(p: &Isometry3<f64>) -> crcl::Pose {
    let t = p.translation.vector;
    let x = p.rotation * Vector3::x();
    let z = p.rotation * Vector3::z();
    crcl::Pose::new(
        crcl::Point::new(t.x, t.y, t.z),
        crcl::Vector::new(x.x, x.y, x.z),
        crcl::Vector::new(z.x, z.y, z.z),
    )
}

#[cfg(test)]
mod hint_tests {
    use super::*;

    #[test]
    fn no_reply_names_the_key_the_cell_and_the_sim_to_start() {
        let e = VisionError::NoReply {
            key: "kitfleet/default/cells/cell-7/vision".into(),
            timeout: Duration::from_secs(5),
        };
        let text = e.to_string();
        assert!(
            text.contains("kitfleet/default/cells/cell-7/vision"),
            "{text}"
        );
        assert!(
            text.contains("`kitfleet sim serve --cell cell-7`"),
            "{text}"
        );
        let supply = no_sim_hint("kitfleet/default/cells/cell-7/supply");
        assert!(
            supply.starts_with("nothing answers supply for cell `cell-7`"),
            "{supply}"
        );
    }
}
