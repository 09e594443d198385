//! The final mesh ([`Mesher::mesh`]): always a mesh that passes `Mesh::validate_on` (its edge
//! checks included), or a typed error naming why there is none (a domain thinner than h0, a
//! pinched boundary, an edge across a thin feature, nodes too far from settled).

use glam::DVec2;

use super::Mesher;
use super::nodes::Role;
use super::topology::delaunay_inside;
use crate::distance::Distance;
use crate::error::MeshError;
use crate::mesh::Mesh;
use crate::projection;

impl Mesher {
    /// Builds the mesh from the current state: boundary nodes projected to a tight tolerance,
    /// unused nodes dropped, topology and boundary tags computed. The result satisfies every
    /// invariant of [`Mesh::validate_on`] or is an error naming why it cannot (a domain
    /// thinner than h0 somewhere, or nodes still so far from settled that projecting the
    /// boundary nodes inverts a triangle even after retriangulating).
    pub fn mesh(&self) -> Result<Mesh, MeshError> {
        if let Some(c) = &self.coarse {
            return c.mesh();
        }
        let geometry = &*self.scene.geometry;
        let all_inside = self
            .outside_from(&self.nodes.p, self.nodes.n_fixed)
            .iter()
            .all(|&i| self.nodes.role.get(i) == Some(&Role::Unused));
        let mut pts = self.nodes.p.clone();
        let mut tris = (self.triangulation_current() && all_inside).then(|| self.topo.t.clone());
        for _attempt in 0..6 {
            let t = match tris.take() {
                Some(t) => t,
                None => {
                    // Nodes were added or removed, or a triangle is inverted: triangulate anew.
                    self.bring_inside_many(&mut pts[self.nodes.n_fixed..]);
                    let mut dead = dead_nodes(&pts, self.nodes.n_fixed, self.geps, true);
                    dead.extend(self.outside_from(&pts, self.nodes.n_fixed));
                    if let Some(r) = self.scene.regions.as_deref() {
                        dead.extend(r.near_chain(&pts, self.nodes.n_fixed, self.geps));
                    }
                    dead.sort_unstable();
                    dead.dedup();
                    let mut k = 0;
                    pts.retain(|_| {
                        k += 1;
                        dead.binary_search(&(k - 1)).is_err()
                    });
                    let locked = self.scene.regions.as_deref().map_or(&[][..], |r| r.edges());
                    delaunay_inside(geometry, self.geps, self.scene.h0, &pts, locked)?.0
                }
            };
            let mesh = self.finish_mesh(&pts, &t)?;
            if mesh.areas().iter().all(|&a| a > 0.0) {
                // A centroid test misses two sides of a thin feature joined across it.
                if let Some((a, b, what, _)) = mesh.edge_off_domain(geometry) {
                    let (pa, pb) = (mesh.points[a as usize], mesh.points[b as usize]);
                    return Err(MeshError::EdgeOffDomain {
                        x1: pa.x,
                        y1: pa.y,
                        x2: pb.x,
                        y2: pb.y,
                        what: if what == "edge" {
                            "leaves the domain"
                        } else {
                            "is off the boundary"
                        },
                        h0: self.scene.h0,
                    });
                }
                return Ok(mesh);
            }
            // Projecting the boundary nodes inverted a triangle: start again from the
            // projected nodes (fixed points are still first and in order).
            pts = mesh.points;
        }
        Err(MeshError::Unsettled {
            iteration: self.stats.iterations,
        })
    }

    /// Compacts `pts`/`tris` into a [`Mesh`], checks thin-domain failures, projects the
    /// boundary nodes tightly, checks every node is inside and assigns the boundary tags.
    fn finish_mesh(&self, pts: &[DVec2], tris: &[[u32; 3]]) -> Result<Mesh, MeshError> {
        let geometry = &*self.scene.geometry;
        let n = pts.len();
        let mut used = vec![false; n];
        for t in tris {
            for &v in t {
                used[v as usize] = true;
            }
        }
        // Keep the fixed points first and in order.
        let mut map = vec![u32::MAX; n];
        let mut points = Vec::with_capacity(n);
        for i in 0..n {
            if used[i] || i < self.nodes.n_fixed {
                map[i] = points.len() as u32;
                points.push(pts[i]);
            }
        }
        let triangles: Vec<[u32; 3]> = tris
            .iter()
            .map(|t| [map[t[0] as usize], map[t[1] as usize], map[t[2] as usize]])
            .collect();
        let h0 = self.scene.h0;
        if let Some(index) = (0..self.nodes.n_fixed).find(|&i| !used[i]) {
            let f = pts[index];
            return Err(MeshError::FixedPointUnused {
                index,
                x: f.x,
                y: f.y,
                h0,
            });
        }
        let mut mesh = Mesh::from_triangles(points, triangles, self.nodes.n_fixed);
        self.check_touching(&mesh)?;
        // Final tight projection of the boundary nodes (fixed points never move).
        let tol = 1e-13 * self.scene.bbox.diameter();
        for k in 0..mesh.boundary_nodes.len() {
            let v = mesh.boundary_nodes[k] as usize;
            if v >= self.nodes.n_fixed {
                mesh.points[v] =
                    projection::onto_boundary(geometry, mesh.points[v], self.deps, tol);
            }
        }
        let tol = 1e-10 * mesh.extent();
        for (i, &q) in mesh.points.iter().enumerate() {
            let d = geometry.distance(q);
            if !(d < tol) {
                return Err(MeshError::NodeOutside {
                    index: i,
                    x: q.x,
                    y: q.y,
                    d,
                    h0,
                });
            }
        }
        mesh.assign_tags(geometry);
        if let Some(r) = self.scene.regions.as_deref() {
            // Regions per triangle and the interface and curve edges with their sides.
            r.apply(&mut mesh).map_err(MeshError::Triangulation)?;
        }
        Ok(mesh)
    }
}

impl Mesher {
    /// The nodes where `mesh`'s boundary touches itself: accepted at a fixed point where the
    /// geometry touches itself ([`Mesh::touches_itself`]); a pinch where the domain is thinner
    /// than h0 is [`MeshError::Pinched`] (a smaller h0 cures it), a touching point of the
    /// geometry that is no fixed point [`MeshError::TouchingNotFixed`].
    pub(super) fn check_touching(&self, mesh: &Mesh) -> Result<(), MeshError> {
        let h0 = self.scene.h0;
        let pinched = |v: u32| {
            let q = mesh.points[v as usize];
            MeshError::Pinched { x: q.x, y: q.y, h0 }
        };
        let touching = match mesh.touching_fans() {
            Ok(t) => t,
            Err(_) => {
                let mut out = vec![0u8; mesh.points.len()];
                for e in &mesh.boundary_edges {
                    out[e[0] as usize] = out[e[0] as usize].saturating_add(1);
                }
                let v = out.iter().position(|&d| d > 1).unwrap_or(0);
                return Err(pinched(v as u32));
            }
        };
        let tol = 1e-10 * mesh.extent().max(1e-300);
        for t in &touching {
            let real = mesh.touches_itself(&*self.scene.geometry, t, tol).is_ok();
            match (real, (t.node as usize) < self.nodes.n_fixed) {
                (true, true) => {}
                (true, false) => {
                    let q = mesh.points[t.node as usize];
                    return Err(MeshError::TouchingNotFixed { x: q.x, y: q.y });
                }
                (false, _) => return Err(pinched(t.node)),
            }
        }
        Ok(())
    }
}

/// Free nodes (index >= `n_fixed`) that must go before a triangulation, sorted: those within
/// `geps` of a fixed point and (if asked) exact duplicates of an earlier node.
pub(super) fn dead_nodes(
    p: &[DVec2],
    n_fixed: usize,
    geps: f64,
    exact_duplicates: bool,
) -> Vec<usize> {
    let mut dead: Vec<usize> = (n_fixed..p.len())
        .filter(|&i| p[..n_fixed].iter().any(|&f| (f - p[i]).length() <= geps))
        .collect();
    if !exact_duplicates {
        return dead;
    }
    let mut idx: Vec<u32> = (0..p.len() as u32).collect();
    idx.sort_by(|&a, &b| {
        let (pa, pb) = (p[a as usize], p[b as usize]);
        pa.x.total_cmp(&pb.x)
            .then(pa.y.total_cmp(&pb.y))
            .then(a.cmp(&b))
    });
    for w in idx.windows(2) {
        if p[w[0] as usize] == p[w[1] as usize] {
            let v = w[0].max(w[1]) as usize;
            if v >= n_fixed {
                dead.push(v);
            }
        }
    }
    dead.sort_unstable();
    dead.dedup();
    dead
}

/// The part a boundary name belongs to: an automatic name of an unnamed primitive
/// (`circle3`, `rectangle0.left`, `polygon2.5`) belongs to none; a side of a named rectangle
/// or polygon (`plate.left`, `plate.3`) to its primitive's name; any other name to itself.
fn part_of(name: &str) -> Option<&str> {
    let head = match name.split_once('.') {
        Some((h, s))
            if ["bottom", "right", "top", "left"].contains(&s)
                || (!s.is_empty() && s.bytes().all(|b| b.is_ascii_digit())) =>
        {
            h
        }
        _ => name,
    };
    let automatic = [
        "circle",
        "ellipse",
        "halfplane",
        "expr",
        "rectangle",
        "polygon",
    ]
    .iter()
    .any(|kind| {
        head.strip_prefix(kind)
            .is_some_and(|k| !k.is_empty() && k.bytes().all(|b| b.is_ascii_digit()))
    });
    (!automatic).then_some(head)
}

/// Checks that every boundary part a user named in `geometry` ([`Distance::user_names`]) owns at least one boundary edge of
/// `mesh` (tags assigned): otherwise [`MeshError::PartLost`] naming the first part lost.
pub(super) fn check_named_parts(
    mesh: &Mesh,
    geometry: &dyn Distance,
    h0: f64,
) -> Result<(), MeshError> {
    let declared = geometry.user_names();
    let mut owned = vec![false; mesh.tag_names.len()];
    for &t in &mesh.boundary_tags {
        if let Some(o) = owned.get_mut(t as usize) {
            *o = true;
        }
    }
    let owning: Vec<&str> = mesh
        .tag_names
        .iter()
        .zip(&owned)
        .filter(|(_, o)| **o)
        .filter_map(|(n, _)| part_of(n))
        .collect();
    for name in &declared {
        if let Some(part) = part_of(name)
            && !owning.contains(&part)
        {
            return Err(MeshError::PartLost {
                name: part.to_owned(),
                h0,
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn automatic_names_belong_to_no_part() {
        assert_eq!(part_of("circle3"), None);
        assert_eq!(part_of("rectangle0.left"), None);
        assert_eq!(part_of("polygon2.5"), None);
        assert_eq!(part_of("plate.left"), Some("plate"));
        assert_eq!(part_of("plate.3"), Some("plate"));
        assert_eq!(part_of("hole"), Some("hole"));
        assert_eq!(part_of("R1.top"), Some("R1"));
        assert_eq!(part_of("C1"), Some("C1"));
        assert_eq!(part_of("circles"), Some("circles"));
        assert_eq!(part_of("inlet.a"), Some("inlet.a"));
    }
}
