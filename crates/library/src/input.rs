//! A motion file read for precomputation, with what a library records of it (the file's bytes and
//! the robot's URDF, attached byte for byte).

use std::path::{Path, PathBuf};

use files::FileError;

use crate::Metadata;

/// A motion ready for [`crate::precompute_to_file`]: the validated motion and its metadata.
#[derive(Debug, Clone)]
pub struct MotionInput {
    /// The motion.
    pub motion: files::Motion,
    /// What the library records of the input (shard unset).
    pub meta: Metadata,
    /// The files read: the motion file, and the robot's URDF when it names one.
    pub files: Vec<PathBuf>,
}

/// Reads a motion file (TOML or JSON, by extension) and the robot URDF it names, relative to the
/// motion file's folder.
///
/// # Errors
/// [`FileError`] naming the motion file (or the robot file) and what was wrong.
pub fn read_motion_input(path: &Path) -> Result<MotionInput, FileError> {
    let bytes = files::read_bytes(path)?;
    motion_input(path, bytes, &|robot| files::read_bytes(robot))
}

/// A motion from the bytes of a file named `path` (for its format, its name in errors and the base
/// of the robot's relative path); `read_robot` reads the robot URDF at the path it is given.
///
/// # Errors
/// [`FileError`] naming `path` (or the robot file) and what was wrong.
pub fn motion_input(
    path: &Path,
    bytes: Vec<u8>,
    read_robot: &dyn Fn(&Path) -> Result<Vec<u8>, FileError>,
) -> Result<MotionInput, FileError> {
    let text = std::str::from_utf8(&bytes).map_err(|e| FileError::Parse {
        path: path.to_owned(),
        line: None,
        field: String::new(),
        message: format!("not UTF-8 text ({e})"),
    })?;
    let motion = files::parse_motion(text, files::Format::from_path(path)?, path)?;
    let mut files = vec![path.to_owned()];
    let robot = match &motion.robot {
        Some(r) => {
            let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
            let robot_path = base.join(r);
            // Errors name the motion file and its field as well as the robot file.
            let in_field = |message: String| FileError::Parse {
                path: path.to_owned(),
                line: None,
                field: "robot".into(),
                message,
            };
            let bytes = read_robot(&robot_path).map_err(|e| in_field(e.to_string()))?;
            // The library carries the robot as URDF: anything else is refused here, not found
            // by whoever reads the library.
            let text = std::str::from_utf8(&bytes)
                .map_err(|e| in_field(format!("{}: not UTF-8 text ({e})", robot_path.display())))?;
            rbd::Model::from_urdf_str(text, true, &robot_path.display().to_string())
                .map_err(|e| in_field(format!("not a robot this toolkit reads: {e}")))?;
            files.push(robot_path);
            Some((file_name(r), bytes))
        }
        None => None,
    };
    let gravity = motion
        .stances
        .first()
        .map_or(geom::STANDARD_GRAVITY, |s| s.gravity);
    let input_name = file_name(&path.to_string_lossy());
    Ok(MotionInput {
        motion,
        meta: Metadata {
            input_name,
            input_bytes: bytes,
            robot,
            gravity,
            shard: None,
            computation: None,
        },
        files,
    })
}

/// The last component of a path as written in a file.
fn file_name(p: &str) -> String {
    PathBuf::from(p)
        .file_name()
        .map_or_else(|| p.to_owned(), |n| n.to_string_lossy().into_owned())
}

#[cfg(test)]
mod tests {
    use super::*;

    const URDF: &[u8] = br#"<robot name="r"><link name="base"><inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link></robot>"#;

    const MOTION: &str = r#"
name = "m"
mass = 10.0
robot = "robots/r.urdf"
contacts = [{ name = "a", friction = 0.5, points = [[0, 0, 0], [0.1, 0, 0], [0, 0.1, 0]], normal = [0, 0, 1] }]
stances = [{ name = "s", contacts = ["a"] }]
"#;

    #[test]
    fn robot_is_read_relative_to_the_motion_file() {
        let asked = std::cell::RefCell::new(None);
        let input = motion_input(Path::new("dir/m.toml"), MOTION.as_bytes().to_vec(), &|p| {
            *asked.borrow_mut() = Some(p.to_owned());
            Ok(URDF.to_vec())
        })
        .unwrap();
        assert_eq!(asked.into_inner().unwrap(), Path::new("dir/robots/r.urdf"));
        assert_eq!(input.meta.robot, Some(("r.urdf".to_owned(), URDF.to_vec())));
        assert_eq!(input.meta.input_name, "m.toml");
        assert_eq!(input.meta.input_bytes, MOTION.as_bytes());
        assert_eq!(input.motion.stances.len(), 1);
    }

    #[test]
    fn errors_name_the_file() {
        let e =
            motion_input(Path::new("x.toml"), vec![0xff, 0xfe], &|_| Ok(Vec::new())).unwrap_err();
        assert!(e.to_string().starts_with("x.toml: not UTF-8"), "{e}");
        let e = read_motion_input(Path::new("/nonexistent/m.toml")).unwrap_err();
        assert!(e.to_string().starts_with("/nonexistent/m.toml: "), "{e}");
        let e = motion_input(Path::new("m.toml"), MOTION.as_bytes().to_vec(), &|p| {
            Err(FileError::Io {
                path: p.to_owned(),
                error: std::io::Error::from(std::io::ErrorKind::NotFound),
            })
        })
        .unwrap_err();
        assert!(
            e.to_string().starts_with("m.toml: robot: robots/r.urdf: "),
            "{e}"
        );
        // A robot file that is not a URDF is refused before it is attached to a library.
        let e = motion_input(Path::new("m.toml"), MOTION.as_bytes().to_vec(), &|_| {
            Ok(b"<robot/>".to_vec())
        })
        .unwrap_err();
        assert!(
            e.to_string()
                .starts_with("m.toml: robot: not a robot this toolkit reads"),
            "{e}"
        );
    }
}
