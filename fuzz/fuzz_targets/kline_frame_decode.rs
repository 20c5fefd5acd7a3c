//! The K-line frame decoder (ISO 9141-2 §6 / ISO 14230-2 §4) and the frame assembler on
//! arbitrary bytes: a frame or a typed error, never a panic; decoded frames re-encode to
//! the same bytes. The same bytes then go to a tester and an ECU responder at times taken
//! from the input.
#![no_main]
use libfuzzer_sys::fuzz_target;
use obd_kline::assembler::FrameAssembler;
use obd_kline::ecu::{EcuConfig, EcuResponder};
use obd_kline::{Frame, InitMode, Protocol, Tester, decode, frame::frame_length};
use obd_wire::{Duration, Instant};

fuzz_target!(|data: &[u8]| {
    let _ = frame_length(data);
    if let Ok(f) = decode(data) {
        let again = Frame { header: f.header, data: f.data }.to_vec().expect("re-encodes");
        assert_eq!(again.as_slice(), data);
    }
    let mut asm = FrameAssembler::new();
    let mut t = Tester::default();
    t.connect(Instant::ZERO, InitMode::FiveBaud);
    let mut ecu = EcuResponder::new(EcuConfig::new(Protocol::KwpFast, 0x10));
    let mut now = Instant::ZERO;
    for pair in data.chunks(2) {
        now += Duration::from_micros(pair[0] as u64 * 400);
        let b = *pair.get(1).unwrap_or(&0);
        asm.push(now, b);
        if !asm.is_empty() && asm.poll(now) != obd_kline::assembler::Assembled::Pending {
            let _ = decode(asm.bytes());
            asm.clear();
        }
        t.on_byte(now, b);
        ecu.on_byte(now, b);
        while t.poll(now).is_some() {}
        while ecu.poll(now).is_some() {}
        while t.poll_event().is_some() {}
        while ecu.poll_event().is_some() {}
    }
});
