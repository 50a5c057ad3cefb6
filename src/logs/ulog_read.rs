//! A streaming ULog reader of our own, written from PX4's published description of the format
//! ("ULog File Format", docs.px4.io). It replaces the px4-ulog crate, which panicked on hostile
//! input (docs/fuzzing.md).
//!
//! The file is read once, front to back, through any [`Read`] (a `BufReader` over the file):
//! one message at a time into one reused buffer, so memory is bounded by the largest message
//! (65,535 bytes, the `u16` size) plus the definitions kept (formats, at most
//! [`MAX_FORMATS`] of at most [`MAX_FORMAT_BYTES`] in all, and the subscriptions, at most one
//! per `u16` msg id). Nothing is indexed unchecked: every malformed input is an [`UlogError`]
//! with the byte offset of the message and what was expected, never a panic.
//!
//! What is checked, and what is done (all little endian):
//! - header, 16 bytes: the magic `ULog` 0x01 0x12 0x35, a version byte (any version is read,
//!   as the description asks of readers) and the start time (µs);
//! - messages, `u16 size, u8 type, body`; a type the description does not name is skipped
//!   ([`Message::Unknown`]);
//! - `B` flag bits: only as the first message, at least 40 bytes (longer is allowed and the
//!   rest ignored); an incompatible flag bit other than "data appended" refuses the file;
//! - definitions: `F` formats (`name:type field;…`, types the C scalars, `char`, `bool` or
//!   another format's name, `type[N]` arrays; a duplicate format or field name is refused;
//!   formats may also come later in the file: they are resolved when subscribed), `I` info,
//!   `M` multi info, `P` parameters, `Q` default parameters (the key must fit in the message);
//! - data section, from the first `A`, `L`, `C`, `D`, `R`, `S` or `O`: `A` subscribes a msg id
//!   to a defined format (resolving nested formats at most [`MAX_NESTING`] deep, refusing a
//!   format that contains itself, and sizes over 65,535 bytes), `R` unsubscribes it, `D` data
//!   must be for a subscribed msg id and hold exactly the format's bytes (a trailing
//!   `_padding*` field may be left out, as PX4's logger does), `L` / `C` logged strings, `S`
//!   sync (its magic checked), `O` dropouts;
//! - appended data (incompatible flag bit 0 with non-zero offsets): the main data section ends
//!   at the first offset, and a message cut there is dropped; reading goes on at each offset;
//! - a file that ends inside a message is [`ErrorKind::Truncated`]. Corruption inside the data
//!   section is [`ErrorKind::Malformed`]: reading stops there. There is no resynchronisation
//!   on sync messages: a caller keeps what came before the damage and says what broke
//!   (`logs::ulog::read_ulog` does).

use std::collections::HashMap;
use std::fmt;
use std::io::{self, Read};

/// The first seven bytes of every ULog.
pub const HEADER_MAGIC: [u8; 7] = [b'U', b'L', b'o', b'g', 0x01, 0x12, 0x35];
/// The body of a sync (`S`) message.
pub const SYNC_MAGIC: [u8; 8] = [0x2F, 0x73, 0x13, 0x20, 0x25, 0x0C, 0xBB, 0x12];
/// Deepest nesting of formats followed (PX4 nests two or three levels).
pub const MAX_NESTING: usize = 16;
/// Most format definitions kept (PX4 logs hold a few hundred).
pub const MAX_FORMATS: usize = 16_384;
/// Most bytes of format definitions kept, in all.
pub const MAX_FORMAT_BYTES: usize = 16 << 20;
/// Largest body of one message (its size is a `u16`).
pub const MAX_MESSAGE_BYTES: usize = u16::MAX as usize;

/// What kind of problem an [`UlogError`] is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ErrorKind {
    /// The file does not start with the ULog magic bytes.
    NotUlog,
    /// The file ends inside the header or a message.
    Truncated,
    /// A message contradicts the format description.
    Malformed,
    /// Reading the input failed.
    Io,
}

/// A problem at a byte offset of the file: where, what kind, and a sentence saying what was
/// found and what was expected.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct UlogError {
    /// Offset of the message (or header) in error, bytes from the start of the file.
    pub offset: u64,
    pub kind: ErrorKind,
    pub message: String,
}

impl fmt::Display for UlogError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for UlogError {}

fn malformed(offset: u64, message: String) -> UlogError {
    UlogError {
        offset,
        kind: ErrorKind::Malformed,
        message,
    }
}

/// A scalar field type of a format.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    I64,
    U64,
    F32,
    F64,
    Bool,
    Char,
}

impl Scalar {
    fn parse(name: &str) -> Option<Scalar> {
        Some(match name {
            "int8_t" => Scalar::I8,
            "uint8_t" => Scalar::U8,
            "int16_t" => Scalar::I16,
            "uint16_t" => Scalar::U16,
            "int32_t" => Scalar::I32,
            "uint32_t" => Scalar::U32,
            "int64_t" => Scalar::I64,
            "uint64_t" => Scalar::U64,
            "float" => Scalar::F32,
            "double" => Scalar::F64,
            "bool" => Scalar::Bool,
            "char" => Scalar::Char,
            _ => return None,
        })
    }

    /// Size in bytes.
    pub fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 | Scalar::Bool | Scalar::Char => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::I64 | Scalar::U64 | Scalar::F64 => 8,
        }
    }

    /// The value at `offset` of `bytes` as f64 (a bool as 0 or 1); `None` when the bytes are
    /// not there.
    pub fn decode(self, bytes: &[u8], offset: usize) -> Option<f64> {
        fn take<const N: usize>(bytes: &[u8], offset: usize) -> Option<[u8; N]> {
            bytes.get(offset..offset.checked_add(N)?)?.try_into().ok()
        }
        Some(match self {
            Scalar::I8 => i8::from_le_bytes(take(bytes, offset)?) as f64,
            Scalar::U8 | Scalar::Char => take::<1>(bytes, offset)?[0] as f64,
            Scalar::Bool => (take::<1>(bytes, offset)?[0] != 0) as u8 as f64,
            Scalar::I16 => i16::from_le_bytes(take(bytes, offset)?) as f64,
            Scalar::U16 => u16::from_le_bytes(take(bytes, offset)?) as f64,
            Scalar::I32 => i32::from_le_bytes(take(bytes, offset)?) as f64,
            Scalar::U32 => u32::from_le_bytes(take(bytes, offset)?) as f64,
            Scalar::I64 => i64::from_le_bytes(take(bytes, offset)?) as f64,
            Scalar::U64 => u64::from_le_bytes(take(bytes, offset)?) as f64,
            Scalar::F32 => f32::from_le_bytes(take(bytes, offset)?) as f64,
            Scalar::F64 => f64::from_le_bytes(take(bytes, offset)?),
        })
    }
}

#[derive(Debug, Clone, PartialEq, Eq)]
enum FieldType {
    Scalar(Scalar),
    /// Another format, by name (resolved when a format using it is subscribed).
    Nested(String),
}

#[derive(Debug, Clone)]
struct FieldDef {
    name: String,
    ty: FieldType,
    /// Array length (`type[N]`), `None` for a single value.
    count: Option<usize>,
}

impl FieldDef {
    fn is_padding(&self) -> bool {
        self.name.starts_with("_padding")
    }
}

#[derive(Debug, Clone)]
struct Format {
    name: String,
    fields: Vec<FieldDef>,
    /// Size in bytes once resolved (nested formats and padding included).
    size: Option<usize>,
}

/// A subscribed msg id: the format it carries and the sizes a data message of it may have.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Subscription {
    pub multi_id: u8,
    /// Index of the format ([`UlogReader::format_name`], [`UlogReader::field`]).
    pub format: usize,
    /// The format's size, bytes.
    pub size: usize,
    /// The size without a trailing `_padding*` field (what PX4's logger writes).
    pub size_unpadded: usize,
}

/// The 16-byte file header.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Header {
    /// File format version (1 today).
    pub version: u8,
    /// Start of logging, µs.
    pub start_us: u64,
}

/// One message of the file, borrowing the reader's buffer.
#[derive(Debug, Clone, PartialEq)]
pub enum Message<'a> {
    FlagBits {
        compat: [u8; 8],
        incompat: [u8; 8],
        appended_offsets: [u64; 3],
    },
    /// A format definition (kept by the reader).
    Format {
        name: &'a str,
    },
    Info {
        key: &'a str,
        value: &'a [u8],
    },
    InfoMulti {
        continued: bool,
        key: &'a str,
        value: &'a [u8],
    },
    Parameter {
        key: &'a str,
        value: &'a [u8],
    },
    DefaultParameter {
        default_types: u8,
        key: &'a str,
        value: &'a [u8],
    },
    Subscribe {
        msg_id: u16,
        subscription: Subscription,
    },
    Unsubscribe {
        msg_id: u16,
    },
    /// A data record: `bytes` are the format's fields (after the msg id).
    Data {
        msg_id: u16,
        subscription: Subscription,
        bytes: &'a [u8],
    },
    /// A logged string (`L`, or `C` with its tag).
    Logged {
        level: u8,
        tag: Option<u16>,
        timestamp_us: u64,
        text: &'a [u8],
    },
    Sync,
    Dropout {
        duration_ms: u16,
    },
    /// A message type the description does not name (skipped).
    Unknown {
        kind: u8,
    },
}

/// The message-type name used in errors.
fn kind_name(kind: u8) -> &'static str {
    match kind {
        b'B' => "flag bits message",
        b'F' => "format definition",
        b'I' => "info message",
        b'M' => "multi info message",
        b'P' => "parameter message",
        b'Q' => "default parameter message",
        b'A' => "add-logged-message",
        b'R' => "remove-logged-message",
        b'D' => "data message",
        b'L' => "logged string",
        b'C' => "tagged logged string",
        b'S' => "sync message",
        b'O' => "dropout message",
        _ => "message",
    }
}

/// At most `n` characters of `s`, for quoting input in errors.
fn quote(s: &str) -> String {
    const N: usize = 60;
    match s.char_indices().nth(N) {
        Some((i, _)) => format!("{}…", &s[..i]),
        None => s.to_string(),
    }
}

fn le_u16(b: &[u8], at: usize) -> u16 {
    u16::from_le_bytes([b[at], b[at + 1]])
}

fn le_u64(b: &[u8], at: usize) -> u64 {
    let mut a = [0u8; 8];
    a.copy_from_slice(&b[at..at + 8]);
    u64::from_le_bytes(a)
}

/// A streaming ULog reader: [`UlogReader::new`] reads the header, each
/// [`UlogReader::next_message`] one message.
pub struct UlogReader<R: Read> {
    input: R,
    /// Offset of the next unread byte.
    pos: u64,
    header: Header,
    buf: Vec<u8>,
    formats: Vec<Format>,
    by_name: HashMap<String, usize>,
    format_bytes: usize,
    subscriptions: HashMap<u16, Subscription>,
    in_data: bool,
    messages: u64,
    /// Offsets still ahead where appended data starts (ascending).
    appended: Vec<u64>,
}

impl<R: Read> UlogReader<R> {
    /// Reads the 16-byte header.
    pub fn new(mut input: R) -> Result<Self, UlogError> {
        let mut head = [0u8; 16];
        let n = read_up_to(&mut input, &mut head).map_err(|e| io_error(0, e))?;
        let magic_len = n.min(HEADER_MAGIC.len());
        if head[..magic_len] != HEADER_MAGIC[..magic_len] || n == 0 {
            return Err(UlogError {
                offset: 0,
                kind: ErrorKind::NotUlog,
                message:
                    "the file does not start with the ULog magic bytes (`ULog` 0x01 0x12 0x35)"
                        .to_string(),
            });
        }
        if n < head.len() {
            return Err(UlogError {
                offset: 0,
                kind: ErrorKind::Truncated,
                message: format!("the file ends at byte {n}, inside the 16-byte ULog header"),
            });
        }
        Ok(UlogReader {
            input,
            pos: 16,
            header: Header {
                version: head[7],
                start_us: le_u64(&head, 8),
            },
            buf: Vec::new(),
            formats: Vec::new(),
            by_name: HashMap::new(),
            format_bytes: 0,
            subscriptions: HashMap::new(),
            in_data: false,
            messages: 0,
            appended: Vec::new(),
        })
    }

    pub fn header(&self) -> Header {
        self.header
    }

    /// Offset of the next unread byte.
    pub fn offset(&self) -> u64 {
        self.pos
    }

    /// Whether the data section has started (a subscription, data or logged string was read).
    pub fn in_data_section(&self) -> bool {
        self.in_data
    }

    /// Name of format `index` (as in [`Subscription::format`]).
    pub fn format_name(&self, index: usize) -> Option<&str> {
        self.formats.get(index).map(|f| f.name.as_str())
    }

    /// Offset (in a data record's bytes) and type of the scalar field `path` of a subscribed
    /// format: `name`, `name[i]` for an array element, `outer.inner` into a nested format
    /// (`outer[i].inner` for an element of an array of them). `None` when the format has no
    /// such scalar field (padding fields are never found).
    pub fn field(&self, format: usize, path: &str) -> Option<(usize, Scalar)> {
        let mut fmt = self.formats.get(format)?;
        let mut base = 0usize;
        let mut segments = path.split('.').peekable();
        while let Some(segment) = segments.next() {
            let (name, index) = match segment.split_once('[') {
                Some((name, rest)) => (name, Some(rest.strip_suffix(']')?.parse::<usize>().ok()?)),
                None => (segment, None),
            };
            let mut offset = 0usize;
            let mut found = None;
            for f in &fmt.fields {
                let elem = self.element_size(f)?;
                if f.name == name {
                    found = Some((f, elem));
                    break;
                }
                offset = offset.checked_add(elem.checked_mul(f.count.unwrap_or(1))?)?;
            }
            let (f, elem) = found?;
            if f.is_padding() {
                return None;
            }
            match (f.count, index) {
                (None, None) => {}
                (Some(n), Some(i)) if i < n => offset = offset.checked_add(i.checked_mul(elem)?)?,
                _ => return None,
            }
            base = base.checked_add(offset)?;
            let last = segments.peek().is_none();
            match &f.ty {
                FieldType::Scalar(s) if last => return Some((base, *s)),
                FieldType::Nested(n) if !last => fmt = self.formats.get(*self.by_name.get(n)?)?,
                _ => return None,
            }
        }
        None
    }

    /// Size of one element of `f` (resolved formats only).
    fn element_size(&self, f: &FieldDef) -> Option<usize> {
        match &f.ty {
            FieldType::Scalar(s) => Some(s.size()),
            FieldType::Nested(n) => self.formats.get(*self.by_name.get(n)?)?.size,
        }
    }

    /// The next message, `Ok(None)` at the clean end of the file.
    pub fn next_message(&mut self) -> Result<Option<Message<'_>>, UlogError> {
        loop {
            let start = self.pos;
            // Offsets reached (or passed: they never are) no longer bound the messages ahead.
            while self.appended.first().is_some_and(|&l| l <= start) {
                self.appended.remove(0);
            }
            let room = self.appended.first().map(|&l| l - start);
            let mut head = [0u8; 3];
            if let Some(room) = room.filter(|&r| r < 3) {
                // The main section ends inside this message's header: the cut message is
                // dropped and reading goes on with the appended data.
                self.skip(room as usize, start)?;
                continue;
            }
            let n = read_up_to(&mut self.input, &mut head).map_err(|e| io_error(start, e))?;
            self.pos += n as u64;
            if n == 0 {
                if let Some(&l) = self.appended.first() {
                    return Err(UlogError {
                        offset: start,
                        kind: ErrorKind::Truncated,
                        message: format!(
                            "the file ends at byte {start}, before the appended data its flag bits place at byte {l}"
                        ),
                    });
                }
                return Ok(None);
            }
            if n < 3 {
                return Err(UlogError {
                    offset: start,
                    kind: ErrorKind::Truncated,
                    message: format!(
                        "the file ends at byte {}, inside the 3-byte header of the message at byte {start}",
                        self.pos
                    ),
                });
            }
            let size = usize::from(le_u16(&head, 0));
            let kind = head[2];
            if let Some(room) = room.filter(|&r| r < 3 + size as u64) {
                self.skip(room as usize - 3, start)?;
                continue;
            }
            self.buf.resize(size, 0);
            let got = read_up_to(&mut self.input, &mut self.buf).map_err(|e| io_error(start, e))?;
            self.pos += got as u64;
            if got < size {
                return Err(UlogError {
                    offset: start,
                    kind: ErrorKind::Truncated,
                    message: format!(
                        "the file ends at byte {}, inside the {} at byte {start} ({size} bytes announced, {got} present)",
                        self.pos,
                        kind_name(kind)
                    ),
                });
            }
            let first = self.messages == 0;
            self.messages += 1;
            return self.parse(start, kind, first);
        }
    }

    /// Reads and drops `n` bytes (a message cut by appended data).
    fn skip(&mut self, n: usize, start: u64) -> Result<(), UlogError> {
        self.buf.resize(n, 0);
        let got = read_up_to(&mut self.input, &mut self.buf).map_err(|e| io_error(start, e))?;
        self.pos += got as u64;
        if got < n {
            return Err(UlogError {
                offset: start,
                kind: ErrorKind::Truncated,
                message: format!(
                    "the file ends at byte {}, before the appended data its flag bits place at byte {}",
                    self.pos,
                    start + n as u64
                ),
            });
        }
        Ok(())
    }

    fn parse(&mut self, at: u64, kind: u8, first: bool) -> Result<Option<Message<'_>>, UlogError> {
        let size = self.buf.len();
        let what = kind_name(kind);
        let too_short = |need: usize, holds: &str| {
            malformed(
                at,
                format!(
                    "the {what} at byte {at} holds {size} byte(s), at least {need} expected ({holds})"
                ),
            )
        };
        if matches!(kind, b'A' | b'L' | b'C' | b'R' | b'S' | b'O') {
            self.in_data = true;
        }
        match kind {
            b'B' => {
                if !first {
                    return Err(malformed(
                        at,
                        format!(
                            "the {what} at byte {at} is not the first message (expected right after the header only)"
                        ),
                    ));
                }
                if size < 40 {
                    return Err(too_short(
                        40,
                        "compat flags, incompat flags, three appended-data offsets",
                    ));
                }
                let mut compat = [0u8; 8];
                compat.copy_from_slice(&self.buf[0..8]);
                let mut incompat = [0u8; 8];
                incompat.copy_from_slice(&self.buf[8..16]);
                let appended_offsets = [
                    le_u64(&self.buf, 16),
                    le_u64(&self.buf, 24),
                    le_u64(&self.buf, 32),
                ];
                const DATA_APPENDED: u8 = 1;
                if let Some((i, b)) = incompat
                    .iter()
                    .enumerate()
                    .find(|&(i, &b)| (if i == 0 { b & !DATA_APPENDED } else { b }) != 0)
                {
                    return Err(malformed(
                        at,
                        format!(
                            "the {what} at byte {at} sets incompatible flag bits this reader does not know (byte {i}: 0x{b:02x}; only bit 0 of byte 0, data appended, is known): the log cannot be read"
                        ),
                    ));
                }
                if incompat[0] & DATA_APPENDED != 0 {
                    let mut offsets: Vec<u64> = appended_offsets
                        .iter()
                        .copied()
                        .filter(|&o| o != 0)
                        .collect();
                    offsets.sort_unstable();
                    offsets.dedup();
                    if let Some(&o) = offsets.first().filter(|&&o| o < self.pos) {
                        return Err(malformed(
                            at,
                            format!(
                                "the {what} at byte {at} places appended data at byte {o}, before the end of the flag bits (byte {})",
                                self.pos
                            ),
                        ));
                    }
                    self.appended = offsets;
                }
                Ok(Some(Message::FlagBits {
                    compat,
                    incompat,
                    appended_offsets,
                }))
            }
            b'F' => {
                let format = self.parse_format(at)?;
                let name_at = self.formats.len();
                self.by_name.insert(format.name.clone(), name_at);
                self.formats.push(format);
                Ok(Some(Message::Format {
                    name: &self.formats[name_at].name,
                }))
            }
            b'I' | b'P' => {
                let (key, value) = key_value(&self.buf, 0, at, what)?;
                Ok(Some(if kind == b'I' {
                    Message::Info { key, value }
                } else {
                    Message::Parameter { key, value }
                }))
            }
            b'M' | b'Q' => {
                if size < 2 {
                    return Err(too_short(
                        2,
                        if kind == b'M' {
                            "is-continued flag, key length"
                        } else {
                            "default types, key length"
                        },
                    ));
                }
                let lead = self.buf[0];
                let (key, value) = key_value(&self.buf, 1, at, what)?;
                Ok(Some(if kind == b'M' {
                    Message::InfoMulti {
                        continued: lead != 0,
                        key,
                        value,
                    }
                } else {
                    Message::DefaultParameter {
                        default_types: lead,
                        key,
                        value,
                    }
                }))
            }
            b'A' => {
                if size < 3 {
                    return Err(too_short(3, "multi id, msg id, format name"));
                }
                let multi_id = self.buf[0];
                let msg_id = le_u16(&self.buf, 1);
                let Ok(name) = std::str::from_utf8(&self.buf[3..]) else {
                    return Err(malformed(
                        at,
                        format!(
                            "the {what} at byte {at} names its format in bytes that are not text (UTF-8)"
                        ),
                    ));
                };
                let Some(&format) = self.by_name.get(name) else {
                    return Err(malformed(
                        at,
                        format!(
                            "the {what} at byte {at} subscribes msg id {msg_id} to `{}`, which no format definition names",
                            quote(name)
                        ),
                    ));
                };
                if let Some(old) = self.subscriptions.get(&msg_id) {
                    return Err(malformed(
                        at,
                        format!(
                            "the {what} at byte {at} subscribes msg id {msg_id} again (already `{}`, not removed)",
                            quote(&self.formats[old.format].name)
                        ),
                    ));
                }
                let mut stack = Vec::new();
                let size = match self.resolve(format, &mut stack) {
                    Ok(size) => size,
                    Err(why) => {
                        return Err(malformed(
                            at,
                            format!(
                                "the {what} at byte {at} subscribes msg id {msg_id} to `{}`: {why}",
                                quote(&self.formats[format].name)
                            ),
                        ));
                    }
                };
                let padding = match self.formats[format].fields.last() {
                    Some(f) if f.is_padding() => self
                        .element_size(f)
                        .and_then(|e| e.checked_mul(f.count.unwrap_or(1)))
                        .unwrap_or(0),
                    _ => 0,
                };
                let subscription = Subscription {
                    multi_id,
                    format,
                    size,
                    size_unpadded: size.saturating_sub(padding),
                };
                self.subscriptions.insert(msg_id, subscription);
                Ok(Some(Message::Subscribe {
                    msg_id,
                    subscription,
                }))
            }
            b'R' => {
                if size < 2 {
                    return Err(too_short(2, "msg id"));
                }
                let msg_id = le_u16(&self.buf, 0);
                if self.subscriptions.remove(&msg_id).is_none() {
                    return Err(malformed(
                        at,
                        format!(
                            "the {what} at byte {at} removes msg id {msg_id}, which is not subscribed"
                        ),
                    ));
                }
                Ok(Some(Message::Unsubscribe { msg_id }))
            }
            b'D' => {
                if !self.in_data {
                    return Err(malformed(
                        at,
                        format!(
                            "the {what} at byte {at} comes before any subscription (expected an add-logged-message `A` for its msg id first)"
                        ),
                    ));
                }
                if size < 2 {
                    return Err(too_short(2, "msg id"));
                }
                let msg_id = le_u16(&self.buf, 0);
                let Some(&subscription) = self.subscriptions.get(&msg_id) else {
                    return Err(malformed(
                        at,
                        format!(
                            "the {what} at byte {at} is for msg id {msg_id}, which no add-logged-message subscribed"
                        ),
                    ));
                };
                let len = size - 2;
                if len != subscription.size && len != subscription.size_unpadded {
                    return Err(malformed(
                        at,
                        format!(
                            "the {what} at byte {at} holds {len} byte(s) of `{}` (msg id {msg_id}), {} expected",
                            quote(&self.formats[subscription.format].name),
                            subscription.size_unpadded
                        ),
                    ));
                }
                Ok(Some(Message::Data {
                    msg_id,
                    subscription,
                    bytes: &self.buf[2..],
                }))
            }
            b'L' | b'C' => {
                let tagged = kind == b'C';
                let need = if tagged { 11 } else { 9 };
                if size < need {
                    return Err(too_short(
                        need,
                        if tagged {
                            "log level, tag, timestamp"
                        } else {
                            "log level, timestamp"
                        },
                    ));
                }
                let (tag, ts_at) = if tagged {
                    (Some(le_u16(&self.buf, 1)), 3)
                } else {
                    (None, 1)
                };
                Ok(Some(Message::Logged {
                    level: self.buf[0],
                    tag,
                    timestamp_us: le_u64(&self.buf, ts_at),
                    text: &self.buf[ts_at + 8..],
                }))
            }
            b'S' => {
                if size < 8 {
                    return Err(too_short(8, "the sync magic"));
                }
                if self.buf[..8] != SYNC_MAGIC {
                    return Err(malformed(
                        at,
                        format!("the {what} at byte {at} does not hold the sync magic"),
                    ));
                }
                Ok(Some(Message::Sync))
            }
            b'O' => {
                if size < 2 {
                    return Err(too_short(2, "duration"));
                }
                Ok(Some(Message::Dropout {
                    duration_ms: le_u16(&self.buf, 0),
                }))
            }
            _ => Ok(Some(Message::Unknown { kind })),
        }
    }

    /// Parses the format definition in the buffer (`name:type field;type[N] field;…`).
    fn parse_format(&mut self, at: u64) -> Result<Format, UlogError> {
        let what = "format definition";
        let Ok(text) = std::str::from_utf8(&self.buf) else {
            return Err(malformed(
                at,
                format!("the {what} at byte {at} is not text (UTF-8)"),
            ));
        };
        let bad = |why: String| {
            malformed(
                at,
                format!("the {what} at byte {at} (`{}`) {why}", quote(text)),
            )
        };
        let Some((name, body)) = text.split_once(':') else {
            return Err(bad("has no `:` (expected `name:type field;…`)".to_string()));
        };
        if !is_identifier(name) {
            return Err(bad(format!(
                "names its format `{}` (expected letters, digits and `_`)",
                quote(name)
            )));
        }
        if self.by_name.contains_key(name) {
            return Err(bad(format!("defines `{name}` a second time")));
        }
        if self.formats.len() >= MAX_FORMATS {
            return Err(bad(format!(
                "is one more than the {MAX_FORMATS} format definitions read at most"
            )));
        }
        if self.format_bytes + text.len() > MAX_FORMAT_BYTES {
            return Err(bad(format!(
                "takes the format definitions past the {MAX_FORMAT_BYTES} bytes read at most"
            )));
        }
        let mut fields: Vec<FieldDef> = Vec::new();
        for item in body.split(';').filter(|s| !s.is_empty()) {
            let Some((ty, field)) = item.split_once(' ') else {
                return Err(bad(format!(
                    "has a field `{}` without a type (expected `type name`)",
                    quote(item)
                )));
            };
            if !is_identifier(field) {
                return Err(bad(format!(
                    "has a field named `{}` (expected letters, digits and `_`)",
                    quote(field)
                )));
            }
            let (base, count) = match ty.split_once('[') {
                Some((base, rest)) => {
                    let n = rest
                        .strip_suffix(']')
                        .and_then(|n| n.parse::<u16>().ok())
                        .ok_or_else(|| {
                            bad(format!(
                                "gives field `{field}` the type `{}` (expected `type[N]`, N at most 65535)",
                                quote(ty)
                            ))
                        })?;
                    (base, Some(usize::from(n)))
                }
                None => (ty, None),
            };
            let ty = match Scalar::parse(base) {
                Some(s) => FieldType::Scalar(s),
                None if is_identifier(base) => FieldType::Nested(base.to_string()),
                None => {
                    return Err(bad(format!(
                        "gives field `{field}` the type `{}` (expected a C scalar type or a format name)",
                        quote(base)
                    )));
                }
            };
            if fields.iter().any(|f| f.name == field) {
                return Err(bad(format!("has two fields named `{field}`")));
            }
            fields.push(FieldDef {
                name: field.to_string(),
                ty,
                count,
            });
        }
        if fields.is_empty() {
            return Err(bad("has no field (expected at least one)".to_string()));
        }
        self.format_bytes += text.len();
        Ok(Format {
            name: name.to_string(),
            fields,
            size: None,
        })
    }

    /// Resolves format `index` (its nested formats, its size), remembering the sizes.
    /// `stack` holds the formats being resolved, outermost first.
    fn resolve(&mut self, index: usize, stack: &mut Vec<usize>) -> Result<usize, String> {
        if let Some(size) = self.formats[index].size {
            return Ok(size);
        }
        if stack.contains(&index) {
            let mut path: Vec<&str> = stack
                .iter()
                .skip_while(|&&i| i != index)
                .map(|&i| self.formats[i].name.as_str())
                .collect();
            path.push(&self.formats[index].name);
            return Err(format!(
                "its formats nest recursively ({}): a format cannot contain itself",
                quote(&path.join(" → "))
            ));
        }
        if stack.len() >= MAX_NESTING {
            return Err(format!(
                "its formats nest deeper than {MAX_NESTING} levels (at `{}`)",
                quote(&self.formats[index].name)
            ));
        }
        stack.push(index);
        let mut size = 0usize;
        for k in 0..self.formats[index].fields.len() {
            let f = &self.formats[index].fields[k];
            let count = f.count.unwrap_or(1);
            let (nested, scalar_size) = match &f.ty {
                FieldType::Scalar(s) => (None, s.size()),
                FieldType::Nested(n) => match self.by_name.get(n) {
                    Some(&j) => (Some(j), 0),
                    None => {
                        return Err(format!(
                            "field `{}` of `{}` has the type `{}`, which no format definition names",
                            quote(&f.name),
                            quote(&self.formats[index].name),
                            quote(n)
                        ));
                    }
                },
            };
            let elem = match nested {
                Some(j) => self.resolve(j, stack)?,
                None => scalar_size,
            };
            size = elem
                .checked_mul(count)
                .and_then(|s| s.checked_add(size))
                .filter(|&s| s <= MAX_MESSAGE_BYTES)
                .ok_or_else(|| {
                    format!(
                        "`{}` is larger than a ULog message can hold ({MAX_MESSAGE_BYTES} bytes)",
                        quote(&self.formats[index].name)
                    )
                })?;
        }
        stack.pop();
        self.formats[index].size = Some(size);
        Ok(size)
    }
}

/// A key-value body (`I`, `P`, and `M`/`Q` after their lead byte): key length, key, value.
fn key_value<'a>(
    buf: &'a [u8],
    from: usize,
    at: u64,
    what: &str,
) -> Result<(&'a str, &'a [u8]), UlogError> {
    let size = buf.len();
    let Some(&key_len) = buf.get(from) else {
        return Err(malformed(
            at,
            format!("the {what} at byte {at} holds no key length"),
        ));
    };
    let key_end = from + 1 + usize::from(key_len);
    let Some(key) = buf.get(from + 1..key_end) else {
        return Err(malformed(
            at,
            format!(
                "the {what} at byte {at} holds {size} byte(s), but its key alone is {key_len} byte(s) long"
            ),
        ));
    };
    let Ok(key) = std::str::from_utf8(key) else {
        return Err(malformed(
            at,
            format!("the {what} at byte {at} has a key that is not text (UTF-8)"),
        ));
    };
    Ok((key, &buf[key_end..]))
}

fn is_identifier(s: &str) -> bool {
    !s.is_empty() && s.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'_')
}

fn io_error(offset: u64, e: io::Error) -> UlogError {
    UlogError {
        offset,
        kind: ErrorKind::Io,
        message: format!("cannot read at byte {offset}: {e}"),
    }
}

/// Fills `buf` as far as the input goes; the number of bytes read (less than `buf.len()` only
/// at the end of the input).
fn read_up_to(input: &mut impl Read, buf: &mut [u8]) -> io::Result<usize> {
    let mut n = 0;
    while n < buf.len() {
        match input.read(&mut buf[n..]) {
            Ok(0) => break,
            Ok(k) => n += k,
            Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(n)
}
