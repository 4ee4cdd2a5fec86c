-- Orders, their kits, and each kit's one completion (SQLite).
CREATE TABLE orders (
    id INTEGER PRIMARY KEY AUTOINCREMENT,
    request_id TEXT NOT NULL UNIQUE,
    design TEXT NOT NULL,
    quantity BIGINT NOT NULL,
    priority TEXT NOT NULL,
    due_ms BIGINT,
    submitted_ms BIGINT NOT NULL
);

-- One row per kit; its state columns are rewritten as it moves, never once it is done.
CREATE TABLE kits (
    order_id BIGINT NOT NULL REFERENCES orders (id),
    idx BIGINT NOT NULL,
    design TEXT NOT NULL,
    priority TEXT NOT NULL,
    state TEXT NOT NULL,
    cell TEXT,
    action TEXT,
    reason TEXT,
    verified BIGINT NOT NULL DEFAULT 0,
    epoch BIGINT NOT NULL DEFAULT 0,
    updated_ms BIGINT NOT NULL,
    PRIMARY KEY (order_id, idx)
);

CREATE INDEX kits_by_state ON kits (state);

-- The exactly-once record: a kit can be completed by one row only, whichever cell reports first.
CREATE TABLE completions (
    order_id BIGINT NOT NULL,
    idx BIGINT NOT NULL,
    cell TEXT NOT NULL,
    epoch BIGINT NOT NULL,
    verified BIGINT NOT NULL,
    reconciled BIGINT NOT NULL,
    completed_ms BIGINT NOT NULL,
    PRIMARY KEY (order_id, idx),
    FOREIGN KEY (order_id, idx) REFERENCES kits (order_id, idx)
);
