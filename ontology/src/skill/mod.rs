//! kitfleet skill documents: system constants, functional predicates, intermediate state relations, predicates, robot and vision actions.
