//! MAVLink HIL rig: rflysat as the simulator side of PX4's HIL protocol (SITL over TCP,
//! HITL over a USB/serial link), plus an upper controller that commands the flight.
//!
//! ```text
//!  Plant ──sensors──▶ HilDriver ──HIL_SENSOR/GPS/STATE──▶ ┐
//!    ▲                    │                               │ one link (connection::open)
//!    └──ActuatorCommand───┘ ◀──HIL_ACTUATOR_CONTROLS───── ┤  reader thread routes frames
//!  Commander ──COMMAND_LONG, HEARTBEAT, setpoints──▶      │
//!            ◀──COMMAND_ACK──────────────────────────────┘
//! ```
//!
//! Layers: [`link`] (transports, time-outs, typed errors), [`codec`] (MAVLink 2 framing with
//! skip counters), [`messages`] (units and field mapping), [`connection`] (sharing one link),
//! [`sim_side`] (lockstep and real-time driver), [`commander`] (arm, modes, offboard, faults).
//!
//! Flying a plant against PX4 SITL instance 0 while commanding it over the same link (in
//! lockstep PX4's clock stands still unless the driver steps, so the driver gets a thread):
//!
//! ```no_run
//! use rflysat::hil::{connection, Commander, CommanderConfig, DriverConfig, HilDriver,
//!                    LinkOptions, LinkSpec, Pacing, PointMass, Px4Mode};
//! # fn main() -> Result<(), rflysat::hil::LinkError> {
//! let (sim, cmd) = connection::open(&LinkSpec::sitl(0), &LinkOptions::default())?;
//! let flight = std::thread::spawn(move || {
//!     let cfg = DriverConfig { pacing: Pacing::Lockstep, ..Default::default() };
//!     let mut driver = HilDriver::new(sim, cfg);
//!     driver.wait_for_autopilot()?; // never send HIL_SENSOR before the first HEARTBEAT
//!     let mut plant = PointMass::new(0.001);
//!     driver.run_for(&mut plant, 30_000_000) // 30 s of simulated time
//! });
//! let mut commander = Commander::new(cmd, CommanderConfig::default())?;
//! let armed = commander.arm(true, false)?; // Accepted / Rejected(MAV_RESULT) / TimedOut
//! commander.set_mode(Px4Mode::Position)?;
//! let stats = flight.join().expect("flight thread")?;
//! # let _ = (armed, stats); Ok(()) }
//! ```

pub mod bench;
pub mod codec;
pub mod commander;
pub mod connection;
pub mod echo_peer;
pub mod emulator;
pub mod link;
pub mod messages;
pub mod params;
pub mod plant;
pub mod px4;
pub mod px4_instances;
pub mod remote;
pub mod rig;
pub mod sim_plant;
pub mod sim_side;

pub use commander::{CommandOutcome, CommandReport, Commander, CommanderConfig, Px4Mode};
pub use connection::{CommandPort, PeerStatus, SimPort};
pub use link::{LinkError, LinkOptions, LinkSpec};
pub use plant::PointMass;
pub use sim_side::{DriverConfig, DriverStats, HilDriver, JitterStats, Pacing};
