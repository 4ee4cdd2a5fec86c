//! Convex regions in a plane: the projection of a solid onto a world coordinate plane, and the
//! exact RCC-8 classification of two such regions.
//!
//! The projection of a convex solid is the convex hull of its projected vertices, so a box
//! projects exactly (at most a hexagon) and a cylinder as the projection of its inscribed
//! 16-sided prism. Distances between regions are Euclidean: the separating-axis test gives the
//! penetration depth when they overlap, vertex-to-edge distances the gap when they do not.

use nalgebra::Vector2;

use super::rcc8::{Rcc8, classify_measures};

/// Most vertices a region can have: both 16-gon caps of a projected cylinder.
pub const MAX_VERTICES: usize = 32;

/// A convex polygon, counter-clockwise, held inline so relating two bodies never allocates.
#[derive(Debug, Clone, Copy)]
pub struct ConvexRegion {
    vertices: [Vector2<f64>; MAX_VERTICES],
    len: usize,
}

impl ConvexRegion {
    /// The convex hull of `points` (at most `MAX_VERTICES`; extra points are ignored).
    pub fn hull(points: &[Vector2<f64>]) -> ConvexRegion {
        let mut sorted = [Vector2::zeros(); MAX_VERTICES];
        let n = points.len().min(MAX_VERTICES);
        sorted[..n].copy_from_slice(&points[..n]);
        let sorted = &mut sorted[..n];
        if n < 3 {
            let mut region = ConvexRegion {
                vertices: [Vector2::zeros(); MAX_VERTICES],
                len: n,
            };
            region.vertices[..n].copy_from_slice(sorted);
            return region;
        }
        sorted.sort_by(|p, q| p.x.total_cmp(&q.x).then(p.y.total_cmp(&q.y)));
        // Andrew's monotone chain: lower hull left to right, then upper hull right to left.
        let mut hull = [Vector2::zeros(); 2 * MAX_VERTICES];
        let mut k = 0;
        for pass in 0..2 {
            let start = k;
            let ordered: &mut dyn Iterator<Item = &Vector2<f64>> = if pass == 0 {
                &mut sorted.iter()
            } else {
                &mut sorted.iter().rev()
            };
            for p in ordered {
                while k >= start + 2 && cross(hull[k - 2], hull[k - 1], *p) <= 0.0 {
                    k -= 1;
                }
                hull[k] = *p;
                k += 1;
            }
            // The last point of each chain starts the other one.
            k -= 1;
        }
        let mut region = ConvexRegion {
            vertices: [Vector2::zeros(); MAX_VERTICES],
            len: k.min(MAX_VERTICES),
        };
        region.vertices[..region.len].copy_from_slice(&hull[..region.len]);
        region
    }

    /// A region from vertices already convex and counter-clockwise (at most `MAX_VERTICES`).
    pub fn from_convex(vertices: &[Vector2<f64>]) -> ConvexRegion {
        let len = vertices.len().min(MAX_VERTICES);
        let mut region = ConvexRegion {
            vertices: [Vector2::zeros(); MAX_VERTICES],
            len,
        };
        region.vertices[..len].copy_from_slice(&vertices[..len]);
        region
    }

    /// The axis-aligned rectangle with these lower and upper corners.
    pub fn rectangle(lo: [f64; 2], hi: [f64; 2]) -> ConvexRegion {
        let mut region = ConvexRegion {
            vertices: [Vector2::zeros(); MAX_VERTICES],
            len: 4,
        };
        region.vertices[..4].copy_from_slice(&[
            Vector2::new(lo[0], lo[1]),
            Vector2::new(hi[0], lo[1]),
            Vector2::new(hi[0], hi[1]),
            Vector2::new(lo[0], hi[1]),
        ]);
        region
    }

    /// The vertices, counter-clockwise.
    pub fn vertices(&self) -> &[Vector2<f64>] {
        &self.vertices[..self.len]
    }

    /// Each edge as (start, outward unit normal); degenerate edges are skipped.
    fn edges(&self) -> impl Iterator<Item = (Vector2<f64>, Vector2<f64>)> + '_ {
        let v = self.vertices();
        (0..v.len()).filter_map(move |i| {
            let (p, q) = (v[i], v[(i + 1) % v.len()]);
            let d = q - p;
            let len = d.norm();
            (len > 0.0).then(|| (p, Vector2::new(d.y, -d.x) / len))
        })
    }

    /// How deep `other` lies inside `self`: the least distance of any of its vertices from
    /// this region's boundary, negative if some vertex is outside.
    fn depth_of(&self, other: &ConvexRegion) -> f64 {
        self.edges()
            .map(|(p, n)| {
                other
                    .vertices()
                    .iter()
                    .map(|v| n.dot(&(p - v)))
                    .fold(f64::INFINITY, f64::min)
            })
            .fold(f64::INFINITY, f64::min)
    }

    /// The largest gap along any of this region's edge normals between it and `other`.
    fn max_gap_against(&self, other: &ConvexRegion) -> f64 {
        self.edges()
            .map(|(p, n)| {
                other
                    .vertices()
                    .iter()
                    .map(|v| n.dot(&(v - p)))
                    .fold(f64::INFINITY, f64::min)
            })
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// Euclidean distance between the boundaries of two disjoint regions.
    fn gap_distance(&self, other: &ConvexRegion) -> f64 {
        let one_way = |a: &ConvexRegion, b: &ConvexRegion| {
            let bv = b.vertices();
            a.vertices()
                .iter()
                .flat_map(|p| (0..bv.len()).map(move |i| (p, bv[i], bv[(i + 1) % bv.len()])))
                .map(|(p, s, e)| point_segment_distance(*p, s, e))
                .fold(f64::INFINITY, f64::min)
        };
        one_way(self, other).min(one_way(other, self))
    }

    /// Signed distance: the gap if disjoint, minus the penetration depth if overlapping.
    ///
    /// Only the sign and whether it is within `tol` matter to RCC-8, so a gap the separating
    /// axes already show to exceed `tol` is returned as is, without the exact distance.
    pub fn signed_distance(&self, other: &ConvexRegion, tol: f64) -> f64 {
        let sat = self.max_gap_against(other).max(other.max_gap_against(self));
        if sat > 0.0 && sat <= tol {
            self.gap_distance(other)
        } else {
            sat
        }
    }

    /// The RCC-8 relation of `self` to `other` with contact tolerance `tol`.
    pub fn classify(&self, other: &ConvexRegion, tol: f64) -> Rcc8 {
        let separation = self.signed_distance(other, tol);
        if separation > tol {
            return Rcc8::Dc;
        }
        // Within the band a thin region can be a part as well as touching: the rule needs
        // the depths to choose.
        classify_measures(separation, other.depth_of(self), self.depth_of(other), tol)
    }
}

/// Twice the signed area of triangle (o, a, b): positive when b is left of o→a.
fn cross(o: Vector2<f64>, a: Vector2<f64>, b: Vector2<f64>) -> f64 {
    (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x)
}

/// Distance from point `p` to the segment from `s` to `e`.
fn point_segment_distance(p: Vector2<f64>, s: Vector2<f64>, e: Vector2<f64>) -> f64 {
    let d = e - s;
    let len2 = d.norm_squared();
    let t = if len2 > 0.0 {
        ((p - s).dot(&d) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p - (s + d * t)).norm()
}

#[cfg(test)]
mod tests {
    use super::*;

    const TOL: f64 = 1e-3;

    fn rect(x0: f64, y0: f64, x1: f64, y1: f64) -> ConvexRegion {
        ConvexRegion::hull(&[
            Vector2::new(x0, y0),
            Vector2::new(x1, y0),
            Vector2::new(x1, y1),
            Vector2::new(x0, y1),
        ])
    }

    fn diamond(cx: f64, cy: f64, r: f64) -> ConvexRegion {
        ConvexRegion::hull(&[
            Vector2::new(cx + r, cy),
            Vector2::new(cx, cy + r),
            Vector2::new(cx - r, cy),
            Vector2::new(cx, cy - r),
        ])
    }

    #[test]
    fn hull_drops_interior_points() {
        let r = ConvexRegion::hull(&[
            Vector2::new(0.0, 0.0),
            Vector2::new(0.5, 0.5),
            Vector2::new(1.0, 0.0),
            Vector2::new(1.0, 1.0),
            Vector2::new(0.0, 1.0),
        ]);
        assert_eq!(r.vertices().len(), 4);
    }

    #[test]
    fn rectangles_cover_the_eight_relations() {
        let b = rect(0.0, 0.0, 2.0, 2.0);
        assert_eq!(rect(3.0, 0.0, 4.0, 1.0).classify(&b, TOL), Rcc8::Dc);
        assert_eq!(rect(2.0, 0.0, 3.0, 1.0).classify(&b, TOL), Rcc8::Ec);
        assert_eq!(rect(1.0, 1.0, 3.0, 3.0).classify(&b, TOL), Rcc8::Po);
        assert_eq!(rect(0.0, 0.0, 2.0, 2.0).classify(&b, TOL), Rcc8::Eq);
        assert_eq!(rect(0.0, 0.5, 1.0, 1.5).classify(&b, TOL), Rcc8::Tpp);
        assert_eq!(rect(0.5, 0.5, 1.5, 1.5).classify(&b, TOL), Rcc8::Ntpp);
        assert_eq!(b.classify(&rect(0.0, 0.5, 1.0, 1.5), TOL), Rcc8::Tppi);
        assert_eq!(b.classify(&rect(0.5, 0.5, 1.5, 1.5), TOL), Rcc8::Ntppi);
    }

    #[test]
    fn corner_to_corner_gap_is_euclidean() {
        // Separated by 0.8 mm along both x and y: 1.13 mm apart, so disconnected at 1 mm.
        let a = rect(0.0, 0.0, 1.0, 1.0);
        let b = rect(1.0008, 1.0008, 2.0, 2.0);
        assert!((a.signed_distance(&b, TOL) - 0.0008 * 2f64.sqrt()).abs() < 1e-9);
        assert_eq!(a.classify(&b, TOL), Rcc8::Dc);
        let c = rect(1.0005, 1.0005, 2.0, 2.0);
        assert_eq!(a.classify(&c, TOL), Rcc8::Ec);
    }

    #[test]
    fn rotated_square_touching_an_edge() {
        // A diamond whose right corner touches the left side of the square.
        let square = rect(1.0, -1.0, 3.0, 1.0);
        assert_eq!(diamond(0.0, 0.0, 1.0).classify(&square, TOL), Rcc8::Ec);
        assert_eq!(diamond(-0.01, 0.0, 1.0).classify(&square, TOL), Rcc8::Dc);
        assert_eq!(diamond(0.01, 0.0, 1.0).classify(&square, TOL), Rcc8::Po);
        // A diamond inscribed in a square touches it at four corners.
        assert_eq!(diamond(2.0, 0.0, 1.0).classify(&square, TOL), Rcc8::Tpp);
        assert_eq!(diamond(2.0, 0.0, 0.9).classify(&square, TOL), Rcc8::Ntpp);
    }
}
