//! The bridge in front of the virtual quadcopter, in simulated time, with a
//! scripted ground station: the acceptance script without sockets
//! (the pymavlink tests in `cli/tests/bin/pymavlink.rs` do it over UDP),
//! refusals, and fuzzed datagrams.

use mavlink::MavHeader;
use mavlink::dialects::common::{
    AttitudeTargetTypemask, COMMAND_LONG_DATA, HEARTBEAT_DATA, MavAutopilot, MavCmd, MavMessage,
    MavModeFlag, MavParamType, MavResult, MavState, MavType, PARAM_REQUEST_LIST_DATA,
    PARAM_REQUEST_READ_DATA, PARAM_SET_DATA, SET_ATTITUDE_TARGET_DATA,
};
use quadlab_core::sim::rng::Rng;

use super::wire::{WireStats, encode};
use super::{Bridge, BridgeConfig};
use crate::virtual_quad::{VirtualQuad, VirtualQuadConfig};

/// The control period the harness steps at \[s\].
const STEP_S: f64 = 0.01;

struct Rig {
    quad: VirtualQuad,
    bridge: Bridge,
    now_s: f64,
    seq: u8,
    /// Everything the ground station received, with the time.
    got: Vec<(f64, MavMessage)>,
    /// Send a ground-station HEARTBEAT every second.
    heartbeats: bool,
    next_heartbeat_s: f64,
}

impl Rig {
    fn new() -> Rig {
        let Ok(quad) = VirtualQuad::new(VirtualQuadConfig::default()) else {
            panic!("virtual quad")
        };
        let Ok(bridge) = Bridge::new(BridgeConfig::default()) else {
            panic!("bridge")
        };
        Rig {
            quad,
            bridge,
            now_s: 0.0,
            seq: 0,
            got: Vec::new(),
            heartbeats: true,
            next_heartbeat_s: 0.0,
        }
    }

    fn gcs_send(&mut self, message: MavMessage) {
        let header = MavHeader {
            system_id: 255,
            component_id: 190,
            sequence: self.seq,
        };
        self.seq = self.seq.wrapping_add(1);
        let Some(frame) = encode(header, &message, &mut WireStats::default()) else {
            panic!("encode")
        };
        self.bridge.on_datagram(self.now_s, &frame);
    }

    fn run_for(&mut self, duration_s: f64) {
        let end = self.now_s + duration_s;
        while self.now_s < end - 1e-9 {
            if self.heartbeats && self.now_s >= self.next_heartbeat_s {
                self.next_heartbeat_s += 1.0;
                self.gcs_send(MavMessage::HEARTBEAT(HEARTBEAT_DATA {
                    mavtype: MavType::MAV_TYPE_GCS,
                    autopilot: MavAutopilot::MAV_AUTOPILOT_INVALID,
                    ..HEARTBEAT_DATA::default()
                }));
            }
            self.now_s += STEP_S;
            self.quad.advance_to(self.now_s);
            let mut bytes = Vec::new();
            self.quad.drain_output(&mut bytes);
            self.bridge.on_lab_bytes(self.now_s, &bytes);
            self.bridge.tick(self.now_s);
            bytes.clear();
            self.bridge.drain_lab_output(&mut bytes);
            self.quad.push_bytes(&bytes);
            let mut stats = WireStats::default();
            while let Some(frame) = self.bridge.pop_frame() {
                let now = self.now_s;
                super::wire::decode_datagram(&frame, &mut stats, |h, m| {
                    assert_eq!((h.system_id, h.component_id), (1, 1));
                    self.got.push((now, m));
                });
            }
            assert_eq!(stats.rejected_datagrams, 0);
        }
    }

    fn since(&self, t0: f64) -> impl Iterator<Item = &MavMessage> {
        self.got
            .iter()
            .filter(move |(t, _)| *t >= t0)
            .map(|(_, m)| m)
    }

    fn last_heartbeat(&self) -> HEARTBEAT_DATA {
        let Some(hb) = self.got.iter().rev().find_map(|(_, m)| match m {
            MavMessage::HEARTBEAT(h) => Some(h.clone()),
            _ => None,
        }) else {
            panic!("no HEARTBEAT")
        };
        hb
    }

    fn texts_since(&self, t0: f64) -> Vec<String> {
        self.since(t0)
            .filter_map(|m| match m {
                MavMessage::STATUSTEXT(s) => s.text.to_str().ok().map(String::from),
                _ => None,
            })
            .collect()
    }

    fn acks_since(&self, t0: f64) -> Vec<(MavCmd, MavResult, i32)> {
        self.since(t0)
            .filter_map(|m| match m {
                MavMessage::COMMAND_ACK(a) => Some((a.command, a.result, a.result_param2)),
                _ => None,
            })
            .collect()
    }

    fn params_since(&self, t0: f64) -> Vec<(String, u16, f32)> {
        self.since(t0)
            .filter_map(|m| match m {
                MavMessage::PARAM_VALUE(p) => {
                    assert_eq!(p.param_type, MavParamType::MAV_PARAM_TYPE_REAL32);
                    assert_eq!(p.param_count, 16);
                    Some((
                        p.param_id.to_str().ok()?.to_string(),
                        p.param_index,
                        p.param_value,
                    ))
                }
                _ => None,
            })
            .collect()
    }

    fn command(&mut self, command: MavCmd, param1: f32, param2: f32) {
        self.gcs_send(MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
            command,
            param1,
            param2,
            target_system: 1,
            target_component: 1,
            ..COMMAND_LONG_DATA::default()
        }));
    }

    fn param_set(&mut self, name: &str, value: f32) {
        self.gcs_send(MavMessage::PARAM_SET(PARAM_SET_DATA {
            param_value: value,
            target_system: 1,
            target_component: 1,
            param_id: name.into(),
            param_type: MavParamType::MAV_PARAM_TYPE_REAL32,
        }));
    }

    fn read(&mut self, name: &str) -> f32 {
        let t0 = self.now_s;
        self.gcs_send(MavMessage::PARAM_REQUEST_READ(PARAM_REQUEST_READ_DATA {
            param_index: -1,
            target_system: 1,
            target_component: 1,
            param_id: name.into(),
        }));
        self.run_for(0.1);
        let Some((_, _, v)) = self.params_since(t0).into_iter().find(|p| p.0 == name) else {
            panic!("no PARAM_VALUE for {name}")
        };
        v
    }
}

fn attitude_roll(m: &MavMessage) -> Option<f32> {
    match m {
        MavMessage::ATTITUDE(a) => Some(a.roll),
        _ => None,
    }
}

#[test]
fn the_acceptance_script_in_simulated_time() {
    let mut rig = Rig::new();
    rig.run_for(1.5);
    let hb = rig.last_heartbeat();
    assert_eq!(hb.mavtype, MavType::MAV_TYPE_QUADROTOR);
    assert_eq!(hb.autopilot, MavAutopilot::MAV_AUTOPILOT_GENERIC);
    assert!(
        hb.base_mode
            .contains(MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED)
    );
    assert!(
        !hb.base_mode
            .contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED)
    );
    assert_eq!(
        (hb.custom_mode, hb.system_status),
        (1, MavState::MAV_STATE_STANDBY)
    );
    // ATTITUDE at the telemetry rate (50 Hz): 50 in the last second.
    let n = rig.since(0.5).filter_map(attitude_roll).count();
    assert!((49..=51).contains(&n), "{n}");
    for kind in [
        "SCALED_IMU",
        "SERVO_OUTPUT_RAW",
        "DISTANCE_SENSOR",
        "SYS_STATUS",
    ] {
        assert!(
            rig.since(0.5).any(|m| format!("{m:?}").starts_with(kind)),
            "{kind}"
        );
    }

    // The parameter list, a set and its read-back.
    let t0 = rig.now_s;
    rig.gcs_send(MavMessage::PARAM_REQUEST_LIST(PARAM_REQUEST_LIST_DATA {
        target_system: 1,
        target_component: 1,
    }));
    rig.run_for(0.1);
    let list = rig.params_since(t0);
    assert_eq!(list.len(), 16, "{list:?}");
    assert_eq!(list[0].0, "FILT_ALPHA");
    assert_eq!((list[15].0.as_str(), list[15].2), ("GCS_TIMEOUT", 3.0));
    rig.param_set("FILT_ALPHA", 0.97);
    rig.run_for(0.1);
    assert_eq!(rig.read("FILT_ALPHA"), 0.97);
    assert_eq!(rig.quad.vehicle().params().filter_alpha, 0.97);

    // A refused set leaves the value and says why.
    let kp = rig.read("ROLL_KP");
    for bad in [f32::NAN, 1000.0] {
        let t0 = rig.now_s;
        rig.param_set("ROLL_KP", bad);
        rig.run_for(0.1);
        let answer = rig.params_since(t0);
        assert_eq!(answer, [("ROLL_KP".to_string(), 1, kp)]);
        let texts = rig.texts_since(t0);
        assert!(
            texts.iter().any(|t| t.starts_with("ROLL_KP=")
                && (t.ends_with("refused: not a finite number")
                    || t.ends_with("refused: not in [0, 100] N m/rad"))),
            "{texts:?}"
        );
    }
    assert_eq!(rig.quad.vehicle().params().roll_kp, kp);

    // Arming outside manual mode is refused, with the vehicle's reason.
    let t0 = rig.now_s;
    rig.command(MavCmd::MAV_CMD_DO_SET_MODE, 1.0, 2.0);
    rig.run_for(0.1);
    rig.command(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, 1.0, 0.0);
    rig.run_for(0.1);
    rig.command(MavCmd::MAV_CMD_DO_SET_MODE, 1.0, 1.0);
    rig.run_for(0.1);
    assert_eq!(
        rig.acks_since(t0),
        [
            (
                MavCmd::MAV_CMD_DO_SET_MODE,
                MavResult::MAV_RESULT_ACCEPTED,
                0
            ),
            (
                MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
                MavResult::MAV_RESULT_DENIED,
                8
            ),
            (
                MavCmd::MAV_CMD_DO_SET_MODE,
                MavResult::MAV_RESULT_ACCEPTED,
                0
            ),
        ]
    );
    let texts = rig.texts_since(t0);
    assert!(
        texts.iter().any(|t| t.contains("all four commands at 0")),
        "{texts:?}"
    );
    assert!(!rig.quad.state().armed);

    // Arm, single axis, a 10° roll target.
    let t0 = rig.now_s;
    rig.command(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, 1.0, 0.0);
    rig.run_for(0.1);
    rig.command(MavCmd::MAV_CMD_DO_SET_MODE, 1.0, 2.0);
    rig.run_for(1.0);
    assert_eq!(
        rig.acks_since(t0),
        [
            (
                MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
                MavResult::MAV_RESULT_ACCEPTED,
                0
            ),
            (
                MavCmd::MAV_CMD_DO_SET_MODE,
                MavResult::MAV_RESULT_ACCEPTED,
                0
            )
        ]
    );
    let hb = rig.last_heartbeat();
    assert!(
        hb.base_mode
            .contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED)
    );
    assert_eq!(
        (hb.custom_mode, hb.system_status),
        (2, MavState::MAV_STATE_ACTIVE)
    );
    let half = 10f32.to_radians() / 2.0;
    for _ in 0..30 {
        rig.gcs_send(MavMessage::SET_ATTITUDE_TARGET(SET_ATTITUDE_TARGET_DATA {
            q: [half.cos(), half.sin(), 0.0, 0.0],
            target_system: 1,
            target_component: 1,
            type_mask: AttitudeTargetTypemask::ATTITUDE_TARGET_TYPEMASK_BODY_ROLL_RATE_IGNORE,
            thrust: 0.5,
            ..SET_ATTITUDE_TARGET_DATA::default()
        }));
        rig.run_for(0.1);
    }
    let t3 = rig.now_s - 0.05;
    let rolls: Vec<f32> = rig.since(t3).filter_map(attitude_roll).collect();
    assert!(!rolls.is_empty());
    for roll in rolls {
        assert!(
            (roll.to_degrees() - 10.0).abs() < 2.0,
            "{}",
            roll.to_degrees()
        );
    }
    assert!((rig.quad.vehicle().roll_reference_rad() - 10f32.to_radians()).abs() < 1e-6);

    // The ground station goes silent: the lab link closes after 3 s, the
    // vehicle's failsafe 0.5 s later.
    rig.heartbeats = false;
    let silent_s = rig.next_heartbeat_s - 1.0;
    rig.run_for(4.0);
    assert!(!rig.bridge.gcs_alive());
    assert!(!rig.quad.state().armed);
    let hb = rig.last_heartbeat();
    assert!(
        !hb.base_mode
            .contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED)
    );
    assert_eq!(hb.system_status, MavState::MAV_STATE_CRITICAL);
    let failsafe_at = rig
        .got
        .iter()
        .find_map(|(t, m)| match m {
            MavMessage::STATUSTEXT(s)
                if s.text
                    .to_str()
                    .is_ok_and(|t| t.starts_with("failsafe (link lost)")) =>
            {
                Some(*t)
            }
            _ => None,
        })
        .unwrap_or(f64::INFINITY);
    let after = failsafe_at - silent_s;
    // 3 s GCS timeout + 0.5 s lab link timeout, to within two control periods.
    assert!((3.4..=3.6).contains(&after), "{after}");
    let servo = rig.since(rig.now_s - 0.1).find_map(|m| match m {
        MavMessage::SERVO_OUTPUT_RAW(s) => {
            Some([s.servo1_raw, s.servo2_raw, s.servo3_raw, s.servo4_raw])
        }
        _ => None,
    });
    assert_eq!(servo, Some([1000; 4]));
}

#[test]
fn commands_without_a_ground_station_heartbeat_are_refused() {
    let mut rig = Rig::new();
    rig.heartbeats = false;
    rig.run_for(0.5);
    rig.command(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, 1.0, 0.0);
    rig.command(MavCmd::MAV_CMD_DO_SET_MODE, 1.0, 7.0);
    rig.command(MavCmd::MAV_CMD_NAV_TAKEOFF, 0.0, 0.0);
    rig.run_for(0.1);
    assert_eq!(
        rig.acks_since(0.0),
        [
            (
                MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
                MavResult::MAV_RESULT_TEMPORARILY_REJECTED,
                0
            ),
            (MavCmd::MAV_CMD_DO_SET_MODE, MavResult::MAV_RESULT_DENIED, 0),
            (
                MavCmd::MAV_CMD_NAV_TAKEOFF,
                MavResult::MAV_RESULT_UNSUPPORTED,
                0
            ),
        ]
    );
    assert!(!rig.quad.state().armed);
    assert!(
        rig.texts_since(0.0)
            .iter()
            .any(|t| t.contains("send HEARTBEAT first"))
    );
}

/// Random bytes, truncated and bit-flipped frames: never a panic, every bad
/// datagram counted, and the vehicle's parameters changed only by the
/// whole, valid PARAM_SETs among them.
#[test]
fn fuzz_garbage_and_truncated_datagrams_are_ignored_and_counted() {
    let mut rig = Rig::new();
    rig.run_for(0.5);
    let before = *rig.quad.vehicle().params();
    let mut corpus = Vec::new();
    for m in [
        MavMessage::HEARTBEAT(HEARTBEAT_DATA::default()),
        MavMessage::PARAM_REQUEST_LIST(PARAM_REQUEST_LIST_DATA {
            target_system: 1,
            target_component: 1,
        }),
        MavMessage::PARAM_SET(PARAM_SET_DATA {
            param_value: 0.5,
            target_system: 1,
            target_component: 1,
            param_id: "SQW_AMPL".into(),
            param_type: MavParamType::MAV_PARAM_TYPE_REAL32,
        }),
        MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
            command: MavCmd::MAV_CMD_DO_SET_MODE,
            param1: 1.0,
            param2: 3.0,
            target_system: 1,
            target_component: 1,
            ..COMMAND_LONG_DATA::default()
        }),
    ] {
        let Some(f) = encode(MavHeader::default(), &m, &mut WireStats::default()) else {
            panic!()
        };
        corpus.push(f);
    }
    let mut rng = Rng::new(15);
    let n_inputs = 20_000u64;
    let mut n_bad = 0u64;
    for i in 0..n_inputs {
        let mut d = corpus[(rng.next_u64() as usize) % corpus.len()].clone();
        match rng.next_u64() % 4 {
            0 => {
                d = (0..rng.next_u64() % 300)
                    .map(|_| rng.next_u64() as u8)
                    .collect();
            }
            1 => d.truncate((rng.next_u64() as usize) % d.len()),
            2 => {
                let at = (rng.next_u64() as usize) % d.len();
                d[at] ^= 1 << (rng.next_u64() % 8);
            }
            _ => {
                // Garbage before a whole frame: the frame still counts.
                let mut junk: Vec<u8> = (0..1 + rng.next_u64() % 8).map(|_| 0x55).collect();
                junk.extend_from_slice(&d);
                d = junk;
            }
        }
        let before_rejected = rig.bridge.wire_stats().rejected_datagrams;
        rig.bridge.on_datagram(rig.now_s, &d);
        n_bad += rig.bridge.wire_stats().rejected_datagrams - before_rejected;
        if i % 100 == 0 {
            rig.run_for(STEP_S);
        }
    }
    let stats = *rig.bridge.wire_stats();
    assert!(stats.datagrams >= n_inputs);
    // Every input is bad: random bytes, a cut frame, a flipped bit (the
    // CRC-16 catches every single-bit error), or garbage before a frame.
    assert_eq!(n_bad, n_inputs, "{stats:?}");
    assert!(stats.garbage_bytes > 0);
    // The whole frames behind the garbage were decoded, and changed the
    // square-wave amplitude or the mode, never anything else.
    let after = *rig.quad.vehicle().params();
    let mut expected = before;
    expected.square_amplitude_rad = after.square_amplitude_rad;
    assert_eq!(after, expected);
    assert!([before.square_amplitude_rad, 0.5].contains(&after.square_amplitude_rad));
}
