//! Property tests of the document parsers: no input, however malformed, makes them panic, and every
//! rejection names its fields. Valid examples mutated at random paths reach deep into validation,
//! where arbitrary bytes alone would stop at the first syntax error.

use super::{parse_outcomes_csv, parse_region_spec, parse_scenario, parse_search_spec};
use proptest::prelude::*;
use serde_json::Value;

fn example(name: &str) -> Value {
    let path = format!("{}/../../examples/{name}", env!("CARGO_MANIFEST_DIR"));
    serde_json::from_str(&std::fs::read_to_string(path).expect("the example exists")).expect("JSON")
}

/// Every parser, on the same bytes; each may accept or reject, none may panic.
fn parse_all(bytes: &[u8]) {
    let checks: [(&str, Result<(), super::Invalid>); 4] = [
        ("scenario", parse_scenario(bytes).map(drop)),
        ("region", parse_region_spec(bytes).map(drop)),
        ("search", parse_search_spec(bytes).map(drop)),
        ("bench csv", parse_outcomes_csv(bytes).map(drop)),
    ];
    for (what, r) in checks {
        if let Err(e) = r {
            assert!(!e.0.is_empty(), "{what}: a rejection without a reason");
            for f in &e.0 {
                assert!(f.pointer.is_empty() || f.pointer.starts_with('/'), "{what}: bad pointer {:?}", f.pointer);
            }
        }
    }
}

/// Leaves that break documents: extremes, wrong types, degenerate values.
fn leaf() -> impl Strategy<Value = Value> {
    prop_oneof![
        Just(Value::Null),
        any::<bool>().prop_map(Value::Bool),
        any::<i64>().prop_map(Value::from),
        any::<f64>().prop_filter("JSON has no NaN", |f| f.is_finite()).prop_map(Value::from),
        prop_oneof![Just(0.0), Just(-0.0), Just(-1.0), Just(1e-300), Just(1e300), Just(f64::MAX), Just(1e-9)]
            .prop_map(Value::from),
        "[a-z_]{0,12}".prop_map(Value::String),
        Just(serde_json::json!([])),
        Just(serde_json::json!({})),
        Just(serde_json::json!([[0, 0], [0, 0], [0, 0]])),
        Just(serde_json::json!([[0, 0], [1, 1], [1, 0], [0, 1]])),
    ]
}

fn json() -> impl Strategy<Value = Value> {
    leaf().prop_recursive(4, 48, 6, |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 0..6).prop_map(Value::Array),
            prop::collection::vec(("[a-z_]{1,10}", inner), 0..6).prop_map(|kv| Value::Object(kv.into_iter().collect())),
        ]
    })
}

/// Replaces the value reached by following `path` (indexes taken modulo each container's size; the
/// walk stops early at a leaf or an empty container).
fn mutate(doc: &mut Value, path: &[usize], replacement: Value) {
    let Some((&step, rest)) = path.split_first() else {
        *doc = replacement;
        return;
    };
    match doc {
        Value::Object(m) if !m.is_empty() => {
            let key = m.keys().nth(step % m.len()).cloned().expect("a key");
            mutate(m.get_mut(&key).expect("the key"), rest, replacement);
        }
        Value::Array(a) if !a.is_empty() => {
            let n = a.len();
            mutate(&mut a[step % n], rest, replacement);
        }
        _ => *doc = replacement,
    }
}

const EXAMPLES: [&str; 5] =
    ["fig4-disc.json", "fig7-rectangle.json", "table1-a.json", "fig11-rectangle.json", "fig16-search.json"];

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_bytes_never_panic_a_parser(bytes in prop::collection::vec(any::<u8>(), 0..256)) {
        parse_all(&bytes);
    }

    #[test]
    fn arbitrary_json_never_panics_a_parser(doc in json()) {
        parse_all(doc.to_string().as_bytes());
    }

    #[test]
    fn a_valid_example_mutated_anywhere_never_panics_a_parser(
        which in 0..EXAMPLES.len(),
        mutations in prop::collection::vec((prop::collection::vec(any::<usize>(), 0..6), leaf()), 1..4),
    ) {
        let mut doc = example(EXAMPLES[which]);
        for (path, value) in mutations {
            mutate(&mut doc, &path, value);
        }
        parse_all(doc.to_string().as_bytes());
    }

    #[test]
    fn arbitrary_csv_rows_never_panic_the_bench_parser(
        rows in prop::collection::vec(prop::collection::vec("[-+0-9.eE a-z]{0,8}", 0..7), 0..20),
    ) {
        let mut text = String::from("x,y,theta,success,fingertip,notes\n");
        for r in rows {
            text.push_str(&r.join(","));
            text.push('\n');
        }
        parse_all(text.as_bytes());
    }
}
