//! The knowledge-base service: versioned skills and ontology in SQL, published over Zenoh.
