//! A set of fitted models (several gears, both HIs) saved as one JSON file, and localisation:
//! scoring every gear of a rig so that the gear whose indicator moved stands out.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::features::{Features, GearRef};
use crate::hi::{CalibrationMethod, HealthIndicator, MODEL_FORMAT_VERSION, Model, parse_versioned};

/// Fitted models for the gears of a rig, as saved by `gearlab fit`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelSet {
    /// [`MODEL_FORMAT_VERSION`] of the writer.
    pub format_version: u64,
    /// Version of the health-indicator crate that fitted it.
    pub crate_version: String,
    /// Free-form provenance (training files, channel, …), copied into reports.
    #[serde(default)]
    pub provenance: serde_json::Value,
    /// One model per gear and HI.
    pub models: Vec<Model>,
}

/// The score of one record of one gear under one HI.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GearScore {
    /// The gear.
    pub gear: GearRef,
    /// HI name (`traditional`, `sensitive`).
    pub hi: String,
    /// Raw HI (RMS of z-scores).
    pub raw: f64,
    /// HI in σ of the model's calibration.
    pub sigma: f64,
    /// Which calibration that σ used.
    pub calibration: CalibrationMethod,
}

impl ModelSet {
    /// A set of already fitted models.
    pub fn from_models(models: Vec<Model>) -> Self {
        Self {
            format_version: MODEL_FORMAT_VERSION,
            crate_version: crate::VERSION.to_string(),
            provenance: serde_json::Value::Null,
            models,
        }
    }

    /// Fits every HI in `his` on every gear's healthy records (`by_gear[g]`: records of one
    /// gear).
    pub fn fit(
        his: &[&dyn HealthIndicator],
        by_gear: &[Vec<Features>],
        calibration: CalibrationMethod,
    ) -> Result<Self> {
        let mut models = Vec::new();
        for recs in by_gear {
            for hi in his {
                models.push(hi.fit_with(recs, calibration)?);
            }
        }
        Ok(Self::from_models(models))
    }

    /// The model of gear (`shaft`, `gear`) and HI `hi` for a file of condition `label` whose
    /// shaft runs at `speed_hz`: same label, nearest reference speed
    /// ([`crate::condition::choose`]). Returns the model and a warning when the speed lies
    /// outside the label's trained range.
    pub fn select(
        &self,
        shaft: &str,
        gear: &str,
        hi: &str,
        label: &str,
        speed_hz: f64,
    ) -> Result<(&Model, Option<String>)> {
        let mine: Vec<&Model> = self
            .models
            .iter()
            .filter(|m| m.gear.shaft == shaft && m.gear.gear == gear && m.hi.name() == hi)
            .collect();
        if mine.is_empty() {
            return Err(Error::NoModel(format!("{shaft}/{gear}, {hi} HI")));
        }
        let conds: Vec<Option<&crate::condition::Condition>> =
            mine.iter().map(|m| m.condition.as_ref()).collect();
        let c = crate::condition::choose(&conds, label, speed_hz)?;
        Ok((mine[c.index], c.warning))
    }

    /// The condition labels of the set, sorted (empty for a version-1 set).
    pub fn labels(&self) -> Vec<String> {
        let mut v: Vec<String> = self
            .models
            .iter()
            .filter_map(|m| m.condition.as_ref().map(|c| c.label.clone()))
            .collect();
        v.sort();
        v.dedup();
        v
    }

    /// The distinct gears of the set, in order of first appearance.
    pub fn gears(&self) -> Vec<GearRef> {
        let mut out: Vec<GearRef> = Vec::new();
        for m in &self.models {
            if !out.contains(&m.gear) {
                out.push(m.gear.clone());
            }
        }
        out
    }

    /// Scores a record with every model of its gear (matched by rig, shaft and gear name; a
    /// different tooth count is a [`Error::WrongGear`]).
    pub fn score(&self, f: &Features) -> Result<Vec<GearScore>> {
        let mine: Vec<&Model> = self
            .models
            .iter()
            .filter(|m| {
                m.gear.rig == f.gear.rig
                    && m.gear.shaft == f.gear.shaft
                    && m.gear.gear == f.gear.gear
            })
            .collect();
        if mine.is_empty() {
            return Err(Error::NoModel(f.gear.to_string()));
        }
        mine.into_iter()
            .map(|m| {
                let raw = m.raw(f)?;
                Ok(GearScore {
                    gear: m.gear.clone(),
                    hi: m.hi.name().to_string(),
                    raw,
                    sigma: (raw - m.calibration.mean) / m.calibration.std,
                    calibration: m.calibration.method,
                })
            })
            .collect()
    }

    /// Localisation: scores the records of one measurement for several gears (one record per
    /// gear) and returns, per HI, the scores sorted from the largest σ down; the first entry of
    /// each HI is the gear whose indicator moved most.
    pub fn localise(&self, records: &[Features]) -> Result<Vec<GearScore>> {
        let mut all = Vec::new();
        for f in records {
            all.extend(self.score(f)?);
        }
        all.sort_by(|a, b| a.hi.cmp(&b.hi).then(b.sigma.total_cmp(&a.sigma)));
        Ok(all)
    }

    /// The set as pretty JSON.
    pub fn to_json(&self) -> Result<String> {
        serde_json::to_string_pretty(self).map_err(|e| Error::CorruptModel {
            origin: None,
            reason: e.to_string(),
        })
    }

    /// Parses a set, checking its version and every model.
    pub fn from_json(text: &str, origin: Option<&str>) -> Result<Self> {
        let value = parse_versioned(text, origin)?;
        let set: Self = serde_json::from_value(value).map_err(|e| Error::CorruptModel {
            origin: origin.map(String::from),
            reason: e.to_string(),
        })?;
        if set.models.is_empty() {
            return Err(Error::CorruptModel {
                origin: origin.map(String::from),
                reason: "no models".into(),
            });
        }
        for m in &set.models {
            m.validate().map_err(|e| match e {
                Error::CorruptModel { reason, .. } => Error::CorruptModel {
                    origin: origin.map(String::from),
                    reason: format!("{}: {reason}", m.gear),
                },
                other => other,
            })?;
        }
        Ok(set)
    }

    /// Reads a set from a file.
    pub fn load(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|source| Error::Io {
            path: path.display().to_string(),
            source,
        })?;
        Self::from_json(&text, Some(&path.display().to_string()))
    }
}
