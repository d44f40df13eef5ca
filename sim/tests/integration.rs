//! The integration tests of `pushrec-sim` in one test binary (one link instead of one per file); each file is a module.
//! `rolling` has a binary of its own for `verify/check_kernels.py` runs it for every robot.

mod energy;
mod held;
mod judge;
mod mass_solve;
mod push;
mod soft;
mod touch_down;
