//! A kind's named parameters: building a kind from `{kind, with: {…}}` as campaigns write it, and
//! reading or setting one numeric parameter by path (`gain`, `efficiency[0]`) as safety-margin
//! searches do. Both go through the kind's serde form, so a new kind needs no code here.

use super::kind::{FaultKind, KIND_NAMES};
use serde_json::{Map, Value};

/// Why `{kind, with}` does not make a kind.
#[derive(Debug, Clone, PartialEq)]
pub enum KindError {
    /// No kind of that name (`hint`: the closest name, if any is close).
    UnknownKind { hint: Option<&'static str> },
    /// `with` is not a mapping.
    NotAMapping,
    /// A given parameter the kind does not have (`hint`: the closest it has).
    UnknownParameter { name: String, hint: Option<String> },
    /// The parameters do not fit the kind (missing, wrong type).
    Bad(String),
}

impl FaultKind {
    /// The kind `kind` with the named parameters `with` (`None` or null: no parameters). Every
    /// given parameter must be one of the kind's, so a typo is not silently dropped.
    pub fn from_named(kind: &str, with: Option<&Value>) -> Result<FaultKind, KindError> {
        if !KIND_NAMES.contains(&kind) {
            return Err(KindError::UnknownKind {
                hint: crate::basics::yaml::closest(kind, KIND_NAMES.iter().copied()),
            });
        }
        let mut obj = match with {
            None | Some(Value::Null) => Map::new(),
            Some(Value::Object(m)) => m.clone(),
            Some(_) => return Err(KindError::NotAMapping),
        };
        let given: Vec<String> = obj.keys().cloned().collect();
        // A misspelt name is reported as unknown (with the closest the kind has) before the
        // kind is built, which would only say that the right name is missing.
        let names = parameter_names(kind);
        if let Some(g) = given.iter().find(|g| !names.contains(g)) {
            let hint = crate::basics::yaml::closest(g, names.iter().map(String::as_str))
                .map(str::to_string);
            return Err(KindError::UnknownParameter {
                name: g.clone(),
                hint,
            });
        }
        obj.insert("kind".into(), Value::String(kind.to_string()));
        let built = serde_json::from_value::<FaultKind>(Value::Object(obj))
            .map_err(|e| KindError::Bad(e.to_string()))?;
        let used: Vec<String> = match serde_json::to_value(&built) {
            Ok(Value::Object(m)) => m.keys().cloned().collect(),
            _ => vec![],
        };
        if let Some(g) = given.into_iter().find(|g| !used.contains(g)) {
            let hint = crate::basics::yaml::closest(
                &g,
                used.iter().map(String::as_str).filter(|u| *u != "kind"),
            )
            .map(str::to_string);
            return Err(KindError::UnknownParameter { name: g, hint });
        }
        Ok(built)
    }
}

/// Every parameter name kind `kind` can take (all its alternative forms), from the kinds'
/// JSON Schema, so the list cannot drift from the definitions.
pub fn parameter_names(kind: &str) -> Vec<String> {
    let schema = serde_json::to_value(schemars::schema_for!(FaultKind)).unwrap_or(Value::Null);
    let defs = schema.get("$defs").cloned().unwrap_or(Value::Null);
    let mut out = Vec::new();
    let variants = ["oneOf", "anyOf"]
        .iter()
        .filter_map(|k| schema.get(*k).and_then(Value::as_array))
        .flatten();
    for v in variants {
        let tag = v.pointer("/properties/kind");
        let is_kind = tag.is_some_and(|t| {
            t.get("const").and_then(Value::as_str) == Some(kind)
                || t.get("enum")
                    .and_then(Value::as_array)
                    .is_some_and(|e| e.iter().any(|x| x.as_str() == Some(kind)))
        });
        if is_kind {
            collect_properties(v, &defs, &mut out, 0);
        }
    }
    out.retain(|n| n != "kind");
    out.sort();
    out.dedup();
    out
}

fn collect_properties(v: &Value, defs: &Value, out: &mut Vec<String>, depth: usize) {
    if depth > 8 {
        return;
    }
    if let Some(props) = v.get("properties").and_then(Value::as_object) {
        out.extend(props.keys().cloned());
    }
    if let Some(r) = v.get("$ref").and_then(Value::as_str)
        && let Some(name) = r.strip_prefix("#/$defs/")
        && let Some(d) = defs.get(name)
    {
        collect_properties(d, defs, out, depth + 1);
    }
    for key in ["allOf", "anyOf", "oneOf"] {
        for sub in v.get(key).and_then(Value::as_array).into_iter().flatten() {
            collect_properties(sub, defs, out, depth + 1);
        }
    }
}

/// A parsed parameter path: `field` or `field[i]`.
fn parse_path(path: &str) -> Result<(&str, Option<usize>), String> {
    let bad =
        || format!("parameter `{path}`: expected a field name like `gain` or `efficiency[0]`");
    match path.split_once('[') {
        None if !path.is_empty() => Ok((path, None)),
        None => Err(bad()),
        Some((field, rest)) => {
            let idx = rest.strip_suffix(']').ok_or_else(bad)?;
            let i: usize = idx.trim().parse().map_err(|_| bad())?;
            if field.is_empty() {
                Err(bad())
            } else {
                Ok((field, Some(i)))
            }
        }
    }
}

/// Index of the first of `effects` (of the fault called `fault_name`) that has the parameter
/// `path` as a number.
pub fn effect_with(effects: &[FaultKind], fault_name: &str, path: &str) -> Result<usize, String> {
    let (field, idx) = parse_path(path)?;
    for (j, e) in effects.iter().enumerate() {
        let v = serde_json::to_value(e).map_err(|e| e.to_string())?;
        let slot = v.get(field).and_then(|x| match idx {
            None => Some(x),
            Some(i) => x.get(i),
        });
        if slot.is_some_and(Value::is_number) {
            return Ok(j);
        }
    }
    let kinds: Vec<&str> = effects.iter().map(|e| e.name()).collect();
    Err(format!(
        "parameter `{path}`: fault `{fault_name}` ({}) has no numeric parameter by that name{}",
        kinds.join(", "),
        if idx.is_none() {
            " (a list needs an index, e.g. `efficiency[0]` for motor 1)"
        } else {
            ""
        }
    ))
}

/// `kind` with the numeric parameter `path` set to `value`.
pub fn with_parameter(kind: &FaultKind, path: &str, value: f64) -> Result<FaultKind, String> {
    let (field, idx) = parse_path(path)?;
    let mut v = serde_json::to_value(kind).map_err(|e| e.to_string())?;
    let num = serde_json::Number::from_f64(value)
        .ok_or_else(|| format!("parameter value {value} is not finite"))?;
    let slot = v.get_mut(field).and_then(|x| match idx {
        None => Some(x),
        Some(i) => x.get_mut(i),
    });
    match slot {
        Some(s) => *s = Value::Number(num),
        None => return Err(format!("parameter `{path}` not found")),
    }
    serde_json::from_value(v).map_err(|e| format!("parameter `{path}` = {value}: {e}"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn a_kind_is_built_from_its_named_parameters() {
        let k = FaultKind::from_named("wind_constant", Some(&json!({"wind_ned_mps": [3, 4, 0]})));
        assert_eq!(
            k,
            Ok(FaultKind::WindConstant {
                wind_ned_mps: [3.0, 4.0, 0.0]
            })
        );
        assert_eq!(
            FaultKind::from_named("battery_power_off", None),
            Ok(FaultKind::BatteryPowerOff)
        );
    }

    #[test]
    fn unknown_kinds_and_parameters_are_named_with_a_hint() {
        assert_eq!(
            FaultKind::from_named("wind_gusts", None),
            Err(KindError::UnknownKind {
                hint: Some("wind_gust")
            })
        );
        assert_eq!(
            FaultKind::from_named("mag_noise", Some(&json!({"gian": 2, "gain": 1}))),
            Err(KindError::UnknownParameter {
                name: "gian".into(),
                hint: Some("gain".into())
            })
        );
        assert_eq!(
            FaultKind::from_named("mag_noise", Some(&json!([1]))),
            Err(KindError::NotAMapping)
        );
        assert!(matches!(
            FaultKind::from_named("mag_noise", None),
            Err(KindError::Bad(_))
        ));
    }

    #[test]
    fn a_misspelt_parameter_is_unknown_not_missing() {
        assert_eq!(
            FaultKind::from_named("motor_efficiency", Some(&json!({"efficency": [0.5]}))),
            Err(KindError::UnknownParameter {
                name: "efficency".into(),
                hint: Some("efficiency".into())
            })
        );
        // Every form of a kind counts (noise: gain, or mean + variance).
        assert_eq!(
            parameter_names("accel_noise"),
            vec!["gain".to_string(), "mean".into(), "variance".into()]
        );
    }

    #[test]
    fn a_parameter_is_found_and_set_by_path() {
        let effects = [
            FaultKind::BatteryPowerOff,
            FaultKind::MotorEfficiency {
                efficiency: vec![1.0, 1.0],
            },
        ];
        assert_eq!(effect_with(&effects, "f", "efficiency[1]"), Ok(1));
        let e = effect_with(&effects, "f", "efficiency").unwrap_err();
        assert!(e.contains("a list needs an index"), "{e}");
        assert!(effect_with(&effects, "f", "efficiency[").is_err());
        let set = with_parameter(&effects[1], "efficiency[1]", 0.25).unwrap();
        assert_eq!(
            set,
            FaultKind::MotorEfficiency {
                efficiency: vec![1.0, 0.25]
            }
        );
        assert!(with_parameter(&effects[1], "efficiency[1]", f64::NAN).is_err());
    }
}
