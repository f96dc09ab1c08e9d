//! The 3D view in a real headless Chromium: set up the GPU on a canvas
//! (WebGPU or WebGL2), render the hover and a tilted attitude offscreen,
//! read the pixels back and make the same checks as the native test
//! (`tests/it/render.rs`), then present a frame to the canvas.
//!
//! `QUADLAB_EXPECT_BACKEND` (compile time: "webgpu" or "webgl2") names the
//! backend the run must get; unset, either is accepted. `cargo xtask test`
//! runs this twice, once with WebGPU enabled in Chrome and once without.

#![cfg(target_arch = "wasm32")]
// Test code: a failed set-up or check should stop the test loudly.
#![allow(clippy::expect_used, clippy::unwrap_used, clippy::panic)]

use quadlab_core::State;
use quadlab_web::render::{
    FrameOutcome, GpuContext, OrbitCamera, Presentation, Renderer, SceneInput, init_for_canvas,
    init_for_canvas_with, probe, render_to_rgba, wgpu,
};
use wasm_bindgen::JsCast;
use wasm_bindgen_test::{console_log, wasm_bindgen_test, wasm_bindgen_test_configure};

wasm_bindgen_test_configure!(run_in_browser);

const WIDTH: u32 = 256;
const HEIGHT: u32 = 192;

fn expected_backend() -> Option<&'static str> {
    match option_env!("QUADLAB_EXPECT_BACKEND") {
        None | Some("") => None,
        Some("webgpu") => Some("WebGPU"),
        Some("webgl2") => Some("WebGL2"),
        Some(other) => panic!("QUADLAB_EXPECT_BACKEND must be webgpu or webgl2, not {other:?}"),
    }
}

/// A `WIDTH × HEIGHT` canvas in the page.
fn new_canvas() -> web_sys::HtmlCanvasElement {
    let document = web_sys::window().unwrap().document().unwrap();
    let canvas: web_sys::HtmlCanvasElement = document
        .create_element("canvas")
        .unwrap()
        .dyn_into()
        .unwrap();
    canvas.set_width(WIDTH);
    canvas.set_height(HEIGHT);
    document.body().unwrap().append_child(&canvas).unwrap();
    canvas
}

async fn gpu_on_new_canvas() -> (GpuContext, web_sys::HtmlCanvasElement) {
    let canvas = new_canvas();
    let gpu = init_for_canvas(
        canvas.clone(),
        wgpu::Backends::BROWSER_WEBGPU | wgpu::Backends::GL,
    )
    .await
    .unwrap_or_else(|e| panic!("GPU set-up failed: {e}"));
    console_log!(
        "render_web: backend {}, surface format {:?}, adapter {:?}",
        gpu.backend_name(),
        gpu.format(),
        gpu.adapter.get_info()
    );
    (gpu, canvas)
}

fn hover_state() -> State {
    probe::acceptance_hover_state()
}

fn camera_on(state: &State) -> OrbitCamera {
    probe::acceptance_camera(state)
}

async fn render(gpu: &GpuContext, renderer: &mut Renderer, state: &State) -> Vec<u8> {
    renderer.update(
        &gpu.queue,
        &SceneInput::new(*state),
        &camera_on(state),
        1.0 / 60.0,
    );
    render_to_rgba(&gpu.device, &gpu.queue, renderer, WIDTH, HEIGHT)
        .await
        .unwrap_or_else(|e| panic!("offscreen render failed: {e}"))
}

/// The browser checks run in one test, in this order: in a fresh page
/// first (the backend assertion must not follow another test's WebGPU
/// device; Chrome may refuse a WebGPU adapter for a moment after one went
/// away, and wasm-bindgen-test does not promise an order between tests).
#[wasm_bindgen_test]
async fn view_in_the_browser() {
    console_log!("render_web: section 1, render, read back, present");
    quadcopter_renders_reads_back_and_presents().await;
    // The WebGPU configuration runs ANGLE on Vulkan (tests/webdriver/
    // webgpu.json), where Chromium offers no WebGL2 context at all; WebGL2
    // is covered by the WebGL2 run.
    if expected_backend() != Some("WebGPU") {
        console_log!("render_web: section 2, forced WebGL2");
        forcing_gl_gives_webgl2().await;
        console_log!("render_web: section 2b, read-back presentation");
        read_back_presentation_shows_the_frame_in_the_canvas().await;
    }
    console_log!("render_web: section 3, overlays");
    overlays_render_on_the_browser_backend().await;
    console_log!("render_web: section 4, lost device");
    a_lost_device_is_reported_and_a_new_context_renders().await;
}

async fn quadcopter_renders_reads_back_and_presents() {
    let (mut gpu, _canvas) = gpu_on_new_canvas().await;
    match expected_backend() {
        Some(expected) => assert_eq!(gpu.backend_name(), expected, "wrong graphics backend"),
        None => assert!(
            ["WebGPU", "WebGL2"].contains(&gpu.backend_name()),
            "unexpected backend {}",
            gpu.backend_name()
        ),
    }

    // Auto presentation: read-back exactly when WebGL2 renders on the CPU.
    let info = gpu.adapter.get_info();
    let cpu_gl = info.backend == wgpu::Backend::Gl && info.device_type == wgpu::DeviceType::Cpu;
    assert_eq!(
        gpu.presentation(),
        if cpu_gl {
            Presentation::ReadBack
        } else {
            Presentation::Surface
        },
        "{info:?}"
    );
    let mut renderer = Renderer::init(&gpu.device, &gpu.queue, gpu.format(), WIDTH, HEIGHT);
    let hover = hover_state();
    let mut tilted = hover;
    tilted.euler.x = 30f64.to_radians(); // roll
    tilted.euler.y = 20f64.to_radians(); // pitch
    let hover_rgba = render(&gpu, &mut renderer, &hover).await;
    let tilted_rgba = render(&gpu, &mut renderer, &tilted).await;
    match probe::check_hover_and_tilt(&hover_rgba, &tilted_rgba, WIDTH, HEIGHT) {
        Ok(report) => console_log!("render_web: {report:?}"),
        Err(e) => panic!("{}: {e}", gpu.backend_name()),
    }

    // Present to the canvas (a few tries: a surface may skip a frame).
    renderer.update(
        &gpu.queue,
        &SceneInput::new(hover),
        &camera_on(&hover),
        1.0 / 60.0,
    );
    // Present over ~1 s on the event loop, as the app does: headless
    // Chromium without ANGLE/compositing on Vulkan destroys a WebGPU device
    // asynchronously after its first present (tests/webdriver/webgpu.json).
    let mut presented = 0;
    for _ in 0..10 {
        if gpu.present(&renderer) == FrameOutcome::Presented {
            presented += 1;
        }
        quadlab_dom::sleep_ms(100).await;
    }
    assert!(presented >= 1, "no frame was presented to the canvas");
    assert_eq!(gpu.take_last_error(), None, "wgpu reported an error");
    assert_eq!(
        gpu.device_lost(),
        None,
        "the device was lost while presenting"
    );
}

/// Thrust arrows, the ghost, the trail and the extra frames render on this
/// backend: the same `probe::check_overlays` as the native test.
async fn overlays_render_on_the_browser_backend() {
    let (gpu, _canvas) = gpu_on_new_canvas().await;
    let mut renderer = Renderer::init(&gpu.device, &gpu.queue, gpu.format(), WIDTH, HEIGHT);
    let state = hover_state();
    let camera = camera_on(&state);
    let mut images = Vec::new();
    for which in ["plain", "thrust", "ghost", "frames", "trail"] {
        if which == "trail" {
            for p in probe::acceptance_trail(&state) {
                renderer.push_trail(&p);
            }
        }
        let scene = probe::acceptance_overlay_scene(&state, which);
        renderer.update(&gpu.queue, &scene, &camera, 0.0);
        assert!(
            !renderer.rejected().any(),
            "{which}: {:?}",
            renderer.rejected()
        );
        let rgba = render_to_rgba(&gpu.device, &gpu.queue, &renderer, WIDTH, HEIGHT)
            .await
            .unwrap_or_else(|e| panic!("{which}: offscreen render failed: {e}"));
        images.push(rgba);
    }
    let [plain, thrust, ghost, frames, trail] = &images[..] else {
        panic!("five images");
    };
    let checked = probe::check_overlays(
        &probe::OverlayImages {
            plain,
            thrust,
            ghost,
            trail,
            frames,
        },
        WIDTH,
        HEIGHT,
    );
    match checked {
        Ok(report) => console_log!("render_web: overlays {report:?}"),
        Err(e) => panic!("{}: {e}", gpu.backend_name()),
    }
    assert_eq!(gpu.take_last_error(), None, "wgpu reported an error");
}

/// Lose the canvas's WebGL2 context the way a browser does (the
/// `WEBGL_lose_context` extension fires `webglcontextlost`).
fn lose_webgl_context(canvas: &web_sys::HtmlCanvasElement) {
    use js_sys::{Function, Reflect};
    // The context wgpu created: the same type returns the same object.
    let context = canvas.get_context("webgl2").unwrap().unwrap();
    let get_extension: Function = Reflect::get(&context, &"getExtension".into())
        .unwrap()
        .dyn_into()
        .unwrap();
    let extension = get_extension
        .call1(&context, &"WEBGL_lose_context".into())
        .unwrap();
    let lose: Function = Reflect::get(&extension, &"loseContext".into())
        .unwrap()
        .dyn_into()
        .unwrap();
    lose.call0(&extension).unwrap();
}

/// "A lost GPU device is recreated, or explained": a lost device (WebGPU:
/// destroyed; WebGL2: context lost) is reported through
/// `GpuContext::device_lost` with a message, and a fresh context on a new
/// canvas renders again. The fresh context may be either backend: Chrome
/// may refuse a WebGPU adapter right after a lost device.
async fn a_lost_device_is_reported_and_a_new_context_renders() {
    let (gpu, canvas) = gpu_on_new_canvas().await;
    assert_eq!(gpu.device_lost(), None);
    match gpu.backend_name() {
        "WebGL2" => lose_webgl_context(gpu.gl_canvas().unwrap_or(&canvas)),
        _ => gpu.device.destroy(),
    }
    let mut message = None;
    for _ in 0..300 {
        message = gpu.device_lost();
        if message.is_some() {
            break;
        }
        quadlab_dom::sleep_ms(10).await;
    }
    let message = message.expect("the loss was not reported within 3 s");
    console_log!("render_web: {message}");
    assert!(message.contains("lost"), "{message}");
    drop(gpu);

    let (gpu, _canvas) = gpu_on_new_canvas().await;
    let mut renderer = Renderer::init(&gpu.device, &gpu.queue, gpu.format(), WIDTH, HEIGHT);
    let rgba = render(&gpu, &mut renderer, &hover_state()).await;
    let stats = probe::frame_stats(&rgba, WIDTH, HEIGHT);
    assert!(
        stats.body_count > 200,
        "no body after re-creation: {stats:?}"
    );
}

/// `Backends::GL` forces WebGL2 even where WebGPU is available (a way for
/// the app to offer "use WebGL2"), and it renders the same scene, also
/// right after a WebGPU device went away.
async fn forcing_gl_gives_webgl2() {
    let canvas = new_canvas();
    let gpu = init_for_canvas(canvas, wgpu::Backends::GL)
        .await
        .unwrap_or_else(|e| panic!("WebGL2 set-up failed: {e}"));
    assert_eq!(gpu.backend_name(), "WebGL2");
    let mut renderer = Renderer::init(&gpu.device, &gpu.queue, gpu.format(), WIDTH, HEIGHT);
    let rgba = render(&gpu, &mut renderer, &hover_state()).await;
    let stats = probe::frame_stats(&rgba, WIDTH, HEIGHT);
    assert!(
        stats.body_count > 200,
        "no body on forced WebGL2: {stats:?}"
    );
}

/// The pixels of a 2D canvas, RGBA, rows top to bottom.
fn canvas_pixels(canvas: &web_sys::HtmlCanvasElement) -> Vec<u8> {
    let context: web_sys::CanvasRenderingContext2d = canvas
        .get_context("2d")
        .unwrap()
        .expect("the read-back canvas has a 2D context")
        .dyn_into()
        .unwrap();
    context
        .get_image_data(0, 0, WIDTH as i32, HEIGHT as i32)
        .unwrap()
        .data()
        .0
}

/// Present `renderer` until a frame reaches the canvas (read-back shows a
/// frame one or more animation frames after it was drawn).
async fn present_until_shown(gpu: &mut GpuContext, renderer: &Renderer) {
    for _ in 0..200 {
        if gpu.present(renderer) == FrameOutcome::Presented {
            return;
        }
        quadlab_dom::sleep_ms(10).await;
    }
    panic!("no read-back frame reached the canvas within 2 s");
}

/// `Presentation::ReadBack` (what Auto picks on a CPU WebGL2 adapter):
/// the shown canvas is a 2D canvas holding exactly the offscreen picture,
/// the first present only queues, and a new scene reaches it too.
async fn read_back_presentation_shows_the_frame_in_the_canvas() {
    let canvas = new_canvas();
    let mut gpu = init_for_canvas_with(canvas.clone(), wgpu::Backends::GL, Presentation::ReadBack)
        .await
        .unwrap_or_else(|e| panic!("WebGL2 set-up failed: {e}"));
    assert_eq!(gpu.presentation(), Presentation::ReadBack);
    assert!(gpu.acquire().is_none(), "read-back has no surface texture");
    let gl_canvas = gpu.gl_canvas().expect("WebGL2 has a GL canvas");
    assert!(
        !gl_canvas.is_connected(),
        "the WebGL2 canvas must not be shown"
    );

    let mut renderer = Renderer::init(&gpu.device, &gpu.queue, gpu.format(), WIDTH, HEIGHT);
    let hover = hover_state();
    let mut tilted = hover;
    tilted.euler.x = 30f64.to_radians();
    tilted.euler.y = 20f64.to_radians();
    let offscreen = render(&gpu, &mut renderer, &hover).await;
    assert_eq!(gpu.present(&renderer), FrameOutcome::Queued);
    present_until_shown(&mut gpu, &renderer).await;
    let shown = canvas_pixels(&canvas);
    assert_eq!(shown.len(), offscreen.len());
    let max_diff = shown
        .iter()
        .zip(&offscreen)
        .map(|(a, b)| a.abs_diff(*b))
        .max()
        .unwrap_or(0);
    assert!(
        max_diff <= 2,
        "canvas differs from the offscreen frame by {max_diff}"
    );

    renderer.update(
        &gpu.queue,
        &SceneInput::new(tilted),
        &camera_on(&tilted),
        1.0 / 60.0,
    );
    // The first frame shown after the update is the one still in flight
    // (the hover); the next one is drawn from the tilted scene.
    present_until_shown(&mut gpu, &renderer).await;
    assert_eq!(
        canvas_pixels(&canvas),
        shown,
        "the in-flight frame shows first"
    );
    present_until_shown(&mut gpu, &renderer).await;
    let shown_tilted = canvas_pixels(&canvas);
    match probe::check_hover_and_tilt(&shown, &shown_tilted, WIDTH, HEIGHT) {
        Ok(report) => console_log!("render_web: read-back {report:?}"),
        Err(e) => panic!("read-back: {e}"),
    }
    assert_eq!(gpu.take_last_error(), None, "wgpu reported an error");
}
