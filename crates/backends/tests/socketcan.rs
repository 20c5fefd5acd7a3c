//! SocketCAN: frame conversion both ways, and the link on a real interface where the
//! kernel has one. This machine's kernel has no CAN (no vcan, `AF_CAN` refused): the
//! interface tests detect that and print that they skipped; the open path is still
//! checked to fail with a typed error.
#![cfg(target_os = "linux")]

use backends::can_link::{CanLink, LinkError};
use backends::device::{DeviceSpec, OpenOptions, open};
use backends::open_error::OpenError;
use backends::socketcan_link::{SocketCanLink, from_socketcan, to_socketcan};
use obd_wire::{CanFrame, CanId, Duration};

#[test]
fn frames_convert_both_ways() {
    for f in [
        CanFrame::new(CanId::Standard(0x7DF), &[2, 1, 0, 0, 0, 0, 0, 0]).unwrap(),
        CanFrame::new(CanId::Extended(0x18DA_F110), &[3, 0x41, 0x0D, 0x32]).unwrap(),
        CanFrame::new(CanId::Standard(0), &[]).unwrap(),
    ] {
        let s = to_socketcan(&f).unwrap();
        assert_eq!(from_socketcan(&s), Some(f));
    }
}

/// `vcan0` if the kernel has CAN and the interface exists; otherwise why not.
fn vcan() -> Result<SocketCanLink, LinkError> {
    SocketCanLink::open("vcan0")
}

#[test]
fn link_on_vcan0_or_skip() {
    match vcan() {
        Ok(mut l) => {
            // Nobody answers on a bare vcan: the frame goes out, nothing comes back.
            let f = CanFrame::new(CanId::Standard(0x7DF), &[2, 1, 0, 0, 0, 0, 0, 0]).unwrap();
            l.send(&f).unwrap();
            let d = l.now() + Duration::from_millis(50);
            assert_eq!(l.recv(d).unwrap(), None);
        }
        Err(e) => eprintln!("SKIPPED: no SocketCAN interface vcan0 here ({e})"),
    }
}

#[test]
fn open_without_can_is_a_typed_error() {
    let spec: DeviceSpec = "socketcan:obdkit-nocan0".parse().unwrap();
    match open(&spec, &OpenOptions::default()) {
        Err(OpenError::Unsupported(w)) => eprintln!("SKIPPED (kernel has no CAN): {w}"),
        Err(OpenError::NotFound(w)) => eprintln!("no such interface, as expected: {w}"),
        Err(other) => panic!("unexpected error {other:?}"),
        Ok(_) => panic!("an interface that does not exist opened"),
    }
}
