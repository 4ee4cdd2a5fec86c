//! Shared test plumbing: a served cell on a free loopback port, a recording proxy, poses.

#![allow(dead_code)]

use crcl::{CrclClient, CrclCommand, CrclError, Point, Pose, Vector};
use sim_cell::vision::LocateQuery;
use sim_cell::{FaultPlan, SimCell, SimConfig, TimeScale};
use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::time::Duration;
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::{TcpListener, TcpStream};

/// Generous: instant-mode commands finish at once; this only stops a hung test.
pub const TIMEOUT: Duration = Duration::from_secs(30);

/// NIST's 2014 Init1 workstation.
pub fn init1() -> PathBuf {
    test_peers::nist("xml/kittingWorkstation/xmlInstanceFiles/kittingInstancesInit1.xml")
}

/// The Init1 cell in instant time with these faults.
pub fn cell(faults: FaultPlan) -> SimCell {
    let config = SimConfig {
        time_scale: TimeScale::Instant,
        faults,
        ..SimConfig::default()
    };
    SimCell::load(&init1(), config).expect("Init1 loads")
}

/// A loopback listener on a port the kernel picks, and that port: nothing is probed and
/// released first, so no parallel test can take it in between.
pub async fn bind_loopback() -> (TcpListener, u16) {
    let listener = TcpListener::bind(("127.0.0.1", 0)).await.expect("bind");
    let port = listener.local_addr().expect("a bound address").port();
    (listener, port)
}

/// Serve a cell on a loopback port; returns the port.
pub async fn serve(cell: &SimCell) -> u16 {
    let (listener, port) = bind_loopback().await;
    tokio::spawn(sim_cell::net::crcl::serve(listener, cell.clone()));
    port
}

/// A client connected straight to the port.
pub async fn client(port: u16) -> CrclClient {
    CrclClient::connect(("127.0.0.1", port))
        .await
        .expect("connect")
}

/// A proxy in front of `port` that records every byte the server sends; returns its port.
pub async fn recording_proxy(port: u16, record: Arc<Mutex<Vec<u8>>>) -> u16 {
    let (listener, front) = bind_loopback().await;
    tokio::spawn(async move {
        while let Ok((down, _)) = listener.accept().await {
            let up = TcpStream::connect(("127.0.0.1", port))
                .await
                .expect("reach server");
            let (mut dr, mut dw) = down.into_split();
            let (mut ur, mut uw) = up.into_split();
            tokio::spawn(async move {
                let _ = tokio::io::copy(&mut dr, &mut uw).await;
            });
            let record = record.clone();
            tokio::spawn(async move {
                let mut buf = [0u8; 4096];
                while let Ok(n) = ur.read(&mut buf).await {
                    if n == 0 {
                        break;
                    }
                    record.lock().expect("record").extend_from_slice(&buf[..n]);
                    if dw.write_all(&buf[..n]).await.is_err() {
                        break;
                    }
                }
            });
        }
    });
    front
}

/// A pose with the tool pointing down, coordinates scaled by `per_metre` (1000 for mm).
pub fn down(p: [f64; 3], per_metre: f64) -> Pose {
    Pose::new(
        Point::new(p[0] * per_metre, p[1] * per_metre, p[2] * per_metre),
        Vector::new(1.0, 0.0, 0.0),
        Vector::new(0.0, 0.0, -1.0),
    )
}

/// A MoveTo command.
pub fn move_to(p: [f64; 3], per_metre: f64) -> CrclCommand {
    CrclCommand::MoveTo {
        move_straight: true,
        end_position: down(p, per_metre),
    }
}

/// Run a command and expect Done.
pub async fn ok(c: &mut CrclClient, cmd: CrclCommand) {
    let name = cmd.type_name();
    if let Err(e) = c.execute(cmd, TIMEOUT).await {
        panic!("{name} failed: {e}");
    }
}

/// Run a command and expect CRCL_Error; returns the StateDescription.
pub async fn fails(c: &mut CrclClient, cmd: CrclCommand) -> String {
    match c.execute(cmd, TIMEOUT).await {
        Err(CrclError::CommandFailed { description, .. }) => description,
        other => panic!("expected CRCL_Error, got {other:?}"),
    }
}

/// Where vision sees an object, metres.
pub fn seen(cell: &SimCell, name: &str) -> [f64; 3] {
    let q = LocateQuery {
        name: Some(name.into()),
        ..LocateQuery::default()
    };
    let found = cell.vision().locate(&q).expect("vision answers");
    assert_eq!(found.len(), 1, "vision sees {name} once");
    found[0].pose.point
}

/// The top centre of an object (where the tool meets it), from vision and the SKU height.
pub fn above(p: [f64; 3], height: f64) -> [f64; 3] {
    [p[0], p[1], p[2] + height]
}

/// After InitCanon: leave the tray gripper in its holder and take the part gripper.
pub async fn take_part_gripper(c: &mut CrclClient, cell: &SimCell) {
    ok(c, move_to(seen(cell, "tray_gripper_holder"), 1.0)).await;
    ok(c, CrclCommand::OpenToolChanger).await;
    ok(c, move_to(seen(cell, "part_gripper_holder"), 1.0)).await;
    ok(c, CrclCommand::CloseToolChanger).await;
}
