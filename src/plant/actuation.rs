//! Actuation stage: MTC tensions → point forces on the plant's bodies, along
//! the current path. Every path segment whose end points lie on different
//! rigid bodies pulls both ends towards each other; segments within one body
//! (including the surface part of a wrap) cancel and are skipped. The
//! generalised force this produces is Σ_segments Jᵀ F — the lever arm of the
//! path's force directions times the tension.

use crate::geometry::PathState;

use super::Plant;

impl Plant {
    /// Apply tension `t` (N, ≥ 0 pulls) along the current path `path`.
    pub fn apply_path_tension(&mut self, path: &PathState, t: f64) {
        if t == 0.0 {
            return;
        }
        for k in 1..path.points.len() {
            let (a, b) = (&path.points[k - 1], &path.points[k]);
            if self.link_group[a.body] == self.link_group[b.body] {
                continue;
            }
            let d = b.world - a.world;
            let n = d.norm();
            if n <= 0.0 {
                continue;
            }
            let f = d * (t / n);
            self.apply_point_force(a.body, &a.world, &f);
            self.apply_point_force(b.body, &b.world, &(-f));
        }
    }
}

impl Plant {
    /// Apply tension `t` along a line of action: +t·dir at `point` on link
    /// `distal`, −t·dir at the same point on link `proximal` (ground frame).
    pub fn apply_line_tension(&mut self, distal: usize, proximal: usize, point: &nalgebra::Vector3<f64>, dir: &nalgebra::Vector3<f64>, t: f64) {
        if t == 0.0 {
            return;
        }
        let f = dir * t;
        self.apply_point_force(distal, point, &f);
        self.apply_point_force(proximal, point, &(-f));
    }
}
