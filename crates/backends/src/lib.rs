//! Host links: serial, TCP, SocketCAN, SLCAN and KKL adapters behind one vehicle transport.
#![forbid(unsafe_code)]

pub mod can_link;
pub mod can_transport;
pub mod detect;
pub mod kline_link;
pub mod kline_transport;
pub mod sim;
