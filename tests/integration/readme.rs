//! The README and the pages under `docs/` stay true: every `$ grasplab simulate|region|search|calibrate|design|part`
//! line of a ```` ```console ```` block is run from the repository root, and what the block shows after
//! it must be what the program prints; the Table I table of the README must be what the four Table I
//! regions give; every relative link, and every repository path named in backticks, must name a file
//! that exists (and a link's `#anchor` a heading of the page it points to).
//!
//! How a console block reads:
//! - `$ grasplab ARGS` runs the binary with ARGS (split on whitespace; `  # a comment` is dropped).
//!   `$ grasplab ARGS - <<'EOF'` feeds the lines up to `EOF` on standard input.
//! - The lines after it, up to the next `$` line, are the expected output. A JSON document there is
//!   compared with the JSON printed on stdout field by field: every field it shows must be printed
//!   with that value (numbers within 1e-9, absolute and relative), and fields it leaves out are not
//!   checked (a block may show a few fields of a long result). Any other text must equal the output
//!   line for line: stdout, or stderr when the program fails.
//! - A last line `[exit status N]` expects that exit status (default 0).
//! - Other `$` lines (`curl`, `grasplab serve`, `grasplab token`) show a live service and are not run.

use super::process;
use std::path::Path;
use std::process::Stdio;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");
/// The subcommands the test runs: they need no database and no server.
const RUN: [&str; 6] = ["simulate", "region", "search", "calibrate", "design", "part"];

/// One example of a console block.
#[derive(Debug)]
struct Example {
    /// Where it is (`README.md:42`).
    at: String,
    args: Vec<String>,
    stdin: Option<String>,
    expected: Vec<String>,
    status: i32,
}

fn console_blocks(text: &str) -> Vec<(usize, Vec<&str>)> {
    let mut blocks = Vec::new();
    let mut current: Option<(usize, Vec<&str>)> = None;
    for (i, line) in text.lines().enumerate() {
        let fence = line.trim_start().starts_with("```");
        match &mut current {
            Some(_) if fence => blocks.push(current.take().unwrap()),
            Some((_, lines)) => lines.push(line),
            None if fence && line.trim_start().trim_start_matches('`').split_whitespace().next() == Some("console") => {
                current = Some((i + 2, Vec::new()));
            }
            None => {}
        }
    }
    assert!(current.is_none(), "a console block is not closed");
    blocks
}

fn examples(file: &str) -> Vec<Example> {
    let text = std::fs::read_to_string(Path::new(ROOT).join(file)).unwrap();
    let mut out = Vec::new();
    for (first, lines) in console_blocks(&text) {
        let mut i = 0;
        while i < lines.len() {
            let Some(command) = lines[i].strip_prefix("$ ") else {
                i += 1;
                continue;
            };
            let at = format!("{file}:{}", first + i);
            let command = command.split(" # ").next().unwrap().trim();
            let mut words: Vec<String> = command.split_whitespace().map(str::to_string).collect();
            i += 1;
            let mut stdin = None;
            if words.len() >= 2 && words[words.len() - 1] == "<<'EOF'" {
                words.pop();
                let mut input = String::new();
                while lines.get(i).is_some_and(|l| *l != "EOF") {
                    input.push_str(lines[i]);
                    input.push('\n');
                    i += 1;
                }
                assert!(i < lines.len(), "{at}: the here-document has no EOF line");
                i += 1;
                stdin = Some(input);
            }
            let mut expected = Vec::new();
            while lines.get(i).is_some_and(|l| !l.starts_with("$ ")) {
                expected.push(lines[i].to_string());
                i += 1;
            }
            while expected.last().is_some_and(|l| l.trim().is_empty()) {
                expected.pop();
            }
            let mut status = 0;
            if let Some(n) = expected.last().and_then(|l| l.strip_prefix("[exit status ")?.strip_suffix(']')) {
                status = n.parse().unwrap_or_else(|_| panic!("{at}: bad exit status line"));
                expected.pop();
            }
            if words.first().map(String::as_str) == Some("grasplab")
                && words.get(1).is_some_and(|w| RUN.contains(&&**w))
            {
                out.push(Example { at, args: words[1..].to_vec(), stdin, expected, status });
            }
        }
    }
    out
}

/// Whether `actual` shows every field of `expected` with its value; the first difference otherwise.
fn matches(expected: &serde_json::Value, actual: &serde_json::Value, at: &str) -> Result<(), String> {
    use serde_json::Value;
    match (expected, actual) {
        (Value::Object(e), Value::Object(a)) => {
            for (k, v) in e {
                let a = a.get(k).ok_or_else(|| format!("{at}/{k} is not printed"))?;
                matches(v, a, &format!("{at}/{k}"))?;
            }
            Ok(())
        }
        (Value::Array(e), Value::Array(a)) => {
            if e.len() != a.len() {
                return Err(format!("{at} has {} items, the document shows {}", a.len(), e.len()));
            }
            e.iter().zip(a).enumerate().try_for_each(|(i, (e, a))| matches(e, a, &format!("{at}/{i}")))
        }
        (Value::Number(e), Value::Number(a)) => {
            let (e, a) = (e.as_f64().unwrap(), a.as_f64().unwrap());
            if (e - a).abs() <= 1e-9 + 1e-9 * e.abs() {
                Ok(())
            } else {
                Err(format!("{at} is {a}, the document shows {e}"))
            }
        }
        (e, a) if e == a => Ok(()),
        (e, a) => Err(format!("{at} is {a}, the document shows {e}")),
    }
}

fn run(example: &Example) -> Result<(), String> {
    let out = process::run(&example.args, example.stdin.as_deref().unwrap_or(""));
    let at = &example.at;
    let stderr = String::from_utf8_lossy(&out.stderr);
    if out.status.code() != Some(example.status) {
        return Err(format!(
            "{at}: exit status {:?}, the document shows {}; stderr: {stderr}",
            out.status, example.status
        ));
    }
    let printed = if out.status.success() { String::from_utf8_lossy(&out.stdout).into_owned() } else { stderr.into() };
    let expected = example.expected.join("\n");
    if expected.starts_with('{') || expected.starts_with('[') {
        let e: serde_json::Value =
            serde_json::from_str(&expected).map_err(|e| format!("{at}: the shown output is not JSON: {e}"))?;
        let a: serde_json::Value =
            serde_json::from_str(&printed).map_err(|e| format!("{at}: the program printed no JSON: {e}"))?;
        return matches(&e, &a, "").map_err(|m| format!("{at}: {m}"));
    }
    let printed: Vec<&str> = printed.lines().map(str::trim_end).collect();
    let shown: Vec<&str> = example.expected.iter().map(|l| l.trim_end()).collect();
    if printed == shown { Ok(()) } else { Err(format!("{at}: printed {printed:?}, the document shows {shown:?}")) }
}

fn check_file(file: &str, at_least: usize) {
    let examples = examples(file);
    assert!(
        examples.len() >= at_least,
        "{file}: {} console examples found, expected at least {at_least} (were blocks retagged?)",
        examples.len()
    );
    // Run side by side: the region examples take seconds each.
    let failures: Vec<String> = std::thread::scope(|s| {
        let handles: Vec<_> = examples.iter().map(|e| s.spawn(move || run(e))).collect();
        handles.into_iter().filter_map(|h| h.join().unwrap().err()).collect()
    });
    assert!(
        failures.is_empty(),
        "{} example(s) are not what the program prints:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

#[test]
fn the_readme_console_examples_print_what_the_readme_shows() {
    check_file("README.md", 4);
}

/// The Markdown pages of the directory `dir` of the repository (not of its subdirectories), as paths
/// from the root, sorted.
fn pages_in(dir: &str) -> Vec<String> {
    let mut pages: Vec<String> = std::fs::read_dir(Path::new(ROOT).join(dir))
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter(|n| n.ends_with(".md"))
        .map(|n| format!("{dir}/{n}"))
        .collect();
    pages.sort();
    pages
}

/// The README and every Markdown page under `docs/`, as paths from the root.
fn documentation() -> Vec<String> {
    let mut files = vec!["README.md".to_string()];
    let mut dirs = vec!["docs".to_string()];
    while let Some(dir) = dirs.pop() {
        files.extend(pages_in(&dir));
        for entry in std::fs::read_dir(Path::new(ROOT).join(&dir)).unwrap() {
            let entry = entry.unwrap();
            if entry.file_type().unwrap().is_dir() {
                dirs.push(format!("{dir}/{}", entry.file_name().into_string().unwrap()));
            }
        }
    }
    files
}

#[test]
fn the_docs_pages_console_examples_print_what_they_show() {
    assert!(
        !examples("docs/physics.md").is_empty(),
        "docs/physics.md runs no console example (was its block retagged?)"
    );
    for page in pages_in("docs") {
        if !examples(&page).is_empty() {
            check_file(&page, 1);
        }
    }
}

#[test]
fn the_format_pages_console_examples_are_accepted_and_print_what_they_show() {
    let pages = pages_in("docs/formats");
    for page in ["scenario.md", "simulation-result.md", "region.md", "search.md"] {
        assert!(pages.iter().any(|p| *p == format!("docs/formats/{page}")), "docs/formats/{page} is missing");
    }
    for page in &pages {
        if !examples(page).is_empty() {
            check_file(page, 1);
        }
    }
}

/// The lines of a Markdown page outside its fenced code blocks, numbered from 1.
fn prose(text: &str) -> Vec<(usize, &str)> {
    let mut fenced = false;
    let mut lines = Vec::new();
    for (i, line) in text.lines().enumerate() {
        if line.trim_start().starts_with("```") {
            fenced = !fenced;
        } else if !fenced {
            lines.push((i + 1, line));
        }
    }
    lines
}

/// The inline code spans of a line (`` `like this` ``).
fn code_spans(line: &str) -> impl Iterator<Item = &str> {
    line.split('`').skip(1).step_by(2)
}

/// The targets of the line's Markdown links and images, `[text](target)`, outside inline code.
fn link_targets(line: &str) -> Vec<String> {
    let text: String = line.split('`').step_by(2).collect();
    text.match_indices("](")
        .filter_map(|(at, _)| {
            let rest = &text[at + 2..];
            rest.find(')').map(|end| rest[..end].to_string())
        })
        .collect()
}

/// The anchors of a page's headings, as links name them: lowercase, punctuation dropped, spaces as
/// hyphens, a repeated heading numbered (`-1`, `-2`, ...).
fn anchors(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut seen: Vec<String> = Vec::new();
    for (_, line) in prose(text) {
        let Some(heading) = line.strip_prefix('#') else { continue };
        let heading = heading.trim_start_matches('#');
        if !heading.starts_with(' ') {
            continue;
        }
        let slug: String = heading
            .trim()
            .to_lowercase()
            .chars()
            .filter(|c| c.is_alphanumeric() || matches!(c, ' ' | '-' | '_'))
            .map(|c| if c == ' ' { '-' } else { c })
            .collect();
        let repeats = seen.iter().filter(|s| **s == slug).count();
        out.push(if repeats == 0 { slug.clone() } else { format!("{slug}-{repeats}") });
        seen.push(slug);
    }
    out
}

/// Whether an inline code span names a file of the repository: a relative path with a file extension
/// under one of the repository's top-level entries (`crates/sim/src/pushing.rs`), not a pattern, a
/// placeholder or a command.
fn names_a_repository_file(span: &str, top: &[String]) -> bool {
    const EXTENSIONS: [&str; 13] =
        ["rs", "md", "json", "sh", "ts", "tsx", "mjs", "csv", "svg", "dxf", "png", "sql", "toml"];
    span.contains('/')
        && span.chars().all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '.' | '/' | '-'))
        && span.rsplit_once('.').is_some_and(|(_, ext)| EXTENSIONS.contains(&ext))
        && span.split('/').next().is_some_and(|first| top.iter().any(|t| t == first))
}

#[test]
fn every_relative_link_and_named_file_of_the_documentation_exists() {
    let root = Path::new(ROOT).canonicalize().unwrap();
    let top: Vec<String> =
        std::fs::read_dir(&root).unwrap().map(|e| e.unwrap().file_name().into_string().unwrap()).collect();
    let files = documentation();
    assert!(files.len() > 10, "the README and the pages under docs/ are found: {files:?}");
    let mut broken = Vec::new();
    let mut links = 0;
    for file in &files {
        let text = std::fs::read_to_string(root.join(file)).unwrap();
        let dir = root.join(file).parent().unwrap().to_path_buf();
        for (n, line) in prose(&text) {
            let at = format!("{file}:{n}");
            for target in link_targets(line) {
                if target.contains("://") || target.starts_with("mailto:") {
                    continue;
                }
                links += 1;
                let (path, anchor) = match target.split_once('#') {
                    Some((path, anchor)) => (path, Some(anchor)),
                    None => (target.as_str(), None),
                };
                let resolved = if path.is_empty() { root.join(file) } else { dir.join(path) };
                let Ok(resolved) = resolved.canonicalize() else {
                    broken.push(format!("{at}: ({target}) names no file"));
                    continue;
                };
                if path.starts_with('/') || !resolved.starts_with(&root) {
                    broken.push(format!("{at}: ({target}) is not a relative path inside the repository"));
                    continue;
                }
                if let Some(anchor) = anchor.filter(|_| resolved.extension().is_some_and(|e| e == "md")) {
                    let page = std::fs::read_to_string(&resolved).unwrap();
                    if !anchors(&page).iter().any(|a| a == anchor) {
                        broken.push(format!("{at}: ({target}) names no heading of {}", resolved.display()));
                    }
                }
            }
            for span in code_spans(line).filter(|s| names_a_repository_file(s, &top)) {
                if !root.join(span).exists() {
                    broken.push(format!("{at}: `{span}` names no file"));
                }
            }
        }
    }
    assert!(links > 50, "{links} relative links found: is the link syntax still read?");
    assert!(broken.is_empty(), "{} broken reference(s):\n{}", broken.len(), broken.join("\n"));
}

/// A number of the README's Table I, as written there (`4.34e-4`, `1736`).
fn number(cell: &str) -> f64 {
    cell.trim().parse().unwrap_or_else(|_| panic!("{cell:?} is not a number"))
}

#[test]
fn the_readme_table_i_is_what_the_four_table_i_regions_give() {
    let text = std::fs::read_to_string(Path::new(ROOT).join("README.md")).unwrap();
    let rows: Vec<Vec<&str>> = text
        .lines()
        .filter(|l| ["| (a) |", "| (b) |", "| (c) |", "| (d) |"].iter().any(|p| l.starts_with(p)))
        .map(|l| l.trim_matches('|').split('|').map(str::trim).collect())
        .filter(|cells: &Vec<&str>| cells.len() == 7)
        .collect();
    assert_eq!(rows.len(), 4, "the README's Table I has rows (a) to (d)");
    std::thread::scope(|s| {
        for row in &rows {
            s.spawn(move || {
                let letter = row[0].trim_matches(|c| c == '(' || c == ')');
                let out = process::grasplab()
                    .args(["region", &format!("examples/table1-{letter}.json")])
                    .current_dir(ROOT)
                    .stderr(Stdio::null())
                    .output()
                    .unwrap();
                assert!(out.status.success());
                let r: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
                let spec: serde_json::Value = serde_json::from_str(
                    &std::fs::read_to_string(Path::new(ROOT).join(format!("examples/table1-{letter}.json"))).unwrap(),
                )
                .unwrap();
                let m = &spec["motion"];
                assert!((m["l0"].as_f64().unwrap() - number(row[1])).abs() < 1e-12, "({letter}) l0");
                assert!((-m["l_dot"].as_f64().unwrap() - number(row[2])).abs() < 1e-12, "({letter}) l_dot");
                let theta_dot = match row[3] {
                    "pi/4" => std::f64::consts::FRAC_PI_4,
                    t => number(t),
                };
                assert!((m["theta_dot"].as_f64().unwrap() - theta_dot).abs() < 1e-9, "({letter}) theta_dot");
                assert_eq!(r["permissible"].as_u64().unwrap(), number(row[4]) as u64, "({letter}) permissible points");
                let area = r["area"].as_f64().unwrap();
                let shown = number(row[5]);
                assert!((area - shown).abs() <= 0.005 * shown, "({letter}) area {area} is not {shown}");
                let covered = r["ra_covered"].as_bool().unwrap();
                assert_eq!(covered, row[6].starts_with("yes"), "({letter}) covers R_a: {}", row[6]);
                if let Some(n) = row[6].strip_prefix("no (").and_then(|t| t.split(" points fail").next()) {
                    if let Ok(n) = n.parse::<usize>() {
                        assert_eq!(r["ra_failures"].as_array().unwrap().len(), n, "({letter}) failing R_a points");
                    }
                }
            });
        }
    });
}
