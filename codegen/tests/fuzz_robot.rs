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

/// A robot that loaded has no non-finite number and no negative mass anywhere.
fn assert_sane(result: &Result<Robot, RobotError>) -> Result<(), TestCaseError> {
    if let Ok(robot) = result {
        let text = format!("{:?} {:?}", robot.model, robot.torque_limits);
        prop_assert!(
            !text.contains("NaN") && !text.contains("inf"),
            "a loaded robot holds a non-finite value: {text}"
        );
        for body in &robot.model.bodies {
            let m = &body.mass;
            prop_assert!(m.mass >= 0.0, "{}: mass {}", body.name, m.mass);
            let i = &m.inertia;
            let scale = 1.0 + i.iter().flatten().fold(0.0f64, |a, v| a.max(v.abs()));
            let tol = 1e-12 * scale;
            for (r, c) in [(0, 1), (0, 2), (1, 2)] {
                prop_assert!((i[r][c] - i[c][r]).abs() <= tol, "{}: inertia not symmetric", body.name);
            }
            // Positive semi-definite: every principal minor is non-negative.
            let minor = |a: usize, b: usize| i[a][a] * i[b][b] - i[a][b] * i[b][a];
            let det = i[0][0] * minor(1, 2) - i[0][1] * (i[1][0] * i[2][2] - i[1][2] * i[2][0])
                + i[0][2] * (i[1][0] * i[2][1] - i[1][1] * i[2][0]);
            let minors = [i[0][0], i[1][1], i[2][2], minor(0, 1), minor(0, 2), minor(1, 2), det];
            prop_assert!(
                minors.iter().all(|&x| x >= -tol * scale * scale),
                "{}: inertia {:?} not PSD",
                body.name,
                i
            );
        }
        for limit in robot.torque_limits.iter().flatten() {
            prop_assert!(*limit >= 0.0, "torque limit {}", limit);
        }
    }
    Ok(())
}

/// Picks the good value for a choice below 8, else one of the bad ones.
fn pick<'a>(choice: u8, good: &'a str, bad: &[&'a str]) -> &'a str {
    match choice {
        0..8 => good,
        c => bad[usize::from(c - 8) % bad.len()],
    }
}

/// A well-formed URDF + robot.toml of a quadruped whose every element is the
/// good one or, where `choices` say so, a bad one (wrong joint type, axis,
/// mass, inertia, origin, effort, parent or name): the loader's semantic
/// checks are reached, not only the XML tokenizer.
fn structured_robot(choices: &[u8]) -> (String, String) {
    let mut c = choices.iter().copied().cycle();
    let mut next = || c.next().unwrap_or(0);
    let mut urdf = String::from("<?xml version=\"1.0\"?>\n<robot name=\"fuzz\">\n");
    let base_mass = pick(next(), "40", &["-1", "nan", "0"]);
    urdf += &format!(
        "<link name=\"base\"><inertial><mass value=\"{base_mass}\"/>\
         <inertia ixx=\"0.5\" ixy=\"0\" ixz=\"0\" iyy=\"0.9\" iyz=\"0\" izz=\"1.3\"/></inertial></link>\n"
    );
    let mut toml = String::from("urdf = \"robot.urdf\"\n");
    for (leg, (x, y)) in
        [("LF", (0.25, 0.185)), ("LH", (-0.25, 0.185)), ("RH", (-0.25, -0.185)), ("RF", (0.25, -0.185))]
    {
        let names = [format!("{leg}_HAA"), format!("{leg}_HFE"), format!("{leg}_KFE")];
        let links = [format!("{leg}_HIP"), format!("{leg}_THIGH"), format!("{leg}_SHANK")];
        let mut parent = "base".to_string();
        for k in 0..3 {
            let kind = pick(next(), "revolute", &["prismatic", "floating", "planar", "continuous", "screw"]);
            let axis = pick(next(), if k == 0 { "1 0 0" } else { "0 1 0" }, &["0 0 0", "nan 0 0", "1 1"]);
            let origin = if k == 0 { format!("{x} {y} 0") } else { "0 0 -0.2".to_string() };
            let origin = pick(next(), &origin, &["nan 0 0", "0 0", "1e400 0 0"]).to_string();
            let effort = pick(next(), "30", &["-5", "nan", ""]);
            let parent_link = pick(next(), &parent, &["nowhere", links[k].as_str()]).to_string();
            urdf += &format!(
                "<joint name=\"{}\" type=\"{kind}\"><parent link=\"{parent_link}\"/><child link=\"{}\"/>\
                 <origin xyz=\"{origin}\" rpy=\"0 0 0\"/><axis xyz=\"{axis}\"/>\
                 <limit lower=\"-2\" upper=\"2\" effort=\"{effort}\" velocity=\"20\"/></joint>\n",
                names[k], links[k]
            );
            let mass = pick(next(), "1", &["-1", "nan", "inf"]);
            let inertia =
                pick(next(), "0.01 0.01 0.001", &["-0.01 0.01 0.01", "0.01 0.01 0.05", "nan 0.01 0.01"]);
            let i: Vec<&str> = inertia.split(' ').collect();
            urdf += &format!(
                "<link name=\"{}\"><inertial><origin xyz=\"0 0 -0.05\"/><mass value=\"{mass}\"/>\
                 <inertia ixx=\"{}\" ixy=\"0\" ixz=\"0\" iyy=\"{}\" iyz=\"0\" izz=\"{}\"/></inertial></link>\n",
                links[k], i[0], i[1], i[2]
            );
            parent = links[k].clone();
        }
        let foot_parent = pick(next(), &parent, &["base", "nowhere"]).to_string();
        urdf += &format!(
            "<joint name=\"{leg}_FOOT_JOINT\" type=\"fixed\"><parent link=\"{foot_parent}\"/>\
             <child link=\"{leg}_FOOT\"/><origin xyz=\"0 0 -0.2\"/></joint>\n<link name=\"{leg}_FOOT\"/>\n"
        );
        let joint_list = pick(next(), "", &["missing", "swapped"]);
        let joints = match joint_list {
            "missing" => format!("[\"{}\", \"{}\"]", names[0], names[1]),
            "swapped" => format!("[\"{}\", \"{}\", \"{}\"]", names[1], names[0], names[2]),
            _ => format!("[\"{}\", \"{}\", \"{}\"]", names[0], names[1], names[2]),
        };
        toml += &format!("[[legs]]\nname = \"{leg}\"\njoints = {joints}\nfoot = \"{leg}_FOOT\"\n");
    }
    urdf += "</robot>\n";
    (toml, urdf)
}

#[test]
fn the_structured_robot_with_only_good_choices_loads() {
    let (toml, urdf) = structured_robot(&[0]);
    let robot = load(&toml, &urdf).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(robot.model.legs.len(), 4);
    assert!((robot.model.total_mass() - 52.0).abs() < 1e-12, "{}", robot.model.total_mass());
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn structured_robots_load_sane_or_are_refused_with_a_location(choices in proptest::collection::vec(0u8..12, 64)) {
        let (toml, urdf) = structured_robot(&choices);
        let result = load(&toml, &urdf);
        assert_sane(&result)?;
        if let Err(e) = &result {
            // Past the tokenizer: the error is about robot content, not XML syntax.
            prop_assert_ne!(&e.element, "document", "{}", e);
        }
        assert_located(result)?;
    }

    #[test]
    fn mutated_files_that_load_are_sane(edits in proptest::collection::vec(mutation(), 1..4), urdf_side in any::<bool>()) {
        let (toml, urdf) = if urdf_side {
            (TOML.to_string(), edits.iter().fold(URDF.to_string(), |s, m| apply(&s, m)))
        } else {
            (edits.iter().fold(TOML.to_string(), |s, m| apply(&s, m)), URDF.to_string())
        };
        assert_sane(&load(&toml, &urdf))?;
    }
}
