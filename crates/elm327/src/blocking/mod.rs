//! The blocking host shell (feature `std`): drives the sans-IO [`host`](crate::host) core over
//! any `std::io::Read + Write` link (serial port, TCP socket, pseudo-terminal) with a
//! deadline per read, and offers the result as the J1979 transport `obd_service::Transport`.
//!
//! The link's `read` must return within a short time when no data comes (a serial port's
//! timeout, `TcpStream::set_read_timeout`): `Err(TimedOut | WouldBlock)` or `Ok(n)`. `Ok(0)`
//! is end of file: the link is gone.

pub mod driver;
pub mod j1939;
pub mod physical;
mod replies;
pub mod transport;

pub use driver::{DriverError, Elm327, ProgressSink, Stats, is_idle};
/// The clock the shell reads deadlines from and waits on (obd-wire's, shared by every host).
pub use obd_wire::clock::{Clock, RealClock};
pub use transport::transport_error;
