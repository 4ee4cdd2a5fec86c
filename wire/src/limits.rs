//! The size limits of bus input: Zenoh's largest message, and per message kind the largest
//! payload and the caps on its heavy fields, all checked before prost decodes anything.
//!
//! Every kind's limit sits below [`MAX_MESSAGE_SIZE`], so that an oversized payload up to the
//! transport limit reaches the service and gets a clear refusal naming its kind and limit;
//! only past the transport limit does Zenoh drop the message (and the asker times out).

use crate::error::WireError;
use crate::scan;

const KIB: usize = 1024;
const MIB: usize = 1024 * KIB;

/// Zenoh's `transport/link/rx/max_message_size` in every config kitfleet builds: the largest
/// message a link reassembles (Zenoh's own default is 1 GiB).
pub const MAX_MESSAGE_SIZE: usize = 32 * MIB;

/// The largest workstation file kb-store takes, in an ontology push or a plan request.
pub const MAX_WORKSTATION_BYTES: usize = 4 * MIB;

/// The most files one skill or ontology push holds.
pub const MAX_PUSH_FILES: usize = 256;

/// A message kind kitfleet sends as a whole payload on the bus.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[allow(missing_docs)]
pub enum MessageKind {
    SkillDocument,
    SkillPush,
    SkillPushReply,
    SkillApplied,
    OntologyDocument,
    OntologyPush,
    OntologyPushReply,
    PlanRequest,
    PlanReply,
    CellStatus,
    BuildKitEvent,
    OrderSubmit,
    OrderSubmitReply,
    KitAssignment,
    KitState,
    OrderQuery,
    OrderListing,
    SupplyRequest,
    SupplyReply,
    VisionQuery,
    VisionReply,
    CellHealthListing,
    CellResetReply,
}

/// A cap on one top-level field of a kind, counted over the raw bytes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FieldCap {
    /// The field's number in `kitfleet.proto`.
    pub number: u32,
    /// The field's name, for the error.
    pub name: &'static str,
    /// The most occurrences (elements of a repeated field).
    pub max_count: usize,
    /// The most bytes over all its occurrences.
    pub max_bytes: usize,
}

impl MessageKind {
    /// Every kind, in `kitfleet.proto`'s order.
    pub const ALL: [MessageKind; 23] = [
        MessageKind::SkillDocument,
        MessageKind::SkillPush,
        MessageKind::SkillPushReply,
        MessageKind::SkillApplied,
        MessageKind::OntologyDocument,
        MessageKind::OntologyPush,
        MessageKind::OntologyPushReply,
        MessageKind::PlanRequest,
        MessageKind::PlanReply,
        MessageKind::CellStatus,
        MessageKind::BuildKitEvent,
        MessageKind::OrderSubmit,
        MessageKind::OrderSubmitReply,
        MessageKind::KitAssignment,
        MessageKind::KitState,
        MessageKind::OrderQuery,
        MessageKind::OrderListing,
        MessageKind::SupplyRequest,
        MessageKind::SupplyReply,
        MessageKind::VisionQuery,
        MessageKind::VisionReply,
        MessageKind::CellHealthListing,
        MessageKind::CellResetReply,
    ];

    /// The kind of the `kitfleet.v1` message named `name` (prost's `Name::NAME`), if it is
    /// one sent as a whole payload.
    pub fn of(name: &str) -> Option<MessageKind> {
        MessageKind::ALL.into_iter().find(|k| k.name() == name)
    }

    /// The message's name in `kitfleet.proto`.
    pub fn name(self) -> &'static str {
        match self {
            MessageKind::SkillDocument => "SkillDocument",
            MessageKind::SkillPush => "SkillPush",
            MessageKind::SkillPushReply => "SkillPushReply",
            MessageKind::SkillApplied => "SkillApplied",
            MessageKind::OntologyDocument => "OntologyDocument",
            MessageKind::OntologyPush => "OntologyPush",
            MessageKind::OntologyPushReply => "OntologyPushReply",
            MessageKind::PlanRequest => "PlanRequest",
            MessageKind::PlanReply => "PlanReply",
            MessageKind::CellStatus => "CellStatus",
            MessageKind::BuildKitEvent => "BuildKitEvent",
            MessageKind::OrderSubmit => "OrderSubmit",
            MessageKind::OrderSubmitReply => "OrderSubmitReply",
            MessageKind::KitAssignment => "KitAssignment",
            MessageKind::KitState => "KitState",
            MessageKind::OrderQuery => "OrderQuery",
            MessageKind::OrderListing => "OrderListing",
            MessageKind::SupplyRequest => "SupplyRequest",
            MessageKind::SupplyReply => "SupplyReply",
            MessageKind::VisionQuery => "VisionQuery",
            MessageKind::VisionReply => "VisionReply",
            MessageKind::CellHealthListing => "CellHealthListing",
            MessageKind::CellResetReply => "CellResetReply",
        }
    }

    /// The largest payload of this kind, in bytes: the table of `wire/README.md`.
    pub fn max_bytes(self) -> usize {
        match self {
            // Control messages: ids, names and a few numbers.
            MessageKind::SkillApplied
            | MessageKind::OrderSubmit
            | MessageKind::OrderSubmitReply
            | MessageKind::KitAssignment
            | MessageKind::OrderQuery
            | MessageKind::SupplyRequest
            | MessageKind::VisionQuery
            | MessageKind::CellResetReply => 64 * KIB,
            // Reports: maps of stock and skills, predicate results, slot checks.
            MessageKind::CellStatus
            | MessageKind::BuildKitEvent
            | MessageKind::KitState
            | MessageKind::SupplyReply => MIB,
            // Lists of errors, plan steps, objects or cells.
            MessageKind::SkillPushReply
            | MessageKind::OntologyPushReply
            | MessageKind::PlanReply
            | MessageKind::VisionReply
            | MessageKind::CellHealthListing => 4 * MIB,
            // One document, or one workstation with the request's few other fields.
            MessageKind::SkillDocument
            | MessageKind::OntologyDocument
            | MessageKind::PlanRequest => MAX_WORKSTATION_BYTES + 64 * KIB,
            MessageKind::SkillPush => 8 * MIB,
            MessageKind::OntologyPush | MessageKind::OrderListing => 16 * MIB,
        }
    }

    /// The caps on this kind's heavy fields, checked over the raw bytes before decoding.
    pub fn field_caps(self) -> &'static [FieldCap] {
        const SOURCES: FieldCap = FieldCap {
            number: 1,
            name: "sources",
            max_count: MAX_PUSH_FILES,
            max_bytes: usize::MAX,
        };
        match self {
            MessageKind::SkillPush | MessageKind::OntologyPush => &[SOURCES],
            MessageKind::PlanRequest => &[FieldCap {
                number: 3,
                name: "workstation_xml",
                max_count: 1,
                max_bytes: MAX_WORKSTATION_BYTES,
            }],
            _ => &[],
        }
    }

    /// Refuse `bytes` of this kind when over its size or a field cap; nothing is decoded.
    pub fn check(self, bytes: &[u8]) -> Result<(), WireError> {
        check_len(self.name(), bytes.len())?;
        for cap in self.field_caps() {
            // Malformed bytes have no tally: prost's decode then says what is wrong.
            let Some(tally) = scan::tally(bytes, cap.number) else {
                continue;
            };
            let over = |what: &'static str, got: usize, limit: usize| WireError::FieldOverLimit {
                message: self.name(),
                field: cap.name,
                what,
                got,
                limit,
            };
            if tally.count > cap.max_count {
                return Err(over("occurrences", tally.count, cap.max_count));
            }
            if tally.bytes > cap.max_bytes {
                return Err(over("bytes", tally.bytes, cap.max_bytes));
            }
        }
        Ok(())
    }
}

/// The largest payload of the message named `name` (prost's `Name::NAME`): its kind's
/// limit, or [`MAX_MESSAGE_SIZE`] for a message that is never a whole payload.
pub fn max_bytes_of(name: &str) -> usize {
    MessageKind::of(name).map_or(MAX_MESSAGE_SIZE, MessageKind::max_bytes)
}

/// Refuse a payload of `len` bytes of the message named `name` when over [`max_bytes_of`].
pub fn check_len(name: &'static str, len: usize) -> Result<(), WireError> {
    let limit = max_bytes_of(name);
    if len > limit {
        return Err(WireError::TooLarge {
            message: name,
            len,
            limit,
        });
    }
    Ok(())
}

/// Refuse a payload of the message named `name` (prost's `Name::NAME`) when over its size or
/// a field cap of its kind.
pub fn check(name: &'static str, bytes: &[u8]) -> Result<(), WireError> {
    match MessageKind::of(name) {
        Some(kind) => kind.check(bytes),
        None => check_len(name, bytes.len()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::msg::{self, PlanRequest, SkillPush, SkillSource, plan_request};

    /// Messages only ever sent inside another one; every other message needs a limit.
    const NESTED: &[&str] = &[
        "SkillSource",
        "ValidationError",
        "SkillPushAccepted",
        "SkillPushRejected",
        "OntologySource",
        "OntologyPushAccepted",
        "OntologyPushRejected",
        "Fact",
        "FunctionValue",
        "StateFacts",
        "PlanStep",
        "VerificationSummary",
        "EndEffectorCapability",
        "Capabilities",
        "RelationValue",
        "PredicateResult",
        "CrclCommandRecord",
        "ActionTimings",
        "RecoveryInfo",
        "KitOrder",
        "SlotQuality",
        "OrderSummary",
        "Point",
        "Vector",
        "Pose",
        "Aabb",
        "Locate",
        "InContactWith",
        "QualityCheck",
        "OrientationCheck",
        "LocatedObject",
        "CheckResult",
        "KitAttempt",
        "CellHealth",
    ];

    fn proto_messages() -> Vec<&'static str> {
        msg::PROTO
            .lines()
            .filter_map(|l| l.strip_prefix("message "))
            .filter_map(|l| l.split_whitespace().next())
            .collect()
    }

    #[test]
    fn every_message_of_the_proto_has_a_limit_or_is_nested() {
        let messages = proto_messages();
        for name in &messages {
            assert!(
                MessageKind::of(name).is_some() || NESTED.contains(name),
                "{name} has no size limit: add it to MessageKind (or NESTED in this test)"
            );
        }
        for kind in MessageKind::ALL {
            assert!(
                messages.contains(&kind.name()),
                "{kind:?} is not in the proto"
            );
            assert!(
                !NESTED.contains(&kind.name()),
                "{kind:?} is listed as nested"
            );
            assert!(
                kind.max_bytes() < MAX_MESSAGE_SIZE,
                "{kind:?} over the transport"
            );
            assert_eq!(MessageKind::of(kind.name()), Some(kind));
        }
    }

    #[test]
    fn an_oversized_payload_is_refused_with_kind_size_and_limit() {
        let err = MessageKind::OrderSubmit.check(&[0; 70_000]).unwrap_err();
        let text = err.to_string();
        assert!(text.contains("OrderSubmit"), "{text}");
        assert!(text.contains("70000 bytes"), "{text}");
        assert!(text.contains("65536"), "{text}");
    }

    #[test]
    fn too_many_push_sources_are_refused_before_decoding() {
        let push = SkillPush {
            sources: vec![SkillSource::default(); MAX_PUSH_FILES + 1],
            origin: String::new(),
            ..Default::default()
        };
        let text = MessageKind::SkillPush
            .check(&msg::encode(&push))
            .unwrap_err()
            .to_string();
        assert!(text.contains("sources"), "{text}");
        assert!(text.contains("257 occurrences"), "{text}");
    }

    #[test]
    fn a_workstation_over_its_cap_is_refused_by_field() {
        let request = PlanRequest {
            state: Some(plan_request::State::WorkstationXml(
                "x".repeat(MAX_WORKSTATION_BYTES + 1),
            )),
            ..Default::default()
        };
        let text = MessageKind::PlanRequest
            .check(&msg::encode(&request))
            .unwrap_err()
            .to_string();
        assert!(text.contains("workstation_xml"), "{text}");
        assert!(text.contains(&MAX_WORKSTATION_BYTES.to_string()), "{text}");
    }

    #[test]
    fn a_nested_message_is_held_to_the_transport_limit() {
        assert!(check("Fact", &[0; 1024]).is_ok());
        assert!(check("Fact", &vec![0; MAX_MESSAGE_SIZE + 1]).is_err());
    }
}
