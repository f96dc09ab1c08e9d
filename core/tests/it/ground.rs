//! The ground side's link state machine, alone (with hand-made reports) and
//! joined to a vehicle, on a simulated 10 ms clock.

use quadlab_core::flight::ground::{Ground, GroundConfig, GroundEvent, LinkState, SendError};
use quadlab_core::flight::protocol::messages::FirmwareVersion;
use quadlab_core::flight::protocol::vectors::{Example, examples};
use quadlab_core::flight::protocol::{
    Command, ControlMode, NackReason, PROTOCOL_VERSION, ParamId, Report, Telemetry, VehicleKind,
    VehicleMode,
};

use crate::support::{DT, Loop, decode_all, frame};

fn sent(g: &mut Ground) -> Vec<Command> {
    let bytes = g.outbox_mut().pending().to_vec();
    g.outbox_mut().clear();
    decode_all::<Command>(&bytes)
}

fn n_heartbeats(commands: &[Command]) -> usize {
    commands
        .iter()
        .filter(|c| matches!(c, Command::Heartbeat { .. }))
        .count()
}

fn version(protocol_version: u16) -> Report {
    Report::Version {
        seq: 0,
        protocol_version,
        firmware: FirmwareVersion::truncated("fw"),
        kind: VehicleKind::Board,
        param_schema: 1,
        n_params: 15,
    }
}

fn a_telemetry() -> Telemetry {
    examples()
        .iter()
        .find_map(|(_, e)| match e {
            Example::Report(Report::Telemetry(t)) => Some(*t),
            _ => None,
        })
        .unwrap()
}

fn telemetry(seq: u32) -> Vec<u8> {
    frame(&Report::Telemetry(Telemetry {
        seq,
        ..a_telemetry()
    }))
}

/// A ground connected at t = 0 to a hand-driven vehicle.
fn connected() -> (Ground, Vec<GroundEvent>) {
    let mut g = Ground::new(GroundConfig::default());
    let mut events = Vec::new();
    assert_eq!(g.state(), LinkState::Disconnected);
    g.connect(0.0);
    assert_eq!(g.state(), LinkState::Handshaking);
    assert!(matches!(
        sent(&mut g)[..],
        [Command::Hello {
            protocol_version: PROTOCOL_VERSION,
            ..
        }]
    ));
    g.on_bytes(0.0, &frame(&version(PROTOCOL_VERSION)), |e| events.push(e));
    assert_eq!(g.state(), LinkState::Connected);
    assert!(matches!(events[..], [GroundEvent::Connected(_)]));
    // The first heartbeat goes at once.
    assert_eq!(n_heartbeats(&sent(&mut g)), 1);
    (g, events)
}

#[test]
fn ground_sends_a_heartbeat_after_every_5_telemetry_frames() {
    let (mut g, _) = connected();
    let mut total = 0;
    // 100 frames arriving within 5 ms: the 100 ms rule never fires.
    for seq in 0..100 {
        let t = seq as f64 * 5e-5;
        g.on_bytes(t, &telemetry(seq), |_| {});
        g.tick(t, |_| {});
        let hb = n_heartbeats(&sent(&mut g));
        assert_eq!(hb, usize::from(seq % 5 == 4), "after frame {seq}");
        total += hb;
    }
    assert_eq!(total, 20);
    assert_eq!(g.stats().telemetry, 100);
    assert_eq!(g.stats().sequence_gaps, 0);
}

#[test]
fn ground_sends_a_heartbeat_at_least_every_100_ms_without_telemetry() {
    let (mut g, _) = connected();
    let mut times = Vec::new();
    for k in 1..=100 {
        let t = k as f64 * DT;
        // Something arrives now and then, so the link stays up.
        if k % 20 == 0 {
            g.on_bytes(t, &frame(&Report::Heartbeat { seq: 0 }), |_| {});
        }
        g.tick(t, |_| {});
        if n_heartbeats(&sent(&mut g)) > 0 {
            times.push(t);
        }
    }
    assert_eq!(times.len(), 10, "{times:?}");
    // Every 100 ms (to rounding: the clock is k · 10 ms).
    assert!(
        times.windows(2).all(|w| (w[1] - w[0] - 0.1).abs() < 1e-9),
        "{times:?}"
    );
    assert_eq!(g.state(), LinkState::Connected);
}

#[test]
fn ground_declares_the_link_lost_after_the_timeout_and_handshakes_again() {
    let (mut g, _) = connected();
    let mut events = Vec::new();
    g.on_bytes(0.1, &telemetry(0), |e| events.push(e));
    let mut lost_at = None;
    for k in 11..200 {
        let t = k as f64 * DT;
        g.tick(t, |e| events.push(e));
        if lost_at.is_none() && g.state() == LinkState::Lost {
            lost_at = Some(t);
        }
    }
    let lost_at = lost_at.unwrap();
    assert!(
        lost_at - 0.1 > 0.5 && lost_at - 0.1 <= 0.5 + DT + 1e-9,
        "{lost_at}"
    );
    assert!(events.contains(&GroundEvent::Lost));
    assert_eq!(g.stats().losses, 1);
    // Hellos every 250 ms while lost, and no heartbeats.
    let out = sent(&mut g);
    let hellos = out
        .iter()
        .filter(|c| matches!(c, Command::Hello { .. }))
        .count();
    assert!((5..=7).contains(&hellos), "{out:?}");
    assert!(n_heartbeats(&out) <= 10 + 1);
    assert_eq!(
        g.send(2.0, Command::Arm { seq: 0 }),
        Err(SendError::NotConnected)
    );
    // The vehicle answers again: connected.
    g.on_bytes(2.0, &frame(&version(PROTOCOL_VERSION)), |e| events.push(e));
    assert_eq!(g.state(), LinkState::Connected);
    // A vehicle that restarted refuses commands until a new handshake:
    // the ground handshakes again by itself.
    sent(&mut g);
    let seq = g.send(2.0, Command::Disarm { seq: 0 }).unwrap();
    sent(&mut g);
    let nack = Report::Nack {
        seq,
        reason: NackReason::HandshakeRequired,
    };
    g.on_bytes(2.01, &frame(&nack), |e| events.push(e));
    assert_eq!(g.state(), LinkState::Handshaking);
    assert!(matches!(sent(&mut g)[..], [Command::Hello { .. }]));
    assert_eq!(g.n_pending(), 0);
}

#[test]
fn ground_refuses_a_vehicle_of_another_protocol_version_and_says_which() {
    let mut g = Ground::new(GroundConfig::default());
    g.connect(0.0);
    let mut events = Vec::new();
    g.on_bytes(0.0, &frame(&version(PROTOCOL_VERSION + 1)), |e| {
        events.push(e)
    });
    assert_eq!(
        g.state(),
        LinkState::Incompatible {
            vehicle_version: PROTOCOL_VERSION + 1
        }
    );
    assert!(matches!(events[..], [GroundEvent::Incompatible(_)]));
    sent(&mut g);
    g.tick(1.0, |_| {});
    assert!(sent(&mut g).is_empty());
}

#[test]
fn ground_counts_sequence_gaps_crc_errors_and_latency() {
    let (mut g, _) = connected();
    for seq in [0, 1, 2, 5, 6, 10] {
        g.on_bytes(0.01, &telemetry(seq), |_| {});
    }
    assert_eq!(g.stats().telemetry, 6);
    assert_eq!(g.stats().sequence_gaps, 2 + 3);
    assert!((g.stats().telemetry_loss() - 5.0 / 11.0).abs() < 1e-12);
    // A corrupted frame: a CRC error, not a report.
    let mut bad = telemetry(11);
    bad[3] ^= 0x40;
    g.on_bytes(0.02, &bad, |_| {});
    assert_eq!(g.decoder_stats().crc, 1);
    assert_eq!(g.stats().telemetry, 6);
    // Garbage, then a good frame: recovered.
    g.on_bytes(0.02, &[0x13, 0x37, 0x00, 0xff], |_| {});
    g.on_bytes(0.02, &[0x00], |_| {});
    g.on_bytes(0.03, &telemetry(12), |_| {});
    assert_eq!(g.stats().telemetry, 7);
    // Latency: the echo of the heartbeat sent at 0.2 s arrives 37 ms later.
    sent(&mut g);
    g.tick(0.2, |_| {});
    let hb = sent(&mut g);
    let Some(Command::Heartbeat { seq }) = hb.first().copied() else {
        panic!("{hb:?}")
    };
    g.on_bytes(0.237, &frame(&Report::Heartbeat { seq }), |_| {});
    let latency = g.stats().last_latency_s.unwrap();
    assert!((latency - 0.037).abs() < 1e-12, "{latency}");
}

#[test]
fn ground_retries_a_command_without_answer_then_gives_up() {
    let config = GroundConfig {
        link_timeout_s: 100.0,
        ..GroundConfig::default()
    };
    let mut g = Ground::new(config);
    g.connect(0.0);
    g.on_bytes(0.0, &frame(&version(PROTOCOL_VERSION)), |_| {});
    sent(&mut g);
    let seq = g.send(0.0, Command::Arm { seq: 999 }).unwrap();
    let mut events = Vec::new();
    let mut arms = Vec::new();
    for k in 0..100 {
        let t = k as f64 * DT;
        g.tick(t, |e| events.push(e));
        for c in sent(&mut g) {
            if let Command::Arm { seq: s } = c {
                arms.push((t, s));
            }
        }
    }
    // Sent 3 times in all (at 0, 0.2 and 0.4 s, the same seq), then given up.
    let Some(first) = decode_all::<Command>(&frame(&Command::Arm { seq }))
        .first()
        .copied()
    else {
        panic!()
    };
    assert_eq!(first.seq(), seq);
    assert_eq!(arms.len(), 3, "{arms:?}");
    assert!(arms.iter().all(|(_, s)| *s == seq));
    assert_eq!(g.stats().retries, 2);
    assert_eq!(events, vec![GroundEvent::GaveUp { seq }]);
    assert_eq!(g.n_pending(), 0);
    // A late answer to a given-up command is ignored.
    g.on_bytes(1.0, &frame(&Report::Ack { seq }), |e| events.push(e));
    assert_eq!(events.len(), 1);
    // At most MAX_PENDING waiting at once.
    for _ in 0..quadlab_core::flight::ground::MAX_PENDING {
        g.send(1.0, Command::Disarm { seq: 0 }).unwrap();
    }
    assert_eq!(
        g.send(1.0, Command::Disarm { seq: 0 }),
        Err(SendError::TooManyPending)
    );
    assert_eq!(
        g.send(1.0, Command::Heartbeat { seq: 0 }),
        Err(SendError::Reserved)
    );
}

#[test]
fn ground_and_vehicle_handshake_arm_fly_every_mode_and_read_back_a_parameter() {
    let mut l = Loop::new(GroundConfig::default());
    l.ground.connect(0.0);
    l.run(0.1);
    assert_eq!(l.ground.state(), LinkState::Connected);
    let info = *l.ground.vehicle().unwrap();
    assert_eq!(info.protocol_version, PROTOCOL_VERSION);
    assert_eq!(info.firmware.as_str(), "quadlab-test");
    let t = l.t();
    let arm = l.ground.send(t, Command::Arm { seq: 0 }).unwrap();
    l.run(0.05);
    assert!(
        l.events.contains(&GroundEvent::Acked { seq: arm }),
        "{:?}",
        l.events
    );
    assert!(l.vehicle.armed());
    // Manual, then single axis, then square wave.
    let t = l.t();
    l.ground
        .send(
            t,
            Command::ManualMotors {
                seq: 0,
                pct: [20; 4],
            },
        )
        .unwrap();
    l.run(0.05);
    assert_eq!(l.vehicle.mode(), VehicleMode::Manual);
    assert_eq!(l.vehicle.stabilizer().commands().commands_pct, [20.0; 4]);
    for mode in [ControlMode::SingleAxis, ControlMode::SquareWave] {
        let t = l.t();
        let seq = l.ground.send(t, Command::SetMode { seq: 0, mode }).unwrap();
        l.run(0.5);
        assert!(l.events.contains(&GroundEvent::Acked { seq }));
    }
    assert_eq!(l.vehicle.mode(), VehicleMode::SquareWave);
    // A refused value comes back as a Nack with the reason.
    let t = l.t();
    let bad = l
        .ground
        .send(
            t,
            Command::SetParam {
                seq: 0,
                id: ParamId::LinkTimeout.index(),
                value: -1.0,
            },
        )
        .unwrap();
    let good = l
        .ground
        .send(
            t,
            Command::SetParam {
                seq: 0,
                id: ParamId::RollKd.index(),
                value: 0.04,
            },
        )
        .unwrap();
    let get = l.ground.send(t, Command::GetParams { seq: 0 }).unwrap();
    l.run(0.05);
    assert!(l.events.contains(&GroundEvent::Nacked {
        seq: bad,
        reason: NackReason::ParamOutOfRange {
            param: ParamId::LinkTimeout.index()
        }
    }));
    assert!(l.events.contains(&GroundEvent::Acked { seq: good }));
    let read_back = l.events.iter().find_map(|e| match e {
        GroundEvent::Params { seq, values } if *seq == get => Some(*values),
        _ => None,
    });
    assert_eq!(read_back.map(|v| v.roll_kd), Some(0.04));
    // Ten seconds of flight: heartbeats keep the vehicle armed, no losses.
    l.run(10.0);
    assert!(l.vehicle.armed());
    let s = *l.ground.stats();
    assert_eq!((s.sequence_gaps, s.losses, s.gave_up), (0, 0, 0));
    // 50 Hz telemetry: a heartbeat per 5 frames (10 per second) and no
    // 100 ms gap, so about 10 heartbeats per second.
    assert!(s.telemetry > 500 && s.heartbeats_sent > 100, "{s:?}");
    assert!(s.last_latency_s.is_some_and(|l| l <= 2.0 * DT), "{s:?}");
    // The cable is pulled: the vehicle cuts its motors, the ground sees a loss.
    l.linked = false;
    let pulled_at = l.t();
    l.run(1.0);
    assert!(!l.vehicle.armed());
    assert_eq!(l.vehicle.stabilizer().commands().commands_pct, [0.0; 4]);
    assert_eq!(l.ground.state(), LinkState::Lost);
    assert!(l.events.contains(&GroundEvent::Lost));
    // Plugged back: handshake again, then Disarm acknowledges the failsafe.
    l.linked = true;
    l.run(0.5);
    assert_eq!(l.ground.state(), LinkState::Connected);
    assert!(pulled_at > 0.0);
    let t = l.t();
    let disarm = l.ground.send(t, Command::Disarm { seq: 0 }).unwrap();
    l.run(0.05);
    assert!(l.events.contains(&GroundEvent::Acked { seq: disarm }));
    assert_eq!(l.vehicle.mode(), VehicleMode::Disarmed);
}
