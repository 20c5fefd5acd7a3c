//! Serial byte streams: USB-serial ELM327 / SLCAN / KKL adapters, Bluetooth SPP through its
//! RFCOMM serial device (`/dev/rfcomm0`, bound with `rfcomm bind`: the same code as a USB
//! port), and pseudo-terminals (the virtual dongle).
//!
//! Port names are the operating system's: `/dev/ttyUSB0`, `/dev/rfcomm0` on Linux;
//! `/dev/cu.usbserial-1410` on macOS (the call-out device: its `/dev/tty.*` twin is the
//! dial-in device meant for waiting on a modem's carrier); `COM3` or `\\.\COM12` on Windows
//! (the `\\.\` form is how Windows names COM10 and above; serialport adds it when missing,
//! so `COM12` works as well).
//!
//! Every read is bounded: a read returns within the port's poll timeout with data, or
//! `Err(TimedOut)`; a port whose other end is gone (USB unplugged, pseudo-terminal master
//! closed) reads as end of file (`Ok(0)`), which the drivers report as "disconnected".

use std::io::{self, ErrorKind, Read, Write};
use std::time::Duration;

use serialport::SerialPort;

/// How long one read waits for data before it returns `Err(TimedOut)`.
pub const POLL_TIMEOUT: Duration = Duration::from_millis(5);

/// An open serial port as a `Read + Write` byte stream with bounded reads.
pub struct SerialStream {
    port: Box<dyn SerialPort>,
    path: String,
}

impl core::fmt::Debug for SerialStream {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("SerialStream")
            .field("path", &self.path)
            .finish()
    }
}

/// Why a serial port could not be opened or configured.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SerialError {
    /// The device path.
    pub path: String,
    /// What the operating system said.
    pub message: String,
    /// True when the device does not exist.
    pub not_found: bool,
}

impl core::fmt::Display for SerialError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "{}: {}", self.path, self.message)
    }
}

impl std::error::Error for SerialError {}

fn serial_error(path: &str, e: serialport::Error) -> SerialError {
    let mut message = e.to_string();
    if let Some(hint) = path_hint(path) {
        message.push_str(" (");
        message.push_str(&hint);
        message.push(')');
    }
    SerialError {
        path: path.to_string(),
        not_found: e.kind() == serialport::ErrorKind::NoDevice
            || matches!(e.kind(), serialport::ErrorKind::Io(ErrorKind::NotFound)),
        message,
    }
}

/// The number of a Windows COM port name: `COM3`, `com3` and `\\.\COM12` give 3 and 12;
/// anything else (a Unix device path, `COM`, `COM0`) gives `None`.
pub fn com_port_number(name: &str) -> Option<u32> {
    let bare = name.strip_prefix(r"\\.\").unwrap_or(name);
    let digits = bare.get(..3).filter(|p| p.eq_ignore_ascii_case("COM"))?;
    let n: u32 = bare[digits.len()..].parse().ok()?;
    (n > 0 && bare[3..].bytes().all(|b| b.is_ascii_digit())).then_some(n)
}

/// The macOS call-out device for a dial-in path: `/dev/tty.usbserial-1410` gives
/// `/dev/cu.usbserial-1410`; other paths give `None`.
pub fn callout_twin(path: &str) -> Option<String> {
    path.strip_prefix("/dev/tty.")
        .filter(|rest| !rest.is_empty())
        .map(|rest| format!("/dev/cu.{rest}"))
}

/// Whether the Connect screen offers the port `name` on the OS `os` (a
/// `std::env::consts::OS` value): on macOS each adapter appears twice and only the call-out
/// device (`/dev/cu.*`) is offered, not its dial-in twin (`/dev/tty.*`).
pub fn offered(os: &str, name: &str) -> bool {
    !(os == "macos" && callout_twin(name).is_some())
}

/// A hint for a port name that is probably not what the user meant on this OS: a macOS
/// dial-in device (`/dev/tty.*`, whose call-out twin `/dev/cu.*` is the one to use), a Unix
/// path on Windows, a COM name elsewhere.
pub fn path_hint(path: &str) -> Option<String> {
    hint_for(std::env::consts::OS, path)
}

fn hint_for(os: &str, path: &str) -> Option<String> {
    match os {
        "macos" => callout_twin(path).map(|cu| {
            format!("on macOS open the call-out device {cu}; {path} is its dial-in twin")
        }),
        "windows" if path.starts_with("/dev/") => Some(
            "Windows names serial ports COM1, COM2, ...: see Device Manager, Ports (COM & LPT)"
                .into(),
        ),
        "windows" => None,
        _ if com_port_number(path).is_some() => Some(format!(
            "{path} is a Windows port name; here serial ports are /dev/tty* devices"
        )),
        _ => None,
    }
}

/// True when an I/O error means the port's other end is gone.
pub fn is_hangup(e: &io::Error) -> bool {
    // EIO (5): a pseudo-terminal whose master closed, a USB adapter unplugged; ENXIO (6) and
    // ENODEV (19): the device node vanished. serialport reports POLLHUP as BrokenPipe.
    matches!(
        e.kind(),
        ErrorKind::BrokenPipe | ErrorKind::UnexpectedEof | ErrorKind::NotConnected
    ) || matches!(e.raw_os_error(), Some(5 | 6 | 19))
        || (e.kind() == ErrorKind::Other && e.to_string().contains("I/O error"))
}

impl SerialStream {
    /// Open `path` (see the module text for each OS's names) at `baud` 8N1, no flow control, with bounded reads.
    pub fn open(path: &str, baud: u32) -> Result<SerialStream, SerialError> {
        let port = serialport::new(path, baud)
            .data_bits(serialport::DataBits::Eight)
            .parity(serialport::Parity::None)
            .stop_bits(serialport::StopBits::One)
            .flow_control(serialport::FlowControl::None)
            .timeout(POLL_TIMEOUT)
            .open()
            .map_err(|e| serial_error(path, e))?;
        Ok(SerialStream {
            port,
            path: path.to_string(),
        })
    }

    /// Wrap a port opened elsewhere (e.g. one end of `TTYPort::pair()`).
    pub fn from_port(port: Box<dyn SerialPort>, path: &str) -> SerialStream {
        SerialStream {
            port,
            path: path.to_string(),
        }
    }

    /// The device path.
    pub fn path(&self) -> &str {
        &self.path
    }

    /// Change the baud rate (the ELM327 baud search, KKL's 10400 baud).
    pub fn set_baud(&mut self, baud: u32) -> Result<(), SerialError> {
        self.port
            .set_baud_rate(baud)
            .map_err(|e| serial_error(&self.path, e))
    }

    /// The baud rate the port is set to.
    pub fn baud(&self) -> Option<u32> {
        self.port.baud_rate().ok()
    }

    /// Change how long one read waits.
    pub fn set_poll_timeout(&mut self, t: Duration) -> Result<(), SerialError> {
        self.port
            .set_timeout(t)
            .map_err(|e| serial_error(&self.path, e))
    }

    /// Hold TXD in the break (space, logic 0) condition or release it (K-line bit-banging).
    pub fn set_break(&mut self, on: bool) -> Result<(), SerialError> {
        let r = if on {
            self.port.set_break()
        } else {
            self.port.clear_break()
        };
        r.map_err(|e| serial_error(&self.path, e))
    }

    /// Drop whatever the OS buffered in both directions.
    pub fn discard_buffers(&mut self) -> Result<(), SerialError> {
        self.port
            .clear(serialport::ClearBuffer::All)
            .map_err(|e| serial_error(&self.path, e))
    }
}

impl Read for SerialStream {
    /// `Ok(0)` once the other end is gone; `Err(TimedOut)` after [`POLL_TIMEOUT`] without data.
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        match self.port.read(buf) {
            Err(e) if is_hangup(&e) => Ok(0),
            r => r,
        }
    }
}

impl Write for SerialStream {
    /// Bytes written to a port whose other end is gone are dropped, as on a UART whose
    /// cable was pulled: the next read reports the hang-up as end of file, which the
    /// drivers turn into "disconnected".
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        match self.port.write(buf) {
            Err(e) if is_hangup(&e) => Ok(buf.len()),
            r => r,
        }
    }
    fn flush(&mut self) -> io::Result<()> {
        // tcdrain on a pseudo-terminal can report errors that mean nothing for a byte
        // stream; data written is already in the kernel's buffer.
        let _ = self.port.flush();
        Ok(())
    }
}

/// The `AT BRD` divisors tried before streaming the misfire tap, fastest first, with the
/// standard host rate each stands for (4 MHz / 0x08 = 500 000 exactly; 4 MHz / 0x23 =
/// 114 286, 0.8 % from 115 200, inside a UART's tolerance).
pub const TAP_DIVISORS: [(u8, u32); 2] = [(0x08, 500_000), (0x23, 115_200)];

/// Raises an adapter on a serial port from `current` to the fastest rate of
/// [`TAP_DIVISORS`] that survives the `AT BRD` handshake
/// ([`Elm327::try_baud_divisor`]); an adapter that answers `?` or fails every handshake
/// stays at `current`. Returns the rate in use.
pub fn raise_baud<C: elm327::blocking::Clock>(
    elm: &mut elm327::blocking::Elm327<SerialStream, C>,
    current: u32,
) -> Result<u32, elm327::blocking::DriverError> {
    raise_baud_with(elm, current, |port, rate| {
        port.set_baud(rate).map_err(io::Error::other)
    })
}

/// [`raise_baud`] on any link, `switch` setting the host end's rate (a no-op on a virtual
/// line or TCP bridge).
pub fn raise_baud_with<L: Read + Write, C: elm327::blocking::Clock>(
    elm: &mut elm327::blocking::Elm327<L, C>,
    current: u32,
    mut switch: impl FnMut(&mut L, u32) -> io::Result<()>,
) -> Result<u32, elm327::blocking::DriverError> {
    let step = obd_wire::Duration::from_millis(200);
    for (divisor, rate) in TAP_DIVISORS {
        match elm.try_baud_divisor(divisor, rate, current, step, &mut switch)? {
            Some(r) => return Ok(r),
            None => continue,
        }
    }
    Ok(current)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn com_port_names() {
        assert_eq!(com_port_number("COM3"), Some(3));
        assert_eq!(com_port_number("com7"), Some(7));
        assert_eq!(com_port_number(r"\\.\COM12"), Some(12));
        assert_eq!(com_port_number(r"\\.\com256"), Some(256));
        for not in [
            "COM",
            "COM0",
            "COM3x",
            "COMx3",
            "/dev/ttyUSB0",
            "CO",
            "",
            r"\\.\",
        ] {
            assert_eq!(com_port_number(not), None, "{not}");
        }
    }

    #[test]
    fn macos_ports_are_call_out_devices() {
        assert_eq!(
            callout_twin("/dev/tty.usbserial-1410").as_deref(),
            Some("/dev/cu.usbserial-1410")
        );
        assert_eq!(callout_twin("/dev/tty."), None);
        assert_eq!(callout_twin("/dev/ttyUSB0"), None);
        assert_eq!(callout_twin("/dev/cu.OBDII"), None);
        assert!(!offered("macos", "/dev/tty.OBDII"));
        assert!(offered("macos", "/dev/cu.OBDII"));
        assert!(offered("linux", "/dev/ttyUSB0"));
        let h = hint_for("macos", "/dev/tty.OBDII").unwrap();
        assert!(h.contains("/dev/cu.OBDII"), "{h}");
        assert_eq!(hint_for("macos", "/dev/cu.OBDII"), None);
    }

    #[test]
    fn hints_for_the_other_os_names() {
        assert!(
            hint_for("windows", "/dev/ttyUSB0")
                .unwrap()
                .contains("COM1")
        );
        assert_eq!(hint_for("windows", "COM3"), None);
        assert!(hint_for("linux", "COM3").unwrap().contains("Windows"));
        assert_eq!(hint_for("linux", "/dev/ttyUSB0"), None);
    }
}
