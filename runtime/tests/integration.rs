//! The integration tests of `pushrec` in one test binary (one link instead of one per file); each file is a module.
//! `alloc_tick` has a binary of its own for its counting allocator.

mod cli_protocols;
mod closed_loop;
mod fuzz_controller;
mod fuzz_parsers;
mod fuzz_serve;
mod non_finite_states;
mod qp_backends_agree;
mod qp_rows_hold;
mod reach_rows;
mod report_metrics;
mod report_output;
mod robot_init_cli;
mod serve_stepping;
mod stance_sets;
mod stepping;
mod sweep_bisection;
mod sweep_determinism;
mod sweep_resume;
mod walking;
