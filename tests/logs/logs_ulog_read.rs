//! rflysat's own ULog reader (`logs::ulog_read`): every malformed input is an error naming its
//! byte offset and what was expected, never a panic; nested formats, arrays, padding and
//! appended data are read as PX4's format description says; and on real logs (the data set's
//! PX4 1.10 HITL and 1.12 SITL logs) it decodes what pyulog decodes, bit for bit.

use crate::logs_common::dataset;
use crate::logs_common::pyulog_fields::agree_with_pyulog;
use rflysat::logs::ulog_read::{
    ErrorKind, MAX_NESTING, Message, SYNC_MAGIC, Scalar, UlogError, UlogReader,
};

/// The 16-byte header (version 1, start time 1000 µs).
fn header() -> Vec<u8> {
    let mut b = b"ULog\x01\x12\x35\x01".to_vec();
    b.extend_from_slice(&1000u64.to_le_bytes());
    b
}

/// One message: 2-byte little-endian size, 1-byte type, body.
fn msg(kind: u8, body: &[u8]) -> Vec<u8> {
    let mut m = (body.len() as u16).to_le_bytes().to_vec();
    m.push(kind);
    m.extend_from_slice(body);
    m
}

fn flag_bits(incompat0: u8, appended: [u64; 3]) -> Vec<u8> {
    let mut b = vec![0u8; 8];
    b.push(incompat0);
    b.extend_from_slice(&[0u8; 7]);
    for o in appended {
        b.extend_from_slice(&o.to_le_bytes());
    }
    msg(b'B', &b)
}

fn subscribe(multi_id: u8, msg_id: u16, name: &str) -> Vec<u8> {
    let mut b = vec![multi_id];
    b.extend_from_slice(&msg_id.to_le_bytes());
    b.extend_from_slice(name.as_bytes());
    msg(b'A', &b)
}

fn data(msg_id: u16, body: &[u8]) -> Vec<u8> {
    let mut b = msg_id.to_le_bytes().to_vec();
    b.extend_from_slice(body);
    msg(b'D', &b)
}

/// A small valid log: header, flag bits, one format, one subscription, two records.
fn small_log() -> Vec<u8> {
    let mut b = header();
    b.extend(flag_bits(0, [0; 3]));
    b.extend(msg(b'F', b"pos:uint64_t timestamp;float x;"));
    b.extend(subscribe(0, 0, "pos"));
    for (t, x) in [(1_000_000u64, 1.5f32), (2_000_000, -2.0)] {
        let mut r = t.to_le_bytes().to_vec();
        r.extend_from_slice(&x.to_le_bytes());
        b.extend(data(0, &r));
    }
    b
}

/// Reads every message; the records as (msg id, bytes), or the first error.
fn read_all(bytes: &[u8]) -> Result<Vec<(u16, Vec<u8>)>, UlogError> {
    let mut r = UlogReader::new(bytes)?;
    let mut records = Vec::new();
    while let Some(m) = r.next_message()? {
        if let Message::Data { msg_id, bytes, .. } = m {
            records.push((msg_id, bytes.to_vec()));
        }
    }
    Ok(records)
}

fn error_of(bytes: &[u8]) -> UlogError {
    read_all(bytes).expect_err("an error expected")
}

#[test]
fn a_small_log_reads_its_records_and_ends_cleanly() {
    let records = read_all(&small_log()).unwrap();
    assert_eq!(records.len(), 2);
    assert_eq!(records[1].0, 0);
    assert_eq!(Scalar::F32.decode(&records[1].1, 8), Some(-2.0));
    assert_eq!(Scalar::U64.decode(&records[0].1, 0), Some(1e6));
    let log = small_log();
    let r = UlogReader::new(&log[..]).unwrap();
    assert_eq!(r.header().version, 1);
    assert_eq!(r.header().start_us, 1000);
}

#[test]
fn a_truncated_header_is_an_error_at_byte_0() {
    for n in [1usize, 6, 7, 8, 15] {
        let log = small_log();
        let e = UlogReader::new(&log[..n]).err().unwrap();
        assert_eq!((e.kind, e.offset), (ErrorKind::Truncated, 0), "{n}: {e}");
        assert!(e.message.contains("16-byte ULog header"), "{e}");
    }
    for bad in [&b""[..], b"ULoX\x01\x12\x35\x01", b"not a ULog file at all"] {
        let e = UlogReader::new(bad).err().unwrap();
        assert_eq!(e.kind, ErrorKind::NotUlog, "{e}");
        assert!(e.message.contains("magic"), "{e}");
    }
}

#[test]
fn a_message_whose_length_runs_past_the_end_is_truncated_at_its_offset() {
    let mut b = header();
    b.extend(flag_bits(0, [0; 3]));
    let at = b.len() as u64;
    let mut f = msg(b'F', b"pos:uint64_t timestamp;float x;");
    f[0] = 100; // announces 100 bytes, holds 30
    b.extend(f);
    let e = error_of(&b);
    assert_eq!((e.kind, e.offset), (ErrorKind::Truncated, at), "{e}");
    assert!(
        e.message.contains("format definition at byte 59")
            && e.message.contains("100 bytes announced"),
        "{e}"
    );
    // Cut inside a message's 3-byte header.
    let mut b = small_log();
    b.extend_from_slice(&[5, 0]);
    let e = error_of(&b);
    assert_eq!(e.kind, ErrorKind::Truncated, "{e}");
    assert!(e.message.contains("3-byte header"), "{e}");
}

#[test]
fn every_cut_of_a_log_is_its_records_so_far_or_a_truncation_never_a_panic() {
    let full = small_log();
    for n in 0..full.len() {
        match read_all(&full[..n]) {
            Ok(records) => assert!(records.len() <= 2),
            Err(e) => assert!(
                matches!(e.kind, ErrorKind::Truncated | ErrorKind::NotUlog),
                "cut at {n}: {e}"
            ),
        }
    }
    // Every byte of the log flipped in turn: an error or records, never a panic.
    for i in 0..full.len() {
        for v in [0u8, 0xff, full[i] ^ 0x55] {
            let mut b = full.clone();
            b[i] = v;
            let _ = read_all(&b);
        }
    }
}

#[test]
fn subscribing_an_unknown_format_name_is_an_error_naming_it() {
    let mut b = header();
    b.extend(msg(b'F', b"pos:uint64_t timestamp;float x;"));
    let at = b.len() as u64;
    b.extend(subscribe(0, 0, "vehicle_nope"));
    let e = error_of(&b);
    assert_eq!((e.kind, e.offset), (ErrorKind::Malformed, at), "{e}");
    assert!(
        e.message
            .contains("`vehicle_nope`, which no format definition names"),
        "{e}"
    );
    // A field whose nested type is not defined.
    let mut b = header();
    b.extend(msg(b'F', b"pos:uint64_t timestamp;vec3 p;"));
    b.extend(subscribe(0, 0, "pos"));
    let e = error_of(&b);
    assert!(
        e.message
            .contains("`vec3`, which no format definition names"),
        "{e}"
    );
}

#[test]
fn a_recursive_or_too_deep_nested_format_is_refused() {
    let mut b = header();
    b.extend(msg(b'F', b"a:uint64_t timestamp;b inner;"));
    b.extend(msg(b'F', b"b:float v;a back;"));
    b.extend(subscribe(0, 0, "a"));
    let e = error_of(&b);
    assert_eq!(e.kind, ErrorKind::Malformed, "{e}");
    assert!(e.message.contains("nest recursively (a → b → a)"), "{e}");
    // A format containing itself directly.
    let mut b = header();
    b.extend(msg(b'F', b"loop:uint64_t timestamp;loop again;"));
    b.extend(subscribe(0, 0, "loop"));
    assert!(error_of(&b).message.contains("recursively"));
    // A chain deeper than the limit (no cycle).
    let mut b = header();
    let n = MAX_NESTING + 2;
    for i in 0..n {
        let f = format!("f{i}:uint8_t v;f{} next;", i + 1);
        b.extend(msg(b'F', f.as_bytes()));
    }
    b.extend(msg(b'F', format!("f{n}:uint8_t v;").as_bytes()));
    b.extend(subscribe(0, 0, "f0"));
    let e = error_of(&b);
    assert!(
        e.message
            .contains(&format!("deeper than {MAX_NESTING} levels")),
        "{e}"
    );
    // Nested arrays multiplying past the 65,535 bytes a message holds.
    let mut b = header();
    b.extend(msg(b'F', b"big:uint64_t[4096] v;"));
    b.extend(msg(b'F', b"huge:uint64_t timestamp;big[1000] all;"));
    b.extend(subscribe(0, 0, "huge"));
    assert!(
        error_of(&b)
            .message
            .contains("larger than a ULog message can hold")
    );
}

#[test]
fn data_before_its_subscription_is_an_error() {
    let mut b = header();
    b.extend(flag_bits(0, [0; 3]));
    b.extend(msg(b'F', b"pos:uint64_t timestamp;float x;"));
    let at = b.len() as u64;
    b.extend(data(0, &[0u8; 12]));
    b.extend(subscribe(0, 0, "pos"));
    let e = error_of(&b);
    assert_eq!((e.kind, e.offset), (ErrorKind::Malformed, at), "{e}");
    assert!(e.message.contains("before any subscription"), "{e}");
}

#[test]
fn data_for_a_msg_id_never_subscribed_or_removed_is_an_error() {
    let mut b = small_log();
    let at = b.len() as u64;
    b.extend(data(7, &[0u8; 12]));
    let e = error_of(&b);
    assert_eq!((e.kind, e.offset), (ErrorKind::Malformed, at), "{e}");
    assert!(
        e.message
            .contains("msg id 7, which no add-logged-message subscribed"),
        "{e}"
    );
    let mut b = small_log();
    b.extend(msg(b'R', &0u16.to_le_bytes()));
    b.extend(data(0, &[0u8; 12]));
    assert!(error_of(&b).message.contains("msg id 0, which no"));
    // Subscribing a msg id twice.
    let mut b = small_log();
    b.extend(subscribe(1, 0, "pos"));
    assert!(error_of(&b).message.contains("subscribes msg id 0 again"));
}

#[test]
fn a_record_of_the_wrong_size_is_an_error_naming_the_expected_size() {
    let mut b = small_log();
    let at = b.len() as u64;
    b.extend(data(0, &[0u8; 11]));
    let e = error_of(&b);
    assert_eq!((e.kind, e.offset), (ErrorKind::Malformed, at), "{e}");
    assert!(
        e.message
            .contains("holds 11 byte(s) of `pos` (msg id 0), 12 expected"),
        "{e}"
    );
}

#[test]
fn short_fixed_parts_and_bad_text_are_errors_at_their_offset() {
    let cases: Vec<(Vec<u8>, &str)> = vec![
        (
            msg(b'A', &[0, 1]),
            "add-logged-message at byte 16 holds 2 byte(s), at least 3",
        ),
        (
            msg(b'I', &[9, b'a']),
            "info message at byte 16 holds 2 byte(s), but its key alone is 9",
        ),
        (
            msg(b'M', &[0]),
            "multi info message at byte 16 holds 1 byte(s), at least 2",
        ),
        (
            msg(b'Q', &[0, 4, b'a']),
            "default parameter message at byte 16 holds 3 byte(s), but its key alone is 4",
        ),
        (
            msg(b'P', &[]),
            "parameter message at byte 16 holds no key length",
        ),
        (
            msg(b'L', &[b'6', 0, 0]),
            "logged string at byte 16 holds 3 byte(s), at least 9",
        ),
        (
            msg(b'C', &[b'6'; 10]),
            "tagged logged string at byte 16 holds 10 byte(s), at least 11",
        ),
        (
            msg(b'S', &[0; 8]),
            "sync message at byte 16 does not hold the sync magic",
        ),
        (
            msg(b'O', &[1]),
            "dropout message at byte 16 holds 1 byte(s), at least 2",
        ),
        (
            msg(b'R', &[1]),
            "remove-logged-message at byte 16 holds 1 byte(s), at least 2",
        ),
        (
            msg(b'F', &[0xff, b':']),
            "format definition at byte 16 is not text",
        ),
        (msg(b'F', b"pos uint64_t timestamp;"), "has no `:`"),
        (msg(b'F', b"pos:uint64_t;"), "without a type"),
        (msg(b'F', b"pos:float[x] v;"), "expected `type[N]`"),
        (msg(b'F', b"pos:float v;float v;"), "two fields named `v`"),
        (msg(b'F', b"pos:"), "has no field"),
        (msg(b'F', b"p-s:float v;"), "names its format `p-s`"),
        (msg(b'F', b"pos:fl*at v;"), "the type `fl*at`"),
        (
            [msg(b'I', &[0]), flag_bits(0, [0; 3])].concat(),
            "flag bits message at byte 20 is not the first",
        ),
        (
            msg(b'B', &[0; 39]),
            "flag bits message at byte 16 holds 39 byte(s), at least 40",
        ),
        (
            [msg(b'F', b"a:float v;"), msg(b'F', b"a:float w;")].concat(),
            "defines `a` a second time",
        ),
    ];
    for (body, expected) in cases {
        let mut b = header();
        b.extend(body);
        let e = error_of(&b);
        assert_eq!(e.kind, ErrorKind::Malformed, "{expected}: {e}");
        assert!(
            e.message.contains(expected),
            "expected `{expected}` in: {e}"
        );
    }
    // A good sync message and a dropout are read.
    let mut b = small_log();
    b.extend(msg(b'S', &SYNC_MAGIC));
    b.extend(msg(b'O', &25u16.to_le_bytes()));
    assert_eq!(read_all(&b).unwrap().len(), 2);
}

#[test]
fn unknown_incompatible_flag_bits_refuse_the_log_and_unknown_messages_are_skipped() {
    let mut b = header();
    b.extend(flag_bits(0b10, [0; 3]));
    let e = error_of(&b);
    assert!(e.message.contains("incompatible flag bits"), "{e}");
    // A longer flag-bits message is allowed (the rest ignored), and a message type the
    // description does not name is skipped.
    let mut b = header();
    let mut fb = flag_bits(0, [0; 3]);
    fb[0] = 44;
    fb.extend_from_slice(&[7; 4]);
    b.extend(fb);
    b.extend(msg(b'Z', b"future"));
    b.extend_from_slice(&small_log()[16 + 43..]);
    let mut r = UlogReader::new(&b[..]).unwrap();
    let mut unknown = 0;
    let mut records = 0;
    while let Some(m) = r.next_message().unwrap() {
        match m {
            Message::Unknown { kind } => {
                assert_eq!(kind, b'Z');
                unknown += 1
            }
            Message::Data { .. } => records += 1,
            _ => {}
        }
    }
    assert_eq!((unknown, records), (1, 2));
}

#[test]
fn nested_formats_arrays_and_padding_are_laid_out_as_described() {
    let mut b = header();
    b.extend(flag_bits(0, [0; 3]));
    // `inner` is used before it is defined, as the description allows.
    b.extend(msg(
        b'F',
        b"outer:uint64_t timestamp;inner[2] pair;int16_t k;char[3] tag;uint8_t[5] _padding0;",
    ));
    b.extend(msg(b'F', b"inner:float[2] v;uint8_t[2] _padding0;"));
    b.extend(subscribe(3, 9, "outer"));
    // 8 + 2 * (8 + 2) + 2 + 3 = 33 bytes logged, 38 with the trailing padding.
    let mut rec = 5u64.to_le_bytes().to_vec();
    for v in [1.0f32, 2.0, 3.0, 4.0] {
        rec.extend_from_slice(&v.to_le_bytes());
        if v == 2.0 || v == 4.0 {
            rec.extend_from_slice(&[0xee, 0xee]);
        }
    }
    rec.extend_from_slice(&(-7i16).to_le_bytes());
    rec.extend_from_slice(b"abc");
    assert_eq!(rec.len(), 33);
    b.extend(data(9, &rec));
    let mut padded = rec.clone();
    padded.extend_from_slice(&[0; 5]);
    b.extend(data(9, &padded));
    let mut r = UlogReader::new(&b[..]).unwrap();
    let mut seen = 0;
    while let Some(m) = r.next_message().unwrap() {
        if let Message::Data {
            msg_id,
            subscription,
            bytes,
        } = m
        {
            assert_eq!((msg_id, subscription.multi_id), (9, 3));
            assert_eq!((subscription.size, subscription.size_unpadded), (38, 33));
            let bytes = bytes.to_vec();
            let f = |path: &str| {
                r.field(subscription.format, path)
                    .map(|(o, ty)| ty.decode(&bytes, o).unwrap())
            };
            assert_eq!(f("timestamp"), Some(5.0));
            assert_eq!(f("pair[0].v[1]"), Some(2.0));
            assert_eq!(f("pair[1].v[0]"), Some(3.0));
            assert_eq!(f("k"), Some(-7.0));
            assert_eq!(f("tag[2]"), Some(b'c' as f64));
            for absent in [
                "_padding0",
                "pair[1]._padding0",
                "pair[2].v[0]",
                "pair.v[0]",
                "k[0]",
                "pair[0]",
                "nope",
            ] {
                assert_eq!(f(absent), None, "{absent}");
            }
            seen += 1;
        }
    }
    assert_eq!(seen, 2);
}

#[test]
fn appended_data_is_read_after_the_cut_message_is_dropped() {
    let base = small_log();
    let mut b = header();
    // The flag bits take 43 bytes; the offset is filled in once known.
    b.extend(flag_bits(1, [0; 3]));
    b.extend_from_slice(&base[16 + 43..]);
    // A record cut after 5 of its 15 bytes, where the appended data starts.
    let mut cut = 3_000_000u64.to_le_bytes().to_vec();
    cut.extend_from_slice(&9.0f32.to_le_bytes());
    b.extend_from_slice(&data(0, &cut)[..5]);
    let appended_at = b.len() as u64;
    let mut rec = 4_000_000u64.to_le_bytes().to_vec();
    rec.extend_from_slice(&8.0f32.to_le_bytes());
    b.extend(data(0, &rec));
    b[16 + 3 + 16..16 + 3 + 24].copy_from_slice(&appended_at.to_le_bytes());
    let records = read_all(&b).unwrap();
    assert_eq!(records.len(), 3, "two before the cut, one appended");
    assert_eq!(Scalar::F32.decode(&records[2].1, 8), Some(8.0));
    // The file ending before its appended data is a truncation.
    let e = error_of(&b[..appended_at as usize - 2]);
    assert_eq!(e.kind, ErrorKind::Truncated, "{e}");
    // An offset pointing before the end of the flag bits is refused.
    let mut bad = b.clone();
    bad[16 + 3 + 16..16 + 3 + 24].copy_from_slice(&20u64.to_le_bytes());
    assert!(
        error_of(&bad)
            .message
            .contains("places appended data at byte 20")
    );
}

#[test]
fn the_data_sets_hitl_and_sitl_logs_decode_as_pyulog_decodes_them() {
    let Some(d) = dataset() else { return };
    for log in [
        "HITL/ST001/log/ST001.ulg",
        "HITL/ST024/log/ST024.ulg",
        "SITL/ST020/log/10_34_41.ulg",
    ] {
        let path = d.join(log);
        let Some(n) = agree_with_pyulog(&path) else {
            return;
        };
        println!("{log}: {n} values identical to pyulog");
        assert!(n > 10_000, "{log}: {n}");
    }
}

#[test]
fn rflysats_own_flight_ulog_decodes_as_pyulog_decodes_it() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let (code, _, err) = crate::logs_common::rflysat(&[
        "run",
        "campaigns/paper-rt.yaml",
        "--out",
        out.to_str().unwrap(),
        "-q",
        "--filter",
        "id(RT001)",
    ]);
    assert!(code == 0 || code == 1, "{err}");
    let Some(n) = agree_with_pyulog(&out.join("flights/RT001.ulg")) else {
        return;
    };
    println!("flights/RT001.ulg: {n} values identical to pyulog");
    assert!(n > 10_000, "{n}");
}
