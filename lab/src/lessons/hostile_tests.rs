//! Hostile lessons (issue 14): math that smuggles markup, math nested deep
//! enough to overflow a stack, and a seeded fuzz of lesson texts. Every
//! rendered page is parsed by an independent HTML5 parser (`scraper`, on
//! html5ever) and checked against the allow-list of what the renderer may
//! write.

use math_core::{LatexToMathML, MathCoreConfig, MathDisplay};

use super::mathml::{self, MathError};
use super::render::{LessonIndex, LinkStyle, render_lesson};

/// The HTML elements a rendered lesson may contain besides the
/// sanitiser's MathML ([`mathml::ELEMENTS`]).
const HTML_ELEMENTS: &[&str] = &[
    "html",
    "head",
    "body", // added by the fragment parser
    "h1",
    "h2",
    "h3",
    "h4",
    "h5",
    "h6",
    "p",
    "a",
    "em",
    "strong",
    "del",
    "code",
    "pre",
    "ul",
    "ol",
    "li",
    "blockquote",
    "aside",
    "div",
    "span",
    "form",
    "fieldset",
    "legend",
    "label",
    "input",
    "button",
    "output",
    "table",
    "thead",
    "tbody",
    "tr",
    "th",
    "td",
    "img",
    "br",
    "hr",
    "sup",
    "section",
    "figure",
    "figcaption",
];

/// Whether a rendered lesson may contain element `name`: the renderer's
/// HTML and the sanitiser's MathML.
fn page_element(name: &str) -> bool {
    HTML_ELEMENTS.contains(&name) || mathml::ELEMENTS.contains(&name)
}

/// Attribute names no rendered lesson may carry, whatever the element.
fn forbidden_attribute(name: &str) -> bool {
    let name = name.to_ascii_lowercase();
    name.starts_with("on") || name == "srcdoc" || name == "formaction" || name == "xlink:href"
}

/// Parses `html` as a browser would and panics with the offending node if
/// anything is outside the allow-list.
#[track_caller]
fn assert_page_safe(html: &str) {
    let doc = scraper::Html::parse_fragment(html);
    for node in doc.tree.nodes() {
        if let scraper::Node::Element(e) = node.value() {
            let name = e.name();
            assert!(
                page_element(name),
                "element <{name}> outside the allow-list in:\n{html}"
            );
            for (attr, value) in e.attrs() {
                assert!(
                    !forbidden_attribute(attr),
                    "attribute {attr} on <{name}> in:\n{html}"
                );
                if matches!(attr, "href" | "src" | "action") {
                    let v = value.trim().to_ascii_lowercase();
                    assert!(
                        !v.starts_with("javascript:") && !v.starts_with("data:"),
                        "{attr}={value} on <{name}>"
                    );
                }
            }
        }
    }
}

fn lesson(body: &str) -> String {
    format!(
        "+++\ntitle = \"Hostile\"\nsummary = \"A hostile lesson.\"\norder = 1\n\
         prerequisites = []\nequations = []\ncode = []\n+++\n\n{body}\n"
    )
}

fn render(body: &str) -> super::render::RenderedLesson {
    let index = LessonIndex {
        lessons: Vec::new(),
        links: LinkStyle::App,
    };
    render_lesson("01-hostile.md", &lesson(body), &index)
}

fn converter() -> LatexToMathML {
    LatexToMathML::new(MathCoreConfig::default()).expect("math-core starts")
}

/// Payloads a text-taking command might copy through.
const PAYLOADS: &[&str] = &[
    // The first five reach math-core's output through \operatorname (it
    // takes no `_` and drops spaces).
    "<script>window.pwned=1</script>",
    "</mo></math><script>window.pwned=2</script>",
    "<svg/onload=window.pwned=3>",
    "<img/src=x/onerror=window.pwned=4>",
    "<svg><animate/onbegin=window.pwned=5>",
    "<script>document.title=1337</script>",
    "</mo></math><script>window.__pwned=1</script>",
    "<svg/onload=window.__pwned=1>",
    "<img src=x onerror=window.__pwned=1>",
    "<iframe srcdoc=x>",
    "\"><script>x</script>",
    "<b onclick=x>bold</b>",
    "<style>*{display:none}</style>",
];

/// The TeX commands that take text or a name, each with every payload.
const TEXT_COMMANDS: &[&str] = &[
    "\\operatorname",
    "\\operatorname*",
    "\\text",
    "\\textbf",
    "\\textit",
    "\\texttt",
    "\\textrm",
    "\\textsf",
    "\\mathrm",
    "\\mbox",
    "\\mathop",
    "\\mathbf",
    "\\mathit",
    "\\mathsf",
    "\\mathtt",
    "\\mathcal",
    "\\mathbb",
    "\\mathfrak",
    "\\boldsymbol",
    "\\hbox",
    "\\color{red}",
];

#[test]
fn issue_14_1_operatorname_script_is_rejected_not_copied() {
    // Today's math-core copies this into <mo> unescaped; the sanitiser
    // rejects the formula and the page shows its source as text.
    let c = converter();
    let got = mathml::to_mathml(
        &c,
        "\\operatorname{<script>document.title=1337</script>}",
        MathDisplay::Inline,
    );
    assert!(
        matches!(got, Err(MathError::Unsafe { ref found }) if found.contains("script")),
        "{got:?}"
    );
    let r = render("Bad $\\operatorname{<script>document.title=1337</script>}$ math.");
    assert!(!r.html.contains("<script"), "{}", r.html);
    assert!(r.html.contains("&lt;script&gt;"), "{}", r.html);
    assert_page_safe(&r.html);
    assert!(
        r.diagnostics
            .iter()
            .any(|d| d.line == 10 && d.col == 6 && d.message.contains("allow-list")),
        "{:?}",
        r.diagnostics
    );
}

#[test]
fn issue_14_1_closing_math_early_is_rejected() {
    let r = render("$\\operatorname{</mo></math><script>window.__pwned=1</script>}$");
    assert!(!r.html.contains("<script"), "{}", r.html);
    assert_page_safe(&r.html);
    assert!(!r.diagnostics.is_empty());
}

#[test]
fn issue_14_1_svg_onload_and_starred_operatorname_are_rejected() {
    for tex in [
        "\\operatorname{<svg/onload=window.__pwned=1>}",
        "\\operatorname*{<svg/onload=window.__pwned=1>}",
    ] {
        let r = render(&format!("$${tex}$$"));
        assert!(!r.html.contains("<svg"), "{tex}: {}", r.html);
        assert_page_safe(&r.html);
    }
}

#[test]
fn issue_14_1_every_text_command_with_every_payload_renders_safely() {
    let c = converter();
    let mut rendered = 0;
    for cmd in TEXT_COMMANDS {
        for payload in PAYLOADS {
            let tex = format!("{cmd}{{{payload}}}");
            if let Ok(m) = mathml::to_mathml(&c, &tex, MathDisplay::Inline) {
                rendered += 1;
                assert_page_safe(&m);
                assert!(!m.contains("<script") && !m.contains("<svg"), "{tex}: {m}");
            }
            let r = render(&format!("Inline ${tex}$ and display\n\n$${tex}$$\n"));
            assert_page_safe(&r.html);
        }
    }
    // Some commands escape the payload into harmless characters (\mathrm,
    // \textbf): those still render, as text.
    assert!(rendered > 0);
}

#[test]
fn issue_14_1_operatorname_payloads_reach_the_sanitiser_and_are_refused() {
    // Proof that the payloads are real: math-core copies each into its
    // output, and the sanitiser, not math-core, refuses it.
    let c = converter();
    for payload in &PAYLOADS[..5] {
        for cmd in ["\\operatorname", "\\operatorname*"] {
            let tex = format!("{cmd}{{{payload}}}");
            let raw = c
                .convert_with_local_state(&tex, MathDisplay::Inline)
                .map(|r| r.mathml)
                .unwrap_or_default();
            assert!(
                raw.contains('<') && raw.matches('<').count() > 3,
                "{tex}: {raw}"
            );
            let got = mathml::to_mathml(&c, &tex, MathDisplay::Inline);
            assert!(
                matches!(got, Err(MathError::Unsafe { .. })),
                "{tex}: {got:?}"
            );
        }
    }
}

#[test]
fn sanitiser_keeps_real_math_exactly() {
    let c = converter();
    for tex in [
        "\\dot x + \\frac{a}{b}",
        "\\begin{bmatrix}1&2\\\\3&4\\end{bmatrix}",
        "\\begin{cases}a & b\\\\ c&d\\end{cases}",
        "\\mathop{x}",
        "\\textbf{bold} \\quad \\, \\!",
        "\\sqrt[3]{x} \\left(x\\right) \\sum_{i=1}^n a_i < b",
    ] {
        let raw = c
            .convert_with_local_state(tex, MathDisplay::Block)
            .expect("converts")
            .mathml;
        let clean = mathml::to_mathml(&c, tex, MathDisplay::Block).expect("sanitises");
        let expected = raw.replacen(
            "<math",
            &format!("<math alttext=\"{}\"", super::html::escape(tex)),
            1,
        );
        // Only the entities may be written differently (`'` as `&#39;`).
        assert_eq!(clean, expected.replace("&apos;", "&#39;"), "{tex}");
    }
}

#[test]
fn sanitiser_rejects_what_is_off_the_list() {
    for bad in [
        "<math><script>x</script></math>",
        "<math><mi onclick=\"x\">a</mi></math>",
        "<math><mi href=\"javascript:x\">a</mi></math>",
        "<math><mi style=\"background:url(x)\">a</mi></math>",
        "<math><mi>a</mo></math>",
        "<math><mi>a</mi>",
        "<math></math><math></math>",
        "text<math></math>",
        "<math><b>x</b></math>",
        "<math><mtext><b><mi>x</mi></b></mtext></math>",
        "<math><mi a=b>x</mi></math>",
        "<math><mi>x</mi></math>trailing",
    ] {
        assert!(
            matches!(mathml::sanitize(bad, "x"), Err(MathError::Unsafe { .. })),
            "accepted {bad}"
        );
    }
}

#[test]
fn every_shipped_formula_passes_the_sanitiser() {
    // The real lessons must not lose a formula to the allow-list.
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../lessons");
    let diags = super::check_dir(&dir).expect("lessons readable");
    assert!(diags.is_empty(), "{diags:?}");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).expect("lessons folder") {
        let path = entry.expect("entry").path();
        if path.extension().is_some_and(|e| e == "md")
            && path.file_name().is_some_and(|f| f != "README.md")
        {
            let text = std::fs::read_to_string(&path).expect("lesson text");
            let name = path.file_name().and_then(|f| f.to_str()).unwrap_or("");
            let index = LessonIndex {
                lessons: Vec::new(),
                links: LinkStyle::Static,
            };
            let r = render_lesson(name, &text, &index);
            assert!(!r.html.contains("math-error"), "{name} lost a formula");
            assert_page_safe(&r.html);
            n += 1;
        }
    }
    assert!(n >= 17, "only {n} lessons");
}

/// Runs `f` on a thread with `stack` bytes of stack and returns its result;
/// a stack overflow aborts the whole test binary, so passing proves none.
fn on_small_stack<T: Send + 'static>(stack: usize, f: impl FnOnce() -> T + Send + 'static) -> T {
    std::thread::Builder::new()
        .stack_size(stack)
        .spawn(f)
        .expect("thread starts")
        .join()
        .expect("thread finishes")
}

/// The preview's wasm worker has a 1 MiB stack; the checker's limits must
/// hold far below it. Debug-built native frames are larger than release wasm
/// frames, so a 1 MiB native debug thread is the stricter test.
const SMALLEST_STACK: usize = 1 << 20;

#[test]
fn issue_14_2_deep_nesting_is_an_error_with_position_not_a_stack_overflow() {
    // 3,000 deep aborted `lessons check` before; now it is an error. The
    // preview runs on a 1 MiB stack, so the test does too.
    let deep = format!("$x = {}1{}$", "\\frac{1}{".repeat(3000), "}".repeat(3000));
    let r = on_small_stack(SMALLEST_STACK, move || render(&deep));
    assert!(
        r.diagnostics
            .iter()
            .any(|d| d.line == 10 && d.col == 2 && d.message.contains("too long")),
        "{:?}",
        r.diagnostics
    );
    assert_page_safe(&r.html);
    // Short enough, but too deep: each `\frac{` nests two levels, so the
    // 13th `\frac` passes the limit of 24, at column 6 + 12 × 9.
    let deep = format!("$x = {}1{}$", "\\frac{1}{".repeat(20), "}".repeat(20));
    let r = on_small_stack(SMALLEST_STACK, move || render(&deep));
    let d = r
        .diagnostics
        .iter()
        .find(|d| d.message.contains("nested too deep"))
        .unwrap_or_else(|| panic!("{:?}", r.diagnostics));
    assert_eq!((d.line, d.col), (10, 6 + 12 * 9), "{d}");
    assert_page_safe(&r.html);
}

#[test]
fn issue_14_2_long_formulas_and_deep_shapes_are_errors() {
    let c = converter();
    let long = "x+".repeat(mathml::MAX_FORMULA_BYTES);
    assert!(matches!(
        mathml::to_mathml(&c, &long, MathDisplay::Inline),
        Err(MathError::TooLong { .. })
    ));
    let n = mathml::MAX_NESTING + 1;
    for tex in [
        format!("{}x", "\\hat".repeat(n)),
        "{".repeat(n),
        "\\left(".repeat(n),
        "\\sqrt[".repeat(n),
        "\\begin{pmatrix}".repeat(n),
        format!("{}x", "\\frac{1}{".repeat(n / 2 + 1)),
    ] {
        assert!(
            matches!(
                mathml::to_mathml(&c, &tex, MathDisplay::Inline),
                Err(MathError::TooDeep { .. })
            ),
            "{tex}"
        );
    }
}

#[test]
fn issue_14_2_the_worst_formula_within_the_limits_fits_the_smallest_stack() {
    // Each shape nests exactly as deep as the limit lets it.
    let n = mathml::MAX_NESTING;
    let shapes = vec![
        format!("{}1{}", "\\frac{1}{".repeat(n / 2), "}".repeat(n / 2)),
        format!("{}x{}", "{".repeat(n), "}".repeat(n)),
        format!("{}x", "\\hat".repeat(n)),
        format!("{}x{}", "\\hat{".repeat(n / 2), "}".repeat(n / 2)),
        format!("{}x", "\\sqrt".repeat(n)),
        format!("{}x{}", "\\left(".repeat(n), "\\right)".repeat(n)),
        format!(
            "{}x{}",
            "\\begin{pmatrix}".repeat(n - 1),
            "\\end{pmatrix}".repeat(n - 1)
        ),
        format!("{}x", "x^".repeat(400)),
        format!("{}x{}", "x^{".repeat(n), "}".repeat(n)),
    ];
    for tex in shapes {
        let shape_ok = mathml::check_shape(&tex);
        assert!(shape_ok.is_ok(), "{tex}: {shape_ok:?}");
        let tex2 = tex.clone();
        // Converted (or refused by math-core) without overflowing the stack.
        let _ = on_small_stack(SMALLEST_STACK, move || {
            mathml::to_mathml(&converter(), &tex2, MathDisplay::Block).is_ok()
        });
    }
}

/// A small seeded generator (xorshift64*), so the fuzz is the same every run.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    fn pick<'a>(&mut self, items: &[&'a str]) -> &'a str {
        items[(self.next() % items.len() as u64) as usize]
    }
}

/// Pieces a hostile lesson is built from: Markdown, raw HTML, math with
/// payloads, nesting.
const PIECES: &[&str] = &[
    "$",
    "$$",
    "\\operatorname{",
    "\\text{",
    "\\mathrm{",
    "\\frac{",
    "\\sqrt",
    "\\left(",
    "\\right)",
    "\\begin{bmatrix}",
    "\\end{bmatrix}",
    "{",
    "}",
    "[",
    "]",
    "<script>",
    "</mo>",
    "</math>",
    "<svg/onload=x>",
    "<img src=x onerror=y>",
    "javascript:alert(1)",
    "\"",
    "'",
    "&",
    "&lt;",
    "&#x3c;",
    "x",
    "1",
    "^",
    "_",
    "\n",
    "\n\n",
    "> [!note]\n> ",
    "# ",
    "[a](",
    ")",
    "![i](",
    "```widget\n",
    "```\n",
    "```exercise\n",
    "| a | b |\n|---|---|\n",
    "*",
    "`",
    "\\",
    " ",
    "\u{0}",
    "\u{202e}",
    "é",
];

#[test]
fn fuzz_lesson_render_is_safe_and_bounded() {
    // 3,000 seeded lessons of 1–60 pieces each, plus each PAYLOAD in every
    // text command above; every page must parse to allow-listed markup and
    // render without overflowing the smallest stack.
    let pages = on_small_stack(SMALLEST_STACK, || {
        let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
        let mut pages = 0;
        for _ in 0..3000 {
            let n = 1 + rng.next() % 60;
            let mut body = String::new();
            for _ in 0..n {
                body.push_str(rng.pick(PIECES));
            }
            let r = render(&body);
            assert_page_safe(&r.html);
            pages += 1;
        }
        pages
    });
    assert_eq!(pages, 3000);
}

#[test]
fn page_allow_list_is_not_vacuous() {
    // The checker itself must catch what it is there to catch.
    for bad in [
        "<p><script>x</script></p>",
        "<p onclick=x>a</p>",
        "<svg><circle/></svg>",
        "<a href=\"javascript:x\">a</a>",
    ] {
        let caught = std::panic::catch_unwind(|| assert_page_safe(bad)).is_err();
        assert!(caught, "{bad} passed the page check");
    }
    for name in [
        "script",
        "svg",
        "style",
        "iframe",
        "object",
        "foreignObject",
    ] {
        assert!(!page_element(name), "{name} is allowed");
    }
}

/// The lesson target of the fuzz suite (`fuzz/`, `docs/untrusted-input.md`):
/// the checked-in corpus (`fuzz/corpus/lesson/`: script in math, deep
/// nesting, raw HTML and links, widgets and exercises),
/// then seeded mutations spliced with [`PIECES`], each rendered on the
/// smallest stack and re-parsed against the allow-list; every diagnostic is
/// one line. `cargo xtask fuzz` runs it for longer.
#[test]
fn fuzz_lesson_corpus_replays_safely() {
    let root = quadlab_fuzz::workspace_root();
    let seeds = quadlab_fuzz::seeds_in(&root.join("fuzz/corpus/lesson"));
    // (Not the shipped lessons: checking their exercises runs simulations,
    // seconds per page unoptimised; `every_shipped_formula_passes_the_sanitiser`
    // and the lessons' own tests cover them.)
    assert!(seeds.len() >= 4, "no seeds in {}", root.display());
    let budget = quadlab_fuzz::Budget::from_env(400);
    let seed = quadlab_fuzz::seed_from_env(6);
    let report = on_small_stack(SMALLEST_STACK, move || {
        let index = LessonIndex {
            lessons: Vec::new(),
            links: LinkStyle::App,
        };
        let check = |bytes: &[u8]| -> Result<(), String> {
            let text = String::from_utf8_lossy(bytes);
            let r = render_lesson("01-fuzz.md", &text, &index);
            assert_page_safe(&r.html);
            match r
                .diagnostics
                .iter()
                .find(|d| d.message.contains(['\n', '\r']))
            {
                Some(d) => Err(format!("diagnostic not one line: {:?}", d.message)),
                None => Ok(()),
            }
        };
        let pieces: Vec<&[u8]> = PIECES.iter().map(|p| p.as_bytes()).collect();
        let target = quadlab_fuzz::Target {
            name: "lesson",
            seeds,
            dictionary: &pieces,
            check: &check,
        };
        quadlab_fuzz::run(&target, budget, seed)
    });
    quadlab_fuzz::assert_clean("lesson", &report);
}
