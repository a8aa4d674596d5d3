//! Does nothing: cargo resolves `[build-dependencies]` only for a package with a build script,
//! and this crate's build dependencies are there for their features alone (see Cargo.toml).

fn main() {}
