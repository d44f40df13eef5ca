//! The integration tests of `pushrec-control` in one test binary (one link instead of one per file); each file is a module.

mod laws;
mod reduced;
