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

    /// A flat triangle with normal `n`.
    fn triangle(&mut self, a: Vec3, b: Vec3, c: Vec3, n: Vec3, colour: [f32; 3]) {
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

/// The world grid on z = 0, ±`half_extent_m` with lines every `spacing_m`,
/// followed by the world axes (1 m, x red, y green, z blue). Lines.
pub(crate) fn world_mesh(half_extent_m: f32, spacing_m: f32) -> Vec<Vertex> {
    let mut m = MeshBuilder::default();
    let n = (half_extent_m / spacing_m).round() as i32;
    let h = n as f32 * spacing_m;
    for i in -n..=n {
        let t = i as f32 * spacing_m;
        m.line(Vec3::new(t, -h, 0.0), Vec3::new(t, h, 0.0), colour::GRID);
        m.line(Vec3::new(-h, t, 0.0), Vec3::new(h, t, 0.0), colour::GRID);
    }
    m.vertices.extend(axes_mesh(1.0));
    m.vertices
}

#[cfg(test)]
mod tests {
    use super::*;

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
        for (a, b) in cw.iter().zip(&ccw) {
            // Mirror in the blade's own axis: same x, y negated.
            assert!((a.position[0] - b.position[0]).abs() < 1e-6);
            assert!((a.position[1] + b.position[1]).abs() < 1e-6);
        }
        assert_ne!(cw[0].colour, ccw[0].colour);
    }

    #[test]
    fn mesh_sizes_do_not_depend_on_layout() {
        let a = body_mesh(&RotorLayout::default());
        let b = body_mesh(&RotorLayout::x_layout(0.3));
        assert_eq!(a.len(), b.len());
    }
}
