//! The 3D view rendered offscreen on a native adapter (lavapipe in CI):
//! the body is where it should be, the background is around it, and a
//! change of attitude moves the body's pixels. The browser test
//! (`web/tests/render_web.rs`) makes the same checks through the same
//! `probe::check_hover_and_tilt`.

// Test code: a failed set-up or check should stop the test loudly.
#![allow(clippy::expect_used, clippy::panic)]

use quadlab_core::State;
use quadlab_core::nalgebra;
use quadlab_web::render::{
    HeadlessGpu, OrbitCamera, Renderer, SceneInput, Spin, glam, init_headless, probe,
    render_to_rgba, wgpu,
};

const WIDTH: u32 = 256;
const HEIGHT: u32 = 192;

fn gpu() -> HeadlessGpu {
    let gpu = pollster::block_on(init_headless()).expect("a Vulkan or GL adapter (lavapipe?)");
    println!("render test adapter: {}", gpu.describe());
    gpu
}

fn hover_state() -> State {
    probe::acceptance_hover_state()
}

fn camera_on(state: &State) -> OrbitCamera {
    probe::acceptance_camera(state)
}

fn render(gpu: &HeadlessGpu, renderer: &mut Renderer, state: &State) -> Vec<u8> {
    renderer.update(
        &gpu.queue,
        &SceneInput::new(*state),
        &camera_on(state),
        1.0 / 60.0,
    );
    pollster::block_on(render_to_rgba(
        &gpu.device,
        &gpu.queue,
        renderer,
        WIDTH,
        HEIGHT,
    ))
    .expect("offscreen render")
}

/// Write `rgba` as a binary PPM into `$QUADLAB_RENDER_DUMP/<name>.ppm`
/// when that variable is set (to look at the pictures by hand).
fn dump(name: &str, rgba: &[u8]) {
    let Some(dir) = std::env::var_os("QUADLAB_RENDER_DUMP") else {
        return;
    };
    let mut ppm = format!("P6 {WIDTH} {HEIGHT} 255\n").into_bytes();
    for px in rgba.chunks_exact(4) {
        ppm.extend_from_slice(&px[..3]);
    }
    let path = std::path::Path::new(&dir).join(format!("{name}.ppm"));
    std::fs::write(&path, ppm).expect("write dump");
    println!("wrote {}", path.display());
}

fn check_formats(format: wgpu::TextureFormat) {
    let gpu = gpu();
    let mut renderer = Renderer::init(&gpu.device, &gpu.queue, format, WIDTH, HEIGHT);
    let hover = hover_state();
    let mut tilted = hover;
    tilted.euler.x = 30f64.to_radians(); // roll
    tilted.euler.y = 20f64.to_radians(); // pitch

    let hover_rgba = render(&gpu, &mut renderer, &hover);
    let tilted_rgba = render(&gpu, &mut renderer, &tilted);
    dump(&format!("hover-{format:?}"), &hover_rgba);
    dump(&format!("tilted-{format:?}"), &tilted_rgba);

    match probe::check_hover_and_tilt(&hover_rgba, &tilted_rgba, WIDTH, HEIGHT) {
        Ok(report) => println!("{format:?}: {report:?}"),
        Err(e) => panic!("{format:?}: {e}"),
    }
}

#[test]
fn hover_and_tilt_render_offscreen_srgb() {
    check_formats(wgpu::TextureFormat::Rgba8UnormSrgb);
}

/// WebGPU canvases are usually `Bgra8Unorm` (no sRGB): the shader encodes,
/// read-back swizzles, and the same checks must hold.
#[test]
fn hover_and_tilt_render_offscreen_bgra_unorm() {
    check_formats(wgpu::TextureFormat::Bgra8Unorm);
}

#[test]
fn rotors_turn_their_own_way_at_a_capped_rate() {
    let gpu = gpu();
    let mut renderer = Renderer::init(
        &gpu.device,
        &gpu.queue,
        wgpu::TextureFormat::Rgba8UnormSrgb,
        WIDTH,
        HEIGHT,
    );
    let scene = SceneInput::new(hover_state());
    let camera = camera_on(&scene.state);
    renderer.update(&gpu.queue, &scene, &camera, 0.0);
    let before = renderer.rotor_angles_rad();
    let dt = 0.02;
    renderer.update(&gpu.queue, &scene, &camera, dt);
    let after = renderer.rotor_angles_rad();
    let rate = quadlab_web::render::visual_rotor_rate(600.0);
    for (i, rotor) in scene.layout.rotors.iter().enumerate() {
        // Signed change, unwrapped around 0/2π.
        let mut d = after[i] - before[i];
        if d > core::f32::consts::PI {
            d -= core::f32::consts::TAU;
        } else if d < -core::f32::consts::PI {
            d += core::f32::consts::TAU;
        }
        let expected = rotor.spin.sign() * rate * dt;
        // One f32 addition and a rem_euclid: rounding only.
        assert!((d - expected).abs() < 1e-5, "rotor {i}: {d} vs {expected}");
        match rotor.spin {
            Spin::Ccw => assert!(d > 0.0),
            Spin::Cw => assert!(d < 0.0),
        }
    }
    // A turning rotor changes the picture.
    let a = pollster::block_on(render_to_rgba(
        &gpu.device,
        &gpu.queue,
        &renderer,
        WIDTH,
        HEIGHT,
    ))
    .expect("render");
    renderer.update(&gpu.queue, &scene, &camera, 0.05);
    let b = pollster::block_on(render_to_rgba(
        &gpu.device,
        &gpu.queue,
        &renderer,
        WIDTH,
        HEIGHT,
    ))
    .expect("render");
    let changed = a
        .chunks_exact(4)
        .zip(b.chunks_exact(4))
        .filter(|(p, q)| p != q)
        .count();
    assert!(
        changed > 50,
        "only {changed} pixels changed as the rotors turned"
    );
}

#[test]
fn wrong_size_is_an_error_not_a_panic() {
    let gpu = gpu();
    let renderer = Renderer::init(
        &gpu.device,
        &gpu.queue,
        wgpu::TextureFormat::Rgba8UnormSrgb,
        WIDTH,
        HEIGHT,
    );
    let result = pollster::block_on(render_to_rgba(
        &gpu.device,
        &gpu.queue,
        &renderer,
        WIDTH + 1,
        HEIGHT,
    ));
    assert!(matches!(
        result,
        Err(quadlab_web::render::RenderError::SizeMismatch { .. })
    ));
}

/// The camera maths and the renderer agree: with the camera aimed away
/// from the vehicle, the body's pixels sit where `OrbitCamera::view_proj`
/// projects the vehicle position.
#[test]
fn body_is_drawn_where_the_camera_projects_it() {
    let gpu = gpu();
    let mut renderer = Renderer::init(
        &gpu.device,
        &gpu.queue,
        wgpu::TextureFormat::Rgba8UnormSrgb,
        WIDTH,
        HEIGHT,
    );
    let state = hover_state();
    let p = glam::Vec3::new(
        state.position.x as f32,
        state.position.y as f32,
        state.position.z as f32,
    );
    let mut camera = OrbitCamera::new(
        p + glam::Vec3::new(0.1, 0.3, 0.1),
        20f32.to_radians(),
        30f32.to_radians(),
        1.2,
    );
    camera.orbit(40.0, 0.0);
    renderer.update(&gpu.queue, &SceneInput::new(state), &camera, 0.0);
    let rgba = pollster::block_on(render_to_rgba(
        &gpu.device,
        &gpu.queue,
        &renderer,
        WIDTH,
        HEIGHT,
    ))
    .expect("render");
    dump("projection", &rgba);

    let clip = camera.view_proj(WIDTH as f32 / HEIGHT as f32) * p.extend(1.0);
    let ndc = clip.truncate() / clip.w;
    let expected = (
        (ndc.x + 1.0) / 2.0 * WIDTH as f32,
        (1.0 - ndc.y) / 2.0 * HEIGHT as f32,
    );
    let stats = probe::frame_stats(&rgba, WIDTH, HEIGHT);
    let (cx, cy) = stats.body_centroid;
    let off_centre = (expected.0 - WIDTH as f32 / 2.0).hypot(expected.1 - HEIGHT as f32 / 2.0);
    let error = (cx - expected.0).hypot(cy - expected.1);
    println!(
        "projected {expected:?}, drawn {:?}, error {error} px",
        stats.body_centroid
    );
    // The aim is off by tens of pixels, so the check is not trivially met
    // at the centre.
    assert!(off_centre > 20.0, "camera aim too close to the vehicle");
    assert!(stats.body_count > 200, "body not visible: {stats:?}");
    // The centroid of the visible faces is not the body origin: the nose
    // and the lit side faces shift it by a few pixels at this scale
    // (≈ 250 px/m, body 0.15 m long).
    assert!(error < 6.0, "body drawn {error} px from its projection");
}

/// Another rotor layout re-shapes the arms (same buffer size), and a
/// non-finite state keeps the last pose instead of failing.
#[test]
fn layout_changes_and_bad_states_are_drawn_safely() {
    let gpu = gpu();
    let mut renderer = Renderer::init(
        &gpu.device,
        &gpu.queue,
        wgpu::TextureFormat::Rgba8UnormSrgb,
        WIDTH,
        HEIGHT,
    );
    let state = hover_state();
    let camera = camera_on(&state);
    let frame = |renderer: &Renderer| {
        pollster::block_on(render_to_rgba(
            &gpu.device,
            &gpu.queue,
            renderer,
            WIDTH,
            HEIGHT,
        ))
        .expect("render")
    };
    let default_scene = SceneInput::new(state);
    renderer.update(&gpu.queue, &default_scene, &camera, 0.0);
    let default_rgba = frame(&renderer);

    let mut wide = default_scene;
    wide.layout = quadlab_web::render::RotorLayout::x_layout(0.32);
    renderer.update(&gpu.queue, &wide, &camera, 0.0);
    let wide_rgba = frame(&renderer);
    let changed = default_rgba
        .chunks_exact(4)
        .zip(wide_rgba.chunks_exact(4))
        .filter(|(p, q)| p != q)
        .count();
    assert!(changed > 200, "longer arms changed only {changed} pixels");

    let mut broken = wide;
    broken.state.euler.x = f64::NAN;
    broken.state.position.z = f64::INFINITY;
    renderer.update(&gpu.queue, &broken, &camera, 0.0);
    assert_eq!(
        frame(&renderer),
        wide_rgba,
        "a NaN state must keep the last pose"
    );
}

fn frame(gpu: &HeadlessGpu, renderer: &Renderer) -> Vec<u8> {
    pollster::block_on(render_to_rgba(
        &gpu.device,
        &gpu.queue,
        renderer,
        WIDTH,
        HEIGHT,
    ))
    .expect("offscreen render")
}

fn srgb_renderer(gpu: &HeadlessGpu) -> Renderer {
    Renderer::init(
        &gpu.device,
        &gpu.queue,
        wgpu::TextureFormat::Rgba8UnormSrgb,
        WIDTH,
        HEIGHT,
    )
}

fn draw(
    gpu: &HeadlessGpu,
    renderer: &mut Renderer,
    scene: &SceneInput,
    camera: &OrbitCamera,
) -> Vec<u8> {
    renderer.update(&gpu.queue, scene, camera, 0.0);
    frame(gpu, renderer)
}

/// The highest image row (smallest y) holding a pixel of `class`.
fn top_row(rgba: &[u8], class: fn([u8; 4]) -> bool) -> Option<u32> {
    rgba.chunks_exact(4)
        .position(|px| class([px[0], px[1], px[2], px[3]]))
        .map(|i| i as u32 / WIDTH)
}

/// The five acceptance images of `probe::check_overlays`, on `format`.
fn overlay_images(format: wgpu::TextureFormat) -> [Vec<u8>; 5] {
    let gpu = gpu();
    let mut renderer = Renderer::init(&gpu.device, &gpu.queue, format, WIDTH, HEIGHT);
    let state = hover_state();
    let camera = camera_on(&state);
    let mut draw_which = |which: &str| {
        draw(
            &gpu,
            &mut renderer,
            &probe::acceptance_overlay_scene(&state, which),
            &camera,
        )
    };
    let plain = draw_which("plain");
    let thrust = draw_which("thrust");
    let ghost = draw_which("ghost");
    let frames = draw_which("frames");
    for p in probe::acceptance_trail(&state) {
        renderer.push_trail(&p);
    }
    let trail = draw(
        &gpu,
        &mut renderer,
        &probe::acceptance_overlay_scene(&state, "plain"),
        &camera,
    );
    for (name, img) in [
        ("overlay-plain", &plain),
        ("overlay-thrust", &thrust),
        ("overlay-ghost", &ghost),
        ("overlay-frames", &frames),
        ("overlay-trail", &trail),
    ] {
        dump(&format!("{name}-{format:?}"), img);
    }
    [plain, thrust, ghost, trail, frames]
}

/// The same overlay checks as the browser test, on both kinds of target.
#[test]
fn overlays_render_offscreen() {
    for format in [
        wgpu::TextureFormat::Rgba8UnormSrgb,
        wgpu::TextureFormat::Bgra8Unorm,
    ] {
        let [plain, thrust, ghost, trail, frames] = overlay_images(format);
        let images = probe::OverlayImages {
            plain: &plain,
            thrust: &thrust,
            ghost: &ghost,
            trail: &trail,
            frames: &frames,
        };
        match probe::check_overlays(&images, WIDTH, HEIGHT) {
            Ok(report) => println!("{format:?}: {report:?}"),
            Err(e) => panic!("{format:?}: {e}"),
        }
    }
}

/// Thrust 0 draws nothing, hover thrust draws arrows, and 1.5 × hover
/// draws longer ones; a NaN thrust hides only its own arrow.
#[test]
fn thrust_arrows_scale_with_thrust() {
    let gpu = gpu();
    let mut renderer = srgb_renderer(&gpu);
    let state = hover_state();
    // From the side and a little above, farther out: the arrows stand up
    // in the picture and 1.5 × hover still fits.
    let p = quadlab_web::render::world_point(&state.position);
    let camera = OrbitCamera::new(p, (-60f32).to_radians(), 10f32.to_radians(), 1.6);
    let with_thrust = |thrust: Option<[f64; 4]>| {
        let mut scene = SceneInput::new(state);
        scene.thrust_n = thrust;
        scene
    };
    let hover_n = probe::DEFAULT_HOVER_THRUST_N;
    let none = draw(&gpu, &mut renderer, &with_thrust(None), &camera);
    let zero = draw(&gpu, &mut renderer, &with_thrust(Some([0.0; 4])), &camera);
    let hover = draw(
        &gpu,
        &mut renderer,
        &with_thrust(Some([hover_n; 4])),
        &camera,
    );
    let strong = draw(
        &gpu,
        &mut renderer,
        &with_thrust(Some([1.5 * hover_n; 4])),
        &camera,
    );
    dump("thrust-hover", &hover);
    dump("thrust-strong", &strong);
    assert_eq!(probe::count_pixels(&none, probe::is_thrust_colour), 0);
    assert_eq!(zero, none, "zero thrust must draw no arrow");
    let n_hover = probe::count_pixels(&hover, probe::is_thrust_colour);
    let n_strong = probe::count_pixels(&strong, probe::is_thrust_colour);
    println!("thrust pixels: hover {n_hover}, 1.5 × hover {n_strong}");
    assert!(n_hover > 150, "hover arrows: only {n_hover} pixels");
    assert!(probe::pixels_changed(&none, &hover, 8) >= n_hover);
    // The shaft grows by half while the head stays: > 1.25 × the pixels.
    assert!(
        n_strong * 4 > n_hover * 5,
        "1.5 × thrust drew {n_strong} pixels vs {n_hover}"
    );
    // The tips rise by 0.5 × one arm (0.11 m ≈ 15 px at 1.6 m here).
    let (top_hover, top_strong) = (
        top_row(&hover, probe::is_thrust_colour).expect("hover arrows"),
        top_row(&strong, probe::is_thrust_colour).expect("strong arrows"),
    );
    assert!(
        top_strong + 8 < top_hover,
        "tips at rows {top_hover} and {top_strong}"
    );
    // The scale is a parameter: twice the scale, the same as 2 × thrust.
    let mut doubled = with_thrust(Some([0.75 * hover_n; 4]));
    doubled.thrust_arrow_m_per_n *= 2.0;
    let doubled_img = draw(&gpu, &mut renderer, &doubled, &camera);
    assert!(probe::pixels_changed(&doubled_img, &strong, 8) < 10);

    let one_nan = draw(
        &gpu,
        &mut renderer,
        &with_thrust(Some([hover_n, f64::NAN, hover_n, hover_n])),
        &camera,
    );
    assert_eq!(renderer.rejected().thrust_rotors, 1);
    let n_three = probe::count_pixels(&one_nan, probe::is_thrust_colour);
    assert!(
        n_three < n_hover && n_three * 2 > n_hover,
        "three arrows: {n_three} vs four: {n_hover}"
    );
}

/// The ghost of a different reference attitude shows, and is translucent:
/// where it covers something, what is behind still shows through.
#[test]
fn ghost_appears_and_is_translucent() {
    let gpu = gpu();
    let mut renderer = srgb_renderer(&gpu);
    let level = hover_state();
    let mut yawed = level;
    yawed.euler.z = 50f64.to_radians();
    let camera = camera_on(&level);
    let scene = |state: &State, ghost: bool| {
        let mut scene = SceneInput::new(*state);
        if ghost {
            scene.reference_euler_rad = Some(probe::acceptance_reference_euler_rad());
        }
        scene
    };
    let n1 = draw(&gpu, &mut renderer, &scene(&level, false), &camera);
    let g1 = draw(&gpu, &mut renderer, &scene(&level, true), &camera);
    assert!(!renderer.rejected().any());
    let n2 = draw(&gpu, &mut renderer, &scene(&yawed, false), &camera);
    let g2 = draw(&gpu, &mut renderer, &scene(&yawed, true), &camera);
    dump("ghost-level", &g1);
    dump("ghost-yawed", &g2);
    let ghost_pixels = probe::pixels_changed(&n1, &g1, 8);
    assert!(
        ghost_pixels > 500,
        "ghost changed only {ghost_pixels} pixels"
    );

    // Pixels the ghost covers in both pictures, with different things
    // behind it: an opaque ghost would look the same there in both.
    let (mut n, mut behind, mut through, mut tint) = (0usize, 0u64, 0u64, 0u64);
    for i in 0..(WIDTH * HEIGHT) as usize {
        let px = |img: &[u8]| [0, 1, 2].map(|c| i32::from(img[4 * i + c]));
        let (a, b, c, d) = (px(&n1), px(&g1), px(&n2), px(&g2));
        let diff = |p: [i32; 3], q: [i32; 3]| (0..3).map(|k| (p[k] - q[k]).abs()).sum::<i32>();
        if diff(a, b) > 24 && diff(c, d) > 24 && diff(a, c) > 60 {
            n += 1;
            behind += diff(a, c) as u64;
            through += diff(b, d) as u64;
            tint += diff(a, b) as u64;
        }
    }
    println!("ghost over changing background: {n} px, behind {behind}, through {through}");
    assert!(
        n > 30,
        "too few pixels where the ghost covers a change: {n}"
    );
    // Blended with alpha 0.35, (1 − 0.35) = 65 % of the change behind it
    // shows through; require 40 % (sRGB encoding bends the ratio).
    assert!(
        through * 10 > behind * 4,
        "the ghost hides what is behind it: {through} of {behind}"
    );
    // And the ghost itself is visible there (not fully transparent).
    assert!(tint > 30 * n as u64);

    // The same attitude as the vehicle still draws a (thin) ghost; a NaN
    // reference draws none and is reported.
    let mut nan = scene(&level, false);
    nan.reference_euler_rad = Some([f64::NAN, 0.0, 0.0]);
    let nan_img = draw(&gpu, &mut renderer, &nan, &camera);
    assert!(renderer.rejected().reference);
    assert_eq!(nan_img, n1, "a NaN reference must draw no ghost");
}

/// The trail shows the pushed path, its newest end brighter than its
/// oldest, and clearing it restores the picture.
#[test]
fn trail_draws_fades_and_clears() {
    let gpu = gpu();
    let mut renderer = srgb_renderer(&gpu);
    let state = hover_state();
    // A camera from the front (eye on +x), so the trail across y spans
    // the picture.
    let p = quadlab_web::render::world_point(&state.position);
    let camera = OrbitCamera::new(p, 0.0, 20f32.to_radians(), 1.5);
    let scene = SceneInput::new(state);
    let plain = draw(&gpu, &mut renderer, &scene, &camera);
    // 150 points, 1 cm apart, oldest at y − 0.75, newest at y + 0.75,
    // 0.25 m below the vehicle.
    let mut kept = 0;
    for i in 0..150 {
        let point =
            state.position + nalgebra::Vector3::new(0.0, -0.75 + 0.01 * f64::from(i), -0.25);
        kept += usize::from(renderer.push_trail(&point));
    }
    assert_eq!(kept, 150);
    assert_eq!(renderer.trail_len(), 149);
    // Points too close together or not finite are not kept.
    assert!(!renderer.push_trail(&(state.position + nalgebra::Vector3::new(0.0, 0.745, -0.25))));
    assert!(!renderer.push_trail(&nalgebra::Vector3::new(f64::NAN, 0.0, 0.0)));
    let trail = draw(&gpu, &mut renderer, &scene, &camera);
    dump("trail", &trail);
    let changed = probe::pixels_changed(&plain, &trail, 8);
    assert!(changed > 100, "the trail changed only {changed} pixels");

    // Eye on +x looking at −x: world +y (the newest end) is screen right.
    let brightness = |x_range: core::ops::Range<u32>| {
        let (mut sum, mut n) = (0u64, 0u64);
        for y in 0..HEIGHT {
            for x in x_range.clone() {
                let i = ((y * WIDTH + x) * 4) as usize;
                let (a, b) = (&plain[i..i + 3], &trail[i..i + 3]);
                if (0..3).any(|c| a[c].abs_diff(b[c]) > 8) {
                    sum += u64::from(*b.iter().max().expect("3 channels"));
                    n += 1;
                }
            }
        }
        (sum as f64 / n.max(1) as f64, n)
    };
    let (oldest, n_old) = brightness(0..WIDTH / 4);
    let (newest, n_new) = brightness(3 * WIDTH / 4..WIDTH);
    println!(
        "trail brightness: newest end {newest} ({n_new} px), oldest end {oldest} ({n_old} px)"
    );
    assert!(n_new > 10 && n_old > 10, "trail ends not in view");
    assert!(
        newest > oldest + 30.0,
        "no fade: newest {newest}, oldest {oldest}"
    );

    renderer.clear_trail();
    assert_eq!(renderer.trail_len(), 0);
    let cleared = draw(&gpu, &mut renderer, &scene, &camera);
    assert_eq!(cleared, plain, "a cleared trail must leave no trace");

    // A ring that wrapped still draws: 8.8 turns of a 0.5 m circle facing
    // the camera, points 6 mm apart.
    for i in 0..(quadlab_web::render::TRAIL_CAPACITY + 500) {
        let angle = i as f64 * 0.012;
        let point =
            state.position + nalgebra::Vector3::new(0.0, 0.5 * angle.cos(), 0.5 * angle.sin());
        assert!(renderer.push_trail(&point), "point {i} not kept");
    }
    assert_eq!(renderer.trail_len(), quadlab_web::render::TRAIL_CAPACITY);
    let wrapped = draw(&gpu, &mut renderer, &scene, &camera);
    assert!(probe::pixels_changed(&plain, &wrapped, 8) > 100);
}

/// Extra frames draw as axis triads; non-finite ones and those beyond
/// `MAX_FRAMES` are skipped and reported.
#[test]
fn extra_frames_draw_and_bad_ones_are_skipped() {
    let gpu = gpu();
    let mut renderer = srgb_renderer(&gpu);
    let state = hover_state();
    let camera = camera_on(&state);
    let plain = draw(&gpu, &mut renderer, &SceneInput::new(state), &camera);
    let mut scene = SceneInput::new(state);
    scene.frames = probe::acceptance_frames(&state);
    let frames = draw(&gpu, &mut renderer, &scene, &camera);
    dump("frames", &frames);
    let changed = probe::pixels_changed(&plain, &frames, 8);
    assert!(changed > 60, "two frames changed only {changed} pixels");
    // One frame alone changes fewer pixels than two.
    scene.frames.truncate(1);
    let one = draw(&gpu, &mut renderer, &scene, &camera);
    let changed_one = probe::pixels_changed(&plain, &one, 8);
    assert!(changed_one > 20 && changed_one < changed);

    scene.frames = vec![(nalgebra::Matrix3::from_element(f64::NAN), state.position)];
    let bad = draw(&gpu, &mut renderer, &scene, &camera);
    assert_eq!(renderer.rejected().frames, 1);
    assert_eq!(bad, plain, "a NaN frame must not be drawn");

    let max = quadlab_web::render::MAX_FRAMES;
    scene.frames = vec![(nalgebra::Matrix3::identity(), state.position); max + 3];
    draw(&gpu, &mut renderer, &scene, &camera);
    assert_eq!(renderer.rejected().frames, 3);
}

/// In follow mode the vehicle stays at the centre as it moves; a fixed
/// camera sees it move away.
#[test]
fn follow_camera_keeps_the_vehicle_centred() {
    let gpu = gpu();
    let mut renderer = srgb_renderer(&gpu);
    let start = hover_state();
    let mut moved = start;
    moved.position += nalgebra::Vector3::new(0.35, 0.25, 0.2);
    let mut fixed = camera_on(&start);
    let mut following = fixed;
    following.set_follow(true);
    let centre = (WIDTH as f32 / 2.0, HEIGHT as f32 / 2.0);
    let centroid = |img: &[u8]| probe::frame_stats(img, WIDTH, HEIGHT).body_centroid;
    let off = |(x, y): (f32, f32)| (x - centre.0).hypot(y - centre.1);
    for state in [start, moved] {
        let p = quadlab_web::render::world_point(&state.position);
        following.track(p);
        fixed.track(p);
        let followed = draw(&gpu, &mut renderer, &SceneInput::new(state), &following);
        // Within a few pixels (the nose and lit faces shift the centroid).
        assert!(
            off(centroid(&followed)) < 6.0,
            "follow: {:?}",
            centroid(&followed)
        );
    }
    let seen_fixed = draw(&gpu, &mut renderer, &SceneInput::new(moved), &fixed);
    dump("fixed-after-move", &seen_fixed);
    assert!(
        off(centroid(&seen_fixed)) > 25.0,
        "fixed: {:?}",
        centroid(&seen_fixed)
    );
}

/// A NaN state with every overlay on keeps the last picture, overlays and
/// all, and is reported.
#[test]
fn bad_state_with_overlays_keeps_the_last_picture() {
    let gpu = gpu();
    let mut renderer = srgb_renderer(&gpu);
    let state = hover_state();
    let camera = camera_on(&state);
    let mut scene = probe::acceptance_overlay_scene(&state, "thrust");
    scene.reference_euler_rad = Some(probe::acceptance_reference_euler_rad());
    scene.frames = probe::acceptance_frames(&state);
    let good = draw(&gpu, &mut renderer, &scene, &camera);
    assert!(!renderer.rejected().any());
    let mut broken = scene.clone();
    broken.state.position.x = f64::NAN;
    broken.thrust_n = Some([f64::INFINITY; 4]);
    broken.reference_euler_rad = Some([f64::NAN; 3]);
    let after = draw(&gpu, &mut renderer, &broken, &camera);
    assert!(renderer.rejected().state);
    assert_eq!(after, good, "a NaN state must keep the last picture");
    assert!(!renderer.push_trail(&broken.state.position));
}

/// A lesson widget's 3D scene, as `scene_widget_render` draws it
/// (`quadlab_web::widget_scene`): the DH chain widget's four frames 0.25 m
/// apart along x around the vehicle. The framing camera puts the vehicle
/// in the picture and every frame's axes too (each frame alone changes the
/// picture), and a new attitude moves the body.
#[test]
fn lesson_widget_scenes_show_the_vehicle_and_every_frame() {
    use quadlab_web::widget_scene::WidgetScene;
    let gpu = gpu();
    let mut renderer = srgb_renderer(&gpu);
    // Frame k turned (k + 1) · 30° about z (so none lies on the world
    // axes), at (0.25 (k + 1), 0, 0) (so none is inside the vehicle).
    let frame = |k: u32| -> Vec<f64> {
        let (s, c) = (f64::from(k + 1) * 30f64.to_radians()).sin_cos();
        vec![
            c,
            -s,
            0.0,
            s,
            c,
            0.0,
            0.0,
            0.0,
            1.0,
            0.25 * f64::from(k + 1),
            0.0,
            0.0,
        ]
    };
    let all: Vec<f64> = (0..4).flat_map(frame).collect();
    let euler = [0.2, -0.3, 0.5];
    let scene = WidgetScene::parse(&euler, &all).expect("a valid request");
    let camera = scene.camera(WIDTH as f32 / HEIGHT as f32);
    let full = draw(&gpu, &mut renderer, &scene.scene_input(), &camera);
    dump("widget-dh", &full);
    let stats = probe::frame_stats(&full, WIDTH, HEIGHT);
    assert!(stats.body_count > 50, "{stats:?}");
    assert!(
        stats.corner_background.iter().all(|f| *f > 0.5),
        "{stats:?}"
    );

    let bare = WidgetScene::parse(&euler, &[]).expect("a valid request");
    let mut plain = bare.scene_input();
    plain.frame_axis_length_m = scene.frame_axis_length_m();
    let without = draw(&gpu, &mut renderer, &plain, &camera);
    for k in 0..4 {
        let mut one = plain.clone();
        one.frames = WidgetScene::parse(&euler, &frame(k))
            .expect("a valid request")
            .frames()
            .to_vec();
        let image = draw(&gpu, &mut renderer, &one, &camera);
        let changed = probe::pixels_changed(&without, &image, 8);
        // Three 0.15 m axes, tens of pixels each at this framing.
        assert!(changed > 20, "frame {k} changed only {changed} pixels");
    }

    let turned = WidgetScene::parse(&[0.2, -0.3, 1.5], &all).expect("a valid request");
    let other = draw(&gpu, &mut renderer, &turned.scene_input(), &camera);
    let moved = probe::pixels_changed(&full, &other, 8);
    assert!(moved > 100, "a new yaw changed only {moved} pixels");
}
