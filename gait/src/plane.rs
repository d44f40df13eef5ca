//! Planar geometry of the support polygon on the ground, in world x–y (m):
//! the margin of a point inside a convex polygon, the polygon shrunk by a
//! margin and its point nearest to another, and clipping a point into a disc
//! or out of one.

/// A point or vector in the ground's x–y plane, m.
pub type Point = [f64; 2];

/// The polygon's edges, each corner to the next.
fn edges<'a>(corners: &'a [Point]) -> impl Iterator<Item = (Point, Point)> + 'a {
    (0..corners.len()).map(move |i| (corners[i], corners[(i + 1) % corners.len()]))
}

/// The signed distance of `p` inside the convex polygon `corners` (in
/// counter-clockwise order): the least distance to an edge's line, negative
/// outside. With fewer than three corners, `-inf`.
pub fn margin(p: Point, corners: &[Point]) -> f64 {
    if corners.len() < 3 {
        return f64::NEG_INFINITY;
    }
    let orientation = area(corners).signum();
    edges(corners)
        .map(|(a, b)| {
            let (ex, ey) = (b[0] - a[0], b[1] - a[1]);
            let length = ex.hypot(ey).max(1e-12);
            orientation * (ex * (p[1] - a[1]) - ey * (p[0] - a[0])) / length
        })
        .fold(f64::INFINITY, f64::min)
}

/// Twice the signed area of the polygon (positive counter-clockwise).
fn area(corners: &[Point]) -> f64 {
    edges(corners).map(|(a, b)| a[0] * b[1] - b[0] * a[1]).sum()
}

/// `p` moved onto the disc of `radius` around `centre` if it lies outside it.
pub fn into_disc(p: Point, centre: Point, radius: f64) -> Point {
    let (dx, dy) = (p[0] - centre[0], p[1] - centre[1]);
    let distance = dx.hypot(dy);
    if distance <= radius {
        return p;
    }
    let scale = radius.max(0.0) / distance;
    [centre[0] + scale * dx, centre[1] + scale * dy]
}

/// `p` moved radially out of the disc of `radius` around `centre` if it lies
/// inside it (straight away from `centre`; along +x if on it).
pub fn out_of_disc(p: Point, centre: Point, radius: f64) -> Point {
    let (dx, dy) = (p[0] - centre[0], p[1] - centre[1]);
    let distance = dx.hypot(dy);
    if distance >= radius {
        return p;
    }
    let (ux, uy) = if distance > 1e-12 { (dx / distance, dy / distance) } else { (1.0, 0.0) };
    [centre[0] + radius * ux, centre[1] + radius * uy]
}

/// The convex polygon `corners` with every edge moved `inset` inwards, and
/// its corner count; `None` if nothing is left (the polygon is narrower than
/// twice `inset` somewhere).
pub fn shrunk(corners: &[Point], inset: f64) -> Option<([Point; 4], usize)> {
    let n = corners.len();
    if !(3..=4).contains(&n) {
        return None;
    }
    let orientation = area(corners).signum();
    // Edge i's line moved inwards: a point `a` on it and its direction `e`.
    let line = |i: usize| {
        let (a, b) = (corners[i], corners[(i + 1) % n]);
        let e = [b[0] - a[0], b[1] - a[1]];
        let length = e[0].hypot(e[1]).max(1e-12);
        let inward = [-orientation * e[1] / length, orientation * e[0] / length];
        ([a[0] + inset * inward[0], a[1] + inset * inward[1]], e)
    };
    let mut out = [[0.0; 2]; 4];
    for (i, corner) in out.iter_mut().enumerate().take(n) {
        let ((p, d), (q, e)) = (line((i + n - 1) % n), line(i));
        let cross = d[0] * e[1] - d[1] * e[0];
        if cross.abs() < 1e-12 {
            return None;
        }
        let s = ((q[0] - p[0]) * e[1] - (q[1] - p[1]) * e[0]) / cross;
        *corner = [p[0] + s * d[0], p[1] + s * d[1]];
    }
    let same_way = area(&out[..n]).signum() == orientation;
    (same_way && out[..n].iter().all(|&c| margin(c, corners) >= inset - 1e-9)).then_some((out, n))
}

/// The point of the convex polygon `corners` nearest to `p` (`p` itself if inside).
pub fn nearest_inside(p: Point, corners: &[Point]) -> Point {
    if margin(p, corners) >= 0.0 {
        return p;
    }
    let onto = |(a, b): (Point, Point)| {
        let e = [b[0] - a[0], b[1] - a[1]];
        let s = (((p[0] - a[0]) * e[0] + (p[1] - a[1]) * e[1]) / (e[0] * e[0] + e[1] * e[1]).max(1e-24))
            .clamp(0.0, 1.0);
        [a[0] + s * e[0], a[1] + s * e[1]]
    };
    let distance = |q: &Point| (q[0] - p[0]).hypot(q[1] - p[1]);
    edges(corners).map(onto).min_by(|a, b| distance(a).total_cmp(&distance(b))).unwrap_or(p)
}

#[cfg(test)]
mod tests {
    use super::*;

    const SQUARE: [Point; 4] = [[1.0, 1.0], [-1.0, 1.0], [-1.0, -1.0], [1.0, -1.0]];

    #[test]
    fn margin_is_the_distance_to_the_nearest_edge_and_negative_outside() {
        assert!((margin([0.0, 0.0], &SQUARE) - 1.0).abs() < 1e-12);
        assert!((margin([0.5, 0.2], &SQUARE) - 0.5).abs() < 1e-12);
        assert!((margin([1.5, 0.0], &SQUARE) + 0.5).abs() < 1e-12);
        let clockwise: Vec<Point> = SQUARE.iter().rev().copied().collect();
        assert!((margin([0.5, 0.2], &clockwise) - 0.5).abs() < 1e-12, "orientation does not matter");
        let triangle = [SQUARE[0], SQUARE[1], SQUARE[2]];
        assert!(margin([0.5, -0.2], &triangle) < 0.0, "beyond the diagonal");
    }

    #[test]
    fn a_shrunk_polygon_keeps_its_inset_from_every_edge() {
        let triangle = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]];
        let (inner, n) = shrunk(&triangle, 0.1).expect("room left");
        assert_eq!(n, 3);
        for c in &inner[..n] {
            assert!((margin(*c, &triangle) - 0.1).abs() < 1e-12, "{c:?}");
        }
        assert!((inner[0][0] - 0.1).abs() < 1e-12 && (inner[0][1] - 0.1).abs() < 1e-12);
        let (square, _) = shrunk(&SQUARE, 0.5).unwrap();
        assert!((margin([0.0, 0.0], &square[..4]) - 0.5).abs() < 1e-12);
        assert!(shrunk(&triangle, 0.4).is_none(), "the inradius is 0.293");
        assert!(shrunk(&SQUARE, 1.01).is_none());
    }

    #[test]
    fn the_nearest_point_inside_is_the_point_itself_or_on_an_edge() {
        assert_eq!(nearest_inside([0.2, 0.3], &SQUARE), [0.2, 0.3]);
        assert_eq!(nearest_inside([3.0, 0.5], &SQUARE), [1.0, 0.5]);
        assert_eq!(nearest_inside([3.0, 4.0], &SQUARE), [1.0, 1.0]);
        let triangle = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]];
        let q = nearest_inside([1.0, 1.0], &triangle);
        assert!((q[0] - 0.5).abs() < 1e-12 && (q[1] - 0.5).abs() < 1e-12);
    }

    #[test]
    fn discs_clip_in_and_out() {
        let near = |p: Point, q: Point| (p[0] - q[0]).hypot(p[1] - q[1]) < 1e-12;
        assert!(near(into_disc([3.0, 4.0], [0.0, 0.0], 1.0), [0.6, 0.8]));
        assert_eq!(into_disc([0.3, 0.4], [0.0, 0.0], 1.0), [0.3, 0.4]);
        assert!(near(out_of_disc([0.3, 0.4], [0.0, 0.0], 1.0), [0.6, 0.8]));
        assert_eq!(out_of_disc([3.0, 4.0], [0.0, 0.0], 1.0), [3.0, 4.0]);
    }
}
