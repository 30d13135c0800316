//! Running a campaign: every case of a shard computed in parallel (rayon), each one simulated,
//! order-tracked on the gear shaft and stored; cases already on disk with the current hash and
//! intact arrays are reused, corrupt ones recomputed.

use std::path::PathBuf;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use rayon::prelude::*;

use super::StoredCampaign;
use super::config::Resolved;
use super::plan::{Case, Plan, Shard};
use super::store::{self, CASE_FORMAT, CASE_VERSION, CaseResult, Found, Lock};
use crate::error::{Error, Result};
use crate::scenario::{RunSpec, Scenario};
use crate::write::{OutDir, clean_stale_temps};

/// Most cases one run (one shard) computes; larger campaigns are split into shards.
pub const MAX_CASES_PER_SHARD: usize = 1_000_000;

/// Progress reporting of a run (the CLI draws a bar; a library user may log or ignore it).
pub trait Progress: Sync {
    /// The run starts with `todo` cases to compute.
    fn start(&self, _todo: usize) {}
    /// A case finished (computed or failed).
    fn case_done(&self, _key: &str) {}
    /// The run is over.
    fn finish(&self) {}
}

/// No progress output.
#[derive(Debug, Clone, Copy, Default)]
pub struct Silent;
impl Progress for Silent {}

/// Settings of one run.
#[derive(Debug, Clone, Copy)]
pub struct RunOptions {
    /// Which shard of the cases to compute.
    pub shard: Shard,
}

impl Default for RunOptions {
    fn default() -> Self {
        Self { shard: Shard::ALL }
    }
}

/// What a run did.
#[derive(Debug, Clone, Default)]
pub struct RunOutcome {
    /// Cases this shard owns.
    pub shard_cases: usize,
    /// Cases computed now.
    pub computed: usize,
    /// Cases reused from disk.
    pub reused: usize,
    /// Cases found corrupt on disk and recomputed (their names).
    pub recomputed_corrupt: Vec<String>,
    /// Stale temporary files of earlier runs removed.
    pub stale_temps_removed: usize,
    /// Failed cases, `key: message`.
    pub failures: Vec<String>,
    /// Cases of the whole campaign still missing (other shards, failures).
    pub missing: usize,
    /// Wall time, s.
    pub wall_s: f64,
    /// Worker threads the cases were computed on ([`worker_threads`]).
    pub threads: usize,
}

impl RunOutcome {
    /// True when every case of the whole campaign is on disk.
    pub fn complete(&self) -> bool {
        self.missing == 0 && self.failures.is_empty()
    }
}

/// `key: message` of a failed case, the key written once: errors of the signal path already
/// name the case (its key is the record's "file" name), and are not prefixed again.
pub fn case_failure(key: &str, e: &dyn std::fmt::Display) -> String {
    let msg = e.to_string();
    match msg.strip_prefix(key) {
        Some(rest) if rest.starts_with(": ") || rest.is_empty() => msg,
        _ => format!("{key}: {msg}"),
    }
}

/// Worker threads of a run: `RAYON_NUM_THREADS` when set (rayon's own rule, as for every
/// other parallel step), else two per available core. A case ends with several synced writes
/// (its `.sa.npy` and `.json`, and with `keep_records` five record arrays), each of which
/// blocks its thread in `fsync` for milliseconds without using the CPU; with one thread per
/// core the cores idle meanwhile, with two the other thread of the core computes.
pub fn worker_threads() -> usize {
    if std::env::var_os("RAYON_NUM_THREADS").is_some() {
        return rayon::current_num_threads();
    }
    std::thread::available_parallelism().map_or(1, |n| n.get()) * 2
}

/// Builds the scenario of every variant (meshes and models once per variant; faulty meshes
/// once per (variant, state), on first use).
pub fn scenarios(r: &Resolved) -> Result<Vec<Scenario>> {
    r.variants
        .iter()
        .map(|v| Scenario::new(v.loaded(&r.origin, &r.catalogue)?))
        .collect()
}

/// Simulates and analyses one case. With `keep` (the campaign's `keep_records`), the
/// record's channels and tachometer are written below `records/` of that folder.
pub fn compute_case(
    r: &Resolved,
    scenarios: &[Scenario],
    case: &Case,
    keep: Option<&OutDir>,
) -> Result<CaseResult> {
    let c = &r.config.campaign;
    let sc = scenarios.get(case.variant).ok_or_else(|| Error::NotFound {
        what: "variant".into(),
        name: case.variant.to_string(),
        hint: String::new(),
    })?;
    let sim = sc.simulation(&RunSpec {
        speed_rps: Some(case.speed_rps),
        duration_s: Some(c.seconds_per_record),
        transient_s: None,
        seed: Some(case.seed),
    })?;
    let started = Instant::now();
    let rec = sc.simulate(&case.state, &sim, &case.hash)?;
    let simulate_wall_s = started.elapsed().as_secs_f64();
    let a = crate::signal::analyze_record(
        &rec,
        PathBuf::from(case.key()),
        &c.channel,
        c.revs_per_block,
    )?;
    let mesh = sc.mesh(&case.state)?;
    // The GMS in the SA's angle frame (record 0 of each state): the same order tracking on the
    // record's stiffness channel, in units of 1e8 N/m while tracked (the reader bounds samples).
    let gms_sa_n_per_m = if case.record == 0 {
        let mut g = rec.clone();
        g.vertical_g = rec.gms_n_per_m.iter().map(|k| k / 1e8).collect();
        crate::signal::analyze_record(&g, PathBuf::from(case.key()), "vertical", c.revs_per_block)
            .ok()
            .and_then(|a| a.blocks.into_iter().next())
            .map(|b| b.sa.iter().map(|k| k * 1e8).collect())
            .unwrap_or_default()
    } else {
        Vec::new()
    };
    let mut record_files = Vec::new();
    if let Some(out) = keep {
        let data: [(&str, &[f64]); 5] = [
            ("vertical", &rec.vertical_g),
            ("horizontal", &rec.horizontal_g),
            ("axial", &rec.axial_g),
            ("tach", &rec.tach),
            ("pulses", &rec.pulse_times_s),
        ];
        // The casing sensor too, when the transmission path is on (its name cannot be one of
        // the five above: `gear_dynamics::sensor::RESERVED_NAMES`).
        let sensor = rec
            .sensor
            .as_ref()
            .map(|s| (s.name.as_str(), s.acceleration_g.as_slice()));
        for (name, d) in data.into_iter().chain(sensor) {
            let rel = format!("records/{}.{name}.npy", case.key());
            out.write(&rel, &order_tracking::io::npy::encode_f64(d))?;
            record_files.push(rel);
        }
    }
    Ok(CaseResult {
        format: CASE_FORMAT.to_string(),
        version: CASE_VERSION,
        key: case.key(),
        hash: case.hash.clone(),
        variant: case.variant,
        speed_rps: case.speed_rps,
        state: case.state.clone(),
        record: case.record,
        seed: case.seed,
        gms_mean_n_per_m: mesh.mean_stiffness(),
        gear_speed_hz: a.speed_hz,
        revolutions: a.blocks.iter().map(|b| b.revolutions).collect(),
        samples_per_rev: a.samples_per_rev,
        pulse_problems: a.pulse_problems.iter().map(|p| format!("{p:?}")).collect(),
        simulate_wall_s,
        realtime_factor: rec.duration_s() / simulate_wall_s.max(1e-9),
        sa_checksum: String::new(),
        record_files,
        gms_sa_n_per_m,
        sa: a.blocks.into_iter().map(|b| b.sa).collect(),
    })
}

/// Runs the cases of `opts.shard` into `out`: takes the folder's lock, refuses a folder of
/// another campaign, removes stale temporary files, reuses intact current cases, computes the
/// rest in parallel, and counts what is still missing for the whole campaign.
pub fn run(
    r: &Resolved,
    out: &OutDir,
    opts: &RunOptions,
    progress: &dyn Progress,
) -> Result<RunOutcome> {
    let started = Instant::now();
    let _lock = Lock::acquire(out.root())?;
    let stored = StoredCampaign::of(r)?;
    if let Ok(existing) = StoredCampaign::read(out.root())
        && existing.hash != stored.hash
    {
        return Err(Error::Store {
            path: out.root().to_path_buf(),
            message: format!(
                "holds another campaign ({:?} from {}, hash {}; this one is {:?}, hash {}): use another --out, or remove the folder",
                existing.config.campaign.name,
                existing.origin,
                existing.hash,
                stored.config.campaign.name,
                stored.hash
            ),
        });
    }
    let stale_temps_removed = clean_stale_temps(out.root())?;
    stored.write(out)?;
    let plan = Plan::new(r);
    if plan.shard_len(opts.shard) > MAX_CASES_PER_SHARD {
        return Err(Error::Config {
            origin: r.origin.clone(),
            problems: vec![crate::error::Problem::new(
                "campaign",
                format!(
                    "shard {} owns {} cases: at most {MAX_CASES_PER_SHARD} per run; split it with --shard I/N (docs/cluster.md)",
                    opts.shard.label(),
                    plan.shard_len(opts.shard)
                ),
            )],
        });
    }
    let scen = scenarios(r)?;
    let mut outcome = RunOutcome {
        shard_cases: plan.shard_len(opts.shard),
        stale_temps_removed,
        ..RunOutcome::default()
    };
    let mut todo = Vec::new();
    for case in plan.shard(opts.shard) {
        match store::find(out.root(), &case) {
            Found::Current(_) => outcome.reused += 1,
            Found::Absent | Found::Stale => todo.push(case),
            Found::Corrupt(e) => {
                outcome
                    .recomputed_corrupt
                    .push(case_failure(&case.key(), &e));
                todo.push(case);
            }
        }
    }
    progress.start(todo.len());
    let computed = AtomicUsize::new(0);
    let failures: Mutex<Vec<String>> = Mutex::new(Vec::new());
    let threads = worker_threads();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| Error::Store {
            path: out.root().to_path_buf(),
            message: format!("could not start {threads} worker threads: {e}"),
        })?;
    pool.install(|| {
        todo.par_iter().for_each(|case| {
            let keep = r.config.campaign.keep_records.then_some(out);
            let res = compute_case(r, &scen, case, keep).and_then(|res| store::write(out, &res));
            match res {
                Ok(()) => {
                    computed.fetch_add(1, Ordering::Relaxed);
                }
                Err(e) => {
                    if let Ok(mut f) = failures.lock() {
                        f.push(case_failure(&case.key(), &e));
                    }
                }
            }
            progress.case_done(&case.key());
        })
    });
    outcome.threads = threads;
    progress.finish();
    outcome.computed = computed.into_inner();
    outcome.failures = failures.into_inner().unwrap_or_default();
    outcome.failures.sort();
    // The whole campaign (every shard): what is still missing? This shard's cases were just
    // verified or written; every case's completion marker (its JSON with the current hash) is
    // enough here, the arrays are verified where they are used (resume, evaluation, merge).
    outcome.missing = plan
        .iter()
        .filter(|c| !store::is_marked_current(out.root(), c))
        .count();
    outcome.wall_s = started.elapsed().as_secs_f64();
    Ok(outcome)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Reference: issue 13 quotes `v0/45rps/healthy/r007: v0/45rps/healthy/r007: tachometer …`;
    /// the signal path names the case as the record's file, so the key must appear once.
    #[test]
    fn a_failed_case_names_its_key_once() {
        let key = "v0/45rps/healthy/r007";
        let inner = order_tracking::Error::NoPulses {
            found: 0,
            min: 2,
            min_level: 0.0,
            max_level: 0.0,
        }
        .in_file(std::path::Path::new(key));
        let e = Error::from(inner);
        let msg = case_failure(key, &e);
        assert_eq!(msg.matches(key).count(), 1, "{msg}");
        assert!(msg.starts_with(&format!("{key}: tachometer")), "{msg}");
        assert_eq!(msg.matches("tachometer").count(), 1, "{msg}");
        // An error that does not name the case gets the key in front.
        let other = Error::NotFound {
            what: "variant".into(),
            name: "3".into(),
            hint: String::new(),
        };
        assert_eq!(
            case_failure(key, &other),
            format!("{key}: variant \"3\" not found")
        );
        // A key that is only a prefix of the message's first word is not taken for it.
        assert!(case_failure("v0/45rps/healthy/r00", &e).starts_with("v0/45rps/healthy/r00: v0/"));
    }
}
