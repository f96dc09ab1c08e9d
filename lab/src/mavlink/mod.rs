//! The MAVLink bridge: a QuadLab vehicle seen by MAVLink ground stations
//! and scripts (QGroundControl, MAVProxy, pymavlink), translated at the
//! edge. The vehicle keeps speaking only the lab protocol; the bridge is a
//! lab-protocol ground station (core's [`Ground`] state machine, with its
//! handshake, retries and heartbeats) on one side and a MAVLink 2 system on
//! the other. Platform-free: bytes and datagrams in, bytes and datagrams
//! out, the clock passed in; `quadlab sitl --mavlink` and `quadlab bridge`
//! move them. `docs/mavlink.md` is the user's page.
//!
//! - [`wire`]: datagrams ↔ messages through the `mavlink` crate (common
//!   dialect), with every rejected byte counted;
//! - [`telemetry`]: telemetry → ATTITUDE, SCALED_IMU, SERVO_OUTPUT_RAW,
//!   DISTANCE_SENSOR, HEARTBEAT, SYS_STATUS, STATUSTEXT; frames and modes;
//! - [`params`]: the stable MAVLink parameter names and the refusals' words.
//!
//! **Link loss.** Ground stations send HEARTBEAT at 1 Hz, slower than the
//! lab link's 0.5 s timeout. The bridge opens the lab link at the first
//! ground-station HEARTBEAT and keeps it alive (the lab heartbeats) while
//! they keep arriving; when none came for the ground-station timeout
//! ([`BridgeConfig::gcs_timeout_s`], the `GCS_TIMEOUT` parameter, default
//! 3 s) it closes the lab link, so the vehicle's own failsafe disarms it.
//! Its telemetry keeps being translated, so the ground station, if it still
//! listens, sees the failsafe.

pub mod params;
pub mod telemetry;
pub mod wire;

use std::collections::VecDeque;

use mavlink::MavHeader;
use mavlink::dialects::common::AttitudeTargetTypemask;
use mavlink::dialects::common::{
    COMMAND_ACK_DATA, COMMAND_LONG_DATA, MavCmd, MavMessage, MavModeFlag, MavParamType, MavResult,
    MavSeverity, PARAM_VALUE_DATA,
};
use quadlab_core::flight::ground::{Ground, GroundConfig, GroundEvent, LinkState};
use quadlab_core::flight::protocol::{
    Command, ControlMode, FailsafeCode, FrameDecoder, ParamValues, Report, Telemetry, VehicleMode,
};

use params::MavParam;
pub use wire::WireStats;

/// Most MAVLink frames waiting to be sent; beyond, the oldest are dropped.
pub const MAX_QUEUED_FRAMES: usize = 4096;

/// HEARTBEAT and SYS_STATUS period \[s\] (1 Hz).
pub const HEARTBEAT_PERIOD_S: f64 = 1.0;

/// HEARTBEATs stop when the vehicle's last telemetry is older than this
/// \[s\], so that a ground station sees a vehicle that went away as lost.
pub const TELEMETRY_STALE_S: f64 = 1.0;

/// Bridge settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BridgeConfig {
    /// Our MAVLink system id (default 1).
    pub system_id: u8,
    /// Our component id (default 1, MAV_COMP_ID_AUTOPILOT1).
    pub component_id: u8,
    /// No ground-station HEARTBEAT for this long closes the lab link \[s\]
    /// (default 3 s; 1–60 s; the `GCS_TIMEOUT` parameter).
    pub gcs_timeout_s: f64,
}

impl Default for BridgeConfig {
    fn default() -> Self {
        BridgeConfig {
            system_id: 1,
            component_id: 1,
            gcs_timeout_s: params::DEFAULT_GCS_TIMEOUT_S,
        }
    }
}

/// Why a [`BridgeConfig`] was refused.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum BridgeConfigError {
    /// The timeout is outside 1–60 s or not finite.
    #[error("mavlink: the ground-station timeout must be in [1, 60] s, got {0}")]
    GcsTimeout(f64),
    /// System id 0 is the broadcast address.
    #[error("mavlink: the system id must be 1-255, got 0")]
    SystemId,
}

/// Bridge counters.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct BridgeStats {
    /// Telemetry frames translated.
    pub telemetry: u64,
    /// Ground-station HEARTBEATs received.
    pub gcs_heartbeats: u64,
    /// Times the ground station went silent for the timeout.
    pub gcs_losses: u64,
    /// MAVLink frames queued for the ground station.
    pub frames_out: u64,
    /// Frames dropped because nobody took them ([`MAX_QUEUED_FRAMES`]).
    pub frames_dropped: u64,
    /// Messages for another system, or of a kind the bridge does not handle.
    pub ignored_messages: u64,
}

/// What an answer from the vehicle completes.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Waiting {
    /// PARAM_REQUEST_LIST: every PARAM_VALUE.
    ParamList,
    /// PARAM_REQUEST_READ (or the read-back after a PARAM_SET): one.
    ParamRead(u16),
    /// PARAM_SET: then read back.
    ParamSet { index: u16, value: f32 },
    /// A COMMAND_LONG (or SET_MODE): COMMAND_ACK.
    Command(MavCmd),
    /// SET_ATTITUDE_TARGET's roll.
    Reference(f32),
}

/// The bridge.
#[derive(Clone, Debug)]
pub struct Bridge {
    config: BridgeConfig,
    ground: Ground,
    monitor: FrameDecoder,
    telemetry: Option<Telemetry>,
    telemetry_at_s: f64,
    gcs_heartbeat_s: f64,
    gcs_alive: bool,
    gcs: MavHeader,
    next_heartbeat_s: f64,
    waiting: Vec<(u16, Waiting)>,
    last_reference: Option<f32>,
    out: VecDeque<Vec<u8>>,
    sequence: u8,
    text_id: u16,
    wire: WireStats,
    stats: BridgeStats,
}

fn for_us(config: &BridgeConfig, target_system: u8, target_component: u8) -> bool {
    (target_system == 0 || target_system == config.system_id)
        && (target_component == 0 || target_component == config.component_id)
}

impl Bridge {
    /// A bridge with no ground station yet and the lab link closed.
    pub fn new(config: BridgeConfig) -> Result<Bridge, BridgeConfigError> {
        let (lo, hi) = params::GCS_TIMEOUT_RANGE_S;
        if !(f64::from(lo)..=f64::from(hi)).contains(&config.gcs_timeout_s) {
            return Err(BridgeConfigError::GcsTimeout(config.gcs_timeout_s));
        }
        if config.system_id == 0 {
            return Err(BridgeConfigError::SystemId);
        }
        Ok(Bridge {
            config,
            ground: Ground::new(GroundConfig::default()),
            monitor: FrameDecoder::new(),
            telemetry: None,
            telemetry_at_s: f64::NEG_INFINITY,
            gcs_heartbeat_s: f64::NEG_INFINITY,
            gcs_alive: false,
            gcs: MavHeader::default(),
            next_heartbeat_s: 0.0,
            waiting: Vec::new(),
            last_reference: None,
            out: VecDeque::new(),
            sequence: 0,
            text_id: 0,
            wire: WireStats::default(),
            stats: BridgeStats::default(),
        })
    }

    /// The settings in effect (`gcs_timeout_s` follows `GCS_TIMEOUT`).
    pub fn config(&self) -> &BridgeConfig {
        &self.config
    }

    /// MAVLink-side counters (datagrams, rejected bytes).
    pub fn wire_stats(&self) -> &WireStats {
        &self.wire
    }

    /// Bridge counters.
    pub fn stats(&self) -> &BridgeStats {
        &self.stats
    }

    /// Whether a ground-station HEARTBEAT came within the timeout.
    pub fn gcs_alive(&self) -> bool {
        self.gcs_alive
    }

    /// The lab link's state.
    pub fn lab_link(&self) -> LinkState {
        self.ground.state()
    }

    /// The lab-link ground side (its counters).
    pub fn ground(&self) -> &Ground {
        &self.ground
    }

    /// The last telemetry from the vehicle.
    pub fn telemetry(&self) -> Option<&Telemetry> {
        self.telemetry.as_ref()
    }

    /// Appends the bytes for the vehicle to `out` (and forgets them).
    pub fn drain_lab_output(&mut self, out: &mut Vec<u8>) {
        let outbox = self.ground.outbox_mut();
        out.extend_from_slice(outbox.pending());
        outbox.clear();
    }

    /// The next MAVLink frame for the ground station (one a datagram).
    pub fn pop_frame(&mut self) -> Option<Vec<u8>> {
        self.out.pop_front()
    }

    /// Bytes from the vehicle at `now_s` \[s\].
    pub fn on_lab_bytes(&mut self, now_s: f64, bytes: &[u8]) {
        for &b in bytes {
            // Bad frames are counted by the decoder.
            if let Some(Ok(report)) = self.monitor.push_byte::<Report>(b) {
                self.on_report(now_s, &report);
            }
        }
        let mut events = Vec::new();
        self.ground.on_bytes(now_s, bytes, |e| events.push(e));
        for e in events {
            self.on_event(now_s, e);
        }
    }

    /// One datagram from the ground station at `now_s` \[s\]: garbage,
    /// truncated frames and bad CRCs are ignored and counted.
    pub fn on_datagram(&mut self, now_s: f64, datagram: &[u8]) {
        let mut messages = Vec::new();
        wire::decode_datagram(datagram, &mut self.wire, |h, m| messages.push((h, m)));
        for (header, message) in messages {
            self.on_message(now_s, header, message);
        }
    }

    /// Time passes to `now_s` \[s\]: the lab link's heartbeats and retries,
    /// the ground-station timeout, HEARTBEAT and SYS_STATUS at 1 Hz.
    pub fn tick(&mut self, now_s: f64) {
        if self.gcs_alive && now_s - self.gcs_heartbeat_s > self.config.gcs_timeout_s {
            self.gcs_alive = false;
            self.stats.gcs_losses += 1;
            self.ground.disconnect();
            self.fail_waiting();
            let text = format!(
                "no GCS HEARTBEAT for {:.1} s: lab link closed",
                self.config.gcs_timeout_s
            );
            self.text(MavSeverity::MAV_SEVERITY_WARNING, &text);
        }
        let mut events = Vec::new();
        self.ground.tick(now_s, |e| events.push(e));
        for e in events {
            self.on_event(now_s, e);
        }
        if now_s >= self.next_heartbeat_s {
            self.next_heartbeat_s = (self.next_heartbeat_s + HEARTBEAT_PERIOD_S).max(now_s);
            if now_s - self.telemetry_at_s <= TELEMETRY_STALE_S {
                let t = self.telemetry;
                self.send(MavMessage::HEARTBEAT(telemetry::heartbeat(t.as_ref())));
                if let Some(t) = t {
                    let health = telemetry::LinkHealth {
                        telemetry_loss: self.ground.stats().telemetry_loss(),
                        lab_link_errors: self.monitor.stats().errors(),
                        mavlink_rejected: self.wire.rejected_datagrams,
                    };
                    self.send(MavMessage::SYS_STATUS(telemetry::sys_status(&t, &health)));
                }
            }
        }
    }

    fn send(&mut self, message: MavMessage) {
        let header = MavHeader {
            system_id: u32::from(self.config.system_id),
            component_id: self.config.component_id,
            sequence: self.sequence,
        };
        let Some(frame) = wire::encode(header, &message, &mut self.wire) else {
            return;
        };
        self.sequence = self.sequence.wrapping_add(1);
        if self.out.len() >= MAX_QUEUED_FRAMES {
            self.out.pop_front();
            self.stats.frames_dropped += 1;
        }
        self.out.push_back(frame);
        self.stats.frames_out += 1;
    }

    fn text(&mut self, severity: MavSeverity, text: &str) {
        self.text_id = self.text_id.checked_add(1).unwrap_or(1);
        for chunk in telemetry::statustexts(severity, text, self.text_id) {
            self.send(MavMessage::STATUSTEXT(chunk));
        }
    }

    fn on_report(&mut self, now_s: f64, report: &Report) {
        match *report {
            Report::Telemetry(t) => {
                self.stats.telemetry += 1;
                let was = self.telemetry.map(|p| p.mode);
                if t.mode == VehicleMode::Failsafe && was.is_some_and(|m| m != t.mode) {
                    let why = match t.failsafe {
                        FailsafeCode::LinkLost => "link lost",
                        FailsafeCode::SensorTimeout => "sensor timeout",
                        FailsafeCode::None => "unknown",
                    };
                    let text = format!("failsafe ({why}): disarmed, motors at minimum");
                    self.text(MavSeverity::MAV_SEVERITY_CRITICAL, &text);
                }
                if self.telemetry.is_none() {
                    // The first HEARTBEAT at once.
                    self.next_heartbeat_s = now_s;
                }
                self.telemetry = Some(t);
                self.telemetry_at_s = now_s;
                self.send(MavMessage::ATTITUDE(telemetry::attitude(&t)));
                self.send(MavMessage::SCALED_IMU(telemetry::scaled_imu(&t)));
                self.send(MavMessage::SERVO_OUTPUT_RAW(telemetry::servo_output_raw(
                    &t,
                )));
                self.send(MavMessage::DISTANCE_SENSOR(telemetry::distance_sensor(&t)));
            }
            Report::Text { level, text } => {
                self.text(telemetry::severity(level), text.as_str());
            }
            _ => {}
        }
    }

    fn take_waiting(&mut self, seq: u16) -> Option<Waiting> {
        let at = self.waiting.iter().position(|(s, _)| *s == seq)?;
        Some(self.waiting.swap_remove(at).1)
    }

    /// Gives up everything waiting for the vehicle (a waiting command gets
    /// a FAILED COMMAND_ACK).
    fn fail_waiting(&mut self) {
        for (_, w) in std::mem::take(&mut self.waiting) {
            if let Waiting::Command(cmd) = w {
                self.command_ack(cmd, MavResult::MAV_RESULT_FAILED, 0);
            }
        }
        self.last_reference = None;
    }

    fn on_event(&mut self, now_s: f64, event: GroundEvent) {
        match event {
            GroundEvent::Connected(info) => {
                let text = format!("lab link up: {}", info.firmware.as_str());
                self.text(MavSeverity::MAV_SEVERITY_INFO, &text);
            }
            GroundEvent::Incompatible(info) => {
                let text = format!(
                    "vehicle speaks lab protocol {}: update it",
                    info.protocol_version
                );
                self.text(MavSeverity::MAV_SEVERITY_ERROR, &text);
            }
            GroundEvent::Lost => {
                self.fail_waiting();
                self.text(
                    MavSeverity::MAV_SEVERITY_WARNING,
                    "lab link lost: reconnecting",
                );
            }
            GroundEvent::Acked { seq } => match self.take_waiting(seq) {
                Some(Waiting::ParamSet { index, .. }) => self.read_param(now_s, index),
                Some(Waiting::Command(cmd)) => {
                    self.command_ack(cmd, MavResult::MAV_RESULT_ACCEPTED, 0);
                }
                Some(Waiting::Reference(roll)) => self.last_reference = Some(roll),
                _ => {}
            },
            GroundEvent::Nacked { seq, reason } => {
                let (id, why) = params::explain(reason);
                match self.take_waiting(seq) {
                    Some(Waiting::ParamSet { index, value }) => {
                        let name = params::by_index(index).map_or("?", params::name);
                        let text = format!("{name}={value} refused: {why}");
                        self.text(MavSeverity::MAV_SEVERITY_WARNING, &text);
                        // The value in effect, unchanged, as the answer.
                        self.read_param(now_s, index);
                    }
                    Some(Waiting::Command(cmd)) => {
                        self.command_ack(cmd, MavResult::MAV_RESULT_DENIED, id);
                        let text = format!("{} refused: {why}", command_name(cmd));
                        self.text(MavSeverity::MAV_SEVERITY_WARNING, &text);
                    }
                    Some(Waiting::Reference(_)) => {
                        self.last_reference = None;
                        let text = format!("attitude target refused: {why}");
                        self.text(MavSeverity::MAV_SEVERITY_WARNING, &text);
                    }
                    Some(_) => {
                        let text = format!("vehicle refused: {why}");
                        self.text(MavSeverity::MAV_SEVERITY_WARNING, &text);
                    }
                    None => {}
                }
            }
            GroundEvent::GaveUp { seq } => match self.take_waiting(seq) {
                Some(Waiting::Command(cmd)) => {
                    self.command_ack(cmd, MavResult::MAV_RESULT_FAILED, 0);
                }
                Some(_) => {
                    self.last_reference = None;
                    self.text(
                        MavSeverity::MAV_SEVERITY_WARNING,
                        "no answer from the vehicle",
                    );
                }
                None => {}
            },
            GroundEvent::Params { seq, values } => match self.take_waiting(seq) {
                Some(Waiting::ParamList) => {
                    for index in 0..params::N_MAV_PARAMS {
                        self.param_value(index, &values);
                    }
                }
                Some(Waiting::ParamRead(index)) => self.param_value(index, &values),
                _ => {}
            },
            GroundEvent::Telemetry(_) | GroundEvent::Text(_) => {}
        }
    }

    /// Sends `command` on the lab link, remembering what its answer
    /// completes; `Err` says why it could not go.
    fn send_lab(
        &mut self,
        now_s: f64,
        command: Command,
        waiting: Waiting,
    ) -> Result<(), LabSendError> {
        if !self.gcs_alive {
            return Err(LabSendError::NoGroundStation);
        }
        if self.ground.state() != LinkState::Connected {
            return Err(LabSendError::LinkDown);
        }
        let seq = self.ground.send(now_s, command)?;
        self.waiting.push((seq, waiting));
        Ok(())
    }

    fn read_param(&mut self, now_s: f64, index: u16) {
        let get = Command::GetParams { seq: 0 };
        if let Err(why) = self.send_lab(now_s, get, Waiting::ParamRead(index)) {
            self.text(MavSeverity::MAV_SEVERITY_WARNING, &format!("PARAM: {why}"));
        }
    }

    fn param_value(&mut self, index: u16, values: &ParamValues) {
        let Some(param) = params::by_index(index) else {
            return;
        };
        let value = match param {
            MavParam::Vehicle(id) => values.get(id),
            MavParam::GcsTimeout => self.config.gcs_timeout_s as f32,
        };
        self.send(MavMessage::PARAM_VALUE(PARAM_VALUE_DATA {
            param_value: value,
            param_count: params::N_MAV_PARAMS,
            param_index: index,
            param_id: params::name(param).into(),
            param_type: MavParamType::MAV_PARAM_TYPE_REAL32,
        }));
    }

    fn local_param_value(&mut self) {
        // GCS_TIMEOUT needs no vehicle values.
        self.param_value(params::GCS_TIMEOUT_INDEX, &ParamValues::default());
    }

    fn command_ack(&mut self, command: MavCmd, result: MavResult, result_param2: i32) {
        self.send(MavMessage::COMMAND_ACK(COMMAND_ACK_DATA {
            command,
            result,
            progress: 0,
            result_param2,
            target_system: u8::try_from(self.gcs.system_id).unwrap_or(0),
            target_component: self.gcs.component_id,
        }));
    }

    fn on_message(&mut self, now_s: f64, header: MavHeader, message: MavMessage) {
        if header.system_id == u32::from(self.config.system_id) {
            // Our own frames, looped back.
            self.stats.ignored_messages += 1;
            return;
        }
        self.gcs = header;
        let config = self.config;
        match message {
            MavMessage::HEARTBEAT(_) => {
                self.stats.gcs_heartbeats += 1;
                self.gcs_heartbeat_s = now_s;
                if !self.gcs_alive {
                    self.gcs_alive = true;
                    if matches!(self.ground.state(), LinkState::Disconnected) {
                        self.ground.connect(now_s);
                    }
                    self.text(
                        MavSeverity::MAV_SEVERITY_INFO,
                        "GCS HEARTBEAT: opening the lab link",
                    );
                }
            }
            MavMessage::PARAM_REQUEST_LIST(m)
                if for_us(&config, m.target_system, m.target_component) =>
            {
                let get = Command::GetParams { seq: 0 };
                if let Err(why) = self.send_lab(now_s, get, Waiting::ParamList) {
                    self.text(MavSeverity::MAV_SEVERITY_WARNING, &format!("PARAM: {why}"));
                }
            }
            MavMessage::PARAM_REQUEST_READ(m)
                if for_us(&config, m.target_system, m.target_component) =>
            {
                let name = m.param_id.to_str().unwrap_or("");
                let found = if m.param_index >= 0 {
                    u16::try_from(m.param_index)
                        .ok()
                        .and_then(|i| params::by_index(i).map(|p| (i, p)))
                } else {
                    params::by_name(name)
                };
                match found {
                    Some((_, MavParam::GcsTimeout)) => self.local_param_value(),
                    Some((index, MavParam::Vehicle(_))) => self.read_param(now_s, index),
                    None => {
                        let text = format!("no parameter {name:?} (index {})", m.param_index);
                        self.text(MavSeverity::MAV_SEVERITY_WARNING, &text);
                    }
                }
            }
            MavMessage::PARAM_SET(m) if for_us(&config, m.target_system, m.target_component) => {
                let name = m.param_id.to_str().unwrap_or("");
                let value = m.param_value;
                match params::by_name(name) {
                    Some((_, MavParam::GcsTimeout)) => {
                        let (lo, hi) = params::GCS_TIMEOUT_RANGE_S;
                        if (lo..=hi).contains(&value) {
                            self.config.gcs_timeout_s = f64::from(value);
                        } else {
                            let text = format!("{name}={value} refused: must be in [{lo}, {hi}] s");
                            self.text(MavSeverity::MAV_SEVERITY_WARNING, &text);
                        }
                        self.local_param_value();
                    }
                    Some((index, MavParam::Vehicle(id))) => {
                        let set = Command::SetParam {
                            seq: 0,
                            id: id.index(),
                            value,
                        };
                        if let Err(why) =
                            self.send_lab(now_s, set, Waiting::ParamSet { index, value })
                        {
                            self.text(
                                MavSeverity::MAV_SEVERITY_WARNING,
                                &format!("PARAM_SET: {why}"),
                            );
                        }
                    }
                    None => {
                        let text = format!("PARAM_SET: no parameter {name:?}");
                        self.text(MavSeverity::MAV_SEVERITY_WARNING, &text);
                    }
                }
            }
            MavMessage::COMMAND_LONG(m) if for_us(&config, m.target_system, m.target_component) => {
                self.on_command(now_s, &m);
            }
            // Superseded by DO_SET_MODE, but MAVProxy's `mode` still sends it.
            #[allow(deprecated)]
            MavMessage::SET_MODE(m) if m.target_system == config.system_id => {
                self.set_mode(
                    now_s,
                    m.base_mode
                        .contains(MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED),
                    f64::from(m.custom_mode),
                );
            }
            MavMessage::SET_ATTITUDE_TARGET(m)
                if for_us(&config, m.target_system, m.target_component) =>
            {
                if m.type_mask
                    .contains(AttitudeTargetTypemask::ATTITUDE_TARGET_TYPEMASK_ATTITUDE_IGNORE)
                {
                    return;
                }
                let Some(roll) = telemetry::roll_from_quaternion(m.q) else {
                    self.text(
                        MavSeverity::MAV_SEVERITY_WARNING,
                        "attitude target: not a rotation",
                    );
                    return;
                };
                let waiting_same = self
                    .waiting
                    .iter()
                    .any(|(_, w)| *w == Waiting::Reference(roll));
                if self.last_reference == Some(roll) || waiting_same {
                    return;
                }
                let set = Command::SetReference {
                    seq: 0,
                    roll_rad: roll,
                };
                if let Err(why) = self.send_lab(now_s, set, Waiting::Reference(roll)) {
                    self.text(
                        MavSeverity::MAV_SEVERITY_WARNING,
                        &format!("attitude target: {why}"),
                    );
                }
            }
            _ => self.stats.ignored_messages += 1,
        }
    }

    fn on_command(&mut self, now_s: f64, m: &COMMAND_LONG_DATA) {
        match m.command {
            MavCmd::MAV_CMD_COMPONENT_ARM_DISARM => {
                let command = if m.param1 == 1.0 {
                    Command::Arm { seq: 0 }
                } else if m.param1 == 0.0 {
                    Command::Disarm { seq: 0 }
                } else {
                    self.command_ack(m.command, MavResult::MAV_RESULT_DENIED, 0);
                    self.text(
                        MavSeverity::MAV_SEVERITY_WARNING,
                        "ARM_DISARM: param1 must be 0 or 1",
                    );
                    return;
                };
                self.lab_command(now_s, m.command, command);
            }
            MavCmd::MAV_CMD_DO_SET_MODE => {
                // param1 is the base mode: MAV_MODE_FLAG_CUSTOM_MODE_ENABLED (1) set.
                let custom = m.param1.is_finite() && (m.param1 as u32) & 1 == 1;
                self.set_mode(now_s, custom, f64::from(m.param2));
            }
            other => self.command_ack(other, MavResult::MAV_RESULT_UNSUPPORTED, 0),
        }
    }

    fn set_mode(&mut self, now_s: f64, custom_enabled: bool, custom_mode: f64) {
        let cmd = MavCmd::MAV_CMD_DO_SET_MODE;
        let mode = (custom_mode.fract() == 0.0 && (0.0..=3.0).contains(&custom_mode))
            .then(|| telemetry::control_mode(custom_mode as u32))
            .flatten();
        let mode: Option<ControlMode> = match (custom_enabled, mode) {
            (true, Some(mode)) => Some(mode),
            (false, _) => {
                self.command_ack(cmd, MavResult::MAV_RESULT_DENIED, 0);
                self.text(
                    MavSeverity::MAV_SEVERITY_WARNING,
                    "SET_MODE: needs MAV_MODE_FLAG_CUSTOM_MODE_ENABLED",
                );
                None
            }
            (true, None) => {
                self.command_ack(cmd, MavResult::MAV_RESULT_DENIED, 0);
                self.text(
                    MavSeverity::MAV_SEVERITY_WARNING,
                    "SET_MODE: custom_mode must be 1, 2 or 3",
                );
                None
            }
        };
        if let Some(mode) = mode {
            self.lab_command(now_s, cmd, Command::SetMode { seq: 0, mode });
        }
    }

    fn lab_command(&mut self, now_s: f64, cmd: MavCmd, command: Command) {
        if let Err(why) = self.send_lab(now_s, command, Waiting::Command(cmd)) {
            self.command_ack(cmd, MavResult::MAV_RESULT_TEMPORARILY_REJECTED, 0);
            let text = format!("{}: {why}", command_name(cmd));
            self.text(MavSeverity::MAV_SEVERITY_WARNING, &text);
        }
    }
}

fn command_name(cmd: MavCmd) -> &'static str {
    match cmd {
        MavCmd::MAV_CMD_COMPONENT_ARM_DISARM => "ARM_DISARM",
        MavCmd::MAV_CMD_DO_SET_MODE => "SET_MODE",
        _ => "command",
    }
}

#[cfg(test)]
mod tests;

/// Why the bridge could not send a command on the lab link.
#[derive(Debug, thiserror::Error)]
enum LabSendError {
    /// No ground station has sent a HEARTBEAT (or it timed out).
    #[error("send HEARTBEAT first (no ground station)")]
    NoGroundStation,
    /// The lab link has not finished its handshake.
    #[error("the lab link is not up yet")]
    LinkDown,
    /// The ground side refused the command.
    #[error("{0}")]
    Ground(#[from] quadlab_core::flight::ground::SendError),
}
