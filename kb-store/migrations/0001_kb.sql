-- Every version of every skill, the ontology's workstations, skill sets and the plan library.
-- One file serves SQLite and PostgreSQL: no column needs a dialect of its own.
CREATE TABLE skill_versions (
    name TEXT NOT NULL,
    version BIGINT NOT NULL,
    content_hash TEXT NOT NULL,
    xml TEXT NOT NULL,
    origin TEXT NOT NULL,
    pushed_ms BIGINT NOT NULL,
    PRIMARY KEY (name, version)
);

-- Each accepted skill set: its hash and the versions it is made of, so that a plan can be made
-- for a cell that still runs an earlier set.
CREATE TABLE skill_sets (
    set_hash TEXT PRIMARY KEY,
    members TEXT NOT NULL,
    created_ms BIGINT NOT NULL
);

CREATE TABLE workstations (
    name TEXT PRIMARY KEY,
    xml TEXT NOT NULL,
    registered_ms BIGINT NOT NULL
);

-- A plan is valid for exactly one design, start state and skill set: a skill change changes
-- the set hash, so rows of older sets are never served for the new one.
CREATE TABLE plans (
    design TEXT NOT NULL,
    state_hash TEXT NOT NULL,
    set_hash TEXT NOT NULL,
    steps TEXT NOT NULL,
    planner_us BIGINT NOT NULL,
    created_ms BIGINT NOT NULL,
    PRIMARY KEY (design, state_hash, set_hash)
);
