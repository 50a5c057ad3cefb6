//! Flight traces: fixed-rate rows and timestamped events, streamed to [`TraceSink`]s.
//!
//! A flight never keeps its trace: each row/event is handed to the sinks as it is produced
//! (CSV file, in-memory buffer for tests, the outcome accumulator), so memory stays flat
//! however many cases a campaign flies. Rows are `Copy` and fixed-size.

use crate::signals::MAX_MOTORS;
use std::io::{self, Write};

/// One trace row (SI units, NED world / FRD body, angles in rad).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TraceRow {
    pub t_s: f64,
    pub pos_ned_m: [f64; 3],
    pub vel_ned_mps: [f64; 3],
    /// Roll, pitch, yaw (rad).
    pub euler_rad: [f64; 3],
    pub rates_radps: [f64; 3],
    pub est_pos_ned_m: [f64; 3],
    pub est_vel_ned_mps: [f64; 3],
    pub est_euler_rad: [f64; 3],
    /// Position setpoint (NaN where the mode has none).
    pub sp_pos_ned_m: [f64; 3],
    pub motor_cmd: [f64; MAX_MOTORS],
    pub rotor_speed_radps: [f64; MAX_MOTORS],
    pub motor_count: usize,
    pub battery_v: f64,
    pub battery_soc: f64,
    pub mass_kg: f64,
    /// The vehicle touches the ground (the simulator's contact model).
    pub on_ground: bool,
    /// Bit i set = fault slot i active.
    pub fault_mask: u32,
    /// [`crate::autopilot::ApMode::code`].
    pub mode: u8,
    /// [`crate::autopilot::Failsafe::code`], 0 = none.
    pub failsafe: u8,
    /// The latest accelerometer (m/s²), gyroscope (rad/s) and magnetometer (gauss) samples
    /// given to the autopilot, body FRD, faults included (NaN where the plant has none).
    pub sensor_accel_mps2: [f64; 3],
    pub sensor_gyro_radps: [f64; 3],
    pub sensor_mag_gauss: [f64; 3],
}

/// One row of the per-case assessment's input (the profust indicator series,
/// `crate::flight::outcome::ProfustSeries`), as the outcome records it: true NED velocity
/// (m/s), position (m), body rates FRD (rad/s), and the deviations from the mission's
/// commanded path and motion. Rows come at the outcome's recording rate from the first tick
/// after the arm until the fall (or the end), so a log that keeps them can be assessed on
/// exactly the samples the flight was assessed on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AssessmentRow {
    pub t_s: f64,
    pub vel_ned_mps: [f64; 3],
    pub pos_ned_m: [f64; 3],
    pub rates_radps: [f64; 3],
    pub pos_dev_m: [f64; 3],
    pub vel_dev_mps: [f64; 3],
}

/// Something that happened during a flight.
#[derive(Debug, Clone, PartialEq)]
pub enum EventKind {
    Armed,
    Takeoff,
    /// A sequence step started (index into the case's sequence).
    StepStarted {
        index: usize,
        step: &'static str,
    },
    /// The autopilot refused a command.
    CommandRejected {
        command: &'static str,
        reason: String,
    },
    FaultInjected {
        slot: usize,
        kind: &'static str,
    },
    FaultCleared {
        slot: usize,
    },
    /// The autopilot's estimator flagged a sensor.
    FaultDetected {
        sensor: &'static str,
        reason: &'static str,
    },
    Failsafe {
        kind: &'static str,
    },
    Landed,
    GroundImpact {
        speed_mps: f64,
    },
    FallDetected {
        rule: &'static str,
    },
    Disarmed,
    /// A STATUSTEXT line of the autopilot, in its own words (severity as MAV_SEVERITY name).
    AutopilotMessage {
        severity: &'static str,
        text: String,
    },
    /// The autopilot's flight mode changed (its own name for it, e.g. PX4's `AUTO.LAND`).
    ModeChanged {
        mode: String,
    },
    /// The autopilot reported a failsafe, in its words.
    AutopilotFailsafe {
        text: String,
    },
    /// The autopilot reported detecting a failure of `sensor` (gyro, accel, mag, baro, gps,
    /// motor, battery, attitude, or autopilot when it names none), in its words.
    AutopilotDetected {
        sensor: &'static str,
        text: String,
    },
    /// The autopilot answered a fault injection in it (MAV_CMD_INJECT_FAILURE): `what` the
    /// command asked, `result` its acknowledgement (accepted, denied, unsupported, … or
    /// `no acknowledgement`).
    AutopilotInjection {
        slot: usize,
        what: String,
        result: String,
    },
    SequenceEnd,
    /// The flight stopped: `reason` = sequence_end, max_time, at_rest_after_crash.
    FlightEnd {
        reason: &'static str,
    },
}

impl EventKind {
    pub fn name(&self) -> &'static str {
        match self {
            EventKind::Armed => "armed",
            EventKind::Takeoff => "takeoff",
            EventKind::StepStarted { .. } => "step_started",
            EventKind::CommandRejected { .. } => "command_rejected",
            EventKind::FaultInjected { .. } => "fault_injected",
            EventKind::FaultCleared { .. } => "fault_cleared",
            EventKind::FaultDetected { .. } => "fault_detected",
            EventKind::Failsafe { .. } => "failsafe",
            EventKind::Landed => "landed",
            EventKind::GroundImpact { .. } => "ground_impact",
            EventKind::FallDetected { .. } => "fall_detected",
            EventKind::Disarmed => "disarmed",
            EventKind::AutopilotMessage { .. } => "autopilot_message",
            EventKind::ModeChanged { .. } => "mode_changed",
            EventKind::AutopilotFailsafe { .. } => "autopilot_failsafe",
            EventKind::AutopilotDetected { .. } => "autopilot_detected",
            EventKind::AutopilotInjection { .. } => "autopilot_injection",
            EventKind::SequenceEnd => "sequence_end",
            EventKind::FlightEnd { .. } => "flight_end",
        }
    }

    /// The event's details as `key=value` text (empty if none).
    pub fn detail(&self) -> String {
        match self {
            EventKind::StepStarted { index, step } => format!("index={index} step={step}"),
            EventKind::CommandRejected { command, reason } => {
                format!("command={command} reason={reason}")
            }
            EventKind::FaultInjected { slot, kind } => format!("slot={slot} kind={kind}"),
            EventKind::FaultCleared { slot } => format!("slot={slot}"),
            EventKind::FaultDetected { sensor, reason } => {
                format!("sensor={sensor} reason={reason}")
            }
            EventKind::Failsafe { kind } => format!("kind={kind}"),
            EventKind::GroundImpact { speed_mps } => format!("speed_mps={speed_mps:.3}"),
            EventKind::FallDetected { rule } => format!("rule={rule}"),
            EventKind::FlightEnd { reason } => format!("reason={reason}"),
            EventKind::AutopilotMessage { severity, text } => {
                format!("severity={severity} text={text}")
            }
            EventKind::ModeChanged { mode } => format!("mode={mode}"),
            EventKind::AutopilotFailsafe { text } => format!("text={text}"),
            EventKind::AutopilotDetected { sensor, text } => {
                format!("sensor={sensor} text={text}")
            }
            EventKind::AutopilotInjection { slot, what, result } => {
                format!("slot={slot} {what} result={result}")
            }
            _ => String::new(),
        }
    }
}

/// A timestamped event.
#[derive(Debug, Clone, PartialEq)]
pub struct TraceEvent {
    pub t_s: f64,
    pub kind: EventKind,
}

/// Receives a flight's trace as it is produced.
pub trait TraceSink {
    fn row(&mut self, row: &TraceRow);
    fn event(&mut self, ev: &TraceEvent);
    /// A row of the assessment's input, as the outcome recorded it (most sinks ignore it).
    fn assessment_row(&mut self, _row: &AssessmentRow) {}
    /// Called once at the end of the flight.
    fn finish(&mut self) -> io::Result<()> {
        Ok(())
    }
}

/// Discards everything.
#[derive(Debug, Default)]
pub struct NullSink;

impl TraceSink for NullSink {
    fn row(&mut self, _: &TraceRow) {}
    fn event(&mut self, _: &TraceEvent) {}
}

/// Keeps the trace in memory (tests, small tools).
#[derive(Debug, Default, Clone)]
pub struct MemorySink {
    pub rows: Vec<TraceRow>,
    pub events: Vec<TraceEvent>,
}

impl TraceSink for MemorySink {
    fn row(&mut self, row: &TraceRow) {
        self.rows.push(*row);
    }
    fn event(&mut self, ev: &TraceEvent) {
        self.events.push(ev.clone());
    }
}

/// Fans one trace out to several sinks.
pub struct Tee<'a> {
    pub sinks: Vec<&'a mut dyn TraceSink>,
}

impl TraceSink for Tee<'_> {
    fn row(&mut self, row: &TraceRow) {
        for s in self.sinks.iter_mut() {
            s.row(row);
        }
    }
    fn event(&mut self, ev: &TraceEvent) {
        for s in self.sinks.iter_mut() {
            s.event(ev);
        }
    }
    fn assessment_row(&mut self, row: &AssessmentRow) {
        for s in self.sinks.iter_mut() {
            s.assessment_row(row);
        }
    }
    fn finish(&mut self) -> io::Result<()> {
        for s in self.sinks.iter_mut() {
            s.finish()?;
        }
        Ok(())
    }
}

/// Writes rows as CSV (one header line, then one line per row). Events go to a second
/// writer, if given, as `t_s,event,detail`. Numbers are printed with fixed precision so the
/// bytes depend only on the values.
pub struct CsvSink<W: Write> {
    out: W,
    events: Option<Box<dyn Write>>,
    motors: usize,
    header_done: bool,
    error: Option<io::Error>,
}

impl<W: Write> CsvSink<W> {
    /// Rows to `out`, with `motors` motor columns.
    pub fn new(out: W, motors: usize) -> Self {
        CsvSink {
            out,
            events: None,
            motors: motors.min(MAX_MOTORS),
            header_done: false,
            error: None,
        }
    }

    /// Also write events, to `events`.
    pub fn with_events(mut self, events: Box<dyn Write>) -> Self {
        self.events = Some(events);
        self
    }

    fn header(&self) -> String {
        let mut h = String::from(
            "t_s,x_m,y_m,z_m,vx_mps,vy_mps,vz_mps,roll_rad,pitch_rad,yaw_rad,p_radps,q_radps,r_radps,\
est_x_m,est_y_m,est_z_m,est_vx_mps,est_vy_mps,est_vz_mps,est_roll_rad,est_pitch_rad,est_yaw_rad,\
sp_x_m,sp_y_m,sp_z_m",
        );
        for i in 1..=self.motors {
            h.push_str(&format!(",u{i}"));
        }
        for i in 1..=self.motors {
            h.push_str(&format!(",w{i}_radps"));
        }
        h.push_str(
            ",battery_v,battery_soc,mass_kg,fault_mask,mode,failsafe,\
acc_x_mps2,acc_y_mps2,acc_z_mps2,gyro_x_radps,gyro_y_radps,gyro_z_radps,\
mag_x_gauss,mag_y_gauss,mag_z_gauss\n",
        );
        h
    }

    fn write_row(&mut self, r: &TraceRow) -> io::Result<()> {
        if !self.header_done {
            let h = self.header();
            self.out.write_all(h.as_bytes())?;
            self.header_done = true;
        }
        let mut line = format!("{:.4}", r.t_s);
        let groups: [&[f64]; 8] = [
            &r.pos_ned_m,
            &r.vel_ned_mps,
            &r.euler_rad,
            &r.rates_radps,
            &r.est_pos_ned_m,
            &r.est_vel_ned_mps,
            &r.est_euler_rad,
            &r.sp_pos_ned_m,
        ];
        for g in groups {
            for v in g {
                line.push_str(&format!(",{v:.5}"));
            }
        }
        for v in &r.motor_cmd[..self.motors] {
            line.push_str(&format!(",{v:.5}"));
        }
        for v in &r.rotor_speed_radps[..self.motors] {
            line.push_str(&format!(",{v:.3}"));
        }
        line.push_str(&format!(
            ",{:.4},{:.5},{:.5},{},{},{}",
            r.battery_v, r.battery_soc, r.mass_kg, r.fault_mask, r.mode, r.failsafe
        ));
        for v in r.sensor_accel_mps2.iter().chain(&r.sensor_gyro_radps) {
            line.push_str(&format!(",{v:.5}"));
        }
        for v in &r.sensor_mag_gauss {
            line.push_str(&format!(",{v:.6}"));
        }
        line.push('\n');
        self.out.write_all(line.as_bytes())
    }
}

impl<W: Write> TraceSink for CsvSink<W> {
    fn row(&mut self, row: &TraceRow) {
        if self.error.is_none()
            && let Err(e) = self.write_row(row)
        {
            self.error = Some(e);
        }
    }

    fn event(&mut self, ev: &TraceEvent) {
        if self.error.is_some() {
            return;
        }
        if let Some(w) = self.events.as_mut() {
            let line = format!("{:.4},{},{}\n", ev.t_s, ev.kind.name(), ev.kind.detail());
            if let Err(e) = w.write_all(line.as_bytes()) {
                self.error = Some(e);
            }
        }
    }

    fn finish(&mut self) -> io::Result<()> {
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        self.out.flush()?;
        if let Some(w) = self.events.as_mut() {
            w.flush()?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(t: f64) -> TraceRow {
        TraceRow {
            t_s: t,
            pos_ned_m: [1.0, 2.0, -3.0],
            vel_ned_mps: [0.0; 3],
            euler_rad: [0.0; 3],
            rates_radps: [0.0; 3],
            est_pos_ned_m: [0.0; 3],
            est_vel_ned_mps: [0.0; 3],
            est_euler_rad: [0.0; 3],
            sp_pos_ned_m: [f64::NAN; 3],
            motor_cmd: [0.5; MAX_MOTORS],
            rotor_speed_radps: [400.0; MAX_MOTORS],
            motor_count: 4,
            battery_v: 16.8,
            battery_soc: 1.0,
            mass_kg: 1.5,
            on_ground: false,
            fault_mask: 1,
            mode: 3,
            failsafe: 0,
            sensor_accel_mps2: [0.0, 0.0, -9.8],
            sensor_gyro_radps: [0.0; 3],
            sensor_mag_gauss: [f64::NAN; 3],
        }
    }

    #[test]
    fn csv_rows_have_as_many_fields_as_the_header() {
        let mut buf = Vec::new();
        {
            let mut s = CsvSink::new(&mut buf, 4);
            s.row(&row(0.0));
            s.row(&row(0.01));
            s.finish().unwrap();
        }
        let text = String::from_utf8(buf).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 3);
        let n = lines[0].split(',').count();
        assert!(lines.iter().all(|l| l.split(',').count() == n));
        assert!(lines[1].starts_with("0.0000,1.00000,2.00000,-3.00000"));
    }

    #[test]
    fn events_are_written_with_their_details() {
        let buf: Vec<u8> = Vec::new();
        let mut s = CsvSink::new(buf, 4).with_events(Box::new(io::sink()));
        s.event(&TraceEvent {
            t_s: 1.0,
            kind: EventKind::FaultInjected {
                slot: 0,
                kind: "motor_efficiency",
            },
        });
        assert!(s.finish().is_ok());
        assert_eq!(
            EventKind::FaultInjected {
                slot: 0,
                kind: "motor_efficiency"
            }
            .detail(),
            "slot=0 kind=motor_efficiency"
        );
    }
}
