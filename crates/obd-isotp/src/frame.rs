//! Building padded CAN frames from an N_PDU (ISO 15765-2 §10.4.2 padding, ISO 15765-4 DLC 8).

use obd_wire::{CanFrame, CanId};

use crate::config::{Config, PAD_CC};
use crate::pci::{PciError, Repr};

/// Encodes `repr` into a CAN frame for `id`, padded per `config`: classic frames to 8 bytes
/// if padding is on; CAN FD frames to at least 8 bytes if padding is on and always up to
/// the next valid FD length (ISO 15765-2 §10.4.2.2, ISO 11898-1 Table 5).
pub fn build(id: CanId, repr: &Repr<'_>, config: &Config) -> Result<CanFrame, PciError> {
    let mut buf = [0u8; 64];
    let tx_dl = config.effective_tx_dl();
    let n = repr.emit(&mut buf[..tx_dl])?;
    if tx_dl > 8 {
        // With padding on, short frames are padded to 8 as on classic CAN.
        let min = if config.padding.is_some() {
            n.max(8)
        } else {
            n
        };
        let len = obd_wire::can::FD_LENGTHS
            .iter()
            .copied()
            .find(|&l| l >= min)
            .ok_or(PciError::BufferTooSmall)?;
        buf[n..len].fill(config.padding.unwrap_or(PAD_CC));
        CanFrame::new_fd(id, &buf[..len]).map_err(|_| PciError::BufferTooSmall)
    } else {
        let len = match config.padding {
            Some(pad) => {
                buf[n..8].fill(pad);
                8
            }
            None => n,
        };
        CanFrame::new(id, &buf[..len]).map_err(|_| PciError::BufferTooSmall)
    }
}
