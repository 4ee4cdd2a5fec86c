//! Stream framing as CRCL4Java does it: no length prefix, each message one whole XML document.
//!
//! [`FrameDecoder`] is a sync incremental splitter over bytes; [`FrameReader`] feeds it from
//! any tokio `AsyncRead`. A document starts at `<?xml` or at a CRCL root start tag
//! (`<CRCL...`); bytes before that are skipped as garbage (NUL and whitespace silently, so an
//! optional NUL after each message is fine). A document ends when its root element closes.
//! It only tracks markup nesting; the XML codec checks the rest.
//!
//! Errors name what was wrong and leave the decoder usable: after a truncated message it
//! resumes at the document that cut it off, after malformed markup at the next document start.

use tokio::io::{AsyncRead, AsyncReadExt};

use crate::error::FrameError;

/// Default limit on one message: far above the 148 KB of the largest NIST sample.
pub const DEFAULT_MAX_FRAME: usize = 16 << 20;

/// Root element names of the three CRCL documents; seeing one nested means truncation.
const ROOTS: [&[u8]; 3] = [b"CRCLCommandInstance", b"CRCLProgram", b"CRCLStatus"];

/// Splits a byte stream into whole XML documents.
#[derive(Debug)]
pub struct FrameDecoder {
    buf: Vec<u8>,
    /// Where scanning resumes.
    pos: usize,
    /// Start of the current document, when inside one.
    start: Option<usize>,
    /// Names of open elements.
    stack: Vec<Vec<u8>>,
    /// Stream offset of `buf[0]`, for error messages.
    offset: u64,
    max_len: usize,
    skipped: u64,
}

/// What one scanning step found.
enum Step {
    NeedMore,
    Continue,
    Frame(usize),
    /// An error, and the buffer index where scanning resumes (seeking a new document).
    Error(FrameError, usize),
}

impl Default for FrameDecoder {
    fn default() -> Self {
        FrameDecoder::new()
    }
}

impl FrameDecoder {
    /// A decoder with the default size limit.
    pub fn new() -> Self {
        FrameDecoder::with_max_len(DEFAULT_MAX_FRAME)
    }

    /// A decoder that refuses messages longer than `max_len` bytes.
    pub fn with_max_len(max_len: usize) -> Self {
        FrameDecoder {
            buf: Vec::new(),
            pos: 0,
            start: None,
            stack: Vec::new(),
            offset: 0,
            max_len,
            skipped: 0,
        }
    }

    /// Append bytes read from the stream.
    pub fn push(&mut self, bytes: &[u8]) {
        self.buf.extend_from_slice(bytes);
    }

    /// Garbage bytes skipped so far (not counting whitespace and NUL between messages).
    pub fn skipped_bytes(&self) -> u64 {
        self.skipped
    }

    /// True when no part of a document is buffered.
    pub fn is_idle(&self) -> bool {
        self.start.is_none()
            && self.buf[self.pos.min(self.buf.len())..]
                .iter()
                .all(|b| is_gap(*b))
    }

    /// The next whole document, an error about a bad one, or `None` until more bytes arrive.
    pub fn next_frame(&mut self) -> Option<Result<String, FrameError>> {
        loop {
            if self.start.is_none() {
                let i = self.seek()?;
                self.start = Some(i);
                self.pos = i;
            }
            match self.step() {
                Step::Continue => {}
                Step::NeedMore => return self.check_size().map(Err),
                Step::Frame(end) => {
                    let start = self.start.unwrap_or(0);
                    let bytes = self.buf[start..end].to_vec();
                    self.consume(end);
                    return Some(String::from_utf8(bytes).map_err(FrameError::from));
                }
                Step::Error(e, resume) => {
                    self.consume(resume);
                    return Some(Err(e));
                }
            }
        }
    }

    /// Call at end of stream: an error if a document was cut off (it is then discarded).
    pub fn finish(&mut self) -> Result<(), FrameError> {
        let open = self.start.is_some();
        let what = self.open_description();
        let len = self.buf.len();
        self.consume(len);
        if open {
            Err(FrameError::Truncated(format!("stream ended {what}")))
        } else {
            Ok(())
        }
    }

    /// Drop `buf[..end]` and go back to seeking a document.
    fn consume(&mut self, end: usize) {
        self.buf.drain(..end);
        self.offset += end as u64;
        self.pos = 0;
        self.start = None;
        self.stack.clear();
    }

    fn check_size(&mut self) -> Option<FrameError> {
        let start = self.start?;
        if self.buf.len() - start <= self.max_len {
            return None;
        }
        let len = self.buf.len();
        self.consume(len);
        Some(FrameError::TooLarge {
            limit: self.max_len,
        })
    }

    fn open_description(&self) -> String {
        match self.stack.last() {
            Some(name) => format!(
                "inside <{}> (document at stream offset {})",
                String::from_utf8_lossy(name),
                self.offset + self.start.unwrap_or(0) as u64
            ),
            None => "before the root element".into(),
        }
    }

    /// Find the next document start, skipping garbage; keeps a possible partial start tag.
    fn seek(&mut self) -> Option<usize> {
        let mut i = self.pos;
        while i < self.buf.len() {
            let b = self.buf[i];
            if b == b'<' {
                let rest = &self.buf[i..];
                if starts_document(rest) {
                    return Some(i);
                }
                if could_start_document(rest) {
                    break;
                }
            }
            if !is_gap(b) {
                self.skipped += 1;
            }
            i += 1;
        }
        self.buf.drain(..i);
        self.offset += i as u64;
        self.pos = 0;
        None
    }

    /// Scan one piece of markup at or after `pos`.
    fn step(&mut self) -> Step {
        let Some(lt) = find(&self.buf, self.pos, b"<") else {
            self.pos = self.buf.len();
            return Step::NeedMore;
        };
        self.pos = lt;
        let rest = &self.buf[lt..];
        if rest.len() < 2 {
            return Step::NeedMore;
        }
        match rest[1] {
            b'?' => self.processing_instruction(lt),
            b'!' => self.declaration(lt),
            b'/' => self.end_tag(lt),
            _ => self.start_tag(lt),
        }
    }

    fn processing_instruction(&mut self, lt: usize) -> Step {
        let rest = &self.buf[lt..];
        if rest.len() < 6 && b"<?xml ".starts_with(rest) {
            return Step::NeedMore;
        }
        // `<?xml-stylesheet` and other PIs are not declarations.
        let is_decl = rest.starts_with(b"<?xml")
            && rest
                .get(5)
                .is_some_and(|b| b.is_ascii_whitespace() || *b == b'?');
        if is_decl && lt != self.start.unwrap_or(lt) {
            let e =
                FrameError::Truncated(format!("a new document began {}", self.open_description()));
            return Step::Error(e, lt);
        }
        let end = find(&self.buf, lt + 2, b"?>");
        // An XML declaration, unlike other PIs, never contains '<': one there means a cut.
        if is_decl
            && let Some(at) = find(&self.buf, lt + 2, b"<")
            && end.is_none_or(|e| at < e)
        {
            return self.cut_tag(lt, at);
        }
        match end {
            Some(end) => {
                self.pos = end + 2;
                Step::Continue
            }
            None => Step::NeedMore,
        }
    }

    fn declaration(&mut self, lt: usize) -> Step {
        let rest = &self.buf[lt..];
        let (open, close): (&[u8], &[u8]) = if rest.starts_with(b"<!--") {
            (b"<!--", b"-->")
        } else if rest.starts_with(b"<![CDATA[") {
            (b"<![CDATA[", b"]]>")
        } else if b"<!--".starts_with(rest) || b"<![CDATA[".starts_with(rest) {
            return Step::NeedMore;
        } else {
            (b"<!", b">")
        };
        match find(&self.buf, lt + open.len(), close) {
            Some(end) => {
                self.pos = end + close.len();
                Step::Continue
            }
            None => Step::NeedMore,
        }
    }

    fn end_tag(&mut self, lt: usize) -> Step {
        let gt = match tag_end(&self.buf, lt + 1) {
            TagEnd::At(gt) => gt,
            TagEnd::Cut(at) => return self.cut_tag(lt, at),
            TagEnd::Open => return Step::NeedMore,
        };
        let name = tag_name(&self.buf[lt + 2..gt]).to_vec();
        let shown = String::from_utf8_lossy(&name).into_owned();
        match self.stack.pop() {
            None => Step::Error(
                FrameError::Malformed(format!("end tag </{shown}> before any start tag")),
                gt + 1,
            ),
            Some(open) if open != name => Step::Error(
                FrameError::Malformed(format!(
                    "end tag </{shown}> does not match <{}>",
                    String::from_utf8_lossy(&open)
                )),
                gt + 1,
            ),
            Some(_) if self.stack.is_empty() => Step::Frame(gt + 1),
            Some(_) => {
                self.pos = gt + 1;
                Step::Continue
            }
        }
    }

    /// A tag starting at `lt` broken off by a `<` at `at`; scanning resumes there.
    fn cut_tag(&self, lt: usize, at: usize) -> Step {
        let name = String::from_utf8_lossy(tag_name(&self.buf[lt + 1..at])).into_owned();
        let e = FrameError::Truncated(format!(
            "tag <{name} cut off by '<' {}",
            self.open_description()
        ));
        Step::Error(e, at)
    }

    fn start_tag(&mut self, lt: usize) -> Step {
        let gt = match tag_end(&self.buf, lt + 1) {
            TagEnd::At(gt) => gt,
            TagEnd::Cut(at) => return self.cut_tag(lt, at),
            TagEnd::Open => return Step::NeedMore,
        };
        let name = tag_name(&self.buf[lt + 1..gt]).to_vec();
        if name.is_empty() {
            return Step::Error(
                FrameError::Malformed("'<' not followed by an element name".into()),
                lt + 1,
            );
        }
        if !self.stack.is_empty() && ROOTS.contains(&name.as_slice()) {
            let e = FrameError::Truncated(format!(
                "a new <{}> began {}",
                String::from_utf8_lossy(&name),
                self.open_description()
            ));
            return Step::Error(e, lt);
        }
        let self_closing = self.buf[gt - 1] == b'/';
        if self_closing && self.stack.is_empty() {
            return Step::Frame(gt + 1);
        }
        if !self_closing {
            self.stack.push(name);
        }
        self.pos = gt + 1;
        Step::Continue
    }
}

/// Whitespace or NUL: allowed between messages without counting as garbage.
fn is_gap(b: u8) -> bool {
    b == 0 || b.is_ascii_whitespace()
}

fn starts_document(rest: &[u8]) -> bool {
    rest.starts_with(b"<?xml") || rest.starts_with(b"<CRCL")
}

/// A prefix of `<?xml` or `<CRCL` cut off by the end of the buffer.
fn could_start_document(rest: &[u8]) -> bool {
    rest.len() < 5 && (b"<?xml".starts_with(rest) || b"<CRCL".starts_with(rest))
}

/// Index of `needle` in `buf` at or after `from`.
fn find(buf: &[u8], from: usize, needle: &[u8]) -> Option<usize> {
    buf.get(from..)?
        .windows(needle.len())
        .position(|w| w == needle)
        .map(|i| i + from)
}

/// Where a tag ends.
enum TagEnd {
    /// The index of its `>`.
    At(usize),
    /// A `<` came first (never legal inside a tag, even quoted): the tag was cut off there.
    Cut(usize),
    /// Neither yet.
    Open,
}

/// Find the `>` closing a tag, skipping quoted attribute values.
fn tag_end(buf: &[u8], from: usize) -> TagEnd {
    let mut quote = None;
    for (i, &b) in buf.iter().enumerate().skip(from) {
        match (quote, b) {
            (_, b'<') => return TagEnd::Cut(i),
            (None, b'"' | b'\'') => quote = Some(b),
            (Some(q), _) if b == q => quote = None,
            (None, b'>') => return TagEnd::At(i),
            _ => {}
        }
    }
    TagEnd::Open
}

/// The element name at the start of a tag's inside.
fn tag_name(inside: &[u8]) -> &[u8] {
    let end = inside
        .iter()
        .position(|b| b.is_ascii_whitespace() || *b == b'/' || *b == b'>')
        .unwrap_or(inside.len());
    &inside[..end]
}

/// Reads whole XML documents from an async byte stream.
#[derive(Debug)]
pub struct FrameReader<R> {
    inner: R,
    decoder: FrameDecoder,
    chunk: Vec<u8>,
    eof: bool,
}

impl<R: AsyncRead + Unpin> FrameReader<R> {
    /// A reader over `inner` with the default size limit.
    pub fn new(inner: R) -> Self {
        FrameReader {
            inner,
            decoder: FrameDecoder::new(),
            chunk: vec![0; 16 * 1024],
            eof: false,
        }
    }

    /// The next document; `Ok(None)` at a clean end of stream. Cancel-safe: a cancelled call
    /// loses no bytes. After an `Err` (other than I/O) the reader can be used again.
    pub async fn next_frame(&mut self) -> Result<Option<String>, FrameError> {
        loop {
            if let Some(frame) = self.decoder.next_frame() {
                return frame.map(Some);
            }
            if self.eof {
                self.decoder.finish()?;
                return Ok(None);
            }
            let n = self.inner.read(&mut self.chunk).await?;
            if n == 0 {
                self.eof = true;
            } else {
                self.decoder.push(&self.chunk[..n]);
            }
        }
    }

    /// Garbage bytes skipped so far.
    pub fn skipped_bytes(&self) -> u64 {
        self.decoder.skipped_bytes()
    }

    /// The underlying stream.
    pub fn get_mut(&mut self) -> &mut R {
        &mut self.inner
    }
}
