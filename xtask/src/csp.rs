//! `cargo xtask csp FILE`: the Content-Security-Policy of the built app, a
//! second wall behind the lesson renderer's escaping and MathML allow-list.
//!
//! Trunk writes the app's start-up as an inline `<script type="module">` (and,
//! under `trunk serve`, its reload script), so the policy cannot simply ban
//! inline script: it allows exactly the inline scripts the built page holds,
//! by their SHA-256, and nothing else. Any script a lesson smuggled into the
//! page (an inline `<script>`, an `onload=` handler, a `javascript:` URL)
//! would be refused by the browser. Trunk's post-build hook runs this on the
//! staged `index.html`, so `serve`, `serve --release` and the e2e build all
//! carry it.

use anyhow::{Context, Result, bail};
use base64::Engine as _;
use sha2::{Digest, Sha256};
use std::path::Path;

/// The policy, with `{scripts}` replaced by the inline scripts' hashes.
/// - `'wasm-unsafe-eval'`: compiling the app's own wasm modules;
/// - styles: inline `style` attributes are how widgets and plots size
///   things (style cannot run script in Chromium);
/// - `blob:` and `data:` images: the PNG export and canvas read-back;
///   `https:` images: a lesson may show a picture from the web;
/// - `connect-src 'self'`: the wasm and lesson fetches, and trunk serve's
///   reload WebSocket (same origin);
/// - `worker-src 'self'`: the preview worker and a published site's service
///   worker (`cargo xtask dist`, `web/sw/`).
const POLICY: &str = "default-src 'self'; script-src 'self' 'wasm-unsafe-eval'{scripts}; \
    style-src 'self' 'unsafe-inline'; img-src 'self' data: blob: https:; font-src 'self'; \
    connect-src 'self'; worker-src 'self' blob:; object-src 'none'; base-uri 'self'; \
    form-action 'none'; frame-src 'none'";

/// The marker of the meta element this step writes (so a rerun replaces it).
const META_START: &str = "<meta http-equiv=\"Content-Security-Policy\"";

/// Entry point: rewrite `file` in place with the policy.
pub fn main(args: &[String]) -> Result<()> {
    let Some(file) = args.first() else {
        bail!("usage: cargo xtask csp INDEX_HTML");
    };
    let path = Path::new(file);
    let html =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let out = with_policy(&html)?;
    std::fs::write(path, out).with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}

/// The bodies of the inline scripts (`<script>` without `src`) in `html`.
fn inline_scripts(html: &str) -> Result<Vec<&str>> {
    let mut out = Vec::new();
    let mut rest = html;
    while let Some(start) = rest.find("<script") {
        let after = &rest[start..];
        let open_end = after.find('>').context("unterminated <script> tag")?;
        let open = &after[..open_end];
        let body_and_rest = &after[open_end + 1..];
        let close = body_and_rest
            .find("</script>")
            .context("<script> without </script>")?;
        if !open.contains(" src=") {
            out.push(&body_and_rest[..close]);
        }
        rest = &body_and_rest[close + "</script>".len()..];
    }
    Ok(out)
}

/// `html` with its policy meta element (replacing an earlier one) as the
/// first element of `<head>`.
pub fn with_policy(html: &str) -> Result<String> {
    let mut html = html.to_owned();
    if let Some(start) = html.find(META_START) {
        let end = html[start..]
            .find('>')
            .map(|e| start + e + 1)
            .context("unterminated policy meta element")?;
        html.replace_range(start..end, "");
    }
    let mut scripts = String::new();
    for body in inline_scripts(&html)? {
        let digest = Sha256::digest(body.as_bytes());
        let b64 = base64::engine::general_purpose::STANDARD.encode(digest);
        scripts.push_str(&format!(" 'sha256-{b64}'"));
    }
    let policy = POLICY.replace("{scripts}", &scripts);
    let head = html.find("<head>").context("no <head> in the page")? + "<head>".len();
    html.insert_str(head, &format!("{META_START} content=\"{policy}\">"));
    Ok(html)
}

#[cfg(test)]
mod tests {
    use super::*;

    const PAGE: &str = "<!doctype html><html><head><meta charset=\"utf-8\">\
        <script type=\"module\">import init from '/a.js'; await init();</script>\
        <script src=\"/b.js\"></script></head><body><script>reload()</script></body></html>";

    #[test]
    fn the_policy_allows_exactly_the_inline_scripts_by_hash() {
        let out = with_policy(PAGE).unwrap();
        let meta_at = out.find(META_START).unwrap();
        assert!(
            meta_at < out.find("<script").unwrap(),
            "policy after a script"
        );
        // Two inline scripts, two hashes; the src script needs none.
        assert_eq!(out.matches("'sha256-").count(), 2, "{out}");
        let module = Sha256::digest(b"import init from '/a.js'; await init();");
        let b64 = base64::engine::general_purpose::STANDARD.encode(module);
        assert!(out.contains(&format!("'sha256-{b64}'")));
        let script_src = out
            .split(';')
            .find(|d| d.trim_start().starts_with("script-src"))
            .unwrap();
        assert!(!script_src.contains("unsafe-inline"), "{script_src}");
        assert!(out.contains("script-src 'self' 'wasm-unsafe-eval' 'sha256-"));
        assert!(out.contains("object-src 'none'"));
    }

    #[test]
    fn the_policy_lets_a_published_site_run_its_service_worker() {
        // `cargo xtask dist` adds `<script src="sw-register.js">` (the site's
        // own file) and registers `sw.js` from the same origin.
        let out = with_policy(PAGE).unwrap();
        let directive = |name: &str| {
            out.split(';')
                .map(str::trim)
                .find(|d| d.starts_with(name))
                .map(str::to_owned)
                .unwrap_or_default()
        };
        assert!(directive("worker-src").contains("'self'"), "{out}");
        assert!(directive("script-src").contains("'self'"), "{out}");
        assert!(directive("connect-src").contains("'self'"), "{out}");
    }

    #[test]
    fn a_second_run_replaces_the_policy() {
        let once = with_policy(PAGE).unwrap();
        let twice = with_policy(&once).unwrap();
        assert_eq!(once, twice);
        assert_eq!(twice.matches(META_START).count(), 1);
    }

    #[test]
    fn a_page_without_head_is_an_error() {
        assert!(with_policy("<html><body></body></html>").is_err());
    }
}
