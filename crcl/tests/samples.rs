//! Every NIST sample decodes, re-encodes to an equal value, and the re-encoding passes xmllint.

use std::path::Path;

use crcl::{Document, decode_document, encode_document};

fn schema_for(doc: &Document) -> &'static str {
    match doc {
        Document::Command(_) => "CRCLCommandInstance.xsd",
        Document::Program(_) => "CRCLProgramInstance.xsd",
        Document::Status(_) => "CRCLStatus.xsd",
    }
}

fn round_trip(path: &Path) {
    let text = std::fs::read_to_string(path).unwrap();
    let doc = decode_document(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let encoded = encode_document(&doc).unwrap();
    let again =
        decode_document(&encoded).unwrap_or_else(|e| panic!("{}: re-decode: {e}", path.display()));
    assert_eq!(doc, again, "{}", path.display());
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join(path.file_name().unwrap());
    std::fs::write(&out, &encoded).unwrap();
    let xsd = test_peers::crcl_dir().join(schema_for(&doc));
    test_peers::xsd_valid(&xsd, &out)
        .unwrap_or_else(|e| panic!("{} re-encoded is invalid: {e}\n{encoded}", path.display()));
}

#[test]
fn every_sample_round_trips_and_stays_valid() {
    let mut n = 0;
    for entry in std::fs::read_dir(test_peers::crcl_dir()).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "xml") {
            round_trip(&path);
            n += 1;
        }
    }
    assert_eq!(n, 14, "expected the 14 sample files");
}

#[test]
fn move_all_red_pegs_keeps_every_command() {
    let text =
        std::fs::read_to_string(test_peers::crcl_dir().join("MOVE_ALL_RED_PEGS.xml")).unwrap();
    let program = crcl::decode_program(&text).unwrap();
    let middles = text.matches("<MiddleCommand ").count();
    assert_eq!(program.middle_commands.len(), middles);
}
