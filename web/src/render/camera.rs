//! An orbit camera around a target point, z up. Pure maths: the app wires
//! mouse, touch and keyboard events to [`OrbitCamera::orbit`],
//! [`OrbitCamera::pan`], [`OrbitCamera::zoom`] and [`OrbitCamera::step`].
//!
//! Follow mode ([`OrbitCamera::set_follow`]): each [`OrbitCamera::track`]
//! puts the target exactly on the vehicle (plus any pan made while
//! following), with no smoothing, so the vehicle stays on the same pixel
//! however fast it moves. Out of follow mode `track` does nothing and the
//! camera stays where it is.

use core::f32::consts::{FRAC_PI_2, PI, TAU};
use glam::{Mat4, Vec3};

/// One keyboard step of the camera (e.g. arrow keys, `+`/`-`, shift+arrows).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CameraStep {
    /// Orbit left (the camera moves left around the target).
    OrbitLeft,
    /// Orbit right.
    OrbitRight,
    /// Orbit up (look more from above).
    OrbitUp,
    /// Orbit down.
    OrbitDown,
    /// Move closer.
    ZoomIn,
    /// Move away.
    ZoomOut,
    /// Pan the target left on screen.
    PanLeft,
    /// Pan the target right on screen.
    PanRight,
    /// Pan the target up on screen.
    PanUp,
    /// Pan the target down on screen.
    PanDown,
    /// Switch follow mode on or off ([`OrbitCamera::toggle_follow`]).
    ToggleFollow,
}

/// A camera on a sphere around `target`: `yaw` about world +z, `pitch`
/// above the x-y plane, `distance` from the target.
///
/// The invariants (pitch within ±[`OrbitCamera::MAX_PITCH_RAD`], distance
/// within [`OrbitCamera::MIN_DISTANCE_M`]…[`OrbitCamera::MAX_DISTANCE_M`],
/// all finite) are kept by every method, so the fields are private.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OrbitCamera {
    target: Vec3,
    yaw_rad: f32,
    pitch_rad: f32,
    distance_m: f32,
    /// Follow mode: [`OrbitCamera::track`] moves the target.
    follow: bool,
    /// Target minus vehicle position while following \[m\]: the pans made
    /// in follow mode.
    follow_offset: Vec3,
}

impl OrbitCamera {
    /// Largest |pitch| \[rad\] (default: 89°), short of the pole where the
    /// z-up look-at would flip.
    pub const MAX_PITCH_RAD: f32 = 89.0 * PI / 180.0;
    /// Closest distance to the target \[m\] (default: 0.2).
    pub const MIN_DISTANCE_M: f32 = 0.2;
    /// Farthest distance from the target \[m\] (default: 50).
    pub const MAX_DISTANCE_M: f32 = 50.0;
    /// Vertical field of view \[rad\] (default: 45°).
    pub const FOV_Y_RAD: f32 = PI / 4.0;
    /// Orbit per pixel of drag [rad/px] (default: 0.005).
    pub const ORBIT_RAD_PER_PX: f32 = 0.005;
    /// Orbit per keyboard step \[rad\] (default: 5°).
    pub const ORBIT_STEP_RAD: f32 = 5.0 * PI / 180.0;
    /// Zoom factor per keyboard step (default: 1.1).
    pub const ZOOM_STEP: f32 = 1.1;
    /// Pan per keyboard step, in pixels of drag (default: 20).
    pub const PAN_STEP_PX: f32 = 20.0;
    /// Viewport height in pixels that [`OrbitCamera::pan`] assumes when
    /// mapping pixels to metres (default: 600).
    pub const PAN_REFERENCE_HEIGHT_PX: f32 = 600.0;

    /// A camera looking at `target` \[m\] from `distance_m` \[m\], `yaw_rad`
    /// about world +z (0 looks along −x, from the +x side) and `pitch_rad`
    /// above the horizon, not following. Out-of-range or non-finite values
    /// are clamped or replaced by the defaults.
    pub fn new(target: Vec3, yaw_rad: f32, pitch_rad: f32, distance_m: f32) -> Self {
        let d = Self::default();
        let mut cam = Self {
            target: if target.is_finite() { target } else { d.target },
            yaw_rad: if yaw_rad.is_finite() {
                yaw_rad
            } else {
                d.yaw_rad
            },
            pitch_rad: if pitch_rad.is_finite() {
                pitch_rad
            } else {
                d.pitch_rad
            },
            distance_m: if distance_m.is_finite() {
                distance_m
            } else {
                d.distance_m
            },
            follow: false,
            follow_offset: Vec3::ZERO,
        };
        cam.normalise();
        cam
    }

    fn normalise(&mut self) {
        self.pitch_rad = self
            .pitch_rad
            .clamp(-Self::MAX_PITCH_RAD, Self::MAX_PITCH_RAD);
        self.yaw_rad = self.yaw_rad.rem_euclid(TAU);
        self.distance_m = self
            .distance_m
            .clamp(Self::MIN_DISTANCE_M, Self::MAX_DISTANCE_M);
    }

    /// The point looked at, world frame \[m\].
    pub fn target(&self) -> Vec3 {
        self.target
    }

    /// Yaw about world +z, in 0…2π \[rad\].
    pub fn yaw_rad(&self) -> f32 {
        self.yaw_rad
    }

    /// Pitch above the horizon \[rad\].
    pub fn pitch_rad(&self) -> f32 {
        self.pitch_rad
    }

    /// Distance from the target \[m\].
    pub fn distance_m(&self) -> f32 {
        self.distance_m
    }

    /// Move the target to `target` \[m\]; a non-finite target is ignored.
    /// In follow mode the next [`OrbitCamera::track`] moves it back onto
    /// the vehicle.
    pub fn set_target(&mut self, target: Vec3) {
        if target.is_finite() {
            self.target = target;
        }
    }

    /// Is follow mode on? (default: off)
    pub fn follow(&self) -> bool {
        self.follow
    }

    /// Switch follow mode on or off. Switching it on forgets earlier pans,
    /// so the next [`OrbitCamera::track`] centres the vehicle; switching
    /// it off leaves the camera where it is.
    pub fn set_follow(&mut self, follow: bool) {
        if follow && !self.follow {
            self.follow_offset = Vec3::ZERO;
        }
        self.follow = follow;
    }

    /// Switch follow mode over (for a key or a button).
    pub fn toggle_follow(&mut self) {
        self.set_follow(!self.follow);
    }

    /// In follow mode, put the target on `vehicle_position_m` (world frame
    /// \[m\]) plus the pans made while following, exactly (no smoothing);
    /// otherwise do nothing. Call it once per frame before
    /// `Renderer::update`. A non-finite position is ignored.
    pub fn track(&mut self, vehicle_position_m: Vec3) {
        let target = vehicle_position_m + self.follow_offset;
        if self.follow && target.is_finite() {
            self.target = target;
        }
    }

    /// The camera position, world frame \[m\].
    pub fn eye(&self) -> Vec3 {
        let (sy, cy) = self.yaw_rad.sin_cos();
        let (sp, cp) = self.pitch_rad.sin_cos();
        self.target + self.distance_m * Vec3::new(cp * cy, cp * sy, sp)
    }

    /// Orbit by a mouse/touch drag of `dx_px`, `dy_px` pixels: dragging
    /// right turns the scene right, dragging down looks more from above.
    pub fn orbit(&mut self, dx_px: f32, dy_px: f32) {
        if !(dx_px.is_finite() && dy_px.is_finite()) {
            return;
        }
        self.yaw_rad -= dx_px * Self::ORBIT_RAD_PER_PX;
        self.pitch_rad += dy_px * Self::ORBIT_RAD_PER_PX;
        self.normalise();
    }

    /// Multiply the distance by `factor` (< 1 moves closer), e.g.
    /// `1.1f32.powf(wheel_delta_y / 100.0)`. Non-positive or non-finite
    /// factors are ignored.
    pub fn zoom(&mut self, factor: f32) {
        if factor.is_finite() && factor > 0.0 {
            self.distance_m *= factor;
            self.normalise();
        }
    }

    /// Pan by a drag of `dx_px`, `dy_px` pixels: the target moves in the
    /// screen plane so that the scene follows the pointer. One pixel is
    /// `distance · 2·tan(fov/2) / PAN_REFERENCE_HEIGHT_PX` metres.
    pub fn pan(&mut self, dx_px: f32, dy_px: f32) {
        if !(dx_px.is_finite() && dy_px.is_finite()) {
            return;
        }
        let forward = (self.target - self.eye()).normalize_or_zero();
        let right = forward.cross(Vec3::Z).normalize_or_zero();
        let up = right.cross(forward);
        let m_per_px =
            self.distance_m * 2.0 * (Self::FOV_Y_RAD / 2.0).tan() / Self::PAN_REFERENCE_HEIGHT_PX;
        let shift = (-dx_px * right + dy_px * up) * m_per_px;
        self.target += shift;
        if self.follow {
            self.follow_offset += shift;
        }
    }

    /// One keyboard step.
    pub fn step(&mut self, step: CameraStep) {
        let orbit_px = Self::ORBIT_STEP_RAD / Self::ORBIT_RAD_PER_PX;
        let pan_px = Self::PAN_STEP_PX;
        match step {
            CameraStep::OrbitLeft => self.orbit(-orbit_px, 0.0),
            CameraStep::OrbitRight => self.orbit(orbit_px, 0.0),
            CameraStep::OrbitUp => self.orbit(0.0, orbit_px),
            CameraStep::OrbitDown => self.orbit(0.0, -orbit_px),
            CameraStep::ZoomIn => self.zoom(1.0 / Self::ZOOM_STEP),
            CameraStep::ZoomOut => self.zoom(Self::ZOOM_STEP),
            CameraStep::PanLeft => self.pan(pan_px, 0.0),
            CameraStep::PanRight => self.pan(-pan_px, 0.0),
            CameraStep::PanUp => self.pan(0.0, pan_px),
            CameraStep::PanDown => self.pan(0.0, -pan_px),
            CameraStep::ToggleFollow => self.toggle_follow(),
        }
    }

    /// World → clip transform for a viewport of `aspect` = width / height
    /// (wgpu clip space, depth 0…1). A non-finite or non-positive aspect
    /// is treated as 1.
    pub fn view_proj(&self, aspect: f32) -> Mat4 {
        let aspect = if aspect.is_finite() && aspect > 0.0 {
            aspect
        } else {
            1.0
        };
        let near = (self.distance_m * 0.01).max(0.005);
        let far = self.distance_m * 4.0 + 20.0;
        let view = glam::camera::rh::view::look_at_mat4(self.eye(), self.target, Vec3::Z);
        // wgpu's clip space is DirectX's: depth 0…1, y up.
        let proj = glam::camera::rh::proj::directx::perspective(Self::FOV_Y_RAD, aspect, near, far);
        proj * view
    }
}

impl Default for OrbitCamera {
    /// Target at (0, 0, 0), yaw −60° (from the front-right), pitch 25°,
    /// distance 1.5 m.
    fn default() -> Self {
        Self {
            target: Vec3::ZERO,
            yaw_rad: (-60.0f32).to_radians().rem_euclid(TAU),
            pitch_rad: 25.0f32.to_radians(),
            distance_m: 1.5,
            follow: false,
            follow_offset: Vec3::ZERO,
        }
    }
}

// Keep the `FRAC_PI_2` bound visible: the clamp must stay short of it.
const _: () = assert!(OrbitCamera::MAX_PITCH_RAD < FRAC_PI_2);

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec4;

    // f32 maths on values of order 1–10: a few hundred ulp at most.
    const EPS: f32 = 1e-4;

    #[track_caller]
    fn check_close(a: Vec3, b: Vec3) {
        assert!((a - b).length() < EPS, "{a} != {b}");
    }

    fn project(cam: &OrbitCamera, p: Vec3) -> Vec3 {
        let c = cam.view_proj(1.0) * Vec4::new(p.x, p.y, p.z, 1.0);
        c.truncate() / c.w
    }

    #[test]
    fn target_projects_to_screen_centre() {
        let cam = OrbitCamera::new(Vec3::new(1.0, 2.0, 3.0), 0.7, 0.3, 4.0);
        let ndc = project(&cam, cam.target());
        assert!(ndc.x.abs() < EPS && ndc.y.abs() < EPS, "{ndc}");
        assert!(ndc.z > 0.0 && ndc.z < 1.0, "depth in 0..1: {}", ndc.z);
    }

    #[test]
    fn eye_is_at_distance_and_pitch() {
        let cam = OrbitCamera::new(Vec3::ZERO, 0.0, 30f32.to_radians(), 2.0);
        check_close(
            cam.eye(),
            Vec3::new(2.0 * 30f32.to_radians().cos(), 0.0, 1.0),
        );
    }

    #[test]
    fn world_up_is_screen_up() {
        let cam = OrbitCamera::new(Vec3::ZERO, 1.0, 0.2, 3.0);
        assert!(project(&cam, Vec3::new(0.0, 0.0, 0.5)).y > 0.1);
    }

    #[test]
    fn pitch_is_clamped() {
        let mut cam = OrbitCamera::default();
        cam.orbit(0.0, 1.0e6);
        assert_eq!(cam.pitch_rad(), OrbitCamera::MAX_PITCH_RAD);
        cam.orbit(0.0, -1.0e7);
        assert_eq!(cam.pitch_rad(), -OrbitCamera::MAX_PITCH_RAD);
        // Still a valid projection at the clamp.
        assert!(cam.view_proj(1.5).is_finite());
    }

    #[test]
    fn zoom_multiplies_and_clamps_distance() {
        let mut cam = OrbitCamera::new(Vec3::ZERO, 0.0, 0.0, 2.0);
        cam.zoom(0.5);
        assert!((cam.distance_m() - 1.0).abs() < EPS);
        cam.zoom(1.0e-6);
        assert_eq!(cam.distance_m(), OrbitCamera::MIN_DISTANCE_M);
        cam.zoom(1.0e9);
        assert_eq!(cam.distance_m(), OrbitCamera::MAX_DISTANCE_M);
        cam.zoom(-1.0);
        cam.zoom(f32::NAN);
        assert_eq!(cam.distance_m(), OrbitCamera::MAX_DISTANCE_M);
    }

    #[test]
    fn orbit_right_turns_yaw_and_keeps_distance() {
        let mut cam = OrbitCamera::new(Vec3::ZERO, 1.0, 0.2, 3.0);
        cam.orbit(100.0, 0.0);
        assert!((cam.yaw_rad() - (1.0 - 0.5)).abs() < EPS);
        assert!((cam.eye().length() - 3.0).abs() < EPS);
    }

    #[test]
    fn pan_moves_target_in_screen_plane() {
        let mut cam = OrbitCamera::new(Vec3::ZERO, 0.0, 0.0, 2.0);
        // Eye on +x looking at −x; screen right is world +y. Dragging left
        // moves the scene left, so the target moves right.
        cam.pan(-60.0, 0.0);
        let t = cam.target();
        assert!(t.y > 1e-3 && t.x.abs() < EPS && t.z.abs() < EPS, "{t}");
        // The target stays at the screen centre and the eye follows it.
        assert!((cam.eye() - t).length() - 2.0 < EPS);
        // Dragging up (screen y decreases) moves the target down.
        cam.pan(0.0, -60.0);
        assert!(cam.target().z < -1e-3);
    }

    #[test]
    fn keyboard_steps_are_inverse_pairs() {
        let start = OrbitCamera::new(Vec3::new(0.0, 0.0, 1.0), 0.5, 0.3, 2.0);
        let pairs = [
            (CameraStep::OrbitLeft, CameraStep::OrbitRight),
            (CameraStep::OrbitUp, CameraStep::OrbitDown),
            (CameraStep::ZoomIn, CameraStep::ZoomOut),
            (CameraStep::PanLeft, CameraStep::PanRight),
            (CameraStep::PanUp, CameraStep::PanDown),
        ];
        for (a, b) in pairs {
            let mut cam = start;
            cam.step(a);
            assert_ne!(cam, start, "{a:?} did nothing");
            cam.step(b);
            check_close(cam.eye(), start.eye());
            check_close(cam.target(), start.target());
        }
    }

    #[test]
    fn follow_keeps_the_vehicle_centred_and_fixed_does_not() {
        let start = OrbitCamera::new(Vec3::new(0.0, 0.0, 1.0), 0.5, 0.3, 2.0);
        let path = [
            Vec3::new(0.0, 0.0, 1.0),
            Vec3::new(0.4, -0.3, 1.2),
            Vec3::new(-2.0, 1.5, 3.0),
        ];
        let mut fixed = start;
        let mut following = start;
        following.set_follow(true);
        assert!(following.follow() && !fixed.follow());
        for p in path {
            fixed.track(p);
            following.track(p);
            let ndc = project(&following, p);
            assert!(ndc.x.abs() < EPS && ndc.y.abs() < EPS, "{p}: {ndc}");
            // Orbit and zoom keep it centred too.
            following.orbit(30.0, 5.0);
            following.zoom(0.9);
            following.track(p);
            let ndc = project(&following, p);
            assert!(ndc.x.abs() < EPS && ndc.y.abs() < EPS, "{p}: {ndc}");
        }
        // The fixed camera did not move, so the last point is off-centre.
        assert_eq!(fixed, start);
        let ndc = project(&fixed, path[2]);
        assert!(ndc.x.abs() + ndc.y.abs() > 0.1, "{ndc}");
    }

    #[test]
    fn follow_keeps_pans_until_switched_on_again_and_stops_in_place() {
        let mut cam = OrbitCamera::new(Vec3::ZERO, 0.0, 0.0, 2.0);
        cam.step(CameraStep::ToggleFollow);
        assert!(cam.follow());
        cam.track(Vec3::new(1.0, 0.0, 0.0));
        cam.pan(-60.0, 0.0);
        let offset = cam.target() - Vec3::new(1.0, 0.0, 0.0);
        assert!(offset.length() > 1e-3);
        cam.track(Vec3::new(2.0, 0.0, 0.0));
        check_close(cam.target(), Vec3::new(2.0, 0.0, 0.0) + offset);
        // Off: the camera stays where it is, whatever the vehicle does.
        cam.set_follow(false);
        let here = cam.target();
        cam.track(Vec3::new(5.0, 5.0, 5.0));
        assert_eq!(cam.target(), here);
        // On again: pans are forgotten and the vehicle is centred.
        cam.set_follow(true);
        cam.track(Vec3::new(3.0, 0.0, 0.0));
        check_close(cam.target(), Vec3::new(3.0, 0.0, 0.0));
        // A NaN position is ignored.
        cam.track(Vec3::NAN);
        check_close(cam.target(), Vec3::new(3.0, 0.0, 0.0));
    }

    #[test]
    fn bad_input_is_ignored() {
        let mut cam = OrbitCamera::new(Vec3::NAN, f32::NAN, f32::INFINITY, f32::NAN);
        assert!(cam.eye().is_finite());
        cam.orbit(f32::NAN, 1.0);
        cam.pan(f32::INFINITY, 0.0);
        cam.set_target(Vec3::NAN);
        assert!(cam.view_proj(f32::NAN).is_finite());
        assert!(cam.view_proj(0.0).is_finite());
    }
}
