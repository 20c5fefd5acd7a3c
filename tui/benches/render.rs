//! Frame render benchmark (filled in below).
fn main() {}
