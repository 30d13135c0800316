//! The controlled-degradation campaign: config, case plan, storage, execution, evaluation.
//!
//! A campaign config expands into cases (variant × speed × state × record). [`run::run`]
//! computes the cases of a shard in parallel, skipping those whose current, intact result is
//! already on disk; when every case is present, [`evaluate::evaluate`] fits both health
//! indicators on the healthy training records and scores every state, streaming.

pub mod claims;
pub mod config;
pub mod evaluate;
pub mod fit;
pub mod plan;
pub mod run;
pub mod store;

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::config::CatalogueSource;
use crate::error::{Error, Result};
use crate::write::OutDir;
use config::{CampaignConfig, Resolved, Variant};

/// The resolved campaign as stored in `DIR/resolved/campaign.json`, so `merge` can rebuild
/// exactly the same case list and table from a shard's folder.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StoredCampaign {
    /// The campaign config.
    pub config: CampaignConfig,
    /// Where it came from.
    pub origin: String,
    /// Where the fault catalogue came from.
    pub catalogue_origin: String,
    /// The fault catalogue's TOML text.
    pub catalogue_toml: String,
    /// Health states.
    pub states: Vec<String>,
    /// Variants: the swept assignments and the resolved model config text.
    pub variants: Vec<StoredVariant>,
    /// Hash of all of the above (hex), identical for every shard of one campaign.
    pub hash: String,
}

/// One variant as stored.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StoredVariant {
    /// Variant index.
    pub index: usize,
    /// `key = value` assignments.
    pub assignments: Vec<(String, toml::Value)>,
    /// The model config with them applied (TOML text).
    pub model_toml: String,
}

fn json_err(origin: &str, e: serde_json::Error) -> Error {
    Error::Parse {
        origin: origin.to_string(),
        message: e.to_string(),
    }
}

impl StoredCampaign {
    /// From a resolved campaign.
    pub fn of(r: &Resolved) -> Result<Self> {
        let variants: Vec<StoredVariant> = r
            .variants
            .iter()
            .map(|v| StoredVariant {
                index: v.index,
                assignments: v.assignments.clone(),
                model_toml: v.model_toml.clone(),
            })
            .collect();
        let body = serde_json::to_string(&(&r.config, &r.states, &variants, &r.catalogue.text))
            .map_err(|e| json_err(&r.origin, e))?;
        Ok(Self {
            config: r.config.clone(),
            origin: r.origin.clone(),
            catalogue_origin: r.catalogue.origin.clone(),
            catalogue_toml: r.catalogue.text.clone(),
            states: r.states.clone(),
            variants,
            hash: crate::hash::hash_hex(&body),
        })
    }

    /// Back to a resolved campaign.
    pub fn resolve(&self) -> Result<Resolved> {
        let mut variants = Vec::new();
        for v in &self.variants {
            let origin = format!("variant {} of {}", v.index, self.origin);
            let model = crate::config::parse(&origin, &v.model_toml)?;
            variants.push(Variant {
                index: v.index,
                assignments: v.assignments.clone(),
                model,
                model_toml: v.model_toml.clone(),
            });
        }
        Ok(Resolved {
            config: self.config.clone(),
            origin: self.origin.clone(),
            catalogue: CatalogueSource {
                origin: self.catalogue_origin.clone(),
                text: self.catalogue_toml.clone(),
            },
            states: self.states.clone(),
            variants,
        })
    }

    /// Reads `dir/resolved/campaign.json`.
    pub fn read(dir: &Path) -> Result<Self> {
        let p = dir.join("resolved").join("campaign.json");
        let text = std::fs::read_to_string(&p).map_err(|e| Error::io("reading", &p, e))?;
        serde_json::from_str(&text).map_err(|e| Error::Store {
            path: p.clone(),
            message: format!("not a gearlab campaign of this version: {e}"),
        })
    }

    /// Writes `resolved/campaign.json`, `campaign.toml`, `faults.toml` and one
    /// `model-vN.toml` per variant.
    pub fn write(&self, out: &OutDir) -> Result<()> {
        let json = serde_json::to_string_pretty(self).map_err(|e| json_err(&self.origin, e))?;
        out.write("resolved/campaign.json", json.as_bytes())?;
        let toml_text = toml::to_string(&self.config).map_err(|e| Error::Parse {
            origin: self.origin.clone(),
            message: e.to_string(),
        })?;
        out.write("resolved/campaign.toml", toml_text.as_bytes())?;
        out.write("resolved/faults.toml", self.catalogue_toml.as_bytes())?;
        for v in &self.variants {
            out.write(
                format!("resolved/model-v{}.toml", v.index),
                v.model_toml.as_bytes(),
            )?;
        }
        Ok(())
    }
}
