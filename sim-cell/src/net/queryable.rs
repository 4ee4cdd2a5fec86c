//! A protobuf queryable: what the vision and supply queryables share.

use tokio::task::JoinHandle;
use wire::msg;

/// Why the queryable could not be declared.
#[derive(Debug, thiserror::Error)]
#[error("declaring the queryable on {key}: {source}")]
pub struct QueryableError {
    /// The key expression.
    pub key: String,
    /// Zenoh's error.
    pub source: zenoh::Error,
}

/// Declare a queryable on `key` that decodes each query's payload as `Q` and replies with
/// what `respond` makes of it (given the decoding error when it is not a `Q`): every query is
/// answered, none is left to time out.
pub(super) async fn serve_protobuf<Q, R>(
    session: &zenoh::Session,
    key: &str,
    respond: impl Fn(Result<Q, String>) -> R + Send + 'static,
) -> Result<JoinHandle<()>, QueryableError>
where
    Q: prost::Message + prost::Name + Default,
    R: prost::Message,
{
    let queryable = session
        .declare_queryable(key.to_string())
        .await
        .map_err(|source| QueryableError {
            key: key.to_string(),
            source,
        })?;
    Ok(tokio::spawn(async move {
        while let Ok(query) = queryable.recv_async().await {
            let bytes = query
                .payload()
                .map(|p| p.to_bytes().into_owned())
                .unwrap_or_default();
            let reply = respond(msg::decode::<Q>(&bytes).map_err(|e| e.to_string()));
            if let Err(e) = query
                .reply(query.key_expr().clone(), msg::encode(&reply))
                .await
            {
                tracing::warn!("reply on {} not sent: {e}", query.key_expr());
            }
        }
    }))
}
