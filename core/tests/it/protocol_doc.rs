//! The test vectors of `docs/protocol.md` against the code: every vector is
//! read from the document, its value encoded and compared with its bytes,
//! and its bytes decoded and compared with its value.
//!
//! After a deliberate change to a message, regenerate the vectors section:
//! `QUADLAB_BLESS=1 cargo test -p quadlab-core --test it protocol_doc`
//! (and bump `PROTOCOL_VERSION` if a layout changed).

use quadlab_core::flight::protocol::vectors::{N_EXAMPLES, check_document, write_blocks};

const DOC_PATH: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../docs/protocol.md");
const DOC: &str = include_str!("../../../docs/protocol.md");
const BEGIN: &str = "<!-- vectors:begin (generated: QUADLAB_BLESS=1 cargo test -p quadlab-core --test it protocol_doc) -->\n";
const END: &str = "<!-- vectors:end -->";

fn generated() -> String {
    let mut text = String::new();
    write_blocks(&mut text).unwrap();
    text
}

#[test]
fn protocol_doc_vectors_match_the_encoder_and_decoder() {
    if std::env::var_os("QUADLAB_BLESS").is_some() {
        let doc = std::fs::read_to_string(DOC_PATH).unwrap();
        let (head, rest) = doc.split_once(BEGIN).expect("begin marker");
        let (_, tail) = rest.split_once(END).expect("end marker");
        let new = format!("{head}{BEGIN}\n{}{END}{tail}", generated());
        std::fs::write(DOC_PATH, new).unwrap();
        return;
    }
    match check_document(DOC) {
        Ok(n) => assert_eq!(n, N_EXAMPLES),
        Err(e) => panic!(
            "docs/protocol.md: {e}\nregenerate with QUADLAB_BLESS=1 (see this file's doc); the code's vectors:\n{}",
            generated()
        ),
    }
}

#[test]
fn protocol_doc_vectors_section_is_exactly_the_generated_one() {
    if std::env::var_os("QUADLAB_BLESS").is_some() {
        return;
    }
    let (_, rest) = DOC.split_once(BEGIN).expect("begin marker");
    let (section, _) = rest.split_once(END).expect("end marker");
    assert_eq!(section.trim(), generated().trim());
}

#[test]
fn a_tampered_vector_is_caught() {
    // One changed byte in one frame: the check must fail, naming the vector.
    let doc = "```vector\nname: command.arm\nvalue: Command::Arm { seq: 11 }\npayload: 09 0b\nframe: 00\n```\n";
    assert!(check_document(doc).is_err());
    let mut good = String::new();
    write_blocks(&mut good).unwrap();
    let bad = good.replacen("payload: 00 01", "payload: 00 02", 1);
    assert_ne!(good, bad);
    assert!(check_document(&bad).is_err());
    assert_eq!(check_document(&good), Ok(N_EXAMPLES));
}
