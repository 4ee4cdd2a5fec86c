//! `kitfleet demo`: a whole fleet in one process on embedded defaults.

use clap::Args;
use std::process::ExitCode;

/// `kitfleet demo`.
#[derive(Args)]
pub struct DemoArgs {}

/// Run the demo.
pub fn run(_args: DemoArgs) -> anyhow::Result<ExitCode> {
    anyhow::bail!("demo: not yet")
}
