//! The Device page's pure parts, natively testable: the status line, the
//! version advice, why a control is disabled, the reading of the page's
//! number fields, the persisted settings, the telemetry recorder (CSV in
//! `quadlab identify`'s input format) and what the live display draws of a
//! telemetry frame ([`plot_kinds`], [`plot_values`], [`live_scene`]). The
//! browser glue lives in `app::device`.

use quadlab_core::flight::ground::{LinkState, LinkStats};
use quadlab_core::flight::protocol::messages::MAX_REFERENCE_RAD;
use quadlab_core::flight::protocol::{
    ControlMode, FailsafeCode, NackReason, PROTOCOL_VERSION, ParamId, Telemetry, VehicleMode,
};
use std::fmt::Write as _;

use crate::render::SceneInput;
use crate::simview::PlotKind;
use nalgebra::Vector3;
use quadlab_core::State;

/// The baud rates offered (115200 is the default; USB CDC ignores it).
pub const BAUDS: [u32; 6] = [9_600, 19_200, 38_400, 57_600, 115_200, 230_400];

/// The default baud rate [bit/s].
pub const DEFAULT_BAUD: u32 = 115_200;

/// USB vendor/product ids of the serial adapters the port chooser shows:
/// ST-LINK/V2-1 VCP, STM32 CDC, CP210x, CH340, FTDI.
pub const USB_FILTERS: [(u16, u16); 5] = [
    (0x0483, 0x374B),
    (0x0483, 0x5740),
    (0x10C4, 0xEA60),
    (0x1A86, 0x7523),
    (0x0403, 0x6001),
];

/// How the page connects.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ConnectionKind {
    /// A USB serial port through WebSerial.
    Serial,
    /// The in-browser virtual quadcopter.
    Virtual,
}

impl ConnectionKind {
    /// The value stored in localStorage and used in the menu.
    pub fn key(self) -> &'static str {
        match self {
            ConnectionKind::Serial => "serial",
            ConnectionKind::Virtual => "virtual",
        }
    }

    /// The kind of a stored or menu value; anything else is `None`.
    pub fn from_key(key: &str) -> Option<ConnectionKind> {
        match key {
            "serial" => Some(ConnectionKind::Serial),
            "virtual" => Some(ConnectionKind::Virtual),
            _ => None,
        }
    }
}

/// A stored baud rate, if it is one of [`BAUDS`].
pub fn baud_from_str(text: &str) -> Option<u32> {
    let baud = text.trim().parse::<u32>().ok()?;
    BAUDS.contains(&baud).then_some(baud)
}

/// The link state in words.
pub fn link_label(state: LinkState) -> &'static str {
    match state {
        LinkState::Disconnected => "disconnected",
        LinkState::Handshaking => "handshaking",
        LinkState::Connected => "connected",
        LinkState::Lost => "lost (reconnecting)",
        LinkState::Incompatible { .. } => "incompatible protocol",
    }
}

/// What the vehicle is doing, in words.
pub fn mode_label(mode: VehicleMode) -> &'static str {
    match mode {
        VehicleMode::Disarmed => "disarmed",
        VehicleMode::Manual => "manual",
        VehicleMode::SingleAxis => "single axis",
        VehicleMode::SquareWave => "square wave",
        VehicleMode::EmergencyStop => "EMERGENCY STOP",
        VehicleMode::Failsafe => "failsafe",
    }
}

/// A control mode in words.
pub fn control_mode_label(mode: ControlMode) -> &'static str {
    match mode {
        ControlMode::Manual => "manual",
        ControlMode::SingleAxis => "single axis",
        ControlMode::SquareWave => "square wave",
    }
}

/// The control mode of a menu value.
pub fn control_mode_from_key(key: &str) -> Option<ControlMode> {
    match key {
        "manual" => Some(ControlMode::Manual),
        "single" => Some(ControlMode::SingleAxis),
        "square" => Some(ControlMode::SquareWave),
        _ => None,
    }
}

/// Why the failsafe tripped, in words ("none" when it did not).
pub fn failsafe_label(code: FailsafeCode) -> &'static str {
    match code {
        FailsafeCode::None => "none",
        FailsafeCode::LinkLost => "link lost (no heartbeat)",
        FailsafeCode::SensorTimeout => "sensor timeout",
    }
}

/// A Nack reason in words.
pub fn nack_label(reason: NackReason) -> String {
    let param = |id: u8| {
        ParamId::from_index(id)
            .map(|p| p.spec().name.to_owned())
            .unwrap_or_else(|| {
                if id == 255 {
                    "reference".to_owned()
                } else {
                    format!("#{id}")
                }
            })
    };
    match reason {
        NackReason::VersionMismatch { vehicle_version } => {
            format!("protocol version mismatch (vehicle speaks v{vehicle_version})")
        }
        NackReason::HandshakeRequired => "handshake required".to_owned(),
        NackReason::MotorOutOfRange { motor_idx } => {
            format!("motor {} above 100 %", u16::from(motor_idx) + 1)
        }
        NackReason::ReferenceOutOfRange => format!(
            "reference beyond ±{:.0} °",
            f64::from(MAX_REFERENCE_RAD).to_degrees()
        ),
        NackReason::NotFinite { param: id } => format!("{} is not a finite number", param(id)),
        NackReason::ParamOutOfRange { param: id } => format!("{} out of range", param(id)),
        NackReason::UnknownParam { param: id } => format!("unknown parameter #{id}"),
        NackReason::WrongMode => "not possible in this mode".to_owned(),
        NackReason::MotorsNotZero => "arming needs manual mode with all motors at 0 %".to_owned(),
        NackReason::NoLink => "arming needs a live link".to_owned(),
        NackReason::SensorTimeout => "arming needs fresh sensor data".to_owned(),
        NackReason::FailsafeLatched => "failsafe latched: disarm first".to_owned(),
        NackReason::EmergencyStopLatched => "emergency stop latched: reset it first".to_owned(),
        NackReason::NotLatched => "no emergency stop to reset".to_owned(),
    }
}

/// What to do about a protocol version mismatch: which side to update.
pub fn version_advice(vehicle_version: u16) -> String {
    let ours = PROTOCOL_VERSION;
    if vehicle_version > ours {
        format!(
            "The vehicle speaks protocol v{vehicle_version}, this page v{ours}: update QuadLab (this page)."
        )
    } else {
        format!(
            "The vehicle speaks protocol v{vehicle_version}, this page v{ours}: update the vehicle's firmware."
        )
    }
}

/// Telemetry frames per second over a sliding window.
#[derive(Clone, Debug, Default)]
pub struct RateMeter {
    times_s: std::collections::VecDeque<f64>,
}

/// The rate meter's window [s].
const RATE_WINDOW_S: f64 = 1.0;

impl RateMeter {
    /// Count one frame at `now_s` [s].
    pub fn tick(&mut self, now_s: f64) {
        self.times_s.push_back(now_s);
        self.trim(now_s);
    }

    /// Frames per second at `now_s` [s] (frames within the last second).
    pub fn rate_hz(&mut self, now_s: f64) -> f64 {
        self.trim(now_s);
        self.times_s.len() as f64 / RATE_WINDOW_S
    }

    /// Frames per second at `now_s` [s], as [`RateMeter::rate_hz`], without
    /// forgetting old frames (for a reader that may not change it).
    pub fn rate_at(&self, now_s: f64) -> f64 {
        self.times_s
            .iter()
            .filter(|t| now_s - **t <= RATE_WINDOW_S)
            .count() as f64
            / RATE_WINDOW_S
    }

    /// Forget every frame.
    pub fn clear(&mut self) {
        self.times_s.clear();
    }

    fn trim(&mut self, now_s: f64) {
        while self
            .times_s
            .front()
            .is_some_and(|t| now_s - t > RATE_WINDOW_S)
        {
            self.times_s.pop_front();
        }
    }
}

/// Everything the status line shows.
#[derive(Clone, Copy, Debug)]
pub struct StatusInput<'a> {
    /// The link's state.
    pub state: LinkState,
    /// Its counters.
    pub stats: &'a LinkStats,
    /// CRC errors of the ground's decoder.
    pub crc_errors: u64,
    /// Telemetry frames per second [Hz].
    pub telemetry_hz: f64,
    /// The last telemetry frame, if any arrived since connecting.
    pub last: Option<&'a Telemetry>,
}

/// The always-visible status line.
pub fn status_line(s: &StatusInput<'_>) -> String {
    let mut out = String::new();
    let _ = write!(out, "Link: {}", link_label(s.state));
    if s.state == LinkState::Disconnected {
        return out;
    }
    let quality = 100.0 * (1.0 - s.stats.telemetry_loss());
    let _ = write!(out, " · quality {quality:.0} %");
    match s.stats.last_latency_s {
        Some(l) => {
            let _ = write!(out, " · latency {:.0} ms", l * 1000.0);
        }
        None => out.push_str(" · latency – ms"),
    }
    let _ = write!(
        out,
        " · telemetry {:.0} frames/s · CRC errors {} · sequence gaps {}",
        s.telemetry_hz, s.crc_errors, s.stats.sequence_gaps
    );
    if let Some(t) = s.last {
        let _ = write!(
            out,
            " · {} · mode {} · failsafe {}",
            if t.armed { "ARMED" } else { "not armed" },
            mode_label(t.mode),
            failsafe_label(t.failsafe)
        );
    }
    out
}

/// Which controls the page enables, and why the others are not.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Controls {
    /// Why Arm is disabled (`None`: enabled).
    pub arm: Option<String>,
    /// Why Disarm is disabled.
    pub disarm: Option<String>,
    /// Why the emergency stop is disabled (only without a link).
    pub stop: Option<String>,
    /// Why reset-emergency-stop is disabled.
    pub reset_stop: Option<String>,
    /// Why the mode commands (Update, references, mode select) are disabled.
    pub modes: Option<String>,
    /// Why the parameter editor is disabled.
    pub params: Option<String>,
}

/// The controls for this link state and last telemetry, and the manual
/// command the page holds (arming needs all four at 0).
pub fn controls(state: LinkState, last: Option<&Telemetry>, manual_pct: [u8; 4]) -> Controls {
    let not_connected = Some("not connected".to_owned());
    if state != LinkState::Connected {
        return Controls {
            arm: not_connected.clone(),
            disarm: not_connected.clone(),
            stop: not_connected.clone(),
            reset_stop: not_connected.clone(),
            modes: not_connected.clone(),
            params: not_connected,
        };
    }
    let Some(t) = last else {
        let waiting = Some("waiting for telemetry".to_owned());
        return Controls {
            arm: waiting.clone(),
            disarm: None,
            stop: None,
            reset_stop: waiting.clone(),
            modes: waiting,
            params: None,
        };
    };
    let latched = t.mode == VehicleMode::EmergencyStop;
    let arm = if t.armed {
        Some("already armed".to_owned())
    } else if latched {
        Some("emergency stop latched: reset it first".to_owned())
    } else if t.mode == VehicleMode::Failsafe {
        Some("failsafe latched: disarm first".to_owned())
    } else if t.control_mode != ControlMode::Manual {
        Some("select manual mode first".to_owned())
    } else if manual_pct.iter().any(|&m| m != 0) {
        Some("set all four motors to 0 % first".to_owned())
    } else {
        None
    };
    Controls {
        arm,
        disarm: None,
        stop: None,
        reset_stop: (!latched).then(|| "no emergency stop latched".to_owned()),
        modes: latched.then(|| "emergency stop latched".to_owned()),
        params: None,
    }
}

/// A motor command field [%]: a whole number 0–100.
pub fn parse_motor_pct(text: &str) -> Result<u8, String> {
    let v: f64 = text
        .trim()
        .parse()
        .map_err(|_| format!("'{}' is not a number", text.trim()))?;
    if !(0.0..=100.0).contains(&v) || v.fract() != 0.0 {
        return Err("a whole number from 0 to 100 %".to_owned());
    }
    Ok(v as u8)
}

/// A roll reference field [°] → [rad], within ±[`MAX_REFERENCE_RAD`].
pub fn parse_reference_deg(text: &str) -> Result<f32, String> {
    let deg: f64 = text
        .trim()
        .parse()
        .map_err(|_| format!("'{}' is not a number", text.trim()))?;
    let max_deg = f64::from(MAX_REFERENCE_RAD).to_degrees();
    if !deg.is_finite() || deg.abs() > max_deg + 1e-9 {
        return Err(format!("from −{max_deg:.0} to {max_deg:.0} °"));
    }
    Ok((deg.to_radians() as f32).clamp(-MAX_REFERENCE_RAD, MAX_REFERENCE_RAD))
}

/// A parameter field, checked against the parameter's range (the one
/// validation in core, `ParamSpec::check`).
pub fn parse_param(id: ParamId, text: &str) -> Result<f32, String> {
    let spec = id.spec();
    let v: f32 = text
        .trim()
        .parse()
        .map_err(|_| format!("'{}' is not a number", text.trim()))?;
    spec.check(v)
        .map_err(|_| format!("from {} to {} {}", spec.min, spec.max, spec.unit))
}

/// The last parameter values shown, as stored in localStorage:
/// `name=value` pairs separated by `;`.
pub fn params_to_string(values: &[(ParamId, f32)]) -> String {
    values
        .iter()
        .map(|(id, v)| format!("{}={v}", id.spec().name))
        .collect::<Vec<_>>()
        .join(";")
}

/// Stored parameter values; unknown names and invalid values are dropped.
pub fn params_from_str(text: &str) -> Vec<(ParamId, f32)> {
    text.split(';')
        .filter_map(|pair| {
            let (name, value) = pair.split_once('=')?;
            let id = ParamId::ALL
                .into_iter()
                .find(|id| id.spec().name == name.trim())?;
            let v = parse_param(id, value).ok()?;
            Some((id, v))
        })
        .collect()
}

/// The CSV header of a recording: `quadlab identify`'s columns (`t`, the
/// angles, `u1`–`u4`; its defaults read `u3-u1` and `phi`).
pub const CSV_HEADER: &str = "t,phi,theta,psi,p,q,r,z,phi_ref,u1,u2,u3,u4,armed,mode";

/// Telemetry recorded to CSV.
#[derive(Clone, Debug, Default)]
pub struct Recorder {
    rows: String,
    n_rows: usize,
    first_ms: Option<u32>,
}

/// Longest recording [rows] (10 min at 100 Hz).
pub const MAX_RECORD_ROWS: usize = 60_000;

impl Recorder {
    /// Add one telemetry frame (ignored beyond [`MAX_RECORD_ROWS`]).
    pub fn push(&mut self, t: &Telemetry) {
        if self.n_rows >= MAX_RECORD_ROWS {
            return;
        }
        let first = *self.first_ms.get_or_insert(t.time_ms);
        let t_s = f64::from(t.time_ms.wrapping_sub(first)) / 1000.0;
        let [phi, theta, psi] = t.euler_rad;
        let [p, q, r] = t.body_rates_rad_s;
        let [u1, u2, u3, u4] = t.motors_pct;
        let mode = match t.mode {
            VehicleMode::Disarmed => 0,
            VehicleMode::Manual => 1,
            VehicleMode::SingleAxis => 2,
            VehicleMode::SquareWave => 3,
            VehicleMode::EmergencyStop => 4,
            VehicleMode::Failsafe => 5,
        };
        let _ = writeln!(
            self.rows,
            "{t_s:.3},{phi},{theta},{psi},{p},{q},{r},{},{},{u1},{u2},{u3},{u4},{},{mode}",
            t.height_m,
            t.reference_roll_rad,
            u8::from(t.armed)
        );
        self.n_rows += 1;
    }

    /// Rows recorded.
    pub fn len(&self) -> usize {
        self.n_rows
    }

    /// Whether nothing was recorded.
    pub fn is_empty(&self) -> bool {
        self.n_rows == 0
    }

    /// The CSV text, header included.
    pub fn csv(&self) -> String {
        format!("{CSV_HEADER}\n{}", self.rows)
    }
}

/// The Simulator plots the Device page shows, in page order: attitude and
/// reference, body rates, motor commands, height.
pub fn plot_kinds() -> [PlotKind; 4] {
    [
        PlotKind::Angles,
        PlotKind::Rates,
        PlotKind::Commands,
        PlotKind::Altitude,
    ]
}

/// The vehicle time of a telemetry frame [s].
pub fn telemetry_time_s(t: &Telemetry) -> f64 {
    f64::from(t.time_ms) / 1000.0
}

/// A telemetry frame's values for a Simulator plot of `kind`, in
/// [`PlotKind::series`] order and the plot's unit; what telemetry does not
/// carry is NaN (a gap: the true attitude and the pitch and height
/// references). The measured (filtered) angles are the plot's φ, θ, ψ.
/// `None` for a plot the Device page does not show.
pub fn plot_values(kind: PlotKind, t: &Telemetry) -> Option<Vec<f64>> {
    let deg = |x: f32| f64::from(x).to_degrees();
    let [roll, pitch, yaw] = t.euler_rad;
    let [p, q, r] = t.body_rates_rad_s;
    Some(match kind {
        // φ, θ, ψ, φ ref, θ ref, φ est.
        PlotKind::Angles => vec![
            deg(roll),
            deg(pitch),
            deg(yaw),
            deg(t.reference_roll_rad),
            f64::NAN,
            f64::NAN,
        ],
        PlotKind::Rates => vec![deg(p), deg(q), deg(r)],
        PlotKind::Commands => t.motors_pct.iter().map(|m| f64::from(*m)).collect(),
        // z, z ref.
        PlotKind::Altitude => vec![f64::from(t.height_m), f64::NAN],
        PlotKind::RotorSpeeds | PlotKind::Residual => return None,
    })
}

/// Where the 3D view draws the vehicle [m]: at the Simulator view's hover
/// point, which its camera looks at (telemetry has no position; the height
/// is plotted).
pub const LIVE_POSITION_M: [f64; 3] = [0.0, 0.0, 1.0];

/// The reference ghost shows once the attitude is this far off it [rad]
/// (0.5°, as on the Simulator page).
const GHOST_MIN_OFFSET_RAD: f64 = 0.5 * std::f64::consts::PI / 180.0;

/// The 3D view's scene of a telemetry frame: the vehicle with the measured
/// (filtered) attitude at [`LIVE_POSITION_M`], rotors still, and, while a
/// roll reference is held (single axis, square wave) and the attitude is
/// off it, the ghost of the reference attitude. A non-finite angle keeps
/// the renderer's last pose (the renderer rejects it).
pub fn live_scene(t: &Telemetry) -> SceneInput {
    let [x, y, z] = LIVE_POSITION_M;
    let mut state = State::at_rest(Vector3::new(x, y, z), 0.0);
    let [roll, pitch, yaw] = t.euler_rad.map(f64::from);
    state.euler = Vector3::new(roll, pitch, yaw);
    let mut scene = SceneInput::new(state);
    let reference = [f64::from(t.reference_roll_rad), 0.0, 0.0];
    let off_rad = (roll - reference[0]).abs().max(pitch.abs());
    if t.control_mode != ControlMode::Manual && off_rad > GHOST_MIN_OFFSET_RAD {
        scene.reference_euler_rad = Some(reference);
    }
    scene
}

#[cfg(test)]
mod tests {
    use super::*;
    use quadlab_core::flight::protocol::{ErrorCounters, VehicleLink};

    fn telemetry(seq: u32, armed: bool, mode: VehicleMode) -> Telemetry {
        Telemetry {
            seq,
            time_ms: 1000 + 10 * seq,
            euler_rad: [0.1, 0.0, 0.0],
            body_rates_rad_s: [0.0; 3],
            gyro_rad_s: [0.0; 3],
            accel_m_s2: [0.0, 0.0, 9.81],
            height_m: 0.5,
            reference_roll_rad: 0.2,
            motors_pct: [10.0, 20.0, 30.0, 40.0],
            mode,
            control_mode: ControlMode::Manual,
            armed,
            failsafe: FailsafeCode::None,
            link: VehicleLink::Alive,
            errors: ErrorCounters::default(),
        }
    }

    #[test]
    fn status_line_names_every_counter_with_units() {
        let stats = LinkStats {
            last_latency_s: Some(0.012),
            sequence_gaps: 2,
            telemetry: 98,
            ..LinkStats::default()
        };
        let t = telemetry(1, true, VehicleMode::Manual);
        let line = status_line(&StatusInput {
            state: LinkState::Connected,
            stats: &stats,
            crc_errors: 3,
            telemetry_hz: 100.0,
            last: Some(&t),
        });
        assert_eq!(
            line,
            "Link: connected · quality 98 % · latency 12 ms · telemetry 100 frames/s · CRC errors 3 · sequence gaps 2 · ARMED · mode manual · failsafe none"
        );
        let off = status_line(&StatusInput {
            state: LinkState::Disconnected,
            stats: &stats,
            crc_errors: 0,
            telemetry_hz: 0.0,
            last: None,
        });
        assert_eq!(off, "Link: disconnected");
    }

    #[test]
    fn version_advice_names_the_side_to_update() {
        assert!(version_advice(PROTOCOL_VERSION + 1).contains("update QuadLab"));
        assert!(version_advice(PROTOCOL_VERSION.saturating_sub(1)).contains("firmware"));
    }

    #[test]
    fn unsafe_controls_are_disabled_with_a_reason() {
        let c = controls(LinkState::Handshaking, None, [0; 4]);
        assert_eq!(c.arm.as_deref(), Some("not connected"));
        let idle = telemetry(1, false, VehicleMode::Disarmed);
        let c = controls(LinkState::Connected, Some(&idle), [0; 4]);
        assert_eq!(c.arm, None);
        assert!(c.reset_stop.is_some());
        let c = controls(LinkState::Connected, Some(&idle), [0, 5, 0, 0]);
        assert_eq!(c.arm.as_deref(), Some("set all four motors to 0 % first"));
        let stopped = telemetry(1, false, VehicleMode::EmergencyStop);
        let c = controls(LinkState::Connected, Some(&stopped), [0; 4]);
        assert!(c.arm.is_some_and(|r| r.contains("reset")));
        assert_eq!(c.reset_stop, None);
        assert_eq!(c.stop, None);
    }

    #[test]
    fn fields_are_validated_before_anything_is_sent() {
        assert_eq!(parse_motor_pct(" 42 "), Ok(42));
        assert!(parse_motor_pct("101").is_err());
        assert!(parse_motor_pct("4.5").is_err());
        assert!(parse_motor_pct("NaN").is_err());
        let rad = parse_reference_deg("10").unwrap_or(f32::NAN);
        // f32 rounding of 10° in radians: well below 1e-6 rad.
        assert!((f64::from(rad) - 10f64.to_radians()).abs() < 1e-6);
        assert!(parse_reference_deg("46").is_err());
        assert!(parse_reference_deg("inf").is_err());
        assert!(parse_param(ParamId::SquarePeriod, "1").is_ok());
        assert!(parse_param(ParamId::SquarePeriod, "-1").is_err());
    }

    #[test]
    fn stored_settings_are_validated() {
        assert_eq!(baud_from_str("115200"), Some(115_200));
        assert_eq!(baud_from_str("123"), None);
        assert_eq!(
            ConnectionKind::from_key("virtual"),
            Some(ConnectionKind::Virtual)
        );
        assert_eq!(ConnectionKind::from_key("<b>"), None);
        let text = params_to_string(&[(ParamId::SquarePeriod, 2.0), (ParamId::RollKp, 0.3)]);
        let back = params_from_str(&format!("{text};bogus=1;square_period_s=-4"));
        assert_eq!(
            back,
            vec![(ParamId::SquarePeriod, 2.0), (ParamId::RollKp, 0.3)]
        );
    }

    #[test]
    fn recorder_writes_identify_columns_from_t_zero() {
        let mut r = Recorder::default();
        assert!(r.is_empty());
        r.push(&telemetry(0, true, VehicleMode::SquareWave));
        r.push(&telemetry(1, true, VehicleMode::SquareWave));
        let csv = r.csv();
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(lines[0], CSV_HEADER);
        assert_eq!(lines[1], "0.000,0.1,0,0,0,0,0,0.5,0.2,10,20,30,40,1,3");
        assert!(lines[2].starts_with("0.010,"));
        assert_eq!(r.len(), 2);
    }

    #[test]
    fn rate_meter_counts_the_last_second() {
        let mut m = RateMeter::default();
        for k in 0..200 {
            m.tick(f64::from(k) * 0.01);
        }
        let seen = m.rate_at(1.995);
        let hz = m.rate_hz(1.995);
        assert!((99.0..=102.0).contains(&hz), "{hz}");
        assert_eq!(seen, hz);
        assert_eq!(m.rate_at(10.0), 0.0);
        assert_eq!(m.rate_hz(10.0), 0.0);
    }

    #[test]
    fn live_plots_take_every_series_of_their_kind_from_telemetry() {
        let mut t = telemetry(1, true, VehicleMode::Manual);
        t.body_rates_rad_s = [1.0, -0.5, 0.25];
        for kind in plot_kinds() {
            let values = plot_values(kind, &t).expect("a shown plot has values");
            assert_eq!(values.len(), kind.series().len(), "{kind:?}");
        }
        let angles = plot_values(PlotKind::Angles, &t).expect("angles");
        // f32 → f64 → degrees: the f32 rounding of 0.1 rad only.
        assert!((angles[0] - 0.1f64.to_degrees()).abs() < 1e-5, "{angles:?}");
        assert!((angles[3] - 0.2f64.to_degrees()).abs() < 1e-5, "{angles:?}");
        assert!(angles[4].is_nan() && angles[5].is_nan(), "{angles:?}");
        let rates = plot_values(PlotKind::Rates, &t).expect("rates");
        assert!((rates[1] + 0.5f64.to_degrees()).abs() < 1e-4, "{rates:?}");
        assert_eq!(
            plot_values(PlotKind::Commands, &t),
            Some(vec![10.0, 20.0, 30.0, 40.0])
        );
        let height = plot_values(PlotKind::Altitude, &t).expect("height");
        assert_eq!(height[0], 0.5);
        assert_eq!(plot_values(PlotKind::Residual, &t), None);
        assert_eq!(telemetry_time_s(&t), 1.01);
    }

    #[test]
    fn live_scene_shows_the_measured_attitude_and_a_held_reference() {
        let mut t = telemetry(1, true, VehicleMode::Manual);
        let scene = live_scene(&t);
        assert!((scene.state.euler.x - 0.1).abs() < 1e-7);
        assert_eq!(scene.state.position, Vector3::new(0.0, 0.0, 1.0));
        // Manual mode holds no reference: no ghost.
        assert_eq!(scene.reference_euler_rad, None);
        t.control_mode = ControlMode::SingleAxis;
        let ghost = live_scene(&t).reference_euler_rad.expect("ghost");
        assert!((ghost[0] - 0.2).abs() < 1e-7);
        // On the reference: no ghost.
        t.euler_rad = [0.2, 0.0, 0.0];
        assert_eq!(live_scene(&t).reference_euler_rad, None);
    }
}
