//! Filled simple polygons (obstacles, regions): convex or not, either winding.
//!
//! How it works: each polygon is cleaned (non-finite and repeated points dropped), turned
//! counter-clockwise, and triangulated on the CPU by ear clipping (parry2d 0.31 keeps its ear
//! clipping crate-private, so it is written out here). Anti-aliasing uses the same 1 px ramp as the
//! SDF primitives, built from geometry: every corner gets two vertices, moved half a pixel inwards
//! (coverage 1) and outwards (coverage 0) along its miter, so the fill is the triangulation of the
//! inner ring and a one-pixel feather strip of two triangles per edge joins inner to outer ring. The
//! miter is computed here in world directions; the vertex shader scales it to pixels, so the feather
//! stays 1 px wide at any zoom. Everything goes into one vertex and one index buffer and is drawn
//! with a single indexed draw, in scene order.

use super::buffer::GrowableBuffer;
use super::gpu_types::PolygonVertex;
use super::{PipelineShared, VertexInput};
use crate::scene::{FilledPolygon, Vec2};

/// Longest miter, in feather half-widths: caps the spike at very sharp corners.
const MAX_MITER: f32 = 4.0;

pub(super) struct PolygonRenderer {
    pipeline: wgpu::RenderPipeline,
    vertices: GrowableBuffer<PolygonVertex>,
    indices: GrowableBuffer<u32>,
    /// Scratch space reused across frames.
    points: Vec<Vec2>,
    triangles: Vec<[u32; 3]>,
}

impl PolygonRenderer {
    pub fn new(shared: &PipelineShared<'_>) -> Self {
        let module = super::shader::module(
            shared.device,
            "polygon.wgsl",
            include_str!("../../shaders/polygon.wgsl"),
        );
        let pipeline = shared.pipeline(
            "vrcsim polygon",
            &module,
            &VertexInput {
                stride: size_of::<PolygonVertex>() as u64,
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes: &PolygonVertex::ATTRIBUTES,
                topology: wgpu::PrimitiveTopology::TriangleList,
            },
        );
        Self {
            pipeline,
            vertices: GrowableBuffer::new("vrcsim polygon vertices", wgpu::BufferUsages::VERTEX),
            indices: GrowableBuffer::new("vrcsim polygon indices", wgpu::BufferUsages::INDEX),
            points: Vec::new(),
            triangles: Vec::new(),
        }
    }

    pub fn prepare(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, polygons: &[FilledPolygon]) {
        self.vertices.staging.clear();
        self.indices.staging.clear();
        for polygon in polygons {
            clean_ccw(&polygon.points, &mut self.points);
            if self.points.len() < 3 {
                continue;
            }
            triangulate(&self.points, &mut self.triangles);
            append_feathered(
                &self.points,
                &self.triangles,
                polygon.fill,
                &mut self.vertices.staging,
                &mut self.indices.staging,
            );
        }
        self.vertices.upload(device, queue);
        self.indices.upload(device, queue);
    }

    pub fn paint(&self, pass: &mut wgpu::RenderPass<'_>) {
        if let (Some(vertices), Some(indices)) = (self.vertices.slice(), self.indices.slice()) {
            pass.set_pipeline(&self.pipeline);
            pass.set_vertex_buffer(0, vertices);
            pass.set_index_buffer(indices, wgpu::IndexFormat::Uint32);
            pass.draw_indexed(0..self.indices.len(), 0, 0..1);
        }
    }
}

/// Twice the signed area (positive for counter-clockwise, y up).
fn signed_area2(points: &[Vec2]) -> f32 {
    let n = points.len();
    (0..n).map(|i| points[i].perp_dot(points[(i + 1) % n])).sum()
}

/// `out` = the polygon without non-finite or repeated points, counter-clockwise; empty when
/// fewer than 3 points or no area remain.
pub(super) fn clean_ccw(points: &[Vec2], out: &mut Vec<Vec2>) {
    out.clear();
    for &p in points.iter().filter(|p| p.is_finite()) {
        if out.last().is_none_or(|&q| (p - q).length_squared() > 1e-12) {
            out.push(p);
        }
    }
    while out.len() > 1 && (out[0] - out[out.len() - 1]).length_squared() <= 1e-12 {
        out.pop();
    }
    if out.len() < 3 {
        out.clear();
        return;
    }
    let area2 = signed_area2(out);
    if !area2.is_finite() || area2.abs() < 1e-10 {
        out.clear();
    } else if area2 < 0.0 {
        out.reverse();
    }
}

/// Ear clipping of a counter-clockwise simple polygon into `out` (indices into `points`). A polygon
/// that is not simple still gets triangles (a fan of what no ear could be cut from), never a panic.
pub(super) fn triangulate(points: &[Vec2], out: &mut Vec<[u32; 3]>) {
    out.clear();
    let mut ring: Vec<u32> = (0..u32::try_from(points.len()).unwrap_or(u32::MAX)).collect();
    let at = |i: u32| points[i as usize];
    while ring.len() > 3 {
        let m = ring.len();
        let ear = (0..m).find(|&k| {
            let (ia, ib, ic) = (ring[(k + m - 1) % m], ring[k], ring[(k + 1) % m]);
            let (a, b, c) = (at(ia), at(ib), at(ic));
            if (b - a).perp_dot(c - b) <= 0.0 {
                return false; // reflex or flat corner
            }
            !ring
                .iter()
                .filter(|&&j| j != ia && j != ib && j != ic)
                .any(|&j| in_triangle(at(j), a, b, c))
        });
        match ear {
            Some(k) => {
                out.push([ring[(k + m - 1) % m], ring[k], ring[(k + 1) % m]]);
                ring.remove(k);
            }
            None => {
                // Not simple (or numerically so): fan out the rest.
                for k in 1..m - 1 {
                    out.push([ring[0], ring[k], ring[k + 1]]);
                }
                return;
            }
        }
    }
    if let [a, b, c] = ring[..] {
        out.push([a, b, c]);
    }
}

/// Inside or on the boundary of the counter-clockwise triangle `abc`.
fn in_triangle(p: Vec2, a: Vec2, b: Vec2, c: Vec2) -> bool {
    (b - a).perp_dot(p - a) >= 0.0 && (c - b).perp_dot(p - b) >= 0.0 && (a - c).perp_dot(p - c) >= 0.0
}

/// Appends the inner ring (coverage 1), the outer ring (coverage 0), the fill triangles over the
/// inner ring and the feather strip between the rings.
fn append_feathered(
    points: &[Vec2],
    triangles: &[[u32; 3]],
    fill: crate::scene::Rgba,
    vertices: &mut Vec<PolygonVertex>,
    indices: &mut Vec<u32>,
) {
    let n = points.len();
    let base = u32::try_from(vertices.len()).unwrap_or(u32::MAX);
    for i in 0..n {
        let prev = points[(i + n - 1) % n];
        let here = points[i];
        let next = points[(i + 1) % n];
        // Outward normals of a counter-clockwise polygon point to the right of each edge.
        let n0 = right_normal(here - prev);
        let n1 = right_normal(next - here);
        let sum = n0 + n1;
        let denom = 1.0 + n0.dot(n1);
        let mut miter = if denom > 1e-3 { sum / denom } else { n0 };
        if miter.length() > MAX_MITER {
            miter = miter.normalize_or_zero() * MAX_MITER;
        }
        for (offset, coverage) in [(-0.5, 1.0), (0.5, 0.0)] {
            vertices.push(PolygonVertex {
                pos: here.to_array(),
                offset: (miter * offset).to_array(),
                coverage,
                color: fill,
            });
        }
    }
    let inner = |i: u32| base + 2 * i;
    let outer = |i: u32| base + 2 * i + 1;
    for t in triangles {
        indices.extend(t.iter().map(|&i| inner(i)));
    }
    let n = u32::try_from(n).unwrap_or(u32::MAX);
    for i in 0..n {
        let j = (i + 1) % n;
        indices.extend([inner(i), outer(i), outer(j), inner(i), outer(j), inner(j)]);
    }
}

fn right_normal(d: Vec2) -> Vec2 {
    Vec2::new(d.y, -d.x).normalize_or_zero()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn area(points: &[Vec2], tris: &[[u32; 3]]) -> f32 {
        tris.iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| points[i as usize]);
                (b - a).perp_dot(c - a) * 0.5
            })
            .sum()
    }

    #[test]
    fn l_shape_either_winding_triangulates_to_its_area() {
        let l = [
            Vec2::new(0.0, 0.0),
            Vec2::new(2.0, 0.0),
            Vec2::new(2.0, 1.0),
            Vec2::new(1.0, 1.0),
            Vec2::new(1.0, 2.0),
            Vec2::new(0.0, 2.0),
        ];
        for reversed in [false, true] {
            let mut input = l.to_vec();
            if reversed {
                input.reverse();
            }
            let mut pts = Vec::new();
            clean_ccw(&input, &mut pts);
            let mut tris = Vec::new();
            triangulate(&pts, &mut tris);
            assert_eq!(tris.len(), 4);
            assert!((area(&pts, &tris) - 3.0).abs() < 1e-5);
        }
    }

    #[test]
    fn degenerate_polygons_are_dropped() {
        let mut pts = Vec::new();
        clean_ccw(&[Vec2::ZERO, Vec2::X, Vec2::X * 2.0], &mut pts);
        assert!(pts.is_empty());
        clean_ccw(&[Vec2::ZERO, Vec2::X, Vec2::X, Vec2::ZERO], &mut pts);
        assert!(pts.is_empty());
    }
}
