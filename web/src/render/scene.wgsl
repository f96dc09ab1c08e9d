// The QuadLab 3D view: lit triangles and unlit lines, z-up world; and the
// translucent materials drawn last without depth writes: the ghost of the
// reference attitude and the fading trail.
// WebGL2-safe: uniform buffers only, vec4-aligned members.

struct Globals {
    view_proj: mat4x4<f32>,
    // Camera position, world frame [m]; w unused.
    eye: vec4<f32>,
    // Unit direction towards the light, world frame; w = ambient (0..1).
    light: vec4<f32>,
    // x = 1 when the target is not sRGB and the shader must encode.
    params: vec4<f32>,
    // Ghost colour (linear RGB) and opacity.
    ghost: vec4<f32>,
    // Trail colour (linear RGB) and the opacity of its newest segment.
    trail_colour: vec4<f32>,
    // Trail ring: x = slot of the newest segment, y = segments drawn,
    // z = capacity (all exact small integers).
    trail: vec4<f32>,
};

struct Object {
    // model = world_from_mesh: a rotation and a translation only, so it
    // also transforms normals.
    model: mat4x4<f32>,
};

@group(0) @binding(0) var<uniform> globals: Globals;
@group(1) @binding(0) var<uniform> object: Object;

struct VertexInput {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) colour: vec3<f32>,
};

struct VertexOutput {
    @builtin(position) clip: vec4<f32>,
    @location(0) world_pos: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) colour: vec3<f32>,
};

@vertex
fn vs_main(v: VertexInput) -> VertexOutput {
    let world = object.model * vec4<f32>(v.position, 1.0);
    var out: VertexOutput;
    out.clip = globals.view_proj * world;
    out.world_pos = world.xyz;
    out.normal = (object.model * vec4<f32>(v.normal, 0.0)).xyz;
    out.colour = v.colour;
    return out;
}

fn encode(linear: vec3<f32>) -> vec3<f32> {
    if (globals.params.x < 0.5) {
        return linear;
    }
    // sRGB transfer function, for targets that do not encode themselves.
    let c = clamp(linear, vec3<f32>(0.0), vec3<f32>(1.0));
    let lo = c * 12.92;
    let hi = 1.055 * pow(c, vec3<f32>(1.0 / 2.4)) - 0.055;
    return select(hi, lo, c <= vec3<f32>(0.0031308));
}

@fragment
fn fs_lit(in: VertexOutput) -> @location(0) vec4<f32> {
    var n = normalize(in.normal);
    // Two-sided: face the normal towards the camera (blades are flat).
    if (dot(n, globals.eye.xyz - in.world_pos) < 0.0) {
        n = -n;
    }
    let ambient = globals.light.w;
    let diffuse = max(dot(n, globals.light.xyz), 0.0);
    let shade = ambient + (1.0 - ambient) * diffuse;
    return vec4<f32>(encode(in.colour * shade), 1.0);
}

@fragment
fn fs_line(in: VertexOutput) -> @location(0) vec4<f32> {
    return vec4<f32>(encode(in.colour), 1.0);
}

// The ghost: the body's shape, lit, in one translucent colour.
@fragment
fn fs_ghost(in: VertexOutput) -> @location(0) vec4<f32> {
    let n = normalize(in.normal);
    let ambient = globals.light.w;
    let diffuse = max(dot(n, globals.light.xyz), 0.0);
    let shade = ambient + (1.0 - ambient) * diffuse;
    return vec4<f32>(encode(globals.ghost.rgb * shade), globals.ghost.a);
}

struct TrailInput {
    @location(0) position: vec3<f32>,
    // Ring slot of this segment.
    @location(1) slot: f32,
};

struct TrailOutput {
    @builtin(position) clip: vec4<f32>,
    @location(0) alpha: f32,
};

@vertex
fn vs_trail(v: TrailInput) -> TrailOutput {
    var out: TrailOutput;
    out.clip = globals.view_proj * vec4<f32>(v.position, 1.0);
    // Age in segments: 0 for the newest, growing backwards round the ring.
    var age = globals.trail.x - v.slot;
    if (age < 0.0) {
        age = age + globals.trail.z;
    }
    // Linear fade over the segments drawn: the oldest is nearly clear.
    out.alpha = globals.trail_colour.a * clamp(1.0 - age / max(globals.trail.y, 1.0), 0.0, 1.0);
    return out;
}

@fragment
fn fs_trail(in: TrailOutput) -> @location(0) vec4<f32> {
    return vec4<f32>(encode(globals.trail_colour.rgb), in.alpha);
}
