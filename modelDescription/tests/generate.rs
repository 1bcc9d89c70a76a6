//! The generator against the FMI 2.0 rules it encodes.

use model_description::{
    Capabilities, Causality, DefaultExperiment, FmuInfo, GenerateError, Initial, Variability,
    Variable, generate, guid_of, validate, validate::legal_combination, xml::format_f64,
};

fn info(variables: &'static [Variable]) -> FmuInfo {
    FmuInfo {
        model_name: "Test",
        model_identifier: "Test",
        description: "test",
        version: "1",
        author: "a",
        license: "l",
        generation_tool: "t",
        variables,
        default_experiment: DefaultExperiment {
            start_time: 0.0,
            stop_time: 1.0,
            tolerance: 1e-6,
            step_size: 0.1,
        },
        capabilities: Capabilities {
            variable_step: true,
            get_set_state: false,
            serialize_state: false,
        },
        icon: model_description::Icon::Name,
    }
}

const GOOD: &[Variable] = &[
    Variable::independent("time", "t"),
    Variable::real_input("a", 0.0, "input <a> & \"b\"").unit("m"),
    Variable::real_output("y", "output")
        .unit("m")
        .depends_on(&["a"])
        .initially_from(&["k"]),
    Variable::real_parameter("k", 2.5, "gain")
        .unit("rad")
        .display("deg"),
    Variable::integer_parameter("n", 3, "count").int_range(1, 10),
    Variable::boolean_parameter("on", true, "switch"),
];

/// The table of FMI 2.0 §2.2.7 (checklist section A), written out.
#[test]
fn legal_combinations_are_exactly_the_standards_table() {
    use Causality as C;
    use Initial as I;
    use Variability as V;
    let causalities = [
        C::Parameter,
        C::CalculatedParameter,
        C::Input,
        C::Output,
        C::Local,
        C::Independent,
    ];
    let variabilities = [
        V::Constant,
        V::Fixed,
        V::Tunable,
        V::Discrete,
        V::Continuous,
    ];
    let initials = [None, Some(I::Exact), Some(I::Approx), Some(I::Calculated)];
    let expected = |c: C, v: V, i: Option<I>| -> bool {
        let allowed: &[Option<I>] = match (c, v) {
            (C::Parameter, V::Fixed | V::Tunable) => &[None, Some(I::Exact)],
            (C::CalculatedParameter, V::Fixed | V::Tunable) => {
                &[None, Some(I::Calculated), Some(I::Approx)]
            }
            (C::Input, V::Discrete | V::Continuous) => &[None],
            (C::Output, V::Constant) | (C::Local, V::Constant) => &[None, Some(I::Exact)],
            (C::Output | C::Local, V::Discrete | V::Continuous) => {
                &[None, Some(I::Calculated), Some(I::Exact), Some(I::Approx)]
            }
            (C::Local, V::Fixed | V::Tunable) => &[None, Some(I::Calculated), Some(I::Approx)],
            (C::Independent, V::Continuous) => &[None],
            _ => &[],
        };
        allowed.contains(&i)
    };
    let mut legal = 0;
    for c in causalities {
        for v in variabilities {
            for i in initials {
                assert_eq!(
                    legal_combination(c, v, i),
                    expected(c, v, i),
                    "{c:?} {v:?} {i:?}"
                );
                legal += usize::from(expected(c, v, i));
            }
        }
    }
    assert_eq!(
        legal, 39,
        "legal (causality, variability, initial) triples incl. absent initial"
    );
}

#[test]
fn generation_is_deterministic_and_the_guid_tracks_the_interface() {
    static CHANGED: &[Variable] = &[
        Variable::independent("time", "t"),
        Variable::real_input("a", 0.0, "input <a> & \"b\"").unit("m"),
        Variable::real_output("y", "output")
            .unit("m")
            .depends_on(&["a"])
            .initially_from(&["k"]),
        Variable::real_parameter("k", 2.6, "gain")
            .unit("rad")
            .display("deg"),
        Variable::integer_parameter("n", 3, "count").int_range(1, 10),
        Variable::boolean_parameter("on", true, "switch"),
    ];
    let a = generate(&info(GOOD)).expect("valid");
    let b = generate(&info(GOOD)).expect("valid");
    assert_eq!(a, b);
    let c = generate(&info(CHANGED)).expect("valid");
    assert_ne!(a.guid, c.guid, "a changed start value changes the GUID");
    assert!(a.xml.contains(&format!("guid=\"{}\"", a.guid)));
    assert_eq!(
        guid_of(&a.xml.replace(&a.guid, "")),
        a.guid,
        "GUID = hash of the XML with guid=\"\""
    );
    let g = a.guid.as_bytes();
    assert_eq!((g.len(), g[0], g[37], g[15]), (38, b'{', b'}', b'8'));
}

#[test]
fn xml_has_schema_order_escaping_and_explicit_empty_dependencies() {
    let x = generate(&info(GOOD)).expect("valid").xml;
    let pos = |s: &str| x.find(s).unwrap_or_else(|| panic!("missing {s} in\n{x}"));
    assert!(
        pos("<CoSimulation") < pos("<UnitDefinitions")
            && pos("<UnitDefinitions") < pos("<LogCategories")
    );
    assert!(
        pos("<LogCategories") < pos("<DefaultExperiment")
            && pos("<DefaultExperiment") < pos("<ModelVariables")
    );
    assert!(pos("<ModelVariables") < pos("<ModelStructure"));
    assert!(
        x.contains("description=\"input &lt;a&gt; &amp; &quot;b&quot;\""),
        "{x}"
    );
    assert!(
        x.contains("<Unknown index=\"3\" dependencies=\"2\"/>"),
        "{x}"
    );
    assert!(
        x.contains("<Unknown index=\"3\" dependencies=\"4\"/>"),
        "{x}"
    );
    assert!(x.contains("<DisplayUnit name=\"deg\" factor=\"57.29577951308232\"/>"));
    assert!(x.contains("canNotUseMemoryManagementFunctions=\"true\""));
    assert!(
        !x.contains("canGetAndSetFMUstate"),
        "absent flag means false"
    );
    assert!(
        x.contains("<Integer min=\"1\" max=\"10\" start=\"3\"/>"),
        "{x}"
    );
    assert!(x.contains("<Boolean start=\"true\"/>"));
    assert!(!x.contains("NaN") && !x.contains("inf"));
}

#[test]
fn illegal_tables_are_rejected_with_one_finding_each() {
    static CASES: &[(&[Variable], &str)] = &[
        (
            &[
                Variable::real_input("a", 0.0, ""),
                Variable::real_input("a", 0.0, ""),
            ],
            "not unique",
        ),
        (
            &[Variable::real_output("y", "").start(1.0)],
            "start value is not allowed",
        ),
        (
            &[Variable::real_input("a", 0.0, "").unit("furlong")],
            "not in the unit catalog",
        ),
        (
            &[Variable::real_input("a", 0.0, "").unit("m").display("deg")],
            "not a DisplayUnit",
        ),
        (
            &[Variable::real_input("a", 0.0, "").display("deg")],
            "requires a unit",
        ),
        (
            &[
                Variable::real_parameter("k", 1.0, ""),
                Variable::real_output("y", "").depends_on(&["k"]),
            ],
            "not an input",
        ),
        (
            &[Variable::real_output("y", "").depends_on(&["nope"])],
            "unknown dependency",
        ),
        (
            &[Variable::real_parameter("k", 5.0, "").range(0.0, 1.0)],
            "outside [min, max]",
        ),
        (
            &[Variable::real_parameter("k", f64::NAN, "")],
            "must be finite",
        ),
        (
            &[Variable::real_input("a", 0.0, "").tunable()],
            "illegal combination",
        ),
        (
            &[Variable::real_input("a", 0.0, "line\nbreak")],
            "control characters",
        ),
        (
            &[Variable::real_input("a", 0.0, "").initially_from(&["a"])],
            "not an initial unknown",
        ),
    ];
    for (vars, fragment) in CASES {
        let findings = validate(&info(vars));
        assert!(
            findings.iter().any(|f| f.contains(fragment)),
            "{fragment}: {findings:?}"
        );
        assert!(matches!(
            generate(&info(vars)),
            Err(GenerateError::Invalid(_))
        ));
    }
    assert!(validate(&info(GOOD)).is_empty());
    let mut bad = info(GOOD);
    bad.model_identifier = "not an identifier";
    assert!(validate(&bad).iter().any(|f| f.contains("C identifier")));
}

#[test]
fn doubles_round_trip() {
    for x in [
        0.0,
        -0.0196,
        1.0 / 3.0,
        57.29577951308232,
        1e-300,
        -1e300,
        12345678.9,
        5e-324,
        f64::MAX,
    ] {
        let s = format_f64(x);
        assert_eq!(s.parse::<f64>().ok(), Some(x), "{s}");
    }
}
