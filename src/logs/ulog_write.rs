//! A small ULog writer: the binary container PX4's logger writes (header, definitions, data),
//! written from PX4's published description of the format. It knows nothing about topics:
//! callers declare each topic's format once ([`UlogWriter::format`]), subscribe an instance
//! ([`UlogWriter::subscribe`]) and append data records built with [`Record`].
//!
//! Layout (all little endian): a 16-byte header (magic `ULog`, 0x01 0x12 0x35, version 1, a
//! u64 start time in µs), then messages of `u16 size, u8 type, payload`. The definitions
//! section holds the flag bits (`B`, first), formats (`F`), info (`I`) and parameters (`P`);
//! the data section starts with the first subscription (`A`) and holds data (`D`), logged
//! strings (`L`) and sync markers (`S`). Data payloads are packed, field by field, in the
//! order of the format (no padding), starting with the `uint64_t timestamp` (µs).
//!
//! Nothing here reads a clock: the bytes depend only on what the caller writes.

use std::io::{self, Write};

const MAGIC: [u8; 8] = [b'U', b'L', b'o', b'g', 0x01, 0x12, 0x35, 0x01];
const SYNC_MAGIC: [u8; 8] = [0x2F, 0x73, 0x13, 0x20, 0x25, 0x0C, 0xBB, 0x12];

/// Severity of a logged string (`L` message), as PX4 writes it (the ASCII digit of the
/// syslog level).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Level {
    Emergency,
    Alert,
    Critical,
    Error,
    Warning,
    Notice,
    Info,
    Debug,
}

impl Level {
    fn byte(self) -> u8 {
        b'0' + self as u8
    }
}

/// A data record under construction: fields appended in the order of the topic's format.
#[derive(Debug, Default, Clone)]
pub struct Record {
    bytes: Vec<u8>,
}

impl Record {
    /// Starts a record with its timestamp (µs).
    pub fn start(&mut self, timestamp_us: u64) -> &mut Self {
        self.bytes.clear();
        self.bytes.extend_from_slice(&timestamp_us.to_le_bytes());
        self
    }
    pub fn u8(&mut self, v: u8) -> &mut Self {
        self.bytes.push(v);
        self
    }
    pub fn bool(&mut self, v: bool) -> &mut Self {
        self.bytes.push(v as u8);
        self
    }
    pub fn u16(&mut self, v: u16) -> &mut Self {
        self.bytes.extend_from_slice(&v.to_le_bytes());
        self
    }
    pub fn u32(&mut self, v: u32) -> &mut Self {
        self.bytes.extend_from_slice(&v.to_le_bytes());
        self
    }
    pub fn u64(&mut self, v: u64) -> &mut Self {
        self.bytes.extend_from_slice(&v.to_le_bytes());
        self
    }
    pub fn f32(&mut self, v: f64) -> &mut Self {
        self.bytes.extend_from_slice(&(v as f32).to_le_bytes());
        self
    }
    pub fn f32s(&mut self, v: &[f64]) -> &mut Self {
        for x in v {
            self.f32(*x);
        }
        self
    }
    pub fn f64s(&mut self, v: &[f64]) -> &mut Self {
        for x in v {
            self.bytes.extend_from_slice(&x.to_le_bytes());
        }
        self
    }
    pub fn bytes(&self) -> &[u8] {
        &self.bytes
    }
}

/// Writes one ULog file to `W`. Messages are written as they come; the first
/// [`subscribe`](Self::subscribe) ends the definitions section.
pub struct UlogWriter<W: Write> {
    out: W,
    next_msg_id: u16,
    in_data: bool,
    scratch: Vec<u8>,
}

impl<W: Write> UlogWriter<W> {
    /// Writes the header (start time `start_us`) and the flag bits (no flags, nothing
    /// appended).
    pub fn new(mut out: W, start_us: u64) -> io::Result<Self> {
        out.write_all(&MAGIC)?;
        out.write_all(&start_us.to_le_bytes())?;
        let mut w = UlogWriter {
            out,
            next_msg_id: 0,
            in_data: false,
            scratch: Vec::with_capacity(256),
        };
        w.message(b'B', &[0u8; 40])?;
        Ok(w)
    }

    fn message(&mut self, kind: u8, payload: &[u8]) -> io::Result<()> {
        let len = u16::try_from(payload.len())
            .map_err(|_| io::Error::other("ULog message longer than 65535 bytes"))?;
        self.out.write_all(&len.to_le_bytes())?;
        self.out.write_all(&[kind])?;
        self.out.write_all(payload)
    }

    fn definitions_only(&self, what: &str) -> io::Result<()> {
        if self.in_data {
            return Err(io::Error::other(format!(
                "ULog {what} after the first subscription: definitions come first"
            )));
        }
        Ok(())
    }

    /// Declares a topic's format: `fields` are `(type, name)` in C spelling
    /// (`float`, `uint8_t`, `float[3]` …); the timestamp field is added first.
    pub fn format(&mut self, name: &str, fields: &[(&str, &str)]) -> io::Result<()> {
        self.definitions_only("format")?;
        let mut s = format!("{name}:uint64_t timestamp;");
        for (ty, field) in fields {
            s.push_str(ty);
            s.push(' ');
            s.push_str(field);
            s.push(';');
        }
        self.message(b'F', s.as_bytes())
    }

    /// An info message with a string value (`char[len] key`).
    pub fn info(&mut self, key: &str, value: &str) -> io::Result<()> {
        let k = format!("char[{}] {key}", value.len());
        self.key_value(b'I', &k, value.as_bytes())
    }

    /// An info message with a `uint32_t` value.
    pub fn info_u32(&mut self, key: &str, value: u32) -> io::Result<()> {
        let k = format!("uint32_t {key}");
        self.key_value(b'I', &k, &value.to_le_bytes())
    }

    /// An info message with a `double` value.
    pub fn info_f64(&mut self, key: &str, value: f64) -> io::Result<()> {
        let k = format!("double {key}");
        self.key_value(b'I', &k, &value.to_le_bytes())
    }

    /// A multi-information message (`M`) with a string value, not continued: each call adds
    /// one more value under `key` (how a list is stated, one entry per message).
    pub fn multi_info(&mut self, key: &str, value: &str) -> io::Result<()> {
        let k = format!("char[{}] {key}", value.len());
        let klen = u8::try_from(k.len())
            .map_err(|_| io::Error::other("ULog key longer than 255 bytes"))?;
        let mut p = Vec::with_capacity(2 + k.len() + value.len());
        p.push(0);
        p.push(klen);
        p.extend_from_slice(k.as_bytes());
        p.extend_from_slice(value.as_bytes());
        self.message(b'M', &p)
    }

    /// A parameter with a float value.
    pub fn param_f32(&mut self, name: &str, value: f64) -> io::Result<()> {
        self.definitions_only("parameter")?;
        let k = format!("float {name}");
        self.key_value(b'P', &k, &(value as f32).to_le_bytes())
    }

    /// A parameter with an integer value.
    pub fn param_i32(&mut self, name: &str, value: i32) -> io::Result<()> {
        self.definitions_only("parameter")?;
        let k = format!("int32_t {name}");
        self.key_value(b'P', &k, &value.to_le_bytes())
    }

    fn key_value(&mut self, kind: u8, key: &str, value: &[u8]) -> io::Result<()> {
        let klen = u8::try_from(key.len())
            .map_err(|_| io::Error::other("ULog key longer than 255 bytes"))?;
        let mut p = std::mem::take(&mut self.scratch);
        p.clear();
        p.push(klen);
        p.extend_from_slice(key.as_bytes());
        p.extend_from_slice(value);
        let r = self.message(kind, &p);
        self.scratch = p;
        r
    }

    /// Subscribes instance `multi_id` of a declared topic; returns its message id for
    /// [`data`](Self::data).
    pub fn subscribe(&mut self, name: &str, multi_id: u8) -> io::Result<u16> {
        let id = self.next_msg_id;
        self.next_msg_id = self
            .next_msg_id
            .checked_add(1)
            .ok_or_else(|| io::Error::other("too many ULog subscriptions"))?;
        let mut p = Vec::with_capacity(3 + name.len());
        p.push(multi_id);
        p.extend_from_slice(&id.to_le_bytes());
        p.extend_from_slice(name.as_bytes());
        self.message(b'A', &p)?;
        self.in_data = true;
        Ok(id)
    }

    /// A data record of subscription `msg_id`.
    pub fn data(&mut self, msg_id: u16, record: &Record) -> io::Result<()> {
        let mut p = std::mem::take(&mut self.scratch);
        p.clear();
        p.extend_from_slice(&msg_id.to_le_bytes());
        p.extend_from_slice(record.bytes());
        let r = self.message(b'D', &p);
        self.scratch = p;
        r
    }

    /// A logged string at `timestamp_us`.
    pub fn log(&mut self, level: Level, timestamp_us: u64, text: &str) -> io::Result<()> {
        let mut p = std::mem::take(&mut self.scratch);
        p.clear();
        p.push(level.byte());
        p.extend_from_slice(&timestamp_us.to_le_bytes());
        // Longer texts are cut (on a character boundary) to fit one message.
        let mut end = text.len().min(60000);
        while !text.is_char_boundary(end) {
            end -= 1;
        }
        p.extend_from_slice(&text.as_bytes()[..end]);
        let r = self.message(b'L', &p);
        self.scratch = p;
        r
    }

    /// A sync marker (lets readers recover after a damaged stretch).
    pub fn sync(&mut self) -> io::Result<()> {
        self.message(b'S', &SYNC_MAGIC)
    }

    /// Flushes and returns the underlying writer.
    pub fn finish(mut self) -> io::Result<W> {
        self.out.flush()?;
        Ok(self.out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_flag_bits_and_a_data_record_have_the_documented_bytes() {
        let mut w = UlogWriter::new(Vec::new(), 7).unwrap();
        w.format("t", &[("float", "x")]).unwrap();
        let id = w.subscribe("t", 0).unwrap();
        let mut r = Record::default();
        r.start(1000).f32(1.5);
        w.data(id, &r).unwrap();
        let b = w.finish().unwrap();
        assert_eq!(&b[..8], b"ULog\x01\x12\x35\x01");
        assert_eq!(u64::from_le_bytes(b[8..16].try_into().unwrap()), 7);
        // Flag bits: size 40, type 'B'.
        assert_eq!(&b[16..19], &[40, 0, b'B']);
        let tail = &b[b.len() - 17..];
        assert_eq!(&tail[..3], &[14, 0, b'D']);
        assert_eq!(u16::from_le_bytes([tail[3], tail[4]]), id);
        assert_eq!(u64::from_le_bytes(tail[5..13].try_into().unwrap()), 1000);
        assert_eq!(f32::from_le_bytes(tail[13..17].try_into().unwrap()), 1.5);
    }

    #[test]
    fn definitions_after_the_first_subscription_are_refused() {
        let mut w = UlogWriter::new(Vec::new(), 0).unwrap();
        w.format("a", &[]).unwrap();
        w.subscribe("a", 0).unwrap();
        assert!(w.format("b", &[]).is_err());
        assert!(w.param_i32("P", 1).is_err());
    }
}
