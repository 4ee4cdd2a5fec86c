//! Framing tested byte by byte, on chunk boundaries chosen by proptest, and over real TCP.

use crcl::framing::FrameDecoder;
use crcl::{FrameError, FrameReader, decode_document};
use proptest::prelude::*;

/// The NIST samples as (file name, text), smallest first.
fn samples() -> Vec<(String, String)> {
    let mut v: Vec<(String, String)> = std::fs::read_dir(test_peers::crcl_dir())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "xml"))
        .map(|p| {
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            (name, std::fs::read_to_string(&p).unwrap())
        })
        .collect();
    v.sort_by_key(|(_, t)| t.len());
    v
}

fn drain(d: &mut FrameDecoder) -> Vec<Result<String, String>> {
    std::iter::from_fn(|| d.next_frame())
        .map(|r| r.map_err(|e| e.to_string()))
        .collect()
}

fn feed_in_pieces(bytes: &[u8], cuts: &[usize]) -> Vec<Result<String, String>> {
    let mut d = FrameDecoder::new();
    let mut out = Vec::new();
    let mut last = 0;
    for &c in cuts.iter().chain(std::iter::once(&bytes.len())) {
        let c = c.clamp(last, bytes.len());
        d.push(&bytes[last..c]);
        out.extend(drain(&mut d));
        last = c;
    }
    assert!(d.finish().is_ok());
    out
}

#[test]
fn all_samples_byte_by_byte_with_nul_and_garbage_between() {
    let samples = samples();
    let mut stream = b"garbage before anything\n".to_vec();
    for (i, (_, text)) in samples.iter().enumerate() {
        stream.extend_from_slice(text.as_bytes());
        stream.extend_from_slice(if i % 2 == 0 {
            b"\0"
        } else {
            b"\r\n junk > < \n"
        });
    }
    let mut d = FrameDecoder::new();
    let mut frames = Vec::new();
    for b in &stream {
        d.push(std::slice::from_ref(b));
        frames.extend(drain(&mut d));
    }
    d.finish().unwrap();
    assert_eq!(frames.len(), samples.len());
    for ((name, text), frame) in samples.iter().zip(frames) {
        let frame = frame.unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(
            decode_document(&frame).unwrap(),
            decode_document(text).unwrap(),
            "{name}"
        );
    }
    assert!(d.skipped_bytes() > 0);
}

#[test]
fn several_messages_in_one_read() {
    let s = samples();
    let text = format!("{}{}{}", s[0].1, s[1].1, s[2].1);
    let frames = feed_in_pieces(text.as_bytes(), &[]);
    assert_eq!(frames.len(), 3);
    assert!(frames.iter().all(Result::is_ok));
}

#[test]
fn document_without_declaration_and_self_closing_root() {
    let text = "<CRCLStatus a=\"x > y\"><CommandStatus/></CRCLStatus><CRCLStatus/>\0";
    let frames = feed_in_pieces(text.as_bytes(), &[3, 20, 21]);
    assert_eq!(
        frames,
        vec![
            Ok("<CRCLStatus a=\"x > y\"><CommandStatus/></CRCLStatus>".to_string()),
            Ok("<CRCLStatus/>".to_string())
        ]
    );
}

#[test]
fn comments_cdata_and_pis_do_not_confuse_nesting() {
    let text = "<?xml version=\"1.0\"?><!-- </CRCLStatus> --><?xml-stylesheet href=\"a\"?>\
                <CRCLStatus><Name><![CDATA[</Name>]]></Name></CRCLStatus>";
    let frames = feed_in_pieces(text.as_bytes(), &[1, 2, 30, 60]);
    assert_eq!(frames, vec![Ok(text.to_string())]);
}

#[test]
fn truncated_message_is_reported_and_the_next_one_survives() {
    let s = samples();
    let whole = &s[0].1;
    let cut = &whole[..whole.len() / 2];
    let text = format!("{cut}{whole}");
    let frames = feed_in_pieces(text.as_bytes(), &[]);
    assert_eq!(frames.len(), 2, "{frames:?}");
    let err = frames[0].as_ref().unwrap_err();
    assert!(err.starts_with("truncated message"), "{err}");
    assert_eq!(frames[1].as_deref(), Ok(whole.trim_end()));
}

#[test]
fn nested_root_without_declaration_counts_as_truncation() {
    let text = "<CRCLCommandInstance><CRCLCommand><CRCLStatus></CRCLStatus>";
    let frames = feed_in_pieces(text.as_bytes(), &[]);
    assert_eq!(frames.len(), 2);
    let err = frames[0].as_ref().unwrap_err();
    assert!(
        err.contains("<CRCLStatus> began inside <CRCLCommand>"),
        "{err}"
    );
    assert_eq!(frames[1].as_deref(), Ok("<CRCLStatus></CRCLStatus>"));
}

#[test]
fn mismatched_end_tag_names_both_tags_then_resyncs() {
    let text = "<CRCLStatus><A></B></CRCLStatus><?xml version=\"1.0\"?><CRCLStatus/>";
    let frames = feed_in_pieces(text.as_bytes(), &[]);
    assert_eq!(frames.len(), 2, "{frames:?}");
    let err = frames[0].as_ref().unwrap_err();
    assert!(err.contains("</B> does not match <A>"), "{err}");
    assert_eq!(
        frames[1].as_deref(),
        Ok("<?xml version=\"1.0\"?><CRCLStatus/>")
    );
}

#[test]
fn end_of_stream_inside_a_message_is_an_error() {
    let mut d = FrameDecoder::new();
    d.push(b"<CRCLStatus><CommandStatus>");
    assert!(d.next_frame().is_none());
    let err = d.finish().unwrap_err();
    assert!(matches!(err, FrameError::Truncated(_)));
    assert!(err.to_string().contains("inside <CommandStatus>"), "{err}");
    assert!(d.finish().is_ok(), "the cut-off document is discarded");
}

#[test]
fn oversized_message_is_refused_and_decoder_recovers() {
    let mut d = FrameDecoder::with_max_len(64);
    d.push(b"<CRCLStatus>");
    d.push(&[b'x'; 100]);
    let err = d.next_frame().unwrap().unwrap_err();
    assert!(matches!(err, FrameError::TooLarge { limit: 64 }), "{err}");
    d.push(b"</CRCLStatus><CRCLStatus/>");
    assert_eq!(d.next_frame().unwrap().unwrap(), "<CRCLStatus/>");
}

#[test]
fn non_utf8_message_is_an_error_not_a_panic() {
    let mut d = FrameDecoder::new();
    d.push(b"<CRCLStatus>\xff\xfe</CRCLStatus><CRCLStatus/>");
    assert!(matches!(d.next_frame(), Some(Err(FrameError::NotUtf8(_)))));
    assert_eq!(d.next_frame().unwrap().unwrap(), "<CRCLStatus/>");
}

#[tokio::test]
async fn frame_reader_over_tcp_in_small_writes() {
    use tokio::io::AsyncWriteExt;
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let addr = listener.local_addr().unwrap();
    let s = samples();
    let texts: Vec<String> = s.iter().map(|(_, t)| t.trim_end().to_string()).collect();
    let sent = texts.clone();
    let writer = tokio::spawn(async move {
        let mut sock = tokio::net::TcpStream::connect(addr).await.unwrap();
        for t in &sent {
            for chunk in t.as_bytes().chunks(977) {
                sock.write_all(chunk).await.unwrap();
            }
            sock.write_all(b"\0").await.unwrap();
        }
        sock.write_all(b"<CRCLStatus><Cut").await.unwrap();
    });
    let (sock, _) = listener.accept().await.unwrap();
    let mut reader = FrameReader::new(sock);
    for t in &texts {
        assert_eq!(reader.next_frame().await.unwrap().as_ref(), Some(t));
    }
    writer.await.unwrap();
    assert!(matches!(
        reader.next_frame().await,
        Err(FrameError::Truncated(_))
    ));
    assert!(reader.next_frame().await.unwrap().is_none());
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn random_concatenations_split_at_random_points(
        picks in proptest::collection::vec(0usize..13, 1..8),
        seps in proptest::collection::vec(0usize..4, 8),
        cuts in proptest::collection::vec(any::<proptest::sample::Index>(), 0..40),
    ) {
        // The 13 smaller samples; MOVE_ALL_RED_PEGS is covered byte by byte above.
        let s = samples();
        let mut stream = Vec::new();
        let mut expected = Vec::new();
        for (i, &p) in picks.iter().enumerate() {
            stream.extend_from_slice(s[p].1.as_bytes());
            expected.push(Ok(s[p].1.trim_end().to_string()));
            let sep: &[u8] = match seps[i % seps.len()] { 0 => b"", 1 => b"\0", 2 => b"\n\n", _ => b"noise" };
            stream.extend_from_slice(sep);
        }
        let mut cuts: Vec<usize> = cuts.iter().map(|i| i.index(stream.len() + 1)).collect();
        cuts.sort_unstable();
        prop_assert_eq!(feed_in_pieces(&stream, &cuts), expected);
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    /// A message cut anywhere after its start, then a whole one: one error, then the whole one.
    /// (Samples with comments are left out: a cut inside `<!--` swallows until `-->`.)
    #[test]
    fn truncation_at_any_point_resyncs(pick in 0usize..13, next in 0usize..13, at in any::<proptest::sample::Index>()) {
        let s: Vec<_> = samples().into_iter().filter(|(_, t)| !t.contains("<!--")).collect();
        let cut_from = &s[pick % s.len()].1;
        let whole = &s[next % s.len()].1;
        let cut = 6 + at.index(cut_from.trim_end().len() - 6);
        let stream = format!("{}{}", &cut_from[..cut], whole);
        let frames = feed_in_pieces(stream.as_bytes(), &[]);
        prop_assert_eq!(frames.len(), 2, "{:?}", frames);
        prop_assert!(frames[0].as_ref().is_err_and(|e| e.starts_with("truncated")), "{:?}", frames[0]);
        prop_assert_eq!(frames[1].as_deref(), Ok(whole.trim_end()));
    }
}
