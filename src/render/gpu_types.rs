//! Every struct the GPU reads, `#[repr(C)]` + bytemuck, with its size pinned by an assertion.
//!
//! Instance structs are fed as per-instance vertex buffers (not storage buffers, which GL drivers need
//! not offer in vertex shaders). Colours travel as the scene's sRGB bytes and are read
//! in the shaders as `Unorm8x4`, so an opaque colour is written back byte for byte. The field order of
//! each struct matches the `@location`s of its shader, which the `ATTRIBUTES` constants spell out.

use bytemuck::{Pod, Zeroable};

/// Per-frame values every shader sees at `@group(0) @binding(0)`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct Globals {
    /// Camera centre, world metres.
    pub center: [f32; 2],
    /// View size, pixels.
    pub size_px: [f32; 2],
    pub pixels_per_metre: f32,
    pub _pad: [u32; 3],
}

/// One grid line or axis spanning the whole view.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct GridLineInstance {
    /// World coordinate of the line, metres: x of a vertical line, y of a horizontal one.
    pub value_m: f32,
    /// 1 for a vertical line (x = value), 0 for a horizontal one (y = value).
    pub vertical: u32,
    pub half_width_px: f32,
    pub color: [u8; 4],
}

impl GridLineInstance {
    pub const ATTRIBUTES: [wgpu::VertexAttribute; 4] = wgpu::vertex_attr_array![
        0 => Float32, 1 => Uint32, 2 => Float32, 3 => Unorm8x4
    ];
}

/// One vertex of a triangulated, feathered polygon.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct PolygonVertex {
    /// World position of the polygon corner, metres.
    pub pos: [f32; 2],
    /// Pixel offset direction (world axes, y up): moving one unit along it moves both adjacent edges
    /// by one pixel outwards; scaled by -0.5 (inner) or +0.5 (outer feather edge).
    pub offset: [f32; 2],
    /// Coverage at this vertex: 1 on the inner edge of the feather, 0 on the outer.
    pub coverage: f32,
    pub color: [u8; 4],
}

impl PolygonVertex {
    pub const ATTRIBUTES: [wgpu::VertexAttribute; 4] = wgpu::vertex_attr_array![
        0 => Float32x2, 1 => Float32x2, 2 => Float32, 3 => Unorm8x4
    ];
}

/// A round-capped segment.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct LineInstance {
    pub a: [f32; 2],
    pub b: [f32; 2],
    pub width_px: f32,
    pub color: [u8; 4],
}

impl LineInstance {
    pub const ATTRIBUTES: [wgpu::VertexAttribute; 4] = wgpu::vertex_attr_array![
        0 => Float32x2, 1 => Float32x2, 2 => Float32, 3 => Unorm8x4
    ];
}

/// A disc or ring.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct DiscInstance {
    pub center: [f32; 2],
    pub radius_m: f32,
    pub outline_px: f32,
    pub fill: [u8; 4],
    pub outline: [u8; 4],
}

impl DiscInstance {
    pub const ATTRIBUTES: [wgpu::VertexAttribute; 5] = wgpu::vertex_attr_array![
        0 => Float32x2, 1 => Float32, 2 => Float32, 3 => Unorm8x4, 4 => Unorm8x4
    ];
}

/// A robot glyph.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct RobotInstance {
    pub center: [f32; 2],
    pub heading: f32,
    pub radius_m: f32,
    pub body: [u8; 4],
    pub detail: [u8; 4],
}

impl RobotInstance {
    pub const ATTRIBUTES: [wgpu::VertexAttribute; 5] = wgpu::vertex_attr_array![
        0 => Float32x2, 1 => Float32, 2 => Float32, 3 => Unorm8x4, 4 => Unorm8x4
    ];
}

/// A fixed-size marker; `kind` is 0 dot, 1 cross, 2 diamond, 3 square.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct MarkerInstance {
    pub pos: [f32; 2],
    pub size_px: f32,
    pub kind: u32,
    pub color: [u8; 4],
}

impl MarkerInstance {
    pub const ATTRIBUTES: [wgpu::VertexAttribute; 4] = wgpu::vertex_attr_array![
        0 => Float32x2, 1 => Float32, 2 => Uint32, 3 => Unorm8x4
    ];
}

/// An arrow from `from` to `to`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct ArrowInstance {
    pub from: [f32; 2],
    pub to: [f32; 2],
    pub width_px: f32,
    pub color: [u8; 4],
}

impl ArrowInstance {
    pub const ATTRIBUTES: [wgpu::VertexAttribute; 4] = wgpu::vertex_attr_array![
        0 => Float32x2, 1 => Float32x2, 2 => Float32, 3 => Unorm8x4
    ];
}

// The WGSL side declares the same layouts; a size change here must be mirrored there.
const _: () = assert!(size_of::<Globals>() == 32);
const _: () = assert!(size_of::<GridLineInstance>() == 16);
const _: () = assert!(size_of::<PolygonVertex>() == 24);
const _: () = assert!(size_of::<LineInstance>() == 24);
const _: () = assert!(size_of::<DiscInstance>() == 24);
const _: () = assert!(size_of::<RobotInstance>() == 24);
const _: () = assert!(size_of::<MarkerInstance>() == 20);
const _: () = assert!(size_of::<ArrowInstance>() == 24);
