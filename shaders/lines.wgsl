// Mesh edges as one-pixel lines (LineList), dark and translucent; their opacity fades out when
// the edges get shorter than a few pixels. Vertex layout: `[f32; 2]` world positions.

struct View {
    center_scale: vec4<f32>,
    viewport: vec4<f32>,
    flags: vec4<u32>,
};

@group(0) @binding(0) var<uniform> view: View;

@vertex
fn vs_main(@location(0) p: vec2<f32>) -> @builtin(position) vec4<f32> {
    let c = (p - view.center_scale.xy) * view.center_scale.zw;
    return vec4<f32>(c, 0.0, 1.0);
}

@fragment
fn fs_main() -> @location(0) vec4<f32> {
    // Premultiplied alpha: a black line at the edge opacity.
    let a = clamp(view.viewport.w, 0.0, 1.0);
    return vec4<f32>(0.0, 0.0, 0.0, a);
}
