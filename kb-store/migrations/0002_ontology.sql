-- Every version of every workstation file of the ontology (models and kit designs' goals), and
-- which cell runs which workstation. Portable SQL, as 0001: one file serves SQLite and
-- PostgreSQL. Versions are append-only; a binding is one row per cell, replaced on rebinding.
CREATE TABLE ontology_versions (
    name TEXT NOT NULL,
    version BIGINT NOT NULL,
    kind TEXT NOT NULL,
    content_hash TEXT NOT NULL,
    xml TEXT NOT NULL,
    origin TEXT NOT NULL,
    pushed_ms BIGINT NOT NULL,
    -- The kit designs a goal defines, one per line.
    designs TEXT NOT NULL,
    PRIMARY KEY (name, version)
);

CREATE TABLE ontology_cells (
    cell TEXT PRIMARY KEY,
    name TEXT NOT NULL,
    bound_ms BIGINT NOT NULL
);
