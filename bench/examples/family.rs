//! Write a generated domain and problem:
//! `cargo run -p kitfleet-bench --example family FAMILY strips|numeric N DIR [SEED]`
//! (FAMILY: tied, slots, many, gripper, logistics, blocksworld, depots, miconic, childsnack).

use kitfleet_bench::families::{Family, Variant};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let [_, family, variant, n, dir, rest @ ..] = &args[..] else {
        return Err("usage: family FAMILY strips|numeric N DIR [SEED]".into());
    };
    let family = Family::from_name(family).ok_or("unknown family")?;
    let variant = if variant == "numeric" {
        Variant::Numeric
    } else {
        Variant::Strips
    };
    let seed = rest.first().map_or(Ok(1), |s| s.parse())?;
    let inst = family.generate(variant, n.parse()?, seed);
    std::fs::write(format!("{dir}/domain.pddl"), inst.domain)?;
    std::fs::write(format!("{dir}/problem.pddl"), inst.problem)?;
    Ok(())
}
