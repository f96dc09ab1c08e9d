//! No import circles inside the core or the lab: a module graph built from the source
//! text over `crate::`, `super::`, `self::` and child-module paths.

use std::collections::{BTreeMap, BTreeSet};

use super::{core_sources, crate_sources};

/// `text` with comments, string literals and char literals blanked out
/// (newlines kept), so that braces and paths inside them do not count.
fn code_only(text: &str) -> String {
    let c: Vec<char> = text.chars().collect();
    let mut out = String::with_capacity(text.len());
    let blank = |out: &mut String, s: &[char]| {
        out.extend(s.iter().map(|&ch| if ch == '\n' { '\n' } else { ' ' }));
    };
    let ident = |ch: char| ch.is_alphanumeric() || ch == '_';
    let mut i = 0;
    while i < c.len() {
        let rest = &c[i..];
        let prev_ident = i > 0 && ident(c[i - 1]);
        if rest.starts_with(&['/', '/']) {
            let end = rest.iter().position(|&ch| ch == '\n').unwrap_or(rest.len());
            blank(&mut out, &rest[..end]);
            i += end;
        } else if rest.starts_with(&['/', '*']) {
            // Block comments nest in Rust.
            let (mut depth, mut j) = (0usize, 0);
            while j < rest.len() {
                if rest[j..].starts_with(&['/', '*']) {
                    depth += 1;
                    j += 2;
                } else if rest[j..].starts_with(&['*', '/']) {
                    depth -= 1;
                    j += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    j += 1;
                }
            }
            blank(&mut out, &rest[..j.min(rest.len())]);
            i += j;
        } else if !prev_ident && (rest.starts_with(&['r', '"']) || rest.starts_with(&['r', '#'])) {
            let hashes = rest[1..].iter().take_while(|&&ch| ch == '#').count();
            if rest.get(1 + hashes) != Some(&'"') {
                out.push(c[i]);
                i += 1;
                continue;
            }
            let mut j = 2 + hashes;
            while j < rest.len() {
                if rest[j] == '"' && rest[j + 1..].iter().take(hashes).all(|&ch| ch == '#') {
                    j += 1 + hashes;
                    break;
                }
                j += 1;
            }
            blank(&mut out, &rest[..j.min(rest.len())]);
            i += j;
        } else if rest[0] == '"' {
            let mut j = 1;
            while j < rest.len() && rest[j] != '"' {
                j += if rest[j] == '\\' { 2 } else { 1 };
            }
            let end = (j + 1).min(rest.len());
            blank(&mut out, &rest[..end]);
            i += end;
        } else if rest[0] == '\'' && rest.get(1) == Some(&'\\') {
            // An escape: `'\n'`, `'\''`, `'\u{…}'`; the closing quote comes after
            // the escaped character.
            let end = rest
                .get(3..)
                .and_then(|r| r.iter().position(|&ch| ch == '\''))
                .map_or(rest.len(), |p| p + 4);
            blank(&mut out, &rest[..end]);
            i += end;
        } else if rest[0] == '\'' && rest.get(2) == Some(&'\'') {
            blank(&mut out, &rest[..3]);
            i += 3;
        } else {
            // Code, or the quote of a lifetime.
            out.push(c[i]);
            i += 1;
        }
    }
    out
}

/// The module path of a file under core/src: `lib.rs` → `[]`,
/// `sim/mod.rs` → `[sim]`, `flight/controller/pid.rs` → `[flight, controller, pid]`.
fn module_of(file: &str) -> Vec<String> {
    let mut parts: Vec<String> = file.split('/').map(str::to_owned).collect();
    if let Some(last) = parts.pop() {
        let stem = last.trim_end_matches(".rs");
        if stem != "mod" && stem != "lib" {
            parts.push(stem.to_owned());
        }
    }
    parts
}

/// Finds `#[cfg(test)]` modules in code: blanks inline ones (`mod tests { … }`)
/// and returns the names of out-of-line ones (`mod testutil;`).
fn strip_test_modules(code: &mut String) -> Vec<String> {
    let mut out_of_line = Vec::new();
    let mut from = 0;
    while let Some(at) = code[from..].find("#[cfg(test)]").map(|p| p + from) {
        let after = at + "#[cfg(test)]".len();
        let mut rest = code[after..].trim_start();
        // Further attributes (`#[allow(…)]`) before the item.
        while rest.starts_with("#[") {
            let Some(close) = rest.find(']') else { break };
            rest = rest[close + 1..].trim_start();
        }
        let item_start = code.len() - rest.len();
        let Some(decl) = rest
            .strip_prefix("mod ")
            .or_else(|| rest.strip_prefix("pub mod "))
        else {
            from = after;
            continue;
        };
        let name: String = decl
            .chars()
            .take_while(|ch| ch.is_alphanumeric() || *ch == '_')
            .collect();
        let tail = decl[name.len()..].trim_start();
        if tail.starts_with(';') {
            out_of_line.push(name);
            from = after;
        } else if tail.starts_with('{') {
            let open = code.len() - tail.len();
            let mut depth = 0usize;
            let mut end = code.len();
            for (k, ch) in code[open..].char_indices() {
                match ch {
                    '{' => depth += 1,
                    '}' => {
                        depth -= 1;
                        if depth == 0 {
                            end = open + k + 1;
                            break;
                        }
                    }
                    _ => {}
                }
            }
            let blanked: String = code[at..end]
                .chars()
                .map(|ch| if ch == '\n' { '\n' } else { ' ' })
                .collect();
            code.replace_range(at..end, &blanked);
            from = at + blanked.len();
        } else {
            from = item_start;
        }
    }
    out_of_line
}

/// Parses a use tree or path starting at `code[*i]` (its first segment),
/// pushing every full path (segments as written) into `out`.
fn parse_tree(code: &[char], i: &mut usize, prefix: &mut Vec<String>, out: &mut Vec<Vec<String>>) {
    let depth = prefix.len();
    let skip_ws = |i: &mut usize| {
        while *i < code.len() && code[*i].is_whitespace() {
            *i += 1;
        }
    };
    loop {
        skip_ws(i);
        if *i < code.len() && code[*i] == '{' {
            *i += 1;
            loop {
                skip_ws(i);
                if *i >= code.len() || code[*i] == '}' {
                    *i += 1;
                    break;
                }
                if code[*i] == ',' {
                    *i += 1;
                    continue;
                }
                let before = *i;
                parse_tree(code, i, prefix, out);
                if *i == before {
                    *i += 1;
                }
            }
            break;
        }
        if *i < code.len() && code[*i] == '*' {
            *i += 1;
            out.push(prefix.clone());
            break;
        }
        let start = *i;
        while *i < code.len() && (code[*i].is_alphanumeric() || code[*i] == '_') {
            *i += 1;
        }
        if *i == start {
            out.push(prefix.clone());
            break;
        }
        prefix.push(code[start..*i].iter().collect());
        skip_ws(i);
        if code[*i..].starts_with(&[':', ':']) {
            *i += 2;
        } else {
            out.push(prefix.clone());
            break;
        }
    }
    prefix.truncate(depth);
}

/// The crate's modules with their code outside comments, strings and
/// `#[cfg(test)]` modules; test-only modules are left out.
fn non_test_code(sources: &[(String, String)]) -> Vec<(Vec<String>, String)> {
    let mut files: Vec<(Vec<String>, String)> = sources
        .iter()
        .map(|(name, text)| (module_of(name), code_only(text)))
        .collect();
    let mut test_only: BTreeSet<Vec<String>> = BTreeSet::new();
    for (module, code) in &mut files {
        for name in strip_test_modules(code) {
            let mut child = module.clone();
            child.push(name);
            test_only.insert(child);
        }
    }
    files.retain(|(m, _)| !test_only.iter().any(|t| m.starts_with(t)));
    files
}

/// Module-level import edges of the crate given as `(file, text)` pairs:
/// `(from module, to module)` for every `crate::`, `super::` or `self::`
/// path and every path through a child module, outside comments, strings
/// and `#[cfg(test)]` modules. Test-only modules are left out.
fn module_edges(sources: &[(String, String)]) -> BTreeSet<(Vec<String>, Vec<String>)> {
    let files = non_test_code(sources);
    let modules: BTreeSet<Vec<String>> = files.iter().map(|(m, _)| m.clone()).collect();
    let mut edges = BTreeSet::new();
    for (module, code) in &files {
        let chars: Vec<char> = code.chars().collect();
        let mut i = 0;
        while i < chars.len() {
            let is_ident = |ch: char| ch.is_alphanumeric() || ch == '_';
            if !is_ident(chars[i]) || (i > 0 && (is_ident(chars[i - 1]) || chars[i - 1] == ':')) {
                i += 1;
                continue;
            }
            let end = i + chars[i..].iter().take_while(|&&ch| is_ident(ch)).count();
            let word: String = chars[i..end].iter().collect();
            let mut child = module.clone();
            child.push(word.clone());
            let starts_path = chars[end..].starts_with(&[':', ':']) || {
                // `use child;`, with no `::` after the name.
                // (Looks back from `i` only: no copy of the text before it.)
                let mut j = i;
                while j > 0 && chars[j - 1].is_whitespace() {
                    j -= 1;
                }
                j >= 3 && chars[j - 3..j] == ['u', 's', 'e'] && (j == 3 || !is_ident(chars[j - 4]))
            };
            let is_root = matches!(word.as_str(), "crate" | "super" | "self");
            if !(starts_path && (is_root || modules.contains(&child))) {
                i = end;
                continue;
            }
            let mut paths = Vec::new();
            parse_tree(&chars, &mut i, &mut Vec::new(), &mut paths);
            for path in paths {
                let mut at = module.clone();
                let mut segments = path.into_iter().peekable();
                // Leading `crate` / `super` / `self` segments set the base.
                while let Some(s) = segments.peek() {
                    match s.as_str() {
                        "crate" => at.clear(),
                        "super" => {
                            at.pop();
                        }
                        "self" => {}
                        _ => break,
                    }
                    segments.next();
                }
                // The longest prefix that is a module is the target.
                let mut target = at.clone();
                for s in segments {
                    at.push(s);
                    if modules.contains(&at) {
                        target = at.clone();
                    }
                }
                if target != *module {
                    edges.insert((module.clone(), target));
                }
            }
            i = i.max(end);
        }
    }
    edges
}

/// The circles between sibling modules: an edge `a::x::… → a::y::…` is an
/// edge `x → y` among the children of `a` (with `self` for `a` itself), so
/// `flight::stabilizer ↔ flight::controller` and `model → kinematics → model`
/// are both circles. Each circle is given as its module paths, first repeated.
fn circles(edges: &BTreeSet<(Vec<String>, Vec<String>)>) -> Vec<Vec<String>> {
    // parent → (node → nodes), nodes being a child's name or "self".
    let mut graphs: BTreeMap<Vec<String>, BTreeMap<String, BTreeSet<String>>> = BTreeMap::new();
    for (from, to) in edges {
        let common = from.iter().zip(to).take_while(|(a, b)| a == b).count();
        let node = |m: &Vec<String>| m.get(common).cloned().unwrap_or_else(|| "self".to_owned());
        let (a, b) = (node(from), node(to));
        if a != b {
            graphs
                .entry(from[..common].to_vec())
                .or_default()
                .entry(a)
                .or_default()
                .insert(b);
        }
    }
    let mut found = Vec::new();
    for (parent, graph) in &graphs {
        let name = |node: &String| {
            let mut path = parent.clone();
            if node != "self" {
                path.push(node.clone());
            }
            if path.is_empty() {
                "crate".to_owned()
            } else {
                path.join("::")
            }
        };
        // Depth-first search; a back edge closes a circle.
        let mut done: BTreeSet<&String> = BTreeSet::new();
        for start in graph.keys() {
            let mut stack: Vec<(&String, Vec<&String>)> = Vec::new();
            let mut on_path: Vec<&String> = Vec::new();
            if done.contains(start) {
                continue;
            }
            stack.push((start, graph[start].iter().collect()));
            on_path.push(start);
            while let Some((_, todo)) = stack.last_mut() {
                let Some(next) = todo.pop() else {
                    if let Some(node) = on_path.pop() {
                        done.insert(node);
                    }
                    stack.pop();
                    continue;
                };
                if let Some(pos) = on_path.iter().position(|n| *n == next) {
                    let mut circle: Vec<String> = on_path[pos..].iter().map(|n| name(n)).collect();
                    circle.push(name(next));
                    found.push(circle);
                } else if !done.contains(next) {
                    let children = graph
                        .get(next)
                        .map(|s| s.iter().collect())
                        .unwrap_or_default();
                    stack.push((next, children));
                    on_path.push(next);
                }
            }
        }
    }
    found
}

fn sources(files: &[(&str, &str)]) -> Vec<(String, String)> {
    files
        .iter()
        .map(|(n, t)| ((*n).to_owned(), (*t).to_owned()))
        .collect()
}

fn edge(from: &str, to: &str) -> (Vec<String>, Vec<String>) {
    let split = |s: &str| {
        s.split("::")
            .filter(|p| !p.is_empty())
            .map(str::to_owned)
            .collect()
    };
    (split(from), split(to))
}

#[test]
fn core_modules_import_each_other_without_circles() {
    let edges = module_edges(&core_sources());
    // The graph is real: the stabilizer composes the stages, and the stages
    // and the simulator use the stage types and the model.
    for (from, to) in [
        ("flight::stabilizer", "flight::controller"),
        ("flight::controller", "flight::types"),
        ("flight::controller", "flight::controller::pid"),
        ("sim::closed_loop", "flight::stabilizer"),
        ("model::newton_euler", "kinematics::rotation"),
        ("model::state", "kinematics::rotation"),
        ("", "sim"),
    ] {
        assert!(edges.contains(&edge(from, to)), "no edge {from} → {to}");
    }
    let found = circles(&edges);
    assert!(
        found.is_empty(),
        "import circles in quadlab-core: {}",
        found
            .iter()
            .map(|c| c.join(" → "))
            .collect::<Vec<_>>()
            .join("; ")
    );
}

#[test]
fn lab_modules_import_each_other_without_circles() {
    let sources = crate_sources("lab");
    assert!(
        sources
            .iter()
            .any(|(n, _)| n.starts_with("lessons/registry/")),
        "the walk missed lab's subfolders"
    );
    let edges = module_edges(&sources);
    // The graph is real: the run drives the scenario, the session the run.
    for (from, to) in [("run", "scenario"), ("session", "run")] {
        assert!(edges.contains(&edge(from, to)), "no edge {from} → {to}");
    }
    let found = circles(&edges);
    assert!(
        found.is_empty(),
        "import circles in quadlab-lab: {}",
        found
            .iter()
            .map(|c| c.join(" → "))
            .collect::<Vec<_>>()
            .join("; ")
    );
}

/// The modules of `sources` whose code outside tests names a
/// `Result<_, String>`.
fn string_errors(sources: &[(String, String)]) -> Vec<String> {
    let mut found = Vec::new();
    for (module, code) in non_test_code(sources) {
        let flat: String = code.split_whitespace().collect();
        let mut from = 0;
        while let Some(at) = flat[from..].find("Result<").map(|p| p + from) {
            // The `>` closing this `Result<`.
            let mut depth = 0i32;
            let open = at + "Result".len();
            let close = flat[open..].char_indices().find_map(|(i, ch)| {
                match ch {
                    '<' => depth += 1,
                    '>' => depth -= 1,
                    _ => {}
                }
                (depth == 0).then_some(open + i)
            });
            if close.is_some_and(|c| flat[..=c].ends_with(",String>")) {
                found.push(module.join("::"));
            }
            from = at + 1;
        }
    }
    found
}

/// Library errors are typed (ARCHITECTURE.md, "Errors"): outside tests, no
/// function of the core or the lab returns `Result<_, String>`.
#[test]
fn core_and_lab_return_no_string_errors() {
    for krate in ["core", "lab"] {
        let found = string_errors(&crate_sources(krate));
        assert!(
            found.is_empty(),
            "Result<_, String> in {krate}: {}",
            found.join(", ")
        );
    }
    let planted = [
        (
            "lib.rs",
            "pub mod a;\n#[cfg(test)]\nmod t { fn g() -> Result<(), String> { Ok(()) } }\n",
        ),
        (
            "a.rs",
            "pub fn f() -> Result<Vec<u8>, String> { Ok(vec![]) }\n",
        ),
    ]
    .map(|(n, t)| (n.to_owned(), t.to_owned()));
    assert_eq!(string_errors(&planted), ["a"]);
}

#[test]
fn the_circle_check_finds_planted_circles() {
    let planted = sources(&[
        (
            "lib.rs",
            "pub mod a;\npub mod b;\n#[cfg(test)]\nmod testutil;\n",
        ),
        ("a/mod.rs", "pub mod x;\npub mod y;\nuse crate::b::Thing;\n"),
        // Siblings through `super::`, and a string and a comment that must not count.
        (
            "a/x.rs",
            "use super::y::Y;\nconst S: &str = \"crate::b\"; // crate::b\n",
        ),
        ("a/y.rs", "pub struct Y;\nfn f() { let _ = super::x::X; }\n"),
        (
            "b.rs",
            "use crate::{a::{self, x}, b};\n#[cfg(test)]\nmod tests { use crate::a::y; }\n",
        ),
        ("testutil.rs", "use crate::a::y::Y;\n"),
    ]);
    let edges = module_edges(&planted);
    // `mod x;` declares, it does not import: no edge a → a::x.
    let expected: BTreeSet<_> = [
        edge("a", "b"),
        edge("a::x", "a::y"),
        edge("a::y", "a::x"),
        edge("b", "a"),
        edge("b", "a::x"),
    ]
    .into_iter()
    .collect();
    assert_eq!(edges, expected);
    let mut found: Vec<String> = circles(&edges).iter().map(|c| c.join(" → ")).collect();
    found.sort();
    assert_eq!(found, ["a → b → a", "a::x → a::y → a::x"]);
}
