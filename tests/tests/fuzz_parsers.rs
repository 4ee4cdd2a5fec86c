//! Fuzzing on stable Rust (issue "Hostile and heavy input", item 7): structural mutations of
//! real documents — NIST's workstation and SOAP files, the shipped skills, NIST's CRCL samples
//! and PDDL — fed to every parser. Each must answer Ok or a typed error: no panic, no stack
//! overflow, no hang. Mutations cut, delete, duplicate and overwrite spans, insert nesting past
//! every depth limit, and splice in hostile numbers and entities.
//!
//! The count is bounded for CI (`KITFLEET_FUZZ_CASES`, default 500 per document); proptest
//! prints a minimal failing input when one panics.

use std::path::Path;

use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};

/// One mutation: which, where, how much, with what byte.
type Mutation = (u8, u32, u32, u8);

/// Text that parsers must refuse cleanly, spliced in by mutation 5.
const HOSTILE: [&str; 10] = [
    "NaN",
    "inf",
    "-1e309",
    "99999999999999999999999",
    "&lt;&amp;&#0;&#xFFFFFFFF;",
    "<!DOCTYPE x [<!ENTITY a \"aaaa\">]>",
    "]]>",
    "\u{0}",
    "(((((((((((",
    "\"'<>/=",
];

/// Bytes that mean something to some parser, written over one byte by mutation 3.
const SPECIAL: &[u8] = b"<>&\"'/= \n(;)?-0x";

/// How many mutants of each document.
fn cases() -> u32 {
    std::env::var("KITFLEET_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(500)
}

fn mutations() -> impl Strategy<Value = Vec<Mutation>> {
    prop::collection::vec((0u8..6, any::<u32>(), any::<u32>(), any::<u8>()), 1..6)
}

/// `text` with `ops` applied, in order.
fn mutate(text: &str, ops: &[Mutation]) -> String {
    let mut b = text.as_bytes().to_vec();
    for &(op, at, len, byte) in ops {
        if b.is_empty() {
            break;
        }
        let at = at as usize % b.len();
        let end = (at + len as usize % 256).min(b.len());
        match op {
            0 => b.truncate(at),
            1 => {
                b.drain(at..end);
            }
            2 => {
                let span = b[at..end].to_vec();
                b.splice(at..at, span);
            }
            3 => b[at] = SPECIAL[byte as usize % SPECIAL.len()],
            // Deeper than every parser's limit (256 XML elements, 512 PDDL lists).
            4 => {
                let depth = 200 + len as usize % 700;
                let open = if byte % 2 == 0 { "<a>" } else { "(" };
                b.splice(at..at, open.repeat(depth).into_bytes());
            }
            _ => {
                let s = HOSTILE[byte as usize % HOSTILE.len()];
                b.splice(at..end, s.bytes());
            }
        }
    }
    String::from_utf8_lossy(&b).into_owned()
}

/// Run `parse` on `cases()` mutants of `path`'s text; a panic fails with the mutant.
fn fuzz(path: &Path, parse: impl Fn(&str)) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut runner = TestRunner::new(Config {
        cases: cases(),
        failure_persistence: None,
        ..Config::default()
    });
    runner
        .run(&mutations(), |ops| {
            parse(&mutate(&text, &ops));
            Ok(())
        })
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    eprintln!(
        "{}: {} mutants parsed without a panic",
        path.display(),
        cases()
    );
}

fn nist_xml(name: &str) -> std::path::PathBuf {
    test_peers::nist(&format!("xml/kittingWorkstation/xmlInstanceFiles/{name}"))
}

#[test]
fn workstation_files() {
    for f in ["kittingInstancesInit1.xml", "kittingInstancesGoal2.xml"] {
        fuzz(&nist_xml(f), |t| {
            let _ = ontology::workstation::load_str("fuzz.xml", t);
        });
    }
}

#[test]
fn aprs_workstation_files() {
    fuzz(&test_peers::aprs("FanucWorkstationInstance.xml"), |t| {
        let _ = ontology::workstation::load_str("fuzz.xml", t);
    });
}

#[test]
fn soap_files() {
    fuzz(
        &test_peers::nist("xml/soap/xmlInstanceFiles/soapInstances.xml"),
        |t| {
            let _ = ontology::soap::load_str("fuzz.xml", t, None);
        },
    );
}

#[test]
fn skill_documents() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../ontology/skills");
    for f in [
        "robot-actions.xml",
        "predicates.xml",
        "isrs.xml",
        "constants.xml",
        "extra/inspect-part.xml",
    ] {
        fuzz(&dir.join(f), |t| {
            let _ = ontology::skill::parse_str("fuzz.xml", t);
        });
    }
}

#[test]
fn crcl_samples() {
    let dir = test_peers::crcl_dir();
    for f in ["commandMoveTo.xml", "commandSetTransSpeed1.xml"] {
        fuzz(&dir.join(f), |t| {
            let _ = crcl::decode_command_instance(t);
            let _ = crcl::decode_document(t);
        });
    }
    fuzz(&dir.join("programAll.xml"), |t| {
        let _ = crcl::decode_program(t);
    });
    fuzz(&dir.join("statusExample.xml"), |t| {
        let _ = crcl::decode_status(t);
    });
}

#[test]
fn pddl_domains_and_problems() {
    let dir = test_peers::nist("PDDLplans");
    let domain_text = std::fs::read_to_string(dir.join("domain-kitting.pddl")).expect("domain");
    let domain = planner::parse_domain("domain.pddl", &domain_text).expect("NIST's domain parses");
    fuzz(&dir.join("domain-kitting.pddl"), |t| {
        let _ = planner::parse_domain("fuzz.pddl", t);
    });
    fuzz(&dir.join("a2b1c1/problem-a2b1c1.pddl"), |t| {
        let _ = planner::parse_problem("fuzz.pddl", t, &domain);
    });
}
