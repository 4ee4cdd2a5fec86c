//! Kit orders, assignment across cells, reassignment on cell loss, durable order state.
