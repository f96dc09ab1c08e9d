//! The ground side of the link, as a pure state machine with the clock
//! passed in: what the Device page (or any client) runs over its transport.
//!
//! **States**: [`LinkState::Disconnected`] → [`Ground::connect`] →
//! [`LinkState::Handshaking`] (a [`Command::Hello`] every
//! [`GroundConfig::handshake_retry_s`]) → a [`Report::Version`] of the same
//! protocol version → [`LinkState::Connected`]; no valid report for
//! [`GroundConfig::link_timeout_s`] → [`LinkState::Lost`], which handshakes
//! again by itself; a Version of another protocol version →
//! [`LinkState::Incompatible`] (nothing more is sent). A
//! [`NackReason::HandshakeRequired`] (the vehicle restarted) → handshaking.
//!
//! **Heartbeats** (paper §III.B): while connected, a [`Command::Heartbeat`]
//! after every [`GroundConfig::heartbeat_every_n_telemetry`] (5) telemetry
//! frames received, and at least every
//! [`GroundConfig::max_heartbeat_interval_s`] (100 ms); the vehicle echoes
//! each, which gives the round-trip latency.
//!
//! **Commands** sent with [`Ground::send`] wait for their Ack, Nack or
//! answer; after [`GroundConfig::ack_timeout_s`] they are sent again with
//! the same sequence number (the vehicle answers a repeat without applying
//! it twice), at most [`GroundConfig::max_attempts`] times in all, then
//! reported as [`GroundEvent::GaveUp`].

use super::protocol::messages::FirmwareVersion;
use super::protocol::{
    Command, DecoderStats, FrameDecoder, NackReason, Outbox, PROTOCOL_VERSION, ParamValues, Report,
    Telemetry, VehicleKind,
};

/// Capacity of the ground's outbox \[bytes\].
pub const GROUND_OUTBOX_LEN: usize = 2048;

/// Most commands waiting for an answer at once.
pub const MAX_PENDING: usize = 8;

/// Heartbeats remembered for the latency measurement.
const N_HEARTBEATS_TRACKED: usize = 8;

/// Ground settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GroundConfig {
    /// A heartbeat after this many telemetry frames received (default 5, the paper's).
    pub heartbeat_every_n_telemetry: u32,
    /// Longest time between heartbeats \[s\] (default 0.1 s).
    pub max_heartbeat_interval_s: f64,
    /// No valid report for this long means the link is lost \[s\] (default 0.5 s).
    pub link_timeout_s: f64,
    /// Time between Hello attempts while handshaking \[s\] (default 0.25 s).
    pub handshake_retry_s: f64,
    /// Time to wait for an answer before sending a command again \[s\] (default 0.2 s).
    pub ack_timeout_s: f64,
    /// Sends of one command in all, the first included (default 3).
    pub max_attempts: u8,
}

impl Default for GroundConfig {
    fn default() -> Self {
        GroundConfig {
            heartbeat_every_n_telemetry: 5,
            max_heartbeat_interval_s: 0.1,
            link_timeout_s: 0.5,
            handshake_retry_s: 0.25,
            ack_timeout_s: 0.2,
            max_attempts: 3,
        }
    }
}

/// The link's state.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LinkState {
    /// Not connected.
    Disconnected,
    /// Hello sent, waiting for the vehicle's Version.
    Handshaking,
    /// Handshake done, reports arriving.
    Connected,
    /// No valid report within the link timeout; handshaking again.
    Lost,
    /// The vehicle speaks another protocol version.
    Incompatible {
        /// The vehicle's version (above ours: update the ground; below:
        /// update the vehicle).
        vehicle_version: u16,
    },
}

/// What the vehicle said in the handshake.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VehicleInfo {
    /// Its protocol version.
    pub protocol_version: u16,
    /// Its firmware or build version.
    pub firmware: FirmwareVersion,
    /// Board or virtual.
    pub kind: VehicleKind,
    /// Its parameter schema version.
    pub param_schema: u16,
    /// Its number of parameters.
    pub n_params: u8,
}

/// Something the application should know about.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum GroundEvent {
    /// The handshake succeeded.
    Connected(VehicleInfo),
    /// The vehicle speaks another protocol version.
    Incompatible(VehicleInfo),
    /// The link was lost (pending commands are given up).
    Lost,
    /// A telemetry frame.
    Telemetry(Telemetry),
    /// Command `seq` was applied.
    Acked {
        /// Its sequence number.
        seq: u16,
    },
    /// Command `seq` was refused and not applied.
    Nacked {
        /// Its sequence number.
        seq: u16,
        /// Why.
        reason: NackReason,
    },
    /// Command `seq` got no answer after every attempt.
    GaveUp {
        /// Its sequence number.
        seq: u16,
    },
    /// The vehicle's parameters (answer to `seq`).
    Params {
        /// The command answered.
        seq: u16,
        /// The values in effect on the vehicle.
        values: ParamValues,
    },
    /// A log line from the vehicle (show it as text, never as markup).
    Text(Report),
}

/// Why [`Ground::send`] refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum SendError {
    /// Not connected.
    #[error("link: not connected")]
    NotConnected,
    /// [`MAX_PENDING`] commands are already waiting for an answer.
    #[error("link: too many commands waiting for an answer")]
    TooManyPending,
    /// Hello and Heartbeat are the link's own.
    #[error("link: Hello and Heartbeat are sent by the link itself")]
    Reserved,
    /// The outbox is full.
    #[error("link: outbox full")]
    OutboxFull,
}

/// Link-quality counters.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LinkStats {
    /// Reports received (valid frames).
    pub reports: u64,
    /// Telemetry frames received.
    pub telemetry: u64,
    /// Telemetry frames missing from the sequence (sum of the gaps).
    pub sequence_gaps: u64,
    /// Heartbeats sent.
    pub heartbeats_sent: u64,
    /// Heartbeat echoes received.
    pub heartbeats_echoed: u64,
    /// Commands sent again after a timeout.
    pub retries: u64,
    /// Commands given up.
    pub gave_up: u64,
    /// Nacks received.
    pub nacks: u64,
    /// Times the link was lost.
    pub losses: u64,
    /// Last heartbeat round trip \[s\].
    pub last_latency_s: Option<f64>,
    /// Largest heartbeat round trip \[s\].
    pub max_latency_s: f64,
}

impl LinkStats {
    /// Fraction of telemetry frames lost, 0–1 (0 before any arrived).
    pub fn telemetry_loss(&self) -> f64 {
        let expected = self.telemetry + self.sequence_gaps;
        if expected == 0 {
            0.0
        } else {
            self.sequence_gaps as f64 / expected as f64
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
struct Pending {
    command: Command,
    sent_s: f64,
    attempts: u8,
}

/// The ground station's link.
#[derive(Clone, Debug)]
pub struct Ground {
    config: GroundConfig,
    state: LinkState,
    decoder: FrameDecoder,
    outbox: Outbox<GROUND_OUTBOX_LEN>,
    next_seq: u16,
    next_heartbeat_seq: u16,
    pending: [Option<Pending>; MAX_PENDING],
    last_hello_s: Option<f64>,
    last_report_s: f64,
    last_heartbeat_s: f64,
    telemetry_since_heartbeat: u32,
    last_telemetry_seq: Option<u32>,
    heartbeats: [Option<(u16, f64)>; N_HEARTBEATS_TRACKED],
    stats: LinkStats,
    vehicle: Option<VehicleInfo>,
}

impl Ground {
    /// A disconnected ground side.
    pub fn new(config: GroundConfig) -> Ground {
        Ground {
            config,
            state: LinkState::Disconnected,
            decoder: FrameDecoder::new(),
            outbox: Outbox::new(),
            next_seq: 0,
            next_heartbeat_seq: 0,
            pending: [None; MAX_PENDING],
            last_hello_s: None,
            last_report_s: 0.0,
            last_heartbeat_s: 0.0,
            telemetry_since_heartbeat: 0,
            last_telemetry_seq: None,
            heartbeats: [None; N_HEARTBEATS_TRACKED],
            stats: LinkStats::default(),
            vehicle: None,
        }
    }

    /// The state.
    pub fn state(&self) -> LinkState {
        self.state
    }

    /// The settings.
    pub fn config(&self) -> &GroundConfig {
        &self.config
    }

    /// Link-quality counters.
    pub fn stats(&self) -> &LinkStats {
        &self.stats
    }

    /// The decoder's counters (CRC, framing, oversized, malformed frames).
    pub fn decoder_stats(&self) -> &DecoderStats {
        self.decoder.stats()
    }

    /// What the vehicle said in the last handshake.
    pub fn vehicle(&self) -> Option<&VehicleInfo> {
        self.vehicle.as_ref()
    }

    /// Commands waiting for an answer.
    pub fn n_pending(&self) -> usize {
        self.pending.iter().flatten().count()
    }

    /// The outgoing bytes for the transport.
    pub fn outbox_mut(&mut self) -> &mut Outbox<GROUND_OUTBOX_LEN> {
        &mut self.outbox
    }

    /// Starts the handshake at `now_s` \[s\].
    pub fn connect(&mut self, now_s: f64) {
        self.decoder.reset();
        self.pending = [None; MAX_PENDING];
        self.state = LinkState::Handshaking;
        self.last_report_s = now_s;
        self.last_hello_s = None;
        self.send_hello(now_s);
    }

    /// Closes the link: nothing more is sent, pending commands are dropped.
    pub fn disconnect(&mut self) {
        self.state = LinkState::Disconnected;
        self.pending = [None; MAX_PENDING];
        self.outbox.clear();
        self.decoder.reset();
    }

    fn take_seq(&mut self) -> u16 {
        let seq = self.next_seq;
        self.next_seq = self.next_seq.wrapping_add(1);
        seq
    }

    fn send_hello(&mut self, now_s: f64) {
        let seq = self.take_seq();
        self.outbox.push(&Command::Hello {
            seq,
            protocol_version: PROTOCOL_VERSION,
        });
        self.last_hello_s = Some(now_s);
    }

    fn send_heartbeat(&mut self, now_s: f64) {
        let seq = self.next_heartbeat_seq;
        self.next_heartbeat_seq = seq.wrapping_add(1);
        if self.outbox.push(&Command::Heartbeat { seq }) {
            self.stats.heartbeats_sent += 1;
        }
        let slot = usize::from(seq) % N_HEARTBEATS_TRACKED;
        if let Some(s) = self.heartbeats.get_mut(slot) {
            *s = Some((seq, now_s));
        }
        self.last_heartbeat_s = now_s;
        self.telemetry_since_heartbeat = 0;
    }

    /// Sends `command` at `now_s` \[s\] with the next sequence number (its own
    /// is replaced), and waits for its answer; returns the sequence number.
    pub fn send(&mut self, now_s: f64, command: Command) -> Result<u16, SendError> {
        if matches!(command, Command::Hello { .. } | Command::Heartbeat { .. }) {
            return Err(SendError::Reserved);
        }
        if self.state != LinkState::Connected {
            return Err(SendError::NotConnected);
        }
        let slot = self
            .pending
            .iter_mut()
            .find(|p| p.is_none())
            .ok_or(SendError::TooManyPending)?;
        let seq = self.next_seq;
        let command = command.with_seq(seq);
        if !self.outbox.push(&command) {
            return Err(SendError::OutboxFull);
        }
        self.next_seq = seq.wrapping_add(1);
        *slot = Some(Pending {
            command,
            sent_s: now_s,
            attempts: 1,
        });
        Ok(seq)
    }

    fn answered(&mut self, seq: u16) -> bool {
        for slot in self.pending.iter_mut() {
            if slot.is_some_and(|p| p.command.seq() == seq) {
                *slot = None;
                return true;
            }
        }
        false
    }

    /// Decodes `bytes` received at `now_s` \[s\]; calls `on_event` for what
    /// the application should see.
    pub fn on_bytes(&mut self, now_s: f64, bytes: &[u8], mut on_event: impl FnMut(GroundEvent)) {
        if matches!(
            self.state,
            LinkState::Disconnected | LinkState::Incompatible { .. }
        ) {
            return;
        }
        for &b in bytes {
            // Errors are counted by the decoder.
            if let Some(Ok(report)) = self.decoder.push_byte::<Report>(b) {
                self.on_report(now_s, &report, &mut on_event);
            }
        }
    }

    fn on_report(&mut self, now_s: f64, report: &Report, on_event: &mut impl FnMut(GroundEvent)) {
        self.stats.reports += 1;
        self.last_report_s = now_s;
        match *report {
            Report::Version {
                protocol_version,
                firmware,
                kind,
                param_schema,
                n_params,
                ..
            } => {
                if !matches!(self.state, LinkState::Handshaking | LinkState::Lost) {
                    return;
                }
                let info = VehicleInfo {
                    protocol_version,
                    firmware,
                    kind,
                    param_schema,
                    n_params,
                };
                self.vehicle = Some(info);
                if protocol_version == PROTOCOL_VERSION {
                    self.state = LinkState::Connected;
                    self.last_telemetry_seq = None;
                    self.telemetry_since_heartbeat = 0;
                    // The first heartbeat at once: the vehicle needs one to arm.
                    self.send_heartbeat(now_s);
                    on_event(GroundEvent::Connected(info));
                } else {
                    self.state = LinkState::Incompatible {
                        vehicle_version: protocol_version,
                    };
                    self.outbox.clear();
                    on_event(GroundEvent::Incompatible(info));
                }
            }
            _ if self.state != LinkState::Connected => {}
            Report::Heartbeat { seq } => {
                self.stats.heartbeats_echoed += 1;
                let slot = usize::from(seq) % N_HEARTBEATS_TRACKED;
                if let Some(Some((sent_seq, sent_s))) = self.heartbeats.get(slot).copied()
                    && sent_seq == seq
                {
                    let rtt = (now_s - sent_s).max(0.0);
                    self.stats.last_latency_s = Some(rtt);
                    self.stats.max_latency_s = self.stats.max_latency_s.max(rtt);
                }
            }
            Report::Telemetry(t) => {
                self.stats.telemetry += 1;
                if let Some(last) = self.last_telemetry_seq
                    && t.seq > last
                {
                    self.stats.sequence_gaps += u64::from(t.seq - last - 1);
                }
                // A lower seq is a vehicle restart: start counting afresh.
                self.last_telemetry_seq = Some(t.seq);
                self.telemetry_since_heartbeat += 1;
                if self.telemetry_since_heartbeat >= self.config.heartbeat_every_n_telemetry {
                    self.send_heartbeat(now_s);
                }
                on_event(GroundEvent::Telemetry(t));
            }
            Report::Ack { seq } => {
                if self.answered(seq) {
                    on_event(GroundEvent::Acked { seq });
                }
            }
            Report::Nack { seq, reason } => {
                self.stats.nacks += 1;
                if self.answered(seq) {
                    on_event(GroundEvent::Nacked { seq, reason });
                }
                if reason == NackReason::HandshakeRequired {
                    // The vehicle restarted under us: handshake again, and
                    // send nothing stale to the new session.
                    self.state = LinkState::Handshaking;
                    self.give_up_all(on_event);
                    self.send_hello(now_s);
                }
            }
            Report::Params { seq, values } => {
                self.answered(seq);
                on_event(GroundEvent::Params { seq, values });
            }
            Report::Text { .. } => on_event(GroundEvent::Text(*report)),
        }
    }

    /// Time passes to `now_s` \[s\]: heartbeats, retries, handshake attempts
    /// and the link timeout.
    pub fn tick(&mut self, now_s: f64, mut on_event: impl FnMut(GroundEvent)) {
        match self.state {
            LinkState::Disconnected | LinkState::Incompatible { .. } => {}
            LinkState::Handshaking | LinkState::Lost => {
                if self
                    .last_hello_s
                    .is_none_or(|t| now_s - t >= self.config.handshake_retry_s)
                {
                    self.send_hello(now_s);
                }
            }
            LinkState::Connected => {
                if now_s - self.last_report_s > self.config.link_timeout_s {
                    self.state = LinkState::Lost;
                    self.stats.losses += 1;
                    self.give_up_all(&mut on_event);
                    on_event(GroundEvent::Lost);
                    self.send_hello(now_s);
                    return;
                }
                // A microsecond of slack: a 10 ms clock summed in floats
                // must not stretch 100 ms to 110 ms.
                if now_s - self.last_heartbeat_s >= self.config.max_heartbeat_interval_s - 1e-6 {
                    self.send_heartbeat(now_s);
                }
                self.retry(now_s, &mut on_event);
            }
        }
    }

    fn give_up_all(&mut self, on_event: &mut impl FnMut(GroundEvent)) {
        for slot in self.pending.iter_mut() {
            if let Some(p) = slot.take() {
                self.stats.gave_up += 1;
                on_event(GroundEvent::GaveUp {
                    seq: p.command.seq(),
                });
            }
        }
    }

    fn retry(&mut self, now_s: f64, on_event: &mut impl FnMut(GroundEvent)) {
        for idx in 0..MAX_PENDING {
            let Some(Some(p)) = self.pending.get(idx).copied() else {
                continue;
            };
            if now_s - p.sent_s < self.config.ack_timeout_s {
                continue;
            }
            if p.attempts >= self.config.max_attempts {
                if let Some(slot) = self.pending.get_mut(idx) {
                    *slot = None;
                }
                self.stats.gave_up += 1;
                on_event(GroundEvent::GaveUp {
                    seq: p.command.seq(),
                });
            } else if self.outbox.push(&p.command) {
                self.stats.retries += 1;
                if let Some(slot) = self.pending.get_mut(idx) {
                    *slot = Some(Pending {
                        sent_s: now_s,
                        attempts: p.attempts + 1,
                        ..p
                    });
                }
            }
        }
    }
}
