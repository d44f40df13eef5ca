//! `pushrec sweep --resume` after a `kill -9`: the binary is killed once some
//! bisections are in its journal, resumed, and its outputs must equal those
//! of an uninterrupted run byte for byte, having rerun only what was missing.
//! A journal of another spec or shard is refused, and so is merging the
//! unfinished folder.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

const DIRECTIONS: usize = 6;

/// Six directions, one variant, coarse tolerance, short horizon; `tolerance` varies the spec.
fn spec(dir: &Path, name: &str, tolerance: f64) -> PathBuf {
    let base = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/case_a.toml");
    let text = format!(
        r#"
name = "resume"
base = "{base}"
directions_deg = [0.0, 60.0, 120.0, 180.0, 240.0, 300.0]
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
tolerance = {tolerance}
horizon = 0.5

[criterion]
position = 0.05
angle = 0.05
dwell = 0.1
"#
    );
    std::fs::create_dir_all(dir).expect("tmp dir");
    let path = dir.join(name);
    std::fs::write(&path, text).expect("spec");
    path
}

fn fresh(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("sweep_resume").join(name);
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn pushrec(args: &[&str]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_pushrec"));
    c.args(args).env("RAYON_NUM_THREADS", "1").stdin(Stdio::null());
    c
}

fn run(args: &[&str]) -> Output {
    pushrec(args).output().expect("pushrec runs")
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

fn journal_rows(dir: &Path) -> usize {
    std::fs::read_to_string(dir.join("journal.csv")).map_or(0, |t| t.matches('\n').count().saturating_sub(1))
}

/// Starts the sweep, waits until `rows` bisections are journaled, and kills it (SIGKILL).
fn kill_part_way(spec: &str, out: &str, rows: usize) {
    let mut child = pushrec(&["sweep", spec, "--out", out]).stdout(Stdio::null()).spawn().expect("spawn");
    let started = Instant::now();
    while journal_rows(Path::new(out)) < rows {
        assert!(child.try_wait().expect("wait").is_none(), "the sweep ended before it could be killed");
        assert!(started.elapsed() < Duration::from_secs(120), "no bisection finished in 120 s");
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().expect("SIGKILL");
    let status = child.wait().expect("wait");
    assert!(!status.success(), "killed, not finished");
}

fn read(dir: &Path, file: &str) -> Vec<u8> {
    std::fs::read(dir.join(file)).unwrap_or_else(|e| panic!("{}: {e}", dir.join(file).display()))
}

#[test]
fn a_killed_sweep_resumes_to_the_bytes_of_an_uninterrupted_one() {
    let specs = fresh("specs");
    let spec_path = spec(&specs, "resume.toml", 200.0);
    let spec_arg = spec_path.to_str().expect("utf-8 path");
    let (full, killed) = (fresh("full"), fresh("killed"));
    let (full_arg, killed_arg) = (full.to_str().expect("utf-8"), killed.to_str().expect("utf-8"));

    let whole = run(&["sweep", spec_arg, "--out", full_arg]);
    assert!(whole.status.success(), "{}", text(&whole.stderr));

    kill_part_way(spec_arg, killed_arg, 2);
    let kept = journal_rows(&killed);
    assert!((2..DIRECTIONS).contains(&kept), "{kept} of {DIRECTIONS} bisections journaled at the kill");
    // A torn last record, as a write cut short would leave: dropped on reading.
    let mut journal = read(&killed, "journal.csv");
    journal.extend_from_slice(b"5,300.000,0.1000,flat,consistent-high,4");
    std::fs::write(killed.join("journal.csv"), journal).expect("tear the journal");

    let merged = fresh("merged");
    let refused = run(&["sweep-merge", killed_arg, "--out", merged.to_str().expect("utf-8")]);
    assert!(
        text(&refused.stderr).contains("unfinished shard"),
        "merge of a killed run: {}",
        text(&refused.stderr)
    );

    let other = spec(&specs, "other.toml", 100.0);
    let refused = run(&["sweep", other.to_str().expect("utf-8"), "--out", killed_arg, "--resume"]);
    assert!(!refused.status.success(), "another spec must not resume this journal");
    assert!(text(&refused.stderr).contains("belongs to another run"), "{}", text(&refused.stderr));
    let refused = run(&["sweep", spec_arg, "--out", killed_arg, "--resume", "--shard", "0/2"]);
    assert!(
        text(&refused.stderr).contains("belongs to another run"),
        "another shard: {}",
        text(&refused.stderr)
    );

    let resumed = run(&["sweep", spec_arg, "--out", killed_arg, "--resume"]);
    assert!(resumed.status.success(), "{}", text(&resumed.stderr));
    let said = format!("{DIRECTIONS} bisections");
    let stdout = text(&resumed.stdout);
    assert!(stdout.contains(&said), "{stdout}");
    let count: usize = stdout
        .lines()
        .find_map(|l| l.strip_suffix(" of them resumed from journal.csv"))
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no resume count in {stdout:?}"));
    assert!(count >= kept && count < DIRECTIONS, "resumed {count}, journaled {kept} before the kill");
    assert!(text(&resumed.stderr).contains("dropped 1 torn or damaged line"), "{}", text(&resumed.stderr));
    for file in ["results.csv", "sweep.json", "sweep.md"] {
        assert_eq!(read(&full, file), read(&killed, file), "{file}: resumed and uninterrupted runs differ");
    }
    assert_eq!(journal_rows(&killed), DIRECTIONS, "the journal now holds every bisection once");
}
