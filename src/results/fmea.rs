//! FMEA: risk priority number, risk level and action priority of failure modes.
//!
//! Two rating scales are supported:
//!
//! * [`Scale::Paper`]: O, S, D on 1–5 (paper Table II), risk level from O and S (Table III) and
//!   action priority from S, O, D (Table IV in the reading of `shared/spec/safety-math.md` §3,
//!   which reproduces all 15 rows of Table VIII).
//! * [`Scale::AiagVda`]: O, S, D on 1–10 and the action priority table for DFMEA and PFMEA of
//!   the AIAG & VDA FMEA Handbook (1st edition, 2019). The handbook groups S into 9–10, 7–8, 4–6,
//!   2–3, 1; O into 8–10, 6–7, 4–5, 2–3, 1; D into 7–10, 5–6, 2–4, 1, and assigns H/M/L to each of
//!   the 100 band combinations; [`action_priority_aiag_vda`] encodes that table cell by cell
//!   (the FMEA-MSR table, which rates frequency and monitoring instead, is not covered). Table III
//!   is only defined on 1–5, so AIAG-VDA rows carry no risk level.
//!
//! The input is a CSV file `component,failure_mode,effect,o,s,d` read by a small RFC 4180
//! reader ([`parse_csv`]) that reports `LINE:COL` for every problem.

use serde::Serialize;
use std::fmt;

/// Rating scale of O, S and D.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Scale {
    /// 1–5, paper Tables II–IV.
    Paper,
    /// 1–10, AIAG & VDA FMEA Handbook (2019).
    AiagVda,
}

impl Scale {
    /// Highest rating of the scale.
    pub fn max_rating(self) -> u8 {
        match self {
            Scale::Paper => 5,
            Scale::AiagVda => 10,
        }
    }

    pub fn as_str(self) -> &'static str {
        match self {
            Scale::Paper => "paper",
            Scale::AiagVda => "aiag-vda",
        }
    }
}

/// Risk level of Table III: green (safe), yellow (danger), red (catastrophic).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
pub enum RiskLevel {
    G,
    Y,
    R,
}

/// Action priority: high, medium, low. Ordered so that `H` sorts first.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
pub enum ActionPriority {
    H,
    M,
    L,
}

impl fmt::Display for RiskLevel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{self:?}")
    }
}

impl fmt::Display for ActionPriority {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{self:?}")
    }
}

/// Risk priority number O × S × D.
pub fn rpn(o: u8, s: u8, d: u8) -> u32 {
    u32::from(o) * u32::from(s) * u32::from(d)
}

/// Risk level from occurrence and severity on the paper's 1–5 scale (Table III); `None` for a
/// rating outside 1–5.
pub fn risk_level(o: u8, s: u8) -> Option<RiskLevel> {
    use RiskLevel::{G, R, Y};
    // Rows O = 1..5, columns S = 1..5.
    const TABLE: [[RiskLevel; 5]; 5] = [
        [G, G, G, Y, Y],
        [G, G, Y, Y, R],
        [G, Y, Y, R, R],
        [Y, Y, R, R, R],
        [Y, Y, R, R, R],
    ];
    let row = TABLE.get(usize::from(o).checked_sub(1)?)?;
    row.get(usize::from(s).checked_sub(1)?).copied()
}

/// Action priority on the paper's 1–5 scale (Table IV as `safety-math.md` §3 reads it); `None`
/// for a rating outside 1–5.
pub fn action_priority_paper(s: u8, o: u8, d: u8) -> Option<ActionPriority> {
    use ActionPriority::{H, L, M};
    if ![s, o, d].iter().all(|r| (1..=5).contains(r)) {
        return None;
    }
    Some(match (s, o) {
        (1, _) => L,
        (2, 5) if d >= 4 => M,
        (2, _) => L,
        (3, 5) if d >= 4 => H,
        (3, 5) | (3, 4) => M,
        (3, 3) if d >= 3 => M,
        (3, _) => L,
        (4, 4..=5) => H,
        (4, 3) if d >= 3 => H,
        (4, 3) => M,
        (4, 2) if d >= 4 => M,
        (4, _) => L,
        (5, 3..=5) => H,
        (5, 2) if d >= 3 => H,
        (5, 2) => M,
        _ => L,
    })
}

/// Action priority on the AIAG-VDA 1–10 scale (handbook AP table for DFMEA/PFMEA); `None` for
/// a rating outside 1–10.
pub fn action_priority_aiag_vda(s: u8, o: u8, d: u8) -> Option<ActionPriority> {
    use ActionPriority::{H, L, M};
    if ![s, o, d].iter().all(|r| (1..=10).contains(r)) {
        return None;
    }
    let s_band = match s {
        9..=10 => 0,
        7..=8 => 1,
        4..=6 => 2,
        2..=3 => 3,
        _ => 4,
    };
    let o_band = match o {
        8..=10 => 0,
        6..=7 => 1,
        4..=5 => 2,
        2..=3 => 3,
        _ => 4,
    };
    let d_band = match d {
        7..=10 => 0,
        5..=6 => 1,
        2..=4 => 2,
        _ => 3,
    };
    // [S band][O band][D band]; bands run from the worst rating down, as the handbook prints them.
    const LOW: [[ActionPriority; 4]; 5] = [[L; 4]; 5];
    const TABLE: [[[ActionPriority; 4]; 5]; 5] = [
        // S 9–10
        [
            [H, H, H, H],
            [H, H, H, H],
            [H, H, H, M],
            [H, M, L, L],
            [L, L, L, L],
        ],
        // S 7–8
        [
            [H, H, H, H],
            [H, H, H, M],
            [H, M, M, M],
            [M, M, L, L],
            [L, L, L, L],
        ],
        // S 4–6
        [
            [H, H, M, M],
            [M, M, M, L],
            [M, L, L, L],
            [L, L, L, L],
            [L, L, L, L],
        ],
        // S 2–3
        [
            [M, M, L, L],
            [L, L, L, L],
            [L, L, L, L],
            [L, L, L, L],
            [L, L, L, L],
        ],
        // S 1
        LOW,
    ];
    Some(TABLE[s_band][o_band][d_band])
}

/// Action priority on the given scale.
pub fn action_priority(scale: Scale, s: u8, o: u8, d: u8) -> Option<ActionPriority> {
    match scale {
        Scale::Paper => action_priority_paper(s, o, d),
        Scale::AiagVda => action_priority_aiag_vda(s, o, d),
    }
}

/// What a simulated flight showed after the fault was injected.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FlightOutcome {
    /// No visible effect.
    Unaffected,
    /// Performance degraded but the mission continued.
    DegradedMissionKept,
    /// The mission was lost (not all function).
    MissionLost,
    /// Function lost, but a failsafe hovered or landed without ground harm.
    FailsafeNoHarm,
    /// Crash, damage or casualties.
    Crash,
}

/// Severity (paper scale, Table II) of an observed outcome: crash → 5, failsafe without harm
/// → 4, mission lost → 3, degraded but mission kept → 2, unaffected → 1.
pub fn severity_from_outcome(outcome: FlightOutcome) -> u8 {
    match outcome {
        FlightOutcome::Unaffected => 1,
        FlightOutcome::DegradedMissionKept => 2,
        FlightOutcome::MissionLost => 3,
        FlightOutcome::FailsafeNoHarm => 4,
        FlightOutcome::Crash => 5,
    }
}

/// The one spelling of a component in FMEA rows — `Motor`, `Propeller`, `Battery`, `Payload`,
/// `Environment`, `IMU`, `Magnetometer`, `Barometer`, `GPS`, `Link`, as the shipped catalogs
/// write them. A name that is one of them in another case or a sensor or fault-kind name
/// (`motor`, `accel`, `gps_noise`, `wind_gust`) gets that spelling; any other name is kept.
pub fn component_name(raw: &str) -> String {
    let k = raw.trim().to_ascii_lowercase().replace([' ', '-'], "_");
    let starts = |p: &[&str]| p.iter().any(|p| k == *p || k.starts_with(&format!("{p}_")));
    let name = if starts(&["motor", "esc"]) {
        "Motor"
    } else if starts(&["propeller", "prop"]) {
        "Propeller"
    } else if starts(&["battery", "power"]) {
        "Battery"
    } else if starts(&["payload", "load"]) {
        "Payload"
    } else if starts(&["environment", "wind", "airspeed", "turbulence"]) {
        "Environment"
    } else if starts(&["imu", "accel", "accelerometer", "gyro", "gyroscope"]) {
        "IMU"
    } else if starts(&["mag", "magnetometer", "compass"]) {
        "Magnetometer"
    } else if starts(&["baro", "barometer"]) {
        "Barometer"
    } else if starts(&["gps", "gnss"]) {
        "GPS"
    } else if starts(&["link", "telemetry", "datalink"]) {
        "Link"
    } else {
        return raw.trim().to_string();
    };
    name.to_string()
}

/// Detection (paper scale, Table II) from whether the flight controller detected the fault:
/// detected → 1 (almost certain), not detected → 5 (remote).
pub fn detection_from_autopilot(detected: bool) -> u8 {
    if detected { 1 } else { 5 }
}

/// One failure mode with its ratings.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct FailureMode {
    pub component: String,
    pub failure_mode: String,
    pub effect: String,
    pub o: u8,
    pub s: u8,
    pub d: u8,
}

/// A rated failure mode.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct FmeaRow {
    #[serde(flatten)]
    pub mode: FailureMode,
    pub rpn: u32,
    /// Table III risk level (paper scale only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub risk_level: Option<RiskLevel>,
    pub action_priority: ActionPriority,
}

/// A rating outside the scale.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{component} / {failure_mode}: rating {value} of {rating} is outside 1–{max}")]
pub struct RatingError {
    pub component: String,
    pub failure_mode: String,
    pub rating: &'static str,
    pub value: u8,
    pub max: u8,
}

/// Rates one failure mode.
pub fn rate(scale: Scale, mode: FailureMode) -> Result<FmeaRow, RatingError> {
    let max = scale.max_rating();
    for (rating, value) in [("o", mode.o), ("s", mode.s), ("d", mode.d)] {
        if !(1..=max).contains(&value) {
            return Err(RatingError {
                component: mode.component.clone(),
                failure_mode: mode.failure_mode.clone(),
                rating,
                value,
                max,
            });
        }
    }
    let risk_level = match scale {
        Scale::Paper => risk_level(mode.o, mode.s),
        Scale::AiagVda => None,
    };
    // Every rating is within the scale here, so the table has a cell for it.
    let action_priority =
        action_priority(scale, mode.s, mode.o, mode.d).unwrap_or(ActionPriority::H);
    Ok(FmeaRow {
        rpn: rpn(mode.o, mode.s, mode.d),
        risk_level,
        action_priority,
        mode,
    })
}

/// Rates every failure mode and sorts by action priority (H first), then RPN (highest first);
/// rows that tie keep their input order.
pub fn rate_all(scale: Scale, modes: Vec<FailureMode>) -> Result<Vec<FmeaRow>, RatingError> {
    let mut rows = modes
        .into_iter()
        .map(|m| rate(scale, m))
        .collect::<Result<Vec<_>, _>>()?;
    rows.sort_by(|a, b| {
        a.action_priority
            .cmp(&b.action_priority)
            .then(b.rpn.cmp(&a.rpn))
    });
    Ok(rows)
}

// ---------------------------------------------------------------------------------------------
// CSV input.

/// A problem in a CSV text at a 1-based line and column.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{line}:{col}: {message}")]
pub struct CsvError {
    pub line: usize,
    pub col: usize,
    pub message: String,
}

impl CsvError {
    fn new(line: usize, col: usize, message: impl Into<String>) -> Self {
        CsvError {
            line,
            col,
            message: message.into(),
        }
    }
}

/// One CSV field and where it starts.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CsvField {
    pub value: String,
    pub line: usize,
    pub col: usize,
}

/// Character cursor that tracks the line and column of the next character.
struct Cursor<'a> {
    chars: std::iter::Peekable<std::str::Chars<'a>>,
    line: usize,
    col: usize,
}

impl Cursor<'_> {
    fn peek(&mut self) -> Option<char> {
        self.chars.peek().copied()
    }

    fn next(&mut self) -> Option<char> {
        let c = self.chars.next()?;
        match c {
            '\n' => {
                self.line += 1;
                self.col = 1;
            }
            // A lone CR ends a line too; CR LF counts once (at the LF).
            '\r' if self.peek() != Some('\n') => {
                self.line += 1;
                self.col = 1;
            }
            '\r' => {}
            _ => self.col += 1,
        }
        Some(c)
    }
}

fn is_record_end(c: Option<char>) -> bool {
    matches!(c, None | Some('\n') | Some('\r'))
}

/// Parses RFC 4180 CSV: comma-separated fields, optionally in double quotes (which may hold
/// commas, line breaks and doubled quotes `""`), records ending in LF or CR LF. Blank lines
/// are skipped; a leading byte-order mark is ignored.
pub fn parse_csv(text: &str) -> Result<Vec<Vec<CsvField>>, CsvError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut cur = Cursor {
        chars: text.chars().peekable(),
        line: 1,
        col: 1,
    };
    let mut records = Vec::new();
    while cur.peek().is_some() {
        let mut record = Vec::new();
        let mut quoted_any = false;
        loop {
            let (line, col) = (cur.line, cur.col);
            let mut value = String::new();
            if cur.peek() == Some('"') {
                quoted_any = true;
                cur.next();
                loop {
                    match cur.next() {
                        None => {
                            return Err(CsvError::new(
                                line,
                                col,
                                "unterminated quoted field: expected a closing `\"`",
                            ));
                        }
                        Some('"') if cur.peek() == Some('"') => {
                            cur.next();
                            value.push('"');
                        }
                        Some('"') => break,
                        Some(c) => value.push(c),
                    }
                }
                if !(is_record_end(cur.peek()) || cur.peek() == Some(',')) {
                    let found = cur.peek().unwrap_or(' ');
                    return Err(CsvError::new(
                        cur.line,
                        cur.col,
                        format!(
                            "expected `,` or the end of the line after a closing quote, found `{found}`"
                        ),
                    ));
                }
            } else {
                while !(is_record_end(cur.peek()) || cur.peek() == Some(',')) {
                    match cur.next() {
                        Some('"') => {
                            return Err(CsvError::new(
                                cur.line,
                                cur.col - 1,
                                "`\"` inside an unquoted field: quote the whole field and double the inner quotes",
                            ));
                        }
                        Some(c) => value.push(c),
                        None => break,
                    }
                }
            }
            record.push(CsvField { value, line, col });
            match cur.next() {
                Some(',') => continue,
                Some('\r') => {
                    if cur.peek() == Some('\n') {
                        cur.next();
                    }
                    break;
                }
                _ => break,
            }
        }
        let blank = !quoted_any && record.len() == 1 && record[0].value.trim().is_empty();
        if !blank {
            records.push(record);
        }
    }
    Ok(records)
}

/// The required CSV columns, in the documented order.
pub const COLUMNS: [&str; 6] = ["component", "failure_mode", "effect", "o", "s", "d"];

/// Columns of rflysat's own `fmea.csv` that are worked out from the ratings (or say where they
/// came from): accepted on input and recomputed, so a run's `fmea.csv` with edited ratings can
/// be rated again (`rflysat fmea --input OUT/fmea.csv`).
pub const DERIVED_COLUMNS: [&str; 7] = [
    "rpn",
    "risk_level",
    "action_priority",
    "scale",
    "o_source",
    "d_source",
    "cases",
];

/// Column index in [`COLUMNS`] of a header name (case-insensitive; `effects`, the name in
/// rflysat's own `fmea.csv`, is `effect`).
fn column_of(name: &str) -> Option<usize> {
    let name = if name == "effects" { "effect" } else { name };
    COLUMNS.iter().position(|c| *c == name)
}

/// Reads failure modes from CSV text with a header naming the six [`COLUMNS`] (in any order,
/// case-insensitive; rflysat's own `fmea.csv` reads as it is: its `effects` column is the
/// effect, its [`DERIVED_COLUMNS`] are ignored). Ratings must be integers on the scale. Every
/// problem is reported.
pub fn read_failure_modes(text: &str, scale: Scale) -> Result<Vec<FailureMode>, Vec<CsvError>> {
    let records = parse_csv(text).map_err(|e| vec![e])?;
    let Some((header, rows)) = records.split_first() else {
        return Err(vec![CsvError::new(
            1,
            1,
            format!("expected a header line `{}`", COLUMNS.join(",")),
        )]);
    };
    let mut position = [usize::MAX; 6];
    let mut errors = Vec::new();
    for (i, field) in header.iter().enumerate() {
        let name = field.value.trim().to_ascii_lowercase();
        match column_of(&name) {
            None if DERIVED_COLUMNS.contains(&name.as_str()) => {}
            Some(k) if position[k] == usize::MAX => position[k] = i,
            Some(_) => errors.push(CsvError::new(
                field.line,
                field.col,
                format!("duplicate column `{name}`"),
            )),
            None => errors.push(CsvError::new(
                field.line,
                field.col,
                format!(
                    "unknown column `{}`: expected the columns {}",
                    field.value,
                    COLUMNS.join(",")
                ),
            )),
        }
    }
    for (k, &p) in position.iter().enumerate() {
        if p == usize::MAX {
            errors.push(CsvError::new(
                header[0].line,
                1,
                format!(
                    "missing column `{}`: expected the columns {}",
                    COLUMNS[k],
                    COLUMNS.join(",")
                ),
            ));
        }
    }
    if !errors.is_empty() {
        return Err(errors);
    }

    let max = scale.max_rating();
    let mut modes = Vec::with_capacity(rows.len());
    for row in rows {
        if row.len() != header.len() {
            let at = row.last().map_or((row[0].line, 1), |f| (f.line, f.col));
            errors.push(CsvError::new(
                at.0,
                at.1,
                format!("expected {} fields, found {}", header.len(), row.len()),
            ));
            continue;
        }
        let text = |k: usize| row[position[k]].value.clone();
        let mut rating = |k: usize| -> u8 {
            let f = &row[position[k]];
            match f.value.trim().parse::<u8>() {
                Ok(v) if (1..=max).contains(&v) => v,
                _ => {
                    errors.push(CsvError::new(
                        f.line,
                        f.col,
                        format!(
                            "{} = `{}`: expected an integer rating from 1 to {max} ({} scale)",
                            COLUMNS[k],
                            f.value,
                            scale.as_str()
                        ),
                    ));
                    0
                }
            }
        };
        let (o, s, d) = (rating(3), rating(4), rating(5));
        modes.push(FailureMode {
            component: text(0),
            failure_mode: text(1),
            effect: text(2),
            o,
            s,
            d,
        });
    }
    if errors.is_empty() {
        Ok(modes)
    } else {
        Err(errors)
    }
}

#[cfg(test)]
mod component_tests {
    use super::component_name;

    #[test]
    fn components_get_one_spelling_whatever_names_them() {
        for (raw, want) in [
            ("motor", "Motor"),
            ("motor_efficiency", "Motor"),
            ("Motor", "Motor"),
            ("accel", "IMU"),
            ("gyro_bias", "IMU"),
            ("imu", "IMU"),
            ("gps_degraded", "GPS"),
            ("wind_gust", "Environment"),
            ("link_loss", "Link"),
            ("battery_low_voltage", "Battery"),
            ("Flight controller", "Flight controller"),
        ] {
            assert_eq!(component_name(raw), want, "{raw}");
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn values(records: &[Vec<CsvField>]) -> Vec<Vec<&str>> {
        records
            .iter()
            .map(|r| r.iter().map(|f| f.value.as_str()).collect())
            .collect()
    }

    #[test]
    fn quoted_fields_may_hold_commas_quotes_and_line_breaks() {
        let r = parse_csv("a,\"b, c\",\"say \"\"hi\"\"\"\r\n\"multi\nline\",,x\n").unwrap();
        assert_eq!(
            values(&r),
            vec![
                vec!["a", "b, c", "say \"hi\""],
                vec!["multi\nline", "", "x"]
            ]
        );
        assert_eq!((r[1][2].line, r[1][2].col), (3, 8));
    }

    #[test]
    fn blank_lines_are_skipped_and_a_missing_final_newline_is_fine() {
        let r = parse_csv("\u{feff}a,b\n\n1,2").unwrap();
        assert_eq!(values(&r), vec![vec!["a", "b"], vec!["1", "2"]]);
    }

    #[test]
    fn an_unterminated_quote_is_reported_where_it_opens() {
        let e = parse_csv("a,b\n1,\"oops\n").unwrap_err();
        assert_eq!((e.line, e.col), (2, 3));
    }

    #[test]
    fn text_after_a_closing_quote_is_an_error() {
        let e = parse_csv("\"a\"b,c\n").unwrap_err();
        assert_eq!((e.line, e.col), (1, 4));
    }

    #[test]
    fn a_rating_off_the_scale_is_reported_at_its_field() {
        let csv = "component,failure_mode,effect,o,s,d\nmotor,stop,crash,3,6,4\n";
        let e = read_failure_modes(csv, Scale::Paper).unwrap_err();
        assert_eq!((e[0].line, e[0].col), (2, 20));
        assert!(read_failure_modes(csv, Scale::AiagVda).is_ok());
    }

    #[test]
    fn a_missing_column_is_named() {
        let e =
            read_failure_modes("component,failure_mode,effect,o,s\n", Scale::Paper).unwrap_err();
        assert!(
            e[0].message.contains("missing column `d`"),
            "{}",
            e[0].message
        );
    }
}
