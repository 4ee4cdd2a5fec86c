//! Client and server over real TCP on 127.0.0.1, against a trivial handler.

use std::sync::{Arc, Mutex};
use std::time::Duration;

use crcl::*;
use tokio::io::AsyncWriteExt;
use tokio::net::TcpListener;

const LONG: Duration = Duration::from_secs(30);

/// Finishes every command at once, except: a MoveTo beyond 10 m fails, a Dwell of an hour or
/// more never ends.
#[derive(Default)]
struct Trivial {
    received: Vec<CommandInstance>,
    status: CommandStatus,
}

impl CrclHandler for Trivial {
    fn command(&mut self, instance: CommandInstance) {
        let id = instance.command.id;
        let (state, description) = match &instance.command.body {
            CrclCommand::MoveTo { end_position, .. } if end_position.point.x > 10.0 => {
                (CommandState::Error, Some("pose unreachable".to_string()))
            }
            CrclCommand::Dwell { dwell_time } if *dwell_time >= 3600.0 => {
                (CommandState::Working, None)
            }
            _ => (CommandState::Done, None),
        };
        self.status = CommandStatus {
            command_id: id,
            command_state: state,
            state_description: description,
            ..CommandStatus::default()
        };
        self.received.push(instance);
    }

    fn status(&mut self) -> CrclStatus {
        let x = self
            .received
            .iter()
            .rev()
            .find_map(|i| match &i.command.body {
                CrclCommand::MoveTo { end_position, .. } => Some(end_position.point.x),
                _ => None,
            })
            .unwrap_or(0.0);
        CrclStatus {
            command_status: self.status.clone(),
            pose_status: Some(PoseStatus {
                pose: Pose::new(
                    Point::new(x, 0.0, 0.0),
                    Vector::new(1.0, 0.0, 0.0),
                    Vector::new(0.0, 0.0, 1.0),
                ),
                ..PoseStatus::default()
            }),
            settings_status: Some(SettingsStatus::default()),
            ..CrclStatus::default()
        }
    }
}

async fn start() -> (std::net::SocketAddr, Arc<Mutex<Trivial>>) {
    let listener = TcpListener::bind("127.0.0.1:0").await.unwrap();
    let addr = listener.local_addr().unwrap();
    let handler = Arc::new(Mutex::new(Trivial::default()));
    tokio::spawn(serve(listener, Arc::clone(&handler)));
    (addr, handler)
}

fn move_to(x: f64) -> CrclCommand {
    CrclCommand::MoveTo {
        move_straight: false,
        end_position: Pose::new(
            Point::new(x, 0.2, 0.3),
            Vector::new(1.0, 0.0, 0.0),
            Vector::new(0.0, 0.0, -1.0),
        ),
    }
}

#[tokio::test]
async fn init_move_end_are_done_with_fresh_ids() {
    let (addr, handler) = start().await;
    let mut client = CrclClient::connect(addr).await.unwrap();
    let a = client.execute(CrclCommand::InitCanon, LONG).await.unwrap();
    let b = client.execute(move_to(0.5), LONG).await.unwrap();
    let c = client.execute(CrclCommand::EndCanon, LONG).await.unwrap();
    assert!(a.command_id < b.command_id && b.command_id < c.command_id);
    assert!(
        [&a, &b, &c]
            .iter()
            .all(|s| s.command_state == CommandState::Done)
    );
    let received = &handler.lock().unwrap().received;
    let bodies: Vec<_> = received
        .iter()
        .map(|i| i.command.body.type_name())
        .collect();
    assert_eq!(bodies, ["InitCanonType", "MoveToType", "EndCanonType"]);
}

#[tokio::test]
async fn failure_returns_description_and_the_connection_survives() {
    let (addr, _) = start().await;
    let mut client = CrclClient::connect(addr).await.unwrap();
    client.execute(CrclCommand::InitCanon, LONG).await.unwrap();
    let err = client.execute(move_to(99.0), LONG).await.unwrap_err();
    match err {
        CrclError::CommandFailed { description, .. } => assert_eq!(description, "pose unreachable"),
        other => panic!("expected CommandFailed, got {other}"),
    }
    client.execute(move_to(1.0), LONG).await.unwrap();
}

#[tokio::test]
async fn millimetres_reach_the_handler_as_metres_and_come_back() {
    let (addr, handler) = start().await;
    let mut client = CrclClient::connect(addr).await.unwrap();
    client.execute(CrclCommand::InitCanon, LONG).await.unwrap();
    let units = CrclCommand::SetLengthUnits(LengthUnit::Millimeter);
    client.execute(units, LONG).await.unwrap();
    client.execute(move_to(577.0), LONG).await.unwrap();
    let seen = handler
        .lock()
        .unwrap()
        .status()
        .pose_status
        .unwrap()
        .pose
        .point
        .x;
    assert!((seen - 0.577).abs() < 1e-12, "handler saw {seen}");
    let status = client.status().await.unwrap();
    let x = status.pose_status.unwrap().pose.point.x;
    assert!((x - 577.0).abs() < 1e-9, "client got {x}");
    let settings = status.settings_status.unwrap();
    assert_eq!(settings.length_unit_name, Some(LengthUnit::Millimeter));
}

#[tokio::test]
async fn a_new_command_preempts_and_a_stuck_one_times_out() {
    let (addr, handler) = start().await;
    let mut client = CrclClient::connect(addr).await.unwrap();
    let err = client
        .execute(
            CrclCommand::Dwell { dwell_time: 3600.0 },
            Duration::from_millis(50),
        )
        .await
        .unwrap_err();
    assert!(matches!(err, CrclError::Timeout { .. }), "{err}");
    let dwell = client
        .send(CrclCommand::Dwell { dwell_time: 7200.0 })
        .await
        .unwrap();
    let stop = client
        .execute(CrclCommand::StopMotion(StopCondition::Normal), LONG)
        .await
        .unwrap();
    assert!(stop.command_id > dwell);
    assert_eq!(handler.lock().unwrap().received.len(), 3);
}

#[tokio::test]
async fn server_keeps_reading_after_garbage_and_malformed_messages() {
    let (addr, handler) = start().await;
    let mut raw = tokio::net::TcpStream::connect(addr).await.unwrap();
    raw.write_all(b"hello\0<CRCLCommandInstance><CRCLCommand xsi:type=\"NoSuchType\">")
        .await
        .unwrap();
    raw.write_all(b"</CRCLCommand></CRCLCommandInstance>")
        .await
        .unwrap();
    raw.write_all(b"<CRCLCommandInstance><A></B></CRCLCommandInstance>")
        .await
        .unwrap();
    raw.write_all(b"<CRCLStatus><CommandStatus/></CRCLStatus>")
        .await
        .unwrap();
    let get = CommandInstance::new(Command::new(5, CrclCommand::GetStatus));
    raw.write_all(encode_command_instance(&get).as_bytes())
        .await
        .unwrap();
    let mut reader = FrameReader::new(raw);
    let reply = reader.next_frame().await.unwrap().unwrap();
    let status = decode_status(&reply).unwrap();
    assert_eq!(status.command_status.command_state, CommandState::Ready);
    assert!(handler.lock().unwrap().received.is_empty());
}

#[tokio::test]
async fn red_pegs_program_streams_command_by_command() {
    let (addr, handler) = start().await;
    let text =
        std::fs::read_to_string(test_peers::crcl_dir().join("MOVE_ALL_RED_PEGS.xml")).unwrap();
    let program = decode_program(&text).unwrap();
    let mut client = CrclClient::connect(addr).await.unwrap();
    client.set_poll_interval(Duration::from_millis(1));
    let mut count = 0;
    for command in program.commands() {
        let status = client.execute_command(command.clone(), LONG).await.unwrap();
        assert_eq!(status.command_state, CommandState::Done);
        count += 1;
    }
    assert_eq!(count, program.middle_commands.len() + 2);
    assert_eq!(handler.lock().unwrap().received.len(), count);
}
