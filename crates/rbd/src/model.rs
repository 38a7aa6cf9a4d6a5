//! The kinematic tree of a robot, loaded from URDF. Never changes after loading.

use std::collections::HashMap;
use std::path::Path;

use nalgebra::{SymmetricEigen, Vector3};

use crate::spatial::{Inertia, Se3};
use crate::RbdError;

/// The motion a joint allows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum JointKind {
    /// The universe (joint 0): no motion.
    Universe,
    /// 6-DoF root: q = [x, y, z, qx, qy, qz, qw], v = [linear; angular] in the joint (base) frame.
    FreeFlyer,
    /// Rotation about a unit `axis` of the joint frame (URDF revolute and continuous).
    Revolute {
        /// Unit axis in the joint frame.
        axis: Vector3<f64>,
    },
    /// Translation along a unit `axis` of the joint frame.
    Prismatic {
        /// Unit axis in the joint frame.
        axis: Vector3<f64>,
    },
}

impl JointKind {
    /// Whether the joint moves one degree of freedom (revolute or prismatic): the joints a
    /// posture task tracks and torque and position limits bound.
    #[must_use]
    pub fn is_one_dof(&self) -> bool {
        matches!(
            self,
            JointKind::Revolute { .. } | JointKind::Prismatic { .. }
        )
    }
}

/// One joint of the tree and the body it moves.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// Name (the URDF joint's, `root_joint` for the free flyer, `universe` for joint 0).
    pub name: String,
    /// The motion it allows.
    pub kind: JointKind,
    /// The parent joint (the universe for joints on the root body, and for the universe).
    pub parent: JointId,
    /// Placement of this joint's frame in the parent joint's frame at q = 0.
    pub placement: Se3,
    /// First index in q.
    pub idx_q: usize,
    /// First index in v.
    pub idx_v: usize,
    /// Entries in q.
    pub nq: usize,
    /// Entries in v.
    pub nv: usize,
    /// Position limits (rad or m; ±inf when none, and for the free flyer).
    pub position_limits: (f64, f64),
    /// Velocity limit (rad/s or m/s; inf when none).
    pub velocity_limit: f64,
    /// Effort limit (N m or N; inf when none).
    pub effort_limit: f64,
}

/// What a frame stands for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FrameKind {
    /// A URDF link.
    Body,
    /// A moving joint.
    Joint,
    /// A fixed URDF joint (its child link is merged into the parent body).
    FixedJoint,
}

/// A named frame attached to a joint.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Name (a link or joint name).
    pub name: String,
    /// Joint the frame moves with.
    pub parent: JointId,
    /// Placement in that joint's frame.
    pub placement: Se3,
    /// What it stands for.
    pub kind: FrameKind,
}

/// A collision shape of the URDF (in its `<collision>` element's frame; z is a cylinder's and a
/// capsule's axis, as URDF has it).
#[derive(Debug, Clone, PartialEq)]
pub enum Geometry {
    /// A box of full edge lengths `size` (m).
    Box {
        /// Edge lengths along x, y, z (m).
        size: Vector3<f64>,
    },
    /// A cylinder along z.
    Cylinder {
        /// Radius (m).
        radius: f64,
        /// Length (m).
        length: f64,
    },
    /// A capsule along z (`length` between the two sphere centres).
    Capsule {
        /// Radius (m).
        radius: f64,
        /// Length of the cylinder part (m).
        length: f64,
    },
    /// A sphere.
    Sphere {
        /// Radius (m).
        radius: f64,
    },
    /// A mesh file (never loaded by rbd; simulators may use its bounding shape or skip it).
    Mesh {
        /// The URDF's file name, unresolved.
        filename: String,
        /// Scale per axis.
        scale: Vector3<f64>,
    },
}

/// One `<collision>` element of a link, attached to the joint that moves the link.
#[derive(Debug, Clone, PartialEq)]
pub struct CollisionShape {
    /// The URDF link's name.
    pub link: String,
    /// Joint the link moves with.
    pub joint: JointId,
    /// Placement of the shape's frame in that joint's frame.
    pub placement: Se3,
    /// The shape.
    pub geometry: Geometry,
}

/// Typed index of a frame of one [`Model`], resolved once from its name
/// ([`Model::frame_id`], [`Model::link`]); `model.frames[id]` is the frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct FrameId(pub(crate) usize);

impl FrameId {
    /// Position in `model.frames` (for arrays a caller keeps per frame).
    #[must_use]
    pub fn index(self) -> usize {
        self.0
    }
}

/// Typed index of a joint of one [`Model`], resolved once from its name ([`Model::joint_id`]);
/// `model.joints[id]` is the joint. Joint 0 is the universe ([`JointId::UNIVERSE`]); with a
/// floating base, joint 1 is the free flyer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct JointId(pub(crate) usize);

impl JointId {
    /// The universe (joint 0): the world, which does not move.
    pub const UNIVERSE: JointId = JointId(0);

    /// Position in `model.joints` and `model.inertias`, parents before children (for arrays a
    /// caller keeps per joint).
    #[must_use]
    pub fn index(self) -> usize {
        self.0
    }
}

impl std::fmt::Display for JointId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "joint {}", self.0)
    }
}

impl std::ops::Index<JointId> for Vec<Joint> {
    type Output = Joint;
    fn index(&self, id: JointId) -> &Joint {
        &self[id.0]
    }
}

impl std::ops::Index<JointId> for Vec<Inertia> {
    type Output = Inertia;
    fn index(&self, id: JointId) -> &Inertia {
        &self[id.0]
    }
}

impl std::ops::Index<FrameId> for Vec<Frame> {
    type Output = Frame;
    fn index(&self, id: FrameId) -> &Frame {
        &self[id.0]
    }
}

/// A robot's kinematic tree with inertias and limits (Pinocchio's `Model`).
#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    /// Robot name.
    pub name: String,
    /// Joints, the universe first; every parent index is smaller than its child's.
    pub joints: Vec<Joint>,
    /// Inertia of the body each joint moves, in the joint frame (fixed children merged). Entry 0
    /// (the universe) holds what is welded to the world, which dynamics ignore.
    pub inertias: Vec<Inertia>,
    /// Frames: every link and joint.
    pub frames: Vec<Frame>,
    /// Length of q.
    pub nq: usize,
    /// Length of v.
    pub nv: usize,
    /// Gravity (m/s², world), default (0, 0, −9.81).
    pub gravity: Vector3<f64>,
    /// Links that have no `<inertial>` (massless), as the URDF names them.
    pub massless_links: Vec<String>,
    /// Every `<collision>` element, in the URDF's link order (dynamics ignore them).
    pub collisions: Vec<CollisionShape>,
}

struct LinkPlace {
    joint: JointId,
    placement: Se3,
}

impl Model {
    /// Loads a URDF file; `floating_base` adds a free-flyer root joint named `root_joint`.
    /// `package://` mesh paths are never resolved: dynamics do not need meshes.
    ///
    /// # Errors
    /// [`RbdError`] naming the file, the element and what is wrong.
    pub fn from_urdf_file(path: &Path, floating_base: bool) -> Result<Self, RbdError> {
        let text = std::fs::read_to_string(path).map_err(|e| RbdError::Urdf {
            file: path.display().to_string(),
            message: e.to_string(),
        })?;
        Self::from_urdf_str(&text, floating_base, &path.display().to_string())
    }

    /// Loads URDF text; `source` names it in errors.
    ///
    /// # Errors
    /// [`RbdError`] naming the source, the element and what is wrong.
    #[allow(clippy::too_many_lines)]
    pub fn from_urdf_str(text: &str, floating_base: bool, source: &str) -> Result<Self, RbdError> {
        let bad = |element: String, message: String| RbdError::Element {
            file: source.to_owned(),
            element,
            message,
        };
        // The XML parser recurses per nesting level: refuse absurd nesting before it overflows
        // the stack (a URDF nests a handful of levels).
        if let Some(depth) = xml_depth_over(text, MAX_XML_DEPTH) {
            return Err(RbdError::Urdf {
                file: source.to_owned(),
                message: format!(
                    "elements nested {depth} deep (more than {MAX_XML_DEPTH}): not a URDF"
                ),
            });
        }
        let robot = urdf_rs::read_from_string(text).map_err(|e| RbdError::Urdf {
            file: source.to_owned(),
            message: e.to_string(),
        })?;
        let mut links: HashMap<&str, &urdf_rs::Link> = HashMap::new();
        for l in &robot.links {
            if links.insert(l.name.as_str(), l).is_some() {
                return Err(bad(format!("link {:?}", l.name), "defined twice".into()));
            }
        }
        let mut joint_names: HashMap<&str, usize> = HashMap::new();
        for (k, j) in robot.joints.iter().enumerate() {
            if joint_names.insert(j.name.as_str(), k).is_some() {
                // Joints are found by name (q_index, posture targets): one name, one joint.
                return Err(bad(format!("joint {:?}", j.name), "defined twice".into()));
            }
        }
        let mut parent_of: HashMap<&str, &str> = HashMap::new();
        let mut children: HashMap<&str, Vec<&urdf_rs::Joint>> = HashMap::new();
        for j in &robot.joints {
            for (what, l) in [("parent", &j.parent.link), ("child", &j.child.link)] {
                if !links.contains_key(l.as_str()) {
                    return Err(bad(
                        format!("joint {:?}", j.name),
                        format!("{what} link {l:?} is not defined"),
                    ));
                }
            }
            if let Some(p) = parent_of.insert(j.child.link.as_str(), j.parent.link.as_str()) {
                return Err(bad(
                    format!("joint {:?}", j.name),
                    format!(
                        "link {:?} already has parent {p:?}: a loop, which a tree cannot hold",
                        j.child.link
                    ),
                ));
            }
            children.entry(j.parent.link.as_str()).or_default().push(j);
        }
        let roots: Vec<&str> = robot
            .links
            .iter()
            .map(|l| l.name.as_str())
            .filter(|l| !parent_of.contains_key(l))
            .collect();
        let root = match roots.as_slice() {
            [r] => *r,
            [] => {
                return Err(bad(
                    "robot".into(),
                    "no root link: every link has a parent (a loop)".into(),
                ))
            }
            many => {
                return Err(bad(
                    "robot".into(),
                    format!("several root links {many:?}: a URDF tree has one"),
                ))
            }
        };

        let mut model = Model {
            name: robot.name.clone(),
            joints: vec![Joint {
                name: "universe".into(),
                kind: JointKind::Universe,
                parent: JointId::UNIVERSE,
                placement: Se3::identity(),
                idx_q: 0,
                idx_v: 0,
                nq: 0,
                nv: 0,
                position_limits: (f64::NEG_INFINITY, f64::INFINITY),
                velocity_limit: f64::INFINITY,
                effort_limit: f64::INFINITY,
            }],
            inertias: vec![Inertia::zero()],
            frames: vec![Frame {
                name: "universe".into(),
                parent: JointId::UNIVERSE,
                placement: Se3::identity(),
                kind: FrameKind::Joint,
            }],
            nq: 0,
            nv: 0,
            gravity: Vector3::new(0.0, 0.0, -9.81),
            massless_links: Vec::new(),
            collisions: Vec::new(),
        };
        let root_joint = if floating_base {
            model.push_joint(
                "root_joint".into(),
                JointKind::FreeFlyer,
                JointId::UNIVERSE,
                Se3::identity(),
                None,
            )
        } else {
            JointId::UNIVERSE
        };
        // Depth-first over links, children in the order of their joint names (Pinocchio's parser
        // keeps urdfdom's name-sorted joint map), so q and v have Pinocchio's layout.
        for kids in children.values_mut() {
            kids.sort_by(|a, b| a.name.cmp(&b.name));
        }
        // Each stack entry is a link, the joint that leads to
        // it and the placement of that joint's parent link.
        let mut stack: Vec<(&str, Option<&urdf_rs::Joint>, LinkPlace)> = vec![(
            root,
            None,
            LinkPlace {
                joint: root_joint,
                placement: Se3::identity(),
            },
        )];
        let mut visited = 0usize;
        while let Some((link_name, via, parent_place)) = stack.pop() {
            visited += 1;
            let place = match via {
                None => parent_place,
                Some(j) => model.add_joint(j, &parent_place, source)?,
            };
            model.add_link(links[link_name], &place, source)?;
            if let Some(kids) = children.get(link_name) {
                for j in kids.iter().rev() {
                    let carry = LinkPlace {
                        joint: place.joint,
                        placement: place.placement,
                    };
                    stack.push((j.child.link.as_str(), Some(j), carry));
                }
            }
        }
        if visited != robot.links.len() {
            return Err(bad(
                "robot".into(),
                "some links are not connected to the root".into(),
            ));
        }

        debug_assert!(model
            .joints
            .iter()
            .enumerate()
            .skip(1)
            .all(|(i, j)| j.parent.0 < i));
        Ok(model)
    }

    /// Adds URDF joint `j` below `place` and returns where its child link sits.
    fn add_joint(
        &mut self,
        j: &urdf_rs::Joint,
        place: &LinkPlace,
        source: &str,
    ) -> Result<LinkPlace, RbdError> {
        let bad = |element: String, message: String| RbdError::Element {
            file: source.to_owned(),
            element,
            message,
        };
        for (k, v) in j.origin.xyz.0.iter().chain(&j.origin.rpy.0).enumerate() {
            if !v.is_finite() {
                return Err(bad(
                    format!("joint {:?} origin", j.name),
                    format!("entry {k} is {v}"),
                ));
            }
        }
        let in_parent = place
            .placement
            .compose(&Se3::from_xyz_rpy(j.origin.xyz.0, j.origin.rpy.0));
        let axis = Vector3::from(j.axis.xyz.0);
        let unit = || {
            let n = axis.norm();
            if n.is_finite() && n > 1e-12 {
                Ok(axis / n)
            } else {
                Err(bad(
                    format!("joint {:?} axis", j.name),
                    format!("{axis:?} is not a direction"),
                ))
            }
        };
        let limits = Some(&j.limit);
        let kind = match j.joint_type {
            urdf_rs::JointType::Fixed => {
                self.frames.push(Frame {
                    name: j.name.clone(),
                    parent: place.joint,
                    placement: in_parent,
                    kind: FrameKind::FixedJoint,
                });
                return Ok(LinkPlace {
                    joint: place.joint,
                    placement: in_parent,
                });
            }
            urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => {
                JointKind::Revolute { axis: unit()? }
            }
            urdf_rs::JointType::Prismatic => JointKind::Prismatic { axis: unit()? },
            ref other => {
                return Err(bad(
                    format!("joint {:?}", j.name),
                    format!(
                        "type {other:?} is not supported (revolute, continuous, prismatic, fixed)"
                    ),
                ))
            }
        };
        let id = self.push_joint(j.name.clone(), kind, place.joint, in_parent, limits);
        if j.joint_type == urdf_rs::JointType::Continuous {
            self.joints[id.0].position_limits = (f64::NEG_INFINITY, f64::INFINITY);
        }
        Ok(LinkPlace {
            joint: id,
            placement: Se3::identity(),
        })
    }

    fn push_joint(
        &mut self,
        name: String,
        kind: JointKind,
        parent: JointId,
        placement: Se3,
        limit: Option<&urdf_rs::JointLimit>,
    ) -> JointId {
        let (nq, nv) = if kind == JointKind::FreeFlyer {
            (7, 6)
        } else {
            (1, 1)
        };
        let or_inf = |x: f64| if x > 0.0 { x } else { f64::INFINITY };
        let (position_limits, velocity_limit, effort_limit) = match limit {
            Some(l) if kind != JointKind::FreeFlyer => {
                let lim = if l.lower < l.upper {
                    (l.lower, l.upper)
                } else {
                    (f64::NEG_INFINITY, f64::INFINITY)
                };
                (lim, or_inf(l.velocity), or_inf(l.effort))
            }
            _ => (
                (f64::NEG_INFINITY, f64::INFINITY),
                f64::INFINITY,
                f64::INFINITY,
            ),
        };
        self.joints.push(Joint {
            name: name.clone(),
            kind,
            parent,
            placement,
            idx_q: self.nq,
            idx_v: self.nv,
            nq,
            nv,
            position_limits,
            velocity_limit,
            effort_limit,
        });
        self.inertias.push(Inertia::zero());
        self.nq += nq;
        self.nv += nv;
        let id = JointId(self.joints.len() - 1);
        self.frames.push(Frame {
            name,
            parent: id,
            placement: Se3::identity(),
            kind: FrameKind::Joint,
        });
        id
    }

    fn add_link(
        &mut self,
        link: &urdf_rs::Link,
        place: &LinkPlace,
        source: &str,
    ) -> Result<(), RbdError> {
        let bad = |message: String| RbdError::Element {
            file: source.to_owned(),
            element: format!("link {:?} inertial", link.name),
            message,
        };
        self.frames.push(Frame {
            name: link.name.clone(),
            parent: place.joint,
            placement: place.placement,
            kind: FrameKind::Body,
        });
        for (k, c) in link.collision.iter().enumerate() {
            let bad_shape = |message: String| RbdError::Element {
                file: source.to_owned(),
                element: format!("link {:?} collision {k}", link.name),
                message,
            };
            if let Some(v) = c
                .origin
                .xyz
                .0
                .iter()
                .chain(&c.origin.rpy.0)
                .find(|v| !v.is_finite())
            {
                return Err(bad_shape(format!("origin has the value {v}")));
            }
            let positive = |what: &str, v: f64| {
                if v.is_finite() && v > 0.0 {
                    Ok(v)
                } else {
                    Err(bad_shape(format!("{what} {v} must be finite and > 0")))
                }
            };
            let geometry = match &c.geometry {
                urdf_rs::Geometry::Box { size } => {
                    for v in size.0 {
                        positive("box size", v)?;
                    }
                    Geometry::Box {
                        size: Vector3::from(size.0),
                    }
                }
                urdf_rs::Geometry::Cylinder { radius, length } => Geometry::Cylinder {
                    radius: positive("radius", *radius)?,
                    length: positive("length", *length)?,
                },
                urdf_rs::Geometry::Capsule { radius, length } => Geometry::Capsule {
                    radius: positive("radius", *radius)?,
                    length: positive("length", *length)?,
                },
                urdf_rs::Geometry::Sphere { radius } => Geometry::Sphere {
                    radius: positive("radius", *radius)?,
                },
                urdf_rs::Geometry::Mesh { filename, scale } => Geometry::Mesh {
                    filename: filename.clone(),
                    scale: scale
                        .as_ref()
                        .map_or_else(|| Vector3::repeat(1.0), |s| Vector3::from(s.0)),
                },
            };
            let placement = place
                .placement
                .compose(&Se3::from_xyz_rpy(c.origin.xyz.0, c.origin.rpy.0));
            self.collisions.push(CollisionShape {
                link: link.name.clone(),
                joint: place.joint,
                placement,
                geometry,
            });
        }
        let inertial = &link.inertial;
        let i = &inertial.inertia;
        let values = [
            inertial.mass.value,
            i.ixx,
            i.ixy,
            i.ixz,
            i.iyy,
            i.iyz,
            i.izz,
        ];
        if let Some(v) = values
            .iter()
            .chain(&inertial.origin.xyz.0)
            .chain(&inertial.origin.rpy.0)
            .find(|v| !v.is_finite())
        {
            return Err(bad(format!("a value is {v}")));
        }
        let mass = inertial.mass.value;
        if mass < 0.0 {
            return Err(bad(format!("mass {mass} is negative")));
        }
        let rot = nalgebra::Matrix3::new(
            i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz,
        );
        let eig = SymmetricEigen::new(rot).eigenvalues;
        let scale = 1e-12 * (1.0 + rot.abs().max());
        if eig.iter().any(|e| *e < -scale) {
            return Err(bad(format!(
                "inertia tensor is not positive semi-definite (eigenvalues {:?})",
                eig.as_slice()
            )));
        }
        // Principal moments must obey the triangle inequality to be a physical body.
        let (a, b, c) = (eig[0], eig[1], eig[2]);
        if mass > 0.0 && (a + b < c - scale || a + c < b - scale || b + c < a - scale) {
            return Err(bad(format!(
                "principal moments {:?} violate the triangle inequality",
                eig.as_slice()
            )));
        }
        if mass == 0.0 && rot.iter().all(|v| *v == 0.0) {
            self.massless_links.push(link.name.clone());
            return Ok(());
        }
        let local = Inertia {
            mass,
            com: Vector3::zeros(),
            rotational: rot,
        };
        let in_link = local.transformed(&Se3::from_xyz_rpy(
            inertial.origin.xyz.0,
            inertial.origin.rpy.0,
        ));
        let in_joint = in_link.transformed(&place.placement);
        self.inertias[place.joint.0] = self.inertias[place.joint.0].add(&in_joint);
        Ok(())
    }

    /// Total mass of the moving bodies (kg): the universe's is left out, as Pinocchio does.
    #[must_use]
    pub fn mass(&self) -> f64 {
        self.inertias.iter().skip(1).map(|i| i.mass).sum()
    }

    /// The frame called `name`, preferring a body frame when a link and a joint share the name.
    #[must_use]
    pub fn frame_id(&self, name: &str) -> Option<FrameId> {
        let body = self
            .frames
            .iter()
            .position(|f| f.name == name && f.kind == FrameKind::Body);
        body.or_else(|| self.frames.iter().position(|f| f.name == name))
            .map(FrameId)
    }

    /// The joint called `name`.
    #[must_use]
    pub fn joint_id(&self, name: &str) -> Option<JointId> {
        self.joints.iter().position(|j| j.name == name).map(JointId)
    }

    /// Every joint, the universe first, parents before children.
    pub fn joint_ids(&self) -> impl Iterator<Item = JointId> + '_ {
        (0..self.joints.len()).map(JointId)
    }

    /// The body frame of the URDF link called `name` (a joint of that name does not count).
    #[must_use]
    pub fn link(&self, name: &str) -> Option<FrameId> {
        self.frames
            .iter()
            .position(|f| f.name == name && f.kind == FrameKind::Body)
            .map(FrameId)
    }

    /// Names of the joints with degrees of freedom, in q order.
    #[must_use]
    pub fn joint_names(&self) -> Vec<&str> {
        self.joints
            .iter()
            .skip(1)
            .map(|j| j.name.as_str())
            .collect()
    }

    /// The neutral configuration: zeros, identity quaternion for the free flyer (len nq).
    #[must_use]
    pub fn neutral(&self) -> nalgebra::DVector<f64> {
        let mut q = nalgebra::DVector::zeros(self.nq);
        for j in &self.joints {
            if j.kind == JointKind::FreeFlyer {
                q[j.idx_q + 6] = 1.0;
            }
        }
        q
    }
}

/// Deepest element nesting accepted in a URDF.
const MAX_XML_DEPTH: usize = 256;

/// The nesting depth of `text`'s elements once it passes `limit`, or `None` (a scan of tags:
/// comments, declarations, processing instructions and CDATA are skipped; quoted attribute
/// values may hold `>`).
fn xml_depth_over(text: &str, limit: usize) -> Option<usize> {
    let b = text.as_bytes();
    let (mut i, mut depth) = (0usize, 0usize);
    while i < b.len() {
        if b[i] != b'<' {
            i += 1;
            continue;
        }
        let rest = &b[i..];
        let skip_to = |end: &[u8]| {
            rest.windows(end.len())
                .position(|w| w == end)
                .map_or(b.len(), |k| i + k + end.len())
        };
        if rest.starts_with(b"<!--") {
            i = skip_to(b"-->");
        } else if rest.starts_with(b"<![CDATA[") {
            i = skip_to(b"]]>");
        } else if rest.starts_with(b"<?") || rest.starts_with(b"<!") {
            i = skip_to(b">");
        } else if rest.starts_with(b"</") {
            depth = depth.saturating_sub(1);
            i = skip_to(b">");
        } else {
            // An opening tag: find its end outside quotes; `/>` closes it at once.
            let mut k = i + 1;
            let mut quote = None;
            while k < b.len() {
                match (quote, b[k]) {
                    (None, b'"' | b'\'') => quote = Some(b[k]),
                    (Some(q), c) if c == q => quote = None,
                    (None, b'>') => break,
                    _ => {}
                }
                k += 1;
            }
            if k >= b.len() || b[k - 1] != b'/' {
                depth += 1;
                if depth > limit {
                    return Some(depth);
                }
            }
            i = k + 1;
        }
    }
    None
}

#[cfg(test)]
mod depth_tests {
    use super::*;

    #[test]
    fn deeply_nested_xml_is_refused_before_parsing() {
        let deep = format!(
            "<robot name=\"r\">{}{}</robot>",
            "<x a=\"1>2\">".repeat(30_000),
            "</x>".repeat(30_000)
        );
        let e = Model::from_urdf_str(&deep, true, "deep.urdf")
            .unwrap_err()
            .to_string();
        assert!(e.contains("deep.urdf") && e.contains("nested"), "{e}");
        // Ordinary nesting, comments and self-closing tags pass the scan.
        let ok =
            "<?xml version=\"1.0\"?><!-- <a><b><c> --><robot name=\"r\"><link name=\"a\"/></robot>";
        assert_eq!(xml_depth_over(ok, 2), None);
        assert_eq!(xml_depth_over("<a><b><c></c></b></a>", 2), Some(3));
    }
}
