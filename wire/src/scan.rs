//! A walk over the top-level fields of protobuf bytes, counting each field's occurrences and
//! bytes without decoding or allocating: how a field cap is checked before prost builds the
//! message (2 bytes of an empty repeated message become a whole struct once decoded).

/// Occurrences and total payload bytes of one top-level field.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct FieldTally {
    /// How many times the field occurs (a repeated field's element count).
    pub count: usize,
    /// The sum of its length-delimited payloads (0 for scalar fields).
    pub bytes: usize,
}

/// The tally of top-level field `number` in `bytes`, or `None` when the bytes are not a
/// well-formed message: then prost's decode gives the real error.
pub fn tally(bytes: &[u8], number: u32) -> Option<FieldTally> {
    let mut tally = FieldTally::default();
    let mut at = 0;
    while at < bytes.len() {
        let key = varint(bytes, &mut at)?;
        let field = u32::try_from(key >> 3).ok()?;
        let len = match key & 7 {
            0 => varint(bytes, &mut at).map(|_| 0)?,
            1 => skip(bytes, &mut at, 8).map(|_| 0)?,
            2 => {
                let len = usize::try_from(varint(bytes, &mut at)?).ok()?;
                skip(bytes, &mut at, len)?;
                len
            }
            5 => skip(bytes, &mut at, 4).map(|_| 0)?,
            // Groups (3, 4) are proto2 only; kitfleet's proto3 messages never hold them.
            _ => return None,
        };
        if field == number {
            tally.count += 1;
            tally.bytes += len;
        }
    }
    Some(tally)
}

fn varint(bytes: &[u8], at: &mut usize) -> Option<u64> {
    let mut value = 0u64;
    for shift in (0..64).step_by(7) {
        let byte = *bytes.get(*at)?;
        *at += 1;
        value |= u64::from(byte & 0x7f) << shift;
        if byte < 0x80 {
            return Some(value);
        }
    }
    None
}

fn skip(bytes: &[u8], at: &mut usize, len: usize) -> Option<()> {
    let end = at.checked_add(len).filter(|&end| end <= bytes.len())?;
    *at = end;
    Some(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::msg::{self, SkillPush, SkillSource};

    #[test]
    fn counts_repeated_elements_and_their_bytes() {
        let push = SkillPush {
            sources: vec![
                SkillSource::default(),
                SkillSource {
                    file: "a.xml".into(),
                    ..Default::default()
                },
            ],
            origin: "test".into(),
            ..Default::default()
        };
        let bytes = msg::encode(&push);
        assert_eq!(tally(&bytes, 1), Some(FieldTally { count: 2, bytes: 7 }));
        assert_eq!(tally(&bytes, 2), Some(FieldTally { count: 1, bytes: 4 }));
        assert_eq!(tally(&bytes, 9), Some(FieldTally::default()));
    }

    #[test]
    fn malformed_bytes_are_left_to_prost() {
        assert_eq!(tally(&[0x0a, 0x05, 0x01], 1), None, "a length past the end");
        assert_eq!(tally(&[0xff; 11], 1), None, "a varint that never ends");
        assert_eq!(tally(&[0x0b], 1), None, "a group");
    }
}
