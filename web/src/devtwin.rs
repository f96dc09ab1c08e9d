//! The Device page's "mirror to a virtual twin" (the dry run), pure
//! and natively tested: with a board connected, every byte the page sends
//! to the board also goes to a [`VirtualQuad`] stepped in real time beside
//! it, and the twin's telemetry is kept in a bounded [`TwinTrace`],
//! stamped with the page clock, for the live plots to overlay on the
//! board's. The browser glue is `app::device::twin`.
//!
//! The twin hears exactly the board's command stream: the handshake, the
//! heartbeats (so its watchdog trips when the board's link dies), every
//! command and every retry. Its answers (Acks, Nacks, parameter reports)
//! go nowhere but its counters: the page's link is the board's. A twin
//! started mid-session ([`Twin::joining`]) handshakes by itself and takes
//! the board's last read-back parameters; it starts disarmed, and follows
//! from the next Arm on.

use quadlab_core::flight::protocol::{
    Command, FrameDecoder, MAX_WIRE_LEN, PROTOCOL_VERSION, ParamValues, Report, Telemetry,
    encode_frame,
};
use quadlab_lab::virtual_quad::{
    VirtualQuad, VirtualQuadConfig, VirtualQuadError, VirtualQuadState,
};
use std::collections::VecDeque;

use crate::devview;
use crate::simview::{PlotKind, Series};

/// Twin telemetry samples kept [samples] (2 min at the virtual
/// quadcopter's 50 Hz).
pub const TWIN_TRACE_LEN: usize = 6_000;

/// Longest real-time catch-up per poll [s]: a hidden tab's backlog beyond
/// this is skipped, not simulated.
pub const MAX_CATCH_UP_S: f64 = 0.25;

/// Sequence numbers of the twin's own handshake and parameter copy when it
/// joins mid-session (far from the page's, which count up from 0).
const JOIN_SEQ: u16 = 0xFF00;

/// One twin telemetry frame and when the page received it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TwinSample {
    /// Page clock when the frame was decoded [s] (the clock the board's
    /// frames are stamped with too).
    pub received_s: f64,
    /// The frame.
    pub telemetry: Telemetry,
}

/// The twin's telemetry: the last [`TWIN_TRACE_LEN`] samples, and a count
/// of every sample ever pushed so that a reader can ask for what is new.
#[derive(Clone, Debug, Default)]
pub struct TwinTrace {
    samples: VecDeque<TwinSample>,
    total: u64,
}

impl TwinTrace {
    /// Add a sample (the oldest is dropped beyond [`TWIN_TRACE_LEN`]).
    pub fn push(&mut self, sample: TwinSample) {
        if self.samples.len() == TWIN_TRACE_LEN {
            self.samples.pop_front();
        }
        self.samples.push_back(sample);
        self.total += 1;
    }

    /// Samples pushed since creation (not only those kept).
    pub fn total(&self) -> u64 {
        self.total
    }

    /// Samples kept.
    pub fn len(&self) -> usize {
        self.samples.len()
    }

    /// Whether nothing is kept.
    pub fn is_empty(&self) -> bool {
        self.samples.is_empty()
    }

    /// The newest sample.
    pub fn latest(&self) -> Option<&TwinSample> {
        self.samples.back()
    }

    /// The samples after the first `seen` ever pushed (a reader passes the
    /// [`TwinTrace::total`] it saw last; what was dropped meanwhile is
    /// skipped).
    pub fn since(&self, seen: u64) -> impl Iterator<Item = &TwinSample> {
        let first_kept = self.total - self.samples.len() as u64;
        let skip = seen
            .saturating_sub(first_kept)
            .min(self.samples.len() as u64);
        self.samples.iter().skip(skip as usize)
    }

    /// Every sample kept, oldest first.
    pub fn iter(&self) -> impl Iterator<Item = &TwinSample> {
        self.samples.iter()
    }
}

/// What the twin's own answers said (they go nowhere else).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct TwinAnswers {
    /// Acks.
    pub acks: u64,
    /// Nacks (a command the board took and the twin refused, or the reverse,
    /// shows up here).
    pub nacks: u64,
    /// Version reports (one per handshake).
    pub versions: u64,
}

/// The twin's colour on the plots: white, apart from the board's
/// Okabe–Ito colours (its motor commands are dashed in the motors' own).
const TWIN_COLOUR: &str = "#ffffff";

const fn series(name: &'static str, colour: &'static str, dashed: bool) -> Series {
    Series {
        name,
        colour,
        dashed,
    }
}

const TWIN_ANGLES: [Series; 1] = [series("twin φ", TWIN_COLOUR, false)];
const TWIN_RATES: [Series; 1] = [series("twin p", TWIN_COLOUR, false)];
const TWIN_MOTORS: [Series; 4] = [
    series("twin 1", "#e69f00", true),
    series("twin 2", "#56b4e9", true),
    series("twin 3", "#009e73", true),
    series("twin 4", "#f0e442", true),
];
const TWIN_ALTITUDE: [Series; 1] = [series("twin z", TWIN_COLOUR, false)];

/// The twin's series overlaid on a Device plot of `kind` (empty for a plot
/// the page does not show): its roll on the attitude plot, its roll rate,
/// its four motor commands, its height.
pub fn overlay_series(kind: PlotKind) -> &'static [Series] {
    match kind {
        PlotKind::Angles => &TWIN_ANGLES,
        PlotKind::Rates => &TWIN_RATES,
        PlotKind::Commands => &TWIN_MOTORS,
        PlotKind::Altitude => &TWIN_ALTITUDE,
        PlotKind::RotorSpeeds | PlotKind::Residual => &[],
    }
}

/// A twin telemetry frame's values for the overlay of `kind`, in
/// [`overlay_series`] order and the plot's unit (what the board's own
/// series of the same names show: the measured, filtered values).
pub fn overlay_values(kind: PlotKind, t: &Telemetry) -> Option<Vec<f64>> {
    let own = devview::plot_values(kind, t)?;
    Some(match kind {
        // φ of (φ, θ, ψ, φ ref, θ ref, φ est); p of (p, q, r); z of (z, z ref).
        PlotKind::Angles | PlotKind::Rates | PlotKind::Altitude => {
            own.into_iter().take(1).collect()
        }
        PlotKind::Commands => own,
        PlotKind::RotorSpeeds | PlotKind::Residual => return None,
    })
}

/// Puts the twin's samples on the board's time axis. The plots' time is
/// the board's vehicle time; the twin's samples carry the page time they
/// were decoded at. Both are decoded in the same poll, so a twin sample is
/// placed at the board time of the last board frame received, shifted by
/// the page time between the two: aligned to within one poll (20 ms) and
/// the link's latency. Times never go back (a plot's ring would restart).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OverlayClock {
    /// Board time − page time at the last board frame \[s\].
    offset_s: Option<f64>,
    last_s: f64,
}

impl Default for OverlayClock {
    fn default() -> Self {
        OverlayClock {
            offset_s: None,
            last_s: f64::NEG_INFINITY,
        }
    }
}

impl OverlayClock {
    /// A board frame of vehicle time `board_s` \[s\], received at page time
    /// `page_s` \[s\].
    pub fn anchor(&mut self, page_s: f64, board_s: f64) {
        if page_s.is_finite() && board_s.is_finite() {
            self.offset_s = Some(board_s - page_s);
        }
    }

    /// The board time \[s\] of a twin sample received at page time
    /// `page_s` \[s\]; `None` before any board frame.
    pub fn board_time_s(&mut self, page_s: f64) -> Option<f64> {
        let t = page_s + self.offset_s?;
        if !t.is_finite() {
            return None;
        }
        self.last_s = t.max(self.last_s);
        Some(self.last_s)
    }

    /// Forget the anchor and the last time (a new twin or connection).
    pub fn reset(&mut self) {
        *self = OverlayClock::default();
    }
}

/// The virtual twin of a board.
pub struct Twin {
    quad: VirtualQuad,
    /// Page time of the twin's t = 0 [s].
    origin_s: f64,
    decoder: FrameDecoder,
    trace: TwinTrace,
    answers: TwinAnswers,
    out: Vec<u8>,
}

impl Twin {
    /// A twin on the rig, starting at page time `now_s` [s], before the
    /// board's handshake (it hears the page's Hello).
    pub fn new(now_s: f64) -> Result<Twin, VirtualQuadError> {
        Ok(Twin {
            quad: VirtualQuad::new(VirtualQuadConfig::default())?,
            origin_s: now_s,
            decoder: FrameDecoder::new(),
            trace: TwinTrace::default(),
            answers: TwinAnswers::default(),
            out: Vec::new(),
        })
    }

    /// A twin joining a connected session: it handshakes by itself and takes
    /// `params` (the board's last read-back), if any.
    pub fn joining(now_s: f64, params: Option<&ParamValues>) -> Result<Twin, VirtualQuadError> {
        let mut twin = Twin::new(now_s)?;
        twin.send_own(
            now_s,
            &Command::Hello {
                seq: JOIN_SEQ,
                protocol_version: PROTOCOL_VERSION,
            },
        );
        if let Some(values) = params {
            twin.send_own(
                now_s,
                &Command::SetParams {
                    seq: JOIN_SEQ.wrapping_add(1),
                    values: *values,
                },
            );
        }
        Ok(twin)
    }

    fn send_own(&mut self, now_s: f64, command: &Command) {
        let mut frame = [0u8; MAX_WIRE_LEN];
        if let Ok(n) = encode_frame(command, &mut frame) {
            self.push_bytes(now_s, frame.get(..n).unwrap_or(&[]));
        }
    }

    /// The bytes the page sent to the board at page time `now_s` [s]: the
    /// twin steps to `now_s` and handles them.
    pub fn push_bytes(&mut self, now_s: f64, bytes: &[u8]) {
        self.step_to(now_s);
        self.quad.push_bytes(bytes);
    }

    /// Steps the twin to page time `now_s` [s] and decodes what it said:
    /// telemetry into the trace (stamped `now_s`), answers into the counters.
    pub fn poll(&mut self, now_s: f64) {
        self.step_to(now_s);
        self.out.clear();
        self.quad.drain_output(&mut self.out);
        let (trace, answers) = (&mut self.trace, &mut self.answers);
        self.decoder.push::<Report>(&self.out, |r| match r {
            Ok(Report::Telemetry(telemetry)) => trace.push(TwinSample {
                received_s: now_s,
                telemetry,
            }),
            Ok(Report::Ack { .. }) => answers.acks += 1,
            Ok(Report::Nack { .. }) => answers.nacks += 1,
            Ok(Report::Version { .. }) => answers.versions += 1,
            Ok(_) | Err(_) => {}
        });
    }

    fn step_to(&mut self, now_s: f64) {
        let behind_s = now_s - self.origin_s - self.quad.time_s();
        if behind_s > MAX_CATCH_UP_S {
            self.origin_s += behind_s - MAX_CATCH_UP_S;
        }
        self.quad.advance_to(now_s - self.origin_s);
    }

    /// The twin's telemetry.
    pub fn trace(&self) -> &TwinTrace {
        &self.trace
    }

    /// What its answers said.
    pub fn answers(&self) -> TwinAnswers {
        self.answers
    }

    /// Its true state (for a 3D overlay).
    pub fn state(&self) -> VirtualQuadState {
        self.quad.state()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use quadlab_core::flight::ground::{Ground, GroundConfig, GroundEvent, LinkState};
    use quadlab_core::flight::protocol::{ControlMode, ParamId, VehicleMode};

    fn dummy_telemetry() -> Telemetry {
        use quadlab_core::flight::protocol::{ErrorCounters, FailsafeCode, VehicleLink};
        Telemetry {
            seq: 0,
            time_ms: 0,
            euler_rad: [0.0; 3],
            body_rates_rad_s: [0.0; 3],
            gyro_rad_s: [0.0; 3],
            accel_m_s2: [0.0; 3],
            height_m: 0.0,
            reference_roll_rad: 0.0,
            motors_pct: [0.0; 4],
            mode: VehicleMode::Disarmed,
            control_mode: ControlMode::Manual,
            armed: false,
            failsafe: FailsafeCode::None,
            link: VehicleLink::Alive,
            errors: ErrorCounters::default(),
        }
    }

    #[test]
    fn the_overlay_takes_the_twins_roll_rate_motors_and_height() {
        let t = Telemetry {
            euler_rad: [0.1, 0.2, 0.3],
            body_rates_rad_s: [0.5, 0.6, 0.7],
            motors_pct: [10.0, 20.0, 30.0, 40.0],
            height_m: 0.25,
            ..dummy_telemetry()
        };
        for kind in devview::plot_kinds() {
            let values = overlay_values(kind, &t).unwrap_or_default();
            assert_eq!(values.len(), overlay_series(kind).len(), "{kind:?}");
        }
        let deg = |x: f32| f64::from(x).to_degrees();
        assert_eq!(overlay_values(PlotKind::Angles, &t), Some(vec![deg(0.1)]));
        assert_eq!(overlay_values(PlotKind::Rates, &t), Some(vec![deg(0.5)]));
        assert_eq!(
            overlay_values(PlotKind::Commands, &t),
            Some(vec![10.0, 20.0, 30.0, 40.0])
        );
        assert_eq!(
            overlay_values(PlotKind::Altitude, &t),
            Some(vec![f64::from(0.25f32)])
        );
        assert_eq!(overlay_values(PlotKind::Residual, &t), None);
        assert!(overlay_series(PlotKind::RotorSpeeds).is_empty());
        // Every twin series is named as such in the legend.
        for kind in devview::plot_kinds() {
            assert!(
                overlay_series(kind)
                    .iter()
                    .all(|s| s.name.starts_with("twin "))
            );
        }
    }

    #[test]
    fn the_overlay_clock_puts_twin_samples_on_the_board_time_and_never_back() {
        let mut clock = OverlayClock::default();
        // No board frame yet: nowhere to put it.
        assert_eq!(clock.board_time_s(10.0), None);
        // The board's vehicle time is 3 s when the page clock reads 10 s.
        clock.anchor(10.0, 3.0);
        let near = |a: Option<f64>, b: f64| a.is_some_and(|a| (a - b).abs() < 1e-9);
        assert!(near(clock.board_time_s(10.0), 3.0));
        assert!(near(clock.board_time_s(10.02), 3.02));
        // The next poll's anchor is 5 ms earlier (jitter): a twin sample of
        // that poll is not put before the last one.
        clock.anchor(10.04, 3.015);
        let t = clock.board_time_s(10.02).unwrap_or(f64::NAN);
        assert!(t >= 3.02 - 1e-12, "{t}");
        clock.reset();
        assert_eq!(clock.board_time_s(11.0), None);
        clock.anchor(f64::NAN, 1.0);
        assert_eq!(clock.board_time_s(11.0), None);
    }

    #[test]
    fn trace_is_bounded_and_since_returns_what_is_new() {
        let mut trace = TwinTrace::default();
        for k in 0..(TWIN_TRACE_LEN as u32 + 10) {
            trace.push(TwinSample {
                received_s: f64::from(k),
                telemetry: Telemetry {
                    seq: k,
                    ..dummy_telemetry()
                },
            });
        }
        assert_eq!(trace.len(), TWIN_TRACE_LEN);
        assert_eq!(trace.total(), TWIN_TRACE_LEN as u64 + 10);
        let seen = trace.total() - 3;
        let new: Vec<u32> = trace.since(seen).map(|s| s.telemetry.seq).collect();
        let last = TWIN_TRACE_LEN as u32 + 9;
        assert_eq!(new, vec![last - 2, last - 1, last]);
        // A reader that fell behind the kept window gets everything kept.
        assert_eq!(trace.since(0).count(), TWIN_TRACE_LEN);
        assert_eq!(trace.since(trace.total()).count(), 0);
        assert_eq!(trace.latest().map(|s| s.telemetry.seq), Some(last));
    }

    /// The page's side of a session: a `Ground` whose outgoing bytes go to
    /// a "board" (here another virtual quadcopter) and to the twin.
    struct Session {
        ground: Ground,
        board: VirtualQuad,
        twin: Twin,
        now_s: f64,
        board_last: Option<Telemetry>,
    }

    impl Session {
        fn new(twin: Twin) -> Session {
            let mut ground = Ground::new(GroundConfig::default());
            ground.connect(0.0);
            let board = VirtualQuad::new(VirtualQuadConfig {
                seed: 5,
                ..VirtualQuadConfig::default()
            })
            .unwrap_or_else(|e| panic!("{e}"));
            let mut s = Session {
                ground,
                board,
                twin,
                now_s: 0.0,
                board_last: None,
            };
            s.flush();
            s
        }

        fn flush(&mut self) {
            let outbox = self.ground.outbox_mut();
            let bytes = outbox.pending().to_vec();
            outbox.consume(bytes.len());
            self.board.push_bytes(&bytes);
            self.twin.push_bytes(self.now_s, &bytes);
        }

        fn run(&mut self, secs: f64) {
            let end = self.now_s + secs;
            while self.now_s < end {
                self.now_s += 0.02;
                self.board.advance_to(self.now_s);
                let mut rx = Vec::new();
                self.board.drain_output(&mut rx);
                let mut last = self.board_last;
                self.ground.on_bytes(self.now_s, &rx, |e| {
                    if let GroundEvent::Telemetry(t) = e {
                        last = Some(t);
                    }
                });
                self.board_last = last;
                self.ground.tick(self.now_s, |_| {});
                self.flush();
                self.twin.poll(self.now_s);
            }
        }

        fn send(&mut self, command: Command) {
            let sent = self.ground.send(self.now_s, command);
            assert!(sent.is_ok(), "{sent:?}");
            self.flush();
            self.run(0.3);
        }
    }

    fn twin_last(s: &Session) -> Telemetry {
        s.twin
            .trace()
            .latest()
            .map(|t| t.telemetry)
            .unwrap_or_else(|| panic!("no twin telemetry"))
    }

    #[test]
    fn the_twin_follows_every_command_the_board_gets() {
        let mut s = Session::new(Twin::new(0.0).unwrap_or_else(|e| panic!("{e}")));
        s.run(1.0);
        assert_eq!(s.ground.state(), LinkState::Connected);
        assert!(
            s.twin.answers().versions >= 1,
            "the twin heard no handshake"
        );
        s.send(Command::Arm { seq: 0 });
        s.send(Command::ManualMotors {
            seq: 0,
            pct: [20, 20, 20, 20],
        });
        let t = twin_last(&s);
        assert!(t.armed && t.mode == VehicleMode::Manual, "{t:?}");
        assert_eq!(t.motors_pct, [20.0; 4]);
        s.send(Command::SetMode {
            seq: 0,
            mode: ControlMode::SingleAxis,
        });
        s.send(Command::SetReference {
            seq: 0,
            roll_rad: 0.1,
        });
        let t = twin_last(&s);
        assert_eq!(t.mode, VehicleMode::SingleAxis);
        assert_eq!(t.reference_roll_rad, 0.1);
        s.send(Command::SetParam {
            seq: 0,
            id: ParamId::SquarePeriod.index(),
            value: 2.0,
        });
        s.send(Command::SetMode {
            seq: 0,
            mode: ControlMode::SquareWave,
        });
        assert_eq!(twin_last(&s).mode, VehicleMode::SquareWave);
        s.send(Command::EmergencyStop { seq: 0 });
        let t = twin_last(&s);
        assert!(!t.armed && t.mode == VehicleMode::EmergencyStop, "{t:?}");
        let board = s.board_last.unwrap_or_else(|| panic!("no board telemetry"));
        assert_eq!(board.mode, t.mode);
        assert_eq!(s.twin.answers().nacks, 0);
        // 50 Hz telemetry for the 3.1 s run (1 s, then 7 commands × 0.3 s),
        // stamped on the page clock; ±5 samples for the start and the polls.
        let n = s.twin.trace().total();
        assert!((150..=160).contains(&n), "{n} samples");
        let stamps: Vec<f64> = s.twin.trace().iter().map(|x| x.received_s).collect();
        assert!(stamps.windows(2).all(|w| w[0] <= w[1]));
    }

    #[test]
    fn the_twin_fails_safe_when_the_boards_heartbeat_stops() {
        let mut s = Session::new(Twin::new(0.0).unwrap_or_else(|e| panic!("{e}")));
        s.run(1.0);
        s.send(Command::Arm { seq: 0 });
        assert!(twin_last(&s).armed);
        // The page stops sending (the board was unplugged): only the twin runs.
        for k in 1..=50 {
            s.twin.poll(s.now_s + 0.02 * f64::from(k));
        }
        let t = twin_last(&s);
        assert!(!t.armed, "{t:?}");
        assert_eq!(t.motors_pct, [0.0; 4]);
    }

    #[test]
    fn a_twin_joining_mid_session_handshakes_and_takes_the_parameters() {
        let mut s = Session::new(Twin::new(0.0).unwrap_or_else(|e| panic!("{e}")));
        s.run(1.0);
        // The board's read-back, with one value changed.
        let mut params = *s.board.vehicle().params();
        assert!(params.set(ParamId::SquarePeriod, 3.0).is_ok());
        s.twin = Twin::joining(s.now_s, Some(&params)).unwrap_or_else(|e| panic!("{e}"));
        s.run(0.2);
        assert_eq!(s.twin.answers().versions, 1);
        assert_eq!(s.twin.answers().acks, 1, "the parameters were not taken");
        assert_eq!(
            s.twin.quad.vehicle().params().get(ParamId::SquarePeriod),
            3.0
        );
        s.send(Command::Arm { seq: 0 });
        assert!(twin_last(&s).armed);
        assert_eq!(s.twin.answers().nacks, 0);
    }
}
