//! Every paper equation findable: a student reading a lesson must be able
//! to jump to the code of each equation.

use super::core_sources;

/// The doc comments of the public functions in `text` (methods included),
/// each joined into one line.
fn public_fn_docs(text: &str) -> Vec<String> {
    let mut docs = Vec::new();
    let mut doc = Vec::new();
    for line in text.lines() {
        let line = line.trim();
        if let Some(d) = line.strip_prefix("///") {
            doc.push(d.trim());
        } else if line.starts_with("#[") {
            // Attributes between the doc and the item (`#[inline]`, …).
        } else {
            let is_pub_fn = line.starts_with("pub fn ") || line.starts_with("pub const fn ");
            if is_pub_fn && !doc.is_empty() {
                docs.push(doc.join(" "));
            }
            doc.clear();
        }
    }
    docs
}

/// A student reading a lesson must be able to jump to the code of each of
/// the paper's equations (STYLE.md, "The paper's numbers in docs"): each of
/// eqs. (1)–(24) and Table 1 is cited one by one (a range such as
/// "eqs. (11)–(13)" does not count) in the doc of a public core function,
/// printed or corrected.
#[test]
fn every_paper_equation_is_cited_by_a_public_core_function() {
    let docs: Vec<(String, String)> = core_sources()
        .into_iter()
        .flat_map(|(name, text)| {
            public_fn_docs(&text)
                .into_iter()
                .map(move |d| (name.clone(), d.to_lowercase()))
        })
        .collect();
    assert!(docs.len() > 100, "only {} public fn docs", docs.len());
    let mut missing = Vec::new();
    for n in 1..=24 {
        let cite = format!("eq. ({n})");
        if !docs.iter().any(|(_, d)| d.contains(&cite)) {
            missing.push(cite);
        }
    }
    if !docs.iter().any(|(_, d)| d.contains("table 1")) {
        missing.push("Table 1".to_owned());
    }
    assert!(
        missing.is_empty(),
        "no public core function cites {missing:?} in its doc"
    );
    // And the check can tell: a range alone does not cite its inner numbers.
    let range = public_fn_docs("/// Eqs. (11)–(13).\npub fn f() {}\n");
    assert_eq!(range.len(), 1);
    assert!(!range[0].to_lowercase().contains("eq. (12)"));
}
