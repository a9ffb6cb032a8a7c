//! Plane geometry of the drawing, in SVG user units (y grows downwards).

use std::ops::{Add, Mul, Sub};

/// A point or a vector.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct Point {
    pub(crate) x: f64,
    pub(crate) y: f64,
}

impl Point {
    pub(crate) fn new(x: f64, y: f64) -> Self {
        Point { x, y }
    }

    pub(crate) fn length(self) -> f64 {
        self.x.hypot(self.y)
    }

    #[cfg(test)]
    pub(crate) fn distance(self, other: Point) -> f64 {
        (self - other).length()
    }

    /// The unit vector in this direction, or `None` for the zero vector.
    pub(crate) fn unit(self) -> Option<Point> {
        let length = self.length();
        (length > 1e-9).then(|| self * (1.0 / length))
    }

    /// This direction turned a quarter to the left as seen on screen: for a bond drawn left
    /// to right, up. The effort label and the half-arrow's barb go on this side.
    pub(crate) fn left(self) -> Point {
        Point::new(self.y, -self.x)
    }

    /// The point a fraction `t` of the way from `self` to `other`.
    pub(crate) fn lerp(self, other: Point, t: f64) -> Point {
        self + (other - self) * t
    }
}

impl Add for Point {
    type Output = Point;
    fn add(self, other: Point) -> Point {
        Point::new(self.x + other.x, self.y + other.y)
    }
}

impl Sub for Point {
    type Output = Point;
    fn sub(self, other: Point) -> Point {
        Point::new(self.x - other.x, self.y - other.y)
    }
}

impl Mul<f64> for Point {
    type Output = Point;
    fn mul(self, k: f64) -> Point {
        Point::new(self.x * k, self.y * k)
    }
}

/// The half extents of an element's box around its centre.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct HalfSize {
    pub(crate) w: f64,
    pub(crate) h: f64,
}

impl HalfSize {
    /// The larger of two half sizes, side by side.
    pub(crate) fn max(self, other: HalfSize) -> HalfSize {
        HalfSize {
            w: self.w.max(other.w),
            h: self.h.max(other.h),
        }
    }

    /// Whether boxes of these half sizes centred at `a` and `b` overlap.
    #[cfg(test)]
    pub(crate) fn overlaps(self, a: Point, other: HalfSize, b: Point) -> bool {
        (a.x - b.x).abs() < self.w + other.w && (a.y - b.y).abs() < self.h + other.h
    }
}

/// An axis-aligned rectangle, relative to some anchor point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Rect {
    pub(crate) min: Point,
    pub(crate) max: Point,
}

impl Rect {
    /// The rectangle grown by `by.x` left and right and `by.y` up and down.
    pub(crate) fn grown(self, by: Point) -> Rect {
        Rect {
            min: self.min - by,
            max: self.max + by,
        }
    }

    /// The interval of `t ≥ 0` over which the point `dir·t` lies in the rectangle, if any.
    pub(crate) fn ray_interval(self, dir: Point) -> Option<(f64, f64)> {
        let mut range = (0.0f64, f64::INFINITY);
        for (d, low, high) in [
            (dir.x, self.min.x, self.max.x),
            (dir.y, self.min.y, self.max.y),
        ] {
            if d.abs() < 1e-9 {
                if low > 0.0 || high < 0.0 {
                    return None;
                }
                continue;
            }
            let (a, b) = (low / d, high / d);
            range = (range.0.max(a.min(b)), range.1.min(a.max(b)));
        }
        (range.0 <= range.1).then_some(range)
    }

    /// The half size of the smallest box centred on the anchor that holds this rectangle.
    pub(crate) fn centred_half(self) -> HalfSize {
        HalfSize {
            w: self.min.x.abs().max(self.max.x.abs()),
            h: self.min.y.abs().max(self.max.y.abs()),
        }
    }
}

/// The smallest axis-aligned rectangle holding everything drawn so far.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Bounds {
    pub(crate) min: Point,
    pub(crate) max: Point,
}

impl Default for Bounds {
    fn default() -> Self {
        Bounds {
            min: Point::new(f64::INFINITY, f64::INFINITY),
            max: Point::new(f64::NEG_INFINITY, f64::NEG_INFINITY),
        }
    }
}

impl Bounds {
    pub(crate) fn include(&mut self, p: Point) {
        self.min = Point::new(self.min.x.min(p.x), self.min.y.min(p.y));
        self.max = Point::new(self.max.x.max(p.x), self.max.y.max(p.y));
    }

    pub(crate) fn include_box(&mut self, centre: Point, half: HalfSize) {
        self.include(Point::new(centre.x - half.w, centre.y - half.h));
        self.include(Point::new(centre.x + half.w, centre.y + half.h));
    }

    pub(crate) fn is_empty(&self) -> bool {
        self.min.x > self.max.x || self.min.y > self.max.y
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn left_of_a_rightward_bond_is_up_on_screen() {
        assert_eq!(Point::new(1.0, 0.0).left(), Point::new(0.0, -1.0));
        assert_eq!(Point::new(0.0, -1.0).left(), Point::new(-1.0, 0.0));
    }

    #[test]
    fn a_ray_meets_a_rectangle_over_an_interval() {
        let around = Rect {
            min: Point::new(-20.0, -10.0),
            max: Point::new(20.0, 10.0),
        };
        assert_eq!(around.ray_interval(Point::new(1.0, 0.0)), Some((0.0, 20.0)));
        assert_eq!(
            around.ray_interval(Point::new(0.0, -1.0)),
            Some((0.0, 10.0))
        );
        let diagonal = Point::new(1.0, 1.0).unit().unwrap_or_default();
        let (_, out) = around.ray_interval(diagonal).unwrap_or_default();
        assert!((out - 10.0 * 2f64.sqrt()).abs() < 1e-9);
        let aside = Rect {
            min: Point::new(5.0, 2.0),
            max: Point::new(15.0, 12.0),
        };
        assert_eq!(aside.ray_interval(Point::new(1.0, 0.0)), None);
        assert_eq!(aside.ray_interval(Point::new(-1.0, 0.0)), None);
        assert_eq!(
            aside.ray_interval(Point::new(0.6, 0.8)),
            Some((5.0 / 0.6, 15.0))
        );
    }
}
