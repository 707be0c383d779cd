//! A block's triangles as the CPU kernel intersects them: obvhs's [`RtTriangle`], edges and
//! geometric normal computed once per block rather than once per test.

use std::fmt;
use std::ops::Deref;

use obvhs::rt_triangle::RtTriangle;
use obvhs::triangle::Triangle;

/// A block's triangles in its order, each as an [`RtTriangle`]. Derived from the block's
/// [`Triangle`]s (its `intersect` gives bit for bit the same distances as theirs), so a block's
/// bytes and its file hold only those.
#[derive(Clone, Default)]
pub struct IntersectionTriangles(Vec<RtTriangle>);

impl IntersectionTriangles {
    /// Precomputes `triangles`.
    pub fn new(triangles: &[Triangle]) -> Self {
        Self(triangles.iter().map(RtTriangle::from).collect())
    }
}

impl Deref for IntersectionTriangles {
    type Target = [RtTriangle];

    fn deref(&self) -> &[RtTriangle] {
        &self.0
    }
}

/// `RtTriangle` is not `Debug`: a block's debug output gives their count.
impl fmt::Debug for IntersectionTriangles {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "IntersectionTriangles({} triangles)", self.0.len())
    }
}
