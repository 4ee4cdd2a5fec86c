//! Byte offsets to 1-based line and column, in linear time over a whole document.

use super::Pos;
use std::cell::Cell;

/// Line starts of one text, and the last position asked for: the tree builder asks in
/// document order, so each column is counted on from the previous one, not from the line's
/// start (which made a one-line document quadratic).
pub(super) struct LineIndex<'t> {
    text: &'t str,
    starts: Vec<usize>,
    last: Cell<(usize, Pos)>,
}

impl<'t> LineIndex<'t> {
    /// Index `text` once; every later lookup is a binary search plus the characters since
    /// the previous lookup on the same line.
    pub(super) fn new(text: &'t str) -> Self {
        let mut starts = vec![0];
        starts.extend(text.match_indices('\n').map(|(i, _)| i + 1));
        LineIndex {
            text,
            starts,
            last: Cell::new((0, Pos { line: 1, col: 1 })),
        }
    }

    /// The line and column (in characters) of a byte offset.
    pub(super) fn pos(&self, offset: usize) -> Pos {
        let offset = offset.min(self.text.len());
        let line = self.starts.partition_point(|&s| s <= offset);
        let start = self.starts[line - 1];
        let (last_offset, last_pos) = self.last.get();
        let (from, col) =
            if last_pos.line as usize == line && (start..=offset).contains(&last_offset) {
                (last_offset, last_pos.col)
            } else {
                (start, 1)
            };
        let pos = Pos {
            line: line as u32,
            col: col + self.chars_between(from, offset) as u32,
        };
        self.last.set((offset, pos));
        pos
    }

    /// Characters in `text[from..to]`; bytes when an end is not a character boundary.
    fn chars_between(&self, from: usize, to: usize) -> usize {
        self.text
            .get(from..to)
            .map_or(to - from, |s| s.chars().count())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The position as the old, quadratic lookup counted it: from the line's start.
    fn counted_from_line_start(text: &str, offset: usize) -> Pos {
        let line_start = text[..offset].rfind('\n').map_or(0, |i| i + 1);
        Pos {
            line: text[..offset].matches('\n').count() as u32 + 1,
            col: text[line_start..offset].chars().count() as u32 + 1,
        }
    }

    #[test]
    fn lookups_in_any_order_match_counting_from_the_line_start() {
        let text = "<a>\n  <é/><b/>\n\n<c x=\"ü\"/></a>";
        let index = LineIndex::new(text);
        let offsets: Vec<usize> = text.char_indices().map(|(i, _)| i).collect();
        let mut order = offsets.clone();
        order.extend(offsets.iter().rev());
        order.extend([5, 0, text.len(), 9, 9]);
        for offset in order {
            assert_eq!(
                index.pos(offset),
                counted_from_line_start(text, offset),
                "offset {offset}"
            );
        }
    }

    #[test]
    fn an_offset_past_the_end_is_the_end() {
        let index = LineIndex::new("ab\nc");
        assert_eq!(index.pos(99), Pos { line: 2, col: 2 });
    }
}
