//! A cell for BuildKit tests: NIST's Init workstation in sim-cell (instant time), its CRCL
//! server on a free loopback port, its vision queryable on a loopback Zenoh pair, and a real
//! SQLite world model in a temp dir.

#![allow(dead_code)]

use std::path::PathBuf;
use std::sync::Arc;
use std::time::Duration;

use cell_agent::buildkit::{BuildKitConfig, CellAgent, KitJob, KitOutcome, KitReport, Workcell};
use cell_agent::events::RecordingSink;
use cell_agent::plan::PlanStep;
use cell_agent::robot::Robot;
use cell_agent::vision::{VisionSource, ZenohVision};
use cell_agent::world_model::WorldModel;
use ontology::skill::SkillSet;
use ontology::workstation::Workstation;
use sim_cell::net::vision::VisionQueryable;
use sim_cell::{FaultPlan, SimCell, SimConfig, TimeScale};
use wire::msg::{self, VisionQuery, vision_query::Query};

/// Generous: instant-mode commands finish at once; this only stops a hung test.
pub const TIMEOUT: Duration = Duration::from_secs(30);

/// A NIST instance file.
pub fn nist_file(name: &str) -> PathBuf {
    test_peers::nist(&format!("xml/kittingWorkstation/xmlInstanceFiles/{name}"))
}

/// A NIST workstation.
pub fn workstation(name: &str) -> Workstation {
    ontology::workstation::load_file(&nist_file(name)).expect("NIST workstation loads")
}

/// The shipped cell-geometry corrections (`ontology/skills/cell-geometry.xml`).
pub fn cell_geometry() -> String {
    std::fs::read_to_string(ontology::skill::shipped_dir().join("cell-geometry.xml"))
        .expect("cell-geometry document")
}

/// The shipped skill set plus extra documents.
pub fn skills(extra: &[&str]) -> SkillSet {
    let mut set = ontology::skill::shipped().expect("shipped skills");
    for text in extra {
        let doc = ontology::skill::parse_str("test-document.xml", text).expect("document parses");
        set = set.with(doc).expect("document merges");
    }
    set
}

/// Everything a test holds on to while its agent runs.
pub struct Rig {
    pub sim: SimCell,
    pub agent: CellAgent,
    pub events: Arc<RecordingSink>,
    pub _vision: VisionQueryable,
    pub _sessions: (zenoh::Session, zenoh::Session),
    pub _dir: tempfile::TempDir,
}

/// Wait until the vision queryable answers (its declaration propagates asynchronously).
async fn vision_ready(v: &dyn VisionSource) {
    for _ in 0..200 {
        let q = VisionQuery {
            query: Some(Query::Locate(msg::Locate::default())),
        };
        if v.query(q).await.is_ok() {
            return;
        }
        tokio::time::sleep(Duration::from_millis(25)).await;
    }
    panic!("the vision queryable never answered");
}

/// A rig on `init` with these faults, skills and config.
pub async fn rig(init: &str, faults: FaultPlan, skills: SkillSet, config: BuildKitConfig) -> Rig {
    rig_at(&nist_file(init), faults, skills, config).await
}

/// A NIST instance file with one part more, written into `dir`: a copy of `part` named
/// `name`, in the same parts tray at `at` (metres in the tray's frame), the tray's
/// PartQuantity counting it.
pub fn with_spare_part(
    init: &str,
    part: &str,
    name: &str,
    at: [f64; 2],
    dir: &std::path::Path,
) -> PathBuf {
    let text = std::fs::read_to_string(nist_file(init)).expect("NIST file");
    let open = format!("<Part>\n      <Name>{part}</Name>");
    let start = text.find(&open).expect("the part's element");
    let end = start + text[start..].find("</Part>").expect("its end") + "</Part>".len();
    let mut copy = text[start..end].replace(part, name);
    for (axis, v) in ["X", "Y"].iter().zip(at) {
        let tag = format!("<{axis}>");
        let from = copy.find(&tag).expect("a point coordinate") + tag.len();
        let to = from + copy[from..].find('<').expect("its end");
        copy.replace_range(from..to, &format!("{v:.6}"));
    }
    let quantity = text[..start]
        .rfind("<PartQuantity>")
        .expect("the tray's PartQuantity");
    let q_from = quantity + "<PartQuantity>".len();
    let q_to = q_from + text[q_from..].find('<').expect("its end");
    let n: u32 = text[q_from..q_to].trim().parse().expect("a count");
    let mut out = String::new();
    out.push_str(&text[..q_from]);
    out.push_str(&(n + 1).to_string());
    out.push_str(&text[q_to..end]);
    out.push_str("\n    ");
    out.push_str(&copy);
    out.push_str(&text[end..]);
    let path = dir.join(format!("{name}-{init}"));
    std::fs::write(&path, out).expect("write the instance file");
    path
}

/// The text of every `<X>`, `<Y>`, `<Z>`, `<I>`, `<J>`, `<K>` value in `block`, in order, with
/// its byte range.
fn pose_values(block: &str) -> Vec<(std::ops::Range<usize>, String)> {
    let mut out = Vec::new();
    let mut at = 0;
    while let Some(open) = block[at..].find('<') {
        let start = at + open;
        let tag = block[start + 1..].split('>').next().unwrap_or_default();
        let from = start + tag.len() + 2;
        if ["X", "Y", "Z", "I", "J", "K"].contains(&tag) {
            let to = from + block[from..].find('<').expect("a value's end");
            out.push((from..to, block[from..to].to_string()));
            at = to;
        } else {
            at = from.min(block.len());
        }
    }
    out
}

/// The element `<open>...</close>` that contains `name`'s `<Name>` first, as a byte range.
fn element_of(text: &str, name: &str, open: &str, close: &str) -> std::ops::Range<usize> {
    let named = text
        .find(&format!("<Name>{name}</Name>"))
        .unwrap_or_else(|| panic!("{name} in the instance file"));
    let start = text[..named].rfind(open).expect("its element");
    let end = named + text[named..].find(close).expect("its end") + close.len();
    start..end
}

/// An Init file whose kit design takes its slot poses from where the Goal file puts each
/// part in the kit: NIST's kit_design_a3b6c4 places 9 of its 13 slots outside its own kit
/// tray, while Goal2's part poses fit it. `slots` pairs each design slot with the goal part
/// whose pose it takes (both files give them relative to the kit tray / kit).
pub fn with_design_from_goal(
    init: &str,
    goal: &str,
    slots: &[(&str, &str)],
    dir: &std::path::Path,
) -> PathBuf {
    let mut text = std::fs::read_to_string(nist_file(init)).expect("Init file");
    let goal_text = std::fs::read_to_string(nist_file(goal)).expect("Goal file");
    for (slot, part) in slots {
        let g = element_of(&goal_text, part, "<Part>", "</Part>");
        let want: Vec<String> = pose_values(&goal_text[g])
            .into_iter()
            .map(|(_, v)| v)
            .collect();
        let d = element_of(&text, slot, "<PartRefAndPose>", "</PartRefAndPose>");
        let mut block = text[d.clone()].to_string();
        let have = pose_values(&block);
        assert_eq!(have.len(), want.len(), "{slot} and {part} are both poses");
        for ((range, _), v) in have.into_iter().zip(want).rev() {
            block.replace_range(range, &v);
        }
        text.replace_range(d, &block);
    }
    let path = dir.join(format!("corrected-{init}"));
    std::fs::write(&path, text).expect("write the instance file");
    path
}

/// A rig on the instance file at `path`.
pub async fn rig_at(
    path: &std::path::Path,
    faults: FaultPlan,
    skills: SkillSet,
    config: BuildKitConfig,
) -> Rig {
    let path = path.to_path_buf();
    let sim = SimCell::load(
        &path,
        SimConfig {
            time_scale: TimeScale::Instant,
            faults,
            ..SimConfig::default()
        },
    )
    .expect("sim loads");
    // Port 0: the kernel picks a free port and nothing can take it in between.
    let listener = tokio::net::TcpListener::bind(("127.0.0.1", 0))
        .await
        .expect("bind CRCL");
    let port = listener.local_addr().expect("a bound address").port();
    tokio::spawn(sim_cell::net::crcl::serve(listener, sim.clone()));

    let (a, endpoint) = test_peers::bus::listener().await;
    let b = test_peers::bus::connector(&endpoint).await;
    let keys = wire::FleetKeys::new("buildkit-test").expect("keys");
    let key = keys.cell_vision("cell-1").expect("key");
    let served = sim_cell::net::vision::serve_vision(&a, &key, sim.vision())
        .await
        .expect("vision queryable");
    let vision = ZenohVision::new(b.clone(), key, Duration::from_secs(5));
    vision_ready(&vision).await;

    let dir = tempfile::tempdir().expect("temp dir");
    let url = format!("sqlite://{}", dir.path().join("cell.sqlite").display());
    let model = WorldModel::open(&url).await.expect("world model");
    model.create_schema().await.expect("schema");
    let ws = ontology::workstation::load_file(&path).expect("workstation loads");
    model.load(&ws).await.expect("load");

    let robot = Robot::connect(&format!("127.0.0.1:{port}"), TIMEOUT)
        .await
        .expect("CRCL connects");
    let events = Arc::new(RecordingSink::default());
    let workcell = Workcell {
        robot,
        vision: Box::new(vision),
        model,
        init: ws,
    };
    let agent = CellAgent::new("cell-1", Arc::new(skills), workcell, events.clone(), config);
    Rig {
        sim,
        agent,
        events,
        _vision: served,
        _sessions: (a, b),
        _dir: dir,
    }
}

/// The kit job of a goal file, planned by the agent.
pub fn job(goal: &str) -> KitJob {
    KitJob {
        order_id: "order-1".into(),
        kit_index: 0,
        goal: workstation(goal),
        plan: None,
    }
}

/// Print what the events say about failures, for a failing test's log.
pub fn dump_failures(events: &RecordingSink) {
    for e in events.events() {
        if !e.failure_reason.is_empty() || e.recovery.is_some() {
            eprintln!(
                "step {} {} {:?}: {} {:?}",
                e.step_index, e.action, e.args, e.failure_reason, e.recovery
            );
        }
    }
}

/// What a built kit's outcome holds.
pub struct Built {
    pub steps: Vec<PlanStep>,
    pub report: KitReport,
    pub recoveries: u32,
}

/// The kit `outcome` built; the failures dumped and a panic when it is anything else.
pub fn built(outcome: KitOutcome, events: &RecordingSink) -> Built {
    match outcome {
        Ok(built) => Built {
            steps: built.steps().to_vec(),
            report: built.report().clone(),
            recoveries: built.recoveries(),
        },
        other => {
            dump_failures(events);
            panic!("kit not built: {other:#?}");
        }
    }
}

/// The sim's vision answered in process, through the same messages as the queryable.
pub struct SimVision(pub sim_cell::Vision);

impl VisionSource for SimVision {
    fn query(
        &self,
        q: VisionQuery,
    ) -> futures::future::BoxFuture<'_, Result<msg::VisionReply, cell_agent::vision::VisionError>>
    {
        let reply = sim_cell::net::vision::answer(&self.0, &q);
        Box::pin(async move { Ok(reply) })
    }
}
