//! Safety assessment: the paper's quantitative safety math.
//!
//! * [`profust`]: the online failure-safety score and level of one flight (Eqs. 2–4),
//!   bit-exact with RflySim's reference implementation (`shared/spec/profust.md`).
//! * [`elos`]: crash probability (Eq. 5) and the equivalent level of safety / required MTBF
//!   (Eq. 6, Table VI).
//! * [`case`]: the assessment of one flown case (fault effect checks, FMEA ratings from
//!   `crate::results::fmea`, P_crash, required MTBF) from its trace and outcome.
//! * [`credibility`]: simulation credibility against real flight (Eq. 7, Table V).
//!
//! What happened in one flight (fall, status after the fault, mission completion) is computed
//! online by the flight stage (`crate::flight::outcome`); what the mission commanded at each
//! instant, which the default indicators score against, is `crate::mission::reference`.

pub mod case;
pub mod credibility;
pub mod elos;
pub mod plots;
pub mod profust;
