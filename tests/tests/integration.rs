//! The integration tests of the workspace (generated kernels, the controller) in one test binary (one link instead of one per file); each file is a module.
//! `alloc_optimal` has a binary of its own for its counting allocator.

mod kernels_properties;
mod optimal_control;
mod rolling_feet;
mod stance_derivatives;
mod stance_sets;
