//! A cell's apply of a pushed skill document as criterion micro-benchmarks, on the shipped
//! skills with inspect-part pushed: the vouched merge a cell's feed does when kb-store vouched
//! for the set, the full rebuild of a set nobody vouched for, and a joining cell's cold build.
//! `cargo bench -p kitfleet-bench --bench skill_apply`

use std::sync::Arc;

use criterion::{Criterion, criterion_group, criterion_main};
use kb_client::VersionedSet;
use kb_client::skillset::{ParsedDocs, content_hash};
use ontology::skill::{self, SkillSet};
use wire::msg;

/// The shipped documents and inspect-part, as kb-store serves them after the push.
fn served() -> Vec<Arc<msg::SkillDocument>> {
    let dir = skill::shipped_dir();
    let mut paths: Vec<_> = std::fs::read_dir(&dir)
        .expect("the shipped skills are readable")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "xml"))
        .collect();
    paths.sort();
    paths.push(dir.join("extra/inspect-part.xml"));
    paths
        .iter()
        .map(|path| {
            let xml = std::fs::read_to_string(path).expect("a shipped skill is readable");
            let name = skill::parse_str(&path.display().to_string(), &xml)
                .expect("a shipped skill parses")
                .name;
            Arc::new(msg::SkillDocument {
                name,
                version: 1,
                content_hash: content_hash(&xml),
                xml,
                ..Default::default()
            })
        })
        .collect()
}

fn apply(c: &mut Criterion) {
    let docs = served();
    let pushed = docs
        .iter()
        .position(|d| d.name == "inspect-part")
        .expect("inspect-part is served");
    let parse = |d: &msg::SkillDocument| skill::parse_str(&d.name, &d.xml).expect("it parses");
    let parsed: Vec<Arc<skill::SkillDocument>> = docs.iter().map(|d| Arc::new(parse(d))).collect();
    let running = SkillSet::from_shared(parsed.clone()).expect("the served set validates");

    // What a cell's feed does on a push kb-store vouched for: parse the changed document,
    // merge it with the others without the checks kb-store made.
    c.bench_function("apply/vouched", |b| {
        b.iter(|| {
            let mut next = parsed.clone();
            next[pushed] = Arc::new(parse(&docs[pushed]));
            SkillSet::from_validated_like(&running, next).expect("the set merges")
        })
    });

    // The same push on a set nobody vouched for: the changed document parsed again (a new
    // version each time), the set validated in full.
    let mut feed = ParsedDocs::default();
    feed.build(docs.iter().cloned())
        .expect("the served set builds");
    let mut version = 1;
    c.bench_function("apply/full", |b| {
        b.iter(|| {
            version += 1;
            let next = docs.iter().cloned().map(|mut d| {
                if d.name == "inspect-part" {
                    Arc::make_mut(&mut d).version = version;
                }
                d
            });
            feed.build(next).expect("the served set builds")
        })
    });

    // A joining cell: every document parsed, the set validated.
    c.bench_function("apply/cold", |b| {
        b.iter(|| VersionedSet::build(docs.iter().cloned()).expect("the served set builds"))
    });
}

criterion_group!(benches, apply);
criterion_main!(benches);
