//! The sim's CRCL server survives running out of file descriptors, the issue's "1,011 idle
//! connections under an open-file limit of 1024": accepting fails with EMFILE, the server
//! waits it out, and a fresh client is served once descriptors are free again. Its own test
//! binary, since it lowers the whole process's open-file limit.

mod common;

use common::*;
use crcl::CrclCommand;
use sim_cell::FaultPlan;
use sim_cell::net::crcl::ServeConfig;
use std::time::Duration;
use tokio::net::TcpStream;

/// Descriptors the process may open beyond those it holds now.
const HEADROOM: u64 = 64;

/// Lower the soft open-file limit to what is open now plus `headroom`.
fn limit_open_files(headroom: u64) {
    let open = std::fs::read_dir("/proc/self/fd")
        .expect("/proc/self/fd")
        .count() as u64;
    let mut limit = libc::rlimit {
        rlim_cur: 0,
        rlim_max: 0,
    };
    // SAFETY: getrlimit/setrlimit only read and write the struct passed.
    unsafe {
        assert_eq!(libc::getrlimit(libc::RLIMIT_NOFILE, &mut limit), 0);
        limit.rlim_cur = (open + headroom).min(limit.rlim_max);
        assert_eq!(libc::setrlimit(libc::RLIMIT_NOFILE, &limit), 0);
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn running_out_of_file_descriptors_does_not_stop_the_server() {
    let cell = cell(FaultPlan::default());
    let (listener, port) = bind_loopback().await;
    // A cap above the limit, so that accepting itself runs out of descriptors.
    let config = ServeConfig {
        max_clients: 10_000,
        idle_timeout: None,
    };
    tokio::spawn(sim_cell::net::crcl::serve_with(listener, cell, config));
    limit_open_files(HEADROOM);

    let mut idle = Vec::new();
    let exhausted = loop {
        match TcpStream::connect(("127.0.0.1", port)).await {
            Ok(s) => idle.push(s),
            Err(e) => break e,
        }
        assert!(idle.len() < 10 * HEADROOM as usize, "the limit never bit");
    };
    assert_eq!(exhausted.raw_os_error(), Some(libc::EMFILE), "{exhausted}");
    // Let the server hit EMFILE on the connections still queued, and back off a few times.
    tokio::time::sleep(Duration::from_millis(500)).await;
    drop(idle);

    let mut c = tokio::time::timeout(TIMEOUT, async {
        loop {
            match crcl::CrclClient::connect(("127.0.0.1", port)).await {
                Ok(c) => return c,
                Err(_) => tokio::time::sleep(Duration::from_millis(20)).await,
            }
        }
    })
    .await
    .expect("the server accepts again");
    assert!(c.status().await.expect("status").pose_status.is_some());
    ok(&mut c, CrclCommand::InitCanon).await;
    ok(&mut c, CrclCommand::Dwell { dwell_time: 0.1 }).await;
}
