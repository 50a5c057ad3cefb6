//! HIL rigs (`rigs:`): names, transports, addresses and supported kinds.

use super::*;

/// `rates` are the campaign's: a PX4 rig may not send HIL_SENSOR faster than the rate loop
/// samples the IMU (lockstep PX4 answers only a frame with a new gyro sample and would wait
/// out the step time-out on every other one).
pub(super) fn resolve_rigs(cx: &mut Ctx, rigs: &[At<Rig>], rates: &Rates) -> Vec<Rig> {
    let mut out: Vec<Rig> = Vec::new();
    for r in rigs {
        let v = &r.value;
        if out.iter().any(|o| o.name == v.name) {
            cx.err(r, format!("rig `{}` is defined twice", v.name));
        }
        match v.transport {
            Transport::Tcp | Transport::Udp => match &v.address {
                Some(a)
                    if a.rsplit_once(':')
                        .is_some_and(|(h, p)| !h.is_empty() && p.parse::<u16>().is_ok()) => {}
                Some(a) => cx.err(
                    r,
                    format!("rig `{}`: address `{a}` is not `host:port`", v.name),
                ),
                None => cx.err(
                    r,
                    format!(
                        "rig `{}`: transport {:?} needs `address: host:port`",
                        v.name, v.transport
                    ),
                ),
            },
            Transport::Serial => {
                if v.path.as_deref().is_none_or(str::is_empty) {
                    cx.err(
                        r,
                        format!(
                            "rig `{}`: transport serial needs `path` (e.g. /dev/ttyACM0)",
                            v.name
                        ),
                    );
                }
            }
        }
        if v.transport == Transport::Tcp
            && v.autopilot == Autopilot::Px4
            && v.command_address.is_none()
            && let Some(port) = v
                .address
                .as_deref()
                .and_then(|a| a.rsplit_once(':'))
                .and_then(|(_, p)| p.parse::<u16>().ok())
            && let crate::campaign::px4_sitl::SitlPort::Unusable(i) =
                crate::campaign::px4_sitl::sitl_port(port)
        {
            cx.err(
                r,
                format!(
                    "rig `{}`: {}",
                    v.name,
                    crate::campaign::px4_sitl::unusable_reason(i)
                ),
            );
        }
        if v.baud == 0 {
            cx.err(r, format!("rig `{}`: baud must be positive", v.name));
        }
        if !(v.connect_timeout_s.is_finite() && v.connect_timeout_s > 0.0) {
            cx.err(
                r,
                format!(
                    "rig `{}`: connect_timeout_s must be positive seconds",
                    v.name
                ),
            );
        }
        if let Some(t) = v.case_timeout_s
            && !(t.is_finite() && t > 0.0)
        {
            cx.err(
                r,
                format!("rig `{}`: case_timeout_s must be positive seconds", v.name),
            );
        }
        if let Some(hz) = v.sensor_rate_hz
            && !(hz.is_finite() && hz > 0.0 && hz <= 10_000.0)
        {
            cx.err(
                r,
                format!("rig `{}`: sensor_rate_hz must be in (0, 10000] Hz", v.name),
            );
        }
        if let Some(hz) = v.sensor_rate_hz
            && hz.is_finite()
            && hz > 0.0
            && v.autopilot == Autopilot::Px4
            && rates.period_us(hz) < rates.period_us(rates.rate_loop_hz)
        {
            cx.err(
                r,
                format!(
                    "rig `{}`: sensor_rate_hz {hz} Hz is faster than the rate loop \
                     (rates.rate_loop_hz {} Hz), which samples the IMU: PX4 in lockstep \
                     answers only a HIL_SENSOR with a new gyro sample and would wait out the \
                     step time-out on the others; expected at most {} Hz, or leave it out \
                     (PX4 rigs default to 250 Hz or the rate loop's rate if slower)",
                    v.name, rates.rate_loop_hz, rates.rate_loop_hz
                ),
            );
        }
        if let Some(a) = &v.command_address
            && !a
                .rsplit_once(':')
                .is_some_and(|(h, p)| !h.is_empty() && p.parse::<u16>().is_ok())
        {
            cx.err(
                r,
                format!("rig `{}`: command_address `{a}` is not `host:port`", v.name),
            );
        }
        for k in &v.supports {
            if !KIND_NAMES.contains(&k.as_str()) {
                cx.err(
                    r,
                    format!(
                        "rig `{}`: unknown fault kind `{k}`{}",
                        v.name,
                        suggest(k, KIND_NAMES.iter().copied())
                    ),
                );
            }
        }
        if !v.params.is_empty() {
            check_params(cx, r, &v.params, &format!("rig `{}`", v.name));
            if v.autopilot != Autopilot::Px4 {
                cx.err(
                    r,
                    format!(
                        "rig `{}`: `params` are PX4 parameters and need `autopilot: px4`",
                        v.name
                    ),
                );
            }
        }
        out.push(v.clone());
    }
    out
}
