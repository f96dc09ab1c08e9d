//! The 3D view rendered offscreen on a native adapter (lavapipe in CI):
//! the body is where it should be, the background is around it, and a
//! change of attitude moves the body's pixels. The browser test
//! (`web/tests/render_web.rs`) makes the same checks through the same
//! `probe::check_hover_and_tilt`.

// Test code: a failed set-up or check should stop the test loudly.
#![allow(clippy::expect_used, clippy::panic)]

use quadlab_core::State;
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
