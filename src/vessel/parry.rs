//! The one place decant's geometry meets parry3d-f64's: glam through `[f64; 3]` (parry uses glam
//! through `glamx`, another version), triangle meshes, and the mesh queries decant asks of it
//! (point containment with pseudo-normals, point projection).

use glam::DVec3;
use parry3d_f64::math::Vector;
use parry3d_f64::query::PointQuery;
use parry3d_f64::shape::{TriMesh, TriMeshFlags};

/// decant's point as parry's.
pub fn to_vector(p: DVec3) -> Vector {
    Vector::from_array(p.to_array())
}

/// parry's point as decant's.
pub fn from_vector(p: Vector) -> DVec3 {
    DVec3::from_array(p.to_array())
}

/// A triangle mesh as parry's, oriented (pseudo-normals for containment) when `oriented`
/// (`None` when parry refuses it).
pub fn trimesh(positions: &[DVec3], triangles: &[[u32; 3]], oriented: bool) -> Option<TriMesh> {
    let v: Vec<Vector> = positions.iter().map(|p| to_vector(*p)).collect();
    let flags = if oriented { TriMeshFlags::ORIENTED } else { TriMeshFlags::empty() };
    TriMesh::with_flags(v, triangles.to_vec(), flags).ok()
}

/// Whether `p` is inside the closed, outward-oriented mesh.
pub fn contains(mesh: &TriMesh, p: DVec3) -> bool {
    mesh.contains_local_point(to_vector(p))
}

/// The point of the mesh's surface nearest `p` (with `solid`, `p` itself when inside a closed,
/// oriented mesh), and whether `p` is inside.
pub fn project(mesh: &TriMesh, p: DVec3, solid: bool) -> (DVec3, bool) {
    let q = mesh.project_local_point(to_vector(p), solid);
    (from_vector(q.point), q.is_inside)
}

/// parry's approximate convex decomposition (V-HACD) of a closed mesh: each part's points,
/// the convex hull of the mesh's own pieces in a cluster of voxels (so every part hugs the
/// surface rather than the voxels). At most `max_parts` parts, voxels `resolution` to the
/// longest side.
pub fn convex_decomposition(
    positions: &[DVec3],
    triangles: &[[u32; 3]],
    resolution: u32,
    max_parts: u32,
) -> Vec<Vec<DVec3>> {
    use parry3d_f64::transformation::vhacd::{VHACD, VHACDParameters};
    let v: Vec<Vector> = positions.iter().map(|p| to_vector(*p)).collect();
    let params = VHACDParameters { resolution, max_convex_hulls: max_parts, ..VHACDParameters::default() };
    let d = VHACD::decompose(&params, &v, triangles, true);
    d.compute_exact_convex_hulls(&v, triangles)
        .into_iter()
        .map(|(pts, _)| pts.into_iter().map(from_vector).collect())
        .collect()
}
