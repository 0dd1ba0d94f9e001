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
