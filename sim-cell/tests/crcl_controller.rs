//! The sim's CRCL server behaves like a robot controller, over real TCP with real CRCL XML:
//! one commanding client at a time, a connection cap, an idle timeout, and command values out
//! of range refused with CRCL_Error while the server keeps serving.

mod common;

use common::*;
use crcl::{CommandState, CrclClient, CrclCommand, CrclError, CrclStatus, Rate, Vector};
use sim_cell::FaultPlan;
use sim_cell::net::crcl::ServeConfig;
use std::time::{Duration, Instant};
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::TcpStream;

/// Serve the Init1 cell with these bounds on a free port; returns the port.
async fn serve_bounded(config: ServeConfig) -> u16 {
    let cell = cell(FaultPlan::default());
    let (listener, port) = bind_loopback().await;
    tokio::spawn(sim_cell::net::crcl::serve_with(listener, cell, config));
    port
}

/// Whether the server closes this connection within `within` (end of stream or a reset).
async fn closed_within(stream: &mut TcpStream, within: Duration) -> bool {
    let mut byte = [0u8; 1];
    matches!(
        tokio::time::timeout(within, stream.read(&mut byte)).await,
        Ok(Ok(0) | Err(_))
    )
}

/// One GetStatus over a raw connection: the status the server answers with.
async fn raw_status(stream: &mut TcpStream) -> CrclStatus {
    let get = crcl::CommandInstance::new(crcl::Command::new(1, CrclCommand::GetStatus));
    stream
        .write_all(crcl::encode_command_instance(&get).as_bytes())
        .await
        .expect("send GetStatus");
    let mut frames = crcl::FrameReader::new(stream);
    let text = tokio::time::timeout(TIMEOUT, frames.next_frame())
        .await
        .expect("a status in time")
        .expect("reads")
        .expect("a status, not the end of the stream");
    match crcl::decode_document(&text).expect("decodes") {
        crcl::Document::Status(s) => s,
        other => panic!("expected a status, got {}", other.kind()),
    }
}

#[tokio::test]
async fn a_second_client_gets_status_only_until_the_commander_leaves() {
    let cell = cell(FaultPlan::default());
    let port = serve(&cell).await;
    let mut first = client(port).await;
    let mut second = client(port).await;
    let mut monitor = client(port).await;
    let init = first
        .execute(CrclCommand::InitCanon, TIMEOUT)
        .await
        .expect("InitCanon")
        .command_id;

    let why = fails(&mut second, CrclCommand::Dwell { dwell_time: 0.1 }).await;
    assert!(why.contains("another client commands the arm"), "{why}");
    let why = fails(&mut second, CrclCommand::EndCanon).await;
    assert!(why.contains("another client commands the arm"), "{why}");
    // A client that only asks for status sees the commander's command, and so does a
    // refused one's pose: the arm is one.
    let seen = monitor.status().await.expect("status").command_status;
    assert_eq!(
        (seen.command_id, seen.command_state),
        (init, CommandState::Done)
    );
    assert!(second.status().await.expect("status").pose_status.is_some());
    // The commander was not disturbed: still initialised, still commanding.
    ok(&mut first, CrclCommand::Dwell { dwell_time: 0.1 }).await;

    drop(first);
    let took_over = async {
        loop {
            match second.execute(CrclCommand::InitCanon, TIMEOUT).await {
                Ok(_) => return,
                Err(CrclError::CommandFailed { .. }) => {
                    tokio::time::sleep(Duration::from_millis(10)).await;
                }
                Err(e) => panic!("{e}"),
            }
        }
    };
    tokio::time::timeout(TIMEOUT, took_over)
        .await
        .expect("the second client commands once the first has gone");
    ok(&mut second, move_to(above(seen_at(&cell), 1.0), 1.0)).await;
    let why = fails(&mut monitor, CrclCommand::Dwell { dwell_time: 0.1 }).await;
    assert!(why.contains("another client commands the arm"), "{why}");
}

fn seen_at(cell: &sim_cell::SimCell) -> [f64; 3] {
    seen(cell, "work_table_1")
}

#[tokio::test]
async fn connections_past_the_cap_are_closed_and_a_fresh_client_is_served_later() {
    const CAP: usize = 8;
    let idle = Duration::from_secs(3);
    let port = serve_bounded(ServeConfig {
        max_clients: CAP,
        idle_timeout: Some(idle),
    })
    .await;
    let mut idle_ones = Vec::new();
    for _ in 0..CAP + 50 {
        let s = TcpStream::connect(("127.0.0.1", port))
            .await
            .expect("connect");
        idle_ones.push(s);
    }
    let (held, past) = idle_ones.split_at_mut(CAP);
    for s in past.iter_mut() {
        assert!(
            closed_within(s, Duration::from_secs(2)).await,
            "a connection past the cap is closed"
        );
    }
    // The admitted ones are served while they hold their slots; a fresh one is turned away.
    for s in held.iter_mut() {
        assert!(raw_status(s).await.pose_status.is_some());
    }
    let mut fresh = TcpStream::connect(("127.0.0.1", port))
        .await
        .expect("connect");
    assert!(closed_within(&mut fresh, Duration::from_secs(2)).await);

    // Once the idle ones time out, a fresh client gets status and commands.
    for s in held.iter_mut() {
        assert!(closed_within(s, idle * 3).await, "an idle slot is freed");
    }
    let mut c = client(port).await;
    assert!(c.status().await.expect("status").pose_status.is_some());
    ok(&mut c, CrclCommand::InitCanon).await;
    ok(&mut c, CrclCommand::Dwell { dwell_time: 0.1 }).await;
}

#[tokio::test]
async fn an_idle_connection_is_closed_but_the_commander_is_not() {
    let idle = Duration::from_millis(400);
    let port = serve_bounded(ServeConfig {
        idle_timeout: Some(idle),
        ..ServeConfig::default()
    })
    .await;
    let mut commander = client(port).await;
    ok(&mut commander, CrclCommand::InitCanon).await;
    let mut silent = TcpStream::connect(("127.0.0.1", port))
        .await
        .expect("connect");
    let start = Instant::now();
    assert!(closed_within(&mut silent, TIMEOUT).await);
    let after = start.elapsed();
    assert!(
        after >= idle && after < idle * 10,
        "closed after {after:?}, idle timeout {idle:?}"
    );
    // The commander, silent for longer than the timeout, still commands.
    tokio::time::sleep(idle * 2).await;
    ok(&mut commander, CrclCommand::Dwell { dwell_time: 0.1 }).await;
    // A status-only client that keeps polling is never idle.
    let mut polling = client(port).await;
    for _ in 0..8 {
        tokio::time::sleep(idle / 4).await;
        polling.status().await.expect("still served");
    }
}

/// A Dwell of `INF` seconds, as the wire carries it.
const DWELL_FOR_EVER: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<CRCLCommandInstance xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance">
  <CRCLCommand xsi:type="DwellType"><CommandID>900</CommandID><DwellTime>INF</DwellTime></CRCLCommand>
</CRCLCommandInstance>
"#;

#[tokio::test]
async fn values_out_of_range_are_crcl_errors_and_the_server_keeps_serving() {
    let cell = cell(FaultPlan::default());
    let port = serve(&cell).await;
    let mut raw = TcpStream::connect(("127.0.0.1", port))
        .await
        .expect("connect");
    let init = crcl::CommandInstance::new(crcl::Command::new(899, CrclCommand::InitCanon));
    raw.write_all(crcl::encode_command_instance(&init).as_bytes())
        .await
        .expect("send InitCanon");
    // A new command preempts the running one: let InitCanon finish first.
    while raw_status(&mut raw).await.command_status.command_state != CommandState::Done {
        tokio::time::sleep(Duration::from_millis(5)).await;
    }
    raw.write_all(DWELL_FOR_EVER.as_bytes())
        .await
        .expect("send the Dwell");
    let st = raw_status(&mut raw).await.command_status;
    assert_eq!(
        (st.command_id, st.command_state),
        (900, CommandState::Error)
    );
    let why = st.state_description.unwrap_or_default();
    assert!(why.contains("DwellTime is inf"), "{why}");
    drop(raw);

    let mut c = commander_after(port).await;
    let home = above(seen(&cell, "work_table_1"), 1.0);
    let mut nan = down(home, 1.0);
    nan.point.y = f64::NAN;
    let why = fails(
        &mut c,
        CrclCommand::MoveTo {
            move_straight: true,
            end_position: nan,
        },
    )
    .await;
    assert!(why.contains("EndPosition Point Y is NaN"), "{why}");
    let mut zero = down(home, 1.0);
    zero.x_axis = Vector::new(0.0, 0.0, 0.0);
    let why = fails(
        &mut c,
        CrclCommand::MoveTo {
            move_straight: true,
            end_position: zero,
        },
    )
    .await;
    assert!(why.contains("XAxis length is 0"), "{why}");
    let why = fails(&mut c, CrclCommand::SetTransSpeed(Rate::absolute(-0.5))).await;
    assert!(why.contains("must be above 0"), "{why}");
    let why = fails(&mut c, CrclCommand::SetEndEffector { setting: 2.0 }).await;
    assert!(why.contains("from 0 to 1"), "{why}");
    let why = fails(&mut c, CrclCommand::Dwell { dwell_time: -1.0 }).await;
    assert!(why.contains("DwellTime is -1"), "{why}");

    // Still serving.
    ok(&mut c, move_to(home, 1.0)).await;
    ok(&mut c, CrclCommand::Dwell { dwell_time: 0.1 }).await;
    let st = c.status().await.expect("status");
    assert_eq!(st.command_status.command_state, CommandState::Done);
}

/// A client that has initialised the arm once the previous commander's disconnect was seen.
async fn commander_after(port: u16) -> CrclClient {
    let mut c = client(port).await;
    let start = Instant::now();
    while let Err(e) = c.execute(CrclCommand::InitCanon, TIMEOUT).await {
        assert!(start.elapsed() < TIMEOUT, "never took over: {e}");
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
    c
}
