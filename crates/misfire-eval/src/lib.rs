//! Evaluation of misfire part 2 on the engine simulator: profile learning, the
//! per-event classifier against ground truth, the regulation windows, the CUSUM early warning
//! and the thesis's views on the same runs; [`performance`] is the
//! comparison run `misfire-performance` writes to `docs/misfire-performance.md`, [`matrix`]
//! the verdict matrix `misfire-matrix` prints.
#![forbid(unsafe_code)]

pub mod compare;
pub mod matrix;
pub mod par;
pub mod performance;
pub mod run;
pub mod scenarios;
