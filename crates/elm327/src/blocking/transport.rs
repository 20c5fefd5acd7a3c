//! The ELM327 driver as a J1979 transport: one request in, one reply per ECU out.
//!
//! `obd-service` (branch `service`) is to define `obd_service::Transport`; until it lands
//! on `main` this module defines the same shape locally, to be replaced by an `impl` of
//! that trait.

use std::collections::BTreeMap;
use std::io::{Read, Write};
use std::vec::Vec;

use obd_wire::CanId;

use super::clock::Clock;
use super::driver::{DriverError, Elm327};
use crate::protocol::Family;
use crate::reply::{AdapterError, Header, ReplyError, Response};

/// Who sent a reply.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum EcuAddress {
    /// A CAN identifier (`7E8`, `18DAF110`).
    Can(u32),
    /// A J1850 / K-line source address (`10`).
    Node(u8),
    /// Headers were off: the sender is not known.
    Unknown,
}

impl From<Option<Header>> for EcuAddress {
    fn from(h: Option<Header>) -> Self {
        match h {
            Some(Header::Can(CanId::Standard(id))) => EcuAddress::Can(id as u32),
            Some(Header::Can(CanId::Extended(id))) => EcuAddress::Can(id),
            Some(Header::NonCan { source, .. }) => EcuAddress::Node(source),
            None => EcuAddress::Unknown,
        }
    }
}

/// One ECU's reply to a request: the J1979 message (`41 0C 1A F8`).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct EcuReply {
    /// The sender.
    pub ecu: EcuAddress,
    /// The message bytes, service ID first.
    pub data: Vec<u8>,
}

/// How the vehicle's messages are framed (decides e.g. how DTC lists are counted).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Framing {
    /// ISO 15765-4 CAN, 11-bit identifiers.
    Can11,
    /// ISO 15765-4 CAN, 29-bit identifiers.
    Can29,
    /// SAE J1850, ISO 9141-2 or ISO 14230-4: one message per response line.
    NonCan,
}

/// Why a request failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TransportError {
    /// No ECU answered (`NO DATA`).
    NoResponse,
    /// The adapter printed an error message.
    Adapter(AdapterError),
    /// The reply could not be read.
    Malformed(ReplyError),
    /// The adapter did not finish its reply in time.
    Timeout,
    /// The link is gone or failed, or init failed.
    Link(DriverError),
}

impl From<DriverError> for TransportError {
    fn from(e: DriverError) -> Self {
        match e {
            DriverError::Reply(ReplyError::Adapter(AdapterError::NoData)) => {
                TransportError::NoResponse
            }
            DriverError::Reply(ReplyError::Adapter(a)) => TransportError::Adapter(a),
            DriverError::Reply(r) => TransportError::Malformed(r),
            DriverError::Exchange(crate::host::ExchangeError::Timeout) => TransportError::Timeout,
            other => TransportError::Link(other),
        }
    }
}

/// A J1979 transport (the shape `obd_service::Transport` is to have).
pub trait Transport {
    /// Send one request (service ID first) and collect every ECU's reply.
    fn request(&mut self, req: &[u8]) -> Result<Vec<EcuReply>, TransportError>;
    /// The framing of the vehicle's protocol.
    fn framing(&self) -> Framing;
}

fn replies(r: Response) -> Vec<EcuReply> {
    r.messages
        .into_iter()
        .map(|m| EcuReply {
            ecu: m.source.into(),
            data: m.data.to_vec(),
        })
        .collect()
}

impl<L: Read + Write, C: Clock> Elm327<L, C> {
    /// Several service 01 PIDs as one request when the adapter and vehicle take it, or one
    /// request per PID merged per ECU into the multi-PID reply form `41 p1 d.. p2 d..`.
    fn split_pids(&mut self, req: &[u8]) -> Result<Vec<EcuReply>, TransportError> {
        let mut merged: BTreeMap<EcuAddress, Vec<u8>> = BTreeMap::new();
        let mut order: Vec<EcuAddress> = Vec::new();
        let mut any = false;
        for &pid in &req[1..] {
            let part = match self.request(&[0x01, pid]) {
                Ok(r) => r,
                Err(DriverError::Reply(ReplyError::Adapter(AdapterError::NoData))) => continue,
                Err(e) => return Err(e.into()),
            };
            for m in replies(part) {
                any = true;
                let entry = merged.entry(m.ecu).or_insert_with(|| {
                    order.push(m.ecu);
                    std::vec![0x41]
                });
                entry.extend_from_slice(m.data.get(1..).unwrap_or(&[]));
            }
        }
        if !any {
            return Err(TransportError::NoResponse);
        }
        Ok(order
            .into_iter()
            .map(|ecu| EcuReply {
                ecu,
                data: merged.remove(&ecu).unwrap_or_default(),
            })
            .collect())
    }
}

impl<L: Read + Write, C: Clock> Transport for Elm327<L, C> {
    fn request(&mut self, req: &[u8]) -> Result<Vec<EcuReply>, TransportError> {
        if self.session().is_none() {
            self.init()?;
        }
        let multi = req.first() == Some(&0x01) && req.len() > 2;
        if multi
            && !self
                .session()
                .is_some_and(|s| s.caps.multi_pid && req.len() <= 7)
        {
            return self.split_pids(req);
        }
        match Elm327::request(self, req) {
            Ok(r) => Ok(replies(r)),
            Err(DriverError::Reply(ReplyError::Adapter(AdapterError::Unknown))) if multi => {
                // Fallback: the adapter refused the multi-PID line.
                self.disable_multi_pid();
                self.split_pids(req)
            }
            Err(e) => Err(e.into()),
        }
    }

    fn framing(&self) -> Framing {
        match self.session().map(|s| s.protocol.family()) {
            Some(Family::Can29) => Framing::Can29,
            Some(Family::NonCan) => Framing::NonCan,
            _ => Framing::Can11,
        }
    }
}
