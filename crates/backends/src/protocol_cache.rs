//! The protocol each ELM327 adapter found last time, remembered per adapter and port, so the
//! next connect tries it first (`AT TP n`) and searches only when it no longer answers.
//!
//! One small text file, one entry a line: `PORT<TAB>IDENTITY<TAB>PROTOCOL` (the port as given
//! on the command line, the adapter's identity line such as `ELM327 v1.5`, the ELM327 protocol
//! digit 1-C). At most [`MAX_ENTRIES`] entries, the newest last. The file lives at
//! `$OBDKIT_PROTOCOL_CACHE` if set (an empty value turns the cache off), else in the OS's
//! cache directory ([`default_path`]): `%LOCALAPPDATA%\obdkit\protocols.tsv` on Windows,
//! `~/Library/Caches/obdkit/protocols.tsv` on macOS, `$XDG_CACHE_HOME/obdkit/protocols.tsv`
//! or `~/.cache/obdkit/protocols.tsv` elsewhere. The cache
//! is a speed-up only: a file that cannot be read or written is ignored, a line that cannot
//! be read is dropped.

use std::ffi::OsString;
use std::path::{Path, PathBuf};

use elm327::Protocol;

/// The environment variable that names the cache file (empty: no cache).
pub const ENV: &str = "OBDKIT_PROTOCOL_CACHE";
/// The most entries kept.
pub const MAX_ENTRIES: usize = 32;

/// One remembered protocol.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Entry {
    /// The port (`/dev/ttyUSB0`, `192.168.0.10:35000`).
    pub port: String,
    /// The adapter's identity line.
    pub identity: String,
    /// The protocol it found.
    pub protocol: Protocol,
}

/// The cache file.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ProtocolCache {
    path: PathBuf,
}

fn parse_line(line: &str) -> Option<Entry> {
    let mut f = line.split('\t');
    let port = f.next()?.to_string();
    let identity = f.next()?.to_string();
    let digit = f.next()?.trim();
    if f.next().is_some() || port.is_empty() || identity.is_empty() {
        return None;
    }
    let n = u8::from_str_radix(digit, 16).ok()?;
    Some(Entry {
        port,
        identity,
        protocol: Protocol::from_number(n)?,
    })
}

impl ProtocolCache {
    /// The cache at `path`.
    pub fn at(path: impl Into<PathBuf>) -> Self {
        ProtocolCache { path: path.into() }
    }

    /// The cache where the environment puts it (see the module text); `None` when
    /// `$OBDKIT_PROTOCOL_CACHE` is empty or no cache or home directory is known.
    pub fn from_env() -> Option<Self> {
        if let Some(p) = std::env::var_os(ENV) {
            return (!p.is_empty()).then(|| Self::at(p));
        }
        default_path(std::env::consts::OS, |k| std::env::var_os(k)).map(Self::at)
    }

    /// The file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Every readable entry, oldest first.
    pub fn entries(&self) -> Vec<Entry> {
        std::fs::read_to_string(&self.path)
            .map(|t| t.lines().filter_map(parse_line).collect())
            .unwrap_or_default()
    }

    /// The entry of `port`, if any.
    pub fn lookup(&self, port: &str) -> Option<Entry> {
        self.entries().into_iter().rev().find(|e| e.port == port)
    }

    /// Remember `protocol` for the adapter `identity` on `port` (replacing that port's
    /// entry). Written to a temporary file and renamed over the old one, so a reader never
    /// sees half a file. Errors are returned for the caller to ignore or report.
    pub fn store(&self, port: &str, identity: &str, protocol: Protocol) -> std::io::Result<()> {
        let clean = |s: &str| s.replace(['\t', '\n', '\r'], " ");
        let (port, identity) = (clean(port), clean(identity));
        let mut entries: Vec<Entry> = self
            .entries()
            .into_iter()
            .filter(|e| e.port != port)
            .collect();
        entries.push(Entry {
            port,
            identity,
            protocol,
        });
        let skip = entries.len().saturating_sub(MAX_ENTRIES);
        let mut text = String::new();
        for e in &entries[skip..] {
            text.push_str(&format!(
                "{}\t{}\t{}\n",
                e.port,
                e.identity,
                e.protocol.digit() as char
            ));
        }
        if let Some(dir) = self.path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir)?;
        }
        let tmp = self
            .path
            .with_extension(format!("tmp{}", std::process::id()));
        std::fs::write(&tmp, text)?;
        std::fs::rename(&tmp, &self.path)
    }
}

/// The cache file's usual place on the OS `os` (a `std::env::consts::OS` value), `var`
/// reading the environment: `%LOCALAPPDATA%\obdkit\protocols.tsv` on Windows (else under
/// `%USERPROFILE%\AppData\Local`), `$HOME/Library/Caches/obdkit/protocols.tsv` on macOS,
/// `$XDG_CACHE_HOME/obdkit/protocols.tsv` (else `$HOME/.cache/...`) on other systems.
/// `None` when the variables it needs are unset or empty.
pub fn default_path(os: &str, var: impl Fn(&str) -> Option<OsString>) -> Option<PathBuf> {
    let get = |k: &str| var(k).filter(|v| !v.is_empty()).map(PathBuf::from);
    let base = match os {
        "windows" => get("LOCALAPPDATA")
            .or_else(|| get("USERPROFILE").map(|h| h.join("AppData").join("Local")))?,
        "macos" => get("HOME")?.join("Library").join("Caches"),
        _ => get("XDG_CACHE_HOME").or_else(|| get("HOME").map(|h| h.join(".cache")))?,
    };
    Some(base.join("obdkit").join("protocols.tsv"))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn env(pairs: &[(&str, &str)]) -> impl Fn(&str) -> Option<OsString> {
        let pairs: Vec<(String, String)> = pairs
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        move |k| {
            pairs
                .iter()
                .find(|(n, _)| n == k)
                .map(|(_, v)| OsString::from(v))
        }
    }

    #[test]
    fn each_os_has_its_cache_directory() {
        let tail = |p: &Path| p.join("obdkit").join("protocols.tsv");
        let win = r"C:\Users\m\AppData\Local";
        assert_eq!(
            default_path("windows", env(&[("LOCALAPPDATA", win), ("HOME", "/h")])),
            Some(tail(Path::new(win)))
        );
        assert_eq!(
            default_path("windows", env(&[("USERPROFILE", r"C:\Users\m")])),
            Some(tail(
                &Path::new(r"C:\Users\m").join("AppData").join("Local")
            ))
        );
        assert_eq!(default_path("windows", env(&[("HOME", "/h")])), None);
        assert_eq!(
            default_path(
                "macos",
                env(&[("HOME", "/Users/m"), ("XDG_CACHE_HOME", "/x")])
            ),
            Some(tail(Path::new("/Users/m/Library/Caches")))
        );
        assert_eq!(
            default_path(
                "linux",
                env(&[("HOME", "/home/m"), ("XDG_CACHE_HOME", "/x")])
            ),
            Some(tail(Path::new("/x")))
        );
        assert_eq!(
            default_path("linux", env(&[("HOME", "/home/m"), ("XDG_CACHE_HOME", "")])),
            Some(tail(Path::new("/home/m/.cache")))
        );
        assert_eq!(default_path("freebsd", env(&[])), None);
    }

    fn temp(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("obdkit-cache-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        d.join("sub").join("protocols.tsv")
    }

    #[test]
    fn store_lookup_replace_and_bound() {
        let c = ProtocolCache::at(temp("bound"));
        assert_eq!(c.lookup("/dev/ttyUSB0"), None, "no file yet");
        c.store("/dev/ttyUSB0", "ELM327 v1.5", Protocol::KwpFast)
            .unwrap();
        c.store("/dev/rfcomm0", "ELM327 v2.1", Protocol::Can11_500)
            .unwrap();
        c.store("/dev/ttyUSB0", "ELM327 v1.5", Protocol::Iso9141)
            .unwrap();
        let e = c.lookup("/dev/ttyUSB0").unwrap();
        assert_eq!(
            (e.identity.as_str(), e.protocol),
            ("ELM327 v1.5", Protocol::Iso9141)
        );
        assert_eq!(c.entries().len(), 2, "one entry per port");
        for i in 0..40 {
            c.store(
                &format!("127.0.0.1:{i}"),
                "ELM327 v1.5",
                Protocol::Can29_500,
            )
            .unwrap();
        }
        assert_eq!(c.entries().len(), MAX_ENTRIES);
        assert_eq!(
            c.lookup("127.0.0.1:39").unwrap().protocol,
            Protocol::Can29_500
        );
        assert_eq!(c.lookup("/dev/rfcomm0"), None, "the oldest entries went");
    }

    #[test]
    fn unreadable_lines_are_dropped() {
        let path = temp("garbage");
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(
            &path,
            "garbage\n/dev/a\tELM327 v1.5\tZ\n/dev/b\tELM327 v1.5\t6\n\t\t\n/dev/c\tx\t0\n",
        )
        .unwrap();
        let c = ProtocolCache::at(&path);
        assert_eq!(
            c.entries(),
            vec![Entry {
                port: "/dev/b".into(),
                identity: "ELM327 v1.5".into(),
                protocol: Protocol::Can11_500
            }]
        );
    }
}
