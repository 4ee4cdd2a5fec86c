//! One CRCL vocabulary: every command of the skill basis that a skill may use is bound by the
//! executor and run against the real sim over CRCL on loopback, and a pushed take-part that
//! slows its approach (SetTransSpeed) and waits after it (Dwell) builds the kit.

mod common;

use cell_agent::buildkit::BuildKitConfig;
use cell_agent::execute::{Binding, bind_command};
use cell_agent::robot::Robot;
use cell_agent::state::WorldState;
use common::*;
use ontology::skill::basis::CrclCommand as Basis;
use sim_cell::{FaultPlan, SimCell, SimConfig, TimeScale};

/// A robot action using every basis command a skill may use, with arguments of its arity.
fn every_command() -> String {
    let args = |c: Basis| -> &'static str {
        use Basis::*;
        match c {
            MoveTo => r#"<Arg constant="SAFE"/>"#,
            MoveThroughTo => r#"<Arg constant="SAFE"/><Arg constant="SAFE"/>"#,
            Dwell => r#"<Arg value="0.2"/>"#,
            SetEndEffector => r#"<Arg value="1"/>"#,
            SetTransSpeed | SetRotSpeed => r#"<Arg value="0.05"/>"#,
            SetTransAccel | SetRotAccel => r#"<Arg value="0.5"/>"#,
            SetEndPoseTolerance | SetIntermediatePoseTolerance => {
                r#"<Arg value="0.001"/><Arg value="0.01"/>"#
            }
            Message => r#"<Arg value="hello"/>"#,
            SetMotionCoordination => r#"<Arg value="true"/>"#,
            EnableGripper | EnableSensor => r#"<Arg value="g1"/><Arg value="force=10"/>"#,
            DisableGripper
            | DisableSensor
            | EnableRobotParameterStatus
            | DisableRobotParameterStatus => r#"<Arg value="g1"/>"#,
            SetRobotParameters | SetEndEffectorParameters => r#"<Arg value="payload=0.5"/>"#,
            _ => "",
        }
    };
    // EndCanon ends the session, so it goes last.
    let mut order: Vec<Basis> = Basis::ALL
        .iter()
        .copied()
        .filter(|c| c.refusal().is_none() && *c != Basis::EndCanon)
        .collect();
    order.push(Basis::EndCanon);
    let commands: String = order
        .iter()
        .map(|c| {
            format!(
                "    <CrclCommand command=\"{}\">{}</CrclCommand>\n",
                c.as_str(),
                args(*c)
            )
        })
        .collect();
    format!(
        "<?xml version=\"1.0\"?>\n<SkillDocument xmlns=\"urn:kitfleet:skills\" name=\"every-command\">\n  <RobotAction name=\"exercise\" description=\"every executable CRCL command\">\n    <Parameter name=\"robot\" type=\"Robot\"/>\n{commands}  </RobotAction>\n</SkillDocument>\n"
    )
}

/// A sim of NIST's Init1 in instant time, serving CRCL on a loopback port; its address.
async fn sim_on_loopback(config: sim_cell::net::crcl::ServeConfig) -> std::net::SocketAddr {
    let sim = SimCell::load(
        &nist_file("kittingInstancesInit1.xml"),
        SimConfig {
            time_scale: TimeScale::Instant,
            ..SimConfig::default()
        },
    )
    .expect("sim loads");
    let listener = tokio::net::TcpListener::bind(("127.0.0.1", 0))
        .await
        .expect("bind");
    let addr = listener.local_addr().expect("addr");
    tokio::spawn(sim_cell::net::crcl::serve_with(listener, sim, config));
    addr
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn every_executable_basis_command_binds_and_runs_on_the_sim() {
    let text = every_command();
    let set = skills(&[&text]);
    let action = set.robot_action("exercise").expect("the action validates");
    let addr = sim_on_loopback(sim_cell::net::crcl::ServeConfig::default()).await;
    let mut robot = Robot::connect(&addr.to_string(), TIMEOUT)
        .await
        .expect("CRCL connects");
    let (_, init) = robot.run(crcl::CrclCommand::InitCanon).await;
    init.expect("InitCanon");
    let ws = workstation("kittingInstancesInit1.xml");
    let goal = workstation("kittingInstancesGoal1.xml");
    let problem = cell_agent::plan::problem(&set, &ws, &goal).expect("problem");
    let state = WorldState::new(ws, Some(&goal), &problem, &|_| false);
    let binding: Binding = [("robot".to_string(), "robot_1".to_string())].into();
    let mut ran = Vec::new();
    for t in &action.commands {
        let body = bind_command(&state, &set, t, &binding)
            .unwrap_or_else(|e| panic!("{} binds: {e}", t.command));
        let (record, outcome) = robot.run(body).await;
        // The tool changer at SAFE has no holder under it: the controller refuses the motion
        // for the world's sake, which is executing it; only "not supported" is a gap.
        if let Err(e) = outcome {
            assert!(
                !e.description.contains("not supported"),
                "{} runs on the sim: {}",
                t.command,
                e.description
            );
        }
        ran.push(record.command);
    }
    let executable = Basis::ALL.iter().filter(|c| c.refusal().is_none()).count();
    assert_eq!(ran.len(), executable, "{ran:?}");
}

/// The issue's report: a take-part that slows down before its final approach and dwells after
/// it validates, is applied, and every kit fails with "SetTransSpeed is not supported". Now
/// the kit is built.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_take_part_that_slows_down_and_dwells_builds_the_kit() {
    let shipped = std::fs::read_to_string(ontology::skill::shipped_dir().join("robot-actions.xml"))
        .expect("robot actions");
    let start = shipped
        .find("<RobotAction name=\"take-part\"")
        .expect("take-part");
    let end = start + shipped[start..].find("</RobotAction>").expect("its end") + 14;
    let take = shipped[start..end]
        .replace(
            "<RobotAction name=\"take-part\"",
            "<RobotAction override=\"true\" name=\"take-part\"",
        )
        .replacen(
            "<CrclCommand command=\"MoveTo\"><Arg constant=\"FOUND_PART\"/></CrclCommand>",
            "<CrclCommand command=\"SetTransSpeed\"><Arg value=\"0.05\"/></CrclCommand>\n    <CrclCommand command=\"MoveTo\"><Arg constant=\"FOUND_PART\"/></CrclCommand>\n    <CrclCommand command=\"Dwell\"><Arg value=\"0.2\"/></CrclCommand>",
            1,
        );
    assert!(take.contains("SetTransSpeed"), "{take}");
    let doc = format!(
        "<?xml version=\"1.0\"?>\n<SkillDocument xmlns=\"urn:kitfleet:skills\" name=\"slow-take\">\n{take}\n</SkillDocument>\n"
    );
    let mut rig = rig(
        "kittingInstancesInit1.xml",
        FaultPlan::default(),
        skills(&[&doc]),
        BuildKitConfig::default(),
    )
    .await;
    let outcome = rig.agent.build_kit(&job("kittingInstancesGoal1.xml")).await;
    let Built { steps, report, .. } = built(outcome, &rig.events);
    assert!(report.complete(), "{report:#?}");
    assert!(steps.iter().any(|s| s.action == "take-part"), "{steps:#?}");
}

/// The sim closes a connection that has not commanded within its idle timeout, as a cell
/// agent's does while it waits for its first kit: the agent's next status and command connect
/// again instead of failing.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_link_the_controller_closed_while_idle_is_opened_again() {
    let addr = sim_on_loopback(sim_cell::net::crcl::ServeConfig {
        idle_timeout: Some(std::time::Duration::from_millis(200)),
        ..sim_cell::net::crcl::ServeConfig::default()
    })
    .await;
    let mut robot = Robot::connect(&addr.to_string(), TIMEOUT)
        .await
        .expect("CRCL connects");
    tokio::time::sleep(std::time::Duration::from_millis(800)).await;
    robot.report().await.expect("status after the idle close");
    tokio::time::sleep(std::time::Duration::from_millis(800)).await;
    let (_, r) = robot.run(crcl::CrclCommand::InitCanon).await;
    r.expect("a command after the idle close");
}
