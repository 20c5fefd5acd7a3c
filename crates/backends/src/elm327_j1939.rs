//! An ELM327 on a SAE J1939 truck: when the OBD-II protocols find nothing (the J1979 init
//! of [`crate::elm327_transport`] failed with the adapter present), the adapter is put on
//! protocol A (`AT SP A`, SAE J1939 on 29-bit CAN at 250 kbit/s, ELM327 data sheet "Using
//! J1939") and listens with `AT MA`: J1939 frames heard make it a truck
//! ([`elm327::blocking::j1939::J1939Session`]); silence keeps the OBD error.

use std::io::{Read, Write};

use elm327::Protocol;
use elm327::at::AtCommand;
use elm327::blocking::Elm327;
use elm327::blocking::j1939::{J1939Session, parse_reply};
use obd_wire::Duration;

use crate::elm327_transport::{ConnectOptions, initialise_keeping};
use crate::open_error::OpenError;

/// How long the adapter listens on protocol A for J1939 traffic (the engine's EEC1 comes
/// every 10-50 ms, SAE J1939-71; address claims and DM1 within a second).
pub const LISTEN: Duration = Duration::from_millis(600);
/// Time allowed for the `AT WS` before a remembered truck's listen.
pub const WARM_START_TIMEOUT: Duration = Duration::from_secs(3);

/// An ELM327 connected: to an OBD-II vehicle, or to a J1939 bus on protocol A.
pub enum ElmOpened<L> {
    /// The J1979 init found the vehicle.
    Obd(Box<Elm327<L>>),
    /// No OBD-II answer; protocol A hears J1939 traffic.
    J1939(Box<J1939Session<L>>),
}

/// [`crate::elm327_transport::initialise_with`], then protocol A when no OBD-II protocol
/// answered and the bus carries J1939 frames; the OBD error otherwise. A truck found is
/// remembered in the protocol cache as protocol A: the next connect on that port by the same
/// adapter (identity line after `AT WS`) listens on protocol A first and skips the OBD-II
/// search when it hears J1939 (a car there costs that listen, then the search as usual).
pub fn initialise_or_j1939<L: Read + Write>(
    driver: Elm327<L>,
    port: &str,
    options: ConnectOptions,
) -> Result<ElmOpened<L>, OpenError> {
    let cache = options.cache.clone();
    let mut driver = driver;
    let remembered = cache
        .as_ref()
        .and_then(|c| c.lookup(port))
        .filter(|e| e.protocol == Protocol::J1939);
    if let Some(e) = remembered {
        let same = driver
            .command(b"ATWS", WARM_START_TIMEOUT)
            .ok()
            .is_some_and(|r| String::from_utf8_lossy(&r).contains(e.identity.as_str()));
        if same {
            match J1939Session::start_keeping(driver) {
                Ok(mut s) => {
                    if hears_j1939(&mut s) {
                        return Ok(ElmOpened::J1939(Box::new(s)));
                    }
                    driver = s.into_driver();
                }
                Err((_, d)) => driver = *d,
            }
        }
    }
    let (obd_error, driver) = match initialise_keeping(driver, port, options) {
        Ok(d) => return Ok(ElmOpened::Obd(Box::new(d))),
        Err((e @ OpenError::Vehicle(_), d)) => (e, d),
        Err((e, _)) => return Err(e),
    };
    let Ok(mut session) = J1939Session::start(*driver) else {
        // An adapter without protocol A: the OBD error stands.
        return Err(obd_error);
    };
    if !hears_j1939(&mut session) {
        return Err(obd_error);
    }
    if let (Some(c), Some(identity)) = (cache.as_ref(), session.identity()) {
        // A speed-up only: a cache that cannot be written costs the next connect a search.
        let _ = c.store(port, &identity, Protocol::J1939);
    }
    Ok(ElmOpened::J1939(Box::new(session)))
}

/// Listens with `AT MA` for [`LISTEN`]: true when a J1939 frame was heard.
fn hears_j1939<L: Read + Write>(session: &mut J1939Session<L>) -> bool {
    session
        .monitor_for(&AtCommand::MonitorAll, LISTEN)
        .map(|text| !parse_reply(&text).messages.is_empty())
        .unwrap_or(false)
}
