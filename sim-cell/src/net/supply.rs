//! The cell's material flow on the network: the queryable `cells/<cell>/supply`, taking a
//! `kitfleet.v1.SupplyRequest` and answering a `SupplyReply` (see [`crate::supply`]).

use tokio::task::JoinHandle;
use wire::msg::{SupplyReply, SupplyRequest};

use super::queryable::{QueryableError, serve_protobuf};
use crate::SimCell;

/// The running supply queryable; dropping it undeclares it.
#[derive(Debug)]
pub struct SupplyQueryable {
    task: JoinHandle<()>,
}

impl Drop for SupplyQueryable {
    fn drop(&mut self) {
        self.task.abort();
    }
}

/// Answer one request: ship and restock, or only count.
pub fn answer(cell: &SimCell, request: &SupplyRequest) -> SupplyReply {
    let counted = if request.ship_finished_kit {
        cell.ship_and_restock().map_err(|e| e.to_string())
    } else {
        Ok(cell.stock())
    };
    match counted {
        Ok(stock) => SupplyReply {
            stock: stock.by_sku.into_iter().collect(),
            kits_shipped: stock.kits_shipped,
            error: String::new(),
        },
        Err(error) => SupplyReply {
            error,
            ..SupplyReply::default()
        },
    }
}

/// Declare the supply queryable on `key` (`cells/<cell>/supply`) and answer until dropped.
pub async fn serve_supply(
    session: &zenoh::Session,
    key: &str,
    cell: SimCell,
) -> Result<SupplyQueryable, QueryableError> {
    let task = serve_protobuf(
        session,
        key,
        move |r: Result<SupplyRequest, String>| match r {
            Ok(r) => answer(&cell, &r),
            Err(e) => SupplyReply {
                error: format!("not a SupplyRequest: {e}"),
                ..SupplyReply::default()
            },
        },
    )
    .await?;
    Ok(SupplyQueryable { task })
}
