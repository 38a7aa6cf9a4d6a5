//! The paper's experiments as scenario files run in closed loop: the whole-body controller
//! (`wbc`) drives a position-controlled robot simulated on rapier (`sim`) through the phases of a
//! scenario (contact removals by polygon morphing, additions, lifts), and the run is recorded for
//! its MCAP log and plots.
//!
//! Units SI, world frame z up, gravity along −z; configurations in Pinocchio's conventions.

mod file;
mod grid;
mod initial;
#[cfg(feature = "live")]
mod live;
mod log;
mod messages;
pub mod proto;
mod run;
mod runner;
mod snapshot;
mod view;

pub use file::{
    rpy, v3, ContactFile, ControllerFile, InitialFile, PhaseFile, Scenario, ScenarioFile,
    SimulationFile, SolidFile,
};
pub use initial::{initial_configuration, InitialError};
#[cfg(feature = "live")]
pub use live::{Live, LiveOptions};
pub use log::{write_mcap, write_mcap_as, LogEncoding};
pub use run::{run, run_observed, run_streaming, run_until, Event, Removal, Run, Sample, Timing};
pub use runner::{Output, PolygonTime, Runner, StateSource};
pub use snapshot::{snapshots, Snapshot};

use std::path::PathBuf;

/// Errors of reading and setting up a scenario (a failure during a run is recorded in the
/// [`Run`] instead, so the log of what happened is still written).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ScenarioError {
    /// The file could not be read or parsed.
    #[error(transparent)]
    File(#[from] files::FileError),
    /// A field's value is wrong.
    #[error("{}{}: {field}: {message}", path.display(), line.map(|l| format!(":{l}")).unwrap_or_default())]
    Invalid {
        /// The file.
        path: PathBuf,
        /// 1-based line (TOML).
        line: Option<usize>,
        /// Field path (`phases[2].contact`).
        field: String,
        /// What was wrong.
        message: String,
    },
    /// The robot's URDF is not usable.
    #[error(transparent)]
    Robot(#[from] rbd::RbdError),
    /// The initial posture could not be found.
    #[error("{path}: initial posture: {source}")]
    Initial {
        /// The scenario file.
        path: String,
        /// Why.
        source: InitialError,
    },
    /// A stance of the run has no stability polygon (no static equilibrium), or it failed.
    #[error("{path}: phase {phase}: {message}")]
    Polygon {
        /// The scenario file.
        path: String,
        /// The phase index (0 for the start).
        phase: usize,
        /// What failed.
        message: String,
    },
    /// The simulator or the controller refused its set-up.
    #[error("{path}: set-up: {message}")]
    Setup {
        /// The scenario file.
        path: String,
        /// What failed.
        message: String,
    },
    /// The run cannot go on: the measured state is unusable or the controller failed (the
    /// rapier loop records this in [`Run::failure`]).
    #[error("{message}")]
    Stopped {
        /// What happened, with the time.
        message: String,
    },
    /// The log could not be written.
    #[error("{}: {message}", path.display())]
    Write {
        /// The output file.
        path: PathBuf,
        /// What failed.
        message: String,
    },
    /// The live view could not be served.
    #[error("live view on {address}: {message}")]
    Live {
        /// host:port asked for.
        address: String,
        /// What failed.
        message: String,
    },
}
