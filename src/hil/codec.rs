//! MAVLink framing on a byte stream: encode messages as MAVLink 2 frames and decode frames out
//! of arbitrary chunks, skipping (and counting) everything that is not a valid frame.
//!
//! The mavlink crate's own reader drops garbage silently; a HIL rig needs to know how much of
//! the link was noise, so framing is done here with the crate's CRC, payload parser and
//! serialiser.

use mavlink::dialects::common::MavMessage;
use mavlink::{MAVLinkV2MessageRaw, MavHeader, MavlinkVersion, Message, calculate_crc};

const STX_V1: u8 = 0xFE;
const STX_V2: u8 = 0xFD;
const V1_HEADER_LEN: usize = 6;
const V2_HEADER_LEN: usize = 10;
const CHECKSUM_LEN: usize = 2;
const SIGNATURE_LEN: usize = 13;
const IFLAG_SIGNED: u8 = 0x01;
/// Largest frame on the wire (MAVLink 2, 255-byte payload, signed).
const MAX_FRAME_LEN: usize = V2_HEADER_LEN + 255 + CHECKSUM_LEN + SIGNATURE_LEN;

/// What the decoder saw on the stream, for link-health reporting.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct DecodeStats {
    /// Frames decoded into messages.
    pub frames_ok: u64,
    /// Bytes discarded while looking for a frame start (noise, broken frames).
    pub bytes_skipped: u64,
    /// Frame candidates of a known message whose checksum did not match.
    pub crc_errors: u64,
    /// Frame candidates whose message id is not in the common dialect.
    pub unknown_messages: u64,
    /// CRC-valid frames whose payload did not parse (e.g. an unknown enum value).
    pub parse_errors: u64,
}

impl DecodeStats {
    /// Frames (or frame-like candidates) that were skipped for any reason.
    pub fn frames_skipped(&self) -> u64 {
        self.crc_errors + self.unknown_messages + self.parse_errors
    }
}

/// A decoded message with its sender.
#[derive(Debug, Clone)]
pub struct Frame {
    pub header: MavHeader,
    pub msg: MavMessage,
}

/// Incremental frame decoder over a byte stream (MAVLink 1 and 2 accepted).
#[derive(Debug)]
pub struct FrameDecoder {
    buf: Vec<u8>,
    start: usize,
    stats: DecodeStats,
}

impl Default for FrameDecoder {
    fn default() -> Self {
        Self::new()
    }
}

// Lives briefly on the stack; boxing the frame would allocate once per message.
#[allow(clippy::large_enum_variant)]
enum Candidate {
    /// Not enough bytes yet to judge the candidate.
    Incomplete,
    /// The marker does not begin a usable frame.
    Reject(Rejection),
    /// A complete, CRC-valid frame of `len` bytes: the message, or `None` if the payload
    /// did not parse.
    Valid(usize, Option<Frame>),
}

enum Rejection {
    Flags,
    Crc,
    UnknownId,
}

impl FrameDecoder {
    pub fn new() -> Self {
        FrameDecoder {
            buf: Vec::with_capacity(8 * MAX_FRAME_LEN),
            start: 0,
            stats: DecodeStats::default(),
        }
    }

    /// Counters since the decoder was created.
    pub fn stats(&self) -> DecodeStats {
        self.stats
    }

    /// Append bytes read from the stream.
    pub fn push(&mut self, data: &[u8]) {
        if self.start > 0 && self.start == self.buf.len() {
            self.buf.clear();
            self.start = 0;
        } else if self.start > 4 * MAX_FRAME_LEN {
            self.buf.drain(..self.start);
            self.start = 0;
        }
        self.buf.extend_from_slice(data);
    }

    /// Bytes buffered but not yet consumed (a partial frame or unjudged noise).
    pub fn pending(&self) -> usize {
        self.buf.len() - self.start
    }

    /// The next complete, valid message in the buffer, if any. A frame candidate that is still
    /// arriving holds back what follows it, so the frames decoded do not depend on how the
    /// stream was cut into chunks (a frame carried inside another frame's payload stays
    /// inside it).
    pub fn next_frame(&mut self) -> Option<Frame> {
        self.next(false)
    }

    /// [`Self::next_frame`] for a stream that has gone quiet (a read timed out): a pending
    /// candidate that is still incomplete is taken for noise when a complete valid frame starts
    /// after it, so a false marker with a long length field cannot hold back (and stall) the
    /// frames behind it.
    pub fn next_frame_when_idle(&mut self) -> Option<Frame> {
        self.next(true)
    }

    fn next(&mut self, idle: bool) -> Option<Frame> {
        loop {
            let rest = &self.buf[self.start..];
            let Some(offset) = rest.iter().position(|&b| is_marker(b)) else {
                self.stats.bytes_skipped += rest.len() as u64;
                self.start = self.buf.len();
                return None;
            };
            self.stats.bytes_skipped += offset as u64;
            self.start += offset;
            match inspect(&self.buf[self.start..]) {
                Candidate::Incomplete => {
                    if !idle {
                        return None;
                    }
                    // A false marker with a long length field would hold back every frame
                    // behind it (and stall a lockstep loop): if a complete valid frame
                    // starts further on, the pending candidate was noise.
                    let (skip, frame) = self.valid_frame_ahead()?;
                    self.stats.bytes_skipped += skip as u64;
                    self.start += skip;
                    if let Some(f) = self.take(frame) {
                        return Some(f);
                    }
                }
                Candidate::Reject(why) => {
                    match why {
                        Rejection::Crc => self.stats.crc_errors += 1,
                        Rejection::UnknownId => self.stats.unknown_messages += 1,
                        Rejection::Flags => {}
                    }
                    self.stats.bytes_skipped += 1;
                    self.start += 1;
                }
                Candidate::Valid(len, frame) => {
                    if let Some(f) = self.take((len, frame)) {
                        return Some(f);
                    }
                }
            }
        }
    }

    /// Consume a valid frame of `len` bytes at `start`; count it.
    fn take(&mut self, (len, frame): (usize, Option<Frame>)) -> Option<Frame> {
        self.start += len;
        match frame {
            Some(f) => {
                self.stats.frames_ok += 1;
                Some(f)
            }
            None => {
                self.stats.parse_errors += 1;
                None
            }
        }
    }

    /// Offset (from `start`) and contents of the first complete valid frame after `start`.
    fn valid_frame_ahead(&self) -> Option<(usize, (usize, Option<Frame>))> {
        let rest = &self.buf[self.start..];
        (1..rest.len())
            .filter(|&i| is_marker(rest[i]))
            .find_map(|i| match inspect(&rest[i..]) {
                Candidate::Valid(len, frame) => Some((i, (len, frame))),
                _ => None,
            })
    }
}

fn is_marker(b: u8) -> bool {
    b == STX_V2 || b == STX_V1
}

/// Judge the frame candidate at the start of `c` (which begins with a marker).
fn inspect(c: &[u8]) -> Candidate {
    let v2 = c[0] == STX_V2;
    let header_len = if v2 { V2_HEADER_LEN } else { V1_HEADER_LEN };
    if c.len() < 3 {
        return Candidate::Incomplete;
    }
    let payload_len = usize::from(c[1]);
    let signature_len = if v2 {
        let iflags = c[2];
        if iflags & !IFLAG_SIGNED != 0 {
            return Candidate::Reject(Rejection::Flags);
        }
        if iflags & IFLAG_SIGNED != 0 {
            SIGNATURE_LEN
        } else {
            0
        }
    } else {
        0
    };
    let frame_len = header_len + payload_len + CHECKSUM_LEN + signature_len;
    if c.len() < frame_len {
        return Candidate::Incomplete;
    }
    let (msg_id, seq, sysid, compid) = if v2 {
        (u32::from_le_bytes([c[7], c[8], c[9], 0]), c[4], c[5], c[6])
    } else {
        (u32::from(c[5]), c[2], c[3], c[4])
    };
    let crc_at = header_len + payload_len;
    let expected = u16::from_le_bytes([c[crc_at], c[crc_at + 1]]);
    let actual = calculate_crc(&c[1..crc_at], MavMessage::extra_crc(msg_id));
    if actual != expected {
        return Candidate::Reject(if MavMessage::default_message_from_id(msg_id).is_none() {
            Rejection::UnknownId
        } else {
            Rejection::Crc
        });
    }
    let version = if v2 {
        MavlinkVersion::V2
    } else {
        MavlinkVersion::V1
    };
    let frame = MavMessage::parse(version, msg_id, &c[header_len..crc_at])
        .ok()
        .map(|msg| Frame {
            header: MavHeader {
                system_id: u32::from(sysid),
                component_id: compid,
                sequence: seq,
            },
            msg,
        });
    Candidate::Valid(frame_len, frame)
}

/// Encodes messages as MAVLink 2 frames from one system/component, numbering them.
#[derive(Debug)]
pub struct FrameEncoder {
    system_id: u8,
    component_id: u8,
    sequence: u8,
    raw: MAVLinkV2MessageRaw,
}

impl FrameEncoder {
    pub fn new(system_id: u8, component_id: u8) -> Self {
        FrameEncoder {
            system_id,
            component_id,
            sequence: 0,
            raw: MAVLinkV2MessageRaw::new(),
        }
    }

    /// The wire bytes of `msg` as the next frame of this sender.
    pub fn encode(&mut self, msg: &MavMessage) -> &[u8] {
        let header = MavHeader {
            system_id: u32::from(self.system_id),
            component_id: self.component_id,
            sequence: self.sequence,
        };
        self.sequence = self.sequence.wrapping_add(1);
        self.raw = MAVLinkV2MessageRaw::new();
        self.raw.serialize_message(header, msg);
        self.raw.raw_bytes()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use mavlink::dialects::common::{HEARTBEAT_DATA, MavAutopilot, MavModeFlag, MavState, MavType};

    fn heartbeat() -> MavMessage {
        MavMessage::HEARTBEAT(HEARTBEAT_DATA {
            custom_mode: 7,
            mavtype: MavType::MAV_TYPE_QUADROTOR,
            autopilot: MavAutopilot::MAV_AUTOPILOT_PX4,
            base_mode: MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
            system_status: MavState::MAV_STATE_STANDBY,
            mavlink_version: 3,
        })
    }

    #[test]
    fn a_frame_split_into_single_bytes_decodes_once() {
        let mut enc = FrameEncoder::new(1, 1);
        let bytes = enc.encode(&heartbeat()).to_vec();
        let mut dec = FrameDecoder::new();
        let mut got = Vec::new();
        for b in &bytes {
            dec.push(std::slice::from_ref(b));
            while let Some(f) = dec.next_frame() {
                got.push(f);
            }
        }
        assert_eq!(got.len(), 1);
        assert!(matches!(got[0].msg, MavMessage::HEARTBEAT(ref h) if h.custom_mode == 7));
        assert_eq!(got[0].header.system_id, 1);
        assert_eq!(dec.stats().bytes_skipped, 0);
    }

    #[test]
    fn garbage_between_frames_is_skipped_and_counted() {
        let mut enc = FrameEncoder::new(1, 1);
        let mut stream = b"noise".to_vec();
        stream.extend_from_slice(enc.encode(&heartbeat()));
        // A frame start marker followed by a corrupted heartbeat.
        let mut broken = enc.encode(&heartbeat()).to_vec();
        broken[12] ^= 0xFF;
        stream.extend_from_slice(&broken);
        stream.extend_from_slice(enc.encode(&heartbeat()));
        let mut dec = FrameDecoder::new();
        dec.push(&stream);
        let mut n = 0;
        while dec.next_frame().is_some() {
            n += 1;
        }
        assert_eq!(n, 2);
        let s = dec.stats();
        assert_eq!(s.frames_ok, 2);
        assert_eq!(s.crc_errors, 1);
        assert_eq!(s.bytes_skipped, 5 + broken.len() as u64);
        assert_eq!(dec.pending(), 0);
    }

    #[test]
    fn a_false_marker_with_a_long_length_does_not_hold_back_the_next_frame() {
        let mut enc = FrameEncoder::new(1, 1);
        // 0xFD, length 250, flags 0: waits for 262 bytes that never come.
        let mut stream = vec![0xFD, 250, 0, 1, 2, 3];
        let hb = enc.encode(&heartbeat()).to_vec();
        stream.extend_from_slice(&hb);
        let mut dec = FrameDecoder::new();
        dec.push(&stream);
        // While bytes may still come, the candidate waits; once the stream is quiet, it is
        // noise and the heartbeat behind it is decoded.
        assert!(dec.next_frame().is_none());
        assert!(dec.next_frame_when_idle().is_some());
        assert_eq!(dec.stats().bytes_skipped, 6);
        assert_eq!(dec.pending(), 0);
    }

    #[test]
    fn a_frame_inside_another_frame_s_payload_is_not_taken_out_of_it_when_bytes_arrive_in_pieces() {
        use mavlink::dialects::common::HIL_ACTUATOR_CONTROLS_DATA;
        let mut enc = FrameEncoder::new(1, 1);
        let inner = enc.encode(&heartbeat()).to_vec();
        // An outer frame whose controls carry the heartbeat's bytes (found by the
        // mavlink_link fuzz target: the decoded frames depended on the chunk size).
        let mut bytes = [0x11u8; 64];
        bytes[8..8 + inner.len()].copy_from_slice(&inner);
        let mut controls = [0f32; 16];
        for (c, b) in controls.iter_mut().zip(bytes.chunks(4)) {
            *c = f32::from_le_bytes([b[0], b[1], b[2], b[3]]);
        }
        let outer = enc
            .encode(&MavMessage::HIL_ACTUATOR_CONTROLS(
                HIL_ACTUATOR_CONTROLS_DATA {
                    time_usec: 1,
                    controls,
                    mode: MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
                    flags: mavlink::dialects::common::HilActuatorControlsFlags::empty(),
                },
            ))
            .to_vec();
        let at = outer.windows(inner.len()).position(|w| w == inner).unwrap();
        let decode = |cut: usize| {
            let mut dec = FrameDecoder::new();
            let mut ids = vec![];
            for part in [&outer[..cut], &outer[cut..]] {
                dec.push(part);
                while let Some(f) = dec.next_frame() {
                    ids.push(f.msg.message_id());
                }
            }
            ids
        };
        let whole = decode(outer.len());
        assert_eq!(whole, vec![outer_id()]);
        // Cut just after the inner frame: the outer one is still arriving.
        assert_eq!(decode(at + inner.len()), whole);
    }

    fn outer_id() -> u32 {
        93 // HIL_ACTUATOR_CONTROLS
    }

    #[test]
    fn a_frame_that_is_still_arriving_is_not_skipped() {
        let mut enc = FrameEncoder::new(1, 1);
        let hb = enc.encode(&heartbeat()).to_vec();
        let mut dec = FrameDecoder::new();
        dec.push(&hb[..hb.len() - 1]);
        assert!(dec.next_frame().is_none());
        dec.push(&hb[hb.len() - 1..]);
        assert!(dec.next_frame().is_some());
        assert_eq!(dec.stats().bytes_skipped, 0);
    }

    #[test]
    fn unknown_message_ids_are_counted_not_fatal() {
        let mut enc = FrameEncoder::new(1, 1);
        let mut unknown = enc.encode(&heartbeat()).to_vec();
        unknown[7] = 0x39; // message id 0x303039 is in no dialect
        unknown[8] = 0x30;
        unknown[9] = 0x30;
        let mut stream = unknown.clone();
        stream.extend_from_slice(enc.encode(&heartbeat()));
        let mut dec = FrameDecoder::new();
        dec.push(&stream);
        assert!(dec.next_frame().is_some());
        assert_eq!(dec.stats().unknown_messages, 1);
    }

    #[test]
    fn sequence_numbers_increase_per_frame() {
        let mut enc = FrameEncoder::new(1, 1);
        let a = enc.encode(&heartbeat())[4];
        let b = enc.encode(&heartbeat())[4];
        assert_eq!(b, a.wrapping_add(1));
    }
}
