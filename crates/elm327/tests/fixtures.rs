//! Reply transcripts of genuine ELM327 v1.4b / v2.1, STN1110 and v1.5 clones
//! (`tests/fixtures/*.txt`) and what each must parse to.

use elm327::Protocol;
use elm327::host::{Exchange, Progress};
use elm327::reply::{Header, ReplyError, ReplyFormat, parse_response};
use obd_wire::{CanId, Duration, Instant};

struct Case {
    name: String,
    command: String,
    format: ReplyFormat,
    reply: Vec<u8>,
    expect: Vec<String>,
}

fn parse_format(s: &str) -> ReplyFormat {
    let mut f = ReplyFormat {
        protocol: Protocol::Can11_500,
        headers: false,
        caf: true,
        dlc: false,
    };
    for kv in s.split_whitespace() {
        let (k, v) = kv.split_once('=').unwrap();
        match k {
            "protocol" => {
                f.protocol = Protocol::from_number(u8::from_str_radix(v, 16).unwrap()).unwrap()
            }
            "headers" => f.headers = v == "1",
            "caf" => f.caf = v == "1",
            "dlc" => f.dlc = v == "1",
            _ => panic!("unknown format key {k}"),
        }
    }
    f
}

fn load(text: &str) -> Vec<Case> {
    let mut cases = Vec::new();
    for block in text.split("=== ").skip(1) {
        let mut lines = block.lines();
        let name = lines.next().unwrap().to_string();
        let (mut command, mut format, mut reply, mut expect) =
            (String::new(), None, Vec::new(), Vec::new());
        let mut section = "";
        for l in lines {
            if let Some(c) = l.strip_prefix("command: ") {
                command = c.to_string();
            } else if let Some(f) = l.strip_prefix("format: ") {
                format = Some(parse_format(f));
            } else if l == "reply:" || l == "expect:" {
                section = if l == "reply:" { "reply" } else { "expect" };
            } else if section == "reply" {
                let l = l.replace("\\0", "\0").replace("\\n", "\n");
                reply.extend_from_slice(l.as_bytes());
                reply.push(b'\r');
            } else if section == "expect" && !l.trim().is_empty() && !l.starts_with('#') {
                expect.push(l.to_string());
            }
        }
        cases.push(Case {
            name,
            command,
            format: format.expect("format line"),
            reply,
            expect,
        });
    }
    cases
}

fn sender(h: Option<Header>) -> String {
    match h {
        None => "-".into(),
        Some(Header::Can(CanId::Standard(id))) => format!("{id:03X}"),
        Some(Header::Can(CanId::Extended(id))) => format!("{id:08X}"),
        Some(Header::NonCan { source, .. }) => format!("node {source:02X}"),
    }
}

fn error_text(e: ReplyError) -> String {
    match e {
        ReplyError::Adapter(elm327::reply::AdapterError::Internal(c)) => format!("ERR{c:02X}"),
        ReplyError::Adapter(a) => a.text().to_string(),
        ReplyError::Line(l) => format!("{l:?}"),
        other => format!("{other:?}"),
    }
}

fn run(file: &str, text: &str) -> usize {
    let cases = load(text);
    assert!(!cases.is_empty(), "{file}: no cases");
    for c in &cases {
        // Through the prompt-synchronised exchange, as the driver reads it.
        let mut x = Exchange::new();
        x.start(c.command.as_bytes(), Instant(0), Duration::from_secs(1))
            .unwrap();
        let mut bytes = c.reply.clone();
        bytes.extend_from_slice(b"\r>");
        assert_eq!(x.receive(&bytes), Progress::Done, "{file}: {}", c.name);
        let got: Vec<String> = match parse_response(x.reply(), &c.format) {
            Ok(r) => r
                .messages
                .iter()
                .map(|m| {
                    let hex: Vec<String> = m.data.iter().map(|b| format!("{b:02X}")).collect();
                    format!("{}: {}", sender(m.source), hex.join(" "))
                })
                .collect(),
            Err(e) => vec![format!("error: {}", error_text(e))],
        };
        assert_eq!(got, c.expect, "{file}: {}", c.name);
    }
    cases.len()
}

#[test]
fn genuine_elm327_v14b() {
    assert_eq!(
        run("elm327_v14b", include_str!("fixtures/elm327_v14b.txt")),
        16
    );
}

#[test]
fn genuine_elm327_v21() {
    assert_eq!(
        run("elm327_v21", include_str!("fixtures/elm327_v21.txt")),
        13
    );
}

#[test]
fn stn1110() {
    assert_eq!(run("stn1110", include_str!("fixtures/stn1110.txt")), 5);
}

#[test]
fn clone_v15() {
    assert_eq!(run("clone_v15", include_str!("fixtures/clone_v15.txt")), 9);
}
