//! A session's own checks (`"expect"`): what its recording must show, on one logged entity path
//! (a scalar series) or in the event log, stated by the user and checked by `decant test`
//! against the recording read back. Plain data in, plain outcomes out: the series are given as
//! frame → value maps, and a frame's time is frame / frame rate (the `sim_time` timeline).

use std::collections::BTreeMap;

use serde::Deserialize;

use crate::input::{InputError, num};

/// One check as written in the session file.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawExpect {
    name: String,
    #[serde(default)]
    path: Option<String>,
    #[serde(default)]
    event: Option<String>,
    #[serde(default)]
    at: Option<serde_json::Value>,
    #[serde(default)]
    frame: Option<u64>,
    #[serde(default)]
    during: Option<[f64; 2]>,
    #[serde(default)]
    always: Option<bool>,
    #[serde(default)]
    near: Option<f64>,
    #[serde(default)]
    within: Option<f64>,
    #[serde(default)]
    min: Option<f64>,
    #[serde(default)]
    max: Option<f64>,
    #[serde(default)]
    between: Option<[f64; 2]>,
    #[serde(default)]
    never: Option<bool>,
    #[serde(default)]
    count: Option<u64>,
}

/// When a value check looks.
#[derive(Clone, Debug, PartialEq)]
pub enum When {
    /// The value logged at or before this `sim_time`, s.
    At(f64),
    /// The last value logged.
    End,
    /// The value logged at or before this frame.
    Frame(u64),
    /// Every value logged from t0 to t1 s.
    During(f64, f64),
    /// Every value logged.
    Always,
}

/// What an event check asks.
#[derive(Clone, Debug, PartialEq)]
pub enum Occurs {
    /// It first happens between t0 and t1 s.
    Between(f64, f64),
    /// It never happens.
    Never,
    /// It happens this many times.
    Count(u64),
}

/// A validated check.
#[derive(Clone, Debug, PartialEq)]
pub enum Check {
    /// A scalar series' values at some times within bounds.
    Value {
        /// Entity path, without the leading slash.
        path: String,
        /// When.
        when: When,
        /// `near` and `within`.
        near: Option<(f64, f64)>,
        /// Least value allowed.
        min: Option<f64>,
        /// Largest value allowed.
        max: Option<f64>,
    },
    /// An event line containing `text`.
    Event {
        /// Text the event contains.
        text: String,
        /// When and how often.
        occurs: Occurs,
    },
}

/// A named check.
#[derive(Clone, Debug, PartialEq)]
pub struct Expectation {
    /// Its name, as `decant test` prints it.
    pub name: String,
    /// What it checks.
    pub check: Check,
}

/// The outcome of one check against a recording.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Outcome {
    /// The check's name.
    pub name: String,
    /// Whether it holds.
    pub passed: bool,
    /// What was seen: the value and where and when it broke the check, or what held.
    pub detail: String,
}

/// The liquid accounting's series, `plots/liquid/{name}`, logged every frame (the entity
/// contract in README.md; the recorder logs these and checks are held to them).
pub const LIQUID_SERIES: [&str; 5] = ["supplied", "held", "airborne", "drained", "conservation_error"];

/// Each vessel's own series, `plots/vessels/{id}/{name}`, with their units (`displaced` only
/// where a vessel can be dipped, `head` and `outflow_rate` only for a weir's outflow).
pub const VESSEL_SERIES: [(&str, &str); 7] = [
    ("volume", "cc"),
    ("fill", "held ÷ capacity"),
    ("height", "cm"),
    ("max_volume", "cc"),
    ("displaced", "cc"),
    ("head", "cm"),
    ("outflow_rate", "cc/s"),
];

/// The scalar entity paths a session's recording can hold, for checking paths against.
pub fn loggable_paths(vessel_ids: &[String]) -> Vec<String> {
    let mut paths: Vec<String> = LIQUID_SERIES
        .iter()
        .map(|s| format!("plots/liquid/{s}"))
        .chain(["plots/particles/airborne".to_string(), "plots/particles/logged".to_string()])
        .collect();
    for id in vessel_ids {
        for (q, _) in VESSEL_SERIES {
            paths.push(format!("plots/vessels/{id}/{q}"));
        }
    }
    paths
}

/// Whether `path` names a scalar series a session of these vessels can log: one of
/// [`loggable_paths`], or a deeper series of a vessel (its bodies, its acceleration), the uphold
/// solver's or a table's.
fn known(path: &str, vessel_ids: &[String]) -> bool {
    let under = |prefix: &str| {
        vessel_ids.iter().any(|id| {
            path.strip_prefix(prefix).and_then(|r| r.strip_prefix(id.as_str())).is_some_and(|r| r.starts_with('/'))
        })
    };
    loggable_paths(vessel_ids).iter().any(|p| p == path)
        || under("plots/vessels/")
        || under("solver/uphold/")
        || under("lut/")
}

/// Validate the raw checks of the session at `file` with these vessels; an error names the check
/// (`expect[k]`), the field and the fix.
pub fn validate(
    raw: Vec<RawExpect>,
    vessel_ids: &[String],
    file: &std::path::Path,
) -> Result<Vec<Expectation>, InputError> {
    let mut out: Vec<Expectation> = Vec::with_capacity(raw.len());
    for (k, r) in raw.into_iter().enumerate() {
        let err = |field: &str, problem: String, fix: String| {
            InputError::new(Some(file), format!("expect[{k}].{field}"), problem, fix)
        };
        if r.name.trim().is_empty() {
            return Err(err("name", "is empty".into(), "name the check (decant test prints it)".into()));
        }
        if out.iter().any(|e| e.name == r.name) {
            return Err(err("name", format!("`{}` names two checks", r.name), "give each check its own name".into()));
        }
        let finite = |field: &str, x: f64| {
            if x.is_finite() {
                Ok(())
            } else {
                Err(err(field, format!("{} is not a number", num(x)), "give a finite number".into()))
            }
        };
        let interval = |field: &str, [a, b]: [f64; 2]| {
            finite(field, a)?;
            finite(field, b)?;
            if a > b {
                return Err(err(
                    field,
                    format!("[{a}, {b}] runs backwards"),
                    "give [from, to] with from ≤ to, in s".into(),
                ));
            }
            Ok((a, b))
        };
        let check = match (r.path, r.event) {
            (Some(_), Some(_)) => {
                return Err(err(
                    "event",
                    "a check has both `path` and `event`".into(),
                    "check one thing: split it in two".into(),
                ));
            }
            (None, None) => {
                return Err(err(
                    "path",
                    "the check names neither a `path` nor an `event`".into(),
                    "give `path` (a logged series, e.g. plots/vessels/cup/volume) or `event` (text an event contains)"
                        .into(),
                ));
            }
            (Some(path), None) => {
                let path = path.trim_start_matches('/').to_string();
                if !known(&path, vessel_ids) {
                    return Err(err(
                        "path",
                        format!("`{path}` is not a series this session logs"),
                        format!("use one of: {}", loggable_paths(vessel_ids).join(", ")),
                    ));
                }
                for (field, set) in
                    [("between", r.between.is_some()), ("never", r.never.is_some()), ("count", r.count.is_some())]
                {
                    if set {
                        return Err(err(
                            field,
                            "applies to an `event` check".into(),
                            "use near/within, min or max on a path".into(),
                        ));
                    }
                }
                let whens = [r.at.is_some(), r.frame.is_some(), r.during.is_some(), r.always == Some(true)];
                if whens.iter().filter(|w| **w).count() != 1 {
                    return Err(err(
                        "at",
                        "a value check needs exactly one of `at`, `frame`, `during` and `always`".into(),
                        "say when: \"at\": seconds or \"end\", \"frame\": n, \"during\": [t0, t1] or \"always\": true"
                            .into(),
                    ));
                }
                let when = if let Some(at) = &r.at {
                    match at {
                        serde_json::Value::String(s) if s == "end" => When::End,
                        serde_json::Value::Number(n) => {
                            let t = n.as_f64().unwrap_or(f64::NAN);
                            finite("at", t)?;
                            When::At(t)
                        }
                        other => {
                            return Err(err(
                                "at",
                                format!("{other} is not a time"),
                                "give seconds of sim_time or \"end\"".into(),
                            ));
                        }
                    }
                } else if let Some(f) = r.frame {
                    When::Frame(f)
                } else if let Some(d) = r.during {
                    let (a, b) = interval("during", d)?;
                    When::During(a, b)
                } else {
                    When::Always
                };
                let near = match (r.near, r.within) {
                    (Some(n), Some(w)) => {
                        finite("near", n)?;
                        finite("within", w)?;
                        if w < 0.0 {
                            return Err(err("within", format!("{w} is negative"), "give a tolerance ≥ 0".into()));
                        }
                        Some((n, w))
                    }
                    (Some(_), None) => {
                        return Err(err(
                            "within",
                            "`near` needs `within`".into(),
                            "give the tolerance, e.g. \"within\": 0.1".into(),
                        ));
                    }
                    (None, Some(_)) => {
                        return Err(err("near", "`within` needs `near`".into(), "give the value it is near".into()));
                    }
                    (None, None) => None,
                };
                for (field, x) in [("min", r.min), ("max", r.max)] {
                    if let Some(x) = x {
                        finite(field, x)?;
                    }
                }
                if near.is_none() && r.min.is_none() && r.max.is_none() {
                    return Err(err(
                        "near",
                        "the check sets no bound".into(),
                        "give near with within, min, or max".into(),
                    ));
                }
                Check::Value { path, when, near, min: r.min, max: r.max }
            }
            (None, Some(text)) => {
                if text.is_empty() {
                    return Err(err(
                        "event",
                        "is empty".into(),
                        "give text the event contains, e.g. \"cup: spill start\"".into(),
                    ));
                }
                for (field, set) in [
                    ("at", r.at.is_some()),
                    ("frame", r.frame.is_some()),
                    ("during", r.during.is_some()),
                    ("always", r.always.is_some()),
                    ("near", r.near.is_some()),
                    ("within", r.within.is_some()),
                    ("min", r.min.is_some()),
                    ("max", r.max.is_some()),
                ] {
                    if set {
                        return Err(err(
                            field,
                            "applies to a `path` check".into(),
                            "use between, never or count on an event".into(),
                        ));
                    }
                }
                let set = [r.between.is_some(), r.never == Some(true), r.count.is_some()];
                if set.iter().filter(|s| **s).count() != 1 {
                    return Err(err(
                        "between",
                        "an event check needs exactly one of `between`, `never` and `count`".into(),
                        "say \"between\": [t0, t1] (when it first happens), \"never\": true or \"count\": n".into(),
                    ));
                }
                let occurs = if let Some(b) = r.between {
                    let (a, b) = interval("between", b)?;
                    Occurs::Between(a, b)
                } else if let Some(n) = r.count {
                    Occurs::Count(n)
                } else {
                    Occurs::Never
                };
                Check::Event { text, occurs }
            }
        };
        out.push(Expectation { name: r.name, check });
    }
    Ok(out)
}

/// What a check reads: scalar series by entity path (frame → value) and the event lines
/// (frame, text), with the frame rate that turns frames into `sim_time`.
pub struct Recorded<'a> {
    /// Scalar series.
    pub scalars: &'a BTreeMap<String, BTreeMap<i64, f64>>,
    /// Event lines in order: (frame, text).
    pub events: Vec<(i64, &'a str)>,
    /// Frames per second.
    pub frame_rate: f64,
}

/// Check `e` against what was recorded.
pub fn evaluate(e: &Expectation, rec: &Recorded) -> Outcome {
    let time = |f: i64| f as f64 / rec.frame_rate;
    let (passed, detail) = match &e.check {
        Check::Value { path, when, near, min, max } => match rec.scalars.get(path) {
            None => (false, format!("{path} was not logged")),
            Some(series) => {
                let picked: Vec<(i64, f64)> = match when {
                    When::At(t) => series
                        .range(..=(t * rec.frame_rate + 1e-9).floor() as i64)
                        .next_back()
                        .map(|(f, v)| (*f, *v))
                        .into_iter()
                        .collect(),
                    When::End => series.iter().next_back().map(|(f, v)| (*f, *v)).into_iter().collect(),
                    When::Frame(n) => {
                        series.range(..=*n as i64).next_back().map(|(f, v)| (*f, *v)).into_iter().collect()
                    }
                    When::During(a, b) => series
                        .iter()
                        .filter(|(f, _)| time(**f) >= a - 1e-9 && time(**f) <= b + 1e-9)
                        .map(|(f, v)| (*f, *v))
                        .collect(),
                    When::Always => series.iter().map(|(f, v)| (*f, *v)).collect(),
                };
                let bad = |v: f64| {
                    let mut why = Vec::new();
                    if let Some((n, w)) = near
                        && ((v - n).abs() > *w || v.is_nan())
                    {
                        why.push(format!("not within {w} of {n}"));
                    }
                    if let Some(m) = min
                        && (v < *m || v.is_nan())
                    {
                        why.push(format!("below {m}"));
                    }
                    if let Some(m) = max
                        && (v > *m || v.is_nan())
                    {
                        why.push(format!("above {m}"));
                    }
                    why
                };
                if picked.is_empty() {
                    (false, format!("{path} has no value logged {}", describe(when)))
                } else if let Some((f, v, why)) =
                    picked.iter().map(|(f, v)| (*f, *v, bad(*v))).find(|x| !x.2.is_empty())
                {
                    (false, format!("{path} = {v} at frame {f} (t = {:.4} s): {}", time(f), why.join(", ")))
                } else {
                    let (lo, hi) =
                        picked.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), (_, v)| (a.min(*v), b.max(*v)));
                    if picked.len() == 1 {
                        (true, format!("{path} = {lo} at frame {}", picked[0].0))
                    } else {
                        (true, format!("{path} from {lo} to {hi} over {} frames", picked.len()))
                    }
                }
            }
        },
        Check::Event { text, occurs } => {
            let hits: Vec<(i64, &str)> =
                rec.events.iter().filter(|(_, t)| t.contains(text.as_str())).copied().collect();
            match occurs {
                Occurs::Never => match hits.first() {
                    None => (true, format!("no event contains `{text}`")),
                    Some((f, t)) => (false, format!("`{t}` at frame {f} (t = {:.4} s)", time(*f))),
                },
                Occurs::Count(n) => {
                    (hits.len() as u64 == *n, format!("{} events contain `{text}` (expected {n})", hits.len()))
                }
                Occurs::Between(a, b) => match hits.first() {
                    None => (false, format!("no event contains `{text}`")),
                    Some((f, t)) => {
                        let at = time(*f);
                        (
                            at >= a - 1e-9 && at <= b + 1e-9,
                            format!("first `{t}` at t = {at:.4} s (frame {f}), expected between {a} and {b} s"),
                        )
                    }
                },
            }
        }
    };
    Outcome { name: e.name.clone(), passed, detail }
}

fn describe(when: &When) -> String {
    match when {
        When::At(t) => format!("at or before {t} s"),
        When::End => "at all".into(),
        When::Frame(n) => format!("at or before frame {n}"),
        When::During(a, b) => format!("from {a} to {b} s"),
        When::Always => "at all".into(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn one(json: &str) -> Expectation {
        let raw: RawExpect = serde_json::from_str(json).unwrap();
        validate(vec![raw], &["cup".to_string()], std::path::Path::new("s.json")).unwrap().remove(0)
    }

    #[test]
    fn a_check_reads_the_value_at_or_before_its_time_and_every_value_in_its_window() {
        // At 24 frames per second: 1 at frame 0, 2 at frame 24 (1 s), 3 at frame 48 (2 s).
        let series: BTreeMap<i64, f64> = [(0, 1.0), (24, 2.0), (48, 3.0)].into();
        let scalars: BTreeMap<String, BTreeMap<i64, f64>> = [("plots/vessels/cup/volume".to_string(), series)].into();
        let events = vec![(30, "cup: spill start"), (60, "cup: spill start")];
        let rec = Recorded { scalars: &scalars, events, frame_rate: 24.0 };
        let holds = |json: &str| evaluate(&one(json), &rec).passed;
        let path = r#""name": "x", "path": "plots/vessels/cup/volume""#;
        assert!(holds(&format!(r#"{{{path}, "at": 0.99, "near": 1, "within": 0}}"#)));
        assert!(holds(&format!(r#"{{{path}, "at": 1.0, "near": 2, "within": 0}}"#)));
        assert!(holds(&format!(r#"{{{path}, "at": "end", "min": 3, "max": 3}}"#)));
        assert!(holds(&format!(r#"{{{path}, "frame": 47, "near": 2, "within": 0}}"#)));
        assert!(holds(&format!(r#"{{{path}, "during": [0.5, 2.0], "min": 2}}"#)));
        assert!(!holds(&format!(r#"{{{path}, "during": [0.0, 2.0], "min": 2}}"#)));
        assert!(!holds(&format!(r#"{{{path}, "always": true, "max": 2.5}}"#)));
        assert!(!holds(&format!(r#"{{{path}, "at": -1, "min": 0}}"#)), "nothing logged before 0 s");
        let failed = evaluate(&one(&format!(r#"{{{path}, "always": true, "max": 2.5}}"#)), &rec);
        assert!(failed.detail.contains("= 3 at frame 48") && failed.detail.contains("above 2.5"), "{}", failed.detail);
        // Events: the first occurrence's time, none, or how many.
        assert!(holds(r#"{"name": "e", "event": "spill start", "between": [1.2, 1.3]}"#));
        assert!(!holds(r#"{"name": "e", "event": "spill start", "between": [2.0, 3.0]}"#));
        assert!(holds(r#"{"name": "e", "event": "spill start", "count": 2}"#));
        assert!(holds(r#"{"name": "e", "event": "catch", "never": true}"#));
        assert!(!holds(r#"{"name": "e", "event": "spill", "never": true}"#));
        // A series the recording lacks fails, saying so.
        assert!(!holds(r#"{"name": "x", "path": "plots/vessels/cup/height", "at": 0, "min": 0}"#));
    }

    #[test]
    fn a_malformed_check_names_its_field_and_the_fix() {
        let bad = |json: &str| {
            let raw: RawExpect = serde_json::from_str(json).unwrap();
            validate(vec![raw], &["cup".to_string()], std::path::Path::new("s.json")).unwrap_err()
        };
        let e = bad(r#"{"name": "x", "path": "plots/vessels/mug/volume", "at": 1, "min": 0}"#);
        assert!(e.location == "expect[0].path" && e.fix.contains("plots/vessels/cup/volume"), "{e:?}");
        assert_eq!(bad(r#"{"name": "x", "path": "plots/liquid/drained", "min": 0}"#).location, "expect[0].at");
        assert_eq!(bad(r#"{"name": "x", "path": "plots/liquid/drained", "at": 1}"#).location, "expect[0].near");
        assert_eq!(
            bad(r#"{"name": "x", "path": "plots/liquid/drained", "at": 1, "near": 0}"#).location,
            "expect[0].within"
        );
        assert_eq!(bad(r#"{"name": "x", "event": "spill", "at": 1, "never": true}"#).location, "expect[0].at");
        assert_eq!(bad(r#"{"name": "x", "event": "spill", "between": [3, 1]}"#).location, "expect[0].between");
        assert_eq!(
            bad(r#"{"name": "x", "path": "plots/liquid/drained", "at": "later", "min": 0}"#).location,
            "expect[0].at"
        );
    }
}
