//! The execution world model as SQL: one table per ontology class, rows from an instance file.
