//! State the app keeps across reloads (in `localStorage`), as small,
//! versioned text formats. Pure parsing, tested natively; untrusted input
//! (anything may sit in storage) is validated and rejected as a whole.

use crate::render::OrbitCamera;

/// The storage key of the 3D view's camera; the `v1` is the format version.
pub const CAMERA_KEY: &str = "quadlab.view3d.camera.v1";

/// `yaw_rad,pitch_rad,distance_m,target_x_m,target_y_m,target_z_m`.
pub fn camera_to_string(camera: &OrbitCamera) -> String {
    let t = camera.target();
    format!(
        "{},{},{},{},{},{}",
        camera.yaw_rad(),
        camera.pitch_rad(),
        camera.distance_m(),
        t.x,
        t.y,
        t.z
    )
}

/// Parse [`camera_to_string`]'s format; `None` unless it is exactly six
/// finite numbers. The camera's own limits (pitch, distance) then apply.
pub fn camera_from_str(text: &str) -> Option<OrbitCamera> {
    let mut v = [0f32; 6];
    let mut parts = text.split(',');
    for slot in &mut v {
        let x: f32 = parts.next()?.trim().parse().ok()?;
        if !x.is_finite() {
            return None;
        }
        *slot = x;
    }
    if parts.next().is_some() {
        return None;
    }
    Some(OrbitCamera::new(
        glam::Vec3::new(v[3], v[4], v[5]),
        v[0],
        v[1],
        v[2],
    ))
}

/// The storage key of the 3D view's follow mode (`"1"` follows the vehicle,
/// `"0"` keeps the camera fixed); the `v1` is the format version.
pub const FOLLOW_KEY: &str = "quadlab.view3d.follow.v1";

/// [`FOLLOW_KEY`]'s format.
pub fn follow_to_string(follow: bool) -> &'static str {
    if follow { "1" } else { "0" }
}

/// Parse [`follow_to_string`]'s format; `None` for anything else.
pub fn follow_from_str(text: &str) -> Option<bool> {
    match text {
        "1" => Some(true),
        "0" => Some(false),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn follow_round_trips_and_rejects_anything_else() {
        for follow in [true, false] {
            assert_eq!(follow_from_str(follow_to_string(follow)), Some(follow));
        }
        for bad in ["", "true", "2", " 1", "<b>"] {
            assert_eq!(follow_from_str(bad), None, "{bad}");
        }
    }

    #[test]
    fn camera_round_trips() {
        let mut cam = OrbitCamera::default();
        cam.orbit(120.0, -40.0);
        cam.zoom(1.7);
        cam.pan(15.0, 5.0);
        let back = camera_from_str(&camera_to_string(&cam));
        assert_eq!(back, Some(cam));
    }

    #[test]
    fn rejects_anything_else() {
        for bad in [
            "",
            "1,2,3",
            "1,2,3,4,5,6,7",
            "1,2,3,4,5,x",
            "NaN,0,1,0,0,0",
            "inf,0,1,0,0,0",
            "<script>,0,1,0,0,0",
        ] {
            assert_eq!(camera_from_str(bad), None, "{bad}");
        }
    }

    #[test]
    fn stored_values_obey_the_camera_limits() {
        let cam = camera_from_str("0,10,1e9,0,0,1").expect("six finite numbers");
        assert!(cam.pitch_rad() <= OrbitCamera::MAX_PITCH_RAD);
        assert!(cam.distance_m() <= OrbitCamera::MAX_DISTANCE_M);
    }
}
