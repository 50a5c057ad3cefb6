//! PX4 SITL's port scheme (v1.15, `ROMFS/px4fmu_common/init.d-posix`): instance `i` of PX4
//! SITL connects to its simulator on TCP `4560 + i`, talks to ground stations from UDP
//! `18570 + i`, and binds UDP `14580 + i` (API/offboard), `14280 + i` (payload) and
//! `13030 + i` (gimbal), writing to `14540 + i` (14549 from instance 10 on), `14030 + i` and
//! `13280 + i`; its MAVLink system id is `i + 1` (one byte).
//!
//! The usable instances are 0 … 249 ([`PX4_MAX_INSTANCES`]): up to 249 every port an instance
//! binds or writes to belongs to it alone (the shared 14549/14550 aside), while instance 250
//! binds 13280, the port instance 0 writes its gimbal link to (and so on up); instance 254
//! would take system id 255, the id of rflysat's ground station, and 255 would overflow it
//! (measured: PX4 as either never acknowledges an arm). Validation refuses PX4 SITL rigs on
//! the ports of instances 250 … 255 at their place in the campaign file.

/// PX4 SITL instance `i` connects to TCP port `PX4_SIM_BASE_PORT + i`.
pub const PX4_SIM_BASE_PORT: u16 = 4560;
/// PX4 SITL instance `i` listens for ground stations on UDP `PX4_GCS_BASE_PORT + i`.
pub const PX4_GCS_BASE_PORT: u16 = 18570;
/// Usable PX4 SITL instances: 0 … this − 1.
pub const PX4_MAX_INSTANCES: u16 = 250;
/// Instance numbers whose simulator port still reads as PX4 SITL's (MAV_SYS_ID = i + 1 fits
/// a byte): 0 … this − 1. Ports of instances from [`PX4_MAX_INSTANCES`] up to here are
/// refused; ports above are plain TCP rigs.
pub const PX4_SITL_PORT_INSTANCES: u16 = 256;

/// What a PX4 rig's simulator port means.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SitlPort {
    /// PX4 SITL instance `i`, usable.
    Instance(u16),
    /// The port of instance `i`, which PX4 SITL cannot run as beside others (see the module
    /// documentation).
    Unusable(u16),
    /// Not a PX4 SITL simulator port.
    Other,
}

/// Read `port` as PX4 SITL's simulator port.
pub fn sitl_port(port: u16) -> SitlPort {
    match port.checked_sub(PX4_SIM_BASE_PORT) {
        Some(i) if i < PX4_MAX_INSTANCES => SitlPort::Instance(i),
        Some(i) if i < PX4_SITL_PORT_INSTANCES => SitlPort::Unusable(i),
        _ => SitlPort::Other,
    }
}

/// Why instance `i` cannot be used (for error messages).
pub fn unusable_reason(i: u16) -> String {
    format!(
        "port {} would be PX4 SITL instance {i}, and PX4 SITL runs as instances 0 … {} only \
         (instance 250 and up bind UDP ports lower instances write to, 254 and up have no \
         MAVLink system id of their own)",
        PX4_SIM_BASE_PORT + i,
        PX4_MAX_INSTANCES - 1
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn simulator_ports_map_to_instances() {
        assert_eq!(sitl_port(4560), SitlPort::Instance(0));
        assert_eq!(sitl_port(4560 + 249), SitlPort::Instance(249));
        assert_eq!(sitl_port(4560 + 250), SitlPort::Unusable(250));
        assert_eq!(sitl_port(4560 + 255), SitlPort::Unusable(255));
        assert_eq!(sitl_port(4560 + 256), SitlPort::Other);
        assert_eq!(sitl_port(4559), SitlPort::Other);
    }

    #[test]
    fn below_the_limit_no_port_of_one_instance_is_another_instances() {
        // Every port an instance binds or writes to, from the scheme above.
        let ports = |i: u16| {
            let offboard_remote = if i > 9 { 14549 } else { 14540 + i };
            [
                4560 + i,
                18570 + i,
                14580 + i,
                14280 + i,
                13030 + i,
                offboard_remote,
                14030 + i,
                13280 + i,
            ]
        };
        let owner = |p: u16, max: u16| -> Vec<u16> {
            (0..max)
                .filter(|&i| ports(i).contains(&p) && p != 14549)
                .collect()
        };
        for i in 0..PX4_MAX_INSTANCES {
            for p in ports(i) {
                let o = owner(p, PX4_MAX_INSTANCES);
                assert!(o == vec![i] || p == 14549, "port {p}: {o:?}");
            }
        }
        // One more instance and a port is shared.
        let o = owner(13280, PX4_MAX_INSTANCES + 1);
        assert_eq!(o, vec![0, 250]);
    }
}
