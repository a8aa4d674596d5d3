//! Build once: no code. The root package depends on this crate so that the README's main
//! command turns on every feature the test command turns on; see this crate's Cargo.toml.
