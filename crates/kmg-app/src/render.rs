//! The wgpu side of the viewport: four pipelines (one WGSL file each in `shaders/`), GPU buffers
//! re-uploaded only when the [`MeshLayer`] they hold has a new version, and the
//! [`egui_wgpu::CallbackTrait`] that draws them inside egui's render pass.

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

use bytemuck::{Pod, Zeroable};
use egui_wgpu::wgpu;
use wgpu::util::DeviceExt;

use crate::gpu_mesh::{FrameDraw, MeshLayer, PointInstance, SegmentInstance, TriVertex};

/// The WGSL sources, compiled into the binary.
pub mod shaders {
    /// Filled triangles coloured by q.
    pub const TRIANGLES: &str = include_str!("../../../shaders/triangles.wgsl");
    /// Mesh edges.
    pub const LINES: &str = include_str!("../../../shaders/lines.wgsl");
    /// Thick boundary segments.
    pub const SEGMENTS: &str = include_str!("../../../shaders/segments.wgsl");
    /// Round markers.
    pub const POINTS: &str = include_str!("../../../shaders/points.wgsl");
    /// Every shader as `(file name, source)`.
    pub const ALL: [(&str, &str); 4] = [
        ("triangles.wgsl", TRIANGLES),
        ("lines.wgsl", LINES),
        ("segments.wgsl", SEGMENTS),
        ("points.wgsl", POINTS),
    ];
}

/// The uniform block `View` shared by every shader.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct ViewUniform {
    /// World centre relative to the mesh origin (xy) and clip units per world unit (zw).
    pub center_scale: [f32; 4],
    /// Viewport width and height in pixels, q_min, edge opacity.
    pub viewport: [f32; 4],
    /// x: 1 for an sRGB target format.
    pub flags: [u32; 4],
}

/// Counters shared between the app and the GPU side.
#[derive(Debug, Default)]
pub struct GpuCounters {
    /// How many times mesh buffers were uploaded.
    pub uploads: AtomicU64,
    /// How many frames were painted.
    pub frames: AtomicU64,
}

struct Buffers {
    version: u64,
    triangles: Option<wgpu::Buffer>,
    edges: Option<wgpu::Buffer>,
    boundary: Option<wgpu::Buffer>,
    /// Nodes, then fixed points, then medial-axis points.
    points: Option<wgpu::Buffer>,
    n_nodes: u32,
    n_fixed: u32,
}

/// Pipelines and buffers, kept in egui-wgpu's `callback_resources`.
pub struct GpuResources {
    triangles: wgpu::RenderPipeline,
    lines: wgpu::RenderPipeline,
    segments: wgpu::RenderPipeline,
    points: wgpu::RenderPipeline,
    uniform: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
    buffers: Option<Buffers>,
    srgb: bool,
}

impl GpuResources {
    /// Creates the pipelines for `target_format` and stores them in the renderer.
    pub fn install(render_state: &egui_wgpu::RenderState) {
        let res = Self::new(&render_state.device, render_state.target_format);
        render_state.renderer.write().callback_resources.insert(res);
    }

    fn new(device: &wgpu::Device, format: wgpu::TextureFormat) -> Self {
        let bgl = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("kmg view"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            }],
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("kmg view"),
            bind_group_layouts: &[Some(&bgl)],
            immediate_size: 0,
        });
        let uniform = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("kmg view"),
            size: std::mem::size_of::<ViewUniform>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("kmg view"),
            layout: &bgl,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: uniform.as_entire_binding(),
            }],
        });
        let pipeline = |name: &str,
                        src: &str,
                        buffers: &[Option<wgpu::VertexBufferLayout<'_>>],
                        topology: wgpu::PrimitiveTopology| {
            let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some(name),
                source: wgpu::ShaderSource::Wgsl(src.into()),
            });
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(name),
                layout: Some(&layout),
                vertex: wgpu::VertexState {
                    module: &module,
                    entry_point: Some("vs_main"),
                    compilation_options: wgpu::PipelineCompilationOptions::default(),
                    buffers,
                },
                primitive: wgpu::PrimitiveState {
                    topology,
                    ..Default::default()
                },
                depth_stencil: None,
                multisample: wgpu::MultisampleState::default(),
                fragment: Some(wgpu::FragmentState {
                    module: &module,
                    entry_point: Some("fs_main"),
                    compilation_options: wgpu::PipelineCompilationOptions::default(),
                    targets: &[Some(wgpu::ColorTargetState {
                        format,
                        blend: Some(wgpu::BlendState::PREMULTIPLIED_ALPHA_BLENDING),
                        write_mask: wgpu::ColorWrites::ALL,
                    })],
                }),
                multiview_mask: None,
                cache: None,
            })
        };
        let tri_attrs = wgpu::vertex_attr_array![0 => Float32x2, 1 => Float32];
        let line_attrs = wgpu::vertex_attr_array![0 => Float32x2];
        let seg_attrs =
            wgpu::vertex_attr_array![0 => Float32x2, 1 => Float32x2, 2 => Float32, 3 => Uint32];
        let point_attrs = wgpu::vertex_attr_array![0 => Float32x2, 1 => Float32, 2 => Uint32];
        let layout_of = |stride: usize, step, attributes| {
            Some(wgpu::VertexBufferLayout {
                array_stride: stride as u64,
                step_mode: step,
                attributes,
            })
        };
        let v = wgpu::VertexStepMode::Vertex;
        let i = wgpu::VertexStepMode::Instance;
        let tl = wgpu::PrimitiveTopology::TriangleList;
        Self {
            triangles: pipeline(
                "kmg triangles",
                shaders::TRIANGLES,
                &[layout_of(size_of::<TriVertex>(), v, &tri_attrs)],
                tl,
            ),
            lines: pipeline(
                "kmg edges",
                shaders::LINES,
                &[layout_of(size_of::<[f32; 2]>(), v, &line_attrs)],
                wgpu::PrimitiveTopology::LineList,
            ),
            segments: pipeline(
                "kmg boundary",
                shaders::SEGMENTS,
                &[layout_of(size_of::<SegmentInstance>(), i, &seg_attrs)],
                tl,
            ),
            points: pipeline(
                "kmg markers",
                shaders::POINTS,
                &[layout_of(size_of::<PointInstance>(), i, &point_attrs)],
                tl,
            ),
            uniform,
            bind_group,
            buffers: None,
            srgb: format.is_srgb(),
        }
    }

    fn upload(&mut self, device: &wgpu::Device, layer: &MeshLayer) {
        let make = |label: &str, bytes: &[u8]| {
            (!bytes.is_empty()).then(|| {
                device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some(label),
                    contents: bytes,
                    usage: wgpu::BufferUsages::VERTEX,
                })
            })
        };
        let mut points: Vec<PointInstance> =
            Vec::with_capacity(layer.nodes.len() + layer.fixed.len() + layer.medial_axis.len());
        points.extend_from_slice(&layer.nodes);
        points.extend_from_slice(&layer.fixed);
        points.extend_from_slice(&layer.medial_axis);
        self.buffers = Some(Buffers {
            version: layer.version,
            triangles: make("kmg triangles", bytemuck::cast_slice(&layer.triangles)),
            edges: make("kmg edges", bytemuck::cast_slice(&layer.edges)),
            boundary: make("kmg boundary", bytemuck::cast_slice(&layer.boundary)),
            points: make("kmg markers", bytemuck::cast_slice(&points)),
            n_nodes: layer.nodes.len() as u32,
            n_fixed: layer.fixed.len() as u32,
        });
    }
}

/// One frame's drawing of the viewport.
pub struct ViewportCallback {
    /// The buffers to show (uploaded only when their version is new).
    pub layer: Arc<MeshLayer>,
    /// The transform and colour settings.
    pub uniform: ViewUniform,
    /// What to draw.
    pub draw: FrameDraw,
    /// Counters the app reads.
    pub counters: Arc<GpuCounters>,
}

impl egui_wgpu::CallbackTrait for ViewportCallback {
    fn prepare(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        _screen_descriptor: &egui_wgpu::ScreenDescriptor,
        _egui_encoder: &mut wgpu::CommandEncoder,
        callback_resources: &mut egui_wgpu::CallbackResources,
    ) -> Vec<wgpu::CommandBuffer> {
        let Some(res) = callback_resources.get_mut::<GpuResources>() else {
            return Vec::new();
        };
        let mut uniform = self.uniform;
        uniform.flags[0] = u32::from(res.srgb);
        queue.write_buffer(&res.uniform, 0, bytemuck::bytes_of(&uniform));
        if res.buffers.as_ref().map(|b| b.version) != Some(self.layer.version) {
            res.upload(device, &self.layer);
            self.counters.uploads.fetch_add(1, Ordering::Relaxed);
        }
        Vec::new()
    }

    fn paint(
        &self,
        _info: egui::PaintCallbackInfo,
        pass: &mut wgpu::RenderPass<'static>,
        callback_resources: &egui_wgpu::CallbackResources,
    ) {
        let Some(res) = callback_resources.get::<GpuResources>() else {
            return;
        };
        let Some(b) = &res.buffers else {
            return;
        };
        self.counters.frames.fetch_add(1, Ordering::Relaxed);
        pass.set_bind_group(0, &res.bind_group, &[]);
        let d = &self.draw;
        if let (Some(buf), n @ 1..) = (&b.triangles, d.triangles) {
            pass.set_pipeline(&res.triangles);
            pass.set_vertex_buffer(0, buf.slice(..));
            pass.draw(0..3 * n as u32, 0..1);
        }
        if let (Some(buf), n @ 1..) = (&b.edges, d.edges) {
            pass.set_pipeline(&res.lines);
            pass.set_vertex_buffer(0, buf.slice(..));
            pass.draw(0..2 * n as u32, 0..1);
        }
        if let (Some(buf), n @ 1..) = (&b.boundary, d.boundary_segments) {
            pass.set_pipeline(&res.segments);
            pass.set_vertex_buffer(0, buf.slice(..));
            pass.draw(0..6, 0..n as u32);
        }
        if let Some(buf) = &b.points {
            pass.set_pipeline(&res.points);
            pass.set_vertex_buffer(0, buf.slice(..));
            // Draw order: medial axis, nodes, then the handles on top.
            let medial_start = b.n_nodes + b.n_fixed;
            if d.medial_axis_points > 0 {
                pass.draw(
                    0..6,
                    medial_start..medial_start + d.medial_axis_points as u32,
                );
            }
            if d.nodes > 0 {
                pass.draw(0..6, 0..d.nodes as u32);
            }
            if d.fixed_points > 0 {
                pass.draw(0..6, b.n_nodes..b.n_nodes + d.fixed_points as u32);
            }
        }
    }
}
