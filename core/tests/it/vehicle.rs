//! The vehicle program's safety rules and modes, on a simulated 10 ms clock.

use quadlab_core::flight::protocol::messages::{MAX_REFERENCE_RAD, REFERENCE_PARAM};
use quadlab_core::flight::protocol::params::PARAM_SPECS;
use quadlab_core::flight::protocol::{
    Command, ControlMode, N_PARAMS, NackReason, PROTOCOL_VERSION, ParamId, ParamValues, Report,
    VehicleLink, VehicleMode,
};
use quadlab_core::rng::Rng;

use crate::support::{DT, answer, command, level, ready, reports, vehicle};

#[test]
fn motors_never_spin_at_boot_whatever_arrives_before_the_handshake() {
    let mut v = vehicle();
    for k in 0..100 {
        let t = k as f64 * DT;
        // Commands before a handshake are refused.
        let r = command(
            &mut v,
            t,
            Command::ManualMotors {
                seq: 1,
                pct: [80; 4],
            },
        );
        assert_eq!(
            answer(&r),
            Report::Nack {
                seq: 1,
                reason: NackReason::HandshakeRequired
            }
        );
        let r = command(&mut v, t, Command::Arm { seq: 2 });
        assert_eq!(
            answer(&r),
            Report::Nack {
                seq: 2,
                reason: NackReason::HandshakeRequired
            }
        );
        command(&mut v, t, Command::Heartbeat { seq: 0 });
        assert_eq!(v.tick(t, &level()).commands_pct, [0.0; 4]);
        assert!(!v.armed());
    }
    assert_eq!(v.mode(), VehicleMode::Disarmed);
}

#[test]
fn hello_of_another_version_gets_version_and_a_nack_and_no_handshake() {
    let mut v = vehicle();
    let r = command(
        &mut v,
        0.0,
        Command::Hello {
            seq: 4,
            protocol_version: PROTOCOL_VERSION + 1,
        },
    );
    assert!(matches!(
        r[0],
        Report::Version {
            seq: 4,
            protocol_version: PROTOCOL_VERSION,
            ..
        }
    ));
    assert_eq!(
        r[1],
        Report::Nack {
            seq: 4,
            reason: NackReason::VersionMismatch {
                vehicle_version: PROTOCOL_VERSION
            }
        }
    );
    assert!(!v.handshake_done());
}

#[test]
fn arming_needs_an_explicit_arm_with_every_motor_command_at_zero() {
    let mut v = vehicle();
    let hello = Command::Hello {
        seq: 0,
        protocol_version: PROTOCOL_VERSION,
    };
    command(&mut v, 0.0, hello);
    // No heartbeat yet.
    let r = command(&mut v, 0.0, Command::Arm { seq: 1 });
    assert_eq!(
        answer(&r),
        Report::Nack {
            seq: 1,
            reason: NackReason::NoLink
        }
    );
    command(&mut v, 0.0, Command::Heartbeat { seq: 0 });
    // No sensor sample yet.
    let r = command(&mut v, 0.0, Command::Arm { seq: 2 });
    assert_eq!(
        answer(&r),
        Report::Nack {
            seq: 2,
            reason: NackReason::SensorTimeout
        }
    );
    v.tick(0.0, &level());
    // A motor at 10 %: refused, and nothing spins.
    let r = command(
        &mut v,
        0.0,
        Command::ManualMotors {
            seq: 3,
            pct: [0, 0, 10, 0],
        },
    );
    assert_eq!(answer(&r), Report::Ack { seq: 3 });
    let r = command(&mut v, 0.0, Command::Arm { seq: 4 });
    assert_eq!(
        answer(&r),
        Report::Nack {
            seq: 4,
            reason: NackReason::MotorsNotZero
        }
    );
    assert_eq!(v.tick(0.01, &level()).commands_pct, [0.0; 4]);
    // A closed-loop mode would spin the motors at once: refused too.
    command(
        &mut v,
        0.01,
        Command::SetMode {
            seq: 5,
            mode: ControlMode::SingleAxis,
        },
    );
    let r = command(&mut v, 0.01, Command::Arm { seq: 6 });
    assert_eq!(
        answer(&r),
        Report::Nack {
            seq: 6,
            reason: NackReason::MotorsNotZero
        }
    );
    // Manual at 0 (entering manual mode zeroes the commands): armed.
    command(
        &mut v,
        0.01,
        Command::SetMode {
            seq: 7,
            mode: ControlMode::Manual,
        },
    );
    assert_eq!(v.manual_pct(), [0; 4]);
    let r = command(&mut v, 0.01, Command::Arm { seq: 8 });
    assert_eq!(answer(&r), Report::Ack { seq: 8 });
    assert!(v.armed());
    assert_eq!(v.tick(0.02, &level()).commands_pct, [0.0; 4]);
    // "Update": the four values take effect on receipt.
    command(
        &mut v,
        0.02,
        Command::ManualMotors {
            seq: 9,
            pct: [10, 20, 30, 100],
        },
    );
    assert_eq!(
        v.tick(0.03, &level()).commands_pct,
        [10.0, 20.0, 30.0, 100.0]
    );
    assert_eq!(v.mode(), VehicleMode::Manual);
    // Disarm: motors 0, and the manual values are back at 0 for the next arm.
    let r = command(&mut v, 0.03, Command::Disarm { seq: 10 });
    assert_eq!(answer(&r), Report::Ack { seq: 10 });
    assert_eq!(v.tick(0.04, &level()).commands_pct, [0.0; 4]);
    assert_eq!(v.manual_pct(), [0; 4]);
}

#[test]
fn manual_motors_outside_manual_mode_is_refused() {
    let mut v = vehicle();
    ready(&mut v, 0.0);
    command(
        &mut v,
        0.0,
        Command::SetMode {
            seq: 1,
            mode: ControlMode::SquareWave,
        },
    );
    let r = command(
        &mut v,
        0.0,
        Command::ManualMotors {
            seq: 2,
            pct: [1; 4],
        },
    );
    assert_eq!(
        answer(&r),
        Report::Nack {
            seq: 2,
            reason: NackReason::WrongMode
        }
    );
    assert_eq!(v.manual_pct(), [0; 4]);
}

/// Every out-of-range command and the reason it must get.
fn out_of_range_commands() -> Vec<(Command, NackReason)> {
    let mut cases = Vec::new();
    for motor_idx in 0..4 {
        for value in [101u8, 150, 255] {
            let mut pct = [0u8; 4];
            pct[motor_idx] = value;
            cases.push((
                Command::ManualMotors { seq: 0, pct },
                NackReason::MotorOutOfRange {
                    motor_idx: motor_idx as u8,
                },
            ));
        }
    }
    for roll_rad in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
        cases.push((
            Command::SetReference { seq: 0, roll_rad },
            NackReason::NotFinite {
                param: REFERENCE_PARAM,
            },
        ));
    }
    for roll_rad in [
        MAX_REFERENCE_RAD * 1.001,
        -MAX_REFERENCE_RAD * 1.001,
        10.0,
        -1e30,
    ] {
        cases.push((
            Command::SetReference { seq: 0, roll_rad },
            NackReason::ReferenceOutOfRange,
        ));
    }
    for spec in PARAM_SPECS {
        let param = spec.id.index();
        for value in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
            cases.push((
                Command::SetParam {
                    seq: 0,
                    id: param,
                    value,
                },
                NackReason::NotFinite { param },
            ));
            let mut values = ParamValues::default();
            let mut all = values.to_array();
            all[usize::from(param)] = value;
            values = from_array(all);
            cases.push((
                Command::SetParams { seq: 0, values },
                NackReason::NotFinite { param },
            ));
        }
        // Just outside each end (a negative timeout, a gain of −0.001, …).
        let below = spec.min - spec.min.abs().max(1.0) * 1e-3;
        let above = spec.max + spec.max.abs().max(1.0) * 1e-3;
        for value in [below, above, -1.0e9, 1.0e9] {
            cases.push((
                Command::SetParam {
                    seq: 0,
                    id: param,
                    value,
                },
                NackReason::ParamOutOfRange { param },
            ));
        }
    }
    for id in N_PARAMS as u8..=255 {
        cases.push((
            Command::SetParam {
                seq: 0,
                id,
                value: 0.5,
            },
            NackReason::UnknownParam { param: id },
        ));
    }
    cases
}

fn from_array(a: [f32; N_PARAMS]) -> ParamValues {
    let mut p = ParamValues::default();
    for id in ParamId::ALL {
        // Bypass validation only to build an invalid message to send.
        let slot: &mut f32 = match id {
            ParamId::FilterAlpha => &mut p.filter_alpha,
            ParamId::RollKp => &mut p.roll_kp,
            ParamId::RollKi => &mut p.roll_ki,
            ParamId::RollKd => &mut p.roll_kd,
            ParamId::PitchKp => &mut p.pitch_kp,
            ParamId::PitchKi => &mut p.pitch_ki,
            ParamId::PitchKd => &mut p.pitch_kd,
            ParamId::YawKp => &mut p.yaw_kp,
            ParamId::YawKi => &mut p.yaw_ki,
            ParamId::YawKd => &mut p.yaw_kd,
            ParamId::SquareAmplitude => &mut p.square_amplitude_rad,
            ParamId::SquarePeriod => &mut p.square_period_s,
            ParamId::LinkTimeout => &mut p.link_timeout_s,
            ParamId::TelemetryRate => &mut p.telemetry_rate_hz,
            ParamId::BaseThrottle => &mut p.base_throttle_pct,
        };
        *slot = a[id as usize];
    }
    p
}

#[test]
fn every_out_of_range_command_gets_a_nack_with_the_reason_and_is_never_applied() {
    let mut v = vehicle();
    ready(&mut v, 0.0);
    command(
        &mut v,
        0.0,
        Command::ManualMotors {
            seq: 60000,
            pct: [0; 4],
        },
    );
    let cases = out_of_range_commands();
    assert!(cases.len() > 400, "{}", cases.len());
    for (i, (cmd, reason)) in cases.into_iter().enumerate() {
        let seq = i as u16;
        let cmd = cmd.with_seq(seq);
        let params = *v.params();
        let manual = v.manual_pct();
        let reference = v.roll_reference_rad();
        let r = command(&mut v, 0.0, cmd);
        assert_eq!(answer(&r), Report::Nack { seq, reason }, "{cmd:?}");
        assert_eq!(*v.params(), params, "{cmd:?}");
        assert_eq!(v.manual_pct(), manual, "{cmd:?}");
        assert_eq!(
            v.roll_reference_rad().to_bits(),
            reference.to_bits(),
            "{cmd:?}"
        );
    }
    assert_eq!(v.tick(0.01, &level()).commands_pct, [0.0; 4]);
}

#[test]
fn parameters_set_read_back_and_revert_to_the_defaults() {
    let mut v = vehicle();
    ready(&mut v, 0.0);
    let defaults = *v.defaults();
    // The stabilizer's roll gains are the defaults.
    assert_eq!((defaults.roll_kp, defaults.roll_ki), (0.2, 0.05));
    // What is reported is what runs: the f32 parameter, in the controller.
    assert_eq!(
        v.stabilizer().controller().config().angle[0].kp,
        f64::from(0.2f32)
    );
    assert_eq!(defaults.link_timeout_s, 0.5);
    let r = command(
        &mut v,
        0.0,
        Command::SetParam {
            seq: 1,
            id: ParamId::RollKp.index(),
            value: 0.35,
        },
    );
    assert_eq!(answer(&r), Report::Ack { seq: 1 });
    let r = command(
        &mut v,
        0.0,
        Command::SetParam {
            seq: 2,
            id: ParamId::LinkTimeout.index(),
            value: 0.8,
        },
    );
    assert_eq!(answer(&r), Report::Ack { seq: 2 });
    // Applied to the stabilizer itself.
    assert_eq!(
        v.stabilizer().controller().config().angle[0].kp,
        f64::from(0.35f32)
    );
    assert_eq!(
        v.stabilizer().supervisor().config().heartbeat_timeout_s,
        f64::from(0.8f32)
    );
    let Report::Params { seq: 3, values } =
        answer(&command(&mut v, 0.0, Command::GetParams { seq: 3 }))
    else {
        panic!("no Params")
    };
    assert_eq!((values.roll_kp, values.link_timeout_s), (0.35, 0.8));
    // All at once; then revert.
    let all = ParamValues {
        filter_alpha: 0.9,
        ..values
    };
    assert_eq!(
        answer(&command(
            &mut v,
            0.0,
            Command::SetParams {
                seq: 4,
                values: all
            }
        )),
        Report::Ack { seq: 4 }
    );
    assert_eq!(*v.params(), all);
    let Report::Params { seq: 5, values } =
        answer(&command(&mut v, 0.0, Command::RevertParams { seq: 5 }))
    else {
        panic!("no Params")
    };
    assert_eq!(values, defaults);
    assert_eq!(
        v.stabilizer().controller().config().angle[0].kp,
        f64::from(0.2f32)
    );
}

#[test]
fn emergency_stop_latches_through_disarm_and_arm_until_a_deliberate_reset() {
    let mut v = vehicle();
    ready(&mut v, 0.0);
    command(&mut v, 0.0, Command::Arm { seq: 1 });
    command(
        &mut v,
        0.0,
        Command::ManualMotors {
            seq: 2,
            pct: [40; 4],
        },
    );
    assert_eq!(v.tick(0.01, &level()).commands_pct, [40.0; 4]);
    let r = command(&mut v, 0.01, Command::EmergencyStop { seq: 3 });
    assert_eq!(answer(&r), Report::Ack { seq: 3 });
    assert!(r.iter().any(|r| matches!(r, Report::Text { .. })));
    let mut t = 0.02;
    for seq in 4..50 {
        command(&mut v, t, Command::Heartbeat { seq });
        assert_eq!(
            answer(&command(&mut v, t, Command::Disarm { seq })),
            Report::Ack { seq }
        );
        let r = command(&mut v, t, Command::Arm { seq: seq + 1000 });
        assert_eq!(
            answer(&r),
            Report::Nack {
                seq: seq + 1000,
                reason: NackReason::EmergencyStopLatched
            }
        );
        assert_eq!(v.tick(t, &level()).commands_pct, [0.0; 4]);
        assert_eq!(v.mode(), VehicleMode::EmergencyStop);
        t += DT;
    }
    let reset = Command::ResetEmergencyStop { seq: 100 };
    assert_eq!(answer(&command(&mut v, t, reset)), Report::Ack { seq: 100 });
    // A retry of the same reset (its Ack lost) is answered the same, not NotLatched.
    assert_eq!(answer(&command(&mut v, t, reset)), Report::Ack { seq: 100 });
    let r = command(&mut v, t, Command::ResetEmergencyStop { seq: 101 });
    assert_eq!(
        answer(&r),
        Report::Nack {
            seq: 101,
            reason: NackReason::NotLatched
        }
    );
    // Still disarmed, with the manual commands back at 0: arming works again.
    assert_eq!(v.mode(), VehicleMode::Disarmed);
    assert_eq!(v.manual_pct(), [0; 4]);
    assert_eq!(
        answer(&command(&mut v, t, Command::Arm { seq: 102 })),
        Report::Ack { seq: 102 }
    );
}

/// The watchdog, on a simulated clock: heartbeats at random times (jitter up
/// to 0.9 of the timeout between them), random link timeouts; after the last
/// heartbeat the motors are 0 and the vehicle disarmed within timeout + one
/// control period, every time, and not before the timeout.
#[test]
fn watchdog_cuts_the_motors_within_timeout_plus_one_period_across_heartbeat_jitter() {
    let mut rng = Rng::new(0x5eed_0012);
    let mut worst_margin_s = f64::INFINITY;
    for trial in 0..300 {
        let mut v = vehicle();
        let timeout_s = [0.5, 0.1 + 0.9 * rng.uniform()][(trial % 2) as usize] as f32;
        ready(&mut v, 0.0);
        let r = command(
            &mut v,
            0.0,
            Command::SetParam {
                seq: 1,
                id: ParamId::LinkTimeout.index(),
                value: timeout_s,
            },
        );
        assert_eq!(answer(&r), Report::Ack { seq: 1 });
        let timeout_s = f64::from(timeout_s);
        command(&mut v, 0.0, Command::Arm { seq: 2 });
        command(
            &mut v,
            0.0,
            Command::ManualMotors {
                seq: 3,
                pct: [30; 4],
            },
        );
        // Heartbeats between the ticks at random times until `stop_s`.
        let stop_s = 0.5 + 2.0 * rng.uniform();
        let mut next_hb = 0.0;
        let mut last_hb = 0.0;
        let mut tripped_at = None;
        for k in 1..1000u32 {
            let t = f64::from(k) * DT;
            while next_hb < t && next_hb < stop_s {
                command(&mut v, next_hb, Command::Heartbeat { seq: k as u16 });
                last_hb = next_hb;
                next_hb += 0.9 * timeout_s * rng.uniform();
            }
            let c = v.tick(t, &level());
            reports(&mut v);
            if t - last_hb <= timeout_s {
                assert!(
                    v.armed(),
                    "trial {trial}: disarmed at {t} with a heartbeat at {last_hb}"
                );
                assert_eq!(c.commands_pct, [30.0; 4]);
            } else if tripped_at.is_none() {
                assert!(
                    !v.armed() && c.commands_pct == [0.0; 4],
                    "trial {trial} t {t}"
                );
                tripped_at = Some(t);
            }
            if let Some(t_trip) = tripped_at {
                assert!(!v.armed());
                assert_eq!(c.commands_pct, [0.0; 4]);
                assert_eq!(v.mode(), VehicleMode::Failsafe);
                assert_eq!(v.link(), VehicleLink::Lost);
                if t > t_trip + 0.1 {
                    break;
                }
            }
        }
        let t_trip = tripped_at.expect("never tripped");
        let after = t_trip - last_hb;
        // The first 10 ms tick past the timeout: within (timeout, timeout + DT].
        assert!(
            after > timeout_s && after <= timeout_s + DT + 1e-9,
            "trial {trial}: cut {after} s after the last heartbeat, timeout {timeout_s}"
        );
        worst_margin_s = worst_margin_s.min(timeout_s + DT - after);
        // Back: the failsafe stays latched until a disarm.
        command(&mut v, t_trip, Command::Heartbeat { seq: 0 });
        let r = command(&mut v, t_trip, Command::Arm { seq: 9 });
        assert_eq!(
            answer(&r),
            Report::Nack {
                seq: 9,
                reason: NackReason::FailsafeLatched
            }
        );
        command(&mut v, t_trip, Command::Disarm { seq: 10 });
        assert_eq!(
            answer(&command(&mut v, t_trip, Command::Arm { seq: 11 })),
            Report::Ack { seq: 11 }
        );
        assert_eq!(v.tick(t_trip + DT, &level()).commands_pct, [0.0; 4]);
    }
    assert!(worst_margin_s >= -1e-9, "{worst_margin_s}");
}

#[test]
fn single_axis_holds_the_roll_reference_and_square_wave_swings_around_it() {
    let mut v = vehicle();
    ready(&mut v, 0.0);
    command(&mut v, 0.0, Command::Arm { seq: 1 });
    command(
        &mut v,
        0.0,
        Command::SetMode {
            seq: 2,
            mode: ControlMode::SingleAxis,
        },
    );
    let r = command(
        &mut v,
        0.0,
        Command::SetReference {
            seq: 3,
            roll_rad: 0.1,
        },
    );
    assert_eq!(answer(&r), Report::Ack { seq: 3 });
    // Level vehicle, roll reference +0.1 rad: positive roll torque, so motors
    // on one side above the others (and all running).
    let c = v.tick(0.01, &level());
    assert_eq!(v.mode(), VehicleMode::SingleAxis);
    assert!(c.commands_pct.iter().all(|u| *u > 5.0), "{c:?}");
    assert!(v.stabilizer().control().torque_in_body_n_m.x > 0.0);
    assert_eq!(v.stabilizer().setpoint().euler_rad.x, f64::from(0.1f32));
    // Square wave: ± amplitude around 0.1 rad, period 1 s from the mode change.
    command(
        &mut v,
        0.01,
        Command::SetMode {
            seq: 4,
            mode: ControlMode::SquareWave,
        },
    );
    let a = f64::from(v.params().square_amplitude_rad);
    let centre = f64::from(0.1f32);
    for k in 2..400 {
        let t = k as f64 * DT;
        command(&mut v, t, Command::Heartbeat { seq: k });
        v.tick(t, &level());
        let phase = (t - 0.01) % 1.0;
        let expected = if phase < 0.5 { centre + a } else { centre - a };
        // Boundary ticks fall either side by the rounding of k·DT.
        if (phase - 0.5).abs() > 1e-6 && phase > 1e-6 && phase < 1.0 - 1e-6 {
            let got = v.stabilizer().setpoint().euler_rad.x;
            assert!((got - expected).abs() < 1e-9, "t {t}: {got} vs {expected}");
        }
    }
    assert_eq!(v.mode(), VehicleMode::SquareWave);
}

#[test]
fn telemetry_comes_at_the_telemetry_rate_with_consecutive_sequence_numbers() {
    let mut v = vehicle();
    ready(&mut v, 0.0);
    let mut seqs = Vec::new();
    for k in 1..=200 {
        v.tick(k as f64 * DT, &level());
        for r in reports(&mut v) {
            if let Report::Telemetry(t) = r {
                seqs.push(t.seq);
            }
        }
    }
    // 50 Hz over 2 s on a 100 Hz clock: every other tick.
    assert_eq!(seqs.len(), 100);
    assert!(seqs.windows(2).all(|w| w[1] == w[0] + 1));
    command(
        &mut v,
        2.0,
        Command::SetParam {
            seq: 1,
            id: ParamId::TelemetryRate.index(),
            value: 1000.0,
        },
    );
    let mut n = 0;
    for k in 201..=300 {
        v.tick(k as f64 * DT, &level());
        n += reports(&mut v)
            .iter()
            .filter(|r| matches!(r, Report::Telemetry(_)))
            .count();
    }
    // At most one frame per control period.
    assert_eq!(n, 100);
}
