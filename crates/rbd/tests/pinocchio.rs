//! Against Pinocchio: reference files written by `tests/pinocchio/reference.py` (Pinocchio 4.1
//! from PyPI). The README's test command regenerates them, Talos included, into the folder named
//! by `STANCEKIT_PINOCCHIO_DIR`; without it, the committed `tests/golden/pinocchio/` (the
//! project's humanoid) is used. Joints are matched by name, not position.

use std::path::{Path, PathBuf};

use rbd::{Data, Model};
use serde_json::Value;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn reference_dir() -> PathBuf {
    match std::env::var_os("STANCEKIT_PINOCCHIO_DIR") {
        Some(d) => PathBuf::from(d),
        None => root().join("tests/golden/pinocchio"),
    }
}

fn floats(v: &Value) -> Vec<f64> {
    match v {
        Value::Array(a) => a.iter().flat_map(floats).collect(),
        Value::Number(n) => vec![n.as_f64().unwrap()],
        other => panic!("not a number: {other}"),
    }
}

/// Largest |x − ref| / (1 + max |ref|) over a quantity.
fn rel_err(x: &[f64], r: &[f64]) -> f64 {
    assert_eq!(x.len(), r.len());
    let scale = 1.0 + r.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    x.iter()
        .zip(r)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max)
        / scale
}

#[test]
fn matches_pinocchio_on_every_reference_robot() {
    let dir = reference_dir();
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    files.sort();
    assert!(!files.is_empty(), "no reference in {}", dir.display());
    let mut total = 0;
    for file in files {
        let r: Value = serde_json::from_str(&std::fs::read_to_string(&file).unwrap()).unwrap();
        let urdf = PathBuf::from(r["urdf"].as_str().unwrap());
        let urdf = if urdf.is_absolute() {
            urdf
        } else {
            root().join(urdf)
        };
        let floating = r["floating_base"].as_bool().unwrap_or(true);
        let model = Model::from_urdf_file(&urdf, floating).unwrap();
        let mut data = Data::new(&model);
        assert!((model.mass() - r["mass"].as_f64().unwrap()).abs() < 1e-9 * model.mass());
        // Index maps from Pinocchio's q and v to ours, by joint name.
        let (mut map_q, mut map_v) = (vec![usize::MAX; model.nq], vec![usize::MAX; model.nv]);
        for j in r["joints"].as_array().unwrap() {
            let ours = &model.joints[model
                .joint_id(j["name"].as_str().unwrap())
                .expect("joint by name")];
            let (iq, iv) = (
                usize::try_from(j["idx_q"].as_u64().unwrap()).unwrap(),
                usize::try_from(j["idx_v"].as_u64().unwrap()).unwrap(),
            );
            for k in 0..ours.nq {
                map_q[ours.idx_q + k] = iq + k;
            }
            for k in 0..ours.nv {
                map_v[ours.idx_v + k] = iv + k;
            }
        }
        let pick = |src: &[f64], map: &[usize]| map.iter().map(|&i| src[i]).collect::<Vec<f64>>();
        // A matrix with v-indexed columns (and rows, for M) in Pinocchio's order, into ours.
        let reorder_cols = |m: &[f64], rows: usize, nv: usize, map: &[usize]| {
            (0..rows)
                .flat_map(|i| map.iter().map(move |&c| m[i * nv + c]))
                .collect::<Vec<f64>>()
        };
        let mut worst = 0.0f64;
        let samples = r["samples"].as_array().unwrap();
        for s in samples {
            let q = pick(&floats(&s["q"]), &map_q);
            let v = pick(&floats(&s["v"]), &map_v);
            let a = pick(&floats(&s["a"]), &map_v);
            let nv = model.nv;
            let mut check = |what: &str, x: &[f64], reference: &[f64]| {
                let e = rel_err(x, reference);
                assert!(e < 1e-9, "{}: {what}: relative error {e:e}", r["robot"]);
                worst = worst.max(e);
            };
            let com = rbd::com(&model, &mut data, &q).unwrap();
            check("com", com.as_slice(), &floats(&s["com"]));
            let jc = rbd::com_jacobian(&model, &mut data, &q).unwrap();
            let jc_rows: Vec<f64> = (0..3)
                .flat_map(|i| (0..nv).map(move |c| (i, c)))
                .map(|(i, c)| jc[(i, c)])
                .collect();
            check(
                "com_jacobian",
                &jc_rows,
                &reorder_cols(&floats(&s["com_jacobian"]), 3, nv, &map_v),
            );
            let cd = rbd::com_drift(&model, &mut data, &q, &v).unwrap();
            check("com_drift", cd.as_slice(), &floats(&s["com_drift"]));
            let m = rbd::crba(&model, &mut data, &q).unwrap();
            let m_ref = floats(&s["mass_matrix"]);
            let m_ours: Vec<f64> = (0..nv)
                .flat_map(|i| (0..nv).map(move |c| (i, c)))
                .map(|(i, c)| m[(i, c)])
                .collect();
            let m_ref_ours: Vec<f64> = (0..nv)
                .flat_map(|i| (0..nv).map(move |c| (i, c)))
                .map(|(i, c)| m_ref[map_v[i] * nv + map_v[c]])
                .collect();
            check("mass_matrix", &m_ours, &m_ref_ours);
            let nle = rbd::nonlinear_effects(&model, &mut data, &q, &v)
                .unwrap()
                .clone();
            check(
                "nonlinear_effects",
                nle.as_slice(),
                &pick(&floats(&s["nonlinear_effects"]), &map_v),
            );
            let g = rbd::generalized_gravity(&model, &mut data, &q)
                .unwrap()
                .clone();
            check(
                "gravity",
                g.as_slice(),
                &pick(&floats(&s["gravity"]), &map_v),
            );
            let tau = rbd::rnea(&model, &mut data, &q, &v, &a).unwrap().clone();
            check("rnea", tau.as_slice(), &pick(&floats(&s["rnea"]), &map_v));
            rbd::update_all(&model, &mut data, &q, &v).unwrap();
            let mut ag = nalgebra::DMatrix::zeros(6, nv);
            rbd::read::centroidal_momentum_matrix(&model, &data, &mut ag).unwrap();
            let ag_rows: Vec<f64> = (0..6)
                .flat_map(|i| (0..nv).map(move |c| (i, c)))
                .map(|(i, c)| ag[(i, c)])
                .collect();
            check(
                "centroidal momentum matrix",
                &ag_rows,
                &reorder_cols(&floats(&s["centroidal_map"]), 6, nv, &map_v),
            );
            if s.get("centroidal_drift").is_some() {
                let dh = rbd::read::centroidal_momentum_drift(&model, &data).unwrap();
                check(
                    "centroidal momentum drift",
                    dh.as_slice(),
                    &floats(&s["centroidal_drift"]),
                );
            }
            for f in r["frames"].as_array().unwrap() {
                let name = f.as_str().unwrap();
                let fr = &s["frames"][name];
                let id = model.frame_id(name).expect("frame by name");
                rbd::forward_kinematics(&model, &mut data, &q).unwrap();
                let placement = rbd::frame_placement(&model, &data, id);
                check(
                    "frame translation",
                    placement.translation.as_slice(),
                    &floats(&fr["translation"]),
                );
                let rot: Vec<f64> = (0..3)
                    .flat_map(|i| (0..3).map(move |c| (i, c)))
                    .map(|(i, c)| placement.rotation[(i, c)])
                    .collect();
                check("frame rotation", &rot, &floats(&fr["rotation"]));
                let j = rbd::frame_jacobian(&model, &mut data, &q, id).unwrap();
                let j_rows: Vec<f64> = (0..6)
                    .flat_map(|i| (0..nv).map(move |c| (i, c)))
                    .map(|(i, c)| j[(i, c)])
                    .collect();
                check(
                    "frame jacobian",
                    &j_rows,
                    &reorder_cols(&floats(&fr["jacobian"]), 6, nv, &map_v),
                );
                let d = rbd::frame_drift(&model, &mut data, &q, &v, id).unwrap();
                check("frame drift", d.as_slice(), &floats(&fr["drift"]));
            }
        }
        total += samples.len();
        eprintln!(
            "{}: {} configurations, worst relative error {worst:.2e}",
            r["robot"],
            samples.len()
        );
    }
    assert!(total > 0);
}
