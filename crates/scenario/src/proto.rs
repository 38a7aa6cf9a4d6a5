//! The log's own messages (`stancekit.*`) in protobuf, and the schema (a `FileDescriptorSet`)
//! written beside them, so any protobuf reader, Foxglove's included, decodes them.
//!
//! Units and frames as in [`crate::write_mcap`]: SI, world frame z up; t in s from the start of the
//! run.
//! Joint arrays and polygon vertices are `float` (single precision: 1e-7 rad or 0.1 µm at 1 m, a
//! log for viewing and plotting); everything else is `double`. An optional
//! number (a CoM depth when there is no polygon) is a repeated field of zero or one entry.

use prost::Message;
use prost_types::{
    field_descriptor_proto::{Label, Type},
    DescriptorProto, FieldDescriptorProto, FileDescriptorProto, FileDescriptorSet,
};

/// `stancekit.JointState`: names of the joints after the free flyer; position (Pinocchio's q:
/// base position m, quaternion x y z w, then joints rad or m), velocity (Pinocchio's v: base
/// linear and angular velocity in the base frame, then joints), effort (N m or N, v's layout),
/// reference (the controller's q).
#[derive(Clone, PartialEq, Message)]
#[allow(missing_docs)]
pub struct JointState {
    #[prost(double, tag = "1")]
    pub t: f64,
    #[prost(string, repeated, tag = "2")]
    pub names: Vec<String>,
    #[prost(float, repeated, tag = "3")]
    pub position: Vec<f32>,
    #[prost(float, repeated, tag = "4")]
    pub velocity: Vec<f32>,
    #[prost(float, repeated, tag = "5")]
    pub effort: Vec<f32>,
    #[prost(float, repeated, tag = "6")]
    pub reference: Vec<f32>,
}

/// `stancekit.Com`: simulated and reference CoM (m, world), x y z.
#[derive(Clone, PartialEq, Message)]
#[allow(missing_docs)]
pub struct Com {
    #[prost(double, tag = "1")]
    pub t: f64,
    #[prost(double, repeated, tag = "2")]
    pub com: Vec<f64>,
    #[prost(double, repeated, tag = "3")]
    pub com_reference: Vec<f64>,
}

/// `stancekit.ContactForces`: normal forces (N) measured and commanded per contact, and whether
/// each is in the controller's QP.
#[derive(Clone, PartialEq, Message)]
#[allow(missing_docs)]
pub struct ContactForces {
    #[prost(double, tag = "1")]
    pub t: f64,
    #[prost(string, repeated, tag = "2")]
    pub names: Vec<String>,
    #[prost(double, repeated, tag = "3")]
    pub measured: Vec<f64>,
    #[prost(double, repeated, tag = "4")]
    pub commanded: Vec<f64>,
    #[prost(bool, repeated, tag = "5")]
    pub active: Vec<bool>,
}

/// `stancekit.Kappa`: κ, the phase, the CoM rows' slack (m/s), the CoM's depth in the polygon
/// (m, positive inside; empty without a polygon), simulated and reference.
#[derive(Clone, PartialEq, Message)]
#[allow(missing_docs)]
pub struct Kappa {
    #[prost(double, tag = "1")]
    pub t: f64,
    #[prost(double, tag = "2")]
    pub kappa: f64,
    #[prost(uint32, tag = "3")]
    pub phase: u32,
    #[prost(string, tag = "4")]
    pub phase_name: String,
    #[prost(double, tag = "5")]
    pub slack: f64,
    #[prost(double, repeated, tag = "6")]
    pub depth: Vec<f64>,
    #[prost(double, repeated, tag = "7")]
    pub depth_reference: Vec<f64>,
}

/// `stancekit.RunPolygon`: the polygon at κ (m, world xy, counter-clockwise), with the edges
/// that had a CoM row and the active ones (edge e from vertex e to e + 1); written when it
/// changes.
#[derive(Clone, PartialEq, Message)]
#[allow(missing_docs)]
pub struct RunPolygon {
    #[prost(double, tag = "1")]
    pub t: f64,
    #[prost(double, tag = "2")]
    pub kappa: f64,
    #[prost(float, repeated, tag = "3")]
    pub x: Vec<f32>,
    #[prost(float, repeated, tag = "4")]
    pub y: Vec<f32>,
    #[prost(uint32, repeated, tag = "5")]
    pub com_rows: Vec<u32>,
    #[prost(uint32, repeated, tag = "6")]
    pub com_rows_active: Vec<u32>,
}

/// `stancekit.Event`: something that happened.
#[derive(Clone, PartialEq, Message)]
#[allow(missing_docs)]
pub struct Event {
    #[prost(double, tag = "1")]
    pub t: f64,
    #[prost(string, tag = "2")]
    pub text: String,
}

/// (message name, fields as (name, type, repeated)) of every message above, in tag order.
/// A field: name, type, repeated.
type Field = (&'static str, Type, bool);

const MESSAGES: [(&str, &[Field]); 6] = [
    (
        "JointState",
        &[
            ("t", Type::Double, false),
            ("names", Type::String, true),
            ("position", Type::Float, true),
            ("velocity", Type::Float, true),
            ("effort", Type::Float, true),
            ("reference", Type::Float, true),
        ],
    ),
    (
        "Com",
        &[
            ("t", Type::Double, false),
            ("com", Type::Double, true),
            ("com_reference", Type::Double, true),
        ],
    ),
    (
        "ContactForces",
        &[
            ("t", Type::Double, false),
            ("names", Type::String, true),
            ("measured", Type::Double, true),
            ("commanded", Type::Double, true),
            ("active", Type::Bool, true),
        ],
    ),
    (
        "Kappa",
        &[
            ("t", Type::Double, false),
            ("kappa", Type::Double, false),
            ("phase", Type::Uint32, false),
            ("phase_name", Type::String, false),
            ("slack", Type::Double, false),
            ("depth", Type::Double, true),
            ("depth_reference", Type::Double, true),
        ],
    ),
    (
        "RunPolygon",
        &[
            ("t", Type::Double, false),
            ("kappa", Type::Double, false),
            ("x", Type::Float, true),
            ("y", Type::Float, true),
            ("com_rows", Type::Uint32, true),
            ("com_rows_active", Type::Uint32, true),
        ],
    ),
    (
        "Event",
        &[("t", Type::Double, false), ("text", Type::String, false)],
    ),
];

/// The `FileDescriptorSet` (encoded) of `stancekit.proto`, which holds every message above.
#[must_use]
pub fn descriptor_set() -> Vec<u8> {
    let message_type = MESSAGES
        .iter()
        .map(|(name, fields)| DescriptorProto {
            name: Some((*name).to_owned()),
            field: fields
                .iter()
                .zip(1i32..)
                .map(|(&(field, ty, repeated), number)| FieldDescriptorProto {
                    name: Some(field.to_owned()),
                    number: Some(number),
                    label: Some(if repeated {
                        Label::Repeated
                    } else {
                        Label::Optional
                    } as i32),
                    r#type: Some(ty as i32),
                    json_name: Some(field.to_owned()),
                    ..Default::default()
                })
                .collect(),
            ..Default::default()
        })
        .collect();
    let file = FileDescriptorProto {
        name: Some("stancekit.proto".into()),
        package: Some("stancekit".into()),
        message_type,
        syntax: Some("proto3".into()),
        ..Default::default()
    };
    FileDescriptorSet { file: vec![file] }.encode_to_vec()
}

#[cfg(test)]
mod tests {
    use super::*;
    use prost_types::FileDescriptorSet;

    /// The hand-written descriptor names the same fields, numbers and types as the derived
    /// encoders write: a message encoded by prost decodes field by field with the descriptor's
    /// numbers (checked on the wire: each field's tag and wire type).
    #[test]
    fn the_descriptor_matches_the_encoders() {
        let set = FileDescriptorSet::decode(descriptor_set().as_slice()).expect("decodes");
        let file = &set.file[0];
        assert_eq!(file.package(), "stancekit");
        let kappa = file
            .message_type
            .iter()
            .find(|m| m.name() == "Kappa")
            .expect("Kappa");
        let bytes = Kappa {
            t: 1.5,
            kappa: 0.25,
            phase: 3,
            phase_name: "remove".into(),
            slack: 0.0,
            depth: vec![0.01],
            depth_reference: vec![],
        }
        .encode_to_vec();
        // Walk the wire format: (tag << 3 | wire type) keys.
        let mut seen = Vec::new();
        let mut buf = bytes.as_slice();
        while !buf.is_empty() {
            let key = prost::encoding::decode_varint(&mut buf).expect("key");
            let (tag, wire) = (key >> 3, key & 7);
            seen.push(tag);
            let field = kappa
                .field
                .iter()
                .find(|f| u64::try_from(f.number()).ok() == Some(tag))
                .expect("a field of the descriptor");
            let expected = match field.r#type() {
                Type::Double if field.label() == Label::Repeated => 2,
                Type::Double => 1,
                Type::Uint32 => 0,
                _ => 2,
            };
            assert_eq!(wire, expected, "{}", field.name());
            match wire {
                0 => {
                    prost::encoding::decode_varint(&mut buf).unwrap();
                }
                1 => buf = &buf[8..],
                _ => {
                    let n =
                        usize::try_from(prost::encoding::decode_varint(&mut buf).unwrap()).unwrap();
                    buf = &buf[n..];
                }
            }
        }
        assert_eq!(seen, vec![1, 2, 3, 4, 6]);
    }
}
