//! A fresh clone with nothing beside it (no reference data of the workplace). The repository
//! is cloned into a temporary directory and the README's commands run from there (with the
//! binary built from the tree under test): the demo builds and verifies its kits, and the PDDL
//! walk-through reads only files the clone has.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use common::{KITFLEET, text};

/// `git clone` of the repository under test into `into`/kitfleet.
fn clone_into(into: &Path) -> PathBuf {
    let clone = into.join("kitfleet");
    let out = Command::new("git")
        .args(["clone", "--quiet", "--no-hardlinks"])
        .arg(test_peers::repo_root())
        .arg(&clone)
        .output()
        .expect("git runs");
    assert!(out.status.success(), "git clone: {}", text(&out));
    assert!(
        !into.join("shared").exists(),
        "nothing beside the clone by construction"
    );
    clone
}

/// `kitfleet ARGS...` run in `clone` as a new user would: its own router port and data
/// directory.
fn run_in(clone: &Path, home: &Path, args: &[&str]) -> Output {
    Command::new(KITFLEET)
        .args(args)
        .current_dir(clone)
        .env("KITFLEET_DATA", home)
        .env(
            wire::config::HOST_ROUTER_ENV,
            wire::config::loopback_endpoint(test_peers::free_port()),
        )
        .output()
        .expect("the kitfleet binary runs")
}

/// Every file the data README lists is in the clone.
fn every_listed_file_is_there(clone: &Path) {
    let nist = clone.join("data/nist");
    let readme = std::fs::read_to_string(nist.join("README.md")).expect("data/nist/README.md");
    let listed: Vec<&str> = readme
        .lines()
        .filter_map(|l| l.strip_prefix("| `"))
        .filter_map(|l| l.split('`').next())
        .filter(|f| f.contains('.'))
        .collect();
    assert!(listed.len() > 40, "the README lists the files: {listed:?}");
    for file in listed {
        assert!(
            nist.join(file).is_file(),
            "{file} is listed and in the clone"
        );
    }
}

#[test]
fn a_fresh_clone_runs_the_demo_and_the_readme_walkthrough() {
    let tmp = tempfile::tempdir().unwrap();
    let clone = clone_into(tmp.path());
    every_listed_file_is_there(&clone);
    let home = tmp.path().join("home");
    let data = tmp.path().join("demo");
    let demo = run_in(
        &clone,
        &home,
        &[
            "demo",
            "--cells",
            "2",
            "--kits",
            "3",
            "--time-scale",
            "instant",
            "--no-kill",
            "--data",
            data.to_str().unwrap(),
        ],
    );
    let stdout = String::from_utf8_lossy(&demo.stdout);
    assert!(demo.status.success(), "{}", text(&demo));
    assert!(
        stdout.contains("kits built and verified: 3"),
        "{}",
        text(&demo)
    );

    let out = |f: &str| tmp.path().join(f).display().to_string();
    let walk: [Vec<String>; 4] = [
        vec!["pddl".into(), "domain".into(), "-o".into(), out("d.pddl")],
        vec!["pddl".into(), "problem".into(), "-o".into(), out("p.pddl")],
        vec![
            "plan".into(),
            out("d.pddl"),
            out("p.pddl"),
            "-o".into(),
            out("plan.txt"),
        ],
        vec![
            "validate-plan".into(),
            out("d.pddl"),
            out("p.pddl"),
            out("plan.txt"),
        ],
    ];
    for args in walk {
        let refs: Vec<&str> = args.iter().map(String::as_str).collect();
        let o = run_in(&clone, &home, &refs);
        assert!(o.status.success(), "kitfleet {args:?}: {}", text(&o));
    }
    let nist = "data/nist/el-robotics-core/xml/kittingWorkstation/xmlInstanceFiles";
    let mut check = vec!["ontology".to_string(), "check".into()];
    for dir in ["ontology/skills", nist] {
        let mut files: Vec<String> = std::fs::read_dir(clone.join(dir))
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|x| x == "xml"))
            .map(|p| p.strip_prefix(&clone).unwrap().display().to_string())
            .collect();
        files.sort();
        check.extend(files);
    }
    let refs: Vec<&str> = check.iter().map(String::as_str).collect();
    let o = run_in(&clone, &home, &refs);
    assert!(o.status.success(), "ontology check: {}", text(&o));
    // The runs wrote nothing into the clone's data.
    let status = Command::new("git")
        .args(["status", "--porcelain", "--untracked-files=all"])
        .current_dir(&clone)
        .output()
        .unwrap();
    assert_eq!(
        String::from_utf8_lossy(&status.stdout),
        "",
        "the clone is as cloned"
    );
}
