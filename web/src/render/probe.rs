//! Checks on rendered RGBA images, shared by the native and the browser
//! tests so both assert exactly the same properties.

use super::camera::OrbitCamera;
use super::renderer::BACKGROUND_LINEAR;
use super::scene::SceneInput;
use nalgebra::{Matrix3, Vector3};
use quadlab_core::State;

/// Is this sRGB-encoded pixel the (lit) body orange?
///
/// The body's base colour is linear (0.90, 0.30, 0.02); lit by 35 % ambient
/// plus diffuse light, any face keeps red well above green and green well
/// above blue. The red x axis (no green), the grey grid, the blue and cream
/// rotors and the dark background all fail this test.
pub fn is_body_colour(px: [u8; 4]) -> bool {
    let [r, g, b, _] = px.map(i32::from);
    r >= 110 && r >= g + 40 && g >= b + 35
}

/// Is this sRGB-encoded pixel a lit clockwise rotor (dark blue)? The blue
/// z axes have much more red, the grid is grey.
pub fn is_cw_rotor_colour(px: [u8; 4]) -> bool {
    let [r, g, b, _] = px.map(i32::from);
    r < 40 && b > 80 && b >= g + 30
}

/// Is this sRGB-encoded pixel a lit counter-clockwise rotor (pale cream)?
pub fn is_ccw_rotor_colour(px: [u8; 4]) -> bool {
    let [r, g, b, _] = px.map(i32::from);
    r > 150 && g > 140 && b > 90 && r >= b + 20 && (r - g).abs() < 30
}

/// Is this sRGB-encoded pixel a lit thrust arrow (magenta)? Red and blue
/// both well above green; the body (little blue), the axes, the rotors,
/// the grid, the trail and the ghost all fail.
pub fn is_thrust_colour(px: [u8; 4]) -> bool {
    let [r, g, b, _] = px.map(i32::from);
    r >= 110 && b >= 90 && r >= g + 70 && b >= g + 60 && (r - b).abs() <= 70
}

/// Number of pixels of `rgba` for which `class` holds.
pub fn count_pixels(rgba: &[u8], class: fn([u8; 4]) -> bool) -> usize {
    rgba.chunks_exact(4)
        .filter(|px| class([px[0], px[1], px[2], px[3]]))
        .count()
}

/// Number of pixels that differ by more than `levels` in any colour
/// channel between two images of the same size.
pub fn pixels_changed(a: &[u8], b: &[u8], levels: u8) -> usize {
    a.chunks_exact(4)
        .zip(b.chunks_exact(4))
        .filter(|(p, q)| (0..3).any(|i| p[i].abs_diff(q[i]) > levels))
        .count()
}

/// The background colour as sRGB-encoded bytes.
pub fn background_rgb() -> [u8; 3] {
    BACKGROUND_LINEAR.map(|c| {
        let e = if c <= 0.003_130_8 {
            c * 12.92
        } else {
            1.055 * c.powf(1.0 / 2.4) - 0.055
        };
        (e * 255.0).round().clamp(0.0, 255.0) as u8
    })
}

/// Is this pixel the background, within 4 levels per channel? (Rounding of
/// the clear colour differs a little between sRGB targets and the shader's
/// own encoding.)
pub fn is_background(px: [u8; 4]) -> bool {
    let bg = background_rgb();
    (0..3).all(|i| (i32::from(px[i]) - i32::from(bg[i])).abs() <= 4)
}

fn pixel(rgba: &[u8], width: u32, x: u32, y: u32) -> [u8; 4] {
    let i = ((y * width + x) * 4) as usize;
    match rgba.get(i..i + 4) {
        Some(&[r, g, b, a]) => [r, g, b, a],
        _ => [0; 4],
    }
}

/// Which pixels are body-coloured, row-major.
pub fn body_mask(rgba: &[u8], width: u32, height: u32) -> Vec<bool> {
    (0..height)
        .flat_map(|y| (0..width).map(move |x| (x, y)))
        .map(|(x, y)| is_body_colour(pixel(rgba, width, x, y)))
        .collect()
}

/// Measurements of one image.
#[derive(Clone, Debug, PartialEq)]
pub struct FrameStats {
    /// Number of body-coloured pixels.
    pub body_count: usize,
    /// Mean position of the body pixels \[px\], (x, y) from the top left.
    pub body_centroid: (f32, f32),
    /// Body pixels inside the central third of the image (both axes).
    pub body_in_centre: usize,
    /// Fraction of background pixels in each 8×8 corner patch (top left,
    /// top right, bottom left, bottom right).
    pub corner_background: [f32; 4],
    /// Pixels of the clockwise rotor colour.
    pub cw_rotor_count: usize,
    /// Pixels of the counter-clockwise rotor colour.
    pub ccw_rotor_count: usize,
}

/// Measure one image.
pub fn frame_stats(rgba: &[u8], width: u32, height: u32) -> FrameStats {
    let mask = body_mask(rgba, width, height);
    let (mut n, mut sx, mut sy, mut centre) = (0usize, 0.0f64, 0.0f64, 0usize);
    for (i, _) in mask.iter().enumerate().filter(|(_, b)| **b) {
        let (x, y) = ((i as u32 % width), (i as u32 / width));
        n += 1;
        sx += f64::from(x);
        sy += f64::from(y);
        if (width / 3..2 * width / 3).contains(&x) && (height / 3..2 * height / 3).contains(&y) {
            centre += 1;
        }
    }
    let centroid = if n > 0 {
        ((sx / n as f64) as f32, (sy / n as f64) as f32)
    } else {
        (f32::NAN, f32::NAN)
    };
    let patch = 8.min(width).min(height);
    let corner = |x0: u32, y0: u32| {
        let bg = (y0..y0 + patch)
            .flat_map(|y| (x0..x0 + patch).map(move |x| (x, y)))
            .filter(|&(x, y)| is_background(pixel(rgba, width, x, y)))
            .count();
        bg as f32 / (patch * patch).max(1) as f32
    };
    let count = |class: fn([u8; 4]) -> bool| {
        rgba.chunks_exact(4)
            .filter(|px| class([px[0], px[1], px[2], px[3]]))
            .count()
    };
    FrameStats {
        cw_rotor_count: count(is_cw_rotor_colour),
        ccw_rotor_count: count(is_ccw_rotor_colour),
        body_count: n,
        body_centroid: centroid,
        body_in_centre: centre,
        corner_background: [
            corner(0, 0),
            corner(width - patch, 0),
            corner(0, height - patch),
            corner(width - patch, height - patch),
        ],
    }
}

/// What [`check_hover_and_tilt`] measured.
#[derive(Clone, Debug, PartialEq)]
pub struct PairReport {
    /// The hover image.
    pub hover: FrameStats,
    /// The tilted image.
    pub tilted: FrameStats,
    /// Pixels that are body-coloured in one image and not the other.
    pub body_mask_changed: usize,
    /// Pixels that differ by more than 8 levels in any channel.
    pub pixels_changed: usize,
    /// Distance between the two body centroids \[px\].
    pub centroid_shift_px: f32,
}

/// The acceptance checks of the 3D view, on two renders of the same size
/// with the camera aimed at the vehicle: `hover` (level) and `tilted`
/// (another attitude).
///
/// * hover: at least 0.4 % of the pixels are body orange, at least 80 % of
///   them in the central third, and the centroid is within 10 % of the
///   image size of the centre; both rotor colours (CW blue, CCW cream) show
///   on at least 0.05 % of the pixels each;
/// * both: every 8×8 corner patch is at least 75 % background;
/// * tilted: the body is still visible, and the body pixels moved: the
///   body masks differ in at least 25 % of the hover body pixel count, and
///   at least 1 % of all pixels changed.
pub fn check_hover_and_tilt(
    hover: &[u8],
    tilted: &[u8],
    width: u32,
    height: u32,
) -> Result<PairReport, String> {
    let expected_len = (width * height * 4) as usize;
    if hover.len() != expected_len || tilted.len() != expected_len {
        return Err(format!(
            "image sizes {} and {} bytes, expected {expected_len}",
            hover.len(),
            tilted.len()
        ));
    }
    let n_pixels = (width * height) as usize;
    let a = frame_stats(hover, width, height);
    let b = frame_stats(tilted, width, height);
    let mask_a = body_mask(hover, width, height);
    let mask_b = body_mask(tilted, width, height);
    let body_mask_changed = mask_a.iter().zip(&mask_b).filter(|(x, y)| x != y).count();
    let pixels_changed = pixels_changed(hover, tilted, 8);
    let dx = a.body_centroid.0 - b.body_centroid.0;
    let dy = a.body_centroid.1 - b.body_centroid.1;
    let report = PairReport {
        centroid_shift_px: (dx * dx + dy * dy).sqrt(),
        hover: a,
        tilted: b,
        body_mask_changed,
        pixels_changed,
    };
    let r = &report;
    let fail = |what: &str| Err(format!("{what}; measured: {r:#?}"));

    if r.hover.body_count * 250 < n_pixels {
        return fail("hover: too few body-coloured pixels (< 0.4 %)");
    }
    if r.hover.body_in_centre * 5 < r.hover.body_count * 4 {
        return fail("hover: body pixels are not near the centre (< 80 % in the central third)");
    }
    if r.hover.cw_rotor_count * 2000 < n_pixels || r.hover.ccw_rotor_count * 2000 < n_pixels {
        return fail("hover: a rotor colour (CW blue or CCW cream) is missing");
    }
    let (cx, cy) = r.hover.body_centroid;
    if (cx - width as f32 / 2.0).abs() > 0.1 * width as f32
        || (cy - height as f32 / 2.0).abs() > 0.1 * height as f32
    {
        return fail("hover: body centroid is off-centre by more than 10 %");
    }
    for (name, stats) in [("hover", &r.hover), ("tilted", &r.tilted)] {
        if stats.corner_background.iter().any(|&f| f < 0.75) {
            return fail(&format!("{name}: a corner is not background"));
        }
    }
    if r.tilted.body_count * 1000 < n_pixels {
        return fail("tilted: the body vanished (< 0.1 % body pixels)");
    }
    if r.body_mask_changed * 4 < r.hover.body_count {
        return fail("tilted: body pixels barely moved (< 25 % of the body changed)");
    }
    if r.pixels_changed * 100 < n_pixels {
        return fail("tilted: fewer than 1 % of the pixels changed");
    }
    Ok(report)
}

/// The hover state of the acceptance tests: at rest 1 m up, off the world
/// origin (so the body is not hidden behind the world axes), rotors at
/// 600 rad/s.
pub fn acceptance_hover_state() -> State {
    let mut state = State::at_rest(Default::default(), 600.0);
    state.position.x = 0.3;
    state.position.y = -0.2;
    state.position.z = 1.0;
    state
}

/// The camera of the acceptance tests: aimed at the vehicle from the
/// front-right and above, 1 m away.
pub fn acceptance_camera(state: &State) -> OrbitCamera {
    let p = state.position;
    OrbitCamera::new(
        glam::Vec3::new(p.x as f32, p.y as f32, p.z as f32),
        (-60f32).to_radians(),
        35f32.to_radians(),
        1.0,
    )
}

/// Hover thrust per rotor of the default vehicle \[N\]: 0.468 kg · 9.81
/// m/s² / 4.
pub const DEFAULT_HOVER_THRUST_N: f64 = 0.468 * 9.81 / 4.0;

/// The reference attitude of the acceptance tests' ghost: roll 30°, pitch
/// −15°, yaw 40° \[rad\].
pub fn acceptance_reference_euler_rad() -> [f64; 3] {
    [
        30f64.to_radians(),
        (-15f64).to_radians(),
        40f64.to_radians(),
    ]
}

/// Two extra frames of the acceptance tests beside the vehicle: one
/// axis-aligned, one turned 90° about world z, 0.25 m apart.
pub fn acceptance_frames(state: &State) -> Vec<(Matrix3<f64>, Vector3<f64>)> {
    let p = state.position;
    let turned = Matrix3::new(0.0, -1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0);
    vec![
        (Matrix3::identity(), p + Vector3::new(-0.25, 0.1, -0.2)),
        (turned, p + Vector3::new(-0.25, -0.15, -0.2)),
    ]
}

/// The trail of the acceptance tests: 200 points on a straight line 0.3 m
/// below the vehicle, from its −y side (oldest) to its +y side (newest),
/// 1 cm apart.
pub fn acceptance_trail(state: &State) -> Vec<Vector3<f64>> {
    (0..200)
        .map(|i| state.position + Vector3::new(0.0, -1.0 + 0.01 * f64::from(i), -0.3))
        .collect()
}

/// The images [`check_overlays`] compares: one scene drawn without
/// overlays and with each overlay alone.
pub struct OverlayImages<'a> {
    /// `SceneInput::new(state)`, nothing else.
    pub plain: &'a [u8],
    /// With `thrust_n` at hover.
    pub thrust: &'a [u8],
    /// With the ghost at [`acceptance_reference_euler_rad`].
    pub ghost: &'a [u8],
    /// With [`acceptance_trail`] pushed.
    pub trail: &'a [u8],
    /// With [`acceptance_frames`].
    pub frames: &'a [u8],
}

/// What [`check_overlays`] measured.
#[derive(Clone, Debug, PartialEq)]
pub struct OverlayReport {
    /// Thrust-coloured pixels without and with the arrows.
    pub thrust_pixels: (usize, usize),
    /// Pixels changed (by more than 8 levels) by the ghost, the trail and
    /// the frames, each against the plain image.
    pub changed: [usize; 3],
}

/// The overlay checks shared by the native and the browser tests: the
/// plain picture has no thrust colour and the arrows bring at least 0.1 %
/// of the pixels of it; the ghost changes at least 1 % of the pixels, the
/// trail and the frames at least 0.1 % each.
pub fn check_overlays(
    images: &OverlayImages,
    width: u32,
    height: u32,
) -> Result<OverlayReport, String> {
    let n_pixels = (width * height) as usize;
    let all = [
        images.plain,
        images.thrust,
        images.ghost,
        images.trail,
        images.frames,
    ];
    if all.iter().any(|img| img.len() != n_pixels * 4) {
        return Err(format!("an image is not {width}x{height} RGBA"));
    }
    let report = OverlayReport {
        thrust_pixels: (
            count_pixels(images.plain, is_thrust_colour),
            count_pixels(images.thrust, is_thrust_colour),
        ),
        changed: [images.ghost, images.trail, images.frames]
            .map(|img| pixels_changed(images.plain, img, 8)),
    };
    let r = &report;
    let fail = |what: &str| Err(format!("{what}; measured: {r:?}"));
    if r.thrust_pixels.0 > 0 {
        return fail("the plain picture has thrust-coloured pixels");
    }
    if r.thrust_pixels.1 * 1000 < n_pixels {
        return fail("thrust arrows: fewer than 0.1 % thrust-coloured pixels");
    }
    if r.changed[0] * 100 < n_pixels {
        return fail("ghost: fewer than 1 % of the pixels changed");
    }
    if r.changed[1] * 1000 < n_pixels {
        return fail("trail: fewer than 0.1 % of the pixels changed");
    }
    if r.changed[2] * 1000 < n_pixels {
        return fail("frames: fewer than 0.1 % of the pixels changed");
    }
    Ok(report)
}

/// The acceptance scene with one overlay, for [`OverlayImages`]: `which`
/// is "plain", "thrust", "ghost" or "frames" (the trail is pushed into the
/// renderer, not the scene).
pub fn acceptance_overlay_scene(state: &State, which: &str) -> SceneInput {
    let mut scene = SceneInput::new(*state);
    match which {
        "thrust" => scene.thrust_n = Some([DEFAULT_HOVER_THRUST_N; 4]),
        "ghost" => scene.reference_euler_rad = Some(acceptance_reference_euler_rad()),
        "frames" => scene.frames = acceptance_frames(state),
        _ => {}
    }
    scene
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn colour_classes() {
        // Lit top face, dark side face (sRGB of the base colour × shade).
        assert!(is_body_colour([240, 150, 40, 255]));
        assert!(is_body_colour([160, 100, 25, 255]));
        // Red axis, grid, rotors, background.
        assert!(!is_body_colour([255, 60, 60, 255]));
        assert!(!is_body_colour([97, 97, 100, 255]));
        assert!(!is_body_colour([0, 110, 180, 255]));
        assert!(!is_body_colour([240, 230, 190, 255]));
        // Rotors: CW blue and CCW cream, lit; neither is the z axis or body.
        assert!(is_cw_rotor_colour([0, 115, 180, 255]));
        assert!(!is_cw_rotor_colour([89, 124, 255, 255]));
        assert!(is_ccw_rotor_colour([239, 231, 195, 255]));
        assert!(!is_ccw_rotor_colour([240, 150, 40, 255]));
        assert!(!is_cw_rotor_colour([240, 150, 40, 255]));
        // Thrust magenta, lit at ambient and in full light; none of the
        // other colours of the scene.
        assert!(is_thrust_colour([140, 26, 121, 255]));
        assert!(is_thrust_colour([226, 48, 196, 255]));
        for other in [
            [240, 150, 40, 255],
            [255, 60, 60, 255],
            [89, 124, 255, 255],
            [239, 231, 195, 255],
            [0, 115, 180, 255],
            [97, 97, 100, 255],
            [240, 228, 66, 255],
            [170, 225, 255, 255],
        ] {
            assert!(!is_thrust_colour(other), "{other:?}");
        }
        let [r, g, b] = background_rgb();
        assert!(!is_body_colour([r, g, b, 255]));
        assert!(is_background([r, g, b, 255]));
    }

    #[test]
    fn check_rejects_blank_images() {
        let blank: Vec<u8> = background_rgb()
            .into_iter()
            .chain([255])
            .cycle()
            .take(32 * 32 * 4)
            .collect();
        assert!(check_hover_and_tilt(&blank, &blank, 32, 32).is_err());
    }
}
