//! Fuzzing, seeded and replayed on every run: the frame decoder and the
//! vehicle's command handling on more than a million random and mutated
//! inputs in all, with no panic and the safety invariants checked
//! throughout. (A panic fails the test; there is no `catch_unwind`.)

use quadlab_core::flight::protocol::frame::{FRAME_CRC, encode_payload};
use quadlab_core::flight::protocol::messages::MAX_REFERENCE_RAD;
use quadlab_core::flight::protocol::vectors::{Example, examples};
use quadlab_core::flight::protocol::{
    Command, FrameDecoder, FrameError, MAX_FRAME_LEN, MAX_MESSAGE_LEN, Message, Report,
};
use quadlab_core::sim::rng::Rng;

use crate::support::{DT, frame, level, random_command, reports, vehicle};

/// Inputs for the decoder test.
const N_DECODER_INPUTS: u64 = 800_000;
/// Inputs for the vehicle test.
const N_VEHICLE_INPUTS: u64 = 250_000;

/// Mixed into the fixed seeds: `QUADLAB_FUZZ_SEED` (what `cargo xtask
/// fuzz` sets for each longer run; `docs/untrusted-input.md`), 0 by default
/// so a plain `cargo test` replays the same inputs every time.
fn seed_offset() -> u64 {
    std::env::var("QUADLAB_FUZZ_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0)
}

/// A COBS frame of arbitrary `payload` with a correct CRC: gets past the
/// CRC, so it exercises postcard's decoding of every field.
fn frame_of_payload(payload: &[u8]) -> Vec<u8> {
    let mut raw = payload.to_vec();
    raw.extend_from_slice(&FRAME_CRC.checksum(payload).to_le_bytes());
    let mut out = vec![0u8; cobs::max_encoding_length(raw.len())];
    let n = cobs::encode(&raw, &mut out);
    out.truncate(n);
    out.push(0);
    out
}

/// Valid frames of both directions.
fn corpus() -> (Vec<Vec<u8>>, Vec<Vec<u8>>) {
    let mut frames = Vec::new();
    let mut payloads = Vec::new();
    for (_, e) in examples() {
        let mut p = [0u8; MAX_MESSAGE_LEN];
        let n = match e {
            Example::Command(c) => {
                frames.push(frame(&c));
                encode_payload(&c, &mut p).unwrap()
            }
            Example::Report(r) => {
                frames.push(frame(&r));
                encode_payload(&r, &mut p).unwrap()
            }
        };
        payloads.push(p[..n].to_vec());
    }
    (frames, payloads)
}

fn mutate(rng: &mut Rng, bytes: &mut Vec<u8>) {
    let n_mutations = 1 + rng.next_u64() % 4;
    for _ in 0..n_mutations {
        let len = bytes.len().max(1);
        let at = (rng.next_u64() as usize) % len;
        match rng.next_u64() % 6 {
            0 if !bytes.is_empty() => bytes[at] ^= 1 << (rng.next_u64() % 8),
            1 if !bytes.is_empty() => bytes[at] = rng.next_u64() as u8,
            2 => bytes.insert(at.min(bytes.len()), rng.next_u64() as u8),
            3 if !bytes.is_empty() => {
                bytes.remove(at);
            }
            4 => bytes.truncate(at),
            _ => {
                // Overlong varint or a large length prefix at a random spot.
                let junk = [0xff, 0xff, 0xff, 0xff, 0xff, 0x0f];
                let at = at.min(bytes.len());
                bytes.splice(
                    at..at,
                    junk.iter().copied().take(1 + (rng.next_u64() % 6) as usize),
                );
            }
        }
    }
}

/// One fuzz input of the decoder.
fn decoder_input(rng: &mut Rng, frames: &[Vec<u8>], payloads: &[Vec<u8>]) -> Vec<u8> {
    match rng.next_u64() % 6 {
        // Random bytes with some delimiters.
        0 => (0..rng.next_u64() % 64)
            .map(|_| {
                if rng.next_u64().is_multiple_of(16) {
                    0
                } else {
                    rng.next_u64() as u8
                }
            })
            .collect(),
        // A valid frame, mutated (the CRC catches it, or the change was a no-op).
        1 | 2 => {
            let mut f = frames[(rng.next_u64() as usize) % frames.len()].clone();
            mutate(rng, &mut f);
            f
        }
        // A valid payload, mutated, with a correct CRC: postcard sees it.
        3 | 4 => {
            let mut p = payloads[(rng.next_u64() as usize) % payloads.len()].clone();
            mutate(rng, &mut p);
            frame_of_payload(&p)
        }
        // Random payload with a correct CRC, or an oversized run.
        _ => {
            if rng.next_u64().is_multiple_of(64) {
                vec![0x55; MAX_FRAME_LEN + (rng.next_u64() % 64) as usize]
            } else {
                let p: Vec<u8> = (0..rng.next_u64() % 48)
                    .map(|_| rng.next_u64() as u8)
                    .collect();
                frame_of_payload(&p)
            }
        }
    }
}

/// Decoded messages re-encode and decode to the same bytes.
fn check_round_trip<M: Message + std::fmt::Debug>(m: &M) {
    let mut a = [0u8; MAX_MESSAGE_LEN];
    let n = encode_payload(m, &mut a).unwrap();
    let again: M = quadlab_core::flight::protocol::frame::decode_payload(&a[..n]).unwrap();
    let mut b = [0u8; MAX_MESSAGE_LEN];
    let n2 = encode_payload(&again, &mut b).unwrap();
    assert_eq!(&a[..n], &b[..n2], "{m:?}");
}

#[test]
fn fuzz_decoder_never_panics_on_random_and_mutated_frames() {
    let started = std::time::Instant::now();
    let mut rng = Rng::new(0xf022_0001 ^ seed_offset());
    let (frames, payloads) = corpus();
    let mut commands = FrameDecoder::new();
    let mut reports = FrameDecoder::new();
    let (mut ok, mut errors) = (0u64, [0u64; 7]);
    let mut tally = |r: Result<(), FrameError>| match r {
        Ok(()) => ok += 1,
        Err(e) => {
            errors[match e {
                FrameError::Oversized => 0,
                FrameError::Cobs => 1,
                FrameError::TooShort => 2,
                FrameError::Crc => 3,
                FrameError::UnknownMessage { .. } => 4,
                FrameError::Malformed => 5,
                FrameError::TrailingBytes => 6,
            }] += 1
        }
    };
    let mut n_bytes = 0u64;
    for _ in 0..N_DECODER_INPUTS {
        let input = decoder_input(&mut rng, &frames, &payloads);
        n_bytes += input.len() as u64;
        // Both directions; chunks of random size, state carried across inputs.
        let split = (rng.next_u64() as usize) % (input.len() + 1);
        for chunk in [&input[..split], &input[split..]] {
            commands.push::<Command>(chunk, |r| {
                if let Ok(m) = &r {
                    check_round_trip(m);
                }
                tally(r.map(|_| ()));
            });
            reports.push::<Report>(chunk, |r| {
                if let Ok(m) = &r {
                    check_round_trip(m);
                }
                tally(r.map(|_| ()));
            });
        }
    }
    // Every reason was reached, and valid frames got through.
    assert!(ok > 10_000, "{ok}");
    assert!(errors.iter().all(|&n| n > 100), "{errors:?}");
    let stats = commands.stats();
    assert_eq!(stats.bytes, n_bytes);
    eprintln!(
        "fuzz decoder: {N_DECODER_INPUTS} inputs ({n_bytes} bytes) × 2 directions, {ok} decoded, \
         rejected [oversized, cobs, short, crc, unknown id, malformed, trailing] = {errors:?}, {:.2} s",
        started.elapsed().as_secs_f64()
    );
}

#[test]
fn fuzz_vehicle_command_handling_never_applies_an_invalid_value() {
    let started = std::time::Instant::now();
    let mut rng = Rng::new(0xf022_0002 ^ seed_offset());
    let (frames, payloads) = corpus();
    let mut v = vehicle();
    let mut t = 0.0;
    let mut n_ticks = 0u64;
    for i in 0..N_VEHICLE_INPUTS {
        match rng.next_u64() % 4 {
            // A well-formed command with random, often invalid, fields.
            0 | 1 => {
                let c = random_command(&mut rng);
                if i % 2 == 0 {
                    v.handle(t, &c);
                } else {
                    v.on_bytes(t, &frame(&c));
                }
            }
            // Mutated bytes.
            _ => v.on_bytes(t, &decoder_input(&mut rng, &frames, &payloads)),
        }
        // Nothing invalid is ever in effect.
        assert_eq!(v.params().validate(), Ok(()));
        assert!(v.manual_pct().iter().all(|&p| p <= 100));
        let r = v.roll_reference_rad();
        assert!(r.is_finite() && r.abs() <= MAX_REFERENCE_RAD);
        if i % 16 == 0 {
            t += DT;
            n_ticks += 1;
            let c = v.tick(t, &level());
            assert!(
                c.commands_pct
                    .iter()
                    .all(|u| u.is_finite() && (0.0..=100.0).contains(u)),
                "{c:?}"
            );
            if !v.armed() {
                assert_eq!(c.commands_pct, [0.0; 4]);
            }
            // Every report the vehicle sends decodes.
            let _ = reports(&mut v);
        }
        if v.outbox_mut().pending().len() > 1500 {
            v.outbox_mut().clear();
        }
    }
    eprintln!(
        "fuzz vehicle: {N_VEHICLE_INPUTS} inputs, {n_ticks} ticks, armed at the end: {}, errors {:?}, {:.2} s",
        v.armed(),
        v.error_counters(),
        started.elapsed().as_secs_f64()
    );
    assert!(v.error_counters().nacks > 1000);
}

// The two tests together fuzz at least a million inputs.
const _: () = assert!(N_DECODER_INPUTS + N_VEHICLE_INPUTS >= 1_000_000);
