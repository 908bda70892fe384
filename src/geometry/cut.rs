//! Opening a closed mesh, or one with handles, into a disc along a seam (`--cut auto`).
//!
//! The seam is a cut graph built as in Gu, Gortler and Hoppe's geometry images: the faces are
//! joined into one spanning tree across the edges, grown from one face by distance between face
//! centres, with crossing a crease made dearer, so that the edges the tree does not cross lie
//! where its growth fronts meet and prefer creases. Those edges, with the boundary, are pruned of
//! dangling branches; what is left — two loops per handle, joined to each other and to the
//! boundary — is the seam (its edges off the boundary). A closed mesh without handles (a blob)
//! has no such loops: it is opened along the shortest path between two vertices about as far
//! apart as any (each end the farthest vertex from the other by Dijkstra), creases again cheaper.
//! Cutting gives a vertex one copy per wedge of faces that the seam separates around it.
//!
//! The cut mesh is one disc whose boundary runs along each seam edge twice; the layouts place the
//! same nodes on both sides of every seam strand (see [`SeamRole`]), so the panelisation can be
//! welded back along the seam into one connected mesh.

use std::cmp::Reverse;
use std::collections::{BinaryHeap, HashSet};

use glam::DVec3;
use serde::{Deserialize, Serialize};

use super::mesh::{Mesh, Topology, NO_FACE};

/// Whether a closed mesh, or one with handles, is cut open into a disc.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CutMode {
    /// Refused with the reason (the default: a seam is a design decision).
    #[default]
    None,
    /// Opened along a seam found from the mesh, and welded back after panelising.
    Auto,
}

impl CutMode {
    /// The mode's name on the command line and in config files.
    pub fn name(self) -> &'static str {
        match self {
            Self::None => "none",
            Self::Auto => "auto",
        }
    }
}

impl std::str::FromStr for CutMode {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "none" => Ok(Self::None),
            "auto" => Ok(Self::Auto),
            _ => Err(format!("unknown cut '{s}' (expected none or auto)")),
        }
    }
}

/// What the cut did, for the report.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CutReport {
    /// Handles of the mesh as given.
    pub genus: usize,
    /// Boundary loops of the mesh as given (0: closed).
    pub boundary_loops: usize,
    /// Edges of the mesh the seam runs along, and their total length (mm).
    pub seam_edges: usize,
    pub seam_length_mm: f64,
    /// Vertices of the mesh on the seam, and the copies the cut made of them.
    pub seam_vertices: usize,
    pub vertex_copies: usize,
    /// The shortest strand of the seam between two of its ends or meeting points (mm): a layout
    /// needs a node inside it, or two inside a strand that closes on itself.
    pub shortest_strand_mm: f64,
    /// The shortest strand that closes on itself (mm; 0 when none does).
    pub shortest_loop_mm: f64,
}

/// Where a vertex of the cut mesh lies on the seam.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SeamRole {
    /// Inside a strand of the seam, as the copy of source vertex `.0` on one of its two sides:
    /// the boundary of the cut mesh passes the vertex twice, and a layout puts a corner at one
    /// copy exactly when it puts one at the other.
    Run(u32),
    /// Where strands of the seam meet or end, or meet the mesh's own boundary: always a corner
    /// of the boundary, so every strand between two of these is resampled alike on its two sides.
    End,
}

/// A mesh cut open into a disc.
#[derive(Debug, Clone)]
pub struct Cut {
    /// The disc: the source's faces over the cut vertices (a vertex off the seam keeps its
    /// index; the copies follow the source's vertices).
    pub mesh: Mesh,
    /// The source vertex of every cut vertex.
    pub origin: Vec<u32>,
    /// Each cut vertex's place on the seam (`None`: off it).
    pub roles: Vec<Option<SeamRole>>,
    pub report: CutReport,
}

/// Crossing (the face tree) or following (the blob's path) an edge whose faces meet at an angle
/// θ (radians) costs its length times `1 + CREASE_WEIGHT · θ` (or divided by it): a 10° crease
/// weighs about 4.5 times a flat edge.
const CREASE_WEIGHT: f64 = 20.0;

/// Cuts `mesh` (connected, manifold, oriented, no vertex pinched; `genus` handles) open into a
/// disc along a seam. `None` when it is a disc (with holes) already.
///
/// # Errors
/// A description when the cut does not give one disc (a mesh that is not the connected manifold
/// it was checked to be).
///
/// # Complexity
/// O(F log F): two Dijkstra searches at most, a pruning pass and a union–find over the corners.
pub fn cut_open(mesh: &Mesh, topo: &Topology, genus: usize) -> Result<Option<Cut>, String> {
    let closed = topo.boundary_loops.is_empty();
    if genus == 0 && !closed {
        return Ok(None);
    }
    let crease: Vec<f64> = (0..topo.edges.len())
        .map(|e| match topo.edge_faces[e] {
            [f, g] if g != NO_FACE => {
                let t = mesh.face_normal(f as usize).angle_between(mesh.face_normal(g as usize));
                if t.is_finite() {
                    t
                } else {
                    0.0
                }
            }
            _ => 0.0,
        })
        .collect();
    let seam = if genus == 0 { blob_seam(mesh, topo, &crease) } else { loop_seam(mesh, topo, &crease) };
    let mut on_seam = vec![false; topo.edges.len()];
    for e in &seam {
        on_seam[*e] = true;
    }
    let cut = cut_along(mesh, topo, &on_seam);
    let ct = cut.0.topology();
    let chi = used_vertices(&cut.0) as i64 - ct.edges.len() as i64 + cut.0.faces.len() as i64;
    if ct.boundary_loops.len() != 1 || chi != 1 {
        return Err(format!(
            "the seam left {} boundary loops and Euler characteristic {chi}, not one disc",
            ct.boundary_loops.len()
        ));
    }
    let (cut_mesh, origin) = cut;
    let seam_degree = {
        let mut d = vec![0u32; mesh.vertex_count()];
        for e in &seam {
            for v in topo.edges[*e] {
                d[v as usize] += 1;
            }
        }
        d
    };
    let roles: Vec<Option<SeamRole>> = origin
        .iter()
        .map(|&o| match seam_degree[o as usize] {
            0 => None,
            2 if !topo.is_boundary_vertex[o as usize] => Some(SeamRole::Run(o)),
            _ => Some(SeamRole::End),
        })
        .collect();
    let seam_vertices = seam_degree.iter().filter(|d| **d > 0).count();
    let seam_edge =
        |a: u32, b: u32| topo.vertex_edges(a as usize).iter().any(|e| on_seam[*e as usize] && topo.other(*e, a) == b);
    let (shortest_strand_mm, shortest_loop_mm) = shortest_strands(&cut_mesh, &ct, &origin, &roles, &seam_edge);
    let report = CutReport {
        genus,
        boundary_loops: topo.boundary_loops.len(),
        seam_edges: seam.len(),
        seam_length_mm: seam
            .iter()
            .map(|e| {
                let [a, b] = topo.edges[*e];
                mesh.positions[a as usize].distance(mesh.positions[b as usize])
            })
            .sum(),
        seam_vertices,
        vertex_copies: cut_mesh.vertex_count() - mesh.vertex_count(),
        shortest_strand_mm,
        shortest_loop_mm,
    };
    Ok(Some(Cut { mesh: cut_mesh, origin, roles, report }))
}

/// The shortest strand of the seam, and the shortest that closes on itself (0 when none does),
/// walked along the boundary of the cut mesh `cut` (topology `topo`) between the vertices whose
/// `roles` are ends; `seam_edge` says whether two source vertices are joined by a seam edge. A
/// seam strand without an end (one closed loop) is a loop of its length.
fn shortest_strands(
    cut: &Mesh,
    topo: &Topology,
    origin: &[u32],
    roles: &[Option<SeamRole>],
    seam_edge: &dyn Fn(u32, u32) -> bool,
) -> (f64, f64) {
    let (mut strand, mut closed) = (f64::INFINITY, f64::INFINITY);
    for ring in &topo.boundary_loops {
        let is_end = |v: u32| roles[v as usize] == Some(SeamRole::End);
        let n = ring.len();
        let length = |k: usize| cut.positions[ring[k % n] as usize].distance(cut.positions[ring[(k + 1) % n] as usize]);
        let Some(first) = ring.iter().position(|v| is_end(*v)) else {
            // the boundary passes a seam loop twice (once on each side)
            if (0..n).all(|k| seam_edge(origin[ring[k] as usize], origin[ring[(k + 1) % n] as usize])) {
                let half = (0..n).map(length).sum::<f64>() / 2.0;
                (strand, closed) = (strand.min(half), closed.min(half));
            }
            continue;
        };
        let (mut start, mut run) = (first, 0.0);
        for k in first..first + n {
            let on_seam = seam_edge(origin[ring[k % n] as usize], origin[ring[(k + 1) % n] as usize]);
            run += length(k);
            let next = ring[(k + 1) % n];
            if !on_seam {
                // the design's own boundary: not a strand
                (start, run) = ((k + 1) % n, 0.0);
            } else if is_end(next) {
                strand = strand.min(run);
                if origin[ring[start] as usize] == origin[next as usize] {
                    closed = closed.min(run);
                }
                (start, run) = ((k + 1) % n, 0.0);
            }
        }
    }
    let finite = |x: f64| if x.is_finite() { x } else { 0.0 };
    (finite(strand), finite(closed))
}

/// The number of vertices the faces use.
fn used_vertices(mesh: &Mesh) -> usize {
    let mut used = vec![false; mesh.vertex_count()];
    mesh.faces.iter().flatten().for_each(|v| used[*v as usize] = true);
    used.iter().filter(|u| **u).count()
}

/// A total order on non-negative costs, for the heaps.
fn key(x: f64) -> u64 {
    x.max(0.0).to_bits()
}

/// The seam of a mesh with handles: the edges a face tree grown from one face does not cross,
/// with the boundary, pruned of dangling branches, and those of them off the boundary.
fn loop_seam(mesh: &Mesh, topo: &Topology, crease: &[f64]) -> Vec<usize> {
    let nf = mesh.faces.len();
    let centre: Vec<DVec3> = (0..nf).map(|f| mesh.triangle(f).iter().sum::<DVec3>() / 3.0).collect();
    // the tree grows from a face on the boundary (so its fronts meet away from it), else face 0
    let root = (0..topo.edges.len()).find(|&e| topo.is_boundary_edge(e)).map_or(0, |e| topo.edge_faces[e][0] as usize);
    let mut distance = vec![f64::INFINITY; nf];
    let mut parent_edge = vec![usize::MAX; nf];
    let mut done = vec![false; nf];
    let mut heap = BinaryHeap::new();
    distance[root] = 0.0;
    heap.push(Reverse((0u64, root)));
    while let Some(Reverse((_, f))) = heap.pop() {
        if std::mem::replace(&mut done[f], true) {
            continue;
        }
        for &e in &topo.face_edges[f] {
            let e = e as usize;
            let [a, b] = topo.edge_faces[e];
            if b == NO_FACE {
                continue;
            }
            let g = if a as usize == f { b as usize } else { a as usize };
            let d = distance[f] + centre[f].distance(centre[g]) * (1.0 + CREASE_WEIGHT * crease[e]);
            if !done[g] && d < distance[g] {
                distance[g] = d;
                parent_edge[g] = e;
                heap.push(Reverse((key(d), g)));
            }
        }
    }
    let mut kept = vec![true; topo.edges.len()];
    for f in 0..nf {
        if parent_edge[f] != usize::MAX {
            kept[parent_edge[f]] = false;
        }
    }
    // prune: a vertex with one kept edge drops it, until none is left dangling
    let mut degree: Vec<u32> = (0..mesh.vertex_count())
        .map(|v| topo.vertex_edges(v).iter().filter(|e| kept[**e as usize]).count() as u32)
        .collect();
    let mut stack: Vec<usize> = (0..mesh.vertex_count()).filter(|v| degree[*v] == 1).collect();
    while let Some(v) = stack.pop() {
        if degree[v] != 1 {
            continue;
        }
        let Some(&e) = topo.vertex_edges(v).iter().find(|e| kept[**e as usize]) else { continue };
        kept[e as usize] = false;
        degree[v] = 0;
        let w = topo.other(e, v as u32) as usize;
        degree[w] -= 1;
        if degree[w] == 1 {
            stack.push(w);
        }
    }
    (0..topo.edges.len()).filter(|&e| kept[e] && !topo.is_boundary_edge(e)).collect()
}

/// The seam of a closed mesh without handles: the shortest path between two vertices about as
/// far apart as any.
fn blob_seam(mesh: &Mesh, topo: &Topology, crease: &[f64]) -> Vec<usize> {
    let weight: Vec<f64> = (0..topo.edges.len())
        .map(|e| {
            let [a, b] = topo.edges[e];
            mesh.positions[a as usize].distance(mesh.positions[b as usize]) / (1.0 + CREASE_WEIGHT * crease[e])
        })
        .collect();
    let start = mesh.faces[0][0] as usize;
    let (_, _, far) = shortest_paths(topo, mesh.vertex_count(), &weight, start);
    let (_, via, other) = shortest_paths(topo, mesh.vertex_count(), &weight, far);
    let mut path = Vec::new();
    let mut v = other;
    while v != far {
        let e = via[v];
        path.push(e);
        v = topo.other(e as u32, v as u32) as usize;
    }
    path
}

/// Dijkstra from `source` over the edges weighted by `weight`: the distances, the edge each
/// vertex is reached by, and the farthest vertex reached.
fn shortest_paths(topo: &Topology, n: usize, weight: &[f64], source: usize) -> (Vec<f64>, Vec<usize>, usize) {
    let mut distance = vec![f64::INFINITY; n];
    let mut via = vec![usize::MAX; n];
    let mut done = vec![false; n];
    let mut heap = BinaryHeap::new();
    distance[source] = 0.0;
    heap.push(Reverse((0u64, source)));
    let mut farthest = source;
    while let Some(Reverse((_, v))) = heap.pop() {
        if std::mem::replace(&mut done[v], true) {
            continue;
        }
        if distance[v] > distance[farthest] {
            farthest = v;
        }
        for &e in topo.vertex_edges(v) {
            let w = topo.other(e, v as u32) as usize;
            let d = distance[v] + weight[e as usize];
            if !done[w] && d < distance[w] {
                distance[w] = d;
                via[w] = e as usize;
                heap.push(Reverse((key(d), w)));
            }
        }
    }
    (distance, via, farthest)
}

/// `mesh` with every vertex split into one copy per wedge of faces between seam edges (the corners
/// of faces that share an edge off the seam are one vertex), and the source vertex of each.
fn cut_along(mesh: &Mesh, topo: &Topology, on_seam: &[bool]) -> (Mesh, Vec<u32>) {
    let corners = 3 * mesh.faces.len();
    let mut parent: Vec<u32> = (0..corners as u32).collect();
    fn find(parent: &mut [u32], mut x: u32) -> u32 {
        while parent[x as usize] != x {
            parent[x as usize] = parent[parent[x as usize] as usize];
            x = parent[x as usize];
        }
        x
    }
    let corner_of = |f: u32, v: u32| -> u32 {
        let k = mesh.faces[f as usize].iter().position(|x| *x == v).expect("an edge's vertex is in its faces");
        3 * f + k as u32
    };
    for e in 0..topo.edges.len() {
        let [f, g] = topo.edge_faces[e];
        if g == NO_FACE || on_seam[e] {
            continue;
        }
        for v in topo.edges[e] {
            let (a, b) = (find(&mut parent, corner_of(f, v)), find(&mut parent, corner_of(g, v)));
            if a != b {
                parent[a.max(b) as usize] = a.min(b);
            }
        }
    }
    // the first wedge of a vertex keeps its index, the others are appended in corner order
    let n = mesh.vertex_count();
    let mut first_root = vec![u32::MAX; n];
    let mut index_of_root = vec![u32::MAX; corners];
    let mut origin: Vec<u32> = (0..n as u32).collect();
    let mut positions = mesh.positions.clone();
    let mut faces = mesh.faces.clone();
    for c in 0..corners {
        let (f, k) = (c / 3, c % 3);
        let v = mesh.faces[f][k];
        let r = find(&mut parent, c as u32) as usize;
        if index_of_root[r] == u32::MAX {
            index_of_root[r] = if first_root[v as usize] == u32::MAX {
                first_root[v as usize] = r as u32;
                v
            } else {
                positions.push(mesh.positions[v as usize]);
                origin.push(v);
                (positions.len() - 1) as u32
            };
        }
        faces[f][k] = index_of_root[r];
    }
    (Mesh { positions, uvs: None, faces }, origin)
}

/// The seam edges of `cut` as source vertex pairs (for tests and checks).
pub fn seam_pairs(cut: &Cut) -> HashSet<[u32; 2]> {
    let t = cut.mesh.topology();
    t.edges
        .iter()
        .enumerate()
        .filter(|(e, _)| t.is_boundary_edge(*e))
        .map(|(_, [a, b])| {
            let (x, y) = (cut.origin[*a as usize], cut.origin[*b as usize]);
            [x.min(y), x.max(y)]
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::TAU;

    /// A torus of `m` × `n` quads split into triangles, radii 10 m and 4 m.
    fn torus(m: usize, n: usize) -> Mesh {
        let mut positions = Vec::new();
        for i in 0..m {
            for j in 0..n {
                let (a, b) = (TAU * i as f64 / m as f64, TAU * j as f64 / n as f64);
                let r = 10_000.0 + 4_000.0 * b.cos();
                positions.push(DVec3::new(r * a.cos(), r * a.sin(), 4_000.0 * b.sin()));
            }
        }
        let id = |i: usize, j: usize| ((i % m) * n + j % n) as u32;
        let mut faces = Vec::new();
        for i in 0..m {
            for j in 0..n {
                faces.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
                faces.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
            }
        }
        Mesh { positions, uvs: None, faces }
    }

    /// An octahedron subdivided `k` times and pushed onto a sphere of 5 m.
    fn blob(k: usize) -> Mesh {
        let mut positions = vec![DVec3::X, -DVec3::X, DVec3::Y, -DVec3::Y, DVec3::Z, -DVec3::Z];
        let mut faces: Vec<[u32; 3]> =
            vec![[0, 2, 4], [2, 1, 4], [1, 3, 4], [3, 0, 4], [2, 0, 5], [1, 2, 5], [3, 1, 5], [0, 3, 5]];
        for _ in 0..k {
            let mut mid = std::collections::HashMap::new();
            let mut next = Vec::new();
            for f in &faces {
                let m: Vec<u32> = (0..3)
                    .map(|i| {
                        let (a, b) = (f[i].min(f[(i + 1) % 3]), f[i].max(f[(i + 1) % 3]));
                        *mid.entry((a, b)).or_insert_with(|| {
                            positions.push(((positions[a as usize] + positions[b as usize]) * 0.5).normalize());
                            (positions.len() - 1) as u32
                        })
                    })
                    .collect();
                next.extend([[f[0], m[0], m[2]], [m[0], f[1], m[1]], [m[2], m[1], f[2]], [m[0], m[1], m[2]]]);
            }
            faces = next;
        }
        for p in &mut positions {
            *p *= 5_000.0;
        }
        Mesh { positions, uvs: None, faces }
    }

    fn check_disc(source: &Mesh, cut: &Cut) {
        let t = cut.mesh.topology();
        assert_eq!(t.boundary_loops.len(), 1);
        let chi = cut.mesh.vertex_count() as i64 - t.edges.len() as i64 + cut.mesh.faces.len() as i64;
        assert_eq!(chi, 1);
        assert_eq!(cut.mesh.faces.len(), source.faces.len());
        // every face keeps its source vertices, and every copy its source's position
        for (f, g) in cut.mesh.faces.iter().zip(&source.faces) {
            assert_eq!(f.map(|v| cut.origin[v as usize]), *g);
        }
        for (v, o) in cut.origin.iter().enumerate() {
            assert_eq!(cut.mesh.positions[v], source.positions[*o as usize]);
        }
        // the boundary runs along every seam edge twice and the roles agree with it
        let boundary: Vec<u32> = t.boundary_loops[0].clone();
        assert_eq!(boundary.len(), 2 * cut.report.seam_edges, "no source boundary here: the seam twice");
        for v in boundary {
            assert!(cut.roles[v as usize].is_some(), "boundary vertex {v} has no seam role");
        }
    }

    #[test]
    fn a_torus_opens_along_two_loops_into_one_disc() {
        let mesh = torus(24, 12);
        let topo = mesh.topology();
        let cut = cut_open(&mesh, &topo, 1).unwrap().expect("a torus must be cut");
        check_disc(&mesh, &cut);
        assert_eq!(cut.report.genus, 1);
        // two loops through one vertex at least: one around the tube (12 edges) and one around
        // the hole (24) are the shortest there are
        assert!(cut.report.seam_edges >= 12 + 24, "{:?}", cut.report);
        assert!(cut.roles.contains(&Some(SeamRole::End)), "the loops' meeting point is a corner");
        // the shortest strand is a loop round the tube or a part of one (its 12 chords of a 4 m
        // circle, 25.1 m), never the whole seam
        let tube = 12.0 * 2.0 * 4_000.0 * (std::f64::consts::PI / 12.0).sin();
        let r = cut.report;
        assert!(r.shortest_strand_mm > 0.0 && r.shortest_strand_mm <= tube + 1e-6, "{r:?}");
        assert!(r.shortest_loop_mm == 0.0 || r.shortest_loop_mm >= r.shortest_strand_mm, "{r:?}");
    }

    #[test]
    fn a_blob_opens_along_one_path_between_far_vertices() {
        let mesh = blob(3);
        let topo = mesh.topology();
        let cut = cut_open(&mesh, &topo, 0).unwrap().expect("a closed mesh must be cut");
        check_disc(&mesh, &cut);
        // a path between two vertices about as far apart as any: about half a great circle
        let half = std::f64::consts::PI * 5_000.0;
        assert!(cut.report.seam_length_mm > 0.9 * half && cut.report.seam_length_mm < 1.4 * half, "{:?}", cut.report);
        // the path's two ends are the only corners, each once
        assert_eq!(cut.roles.iter().filter(|r| **r == Some(SeamRole::End)).count(), 2);
        assert_eq!(cut.report.vertex_copies, cut.report.seam_edges - 1);
        // one strand, the whole path, on each side; it does not close
        assert!((cut.report.shortest_strand_mm - cut.report.seam_length_mm).abs() < 1e-6, "{:?}", cut.report);
        assert_eq!(cut.report.shortest_loop_mm, 0.0);
    }

    #[test]
    fn a_torus_with_a_window_opens_into_one_disc_through_its_boundary() {
        let mut mesh = torus(24, 12);
        // a window of 3 x 3 quads
        let window = |v: u32| (v / 12) < 4 && (v % 12) < 4;
        mesh.faces.retain(|f| !f.iter().all(|v| window(*v)));
        let topo = mesh.topology();
        assert_eq!(topo.boundary_loops.len(), 1);
        let cut = cut_open(&mesh, &topo, 1).unwrap().expect("a handle must be cut");
        let t = cut.mesh.topology();
        assert_eq!(t.boundary_loops.len(), 1);
        let chi = used_vertices(&cut.mesh) as i64 - t.edges.len() as i64 + cut.mesh.faces.len() as i64;
        assert_eq!(chi, 1);
        // the boundary: the window's rim once and the seam twice
        let rim = topo.boundary_loops[0].len();
        assert_eq!(t.boundary_loops[0].len(), rim + 2 * cut.report.seam_edges);
        // where the seam meets the rim is a corner
        let rim_vertices: HashSet<u32> = topo.boundary_loops[0].iter().copied().collect();
        assert!(cut.roles.iter().zip(&cut.origin).any(|(r, o)| *r == Some(SeamRole::End) && rim_vertices.contains(o)));
        // an annulus (no handle, two loops) is left as it is
        let mut band = torus(24, 12);
        band.faces.retain(|f| f.iter().all(|v| v % 12 < 6));
        let bt = band.topology();
        assert_eq!(bt.boundary_loops.len(), 2);
        assert!(cut_open(&band, &bt, 0).unwrap().is_none());
    }
}
