//! Scenario files (TOML or JSON): the robot, the environment, the contacts the robot starts in, and
//! the phases to run. Errors name the file, the line (TOML), the field and what was wrong, as for
//! stance files.

use std::path::{Path, PathBuf};

use nalgebra::{Matrix3, Rotation3, Vector3};
use serde::Deserialize;

use crate::ScenarioError;

/// The file's structure.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioFile {
    /// Name of the run.
    pub name: String,
    /// What it shows (free text).
    #[serde(default)]
    pub description: String,
    /// URDF path, relative to the scenario file.
    pub robot: String,
    /// Simulation settings.
    #[serde(default)]
    pub simulation: SimulationFile,
    /// Controller settings.
    #[serde(default)]
    pub controller: ControllerFile,
    /// Fixed solids.
    #[serde(default)]
    pub environment: Vec<SolidFile>,
    /// Contacts the robot can make (all active at the start unless `initially_active = false`).
    pub contacts: Vec<ContactFile>,
    /// Initial configuration.
    #[serde(default)]
    pub initial: InitialFile,
    /// What happens, in order.
    pub phases: Vec<PhaseFile>,
}

/// `[simulation]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimulationFile {
    /// Physics step (s).
    pub physics_dt: f64,
    /// Control period (s): the controller runs every `control_dt`, a whole multiple of `physics_dt`.
    pub control_dt: f64,
    /// Servo stiffness of every joint (N m/rad).
    pub kp: f64,
    /// Servo damping of every joint (N m s/rad).
    pub kd: f64,
    /// Links whose collision shapes are off (e.g. gripper fingers hanging below a palm contact).
    pub no_collision: Vec<String>,
    /// Time (s) spent at the start settling on the contacts before the first phase.
    pub settle: f64,
    /// Adds the controller's joint torques τ to the servos' PD torques. Without it a stiff
    /// position-controlled robot standing on several contacts keeps the force distribution its
    /// servos' compliance sets, whatever the controller asks (see the crate's README).
    pub feedforward: bool,
    /// rapier's solver iterations per physics step.
    pub solver_iterations: usize,
    /// How the robot is driven: `"position"` (default: joint PD servos towards the controller's
    /// q_des and v_des, plus its τ when `feedforward`, as a position-controlled robot like HRP-2)
    /// or `"torque"` (the controller's τ alone, clamped to the URDF's efforts, on the measured
    /// state: `kp`, `kd`, `feedforward`, `state` and `reference_feedback` are then unused).
    pub control: String,
    /// What the controller's state is each period: `"reference"` (default: its own integrated q
    /// and v, as a position-controlled robot like HRP-2 runs it) or `"measured"` (the simulated q
    /// and v, as encoders and a perfect base estimator would give them). With the measured state
    /// the 5 ms loop delay excites the light joints (wrists, grippers) until a velocity damper's
    /// row becomes infeasible in these scenarios: kept for experiments, not the default.
    pub state: String,
    /// With the reference state: the fraction (per control period, in [0, 1)) of the gap to the
    /// measured state the reference closes, so servo errors do not accumulate into internal
    /// forces between contacts (0: pure open loop).
    pub reference_feedback: f64,
}

impl Default for SimulationFile {
    fn default() -> Self {
        Self {
            physics_dt: 0.001,
            control_dt: 0.005,
            kp: 3000.0,
            kd: 30.0,
            no_collision: Vec::new(),
            settle: 0.5,
            feedforward: true,
            solver_iterations: 4,
            control: "position".into(),
            state: "reference".into(),
            reference_feedback: 0.1,
        }
    }
}

/// `[controller]`: overrides of the controller's defaults.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerFile {
    /// Interaction distance δ_i of the CoM rows (m).
    pub delta_i: Option<f64>,
    /// Safety distance δ_s (m).
    pub delta_s: Option<f64>,
    /// Damper gain ξ (m/s).
    pub xi: Option<f64>,
    /// CoM task stiffness (1/s²).
    pub com_stiffness: Option<f64>,
    /// CoM task weight (the posture task's is 1).
    pub com_weight: Option<f64>,
    /// Polygon precision (m²) of the stability polygons computed for the phases.
    pub polygon_precision: Option<f64>,
    /// Position gain kp (1/s²) of every contact's non-sliding rows (default 0).
    pub contact_kp: Option<f64>,
    /// Velocity gain kd (1/s) of every contact's non-sliding rows (default 20).
    pub contact_kd: Option<f64>,
    /// Weight of the regularisation of the change of the contact forces between periods
    /// (`wbc::task::ForceChangeTask`; default 0: off).
    pub force_change_weight: Option<f64>,
    /// Weight of the regularisation of the contact points' tangential forces
    /// (`wbc::task::TangentialForceTask`; default 0: off).
    pub tangential_weight: Option<f64>,
    /// Weight of the λ regularisation (per generator, forces in units of m g; default 1e-6).
    pub lambda_weight: Option<f64>,
    /// κ(t) of every morph: `"trapezoidal"` (default: speeds up over the first quarter of the
    /// phase, slows down over the last) or `"linear"`.
    pub kappa_profile: Option<String>,
    /// Where each phase's polygon puts the contacts already touching: `"nominal"` (default: the
    /// file's placements) or `"measured"` (where the robot's frames are at the phase's start,
    /// computed inside that control period).
    pub polygon_placements: Option<String>,
    /// Contacts held by a task of this weight instead of equality rows (`wbc::Settings::
    /// contact_weight`; default: rows).
    pub contact_weight: Option<f64>,
}

/// One fixed solid.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SolidFile {
    /// Name.
    pub name: String,
    /// `box`, `cylinder` (axis z of its frame) or `sphere`.
    pub shape: String,
    /// Box edge lengths (m).
    #[serde(default, deserialize_with = "files::exact::option")]
    pub size: Option<[f64; 3]>,
    /// Cylinder or sphere radius (m).
    pub radius: Option<f64>,
    /// Cylinder length (m).
    pub length: Option<f64>,
    /// Centre (m, world).
    #[serde(deserialize_with = "files::exact::array")]
    pub position: [f64; 3],
    /// Orientation, roll pitch yaw (rad, URDF's convention).
    #[serde(default, deserialize_with = "files::exact::array")]
    pub rpy: [f64; 3],
    /// Coulomb friction μ.
    pub friction: f64,
}

/// One contact: a rectangle of a robot frame, placed in the world at the start.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactFile {
    /// Name.
    pub name: String,
    /// The robot frame (URDF link) whose xy rectangle touches.
    pub frame: String,
    /// Rectangle length (x) and width (y) in the frame (m), centred on its origin.
    #[serde(deserialize_with = "files::exact::array")]
    pub size: [f64; 2],
    /// Coulomb friction μ used by the controller and the polygons.
    pub friction: f64,
    /// World position of the frame at the start (m).
    #[serde(deserialize_with = "files::exact::array")]
    pub position: [f64; 3],
    /// World orientation of the frame at the start, roll pitch yaw (rad).
    #[serde(default, deserialize_with = "files::exact::array")]
    pub rpy: [f64; 3],
    /// Whether the robot starts on it.
    #[serde(default = "yes")]
    pub initially_active: bool,
    /// This contact's non-sliding position gain kp (1/s²), over `[controller] contact_kp`.
    pub kp: Option<f64>,
    /// This contact's velocity gain kd (1/s), over `[controller] contact_kd`.
    pub kd: Option<f64>,
}

fn yes() -> bool {
    true
}

/// `[initial]`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitialFile {
    /// Horizontal CoM position (m, world) the initial posture puts the CoM over.
    #[serde(default, deserialize_with = "files::exact::option")]
    pub com: Option<[f64; 2]>,
    /// Joint values (rad) of the starting guess, by joint name (others at 0).
    #[serde(default)]
    pub posture: std::collections::BTreeMap<String, f64>,
    /// Base position of the starting guess (m, world).
    #[serde(default, deserialize_with = "files::exact::option")]
    pub base: Option<[f64; 3]>,
}

/// One phase.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PhaseFile {
    /// `remove` (morph to the polygon without `contact`, then drop it), `add` (make it active
    /// and morph to the polygon with it), `lift` (move the inactive contact's frame up by
    /// `height`), `move` (swing its frame to the inactive contact's placement, arc `height`),
    /// `establish` (approach the inactive contact's placement and press on it with `force` by
    /// the impedance force task of eqs. 10-11), `hold`.
    pub action: String,
    /// The contact it concerns (all but `hold`).
    pub contact: Option<String>,
    /// Duration (s).
    pub duration: f64,
    /// `remove` only: the section VI force law f ≤ m g (1 − κ) on the contact.
    #[serde(default)]
    pub force_law: bool,
    /// `remove` only: morph only to this fraction of the way (κ ≤ fraction < 1 keeps the contact,
    /// its force limited: the paper's section V force control).
    pub fraction: Option<f64>,
    /// `lift`: height (m); `move`: the swing's apex above the straight path (m); `establish`:
    /// the approach's stand-off above the surface before pressing (m).
    pub height: Option<f64>,
    /// `establish` only: the normal force (N) the impedance task presses with.
    pub force: Option<f64>,
}

/// A validated scenario: the file's content in the types the run uses, the robot loaded.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// The file it came from.
    pub path: PathBuf,
    /// The file's bytes (attached to the log).
    pub bytes: Vec<u8>,
    /// The parsed file.
    pub file: ScenarioFile,
    /// The robot (floating base).
    pub model: rbd::Model,
    /// The URDF's path and bytes.
    pub robot: (PathBuf, Vec<u8>),
}

/// World rotation of roll, pitch, yaw (URDF: R = Rz(yaw) Ry(pitch) Rx(roll)).
#[must_use]
pub fn rpy(r: &[f64; 3]) -> Matrix3<f64> {
    Rotation3::from_euler_angles(r[0], r[1], r[2]).into_inner()
}

/// The world vector of a `[x, y, z]`.
#[must_use]
pub fn v3(a: &[f64; 3]) -> Vector3<f64> {
    Vector3::new(a[0], a[1], a[2])
}

impl Scenario {
    /// The run's length (s): the settling, then every phase.
    #[must_use]
    pub fn duration(&self) -> f64 {
        self.file.simulation.settle + self.file.phases.iter().map(|p| p.duration).sum::<f64>()
    }

    /// Reads and validates a scenario file and loads its robot.
    ///
    /// # Errors
    /// [`ScenarioError`] naming the file, the line, the field and the problem.
    pub fn read(path: &Path) -> Result<Self, ScenarioError> {
        let bytes = files::read_bytes(path)?;
        Self::from_bytes(path, bytes)
    }

    /// A scenario from the bytes of a file named `path` (its format, its name in errors, the base
    /// of the robot's relative path).
    ///
    /// # Errors
    /// As [`Scenario::read`].
    pub fn from_bytes(path: &Path, bytes: Vec<u8>) -> Result<Self, ScenarioError> {
        let format = files::Format::from_path(path)?;
        let text = std::str::from_utf8(&bytes).map_err(|e| files::FileError::Parse {
            path: path.to_owned(),
            line: None,
            field: String::new(),
            message: format!("not UTF-8 text: {e}"),
        })?;
        let file: ScenarioFile = files::parse(text, format, path)?;
        let invalid = |field: String, message: String| ScenarioError::Invalid {
            path: path.to_owned(),
            line: if format == files::Format::Toml {
                files::toml_field_line(text, &field)
            } else {
                None
            },
            field,
            message,
        };
        validate(&file, &invalid)?;
        let robot_path = path.parent().unwrap_or(Path::new(".")).join(&file.robot);
        let robot_bytes = files::read_bytes(&robot_path)
            .map_err(|e| invalid("robot".into(), format!("cannot read {e}")))?;
        let urdf = String::from_utf8_lossy(&robot_bytes);
        let model = rbd::Model::from_urdf_str(&urdf, true, &robot_path.display().to_string())?;
        for (i, c) in file.contacts.iter().enumerate() {
            if model.frame_id(&c.frame).is_none() {
                return Err(invalid(
                    format!("contacts[{i}].frame"),
                    format!("the robot has no frame {:?}", c.frame),
                ));
            }
        }
        for (i, l) in file.simulation.no_collision.iter().enumerate() {
            if model.link(l).is_none() {
                return Err(invalid(
                    format!("simulation.no_collision[{i}]"),
                    format!("the robot has no link {l:?}"),
                ));
            }
        }
        for name in file.initial.posture.keys() {
            if model.joint_id(name).is_none_or(|j| model.joints[j].nq != 1) {
                return Err(invalid(
                    format!("initial.posture.{name}"),
                    "the robot has no revolute or prismatic joint of that name".into(),
                ));
            }
        }
        Ok(Self {
            path: path.to_owned(),
            bytes,
            file,
            model,
            robot: (robot_path, robot_bytes),
        })
    }
}

/// Longest phase (s) and largest solid dimension or distance from the origin (m) a scenario may
/// have.
const MAX_PHASE: f64 = 3600.0;
const MAX_LENGTH: f64 = 1000.0;

fn validate(
    f: &ScenarioFile,
    invalid: &dyn Fn(String, String) -> ScenarioError,
) -> Result<(), ScenarioError> {
    let positive = |field: String, v: f64| {
        if v.is_finite() && v > 0.0 {
            Ok(())
        } else {
            Err(invalid(field, format!("{v} must be finite and > 0")))
        }
    };
    let finite = |field: String, v: &[f64]| match v.iter().find(|x| !x.is_finite()) {
        Some(x) => Err(invalid(field, format!("has the value {x}: must be finite"))),
        None => Ok(()),
    };
    // Bounds that keep a run finite and the simulator's geometry meaningful (a 1e308 m box, a
    // 5e-15 s step or a 1e9 s hold are refused here, not run for ever).
    let within = |field: String, v: f64, lo: f64, hi: f64, unit: &str| {
        if v.is_finite() && v >= lo && v <= hi {
            Ok(())
        } else {
            Err(invalid(
                field,
                format!("{v} must be between {lo} and {hi} {unit}"),
            ))
        }
    };
    let s = &f.simulation;
    within("simulation.physics_dt".into(), s.physics_dt, 1e-5, 0.1, "s")?;
    within("simulation.control_dt".into(), s.control_dt, 1e-5, 1.0, "s")?;
    positive("simulation.kp".into(), s.kp)?;
    if s.control != "position" && s.control != "torque" {
        return Err(invalid(
            "simulation.control".into(),
            format!("{:?} is not one of \"position\", \"torque\"", s.control),
        ));
    }
    if s.state != "measured" && s.state != "reference" {
        return Err(invalid(
            "simulation.state".into(),
            format!("{:?} is not one of \"measured\", \"reference\"", s.state),
        ));
    }
    if !(s.reference_feedback.is_finite() && (0.0..1.0).contains(&s.reference_feedback)) {
        return Err(invalid(
            "simulation.reference_feedback".into(),
            format!("{} must be in [0, 1)", s.reference_feedback),
        ));
    }
    if s.solver_iterations == 0 || s.solver_iterations > 64 {
        return Err(invalid(
            "simulation.solver_iterations".into(),
            format!("{} must be in 1..=64", s.solver_iterations),
        ));
    }
    if !(s.kd.is_finite() && s.kd >= 0.0) {
        return Err(invalid(
            "simulation.kd".into(),
            format!("{} must be finite and >= 0", s.kd),
        ));
    }
    if !(s.settle.is_finite() && s.settle >= 0.0) {
        return Err(invalid(
            "simulation.settle".into(),
            format!("{} must be finite and >= 0", s.settle),
        ));
    }
    let ratio = s.control_dt / s.physics_dt;
    if (ratio - ratio.round()).abs() > 1e-9 || ratio.round() < 1.0 {
        return Err(invalid(
            "simulation.control_dt".into(),
            format!(
                "{} is not a whole multiple of physics_dt = {}",
                s.control_dt, s.physics_dt
            ),
        ));
    }
    let c = &f.controller;
    for (name, v) in [
        ("delta_i", c.delta_i),
        ("delta_s", c.delta_s),
        ("xi", c.xi),
        ("com_stiffness", c.com_stiffness),
        ("com_weight", c.com_weight),
        ("polygon_precision", c.polygon_precision),
        ("lambda_weight", c.lambda_weight),
        ("contact_weight", c.contact_weight),
    ] {
        if let Some(v) = v {
            positive(format!("controller.{name}"), v)?;
        }
    }
    for (name, v) in [
        ("contact_kp", c.contact_kp),
        ("contact_kd", c.contact_kd),
        ("force_change_weight", c.force_change_weight),
        ("tangential_weight", c.tangential_weight),
    ] {
        if let Some(v) = v {
            if !(v.is_finite() && v >= 0.0) {
                return Err(invalid(
                    format!("controller.{name}"),
                    format!("{v} must be finite and >= 0"),
                ));
            }
        }
    }
    if let Some(p) = &c.kappa_profile {
        if p != "linear" && p != "trapezoidal" {
            return Err(invalid(
                "controller.kappa_profile".into(),
                format!("{p:?} is not one of \"linear\", \"trapezoidal\""),
            ));
        }
    }
    if let Some(p) = &c.polygon_placements {
        if p != "nominal" && p != "measured" {
            return Err(invalid(
                "controller.polygon_placements".into(),
                format!("{p:?} is not one of \"nominal\", \"measured\""),
            ));
        }
    }
    let mut names = std::collections::BTreeSet::new();
    for (i, e) in f.environment.iter().enumerate() {
        let p = format!("environment[{i}]");
        finite(format!("{p}.position"), &e.position)?;
        for (k, v) in e.position.iter().enumerate() {
            within(
                format!("{p}.position[{k}]"),
                *v,
                -MAX_LENGTH,
                MAX_LENGTH,
                "m",
            )?;
        }
        finite(format!("{p}.rpy"), &e.rpy)?;
        if !(e.friction.is_finite() && e.friction >= 0.0) {
            return Err(invalid(
                format!("{p}.friction"),
                format!("{} must be finite and >= 0", e.friction),
            ));
        }
        // A solid's dimension: given, > 0 and at most MAX_LENGTH.
        let dimension = |field: String, v: Option<f64>, missing: &str| {
            let v = v.ok_or_else(|| invalid(field.clone(), missing.into()))?;
            positive(field.clone(), v)?;
            within(field, v, 0.0, MAX_LENGTH, "m")
        };
        match e.shape.as_str() {
            "box" => {
                let size = e.size.ok_or_else(|| {
                    invalid(
                        format!("{p}.size"),
                        "a box needs size = [x, y, z] (m)".into(),
                    )
                })?;
                for (k, v) in size.iter().enumerate() {
                    dimension(format!("{p}.size[{k}]"), Some(*v), "")?;
                }
            }
            "cylinder" => {
                dimension(
                    format!("{p}.radius"),
                    e.radius,
                    "a cylinder needs a radius (m)",
                )?;
                dimension(
                    format!("{p}.length"),
                    e.length,
                    "a cylinder needs a length (m)",
                )?;
            }
            "sphere" => {
                dimension(
                    format!("{p}.radius"),
                    e.radius,
                    "a sphere needs a radius (m)",
                )?;
            }
            other => {
                return Err(invalid(
                    format!("{p}.shape"),
                    format!("{other:?} is not one of \"box\", \"cylinder\", \"sphere\""),
                ))
            }
        }
    }
    if f.contacts.is_empty() {
        return Err(invalid(
            "contacts".into(),
            "at least one contact is needed".into(),
        ));
    }
    for (i, c) in f.contacts.iter().enumerate() {
        let p = format!("contacts[{i}]");
        if !names.insert(c.name.clone()) {
            return Err(invalid(
                format!("{p}.name"),
                format!("{:?} is used twice", c.name),
            ));
        }
        positive(format!("{p}.size[0]"), c.size[0])?;
        positive(format!("{p}.size[1]"), c.size[1])?;
        if !(c.friction.is_finite() && c.friction >= 0.0) {
            return Err(invalid(
                format!("{p}.friction"),
                format!("{} must be finite and >= 0", c.friction),
            ));
        }
        finite(format!("{p}.position"), &c.position)?;
        finite(format!("{p}.rpy"), &c.rpy)?;
        for (field, v) in [("kp", c.kp), ("kd", c.kd)] {
            if let Some(v) = v {
                if !(v.is_finite() && v >= 0.0) {
                    return Err(invalid(
                        format!("{p}.{field}"),
                        format!("{v} must be finite and >= 0"),
                    ));
                }
            }
        }
    }
    if !f.contacts.iter().any(|c| c.initially_active) {
        return Err(invalid(
            "contacts".into(),
            "no contact is initially active: the robot would fall".into(),
        ));
    }
    if let Some(com) = f.initial.com {
        finite("initial.com".into(), &com)?;
    }
    if let Some(b) = f.initial.base {
        finite("initial.base".into(), &b)?;
    }
    for (name, v) in &f.initial.posture {
        finite(format!("initial.posture.{name}"), &[*v])?;
    }
    if f.phases.is_empty() {
        return Err(invalid(
            "phases".into(),
            "at least one phase is needed".into(),
        ));
    }
    // Contacts' activity along the phases.
    let mut active: std::collections::BTreeMap<&str, bool> = f
        .contacts
        .iter()
        .map(|c| (c.name.as_str(), c.initially_active))
        .collect();
    for (i, ph) in f.phases.iter().enumerate() {
        let p = format!("phases[{i}]");
        positive(format!("{p}.duration"), ph.duration)?;
        within(format!("{p}.duration"), ph.duration, 0.0, MAX_PHASE, "s")?;
        let contact = || -> Result<&str, ScenarioError> {
            let name = ph.contact.as_deref().ok_or_else(|| {
                invalid(
                    format!("{p}.contact"),
                    format!("a {:?} phase names a contact", ph.action),
                )
            })?;
            if active.contains_key(name) {
                Ok(name)
            } else {
                Err(invalid(
                    format!("{p}.contact"),
                    format!("no contact named {name:?}"),
                ))
            }
        };
        match ph.action.as_str() {
            "remove" => {
                let name = contact()?;
                if !active[name] {
                    return Err(invalid(format!("{p}.contact"), format!("{name:?} is not active at this phase")));
                }
                if let Some(fr) = ph.fraction {
                    if !(fr.is_finite() && fr > 0.0 && fr <= 1.0) {
                        return Err(invalid(format!("{p}.fraction"), format!("{fr} must be in (0, 1]")));
                    }
                }
                if ph.fraction.is_none_or(|fr| fr >= 1.0) {
                    active.insert(name, false);
                }
                if active.values().all(|a| !a) {
                    return Err(invalid(format!("{p}.contact"), "removing it leaves no contact".into()));
                }
            }
            "add" => {
                let name = contact()?;
                if active[name] {
                    return Err(invalid(format!("{p}.contact"), format!("{name:?} is already active at this phase")));
                }
                let frame = f.contacts.iter().find(|c| c.name == name).map(|c| c.frame.clone()).unwrap_or_default();
                if let Some(other) = f.contacts.iter().find(|c| c.frame == frame && active[c.name.as_str()]) {
                    return Err(invalid(format!("{p}.contact"), format!("its frame {frame:?} still holds the active contact {:?}", other.name)));
                }
                active.insert(name, true);
            }
            "lift" => {
                let name = contact()?;
                if active[name] {
                    return Err(invalid(format!("{p}.contact"), format!("{name:?} is still active: remove it first")));
                }
                let h = ph.height.ok_or_else(|| invalid(format!("{p}.height"), "a lift phase needs a height (m)".into()))?;
                finite(format!("{p}.height"), &[h])?;
            }
            "move" | "establish" => {
                let name = contact()?;
                if active[name] {
                    return Err(invalid(format!("{p}.contact"), format!("{name:?} is active: a {} phase brings an inactive contact's frame to it", ph.action)));
                }
                let frame = &f.contacts.iter().find(|c| c.name == name).map(|c| c.frame.clone()).unwrap_or_default();
                if let Some(other) = f.contacts.iter().find(|c| &c.frame == frame && active[c.name.as_str()]) {
                    return Err(invalid(format!("{p}.contact"), format!("its frame {frame:?} still holds the active contact {:?}: remove it first", other.name)));
                }
                if let Some(h) = ph.height {
                    finite(format!("{p}.height"), &[h])?;
                }
                if ph.action == "establish" {
                    let force = ph.force.ok_or_else(|| invalid(format!("{p}.force"), "an establish phase needs a force (N)".into()))?;
                    if !(force.is_finite() && force >= 0.0) {
                        return Err(invalid(format!("{p}.force"), format!("{force} must be finite and >= 0")));
                    }
                }
            }
            "hold" => {}
            other => {
                return Err(invalid(format!("{p}.action"), format!("{other:?} is not one of \"remove\", \"add\", \"lift\", \"move\", \"establish\", \"hold\"")))
            }
        }
    }
    Ok(())
}
