//! Vertices and the meshes of the scene, built once on the CPU.
//!
//! Everything is in metres; body meshes are in the body frame (x forward,
//! y left, z up), world meshes in the world frame.

use bytemuck::{Pod, Zeroable};
use glam::{Vec2, Vec3};

use super::scene::{RotorLayout, Spin};

/// One vertex of the scene: position, normal (ignored by lines) and linear
/// RGB colour.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct Vertex {
    /// Position in the mesh's frame \[m\].
    pub position: [f32; 3],
    /// Unit normal in the mesh's frame (unused for lines).
    pub normal: [f32; 3],
    /// Linear RGB colour, each 0…1.
    pub colour: [f32; 3],
}

impl Vertex {
    /// The vertex buffer layout matching `scene.wgsl`'s `VertexInput`.
    pub const ATTRIBUTES: [wgpu::VertexAttribute; 3] =
        wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Float32x3];

    /// The buffer layout for [`Vertex`].
    pub fn layout() -> wgpu::VertexBufferLayout<'static> {
        wgpu::VertexBufferLayout {
            array_stride: core::mem::size_of::<Vertex>() as wgpu::BufferAddress,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &Self::ATTRIBUTES,
        }
    }
}

/// Linear RGB colours of the scene.
pub(crate) mod colour {
    /// The body: orange, recognisable after lighting (red > green > blue
    /// by clear margins, see `probe::is_body_colour`).
    pub const BODY: [f32; 3] = [0.90, 0.30, 0.02];
    /// Arms and motor hubs: dark grey.
    pub const ARM: [f32; 3] = [0.10, 0.10, 0.12];
    /// Clockwise rotors: Okabe–Ito blue — dark.
    pub const ROTOR_CW: [f32; 3] = [0.0, 0.17, 0.45];
    /// Counter-clockwise rotors: pale cream — light. CW/CCW differ in
    /// lightness and along the blue–yellow axis, so they stay apart under
    /// protanopia, deuteranopia and tritanopia (and in greyscale).
    pub const ROTOR_CCW: [f32; 3] = [0.85, 0.80, 0.55];
    /// The tip of each blade's leading edge: near black.
    pub const BLADE_TIP: [f32; 3] = [0.02, 0.02, 0.02];
    /// Grid lines: grey.
    pub const GRID: [f32; 3] = [0.12, 0.12, 0.13];
    /// x axis: red.
    pub const X: [f32; 3] = [1.0, 0.05, 0.05];
    /// y axis: green.
    pub const Y: [f32; 3] = [0.05, 0.8, 0.05];
    /// z axis: blue.
    pub const Z: [f32; 3] = [0.1, 0.2, 1.0];
    /// Thrust arrows: magenta, unlike every other colour of the scene (see
    /// `probe::is_thrust_colour`).
    pub const THRUST: [f32; 3] = [0.75, 0.03, 0.55];
    /// The trail: Okabe–Ito yellow (sRGB 240, 228, 66), faded by alpha.
    pub const TRAIL: [f32; 3] = [0.87, 0.77, 0.055];
    /// The reference-attitude ghost: pale sky blue, drawn translucent.
    pub const GHOST: [f32; 3] = [0.45, 0.75, 1.0];
}

/// One vertex of the trail: a world position and the ring slot it was
/// written to, from which the shader computes its age.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub(crate) struct TrailVertex {
    /// Position, world frame \[m\].
    pub(crate) position: [f32; 3],
    /// Ring slot of the segment, 0…capacity−1 (an exact small integer).
    pub(crate) slot: f32,
}

impl TrailVertex {
    const ATTRIBUTES: [wgpu::VertexAttribute; 2] =
        wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32];

    /// The buffer layout matching `scene.wgsl`'s `TrailInput`.
    pub(crate) fn layout() -> wgpu::VertexBufferLayout<'static> {
        wgpu::VertexBufferLayout {
            array_stride: core::mem::size_of::<TrailVertex>() as wgpu::BufferAddress,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &Self::ATTRIBUTES,
        }
    }
}

/// Rotor blade radius \[m\] (default: 0.11), less than half the distance
/// between neighbouring hubs of the default layout (0.318 m).
pub(crate) const ROTOR_RADIUS_M: f32 = 0.11;
/// Height of the rotor plane above the body origin \[m\].
pub(crate) const ROTOR_HEIGHT_M: f32 = 0.035;

/// A growing list of vertices.
#[derive(Default)]
pub(crate) struct MeshBuilder {
    pub(crate) vertices: Vec<Vertex>,
}

impl MeshBuilder {
    fn vertex(&mut self, p: Vec3, n: Vec3, colour: [f32; 3]) {
        self.vertices.push(Vertex {
            position: p.to_array(),
            normal: n.to_array(),
            colour,
        });
    }

    /// A line segment (two vertices of a line list).
    pub(crate) fn line(&mut self, a: Vec3, b: Vec3, colour: [f32; 3]) {
        self.vertex(a, Vec3::Z, colour);
        self.vertex(b, Vec3::Z, colour);
    }

    /// A flat triangle with normal `n`, wound counter-clockwise seen from
    /// the side `n` points to (wgpu's default front face), so that a
    /// pipeline may cull back faces.
    fn triangle(&mut self, a: Vec3, b: Vec3, c: Vec3, n: Vec3, colour: [f32; 3]) {
        let (b, c) = if (b - a).cross(c - a).dot(n) < 0.0 {
            (c, b)
        } else {
            (b, c)
        };
        self.vertex(a, n, colour);
        self.vertex(b, n, colour);
        self.vertex(c, n, colour);
    }

    /// A flat quad `a b c d` (in order around its edge) with normal `n`.
    fn quad(&mut self, [a, b, c, d]: [Vec3; 4], n: Vec3, colour: [f32; 3]) {
        self.triangle(a, b, c, n, colour);
        self.triangle(a, c, d, n, colour);
    }

    /// A box from `centre` with half extents `half` along the directions
    /// `x` and `y` (unit, perpendicular, in the x-y plane) and z.
    pub(crate) fn oriented_box(&mut self, centre: Vec3, x: Vec3, half: Vec3, colour: [f32; 3]) {
        let y = Vec3::Z.cross(x);
        let axes = [x, y, Vec3::Z];
        for (i, &n) in axes.iter().enumerate() {
            let u = axes[(i + 1) % 3];
            let v = axes[(i + 2) % 3];
            let (hn, hu, hv) = (half[i], half[(i + 1) % 3], half[(i + 2) % 3]);
            for sign in [1.0, -1.0] {
                let c = centre + sign * hn * n;
                let corners = [
                    c - hu * u - hv * v,
                    c + hu * u - hv * v,
                    c + hu * u + hv * v,
                    c - hu * u + hv * v,
                ];
                self.quad(corners, sign * n, colour);
            }
        }
    }
}

/// Vertices of one thrust arrow: a box shaft (36) and a pyramid head (18).
pub(crate) const ARROW_VERTEX_COUNT: usize = 36 + 18;
/// Head length of a full-size thrust arrow \[m\].
const ARROW_HEAD_M: f32 = 0.045;
/// Half width of the head of a full-size thrust arrow \[m\].
const ARROW_HEAD_HALF_WIDTH_M: f32 = 0.016;
/// Half width of a thrust arrow's shaft \[m\].
const ARROW_SHAFT_HALF_WIDTH_M: f32 = 0.0045;

impl MeshBuilder {
    /// A square pyramid with its base centred on `base`, `half_width`
    /// \[m\] wide each side of it in x and y, and its apex `height` \[m\]
    /// above along +z. 18 vertices, normals outwards.
    fn pyramid(&mut self, base: Vec3, half_width: f32, height: f32, colour: [f32; 3]) {
        let apex = base + Vec3::Z * height;
        let corner = |sx: f32, sy: f32| base + Vec3::new(sx * half_width, sy * half_width, 0.0);
        let corners = [
            corner(1.0, 1.0),
            corner(-1.0, 1.0),
            corner(-1.0, -1.0),
            corner(1.0, -1.0),
        ];
        let centre = base + Vec3::Z * (height / 4.0);
        for i in 0..4 {
            let (a, b) = (corners[i], corners[(i + 1) % 4]);
            let mut n = (b - a).cross(apex - a).normalize_or_zero();
            if n.dot((a + b + apex) / 3.0 - centre) < 0.0 {
                n = -n;
            }
            self.triangle(a, b, apex, n, colour);
        }
        self.quad(corners, -Vec3::Z, colour);
    }

    /// A thrust arrow from `base` along +z, `length_m` \[m\] long (≥ 0):
    /// a thin shaft and a head of [`ARROW_HEAD_M`], shrunk in proportion
    /// when the arrow is shorter than 2.5 heads. Always
    /// [`ARROW_VERTEX_COUNT`] vertices (degenerate at length 0).
    pub(crate) fn arrow(&mut self, base: Vec3, length_m: f32, colour: [f32; 3]) {
        let length = if length_m.is_finite() {
            length_m.max(0.0)
        } else {
            0.0
        };
        let head = ARROW_HEAD_M.min(0.4 * length);
        let head_half_width = ARROW_HEAD_HALF_WIDTH_M * head / ARROW_HEAD_M;
        let shaft = length - head;
        let shaft_half_width = ARROW_SHAFT_HALF_WIDTH_M.min(head_half_width);
        self.oriented_box(
            base + Vec3::Z * (shaft / 2.0),
            Vec3::X,
            Vec3::new(shaft_half_width, shaft_half_width, shaft / 2.0),
            colour,
        );
        self.pyramid(base + Vec3::Z * shaft, head_half_width, head, colour);
    }
}

/// The body (orange box, longer along x so the heading shows), the four
/// arms and motor hubs, in the body frame. Lit triangles.
pub(crate) fn body_mesh(layout: &RotorLayout) -> Vec<Vertex> {
    let mut m = MeshBuilder::default();
    m.oriented_box(
        Vec3::ZERO,
        Vec3::X,
        Vec3::new(0.075, 0.05, 0.022),
        colour::BODY,
    );
    // A nose on the front, also orange, so +x is obvious from any side.
    m.oriented_box(
        Vec3::new(0.09, 0.0, 0.0),
        Vec3::X,
        Vec3::new(0.02, 0.025, 0.015),
        colour::BODY,
    );
    for rotor in &layout.rotors {
        let hub = Vec2::from_array(rotor.position_in_body_m);
        let length = hub.length();
        let dir = hub.normalize_or(Vec2::X).extend(0.0);
        let centre = (hub / 2.0).extend(0.0);
        m.oriented_box(
            centre,
            dir,
            Vec3::new(length / 2.0, 0.009, 0.006),
            colour::ARM,
        );
        m.oriented_box(
            hub.extend(ROTOR_HEIGHT_M / 2.0),
            dir,
            Vec3::new(0.014, 0.014, ROTOR_HEIGHT_M / 2.0),
            colour::ARM,
        );
    }
    m.vertices
}

/// One two-bladed rotor around its own hub (origin, rotor plane z = 0).
///
/// The blades are asymmetric so the direction of rotation is visible in a
/// still picture: the leading edge is straight and ends in a wide, dark tip
/// ("a saw tooth pointing forward"); the trailing edge tapers. The colour
/// is [`colour::ROTOR_CW`] or [`colour::ROTOR_CCW`]. Lit triangles,
/// visible from both sides.
pub(crate) fn rotor_mesh(spin: Spin) -> Vec<Vertex> {
    let mut m = MeshBuilder::default();
    let (body_colour, s) = match spin {
        // CCW: a blade along +x moves towards +y, so +y is the leading side.
        Spin::Ccw => (colour::ROTOR_CCW, 1.0),
        Spin::Cw => (colour::ROTOR_CW, -1.0),
    };
    let r = ROTOR_RADIUS_M;
    for blade in 0..2 {
        let (sin, cos) = (blade as f32 * core::f32::consts::PI).sin_cos();
        let rot = |x: f32, y: f32| Vec3::new(cos * x - sin * s * y, sin * x + cos * s * y, 0.0);
        // Outline in blade coordinates (x along the blade, y leading side).
        let root_trail = rot(0.012, -0.006);
        let root_lead = rot(0.012, 0.010);
        let mid_lead = rot(0.78 * r, 0.026);
        let mid_trail = rot(0.78 * r, -0.002);
        let tip_lead = rot(r, 0.030);
        let tip_trail = rot(r, 0.008);
        m.quad(
            [root_trail, mid_trail, mid_lead, root_lead],
            Vec3::Z,
            body_colour,
        );
        m.quad(
            [mid_trail, tip_trail, tip_lead, mid_lead],
            Vec3::Z,
            colour::BLADE_TIP,
        );
    }
    m.vertices
}

/// Body axes from the body origin, `length_m` long: x red, y green, z blue.
/// Lines.
pub(crate) fn axes_mesh(length_m: f32) -> Vec<Vertex> {
    let mut m = MeshBuilder::default();
    m.line(Vec3::ZERO, Vec3::X * length_m, colour::X);
    m.line(Vec3::ZERO, Vec3::Y * length_m, colour::Y);
    m.line(Vec3::ZERO, Vec3::Z * length_m, colour::Z);
    m.vertices
}

/// How far below z = 0 the world grid is drawn \[m\] (default: 0.001).
pub(crate) const GRID_DROP_M: f32 = 0.001;

/// The world grid, ±`half_extent_m` with lines every `spacing_m`, just
/// below z = 0 ([`GRID_DROP_M`]), followed by the world axes (1 m, x red,
/// y green, z blue). Lines.
///
/// The drop keeps the world x and y axes in front of the grid lines they
/// lie on: at equal depth, rounding decided, and SwiftShader's WebGL2 hid
/// the axes under the grid.
///
/// Each grid line is drawn as one segment per cell: SwiftShader (headless
/// Chromium's GPU, WebGL2 and WebGPU) drops a whole line that reaches behind
/// the camera instead of clipping it, so with the camera low over the grid
/// (the lesson widgets' scenes) long lines vanished; short ones lose only
/// the piece that crosses the camera plane.
pub(crate) fn world_mesh(half_extent_m: f32, spacing_m: f32) -> Vec<Vertex> {
    let mut m = MeshBuilder::default();
    let n = (half_extent_m / spacing_m).round() as i32;
    let z = -GRID_DROP_M;
    for i in -n..=n {
        let t = i as f32 * spacing_m;
        for j in -n..n {
            let (a, b) = (j as f32 * spacing_m, (j + 1) as f32 * spacing_m);
            m.line(Vec3::new(t, a, z), Vec3::new(t, b, z), colour::GRID);
            m.line(Vec3::new(a, t, z), Vec3::new(b, t, z), colour::GRID);
        }
    }
    m.vertices.extend(axes_mesh(1.0));
    m.vertices
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_lines_are_one_segment_per_cell_below_the_axes() {
        let world = world_mesh(3.0, 0.5);
        let axes = axes_mesh(1.0);
        assert_eq!(world[world.len() - axes.len()..], axes[..]);
        let grid = &world[..world.len() - axes.len()];
        // 13 lines each way, 12 cells long, two vertices per segment.
        assert_eq!(grid.len(), 2 * 13 * 12 * 2);
        for pair in grid.chunks_exact(2) {
            let (a, b) = (Vec3::from(pair[0].position), Vec3::from(pair[1].position));
            // Exact multiples of 0.5 in f32.
            assert_eq!((a - b).length(), 0.5, "{a} {b}");
            assert!(a.abs().max_element() <= 3.0 && b.abs().max_element() <= 3.0);
            assert!(a.z == -GRID_DROP_M && b.z == -GRID_DROP_M);
        }
    }

    #[test]
    fn box_normals_point_outwards() {
        let mut m = MeshBuilder::default();
        m.oriented_box(Vec3::ZERO, Vec3::X, Vec3::new(1.0, 2.0, 3.0), [1.0; 3]);
        assert_eq!(m.vertices.len(), 36);
        for v in &m.vertices {
            let p = Vec3::from_array(v.position);
            let n = Vec3::from_array(v.normal);
            assert!(p.dot(n) > 0.0, "{p} {n}");
        }
    }

    #[test]
    fn cw_and_ccw_rotors_are_mirror_images() {
        let cw = rotor_mesh(Spin::Cw);
        let ccw = rotor_mesh(Spin::Ccw);
        assert_eq!(cw.len(), ccw.len());
        for (a, b) in cw.chunks_exact(3).zip(ccw.chunks_exact(3)) {
            // Mirror in the blade's own axis: same x, y negated. Mirroring
            // reverses the winding, which `triangle` restores, so the
            // vertices of a triangle may come in another order.
            for va in a {
                assert!(
                    b.iter()
                        .any(|vb| (va.position[0] - vb.position[0]).abs() < 1e-6
                            && (va.position[1] + vb.position[1]).abs() < 1e-6),
                    "{va:?} has no mirror image in {b:?}"
                );
            }
        }
        assert_ne!(cw[0].colour, ccw[0].colour);
    }

    /// Every triangle of the body is wound counter-clockwise seen from
    /// outside, so the ghost's pipeline can cull back faces.
    #[test]
    fn body_triangles_face_their_normals() {
        let body = body_mesh(&RotorLayout::default());
        for tri in body.chunks_exact(3) {
            let [a, b, c] = [0, 1, 2].map(|i| Vec3::from_array(tri[i].position));
            let n = Vec3::from_array(tri[0].normal);
            assert!((b - a).cross(c - a).dot(n) > 0.0, "{a} {b} {c} n {n}");
        }
    }

    #[test]
    fn arrows_have_a_fixed_size_and_their_length() {
        for length in [0.0f32, 0.01, 0.05, 0.225, 0.9, f32::NAN, -1.0] {
            let mut m = MeshBuilder::default();
            let base = Vec3::new(0.1, -0.2, 0.04);
            m.arrow(base, length, colour::THRUST);
            assert_eq!(m.vertices.len(), ARROW_VERTEX_COUNT, "length {length}");
            let top = m
                .vertices
                .iter()
                .map(|v| v.position[2])
                .fold(f32::NEG_INFINITY, f32::max);
            let expected = if length.is_finite() {
                length.max(0.0)
            } else {
                0.0
            };
            // Sums of a few f32 values of order 0.1: rounding only.
            assert!(
                (top - base.z - expected).abs() < 1e-6,
                "{length}: top {top}"
            );
            for tri in m.vertices.chunks_exact(3) {
                let [a, b, c] = [0, 1, 2].map(|i| Vec3::from_array(tri[i].position));
                let n = Vec3::from_array(tri[0].normal);
                assert!((b - a).cross(c - a).dot(n) >= 0.0);
            }
        }
    }

    #[test]
    fn mesh_sizes_do_not_depend_on_layout() {
        let a = body_mesh(&RotorLayout::default());
        let b = body_mesh(&RotorLayout::x_layout(0.3));
        assert_eq!(a.len(), b.len());
    }
}
