//! AT commands (ELM327 data sheet, "AT Command Descriptions"), the obdkit tap commands, and
//! the resets `AT Z` / `AT WS` / `AT D` share.

#[allow(clippy::wildcard_imports)]
use super::*;

impl Interpreter {
    pub(super) fn at_command<E: ObdBus + TapSource>(
        &mut self,
        cmd: AtCommand,
        now: Instant,
        env: &mut E,
    ) {
        use AtCommand as C;
        let s = &mut self.settings;
        match cmd {
            C::Reset => return self.reset(env, true),
            C::WarmStart => return self.reset(env, false),
            C::Defaults => {
                env.close();
                self.settings = Settings::default();
                self.active = None;
            }
            C::Identify => {
                self.out.line(IDENTITY.as_bytes());
                return self.finish();
            }
            C::Describe => {
                self.out.line(DESCRIPTION.as_bytes());
                return self.finish();
            }
            C::Echo(v) => s.echo = v,
            C::Linefeeds(v) => s.linefeeds = v,
            C::Spaces(v) => s.spaces = v,
            C::Headers(v) => s.headers = v,
            C::Dlc(v) => s.dlc = v,
            C::Memory(v) => s.memory = v,
            C::AllowLong(v) => s.allow_long = v,
            C::Responses(v) => s.responses = v,
            C::SetProtocol {
                protocol: Some(Protocol::J1939),
                ..
            }
            | C::TryProtocol {
                protocol: Protocol::J1939,
                ..
            } if !super::J1939 => {
                return self.error(AdapterError::Unknown);
            }
            C::SetProtocol { auto, protocol } => {
                s.auto = auto;
                s.protocol = protocol;
                self.active = None;
                self.latency = None;
                env.close();
            }
            C::TryProtocol { auto, protocol } => {
                s.auto = auto;
                s.protocol = Some(protocol);
                self.active = None;
                self.latency = None;
                env.close();
            }
            C::DescribeProtocol => {
                let auto = s.auto;
                match self.active.or(s.protocol) {
                    Some(p) => {
                        if auto {
                            self.out.raw(b"AUTO, ");
                        }
                        self.out.line(p.description().as_bytes());
                    }
                    None => self.out.line(b"AUTO"),
                }
                return self.finish();
            }
            C::DescribeProtocolNumber => {
                let auto = s.auto;
                match self.active.or(s.protocol) {
                    Some(p) => {
                        if auto {
                            self.out.raw(b"A");
                        }
                        self.out.line(&[p.digit()]);
                    }
                    None => self.out.line(b"A0"),
                }
                return self.finish();
            }
            C::ReadVoltage => {
                let Some(mv) = env.supply_millivolts() else {
                    return self.error(AdapterError::Unknown);
                };
                let tenths = (mv + 50) / 100;
                let mut buf: Vec<u8, 8> = Vec::new();
                let whole = (tenths / 10).min(99);
                if whole >= 10 {
                    let _ = buf.push(b'0' + (whole / 10) as u8);
                }
                let _ = buf.push(b'0' + (whole % 10) as u8);
                let _ = buf.push(b'.');
                let _ = buf.push(b'0' + (tenths % 10) as u8);
                let _ = buf.push(b'V');
                self.out.line(&buf);
                return self.finish();
            }
            C::SetTimeout(v) => s.timeout = v,
            C::AdaptiveTiming(m) => s.adaptive = m,
            C::CanAutoFormat(v) => s.caf = v,
            C::CanFlowControl(v) => s.cfc = v,
            C::SetHeader(h) => s.header = Some(h),
            C::CanPriority(p) => s.can_priority = p,
            C::CanReceiveAddress(f) => s.receive_filter = f,
            C::FlowControlHeader(h) => s.fc_header = Some(h),
            C::FlowControlData(d) => s.fc_data = d,
            C::FlowControlMode(m) => s.fc_mode = m,
            C::MonitorAll => {
                let Some(p) = self.active.or(s.protocol) else {
                    return self.error(AdapterError::UnableToConnect);
                };
                // Protocol A is a CAN bus to listen on at once (no request opens it first).
                if p == Protocol::J1939
                    && let Err(f) = env.start_init(p, now)
                {
                    return self.error(fault_error(f));
                }
                self.mode = Mode::Monitor;
                return;
            }
            C::MonitorDm1 | C::MonitorPgn { .. } => {
                if !super::J1939 || self.active.or(s.protocol) != Some(Protocol::J1939) {
                    // Data sheet: only with a protocol set for J1939 formatting.
                    return self.error(AdapterError::Unknown);
                }
                let (pgn, count) = match cmd {
                    C::MonitorPgn { pgn, count } => (obd_j1939::Pgn::new(pgn), count),
                    _ => (Some(obd_j1939::Pgn::DM1), None),
                };
                let Some(pgn) = pgn else {
                    return self.error(AdapterError::Unknown);
                };
                if let Err(f) = env.start_init(Protocol::J1939, now) {
                    return self.error(fault_error(f));
                }
                self.mode = Mode::J1939Monitor(j1939::Watch::monitor(pgn), count);
                return;
            }
            C::J1939ElmFormat(v) => s.j1939_elm_format = v,
            C::ProtocolClose => {
                self.active = None;
                env.close();
            }
            C::LowPower => self.low_power = true,
            C::BaudRateTimeout(v) => s.baud_timeout = v,
            C::BaudRateDivisor(d) => {
                // `OK` without a prompt at the old rate, then the switch.
                self.out.line(b"OK");
                let old = self.baud;
                self.schedule_switch(BRD_CLOCK / u32::from(d));
                self.mode = Mode::Baud(BaudTry {
                    stage: BaudStage::Switching,
                    old,
                    until: Instant::ZERO,
                });
                // A bare CR later does not start another handshake.
                self.last.clear();
                return;
            }
        }
        self.sync_output_format();
        self.ok();
    }

    pub(super) fn tap_command<E: TapSource>(&mut self, cmd: TapCommand, now: Instant, env: &mut E) {
        match cmd {
            TapCommand::Identify => {
                self.out.line(TAP_IDENTITY.as_bytes());
                self.finish();
            }
            TapCommand::Monitor => {
                let mut any = false;
                for _ in 0..16 {
                    let Some(r) = env.next_cylinder() else { break };
                    write_cylinder(&mut self.out, &r);
                    self.out.eol();
                    any = true;
                }
                if any && let Some(v) = env.verdict() {
                    write_verdict(&mut self.out, &v);
                    self.out.eol();
                }
                if !any {
                    self.out.line(AdapterError::NoData.text().as_bytes());
                }
                self.finish();
            }
            TapCommand::StreamTeeth => self.mode = Mode::TapTeeth(now),
            TapCommand::StreamMonitor => self.mode = Mode::TapMonitor(now),
        }
    }

    /// `AT Z` (`full`: back to the power-on baud rate) or `AT WS` (warm start: the
    /// ELM327 data sheet's "AT WS does not change the baud rate set by AT BRD").
    pub(super) fn reset(&mut self, env: &mut impl ObdBus, full: bool) {
        env.close();
        // A full reset goes back to the power-on rate; the banner comes at that rate.
        if full && self.baud != DEFAULT_BAUD {
            self.schedule_switch(DEFAULT_BAUD);
        }
        self.settings = Settings::default();
        self.active = None;
        self.latency = None;
        self.last.clear();
        self.sync_output_format();
        self.out.eol();
        self.out.eol();
        self.out.line(IDENTITY.as_bytes());
        self.finish();
    }

    pub(super) fn ok(&mut self) {
        self.out.line(b"OK");
        self.finish();
    }
}
