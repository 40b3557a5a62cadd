//! The library's unit tests that need only its public API, one module per source module
//! (`tests/unit/<module>.rs` tests `src/<module>.rs`).

mod bench {
    mod scaling;
}
mod budget;
mod chain;
mod claims;
mod cli;
mod hard_cases {
    mod no_missed_event;
}
mod numerics;
mod output;
mod prec;
mod quadrature;
mod report;
mod scene;
mod units;
mod work_precision;
