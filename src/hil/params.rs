//! Autopilot parameters set over MAVLink before arming (`params:` of a case or rig), each
//! confirmed by the autopilot's PARAM_VALUE.
//!
//! How PX4 (v1.15) answers, read from its parameter manager: PARAM_SET is acted on only when
//! addressed to PX4's own system and component ids (the ids of the HEARTBEAT on the link) and
//! only when its `param_type` is the parameter's own type (INT32 or REAL32); otherwise, and
//! for a name it does not know, it prints an error on its console and sends nothing back.
//! INT32 values travel bytewise in the float field. So each parameter is first read
//! (PARAM_REQUEST_READ by name) to learn its type, then set with that type, and it counts as
//! set when a PARAM_VALUE reports the requested value. Requests are sent only once PX4's
//! ground-station link has heard from it (its MAVLink instance starts late in its start-up
//! script), are retransmitted while unanswered, and give up after a bounded time on both the
//! wall clock and simulated time: PX4 silent about a name means it does not have it.

pub use crate::results::ParamRecord;
use mavlink::dialects::common::{
    MavMessage, MavParamType, PARAM_REQUEST_READ_DATA, PARAM_SET_DATA, PARAM_VALUE_DATA,
};
use std::time::{Duration, Instant};

/// Parameter that enables PX4's MAV_CMD_INJECT_FAILURE handling.
pub const FAILURE_INJECTION_PARAM: &str = "SYS_FAILURE_EN";

/// Retransmit an unanswered request once this long has passed on both the wall clock and
/// simulated time: a fast lockstep compresses simulated time (10× real time would otherwise
/// send twenty requests a wall second), and a slow one stretches it.
const RETRY: Duration = Duration::from_millis(500);
/// Give up on a parameter this long (simulated) after its first request …
const GIVE_UP: Duration = Duration::from_secs(4);
/// … and at least this long on the wall clock (a fast lockstep compresses simulated time, and
/// on a loaded machine PX4's MAVLink thread was seen to stay silent for over 1 s of wall time
/// while its simulator thread kept stepping: 8 reads unanswered, a case error).
const GIVE_UP_WALL: Duration = Duration::from_secs(5);

#[derive(Debug, Clone, Copy, PartialEq)]
enum Stage {
    /// Reading it to learn its type.
    Read,
    /// Set with this type; waiting for a PARAM_VALUE with the value.
    Set {
        int: bool,
    },
    Done,
}

#[derive(Debug, Clone)]
struct Wanted {
    name: String,
    value: f64,
    stage: Stage,
    requests: u32,
    first_at: Option<(Instant, f64)>,
    last_at: Option<(Instant, f64)>,
    /// The last value the autopilot reported after a set (when it differs).
    reported: Option<f64>,
}

/// Parameters to set on the autopilot and how far each has got.
#[derive(Debug, Clone, Default)]
pub struct ParamSetter {
    wanted: Vec<Wanted>,
    confirmed: Vec<ParamRecord>,
}

/// Why a parameter could not be set (a case error: the case asks for something this
/// autopilot does not have or will not take).
#[derive(Debug, Clone, PartialEq)]
pub struct ParamFailure {
    pub name: String,
    pub message: String,
}

impl ParamSetter {
    /// `params` in name order (as the campaign's map gives them).
    pub fn new<'a>(params: impl IntoIterator<Item = (&'a String, &'a f64)>) -> ParamSetter {
        ParamSetter {
            wanted: params
                .into_iter()
                .map(|(n, v)| Wanted {
                    name: n.clone(),
                    value: *v,
                    stage: Stage::Read,
                    requests: 0,
                    first_at: None,
                    last_at: None,
                    reported: None,
                })
                .collect(),
            confirmed: Vec::new(),
        }
    }

    /// Every parameter confirmed (or none asked for).
    pub fn done(&self) -> bool {
        self.wanted.iter().all(|w| w.stage == Stage::Done)
    }

    pub fn is_empty(&self) -> bool {
        self.wanted.is_empty()
    }

    /// The confirmed parameters, in the order they were confirmed.
    pub fn confirmed(&self) -> &[ParamRecord] {
        &self.confirmed
    }

    /// Take a PARAM_VALUE: learn a type (and send the set), or confirm a value. Returns the
    /// messages to send.
    pub fn on_value(
        &mut self,
        v: &PARAM_VALUE_DATA,
        target: (u8, u8),
        now: Instant,
        t_s: f64,
    ) -> Result<Vec<MavMessage>, ParamFailure> {
        let name = super::messages::char_text(&v.param_id[..]);
        let Some(w) = self.wanted.iter_mut().find(|w| w.name == name) else {
            return Ok(Vec::new());
        };
        let int = is_int(v.param_type);
        match w.stage {
            Stage::Done => Ok(Vec::new()),
            Stage::Read => {
                if int && (w.value.fract() != 0.0 || w.value.abs() > f64::from(i32::MAX)) {
                    return Err(ParamFailure {
                        name: name.clone(),
                        message: format!(
                            "parameter {name} is an integer parameter of the autopilot; {} is not a 32-bit integer",
                            w.value
                        ),
                    });
                }
                w.stage = Stage::Set { int };
                w.requests = 0;
                w.first_at = Some((now, t_s));
                Ok(vec![w.request(target, now, t_s)])
            }
            Stage::Set { int } => {
                let got = decode(v.param_value, int);
                let want = decode(encode(w.value, int), int);
                if got == want {
                    w.stage = Stage::Done;
                    self.confirmed.push(ParamRecord {
                        name: w.name.clone(),
                        value: got,
                        kind: if int { "int32" } else { "float" }.into(),
                        confirmed_t_s: t_s,
                    });
                } else {
                    // An answer to an earlier read can still arrive: keep asking.
                    w.reported = Some(got);
                }
                Ok(Vec::new())
            }
        }
    }

    /// The first parameter not confirmed, as a failure (the flight ended before it was).
    pub fn unfinished(&self) -> Option<ParamFailure> {
        self.wanted
            .iter()
            .find(|w| w.stage != Stage::Done)
            .map(|w| w.failure("before the flight ended"))
    }

    /// Requests due now: first requests, retransmissions of unanswered ones. A parameter
    /// unanswered past the give-up time on both clocks fails.
    pub fn due(
        &mut self,
        target: (u8, u8),
        now: Instant,
        t_s: f64,
    ) -> Result<Vec<MavMessage>, ParamFailure> {
        let mut out = Vec::new();
        for w in &mut self.wanted {
            if w.stage == Stage::Done {
                continue;
            }
            let first = *w.first_at.get_or_insert((now, t_s));
            if now.duration_since(first.0) >= GIVE_UP_WALL && t_s - first.1 >= GIVE_UP.as_secs_f64()
            {
                return Err(w.failure(&format!("over {:.0} s", GIVE_UP.as_secs_f64())));
            }
            let due = match w.last_at {
                None => true,
                Some((at, at_t)) => {
                    now.duration_since(at) >= RETRY && t_s - at_t >= RETRY.as_secs_f64()
                }
            };
            if due {
                out.push(w.request(target, now, t_s));
            }
        }
        Ok(out)
    }
}

impl Wanted {
    fn request(&mut self, target: (u8, u8), now: Instant, t_s: f64) -> MavMessage {
        self.requests += 1;
        self.last_at = Some((now, t_s));
        let id = self.name.as_str().into();
        match self.stage {
            Stage::Read | Stage::Done => MavMessage::PARAM_REQUEST_READ(PARAM_REQUEST_READ_DATA {
                param_index: -1,
                target_system: target.0,
                target_component: target.1,
                param_id: id,
            }),
            Stage::Set { int } => MavMessage::PARAM_SET(PARAM_SET_DATA {
                param_value: encode(self.value, int),
                target_system: target.0,
                target_component: target.1,
                param_id: id,
                param_type: if int {
                    MavParamType::MAV_PARAM_TYPE_INT32
                } else {
                    MavParamType::MAV_PARAM_TYPE_REAL32
                },
            }),
        }
    }

    /// `when`: over how long, or by when, the autopilot was asked.
    fn failure(&self, when: &str) -> ParamFailure {
        let n = &self.name;
        let message = match (self.stage, self.reported) {
            (Stage::Set { .. }, Some(got)) => format!(
                "the autopilot refused parameter {n} = {}: after {} PARAM_SET it still reports {got}",
                self.value, self.requests
            ),
            (Stage::Set { .. }, None) => format!(
                "the autopilot did not confirm parameter {n} = {} (no PARAM_VALUE after {} PARAM_SET {when})",
                self.value, self.requests
            ),
            _ => format!(
                "unknown parameter {n}: the autopilot never reported it ({} PARAM_REQUEST_READ {when})",
                self.requests
            ),
        };
        ParamFailure {
            name: n.clone(),
            message,
        }
    }
}

/// Integer parameter types (PX4 uses INT32; the others are decoded the same way).
fn is_int(t: MavParamType) -> bool {
    !matches!(
        t,
        MavParamType::MAV_PARAM_TYPE_REAL32 | MavParamType::MAV_PARAM_TYPE_REAL64
    )
}

/// The float field of PARAM_SET/PARAM_VALUE: integers bytewise, floats as themselves.
fn encode(v: f64, int: bool) -> f32 {
    if int {
        f32::from_bits(v as i32 as u32)
    } else {
        v as f32
    }
}

fn decode(x: f32, int: bool) -> f64 {
    if int {
        f64::from(x.to_bits() as i32)
    } else {
        f64::from(x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeMap;

    fn value(name: &str, x: f32, t: MavParamType) -> PARAM_VALUE_DATA {
        PARAM_VALUE_DATA {
            param_value: x,
            param_count: 1,
            param_index: 0,
            param_id: name.into(),
            param_type: t,
        }
    }

    #[test]
    fn an_integer_parameter_is_read_then_set_bytewise_then_confirmed() {
        let p: BTreeMap<String, f64> = [("SYS_FAILURE_EN".to_string(), 1.0)].into();
        let mut s = ParamSetter::new(&p);
        let now = Instant::now();
        let first = s.due((2, 1), now, 1.0).unwrap();
        assert!(matches!(&first[..], [MavMessage::PARAM_REQUEST_READ(r)] if r.target_system == 2));
        // PX4 reports it as INT32 0: the set carries 1 bytewise with type INT32.
        let int = MavParamType::MAV_PARAM_TYPE_INT32;
        let set = s
            .on_value(
                &value("SYS_FAILURE_EN", f32::from_bits(0), int),
                (2, 1),
                now,
                1.01,
            )
            .unwrap();
        match &set[..] {
            [MavMessage::PARAM_SET(m)] => {
                assert_eq!(m.param_value.to_bits(), 1);
                assert_eq!(m.param_type, int);
            }
            other => panic!("{other:?}"),
        }
        assert!(!s.done());
        s.on_value(
            &value("SYS_FAILURE_EN", f32::from_bits(1), int),
            (2, 1),
            now,
            1.02,
        )
        .unwrap();
        assert!(s.done());
        assert_eq!(s.confirmed()[0].kind, "int32");
        assert_eq!(s.confirmed()[0].value, 1.0);
    }

    #[test]
    fn a_name_the_autopilot_never_reports_fails_after_both_clocks_pass() {
        let p: BTreeMap<String, f64> = [("NO_SUCH_PARAM".to_string(), 3.0)].into();
        let mut s = ParamSetter::new(&p);
        let t0 = Instant::now();
        assert_eq!(s.due((1, 1), t0, 0.0).unwrap().len(), 1);
        // Simulated time alone (a fast lockstep) is not enough to give up, nor wall time alone.
        assert!(s.due((1, 1), t0, 10.0).is_ok());
        assert!(s.due((1, 1), t0 + GIVE_UP, 1.0).is_ok());
        let later = t0 + GIVE_UP_WALL;
        let e = s.due((1, 1), later, 10.0).unwrap_err();
        assert_eq!(e.name, "NO_SUCH_PARAM");
        assert!(
            e.message.contains("unknown parameter NO_SUCH_PARAM"),
            "{}",
            e.message
        );
        // A flight that ends first leaves it unconfirmed: that is a failure too.
        let mut s = ParamSetter::new(&p);
        s.due((1, 1), t0, 0.0).unwrap();
        let e = s.unfinished().expect("unfinished");
        assert!(
            e.message.contains("before the flight ended"),
            "{}",
            e.message
        );
        assert!(ParamSetter::default().unfinished().is_none());
    }

    #[test]
    fn an_unanswered_request_is_retransmitted_only_after_both_clocks_pass_the_retry_time() {
        let p: BTreeMap<String, f64> = [("NO_SUCH_PARAM".to_string(), 3.0)].into();
        let mut s = ParamSetter::new(&p);
        let t0 = Instant::now();
        let mut sent = s.due((1, 1), t0, 0.0).unwrap().len();
        // A fast lockstep: 10 s simulated within the first 0.1 s of wall time.
        for k in 1..=100 {
            let wall = t0 + Duration::from_millis(k);
            sent += s.due((1, 1), wall, 0.1 * k as f64).unwrap().len();
        }
        assert_eq!(sent, 1, "simulated time alone must not retransmit");
        // A stalled simulation: wall time alone does not retransmit either.
        let mut s = ParamSetter::new(&p);
        s.due((1, 1), t0, 0.0).unwrap();
        assert!(s.due((1, 1), t0 + 4 * RETRY, 0.1).unwrap().is_empty());
        assert_eq!(s.due((1, 1), t0 + 4 * RETRY, 0.6).unwrap().len(), 1);
        // Until giving up, a request at most every RETRY of wall time.
        let mut s = ParamSetter::new(&p);
        let mut sent = 0;
        let mut k = 0u32;
        let failure = loop {
            let wall = t0 + Duration::from_millis(10 * u64::from(k));
            match s.due((1, 1), wall, 0.1 * f64::from(k)) {
                Ok(m) => sent += m.len(),
                Err(e) => break e,
            }
            k += 1;
        };
        let most = GIVE_UP_WALL.as_millis() / RETRY.as_millis() + 1;
        assert!(
            sent as u128 <= most,
            "{sent} requests, at most {most} expected"
        );
        assert!(
            failure
                .message
                .contains(&format!("({sent} PARAM_REQUEST_READ")),
            "{}",
            failure.message
        );
    }

    #[test]
    fn a_fractional_value_for_an_integer_parameter_is_refused() {
        let p: BTreeMap<String, f64> = [("COM_OBS_AVOID".to_string(), 0.5)].into();
        let mut s = ParamSetter::new(&p);
        let now = Instant::now();
        s.due((1, 1), now, 0.0).unwrap();
        let e = s
            .on_value(
                &value("COM_OBS_AVOID", 0.0, MavParamType::MAV_PARAM_TYPE_INT32),
                (1, 1),
                now,
                0.1,
            )
            .unwrap_err();
        assert!(e.message.contains("integer"), "{}", e.message);
    }

    #[test]
    fn a_float_parameter_that_keeps_another_value_is_reported_as_refused() {
        let p: BTreeMap<String, f64> = [("MPC_XY_VEL_MAX".to_string(), 7.5)].into();
        let mut s = ParamSetter::new(&p);
        let t0 = Instant::now();
        s.due((1, 1), t0, 0.0).unwrap();
        let real = MavParamType::MAV_PARAM_TYPE_REAL32;
        let set = s
            .on_value(&value("MPC_XY_VEL_MAX", 12.0, real), (1, 1), t0, 0.1)
            .unwrap();
        assert!(matches!(&set[..], [MavMessage::PARAM_SET(m)] if m.param_value == 7.5));
        s.on_value(&value("MPC_XY_VEL_MAX", 12.0, real), (1, 1), t0, 0.2)
            .unwrap();
        assert!(!s.done());
        let e = s.due((1, 1), t0 + GIVE_UP_WALL, 10.0).unwrap_err();
        assert!(
            e.message.contains("refused parameter MPC_XY_VEL_MAX = 7.5"),
            "{}",
            e.message
        );
        assert!(e.message.contains("still reports 12"), "{}", e.message);
    }
}
