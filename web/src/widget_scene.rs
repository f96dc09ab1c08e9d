//! What a lesson widget's 3D scene is, before the GPU sees it: the request
//! that `scene_widget_render` (the Lessons module's call into this module)
//! receives, validated, and the picture made of it (the vehicle at an
//! attitude, extra axis triads, and a camera that frames them). Pure and
//! tested natively; the browser side is `app::scene_widget`.
//!
//! A request is the vehicle's ZYX Euler angles (roll φ, pitch θ, yaw ψ)
//! \[rad\] and a flat list of frames, [`FLOATS_PER_FRAME`] numbers each:
//! `world_from_frame` row-major (9 numbers: the frame's x, y and z axes in
//! the world frame are its columns), then the frame's origin in the world
//! frame \[m\] (3 numbers). The vehicle sits at the world origin.

use core::fmt;

use nalgebra::{Matrix3, Vector3};
use quadlab_core::State;

use crate::render::{MAX_FRAMES, OrbitCamera, SceneInput, glam::Vec3, world_point};

/// Numbers per frame in a request: 9 for `world_from_frame` (row-major),
/// 3 for the origin \[m\].
pub const FLOATS_PER_FRAME: usize = 12;

/// Largest side of a widget picture \[px\] (default: 2048); a larger canvas
/// is drawn at this size (and the canvas resized to it).
pub const MAX_SIDE_PX: u32 = 2048;

/// Radius of a sphere around the vehicle's centre that holds all of it
/// \[m\]: the default arm (0.225 m) plus a rotor disc (0.11 m), rounded up.
pub const VEHICLE_RADIUS_M: f32 = 0.34;

/// Axis length of the extra frames when they do not crowd each other \[m\]
/// (default: 0.4): longer than the body axes (0.3 m), so a frame drawn on
/// the vehicle shows past them.
pub const LONG_AXIS_M: f32 = 0.4;

/// Shortest axis length of the extra frames \[m\] (default: 0.1).
pub const SHORT_AXIS_M: f32 = 0.1;

/// Empty space around the framed scene: the scene fits a picture this
/// many times smaller (default: 1.1).
pub const FRAMING_MARGIN: f32 = 1.1;

/// Why a request was refused. The message names the argument and, where it
/// helps, the index of the bad number.
#[derive(Clone, Debug, PartialEq)]
pub enum WidgetSceneError {
    /// `euler_rad` does not hold exactly 3 numbers.
    EulerLength(usize),
    /// `euler_rad[index]` is not finite.
    EulerNotFinite {
        /// Index in `euler_rad`.
        index: usize,
    },
    /// `frames` is not a whole number of frames.
    FramesLength(usize),
    /// More than [`MAX_FRAMES`] frames.
    TooManyFrames(usize),
    /// A number of a frame is not finite.
    FrameNotFinite {
        /// Which frame, from 0.
        frame: usize,
        /// Which of its [`FLOATS_PER_FRAME`] numbers, from 0.
        index: usize,
    },
}

impl fmt::Display for WidgetSceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::EulerLength(n) => write!(
                f,
                "euler_rad must hold 3 numbers (roll, pitch, yaw in rad), not {n}"
            ),
            Self::EulerNotFinite { index } => {
                write!(f, "euler_rad[{index}] is not a finite number")
            }
            Self::FramesLength(n) => write!(
                f,
                "frames must hold {FLOATS_PER_FRAME} numbers per frame (row-major \
                 world_from_frame, then the origin in m), but holds {n}"
            ),
            Self::TooManyFrames(n) => write!(f, "at most {MAX_FRAMES} frames are drawn, not {n}"),
            Self::FrameNotFinite { frame, index } => write!(
                f,
                "frame {frame}: number {index} (frames[{}]) is not a finite number",
                frame * FLOATS_PER_FRAME + index
            ),
        }
    }
}

impl core::error::Error for WidgetSceneError {}

/// A validated request: everything finite, at most [`MAX_FRAMES`] frames.
#[derive(Clone, Debug, PartialEq)]
pub struct WidgetScene {
    euler_rad: [f64; 3],
    frames: Vec<(Matrix3<f64>, Vector3<f64>)>,
}

impl WidgetScene {
    /// Validate a request: `euler_rad` \[rad\] and the flat `frames` (see
    /// the module docs).
    pub fn parse(euler_rad: &[f64], frames: &[f64]) -> Result<Self, WidgetSceneError> {
        let &[roll, pitch, yaw] = euler_rad else {
            return Err(WidgetSceneError::EulerLength(euler_rad.len()));
        };
        if let Some(index) = euler_rad.iter().position(|v| !v.is_finite()) {
            return Err(WidgetSceneError::EulerNotFinite { index });
        }
        if !frames.len().is_multiple_of(FLOATS_PER_FRAME) {
            return Err(WidgetSceneError::FramesLength(frames.len()));
        }
        let n_frames = frames.len() / FLOATS_PER_FRAME;
        if n_frames > MAX_FRAMES {
            return Err(WidgetSceneError::TooManyFrames(n_frames));
        }
        let mut parsed = Vec::with_capacity(n_frames);
        for (frame, numbers) in frames.chunks_exact(FLOATS_PER_FRAME).enumerate() {
            if let Some(index) = numbers.iter().position(|v| !v.is_finite()) {
                return Err(WidgetSceneError::FrameNotFinite { frame, index });
            }
            let world_from_frame = Matrix3::from_row_slice(&numbers[..9]);
            let origin_m = Vector3::new(numbers[9], numbers[10], numbers[11]);
            parsed.push((world_from_frame, origin_m));
        }
        Ok(Self {
            euler_rad: [roll, pitch, yaw],
            frames: parsed,
        })
    }

    /// The vehicle's ZYX Euler angles \[rad\].
    pub fn euler_rad(&self) -> [f64; 3] {
        self.euler_rad
    }

    /// The extra frames, `(world_from_frame, origin_in_world_m)`.
    pub fn frames(&self) -> &[(Matrix3<f64>, Vector3<f64>)] {
        &self.frames
    }

    /// Axis length of the extra frames \[m\]: [`LONG_AXIS_M`], or 0.6 of the
    /// smallest distance between two distinct frame origins (frames 1 mm
    /// apart or closer count as one place) when that is shorter, but at
    /// least [`SHORT_AXIS_M`]; so that neighbouring triads do not run into
    /// each other (the DH chain's frames are 0.25 m apart: 0.15 m axes).
    pub fn frame_axis_length_m(&self) -> f32 {
        let mut nearest = f64::INFINITY;
        for (i, (_, a)) in self.frames.iter().enumerate() {
            for (_, b) in &self.frames[i + 1..] {
                let d = (a - b).norm();
                if d > 1e-3 {
                    nearest = nearest.min(d);
                }
            }
        }
        ((0.6 * nearest) as f32).clamp(SHORT_AXIS_M, LONG_AXIS_M)
    }

    /// The renderer's input: the default vehicle (X layout) at the world
    /// origin with this attitude, rotors still, and the extra frames.
    pub fn scene_input(&self) -> SceneInput {
        let mut state = State::at_rest(Vector3::zeros(), 0.0);
        let [roll, pitch, yaw] = self.euler_rad;
        state.euler = Vector3::new(roll, pitch, yaw);
        let mut scene = SceneInput::new(state);
        scene.frames = self.frames.clone();
        scene.frame_axis_length_m = self.frame_axis_length_m();
        scene
    }

    /// The points the camera must see \[m\]: each frame's origin and axis
    /// tips.
    fn frame_points(&self) -> Vec<Vec3> {
        let length = f64::from(self.frame_axis_length_m());
        let mut points = Vec::with_capacity(self.frames.len() * 4);
        for (world_from_frame, origin) in &self.frames {
            let tip = |j: usize| origin + world_from_frame.column(j) * length;
            for p in [*origin, tip(0), tip(1), tip(2)] {
                points.push(world_point(&p));
            }
        }
        points
    }

    /// A camera that shows the whole scene (the vehicle and every frame's
    /// axes) in a picture of `aspect` = width / height, from the
    /// Simulator's default direction (front right, 25° above the horizon).
    /// It looks at the centre of the box that holds the vehicle's sphere
    /// ([`VEHICLE_RADIUS_M`]) and the frames, from the nearest distance at
    /// which each of them projects inside the picture shrunk by
    /// [`FRAMING_MARGIN`] (a point at lateral offset `x` and depth offset
    /// `z` towards the camera fits when `|x| / (d − z) ≤ tan(fov/2)`).
    pub fn camera(&self, aspect: f32) -> OrbitCamera {
        let aspect = if aspect.is_finite() && aspect > 0.0 {
            aspect
        } else {
            1.0
        };
        let default = OrbitCamera::default();
        let (yaw, pitch) = (default.yaw_rad(), default.pitch_rad());
        let points = self.frame_points();
        let r = Vec3::splat(VEHICLE_RADIUS_M);
        let (lo, hi) = points
            .iter()
            .fold((-r, r), |(lo, hi), p| (lo.min(*p), hi.max(*p)));
        let centre = (lo + hi) * 0.5;
        let probe = OrbitCamera::new(centre, yaw, pitch, 1.0);
        let towards_eye = (probe.eye() - centre).normalize_or_zero();
        let right = Vec3::Z.cross(towards_eye).normalize_or_zero();
        let up = towards_eye.cross(right);
        let tan_y = (OrbitCamera::FOV_Y_RAD / 2.0).tan() / FRAMING_MARGIN;
        let tan_x = aspect * tan_y;
        // (point, radius of the sphere around it that must fit).
        let spheres = points
            .iter()
            .map(|p| (*p, 0.0))
            .chain([(Vec3::ZERO, VEHICLE_RADIUS_M)]);
        let distance = spheres
            .map(|(p, radius)| {
                let v = p - centre;
                let depth = v.dot(towards_eye) + radius;
                let across = v.dot(right).abs() + radius;
                let along = v.dot(up).abs() + radius;
                depth + (across / tan_x).max(along / tan_y)
            })
            .fold(0.0, f32::max);
        OrbitCamera::new(centre, yaw, pitch, distance)
    }
}

/// The size to draw a canvas of `width` × `height` \[px\] at: each side at
/// least 1 and at most [`MAX_SIDE_PX`] and the device's `max_texture_side`.
pub fn render_size(width: u32, height: u32, max_texture_side: u32) -> (u32, u32) {
    let max = MAX_SIDE_PX.min(max_texture_side).max(1);
    (width.clamp(1, max), height.clamp(1, max))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::glam::Vec4;

    /// One frame: `world_from_frame` row-major, then the origin.
    fn flat(rows: [f64; 9], origin: [f64; 3]) -> Vec<f64> {
        rows.iter().chain(&origin).copied().collect()
    }

    const IDENTITY: [f64; 9] = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];

    #[track_caller]
    fn check_error(euler: &[f64], frames: &[f64], expected: WidgetSceneError, text: &str) {
        let err = WidgetScene::parse(euler, frames).expect_err("a bad request");
        assert_eq!(err, expected);
        assert!(err.to_string().contains(text), "{err}");
    }

    #[test]
    fn a_request_is_parsed_row_major_with_its_origin() {
        // A frame turned 90° about z (x axis along world +y), at (0.5, 0, 0.1).
        let turned = [0.0, -1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0];
        let mut frames = flat(IDENTITY, [0.0; 3]);
        frames.extend(flat(turned, [0.5, 0.0, 0.1]));
        let scene = WidgetScene::parse(&[0.1, -0.2, 0.3], &frames).expect("valid");
        assert_eq!(scene.euler_rad(), [0.1, -0.2, 0.3]);
        assert_eq!(scene.frames().len(), 2);
        let (r, o) = scene.frames()[1];
        assert_eq!(r.column(0).into_owned(), Vector3::new(0.0, 1.0, 0.0));
        assert_eq!(o, Vector3::new(0.5, 0.0, 0.1));
        let input = scene.scene_input();
        assert_eq!(input.state.position, Vector3::zeros());
        assert_eq!(input.state.euler, Vector3::new(0.1, -0.2, 0.3));
        assert_eq!(input.frames, scene.frames());
        assert!(
            WidgetScene::parse(&[0.0; 3], &[]).is_ok(),
            "no frames is fine"
        );
    }

    #[test]
    fn bad_requests_say_what_is_wrong() {
        check_error(
            &[0.0; 2],
            &[],
            WidgetSceneError::EulerLength(2),
            "3 numbers",
        );
        check_error(
            &[0.0, f64::NAN, 0.0],
            &[],
            WidgetSceneError::EulerNotFinite { index: 1 },
            "euler_rad[1]",
        );
        check_error(
            &[0.0; 3],
            &[0.0; 13],
            WidgetSceneError::FramesLength(13),
            "12 numbers per frame",
        );
        let mut frames = flat(IDENTITY, [0.0; 3]);
        frames.extend(flat(IDENTITY, [0.0, f64::INFINITY, 0.0]));
        check_error(
            &[0.0; 3],
            &frames,
            WidgetSceneError::FrameNotFinite {
                frame: 1,
                index: 10,
            },
            "frames[22]",
        );
        let many = flat(IDENTITY, [0.0; 3]).repeat(MAX_FRAMES + 1);
        check_error(
            &[0.0; 3],
            &many,
            WidgetSceneError::TooManyFrames(MAX_FRAMES + 1),
            "at most 32",
        );
        let most = flat(IDENTITY, [0.0; 3]).repeat(MAX_FRAMES);
        assert!(WidgetScene::parse(&[0.0; 3], &most).is_ok());
    }

    #[test]
    fn frame_axes_shorten_only_when_frames_crowd() {
        let dh: Vec<f64> = (0..4)
            .flat_map(|k| flat(IDENTITY, [0.25 * f64::from(k), 0.0, 0.0]))
            .collect();
        let scene = WidgetScene::parse(&[0.0; 3], &dh).expect("valid");
        // 0.6 × 0.25 m in f32.
        assert!((scene.frame_axis_length_m() - 0.15).abs() < 1e-6);
        let one = WidgetScene::parse(&[0.0; 3], &flat(IDENTITY, [0.0; 3])).expect("valid");
        assert_eq!(one.frame_axis_length_m(), LONG_AXIS_M);
        // Two frames at one place count as one place.
        let same = flat(IDENTITY, [0.1; 3]).repeat(2);
        let same = WidgetScene::parse(&[0.0; 3], &same).expect("valid");
        assert_eq!(same.frame_axis_length_m(), LONG_AXIS_M);
        let close: Vec<f64> = (0..2)
            .flat_map(|k| flat(IDENTITY, [0.01 * f64::from(k), 0.0, 0.0]))
            .collect();
        let close = WidgetScene::parse(&[0.0; 3], &close).expect("valid");
        assert_eq!(close.frame_axis_length_m(), SHORT_AXIS_M);
    }

    /// Normalised device coordinates of `p` seen by `camera` at `aspect`.
    fn ndc(camera: &OrbitCamera, aspect: f32, p: Vec3) -> Vec3 {
        let c = camera.view_proj(aspect) * Vec4::new(p.x, p.y, p.z, 1.0);
        c.truncate() / c.w
    }

    /// Every frame point and the vehicle's sphere (sampled every 30° of
    /// latitude and longitude) is inside the picture, off its edge by a
    /// little, and the scene fills it: some point is out past 0.6 of the
    /// way from the centre to an edge.
    #[track_caller]
    fn check_framed(scene: &WidgetScene, aspect: f32) {
        let camera = scene.camera(aspect);
        let r = VEHICLE_RADIUS_M;
        let mut points = scene.frame_points();
        for lat in -3..=3 {
            for lon in 0..12 {
                let (lat, lon) = (
                    (lat as f32 * 30.0).to_radians(),
                    (lon as f32 * 30.0).to_radians(),
                );
                points.push(r * Vec3::new(lat.cos() * lon.cos(), lat.cos() * lon.sin(), lat.sin()));
            }
        }
        let mut widest = 0.0f32;
        for p in points {
            let q = ndc(&camera, aspect, p);
            // The margin keeps every point 1/1.1 of the way to the edge.
            assert!(
                q.x.abs() < 0.92 && q.y.abs() < 0.92 && q.z > 0.0 && q.z < 1.0,
                "{p} projects to {q} (aspect {aspect})"
            );
            widest = widest.max(q.x.abs()).max(q.y.abs());
        }
        // The sphere's bound is conservative, and the box's centre is off
        // the sphere's: measured 0.68–0.89 for the scenes below.
        assert!(
            widest > 0.6,
            "the scene fills only {widest} of the half-picture (aspect {aspect})"
        );
    }

    #[test]
    fn the_camera_frames_the_vehicle_and_every_frame() {
        let single = WidgetScene::parse(&[0.3, -0.4, 1.0], &flat(IDENTITY, [0.0; 3])).expect("ok");
        // The DH chain widget: four frames 0.25 m apart along x.
        let dh: Vec<f64> = (0..4)
            .flat_map(|k| flat(IDENTITY, [0.25 * f64::from(k), 0.0, 0.0]))
            .collect();
        let dh = WidgetScene::parse(&[0.0; 3], &dh).expect("ok");
        let far = WidgetScene::parse(&[0.0; 3], &flat(IDENTITY, [-0.5, 0.5, 0.5])).expect("ok");
        for scene in [&single, &dh, &far] {
            for aspect in [320.0 / 260.0, 1.0, 0.5, 3.0] {
                check_framed(scene, aspect);
            }
        }
        // The vehicle alone is in the middle, and fills a good part of the
        // picture: its sphere reaches past a third of the half-height.
        let alone = WidgetScene::parse(&[0.3, -0.4, 1.0], &[]).expect("ok");
        check_framed(&alone, 1.0);
        let camera = alone.camera(1.0);
        let centre = ndc(&camera, 1.0, Vec3::ZERO);
        assert!(centre.x.abs() < 1e-4 && centre.y.abs() < 1e-4, "{centre}");
        let top = ndc(&camera, 1.0, Vec3::Z * VEHICLE_RADIUS_M);
        assert!(top.y > 0.33, "{top}");
        // A scene that reaches further is seen from further away.
        assert!(dh.camera(1.0).distance_m() > single.camera(1.0).distance_m());
        assert!(single.camera(1.0).distance_m() > camera.distance_m());
        // A bad aspect is treated as 1.
        assert_eq!(single.camera(f32::NAN), single.camera(1.0));
    }

    #[test]
    fn the_vehicle_sphere_holds_the_drawn_vehicle() {
        let reach = (crate::render::RotorLayout::DEFAULT_ARM_LENGTH_M
            + crate::render::ROTOR_RADIUS_M)
            .hypot(crate::render::ROTOR_HEIGHT_M);
        assert!(reach <= VEHICLE_RADIUS_M, "{reach}");
    }

    #[test]
    fn render_sizes_are_clamped() {
        assert_eq!(render_size(320, 260, 8192), (320, 260));
        assert_eq!(render_size(0, 0, 8192), (1, 1));
        assert_eq!(render_size(10_000, 300, 8192), (MAX_SIDE_PX, 300));
        assert_eq!(render_size(1500, 300, 1024), (1024, 300));
        assert_eq!(render_size(5, 5, 0), (1, 1));
    }
}
