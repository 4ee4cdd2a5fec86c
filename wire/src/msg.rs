//! The protobuf messages of `wire/proto/kitfleet.proto` (package `kitfleet.v1`), and codecs.

use prost::{Message, Name};
use zenoh::bytes::ZBytes;

use crate::error::WireError;

/// The generated `kitfleet.v1` types; re-exported at the root of this module.
pub mod v1 {
    #![allow(missing_docs)]
    include!(concat!(env!("OUT_DIR"), "/kitfleet.v1.rs"));
}

pub use v1::*;

/// The `.proto` source, for tools and other languages that want the exact schema in use.
pub const PROTO: &str = include_str!("../proto/kitfleet.proto");

/// Encode a message to the bytes of a Zenoh payload.
pub fn encode<M: Message>(msg: &M) -> Vec<u8> {
    msg.encode_to_vec()
}

/// Decode a message, after refusing bytes over its kind's limits ([`crate::limits`]); the
/// error names the expected message type.
pub fn decode<M: Message + Name + Default>(bytes: &[u8]) -> Result<M, WireError> {
    crate::limits::check(M::NAME, bytes)?;
    M::decode(bytes).map_err(|source| WireError::Decode {
        message: M::full_name(),
        len: bytes.len(),
        source,
    })
}

/// Decode a message from a Zenoh payload (a sample's, query's or reply's), bounded as
/// [`decode`] is; an oversized payload is refused before it is even copied.
pub fn decode_payload<M: Message + Name + Default>(payload: &ZBytes) -> Result<M, WireError> {
    crate::limits::check_len(M::NAME, payload.len())?;
    decode(&payload.to_bytes())
}

impl RecoveryCause {
    /// How people read the cause: the console's log and the demo's summary.
    pub fn label(self) -> &'static str {
        match self {
            Self::Unspecified => "unspecified",
            Self::Predicate => "failed predicate",
            Self::LateBinding => "late binding",
            Self::DroppedPart => "dropped part",
            Self::FlippedPart => "flipped part",
            Self::FaultyPart => "faulty part",
            Self::KitCheck => "kit check",
            Self::VisionBlackout => "vision blackout",
            Self::SkillSetChanged => "skill set changed",
        }
    }
}

impl RecoveryStrategy {
    /// How people read the strategy: the console's log and `cell run`'s.
    pub fn label(self) -> &'static str {
        match self {
            Self::Unspecified => "?",
            Self::Replan => "replan",
            Self::Wait => "wait",
            Self::Rebind => "rebind",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trips_a_nested_message() {
        let status = CellStatus {
            cell: "c1".into(),
            state: CellState::Building as i32,
            skill_versions: [("place-part".to_string(), 3)].into(),
            stock: [("sku-a".to_string(), 7)].into(),
            capabilities: Some(Capabilities {
                end_effectors: vec!["gripper-1".into()],
                skills: vec!["place-part".into()],
                ..Default::default()
            }),
            ..Default::default()
        };
        let back: CellStatus = decode(&encode(&status)).unwrap();
        assert_eq!(back, status);
        assert_eq!(back.state(), CellState::Building);
    }

    #[test]
    fn oneofs_and_enums_keep_their_meaning() {
        let reply = SkillPushReply {
            outcome: Some(skill_push_reply::Outcome::Rejected(SkillPushRejected {
                errors: vec![ValidationError {
                    file: "inspect-part.xml".into(),
                    line: 12,
                    column: 5,
                    message: "unknown predicate".into(),
                }],
            })),
        };
        assert_eq!(decode::<SkillPushReply>(&encode(&reply)).unwrap(), reply);
        let order = KitOrder::default();
        assert_eq!(
            order.priority(),
            Priority::Normal,
            "an order that says nothing is normal"
        );
    }

    #[test]
    fn equal_maps_encode_to_equal_bytes() {
        let a = CellStatus {
            stock: [("b".to_string(), 1), ("a".to_string(), 2)].into(),
            ..Default::default()
        };
        let b = CellStatus {
            stock: [("a".to_string(), 2), ("b".to_string(), 1)].into(),
            ..Default::default()
        };
        assert_eq!(encode(&a), encode(&b));
    }

    #[test]
    fn decode_error_names_the_message_type() {
        let err = decode::<BuildKitEvent>(&[0xff, 0xff, 0xff]).unwrap_err();
        let text = err.to_string();
        assert!(text.contains("kitfleet.v1.BuildKitEvent"), "{text}");
        assert!(text.contains("3 bytes"), "{text}");
    }

    #[test]
    fn the_proto_source_is_the_compiled_one() {
        assert!(PROTO.contains("package kitfleet.v1;"));
        assert_eq!(SkillDocument::full_name(), "kitfleet.v1.SkillDocument");
    }
}
