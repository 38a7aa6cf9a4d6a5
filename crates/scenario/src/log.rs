//! The MCAP log of a run: JSON messages with JSON Schemas (the project's own types and Foxglove's
//! `SceneUpdate` for the polygon at κ(t)), zstd chunks, the scenario file and the URDF attached.
//! Written to a temporary file and renamed, also for a failed run.
//!
//! Channels: `/stancekit/joint_states` (`stancekit.JointState`: names, position rad, velocity
//! rad/s, effort N m of the servos; the base as q's first 7 entries), `/stancekit/com`
//! (`stancekit.Com`: simulated and reference CoM, m, world), `/stancekit/contact_forces`
//! (`stancekit.ContactForces`: normal forces, N, measured and commanded, and whether each
//! contact is active), `/stancekit/kappa` (`stancekit.Kappa`: κ, phase, CoM row slack m/s, CoM
//! depth in the polygon m), `/stancekit/polygon` (`stancekit.RunPolygon`: vertices at κ),
//! `/view/polygon` (`foxglove.SceneUpdate`), `/stancekit/events` (`stancekit.Event`).

use std::collections::BTreeMap;
use std::io::BufWriter;
use std::path::Path;

use serde_json::{json, Value};

use crate::{Run, Scenario, ScenarioError};

fn schema(title: &str, fields: &[&str]) -> String {
    let props: serde_json::Map<String, Value> = fields
        .iter()
        .map(|k| ((*k).to_owned(), json!({})))
        .collect();
    json!({"title": title, "type": "object", "properties": props, "required": fields,
           "$comment": "stancekit simulation log, format version 1: see crates/scenario/src/log.rs"})
    .to_string()
}

fn finite(v: &[f64]) -> Vec<Option<f64>> {
    v.iter().map(|x| x.is_finite().then_some(*x)).collect()
}

/// Writes the run's log to `path` (atomically).
///
/// # Errors
/// [`ScenarioError::Write`] if the folder is not writable.
pub fn write_mcap(run: &Run, scenario: &Scenario, path: &Path) -> Result<(), ScenarioError> {
    let err = |e: &dyn std::fmt::Display| ScenarioError::Write {
        path: path.to_owned(),
        message: e.to_string(),
    };
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_owned(),
        _ => std::path::PathBuf::from("."),
    };
    let tmp = tempfile::NamedTempFile::new_in(&dir).map_err(|e| err(&e))?;
    write_to(run, scenario, BufWriter::new(tmp.as_file())).map_err(|e| err(&e))?;
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        tmp.as_file()
            .set_permissions(std::fs::Permissions::from_mode(0o644))
            .map_err(|e| err(&e))?;
    }
    tmp.as_file().sync_all().map_err(|e| err(&e))?;
    tmp.persist(path).map_err(|e| err(&e.error))?;
    Ok(())
}

#[allow(clippy::too_many_lines)]
fn write_to<W: std::io::Write + std::io::Seek>(
    run: &Run,
    sc: &Scenario,
    w: W,
) -> Result<(), Box<dyn std::error::Error>> {
    let options = mcap::WriteOptions::new()
        .compression(Some(mcap::Compression::Zstd))
        .profile("")
        .library(format!("stancekit {}", env!("CARGO_PKG_VERSION")));
    let mut writer = options.create(w)?;
    let mut ids: BTreeMap<&str, u16> = BTreeMap::new();
    let own: [(&str, &str, &[&str]); 6] = [
        (
            "/stancekit/joint_states",
            "stancekit.JointState",
            &["t", "names", "position", "velocity", "effort", "reference"],
        ),
        (
            "/stancekit/com",
            "stancekit.Com",
            &["t", "com", "com_reference"],
        ),
        (
            "/stancekit/contact_forces",
            "stancekit.ContactForces",
            &["t", "names", "measured", "commanded", "active"],
        ),
        (
            "/stancekit/kappa",
            "stancekit.Kappa",
            &[
                "t",
                "kappa",
                "phase",
                "phase_name",
                "slack",
                "depth",
                "depth_reference",
            ],
        ),
        (
            "/stancekit/polygon",
            "stancekit.RunPolygon",
            &["t", "kappa", "vertices"],
        ),
        ("/stancekit/events", "stancekit.Event", &["t", "text"]),
    ];
    for (topic, name, fields) in own {
        let sid = writer.add_schema(name, "jsonschema", schema(name, fields).as_bytes())?;
        ids.insert(
            topic,
            writer.add_channel(sid, topic, "json", &BTreeMap::new())?,
        );
    }
    let (scene_name, scene_schema) = library::foxglove::SCHEMAS[0];
    let sid = writer.add_schema(scene_name, "jsonschema", scene_schema.as_bytes())?;
    ids.insert(
        "/view/polygon",
        writer.add_channel(sid, "/view/polygon", "json", &BTreeMap::new())?,
    );

    let mut meta: BTreeMap<String, String> = BTreeMap::new();
    meta.insert("format_version".into(), "1".into());
    meta.insert("generator".into(), "stancekit".into());
    meta.insert("generator_version".into(), env!("CARGO_PKG_VERSION").into());
    meta.insert("kind".into(), "simulation".into());
    meta.insert("scenario".into(), run.name.clone());
    meta.insert("units".into(), "SI: m, kg, N, N m, s, rad".into());
    meta.insert(
        "frame".into(),
        "world, z up, gravity along -z; q and v in Pinocchio's conventions".into(),
    );
    meta.insert("mass".into(), format!("{}", run.mass));
    meta.insert("gravity".into(), format!("{}", run.gravity));
    meta.insert("control_dt".into(), format!("{}", run.control_dt));
    meta.insert("physics_dt".into(), format!("{}", run.physics_dt));
    meta.insert(
        "result".into(),
        run.failure.clone().unwrap_or_else(|| "completed".into()),
    );
    writer.write_metadata(&mcap::records::Metadata {
        name: "stancekit".into(),
        metadata: meta,
    })?;

    let names: Vec<String> = sc
        .model
        .joints
        .iter()
        .skip(1)
        .map(|j| j.name.clone())
        .collect();
    let mut seq = 0u32;
    let mut put = |writer: &mut mcap::Writer<W>,
                   topic: &str,
                   t: f64,
                   v: &Value|
     -> Result<(), Box<dyn std::error::Error>> {
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let ns = (t * 1e9).round() as u64;
        seq += 1;
        let header = mcap::records::MessageHeader {
            channel_id: ids[topic],
            sequence: seq,
            log_time: ns,
            publish_time: ns,
        };
        writer.write_to_known_channel(&header, &serde_json::to_vec(v)?)?;
        Ok(())
    };
    let mut events = run.events.iter().peekable();
    for s in &run.samples {
        while let Some(e) = events.next_if(|e| e.t <= s.t) {
            put(
                &mut writer,
                "/stancekit/events",
                e.t,
                &json!({"t": e.t, "text": e.text}),
            )?;
        }
        put(
            &mut writer,
            "/stancekit/joint_states",
            s.t,
            &json!({
                "t": s.t, "names": names, "position": finite(&s.q), "velocity": finite(&s.v), "effort": finite(&s.tau), "reference": finite(&s.q_ref)
            }),
        )?;
        put(
            &mut writer,
            "/stancekit/com",
            s.t,
            &json!({"t": s.t, "com": finite(&s.com), "com_reference": finite(&s.com_ref)}),
        )?;
        put(
            &mut writer,
            "/stancekit/contact_forces",
            s.t,
            &json!({
                "t": s.t, "names": run.contacts, "measured": finite(&s.measured), "commanded": finite(&s.commanded), "active": s.active
            }),
        )?;
        put(
            &mut writer,
            "/stancekit/kappa",
            s.t,
            &json!({
                "t": s.t, "kappa": s.kappa, "phase": s.phase, "phase_name": run.phase_names[s.phase], "slack": s.slack,
                "depth": s.depth.is_finite().then_some(s.depth), "depth_reference": s.depth_ref.is_finite().then_some(s.depth_ref)
            }),
        )?;
        put(
            &mut writer,
            "/stancekit/polygon",
            s.t,
            &json!({"t": s.t, "kappa": s.kappa, "vertices": s.polygon}),
        )?;
        let entity =
            library::foxglove::polygon_entity(s.t, "polygon", &s.polygon, 0.0, [0.2, 0.4, 0.9]);
        put(
            &mut writer,
            "/view/polygon",
            s.t,
            &library::foxglove::scene_update(&[entity]),
        )?;
    }
    for e in events {
        put(
            &mut writer,
            "/stancekit/events",
            e.t,
            &json!({"t": e.t, "text": e.text}),
        )?;
    }
    if let Some(fail) = &run.failure {
        let t = run.samples.last().map_or(0.0, |s| s.t);
        put(
            &mut writer,
            "/stancekit/events",
            t,
            &json!({"t": t, "text": format!("run stopped: {fail}")}),
        )?;
    }
    let file_name = |p: &Path| {
        p.file_name().map_or_else(
            || p.display().to_string(),
            |n| n.to_string_lossy().into_owned(),
        )
    };
    writer.attach(&mcap::Attachment {
        log_time: 0,
        create_time: 0,
        name: file_name(&sc.path),
        media_type: if sc.path.extension().is_some_and(|e| e == "json") {
            "application/json".into()
        } else {
            "application/toml".into()
        },
        data: std::borrow::Cow::Borrowed(&sc.bytes),
    })?;
    writer.attach(&mcap::Attachment {
        log_time: 0,
        create_time: 0,
        name: file_name(&sc.robot.0),
        media_type: "application/xml".into(),
        data: std::borrow::Cow::Borrowed(&sc.robot.1),
    })?;
    writer.finish()?;
    Ok(())
}
