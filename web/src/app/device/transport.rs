//! The Device page's byte pipes: bytes in, bytes out, and a closed/error
//! event. Three implementations behind one enum: WebSerial (`serial`), the in-browser
//! virtual quadcopter, and the test transport (the core `Vehicle` on a
//! level, motionless rig: no plant, for tests of the link alone).
//!
//! The protocol and the link logic are not here: they are core's `Ground`
//! and `Vehicle`; a transport only moves bytes.

use super::serial::SerialLink;
use quadlab_core::flight::commander::Reference;
use quadlab_core::flight::estimator::Estimator;
use quadlab_core::flight::estimator::complementary::ComplementaryFilter;
use quadlab_core::flight::protocol::VehicleKind;
use quadlab_core::flight::protocol::messages::FirmwareVersion;
use quadlab_core::flight::stabilizer::{Stabilizer, StabilizerConfig, default_controller_config};
use quadlab_core::flight::supervisor::SupervisorConfig;
use quadlab_core::flight::types::{SensorData, Setpoint};
use quadlab_core::flight::vehicle::{Vehicle, VehicleConfig};
use quadlab_core::model::actuator::ThrustCurve;
use quadlab_core::{VehicleParams, nalgebra::Vector3};
use quadlab_lab::virtual_quad::{VirtualQuad, VirtualQuadConfig};

/// Something that happened to the pipe.
#[derive(Clone, Debug, PartialEq)]
pub enum TransportEvent {
    /// The device is gone (the readable closed, or it was unplugged).
    Lost(String),
    /// A recoverable read error (parity, framing, buffer overrun).
    Recoverable(String),
}

/// One byte pipe.
pub enum Transport {
    /// A WebSerial port.
    Serial(SerialLink),
    /// The virtual quadcopter (`quadlab_lab::virtual_quad`: the core
    /// vehicle on the paper's rig), stepped in real time in the page.
    Virtual(Box<VirtualLink>),
    /// The test transport: the core vehicle stepped in the page, no plant.
    Loopback(Box<Loopback>),
}

/// The virtual quadcopter and its clock origin.
pub struct VirtualLink {
    quad: VirtualQuad,
    /// Page time of the quadcopter's t = 0 [s].
    origin_s: f64,
}

/// Longest real-time catch-up of the virtual quadcopter per poll [s] (a
/// hidden tab's backlog beyond this is skipped, not simulated).
const MAX_CATCH_UP_S: f64 = 0.25;

impl VirtualLink {
    /// A virtual quadcopter on the rig, starting now.
    pub fn new(now_s: f64) -> Result<VirtualLink, String> {
        let quad = VirtualQuad::new(VirtualQuadConfig::default()).map_err(|e| e.to_string())?;
        Ok(VirtualLink {
            quad,
            origin_s: now_s,
        })
    }

    fn step_to(&mut self, now_s: f64, out: &mut Vec<u8>) {
        let behind_s = now_s - self.origin_s - self.quad.time_s();
        if behind_s > MAX_CATCH_UP_S {
            self.origin_s += behind_s - MAX_CATCH_UP_S;
        }
        self.quad.advance_to(now_s - self.origin_s);
        self.quad.drain_output(out);
    }
}

impl Transport {
    /// Send `bytes` (dropped if the pipe is closed).
    pub fn write(&mut self, now_s: f64, bytes: &[u8]) {
        match self {
            Transport::Serial(s) => s.write(bytes),
            Transport::Virtual(v) => v.quad.push_bytes(bytes),
            Transport::Loopback(l) => l.vehicle.on_bytes(now_s, bytes),
        }
    }

    /// Move the bytes received up to `now_s` [s] into `out`; an event if the
    /// pipe closed or erred since the last poll.
    pub fn poll(&mut self, now_s: f64, out: &mut Vec<u8>) -> Option<TransportEvent> {
        match self {
            Transport::Serial(s) => s.poll(out),
            Transport::Virtual(v) => {
                v.step_to(now_s, out);
                None
            }
            Transport::Loopback(l) => {
                l.step_to(now_s, out);
                None
            }
        }
    }

    /// Close the pipe (releases the serial port; the port is kept for the
    /// next Connect).
    pub fn close(&mut self) {
        if let Transport::Serial(s) = self {
            s.close();
        }
    }
}

/// The in-page vehicle.
pub struct Loopback {
    vehicle: Vehicle,
    /// The vehicle's clock [s] (stepped at its control period).
    now_s: f64,
}

/// The control period of the in-page vehicle [s] (the paper's 10 ms Task 2).
const CONTROL_PERIOD_S: f64 = 0.01;

/// Most control periods stepped per poll (a hidden tab catches up no
/// further than this, 1 s).
const MAX_STEPS_PER_POLL: u32 = 100;

impl Loopback {
    /// The test transport: the core vehicle on a level rig (no plant).
    pub fn test(now_s: f64) -> Option<Loopback> {
        let params = VehicleParams::default();
        let curve = ThrustCurve::example();
        let mut controller = default_controller_config(&params, &curve);
        controller.altitude_enabled = false;
        let config = StabilizerConfig {
            control_period_s: CONTROL_PERIOD_S,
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
        .ok()?;
        let vehicle = Vehicle::new(
            stabilizer,
            VehicleConfig {
                kind: VehicleKind::Virtual,
                firmware: FirmwareVersion::truncated(&format!(
                    "quadlab-web {} (test rig)",
                    quadlab_core::VERSION
                )),
            },
        )
        .ok()?;
        Some(Loopback { vehicle, now_s })
    }

    fn step_to(&mut self, now_s: f64, out: &mut Vec<u8>) {
        let level = SensorData {
            fresh: true,
            gyro_rad_s: Vector3::zeros(),
            accel_m_s2: Vector3::new(0.0, 0.0, 9.81),
            range_m: Some(0.5),
            truth: None,
        };
        let mut steps = 0;
        while self.now_s + CONTROL_PERIOD_S <= now_s && steps < MAX_STEPS_PER_POLL {
            self.now_s += CONTROL_PERIOD_S;
            let _ = self.vehicle.tick(self.now_s, &level);
            steps += 1;
        }
        if steps == MAX_STEPS_PER_POLL {
            self.now_s = now_s;
        }
        let outbox = self.vehicle.outbox_mut();
        out.extend_from_slice(outbox.pending());
        let n = outbox.pending().len();
        outbox.consume(n);
    }
}
