//! From a model config to a simulated record or a mesh-stiffness curve, through
//! gear-experiment's [`Scenario`] (the one chain config → gear pair → fault state → tabulated
//! mesh → 13-DOF model → record that `gearlab simulate` and `gearlab stiffness` run), so that
//! the Python functions give the CLI's numbers.

use std::path::Path;
use std::time::Instant;

use gear_dynamics::Record;
use gear_experiment::{LoadedModel, RunSpec, Scenario};

use crate::error::{Error, Result};

/// A loaded config with its fault catalogue.
#[derive(Debug, Clone)]
pub struct Chain {
    /// The config, its origin and its catalogue.
    pub loaded: LoadedModel,
}

impl Chain {
    /// Loads `config` (the embedded paper rig when `None`) and `catalogue` (overrides the
    /// config's `catalogue` key; default: the catalogue shipped with gearlab).
    pub fn load(config: Option<&Path>, catalogue: Option<&Path>) -> Result<Self> {
        Ok(Self {
            loaded: LoadedModel::load(config, catalogue)?,
        })
    }
}

/// What to simulate; `None` keeps the config's value.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SimRequest {
    /// Catalogue state.
    pub fault: String,
    /// Input shaft speed, rev/s.
    pub speed_rps: Option<f64>,
    /// Recorded duration, s.
    pub seconds: Option<f64>,
    /// Discarded start-up transient, s.
    pub transient_s: Option<f64>,
    /// Seed of the noise and the speed fluctuation.
    pub seed: Option<u64>,
}

/// A simulated record with what produced it.
#[derive(Debug, Clone)]
pub struct Simulated {
    /// The record.
    pub record: Record,
    /// The config's origin.
    pub origin: String,
    /// Hash of the resolved config and catalogue (as `gearlab simulate` reports it).
    pub config_hash: String,
    /// Wall time of the solver, s.
    pub wall_s: f64,
    /// Questionable but legal choices (a record shorter than one gear revolution).
    pub warnings: Vec<String>,
}

/// Simulates one record, as `gearlab simulate` does.
pub fn simulate(chain: &Chain, req: &SimRequest) -> Result<Simulated> {
    let sc = Scenario::new(chain.loaded.clone())?;
    let sim = sc.simulation(&RunSpec {
        speed_rps: req.speed_rps,
        duration_s: req.seconds,
        transient_s: req.transient_s,
        seed: req.seed,
    })?;
    let fault = sc.state(&req.fault)?.name.clone();
    let mut cfg = sc.loaded().config.clone();
    cfg.simulation = sim;
    let resolved = serde_json::to_string(&cfg).map_err(|e| {
        Error::Invalid(format!("{}: cannot serialise the config: {e}", sc.origin()))
    })?;
    let config_hash = gear_experiment::hash::hash_hex(&format!(
        "{resolved}\ncatalogue={}",
        sc.loaded().catalogue_source.hash()
    ));
    let started = Instant::now();
    let record = sc.simulate(&fault, &cfg.simulation, &config_hash)?;
    Ok(Simulated {
        record,
        origin: sc.origin().to_string(),
        config_hash,
        wall_s: started.elapsed().as_secs_f64(),
        warnings: sc.simulation_warnings(&cfg.simulation),
    })
}

/// The mesh stiffness of one state over one gear revolution (the columns of `gearlab
/// stiffness`'s `gms-<state>.csv`).
#[derive(Debug, Clone, PartialEq)]
pub struct StiffnessCurve {
    /// State name.
    pub state: String,
    /// Gear rotation, rad.
    pub angle_rad: Vec<f64>,
    /// Mesh cycles (one gear revolution = z_gear cycles).
    pub mesh_cycles: Vec<f64>,
    /// Gear mesh stiffness, N/m.
    pub gms_n_per_m: Vec<f64>,
    /// Tooth pairs in contact.
    pub pairs_in_contact: Vec<f64>,
    /// Total contact-line length, m.
    pub contact_length_m: Vec<f64>,
    /// Stiffness-weighted axial load centre from the face centre, m.
    pub load_centre_m: Vec<f64>,
    /// Stiffness-weighted profile-error excitation, m.
    pub excitation_m: Vec<f64>,
    /// ISO 6336-1 mean mesh stiffness estimate, N/m.
    pub iso6336_mean_n_per_m: f64,
    /// Total contact ratio ε_γ.
    pub contact_ratio_total: f64,
}

/// Fewest and most points `stiffness` accepts (the CLI's bounds).
pub const POINTS: std::ops::RangeInclusive<usize> = 8..=10_000_000;

/// The GMS of state `fault` at `points` angles over one gear revolution.
pub fn stiffness(chain: &Chain, fault: &str, points: usize) -> Result<StiffnessCurve> {
    if !POINTS.contains(&points) {
        return Err(Error::Invalid(format!(
            "points must be in {}..={}, got {points}",
            POINTS.start(),
            POINTS.end()
        )));
    }
    let loaded = &chain.loaded;
    let origin = &loaded.origin;
    let pair = loaded.pair()?;
    let params = &loaded.config.stiffness;
    params
        .validate()
        .map_err(|e| Error::from(e).context(format!("{origin}: [stiffness]")))?;
    let st = loaded.catalogue.get(fault).ok_or_else(|| {
        let names: Vec<&str> = loaded
            .catalogue
            .states()
            .iter()
            .map(|s| s.name.as_str())
            .collect();
        Error::Invalid(format!(
            "unknown fault {fault:?}; the catalogue {} has {}",
            loaded.catalogue_source.origin,
            names.join(", ")
        ))
    })?;
    let mesh = mesh_stiffness::TabulatedMesh::new(&pair, params, st)
        .map_err(|e| Error::from(e).context(format!("{origin}: state {}", st.name)))?;
    let iso = mesh_stiffness::iso_estimate(&pair)?;
    let z_gear = f64::from(pair.gear().teeth);
    let mut c = StiffnessCurve {
        state: st.name.clone(),
        angle_rad: Vec::with_capacity(points),
        mesh_cycles: Vec::with_capacity(points),
        gms_n_per_m: Vec::with_capacity(points),
        pairs_in_contact: Vec::with_capacity(points),
        contact_length_m: Vec::with_capacity(points),
        load_centre_m: Vec::with_capacity(points),
        excitation_m: Vec::with_capacity(points),
        iso6336_mean_n_per_m: iso.mean_mesh_stiffness_n_per_m,
        contact_ratio_total: pair.contact_ratio().total,
    };
    for i in 0..points {
        let s = z_gear * i as f64 / points as f64;
        let e = mesh.eval(s);
        c.angle_rad.push(std::f64::consts::TAU * s / z_gear);
        c.mesh_cycles.push(s);
        c.gms_n_per_m.push(e.stiffness_n_per_m);
        c.pairs_in_contact.push(e.pairs_in_contact as f64);
        c.contact_length_m.push(e.contact_length_m);
        c.load_centre_m.push(e.load_centre_m);
        c.excitation_m.push(e.excitation_m);
    }
    Ok(c)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unknown_fault_lists_the_catalogue() {
        let chain = Chain::load(None, None).unwrap();
        let e = stiffness(&chain, "XX9", 64).unwrap_err().to_string();
        assert!(e.contains("healthy") && e.contains("BT3"), "{e}");
    }

    #[test]
    fn a_missing_tooth_lowers_the_stiffness_minimum() {
        // References: the angle column is 2π·i/points by construction; a missing tooth removes
        // a pair from the mesh, so the lowest GMS over a revolution drops below the healthy one.
        let chain = Chain::load(None, None).unwrap();
        let n = 512;
        let h = stiffness(&chain, "healthy", n).unwrap();
        let mt = stiffness(&chain, "MT", n).unwrap();
        assert_eq!(h.angle_rad.len(), n);
        assert!((h.angle_rad[n / 2] - std::f64::consts::PI).abs() < 1e-12);
        assert!(h.gms_n_per_m.iter().all(|k| *k > 0.0));
        let min = |v: &[f64]| v.iter().copied().fold(f64::INFINITY, f64::min);
        assert!(min(&mt.gms_n_per_m) < 0.9 * min(&h.gms_n_per_m));
        assert!(stiffness(&chain, "healthy", 4).is_err());
    }
}
