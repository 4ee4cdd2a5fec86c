//! The identities of a fleet and the certificate common name (CN) each is known by: Zenoh's
//! access control matches `cert_common_names` on the CN of a link's client certificate.

use std::fmt;
use std::path::PathBuf;
use std::str::FromStr;

use crate::TrustError;

/// One identity of the fleet; its [`fmt::Display`] is its certificate's common name.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Identity {
    /// A Zenoh router holding the access-control policy (one per site), `router/<name>`.
    Router(String),
    /// kb-store: the only publisher of skills and ontology, and their signer.
    KbStore,
    /// The orchestrator: the only one that assigns kits.
    Orchestrator,
    /// A cell's agent, `cell/<id>`.
    Cell(String),
    /// A cell's sim or real vision and supply, `sim/<id>`.
    Sim(String),
    /// A person who pushes skills and orders, `operator/<name>`; signs what they push.
    Operator(String),
    /// A read-only watcher, `monitor/<name>`.
    Monitor(String),
}

/// What an identity is, without its name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Role {
    /// [`Identity::Router`].
    Router,
    /// [`Identity::KbStore`].
    KbStore,
    /// [`Identity::Orchestrator`].
    Orchestrator,
    /// [`Identity::Cell`].
    Cell,
    /// [`Identity::Sim`].
    Sim,
    /// [`Identity::Operator`].
    Operator,
    /// [`Identity::Monitor`].
    Monitor,
}

impl Identity {
    /// What this identity is.
    pub fn role(&self) -> Role {
        match self {
            Identity::Router(_) => Role::Router,
            Identity::KbStore => Role::KbStore,
            Identity::Orchestrator => Role::Orchestrator,
            Identity::Cell(_) => Role::Cell,
            Identity::Sim(_) => Role::Sim,
            Identity::Operator(_) => Role::Operator,
            Identity::Monitor(_) => Role::Monitor,
        }
    }

    /// The name after the role, for the named identities.
    pub fn name(&self) -> Option<&str> {
        match self {
            Identity::KbStore | Identity::Orchestrator => None,
            Identity::Router(n)
            | Identity::Cell(n)
            | Identity::Sim(n)
            | Identity::Operator(n)
            | Identity::Monitor(n) => Some(n),
        }
    }

    /// Whether this identity signs what it sends (skill and ontology documents, pushes).
    pub fn signs(&self) -> bool {
        matches!(self.role(), Role::KbStore | Role::Operator)
    }

    /// Its folder inside a keys directory: the CN's chunks as path components.
    pub fn relative_dir(&self) -> PathBuf {
        self.to_string().split('/').collect()
    }
}

impl fmt::Display for Identity {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Identity::Router(n) => write!(f, "router/{n}"),
            Identity::KbStore => f.write_str("kb-store"),
            Identity::Orchestrator => f.write_str("orchestrator"),
            Identity::Cell(n) => write!(f, "cell/{n}"),
            Identity::Sim(n) => write!(f, "sim/{n}"),
            Identity::Operator(n) => write!(f, "operator/{n}"),
            Identity::Monitor(n) => write!(f, "monitor/{n}"),
        }
    }
}

impl FromStr for Identity {
    type Err = TrustError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let bad = |why: &str| TrustError::InvalidIdentity {
            name: s.to_string(),
            why: why.to_string(),
        };
        match s.split_once('/') {
            None => match s {
                "kb-store" => Ok(Identity::KbStore),
                "orchestrator" => Ok(Identity::Orchestrator),
                _ => Err(bad(
                    "expected kb-store, orchestrator, or ROLE/NAME with ROLE one of router, \
                     cell, sim, operator, monitor",
                )),
            },
            Some((role, name)) => {
                wire::keys::validate_name("identity", name).map_err(|e| bad(&e.to_string()))?;
                let name = name.to_string();
                match role {
                    "router" => Ok(Identity::Router(name)),
                    "cell" => Ok(Identity::Cell(name)),
                    "sim" => Ok(Identity::Sim(name)),
                    "operator" => Ok(Identity::Operator(name)),
                    "monitor" => Ok(Identity::Monitor(name)),
                    _ => Err(bad(
                        "unknown role: expected router, cell, sim, operator or monitor",
                    )),
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_identity_reads_back_from_its_common_name() {
        for id in [
            Identity::Router("main".into()),
            Identity::KbStore,
            Identity::Orchestrator,
            Identity::Cell("cell-1".into()),
            Identity::Sim("cell-1".into()),
            Identity::Operator("alice".into()),
            Identity::Monitor("screen".into()),
        ] {
            assert_eq!(id.to_string().parse::<Identity>().unwrap(), id);
        }
    }

    #[test]
    fn names_are_single_key_chunks() {
        assert!("cell/a/b".parse::<Identity>().is_err());
        assert!("cell/*".parse::<Identity>().is_err());
        assert!("wizard/x".parse::<Identity>().is_err());
        assert!("kb".parse::<Identity>().is_err());
    }
}
