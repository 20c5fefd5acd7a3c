//! Splitting a whole service 01 / 02 response into its PIDs (ISO 15031-5 §6.2.4 / §6.3.4:
//! on CAN one response may carry up to six PIDs, `41 0C 1A F8 0D 32`).

use super::data::{PidData, decode};
use super::pid_info;
use crate::error::DecodeError;
use crate::nrc::expect_positive;
use crate::sid;

/// One PID of a response.
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "std", derive(serde::Serialize))]
pub struct PidItem {
    /// The PID.
    pub pid: u8,
    /// The freeze frame number (service 02 only).
    pub frame: Option<u8>,
    /// The decoded data.
    pub data: PidData,
}

/// Iterator over the PIDs of one response; stops after the first error.
#[derive(Clone, Debug)]
pub struct PidIter<'a> {
    rest: &'a [u8],
    with_frame: bool,
    offset: usize,
    failed: bool,
    /// The PIDs asked for (empty: any); the bytes after their answers are padding.
    requested: &'a [u8],
    /// PIDs decoded so far.
    seen: usize,
}

/// Decode a service 01 response (`41 PID data [PID data]...`).
pub fn current_data(msg: &[u8]) -> Result<PidIter<'_>, DecodeError> {
    let rest = expect_positive(msg, sid::CURRENT_DATA)?;
    start(rest, false)
}

/// Decode a service 01 response to a request for `requested`: as [`current_data`], but
/// the bytes after the answers to the requested PIDs, or from a byte that names no
/// requested PID on, are padding and end the response (SAE J1979 §6.1: a response holds
/// only PIDs that were requested; some adapters print a CAN frame's padding bytes too).
pub fn current_data_for<'a>(
    msg: &'a [u8],
    requested: &'a [u8],
) -> Result<PidIter<'a>, DecodeError> {
    let mut it = current_data(msg)?;
    it.requested = requested;
    Ok(it)
}

/// Decode a service 02 response (`42 PID FRAME data [PID FRAME data]...`).
pub fn freeze_frame_data(msg: &[u8]) -> Result<PidIter<'_>, DecodeError> {
    let rest = expect_positive(msg, sid::FREEZE_FRAME)?;
    start(rest, true)
}

fn start(rest: &[u8], with_frame: bool) -> Result<PidIter<'_>, DecodeError> {
    if rest.is_empty() {
        return Err(DecodeError::TooShort {
            needed: 2,
            found: 1,
        });
    }
    Ok(PidIter {
        rest,
        with_frame,
        offset: 1,
        failed: false,
        requested: &[],
        seen: 0,
    })
}

impl Iterator for PidIter<'_> {
    type Item = Result<PidItem, DecodeError>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.failed || self.rest.is_empty() {
            return None;
        }
        if self.seen > 0
            && !self.requested.is_empty()
            && (self.seen >= self.requested.len() || !self.requested.contains(&self.rest[0]))
        {
            // Padding after the answers.
            return None;
        }
        let result = self.step();
        if result.is_err() {
            self.failed = true;
        }
        self.seen += 1;
        Some(result)
    }
}

impl PidIter<'_> {
    /// A PID this crate has no entry for: as the first (and so, for a single-PID request,
    /// only) PID of a message its data is the rest of the message, kept raw; after other
    /// PIDs its length is unknown and the message cannot be split further.
    fn unknown(&mut self, pid: u8, head: usize) -> Result<PidItem, DecodeError> {
        if self.offset != 1 {
            return Err(DecodeError::UnknownPid(pid));
        }
        if self.rest.len() < head {
            return Err(DecodeError::TooShort {
                needed: self.offset + head,
                found: self.offset + self.rest.len(),
            });
        }
        let frame = self.with_frame.then(|| self.rest[1]);
        let raw =
            heapless::Vec::from_slice(&self.rest[head..]).map_err(|_| DecodeError::TooMany)?;
        self.offset += self.rest.len();
        self.rest = &[];
        Ok(PidItem {
            pid,
            frame,
            data: PidData::Raw(raw),
        })
    }

    fn step(&mut self) -> Result<PidItem, DecodeError> {
        let pid = self.rest[0];
        let head = if self.with_frame { 2 } else { 1 };
        let Some(info) = pid_info(pid) else {
            return self.unknown(pid, head);
        };
        let total = head + info.len as usize;
        if self.rest.len() < total {
            return Err(DecodeError::TooShort {
                needed: self.offset + total,
                found: self.offset + self.rest.len(),
            });
        }
        let frame = self.with_frame.then(|| self.rest[1]);
        let data = decode(info, &self.rest[head..total])?;
        self.rest = &self.rest[total..];
        self.offset += total;
        Ok(PidItem { pid, frame, data })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pids(it: PidIter<'_>) -> Result<heapless::Vec<u8, 8>, DecodeError> {
        let mut out = heapless::Vec::new();
        for item in it {
            let _ = out.push(item?.pid);
        }
        Ok(out)
    }

    #[test]
    fn padding_after_the_requested_pids_ends_the_response() {
        // 01 0C answered with the frame's three padding bytes printed.
        let msg = [0x41, 0x0C, 0x0B, 0xB1, 0x00, 0x00, 0x00];
        assert!(
            pids(current_data(&msg).unwrap()).is_err(),
            "00 read as PID 00"
        );
        assert_eq!(
            pids(current_data_for(&msg, &[0x0C]).unwrap()).unwrap(),
            [0x0C]
        );
        // Several PIDs, one of them not supported, then padding (0x55 or 0xAA).
        let msg = [0x41, 0x0D, 0x32, 0x05, 0x7B, 0x55];
        assert_eq!(
            pids(current_data_for(&msg, &[0x0C, 0x0D, 0x05]).unwrap()).unwrap(),
            [0x0D, 0x05]
        );
        // A requested PID that is short is still an error.
        let msg = [0x41, 0x0C, 0x0B];
        assert!(pids(current_data_for(&msg, &[0x0C]).unwrap()).is_err());
    }
}
