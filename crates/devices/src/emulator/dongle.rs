//! One virtual dongle: the dongle application (`crates/dongle`) on the simulated vehicle
//! ([`CarEnv`]), and the serial timing between the host and the dongle (ELM327 data sheet:
//! 38400 baud by default, 10 bit times per byte).

use std::io::{self, Read, Write};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use ecu_sim::{Protocol, RealClock, Scenario, SimVehicle};
use elm327::dongle::Interpreter;
use obd_wire::{Duration, Instant};

use super::car_env::CarEnv;
use super::link::DongleLink;

/// How the virtual dongle and its car are set up.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DongleOptions {
    /// The protocol the simulated car speaks (the dongle finds it with its search).
    pub protocol: Protocol,
    /// What is wrong with the car.
    pub scenario: Scenario,
    /// Seed of the car's random processes.
    pub seed: u64,
    /// Serial baud rate whose byte time is simulated in both directions; 0 = none.
    pub baud: u32,
    /// Seconds the car has already been driven when the dongle is plugged in.
    pub driven_s: f64,
    /// Plug into the simulated J1939 truck (`ecu_sim::truck`, SAE J1939 on 29-bit CAN at
    /// 250 kbit/s: ELM327 protocol A) instead of the car; `protocol` is then unused.
    pub truck: bool,
}

impl Default for DongleOptions {
    fn default() -> Self {
        DongleOptions {
            protocol: Protocol::Can11_500,
            scenario: Scenario::Healthy,
            seed: 1,
            baud: 38_400,
            driven_s: 0.0,
            truck: false,
        }
    }
}

/// Requests from another thread to a running dongle.
#[derive(Debug, Default)]
pub struct Control {
    /// Stop serving (the server closes its end: a pulled cable).
    pub stop: AtomicBool,
    /// Simulate a supply brown-out: the interpreter prints `LV RESET` and resets.
    pub brown_out: AtomicBool,
}

/// Time of one byte (start, 8 data, stop) at `baud`; zero for baud 0.
pub fn byte_time(baud: u32) -> Duration {
    if baud == 0 {
        Duration::ZERO
    } else {
        Duration(10_000_000u64.div_ceil(baud as u64))
    }
}

/// How long a read waits while idle, and while a request is in progress.
pub(crate) const IDLE_WAIT: std::time::Duration = std::time::Duration::from_millis(5);
pub(crate) const BUSY_WAIT: std::time::Duration = std::time::Duration::from_micros(200);
/// The longest the car is run before input is looked at again.
const PUMP_SLICE: Duration = Duration::from_millis(2);
/// Output is written in chunks of this many bytes, each when its last byte has "arrived".
const CHUNK: usize = 16;

/// One client's adapter: the ELM327 interpreter with its settings (echo, headers,
/// spaces, protocol, timeouts) and the serial timing of its link. The dongle application on
/// the car ([`CarEnv`]) is passed in to every call, so several sessions can take turns on
/// one simulated car.
pub(crate) struct Session {
    pub(crate) interp: Interpreter,
    byte_time: Duration,
    tx_free: Instant,
    rx_free: Instant,
}

impl Session {
    /// A dongle powered at `now` with serial byte time at `baud`; its power-on banner went
    /// out to no one (the client opens the link later).
    pub(crate) fn new(now: Instant, baud: u32) -> Self {
        let mut interp = Interpreter::new();
        interp.power_on();
        let mut sink = [0u8; 64];
        while interp.read_output(&mut sink) > 0 {}
        Session {
            interp,
            byte_time: byte_time(baud),
            tx_free: now,
            rx_free: now,
        }
    }

    /// `n` bytes were read from the host: they arrive one byte time after another on the
    /// serial line; waits (on the bus clock) until the last of them is in.
    pub(crate) fn arrive(&mut self, n: usize, clock: &dyn ecu_sim::Clock) {
        self.rx_free = self.rx_free.max(clock.now()) + Duration(self.byte_time.0 * n as u64);
        clock.wait_until(self.rx_free);
    }

    /// Bytes from the host to the interpreter (after [`arrive`](Self::arrive)).
    pub(crate) fn feed(&mut self, input: &[u8], car: &mut CarEnv) {
        let now = car.clock().now();
        // Frames that ended before this input (late answers to a finished request) reach
        // an interpreter that is not listening, as on the chip.
        if self.interp.is_idle() {
            car.run(&mut self.interp, now);
        }
        let now = car.clock().now();
        self.interp.receive(input, now, car.env_mut());
    }

    /// Run the car a little: a slice while a request is in progress, none while idle.
    pub(crate) fn step(&mut self, car: &mut CarEnv) {
        let slice = if self.interp.is_idle() {
            Duration::ZERO
        } else {
            PUMP_SLICE
        };
        let horizon = car.clock().now() + slice;
        car.run(&mut self.interp, horizon);
    }

    /// A supply brown-out: `LV RESET`, every setting lost.
    pub(crate) fn brown_out(&mut self, car: &mut CarEnv) {
        self.interp.brown_out(car.env_mut());
    }

    /// The interpreter's output to `link`, each chunk when its last byte has "arrived" at
    /// the serial byte time (waits on `clock`); at most `limit` bytes.
    pub(crate) fn write_output<L: Write>(
        &mut self,
        clock: &dyn ecu_sim::Clock,
        link: &mut L,
        limit: usize,
    ) -> io::Result<()> {
        let mut out = [0u8; CHUNK];
        let mut written = 0;
        loop {
            while self.interp.has_output() && written < limit {
                let n = self.interp.read_output(&mut out);
                if n == 0 {
                    break;
                }
                self.tx_free =
                    self.tx_free.max(clock.now()) + Duration(self.byte_time.0 * n as u64);
                clock.wait_until(self.tx_free);
                link.write_all(&out[..n])?;
                written += n;
            }
            // `AT BRD` / `AT Z`: the bytes before the change are out; later ones go at the
            // new rate (byte time simulated when the dongle was made with one).
            let now = clock.now().max(self.tx_free);
            match self.interp.take_baud_change(now) {
                Some(rate) if self.byte_time != Duration::ZERO => self.byte_time = byte_time(rate),
                Some(_) => {}
                None => break,
            }
        }
        link.flush()
    }
}

/// The dongle application on the simulated car.
pub struct VirtualDongle {
    session: Session,
    car: CarEnv,
    baud: u32,
}

impl VirtualDongle {
    /// A dongle plugged into a new simulated car that runs in real time.
    pub fn new(opts: DongleOptions) -> Self {
        if opts.truck {
            let clock: Arc<dyn ecu_sim::Clock + Send + Sync> = Arc::new(RealClock::new());
            let car = CarEnv::truck(opts.scenario, opts.seed, clock);
            let session = Session::new(car.clock().now(), opts.baud);
            return VirtualDongle {
                session,
                car,
                baud: opts.baud,
            };
        }
        let mut v = SimVehicle::with_clock(
            opts.protocol,
            opts.scenario,
            opts.seed,
            Arc::new(RealClock::new()),
        );
        if opts.driven_s > 0.0 {
            v.fast_forward(opts.driven_s);
        }
        Self::on_vehicle(v, opts.baud)
    }

    /// A dongle plugged into `vehicle` (any clock), with serial byte time at `baud`.
    pub fn on_vehicle(vehicle: SimVehicle, baud: u32) -> Self {
        let car = CarEnv::new(vehicle);
        // The dongle was powered when it was plugged into the car, long before a client
        // opened the port: its power-on banner went out to no one.
        let session = Session::new(car.clock().now(), baud);
        VirtualDongle { session, car, baud }
    }

    /// The car and the serial baud rate a new client's link starts at (for a server that
    /// gives every client its own interpreter on this car).
    pub(crate) fn into_car(self) -> (CarEnv, u32) {
        (self.car, self.baud)
    }

    /// The interpreter (settings, active protocol).
    pub fn interpreter(&self) -> &Interpreter {
        &self.session.interp
    }

    /// The dongle application on the simulated car (to inject faults into its ECUs, or
    /// inspect it).
    pub fn car_mut(&mut self) -> &mut CarEnv {
        &mut self.car
    }

    /// Inject faults into the simulated ECUs (both the CAN bus's and the K-line's).
    pub fn set_faults(&mut self, faults: ecu_sim::fault::Faults) {
        self.car.set_faults(faults);
    }

    /// Serve `link` until the peer closes it (`Ok`), `control.stop` is set (`Ok`), or
    /// the link fails (`Err`).
    pub fn serve<L: DongleLink>(&mut self, link: &mut L, control: &Control) -> io::Result<()> {
        let mut waiting_short = false;
        link.set_read_wait(IDLE_WAIT);
        loop {
            if control.stop.load(Ordering::SeqCst) {
                return Ok(());
            }
            if control.brown_out.swap(false, Ordering::SeqCst) {
                self.brown_out();
            }
            let busy = !self.session.interp.is_idle();
            if busy != waiting_short {
                link.set_read_wait(if busy { BUSY_WAIT } else { IDLE_WAIT });
                waiting_short = busy;
            }
            if !self.turn(link)? {
                return Ok(());
            }
        }
    }

    /// A supply brown-out: `LV RESET`, every setting lost.
    pub fn brown_out(&mut self) {
        self.session.brown_out(&mut self.car);
    }

    /// One round of the serve loop: write pending output, read what the host sent (one
    /// read of the link), run the bus a little. `Ok(false)` once the peer closed the link.
    pub fn turn<L: Read + Write>(&mut self, link: &mut L) -> io::Result<bool> {
        let clock = self.car.clock().clone();
        let mut inbuf = [0u8; 256];
        self.session.write_output(&*clock, link, usize::MAX)?;
        match link.read(&mut inbuf) {
            Ok(0) => return Ok(false),
            Ok(n) => {
                self.session.arrive(n, &*clock);
                self.session.feed(&inbuf[..n], &mut self.car);
            }
            Err(e) if elm327::blocking::is_idle(e.kind()) => {}
            Err(e) => return Err(e),
        }
        self.session.step(&mut self.car);
        self.session.write_output(&*clock, link, usize::MAX)?;
        Ok(true)
    }

    /// The host link's rate the dongle works at (38400 until an `AT BRD` handshake).
    pub fn link_rate(&self) -> u32 {
        self.session.interp.baud()
    }
}
