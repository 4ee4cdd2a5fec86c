//! NIST's files that the binary's defaults read, embedded, so that `kitfleet demo` and
//! `kitfleet pddl` work from a clone or an installed binary with nothing beside it.
//!
//! The loaders take paths (SOAP finds its schema relative to the instance file), so the files
//! are written out once, in the same folders as in `data/nist/`, under the data directory.

use std::path::{Path, PathBuf};

use anyhow::Context;

/// (path under `data/nist/el-robotics-core/`, contents) of every embedded file.
const FILES: [(&str, &str); 6] = [
    (
        "xml/kittingWorkstation/xmlInstanceFiles/kittingInstancesInit1.xml",
        include_str!(
            "../../data/nist/el-robotics-core/xml/kittingWorkstation/xmlInstanceFiles/kittingInstancesInit1.xml"
        ),
    ),
    (
        "xml/kittingWorkstation/xmlInstanceFiles/kittingInstancesGoal1.xml",
        include_str!(
            "../../data/nist/el-robotics-core/xml/kittingWorkstation/xmlInstanceFiles/kittingInstancesGoal1.xml"
        ),
    ),
    (
        "xml/kittingWorkstation/xmlSchemas/kittingWorkstation.xsd",
        include_str!(
            "../../data/nist/el-robotics-core/xml/kittingWorkstation/xmlSchemas/kittingWorkstation.xsd"
        ),
    ),
    (
        "xml/soap/xmlInstanceFiles/soapInstances.xml",
        include_str!(
            "../../data/nist/el-robotics-core/xml/soap/xmlInstanceFiles/soapInstances.xml"
        ),
    ),
    (
        "xml/soap/xmlSchemas/soap.xsd",
        include_str!("../../data/nist/el-robotics-core/xml/soap/xmlSchemas/soap.xsd"),
    ),
    (
        "xml/soap/xmlSchemas/kittingWorkstation.xsd",
        include_str!("../../data/nist/el-robotics-core/xml/soap/xmlSchemas/kittingWorkstation.xsd"),
    ),
];

/// Where NIST's init workstation lies under an el-robotics-core folder.
pub const INIT1: &str = "xml/kittingWorkstation/xmlInstanceFiles/kittingInstancesInit1.xml";
/// Where NIST's goal workstation (kit_design_a2b1c1) lies under an el-robotics-core folder.
pub const GOAL1: &str = "xml/kittingWorkstation/xmlInstanceFiles/kittingInstancesGoal1.xml";
/// Where NIST's SOAP ontology lies under an el-robotics-core folder.
pub const SOAP: &str = "xml/soap/xmlInstanceFiles/soapInstances.xml";

/// Write the embedded files under `dir` (an el-robotics-core folder), leaving a file that
/// already holds the same text alone; returns `dir`.
pub fn write_to(dir: &Path) -> anyhow::Result<PathBuf> {
    for (rel, text) in FILES {
        let path = dir.join(rel);
        if std::fs::read_to_string(&path).is_ok_and(|old| old == text) {
            continue;
        }
        let parent = path.parent().expect("every embedded path has a folder");
        std::fs::create_dir_all(parent)
            .with_context(|| format!("creating {}", parent.display()))?;
        std::fs::write(&path, text).with_context(|| format!("writing {}", path.display()))?;
    }
    Ok(dir.to_path_buf())
}

/// The init and goal workstations, written with the other files under `dir`: what
/// `kitfleet bench faults` runs on ([`kitfleet_bench::NistWorkstations`]).
pub fn workstations(dir: &Path) -> anyhow::Result<(PathBuf, PathBuf)> {
    let root = write_to(dir)?;
    Ok((root.join(INIT1), root.join(GOAL1)))
}

/// The embedded files, written out under the user's data directory (see [`crate::data_home`]).
pub fn default_dir() -> anyhow::Result<PathBuf> {
    write_to(&crate::data_home::dir()?.join("nist/el-robotics-core"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn written_files_load_as_nist_workstations_and_soap() {
        let dir = tempfile::tempdir().unwrap();
        let root = write_to(dir.path()).unwrap();
        ontology::workstation::load_file(&root.join(INIT1)).unwrap();
        let goal = ontology::workstation::load_file(&root.join(GOAL1)).unwrap();
        assert!(goal.kit_designs.contains_key("kit_design_a2b1c1"));
        ontology::soap::load_file(&root.join(SOAP)).unwrap();
        // A second write over the same files changes nothing and succeeds.
        write_to(dir.path()).unwrap();
    }
}
