//! One cell's agent: skill cache, SQL world model, BuildKit, CRCL execution and recovery.

pub mod buildkit;
pub mod evaluate;
pub mod events;
pub mod execute;
pub mod fleet;
pub mod join;
pub mod plan;
pub mod recovery;
pub mod robot;
pub mod service;
pub mod spatial;
pub mod state;
pub mod vision;
pub mod world_model;
