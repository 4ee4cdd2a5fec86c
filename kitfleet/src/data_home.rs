//! Where kitfleet keeps files a user did not name: a cell's world model, the NIST files the
//! defaults use. Never beside an input file, which may be read-only or shared.

use std::path::PathBuf;

use anyhow::Context;

/// `$KITFLEET_DATA`, else `$XDG_DATA_HOME/kitfleet`, else `~/.local/share/kitfleet`, created
/// if missing.
pub fn dir() -> anyhow::Result<PathBuf> {
    let env = |name| {
        std::env::var_os(name)
            .filter(|v| !v.is_empty())
            .map(PathBuf::from)
    };
    let dir = env("KITFLEET_DATA")
        .or_else(|| env("XDG_DATA_HOME").map(|d| d.join("kitfleet")))
        .or_else(|| env("HOME").map(|h| h.join(".local/share/kitfleet")))
        .context("no data directory: set KITFLEET_DATA (or XDG_DATA_HOME or HOME)")?;
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    Ok(dir)
}
