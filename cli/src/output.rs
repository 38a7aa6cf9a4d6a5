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
    #[serde(flatten)]
    polygon: library::PolygonData,
    iterations: usize,
    /// Support problems Clarabel solved although the dual solver had the stance.
    fallbacks: usize,
    /// Support problems answered in closed form (a stance on one horizontal plane).
    closed_form_solves: usize,
    seconds: f64,
    supports: Vec<SupportOut>,
}

fn xy(p: &geom::Point2<f64>) -> [f64; 2] {
    [p.x, p.y]
}

impl Report {
    pub(crate) fn new(
        stance: &geom::Stance,
        poly: &polygon::StabilityPolygon,
        seconds: f64,
    ) -> Self {
        Self {
            name: stance.name.clone(),
            polygon: library::PolygonData::from(poly),
            iterations: poly.iterations,
            fallbacks: poly.fallbacks,
            closed_form_solves: poly.closed_form_solves,
            seconds,
            supports: poly
                .supports
                .iter()
                .map(|s| SupportOut {
                    direction: [s.direction.x, s.direction.y],
                    point: xy(&s.point),
                })
                .collect(),
        }
    }
}

impl Text for Report {
    fn text(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(s, "stance        {}", self.name);
        let _ = writeln!(
            s,
            "area          {:.6} m^2 (inner), {:.6} m^2 (outer)",
            self.polygon.area, self.polygon.outer_area
        );
        let _ = writeln!(
            s,
            "iterations    {} ({} support problems, {} by Clarabel, {} in closed form, {:.2} ms, {})",
            self.iterations,
            self.polygon.solves,
            self.fallbacks,
            self.closed_form_solves,
            self.seconds * 1e3,
            if self.polygon.converged {
                "converged"
            } else {
                "NOT converged"
            }
        );
        let _ = writeln!(
            s,
            "vertices      {} (m, world xy, counter-clockwise)",
            self.polygon.vertices.len()
        );
        for v in &self.polygon.vertices {
            let _ = writeln!(s, "  {:>10.5} {:>10.5}", v[0], v[1]);
        }
        s
    }
}

/// A report's human-readable form.
pub(crate) trait Text {
    /// The text printed with `--format text`.
    fn text(&self) -> String;
}

/// Writes to stdout; a closed pipe (`| head`) is not an error.
pub(crate) fn print(text: &str) {
    let mut out = std::io::stdout().lock();
    let _ = out.write_all(text.as_bytes()).and_then(|()| out.flush());
}

/// The `stancekit morph` result: the polygon at kappa, the assignment and its cost (m).
#[derive(Debug, Serialize)]
pub(crate) struct MorphReport {
    vertices: Vec<[f64; 2]>,
    pairs: Vec<[usize; 2]>,
    cost: f64,
    start_points: Vec<[f64; 2]>,
    target_points: Vec<[f64; 2]>,
}

impl MorphReport {
    pub(crate) fn new(m: &morph::Morph, at: &geom::ConvexPolygon) -> Self {
        Self {
            vertices: at.vertices().iter().map(xy).collect(),
            pairs: m.pairs().iter().map(|&(k, j)| [k, j]).collect(),
            cost: m.cost(),
            start_points: m.start_points().iter().map(xy).collect(),
            target_points: m.target_points().iter().map(xy).collect(),
        }
    }
}

impl Text for MorphReport {
    fn text(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "correspondences {} ({} matched), cost {:.6} m",
            self.start_points.len(),
            self.pairs.len(),
            self.cost
        );
        let _ = writeln!(
            s,
            "vertices        {} (m, world xy, counter-clockwise)",
            self.vertices.len()
        );
        for v in &self.vertices {
            let _ = writeln!(s, "  {:>10.5} {:>10.5}", v[0], v[1]);
        }
        s
    }
}

/// One row of the kappa-gamma table.
#[derive(Debug, Serialize)]
pub(crate) struct KappaGammaRowOut {
    gamma: f64,
    kappa: f64,
    restricted_area: f64,
    morph_area: f64,
}

/// The `stancekit kappa-gamma` result. Areas in m^2.
#[derive(Debug, Serialize)]
pub(crate) struct KappaGammaReport {
    p_s_area: f64,
    p_d_area: f64,
    rows: Vec<KappaGammaRowOut>,
}

impl KappaGammaReport {
    pub(crate) fn new(t: &transition::KappaGamma) -> Self {
        Self {
            p_s_area: t.p_s.area,
            p_d_area: t.p_d.area,
            rows: t
                .rows
                .iter()
                .map(|r| KappaGammaRowOut {
                    gamma: r.gamma,
                    kappa: r.kappa,
                    restricted_area: r.restricted_area,
                    morph_area: r.morph_area,
                })
                .collect(),
        }
    }
}

impl Text for KappaGammaReport {
    fn text(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "P_s area {:.5} m^2, P_d area {:.5} m^2",
            self.p_s_area, self.p_d_area
        );
        let _ = writeln!(
            s,
            "{:>8} {:>8} {:>14} {:>14}",
            "gamma", "kappa", "restricted m^2", "morph m^2"
        );
        for r in &self.rows {
            let _ = writeln!(
                s,
                "{:>8.3} {:>8.4} {:>14.5} {:>14.5}",
                r.gamma, r.kappa, r.restricted_area, r.morph_area
            );
        }
        s
    }
}

/// What `stancekit inspect` prints.
pub(crate) fn inspect_text(c: &library::Contents) -> String {
    let mut s = String::new();
    let md = |k: &str| c.metadata.get(k).cloned().unwrap_or_default();
    let _ = writeln!(
        s,
        "motion       {} (format {}, {} {}, input {})",
        md("motion"),
        md("format_version"),
        md("generator"),
        md("generator_version"),
        md("input")
    );
    let _ = writeln!(
        s,
        "file         {} bytes; units {}; frame {}; gravity {} m/s^2",
        c.size,
        md("units"),
        md("frame"),
        md("gravity")
    );
    let _ = writeln!(s, "stances      {}", c.stances.len());
    for st in &c.stances {
        let area = c
            .polygons
            .iter()
            .find(|p| p.stance == st.index && p.kind == "stance")
            .map_or(f64::NAN, |p| p.polygon.area);
        let names: Vec<&str> = st.stance.contacts.iter().map(|x| x.name.as_str()).collect();
        let removals = c
            .polygons
            .iter()
            .filter(|p| p.stance == st.index && p.kind == "without_contact")
            .count();
        let restricted = c
            .polygons
            .iter()
            .filter(|p| p.stance == st.index && p.kind == "restricted")
            .count();
        let _ = writeln!(
            s,
            "  {:>3} {:28} area {:.4} m^2, contacts [{}], {} P_d, {} restricted",
            st.index,
            st.stance.name,
            area,
            names.join(", "),
            removals,
            restricted
        );
    }
    let transitions: Vec<&library::MorphMsg> =
        c.morphs.iter().filter(|m| m.kind == "transition").collect();
    let _ = writeln!(s, "transitions  {}", transitions.len());
    for m in transitions {
        let _ = writeln!(
            s,
            "  {:>3} -> {:<3} {} correspondences, cost {:.4} m",
            m.stance,
            m.stance + 1,
            m.start_points.len(),
            m.cost
        );
    }
    let _ = writeln!(s, "kappa-gamma  {} tables", c.kappa_gamma.len());
    let _ = writeln!(s, "channels");
    for (t, n) in &c.counts {
        let _ = writeln!(s, "  {t:24} {n} messages");
    }
    let _ = writeln!(s, "attachments");
    for (name, size) in &c.attachments {
        let _ = writeln!(s, "  {name} ({size} bytes)");
    }
    s
}
