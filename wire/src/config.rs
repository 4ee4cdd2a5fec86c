//! Building a `zenoh::Config` from a file and flags, and the loopback config tests use.
//!
//! One host, no flags: as ROS 2's Zenoh middleware (rmw_zenoh) does, one router per host on
//! [`HOST_ROUTER`] (`kitfleet kb serve` or `kitfleet router`), and every other process its
//! client ([`HostRole`], [`ZenohArgs::to_config_as`]). Several hosts: each process connects to
//! a router with explicit endpoints; see the crate README for the topology.

use std::fmt;
use std::path::PathBuf;
use std::str::FromStr;

use crate::error::WireError;

/// A Zenoh node's role.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Mode {
    /// Talks directly to other peers; the default, and what one host needs.
    #[default]
    Peer,
    /// Talks only through one router or peer it connects to.
    Client,
    /// Routes between peers and clients, and between sites.
    Router,
}

impl Mode {
    /// The name Zenoh's config uses.
    pub fn as_str(self) -> &'static str {
        match self {
            Mode::Peer => "peer",
            Mode::Client => "client",
            Mode::Router => "router",
        }
    }
}

impl fmt::Display for Mode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// A mode name that is not `peer`, `client` or `router`.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown zenoh mode {0:?}: expected peer, client or router")]
pub struct UnknownMode(pub String);

impl FromStr for Mode {
    type Err = UnknownMode;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "peer" => Ok(Mode::Peer),
            "client" => Ok(Mode::Client),
            "router" => Ok(Mode::Router),
            _ => Err(UnknownMode(s.to_string())),
        }
    }
}

/// Where the host's router listens and every other process connects when no flag says
/// otherwise: rmw_zenoh's convention, so that processes started by hand on one host meet.
pub const HOST_ROUTER: &str = "tcp/localhost:7447";

/// The environment variable that moves the host's router (e.g. `tcp/127.0.0.1:17447`), for a
/// second fleet on one host or a test that must not take 7447.
pub const HOST_ROUTER_ENV: &str = "KITFLEET_ROUTER";

/// The host router's endpoint: `$KITFLEET_ROUTER`, else [`HOST_ROUTER`].
pub fn host_router() -> String {
    std::env::var(HOST_ROUTER_ENV)
        .ok()
        .filter(|e| !e.trim().is_empty())
        .unwrap_or_else(|| HOST_ROUTER.to_string())
}

/// What a process is on its host when no endpoint flag, mode or config file is given.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HostRole {
    /// The host's router, listening on [`host_router`] (kb-store, `kitfleet router`).
    Router,
    /// A client of the host's router (every other command).
    Client,
}

/// The Zenoh settings a kitfleet command takes; the binary maps its global flags onto this.
///
/// Flags override the file: a `mode` or a non-empty endpoint list replaces the file's value.
/// Zenoh's largest message is [`crate::limits::MAX_MESSAGE_SIZE`] unless the file sets
/// `transport/link/rx/max_message_size` to another value than Zenoh's default (1 GiB).
/// Timestamping is always turned on: zenoh-ext's `AdvancedPublisher` cache (the late-joiner
/// skill history) refuses to start without it, and peers and clients default to off.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct ZenohArgs {
    /// `--mode`; `None` keeps the file's mode, or peer without a file.
    pub mode: Option<Mode>,
    /// `--listen ENDPOINT`s, e.g. `tcp/0.0.0.0:7447`.
    pub listen: Vec<String>,
    /// `--connect ENDPOINT`s, e.g. `tcp/10.0.0.1:7447`.
    pub connect: Vec<String>,
    /// `--zenoh-config FILE` (JSON5, Zenoh's own format).
    pub config_file: Option<PathBuf>,
    /// `--multicast`: turn multicast scouting on. Without it, scouting stays off unless the
    /// file turns it on: the fleet uses explicit endpoints so fleets and tests never mix.
    pub multicast: bool,
}

impl ZenohArgs {
    /// True when no flag or file says how to reach the fleet, so the host default applies.
    pub fn is_unset(&self) -> bool {
        self.mode.is_none()
            && self.listen.is_empty()
            && self.connect.is_empty()
            && self.config_file.is_none()
            && !self.multicast
    }

    /// The settings of `role` on this host: the router on [`host_router`], or its client.
    pub fn host_default(role: HostRole) -> ZenohArgs {
        let endpoint = vec![host_router()];
        match role {
            HostRole::Router => ZenohArgs {
                mode: Some(Mode::Router),
                listen: endpoint,
                ..ZenohArgs::default()
            },
            HostRole::Client => ZenohArgs {
                mode: Some(Mode::Client),
                connect: endpoint,
                ..ZenohArgs::default()
            },
        }
    }

    /// The config these settings describe, or, when they are unset, the host default of
    /// `role`.
    pub fn to_config_as(&self, role: HostRole) -> Result<zenoh::Config, WireError> {
        if self.is_unset() {
            Self::host_default(role).to_config()
        } else {
            self.to_config()
        }
    }

    /// The endpoints a client of these settings would connect to, for messages.
    pub fn connect_endpoints(&self, role: HostRole) -> Vec<String> {
        if self.is_unset() {
            Self::host_default(role).connect
        } else {
            self.connect.clone()
        }
    }

    /// The Zenoh config these settings describe.
    pub fn to_config(&self) -> Result<zenoh::Config, WireError> {
        let mut config = match &self.config_file {
            Some(path) => zenoh::Config::from_file(path).map_err(|source| WireError::Config {
                what: format!("reading {}", path.display()),
                source,
            })?,
            None => zenoh::Config::default(),
        };
        if let Some(mode) = self.mode {
            set(&mut config, "mode", &json(mode.as_str()))?;
        }
        let mode = self.mode.unwrap_or(Mode::Peer);
        if !self.listen.is_empty() {
            set(&mut config, "listen/endpoints", &json(self.listen.clone()))?;
        } else if self.config_file.is_none() && mode == Mode::Peer {
            // A peer listens only where told; Zenoh's default would open a random port on
            // every interface. Routers keep their default (tcp/[::]:7447).
            set(&mut config, "listen/endpoints", "[]")?;
        }
        if !self.connect.is_empty() {
            set(
                &mut config,
                "connect/endpoints",
                &json(self.connect.clone()),
            )?;
        }
        if self.multicast || self.config_file.is_none() {
            set(
                &mut config,
                "scouting/multicast/enabled",
                &json(self.multicast),
            )?;
        }
        set(&mut config, "timestamping/enabled", "true")?;
        bound_messages(&mut config)?;
        Ok(config)
    }
}

/// `tcp/127.0.0.1:<port>`.
pub fn loopback_endpoint(port: u16) -> String {
    format!("tcp/127.0.0.1:{port}")
}

/// A peer on loopback for tests and `kitfleet demo`: listens on `listen_port` if given,
/// connects to `connect`; no multicast or gossip scouting and no admin space, so that
/// parallel tests never find each other. `scouting/delay` stays at its default: with 0, a put
/// right after `open()` was lost.
pub fn loopback(listen_port: Option<u16>, connect: &[String]) -> Result<zenoh::Config, WireError> {
    let args = ZenohArgs {
        mode: Some(Mode::Peer),
        listen: listen_port.map(loopback_endpoint).into_iter().collect(),
        connect: connect.to_vec(),
        config_file: None,
        multicast: false,
    };
    let mut config = args.to_config()?;
    set(&mut config, "scouting/gossip/enabled", "false")?;
    set(&mut config, "adminspace/enabled", "false")?;
    Ok(config)
}

/// Zenoh's own default of `transport/link/rx/max_message_size`: 1 GiB.
const ZENOH_MAX_MESSAGE_SIZE: usize = 1 << 30;

/// Cap the message a link reassembles at [`crate::limits::MAX_MESSAGE_SIZE`], unless a file
/// chose another value: a site that needs larger messages says so in its file. A file that
/// sets exactly Zenoh's default cannot be told from one that sets nothing, and is capped too.
fn bound_messages(config: &mut zenoh::Config) -> Result<(), WireError> {
    let key = "transport/link/rx/max_message_size";
    let current = config
        .get_json(key)
        .ok()
        .and_then(|v| v.parse::<usize>().ok());
    if current.is_none_or(|v| v == ZENOH_MAX_MESSAGE_SIZE) {
        set(config, key, &json(crate::limits::MAX_MESSAGE_SIZE))?;
    }
    Ok(())
}

/// A JSON5 literal for `insert_json5`, quoted and escaped by serde_json.
fn json(value: impl Into<serde_json::Value>) -> String {
    value.into().to_string()
}

/// Insert a JSON5 `value` at `key`, the error naming both.
pub(crate) fn set(config: &mut zenoh::Config, key: &str, value: &str) -> Result<(), WireError> {
    config
        .insert_json5(key, value)
        .map_err(|source| WireError::Config {
            what: format!("{key} = {value}"),
            source,
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn get(config: &zenoh::Config, key: &str) -> String {
        config.get_json(key).unwrap()
    }

    #[test]
    fn loopback_listener_and_connector() {
        let listener = loopback(Some(7001), &[]).unwrap();
        assert_eq!(get(&listener, "mode"), "\"peer\"");
        assert_eq!(
            get(&listener, "listen/endpoints"),
            r#"["tcp/127.0.0.1:7001"]"#
        );
        assert_eq!(get(&listener, "scouting/multicast/enabled"), "false");
        assert_eq!(get(&listener, "scouting/gossip/enabled"), "false");
        assert_eq!(get(&listener, "adminspace/enabled"), "false");
        assert_eq!(get(&listener, "timestamping/enabled"), "true");
        assert_eq!(
            get(&listener, "transport/link/rx/max_message_size"),
            crate::limits::MAX_MESSAGE_SIZE.to_string()
        );
        let connector = loopback(None, &[loopback_endpoint(7001)]).unwrap();
        assert_eq!(get(&connector, "listen/endpoints"), "[]");
        assert_eq!(
            get(&connector, "connect/endpoints"),
            r#"["tcp/127.0.0.1:7001"]"#
        );
    }

    #[test]
    fn router_keeps_its_default_listener() {
        let args = ZenohArgs {
            mode: Some(Mode::Router),
            ..Default::default()
        };
        let config = args.to_config().unwrap();
        assert_eq!(get(&config, "mode"), "\"router\"");
        assert!(get(&config, "listen/endpoints").contains("7447"));
    }

    #[test]
    fn flags_override_the_file_and_the_file_fills_the_rest() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("zenoh.json5");
        std::fs::write(
            &file,
            r#"{ mode: "client", connect: { endpoints: ["tcp/10.0.0.1:7447"] },
                 scouting: { multicast: { enabled: true } } }"#,
        )
        .unwrap();
        let from_file = ZenohArgs {
            config_file: Some(file.clone()),
            ..Default::default()
        };
        let config = from_file.to_config().unwrap();
        assert_eq!(get(&config, "mode"), "\"client\"");
        assert_eq!(
            get(&config, "connect/endpoints"),
            r#"["tcp/10.0.0.1:7447"]"#
        );
        assert_eq!(get(&config, "scouting/multicast/enabled"), "true");
        assert_eq!(
            get(&config, "transport/link/rx/max_message_size"),
            crate::limits::MAX_MESSAGE_SIZE.to_string(),
            "a file that sets no message size gets kitfleet's"
        );
        std::fs::write(
            &file,
            r#"{ transport: { link: { rx: { max_message_size: 1048576 } } } }"#,
        )
        .unwrap();
        let config = from_file.to_config().unwrap();
        assert_eq!(
            get(&config, "transport/link/rx/max_message_size"),
            "1048576"
        );
        std::fs::write(
            &file,
            r#"{ mode: "client", connect: { endpoints: ["tcp/10.0.0.1:7447"] },
                 scouting: { multicast: { enabled: true } } }"#,
        )
        .unwrap();
        let overridden = ZenohArgs {
            mode: Some(Mode::Peer),
            connect: vec!["tcp/10.0.0.2:7447".into()],
            ..from_file
        };
        let config = overridden.to_config().unwrap();
        assert_eq!(get(&config, "mode"), "\"peer\"");
        assert_eq!(
            get(&config, "connect/endpoints"),
            r#"["tcp/10.0.0.2:7447"]"#
        );
    }

    #[test]
    fn bad_endpoint_and_missing_file_say_what() {
        let bad = ZenohArgs {
            connect: vec!["nonsense".into()],
            ..Default::default()
        };
        let err = bad.to_config().unwrap_err().to_string();
        assert!(err.contains("connect/endpoints"), "{err}");
        let missing = ZenohArgs {
            config_file: Some("/nonexistent/zenoh.json5".into()),
            ..Default::default()
        };
        let err = missing.to_config().unwrap_err().to_string();
        assert!(err.contains("/nonexistent/zenoh.json5"), "{err}");
    }

    #[test]
    fn unset_flags_take_the_host_default() {
        let unset = ZenohArgs::default();
        assert!(unset.is_unset());
        let client = unset.to_config_as(HostRole::Client).unwrap();
        assert_eq!(get(&client, "mode"), "\"client\"");
        assert_eq!(
            get(&client, "connect/endpoints"),
            format!("[{:?}]", host_router())
        );
        assert_eq!(get(&client, "scouting/multicast/enabled"), "false");
        let router = unset.to_config_as(HostRole::Router).unwrap();
        assert_eq!(get(&router, "mode"), "\"router\"");
        assert_eq!(
            get(&router, "listen/endpoints"),
            format!("[{:?}]", host_router())
        );
        // Any flag means the caller chose: the host default steps aside.
        let peer = ZenohArgs {
            mode: Some(Mode::Peer),
            ..Default::default()
        };
        assert!(!peer.is_unset());
        let config = peer.to_config_as(HostRole::Client).unwrap();
        assert_eq!(get(&config, "mode"), "\"peer\"");
        assert_eq!(get(&config, "listen/endpoints"), "[]");
    }

    #[test]
    fn mode_names_round_trip() {
        for mode in [Mode::Peer, Mode::Client, Mode::Router] {
            assert_eq!(mode.as_str().parse::<Mode>().unwrap(), mode);
        }
        assert!("gateway".parse::<Mode>().is_err());
    }
}
