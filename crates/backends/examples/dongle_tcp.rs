//! Serve a virtual dongle on TCP for manual tries: `cargo run -p backends --example dongle_tcp -- PROTOCOL SCENARIO DRIVEN_S`.
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let opts = backends::emulator::DongleOptions {
        protocol: a.get(1).map_or("can11-500", |s| s).parse().unwrap(),
        scenario: a.get(2).map_or("healthy", |s| s).parse().unwrap(),
        driven_s: a.get(3).map_or(0.0, |s| s.parse().unwrap()),
        ..Default::default()
    };
    let d = backends::emulator::spawn_tcp("127.0.0.1:35111", opts).unwrap();
    println!("{}", d.endpoint);
    std::thread::sleep(std::time::Duration::from_secs(600));
}
