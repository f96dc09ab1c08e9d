//! Shared set-up: a vehicle on the default parameters, a level sensor
//! sample, frame helpers and a ground ↔ vehicle loop on a simulated clock.

use quadlab_core::actuator::ThrustCurve;
use quadlab_core::commander::Reference;
use quadlab_core::controller::pid::PidGains;
use quadlab_core::estimator::Estimator;
use quadlab_core::estimator::complementary::ComplementaryFilter;
use quadlab_core::flight::ground::{Ground, GroundConfig, GroundEvent};
use quadlab_core::flight::protocol::messages::FirmwareVersion;
use quadlab_core::flight::protocol::{
    Command, FrameDecoder, MAX_WIRE_LEN, Message, PROTOCOL_VERSION, Report, VehicleKind,
    encode_frame,
};
use quadlab_core::flight::vehicle::{Vehicle, VehicleConfig};
use quadlab_core::rng::Rng;
use quadlab_core::stabilizer::{
    SensorData, Setpoint, Stabilizer, StabilizerConfig, default_controller_config,
};
use quadlab_core::supervisor::SupervisorConfig;
use quadlab_core::{VehicleParams, nalgebra::Vector3};

/// The control period of every test \[s\] (the paper's 10 ms Task 2).
pub const DT: f64 = 0.01;

/// A vehicle with the complementary filter and roll gains set, disarmed.
pub fn vehicle() -> Vehicle {
    let params = VehicleParams::default();
    let curve = ThrustCurve::example();
    let mut controller = default_controller_config(&params, &curve);
    controller.angle[0] = PidGains {
        kp: 0.2,
        ki: 0.05,
        kd: 0.02,
        ..PidGains::default()
    };
    controller.altitude_enabled = false;
    let config = StabilizerConfig {
        control_period_s: DT,
        controller,
        supervisor: SupervisorConfig::default(),
    };
    let estimator = Estimator::Complementary(ComplementaryFilter::new(0.98, 9.81));
    let stabilizer = Stabilizer::new(
        &params,
        curve,
        config,
        estimator,
        Reference::hold(Setpoint::default()),
    )
    .unwrap();
    Vehicle::new(
        stabilizer,
        VehicleConfig {
            kind: VehicleKind::Virtual,
            firmware: FirmwareVersion::truncated("quadlab-test"),
        },
    )
    .unwrap()
}

/// A fresh level sample: no rotation, gravity on body +z.
pub fn level() -> SensorData {
    SensorData {
        fresh: true,
        gyro_rad_s: Vector3::zeros(),
        accel_m_s2: Vector3::new(0.0, 0.0, 9.81),
        range_m: Some(0.5),
        truth: None,
    }
}

/// `message` as one frame.
pub fn frame<M: Message>(message: &M) -> Vec<u8> {
    let mut out = [0u8; MAX_WIRE_LEN];
    let n = encode_frame(message, &mut out).unwrap();
    out[..n].to_vec()
}

/// Every report waiting in the vehicle's outbox (the outbox is emptied).
pub fn reports(v: &mut Vehicle) -> Vec<Report> {
    let bytes = v.outbox_mut().pending().to_vec();
    v.outbox_mut().clear();
    decode_all::<Report>(&bytes)
}

/// Every message in `bytes`; panics on a bad frame.
pub fn decode_all<M: Message>(bytes: &[u8]) -> Vec<M> {
    let mut d = FrameDecoder::new();
    let mut out = Vec::new();
    d.push::<M>(bytes, |r| out.push(r.unwrap()));
    out
}

/// Sends `command` to `v` at `t` and returns its reports.
pub fn command(v: &mut Vehicle, t: f64, command: Command) -> Vec<Report> {
    v.on_bytes(t, &frame(&command));
    reports(v)
}

/// The one Ack/Nack/answer in `reports` (telemetry and text skipped).
pub fn answer(reports: &[Report]) -> Report {
    let answers: Vec<Report> = reports
        .iter()
        .copied()
        .filter(|r| !matches!(r, Report::Telemetry(_) | Report::Text { .. }))
        .collect();
    assert_eq!(answers.len(), 1, "{reports:?}");
    answers[0]
}

/// Handshake, one heartbeat and one sensor tick at `t`: ready to arm.
pub fn ready(v: &mut Vehicle, t: f64) {
    let r = command(
        v,
        t,
        Command::Hello {
            seq: 0,
            protocol_version: PROTOCOL_VERSION,
        },
    );
    assert!(matches!(r[..], [Report::Version { .. }]), "{r:?}");
    command(v, t, Command::Heartbeat { seq: 0 });
    v.tick(t, &level());
    reports(v);
}

/// A ground and a vehicle joined by a perfect link, on a 10 ms clock.
pub struct Loop {
    /// The ground.
    pub ground: Ground,
    /// The vehicle.
    pub vehicle: Vehicle,
    /// Tick count (time = ticks · DT).
    pub ticks: u64,
    /// Ground events so far.
    pub events: Vec<GroundEvent>,
    /// Whether bytes flow (false: the cable is pulled).
    pub linked: bool,
}

impl Loop {
    /// Both sides at t = 0, not connected.
    pub fn new(config: GroundConfig) -> Loop {
        Loop {
            ground: Ground::new(config),
            vehicle: vehicle(),
            ticks: 0,
            events: Vec::new(),
            linked: true,
        }
    }

    /// The time \[s\].
    pub fn t(&self) -> f64 {
        self.ticks as f64 * DT
    }

    /// One 10 ms period: bytes both ways, vehicle tick, ground tick.
    pub fn step(&mut self) {
        let t = self.t();
        let up = self.ground.outbox_mut().pending().to_vec();
        self.ground.outbox_mut().clear();
        if self.linked {
            self.vehicle.on_bytes(t, &up);
        }
        self.vehicle.tick(t, &level());
        let down = self.vehicle.outbox_mut().pending().to_vec();
        self.vehicle.outbox_mut().clear();
        let events = &mut self.events;
        if self.linked {
            self.ground.on_bytes(t, &down, |e| events.push(e));
        }
        self.ground.tick(t, |e| events.push(e));
        self.ticks += 1;
    }

    /// Runs for `seconds`.
    pub fn run(&mut self, seconds: f64) {
        let n = (seconds / DT).round() as u64;
        for _ in 0..n {
            self.step();
        }
    }
}

/// A random f32, often a special or boundary value.
pub fn random_f32(rng: &mut Rng) -> f32 {
    match rng.next_u64() % 8 {
        0 => f32::NAN,
        1 => [f32::INFINITY, f32::NEG_INFINITY, f32::MAX, f32::MIN][(rng.next_u64() % 4) as usize],
        2 => f32::from_bits(rng.next_u64() as u32),
        3 => -(rng.uniform() as f32),
        _ => (rng.uniform() * 2.0) as f32,
    }
}

/// A random command of any kind, with random (often invalid) fields.
pub fn random_command(rng: &mut Rng) -> Command {
    use quadlab_core::flight::protocol::{ControlMode, ParamValues};
    let seq = rng.next_u64() as u16;
    let mut values = [0f32; 15];
    for v in values.iter_mut() {
        *v = if rng.next_u64().is_multiple_of(4) {
            random_f32(rng)
        } else {
            0.5
        };
    }
    let values = ParamValues {
        filter_alpha: values[0],
        roll_kp: values[1],
        roll_ki: values[2],
        roll_kd: values[3],
        pitch_kp: values[4],
        pitch_ki: values[5],
        pitch_kd: values[6],
        yaw_kp: values[7],
        yaw_ki: values[8],
        yaw_kd: values[9],
        square_amplitude_rad: values[10],
        square_period_s: values[11],
        link_timeout_s: values[12],
        telemetry_rate_hz: values[13] * 100.0,
        base_throttle_pct: values[14] * 50.0,
    };
    let mode = [
        ControlMode::Manual,
        ControlMode::SingleAxis,
        ControlMode::SquareWave,
    ][(rng.next_u64() % 3) as usize];
    match rng.next_u64() % 13 {
        0 => Command::Hello {
            seq,
            protocol_version: if rng.next_u64().is_multiple_of(4) {
                rng.next_u64() as u16
            } else {
                PROTOCOL_VERSION
            },
        },
        1 => Command::Heartbeat { seq },
        2 => Command::SetMode { seq, mode },
        3 => Command::ManualMotors {
            seq,
            pct: [0; 4].map(|_: u8| {
                if rng.next_u64().is_multiple_of(8) {
                    rng.next_u64() as u8
                } else {
                    (rng.next_u64() % 101) as u8
                }
            }),
        },
        4 => Command::SetReference {
            seq,
            roll_rad: random_f32(rng),
        },
        5 => Command::SetParam {
            seq,
            id: (rng.next_u64() % 20) as u8,
            value: random_f32(rng),
        },
        6 => Command::SetParams { seq, values },
        7 => Command::GetParams { seq },
        8 => Command::RevertParams { seq },
        9 => Command::Arm { seq },
        10 => Command::Disarm { seq },
        11 => Command::EmergencyStop { seq },
        _ => Command::ResetEmergencyStop { seq },
    }
}
