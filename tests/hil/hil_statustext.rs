//! STATUSTEXT lines longer than one message (50 bytes) arrive in chunks and are joined
//! (`rflysat::hil::messages::StatusTextJoiner`): PX4's arming refusals and failsafe reasons
//! are quoted whole in results.json, not cut at 50 bytes.

use mavlink::dialects::common::{MavSeverity, STATUSTEXT_DATA};
use rflysat::hil::messages::StatusTextJoiner;

/// The chunks an autopilot sends for `text` under `id`, as PX4's STATUSTEXT stream cuts it:
/// 50 bytes each, the last NUL-padded (none after a line of a whole number of chunks).
fn chunks(text: &str, id: u16) -> Vec<STATUSTEXT_DATA> {
    text.as_bytes()
        .chunks(50)
        .enumerate()
        .map(|(k, c)| {
            let mut b = [0u8; 50];
            b[..c.len()].copy_from_slice(c);
            STATUSTEXT_DATA {
                severity: MavSeverity::MAV_SEVERITY_CRITICAL,
                text: b.into(),
                id,
                chunk_seq: k as u8,
            }
        })
        .collect()
}

fn texts(j: &mut StatusTextJoiner, msgs: &[STATUSTEXT_DATA], t_s: f64) -> Vec<String> {
    msgs.iter()
        .flat_map(|m| j.push(m, t_s))
        .map(|l| l.text)
        .collect()
}

#[test]
fn a_line_in_two_chunks_is_one_line() {
    let line = "Arming denied: Resolve system health failures first";
    assert_eq!(line.len(), 51);
    let mut j = StatusTextJoiner::default();
    assert_eq!(texts(&mut j, &chunks(line, 7), 3.0), vec![line.to_string()]);
    assert!(j.take().is_none(), "nothing left waiting");
}

#[test]
fn a_short_line_is_whole_at_once_and_a_blank_is_dropped() {
    let mut j = StatusTextJoiner::default();
    assert_eq!(
        texts(&mut j, &chunks("Takeoff detected", 0), 1.0),
        vec!["Takeoff detected".to_string()]
    );
    assert!(texts(&mut j, &chunks("   ", 1), 1.0).is_empty());
}

#[test]
fn a_line_of_whole_chunks_ends_at_the_next_line_or_after_waiting() {
    let fifty = "x".repeat(49) + "y";
    let hundred = "a".repeat(50) + &"b".repeat(50);
    let mut j = StatusTextJoiner::default();
    // Two full chunks: nothing yet (another chunk may follow).
    assert!(texts(&mut j, &chunks(&hundred, 3), 2.0).is_empty());
    // The next line (another id) ends it: both come out, in order, each with its time.
    let out: Vec<_> = chunks("Landing detected", 4)
        .iter()
        .flat_map(|m| j.push(m, 2.5))
        .collect();
    assert_eq!(out.len(), 2, "{out:?}");
    assert_eq!(out[0].text, hundred);
    assert_eq!(out[0].t_s, 2.0);
    assert_eq!(out[1].text, "Landing detected");
    // One full chunk and nothing after: whole once it has waited, not before.
    assert!(texts(&mut j, &chunks(&fifty, 5), 4.0).is_empty());
    let early = 4.0 + StatusTextJoiner::MAX_WAIT_S / 2.0;
    assert!(j.stale(early).is_none());
    let late = 4.0 + StatusTextJoiner::MAX_WAIT_S;
    assert_eq!(j.stale(late).map(|l| l.text), Some(fifty.clone()));
    // At the flight's end a waiting line is taken as it stands.
    assert!(texts(&mut j, &chunks(&fifty, 6), 9.0).is_empty());
    assert_eq!(j.take().map(|l| l.text), Some(fifty));
}

#[test]
fn chunks_of_another_line_or_out_of_order_do_not_join() {
    let long = "c".repeat(50) + "tail";
    let c = chunks(&long, 8);
    let mut j = StatusTextJoiner::default();
    // The first chunk, then a continuation of another id: the first stands alone, and the
    // stray continuation is kept as it is rather than lost.
    let mut stray = c[1].clone();
    stray.id = 9;
    let got = texts(&mut j, &[c[0].clone(), stray], 1.0);
    assert_eq!(got, vec!["c".repeat(50), "tail".to_string()]);
    // A repeated chunk number does not continue a line either.
    let mut again = c[0].clone();
    again.chunk_seq = 0;
    let got = texts(&mut j, &[c[0].clone(), again, c[1].clone()], 1.0);
    assert_eq!(got, vec!["c".repeat(50), long]);
}

#[test]
fn a_space_at_a_chunk_boundary_is_kept() {
    // Blanks are trimmed off the whole line only, never off a chunk.
    let line = format!("{} second part", "w".repeat(49));
    assert_eq!(&line[49..50], " ");
    let mut j = StatusTextJoiner::default();
    assert_eq!(texts(&mut j, &chunks(&line, 11), 0.5), vec![line]);
}
