//! The simulator side of PX4's HIL protocol: a driver loop that feeds a [`Plant`]'s sensors to
//! the autopilot and applies the autopilot's actuator outputs.
//!
//! Two pacings: **lockstep** (PX4 SITL) where simulated time advances only when the
//! autopilot has answered the last HIL_SENSOR, and **real time** (PX4 HITL on a board) where
//! the wall clock paces the loop and the lateness of every step is measured.

use super::connection::{PeerStatus, SimPort};
use super::link::LinkError;
use super::messages::{self, GeoOrigin, RigKind};
use crate::signals::ActuatorCommand;
use crate::sim::Plant;
use std::time::{Duration, Instant};

/// How simulated time is paced against the autopilot.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum Pacing {
    /// SITL: send HIL_SENSOR(t), wait for the reply, integrate, t += period.
    Lockstep,
    /// HITL: one period per period of wall-clock time; actuator outputs used as they arrive.
    RealTime,
}

impl Pacing {
    /// The rig kind, which decides how HIL_ACTUATOR_CONTROLS `flags` is read.
    pub fn rig_kind(self) -> RigKind {
        match self {
            Pacing::Lockstep => RigKind::Sitl,
            Pacing::RealTime => RigKind::Hitl,
        }
    }
}

/// Settings of the driver loop.
#[derive(Debug, Clone, Copy)]
pub struct DriverConfig {
    pub pacing: Pacing,
    /// HIL_SENSOR period, µs (4000 = 250 Hz).
    pub sensor_period_us: u64,
    /// HIL_GPS period, µs (100 000 = 10 Hz).
    pub gps_period_us: u64,
    /// The watchdog. Lockstep: longest the autopilot may stay silent (no reply to any
    /// HIL_SENSOR) once it has answered. Real time: longest gap between two
    /// HIL_ACTUATOR_CONTROLS. Past it the run fails with a time-out.
    pub reply_timeout: Duration,
    /// Lockstep: longest wait for the reply to one HIL_SENSOR before the step is taken with
    /// the previous outputs (counted in [`DriverStats::missed_replies`]).
    pub step_timeout: Duration,
    /// Lockstep pre-roll: until the autopilot's first HIL_ACTUATOR_CONTROLS, each step waits
    /// this long for a reply and then steps on with zero (disarmed) outputs, as PX4's own
    /// simulators do — PX4 needs several steps of advancing sensor time before it answers.
    pub preroll_wait: Duration,
    /// Lockstep: longest pre-roll (wall clock) before the autopilot counts as not answering.
    pub preroll_timeout: Duration,
    /// Longest wait for the autopilot's first HEARTBEAT.
    pub heartbeat_timeout: Duration,
    /// Sensor instance in HIL_SENSOR.id (0 also sets PX4's lockstep clock) and HIL_GPS.id.
    pub sensor_id: u8,
    pub gps_id: u8,
    pub motor_count: usize,
    /// Where the NED origin is, for HIL_STATE_QUATERNION.
    pub origin: GeoOrigin,
}

impl Default for DriverConfig {
    fn default() -> Self {
        DriverConfig {
            pacing: Pacing::Lockstep,
            sensor_period_us: 4000,
            gps_period_us: 100_000,
            reply_timeout: Duration::from_secs(2),
            step_timeout: Duration::from_millis(200),
            preroll_wait: Duration::from_millis(20),
            preroll_timeout: Duration::from_secs(30),
            heartbeat_timeout: Duration::from_secs(30),
            sensor_id: 0,
            gps_id: 0,
            motor_count: 4,
            origin: GeoOrigin::default(),
        }
    }
}

/// Lateness of real-time steps against their wall-clock schedule.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct JitterStats {
    pub samples: usize,
    pub p50_us: f64,
    pub p99_us: f64,
    pub max_us: f64,
    pub mean_us: f64,
    /// Steps that started more than one period late.
    pub overruns: u64,
}

impl JitterStats {
    /// Order statistics of `lateness_us` (nearest-rank percentiles).
    pub fn from_samples(lateness_us: &[f64], overruns: u64) -> Self {
        if lateness_us.is_empty() {
            return JitterStats {
                overruns,
                ..JitterStats::default()
            };
        }
        let mut v = lateness_us.to_vec();
        v.sort_by(f64::total_cmp);
        let rank = |p: f64| v[((p * v.len() as f64).ceil() as usize).clamp(1, v.len()) - 1];
        JitterStats {
            samples: v.len(),
            p50_us: rank(0.50),
            p99_us: rank(0.99),
            max_us: v[v.len() - 1],
            mean_us: v.iter().sum::<f64>() / v.len() as f64,
            overruns,
        }
    }
}

/// Counters of a run.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct DriverStats {
    pub steps: u64,
    pub physics_steps: u64,
    pub sensors_sent: u64,
    pub gps_sent: u64,
    pub states_sent: u64,
    /// HIL_ACTUATOR_CONTROLS applied.
    pub replies: u64,
    /// Replies older than the HIL_SENSOR they should answer (discarded).
    pub stale_replies: u64,
    /// Lockstep replies stamped later than the HIL_SENSOR they answer (accepted).
    pub ahead_replies: u64,
    /// Replies in which PX4 did not report lockstep (SITL only).
    pub non_lockstep_replies: u64,
    /// Lockstep steps taken before the autopilot's first reply (pre-roll).
    pub preroll_steps: u64,
    /// Lockstep steps taken with the previous outputs because no reply came in time.
    pub missed_replies: u64,
    /// Simulated time at the end, µs.
    pub sim_time_us: u64,
    /// Wall-clock time spent stepping, s.
    pub wall_s: f64,
    pub jitter: Option<JitterStats>,
}

/// Drives a [`Plant`] against an autopilot over a [`SimPort`].
pub struct HilDriver {
    port: SimPort,
    cfg: DriverConfig,
    next_gps_us: Option<u64>,
    next_state_us: Option<u64>,
    last_cmd: ActuatorCommand,
    stats: DriverStats,
    wall: Duration,
    rt: Option<RealTimeClock>,
    lateness_us: Vec<f64>,
    overruns: u64,
    /// Lockstep: when the first step was sent (pre-roll deadline).
    first_step_at: Option<Instant>,
    /// Lockstep: when the last reply (of any age) arrived; `None` before the first.
    last_reply_at: Option<Instant>,
}

struct RealTimeClock {
    start: Instant,
    next_step: u64,
    last_reply: Instant,
}

/// How long before a real-time deadline to stop sleeping and spin (sleep overshoots).
const SPIN_MARGIN: Duration = Duration::from_micros(150);

impl HilDriver {
    pub fn new(port: SimPort, cfg: DriverConfig) -> Self {
        HilDriver {
            port,
            last_cmd: ActuatorCommand::disarmed(cfg.motor_count),
            cfg,
            next_gps_us: None,
            next_state_us: None,
            stats: DriverStats::default(),
            wall: Duration::ZERO,
            rt: None,
            lateness_us: Vec::new(),
            overruns: 0,
            first_step_at: None,
            last_reply_at: None,
        }
    }

    pub fn config(&self) -> &DriverConfig {
        &self.cfg
    }

    /// Wait for the autopilot's first HEARTBEAT; call before the first step.
    pub fn wait_for_autopilot(&self) -> Result<PeerStatus, LinkError> {
        self.port.wait_for_autopilot(self.cfg.heartbeat_timeout)
    }

    /// The autopilot and link as last seen.
    pub fn peer(&self) -> PeerStatus {
        self.port.status()
    }

    /// The last actuator command applied.
    pub fn last_command(&self) -> ActuatorCommand {
        self.last_cmd
    }

    /// The port, e.g. to inject raw bytes in a test.
    pub fn port(&self) -> &SimPort {
        &self.port
    }

    /// Counters so far, with jitter statistics in real-time pacing.
    pub fn stats(&self) -> DriverStats {
        let mut s = self.stats;
        s.wall_s = self.wall.as_secs_f64();
        if self.cfg.pacing == Pacing::RealTime {
            s.jitter = Some(JitterStats::from_samples(&self.lateness_us, self.overruns));
        }
        s
    }

    /// One sensor period: send the sensors at the plant's time, obtain actuator outputs,
    /// integrate the period. Returns the command applied.
    pub fn step<P: Plant>(&mut self, plant: &mut P) -> Result<ActuatorCommand, LinkError> {
        let began = Instant::now();
        let result = match self.cfg.pacing {
            Pacing::Lockstep => self.step_lockstep(plant),
            Pacing::RealTime => self.step_real_time(plant),
        };
        self.wall += began.elapsed();
        result
    }

    /// Step until the plant's time has advanced by `duration_us` (or an error).
    pub fn run_for<P: Plant>(
        &mut self,
        plant: &mut P,
        duration_us: u64,
    ) -> Result<DriverStats, LinkError> {
        let end = plant.time_us().saturating_add(duration_us);
        while plant.time_us() < end {
            self.step(plant)?;
        }
        Ok(self.stats())
    }

    /// The autopilot's clock for the plant's present time, µs: one sensor period ahead of
    /// the plant, so the first HIL_SENSOR carries a nonzero time (PX4 starts its lockstep
    /// clock only from a nonzero sensor time).
    pub fn autopilot_time_us(&self, plant_time_us: u64) -> u64 {
        plant_time_us + self.cfg.sensor_period_us.max(1)
    }

    fn send_sensors<P: Plant>(&mut self, plant: &mut P) -> Result<u64, LinkError> {
        let mut frame = plant.sensors();
        let t = self.autopilot_time_us(plant.time_us());
        frame.time_us = t;
        self.port
            .send(&messages::hil_sensor(&frame, self.cfg.sensor_id))?;
        self.stats.sensors_sent += 1;
        if let Some(gps) = frame.gps
            && due(&mut self.next_gps_us, t, self.cfg.gps_period_us)
        {
            self.port
                .send(&messages::hil_gps(&gps, t, self.cfg.gps_id))?;
            self.stats.gps_sent += 1;
        }
        if let Some(interval) = self.port.status().hil_state_interval_us
            && due(&mut self.next_state_us, t, interval)
        {
            let truth = plant.truth();
            self.port
                .send(&messages::hil_state_quaternion(&truth, t, &self.cfg.origin))?;
            self.stats.states_sent += 1;
        }
        Ok(t)
    }

    fn apply<P: Plant>(&mut self, plant: &mut P) {
        let target = plant.time_us() + self.cfg.sensor_period_us;
        let dt_us = (plant.dt_s() * 1e6).max(1.0);
        // Guard against a plant whose clock does not advance.
        let max_steps = (self.cfg.sensor_period_us as f64 / dt_us).ceil() as u64 + 1;
        let mut n = 0;
        while plant.time_us() < target && n < max_steps {
            plant.step(&self.last_cmd);
            n += 1;
        }
        self.stats.physics_steps += n;
        self.stats.steps += 1;
        self.stats.sim_time_us = plant.time_us();
    }

    fn use_reply(&mut self, msg: &mavlink::dialects::common::HIL_ACTUATOR_CONTROLS_DATA) {
        let a = messages::decode_actuators(msg, self.cfg.motor_count, self.cfg.pacing.rig_kind());
        if a.lockstep == Some(false) {
            self.stats.non_lockstep_replies += 1;
        }
        self.last_cmd = a.command;
        self.stats.replies += 1;
    }

    fn step_lockstep<P: Plant>(&mut self, plant: &mut P) -> Result<ActuatorCommand, LinkError> {
        let now = Instant::now();
        let first_step_at = *self.first_step_at.get_or_insert(now);
        let t = self.send_sensors(plant)?;
        let alive = self.last_reply_at.is_some();
        let wait = if alive {
            self.cfg.step_timeout
        } else {
            self.cfg.preroll_wait
        };
        let deadline = Instant::now() + wait;
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            let reply = match self.port.recv_actuators(left) {
                Ok(r) => r,
                Err(LinkError::Timeout { waiting_for, .. }) => {
                    let now = Instant::now();
                    match self.last_reply_at {
                        None => {
                            self.stats.preroll_steps += 1;
                            if now.duration_since(first_step_at) > self.cfg.preroll_timeout {
                                return Err(LinkError::Timeout {
                                    waiting_for: "the autopilot's first HIL_ACTUATOR_CONTROLS",
                                    after: self.cfg.preroll_timeout,
                                });
                            }
                        }
                        Some(last) => {
                            self.stats.missed_replies += 1;
                            if now.duration_since(last) > self.cfg.reply_timeout {
                                return Err(LinkError::Timeout {
                                    waiting_for,
                                    after: self.cfg.reply_timeout,
                                });
                            }
                        }
                    }
                    break;
                }
                Err(e) => return Err(e),
            };
            self.last_reply_at = Some(reply.at);
            if reply.msg.time_usec < t {
                self.stats.stale_replies += 1;
                continue;
            }
            if reply.msg.time_usec > t {
                self.stats.ahead_replies += 1;
            }
            self.use_reply(&reply.msg);
            break;
        }
        self.apply(plant);
        Ok(self.last_cmd)
    }

    fn step_real_time<P: Plant>(&mut self, plant: &mut P) -> Result<ActuatorCommand, LinkError> {
        let period = Duration::from_micros(self.cfg.sensor_period_us);
        let now = Instant::now();
        let clock = self.rt.get_or_insert(RealTimeClock {
            start: now,
            next_step: 0,
            last_reply: now,
        });
        let scheduled = clock.start + period * clock.next_step as u32;
        clock.next_step += 1;
        wait_until(scheduled);
        let late = Instant::now().saturating_duration_since(scheduled);
        self.lateness_us.push(late.as_secs_f64() * 1e6);
        if late > period {
            self.overruns += 1;
        }
        self.send_sensors(plant)?;
        let mut got = false;
        while let Some(reply) = self.port.try_recv_actuators()? {
            self.use_reply(&reply.msg);
            got = true;
        }
        if let Some(clock) = self.rt.as_mut() {
            let now = Instant::now();
            if got {
                clock.last_reply = now;
            } else if now.duration_since(clock.last_reply) > self.cfg.reply_timeout {
                return Err(LinkError::Timeout {
                    waiting_for: "HIL_ACTUATOR_CONTROLS",
                    after: self.cfg.reply_timeout,
                });
            }
        }
        self.apply(plant);
        Ok(self.last_cmd)
    }
}

/// Whether a message sent every `interval_us` is due at `t_us`; keeps the average rate
/// exact when the interval is not a multiple of the sensor period (no bursts to catch up).
fn due(next_us: &mut Option<u64>, t_us: u64, interval_us: u64) -> bool {
    match *next_us {
        Some(next) if t_us < next => false,
        Some(next) => {
            let after = next.saturating_add(interval_us);
            *next_us = Some(if after <= t_us {
                t_us + interval_us
            } else {
                after
            });
            true
        }
        None => {
            *next_us = Some(t_us.saturating_add(interval_us));
            true
        }
    }
}

/// Sleep until shortly before `deadline`, then spin until it passes (sleep alone overshoots
/// by tens of microseconds; yielding instead of spinning can lose the CPU for a whole time
/// slice on a loaded machine).
fn wait_until(deadline: Instant) {
    loop {
        let now = Instant::now();
        if now >= deadline {
            return;
        }
        let left = deadline - now;
        if left > SPIN_MARGIN {
            std::thread::sleep(left - SPIN_MARGIN);
        } else {
            std::hint::spin_loop();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn jitter_percentiles_use_nearest_rank() {
        let samples: Vec<f64> = (1..=100).map(f64::from).collect();
        let j = JitterStats::from_samples(&samples, 2);
        assert_eq!(j.samples, 100);
        assert_eq!(j.p50_us, 50.0);
        assert_eq!(j.p99_us, 99.0);
        assert_eq!(j.max_us, 100.0);
        assert_eq!(j.mean_us, 50.5);
        assert_eq!(j.overruns, 2);
    }

    #[test]
    fn a_5_ms_interval_at_4_ms_steps_averages_200_hz() {
        let mut next = None;
        let sent = (0..250u64)
            .filter(|k| due(&mut next, k * 4000, 5000))
            .count();
        assert_eq!(sent, 200);
    }

    #[test]
    fn a_100_ms_interval_at_4_ms_steps_fires_every_25th_step() {
        let mut next = None;
        let at: Vec<u64> = (0..100u64)
            .map(|k| k * 4000)
            .filter(|&t| due(&mut next, t, 100_000))
            .collect();
        assert_eq!(at, vec![0, 100_000, 200_000, 300_000]);
    }

    #[test]
    fn jitter_of_no_samples_is_empty() {
        assert_eq!(JitterStats::from_samples(&[], 0).samples, 0);
    }
}
