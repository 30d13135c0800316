//! [`Scenario`]: one resolved model (geometry, catalogue, healthy mesh, 13-DOF model), and the
//! one place where the chain health state → mesh → model → record is written.

use std::collections::HashMap;
use std::path::Path;
use std::sync::{Arc, Mutex};

use gear_dynamics::{Model, PairGeometry, Record, RunInfo, SimulationParams};
use gear_geom::{FaultState, GearPair};
use mesh_stiffness::TabulatedMesh;

use crate::config::LoadedModel;
use crate::error::{Error, Problem, Result, ResultExt};

/// What to change in the config's `[simulation]` section for one run (all optional).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RunSpec {
    /// Input shaft speed, rev/s.
    pub speed_rps: Option<f64>,
    /// Recorded duration, s.
    pub duration_s: Option<f64>,
    /// Discarded start-up transient, s.
    pub transient_s: Option<f64>,
    /// Seed of noise, speed fluctuation (and, where the model draws them per run, errors).
    pub seed: Option<u64>,
}

/// One resolved model: build it once, then ask it for meshes and records of any state.
///
/// The cycle-averaged system (modes, modal damping, preload) is the healthy assembly's; a
/// health state changes only the time-varying mesh. Meshes are built once per state and
/// shared ([`Scenario::mesh`]).
#[derive(Debug)]
pub struct Scenario {
    loaded: LoadedModel,
    pair: GearPair,
    healthy: Arc<TabulatedMesh>,
    model: Model,
    meshes: Mutex<HashMap<String, Arc<TabulatedMesh>>>,
}

impl Scenario {
    /// Builds the scenario of a loaded model config.
    pub fn new(loaded: LoadedModel) -> Result<Self> {
        let origin = loaded.origin.clone();
        let pair = loaded.pair()?;
        let healthy = TabulatedMesh::healthy(&pair, &loaded.config.stiffness)
            .ctx(|| format!("{origin}: [stiffness]"))?;
        let geom = PairGeometry::from_pair(&pair).ctx(|| origin.clone())?;
        let model = Model::new(&loaded.config.dynamics, geom, &healthy)
            .ctx(|| format!("{origin}: [dynamics]"))?;
        Ok(Self {
            loaded,
            pair,
            healthy: Arc::new(healthy),
            model,
            meshes: Mutex::new(HashMap::new()),
        })
    }

    /// Loads `config` (the embedded paper rig when `None`) with an optional catalogue
    /// override, and builds the scenario.
    pub fn load(config: Option<&Path>, catalogue: Option<&Path>) -> Result<Self> {
        Self::new(LoadedModel::load(config, catalogue)?)
    }

    /// The loaded config.
    pub fn loaded(&self) -> &LoadedModel {
        &self.loaded
    }

    /// Where the config came from.
    pub fn origin(&self) -> &str {
        &self.loaded.origin
    }

    /// The gear pair.
    pub fn pair(&self) -> &GearPair {
        &self.pair
    }

    /// The dynamic model (healthy cycle-averaged system).
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// The healthy mesh.
    pub fn healthy_mesh(&self) -> &Arc<TabulatedMesh> {
        &self.healthy
    }

    /// A state of the catalogue by name (case-insensitive); the error lists the catalogue.
    pub fn state(&self, name: &str) -> Result<&FaultState> {
        let cat = &self.loaded.catalogue;
        cat.get(name).ok_or_else(|| {
            let names: Vec<&str> = cat.states().iter().map(|s| s.name.as_str()).collect();
            Error::NotFound {
                what: "fault state".into(),
                name: name.to_string(),
                hint: format!(
                    " in {}; it has {}",
                    self.loaded.catalogue_source.origin,
                    names.join(", ")
                ),
            }
        })
    }

    /// The mesh of a health state (built on first use, then shared).
    pub fn mesh(&self, state: &str) -> Result<Arc<TabulatedMesh>> {
        let st = self.state(state)?;
        if st.is_healthy() {
            return Ok(Arc::clone(&self.healthy));
        }
        if let Ok(cache) = self.meshes.lock()
            && let Some(m) = cache.get(&st.name)
        {
            return Ok(Arc::clone(m));
        }
        let mesh = Arc::new(
            TabulatedMesh::new(&self.pair, &self.loaded.config.stiffness, st)
                .ctx(|| format!("{}: state {}", self.loaded.origin, st.name))?,
        );
        if let Ok(mut cache) = self.meshes.lock() {
            cache.insert(st.name.clone(), Arc::clone(&mesh));
        }
        Ok(mesh)
    }

    /// The config's `[simulation]` section with `spec` applied, checked: its values, and the
    /// work of the record against the bounds of [`crate::bounds`] (samples, integrator steps,
    /// gearmesh and tachometer against the Nyquist frequency), before anything is allocated.
    pub fn simulation(&self, spec: &RunSpec) -> Result<SimulationParams> {
        let mut sim = self.loaded.config.simulation.clone();
        if let Some(s) = spec.speed_rps {
            sim.speed_rps = s;
        }
        if let Some(t) = spec.duration_s {
            sim.duration_s = t;
        }
        if let Some(t) = spec.transient_s {
            sim.transient_s = t;
        }
        if let Some(s) = spec.seed {
            sim.seed = s;
        }
        sim.validate()
            .ctx(|| format!("{}: [simulation]", self.loaded.origin))?;
        let teeth = (self.pair.pinion().teeth, self.pair.gear().teeth);
        let problems: Vec<Problem> = crate::bounds::work_problems(&sim, teeth)
            .into_iter()
            .map(|p| Problem::new(p.key, p.message))
            .collect();
        if !problems.is_empty() {
            return Err(Error::Config {
                origin: format!("{}: [simulation]", self.loaded.origin),
                problems,
            });
        }
        Ok(sim)
    }

    /// Questionable but legal choices of a checked `[simulation]` ([`crate::bounds::record_warnings`]).
    pub fn simulation_warnings(&self, sim: &SimulationParams) -> Vec<String> {
        let teeth = (self.pair.pinion().teeth, self.pair.gear().teeth);
        crate::bounds::record_warnings(sim, teeth)
    }

    /// Simulates one record of `state` with the simulation parameters `sim` (from
    /// [`Scenario::simulation`]); `config_hash` is written into the record's metadata.
    pub fn simulate(
        &self,
        state: &str,
        sim: &SimulationParams,
        config_hash: &str,
    ) -> Result<Record> {
        let mesh = self.mesh(state)?;
        let st = self.state(state)?;
        let info = RunInfo {
            state: st.name.clone(),
            config_hash: config_hash.to_string(),
        };
        gear_dynamics::simulate(&self.model, mesh.as_ref(), sim, &info)
            .ctx(|| format!("{}: simulating {}", self.loaded.origin, st.name))
    }
}
