//! The Zenoh access-control policy the fleet's routers enforce, generated from the roster.
//!
//! Zenoh checks each message on the router's side of a link, against the subject the link
//! authenticated as (its client certificate's CN). `default_permission` is deny, so an
//! identity may do only what its role grants below, and a revoked or unknown one nothing:
//!
//! | role | puts | answers queries on | asks | liveliness token |
//! | --- | --- | --- | --- | --- |
//! | kb-store | `kb/skills/**`, `kb/ontology/**` | `kb/**` | `kb/**` | `alive/kb` |
//! | orchestrator | `cells/*/orders` | `orchestrator/**` | `kb/**` | `alive/orchestrator` |
//! | cell X | `cells/X/{status,events,acks,kits}` | | `kb/**`, `cells/X/{vision,supply}` | `alive/cell/X` |
//! | sim X | | `cells/X/{vision,supply}` | | |
//! | operator | | | `kb/**`, `orchestrator/**` | |
//! | monitor | | | `kb/skills/**`, `kb/ontology/workstations/*`, `orchestrator/{kits,cells}` | |
//! | router (another site) | everything | everything | everything | everything |
//!
//! Every identity on the roster may subscribe to the fleet's keys and watch its liveliness:
//! what crosses the bus is readable by the fleet, and by nobody else (no certificate from
//! the fleet's CA, no link).

use serde_json::{Value, json};
use wire::FleetKeys;

use crate::identity::Identity;
use crate::roster::Roster;

/// What a rule lets a subject do on some keys.
struct Grant {
    what: &'static str,
    messages: &'static [&'static str],
    flows: &'static [&'static str],
    keys: Vec<String>,
}

/// Put on `keys` (and see the matching subscribers, which publishers ask Zenoh about).
fn publish(keys: Vec<String>) -> [Grant; 2] {
    [
        grant("put", &["put"], &["ingress"], keys.clone()),
        grant(
            "see-subscribers",
            &["declare_subscriber"],
            &["egress"],
            keys,
        ),
    ]
}

/// Declare a queryable on `keys`, receive their queries and reply.
fn serve(keys: Vec<String>) -> [Grant; 2] {
    [
        grant(
            "serve",
            &["declare_queryable", "reply"],
            &["ingress"],
            keys.clone(),
        ),
        grant("receive-queries", &["query"], &["egress"], keys),
    ]
}

/// Query `keys` and receive the replies.
fn ask(keys: Vec<String>) -> [Grant; 2] {
    [
        grant("ask", &["query"], &["ingress"], keys.clone()),
        grant("receive-replies", &["reply"], &["egress"], keys),
    ]
}

/// Hold a liveliness token on `key`.
fn token(key: String) -> Grant {
    grant("alive", &["liveliness_token"], &["ingress"], vec![key])
}

/// Read the fleet: subscribe to everything and watch liveliness; and see every declared
/// subscriber and queryable, because a publisher sends only where Zenoh has told it a
/// subscriber matches (a wildcard one such as `cells/*/status` included), and a querier only
/// where a queryable does.
fn read(keys: &FleetKeys) -> [Grant; 4] {
    let all = vec![keys.all()];
    [
        grant(
            "see-declarations",
            &["declare_subscriber", "declare_queryable"],
            &["egress"],
            all.clone(),
        ),
        grant(
            "subscribe",
            &["declare_subscriber"],
            &["ingress"],
            all.clone(),
        ),
        grant(
            "receive",
            &["put", "liveliness_token", "reply"],
            &["egress"],
            all.clone(),
        ),
        grant(
            "watch-liveliness",
            &["declare_liveliness_subscriber", "liveliness_query"],
            &["ingress"],
            all,
        ),
    ]
}

fn grant(
    what: &'static str,
    messages: &'static [&'static str],
    flows: &'static [&'static str],
    keys: Vec<String>,
) -> Grant {
    Grant {
        what,
        messages,
        flows,
        keys,
    }
}

const ALL_MESSAGES: &[&str] = &[
    "put",
    "delete",
    "declare_subscriber",
    "query",
    "declare_queryable",
    "reply",
    "liveliness_token",
    "declare_liveliness_subscriber",
    "liveliness_query",
];

/// What `identity` may do in the fleet of `keys`.
fn grants(identity: &Identity, keys: &FleetKeys) -> Vec<Grant> {
    let p = keys.prefix();
    let k = |rest: &str| format!("{p}/{rest}");
    let mut g: Vec<Grant> = read(keys).into_iter().collect();
    match identity {
        Identity::Router(_) => g.push(grant(
            "route",
            ALL_MESSAGES,
            &["ingress", "egress"],
            vec![keys.all()],
        )),
        Identity::KbStore => {
            g.extend(publish(vec![k("kb/skills/**"), k("kb/ontology/**")]));
            g.extend(serve(vec![k("kb/**")]));
            g.extend(ask(vec![k("kb/**")]));
            g.push(token(k("alive/kb")));
        }
        Identity::Orchestrator => {
            g.extend(publish(vec![k("cells/*/orders")]));
            g.extend(serve(vec![k("orchestrator/**")]));
            g.extend(ask(vec![k("kb/**")]));
            g.push(token(k("alive/orchestrator")));
        }
        Identity::Cell(c) => {
            let own = |what: &str| k(&format!("cells/{c}/{what}"));
            g.extend(publish(
                ["status", "events", "acks", "kits"].map(own).to_vec(),
            ));
            g.extend(ask(vec![k("kb/**"), own("vision"), own("supply")]));
            g.push(token(k(&format!("alive/cell/{c}"))));
        }
        Identity::Sim(c) => {
            let own = |what: &str| k(&format!("cells/{c}/{what}"));
            g.extend(serve(vec![own("vision"), own("supply")]));
        }
        Identity::Operator(_) => g.extend(ask(vec![k("kb/**"), k("orchestrator/**")])),
        Identity::Monitor(_) => g.extend(ask(vec![
            k("kb/skills/**"),
            k("kb/ontology/workstations/*"),
            k("orchestrator/kits"),
            k("orchestrator/cells"),
        ])),
    }
    g
}

/// The `access_control` section of a router's Zenoh config for the fleet of `roster`.
pub fn access_control(roster: &Roster) -> Result<Value, wire::KeyError> {
    let keys = FleetKeys::new(&roster.fleet)?;
    let mut rules = Vec::new();
    let mut subjects = Vec::new();
    let mut policies = Vec::new();
    for identity in roster.identities() {
        let cn = identity.to_string();
        let subject = format!("subject {cn}");
        subjects.push(json!({ "id": subject, "cert_common_names": [cn] }));
        let mut ids = Vec::new();
        for (n, g) in grants(&identity, &keys).into_iter().enumerate() {
            let id = format!("{cn}: {} {n}", g.what);
            rules.push(json!({
                "id": id,
                "permission": "allow",
                "messages": g.messages,
                "flows": g.flows,
                "key_exprs": g.keys,
            }));
            ids.push(id);
        }
        policies.push(json!({ "id": format!("policy {cn}"), "rules": ids, "subjects": [subject] }));
    }
    Ok(json!({
        "enabled": true,
        "default_permission": "deny",
        "rules": rules,
        "subjects": subjects,
        "policies": policies,
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_member_has_a_subject_and_a_policy() {
        let mut roster = Roster::new("f");
        roster.put(&Identity::Cell("c1".into()), None);
        roster.put(&Identity::Monitor("m".into()), None);
        let acl = access_control(&roster).unwrap();
        assert_eq!(acl["default_permission"], "deny");
        assert_eq!(acl["subjects"].as_array().unwrap().len(), 2);
        assert_eq!(acl["policies"].as_array().unwrap().len(), 2);
        let text = acl.to_string();
        assert!(text.contains("kitfleet/f/cells/c1/kits"));
        assert!(text.contains("kitfleet/f/alive/cell/c1"));
    }

    #[test]
    fn a_monitor_may_not_push_or_order() {
        let keys = FleetKeys::new("f").unwrap();
        let asks: Vec<String> = grants(&Identity::Monitor("m".into()), &keys)
            .into_iter()
            .filter(|g| g.flows == ["ingress"] && g.messages.contains(&"query"))
            .flat_map(|g| g.keys)
            .collect();
        for denied in [
            keys.push(),
            keys.ontology_push(),
            keys.orchestrator_orders(),
        ] {
            assert!(!asks.contains(&denied), "{denied}");
        }
        assert!(
            grants(&Identity::Monitor("m".into()), &keys)
                .iter()
                .all(|g| !(g.flows == ["ingress"] && g.messages.contains(&"put")))
        );
    }
}
