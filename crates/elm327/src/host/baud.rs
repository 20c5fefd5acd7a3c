//! Automatic baud rate search: try the rates ELM327 adapters ship with, most common first,
//! and keep the first one whose probe answers.

/// The order rates are tried in: the ELM327 default 38400, the old default 9600, then the
/// rates of fast clones and OBDLink adapters.
pub const BAUD_ORDER: [u32; 6] = [38_400, 9_600, 115_200, 230_400, 57_600, 19_200];

/// The probe to write after switching rate: a CR ends whatever garbage the adapter got at
/// the wrong rate, then `ATI` asks for the identity.
pub const PROBE: &[u8] = b"\rATI\r";

/// True when `reply` (everything read after [`PROBE`]) shows an adapter at the right rate:
/// a prompt and an identity line, `OK` or `?`.
pub fn probe_answered(reply: &[u8]) -> bool {
    use crate::reply::{Line, classify, lines, values::parse_identity};
    reply.contains(&crate::reply::PROMPT)
        && lines(reply).any(|l| {
            parse_identity(l).is_some()
                || matches!(
                    classify(l),
                    Line::Ok | Line::Error(crate::reply::AdapterError::Unknown)
                )
        })
}

/// Try each rate of [`BAUD_ORDER`] with `set_and_probe` (switch the port, write
/// [`PROBE`], read; true when [`probe_answered`]); the first that answers is returned.
pub fn search_baud<F: FnMut(u32) -> bool>(mut set_and_probe: F) -> Option<u32> {
    BAUD_ORDER.into_iter().find(|&b| set_and_probe(b))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn search_stops_at_the_answering_rate() {
        let mut tried = heapless::Vec::<u32, 8>::new();
        let found = search_baud(|b| {
            let _ = tried.push(b);
            let reply: &[u8] = if b == 115_200 {
                b"\r?\r\rELM327 v2.1\r\r>"
            } else {
                b"\xF8\x80\x00"
            };
            probe_answered(reply)
        });
        assert_eq!(found, Some(115_200));
        assert_eq!(&tried[..], &[38_400, 9_600, 115_200]);
        assert_eq!(search_baud(|_| false), None);
    }
}
