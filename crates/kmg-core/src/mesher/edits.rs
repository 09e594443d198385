//! Live edits between steps: α, q_min, the force law and the iteration limit; fixed points
//! moved, added and removed. The next step takes each into account without a restart.

use glam::DVec2;

use super::{ForceLaw, Mesher, Retri, State};
use crate::error::MeshError;
use crate::size::SizeFunction;
use crate::size::compiled::Size;

impl Mesher {
    /// Changes α of the geometry-based size function; a no-op error for other size functions.
    pub fn set_alpha(&mut self, alpha: f64) -> Result<(), MeshError> {
        if !(alpha.is_finite() && alpha > 0.0) {
            return Err(MeshError::BadParameter {
                name: "alpha",
                value: alpha,
                why: "must be > 0",
            });
        }
        // During a coarse level: that level resizes; this one only takes the new size.
        if let Some(c) = self.coarse.as_deref_mut() {
            c.set_alpha(alpha)?;
            if let Size::Geometric(_, a) = &mut self.size {
                *a = alpha;
                self.scene.size = SizeFunction::Geometric { alpha };
            }
            return Ok(());
        }
        match &mut self.size {
            Size::Geometric(_, a) => {
                *a = alpha;
                self.scene.size = SizeFunction::Geometric { alpha };
                self.resize_to = Some(self.expected_nodes());
                self.resize_rounds = 0;
                self.reopen();
                Ok(())
            }
            _ => Err(MeshError::BadParameter {
                name: "alpha",
                value: alpha,
                why: "the size function is not geometry-based",
            }),
        }
    }

    /// Changes q_min; a converged run re-checks its quality at the next step.
    pub fn set_q_min(&mut self, q_min: f64) -> Result<(), MeshError> {
        let mut params = self.scene.params.clone();
        params.q_min = q_min;
        params.check()?;
        if let Some(c) = self.coarse.as_deref_mut() {
            c.set_q_min(q_min)?;
        }
        self.scene.params = params;
        self.reopen();
        Ok(())
    }

    /// Changes the force law.
    pub fn set_force(&mut self, force: ForceLaw) {
        if let Some(c) = self.coarse.as_deref_mut() {
            c.set_force(force);
        }
        self.scene.params.force = force;
        self.reopen();
    }

    /// Changes the iteration limit.
    pub fn set_iter_max(&mut self, iter_max: usize) {
        if let Some(c) = self.coarse.as_deref_mut() {
            c.set_iter_max(iter_max);
        }
        self.scene.params.iter_max = iter_max;
        if self.state == State::Limit && self.stats.iterations < iter_max {
            self.state = State::Running;
            self.stats.q_min_not_reached = false;
        }
    }

    fn check_inside(&self, index: usize, p: DVec2) -> Result<(), MeshError> {
        let d = self.scene.geometry.distance(p);
        if !p.is_finite() || !(d <= self.geps) {
            return Err(MeshError::FixedPointOutside {
                index,
                x: p.x,
                y: p.y,
                d,
            });
        }
        if let Some(j) = self.nodes.p[..self.nodes.n_fixed]
            .iter()
            .enumerate()
            .position(|(j, &q)| j != index && (q - p).length() <= self.geps)
        {
            return Err(MeshError::BadParameter {
                name: "fixed point",
                value: j as f64,
                why: "coincides with another fixed point",
            });
        }
        Ok(())
    }

    /// Moves fixed point `index` to `p`; refused if `p` lies outside the domain.
    pub fn move_fixed_point(&mut self, index: usize, p: DVec2) -> Result<(), MeshError> {
        if index >= self.nodes.n_fixed {
            return Err(MeshError::NoSuchFixedPoint {
                index,
                count: self.nodes.n_fixed,
            });
        }
        self.check_inside(index, p)?;
        // During a coarse level: moved there too (this level's nodes are the fixed points).
        if self
            .scene
            .regions
            .as_deref()
            .is_some_and(|r| index < r.node_count())
        {
            // An interface or curve node: it moves with its region (set_geometry), not alone.
            return Err(MeshError::BadParameter {
                name: "fixed point",
                value: index as f64,
                why: "is a node of an interface or embedded curve (move its region instead)",
            });
        }
        if let Some(c) = self.coarse.as_deref_mut() {
            c.move_fixed_point(index, p)?;
        }
        self.nodes.p[index] = p;
        self.scene.fixed[index] = p;
        // Free nodes that the point ran over are removed so that no two nodes coincide.
        let geps = self.geps;
        let victims: Vec<usize> = (self.nodes.n_fixed..self.nodes.p.len())
            .filter(|&i| (self.nodes.p[i] - p).length() <= geps)
            .collect();
        if !victims.is_empty() {
            self.remove_nodes(&victims);
        }
        self.need_retri = Retri::Full;
        self.reopen();
        Ok(())
    }

    /// Adds a fixed point at `p` (it becomes fixed point number `n_fixed`); returns its index.
    pub fn add_fixed_point(&mut self, p: DVec2) -> Result<usize, MeshError> {
        self.check_inside(usize::MAX, p)?;
        if let Some(c) = self.coarse.as_deref_mut() {
            c.add_fixed_point(p)?;
        }
        let idx = self.nodes.n_fixed;
        // Remove free nodes too close to it, then insert at `idx` and shift the others.
        let geps = self.geps;
        let victims: Vec<usize> = (self.nodes.n_fixed..self.nodes.p.len())
            .filter(|&i| (self.nodes.p[i] - p).length() <= geps)
            .collect();
        if !victims.is_empty() {
            self.remove_nodes(&victims);
        }
        let n = self.nodes.p.len();
        let mut order: Vec<u32> = (0..n as u32).collect();
        order.insert(idx, u32::MAX);
        self.apply_order(&order, Some(p));
        self.nodes.n_fixed += 1;
        self.scene.fixed.push(p);
        self.need_retri = Retri::Full;
        self.reopen();
        Ok(idx)
    }

    /// Removes fixed point `index`: its node stays as a free node.
    pub fn remove_fixed_point(&mut self, index: usize) -> Result<(), MeshError> {
        if index >= self.nodes.n_fixed {
            return Err(MeshError::NoSuchFixedPoint {
                index,
                count: self.nodes.n_fixed,
            });
        }
        if self
            .scene
            .regions
            .as_deref()
            .is_some_and(|r| index < r.node_count())
        {
            // An interface or curve node: it moves with its region (set_geometry), not alone.
            return Err(MeshError::BadParameter {
                name: "fixed point",
                value: index as f64,
                why: "is a node of an interface or embedded curve (move its region instead)",
            });
        }
        if let Some(c) = self.coarse.as_deref_mut() {
            c.remove_fixed_point(index)?;
        }
        let n = self.nodes.p.len();
        let mut order: Vec<u32> = (0..n as u32).filter(|&i| i as usize != index).collect();
        order.insert(self.nodes.n_fixed - 1, index as u32);
        self.apply_order(&order, None);
        self.nodes.n_fixed -= 1;
        self.scene.fixed.remove(index);
        self.need_retri = Retri::Full;
        self.reopen();
        Ok(())
    }

    /// The index of the fixed point nearest to `p` within `radius`, if any.
    pub fn fixed_point_near(&self, p: DVec2, radius: f64) -> Option<usize> {
        (0..self.nodes.n_fixed)
            .map(|i| (i, (self.nodes.p[i] - p).length()))
            .filter(|&(_, d)| d <= radius)
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(i, _)| i)
    }

    fn reopen(&mut self) {
        if self.state == State::Converged
            || (self.state == State::Limit && self.stats.iterations < self.scene.params.iter_max)
        {
            self.state = State::Running;
            self.stats.q_min_not_reached = false;
        }
        self.nodes.frozen.iter_mut().for_each(|f| *f = false);
        if self.polish.take().is_some() {
            // Stopped between two sweeps: the bars are stale.
            self.need_retri = Retri::Full;
        }
        self.split_base = self.stats.iterations;
        self.restart_repairs();
    }
}
