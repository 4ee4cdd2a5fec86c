//! Mutual TLS on every link, and the access-control policy a router enforces.
//!
//! [`secure`] turns a config built by [`crate::config`] into one whose only link protocol is
//! TLS: every `tcp/` endpoint becomes `tls/` on the same address, both ends present a
//! certificate of the fleet's CA (`enable_mtls`), and a client checks that the router's
//! certificate names the host it dialled. A router given a policy enforces it per link on
//! the client certificate's common name (Zenoh's `cert_common_names`).

use std::path::PathBuf;

use serde_json::Value;

use crate::config::set;
use crate::error::WireError;

/// One identity's files for mutual TLS.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TlsFiles {
    /// The fleet CA's certificate: the only root a link trusts.
    pub ca: PathBuf,
    /// The identity's certificate.
    pub cert: PathBuf,
    /// The identity's private key.
    pub key: PathBuf,
}

/// Make every link of `config` mutual TLS with `tls`, and enforce `access_control` (the
/// `access_control` section of a router's config) when given.
pub fn secure(
    config: &mut zenoh::Config,
    tls: &TlsFiles,
    access_control: Option<&Value>,
) -> Result<(), WireError> {
    for key in ["listen/endpoints", "connect/endpoints"] {
        if let Some(endpoints) = get(config, key) {
            set(config, key, &as_tls(endpoints).to_string())?;
        }
    }
    set(config, "transport/link/protocols", r#"["tls"]"#)?;
    let path = |p: &PathBuf| Value::from(p.display().to_string()).to_string();
    let tls_key = |k: &str| format!("transport/link/tls/{k}");
    set(config, &tls_key("root_ca_certificate"), &path(&tls.ca))?;
    set(config, &tls_key("listen_certificate"), &path(&tls.cert))?;
    set(config, &tls_key("listen_private_key"), &path(&tls.key))?;
    set(config, &tls_key("connect_certificate"), &path(&tls.cert))?;
    set(config, &tls_key("connect_private_key"), &path(&tls.key))?;
    set(config, &tls_key("enable_mtls"), "true")?;
    set(config, &tls_key("verify_name_on_connect"), "true")?;
    if let Some(acl) = access_control {
        set(config, "access_control", &acl.to_string())?;
    }
    Ok(())
}

/// `tcp/HOST:PORT` as `tls/HOST:PORT`, anywhere in an endpoint list or a per-mode map.
fn as_tls(value: Value) -> Value {
    match value {
        Value::String(s) => match s.strip_prefix("tcp/") {
            Some(rest) => Value::String(format!("tls/{rest}")),
            None => Value::String(s),
        },
        Value::Array(items) => Value::Array(items.into_iter().map(as_tls).collect()),
        Value::Object(map) => Value::Object(map.into_iter().map(|(k, v)| (k, as_tls(v))).collect()),
        other => other,
    }
}

fn get(config: &zenoh::Config, key: &str) -> Option<Value> {
    serde_json::from_str(&config.get_json(key).ok()?).ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tcp_endpoints_become_tls() {
        let mut config =
            crate::config::loopback(Some(7001), &["tcp/127.0.0.1:7002".into()]).unwrap();
        let files = TlsFiles {
            ca: "/k/ca.pem".into(),
            cert: "/k/c/cert.pem".into(),
            key: "/k/c/key.pem".into(),
        };
        secure(&mut config, &files, None).unwrap();
        assert!(
            config
                .get_json("listen/endpoints")
                .unwrap()
                .contains("tls/127.0.0.1:7001")
        );
        assert!(
            config
                .get_json("connect/endpoints")
                .unwrap()
                .contains("tls/127.0.0.1:7002")
        );
        assert_eq!(
            config.get_json("transport/link/tls/enable_mtls").unwrap(),
            "true"
        );
    }
}
