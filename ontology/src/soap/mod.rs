//! The SOAP PDDL ontology (NIST `soapInstances.xml`): requirements, types, predicates with their RCC-8 state-relation groups, functions and actions.
