//! The vision system on the network: a Zenoh queryable on `kitfleet/<fleet>/cells/<cell>/vision`
//! (the key [`wire::FleetKeys::cell_vision`] builds), taking a `kitfleet.v1.VisionQuery` and
//! answering one `kitfleet.v1.VisionReply` (prost, `wire/proto/kitfleet.proto`).
//!
//! A real camera system can offer the same queryable: nothing in it is specific to the sim.
//!
//! - `Locate`: every object matching the name, SKU or class (and inside `region` if given),
//!   with its measured pose.
//! - `InContactWith`: the objects touching `object`, each with its measured pose.
//! - `QualityCheck`: `check.passed` is false for a faulty part.
//! - `OrientationCheck`: `check.passed` when the part's z axis is within `tolerance_rad` of
//!   `expected_z_axis` (defaults: straight up, 0.1 rad); a flipped part fails.
//!
//! `timestamp_ms` is the sim clock in milliseconds since the sim started. During a vision
//! blackout the reply has `blackout = true`, no objects and the reason in `error`; an unknown
//! object or a malformed query is answered with `error` set, never left unanswered.

use nalgebra::Vector3;
use tokio::task::JoinHandle;
use wire::msg::{self, VisionQuery, VisionReply, vision_query::Query};

use super::queryable::{QueryableError, serve_protobuf};
use crate::arm::PoseSpec;
use crate::cell::Vision;
use crate::vision::{LocateQuery, Sighting, VisionError};
use crate::volume::Aabb3;

/// The orientation check's tolerance when the query gives none, radians.
pub const DEFAULT_ORIENTATION_TOLERANCE: f64 = 0.1;

/// The running queryable; dropping it undeclares it.
#[derive(Debug)]
pub struct VisionQueryable {
    task: JoinHandle<()>,
    key: String,
}

impl VisionQueryable {
    /// The key expression it answers on.
    pub fn key(&self) -> &str {
        &self.key
    }
}

impl Drop for VisionQueryable {
    fn drop(&mut self) {
        self.task.abort();
    }
}

/// Declare the queryable on `key` and answer queries with `vision` until dropped.
pub async fn serve_vision(
    session: &zenoh::Session,
    key: &str,
    vision: Vision,
) -> Result<VisionQueryable, QueryableError> {
    let task = serve_protobuf(
        session,
        key,
        move |q: Result<VisionQuery, String>| match q {
            Ok(q) => answer(&vision, &q),
            Err(e) => error_reply(&vision, e),
        },
    )
    .await?;
    Ok(VisionQueryable {
        task,
        key: key.to_string(),
    })
}

/// The reply to one query.
pub fn answer(vision: &Vision, q: &VisionQuery) -> VisionReply {
    let result = match &q.query {
        None => return error_reply(vision, "empty VisionQuery".into()),
        Some(Query::Locate(l)) => vision.locate(&locate_query(l)).map(objects),
        Some(Query::InContactWith(c)) => contacts(vision, &c.object).map(objects),
        Some(Query::QualityCheck(c)) => vision.is_faulty(&c.object).map(|faulty| {
            let detail = if faulty { "faulty" } else { "good" };
            check(!faulty, format!("{}: {detail}", c.object))
        }),
        Some(Query::OrientationCheck(c)) => orientation(vision, c),
    };
    match result {
        Ok(mut reply) => {
            reply.timestamp_ms = ms(vision.now());
            reply
        }
        Err(VisionError::Blackout { at }) => VisionReply {
            timestamp_ms: ms(at),
            blackout: true,
            error: VisionError::Blackout { at }.to_string(),
            ..VisionReply::default()
        },
        Err(e) => error_reply(vision, e.to_string()),
    }
}

fn ms(secs: f64) -> i64 {
    (secs * 1000.0).round() as i64
}

fn error_reply(vision: &Vision, error: String) -> VisionReply {
    VisionReply {
        timestamp_ms: ms(vision.now()),
        error,
        ..VisionReply::default()
    }
}

fn check(passed: bool, detail: String) -> VisionReply {
    VisionReply {
        check: Some(msg::CheckResult { passed, detail }),
        ..VisionReply::default()
    }
}

fn locate_query(l: &msg::Locate) -> LocateQuery {
    use msg::locate::Target;
    let mut q = LocateQuery::default();
    match &l.target {
        Some(Target::Name(n)) => q.name = Some(n.clone()),
        Some(Target::Sku(s)) => q.sku = Some(s.clone()),
        Some(Target::ClassName(c)) => q.class = Some(c.clone()),
        None => {}
    }
    q.region = l.region.as_ref().map(|r| {
        let p = |p: &Option<msg::Point>| p.as_ref().map_or([0.0; 3], |p| [p.x, p.y, p.z]);
        Aabb3 {
            min: p(&r.min),
            max: p(&r.max),
        }
    });
    q
}

fn contacts(vision: &Vision, object: &str) -> Result<Vec<Sighting>, VisionError> {
    let mut out = Vec::new();
    for name in vision.contacts(object)? {
        let q = LocateQuery {
            name: Some(name),
            ..LocateQuery::default()
        };
        out.extend(vision.locate(&q)?);
    }
    Ok(out)
}

fn orientation(vision: &Vision, c: &msg::OrientationCheck) -> Result<VisionReply, VisionError> {
    let z = vision.z_axis(&c.object)?;
    let expected = c
        .expected_z_axis
        .as_ref()
        .map(|v| Vector3::new(v.i, v.j, v.k))
        .filter(|v| v.norm() > 1e-9)
        .unwrap_or_else(Vector3::z);
    let tol = if c.tolerance_rad > 0.0 {
        c.tolerance_rad
    } else {
        DEFAULT_ORIENTATION_TOLERANCE
    };
    let angle = z.angle(&expected);
    let detail = format!("{}: z axis {angle:.4} rad from expected", c.object);
    Ok(check(angle <= tol, detail))
}

fn objects(seen: Vec<Sighting>) -> VisionReply {
    VisionReply {
        objects: seen.into_iter().map(located).collect(),
        ..VisionReply::default()
    }
}

fn located(s: Sighting) -> msg::LocatedObject {
    msg::LocatedObject {
        name: s.name,
        sku: s.sku.unwrap_or_default(),
        class_name: s.class,
        pose: Some(pose(&s.pose)),
    }
}

/// A pose as the wire message.
pub fn pose(p: &PoseSpec) -> msg::Pose {
    let [x, y, z] = p.point;
    let v = |a: [f64; 3]| msg::Vector {
        i: a[0],
        j: a[1],
        k: a[2],
    };
    msg::Pose {
        point: Some(msg::Point { x, y, z }),
        x_axis: Some(v(p.x_axis)),
        z_axis: Some(v(p.z_axis)),
    }
}
