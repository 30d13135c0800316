//! The campaign evaluation's peak memory does not grow with the number of records beyond the
//! per-block score vectors it returns (#12: "peak memory does not grow with the number of
//! records"). The peak resident set of this test process (Linux `VmHWM`, reset before each
//! evaluation by writing 5 to `/proc/self/clear_refs`) is read around `evaluate` on two
//! synthetic stores (`common/synthetic.rs`), one ten times the other.
//!
//! Independent reference: what the evaluation must keep per SA block is a fixed number of
//! `f64` (the σ of each detector, the difference signal's RMS and kurtosis, and for healthy
//! training blocks one leave-one-out calibration HI per detector), at most 8 of them here,
//! and a growing `Vec` may hold twice its length: 8 × 8 B × 2 = 128 B per block, plus 1 MiB
//! for page granularity and the allocator's free lists. Keeping each healthy block's features
//! instead (about 150 named values here, ≥ 40 B each with its name, twice: all healthy blocks
//! and a copy of the training ones) costs ≥ 10 kB per healthy block, ~9 MB more on the large
//! store, and fails the bound.

#![allow(clippy::expect_used)]

// One test in this binary: the peak resident set is the process's.

mod common;

use common::synthetic;
use gear_experiment::OutDir;
use gear_experiment::campaign::evaluate;

/// `VmRSS` and `VmHWM` of this process, bytes.
fn rss_and_peak() -> Option<(usize, usize)> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let field = |name: &str| -> Option<usize> {
        let line = status.lines().find(|l| l.starts_with(name))?;
        let kb: usize = line.split_whitespace().nth(1)?.parse().ok()?;
        Some(kb * 1024)
    };
    Some((field("VmRSS:")?, field("VmHWM:")?))
}

/// Resets `VmHWM` to the current resident set (Linux ≥ 4.0).
fn reset_peak() -> bool {
    std::fs::write("/proc/self/clear_refs", "5").is_ok()
}

/// Peak resident set above the level at the start, in bytes, while `evaluate` runs on a
/// store of `healthy` healthy and `faulty` faulty records per state; and the number of SA
/// blocks. `None` where the peak cannot be reset and read.
fn evaluation_peak(healthy: usize, faulty: usize) -> Option<(usize, usize)> {
    let r = synthetic::campaign(healthy, faulty);
    let dir = std::env::temp_dir().join(format!(
        "gearlab-eval-memory-{}-{healthy}-{faulty}",
        std::process::id()
    ));
    synthetic::write_store(&r, &dir);
    let out = OutDir::create(dir.join("report")).expect("report folder");
    if !reset_peak() {
        return None;
    }
    let (base, _) = rss_and_peak()?;
    let ev = evaluate::evaluate(&r, &dir, &out).expect("evaluation");
    let (_, peak) = rss_and_peak()?;
    let peak = peak.saturating_sub(base);
    // The evaluation is sound: every faulty row was scored, with an AUC.
    let rows = ev.rows();
    assert_eq!(rows.len(), r.states.len());
    assert!(rows.iter().skip(1).all(|x| x.sensitive.auc.is_some()));
    drop(ev);
    let _ = std::fs::remove_dir_all(&dir);
    Some((peak, synthetic::cases(&r) * synthetic::BLOCKS_PER_CASE))
}

#[test]
fn evaluation_peak_memory_grows_only_by_the_score_vectors() {
    let (Some((small, small_blocks)), Some((large, large_blocks))) =
        (evaluation_peak(20, 4), evaluation_peak(200, 40))
    else {
        eprintln!("skipped: the peak resident set cannot be reset here (/proc/self/clear_refs)");
        return;
    };
    let growth = large.saturating_sub(small);
    let allowed = (1 << 20) + 128 * (large_blocks - small_blocks);
    eprintln!(
        "evaluation peak resident set: {small} B for {small_blocks} blocks, {large} B for \
         {large_blocks} blocks; growth {growth} B, allowed {allowed} B"
    );
    assert!(
        growth <= allowed,
        "peak resident set grew by {growth} B from {small_blocks} to {large_blocks} blocks \
         ({:.0} B per block, at most 128)",
        growth as f64 / (large_blocks - small_blocks) as f64
    );
}
