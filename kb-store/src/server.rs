//! The running kb-store: the push, skills and plans queryables and the liveliness token over
//! one Zenoh session, in front of one [`Store`].
//!
//! Ontology pushes ([`crate::ontology::apply`]) are serialised the same way, and swap the
//! plan library's goals with the catalog, so a kit design pushed is planned for at once.
//!
//! Pushes are serialised: each is checked against the set current when it starts, stored in
//! one transaction, swapped in, and only then put on the skill keys, so a query made after a
//! put always sees the version it announced. The set swapped in is built from the current
//! one and the versions just stored, not read back from SQL, and only those versions are
//! parsed: the store is read whole only at start, where it is the source of truth.

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;
use std::time::Duration;

use ontology::skill;
use tokio::sync::{Mutex, RwLock};
use tokio::task::JoinHandle;
use wire::admission::{self, GateLimits, QueryGate};
use wire::{FleetKey, FleetKeys, WireError, msg};
use zenoh::Session;
use zenoh::liveliness::LivelinessToken;
use zenoh::query::Query;

use crate::error::ServeError;
use crate::ontology::{apply, publish as ontology_publish};
use crate::plan_jobs::{self, PlanJobs, SolveHook};
use crate::plans::{self, PlanFailure, Registered};
use crate::publish;
use crate::push;
use crate::store::{NewVersion, Store, StoredSkill};
use kb_client::Catalog;
use kb_client::client::ASKER_WAIT_PARAM;
use kb_client::skillset::{ParsedDocs, VersionedSet, content_hash};

/// Skill and ontology pushes that may be in flight at once; past them a push is refused busy.
const MAX_PUSHES_IN_FLIGHT: usize = 8;

/// Settings of a kb-store.
#[derive(Debug, Clone)]
pub struct ServeOptions {
    /// How long the planner may search for one plan; also how long an asker that does not
    /// say how long it waits is taken to wait.
    pub plan_timeout: Duration,
    /// Plan jobs run at once ([`plan_jobs::default_slots`]: one per core).
    pub plan_slots: usize,
    /// Plan requests that may wait for a slot; past them the asker is told "busy".
    pub plan_queue: usize,
    /// For tests: run in each plan job's thread before the planner.
    pub solve_hook: Option<SolveHook>,
    /// In a secured fleet: pushes must be signed by an operator, and every document
    /// published is signed with kb-store's key. `None` accepts unsigned pushes (`--insecure`).
    pub trust: Option<Arc<KbTrust>>,
    /// Each queryable's bound on queries in flight and per-asker rate.
    pub admission: GateLimits,
}

/// kb-store's part in a secured fleet.
#[derive(Debug)]
pub struct KbTrust {
    /// kb-store's signing key: every skill and workstation document it publishes is sealed.
    pub seal: trust::Seal,
    /// Whose pushes are taken: the roster's operators, read again for every push so that
    /// `kitfleet keys add` and `keys revoke` count from the next one.
    pub operators: trust::Verifier,
}

impl Default for ServeOptions {
    fn default() -> Self {
        ServeOptions {
            plan_timeout: Duration::from_secs(120),
            plan_slots: plan_jobs::default_slots(),
            plan_queue: plan_jobs::DEFAULT_QUEUE,
            solve_hook: None,
            trust: None,
            admission: GateLimits::default(),
        }
    }
}

struct Inner {
    session: Session,
    keys: FleetKeys,
    store: Store,
    options: ServeOptions,
    plan_jobs: PlanJobs,
    current: RwLock<Arc<VersionedSet>>,
    /// The ontology served now, and its workstations as the plan library takes them; both
    /// swapped together on an ontology push.
    ontology: RwLock<(Arc<Catalog>, Arc<Vec<Registered>>)>,
    /// Serialises ontology pushes.
    ontology_lock: Mutex<()>,
    /// Serialises pushes, and holds the parsed documents of `current`, so that the set after
    /// a push parses only the documents it stored.
    push_lock: Mutex<ParsedDocs>,
}

/// A running kb-store; [`KbServer::stop`] undeclares everything.
pub struct KbServer {
    inner: Arc<Inner>,
    tasks: Vec<JoinHandle<()>>,
    token: LivelinessToken,
}

fn strings(errors: &[skill::SkillError]) -> Vec<String> {
    errors.iter().map(ToString::to_string).collect()
}

/// The shipped skill documents (`ontology/skills/*.xml`) as (name, xml), checked as a set.
fn shipped_sources() -> Result<Vec<NewVersion>, ServeError> {
    let docs = skill::parse_dir(&skill::shipped_dir())
        .map_err(|e| ServeError::InvalidShippedSet(strings(&e)))?;
    skill::shipped().map_err(|e| ServeError::InvalidShippedSet(strings(&e)))?;
    docs.iter()
        .map(|d| {
            let path = d.loc.file.clone();
            let xml = std::fs::read_to_string(&path).map_err(|e| {
                ServeError::InvalidShippedSet(vec![format!("{path}: cannot read: {e}")])
            })?;
            Ok(NewVersion {
                name: d.name.clone(),
                content_hash: content_hash(&xml),
                xml,
            })
        })
        .collect()
}

/// Seed an empty store with the shipped skill set, so that a fresh fleet works; a store that
/// has any skill is left alone. Returns what was stored.
pub async fn seed(store: &Store) -> Result<Vec<StoredSkill>, ServeError> {
    if !store.latest().await?.is_empty() {
        return Ok(Vec::new());
    }
    let docs = shipped_sources()?;
    let hash = kb_client::skillset::set_hash(
        docs.iter()
            .map(|d| (d.name.as_str(), d.content_hash.as_str())),
    );
    let members: Vec<(String, u64)> = docs.iter().map(|d| (d.name.clone(), 1)).collect();
    Ok(store.insert(&docs, "shipped", &hash, &members).await?)
}

/// Push every `*.xml` workstation file directly in `dir` into the store under its file stem
/// (what `kb serve --ontology DIR` does before serving), as [`apply::DIR_ORIGIN`]; all must
/// be valid or none is stored. Returns the names stored or unchanged.
pub async fn register_dir(store: &Store, dir: &Path) -> Result<Vec<String>, ServeError> {
    apply::push_dir(store, dir, apply::DIR_ORIGIN).await
}

/// The ontology as the store holds it; a store from before ontology versions has its
/// registered workstations pushed as version 1 first.
async fn load_ontology(store: &Store) -> Result<Catalog, ServeError> {
    let catalog = apply::load(store).await?;
    let legacy = store.workstations().await?;
    if !catalog.documents.is_empty() || legacy.is_empty() {
        return Ok(catalog);
    }
    let push = msg::OntologyPush {
        sources: legacy
            .into_iter()
            .map(|(name, xml)| msg::OntologySource {
                file: format!("{name}.xml"),
                xml,
            })
            .collect(),
        origin: "workstations registered before ontology versions".into(),
        cells: Vec::new(),
        ..Default::default()
    };
    match apply::apply(store, &catalog, &push).await {
        Ok(applied) => Ok((*applied.catalog).clone()),
        Err(apply::Refused::Store(e)) => Err(e.into()),
        Err(apply::Refused::Invalid(errors)) => {
            Err(ServeError::OntologyRejected(apply::error_lines(&errors)))
        }
    }
}

/// The current set as the store holds it (at start: SQL is the source of truth), its parsed
/// documents kept in `parsed`.
async fn current_set(store: &Store, parsed: &mut ParsedDocs) -> Result<VersionedSet, ServeError> {
    let latest = store.latest().await?;
    parsed
        .build(latest.iter().map(StoredSkill::to_msg))
        .map_err(|e| ServeError::InvalidStoredSet(strings(&e)))
}

/// The set after `stored` was committed on top of `current`: what [`current_set`] would read
/// back, since pushes are serialised and the store's latest versions were `current`'s before
/// this push. Built from `current`'s documents, so only the stored ones are parsed; still
/// validated whole.
fn next_set(
    current: &VersionedSet,
    stored: &[StoredSkill],
    parsed: &mut ParsedDocs,
) -> Result<VersionedSet, ServeError> {
    let mut docs = current.documents.clone();
    for skill in stored {
        docs.insert(skill.name.clone(), Arc::new(skill.to_msg()));
    }
    parsed
        .build(docs.into_values())
        .map_err(|e| ServeError::InvalidStoredSet(strings(&e)))
}

fn zenoh_err(what: String) -> impl FnOnce(zenoh::Error) -> ServeError {
    move |e| ServeError::Wire(WireError::zenoh(what, e))
}

impl KbServer {
    /// Seed the store if empty, load the current set, declare the queryables and the
    /// liveliness token `alive/kb` (last, so that whoever sees it can query at once).
    pub async fn start(
        session: Session,
        keys: FleetKeys,
        store: Store,
        options: ServeOptions,
    ) -> Result<KbServer, ServeError> {
        seed(&store).await?;
        let mut parsed = ParsedDocs::default();
        let current = current_set(&store, &mut parsed).await?;
        let catalog = load_ontology(&store).await?;
        let registered = Arc::new(plans::registered(&catalog));
        tracing::info!(
            skills = current.documents.len(),
            set = %current.hash,
            workstations = registered.len(),
            "kb-store starting"
        );
        let plan_jobs = PlanJobs::new(
            options.plan_slots,
            options.plan_queue,
            options.solve_hook.clone(),
        );
        let inner = Arc::new(Inner {
            session,
            keys,
            store,
            options,
            plan_jobs,
            current: RwLock::new(Arc::new(current)),
            ontology: RwLock::new((Arc::new(catalog), registered)),
            ontology_lock: Mutex::new(()),
            push_lock: Mutex::new(parsed),
        });
        // Pushes are applied one at a time behind the push lock; a few may wait, each holding
        // its payload (up to 16 MiB), so they get a tighter bound than the reads.
        let reads = inner.options.admission;
        let pushes = GateLimits {
            in_flight: reads.in_flight.min(MAX_PUSHES_IN_FLIGHT),
            ..reads
        };
        let tasks = vec![
            Self::serve(&inner, inner.keys.push(), pushes, Inner::on_push).await?,
            Self::serve(&inner, inner.keys.skills_all(), reads, Inner::on_skills).await?,
            Self::serve(&inner, inner.keys.plans_all(), reads, Inner::on_plan).await?,
            Self::serve(
                &inner,
                inner.keys.ontology_push(),
                pushes,
                Inner::on_ontology_push,
            )
            .await?,
            Self::serve(
                &inner,
                inner.keys.ontology_workstations(),
                reads,
                Inner::on_ontology,
            )
            .await?,
        ];
        let alive = inner.keys.alive_kb();
        let token = inner
            .session
            .liveliness()
            .declare_token(&alive)
            .await
            .map_err(zenoh_err(format!("liveliness token {alive}")))?;
        Ok(KbServer {
            inner,
            tasks,
            token,
        })
    }

    /// Declare a queryable on `key` and answer each admitted query with `handle` in its own
    /// task, so a slow plan does not hold up a push; past the gate's bounds a query is refused.
    async fn serve<F, Fut>(
        inner: &Arc<Inner>,
        key: String,
        limits: GateLimits,
        handle: F,
    ) -> Result<JoinHandle<()>, ServeError>
    where
        F: Fn(Arc<Inner>, Query) -> Fut + Send + Sync + 'static,
        Fut: std::future::Future<Output = ()> + Send + 'static,
    {
        let queryable = inner
            .session
            .declare_queryable(&key)
            .await
            .map_err(zenoh_err(format!("queryable on {key}")))?;
        let gate = QueryGate::new(key, limits);
        let inner = Arc::clone(inner);
        Ok(tokio::spawn(admission::serve(
            queryable,
            gate,
            move |query| handle(Arc::clone(&inner), query),
        )))
    }

    /// The set being served now.
    pub async fn current(&self) -> Arc<VersionedSet> {
        Arc::clone(&*self.inner.current.read().await)
    }

    /// Plan jobs running and waiting for a slot now.
    pub fn plan_load(&self) -> (usize, usize) {
        self.inner.plan_jobs.load()
    }

    /// The store behind this server.
    pub fn store(&self) -> &Store {
        &self.inner.store
    }

    /// Check and, if valid, store and publish a push (what the `kb/push` queryable does).
    pub async fn push(&self, push: &msg::SkillPush) -> msg::SkillPushReply {
        self.inner.push(push).await
    }

    /// The ontology being served now.
    pub async fn catalog(&self) -> Arc<Catalog> {
        Arc::clone(&self.inner.ontology.read().await.0)
    }

    /// Check and, if valid, store and publish workstation files (what the
    /// `kb/ontology/push` queryable does).
    pub async fn push_ontology(&self, push: &msg::OntologyPush) -> msg::OntologyPushReply {
        self.inner.push_ontology(push).await
    }

    /// Undeclare the token and queryables; the session stays open for the caller to close.
    pub async fn stop(self) {
        if let Err(e) = self.token.undeclare().await {
            tracing::warn!("undeclaring alive/kb: {e}");
        }
        for task in self.tasks {
            task.abort();
            // An aborted task ends with a cancellation error; that is the point.
            let _ = task.await;
        }
    }
}

fn rejected(errors: Vec<msg::ValidationError>) -> msg::SkillPushReply {
    msg::SkillPushReply {
        outcome: Some(msg::skill_push_reply::Outcome::Rejected(
            msg::SkillPushRejected { errors },
        )),
    }
}

fn internal(message: String) -> msg::SkillPushReply {
    rejected(vec![msg::ValidationError {
        message: format!("kb-store could not store the push: {message}"),
        ..Default::default()
    }])
}

fn ontology_refusal(message: String) -> msg::OntologyPushReply {
    msg::OntologyPushReply {
        outcome: Some(msg::ontology_push_reply::Outcome::Rejected(
            msg::OntologyPushRejected {
                errors: vec![msg::ValidationError {
                    message,
                    ..Default::default()
                }],
            },
        )),
    }
}

impl Inner {
    /// kb-store's seal, in a secured fleet.
    fn seal(&self) -> Option<&trust::Seal> {
        self.options.trust.as_deref().map(|t| &t.seal)
    }

    /// Whether a push from the bus may be applied: in a secured fleet, `check` (its signature)
    /// must pass; the refusal is logged with the signer it named.
    fn pusher(
        &self,
        check: impl FnOnce(&KbTrust) -> Result<trust::Identity, trust::TrustError>,
    ) -> Result<(), trust::TrustError> {
        let Some(t) = self.options.trust.as_deref() else {
            return Ok(());
        };
        match check(t) {
            Ok(who) => {
                tracing::info!(operator = %who, "signed push");
                Ok(())
            }
            Err(e) => {
                tracing::warn!("refusing a push: {e}");
                Err(e)
            }
        }
    }

    async fn push(&self, push: &msg::SkillPush) -> msg::SkillPushReply {
        let mut parsed = self.push_lock.lock().await;
        let current = Arc::clone(&*self.current.read().await);
        let accepted = match push::check(&current, &push.sources) {
            Ok(a) => a,
            Err(errors) => return rejected(errors),
        };
        let origin = if push.origin.is_empty() {
            "unknown"
        } else {
            push.origin.as_str()
        };
        let mut hashes: BTreeMap<&str, &str> = current
            .documents
            .iter()
            .map(|(n, d)| (n.as_str(), d.content_hash.as_str()))
            .collect();
        let mut members: Vec<(String, u64)> = current.versions().into_iter().collect();
        for new in &accepted.new {
            if hashes.insert(&new.name, &new.content_hash).is_none() {
                members.push((new.name.clone(), 0));
            }
        }
        let set_hash = kb_client::skillset::set_hash(hashes);
        let stored = if accepted.new.is_empty() {
            Vec::new()
        } else {
            match self
                .store
                .insert(&accepted.new, origin, &set_hash, &members)
                .await
            {
                Ok(s) => s,
                Err(e) => return internal(e.to_string()),
            }
        };
        if !stored.is_empty() {
            let next = match next_set(&current, &stored, &mut parsed) {
                Ok(next) => Arc::new(next),
                Err(e) => return internal(e.to_string()),
            };
            *self.current.write().await = Arc::clone(&next);
            if let Err(e) =
                publish::put_versions(&self.session, &self.keys, &stored, &next, self.seal()).await
            {
                tracing::warn!("publishing accepted skills: {e}");
            }
        }
        let now = Arc::clone(&*self.current.read().await);
        let skills = stored
            .iter()
            .map(StoredSkill::to_msg)
            .chain(
                accepted
                    .unchanged
                    .iter()
                    .filter_map(|n| now.documents.get(n).map(|d| (**d).clone())),
            )
            .map(|d| msg::SkillDocument {
                xml: String::new(),
                ..d
            })
            .collect();
        tracing::info!(origin, set = %now.hash, "push accepted");
        msg::SkillPushReply {
            outcome: Some(msg::skill_push_reply::Outcome::Accepted(
                msg::SkillPushAccepted { skills },
            )),
        }
    }

    async fn on_push(self: Arc<Self>, query: Query) {
        let reply = match query.payload().map(msg::decode_payload::<msg::SkillPush>) {
            Some(Ok(push)) => match self.pusher(|t| t.operators.skill_push(&push)) {
                Ok(()) => self.push(&push).await,
                Err(e) => rejected(vec![msg::ValidationError {
                    message: format!("push refused: {e}"),
                    ..Default::default()
                }]),
            },
            // Refused before decoding (too large) or undecodable: nothing was stored.
            Some(Err(e)) => rejected(vec![msg::ValidationError {
                message: format!("push refused: {e}"),
                ..Default::default()
            }]),
            None => internal("the query carries no SkillPush payload".into()),
        };
        if let Err(e) = query
            .reply(query.key_expr().clone(), msg::encode(&reply))
            .await
        {
            tracing::warn!("replying to a push: {e}");
        }
    }

    async fn on_skills(self: Arc<Self>, query: Query) {
        let current = Arc::clone(&*self.current.read().await);
        if let Err(e) =
            publish::answer(&query, &self.keys, &self.store, &current, self.seal()).await
        {
            tracing::warn!("answering {}: {e}", query.selector());
            if let Err(e) = query.reply_err(e).await {
                tracing::warn!("replying an error: {e}");
            }
        }
    }

    /// The set a plan request names: the current one, or an earlier one rebuilt from the
    /// versions recorded under its hash.
    async fn skills_for(&self, hash: &str) -> Result<Arc<VersionedSet>, PlanFailure> {
        let current = Arc::clone(&*self.current.read().await);
        if hash.is_empty() || hash == current.hash {
            return Ok(current);
        }
        let store_err = |e: crate::error::StoreError| PlanFailure::Store(e.to_string());
        let members = self
            .store
            .skill_set(hash)
            .await
            .map_err(store_err)?
            .ok_or_else(|| PlanFailure::UnknownSkillSet(hash.to_string()))?;
        let mut docs = Vec::new();
        for (name, version) in members {
            let doc = self
                .store
                .version(&name, version)
                .await
                .map_err(store_err)?
                .ok_or_else(|| PlanFailure::UnknownSkillSet(hash.to_string()))?;
            docs.push(doc.to_msg());
        }
        VersionedSet::build(docs).map(Arc::new).map_err(|e| {
            PlanFailure::Store(format!("stored set {hash} no longer validates: {e:?}"))
        })
    }

    async fn push_ontology(&self, push: &msg::OntologyPush) -> msg::OntologyPushReply {
        let _serialised = self.ontology_lock.lock().await;
        let current = Arc::clone(&self.ontology.read().await.0);
        let outcome = match apply::apply(&self.store, &current, push).await {
            Ok(applied) => {
                let registered = Arc::new(plans::registered(&applied.catalog));
                *self.ontology.write().await = (Arc::clone(&applied.catalog), registered);
                let changed = &applied.changed;
                if let Err(e) =
                    ontology_publish::put_documents(&self.session, &self.keys, changed, self.seal())
                        .await
                {
                    tracing::warn!("publishing accepted workstations: {e}");
                }
                tracing::info!(
                    origin = %push.origin,
                    stored = applied.reply.stored.len(),
                    designs = applied.catalog.designs.len(),
                    "ontology push accepted"
                );
                msg::ontology_push_reply::Outcome::Accepted(applied.reply)
            }
            Err(refused) => {
                msg::ontology_push_reply::Outcome::Rejected(msg::OntologyPushRejected {
                    errors: refused.errors(),
                })
            }
        };
        msg::OntologyPushReply {
            outcome: Some(outcome),
        }
    }

    async fn on_ontology_push(self: Arc<Self>, query: Query) {
        let reply = match query
            .payload()
            .map(msg::decode_payload::<msg::OntologyPush>)
        {
            Some(Ok(push)) => match self.pusher(|t| t.operators.ontology_push(&push)) {
                Ok(()) => self.push_ontology(&push).await,
                Err(e) => ontology_refusal(format!("push refused: {e}")),
            },
            Some(Err(e)) => ontology_refusal(e.to_string()),
            None => ontology_refusal("the query carries no OntologyPush payload".into()),
        };
        if let Err(e) = query
            .reply(query.key_expr().clone(), msg::encode(&reply))
            .await
        {
            tracing::warn!("replying to an ontology push: {e}");
        }
    }

    async fn on_ontology(self: Arc<Self>, query: Query) {
        let catalog = Arc::clone(&self.ontology.read().await.0);
        if let Err(e) =
            ontology_publish::answer(&query, &self.keys, &self.store, &catalog, self.seal()).await
        {
            tracing::warn!("answering {}: {e}", query.selector());
            if let Err(e) = query.reply_err(e).await {
                tracing::warn!("replying an error: {e}");
            }
        }
    }

    async fn on_plan(self: Arc<Self>, query: Query) {
        let reply = self.plan_reply(&query).await;
        if let Err(e) = query
            .reply(query.key_expr().clone(), msg::encode(&reply))
            .await
        {
            tracing::warn!("replying to a plan request: {e}");
        }
    }

    /// When the asker stops waiting: its `wait_ms`, else the plan timeout, from now.
    fn asker_deadline(&self, query: &Query) -> tokio::time::Instant {
        let wait = query
            .parameters()
            .get(ASKER_WAIT_PARAM)
            .and_then(|ms| ms.parse::<u64>().ok())
            .map_or(self.options.plan_timeout, Duration::from_millis);
        tokio::time::Instant::now() + wait
    }

    async fn plan_reply(&self, query: &Query) -> msg::PlanReply {
        let deadline = self.asker_deadline(query);
        let design = match self.keys.parse(query.key_expr().as_str()) {
            Ok(FleetKey::Plan(d)) => d,
            _ => String::new(),
        };
        let mut request = match query.payload().map(msg::decode_payload::<msg::PlanRequest>) {
            Some(Ok(r)) => r,
            Some(Err(e)) => {
                return plans::reply_error(&design, "", &PlanFailure::Problem(e.to_string()));
            }
            None => return plans::reply_error(&design, "", &PlanFailure::NoState),
        };
        if request.kit_design.is_empty() {
            request.kit_design = design;
        }
        let design = request.kit_design.clone();
        let skills = match self.skills_for(&request.skill_set_hash).await {
            Ok(s) => s,
            Err(f) => return plans::reply_error(&design, &request.skill_set_hash, &f),
        };
        let hash = skills.hash.clone();
        let registered = Arc::clone(&self.ontology.read().await.1);
        match plans::plan(
            &self.store,
            registered,
            skills,
            request,
            plans::Search {
                jobs: &self.plan_jobs,
                timeout: self.options.plan_timeout,
                deadline,
            },
        )
        .await
        {
            Ok((plan, from_library)) => plans::reply_with(&design, &hash, &plan, from_library),
            Err(f) => plans::reply_error(&design, &hash, &f),
        }
    }
}
