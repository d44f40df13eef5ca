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
        if let Err(e) = Scenario::parse(&text) {
            prop_assert!(e.message.contains(field) || e.message.contains("push.start"), "{}: {}", field, e);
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
        if let Err(e) = SweepSpec::parse(&text, "quick.toml") {
            let m = e.to_string();
            prop_assert!(m.contains(field) || m.contains("criterion.dwell"), "{}: {}", field, m);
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
        (QUICK.replace("[criterion]", "[criterion]\nspeed = 1"), "unknown field `speed`"),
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
