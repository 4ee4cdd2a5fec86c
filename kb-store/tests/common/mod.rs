//! Shared set-up of the kb-store tests: Zenoh peers on loopback, a kb-store on a store URL,
//! skill files to push.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use kb_store::{KbServer, ServeOptions, Store};
#[allow(unused_imports)] // each test binary uses some of them
pub use test_peers::bus::{connector, listener};
#[allow(unused_imports)] // each test binary uses some of them
pub use test_peers::skills::{push_of, shipped};
#[allow(unused_imports)] // each test binary uses some of them
pub use test_peers::wait::{WAIT, within};
use wire::{FleetKeys, msg};
use zenoh::Session;

/// The fleet's keys; each test uses its own fleet name besides its own ports.
pub fn keys(fleet: &str) -> FleetKeys {
    FleetKeys::new(fleet).unwrap()
}

/// A kb-store on `url` over `session`, with NIST's Init1 and Goal1 registered.
pub async fn start_kb(session: &Session, keys: &FleetKeys, url: &str) -> KbServer {
    let store = Store::open(url).await.unwrap();
    kb_store::server::register_dir(&store, &workstations_dir())
        .await
        .unwrap();
    serve_store(session, keys, store).await
}

/// A kb-store on `url` over `session`, its ontology as the store holds it.
pub async fn serve(session: &Session, keys: &FleetKeys, url: &str) -> KbServer {
    serve_store(session, keys, Store::open(url).await.unwrap()).await
}

async fn serve_store(session: &Session, keys: &FleetKeys, store: Store) -> KbServer {
    KbServer::start(
        session.clone(),
        keys.clone(),
        store,
        ServeOptions::default(),
    )
    .await
    .unwrap()
}

/// A directory holding NIST's Init1 and Goal1 workstations (the whole NIST folder has files
/// of other stations too; two keep start-up short).
pub fn workstations_dir() -> PathBuf {
    static DIR: std::sync::OnceLock<tempfile::TempDir> = std::sync::OnceLock::new();
    let dir = DIR.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        for f in ["kittingInstancesInit1.xml", "kittingInstancesGoal1.xml"] {
            std::fs::copy(nist_ws(f), dir.path().join(f)).unwrap();
        }
        dir
    });
    dir.path().to_path_buf()
}

/// A NIST workstation file.
pub fn nist_ws(file: &str) -> PathBuf {
    test_peers::nist("xml/kittingWorkstation/xmlInstanceFiles").join(file)
}

/// `constants.xml` with one more constant: a valid change, so version 2.
pub fn constants_v2() -> String {
    shipped("constants.xml").replace(
        "</SkillDocument>",
        "  <SystemConstant name=\"SPARE\" valueType=\"Integer\" value=\"0\" description=\"a test constant\"/>\n</SkillDocument>",
    )
}

/// `inspect-part.xml` whose place-part requires a predicate nobody defines, and the 1-based
/// line of that reference.
pub fn inspect_part_broken() -> (String, u32) {
    let xml = shipped("extra/inspect-part.xml").replace(
        "<Precondition predicate=\"part-is-inspected\">",
        "<Precondition predicate=\"part-is-frobbed\">",
    );
    let line = xml
        .lines()
        .position(|l| l.contains("part-is-frobbed"))
        .unwrap();
    (xml, u32::try_from(line + 1).unwrap())
}

/// The accepted documents of a push reply, or a panic with the errors.
pub fn accepted(reply: &msg::SkillPushReply) -> &[msg::SkillDocument] {
    match &reply.outcome {
        Some(msg::skill_push_reply::Outcome::Accepted(a)) => &a.skills,
        other => panic!("push not accepted: {other:?}"),
    }
}

/// The errors of a push reply, or a panic if it was accepted.
pub fn rejected(reply: &msg::SkillPushReply) -> &[msg::ValidationError] {
    match &reply.outcome {
        Some(msg::skill_push_reply::Outcome::Rejected(r)) => &r.errors,
        other => panic!("push not rejected: {other:?}"),
    }
}

/// A SQLite URL in `dir`.
pub fn sqlite_url(dir: &Path) -> String {
    format!("sqlite://{}", dir.join("kb.db").display())
}
