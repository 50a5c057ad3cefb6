//! MAVLink HIL link input: the frame decoder fed in chunks (the first byte picks the chunk
//! size), then the simulator side's handling of every decoded message: actuator decoding for
//! SITL and HITL rigs, PX4 mode names, version and text fields, PX4's STATUSTEXT chunks
//! joined into lines (one frame every 50 ms of simulated time). The same bytes in one piece
//! must decode to the same frames (a chunk boundary never decides what is a frame; only the
//! stream going quiet does).
#![no_main]
use libfuzzer_sys::fuzz_target;
use mavlink::dialects::common::MavMessage;
use rflysat::hil::codec::{Frame, FrameDecoder};
use rflysat::hil::messages::{self, RigKind};

fn decode(data: &[u8], chunk: usize) -> Vec<Frame> {
    let mut d = FrameDecoder::new();
    let mut frames = Vec::new();
    for part in data.chunks(chunk) {
        d.push(part);
        while let Some(f) = d.next_frame() {
            frames.push(f);
        }
    }
    // The stream goes quiet: what is still pending is judged as the link does on a read
    // time-out.
    while let Some(f) = d.next_frame_when_idle() {
        frames.push(f);
    }
    frames
}

fuzz_target!(|data: &[u8]| {
    let Some((&first, bytes)) = data.split_first() else {
        return;
    };
    let chunk = usize::from(first % 64) + 1;
    let frames = decode(bytes, chunk);
    let whole = decode(bytes, bytes.len().max(1));
    assert_eq!(
        frames.iter().map(|f| f.header.sequence).collect::<Vec<_>>(),
        whole.iter().map(|f| f.header.sequence).collect::<Vec<_>>(),
        "chunked and whole decoding differ"
    );
    let mut joiner = messages::StatusTextJoiner::default();
    let mut lines = Vec::new();
    let mut chunk_bytes = 0;
    for (i, f) in frames.iter().enumerate() {
        let t_s = i as f64 * 0.05;
        lines.extend(joiner.stale(t_s));
        match &f.msg {
            MavMessage::HIL_ACTUATOR_CONTROLS(m) => {
                for kind in [RigKind::Sitl, RigKind::Hitl] {
                    for motors in [0, 4, 6, 8, 64] {
                        let a = messages::decode_actuators(m, motors, kind);
                        assert!(a.command.motors.iter().all(|v| (0.0..=1.0).contains(v)));
                    }
                }
            }
            MavMessage::HEARTBEAT(h) => {
                let _ = messages::px4_mode_name(h.custom_mode);
            }
            MavMessage::AUTOPILOT_VERSION(v) => {
                let _ = messages::firmware_version_text(v.flight_sw_version);
                let _ = messages::firmware_git_hash(&v.flight_custom_version);
            }
            MavMessage::STATUSTEXT(t) => {
                let _ = messages::char_text(&t.text[..]);
                chunk_bytes += t.text.len();
                lines.extend(joiner.push(t, t_s));
            }
            _ => {}
        }
    }
    lines.extend(joiner.take());
    // Every line is text the chunks carried, trimmed and not empty, in the order it began.
    assert!(lines.iter().map(|l| l.text.len()).sum::<usize>() <= 3 * chunk_bytes);
    assert!(lines.iter().all(|l| !l.text.is_empty() && l.text.trim() == l.text));
    assert!(lines.windows(2).all(|w| w[0].t_s <= w[1].t_s));
});
