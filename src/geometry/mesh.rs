//! The triangle mesh every stage shares, and its derived topology.
//!
//! [`Mesh`] is the source of truth: positions (mm), optional (u, v) per vertex on the reference
//! surface, and counter-clockwise triangles. [`Topology`] is derived from the faces on demand —
//! the edge table, edge ↔ face adjacency, vertex → edge lists and boundary loops — and rebuilt
//! rather than edited. [`Mesh::validate`] lists every defect found, not just the first.

use glam::{DVec2, DVec3};

/// Marker for "no face" in [`Topology::edge_faces`].
pub const NO_FACE: u32 = u32::MAX;

/// A triangle mesh in mm, optionally with parameters on a reference surface.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Mesh {
    /// Vertex positions (mm).
    pub positions: Vec<DVec3>,
    /// (u, v) of each vertex on the reference surface, when known; same length as `positions`.
    pub uvs: Option<Vec<DVec2>>,
    /// Triangles as vertex indices, counter-clockwise seen from the surface normal side.
    pub faces: Vec<[u32; 3]>,
}

/// One problem found by [`Mesh::validate`].
#[derive(Debug, Clone, PartialEq)]
pub enum MeshDefect {
    FaceIndexOutOfRange { face: usize, vertex: u32, vertex_count: usize },
    RepeatedVertexInFace { face: usize },
    ZeroAreaFace { face: usize },
    NonFinitePosition { vertex: usize },
    NonManifoldEdge { a: u32, b: u32, faces: usize },
    InconsistentOrientation { a: u32, b: u32 },
    UvCountMismatch { uvs: usize, vertices: usize },
    UnusedVertex { vertex: usize },
}

impl std::fmt::Display for MeshDefect {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::FaceIndexOutOfRange { face, vertex, vertex_count } => {
                write!(f, "face {face} refers to vertex {vertex} but only {vertex_count} exist")
            }
            Self::RepeatedVertexInFace { face } => write!(f, "face {face} uses a vertex twice"),
            Self::ZeroAreaFace { face } => write!(f, "face {face} has zero area"),
            Self::NonFinitePosition { vertex } => write!(f, "vertex {vertex} has a non-finite coordinate"),
            Self::NonManifoldEdge { a, b, faces } => write!(f, "edge {a}-{b} is shared by {faces} faces"),
            Self::InconsistentOrientation { a, b } => {
                write!(f, "faces on both sides of edge {a}-{b} run it the same way (inconsistent orientation)")
            }
            Self::UvCountMismatch { uvs, vertices } => write!(f, "{uvs} uv pairs for {vertices} vertices"),
            Self::UnusedVertex { vertex } => write!(f, "vertex {vertex} is used by no face"),
        }
    }
}

impl Mesh {
    /// The corners of the bounding box of the vertices (both zero for an empty mesh).
    pub fn bounds(&self) -> (DVec3, DVec3) {
        bounds_of(&self.positions)
    }

    /// The mesh without the vertices no face uses (the others renumbered in order, with their
    /// (u, v)), and the old index of each vertex kept. Indices out of range stay out of range,
    /// for [`Mesh::validate`] to report.
    ///
    /// # Complexity
    /// O(V + F).
    pub fn without_unused_vertices(self) -> (Mesh, Vec<usize>) {
        let n = self.vertex_count();
        let mut used = vec![false; n];
        self.faces.iter().flatten().filter(|v| (**v as usize) < n).for_each(|v| used[*v as usize] = true);
        let kept: Vec<usize> = (0..n).filter(|k| used[*k]).collect();
        let mut order = vec![u32::MAX; n];
        for (new, old) in kept.iter().enumerate() {
            order[*old] = new as u32;
        }
        let faces = self.faces.iter().map(|f| f.map(|v| order.get(v as usize).copied().unwrap_or(v))).collect();
        let positions = kept.iter().map(|k| self.positions[*k]).collect();
        // (u, v) of another count than the vertices (a defect `validate` reports) are not kept
        let uvs = self.uvs.filter(|uvs| uvs.len() == n).map(|uvs| kept.iter().map(|k| uvs[*k]).collect());
        (Mesh { positions, uvs, faces }, kept)
    }

    /// Number of vertices.
    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }

    /// Corner positions of face `f`.
    pub fn triangle(&self, f: usize) -> [DVec3; 3] {
        self.faces[f].map(|v| self.positions[v as usize])
    }

    /// Unnormalised normal (twice the area vector) of face `f`.
    pub fn face_area_vector(&self, f: usize) -> DVec3 {
        let [a, b, c] = self.triangle(f);
        (b - a).cross(c - a)
    }

    /// Unit normal of face `f` (zero for a degenerate face).
    pub fn face_normal(&self, f: usize) -> DVec3 {
        self.face_area_vector(f).normalize_or_zero()
    }

    /// Builds the derived topology.
    ///
    /// # Complexity
    /// O(F log F) (one sort of the half-edges).
    pub fn topology(&self) -> Topology {
        Topology::build(self)
    }

    /// Every defect of the mesh: bad indices, degenerate faces, non-finite coordinates,
    /// non-manifold edges, inconsistent orientation, unused vertices, uv count mismatch.
    pub fn validate(&self) -> Vec<MeshDefect> {
        let mut defects = Vec::new();
        let n = self.positions.len();
        for (v, p) in self.positions.iter().enumerate() {
            if !p.is_finite() {
                defects.push(MeshDefect::NonFinitePosition { vertex: v });
            }
        }
        if let Some(uvs) = &self.uvs {
            if uvs.len() != n {
                defects.push(MeshDefect::UvCountMismatch { uvs: uvs.len(), vertices: n });
            }
        }
        let mut used = vec![false; n];
        let mut faces_ok = true;
        for (f, face) in self.faces.iter().enumerate() {
            let mut in_range = true;
            for &v in face {
                if v as usize >= n {
                    defects.push(MeshDefect::FaceIndexOutOfRange { face: f, vertex: v, vertex_count: n });
                    in_range = false;
                } else {
                    used[v as usize] = true;
                }
            }
            if !in_range {
                faces_ok = false;
                continue;
            }
            if face[0] == face[1] || face[1] == face[2] || face[0] == face[2] {
                defects.push(MeshDefect::RepeatedVertexInFace { face: f });
            } else if self.face_area_vector(f).length_squared() == 0.0 {
                defects.push(MeshDefect::ZeroAreaFace { face: f });
            }
        }
        for (v, u) in used.iter().enumerate() {
            if !u {
                defects.push(MeshDefect::UnusedVertex { vertex: v });
            }
        }
        if faces_ok {
            let half = sorted_half_edges(&self.faces);
            let mut i = 0;
            while i < half.len() {
                let mut j = i + 1;
                while j < half.len() && half[j].key == half[i].key {
                    j += 1;
                }
                let (a, b) = unpack(half[i].key);
                if j - i > 2 {
                    defects.push(MeshDefect::NonManifoldEdge { a, b, faces: j - i });
                } else if j - i == 2 && half[i].forward == half[i + 1].forward {
                    defects.push(MeshDefect::InconsistentOrientation { a, b });
                }
                i = j;
            }
        }
        defects
    }
}

#[derive(Clone, Copy)]
struct HalfEdge {
    key: u64,
    face: u32,
    forward: bool,
}

fn pack(a: u32, b: u32) -> u64 {
    ((a as u64) << 32) | b as u64
}

fn unpack(k: u64) -> (u32, u32) {
    ((k >> 32) as u32, k as u32)
}

fn sorted_half_edges(faces: &[[u32; 3]]) -> Vec<HalfEdge> {
    let mut half = Vec::with_capacity(faces.len() * 3);
    for (f, face) in faces.iter().enumerate() {
        for k in 0..3 {
            let (a, b) = (face[k], face[(k + 1) % 3]);
            let (lo, hi) = if a < b { (a, b) } else { (b, a) };
            half.push(HalfEdge { key: pack(lo, hi), face: f as u32, forward: a < b });
        }
    }
    half.sort_unstable_by_key(|h| (h.key, h.face));
    half
}

/// Edge table and adjacency derived from a mesh's faces.
#[derive(Debug, Clone, PartialEq)]
pub struct Topology {
    /// Undirected edges `[a, b]` with `a < b`, sorted.
    pub edges: Vec<[u32; 2]>,
    /// The (up to) two faces on each edge; [`NO_FACE`] marks a boundary side.
    pub edge_faces: Vec<[u32; 2]>,
    /// The three edges of each face; `face_edges[f][k]` joins corners k and k+1.
    pub face_edges: Vec<[u32; 3]>,
    vertex_edge_offsets: Vec<u32>,
    vertex_edge_items: Vec<u32>,
    /// Boundary loops as vertex cycles, each in the direction its faces run it.
    pub boundary_loops: Vec<Vec<u32>>,
    /// Whether each vertex lies on a boundary.
    pub is_boundary_vertex: Vec<bool>,
}

impl Topology {
    /// Builds the topology of `mesh`. Faces must reference existing vertices (see
    /// [`Mesh::validate`]); an edge shared by more than two faces keeps its first two.
    pub fn build(mesh: &Mesh) -> Self {
        let n = mesh.positions.len();
        let half = sorted_half_edges(&mesh.faces);
        let mut edges = Vec::with_capacity(half.len() / 2 + 1);
        let mut edge_faces = Vec::with_capacity(half.len() / 2 + 1);
        let mut face_edges = vec![[u32::MAX; 3]; mesh.faces.len()];
        let mut i = 0;
        while i < half.len() {
            let key = half[i].key;
            let e = edges.len() as u32;
            let (a, b) = unpack(key);
            edges.push([a, b]);
            let mut adj = [NO_FACE; 2];
            let mut slot = 0;
            while i < half.len() && half[i].key == key {
                let f = half[i].face;
                if slot < 2 {
                    adj[slot] = f;
                    slot += 1;
                }
                let face = mesh.faces[f as usize];
                for k in 0..3 {
                    let (x, y) = (face[k], face[(k + 1) % 3]);
                    if (x.min(y), x.max(y)) == (a, b) {
                        face_edges[f as usize][k] = e;
                    }
                }
                i += 1;
            }
            edge_faces.push(adj);
        }
        // vertex -> edges (CSR, edges in ascending id order)
        let mut counts = vec![0u32; n + 1];
        for [a, b] in &edges {
            counts[*a as usize + 1] += 1;
            counts[*b as usize + 1] += 1;
        }
        for v in 0..n {
            counts[v + 1] += counts[v];
        }
        let mut fill = counts.clone();
        let mut items = vec![0u32; counts[n] as usize];
        for (e, [a, b]) in edges.iter().enumerate() {
            for v in [*a, *b] {
                items[fill[v as usize] as usize] = e as u32;
                fill[v as usize] += 1;
            }
        }
        // boundary loops, following each boundary edge in its face's direction
        let mut is_boundary_vertex = vec![false; n];
        let mut outgoing_offsets = vec![0u32; n + 1];
        let mut directed = Vec::new();
        for (e, adj) in edge_faces.iter().enumerate() {
            if adj[1] == NO_FACE && adj[0] != NO_FACE {
                let [a, b] = edges[e];
                let face = mesh.faces[adj[0] as usize];
                let k = (0..3).find(|&k| face[k] == a).expect("edge vertex is in its face");
                let (from, to) = if face[(k + 1) % 3] == b { (a, b) } else { (b, a) };
                directed.push((from, to));
                is_boundary_vertex[a as usize] = true;
                is_boundary_vertex[b as usize] = true;
            }
        }
        directed.sort_unstable();
        for (from, _) in &directed {
            outgoing_offsets[*from as usize + 1] += 1;
        }
        for v in 0..n {
            outgoing_offsets[v + 1] += outgoing_offsets[v];
        }
        let mut used = vec![false; directed.len()];
        let mut boundary_loops = Vec::new();
        for start in 0..directed.len() {
            if used[start] {
                continue;
            }
            let mut cycle = Vec::new();
            let mut cur = start;
            loop {
                used[cur] = true;
                let (from, to) = directed[cur];
                cycle.push(from);
                let (lo, hi) = (outgoing_offsets[to as usize] as usize, outgoing_offsets[to as usize + 1] as usize);
                match (lo..hi).find(|&k| !used[k]) {
                    Some(k) => cur = k,
                    None => break,
                }
            }
            boundary_loops.push(cycle);
        }
        Self {
            edges,
            edge_faces,
            face_edges,
            vertex_edge_offsets: counts,
            vertex_edge_items: items,
            boundary_loops,
            is_boundary_vertex,
        }
    }

    /// Edge ids incident to vertex `v`, ascending.
    pub fn vertex_edges(&self, v: usize) -> &[u32] {
        let (a, b) = (self.vertex_edge_offsets[v] as usize, self.vertex_edge_offsets[v + 1] as usize);
        &self.vertex_edge_items[a..b]
    }

    /// The vertex at the other end of edge `e` from `v`.
    pub fn other(&self, e: u32, v: u32) -> u32 {
        let [a, b] = self.edges[e as usize];
        if a == v {
            b
        } else {
            a
        }
    }

    /// True when edge `e` has a face on one side only.
    pub fn is_boundary_edge(&self, e: usize) -> bool {
        self.edge_faces[e][1] == NO_FACE
    }

    /// Ids of the interior edges (two faces).
    pub fn interior_edges(&self) -> impl Iterator<Item = usize> + '_ {
        (0..self.edges.len()).filter(|&e| !self.is_boundary_edge(e))
    }

    /// Edge lengths of `mesh` (mm), in edge order.
    pub fn edge_lengths(&self, mesh: &Mesh) -> Vec<f64> {
        self.edges.iter().map(|[a, b]| mesh.positions[*a as usize].distance(mesh.positions[*b as usize])).collect()
    }
}

/// The corners of the bounding box of `points` (both zero for none).
pub fn bounds_of(points: &[DVec3]) -> (DVec3, DVec3) {
    let Some(first) = points.first() else { return (DVec3::ZERO, DVec3::ZERO) };
    points.iter().fold((*first, *first), |(lo, hi), p| (lo.min(*p), hi.max(*p)))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square() -> Mesh {
        Mesh {
            positions: vec![DVec3::ZERO, DVec3::X, DVec3::new(1.0, 1.0, 0.0), DVec3::Y],
            uvs: None,
            faces: vec![[0, 1, 2], [0, 2, 3]],
        }
    }

    #[test]
    fn square_topology() {
        let m = square();
        assert!(m.validate().is_empty());
        let t = m.topology();
        assert_eq!(t.edges.len(), 5);
        assert_eq!(t.interior_edges().count(), 1);
        assert_eq!(t.boundary_loops.len(), 1);
        assert_eq!(t.boundary_loops[0].len(), 4);
        assert_eq!(t.vertex_edges(0).len(), 3);
        for (f, fe) in t.face_edges.iter().enumerate() {
            for (k, e) in fe.iter().enumerate() {
                let [a, b] = t.edges[*e as usize];
                let face = m.faces[f];
                let (x, y) = (face[k], face[(k + 1) % 3]);
                assert_eq!((x.min(y), x.max(y)), (a, b));
            }
        }
    }

    #[test]
    fn validate_lists_every_defect() {
        let mut m = square();
        m.positions.push(DVec3::new(f64::NAN, 0.0, 0.0));
        m.faces.push([0, 0, 1]);
        m.faces.push([0, 1, 9]);
        m.faces.push([0, 1, 2]); // edge 0-1 now on three faces, and 0-1-2 twice in the same direction
        m.uvs = Some(vec![DVec2::ZERO]);
        let d = m.validate();
        assert!(d.contains(&MeshDefect::NonFinitePosition { vertex: 4 }));
        assert!(d.contains(&MeshDefect::FaceIndexOutOfRange { face: 3, vertex: 9, vertex_count: 5 }));
        assert!(d.contains(&MeshDefect::UvCountMismatch { uvs: 1, vertices: 5 }));
        assert!(d.contains(&MeshDefect::UnusedVertex { vertex: 4 }));
        assert!(d.contains(&MeshDefect::RepeatedVertexInFace { face: 2 }));
        let mut m2 = square();
        m2.faces.push([0, 1, 2]);
        let d2 = m2.validate();
        assert!(d2.contains(&MeshDefect::InconsistentOrientation { a: 0, b: 1 }));
        assert!(d2.contains(&MeshDefect::NonManifoldEdge { a: 0, b: 2, faces: 3 }));
    }
}
