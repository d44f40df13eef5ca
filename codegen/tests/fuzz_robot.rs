//! Robot loading never panics: arbitrary texts and mutated versions of the
//! StarlETH files are either loaded or refused with an error that names the
//! file (robot.toml or the URDF), the element and the problem.

use proptest::prelude::*;
use pushrec_codegen::{Robot, RobotError};
use std::path::Path;

const TOML: &str = include_str!("../../robots/starleth18/robot.toml");
const URDF: &str = include_str!("../../robots/starleth18/starleth18.urdf");

fn load(toml: &str, urdf: &str) -> Result<Robot, RobotError> {
    Robot::from_texts(toml, Path::new("robot.toml"), urdf, Path::new("robot.urdf"))
}

/// A refusal names one of the two files, an element and a problem.
fn assert_located(result: Result<Robot, RobotError>) -> Result<(), TestCaseError> {
    if let Err(e) = result {
        prop_assert!(e.file == Path::new("robot.toml") || e.file == Path::new("robot.urdf"), "file of {e}");
        prop_assert!(!e.element.trim().is_empty(), "element of {e}");
        prop_assert!(!e.problem.trim().is_empty(), "problem of {e}");
        prop_assert!(e.to_string().starts_with(&format!("{}: ", e.file.display())), "{e}");
    }
    Ok(())
}

/// One edit of a text: delete, insert or replace a span, or swap a number.
#[derive(Debug, Clone)]
enum Mutation {
    Delete(usize, usize),
    Insert(usize, String),
    Replace(usize, usize, String),
    Number(usize, String),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    let junk = prop_oneof![
        "[<>/=\"' a-zA-Z0-9_.\\-\\[\\]\n]{0,12}",
        Just("<joint name=\"x\" type=\"revolute\">".to_string()),
        Just("<link name=\"base\"/>".to_string()),
        Just("[[legs]]\n".to_string()),
        Just("nan".to_string()),
    ];
    let number = prop_oneof![
        Just("nan".to_string()),
        Just("inf".to_string()),
        Just("-1e308".to_string()),
        Just("0".to_string()),
        Just("-0.5".to_string()),
        Just("1e400".to_string()),
        Just("".to_string()),
        Just("1 2".to_string()),
        any::<f64>().prop_map(|v| v.to_string()),
    ];
    prop_oneof![
        (any::<usize>(), 0usize..64).prop_map(|(a, n)| Mutation::Delete(a, n)),
        (any::<usize>(), junk.clone()).prop_map(|(a, s)| Mutation::Insert(a, s)),
        (any::<usize>(), 0usize..16, junk).prop_map(|(a, n, s)| Mutation::Replace(a, n, s)),
        (any::<usize>(), number).prop_map(|(k, s)| Mutation::Number(k, s)),
    ]
}

/// The char boundary at or before `at % (len + 1)`.
fn boundary(text: &str, at: usize) -> usize {
    let mut i = at % (text.len() + 1);
    while !text.is_char_boundary(i) {
        i -= 1;
    }
    i
}

fn apply(text: &str, m: &Mutation) -> String {
    let mut s = text.to_string();
    match m {
        Mutation::Delete(a, n) => {
            let a = boundary(&s, *a);
            let b = boundary(&s, a + n);
            s.replace_range(a..b.max(a), "");
        }
        Mutation::Insert(a, ins) => s.insert_str(boundary(&s, *a), ins),
        Mutation::Replace(a, n, ins) => {
            let a = boundary(&s, *a);
            let b = boundary(&s, a + n).max(a);
            s.replace_range(a..b, ins);
        }
        Mutation::Number(k, num) => {
            let spans = number_spans(&s);
            if !spans.is_empty() {
                let (a, b) = spans[k % spans.len()];
                s.replace_range(a..b, num);
            }
        }
    }
    s
}

/// Byte ranges of the numbers in a text.
fn number_spans(s: &str) -> Vec<(usize, usize)> {
    let bytes = s.as_bytes();
    let mut spans = vec![];
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i].is_ascii_digit() || (bytes[i] == b'-' && bytes.get(i + 1).is_some_and(u8::is_ascii_digit))
        {
            let start = i;
            i += 1;
            while i < bytes.len() && (bytes[i].is_ascii_digit() || b".eE-+".contains(&bytes[i])) {
                i += 1;
            }
            spans.push((start, i));
        } else {
            i += 1;
        }
    }
    spans
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_texts_are_refused_with_a_location(toml in any::<String>(), urdf in any::<String>()) {
        assert_located(load(&toml, &urdf))?;
        assert_located(load(TOML, &urdf))?;
        assert_located(load(&toml, URDF))?;
    }

    #[test]
    fn arbitrary_bytes_as_lossy_text_are_refused_with_a_location(bytes in proptest::collection::vec(any::<u8>(), 0..512)) {
        let text = String::from_utf8_lossy(&bytes);
        assert_located(load(TOML, &text))?;
        assert_located(load(&text, URDF))?;
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn mutated_urdf_loads_or_is_refused_with_a_location(edits in proptest::collection::vec(mutation(), 1..4)) {
        let urdf = edits.iter().fold(URDF.to_string(), |s, m| apply(&s, m));
        assert_located(load(TOML, &urdf))?;
    }

    #[test]
    fn mutated_robot_toml_loads_or_is_refused_with_a_location(edits in proptest::collection::vec(mutation(), 1..4)) {
        let toml = edits.iter().fold(TOML.to_string(), |s, m| apply(&s, m));
        assert_located(load(&toml, URDF))?;
    }
}

#[test]
fn a_non_finite_mass_is_refused_naming_the_link() {
    let urdf = URDF.replacen(r#"<mass value="0.5"/>"#, r#"<mass value="NaN"/>"#, 1);
    let err = load(TOML, &urdf).expect_err("NaN mass");
    assert_eq!(err.file, Path::new("robot.urdf"));
    assert!(err.element.contains("SHANK"), "{err}");
}

#[test]
fn malformed_xml_is_refused_with_its_position() {
    let err = load(TOML, "<robot name=\"x\"><link name=\"a\"></robot>").expect_err("mismatched tags");
    assert_eq!(err.element, "document");
    assert!(err.problem.contains("1:"), "XML errors give line:column: {err}");
}

#[test]
fn malformed_toml_is_refused_with_its_line() {
    let err = load("urdf = \"x.urdf\"\n[[legs]\n", URDF).expect_err("bad toml");
    assert_eq!(err.file, Path::new("robot.toml"));
    assert!(err.problem.contains("line 2"), "{err}");
}

#[test]
fn a_negative_effort_limit_is_refused() {
    let urdf = URDF.replacen(r#"effort="30""#, r#"effort="-30""#, 1);
    match load(TOML, &urdf) {
        Ok(_) => panic!("a negative effort limit was accepted"),
        Err(err) => assert!(err.problem.contains("effort"), "{err}"),
    }
}
