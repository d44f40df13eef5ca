//! The integration tests of `pushrec-qp` in one test binary (one link instead of one per file); each file is a module.
//! `alloc` has a binary of its own for its counting allocator.

mod agreement;
mod common;
mod warm_start;
