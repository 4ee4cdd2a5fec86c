//! `kitfleet skill push|list|show`: operators' view of the fleet's skills.

use super::security;
use std::collections::{BTreeMap, BTreeSet};
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::{Duration, Instant};

use anyhow::Context;
use clap::{Args, Subcommand};
use kb_client::KbClient;
use wire::{FleetKey, FleetKeys, msg};
use zenoh::Session;

use super::fleet_args::{FleetArgs, runtime};

/// Skill commands.
#[derive(Subcommand)]
pub enum SkillCommand {
    /// Push skill documents; report the validation errors, or the new versions and which
    /// alive cells applied them.
    Push(PushArgs),
    /// List the current version of every skill.
    List(ListArgs),
    /// Print one skill document (the current version, or `--version N`).
    Show(ShowArgs),
}

/// Arguments of `kitfleet skill push`.
#[derive(Args)]
pub struct PushArgs {
    /// Skill document files, validated and accepted together or not at all.
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    /// Seconds to wait for alive cells to acknowledge the new versions (0: do not wait).
    #[arg(long, value_name = "SECS", default_value_t = 10)]
    pub wait: u64,
    /// Who pushes, recorded with each version; default `$USER@$HOSTNAME`.
    #[arg(long)]
    pub origin: Option<String>,
    /// Which fleet and how to reach it.
    #[command(flatten)]
    pub fleet: FleetArgs,
}

/// Arguments of `kitfleet skill list`.
#[derive(Args)]
pub struct ListArgs {
    /// Which fleet and how to reach it.
    #[command(flatten)]
    pub fleet: FleetArgs,
}

/// Arguments of `kitfleet skill show`.
#[derive(Args)]
pub struct ShowArgs {
    /// The skill document's name.
    pub name: String,
    /// A version other than the current one.
    #[arg(long)]
    pub version: Option<u64>,
    /// Which fleet and how to reach it.
    #[command(flatten)]
    pub fleet: FleetArgs,
}

/// Run a `skill` subcommand.
pub fn run(cmd: SkillCommand) -> anyhow::Result<ExitCode> {
    let rt = runtime()?;
    match cmd {
        SkillCommand::Push(a) => rt.block_on(push(a)),
        SkillCommand::List(a) => rt.block_on(list(a)),
        SkillCommand::Show(a) => rt.block_on(show(a)),
    }
}

pub(super) async fn close(session: Session) -> anyhow::Result<()> {
    session
        .close()
        .await
        .map_err(|e| anyhow::anyhow!("closing the Zenoh session: {e}"))
}

/// `$USER@$HOSTNAME`, who a push is recorded as from unless told.
pub(super) fn default_origin() -> String {
    let user = std::env::var("USER").unwrap_or_else(|_| "someone".into());
    let host = std::env::var("HOSTNAME")
        .ok()
        .or_else(|| std::fs::read_to_string("/etc/hostname").ok())
        .map(|h| h.trim().to_string())
        .unwrap_or_else(|| "somewhere".into());
    format!("{user}@{host}")
}

pub(super) fn short(hash: &str) -> &str {
    &hash[..hash.len().min(12)]
}

async fn push(args: PushArgs) -> anyhow::Result<ExitCode> {
    let mut sources = Vec::new();
    for file in &args.files {
        let xml =
            std::fs::read_to_string(file).with_context(|| format!("reading {}", file.display()))?;
        sources.push(msg::SkillSource {
            file: file.display().to_string(),
            xml,
        });
    }
    let security = args.fleet.security(security::operator())?;
    let seal = security.seal()?;
    let (keys, session) = args
        .fleet
        .open_as(wire::HostRole::Client, &security)
        .await?;
    // Subscribe before pushing, so that no acknowledgement can slip past.
    let acks = session
        .declare_subscriber(keys.cells_acks())
        .await
        .map_err(|e| anyhow::anyhow!("subscribing to {}: {e}", keys.cells_acks()))?;
    let client = KbClient::new(session.clone(), keys.clone());
    let before: BTreeMap<String, u64> = client
        .list()
        .await?
        .into_iter()
        .map(|d| (d.name, d.version))
        .collect();
    let origin = args.origin.clone().unwrap_or_else(default_origin);
    let reply = push_sources(&client, sources, origin, seal.as_ref()).await?;
    let skills = match reply.outcome {
        Some(msg::skill_push_reply::Outcome::Accepted(a)) => a.skills,
        Some(msg::skill_push_reply::Outcome::Rejected(r)) => {
            eprintln!("rejected: nothing changed, the previous versions stay live");
            for e in &r.errors {
                eprintln!("{}:{}:{}: {}", e.file, e.line, e.column, e.message);
            }
            close(session).await?;
            return Ok(ExitCode::FAILURE);
        }
        None => anyhow::bail!("kb-store sent an empty push reply"),
    };
    let mut fresh = BTreeMap::new();
    for s in &skills {
        let new = before.get(&s.name).is_none_or(|v| s.version > *v);
        let note = if new { "" } else { " (unchanged)" };
        println!(
            "accepted: {} v{} {}{note}",
            s.name,
            s.version,
            short(&s.content_hash)
        );
        if new {
            fresh.insert(s.name.clone(), s.version);
        }
    }
    let code = if fresh.is_empty() || args.wait == 0 {
        ExitCode::SUCCESS
    } else {
        let wait = Duration::from_secs(args.wait);
        await_rollout(&session, &keys, &acks, &fresh, wait).await?
    };
    close(session).await?;
    Ok(code)
}

/// Push `sources` to kb-store as one change, recorded as from `origin` and sealed by the
/// operator's `seal` on a secured fleet: `skill push` and the web console's operator both
/// push through here, so that what kb-store checks is the same.
pub async fn push_sources(
    client: &KbClient,
    sources: Vec<msg::SkillSource>,
    origin: String,
    seal: Option<&trust::Seal>,
) -> Result<msg::SkillPushReply, kb_client::ClientError> {
    let mut push = msg::SkillPush {
        sources,
        origin,
        ..Default::default()
    };
    if let Some(seal) = seal {
        seal.skill_push(&mut push);
    }
    client.push(&push).await
}

/// The cells whose liveliness token is up now.
async fn alive_cells(session: &Session, keys: &FleetKeys) -> anyhow::Result<BTreeSet<String>> {
    let replies = session
        .liveliness()
        .get(keys.alive_cells())
        .timeout(Duration::from_secs(2))
        .await
        .map_err(|e| anyhow::anyhow!("liveliness query {}: {e}", keys.alive_cells()))?;
    let mut cells = BTreeSet::new();
    while let Ok(reply) = replies.recv_async().await {
        if let Ok(sample) = reply.result()
            && let Ok(FleetKey::AliveCell(c)) = keys.parse(sample.key_expr().as_str())
        {
            cells.insert(c);
        }
    }
    Ok(cells)
}

/// Wait until every alive cell has acknowledged every fresh version, and report per cell.
async fn await_rollout(
    session: &Session,
    keys: &FleetKeys,
    acks: &zenoh::pubsub::Subscriber<zenoh::handlers::FifoChannelHandler<zenoh::sample::Sample>>,
    fresh: &BTreeMap<String, u64>,
    wait: Duration,
) -> anyhow::Result<ExitCode> {
    let cells = alive_cells(session, keys).await?;
    if cells.is_empty() {
        println!("no cell is alive: nobody to apply it now (cells get it when they join)");
        return Ok(ExitCode::SUCCESS);
    }
    println!(
        "waiting up to {} s for {} alive cell(s)",
        wait.as_secs(),
        cells.len()
    );
    let started = Instant::now();
    let mut pending: BTreeMap<String, BTreeMap<String, u64>> =
        cells.iter().map(|c| (c.clone(), fresh.clone())).collect();
    while pending.values().any(|p| !p.is_empty()) {
        let left = wait.saturating_sub(started.elapsed());
        let Ok(Ok(sample)) = tokio::time::timeout(left, acks.recv_async()).await else {
            break;
        };
        let Ok(ack) = msg::decode_payload::<msg::SkillApplied>(sample.payload()) else {
            continue;
        };
        // An ack counts for the cell whose key it came on (only that cell may put there, by
        // the fleet's policy), and only if it names that cell.
        let Ok(FleetKey::CellAcks(from)) = keys.parse(sample.key_expr().as_str()) else {
            continue;
        };
        if from != ack.cell {
            tracing::warn!(key = %sample.key_expr(), claimed = %ack.cell, "ignoring an ack naming another cell");
            continue;
        }
        let Some(todo) = pending.get_mut(&ack.cell) else {
            continue;
        };
        if todo.get(&ack.skill).is_some_and(|v| ack.version >= *v) {
            todo.remove(&ack.skill);
            println!(
                "{}: applied {} v{} after {} ms",
                ack.cell,
                ack.skill,
                ack.version,
                started.elapsed().as_millis()
            );
        }
    }
    let mut complete = true;
    for (cell, todo) in &pending {
        if !todo.is_empty() {
            complete = false;
            let missing: Vec<String> = todo.iter().map(|(n, v)| format!("{n} v{v}")).collect();
            println!(
                "{cell}: NOT applied within {} s: {}",
                wait.as_secs(),
                missing.join(", ")
            );
        }
    }
    Ok(if complete {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(2)
    })
}

/// `YYYY-MM-DD HH:MM:SS` UTC of Unix milliseconds (civil-from-days, Howard Hinnant's).
pub(super) fn utc(ms: i64) -> String {
    let secs = ms.div_euclid(1000);
    let (days, rem) = (secs.div_euclid(86_400), secs.rem_euclid(86_400));
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!(
        "{year:04}-{month:02}-{day:02} {:02}:{:02}:{:02}",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60
    )
}

async fn list(args: ListArgs) -> anyhow::Result<ExitCode> {
    let (keys, session) = args.fleet.open(security::operator()).await?;
    let docs = KbClient::new(session.clone(), keys).list().await?;
    if docs.is_empty() {
        eprintln!("no skills: is `kitfleet kb serve` running and reachable?");
    } else {
        println!(
            "{:<20} {:>7}  {:<12}  {:<19}  ORIGIN",
            "NAME", "VERSION", "HASH", "PUSHED (UTC)"
        );
    }
    for d in &docs {
        println!(
            "{:<20} {:>7}  {:<12}  {:<19}  {}",
            d.name,
            d.version,
            short(&d.content_hash),
            utc(d.pushed_at_ms),
            d.origin
        );
    }
    close(session).await?;
    Ok(if docs.is_empty() {
        ExitCode::FAILURE
    } else {
        ExitCode::SUCCESS
    })
}

async fn show(args: ShowArgs) -> anyhow::Result<ExitCode> {
    let (keys, session) = args.fleet.open(security::operator()).await?;
    let client = KbClient::new(session.clone(), keys);
    let found = client.show(&args.name, args.version).await?;
    let code = match found {
        Some(d) => {
            eprintln!(
                "{} v{} {} pushed {} by {}",
                d.name,
                d.version,
                short(&d.content_hash),
                utc(d.pushed_at_ms),
                d.origin
            );
            print!("{}", d.xml);
            ExitCode::SUCCESS
        }
        None => {
            let which = args
                .version
                .map_or("any version".into(), |v| format!("version {v}"));
            eprintln!(
                "no skill {} ({which}) in the fleet's knowledge base",
                args.name
            );
            ExitCode::FAILURE
        }
    };
    close(session).await?;
    Ok(code)
}

#[cfg(test)]
mod tests {
    #[test]
    fn utc_formats_unix_milliseconds() {
        assert_eq!(super::utc(0), "1970-01-01 00:00:00");
        assert_eq!(super::utc(1_700_000_000_123), "2023-11-14 22:13:20");
    }
}
