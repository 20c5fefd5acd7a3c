//! Hybrid (switched second-order) engine model producing crank tone-wheel tooth timing, with misfire scenarios.
#![forbid(unsafe_code)]
