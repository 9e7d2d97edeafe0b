//! The canvas: the bridge from egui to exolink's own renderer (the one place that
//! implements `egui_wgpu::CallbackTrait`), and the canvas's pan, zoom, hover and
//! joint dragging.

use crate::geom::Vec2;
use crate::render::{Renderer, Scene, View};
use std::sync::Arc;

/// One frame's draw of the linkage renderer inside egui's render pass.
struct LinkageCallback {
    scene: Arc<Scene>,
    view: View,
    size_points: [f32; 2],
}

impl egui_wgpu::CallbackTrait for LinkageCallback {
    fn prepare(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        screen: &egui_wgpu::ScreenDescriptor,
        _encoder: &mut wgpu::CommandEncoder,
        resources: &mut egui_wgpu::CallbackResources,
    ) -> Vec<wgpu::CommandBuffer> {
        if let Some(r) = resources.get_mut::<Renderer>() {
            let ppp = screen.pixels_per_point;
            let size = [self.size_points[0] * ppp, self.size_points[1] * ppp];
            r.prepare(device, queue, &self.scene, &self.view, size, ppp);
        }
        Vec::new()
    }

    fn paint(
        &self,
        _info: egui::PaintCallbackInfo,
        pass: &mut wgpu::RenderPass<'static>,
        resources: &egui_wgpu::CallbackResources,
    ) {
        if let Some(r) = resources.get::<Renderer>() {
            r.paint(pass);
        }
    }
}

/// Registers the renderer with egui-wgpu's callback resources (once, at start-up).
pub fn install_renderer(rs: &egui_wgpu::RenderState) {
    let renderer = Renderer::new(&rs.device, rs.target_format);
    rs.renderer.write().callback_resources.insert(renderer);
}

/// Adds the scene to `painter` over `rect`, drawn by the linkage renderer.
pub fn paint_scene(painter: &egui::Painter, rect: egui::Rect, scene: Arc<Scene>, view: View) {
    let c = scene.background;
    let u8c = |v: f32| (v.clamp(0.0, 1.0) * 255.0).round() as u8;
    painter.rect_filled(rect, 0.0, egui::Color32::from_rgb(u8c(c[0]), u8c(c[1]), u8c(c[2])));
    painter.add(egui_wgpu::Callback::new_paint_callback(
        rect,
        LinkageCallback {
            scene,
            view,
            size_points: [rect.width(), rect.height()],
        },
    ));
}

/// Index of the joint nearest `at` (screen points) within `radius` points.
pub fn joint_at(pose: &[Vec2], view: &View, rect: egui::Rect, at: egui::Pos2, radius: f32) -> Option<usize> {
    let size = [rect.width(), rect.height()];
    pose.iter()
        .enumerate()
        .map(|(j, &q)| {
            let s = view.to_screen(q, size);
            (j, egui::pos2(rect.min.x + s[0], rect.min.y + s[1]).distance(at))
        })
        .filter(|&(_, d)| d <= radius)
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(j, _)| j)
}

/// World point (mm) under a screen position.
pub fn world_at(view: &View, rect: egui::Rect, at: egui::Pos2) -> Vec2 {
    view.to_world([at.x - rect.min.x, at.y - rect.min.y], [rect.width(), rect.height()])
}
