//! The renderer: `init / resize / update / render`, like the wgpu examples.

use bytemuck::{Pod, Zeroable};
use core::f32::consts::TAU;
use core::ops::Range;
use glam::{Mat3, Mat4, Vec3};
use quadlab_core::state::N_MOTORS;
use wgpu::util::DeviceExt;

use super::camera::OrbitCamera;
use super::mesh::{self, Vertex};
use super::scene::{RotorLayout, SceneInput, Spin};

/// Background (clear) colour, linear RGB: a dark blue-grey.
pub const BACKGROUND_LINEAR: [f32; 3] = [0.010, 0.012, 0.018];
/// Base colour of the vehicle body, linear RGB: orange.
pub const BODY_COLOUR_LINEAR: [f32; 3] = mesh::colour::BODY;

/// Largest drawn rotor rate \[rad/s\] (default: 25).
///
/// A real rotor at 600 rad/s turns ≈ 5.7 rad per 60 Hz frame; the two-bladed
/// rotor looks the same every π rad, so drawn at its true rate it would
/// alias into a slow, backwards or still picture (the wagon-wheel effect).
/// The drawn rate is therefore [`visual_rotor_rate`], which never exceeds
/// this cap: at most 0.42 rad per frame at 60 Hz and 0.83 rad at 30 Hz, both
/// well below π/2, the aliasing limit for a pattern of period π.
pub const MAX_VISUAL_ROTOR_RATE: f32 = 25.0;
/// Rotor speed at which the drawn rate reaches tanh(1) ≈ 76 % of the cap
/// \[rad/s\].
const ROTOR_RATE_REFERENCE: f32 = 800.0;
/// Longest time step the rotor animation accepts \[s\]: a stalled tab that
/// resumes after seconds must not jump.
const MAX_DT_SECS: f32 = 0.1;

/// The drawn rotor rate \[rad/s\] for a real rotor speed `omega` \[rad/s\]:
/// `MAX_VISUAL_ROTOR_RATE · tanh(omega / 800)`. Monotonic, so a faster
/// rotor still turns visibly faster (400 → 11.6, 600 → 16.0,
/// 1000 → 21.2 rad/s), but never above [`MAX_VISUAL_ROTOR_RATE`].
/// Negative or non-finite speeds draw as still.
pub fn visual_rotor_rate(omega: f32) -> f32 {
    if omega.is_finite() && omega > 0.0 {
        MAX_VISUAL_ROTOR_RATE * (omega / ROTOR_RATE_REFERENCE).tanh()
    } else {
        0.0
    }
}

const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth24Plus;
/// Object slots: 0 = world, 1 = body, 2.. = rotors.
const N_OBJECTS: usize = 2 + N_MOTORS;
const SLOT_WORLD: usize = 0;
const SLOT_BODY: usize = 1;
const SLOT_ROTOR0: usize = 2;

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct Globals {
    view_proj: [[f32; 4]; 4],
    eye: [f32; 4],
    light: [f32; 4],
    params: [f32; 4],
}

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct Object {
    model: [[f32; 4]; 4],
}

/// Draws the quadcopter, its body axes, a world grid and the world axes,
/// depth-tested and lit, into any target of one colour format.
pub struct Renderer {
    color_format: wgpu::TextureFormat,
    width: u32,
    height: u32,
    depth_view: wgpu::TextureView,
    lit_pipeline: wgpu::RenderPipeline,
    line_pipeline: wgpu::RenderPipeline,
    globals_buffer: wgpu::Buffer,
    globals_bind_group: wgpu::BindGroup,
    objects_buffer: wgpu::Buffer,
    objects_bind_group: wgpu::BindGroup,
    object_stride: u32,
    world_lines: wgpu::Buffer,
    world_line_count: u32,
    body_tris: wgpu::Buffer,
    body_tri_count: u32,
    body_lines: wgpu::Buffer,
    body_line_count: u32,
    rotor_tris: wgpu::Buffer,
    rotor_cw: Range<u32>,
    rotor_ccw: Range<u32>,
    layout: RotorLayout,
    rotor_angles_rad: [f32; N_MOTORS],
}

fn create_depth(device: &wgpu::Device, width: u32, height: u32) -> wgpu::TextureView {
    device
        .create_texture(&wgpu::TextureDescriptor {
            label: Some("quadlab depth"),
            size: wgpu::Extent3d {
                width,
                height,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: DEPTH_FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
            view_formats: &[],
        })
        .create_view(&wgpu::TextureViewDescriptor::default())
}

fn vertex_buffer(device: &wgpu::Device, label: &str, vertices: &[Vertex]) -> wgpu::Buffer {
    device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some(label),
        contents: bytemuck::cast_slice(vertices),
        usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
    })
}

fn count(vertices: &[Vertex]) -> u32 {
    u32::try_from(vertices.len()).unwrap_or(u32::MAX)
}

fn srgb_encode(c: f32) -> f32 {
    if c <= 0.003_130_8 {
        c * 12.92
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}

impl Renderer {
    /// Create the pipelines and meshes for targets of `color_format`, sized
    /// `width` × `height` pixels (0 is treated as 1). Linear colours are
    /// encoded in the shader when the format is not sRGB, so the picture
    /// looks the same on `Bgra8Unorm` (WebGPU) and `Rgba8UnormSrgb` (WebGL2).
    /// Needs no more than `Limits::downlevel_webgl2_defaults()`.
    pub fn init(
        device: &wgpu::Device,
        _queue: &wgpu::Queue,
        color_format: wgpu::TextureFormat,
        width: u32,
        height: u32,
    ) -> Self {
        let (width, height) = (width.max(1), height.max(1));
        let shader = device.create_shader_module(wgpu::include_wgsl!("scene.wgsl"));

        let uniform_entry = |has_dynamic_offset, size: usize| wgpu::BindGroupLayoutEntry {
            binding: 0,
            visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Uniform,
                has_dynamic_offset,
                min_binding_size: wgpu::BufferSize::new(size as u64),
            },
            count: None,
        };
        let globals_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("quadlab globals"),
            entries: &[uniform_entry(false, size_of::<Globals>())],
        });
        let objects_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("quadlab objects"),
            entries: &[uniform_entry(true, size_of::<Object>())],
        });

        let globals_buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("quadlab globals"),
            size: size_of::<Globals>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let alignment = device.limits().min_uniform_buffer_offset_alignment.max(1);
        let object_stride = (size_of::<Object>() as u32).div_ceil(alignment) * alignment;
        let objects_buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("quadlab objects"),
            size: u64::from(object_stride) * N_OBJECTS as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let globals_bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("quadlab globals"),
            layout: &globals_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: globals_buffer.as_entire_binding(),
            }],
        });
        let objects_bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("quadlab objects"),
            layout: &objects_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer: &objects_buffer,
                    offset: 0,
                    size: wgpu::BufferSize::new(size_of::<Object>() as u64),
                }),
            }],
        });

        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("quadlab"),
            bind_group_layouts: &[Some(&globals_layout), Some(&objects_layout)],
            immediate_size: 0,
        });
        let pipeline = |label, fs: &str, topology| {
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(label),
                layout: Some(&pipeline_layout),
                vertex: wgpu::VertexState {
                    module: &shader,
                    entry_point: Some("vs_main"),
                    compilation_options: Default::default(),
                    buffers: &[Some(Vertex::layout())],
                },
                primitive: wgpu::PrimitiveState {
                    topology,
                    // Flat blades are seen from both sides; boxes are closed.
                    cull_mode: None,
                    ..Default::default()
                },
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: DEPTH_FORMAT,
                    depth_write_enabled: Some(true),
                    depth_compare: Some(wgpu::CompareFunction::LessEqual),
                    stencil: Default::default(),
                    bias: Default::default(),
                }),
                multisample: Default::default(),
                fragment: Some(wgpu::FragmentState {
                    module: &shader,
                    entry_point: Some(fs),
                    compilation_options: Default::default(),
                    targets: &[Some(wgpu::ColorTargetState {
                        format: color_format,
                        blend: None,
                        write_mask: wgpu::ColorWrites::ALL,
                    })],
                }),
                multiview_mask: None,
                cache: None,
            })
        };
        let lit_pipeline = pipeline(
            "quadlab lit",
            "fs_lit",
            wgpu::PrimitiveTopology::TriangleList,
        );
        let line_pipeline = pipeline(
            "quadlab lines",
            "fs_line",
            wgpu::PrimitiveTopology::LineList,
        );

        let layout = RotorLayout::default();
        let world = mesh::world_mesh(3.0, 0.5);
        let body = mesh::body_mesh(&layout);
        let axes = mesh::axes_mesh(0.3);
        let cw = mesh::rotor_mesh(Spin::Cw);
        let ccw = mesh::rotor_mesh(Spin::Ccw);
        let rotor_cw = 0..count(&cw);
        let rotor_ccw = count(&cw)..count(&cw).saturating_add(count(&ccw));
        let rotors: Vec<Vertex> = cw.into_iter().chain(ccw).collect();

        Self {
            color_format,
            width,
            height,
            depth_view: create_depth(device, width, height),
            lit_pipeline,
            line_pipeline,
            globals_buffer,
            globals_bind_group,
            objects_buffer,
            objects_bind_group,
            object_stride,
            world_line_count: count(&world),
            world_lines: vertex_buffer(device, "quadlab world", &world),
            body_tri_count: count(&body),
            body_tris: vertex_buffer(device, "quadlab body", &body),
            body_line_count: count(&axes),
            body_lines: vertex_buffer(device, "quadlab body axes", &axes),
            rotor_tris: vertex_buffer(device, "quadlab rotors", &rotors),
            rotor_cw,
            rotor_ccw,
            layout,
            rotor_angles_rad: [0.0; N_MOTORS],
        }
    }

    /// The colour format of the targets this renderer draws into.
    pub fn color_format(&self) -> wgpu::TextureFormat {
        self.color_format
    }

    /// The target size in pixels, (width, height).
    pub fn size(&self) -> (u32, u32) {
        (self.width, self.height)
    }

    /// The drawn angle of each rotor about its body +z axis \[rad\], 0…2π.
    pub fn rotor_angles_rad(&self) -> [f32; N_MOTORS] {
        self.rotor_angles_rad
    }

    /// Follow a new target size in pixels (0 is treated as 1); call
    /// [`Renderer::update`] afterwards so the aspect ratio follows.
    pub fn resize(&mut self, device: &wgpu::Device, width: u32, height: u32) {
        let (width, height) = (width.max(1), height.max(1));
        if (width, height) != (self.width, self.height) {
            self.width = width;
            self.height = height;
            self.depth_view = create_depth(device, width, height);
        }
    }

    /// Take in the scene and the camera for the next frame, and advance the
    /// rotor animation by `dt_secs` \[s\] (clamped to 0…0.1 s) at
    /// [`visual_rotor_rate`] of each rotor speed.
    ///
    /// This is the one place where nalgebra (f64, `quadlab-core`) becomes
    /// glam (f32, graphics). A non-finite state keeps the last pose.
    pub fn update(
        &mut self,
        queue: &wgpu::Queue,
        scene: &SceneInput,
        camera: &OrbitCamera,
        dt_secs: f32,
    ) {
        // --- the nalgebra → glam boundary ---
        let state = &scene.state;
        let m = state.world_from_body();
        let m = m.matrix();
        let col = |j: usize| Vec3::new(m[(0, j)] as f32, m[(1, j)] as f32, m[(2, j)] as f32);
        let world_from_body_rot = Mat3::from_cols(col(0), col(1), col(2));
        let position = Vec3::new(
            state.position.x as f32,
            state.position.y as f32,
            state.position.z as f32,
        );
        let rotor_speeds = state.rotor_speeds.map(|w| w as f32);
        // --- glam only from here ---

        if scene.layout != self.layout {
            self.layout = scene.layout;
            // Same topology for every layout, hence the same buffer size.
            let body = mesh::body_mesh(&self.layout);
            queue.write_buffer(&self.body_tris, 0, bytemuck::cast_slice(&body));
        }

        let dt = if dt_secs.is_finite() {
            dt_secs.clamp(0.0, MAX_DT_SECS)
        } else {
            0.0
        };
        for ((angle, rotor), omega) in self
            .rotor_angles_rad
            .iter_mut()
            .zip(&self.layout.rotors)
            .zip(rotor_speeds)
        {
            *angle = (*angle + rotor.spin.sign() * visual_rotor_rate(omega) * dt).rem_euclid(TAU);
        }

        let aspect = self.width as f32 / self.height as f32;
        let eye = camera.eye();
        let light = Vec3::new(0.4, 0.3, 1.0).normalize();
        let encode = if self.color_format.is_srgb() {
            0.0
        } else {
            1.0
        };
        let globals = Globals {
            view_proj: camera.view_proj(aspect).to_cols_array_2d(),
            eye: eye.extend(1.0).to_array(),
            light: light.extend(0.35).to_array(),
            params: [encode, 0.0, 0.0, 0.0],
        };
        queue.write_buffer(&self.globals_buffer, 0, bytemuck::bytes_of(&globals));

        let world_from_body = if world_from_body_rot.is_finite() && position.is_finite() {
            Mat4::from_translation(position) * Mat4::from_mat3(world_from_body_rot)
        } else {
            // Keep the last pose drawn.
            return;
        };
        let mut objects = vec![0u8; self.object_stride as usize * N_OBJECTS];
        let mut put = |slot: usize, model: Mat4| {
            let start = slot * self.object_stride as usize;
            let object = Object {
                model: model.to_cols_array_2d(),
            };
            let bytes = bytemuck::bytes_of(&object);
            if let Some(dst) = objects.get_mut(start..start + bytes.len()) {
                dst.copy_from_slice(bytes);
            }
        };
        put(SLOT_WORLD, Mat4::IDENTITY);
        put(SLOT_BODY, world_from_body);
        for (i, (rotor, angle)) in self
            .layout
            .rotors
            .iter()
            .zip(self.rotor_angles_rad)
            .enumerate()
        {
            let [x, y] = rotor.position_in_body_m;
            let body_from_rotor = Mat4::from_translation(Vec3::new(x, y, mesh::ROTOR_HEIGHT_M))
                * Mat4::from_rotation_z(angle);
            put(SLOT_ROTOR0 + i, world_from_body * body_from_rotor);
        }
        queue.write_buffer(&self.objects_buffer, 0, &objects);
    }

    /// The clear colour in the target's own encoding.
    fn clear_colour(&self) -> wgpu::Color {
        let c = if self.color_format.is_srgb() {
            BACKGROUND_LINEAR
        } else {
            BACKGROUND_LINEAR.map(srgb_encode)
        };
        wgpu::Color {
            r: f64::from(c[0]),
            g: f64::from(c[1]),
            b: f64::from(c[2]),
            a: 1.0,
        }
    }

    /// Record the frame into `encoder`, drawing into `target`, a view of a
    /// texture of [`Renderer::color_format`] and [`Renderer::size`].
    pub fn render_into(&self, encoder: &mut wgpu::CommandEncoder, target: &wgpu::TextureView) {
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("quadlab scene"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: target,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(self.clear_colour()),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &self.depth_view,
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(1.0),
                    store: wgpu::StoreOp::Discard,
                }),
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_bind_group(0, &self.globals_bind_group, &[]);
        let offset = |slot: usize| [self.object_stride * slot as u32];

        pass.set_pipeline(&self.line_pipeline);
        pass.set_bind_group(1, &self.objects_bind_group, &offset(SLOT_WORLD));
        pass.set_vertex_buffer(0, self.world_lines.slice(..));
        pass.draw(0..self.world_line_count, 0..1);
        pass.set_bind_group(1, &self.objects_bind_group, &offset(SLOT_BODY));
        pass.set_vertex_buffer(0, self.body_lines.slice(..));
        pass.draw(0..self.body_line_count, 0..1);

        pass.set_pipeline(&self.lit_pipeline);
        pass.set_vertex_buffer(0, self.body_tris.slice(..));
        pass.draw(0..self.body_tri_count, 0..1);
        pass.set_vertex_buffer(0, self.rotor_tris.slice(..));
        for (i, rotor) in self.layout.rotors.iter().enumerate() {
            pass.set_bind_group(1, &self.objects_bind_group, &offset(SLOT_ROTOR0 + i));
            let range = match rotor.spin {
                Spin::Cw => self.rotor_cw.clone(),
                Spin::Ccw => self.rotor_ccw.clone(),
            };
            pass.draw(range, 0..1);
        }
    }

    /// Record and submit one frame into `target` (see
    /// [`Renderer::render_into`] to record into your own encoder).
    pub fn render(&self, device: &wgpu::Device, queue: &wgpu::Queue, target: &wgpu::TextureView) {
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("quadlab frame"),
        });
        self.render_into(&mut encoder, target);
        queue.submit([encoder.finish()]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn visual_rate_is_capped_and_monotonic() {
        let mut last = 0.0;
        for omega in [0.0f32, 50.0, 200.0, 400.0, 600.0, 1000.0, 3000.0, 1.0e6] {
            let rate = visual_rotor_rate(omega);
            assert!(rate >= last, "not monotonic at {omega}");
            assert!(rate <= MAX_VISUAL_ROTOR_RATE);
            last = rate;
        }
        // 600 rad/s must draw as a clearly moving rotor, below π/2 per frame
        // even at 30 fps.
        let per_frame = visual_rotor_rate(600.0) / 30.0;
        assert!(per_frame > 0.2 && per_frame < core::f32::consts::FRAC_PI_2);
        assert_eq!(visual_rotor_rate(-5.0), 0.0);
        assert_eq!(visual_rotor_rate(f32::NAN), 0.0);
    }

    #[test]
    fn srgb_encode_matches_known_values() {
        // Reference values of the sRGB transfer function; f32 rounding only.
        assert!((srgb_encode(0.0)).abs() < 1e-6);
        assert!((srgb_encode(1.0) - 1.0).abs() < 1e-5);
        assert!((srgb_encode(0.5) - 0.735_357).abs() < 1e-4);
    }
}
