//! What the mission commanded at each instant, and how far the vehicle is from it.
//!
//! The default profust indicators (`reference: mission`) score the deviation of the true
//! position and velocity from the mission's own command, not from a fixed value: a fault-free
//! flight of any mission then scores as unaffected, and a fault scores by how far it pushes
//! the vehicle off what it was told to do.
//!
//! A command is followed as a **path**, so the speed profile the autopilot chooses between
//! two setpoints is not counted as a deviation (PX4 and the built-in autopilot shape it
//! differently; neither is wrong):
//!
//! * **Position setpoint** (`takeoff`, `goto`): the straight segment from the previous
//!   position setpoint (or, for the first one, from where the vehicle was when it was given)
//!   to the new one. The reference point is the point of the segment nearest the vehicle,
//!   but never behind the farthest progress made along it: sliding back along the path (a
//!   vehicle that sinks after reaching its take-off height) counts. The velocity deviation
//!   is the velocity minus its component along the path towards the setpoint (moving forward
//!   along the path is what was asked; sideways, backwards or beyond the setpoint is not);
//!   once the setpoint is reached it is the whole velocity.
//! * **Velocity setpoint** (`velocity`): the commanded velocity, reached from the velocity at
//!   the command at [`REF_ACCEL_MPS2`] (PX4's default horizontal acceleration limit, also the
//!   built-in autopilot's); the position deviation is the distance from the straight line
//!   along the commanded velocity through the point where it was given (none for a zero
//!   command).
//! * **Land**: the vertical path from where the landing was commanded down to the ground
//!   (height 0); the descent speed is the autopilot's.
//! * **Nothing commanded** (on the ground before the first setpoint, after a disarm): no
//!   deviation.

use nalgebra::Vector3;

/// Acceleration (m/s²) at which the reference velocity of a `velocity` command moves from
/// the velocity at the command to the commanded one: PX4's default `MPC_ACC_HOR`, which the
/// built-in autopilot's velocity-setpoint slew also uses.
pub const REF_ACCEL_MPS2: f64 = 3.0;

pub use super::Commanded;

#[derive(Debug, Clone, Copy, PartialEq)]
enum Leg {
    None,
    /// Segment `start → end`; `progress_m` = farthest along-track distance reached.
    Path {
        start: Vector3<f64>,
        end: Vector3<f64>,
        progress_m: f64,
        /// The command this leg follows (a `Land` leg has none).
        target: Option<Vector3<f64>>,
    },
    /// Line through `start` along `v_cmd`; `v_ref` the ramped reference velocity.
    Ray {
        start: Vector3<f64>,
        v_cmd: Vector3<f64>,
        v_ref: Vector3<f64>,
        progress_m: f64,
    },
}

/// Follows the mission's commands and gives the deviation of the truth from them.
#[derive(Debug, Clone)]
pub struct PathReference {
    leg: Leg,
    /// The last position setpoint (start of the next segment).
    last_sp: Option<Vector3<f64>>,
    landing: bool,
    prev_t: Option<f64>,
}

impl Default for PathReference {
    fn default() -> Self {
        PathReference {
            leg: Leg::None,
            last_sp: None,
            landing: false,
            prev_t: None,
        }
    }
}

/// Deviation of one instant: position (m) and velocity (m/s), NED.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Deviation {
    pub pos_m: Vector3<f64>,
    pub vel_mps: Vector3<f64>,
}

impl PathReference {
    /// Updates with the command in force at `t_s` and returns the deviation of the true
    /// position `pos` and velocity `vel` from it.
    pub fn update(
        &mut self,
        t_s: f64,
        cmd: Commanded,
        pos: &Vector3<f64>,
        vel: &Vector3<f64>,
    ) -> Deviation {
        let dt = self.prev_t.map_or(0.0, |p| (t_s - p).max(0.0));
        self.prev_t = Some(t_s);
        self.follow(cmd, pos, vel);
        match &mut self.leg {
            Leg::None => Deviation::default(),
            Leg::Path {
                start,
                end,
                progress_m,
                ..
            } => {
                let d = *end - *start;
                let len = d.norm();
                if len < 1e-9 {
                    return Deviation {
                        pos_m: pos - *end,
                        vel_mps: *vel,
                    };
                }
                let u = d / len;
                let s = (pos - *start).dot(&u).clamp(0.0, len);
                *progress_m = progress_m.max(s);
                let s_ref = s.max(*progress_m);
                let pos_m = pos - (*start + u * s_ref);
                let remaining = len - *progress_m;
                // Forward motion along the path is what was asked until the setpoint is
                // reached (within a millimetre).
                let vel_mps = if remaining > 1e-3 {
                    vel - u * vel.dot(&u).max(0.0)
                } else {
                    *vel
                };
                Deviation { pos_m, vel_mps }
            }
            Leg::Ray {
                start,
                v_cmd,
                v_ref,
                progress_m,
            } => {
                let step = *v_cmd - *v_ref;
                let max = REF_ACCEL_MPS2 * dt;
                *v_ref += if step.norm() > max {
                    step * (max / step.norm())
                } else {
                    step
                };
                let speed = v_cmd.norm();
                let pos_m = if speed < 1e-9 {
                    Vector3::zeros()
                } else {
                    let u = *v_cmd / speed;
                    let s = (pos - *start).dot(&u).max(0.0);
                    *progress_m = progress_m.max(s);
                    pos - (*start + u * s.max(*progress_m))
                };
                Deviation {
                    pos_m,
                    vel_mps: vel - *v_ref,
                }
            }
        }
    }

    /// Starts a new leg when the command changes.
    fn follow(&mut self, cmd: Commanded, pos: &Vector3<f64>, vel: &Vector3<f64>) {
        match cmd {
            Commanded::Nothing => {
                self.leg = Leg::None;
                self.landing = false;
            }
            Commanded::Position(sp) => {
                let same = matches!(self.leg, Leg::Path { target: Some(t), .. } if t == sp);
                if !same {
                    let start = match self.leg {
                        Leg::Path {
                            target: Some(_), ..
                        } => self.last_sp.unwrap_or(*pos),
                        _ => *pos,
                    };
                    self.leg = Leg::Path {
                        start,
                        end: sp,
                        progress_m: 0.0,
                        target: Some(sp),
                    };
                    self.last_sp = Some(sp);
                }
                self.landing = false;
            }
            Commanded::Velocity(v) => {
                let same = matches!(self.leg, Leg::Ray { v_cmd, .. } if v_cmd == v);
                if !same {
                    self.leg = Leg::Ray {
                        start: *pos,
                        v_cmd: v,
                        v_ref: *vel,
                        progress_m: 0.0,
                    };
                }
                self.landing = false;
            }
            Commanded::Land => {
                if !self.landing {
                    self.leg = Leg::Path {
                        start: *pos,
                        end: Vector3::new(pos.x, pos.y, 0.0),
                        progress_m: 0.0,
                        target: None,
                    };
                    self.landing = true;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: f64, y: f64, z: f64) -> Vector3<f64> {
        Vector3::new(x, y, z)
    }

    #[test]
    fn flying_along_a_goto_is_no_deviation_but_leaving_the_path_is() {
        let mut r = PathReference::default();
        let sp = Commanded::Position(v(0.0, 0.0, -5.0));
        // Take-off from the ground: climbing straight up at 3 m/s deviates in nothing.
        let d = r.update(0.0, sp, &v(0.0, 0.0, 0.0), &v(0.0, 0.0, -3.0));
        assert_eq!(d, Deviation::default());
        let d = r.update(1.0, sp, &v(0.0, 0.0, -3.0), &v(0.0, 0.0, -3.0));
        assert_eq!(d, Deviation::default());
        // 0.2 m off to the East: that is the deviation.
        let d = r.update(1.1, sp, &v(0.0, 0.2, -3.0), &v(0.0, 0.0, -3.0));
        assert!((d.pos_m - v(0.0, 0.2, 0.0)).norm() < 1e-12);
        // Next goto: the path starts at the previous setpoint, not where the vehicle is.
        let sp2 = Commanded::Position(v(0.0, 10.0, -5.0));
        let d = r.update(2.0, sp2, &v(0.0, 0.0, -5.5), &v(0.0, 1.0, 0.0));
        assert!((d.pos_m - v(0.0, 0.0, -0.5)).norm() < 1e-12, "{d:?}");
        assert!(d.vel_mps.norm() < 1e-12, "forward along the path");
        // Going backwards along the path is a velocity deviation.
        let d = r.update(2.1, sp2, &v(0.0, 2.0, -5.0), &v(0.0, -1.0, 0.0));
        assert!((d.vel_mps - v(0.0, -1.0, 0.0)).norm() < 1e-12);
    }

    #[test]
    fn sliding_back_after_arriving_counts() {
        let mut r = PathReference::default();
        let sp = Commanded::Position(v(0.0, 0.0, -5.0));
        r.update(0.0, sp, &v(0.0, 0.0, 0.0), &Vector3::zeros());
        r.update(3.0, sp, &v(0.0, 0.0, -5.0), &Vector3::zeros());
        // Sinks 1 m: on the segment, but behind the progress made.
        let d = r.update(4.0, sp, &v(0.0, 0.0, -4.0), &v(0.0, 0.0, 1.0));
        assert!((d.pos_m - v(0.0, 0.0, 1.0)).norm() < 1e-12);
        assert!((d.vel_mps - v(0.0, 0.0, 1.0)).norm() < 1e-12);
    }

    #[test]
    fn a_velocity_command_ramps_and_a_landing_is_vertical() {
        let mut r = PathReference::default();
        let c = Commanded::Velocity(v(3.0, 0.0, 0.0));
        let d = r.update(0.0, c, &Vector3::zeros(), &Vector3::zeros());
        assert_eq!(d.vel_mps, Vector3::zeros());
        // After 0.5 s the reference is 1.5 m/s; a vehicle at 1.5 m/s does not deviate.
        let d = r.update(0.5, c, &v(0.4, 0.0, 0.0), &v(1.5, 0.0, 0.0));
        assert!(d.vel_mps.norm() < 1e-12, "{d:?}");
        let d = r.update(2.0, c, &v(3.0, 0.3, 0.0), &v(2.0, 0.0, 0.0));
        assert!((d.vel_mps - v(-1.0, 0.0, 0.0)).norm() < 1e-12);
        assert!((d.pos_m - v(0.0, 0.3, 0.0)).norm() < 1e-12);
        let d = r.update(3.0, Commanded::Land, &v(5.0, 0.0, -4.0), &v(0.0, 0.0, 0.7));
        assert_eq!(d, Deviation::default());
        let d = r.update(4.0, Commanded::Land, &v(5.0, 0.5, -3.3), &v(0.0, 0.0, 0.7));
        assert!((d.pos_m - v(0.0, 0.5, 0.0)).norm() < 1e-12);
        assert_eq!(
            r.update(
                5.0,
                Commanded::Nothing,
                &Vector3::zeros(),
                &v(1.0, 1.0, 1.0)
            ),
            Deviation::default()
        );
    }
}
