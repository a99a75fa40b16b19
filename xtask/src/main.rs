//! `cargo xtask <command>`: build, package, demo and test orchestration.
fn main() {}
