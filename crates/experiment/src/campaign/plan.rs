//! The cases of a campaign, their keys and hashes, and sharding.
//!
//! A case is one simulated record: (variant, speed, health state, record index). Its key is a
//! stable path (`v0/45rps/CT2/r003`); its hash covers everything its result depends on (the
//! resolved model config, the fault catalogue's content, the campaign settings that shape a
//! record, the case itself and the gearlab version), so a changed config or catalogue never
//! reuses an old result. [`Plan`] computes the case at any position arithmetically: the full
//! list is never built, so counting 10^7 cases is instant.

use super::config::Resolved;
use crate::error::{Error, Result};
use crate::hash::{fnv1a, mix};

/// One simulated record to compute.
#[derive(Debug, Clone, PartialEq)]
pub struct Case {
    /// Position in the full, deterministic case list (the shard key).
    pub index: usize,
    /// Variant index.
    pub variant: usize,
    /// Input shaft speed, rev/s.
    pub speed_rps: f64,
    /// Health state name.
    pub state: String,
    /// Record number within (variant, speed, state).
    pub record: usize,
    /// Seed of this record's noise and speed fluctuation.
    pub seed: u64,
    /// Hash of everything the result depends on (hex).
    pub hash: String,
}

impl Case {
    /// Stable relative path of the case's result file, without extension.
    pub fn key(&self) -> String {
        format!(
            "v{}/{}rps/{}/r{:03}",
            self.variant,
            fmt_speed(self.speed_rps),
            self.state,
            self.record
        )
    }
}

/// `45`, `30`, `47.5` (three decimals at most: the folder name of a speed).
pub fn fmt_speed(s: f64) -> String {
    let t = format!("{s:.3}");
    t.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// The case list of a resolved campaign, computed on demand.
#[derive(Debug, Clone)]
pub struct Plan<'a> {
    r: &'a Resolved,
    variant_hash: Vec<u64>,
    shaping: String,
    /// Records per state, in state order.
    per_state: Vec<usize>,
    /// Cases per (variant, speed).
    per_speed: usize,
}

impl<'a> Plan<'a> {
    /// The plan of `r`.
    pub fn new(r: &'a Resolved) -> Self {
        let c = &r.config.campaign;
        let shaping = format!(
            "seconds={};revs_per_block={:?};channel={};keep_records={};catalogue={};version={}",
            c.seconds_per_record,
            c.revs_per_block,
            c.channel,
            c.keep_records,
            r.catalogue.hash(),
            env!("CARGO_PKG_VERSION")
        );
        let per_state: Vec<usize> = r
            .states
            .iter()
            .map(|s| {
                if s.eq_ignore_ascii_case("healthy") {
                    c.healthy_records
                } else {
                    c.records_per_state
                }
            })
            .collect();
        Self {
            r,
            variant_hash: r
                .variants
                .iter()
                .map(|v| fnv1a(v.model_toml.as_bytes()))
                .collect(),
            shaping,
            // saturating: a plan too large to count is refused by `check_size`
            per_speed: per_state.iter().fold(0usize, |a, &b| a.saturating_add(b)),
            per_state,
        }
    }

    /// Number of cases (saturating: a plan too large to count is refused by
    /// [`Plan::check_size`]).
    pub fn len(&self) -> usize {
        self.per_speed
            .saturating_mul(self.r.config.campaign.speeds_rps.len())
            .saturating_mul(self.r.variants.len())
    }

    /// True when there is no case.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Refuses plans with more than `max` cases.
    pub fn check_size(&self, max: usize) -> Result<()> {
        let n = self.len();
        if n > max {
            return Err(Error::Config {
                origin: self.r.origin.clone(),
                problems: vec![crate::error::Problem::new(
                    "campaign",
                    format!("{n} cases: at most {max} per campaign"),
                )],
            });
        }
        Ok(())
    }

    /// Cases per state and speed (the number of records), in state order.
    pub fn records_per_state(&self) -> &[usize] {
        &self.per_state
    }

    /// The case at position `index` (`None` past the end).
    pub fn case(&self, index: usize) -> Option<Case> {
        if index >= self.len() || self.per_speed == 0 {
            return None;
        }
        let c = &self.r.config.campaign;
        let n_speeds = c.speeds_rps.len();
        let within_variant = self.per_speed.saturating_mul(n_speeds);
        let v = index / within_variant;
        let rem = index % within_variant;
        let speed_i = rem / self.per_speed;
        let mut k = rem % self.per_speed;
        let mut state_i = 0;
        while k >= *self.per_state.get(state_i)? {
            k -= self.per_state[state_i];
            state_i += 1;
        }
        let variant = self.r.variants.get(v)?;
        let speed = *c.speeds_rps.get(speed_i)?;
        let state = self.r.states.get(state_i)?;
        let record = k;
        let id = format!(
            "{};{};{};{}",
            variant.index,
            fmt_speed(speed),
            state,
            record
        );
        let seed = mix(c.seed ^ fnv1a(id.as_bytes()));
        let all = format!(
            "{:016x}\n{}\n{id}\nseed={seed}",
            self.variant_hash[v], self.shaping
        );
        Some(Case {
            index,
            variant: variant.index,
            speed_rps: speed,
            state: state.clone(),
            record,
            seed,
            hash: format!("{:016x}", fnv1a(all.as_bytes())),
        })
    }

    /// Every case, in order (variant, speed, state, record).
    pub fn iter(&self) -> impl Iterator<Item = Case> + '_ {
        (0..self.len()).filter_map(|i| self.case(i))
    }

    /// The cases `shard` owns, in order.
    pub fn shard(&self, shard: Shard) -> impl Iterator<Item = Case> + '_ {
        (shard.index..self.len())
            .step_by(shard.count.max(1))
            .filter_map(|i| self.case(i))
    }

    /// Number of cases `shard` owns.
    pub fn shard_len(&self, shard: Shard) -> usize {
        let n = self.len();
        if shard.index >= n {
            0
        } else {
            (n - shard.index).div_ceil(shard.count.max(1))
        }
    }
}

/// A slice of the cases: shard `index` of `count` (0-based) takes every case whose position
/// modulo `count` is `index`, so shards are balanced over states and speeds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// 0-based shard index.
    pub index: usize,
    /// Number of shards.
    pub count: usize,
}

impl Shard {
    /// The whole campaign.
    pub const ALL: Shard = Shard { index: 0, count: 1 };

    /// Parses `I/N` (1-based I, as a user writes it: `--shard 2/3`).
    pub fn parse(s: &str) -> Result<Self> {
        let bad = |m: &str| Error::Config {
            origin: "--shard".into(),
            problems: vec![crate::error::Problem::new("--shard", format!("{s:?}: {m}"))],
        };
        let (i, n) = s
            .split_once('/')
            .ok_or_else(|| bad("expected I/N, e.g. 2/3"))?;
        let i: usize = i.trim().parse().map_err(|_| bad("I is not a number"))?;
        let n: usize = n.trim().parse().map_err(|_| bad("N is not a number"))?;
        if n == 0 || i == 0 || i > n {
            return Err(bad("need 1 ≤ I ≤ N"));
        }
        Ok(Shard {
            index: i - 1,
            count: n,
        })
    }

    /// From Slurm's job-array variables (`SLURM_ARRAY_TASK_ID`, `SLURM_ARRAY_TASK_COUNT`;
    /// task ids may start at 0 or 1, `SLURM_ARRAY_TASK_MIN` says which). One variable without
    /// the other is an error (running everything as 1/1 in every array task would repeat the
    /// whole campaign N times).
    pub fn from_env(get: impl Fn(&str) -> Option<String>) -> Result<Option<Self>> {
        let bad = |key: &str, m: String| Error::Config {
            origin: "Slurm environment".into(),
            problems: vec![crate::error::Problem::new(key, m)],
        };
        let (id, count) = match (get("SLURM_ARRAY_TASK_ID"), get("SLURM_ARRAY_TASK_COUNT")) {
            (None, None) => return Ok(None),
            (Some(_), None) => {
                return Err(bad(
                    "SLURM_ARRAY_TASK_COUNT",
                    "SLURM_ARRAY_TASK_ID is set but SLURM_ARRAY_TASK_COUNT is not: set both, or pass --shard I/N".into(),
                ));
            }
            (None, Some(_)) => {
                return Err(bad(
                    "SLURM_ARRAY_TASK_ID",
                    "SLURM_ARRAY_TASK_COUNT is set but SLURM_ARRAY_TASK_ID is not: set both, or pass --shard I/N".into(),
                ));
            }
            (Some(a), Some(b)) => (a, b),
        };
        let id: usize = id
            .trim()
            .parse()
            .map_err(|_| bad("SLURM_ARRAY_TASK_ID", format!("{id:?} is not a number")))?;
        let count: usize = count.trim().parse().map_err(|_| {
            bad(
                "SLURM_ARRAY_TASK_COUNT",
                format!("{count:?} is not a number"),
            )
        })?;
        let min: usize = match get("SLURM_ARRAY_TASK_MIN") {
            None => 0,
            Some(m) => m
                .trim()
                .parse()
                .map_err(|_| bad("SLURM_ARRAY_TASK_MIN", format!("{m:?} is not a number")))?,
        };
        let index = id.checked_sub(min).ok_or_else(|| {
            bad(
                "SLURM_ARRAY_TASK_ID",
                format!("{id} below SLURM_ARRAY_TASK_MIN {min}"),
            )
        })?;
        if count == 0 || index >= count {
            return Err(bad(
                "SLURM_ARRAY_TASK_ID",
                format!("task {id} (min {min}) outside a count of {count}"),
            ));
        }
        Ok(Some(Shard { index, count }))
    }

    /// [`Shard::from_env`] on the process environment.
    pub fn from_slurm() -> Result<Option<Self>> {
        Self::from_env(|k| std::env::var(k).ok())
    }

    /// True when the case at position `i` belongs to this shard.
    pub fn owns(&self, i: usize) -> bool {
        i % self.count == self.index
    }

    /// `I/N` as a user writes it.
    pub fn label(&self) -> String {
        format!("{}/{}", self.index + 1, self.count)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_partition_the_cases() {
        let shards: Vec<Shard> = (1..=3)
            .map(|i| Shard::parse(&format!("{i}/3")).unwrap())
            .collect();
        for i in 0..100 {
            assert_eq!(shards.iter().filter(|s| s.owns(i)).count(), 1);
        }
        assert!(Shard::parse("0/3").is_err());
        assert!(Shard::parse("4/3").is_err());
        assert!(Shard::parse("x").is_err());
    }

    #[test]
    fn slurm_needs_both_variables() {
        let env = |pairs: &'static [(&'static str, &'static str)]| {
            move |k: &str| {
                pairs
                    .iter()
                    .find(|(n, _)| *n == k)
                    .map(|(_, v)| v.to_string())
            }
        };
        assert!(Shard::from_env(env(&[("SLURM_ARRAY_TASK_ID", "2")])).is_err());
        assert!(Shard::from_env(env(&[("SLURM_ARRAY_TASK_COUNT", "2")])).is_err());
        assert_eq!(Shard::from_env(env(&[])).unwrap(), None);
        assert_eq!(
            Shard::from_env(env(&[
                ("SLURM_ARRAY_TASK_ID", "2"),
                ("SLURM_ARRAY_TASK_COUNT", "3"),
                ("SLURM_ARRAY_TASK_MIN", "1")
            ]))
            .unwrap(),
            Some(Shard { index: 1, count: 3 })
        );
    }

    #[test]
    fn folder_names_of_speeds() {
        assert_eq!(fmt_speed(45.0), "45");
        assert_eq!(fmt_speed(47.5), "47.5");
        assert_eq!(fmt_speed(45.0000001), "45");
    }
}
