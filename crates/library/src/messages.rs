//! The JSON messages of a stance library: the project's own types (`stancekit.*`) and the
//! Foxglove view messages, with every field Foxglove's schemas require.

use serde::{Deserialize, Serialize};
use serde_json::{json, Value};

use crate::StanceEntry;

/// `stancekit.Stance`: a stance as written in stance files, with its index in the motion.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StanceMsg {
    /// Index in the motion.
    pub index: usize,
    /// The stance (stance-file structure, SI units, world frame).
    pub stance: files::StanceFile,
}

/// `stancekit.Polygon`: a stability polygon (m, world xy, counter-clockwise; areas in m²).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PolygonMsg {
    /// Index of the stance.
    pub stance: usize,
    /// `"stance"`, `"without_contact"` or `"restricted"`.
    pub kind: String,
    /// The contact removed or restricted (empty for `"stance"`).
    pub contact: String,
    /// Force fraction γ of a restricted polygon (0 otherwise).
    pub gamma: f64,
    /// The polygon itself.
    #[serde(flatten)]
    pub polygon: PolygonData,
}

/// A stability polygon's vertices and areas, as stored in a library and printed by the CLI (m,
/// world xy, counter-clockwise; m²).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PolygonData {
    /// Inner vertices.
    pub vertices: Vec<[f64; 2]>,
    /// Outer vertices.
    pub outer_vertices: Vec<[f64; 2]>,
    /// Inner area.
    pub area: f64,
    /// Outer area.
    pub outer_area: f64,
    /// SOCPs solved.
    pub solves: usize,
    /// Whether the precision was reached.
    pub converged: bool,
}

impl From<&polygon::StabilityPolygon> for PolygonData {
    fn from(p: &polygon::StabilityPolygon) -> Self {
        Self {
            vertices: p.vertices.iter().map(xy).collect(),
            outer_vertices: p.outer_vertices.iter().map(xy).collect(),
            area: p.area,
            outer_area: p.outer_area,
            solves: p.solves,
            converged: p.converged,
        }
    }
}

/// `stancekit.Morph`: saved correspondences (m, world xy).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MorphMsg {
    /// `"removal"` (stance polygon to P_d) or `"transition"` (stance k to k + 1).
    pub kind: String,
    /// Index of the (first) stance.
    pub stance: usize,
    /// The contact removed (empty for transitions).
    pub contact: String,
    /// a_cur, in start order.
    pub start_points: Vec<[f64; 2]>,
    /// a_tar, one per start point.
    pub target_points: Vec<[f64; 2]>,
    /// (start point, target vertex) of the assignment.
    pub pairs: Vec<[usize; 2]>,
    /// Sum of matched distances (m).
    pub cost: f64,
}

impl MorphMsg {
    /// The morph's points at κ (m, world xy): each start point moved the fraction κ of the way to
    /// its target, `a (1 − κ) + b κ`; their hull is the interpolated polygon.
    #[must_use]
    pub fn points_at(&self, kappa: f64) -> Vec<geom::Point2<f64>> {
        self.start_points
            .iter()
            .zip(&self.target_points)
            .map(|(a, b)| {
                geom::Point2::new(
                    a[0] * (1.0 - kappa) + b[0] * kappa,
                    a[1] * (1.0 - kappa) + b[1] * kappa,
                )
            })
            .collect()
    }
}

/// `stancekit.KappaGamma`: the κ-γ table of one contact of one stance.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct KappaGammaMsg {
    /// Index of the stance.
    pub stance: usize,
    /// The contact whose force is limited.
    pub contact: String,
    /// γ values.
    pub gammas: Vec<f64>,
    /// κ per γ (null where no polygon or no morph exists).
    pub kappas: Vec<Option<f64>>,
    /// Restricted areas (m², null where no equilibrium).
    pub areas: Vec<Option<f64>>,
}

fn xy(p: &geom::Point2<f64>) -> [f64; 2] {
    [p.x, p.y]
}

pub(crate) fn polygon_msg(
    stance: usize,
    kind: &str,
    contact: &str,
    gamma: f64,
    p: &polygon::StabilityPolygon,
) -> PolygonMsg {
    PolygonMsg {
        stance,
        kind: kind.to_owned(),
        contact: contact.to_owned(),
        gamma,
        polygon: PolygonData::from(p),
    }
}

pub(crate) fn morph_msg(kind: &str, stance: usize, contact: &str, m: &morph::Morph) -> MorphMsg {
    MorphMsg {
        kind: kind.to_owned(),
        stance,
        contact: contact.to_owned(),
        start_points: m.start_points().iter().map(xy).collect(),
        target_points: m.target_points().iter().map(xy).collect(),
        pairs: m.pairs().iter().map(|&(k, j)| [k, j]).collect(),
        cost: m.cost(),
    }
}

/// Every project message of one stance, in a fixed order.
pub(crate) fn stance_messages(
    index: usize,
    e: &StanceEntry,
) -> (
    StanceMsg,
    Vec<PolygonMsg>,
    Vec<MorphMsg>,
    Vec<KappaGammaMsg>,
) {
    let stance = StanceMsg {
        index,
        stance: files::StanceFile::from(&e.stance),
    };
    let mut polys = vec![polygon_msg(index, "stance", "", 0.0, &e.polygon)];
    let mut morphs = Vec::new();
    for r in &e.removals {
        if let Some((p, m)) = &r.without {
            polys.push(polygon_msg(index, "without_contact", &r.contact, 0.0, p));
            morphs.push(morph_msg("removal", index, &r.contact, m));
        }
    }
    let mut tables = Vec::new();
    for r in &e.restrictions {
        for (g, p, _) in &r.rows {
            if let Some(p) = p {
                polys.push(polygon_msg(index, "restricted", &r.contact, *g, p));
            }
        }
        tables.push(KappaGammaMsg {
            stance: index,
            contact: r.contact.clone(),
            gammas: r.rows.iter().map(|x| x.0).collect(),
            kappas: r.rows.iter().map(|x| x.2).collect(),
            areas: r
                .rows
                .iter()
                .map(|x| x.1.as_ref().map(|p| p.area))
                .collect(),
        });
    }
    (stance, polys, morphs, tables)
}

fn time(t: f64) -> Value {
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let ns = (t * 1e9).round() as u64;
    json!({"sec": ns / 1_000_000_000, "nsec": ns % 1_000_000_000})
}

fn identity_pose(z: f64) -> Value {
    json!({"position": {"x": 0.0, "y": 0.0, "z": z}, "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}})
}

fn colour(r: f64, g: f64, b: f64, a: f64) -> Value {
    json!({"r": r, "g": g, "b": b, "a": a})
}

/// A `foxglove.SceneEntity` drawing a polygon (world xy at height `z`) as a line loop and, when it
/// has an area, a filled fan of triangles.
#[must_use]
pub fn polygon_entity(t: f64, id: &str, vertices: &[[f64; 2]], z: f64, rgb: [f64; 3]) -> Value {
    let points: Vec<Value> = vertices
        .iter()
        .map(|v| json!({"x": v[0], "y": v[1], "z": 0.0}))
        .collect();
    let mut triangles = Vec::new();
    if vertices.len() >= 3 {
        let mut tri_points = Vec::new();
        for i in 1..vertices.len() - 1 {
            for k in [0, i, i + 1] {
                tri_points.push(points[k].clone());
            }
        }
        triangles.push(json!({
            "pose": identity_pose(z), "points": tri_points, "color": colour(rgb[0], rgb[1], rgb[2], 0.25),
            "colors": [], "indices": []
        }));
    }
    json!({
        "timestamp": time(t), "frame_id": "world", "id": id, "lifetime": {"sec": 0, "nsec": 0},
        "frame_locked": false, "metadata": [], "arrows": [], "cubes": [], "spheres": [], "cylinders": [],
        "lines": [{
            "type": 1, "pose": identity_pose(z), "thickness": 0.01, "scale_invariant": false, "points": points,
            "color": colour(rgb[0], rgb[1], rgb[2], 1.0), "colors": [], "indices": []
        }],
        "triangles": triangles, "texts": [], "models": []
    })
}

/// `foxglove.SceneUpdate` with the given entities and no deletions.
#[must_use]
pub fn scene_update(entities: &[Value]) -> Value {
    json!({"deletions": [], "entities": entities})
}

/// `foxglove.PosesInFrame` of a stance's contact points (orientation: identity; the normals are
/// in the stance message).
pub(crate) fn contact_poses(t: f64, s: &StanceMsg) -> Value {
    let poses: Vec<Value> = s
        .stance
        .contacts
        .iter()
        .flat_map(|c| c.points.iter())
        .map(|p| json!({"position": {"x": p[0], "y": p[1], "z": p[2]}, "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}}))
        .collect();
    json!({"timestamp": time(t), "frame_id": "world", "poses": poses})
}

/// `foxglove.FrameTransforms` placing one frame per contact (at the mean of its points) in `world`.
pub(crate) fn contact_frames(t: f64, s: &StanceMsg) -> Value {
    let transforms: Vec<Value> = s
        .stance
        .contacts
        .iter()
        .map(|c| {
            #[allow(clippy::cast_precision_loss)]
            let n = c.points.len().max(1) as f64;
            let mean = |k: usize| c.points.iter().map(|p| p[k]).sum::<f64>() / n;
            json!({
                "timestamp": time(t), "parent_frame_id": "world", "child_frame_id": c.name,
                "translation": {"x": mean(0), "y": mean(1), "z": mean(2)},
                "rotation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}
            })
        })
        .collect();
    json!({"transforms": transforms})
}

/// A `foxglove.SceneUpdate` of a stance's contacts as patches in 3D (world): each contact's
/// points grouped by normal (a gripper's two jaws are two patches), each group drawn as the loop
/// of its points ordered around their centroid in the plane across its normal, filled, with the
/// normal as a 5 cm line from the centroid.
pub(crate) fn contact_patches(t: f64, s: &StanceMsg) -> Value {
    let entities: Vec<Value> = s
        .stance
        .contacts
        .iter()
        .map(|c| {
            let normals: Vec<[f64; 3]> = c.normals.clone().unwrap_or_else(|| {
                vec![c.normal.unwrap_or([0.0, 0.0, 1.0]); c.points.len()]
            });
            let mut groups: Vec<([f64; 3], Vec<[f64; 3]>)> = Vec::new();
            for (p, n) in c.points.iter().zip(&normals) {
                let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
                let n = if len > 0.0 && len.is_finite() {
                    [n[0] / len, n[1] / len, n[2] / len]
                } else {
                    [0.0, 0.0, 1.0]
                };
                match groups.iter_mut().find(|(m, _)| {
                    (m[0] * n[0] + m[1] * n[1] + m[2] * n[2]) > 1.0 - 1e-9
                }) {
                    Some((_, pts)) => pts.push(*p),
                    None => groups.push((n, vec![*p])),
                }
            }
            let mut lines = Vec::new();
            let mut triangles = Vec::new();
            for (n, pts) in &groups {
                #[allow(clippy::cast_precision_loss)]
                let k = pts.len() as f64;
                let centre: [f64; 3] =
                    std::array::from_fn(|a| pts.iter().map(|p| p[a]).sum::<f64>() / k);
                // An in-plane basis (u, v) across n.
                let n3 = geom::Vector3::new(n[0], n[1], n[2]);
                let (u, v) = geom::tangent_basis(&n3);
                let mut ordered: Vec<(f64, [f64; 3])> = pts
                    .iter()
                    .map(|p| {
                        let d = geom::Vector3::new(
                            p[0] - centre[0],
                            p[1] - centre[1],
                            p[2] - centre[2],
                        );
                        (d.dot(&v).atan2(d.dot(&u)), *p)
                    })
                    .collect();
                ordered.sort_by(|a, b| a.0.total_cmp(&b.0));
                let point = |p: &[f64; 3]| json!({"x": p[0], "y": p[1], "z": p[2]});
                let loop_points: Vec<Value> = ordered.iter().map(|(_, p)| point(p)).collect();
                lines.push(json!({
                    "type": 1, "pose": identity_pose(0.0), "thickness": 0.005, "scale_invariant": false,
                    "points": loop_points, "color": colour(0.95, 0.6, 0.1, 1.0), "colors": [], "indices": []
                }));
                let tip = [
                    centre[0] + 0.05 * n[0],
                    centre[1] + 0.05 * n[1],
                    centre[2] + 0.05 * n[2],
                ];
                lines.push(json!({
                    "type": 0, "pose": identity_pose(0.0), "thickness": 0.004, "scale_invariant": false,
                    "points": [point(&centre), point(&tip)], "color": colour(0.95, 0.6, 0.1, 1.0),
                    "colors": [], "indices": []
                }));
                if ordered.len() >= 3 {
                    let mut fan = Vec::new();
                    for i in 1..ordered.len() - 1 {
                        for j in [0, i, i + 1] {
                            fan.push(point(&ordered[j].1));
                        }
                    }
                    triangles.push(json!({
                        "pose": identity_pose(0.0), "points": fan, "color": colour(0.95, 0.6, 0.1, 0.35),
                        "colors": [], "indices": []
                    }));
                }
            }
            json!({
                "timestamp": time(t), "frame_id": "world", "id": format!("contact/{}", c.name),
                "lifetime": {"sec": 0, "nsec": 0}, "frame_locked": false, "metadata": [],
                "arrows": [], "cubes": [], "spheres": [], "cylinders": [], "lines": lines,
                "triangles": triangles, "texts": [], "models": []
            })
        })
        .collect();
    // Contacts of the previous stance that this one no longer has are removed.
    json!({"deletions": [{"timestamp": time(t), "type": 1, "id": ""}], "entities": entities})
}

/// Number of frames of each animated transition (one second per transition).
pub(crate) const MORPH_FRAMES: u32 = 10;

/// The view messages of stance `index` (at its time) and of the transition that starts there
/// (animated over the next second), in time order: (time s, topic, JSON).
pub(crate) fn view_messages(r: &crate::Records, index: usize) -> Vec<(f64, &'static str, Value)> {
    let mut out = Vec::new();
    for s in r.stances.iter().filter(|s| s.index == index) {
        #[allow(clippy::cast_precision_loss)]
        let t = s.index as f64;
        let mut entities = Vec::new();
        for p in r.polygons.iter().filter(|p| p.stance == s.index) {
            match p.kind.as_str() {
                "stance" => {
                    entities.push(polygon_entity(
                        t,
                        "polygon",
                        &p.polygon.vertices,
                        0.0,
                        [0.12, 0.47, 0.71],
                    ));
                    entities.push(polygon_entity(
                        t,
                        "outer",
                        &p.polygon.outer_vertices,
                        0.001,
                        [0.5, 0.5, 0.5],
                    ));
                }
                "without_contact" => {
                    entities.push(polygon_entity(
                        t,
                        &format!("without_{}", p.contact),
                        &p.polygon.vertices,
                        0.002,
                        [0.84, 0.15, 0.16],
                    ));
                }
                _ => {}
            }
        }
        out.push((t, "/view/polygons", scene_update(&entities)));
        out.push((t, "/view/contacts", contact_poses(t, s)));
        out.push((t, "/view/contact_patches", contact_patches(t, s)));
        out.push((t, "/tf", contact_frames(t, s)));
    }
    for m in r
        .morphs
        .iter()
        .filter(|m| m.kind == "transition" && m.stance == index)
    {
        for f in 0..MORPH_FRAMES {
            let kappa = f64::from(f) / f64::from(MORPH_FRAMES);
            #[allow(clippy::cast_precision_loss)]
            let t = m.stance as f64 + kappa;
            let pts = m.points_at(kappa);
            let v: Vec<[f64; 2]> = geom::hull_points(&pts, 1e-12).iter().map(xy).collect();
            out.push((
                t,
                "/view/morph",
                scene_update(&[polygon_entity(t, "morph", &v, 0.003, [0.17, 0.63, 0.17])]),
            ));
        }
    }
    out.sort_by(|a, b| a.0.total_cmp(&b.0));
    out
}
