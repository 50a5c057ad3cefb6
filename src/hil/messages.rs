//! Translation between rflysat's loop signals and PX4's HIL messages, with the units PX4
//! expects (see `shared/spec/hil-protocol.md`): HIL_SENSOR, HIL_GPS and HIL_STATE_QUATERNION
//! out, HIL_ACTUATOR_CONTROLS in.

use crate::basics::math;
use crate::signals::{ActuatorCommand, GpsSample, MAX_MOTORS, SensorFrame, TruthState};
use mavlink::dialects::common::{
    HIL_ACTUATOR_CONTROLS_DATA, HIL_GPS_DATA, HIL_SENSOR_DATA, HIL_STATE_QUATERNION_DATA,
    HilSensorUpdatedFlags, MavMessage,
};

/// PX4 main and sub modes (`px4_custom_mode.h`): HEARTBEAT.custom_mode carries the main mode in
/// bits 16–23 and the AUTO sub-mode in bits 24–31.
pub const PX4_MAIN_POSCTL: u8 = 3;
pub const PX4_MAIN_AUTO: u8 = 4;
pub const PX4_MAIN_OFFBOARD: u8 = 6;
pub const PX4_SUB_TAKEOFF: u8 = 2;
pub const PX4_SUB_LOITER: u8 = 3;
pub const PX4_SUB_RTL: u8 = 5;
pub const PX4_SUB_LAND: u8 = 6;

/// PX4's name of a HEARTBEAT custom mode (`px4_custom_mode.h`), e.g. `AUTO.LAND`.
pub fn px4_mode_name(custom_mode: u32) -> String {
    let main = ((custom_mode >> 16) & 0xFF) as u8;
    let sub = ((custom_mode >> 24) & 0xFF) as u8;
    let main_name = match main {
        1 => "MANUAL",
        2 => "ALTCTL",
        3 => "POSCTL",
        4 => "AUTO",
        5 => "ACRO",
        6 => "OFFBOARD",
        7 => "STABILIZED",
        8 => "RATTITUDE",
        9 => "SIMPLE",
        10 => "TERMINATION",
        _ => return format!("main mode {main}"),
    };
    if main != PX4_MAIN_AUTO {
        return main_name.to_string();
    }
    let sub_name = match sub {
        1 => "READY",
        2 => "TAKEOFF",
        3 => "LOITER",
        4 => "MISSION",
        5 => "RTL",
        6 => "LAND",
        8 => "FOLLOW_TARGET",
        9 => "PRECLAND",
        10 => "VTOL_TAKEOFF",
        _ => return format!("AUTO.{sub}"),
    };
    format!("AUTO.{sub_name}")
}

/// Text of a fixed-size MAVLink char array (NUL-terminated or full).
pub fn char_text(bytes: &[u8]) -> String {
    let end = bytes.iter().position(|&b| b == 0).unwrap_or(bytes.len());
    String::from_utf8_lossy(&bytes[..end]).trim().to_string()
}

/// One STATUSTEXT line, whole: the autopilot's severity, its text and the simulated time its
/// first chunk arrived, s.
#[derive(Debug, Clone, PartialEq)]
pub struct StatusLine {
    pub severity: mavlink::dialects::common::MavSeverity,
    pub text: String,
    pub t_s: f64,
}

/// Joins STATUSTEXT chunks into lines. A line longer than the message's 50 bytes comes as
/// chunks with one `id` and `chunk_seq` 0, 1, …, every chunk but the last full; the last one
/// is NUL-padded, or absent when the line is a whole number of chunks long (PX4 sends nothing
/// after it). So a full chunk waits for its successor: the line is complete at the first
/// chunk with a NUL, at any message that does not continue it, or once it has waited
/// [`StatusTextJoiner::MAX_WAIT_S`] (PX4 sends a line's chunks back to back).
#[derive(Debug, Default)]
pub struct StatusTextJoiner {
    partial: Option<Partial>,
}

/// The line being joined: its id, the next chunk number it expects, its bytes so far.
#[derive(Debug)]
struct Partial {
    id: u16,
    next: u8,
    severity: mavlink::dialects::common::MavSeverity,
    t_s: f64,
    bytes: Vec<u8>,
}

impl Partial {
    /// The line, without surrounding blanks; `None` when nothing is left.
    fn line(self) -> Option<StatusLine> {
        let text = String::from_utf8_lossy(&self.bytes).trim().to_string();
        (!text.is_empty()).then_some(StatusLine {
            severity: self.severity,
            text,
            t_s: self.t_s,
        })
    }
}

impl StatusTextJoiner {
    /// Simulated time a line ending in a full chunk waits for another chunk, s.
    pub const MAX_WAIT_S: f64 = 0.2;

    /// Take one STATUSTEXT received at simulated time `t_s`; returns the lines it completes
    /// (none, one, or two when it ends a waiting line and is a line of its own).
    pub fn push(
        &mut self,
        st: &mavlink::dialects::common::STATUSTEXT_DATA,
        t_s: f64,
    ) -> Vec<StatusLine> {
        let bytes: &[u8] = &st.text[..];
        let end = bytes.iter().position(|&b| b == 0);
        let chunk = &bytes[..end.unwrap_or(bytes.len())];
        let last = end.is_some();
        let mut done = Vec::new();
        if let Some(p) = &mut self.partial
            && p.id == st.id
            && p.next == st.chunk_seq
        {
            p.bytes.extend_from_slice(chunk);
            p.next = p.next.wrapping_add(1);
            if last {
                done.extend(self.take());
            }
            return done;
        }
        done.extend(self.take());
        let p = Partial {
            id: st.id,
            next: 1,
            severity: st.severity,
            t_s,
            bytes: chunk.to_vec(),
        };
        if last || st.chunk_seq != 0 {
            // Complete, or a continuation whose start never came: as it stands.
            done.extend(p.line());
        } else {
            self.partial = Some(p);
        }
        done
    }

    /// The waiting line, if it has waited [`Self::MAX_WAIT_S`] at simulated time `t_s`.
    pub fn stale(&mut self, t_s: f64) -> Option<StatusLine> {
        match &self.partial {
            Some(p) if t_s - p.t_s >= Self::MAX_WAIT_S => self.take(),
            _ => None,
        }
    }

    /// The waiting line as it stands (end of the flight).
    pub fn take(&mut self) -> Option<StatusLine> {
        self.partial.take().and_then(Partial::line)
    }
}

/// AUTOPILOT_VERSION's `flight_sw_version` as text: `major.minor.patch` and the release type
/// (`-dev`, `-alpha`, `-beta`, `-rc`; nothing for an official release).
pub fn firmware_version_text(v: u32) -> String {
    let kind = match v & 0xFF {
        0 => "-dev",
        64 => "-alpha",
        128 => "-beta",
        192 => "-rc",
        _ => "",
    };
    format!("{}.{}.{}{kind}", v >> 24, (v >> 16) & 0xFF, (v >> 8) & 0xFF)
}

/// AUTOPILOT_VERSION's `flight_custom_version` as the git hash prefix it carries (PX4 copies
/// up to the first 8 bytes of its hash as a little-endian integer, zero-padded: the padding
/// is dropped); `None` when all zero.
pub fn firmware_git_hash(custom: &[u8]) -> Option<String> {
    let hex: String = custom.iter().rev().map(|b| format!("{b:02x}")).collect();
    let mut h = hex.as_str();
    while let Some(rest) = h.strip_suffix("00") {
        h = rest;
    }
    (!h.is_empty()).then(|| h.to_string())
}

/// `fields_updated` groups of HIL_SENSOR: PX4 uses a group only when all its bits are set.
pub const FIELDS_ACCEL: u32 = 0x7;
pub const FIELDS_GYRO: u32 = 0x38;
pub const FIELDS_MAG: u32 = 0x1C0;
/// abs_pressure + pressure_alt + temperature.
pub const FIELDS_BARO: u32 = 0x1A00;
pub const FIELDS_DIFF_PRESSURE: u32 = 0x400;

/// HIL_GPS `cog` value meaning "course unknown".
pub const COG_UNKNOWN: u16 = u16::MAX;
/// Below this ground speed the course over ground is reported as unknown.
pub const COG_MIN_SPEED_MPS: f64 = 0.1;
/// HIL_ACTUATOR_CONTROLS `mode` bit: MAV_MODE_FLAG_SAFETY_ARMED.
pub const MODE_SAFETY_ARMED: u8 = 128;
/// HIL_ACTUATOR_CONTROLS `flags` bit 0 in SITL: PX4 runs lockstep.
pub const FLAG_LOCKSTEP: u64 = 1;

const PA_PER_HPA: f64 = 100.0;
const STANDARD_GRAVITY_MPS2: f64 = 9.80665;
const EARTH_RADIUS_M: f64 = 6_378_137.0;

/// Where the simulated world's NED origin (take-off point) is on the globe.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GeoOrigin {
    pub lat_deg: f64,
    pub lon_deg: f64,
    pub alt_msl_m: f64,
}

impl Default for GeoOrigin {
    /// PX4's default SITL home (Zurich).
    fn default() -> Self {
        GeoOrigin {
            lat_deg: 47.397742,
            lon_deg: 8.545594,
            alt_msl_m: 488.0,
        }
    }
}

impl GeoOrigin {
    /// Latitude and longitude (deg) of a point `north_m`/`east_m` from the origin
    /// (flat-earth approximation, adequate over a flight's few kilometres).
    pub fn offset(&self, north_m: f64, east_m: f64) -> (f64, f64) {
        let lat = self.lat_deg + (north_m / EARTH_RADIUS_M).to_degrees();
        let lon = self.lon_deg
            + (east_m / (EARTH_RADIUS_M * math::cos(self.lat_deg.to_radians()))).to_degrees();
        (lat, lon)
    }
}

/// `fields_updated` for the samples present in `frame`.
pub fn fields_updated(frame: &SensorFrame) -> u32 {
    let mut f = 0;
    if frame.imu.is_some() {
        f |= FIELDS_ACCEL | FIELDS_GYRO;
    }
    if frame.mag.is_some() {
        f |= FIELDS_MAG;
    }
    if frame.baro.is_some() {
        f |= FIELDS_BARO;
    }
    if frame.diff_pressure_pa.is_some() {
        f |= FIELDS_DIFF_PRESSURE;
    }
    f
}

/// HIL_SENSOR for `frame`, stamped with the frame's simulated time, sensor instance `id`.
pub fn hil_sensor(frame: &SensorFrame, id: u8) -> MavMessage {
    let mut m = HIL_SENSOR_DATA {
        time_usec: frame.time_us,
        fields_updated: HilSensorUpdatedFlags::from_bits_retain(fields_updated(frame)),
        id,
        ..HIL_SENSOR_DATA::default()
    };
    if let Some(imu) = frame.imu {
        m.xacc = imu.accel_mps2.x as f32;
        m.yacc = imu.accel_mps2.y as f32;
        m.zacc = imu.accel_mps2.z as f32;
        m.xgyro = imu.gyro_radps.x as f32;
        m.ygyro = imu.gyro_radps.y as f32;
        m.zgyro = imu.gyro_radps.z as f32;
    }
    if let Some(mag) = frame.mag {
        m.xmag = mag.field_gauss.x as f32;
        m.ymag = mag.field_gauss.y as f32;
        m.zmag = mag.field_gauss.z as f32;
    }
    if let Some(baro) = frame.baro {
        m.abs_pressure = (baro.pressure_pa / PA_PER_HPA) as f32;
        m.pressure_alt = baro.pressure_alt_m as f32;
        m.temperature = baro.temperature_c as f32;
    }
    if let Some(dp) = frame.diff_pressure_pa {
        m.diff_pressure = (dp / PA_PER_HPA) as f32;
    }
    MavMessage::HIL_SENSOR(m)
}

fn round_i32(x: f64) -> i32 {
    x.round().clamp(i32::MIN as f64, i32::MAX as f64) as i32
}

fn round_i16(x: f64) -> i16 {
    x.round().clamp(i16::MIN as f64, i16::MAX as f64) as i16
}

/// A non-negative quantity as u16, saturating below the "unknown" value 65535.
fn round_u16(x: f64) -> u16 {
    if x.is_finite() {
        x.round().clamp(0.0, f64::from(u16::MAX - 1)) as u16
    } else {
        u16::MAX
    }
}

/// Course over ground, centidegrees in [0, 36000), or [`COG_UNKNOWN`] when nearly still.
pub fn course_cdeg(vn_mps: f64, ve_mps: f64) -> u16 {
    if math::hypot(vn_mps, ve_mps) < COG_MIN_SPEED_MPS {
        return COG_UNKNOWN;
    }
    let deg = math::atan2(ve_mps, vn_mps).to_degrees().rem_euclid(360.0);
    ((deg * 100.0).round() as u16) % 36000
}

/// HIL_GPS for `gps` stamped `time_us`, receiver instance `id`.
pub fn hil_gps(gps: &GpsSample, time_us: u64, id: u8) -> MavMessage {
    let v = gps.vel_ned_mps;
    MavMessage::HIL_GPS(HIL_GPS_DATA {
        time_usec: time_us,
        lat: round_i32(gps.lat_deg * 1e7),
        lon: round_i32(gps.lon_deg * 1e7),
        alt: round_i32(gps.alt_msl_m * 1000.0),
        eph: round_u16(gps.eph_m * 100.0),
        epv: round_u16(gps.epv_m * 100.0),
        vel: round_u16(math::hypot(v.x, v.y) * 100.0),
        vn: round_i16(v.x * 100.0),
        ve: round_i16(v.y * 100.0),
        vd: round_i16(v.z * 100.0),
        cog: course_cdeg(v.x, v.y),
        fix_type: gps.fix_type,
        satellites_visible: gps.satellites,
        id,
        yaw: 0, // 0 = no heading from this receiver
    })
}

/// HIL_STATE_QUATERNION (ground truth) for `truth`, placed on the globe by `origin`.
pub fn hil_state_quaternion(truth: &TruthState, time_us: u64, origin: &GeoOrigin) -> MavMessage {
    let q = truth.att.quaternion();
    let (lat, lon) = origin.offset(truth.pos_ned_m.x, truth.pos_ned_m.y);
    let airspeed_cmps = round_u16((truth.vel_ned_mps - truth.wind_ned_mps).norm() * 100.0);
    let acc_mg = truth.specific_force_mps2 * (1000.0 / STANDARD_GRAVITY_MPS2);
    MavMessage::HIL_STATE_QUATERNION(HIL_STATE_QUATERNION_DATA {
        time_usec: time_us,
        attitude_quaternion: [q.w as f32, q.i as f32, q.j as f32, q.k as f32],
        rollspeed: truth.rates_radps.x as f32,
        pitchspeed: truth.rates_radps.y as f32,
        yawspeed: truth.rates_radps.z as f32,
        lat: round_i32(lat * 1e7),
        lon: round_i32(lon * 1e7),
        alt: round_i32((origin.alt_msl_m + truth.alt_m()) * 1000.0),
        vx: round_i16(truth.vel_ned_mps.x * 100.0),
        vy: round_i16(truth.vel_ned_mps.y * 100.0),
        vz: round_i16(truth.vel_ned_mps.z * 100.0),
        ind_airspeed: airspeed_cmps,
        true_airspeed: airspeed_cmps,
        xacc: round_i16(acc_mg.x),
        yacc: round_i16(acc_mg.y),
        zacc: round_i16(acc_mg.z),
    })
}

/// Which kind of rig produced an HIL_ACTUATOR_CONTROLS: the meaning of `flags` differs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RigKind {
    /// PX4 SITL: `flags` bit 0 = lockstep; motors on channels 0..n.
    Sitl,
    /// PX4 HITL on a board: `flags` is a bitmask of the outputs that are motors.
    Hitl,
}

/// A decoded HIL_ACTUATOR_CONTROLS.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActuatorControls {
    /// Echo of the HIL_SENSOR time this answers (lockstep), µs.
    pub time_us: u64,
    pub command: ActuatorCommand,
    /// SITL only: whether PX4 reports lockstep.
    pub lockstep: Option<bool>,
    /// HITL only: the motor output mask.
    pub motor_mask: Option<u64>,
}

/// Decode an HIL_ACTUATOR_CONTROLS into `motor_count` motor commands in [0, 1].
pub fn decode_actuators(
    m: &HIL_ACTUATOR_CONTROLS_DATA,
    motor_count: usize,
    kind: RigKind,
) -> ActuatorControls {
    let count = motor_count.min(MAX_MOTORS);
    let flags = m.flags.bits();
    let mut cmd = ActuatorCommand::disarmed(count);
    cmd.armed = m.mode.bits() & MODE_SAFETY_ARMED != 0;
    let channels: [usize; MAX_MOTORS] = match kind {
        RigKind::Hitl if flags != 0 => {
            let mut ch = [usize::MAX; MAX_MOTORS];
            let set = (0..m.controls.len()).filter(|i| flags & (1u64 << i) != 0);
            for (slot, i) in ch.iter_mut().zip(set) {
                *slot = i;
            }
            ch
        }
        _ => std::array::from_fn(|i| i),
    };
    for (out, &ch) in cmd.motors.iter_mut().zip(&channels).take(count) {
        let v = m.controls.get(ch).copied().unwrap_or(0.0) as f64;
        *out = if v.is_finite() {
            v.clamp(0.0, 1.0)
        } else {
            0.0
        };
    }
    ActuatorControls {
        time_us: m.time_usec,
        command: cmd,
        lockstep: (kind == RigKind::Sitl).then_some(flags & FLAG_LOCKSTEP != 0),
        motor_mask: (kind == RigKind::Hitl).then_some(flags),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::signals::{BaroSample, ImuSample, MagSample};
    use mavlink::dialects::common::{HilActuatorControlsFlags, MavModeFlag};
    use nalgebra::Vector3;

    fn full_frame() -> SensorFrame {
        SensorFrame {
            time_us: 12_000,
            imu: Some(ImuSample {
                accel_mps2: Vector3::new(0.1, -0.2, -9.81),
                gyro_radps: Vector3::new(0.01, 0.02, -0.03),
            }),
            mag: Some(MagSample {
                field_gauss: Vector3::new(0.21, 0.0, 0.43),
            }),
            baro: Some(BaroSample {
                pressure_pa: 95_460.0,
                pressure_alt_m: 488.0,
                temperature_c: 15.0,
            }),
            gps: None,
            diff_pressure_pa: None,
        }
    }

    #[test]
    fn hil_sensor_carries_si_units_and_pressure_in_hpa() {
        let MavMessage::HIL_SENSOR(m) = hil_sensor(&full_frame(), 1) else {
            panic!("not a HIL_SENSOR")
        };
        assert_eq!(m.time_usec, 12_000);
        assert_eq!(m.zacc, -9.81);
        assert_eq!(m.zgyro, -0.03);
        assert_eq!(m.zmag, 0.43);
        assert!((m.abs_pressure - 954.6).abs() < 1e-3);
        assert_eq!(m.pressure_alt, 488.0);
        assert_eq!(m.temperature, 15.0);
        assert_eq!(m.fields_updated.bits(), 0x1BFF);
        assert_eq!(m.id, 1);
    }

    #[test]
    fn fields_updated_groups_follow_the_samples_present() {
        let mut f = full_frame();
        f.mag = None;
        f.baro = None;
        assert_eq!(fields_updated(&f), 0x3F);
        f.diff_pressure_pa = Some(12.0);
        assert_eq!(fields_updated(&f), 0x43F);
        f.imu = None;
        assert_eq!(fields_updated(&f), FIELDS_DIFF_PRESSURE);
    }

    #[test]
    fn hil_gps_scales_to_dege7_mm_and_cm() {
        let gps = GpsSample {
            lat_deg: 47.397742,
            lon_deg: 8.545594,
            alt_msl_m: 488.25,
            vel_ned_mps: Vector3::new(0.0, 2.0, -0.5),
            fix_type: 3,
            satellites: 10,
            eph_m: 0.3,
            epv_m: 0.4,
        };
        let MavMessage::HIL_GPS(m) = hil_gps(&gps, 100_000, 0) else {
            panic!("not a HIL_GPS")
        };
        assert_eq!(m.lat, 473_977_420);
        assert_eq!(m.lon, 85_455_940);
        assert_eq!(m.alt, 488_250);
        assert_eq!((m.eph, m.epv), (30, 40));
        assert_eq!((m.vel, m.vn, m.ve, m.vd), (200, 0, 200, -50));
        assert_eq!(m.cog, 9000);
        assert_eq!((m.fix_type, m.satellites_visible), (3, 10));
    }

    #[test]
    fn course_is_unknown_when_standing_still() {
        assert_eq!(course_cdeg(0.0, 0.0), COG_UNKNOWN);
        assert_eq!(course_cdeg(-1.0, 0.0), 18000);
        assert_eq!(course_cdeg(0.0, -1.0), 27000);
    }

    fn controls(flags: u64, mode: u8) -> HIL_ACTUATOR_CONTROLS_DATA {
        let mut c = [0.0f32; 16];
        c[..6].copy_from_slice(&[0.1, 0.2, 0.3, 0.4, 0.9, 1.5]);
        HIL_ACTUATOR_CONTROLS_DATA {
            time_usec: 4000,
            flags: HilActuatorControlsFlags::from_bits_retain(flags),
            controls: c,
            mode: MavModeFlag::from_bits_retain(mode),
        }
    }

    #[test]
    fn sitl_flags_bit_zero_is_lockstep_and_motors_are_the_first_channels() {
        let a = decode_actuators(&controls(1, 128 | 1), 4, RigKind::Sitl);
        assert_eq!(a.lockstep, Some(true));
        assert!(a.command.armed);
        assert_eq!(
            a.command.as_slice(),
            &[0.1f32 as f64, 0.2f32 as f64, 0.3f32 as f64, 0.4f32 as f64]
        );
        let d = decode_actuators(&controls(0, 1), 4, RigKind::Sitl);
        assert_eq!(d.lockstep, Some(false));
        assert!(!d.command.armed);
    }

    #[test]
    fn hitl_flags_are_a_motor_mask_not_a_lockstep_flag() {
        // Motors on outputs 2..=5: the last one (1.5) is clamped to 1.
        let a = decode_actuators(&controls(0b11_1100, 128), 4, RigKind::Hitl);
        assert_eq!(a.lockstep, None);
        assert_eq!(a.motor_mask, Some(0b11_1100));
        assert_eq!(
            a.command.as_slice(),
            &[0.3f32 as f64, 0.4f32 as f64, 0.9f32 as f64, 1.0]
        );
    }

    #[test]
    fn geo_offset_of_one_kilometre_north_is_about_nine_millidegrees() {
        let o = GeoOrigin::default();
        let (lat, lon) = o.offset(1000.0, 0.0);
        assert!((lat - o.lat_deg - 0.008983).abs() < 1e-5);
        assert_eq!(lon, o.lon_deg);
    }
}

#[cfg(test)]
mod px4_words {
    use super::*;

    #[test]
    fn px4_modes_are_named_as_px4_names_them() {
        assert_eq!(px4_mode_name(3 << 16), "POSCTL");
        assert_eq!(px4_mode_name((4 << 16) | (6 << 24)), "AUTO.LAND");
        assert_eq!(px4_mode_name((4 << 16) | (3 << 24)), "AUTO.LOITER");
        assert_eq!(px4_mode_name(42 << 16), "main mode 42");
    }

    #[test]
    fn firmware_version_and_git_hash_decode_as_px4_encodes_them() {
        assert_eq!(firmware_version_text(0x010F_0000), "1.15.0-dev");
        assert_eq!(firmware_version_text(0x010E_03FF), "1.14.3");
        // PX4 9ececfdd65…: the first 8 bytes, little-endian.
        let le = 0x9ece_cfdd_6514_f4f3_u64.to_le_bytes();
        assert_eq!(firmware_git_hash(&le).as_deref(), Some("9ececfdd6514f4f3"));
        let padded = 0x9ece_cfdd_6500_0000_u64.to_le_bytes();
        assert_eq!(firmware_git_hash(&padded).as_deref(), Some("9ececfdd65"));
        assert_eq!(firmware_git_hash(&[0; 8]), None);
    }
}
