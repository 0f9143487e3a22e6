//! Homogeneous clipping (Sutherland–Hodgman) against the near and far planes and a
//! guard band around the image, then the perspective divide to screen space.
//!
//! Only near and far *must* be clipped (a vertex behind the eye has no screen position);
//! the guard band (`|x|, |y| ≤ GUARD_BAND·w`) keeps screen coordinates within a few image
//! widths so f32 edge arithmetic stays exact to a small fraction of a pixel even for a
//! triangle that spans 10⁸ pixels. Inside the guard band the scissor of the scanline
//! walk does the rest, so ordinary off-screen triangles are never cut. Intersections are
//! always computed from the inside endpoint towards the outside one, so two triangles
//! sharing an edge get bit-identical new vertices. Everything is on fixed-size arrays.

use super::ScreenVertex;
use glam::Vec4;

/// Half-width of the guard band in NDC units (the image is `[-1, 1]`).
pub const GUARD_BAND: f32 = 4.0;

/// The most vertices a triangle can have after clipping by six planes.
pub const MAX_CLIPPED: usize = 9;

/// A clip-space vertex with `N` attributes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClipVertex<const N: usize> {
    /// Clip-space position `(x, y, z, w)`; inside is `0 ≤ z ≤ w`.
    pub pos: Vec4,
    /// Attributes, interpolated linearly in clip space.
    pub attrs: [f32; N],
}

/// The polygon left after clipping, on the stack.
#[derive(Debug, Clone, Copy)]
pub struct ClipPolygon<const N: usize> {
    verts: [ClipVertex<N>; MAX_CLIPPED],
    len: usize,
}

impl<const N: usize> ClipPolygon<N> {
    /// The vertices, in order (a convex polygon, or empty).
    #[inline]
    pub fn vertices(&self) -> &[ClipVertex<N>] {
        &self.verts[..self.len]
    }
}

#[inline(always)]
fn distances<V: Into<[T; 4]>, T>(p: V) -> [T; 6]
where
    T: Copy + std::ops::Add<Output = T> + std::ops::Sub<Output = T> + std::ops::Mul<Output = T> + From<f32>,
{
    let [x, y, z, w] = p.into();
    let g = T::from(GUARD_BAND) * w;
    [z, w - z, g + x, g - x, g + y, g - y]
}

#[inline(always)]
/// Bit `k` set when `p` is outside plane `k` (near, far, then the four guard-band
/// sides); NaN counts as outside.
pub fn outcode(p: Vec4) -> u32 {
    let d = distances::<_, f32>(p);
    let mut code = 0;
    for (k, dk) in d.iter().enumerate() {
        // `!(d >= 0)` also catches NaN.
        if !(*dk >= 0.0) {
            code |= 1 << k;
        }
    }
    code
}

/// What clipping left of a triangle.
#[derive(Debug, Clone, Copy)]
pub enum Clipped<const N: usize> {
    /// Entirely inside: use the triangle as it is.
    Inside,
    /// Entirely outside one plane (or non-finite): draw nothing.
    Outside,
    /// Cut: draw this convex polygon instead.
    Cut(ClipPolygon<N>),
}

/// Clips triangle `t` against near, far and the guard band.
#[inline]
pub fn clip_triangle<const N: usize>(t: &[ClipVertex<N>; 3]) -> Clipped<N> {
    let (c0, c1, c2) = (outcode(t[0].pos), outcode(t[1].pos), outcode(t[2].pos));
    if c0 | c1 | c2 == 0 {
        return Clipped::Inside;
    }
    if c0 & c1 & c2 != 0 || !(t[0].pos.is_finite() && t[1].pos.is_finite() && t[2].pos.is_finite()) {
        return Clipped::Outside;
    }
    let mut a = ClipPolygon {
        verts: [t[0]; MAX_CLIPPED],
        len: 3,
    };
    a.verts[1] = t[1];
    a.verts[2] = t[2];
    let mut b = a;
    let planes = c0 | c1 | c2;
    for plane in 0..6 {
        if planes & (1 << plane) == 0 {
            continue;
        }
        clip_plane(&a, &mut b, plane);
        std::mem::swap(&mut a, &mut b);
        if a.len < 3 {
            return Clipped::Outside;
        }
    }
    Clipped::Cut(a)
}

fn clip_plane<const N: usize>(src: &ClipPolygon<N>, dst: &mut ClipPolygon<N>, plane: usize) {
    dst.len = 0;
    let n = src.len;
    for k in 0..n {
        let p = src.verts[k];
        let q = src.verts[(k + 1) % n];
        // In f64: the cut path is rare, and a vertex 10⁸ pixels away would otherwise lose
        // the intersection to f32 rounding of `d_in − d_out`.
        let dp = distances(p.pos.as_dvec4())[plane];
        let dq = distances(q.pos.as_dvec4())[plane];
        let (p_in, q_in) = (dp >= 0.0, dq >= 0.0);
        if p_in {
            push(dst, p);
        }
        if p_in != q_in {
            // From the inside endpoint towards the outside one.
            let (i, o, di, d_o) = if p_in { (p, q, dp, dq) } else { (q, p, dq, dp) };
            let t = di / (di - d_o);
            push(dst, lerp(&i, &o, t));
        }
    }
}

#[inline]
fn push<const N: usize>(dst: &mut ClipPolygon<N>, v: ClipVertex<N>) {
    if dst.len < MAX_CLIPPED {
        dst.verts[dst.len] = v;
        dst.len += 1;
    }
}

#[inline]
fn lerp<const N: usize>(a: &ClipVertex<N>, b: &ClipVertex<N>, t: f64) -> ClipVertex<N> {
    let mut attrs = a.attrs;
    for k in 0..N {
        attrs[k] = (f64::from(a.attrs[k]) + (f64::from(b.attrs[k]) - f64::from(a.attrs[k])) * t) as f32;
    }
    let (pa, pb) = (a.pos.as_dvec4(), b.pos.as_dvec4());
    ClipVertex {
        pos: (pa + (pb - pa) * t).as_vec4(),
        attrs,
    }
}

/// Perspective divide and viewport transform: NDC `[-1, 1]²` onto a `width × height`
/// image with y downwards. With `PERSP`, attributes are multiplied by `1/w` for
/// perspective-correct interpolation; without it `w` is 1 and nothing is divided.
#[inline(always)]
pub fn to_screen<const N: usize, const PERSP: bool>(
    v: &ClipVertex<N>,
    half_width: f32,
    half_height: f32,
) -> ScreenVertex<N> {
    let (inv_w, p) = if PERSP {
        let iw = 1.0 / v.pos.w;
        (iw, v.pos * iw)
    } else {
        (1.0, v.pos)
    };
    let mut attrs = v.attrs;
    if PERSP {
        for a in &mut attrs {
            *a *= inv_w;
        }
    }
    let (x, y) = screen_xy(p, half_width, half_height);
    ScreenVertex {
        x,
        y,
        z: p.z,
        inv_w,
        attrs,
    }
}

/// The viewport transform of an NDC position: `x = (x_ndc + 1)·W/2`,
/// `y = (1 − y_ndc)·H/2`. [`to_screen`] and the per-frame triangle classification share
/// it, so both see bit-identical screen positions.
#[inline(always)]
pub fn screen_xy(ndc: Vec4, half_width: f32, half_height: f32) -> (f32, f32) {
    ((ndc.x + 1.0) * half_width, (1.0 - ndc.y) * half_height)
}

/// The screen position of a clip-space point, exactly as [`to_screen`] computes it.
#[inline(always)]
pub fn clip_to_screen_xy<const PERSP: bool>(pos: Vec4, half_width: f32, half_height: f32) -> (f32, f32) {
    let p = if PERSP { pos * (1.0 / pos.w) } else { pos };
    screen_xy(p, half_width, half_height)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cv(x: f32, y: f32, z: f32, w: f32) -> ClipVertex<1> {
        ClipVertex {
            pos: Vec4::new(x, y, z, w),
            attrs: [x],
        }
    }

    #[test]
    fn inside_and_outside() {
        let t = [
            cv(0.0, 0.0, 0.5, 1.0),
            cv(0.5, 0.0, 0.5, 1.0),
            cv(0.0, 0.5, 0.5, 1.0),
        ];
        assert!(matches!(clip_triangle(&t), Clipped::Inside));
        let behind = [
            cv(0.0, 0.0, -0.5, 1.0),
            cv(0.5, 0.0, -0.5, 1.0),
            cv(0.0, 0.5, -0.1, 1.0),
        ];
        assert!(matches!(clip_triangle(&behind), Clipped::Outside));
        let nan = [
            cv(f32::NAN, 0.0, 0.5, 1.0),
            cv(0.5, 0.0, 0.5, 1.0),
            cv(0.0, 0.5, 0.5, 1.0),
        ];
        assert!(matches!(clip_triangle(&nan), Clipped::Outside));
    }

    #[test]
    fn near_plane_cut_keeps_the_inside_part() {
        // One vertex in front of the near plane (z < 0): a quad remains.
        let t = [
            cv(0.0, 0.0, -1.0, 1.0),
            cv(1.0, 0.0, 1.0, 2.0),
            cv(0.0, 1.0, 1.0, 2.0),
        ];
        let Clipped::Cut(out) = clip_triangle(&t) else {
            panic!("not cut")
        };
        let v = out.vertices();
        assert_eq!(v.len(), 4);
        for p in v {
            assert!(p.pos.z >= -1e-6 && p.pos.z <= p.pos.w);
            // Attributes follow the position.
            assert!((p.attrs[0] - p.pos.x).abs() < 1e-6);
        }
    }

    #[test]
    fn huge_triangle_is_cut_to_the_guard_band() {
        let t = [
            cv(-1e8, -1e8, 0.5, 1.0),
            cv(1e8, -1e8, 0.5, 1.0),
            cv(0.0, 1e8, 0.5, 1.0),
        ];
        let Clipped::Cut(out) = clip_triangle(&t) else {
            panic!("not cut")
        };
        for p in out.vertices() {
            assert!(
                p.pos.x.abs() <= GUARD_BAND * 1.0001 && p.pos.y.abs() <= GUARD_BAND * 1.0001,
                "{p:?}"
            );
        }
    }
}
