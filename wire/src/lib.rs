//! Zenoh key expressions and protobuf messages shared by every kitfleet service.
