//! Every parser of user input, fed arbitrary bytes, arbitrary values in
//! otherwise good files, and mutated good files: none panics, and every
//! refusal names where (file, field or line) and what is wrong.

use proptest::prelude::*;
use pushrec::protocol::parse_state;
use pushrec::scenario::Scenario;
use pushrec::sweep::spec::SweepSpec;

const CASE_A: &str = include_str!("../../scenarios/case_a.toml");
const QUICK: &str = include_str!("../../sweeps/quick.toml");

/// Scenario fields holding one number, as they appear in case A (table.key).
const SCENARIO_FIELDS: [(&str, &str); 6] = [
    ("duration", "duration = 8.0"),
    ("terrain.mu", "mu = 0.25"),
    ("push.force", "force = 250.0"),
    ("push.start", "start = 0.5"),
    ("push.duration", "duration = 0.1\n"),
    ("control.kp[0]", "kp = [10.0,"),
];

/// Spec fields holding one number, as they appear in quick.toml.
const SPEC_FIELDS: [(&str, &str); 6] = [
    ("bisection.upper", "upper = 1600.0"),
    ("bisection.tolerance", "tolerance = 20.0"),
    ("bisection.horizon", "horizon = 3.0"),
    ("criterion.position", "position = 0.01"),
    ("criterion.dwell", "dwell = 0.5"),
    ("durations[0]", "durations = [0.1"),
];

/// A field's allowed range as the README and the error messages state it.
/// `cross` is a further lower bound that another field imposes in the file
/// under test (an error then names one of the listed fields instead).
struct Range {
    field: &'static str,
    lo: f64,
    hi: f64,
    cross: Option<(f64, &'static [&'static str])>,
}

impl Range {
    const fn new(field: &'static str, lo: f64, hi: f64) -> Range {
        Range { field, lo, hi, cross: None }
    }
    fn own(&self, v: f64) -> bool {
        v.is_finite() && self.lo <= v && v <= self.hi
    }
    fn contains(&self, v: f64) -> bool {
        self.own(v) && self.cross.is_none_or(|(least, _)| v >= least)
    }
    /// The fields an error for `v` may name.
    fn named(&self, v: f64) -> Vec<&'static str> {
        match self.cross {
            Some((_, others)) if self.own(v) => others.to_vec(),
            _ => vec![self.field],
        }
    }
}

/// The ranges of the fields the proptests below probe in case A
/// (case A's push ends at 0.6 s and its last snapshot is at 4 s).
const SCENARIO_RANGES: [Range; 6] = [
    Range { field: "duration", lo: 1e-3, hi: 600.0, cross: Some((4.0, &["push.start", "snapshots["])) },
    Range::new("terrain.mu", 0.0, 10.0),
    Range::new("push.force", 0.0, 1e5),
    Range::new("push.start", 0.0, 8.0),
    Range::new("push.duration", 0.0, 8.0),
    Range::new("control.kp[0]", 0.0, 1e6),
];

/// The same for quick.toml (its dwell is 0.5 s, so the horizon must be longer).
const SPEC_RANGES: [Range; 6] = [
    Range {
        field: "bisection.upper",
        lo: 0.0,
        hi: 1e5,
        cross: Some((f64::from_bits(1), &["bisection.upper"])),
    },
    Range::new("bisection.tolerance", 1e-3, 1e5),
    Range { field: "bisection.horizon", lo: 0.01, hi: 600.0, cross: Some((0.5, &["criterion.dwell"])) },
    Range::new("criterion.position", 1e-6, 1.0),
    Range::new("criterion.dwell", 0.0, 3.0),
    Range::new("durations[0]", 1e-3, 10.0),
];

/// A TOML literal for any f64 (TOML spells the non-finite ones nan, inf, -inf).
fn toml_number(v: f64) -> String {
    match v {
        v if v.is_nan() => "nan".into(),
        v if v == f64::INFINITY => "inf".into(),
        v if v == f64::NEG_INFINITY => "-inf".into(),
        v => format!("{v:e}"),
    }
}

/// Numbers that probe the ranges: huge, tiny, negative, non-finite.
fn probe() -> impl Strategy<Value = f64> {
    prop_oneof![
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(f64::NEG_INFINITY),
        Just(-1.0),
        Just(0.0),
        Just(1e300),
        -1e7..1e7f64,
        any::<f64>(),
    ]
}

/// Replaces the number after the `=` (or `[`) of `pattern` in `text` by `value`.
fn with_value(text: &str, pattern: &str, value: &str) -> String {
    let cut = pattern.rfind(['=', '[']).map_or(0, |i| i + 1);
    let (head, number) = pattern.split_at(cut);
    let number_len = number.trim_end_matches([',', '\n']).len();
    let replaced = format!("{head} {value}{}", &number[number_len..]);
    text.replacen(pattern, &replaced, 1)
}

/// The char boundary at or before `at % (len + 1)`.
fn boundary(text: &str, at: usize) -> usize {
    let mut i = at % (text.len() + 1);
    while !text.is_char_boundary(i) {
        i -= 1;
    }
    i
}

/// Deletes `n` bytes at `at` and inserts `ins` there.
fn mutate(text: &str, at: usize, n: usize, ins: &str) -> String {
    let mut s = text.to_string();
    let a = boundary(&s, at);
    let b = boundary(&s, a + n).max(a);
    s.replace_range(a..b, ins);
    s
}

/// A TOML error names its line (toml's messages do) or the field at fault.
fn located(message: &str) -> bool {
    message.contains("line ") || message.contains('.') || message.contains('[') || message.contains("missing")
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

    #[test]
    fn scenario_arbitrary_text_never_panics(text in any::<String>()) {
        if let Err(e) = Scenario::parse(&text) {
            prop_assert!(!e.message.is_empty());
            prop_assert_eq!(&e.file, "<scenario>");
        }
    }

    #[test]
    fn scenario_out_of_range_values_name_their_field(k in 0usize..SCENARIO_FIELDS.len(), v in probe()) {
        let (field, pattern) = SCENARIO_FIELDS[k];
        let text = with_value(CASE_A, pattern, &toml_number(v));
        prop_assert_ne!(&text, CASE_A, "pattern {} not found", pattern);
        let range = SCENARIO_RANGES.iter().find(|r| r.field == field).expect("field has a range");
        match Scenario::parse(&text) {
            Ok(_) => prop_assert!(range.contains(v), "{} = {} was accepted", field, v),
            Err(e) => {
                prop_assert!(!range.contains(v), "{} = {} was refused: {}", field, v, e);
                prop_assert!(range.named(v).iter().any(|f| e.message.starts_with(f)), "{}: {}", field, e);
            }
        }
    }

    #[test]
    fn scenario_mutations_are_refused_with_a_location(at in any::<usize>(), n in 0usize..24, ins in "[a-z_=\\[\\]\" .0-9\n-]{0,10}") {
        if let Err(e) = Scenario::parse(&mutate(CASE_A, at, n, &ins)) {
            prop_assert!(located(&e.message), "{}", e);
        }
    }

    #[test]
    fn spec_arbitrary_text_never_panics(text in any::<String>()) {
        if let Err(e) = SweepSpec::parse(&text, "fuzz.toml") {
            prop_assert!(e.to_string().starts_with("fuzz.toml: "), "{}", e);
        }
    }

    #[test]
    fn spec_out_of_range_values_name_their_field(k in 0usize..SPEC_FIELDS.len(), v in probe()) {
        let (field, pattern) = SPEC_FIELDS[k];
        let text = with_value(QUICK, pattern, &toml_number(v));
        prop_assert_ne!(&text, QUICK, "pattern {} not found", pattern);
        let range = SPEC_RANGES.iter().find(|r| r.field == field).expect("field has a range");
        match SweepSpec::parse(&text, "quick.toml") {
            Ok(_) => prop_assert!(range.contains(v), "{} = {} was accepted", field, v),
            Err(e) => {
                let m = e.to_string();
                prop_assert!(!range.contains(v), "{} = {} was refused: {}", field, v, m);
                prop_assert!(range.named(v).iter().any(|f| m.starts_with(&format!("quick.toml: {f}"))), "{}: {}", field, m);
            }
        }
    }

    #[test]
    fn spec_mutations_are_refused_with_a_location(at in any::<usize>(), n in 0usize..24, ins in "[a-z_=\\[\\]\" .0-9\n-]{0,10}") {
        if let Err(e) = SweepSpec::parse(&mutate(QUICK, at, n, &ins), "quick.toml") {
            let m = e.to_string();
            prop_assert!(m.starts_with("quick.toml: ") && located(&m), "{}", m);
        }
    }

    #[test]
    fn state_line_arbitrary_text_names_the_line(text in any::<String>(), line in 1usize..10_000) {
        if let Err(e) = parse_state(&text, line) {
            prop_assert_eq!(e.line, line);
            let prefix = format!("line {line}: ");
            prop_assert!(e.to_string().starts_with(&prefix), "{}", e);
            prop_assert!(!e.problem.is_empty());
        }
    }

    #[test]
    fn state_line_bad_values_name_the_key(
        q_len in 0usize..20,
        bad in prop_oneof![Just("null"), Just("\"x\""), Just("[]"), Just("1e999"), Just("true"), Just("{}")],
        at in 0usize..18,
        key in prop_oneof![Just("q"), Just("qd")],
    ) {
        let good = vec!["0.1"; 18].join(",");
        let mut values = vec!["0.0"; 18];
        values[at] = bad;
        let broken = values.join(",");
        let (q, qd) = if key == "q" { (broken, good) } else { (good, broken) };
        let line = format!("{{\"q\": [{q}], \"qd\": [{qd}]}}");
        let err = parse_state(&line, 7).expect_err("a bad value");
        let quoted = format!("\"{key}\"");
        prop_assert!(err.problem.contains(&quoted) || err.problem.contains("malformed"), "{}", err);
        let short = format!("{{\"q\": [{}], \"qd\": [{}]}}", vec!["0"; q_len].join(","), vec!["0"; 18].join(","));
        if q_len != 18 {
            let err = parse_state(&short, 3).expect_err("wrong length");
            let found = format!("found {q_len}");
            prop_assert!(err.problem.contains(&found), "{}", err);
        }
    }
}

#[test]
fn scenario_unknown_key_and_zero_direction_are_named() {
    let e = Scenario::parse(&CASE_A.replace("[push]", "[push]\nforse = 1.0")).expect_err("unknown key");
    assert!(e.message.contains("forse") && e.message.contains("line"), "{e}");
    let e = Scenario::parse(&CASE_A.replace("direction = [1.0, 0.0, 0.0]", "direction = [0.0, 0.0, 0.0]"))
        .expect_err("zero direction");
    assert!(e.message.contains("push.direction"), "{e}");
}

#[test]
fn spec_structural_errors_are_named() {
    let cases = [
        (QUICK.replace("directions = 16", "directions = 4"), "directions = 4"),
        (QUICK.replace("directions = 16", "directions = 16\ndirections_deg = [0.0]"), "not both"),
        (QUICK.replace("directions = 16", ""), "missing directions"),
        (QUICK.replace("name = \"optimal\"", "name = \"paper\""), "used twice"),
        (QUICK.replace("name = \"optimal\"", "name = \"opt,imal\""), "variants[2].name"),
        (
            QUICK.replace("gains = \"damped\"", "gains = \"damped\"\nkp = [1.0, 1.0, 1.0, 1.0, 1.0, 1.0]"),
            "not both",
        ),
        (QUICK.replace("upper = 1600.0", "upper = 0.0"), "bisection.upper"),
        (QUICK.replace("[criterion]", "[criterion]\npace = 1"), "unknown field `pace`"),
        (QUICK.replace("[criterion]", "[criterion]\nspeed = -1.0"), "criterion.speed"),
        (QUICK.replace("kind = \"flat\"", "kind = \"ice\""), "unknown variant `ice`"),
        (QUICK.replace("dwell = 0.5", "dwell = 9.0"), "criterion.dwell"),
        (format!("{QUICK}\n[noise]\nq = 2.0\n"), "noise.q"),
    ];
    for (text, expected) in cases {
        let e = SweepSpec::parse(&text, "quick.toml").expect_err(expected);
        assert!(e.to_string().contains(expected), "expected {expected:?} in: {e}");
    }
}

#[test]
fn the_shipped_specs_parse() {
    for (name, text) in [("quick", QUICK), ("envelope", include_str!("../../sweeps/envelope.toml"))] {
        let spec = SweepSpec::parse(text, name).unwrap_or_else(|e| panic!("{e}"));
        assert!(spec.direction_list().len() >= 16, "{name}");
    }
    let envelope = SweepSpec::parse(include_str!("../../sweeps/envelope.toml"), "envelope").expect("parses");
    assert_eq!(envelope.variant_list().len(), 36, "3 laws × 3 stability × ± friction rows × 2 gain sets");
    assert_eq!(envelope.terrains.len(), 3);
}

#[test]
fn on_violation_is_read_from_the_scenario() {
    let text = |extra: &str| {
        format!(
            "name = \"t\"\nduration = 3.0\n[control]\nkp = [1,1,1,1,1,1]\nkv = [1,1,1,1,1,1]\n\
             [terrain]\nkind = \"flat\"\nmu = 0.8\n[sim]\nsubsteps = 2\n{extra}"
        )
    };
    let default = pushrec::scenario::Scenario::parse(&text("")).unwrap();
    assert_eq!(default.sim.on_violation, pushrec_sim::OnViolation::Hold);
    let stop = pushrec::scenario::Scenario::parse(&text("on_violation = \"stop\"")).unwrap();
    assert_eq!(stop.sim.on_violation, pushrec_sim::OnViolation::Stop);
    assert!(pushrec::scenario::Scenario::parse(&text("on_violation = \"maybe\"")).is_err());
}

/// A small scenario in which no field constrains another's range.
const PLAIN: &str = r#"
name = "plain"
duration = 8.0
snapshots = []
[control]
kp = [1.0, 1.0, 1.0, 1.0, 1.0, 1.0]
kv = [1.0, 1.0, 1.0, 1.0, 1.0, 1.0]
weights = [1.0, 1.0, 1.0, 1.0, 1.0, 1.0]
mu = 0.5
[terrain]
kind = "flat"
mu = 0.25
[push]
force = 100.0
direction = [1.0, 1.0, 0.0]
point = [0.0, 0.0, 0.0]
start = 0.0
duration = 0.0
[sim]
"#;

/// Every numeric scenario field with the range the validator must enforce.
fn every_scenario_range() -> Vec<(String, f64, f64)> {
    let mut ranges: Vec<(String, f64, f64)> = [
        ("duration", 1e-3, 600.0),
        ("control.rate_hz", 10.0, 1e5),
        ("control.min_edge_moment", 0.0, 1e4),
        ("control.min_normal_force", 0.0, 1e4),
        ("control.force_regularization", 0.0, 1e3),
        ("control.max_normal_force_rate", 1.0, 1e9),
        ("control.foot_damping", 0.0, 1e4),
        ("control.pyramid_rotation_deg", -90.0, 90.0),
        ("control.mu", 0.0, 10.0),
        ("terrain.mu", 0.0, 10.0),
        ("terrain.incline_deg", -45.0, 45.0),
        ("terrain.stiffness", 1.0, 1e9),
        ("terrain.damping", 0.0, 1e7),
        ("push.force", 0.0, 1e5),
        ("push.start", 0.0, 8.0),
        ("push.duration", 0.0, 8.0),
        ("sim.baumgarte_hz", 0.0, 1e4),
        ("sim.noise_q", 0.0, 1.0),
        ("sim.noise_qd", 0.0, 10.0),
    ]
    .iter()
    .map(|&(f, lo, hi)| (f.to_string(), lo, hi))
    .collect();
    for (key, lo, hi) in [("kp", 0.0, 1e6), ("kv", 0.0, 1e6), ("weights", 1e-9, 1e9)] {
        ranges.extend((0..6).map(|i| (format!("control.{key}[{i}]"), lo, hi)));
    }
    for (key, lo, hi) in [("direction", -1e3, 1e3), ("point", -10.0, 10.0)] {
        ranges.extend((0..3).map(|i| (format!("push.{key}[{i}]"), lo, hi)));
    }
    ranges
}

/// `text` with `path` ("table.key" or "table.key[i]") set to `value`.
fn set_field(text: &str, path: &str, value: toml::Value) -> String {
    let mut doc: toml::Table = text.parse().expect("base parses");
    let (path, index) = match path.split_once('[') {
        Some((p, i)) => (p, Some(i.trim_end_matches(']').parse::<usize>().expect("index"))),
        None => (path, None),
    };
    let (table, key) = path.rsplit_once('.').map_or((None, path), |(t, k)| (Some(t), k));
    let table = match table {
        Some(t) => doc.get_mut(t).and_then(toml::Value::as_table_mut).expect("table"),
        None => &mut doc,
    };
    if path == "terrain.incline_deg" {
        table.insert("kind".into(), toml::Value::String("incline".into()));
    }
    match index {
        Some(i) => table.get_mut(key).and_then(toml::Value::as_array_mut).expect("array")[i] = value,
        None => drop(table.insert(key.into(), value)),
    }
    toml::to_string(&doc).expect("serialises")
}

/// Values just outside `[lo, hi]`, and the non-finite and huge ones.
fn outside(lo: f64, hi: f64) -> [f64; 7] {
    let step = |b: f64| (b.abs() * 1e-6).max(1e-12);
    [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, lo - step(lo), hi + step(hi), -1e300, 1e300]
}

#[test]
fn every_scenario_field_refuses_exactly_the_values_outside_its_range() {
    Scenario::parse(PLAIN).expect("the plain scenario parses");
    for (field, lo, hi) in every_scenario_range() {
        for v in [lo, hi, 0.5 * (lo + hi)] {
            let text = set_field(PLAIN, &field, toml::Value::Float(v));
            if let Err(e) = Scenario::parse(&text) {
                panic!("{field} = {v} is inside [{lo}, {hi}] but was refused: {e}");
            }
        }
        for v in outside(lo, hi) {
            let e = Scenario::parse(&set_field(PLAIN, &field, toml::Value::Float(v)))
                .expect_err(&format!("{field} = {v} is outside [{lo}, {hi}] but was accepted"));
            let expected = format!("{field} = {v} is out of range [{lo}, {hi}]");
            assert_eq!(e.message, expected, "{field} = {v}");
        }
    }
    for (n, ok) in [(0, false), (1, true), (1000, true), (1001, false)] {
        let result = Scenario::parse(&set_field(PLAIN, "sim.substeps", toml::Value::Integer(n)));
        assert_eq!(result.is_ok(), ok, "sim.substeps = {n}: {result:?}");
        if let Err(e) = result {
            assert!(e.message.starts_with(&format!("sim.substeps = {n} is out of range")), "{e}");
        }
    }
}

/// Every numeric sweep-spec field (spec `QUICK`, dwell 0.5 s, horizon 3 s) and its range.
const EVERY_SPEC_RANGE: [(&str, f64, f64); 10] = [
    ("bisection.lower", 0.0, 1e5),
    ("bisection.tolerance", 1e-3, 1e5),
    ("bisection.horizon", 0.5, 600.0),
    ("criterion.position", 1e-6, 1.0),
    ("criterion.angle", 1e-6, 1.0),
    ("criterion.dwell", 0.0, 3.0),
    ("durations[0]", 1e-3, 10.0),
    ("push_start", 0.0, 60.0),
    ("direction_offset_deg", -360.0, 360.0),
    ("terrains.mu", 0.0, 10.0),
];

#[test]
fn every_spec_field_refuses_exactly_the_values_outside_its_range() {
    // The upper bound must stay above the lower one: test lower against an upper of 1e5.
    let base = QUICK.replace("upper = 1600.0", "upper = 1e5");
    for (field, lo, hi) in EVERY_SPEC_RANGE {
        let text = |v: f64| match field {
            "terrains.mu" => {
                base.replace("kind = \"flat\"", &format!("kind = \"flat\"\nmu = {}", toml_number(v)))
            }
            _ => set_field(&base, field, toml::Value::Float(v)),
        };
        let name = if field == "terrains.mu" { "terrains[0].mu" } else { field };
        for v in [lo, hi, 0.5 * (lo + hi)] {
            if field == "bisection.lower" && v == hi {
                continue; // lower = upper is refused by the ordering rule, tested below
            }
            if let Err(e) = SweepSpec::parse(&text(v), "quick.toml") {
                panic!("{field} = {v} is inside [{lo}, {hi}] but was refused: {e}");
            }
        }
        for v in outside(lo, hi) {
            let e = SweepSpec::parse(&text(v), "quick.toml")
                .expect_err(&format!("{field} = {v} is outside [{lo}, {hi}] but was accepted"));
            let m = e.to_string();
            let own = format!("quick.toml: {name} = {v} is out of range");
            let dwell = "quick.toml: criterion.dwell = 0.5 is out of range";
            let upper = "quick.toml: bisection.upper";
            assert!(
                m.starts_with(&own)
                    || (field == "bisection.horizon" && m.starts_with(dwell))
                    || (field == "bisection.lower" && m.starts_with(upper)),
                "{field} = {v}: {m}"
            );
        }
    }
    let e = SweepSpec::parse(&QUICK.replace("upper = 1600.0", "upper = 0.0"), "quick.toml")
        .expect_err("upper = lower");
    assert!(e.to_string().contains("bisection.upper = 0 must be above bisection.lower = 0"), "{e}");
}

/// A scenario that sets only the required fields gets the documented defaults,
/// and the values derived from a scenario are the ones it states.
#[test]
fn scenario_defaults_and_derived_values() {
    use pushrec_control::{Backend, StabilityModel, TorqueLaw};
    let minimal = "name = \"m\"\nduration = 3.0\n[control]\nkp = [1,2,3,4,5,6]\nkv = [6,5,4,3,2,1]\n\
                   [terrain]\nkind = \"flat\"\nmu = 0.4\n";
    let s = Scenario::parse(minimal).expect("minimal scenario");
    let c = &s.control;
    assert_eq!((c.rate_hz, c.weights, c.friction_rows), (1000.0, [1.0; 6], true));
    assert_eq!(
        (c.torque_law, c.stability, c.backend),
        (TorqueLaw::Paper, StabilityModel::Full, Backend::Dense)
    );
    assert_eq!((c.min_edge_moment, c.min_normal_force, c.force_regularization), (0.0, 0.0, 1e-6));
    assert_eq!((c.mu, c.pyramid_rotation_deg, s.push.is_none()), (None, 0.0, true));
    assert_eq!(s.snapshots, vec![0.0, 0.5, 0.6, 0.8, 1.2, 2.0]);
    assert_eq!(s.controller_mu(), 0.4, "the controller assumes the terrain's μ by default");
    assert_eq!(s.control_dt(), 1e-3);

    // PLAIN: control.mu = 0.5 over a terrain of 0.25, a push along (1, 1, 0).
    let plain = Scenario::parse(PLAIN).expect("plain");
    assert_eq!(plain.controller_mu(), 0.5);
    let d = plain.push.expect("push").direction;
    let h = std::f64::consts::FRAC_1_SQRT_2;
    assert!((d[0] - h).abs() < 1e-15 && (d[1] - h).abs() < 1e-15 && d[2] == 0.0, "unit direction: {d:?}");
    // The zero-direction test is on |d|² < 1e-12: a direction of length 1e-6 is still one.
    let along_x = |x: f64| {
        let t = set_field(PLAIN, "push.direction[0]", toml::Value::Float(x));
        set_field(&t, "push.direction[1]", toml::Value::Float(0.0))
    };
    let shortest = Scenario::parse(&along_x(1e-6)).expect("|d| = 1e-6 is a direction");
    assert_eq!(shortest.push.expect("push").direction, [1.0, 0.0, 0.0]);
    let e = Scenario::parse(&along_x(0.999e-6)).expect_err("shorter than 1e-6");
    assert!(e.message.contains("push.direction must not be the zero vector"), "{e}");
    let fast =
        Scenario::parse(&set_field(PLAIN, "control.rate_hz", toml::Value::Float(250.0))).expect("250 Hz");
    assert_eq!(fast.control_dt(), 0.004);

    // The pyramid turned 30° about the normal of flat ground: t1 = (cos 30°, sin 30°, 0).
    let turned = Scenario::parse(&set_field(PLAIN, "control.pyramid_rotation_deg", toml::Value::Float(30.0)))
        .expect("turned");
    let frames = turned.pyramid_frames(&pushrec_sim::Ground::new(&turned.terrain));
    let (c30, s30) = (30f64.to_radians().cos(), 30f64.to_radians().sin());
    for f in frames {
        let want = nalgebra::Matrix3::new(c30, -s30, 0.0, s30, c30, 0.0, 0.0, 0.0, 1.0);
        assert!((f - want).amax() < 1e-15, "{f}");
    }

    // The controller settings carry the scenario's values and the URDF's ±30 N·m efforts.
    let robot = pushrec_generated::built_robot().expect("robot");
    let mut edited = Scenario::parse(PLAIN).expect("plain");
    edited.control.min_edge_moment = 3.0;
    edited.control.min_normal_force = 4.0;
    edited.control.force_regularization = 5e-3;
    edited.control.torque_law = TorqueLaw::Optimal;
    edited.control.stability = StabilityModel::Zmp;
    edited.control.friction_rows = false;
    edited.control.backend = Backend::Clarabel;
    edited.control.kp = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
    edited.control.kv = [6.0, 5.0, 4.0, 3.0, 2.0, 1.0];
    edited.control.weights = [2.0; 6];
    let cs = edited.controller_settings(&robot).expect("limits");
    assert_eq!((cs.kp, cs.kv, cs.weights), (edited.control.kp, edited.control.kv, [2.0; 6]));
    assert_eq!(
        (cs.torque_law, cs.stability, cs.friction_rows),
        (TorqueLaw::Optimal, StabilityModel::Zmp, false)
    );
    assert_eq!((cs.backend, cs.min_edge_moment, cs.min_normal_force), (Backend::Clarabel, 3.0, 4.0));
    assert_eq!((cs.force_regularization, cs.mu), (5e-3, 0.5));
    assert_eq!(cs.torque_limits, [30.0; 12]);
    let mass: f64 = robot.model.total_mass();
    assert!(cs.total_mass == mass && mass > 10.0, "{}", cs.total_mass);
}

/// `serve`'s optional `"t"`: absent is `None`, a number is read, anything else
/// (a string, null, an array) is refused naming the key and the line.
#[test]
fn optional_numbers_are_read_or_refused_by_name() {
    use pushrec::protocol::{optional_number, parse_object};
    let read = |text: &str| optional_number(&parse_object(text, 4).expect("object"), "t", 4);
    assert_eq!(read("{}"), Ok(None));
    assert_eq!(read("{\"t\": 1.5}"), Ok(Some(1.5)));
    assert_eq!(read("{\"t\": -2}"), Ok(Some(-2.0)));
    for (bad, kind) in [("\"now\"", "a string"), ("null", "null"), ("[1]", "an array"), ("true", "a boolean")]
    {
        let e = read(&format!("{{\"t\": {bad}}}")).expect_err(bad);
        assert_eq!(e.to_string(), format!("line 4: \"t\" must be a finite number, found {kind}"));
    }
}

/// `Scenario::load` names the file in its errors: one it cannot read, and one
/// whose value is out of range (the message as `parse` gives it).
#[test]
fn scenario_load_errors_name_the_file() {
    let missing = std::path::Path::new("/nonexistent/pushrec/none.toml");
    let e = Scenario::load(missing).expect_err("no such file");
    assert_eq!(e.file, missing.display().to_string());
    assert!(e.message.starts_with("cannot read: "), "{e}");
    let dir = std::env::temp_dir().join(format!("pushrec-load-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let path = dir.join("bad.toml");
    std::fs::write(&path, set_field(PLAIN, "terrain.mu", toml::Value::Float(-1.0))).expect("write");
    let e = Scenario::load(&path).expect_err("mu = -1");
    assert_eq!(e.to_string(), format!("{}: terrain.mu = -1 is out of range [0, 10]", path.display()));
    std::fs::write(&path, PLAIN).expect("write");
    assert_eq!(Scenario::load(&path).expect("loads"), Scenario::parse(PLAIN).expect("parses"));
    std::fs::remove_dir_all(&dir).ok();
}
