//! obdkit: OBD-II scan tool with a live per-cylinder misfire monitor.
#![forbid(unsafe_code)]

fn main() {
    eprintln!("obdkit: under construction");
    std::process::exit(2);
}
