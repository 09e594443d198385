// Triangles filled by their quality q through a viridis-like colour map; q < q_min hatched red.
// Vertex layout: `TriVertex` in crates/kmg-app/src/render.rs (position f32x2, q f32).

struct View {
    // xy: world centre (relative to the mesh origin), zw: clip units per world unit.
    center_scale: vec4<f32>,
    // x, y: viewport size in pixels; z: q_min; w: edge opacity.
    viewport: vec4<f32>,
    // x: 1 when the target is an sRGB format (shader output must then be linear).
    flags: vec4<u32>,
};

@group(0) @binding(0) var<uniform> view: View;

struct VsOut {
    @builtin(position) position: vec4<f32>,
    @location(0) @interpolate(flat) q: f32,
};

@vertex
fn vs_main(@location(0) p: vec2<f32>, @location(1) q: f32) -> VsOut {
    var out: VsOut;
    let c = (p - view.center_scale.xy) * view.center_scale.zw;
    out.position = vec4<f32>(c, 0.0, 1.0);
    out.q = q;
    return out;
}

// Polynomial fit of matplotlib's viridis (gamma-encoded sRGB); `colormap.rs` has the same one.
fn viridis(t_in: f32) -> vec3<f32> {
    let t = clamp(t_in, 0.0, 1.0);
    let c0 = vec3<f32>(0.2777273272234177, 0.005407344544966578, 0.3340998053353061);
    let c1 = vec3<f32>(0.1050930431085774, 1.404613529898575, 1.384590162594685);
    let c2 = vec3<f32>(-0.3308618287255563, 0.214847559468213, 0.09509516302823659);
    let c3 = vec3<f32>(-4.634230498983486, -5.799100973351585, -19.33244095627987);
    let c4 = vec3<f32>(6.228269936347081, 14.17993336680509, 56.69055260068105);
    let c5 = vec3<f32>(4.776384997670288, -13.74514537774601, -65.35303263337234);
    let c6 = vec3<f32>(-5.435455855934631, 4.645852612178535, 26.3124352495832);
    return clamp(c0 + t * (c1 + t * (c2 + t * (c3 + t * (c4 + t * (c5 + t * c6))))), vec3<f32>(0.0), vec3<f32>(1.0));
}

fn to_target(c: vec3<f32>) -> vec3<f32> {
    if view.flags.x == 1u {
        // sRGB decode: the hardware encodes again on write.
        let lo = c / 12.92;
        let hi = pow((c + vec3<f32>(0.055)) / 1.055, vec3<f32>(2.4));
        return select(hi, lo, c <= vec3<f32>(0.04045));
    }
    return c;
}

@fragment
fn fs_main(in: VsOut) -> @location(0) vec4<f32> {
    var rgb: vec3<f32>;
    if in.q < view.viewport.z {
        // Below q_min: diagonal red and white stripes, 4 px wide, fixed to the screen.
        let s = (in.position.x + in.position.y) % 12.0;
        rgb = select(vec3<f32>(1.0, 0.85, 0.85), vec3<f32>(0.86, 0.05, 0.05), s < 7.0);
    } else {
        rgb = viridis(in.q);
    }
    return vec4<f32>(to_target(rgb), 1.0);
}
