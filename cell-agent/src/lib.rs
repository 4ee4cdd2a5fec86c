//! One cell's agent: skill cache, SQL world model, BuildKit, CRCL execution and recovery.

pub mod spatial;
