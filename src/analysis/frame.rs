//! A linear 3D frame model of the panel grid: members = edges, nodes = vertices, Euler–Bernoulli
//! beams with 6 degrees of freedom per node (the 12 × 12 element stiffness), rigid joints, pinned
//! (or fixed) supports, and self-weight of members and glass lumped to the nodes. Assembled
//! sparsely and solved with one sparse Cholesky factorisation (faer); nothing dense above the
//! element level. Units: mm, N, MPa (N/mm²).
//!
//! Member local axes: x from node i to node j, z along the design surface's normal (the mean of
//! the adjacent panels' normals) made orthogonal to x, y = z × x. A rectangular hollow section
//! has its depth `h` along local z.

use faer::prelude::Solve;
use faer::sparse::{SparseColMat, Triplet};
use faer::{Mat, Side};
use glam::{DMat3, DVec3};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::geometry::{Mesh, Topology, NO_FACE};

/// Standard gravity, m/s².
pub const GRAVITY: f64 = 9.806_65;

/// A rectangular hollow section and its material.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Section {
    /// Width along local y, mm (default 60).
    pub width_mm: f64,
    /// Depth along local z (the surface normal), mm (default 100).
    pub depth_mm: f64,
    /// Wall thickness, mm (default 5).
    pub wall_mm: f64,
    /// Young's modulus, MPa (default 210,000: steel).
    pub e_mpa: f64,
    /// Shear modulus, MPa (default 81,000).
    pub g_mpa: f64,
    /// Density, kg/m³ (default 7,850).
    pub density_kg_m3: f64,
}

impl Default for Section {
    fn default() -> Self {
        Self {
            width_mm: 60.0,
            depth_mm: 100.0,
            wall_mm: 5.0,
            e_mpa: 210_000.0,
            g_mpa: 81_000.0,
            density_kg_m3: 7_850.0,
        }
    }
}

/// Area, second moments, torsion constant and section moduli of a [`Section`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SectionProperties {
    pub area_mm2: f64,
    /// About local y (bending in the x–z plane), mm⁴.
    pub iy_mm4: f64,
    /// About local z (bending in the x–y plane), mm⁴.
    pub iz_mm4: f64,
    /// Torsion constant (Bredt, thin-walled closed section), mm⁴.
    pub j_mm4: f64,
    pub sy_mm3: f64,
    pub sz_mm3: f64,
}

impl Section {
    /// Properties of the section.
    pub fn properties(&self) -> SectionProperties {
        let (b, h, t) = (self.width_mm, self.depth_mm, self.wall_mm);
        let (bi, hi) = (b - 2.0 * t, h - 2.0 * t);
        let iy = (b * h.powi(3) - bi * hi.powi(3)) / 12.0;
        let iz = (h * b.powi(3) - hi * bi.powi(3)) / 12.0;
        let (bm, hm) = (b - t, h - t);
        SectionProperties {
            area_mm2: b * h - bi * hi,
            iy_mm4: iy,
            iz_mm4: iz,
            j_mm4: 2.0 * t * bm * bm * hm * hm / (bm + hm),
            sy_mm3: iy / (h / 2.0),
            sz_mm3: iz / (b / 2.0),
        }
    }
}

/// Which degrees of freedom a support holds (ux, uy, uz, rx, ry, rz).
pub type Restraint = [bool; 6];

/// Pinned: translations held, rotations free.
pub const PINNED: Restraint = [true, true, true, false, false, false];
/// Fixed: every degree of freedom held.
pub const FIXED: Restraint = [true; 6];

/// How the boundary is supported.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SupportMode {
    #[default]
    Pinned,
    Fixed,
}

impl std::str::FromStr for SupportMode {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "pinned" => Ok(Self::Pinned),
            "fixed" => Ok(Self::Fixed),
            _ => Err(format!("unknown support '{s}' (expected pinned or fixed)")),
        }
    }
}

/// Options of [`frame_from_mesh`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FrameOptions {
    pub section: Section,
    /// Glass thickness, mm (default 10).
    pub glass_thickness_mm: f64,
    /// Glass density, kg/m³ (default 2,500).
    pub glass_density_kg_m3: f64,
    /// How the supported nodes are held (default pinned).
    pub supports: SupportMode,
    /// The supported nodes; empty (default) supports every boundary node.
    pub support_nodes: Vec<u32>,
}

impl Default for FrameOptions {
    fn default() -> Self {
        Self {
            section: Section::default(),
            glass_thickness_mm: 10.0,
            glass_density_kg_m3: 2_500.0,
            supports: SupportMode::Pinned,
            support_nodes: Vec::new(),
        }
    }
}

/// A frame model: nodes, members with their local z hint, supports and nodal loads.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameModel {
    pub nodes: Vec<DVec3>,
    pub members: Vec<[u32; 2]>,
    /// A direction for each member's local z axis (made orthogonal to the member).
    pub member_up: Vec<DVec3>,
    pub section: Section,
    /// Supported nodes and what each holds.
    pub supports: Vec<(u32, Restraint)>,
    /// Nodal loads (Fx, Fy, Fz, Mx, My, Mz), N and N·mm.
    pub loads: Vec<[f64; 6]>,
}

/// Why a frame could not be solved.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum FrameError {
    #[error("support node {node} does not exist (the mesh has {count} nodes)")]
    NoSuchNode { node: u32, count: usize },
    #[error("the frame has no supports: it would fly away")]
    NoSupports,
    #[error("the frame is a mechanism (the stiffness matrix is singular): add supports or fix rotations")]
    Mechanism,
    #[error("member {member} has zero length")]
    ZeroLength { member: usize },
    #[error("section: {0}")]
    BadSection(String),
    #[error("sparse solver: {0}")]
    Solver(String),
}

/// Forces of one member (local axes), N and N·mm, and its extreme-fibre stresses, MPa.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MemberForces {
    /// Axial force, tension positive.
    pub axial_n: f64,
    pub torsion_nmm: f64,
    /// Bending moments about local y and z at node i and node j.
    pub my_nmm: [f64; 2],
    pub mz_nmm: [f64; 2],
    /// Largest and smallest combined fibre stress over both ends.
    pub max_stress_mpa: f64,
    pub min_stress_mpa: f64,
    /// The member's end forces in local axes (12 values, as the element stiffness gives them).
    pub end_forces_local: [f64; 12],
}

/// The solved frame.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameResult {
    /// Displacements and rotations of every node (ux, uy, uz, rx, ry, rz), mm and rad.
    pub displacements: Vec<[f64; 6]>,
    pub members: Vec<MemberForces>,
    /// Reactions at the supported nodes (forces and moments, global axes).
    pub reactions: Vec<(u32, [f64; 6])>,
}

/// Summary of a structural run, as in report.json.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StructureReport {
    pub members: usize,
    pub supports: usize,
    pub max_stress_mpa: f64,
    pub min_stress_mpa: f64,
    pub max_displacement_mm: f64,
    pub total_weight_kn: f64,
    pub reaction_sum_kn: f64,
    /// |sum of reactions + sum of loads| / |sum of loads|.
    pub equilibrium_residual: f64,
    pub section: SectionProperties,
}

fn unit_weight_n_mm3(density_kg_m3: f64) -> f64 {
    density_kg_m3 * GRAVITY * 1e-9
}

/// The frame of a panel mesh: members on the edges, the boundary nodes supported, self-weight of
/// members and glass (each panel's weight to its three corners) as nodal loads along −z.
pub fn frame_from_mesh(mesh: &Mesh, topo: &Topology, options: &FrameOptions) -> FrameModel {
    let n = mesh.vertex_count();
    let normals: Vec<DVec3> = (0..mesh.faces.len()).map(|f| mesh.face_normal(f)).collect();
    let member_up = topo
        .edge_faces
        .iter()
        .map(|adj| adj.iter().filter(|f| **f != NO_FACE).map(|f| normals[*f as usize]).sum::<DVec3>())
        .collect();
    let mut loads = vec![[0.0; 6]; n];
    let props = options.section.properties();
    let w_member = unit_weight_n_mm3(options.section.density_kg_m3) * props.area_mm2;
    for [a, b] in &topo.edges {
        let l = mesh.positions[*a as usize].distance(mesh.positions[*b as usize]);
        loads[*a as usize][2] -= 0.5 * w_member * l;
        loads[*b as usize][2] -= 0.5 * w_member * l;
    }
    let w_glass = unit_weight_n_mm3(options.glass_density_kg_m3) * options.glass_thickness_mm;
    for (f, face) in mesh.faces.iter().enumerate() {
        let area = 0.5 * mesh.face_area_vector(f).length();
        for v in face {
            loads[*v as usize][2] -= w_glass * area / 3.0;
        }
    }
    let restraint = match options.supports {
        SupportMode::Pinned => PINNED,
        SupportMode::Fixed => FIXED,
    };
    let supports = if options.support_nodes.is_empty() {
        (0..n).filter(|v| topo.is_boundary_vertex[*v]).map(|v| (v as u32, restraint)).collect()
    } else {
        let mut nodes: Vec<u32> = options.support_nodes.iter().copied().filter(|v| (*v as usize) < n).collect();
        nodes.sort_unstable();
        nodes.dedup();
        nodes.into_iter().map(|v| (v, restraint)).collect()
    };
    FrameModel {
        nodes: mesh.positions.clone(),
        members: topo.edges.clone(),
        member_up,
        section: options.section,
        supports,
        loads,
    }
}

/// Rotation whose rows are the member's local axes in global coordinates.
fn local_axes(xi: DVec3, xj: DVec3, up: DVec3) -> DMat3 {
    let ex = (xj - xi).normalize();
    let mut ez = up - ex * up.dot(ex);
    if ez.length_squared() < 1e-12 * up.length_squared().max(1e-300) || ez.length_squared() == 0.0 {
        // no usable hint: take the global axis least aligned with the member
        let a = if ex.z.abs() < 0.9 { DVec3::Z } else { DVec3::X };
        ez = a - ex * a.dot(ex);
    }
    let ez = ez.normalize();
    let ey = ez.cross(ex);
    DMat3::from_cols(ex, ey, ez).transpose()
}

/// The 12 × 12 local stiffness of an Euler–Bernoulli member of length `l`.
fn local_stiffness(p: &SectionProperties, e: f64, g: f64, l: f64) -> [[f64; 12]; 12] {
    let mut k = [[0.0; 12]; 12];
    let mut set = |i: usize, j: usize, v: f64| {
        k[i][j] = v;
        k[j][i] = v;
    };
    let ea = e * p.area_mm2 / l;
    set(0, 0, ea);
    set(6, 6, ea);
    set(0, 6, -ea);
    let gj = g * p.j_mm4 / l;
    set(3, 3, gj);
    set(9, 9, gj);
    set(3, 9, -gj);
    // bending in the x–y plane (about z) and in the x–z plane (about y), whose rotation couples
    // with the opposite sign
    let mut bending = |[v1, r1, v2, r2]: [usize; 4], i: f64, sign: f64| {
        let (a, b, c, d) = (12.0 * e * i / l.powi(3), sign * 6.0 * e * i / l.powi(2), 4.0 * e * i / l, 2.0 * e * i / l);
        for (x, y, v) in [(v1, v1, a), (v1, r1, b), (v1, v2, -a), (v1, r2, b), (r1, r1, c)] {
            set(x, y, v);
        }
        for (x, y, v) in [(r1, v2, -b), (r1, r2, d), (v2, v2, a), (v2, r2, -b), (r2, r2, c)] {
            set(x, y, v);
        }
    };
    bending([1, 5, 7, 11], p.iz_mm4, 1.0);
    bending([2, 4, 8, 10], p.iy_mm4, -1.0);
    k
}

/// Global stiffness `Tᵀ k T` of a member with rotation `r`.
fn global_stiffness(k: &[[f64; 12]; 12], r: &DMat3) -> [[f64; 12]; 12] {
    // T is block-diagonal with four copies of R (rows = local axes)
    let rm = [r.row(0).to_array(), r.row(1).to_array(), r.row(2).to_array()];
    let t = |i: usize, j: usize| if i / 3 == j / 3 { rm[i % 3][j % 3] } else { 0.0 };
    let mut kt = [[0.0; 12]; 12]; // k T
    for i in 0..12 {
        for j in 0..12 {
            let blk = j / 3;
            kt[i][j] = (0..3).map(|m| k[i][blk * 3 + m] * t(blk * 3 + m, j)).sum();
        }
    }
    let mut out = [[0.0; 12]; 12];
    for i in 0..12 {
        let blk = i / 3;
        for j in 0..12 {
            out[i][j] = (0..3).map(|m| t(blk * 3 + m, i) * kt[blk * 3 + m][j]).sum();
        }
    }
    out
}

struct Element {
    r: DMat3,
    k_local: [[f64; 12]; 12],
    k_global: [[f64; 12]; 12],
}

/// Solves the frame.
///
/// # Errors
/// Largest relative difference between the reactions and the load of a solved frame; beyond it
/// the solve met a (nearly) singular matrix and the frame is treated as a mechanism.
const EQUILIBRIUM_TOLERANCE: f64 = 1e-6;

/// [`FrameError`] for a frame without supports, a mechanism, a zero-length member or a bad section.
///
/// # Complexity
/// Sparse assembly O(members); one sparse Cholesky of the free degrees of freedom.
pub fn solve_frame(model: &FrameModel) -> Result<FrameResult, FrameError> {
    let s = &model.section;
    let positive = |x: f64| x.is_finite() && x > 0.0;
    if !(positive(s.width_mm) && positive(s.depth_mm) && positive(s.wall_mm) && positive(s.e_mpa) && positive(s.g_mpa))
        || 2.0 * s.wall_mm >= s.width_mm.min(s.depth_mm)
    {
        return Err(FrameError::BadSection(format!("{s:?} is not a valid rectangular hollow section")));
    }
    if model.supports.is_empty() {
        return Err(FrameError::NoSupports);
    }
    let props = s.properties();
    let n = model.nodes.len();
    let elements: Vec<Element> = model
        .members
        .par_iter()
        .zip(&model.member_up)
        .enumerate()
        .map(|(m, ([a, b], up))| {
            let (xi, xj) = (model.nodes[*a as usize], model.nodes[*b as usize]);
            let l = xi.distance(xj);
            if l.is_nan() || l <= 0.0 {
                return Err(FrameError::ZeroLength { member: m });
            }
            let r = local_axes(xi, xj, *up);
            let k_local = local_stiffness(&props, s.e_mpa, s.g_mpa, l);
            let k_global = global_stiffness(&k_local, &r);
            Ok(Element { r, k_local, k_global })
        })
        .collect::<Result<_, _>>()?;
    // degrees of freedom: held ones are removed
    let mut held = vec![false; 6 * n];
    for (v, r) in &model.supports {
        for k in 0..6 {
            held[6 * *v as usize + k] |= r[k];
        }
    }
    let mut index = vec![usize::MAX; 6 * n];
    let mut free = 0;
    for d in 0..6 * n {
        if !held[d] {
            index[d] = free;
            free += 1;
        }
    }
    let dofs = |m: usize| -> [usize; 12] {
        let [a, b] = model.members[m];
        std::array::from_fn(|k| if k < 6 { 6 * a as usize + k } else { 6 * b as usize + k - 6 })
    };
    let mut triplets = Vec::with_capacity(elements.len() * 78);
    for (m, el) in elements.iter().enumerate() {
        let d = dofs(m);
        for i in 0..12 {
            for j in 0..12 {
                let (gi, gj) = (index[d[i]], index[d[j]]);
                if gi != usize::MAX && gj != usize::MAX && gi >= gj {
                    triplets.push(Triplet::new(gi, gj, el.k_global[i][j]));
                }
            }
        }
    }
    let mut u = vec![0.0; 6 * n];
    if free > 0 {
        let k = SparseColMat::<usize, f64>::try_new_from_triplets(free, free, &triplets)
            .map_err(|e| FrameError::Solver(format!("{e:?}")))?;
        let llt = k.sp_cholesky(Side::Lower).map_err(|_| FrameError::Mechanism)?;
        let mut rhs = Mat::<f64>::from_fn(free, 1, |_, _| 0.0);
        for d in 0..6 * n {
            if index[d] != usize::MAX {
                rhs[(index[d], 0)] = model.loads[d / 6][d % 6];
            }
        }
        llt.solve_in_place(rhs.as_mut());
        // a nearly singular matrix factorises but gives garbage: check the residual scale
        for d in 0..6 * n {
            if index[d] != usize::MAX {
                u[d] = rhs[(index[d], 0)];
            }
        }
        if u.iter().any(|x| !x.is_finite()) {
            return Err(FrameError::Mechanism);
        }
    }
    // member forces and nodal internal forces (for reactions)
    let mut internal = vec![0.0; 6 * n];
    let mut members = Vec::with_capacity(elements.len());
    for (m, el) in elements.iter().enumerate() {
        let d = dofs(m);
        let ue: [f64; 12] = std::array::from_fn(|k| u[d[k]]);
        for i in 0..12 {
            internal[d[i]] += (0..12).map(|j| el.k_global[i][j] * ue[j]).sum::<f64>();
        }
        // local displacements: T u
        let mut ul = [0.0; 12];
        for blk in 0..4 {
            let v = DVec3::new(ue[3 * blk], ue[3 * blk + 1], ue[3 * blk + 2]);
            let lv = el.r * v;
            ul[3 * blk..3 * blk + 3].copy_from_slice(&lv.to_array());
        }
        let f: [f64; 12] = std::array::from_fn(|i| (0..12).map(|j| el.k_local[i][j] * ul[j]).sum());
        let axial = f[6];
        let bend = |my: f64, mz: f64| my.abs() / props.sy_mm3 + mz.abs() / props.sz_mm3;
        let b_i = bend(f[4], f[5]);
        let b_j = bend(f[10], f[11]);
        let sigma = axial / props.area_mm2;
        members.push(MemberForces {
            axial_n: axial,
            torsion_nmm: f[9],
            my_nmm: [f[4], f[10]],
            mz_nmm: [f[5], f[11]],
            max_stress_mpa: sigma + b_i.max(b_j),
            min_stress_mpa: sigma - b_i.max(b_j),
            end_forces_local: f,
        });
    }
    let reactions: Vec<(u32, [f64; 6])> = model
        .supports
        .iter()
        .map(|(v, _)| {
            let v = *v as usize;
            (v as u32, std::array::from_fn(|k| internal[6 * v + k] - model.loads[v][k]))
        })
        .collect();
    // a nearly singular matrix can factorise and give a finite solution that is garbage: the
    // supports must then carry the load, or the frame is a mechanism
    let load: DVec3 = model.loads.iter().map(|l| DVec3::new(l[0], l[1], l[2])).sum();
    let reaction: DVec3 = reactions.iter().map(|(_, r)| DVec3::new(r[0], r[1], r[2])).sum();
    if load.length() > 0.0 && (reaction + load).length() > EQUILIBRIUM_TOLERANCE * load.length() {
        return Err(FrameError::Mechanism);
    }
    let displacements = (0..n).map(|v| std::array::from_fn(|k| u[6 * v + k])).collect();
    Ok(FrameResult { displacements, members, reactions })
}

impl FrameResult {
    /// The report summary of this result for `model`.
    pub fn summary(&self, model: &FrameModel) -> StructureReport {
        let load: DVec3 = model.loads.iter().map(|l| DVec3::new(l[0], l[1], l[2])).sum();
        let reaction: DVec3 = self.reactions.iter().map(|(_, r)| DVec3::new(r[0], r[1], r[2])).sum();
        StructureReport {
            members: self.members.len(),
            supports: self.reactions.len(),
            max_stress_mpa: self.members.iter().map(|m| m.max_stress_mpa).fold(f64::NEG_INFINITY, f64::max),
            min_stress_mpa: self.members.iter().map(|m| m.min_stress_mpa).fold(f64::INFINITY, f64::min),
            max_displacement_mm: self
                .displacements
                .iter()
                .map(|d| DVec3::new(d[0], d[1], d[2]).length())
                .fold(0.0, f64::max),
            total_weight_kn: -load.z / 1_000.0,
            reaction_sum_kn: reaction.z / 1_000.0,
            equilibrium_residual: (reaction + load).length() / load.length().max(f64::MIN_POSITIVE),
            section: model.section.properties(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn beam(n: usize, length: f64, section: Section) -> FrameModel {
        let nodes = (0..=n).map(|i| DVec3::new(length * i as f64 / n as f64, 0.0, 0.0)).collect();
        let members = (0..n as u32).map(|i| [i, i + 1]).collect();
        FrameModel {
            nodes,
            members,
            member_up: vec![DVec3::Z; n],
            section,
            supports: Vec::new(),
            loads: vec![[0.0; 6]; n + 1],
        }
    }

    /// Relative agreement with closed-form beam theory.
    const CLOSED_FORM: f64 = 1e-9;

    #[test]
    fn cantilever_tip_load_matches_beam_theory() {
        let s = Section::default();
        let p = s.properties();
        let (l, load) = (3_000.0, 2_000.0);
        let mut m = beam(6, l, s);
        m.supports = vec![(0, FIXED)];
        m.loads[6][2] = -load;
        let r = solve_frame(&m).unwrap();
        let expected = load * l.powi(3) / (3.0 * s.e_mpa * p.iy_mm4);
        let tip = r.displacements[6][2];
        assert!((tip + expected).abs() / expected < CLOSED_FORM, "tip {tip} vs {expected}");
        // root moment P L, reaction P
        assert!((r.members[0].my_nmm[0].abs() - load * l).abs() / (load * l) < CLOSED_FORM);
        assert!((r.reactions[0].1[2] - load).abs() / load < CLOSED_FORM);
        // a load along y bends about z
        let mut m2 = m.clone();
        m2.loads[6] = [0.0, load, 0.0, 0.0, 0.0, 0.0];
        let r2 = solve_frame(&m2).unwrap();
        let expected = load * l.powi(3) / (3.0 * s.e_mpa * p.iz_mm4);
        assert!((r2.displacements[6][1] - expected).abs() / expected < CLOSED_FORM);
    }

    #[test]
    fn simply_supported_central_load_matches_beam_theory() {
        let s = Section::default();
        let p = s.properties();
        let (l, load) = (4_000.0, 5_000.0);
        let mut m = beam(8, l, s);
        // pinned at one end (and held against twisting), rolling at the other
        m.supports = vec![(0, [true, true, true, true, false, false]), (8, [false, true, true, false, false, false])];
        m.loads[4][2] = -load;
        let r = solve_frame(&m).unwrap();
        let expected = load * l.powi(3) / (48.0 * s.e_mpa * p.iy_mm4);
        assert!((r.displacements[4][2] + expected).abs() / expected < CLOSED_FORM);
        let m_mid = r.members[3].my_nmm[1].abs();
        assert!((m_mid - load * l / 4.0).abs() / (load * l / 4.0) < CLOSED_FORM, "{m_mid}");
        let sum = r.summary(&m);
        assert!(sum.equilibrium_residual < 1e-9);
        assert!((sum.max_stress_mpa - load * l / 4.0 / p.sy_mm3).abs() < 1e-6);
    }

    #[test]
    fn mechanisms_and_unsupported_frames_are_refused() {
        let mut m = beam(2, 1_000.0, Section::default());
        m.loads[1][2] = -10.0;
        assert_eq!(solve_frame(&m), Err(FrameError::NoSupports));
        // pinned at both ends only: free to spin about its own axis
        m.supports = vec![(0, PINNED), (2, PINNED)];
        assert_eq!(solve_frame(&m), Err(FrameError::Mechanism));
        m.section.wall_mm = 40.0;
        assert!(matches!(solve_frame(&m), Err(FrameError::BadSection(_))));
    }
}
