//! A sweep is deterministic: the same shard run twice gives a byte-identical
//! results.csv, and merging shards 0/2 and 1/2 gives the unsharded sweep.

use pushrec::sweep::{merge, run_sweep, Shard, SweepOptions};
use std::path::{Path, PathBuf};

/// Two directions, one variant, coarse tolerance, short horizon.
fn tiny_spec(dir: &Path) -> PathBuf {
    let base = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/case_a.toml");
    let text = format!(
        r#"
name = "tiny"
base = "{base}"
directions_deg = [0.0, 90.0]
durations = [0.1]
push_start = 0.1

[[terrains]]
name = "flat"
kind = "flat"

[[variants]]
name = "consistent-high"
torque_law = "consistent"
gains = "high"

[bisection]
lower = 0.0
upper = 800.0
tolerance = 200.0
horizon = 0.5

[criterion]
position = 0.05
angle = 0.05
dwell = 0.1
"#
    );
    std::fs::create_dir_all(dir).expect("tmp dir");
    let path = dir.join("tiny.toml");
    std::fs::write(&path, text).expect("spec");
    path
}

fn out(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("sweep_determinism").join(name);
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn run(spec: &Path, name: &str, shard: Shard) -> PathBuf {
    let dir = out(name);
    run_sweep(spec, &dir, &SweepOptions { shard, progress: false, resume: false }).expect("sweep runs");
    dir
}

fn read(dir: &Path, file: &str) -> Vec<u8> {
    std::fs::read(dir.join(file)).unwrap_or_else(|e| panic!("{}: {e}", dir.join(file).display()))
}

#[test]
fn shards_are_byte_identical_and_merge_to_the_full_sweep() {
    let spec = tiny_spec(&out("spec"));
    let first = run(&spec, "shard0_a", Shard { index: 0, count: 2 });
    let again = run(&spec, "shard0_b", Shard { index: 0, count: 2 });
    assert_eq!(read(&first, "results.csv"), read(&again, "results.csv"), "same shard, different results.csv");
    let second = run(&spec, "shard1", Shard { index: 1, count: 2 });
    let full = run(&spec, "full", Shard::ALL);
    let merged = out("merged");
    let outcome = merge(&[second, first], &merged).expect("merge");
    assert!(outcome.complete);
    for file in ["results.csv", "sweep.json", "sweep.md"] {
        assert_eq!(read(&full, file), read(&merged, file), "{file} of merge and full sweep differ");
    }
    let csv = String::from_utf8(read(&full, "results.csv")).expect("utf-8");
    assert_eq!(csv.lines().count(), 3, "header and two rows:\n{csv}");
    assert!(full.join("polar_flat_0.100s.png").exists() && full.join("polar_flat_0.100s.svg").exists());
}

#[test]
fn merge_refuses_missing_shards_and_foreign_folders() {
    let spec = tiny_spec(&out("spec_refuse"));
    let only = run(&spec, "refuse_shard1", Shard { index: 1, count: 2 });
    let err = merge(std::slice::from_ref(&only), &out("refuse_merged")).expect_err("a shard is missing");
    assert!(err.to_string().contains("1 of 2 jobs are missing"), "{err}");
    let empty = out("refuse_empty");
    std::fs::create_dir_all(&empty).expect("dir");
    let err = merge(&[only, empty.clone()], &out("refuse_merged2")).expect_err("no sweep.json");
    assert!(err.to_string().contains("sweep.json"), "{err}");
}

#[test]
fn shard_syntax_is_checked() {
    assert_eq!("1/3".parse::<Shard>().expect("ok"), Shard { index: 1, count: 3 });
    for bad in ["3/3", "1", "a/2", "0/0", "-1/2"] {
        let err = bad.parse::<Shard>().expect_err(bad);
        assert!(err.to_string().contains(bad), "{err}");
    }
}
