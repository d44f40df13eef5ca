//! No code: its dependencies' features make every build of the workspace's
//! crates share the crates.io dependencies' artefacts (see its Cargo.toml).
