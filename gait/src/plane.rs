//! Planar geometry of the support polygon on the ground, in world x–y (m):
//! the margin of a point inside a convex polygon, and clipping a point into a
//! disc or out of one.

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
    fn discs_clip_in_and_out() {
        let near = |p: Point, q: Point| (p[0] - q[0]).hypot(p[1] - q[1]) < 1e-12;
        assert!(near(into_disc([3.0, 4.0], [0.0, 0.0], 1.0), [0.6, 0.8]));
        assert_eq!(into_disc([0.3, 0.4], [0.0, 0.0], 1.0), [0.3, 0.4]);
        assert!(near(out_of_disc([0.3, 0.4], [0.0, 0.0], 1.0), [0.6, 0.8]));
        assert_eq!(out_of_disc([3.0, 4.0], [0.0, 0.0], 1.0), [3.0, 4.0]);
    }
}
