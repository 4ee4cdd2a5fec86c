//! The client side of kb-store's queryables: pushing, listing and showing skills and
//! workstation files ([`KbClient`]), and pulling plans ([`PlanClient`]).

use std::time::Duration;

use wire::{FleetKeys, WireError, msg};
use zenoh::Session;
use zenoh::query::ConsolidationMode;

use crate::error::ClientError;

/// The selector parameter in which a plan asker says how many milliseconds it waits.
pub const ASKER_WAIT_PARAM: &str = "wait_ms";

/// Every reply of a query, decoded; an error reply becomes [`ClientError::Refused`].
pub(crate) async fn query_all<M>(
    session: &Session,
    selector: &str,
    payload: Option<Vec<u8>>,
    timeout: Duration,
) -> Result<Vec<M>, ClientError>
where
    M: prost::Message + prost::Name + Default,
{
    let selector = &wire::admission::ask_as(selector, session);
    let mut get = session
        .get(selector)
        .consolidation(ConsolidationMode::None)
        .timeout(timeout);
    if let Some(p) = payload {
        get = get.payload(p);
    }
    let replies = get
        .await
        .map_err(|e| WireError::zenoh(format!("get {selector}"), e))?;
    let mut out = Vec::new();
    while let Ok(reply) = replies.recv_async().await {
        match reply.result() {
            Ok(sample) => out.push(msg::decode_payload(sample.payload())?),
            Err(err) => {
                return Err(ClientError::Refused {
                    key: selector.to_string(),
                    reason: err
                        .payload()
                        .try_to_string()
                        .map_or_else(|_| "an undecodable error".to_string(), |s| s.into_owned()),
                });
            }
        }
    }
    Ok(out)
}

/// The first reply of a query, or [`ClientError::NoReply`].
async fn query_one<M>(
    session: &Session,
    selector: &str,
    payload: Option<Vec<u8>>,
    timeout: Duration,
) -> Result<M, ClientError>
where
    M: prost::Message + prost::Name + Default,
{
    query_all(session, selector, payload, timeout)
        .await?
        .into_iter()
        .next()
        .ok_or_else(|| ClientError::NoReply {
            key: selector.to_string(),
        })
}

/// First pause before a push whose query ended at once with no reply is sent again.
const PUSH_RETRY_PAUSE: Duration = Duration::from_millis(100);
/// Longest pause between such retries.
const PUSH_RETRY_PAUSE_MAX: Duration = Duration::from_secs(1);

/// [`query_one`] for pushes, asked again while it ends with no reply before `timeout`.
///
/// A query that ends with no reply well inside its timeout was routed to no queryable: even
/// after kb-store's liveliness token is seen, a fresh session's first push did so about one
/// run in twenty (the console's tests, a CLI push after a session of kb-store's identity came
/// and went). Nothing was stored then, and a push is idempotent anyway (a document identical
/// to the current version stores nothing), so it is sent again. A slow kb-store is not: its
/// query runs to the timeout, and that ends it.
async fn push_query<M>(
    session: &Session,
    selector: &str,
    payload: Vec<u8>,
    timeout: Duration,
) -> Result<M, ClientError>
where
    M: prost::Message + prost::Name + Default,
{
    let deadline = std::time::Instant::now() + timeout;
    let mut pause = PUSH_RETRY_PAUSE;
    loop {
        let left = deadline.saturating_duration_since(std::time::Instant::now());
        match query_one(session, selector, Some(payload.clone()), left).await {
            Err(ClientError::NoReply { .. }) if std::time::Instant::now() + pause < deadline => {
                tracing::debug!("{selector}: no queryable answered; asking again in {pause:?}");
                tokio::time::sleep(pause).await;
                pause = (pause * 2).min(PUSH_RETRY_PAUSE_MAX);
            }
            done => return done,
        }
    }
}

/// Pushes, lists and shows skills through kb-store's queryables.
#[derive(Clone)]
pub struct KbClient {
    session: Session,
    keys: FleetKeys,
    timeout: Duration,
}

impl KbClient {
    /// A client of the fleet `keys` names, waiting up to 10 s for each answer.
    pub fn new(session: Session, keys: FleetKeys) -> Self {
        KbClient {
            session,
            keys,
            timeout: Duration::from_secs(10),
        }
    }

    /// The same client with another answer timeout.
    pub fn with_timeout(self, timeout: Duration) -> Self {
        KbClient { timeout, ..self }
    }

    /// Wait for kb-store's liveliness token, and return what is left of the answer timeout.
    ///
    /// A fresh session's first query can go out before it has heard of kb-store's queryables
    /// and end with no reply; kb-store declares its token after its queryables, so once the
    /// token is seen they are known.
    async fn kb_alive(&self, key: &str) -> Result<Duration, ClientError> {
        let started = std::time::Instant::now();
        match wire::session::wait_for_alive(&self.session, &self.keys.alive_kb(), self.timeout)
            .await
        {
            Ok(()) => Ok(self
                .timeout
                .saturating_sub(started.elapsed())
                .max(Duration::from_millis(500))),
            Err(WireError::Timeout { .. }) => Err(ClientError::NoReply {
                key: key.to_string(),
            }),
            Err(e) => Err(e.into()),
        }
    }

    /// Push documents: the reply says which versions are live, or every validation error.
    pub async fn push(&self, push: &msg::SkillPush) -> Result<msg::SkillPushReply, ClientError> {
        let key = self.keys.push();
        let timeout = self.kb_alive(&key).await?;
        push_query(&self.session, &key, msg::encode(push), timeout).await
    }

    /// The current version of every skill, by name.
    pub async fn list(&self) -> Result<Vec<msg::SkillDocument>, ClientError> {
        let key = self.keys.skills_all();
        let timeout = self.kb_alive(&key).await?;
        let mut docs: Vec<msg::SkillDocument> =
            query_all(&self.session, &key, None, timeout).await?;
        docs.sort_by(|a, b| a.name.cmp(&b.name));
        Ok(docs)
    }

    /// One skill: the current version, or version `version`; `None` when there is none.
    pub async fn show(
        &self,
        name: &str,
        version: Option<u64>,
    ) -> Result<Option<msg::SkillDocument>, ClientError> {
        let key = self.keys.skill(name).map_err(WireError::from)?;
        let selector = match version {
            Some(v) => format!("{key}?version={v}"),
            None => key,
        };
        let docs: Vec<msg::SkillDocument> =
            query_all(&self.session, &selector, None, self.timeout).await?;
        Ok(docs.into_iter().next())
    }

    /// Every version of one skill, oldest first.
    pub async fn versions(&self, name: &str) -> Result<Vec<msg::SkillDocument>, ClientError> {
        let key = self.keys.skill(name).map_err(WireError::from)?;
        let mut docs: Vec<msg::SkillDocument> = query_all(
            &self.session,
            &format!("{key}?version=all"),
            None,
            self.timeout,
        )
        .await?;
        docs.sort_by_key(|d| d.version);
        Ok(docs)
    }
}

/// The ontology side of [`KbClient`]: workstation models and kit designs.
impl KbClient {
    /// Push workstation files: the reply holds the versions now live, or every error.
    pub async fn push_ontology(
        &self,
        push: &msg::OntologyPush,
    ) -> Result<msg::OntologyPushReply, ClientError> {
        let key = self.keys.ontology_push();
        let timeout = self.kb_alive(&key).await?;
        push_query(&self.session, &key, msg::encode(push), timeout).await
    }

    /// The current version of every workstation document, by name.
    pub async fn ontology_list(&self) -> Result<Vec<msg::OntologyDocument>, ClientError> {
        let key = self.keys.ontology_workstations();
        let timeout = self.kb_alive(&key).await?;
        let mut docs: Vec<msg::OntologyDocument> =
            query_all(&self.session, &key, None, timeout).await?;
        docs.sort_by(|a, b| a.name.cmp(&b.name));
        Ok(docs)
    }

    /// One workstation document: the current version, or version `version`.
    pub async fn ontology_show(
        &self,
        name: &str,
        version: Option<u64>,
    ) -> Result<Option<msg::OntologyDocument>, ClientError> {
        let key = self
            .keys
            .ontology_workstation(name)
            .map_err(WireError::from)?;
        let selector = match version {
            Some(v) => format!("{key}?version={v}"),
            None => key,
        };
        let docs: Vec<msg::OntologyDocument> =
            query_all(&self.session, &selector, None, self.timeout).await?;
        Ok(docs.into_iter().next())
    }
}

/// Pulls plans from kb-store's `kb/plans/<kit-design>` queryable.
#[derive(Clone)]
pub struct PlanClient {
    session: Session,
    keys: FleetKeys,
    timeout: Duration,
}

impl PlanClient {
    /// A plan client of the fleet `keys` names; it waits up to 180 s, as planning on demand
    /// can take that long.
    pub fn new(session: Session, keys: FleetKeys) -> Self {
        PlanClient {
            session,
            keys,
            timeout: Duration::from_secs(180),
        }
    }

    /// The same client with another answer timeout.
    pub fn with_timeout(self, timeout: Duration) -> Self {
        PlanClient { timeout, ..self }
    }

    /// Ask for a plan; a reply whose `error` is set becomes [`ClientError::Refused`].
    pub async fn plan(&self, request: &msg::PlanRequest) -> Result<msg::PlanReply, ClientError> {
        let key = self
            .keys
            .plan(&request.kit_design)
            .map_err(WireError::from)?;
        // kb-store cancels the plan job once this wait is over: nobody is left to read it.
        let selector = format!("{key}?{}={}", ASKER_WAIT_PARAM, self.timeout.as_millis());
        let reply: msg::PlanReply = query_one(
            &self.session,
            &selector,
            Some(msg::encode(request)),
            self.timeout,
        )
        .await?;
        if reply.error.is_empty() {
            Ok(reply)
        } else {
            Err(ClientError::Refused {
                key,
                reason: reply.error,
            })
        }
    }

    /// Ask for a plan for `design` from the cell's workstation, under the cell's skill set
    /// (`skill_set_hash`; empty means kb-store's current set).
    pub async fn plan_for_workstation(
        &self,
        cell: &str,
        design: &str,
        workstation_xml: &str,
        skill_set_hash: &str,
    ) -> Result<msg::PlanReply, ClientError> {
        self.plan(&msg::PlanRequest {
            kit_design: design.to_string(),
            cell: cell.to_string(),
            state: Some(msg::plan_request::State::WorkstationXml(
                workstation_xml.to_string(),
            )),
            skill_set_hash: skill_set_hash.to_string(),
        })
        .await
    }
}
