//! The full simulator ([`crate::sim::Simulator`]) on a rig: the same physics, sensors and
//! faults as a SIL flight, fed to a real autopilot; here, where it is on the globe.

use super::messages::GeoOrigin;
use crate::sim::Simulator;

/// The simulator's take-off point on the globe, for HIL_STATE_QUATERNION.
pub fn origin_of(sim: &Simulator) -> GeoOrigin {
    let env = sim.env();
    GeoOrigin {
        lat_deg: env.lat_deg,
        lon_deg: env.lon_deg,
        alt_msl_m: env.alt0_m,
    }
}
