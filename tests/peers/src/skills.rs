//! The shipped skill files and pushes of them, as the skill tests send them.

use wire::msg;

/// The text of a shipped skill file (`ontology/skills/<rel>`).
pub fn shipped(rel: &str) -> String {
    let path = crate::repo_root().join("ontology/skills").join(rel);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("reading {}: {e}", path.display()))
}

/// A push of (file label, xml) pairs, from origin `test`.
pub fn push_of(files: &[(&str, String)]) -> msg::SkillPush {
    msg::SkillPush {
        sources: files
            .iter()
            .map(|(file, xml)| msg::SkillSource {
                file: file.to_string(),
                xml: xml.clone(),
            })
            .collect(),
        origin: "test".into(),
        ..Default::default()
    }
}

/// A push of one file.
pub fn push_one(file: &str, xml: String) -> msg::SkillPush {
    push_of(&[(file, xml)])
}
