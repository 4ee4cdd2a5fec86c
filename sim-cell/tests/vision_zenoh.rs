//! The vision queryable over Zenoh: two loopback peers, prost messages, the cell's key.

mod common;

use common::*;
use sim_cell::faults::{Blackout, FaultPlan, PartChoice};
use sim_cell::net::vision::serve_vision;
use std::time::Duration;
use wire::msg::{self, VisionQuery, VisionReply, vision_query::Query};

async fn ask(session: &zenoh::Session, key: &str, q: &VisionQuery) -> VisionReply {
    // Routing between freshly connected peers takes a moment: retry until the queryable answers.
    for _ in 0..200 {
        let replies = session.get(key).payload(msg::encode(q)).await.expect("get");
        if let Ok(reply) = replies.recv_async().await {
            let sample = reply.into_result().expect("an Ok reply");
            return msg::decode_payload(sample.payload()).expect("a VisionReply");
        }
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    panic!("the vision queryable never answered on {key}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn vision_answers_over_zenoh_on_the_cell_key() {
    let cell = cell(FaultPlan {
        faulty_parts: PartChoice {
            names: vec!["part_a_2".into()],
            probability: 0.0,
        },
        vision_blackouts: vec![Blackout {
            from: 5.0,
            until: 6.0,
        }],
        ..FaultPlan::default()
    });
    let (server, endpoint) = test_peers::bus::listener().await;
    let client = test_peers::bus::connector(&endpoint).await;
    let key = wire::FleetKeys::new("test")
        .expect("fleet")
        .cell_vision("cell-1")
        .expect("key");
    let _q = serve_vision(&server, &key, cell.vision())
        .await
        .expect("declare");

    let locate = VisionQuery {
        query: Some(Query::Locate(msg::Locate {
            target: Some(msg::locate::Target::Sku("stock_keeping_unit_part_a".into())),
            region: None,
        })),
    };
    let reply = ask(&client, &key, &locate).await;
    assert_eq!(reply.error, "");
    let names: Vec<&str> = reply.objects.iter().map(|o| o.name.as_str()).collect();
    assert_eq!(names, ["part_a_1", "part_a_2"]);
    let p = reply.objects[0]
        .pose
        .as_ref()
        .and_then(|p| p.point.as_ref())
        .expect("pose");
    assert!((p.x - 5.659).abs() < 1e-9);

    let quality = VisionQuery {
        query: Some(Query::QualityCheck(msg::QualityCheck {
            object: "part_a_2".into(),
        })),
    };
    let check = ask(&client, &key, &quality).await.check.expect("a check");
    assert!(!check.passed, "{}", check.detail);

    let orient = VisionQuery {
        query: Some(Query::OrientationCheck(msg::OrientationCheck {
            object: "part_a_1".into(),
            expected_z_axis: None,
            tolerance_rad: 0.0,
        })),
    };
    assert!(
        ask(&client, &key, &orient)
            .await
            .check
            .expect("a check")
            .passed
    );

    let touching = VisionQuery {
        query: Some(Query::InContactWith(msg::InContactWith {
            object: "part_a_1".into(),
        })),
    };
    let reply = ask(&client, &key, &touching).await;
    let names: Vec<&str> = reply.objects.iter().map(|o| o.name.as_str()).collect();
    assert_eq!(names, ["part_a_tray"]);

    let unknown = VisionQuery {
        query: Some(Query::QualityCheck(msg::QualityCheck {
            object: "no_such_part".into(),
        })),
    };
    assert!(
        ask(&client, &key, &unknown)
            .await
            .error
            .contains("no_such_part")
    );

    // Into the blackout: the sim clock only moves with the sim (instant time).
    cell.clock().advance(5.5);
    let dark = ask(&client, &key, &locate).await;
    assert!(dark.blackout && dark.objects.is_empty());
    assert_eq!(dark.timestamp_ms, 5500);
}
