//! `kitfleet console` in a real browser (Debian's headless `chromium`) against a fleet of real
//! processes on loopback: three cells listed, kit counts growing, a pushed skill on every
//! cell's row, the cell page's drawing (screenshot printed), a killed cell lost within 2 s.

mod common;

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use common::{Fleet, nist_file, path};

/// Where Debian's package puts the browser (`.ci/deps` installs it).
const CHROMIUM: &str = "/usr/bin/chromium";

fn chromium() -> &'static str {
    assert!(
        Path::new(CHROMIUM).exists(),
        "{CHROMIUM} not found: this test drives a real headless browser; install it with \
         `apt-get install -y chromium` (.ci/deps does)"
    );
    CHROMIUM
}

/// A headless browser with a profile of its own (so that parallel tests do not share one).
struct Browser {
    profile: tempfile::TempDir,
}

impl Browser {
    fn new() -> Browser {
        chromium();
        Browser {
            profile: tempfile::tempdir().unwrap(),
        }
    }

    /// Run chromium on `url` with `extra` flags; the page's script gets `--timeout` ms to
    /// fetch its view and follow its stream before the page is taken.
    async fn run(&self, url: &str, extra: &[String]) -> String {
        let mut command = tokio::process::Command::new(chromium());
        command
            .args(["--headless=new", "--no-sandbox", "--disable-gpu"])
            .arg("--no-first-run")
            .arg("--disable-dev-shm-usage")
            .arg(format!("--user-data-dir={}", self.profile.path().display()))
            .arg("--timeout=5000")
            .args(extra)
            .arg(url)
            .kill_on_drop(true);
        let out = tokio::time::timeout(Duration::from_secs(90), command.output())
            .await
            .unwrap_or_else(|_| panic!("chromium on {url} did not finish in 90 s"))
            .unwrap_or_else(|e| panic!("running {CHROMIUM}: {e}"));
        assert!(
            out.status.success(),
            "chromium on {url}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        String::from_utf8_lossy(&out.stdout).into_owned()
    }

    /// The page's DOM once its script has run.
    async fn dom(&self, url: &str) -> String {
        self.run(url, &["--dump-dom".to_string()]).await
    }

    /// A PNG of the page at `file`.
    async fn screenshot(&self, url: &str, file: &Path) {
        let flags = [
            format!("--screenshot={}", file.display()),
            "--window-size=1500,1100".to_string(),
        ];
        self.run(url, &flags).await;
    }
}

/// The fleet table's rows: each `<tr ... data-cell="X" ...>` tag.
fn rows(dom: &str) -> Vec<&str> {
    let Some(table) = dom.split("id=\"fleet\"").nth(1) else {
        return Vec::new();
    };
    table
        .split("<tr ")
        .skip(1)
        .filter(|r| r.contains("data-cell="))
        .map(|r| r.split("</tr>").next().unwrap_or(r))
        .collect()
}

/// The value of attribute `name` in `text`'s first tag carrying it.
fn attr<'a>(text: &'a str, name: &str) -> Option<&'a str> {
    let at = text.find(&format!("{name}=\""))? + name.len() + 2;
    text[at..].split('"').next()
}

fn row_of<'a>(dom: &'a str, cell: &str) -> Option<&'a str> {
    rows(dom)
        .into_iter()
        .find(|r| attr(r, "data-cell") == Some(cell))
}

fn kits_built(dom: &str) -> u64 {
    dom.split("id=\"kits-built\"")
        .nth(1)
        .and_then(|t| attr(t, "data-value"))
        .and_then(|v| v.parse().ok())
        .unwrap_or(0)
}

fn now_ms() -> i64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_millis() as i64)
        .unwrap_or(0)
}

/// Dump `url` until `done` holds on its DOM; the DOM then. Panics with the last DOM.
async fn dom_until(
    fleet: &Fleet,
    browser: &Browser,
    url: &str,
    what: &str,
    timeout: Duration,
    done: impl Fn(&str) -> bool,
) -> String {
    let deadline = Instant::now() + timeout;
    loop {
        let dom = browser.dom(url).await;
        if done(&dom) {
            return dom;
        }
        if Instant::now() > deadline {
            fleet.dump();
            panic!("timed out waiting for {what} on {url}; last page:\n{dom}");
        }
        tokio::time::sleep(Duration::from_millis(500)).await;
    }
}

/// Run `kitfleet ARGS...` until it exits 0. A push's first query from a fresh client can go
/// out before the router has told it of kb-store's queryable, and come back with no reply
/// (seen 1 run in 3 here): that push changed nothing, and is sent again.
async fn run_until_ok(fleet: &Fleet, args: &[&str]) {
    let what = args.join(" ");
    fleet
        .wait_until(&what, Duration::from_secs(120), async || {
            let out = fleet.run(args).await;
            if !out.status.success() {
                eprintln!("{what}: {}", common::text(&out));
            }
            out.status.success().then_some(())
        })
        .await;
}

/// Where the screenshot goes: kept after the test, under the target directory.
fn screenshot_path(fleet: &Fleet) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR"));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(format!("console-cell-1-{}.png", fleet.name))
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_console_shows_a_live_three_cell_fleet_in_a_real_browser() {
    let browser = Browser::new();
    let mut fleet = Fleet::start(3, "100").await;
    // The cells' start workstation in kb-store, bound to them: what the cell page draws.
    let init = path(&nist_file("kittingInstancesInit1.xml"));
    let push = [
        "ontology", "push", &init, "--cell", "cell-1", "--cell", "cell-2", "--cell", "cell-3",
    ];
    run_until_ok(&fleet, &push).await;
    let url = fleet.start_console("console", &[]).await;
    println!("console at {url}");
    fleet.submit_accepted(6).await;
    fleet.submit_accepted(6).await;

    // Three cells, each alive, and kits built growing from one look to a later one.
    let first = dom_until(
        &fleet,
        &browser,
        &url,
        "3 alive cells and a kit built",
        Duration::from_secs(240),
        |dom| {
            let r = rows(dom);
            r.len() == 3
                && r.iter().all(|r| attr(r, "data-liveness") == Some("alive"))
                && kits_built(dom) >= 1
        },
    )
    .await;
    let before = kits_built(&first);
    let cells: Vec<&str> = rows(&first)
        .into_iter()
        .filter_map(|r| attr(r, "data-cell"))
        .collect();
    assert_eq!(cells, ["cell-1", "cell-2", "cell-3"], "{first}");
    let later = dom_until(
        &fleet,
        &browser,
        &url,
        "the kit count to grow",
        Duration::from_secs(240),
        |dom| kits_built(dom) > before,
    )
    .await;
    println!(
        "kits built: {before}, then {} (the fleet page)",
        kits_built(&later)
    );

    // A pushed skill shows with its version on every cell's row.
    let skill = path(&test_peers::repo_root().join("ontology/skills/extra/inspect-part.xml"));
    run_until_ok(&fleet, &["skill", "push", &skill]).await;
    dom_until(
        &fleet,
        &browser,
        &url,
        "inspect-part@1 on every cell's row",
        Duration::from_secs(120),
        |dom| {
            let r = rows(dom);
            r.len() == 3
                && r.iter()
                    .all(|r| r.contains("data-skill=\"inspect-part\" data-version=\"1\""))
        },
    )
    .await;
    dom_until(
        &fleet,
        &browser,
        &format!("{url}skills"),
        "the skills page listing inspect-part v1",
        Duration::from_secs(30),
        |dom| {
            dom.contains("<div class=\"skill-doc\" data-skill=\"inspect-part\"><h3>")
                && dom.contains("<td>v1</td>")
        },
    )
    .await;

    // The cell page draws the cell's table, trays, parts and kit slots.
    let cell_url = format!("{url}cell/cell-1");
    let cell = dom_until(
        &fleet,
        &browser,
        &cell_url,
        "the cell drawing",
        Duration::from_secs(60),
        |dom| dom.contains("id=\"drawing\""),
    )
    .await;
    for (what, needle) in [
        ("the work table", "class=\"obj work-table\""),
        ("a parts tray", "class=\"obj parts-tray\""),
        ("the kit tray", "class=\"obj kit-tray tray\""),
        ("a part", "class=\"part "),
        ("a kit slot", "class=\"slot "),
        ("the robot", "class=\"robot\""),
    ] {
        assert!(cell.contains(needle), "the cell page draws {what}:\n{cell}");
    }
    let parts = cell.matches("class=\"part ").count();
    assert!(parts >= 4, "parts drawn: {parts}\n{cell}");
    assert!(cell.contains("id=\"events\""), "the cell's event log");
    let shot = screenshot_path(&fleet);
    browser.screenshot(&cell_url, &shot).await;
    let size = std::fs::metadata(&shot).map(|m| m.len()).unwrap_or(0);
    assert!(size > 10_000, "a screenshot of the cell page: {size} bytes");
    println!("screenshot of the cell page: {}", shot.display());

    dom_until(
        &fleet,
        &browser,
        &format!("{url}orders"),
        "the orders page listing built kits",
        Duration::from_secs(30),
        |dom| dom.contains("<tr data-state=\"built\""),
    )
    .await;

    // A killed cell turns lost within 2 s of its death, as the console saw it, and the page
    // says so.
    let killed_at = now_ms();
    fleet.kill("cell-2");
    let lost = dom_until(
        &fleet,
        &browser,
        &url,
        "cell-2 lost",
        Duration::from_secs(20),
        |dom| row_of(dom, "cell-2").and_then(|r| attr(r, "data-liveness")) == Some("lost"),
    )
    .await;
    let row = row_of(&lost, "cell-2").expect("cell-2's row");
    let lost_at: i64 = attr(row, "data-lost-at")
        .and_then(|v| v.parse().ok())
        .expect("a lost row says since when");
    println!("cell-2 lost {} ms after its kill", lost_at - killed_at);
    assert!(
        lost_at - killed_at <= 2_000,
        "cell-2 seen lost {} ms after its kill",
        lost_at - killed_at
    );
    assert!(
        row.contains("LOST"),
        "a lost cell is plain at a glance: {row}"
    );
    for other in ["cell-1", "cell-3"] {
        let r = row_of(&lost, other).expect("the other rows");
        assert_eq!(attr(r, "data-liveness"), Some("alive"), "{r}");
    }
}
