//! Compiles wire/proto/*.proto with protox (pure Rust), so no system `protoc` is needed.

use std::error::Error;

const PROTOS: &[&str] = &["proto/kitfleet.proto"];

fn main() -> Result<(), Box<dyn Error>> {
    println!("cargo:rerun-if-changed=proto");
    let fds = protox::compile(PROTOS, ["proto"])?;
    prost_build::Config::new()
        // prost::Name lets decode errors name the message type ("kitfleet.v1.CellStatus").
        .enable_type_names()
        // BTreeMap encodes maps in key order, so equal messages encode to equal bytes.
        .btree_map(["."])
        .compile_fds(fds)?;
    Ok(())
}
