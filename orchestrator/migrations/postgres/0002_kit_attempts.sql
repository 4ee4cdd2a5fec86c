-- Each cell's try at a kit that ended (built or failed), numbered from 1 per kit; written once.
CREATE TABLE kit_attempts (
    order_id BIGINT NOT NULL,
    kit_index BIGINT NOT NULL,
    attempt BIGINT NOT NULL,
    cell TEXT NOT NULL,
    epoch BIGINT NOT NULL,
    outcome TEXT NOT NULL,
    reason TEXT NOT NULL,
    at_ms BIGINT NOT NULL,
    PRIMARY KEY (order_id, kit_index, attempt),
    FOREIGN KEY (order_id, kit_index) REFERENCES kits (order_id, idx)
);
