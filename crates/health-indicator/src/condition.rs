//! Operating conditions as data: the manifest that labels each file, the grouping of a label's
//! files by measured speed, and the choice of the healthy reference a new file is scored against.
//!
//! A gearbox's vibration changes with load and speed: features in shaft orders remove the
//! speed from the frequency axis but not from the amplitudes (resonances stay at fixed
//! frequencies, the noise floor and the mesh forces change). A model therefore holds one
//! healthy reference per **condition label** (given by the user, e.g. the load) and per
//! **speed group** within the label: the label's training files sorted by measured speed, a new
//! group wherever two neighbours differ by more than [`SPEED_GROUP_GAP`]. A file is scored
//! against the reference of its own label whose mean speed is nearest (in log speed); an
//! unknown label is an error, a speed outside the label's trained range (± [`SPEED_MARGIN`]) a
//! warning.

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// Relative speed gap that starts a new speed group within one condition label.
pub const SPEED_GROUP_GAP: f64 = 0.10;

/// Relative margin about a label's trained speeds within which a file raises no warning.
pub const SPEED_MARGIN: f64 = 0.05;

/// Condition label given to files named without a manifest.
pub const DEFAULT_CONDITION: &str = "default";

/// The operating condition of a healthy reference.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Condition {
    /// The user's label (e.g. `High`).
    pub label: String,
    /// Mean speed of the reference's training files (of the model's shaft), rev/s.
    pub speed_hz: f64,
    /// Lowest and highest speed of its training files, rev/s.
    pub speed_range_hz: [f64; 2],
    /// Number of training files behind the reference.
    pub n_files: usize,
}

/// Whether a manifest row is for training or testing (`split` column; `evaluate` only).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Role {
    /// A healthy training file.
    Train,
    /// A test file.
    Test,
}

/// One row of a manifest.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ManifestRow {
    /// 1-based line in the manifest (the header is line 1).
    pub line: usize,
    /// The file as written (relative to the manifest's folder unless absolute).
    pub path: String,
    /// Operating-condition label.
    pub condition: String,
    /// Health state (`healthy` or a fault name), when the manifest has a `state` column.
    pub state: Option<String>,
    /// Training or test, when the manifest has a `split` column.
    pub role: Option<Role>,
    /// The expected diagnosis, when the manifest has an `expect` column.
    pub expect: Option<Expect>,
}

/// The diagnosis a labelled file should get (manifest `expect` column): `healthy`, `other`,
/// `gear` (any gear) or `SHAFT/TEETH` (that gear).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Expect {
    /// No alarm.
    Healthy,
    /// Alarm, not a gear fault.
    Other,
    /// Alarm, a gear fault; the gear when given.
    Gear {
        /// Shaft of the gear.
        shaft: Option<String>,
        /// Its teeth.
        teeth: Option<u32>,
    },
}

impl Expect {
    /// Parses `healthy`, `other`, `gear` or `SHAFT/TEETH`.
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "healthy" => Some(Self::Healthy),
            "other" => Some(Self::Other),
            "gear" => Some(Self::Gear {
                shaft: None,
                teeth: None,
            }),
            _ => {
                let (shaft, teeth) = s.split_once('/')?;
                Some(Self::Gear {
                    shaft: Some(shaft.to_string()),
                    teeth: Some(teeth.parse().ok()?),
                })
            }
        }
    }

    /// Whether a localisation matches.
    pub fn matches(&self, l: &crate::localise::Localisation) -> bool {
        use crate::localise::Kind;
        match self {
            Self::Healthy => l.kind == Kind::Healthy,
            Self::Other => l.kind == Kind::Other,
            Self::Gear { shaft, teeth } => {
                l.kind == Kind::Gear
                    && shaft.as_ref().is_none_or(|s| l.shaft.as_ref() == Some(s))
                    && teeth.is_none_or(|z| l.teeth == Some(z))
            }
        }
    }

    /// Text form (`healthy`, `other`, `gear`, `SHAFT/TEETH`).
    pub fn text(&self) -> String {
        match self {
            Self::Healthy => "healthy".into(),
            Self::Other => "other".into(),
            Self::Gear {
                shaft: Some(s),
                teeth: Some(z),
            } => format!("{s}/{z}"),
            Self::Gear { .. } => "gear".into(),
        }
    }
}

/// Which optional columns a manifest must have.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ManifestNeeds {
    /// The `state` column is required.
    pub state: bool,
}

/// The fields of one CSV line (RFC 4180 quoting: `"a,b.zip"` is one field, `""` inside quotes
/// is a quote, as spreadsheets and gearlab's own tables write them); whitespace around a field
/// is trimmed. A quote left open is an error (a field spanning lines is not read).
fn csv_fields(line: &str) -> std::result::Result<Vec<String>, String> {
    let mut fields = Vec::new();
    let mut chars = line.chars().peekable();
    loop {
        while chars.peek().is_some_and(|c| *c == ' ' || *c == '\t') {
            chars.next();
        }
        let mut field = String::new();
        if chars.peek() == Some(&'"') {
            chars.next();
            loop {
                match chars.next() {
                    None => return Err("a quoted field is not closed on its line".into()),
                    Some('"') if chars.peek() == Some(&'"') => {
                        chars.next();
                        field.push('"');
                    }
                    Some('"') => break,
                    Some(c) => field.push(c),
                }
            }
            while chars.peek().is_some_and(|c| *c == ' ' || *c == '\t') {
                chars.next();
            }
            match chars.next() {
                None => {
                    fields.push(field);
                    return Ok(fields);
                }
                Some(',') => fields.push(field),
                Some(c) => {
                    return Err(format!(
                        "{c:?} after the closing quote of field {}",
                        fields.len() + 1
                    ));
                }
            }
        } else {
            loop {
                match chars.next() {
                    None => {
                        fields.push(field.trim().to_string());
                        return Ok(fields);
                    }
                    Some(',') => break,
                    Some(c) => field.push(c),
                }
            }
            fields.push(field.trim().to_string());
        }
    }
}

/// Parses a manifest: CSV with a header naming the columns `path`, `condition` and optionally
/// `state`, `split` (`train` / `test`) and `expect` ([`Expect`]), in any order; blank lines and lines starting with `#`
/// are skipped; fields are trimmed; a field may be quoted (`"a,b.zip"`, RFC 4180) and a leading
/// byte-order mark is skipped. Every error names the line and the column; a path listed twice
/// is refused.
pub fn parse_manifest(text: &str, needs: ManifestNeeds) -> Result<Vec<ManifestRow>> {
    let err = |row: usize, column: &str, message: String| Error::Manifest {
        row,
        column: column.to_string(),
        message,
    };
    // Spreadsheets save "CSV UTF-8" with a byte-order mark, which would glue itself to the
    // first column's name (an invisible `\u{feff}path`).
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
    let (hline, header) = lines
        .next()
        .ok_or_else(|| err(1, "header", "empty manifest".into()))?;
    let cols: Vec<String> = csv_fields(header).map_err(|m| err(hline, "header", m))?;
    let find = |name: &str| cols.iter().position(|c| c == name);
    for (i, c) in cols.iter().enumerate() {
        if !["path", "condition", "state", "split", "expect"].contains(&c.as_str()) {
            return Err(err(
                hline,
                c,
                format!(
                    "unknown column {} (expected path, condition, state, split, expect)",
                    i + 1
                ),
            ));
        }
        if cols[..i].contains(c) {
            return Err(err(hline, c, "column named twice".into()));
        }
    }
    let path_col = find("path").ok_or_else(|| err(hline, "path", "missing column".into()))?;
    let cond_col =
        find("condition").ok_or_else(|| err(hline, "condition", "missing column".into()))?;
    let state_col = find("state");
    if needs.state && state_col.is_none() {
        return Err(err(hline, "state", "missing column".into()));
    }
    let split_col = find("split");
    let expect_col = find("expect");
    let mut rows: Vec<ManifestRow> = Vec::new();
    for (line, l) in lines {
        let fields: Vec<String> = csv_fields(l).map_err(|m| err(line, "row", m))?;
        if fields.len() != cols.len() {
            return Err(err(
                line,
                "row",
                format!("{} fields, the header has {}", fields.len(), cols.len()),
            ));
        }
        let get = |c: usize, name: &str| -> Result<String> {
            let v = fields[c].as_str();
            if v.is_empty() {
                Err(err(line, name, "empty field".into()))
            } else {
                Ok(v.to_string())
            }
        };
        let path = get(path_col, "path")?;
        if let Some(prev) = rows.iter().find(|r| r.path == path) {
            return Err(err(
                line,
                "path",
                format!("{path} is already listed on line {}", prev.line),
            ));
        }
        let condition = get(cond_col, "condition")?;
        let state = state_col.map(|c| get(c, "state")).transpose()?;
        let role = match split_col {
            None => None,
            Some(c) => Some(match get(c, "split")?.as_str() {
                "train" => Role::Train,
                "test" => Role::Test,
                other => {
                    return Err(err(
                        line,
                        "split",
                        format!("{other:?}: expected `train` or `test`"),
                    ));
                }
            }),
        };
        if role == Some(Role::Train) && state.as_deref().is_some_and(|s| s != "healthy") {
            return Err(err(
                line,
                "split",
                "only healthy files can be training files".into(),
            ));
        }
        let expect = match expect_col {
            None => None,
            Some(c) => {
                let v = get(c, "expect")?;
                Some(Expect::parse(&v).ok_or_else(|| {
                    err(
                        line,
                        "expect",
                        format!("{v:?}: expected healthy, other, gear or SHAFT/TEETH"),
                    )
                })?)
            }
        };
        rows.push(ManifestRow {
            line,
            path,
            condition,
            state,
            role,
            expect,
        });
    }
    if rows.is_empty() {
        return Err(err(hline, "path", "no files listed".into()));
    }
    Ok(rows)
}

/// Speed groups of one label's files: index of the group of each speed, groups numbered from
/// the slowest. Sorted speeds start a new group where a speed exceeds its predecessor by more
/// than [`SPEED_GROUP_GAP`] (relative).
pub fn speed_groups(speeds_hz: &[f64]) -> Vec<usize> {
    let mut order: Vec<usize> = (0..speeds_hz.len()).collect();
    order.sort_by(|&a, &b| speeds_hz[a].total_cmp(&speeds_hz[b]));
    let mut out = vec![0; speeds_hz.len()];
    let mut g = 0;
    for (k, &i) in order.iter().enumerate() {
        if k > 0 {
            let prev = speeds_hz[order[k - 1]];
            if speeds_hz[i] > prev * (1.0 + SPEED_GROUP_GAP) {
                g += 1;
            }
        }
        out[i] = g;
    }
    out
}

/// The reference chosen for a file.
#[derive(Debug, Clone, PartialEq)]
pub struct Choice {
    /// Index into the candidates.
    pub index: usize,
    /// A warning when the speed lies outside the label's trained range.
    pub warning: Option<String>,
}

/// Chooses among `candidates` (the conditions of the models of one gear and HI; `None` for a
/// version-1 model without one) the one for a file of label `label` running at `speed_hz`:
/// same label, nearest mean speed in log speed. Models without a condition match any label.
pub fn choose(candidates: &[Option<&Condition>], label: &str, speed_hz: f64) -> Result<Choice> {
    if let Some(i) = candidates.iter().position(Option::is_none) {
        return Ok(Choice {
            index: i,
            warning: None,
        });
    }
    let mine: Vec<(usize, &Condition)> = candidates
        .iter()
        .enumerate()
        .filter_map(|(i, c)| c.filter(|c| c.label == label).map(|c| (i, c)))
        .collect();
    if mine.is_empty() {
        let mut known: Vec<&str> = candidates
            .iter()
            .flatten()
            .map(|c| c.label.as_str())
            .collect();
        known.sort_unstable();
        known.dedup();
        return Err(Error::UnknownCondition {
            label: label.to_string(),
            known: known.join(", "),
        });
    }
    let dist = |c: &Condition| (speed_hz / c.speed_hz).ln().abs();
    let (index, best) = mine
        .iter()
        .copied()
        .min_by(|a, b| dist(a.1).total_cmp(&dist(b.1)))
        .ok_or_else(|| Error::NoModel(format!("condition {label}")))?;
    let lo = mine
        .iter()
        .map(|(_, c)| c.speed_range_hz[0])
        .fold(f64::INFINITY, f64::min);
    let hi = mine
        .iter()
        .map(|(_, c)| c.speed_range_hz[1])
        .fold(0.0, f64::max);
    let warning = (!(speed_hz >= lo * (1.0 - SPEED_MARGIN)
        && speed_hz <= hi * (1.0 + SPEED_MARGIN)))
        .then(|| {
            format!(
                "runs at {speed_hz:.3} Hz, outside the trained speeds {lo:.3}..{hi:.3} Hz of \
                 condition `{label}` (± {:.0} %); scored against the nearest reference \
                 ({:.3} Hz)",
                SPEED_MARGIN * 100.0,
                best.speed_hz
            )
        });
    Ok(Choice { index, warning })
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn manifest_rows_and_errors_name_line_and_column() {
        let rows = parse_manifest(
            "# comment\npath,condition,state\na.zip,High,healthy\n\nb.zip, Low ,chipped\n",
            ManifestNeeds { state: true },
        )
        .unwrap();
        assert_eq!(rows.len(), 2);
        assert_eq!(rows[1].line, 5);
        assert_eq!(rows[1].condition, "Low");
        assert_eq!(rows[1].state.as_deref(), Some("chipped"));
        let e = parse_manifest(
            "path,condition\na.zip,High\na.zip,Low\n",
            ManifestNeeds::default(),
        )
        .unwrap_err();
        assert!(matches!(e, Error::Manifest { row: 3, ref column, .. } if column == "path"));
        let e = parse_manifest("path,condition\na.zip,\n", ManifestNeeds::default()).unwrap_err();
        assert!(matches!(e, Error::Manifest { row: 2, ref column, .. } if column == "condition"));
        let e = parse_manifest(
            "path,condition\na.zip,High\n",
            ManifestNeeds { state: true },
        )
        .unwrap_err();
        assert!(matches!(e, Error::Manifest { row: 1, ref column, .. } if column == "state"));
        let e = parse_manifest("path,cond\n", ManifestNeeds::default()).unwrap_err();
        assert!(matches!(e, Error::Manifest { row: 1, ref column, .. } if column == "cond"));
        let e = parse_manifest(
            "path,condition,state,split\na.zip,H,chipped,train\n",
            ManifestNeeds::default(),
        )
        .unwrap_err();
        assert!(matches!(e, Error::Manifest { row: 2, ref column, .. } if column == "split"));
    }

    #[test]
    fn speeds_group_at_gaps_and_files_choose_their_label_and_nearest_speed() {
        // 29.9 and 30.2 Hz are one group (1 % apart); 49.4 Hz starts another (65 % above).
        assert_eq!(speed_groups(&[49.4, 29.9, 30.2, 49.6]), vec![1, 0, 0, 1]);
        let c = |label: &str, v: f64| Condition {
            label: label.into(),
            speed_hz: v,
            speed_range_hz: [v, v],
            n_files: 1,
        };
        let (a, b, d) = (c("High", 30.0), c("High", 50.0), c("Low", 30.0));
        let cands = [Some(&a), Some(&b), Some(&d)];
        assert_eq!(choose(&cands, "High", 48.0).unwrap().index, 1);
        assert_eq!(choose(&cands, "Low", 48.0).unwrap().index, 2);
        assert!(choose(&cands, "High", 31.0).unwrap().warning.is_none());
        assert!(choose(&cands, "High", 40.0).unwrap().warning.is_none());
        assert!(choose(&cands, "High", 55.0).unwrap().warning.is_some());
        assert!(matches!(
            choose(&cands, "Medium", 30.0),
            Err(Error::UnknownCondition { .. })
        ));
    }
}
