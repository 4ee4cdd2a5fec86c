//! `kitfleet ontology push|list|show`: the fleet's workstation models and kit designs, as
//! kb-store holds them (`kb/ontology/push`, `kb/ontology/workstations/*`).

use super::security;
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use clap::Args;
use kb_client::KbClient;
use kb_store::ontology::check::MAX_FILE_BYTES;
use wire::msg;

use super::fleet_args::{FleetArgs, runtime};
use super::skill::{close, default_origin, short, utc};

/// Arguments of `kitfleet ontology push`.
#[derive(Args)]
pub struct PushArgs {
    /// NIST workstation files (2014 or 2017 format), each stored under its file stem; a file
    /// holding a finished kit is the goal of its kit design.
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    /// Bind this cell to the pushed workstation (non-goal) file (repeatable): the cell starts
    /// from it when `cell run` is given no `--workstation`.
    #[arg(long = "cell", value_name = "ID")]
    pub cells: Vec<String>,
    /// Who pushes, recorded with each version; default `$USER@$HOSTNAME`.
    #[arg(long)]
    pub origin: Option<String>,
    /// Which fleet and how to reach it.
    #[command(flatten)]
    pub fleet: FleetArgs,
}

/// Arguments of `kitfleet ontology list`.
#[derive(Args)]
pub struct ListArgs {
    /// Which fleet and how to reach it.
    #[command(flatten)]
    pub fleet: FleetArgs,
}

/// Arguments of `kitfleet ontology show`.
#[derive(Args)]
pub struct ShowArgs {
    /// The document's name (the pushed file's stem).
    pub name: String,
    /// A version other than the current one.
    #[arg(long)]
    pub version: Option<u64>,
    /// Which fleet and how to reach it.
    #[command(flatten)]
    pub fleet: FleetArgs,
}

/// A file's text, refused before it is read when it is larger than kb-store takes.
fn read_source(file: &PathBuf) -> anyhow::Result<msg::OntologySource> {
    let len = std::fs::metadata(file)
        .with_context(|| format!("reading {}", file.display()))?
        .len();
    if len > MAX_FILE_BYTES as u64 {
        anyhow::bail!(
            "{}: {len} bytes; a pushed workstation file may be at most {} MiB",
            file.display(),
            MAX_FILE_BYTES / (1024 * 1024)
        );
    }
    let xml =
        std::fs::read_to_string(file).with_context(|| format!("reading {}", file.display()))?;
    Ok(msg::OntologySource {
        file: file.display().to_string(),
        xml,
    })
}

fn kind_name(doc: &msg::OntologyDocument) -> &'static str {
    match doc.kind() {
        msg::OntologyKind::Goal => "goal",
        _ => "workstation",
    }
}

/// What a document is for: the designs it defines, or the cells bound to it.
fn role(doc: &msg::OntologyDocument) -> String {
    match doc.kind() {
        msg::OntologyKind::Goal => format!("designs {}", doc.designs.join(",")),
        _ if doc.cells.is_empty() => "no cell".to_string(),
        _ => format!("cells {}", doc.cells.join(",")),
    }
}

/// `ontology push`.
pub fn push(args: PushArgs) -> anyhow::Result<ExitCode> {
    runtime()?.block_on(async move {
        let sources = args
            .files
            .iter()
            .map(read_source)
            .collect::<anyhow::Result<Vec<_>>>()?;
        let mut push = msg::OntologyPush {
            sources,
            origin: args.origin.clone().unwrap_or_else(default_origin),
            cells: args.cells.clone(),
            ..Default::default()
        };
        let security = args.fleet.security(security::operator())?;
        if let Some(seal) = security.seal()? {
            seal.ontology_push(&mut push);
        }
        let (keys, session) = args
            .fleet
            .open_as(wire::HostRole::Client, &security)
            .await?;
        let reply = KbClient::new(session.clone(), keys)
            .push_ontology(&push)
            .await;
        close(session).await?;
        match reply?.outcome {
            Some(msg::ontology_push_reply::Outcome::Accepted(a)) => {
                for (d, note) in a
                    .stored
                    .iter()
                    .map(|d| (d, ""))
                    .chain(a.unchanged.iter().map(|d| (d, " (unchanged)")))
                {
                    println!(
                        "accepted: {} v{} {} {}: {}{note}",
                        d.name,
                        d.version,
                        short(&d.content_hash),
                        kind_name(d),
                        role(d)
                    );
                }
                Ok(ExitCode::SUCCESS)
            }
            Some(msg::ontology_push_reply::Outcome::Rejected(r)) => {
                eprintln!("rejected: nothing stored, the previous versions stay live");
                for line in kb_store::ontology::apply::error_lines(&r.errors) {
                    eprintln!("{line}");
                }
                Ok(ExitCode::FAILURE)
            }
            None => anyhow::bail!("kb-store sent an empty ontology push reply"),
        }
    })
}

/// `ontology list`.
pub fn list(args: ListArgs) -> anyhow::Result<ExitCode> {
    runtime()?.block_on(async move {
        let (keys, session) = args.fleet.open(security::operator()).await?;
        let docs = KbClient::new(session.clone(), keys).ontology_list().await;
        close(session).await?;
        let docs = docs?;
        if docs.is_empty() {
            eprintln!("no workstations: push some with `kitfleet ontology push FILE...`");
            return Ok(ExitCode::SUCCESS);
        }
        println!(
            "{:<28} {:>7}  {:<11}  {:<12}  {:<19}  {:<32}  ORIGIN",
            "NAME", "VERSION", "KIND", "HASH", "PUSHED (UTC)", "DESIGNS / CELLS"
        );
        for d in &docs {
            println!(
                "{:<28} {:>7}  {:<11}  {:<12}  {:<19}  {:<32}  {}",
                d.name,
                d.version,
                kind_name(d),
                short(&d.content_hash),
                utc(d.pushed_at_ms),
                role(d),
                d.origin
            );
        }
        Ok(ExitCode::SUCCESS)
    })
}

/// `ontology show`.
pub fn show(args: ShowArgs) -> anyhow::Result<ExitCode> {
    runtime()?.block_on(async move {
        let (keys, session) = args.fleet.open(security::operator()).await?;
        let found = KbClient::new(session.clone(), keys)
            .ontology_show(&args.name, args.version)
            .await;
        close(session).await?;
        let Some(d) = found? else {
            let which = args
                .version
                .map_or("any version".into(), |v| format!("version {v}"));
            eprintln!("no workstation {} ({which}) in kb-store", args.name);
            return Ok(ExitCode::FAILURE);
        };
        eprintln!(
            "{} v{} {} {} ({}) pushed {} by {}",
            d.name,
            d.version,
            short(&d.content_hash),
            kind_name(&d),
            role(&d),
            utc(d.pushed_at_ms),
            d.origin
        );
        print!("{}", d.xml);
        Ok(ExitCode::SUCCESS)
    })
}
