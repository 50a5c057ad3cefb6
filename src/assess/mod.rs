//! Safety assessment: the paper's quantitative safety math.
//!
//! * [`profust`]: the online failure-safety score and level of one flight (Eqs. 2–4),
//!   bit-exact with RflySim's reference implementation (`shared/spec/profust.md`).
//! * [`elos`]: crash probability (Eq. 5) and the equivalent level of safety / required MTBF
//!   (Eq. 6, Table VI).
//! * [`fmea`]: RPN, risk level and action priority of failure modes (Tables II–IV, VIII), on the
//!   paper's 1–5 scale or the AIAG-VDA 1–10 scale.
//! * [`credibility`]: simulation credibility against real flight (Eq. 7, Table V).
//! * [`outcome`]: what happened in one SIL flight (fall, fall velocity/energy, status after the
//!   fault, detection) and the profust indicator series, computed from the streamed trace.
//! * [`reference`]: what the mission commanded at each instant and the flight's deviation from
//!   it (what the default indicators score).

pub mod case;
pub mod credibility;
pub mod elos;
pub mod fmea;
pub mod gates;
pub mod outcome;
pub mod plots;
pub mod profust;
pub mod reference;
