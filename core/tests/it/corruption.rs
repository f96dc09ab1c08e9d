//! A telemetry stream with 1 % of its bytes corrupted at random: no
//! corrupted frame is ever accepted, and every frame that arrives intact
//! (its bytes and both delimiters around it untouched) is accepted, so the
//! decoder is back in sync within one frame of any corruption.

use quadlab_core::flight::protocol::{
    ControlMode, ErrorCounters, FailsafeCode, FrameDecoder, Report, Telemetry, VehicleLink,
    VehicleMode,
};
use quadlab_core::rng::Rng;

use crate::support::frame;

const N_FRAMES: usize = 20_000;
const BYTE_ERROR_RATE: f64 = 0.01;

fn telemetry(rng: &mut Rng, seq: u32) -> Telemetry {
    let mut f = || (rng.normal() * 3.0) as f32;
    Telemetry {
        seq,
        time_ms: seq * 20,
        euler_rad: [f(), f(), f()],
        body_rates_rad_s: [f(), f(), f()],
        gyro_rad_s: [f(), f(), f()],
        accel_m_s2: [f(), f(), f()],
        height_m: f(),
        reference_roll_rad: f(),
        motors_pct: [f(), f(), f(), f()],
        mode: VehicleMode::SingleAxis,
        control_mode: ControlMode::SingleAxis,
        armed: true,
        failsafe: FailsafeCode::None,
        link: VehicleLink::Alive,
        errors: ErrorCounters {
            crc: seq / 7,
            ..ErrorCounters::default()
        },
    }
}

#[test]
fn corrupted_telemetry_is_never_accepted_and_the_decoder_resyncs_within_one_frame() {
    let mut rng = Rng::new(0xc022_0001);
    let sent: Vec<Telemetry> = (0..N_FRAMES as u32)
        .map(|s| telemetry(&mut rng, s))
        .collect();
    // The stream, and for each frame its byte range (delimiter included).
    let mut stream = Vec::new();
    let mut ranges = Vec::new();
    for t in &sent {
        let start = stream.len();
        stream.extend(frame(&Report::Telemetry(*t)));
        ranges.push(start..stream.len());
    }
    let mut corrupted = vec![false; stream.len()];
    for (b, c) in stream.iter_mut().zip(corrupted.iter_mut()) {
        if rng.uniform() < BYTE_ERROR_RATE {
            // A different byte (an error, not a no-op), sometimes a 0x00.
            *b ^= 1 + (rng.next_u64() % 255) as u8;
            *c = true;
        }
    }
    let n_corrupted_bytes = corrupted.iter().filter(|&&c| c).count();
    // Frame i is intact if its bytes and the delimiter before it are untouched.
    let intact: Vec<bool> = ranges
        .iter()
        .enumerate()
        .map(|(i, r)| {
            let before = if i == 0 {
                false
            } else {
                corrupted[r.start - 1]
            };
            !before && !corrupted[r.clone()].iter().any(|&c| c)
        })
        .collect();
    let n_damaged_frames = ranges
        .iter()
        .filter(|r| corrupted[(*r).clone()].iter().any(|&c| c))
        .count();
    // Decode in random chunks.
    let mut d = FrameDecoder::new();
    let mut accepted = Vec::new();
    let mut at = 0;
    while at < stream.len() {
        let n = (1 + rng.next_u64() % 300) as usize;
        let end = (at + n).min(stream.len());
        d.push::<Report>(&stream[at..end], |r| {
            if let Ok(report) = r {
                accepted.push(report);
            }
        });
        at = end;
    }
    // 0 corrupted frames accepted: each accepted one is exactly a sent one
    // (bit for bit), in order, and every one undamaged.
    let mut last_seq = None;
    let mut accepted_seqs = vec![false; N_FRAMES];
    for r in &accepted {
        let Report::Telemetry(t) = r else {
            panic!("accepted a non-telemetry report {r:?}")
        };
        let original = &sent[t.seq as usize];
        assert_eq!(
            frame(r),
            frame(&Report::Telemetry(*original)),
            "seq {}",
            t.seq
        );
        assert!(
            last_seq.is_none_or(|l| t.seq > l),
            "out of order at {}",
            t.seq
        );
        last_seq = Some(t.seq);
        accepted_seqs[t.seq as usize] = true;
    }
    // Back in sync within one frame: every intact frame was accepted.
    let missed: Vec<usize> = (0..N_FRAMES)
        .filter(|&i| intact[i] && !accepted_seqs[i])
        .collect();
    assert!(
        missed.is_empty(),
        "intact frames lost: {:?}",
        &missed[..missed.len().min(10)]
    );
    let stats = d.stats();
    eprintln!(
        "corruption: {N_FRAMES} frames, {} bytes, {n_corrupted_bytes} bytes corrupted ({:.3} %), \
         {n_damaged_frames} frames damaged, {} intact, {} accepted, 0 corrupted accepted; \
         rejected: crc {}, framing {}, oversized {}, malformed {}",
        stream.len(),
        100.0 * n_corrupted_bytes as f64 / stream.len() as f64,
        intact.iter().filter(|&&i| i).count(),
        accepted.len(),
        stats.crc,
        stats.framing,
        stats.oversized,
        stats.malformed
    );
    assert!(
        n_damaged_frames > N_FRAMES / 2,
        "the test corrupts enough: {n_damaged_frames}"
    );
}
