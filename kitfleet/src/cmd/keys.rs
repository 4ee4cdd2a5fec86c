//! `kitfleet keys`: a fleet's CA, each identity's certificate and key, the signing keys, the
//! root-signed roster, and the routers' access-control policy generated from it.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use clap::{Args, Subcommand};
use trust::{Identity, KeysDir};

/// `kitfleet keys ...`.
#[derive(Subcommand)]
pub enum KeysCommand {
    /// Create a fleet's keys: its root and CA, a router, kb-store, the orchestrator,
    /// operator/admin, monitor/watch, and a cell and sim per `--cells` name.
    Init(InitArgs),
    /// Add an identity (or issue one again: new keys, the old ones no longer trusted for
    /// signing), and sign the new roster.
    Add(AddArgs),
    /// Remove an identity: off the roster and the policy, its key files deleted.
    Revoke(RevokeArgs),
    /// Print the routers' `access_control` section (JSON, for a zenohd config).
    Policy(DirArg),
    /// List the roster's identities.
    List(DirArg),
}

/// `keys init`.
#[derive(Args)]
pub struct InitArgs {
    /// The directory to create.
    pub dir: PathBuf,
    /// The fleet's name (keys and signatures are bound to it).
    #[arg(long, default_value = "default")]
    pub fleet: String,
    /// Cells to create, each with its sim (comma-separated ids).
    #[arg(long, value_delimiter = ',')]
    pub cells: Vec<String>,
    /// Names (or IP addresses) routers are reached at besides localhost and 127.0.0.1.
    #[arg(long = "host", value_name = "NAME")]
    pub hosts: Vec<String>,
}

/// `keys add`.
#[derive(Args)]
pub struct AddArgs {
    /// The fleet's keys directory.
    pub dir: PathBuf,
    /// A cell's agent and its sim.
    #[arg(long, group = "who")]
    pub cell: Option<String>,
    /// An operator (may push skills, ontology and orders; signs pushes).
    #[arg(long, group = "who")]
    pub operator: Option<String>,
    /// A read-only monitor.
    #[arg(long, group = "who")]
    pub monitor: Option<String>,
    /// A router (one per site).
    #[arg(long, group = "who")]
    pub router: Option<String>,
    /// Any identity by name, e.g. `kb-store` (rotates its keys).
    #[arg(long, group = "who")]
    pub identity: Option<String>,
    /// Names (or IP addresses) it is reached at besides localhost and 127.0.0.1.
    #[arg(long = "host", value_name = "NAME")]
    pub hosts: Vec<String>,
}

/// `keys revoke`.
#[derive(Args)]
pub struct RevokeArgs {
    /// The fleet's keys directory.
    pub dir: PathBuf,
    /// The identity, e.g. `operator/bob` or `cell/cell-4` (a cell's sim goes with it).
    pub identity: String,
}

/// A keys directory.
#[derive(Args)]
pub struct DirArg {
    /// The fleet's keys directory.
    pub dir: PathBuf,
}

/// Run a `keys` subcommand.
pub fn run(cmd: KeysCommand) -> anyhow::Result<ExitCode> {
    match cmd {
        KeysCommand::Init(a) => init(a),
        KeysCommand::Add(a) => add(a),
        KeysCommand::Revoke(a) => revoke(a),
        KeysCommand::Policy(a) => policy(a),
        KeysCommand::List(a) => list(a),
    }
}

/// The identities a fleet starts with.
pub fn initial_identities(cells: &[String]) -> Vec<Identity> {
    let mut ids = vec![
        Identity::Router("main".into()),
        Identity::KbStore,
        Identity::Orchestrator,
        Identity::Operator("admin".into()),
        Identity::Monitor("watch".into()),
    ];
    for c in cells {
        ids.push(Identity::Cell(c.clone()));
        ids.push(Identity::Sim(c.clone()));
    }
    ids
}

fn init(a: InitArgs) -> anyhow::Result<ExitCode> {
    let ids = initial_identities(&a.cells);
    KeysDir::init(&a.dir, &a.fleet, &ids, &a.hosts)?;
    println!(
        "fleet {} keys in {}: {} identities; keep {}/authority off the fleet's hosts",
        a.fleet,
        a.dir.display(),
        ids.len(),
        a.dir.display()
    );
    Ok(ExitCode::SUCCESS)
}

fn add(a: AddArgs) -> anyhow::Result<ExitCode> {
    let dir = KeysDir::new(&a.dir);
    let ids = match (a.cell, a.operator, a.monitor, a.router, a.identity) {
        (Some(c), ..) => vec![Identity::Cell(c.clone()), Identity::Sim(c)],
        (_, Some(n), ..) => vec![Identity::Operator(n)],
        (_, _, Some(n), ..) => vec![Identity::Monitor(n)],
        (_, _, _, Some(n), _) => vec![Identity::Router(n)],
        (.., Some(n)) => vec![n.parse().context("--identity")?],
        _ => anyhow::bail!(
            "say who: --cell ID, --operator NAME, --monitor NAME, --router NAME or --identity NAME"
        ),
    };
    for id in &ids {
        dir.add(id, &a.hosts)?;
        println!("added {id}");
    }
    println!("{}", restart_note());
    Ok(ExitCode::SUCCESS)
}

fn revoke(a: RevokeArgs) -> anyhow::Result<ExitCode> {
    let dir = KeysDir::new(&a.dir);
    let id: Identity = a.identity.parse()?;
    let mut ids = vec![id.clone()];
    if let Identity::Cell(c) = &id {
        ids.push(Identity::Sim(c.clone()));
    }
    let mut any = false;
    for id in &ids {
        if dir.revoke(id)? {
            println!("revoked {id}");
            any = true;
        }
    }
    if !any {
        anyhow::bail!("{id} is not on the roster of {}", a.dir.display());
    }
    println!("{}", restart_note());
    Ok(ExitCode::SUCCESS)
}

fn restart_note() -> &'static str {
    "kb-store reads the roster for every push; copy roster.json and roster.sig to the hosts, \
     and restart the routers so that their policy (kitfleet keys policy) follows"
}

fn policy(a: DirArg) -> anyhow::Result<ExitCode> {
    let roster = KeysDir::new(&a.dir).roster()?;
    let acl = trust::policy::access_control(&roster)?;
    println!("{}", serde_json::to_string_pretty(&acl)?);
    Ok(ExitCode::SUCCESS)
}

fn list(a: DirArg) -> anyhow::Result<ExitCode> {
    let roster = KeysDir::new(&a.dir).roster()?;
    println!("fleet {} roster v{}", roster.fleet, roster.version);
    for m in &roster.members {
        let signs = m.signing_key.as_deref().map_or(String::new(), |k| {
            format!("  signs with {}…", &k[..16.min(k.len())])
        });
        println!("  {}{signs}", m.identity);
    }
    for r in &roster.revoked {
        println!("  {r}  (revoked)");
    }
    Ok(ExitCode::SUCCESS)
}
