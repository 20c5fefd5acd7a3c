//! ELM327 exchange transcripts (`protocol-tests/transcripts/*.txt`) and a fake adapter that
//! replays them (test code only: it answers each request with the transcript's reply).
//!
//! File format: header lines `key: value` first, then exchanges. `> COMMAND [@auto | @N]`
//! starts an exchange (the reply follows, one line each, until the next `>`); `@auto`
//! applies while the adapter is still in its automatic search, `@N` while protocol N is
//! set by hand (`AT SP N` / `AT TP N`). A reply line `(no prompt)` means the adapter never
//! ends that reply (an endless `SEARCHING...`). `#` starts a comment line.
//!
//! Headers: `source:` (where the bytes come from), `protocol:` (the ELM327 number of the
//! vehicle's protocol), `adapter:` (the identity line), `recorded:` (`headers=0/1
//! spaces=0/1`: how the data lines are written), `quirks:` (`echo-always`, `refuse=CMD`
//! for each command the adapter answers `?`), `note:`.
//!
//! Rendering: data lines are sent with the spaces the client set (`AT S0/S1`) and, for a
//! recording with headers, with or without them as the client set (`AT H0/H1`; CAN single
//! frames, the headers-off multi-frame form, K-line header and check byte). A recording
//! without headers cannot show them: `AT H1` is refused (`?`), so the client reads them
//! as recorded. Echo (`AT E0/E1`) and line feeds (`AT L0/L1`) follow the client too.
//! AT commands the transcript does not list get the ELM327 data sheet's answers.

use std::collections::VecDeque;
use std::io::{self, Read, Write};

/// When an exchange applies.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum When {
    /// Whatever the protocol setting.
    Any,
    /// During the adapter's automatic search (`AT SP 0`, before a protocol was found).
    Auto,
    /// With protocol N set by hand.
    Fixed(u8),
}

/// One request and its reply.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Exchange {
    /// The command, upper case, spaces removed.
    pub command: String,
    /// When it applies.
    pub when: When,
    /// The reply lines.
    pub reply: Vec<String>,
    /// The reply never ends with a prompt.
    pub hangs: bool,
}

/// A parsed transcript.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Transcript {
    /// The file name without `.txt`.
    pub name: String,
    /// Where the bytes come from.
    pub source: String,
    /// The vehicle's protocol (ELM327 number).
    pub protocol: u8,
    /// The adapter's identity line.
    pub adapter: String,
    /// Data lines carry headers.
    pub headers: bool,
    /// Data lines carry spaces.
    pub spaces: bool,
    /// Echo after `AT E0`.
    pub echo_always: bool,
    /// Commands answered `?`.
    pub refuse: Vec<String>,
    /// The exchanges in file order.
    pub exchanges: Vec<Exchange>,
}

fn norm(cmd: &str) -> String {
    cmd.chars()
        .filter(|c| !c.is_whitespace())
        .collect::<String>()
        .to_uppercase()
}

impl Transcript {
    /// Parse the text of a transcript named `name`.
    pub fn parse(name: &str, text: &str) -> Result<Transcript, String> {
        let mut t = Transcript {
            name: name.to_string(),
            source: String::new(),
            protocol: 0,
            adapter: "ELM327 v1.5".into(),
            headers: true,
            spaces: true,
            echo_always: false,
            refuse: Vec::new(),
            exchanges: Vec::new(),
        };
        for (n, raw) in text.lines().enumerate() {
            let line = raw.trim_end();
            if line.trim().is_empty() || line.starts_with('#') {
                continue;
            }
            if let Some(cmd) = line.strip_prefix('>') {
                let (cmd, when) = match cmd.split_once('@') {
                    Some((c, w)) if w.trim() == "auto" => (c, When::Auto),
                    Some((c, w)) => (
                        c,
                        When::Fixed(
                            u8::from_str_radix(w.trim(), 16)
                                .map_err(|_| format!("{name}:{}: bad @protocol", n + 1))?,
                        ),
                    ),
                    None => (cmd, When::Any),
                };
                t.exchanges.push(Exchange {
                    command: norm(cmd),
                    when,
                    reply: Vec::new(),
                    hangs: false,
                });
                continue;
            }
            if let Some(x) = t.exchanges.last_mut() {
                if line.trim() == "(no prompt)" {
                    x.hangs = true;
                } else {
                    x.reply.push(line.trim().to_string());
                }
                continue;
            }
            let (k, v) = line
                .split_once(':')
                .ok_or_else(|| format!("{name}:{}: expected `key: value`", n + 1))?;
            let v = v.trim();
            match k.trim() {
                "source" => t.source = v.to_string(),
                "protocol" => {
                    t.protocol = u8::from_str_radix(v, 16)
                        .map_err(|_| format!("{name}: bad protocol {v:?}"))?
                }
                "adapter" => t.adapter = v.to_string(),
                "recorded" => {
                    for kv in v.split_whitespace() {
                        match kv {
                            "headers=0" => t.headers = false,
                            "headers=1" => t.headers = true,
                            "spaces=0" => t.spaces = false,
                            "spaces=1" => t.spaces = true,
                            other => return Err(format!("{name}: recorded {other:?}")),
                        }
                    }
                }
                "quirks" => {
                    for q in v.split_whitespace() {
                        if q == "echo-always" {
                            t.echo_always = true;
                        } else if let Some(c) = q.strip_prefix("refuse=") {
                            t.refuse.push(norm(c));
                        } else {
                            return Err(format!("{name}: quirk {q:?}"));
                        }
                    }
                }
                "note" | "vehicle" => {}
                other => return Err(format!("{name}: unknown header {other:?}")),
            }
        }
        if t.source.is_empty() || t.protocol == 0 {
            return Err(format!("{name}: needs source: and protocol:"));
        }
        Ok(t)
    }

    /// Every transcript in `dir` (`*.txt`), sorted by name.
    pub fn load_dir(dir: &std::path::Path) -> Result<Vec<Transcript>, String> {
        let mut names: Vec<_> = std::fs::read_dir(dir)
            .map_err(|e| format!("{}: {e}", dir.display()))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "txt"))
            .collect();
        names.sort();
        names
            .iter()
            .map(|p| {
                let text = std::fs::read_to_string(p).map_err(|e| e.to_string())?;
                let name = p.file_stem().unwrap_or_default().to_string_lossy();
                Transcript::parse(&name, &text)
            })
            .collect()
    }

    /// The transcript `name` of the repository's corpus.
    pub fn corpus(name: &str) -> Transcript {
        // This file is also compiled into other packages' tests (`#[path]`): the corpus is
        // `protocol-tests/transcripts` of the workspace either way.
        let here = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        let dir = if here.join("transcripts").is_dir() {
            here.join("transcripts")
        } else {
            here.join("../protocol-tests/transcripts")
        };
        let path = dir.join(format!("{name}.txt"));
        let text =
            std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        Transcript::parse(name, &text).unwrap_or_else(|e| panic!("{e}"))
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum ProtocolSetting {
    Auto { found: bool },
    Fixed(u8),
}

/// The fake adapter: write commands to it, read its replies.
#[derive(Debug)]
pub struct ReplayAdapter {
    /// The transcript replayed.
    pub t: Transcript,
    echo: bool,
    headers: bool,
    spaces: bool,
    linefeeds: bool,
    protocol: ProtocolSetting,
    line: Vec<u8>,
    out: VecDeque<u8>,
    hanging: bool,
    last: String,
    /// Every command line received, in order.
    pub received: Vec<String>,
}

fn is_hex_line(l: &str) -> bool {
    let body: String = l.chars().filter(|c| *c != ' ').collect();
    !body.is_empty()
        && body
            .split_once(':')
            .map_or(body.as_str(), |(_, r)| r)
            .chars()
            .all(|c| c.is_ascii_hexdigit())
        && body.chars().any(|c| c.is_ascii_hexdigit())
}

fn pairs(hex: &str) -> String {
    let b = hex.as_bytes();
    b.chunks(2)
        .map(|c| String::from_utf8_lossy(c).into_owned())
        .collect::<Vec<_>>()
        .join(" ")
}

impl ReplayAdapter {
    /// A freshly powered adapter replaying `t`.
    pub fn new(t: Transcript) -> Self {
        ReplayAdapter {
            t,
            echo: true,
            headers: false,
            spaces: true,
            linefeeds: false,
            protocol: ProtocolSetting::Auto { found: false },
            line: Vec::new(),
            out: VecDeque::new(),
            hanging: false,
            last: String::new(),
            received: Vec::new(),
        }
    }

    fn is_can(&self) -> bool {
        (6..=9).contains(&self.t.protocol)
    }

    fn id_digits(&self) -> usize {
        if matches!(self.t.protocol, 7 | 9) {
            8
        } else {
            3
        }
    }

    fn push_line(&mut self, s: &str) {
        self.out.extend(s.bytes());
        self.out.push_back(b'\r');
        if self.linefeeds {
            self.out.push_back(b'\n');
        }
    }

    fn prompt(&mut self) {
        self.push_line("");
        self.out.push_back(b'>');
    }

    /// One data line as the client's settings print it (one or more lines).
    fn render(&self, l: &str) -> Vec<String> {
        if !is_hex_line(l) {
            return vec![l.to_string()];
        }
        let digits: String = l.chars().filter(|c| *c != ' ').collect();
        let seg = digits.contains(':');
        let mut out: Vec<String> = Vec::new();
        let whole = if self.is_can() {
            digits.len() % 2 == self.id_digits() % 2
        } else {
            digits.len() % 2 == 0
        };
        if self.t.headers && !self.headers && !seg && whole {
            // Headers off: drop what AT H1 adds (ELM327 data sheet, "CAN messages and
            // headers"; K-line: 3 header bytes and the check byte).
            if self.is_can() {
                let body = &digits[self.id_digits()..];
                let b: Vec<u8> = (0..body.len() / 2)
                    .filter_map(|i| u8::from_str_radix(&body[2 * i..2 * i + 2], 16).ok())
                    .collect();
                match b.first().map(|p| p >> 4) {
                    Some(0) => {
                        let n = (b[0] & 0x0F) as usize;
                        out.push(hex(&b[1..(1 + n).min(b.len())]));
                    }
                    Some(1) if b.len() >= 2 => {
                        let len = ((b[0] as usize & 0x0F) << 8) | b[1] as usize;
                        out.push(format!("{len:03X}"));
                        out.push(format!("0:{}", hex(&b[2..])));
                    }
                    Some(2) => out.push(format!("{:X}:{}", b[0] & 0x0F, hex(&b[1..]))),
                    _ => out.push(body.to_string()),
                }
            } else {
                let b: Vec<u8> = (0..digits.len() / 2)
                    .filter_map(|i| u8::from_str_radix(&digits[2 * i..2 * i + 2], 16).ok())
                    .collect();
                let with_len = b.first().is_some_and(|f| f & 0x80 != 0);
                let data = if with_len && b.len() >= 3 {
                    let n = (b[0] & 0x3F) as usize;
                    &b[3..(3 + n).min(b.len())]
                } else if b.len() >= 4 {
                    &b[3..b.len() - 1]
                } else {
                    &b[..]
                };
                out.push(hex(data));
            }
        } else {
            out.push(digits.clone());
        }
        out.into_iter()
            .map(|d| {
                if !self.spaces {
                    return d;
                }
                match d.split_once(':') {
                    Some((i, r)) => format!("{i}: {}", pairs(r)),
                    None if self.headers && self.t.headers && self.is_can() && d.len() > 8 => {
                        let n = self.id_digits();
                        let id = if n == 3 {
                            d[..3].to_string()
                        } else {
                            pairs(&d[..8])
                        };
                        format!("{id} {}", pairs(&d[n..]))
                    }
                    None if d.len() % 2 == 1 => d,
                    None => pairs(&d),
                }
            })
            .collect()
    }

    fn at(&mut self, cmd: &str) -> Vec<String> {
        let c = &cmd[2..];
        let ok = || vec!["OK".to_string()];
        let set = |v: &str| v.ends_with('1');
        match c {
            "Z" | "WS" => {
                self.echo = true;
                self.headers = false;
                self.spaces = true;
                self.linefeeds = false;
                self.protocol = ProtocolSetting::Auto { found: false };
                vec![String::new(), self.t.adapter.clone()]
            }
            "I" => vec![self.t.adapter.clone()],
            "@1" => vec!["OBDII to RS232 Interpreter".into()],
            "RV" => vec!["12.6V".into()],
            "E0" | "E1" => {
                self.echo = set(c);
                ok()
            }
            "H0" | "H1" if c == "H1" && !self.t.headers => vec!["?".into()],
            "H0" | "H1" => {
                self.headers = set(c);
                ok()
            }
            "S0" | "S1" => {
                self.spaces = set(c);
                ok()
            }
            "L0" | "L1" => {
                self.linefeeds = set(c);
                ok()
            }
            "DPN" => vec![match self.protocol {
                ProtocolSetting::Auto { found: true } => format!("A{:X}", self.t.protocol),
                ProtocolSetting::Auto { found: false } => "A0".into(),
                ProtocolSetting::Fixed(n) => format!("{n:X}"),
            }],
            "DP" => vec![match self.protocol {
                ProtocolSetting::Auto { found: false } => "AUTO".into(),
                _ => "ISO 15765-4 (CAN 11/500)".into(),
            }],
            _ if c.starts_with("SP") || c.starts_with("TP") => {
                let arg = &c[2..];
                let digit = arg.trim_start_matches('A');
                match u8::from_str_radix(digit, 16) {
                    Ok(0) => self.protocol = ProtocolSetting::Auto { found: false },
                    Ok(n) if arg.starts_with('A') => {
                        self.protocol = ProtocolSetting::Auto {
                            found: n == self.t.protocol,
                        }
                    }
                    Ok(n) if n <= 0xC => self.protocol = ProtocolSetting::Fixed(n),
                    _ => return vec!["?".into()],
                }
                ok()
            }
            _ if ["AT0", "AT1", "AT2", "CAF1", "D", "M0", "D0"].contains(&c)
                || (c.starts_with("ST") && c.len() == 4) =>
            {
                ok()
            }
            _ => vec!["?".into()],
        }
    }

    fn obd(&mut self, cmd: &str) -> (Vec<String>, bool) {
        // The response-count digit (ELM327 data sheet, "Setting the number of responses").
        let key = if cmd.len() % 2 == 1 {
            &cmd[..cmd.len() - 1]
        } else {
            cmd
        };
        let find = |w: When| {
            self.t
                .exchanges
                .iter()
                .find(|x| x.command == key && x.when == w)
                .cloned()
        };
        let car = self.t.protocol;
        let pick = match self.protocol {
            ProtocolSetting::Fixed(n) => match find(When::Fixed(n)) {
                Some(x) => Some((x, false)),
                None if n == car => find(When::Any).map(|x| (x, false)),
                None => {
                    let fail = match n {
                        3..=5 => "BUS INIT: ...ERROR",
                        _ => "NO DATA",
                    };
                    return (vec![fail.into()], false);
                }
            },
            ProtocolSetting::Auto { found: false } => match find(When::Auto) {
                Some(x) => Some((x, false)),
                None => find(When::Any).map(|x| (x, true)),
            },
            ProtocolSetting::Auto { found: true } => find(When::Any)
                .or_else(|| find(When::Auto))
                .map(|x| (x, false)),
        };
        let Some((x, searching)) = pick else {
            return (vec!["NO DATA".into()], false);
        };
        let data = x.reply.iter().any(|l| is_hex_line(l));
        if matches!(self.protocol, ProtocolSetting::Auto { found: false }) && data {
            self.protocol = ProtocolSetting::Auto { found: true };
        }
        let mut lines = Vec::new();
        if searching {
            lines.push("SEARCHING...".to_string());
        }
        for l in &x.reply {
            lines.extend(self.render(l));
        }
        (lines, x.hangs)
    }

    fn command(&mut self, raw: &str) {
        let mut cmd = norm(raw);
        if cmd.is_empty() {
            cmd = self.last.clone();
        }
        self.received.push(cmd.clone());
        if self.echo || self.t.echo_always {
            self.out.extend(raw.bytes());
            self.out.push_back(b'\r');
        }
        if self.t.refuse.contains(&cmd) {
            self.push_line("?");
            return self.prompt();
        }
        let listed = self
            .t
            .exchanges
            .iter()
            .find(|x| x.command == cmd && cmd.starts_with("AT"))
            .cloned();
        let (lines, hangs) = if cmd.starts_with("AT") {
            let default = self.at(&cmd);
            match listed {
                Some(x) => (x.reply.clone(), x.hangs),
                None => (default, false),
            }
        } else {
            self.last = cmd.clone();
            self.obd(&cmd)
        };
        for l in lines {
            self.push_line(&l);
        }
        if hangs {
            self.hanging = true;
        } else {
            self.prompt();
        }
    }
}

fn hex(b: &[u8]) -> String {
    b.iter().map(|x| format!("{x:02X}")).collect()
}

impl Write for ReplayAdapter {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        for &b in buf {
            if self.hanging {
                // Any character stops the operation (ELM327 data sheet, "STOPPED").
                self.hanging = false;
                self.push_line("STOPPED");
                self.prompt();
                continue;
            }
            match b {
                b'\r' => {
                    let line = String::from_utf8_lossy(&self.line).into_owned();
                    self.line.clear();
                    self.command(&line);
                }
                b'\n' | 0 => {}
                _ => self.line.push(b),
            }
        }
        Ok(buf.len())
    }

    fn flush(&mut self) -> io::Result<()> {
        Ok(())
    }
}

impl Read for ReplayAdapter {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        if self.out.is_empty() {
            return Err(io::ErrorKind::WouldBlock.into());
        }
        let n = buf.len().min(self.out.len());
        for slot in buf[..n].iter_mut() {
            *slot = self.out.pop_front().unwrap_or(0);
        }
        Ok(n)
    }
}

/// The commands a served adapter received, shared with the test.
pub type Received = std::sync::Arc<std::sync::Mutex<Vec<String>>>;

/// Serve `t` on a TCP port of 127.0.0.1 (as a WiFi adapter would), one connection at a
/// time, each with a freshly powered adapter; returns the port and the commands received.
pub fn serve_tcp(t: Transcript) -> (u16, Received) {
    let l = std::net::TcpListener::bind("127.0.0.1:0").expect("bind");
    let port = l.local_addr().expect("addr").port();
    let received: Received = Default::default();
    let log = received.clone();
    std::thread::spawn(move || {
        while let Ok((s, _)) = l.accept() {
            serve_one(s, t.clone(), &log);
        }
    });
    (port, received)
}

fn serve_one(mut s: std::net::TcpStream, t: Transcript, log: &Received) {
    {
        let _ = s.set_read_timeout(Some(std::time::Duration::from_millis(2)));
        let _ = s.set_nodelay(true);
        let mut a = ReplayAdapter::new(t);
        let mut buf = [0u8; 512];
        loop {
            match s.read(&mut buf) {
                Ok(0) => return,
                Ok(n) => {
                    let _ = a.write(&buf[..n]);
                    if let Ok(mut l) = log.lock() {
                        l.append(&mut a.received);
                    }
                }
                Err(e)
                    if matches!(
                        e.kind(),
                        io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut
                    ) => {}
                Err(_) => return,
            }
            let mut out = Vec::new();
            while let Ok(n) = a.read(&mut buf) {
                out.extend_from_slice(&buf[..n]);
            }
            if !out.is_empty() && s.write_all(&out).is_err() {
                return;
            }
        }
    }
}
