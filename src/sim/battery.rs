//! Battery: the SoC equivalent circuit (default) and RflySim's normalised curve (option),
//! with the battery faults.
//!
//! Both give the same thing to the motors: a factor `V_cell / 4.2` on every motor command
//! (RflySim's ESC model), plus the pack voltage and state of charge for telemetry.

use crate::frame::BatteryModel;

/// Full-charge cell voltage the commands are normalised to, V.
pub const FULL_CELL_V: f64 = 4.2;
/// Motor + ESC efficiency from shaft power to battery power.
const DRIVE_EFFICIENCY: f64 = 0.8;

/// LiPo open-circuit voltage per cell vs state of charge (0, 0.05, …, 1), V: a typical
/// 1C discharge curve (flat 3.7–3.9 V plateau, knee below 10 %).
const OCV_TABLE: [f64; 21] = [
    3.00, 3.30, 3.50, 3.58, 3.64, 3.68, 3.71, 3.73, 3.75, 3.77, 3.79, 3.81, 3.83, 3.86, 3.89, 3.93,
    3.97, 4.02, 4.07, 4.13, 4.20,
];

/// Open-circuit cell voltage at state of charge `soc` (clamped to 0–1), V.
pub fn ocv_cell_v(soc: f64) -> f64 {
    let x = soc.clamp(0.0, 1.0) * 20.0;
    let i = (x.floor() as usize).min(19);
    let f = x - i as f64;
    OCV_TABLE[i] + f * (OCV_TABLE[i + 1] - OCV_TABLE[i])
}

/// RflySim's published cell-voltage curve over the used fraction `d` (vehicle-model.md).
pub fn rflysim_cell_v(d: f64) -> f64 {
    let d = d.clamp(0.0, 1.0);
    if d <= 0.2 {
        -14.029 * d * d * d + 16.975 * d * d - 5.3339 * d + 4.2
    } else if d < 0.7 {
        -0.2 * d + 3.74
    } else {
        -48.0 * d * d * d + 89.6 * d * d - 55.08 * d + 14.716
    }
}

#[derive(Debug, Clone)]
enum Model {
    Circuit {
        cells: f64,
        capacity_c: f64,
        r_int_ohm: f64,
        aux_a: f64,
        soc: f64,
        current_a: f64,
        terminal_v: f64,
    },
    Normalised {
        hover_s: f64,
        hover_throttle: f64,
        aux: f64,
        /// Used fraction; only grows once a battery fault started the discharge.
        used: f64,
    },
}

/// Discharge imposed by a battery fault.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Drain {
    /// Normal load-dependent discharge (the circuit) / ideal (normalised, no fault).
    Load,
    /// Load-dependent, remaining capacity scaled by the low-capacity ratio.
    LowCapacity(f64),
    /// Linear over this many seconds from the onset.
    Linear { per_s: f64 },
}

/// The vehicle's battery.
#[derive(Debug, Clone)]
pub struct Battery {
    model: Model,
    /// Cells reported for the normalised model (its curve is per cell).
    cells_reported: f64,
    pub power_off: bool,
    /// Voltage ratio from `battery_low_voltage` (1 = nominal).
    pub voltage_ratio: f64,
    pub drain: Drain,
}

impl Battery {
    /// The frame's battery, or a pack sized from the hover shaft power (`hover_power_w`):
    /// 4S below 700 W (6S above), capacity for 15 min hover using 80 % of it.
    pub fn new(model: Option<&BatteryModel>, hover_power_w: f64) -> Battery {
        let model = match model {
            Some(BatteryModel::EquivalentCircuit {
                cells,
                capacity_mah,
                internal_resistance_ohm,
                initial_soc,
                aux_current_a,
            }) => circuit(
                f64::from(*cells).max(1.0),
                *capacity_mah,
                *internal_resistance_ohm,
                *initial_soc,
                *aux_current_a,
            ),
            Some(BatteryModel::RflysimNormalised {
                hover_minutes,
                hover_throttle,
                aux_current_norm,
            }) => Model::Normalised {
                hover_s: (hover_minutes * 60.0).max(1.0),
                hover_throttle: hover_throttle.clamp(0.01, 1.0),
                aux: aux_current_norm.clamp(0.0, 1.0),
                used: 0.0,
            },
            None => {
                let cells = if hover_power_w < 700.0 { 4.0 } else { 6.0 };
                let i_hover = hover_power_w / DRIVE_EFFICIENCY / (cells * 3.8);
                let capacity_mah = (i_hover * 0.25 / 0.8 * 1000.0).max(500.0);
                circuit(cells, capacity_mah, 0.004 * cells, 1.0, 0.5)
            }
        };
        Battery {
            model,
            cells_reported: 4.0,
            power_off: false,
            voltage_ratio: 1.0,
            drain: Drain::Load,
        }
    }

    /// Advances one step: `mean_cmd` is the mean motor command (normalised model), `shaft_w`
    /// the total shaft power (circuit).
    #[inline]
    pub fn advance(&mut self, dt_s: f64, mean_cmd: f64, shaft_w: f64) {
        match &mut self.model {
            Model::Circuit {
                cells,
                capacity_c,
                r_int_ohm,
                aux_a,
                soc,
                current_a,
                terminal_v,
            } => {
                let e = *cells * ocv_cell_v(*soc);
                let p = if self.power_off {
                    0.0
                } else {
                    shaft_w / DRIVE_EFFICIENCY
                };
                // Terminal voltage V solves V = E − R·P/V (largest root); past the maximum power
                // point the pack collapses to E/2.
                let disc = e * e - 4.0 * *r_int_ohm * p;
                let v = if disc > 0.0 {
                    0.5 * (e + disc.sqrt())
                } else {
                    0.5 * e
                };
                let i = if v > 0.0 { p / v } else { 0.0 } + *aux_a;
                *current_a = i;
                *terminal_v = (e - *r_int_ohm * i).max(0.0);
                let dsoc = match self.drain {
                    Drain::Load => i * dt_s / *capacity_c,
                    Drain::LowCapacity(r) => i * dt_s / (*capacity_c * r.max(1e-3)),
                    Drain::Linear { per_s } => per_s * dt_s,
                };
                *soc = (*soc - dsoc).max(0.0);
            }
            Model::Normalised {
                hover_s,
                hover_throttle,
                aux,
                used,
            } => {
                let rate = match self.drain {
                    Drain::Load => 0.0,
                    Drain::LowCapacity(r) => {
                        ((1.0 - *aux) * mean_cmd / *hover_throttle + *aux)
                            / (*hover_s * r.max(1e-3))
                    }
                    Drain::Linear { per_s } => per_s,
                };
                *used = (*used + rate * dt_s).min(1.0);
            }
        }
    }

    /// Cell voltage before the fault ratios, V.
    fn cell_v(&self) -> f64 {
        match &self.model {
            Model::Circuit {
                cells, terminal_v, ..
            } => *terminal_v / *cells,
            Model::Normalised { used, .. } => rflysim_cell_v(*used),
        }
    }

    /// Factor on every motor command: V_cell/4.2, × the low-voltage ratio, 0 when off.
    #[inline]
    pub fn command_factor(&self) -> f64 {
        if self.power_off {
            0.0
        } else {
            (self.cell_v() / FULL_CELL_V * self.voltage_ratio).clamp(0.0, 1.0)
        }
    }

    /// Command factor without faults (what a controller's feed-forward can know).
    pub fn nominal_command_factor(&self) -> f64 {
        (self.cell_v() / FULL_CELL_V).clamp(0.0, 1.0)
    }

    /// Pack voltage as measured, V.
    pub fn pack_v(&self) -> f64 {
        if self.power_off {
            return 0.0;
        }
        let cells = match &self.model {
            Model::Circuit { cells, .. } => *cells,
            Model::Normalised { .. } => self.cells_reported,
        };
        self.cell_v() * cells * self.voltage_ratio
    }

    /// State of charge, 0–1.
    pub fn soc(&self) -> f64 {
        match &self.model {
            Model::Circuit { soc, .. } => *soc,
            Model::Normalised { used, .. } => 1.0 - *used,
        }
    }

    /// Applies `battery_low_capacity`: the circuit loses that share of its remaining charge
    /// at once and drains faster; the normalised model starts its discharge curve with
    /// hover time × ratio.
    pub fn start_low_capacity(&mut self, ratio: f64) {
        let r = ratio.clamp(1e-3, 1.0);
        if let Model::Circuit { soc, .. } = &mut self.model {
            *soc *= r;
        }
        self.drain = Drain::LowCapacity(r);
    }

    /// Applies `battery_custom_hover_time`: linear discharge of what is left over `minutes`.
    pub fn start_linear_drain(&mut self, minutes: f64) {
        let secs = (minutes * 60.0).max(1.0);
        self.drain = Drain::Linear {
            per_s: self.soc() / secs,
        };
    }

    /// Total current, A (circuit model; 0 for the normalised one).
    pub fn current_a(&self) -> f64 {
        match &self.model {
            Model::Circuit { current_a, .. } => *current_a,
            Model::Normalised { .. } => 0.0,
        }
    }
}

fn circuit(cells: f64, capacity_mah: f64, r_int: f64, soc0: f64, aux_a: f64) -> Model {
    let soc = soc0.clamp(0.0, 1.0);
    Model::Circuit {
        cells,
        capacity_c: (capacity_mah * 3.6).max(1.0),
        r_int_ohm: r_int.max(0.0),
        aux_a: aux_a.max(0.0),
        soc,
        current_a: 0.0,
        terminal_v: cells * ocv_cell_v(soc),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rflysim_curve_matches_its_polynomials_and_is_continuous_enough() {
        assert_eq!(rflysim_cell_v(0.0), 4.2);
        assert!((rflysim_cell_v(0.5) - 3.64).abs() < 1e-12);
        let d: f64 = 0.9;
        let expect = -48.0 * d.powi(3) + 89.6 * d * d - 55.08 * d + 14.716;
        assert!((rflysim_cell_v(0.9) - expect).abs() < 1e-12);
        // Piece joins: within 10 mV at 0.2 and 0.7.
        assert!((rflysim_cell_v(0.2) - rflysim_cell_v(0.2 + 1e-9)).abs() < 0.01);
        assert!((rflysim_cell_v(0.7 - 1e-9) - rflysim_cell_v(0.7)).abs() < 0.01);
    }

    #[test]
    fn ocv_falls_monotonically_with_discharge() {
        let mut prev = ocv_cell_v(1.0);
        assert_eq!(prev, 4.2);
        for k in (0..100).rev() {
            let v = ocv_cell_v(k as f64 / 100.0);
            assert!(v <= prev);
            prev = v;
        }
        assert_eq!(ocv_cell_v(0.0), 3.0);
    }

    #[test]
    fn normalised_battery_is_ideal_until_a_fault() {
        let model = BatteryModel::RflysimNormalised {
            hover_minutes: 18.0,
            hover_throttle: 0.609,
            aux_current_norm: 0.5,
        };
        let mut b = Battery::new(Some(&model), 200.0);
        for _ in 0..10_000 {
            b.advance(0.001, 0.6, 200.0);
        }
        assert_eq!(b.command_factor(), 1.0);
        assert_eq!(b.soc(), 1.0);
        b.start_linear_drain(1.0);
        for _ in 0..30_000 {
            b.advance(0.001, 0.6, 200.0);
        }
        assert!((b.soc() - 0.5).abs() < 1e-6);
        assert!((b.command_factor() - 3.64 / 4.2).abs() < 1e-6);
    }

    #[test]
    fn circuit_sags_under_load_and_drains_by_coulomb_counting() {
        let model = BatteryModel::EquivalentCircuit {
            cells: 4,
            capacity_mah: 1000.0,
            internal_resistance_ohm: 0.05,
            initial_soc: 1.0,
            aux_current_a: 0.0,
        };
        let mut b = Battery::new(Some(&model), 0.0);
        b.advance(0.001, 0.5, 160.0);
        let i = b.current_a();
        // 160 W shaft → 200 W electric at ~16.6 V → ~12 A; sag R·I.
        assert!((i - 200.0 / b.pack_v()).abs() < 1e-6 * i.max(1.0) + 1e-3);
        assert!(b.pack_v() < 16.8 && b.pack_v() > 16.8 - 0.05 * 13.0);
        // One hour at ~12 A would drain 12 Ah: after 60 s at that load, 12/60 Ah of 1 Ah used.
        for _ in 0..60_000 {
            b.advance(0.001, 0.5, 160.0);
        }
        assert!(b.soc() < 0.85 && b.soc() > 0.75, "soc {}", b.soc());
    }

    #[test]
    fn faults_cut_or_scale_the_command_factor() {
        let mut b = Battery::new(None, 200.0);
        b.advance(0.001, 0.5, 200.0);
        let f = b.command_factor();
        assert!(f > 0.9 && f < 1.0);
        b.voltage_ratio = 0.5;
        assert!((b.command_factor() - 0.5 * f).abs() < 1e-12);
        b.power_off = true;
        assert_eq!(b.command_factor(), 0.0);
        assert_eq!(b.pack_v(), 0.0);
    }
}
