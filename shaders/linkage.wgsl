// exolink linkage renderer: every shape is one instanced quad whose fragment shader
// evaluates a signed distance in pixels, so edges are antialiased exactly at any zoom.

struct View {
    // World point (mm) at the viewport centre.
    center: vec2<f32>,
    // Pixels per millimetre.
    scale: f32,
    _pad0: f32,
    // Viewport size in physical pixels.
    size: vec2<f32>,
    _pad1: vec2<f32>,
};

@group(0) @binding(0) var<uniform> view: View;

struct Instance {
    // Capsule: segment p0–p1 (p2 unused). Triangle: corners p0, p1, p2. World mm.
    @location(0) p0: vec2<f32>,
    @location(1) p1: vec2<f32>,
    @location(2) p2: vec2<f32>,
    // x: outer radius (mm, or px when the PIXEL flag is set); y: stroke width (px).
    @location(3) size: vec2<f32>,
    @location(4) fill: vec4<f32>,
    @location(5) stroke: vec4<f32>,
    // Bit 0: triangle (else capsule). Bit 1: radius in pixels.
    @location(6) flags: u32,
};

struct Varyings {
    @builtin(position) clip: vec4<f32>,
    @location(0) px: vec2<f32>,
    @location(1) @interpolate(flat) a: vec2<f32>,
    @location(2) @interpolate(flat) b: vec2<f32>,
    @location(3) @interpolate(flat) c: vec2<f32>,
    @location(4) @interpolate(flat) radius_stroke: vec2<f32>,
    @location(5) @interpolate(flat) fill: vec4<f32>,
    @location(6) @interpolate(flat) stroke: vec4<f32>,
    @location(7) @interpolate(flat) flags: u32,
};

fn to_px(p: vec2<f32>) -> vec2<f32> {
    let d = (p - view.center) * view.scale;
    return vec2<f32>(d.x, -d.y) + 0.5 * view.size;
}

@vertex
fn vs_main(@builtin(vertex_index) vi: u32, inst: Instance) -> Varyings {
    let a = to_px(inst.p0);
    let b = to_px(inst.p1);
    var c = b;
    if ((inst.flags & 1u) != 0u) {
        c = to_px(inst.p2);
    }
    var r = inst.size.x * view.scale;
    if ((inst.flags & 2u) != 0u) {
        r = inst.size.x;
    }
    // Bounding box grown by the radius and one pixel of antialiasing.
    let lo = min(min(a, b), c) - vec2<f32>(r + 1.0);
    let hi = max(max(a, b), c) + vec2<f32>(r + 1.0);
    // Two triangles: corners (0,0) (1,0) (0,1) (0,1) (1,0) (1,1).
    var corners = array<vec2<f32>, 6>(
        vec2<f32>(0.0, 0.0), vec2<f32>(1.0, 0.0), vec2<f32>(0.0, 1.0),
        vec2<f32>(0.0, 1.0), vec2<f32>(1.0, 0.0), vec2<f32>(1.0, 1.0),
    );
    let t = corners[vi];
    let px = mix(lo, hi, t);
    var out: Varyings;
    out.clip = vec4<f32>(px.x / view.size.x * 2.0 - 1.0, 1.0 - px.y / view.size.y * 2.0, 0.0, 1.0);
    out.px = px;
    out.a = a;
    out.b = b;
    out.c = c;
    out.radius_stroke = vec2<f32>(r, inst.size.y);
    out.fill = inst.fill;
    out.stroke = inst.stroke;
    out.flags = inst.flags;
    return out;
}

fn segment_distance(p: vec2<f32>, a: vec2<f32>, b: vec2<f32>) -> f32 {
    let pa = p - a;
    let ba = b - a;
    let len2 = dot(ba, ba);
    var h = 0.0;
    if (len2 > 0.0) {
        h = clamp(dot(pa, ba) / len2, 0.0, 1.0);
    }
    return length(pa - ba * h);
}

// Signed distance to a triangle (negative inside), after Inigo Quilez.
fn triangle_distance(p: vec2<f32>, p0: vec2<f32>, p1: vec2<f32>, p2: vec2<f32>) -> f32 {
    let d = min(min(segment_distance(p, p0, p1), segment_distance(p, p1, p2)), segment_distance(p, p2, p0));
    let e0 = p1 - p0;
    let e1 = p2 - p1;
    let e2 = p0 - p2;
    let area2 = e0.x * e2.y - e0.y * e2.x;
    // A triangle with (next to) no area is its edges. Its sign would be 0 or noise, and
    // with s = 0 every pixel would pass the inside test: the whole bounding box filled.
    if (abs(area2) <= 1e-4 * max(max(dot(e0, e0), dot(e1, e1)), dot(e2, e2))) {
        return d;
    }
    let s = sign(area2);
    let c0 = s * ((p.x - p0.x) * e0.y - (p.y - p0.y) * e0.x);
    let c1 = s * ((p.x - p1.x) * e1.y - (p.y - p1.y) * e1.x);
    let c2 = s * ((p.x - p2.x) * e2.y - (p.y - p2.y) * e2.x);
    if (c0 >= 0.0 && c1 >= 0.0 && c2 >= 0.0) {
        return -d;
    }
    return d;
}

@fragment
fn fs_main(v: Varyings) -> @location(0) vec4<f32> {
    var d: f32;
    if ((v.flags & 1u) != 0u) {
        d = triangle_distance(v.px, v.a, v.b, v.c) - v.radius_stroke.x;
    } else {
        d = segment_distance(v.px, v.a, v.b) - v.radius_stroke.x;
    }
    // Coverage of the pixel by the shape (box filter of one pixel width).
    let coverage = clamp(0.5 - d, 0.0, 1.0);
    if (coverage <= 0.0) {
        discard;
    }
    // Inside the stroke band the stroke colour, further in the fill.
    let inner = clamp(0.5 - (d + v.radius_stroke.y), 0.0, 1.0);
    let color = mix(v.stroke, v.fill, inner);
    return vec4<f32>(color.rgb, color.a * coverage);
}
