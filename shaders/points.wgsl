// Round markers (nodes, fixed-point handles, medial-axis points) as instanced screen-space quads
// with a dark outline. Instance layout: `PointInstance` in crates/kmg-app/src/render.rs
// (position f32x2, radius in pixels f32, colour as packed RGBA8 u32).

struct View {
    center_scale: vec4<f32>,
    viewport: vec4<f32>,
    flags: vec4<u32>,
};

@group(0) @binding(0) var<uniform> view: View;

struct VsOut {
    @builtin(position) position: vec4<f32>,
    @location(0) local: vec2<f32>,
    @location(1) @interpolate(flat) radius: f32,
    @location(2) color: vec4<f32>,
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
    @location(0) p: vec2<f32>,
    @location(1) radius_px: f32,
    @location(2) color: u32,
) -> VsOut {
    var xs = array<f32, 6>(-1.0, 1.0, 1.0, -1.0, 1.0, -1.0);
    var ys = array<f32, 6>(-1.0, -1.0, 1.0, -1.0, 1.0, 1.0);
    let corner = vec2<f32>(xs[vi % 6u], ys[vi % 6u]);
    let extent = radius_px + 1.0;
    let c = (p - view.center_scale.xy) * view.center_scale.zw;
    var out: VsOut;
    out.position = vec4<f32>(c + corner * extent * 2.0 / view.viewport.xy, 0.0, 1.0);
    out.local = corner * extent;
    out.radius = radius_px;
    out.color = unpack4x8unorm(color);
    return out;
}

@fragment
fn fs_main(in: VsOut) -> @location(0) vec4<f32> {
    let r = length(in.local);
    // One-pixel soft edge, and a dark outline of about 1 px.
    let coverage = clamp(in.radius + 0.5 - r, 0.0, 1.0);
    if coverage <= 0.0 {
        discard;
    }
    let outline = clamp(r - (in.radius - 1.2), 0.0, 1.0);
    let rgb = mix(in.color.rgb, vec3<f32>(0.05, 0.05, 0.05), outline);
    let a = coverage * in.color.a;
    return vec4<f32>(to_target(rgb) * a, a);
}
