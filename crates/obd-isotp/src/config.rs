//! Channel parameters: padding, CAN or CAN FD frame size, flow control values, timeouts.

use crate::stmin::StMin;
use crate::timing::Timeouts;

/// Padding byte ISO 15765-2 recommends for CAN FD (§10.4.2.2) and many OBD ECUs use.
pub const PAD_CC: u8 = 0xCC;
/// Padding byte common in OBD testers (ELM327-style adapters pad with 0x55 or 0xAA).
pub const PAD_AA: u8 = 0xAA;

/// Everything one ISO-TP channel needs to know (ISO 15765-2 §9.6, §9.7; ISO 15765-4 §6.3).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Config {
    /// Pad every classic frame to 8 bytes with this byte; `None` sends the shortest DLC.
    /// ISO 15765-4 requires DLC 8, so OBD uses `Some(_)`. CAN FD frames are always padded
    /// up to a valid FD length (with this byte, or [`PAD_CC`] if `None`).
    pub padding: Option<u8>,
    /// TX_DL: 8 for classic CAN, or a CAN FD length 12-64 (ISO 15765-2 §9.5.2).
    pub tx_dl: u8,
    /// Block size our receiver announces in its flow control (0 = no further FC).
    pub block_size: u8,
    /// STmin our receiver announces in its flow control.
    pub st_min: StMin,
    /// N_WFTmax: how many FC.WAIT in a row our sender accepts before aborting.
    pub max_wait_frames: u16,
    /// If true, every frame returned by `poll` counts as sent only once the caller
    /// reports `on_tx_done`, and N_As / N_Ar are enforced; if false it is sent at `poll`.
    pub tx_confirm: bool,
    /// Ignore received frames with fewer than 8 data bytes (ISO 15765-4 requires DLC 8).
    pub require_full_dlc: bool,
    /// N_As, N_Ar, N_Bs, N_Cr.
    pub timeouts: Timeouts,
}

impl Config {
    /// ISO 15765-4 OBD on classic CAN: DLC 8 padded with 0xAA, BS 0, STmin 0, N_WFTmax 10,
    /// the ISO 15765-4 timeouts, and strict DLC 8 on reception.
    pub const OBD: Config = Config {
        padding: Some(PAD_AA),
        tx_dl: 8,
        block_size: 0,
        st_min: StMin::ZERO,
        max_wait_frames: 10,
        tx_confirm: false,
        require_full_dlc: true,
        timeouts: Timeouts::OBD,
    };

    /// Payload bytes in a single frame of this channel: 7 on classic CAN, TX_DL - 2 on FD.
    /// An invalid `tx_dl` counts as 8 ([`Config::effective_tx_dl`]).
    pub fn single_frame_capacity(&self) -> usize {
        match self.effective_tx_dl() {
            8 => 7,
            dl => dl - 2,
        }
    }

    /// True if frames are sent as CAN FD.
    pub fn is_fd(&self) -> bool {
        self.effective_tx_dl() > 8
    }

    /// The TX_DL actually used: 8 unless `tx_dl` is a valid CAN FD length above 8.
    pub fn effective_tx_dl(&self) -> usize {
        let dl = self.tx_dl as usize;
        if dl > 8 && obd_wire::can::FD_LENGTHS.contains(&dl) {
            dl
        } else {
            8
        }
    }
}

impl Default for Config {
    fn default() -> Self {
        Config::OBD
    }
}
