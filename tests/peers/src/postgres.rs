//! A real PostgreSQL server per test, on a free loopback port, gone when the guard drops.
//!
//! Debian's `postgresql` package provides the binaries under `/usr/lib/postgresql/<version>/bin/`.
//! The server refuses to run as root, so when the tests run as root every server command runs
//! as the `postgres` user through `runuser`; otherwise it runs as the current user.

use std::os::unix::fs::MetadataExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::atomic::{AtomicU32, Ordering};

const INSTALL: &str = "apt-get install postgresql";

/// How many times a server start is retried when another process took the free port first.
const PORT_ATTEMPTS: u32 = 5;

/// A running PostgreSQL server; stopped (`pg_ctl stop -m immediate`) and deleted on drop.
pub struct PgServer {
    dir: PathBuf,
    port: u16,
}

impl PgServer {
    /// Start a fresh server, panicking with the reason (and the server log) if it cannot.
    pub fn start() -> PgServer {
        PgServer::try_start().unwrap_or_else(|e| panic!("{e}"))
    }

    /// Start a fresh server: `initdb` into a new temp dir, then `pg_ctl start` on a free port.
    pub fn try_start() -> Result<PgServer, String> {
        let dir = make_dir()?;
        let mut server = PgServer { dir, port: 0 };
        server.initdb()?;
        for _ in 0..PORT_ATTEMPTS {
            server.port = crate::free_port();
            match server.pg_ctl_start() {
                Ok(()) => return Ok(server),
                Err(e) if e.contains("Address already in use") => continue,
                Err(e) => return Err(e),
            }
        }
        Err(format!(
            "PostgreSQL found no free port in {PORT_ATTEMPTS} attempts"
        ))
    }

    /// `postgres://postgres@127.0.0.1:PORT/postgres` (trust authentication, no password).
    pub fn url(&self) -> String {
        format!("postgres://postgres@127.0.0.1:{}/postgres", self.port)
    }

    /// The TCP port it listens on (127.0.0.1 only).
    pub fn port(&self) -> u16 {
        self.port
    }

    /// The data directory.
    pub fn data_dir(&self) -> PathBuf {
        self.dir.join("data")
    }

    fn log_file(&self) -> PathBuf {
        self.dir.join("server.log")
    }

    fn initdb(&self) -> Result<(), String> {
        let mut cmd = server_command("initdb")?;
        cmd.arg("-D")
            .arg(self.data_dir())
            .args(["-U", "postgres", "--auth=trust", "-E", "UTF8", "--locale=C"])
            // Tests never need the cluster to survive a crash.
            .arg("--no-sync");
        run(cmd, "initdb")
    }

    fn pg_ctl_start(&self) -> Result<(), String> {
        let options = format!(
            "-c listen_addresses=127.0.0.1 -p {} -k {} -c fsync=off",
            self.port,
            self.dir.display()
        );
        let mut cmd = server_command("pg_ctl")?;
        cmd.arg("-D")
            .arg(self.data_dir())
            .arg("-l")
            .arg(self.log_file())
            .args(["-o", &options, "-w", "start"]);
        run(cmd, "pg_ctl start").map_err(|e| {
            let log = std::fs::read_to_string(self.log_file()).unwrap_or_default();
            format!("{e}\nserver log:\n{log}")
        })
    }
}

impl Drop for PgServer {
    fn drop(&mut self) {
        if let Ok(mut cmd) = server_command("pg_ctl") {
            cmd.arg("-D")
                .arg(self.data_dir())
                .args(["stop", "-m", "immediate", "-w"]);
            // Best effort: a server that never started has nothing to stop.
            let _ = cmd.output();
        }
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

/// The highest installed PostgreSQL's `bin/` directory.
pub fn pg_bin_dir() -> Result<PathBuf, String> {
    let root = Path::new("/usr/lib/postgresql");
    let entries = std::fs::read_dir(root).map_err(|e| {
        format!(
            "{} not readable ({e}); install with: {INSTALL}",
            root.display()
        )
    })?;
    entries
        .filter_map(|e| e.ok())
        .filter_map(|e| {
            let version: u32 = e.file_name().to_str()?.parse().ok()?;
            let bin = e.path().join("bin");
            bin.join("pg_ctl").exists().then_some((version, bin))
        })
        .max()
        .map(|(_, bin)| bin)
        .ok_or_else(|| {
            format!(
                "no PostgreSQL under {}; install with: {INSTALL}",
                root.display()
            )
        })
}

fn running_as_root() -> bool {
    // /proc/self belongs to the process's effective user.
    std::fs::metadata("/proc/self")
        .map(|m| m.uid() == 0)
        .unwrap_or(false)
}

/// A command for a server binary, run as `postgres` when we are root.
fn server_command(binary: &str) -> Result<Command, String> {
    let path = pg_bin_dir()?.join(binary);
    if running_as_root() {
        let mut cmd = Command::new("runuser");
        cmd.args(["-u", "postgres", "--"]).arg(path);
        Ok(cmd)
    } else {
        Ok(Command::new(path))
    }
}

/// A new empty directory under the temp dir, owned by the user the server runs as.
fn make_dir() -> Result<PathBuf, String> {
    static NEXT: AtomicU32 = AtomicU32::new(0);
    let n = NEXT.fetch_add(1, Ordering::Relaxed);
    let dir = std::env::temp_dir().join(format!("kitfleet-pg-{}-{n}", std::process::id()));
    // A leftover from a crashed run with the same pid would hold a stale cluster.
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir(&dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    if running_as_root() {
        let mut chown = Command::new("chown");
        chown.arg("postgres:postgres").arg(&dir);
        run(chown, "chown postgres")?;
    }
    Ok(dir)
}

fn run(mut cmd: Command, what: &str) -> Result<(), String> {
    let out: Output = cmd
        .output()
        .map_err(|e| format!("cannot run {what} ({cmd:?}): {e}; install with: {INSTALL}"))?;
    if out.status.success() {
        Ok(())
    } else {
        Err(format!(
            "{what} failed ({}):\n{}{}",
            out.status,
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn psql(url: &str, sql: &str) -> String {
        let out = Command::new("psql")
            .args([url, "-XtAc", sql])
            .output()
            .expect("psql is installed with postgresql");
        assert!(
            out.status.success(),
            "psql failed: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        String::from_utf8_lossy(&out.stdout).trim().to_string()
    }

    #[test]
    fn a_started_server_answers_psql_and_is_gone_after_drop() {
        let server = PgServer::start();
        assert_eq!(psql(&server.url(), "select 1"), "1");
        let dir = server.dir.clone();
        drop(server);
        assert!(!dir.exists(), "{} was not removed", dir.display());
    }

    #[test]
    fn two_servers_run_side_by_side() {
        let a = PgServer::start();
        let b = PgServer::start();
        assert_ne!(a.port(), b.port());
        psql(&a.url(), "create table only_in_a (x int)");
        assert_eq!(
            psql(
                &b.url(),
                "select count(*) from pg_tables where tablename = 'only_in_a'"
            ),
            "0"
        );
    }
}
