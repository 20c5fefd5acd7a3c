//! The entry point shared by the fuzz target `fuzz/fuzz_targets/isotp_receiver.rs` and the
//! arbitrary-bytes property test: every input must be handled without panic or hang
//! (ISO 15765-2 §9.8.3: malformed and unexpected N_PDUs are ignored or reported).

use obd_wire::{CanFrame, CanId, Duration, Instant};

use crate::config::Config;
use crate::obd_request::{ObdRequest, Target};
use crate::pci::{Frame, Repr};
use crate::receiver::Receiver;
use crate::sender::Sender;
use crate::{Addressing, Channel};

/// Feeds `data` to the PCI parser, a [`Receiver`], a [`Sender`] awaiting flow control and an
/// [`ObdRequest`], as a sequence of frames: each frame is a length byte (`% 65`) and that
/// many bytes, then a time step byte (in ms). Returns the number of frames fed.
pub fn receiver_entry(data: &[u8]) -> usize {
    let config = Config {
        require_full_dlc: false,
        ..Config::OBD
    };
    let fc_id = CanId::Standard(0x7E0);
    let mut receiver: Receiver<4095> = Receiver::new(config, fc_id);
    let mut sender: Sender<64> = Sender::new(config, fc_id);
    let _ = sender.send(&[0x55; 20]);
    let mut channel: Channel<64, 256> = Channel::new(config, fc_id, CanId::Standard(0x7E8));
    let mut request: Option<ObdRequest<2, 256>> = ObdRequest::new(
        config,
        Addressing::Standard11,
        Target::Functional,
        &[0x01, 0x00],
    )
    .ok();
    let mut now = Instant::ZERO;
    let mut rest = data;
    let mut frames = 0;
    while let Some((&len, tail)) = rest.split_first() {
        let len = usize::from(len) % 65;
        let take = len.min(tail.len());
        let bytes = &tail[..take];
        rest = &tail[take..];
        let step = rest.split_first().map_or(0, |(s, r)| {
            rest = r;
            *s
        });
        // The parser on its own.
        let view = Frame::new_unchecked(bytes);
        if let Ok(repr) = Repr::parse(&view) {
            let mut out = [0u8; 64];
            let _ = repr.emit(&mut out);
        }
        let id = CanId::Standard(0x7E8);
        let frame = if take <= 8 {
            CanFrame::new(id, bytes).ok()
        } else {
            // The longest valid CAN FD length that fits.
            let fd_len = obd_wire::can::FD_LENGTHS
                .iter()
                .copied()
                .filter(|&l| l <= take)
                .max()
                .unwrap_or(0);
            CanFrame::new_fd(id, &bytes[..fd_len]).ok()
        };
        if let Some(frame) = frame {
            frames += 1;
            receiver.on_frame(now, &frame);
            sender.on_frame(now, &frame);
            channel.on_frame(now, &frame);
            if let Some(r) = request.as_mut() {
                r.on_frame(now, &frame);
            }
        }
        now += Duration::from_millis(u64::from(step));
        let _ = receiver.poll(now);
        let _ = sender.poll(now);
        let _ = channel.poll(now);
        if let Some(r) = request.as_mut() {
            let _ = r.poll(now);
            let _ = r.responses().count();
        }
        while receiver.next_event().is_some() {}
        while sender.next_event().is_some() {}
        while channel.next_event().is_some() {}
        let _ = receiver.message();
    }
    frames
}
