//! The link protocol's golden vectors in wasm: the same check as the host's
//! `core/tests/it/protocol_doc.rs`, on the same `docs/protocol.md`, so the
//! encoder and decoder the browser runs match the specification byte for
//! byte (postcard, CRC-32 and COBS on wasm32, not only on x86-64).

#![cfg(target_arch = "wasm32")]
// Test code: a failed check should stop the test loudly.
#![allow(clippy::expect_used, clippy::unwrap_used, clippy::panic)]

use quadlab_core::flight::protocol::vectors::{N_EXAMPLES, check_document};
use wasm_bindgen_test::{console_log, wasm_bindgen_test, wasm_bindgen_test_configure};

wasm_bindgen_test_configure!(run_in_browser);

const DOC: &str = include_str!("../../docs/protocol.md");

#[wasm_bindgen_test]
fn protocol_doc_vectors_round_trip_in_wasm() {
    match check_document(DOC) {
        Ok(n) => {
            assert_eq!(n, N_EXAMPLES);
            console_log!("protocol_web: {n} vectors of docs/protocol.md round-trip");
        }
        Err(e) => panic!("docs/protocol.md: {e}"),
    }
}
