//! The virtual quadcopter driven by core's `Ground` over its bytes, on a
//! simulated 10 ms clock: handshake, arming, every mode, parameters, the
//! emergency stop and the heartbeat watchdog.

use quadlab_core::flight::ground::{Ground, GroundConfig, GroundEvent, LinkState};
use quadlab_core::flight::protocol::{
    Command, ControlMode, NackReason, ParamId, Telemetry, VehicleKind, VehicleMode,
};
use quadlab_lab::virtual_quad::{VirtualPlant, VirtualQuad, VirtualQuadConfig};

/// The ground's loop period \[s\].
const DT: f64 = 0.01;

struct Bench {
    quad: VirtualQuad,
    ground: Ground,
    events: Vec<GroundEvent>,
    /// Whether the ground's bytes reach the vehicle.
    uplink: bool,
}

impl Bench {
    fn new(plant: VirtualPlant) -> Bench {
        let quad = VirtualQuad::new(VirtualQuadConfig {
            plant,
            seed: 3,
            ..VirtualQuadConfig::default()
        })
        .unwrap();
        Bench {
            quad,
            ground: Ground::new(GroundConfig::default()),
            events: Vec::new(),
            uplink: true,
        }
    }

    fn t(&self) -> f64 {
        self.quad.time_s()
    }

    /// One 10 ms period: ground → vehicle, physics, vehicle → ground.
    fn step(&mut self) {
        let up = self.ground.outbox_mut().pending().to_vec();
        self.ground.outbox_mut().clear();
        if self.uplink {
            self.quad.push_bytes(&up);
        }
        self.quad.advance(DT);
        let mut down = Vec::new();
        self.quad.drain_output(&mut down);
        let t = self.t();
        let events = &mut self.events;
        self.ground.on_bytes(t, &down, |e| events.push(e));
        self.ground.tick(t, |e| events.push(e));
    }

    fn run(&mut self, seconds: f64) {
        for _ in 0..(seconds / DT).round() as u64 {
            self.step();
        }
    }

    /// Connects and waits for the handshake.
    fn connect(&mut self) {
        self.ground.connect(self.t());
        self.run(0.3);
        assert_eq!(self.ground.state(), LinkState::Connected);
        let info = self.ground.vehicle().unwrap();
        assert_eq!(info.kind, VehicleKind::Virtual);
    }

    /// Sends `command` and returns its answer (Ack, Nack or Params).
    fn send(&mut self, command: Command) -> GroundEvent {
        let seq = self.ground.send(self.t(), command).unwrap();
        for _ in 0..100 {
            self.step();
            let answer = self.events.iter().copied().find(|e| {
                matches!(*e,
                    GroundEvent::Acked { seq: s }
                    | GroundEvent::Nacked { seq: s, .. }
                    | GroundEvent::Params { seq: s, .. } if s == seq)
            });
            if let Some(a) = answer {
                return a;
            }
        }
        panic!("no answer to {command:?}: {:?}", self.events)
    }

    fn acked(&mut self, command: Command) {
        let answer = self.send(command);
        assert!(
            matches!(answer, GroundEvent::Acked { .. }),
            "{command:?}: {answer:?}"
        );
    }

    fn telemetry(&self) -> Vec<Telemetry> {
        self.events
            .iter()
            .filter_map(|e| match e {
                GroundEvent::Telemetry(t) => Some(*t),
                _ => None,
            })
            .collect()
    }

    fn armed_in(&mut self, mode: ControlMode) {
        self.connect();
        self.acked(Command::Arm { seq: 0 });
        if mode != ControlMode::Manual {
            self.acked(Command::SetMode { seq: 0, mode });
        }
        assert!(self.quad.state().armed);
    }
}

#[test]
fn handshake_then_telemetry_flows_and_nothing_spins() {
    let mut b = Bench::new(VirtualPlant::Rig);
    b.connect();
    b.run(1.0);
    let tel = b.telemetry();
    // 50 Hz telemetry for about a second.
    assert!(tel.len() >= 45, "{}", tel.len());
    assert!(tel.iter().all(|t| !t.armed && t.motors_pct == [0.0; 4]));
    assert_eq!(b.ground.stats().sequence_gaps, 0);
    assert_eq!(b.quad.state().mode, VehicleMode::Disarmed);
}

#[test]
fn manual_update_spins_the_motors_it_names() {
    let mut b = Bench::new(VirtualPlant::Rig);
    b.armed_in(ControlMode::Manual);
    b.acked(Command::ManualMotors {
        seq: 0,
        pct: [30, 10, 30, 10],
    });
    b.run(0.1);
    let s = b.quad.state();
    assert_eq!(s.mode, VehicleMode::Manual);
    assert_eq!(s.motors_pct, [30.0, 10.0, 30.0, 10.0]);
    assert!(s.state.rotor_speeds.iter().all(|w| *w > 0.0));
    // Out of range: refused, not applied.
    let answer = b.send(Command::ManualMotors {
        seq: 0,
        pct: [30, 101, 30, 10],
    });
    assert!(
        matches!(
            answer,
            GroundEvent::Nacked {
                reason: NackReason::MotorOutOfRange { motor_idx: 1 },
                ..
            }
        ),
        "{answer:?}"
    );
    assert_eq!(b.quad.state().motors_pct, [30.0, 10.0, 30.0, 10.0]);
}

#[test]
fn single_axis_holds_the_roll_reference_on_the_rig() {
    let mut b = Bench::new(VirtualPlant::Rig);
    b.armed_in(ControlMode::SingleAxis);
    let reference_rad = 10f32.to_radians();
    b.acked(Command::SetReference {
        seq: 0,
        roll_rad: reference_rad,
    });
    b.run(5.0);
    let phi = b.quad.state().state.euler.x;
    // 1.5°: the tuned PID settles in about 1 s; the rest is IMU noise and
    // the complementary filter's bias on the hanging rig.
    assert!(
        (phi - f64::from(reference_rad)).abs() < 1.5f64.to_radians(),
        "phi = {} deg",
        phi.to_degrees()
    );
    let last = *b.telemetry().last().unwrap();
    assert_eq!(last.mode, VehicleMode::SingleAxis);
    assert!((last.reference_roll_rad - reference_rad).abs() < 1e-6);
    assert!(b.quad.state().fault.is_none());
}

#[test]
fn square_wave_swings_the_reference_with_its_period() {
    let mut b = Bench::new(VirtualPlant::Rig);
    b.armed_in(ControlMode::SquareWave);
    b.run(3.0);
    let refs: Vec<f32> = b.telemetry().iter().map(|t| t.reference_roll_rad).collect();
    let amplitude = b.quad.vehicle().params().square_amplitude_rad;
    let tail = &refs[refs.len() - 100..];
    // Two seconds of telemetry at 50 Hz span two 1 s periods: both levels.
    assert!(
        tail.iter().any(|r| (r - amplitude).abs() < 1e-6),
        "{tail:?}"
    );
    assert!(
        tail.iter().any(|r| (r + amplitude).abs() < 1e-6),
        "{tail:?}"
    );
    assert_eq!(b.quad.state().mode, VehicleMode::SquareWave);
}

#[test]
fn a_parameter_set_is_read_back() {
    let mut b = Bench::new(VirtualPlant::Rig);
    b.connect();
    b.acked(Command::SetParam {
        seq: 0,
        id: ParamId::FilterAlpha as u8,
        value: 0.95,
    });
    let GroundEvent::Params { values, .. } = b.send(Command::GetParams { seq: 0 }) else {
        panic!("no params")
    };
    assert_eq!(values.filter_alpha, 0.95);
    let answer = b.send(Command::SetParam {
        seq: 0,
        id: ParamId::FilterAlpha as u8,
        value: f32::NAN,
    });
    assert!(matches!(answer, GroundEvent::Nacked { .. }), "{answer:?}");
    assert_eq!(b.quad.vehicle().params().filter_alpha, 0.95);
}

#[test]
fn emergency_stop_stops_the_motors_and_latches() {
    let mut b = Bench::new(VirtualPlant::Rig);
    b.armed_in(ControlMode::Manual);
    b.acked(Command::ManualMotors {
        seq: 0,
        pct: [40; 4],
    });
    b.run(0.2);
    b.acked(Command::EmergencyStop { seq: 0 });
    b.run(0.02);
    let s = b.quad.state();
    assert_eq!(s.mode, VehicleMode::EmergencyStop);
    assert_eq!(s.motors_pct, [0.0; 4]);
    let answer = b.send(Command::Arm { seq: 0 });
    assert!(
        matches!(
            answer,
            GroundEvent::Nacked {
                reason: NackReason::EmergencyStopLatched,
                ..
            }
        ),
        "{answer:?}"
    );
}

#[test]
fn no_heartbeat_means_motors_zero_and_disarmed_within_timeout_plus_one_period() {
    for plant in [VirtualPlant::Rig, VirtualPlant::FreeFlight] {
        let mut b = Bench::new(plant);
        b.armed_in(ControlMode::Manual);
        b.acked(Command::ManualMotors {
            seq: 0,
            pct: [20; 4],
        });
        b.run(0.5);
        assert_eq!(b.quad.state().motors_pct, [20.0; 4]);
        // The cable is cut: the last heartbeat arrived at or before now.
        b.uplink = false;
        let cut_s = b.t();
        let timeout_s = f64::from(b.quad.vehicle().params().link_timeout_s);
        let mut stopped_s = None;
        while b.t() < cut_s + 2.0 {
            b.quad.advance(0.001);
            let s = b.quad.state();
            if !s.armed && s.motors_pct == [0.0; 4] {
                stopped_s = Some(s.time_s);
                break;
            }
        }
        let stopped_s = stopped_s.unwrap();
        // One control period of slack, plus one plant step of rounding.
        assert!(
            stopped_s - cut_s <= timeout_s + 0.01 + 0.001 + 1e-9,
            "{plant:?}: {} s",
            stopped_s - cut_s
        );
        assert_eq!(b.quad.state().mode, VehicleMode::Failsafe);
    }
}

#[test]
fn same_seed_same_bytes() {
    let run = || {
        let mut b = Bench::new(VirtualPlant::Rig);
        b.armed_in(ControlMode::SingleAxis);
        b.run(1.0);
        b.telemetry()
    };
    assert_eq!(run(), run());
}

#[test]
fn free_flight_rests_on_the_floor_then_climbs_in_manual() {
    let mut b = Bench::new(VirtualPlant::FreeFlight);
    b.armed_in(ControlMode::Manual);
    b.run(1.0);
    assert_eq!(b.quad.state().state.position.z, 0.0);
    b.acked(Command::ManualMotors {
        seq: 0,
        pct: [100; 4],
    });
    b.run(0.5);
    let s = b.quad.state();
    assert!(s.state.position.z > 0.05, "{}", s.state.position.z);
    assert!(s.fault.is_none());
}

/// Lesson 17's guided experiment, step by step, on the virtual quadcopter
/// (no board): connect, arm, manual "Update", single axis, the square wave,
/// record, identify. What the lesson tells the student to expect holds.
#[test]
fn lesson_17_guided_experiment_on_the_virtual_quadcopter() {
    use quadlab_core::analysis::sysid::{Identified, identify_second_order};
    let mut b = Bench::new(VirtualPlant::Rig);
    // 1–2. Connect, arm in manual; nothing spins until Update.
    b.armed_in(ControlMode::Manual);
    assert_eq!(b.quad.state().motors_pct, [0.0; 4]);
    // 3. Manual: motor 3 faster than motor 1 leans the rig towards motor 1
    // (τx = L (T3 − T1) > 0: φ grows), and the hanging rig settles at a lean.
    b.acked(Command::ManualMotors {
        seq: 0,
        pct: [40, 40, 45, 40],
    });
    b.run(4.0);
    let lean = b.quad.state().state.euler.x;
    // Measured: about 31.5° (the scenario's soft pendulum, m g d ≈ 0.09 N m/rad).
    println!("manual lean {} deg", lean.to_degrees());
    assert!(
        (20.0..40.0).contains(&lean.to_degrees()),
        "lean {} deg",
        lean.to_degrees()
    );
    // 4. Single axis: the PID holds a 10° reference.
    b.acked(Command::SetMode {
        seq: 0,
        mode: ControlMode::SingleAxis,
    });
    b.acked(Command::SetReference {
        seq: 0,
        roll_rad: 10f32.to_radians(),
    });
    b.run(4.0);
    let phi = b.quad.state().state.euler.x;
    assert!(
        (phi.to_degrees() - 10.0).abs() < 1.5,
        "{}",
        phi.to_degrees()
    );
    // 5–6. Square wave, recorded for 20 s (the telemetry at 50 Hz).
    b.acked(Command::SetMode {
        seq: 0,
        mode: ControlMode::SquareWave,
    });
    b.events.clear();
    b.run(20.0);
    let rec = b.telemetry();
    assert!(rec.len() > 900, "{} rows", rec.len());
    let u: Vec<f64> = rec
        .iter()
        .map(|t| f64::from(t.reference_roll_rad))
        .collect();
    let y: Vec<f64> = rec.iter().map(|t| f64::from(t.euler_rad[0])).collect();
    let dt = f64::from(rec[1].time_ms - rec[0].time_ms) * 1e-3;
    assert!((dt - 0.02).abs() < 1e-9, "telemetry every {dt} s");
    // 7. Identify the closed loop φ_ref → φ on the first 70 %, predict the rest.
    let n_fit = u.len() * 7 / 10;
    let m = identify_second_order(&u[..n_fit], &y[..n_fit], dt).unwrap();
    let nrmse = Identified::SecondOrder(m).nrmse(&u, &y, n_fit..u.len());
    println!("closed loop: {m:?}, held-out NRMSE {nrmse}");
    // Measured: K ≈ 0.49, ωn ≈ 4.5 rad/s, ζ ≈ 0.41, held-out NRMSE ≈ 0.02.
    // The gain is well below 1: in a 0.5 s half period the loop does not
    // reach the reference, so the fitted model describes the square-wave
    // response, not the steady state (the lesson says so).
    assert!((0.3..0.8).contains(&m.gain), "{m:?}");
    assert!((0.25..0.7).contains(&m.damping_ratio), "{m:?}");
    assert!((3.0..8.0).contains(&m.natural_frequency_rad_s), "{m:?}");
    assert!(nrmse < 0.05, "{nrmse}");
    assert!(b.quad.state().fault.is_none());
}

/// Telemetry frames (their sequence numbers) of `seconds` of a virtual
/// quadcopter at `rate_hz`, drained once at the end: a catch-up over many
/// ticks (a stalled SITL) loses no frame to the vehicle's 2 KiB outbox.
fn telemetry_seqs(rate_hz: Option<u32>, seconds: f64) -> (VirtualQuad, Vec<u32>) {
    use quadlab_core::flight::protocol::{FrameDecoder, Report};
    let mut quad = VirtualQuad::new(VirtualQuadConfig {
        telemetry_rate_hz: rate_hz,
        ..VirtualQuadConfig::default()
    })
    .unwrap();
    quad.advance_to(seconds);
    let mut out = Vec::new();
    quad.drain_output(&mut out);
    let mut seqs = Vec::new();
    FrameDecoder::new().push::<Report>(&out, |r| {
        if let Ok(Report::Telemetry(t)) = r {
            seqs.push(t.seq);
        }
    });
    (quad, seqs)
}

#[test]
fn a_telemetry_rate_above_the_control_rate_shortens_the_control_period() {
    // 1 kHz: a 1 ms control period, one frame per period, none lost over
    // 0.5 s drained at once (about 40 KB, twenty outboxes' worth).
    let (quad, seqs) = telemetry_seqs(Some(1000), 0.5);
    assert!((499..=501).contains(&seqs.len()), "{} frames", seqs.len());
    assert!(seqs.windows(2).all(|w| w[1] == w[0] + 1), "a gap");
    assert!((quad.vehicle().stabilizer().control_period_s() - 0.001).abs() < 1e-12);
    assert_eq!(quad.vehicle().params().get(ParamId::TelemetryRate), 1000.0);
    // "Revert to defaults" keeps the rate the quadcopter was started with.
    assert_eq!(
        quad.vehicle().defaults().get(ParamId::TelemetryRate),
        1000.0
    );
    // 100 Hz: the scenario's 10 ms period is kept.
    let (quad, seqs) = telemetry_seqs(Some(100), 1.0);
    assert!((99..=101).contains(&seqs.len()), "{} frames", seqs.len());
    assert!((quad.vehicle().stabilizer().control_period_s() - 0.01).abs() < 1e-12);
    // The default: 50 Hz.
    let (_, seqs) = telemetry_seqs(None, 1.0);
    assert!((49..=51).contains(&seqs.len()), "{} frames", seqs.len());
}

#[test]
fn a_telemetry_rate_outside_1_to_1000_hz_is_refused() {
    for hz in [0, 1001, u32::MAX] {
        let e = VirtualQuad::new(VirtualQuadConfig {
            telemetry_rate_hz: Some(hz),
            ..VirtualQuadConfig::default()
        })
        .err()
        .map(|e| e.to_string());
        assert_eq!(
            e.as_deref(),
            Some(format!("virtual quadcopter: telemetry rate {hz} Hz: must be 1–1000 Hz").as_str())
        );
    }
}

#[test]
fn at_1_khz_the_rig_still_holds_its_roll_reference() {
    // The gains and the filter are derived for the 1 ms period: the rig
    // armed in single axis holds a 10° reference as at 10 ms.
    let mut b = Bench::new(VirtualPlant::Rig);
    b.quad = VirtualQuad::new(VirtualQuadConfig {
        telemetry_rate_hz: Some(1000),
        ..VirtualQuadConfig::default()
    })
    .unwrap();
    b.armed_in(ControlMode::SingleAxis);
    b.acked(Command::SetReference {
        seq: 0,
        roll_rad: 10f32.to_radians(),
    });
    b.run(5.0);
    let roll_deg = b.quad.state().state.euler.x.to_degrees();
    // 1.5°, as at 10 ms (`single_axis…` above): settling plus IMU noise and
    // the filter's bias on the hanging rig.
    assert!((roll_deg - 10.0).abs() < 1.5, "roll {roll_deg}°");
    assert!(b.quad.state().fault.is_none());
    assert_eq!(b.ground.stats().sequence_gaps, 0);
}
