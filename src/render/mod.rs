//! exolink's own wgpu linkage renderer, independent of egui: it draws a [`Scene`] into
//! any render pass (the GUI's, through the bridge in `app::canvas`) or off-screen into
//! an image ([`render_rgba`], [`render_png`]). One pipeline: every shape is an instanced
//! quad whose fragment shader evaluates a signed distance in pixels
//! (`shaders/linkage.wgsl`), so edges are antialiased exactly at any zoom without MSAA.

pub mod scene;

pub use scene::{Palette, Scene, SceneOptions, Shape, Traces, View};

use crate::linkage::design::Design;
use std::path::Path;

/// The WGSL source of the renderer.
pub const SHADER_WGSL: &str = include_str!("../../shaders/linkage.wgsl");

/// Every WGSL file of the renderer, by name, for validation.
pub const SHADERS: &[(&str, &str)] = &[("linkage.wgsl", SHADER_WGSL)];

/// Largest off-screen image side (px).
pub const MAX_SIDE_PX: u32 = 8192;

/// Why an off-screen render failed.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// No wgpu adapter (GPU or software rasteriser such as lavapipe) could be opened.
    #[error(
        "no graphics adapter: install a GPU driver or Mesa's lavapipe (Debian: mesa-vulkan-drivers); wgpu said: {0}"
    )]
    NoAdapter(String),
    /// The adapter refused to create a device.
    #[error("graphics device: {0}")]
    Device(String),
    /// Image size out of range.
    #[error("image size {0}×{1} px: each side must be 1–{MAX_SIDE_PX}")]
    Size(u32, u32),
    /// Reading the image back from the GPU failed.
    #[error("reading the image back: {0}")]
    Readback(String),
    /// The design cannot be posed at the phase asked for.
    #[error("{0}")]
    Kinematics(#[from] crate::linkage::kinematics::KinematicsError),
    /// Writing the PNG failed.
    #[error("{path}: {message}")]
    Write {
        /// The file.
        path: std::path::PathBuf,
        /// Why.
        message: String,
    },
}

/// The uniform block of the shader (`View` in WGSL).
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
struct ViewUniform {
    center: [f32; 2],
    scale: f32,
    _pad0: f32,
    size: [f32; 2],
    _pad1: [f32; 2],
}

/// GPU state for drawing scenes into passes of one colour format.
pub struct Renderer {
    pipeline: wgpu::RenderPipeline,
    uniform: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
    instances: wgpu::Buffer,
    capacity: usize,
    count: u32,
}

const INSTANCE_ATTRIBUTES: [wgpu::VertexAttribute; 7] = wgpu::vertex_attr_array![
    0 => Float32x2,
    1 => Float32x2,
    2 => Float32x2,
    3 => Float32x2,
    4 => Float32x4,
    5 => Float32x4,
    6 => Uint32,
];

impl Renderer {
    /// Builds the pipeline for render targets of `format` (single-sampled).
    pub fn new(device: &wgpu::Device, format: wgpu::TextureFormat) -> Renderer {
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("exolink linkage shader"),
            source: wgpu::ShaderSource::Wgsl(SHADER_WGSL.into()),
        });
        let bgl = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("exolink view"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            }],
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("exolink linkage layout"),
            bind_group_layouts: &[Some(&bgl)],
            immediate_size: 0,
        });
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("exolink linkage pipeline"),
            layout: Some(&layout),
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: Some("vs_main"),
                compilation_options: Default::default(),
                buffers: &[Some(wgpu::VertexBufferLayout {
                    array_stride: std::mem::size_of::<Shape>() as wgpu::BufferAddress,
                    step_mode: wgpu::VertexStepMode::Instance,
                    attributes: &INSTANCE_ATTRIBUTES,
                })],
            },
            primitive: wgpu::PrimitiveState::default(),
            depth_stencil: None,
            multisample: wgpu::MultisampleState::default(),
            fragment: Some(wgpu::FragmentState {
                module: &module,
                entry_point: Some("fs_main"),
                compilation_options: Default::default(),
                targets: &[Some(wgpu::ColorTargetState {
                    format,
                    blend: Some(wgpu::BlendState::ALPHA_BLENDING),
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            multiview_mask: None,
            cache: None,
        });
        let uniform = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("exolink view uniform"),
            size: std::mem::size_of::<ViewUniform>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("exolink view"),
            layout: &bgl,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: uniform.as_entire_binding(),
            }],
        });
        let capacity = 1024;
        let instances = instance_buffer(device, capacity);
        Renderer {
            pipeline,
            uniform,
            bind_group,
            instances,
            capacity,
            count: 0,
        }
    }

    /// Uploads the scene and the view for a viewport of `size_px` physical pixels; the
    /// view's scale is in logical points per mm, multiplied here by `pixels_per_point`.
    pub fn prepare(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        scene: &Scene,
        view: &View,
        size_px: [f32; 2],
        pixels_per_point: f32,
    ) {
        let u = ViewUniform {
            center: [view.center.x as f32, view.center.y as f32],
            scale: (view.scale * f64::from(pixels_per_point)) as f32,
            _pad0: 0.0,
            size: size_px,
            _pad1: [0.0; 2],
        };
        queue.write_buffer(&self.uniform, 0, bytemuck::bytes_of(&u));
        if scene.shapes.len() > self.capacity {
            self.capacity = scene.shapes.len().next_power_of_two();
            self.instances = instance_buffer(device, self.capacity);
        }
        queue.write_buffer(&self.instances, 0, bytemuck::cast_slice(&scene.shapes));
        self.count = scene.shapes.len() as u32;
    }

    /// Draws what [`Renderer::prepare`] uploaded into the pass's current viewport.
    pub fn paint(&self, pass: &mut wgpu::RenderPass<'_>) {
        if self.count == 0 {
            return;
        }
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, &self.bind_group, &[]);
        pass.set_vertex_buffer(0, self.instances.slice(..));
        pass.draw(0..6, 0..self.count);
    }
}

fn instance_buffer(device: &wgpu::Device, capacity: usize) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("exolink shapes"),
        size: (capacity * std::mem::size_of::<Shape>()) as u64,
        usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
}

/// A device for off-screen rendering: the first adapter wgpu offers (a GPU, or a
/// software rasteriser such as lavapipe). Fails loudly when there is none.
pub struct Gpu {
    /// The device.
    pub device: wgpu::Device,
    /// Its queue.
    pub queue: wgpu::Queue,
    /// What the adapter is, e.g. "llvmpipe (LLVM 15.0.6, 256 bits) (Vulkan)".
    pub adapter_name: String,
}

impl Gpu {
    /// Opens a device without a window.
    pub fn new() -> Result<Gpu, RenderError> {
        let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions::default()))
            .map_err(|e| RenderError::NoAdapter(e.to_string()))?;
        let info = adapter.get_info();
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("exolink off-screen"),
            required_limits: wgpu::Limits::downlevel_defaults().using_resolution(adapter.limits()),
            ..Default::default()
        }))
        .map_err(|e| RenderError::Device(e.to_string()))?;
        Ok(Gpu {
            device,
            queue,
            adapter_name: format!("{} ({:?})", info.name, info.backend),
        })
    }
}

/// Renders `scene` through `view` into a `width`×`height` RGBA8 image (rows top to
/// bottom, sRGB-encoded values, opaque).
pub fn render_rgba(gpu: &Gpu, scene: &Scene, view: &View, width: u32, height: u32) -> Result<Vec<u8>, RenderError> {
    if !(1..=MAX_SIDE_PX).contains(&width) || !(1..=MAX_SIDE_PX).contains(&height) {
        return Err(RenderError::Size(width, height));
    }
    let (device, queue) = (&gpu.device, &gpu.queue);
    // A non-sRGB target: shape colours are already gamma-encoded, as in egui.
    let format = wgpu::TextureFormat::Rgba8Unorm;
    let texture = device.create_texture(&wgpu::TextureDescriptor {
        label: Some("exolink off-screen target"),
        size: wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
        view_formats: &[],
    });
    let target = texture.create_view(&wgpu::TextureViewDescriptor::default());
    let mut renderer = Renderer::new(device, format);
    renderer.prepare(device, queue, scene, view, [width as f32, height as f32], 1.0);
    let row_bytes = width * 4;
    let padded = row_bytes.div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
    let readback = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("exolink readback"),
        size: u64::from(padded) * u64::from(height),
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
        label: Some("exolink off-screen"),
    });
    {
        let bg = scene.background;
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("exolink off-screen pass"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &target,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color {
                        r: f64::from(bg[0]),
                        g: f64::from(bg[1]),
                        b: f64::from(bg[2]),
                        a: 1.0,
                    }),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: None,
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        renderer.paint(&mut pass);
    }
    encoder.copy_texture_to_buffer(
        wgpu::TexelCopyTextureInfo {
            texture: &texture,
            mip_level: 0,
            origin: wgpu::Origin3d::ZERO,
            aspect: wgpu::TextureAspect::All,
        },
        wgpu::TexelCopyBufferInfo {
            buffer: &readback,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(padded),
                rows_per_image: Some(height),
            },
        },
        wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        },
    );
    queue.submit([encoder.finish()]);
    let slice = readback.slice(..);
    let (tx, rx) = std::sync::mpsc::channel();
    slice.map_async(wgpu::MapMode::Read, move |r| {
        // The receiver waits below; a send error only means it gave up.
        let _ = tx.send(r);
    });
    device
        .poll(wgpu::PollType::Wait {
            submission_index: None,
            timeout: Some(std::time::Duration::from_secs(60)),
        })
        .map_err(|e| RenderError::Readback(e.to_string()))?;
    rx.recv()
        .map_err(|e| RenderError::Readback(e.to_string()))?
        .map_err(|e| RenderError::Readback(e.to_string()))?;
    let data = slice
        .get_mapped_range()
        .map_err(|e| RenderError::Readback(e.to_string()))?;
    let mut out = Vec::with_capacity((row_bytes * height) as usize);
    for row in data.chunks(padded as usize).take(height as usize) {
        out.extend_from_slice(&row[..row_bytes as usize]);
    }
    drop(data);
    readback.unmap();
    Ok(out)
}

/// The scene and view `exolink render` draws: the design at `phase` with its traces and
/// the leg, fitted to the image.
pub fn design_scene(design: &Design, phase: f64, width: u32, height: u32) -> Result<(Scene, View), RenderError> {
    let traces = Traces::of(design, scene::TRACE_SAMPLES)?;
    let pose = design.prepare().pose_at_phase(phase.rem_euclid(1.0))?;
    let scene = Scene::linkage(design, &pose, Some(&traces), &SceneOptions::default());
    let (lo, hi) = scene
        .bounds()
        .unwrap_or((crate::Vec2::new(-100.0, -100.0), crate::Vec2::new(100.0, 100.0)));
    let view = View::fit(lo, hi, [width as f32, height as f32], 24.0);
    Ok((scene, view))
}

/// Renders a design at a gait phase to a PNG file, written atomically.
pub fn render_png(
    gpu: &Gpu,
    design: &Design,
    phase: f64,
    width: u32,
    height: u32,
    path: &Path,
) -> Result<(), RenderError> {
    let (scene, view) = design_scene(design, phase, width, height)?;
    let rgba = render_rgba(gpu, &scene, &view, width, height)?;
    let png = encode_png(&rgba, width, height).map_err(|message| RenderError::Write {
        path: path.to_path_buf(),
        message,
    })?;
    crate::files::write_atomic(path, &png).map_err(|e| RenderError::Write {
        path: path.to_path_buf(),
        message: e.reason(),
    })
}

/// Encodes opaque RGBA8 pixels as PNG.
pub fn encode_png(rgba: &[u8], width: u32, height: u32) -> Result<Vec<u8>, String> {
    let size = tiny_skia::IntSize::from_wh(width, height).ok_or("empty image")?;
    // Opaque pixels are the same premultiplied or not.
    let pm = tiny_skia::Pixmap::from_vec(rgba.to_vec(), size).ok_or("pixel buffer of the wrong size")?;
    pm.encode_png().map_err(|e| e.to_string())
}
