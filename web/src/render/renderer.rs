//! The renderer: `init / resize / update / render`, like the wgpu examples.

use bytemuck::{Pod, Zeroable};
use core::f32::consts::TAU;
use core::ops::Range;
use glam::{Mat3, Mat4, Vec3};
use nalgebra::{Matrix3, Vector3};
use quadlab_core::State;
use quadlab_core::model::state::N_MOTORS;
use wgpu::util::DeviceExt;

use super::camera::OrbitCamera;
use super::mesh::{self, MeshBuilder, TrailVertex, Vertex};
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

/// Segments the trail ring holds (default: 4096); the oldest is
/// overwritten first.
pub const TRAIL_CAPACITY: usize = 4096;
/// Closest spacing of two trail points \[m\] (default: 0.005): a nearer
/// point is not stored, so a hovering vehicle does not fill the ring with
/// one spot and the trail keeps showing the path flown.
pub const TRAIL_MIN_SPACING_M: f32 = 0.005;
/// Opacity of the newest trail segment (default: 0.9); a segment's opacity
/// falls linearly with its age, to nearly 0 for the oldest one stored.
pub const TRAIL_ALPHA: f32 = 0.9;
/// Most extra coordinate frames drawn (default: 32); more are ignored.
pub const MAX_FRAMES: usize = 32;
/// Opacity of the reference-attitude ghost (default: 0.35).
pub const GHOST_ALPHA: f32 = 0.35;
/// Colour of the ghost, linear RGB: pale sky blue.
pub const GHOST_COLOUR_LINEAR: [f32; 3] = mesh::colour::GHOST;
/// Colour of the thrust arrows, linear RGB: magenta.
pub const THRUST_COLOUR_LINEAR: [f32; 3] = mesh::colour::THRUST;
/// Colour of the trail, linear RGB: yellow.
pub const TRAIL_COLOUR_LINEAR: [f32; 3] = mesh::colour::TRAIL;
/// The ghost is drawn this much larger than the body (default: 1.03), so
/// that when the vehicle holds its reference exactly the ghost is a thin
/// translucent shell around it rather than z-fighting with its faces.
const GHOST_SCALE: f32 = 1.03;
/// Gap between the rotor plane and the foot of a thrust arrow \[m\].
const ARROW_FOOT_GAP_M: f32 = 0.004;

const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth24Plus;
/// Object slots: 0 = world, 1 = body, 2.. = rotors, then the ghost.
const N_OBJECTS: usize = 3 + N_MOTORS;
const SLOT_WORLD: usize = 0;
const SLOT_BODY: usize = 1;
const SLOT_ROTOR0: usize = 2;
const SLOT_GHOST: usize = 2 + N_MOTORS;
const ARROW_VERTICES: usize = N_MOTORS * mesh::ARROW_VERTEX_COUNT;
const FRAME_VERTICES: usize = MAX_FRAMES * 6;

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct Globals {
    view_proj: [[f32; 4]; 4],
    eye: [f32; 4],
    light: [f32; 4],
    params: [f32; 4],
    /// Ghost colour (linear RGB) and opacity.
    ghost: [f32; 4],
    /// Trail colour (linear RGB) and the opacity of its newest segment.
    trail_colour: [f32; 4],
    /// Trail ring: x = slot of the newest segment, y = segments drawn,
    /// z = capacity.
    trail: [f32; 4],
}

/// What the last [`Renderer::update`] ignored because it was not finite
/// (or, for frames, beyond [`MAX_FRAMES`]); the rest was drawn.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Rejected {
    /// The vehicle pose (position or attitude): the last pose is kept, and
    /// with it the last arrows, ghost and frames.
    pub state: bool,
    /// Rotors whose thrust was not finite: their arrows are hidden.
    pub thrust_rotors: usize,
    /// The reference attitude: the ghost is hidden.
    pub reference: bool,
    /// Extra frames skipped (non-finite, or beyond [`MAX_FRAMES`]).
    pub frames: usize,
}

impl Rejected {
    /// Was anything ignored?
    pub fn any(&self) -> bool {
        *self != Self::default()
    }
}

/// The trail: a ring of line segments on the CPU, mirrored into a GPU
/// buffer of fixed size (only the segments pushed since the last upload
/// are written).
struct Trail {
    /// Two vertices per segment, [`TRAIL_CAPACITY`] segments; allocated once.
    vertices: Vec<TrailVertex>,
    /// Slot the next segment goes to.
    head: usize,
    /// Segments stored, at most [`TRAIL_CAPACITY`].
    len: usize,
    /// The last point kept: the start of the next segment.
    last: Option<Vec3>,
    /// Segments pushed since the last upload, at most [`TRAIL_CAPACITY`].
    dirty: usize,
    /// Segments the GPU buffer holds, as of the last upload.
    uploaded_len: usize,
}

impl Trail {
    fn new() -> Self {
        Self {
            vertices: vec![TrailVertex::default(); 2 * TRAIL_CAPACITY],
            head: 0,
            len: 0,
            last: None,
            dirty: 0,
            uploaded_len: 0,
        }
    }

    fn push(&mut self, p: Vec3) -> bool {
        if !p.is_finite() {
            return false;
        }
        let Some(last) = self.last else {
            self.last = Some(p);
            return true;
        };
        if last.distance(p) < TRAIL_MIN_SPACING_M {
            return false;
        }
        let slot = self.head;
        let key = slot as f32;
        if let Some(pair) = self.vertices.get_mut(2 * slot..2 * slot + 2) {
            pair[0] = TrailVertex {
                position: last.to_array(),
                slot: key,
            };
            pair[1] = TrailVertex {
                position: p.to_array(),
                slot: key,
            };
        }
        self.head = (self.head + 1) % TRAIL_CAPACITY;
        self.len = (self.len + 1).min(TRAIL_CAPACITY);
        self.dirty = (self.dirty + 1).min(TRAIL_CAPACITY);
        self.last = Some(p);
        true
    }

    fn clear(&mut self) {
        self.head = 0;
        self.len = 0;
        self.last = None;
        self.dirty = 0;
        self.uploaded_len = 0;
    }

    /// The slot ranges pushed since the last upload: at most two (the ring
    /// may wrap); an empty range is `(0, 0)`.
    fn dirty_ranges(&self) -> [(usize, usize); 2] {
        let start = (self.head + TRAIL_CAPACITY - self.dirty) % TRAIL_CAPACITY;
        if self.dirty == TRAIL_CAPACITY {
            [(0, TRAIL_CAPACITY), (0, 0)]
        } else if start + self.dirty <= TRAIL_CAPACITY {
            [(start, start + self.dirty), (0, 0)]
        } else {
            [
                (start, TRAIL_CAPACITY),
                (0, start + self.dirty - TRAIL_CAPACITY),
            ]
        }
    }

    /// Write the segments pushed since the last upload.
    fn upload(&mut self, queue: &wgpu::Queue, buffer: &wgpu::Buffer) {
        let stride = size_of::<TrailVertex>();
        for (from, to) in self.dirty_ranges() {
            if let Some(vertices) = self.vertices.get(2 * from..2 * to)
                && !vertices.is_empty()
            {
                queue.write_buffer(
                    buffer,
                    (2 * from * stride) as u64,
                    bytemuck::cast_slice(vertices),
                );
            }
        }
        self.dirty = 0;
        self.uploaded_len = self.len;
    }

    /// Slot of the newest segment.
    fn newest_slot(&self) -> usize {
        (self.head + TRAIL_CAPACITY - 1) % TRAIL_CAPACITY
    }
}

/// A world point in graphics precision (f64 → f32), for callers that need
/// the vehicle position in glam, e.g. for [`OrbitCamera::track`].
pub fn world_point(p: &Vector3<f64>) -> Vec3 {
    Vec3::new(p.x as f32, p.y as f32, p.z as f32)
}

/// A nalgebra 3×3 matrix in graphics precision (f64 → f32).
fn mat3_from(m: &Matrix3<f64>) -> Mat3 {
    let col = |j: usize| Vec3::new(m[(0, j)] as f32, m[(1, j)] as f32, m[(2, j)] as f32);
    Mat3::from_cols(col(0), col(1), col(2))
}

/// `state`'s attitude as a glam rotation, via the one
/// `State::world_from_body`.
fn world_from_body_of(state: &State) -> Mat3 {
    mat3_from(state.world_from_body().matrix())
}

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct Object {
    model: [[f32; 4]; 4],
}

/// Draws the quadcopter, its body axes, a world grid and the world axes,
/// depth-tested and lit, into any target of one colour format; and, when
/// asked, per-rotor thrust arrows, extra coordinate frames, a fading trail
/// and a translucent ghost of the reference attitude.
pub struct Renderer {
    color_format: wgpu::TextureFormat,
    width: u32,
    height: u32,
    depth_view: wgpu::TextureView,
    lit_pipeline: wgpu::RenderPipeline,
    line_pipeline: wgpu::RenderPipeline,
    ghost_pipeline: wgpu::RenderPipeline,
    trail_pipeline: wgpu::RenderPipeline,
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
    arrow_tris: wgpu::Buffer,
    arrow_vertex_count: u32,
    frame_lines: wgpu::Buffer,
    frame_vertex_count: u32,
    /// Reused every update, so drawing arrows and frames allocates nothing.
    scratch: Vec<Vertex>,
    ghost_visible: bool,
    trail: Trail,
    trail_buffer: wgpu::Buffer,
    rejected: Rejected,
}

/// How one pipeline differs from the others.
struct PipelineSpec<'a> {
    label: &'a str,
    vs: &'a str,
    fs: &'a str,
    vertex: wgpu::VertexBufferLayout<'static>,
    topology: wgpu::PrimitiveTopology,
    /// Translucent: alpha blending, depth test without depth write.
    translucent: bool,
    cull: Option<wgpu::Face>,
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
        let pipeline = |spec: PipelineSpec| {
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(spec.label),
                layout: Some(&pipeline_layout),
                vertex: wgpu::VertexState {
                    module: &shader,
                    entry_point: Some(spec.vs),
                    compilation_options: Default::default(),
                    buffers: &[Some(spec.vertex)],
                },
                primitive: wgpu::PrimitiveState {
                    topology: spec.topology,
                    cull_mode: spec.cull,
                    ..Default::default()
                },
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: DEPTH_FORMAT,
                    depth_write_enabled: Some(!spec.translucent),
                    depth_compare: Some(wgpu::CompareFunction::LessEqual),
                    stencil: Default::default(),
                    bias: Default::default(),
                }),
                multisample: Default::default(),
                fragment: Some(wgpu::FragmentState {
                    module: &shader,
                    entry_point: Some(spec.fs),
                    compilation_options: Default::default(),
                    targets: &[Some(wgpu::ColorTargetState {
                        format: color_format,
                        blend: spec.translucent.then_some(wgpu::BlendState::ALPHA_BLENDING),
                        write_mask: wgpu::ColorWrites::ALL,
                    })],
                }),
                multiview_mask: None,
                cache: None,
            })
        };
        let lit_pipeline = pipeline(PipelineSpec {
            label: "quadlab lit",
            vs: "vs_main",
            fs: "fs_lit",
            vertex: Vertex::layout(),
            topology: wgpu::PrimitiveTopology::TriangleList,
            translucent: false,
            // Flat blades are seen from both sides; boxes are closed.
            cull: None,
        });
        let line_pipeline = pipeline(PipelineSpec {
            label: "quadlab lines",
            vs: "vs_main",
            fs: "fs_line",
            vertex: Vertex::layout(),
            topology: wgpu::PrimitiveTopology::LineList,
            translucent: false,
            cull: None,
        });
        let ghost_pipeline = pipeline(PipelineSpec {
            label: "quadlab ghost",
            vs: "vs_main",
            fs: "fs_ghost",
            vertex: Vertex::layout(),
            topology: wgpu::PrimitiveTopology::TriangleList,
            translucent: true,
            // Only the near faces of the closed boxes: one layer of tint.
            cull: Some(wgpu::Face::Back),
        });
        let trail_pipeline = pipeline(PipelineSpec {
            label: "quadlab trail",
            vs: "vs_trail",
            fs: "fs_trail",
            vertex: TrailVertex::layout(),
            topology: wgpu::PrimitiveTopology::LineList,
            translucent: true,
            cull: None,
        });

        let layout = RotorLayout::default();
        let world = mesh::world_mesh(3.0, 0.5);
        let body = mesh::body_mesh(&layout);
        let axes = mesh::axes_mesh(0.3);
        let cw = mesh::rotor_mesh(Spin::Cw);
        let ccw = mesh::rotor_mesh(Spin::Ccw);
        let rotor_cw = 0..count(&cw);
        let rotor_ccw = count(&cw)..count(&cw).saturating_add(count(&ccw));
        let rotors: Vec<Vertex> = cw.into_iter().chain(ccw).collect();
        let dynamic = |label, size: usize, usage| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: size as u64,
                usage: usage | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            })
        };
        let vertex_size = size_of::<Vertex>();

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
            ghost_pipeline,
            trail_pipeline,
            arrow_tris: dynamic(
                "quadlab thrust arrows",
                ARROW_VERTICES * vertex_size,
                wgpu::BufferUsages::VERTEX,
            ),
            arrow_vertex_count: 0,
            frame_lines: dynamic(
                "quadlab frames",
                FRAME_VERTICES * vertex_size,
                wgpu::BufferUsages::VERTEX,
            ),
            frame_vertex_count: 0,
            scratch: Vec::with_capacity(ARROW_VERTICES.max(FRAME_VERTICES)),
            ghost_visible: false,
            trail: Trail::new(),
            trail_buffer: dynamic(
                "quadlab trail",
                2 * TRAIL_CAPACITY * size_of::<TrailVertex>(),
                wgpu::BufferUsages::VERTEX,
            ),
            rejected: Rejected::default(),
        }
    }

    /// What the last [`Renderer::update`] ignored as non-finite.
    pub fn rejected(&self) -> Rejected {
        self.rejected
    }

    /// Add the vehicle position `position_m` (world frame \[m\]) to the
    /// trail; shown from the next [`Renderer::update`]. The ring holds the
    /// last [`TRAIL_CAPACITY`] segments and fades them with age. Returns
    /// whether the point was kept: a non-finite point, or one within
    /// [`TRAIL_MIN_SPACING_M`] of the last one kept, is not. Allocates
    /// nothing.
    pub fn push_trail(&mut self, position_m: &Vector3<f64>) -> bool {
        self.trail.push(world_point(position_m))
    }

    /// Forget the trail (e.g. on reset); takes effect at once.
    pub fn clear_trail(&mut self) {
        self.trail.clear();
    }

    /// Segments in the trail, 0…[`TRAIL_CAPACITY`].
    pub fn trail_len(&self) -> usize {
        self.trail.len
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
    /// [`visual_rotor_rate`] of each rotor speed. Uploads the trail points
    /// pushed since the last update.
    ///
    /// This is the one place where nalgebra (f64, `quadlab-core`) becomes
    /// glam (f32, graphics). A non-finite state keeps the last pose (and its
    /// arrows, ghost and frames); a non-finite thrust hides that arrow, a
    /// non-finite reference hides the ghost, a non-finite frame is skipped.
    /// [`Renderer::rejected`] tells which.
    pub fn update(
        &mut self,
        queue: &wgpu::Queue,
        scene: &SceneInput,
        camera: &OrbitCamera,
        dt_secs: f32,
    ) {
        // --- the nalgebra → glam boundary ---
        let state = &scene.state;
        let world_from_body_rot = world_from_body_of(state);
        let position = world_point(&state.position);
        let rotor_speeds = state.rotor_speeds.map(|w| w as f32);
        let thrust_n = scene.thrust_n.map(|t| t.map(|f| f as f32));
        let world_from_reference = scene.reference_euler_rad.map(|[roll, pitch, yaw]| {
            let mut reference = *state;
            reference.euler = Vector3::new(roll, pitch, yaw);
            world_from_body_of(&reference)
        });
        // --- glam only from here ---
        let mut rejected = Rejected::default();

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

        if self.trail.dirty > 0 || self.trail.uploaded_len != self.trail.len {
            self.trail.upload(queue, &self.trail_buffer);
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
            ghost: Vec3::from_array(GHOST_COLOUR_LINEAR)
                .extend(GHOST_ALPHA)
                .to_array(),
            trail_colour: Vec3::from_array(TRAIL_COLOUR_LINEAR)
                .extend(TRAIL_ALPHA)
                .to_array(),
            trail: [
                self.trail.newest_slot() as f32,
                self.trail.uploaded_len as f32,
                TRAIL_CAPACITY as f32,
                0.0,
            ],
        };
        queue.write_buffer(&self.globals_buffer, 0, bytemuck::bytes_of(&globals));

        let world_from_body = if world_from_body_rot.is_finite() && position.is_finite() {
            Mat4::from_translation(position) * Mat4::from_mat3(world_from_body_rot)
        } else {
            // Keep the last pose drawn, with its arrows, ghost and frames.
            rejected.state = true;
            self.rejected = rejected;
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
        self.ghost_visible = false;
        if let Some(world_from_reference) = world_from_reference {
            if world_from_reference.is_finite() {
                self.ghost_visible = true;
                put(
                    SLOT_GHOST,
                    Mat4::from_translation(position)
                        * Mat4::from_mat3(world_from_reference)
                        * Mat4::from_scale(Vec3::splat(GHOST_SCALE)),
                );
            } else {
                rejected.reference = true;
            }
        }
        queue.write_buffer(&self.objects_buffer, 0, &objects);

        rejected.thrust_rotors = self.update_arrows(queue, scene, thrust_n);
        rejected.frames = self.update_frames(queue, scene);
        self.rejected = rejected;
    }

    /// Rebuild the thrust arrows in the body frame; returns how many rotors
    /// had a non-finite thrust.
    fn update_arrows(
        &mut self,
        queue: &wgpu::Queue,
        scene: &SceneInput,
        thrust_n: Option<[f32; N_MOTORS]>,
    ) -> usize {
        let Some(thrust_n) = thrust_n else {
            self.arrow_vertex_count = 0;
            return 0;
        };
        let scale = if scene.thrust_arrow_m_per_n.is_finite() && scene.thrust_arrow_m_per_n > 0.0 {
            scene.thrust_arrow_m_per_n
        } else {
            SceneInput::DEFAULT_THRUST_ARROW_M_PER_N
        };
        let mut m = MeshBuilder {
            vertices: core::mem::take(&mut self.scratch),
        };
        m.vertices.clear();
        let mut bad = 0;
        for (rotor, thrust) in self.layout.rotors.iter().zip(thrust_n) {
            let length = if thrust.is_finite() {
                (thrust * scale).clamp(0.0, SceneInput::MAX_THRUST_ARROW_M)
            } else {
                bad += 1;
                0.0
            };
            let [x, y] = rotor.position_in_body_m;
            let foot = Vec3::new(x, y, mesh::ROTOR_HEIGHT_M + ARROW_FOOT_GAP_M);
            m.arrow(foot, length, mesh::colour::THRUST);
        }
        let n = m.vertices.len().min(ARROW_VERTICES);
        if let Some(vertices) = m.vertices.get(..n) {
            queue.write_buffer(&self.arrow_tris, 0, bytemuck::cast_slice(vertices));
        }
        self.arrow_vertex_count = u32::try_from(n).unwrap_or(0);
        self.scratch = m.vertices;
        bad
    }

    /// Rebuild the extra frames' axes in the world frame; returns how many
    /// frames were skipped.
    fn update_frames(&mut self, queue: &wgpu::Queue, scene: &SceneInput) -> usize {
        let length = if scene.frame_axis_length_m.is_finite() && scene.frame_axis_length_m > 0.0 {
            scene.frame_axis_length_m
        } else {
            SceneInput::DEFAULT_FRAME_AXIS_LENGTH_M
        };
        let mut m = MeshBuilder {
            vertices: core::mem::take(&mut self.scratch),
        };
        m.vertices.clear();
        let mut skipped = 0;
        for (world_from_frame, origin) in &scene.frames {
            let axes = mat3_from(world_from_frame);
            let origin = world_point(origin);
            if m.vertices.len() >= FRAME_VERTICES || !(axes.is_finite() && origin.is_finite()) {
                skipped += 1;
                continue;
            }
            let colours = [mesh::colour::X, mesh::colour::Y, mesh::colour::Z];
            for (j, colour) in colours.into_iter().enumerate() {
                m.line(origin, origin + axes.col(j) * length, colour);
            }
        }
        let n = m.vertices.len().min(FRAME_VERTICES);
        if let Some(vertices) = m.vertices.get(..n)
            && !vertices.is_empty()
        {
            queue.write_buffer(&self.frame_lines, 0, bytemuck::cast_slice(vertices));
        }
        self.frame_vertex_count = u32::try_from(n).unwrap_or(0);
        self.scratch = m.vertices;
        skipped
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
        if self.frame_vertex_count > 0 {
            pass.set_vertex_buffer(0, self.frame_lines.slice(..));
            pass.draw(0..self.frame_vertex_count, 0..1);
        }
        pass.set_bind_group(1, &self.objects_bind_group, &offset(SLOT_BODY));
        pass.set_vertex_buffer(0, self.body_lines.slice(..));
        pass.draw(0..self.body_line_count, 0..1);

        pass.set_pipeline(&self.lit_pipeline);
        pass.set_vertex_buffer(0, self.body_tris.slice(..));
        pass.draw(0..self.body_tri_count, 0..1);
        if self.arrow_vertex_count > 0 {
            pass.set_vertex_buffer(0, self.arrow_tris.slice(..));
            pass.draw(0..self.arrow_vertex_count, 0..1);
        }
        pass.set_vertex_buffer(0, self.rotor_tris.slice(..));
        for (i, rotor) in self.layout.rotors.iter().enumerate() {
            pass.set_bind_group(1, &self.objects_bind_group, &offset(SLOT_ROTOR0 + i));
            let range = match rotor.spin {
                Spin::Cw => self.rotor_cw.clone(),
                Spin::Ccw => self.rotor_ccw.clone(),
            };
            pass.draw(range, 0..1);
        }

        // Translucent last, without depth writes: the trail, then the ghost.
        let trail_vertices = u32::try_from(2 * self.trail.uploaded_len).unwrap_or(0);
        if trail_vertices > 0 {
            pass.set_pipeline(&self.trail_pipeline);
            pass.set_vertex_buffer(0, self.trail_buffer.slice(..));
            pass.draw(0..trail_vertices, 0..1);
        }
        if self.ghost_visible {
            pass.set_pipeline(&self.ghost_pipeline);
            pass.set_bind_group(1, &self.objects_bind_group, &offset(SLOT_GHOST));
            pass.set_vertex_buffer(0, self.body_tris.slice(..));
            pass.draw(0..self.body_tri_count, 0..1);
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
    fn trail_ring_keeps_spaced_points_and_wraps() {
        let mut trail = Trail::new();
        assert!(!trail.push(Vec3::NAN));
        assert!(trail.push(Vec3::ZERO)); // the first point starts the trail
        assert_eq!(trail.len, 0);
        assert!(!trail.push(Vec3::new(TRAIL_MIN_SPACING_M / 2.0, 0.0, 0.0)));
        let step = 2.0 * TRAIL_MIN_SPACING_M;
        for i in 1..=10 {
            assert!(trail.push(Vec3::new(i as f32 * step, 0.0, 0.0)));
        }
        assert_eq!((trail.len, trail.head, trail.dirty), (10, 10, 10));
        assert_eq!(trail.dirty_ranges(), [(0, 10), (0, 0)]);
        // Segment 3 runs from point 3 to point 4, both keyed by slot 3.
        let seg = &trail.vertices[6..8];
        assert_eq!(seg[0].position[0], 3.0 * step);
        assert_eq!(seg[1].position[0], 4.0 * step);
        assert_eq!((seg[0].slot, seg[1].slot), (3.0, 3.0));
        trail.dirty = 0;

        // Wrap: 4 more segments than the ring holds.
        for i in 11..=(TRAIL_CAPACITY + 14) {
            assert!(trail.push(Vec3::new(i as f32 * step, 0.0, 0.0)));
        }
        assert_eq!(trail.len, TRAIL_CAPACITY);
        assert_eq!(trail.head, 14);
        assert_eq!(trail.newest_slot(), 13);
        assert_eq!(trail.dirty_ranges(), [(0, TRAIL_CAPACITY), (0, 0)]);
        trail.dirty = 0;
        for i in 0..20 {
            let x = (TRAIL_CAPACITY + 15 + i) as f32 * step;
            assert!(trail.push(Vec3::new(x, 0.0, 0.0)));
        }
        assert_eq!(trail.dirty_ranges(), [(14, 34), (0, 0)]);
        // A dirty range across the end of the ring splits in two.
        trail.dirty = 40;
        assert_eq!(
            trail.dirty_ranges(),
            [(TRAIL_CAPACITY - 6, TRAIL_CAPACITY), (0, 34)]
        );
        trail.clear();
        assert_eq!((trail.len, trail.head, trail.last), (0, 0, None));
    }

    #[test]
    fn srgb_encode_matches_known_values() {
        // Reference values of the sRGB transfer function; f32 rounding only.
        assert!((srgb_encode(0.0)).abs() < 1e-6);
        assert!((srgb_encode(1.0) - 1.0).abs() < 1e-5);
        assert!((srgb_encode(0.5) - 0.735_357).abs() < 1e-4);
    }
}
