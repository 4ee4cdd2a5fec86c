//! PDDL parser, grounding, heuristic search, plan validation and external-planner adapters.
