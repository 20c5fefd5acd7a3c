//! Frames from the bus: the receive filter, the response count and its ISO 15765-2 message
//! tracking, flow control, "response pending", and the reply lines as the ELM327 prints them
//! (data sheet, "CAN Messages and Headers", "Multiline responses", "Monitoring the bus").

use super::request::header_id;
#[allow(clippy::wildcard_imports)]
use super::*;
use obd_isotp::pci::PciType;

/// The ISO 15765-2 frame type of a CAN frame's first byte (Table 9), if it has one.
fn pci_type(d: &[u8]) -> Option<PciType> {
    d.first().and_then(|b| PciType::from_nibble(b >> 4).ok())
}

impl Interpreter {
    /// A frame arrived on the bus.
    pub fn on_frame<E: ObdBus>(&mut self, frame: RxFrame<'_>, now: Instant, env: &mut E) {
        if let RxFrame::Can(f) = frame
            && super::J1939
            && self.on_j1939_frame(&f, now, env)
        {
            return;
        }
        match &self.mode {
            Mode::Monitor => {
                if self.out.free() < STREAM_RESERVE {
                    return self.error(AdapterError::BufferFull);
                }
                let j1939 =
                    super::J1939 && self.active.or(self.settings.protocol) == Some(Protocol::J1939);
                match frame {
                    RxFrame::Can(f) if j1939 => j1939::print(&mut self.out, &f, true),
                    RxFrame::Can(f) => self.print_can(&f, true),
                    RxFrame::NonCan(b) => self.print_non_can(b, true),
                }
            }
            // Nothing is listened to while the bus initialises.
            Mode::Request(r) if r.init.is_some() => {}
            Mode::Request(r) => {
                let protocol = r.protocol;
                let accepted = match frame {
                    RxFrame::Can(f) => protocol.is_can() && self.accepts(protocol, f.id()),
                    RxFrame::NonCan(b) => !protocol.is_can() && b.len() >= 4,
                };
                if !accepted {
                    return;
                }
                let pending = is_response_pending(frame);
                let complete = match frame {
                    RxFrame::Can(f) => {
                        self.flow_control(protocol, &f, now, env);
                        self.print_can(&f, false);
                        self.count_can(&f)
                    }
                    RxFrame::NonCan(b) => {
                        self.print_non_can(b, false);
                        true
                    }
                };
                let source = match frame {
                    RxFrame::Can(f) => f.id().raw(),
                    RxFrame::NonCan(b) => b.get(2).copied().unwrap_or(0) as u32,
                };
                self.after_frame(complete, pending, source, now);
            }
            _ => {}
        }
    }

    /// Protocol A's frames: a J1939 monitor's or a PGN request's (see [`j1939`]). True
    /// when the frame was the J1939 path's to handle.
    fn on_j1939_frame<E: ObdBus>(&mut self, f: &CanFrame, now: Instant, env: &mut E) -> bool {
        let headers = self.settings.headers;
        match &mut self.mode {
            Mode::J1939Monitor(w, left) => {
                let seen = w.on_frame(f);
                if !seen.show {
                    return true;
                }
                if self.out.free() < STREAM_RESERVE {
                    self.error(AdapterError::BufferFull);
                    return true;
                }
                let done = seen.complete && left.is_some_and(|n| n <= 1);
                if seen.complete {
                    *left = left.map(|n| n.saturating_sub(1));
                }
                j1939::print(&mut self.out, f, headers);
                if done {
                    self.finish();
                }
                true
            }
            Mode::Request(r) if r.init.is_none() && r.protocol == Protocol::J1939 => {
                let Some(w) = r.watch.as_mut() else {
                    return true;
                };
                let seen = w.on_frame(f);
                let busy = w.in_transfer();
                if let Some(reply) = seen.reply {
                    // A CTS or EndOfMsgACK that cannot go out ends in the sender's timeout.
                    let _ = env.transmit(Protocol::J1939, TxFrame::Can(reply), now);
                }
                if !seen.show {
                    return true;
                }
                j1939::print(&mut self.out, f, headers);
                let source = f.id().raw() & 0xFF;
                self.after_frame(seen.complete, false, source, now);
                if busy && let Mode::Request(r) = &mut self.mode {
                    // A transfer under way: its packets may be T1 (750 ms) apart
                    // (SAE J1939-21 §5.10.2.4), longer than a short AT ST.
                    r.deadline = r.deadline.max(now + obd_j1939::tp::T1);
                }
                true
            }
            _ => false,
        }
    }

    pub(super) fn accepts(&self, protocol: Protocol, id: CanId) -> bool {
        match (self.settings.receive_filter, id) {
            (Some(f), id) => f.matches(id.raw()) && (f.digits == 8) == id.is_extended(),
            (None, CanId::Standard(id)) => {
                protocol.family() == Family::Can11 && (0x7E8..=0x7EF).contains(&id)
            }
            (None, CanId::Extended(id)) => {
                protocol.family() == Family::Can29 && id & 0x1FFF_FF00 == 0x18DA_F100
            }
        }
    }

    /// Update the message count; true when a message completed.
    pub(super) fn count_can(&mut self, f: &CanFrame) -> bool {
        let Mode::Request(r) = &mut self.mode else {
            return false;
        };
        let d = f.data();
        let id = f.id().raw();
        let Some(&pci) = d.first() else { return false };
        match pci_type(d) {
            Some(PciType::SingleFrame) => true,
            Some(PciType::FirstFrame) => {
                let len = ((pci as i16 & 0x0F) << 8) | *d.get(1).unwrap_or(&0) as i16;
                r.open.retain(|(o, _)| *o != id);
                let _ = r.open.push((id, len - 6));
                false
            }
            Some(PciType::ConsecutiveFrame) => match r.open.iter().position(|(o, _)| *o == id) {
                Some(i) => {
                    r.open[i].1 -= 7;
                    if r.open[i].1 <= 0 {
                        r.open.remove(i);
                        true
                    } else {
                        false
                    }
                }
                None => false,
            },
            _ => false,
        }
    }

    /// After a frame of the running request from `source`. A "response pending" frame
    /// (`pending`) is printed but not counted as a response; until that sender's next whole
    /// message the request waits [`RESPONSE_PENDING_TIMEOUT`] (P2*max) from the last
    /// pending frame.
    pub(super) fn after_frame(&mut self, complete: bool, pending: bool, source: u32, now: Instant) {
        let Mode::Request(r) = &mut self.mode else {
            return;
        };
        if pending {
            if !r.waiting.contains(&source) {
                let _ = r.waiting.push(source);
            }
            r.pending_until = now + RESPONSE_PENDING_TIMEOUT;
        } else if complete {
            r.waiting.retain(|w| *w != source);
        }
        let complete = complete && !pending;
        if r.frames == 0 {
            // The first answer makes the protocol the active one (search or set protocol).
            self.active = Some(r.protocol);
            let lat = now - r.sent_at;
            self.latency = Some(match self.latency {
                Some(old) => Duration((old.0 * 3 + lat.0) / 4),
                None => lat,
            });
        }
        r.frames = r.frames.saturating_add(1);
        if complete {
            r.messages = r.messages.saturating_add(1);
        }
        if r.expected.is_some_and(|n| r.messages >= n) && r.open.is_empty() && r.waiting.is_empty()
        {
            return self.finish();
        }
        let st = self.settings.response_timeout();
        let wait = match (self.settings.adaptive, r.learned_latency) {
            // Adaptive timing (data sheet "AT1"/"AT2"; the algorithm is not published):
            // obdkit waits for further responses a multiple of the learned latency.
            (1, Some(l)) if r.open.is_empty() => Duration(l.0 * 2) + Duration::from_millis(10),
            (2, Some(l)) if r.open.is_empty() => l + Duration::from_millis(4),
            _ => st,
        };
        r.deadline = now + wait.min(st);
        if !r.waiting.is_empty() {
            r.deadline = r.deadline.max(r.pending_until);
        }
    }

    pub(super) fn flow_control<E: ObdBus>(
        &mut self,
        protocol: Protocol,
        f: &CanFrame,
        now: Instant,
        env: &mut E,
    ) {
        let s = &self.settings;
        if !s.cfc || pci_type(f.data()) != Some(PciType::FirstFrame) {
            return;
        }
        let auto_id = match f.id() {
            CanId::Standard(id) => CanId::Standard(id.wrapping_sub(8) & 0x7FF),
            CanId::Extended(id) => {
                CanId::Extended(0x18DA_0000 | (id & 0xFF) << 8 | (id >> 8) & 0xFF)
            }
        };
        let id = match (s.fc_mode, s.fc_header) {
            (1, Some(h)) => header_id(protocol, h, s.can_priority).unwrap_or(auto_id),
            _ => auto_id,
        };
        let mut data = [0u8; 8];
        if s.fc_mode != 0 && !s.fc_data.is_empty() {
            data[..s.fc_data.len()].copy_from_slice(&s.fc_data);
        } else {
            data[0] = 0x30;
        }
        if let Ok(fc) = CanFrame::new(id, &data) {
            // A flow control that cannot be sent shows up as the ECU's silence: NO DATA.
            let _ = env.transmit(protocol, TxFrame::Can(fc), now);
        }
    }

    pub(super) fn print_can(&mut self, f: &CanFrame, monitor: bool) {
        let s = &self.settings;
        let d = f.data();
        if d.is_empty() {
            // A frame without data carries no OBD message (remote-frame-like noise).
            return;
        }
        let (headers, caf, dlc) = (s.headers || monitor, s.caf && !monitor, s.dlc);
        if headers {
            match f.id() {
                CanId::Standard(id) => self.out.digits(id as u32, 3),
                CanId::Extended(id) => self.out.bytes(&id.to_be_bytes()),
            }
            if dlc {
                self.out.digits(d.len() as u32, 1);
            }
        }
        let pci = d.first().copied().unwrap_or(0);
        if headers || !caf {
            let shown = if caf && pci_type(d) == Some(PciType::SingleFrame) {
                &d[..(1 + (pci & 0x0F) as usize).min(d.len())]
            } else {
                d
            };
            self.out.bytes(shown);
            return self.out.eol();
        }
        match pci_type(d) {
            Some(PciType::SingleFrame) => {
                let len = (pci & 0x0F) as usize;
                self.out.bytes(&d[1..(1 + len).min(d.len())]);
                self.out.eol();
            }
            Some(PciType::FirstFrame) if d.len() >= 2 => {
                let len = ((pci as u32 & 0x0F) << 8) | d[1] as u32;
                self.out.digits(len, 3);
                self.out.eol();
                self.out.raw(b"0:");
                self.out.bytes(&d[2..]);
                self.out.eol();
            }
            Some(PciType::ConsecutiveFrame) => {
                self.out.raw(&[nibble(pci), b':']);
                self.out.bytes(&d[1..]);
                self.out.eol();
            }
            _ => {}
        }
    }

    pub(super) fn print_non_can(&mut self, b: &[u8], monitor: bool) {
        if b.is_empty() {
            return;
        }
        let protocol = match &self.mode {
            Mode::Request(r) => r.protocol,
            _ => self
                .active
                .or(self.settings.protocol)
                .unwrap_or(Protocol::Iso9141),
        };
        let (body, check) = b.split_at(b.len().saturating_sub(1));
        let ok = match protocol {
            Protocol::J1850Pwm | Protocol::J1850Vpw => {
                Some(j1850_crc(body)) == check.first().copied()
            }
            _ => Some(sum_check(body)) == check.first().copied(),
        };
        if self.settings.headers || monitor {
            self.out.bytes(b);
        } else {
            let start = if b[0] & 0x80 != 0 && b[0] & 0x3F == 0 {
                4
            } else {
                3
            };
            self.out.bytes(body.get(start..).unwrap_or(&[]));
        }
        if !ok {
            self.out
                .token(AdapterError::DataErrorMarked.text().as_bytes());
        }
        self.out.eol();
    }
}

/// True for a "response pending" negative response (`7F sid 78`, ISO 14229-1 NRC 0x78,
/// ISO 14230-3 §4.4): a CAN single frame `03 7F sid 78`, or a K-line / J1850 message whose
/// data after its header is `7F sid 78`.
pub(super) fn is_response_pending(frame: RxFrame<'_>) -> bool {
    let data: &[u8] = match &frame {
        RxFrame::Can(f) => match f.data() {
            [0x03, rest @ ..] => rest,
            _ => return false,
        },
        RxFrame::NonCan(b) => {
            let start = if b.first().is_some_and(|h| h & 0x80 != 0 && h & 0x3F == 0) {
                4
            } else {
                3
            };
            b.get(start..).unwrap_or(&[])
        }
    };
    matches!(data, [0x7F, _, 0x78, ..])
}
