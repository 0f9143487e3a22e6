//! The work counts of a frame ([`FrameStats`]), summed over entities and bands.

/// Work counts of one frame.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct FrameStats {
    /// Drawable entities in the world.
    pub entities: u32,
    /// Entities skipped whole: outside the view, or with a non-finite transform.
    pub entities_culled: u32,
    /// Entities skipped because their transform was not finite (counted in
    /// `entities_culled` too).
    pub entities_nonfinite: u32,
    /// Triangles of the entities considered (visible or not).
    pub triangles_in: u64,
    /// Triangles of entities skipped whole.
    pub triangles_skipped: u64,
    /// Triangles dropped as back-facing or edge-on.
    pub triangles_back: u64,
    /// Triangles of zero area in model space (a subset of `triangles_back`).
    pub triangles_degenerate: u64,
    /// Triangles cut by the near/far planes or the guard band.
    pub triangles_clipped: u64,
    /// Front-facing triangles entirely outside the view volume after clipping.
    pub triangles_outside: u64,
    /// Front-facing triangles of zero or non-finite area on screen (dropped before the
    /// fill).
    pub triangles_degenerate_screen: u64,
    /// Front-facing triangles inside the view that cover no pixel centre (dropped
    /// before the fill).
    pub triangles_empty: u64,
    /// Pixels written (passed the depth test).
    pub pixels_written: u64,
    /// Whether the frame used the depth buffer: off when the frame draws one convex mesh
    /// with back faces culled (its front faces cannot overlap, so the test, and clearing
    /// the depth buffer, would change nothing), unless
    /// [`RendererBuilder::skip_depth_when_convex`](crate::RendererBuilder::skip_depth_when_convex)
    /// is off.
    pub depth_test: bool,
    /// Entities with a [`Detail`](crate::lod::Detail) for which no level meets the
    /// world's [`Budget`](crate::budget::Budget): drawn at the finest level.
    pub budget_unmet: u32,
}

impl FrameStats {
    /// Triangles left after culling.
    pub fn triangles_front(&self) -> u64 {
        self.triangles_in - self.triangles_back - self.triangles_skipped
    }

    /// Adds another frame's (or band's) counts.
    pub fn add(&mut self, o: &FrameStats) {
        self.entities += o.entities;
        self.entities_culled += o.entities_culled;
        self.entities_nonfinite += o.entities_nonfinite;
        self.triangles_in += o.triangles_in;
        self.triangles_skipped += o.triangles_skipped;
        self.triangles_back += o.triangles_back;
        self.triangles_degenerate += o.triangles_degenerate;
        self.triangles_clipped += o.triangles_clipped;
        self.triangles_outside += o.triangles_outside;
        self.triangles_degenerate_screen += o.triangles_degenerate_screen;
        self.triangles_empty += o.triangles_empty;
        self.pixels_written += o.pixels_written;
        self.depth_test |= o.depth_test;
        self.budget_unmet += o.budget_unmet;
    }
}
