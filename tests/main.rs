//! The integration tests, one binary (Cargo.toml: `autotests = false`, one `[[test]]`): each
//! module is the test file of one part of the project (`tests/<module>.rs`, or
//! `tests/<module>/` for a module with submodules). One binary runs its tests on every core at
//! once: as separate binaries, run one after the other, the longest tests (the N = 10^5 hard
//! case, the report) each left a core idle. Run one part with
//! `cargo test --release --test suite <module>::`.

mod common;

mod active_window;
mod bench;
mod beyond;
mod budgets;
mod claims;
mod cli_bad_input;
mod cli_run;
mod clusters;
mod contact_edges;
mod differential;
mod formula_properties;
mod formulas;
#[cfg(feature = "gsl")]
mod gsl;
mod hard_cases;
mod integrator;
mod lammps;
mod no_alloc;
mod reduction;
mod report;
mod unit;
mod units;
