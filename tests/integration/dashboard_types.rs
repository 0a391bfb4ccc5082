//! The dashboard's hand-written document types (`web-ui/src/types.ts`) stay those of the API: every
//! interface there names the OpenAPI components of `api/openapi.json` it mirrors (kept current by
//! `api::the_openapi_document_is_current`), each of its fields must be a property of them, and each
//! property they require must be one of its fields. String unions that mirror an enum component must
//! list its values. A renamed component, a field dropped or renamed on either side, or a new
//! interface that says nothing about what it mirrors fails here instead of in a browser.

use serde_json::Value;
use std::collections::{BTreeMap, BTreeSet};

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// Each interface of types.ts and the components it mirrors: a name, or a prefix ending in `*` for
/// a generic interface (every matching component, at least one). An interface listed with no
/// component mirrors none (the reason is beside it).
const MIRRORS: &[(&str, &[&str])] = &[
    ("Page", &["Page_*"]),
    ("FieldError", &["FieldError"]),
    ("Problem", &["Problem"]),
    ("FingersSpec", &["FingersDoc"]),
    ("HandSpec", &["HandDoc"]),
    ("SupportSpec", &["SupportDoc"]),
    ("Range", &["RangeDoc"]),
    ("Stored", &["StoredObject", "StoredHand", "StoredErrorRegion", "StoredScenario", "StoredSpace"]),
    ("OutlineReport", &["OutlineReportDoc"]),
    ("PartPreview", &["PartDoc"]),
    ("Progress", &["ProgressDoc"]),
    ("GridResult", &["GridResultDoc"]),
    ("RegionResult", &["RegionResultDoc"]),
    ("CertificateChange", &["CertificateChangeDoc"]),
    ("Certificate", &["CertificateDoc"]),
    ("SearchCertificate", &["SearchCertificateDoc"]),
    ("JobFields", &["JobFields"]),
    ("RegionJob", &["RegionJobDoc"]),
    ("RegionSummary", &["RegionSummaryDoc"]),
    ("RegionListItem", &["RegionListItemDoc"]),
    ("Trial", &["TrialDoc"]),
    ("SearchResult", &["SearchResultDoc"]),
    ("Proposal", &["ProposalDoc"]),
    ("SearchJob", &["SearchJobDoc"]),
    ("Geometry", &["GeometryDoc"]),
    ("Optimum", &["OptimumDoc"]),
    ("Pose", &["PoseDoc"]),
    ("Contact", &["ContactDoc"]),
    ("TrajectoryPoint", &["TrajectoryPoint"]),
    ("SimulationResult", &["SimulationResultDoc"]),
    ("AgreementCounts", &["AgreementCounts"]),
    ("Agreement", &["AgreementDoc"]),
    ("CheckedOutcome", &["CheckedOutcome"]),
    ("FingertipModel", &["FingertipModel"]),
    ("Verification", &["VerificationDoc"]),
    ("Side", &["SideDoc"]),
    ("Comparison", &["ComparisonDoc"]),
    ("FitRange", &["FitRangeDoc"]),
    ("BenchTrial", &["BenchOutcomeDoc"]),
    ("CalibrationSpec", &["CalibrationSpecDoc"]),
    ("ProfilePoint", &["ProfilePointDoc"]),
    ("CalibrationResult", &["CalibrationResultDoc"]),
    ("CalibrationJob", &["CalibrationJob"]),
    ("AppliedCalibration", &["Applied"]),
    ("DesignHand", &["DesignHandDoc"]),
    // A search's optimum inside a design's part (the component shares its name with the search
    // route's OptimumDoc, which has more fields).
    ("DesignOptimum", &[]),
    ("DesignPart", &["DesignPartDoc"]),
    ("DesignCandidate", &["DesignCandidateDoc"]),
    ("DesignBest", &["DesignBestDoc"]),
    ("DesignResult", &["DesignResultDoc"]),
    ("DesignJob", &["DesignJobDoc"]),
];

/// String unions of types.ts and the enum components they mirror.
const ENUMS: &[(&str, &str)] = &[("JobStatus", "JobStatus")];

/// An interface of types.ts: its fields (with those it inherits) by name, `true` when optional.
type Fields = BTreeMap<String, bool>;

#[test]
fn the_dashboards_types_mirror_the_openapi_components() {
    let ts = std::fs::read_to_string(format!("{ROOT}/web-ui/src/types.ts")).unwrap();
    let doc: Value =
        serde_json::from_str(&std::fs::read_to_string(format!("{ROOT}/api/openapi.json")).unwrap()).unwrap();
    let schemas = doc["components"]["schemas"].as_object().expect("the document has component schemas");
    let source = strip_comments(&ts);
    let interfaces = interfaces(&source);
    assert!(interfaces.len() >= 30, "types.ts was not read: {} interfaces", interfaces.len());

    let mut problems = Vec::new();
    let mirrors: BTreeMap<&str, &[&str]> = MIRRORS.iter().copied().collect();
    for (name, fields) in &interfaces {
        let Some(patterns) = mirrors.get(name.as_str()) else {
            problems.push(format!("interface {name}: say in MIRRORS which OpenAPI component it mirrors"));
            continue;
        };
        for pattern in *patterns {
            let components: Vec<&String> = match pattern.strip_suffix('*') {
                Some(prefix) => schemas.keys().filter(|k| k.starts_with(prefix)).collect(),
                None => schemas.keys().filter(|k| k == pattern).collect(),
            };
            if components.is_empty() {
                problems.push(format!("interface {name}: no component {pattern} in api/openapi.json"));
            }
            for component in components {
                let (properties, required) = properties(schemas, &schemas[component]);
                for field in fields.keys().filter(|f| !properties.contains(*f)) {
                    problems.push(format!("{name}.{field}: {component} has no property {field}"));
                }
                for property in required.iter().filter(|p| !fields.contains_key(*p)) {
                    problems.push(format!("{name}: {component} requires {property}, which the interface lacks"));
                }
            }
        }
    }
    for name in mirrors.keys().filter(|m| !interfaces.contains_key(**m)) {
        problems.push(format!("MIRRORS names {name}, which types.ts no longer declares"));
    }
    for (alias, component) in ENUMS {
        let values = string_union(&source, alias);
        let expected: BTreeSet<String> = schemas[*component]["enum"]
            .as_array()
            .unwrap_or_else(|| panic!("{component} is not an enum"))
            .iter()
            .map(|v| v.as_str().unwrap().to_string())
            .collect();
        if values != expected {
            problems.push(format!("type {alias} is {values:?}; the component {component} is {expected:?}"));
        }
    }
    assert!(problems.is_empty(), "web-ui/src/types.ts and api/openapi.json disagree:\n{}", problems.join("\n"));
}

/// The properties and required properties of a schema, through `$ref` and `allOf`.
fn properties(schemas: &serde_json::Map<String, Value>, schema: &Value) -> (BTreeSet<String>, BTreeSet<String>) {
    if let Some(target) = schema["$ref"].as_str() {
        let name = target.strip_prefix("#/components/schemas/").expect("a local reference");
        return properties(schemas, &schemas[name]);
    }
    let mut names: BTreeSet<String> =
        schema["properties"].as_object().map(|p| p.keys().cloned().collect()).unwrap_or_default();
    let mut required: BTreeSet<String> = schema["required"]
        .as_array()
        .map(|r| r.iter().map(|v| v.as_str().unwrap().to_string()).collect())
        .unwrap_or_default();
    for part in schema["allOf"].as_array().into_iter().flatten() {
        let (n, r) = properties(schemas, part);
        names.extend(n);
        required.extend(r);
    }
    (names, required)
}

/// The source without its comments (`//` to the end of the line, `/* … */`), strings kept.
fn strip_comments(source: &str) -> String {
    let mut out = String::with_capacity(source.len());
    let mut chars = source.chars().peekable();
    let mut quote = None;
    while let Some(c) = chars.next() {
        match (quote, c) {
            (Some(q), _) => {
                out.push(c);
                if c == '\\' {
                    out.extend(chars.next());
                } else if c == q {
                    quote = None;
                }
            }
            (None, '\'' | '"' | '`') => {
                quote = Some(c);
                out.push(c);
            }
            (None, '/') if chars.peek() == Some(&'/') => {
                while chars.peek().is_some_and(|&n| n != '\n') {
                    chars.next();
                }
            }
            (None, '/') if chars.peek() == Some(&'*') => {
                chars.next();
                let mut last = ' ';
                for n in chars.by_ref() {
                    if last == '*' && n == '/' {
                        break;
                    }
                    last = n;
                }
            }
            (None, _) => out.push(c),
        }
    }
    out
}

/// The text from an opening bracket at `open` to its closing one, both excluded, and the index
/// after the closing one; `=>` is not a bracket.
fn bracketed(source: &str, open: usize) -> (&str, usize) {
    let bytes = source.as_bytes();
    let mut depth = 0;
    for (i, &b) in bytes.iter().enumerate().skip(open) {
        match b {
            b'{' | b'[' | b'(' | b'<' => depth += 1,
            b'>' if i > 0 && bytes[i - 1] == b'=' => {}
            b'}' | b']' | b')' | b'>' => {
                depth -= 1;
                if depth == 0 {
                    return (&source[open + 1..i], i + 1);
                }
            }
            _ => {}
        }
    }
    panic!("an unclosed bracket at byte {open} of types.ts")
}

/// The members of an interface body at its top level: split at `;` and line ends outside brackets.
fn members(body: &str) -> Vec<&str> {
    let bytes = body.as_bytes();
    let (mut depth, mut start, mut out) = (0i32, 0, Vec::new());
    for (i, &b) in bytes.iter().enumerate() {
        match b {
            b'{' | b'[' | b'(' | b'<' => depth += 1,
            b'>' if i > 0 && bytes[i - 1] == b'=' => {}
            b'}' | b']' | b')' | b'>' => depth -= 1,
            b';' | b'\n' if depth == 0 => {
                out.push(body[start..i].trim());
                start = i + 1;
            }
            _ => {}
        }
    }
    out.push(body[start..].trim());
    out.into_iter().filter(|m| !m.is_empty()).collect()
}

/// A member's field name and whether it is optional; `None` for what is not a field (a line of a
/// type that goes on, an index signature, a method).
fn field(member: &str) -> Option<(String, bool)> {
    let end = member.find([':', '?', '(']).filter(|&e| member.as_bytes()[e] != b'(')?;
    let name = member[..end].trim().trim_matches(['\'', '"']);
    let optional = member[end..].starts_with('?');
    let valid = !name.is_empty() && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
    valid.then(|| (name.to_string(), optional))
}

/// Every `export interface` of the (comment-free) source with its fields, inherited ones included
/// (`extends A` and `extends Omit<A, 'x' | 'y'>`, from interfaces declared before it).
fn interfaces(source: &str) -> BTreeMap<String, Fields> {
    let mut out: BTreeMap<String, Fields> = BTreeMap::new();
    let mut at = 0;
    while let Some(found) = source[at..].find("export interface ") {
        let start = at + found + "export interface ".len();
        let name: String = source[start..].chars().take_while(|c| c.is_ascii_alphanumeric() || *c == '_').collect();
        let mut head_end = start + name.len();
        if source[head_end..].starts_with('<') {
            head_end = bracketed(source, head_end).1;
        }
        let open = head_end + source[head_end..].find('{').expect("an interface has a body");
        let mut fields = Fields::new();
        let heritage = source[head_end..open].trim();
        if let Some(bases) = heritage.strip_prefix("extends") {
            for base in split_top_level(bases) {
                fields.extend(inherited(&out, base, &name));
            }
        }
        let (body, end) = bracketed(source, open);
        for member in members(body) {
            fields.extend(field(member));
        }
        out.insert(name, fields);
        at = end;
    }
    out
}

/// `A, Omit<B, 'x'>` split at its top-level commas.
fn split_top_level(list: &str) -> Vec<&str> {
    let (mut depth, mut start, mut out) = (0, 0, Vec::new());
    for (i, b) in list.bytes().enumerate() {
        match b {
            b'<' => depth += 1,
            b'>' => depth -= 1,
            b',' if depth == 0 => {
                out.push(list[start..i].trim());
                start = i + 1;
            }
            _ => {}
        }
    }
    out.push(list[start..].trim());
    out
}

/// The fields an interface inherits from one base: `A` or `Omit<A, 'x' | 'y'>`.
fn inherited(known: &BTreeMap<String, Fields>, base: &str, of: &str) -> Fields {
    let (name, omitted) = match base.strip_prefix("Omit<").and_then(|b| b.strip_suffix('>')) {
        Some(args) => {
            let [name, keys] = split_top_level(args)[..] else { panic!("{of} extends {base}: not Omit<A, keys>") };
            (name, keys.split('|').map(|k| k.trim().trim_matches(['\'', '"'])).collect())
        }
        None => (base, BTreeSet::new()),
    };
    // `A<number>` inherits the fields of `A`.
    let name = name.split('<').next().unwrap_or(name).trim();
    let fields = known
        .get(name)
        .unwrap_or_else(|| panic!("{of} extends {base}: declare {name} before it, or teach this test the form"));
    fields.iter().filter(|(f, _)| !omitted.contains(f.as_str())).map(|(f, o)| (f.clone(), *o)).collect()
}

/// The values of `export type NAME = 'a' | 'b' | …;`.
fn string_union(source: &str, name: &str) -> BTreeSet<String> {
    let head = format!("export type {name} =");
    let start = source.find(&head).unwrap_or_else(|| panic!("types.ts declares no type {name}")) + head.len();
    let end = start + source[start..].find(';').expect("a type alias ends with ;");
    source[start..end].split('|').map(|v| v.trim().trim_matches(['\'', '"']).to_string()).collect()
}

#[test]
fn the_types_reader_reads_fields_inheritance_and_nested_types() {
    let source = strip_comments(
        "// a comment\nexport interface A<T> {\n  a: T[]; /** b */ b?: { c: number; d: string } | null;\n  \
         e: (x: number) => void;\n  'f': Record<string, number>;\n}\nexport interface B extends Omit<A<number>, 'a'> {\n  \
         g: string; // h: number;\n}\n",
    );
    let read = interfaces(&source);
    let names = |n: &str| read[n].iter().map(|(f, o)| format!("{f}{}", if *o { "?" } else { "" })).collect::<Vec<_>>();
    assert_eq!(names("A"), ["a", "b?", "e", "f"]);
    assert_eq!(names("B"), ["b?", "e", "f", "g"]);
}
