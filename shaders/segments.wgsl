// Thick segments (the boundary) as instanced screen-space quads.
// Instance layout: `SegmentInstance` in crates/kmg-app/src/render.rs
// (a f32x2, b f32x2, width in pixels f32, colour as packed RGBA8 u32).

struct View {
    center_scale: vec4<f32>,
    viewport: vec4<f32>,
    flags: vec4<u32>,
};

@group(0) @binding(0) var<uniform> view: View;

struct VsOut {
    @builtin(position) position: vec4<f32>,
    @location(0) color: vec4<f32>,
};

fn to_target(c: vec3<f32>) -> vec3<f32> {
    if view.flags.x == 1u {
        let lo = c / 12.92;
        let hi = pow((c + vec3<f32>(0.055)) / 1.055, vec3<f32>(2.4));
        return select(hi, lo, c <= vec3<f32>(0.04045));
    }
    return c;
}

@vertex
fn vs_main(
    @builtin(vertex_index) vi: u32,
    @location(0) a: vec2<f32>,
    @location(1) b: vec2<f32>,
    @location(2) width_px: f32,
    @location(3) color: u32,
) -> VsOut {
    let half_px = 0.5 * view.viewport.xy;
    let ca = (a - view.center_scale.xy) * view.center_scale.zw;
    let cb = (b - view.center_scale.xy) * view.center_scale.zw;
    // Work in pixels so that the width is the same in x and y.
    let pa = ca * half_px;
    let pb = cb * half_px;
    var dir = pb - pa;
    let len = length(dir);
    if len < 1e-6 {
        dir = vec2<f32>(1.0, 0.0);
    } else {
        dir = dir / len;
    }
    let normal = vec2<f32>(-dir.y, dir.x);
    let hw = 0.5 * width_px;
    // Two triangles: (0, -), (1, -), (1, +), (0, -), (1, +), (0, +).
    var ends = array<f32, 6>(0.0, 1.0, 1.0, 0.0, 1.0, 0.0);
    var sides = array<f32, 6>(-1.0, -1.0, 1.0, -1.0, 1.0, 1.0);
    let t = ends[vi % 6u];
    let s = sides[vi % 6u];
    // Extend each end by half the width so that consecutive segments join without gaps.
    let base = mix(pa - dir * hw, pb + dir * hw, t);
    let p = base + normal * (s * hw);
    var out: VsOut;
    out.position = vec4<f32>(p / half_px, 0.0, 1.0);
    let c = unpack4x8unorm(color);
    out.color = vec4<f32>(to_target(c.rgb) * c.a, c.a);
    return out;
}

@fragment
fn fs_main(in: VsOut) -> @location(0) vec4<f32> {
    return in.color;
}
