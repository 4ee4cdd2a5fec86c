//! A line diff between two versions of a skill document (longest common subsequence).

/// One line of a diff.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct DiffLine {
    /// `=` kept, `-` only in the old version, `+` only in the new one.
    pub op: char,
    /// The line's text.
    pub text: String,
}

/// Past this many lines on either side the table of the LCS is too big (n×m cells): the
/// diff is then the whole old text removed and the new one added.
const MAX_LINES: usize = 4_000;

/// The lines of `old` and `new`, each kept, removed or added.
pub fn lines(old: &str, new: &str) -> Vec<DiffLine> {
    let a: Vec<&str> = old.lines().collect();
    let b: Vec<&str> = new.lines().collect();
    if a.len() > MAX_LINES || b.len() > MAX_LINES {
        return whole(&a, &b);
    }
    // lcs[i][j]: the longest common subsequence of a[i..] and b[j..].
    let mut lcs = vec![vec![0u32; b.len() + 1]; a.len() + 1];
    for i in (0..a.len()).rev() {
        for j in (0..b.len()).rev() {
            lcs[i][j] = if a[i] == b[j] {
                lcs[i + 1][j + 1] + 1
            } else {
                lcs[i + 1][j].max(lcs[i][j + 1])
            };
        }
    }
    let (mut i, mut j) = (0, 0);
    let mut out = Vec::new();
    let line = |op, text: &str| DiffLine {
        op,
        text: text.to_string(),
    };
    while i < a.len() && j < b.len() {
        if a[i] == b[j] {
            out.push(line('=', a[i]));
            i += 1;
            j += 1;
        } else if lcs[i + 1][j] >= lcs[i][j + 1] {
            out.push(line('-', a[i]));
            i += 1;
        } else {
            out.push(line('+', b[j]));
            j += 1;
        }
    }
    out.extend(a[i..].iter().map(|t| line('-', t)));
    out.extend(b[j..].iter().map(|t| line('+', t)));
    out
}

fn whole(a: &[&str], b: &[&str]) -> Vec<DiffLine> {
    let removed = a.iter().map(|t| DiffLine {
        op: '-',
        text: t.to_string(),
    });
    let added = b.iter().map(|t| DiffLine {
        op: '+',
        text: t.to_string(),
    });
    removed.chain(added).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_changed_line_is_removed_and_added_between_kept_lines() {
        let d = lines("a\nb\nc\n", "a\nB\nc\nd\n");
        let ops: String = d.iter().map(|l| l.op).collect();
        assert_eq!(ops, "=-+=+");
        assert_eq!(d[2].text, "B");
    }
}
