//! The polygon result as JSON and as text.

use std::fmt::Write as _;
use std::io::Write as _;

use serde::Serialize;

/// One support sample: unit direction and the extreme CoM found (m, world xy).
#[derive(Debug, Serialize)]
pub(crate) struct SupportOut {
    direction: [f64; 2],
    point: [f64; 2],
}

/// The `stancekit polygon` result. Positions in m (world xy), areas in m^2, time in s.
#[derive(Debug, Serialize)]
pub(crate) struct Report {
    name: String,
    vertices: Vec<[f64; 2]>,
    outer_vertices: Vec<[f64; 2]>,
    area: f64,
    outer_area: f64,
    iterations: usize,
    solves: usize,
    converged: bool,
    seconds: f64,
    supports: Vec<SupportOut>,
}

fn xy(p: &geom::Point2<f64>) -> [f64; 2] {
    [p.x, p.y]
}

impl Report {
    pub(crate) fn new(stance: &geom::Stance, poly: &polygon::StabilityPolygon, seconds: f64) -> Self {
        Self {
            name: stance.name.clone(),
            vertices: poly.vertices.iter().map(xy).collect(),
            outer_vertices: poly.outer_vertices.iter().map(xy).collect(),
            area: poly.area,
            outer_area: poly.outer_area,
            iterations: poly.iterations,
            solves: poly.solves,
            converged: poly.converged,
            seconds,
            supports: poly
                .supports
                .iter()
                .map(|s| SupportOut { direction: [s.direction.x, s.direction.y], point: xy(&s.point) })
                .collect(),
        }
    }

    pub(crate) fn text(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(s, "stance        {}", self.name);
        let _ = writeln!(s, "area          {:.6} m^2 (inner), {:.6} m^2 (outer)", self.area, self.outer_area);
        let _ = writeln!(
            s,
            "iterations    {} ({} SOCPs, {:.2} ms, {})",
            self.iterations,
            self.solves,
            self.seconds * 1e3,
            if self.converged { "converged" } else { "NOT converged" }
        );
        let _ = writeln!(s, "vertices      {} (m, world xy, counter-clockwise)", self.vertices.len());
        for v in &self.vertices {
            let _ = writeln!(s, "  {:>10.5} {:>10.5}", v[0], v[1]);
        }
        s
    }
}

/// Writes to stdout; a closed pipe (`| head`) is not an error.
pub(crate) fn print(text: &str) {
    let mut out = std::io::stdout().lock();
    let _ = out.write_all(text.as_bytes()).and_then(|()| out.flush());
}
