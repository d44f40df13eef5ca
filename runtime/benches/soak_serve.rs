//! Soak of `pushrec serve --stdio --scenario scenarios/case_a.toml`: streams
//! 10⁶ ticks (the recorded states of case A's pushed run, cycled, each with
//! fresh noise) through the server one line at a time, with one bad line
//! every `BAD_EVERY` lines, and reports throughput, round-trip p50 / p99 /
//! max, and the server's resident memory (VmRSS) from start to end. Every
//! good line's answer must equal, byte for byte, the answer to the same line
//! in a second stream without the bad lines; every bad line must get
//! `ok: false` with an error naming its line.
//!
//! `scripts/soak-serve [ticks]` (writes `bench/soak.md`).

use pushrec::scenario::Scenario;
use std::fmt::Write as _;
use std::io::{BufRead, BufReader, BufWriter, Write};
use std::process::{Child, ChildStdin, ChildStdout, Command, Stdio};
use std::time::Instant;

const SCENARIO: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/case_a.toml");
const BAD_EVERY: usize = 50;
const RSS_SAMPLES: usize = 10;

/// One recorded state: q, q̇ and the desired base pose.
struct State {
    q: [f64; 18],
    qd: [f64; 18],
    base_desired: [f64; 6],
}

fn recorded() -> Vec<State> {
    let scenario = Scenario::load(std::path::Path::new(SCENARIO)).expect("case A");
    let robot = pushrec_generated::built_robot().expect("robot");
    let run = pushrec::run::simulate(&scenario, &robot, &mut |_| {}).expect("run");
    run.samples.iter().map(|s| State { q: s.q, qd: s.qd, base_desired: s.base_desired }).collect()
}

/// A deterministic uniform number in [-1, 1) from `key` (splitmix64).
fn noise(key: u64) -> f64 {
    let mut z = key.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^= z >> 31;
    (z >> 11) as f64 / (1u64 << 52) as f64 - 1.0
}

/// Good request `k`: recorded state `k mod len`, q with ±1e-4 (m, rad) and q̇ with ±1e-2 (m/s, rad/s) noise.
fn good_line(states: &[State], k: usize, out: &mut String) {
    let s = &states[k % states.len()];
    let key = (k as u64) << 6;
    out.clear();
    let _ = write!(out, "{{\"t\": {:.3}, \"q\": [", k as f64 * 1e-3);
    for (i, v) in s.q.iter().enumerate() {
        let _ = write!(out, "{}{:e}", if i > 0 { "," } else { "" }, v + 1e-4 * noise(key + i as u64));
    }
    out.push_str("], \"qd\": [");
    for (i, v) in s.qd.iter().enumerate() {
        let _ = write!(out, "{}{:e}", if i > 0 { "," } else { "" }, v + 1e-2 * noise(key + 18 + i as u64));
    }
    let _ = write!(out, "], \"base_desired\": {:?}}}", s.base_desired);
}

/// Bad request number `n`: malformed JSON, wrong keys, lengths, types and values, in turn.
fn bad_line(n: usize, out: &mut String) {
    const BAD: [&str; 8] = [
        "{\"t\": 0.0, \"q\": [0.0, 0.0",
        "not json at all",
        "{\"t\": 0.0, \"q\": [], \"qd\": []}",
        "{\"q\": [1,2,3,4,5,6,7,8,9,10,11,12,13,14,15,16,17,18], \"qd\": \"fast\"}",
        "{\"qq\": 1}",
        "[1, 2, 3]",
        "{\"q\": [1e999,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0], \"qd\": [0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0]}",
        "{\"t\": null, \"q\": [0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0], \"qd\": [0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0]}",
    ];
    out.clear();
    out.push_str(BAD[n % BAD.len()]);
}

fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3))
}

struct Server {
    child: Child,
    input: BufWriter<ChildStdin>,
    output: BufReader<ChildStdout>,
}

fn start_server() -> Server {
    let mut child = Command::new(env!("CARGO_BIN_EXE_pushrec"))
        .args(["serve", "--stdio", "--scenario", SCENARIO])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .expect("start pushrec serve");
    let input = BufWriter::new(child.stdin.take().expect("stdin"));
    let output = BufReader::new(child.stdout.take().expect("stdout"));
    Server { child, input, output }
}

/// Resident memory of process `pid`, kB (VmRSS in /proc).
fn rss_kb(pid: u32) -> u64 {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap_or_default();
    status
        .lines()
        .find_map(|l| l.strip_prefix("VmRSS:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
        .unwrap_or(0)
}

/// What the soak saw.
struct Soak {
    seconds: f64,
    latency_ns: Vec<u64>,
    good_hashes: Vec<u64>,
    good_ok: usize,
    bad_lines: usize,
    bad_misanswered: Vec<String>,
    rss_kb: Vec<(usize, u64)>,
}

/// Streams `ticks` good lines, one bad line after every `BAD_EVERY - 1` good ones, in lockstep.
fn soak(states: &[State], ticks: usize) -> Soak {
    let mut server = start_server();
    let pid = server.child.id();
    let (mut line, mut answer) = (String::new(), String::new());
    let mut s = Soak {
        seconds: 0.0,
        latency_ns: Vec::with_capacity(ticks + ticks / BAD_EVERY + 1),
        good_hashes: Vec::with_capacity(ticks),
        good_ok: 0,
        bad_lines: 0,
        bad_misanswered: vec![],
        rss_kb: vec![],
    };
    let started = Instant::now();
    let (mut good, mut number) = (0, 0);
    while good < ticks {
        number += 1;
        let is_bad = number % BAD_EVERY == 0;
        match is_bad {
            true => bad_line(number / BAD_EVERY, &mut line),
            false => good_line(states, good, &mut line),
        }
        let sent = Instant::now();
        server.input.write_all(line.as_bytes()).and_then(|_| server.input.write_all(b"\n")).expect("send");
        server.input.flush().expect("flush");
        answer.clear();
        server.output.read_line(&mut answer).expect("answer");
        s.latency_ns.push(sent.elapsed().as_nanos() as u64);
        if is_bad {
            s.bad_lines += 1;
            let reply: serde_json::Value = serde_json::from_str(&answer).unwrap_or_default();
            let error = reply["error"].as_str().unwrap_or("");
            let named = reply["ok"] == false && error.starts_with(&format!("line {number}: "));
            if !named && s.bad_misanswered.len() < 5 {
                s.bad_misanswered.push(format!("line {number} {line:?} -> {}", answer.trim_end()));
            }
        } else {
            s.good_hashes.push(fnv1a(answer.as_bytes()));
            s.good_ok += usize::from(answer.contains("\"ok\":true"));
            if good == 0 || (good + 1) % (ticks / RSS_SAMPLES).max(1) == 0 {
                s.rss_kb.push((good + 1, rss_kb(pid)));
            }
            good += 1;
        }
    }
    s.seconds = started.elapsed().as_secs_f64();
    drop(server.input);
    server.child.wait().expect("server exits at end of input");
    s
}

/// The answers to the good lines alone, pipelined (a writer thread): their hashes and the throughput.
fn reference(states: &[State], ticks: usize) -> (Vec<u64>, f64) {
    let mut server = start_server();
    let started = Instant::now();
    let hashes = std::thread::scope(|scope| {
        let mut input = server.input;
        scope.spawn(move || {
            let mut line = String::new();
            for k in 0..ticks {
                good_line(states, k, &mut line);
                line.push('\n');
                input.write_all(line.as_bytes()).expect("send");
            }
        });
        let mut answer = String::new();
        let mut hashes = Vec::with_capacity(ticks);
        for _ in 0..ticks {
            answer.clear();
            server.output.read_line(&mut answer).expect("answer");
            hashes.push(fnv1a(answer.as_bytes()));
        }
        hashes
    });
    let seconds = started.elapsed().as_secs_f64();
    server.child.wait().expect("server exits");
    (hashes, ticks as f64 / seconds)
}

/// The CPU's model name from /proc/cpuinfo.
fn cpu_model() -> String {
    let info = std::fs::read_to_string("/proc/cpuinfo").unwrap_or_default();
    let model = info.lines().find_map(|l| l.strip_prefix("model name")).and_then(|l| l.split_once(':'));
    model.map_or_else(|| "this machine".to_string(), |(_, m)| m.trim().to_string())
}

fn percentile_us(sorted: &[u64], p: f64) -> f64 {
    sorted[((sorted.len() - 1) as f64 * p).round() as usize] as f64 * 1e-3
}

fn main() {
    let ticks: usize = std::env::args()
        .skip(1)
        .find(|a| !a.starts_with('-'))
        .map_or(1_000_000, |a| a.parse().unwrap_or_else(|_| panic!("ticks: {a:?} is not a count")));
    eprintln!("recording case A ...");
    let states = recorded();
    eprintln!("soak: {ticks} ticks, one bad line in {BAD_EVERY}, lockstep ...");
    let mut s = soak(&states, ticks);
    eprintln!("reference: the same good lines without bad ones, pipelined ...");
    let (expected, pipelined_rate) = reference(&states, ticks);
    let mismatched = s.good_hashes.iter().zip(&expected).filter(|(a, b)| a != b).count();
    let first_mismatch = s.good_hashes.iter().zip(&expected).position(|(a, b)| a != b);
    s.latency_ns.sort_unstable();
    let (rss_start, rss_end) = (s.rss_kb[0].1, s.rss_kb.last().expect("samples").1);
    let rss_max = s.rss_kb.iter().map(|r| r.1).max().unwrap_or(0);
    let rss_after_first_tenth = s.rss_kb.get(1).map_or(rss_start, |r| r.1);
    let lines = s.latency_ns.len();
    let mut md = String::new();
    let _ = writeln!(md, "# `pushrec serve --stdio` soak\n");
    let _ = writeln!(
        md,
        "`scripts/soak-serve {ticks}` on {} ({} logical CPUs, shared), scenario case A, states of its pushed run cycled with noise \
         (q ±1e-4, q̇ ±1e-2), one bad line in {BAD_EVERY} (8 kinds, in turn).\n",
        cpu_model(),
        std::thread::available_parallelism().map_or(0, |n| n.get())
    );
    let _ = writeln!(md, "| quantity | value |\n|---|---|");
    let _ = writeln!(md, "| good lines (ticks) | {ticks} |");
    let _ = writeln!(md, "| good lines answered `ok: true` | {} |", s.good_ok);
    let _ = writeln!(md, "| bad lines interleaved | {} |", s.bad_lines);
    let _ = writeln!(
        md,
        "| lockstep throughput (one line in flight) | {:.0} lines/s |",
        lines as f64 / s.seconds
    );
    let _ = writeln!(md, "| pipelined throughput (good lines only) | {pipelined_rate:.0} lines/s |");
    for (name, p) in [("p50", 0.5), ("p99", 0.99), ("p99.9", 0.999), ("max", 1.0)] {
        let _ = writeln!(md, "| round trip {name} | {:.1} µs |", percentile_us(&s.latency_ns, p));
    }
    let _ = writeln!(md, "| VmRSS after the first tick | {rss_start} kB |");
    let _ = writeln!(md, "| VmRSS after {} ticks | {rss_after_first_tenth} kB |", ticks / RSS_SAMPLES);
    let _ = writeln!(md, "| VmRSS at the end | {rss_end} kB (max {rss_max} kB) |");
    let _ = writeln!(md, "| good answers differing from the stream without bad lines | {mismatched} |");
    let _ = writeln!(
        md,
        "| bad lines not answered `ok: false` with their line number | {} |",
        s.bad_misanswered.len()
    );
    let samples: Vec<String> = s.rss_kb.iter().map(|(k, r)| format!("{k}: {r}")).collect();
    let _ = writeln!(md, "\nVmRSS (kB) by tick: {}", samples.join(", "));
    print!("{md}");
    if ticks >= 100_000 {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../bench/soak.md");
        std::fs::write(path, &md).expect("write bench/soak.md");
        eprintln!("wrote bench/soak.md");
    }
    let grew = rss_end > rss_after_first_tenth + 256;
    let failures = [
        (mismatched > 0, format!("{mismatched} good answers differ (first at tick {first_mismatch:?})")),
        (!s.bad_misanswered.is_empty(), format!("bad lines misanswered: {:?}", s.bad_misanswered)),
        (grew, format!("VmRSS grew from {rss_after_first_tenth} kB to {rss_end} kB")),
    ];
    let failed: Vec<&String> = failures.iter().filter(|f| f.0).map(|f| &f.1).collect();
    if !failed.is_empty() {
        eprintln!("SOAK FAILED: {failed:?}");
        std::process::exit(1);
    }
}
